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

Gains and other numeric parameters may be numpy arrays: ``Class.stack`` does
that for a batch (see :func:`frictionlib.simulate_batch`).
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .design import (
    PD_MODEL_BETA,
    dynamic_feedback_gains,
    integral_gain,
    lyapunov_P,
    pd_gains_from_poles,
    warn_if_not_spr,
)
from .params import Cart, LuGre, validate_number
from .plant import Plant

__all__ = ["PD", "COAL", "DynamicFeedback", "PID", "observer_step", "VELOCITY_CUTOFF"]

#: Velocity above which ẑ is set to its steady state g(v) sgn(v) [m/s] (§6.4.3).
VELOCITY_CUTOFF = 0.1


def observer_step(z_hat, drive, p, dt, exact):
    """Advance ``dẑ/dt = drive − p ẑ`` over one control period dt [s].

    Parameters
    ----------
    z_hat, drive, p : float or ndarray
        Observer state [m], forcing [m/s] and rate p(v) [1/s], frozen over dt.
    exact : bool
        False: forward Euler, ``ẑ + dt (drive − p ẑ)`` (the thesis; stable only
        for p dt < 2, ERRATA "consistent facts"). True: the exact solution,
        ``ẑ + (drive − p ẑ) (1 − e^{−p dt})/p``, stable for any p dt.
    """
    rate = drive - p * z_hat
    if not exact:
        return z_hat + dt * rate
    x = p * dt
    if isinstance(x, np.ndarray):
        small = x < 1e-8
        phi = np.where(small, 1.0 - 0.5 * x, -np.expm1(-x) / np.where(small, 1.0, x))
    else:
        phi = 1.0 - 0.5 * x if x < 1e-8 else -math.expm1(-x) / x
    return z_hat + dt * rate * phi


class _Controller:
    """Shared plumbing: model binding, batching."""

    #: Names of the numeric parameters that ``stack`` turns into arrays.
    _numeric = ()
    #: Names of the settings that must be equal across a stacked batch.
    _settings = ()

    friction = None
    cart = None
    _batch = None

    def bind_model(self, friction, cart):
        """Use the simulation's friction model and cart where none was given."""
        if self.friction is None:
            self.friction = friction
        if self.cart is None:
            self.cart = cart

    @classmethod
    def stack(cls, controllers):
        """One controller whose numeric parameters are arrays over ``controllers``."""
        controllers = list(controllers)
        first = controllers[0]
        for name in cls._settings:
            values = {getattr(c, name) for c in controllers}
            if len(values) > 1:
                raise ValueError(f"{cls.__name__}.stack: {name} differs across the batch "
                                 f"({sorted(map(str, values))}); run such groups separately")
        stacked = copy.copy(first)
        for name in cls._numeric:
            setattr(stacked, name, np.array([float(getattr(c, name)) for c in controllers]))
        stacked.friction = [c.friction or LuGre() for c in controllers]
        stacked.cart = [c.cart or Cart() for c in controllers]
        stacked._batch = len(controllers)
        return stacked

    def _model(self):
        """(plant-like evaluator of p(v), σ2 for the controller's model, m, K, ops)."""
        if self._batch:
            model = Plant(self.friction, self.cart)
            m = np.array([c.m for c in self.cart])
            K = np.array([c.K for c in self.cart])
        else:
            friction = self.friction or LuGre()
            cart = self.cart or Cart()
            model = Plant(friction, cart)
            m, K = cart.m, cart.K
        return model, m, K

    def __repr__(self):
        args = ", ".join(f"{n}={getattr(self, n)!r}" for n in self._numeric + self._settings)
        return f"{type(self).__name__}({args})"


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
    """

    _numeric = ("k1", "k2")

    def __init__(self, k1, k2, cart=None):
        self.k1 = validate_number("PD", "k1", k1, allowed="gain in N/m")
        self.k2 = validate_number("PD", "k2", k2, allowed="gain in N·s/m")
        self.cart = cart

    @classmethod
    def from_poles(cls, pole, m=None, beta=PD_MODEL_BETA, cart=None):
        """Gains by eq. (6.2) for the closed-loop poles −b1 ± b2 i of the linear model.

        −4±4i → k1 = 64 N/m, k2 = 11.4 N·s/m; −13±13i → 676, 47.4.
        """
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        k1, k2 = pd_gains_from_poles(pole, m, beta)
        return cls(k1, k2, cart=cart)

    def reset(self, dt):
        """Store 1/K; a PD has no state."""
        _, _, K = self._model()
        self._inv_K = 1.0 / K

    def update(self, t, x_meas, v_est, ref):
        """u = (−k1 (x − x_d) − k2 (v − ẋ_d))/K [V]."""
        return (-self.k1 * (x_meas - ref.x) - self.k2 * (v_est - ref.v)) * self._inv_K

    def _engine_spec(self):
        """Kind, parameters and state names for :mod:`frictionlib.engine` (after reset)."""
        return "pd", (self.k1, self.k2, self._inv_K), ()


class _ObserverController(_Controller):
    """Common observer machinery of C-O-A-L and the dynamic feedback controller."""

    def _setup_observer(self, dt):
        self._dt = dt
        self._exact = self.integrator == "exact"
        self._plant_model, self._m, K = self._model()
        self._inv_K = 1.0 / K
        self._sigma0 = self._plant_model.c["sigma0"]
        self._sigma1 = self._plant_model.c["sigma1"]
        zero = 0.0 if not self._batch else np.zeros(self._batch)
        self._z_next = zero
        self.z_hat = zero

    def _model_terms(self, v):
        """p(v) [1/s], σ2 [N·s/m] of the model at v, and ẑ for this sample [m].

        ẑ is the observer state, or its steady state g(v) sgn(v) = v/p while
        |v| exceeds the cut-off (§6.4.3).
        """
        p, s2 = self._plant_model.rates(v)
        if self._batch:
            above = np.abs(v) > self.cutoff
            return p, s2, np.where(above, v / np.where(above, p, 1.0), self._z_next)
        return p, s2, (v / p if abs(v) > self.cutoff else self._z_next)

    def _observer_spec(self, gains):
        """:mod:`frictionlib.engine` parameters: shared constants, ``gains``, the model."""
        from .engine import model_vector
        return (self.cutoff, self._dt, float(self._exact), self._sigma0, self._sigma1, self._m,
                self._inv_K, *gains, *model_vector(self._plant_model))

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
    """

    _numeric = ("k1", "k2", "k")
    _settings = ("cutoff", "integrator")

    def __init__(self, k1=350.0, k2=450.0, k=1e-3, friction=None, cart=None,
                 cutoff=VELOCITY_CUTOFF, integrator="euler"):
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

    def reset(self, dt):
        """Zero the observer and precompute the model's constants."""
        self._setup_observer(dt)

    def update(self, t, x_meas, v_est, ref):
        """Voltage of eq. (6.6) [V]; advances ẑ for the next sample."""
        e = x_meas - ref.x
        e_dot = v_est - ref.v
        p, s2, z_hat = self._model_terms(v_est)
        drive = v_est - self.k * e
        z_dot = drive - p * z_hat
        F_hat = self._sigma0 * z_hat + self._sigma1 * z_dot + s2 * v_est
        self.z_hat = z_hat
        self._z_next = observer_step(z_hat, drive, p, self._dt, self._exact)
        return (-self.k1 * e - self.k2 * e_dot + F_hat + self._m * ref.a) * self._inv_K

    def _engine_spec(self):
        """Kind, parameters and state names for :mod:`frictionlib.engine` (after reset)."""
        return "coal", self._observer_spec((self.k1, self.k2, self.k)), ("_z_next", "z_hat")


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

    def __init__(self, alpha, beta, gamma=1e9, h=20.0, l=0.1, friction=None, cart=None,
                 cutoff=VELOCITY_CUTOFF, integrator="euler", observer_sign="corrected"):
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
    def from_poles(cls, pole, m=None, **kwargs):
        """α, β of eqs. (7.47)–(7.48) for the poles −b1 ± b2 i (mass of ``cart`` or 2 kg)."""
        cart = kwargs.get("cart")
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        alpha, beta = dynamic_feedback_gains(pole, m)
        return cls(alpha, beta, **kwargs)

    @property
    def integral_gain(self):
        """k_i = σ0² h/(γ α) of §7.4.2 (ERRATA E5) [N/m/s]."""
        return integral_gain(self.alpha, self.gamma, self.h, self.friction or LuGre())

    def lyapunov_matrix(self):
        """P of §7.4 for this controller's α, β, h, l and model mass."""
        m = (self.cart or Cart()).m
        return lyapunov_P(self.alpha, self.beta, self.h, self.l, m)

    def reset(self, dt):
        """Zero the observer and precompute the model's constants."""
        self._setup_observer(dt)
        m = self._m
        # q(e) = (−σ0 + σ1 p)(c1 e1 + c2 e2): the e-coefficients are constant.
        self._q_e1 = self.h * self.beta / (self.gamma * self.alpha * self.beta)
        self._q_e2 = (self.alpha * self.l - m * self.h) / (self.gamma * self.alpha * self.beta)
        self._q_sign = -1.0 if self.observer_sign == "corrected" else 1.0

    def q(self, e1, e2, p):
        """q(e) of eq. (7.51) [m/s] for errors e1 [m], e2 [m/s] at rate p [1/s]."""
        return (-self._sigma0 + self._sigma1 * p) * (self._q_e1 * e1 + self._q_e2 * e2)

    def update(self, t, x_meas, v_est, ref):
        """Voltage of eq. (7.49) [V]; advances ẑ for the next sample."""
        e1 = x_meas - ref.x
        e2 = v_est - ref.v
        p, s2, z_hat = self._model_terms(v_est)
        u_nom = (self.alpha * e1 + self.beta * e2 + self._sigma0 * z_hat
                 + self._sigma1 * (v_est - p * z_hat) + s2 * v_est + self._m * ref.a)
        self.z_hat = z_hat
        drive = v_est + self._q_sign * self.q(e1, e2, p)
        self._z_next = observer_step(z_hat, drive, p, self._dt, self._exact)
        return u_nom * self._inv_K

    def _engine_spec(self):
        """Kind, parameters and state names for :mod:`frictionlib.engine` (after reset)."""
        gains = (self.alpha, self.beta, self._q_e1, self._q_e2, self._q_sign)
        return "dynamic_feedback", self._observer_spec(gains), ("_z_next", "z_hat")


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

    def __init__(self, kp, ki, kd, cart=None):
        self.kp = validate_number("PID", "kp", kp, allowed="gain in N/m")
        self.ki = validate_number("PID", "ki", ki, allowed="gain in N/(m·s)")
        self.kd = validate_number("PID", "kd", kd, allowed="gain in N·s/m")
        self.cart = cart

    @classmethod
    def from_poles(cls, pole, ki, m=None, beta=PD_MODEL_BETA, cart=None):
        """kp, kd of the PD of eq. (6.2) for the poles −b1 ± b2 i, plus the integral gain ki.

        Examples
        --------
        >>> PID.from_poles(-4 + 4j, ki=400.0)   # the regulator of notebook 02
        PID(kp=64.0, ki=400.0, kd=11.4)
        """
        m = (cart.m if cart is not None else Cart().m) if m is None else m
        kp, kd = pd_gains_from_poles(pole, m, beta)
        return cls(kp, ki, kd, cart=cart)

    def bind_model(self, friction, cart):
        """Use the simulation's cart for K if none was given."""
        if self.cart is None:
            self.cart = cart

    def reset(self, dt):
        """Zero the integral; store dt [s] and 1/K."""
        self._dt = dt
        self._inv_K = 1.0 / (self.cart or Cart()).K
        self.integral = 0.0

    def update(self, t, x_meas, v_est, ref):
        """u [V] from the error, its integral and its derivative."""
        e = x_meas - ref.x
        self.integral += e * self._dt
        return (-self.kp * e - self.ki * self.integral - self.kd * (v_est - ref.v)) * self._inv_K

    def _engine_spec(self):
        """Kind, parameters and state names for :mod:`frictionlib.engine` (after reset)."""
        return "pid", (self.kp, self.ki, self.kd, self._dt, self._inv_K), ("integral",)

    def __repr__(self):
        return f"PID(kp={self.kp!r}, ki={self.ki!r}, kd={self.kd!r})"
