"""Panels of notebooks 08 and 10: conclusions and future work (thesis ch. 8, §8.2).

- :func:`mismatch_panel`: one controller on a 1 cm step with the plant's
  friction scaled against the controller's model (a single run of
  :func:`frictionlib.studies.future_work.mismatch_sweep`);
- :func:`integrator_panel`: the new controller tracking 0.1 sin t with ẑ by
  forward Euler and by the exact update at a chosen control rate (§8.2);
- :func:`observer_panel` (notebook 10): the Kalman velocity observer's process noise q
  against the thesis's finite difference and filter, on 0.1 sin t (one run of
  :func:`frictionlib.studies.future_lab.estimator_comparison`);
- :func:`progress_bar`: an IntProgress and a label driven by a sweep's
  ``progress(i, n, label)`` callback.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import ipywidgets as widgets

from .. import text
from .. import thesis as th
from ..params import KALMAN_Q, Sensing
from ..sensing import KalmanVelocityObserver
from ..studies import future_lab as fl
from ..studies import future_work as fw
from ..widgets import (
    PAGE_WIDTH_IN,
    LivePlot,
    choice,
    float_slider,
    int_slider,
    log_slider,
    panel,
)

__all__: list[str] = ["mismatch_panel", "integrator_panel", "observer_panel", "progress_bar",
                      "MISMATCH_DEFAULTS", "INTEGRATOR_DEFAULTS", "OBSERVER_DEFAULTS"]

#: Defaults of :func:`mismatch_panel`: the new controller, exact friction model.
MISMATCH_DEFAULTS: dict[str, Any] = dict(controller=th.NAMES["DF"], scale=1.0)
#: Defaults of :func:`integrator_panel`: 2 kHz (Euler unstable at the cut-off), ideal sensing.
INTEGRATOR_DEFAULTS: dict[str, Any] = dict(sample_rate=2000, sensing="ideal")
#: Defaults of :func:`observer_panel`: the new controller, the library's q (params.KALMAN_Q).
OBSERVER_DEFAULTS: dict[str, Any] = dict(controller=th.NAMES["DF"], q=KALMAN_Q)
#: The range of the observer's process noise q [m²/s⁵] on the slider: four decades around the
#: default (every q > 0 is a stable observer; the poles move with q^(1/3)).
OBSERVER_Q_RANGE = (0.01, 1000.0)
#: The window the observer panel draws [s]: through the velocity reversal of 0.1 sin t at
#: t = 3π/2 (the cell above the panel in notebook 10 shows the same window).
_OBSERVER_WINDOW = (4.4, 5.2)


def progress_bar(description: str = "sweep") -> tuple[widgets.HBox, Callable[..., None]]:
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


def mismatch_panel(step: float = 0.01, duration: float = 3.0,
                   phase: float = 0.5) -> tuple[widgets.VBox, Callable[..., dict[str, Any]]]:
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


def integrator_panel(duration: float = 1.5,
                     phase: float = 0.5) -> tuple[widgets.VBox, Callable[..., dict[str, Any]]]:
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


def observer_panel(phase: float = 0.5, duration: float = 5.2
                   ) -> tuple[widgets.VBox, Callable[..., dict[str, Any]]]:
    """Widget: the Kalman velocity observer's process noise q against the thesis's estimate.

    The controller (C-O-A-L 350/450 at 3 kHz or the new controller at −10 ± 10i at 5 kHz)
    tracks 0.1 sin t on the quantised apparatus at encoder ``phase``, once with its own
    velocity estimate (finite difference and filter, §6.4.3, §7.4.3) and once with the
    Kalman observer of process noise q [m²/s⁵] (:class:`~frictionlib.sensing.
    KalmanVelocityObserver`, §8.2): a larger q trusts the counts more — a faster observer
    (its slowest error mode, ``bandwidth``, grows as q^(1/3)), less lag, more noise. Both runs
    are :func:`frictionlib.studies.future_lab.estimator_comparison`'s; the figure shows the
    true velocity and both estimates through the reversal at t = 3π/2, and the tracking error
    there.

    Controls: controller, and q on a log slider over :data:`OBSERVER_Q_RANGE`.

    Returns
    -------
    (box, update)
        ``update(controller, q)`` runs both, redraws and returns dict(``bandwidth``
        [rad/s], and per estimator ``thesis`` / ``kalman`` a dict of ``lag_s``, ``noise_mps``
        and ``max_tracking_error_m``, as :func:`~frictionlib.studies.future_lab.
        estimator_comparison`).
    """
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.2), sharex=True)
    plot.add_line("v", 0, color="k", ls=":", lw=1.5, label="true velocity v")
    plot.add_line("thesis", 0, color="C1", lw=0.9, label="v̂, finite difference + filter")
    plot.add_line("kalman", 0, color="C0", lw=0.9, label="v̂, Kalman observer")
    plot.label(0, None, "velocity [mm/s]",
               "Velocity estimate through a reversal of 0.1 sin t (§8.2)")
    plot.add_line("e_thesis", 1, color="C1", lw=0.9, label="with finite difference + filter")
    plot.add_line("e_kalman", 1, color="C0", lw=0.9, label="with the Kalman observer")
    plot.label(1, "time t [s]", "tracking error x − x_d [mm]")
    d = OBSERVER_DEFAULTS
    kinds = {th.NAMES[k]: k for k in ("COAL", "DF")}
    controls = dict(
        controller=choice("controller", list(kinds), d["controller"]),
        q=log_slider("process noise q [m²/s⁵]", d["q"], *OBSERVER_Q_RANGE),
    )
    box = None

    def update(controller: str, q: float) -> dict[str, Any]:
        kind = kinds[controller]
        rate = th.APPARATUS[kind].sample_rate
        table, runs = fl.estimator_comparison((kind,), phase, q, duration, keep_runs=True)
        lines: dict[str, tuple[Any, Any]] = {}
        out: dict[str, Any] = dict(bandwidth=KalmanVelocityObserver(
            Sensing.kalman(q=q), 1.0 / rate).bandwidth)
        for est in ("thesis", "kalman"):
            data = runs[kind, est].data
            w = data[(data.t >= _OBSERVER_WINDOW[0]) & (data.t <= _OBSERVER_WINDOW[1])]
            lines[est] = (w.t, w.v_est * 1e3)
            lines["v"] = (w.t, w.v * 1e3)
            lines[f"e_{est}"] = (w.t, (w.x - w.x_d) * 1e3)
            row = table[table.estimator == est].iloc[0]
            out[est] = {k: float(row[k]) for k in ("lag_s", "noise_mps",
                                                   "max_tracking_error_m")}
        plot.update(**lines)
        if box is not None:
            a, b = out["thesis"], out["kalman"]

            def ms(v):
                return text.fmt_quantity(v, "ms", ".3g", scale=1e3)

            def mm_s(v):
                return text.fmt_quantity(v, "mm/s", ".3g", scale=1e3)

            box.status.value = (
                f"{controller}, q = {text.fmt_number(q, '.4g')} m²/s⁵ (observer bandwidth "
                f"{text.fmt_number(out['bandwidth'], '.0f')} rad/s): lag <b>{ms(b['lag_s'])}"
                f"</b> against {ms(a['lag_s'])}, noise <b>{mm_s(b['noise_mps'])}</b> against "
                f"{mm_s(a['noise_mps'])} (finite difference + filter); max tracking error "
                f"{text.fmt_quantity(b['max_tracking_error_m'], 'mm', '.3g', scale=1e3)} "
                f"against "
                f"{text.fmt_quantity(a['max_tracking_error_m'], 'mm', '.3g', scale=1e3)}")
        return out

    box = panel(controls, update, plot, title="The velocity observer's process noise q")
    return box, update
