"""Running settings on scenarios, their means, and the search with an equal budget (items 3, 4)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..distributions import batch_kwargs
from ..simulation import SimulationError, simulate_batch
from ._common import _BATCH, _COST_FLOOR, _COUNT, NO_EFFECT
from .config import BenchmarkConfig, scenarios
from .contenders import CONTENDERS, ControllerModel, build, sensing_for
from .plants import CONDITIONS, Identified
from .tasks import _METRIC_COLUMNS, _RUN_COLUMNS, AXES, TASKS, task_metrics

# -- running settings on scenarios --------------------------------------------------------------

@dataclass(frozen=True)
class _Entry:
    """One controller setting to run: contender, bandwidth factor, knob, model source."""

    contender: str
    bandwidth: float
    knob: float
    model: str = "identified"


class _Progress:
    """The progress of a whole benchmark: runs done of a (revisable) total."""

    def __init__(self, callback, total):
        self.callback, self.done, self.total = callback, 0, total

    def add(self, n, what):
        self.done += n
        self.total = max(self.total, self.done)
        if self.callback is not None:
            self.callback(self.done, self.total, what)

    def say(self, what):
        if self.callback is not None:
            self.callback(self.done, self.total, what)


def controller_model(identified: Mapping[str, Identified], condition: str,
                     source: str) -> ControllerModel:
    """The model a contender is given on a rig: the rig's identification, as ``source`` says."""
    return identified[condition].model(source)


def _batch_options(executor):
    # The executor of issue 28 goes to every simulate_batch call; without one the call is the
    # plain local batch (so this works before and after simulate_batch learns the argument).
    return {} if executor is None else {"executor": executor}


def _rows(chunk, results, task, sample):
    rows = []
    for (en, sc), res in zip(chunk, results):
        row = dict(contender=en.contender, bandwidth=en.bandwidth, knob=en.knob, sample=sample,
                   condition=sc.condition, model=en.model, task=task.key, scenario=sc.index,
                   phase=sc.phase)
        if isinstance(res, SimulationError):
            row.update(dict.fromkeys(_METRIC_COLUMNS, math.nan))
            row["status"] = f"diverged at t = {res.t:.3g} s"
        else:
            row.update(task_metrics(res, task))
            row["status"] = "ok"
        rows.append(row)
    return rows


def _run_entries(entries, scens, config, models, sample, progress=None, executor=None):
    """Every entry × scenario × task: a long DataFrame of metrics (:data:`_RUN_COLUMNS`).

    ``models`` maps a model source to the :class:`ControllerModel` the entries of that source
    get on these scenarios' rig.
    """
    rows = []
    jobs = [(en, sc) for en in entries for sc in scens]
    for task_key in config.tasks:
        task = TASKS[task_key]
        for start in range(0, len(jobs), _BATCH):
            chunk = jobs[start:start + _BATCH]
            ctrls = [build(en.contender, config.pole, en.bandwidth, en.knob, models[en.model])
                     for en, _ in chunk]
            results = simulate_batch(
                ctrls, task.reference, task.duration, config.sample_rate,
                sensing=[sensing_for(config.sample_rate, sc.phase) for _, sc in chunk],
                errors="return", **batch_kwargs([sc.plant for _, sc in chunk]),
                **_batch_options(executor))
            rows += _rows(chunk, results, task, sample)
            if progress is not None:
                progress.add(len(chunk), f"{sample}: {task.label}, "
                             f"{CONDITIONS[chunk[0][1].condition].label}")
    return pd.DataFrame(rows, columns=list(_RUN_COLUMNS))


# -- 3. fronts ----------------------------------------------------------------------------------

def pareto_mask(error: Sequence[float], cost: Sequence[float]) -> np.ndarray:
    """Which points are on the Pareto front of (error, cost), both to be small.

    A point is on the front when no other point is at least as good in both and better in one.
    NaN points are never on it.

    Examples
    --------
    >>> pareto_mask([3.0, 2.0, 2.5, 1.0], [1.0, 2.0, 2.5, 4.0]).tolist()
    [True, True, False, True]
    """
    e = np.asarray(error, dtype=float)
    c = np.asarray(cost, dtype=float)
    ok = ~(np.isnan(e) | np.isnan(c))
    out = np.zeros(len(e), dtype=bool)
    for i in np.nonzero(ok)[0]:
        others = ok.copy()
        others[i] = False
        worse = (e[others] <= e[i]) & (c[others] <= c[i]) & ((e[others] < e[i])
                                                               | (c[others] < c[i]))
        out[i] = not worse.any()
    return out


def setting_stats(runs: pd.DataFrame) -> pd.DataFrame:
    """Per contender, setting, model, condition and task: the means over the scenarios.

    Columns: contender, bandwidth, knob, model, condition, task, ``error`` (mean of the task's
    error, each run floored at one encoder count [m]), ``noise`` and ``effort`` (means [V],
    floored at 1 mV), ``scenarios`` (runs), ``diverged`` (runs that did), and ``on_front_noise``
    / ``on_front_effort`` (on the contender's front for that model, rig and task; a setting
    that diverged anywhere is on no front).
    """
    keys = ["contender", "bandwidth", "knob", "model", "condition", "task"]
    frame = runs.assign(_ok=runs.status == "ok",
                        _e=np.maximum(runs.error.to_numpy(dtype=float), _COUNT),
                        _n=np.maximum(runs.noise.to_numpy(dtype=float), _COST_FLOOR),
                        _u=np.maximum(runs.effort.to_numpy(dtype=float), _COST_FLOOR))
    frame = frame.assign(_bad=~frame._ok)
    g = frame.groupby(keys, sort=False)
    stats = pd.DataFrame({"error": g._e.mean(), "noise": g._n.mean(), "effort": g._u.mean(),
                          "scenarios": g.size(), "diverged": g._bad.sum().astype(int)
                          }).reset_index()
    bad = stats.diverged > 0
    stats.loc[bad, ["error", "noise", "effort"]] = math.nan
    # each front within its (contender, model, rig, task) on plain arrays: one pass per group,
    # one column written (assigning group by group through .loc cost more than the fronts)
    groups = stats.groupby(["contender", "model", "condition", "task"], sort=False).indices
    error = stats.error.to_numpy(dtype=float)
    for axis in AXES:
        cost = stats[axis].to_numpy(dtype=float)
        on = np.zeros(len(stats), dtype=bool)
        for idx in groups.values():
            on[idx] = pareto_mask(error[idx], cost[idx])
        stats[f"on_front_{axis}"] = on
    return stats


# -- 4. the search ------------------------------------------------------------------------------

def _relative_spread(values):
    v = np.asarray(values, dtype=float)
    if np.isnan(v).any():  # some knob values diverge, others do not: that is an effect
        return math.inf if not np.isnan(v).all() else 0.0
    return float(v.max() / v.min() - 1.0)


def knob_effects(stats: pd.DataFrame, config: BenchmarkConfig) -> pd.DataFrame:
    """How much each contender's knob moves the results, per bandwidth of the initial grid.

    Parameters
    ----------
    stats : pandas.DataFrame
        :func:`setting_stats` of the tuning runs.

    Returns
    -------
    pandas.DataFrame
        contender, bandwidth, ``effect``: the largest relative change over the knob's grid of
        any task's mean error or noise (+inf if some knob values diverge and others do not),
        ``measurable`` (effect ≥ :data:`NO_EFFECT`).
    """
    rows = []
    for key in config.contenders:
        grid = CONTENDERS[key].knob_grid
        for bw in config.bandwidths:
            sub = stats[(stats.contender == key) & (stats.bandwidth == bw)
                        & stats.knob.isin(grid)]
            effect = 0.0
            for _, g in sub.groupby("task", sort=False):
                effect = max(effect, _relative_spread(g.error), _relative_spread(g.noise))
            rows.append(dict(contender=key, bandwidth=bw, effect=effect,
                             measurable=bool(effect >= NO_EFFECT)))
    return pd.DataFrame(rows)


def _outward(best, bws, knobs, c, knob_matters):
    """Settings one step beyond the searched edge at which ``best`` lies."""
    bw, k = float(best.bandwidth), float(best.knob)
    low, high = c.knob_bounds
    if bw == bws[-1]:
        yield (bw * 2.0, k), "beyond the largest bandwidth"
    if bw == bws[0]:
        yield (bw / 2.0, k), "below the smallest bandwidth"
    if knob_matters and k == knobs[-1] and k * c.knob_ratio <= high:
        yield (bw, k * c.knob_ratio), f"beyond the largest {c.knob}"
    if knob_matters and k == knobs[0] and k / c.knob_ratio > low:
        yield (bw, k / c.knob_ratio), f"below the smallest {c.knob}"


def _halfway(best, stats, evaluated):
    """Halfway (geometrically) in bandwidth from ``best`` towards its better-scoring neighbour."""
    bw, k = float(best.bandwidth), float(best.knob)
    scores = stats[stats.knob == k].groupby("bandwidth").error.mean()  # NaN: diverged
    above = [b for b in scores.index if b > bw]
    below = [b for b in scores.index if b < bw]
    options = ([min(above)] if above else []) + ([max(below)] if below else [])
    options.sort(key=lambda b: math.inf if math.isnan(scores[b]) else scores[b])
    for other in options:
        cand = (math.sqrt(bw * other), k)
        if cand not in evaluated:
            return cand
    return None


def _proposal(stats, c, knob_matters):
    """The next setting of one contender's search, and why (module docstring, item 4)."""
    evaluated = set(zip(stats.bandwidth.astype(float), stats.knob.astype(float)))
    bws = sorted({b for b, _ in evaluated})
    knobs = sorted({k for _, k in evaluated})
    votes: dict[tuple, int] = {}
    bests = []
    for _, g in stats.groupby("task", sort=False):
        ok = g.dropna(subset=["error"])
        if ok.empty:
            continue
        best = ok.sort_values(["error", "noise"], kind="stable").iloc[0]
        bests.append(best)
        for cand, why in _outward(best, bws, knobs, c, knob_matters):
            if cand not in evaluated:
                votes[(cand, why)] = votes.get((cand, why), 0) + 1
    if votes:
        (cand, why), _ = max(votes.items(), key=lambda kv: kv[1])
        return cand, f"a most accurate setting on the edge: one step {why}"
    for best in bests:
        cand = _halfway(best, stats, evaluated)
        if cand is not None:
            return cand, "halfway towards the most accurate setting's neighbour"
    bw = bws[0] / 2.0
    while (bw, c.knob_rule) in evaluated:
        bw /= 2.0
    return (bw, c.knob_rule), "one step quieter (nothing left to refine)"


def _initial_entries(config):
    return [_Entry(key, bw, knob) for key in config.contenders for bw in config.bandwidths
            for knob in CONTENDERS[key].knob_grid]


def search(config: BenchmarkConfig, identified: Mapping[str, Identified],
           progress: _Progress | None = None,
           executor: Any = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Tune every contender on the tuning scenarios with the same budget (module docstring, 4).

    The contenders use the model identified on the rig without effects.

    Returns
    -------
    (runs, log)
        The tuning runs (:data:`_RUN_COLUMNS`, sample "tuning"), and one row per setting run:
        contender, bandwidth, knob, round (0: the initial grid), why.
    """
    scens = scenarios(config, "tuning", "none")
    models = {"identified": identified["none"].model("identified")}
    entries = _initial_entries(config)
    runs = _run_entries(entries, scens, config, models, "tuning", progress, executor)
    log = [dict(contender=e.contender, bandwidth=e.bandwidth, knob=e.knob, round=0,
                why="initial grid") for e in entries]
    effects = knob_effects(setting_stats(runs), config)
    matters = effects.groupby("contender").measurable.any().to_dict()
    for rnd in range(1, config.budget - config.initial_grid + 1):
        stats = setting_stats(runs)
        new = []
        for key in config.contenders:
            (bw, knob), why = _proposal(stats[stats.contender == key], CONTENDERS[key],
                                        matters[key])
            new.append(_Entry(key, bw, knob))
            log.append(dict(contender=key, bandwidth=bw, knob=knob, round=rnd, why=why))
        runs = pd.concat([runs, _run_entries(new, scens, config, models, "tuning", progress,
                                             executor)], ignore_index=True)
    return runs, pd.DataFrame(log)


def _thinned(settings, noise, n):
    """At most ``n`` of ``settings``, evenly spaced in their order of ``noise`` (both ends
    kept)."""
    order = sorted(settings, key=lambda s: (noise.get(s, math.inf), s))
    if len(order) <= n:
        return order
    picks = sorted({int(round(i)) for i in np.linspace(0, len(order) - 1, n)})
    return [order[i] for i in picks]


def _most_accurate(stats, key):
    """Each task's most accurate setting of a contender in ``stats`` (ties: the quieter)."""
    out = set()
    for _, g in stats[stats.contender == key].groupby("task", sort=False):
        ok = g.dropna(subset=["error"])
        if not ok.empty:
            best = ok.sort_values(["error", "noise"], kind="stable").iloc[0]
            out.add((float(best.bandwidth), float(best.knob)))
    return out


def evaluation_settings(tuning: pd.DataFrame, config: BenchmarkConfig) -> list[tuple]:
    """The settings judged out of sample: ``config.evaluated`` per contender where it has as
    many (the same number for every contender).

    Always the rule's and each task's most accurate setting in sample; the rest of the number
    from the contender's other settings on any task's in-sample front (against noise or
    effort), evenly spaced from the quietest to the noisiest by the mean over tasks of
    log10 of the noise, so the front is judged along its whole length.

    Returns
    -------
    list of (contender, bandwidth, knob)
        In contender order, each contender's by bandwidth then knob.
    """
    stats = setting_stats(tuning)
    on = stats[stats.on_front_noise | stats.on_front_effort]
    logn = stats.assign(_l=np.log10(stats.noise)).groupby(
        ["contender", "bandwidth", "knob"])._l.mean()
    out = []
    for key in config.contenders:
        must = {(1.0, CONTENDERS[key].knob_rule)} | _most_accurate(stats, key)
        cands = {(float(b), float(k)) for b, k in
                 zip(on[on.contender == key].bandwidth, on[on.contender == key].knob)} - must
        noise = {(float(b), float(k)): float(v) for (c, b, k), v in logn.items() if c == key}
        room = max(0, config.evaluated - len(must))
        chosen = must | set(_thinned(cands, noise, room) if room else ())
        out += [(key, b, k) for b, k in sorted(chosen)]
    return out


def evaluate(config: BenchmarkConfig, identified: Mapping[str, Identified],
             settings: Sequence[tuple], progress: _Progress | None = None,
             executor: Any = None) -> pd.DataFrame:
    """The evaluation runs: every setting on every rig's evaluation scenarios.

    On the rig without effects every contender whose friction model matters runs with each
    model source of the configuration; on the other rigs all run with the model identified on
    that rig.
    """
    frames = []
    for condition in config.conditions:
        sources = config.models if condition == "none" else ("identified",)
        models = {src: identified[condition].model(src) for src in sources}
        entries = [_Entry(key, bw, knob, src) for key, bw, knob in settings for src in sources
                   if src == "identified" or CONTENDERS[key].uses_friction]
        frames.append(_run_entries(entries, scenarios(config, "evaluation", condition),
                                   config, models, "evaluation", progress, executor))
    return pd.concat(frames, ignore_index=True)
