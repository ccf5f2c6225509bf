"""The velocity step and the presliding damping, thesis eqs. (5.9)–(5.15).

- :func:`fit_velocity_step` — τ and v_ss of eq. (5.12) by nonlinear least squares, β and m
  from eq. (5.13) (with the Coulomb force, if given);
- :func:`bristle_damping` — σ1 from the linearised presliding dynamics, eqs. (5.14)–(5.15),
  with ω_n = √(σ0/m) (ERRATA E6).

SI units throughout: s, m/s, V, N/V, N, kg, N/m, N·s/m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize

from ..params import validate_number
from ._numerics import as_1d

__all__ = ["StepFit", "fit_velocity_step", "BristleDamping", "bristle_damping"]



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


def _step_model(t: np.ndarray, tau: float, v_ss: float) -> np.ndarray:
    return v_ss * (1.0 - np.exp(-t / tau))


def fit_velocity_step(t: Any, v: Any, amplitude: float, K: float, *, t_step: float = 0.0,
                      coulomb: float = 0.0) -> StepFit:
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
    t = as_1d("t", t, owner)
    v = as_1d("v", v, owner)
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


def bristle_damping(m: float, sigma0: float, xi: float, sigma2: float) -> BristleDamping:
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
