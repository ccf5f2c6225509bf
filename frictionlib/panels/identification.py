"""Panels of notebook 05 (model identification, thesis ch. 5).

- :func:`glide_fit_panel`: the steady-glide fit (eq. 5.8, ERRATA E1) for a
  chosen Stribeck velocity v_s, symmetric or per direction: data and fitted
  curve, residual per glide, and the RMS residual relative to the best v_s
  (the thesis picks v_s by hand, §5.3);
- :func:`open_loop_panel`: one lab open-loop log (figs. 5.2–5.4) against a
  chosen model, with the position error over time.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .. import friction as fr
from .. import identification as idf
from ..params import Cart
from ..studies import identification_lab as il
from ..widgets import PAGE_WIDTH_IN, LivePlot, choice, panel
from ._controls import PanelPair, exact_log_slider

__all__ = ["glide_fit_panel", "open_loop_panel", "GLIDE_DEFAULTS", "OPEN_LOOP_DEFAULTS"]

#: Defaults of :func:`glide_fit_panel`: the thesis's final v_s (§5.4), one model for both signs.
GLIDE_DEFAULTS = dict(vs=il.THESIS["vs"], fit="symmetric")

#: Defaults of :func:`open_loop_panel`: the ramp of fig. 5.2 and the thesis's linear model.
OPEN_LOOP_DEFAULTS = dict(kind="ramp", model="linear_thesis")


def glide_fit_panel(vs_range: tuple[float, float] = (1e-4, 0.2)) -> PanelPair:
    """Widget: fit eq. (5.8) to the lab glides for a chosen v_s.

    Controls: v_s [m/s] (log slider over ``vs_range``) and the fit
    (``"symmetric"``, the thesis's one model for both signs, or
    ``"per direction"``, §8.2). A fit is one least-squares solve on the glide table and
    each one redraws the figure, so the slider acts on release (``benchmarks/run.py
    --panels`` times the panel's updates).

    Returns
    -------
    (box, update)
        ``update(vs, fit)`` redraws and returns dict(``rms`` [N], ``Fc``,
        ``Fs`` [N], ``sigma2`` [N·s/m] (for ``"per direction"``: of v > 0),
        ``Fs_identifiable``, ``condition_number``, ``rms_over_best``: the RMS
        residual over the smallest one of a 60-point v_s scan).
    """
    g = il.glide_study().glides
    v, F = g["v_ss"].to_numpy(), g["F_ss"].to_numpy()
    scan = il.vs_scan(np.geomspace(*vs_range, 60))
    scan_dir = np.sqrt((scan["rms_positive"] ** 2 * (v > 0).sum()
                        + scan["rms_negative"] ** 2 * (v < 0).sum()) / v.size)
    best = {"symmetric": float(scan["rms_symmetric"].min()), "per direction": float(scan_dir.min())}
    v_curve = np.linspace(-1.5, 1.5, 601)
    # Two axes, not three: rendering the figure is most of an update's cost (the residual
    # over all v_s is a static plot of the notebook, summarised in the status line); one
    # above the other, at the page's width.
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.6), sharex=True)
    plot.add_line("data", 0, "k.", label="lab glides (simulated)")
    plot.add_line("fit", 0, color="C0", label="fitted F_ss(v)")
    plot.label(0, None, "steady friction F_ss = K u [N]",
               "cf. thesis fig. 5.1 (eq. 5.8, ERRATA E1)")
    plot.add_line("residual", 1, "C3o", ms=4, label="F − A θ")
    plot.label(1, "steady velocity v [m/s]", "residual [N]", "residual per glide")
    controls = dict(
        vs=exact_log_slider("v_s [m/s]", GLIDE_DEFAULTS["vs"], *vs_range),
        fit=choice("fit", ["symmetric", "per direction"], GLIDE_DEFAULTS["fit"]),
    )
    box = None

    def update(vs, fit):
        if fit == "symmetric":
            res = idf.fit_steady_state(v, F, vs)
            model, resid = res.to_lugre(), res.residuals
            main = res
        else:
            res = idf.fit_steady_state_directional(v, F, vs)
            model = res.to_lugre()
            resid = np.empty_like(F)
            resid[v > 0] = res.positive.residuals
            resid[v < 0] = -res.negative.residuals  # fitted on (−v, −F)
            main = res.positive
        rms = float(np.sqrt(np.mean(resid**2)))
        plot.update(data=(v, F), fit=(v_curve, fr.steady_state_friction(model, v_curve)),
                    residual=(v, resid))
        out = dict(rms=rms, Fc=main.Fc, Fs=main.Fs, sigma2=main.sigma2,
                   Fs_identifiable=main.Fs_identifiable, condition_number=main.condition_number,
                   rms_over_best=rms / best[fit])
        if box is not None:
            fs = (f"F_S = {main.Fs:.3g} ± {main.Fs_se:.2g} N" if main.Fs_identifiable
                  else "F_S not identifiable (glides ≫ v_s): set to F_C")
            side = "" if fit == "symmetric" else " (estimates for v > 0)"
            box.status.value = (f"RMS residual <b>{rms * 1e3:.4g} mN</b> = "
                                f"{out['rms_over_best']:.5f} × the smallest over all v_s{side}: "
                                f"F_C = {main.Fc:.4g} ± {main.Fc_se:.2g} N, σ2 = "
                                f"{main.sigma2:.4g} ± {main.sigma2_se:.2g} N·s/m, {fs}; "
                                f"cond(A) = {main.condition_number:.3g}")
        return out

    box = panel(controls, update, plot, title="Steady-glide least squares, eq. (5.8)")
    return box, update


def open_loop_panel(models: Mapping[str, tuple[il.Model, Cart]] | None = None,
                    comparisons: dict[str, idf.OpenLoopComparison] | None = None) -> PanelPair:
    """Widget: a lab open-loop log (figs. 5.2–5.4) against one model, with the error over time.

    Controls: the log (``"ramp"``, ``"decreasing"``, ``"sine"``) and the
    model (keys of :data:`frictionlib.studies.identification_lab.MODEL_LABELS`).
    A choice not in ``comparisons`` replays the log's voltage on the model once (one
    open-loop simulation as long as the log), later choices of it only redraw
    (``benchmarks/run.py --panels`` times the panel's updates).

    Parameters
    ----------
    models : dict, optional
        key → (model, Cart); default :func:`identification_lab.identified_models`.
    comparisons : dict, optional
        kind → OpenLoopComparison of these models (from
        :func:`identification_lab.open_loop_validation`), e.g. the notebook's:
        an update then only redraws. Missing logs or models are simulated
        on demand and kept.

    Returns
    -------
    (box, update)
        ``update(kind, model)`` redraws and returns the model's
        :class:`identification.ErrorMetrics` as a dict.
    """
    models = il.identified_models() if models is None else models
    cache = {}
    for kind, comp in (comparisons or {}).items():
        for key in comp.metrics:
            cache[kind, key] = (comp.data, comp.metrics[key])
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.0), sharex=True)
    plot.add_line("log", 0, color="k", lw=1.5, label="lab log (simulated measurement)")
    plot.add_line("model", 0, color="C1", ls="--", label="model prediction")
    plot.add_line("error", 1, color="C3", label="model − log")
    plot.add_line("zero", 1, color="0.6", lw=0.8)
    plot.label(0, None, "position x [m]", "cf. thesis figs. 5.2–5.4")
    plot.label(1, "time t [s]", "position error x_model − x_log [mm]", legend=False)
    controls = dict(
        kind=choice("log", list(il.OPEN_LOOP_FIGURES), OPEN_LOOP_DEFAULTS["kind"]),
        model=choice("model", list(models), OPEN_LOOP_DEFAULTS["model"]),
    )
    for w in controls.values():
        w.style.button_width = "auto"
    box = None

    def update(kind, model):
        if (kind, model) not in cache:
            comp = il.open_loop_validation(kind, {model: models[model]})
            cache[kind, model] = (comp.data, comp.metrics[model])
        d, m = cache[kind, model]
        fig, text = il.OPEN_LOOP_FIGURES[kind]
        label = il.MODEL_LABELS.get(model, model)
        plot.axes[0].set_title(f"cf. thesis fig. {fig}: {text} — {label}",
                               fontsize="medium")
        plot.update(log=(d["t"], d["x_log"]), model=(d["t"], d[f"x_{model}"]),
                    error=(d["t"], 1e3 * d[f"error_{model}"]), zero=(d["t"], 0 * d["t"]))
        if box is not None:
            box.status.value = (f"RMS error <b>{m.rms * 1e3:.3g} mm</b> "
                                f"({100 * m.relative_rms:.3g} % of the RMS position), largest "
                                f"{m.max_abs * 1e3:.3g} mm; final x_model/x_log = "
                                f"{m.final_ratio:.3g}")
        return dict(rms=m.rms, max_abs=m.max_abs, final=m.final, relative_rms=m.relative_rms,
                    final_ratio=m.final_ratio)

    box = panel(controls, update, plot, title="Open-loop validation on the lab logs")
    return box, update
