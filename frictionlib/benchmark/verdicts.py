"""Fronts and verdicts: does one front dominate another? (item 3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import text
from ._common import _COST_FLOOR, _COUNT, _GRID, _choice
from .contenders import CONTENDERS, class_members
from .runner import BenchmarkResult
from .tasks import AXES, METRICS
from .tuning import pareto_mask

# -- 3. fronts and verdicts ---------------------------------------------------------------------

def _check_view(result, task, condition, model, axis, sample):
    cfg = result.config
    _choice("benchmark", "task", task, cfg.tasks)
    _choice("benchmark", "rig (condition)", condition, cfg.conditions)
    _choice("benchmark", "model source", model, cfg.models)
    _choice("benchmark", "axis", axis, AXES)
    _choice("benchmark", "sample", sample, ("tuning", "evaluation"))
    if sample == "tuning" and (condition, model) != ("none", "identified"):
        raise ValueError("benchmark: the tuning runs exist on the rig 'none' with the "
                         "'identified' model only")
    if condition != "none" and model != "identified":
        raise ValueError(f"benchmark: on the rig {condition!r} the contenders ran with the "
                         "'identified' model only")


def _select(frame, keys, task, condition, model):
    """Rows of ``keys`` on one task and rig with a model source (a contender whose friction
    model does not matter ran with the identified model only, and stands for every source)."""
    sel = frame[(frame.task == task) & (frame.condition == condition)
                & frame.contender.isin(list(keys))]
    uses = sel.contender.map(lambda k: CONTENDERS[k].uses_friction)
    return sel[(sel.model == model) | (~uses & (sel.model == "identified"))]


def front(result: BenchmarkResult, task: str, contender: str, *, sample: str = "evaluation",
          condition: str = "none", model: str = "identified",
          axis: str = "noise") -> pd.DataFrame:
    """Every setting of a contender on a task with its means, and which are on its front.

    Returns
    -------
    pandas.DataFrame
        :func:`setting_stats` rows, sorted by the cost ``axis``, with ``on_front`` (the front of
        error against that axis).
    """
    _check_view(result, task, condition, model, axis, sample)
    _choice("front", "contender", contender, result.config.contenders)
    rows = _select(result.stats(sample), (contender,), task, condition, model)
    rows = rows.assign(on_front=rows[f"on_front_{axis}"])
    return rows.sort_values([axis, "error"], kind="stable").reset_index(drop=True)


def searched_range(result: BenchmarkResult, task: str, *, sample: str = "evaluation",
                   condition: str = "none", model: str = "identified",
                   axis: str = "noise") -> tuple[float, float]:
    """(lowest, highest) mean cost [V] of any setting that did not diverge, over every
    contender on a task: the range a Pareto range must lie in."""
    _check_view(result, task, condition, model, axis, sample)
    rows = _select(result.stats(sample), result.config.contenders, task, condition, model)
    costs = rows[axis].dropna()
    if costs.empty:
        return (math.nan, math.nan)
    return (float(costs.min()), float(costs.max()))


def _matrix(runs, keys, task, condition, model, axis):
    """(labels, E, C): per setting of ``keys`` that never diverged, its floored error [m] and
    cost [V] in each scenario (rows: settings, columns: scenarios)."""
    sel = _select(runs, keys, task, condition, model)
    labels, E, C = [], [], []
    for (key, bw, knob), g in sel.groupby(["contender", "bandwidth", "knob"], sort=False):
        if (g.status != "ok").any():
            continue
        g = g.sort_values("scenario")
        labels.append((key, float(bw), float(knob)))
        E.append(np.maximum(g.error.to_numpy(dtype=float), _COUNT))
        C.append(np.maximum(g[AXES[axis]].to_numpy(dtype=float), _COST_FLOOR))
    if not labels:
        return labels, np.empty((0, 0)), np.empty((0, 0))
    return labels, np.array(E), np.array(C)


def _curves(E, C, idx, grid):
    """E(n) = min{mean error of a setting with mean cost ≤ n} per resample (rows of ``idx``)
    and cost level n of ``grid``: shape (resamples, levels).

    Which settings are admitted at a level is decided by their mean cost over all the
    scenarios (row 0 of ``idx``), the same in every resample: the bootstrap resamples the errors
    of a fixed set of settings, so a level inside a front's span always has a setting (a
    resampled cost could push a front's quietest setting past the level and leave none).
    """
    Em = E[:, idx].mean(axis=2)
    Cm = C.mean(axis=1)
    ok = Cm[:, None] <= grid[None, :] * (1.0 + 1e-12)
    return np.where(ok[:, None, :], Em[:, :, None], np.inf).min(axis=0)


def _front_span(E, C):
    e, c = E.mean(axis=1), C.mean(axis=1)
    on = pareto_mask(e, c)
    return float(c[on].min()), float(c[on].max())


@dataclass(frozen=True)
class Comparison:
    """The verdict between two contenders (or classes) on one task (:func:`compare`).

    Attributes
    ----------
    task, a, b, axis, condition, model, sample : str
    low, high : float
        The range of the cost axis compared [V] (NaN: there was none).
    winner : str or None
        ``a`` or ``b`` where one dominates over the whole range, else None.
    verdict : str
        The sentence.
    ratio, ratio_low, ratio_high : float
        Geometric mean over the range of E_a(n)/E_b(n) on the evaluation scenarios, and its 95 %
        bootstrap interval (< 1: a's error is smaller).
    share_a, share_b : float
        Shares of the range where a (b) is better beyond the bootstrap interval.
    """

    task: str
    a: str
    b: str
    axis: str
    condition: str
    model: str
    sample: str
    low: float
    high: float
    winner: str | None
    verdict: str
    ratio: float
    ratio_low: float
    ratio_high: float
    share_a: float
    share_b: float

    def ratio_text(self) -> str:
        """"0.62× [0.55–0.70]": a's error over b's with its interval ("—" without a range)."""
        if math.isnan(self.ratio):
            return text.DASH
        return f"{self.ratio:.2g}× [{self.ratio_low:.2g}–{self.ratio_high:.2g}]"

    def range_text(self) -> str:
        """The compared range of the cost axis as text, or why there is none."""
        if math.isnan(self.low):
            return text.DASH
        if self.high <= _COST_FLOOR * (1.0 + 1e-9):
            return "nil (u constant over the window)"
        return f"{self.low:.2g}–{self.high:.2g} V"


def _name(name):
    return CONTENDERS[name].label if name in CONTENDERS else name


def _no_comparison(base, why):
    nan = math.nan
    return Comparison(**base, low=nan, high=nan, winner=None, verdict=why, ratio=nan,
                      ratio_low=nan, ratio_high=nan, share_a=nan, share_b=nan)


def _verdict_sentence(a, b, share_a, share_b, at_floor):
    if at_floor:
        return "as good: both at the one-count floor"
    if share_a == 1.0:
        return f"{_name(a)} better over the whole range"
    if share_b == 1.0:
        return f"{_name(b)} better over the whole range"
    if share_a == 0.0 and share_b == 0.0:
        return "neither dominates (the intervals overlap everywhere)"
    return (f"neither dominates: {_name(a)} better on {100 * share_a:.0f} % of the range, "
            f"{_name(b)} on {100 * share_b:.0f} %")


def _resolve_range(result, task, view, spans, cost_range):
    lo_s, hi_s = searched_range(result, task, **view)
    if cost_range is not None:
        lo, hi = (float(v) for v in cost_range)
        if not (lo_s * (1 - 1e-9) <= lo <= hi <= hi_s * (1 + 1e-9)):
            raise ValueError(f"compare: the Pareto range {lo:.3g}–{hi:.3g} V lies outside the "
                             f"searched one on {task!r} ({view['axis']}: {lo_s:.3g}–{hi_s:.3g} "
                             "V); choose a range inside it")
    else:
        lo, hi = lo_s, hi_s
    return max(lo, spans[0][0], spans[1][0]), min(hi, spans[0][1], spans[1][1])


def compare(result: BenchmarkResult, task: str, a: str, b: str, *, sample: str = "evaluation",
            condition: str = "none", model: str = "identified", axis: str = "noise",
            cost_range: tuple[float, float] | None = None) -> Comparison:
    """Does one front dominate the other over a range of the cost axis? (module docstring, 3)

    Parameters
    ----------
    result : BenchmarkResult
    task : str
    a, b : str
        Contender keys, or class names (:func:`contender_classes`: the envelope of the class's
        members' settings).
    sample : {"evaluation", "tuning"}
        Out of sample (default) or in sample.
    condition, model, axis : str
        The rig, the model source and the cost axis (:data:`AXES`).
    cost_range : (float, float), optional
        The range of the cost axis [V]; it must lie inside :func:`searched_range` (else
        ValueError), and is narrowed to where both fronts have points. Default: all of that.

    Returns
    -------
    Comparison
    """
    view = dict(sample=sample, condition=condition, model=model, axis=axis)
    _check_view(result, task, condition, model, axis, sample)
    base = dict(task=task, a=a, b=b, **view)
    memo = result.__dict__.setdefault("_comparisons", {})
    key = (task, a, b, sample, condition, model, axis,
           None if cost_range is None else tuple(float(v) for v in cost_range))
    if key not in memo:  # the tables and the notebook ask for the same verdicts again
        memo[key] = _compare(result, base, view, a, b, cost_range)
    return memo[key]


def _matrices(result, names, task, sample, condition, model, axis):
    """:func:`_matrix` of each of ``names`` (kept on the result: every verdict of a task and
    view reuses them)."""
    memo = result.__dict__.setdefault("_matrices", {})
    out = []
    for n in names:
        key = (n, task, sample, condition, model, axis)
        if key not in memo:
            memo[key] = _matrix(result.runs(sample), class_members(result.config, n), task,
                                condition, model, axis)
        out.append(memo[key])
    return out


def _compare(result, base, view, a, b, cost_range):
    task, condition, model, axis = base["task"], view["condition"], view["model"], view["axis"]
    mats = _matrices(result, (a, b), task, view["sample"], condition, model, axis)
    for n, (labels, _, _) in zip((a, b), mats):
        if not labels:
            return _no_comparison(base, f"{text.DASH} (every setting of {_name(n)} diverged)")
    spans = [_front_span(E, C) for _, E, C in mats]
    lo, hi = _resolve_range(result, task, view, spans, cost_range)
    if lo > hi:
        return _no_comparison(base, "no common range: the fronts do not overlap in "
                                    f"{METRICS[AXES[axis]][0]}")
    grid = np.geomspace(lo, hi, _GRID) if hi > lo else np.array([lo])
    n = mats[0][1].shape[1]
    rng = np.random.default_rng(result.config.seed)
    idx = np.vstack([np.arange(n)[None, :], rng.integers(0, n, (result.config.bootstrap, n))])
    ca, cb = (_curves(E, C, idx, grid) for _, E, C in mats)
    # the range lies inside both fronts' spans, so every level has a setting of each (finite)
    r = np.log10(ca / cb)
    lo_ci, hi_ci = np.percentile(r[1:], [2.5, 97.5], axis=0)
    share_a, share_b = float(np.mean(hi_ci < 0.0)), float(np.mean(lo_ci > 0.0))
    mean_r = r.mean(axis=1)
    at_floor = bool(np.all(ca[0] <= _COUNT * (1 + 1e-9)) and np.all(cb[0] <= _COUNT * (1 + 1e-9)))
    winner = a if share_a == 1.0 and not at_floor else b if share_b == 1.0 and not at_floor \
        else None
    q_lo, q_hi = np.percentile(mean_r[1:], [2.5, 97.5])
    return Comparison(**base, low=float(lo), high=float(hi), winner=winner,
                      verdict=_verdict_sentence(a, b, share_a, share_b, at_floor),
                      ratio=float(10 ** mean_r[0]), ratio_low=float(10 ** q_lo),
                      ratio_high=float(10 ** q_hi), share_a=share_a, share_b=share_b)
