"""Panel of notebook 09 (the compensator benchmark, beyond the thesis).

- :func:`benchmark_panel`: pick a task, a controller, its tuning (the rule or its most accurate
  setting in sample) and the rig; one evaluation run (scenario 1 of the rig: its encoder phase
  and drawn plant) with the model identified on that rig, showing the position, the error and
  the voltage, and the metrics of that run beside the same setting's mean over the evaluation
  scenarios where the benchmark judged it.
- :func:`progress_bar`: the progress bar of the benchmark cell.
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np

from .. import benchmark as bm
from ..benchmark import BenchmarkResult
from ..simulation import SimulationError
from ..studies import compensators as study
from ..widgets import PAGE_WIDTH_IN, LivePlot, choice, panel
from ._controls import PanelPair
from .future_work import progress_bar

__all__ = ["benchmark_panel", "DEFAULTS", "progress_bar"]

#: Defaults of :func:`benchmark_panel`: the 1 cm step, PID, the rule, the rig without effects.
DEFAULTS = dict(task="step_1cm", controller="pid", tuning="rule", rig="none")
_TUNINGS = ("rule", "most accurate")
#: Metrics shown per kind of task.
_SHOWN = {"regulation": ("error", "settling_time", "noise", "saturation"),
          "tracking": ("error", "reversal_error", "noise", "saturation")}


def _dropdown(description, options, value):
    # the default where the result has it, else its first (a smaller configuration)
    value = value if value in [v for _, v in options] else options[0][1]
    return widgets.Dropdown(options=options, value=value, description=description,
                            style=dict(description_width="initial"),
                            layout=widgets.Layout(width="420px"))


def _table_cell(result, task, key, tuning, rig):
    """The benchmark's mean error of this setting over the rig's evaluation scenarios."""
    if result is None:
        return None
    p = (study.most_accurate(result, task, key) if tuning == "most accurate"
         else bm.rule_parameters(key))
    ev = result.stats("evaluation")
    g = ev[(ev.task == task) & (ev.contender == key) & (ev.condition == rig)
           & (ev.model == "identified") & (ev.bandwidth == p["bandwidth"])
           & (ev.knob == p["knob"])]
    if g.empty:
        return None
    r = g.iloc[0]
    if r.diverged:
        return f"in the benchmark it diverged in {int(r.diverged)} of {int(r.scenarios)} runs"
    return (f"the benchmark's mean over its {int(r.scenarios)} evaluation scenarios: error "
            f"{bm.format_value(r.error, 'mm')}, noise {bm.format_value(r.noise, 'V')}")


def benchmark_panel(result: BenchmarkResult | None = None) -> PanelPair:
    """Widget: one benchmark run for a chosen task, controller, tuning and rig.

    Parameters
    ----------
    result : BenchmarkResult, optional
        The notebook's benchmark (:func:`frictionlib.studies.compensators.run_benchmark`):
        supplies the identified models, the most accurate settings and the means shown in the
        status line. Without it only the rule and the rig without effects are offered (with
        the thesis's model).

    Notes
    -----
    Controls: task, controller (:data:`~frictionlib.benchmark.CONTENDERS`), tuning ("rule",
    "most accurate"), rig (:data:`~frictionlib.benchmark.CONDITIONS` of the result). Each
    change runs one simulation (compiled engine: a few tens of ms).

    Returns
    -------
    (box, update)
        ``update(task, controller, tuning, rig)`` runs, redraws and returns
        :func:`frictionlib.benchmark.task_metrics` of the run plus ``diverged`` (bool).
    """
    cfg = result.config if result is not None else study.CONFIG
    plot = LivePlot(3, 1, figsize=(PAGE_WIDTH_IN, 6.6), sharex=True)
    plot.add_line("x_d", 0, color="k", ls=":", label="x_d")
    plot.add_line("x", 0, color="C0", label="cart x")
    plot.add_line("e", 1, color="C3", lw=0.8, label="e = x − x_d")
    plot.add_line("u", 2, color="C1", lw=0.6, label="u (applied)")
    plot.label(0, None, "position [cm]", "benchmark run (evaluation scenario 1)")
    plot.label(1, None, "error [mm]", None)
    plot.label(2, "time t [s]", "voltage u [V]", None)
    for sign in (1, -1):
        plot.axes[2].axhline(sign * 24.0, color="k", ls=":", lw=0.8)
    tunings = list(_TUNINGS) if result is not None else ["rule"]
    rigs = cfg.conditions if result is not None else ("none",)
    controls = dict(
        task=_dropdown("task", [(bm.TASKS[k].label, k) for k in cfg.tasks], DEFAULTS["task"]),
        controller=_dropdown("controller", [(bm.CONTENDERS[k].label, k)
                                            for k in cfg.contenders], DEFAULTS["controller"]),
        tuning=choice("tuning", tunings, DEFAULTS["tuning"]),
        rig=_dropdown("rig", [(bm.CONDITIONS[k].label, k) for k in rigs], DEFAULTS["rig"]),
    )
    box = None

    def update(task, controller, tuning, rig):
        if result is None:
            tuning, rig = "rule", "none"
        try:
            run = study.example_run(result, task, controller, tuning, rig)
        except SimulationError as error:
            nan = np.array([np.nan])
            plot.update(x_d=(nan, nan), x=(nan, nan), e=(nan, nan), u=(nan, nan))
            if box is not None:
                box.status.value = (f"<b>diverged</b>: {error}. Pick another tuning or rig.")
            return {"diverged": True}
        d = run.data
        plot.update(x_d=(d.t, d.x_d * 100), x=(d.t, d.x * 100),
                    e=(d.t, (d.x - d.x_d) * 1e3), u=(d.t, d.u))
        t = bm.TASKS[task]
        out = bm.task_metrics(run, t)
        out["diverged"] = False
        if box is not None:
            shown = []
            for name in _SHOWN[t.kind]:
                label, unit, _, never = bm.METRICS[name]
                shown.append(f"{label} {bm.format_value(out[name], unit, never)}")
            cell = _table_cell(result, task, controller, tuning, rig)
            box.status.value = (f"{bm.CONTENDERS[controller].label}, {tuning}, "
                                f"{bm.CONDITIONS[rig].label}: this run " + "; ".join(shown)
                                + (f".<br>{cell}." if cell else
                                   ".<br>(this setting was not judged out of sample)"
                                   if result is not None else "."))
        return out

    box = panel(controls, update, plot,
                title="Benchmark: task, controller, tuning and rig")
    return box, update
