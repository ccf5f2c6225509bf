"""Experiments of notebook 05 (model identification, thesis ch. 5), on lab data and on EMPS.

The lab files are *simulated measurements* of :mod:`frictionlib.labdata`'s
"lab plant" (friction higher for positive motion, a ripple along the track,
encoder quantisation, an 8-bit DAC, velocity noise), not the thesis's
recordings. The functions here only call :mod:`frictionlib.identification`
and :mod:`frictionlib.datasets` and tabulate what comes out:

- :func:`glide_study`, :func:`glide_curves`, :func:`vs_scan` — steady glides,
  eqs. (5.7)–(5.8) with ERRATA E1, symmetric and per direction (§5.4, §8.2),
  and the residual as a function of the hand-picked v_s (§5.3);
- :func:`step_study` — τ and v_ss of eq. (5.12), β and m by eq. (5.13), as
  printed and with the Coulomb force taken into account;
- :func:`bristle_table` — σ1 from eqs. (5.14)–(5.15) with ω_n = √(σ0/m)
  (ERRATA E6);
- :func:`identified_models`, :func:`open_loop_validation`,
  :func:`open_loop_table`, :func:`travel_asymmetry`, :func:`bristle_sensitivity`
  — figs. 5.2–5.4;
- :func:`emps_study`, :func:`emps_cutoff_sensitivity` — IDIM-LS on the EMPS
  benchmark (Janot, Gautier, Brunot 2019); :func:`emps_study` returns None and
  prints where to get the data when it is absent.

SI units throughout: m, m/s, N, V, kg, s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import pandas as pd

from .. import datasets as ds
from .. import friction as fr
from .. import identification as idf
from .. import labdata
from ..params import Cart, DirectionalLuGre, LuGre, validate_number

#: A model of the open-loop comparison: LuGre (either kind) or the thesis's linear model.
Model = LuGre | DirectionalLuGre | idf.LinearViscous

__all__ = [
    "THESIS", "MODEL_LABELS", "OPEN_LOOP_FIGURES",
    "GlideStudy", "glide_study", "glide_curves", "vs_scan", "StepStudy", "step_study",
    "bristle_table", "identified_models", "bristle_sensitivity", "open_loop_validation",
    "open_loop_table",
    "travel_asymmetry", "EmpsStudy", "emps_study", "emps_cutoff_sensitivity",
]

#: Numbers the thesis states in ch. 5 (SI units): the final model of §5.4, the
#: mass of §5.3, the printed ω_n and ξ of §5.3 (ERRATA E6), the linear model's β
#: of figs. 5.2–5.4 and v_s initially tried (§5.3).
THESIS: dict[str, float] = dict(
    sigma0=1e5, sigma1=495.0, sigma2=4.6, Fc=2.0, Fs=2.15, vs=0.005, vs_initial=0.01, m=2.0,
    K=0.667, xi=0.5, omega_n_printed=250.0, beta_linear=idf.THESIS_LINEAR_BETA)

#: Model keys of :func:`identified_models` → label for legends and tables.
MODEL_LABELS: dict[str, str] = {
    "lugre_thesis": "LuGre, thesis §5.4 values",
    "linear_thesis": "linear, β = 5.5 N·s/m (thesis)",
    "lugre_symmetric": "LuGre, identified (symmetric)",
    "lugre_directional": "LuGre, identified per direction",
    "linear_step": "linear, β and m from the step (eq. 5.13)",
}

#: Open-loop log → (thesis figure, input).
OPEN_LOOP_FIGURES: dict[str, tuple[str, str]] = {
    "ramp": ("5.2", "u = 2t"), "decreasing": ("5.3", "u = 10/(1 + 2t)"),
    "sine": ("5.4", "u = 6 sin 2t")}


# ---------------------------------------------------------------------------------------
# Steady glides, eqs. (5.7)–(5.8)
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class GlideStudy:
    """Steady-glide fits on the lab glides.

    Attributes
    ----------
    glides : pandas.DataFrame
        The 40 glides (:func:`frictionlib.datasets.load_glides`).
    vs : float
        The Stribeck velocity the regressors were built with [m/s].
    symmetric : identification.SteadyStateFit
        One model for both directions (the thesis's eq. 5.8).
    directional : identification.DirectionalSteadyStateFit
        Separate fits for v > 0 and v < 0 (§5.4, §8.2).
    table : pandas.DataFrame
        Index Fc [N], Fs [N], σ2 [N·s/m]; columns: estimate ± standard error of
        each fit, the lab plant's true values and the thesis's §5.4 values.
    """

    glides: pd.DataFrame
    vs: float
    symmetric: idf.SteadyStateFit
    directional: idf.DirectionalSteadyStateFit
    table: pd.DataFrame


def glide_study(vs: float = THESIS["vs"]) -> GlideStudy:
    """Fit eq. (5.8) (ERRATA E1) to the lab glides, symmetric and per direction.

    Parameters
    ----------
    vs : float
        Stribeck velocity [m/s] of the regressor (the thesis's final 0.005).

    Returns
    -------
    GlideStudy
    """
    vs = validate_number("glide_study", "vs", vs, low=0, low_open=True,
                         allowed="Stribeck velocity must be > 0 m/s")
    g = ds.load_glides()
    sym = idf.fit_steady_state(g["v_ss"], g["F_ss"], vs)
    dirf = idf.fit_steady_state_directional(g["v_ss"], g["F_ss"], vs)
    # The lab plant's friction is per direction (LabPlant.from_dict always makes one).
    truth = cast(DirectionalLuGre, labdata.shipped_plant().friction)
    rows = {}
    for name, label in (("Fc", "Fc [N]"), ("Fs", "Fs [N]"), ("sigma2", "σ2 [N·s/m]")):
        rows[label] = {
            "symmetric": getattr(sym, name), "± symmetric": getattr(sym, name + "_se"),
            "v > 0": getattr(dirf.positive, name), "± v > 0": getattr(dirf.positive, name + "_se"),
            "v < 0": getattr(dirf.negative, name), "± v < 0": getattr(dirf.negative, name + "_se"),
            "true v > 0": getattr(truth.positive, name),
            "true v < 0": getattr(truth.negative, name),
            "thesis §5.4": THESIS[name]}
    return GlideStudy(glides=g, vs=vs, symmetric=sym, directional=dirf,
                      table=pd.DataFrame(rows).T)


def glide_curves(study: GlideStudy, v: Any = None) -> pd.DataFrame:
    """Steady-state friction curves F_ss(v) (eq. 5.2, ERRATA E1) of the fits, truth and thesis.

    Parameters
    ----------
    study : GlideStudy
    v : array_like, optional
        Velocities [m/s]; default 801 points over ±1.5 m/s.

    Returns
    -------
    pandas.DataFrame
        ``v`` [m/s] and the forces [N] ``symmetric``, ``directional``,
        ``truth`` and ``thesis``.
    """
    if not isinstance(study, GlideStudy):
        raise ValueError(f"glide_curves: study = {study!r} must come from glide_study()")
    v = np.linspace(-1.5, 1.5, 801) if v is None else np.asarray(v, dtype=float)
    return pd.DataFrame({
        "v": v,
        "symmetric": fr.steady_state_friction(study.symmetric.to_lugre(), v),
        "directional": fr.steady_state_friction(study.directional.to_lugre(), v),
        "truth": fr.steady_state_friction(labdata.shipped_plant().friction, v),
        "thesis": fr.steady_state_friction(LuGre(), v)})


def vs_scan(vs_values: Any = None) -> pd.DataFrame:
    """RMS residual of eq. (5.8) versus the hand-picked v_s (the thesis picks it by hand, §5.3).

    Parameters
    ----------
    vs_values : array_like, optional
        Stribeck velocities [m/s] (> 0); default 60 points from 0.1 mm/s to 0.2 m/s.

    Returns
    -------
    pandas.DataFrame
        ``vs`` [m/s]; ``rms_symmetric``, ``rms_positive``, ``rms_negative`` [N]
        (the fit on both directions at once, and on each direction alone);
        ``Fs_identifiable`` (symmetric fit) and the symmetric ``Fc``, ``Fs``,
        ``sigma2``.
    """
    vs_values = np.geomspace(1e-4, 0.2, 60) if vs_values is None else vs_values
    g = ds.load_glides()
    v, F = g["v_ss"].to_numpy(), g["F_ss"].to_numpy()
    sym = idf.scan_stribeck_velocity(v, F, vs_values)
    pos = idf.scan_stribeck_velocity(v[v > 0], F[v > 0], sym.vs)
    neg = idf.scan_stribeck_velocity(-v[v < 0], -F[v < 0], sym.vs)
    return pd.DataFrame({
        "vs": sym.vs, "rms_symmetric": sym.rms_residual, "rms_positive": pos.rms_residual,
        "rms_negative": neg.rms_residual, "Fs_identifiable": sym.Fs_identifiable,
        "Fc": [f.Fc for f in sym.fits], "Fs": [f.Fs for f in sym.fits],
        "sigma2": [f.sigma2 for f in sym.fits]})


# ---------------------------------------------------------------------------------------
# Velocity step, eqs. (5.9)–(5.13); presliding damping (5.14)–(5.15)
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StepStudy:
    """First-order fits of the lab velocity step.

    Attributes
    ----------
    data : pandas.DataFrame
        ``t`` [s] (shifted by −δt/2: the logged velocity is a backward
        difference), ``v_meas`` [m/s], ``v_fit`` [m/s] (eq. 5.12 with the fitted
        τ and v_ss).
    printed : identification.StepFit
        β = K A/v_ss, the thesis's eq. (5.13) (no Coulomb force).
    corrected : identification.StepFit
        β = (K A − F_C)/v_ss with F_C of the positive-direction glide fit.
    amplitude, t_step : float
        Step A [V] and its time [s].
    table : pandas.DataFrame
        τ [s], v_ss [m/s], β [N·s/m], m [kg]: estimate ± standard error of each
        form, the lab plant's truth and the thesis's values.
    """

    data: pd.DataFrame
    printed: idf.StepFit
    corrected: idf.StepFit
    amplitude: float
    t_step: float
    table: pd.DataFrame


def step_study(coulomb: float | None = None) -> StepStudy:
    """Fit eq. (5.12) to the lab velocity step; β and m by eq. (5.13), as printed and corrected.

    Parameters
    ----------
    coulomb : float, optional
        F_C [N] for the corrected form; default the positive-direction F_C of
        :func:`glide_study` (the step is in the positive direction).

    Returns
    -------
    StepStudy
    """
    log = ds.load_velocity_step()
    t = log["t"].to_numpy()
    u = log["u"].to_numpy()
    moving = np.nonzero(u != 0)[0]
    if moving.size == 0:
        raise ValueError("step_study: the velocity-step log has no nonzero voltage")
    t_step, amplitude = float(t[moving[0]]), float(u[moving[0]])
    dt = float(np.median(np.diff(t)))
    ts = t - dt / 2  # backward difference: the velocity half a sample before t
    v = log["v_meas"].to_numpy()
    K = ds.load_lab_truth()["cart"]["K"]  # K = 0.667 N/V is known (ch. 5), the same in the lab
    if coulomb is None:
        coulomb = glide_study().directional.positive.Fc
    printed = idf.fit_velocity_step(ts, v, amplitude, K, t_step=t_step)
    corrected = idf.fit_velocity_step(ts, v, amplitude, K, t_step=t_step, coulomb=coulomb)
    v_fit = np.where(ts >= t_step, corrected.v_ss * (1 - np.exp(-(ts - t_step) / corrected.tau)),
                     0.0)
    truth = ds.load_lab_truth()
    true_beta = truth["friction"]["positive"]["sigma2"]
    rows = {}
    for name, label, true, thesis in (("tau", "τ [s]", truth["cart"]["m"] / true_beta, math.nan),
                                      ("v_ss", "v_ss [m/s]", math.nan, math.nan),
                                      ("beta", "β [N·s/m]", true_beta, THESIS["sigma2"]),
                                      ("m", "m [kg]", truth["cart"]["m"], THESIS["m"])):
        rows[label] = {"eq. (5.13) as printed": getattr(printed, name),
                       "± printed": getattr(printed, name + "_se"),
                       "with Coulomb F_C": getattr(corrected, name),
                       "± with F_C": getattr(corrected, name + "_se"),
                       "true (lab plant)": true, "thesis": thesis}
    data = pd.DataFrame({"t": ts, "v_meas": v, "v_fit": v_fit})
    return StepStudy(data=data, printed=printed, corrected=corrected, amplitude=amplitude,
                     t_step=t_step, table=pd.DataFrame(rows).T)


def bristle_table(m: float, sigma2: float, sigma0: float = THESIS["sigma0"],
                  xi: float = THESIS["xi"]) -> pd.DataFrame:
    """σ1 by eqs. (5.14)–(5.15): the thesis's numbers as printed, corrected (E6), and identified.

    Parameters
    ----------
    m : float
        Identified mass [kg].
    sigma2 : float
        Identified viscous coefficient [N·s/m].
    sigma0 : float
        Bristle stiffness [N/m] (the thesis adopts 10⁵ from [7]).
    xi : float
        Chosen damping ratio ξ (0.5 in the thesis).

    Returns
    -------
    pandas.DataFrame
        One row per case: m [kg], σ2 [N·s/m], ω_n [rad/s], ξ, σ1 [N·s/m].
    """
    th = THESIS
    printed_sigma1 = 2 * th["m"] * th["xi"] * th["omega_n_printed"] - th["sigma2"]
    corrected = idf.bristle_damping(th["m"], th["sigma0"], th["xi"], th["sigma2"])
    # ξ that the thesis's kept σ1 = 495 N·s/m really gives (ERRATA E6: ≈ 0.56).
    xi_495 = (th["sigma1"] + th["sigma2"]) / (2 * th["m"] * corrected.omega_n)
    lab = idf.bristle_damping(m, sigma0, xi, sigma2)
    rows = [
        ("thesis as printed (ω_n = 250 rad/s)", th["m"], th["sigma2"], th["omega_n_printed"],
         th["xi"], printed_sigma1),
        ("thesis numbers, ω_n = √(σ0/m) (ERRATA E6)", th["m"], th["sigma2"], corrected.omega_n,
         th["xi"], corrected.sigma1),
        ("the thesis's kept σ1 = 495 → its real ξ (E6)", th["m"], th["sigma2"],
         corrected.omega_n, xi_495, th["sigma1"]),
        ("lab: identified m and σ2 (E6)", m, sigma2, lab.omega_n, xi, lab.sigma1),
    ]
    return pd.DataFrame(rows, columns=["case", "m [kg]", "σ2 [N·s/m]", "ω_n [rad/s]", "ξ",
                                       "σ1 [N·s/m]"]).set_index("case")


# ---------------------------------------------------------------------------------------
# Open-loop validation, figs. 5.2–5.4
# ---------------------------------------------------------------------------------------

def identified_models(glides: GlideStudy | None = None, step: StepStudy | None = None,
                      xi: float = THESIS["xi"]) -> dict[str, tuple[Model, Cart]]:
    """The models compared with the open-loop logs, each with its cart.

    Parameters
    ----------
    glides : GlideStudy, optional
        Default :func:`glide_study` at the thesis's v_s.
    step : StepStudy, optional
        Default :func:`step_study`.
    xi : float
        Damping ratio for σ1 of the identified LuGre models (eqs. 5.14–5.15, E6).

    Returns
    -------
    dict
        key of :data:`MODEL_LABELS` → ``(model, Cart)``. The identified LuGre
        models have F_S = F_C where the glides cannot identify F_S (as here),
        σ0 = 10⁵ N/m, σ1 from :func:`identification.bristle_damping` with the
        identified m and σ2; their cart has the step's corrected mass.
    """
    glides = glide_study() if glides is None else glides
    step = step_study(glides.directional.positive.Fc) if step is None else step
    m = step.corrected.m
    K = step.corrected.K
    cart_id = Cart(m=m, K=K)
    s0 = THESIS["sigma0"]
    sym = glides.symmetric
    s1_sym = idf.bristle_damping(m, s0, xi, sym.sigma2).sigma1
    pos, neg = glides.directional.positive, glides.directional.negative
    # σ1 must be common to both directions (DirectionalLuGre): the mean σ2 sets it.
    s1_dir = idf.bristle_damping(m, s0, xi, 0.5 * (pos.sigma2 + neg.sigma2)).sigma1
    return {
        "lugre_thesis": (LuGre(), Cart()),
        "linear_thesis": (idf.LinearViscous(THESIS["beta_linear"]), Cart()),
        "lugre_symmetric": (sym.to_lugre(sigma0=s0, sigma1=s1_sym), cart_id),
        "lugre_directional": (glides.directional.to_lugre(sigma0=s0, sigma1=s1_dir), cart_id),
        "linear_step": (idf.LinearViscous(step.printed.beta), Cart(m=step.printed.m, K=K)),
    }


def open_loop_validation(kind: str, models: Mapping[str, tuple[Model, Cart]] | None = None
                         ) -> idf.OpenLoopComparison:
    """Replay one lab open-loop log on the models (figs. 5.2–5.4).

    Parameters
    ----------
    kind : {"ramp", "decreasing", "sine"}
        u = 2t (fig. 5.2), u = 10/(1 + 2t) (fig. 5.3), u = 6 sin 2t (fig. 5.4).
    models : dict, optional
        key → ``(model, Cart)`` as from :func:`identified_models` (default).

    Returns
    -------
    identification.OpenLoopComparison
        ``data``: t [s], u [V], x_log [m], x_<key>, error_<key> [m];
        ``metrics``: key → ErrorMetrics.
    """
    if kind not in OPEN_LOOP_FIGURES:
        raise ValueError(f"open_loop_validation: kind = {kind!r}; allowed: "
                         f"{', '.join(OPEN_LOOP_FIGURES)}")
    models = identified_models() if models is None else models
    if not isinstance(models, dict) or not models:
        raise ValueError("open_loop_validation: models must be a non-empty dict "
                         "key → (model, Cart)")
    log = ds.load_open_loop(kind)
    data, metrics = None, {}
    for key, entry in models.items():
        if not (isinstance(entry, tuple) and len(entry) == 2):
            raise ValueError(f"open_loop_validation: models[{key!r}] must be (model, Cart)")
        model, cart = entry
        res = idf.compare_open_loop(log, {key: model}, cart=cart)
        data = res.data if data is None else data.join(res.data[[f"x_{key}", f"error_{key}"]])
        metrics.update(res.metrics)
    return idf.OpenLoopComparison(data, metrics)


def bristle_sensitivity(kind: str = "ramp", sigma0_values: Sequence[float] = (0.5e5, 1e5, 2e5),
                        sigma1_values: Sequence[float] | None = None,
                        base: tuple[Model, Cart] | None = None) -> pd.DataFrame:
    """RMS open-loop error for several σ0, σ1.

    Thesis §5.3: "minor variations … have little affect".

    Parameters
    ----------
    kind : {"ramp", "decreasing", "sine"}
        The lab log.
    sigma0_values, sigma1_values : sequence of float
        Bristle stiffness [N/m] and damping [N·s/m] to try; the default σ1 values
        are eq. (5.15)'s at ξ = 0.5 with ω_n = √(σ0/m) (ERRATA E6), computed by
        :func:`frictionlib.identification.bristle_damping` for the thesis's m,
        σ0, σ2, and the thesis's 495 N·s/m.
    base : (model, Cart), optional
        The model whose σ0, σ1 are varied; default the per-direction
        identified LuGre of :func:`identified_models`.

    Returns
    -------
    pandas.DataFrame
        RMS position error [mm], index σ0 [N/m], columns σ1 [N·s/m].
    """
    base = identified_models()["lugre_directional"] if base is None else base
    if sigma1_values is None:
        thesis_model = LuGre()
        sigma1_values = (idf.bristle_damping(Cart().m, thesis_model.sigma0, 0.5,
                                             thesis_model.sigma2).sigma1, thesis_model.sigma1)
    model, cart = base
    if not isinstance(model, (LuGre, DirectionalLuGre)):
        raise ValueError(f"bristle_sensitivity: base model {model!r} must be LuGre or "
                         "DirectionalLuGre")

    def with_bristles(m, s0, s1):
        if isinstance(m, DirectionalLuGre):
            return DirectionalLuGre(with_bristles(m.positive, s0, s1),
                                    with_bristles(m.negative, s0, s1))
        return LuGre(sigma0=s0, sigma1=s1, sigma2=m.sigma2, Fc=m.Fc, Fs=m.Fs, vs=m.vs,
                     delta=m.delta)

    models = {(s0, s1): (with_bristles(model, s0, s1), cart)
              for s0 in sigma0_values for s1 in sigma1_values}
    comp = open_loop_validation(kind, {f"k{i}": v for i, v in enumerate(models.values())})
    rms = [m.rms * 1e3 for m in comp.metrics.values()]
    out = pd.DataFrame(np.reshape(rms, (len(sigma0_values), len(sigma1_values))),
                       index=pd.Index(sigma0_values, name="σ0 [N/m]"),
                       columns=pd.Index(sigma1_values, name="σ1 [N·s/m]"))
    return out


def _ratio_at(data, key, t):
    """x_model/x_log at time ``t``; NaN (not defined) while the log has not moved (x_log = 0)."""
    i = int(np.argmin(np.abs(data["t"].to_numpy() - t)))
    x_log = data["x_log"].iloc[i]
    return float(data[f"x_{key}"].iloc[i] / x_log) if x_log != 0 else math.nan


def open_loop_table(comparisons: Mapping[str, idf.OpenLoopComparison]) -> pd.DataFrame:
    """Error metrics of every model on every log.

    Parameters
    ----------
    comparisons : dict
        kind → OpenLoopComparison (from :func:`open_loop_validation`).

    Returns
    -------
    pandas.DataFrame
        Index (log, model key); columns ``rms_mm`` (RMS position error [mm]),
        ``max_mm`` [mm], ``relative_rms`` [-] (RMS error / RMS position),
        ``final_ratio`` (x_model/x_log at the end [-]), ``final_error_pct``
        (|x_model − x_log|/|x_log| at the end [%]) and ``ratio_at_1s``
        (x_model/x_log at t = 1 s [-], the thesis's fig. 5.3 statement; NaN, not
        defined, where the log has not moved yet at 1 s — the ramp of fig. 5.2).
    """
    rows = []
    for kind, comp in comparisons.items():
        for key, m in comp.metrics.items():
            rows.append(dict(log=kind, model=key, rms_mm=m.rms * 1e3, max_mm=m.max_abs * 1e3,
                             relative_rms=m.relative_rms, final_ratio=m.final_ratio,
                             final_error_pct=100 * abs(m.final_ratio - 1),
                             ratio_at_1s=_ratio_at(comp.data, key, 1.0)))
    return pd.DataFrame(rows).set_index(["log", "model"])


def travel_asymmetry(comparison: idf.OpenLoopComparison) -> pd.DataFrame:
    """Distance travelled to the right and to the left (fig. 5.4: "farther to the left").

    Parameters
    ----------
    comparison : identification.OpenLoopComparison
        Usually of the sine log.

    Returns
    -------
    pandas.DataFrame
        Index ``log`` and each model key; columns ``right_mm`` (sum of the
        positive position increments [mm]), ``left_mm`` (of the negative ones,
        as a magnitude [mm]), ``left_over_right`` [-] and ``net_drift_mm``
        (final minus initial position [mm]). Symmetric friction gives a ratio
        near 1 on a symmetric input; friction higher for v > 0 gives > 1.
    """
    d = comparison.data
    cols = {"log": d["x_log"].to_numpy()}
    cols.update({k: d[f"x_{k}"].to_numpy() for k in comparison.metrics})
    rows = {}
    for name, x in cols.items():
        dx = np.diff(x)
        right, left = float(dx[dx > 0].sum()), float(-dx[dx < 0].sum())
        rows[name] = dict(right_mm=right * 1e3, left_mm=left * 1e3,
                          left_over_right=left / right if right > 0 else math.inf,
                          net_drift_mm=float(x[-1] - x[0]) * 1e3)
    return pd.DataFrame(rows).T


# ---------------------------------------------------------------------------------------
# EMPS: inverse-dynamic-model least squares on real servo data
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class EmpsStudy:
    """IDIM-LS on the EMPS benchmark (Janot, Gautier, Brunot 2019).

    Attributes
    ----------
    symmetric, asymmetric : identification.IdimFit
        Estimates on the estimation file ``DATA_EMPS.mat``.
    validation : dict
        ``"symmetric"``/``"asymmetric"`` → IdimPrediction on the pulse file
        ``DATA_EMPS_PULSES.mat`` (direct validation: force predicted from the
        measured motion).
    table : pandas.DataFrame
        One row per parameter and model: estimate, standard deviation,
        relative standard deviation [%].
    summary : pandas.DataFrame
        Per model: relative residual on the estimation data [%], relative
        prediction error on the validation file [%], condition number of Φ,
        rows of Φ.
    estimation, pulses : datasets.EmpsData
        The two records.
    """

    symmetric: idf.IdimFit
    asymmetric: idf.IdimFit
    validation: dict
    table: pd.DataFrame
    summary: pd.DataFrame
    estimation: ds.EmpsData
    pulses: ds.EmpsData


def emps_study(**idim_kwargs: Any) -> EmpsStudy | None:
    """IDIM-LS on EMPS, symmetric and asymmetric friction, validated on the pulse file.

    Parameters
    ----------
    **idim_kwargs
        Passed to :func:`identification.idim_ls` (cutoff_hz, order,
        decimation, edge); the defaults are the recipe of the EMPS README
        (100 Hz Butterworth, order 4, decimation 10).

    Returns
    -------
    EmpsStudy or None
        None if the benchmark files are absent; then the reason and where to
        download them (from :func:`datasets.load_emps`) are printed, so that a
        notebook without the data still runs.
    """
    pair = ds.load_emps_pair("this section")
    if pair is None:
        return None
    est, val = pair
    fits = {name: idf.idim_ls(est.t, est.qm, est.force, asymmetric=(name == "asymmetric"),
                              **idim_kwargs)
            for name in ("symmetric", "asymmetric")}
    validation = {name: idf.idim_predict(fit, val.t, val.qm, val.force)
                  for name, fit in fits.items()}
    rows, summary = [], {}
    for name, fit in fits.items():
        for p, th, sd, rel in zip(fit.names, fit.theta, fit.std, fit.relative_std):
            rows.append(dict(model=name, parameter=p, estimate=float(th), std=float(sd),
                             relative_std_pct=100 * float(rel)))
        summary[name] = {"relative residual (estimation) [%]": 100 * fit.relative_residual,
                         "relative error (pulse file) [%]": 100 * validation[name].relative_error,
                         "condition number": fit.condition_number, "rows of Φ": fit.n_samples}
    return EmpsStudy(symmetric=fits["symmetric"], asymmetric=fits["asymmetric"],
                     validation=validation,
                     table=pd.DataFrame(rows).set_index(["model", "parameter"]),
                     summary=pd.DataFrame(summary).T, estimation=est, pulses=val)


def emps_cutoff_sensitivity(study: EmpsStudy,
                            cutoffs: Sequence[float] = (50.0, 100.0, 150.0, 200.0)
                            ) -> pd.DataFrame:
    """Symmetric IDIM estimates for several Butterworth cut-offs (is the result the recipe's?).

    Parameters
    ----------
    study : EmpsStudy
    cutoffs : sequence of float
        Cut-off frequencies [Hz], each below the 500 Hz Nyquist frequency.

    Returns
    -------
    pandas.DataFrame
        Index cut-off [Hz]; columns M [kg], Fv [N·s/m], Fc [N], offset [N],
        relative residual [%] and relative validation error [%].
    """
    if not isinstance(study, EmpsStudy):
        raise ValueError(f"emps_cutoff_sensitivity: study = {study!r} must come from emps_study()")
    est, val = study.estimation, study.pulses
    rows = {}
    for fc in cutoffs:
        fit = idf.idim_ls(est.t, est.qm, est.force, cutoff_hz=float(fc))
        pred = idf.idim_predict(fit, val.t, val.qm, val.force)
        rows[float(fc)] = {**fit.as_dict(), "residual [%]": 100 * fit.relative_residual,
                           "validation error [%]": 100 * pred.relative_error}
    out = pd.DataFrame(rows).T
    out.index.name = "cut-off [Hz]"
    return out
