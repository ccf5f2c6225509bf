"""Model identification of thesis ch. 5, and the inverse-dynamic-model LS of the EMPS benchmark.

- :func:`fit_steady_state` — least squares on steady glides, eqs. (5.7)–(5.8),
  with the Stribeck term in its corrected form (ERRATA E1); its
  direction-dependent variant :func:`fit_steady_state_directional` (the
  thesis's future work, §8.2) and :func:`scan_stribeck_velocity`, which shows
  how the residual depends on the hand-picked v_s.
- :func:`fit_velocity_step` — τ and v_ss of eq. (5.12) by nonlinear least
  squares, β and m from eq. (5.13).
- :func:`bristle_damping` — σ1 from the linearised presliding dynamics,
  eqs. (5.14)–(5.15), with ω_n = √(σ0/m) (ERRATA E6).
- :func:`idim_ls`, :func:`idim_predict` — inverse-dynamic-model least squares
  (zero-phase Butterworth, central differences, parallel filtering and
  decimation), the recipe published with the EMPS benchmark (Janot, Gautier, Brunot 2019).
- :func:`compare_open_loop` — replay a logged open-loop voltage on models and
  compare positions (figs. 5.2–5.4).
- :class:`Record` — a user's own log (DataFrame, CSV, Parquet, ``.mat``) with
  named columns and units, validated on load; :func:`identify` — a full LuGre
  model from records (glides by eq. 5.8, the mass by IDIM, then output error
  on every parameter) with standard errors, 95 % intervals, correlations and
  a verdict per parameter; :func:`validate_model`, :func:`predict_force`,
  :func:`save_model`/:func:`load_model`, and the ``identify`` command
  (:func:`configure_cli`, :func:`run_cli`).

SI units throughout: m, m/s, m/s², N, V, kg, s.
"""

from __future__ import annotations

import importlib.util
import inspect
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize, signal

from . import text
from .params import Cart, DirectionalLuGre, LuGre, Sensing, validate_number

__all__ = [
    "SteadyStateFit", "DirectionalSteadyStateFit", "StribeckScan", "fit_steady_state",
    "fit_steady_state_directional", "scan_stribeck_velocity", "steady_state_regressor",
    "StepFit", "fit_velocity_step", "BristleDamping", "bristle_damping",
    "IdimFit", "IdimPrediction", "idim_regressor", "idim_ls", "idim_predict",
    "LinearViscous", "ErrorMetrics", "OpenLoopComparison", "compare_open_loop",
    "THESIS_LINEAR_BETA",
    # a user's own record and the full LuGre identification (issue 15)
    "Record", "RECORD_ROLES", "MIN_RECORD_SAMPLES", "UNIFORM_TOLERANCE", "FitMetrics",
    "fit_metrics", "simulate_record", "validate_model", "predict_force", "find_glides",
    "identify", "SCORE_BATCHES",
    "Identification", "IDENTIFIED_REL_SE", "WEAK_REL_SE", "VERDICTS", "PARAMETER_INFO",
    "STRIBECK_VELOCITY_RANGE", "parameter_names", "parameter_label", "build_model",
    "model_values", "IdentifiedModel", "save_model", "load_model", "MODEL_FORMAT",
    "configure_cli", "run_cli",
]

#: The linear viscous coefficient of the thesis's "linear model" of figs. 5.2–5.4 [N·s/m].
THESIS_LINEAR_BETA = 5.5

#: Smallest useful max_i e^{−(v_i/v_s)²}: below it the F_S column changes no
#: prediction by more than this fraction of (F_S − F_C), far below any force
#: resolution, so F_S is reported as not identifiable instead of as a number
#: amplified by 1/e (the thesis's "F_S found by extrapolation", §5.3).
MIN_STRIBECK_WEIGHT = 1e-3


def _as_1d(name, values, owner):
    try:
        arr = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{owner}: {name} must be an array of numbers") from None
    if arr.size == 0:
        raise ValueError(f"{owner}: {name} is empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{owner}: {name} contains NaN or infinite values; remove them first")
    return arr


def _ols(A, y, robust=False):
    """Ordinary least squares with standard errors: θ, se, residuals, cov, cond(A), dof.

    ``robust=False``: the classical ``s² (AᵀA)⁻¹``. ``robust=True``: the larger,
    per parameter, of that and the HC3 (jackknife-like) sandwich
    ``(AᵀA)⁻¹ Aᵀ diag(r_i²/(1 − h_i)²) A (AᵀA)⁻¹`` — it does not assume equal
    errors, and it grows without bound for a parameter that rests on a single
    observation (leverage h_i → 1), whose own error the residuals cannot show.
    """
    n, p = A.shape
    theta, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ theta
    dof = n - p
    s2 = float(resid @ resid) / dof if dof > 0 else math.nan
    # (AᵀA)⁻¹ through the SVD of A: the same matrix, without squaring the condition number.
    u, sv, vt = np.linalg.svd(A, full_matrices=False)
    inv = (vt.T / sv**2) @ vt
    cov = s2 * inv
    if robust:
        leverage = np.sum(u**2, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = resid**2 / np.maximum(1.0 - leverage, 0.0) ** 2
        w = np.where(np.isfinite(w), w, np.inf if np.any(resid != 0) else 0.0)
        B = A.T @ (A * w[:, None]) if np.all(np.isfinite(w)) else None
        hc3 = inv @ B @ inv if B is not None else np.full_like(inv, np.inf)
        diag = np.maximum(np.diag(cov), np.diag(hc3))
        cov = cov.copy()
        np.fill_diagonal(cov, diag)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return theta, np.sqrt(np.diag(cov)), resid, cov, cond, dof


# ---------------------------------------------------------------------------------------
# Steady glides, eqs. (5.7)–(5.8)
# ---------------------------------------------------------------------------------------

def steady_state_regressor(v, vs, delta=2.0):
    """Rows a(v) of eq. (5.7) for both signs of v (ERRATA E1).

    ``F_ss = a(v)ᵀ [F_C, F_S, σ2]`` with
    ``a = [(1 − e) sgn v, e sgn v, v]`` and ``e = exp(−|v/v_s|^δ)``, i.e.
    ``F_ss = (F_C + (F_S − F_C) e) sgn v + σ2 v`` — the printed (5.2), (5.6)
    have ``+`` where ``−`` belongs (ERRATA E1); the vector ``a`` printed
    after (5.6) is the correct one.

    Parameters
    ----------
    v : array_like
        Steady velocities [m/s], nonzero.
    vs : float
        Stribeck velocity v_s [m/s], > 0.
    delta : float
        Stribeck exponent δ (2 in the thesis).

    Returns
    -------
    ndarray, shape (n, 3)

    Examples
    --------
    At v = v_s the Stribeck weight is e^{−1}; at −0.1 m/s only Coulomb and viscous remain:

    >>> steady_state_regressor([0.005, -0.1], 0.005).round(4).tolist()
    [[0.6321, 0.3679, 0.005], [-1.0, -0.0, -0.1]]
    """
    v = _as_1d("v", v, "steady_state_regressor")
    vs = validate_number("steady_state_regressor", "vs", vs, low=0, low_open=True,
                         allowed="Stribeck velocity must be > 0 m/s")
    delta = validate_number("steady_state_regressor", "delta", delta, low=0, low_open=True,
                            allowed="Stribeck exponent must be > 0")
    if np.any(v == 0):
        raise ValueError("steady_state_regressor: v contains zeros; a glide has a nonzero "
                         "steady velocity (sgn v must be ±1)")
    e = np.exp(-np.abs(v / vs) ** delta)
    s = np.sign(v)
    return np.column_stack([(1.0 - e) * s, e * s, v])


@dataclass(frozen=True)
class SteadyStateFit:
    """Result of the steady-glide least squares, eqs. (5.7)–(5.8).

    Attributes
    ----------
    Fc, Fs : float
        Coulomb and static friction [N]; when the glides carry no Stribeck
        information (``Fs_identifiable`` false) ``Fs`` is set to ``Fc`` (no
        Stribeck drop) with ``Fs_se = inf``.
    sigma2 : float
        Viscous coefficient σ2 [N·s/m].
    Fc_se, Fs_se, sigma2_se : float
        Standard errors [N, N, N·s/m]: per parameter the larger of the
        classical ``s² (AᵀA)⁻¹`` (``s² = ‖r‖²/(n − p)``) and the HC3 sandwich
        estimate, which does not assume equal errors and stays honest when a
        parameter rests on one glide (F_S, when a single glide reaches the
        Stribeck region: its error cannot show in the residuals); ∞ for a
        parameter that is not identifiable.
    vs, delta : float
        The Stribeck velocity [m/s] and exponent the regressor was built with.
    residuals : ndarray
        ``F − A θ`` [N], one per glide.
    rms_residual : float
        ``‖r‖/√n`` [N].
    condition_number : float
        2-norm condition number of the matrix actually solved.
    Fs_identifiable : bool
        False when max e^{−|v/v_s|^δ} < :data:`MIN_STRIBECK_WEIGHT`: F_S was
        then dropped from the regressor (the limit v_s → 0) and F_C, σ2 come
        from the two remaining columns.
    n : int
        Number of glides.
    """

    Fc: float
    Fs: float
    sigma2: float
    Fc_se: float
    Fs_se: float
    sigma2_se: float
    vs: float
    delta: float
    residuals: np.ndarray
    rms_residual: float
    condition_number: float
    Fs_identifiable: bool
    n: int

    def to_lugre(self, sigma0=1e5, sigma1=495.0):
        """A :class:`LuGre` with these steady-state values and the given σ0 [N/m], σ1 [N·s/m].

        If F_S is not identifiable it is F_C (no Stribeck drop).
        """
        Fs = self.Fs if self.Fs_identifiable else self.Fc
        return LuGre(sigma0=sigma0, sigma1=sigma1, sigma2=self.sigma2, Fc=self.Fc,
                     Fs=max(Fs, self.Fc), vs=self.vs, delta=self.delta)


def _check_glides(v, F, owner):
    v = _as_1d("v", v, owner)
    F = _as_1d("F", F, owner)
    if v.shape != F.shape:
        raise ValueError(f"{owner}: v has {v.size} values but F has {F.size}; one force per "
                         "steady velocity is required")
    return v, F


def fit_steady_state(v, F, vs, delta=2.0, *, min_stribeck_weight=MIN_STRIBECK_WEIGHT):
    """Least-squares F_C, F_S, σ2 from steady glides, eqs. (5.7)–(5.8) with ERRATA E1.

    Solves ``F_ss = A x`` for ``x = [F_C, F_S, σ2]`` with the rows of
    :func:`steady_state_regressor` — the same model for both signs of v
    (symmetric friction). In a steady glide ``m ẍ = 0`` so ``F_ss = K u``
    (eq. 5.1).

    Parameters
    ----------
    v : array_like
        Steady velocities [m/s], nonzero, either sign.
    F : array_like
        Steady friction forces [N] (``K u`` of each glide), same length.
    vs : float
        Stribeck velocity [m/s] (chosen by hand in the thesis; see
        :func:`scan_stribeck_velocity`).
    delta : float
        Stribeck exponent δ.
    min_stribeck_weight : float
        See :data:`MIN_STRIBECK_WEIGHT`.

    Returns
    -------
    SteadyStateFit

    Raises
    ------
    ValueError
        On mismatched or non-finite input, zero velocities, or fewer glides
        than parameters + 1 (no residual left to estimate the uncertainty).

    Examples
    --------
    Exact glides of the §5.4 model, two of them inside the Stribeck region, give back
    F_C, F_S and σ2:

    >>> from frictionlib.friction import steady_state_friction
    >>> v = np.array([-0.3, -0.1, -0.005, -0.002, 0.002, 0.005, 0.1, 0.3])
    >>> fit = fit_steady_state(v, steady_state_friction(LuGre(), v), vs=0.005)
    >>> round(fit.Fc, 6), round(fit.Fs, 6), round(fit.sigma2, 6), fit.Fs_identifiable
    (2.0, 2.15, 4.6, True)

    Glides far above v_s carry no information on F_S, and the fit says so:

    >>> fast = np.array([-0.3, -0.1, -0.05, 0.05, 0.1, 0.3])
    >>> fit = fit_steady_state(fast, steady_state_friction(LuGre(), fast), vs=0.005)
    >>> fit.Fs_identifiable, fit.Fs_se
    (False, inf)
    """
    owner = "fit_steady_state"
    v, F = _check_glides(v, F, owner)
    weight = validate_number(owner, "min_stribeck_weight", min_stribeck_weight, low=0,
                             allowed="must be >= 0")
    A = steady_state_regressor(v, vs, delta)
    identifiable = float(np.max(A[:, 1] * np.sign(v))) >= weight
    cols = [0, 1, 2] if identifiable else [0, 2]
    if v.size < len(cols) + 1:
        raise ValueError(f"{owner}: {v.size} glides for {len(cols)} parameters; at least "
                         f"{len(cols) + 1} are needed to estimate the uncertainty")
    # Without F_S the first column (1 − e) sgn v is sgn v to within the weight: the
    # Coulomb-plus-viscous limit of (5.2).
    theta, se, resid, _, cond, _ = _ols(A[:, cols], F, robust=True)
    if identifiable:
        Fc, Fs, s2 = theta
        Fc_se, Fs_se, s2_se = se
    else:
        (Fc, s2), (Fc_se, s2_se) = theta, se
        # No information on F_S: report the no-Stribeck-drop value F_S = F_C with an
        # infinite standard error, so that the estimate is finite but claims nothing.
        Fs, Fs_se = Fc, math.inf
    return SteadyStateFit(Fc=float(Fc), Fs=float(Fs), sigma2=float(s2), Fc_se=float(Fc_se),
                          Fs_se=float(Fs_se), sigma2_se=float(s2_se), vs=float(vs),
                          delta=float(delta), residuals=resid,
                          rms_residual=float(np.sqrt(np.mean(resid**2))),
                          condition_number=cond, Fs_identifiable=bool(identifiable), n=v.size)


@dataclass(frozen=True)
class DirectionalSteadyStateFit:
    """Separate steady-state fits for v > 0 and v < 0 (thesis §5.4, §8.2).

    Attributes
    ----------
    positive, negative : SteadyStateFit
        Fits on the glides of each sign; the negative one is fitted on
        (−v, −F) so its F_C, F_S, σ2 are magnitudes, comparable with the
        positive ones.
    difference : dict
        ``{"Fc", "Fs", "sigma2"}`` → positive − negative [N, N, N·s/m].
    difference_se : dict
        Standard errors of the differences (independent fits: root sum of squares).
    z_scores : dict
        difference / difference_se (NaN where a parameter is not identifiable).
    """

    positive: SteadyStateFit
    negative: SteadyStateFit
    difference: dict
    difference_se: dict
    z_scores: dict

    def direction_dependent(self, z_threshold=3.0):
        """Whether any parameter differs between directions by > ``z_threshold`` standard errors."""
        return any(abs(z) > z_threshold for z in self.z_scores.values() if math.isfinite(z))

    def to_lugre(self, sigma0=1e5, sigma1=495.0):
        """A :class:`DirectionalLuGre` with these values and the given σ0 [N/m], σ1 [N·s/m]."""
        return DirectionalLuGre(self.positive.to_lugre(sigma0, sigma1),
                                self.negative.to_lugre(sigma0, sigma1))


def fit_steady_state_directional(v, F, vs, delta=2.0, *,
                                 min_stribeck_weight=MIN_STRIBECK_WEIGHT):
    """Direction-dependent F_C, F_S, σ2: eq. (5.8) on each sign of v separately.

    Parameters
    ----------
    v, F : array_like
        Steady velocities [m/s] and forces [N]; both signs must be present,
        each with at least 4 glides.
    vs : float or (float, float)
        Stribeck velocity [m/s], or (v_s for v > 0, v_s for v < 0).
    delta : float
        Stribeck exponent δ.
    min_stribeck_weight : float
        See :data:`MIN_STRIBECK_WEIGHT`.

    Returns
    -------
    DirectionalSteadyStateFit
    """
    owner = "fit_steady_state_directional"
    v, F = _check_glides(v, F, owner)
    if np.ndim(vs) == 0:
        vs_pos = vs_neg = vs
    else:
        if len(vs) != 2:
            raise ValueError(f"{owner}: vs = {vs!r}; give one value or (vs_pos, vs_neg)")
        vs_pos, vs_neg = vs
    pos, neg = v > 0, v < 0
    if pos.sum() < 4 or neg.sum() < 4:
        raise ValueError(f"{owner}: {int(pos.sum())} glides with v > 0 and {int(neg.sum())} "
                         "with v < 0; each direction needs at least 4")
    fit_p = fit_steady_state(v[pos], F[pos], vs_pos, delta, min_stribeck_weight=min_stribeck_weight)
    fit_n = fit_steady_state(-v[neg], -F[neg], vs_neg, delta,
                             min_stribeck_weight=min_stribeck_weight)
    diff, diff_se, z = {}, {}, {}
    for name in ("Fc", "Fs", "sigma2"):
        diff[name] = getattr(fit_p, name) - getattr(fit_n, name)
        diff_se[name] = math.hypot(getattr(fit_p, name + "_se"), getattr(fit_n, name + "_se"))
        ok = math.isfinite(diff[name]) and math.isfinite(diff_se[name]) and diff_se[name] > 0
        z[name] = diff[name] / diff_se[name] if ok else math.nan
    return DirectionalSteadyStateFit(fit_p, fit_n, diff, diff_se, z)


@dataclass(frozen=True)
class StribeckScan:
    """Residual of eq. (5.8) as a function of the hand-picked v_s.

    Attributes
    ----------
    vs : ndarray
        The scanned Stribeck velocities [m/s].
    rms_residual : ndarray
        RMS residual [N] of the fit at each v_s.
    Fs_identifiable : ndarray of bool
        Whether F_S was estimable at each v_s.
    fits : tuple of SteadyStateFit
        The fit at each v_s.
    best_vs : float
        The v_s of the smallest residual [m/s]. When the residual is flat
        (glides far above v_s) this choice means nothing: look at the curve.
    """

    vs: np.ndarray
    rms_residual: np.ndarray
    Fs_identifiable: np.ndarray
    fits: tuple
    best_vs: float


def scan_stribeck_velocity(v, F, vs_values, delta=2.0):
    """Fit eq. (5.8) for each v_s in ``vs_values`` and tabulate the residual.

    The thesis picks v_s by hand (0.01 m/s, later 0.005 m/s, §5.3): glides
    far faster than v_s carry no information on it, which this scan makes
    visible as a flat residual.

    Parameters
    ----------
    v, F : array_like
        Steady velocities [m/s] and forces [N].
    vs_values : array_like
        Stribeck velocities to try [m/s], all > 0.
    delta : float
        Stribeck exponent δ.

    Returns
    -------
    StribeckScan
    """
    grid = _as_1d("vs_values", vs_values, "scan_stribeck_velocity")
    if np.any(grid <= 0):
        raise ValueError("scan_stribeck_velocity: every v_s must be > 0 m/s")
    fits = tuple(fit_steady_state(v, F, float(vs), delta) for vs in grid)
    rms = np.array([f.rms_residual for f in fits])
    return StribeckScan(vs=grid, rms_residual=rms,
                        Fs_identifiable=np.array([f.Fs_identifiable for f in fits]),
                        fits=fits, best_vs=float(grid[int(np.argmin(rms))]))


# ---------------------------------------------------------------------------------------
# Velocity step, eqs. (5.9)–(5.13)
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StepFit:
    """First-order fit of a velocity step response, eqs. (5.12)–(5.13).

    Attributes
    ----------
    tau, tau_se : float
        Time constant τ = m/β and its standard error [s].
    v_ss, v_ss_se : float
        Steady velocity and standard error [m/s].
    beta, beta_se : float
        β = (K A − F_C)/v_ss [N·s/m] (eq. 5.13; F_C = 0 as in the thesis).
    m, m_se : float
        Mass m = τ β [kg] (from τ = m/β), its standard error propagated with
        the τ–v_ss covariance.
    amplitude, K, coulomb : float
        The step A [V], force constant [N/V] and Coulomb force [N] used.
    residuals : ndarray
        Measured minus fitted velocity [m/s] over the fitted samples.
    rms_residual : float
        [m/s].
    """

    tau: float
    tau_se: float
    v_ss: float
    v_ss_se: float
    beta: float
    beta_se: float
    m: float
    m_se: float
    amplitude: float
    K: float
    coulomb: float
    residuals: np.ndarray
    rms_residual: float


def _step_model(t, tau, v_ss):
    return v_ss * (1.0 - np.exp(-t / tau))


def fit_velocity_step(t, v, amplitude, K, *, t_step=0.0, coulomb=0.0):
    """τ and v_ss of eq. (5.12) by nonlinear least squares; β and m from (5.13).

    Fits ``v(t) = v_ss (1 − e^{−(t − t_step)/τ})`` to the samples with
    t ≥ t_step (scipy ``curve_fit``). The thesis's linear model
    ``m v̇ + β v = K u`` (5.9) gives ``v_ss = K A/β`` (5.13) and ``τ = m/β``.
    A cart with Coulomb friction F_C obeys ``m v̇ + β v = K A − F_C`` above
    the Stribeck region, hence ``β = (K A − F_C)/v_ss``: pass ``coulomb`` to
    use that form (the default 0 is the thesis's eq. 5.13; it overestimates
    β and m by the factor K A/(K A − F_C)).

    Parameters
    ----------
    t : array_like
        Sample times [s], increasing.
    v : array_like
        Measured velocity [m/s] (if it is a backward difference of positions,
        it describes the velocity half a sample earlier: shift ``t`` by −δt/2).
    amplitude : float
        Step amplitude A [V], nonzero.
    K : float
        Force constant [N/V], nonzero.
    t_step : float
        Time of the step [s].
    coulomb : float
        Coulomb friction F_C [N] opposing the motion, ≥ 0.

    Returns
    -------
    StepFit

    Raises
    ------
    ValueError
        On bad input, too few samples after the step, or a fit that fails.
    """
    owner = "fit_velocity_step"
    t = _as_1d("t", t, owner)
    v = _as_1d("v", v, owner)
    if t.shape != v.shape:
        raise ValueError(f"{owner}: t has {t.size} samples but v has {v.size}")
    if np.any(np.diff(t) <= 0):
        raise ValueError(f"{owner}: t must be strictly increasing")
    A = validate_number(owner, "amplitude", amplitude, allowed="step amplitude in V, nonzero")
    K = validate_number(owner, "K", K, allowed="force constant in N/V, nonzero")
    if A == 0 or K == 0:
        raise ValueError(f"{owner}: amplitude = {A} V, K = {K} N/V; both must be nonzero")
    t_step = validate_number(owner, "t_step", t_step, allowed="step time in s")
    coulomb = validate_number(owner, "coulomb", coulomb, low=0, allowed="Coulomb force >= 0 N")
    if coulomb >= abs(K * A):
        raise ValueError(f"{owner}: coulomb = {coulomb} N >= |K A| = {abs(K * A)} N; the "
                         "step would not move the cart")
    after = t >= t_step
    if after.sum() < 10:
        raise ValueError(f"{owner}: only {int(after.sum())} samples after t_step = {t_step} s; "
                         "need at least 10")
    ts, vs = t[after] - t_step, v[after]
    # Initial guesses: the mean of the last tenth for v_ss, the 63 % crossing for τ.
    tail = max(1, ts.size // 10)
    v0 = float(np.mean(vs[-tail:]))
    if v0 == 0 or np.sign(v0) != np.sign(K * A):
        raise ValueError(f"{owner}: the final velocity {v0} m/s does not follow the step's "
                         "direction; is this a step response?")
    crossed = np.nonzero(np.abs(vs) >= 0.632 * abs(v0))[0]
    tau0 = float(ts[crossed[0]]) if crossed.size and ts[crossed[0]] > 0 else float(ts[-1]) / 5
    try:
        popt, pcov = optimize.curve_fit(_step_model, ts, vs, p0=(tau0, v0),
                                        bounds=([1e-9, -np.inf], [np.inf, np.inf]))
    except (RuntimeError, optimize.OptimizeWarning) as exc:
        raise ValueError(f"{owner}: the nonlinear least squares did not converge ({exc})") from None
    tau, v_ss = (float(p) for p in popt)
    tau_se, v_ss_se = (float(s) for s in np.sqrt(np.diag(pcov)))
    drive = K * A - math.copysign(coulomb, K * A)
    beta = drive / v_ss
    beta_se = abs(beta) * v_ss_se / abs(v_ss)
    m = tau * beta
    # m = τ (K A − F_C)/v_ss: relative variance (σ_τ/τ)² + (σ_v/v)² − 2 cov/(τ v).
    rel_var = (tau_se / tau) ** 2 + (v_ss_se / v_ss) ** 2 - 2 * pcov[0, 1] / (tau * v_ss)
    m_se = abs(m) * math.sqrt(max(rel_var, 0.0))
    resid = vs - _step_model(ts, tau, v_ss)
    return StepFit(tau=tau, tau_se=tau_se, v_ss=v_ss, v_ss_se=v_ss_se, beta=float(beta),
                   beta_se=float(beta_se), m=float(m), m_se=float(m_se), amplitude=A, K=K,
                   coulomb=coulomb, residuals=resid,
                   rms_residual=float(np.sqrt(np.mean(resid**2))))


# ---------------------------------------------------------------------------------------
# Presliding damping, eqs. (5.14)–(5.15)
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BristleDamping:
    """σ1 from the linearised presliding dynamics, eqs. (5.14)–(5.15).

    Attributes
    ----------
    sigma1 : float
        Bristle damping σ1 = 2 m ξ ω_n − σ2 [N·s/m].
    omega_n : float
        Presliding natural frequency ω_n = √(σ0/m) [rad/s] (ERRATA E6:
        223.6 rad/s for σ0 = 10⁵ N/m, m = 2 kg, not the printed 250).
    xi : float
        The chosen damping ratio ξ.
    """

    sigma1: float
    omega_n: float
    xi: float


def bristle_damping(m, sigma0, xi, sigma2):
    """σ1 for a chosen presliding damping ratio ξ, eqs. (5.14)–(5.15), ERRATA E6.

    Linearising about z = 0, ẋ = 0 with x = z gives
    ``m ẍ + (σ1 + σ2) ẋ + σ0 x = 0`` (5.14); matching
    ``s² + 2 ξ ω_n s + ω_n²`` (5.15) gives ``σ0 = m ω_n²`` and
    ``σ1 + σ2 = 2 m ξ ω_n``.

    Parameters
    ----------
    m : float
        Mass [kg], > 0.
    sigma0 : float
        Bristle stiffness [N/m], > 0.
    xi : float
        Damping ratio ξ, > 0.
    sigma2 : float
        Viscous coefficient [N·s/m], ≥ 0.

    Returns
    -------
    BristleDamping

    Raises
    ------
    ValueError
        On non-physical input, or if 2 m ξ ω_n < σ2 (σ1 would be negative).

    Examples
    --------
    Critical damping (ξ = 1) of the 2 kg cart on σ0 = 10⁵ N/m bristles:

    >>> b = bristle_damping(2.0, 1e5, 1.0, 4.6)
    >>> round(b.omega_n, 1), round(b.sigma1, 1)   # 223.6 rad/s, not the printed 250 (E6)
    (223.6, 889.8)
    """
    owner = "bristle_damping"
    m = validate_number(owner, "m", m, low=0, low_open=True, allowed="mass must be > 0 kg")
    sigma0 = validate_number(owner, "sigma0", sigma0, low=0, low_open=True,
                             allowed="stiffness must be > 0 N/m")
    xi = validate_number(owner, "xi", xi, low=0, low_open=True, allowed="damping ratio must be > 0")
    sigma2 = validate_number(owner, "sigma2", sigma2, low=0,
                             allowed="viscous coefficient >= 0 N·s/m")
    omega_n = math.sqrt(sigma0 / m)
    sigma1 = 2.0 * m * xi * omega_n - sigma2
    if sigma1 < 0:
        raise ValueError(f"{owner}: ξ = {xi} gives σ1 = {sigma1:.4g} N·s/m < 0 (σ2 = {sigma2} "
                         f"alone damps more); choose ξ >= {sigma2 / (2 * m * omega_n):.4g}")
    return BristleDamping(sigma1=sigma1, omega_n=omega_n, xi=xi)


# ---------------------------------------------------------------------------------------
# Inverse dynamic model least squares (EMPS recipe)
# ---------------------------------------------------------------------------------------

#: Parameter names of the IDIM models.
IDIM_PARAMETERS = {
    "symmetric": ("M", "Fv", "Fc", "offset"),
    "asymmetric": ("M", "Fv_pos", "Fv_neg", "Fc_pos", "Fc_neg"),
}


@dataclass(frozen=True)
class IdimFit:
    """Inverse-dynamic-model least squares ``y = Φ θ`` (EMPS README recipe).

    Model ``y = M q̈ + Fv q̇ + Fc sgn q̇ + offset`` (symmetric) or, with
    ``asymmetric=True``, ``M q̈ + Fv± q̇ + Fc+ [q̇>0] − Fc− [q̇<0]`` with
    separate coefficients for each direction. There is no offset in the
    asymmetric model: ``[q̇>0]`` and ``[q̇<0]`` add up to the offset's column
    of ones, so an offset would make Φ singular; it is absorbed,
    ``Fc+ = Fc + offset`` and ``Fc− = Fc − offset``.

    Attributes
    ----------
    names : tuple of str
        Parameter names: M [kg], Fv [N·s/m], Fc [N], offset [N] (or the
        asymmetric ones).
    theta : ndarray
        Estimates, in the order of ``names``.
    std : ndarray
        Standard deviations ``√diag(s² (ΦᵀΦ)⁻¹)``, ``s² = ‖r‖²/(N − p)``.
    relative_std : ndarray
        ``std/|θ|`` (fraction; ×100 for %).
    relative_residual : float
        ``‖y − Φ θ‖/‖y‖``.
    condition_number : float
        2-norm condition number of Φ (columns in SI units).
    n_samples : int
        Rows of Φ after edge removal and decimation.
    settings : dict
        cutoff_hz, order, decimation, edge, sample_rate, asymmetric.
    """

    names: tuple
    theta: np.ndarray
    std: np.ndarray
    relative_std: np.ndarray
    relative_residual: float
    condition_number: float
    n_samples: int
    settings: dict

    def as_dict(self):
        """``{name: estimate}``."""
        return dict(zip(self.names, (float(x) for x in self.theta)))


@dataclass(frozen=True)
class IdimPrediction:
    """Force predicted by an :class:`IdimFit` on another record.

    Attributes
    ----------
    t : ndarray
        Times of the decimated samples [s].
    measured : ndarray
        Measured force, filtered and decimated like the regressor [N].
    predicted : ndarray
        ``Φ θ`` [N].
    relative_error : float
        ``‖measured − predicted‖/‖measured‖``.
    """

    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    relative_error: float


def _idim_settings(t, cutoff_hz, order, decimation, edge):
    owner = "idim_ls"
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError(f"{owner}: t must be strictly increasing")
    fs = 1.0 / float(np.median(dt))
    if np.max(np.abs(dt * fs - 1.0)) > 0.01:
        raise ValueError(f"{owner}: the samples are not uniformly spaced (within 1 %); "
                         "resample first")
    cutoff_hz = validate_number(owner, "cutoff_hz", cutoff_hz, low=0, high=fs / 2, low_open=True,
                                high_open=True,
                                allowed=f"cut-off must lie in (0, {fs / 2:g}) Hz (Nyquist)")
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 12:
        raise ValueError(f"{owner}: order = {order!r}; the Butterworth order must be an "
                         "integer from 1 to 12")
    if isinstance(decimation, bool) or not isinstance(decimation, int) or decimation < 1:
        raise ValueError(f"{owner}: decimation = {decimation!r}; must be an integer >= 1")
    if edge is None:
        # Ten periods of the cut-off: the filtfilt start-up transient has decayed
        # by then for any order up to 12.
        edge = int(math.ceil(10 * fs / cutoff_hz))
    if isinstance(edge, bool) or not isinstance(edge, int) or edge < 0:
        raise ValueError(f"{owner}: edge = {edge!r}; must be an integer >= 0 samples")
    if t.size <= 2 * edge + 10 * decimation:
        raise ValueError(f"{owner}: {t.size} samples are too few for edge = {edge} and "
                         f"decimation = {decimation}")
    return fs, cutoff_hz, edge


def idim_regressor(q, sample_rate, *, cutoff_hz=100.0, order=4, asymmetric=False):
    """Filtered velocity, acceleration and the IDIM regressor Φ at the full rate.

    ``q`` is low-passed with a zero-phase Butterworth filter (forward and
    backward, ``scipy.signal.sosfiltfilt``), then differentiated twice by
    central differences (``numpy.gradient``).

    Parameters
    ----------
    q : array_like
        Measured position [m].
    sample_rate : float
        [Hz].
    cutoff_hz : float
        Butterworth cut-off [Hz].
    order : int
        Butterworth order (the forward-backward pass doubles it).
    asymmetric : bool
        Columns of the asymmetric model (see :class:`IdimFit`).

    Returns
    -------
    Phi : ndarray, shape (n, 4) or (n, 5)
    qd, qdd : ndarray
        Velocity [m/s] and acceleration [m/s²].
    """
    q = _as_1d("q", q, "idim_regressor")
    sos = signal.butter(order, cutoff_hz, btype="low", fs=sample_rate, output="sos")
    qf = signal.sosfiltfilt(sos, q)
    dt = 1.0 / sample_rate
    qd = np.gradient(qf, dt)
    qdd = np.gradient(qd, dt)
    sgn = np.sign(qd)
    if asymmetric:
        pos, neg = (qd > 0).astype(float), (qd < 0).astype(float)
        Phi = np.column_stack([qdd, qd * pos, qd * neg, pos, -neg])
    else:
        Phi = np.column_stack([qdd, qd, sgn, np.ones_like(qd)])
    return Phi, qd, qdd


def _parallel_filter(columns, decimation, edge):
    """Drop the edges, then low-pass and decimate every column alike ("parallel filtering")."""
    trimmed = columns[edge:columns.shape[0] - edge] if edge else columns
    if decimation == 1:
        return trimmed
    # scipy's decimate: order-8 Chebyshev I at 0.8 × the new Nyquist, applied
    # forward and backward (zero phase) so the columns stay aligned with y.
    return signal.decimate(trimmed, decimation, ftype="iir", axis=0, zero_phase=True)


def idim_ls(t, q, force, *, asymmetric=False, cutoff_hz=100.0, order=4, decimation=10,
            edge=None):
    """Inverse-dynamic-model least squares on a servo record (EMPS recipe).

    Steps (the EMPS benchmark's published recipe): zero-phase Butterworth low-pass
    of ``q``; central differences for q̇, q̈; drop ``edge`` samples at both
    ends (the filter's start-up); low-pass and decimate every column of Φ and
    the force alike (parallel filtering); solve ``y = Φ θ`` by least squares,
    the machinery of the thesis's eq. (5.8).

    Parameters
    ----------
    t : array_like
        Uniformly spaced times [s].
    q : array_like
        Measured position [m].
    force : array_like
        Measured actuator force [N] (EMPS: ``gtau · vir``).
    asymmetric : bool
        Separate (Fv, Fc) per direction (see :class:`IdimFit`).
    cutoff_hz : float
        Butterworth cut-off [Hz]; well above the closed-loop bandwidth.
    order : int
        Butterworth order.
    decimation : int
        Decimation factor of the parallel filter (1: none).
    edge : int, optional
        Samples dropped at each end before the parallel filter; default ten
        periods of the cut-off.

    Returns
    -------
    IdimFit
    """
    owner = "idim_ls"
    t = _as_1d("t", t, owner)
    q = _as_1d("q", q, owner)
    y = _as_1d("force", force, owner)
    if not (t.shape == q.shape == y.shape):
        raise ValueError(f"{owner}: t, q and force must have the same length "
                         f"({t.size}, {q.size}, {y.size})")
    fs, cutoff_hz, edge = _idim_settings(t, cutoff_hz, order, decimation, edge)
    Phi, _, _ = idim_regressor(q, fs, cutoff_hz=cutoff_hz, order=order, asymmetric=asymmetric)
    filtered = _parallel_filter(np.column_stack([Phi, y]), decimation, edge)
    Phi_d, y_d = filtered[:, :-1], filtered[:, -1]
    theta, std, resid, _, cond, _ = _ols(Phi_d, y_d)
    names = IDIM_PARAMETERS["asymmetric" if asymmetric else "symmetric"]
    with np.errstate(divide="ignore"):
        rel_std = std / np.abs(theta)
    settings = dict(cutoff_hz=cutoff_hz, order=order, decimation=decimation, edge=edge,
                    sample_rate=fs, asymmetric=bool(asymmetric))
    return IdimFit(names=names, theta=theta, std=std, relative_std=rel_std,
                   relative_residual=float(np.linalg.norm(resid) / np.linalg.norm(y_d)),
                   condition_number=cond, n_samples=int(y_d.size), settings=settings)


def idim_predict(fit, t, q, force):
    """Predict the force of another record with an :class:`IdimFit` (direct validation).

    The record is processed exactly like the estimation data (same filter,
    edges and parallel decimation, from ``fit.settings``); the prediction
    ``Φ θ`` is compared with the measured force.

    Parameters
    ----------
    fit : IdimFit
    t, q, force : array_like
        Times [s], positions [m], measured force [N] of the validation record.

    Returns
    -------
    IdimPrediction
    """
    if not isinstance(fit, IdimFit):
        raise ValueError(f"idim_predict: fit = {fit!r} must be an IdimFit from idim_ls")
    owner = "idim_predict"
    t = _as_1d("t", t, owner)
    q = _as_1d("q", q, owner)
    y = _as_1d("force", force, owner)
    if not (t.shape == q.shape == y.shape):
        raise ValueError(f"{owner}: t, q and force must have the same length")
    s = fit.settings
    fs, _, edge = _idim_settings(t, s["cutoff_hz"], s["order"], s["decimation"], s["edge"])
    Phi, _, _ = idim_regressor(q, fs, cutoff_hz=s["cutoff_hz"], order=s["order"],
                               asymmetric=s["asymmetric"])
    filtered = _parallel_filter(np.column_stack([Phi, y, t]), s["decimation"], edge)
    t_d = t[edge:t.size - edge][::s["decimation"]][:filtered.shape[0]]
    predicted = filtered[:, :-2] @ fit.theta
    measured = filtered[:, -2]
    return IdimPrediction(t=t_d, measured=measured, predicted=predicted,
                          relative_error=float(np.linalg.norm(measured - predicted)
                                               / np.linalg.norm(measured)))


# ---------------------------------------------------------------------------------------
# Open-loop validation, figs. 5.2–5.4
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LinearViscous:
    """The thesis's "linear model" friction ``F = β ẋ`` (figs. 5.2–5.4).

    Parameters
    ----------
    beta : float
        Viscous coefficient β [N·s/m], > 0 (5.5 in the thesis).
    """

    beta: float = THESIS_LINEAR_BETA

    def __post_init__(self):
        object.__setattr__(self, "beta", validate_number(
            "LinearViscous", "beta", self.beta, low=0, low_open=True,
            allowed="viscous coefficient must be > 0 N·s/m"))


@dataclass(frozen=True)
class ErrorMetrics:
    """Position-error measures of one model against a log.

    Attributes
    ----------
    rms : float
        RMS of x_model − x_log over the log [m].
    max_abs : float
        Largest |x_model − x_log| [m].
    final : float
        x_model − x_log at the last sample [m].
    relative_rms : float
        rms / RMS(x_log) [-].
    final_ratio : float
        x_model/x_log at the last sample [-] (thesis: "more than 3 times").
    """

    rms: float
    max_abs: float
    final: float
    relative_rms: float
    final_ratio: float


@dataclass(frozen=True)
class OpenLoopComparison:
    """Simulated vs logged positions.

    Attributes
    ----------
    data : pandas.DataFrame
        ``t`` [s], ``u`` [V], ``x_log`` [m], and per model ``x_<name>`` and
        ``error_<name>`` = x_model − x_log [m], over time.
    metrics : dict
        model name → :class:`ErrorMetrics`.
    """

    data: pd.DataFrame
    metrics: dict


def _simulate_linear(beta, cart, t, u):
    """Exact ZOH response of ``m v̇ + β v = K u`` from rest, sampled at t [m]."""
    dt = np.diff(t)
    a = np.exp(-beta / cart.m * dt)
    x = np.zeros(t.size)
    v = 0.0
    for k in range(t.size - 1):
        v_eq = cart.K * u[k] / beta
        # Exact integral of v over the step: x gains v_eq dt + (v − v_eq)(1 − a) m/β.
        x[k + 1] = x[k] + v_eq * dt[k] + (v - v_eq) * (1.0 - a[k]) * cart.m / beta
        v = v_eq + (v - v_eq) * a[k]
    return x


def _simulate_lugre(friction, cart, t, u):
    from .simulation import simulate_open_loop

    fs = 1.0 / float(np.median(np.diff(t)))
    t0 = float(t[0])

    def voltage(time):
        # Replay the logged (applied) voltage as a zero-order hold.
        return float(u[min(u.size - 1, max(0, int(round((time - t0) * fs))))])

    # Ideal sensing and no DAC: u is already the applied voltage of the log.
    res = simulate_open_loop(voltage, float(t[-1] - t0), fs, friction=friction, cart=cart,
                             sensing=Sensing.ideal())
    return res.data["x"].to_numpy()[: t.size]


def compare_open_loop(log, models=None, cart=None):
    """Replay a logged open-loop voltage on friction models and compare positions.

    The thesis's figs. 5.2–5.4 compare the measured cart position with the
    "nonlinear model" (LuGre, eqs. 4.1–4.2) and the "linear model"
    ``F = β ẋ`` with β = 5.5 N·s/m. Each model starts from rest at the log's
    first position; the logged voltage is held between samples.

    Parameters
    ----------
    log : pandas.DataFrame
        Columns ``t`` [s] (uniform), ``u`` [V] (applied), and ``x_meas`` or
        ``x`` [m].
    models : dict, optional
        name → :class:`LuGre`, :class:`DirectionalLuGre` or
        :class:`LinearViscous`. Default: ``{"lugre": LuGre(), "linear":
        LinearViscous(5.5)}`` (the thesis's two).
    cart : Cart, optional
        Mass and force constant (default thesis cart).

    Returns
    -------
    OpenLoopComparison
    """
    if not isinstance(log, pd.DataFrame):
        raise ValueError(f"compare_open_loop: log must be a pandas DataFrame, got {type(log)}")
    xcol = "x_meas" if "x_meas" in log else "x"
    for col in ("t", "u", xcol):
        if col not in log:
            raise ValueError(f"compare_open_loop: log has no column {col!r}; needs t [s], "
                             "u [V] and x_meas or x [m]")
    models = {"lugre": LuGre(), "linear": LinearViscous()} if models is None else models
    if not isinstance(models, dict) or not models:
        raise ValueError("compare_open_loop: models must be a non-empty dict name → model")
    cart = Cart() if cart is None else cart
    if not isinstance(cart, Cart):
        raise ValueError(f"compare_open_loop: cart = {cart!r} is not a Cart")
    t = _as_1d("log.t", log["t"], "compare_open_loop")
    u = _as_1d("log.u", log["u"], "compare_open_loop")
    x_log = _as_1d("log.x", log[xcol], "compare_open_loop")
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise ValueError("compare_open_loop: t must be increasing with at least 3 samples")
    x_rel = x_log - x_log[0]
    out = {"t": t, "u": u, "x_log": x_rel}
    metrics = {}
    for name, model in models.items():
        if isinstance(model, LinearViscous):
            x_sim = _simulate_linear(model.beta, cart, t, u)
        elif isinstance(model, (LuGre, DirectionalLuGre)):
            x_sim = _simulate_lugre(model, cart, t, u)
        else:
            raise ValueError(f"compare_open_loop: model {name!r} = {model!r}; allowed are "
                             "LuGre, DirectionalLuGre and LinearViscous")
        err = x_sim - x_rel
        rms_log = float(np.sqrt(np.mean(x_rel**2)))
        metrics[name] = ErrorMetrics(
            rms=float(np.sqrt(np.mean(err**2))), max_abs=float(np.max(np.abs(err))),
            final=float(err[-1]),
            relative_rms=float(np.sqrt(np.mean(err**2)) / rms_log) if rms_log > 0 else math.inf,
            final_ratio=float(x_sim[-1] / x_rel[-1]) if x_rel[-1] != 0 else math.inf)
        out[f"x_{name}"] = x_sim
        out[f"error_{name}"] = err
    return OpenLoopComparison(pd.DataFrame(out), metrics)


# ---------------------------------------------------------------------------------------
# A user's own record: one validated type for every file format
# ---------------------------------------------------------------------------------------

#: The roles a record's columns can play, with their units.
RECORD_ROLES = {
    "t": "time [s], strictly increasing and uniformly spaced",
    "x": "position [m]",
    "counts": "position as encoder counts [-], with count_size [m]",
    "u": "drive input as a voltage [V], with K [N/V]",
    "force": "drive input as a force [N]",
    "x_ref": "reference position [m] (optional; closed-loop records)",
}

#: Fewest samples a record may have: identify fits up to 12 parameters and estimates the
#: residual correlation; below this the standard errors are not worth printing.
MIN_RECORD_SAMPLES = 50

#: Largest relative deviation of one time step from the median step (a uniform axis).
UNIFORM_TOLERANCE = 0.01


def _column_values(owner, role, source, values):
    """Float array of one column; non-numbers and NaN/inf are reported with their row."""
    raw = np.asarray(values).ravel()
    try:
        arr = raw.astype(float)
    except (TypeError, ValueError):
        arr = pd.to_numeric(pd.Series(raw), errors="coerce").to_numpy(dtype=float)
        bad = np.nonzero(~np.isfinite(arr))[0]
        i = int(bad[0])
        raise ValueError(f"{owner}: column {source!r} ({role}): row {i} is {raw[i]!r}, not a "
                         "number; nothing was dropped: fix the file or cut the record "
                         "explicitly (Record.segment)") from None
    bad = np.nonzero(~np.isfinite(arr))[0]
    if bad.size:
        i = int(bad[0])
        # In words, not as the float's repr: a reader meets this message in a table.
        what = ("a missing value (not a number)" if math.isnan(arr[i])
                else f"an infinite value ({'+' if arr[i] > 0 else '−'}∞)")
        count = "it is the only one" if bad.size == 1 else f"{bad.size} such rows in all"
        raise ValueError(f"{owner}: column {source!r} ({role}): row {i} is {what} ({count}); "
                         "nothing was dropped: fix the file or cut the record explicitly "
                         "(Record.segment)")
    return arr


@dataclass(frozen=True)
class Record:
    """One logged experiment on a servo: time, position and drive input, validated.

    Build it with :meth:`from_frame`, :meth:`from_csv`, :meth:`from_parquet`,
    :meth:`from_mat` or :meth:`load` (by file suffix); the constructor itself
    takes arrays. Rows are numbered from 0 (the first data row after any
    header). Nothing is ever dropped, sorted or interpolated silently: a
    malformed record raises ``ValueError`` naming the column and the first
    bad row, and resampling happens only when asked (:meth:`resample`).

    Attributes
    ----------
    t : ndarray
        Time [s], strictly increasing, uniformly spaced (each step within
        :data:`UNIFORM_TOLERANCE` of the median).
    x : ndarray
        Position [m] (encoder counts are converted with ``resolution``).
    u : ndarray or None
        Drive input as a voltage [V]; the force is ``K u``.
    force : ndarray or None
        Drive input as a force [N] (instead of ``u``).
    K : float or None
        Force constant [N/V], required with ``u``.
    resolution : float or None
        Size of one encoder count [m], if the position is quantised.
    x_ref : ndarray or None
        Reference position [m] of a closed-loop record.
    name : str
        A label for tables.
    source : str
        Where it came from (file, columns).

    Raises
    ------
    ValueError
        If a column has non-finite values, the record has fewer than
        :data:`MIN_RECORD_SAMPLES` rows, the time axis is not strictly
        increasing or not uniform, the position or the input is constant, or
        the input is given both or neither as ``u`` and ``force``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(200) / 1000.0
    >>> rec = Record(t=t, x=0.5 * t**2, u=np.where(t > 0.05, 3.0, 0.0), K=0.667)
    >>> rec.sample_rate, rec.n, round(float(rec.drive_force.max()), 4)
    (1000.0, 200, 2.001)
    >>> Record(t=t[::-1], x=t, u=t, K=1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Record: column 't' (t): row 1 has t = 0.198 s, not later than row 0 (0.199 s)...
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray | None = None
    force: np.ndarray | None = None
    K: float | None = None
    resolution: float | None = None
    x_ref: np.ndarray | None = None
    name: str = "record"
    source: str = ""
    columns: tuple = ()

    def __post_init__(self):
        owner = "Record"
        names = dict(self.columns) if self.columns else {}

        def col(role):
            return names.get(role, role)

        if (self.u is None) == (self.force is None):
            raise ValueError(f"{owner}: give the drive input either as a voltage u [V] (with K "
                             "[N/V]) or as a force [N], not both and not neither")
        arrays = {"t": self.t, "x": self.x, "u": self.u, "force": self.force,
                  "x_ref": self.x_ref}
        clean = {}
        for role, values in arrays.items():
            if values is None:
                continue
            clean[role] = _column_values(owner, col(role), col(role), values)
            object.__setattr__(self, role, clean[role])
        n = clean["t"].size
        for role, arr in clean.items():
            if arr.size != n:
                raise ValueError(f"{owner}: column {col(role)!r} ({role}) has {arr.size} rows "
                                 f"but {col('t')!r} has {n}; every column needs one value per "
                                 "row")
        if n < MIN_RECORD_SAMPLES:
            raise ValueError(f"{owner}: column {col('t')!r} (t) has {n} rows (rows 0–{n - 1}); "
                             f"at least {MIN_RECORD_SAMPLES} are needed to fit a model and "
                             "estimate its uncertainty")
        t = clean["t"]
        dt = np.diff(t)
        bad = np.nonzero(dt <= 0)[0]
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(f"{owner}: column {col('t')!r} (t): row {i} has t = {t[i]:.6g} s, "
                             f"not later than row {i - 1} ({t[i - 1]:.6g} s); the time axis "
                             "must be strictly increasing (nothing was sorted or dropped)")
        step = float(np.median(dt))
        off = np.nonzero(np.abs(dt / step - 1.0) > UNIFORM_TOLERANCE)[0]
        if off.size:
            i = int(off[0]) + 1
            raise ValueError(f"{owner}: column {col('t')!r} (t): the step from row {i - 1} to "
                             f"row {i} is {dt[i - 1] * 1e3:.6g} ms, the median step is "
                             f"{step * 1e3:.6g} ms (more than {UNIFORM_TOLERANCE:.0%} apart): "
                             "the time axis is not uniform. Resample explicitly if that is "
                             "what you want (Record.from_frame(..., resample=rate) or "
                             "Record.resample)")
        for role in ("x", "u", "force"):
            if role in clean and np.all(clean[role] == clean[role][0]):
                what = ("the record shows no motion" if role == "x" else
                        "one input level cannot separate Coulomb from viscous friction or "
                        "the mass")
                raise ValueError(f"{owner}: column {col(role)!r} ({role}) is constant: every "
                                 f"row equals row 0 ({clean[role][0]:.6g}); {what}, so there "
                                 "is nothing to identify")
        if self.u is not None:
            K = validate_number(owner, "K", self.K, allowed="the force constant in N/V is "
                                "required with a voltage input u, nonzero")
            if K == 0:
                raise ValueError(f"{owner}.K = 0: the force constant must be nonzero N/V")
            object.__setattr__(self, "K", K)
        elif self.K is not None:
            raise ValueError(f"{owner}: K = {self.K!r} given with a force input; K converts a "
                             "voltage u to force, leave it out")
        if self.resolution is not None:
            object.__setattr__(self, "resolution", validate_number(
                owner, "resolution", self.resolution, low=0, low_open=True,
                allowed="one encoder count must be > 0 m"))
        if not isinstance(self.name, str):
            raise ValueError(f"{owner}.name = {self.name!r}: must be a string")
        object.__setattr__(self, "columns", tuple(names.items()))

    # -- derived quantities -----------------------------------------------------------------
    @property
    def n(self):
        """Number of samples."""
        return int(self.t.size)

    @property
    def sample_rate(self):
        """Samples per second [Hz]: (n − 1)/(t[−1] − t[0]) (the axis is uniform)."""
        return float((self.t.size - 1) / (self.t[-1] - self.t[0]))

    @property
    def duration(self):
        """t[-1] − t[0] [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def drive_force(self):
        """The drive force [N]: ``K u``, or the logged force."""
        return self.K * self.u if self.u is not None else self.force

    @property
    def input(self):
        """The input as logged: u [V] or force [N]."""
        return self.u if self.u is not None else self.force

    @property
    def closed_loop(self):
        """True when the record has a reference position ``x_ref``."""
        return self.x_ref is not None

    def __repr__(self):
        kind = f"u [V], K = {self.K:g} N/V" if self.u is not None else "force [N]"
        res = "" if self.resolution is None else f", count {self.resolution * 1e6:.4g} µm"
        return (f"Record({self.name!r}: {self.n} samples at {self.sample_rate:g} Hz over "
                f"{self.duration:g} s, {kind}{res})")

    # -- explicit transformations -----------------------------------------------------------
    def _replace(self, **changes):
        values = {f: getattr(self, f) for f in ("t", "x", "u", "force", "K", "resolution",
                                                 "x_ref", "name", "source", "columns")}
        values.update(changes)
        return Record(**values)

    def segment(self, t_start=None, t_stop=None):
        """The rows with ``t_start ≤ t ≤ t_stop`` [s] as a new record (an explicit cut).

        Examples
        --------
        >>> import numpy as np
        >>> t = np.arange(1000) / 1000.0
        >>> rec = Record(t=t, x=t**2, force=np.sin(t), name="demo")
        >>> rec.segment(0.2, 0.5).n
        301
        """
        lo = -math.inf if t_start is None else float(t_start)
        hi = math.inf if t_stop is None else float(t_stop)
        keep = (self.t >= lo - 1e-12) & (self.t <= hi + 1e-12)
        def cut(a):
            return None if a is None else a[keep]
        return self._replace(t=self.t[keep], x=self.x[keep], u=cut(self.u),
                             force=cut(self.force), x_ref=cut(self.x_ref),
                             source=f"{self.source} [t from {lo:g} to {hi:g} s]")

    def resample(self, rate):
        """The record on a uniform grid of ``rate`` [Hz] (explicit; the original is unchanged).

        Position and reference are interpolated linearly; the input is held
        (zero-order hold: the value logged at or before each new time), as a
        drive holds its input between samples.

        Examples
        --------
        >>> import numpy as np
        >>> t = np.arange(1000) / 1000.0
        >>> Record(t=t, x=t**2, force=np.sin(t)).resample(250.0).n
        250
        """
        rate = validate_number("Record.resample", "rate", rate, low=0, low_open=True,
                               allowed="the new sample rate must be > 0 Hz")
        return self._replace(**_resampled(self.t, {"x": self.x, "u": self.u,
                                                   "force": self.force, "x_ref": self.x_ref},
                                          rate),
                             source=f"{self.source} [resampled to {rate:g} Hz]")

    # -- constructors -----------------------------------------------------------------------
    @classmethod
    def from_frame(cls, frame, columns=None, *, K=None, count_size=None, resolution=None,
                   resample=None, name="record", source="DataFrame"):
        """A record from a :class:`pandas.DataFrame` (or a dict of columns).

        Parameters
        ----------
        frame : pandas.DataFrame or mapping
            The logged columns.
        columns : mapping, optional
            Role → column name, roles of :data:`RECORD_ROLES`: ``t`` and ``x``
            (or ``counts``) and ``u`` (or ``force``), optionally ``x_ref``.
            Default: the roles' own names, with ``x_meas`` accepted for ``x``.
        K : float, optional
            Force constant [N/V] for a voltage input.
        count_size : float, optional
            One encoder count [m]; required with ``counts`` (x = counts ·
            count_size), and then also the record's resolution.
        resolution : float, optional
            One encoder count [m] when ``x`` is already in metres.
        resample : float, optional
            Resample to this rate [Hz] before validating (explicit; see
            :meth:`resample`).
        name, source : str
            Labels.

        Returns
        -------
        Record

        Raises
        ------
        ValueError
            For a missing column (the message lists the frame's columns), an
            unknown role, and every check of :class:`Record`.

        Examples
        --------
        >>> import pandas as pd
        >>> df = pd.DataFrame({"time": [0.0, 0.001, 0.002], "enc": [0, 1, 3], "V": [1, 2, 2]})
        >>> Record.from_frame(df, {"t": "time", "counts": "enc", "u": "V"}, K=0.667,
        ...                   count_size=4.5e-5)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: Record: column 'time' (t) has 3 rows (rows 0–2); at least 50 are needed...
        >>> Record.from_frame(df, {"t": "time", "x": "pos", "u": "V"},
        ...                   K=0.667)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: Record: column 'pos' for x (position [m]) is missing; the data have columns...
        """
        owner = "Record"
        if isinstance(frame, dict):
            frame = pd.DataFrame(frame)
        if not isinstance(frame, pd.DataFrame):
            raise ValueError(f"{owner}.from_frame: frame must be a pandas DataFrame or a dict "
                             f"of columns, got {type(frame).__name__}")
        if columns is None:
            columns = {r: r for r in RECORD_ROLES if r in frame.columns}
            if "x" not in columns and "counts" not in columns and "x_meas" in frame.columns:
                columns["x"] = "x_meas"
        columns = dict(columns)
        unknown = [r for r in columns if r not in RECORD_ROLES]
        if unknown:
            raise ValueError(f"{owner}: unknown role(s) {', '.join(map(repr, unknown))}; "
                             f"allowed: {', '.join(RECORD_ROLES)}")
        needed = [("t",), ("x", "counts"), ("u", "force")]
        for group in needed:
            present = [r for r in group if r in columns]
            if len(present) != 1:
                what = " or ".join(f"{r} ({RECORD_ROLES[r]})" for r in group)
                raise ValueError(f"{owner}: columns must name exactly one of {what}; got "
                                 f"{present or 'none'}")
        have = ", ".join(repr(str(c)) for c in frame.columns)
        for role, name_ in columns.items():
            if name_ not in frame.columns:
                raise ValueError(f"{owner}: column {name_!r} for {role} ({RECORD_ROLES[role]}) "
                                 f"is missing; the data have columns {have}. Name the columns "
                                 "with columns={'t': ..., 'x': ..., 'u': ...}")
        data = {role: _column_values(owner, role, name_, frame[name_].to_numpy())
                for role, name_ in columns.items()}
        if "counts" in data:
            size = validate_number(owner, "count_size", count_size, low=0, low_open=True,
                                   allowed="positions given as counts need the size of one "
                                   "count in m (count_size)")
            data["x"] = data.pop("counts") * size
            resolution = size if resolution is None else resolution
        elif count_size is not None:
            raise ValueError(f"{owner}: count_size = {count_size!r} given but the position is "
                             "in metres (role x); use resolution= for its encoder count, or "
                             "the role counts")
        if resample is not None:
            rate = validate_number(owner, "resample", resample, low=0, low_open=True,
                                   allowed="the new sample rate must be > 0 Hz")
            t = data.pop("t")
            if np.any(np.diff(t) <= 0):
                i = int(np.nonzero(np.diff(t) <= 0)[0][0]) + 1
                raise ValueError(f"{owner}: column {columns['t']!r} (t): row {i} is not later "
                                 f"than row {i - 1}; resampling needs an increasing time axis")
            data.update(_resampled(t, {k: data.get(k) for k in ("x", "u", "force", "x_ref")},
                                   rate))
            source = f"{source} [resampled to {rate:g} Hz]"
        roles = dict(columns)
        if "counts" in roles:
            roles["x"] = roles.pop("counts")
        return cls(t=data["t"], x=data["x"], u=data.get("u"), force=data.get("force"), K=K,
                   resolution=resolution, x_ref=data.get("x_ref"), name=name, source=source,
                   columns=tuple(roles.items()))

    @classmethod
    def from_csv(cls, path, columns=None, **kwargs):
        """A record from a CSV file (lines starting with ``#`` are comments).

        Parameters as :meth:`from_frame` (``path`` instead of ``frame``).

        Examples
        --------
        >>> from frictionlib import datasets
        >>> rec = Record.from_csv(datasets.lab_data_path("open_loop_ramp"),
        ...                       {"t": "t", "x": "x_meas", "u": "u"}, K=0.667)
        >>> rec.n, rec.sample_rate
        (3001, 1000.0)
        """
        path = _existing(path, "CSV")
        try:
            frame = pd.read_csv(path, comment="#")
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise ValueError(f"Record.from_csv: {path} is not a readable CSV file ({exc})") \
                from None
        kwargs.setdefault("name", Path(str(path)).stem)
        kwargs.setdefault("source", str(path))
        return cls.from_frame(frame, columns, **kwargs)

    @classmethod
    def from_parquet(cls, path, columns=None, **kwargs):
        """A record from a Parquet file (needs the optional package ``pyarrow``).

        Parquet is optional: reading it needs pyarrow (about 40 MB), which the
        project does not pin because CSV and ``.mat`` cover its own data; the
        error says how to install it. Parameters as :meth:`from_frame`.

        Raises
        ------
        ImportError
            If neither pyarrow nor fastparquet is installed.
        """
        path = _existing(path, "Parquet")
        if not any(importlib.util.find_spec(m) is not None for m in ("pyarrow", "fastparquet")):
            raise ImportError("Record.from_parquet: reading Parquet needs the optional package "
                              "pyarrow (`python -m pip install pyarrow`, or the extra "
                              "frictionlib[parquet]; about 40 MB) or fastparquet; or save the "
                              "record as CSV or .mat, which need nothing extra")
        frame = pd.read_parquet(path)
        kwargs.setdefault("name", Path(str(path)).stem)
        kwargs.setdefault("source", str(path))
        return cls.from_frame(frame, columns, **kwargs)

    @classmethod
    def from_mat(cls, path, columns=None, *, K=None, **kwargs):
        """A record from a MATLAB ``.mat`` file (``scipy.io.loadmat``; vectors are columns).

        Parameters as :meth:`from_frame`; ``K`` may also be the name of a
        scalar variable of the file (e.g. ``K="gtau"`` for EMPS).

        Examples
        --------
        >>> import numpy as np, scipy.io, tempfile, os
        >>> t = np.arange(100) / 1000.0
        >>> path = os.path.join(tempfile.mkdtemp(), "demo.mat")
        >>> scipy.io.savemat(path, {"t": t, "q": t**2, "F": np.cos(t), "g": 2.0})
        >>> Record.from_mat(path, {"t": "t", "x": "q", "u": "F"}, K="g").K
        2.0
        """
        from scipy.io import loadmat
        from scipy.io.matlab import MatReadError

        path = _existing(path, ".mat")
        try:
            raw = loadmat(path)
        except (MatReadError, ValueError, OSError, TypeError, NotImplementedError) as exc:
            raise ValueError(f"Record.from_mat: {path} is not a readable .mat file ({exc})") \
                from None
        variables = {k: np.asarray(v) for k, v in raw.items() if not k.startswith("__")}
        if isinstance(K, str):
            if K not in variables or variables[K].size != 1:
                raise ValueError(f"Record.from_mat: K = {K!r} must name a scalar variable of "
                                 f"{path}; it has {', '.join(sorted(variables))}")
            K = float(np.asarray(variables[K], dtype=float).ravel()[0])
        wanted = set((columns or {}).values())
        vectors = {k: v.ravel() for k, v in variables.items()
                   if v.size > 1 and (not wanted or k in wanted)}
        if len({v.size for v in vectors.values()}) > 1:
            sizes = ", ".join(f"{k}: {v.size}" for k, v in vectors.items())
            raise ValueError(f"Record.from_mat: the variables have different lengths ({sizes}); "
                             "a record needs one value per row in every column")
        frame = pd.DataFrame(vectors)
        kwargs.setdefault("name", Path(str(path)).stem)
        kwargs.setdefault("source", str(path))
        return cls.from_frame(frame, columns, K=K, **kwargs)

    @classmethod
    def load(cls, path, columns=None, **kwargs):
        """A record from a file, by its suffix: ``.csv``/``.txt``, ``.parquet``/``.pq``, ``.mat``.

        Parameters as :meth:`from_frame`.

        Raises
        ------
        FileNotFoundError
            If the file does not exist.
        ValueError
            For an unknown suffix and every check of :meth:`from_frame`.
        """
        suffix = Path(str(path)).suffix.lower()
        readers = {".csv": cls.from_csv, ".txt": cls.from_csv, ".parquet": cls.from_parquet,
                   ".pq": cls.from_parquet, ".mat": cls.from_mat}
        if suffix not in readers:
            raise ValueError(f"Record.load: {path}: unknown file type {suffix or '(none)'!r}; "
                             "allowed: .csv, .txt, .parquet, .pq, .mat")
        return readers[suffix](path, columns, **kwargs)


def _existing(path, kind):
    """``path`` as a readable file (a Path or a package resource), or FileNotFoundError."""
    p = path if callable(getattr(path, "is_file", None)) else Path(str(path))
    if not p.is_file():
        raise FileNotFoundError(f"Record: {kind} file {str(path)!r} not found")
    return p


def _resampled(t, arrays, rate):
    """Arrays on the uniform grid t0 + k/rate: linear for x, x_ref; zero-order hold for inputs."""
    n = int(math.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    grid = t[0] + np.arange(n) / rate
    out = {"t": grid}
    for role, values in arrays.items():
        if values is None:
            out[role] = None
        elif role in ("u", "force"):
            idx = np.clip(np.searchsorted(t, grid + 1e-12 / rate, side="right") - 1, 0,
                          t.size - 1)
            out[role] = np.asarray(values)[idx]
        else:
            out[role] = np.interp(grid, t, values)
    return out


# ---------------------------------------------------------------------------------------
# identify(): glides → inverse dynamic model → output error, with honest uncertainty
# ---------------------------------------------------------------------------------------

#: Verdict rule, on the relative standard error (RSE) of a parameter — for the positive
#: parameters fitted in logs, the standard error of its logarithm: RSE ≤ 10 % "identified"
#: (95 % interval within about ±20 %); RSE ≤ 50 % "weakly identified" (interval within a
#: factor e^{±0.98} ≈ 2.7); above, or unbounded, or at a search bound, or (σ0, σ1) a
#: presliding range below one encoder count: "not identifiable from this record".
IDENTIFIED_REL_SE = 0.10
WEAK_REL_SE = 0.50

#: Output-error F_C and σ2 that differ from the steady glides' (stage i) by more than this
#: many combined standard errors are two inconsistent measurements: the verdict becomes
#: "weakly identified" and the interval spans both 95 % intervals.
GLIDE_CONSISTENCY_Z = 3.0

#: The three verdicts.
VERDICTS = ("identified", "weakly identified", "not identifiable from this record")

#: Two-sided 95 % quantile of the standard normal distribution.
Z95 = 1.959963984540054

#: Range of the Stribeck velocity searched [m/s]: 10⁻⁵ to 0.1 m/s, the range the thesis
#: quotes from its reference [4] (§5.3).
STRIBECK_VELOCITY_RANGE = (1e-5, 0.1)

#: Presliding range Fs/σ0 [m] of the first guess: about the thesis's 2.15·10⁻⁵ m (§5.4,
#: ERRATA "consistent facts").
PRESLIDING_GUESS = 2e-5

#: Units and symbols of the parameters (``_pos``/``_neg`` variants share them).
PARAMETER_INFO = {
    "m": ("kg", "m"), "sigma0": ("N/m", "σ0"), "sigma1": ("N·s/m", "σ1"),
    "sigma2": ("N·s/m", "σ2"), "Fc": ("N", "F_C"), "Fs": ("N", "F_S"), "vs": ("m/s", "v_s"),
    "offset": ("N", "offset"),
}


def _base(name):
    return name.rsplit("_", 1)[0] if name.endswith(("_pos", "_neg")) else name


def parameter_label(name):
    """Symbol and unit of a parameter name, e.g. ``"Fc_pos"`` → ``"F_C (v > 0) [N]"``.

    Examples
    --------
    >>> parameter_label("Fc_pos"), parameter_label("sigma0")
    ('F_C (v > 0) [N]', 'σ0 [N/m]')
    """
    unit, symbol = PARAMETER_INFO[_base(name)]
    side = " (v > 0)" if name.endswith("_pos") else " (v < 0)" if name.endswith("_neg") else ""
    return f"{symbol}{side} [{unit}]"


def parameter_names(directional=False, offset=False, stribeck=True):
    """The parameters :func:`identify` fits, in order.

    ``stribeck=False``: no Stribeck drop (F_S = F_C, v_s irrelevant), the
    Coulomb + viscous structure with LuGre's bristles.

    Examples
    --------
    >>> parameter_names()
    ('m', 'sigma0', 'sigma1', 'sigma2', 'Fc', 'Fs', 'vs')
    >>> parameter_names(offset=True, stribeck=False)
    ('m', 'sigma0', 'sigma1', 'sigma2', 'Fc', 'offset')
    """
    per_side = ("sigma2", "Fc", "Fs", "vs") if stribeck else ("sigma2", "Fc")
    if directional:
        names = ["m", "sigma0", "sigma1"] + [f"{p}_{s}" for p in per_side for s in ("pos", "neg")]
    else:
        names = ["m", "sigma0", "sigma1", *per_side]
    return tuple(names + (["offset"] if offset else []))


def build_model(values, directional=False, delta=2.0):
    """LuGre or DirectionalLuGre from a dict of parameter values (names of :func:`parameter_names`).

    Examples
    --------
    >>> build_model(dict(m=2.0, sigma0=1e5, sigma1=495.0, sigma2=4.6, Fc=2.0, Fs=2.15,
    ...                  vs=0.005)) == LuGre()
    True
    """
    v = values
    if directional:
        def side(s):
            return LuGre(sigma0=v["sigma0"], sigma1=v["sigma1"], sigma2=v[f"sigma2_{s}"],
                         Fc=v[f"Fc_{s}"], Fs=v[f"Fs_{s}"], vs=v[f"vs_{s}"], delta=delta)
        return DirectionalLuGre(side("pos"), side("neg"))
    return LuGre(sigma0=v["sigma0"], sigma1=v["sigma1"], sigma2=v["sigma2"], Fc=v["Fc"],
                 Fs=v["Fs"], vs=v["vs"], delta=delta)


def model_values(friction):
    """The parameter dict of a LuGre/DirectionalLuGre (inverse of :func:`build_model`)."""
    if isinstance(friction, DirectionalLuGre):
        out = {"sigma0": friction.sigma0, "sigma1": friction.sigma1}
        for s, side in (("pos", friction.positive), ("neg", friction.negative)):
            for p in ("sigma2", "Fc", "Fs", "vs"):
                out[f"{p}_{s}"] = getattr(side, p)
        return out
    if isinstance(friction, LuGre):
        return {p: getattr(friction, p) for p in ("sigma0", "sigma1", "sigma2", "Fc", "Fs",
                                                  "vs")}
    raise ValueError(f"model_values: {friction!r} is not a LuGre or DirectionalLuGre")


# -- fit quality -----------------------------------------------------------------------------

@dataclass(frozen=True)
class FitMetrics:
    """How well simulated positions follow measured ones.

    Attributes
    ----------
    name : str
        The record.
    n : int
        Samples compared.
    rms : float
        RMS of simulated − measured [m].
    max_abs : float
        Largest |simulated − measured| [m].
    nrmse : float
        rms / standard deviation of the measured positions [%].
    fit : float
        Fit index ``100 (1 − ‖e‖/‖y − ȳ‖)`` [%] (100 % perfect, 0 % as good as
        the mean; negative: worse than the mean).
    relative : float
        ``100 ‖e‖/‖y‖`` [%], the EMPS benchmark's relative simulation error.
    """

    name: str
    n: int
    rms: float
    max_abs: float
    nrmse: float
    fit: float
    relative: float

    def as_row(self):
        """A table row with units in the keys."""
        return {"record": self.name, "samples": self.n, "RMS error [µm]": self.rms * 1e6,
                "max |error| [µm]": self.max_abs * 1e6, "NRMSE [%]": self.nrmse,
                "fit index [%]": self.fit, "relative error [%]": self.relative}


def fit_metrics(measured, simulated, name="record"):
    """RMS error [m], NRMSE [%], fit index [%] and relative error [%] of a simulation.

    Parameters
    ----------
    measured, simulated : array_like
        Positions [m], same length.
    name : str
        Label.

    Returns
    -------
    FitMetrics

    Examples
    --------
    >>> import numpy as np
    >>> y = np.sin(np.linspace(0, 6, 601))
    >>> fm = fit_metrics(y, y + 0.05)
    >>> round(fm.rms, 6), round(fm.fit, 2)
    (0.05, 93.08)
    """
    y = _as_1d("measured", measured, "fit_metrics")
    s = _as_1d("simulated", simulated, "fit_metrics")
    if y.shape != s.shape:
        raise ValueError(f"fit_metrics: {y.size} measured but {s.size} simulated samples")
    e = s - y
    rms = float(np.sqrt(np.mean(e**2)))
    spread = float(np.linalg.norm(y - y.mean()))
    norm_y = float(np.linalg.norm(y))
    if spread == 0 or norm_y == 0:
        raise ValueError("fit_metrics: the measured positions are constant; no fit index")
    return FitMetrics(name=str(name), n=int(y.size), rms=rms, max_abs=float(np.max(np.abs(e))),
                      nrmse=100.0 * rms / float(np.std(y)),
                      fit=100.0 * (1.0 - float(np.linalg.norm(e)) / spread),
                      relative=100.0 * float(np.linalg.norm(e)) / norm_y)


# -- simulating a record's experiment -----------------------------------------------------------

def _engine_kwargs():
    """``engine="auto"`` once :func:`frictionlib.simulate` accepts it (the compiled engine)."""
    from .simulation import simulate

    return {"engine": "auto"} if "engine" in inspect.signature(simulate).parameters else {}


def _record_sensing(record):
    if record.resolution is None:
        return Sensing.ideal()
    # One count of `resolution` metres: 2π r / counts_per_rev with one count per revolution.
    return Sensing(counts_per_rev=1, pulley_radius=record.resolution / (2.0 * math.pi),
                   dac_bits=None)


def simulate_record(record, friction, cart, *, offset=0.0, controller=None, max_substep=None):
    """Simulated position [m] of a record's experiment on a model, one value per sample.

    Open loop (no ``controller``): the logged input is replayed as a
    zero-order hold through :func:`frictionlib.simulate_open_loop`, from rest
    with relaxed bristles at x = 0; add ``record.x[0]`` to compare. Closed
    loop: ``controller(record)`` makes a fresh controller (it reads the
    record's reference itself) and :func:`frictionlib.simulate` runs it on the
    model from rest at ``record.x[0]``, the controller seeing positions
    quantised to the record's encoder count.

    Parameters
    ----------
    record : Record
    friction : LuGre or DirectionalLuGre
    cart : Cart
        Mass [kg] and force constant [N/V]; for a record whose input is a
        force, K is 1 N per input unit. The record's input is applied as
        logged (never saturated here: u_max is ignored).
    offset : float
        Constant force opposing the drive [N] (the IDIM offset:
        ``K u = m ẍ + F + offset``).
    controller : callable, optional
        ``controller(record)`` → a controller (see :mod:`frictionlib.simulation`).
    max_substep : float, optional
        Longest integrator sub-step [s] (default the library's, 0.1 ms).

    Returns
    -------
    ndarray
        Positions [m] at the record's sample times.

    Raises
    ------
    SimulationError
        If the run diverges.
    """
    from .plant import DEFAULT_MAX_SUBSTEP
    from .simulation import ConstantForce, simulate, simulate_open_loop

    if not isinstance(record, Record):
        raise ValueError(f"simulate_record: record = {record!r} must be a Record")
    fs = record.sample_rate
    duration = (record.n - 1) / fs
    K = record.K if record.u is not None else 1.0
    drive = record.input
    u_max = 2.0 * float(np.max(np.abs(drive))) + 1.0
    sim_cart = Cart(m=cart.m, K=K, u_max=u_max if controller is None else cart.u_max)
    kw = dict(max_substep=DEFAULT_MAX_SUBSTEP if max_substep is None else max_substep,
              **_engine_kwargs())
    if offset:
        kw["external_force"] = ConstantForce(-float(offset))
    if controller is None:
        n = record.n

        def voltage(time, u=drive):
            return float(u[min(n - 1, max(0, int(round(time * fs))))])

        res = simulate_open_loop(voltage, duration, fs, friction=friction, cart=sim_cart,
                                 sensing=Sensing.ideal(), **kw)
    else:
        res = simulate(controller(record), None, duration, fs, sensing=_record_sensing(record),
                       friction=friction, cart=sim_cart,
                       initial_state=(float(record.x[0]), 0.0, 0.0), **kw)
    x = res.data["x"].to_numpy()
    return x[:record.n]


def _position_error(record, x_sim, closed_loop):
    """Simulated − measured [m]; open loop the unknown start offset is profiled out."""
    if closed_loop:
        return x_sim - record.x
    e = x_sim + record.x[0] - record.x
    # A constant is not a model property: the start position within the first encoder
    # count (or a sensor offset) is unknown, so its least-squares value is removed.
    return e - e.mean()


def validate_model(friction, cart, record, *, offset=0.0, controller=None, max_substep=None):
    """Fit metrics of a model on a record: simulate its experiment and compare positions.

    Open loop, the constant offset (start position within a count) is removed
    by least squares before comparing, as in :func:`identify`; closed loop
    the comparison is absolute (the benchmark's simulation error).

    Returns
    -------
    FitMetrics
    """
    x_sim = simulate_record(record, friction, cart, offset=offset, controller=controller,
                            max_substep=max_substep)
    closed = controller is not None
    e = _position_error(record, x_sim, closed)
    return fit_metrics(record.x, record.x + e, record.name)


def predict_force(friction, cart, record, *, offset=0.0, cutoff_hz=100.0, order=4,
                  decimation=10, edge=None):
    """Drive force predicted from the measured motion by a LuGre model (direct validation).

    The counterpart of :func:`idim_predict` for a dynamic friction model:
    ``K u = m q̈ + F + offset`` with q̇, q̈ from the zero-phase filtered
    position (the IDIM recipe), the bristle state z integrated along the
    filtered velocity (eq. 4.1, :func:`frictionlib.simulate_imposed_velocity`,
    from z = 0) and F by eq. (4.2); prediction and measured force are then
    low-passed and decimated alike, as in :func:`idim_ls`.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre
    cart : Cart
        Mass [kg].
    record : Record
    offset : float
        Constant force [N].
    cutoff_hz, order, decimation, edge
        As for :func:`idim_ls`.

    Returns
    -------
    IdimPrediction
    """
    from .simulation import simulate_imposed_velocity

    if not isinstance(record, Record):
        raise ValueError(f"predict_force: record = {record!r} must be a Record")
    t = record.t
    fs, cutoff_hz, edge = _idim_settings(t, cutoff_hz, order, decimation, edge)
    _, qd, qdd = idim_regressor(record.x, fs, cutoff_hz=cutoff_hz, order=order)
    tt = t - t[0]
    path = simulate_imposed_velocity(lambda s: np.interp(s, tt, qd), (record.n - 1) / fs,
                                     sample_rate=fs, friction=friction)
    friction_force = path["F"].to_numpy()[:record.n]
    predicted = cart.m * qdd + friction_force + offset
    filtered = _parallel_filter(np.column_stack([predicted, record.drive_force]), decimation,
                                edge)
    t_d = t[edge:t.size - edge][::decimation][:filtered.shape[0]]
    measured = filtered[:, 1]
    return IdimPrediction(t=t_d, measured=measured, predicted=filtered[:, 0],
                          relative_error=float(np.linalg.norm(measured - filtered[:, 0])
                                               / np.linalg.norm(measured)))


# -- stage (i): steady glides found in a record ----------------------------------------------

def find_glides(record, *, min_duration=0.5, tolerance=0.02, min_counts=20):
    """Steady glides inside a record: constant input long enough for a constant velocity.

    A glide is a run of at least ``min_duration`` seconds of identical input
    samples (a DAC holds its level exactly) whose second half moves at a
    constant velocity: the velocities fitted to its two quarters agree within
    ``tolerance`` (relative) and it travels at least ``min_counts`` encoder
    counts. Its steady friction is the drive force (eq. 5.1 with ẍ = 0).

    Parameters
    ----------
    record : Record
    min_duration : float
        [s], > 0.
    tolerance : float
        Relative velocity change allowed over the window, > 0.
    min_counts : float
        Travel over the window in encoder counts (or in 1 µm units without
        an encoder), > 0.

    Returns
    -------
    pandas.DataFrame
        ``t_start``, ``t_stop`` [s] of each window, ``v_ss`` [m/s], ``F_ss``
        [N]; empty when there are none.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(2000) / 1000.0
    >>> x = np.where(t < 1, 0.0, 0.1 * (t - 1))       # glides at 0.1 m/s after t = 1 s
    >>> rec = Record(t=t, x=x, force=np.where(t < 1, 0.0, 2.5))
    >>> find_glides(rec)[["v_ss", "F_ss"]].round(3).values.tolist()
    [[0.1, 2.5]]
    """
    if not isinstance(record, Record):
        raise ValueError(f"find_glides: record = {record!r} must be a Record")
    min_duration = validate_number("find_glides", "min_duration", min_duration, low=0,
                                   low_open=True, allowed="must be > 0 s")
    tolerance = validate_number("find_glides", "tolerance", tolerance, low=0, low_open=True,
                                allowed="must be > 0")
    a = record.input
    F = record.drive_force
    edges = np.nonzero(np.diff(a) != 0)[0] + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [a.size]])
    need = int(math.ceil(min_duration * record.sample_rate))
    count = record.resolution if record.resolution is not None else 1e-6
    rows = []
    for i0, i1 in zip(starts, stops):
        if i1 - i0 < need or F[i0] == 0:
            continue
        w0 = i0 + (i1 - i0) // 2
        t, x = record.t[w0:i1], record.x[w0:i1]
        if abs(x[-1] - x[0]) < min_counts * count:
            continue
        half = t.size // 2
        v1 = np.polyfit(t[:half], x[:half], 1)[0]
        v2 = np.polyfit(t[half:], x[half:], 1)[0]
        v = np.polyfit(t, x, 1)[0]
        if np.sign(v) != np.sign(F[i0]) or abs(v2 - v1) > tolerance * abs(v):
            continue
        rows.append({"t_start": float(t[0]), "t_stop": float(t[-1]), "v_ss": float(v),
                     "F_ss": float(F[i0])})
    return pd.DataFrame(rows, columns=["t_start", "t_stop", "v_ss", "F_ss"])


# -- stage (ii): inverse dynamic model on records ------------------------------------------------

def _idim_stacked(records, asymmetric, cutoff_hz):
    """IDIM least squares on every record at once (rows stacked); (θ, se, names, notes)."""
    blocks, ys, used = [], [], []
    for rec in records:
        fs = rec.sample_rate
        cut = min(cutoff_hz, 0.4 * fs)
        decimation = max(1, min(10, rec.n // 300))
        edge = min(int(math.ceil(10 * fs / cut)), rec.n // 8)
        try:
            _, cut, edge = _idim_settings(rec.t, cut, 4, decimation, edge)
        except ValueError:
            continue
        Phi, _, _ = idim_regressor(rec.x, fs, cutoff_hz=cut, order=4, asymmetric=asymmetric)
        filtered = _parallel_filter(np.column_stack([Phi, rec.drive_force]), decimation, edge)
        blocks.append(filtered[:, :-1])
        ys.append(filtered[:, -1])
        used.append(rec.name)
    if not blocks:
        return None
    A, y = np.vstack(blocks), np.concatenate(ys)
    theta, se, resid, _, cond, _ = _ols(A, y)
    names = IDIM_PARAMETERS["asymmetric" if asymmetric else "symmetric"]
    return dict(zip(names, theta)), dict(zip(names, se)), used, cond


# -- stage (iii): output error ---------------------------------------------------------------------

@dataclass(frozen=True)
class _Coord:
    """One free parameter's internal coordinate: ``log`` (positive), ``ratio`` (Fs/Fc − 1) or
    ``linear`` (offset), with its bounds."""

    name: str
    kind: str
    low: float
    high: float


class _Space:
    """Maps internal coordinates θ ↔ parameter values (logs where scales differ by decades)."""

    def __init__(self, names, fixed, start, bounds):
        self.names = names
        self.fixed = dict(fixed)
        self.coords = []
        for name in names:
            if name in self.fixed:
                continue
            base = _base(name)
            kind = "ratio" if base == "Fs" else "linear" if base == "offset" else "log"
            lo, hi = bounds[name]
            self.coords.append(_Coord(name, kind, lo, hi))
        self.start = start

    @property
    def free(self):
        return tuple(c.name for c in self.coords)

    def lower(self):
        return np.array([c.low for c in self.coords])

    def upper(self):
        return np.array([c.high for c in self.coords])

    def to_theta(self, values):
        out = []
        for c in self.coords:
            if c.kind == "log":
                out.append(math.log(values[c.name]))
            elif c.kind == "ratio":
                fc = values[c.name.replace("Fs", "Fc")]
                out.append(values[c.name] / fc - 1.0)
            else:
                out.append(values[c.name])
        return np.clip(np.array(out, dtype=float), self.lower(), self.upper())

    def values(self, theta):
        v = dict(self.fixed)
        ratios = []
        for c, th in zip(self.coords, theta):
            if c.kind == "log":
                v[c.name] = math.exp(th)
            elif c.kind == "ratio":
                ratios.append((c.name, th))
            else:
                v[c.name] = float(th)
        for name, r in ratios:
            v[name] = v[name.replace("Fs", "Fc")] * (1.0 + max(0.0, r))
        return v

    def gradient(self, theta):
        """d(parameter values, in ``self.names`` order of the free ones)/dθ at θ."""
        v = self.values(theta)
        free = self.free
        G = np.zeros((len(free), len(free)))
        for j, c in enumerate(self.coords):
            if c.kind == "log":
                G[j, j] = v[c.name]
                if _base(c.name) == "Fc":
                    fs_name = c.name.replace("Fc", "Fs")
                    if fs_name in free:
                        G[free.index(fs_name), j] = v[fs_name]
            elif c.kind == "ratio":
                G[j, j] = v[c.name.replace("Fs", "Fc")]
            else:
                G[j, j] = 1.0
        return G


_ROBUST_WEIGHT = {
    "linear": lambda z: np.ones_like(z),
    "soft_l1": lambda z: 1.0 / np.sqrt(1.0 + z),
    "huber": lambda z: np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1.0))),
    "cauchy": lambda z: 1.0 / (1.0 + z),
    "arctan": lambda z: 1.0 / (1.0 + z**2),
}


def _correlation_length(r):
    """First lag at which the autocorrelation of r drops below 1/e (≥ 1, ≤ len/4)."""
    n = r.size
    r = r - r.mean()
    denom = float(r @ r)
    if denom == 0 or n < 8:
        return 1
    # Autocorrelation by FFT (zero-padded: no wrap-around).
    f = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / denom
    below = np.nonzero(acf < 1.0 / math.e)[0]
    lag = int(below[0]) if below.size else n
    return int(min(max(lag, 1), max(1, n // 4)))


#: Contiguous batches per record of the batch-means score covariance.
SCORE_BATCHES = 20


def _score_meats(J, r, blocks):
    """Two estimates of the covariance of the score Σ_t J_t r_t, summed over records.

    - Newey–West: the Bartlett-weighted autocovariance of the scores out to the
      record's residual correlation length (:func:`_correlation_length`);
    - batch means: the scores summed over :data:`SCORE_BATCHES` contiguous
      batches, ``B/(B − 1) Σ_b s_b s_bᵀ`` — it also sees weak correlation
      that lasts long (quantisation error while the position creeps), which an
      autocorrelation threshold misses.

    Returns (Newey–West, batch means, bandwidth per record).
    """
    p = J.shape[1]
    hac, batch = np.zeros((p, p)), np.zeros((p, p))
    widths = []
    for sl in blocks:
        S = J[sl] * r[sl][:, None]
        L = _correlation_length(r[sl])
        widths.append(L)
        hac += S.T @ S
        for lag in range(1, L):
            G = S[lag:].T @ S[:-lag]
            hac += (1.0 - lag / L) * (G + G.T)
        B = max(2, min(SCORE_BATCHES, S.shape[0] // 10))
        sums = np.array([s.sum(axis=0) for s in np.array_split(S, B)])
        batch += sums.T @ sums * B / (B - 1)
    return hac, batch, widths


@dataclass(frozen=True)
class Identification:
    """Result of :func:`identify`: a LuGre model, its uncertainty, and what the data cannot say.

    Attributes
    ----------
    friction : LuGre or DirectionalLuGre
        The identified friction, usable by :func:`frictionlib.simulate`.
    cart : Cart
        Identified mass [kg] and the records' force constant [N/V].
    offset : float
        Constant force opposing the drive [N] (0 unless fitted).
    parameters : pandas.DataFrame
        One row per parameter (index: names of :func:`parameter_names`):
        ``label``, ``estimate``, ``se`` (the reported standard error, the
        larger of ``se_white`` and ``se_correlated``), ``se_white``,
        ``se_correlated``, ``lower``, ``upper`` (95 % interval), ``rel_se``,
        ``verdict`` (one of :data:`VERDICTS`, or ``"fixed"``), ``why``.
        Numbers only; :meth:`table` turns them into sentences.
    correlation : pandas.DataFrame
        Correlation matrix of the fitted parameters (from the
        correlation-robust covariance).
    singular_values : ndarray
        Singular values of the Jacobian with columns scaled to unit norm,
        relative to the largest (near-zero ones: combinations of parameters
        the record cannot tell apart).
    fits : pandas.DataFrame
        :class:`FitMetrics` rows on each estimation record.
    starts : pandas.DataFrame
        Every start of the output-error search: its final cost, RMS error and
        parameter values (the spread over starts).
    glides : SteadyStateFit, DirectionalSteadyStateFit or None
        Stage (i).
    idim : dict or None
        Stage (ii): ``estimates``, ``se``, ``records``, ``condition_number``.
    notes : tuple of str
        What each stage did or skipped, and why.
    settings : dict
        The options of the call.
    """

    friction: object
    cart: Cart
    offset: float
    parameters: pd.DataFrame
    correlation: pd.DataFrame
    singular_values: np.ndarray
    fits: pd.DataFrame
    starts: pd.DataFrame
    glides: object
    idim: dict | None
    notes: tuple
    settings: dict
    records: tuple = ()
    controller: object = None
    #: Output-error residuals (simulated − measured position [m]) per record at the optimum.
    residuals: tuple = ()
    #: Jacobian of the stacked residuals w.r.t. the internal coordinates (logs, F_S/F_C − 1).
    jacobian: np.ndarray | None = None

    def table(self):
        """The parameter table as text: estimate, ± standard error, 95 % interval, verdict.

        A parameter the record does not determine gets a sentence instead of
        numbers that would claim something (never ``inf`` or ``nan``).
        """
        rows = []
        for _, p in self.parameters.iterrows():
            if p.verdict == "fixed":
                est, se, ci = f"{p.estimate:.5g}", "—", "—"
                verdict = "fixed at the given value, not fitted"
            elif p.verdict == VERDICTS[2]:
                # The number is the search's last value, not a measurement: say so.
                est, se, ci = f"({p.estimate:.3g})", "—", "—"
                verdict = f"{p.verdict} ({p.why})"
            else:
                est, se = text.fmt_number(p.estimate, ".5g"), f"± {text.fmt_number(p.se, '.2g')}"
                ci = text.interval_text(p.lower, p.upper)   # never "[2, 2]" when narrow
                verdict = p.verdict + (f" ({p.why})" if p.why else "")
            rows.append({"parameter": p.label, "estimate": est, "standard error": se,
                         "95 % interval": ci, "verdict": verdict})
        return pd.DataFrame(rows).set_index("parameter")

    def report(self, validation=None):
        """Text report: the parameter table, the fit on each record, the notes.

        Parameters
        ----------
        validation : sequence of FitMetrics, optional
            Also printed, under "validation".
        """
        def metrics_text(rows):
            return pd.DataFrame(rows).set_index("record").to_string(
                float_format=lambda v: f"{v:.4g}")

        lines = ["Identified model (LuGre, eqs. 4.1–4.3): estimates, standard errors from the "
                 "Jacobian, 95 % intervals and verdicts", "",
                 self.table().to_string(), "",
                 "Fit on the estimation record(s) (simulated vs measured position):",
                 self.fits.to_string(float_format=lambda v: f"{v:.4g}")]
        if validation:
            lines += ["", "Validation (simulated vs measured position):",
                      metrics_text([m.as_row() for m in validation])]
        lines += ["", "Notes:"] + [f"- {n}" for n in self.notes]
        return "\n".join(lines)

    def validate(self, record):
        """:class:`FitMetrics` of the identified model on another record (same experiment kind)."""
        return validate_model(self.friction, self.cart, record, offset=self.offset,
                              controller=self.controller,
                              max_substep=self.settings.get("validation_substep"))

    def simulate(self, record):
        """``t``, measured ``x`` and simulated ``x_sim`` [m] of a record (offset as in validate)."""
        x_sim = simulate_record(record, self.friction, self.cart, offset=self.offset,
                                controller=self.controller,
                                max_substep=self.settings.get("validation_substep"))
        e = _position_error(record, x_sim, self.controller is not None)
        return pd.DataFrame({"t": record.t, "x": record.x, "x_sim": record.x + e})


def _initial_values(records, directional, offset, glides, vs0, idim_cutoff_hz, notes):
    """Stages (i) and (ii): starting values and the fits they came from."""
    start = {}
    glide_fit = None
    if glides is None:
        found = [find_glides(r) for r in records]
        table = pd.concat(found, ignore_index=True) if found else pd.DataFrame()
        origin = "found in the record(s)"
    else:
        table = pd.DataFrame(glides) if not isinstance(glides, pd.DataFrame) else glides
        origin = "given"
        for col in ("v_ss", "F_ss"):
            if col not in table:
                raise ValueError(f"identify: glides must have columns v_ss [m/s] and F_ss [N]; "
                                 f"{col!r} is missing (has {', '.join(map(str, table.columns))})")
    n_glides = len(table)
    if n_glides:
        v, F = table["v_ss"].to_numpy(float), table["F_ss"].to_numpy(float)
    try:
        if directional and n_glides and min((v > 0).sum(), (v < 0).sum()) >= 4:
            glide_fit = fit_steady_state_directional(v, F, vs0)
            for s, side in (("pos", glide_fit.positive), ("neg", glide_fit.negative)):
                start[f"Fc_{s}"], start[f"sigma2_{s}"] = side.Fc, side.sigma2
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) per direction at "
                         f"v_s = {vs0:g} m/s gives F_C and σ2 for each sign")
        elif n_glides >= 4:
            glide_fit = fit_steady_state(v, F, vs0)
            start["Fc"], start["sigma2"] = glide_fit.Fc, glide_fit.sigma2
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) at v_s = {vs0:g} "
                         "m/s gives F_C and σ2" + (" (one model for both directions: fewer "
                                                   "than 4 glides of each sign)"
                                                   if directional else ""))
        else:
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) needs at least 4, "
                         "so F_C and σ2 start from the inverse dynamic model")
    except ValueError as exc:
        notes.append(f"(i) steady glides: the least squares of eq. (5.8) failed ({exc}); "
                     "F_C and σ2 start from the inverse dynamic model")
        glide_fit = None
    idim = _idim_stacked(records, directional, idim_cutoff_hz)
    if idim is None:
        raise ValueError("identify: every record is too short for the inverse dynamic model "
                         "(stage ii); give longer records")
    est, se, used, cond = idim
    notes.append(f"(ii) inverse dynamic model (IDIM-LS, {idim_cutoff_hz:g} Hz zero-phase "
                 f"Butterworth, parallel filtering) on {', '.join(used)}: M = {est['M']:.4g} kg "
                 f"(condition number {cond:.3g})")
    start["m"] = est["M"] if est["M"] > 0 else None
    if start["m"] is None:
        raise ValueError(f"identify: the inverse dynamic model gives a mass M = {est['M']:.4g} "
                         "kg ≤ 0; the records do not excite the inertia (no accelerations)")
    if directional:
        pairs = (("pos", "Fv_pos", "Fc_pos"), ("neg", "Fv_neg", "Fc_neg"))
    else:
        pairs = (("", "Fv", "Fc"),)
    for s, fv, fc in pairs:
        fc_name, s2_name = (f"Fc_{s}", f"sigma2_{s}") if s else ("Fc", "sigma2")
        if fc_name not in start:
            start[fc_name] = est[fc]
            start[s2_name] = est[fv]
    if offset:
        start["offset"] = est.get("offset", 0.0)
    for name in list(start):
        base = _base(name)
        if base in ("Fc", "sigma2") and not start[name] > 0:
            scale = max(abs(float(start[k])) for k in start if _base(k) == "Fc") or 1.0
            floor = 0.05 * scale if base == "Fc" else 0.01 * scale / 0.1
            notes.append(f"(ii) {parameter_label(name)} came out {start[name]:.3g} ≤ 0; the "
                         f"search starts at {floor:.3g} instead")
            start[name] = floor
    return start, glide_fit, {"estimates": est, "se": se, "records": tuple(used),
                              "condition_number": cond}


def _check_against_glides(rows, glide_fit, directional):
    """Compare the output-error F_C, σ2 with the glides' (independent data); widen if they differ.

    Two estimates of one quantity from different experiments that disagree by
    more than :data:`GLIDE_CONSISTENCY_Z` combined standard errors mean the
    model does not describe both (an unmodelled force, a parameter the record
    cannot pin down pulling the others): neither interval alone is honest, so
    the reported one spans both and the verdict says why.
    """
    if glide_fit is None:
        return
    if directional and isinstance(glide_fit, DirectionalSteadyStateFit):
        sides = {"_pos": glide_fit.positive, "_neg": glide_fit.negative}
    elif not directional and isinstance(glide_fit, SteadyStateFit):
        sides = {"": glide_fit}
    else:
        return
    for row in rows:
        base, side = _base(row["name"]), row["name"][len(_base(row["name"])):]
        if base not in ("Fc", "sigma2") or side not in sides or row["verdict"] not in \
                VERDICTS[:2]:
            continue
        g = sides[side]
        value, se = getattr(g, base), getattr(g, base + "_se")
        z = abs(row["estimate"] - value) / math.hypot(row["se"], se)
        if z <= GLIDE_CONSISTENCY_Z:
            continue
        unit = PARAMETER_INFO[base][0]
        row["lower"] = min(row["lower"], value - Z95 * se)
        row["upper"] = max(row["upper"], value + Z95 * se)
        row["verdict"] = VERDICTS[1]
        row["why"] = (f"the steady glides give {value:.4g} ± {se:.2g} {unit} (eq. 5.8), "
                      f"{z:.1f} standard errors away: the model does not fit both, so the "
                      "interval spans both")


def _complete_start(start, names, vs0):
    """Starting σ0, σ1, F_S, v_s from the thesis's rules (§5.3) and the bounds of the search."""
    sides = [n.split("_", 1)[1] for n in names if n.startswith("Fc_")] or [""]

    def key(p, s):
        return f"{p}_{s}" if s else p

    fc_max = max(start[key("Fc", s)] for s in sides)
    for s in sides:
        start.setdefault(key("Fs", s), 1.1 * start[key("Fc", s)])
        start.setdefault(key("vs", s), vs0)
    fs_max = max(start[key("Fs", s)] for s in sides)
    s2_mean = float(np.mean([start[key("sigma2", s)] for s in sides]))
    start.setdefault("sigma0", fs_max / PRESLIDING_GUESS)
    m = start["m"]
    crit = 2.0 * math.sqrt(start["sigma0"] * m)
    # σ1 by eqs. (5.14)–(5.15) with the thesis's ξ = 0.5 (ERRATA E6); at least 1 % of critical.
    start.setdefault("sigma1", max(0.5 * crit - s2_mean, 0.01 * crit))
    bounds = {}
    for name in names:
        base, v0 = _base(name), start[name]
        if base == "m":
            b = (v0 / 5, v0 * 5)
        elif base == "sigma0":
            b = (fc_max / 1e-3, fc_max / 1e-8)   # presliding range from 1 mm down to 10 nm
        elif base == "sigma1":
            b = (1e-4 * crit, 100.0 * crit)
        elif base in ("sigma2", "Fc"):
            b = (v0 / 10, v0 * 10)
        elif base == "vs":
            b = STRIBECK_VELOCITY_RANGE
        elif base == "Fs":
            bounds[name] = (0.0, 3.0)               # F_C ≤ F_S ≤ 4 F_C
            continue
        else:                                        # offset
            bounds[name] = (-10.0 * fc_max, 10.0 * fc_max)
            continue
        bounds[name] = (math.log(b[0]), math.log(b[1]))
    return start, bounds


def identify(records, *, directional=False, glides=None, offset=False, fixed=None,
             starts=3, seed=0, loss="linear", f_scale=None, controller=None, max_substep=None,
             vs0=0.005, idim_cutoff_hz=100.0, u_max=None, delta=2.0, max_nfev=None,
             stribeck=True, progress=None):
    """Identify a LuGre model from logged records, with standard errors and verdicts.

    Three stages (thesis ch. 5 and beyond):

    (i) **steady glides** — the least squares of eq. (5.8) (ERRATA E1) on the
        glides given (``glides``) or found in the records
        (:func:`find_glides`), per direction if ``directional``: F_C, σ2;
    (ii) **inverse dynamic model** — IDIM least squares
        (:func:`idim_ls`'s recipe) on all records: the mass, and F_C, σ2
        where (i) had no glides;
    (iii) **output error** — every parameter (m, σ0, σ1, σ2, F_C, F_S, v_s,
        per direction if asked, and an offset force if asked) refined by
        ``scipy.optimize.least_squares`` on the simulated-minus-measured
        position of each record: the record's input replayed on the model
        through :func:`frictionlib.simulate_open_loop` (or its closed loop
        through :func:`frictionlib.simulate`), ``starts`` seeded starts,
        bounds, optional robust loss. Positive parameters are fitted in logs
        (their scales differ by decades), F_S as F_S/F_C − 1 ∈ [0, 3].

    Uncertainty. From the Jacobian J of the residuals at the optimum
    (central differences): ``se_white`` from ``s² (JᵀJ)⁻¹``, which assumes
    white residuals of equal variance — they are not: encoder quantisation
    and any unmodelled force (a ripple, a drift) give residuals correlated
    over hundreds of samples, and then ``s² (JᵀJ)⁻¹`` understates the error,
    often by an order of magnitude. ``se_correlated`` comes from the sandwich
    ``(JᵀJ)⁻¹ Ω (JᵀJ)⁻¹`` with two estimates of the score covariance Ω, the
    larger taken per parameter: Newey–West (Bartlett weights out to each
    record's residual correlation length, the lag where its autocorrelation
    drops below 1/e) and batch means over :data:`SCORE_BATCHES` contiguous
    stretches of each record (which also catches weak but long-lasting
    correlation, as of quantisation error while the position creeps). The
    reported ``se`` is the largest of the three. Intervals: 95 %,
    multiplicative for the log-parameters. All are local (one
    linearisation) and still optimistic when the model misses a force of its
    own shape; the spread over starts (``starts`` table) shows how far the
    search can land apart.

    Verdicts (:data:`IDENTIFIED_REL_SE`, :data:`WEAK_REL_SE`): by the
    relative standard error, and "not identifiable from this record" when
    it is unbounded, when the estimate sits at a search bound, or — for σ0
    and σ1, which act only in presliding — when the presliding range
    F_S/σ0 is smaller than one encoder count of the record (the lab cart:
    about 21.5 µm against 45.4 µm), whatever the statistics say. F_C and σ2
    are also checked against the steady glides of stage (i), independent
    data: beyond :data:`GLIDE_CONSISTENCY_Z` combined standard errors apart
    they are "weakly identified" with an interval spanning both estimates.

    Parameters
    ----------
    records : Record or sequence of Record
        Each starts at rest. Open-loop records replay their input; with
        ``controller`` they are closed-loop records.
    directional : bool
        Separate σ2, F_C, F_S, v_s for v > 0 and v < 0 (σ0, σ1 shared).
    glides : pandas.DataFrame, optional
        Steady glides with columns ``v_ss`` [m/s], ``F_ss`` [N]
        (e.g. :func:`frictionlib.datasets.load_glides`); default: look for
        them in the records.
    offset : bool
        Also fit a constant force opposing the drive [N] (IDIM's offset).
    fixed : dict, optional
        Parameter name → value (SI) held fixed, e.g. ``{"sigma0": 1e5}``;
        F_S only together with F_C.
    starts : int
        Number of output-error starts (≥ 1): the first from stages (i)–(ii),
        the others seeded random perturbations of it.
    seed : int
        Seed of the perturbations.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        ``least_squares`` loss; robust ones down-weight outliers beyond
        ``f_scale`` [m] (default 1.4826 × the median absolute residual at the
        first start).
    controller : callable, optional
        ``controller(record)`` → a controller: the records are closed-loop
        and the loop is simulated (no offset profiling, absolute positions).
    max_substep : float, optional
        Integrator sub-step of the search [s]; default the record's sample
        period, at most 0.5 ms (the integrator is stable for any step; on the
        lab ramp 1 ms differs from the library's 0.1 ms by 17 µm RMS, less
        than one 45 µm count). The validation uses the library's 0.1 ms.
    vs0 : float
        Stribeck velocity of the glide regressor and of the first start [m/s]
        (the thesis's 5 mm/s).
    idim_cutoff_hz : float
        Butterworth cut-off of stage (ii) [Hz].
    u_max : float, optional
        Voltage limit of the returned cart [V]; default the larger of 24 V and
        the largest logged input.
    delta : float
        Stribeck exponent δ (2 in eq. 4.3), not fitted.
    max_nfev : int, optional
        Iterations (function evaluations besides the Jacobian's) per start (default 100).
    stribeck : bool
        False: no Stribeck drop (F_S = F_C; v_s is then not a parameter) — the
        Coulomb + viscous structure with LuGre's bristles, for a fair
        comparison with an IDIM-LS Coulomb model under the same criterion.
    progress : callable, optional
        ``progress(start, starts)`` after each start.

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        On bad arguments, or records that cannot be identified at all.

    Examples
    --------
    Mass and viscous friction from 2 s of an exactly measured sine response, the rest held
    (a full fit of all seven parameters takes tens of seconds; notebook 05b runs one):

    >>> from frictionlib import LuGre, Cart, simulate_open_loop
    >>> true = LuGre(sigma2=4.0, Fc=1.5, Fs=1.5, vs=0.01)
    >>> run = simulate_open_loop(lambda t: 4.0 * np.sin(3 * t), 2.0, 500.0, friction=true,
    ...                          cart=Cart(m=1.5))
    >>> rec = Record.from_frame(run.data, {"t": "t", "x": "x", "u": "u"}, K=0.667)
    >>> held = {"sigma0": 1e5, "sigma1": 400.0, "Fc": 1.5, "Fs": 1.5, "vs": 0.01}
    >>> fit = identify(rec, starts=1, fixed=held)
    >>> fit.parameters.loc[["m", "sigma2"], "estimate"].round(2).tolist()
    [1.5, 4.0]
    >>> fit.parameters.loc[["m", "sigma2", "Fc"], "verdict"].tolist()
    ['identified', 'identified', 'fixed']
    """
    if isinstance(records, Record):
        records = (records,)
    records = tuple(records)
    if not records or not all(isinstance(r, Record) for r in records):
        raise ValueError("identify: records must be a Record or a non-empty sequence of them")
    closed = controller is not None
    if closed and not callable(controller):
        raise ValueError("identify: controller must be a callable record → controller")
    if open_u := [r.name for r in records if (r.u is None) != (records[0].u is None)]:
        raise ValueError(f"identify: records {open_u} give the input differently (voltage or "
                         "force) from the first; use one kind")
    Ks = {r.K for r in records}
    if len(Ks) > 1:
        raise ValueError(f"identify: the records have different force constants {sorted(Ks)}")
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ValueError(f"identify: starts = {starts!r} must be an integer >= 1")
    if loss not in _ROBUST_WEIGHT:
        raise ValueError(f"identify: loss = {loss!r}; allowed: {', '.join(_ROBUST_WEIGHT)}")
    vs0 = validate_number("identify", "vs0", vs0, low=STRIBECK_VELOCITY_RANGE[0],
                          high=STRIBECK_VELOCITY_RANGE[1],
                          allowed=f"v_s must lie in {STRIBECK_VELOCITY_RANGE} m/s")
    names = parameter_names(directional, offset, stribeck)
    fixed = dict(fixed or {})
    for name, value in fixed.items():
        if name not in names:
            raise ValueError(f"identify: fixed parameter {name!r} is not one of "
                             f"{', '.join(names)}")
        low = None if name == "offset" else 0
        fixed[name] = validate_number("identify", f"fixed[{name!r}]", value, low=low,
                                      low_open=low is not None,
                                      allowed=f"{parameter_label(name)} must be > 0")
        if _base(name) == "Fs" and name.replace("Fs", "Fc") not in fixed:
            raise ValueError(f"identify: fix {name} only together with "
                             f"{name.replace('Fs', 'Fc')} (F_S is fitted as F_S/F_C − 1)")
    rate = min(r.sample_rate for r in records)
    if max_substep is None:
        max_substep = min(1.0 / rate, 5e-4)
    max_substep = validate_number("identify", "max_substep", max_substep, low=0,
                                  low_open=True, allowed="must be > 0 s")
    notes = []
    start, glide_fit, idim = _initial_values(records, directional, offset, glides, vs0,
                                             idim_cutoff_hz, notes)
    start.update(fixed)
    start, bounds = _complete_start(start, names, vs0)
    space = _Space(names, fixed, start, bounds)
    K = records[0].K if records[0].u is not None else 1.0
    drive_max = max(float(np.max(np.abs(r.input))) for r in records)
    cart_u_max = u_max if u_max is not None else max(24.0, 1.01 * drive_max)
    blocks, pos = [], 0
    for r in records:
        blocks.append(slice(pos, pos + r.n))
        pos += r.n
    n_total = pos
    x_span = max(float(np.ptp(r.x)) for r in records)

    def split(values):
        if not stribeck:
            # No Stribeck drop: F_S = F_C (v_s then changes nothing; the first guess is kept).
            for s in ("_pos", "_neg") if directional else ("",):
                values = {**values, f"Fs{s}": values[f"Fc{s}"], f"vs{s}": vs0}
        fr = build_model(values, directional, delta)
        return fr, Cart(m=values["m"], K=K, u_max=cart_u_max), values.get("offset", 0.0)

    def residuals(theta, substep=max_substep):
        from .simulation import SimulationError

        fr, cart, off = split(space.values(theta))
        out = np.empty(n_total)
        for r, sl in zip(records, blocks):
            try:
                x_sim = simulate_record(r, fr, cart, offset=off, controller=controller,
                                        max_substep=substep)
            except SimulationError:
                out[sl] = 10.0 * x_span    # diverged: a large, finite penalty
                continue
            out[sl] = _position_error(r, x_sim, closed)
        return out

    theta0 = space.to_theta(start)
    lo, hi = space.lower(), space.upper()
    p = theta0.size
    if p == 0:
        raise ValueError("identify: every parameter is fixed; nothing to fit")
    rng = np.random.default_rng(seed)
    spread = np.array([0.3 if _base(c.name) in ("m", "Fc", "sigma2") else
                       0.25 if c.kind == "ratio" else 1.0 if c.kind == "log" else 0.2
                       for c in space.coords])
    if f_scale is None and loss != "linear":
        r0 = residuals(theta0)
        f_scale = max(1.4826 * float(np.median(np.abs(r0 - np.median(r0)))), 1e-12)
    ls_kw = dict(bounds=(lo, hi), x_scale="jac", diff_step=1e-3, loss=loss,
                 ftol=1e-5, xtol=1e-5, max_nfev=max_nfev or 100)
    if loss != "linear":
        ls_kw["f_scale"] = f_scale
    results = []
    for i in range(starts):
        if i == 0:
            th = theta0
        else:
            width = np.where(np.isfinite(hi - lo), spread, 0.0)
            th = np.clip(theta0 + rng.uniform(-1, 1, p) * width, lo, hi)
        sol = optimize.least_squares(residuals, th, **ls_kw)
        results.append(sol)
        if progress is not None:
            progress(i + 1, starts)
    best = min(results, key=lambda s: s.cost)
    theta = best.x
    notes.append(f"(iii) output error: {p} parameters, {starts} start(s) (seed {seed}), loss "
                 f"{loss!r}, integrator sub-step {max_substep * 1e3:.3g} ms; best RMS error "
                 f"{1e6 * math.sqrt(2 * best.cost / n_total):.4g} µm")
    # Is the coarse sub-step of the search accurate enough? Compare it with the library's
    # integrator at the optimum: if their difference is not small against the residual, the
    # optimum is polished (and the Jacobian taken) with the accurate integrator, so that
    # integration error is not fitted as if it were a property of the friction.
    from .plant import DEFAULT_MAX_SUBSTEP

    substep = max_substep
    rms_best = math.sqrt(2 * best.cost / n_total)
    if max_substep > DEFAULT_MAX_SUBSTEP:
        fine = residuals(theta, DEFAULT_MAX_SUBSTEP)
        drift = float(np.sqrt(np.mean((fine - best.fun) ** 2)))
        if drift > 0.1 * rms_best:
            substep = DEFAULT_MAX_SUBSTEP
            polish = optimize.least_squares(lambda th: residuals(th, substep), theta,
                                            **ls_kw)
            theta, best_cost = polish.x, polish.cost
            notes.append(f"(iii) the {max_substep * 1e3:.3g} ms sub-step of the search differs "
                         f"from the library's {substep * 1e3:.3g} ms by {drift * 1e6:.3g} µm RMS "
                         f"(residual {rms_best * 1e6:.3g} µm): optimum polished and standard "
                         f"errors taken at {substep * 1e3:.3g} ms")
            rms_best = math.sqrt(2 * best_cost / n_total)
        else:
            notes.append(f"(iii) the {max_substep * 1e3:.3g} ms sub-step of the search differs "
                         f"from the library's {DEFAULT_MAX_SUBSTEP * 1e3:.3g} ms by "
                         f"{drift * 1e6:.3g} µm RMS, under a tenth of the residual "
                         f"({rms_best * 1e6:.3g} µm): kept")
    # Final Jacobian by central differences (one-sided at a bound), 10⁻³ in each coordinate.
    r = residuals(theta, substep)
    J = np.empty((n_total, p))
    for j in range(p):
        h = 1e-3
        up, down = theta.copy(), theta.copy()
        up[j] = min(theta[j] + h, hi[j])
        down[j] = max(theta[j] - h, lo[j])
        J[:, j] = (residuals(up, substep) - residuals(down, substep)) / (up[j] - down[j])
    if loss != "linear":
        w = np.sqrt(_ROBUST_WEIGHT[loss]((r / f_scale) ** 2))
        Jw, rw = J * w[:, None], r * w
    else:
        Jw, rw = J, r
    dof = n_total - p - (0 if closed else len(records))
    s2 = float(rw @ rw) / max(dof, 1)
    norms = np.linalg.norm(Jw, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    Js = Jw / safe
    _, sv, vt = np.linalg.svd(Js, full_matrices=False)
    rank_tol = sv[0] * 1e-10 if sv.size and sv[0] > 0 else 0.0
    good = sv > rank_tol
    inv_s = (vt[good].T / sv[good] ** 2) @ vt[good] / np.outer(safe, safe)
    null = vt[~good]
    unbounded = (norms == 0) | (np.any(np.abs(null) > 1e-6, axis=0) if null.size else False)
    cov_white = s2 * inv_s
    meat_hac, meat_batch, widths = _score_meats(Jw, rw, blocks)
    cov_hac, cov_batch = inv_s @ meat_hac @ inv_s, inv_s @ meat_batch @ inv_s
    G = space.gradient(theta)
    values = space.values(theta)
    # The correlation matrix comes from the more conservative of the two sandwiches (larger
    # variances relative to the white-residual ones, summed over the parameters); each
    # parameter's correlated standard error is the larger of the two.
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = [np.nansum(np.diag(c) / np.diag(cov_white)) for c in (cov_hac, cov_batch)]
    cov_corr = cov_hac if ratio[0] >= ratio[1] else cov_batch
    cw_nat, cc_nat = G @ cov_white @ G.T, G @ cov_corr @ G.T
    var_corr_nat = np.maximum(np.diag(G @ cov_hac @ G.T), np.diag(G @ cov_batch @ G.T))
    se_white_nat = np.sqrt(np.maximum(np.diag(cw_nat), 0.0))
    se_corr_nat = np.sqrt(np.maximum(var_corr_nat, 0.0))
    se_int = np.sqrt(np.maximum.reduce([np.diag(cov_white), np.diag(cov_hac),
                                        np.diag(cov_batch), np.zeros(p)]))
    # Unbounded directions: a parameter with any weight on a null direction (and F_S when
    # F_C is unbounded) has no finite standard error.
    unb = np.abs(G) @ unbounded.astype(float) > 0
    friction, cart, off = split(values)
    resolutions = [r_.resolution for r_ in records if r_.resolution is not None]
    count = min(resolutions) if resolutions else None
    presliding = max(values[n] for n in names if _base(n) == ("Fs" if stribeck else "Fc")) \
        / values["sigma0"]
    with np.errstate(divide="ignore", invalid="ignore"):
        sd = np.sqrt(np.diag(cc_nat))
        corr = cc_nat / np.outer(sd, sd)
    corr[unb, :] = np.nan
    corr[:, unb] = np.nan
    free = space.free
    fc_scale = float(np.mean([values[n] for n in names if _base(n) == "Fc"]))
    rows = []
    for name in names:
        label = parameter_label(name)
        if name in fixed:
            rows.append(dict(name=name, label=label, estimate=values[name], se=0.0,
                             se_white=0.0, se_correlated=0.0, lower=values[name],
                             upper=values[name], rel_se=0.0, verdict="fixed",
                             why="held at the given value"))
            continue
        j = free.index(name)
        c = space.coords[j]
        est = values[name]
        sew, sec = float(se_white_nat[j]), float(se_corr_nat[j])
        se = max(sew, sec)
        if c.kind == "log":
            rel = float(se_int[j])
            # exp() overflows beyond ~709: such an interval is unbounded, not a number.
            span = Z95 * rel
            lower = est * math.exp(-span) if span < 700 else 0.0
            upper = est * math.exp(span) if span < 700 else math.inf
        elif c.kind == "ratio":
            rel = se / est
            lower, upper = max(0.0, est - Z95 * se), est + Z95 * se
        else:
            rel = se / fc_scale
            lower, upper = est - Z95 * se, est + Z95 * se
        at_bound = min(theta[j] - lo[j], hi[j] - theta[j]) <= 1e-6 * max(1.0, hi[j] - lo[j])
        if unb[j] or not math.isfinite(se):
            se = sew = sec = rel = math.inf
            lower, upper = 0.0, math.inf
        why = ""
        partner = ""
        if np.isfinite(corr[j]).any():
            others = [(abs(corr[j, k]), free[k]) for k in range(p) if k != j
                      and np.isfinite(corr[j, k])]
            if others:
                rho, other = max(others)
                if rho > 0.95:
                    partner = (f"correlated with {parameter_label(other).split(' [')[0]}, "
                               f"|ρ| = {rho:.2f}")
        if not math.isfinite(rel):
            verdict = VERDICTS[2]
            why = "the record does not constrain it: its standard error is unbounded"
        elif at_bound:
            verdict = VERDICTS[2]
            bound = lo[j] if theta[j] - lo[j] <= hi[j] - theta[j] else hi[j]
            shown = math.exp(bound) if c.kind == "log" else bound
            if c.kind == "ratio":
                why = ("the fit runs to F_S = F_C: the record shows no Stribeck drop"
                       if bound == 0.0 else "the fit runs to F_S = 4 F_C, the search bound")
            else:
                unit = PARAMETER_INFO[_base(name)][0]
                why = f"the fit runs to the search bound {shown:.3g} {unit}"
        elif _base(name) in ("sigma0", "sigma1") and count is not None and presliding < count:
            verdict = VERDICTS[2]
            why = (f"the whole presliding range F_S/σ0 = {presliding * 1e6:.3g} µm is less "
                   f"than one encoder count, {count * 1e6:.3g} µm")
        elif rel <= IDENTIFIED_REL_SE:
            verdict = VERDICTS[0]
        elif rel <= WEAK_REL_SE:
            verdict = VERDICTS[1]
            why = f"relative standard error {100 * rel:.0f} %"
        else:
            verdict = VERDICTS[2]
            why = f"relative standard error {100 * rel:.0f} %"
        rows.append(dict(name=name, label=label, estimate=est, se=se, se_white=sew,
                         se_correlated=sec, lower=lower, upper=upper, rel_se=rel,
                         verdict=verdict, why="; ".join(filter(None, (why, partner)))))
    _check_against_glides(rows, glide_fit, directional)
    parameters = pd.DataFrame(rows).set_index("name")
    correlation = pd.DataFrame(corr, index=free, columns=free)
    fits = []
    for r_ in records:
        x_sim = simulate_record(r_, friction, cart, offset=off, controller=controller)
        e = _position_error(r_, x_sim, closed)
        fits.append(fit_metrics(r_.x, r_.x + e, r_.name).as_row())
    start_rows = []
    for i, sol in enumerate(results):
        row = {"start": i, "cost": float(sol.cost), "RMS error [µm]":
               1e6 * math.sqrt(2 * sol.cost / n_total), "evaluations": int(sol.nfev),
               "best": sol is best}
        row.update(space.values(sol.x))
        start_rows.append(row)
    notes.append(f"standard errors: the largest of the white-residual s²(JᵀJ)⁻¹, the "
                 f"Newey–West sandwich (residual correlation length "
                 f"{', '.join(str(w) for w in widths)} samples) and the batch-means sandwich "
                 f"({SCORE_BATCHES} batches per record)")
    if count is not None:
        notes.append(f"presliding range F_S/σ0 = {presliding * 1e6:.3g} µm at the estimate; one "
                     f"encoder count = {count * 1e6:.3g} µm")
        floor = count / math.sqrt(12.0)
        if rms_best > 10 * floor:
            notes.append(f"the residual ({rms_best * 1e6:.3g} µm RMS) is {rms_best / floor:.0f} "
                         f"times the encoder's quantisation noise ({floor * 1e6:.3g} µm): the "
                         "model misses something (an unmodelled force, a wrong structure) or "
                         "the search stopped in a local minimum — the intervals include this "
                         "misfit only as far as the correlated-residual estimate captures it")
    settings = dict(directional=directional, offset=offset, fixed=fixed, starts=starts,
                    seed=seed, loss=loss, f_scale=f_scale, closed_loop=closed,
                    max_substep=max_substep, vs0=vs0, idim_cutoff_hz=idim_cutoff_hz,
                    delta=delta, stribeck=stribeck, validation_substep=None,
                    records=[r_.name for r_ in records])
    return Identification(friction=friction, cart=cart, offset=float(off),
                          parameters=parameters, correlation=correlation,
                          singular_values=sv / sv[0] if sv.size and sv[0] > 0 else sv,
                          fits=pd.DataFrame(fits).set_index("record"),
                          starts=pd.DataFrame(start_rows), glides=glide_fit, idim=idim,
                          notes=tuple(notes), settings=settings, records=records,
                          controller=controller, residuals=tuple(r[sl] for sl in blocks),
                          jacobian=J)


# -- saving and loading an identified model ------------------------------------------------------

#: Format tag of :func:`save_model` files.
MODEL_FORMAT = "frictionlib.identified_model"


@dataclass(frozen=True)
class IdentifiedModel:
    """A model read back by :func:`load_model`.

    Attributes
    ----------
    friction : LuGre or DirectionalLuGre
        Usable by :func:`frictionlib.simulate`.
    cart : Cart
    offset : float
        Constant force opposing the drive [N].
    parameters : tuple of dict
        The parameter table as saved (estimate, se, interval, verdict, why;
        ``None`` where a number is unbounded).
    fits : tuple of dict
        Fit metrics on the estimation records.
    notes : tuple of str
    settings : dict
    metadata : dict
        Anything the writer added (e.g. the checksum of the data it came from).
    """

    friction: object
    cart: Cart
    offset: float = 0.0
    parameters: tuple = ()
    fits: tuple = ()
    notes: tuple = ()
    settings: dict = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)


def _json_number(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


def _friction_dict(friction):
    keys = ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs", "delta")
    if isinstance(friction, DirectionalLuGre):
        return {"type": "DirectionalLuGre",
                "positive": {k: getattr(friction.positive, k) for k in keys},
                "negative": {k: getattr(friction.negative, k) for k in keys}}
    if isinstance(friction, LuGre):
        return {"type": "LuGre", **{k: getattr(friction, k) for k in keys}}
    raise ValueError(f"save_model: friction {friction!r} is not a LuGre or DirectionalLuGre")


def save_model(model, path, *, cart=None, offset=0.0, metadata=None):
    """Write an identified model to a JSON file (SI units).

    Parameters
    ----------
    model : Identification, IdentifiedModel, LuGre or DirectionalLuGre
        With a bare friction model, ``cart`` (default :class:`Cart`) and
        ``offset`` [N] complete it.
    path : str or Path
        The file to write.
    metadata : dict, optional
        JSON-ready extra information, read back as ``IdentifiedModel.metadata``.

    Returns
    -------
    Path

    Examples
    --------
    >>> import tempfile, os
    >>> from frictionlib import LuGre
    >>> path = save_model(LuGre(), os.path.join(tempfile.mkdtemp(), "m.json"))
    >>> load_model(path).friction == LuGre()
    True
    """
    if isinstance(model, Identification):
        params = [{"name": n, **{k: _json_number(v) for k, v in row.items()}}
                  for n, row in model.parameters.iterrows()]
        fits = [{"record": n, **{k: _json_number(v) for k, v in row.items()}}
                for n, row in model.fits.iterrows()]
        settings = {k: v for k, v in model.settings.items() if k != "fixed"}
        settings["fixed"] = dict(model.settings.get("fixed", {}))
        friction, cart_, off, notes = model.friction, model.cart, model.offset, model.notes
    elif isinstance(model, IdentifiedModel):
        params, fits, settings = list(model.parameters), list(model.fits), dict(model.settings)
        friction, cart_, off, notes = model.friction, model.cart, model.offset, model.notes
    else:
        friction, cart_, off = model, Cart() if cart is None else cart, offset
        params, fits, settings, notes = [], [], {}, ()
    if not isinstance(cart_, Cart):
        raise ValueError(f"save_model: cart = {cart_!r} is not a Cart")
    doc = {"format": MODEL_FORMAT, "version": 1, "friction": _friction_dict(friction),
           "cart": {"m": cart_.m, "K": cart_.K, "u_max": cart_.u_max},
           "offset": float(validate_number("save_model", "offset", off, allowed="in N")),
           "parameters": params, "fits": fits, "notes": list(notes),
           "settings": {k: _json_number(v) for k, v in settings.items()},
           "metadata": dict(metadata or (model.metadata if isinstance(model, IdentifiedModel)
                                         else {}))}
    path = Path(path)
    path.write_text(json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n",
                    encoding="utf-8")
    return path


def load_model(path):
    """Read a model written by :func:`save_model`.

    Returns
    -------
    IdentifiedModel

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not a model file of this format (the message says what is wrong).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"load_model: {path} not found")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"load_model: {path} is not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != MODEL_FORMAT:
        raise ValueError(f"load_model: {path} is not a {MODEL_FORMAT} file (written by "
                         "identification.save_model)")
    fr = doc["friction"]
    if fr.get("type") == "DirectionalLuGre":
        friction = DirectionalLuGre(LuGre(**fr["positive"]), LuGre(**fr["negative"]))
    elif fr.get("type") == "LuGre":
        friction = LuGre(**{k: v for k, v in fr.items() if k != "type"})
    else:
        raise ValueError(f"load_model: {path}: unknown friction type {fr.get('type')!r}")
    return IdentifiedModel(friction=friction, cart=Cart(**doc["cart"]),
                           offset=float(doc.get("offset", 0.0)),
                           parameters=tuple(doc.get("parameters", ())),
                           fits=tuple(doc.get("fits", ())), notes=tuple(doc.get("notes", ())),
                           settings=dict(doc.get("settings", {})),
                           metadata=dict(doc.get("metadata", {})))


# -- command line: python -m frictionlib identify ----------------------------------------------

def _parse_pairs(text, what):
    out = {}
    for item in filter(None, (s.strip() for s in (text or "").split(","))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise ValueError(f"{what}: {item!r} is not NAME=VALUE")
        out[key.strip()] = value.strip()
    return out


def configure_cli(parser):
    """Options of ``python -m frictionlib identify`` (see :func:`run_cli`)."""
    parser.add_argument("record", help="the log: .csv, .txt, .parquet or .mat")
    parser.add_argument("--columns", default="",
                        help="ROLE=COLUMN,... with roles t (s), x (m) or counts, u (V) or "
                             "force (N), e.g. t=time,x=pos,u=volt (default: the role names)")
    parser.add_argument("--K", default=None,
                        help="force constant [N/V] for a voltage input (a number, or the name "
                             "of a scalar variable of a .mat file)")
    parser.add_argument("--count-size", type=float, default=None,
                        help="one encoder count [m], with the counts role")
    parser.add_argument("--resolution", type=float, default=None,
                        help="one encoder count [m] when x is in metres")
    parser.add_argument("--glides", default=None,
                        help="CSV of steady glides with columns v_ss [m/s] and F_ss [N]")
    parser.add_argument("--directional", action="store_true",
                        help="separate friction for v > 0 and v < 0")
    parser.add_argument("--fix", default="",
                        help="NAME=VALUE,... parameters held fixed (SI), e.g. sigma0=1e5")
    parser.add_argument("--starts", type=int, default=3, help="output-error starts (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the starts (default 0)")
    parser.add_argument("--loss", default="linear", choices=sorted(_ROBUST_WEIGHT),
                        help="least-squares loss (default linear)")
    parser.add_argument("--validate", default=None, metavar="OTHER",
                        help="a second record (same columns) to validate on")
    parser.add_argument("--out", required=True, help="where to write the model (JSON)")


def run_cli(args):
    """Run ``identify`` from the command line; prints the report, writes the JSON; exit status."""
    import sys

    try:
        columns = _parse_pairs(args.columns, "--columns") or None
        K = args.K
        if K is not None:
            try:
                K = float(K)
            except ValueError:
                if not str(args.record).lower().endswith(".mat"):
                    raise ValueError(f"--K {args.K!r} is not a number (the name of a variable "
                                     "works only for a .mat record)") from None
        fixed = {k: float(v) for k, v in _parse_pairs(args.fix, "--fix").items()}
        kw = dict(K=K, count_size=args.count_size, resolution=args.resolution)
        record = Record.load(args.record, columns, **kw)
        glides = None
        if args.glides:
            glides = pd.read_csv(_existing(args.glides, "glides CSV"), comment="#")
        print(f"read {record!r} from {args.record}", flush=True)
        fit = identify(record, directional=args.directional, glides=glides, fixed=fixed,
                       starts=args.starts, seed=args.seed, loss=args.loss)
        validation = None
        if args.validate:
            other = Record.load(args.validate, columns, **kw)
            validation = [fit.validate(other)]
        print(fit.report(validation))
        path = save_model(fit, args.out)
        print(f"\nmodel written to {path}")
        return 0
    except (ValueError, FileNotFoundError, ImportError, OSError) as exc:
        print(f"python -m frictionlib identify: error: {exc}", file=sys.stderr)
        return 2
