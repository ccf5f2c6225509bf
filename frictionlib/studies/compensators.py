"""Experiments of notebook 09: is model-based friction compensation worth it? (beyond the thesis)

Every function runs :mod:`frictionlib.benchmark` (which runs :func:`frictionlib.simulate_batch`)
or reads its result, and returns plain data for the notebook to print and plot. The tables
the notebook prints are :func:`frictionlib.benchmark.tables` of :func:`run_benchmark`'s
result — the same function and configuration as ``python -m frictionlib benchmark``.

Three classes of contender are compared (:data:`CLASSES`, from
:func:`frictionlib.benchmark.contender_classes`):

- *no friction model*: PD, PID with anti-windup, ADRC (the observer estimates whatever
  disturbance there is; it needs only m and K);
- *static model*: PD with Coulomb or Stribeck feed-forward (F_C, F_S, v_s, σ2);
- *LuGre observer*: the thesis's C-O-A-L and new controller (all six LuGre parameters).

Each is given the model that :func:`frictionlib.benchmark.identify_condition` identifies on the
rig, tuned on the tuning scenarios and judged on the evaluation scenarios over the whole Pareto
front of error against control noise (:func:`frictionlib.benchmark.compare`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import benchmark as bm
from .. import text
from ..distributions import batch_kwargs
from ..simulation import simulate

if TYPE_CHECKING:
    from ..simulation import SimulationResult

__all__ = ["CONFIG", "CLASSES", "CLASS_OF", "run_benchmark", "tables", "contender_table",
           "linear_part_poles", "front_points", "class_curve", "most_accurate", "example_run",
           "discussion"]

#: The configuration of notebook 09 (the command line's default too).
CONFIG: bm.BenchmarkConfig = bm.STANDARD

#: Contender classes, in the order the discussion names them.
CLASSES: dict[str, tuple[str, ...]] = bm.contender_classes()
#: Contender key → class.
CLASS_OF: dict[str, str] = {k: c for c, keys in CLASSES.items() for k in keys}


def run_benchmark(config: bm.BenchmarkConfig = CONFIG,
                  progress: Callable[[int, int, str], object] | None = None,
                  cache: bool = True, executor: Any = None) -> bm.BenchmarkResult:
    """:func:`frictionlib.benchmark.run` for notebook 09 (cached; see that module).

    ``executor`` is passed on to :func:`frictionlib.simulate_batch` only when not None.
    """
    return bm.run(config, progress=progress, cache=cache, executor=executor)


def tables(result: bm.BenchmarkResult) -> list[tuple[str, pd.DataFrame]]:
    """The printed tables, exactly :func:`frictionlib.benchmark.tables` (as the CLI prints)."""
    return bm.tables(result)


# -- the contenders and their rule ----------------------------------------------------------

def linear_part_poles(key: str, config: bm.BenchmarkConfig = CONFIG) -> np.ndarray:
    """Roots [1/s] of the characteristic polynomial of a rule-tuned contender's linear part.

    Computed from the controller built with the thesis's model (m = 2 kg, β = σ2 = 4.6 N·s/m),
    not from the rule's formulas: PD and feed-forward PD ``m s² + (β + k2) s + k1``; PID
    ``m s³ + (β + kd) s² + kp s + ki``; ADRC ``m s² + k2 s + k1`` and its observer's triple
    pole −ω_o; C-O-A-L ``m s² + k2 s + k1``; new controller ``m s² − β s − α``; LQI
    ``m s³ + k2 s² + k1 s + ki``.

    Examples
    --------
    >>> np.round(linear_part_poles("pid"), 6)
    array([-10.+10.j, -10. +0.j, -10.-10.j])
    """
    from ..design import PD_MODEL_BETA as BETA
    m = 2.0
    c = bm.build(key, config.pole)
    if key == "pid":
        roots = np.roots([m, BETA + c.kd, c.kp, c.ki])
    elif key == "adrc":
        roots = np.concatenate([np.roots([m, c.k2, c.k1]), [-c.omega_o] * 3])
    elif key == "coal":
        roots = np.roots([m, c.k2, c.k1])
    elif key == "df":
        roots = np.roots([m, -c.beta, -c.alpha])
    elif key == "lqi":  # F̂ cancels the friction: m s³ + k2 s² + k1 s + ki (the LQI's optimum)
        roots = np.roots([m, c.k2, c.k1, c.ki])
    else:
        roots = np.roots([m, BETA + c.k2, c.k1])
    return np.array(sorted(roots, key=lambda z: (round(z.real, 9), -z.imag)))


def _poles_text(roots):
    parts, seen = [], []
    for z in roots:
        if any(abs(z - s) < 1e-9 for s in seen):
            continue
        same = sum(1 for w in roots if abs(w - z) < 1e-9)
        if abs(z.imag) < 1e-9:
            parts.append(f"{z.real:.4g}" + (f" (×{same})" if same > 1 else ""))
            seen.append(z)
        elif z.imag > 0:
            parts.append(f"{z.real:.4g} ± {z.imag:.4g}i")
            seen += [z, z.conjugate()]
    return ", ".join(parts)


def _gains_text(ctrl):
    names = [n for n in ctrl._numeric if n != "dead_band"]
    return ", ".join(f"{n} = {getattr(ctrl, n):.4g}" for n in names)


def contender_table(config: bm.BenchmarkConfig = CONFIG) -> pd.DataFrame:
    """Every contender by the tuning rule: class, what it must know, gains, linear poles.

    Columns: controller, class, needs, rule gains (with the thesis's model), linear-part poles
    [1/s] (:func:`linear_part_poles`, computed from the gains), its own knob (rule value) and
    the knob's initial grid.
    """
    rows = []
    for key in config.contenders:
        c = bm.CONTENDERS[key]
        grid = ", ".join(c.knob_text(g).split(" = ")[-1].replace(c.knob, "").strip()
                         for g in c.knob_grid)
        rows.append({"controller": c.label, "class": c.cls, "needs": c.needs,
                     "rule gains": _gains_text(bm.build(key, config.pole)),
                     "linear-part poles [1/s]": _poles_text(linear_part_poles(key, config)),
                     "own knob (rule)": c.knob_text(c.knob_rule), "knob grid": grid})
    return pd.DataFrame(rows)


# -- numbers behind the figures ---------------------------------------------------------------

def front_points(result: bm.BenchmarkResult, task: str, *, sample: str = "evaluation",
                 condition: str = "none", model: str = "identified",
                 axis: str = "noise") -> pd.DataFrame:
    """Every setting of every contender on a task, with its class and whether it is on the
    contender's front (numbers in SI: error [m], noise and effort [V]).

    Columns: key, controller, class, bandwidth, knob, error, noise, effort, on_front.
    """
    frames = []
    for key in result.config.contenders:
        f = bm.front(result, task, key, sample=sample, condition=condition, model=model,
                     axis=axis)
        frames.append(f.assign(key=key, controller=bm.CONTENDERS[key].label,
                               **{"class": CLASS_OF[key]}))
    cols = ["key", "controller", "class", "bandwidth", "knob", "error", "noise", "effort",
            "on_front"]
    return pd.concat(frames, ignore_index=True)[cols] if frames else pd.DataFrame(columns=cols)


def class_curve(result: bm.BenchmarkResult, task: str, cls: str, *,
                sample: str = "evaluation", condition: str = "none", model: str = "identified",
                axis: str = "noise") -> pd.DataFrame:
    """The envelope of a class's fronts: its best mean error at each cost level (a staircase).

    Returns
    -------
    pandas.DataFrame
        ``cost`` [V] ascending and ``error`` [m]: the most accurate setting of any member with
        a mean cost at most that (the front's corners; empty if every setting diverged).
    """
    pts = front_points(result, task, sample=sample, condition=condition, model=model,
                       axis=axis)
    pts = pts[(pts["class"] == cls)].dropna(subset=["error", axis])
    pts = pts.sort_values([axis, "error"], kind="stable")
    rows, best = [], math.inf
    for cost, err in zip(pts[axis], pts.error):
        if err < best:
            best = float(err)
            rows.append({"cost": float(cost), "error": best})
    return pd.DataFrame(rows, columns=["cost", "error"])


def most_accurate(result: bm.BenchmarkResult, task: str, key: str) -> dict[str, float]:
    """``{"bandwidth", "knob"}`` of a contender's most accurate setting on a task in sample
    (the tuning runs); the rule's parameters if every setting diverged."""
    stats = result.stats("tuning")
    sub = stats[(stats.contender == key) & (stats.task == task)].dropna(subset=["error"])
    if sub.empty:
        return bm.rule_parameters(key)
    best = sub.sort_values(["error", "noise"], kind="stable").iloc[0]
    return {"bandwidth": float(best.bandwidth), "knob": float(best.knob)}


def example_run(result: bm.BenchmarkResult | None, task: str, key: str,
                tuning: str = "rule", condition: str = "none",
                scenario: int = 0) -> SimulationResult:
    """One evaluation run (the panel's): contender ``key`` on ``task`` on a rig's scenario.

    ``tuning`` is ``"rule"`` or ``"most accurate"`` (:func:`most_accurate`); the contender
    gets the model identified on that rig (the thesis's model without a result), the plant is
    the rig's evaluation scenario ``scenario`` — the same run as the benchmark's.
    """
    cfg = result.config if result is not None else CONFIG
    if task not in cfg.tasks or key not in cfg.contenders or condition not in cfg.conditions:
        raise ValueError(f"example_run: task {task!r}, contender {key!r}, rig {condition!r}: "
                         f"expected a task of {', '.join(cfg.tasks)}, a contender of "
                         f"{', '.join(cfg.contenders)} and a rig of {', '.join(cfg.conditions)}")
    if tuning not in ("rule", "most accurate"):
        raise ValueError(f"example_run: tuning {tuning!r}: expected 'rule' or 'most accurate'")
    p = (most_accurate(result, task, key) if tuning == "most accurate" and result is not None
         else bm.rule_parameters(key))
    model = result.identified[condition].model("identified") if result is not None else None
    sc = bm.scenarios(cfg, "evaluation", condition)[scenario]
    ctrl = bm.build(key, cfg.pole, p["bandwidth"], p["knob"], model)
    t = bm.TASKS[task]
    kwargs = batch_kwargs([sc.plant])
    return simulate(ctrl, t.reference, t.duration, cfg.sample_rate,
                    sensing=bm.sensing_for(cfg.sample_rate, sc.phase),
                    **{k: v[0] for k, v in kwargs.items()})


# -- the discussion's numbers ---------------------------------------------------------------

def _class_pairs(config):
    classes = list(bm.contender_classes(config.contenders))
    return [(c, classes[0]) for c in classes[1:]]


def discussion(result: bm.BenchmarkResult) -> list[str]:
    """The closing discussion as sentences, every number taken from ``result``.

    Per task: each model-based class against the model-free one out of sample (identified
    models), with the true model beside it, and the rigs that change the verdict.

    Returns
    -------
    list of str
    """
    cfg = result.config
    lines = []
    for task in cfg.tasks:
        label = bm.TASKS[task].label
        parts = []
        for a, b in _class_pairs(cfg):
            c = bm.compare(result, task, a, b)
            part = f"{a} against {b}: {c.verdict} (error ratio {c.ratio_text()} where the " \
                   f"control noise is {c.range_text()})"
            if "true" in cfg.models:
                t = bm.compare(result, task, a, b, model="true")
                part += f"; with the true friction: {t.verdict} ({t.ratio_text()})"
            changed = [bm.CONDITIONS[k].label for k in cfg.conditions[1:]
                       if bm.compare(result, task, a, b, condition=k).winner != c.winner]
            if changed:
                part += f"; the verdict changes on the rigs with {', '.join(changed)}"
            parts.append(part)
        lines.append(f"{label} — " + "; ".join(parts) + ".")
    ratios = bm.in_out(result).ratio.dropna()
    if len(ratios):
        lines.append(f"The search's optimism: a contender's most accurate in-sample setting "
                     f"errs {text.ratio_text(ratios.min())} to {text.ratio_text(ratios.max())} "
                     "its in-sample error on the evaluation scenarios.")
    return lines
