"""Experiments of notebook 09: is model-based friction compensation worth it? (beyond the thesis)

Every function runs :mod:`frictionlib.benchmark` (which runs :func:`frictionlib.simulate_batch`)
or reads its result, and returns plain data for the notebook to print and plot. The tables
the notebook prints are :func:`frictionlib.benchmark.tables` of :func:`run_benchmark`'s
result — the same function and configuration as ``python -m frictionlib benchmark``.

Three classes of contender are compared (:data:`CLASSES`):

- *no friction model*: PD, PID with anti-windup, ADRC (the observer estimates whatever
  disturbance there is; it needs only m and K);
- *static model*: PD with Coulomb or Stribeck feed-forward (needs F_C, F_S, v_s, σ2);
- *LuGre observer*: the thesis's C-O-A-L and new controller (need all six LuGre
  parameters, and a control rate at which their Euler observer is stable).

A verdict between two classes on a task (:func:`verdicts`) compares their best members'
spreads over the encoder phases: one *wins* only if its worst phase beats the other's best
phase (the [min–max] ranges do not overlap); otherwise they are *as good*.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .. import benchmark as bm
from .. import text
from ..params import Cart, LuGre
from ..simulation import simulate, simulate_batch

if TYPE_CHECKING:
    from ..simulation import SimulationResult

__all__ = ["CONFIG", "CLASSES", "CLASS_OF", "run_benchmark", "tables", "contender_table",
           "linear_part_poles", "spread", "example_runs", "example_run", "robustness_ratios",
           "rate_table", "leaders", "verdicts", "costs", "costs_table",
           "discussion"]

#: The configuration of notebook 09 (the command line's default too).
CONFIG: bm.BenchmarkConfig = bm.STANDARD

#: Contender classes, in the order the discussion names them.
CLASSES: dict[str, tuple[str, ...]] = {
    "no friction model": ("pd", "pid", "adrc"),
    "static model": ("ff_coulomb_desired", "ff_coulomb_estimated", "ff_stribeck_desired",
                     "ff_stribeck_estimated"),
    "LuGre observer": ("coal", "df"),
}
#: Contender key → class.
CLASS_OF: dict[str, str] = {k: c for c, keys in CLASSES.items() for k in keys}


def run_benchmark(config: bm.BenchmarkConfig = CONFIG,
                  progress: Callable[[int, int, str], object] | None = None,
                  cache: bool = True) -> bm.BenchmarkResult:
    """:func:`frictionlib.benchmark.run` for notebook 09 (cached; see that module)."""
    return bm.run(config, progress=progress, cache=cache)


def tables(result: bm.BenchmarkResult) -> list[tuple[str, pd.DataFrame]]:
    """The printed tables, exactly :func:`frictionlib.benchmark.tables` (as the CLI prints)."""
    return bm.tables(result)


# -- the contenders and their rule ----------------------------------------------------------

def linear_part_poles(key: str, config: bm.BenchmarkConfig = CONFIG) -> np.ndarray:
    """Roots [1/s] of the characteristic polynomial of a rule-tuned contender's linear part.

    Computed from the built controller's gains (not from the rule's formulas): PD and
    feed-forward PD ``m s² + (β + k2) s + k1``; PID ``m s³ + (β + kd) s² + kp s + ki``;
    ADRC ``m s² + k2 s + k1`` and its observer's triple pole −ω_o; C-O-A-L
    ``m s² + k2 s + k1``; new controller ``m s² − β s − α`` (m = 2 kg, β = 4.6 N·s/m).

    Examples
    --------
    >>> np.round(linear_part_poles("pid"), 6)
    array([-10.+10.j, -10. +0.j, -10.-10.j])
    """
    from ..design import PD_MODEL_BETA as BETA
    m = Cart().m
    c = bm.build(key, config.pole, model=LuGre())
    if key == "pid":
        roots = np.roots([m, BETA + c.kd, c.kp, c.ki])
    elif key == "adrc":
        roots = np.concatenate([np.roots([m, c.k2, c.k1]), [-c.omega_o] * 3])
    elif key in ("coal",):
        roots = np.roots([m, c.k2, c.k1])
    elif key == "df":
        roots = np.roots([m, -c.beta, -c.alpha])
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

    Columns: controller, class, model it needs, rule gains, linear-part poles [1/s]
    (:func:`linear_part_poles`, computed from the gains), its own knob (rule value), the
    knob's search grid.
    """
    rows = []
    for key in config.contenders:
        c = bm.CONTENDERS[key]
        ctrl = bm.build(key, config.pole, model=LuGre())
        unit = f" {c.knob_unit}" if c.knob_unit else ""
        if c.knob_unit == "m/s":
            rule = f"{c.knob_rule * 1e3:g} mm/s"
            grid = ", ".join(f"{g * 1e3:g}" for g in c.knob_grid) + " mm/s"
        else:
            rule = f"{c.knob_rule:.3g}{unit}"
            grid = ", ".join(f"{g:.3g}" for g in c.knob_grid) + unit
        rows.append({"controller": c.label, "class": CLASS_OF[key], "needs": c.model,
                     "rule gains": _gains_text(ctrl),
                     "linear-part poles [1/s]": _poles_text(linear_part_poles(key, config)),
                     "own knob": f"{c.knob} = {rule}", "knob grid": grid})
    return pd.DataFrame(rows)


# -- numbers behind the tables, for figures -------------------------------------------------

def spread(result: bm.BenchmarkResult, task_key: str, metric: str | None = None,
           runs: pd.DataFrame | None = None) -> pd.DataFrame:
    """Median, min and max over phases of a metric per contender and variant (numbers).

    Columns: key, controller, variant, class, median, min, max, diverged (runs that did);
    units as :func:`frictionlib.benchmark.task_metrics` (m, s, V, %, fraction).
    """
    task = bm.TASKS[task_key]
    metric = task.primary if metric is None else metric
    runs = result.runs if runs is None else runs
    frame = runs[runs.task == task_key]
    rows = []
    for (key, variant), g in frame.groupby(["contender", "variant"], sort=False):
        ok = g[g.status == "ok"][metric].to_numpy(dtype=float)
        ok = ok[~np.isnan(ok)]
        rows.append({"key": key, "controller": bm._LABELS[key], "variant": variant,
                     "class": CLASS_OF.get(key, "LuGre observer"),
                     "median": float(np.median(ok)) if len(ok) else math.nan,
                     "min": float(np.min(ok)) if len(ok) else math.nan,
                     "max": float(np.max(ok)) if len(ok) else math.nan,
                     "diverged": int((g.status != "ok").sum())})
    return pd.DataFrame(rows)


def _parameters(result, key, variant):
    if variant == "best-tuned" and result.search is not None:
        return result.best(key)
    if variant == "as published":
        return {"bandwidth": 1.0, "knob": None}
    return bm.rule_parameters(key)


def example_runs(result: bm.BenchmarkResult, task_key: str, keys: Sequence[str] | None = None,
                 variant: str = "best-tuned", phase: float = 0.5, case: str = "nominal",
                 rate: float | None = None) -> dict[str, SimulationResult]:
    """Full records of some contenders on one task, as the tables ran them (one phase).

    Returns
    -------
    dict
        controller label → :class:`~frictionlib.simulation.SimulationResult` (a
        :class:`~frictionlib.simulation.SimulationError` if that run diverged).
    """
    cfg = result.config
    keys = list(cfg.contenders) if keys is None else list(keys)
    task = bm.TASKS[task_key]
    rate = cfg.sample_rate if rate is None else rate
    plant = bm.MISMATCHES[case]
    ctrls = []
    for key in keys:
        p = _parameters(result, key, variant)
        name = "published_coal" if variant == "as published" else key
        ctrls.append(bm.build(name, cfg.pole, p["bandwidth"], p["knob"], LuGre(), Cart()))
    runs = simulate_batch(ctrls, task.reference, task.duration, rate,
                          sensing=[bm.sensing_for(rate, phase)] * len(ctrls), friction=LuGre(),
                          cart=Cart(m=plant.plant_mass), plant_friction=plant.plant_friction,
                          errors="return")
    return {bm._LABELS[k]: r for k, r in zip(keys, runs)}


def example_run(result: bm.BenchmarkResult, task_key: str, key: str, variant: str = "rule-tuned",
                case: str = "nominal", phase: float = 0.5) -> SimulationResult:
    """One record (the panel's): contender ``key`` on ``task_key`` in plant ``case``."""
    cfg = result.config if result is not None else CONFIG
    task = bm.TASKS[task_key]
    p = _parameters(result, key, variant) if result is not None else bm.rule_parameters(key)
    plant = bm.MISMATCHES[case]
    ctrl = bm.build(key, cfg.pole, p["bandwidth"], p["knob"], LuGre(), Cart())
    return simulate(ctrl, task.reference, task.duration, cfg.sample_rate,
                    sensing=bm.sensing_for(cfg.sample_rate, phase), friction=LuGre(),
                    cart=Cart(m=plant.plant_mass), plant_friction=plant.plant_friction)


def _sweep_variant(result):
    return "best-tuned" if result.search is not None else "rule-tuned"


def _nominal_at_robust_phases(result):
    phases = set(result.config.robust_phase_list)
    return result.runs[result.runs.phase.isin(phases)]


def robustness_ratios(result: bm.BenchmarkResult, task_key: str) -> pd.DataFrame:
    """Median primary error in each plant case ÷ the nominal one (same phases), per contender.

    Index: controller label; columns: the cases' labels. 1 = unchanged, 2 = doubled;
    +inf where every run of the case diverged (diverged phases are left out otherwise).
    """
    task = bm.TASKS[task_key]
    var = _sweep_variant(result)
    nominal = _nominal_at_robust_phases(result)
    rob = result.robustness
    if rob is None:
        raise ValueError("robustness_ratios: the result has no robustness runs (run the "
                         "benchmark with BenchmarkConfig(robustness=True))")
    out = {}
    for key in result.config.contenders:
        base = nominal[(nominal.task == task_key) & (nominal.contender == key)
                       & (nominal.variant == var)]
        ref = _median_ok(base, task.primary)
        row = {}
        for case in result.config.mismatches:
            if case == "nominal":
                continue
            g = rob[(rob.task == task_key) & (rob.contender == key) & (rob.case == case)
                    & (rob.rate == result.config.sample_rate)]
            row[bm.MISMATCHES[case].label] = _median_ok(g, task.primary) / ref
        out[bm._LABELS[key]] = row
    return pd.DataFrame.from_dict(out, orient="index")


def _median_ok(frame, metric):
    """Median of a metric over the runs that finished; +inf if none did, NaN if none ran."""
    if frame.empty:
        return math.nan
    ok = frame[frame.status == "ok"][metric].to_numpy(dtype=float)
    return float(np.median(ok)) if len(ok) else math.inf


def rate_table(result: bm.BenchmarkResult, task_key: str) -> pd.DataFrame:
    """Median primary error [SI] per contender and control rate (nominal plant).

    Index: controller label; columns: rates [Hz] (NaN where a contender was not run;
    +inf where every phase diverged).
    """
    task = bm.TASKS[task_key]
    var = _sweep_variant(result)
    frames = [_nominal_at_robust_phases(result), result.robustness]
    allruns = pd.concat(frames, ignore_index=True)
    allruns = allruns[(allruns.task == task_key) & (allruns.case == "nominal")
                      & (allruns.variant == var)]
    rates = sorted(set(allruns.rate))
    out = {}
    for key in result.config.contenders:
        row = {}
        for rate in rates:
            g = allruns[(allruns.contender == key) & (allruns.rate == rate)]
            ok = g[g.status == "ok"][task.primary].to_numpy(dtype=float)
            row[rate] = (math.nan if g.empty else math.inf if len(ok) == 0
                         else float(np.median(ok)))
        out[bm._LABELS[key]] = row
    return pd.DataFrame.from_dict(out, orient="index")


# -- the discussion's numbers ---------------------------------------------------------------

def _best_of(sp, keys, variant):
    g = sp[sp.key.isin(keys) & (sp.variant == variant)].dropna(subset=["median"])
    return None if g.empty else g.sort_values(["median", "max"]).iloc[0]


def leaders(result: bm.BenchmarkResult, task_key: str,
            variant: str = "best-tuned") -> dict[str, str]:
    """{class: contender key} of the best member of each class on a task (by the median).

    Ties by the worst phase; a class without a finished run is left out.
    """
    if variant == "best-tuned" and result.search is None:
        variant = "rule-tuned"
    sp = spread(result, task_key)
    out = {}
    for cls, keys in CLASSES.items():
        b = _best_of(sp, keys, variant)
        if b is not None:
            out[cls] = b.key
    return out


def verdicts(result: bm.BenchmarkResult, variant: str = "best-tuned") -> pd.DataFrame:
    """Per task: the best member of each class and who wins, by non-overlapping spreads.

    Columns: task, primary (metric label), then per class ``<class>`` (best controller),
    ``<class> median``/``min``/``max`` [SI], and ``static vs none``, ``LuGre vs none``:
    "static model wins", "no friction model wins" or "as good (spreads overlap)" etc.
    """
    if variant == "best-tuned" and result.search is None:
        variant = "rule-tuned"
    rows = []
    for task_key in result.config.tasks:
        task = bm.TASKS[task_key]
        sp = spread(result, task_key)
        row = {"task": task.label, "primary": bm.METRICS[task.primary][0]}
        best = {}
        for cls, keys in CLASSES.items():
            b = _best_of(sp, keys, variant)
            best[cls] = b
            row[cls] = "—" if b is None else b.controller
            for stat in ("median", "min", "max"):
                row[f"{cls} {stat}"] = math.nan if b is None else float(b[stat])
        for cls, label in (("static model", "static vs none"),
                           ("LuGre observer", "LuGre vs none")):
            a, n = best[cls], best["no friction model"]
            if a is None or n is None:
                row[label] = "—"
            elif a["max"] < n["min"]:
                row[label] = f"{cls} wins"
            elif n["max"] < a["min"]:
                row[label] = "no friction model wins"
            else:
                row[label] = "as good (spreads overlap)"
        rows.append(row)
    return pd.DataFrame(rows)


def _median_metric(frame, key, task_key, metric):
    g = frame[(frame.contender == key) & (frame.task == task_key) & (frame.status == "ok")]
    return float(np.median(g[metric])) if len(g) else math.nan


def costs_table(result: bm.BenchmarkResult) -> pd.DataFrame:
    """:func:`costs` as text for printing (ratios via :func:`frictionlib.text.ratio_text`)."""
    c = costs(result)
    out = pd.DataFrame(index=c.index)
    out["class"], out["needs"] = c["class"], c["model"]
    names = {"noise_ratio": "noise ÷ best-tuned PID's",
             "rate_ratio": f"error at {min(result.config.rates):g} Hz ÷ at "
                           f"{result.config.sample_rate:g} Hz",
             "mismatch_ratio": "worst friction-mismatch error ÷ nominal"}
    for col, title in names.items():
        if col in c:
            out[title] = [text.ratio_text(v) for v in c[col]]
    out.attrs.update(c.attrs)
    return out


def costs(result: bm.BenchmarkResult) -> pd.DataFrame:
    """What each class pays, as numbers per class's best-tuned members.

    Returns
    -------
    pandas.DataFrame
        Index: contender label; columns ``class``, ``noise_ratio`` (median voltage noise on
        the sine ÷ the best-tuned PID's), ``rate_ratio`` (sine RMS error at the lowest rate
        of the sweep ÷ at the main rate; +inf if it diverged), ``mismatch_ratio`` (the
        worst of friction ×0.8, ×1.2 and directional: sine RMS error ÷ nominal), ``model``
        (what it must know).
    """
    var = _sweep_variant(result)
    runs = result.runs[result.runs.variant == var]
    task = "sine" if "sine" in result.config.tasks else result.config.tasks[0]
    primary = bm.TASKS[task].primary
    ref_noise = _median_metric(runs, "pid", task, "noise") if "pid" in \
        result.config.contenders else math.nan
    rates = rate_table(result, task) if result.robustness is not None else None
    ratios = robustness_ratios(result, task) if result.robustness is not None else None
    low = min(result.config.rates) if result.robustness is not None else None
    rows = {}
    for key in result.config.contenders:
        label = bm._LABELS[key]
        row = {"class": CLASS_OF[key], "model": bm.CONTENDERS[key].model,
               "noise_ratio": _median_metric(runs, key, task, "noise") / ref_noise}
        if rates is not None and ratios is not None:
            main = rates.loc[label, result.config.sample_rate]
            row["rate_ratio"] = rates.loc[label, low] / main
            friction_cases = [bm.MISMATCHES[c].label for c in
                              ("friction_0.8", "friction_1.2", "directional")
                              if c in result.config.mismatches]
            row["mismatch_ratio"] = float(ratios.loc[label, friction_cases].max()) \
                if friction_cases else math.nan
        rows[label] = row
    out = pd.DataFrame.from_dict(rows, orient="index")
    out.attrs["task"], out.attrs["metric"] = task, primary
    return out


def discussion(result: bm.BenchmarkResult) -> list[str]:
    """The closing discussion as sentences, every number taken from ``result``.

    Returns
    -------
    list of str
    """
    lines = []
    v = verdicts(result)
    variant = _sweep_variant(result)       # the variant verdicts() judged
    scale = {"regulation": (1.0, "% of the step"), "tracking": (1e3, "mm")}
    for _, row in v.iterrows():
        task = next(t for t in bm.TASKS.values() if t.label == row.task)
        k, unit = scale[task.kind]
        best = leaders(result, task.key)
        parts = []
        for cls in CLASSES:
            if cls in best:
                runs = result.runs
                g = runs[(runs.task == task.key) & (runs.contender == best[cls])
                         & (runs.variant == variant)]
                cell = text.spread_text(
                    g[task.primary].to_numpy(dtype=float), unit=unit, scale=k,
                    missing=text.DASH, excluded={"diverged": (g.status != "ok").to_numpy()})
                parts.append(f"{cls}: {row[cls]} {cell}")
        lines.append(f"{row.task} ({row.primary}, best-tuned, median [min–max] over "
                     f"{result.config.phases} phases) — " + "; ".join(parts)
                     + f". Static model against none: {row['static vs none']}; "
                     f"LuGre observer against none: {row['LuGre vs none']}.")
    if result.robustness is not None:
        c = costs(result)
        task = bm.TASKS[c.attrs["task"]].label
        low = min(result.config.rates)
        for cls, keys in CLASSES.items():
            labels = [bm._LABELS[k] for k in keys if k in result.config.contenders]
            if not labels:
                continue
            sub = c.loc[labels]
            worst_rate = sub.rate_ratio.max()
            rate_text = ("at least one diverges" if worst_rate == math.inf else
                         f"up to {text.ratio_text(worst_rate)} its error at "
                         f"{result.config.sample_rate:g} Hz")
            lines.append(
                f"Cost, {cls} ({', '.join(labels)}; {task}): needs {sub.model.iloc[0]}; "
                f"voltage noise {text.ratio_text(sub.noise_ratio.min())}–"
                f"{text.ratio_text(sub.noise_ratio.max())} the best-tuned PID's; at {low:g} Hz "
                f"{rate_text}; with the plant's friction ±20 % or direction-dependent, up "
                f"to {text.ratio_text(sub.mismatch_ratio.max())} its nominal error.")
    return lines
