"""Numbers as a student reads them: units, words for the undefined, verdicts as words.

A notebook or a status line never shows ``nan``, ``inf`` or a bare ``True`` /
``False``: a quantity that was never reached says so ("never reached"), a
value that does not exist is "—" or says why, a verdict is a word ("agrees" /
"differs", "yes" / "no"). Studies return numbers (NaN and ∞ keep their
meaning for computing); the notebooks and panels print them through these
functions:

- :func:`fmt_number`, :func:`fmt_quantity`: one number, with its unit;
- :func:`verdict_word`, :func:`yes_no`: a boolean as a word;
- :func:`spread_text`: "median [min–max] unit" over encoder phases, saying
  how many phases never reached the quantity;
- :func:`range_text`: the same "median [min–max] unit" from the three
  numbers alone, for a caller that kept only the summary;
- :func:`ratio_text`: a ratio of two errors, "2.35×", or "diverged";
- :func:`interval_text`: a confidence interval "[low, high] unit" whose ends never
  print as one number (a narrow one gets the digits it needs and says how narrow);
- :func:`frame_text`: a DataFrame for display, every cell a string;
- :func:`markdown_table`: a table as Markdown (the command line's ``--format markdown``,
  the benchmark's tables, the README's EMPS comparison);
- :func:`sentinels`: the raw tokens a printed text still contains (the
  notebook-output test, ``tests/test_notebook_outputs.py``, uses it).

Only numpy and pandas: any layer may import it.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["NEVER", "DASH", "is_missing", "fmt_number", "fmt_quantity", "verdict_word",
           "yes_no", "spread_text", "range_text", "ratio_text", "interval_text", "frame_text",
           "markdown_table", "sentinels", "MAX_COLUMNS"]

#: The widest line any command prints [columns] (:mod:`frictionlib.cli` and the layers
#: below it that print for it): a wider terminal still gets lines that a reader's eye can
#: follow (and a narrower one gets lines wrapped to it).
MAX_COLUMNS: int = 100

#: What an undefined time or level that the run never got to reads as.
NEVER: str = "never reached"
#: What a value that does not exist (the thesis gives none, the row has none) reads as.
DASH: str = "—"


def is_missing(value: Any) -> bool:
    """Whether ``value`` is a number that cannot be printed as one: None, NaN, ±∞ or pandas NA.

    Examples
    --------
    >>> is_missing(float("nan")), is_missing(float("inf")), is_missing(None), is_missing(0.0)
    (True, True, True, False)
    """
    if value is None or value is pd.NA or value is pd.NaT:
        return True
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, numbers.Number):
        # cast: typeshed gives numbers.Number no __complex__, yet complex() takes every one
        z = complex(cast(complex, value))
        return not math.isfinite(z.real) or not math.isfinite(z.imag)
    return False


def _spec(fmt):
    """A format spec from ``".3g"`` or ``"{:.3g}"``."""
    if not isinstance(fmt, str):
        raise ValueError(f"format {fmt!r} must be a string such as '.3g' or '{{:+.2f}}'")
    if fmt.startswith("{") and fmt.endswith("}"):
        fmt = fmt[1:-1].lstrip(":")
    return fmt


def fmt_number(value: Any, fmt: str = ".3g", missing: str = DASH) -> str:
    """One number as text; ``missing`` for None, NaN and ±∞.

    Parameters
    ----------
    value : float or None
    fmt : str
        Format spec, ``".3g"`` or ``"{:.3g}"``.
    missing : str
        The text for a value that is not a finite number.

    Returns
    -------
    str
        With a true minus sign "−" for negative numbers.

    Examples
    --------
    >>> fmt_number(-0.01234), fmt_number(float("nan")), fmt_number(2.5, "+.2f")
    ('−0.0123', '—', '+2.50')
    """
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"fmt_number: {value!r} is a boolean; use verdict_word or yes_no")
    if is_missing(value):
        return missing
    return format(float(value), _spec(fmt)).replace("-", "−")


def fmt_quantity(value: Any, unit: str = "", fmt: str = ".3g", never: str = NEVER,
                 scale: float = 1.0, missing: str | None = None, why: str | None = None) -> str:
    """A number with its unit, or the sentence ``never`` when it is NaN or ∞.

    Parameters
    ----------
    value : float or None
        In SI units (or whatever ``scale`` converts from).
    unit : str
        Printed after the number with a space ("s", "mm", "%"); "" for none.
    fmt : str
        Format spec of the number.
    never : str
        What an undefined value reads as, e.g. "never reached (within 5 s)".
    scale : float
        Multiplies the value first (1e3 for m → mm).
    missing : str, optional
        Given, NaN, None and −∞ read as ``missing`` (e.g. :data:`DASH`: the
        metric does not apply) and only +∞ as ``never``: for callers whose
        NaN means "does not apply" rather than "the run never got there".
    why : str, optional
        Why the value was never reached, in parentheses after ``never``:
        "never reached (stays below 90 % of the step)".

    Returns
    -------
    str

    Examples
    --------
    >>> fmt_quantity(2.812, "s"), fmt_quantity(float("nan"), "s", never="never (within 5 s)")
    ('2.81 s', 'never (within 5 s)')
    >>> fmt_quantity(0.0041, "mm", scale=1e3, fmt=".2f")
    '4.10 mm'
    >>> [fmt_quantity(v, "s", missing=DASH) for v in (float("nan"), float("inf"))]
    ['—', 'never reached']
    >>> fmt_quantity(float("inf"), "s", why="stays outside ±5 %")
    'never reached (stays outside ±5 %)'
    """
    if is_missing(value):
        if missing is not None and not _is_plus_inf(value):
            return missing
        return _never(never, why)
    number = fmt_number(float(value) * scale, fmt)
    return f"{number} {unit}" if unit else number


def _is_plus_inf(value):
    return isinstance(value, numbers.Real) and value == math.inf


def _never(never, why):
    return f"{never} ({why})" if why else never


def _as_bool(ok, name):
    if isinstance(ok, (bool, np.bool_)):
        return bool(ok)
    raise ValueError(f"{name}: {ok!r} is not a boolean (True or False)")


def verdict_word(ok: object, yes: str = "agrees", no: str = "differs", missing: str = DASH) -> str:
    """A verdict as a word: "agrees" / "differs" (or the words given); None → ``missing``.

    Examples
    --------
    >>> verdict_word(True), verdict_word(False), verdict_word(None)
    ('agrees', 'differs', '—')
    >>> verdict_word(False, yes="holds", no="does not hold")
    'does not hold'
    """
    if ok is None:
        return missing
    return yes if _as_bool(ok, "verdict_word") else no


def yes_no(ok: object, yes: str = "yes", no: str = "no") -> str:
    """A boolean as "yes" / "no" (or the words given).

    Examples
    --------
    >>> f"direction dependent: {yes_no(True)}"
    'direction dependent: yes'
    """
    return yes if _as_bool(ok, "yes_no") else no


def _all(n, over):
    return f"both {over}" if n == 2 else f"all {n} {over}"


def spread_text(values: ArrayLike, fmt: str = ".3g", unit: str = "", never: str = NEVER,
                over: str = "phases", *, why: str | None = None, scale: float = 1.0,
                missing: str | None = None, excluded: Mapping[str, ArrayLike] | None = None) -> str:
    """``"median [min–max] unit"`` of values over encoder phases, in words where undefined.

    The library's one sentence for a quantity spread over phases (the thesis
    table's quantised column, the benchmark's cells and the notebooks print it):

    - the median and range are those of the phases that reached a value; when
      the range collapses to one printed number, that number alone ("5 s in all
      3 phases" when every phase gave it);
    - the phases that never reached it (NaN or ∞) are counted, "never reached in
      2 of 5 phases (why)"; when none did, "never reached in any of the 5 phases
      (why)";
    - phases left out for another reason (``excluded``) are counted the same
      way, "diverged in 1 of 5 phases";
    - a single phase reads as :func:`fmt_quantity` would print it;
    - with a negative (or signed, "+.2f") bound the range reads "[−3.2 to −3.1]"
      so that no dash is mistaken for a minus sign.

    Parameters
    ----------
    values : sequence of float
        One value per phase (≥ 1 unless ``missing`` is given).
    fmt : str
        Format spec of each number.
    unit : str
        Printed once, after the range.
    never : str
        What a phase that never reached the quantity reads as.
    over : str
        What the values are spread over, a plural noun ("phases", "runs").
    why : str, optional
        Why a phase never reached it, in parentheses after the count.
    scale : float
        Multiplies the values first (1e3 for m → mm).
    missing : str, optional
        Given, NaN, None and −∞ mean "does not apply": they are left out (and
        out of the counts), only +∞ is never reached, and a spread with no
        value that applies (all NaN, or none at all) reads ``missing``.
    excluded : dict of str to sequence of bool, optional
        Phases to leave out and count under a word, e.g. ``{"diverged": mask}``
        with one entry per value.

    Returns
    -------
    str

    Examples
    --------
    >>> spread_text([1.0, 3.0, 2.0], unit="%")
    '2 [1–3] %'
    >>> spread_text([-3.16, -3.12, -3.14])
    '−3.14 [−3.16 to −3.12]'
    >>> spread_text([3.0, float("nan"), 2.0, float("inf")], unit="s")
    '2.5 [2–3] s; never reached in 2 of 4 phases'
    >>> spread_text([float("inf"), float("inf")], never="never settles")
    'never settles in any of the 2 phases'
    >>> spread_text([0.002, 0.002, 0.002], unit="mm", scale=1e3)
    '2 mm in all 3 phases'
    >>> spread_text([0.4, float("inf"), float("nan")], unit="s", why="stays outside ±5 %",
    ...             missing=DASH, excluded={"diverged": [False, False, True]})
    '0.4 s; never reached in 1 of 3 phases (stays outside ±5 %); diverged in 1 of 3 phases'
    """
    v = np.asarray(values, dtype=float).ravel()
    left = {word: np.asarray(mask, dtype=bool).ravel() for word, mask in (excluded or {}).items()}
    for word, mask in left.items():
        if mask.shape != v.shape:
            raise ValueError(f"spread_text: excluded[{word!r}] has {mask.size} entries for "
                             f"{v.size} values")
    out = np.zeros(v.shape, dtype=bool)
    for mask in left.values():
        out |= mask
    counted = ~out
    if missing is not None:
        # does not apply: neither a phase that reached it nor one that never did
        counted &= ~(np.isnan(v) | (v == -math.inf))
    n = int((counted | out).sum())
    if n == 0:
        if missing is None:
            raise ValueError("spread_text: no values")
        return missing
    reached = v[counted & np.isfinite(v)] * scale
    n_never = int(counted.sum()) - reached.size
    parts = []
    if reached.size:
        lo, hi = reached.min(), reached.max()
        body = range_text(np.median(reached), lo, hi, fmt, unit)
        if reached.size == n > 1 and fmt_number(lo, fmt) == fmt_number(hi, fmt):
            body += f" in {_all(n, over)}"
        parts.append(body)
    if n_never:
        where = "" if n == 1 else (f" in any of the {n} {over}" if n_never == n
                                   else f" in {n_never} of {n} {over}")
        parts.append(_never(f"{never}{where}", why))
    for word, mask in left.items():
        k = int(mask.sum())
        if k:
            where = _all(n, over) if k == n else f"{k} of {n} {over}"
            parts.append(word if n == 1 else f"{word} in {where}")
    return "; ".join(parts)


def range_text(median: Any, low: Any, high: Any, fmt: str = ".3g",
               unit: str = "", scale: float = 1.0, missing: str = DASH) -> str:
    """``"median [low–high] unit"`` from the three numbers, by :func:`spread_text`'s rule.

    For a caller that kept a spread's median and range but not the values
    behind them (a table of medians, minima and maxima). With the values at
    hand, :func:`spread_text` says more: how many phases never reached it.

    - a range that collapses to one printed number reads as that number;
    - with a negative, signed ("+.2f") or missing bound the range reads
      "[−3.2 to −3.1]", so that no dash is mistaken for a minus sign or run
      into a plus;
    - a missing bound (NaN, None, ±∞) reads "—".

    Parameters
    ----------
    median, low, high : float
        In the unit ``scale`` converts from.
    fmt : str
        Format spec of each number.
    unit : str
        Printed once, after the range.
    scale : float
        Multiplies the numbers first (1e3 for m → mm).
    missing : str
        The whole text when the median is not a finite number.

    Returns
    -------
    str

    Examples
    --------
    >>> range_text(1.0, 0.5, 2.0, unit="%")
    '1 [0.5–2] %'
    >>> range_text(-0.25, -0.5, 0.1, fmt=".2f", unit="mm")
    '−0.25 [−0.50 to 0.10] mm'
    >>> range_text(0.98, 0.02, 1.95, fmt="+.2f", unit="%")
    '+0.98 [+0.02 to +1.95] %'
    >>> range_text(0.0021, 0.00205, 0.00214, unit="mm", scale=1e3)
    '2.1 [2.05–2.14] mm'
    >>> range_text(2.0, 2.001, 1.999), range_text(float("nan"), 1.0, 2.0)
    ('2', '—')
    """
    if is_missing(median):
        return missing
    med, lo, hi = (fmt_number(x if is_missing(x) else float(x) * scale, fmt)
                   for x in (median, low, high))
    tail = f" {unit}" if unit else ""
    if lo == hi:
        return f"{med}{tail}"
    signed = "−" in lo + hi or lo.startswith("+") or hi.startswith("+")
    sep = " to " if signed or DASH in (lo, hi) else "–"
    return f"{med} [{lo}{sep}{hi}]{tail}"


def ratio_text(value: float | None) -> str:
    """A ratio as text: "2.35×", "diverged" for +∞, "—" for NaN, None or −∞.

    :func:`fmt_quantity` with the benchmark's word for +∞
    ("diverged") and "does not apply" for the rest, the "×" written against
    the number.

    Parameters
    ----------
    value : float or None
        A ratio of two errors or noises [-].

    Returns
    -------
    str

    Examples
    --------
    >>> ratio_text(2.345), ratio_text(float("inf")), ratio_text(float("nan"))
    ('2.35×', 'diverged', '—')
    """
    shown = fmt_quantity(value, never="diverged", missing=DASH)
    return shown if is_missing(value) else f"{shown}×"


#: The most significant digits :func:`interval_text` gives an interval's ends.
MAX_DIGITS: int = 12


def interval_text(low: float | None, high: float | None, fmt: str = ".4g", unit: str = "",
                  why: str | None = None) -> str:
    """A confidence interval ``"[low, high] unit"`` whose two ends never read as one number.

    - the ends are printed with ``fmt``; when that prints both as the same number
      although they differ (an interval narrower than the digits shown: "[2, 2]" for
      2 ± 7.6e−07), they get the significant digits it takes to tell them apart, and
      the interval says how narrow it is (its half width relative to its middle);
    - an interval of zero width (low = high) says so, with ``why`` if given;
    - a missing end (NaN, None, ±∞) reads "—".

    Parameters
    ----------
    low, high : float
        The ends, low ≤ high.
    fmt : str
        Format spec ("g" type) of the ends, e.g. ".4g".
    unit : str
        Printed once, after the interval.
    why : str, optional
        Why an interval has zero width (e.g. "the parameter does not move the fit").

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If low > high or ``fmt`` is not a "g" format spec.

    Examples
    --------
    >>> interval_text(2.004, 2.238)
    '[2.004, 2.238]'
    >>> interval_text(1.9999985, 2.0000015, unit="kg")
    '[1.999999, 2.000002] kg (narrow: ± 7.5e−05 % of its middle)'
    >>> interval_text(4.6, 4.6, why="fixed by the data")
    '4.6 exactly (an interval of zero width: fixed by the data)'
    >>> interval_text(-0.5, float("inf"), unit="N")
    '[−0.5, —] N'
    """
    if not re.fullmatch(r"[+ ]?\.\d+g", fmt):
        raise ValueError(f"interval_text: fmt = {fmt!r} must be a 'g' format spec such as "
                         f"'.4g' (the digits are widened as needed)")
    tail = f" {unit}" if unit else ""
    if is_missing(low) or is_missing(high):
        return f"[{fmt_number(low, fmt)}, {fmt_number(high, fmt)}]{tail}"
    assert low is not None and high is not None   # is_missing() took None
    low, high = float(low), float(high)
    if low > high:
        raise ValueError(f"interval_text: low = {low!r} is above high = {high!r}")
    if low == high:
        return (f"{fmt_number(low, fmt)}{tail} exactly (an interval of zero width"
                + (f": {why})" if why else ")"))
    digits = int(fmt.lstrip("+ .")[:-1])
    spec = fmt
    while fmt_number(low, spec) == fmt_number(high, spec) and digits < MAX_DIGITS:
        digits += 1
        spec = f"{fmt[:fmt.index('.')]}.{digits}g"
    text = f"[{fmt_number(low, spec)}, {fmt_number(high, spec)}]{tail}"
    if spec != fmt:
        middle = 0.5 * (low + high)
        half = 0.5 * (high - low)
        relative = fmt_number(100.0 * half / abs(middle), ".2g") if middle else None
        text += (f" (narrow: ± {relative} % of its middle)" if relative
                 else f" (narrow: ± {fmt_number(half, '.2g')}{tail})")
    return text


def _cell(value, formatter, missing, bools):
    if callable(formatter):
        return formatter(value)
    if isinstance(value, (bool, np.bool_)):
        return bools[0] if value else bools[1]
    if isinstance(value, numbers.Number) or value is None or value is pd.NA:
        if is_missing(value):
            return missing
        if isinstance(value, numbers.Integral):
            return str(int(value)).replace("-", "−")
        return fmt_number(value, formatter)
    return str(value)


def frame_text(frame: pd.DataFrame, formats: Mapping[str, str | Callable[[Any], str]] | None = None,
               missing: str | Mapping[str, str] | None = None, fmt: str = ".4g",
               bools: tuple[str, str] = ("yes", "no")) -> pd.DataFrame:
    """A DataFrame for display: every cell a string, words where a number is undefined.

    Parameters
    ----------
    frame : pandas.DataFrame
    formats : dict, optional
        Column → format spec (".2f") or a callable value → str (for words
        that depend on the value, e.g. ``lambda v: verdict_word(v)``).
    missing : str or dict, optional
        What NaN / ∞ / None read as: one text for every column, or column →
        text (e.g. ``{"rise_time_s": "never reached"}``); default "—".
    fmt : str
        Format spec of the numeric columns not in ``formats``.
    bools : (str, str)
        Words for True and False in columns not in ``formats``.

    Returns
    -------
    pandas.DataFrame
        Same index and columns, object dtype.

    Examples
    --------
    >>> df = pd.DataFrame({"rise_time_s": [2.81, float("nan")], "SPR": [True, False]},
    ...                   index=["k1 = 350", "k1 = 100"])
    >>> frame_text(df, missing={"rise_time_s": "never reached"})
             rise_time_s  SPR
    k1 = 350        2.81  yes
    k1 = 100  never reached   no
    """
    if not isinstance(frame, pd.DataFrame):
        raise ValueError(f"frame_text: expected a pandas DataFrame, got {type(frame).__name__}")
    formats = dict(formats or {})
    unknown = [c for c in formats if c not in frame.columns]
    if unknown:
        raise ValueError(f"frame_text: formats name columns {unknown} that the frame does not "
                         f"have; its columns are {list(frame.columns)}")
    if isinstance(missing, dict):
        unknown = [c for c in missing if c not in frame.columns]
        if unknown:
            raise ValueError(f"frame_text: missing names columns {unknown} that the frame "
                             f"does not have; its columns are {list(frame.columns)}")
        words = {c: missing.get(c, DASH) for c in frame.columns}
    else:
        words = {c: DASH if missing is None else missing for c in frame.columns}
    out = pd.DataFrame(index=frame.index, columns=frame.columns, dtype=object)
    for c in frame.columns:
        spec = formats.get(c, fmt)
        out[c] = [_cell(v, spec, words[c], bools) for v in frame[c].tolist()]
    return out


def markdown_table(header: Iterable[object], rows: Iterable[Iterable[object]]) -> str:
    """A table as GitHub-flavoured Markdown: a header row, the ``|---|`` rule, one line per row.

    Parameters
    ----------
    header : sequence
        Column titles (printed with ``str``).
    rows : iterable of sequences
        One sequence of cells per row, as many as ``header``; each cell printed
        with ``str`` (format numbers first, e.g. with :func:`frame_text`). A
        ``|`` inside a cell would split it, so it is written as ``/``.

    Returns
    -------
    str
        The lines joined by newlines, without a trailing newline.

    Raises
    ------
    ValueError
        If the header is empty or a row has a different number of cells.

    Examples
    --------
    >>> print(markdown_table(["id", "claim"], [("a", "x | y"), ("b", "2 %")]))
    | id | claim |
    |---|---|
    | a | x / y |
    | b | 2 % |
    """
    titles = [str(h) for h in header]
    if not titles:
        raise ValueError("markdown_table: the header is empty; give one title per column")
    lines = ["| " + " | ".join(titles) + " |", "|" + "---|" * len(titles)]
    for i, row in enumerate(rows):
        cells = [str(v).replace("|", "/") for v in row]
        if len(cells) != len(titles):
            raise ValueError(f"markdown_table: row {i} has {len(cells)} cells, the header "
                             f"{len(titles)}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: Tokens that must not reach a reader: Python's and numpy's spellings of the undefined and
#: of booleans, standing alone (not inside a word, a name or a number).
_SENTINEL = re.compile(r"(?<![\w.\-−'\"])[-+−]?(nan|NaN|NAN|inf|Inf|INF|True|False|<NA>|NaT)"
                       r"(?![\w'\"(])")
_CODE_SPANS = (re.compile(r"`[^`\n]*`"), re.compile(r"<code>.*?</code>", re.S),
               re.compile(r"<pre>.*?</pre>", re.S))


def sentinels(text: str, html: bool = False) -> list[str]:
    """The raw ``nan`` / ``inf`` / ``True`` / ``False`` tokens left in a text a person reads.

    Code is not prose: spans in backticks (and ``<code>``, ``<pre>`` in HTML)
    are skipped, as are tokens inside a word or a quoted name. With
    ``html=True`` tags are removed first (a table cell ``<td>NaN</td>`` counts).

    Parameters
    ----------
    text : str
    html : bool

    Returns
    -------
    list of str
        The offending tokens in order (empty when the text reads as sentences).

    Examples
    --------
    >>> sentinels("rise time nan s; SPR True; information; `observer_sign=True`")
    ['nan', 'True']
    >>> sentinels("<td>inf [inf–inf]</td>", html=True)
    ['inf', 'inf', 'inf']
    >>> sentinels("never reached (within 5 s); agrees")
    []
    """
    if html:
        for span in _CODE_SPANS[1:]:
            text = span.sub(" ", text)
        text = re.sub(r"<[^>]+>", " ", text)
        text = (text.replace("&nbsp;", " ").replace("&lt;", "<").replace("&gt;", ">")
                .replace("&amp;", "&"))
    text = _CODE_SPANS[0].sub(" ", text)
    return [m.group(0) for m in _SENTINEL.finditer(text)]
