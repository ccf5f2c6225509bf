"""Panel of notebook 07: the new dynamic-feedback controller (thesis ch. 7).

:func:`new_controller_panel` — poles −b1 ± b2 i (hence α, β by eqs.
7.47–7.48), the observer weight γ, the weights h and l of T = diag(h, l),
sensing (ideal or the thesis's quantised apparatus) and the control rate; it
plots the new controller beside a PD with the same poles (250 Hz, as in
figs. 7.1–7.6), the observed ẑ beside the true bristle deflection z, and the
Lyapunov function U(t) = eᵀPe + γ z̃²/2 of eq. (7.41) along the run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import metrics
from ..design import integral_gain
from ..simulation import SimulationError
from ..studies import new_controller as nc
from ..widgets import PAGE_WIDTH_IN, LivePlot, choice, float_slider, int_slider, log_slider, panel
from ._controls import POLE_LABELS, PanelPair

__all__ = ["new_controller_panel", "DEFAULTS", "SCENARIOS"]

#: The panel's defaults: the thesis's −4±4i, γ = 10⁹, h = 20, l = 0.1, 5 kHz, 1 cm step.
DEFAULTS: dict[str, Any] = dict(b1=4.0, b2=4.0, gamma=1e9, h=20.0, l=0.1, sensing="ideal",
                                sample_rate=5000, scenario="1 cm")
#: Scenario name → reference name of :func:`frictionlib.studies.new_controller.reference`.
SCENARIOS = {"1 cm": "1 cm", "10 cm": "10 cm", "0.1 sin t": "sine"}


def new_controller_panel(duration: float = 2.0, phase: float = nc.E2_PHASE) -> PanelPair:
    """Widget for the new controller against PD, with ẑ and U(t).

    Controls: b1 [1/s] (1–20) and b2 [1/s] (0–20) of the poles −b1 ± b2 i
    (the sign convention of notebook 06's PD panel too); γ (10⁶–10¹¹, log,
    one decade per step so that every step of the slider changes the integral
    action k_i = σ0² h/(γ α) visibly); h (1–100) and l (0.01–1, log: it
    weights e2 in T, so it moves P and U(t) but hardly the response, and the
    status line prints P); sensing (ideal / quantised: 45.4 µm encoder at
    phase ``phase``, 8-bit DAC, velocity every 5 ms filtered with a = 60);
    control rate (3–10 kHz: the Euler observer needs > 2.5 kHz, §6.4.3);
    scenario (1 cm, 10 cm, 0.1 sin t m). Each change simulates ``duration`` s.

    Returns
    -------
    (box, update)
        ``update(b1, b2, gamma, h, l, sensing, sample_rate, scenario)`` runs
        both controllers, redraws and returns a dict of metrics of the new
        controller (``error_mm``: steady-state error over the last 0.5 s, or the
        max tracking error for the sine; ``pd_error_mm`` likewise for PD;
        ``k_i``; ``U_rise`` = largest rise of U above its running minimum
        relative to U(0); ``diverged``).
    """
    # Stacked on one time axis, at the page's width (side by side, 12 in, the book shrank
    # it to half its size and JupyterLab at 1 400 px to 80 %).
    plot = LivePlot(3, 1, figsize=(PAGE_WIDTH_IN, 6.8), sharex=True)
    plot.add_line("x_d", 0, color="k", ls=":", label="reference x_d")
    plot.add_line("pd", 0, color="C7", label="PD, same poles, 250 Hz")
    plot.add_line("df", 0, color="C0", label="new controller (7.49)")
    plot.label(0, None, "position x [mm]", "cf. thesis figs. 7.1–7.6")
    plot.add_line("z", 1, color="k", lw=1.0, label="true z")
    plot.add_line("z_hat", 1, color="C1", lw=1.0, label="observed ẑ")
    plot.label(1, None, "bristle deflection [µm]", "observer")
    plot.add_line("U", 2, color="C2", label="U = eᵀPe + γ z̃²/2")
    plot.add_line("V", 2, color="C0", lw=0.8, ls="--", label="eᵀPe")
    plot.axes[2].set_yscale("log")
    plot.label(2, "time t [s]", "U [SI units]", "Lyapunov function (7.41)")
    d = DEFAULTS
    controls = dict(
        b1=float_slider(POLE_LABELS["b1"], d["b1"], 1.0, 20.0, 0.5),
        b2=float_slider(POLE_LABELS["b2"], d["b2"], 0.0, 20.0, 0.5),
        gamma=log_slider("γ", d["gamma"], 1e6, 1e11, steps=5),
        h=float_slider("h (weight of e1 in T)", d["h"], 1.0, 100.0, 1.0),
        l=log_slider("l (weight of e2 in T; moves P, U)", d["l"], 0.01, 1.0, steps=20),
        sensing=choice("sensing", ["ideal", "quantised"], d["sensing"]),
        sample_rate=int_slider("control rate f [Hz]", d["sample_rate"], 3000, 10000, 500),
        scenario=choice("scenario", list(SCENARIOS), d["scenario"]),
    )
    box = None

    def update(b1, b2, gamma, h, l, sensing, sample_rate, scenario):
        pole = complex(-b1, b2)
        ref = SCENARIOS[scenario]
        out = dict(k_i=None, error_mm=np.nan, pd_error_mm=np.nan, U_rise=np.nan,
                   diverged=False)
        try:
            df = nc.run("DF", ref, duration, pole=pole, sensing=sensing, phase=phase,
                        sample_rate=sample_rate, gamma=gamma, h=h, l=l)
        except SimulationError as exc:
            out["diverged"] = True
            for name in plot.lines:
                plot.lines[name].set_data([], [])
            plot.redraw()
            if box is not None:
                box.status.value = f"new controller diverged: {exc}"
            return out
        pd_run = nc.run("PD", ref, duration, pole=pole, sensing=sensing, phase=phase)
        U = metrics.lyapunov_function(df)
        a, p = df.data, pd_run.data
        plot.update(x_d=(a["t"], 1e3 * a["x_d"]), df=(a["t"], 1e3 * a["x"]),
                    pd=(p["t"], 1e3 * p["x"]), z=(a["t"], 1e6 * a["z"]),
                    z_hat=(a["t"], 1e6 * a["z_hat"]), U=(U["t"], U["U"]),
                    V=(U["t"], U["V"]))
        ctrl = df.settings["controller"]
        P = ctrl.lyapunov_matrix()
        out["k_i"] = integral_gain(ctrl.alpha, gamma, h, ctrl.friction)
        if ref == "sine":
            out["error_mm"] = 1e3 * metrics.tracking_error(df, start=0.5)["max"]
            out["pd_error_mm"] = 1e3 * metrics.tracking_error(pd_run, start=0.5)["max"]
            what = "max |e| after 0.5 s"
        else:
            out["error_mm"] = 1e3 * metrics.steady_state_error(df, window=0.5)["error"]
            out["pd_error_mm"] = 1e3 * metrics.steady_state_error(pd_run, window=0.5)["error"]
            what = "mean x − x_d over the last 0.5 s"
        out["U_rise"] = metrics.largest_rise(U["U"]) / float(U["U"].iloc[0])
        if box is not None:
            box.status.value = (
                f"α = {ctrl.alpha:.4g} N/m, β = {ctrl.beta:.4g} N·s/m, "
                f"k_i = σ0²h/(γα) = {out['k_i']:.3g} N/(m·s) (ERRATA E5); {what}: "
                f"new controller <b>{out['error_mm']:.3g} mm</b>, PD {out['pd_error_mm']:.3g} mm; "
                f"largest rise of U: {out['U_rise']:.2g}·U(0); P = [[{P[0, 0]:.4g}, "
                f"{P[0, 1]:.4g}], [{P[1, 0]:.4g}, {P[1, 1]:.4g}]] (l moves its diagonal)")
        return out

    box = panel(controls, update, plot, title="The new dynamic-feedback controller (ch. 7)")
    return box, update
