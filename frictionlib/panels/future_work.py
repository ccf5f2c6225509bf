"""Panels of notebook 08: conclusions and future work (thesis ch. 8).

- :func:`mismatch_panel`: one controller on a 1 cm step with the plant's
  friction scaled against the controller's model (a single run of
  :func:`frictionlib.studies.future_work.mismatch_sweep`);
- :func:`integrator_panel`: the new controller tracking 0.1 sin t with ẑ by
  forward Euler and by the exact update at a chosen control rate (§8.2);
- :func:`progress_bar`: an IntProgress and a label driven by a sweep's
  ``progress(i, n, label)`` callback.
"""

from __future__ import annotations

import ipywidgets as widgets

from .. import text
from .. import thesis as th
from ..studies import future_work as fw
from ..widgets import PAGE_WIDTH_IN, LivePlot, choice, float_slider, int_slider, panel

__all__ = ["mismatch_panel", "integrator_panel", "progress_bar", "MISMATCH_DEFAULTS",
           "INTEGRATOR_DEFAULTS"]

#: Defaults of :func:`mismatch_panel`: the new controller, exact friction model.
MISMATCH_DEFAULTS = dict(controller=th.NAMES["DF"], scale=1.0)
#: Defaults of :func:`integrator_panel`: 2 kHz (Euler unstable at the cut-off), ideal sensing.
INTEGRATOR_DEFAULTS = dict(sample_rate=2000, sensing="ideal")


def progress_bar(description="sweep"):
    """An ipywidgets progress bar for a ``progress(i, n, label)`` callback.

    Returns
    -------
    (box, callback)
        ``box`` (HBox of an IntProgress and a Label) to display; ``callback(i, n,
        label)`` sets the bar to i of n and shows the label.
    """
    bar = widgets.IntProgress(value=0, min=0, max=1, description=description)
    text = widgets.Label("")

    def callback(i, n, label):
        bar.max = max(int(n), 1)
        bar.value = int(i)
        text.value = f"{i}/{n}: {label}"

    box = widgets.HBox([bar, text])
    box.bar, box.text = bar, text
    return box, callback


def mismatch_panel(step=0.01, duration=3.0, phase=0.5):
    """Widget: a controller on a ``step`` [m] with plant friction = scale × its model.

    Controls: controller (PD −10±10i at 250 Hz, C-O-A-L 350/450 at 3 kHz, new
    −10±10i at 5 kHz, each with its quantised apparatus at encoder ``phase``)
    and the scale (0.6–1.2; < 1: the model over-estimates the friction).

    Returns
    -------
    (box, update)
        ``update(controller, scale)`` runs ``duration`` s, redraws and returns
        dict(``ss_error_pct`` (signed, % of the step), ``reversals``,
        ``limit_cycle_m``, ``du_rms_V``).
    """
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.0), sharex=True)
    plot.add_line("x_d", 0, color="k", ls=":", label="reference x_d")
    plot.add_line("x", 0, color="C0", label="cart position x")
    plot.label(0, None, "position [mm]", "Model mismatch, 1 cm step (cf. thesis fig. 7.3)")
    plot.add_line("u", 1, color="C1", lw=0.8, label="applied voltage u")
    plot.label(1, "time t [s]", "voltage u [V]")
    d = MISMATCH_DEFAULTS
    controls = dict(
        controller=choice("controller", [th.NAMES[k] for k in fw.CONTROLLERS], d["controller"]),
        scale=float_slider("plant friction / model", d["scale"], 0.6, 1.2, 0.05),
    )
    box = None

    def update(controller, scale):
        r = fw.mismatch_run(controller, scale, step, duration, phase)
        data = r.data
        plot.update(x_d=(data["t"], data["x_d"] * 1e3), x=(data["t"], data["x"] * 1e3),
                    u=(data["t"], data["u"]))
        out = fw.mismatch_metrics(r)
        if box is not None:
            label = fw.CONTROLLERS[th.controller_kind(controller)].label
            box.status.value = (f"{label}, plant friction × {scale:.2f}: "
                                f"steady-state error <b>{out['ss_error_pct']:+.2f} %</b> of the "
                                f"step, {out['reversals']} error reversals after arrival, "
                                f"RMS Δu {out['du_rms_V']:.3g} V")
        return out

    box = panel(controls, update, plot, title="Plant friction versus the controller's model")
    return box, update


def integrator_panel(duration=1.5, phase=0.5):
    """Widget: Euler versus exact observer update at a chosen control rate.

    Controls: control rate f (500–5 000 Hz) and sensing (ideal, or the
    quantised apparatus with the velocity every 5 ms filtered with a = 60 1/s).
    The new controller (−10±10i) tracks 0.1 sin t for ``duration`` s.

    Returns
    -------
    (box, update)
        ``update(sample_rate, sensing)`` redraws and returns dict(``p_dt``,
        ``euler`` and ``exact``: max tracking error after 0.5 s [m], NaN if the run
        diverged).
    """
    plot = LivePlot()
    plot.add_line("euler", 0, color="C3", lw=0.9, label="forward Euler (thesis)")
    plot.add_line("exact", 0, color="C0", lw=0.9, label="exact update (§8.2)")
    plot.label(0, "time t [s]", "tracking error x − x_d [mm]",
               "Observer integrator, 0.1 sin t (cf. thesis §8.2, figs. 7.5–7.6)")
    plot.fix_ylim(0, -10.0, 10.0)
    d = INTEGRATOR_DEFAULTS
    controls = dict(
        sample_rate=int_slider("control rate f [Hz]", d["sample_rate"], 500, 5000, 250),
        sensing=choice("sensing", ["ideal", "quantised"], d["sensing"]),
    )
    box = None

    def update(sample_rate, sensing):
        runs = fw.integrator_pair(sample_rate, duration, sensing, phase)
        lines, out = {}, dict(p_dt=fw.cutoff_p_dt(sample_rate))
        for integ, (r, row) in runs.items():
            out[integ] = row["max_error_m"]
            if r is None:
                lines[integ] = ([], [])
            else:
                lines[integ] = (r.data["t"], (r.data["x"] - r.data["x_d"]) * 1e3)
        plot.update(**lines)
        if box is not None:
            def fmt(v):
                return text.fmt_quantity(v, "mm", scale=1e3, never="diverged")
            box.status.value = (f"p·δt at the 0.1 m/s cut-off = {out['p_dt']:.2f} "
                                f"({'Euler stable' if out['p_dt'] < 2 else '<b>Euler unstable</b>'}"
                                f" for p·δt > 2); max |error| after 0.5 s: Euler "
                                f"<b>{fmt(out['euler'])}</b>, exact <b>{fmt(out['exact'])}</b>")
        return out

    box = panel(controls, update, plot, title="Euler or exact observer update versus rate")
    return box, update
