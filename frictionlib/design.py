"""Gain design: pole placement, the SPR test of Theorem 6.2, the Lyapunov matrix of §7.4.

Also the analytic predictions the design rests on: where a PD stops under
Coulomb friction (§6.3), the Nyquist curve and poles of G(s) of eq. (6.8) and the
lines of the (k1, k2) plane where they change (§6.4.1), the Routh limit of a PID
(§4.2) and the stability of the observer's forward-Euler step (§6.4.3).

Poles are given as one complex number ``−b1 + b2 i`` with ``b1 > 0``; the
conjugate is implied. Gains are in SI units (N/m, N·s/m).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from scipy.linalg import solve_continuous_lyapunov

from .friction import lugre_p
from .params import Cart, DirectionalLuGre, LuGre, validate_number

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["SPRWarning", "check_pole", "pd_gains_from_poles", "dynamic_feedback_gains",
           "SPRResult", "spr_test", "spr_re_g", "spr_im_g", "warn_if_not_spr", "lyapunov_P",
           "lyapunov_P_scipy", "integral_gain", "min_observer_rate", "PD_MODEL_BETA",
           "static_error_band", "pd_stop_prediction", "nyquist", "g_poles", "complex_pole_k1",
           "line_45_k1", "spr_region", "pid_routh_limit", "LQRGains", "lqr_gains",
           "bryson_weights", "rule_weights", "adaptation_lambda_limit",
           "check_adaptation_lambda"]

#: Viscous coefficient of the linear model used for PD design, §6.3 [N·s/m].
PD_MODEL_BETA: float = 4.6


class SPRWarning(UserWarning):
    """C-O-A-L gains for which G(s) of eq. (6.8) is not strictly positive real."""


def check_pole(pole: complex) -> tuple[float, float]:
    """Validate a design pole and return (b1, b2) with pole = −b1 ± b2 i.

    Raises
    ------
    ValueError
        If the pole is not a finite number or its real part is ≥ 0 (unstable
        or marginally stable closed loop).

    Examples
    --------
    >>> check_pole(-4+4j)
    (4.0, 4.0)
    >>> check_pole(4+4j)
    Traceback (most recent call last):
    ...
    ValueError: pole = (4+4j): real part must be < 0 for a stable closed loop (e.g. -4+4j)
    """
    try:
        pole = complex(pole)
    except (TypeError, ValueError):
        raise ValueError(f"pole = {pole!r}: expected a complex number such as -4+4j") from None
    if not (np.isfinite(pole.real) and np.isfinite(pole.imag)):
        raise ValueError(f"pole = {pole!r}: must be finite")
    if pole.real >= 0:
        raise ValueError(f"pole = {pole!r}: real part must be < 0 for a stable closed loop "
                         "(e.g. -4+4j)")
    return -pole.real, abs(pole.imag)


def pd_gains_from_poles(pole: complex, m: float | None = None,
                        beta: float = PD_MODEL_BETA) -> tuple[float, float]:
    """PD gains by eq. (6.2): ``m s² + (β + k2) s + k1`` with roots −b1 ± b2 i.

    Parameters
    ----------
    pole : complex
        −b1 + b2 i [1/s].
    m : float
        Model mass [kg] (default 2 kg).
    beta : float
        Viscous coefficient of the linear model [N·s/m] (4.6, §6.3).

    Returns
    -------
    (k1, k2) : tuple of float
        ``k1 = m (b1² + b2²)`` [N/m], ``k2 = 2 m b1 − β`` [N·s/m]; e.g. −4±4i →
        (64, 11.4), −13±13i → (676, 47.4).

    Examples
    --------
    >>> k1, k2 = pd_gains_from_poles(-13+13j)
    >>> k1, round(k2, 2)
    (676.0, 47.4)
    """
    b1, b2 = check_pole(pole)
    m = Cart().m if m is None else validate_number("pd_gains_from_poles", "m", m, low=0,
                                                   low_open=True, allowed="mass must be > 0 kg")
    return m * (b1 * b1 + b2 * b2), 2.0 * m * b1 - beta


def dynamic_feedback_gains(pole: complex, m: float | None = None) -> tuple[float, float]:
    """α and β of eqs. (7.47)–(7.48) for the poles −b1 ± b2 i of ``m s² − β s − α``.

    Returns
    -------
    (alpha, beta) : tuple of float
        ``α = −m (b1² + b2²)`` [N/m] and ``β = −2 m b1`` [N·s/m], both negative
        in the convention ``K u = α e1 + β e2 + …``.

    Examples
    --------
    >>> dynamic_feedback_gains(-4+4j)
    (-64.0, -16.0)
    """
    b1, b2 = check_pole(pole)
    m = Cart().m if m is None else validate_number("dynamic_feedback_gains", "m", m, low=0,
                                                   low_open=True, allowed="mass must be > 0 kg")
    return -m * (b1 * b1 + b2 * b2), -2.0 * m * b1


def spr_re_g(omega: ArrayLike, k1: float | np.ndarray, k2: float | np.ndarray,
             friction: LuGre | None = None, m: float | None = None) -> np.ndarray:
    """Re G(iω) for G(s) = (σ1 s + σ0)/(m s² + k2 s + k1), eq. (6.9) with H = k2 s + k1.

    ``Re G(iω) = [σ0 (k1 − m ω²) + σ1 k2 ω²] / [(k1 − m ω²)² + k2² ω²]``
    (denominator corrected, ERRATA E9). Parameters as in :func:`spr_im_g`.

    Returns
    -------
    ndarray
        Re G(iω) [-]: G is dimensionless (σ1 s + σ0 and m s² + k2 s + k1 are both
        in N/m).

    Examples
    --------
    >>> round(float(spr_re_g(10.0, 350.0, 450.0)), 6)    # Re G(10i), as in spr_im_g's example
    1.838698
    """
    friction = LuGre() if friction is None else friction
    m = Cart().m if m is None else m
    w2 = np.asarray(omega, dtype=float) ** 2
    num = friction.sigma0 * (k1 - m * w2) + friction.sigma1 * k2 * w2
    den = (k1 - m * w2) ** 2 + k2 * k2 * w2
    return num / den


def spr_im_g(omega: ArrayLike, k1: float | np.ndarray, k2: float | np.ndarray,
             friction: LuGre | None = None, m: float | None = None) -> np.ndarray:
    """Im G(iω) for G(s) = (σ1 s + σ0)/(m s² + k2 s + k1), eq. (6.9) with H = k2 s + k1.

    ``Im G(iω) = ω [σ1 (k1 − m ω²) − σ0 k2] / [(k1 − m ω²)² + k2² ω²]``, with
    the denominator of ERRATA E9 (k2², not k2). Companion of :func:`spr_re_g`
    for the Nyquist plot of G.

    Parameters
    ----------
    omega : array_like
        Angular frequency ω [rad/s].
    k1, k2 : float
        H(s) = k2 s + k1: [N/m], [N·s/m].
    friction : LuGre, optional
        Supplies σ0 [N/m], σ1 [N·s/m] (§5.4 default).
    m : float, optional
        Model mass [kg] (2 kg).

    Returns
    -------
    ndarray
        Im G(iω) [-]: G is dimensionless (σ1 s + σ0 and m s² + k2 s + k1 are both
        in N/m).

    Examples
    --------
    >>> w = 10.0
    >>> complex(spr_re_g(w, 350.0, 450.0), spr_im_g(w, 350.0, 450.0))   # G(10i) [-]
    (1.8386977432482428-22.16093229744728j)
    >>> s = 1j * w
    >>> (495.0 * s + 1e5) / (2.0 * s * s + 450.0 * s + 350.0)            # the same, directly
    (1.8386977432482428-22.16093229744728j)
    """
    friction = LuGre() if friction is None else friction
    m = Cart().m if m is None else m
    w = np.asarray(omega, dtype=float)
    a = k1 - m * w * w
    return w * (friction.sigma1 * a - friction.sigma0 * k2) / (a * a + k2 * k2 * w * w)


@dataclass(frozen=True)
class SPRResult:
    """Outcome of the SPR test of Theorem 6.2 for H(s) = k2 s + k1.

    Attributes
    ----------
    k1, k2 : float
        The gains [N/m], [N·s/m].
    k2_min : float
        σ0 m / σ1 [N·s/m] (404.04 with the §5.4 values).
    k1_positive, k2_large_enough : bool
        The two analytic conditions.
    analytic : bool
        Both hold.
    min_re_g : float
        Minimum of Re G(iω) over a logarithmic grid of ω [-] (G is dimensionless).
    numeric : bool
        G strictly stable and Re G(iω) > 0 on the whole grid.
    """

    k1: float
    k2: float
    k2_min: float
    k1_positive: bool
    k2_large_enough: bool
    analytic: bool
    min_re_g: float
    numeric: bool

    def failures(self) -> list[str]:
        """The inequalities that fail, as readable strings."""
        out = []
        if not self.k1_positive:
            out.append(f"k1 = {self.k1:g} N/m must be > 0")
        if not self.k2_large_enough:
            out.append(f"k2 = {self.k2:g} N·s/m must be > σ0 m/σ1 = {self.k2_min:.2f} N·s/m")
        return out


def spr_test(k1: float, k2: float, friction: LuGre | None = None, m: float | None = None,
             omega: ArrayLike | None = None) -> SPRResult:
    """SPR test of Theorem 6.2, analytically and numerically.

    Parameters
    ----------
    k1, k2 : float
        Gains of H(s) = k2 s + k1 [N/m], [N·s/m].
    friction : LuGre
        Supplies σ0, σ1.
    m : float
        Mass [kg].
    omega : array_like, optional
        Frequencies for the numeric test [rad/s]; default 10⁻³ … 10⁷, 4 000 points.

    Returns
    -------
    SPRResult

    Examples
    --------
    >>> spr_test(350.0, 450.0).analytic        # the thesis's C-O-A-L gains
    True
    >>> spr_test(350.0, 300.0).failures()
    ['k2 = 300 N·s/m must be > σ0 m/σ1 = 404.04 N·s/m']
    """
    friction = LuGre() if friction is None else friction
    m = Cart().m if m is None else m
    k1 = validate_number("spr_test", "k1", k1, allowed="gain in N/m")
    k2 = validate_number("spr_test", "k2", k2, allowed="gain in N·s/m")
    k2_min = friction.sigma0 * m / friction.sigma1 if friction.sigma1 > 0 else np.inf
    omega = np.logspace(-3, 7, 4000) if omega is None else np.asarray(omega, dtype=float)
    re_g = spr_re_g(omega, k1, k2, friction, m)
    stable = k1 > 0 and k2 > 0  # roots of m s² + k2 s + k1 in the open left half-plane
    min_re = float(np.min(re_g))
    return SPRResult(k1=k1, k2=k2, k2_min=float(k2_min), k1_positive=k1 > 0,
                     k2_large_enough=k2 > k2_min, analytic=k1 > 0 and k2 > k2_min,
                     min_re_g=min_re, numeric=bool(stable and min_re > 0))


def warn_if_not_spr(k1: float, k2: float, friction: LuGre | None = None,
                    m: float | None = None) -> SPRResult:
    """Warn (SPRWarning) naming each failing inequality; the thesis uses such gains on purpose."""
    result = spr_test(k1, k2, friction, m)
    if not result.analytic:
        warnings.warn("C-O-A-L gains do not make G(s) SPR (Theorem 6.2): "
                      + "; ".join(result.failures()), SPRWarning, stacklevel=3)
    return result


def _check_df_gains(alpha, beta, h, l, m):
    owner = "lyapunov_P"
    alpha = validate_number(owner, "alpha", alpha, high=0, high_open=True,
                            allowed="alpha must be < 0 (stable poles)")
    beta = validate_number(owner, "beta", beta, high=0, high_open=True,
                           allowed="beta must be < 0 (stable poles)")
    h = validate_number(owner, "h", h, low=0, low_open=True, allowed="h must be > 0")
    l = validate_number(owner, "l", l, low=0, low_open=True, allowed="l must be > 0")
    m = validate_number(owner, "m", m, low=0, low_open=True, allowed="mass must be > 0 kg")
    return alpha, beta, h, l, m


def lyapunov_P(alpha: float, beta: float, h: float = 20.0, l: float = 0.1,
               m: float | None = None) -> np.ndarray:
    """Closed-form solution P of ``P A + Aᵀ P = −T``, §7.4.

    ``A = [[0, 1], [α/m, β/m]]`` (7.30), ``T = diag(h, l)`` (7.43):
    ``P = [[(β² h + α² l − α m h)/(2αβ), −m h/(2α)], [−m h/(2α), −m(α l − m h)/(2αβ)]]``.

    Returns
    -------
    ndarray, shape (2, 2)

    Examples
    --------
    α = −64 N/m, β = −16 N·s/m (poles −4±4i), h = 20, l = 0.1; scipy's solver agrees:

    >>> P = lyapunov_P(-64.0, -16.0)
    >>> P.round(4).tolist()
    [[3.95, 0.3125], [0.3125, 0.0453]]
    >>> bool(np.allclose(P, lyapunov_P_scipy(-64.0, -16.0)))
    True
    """
    m = Cart().m if m is None else m
    alpha, beta, h, l, m = _check_df_gains(alpha, beta, h, l, m)
    p11 = (beta * beta * h + alpha * alpha * l - alpha * m * h) / (2 * alpha * beta)
    p12 = -m * h / (2 * alpha)
    p22 = -m * (alpha * l - m * h) / (2 * alpha * beta)
    return np.array([[p11, p12], [p12, p22]])


def lyapunov_P_scipy(alpha: float, beta: float, h: float = 20.0, l: float = 0.1,
                     m: float | None = None) -> np.ndarray:
    """P from ``scipy.linalg.solve_continuous_lyapunov`` (the check of :func:`lyapunov_P`)."""
    m = Cart().m if m is None else m
    alpha, beta, h, l, m = _check_df_gains(alpha, beta, h, l, m)
    A = np.array([[0.0, 1.0], [alpha / m, beta / m]])
    return solve_continuous_lyapunov(A.T, -np.diag([h, l]))


def integral_gain(alpha: float, gamma: float = 1e9, h: float = 20.0,
                  friction: LuGre | DirectionalLuGre | None = None) -> float:
    """Integral gain of the new controller at rest, ``k_i = σ0² h/(γ α)`` (ERRATA E5).

    With α = −64 N/m (poles −4±4i, m = 2 kg), γ = 10⁹, h = 20: k_i = −3.125
    (negative like α: negative feedback in the convention K u = α e1 + …);
    the thesis's 6.3 appears only if m is dropped.

    Examples
    --------
    >>> integral_gain(-64.0)                     # N/(m·s)
    -3.125
    """
    friction = LuGre() if friction is None else friction
    alpha = validate_number("integral_gain", "alpha", alpha, high=0, high_open=True,
                            allowed="alpha must be < 0")
    gamma = validate_number("integral_gain", "gamma", gamma, low=0, low_open=True,
                            allowed="gamma must be > 0")
    return friction.sigma0 ** 2 * h / (gamma * alpha)


def min_observer_rate(v: float, friction: LuGre | None = None) -> float:
    """Smallest control rate [Hz] at which forward Euler on ẑ is stable at speed v [m/s].

    Euler on ``dẑ/dt = drive − p(v) ẑ`` multiplies the error by 1 − p δt per
    step: stable while p δt < 2, so f > p(v)/2 with p = |v|/g(v) (eq. 7.24).
    ẑ is integrated only below the cut-off (0.1 m/s), where p is largest:
    p(0.1) ≈ 5 000 1/s, hence f > 2 500 Hz (thesis §6.4.3: "at least 3000 Hz",
    found by experiment).

    Parameters
    ----------
    v : float
        Speed [m/s].
    friction : LuGre, optional
        The observer's model (§5.4 default).

    Examples
    --------
    >>> min_observer_rate(0.1)   # at the cut-off [Hz]
    2500.0
    """
    friction = LuGre() if friction is None else friction
    return float(lugre_p(friction, v)) / 2.0


def _mass(owner, m):
    """The model mass [kg]: ``m`` checked (> 0), or the cart's 2 kg for None."""
    if m is None:
        return Cart().m
    return validate_number(owner, "m", m, low=0, low_open=True, allowed="mass must be > 0 kg")


def _step(owner, step):
    step = validate_number(owner, "step", step, allowed="step in m")
    if step == 0:
        raise ValueError(f"{owner}: step must be non-zero (m)")
    return step


# -- where a PD stops (§6.3) ----------------------------------------------------------------------

def static_error_band(k1: float, step: float, friction: LuGre | None = None) -> dict[str, float]:
    """Where a PD can stop: |e| between F_C/k1 and F_S/k1 (as % of ``step``).

    A cart at rest with error e feels the spring force k1 |e|; it stays stuck
    while that is below the break-away force F_S, so |e| ≤ F_S/k1 is a bound.
    F_C/k1 is where a slow (well-damped) approach stops; an underdamped one
    overshoots it (see :func:`pd_stop_prediction`). Ideal sensing; the PD's
    damping term vanishes at rest.

    Parameters
    ----------
    k1 : float
        Position gain [N/m], > 0.
    step : float
        Step size [m], ≠ 0.
    friction : LuGre, optional
        Supplies F_C, F_S [N] (§5.4 default).

    Returns
    -------
    dict
        ``low``, ``high`` [m] and ``low_pct``, ``high_pct`` [% of |step|, at most 100].

    Examples
    --------
    >>> band = static_error_band(64.0, 0.1)      # poles −4±4i, a 10 cm step
    >>> round(band["low_pct"], 2), round(band["high_pct"], 2)
    (31.25, 33.59)
    """
    friction = LuGre() if friction is None else friction
    k1 = validate_number("static_error_band", "k1", k1, low=0, low_open=True,
                         allowed="k1 must be > 0 N/m")
    step = _step("static_error_band", step)
    low, high = friction.Fc / k1, friction.Fs / k1
    return {"low": low, "high": high, "low_pct": min(100.0, 100 * low / abs(step)),
            "high_pct": min(100.0, 100 * high / abs(step))}


def pd_stop_prediction(pole: complex, step: float, friction: LuGre | None = None,
                       m: float | None = None, beta: float | None = None) -> dict[str, float]:
    """Where a PD step stops, from Coulomb friction alone (ideal sensing).

    While sliding, the distance to go d obeys ``m d̈ + (k2 + σ2) ḋ + k1 d = F_C``
    — with k2 from eq. (6.2), k2 + σ2 = 2 m b1 — a damped oscillator about
    d* = F_C/k1 with the design poles; the cart stops (and sticks, as
    k1 d < F_S) at its first extremum,
    ``d* − (|step| − d*) exp(−π ζ/√(1 − ζ²))``, ζ = b1/√(b1² + b2²). If it
    overshoots the target with k1 |d| ≥ F_S it swings back about −d*, and so
    on. If k1 |step| < F_S the cart never breaks away (error = the step).
    Ignores the voltage limit and the Stribeck excess F_S − F_C.

    Parameters
    ----------
    pole : complex
        Design pole −b1 + b2 i [1/s] of eq. (6.2).
    step : float
        Step size [m], ≠ 0.
    friction : LuGre, optional
        Supplies F_C, F_S [N] (§5.4 default).
    m : float, optional
        Model mass [kg] (2 kg).
    beta : float, optional
        Unused: the prediction depends on k2 + σ2 = 2 m b1 only (kept for callers
        that pass the design's β).

    Returns
    -------
    dict
        ``error`` [m] (distance still to go, negative past the target) and
        ``percent`` [% of |step|] of the predicted stop.

    Examples
    --------
    >>> round(pd_stop_prediction(-4 + 4j, 0.1)["percent"], 2)    # fig. 6.1: "about 30 %"
    28.28
    >>> pd_stop_prediction(-4 + 4j, 0.01)["percent"]   # k1 · 1 cm < F_S: it never moves
    100.0
    """
    friction = LuGre() if friction is None else friction
    b1, b2 = check_pole(pole)
    k1, _ = pd_gains_from_poles(pole, m)
    step = abs(_step("pd_stop_prediction", step))
    d_star = friction.Fc / k1
    zeta = b1 / math.hypot(b1, b2)
    decay = 0.0 if zeta >= 1 else math.exp(-math.pi * zeta / math.sqrt(1 - zeta * zeta))
    d = step
    for _ in range(100):  # each half-swing shrinks |d| by the factor `decay`
        if k1 * abs(d) < friction.Fs:
            break
        centre = math.copysign(d_star, d)
        d = centre - (d - centre) * decay
    return {"error": d, "percent": 100.0 * d / step}


# -- G(s) of the C-O-A-L's SPR condition (§6.4.1) --------------------------------------------------

def nyquist(k1: float, k2: float, omega: ArrayLike | None = None, friction: LuGre | None = None,
            m: float | None = None) -> pd.DataFrame:
    """Re and Im of G(iω), G(s) = (σ1 s + σ0)/(m s² + k2 s + k1) of eq. (6.8), over ω.

    The curve of the SPR test (Theorem 6.2): G is SPR when it is stable and the
    curve stays in the right half-plane. :func:`spr_re_g` and :func:`spr_im_g`
    (denominator of ERRATA E9).

    Parameters
    ----------
    k1, k2 : float
        H(s) = k2 s + k1: [N/m], [N·s/m].
    omega : array_like, optional
        Angular frequencies [rad/s]; default 10⁻² … 10⁶, 2 000 points.
    friction : LuGre, optional
        Supplies σ0 [N/m], σ1 [N·s/m] (§5.4 default).
    m : float, optional
        Model mass [kg] (2 kg).

    Returns
    -------
    pandas.DataFrame
        Columns ``omega`` [rad/s], ``re``, ``im`` [-] (G is dimensionless: σ0 and
        k1 are both N/m).

    Examples
    --------
    >>> ny = nyquist(350.0, 450.0, omega=[10.0])
    >>> round(float(ny.re[0]), 4), round(float(ny.im[0]), 4)     # G(10i), as spr_im_g's
    (1.8387, -22.1609)
    """
    omega = np.logspace(-2, 6, 2000) if omega is None else np.asarray(omega, dtype=float)
    return pd.DataFrame({"omega": omega, "re": spr_re_g(omega, k1, k2, friction, m),
                         "im": spr_im_g(omega, k1, k2, friction, m)})


def g_poles(k1: float, k2: float, m: float | None = None) -> np.ndarray:
    """Poles of G(s) of eq. (6.8): roots of m s² + k2 s + k1 [1/s].

    Complex when k1 > k2²/(4m) (:func:`complex_pole_k1`).

    Parameters
    ----------
    k1, k2 : float
        [N/m], [N·s/m].
    m : float, optional
        Model mass [kg] (2 kg).

    Returns
    -------
    ndarray, shape (2,)
        The two roots [1/s], real or a complex pair.

    Examples
    --------
    >>> [round(float(p), 2) for p in sorted(g_poles(350.0, 450.0).real)]   # over-damped
    [-224.22, -0.78]
    """
    m = _mass("g_poles", m)
    k1 = validate_number("g_poles", "k1", k1, allowed="gain in N/m")
    k2 = validate_number("g_poles", "k2", k2, allowed="gain in N·s/m")
    return np.roots([m, k2, k1])


def complex_pole_k1(k2: float | np.ndarray, m: float | None = None) -> Any:
    """Smallest k1 [N/m] for complex poles of G: k2²/(4m) (thesis "≈ 20 000" at k2 ≈ 400).

    Examples
    --------
    >>> round(complex_pole_k1(404.04))        # at the SPR bound σ0 m/σ1 [N/m]
    20406
    """
    m = _mass("complex_pole_k1", m)
    return k2 * k2 / (4.0 * m)


def line_45_k1(k2: float | np.ndarray, m: float | None = None) -> Any:
    """k1 [N/m] that puts the poles of G on the 45° line: k2²/(2m) (thesis "≈ 40 000").

    Examples
    --------
    >>> round(line_45_k1(404.04))
    40812
    """
    m = _mass("line_45_k1", m)
    return k2 * k2 / (2.0 * m)


def spr_region(k1_values: ArrayLike, k2_values: ArrayLike, omega: ArrayLike | None = None,
               friction: LuGre | None = None, m: float | None = None) -> np.ndarray:
    """Numeric SPR test of Theorem 6.1 on a (k2, k1) grid.

    Parameters
    ----------
    k1_values, k2_values : array_like
        Gains [N/m], [N·s/m].
    omega : array_like, optional
        Angular frequencies of the test [rad/s]; default 10⁻³ … 10⁷, 400 points.
    friction : LuGre, optional
        Supplies σ0, σ1 (§5.4 default).
    m : float, optional
        Model mass [kg] (2 kg).

    Returns
    -------
    ndarray of bool, shape (len(k2_values), len(k1_values))
        True where k1, k2 > 0 and min over ω of Re G(iω) > 0.

    Examples
    --------
    >>> spr_region([350.0], [400.0, 450.0]).ravel().tolist()   # the bound is k2 = 404.04
    [False, True]
    """
    omega = np.logspace(-3, 7, 400) if omega is None else np.asarray(omega, dtype=float)
    k1 = np.asarray(k1_values, dtype=float)[None, :, None]
    k2 = np.asarray(k2_values, dtype=float)[:, None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        re = spr_re_g(omega[None, None, :], k1, k2, friction, m)
    return (re.min(axis=2) > 0) & (k1[..., 0] > 0) & (k2[..., 0] > 0)


# -- PID on the linear cart (§4.2) ---------------------------------------------------------------

def pid_routh_limit(kp: float, kd: float, m: float = 2.0, sigma2: float = 4.6) -> float:
    """Largest ki [N/(m·s)] for which PID on the friction-free linear cart is stable.

    With viscous friction only, ``m ẍ = −kp e − ki ∫e − kd ė − σ2 ẋ`` has the
    characteristic polynomial ``m s³ + (kd + σ2) s² + kp s + ki``; Routh–Hurwitz
    (all coefficients > 0 and ``(kd + σ2) kp > m ki``) gives ki < (kd + σ2) kp / m.
    A limit cycle below this bound is caused by the nonlinear friction, not by
    the linear loop.

    Parameters
    ----------
    kp, kd : float
        Proportional [N/m] (> 0) and derivative [N·s/m] (≥ 0) gains.
    m : float
        Mass [kg] (the cart's 2 kg).
    sigma2 : float
        Viscous coefficient [N·s/m] (§5.4: 4.6).

    Returns
    -------
    float
        The bound on ki [N/(m·s)].

    Examples
    --------
    >>> pid_routh_limit(64.0, 11.4)     # the PD of −4±4i with an integral: ki < 512
    512.0
    """
    kp = validate_number("pid_routh_limit", "kp", kp, low=0, low_open=True,
                         allowed="kp must be > 0 N/m")
    m = validate_number("pid_routh_limit", "m", m, low=0, low_open=True,
                        allowed="m must be > 0 kg")
    kd = validate_number("pid_routh_limit", "kd", kd, low=0, allowed="kd must be >= 0 N·s/m")
    sigma2 = validate_number("pid_routh_limit", "sigma2", sigma2, low=0,
                             allowed="sigma2 must be >= 0 N·s/m")
    return (kd + sigma2) * kp / m


# -- beyond the thesis (§8.2): optimal gains and the adaptive update's SPR condition ---------------

@dataclass(frozen=True)
class LQRGains:
    """Gains of :func:`lqr_gains`: ``f = −k1 e − k2 ė − ki ∫e`` [N] and the closed loop.

    Attributes
    ----------
    k1 : float
        Position gain [N/m].
    k2 : float
        Velocity gain [N·s/m].
    ki : float
        Integral gain [N/(m·s)] (0 without an integral state).
    poles : ndarray
        Closed-loop poles of the linear model [1/s].
    """

    k1: float
    k2: float
    ki: float
    poles: np.ndarray


def _weights(owner, Q, R):
    """Q as a symmetric positive semi-definite 2×2 or 3×3 array, R as a float > 0."""
    try:
        Q = np.array(Q, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}: Q = {Q!r} must be a 2×2 or 3×3 array of numbers "
                         "(states e [m], ė [m/s], and ∫e [m·s] for an integral)") from None
    if Q.ndim == 1:
        Q = np.diag(Q)
    if Q.shape not in ((2, 2), (3, 3)) or not np.all(np.isfinite(Q)):
        raise ValueError(f"{owner}: Q must be a finite 2×2 (e, ė) or 3×3 (e, ė, ∫e) matrix or "
                         f"the diagonal of one, got shape {Q.shape}")
    if not np.allclose(Q, Q.T, rtol=1e-12, atol=0.0):
        raise ValueError(f"{owner}: Q must be symmetric, got {Q.tolist()}")
    lowest = float(np.linalg.eigvalsh(Q).min())
    if lowest < -1e-12 * max(1.0, float(np.abs(Q).max())):
        raise ValueError(f"{owner}: Q must be positive semi-definite (its eigenvalues >= 0), "
                         f"its lowest eigenvalue is {lowest:.6g}")
    R = validate_number(owner, "R", R, low=0, low_open=True,
                        allowed="the force weight R must be > 0 1/N² (positive definite)")
    return Q, R


def lqr_gains(Q: ArrayLike, R: float = 1.0, m: float | None = None) -> LQRGains:
    """Continuous LQR gains for the compensated cart ``m ë = f`` (friction cancelled by F̂).

    Minimises ∫ (ξᵀ Q ξ + R f²) dt with ξ = (e, ė) or, for a 3×3 ``Q``, (e, ė, ∫e) (LQI:
    an integral state, Young & Willems 1972); f [N] is the force beyond the friction
    compensation and m ẍ_d. The gain is ``R⁻¹ Bᵀ P`` with P the stabilising solution of
    the algebraic Riccati equation (``scipy.linalg.solve_continuous_are``). With
    ``Q = diag(q, 0)`` the optimum is ``k1 = √(q/R)``, ``k2 = √(2 m k1)``: a damping ratio
    of 1/√2 whatever the weights (:func:`rule_weights`).

    Parameters
    ----------
    Q : array_like
        State weight, 2×2 or 3×3 (or its diagonal), symmetric positive semi-definite, in
        1/m², s²/m², 1/(m·s)².
    R : float
        Force weight [1/N²], > 0.
    m : float, optional
        Model mass [kg] (the cart's 2 kg).

    Raises
    ------
    ValueError
        Q not symmetric positive semi-definite, R ≤ 0, or weights under which no gain
        stabilises the loop (the position, or with an integral state the integral, must be
        weighted: (A, Q^½) detectable).

    Examples
    --------
    The benchmark's rule poles −10 ± 10i are the LQR optimum of Q = diag(400², 0), R = 1:

    >>> g = lqr_gains([400.0 ** 2, 0.0])
    >>> round(g.k1, 6), round(g.k2, 6), g.ki
    (400.0, 40.0, 0.0)
    >>> lqr_gains([[1.0, 2.0], [2.0, 1.0]])
    Traceback (most recent call last):
    ...
    ValueError: lqr_gains: Q must be positive semi-definite (its eigenvalues >= 0), its lowest ...
    """
    from scipy.linalg import solve_continuous_are

    owner = "lqr_gains"
    weights, R = _weights(owner, Q, R)
    m = _mass(owner, m)
    n = weights.shape[0]
    # state (e, ė[, ∫e]): ė' = f/m, (∫e)' = e
    A = np.zeros((n, n))
    A[0, 1] = 1.0
    if n == 3:
        A[2, 0] = 1.0
    B = np.zeros((n, 1))
    B[1, 0] = 1.0 / m
    try:
        P = solve_continuous_are(A, B, weights, np.array([[R]]))
    except (np.linalg.LinAlgError, ValueError):
        P = None
    gain = np.full(n, np.nan) if P is None else (B.T @ P / R).ravel()
    poles = np.linalg.eigvals(A - B @ np.nan_to_num(gain)[None, :])
    if not np.all(np.isfinite(gain)) or poles.real.max() >= -1e-9:
        which = "the position error Q[0, 0]" if n == 2 else "the integral of the error Q[2, 2]"
        raise ValueError(f"{owner}: no stabilising gain for Q = {weights.tolist()}, R = {R!r}: "
                         f"the weights must make every mode visible — weight {which} > 0")
    ki = float(gain[2]) if n == 3 else 0.0
    return LQRGains(float(gain[0]), float(gain[1]), ki, poles)


def bryson_weights(e_max: float, v_max: float, f_max: float,
                   i_max: float | None = None) -> tuple[np.ndarray, float]:
    """Bryson's rule (Bryson & Ho, *Applied Optimal Control*, 1975): Q, R from largest values.

    Q = diag(1/ξ_max²), R = 1/f_max².

    Each weight is the inverse square of the largest acceptable value: position error
    e_max [m], velocity error v_max [m/s], force f_max [N] (e.g. K u_max), and the
    integral of the error i_max [m·s] for an LQI (None: no integral state).

    Examples
    --------
    >>> Q, R = bryson_weights(1e-3, 1e-2, 16.0)
    >>> Q.diagonal().tolist(), R
    ([1000000.0, 10000.0], 0.00390625)
    """
    owner = "bryson_weights"
    values = [("e_max", e_max, "m"), ("v_max", v_max, "m/s"), ("f_max", f_max, "N")]
    if i_max is not None:
        values.append(("i_max", i_max, "m·s"))
    checked = {name: validate_number(owner, name, v, low=0, low_open=True,
                                     allowed=f"the largest acceptable value must be > 0 {unit}")
               for name, v, unit in values}
    diag = [1.0 / checked["e_max"] ** 2, 1.0 / checked["v_max"] ** 2]
    if i_max is not None:
        diag.append(1.0 / checked["i_max"] ** 2)
    return np.diag(diag), 1.0 / checked["f_max"] ** 2


def rule_weights(pole: complex, m: float | None = None,
                 integral: float = 0.0) -> tuple[np.ndarray, float]:
    """LQR weights whose optimum has the natural frequency |pole| (damping 1/√2): Q, R = 1.

    ``Q = diag((m |p|²)², 0[, integral])``, R = 1/N²: by :func:`lqr_gains` the optimum is
    ``k1 = m |p|²``, ``k2 = √(2 m k1)`` — for the 45° poles −b ± b i exactly eq. (6.2)'s
    gains without β, the benchmark's rule for the observer-based controllers. ``integral``
    [1/(m·s)²] > 0 adds the LQI's integral state.

    Examples
    --------
    >>> Q, R = rule_weights(-10 + 10j)
    >>> Q.tolist(), R
    ([[160000.0, 0.0], [0.0, 0.0]], 1.0)
    """
    b1, b2 = check_pole(pole)
    m = _mass("rule_weights", m)
    integral = validate_number("rule_weights", "integral", integral, low=0,
                               allowed="the integral weight must be >= 0 1/(m·s)²")
    k1 = m * (b1 * b1 + b2 * b2)
    diag = [k1 * k1, 0.0] + ([integral] if integral > 0 else [])
    return np.diag(diag), 1.0


def adaptation_lambda_limit(k2: float, m: float | None = None) -> float:
    """Largest λ [1/s] for which ``(s + λ)/(m s² + k2 s + k1)`` is strictly positive real: k2/m.

    The adaptive compensation (:class:`~frictionlib.controllers.AdaptiveLuGre`) updates its
    friction scale with the filtered error ``ė + λ e``; the transfer function from the
    friction error to that signal is the one above, and the gradient law is stable (the
    SPR error model of Narendra & Annaswamy, *Stable Adaptive Systems*, 1989, ch. 2) when
    it is SPR: ``Re G(iω) ∝ λ k1 + (k2 − λ m) ω² > 0`` for all ω, i.e. 0 < λ < k2/m (k1,
    k2 > 0).

    Examples
    --------
    >>> adaptation_lambda_limit(40.0)        # k2 = 2 m b1 at −10 ± 10i [1/s]
    20.0
    """
    k2 = validate_number("adaptation_lambda_limit", "k2", k2, low=0, low_open=True,
                         allowed="k2 must be > 0 N·s/m")
    return k2 / _mass("adaptation_lambda_limit", m)


def check_adaptation_lambda(lam: float, k1: float, k2: float, m: float | None = None) -> float:
    """λ [1/s] checked against :func:`adaptation_lambda_limit` (ValueError outside (0, k2/m)).

    Examples
    --------
    >>> check_adaptation_lambda(10.0, 400.0, 40.0)
    10.0
    >>> check_adaptation_lambda(25.0, 400.0, 40.0)
    Traceback (most recent call last):
    ...
    ValueError: adaptation.lam = 25.0 is not allowed: the update's error ė + λe needs 0 < λ < ...
    """
    validate_number("adaptation", "k1", k1, low=0, low_open=True, allowed="k1 must be > 0 N/m")
    limit = adaptation_lambda_limit(k2, m)
    return validate_number("adaptation", "lam", lam, low=0, high=limit, low_open=True,
                           high_open=True,
                           allowed=f"the update's error ė + λe needs 0 < λ < k2/m = {limit:g} "
                                   "1/s (SPR, Narendra & Annaswamy 1989)")
