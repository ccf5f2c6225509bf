"""The thesis's three controllers: PD baseline, C-O-A-L and the new dynamic feedback.

Also the PID regulator of §4.2 (:class:`PID`), whose integral action hunts.

Each is a small class with the interface of :func:`frictionlib.simulate`:
``reset(dt)`` and ``update(t, x_meas, v_est, ref) -> u`` [V]; the two
model-based ones expose ``z_hat`` [m], the observer state used for the
voltage of the current sample. Error convention ``e = x − x_d``; the
controller's friction model and cart are its own arguments, separate from the
plant's, so model mismatch is one keyword away. Left as ``None`` they are
bound to the simulation's ``friction`` and ``cart`` before the run.

Both observers run as in the thesis (§6.4.3, §7.4.3): ẑ integrated by forward
Euler at the control rate, and ẑ := g(v) sgn(v) while |v_est| exceeds the
cut-off (0.1 m/s). ``integrator="exact"`` instead advances ẑ by the exact
solution with v and e frozen over the sample (thesis §8.2, future work).

A controller instance is one scenario, its parameters and state Python
floats. Each built-in controller keeps its arithmetic in one function, its *law*
(:func:`pd_law`, :func:`coal_law`, …), which its ``update`` calls; its class
attribute ``kernel`` (a :class:`~frictionlib.kernelspec.ControllerKernel`) names the
law's parameters and state, so that the compiled engine of
:mod:`frictionlib.simulation.kernel` runs the same law, compiled from the same source
(:func:`frictionlib.simulate_batch` runs many scenarios side by side there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .design import (
    PD_MODEL_BETA,
    check_adaptation_lambda,
    check_pole,
    dynamic_feedback_gains,
    integral_gain,
    lqr_gains,
    lyapunov_P,
    pd_gains_from_poles,
    rule_weights,
    warn_if_not_spr,
)
from .kernelspec import ControllerKernel, shared
from .params import Cart, DirectionalLuGre, LuGre, validate_number
from .plant import MV_LEN, Plant, lugre_rates, model_vector
from .references import RefSample

__all__ = ["PD", "COAL", "DynamicFeedback", "PID", "observer_step", "VELOCITY_CUTOFF",
           "AntiWindupPID", "FeedforwardPD", "ADRC", "FEEDFORWARD_SHAPES",
           "FEEDFORWARD_DRIVES", "FEEDFORWARD_DEAD_BAND", "ADRC_OBSERVER_RATIO", "EmpsCascade",
           "observer_terms", "pd_law", "pid_law", "coal_law", "dynamic_feedback_law",
           "anti_windup_pid_law", "feedforward_force_law", "feedforward_pd_law", "adrc_law",
           "AdaptiveLuGre", "adaptive_law", "ADAPTATION_GAIN", "ADAPTATION_DEAD_ZONE",
           "ADAPTATION_BOUNDS", "LQI", "lqi_law"]

#: Velocity above which ẑ is set to its steady state g(v) sgn(v) [m/s] (§6.4.3).
VELOCITY_CUTOFF = 0.1


@shared
def observer_step(z_hat: float, drive: float, p: float, dt: float, exact: float) -> float:
    """Advance ``dẑ/dt = drive − p ẑ`` over one control period dt [s].

    Parameters
    ----------
    z_hat, drive, p : float
        Observer state [m], forcing [m/s] and rate p(v) ≥ 0 [1/s], frozen over dt.
    exact : bool
        False: forward Euler, ``ẑ + dt (drive − p ẑ)`` (the thesis; stable only
        for p dt < 2, ERRATA "consistent facts"). True: the exact solution,
        ``ẑ + (drive − p ẑ) (1 − e^{−p dt})/p``, stable for any p dt.

    Examples
    --------
    p·dt = 5 (1 kHz where p = 5000 1/s): Euler overshoots the steady state drive/p = 20 µm
    fivefold, the exact update approaches it (in µm):

    >>> round(observer_step(0.0, 0.1, 5000.0, 1e-3, exact=False) * 1e6, 3)
    100.0
    >>> round(observer_step(0.0, 0.1, 5000.0, 1e-3, exact=True) * 1e6, 3)
    19.865
    """
    rate = drive - p * z_hat
    if exact == 0.0:  # a bool in Python, a float in the kernel's parameter vector
        return z_hat + dt * rate
    x = p * dt
    phi = 1.0 - 0.5 * x if x < 1e-8 else -math.expm1(-x) / x
    return z_hat + dt * rate * phi


@shared
def observer_terms(cutoff: float, model: Sequence[float], z_next: float,
                   v: float) -> tuple[float, float, float]:
    """p(v) [1/s], σ2 [N·s/m] of the model vector ``model`` at v [m/s], and ẑ for this sample [m].

    ẑ is the observer state ``z_next``, or its steady state g(v) sgn(v) = v/p while |v|
    exceeds the cut-off [m/s] (§6.4.3).
    """
    p, s2 = lugre_rates(model, v)
    if abs(v) > cutoff:
        return p, s2, v / p
    return p, s2, z_next


@shared
def pd_law(k1: float, k2: float, inv_K: float, m_ff: float, t: float, x_meas: float, v_est: float,
           xd: float, vd: float, ad: float) -> tuple[float, float]:
    """u = (−k1 (x − x_d) − k2 (v − ẋ_d) + m_ff ẍ_d)/K [V] of eq. (6.1) (m_ff = 0: the thesis's
    PD); returns (u, NaN: no ẑ)."""
    f = -k1 * (x_meas - xd) - k2 * (v_est - vd)
    if m_ff != 0.0:  # skipped at 0, so that the thesis's PD keeps its arithmetic bit for bit
        f = f + m_ff * ad
    return f * inv_K, math.nan


@shared
def pid_law(kp: float, ki: float, kd: float, dt: float, inv_K: float, integral: float, t: float,
            x_meas: float, v_est: float, xd: float, vd: float,
            ad: float) -> tuple[float, float, float]:
    """K u = −kp e − ki ∫e dt − kd ė (rectangle sum); returns (u [V], NaN, the new ∫e dt [m·s])."""
    e = x_meas - xd
    integral = integral + e * dt
    return (-kp * e - ki * integral - kd * (v_est - vd)) * inv_K, math.nan, integral


@shared
def coal_law(cutoff: float, dt: float, exact: float, sigma0: float, sigma1: float, m: float,
             inv_K: float, k1: float, k2: float, k: float, model: Sequence[float], z_next: float,
             z_hat: float, t: float, x_meas: float, v_est: float, xd: float, vd: float,
             ad: float) -> tuple[float, float, float, float]:
    """Eqs. (6.4)–(6.6): returns (u [V], ẑ [m], ẑ of the next sample [m], ẑ [m])."""
    e = x_meas - xd
    e_dot = v_est - vd
    p, s2, z_hat = observer_terms(cutoff, model, z_next, v_est)
    drive = v_est - k * e
    z_dot = drive - p * z_hat
    F_hat = sigma0 * z_hat + sigma1 * z_dot + s2 * v_est
    z_next = observer_step(z_hat, drive, p, dt, exact)
    return (-k1 * e - k2 * e_dot + F_hat + m * ad) * inv_K, z_hat, z_next, z_hat


@shared
def dynamic_feedback_law(cutoff: float, dt: float, exact: float, sigma0: float, sigma1: float,
                         m: float, inv_K: float, alpha: float, beta: float, q_e1: float,
                         q_e2: float, q_sign: float, model: Sequence[float], z_next: float,
                         z_hat: float, t: float, x_meas: float, v_est: float, xd: float, vd: float,
                         ad: float) -> tuple[float, float, float, float]:
    """Eq. (7.49) with ERRATA E2, E3: returns (u [V], ẑ [m], ẑ of the next sample [m], ẑ [m]).

    q(e) = (−σ0 + σ1 p)(q_e1 e1 + q_e2 e2) enters the observer with ``q_sign``
    (−1 corrected, +1 as printed).
    """
    e1 = x_meas - xd
    e2 = v_est - vd
    p, s2, z_hat = observer_terms(cutoff, model, z_next, v_est)
    u_nom = (alpha * e1 + beta * e2 + sigma0 * z_hat
             + sigma1 * (v_est - p * z_hat) + s2 * v_est + m * ad)
    drive = v_est + q_sign * ((-sigma0 + sigma1 * p) * (q_e1 * e1 + q_e2 * e2))
    z_next = observer_step(z_hat, drive, p, dt, exact)
    return u_nom * inv_K, z_hat, z_next, z_hat


@shared
def anti_windup_pid_law(kp: float, ki: float, kd: float, dt: float, inv_K: float, f_limit: float,
                        m_ff: float, integral: float, t: float, x_meas: float, v_est: float,
                        xd: float, vd: float, ad: float) -> tuple[float, float, float]:
    """PID with conditional integration: returns (u [V], NaN, the new ∫e dt [m·s]).

    The increment of ∫e dt is skipped where the force it would command lies beyond
    ``f_limit`` = |K| u_max [N] and it would push further that way. ``m_ff`` [kg]: the
    reference feed-forward m_ff ẍ_d [N] is part of that force (0: none).
    """
    e = x_meas - xd
    f_pd = -kp * e - kd * (v_est - vd)
    if m_ff != 0.0:  # skipped at 0: the plain PID's arithmetic bit for bit
        f_pd = f_pd + m_ff * ad
    i_next = integral + e * dt
    f_next = f_pd - ki * i_next
    if (f_next > f_limit and e < 0.0) or (f_next < -f_limit and e > 0.0):
        return (f_pd - ki * integral) * inv_K, math.nan, integral
    return f_next * inv_K, math.nan, i_next


@shared
def feedforward_force_law(w: float, dead_band: float, stribeck: float, pos: Sequence[float],
                          neg: Sequence[float]) -> float:
    """s(w) F_ss(w) [N] for a driving velocity w [m/s]: 0 inside the dead band [m/s].

    ``pos``, ``neg``: (F_C, F_S − F_C, 1/v_s, δ == 2, δ, σ2) of each direction
    (``_static_branch``); ``stribeck`` false: F_C alone, else eq. (4.3).
    """
    if w > dead_band:
        c = pos
        s = 1.0
    elif w < -dead_band:
        c = neg
        s = -1.0
    else:
        return 0.0
    if stribeck == 0.0:
        return s * c[0]
    r = w * c[2]
    shape = r * r if c[3] != 0.0 else abs(r) ** c[4]
    return s * (c[0] + c[1] * math.exp(-shape))


@shared
def feedforward_pd_law(k1: float, k2: float, inv_K: float, m: float, dead_band: float,
                       estimated: float, stribeck: float, pos: Sequence[float],
                       neg: Sequence[float], t: float, x_meas: float, v_est: float, xd: float,
                       vd: float, ad: float) -> tuple[float, float]:
    """PD plus static friction feed-forward, σ2 ẋ_d and m ẍ_d: returns (u [V], NaN)."""
    f = -k1 * (x_meas - xd) - k2 * (v_est - vd)
    w = v_est if estimated != 0.0 else vd
    f = f + feedforward_force_law(w, dead_band, stribeck, pos, neg)
    s2 = pos[5] if vd >= 0.0 else neg[5]
    return (f + s2 * vd + m * ad) * inv_K, math.nan


@shared
def adrc_law(dt: float, half_dt2: float, b0: float, inv_b0: float, kp: float, kd: float,
             u_max: float, L1: float, L2: float, L3: float, x_pred: float, v_pred: float,
             f_hat: float, started: float, t: float, x_meas: float, v_est: float, xd: float,
             vd: float, ad: float) -> tuple[float, float, float, float, float, float]:
    """The current discrete ESO and the PD on its estimates (:class:`ADRC`).

    Returns (u [V], NaN, x̄ [m], v̄ [m/s] of the next sample, f̂ [m/s²], started).
    """
    if started == 0.0:
        x_pred = x_meas
        v_pred = 0.0
        f_hat = 0.0
        started = 1.0
    innov = x_meas - x_pred
    x1 = x_pred + L1 * innov
    x2 = v_pred + L2 * innov
    x3 = f_hat + L3 * innov
    u = (kp * (xd - x1) + kd * (vd - x2) + ad - x3) * inv_b0
    u_a = u if u < u_max else u_max
    u_a = u_a if u_a > -u_max else -u_max
    acc = x3 + b0 * u_a
    return u, math.nan, x1 + dt * x2 + half_dt2 * acc, x2 + dt * acc, x3, started


class _Controller:
    """Shared plumbing: model binding, the controller's own model, repr."""

    #: Names of the numeric parameters (gains), shown by ``repr`` first.
    _numeric: tuple[str, ...] = ()
    #: Names of the discrete settings (integrator, observer sign, …), shown by ``repr`` after.
    _settings: tuple[str, ...] = ()

    friction = None
    cart = None

    def bind_model(self, friction: LuGre | DirectionalLuGre | None, cart: Cart | None) -> None:
        """Use the simulation's friction model and cart where none was given."""
        if self.friction is None:
            self.friction = friction
        if self.cart is None:
            self.cart = cart

    def _model(self):
        """(Plant of the controller's model, the evaluator of p(v) and σ2; m [kg]; K [N/V])."""
        friction = self.friction or LuGre()
        cart = self.cart or Cart()
        return Plant(friction, cart), cart.m, cart.K

    #: Optional parameters, shown by ``repr`` only where they differ from 0.
    _optional: tuple[str, ...] = ()

    def __repr__(self):
        names = self._numeric + self._settings
        names += tuple(n for n in self._optional if getattr(self, n, 0.0))
        args = ", ".join(f"{n}={getattr(self, n)!r}" for n in names)
        return f"{type(self).__name__}({args})"


def _feedforward_mass(owner, value):
    """The mass m_ff [kg] of a reference feed-forward m_ff ẍ_d, checked (>= 0)."""
    return validate_number(owner, "feedforward_mass", value, low=0,
                           allowed="the feed-forward mass must be >= 0 kg (0: none)")


class PD(_Controller):
    """PD baseline of §6.3: ``K u = −k1 e − k2 ė`` with e = x − x_d.

    Parameters
    ----------
    k1 : float
        Proportional gain [N/m].
    k2 : float
        Derivative gain [N·s/m].
    cart : Cart, optional
        Supplies K [N/V] (default: the simulation's cart).
    feedforward_mass : float
        m_ff [kg], >= 0: adds the reference feed-forward m_ff ẍ_d [N] (0, the default: the
        thesis's PD; the compensator benchmark gives every controller the same m ẍ_d).

    Examples
    --------
    10 cm short of the target and at rest: u = k1 · 0.1 m / K [V].

    >>> from frictionlib import RefSample
    >>> pd = PD(64.0, 11.4)
    >>> pd.reset(1 / 250)
    >>> round(pd.update(0.0, 0.0, 0.0, RefSample(x=0.1, v=0.0, a=0.0)), 3)
    9.595
    """

    _numeric = ("k1", "k2")
    _optional = ("feedforward_mass",)
    kernel = ControllerKernel("pd", pd_law, params=("k1", "k2", "_inv_K", "feedforward_mass"))

    def __init__(self, k1: float, k2: float, cart: Cart | None = None,
                 feedforward_mass: float = 0.0) -> None:
        self.k1 = validate_number("PD", "k1", k1, allowed="gain in N/m")
        self.k2 = validate_number("PD", "k2", k2, allowed="gain in N·s/m")
        self.feedforward_mass = _feedforward_mass("PD", feedforward_mass)
        self.cart = cart

    @classmethod
    def from_poles(cls, pole: complex, m: float | None = None, beta: float = PD_MODEL_BETA,
                   cart: Cart | None = None, feedforward_mass: float = 0.0) -> PD:
        """Gains by eq. (6.2) for the closed-loop poles −b1 ± b2 i of the linear model.

        −4±4i → k1 = 64 N/m, k2 = 11.4 N·s/m; −13±13i → 676, 47.4.

        Examples
        --------
        >>> PD.from_poles(-4+4j).k1
        64.0
        >>> round(PD.from_poles(-13+13j).k2, 2)
        47.4
        """
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        k1, k2 = pd_gains_from_poles(pole, m, beta)
        return cls(k1, k2, cart=cart, feedforward_mass=feedforward_mass)

    def reset(self, dt: float) -> None:
        """Store 1/K; a PD has no state."""
        _, _, K = self._model()
        self._inv_K = 1.0 / K

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """u = (−k1 (x − x_d) − k2 (v − ẋ_d) + m_ff ẍ_d)/K [V] (:func:`pd_law`)."""
        return pd_law(self.k1, self.k2, self._inv_K, self.feedforward_mass, t, x_meas, v_est,
                      ref.x, ref.v, ref.a)[0]


#: The parameters that C-O-A-L's and the dynamic feedback's laws start with (after reset):
#: cut-off [m/s], δt [s], exact integrator, σ0 [N/m], σ1 [N·s/m], model m [kg], 1/K [V/N].
_OBSERVER_PARAMS = ("cutoff", "_dt", "_exact", "_sigma0", "_sigma1", "_m", "_inv_K")


class _ObserverController(_Controller):
    """Common observer machinery of C-O-A-L and the dynamic feedback controller."""

    def _setup_observer(self, dt):
        self._dt = dt
        self._exact = self.integrator == "exact"
        self._plant_model, self._m, K = self._model()
        self._inv_K = 1.0 / K
        self._sigma0 = self._plant_model.c["sigma0"]
        self._sigma1 = self._plant_model.c["sigma1"]
        self._model_vector = tuple(model_vector(self._plant_model))
        self._z_next = 0.0
        self.z_hat = 0.0

    def _model_terms(self, v):
        """p(v) [1/s], σ2 [N·s/m] of the model at v, and ẑ for this sample [m]
        (:func:`observer_terms`)."""
        return observer_terms(self.cutoff, self._model_vector, self._z_next, v)

    def _check_common(self):
        if self.integrator not in ("euler", "exact"):
            raise ValueError(f"{type(self).__name__}.integrator = {self.integrator!r}: must be "
                             "'euler' (thesis) or 'exact' (§8.2)")
        self.cutoff = validate_number(type(self).__name__, "cutoff", self.cutoff, low=0,
                                      low_open=True, allowed="cut-off velocity must be > 0 m/s")


class COAL(_ObserverController):
    """The C-O-A-L controller of §6.4, eqs. (6.4)–(6.6) with H(s) = k2 s + k1.

    Observer (6.4): ``dẑ/dt = v − p(v) ẑ − k e``; estimate (6.5):
    ``F̂ = σ0 ẑ + σ1 dẑ/dt + σ2 v``; control (6.6), (7.50):
    ``K u = −k1 e − k2 ė + F̂ + m ẍ_d``. v is the velocity estimate.

    Parameters
    ----------
    k1 : float
        Proportional gain [N/m] (350, §6.5).
    k2 : float
        Derivative gain [N·s/m] (450); G(s) of (6.8) is SPR only for
        k2 > σ0 m/σ1 = 404.04 — other values warn (SPRWarning), as the thesis
        explores them on purpose.
    k : float
        Observer gain [1/s], > 0 (0.001, §6.4.2).
    friction : LuGre or DirectionalLuGre, optional
        The controller's model (default: the simulation's).
    cart : Cart, optional
        Model mass and K (default: the simulation's).
    cutoff : float
        |v| [m/s] above which ẑ := g(v) sgn(v) (0.1).
    integrator : {"euler", "exact"}
        How ẑ is advanced between samples.

    Examples
    --------
    >>> coal = COAL()                       # the thesis's gains, §6.5
    >>> coal.k1, coal.k2, coal.k
    (350.0, 450.0, 0.001)
    """

    _numeric = ("k1", "k2", "k")
    _settings = ("cutoff", "integrator")
    kernel = ControllerKernel(
        "coal", coal_law, params=(*_OBSERVER_PARAMS, "k1", "k2", "k", "_model_vector"),
        state=("_z_next", "z_hat"), vectors={"_model_vector": MV_LEN})

    def __init__(self, k1: float = 350.0, k2: float = 450.0, k: float = 1e-3,
                 friction: LuGre | DirectionalLuGre | None = None, cart: Cart | None = None,
                 cutoff: float = VELOCITY_CUTOFF, integrator: str = "euler") -> None:
        self.k1 = validate_number("COAL", "k1", k1, allowed="gain in N/m")
        self.k2 = validate_number("COAL", "k2", k2, allowed="gain in N·s/m")
        self.k = validate_number("COAL", "k", k, low=0, low_open=True,
                                 allowed="observer gain k must be > 0 1/s")
        self.friction, self.cart = friction, cart
        self.cutoff, self.integrator = cutoff, integrator
        self._check_common()
        check_model = friction or LuGre()
        warn_if_not_spr(self.k1, self.k2, check_model.for_direction(1),
                        (cart or Cart()).m)

    def reset(self, dt: float) -> None:
        """Zero the observer and precompute the model's constants."""
        self._setup_observer(dt)

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """Voltage of eq. (6.6) [V] (:func:`coal_law`); advances ẑ for the next sample."""
        u, self.z_hat, self._z_next, _ = coal_law(
            self.cutoff, self._dt, self._exact, self._sigma0, self._sigma1, self._m,
            self._inv_K, self.k1, self.k2, self.k, self._model_vector, self._z_next, self.z_hat,
            t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u


class DynamicFeedback(_ObserverController):
    """The new dynamic-feedback controller of ch. 7, eq. (7.49) with ERRATA E2, E3.

    Control (7.49) with m ẍ_d (E3):
    ``K u = α e1 + β e2 + σ0 ẑ + σ1 (x2 − p ẑ) + σ2 x2 + m ẍ_d``;
    observer with the sign of (7.51)–(7.52) (E2), which follows from (7.36):
    ``dẑ/dt = x2 − p ẑ − q(e)``,
    ``q(e) = (−σ0 + σ1 p)(h e1 β + e2 α l − e2 m h)/(γ α β)``.
    ``observer_sign="printed"`` uses ``+ q(e)`` as printed in (7.44)/(7.49),
    kept so that a notebook can show what it does. x2 is the velocity estimate.

    Parameters
    ----------
    alpha, beta : float
        Linear feedback gains [N/m], [N·s/m], both < 0 (eqs. 7.47–7.48).
    gamma : float
        Observer weight γ > 0 (σ0·10⁴ = 10⁹ in the thesis).
    h, l : float
        Weights of T = diag(h, l) > 0 (20 and 0.1).
    friction, cart, cutoff, integrator
        As for :class:`COAL`.
    observer_sign : {"corrected", "printed"}
    """

    _numeric = ("alpha", "beta", "gamma", "h", "l")
    _settings = ("cutoff", "integrator", "observer_sign")
    kernel = ControllerKernel(
        "dynamic_feedback", dynamic_feedback_law,
        params=(*_OBSERVER_PARAMS, "alpha", "beta", "_q_e1", "_q_e2", "_q_sign",
                "_model_vector"),
        state=("_z_next", "z_hat"), vectors={"_model_vector": MV_LEN})

    def __init__(self, alpha: float, beta: float, gamma: float = 1e9, h: float = 20.0,
                 l: float = 0.1, friction: LuGre | DirectionalLuGre | None = None,
                 cart: Cart | None = None, cutoff: float = VELOCITY_CUTOFF,
                 integrator: str = "euler", observer_sign: str = "corrected") -> None:
        owner = "DynamicFeedback"
        self.alpha = validate_number(owner, "alpha", alpha, high=0, high_open=True,
                                     allowed="alpha must be < 0 N/m (stable poles)")
        self.beta = validate_number(owner, "beta", beta, high=0, high_open=True,
                                    allowed="beta must be < 0 N·s/m (stable poles)")
        self.gamma = validate_number(owner, "gamma", gamma, low=0, low_open=True,
                                     allowed="gamma must be > 0")
        self.h = validate_number(owner, "h", h, low=0, low_open=True, allowed="h must be > 0")
        self.l = validate_number(owner, "l", l, low=0, low_open=True, allowed="l must be > 0")
        if observer_sign not in ("corrected", "printed"):
            raise ValueError(f"DynamicFeedback.observer_sign = {observer_sign!r}: must be "
                             "'corrected' (ERRATA E2) or 'printed' (eq. 7.44 as printed)")
        self.friction, self.cart = friction, cart
        self.cutoff, self.integrator, self.observer_sign = cutoff, integrator, observer_sign
        self._check_common()

    @classmethod
    def from_poles(cls, pole: complex, m: float | None = None, **kwargs: Any) -> DynamicFeedback:
        """α, β of eqs. (7.47)–(7.48) for the poles −b1 ± b2 i (mass of ``cart`` or 2 kg).

        Examples
        --------
        >>> df = DynamicFeedback.from_poles(-4+4j)
        >>> df.alpha, df.beta, df.gamma
        (-64.0, -16.0, 1000000000.0)
        """
        cart = kwargs.get("cart")
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        alpha, beta = dynamic_feedback_gains(pole, m)
        return cls(alpha, beta, **kwargs)

    @property
    def integral_gain(self) -> float:
        """k_i = σ0² h/(γ α) of §7.4.2 (ERRATA E5) [N/m/s].

        Examples
        --------
        >>> DynamicFeedback.from_poles(-4+4j).integral_gain     # not the printed 6.3
        -3.125
        """
        return integral_gain(self.alpha, self.gamma, self.h, self.friction or LuGre())

    def lyapunov_matrix(self) -> np.ndarray:
        """P of §7.4 for this controller's α, β, h, l and model mass."""
        m = (self.cart or Cart()).m
        return lyapunov_P(self.alpha, self.beta, self.h, self.l, m)

    def reset(self, dt: float) -> None:
        """Zero the observer and precompute the model's constants."""
        self._setup_observer(dt)
        m = self._m
        # q(e) = (−σ0 + σ1 p)(c1 e1 + c2 e2): the e-coefficients are constant.
        self._q_e1 = self.h * self.beta / (self.gamma * self.alpha * self.beta)
        self._q_e2 = (self.alpha * self.l - m * self.h) / (self.gamma * self.alpha * self.beta)
        self._q_sign = -1.0 if self.observer_sign == "corrected" else 1.0

    def q(self, e1: float, e2: float, p: float) -> float:
        """q(e) of eq. (7.51) [m/s] for errors e1 [m], e2 [m/s] at rate p [1/s]."""
        return (-self._sigma0 + self._sigma1 * p) * (self._q_e1 * e1 + self._q_e2 * e2)

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """Voltage of eq. (7.49) [V] (:func:`dynamic_feedback_law`); advances ẑ."""
        u, self.z_hat, self._z_next, _ = dynamic_feedback_law(
            self.cutoff, self._dt, self._exact, self._sigma0, self._sigma1, self._m,
            self._inv_K, self.alpha, self.beta, self._q_e1, self._q_e2, self._q_sign,
            self._model_vector, self._z_next, self.z_hat, t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u


class PID:
    """PID regulator ``K u = −kp e − ki ∫e dt − kd ė`` with e = x − x_d (§4.2, ch. 2).

    Not one of the thesis's three controllers: the regulator of §4.2 whose
    integral action hunts against static friction. The integral is the
    rectangle sum of e over the control periods; ė uses the velocity estimate
    minus ẋ_d. Interface of :func:`frictionlib.simulate`.

    Parameters
    ----------
    kp : float
        Proportional gain [N/m].
    ki : float
        Integral gain [N/(m·s)].
    kd : float
        Derivative gain [N·s/m].
    cart : Cart, optional
        Supplies K [N/V] (default: the simulation's cart).

    Examples
    --------
    >>> from frictionlib import RefSample
    >>> pid = PID(kp=64.0, ki=400.0, kd=11.4)
    >>> pid.bind_model(None, Cart())
    >>> pid.reset(0.002)
    >>> round(pid.update(0.0, 0.0, 0.0, RefSample(0.01, 0.0, 0.0)), 4)  # 1 cm short: +0.97 V
    0.9715
    >>> round(pid.integral, 9)  # e·dt [m·s]
    -2e-05
    """

    kernel = ControllerKernel("pid", pid_law, params=("kp", "ki", "kd", "_dt", "_inv_K"),
                              state=("integral",))

    def __init__(self, kp: float, ki: float, kd: float, cart: Cart | None = None) -> None:
        self.kp = validate_number("PID", "kp", kp, allowed="gain in N/m")
        self.ki = validate_number("PID", "ki", ki, allowed="gain in N/(m·s)")
        self.kd = validate_number("PID", "kd", kd, allowed="gain in N·s/m")
        self.cart = cart

    @classmethod
    def from_poles(cls, pole: complex, ki: float, m: float | None = None,
                   beta: float = PD_MODEL_BETA, cart: Cart | None = None) -> PID:
        """kp, kd of the PD of eq. (6.2) for the poles −b1 ± b2 i, plus the integral gain ki.

        Examples
        --------
        >>> PID.from_poles(-4 + 4j, ki=400.0)   # the regulator of notebook 02
        PID(kp=64.0, ki=400.0, kd=11.4)
        """
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        kp, kd = pd_gains_from_poles(pole, m, beta)
        return cls(kp, ki, kd, cart=cart)

    def bind_model(self, friction: LuGre | DirectionalLuGre | None, cart: Cart | None) -> None:
        """Use the simulation's cart for K if none was given."""
        if self.cart is None:
            self.cart = cart

    def reset(self, dt: float) -> None:
        """Zero the integral; store dt [s] and 1/K."""
        self._dt = dt
        self._inv_K = 1.0 / (self.cart or Cart()).K
        self.integral = 0.0

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """u [V] from the error, its integral and its derivative (:func:`pid_law`)."""
        u, _, self.integral = pid_law(self.kp, self.ki, self.kd, self._dt, self._inv_K,
                                      self.integral, t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u

    def __repr__(self) -> str:
        return f"PID(kp={self.kp!r}, ki={self.ki!r}, kd={self.kd!r})"


# -- Beyond the thesis: what an engineer would use instead (issue 14, notebook 09) ------------

def _check_pid_poles(pole, integral_ratio, m, beta):
    """(b1, b2, c, m): the PID's design poles −b1 ± b2 i and −c, c = ``integral_ratio``·b1."""
    b1, b2 = check_pole(pole)
    integral_ratio = validate_number("AntiWindupPID", "integral_ratio", integral_ratio, low=0,
                                     low_open=True, allowed="the integral pole −c = "
                                     "−integral_ratio·b1 needs integral_ratio > 0")
    m = Cart().m if m is None else validate_number("AntiWindupPID", "m", m, low=0,
                                                   low_open=True, allowed="mass must be > 0 kg")
    validate_number("AntiWindupPID", "beta", beta, low=0, allowed="viscous coefficient of the "
                    "design model must be >= 0 N·s/m")
    return b1, b2, integral_ratio * b1, m


class AntiWindupPID(_Controller):
    """PID with conditional-integration anti-windup: ``K u = −kp e − ki ∫e dt − kd (v̂ − ẋ_d)``.

    Not in the thesis: the regulator an engineer would try first (§2, §4.2 warn
    that its integral action hunts against static friction). e = x − x_d.

    *Derivative on the velocity estimate.* The D term acts on v̂ (the
    apparatus's velocity estimate) minus the reference's analytic ẋ_d, never on
    a finite difference of e: a step of x_d gives no derivative kick, and the
    D term sees the same filtered velocity as every other controller.

    *Anti-windup by conditional integration (clamping).* The integral
    ``I ← I + e δt`` (rectangle rule) is skipped in a sample where the force
    it would command lies beyond the voltage limit ``|K| u_max`` *and* the
    increment would push further that way. Chosen over back-calculation
    because it adds no tracking time constant to tune (the benchmark's fairness
    rule fixes every gain from the poles) and it freezes the integral exactly
    while the 10 cm steps saturate the ±24 V amplifier. It does not stop the
    integral from winding up while the cart is *stuck* below the break-away
    force: that is the hunting mechanism of §4.2 and no anti-windup removes it.

    Parameters
    ----------
    kp : float
        Proportional gain [N/m], > 0.
    ki : float
        Integral gain [N/(m·s)], >= 0.
    kd : float
        Derivative gain [N·s/m] (may be negative when the design model's
        viscous β supplies the damping, as for PD at −2 ± 4i).
    cart : Cart, optional
        Supplies K [N/V] and the limit u_max [V] (default: the simulation's cart).
    feedforward_mass : float
        m_ff [kg], >= 0: adds the reference feed-forward m_ff ẍ_d [N], counted in the force
        that the anti-windup compares with the limit (0, the default: none).

    Examples
    --------
    >>> from frictionlib import RefSample
    >>> pid = AntiWindupPID.from_poles(-10 + 10j)   # poles −10 ± 10i and −10
    >>> pid
    AntiWindupPID(kp=800.0, ki=4000.0, kd=55.4)
    >>> pid.bind_model(None, Cart())
    >>> pid.reset(0.001)
    >>> round(pid.update(0.0, 0.0, 0.0, RefSample(0.1, 0.0, 0.0)), 3)  # 10 cm short: saturated
    119.94
    >>> pid.integral  # the increment would push further into saturation: not integrated
    0.0
    """

    _numeric = ("kp", "ki", "kd")
    _optional = ("feedforward_mass",)
    kernel = ControllerKernel("pid_aw", anti_windup_pid_law,
                              params=("kp", "ki", "kd", "_dt", "_inv_K", "_f_limit",
                                      "feedforward_mass"),
                              state=("integral",))

    def __init__(self, kp: float, ki: float, kd: float, cart: Cart | None = None,
                 feedforward_mass: float = 0.0) -> None:
        self.kp = validate_number("AntiWindupPID", "kp", kp, low=0, low_open=True,
                                  allowed="proportional gain must be > 0 N/m")
        self.ki = validate_number("AntiWindupPID", "ki", ki, low=0,
                                  allowed="integral gain must be >= 0 N/(m·s)")
        self.kd = validate_number("AntiWindupPID", "kd", kd, allowed="gain in N·s/m")
        self.feedforward_mass = _feedforward_mass("AntiWindupPID", feedforward_mass)
        self.cart = cart

    @staticmethod
    def gains_from_poles(pole: complex, integral_ratio: float = 1.0, m: float | None = None,
                         beta: float = PD_MODEL_BETA) -> tuple[float, float, float]:
        """kp, ki, kd placing the roots of ``m s³ + (β + kd) s² + kp s + ki`` at −b1 ± b2 i, −c.

        The linear model is that of the PD design, eq. (6.2): ``m s² + β s``.
        Matching ``m (s² + 2 b1 s + ω²)(s + c)`` with ``ω² = b1² + b2²`` gives
        ``kp = m (ω² + 2 b1 c)`` [N/m], ``ki = m ω² c`` [N/(m·s)],
        ``kd = m (2 b1 + c) − β`` [N·s/m].

        The rule for the integral pole: ``c = integral_ratio · b1`` with
        ``integral_ratio = 1`` by default — the third pole decays at the pair's
        rate b1, so the integral mode adds no tail slower than the PD's own
        envelope e^{−b1 t} (a slower integral pole would leave the friction
        offset for longer; a faster one raises kp and kd beyond the PD's).

        Examples
        --------
        >>> AntiWindupPID.gains_from_poles(-4 + 4j)
        (128.0, 256.0, 19.4)
        """
        b1, b2, c, m = _check_pid_poles(pole, integral_ratio, m, beta)
        w2 = b1 * b1 + b2 * b2
        return m * (w2 + 2.0 * b1 * c), m * w2 * c, m * (2.0 * b1 + c) - beta

    @classmethod
    def from_poles(cls, pole: complex, integral_ratio: float = 1.0, m: float | None = None,
                   beta: float = PD_MODEL_BETA, cart: Cart | None = None,
                   feedforward_mass: float = 0.0) -> AntiWindupPID:
        """The PID whose linear closed loop has poles −b1 ± b2 i and −integral_ratio·b1.

        See :meth:`gains_from_poles`; ``m`` defaults to the mass of ``cart`` (2 kg).

        Examples
        --------
        >>> AntiWindupPID.from_poles(-10 + 10j, integral_ratio=0.5)
        AntiWindupPID(kp=600.0, ki=2000.0, kd=45.4)
        """
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        return cls(*cls.gains_from_poles(pole, integral_ratio, m, beta), cart=cart,
                   feedforward_mass=feedforward_mass)

    def reset(self, dt: float) -> None:
        """Zero the integral; store dt [s], 1/K and the force limit |K| u_max [N]."""
        cart = self.cart or Cart()
        self._dt = dt
        self._inv_K = 1.0 / cart.K
        self._f_limit = abs(cart.K) * cart.u_max
        self.integral = 0.0

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """u [V]; integrates e unless that would push further into saturation
        (:func:`anti_windup_pid_law`)."""
        u, _, self.integral = anti_windup_pid_law(
            self.kp, self.ki, self.kd, self._dt, self._inv_K, self._f_limit,
            self.feedforward_mass, self.integral, t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u


#: Feed-forward shapes of :class:`FeedforwardPD`: eq. (4.3) without or with the Stribeck drop.
FEEDFORWARD_SHAPES = ("coulomb", "stribeck")
#: What drives the feed-forward of :class:`FeedforwardPD`.
FEEDFORWARD_DRIVES = ("desired", "estimated")
#: Dead band of the velocity-estimate-driven feed-forward by the benchmark's rule [m/s]: one
#: encoder count (45.4 µm) per 25 ms, i.e. a fifth of the raw velocity quantum of the thesis's
#: 5 ms estimator window — below it v̂ is mostly quantisation, not motion.
FEEDFORWARD_DEAD_BAND = 2e-3


def _static_branch(model):
    """Per direction: (F_C, F_S − F_C, 1/v_s, δ == 2, δ, σ2) of a LuGre model (eq. 4.3)."""
    return (model.Fc, model.Fs - model.Fc, 1.0 / model.vs, float(model.delta == 2.0),
            model.delta, model.sigma2)


class FeedforwardPD(_Controller):
    """PD plus static friction feed-forward (not in the thesis; what industry often uses).

    ``K u = −k1 e − k2 ė + s(w) F_ss(w) + σ2 ẋ_d + m ẍ_d`` with e = x − x_d, where the
    static level is, by ``shape``,

    - ``"coulomb"``: ``F_ss = F_C``;
    - ``"stribeck"``: ``F_ss = F_C + (F_S − F_C) e^{−|w/v_s|^δ}`` (eq. 4.3, ERRATA E1 form),

    evaluated for the direction of w (a :class:`DirectionalLuGre` model gives
    each direction its own levels), and ``s(w)`` the sign of w with a dead
    band: +1 for w > dead_band, −1 for w < −dead_band, 0 in between. The
    viscous part σ2 ẋ_d and the inertia m ẍ_d are feed-forward from the
    reference, so the closed-loop poles stay those of the PD, eq. (6.2).

    The driving signal w, by ``drive`` — the trade-off:

    - ``"desired"`` (w = ẋ_d): noise-free and on time (it switches exactly at
      the reference's reversal), so it never chatters; but it is blind to the
      cart's actual motion — zero while the reference rests (a regulation step
      gets plain PD) and of the wrong size or sign when the cart lags or is
      pushed away.
    - ``"estimated"`` (w = v̂): compensates the friction that acts, also while
      a regulator moves; but near zero velocity v̂ is the quantised, filtered
      and delayed encoder difference, so the sign flips on noise (voltage
      chatter, over-compensation in the direction of the last motion). The
      dead band removes that chatter at the price of no compensation at rest
      and at the slowest speeds — break-away is left to the PD.

    Parameters
    ----------
    k1, k2 : float
        PD gains [N/m], [N·s/m] (eq. 6.2).
    shape : {"coulomb", "stribeck"}
    drive : {"desired", "estimated"}
    dead_band : float
        [m/s], >= 0 (0 by default; :meth:`from_poles` sets
        :data:`FEEDFORWARD_DEAD_BAND` for ``drive="estimated"``).
    friction : LuGre or DirectionalLuGre, optional
        The controller's model (default: the simulation's).
    cart : Cart, optional
        Model mass and K (default: the simulation's).

    Examples
    --------
    >>> from frictionlib import RefSample
    >>> ff = FeedforwardPD.from_poles(-10 + 10j, "coulomb", "desired")
    >>> ff.bind_model(LuGre(), Cart())
    >>> ff.reset(0.001)
    >>> # on the reference, moving at +0.1 m/s: (F_C + σ2 ẋ_d)/K = (2 + 0.46)/0.667 V
    >>> round(ff.update(0.0, 0.0, 0.1, RefSample(0.0, 0.1, 0.0)), 4)
    3.6882
    """

    _numeric = ("k1", "k2", "dead_band")
    _settings = ("shape", "drive")
    kernel = ControllerKernel(
        "feedforward_pd", feedforward_pd_law,
        params=("k1", "k2", "_inv_K", "_m", "dead_band", "_estimated", "_stribeck", "_pos",
                "_neg"), vectors={"_pos": 6, "_neg": 6})

    def __init__(self, k1: float, k2: float, shape: str = "coulomb", drive: str = "desired",
                 dead_band: float = 0.0, friction: LuGre | DirectionalLuGre | None = None,
                 cart: Cart | None = None) -> None:
        self.k1 = validate_number("FeedforwardPD", "k1", k1, allowed="gain in N/m")
        self.k2 = validate_number("FeedforwardPD", "k2", k2, allowed="gain in N·s/m")
        if shape not in FEEDFORWARD_SHAPES:
            raise ValueError(f"FeedforwardPD.shape = {shape!r}: must be 'coulomb' (F_C) or "
                             "'stribeck' (eq. 4.3)")
        if drive not in FEEDFORWARD_DRIVES:
            raise ValueError(f"FeedforwardPD.drive = {drive!r}: must be 'desired' (ẋ_d) or "
                             "'estimated' (v̂ with a dead band)")
        self.dead_band = validate_number("FeedforwardPD", "dead_band", dead_band, low=0,
                                         allowed="dead band must be >= 0 m/s")
        self.shape, self.drive = shape, drive
        self.friction, self.cart = friction, cart

    @classmethod
    def from_poles(cls, pole: complex, shape: str = "coulomb", drive: str = "desired",
                   dead_band: float | None = None, m: float | None = None,
                   beta: float = PD_MODEL_BETA, friction: LuGre | DirectionalLuGre | None = None,
                   cart: Cart | None = None) -> FeedforwardPD:
        """PD gains of eq. (6.2) for the poles −b1 ± b2 i, plus the feed-forward.

        ``dead_band`` defaults to :data:`FEEDFORWARD_DEAD_BAND` for
        ``drive="estimated"`` and to 0 for ``"desired"`` (ẋ_d is noise-free).

        Examples
        --------
        >>> FeedforwardPD.from_poles(-10 + 10j, "stribeck", "estimated")
        FeedforwardPD(k1=400.0, k2=35.4, dead_band=0.002, shape='stribeck', drive='estimated')
        """
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        k1, k2 = pd_gains_from_poles(pole, m, beta)
        if dead_band is None:
            dead_band = FEEDFORWARD_DEAD_BAND if drive == "estimated" else 0.0
        return cls(k1, k2, shape, drive, dead_band, friction=friction, cart=cart)

    def reset(self, dt: float) -> None:
        """Precompute 1/K, m and the model's levels per direction."""
        friction = self.friction or LuGre()
        cart = self.cart or Cart()
        self._inv_K = 1.0 / cart.K
        self._m = cart.m
        self._pos = _static_branch(friction.for_direction(1))
        self._neg = _static_branch(friction.for_direction(-1))
        self._estimated = self.drive == "estimated"
        self._stribeck = self.shape == "stribeck"

    def feedforward_force(self, w: float) -> float:
        """The static part ``s(w) F_ss(w)`` [N] for a driving velocity w [m/s] (after reset;
        :func:`feedforward_force_law`)."""
        return feedforward_force_law(w, self.dead_band, self._stribeck, self._pos, self._neg)

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """Voltage [V]: PD plus the feed-forward of the model (:func:`feedforward_pd_law`)."""
        return feedforward_pd_law(self.k1, self.k2, self._inv_K, self._m, self.dead_band,
                                  self._estimated, self._stribeck, self._pos, self._neg,
                                  t, x_meas, v_est, ref.x, ref.v, ref.a)[0]


#: The benchmark's rule for the ESO: observer bandwidth ω_o = this × |pole| (the controller's
#: natural frequency). 3–10 is the usual ADRC range (Gao 2003); 5 keeps the observer's triple
#: pole well beyond the controller's and still far below the 45 µm encoder's noise band.
ADRC_OBSERVER_RATIO = 5.0


class ADRC(_Controller):
    """Linear ADRC: an extended-state observer and PD on its estimates (not in the thesis).

    The model is ``ẍ = f + b0 u`` with ``b0 = K/m`` [m/(s²·V)] and f the *total
    disturbance* [m/s²] (friction, viscous drag, model error), estimated as a
    third state. Observer (a current discrete ESO; ZOH model of the triple
    integrator, Miklosovic, Radke & Gao 2006): predict
    ``x̄ = x̂ + δt v̂ + δt²/2 (f̂ + b0 u_a)``, ``v̄ = v̂ + δt (f̂ + b0 u_a)``,
    ``f̄ = f̂``, then correct with the measured position y:
    ``(x̂, v̂, f̂) = (x̄, v̄, f̄) + L (y − x̄)`` with
    ``L = (1 − β³, 3(1 − β)²(1 + β)/(2δt), (1 − β)³/δt²)``, ``β = e^{−ω_o δt}``:
    the estimation error decays with a triple pole at β (the discrete image of
    −ω_o). u_a is the voltage clipped to ±u_max, so f̂ does not wind up while the
    amplifier saturates. Control:
    ``u = [k1/m (x_d − x̂) + k2/m (ẋ_d − v̂) + ẍ_d − f̂] / b0``.

    With f̂ = f the loop is ``m s² + k2 s + k1``: :meth:`from_poles` places its
    roots at −b1 ± b2 i (the controller bandwidth ω_c = √(k1/m) = |pole|).
    The observer uses only the encoder: the apparatus's velocity estimate
    ``v_est`` is not used (v̂ replaces it).

    Parameters
    ----------
    k1 : float
        Position gain [N/m], > 0.
    k2 : float
        Velocity gain [N·s/m], > 0.
    omega_o : float
        Observer bandwidth ω_o [rad/s], > 0.
    cart : Cart, optional
        Nominal m and K (b0 = K/m) and the limit u_max (default: the simulation's).

    Attributes
    ----------
    f_hat : float
        Total disturbance estimate of the last sample [m/s²]; ``m f_hat`` is the
        force [N] besides K u (−F for friction alone).

    Examples
    --------
    >>> adrc = ADRC.from_poles(-10 + 10j)
    >>> adrc
    ADRC(k1=400.0, k2=40.0, omega_o=70.71067811865476)
    >>> round(adrc.omega_c, 3)
    14.142
    """

    _numeric = ("k1", "k2", "omega_o")
    kernel = ControllerKernel(
        "adrc", adrc_law, params=("_dt", "_half_dt2", "_b0", "_inv_b0", "_kp", "_kd", "_u_max",
                                  "_L1", "_L2", "_L3"),
        state=("_x_pred", "_v_pred", "f_hat", "_started"))

    def __init__(self, k1: float, k2: float, omega_o: float, cart: Cart | None = None) -> None:
        self.k1 = validate_number("ADRC", "k1", k1, low=0, low_open=True,
                                  allowed="position gain must be > 0 N/m")
        self.k2 = validate_number("ADRC", "k2", k2, low=0, low_open=True,
                                  allowed="velocity gain must be > 0 N·s/m")
        self.omega_o = validate_number("ADRC", "omega_o", omega_o, low=0, low_open=True,
                                       allowed="observer bandwidth must be > 0 rad/s")
        self.cart = cart

    @classmethod
    def from_poles(cls, pole: complex, observer_ratio: float = ADRC_OBSERVER_RATIO,
                   m: float | None = None, cart: Cart | None = None) -> ADRC:
        """k1 = m(b1² + b2²), k2 = 2 m b1 and ω_o = observer_ratio · |pole|.

        Unlike eq. (6.2) there is no β: the ESO estimates the viscous drag with
        the rest of f.
        """
        b1, b2 = check_pole(pole)
        observer_ratio = validate_number("ADRC", "observer_ratio", observer_ratio, low=0,
                                         low_open=True, allowed="ω_o/|pole| must be > 0")
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        m = validate_number("ADRC", "m", m, low=0, low_open=True, allowed="mass must be > 0 kg")
        return cls(m * (b1 * b1 + b2 * b2), 2.0 * m * b1,
                   observer_ratio * math.hypot(b1, b2), cart=cart)

    @property
    def omega_c(self) -> float:
        """Controller bandwidth √(k1/m) [rad/s] of the model mass."""
        return math.sqrt(self.k1 / (self.cart or Cart()).m)

    @staticmethod
    def observer_gains(omega_o: float, dt: float) -> tuple[float, float, float]:
        """L = (l1 [-], l2 [1/s], l3 [1/s²]) of the current discrete ESO for ω_o, δt.

        Examples
        --------
        >>> [round(g, 6) for g in ADRC.observer_gains(100.0, 1e-3)]
        [0.259182, 25.875074, 861.784444]
        """
        beta = math.exp(-omega_o * dt)
        q = 1.0 - beta
        return 1.0 - beta ** 3, 1.5 * q * q * (1.0 + beta) / dt, q ** 3 / (dt * dt)

    def reset(self, dt: float) -> None:
        """Precompute gains; the observer starts at the first measured position, at rest."""
        cart = self.cart or Cart()
        self._dt = dt
        self._half_dt2 = 0.5 * dt * dt
        self._b0 = cart.K / cart.m
        self._inv_b0 = 1.0 / self._b0
        self._kp = self.k1 / cart.m
        self._kd = self.k2 / cart.m
        self._u_max = cart.u_max
        self._L1, self._L2, self._L3 = self.observer_gains(self.omega_o, dt)
        self._x_pred = self._v_pred = self.f_hat = 0.0
        self._started = 0.0

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """Correct the estimates with x_meas, return u [V], predict the next sample
        (:func:`adrc_law`)."""
        u, _, self._x_pred, self._v_pred, self.f_hat, self._started = adrc_law(
            self._dt, self._half_dt2, self._b0, self._inv_b0, self._kp, self._kd, self._u_max,
            self._L1, self._L2, self._L3, self._x_pred, self._v_pred, self.f_hat,
            self._started, t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u


class EmpsCascade:
    """The EMPS drive's position/velocity cascade, as a controller for :func:`frictionlib.simulate`.

    ``vir[k] = kv (kp (qg[k] − q[k]) − v̂[k]) + pulse[k]`` with the two-tap
    velocity estimate ``v̂[k] = (q[k] − q[k−2])/(2 δt)`` (a two-sample average
    of q followed by a backward difference, the data set's description).
    :func:`frictionlib.studies.own_data.emps_control_law` checks this law against the logged
    ``vir`` (notebook 05b). Not a controller of the thesis: the drive of the EMPS benchmark
    (Janot, Gautier, Brunot 2019), here so that its records can be simulated in closed loop.

    Parameters
    ----------
    kp : float
        Position-loop gain [1/s].
    kv : float
        Velocity-loop gain [V/(m/s)].
    reference : array_like
        qg [m], one value per control sample.
    pulses : array_like, optional
        Voltage added to the output [V] per sample (the validation file's
        pulses, scaled by
        :attr:`frictionlib.studies.own_data.ControlLawCheck.pulse_gain`).
    """

    def __init__(self, kp: float, kv: float, reference: ArrayLike,
                 pulses: ArrayLike | None = None) -> None:
        self.kp = validate_number("EmpsCascade", "kp", kp, low=0, low_open=True,
                                  allowed="position gain must be > 0 1/s")
        self.kv = validate_number("EmpsCascade", "kv", kv, low=0, low_open=True,
                                  allowed="velocity gain must be > 0 V/(m/s)")
        self.reference = np.asarray(reference, dtype=float)
        self.pulses = None if pulses is None else np.asarray(pulses, dtype=float)
        if self.pulses is not None and self.pulses.shape != self.reference.shape:
            raise ValueError("EmpsCascade: pulses need one value per reference sample")

    def reset(self, dt: float) -> None:
        """Start: no past positions (the first two estimates use the first position)."""
        self._dt = dt
        self._k = 0
        self._q1: float | None = None
        self._q2: float | None = None

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """vir [V] at sample k from the measured position [m] (``v_est`` is not used)."""
        k = self._k
        self._k += 1
        q2 = x_meas if self._q2 is None else self._q2
        velocity = (x_meas - q2) / (2.0 * self._dt)
        self._q2 = x_meas if self._q1 is None else self._q1
        self._q1 = x_meas
        kk = min(k, self.reference.size - 1)
        u = self.kv * (self.kp * (self.reference[kk] - x_meas) - velocity)
        if self.pulses is not None:
            u += self.pulses[kk]
        return u


# -- The thesis's future work (§8.2, issue 26, notebook 10) ------------------------------------

@shared
def _clamp(value: float, low: float, high: float) -> float:
    """value clipped to [low, high] (the projection of a scalar onto a box)."""
    if value < low:
        return low
    if value > high:
        return high
    return value


@shared
def adaptive_law(cutoff: float, dt: float, exact: float, sigma0: float, sigma1: float, m: float,
                 inv_K: float, k1: float, k2: float, k: float, lam: float, gamma_c: float,
                 gamma_v: float, dead_zone: float, theta_min: float, theta_max: float,
                 model: Sequence[float], z_next: float, z_hat: float, theta_c: float,
                 theta_v: float, t: float, x_meas: float, v_est: float, xd: float, vd: float,
                 ad: float) -> tuple[float, float, float, float, float, float]:
    """:class:`AdaptiveLuGre`: returns (u [V], ẑ [m], ẑ of the next sample [m], ẑ [m], θ̂_c, θ̂_v).

    ``F̂ = θ̂_c (σ0 ẑ + σ1 dẑ/dt) + θ̂_v σ2 v̂`` with the C-O-A-L observer (6.4);
    ``K u = −k1 e − k2 ė + F̂ + m ẍ_d``; then, unless |s| ≤ ``dead_zone`` with
    s = ė + λ e, ``θ̂ ← Proj[θ_min, θ_max](θ̂ − γ δt φ s)`` for each scale and its regressor
    φ (the bristle force σ0 ẑ + σ1 dẑ/dt [N], the viscous σ2 v̂ [N]).
    """
    e = x_meas - xd
    e_dot = v_est - vd
    p, s2, z_hat = observer_terms(cutoff, model, z_next, v_est)
    drive = v_est - k * e
    phi_c = sigma0 * z_hat + sigma1 * (drive - p * z_hat)
    phi_v = s2 * v_est
    u = (-k1 * e - k2 * e_dot + theta_c * phi_c + theta_v * phi_v + m * ad) * inv_K
    s = e_dot + lam * e
    if abs(s) > dead_zone:
        theta_c = _clamp(theta_c - gamma_c * dt * phi_c * s, theta_min, theta_max)
        theta_v = _clamp(theta_v - gamma_v * dt * phi_v * s, theta_min, theta_max)
    z_next = observer_step(z_hat, drive, p, dt, exact)
    return u, z_hat, z_next, z_hat, theta_c, theta_v


#: Adaptation gain γ of :class:`AdaptiveLuGre` by default [1/J] (θ̂ changes at γ φ s per
#: second: with φ ≈ F_C = 2 N and s ≈ 5 mm/s, 1 %/s per unit of γ).
ADAPTATION_GAIN = 20.0
#: Dead zone of the update of :class:`AdaptiveLuGre` by default [m/s]: |ė + λ e| below it
#: does not adapt. About four times the RMS noise of the Kalman observer's v̂ on the thesis's
#: encoder (0.7–0.8 mm/s, notebook 10 §1) and six times the s of a one-count error (45.4 µm)
#: at λ = 10 1/s: a cart at rest near its target does not adapt on noise. At 1 mm/s the scale
#: still wandered on a held step; notebook 10 §3 shows what the dead zone stops.
ADAPTATION_DEAD_ZONE = 3e-3
#: The box the friction scales are projected on by default [-]: 0.5 to 2 × the model.
ADAPTATION_BOUNDS = (0.5, 2.0)


class AdaptiveLuGre(_ObserverController):
    """Adaptive friction compensation: C-O-A-L's observer with on-line friction scales (§8.2).

    The thesis's §8.2 asks for "an adaptive identification method". Here the plant's
    friction is assumed to be the controller's LuGre model with its bristle force and its
    viscous force each scaled by an unknown constant, ``F = θ_c (σ0 z + σ1 ż) + θ_v σ2 v``
    (``LuGre.scaled(s)`` is exactly θ_c = θ_v = s: the bristle dynamics ż = v − p(v) z do
    not change when all forces scale). Control and estimate:

    - observer (6.4): ``dẑ/dt = v̂ − p(v̂) ẑ − k e`` (ẑ := g sgn v̂ above the cut-off);
    - compensation: ``F̂ = θ̂_c φ_c + θ̂_v φ_v``, φ_c = σ0 ẑ + σ1 dẑ/dt, φ_v = σ2 v̂ [N];
    - control: ``K u = −k1 e − k2 ė + F̂ + m ẍ_d``;
    - update (gradient, the SPR error model of Narendra & Annaswamy, *Stable Adaptive
      Systems*, 1989, ch. 2): ``dθ̂/dt = −γ φ s``, s = ė + λ e, by forward Euler at the
      control rate.

    Why it converges (assumptions): with ẑ = z the closed loop is
    ``(m p² + k2 p + k1) e = (θ̂ − θ)ᵀ φ`` (p = d/dt), and the transfer from the friction
    error to s, ``(p + λ)/(m p² + k2 p + k1)``, is SPR for 0 < λ < k2/m
    (:func:`~frictionlib.design.adaptation_lambda_limit`); then
    ``V = ξᵀ P ξ + Σ (θ̂ − θ)²/γ`` (P of the Kalman–Yakubovich–Popov lemma) does not
    increase, e → 0, and θ̂ → θ if φ is persistently exciting (motion at varying speeds,
    both directions). The proof needs ẑ = z: C-O-A-L's observer error, the velocity
    estimate's noise and lag, and the quantised position enter as a bounded disturbance,
    under which a pure gradient law drifts (Ioannou & Sun, *Robust Adaptive Control*,
    1996, ch. 8). Hence the two standard remedies, both on by default: a **dead zone**
    (no update while |s| ≤ ``dead_zone``, the size of s that quantisation alone produces)
    and **projection** of each θ̂ onto ``[theta_min, theta_max]``.

    Scheme after Canudas de Wit, Olsson, Åström & Lischinsky (IEEE TAC 40(3), 1995) and
    Canudas de Wit & Lischinsky (Int. J. Adaptive Control Signal Process. 11, 1997), who
    adapt scalings of the LuGre model on top of its observer; the update here is the
    textbook gradient law above, with its own stated assumptions.

    Parameters
    ----------
    k1, k2 : float
        PD gains [N/m], [N·s/m], > 0.
    lam : float
        λ [1/s] of the update's error s = ė + λ e, 0 < λ < k2/m.
    gamma : float or (float, float)
        Adaptation gains γ_c, γ_v [1/J] (= 1/(N·m)), ≥ 0; 0 freezes that scale (a fixed
        model: C-O-A-L with the thesis's observer and these gains).
    dead_zone : float
        [m/s], ≥ 0.
    theta0 : float
        Initial scale of both [-] (1: the model as given).
    theta_min, theta_max : float
        The projection's box, 0 < theta_min ≤ theta0 ≤ theta_max.
    k : float
        Observer gain [1/s], > 0 (0.001, §6.4.2).
    friction, cart, cutoff, integrator
        As for :class:`COAL`.

    Attributes
    ----------
    theta_c, theta_v : float
        The current scales θ̂_c, θ̂_v [-] (after a run: their final values).

    Examples
    --------
    >>> ad = AdaptiveLuGre.from_poles(-10 + 10j)
    >>> ad
    AdaptiveLuGre(k1=400.0, k2=40.0, lam=10.0, gamma=(20.0, 20.0), dead_zone=0.003, ...)
    >>> AdaptiveLuGre.from_poles(-10 + 10j, gamma=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: AdaptiveLuGre.gamma_c = -1.0 is not allowed: an adaptation gain must be >= 0 ...
    """

    _numeric = ("k1", "k2", "lam", "gamma", "dead_zone")
    _settings = ("cutoff", "integrator")
    kernel = ControllerKernel(
        "adaptive_lugre", adaptive_law,
        params=(*_OBSERVER_PARAMS, "k1", "k2", "k", "lam", "gamma_c", "gamma_v", "dead_zone",
                "theta_min", "theta_max", "_model_vector"),
        state=("_z_next", "z_hat", "theta_c", "theta_v"), vectors={"_model_vector": MV_LEN})

    def __init__(self, k1: float, k2: float, lam: float,
                 gamma: float | tuple[float, float] | list[float] = ADAPTATION_GAIN,
                 dead_zone: float = ADAPTATION_DEAD_ZONE, theta0: float = 1.0,
                 theta_min: float = ADAPTATION_BOUNDS[0], theta_max: float = ADAPTATION_BOUNDS[1],
                 k: float = 1e-3, friction: LuGre | DirectionalLuGre | None = None,
                 cart: Cart | None = None, cutoff: float = VELOCITY_CUTOFF,
                 integrator: str = "euler") -> None:
        owner = "AdaptiveLuGre"
        self.k1 = validate_number(owner, "k1", k1, low=0, low_open=True,
                                  allowed="k1 must be > 0 N/m")
        self.k2 = validate_number(owner, "k2", k2, low=0, low_open=True,
                                  allowed="k2 must be > 0 N·s/m")
        self.lam = check_adaptation_lambda(lam, self.k1, self.k2, (cart or Cart()).m)
        gammas = gamma if isinstance(gamma, (tuple, list)) else (gamma, gamma)
        if len(gammas) != 2:
            raise ValueError(f"{owner}.gamma = {gamma!r}: one gain or two (γ_c, γ_v) in 1/J")
        self.gamma_c, self.gamma_v = (
            validate_number(owner, name, g, low=0, allowed="an adaptation gain must be >= 0 "
                            "1/J (0: that scale stays fixed)")
            for name, g in zip(("gamma_c", "gamma_v"), gammas))
        self.dead_zone = validate_number(owner, "dead_zone", dead_zone, low=0,
                                         allowed="the dead zone must be >= 0 m/s")
        self.theta_min = validate_number(owner, "theta_min", theta_min, low=0, low_open=True,
                                         allowed="the lower bound must be > 0")
        self.theta_max = validate_number(owner, "theta_max", theta_max, low=self.theta_min,
                                         allowed=f"the upper bound must be >= theta_min = "
                                                 f"{self.theta_min:g}")
        self.theta0 = validate_number(owner, "theta0", theta0, low=self.theta_min,
                                      high=self.theta_max,
                                      allowed=f"the initial scale must lie in [theta_min, "
                                              f"theta_max] = [{self.theta_min:g}, "
                                              f"{self.theta_max:g}]")
        self.k = validate_number(owner, "k", k, low=0, low_open=True,
                                 allowed="observer gain k must be > 0 1/s")
        self.friction, self.cart = friction, cart
        self.cutoff, self.integrator = cutoff, integrator
        self._check_common()
        self.theta_c = self.theta_v = self.theta0

    @property
    def gamma(self) -> tuple[float, float]:
        """(γ_c, γ_v) [1/J]."""
        return (self.gamma_c, self.gamma_v)

    @classmethod
    def from_poles(cls, pole: complex, lam: float | None = None, m: float | None = None,
                   **kwargs: Any) -> AdaptiveLuGre:
        """k1 = m(b1² + b2²), k2 = 2 m b1 for the poles −b1 ± b2 i of ``m s² + k2 s + k1``.

        F̂ cancels the friction (viscous part included), so no β (the benchmark's rule for
        C-O-A-L). λ defaults to b1, half the SPR limit k2/m.

        Examples
        --------
        >>> AdaptiveLuGre.from_poles(-4 + 4j).lam
        4.0
        """
        b1, b2 = check_pole(pole)
        cart = kwargs.get("cart")
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        return cls(m * (b1 * b1 + b2 * b2), 2.0 * m * b1, b1 if lam is None else lam,
                   **kwargs)

    def reset(self, dt: float) -> None:
        """Zero the observer, restart both scales at theta0, precompute the model's constants."""
        self._setup_observer(dt)
        self.theta_c = self.theta_v = self.theta0

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """Voltage [V] (:func:`adaptive_law`); advances ẑ and the scales."""
        u, self.z_hat, self._z_next, _, self.theta_c, self.theta_v = adaptive_law(
            self.cutoff, self._dt, self._exact, self._sigma0, self._sigma1, self._m,
            self._inv_K, self.k1, self.k2, self.k, self.lam, self.gamma_c, self.gamma_v,
            self.dead_zone, self.theta_min, self.theta_max, self._model_vector, self._z_next,
            self.z_hat, self.theta_c, self.theta_v, t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u


@shared
def lqi_law(cutoff: float, dt: float, exact: float, sigma0: float, sigma1: float, m: float,
            inv_K: float, k1: float, k2: float, ki: float, k: float, f_limit: float,
            model: Sequence[float], z_next: float, z_hat: float, integral: float, t: float,
            x_meas: float, v_est: float, xd: float, vd: float,
            ad: float) -> tuple[float, float, float, float, float]:
    """:class:`LQI`: returns (u [V], ẑ [m], ẑ of the next sample [m], ẑ [m], ∫e dt [m·s]).

    ``K u = −k1 e − k2 ė − ki ∫e + F̂ + m ẍ_d`` with F̂ of C-O-A-L's observer (6.4)–(6.5);
    the increment of ∫e is skipped where the force would lie beyond ``f_limit`` and push
    further that way (conditional integration, as :func:`anti_windup_pid_law`).
    """
    e = x_meas - xd
    e_dot = v_est - vd
    p, s2, z_hat = observer_terms(cutoff, model, z_next, v_est)
    drive = v_est - k * e
    f_hat = sigma0 * z_hat + sigma1 * (drive - p * z_hat) + s2 * v_est
    f_rest = -k1 * e - k2 * e_dot + f_hat + m * ad
    i_next = integral + e * dt
    f_next = f_rest - ki * i_next
    if (f_next > f_limit and e < 0.0) or (f_next < -f_limit and e > 0.0):
        f_next = f_rest - ki * integral
        i_next = integral
    z_next = observer_step(z_hat, drive, p, dt, exact)
    return f_next * inv_K, z_hat, z_next, z_hat, i_next


class LQI(_ObserverController):
    """Optimal control with friction compensation (§8.2): LQR or LQI gains on top of F̂.

    §8.2: "it may be worthwhile to test a combination of optimal control and friction
    compensation". The LuGre observer of C-O-A-L (6.4)–(6.5) cancels the friction, which
    leaves the linear cart ``m ë = f``; f is chosen by an LQR on (e, ė), or an LQI on
    (e, ė, ∫e) whose integral removes what the compensation misses
    (:func:`~frictionlib.design.lqr_gains`, gains from stated weights by
    :meth:`from_weights`):

    ``K u = −k1 e − k2 ė − ki ∫e + F̂ + m ẍ_d``, F̂ = σ0 ẑ + σ1 dẑ/dt + σ2 v̂,

    with conditional integration (the integral is not advanced where the force would pass
    ±|K| u_max and push further). The LQR gains need not satisfy Theorem 6.2's SPR bound
    (k2 > σ0 m/σ1): the observer's convergence proof then does not apply, as for the
    benchmark's rule-tuned C-O-A-L. With ki = 0 it is C-O-A-L with the LQR's k1, k2.

    Parameters
    ----------
    k1, k2 : float
        [N/m], [N·s/m], > 0.
    ki : float
        Integral gain [N/(m·s)], ≥ 0.
    k : float
        Observer gain [1/s], > 0.
    friction, cart, cutoff, integrator
        As for :class:`COAL`.

    Examples
    --------
    Q = diag(q_e, q_ė, q_∫), R = 1: the integral gain is √(q_∫/R).

    >>> lqi = LQI.from_weights([400.0 ** 2, 0.0, 1e6])
    >>> round(lqi.k1, 1), round(lqi.k2, 2), round(lqi.ki, 6)
    (499.4, 44.69, 1000.0)
    >>> LQI.from_weights([[1.0, 0.0], [0.0, -1.0]])
    Traceback (most recent call last):
    ...
    ValueError: lqr_gains: Q must be positive semi-definite (its eigenvalues >= 0), its lowest ...
    """

    _numeric = ("k1", "k2", "ki")
    _settings = ("cutoff", "integrator")
    kernel = ControllerKernel(
        "lqi", lqi_law,
        params=(*_OBSERVER_PARAMS, "k1", "k2", "ki", "k", "_f_limit", "_model_vector"),
        state=("_z_next", "z_hat", "integral"), vectors={"_model_vector": MV_LEN})

    def __init__(self, k1: float, k2: float, ki: float = 0.0, k: float = 1e-3,
                 friction: LuGre | DirectionalLuGre | None = None, cart: Cart | None = None,
                 cutoff: float = VELOCITY_CUTOFF, integrator: str = "euler") -> None:
        self.k1 = validate_number("LQI", "k1", k1, low=0, low_open=True,
                                  allowed="k1 must be > 0 N/m")
        self.k2 = validate_number("LQI", "k2", k2, low=0, low_open=True,
                                  allowed="k2 must be > 0 N·s/m")
        self.ki = validate_number("LQI", "ki", ki, low=0,
                                  allowed="the integral gain must be >= 0 N/(m·s)")
        self.k = validate_number("LQI", "k", k, low=0, low_open=True,
                                 allowed="observer gain k must be > 0 1/s")
        self.friction, self.cart = friction, cart
        self.cutoff, self.integrator = cutoff, integrator
        self._check_common()
        self.integral = 0.0

    @classmethod
    def from_weights(cls, Q: ArrayLike, R: float = 1.0, m: float | None = None,
                     **kwargs: Any) -> LQI:
        """The LQR (2×2 Q: e, ė) or LQI (3×3 Q: e, ė, ∫e) of :func:`~frictionlib.design.lqr_gains`.

        Q [1/m², s²/m², 1/(m·s)²] symmetric positive semi-definite (or its diagonal),
        R [1/N²] > 0; m defaults to the mass of ``cart`` (2 kg).
        """
        cart = kwargs.get("cart")
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        g = lqr_gains(Q, R, m)
        return cls(g.k1, g.k2, g.ki, **kwargs)

    @classmethod
    def from_poles(cls, pole: complex, integral: float = 0.0, m: float | None = None,
                   **kwargs: Any) -> LQI:
        """The LQR with the natural frequency |pole| (:func:`~frictionlib.design.rule_weights`).

        For the 45° poles −b ± b i the gains are eq. (6.2)'s without β (k1 = 2 m b²,
        k2 = 2 m b), the benchmark's rule; ``integral`` [1/(m·s)²] > 0 weights ∫e (LQI:
        ki = √integral).

        Examples
        --------
        >>> g = LQI.from_poles(-10 + 10j)
        >>> round(g.k1, 9), round(g.k2, 9), g.ki
        (400.0, 40.0, 0.0)
        >>> round(LQI.from_poles(-10 + 10j, integral=1e6).ki, 6)
        1000.0
        """
        cart = kwargs.get("cart")
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        Q, R = rule_weights(pole, m, integral)
        return cls.from_weights(Q, R, m=m, **kwargs)

    def reset(self, dt: float) -> None:
        """Zero the observer and the integral; store the force limit |K| u_max [N]."""
        self._setup_observer(dt)
        cart = self.cart or Cart()
        self._f_limit = abs(cart.K) * cart.u_max
        self.integral = 0.0

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """Voltage [V] (:func:`lqi_law`); advances ẑ and the integral."""
        u, self.z_hat, self._z_next, _, self.integral = lqi_law(
            self.cutoff, self._dt, self._exact, self._sigma0, self._sigma1, self._m,
            self._inv_K, self.k1, self.k2, self.ki, self.k, self._f_limit, self._model_vector,
            self._z_next, self.z_hat, self.integral, t, x_meas, v_est, ref.x, ref.v, ref.a)
        return u
