"""Panel of notebook 09 (the compensator benchmark, beyond the thesis).

- :func:`benchmark_panel`: pick a task, a controller, its tuning (rule or best-tuned) and
  the plant (nominal or one of the robustness cases); one run at encoder phase 0.5 on the
  benchmark's apparatus, with the position, the error and the voltage, and the metrics of
  that run beside the table's median over phases for the same cell.
- :func:`progress_bar`: the progress bar of the benchmark cell.
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np

from .. import benchmark as bm
from ..simulation import SimulationError
from ..studies import compensators as study
from ..widgets import PAGE_WIDTH_IN, LivePlot, choice, panel
from .future_work import progress_bar

__all__ = ["benchmark_panel", "DEFAULTS", "progress_bar"]

#: Defaults of :func:`benchmark_panel`: the 1 cm step, PID, rule-tuned, nominal plant.
DEFAULTS = dict(task="step_1cm", controller="pid", variant="rule-tuned", plant="nominal")
_PHASE = 0.5


def _dropdown(description, options, value):
    return widgets.Dropdown(options=options, value=value, description=description,
                            style=dict(description_width="initial"),
                            layout=widgets.Layout(width="420px"))


def _table_cell(result, task_key, key, variant, plant):
    """Median [min–max] of the task's primary metric in the result for this cell, or None."""
    if result is None:
        return None
    task = bm.TASKS[task_key]
    if plant == "nominal":
        runs = result.runs
    else:
        if result.robustness is None:
            return None
        runs = result.robustness[(result.robustness.case == plant)
                                 & (result.robustness.rate == result.config.sample_rate)]
    g = runs[(runs.task == task_key) & (runs.contender == key) & (runs.variant == variant)]
    if g.empty:
        return None
    label, unit, _, never = bm.METRICS[task.primary]
    return (f"{label} in the table ({len(g)} phases): "
            + bm.format_spread(g[task.primary].to_numpy(dtype=float), unit, never,
                               list(g.status)))


def benchmark_panel(result=None):
    """Widget: one benchmark run for a chosen task, controller, tuning and plant.

    Parameters
    ----------
    result : BenchmarkResult, optional
        The notebook's benchmark (:func:`frictionlib.studies.compensators.run_benchmark`):
        supplies the best-tuned parameters and the table medians shown in the status line.
        Without it only the rule-tuned controllers are offered.

    Notes
    -----
    Controls: task (:data:`frictionlib.benchmark.TASKS`), controller
    (:data:`~frictionlib.benchmark.CONTENDERS`), tuning ("rule-tuned", "best-tuned"),
    plant (:data:`~frictionlib.benchmark.MISMATCHES`). Each change runs one simulation
    (compiled engine: a few tens of ms; the composite path is the longest).

    Returns
    -------
    (box, update)
        ``update(task, controller, variant, plant)`` runs, redraws and returns
        :func:`frictionlib.benchmark.task_metrics` of the run plus ``diverged`` (bool).
    """
    cfg = result.config if result is not None else study.CONFIG
    plot = LivePlot(3, 1, figsize=(PAGE_WIDTH_IN, 6.6), sharex=True)
    plot.add_line("x_d", 0, color="k", ls=":", label="x_d")
    plot.add_line("x", 0, color="C0", label="cart x")
    plot.add_line("e", 1, color="C3", lw=0.8, label="e = x − x_d")
    plot.add_line("u", 2, color="C1", lw=0.6, label="u (applied)")
    plot.label(0, None, "position [cm]", "benchmark run (encoder phase 0.5)")
    plot.label(1, None, "error [mm]", None)
    plot.label(2, "time t [s]", "voltage u [V]", None)
    for sign in (1, -1):
        plot.axes[2].axhline(sign * 24.0, color="k", ls=":", lw=0.8)
    variants = ["rule-tuned"] + (["best-tuned"] if result is not None and
                                 result.search is not None else [])
    controls = dict(
        task=_dropdown("task", [(t.label, k) for k, t in bm.TASKS.items()
                                if k in cfg.tasks], DEFAULTS["task"]),
        controller=_dropdown("controller", [(bm.CONTENDERS[k].label, k)
                                            for k in cfg.contenders], DEFAULTS["controller"]),
        variant=choice("tuning", variants, DEFAULTS["variant"]),
        plant=_dropdown("plant", [(c.label, k) for k, c in bm.MISMATCHES.items()],
                        DEFAULTS["plant"]),
    )
    box = None

    def update(task, controller, variant, plant):
        if variant == "best-tuned" and (result is None or result.search is None):
            variant = "rule-tuned"
        try:
            run = study.example_run(result, task, controller, variant, plant, _PHASE)
        except SimulationError as error:
            nan = np.array([np.nan])
            plot.update(x_d=(nan, nan), x=(nan, nan), e=(nan, nan), u=(nan, nan))
            if box is not None:
                box.status.value = (f"<b>diverged</b>: {error}. Pick another tuning or "
                                    "plant.")
            return {"diverged": True}
        d = run.data
        plot.update(x_d=(d.t, d.x_d * 100), x=(d.t, d.x * 100),
                    e=(d.t, (d.x - d.x_d) * 1e3), u=(d.t, d.u))
        out = bm.task_metrics(run, bm.TASKS[task])
        out["diverged"] = False
        if box is not None:
            t = bm.TASKS[task]
            shown = []
            for name in bm._columns_for(t):
                label, unit, _, never = bm.METRICS[name]
                shown.append(f"{label} {bm.format_value(out[name], unit, never)}")
            cell = _table_cell(result, task, controller, variant, plant)
            box.status.value = (f"{bm.CONTENDERS[controller].label}, {variant}, "
                                f"{bm.MISMATCHES[plant].label}: " + "; ".join(shown)
                                + (f".<br>{cell}" if cell else
                                   ".<br>(not in the benchmark's tables: the sweep runs "
                                   "the best-tuned controllers only)"
                                   if result is not None else "."))
        return out

    box = panel(controls, update, plot,
                title="Benchmark: task, controller, tuning and plant")
    return box, update
