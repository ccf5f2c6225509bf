"""Measured run times, for the texts that quote them: ``--help`` and the students' hand-out.

Every run time the project quotes comes from a measurement: the benchmark scripts of the
checkout write ``benchmarks/*.json``, and ``python benchmarks/quotes.py --write`` collects
the figures the texts quote into ``frictionlib/data/timings.json`` (shipped in the wheel, so
that an installed library's ``--help`` has them) and rewrites the quoted times in the
README, the guide and the notebooks. ``tests/test_timings.py`` fails when a text quotes a
time by hand or when a quote and its measurement disagree.

Only the standard library: any layer may import it.
"""

from __future__ import annotations

import functools
import json
import math
import re
import string
from pathlib import Path

__all__ = ["DATA", "duration_text", "figures", "quote", "measured"]

#: The collected figures: ``{key: {"value": …, "text": str, "source": str, "what": str}}``.
DATA = Path(__file__).resolve().parent / "data" / "timings.json"


def duration_text(seconds: float) -> str:
    """A run time as the texts write it: milliseconds below 0.1 s, two significant digits
    below 10 s, whole seconds below 100 s, then minutes and seconds, hours and minutes.

    Parameters
    ----------
    seconds : float
        A duration [s], finite and ≥ 0.

    Returns
    -------
    str

    Examples
    --------
    >>> [duration_text(s) for s in (0.0123, 0.37, 4.94, 23.6, 505.0, 7300.0)]
    ['12 ms', '0.37 s', '4.9 s', '24 s', '8 min 25 s', '2 h 2 min']
    """
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds >= 0):
        raise ValueError(f"duration_text: {seconds!r} is not a duration in seconds (a finite "
                         "number ≥ 0)")
    if seconds < 0.1:
        ms = seconds * 1e3
        return f"{ms:.2g} ms" if ms < 9.95 else f"{ms:.0f} ms"
    if seconds < 10:
        return f"{seconds:.2g} s"
    if seconds < 99.5:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        minutes, rest = divmod(round(seconds), 60)
        return f"{minutes} min {rest} s" if rest else f"{minutes} min"
    hours, rest = divmod(round(seconds / 60), 60)
    return f"{hours} h {rest} min" if rest else f"{hours} h"


@functools.lru_cache(maxsize=1)
def figures() -> dict:
    """The collected figures of :data:`DATA` (an empty dict when the file is absent)."""
    if not DATA.is_file():
        return {}
    data = json.loads(DATA.read_text(encoding="utf-8"))
    return {k: v for k, v in data.items() if not k.startswith("_")}


def quote(key: str) -> str:
    """The measured time of ``key`` as text, e.g. ``quote("cli.reproduce")`` → ``"6.1 s"``.

    Raises
    ------
    ValueError
        ``key`` was never measured (not in :data:`DATA`); the message lists the keys.

    Examples
    --------
    >>> quote("no.such.key")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: no measured time 'no.such.key' in ...timings.json; known: ...
    """
    found = figures().get(key)
    if found is None:
        raise ValueError(f"no measured time {key!r} in {DATA}; known: "
                         f"{', '.join(sorted(figures())) or 'none'} (python benchmarks/quotes.py "
                         "--write collects them)")
    return str(found["text"])


def measured(template: str) -> str:
    """``template`` with every ``{key}`` replaced by :func:`quote` of it; a time that was not
    measured reads "not measured".

    Examples
    --------
    >>> measured("about {no.such.key}")
    'about not measured'
    """
    def text(key):
        try:
            return quote(key)
        except ValueError:
            return "not measured"
    keys = [f for _, f, _, _ in string.Formatter().parse(template) if f]
    out = template
    for key in keys:
        out = out.replace("{" + key + "}", text(key))
    return re.sub(r"\{\{|\}\}", lambda m: m.group()[0], out)
