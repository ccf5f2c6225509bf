"""The whole benchmark, cached: the result, its fingerprint, :func:`run`."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ._common import NO_EFFECT, RESULT_FORMAT, _choice
from .config import STANDARD, BenchmarkConfig
from .contenders import CONTENDERS
from .plants import (
    _IDENT_PHASE,
    CONDITIONS,
    IDENTIFICATION_RATE,
    RECORD_DESIGN,
    ROBUST_INTERVALS,
    SPREADS,
    identify_condition,
)
from .tasks import _RUN_COLUMNS, TASKS
from .tuning import _Progress, evaluate, evaluation_settings, search, setting_stats

# -- the whole benchmark, cached ----------------------------------------------------------------

@dataclass
class BenchmarkResult:
    """Everything one benchmark run produced.

    Attributes
    ----------
    config : BenchmarkConfig
    identified : dict
        Rig key → :class:`Identified`.
    tuning : pandas.DataFrame or None
        The search's runs (:func:`search`).
    log : pandas.DataFrame or None
        The search's settings in the order they were run, with why.
    evaluation : pandas.DataFrame or None
        The evaluation runs (:func:`evaluate`).
    elapsed : float
        Wall time of the computation [s] (of the original run if loaded from a cache).
    source : str
        "computed", "memory cache", "disk cache: <path>" or "file: <path>".
    interrupted : bool
        True if a KeyboardInterrupt stopped it (partial; never cached).
    """

    config: BenchmarkConfig
    identified: dict
    tuning: pd.DataFrame | None = None
    log: pd.DataFrame | None = None
    evaluation: pd.DataFrame | None = None
    elapsed: float = 0.0
    source: str = "computed"
    interrupted: bool = False

    def stats(self, sample: str = "evaluation") -> pd.DataFrame:
        """:func:`setting_stats` of the ``"tuning"`` or ``"evaluation"`` runs (kept once made)."""
        _choice("BenchmarkResult.stats", "sample", sample, ("tuning", "evaluation"))
        memo = self.__dict__.setdefault("_stats", {})
        if sample not in memo:
            runs = self.runs(sample)
            memo[sample] = setting_stats(runs) if len(runs) else pd.DataFrame()
        return memo[sample]

    def runs(self, sample: str = "evaluation") -> pd.DataFrame:
        """The ``"tuning"`` or ``"evaluation"`` runs (empty if that part did not run)."""
        frame = self.tuning if sample == "tuning" else self.evaluation
        return frame if frame is not None else pd.DataFrame(columns=list(_RUN_COLUMNS))

    @property
    def fingerprint(self) -> str:
        """:func:`fingerprint` of the configuration."""
        return fingerprint(self.config)


_MEMORY: dict[str, BenchmarkResult] = {}


def _jsonable(value):
    if isinstance(value, complex):
        return [value.real, value.imag]
    if isinstance(value, tuple | list):
        return [_jsonable(v) for v in value]
    return value


def _settings_document(config):
    """Everything that defines a benchmark's numbers besides the code, as plain data."""
    return {
        "format": RESULT_FORMAT,
        "config": {f.name: _jsonable(getattr(config, f.name))
                   for f in dataclasses.fields(config)},
        "tasks": {k: repr(TASKS[k]) for k in config.tasks},
        "contenders": {k: repr(CONTENDERS[k]) for k in config.contenders},
        "conditions": {k: repr(CONDITIONS[k]) for k in config.conditions},
        "spreads": repr(SPREADS), "record_design": repr(RECORD_DESIGN),
        "identification": [IDENTIFICATION_RATE, _IDENT_PHASE, list(ROBUST_INTERVALS)],
        "no_effect": NO_EFFECT,
    }


def fingerprint(config: BenchmarkConfig = STANDARD) -> str:
    """A stable SHA-256 (hex) of a benchmark's settings: same settings, same fingerprint.

    It covers the configuration and every task, contender, rig, spread and record design it
    names (their definitions as text), not the library's code: a result made by another version
    of the code has the same fingerprint (the disk cache adds a hash of the code).

    Examples
    --------
    >>> from frictionlib.benchmark import QUICK
    >>> fingerprint(QUICK) == fingerprint(BenchmarkConfig(**dataclasses.asdict(QUICK)))
    True
    >>> fingerprint(QUICK) == fingerprint(STANDARD), len(fingerprint())
    (False, 64)
    """
    if not isinstance(config, BenchmarkConfig):
        raise ValueError(f"fingerprint: config = {config!r} is not a BenchmarkConfig")
    text_ = json.dumps(_settings_document(config), sort_keys=True, ensure_ascii=True)
    return hashlib.sha256(text_.encode()).hexdigest()


#: Parts of the package above the benchmark in the layers (docs/architecture.md): the benchmark
#: imports none of them, so no change to them can change its numbers, and editing a panel or a
#: notebook's study does not throw the cache away.
_ABOVE = ("studies", "panels", "exercises", "widgets.py", "course.py", "cli.py")


def _code_hash():
    """SHA-256 of the version and every source file of the package the benchmark's numbers can
    depend on (all but :data:`_ABOVE`; any change: a new key)."""
    from .. import __version__
    h = hashlib.sha256(__version__.encode())
    here = Path(__file__).resolve().parent.parent  # the package frictionlib/
    for path in sorted(here.rglob("*.py")):
        if path.relative_to(here).parts[0] in _ABOVE:
            continue
        h.update(str(path.relative_to(here)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_key(config):
    return hashlib.sha256((fingerprint(config) + _code_hash()).encode()).hexdigest()[:20]


def cache_path(config: BenchmarkConfig = STANDARD) -> Path:
    """The disk cache file of a configuration (it may not exist yet).

    ``$FRICTIONLIB_CACHE_DIR``, else ``$XDG_CACHE_HOME/frictionlib``, else
    ``~/.cache/frictionlib``; file ``benchmark-<key>.pkl``.
    """
    base = os.environ.get("FRICTIONLIB_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "frictionlib")
    return Path(base) / f"benchmark-{_cache_key(config)}.pkl"


def save_result(result: BenchmarkResult, path: str | Path) -> Path:
    """Write a result with its fingerprint (pickle; :func:`load_result` reads it back).

    Returns the path written. ValueError for an interrupted (partial) result.
    """
    if not isinstance(result, BenchmarkResult) or result.interrupted:
        raise ValueError("save_result: give a complete BenchmarkResult (not an interrupted one)")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {f.name: getattr(result, f.name) for f in dataclasses.fields(result)}
    data["source"] = "computed"
    tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as fh:
        pickle.dump({"format": RESULT_FORMAT, "fingerprint": fingerprint(result.config),
                     "result": data}, fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)
    return path


def load_result(path: str | Path, config: BenchmarkConfig | None = None
                ) -> BenchmarkResult | None:
    """A result written by :func:`save_result`, or None if it is unreadable, of another layout,
    or (with ``config``) made with other settings than ``config``'s fingerprint says."""
    try:
        with open(path, "rb") as fh:
            doc = pickle.load(fh)
        if doc.get("format") != RESULT_FORMAT:
            return None
        result = BenchmarkResult(**doc["result"])
    except (OSError, pickle.UnpicklingError, EOFError, TypeError, AttributeError, KeyError,
            ValueError, ModuleNotFoundError):
        return None
    if doc.get("fingerprint") != fingerprint(result.config):
        return None
    if config is not None and fingerprint(config) != doc["fingerprint"]:
        return None
    return dataclasses.replace(result, source=f"file: {path}")


def _search_count(config):
    return len(config.contenders) * config.budget * config.tuning * len(config.tasks)


def _evaluation_count(config, settings):
    n = 0
    for condition in config.conditions:
        sources = config.models if condition == "none" else ("identified",)
        n += sum(1 for key, _, _ in settings for src in sources
                 if src == "identified" or CONTENDERS[key].uses_friction)
    return n * config.evaluation * len(config.tasks)


#: Results shipped inside the package (the students' hand-out wheel,
#: :func:`frictionlib.course.handout`): read after the user's cache, with the same file names
#: and the same check of the configuration, so used only while configuration and code match.
SHIPPED_RESULTS = Path(__file__).resolve().parent.parent / "data" / "results"


def _cached(config):
    key = _cache_key(config)
    if key in _MEMORY:
        return dataclasses.replace(_MEMORY[key], source="memory cache")
    path = cache_path(config)
    for found, said in ((path, f"disk cache: {path}"),
                        (SHIPPED_RESULTS / path.name, "results shipped with the hand-out "
                         "(cache=False computes them afresh)")):
        loaded = load_result(found, config) if found.is_file() else None
        if loaded is not None:
            _MEMORY[key] = loaded
            return dataclasses.replace(loaded, source=said)
    return None


def run(config: BenchmarkConfig = STANDARD, progress: Callable[[int, int, str], Any] | None = None,
        cache: bool = True, executor: Any = None) -> BenchmarkResult:
    """The whole benchmark: identification, search, evaluation — cached (module docstring).

    Parameters
    ----------
    config : BenchmarkConfig
    progress : callable, optional
        ``progress(done, total, what)`` after each batch of runs (runs are counted; the total
        is revised once the search has chosen the settings to evaluate).
    cache : bool
        Use and fill the in-process and the disk cache.
    executor : optional
        Passed on to every :func:`frictionlib.simulate_batch` call (issue 28: a
        ``dask.distributed.Client`` or a ``concurrent.futures.Executor``); None runs locally.

    Returns
    -------
    BenchmarkResult
        On KeyboardInterrupt: the parts finished so far, ``interrupted=True`` (not cached).
    """
    if not isinstance(config, BenchmarkConfig):
        raise ValueError(f"run: config = {config!r} is not a BenchmarkConfig")
    # the key of the code as it is now, at the start: a file edited while this runs must not
    # give these numbers the key of the edited code
    key, path = _cache_key(config), cache_path(config)
    if cache:
        hit = _cached(config)
        if hit is not None:
            return hit
    start = time.perf_counter()
    guess = [(k, 0, 0) for k in config.contenders] * config.evaluated  # revised after the search
    prog = _Progress(progress, _search_count(config) + _evaluation_count(config, guess))
    result = BenchmarkResult(config, {})
    try:
        for i, condition in enumerate(config.conditions):
            prog.say(f"identifying the friction on the rig {CONDITIONS[condition].label!r} "
                     f"({i + 1} of {len(config.conditions)})")
            result.identified[condition] = identify_condition(condition, config.seed)
        result.tuning, result.log = search(config, result.identified, prog, executor)
        settings = evaluation_settings(result.tuning, config)
        prog.total = prog.done + _evaluation_count(config, settings)
        result.evaluation = evaluate(config, result.identified, settings, prog, executor)
    except KeyboardInterrupt:
        result.interrupted, result.source = True, "computed (interrupted)"
        result.elapsed = time.perf_counter() - start
        return result
    result.elapsed = time.perf_counter() - start
    if cache:
        _MEMORY[key] = result
        try:
            save_result(result, path)
        except OSError:
            pass  # a read-only cache folder: the result is still returned (and kept in memory)
    return result
