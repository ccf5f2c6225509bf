"""The cart with the friction models that came after LuGre, and the factory that picks a plant.

Same stepping interface as :class:`frictionlib.plant.Plant` —
``step(x, v, z, f, dt) -> (x, v, z)`` under a force f [N] held over dt [s] —
and the same rule for the stiff states: every sub-step is advanced by an
*exact* solution of a frozen linear system whose decay rates are ≥ 0, so it is
stable at any velocity and any step size.

- :class:`ElastoPlasticPlant` (Dupont, Hayward, Armstrong, Altpeter, IEEE TAC
  47(5), 2002): the (v, z) system of LuGre with p(v) replaced by α(z, v) p(v) ≥ 0,
  both frozen at the sub-step's predicted midpoint (v_mid, z_mid), then the
  2×2 exact step of :class:`~frictionlib.plant.Plant`. Inside the stiction
  region α = 0 and the step is the exact solution of the linear mass–spring–
  damper, so a force below break-away cannot make the position drift.
- :class:`GMSPlant` (Al-Bender, Lampaert, Swevers, IEEE TAC 50(11), 2005): z is
  the vector of the N block deflections [m]. Over a sub-step the blocks' modes
  (stick/slip), s(v) and sgn(v) are frozen at the predicted midpoint. A slipping
  block does not depend on v (its force relaxes to α_i s(v) at the rate C/s, an
  exact exponential); the sticking blocks act as one spring K = Σ k_i with
  damping Σ c_i + σ2, and (v, Σ k_i z_i) is advanced by the exact 2×2 solution
  with the slipping blocks' mean force held; x moves by the exact ∫v dt.
  Sticking blocks then move by that Δx and are stopped at their threshold in
  the direction of motion (the return mapping of elasto-plasticity).

:func:`make_plant` builds the right plant for a friction model; it is what
:func:`frictionlib.simulate` uses. These classes are the readable reference: the
compiled engine (:mod:`frictionlib.simulation.kernel`) repeats their arithmetic operation by
operation, event refinement included, and ``tests/test_plant_models.py`` checks
that both engines give the same record under every sensing option.
"""

from __future__ import annotations

import math

import numpy as np

from . import friction as fr
from .params import FRICTION_MODELS, GMS, Cart, DirectionalLuGre, ElastoPlastic, LuGre
from .plant import DEFAULT_MAX_SUBSTEP, Plant, _expm_coeffs_scalar

__all__ = ["ElastoPlasticPlant", "GMSPlant", "make_plant", "EVENT_STEP", "ALPHA_JUMP",
           "VELOCITY_FLUSH"]

#: Shortest step [s] of the event refinement. A sub-step whose end contradicts the regime it
#: was frozen in — a velocity reversal under a frozen direction (GMS: slipping blocks hold
#: their force in the direction of v_mid), or α(z, v) of the elasto-plastic model jumping
#: (elastic ↔ plastic) — is done again as two halves, down to this length. The cost is a few
#: dozen short steps per reversal; a frozen direction carried through a reversal would let
#: friction push the cart backwards (energy from nowhere) on long steps.
EVENT_STEP = 1e-7
#: The elasto-plastic regime is "contradicted" when α at the end of a sub-step differs from
#: the α it was frozen at by more than this.
ALPHA_JUMP = 0.25
#: A GMS velocity [m/s] below this in magnitude at the end of a sub-step is set to exactly 0.
#: With every block sticking the exact step makes v decay geometrically, and within seconds it
#: reaches subnormal floats, whose arithmetic costs about a hundred times more: in a 10 s
#: closed loop at 5 kHz (PD, 10 cm step) two thirds of the samples were subnormal and the
#: compiled run took 84 ms; with this flush, 31 ms. 1e-200 m/s is far below anything physical
#: and far above the subnormal range (< 2.2e-308), so no product of the step reaches it.
VELOCITY_FLUSH = 1e-200


def _check_args(owner, cart, max_substep):
    cart = Cart() if cart is None else cart
    if not isinstance(cart, Cart):
        raise ValueError(f"{owner}: cart = {cart!r} is not a Cart")
    if isinstance(max_substep, bool) or not (isinstance(max_substep, (int, float))
                                             and math.isfinite(max_substep) and max_substep > 0):
        raise ValueError(f"{owner}.max_substep = {max_substep!r}: must be > 0 s")
    return cart, float(max_substep)


class ElastoPlasticPlant:
    """Cart + elasto-plastic friction (Dupont et al., IEEE TAC 47(5), 2002), one scenario.

    State (x, v, z) as for :class:`~frictionlib.plant.Plant`:
    ``m dv/dt = f − σ0 z − σ1 ż − σ2 v``, ``ż = v − α(z, v) p(v) z``.

    Parameters
    ----------
    friction : ElastoPlastic
    cart : Cart, optional
        Mass m [kg] (default 2 kg).
    max_substep : float
        Longest sub-step [s] (default :data:`~frictionlib.plant.DEFAULT_MAX_SUBSTEP`).

    Examples
    --------
    >>> plant = ElastoPlasticPlant(ElastoPlastic())
    >>> x, v, z = plant.step(0.0, 0.0, 0.0, 0.5, 1.0)   # 0.5 N < σ0 z_ba = 1 N: elastic
    >>> round(z * 1e6, 3), round(x * 1e6, 3)            # z = x = f/σ0 = 5 µm
    (5.0, 5.0)
    """

    def __init__(self, friction=None, cart=None, max_substep=DEFAULT_MAX_SUBSTEP):
        friction = ElastoPlastic() if friction is None else friction
        if not isinstance(friction, ElastoPlastic):
            raise ValueError(f"ElastoPlasticPlant: friction {friction!r} is not an "
                             "ElastoPlastic model")
        cart, self.max_substep = _check_args("ElastoPlasticPlant", cart, max_substep)
        self.friction = friction
        self.inv_m = 1.0 / cart.m
        # The LuGre plant with the same numbers supplies p(v) and the exact frozen 2×2 step.
        self._base = Plant(friction.lugre, cart, self.max_substep)
        f = friction
        self._s0, self._s1, self._s2 = f.sigma0, f.sigma1, f.sigma2
        self._Fc, self._dF, self._vs, self._delta = f.Fc, f.Fs - f.Fc, f.vs, f.delta
        self._z_ba = f.z_ba
        self._z_bound = f.z_max * (1.0 + 1e-9)

    def rates(self, v, z):
        """α(z, v) p(v) [1/s] and σ2 [N·s/m] at velocity v [m/s] and deflection z [m]."""
        if v == 0.0 or z * v <= 0.0:
            return 0.0, self._s2
        g = (self._Fc + self._dF * math.exp(-abs(v / self._vs) ** self._delta)) / self._s0
        p = abs(v) / g
        a = abs(z)
        if a <= self._z_ba:
            return 0.0, self._s2
        if a >= g:
            return p, self._s2
        z_ba = self._z_ba
        return p * (0.5 + 0.5 * math.sin(math.pi * (a - 0.5 * (g + z_ba)) / (g - z_ba))), \
            self._s2

    def friction_force(self, v, z):
        """F = σ0 z + σ1 ż + σ2 v [N] (:func:`frictionlib.friction.ep_force`)."""
        p, s2 = self.rates(v, z)
        return self._s0 * z + self._s1 * (v - p * z) + s2 * v

    def acceleration(self, v, z, f):
        """dv/dt [m/s²] under the force f [N]."""
        return (f - self.friction_force(v, z)) * self.inv_m

    def alpha(self, v, z):
        """α(z, v) ∈ [0, 1] (:func:`frictionlib.friction.ep_alpha`), scalar."""
        if v == 0.0:
            return 0.0
        p, _ = self.rates(v, z)
        g = (self._Fc + self._dF * math.exp(-abs(v / self._vs) ** self._delta)) / self._s0
        return p * g / abs(v)

    def _frozen(self, x, v, z, f, h):
        p, s2 = self.rates(v, z)
        zdot = v - p * z
        v_mid = v + 0.5 * h * (f - self._s0 * z - self._s1 * zdot - s2 * v) * self.inv_m
        z_mid = z + 0.5 * h * zdot
        p_mid, s2_mid = self.rates(v_mid, z_mid)
        return (self._base._frozen_step(x, v, z, f, h, p_mid, s2_mid), v_mid,
                self.alpha(v_mid, z_mid))

    def substep(self, x, v, z, f, h):
        """One step of length h [s]: α p frozen at the predicted midpoint, then the exact step.

        Done again in two halves (down to :data:`EVENT_STEP`) where the step
        contradicts its frozen regime: a predicted reversal (v_mid against v),
        α at the end differing from the frozen α by more than
        :data:`ALPHA_JUMP` (break-away from the stiction region, a reversal),
        or |z| growing beyond max(|z(0)|, F_S/σ0), which the model cannot do.
        """
        (x1, v1, z1), v_mid, a_mid = self._frozen(x, v, z, f, h)
        if h > 2.0 * EVENT_STEP and (v * v_mid < 0.0
                                     or abs(self.alpha(v1, z1) - a_mid) > ALPHA_JUMP
                                     or abs(z1) > max(abs(z), self._z_bound)):
            x, v, z = self.substep(x, v, z, f, 0.5 * h)
            return self.substep(x, v, z, f, 0.5 * h)
        return x1, v1, z1

    def substeps_for(self, dt):
        """Number of equal sub-steps used to cover a step of dt [s]."""
        return max(1, math.ceil(dt / self.max_substep - 1e-9))

    def step(self, x, v, z, f, dt):
        """Advance (x [m], v [m/s], z [m]) by dt [s] under the constant force f [N]."""
        n = self.substeps_for(dt)
        h = dt / n
        for _ in range(n):
            x, v, z = self.substep(x, v, z, f, h)
        return x, v, z


class GMSPlant:
    """Cart + Generalized Maxwell-Slip friction (Al-Bender et al., IEEE TAC 50(11), 2005).

    State (x, v, z) with z the N block deflections [m] (a numpy array);
    ``m dv/dt = f − Σ (k_i z_i + c_i ż_i) − σ2 v`` with the block laws of
    :class:`~frictionlib.params.GMS`. See the module docstring for the scheme.

    Parameters
    ----------
    friction : GMS
    cart : Cart, optional
        Mass m [kg] (default 2 kg).
    max_substep : float
        Longest sub-step [s].

    Examples
    --------
    >>> plant = GMSPlant(GMS())
    >>> x, v, z = plant.step(0.0, 0.0, np.zeros(6), 0.5, 1.0)  # 0.5 N, far below F_S
    >>> round(float(plant.friction_force(v, z)), 4)            # friction balances it
    0.5
    >>> forces = np.array(plant.friction.stiffness) * z    # k_i z_i [N]: the two weakest
    >>> np.round(forces, 3).tolist()                       # slipped on the first overshoot
    [0.02, 0.093, 0.097, 0.097, 0.097, 0.097]
    """

    def __init__(self, friction=None, cart=None, max_substep=DEFAULT_MAX_SUBSTEP):
        friction = GMS() if friction is None else friction
        if not isinstance(friction, GMS):
            raise ValueError(f"GMSPlant: friction {friction!r} is not a GMS model")
        cart, self.max_substep = _check_args("GMSPlant", cart, max_substep)
        self.friction = friction
        self.m = cart.m
        self.inv_m = 1.0 / cart.m
        g = friction
        # per block: k_i, α_i/k_i (threshold deflection per newton of s), c_i
        self._blocks = tuple((k, a / k, c) for k, a, c in zip(g.stiffness, g.alpha, g.damping))
        self._Fc, self._dF, self._inv_vs, self._delta = g.Fc, g.Fs - g.Fc, 1.0 / g.vs, g.delta
        self._C, self._s2 = g.C, g.sigma2
        self._keep = 1.0 - fr.GMS_SLIP_TOLERANCE

    def _s(self, v):
        r = abs(v * self._inv_vs)
        return self._Fc + self._dF * math.exp(-(r * r if self._delta == 2.0 else r ** self._delta))

    def friction_force(self, v, z):
        """F = Σ (k_i z_i + c_i ż_i) + σ2 v [N] (:func:`frictionlib.friction.gms_force`)."""
        s = self._s(v)
        sg = 1 if v > 0.0 else (-1 if v < 0.0 else 0)
        C, keep = self._C, self._keep
        F = self._s2 * v
        for (k, ak, c), zi in zip(self._blocks, z):
            if sg * zi >= ak * s * keep:       # slipping: k ż = C (α sgn v − k z/s)
                F += k * zi + c * C * (ak * sg - zi / s)
            else:
                F += k * zi + c * v
        return F

    def acceleration(self, v, z, f):
        """dv/dt [m/s²] under the force f [N]."""
        return (f - self.friction_force(v, z)) * self.inv_m

    def substep(self, x, v, z, f, h):
        """One step of length h [s] (z a sequence of N deflections; returns a list).

        If the predicted v_mid is against v, or blocks held a force in the
        direction of v_mid and the velocity ends the other way, the step is done
        again as two halves (down to :data:`EVENT_STEP`): the reversal is
        located instead of carried through.
        """
        x1, v1, z1, sg, v_mid = self._frozen(x, v, z, f, h)
        if h > 2.0 * EVENT_STEP and (v * v_mid < 0.0 or (sg and v1 * sg < 0.0)):
            x, v, z = self.substep(x, v, z, f, 0.5 * h)
            return self.substep(x, v, z, f, 0.5 * h)
        return x1, v1, z1

    def _frozen(self, x, v, z, f, h):
        """The step with modes, s and sgn frozen; also the sign the held forces assumed (0: none)
        and v_mid.

        Each block is, for the whole step, one of: *relaxing* (beyond its
        threshold in the direction of motion: the slip law's exact
        exponential), *riding* (on its threshold, or reaching it within the
        step at the predicted speed |v_mid| h: it ends on the threshold of the
        final velocity — the sliding mode of the stick/slip switch; its force
        over the step is the mean of start and end and its damping that of its
        actual motion, not c_i v) or *sticking* (ż_i = v: part of the exact
        2×2 step; stopped at its threshold if it gets there after all).
        """
        inv_m = self.inv_m
        exp = math.exp
        Fc, dF, inv_vs, delta, C, keep = (self._Fc, self._dF, self._inv_vs, self._delta,
                                          self._C, self._keep)
        blocks = self._blocks
        # predictor: the friction force at the start (friction_force, inlined)
        r = abs(v * inv_vs)
        s = Fc + dF * exp(-(r * r if delta == 2.0 else r ** delta))
        sg = 1 if v > 0.0 else (-1 if v < 0.0 else 0)
        F = self._s2 * v
        for (k, ak, c), zi in zip(blocks, z):
            if sg * zi >= ak * s * keep:
                F += k * zi + c * C * (ak * sg - zi / s)
            else:
                F += k * zi + c * v
        v_mid = v + 0.5 * h * (f - F) * inv_m
        r = abs(v_mid * inv_vs)
        s = Fc + dF * exp(-(r * r if delta == 2.0 else r ** delta))
        sg = 1 if v_mid > 0.0 else (-1 if v_mid < 0.0 else 0)
        rate_h = C / s * h
        decay = exp(-rate_h)
        mean = -math.expm1(-rate_h) / rate_h          # (1/h) ∫₀ʰ e^{−rate t} dt
        reach = abs(v_mid) * h
        inv_h = 1.0 / h
        K = W = F_held = 0.0
        D = self._s2
        new = list(z)
        stuck, riding = [], []
        for i, ((k, ak, c), zi) in enumerate(zip(blocks, z)):
            ahead = sg * zi        # deflection in the direction of motion [m]
            limit = ak * s
            if ahead * keep > limit:                              # relaxing
                z_eq = sg * limit
                z_h = z_eq + (zi - z_eq) * decay
                F_held += k * (z_eq + (zi - z_eq) * mean) + c * (z_h - zi) * inv_h
                new[i] = z_h
            elif sg and ahead + reach >= limit * keep:            # riding
                z_h = sg * limit
                F_held += 0.5 * k * (zi + z_h) + c * (z_h - zi) * inv_h
                riding.append(i)
            else:                                                 # sticking
                K += k
                D += c
                W += k * zi
                stuck.append(i)
        drive = f - F_held
        if K > 0.0:
            # m v' = drive − W − D v, W' = K v: exact, about the equilibrium v = 0, W = drive
            half_trace = -0.5 * D * inv_m
            c0, c1 = _expm_coeffs_scalar(half_trace, half_trace * half_trace - K * inv_m, h)
            dW = W - drive
            v_h = c0 * v + c1 * (-D * inv_m * v - inv_m * dW)
            dx = (c1 * K * v + (c0 - 1.0) * dW) / K
        elif D > 0.0:
            v_eq = drive / D
            lam = D * inv_m
            v_h = v_eq + (v - v_eq) * exp(-lam * h)
            dx = v_eq * h + (v - v_eq) * (-math.expm1(-lam * h)) / lam
        else:
            acc = drive * inv_m
            v_h = v + acc * h
            dx = v * h + 0.5 * acc * h * h
        if -VELOCITY_FLUSH < v_h < VELOCITY_FLUSH:
            v_h = 0.0
        r = abs(v_h * inv_vs)
        s_end = Fc + dF * exp(-(r * r if delta == 2.0 else r ** delta))
        for i in riding:
            new[i] = sg * blocks[i][1] * s_end
        for i in stuck:
            zi = z[i] + dx
            limit = blocks[i][1] * s_end
            if dx > 0.0 and zi > limit:
                zi = limit
            elif dx < 0.0 and zi < -limit:
                zi = -limit
            new[i] = zi
        return x + dx, v_h, new, (sg if len(stuck) < len(blocks) else 0), v_mid

    def substeps_for(self, dt):
        """Number of equal sub-steps used to cover a step of dt [s]."""
        return max(1, math.ceil(dt / self.max_substep - 1e-9))

    def step(self, x, v, z, f, dt):
        """Advance (x [m], v [m/s], z [N-vector, m]) by dt [s] under the constant force f [N].

        Returns a new array for z (records may keep the old one).
        """
        n = self.substeps_for(dt)
        h = dt / n
        z = [float(zi) for zi in z]
        if len(z) != len(self._blocks):
            raise ValueError(f"GMSPlant.step: z has {len(z)} entries for "
                             f"{len(self._blocks)} blocks")
        for _ in range(n):
            x, v, z = self.substep(x, v, z, f, h)
        return x, v, np.array(z)


def make_plant(friction, cart=None, max_substep=DEFAULT_MAX_SUBSTEP):
    """The plant integrator for a friction model (what :func:`frictionlib.simulate` uses).

    Parameters
    ----------
    friction : LuGre, DirectionalLuGre, ElastoPlastic, GMS
        One model (one scenario); LuGre and DirectionalLuGre go to
        :class:`~frictionlib.plant.Plant`.
    cart : Cart, optional
    max_substep : float
        Longest sub-step [s].

    Returns
    -------
    Plant, ElastoPlasticPlant or GMSPlant

    Examples
    --------
    >>> type(make_plant(LuGre())).__name__, type(make_plant(GMS())).__name__
    ('Plant', 'GMSPlant')
    """
    if isinstance(friction, (LuGre, DirectionalLuGre)):
        return Plant(friction, cart, max_substep)
    if isinstance(friction, ElastoPlastic):
        return ElastoPlasticPlant(friction, cart, max_substep)
    if isinstance(friction, GMS):
        return GMSPlant(friction, cart, max_substep)
    raise ValueError(f"make_plant: friction {friction!r}: expected one of "
                     f"{', '.join(k.__name__ for k in FRICTION_MODELS)}")
