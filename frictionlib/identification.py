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
  decimation), the recipe of ``../shared/data/emps/README.md``.
- :func:`compare_open_loop` — replay a logged open-loop voltage on models and
  compare positions (figs. 5.2–5.4).

SI units throughout: m, m/s, m/s², N, V, kg, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize, signal

from .params import Cart, DirectionalLuGre, LuGre, Sensing, validate_number

__all__ = [
    "SteadyStateFit", "DirectionalSteadyStateFit", "StribeckScan", "fit_steady_state",
    "fit_steady_state_directional", "scan_stribeck_velocity", "steady_state_regressor",
    "StepFit", "fit_velocity_step", "BristleDamping", "bristle_damping",
    "IdimFit", "IdimPrediction", "idim_regressor", "idim_ls", "idim_predict",
    "LinearViscous", "ErrorMetrics", "OpenLoopComparison", "compare_open_loop",
    "THESIS_LINEAR_BETA",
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

    Steps (``../shared/data/emps/README.md``): zero-phase Butterworth low-pass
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
    from .simulate import simulate_open_loop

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
