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
from collections.abc import MutableSequence, Sequence
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from . import friction as fr
from .kernelspec import PlantKernel, shared
from .params import FRICTION_MODELS, GMS, Cart, DirectionalLuGre, ElastoPlastic, LuGre, Rig
from .plant import DEFAULT_MAX_SUBSTEP, Plant, expm_coeffs, frozen_step
from .plant_rig import CompliantPlant, RipplePlant

__all__ = ["ElastoPlasticPlant", "GMSPlant", "make_plant", "EVENT_STEP", "ALPHA_JUMP",
           "VELOCITY_FLUSH", "EVENT_STACK", "ep_rates", "ep_substep", "gms_stribeck",
           "gms_advance", "gms_substep", "gms_friction_force", "largest_magnitude",
           "EP_KERNEL", "GMS_KERNEL"]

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


#: Depth of the event refinement's stack of pending sub-step lengths: each halving adds one, so
#: 64 covers a sub-step of 2⁶² EVENT_STEP. The recursion of halving a sub-step (the first half,
#: itself perhaps halved again, then the second from where the first ended) is this stack:
#: popping its top visits the same sub-steps in the same order.
EVENT_STACK = 64


def _check_args(owner: str, cart: Cart | None, max_substep: float) -> tuple[Cart, float]:
    cart = Cart() if cart is None else cart
    if not isinstance(cart, Cart):
        raise ValueError(f"{owner}: cart = {cart!r} is not a Cart")
    if isinstance(max_substep, bool) or not (isinstance(max_substep, (int, float))
                                             and math.isfinite(max_substep) and max_substep > 0):
        raise ValueError(f"{owner}.max_substep = {max_substep!r}: must be > 0 s")
    return cart, float(max_substep)


def _substeps(dt: float, max_substep: float) -> int:
    return max(1, math.ceil(dt / max_substep - 1e-9))


# -- elasto-plastic ----------------------------------------------------------------------------

# Elasto-plastic vector (ElastoPlasticPlant.kernel_vector): 1/m, σ0 and σ1 of the LuGre twin
# (the exact frozen step), σ0, σ1, σ2, F_C, F_S − F_C, v_s, δ, z_ba, the |z| bound of the event
# test.
_EP_S0, _EP_S2, _EP_FC = 3, 5, 6


@shared
def ep_rates(pv: Sequence[float], v: float, z: float) -> tuple[float, float]:
    """α(z, v) p(v) [1/s] and α(z, v) ∈ [0, 1] of the elasto-plastic model (its vector ``pv``).

    α = 0 where z and v disagree in sign or |z| ≤ z_ba (elastic), 1 for |z| ≥ g(v),
    a smooth sine in between (Dupont et al. 2002); p(v) = |v|/g(v) as in LuGre.
    """
    if v == 0.0 or z * v <= 0.0:
        return 0.0, 0.0
    g = (pv[_EP_FC] + pv[_EP_FC + 1] * math.exp(-abs(v / pv[_EP_FC + 2]) ** pv[_EP_FC + 3])) \
        / pv[_EP_S0]
    p = abs(v) / g
    a = abs(z)
    z_ba = pv[_EP_FC + 4]
    if a <= z_ba:
        return 0.0, 0.0
    if a < g:
        p = p * (0.5 + 0.5 * math.sin(math.pi * (a - 0.5 * (g + z_ba)) / (g - z_ba)))
    return p, p * g / abs(v)


@shared
def ep_substep(pv: Sequence[float], x: float, v: float, z: float, f: float, h: float,
               zs: Sequence[float], work: MutableSequence[float]) -> tuple[float, float, float]:
    """One sub-step of length h [s] of the cart with elasto-plastic friction (``work``: a stack).

    α p frozen at the predicted midpoint (v_mid, z_mid), then the exact frozen step of
    LuGre. Done again in two halves (down to :data:`EVENT_STEP`) where the step contradicts
    its frozen regime: a predicted reversal (v_mid against v), α at the end differing from
    the frozen α by more than :data:`ALPHA_JUMP`, or |z| growing beyond max(|z(0)|, F_S/σ0).
    ``work`` holds at least :data:`EVENT_STACK` floats; ``zs`` is unused.
    """
    inv_m, s0, s1, s2 = pv[0], pv[_EP_S0], pv[_EP_S0 + 1], pv[_EP_S2]
    z_bound = pv[_EP_FC + 5]
    work[0] = h
    top = 1
    while top > 0:
        top -= 1
        h = work[top]
        p, _ = ep_rates(pv, v, z)
        zdot = v - p * z
        v_mid = v + 0.5 * h * (f - s0 * z - s1 * zdot - s2 * v) * inv_m
        z_mid = z + 0.5 * h * zdot
        p_mid, a_mid = ep_rates(pv, v_mid, z_mid)
        x1, v1, z1 = frozen_step(pv[1], pv[2], inv_m, x, v, z, f, h, p_mid, s2)
        if h > 2.0 * EVENT_STEP and (v * v_mid < 0.0
                                     or abs(ep_rates(pv, v1, z1)[1] - a_mid) > ALPHA_JUMP
                                     or abs(z1) > max(abs(z), z_bound)):
            work[top] = 0.5 * h
            work[top + 1] = 0.5 * h
            top += 2
        else:
            x, v, z = x1, v1, z1
    return x, v, z


#: The compiled engine's kernel of :class:`ElastoPlasticPlant`.
EP_KERNEL = PlantKernel("elasto_plastic", ep_substep)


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

    kernel = EP_KERNEL
    kernels = (EP_KERNEL,)

    def __init__(self, friction: ElastoPlastic | None = None, cart: Cart | None = None,
                 max_substep: float = DEFAULT_MAX_SUBSTEP) -> None:
        friction = ElastoPlastic() if friction is None else friction
        if not isinstance(friction, ElastoPlastic):
            raise ValueError(f"ElastoPlasticPlant: friction {friction!r} is not an "
                             "ElastoPlastic model")
        cart, self.max_substep = _check_args("ElastoPlasticPlant", cart, max_substep)
        self.friction = friction
        self.inv_m = 1.0 / cart.m
        # The LuGre plant with the same numbers supplies the exact frozen 2×2 step's σ0, σ1.
        base = Plant(friction.lugre, cart, self.max_substep).c
        f = friction
        self._s2 = f.sigma2
        # z_ba is a float once ElastoPlastic is built (None asks for its default)
        self._pv: tuple[float, ...] = (  # type: ignore[assignment]
            self.inv_m, base["sigma0"], base["sigma1"], f.sigma0, f.sigma1, f.sigma2,
            f.Fc, f.Fs - f.Fc, f.vs, f.delta, f.z_ba, f.z_max * (1.0 + 1e-9))
        self._work = [0.0] * EVENT_STACK

    def kernel_vector(self) -> list[float]:
        """The constants of this plant's sub-step law (what the compiled engine is given)."""
        return list(self._pv)

    def rates(self, v: float, z: float) -> tuple[float, float]:
        """α(z, v) p(v) [1/s] and σ2 [N·s/m] at velocity v [m/s] and deflection z [m]."""
        return ep_rates(self._pv, v, z)[0], self._s2

    def friction_force(self, v: float, z: float) -> float:
        """F = σ0 z + σ1 ż + σ2 v [N] (:func:`frictionlib.friction.ep_force`)."""
        pv = self._pv
        p, s2 = self.rates(v, z)
        return pv[_EP_S0] * z + pv[_EP_S0 + 1] * (v - p * z) + s2 * v

    def acceleration(self, v: float, z: float, f: float) -> float:
        """dv/dt [m/s²] under the force f [N]."""
        return (f - self.friction_force(v, z)) * self.inv_m

    def alpha(self, v: float, z: float) -> float:
        """α(z, v) ∈ [0, 1] (:func:`frictionlib.friction.ep_alpha`), scalar."""
        return ep_rates(self._pv, v, z)[1]

    def substep(self, x: float, v: float, z: float, f: float,
                h: float) -> tuple[float, float, float]:
        """One step of length h [s] (:func:`ep_substep`: event refinement included)."""
        return ep_substep(self._pv, x, v, z, f, h, (), self._work)

    def substeps_for(self, dt: float) -> int:
        """Number of equal sub-steps used to cover a step of dt [s]."""
        return _substeps(dt, self.max_substep)

    def step(self, x: float, v: float, z: float, f: float, dt: float) -> tuple[float, float, float]:
        """Advance (x [m], v [m/s], z [m]) by dt [s] under the constant force f [N]."""
        n = self.substeps_for(dt)
        h = dt / n
        pv, work = self._pv, self._work
        for _ in range(n):
            x, v, z = ep_substep(pv, x, v, z, f, h, (), work)
        return x, v, z


# -- generalized Maxwell-slip -----------------------------------------------------------------

# GMS vector (GMSPlant.kernel_vector): 1/m, N, F_C, F_S − F_C, 1/v_s, δ, C, σ2, 1 − slip
# tolerance, then (k_i, α_i/k_i, c_i) per block from _GMS_BLOCKS.
_GMS_BLOCKS = 9


@shared
def gms_stribeck(pv: Sequence[float], v: float) -> float:
    """The Stribeck curve s(v) = F_C + (F_S − F_C) e^{−|v/v_s|^δ} [N] of a GMS vector."""
    r = abs(v * pv[4])
    delta = pv[5]
    return pv[2] + pv[3] * math.exp(-(r * r if delta == 2.0 else r ** delta))


@shared
def gms_friction_force(pv: Sequence[float], v: float,
                       z: Sequence[float] | NDArray[np.float64]) -> float:
    """F = Σ (k_i z_i + c_i ż_i) + σ2 v [N] of the blocks' deflections z [m] at v [m/s]."""
    nb = int(pv[1])
    C, keep = pv[6], pv[8]
    s = gms_stribeck(pv, v)
    sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    F = pv[7] * v
    for i in range(nb):
        k, ak, c = pv[_GMS_BLOCKS + 3 * i], pv[_GMS_BLOCKS + 3 * i + 1], pv[_GMS_BLOCKS + 3 * i + 2]
        zi = z[i]
        if sg * zi >= ak * s * keep:       # slipping: k ż = C (α sgn v − k z/s)
            F += k * zi + c * C * (ak * sg - zi / s)
        else:
            F += k * zi + c * v
    return F


@shared
def _gms_frozen(pv: Sequence[float], x: float, v: float, z: Sequence[float], f: float, h: float,
                new: MutableSequence[float],
                mode: MutableSequence[float]) -> tuple[float, float, float, float]:
    """The step with modes, s and sgn frozen; the new deflections go to ``new``; returns
    (x, v, the sign the held forces assumed (0: none), v_mid).

    Each block is, for the whole step, one of: *relaxing* (beyond its threshold in the
    direction of motion: the slip law's exact exponential), *riding* (on its threshold, or
    reaching it within the step at the predicted speed |v_mid| h: it ends on the threshold of
    the final velocity — the sliding mode of the stick/slip switch; its force over the step
    is the mean of start and end and its damping that of its actual motion, not c_i v) or
    *sticking* (ż_i = v: part of the exact 2×2 step; stopped at its threshold if it gets there
    after all).
    """
    nb = int(pv[1])
    C, s2, keep, inv_m = pv[6], pv[7], pv[8], pv[0]
    # predictor: the friction force at the start
    v_mid = v + 0.5 * h * (f - gms_friction_force(pv, v, z)) * inv_m
    s = gms_stribeck(pv, v_mid)
    sg = 1.0 if v_mid > 0.0 else (-1.0 if v_mid < 0.0 else 0.0)
    rate_h = C / s * h
    decay = math.exp(-rate_h)
    mean = -math.expm1(-rate_h) / rate_h          # (1/h) ∫₀ʰ e^{−rate t} dt
    reach = abs(v_mid) * h
    inv_h = 1.0 / h
    K = W = F_held = 0.0
    D = s2
    n_stuck = 0
    for i in range(nb):
        k, ak, c = pv[_GMS_BLOCKS + 3 * i], pv[_GMS_BLOCKS + 3 * i + 1], pv[_GMS_BLOCKS + 3 * i + 2]
        zi = z[i]
        ahead = sg * zi        # deflection in the direction of motion [m]
        limit = ak * s
        if ahead * keep > limit:                              # relaxing
            z_eq = sg * limit
            z_h = z_eq + (zi - z_eq) * decay
            F_held += k * (z_eq + (zi - z_eq) * mean) + c * (z_h - zi) * inv_h
            new[i] = z_h
            mode[i] = 0.0
        elif sg != 0.0 and ahead + reach >= limit * keep:     # riding
            z_h = sg * limit
            F_held += 0.5 * k * (zi + z_h) + c * (z_h - zi) * inv_h
            mode[i] = 1.0
        else:                                                 # sticking
            K += k
            D += c
            W += k * zi
            mode[i] = 2.0
            n_stuck += 1
    drive = f - F_held
    if K > 0.0:
        # m v' = drive − W − D v, W' = K v: exact, about the equilibrium v = 0, W = drive
        half_trace = -0.5 * D * inv_m
        c0, c1 = expm_coeffs(half_trace, half_trace * half_trace - K * inv_m, h)
        dW = W - drive
        v_h = c0 * v + c1 * (-D * inv_m * v - inv_m * dW)
        dx = (c1 * K * v + (c0 - 1.0) * dW) / K
    elif D > 0.0:
        v_eq = drive / D
        lam = D * inv_m
        v_h = v_eq + (v - v_eq) * math.exp(-lam * h)
        dx = v_eq * h + (v - v_eq) * (-math.expm1(-lam * h)) / lam
    else:
        acc = drive * inv_m
        v_h = v + acc * h
        dx = v * h + 0.5 * acc * h * h
    if -VELOCITY_FLUSH < v_h < VELOCITY_FLUSH:
        v_h = 0.0
    s_end = gms_stribeck(pv, v_h)
    for i in range(nb):
        ak = pv[_GMS_BLOCKS + 3 * i + 1]
        if mode[i] == 1.0:
            new[i] = sg * ak * s_end
        elif mode[i] == 2.0:
            zi = z[i] + dx
            limit = ak * s_end
            if dx > 0.0 and zi > limit:
                zi = limit
            elif dx < 0.0 and zi < -limit:
                zi = -limit
            new[i] = zi
    return x + dx, v_h, (sg if n_stuck < nb else 0.0), v_mid


@shared
def largest_magnitude(z: Sequence[float] | NDArray[np.float64]) -> float:
    """max |z_i| as ``np.abs(z).max()`` gives it (NaN if any entry is NaN)."""
    m = 0.0
    for zi in z:
        a = abs(zi)
        if a > m or a != a:
            m = a
            if a != a:
                break
    return m


@shared
def gms_advance(pv: Sequence[float], x: float, v: float, f: float, h: float,
                zs: MutableSequence[float], stack: MutableSequence[float],
                new: MutableSequence[float], mode: MutableSequence[float]) -> tuple[float, float]:
    """One sub-step of length h [s] of the cart with GMS friction; the blocks ``zs`` in place.

    If the predicted v_mid is against v, or blocks held a force in the direction of v_mid
    and the velocity ends the other way, the step is done again as two halves (down to
    :data:`EVENT_STEP`): the reversal is located instead of carried through. ``stack`` holds
    :data:`EVENT_STACK` floats, ``new`` and ``mode`` N each (scratch). Returns (x, v).
    """
    nb = int(pv[1])
    stack[0] = h
    top = 1
    while top > 0:
        top -= 1
        h = stack[top]
        x1, v1, sg, v_mid = _gms_frozen(pv, x, v, zs, f, h, new, mode)
        if h > 2.0 * EVENT_STEP and (v * v_mid < 0.0 or (sg != 0.0 and v1 * sg < 0.0)):
            stack[top] = 0.5 * h
            stack[top + 1] = 0.5 * h
            top += 2
        else:
            x, v = x1, v1
            for i in range(nb):
                zs[i] = new[i]
    return x, v


@shared
def gms_substep(pv: Sequence[float], x: float, v: float, z: float, f: float, h: float,
                zs: MutableSequence[float],
                work: MutableSequence[float]) -> tuple[float, float, float]:
    """:func:`gms_advance` with the plant-kernel signature: ``work`` holds the stack, then the
    N new deflections and the N modes; returns (x, v, max |z_i|), the last what the
    divergence test bounds."""
    nb = int(pv[1])
    x, v = gms_advance(pv, x, v, f, h, zs, work[:EVENT_STACK],
                       work[EVENT_STACK:EVENT_STACK + nb],
                       work[EVENT_STACK + nb:EVENT_STACK + 2 * nb])
    return x, v, largest_magnitude(zs)


#: The compiled engine's kernel of :class:`GMSPlant`.
GMS_KERNEL = PlantKernel("gms", gms_substep)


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

    kernel = GMS_KERNEL
    kernels = (GMS_KERNEL,)

    def __init__(self, friction: GMS | None = None, cart: Cart | None = None,
                 max_substep: float = DEFAULT_MAX_SUBSTEP) -> None:
        friction = GMS() if friction is None else friction
        if not isinstance(friction, GMS):
            raise ValueError(f"GMSPlant: friction {friction!r} is not a GMS model")
        cart, self.max_substep = _check_args("GMSPlant", cart, max_substep)
        self.friction = friction
        self.m = cart.m
        self.inv_m = 1.0 / cart.m
        g = friction
        self.n_blocks = len(g.stiffness)
        pv = [self.inv_m, float(self.n_blocks), g.Fc, g.Fs - g.Fc, 1.0 / g.vs, g.delta, g.C,
              g.sigma2, 1.0 - fr.GMS_SLIP_TOLERANCE]
        for k, a, c in zip(g.stiffness, g.alpha, g.damping):
            pv += [k, a / k, c]   # per block: k_i, α_i/k_i (threshold per newton of s), c_i
        self._pv = tuple(pv)
        self._stack = [0.0] * EVENT_STACK
        self._new = [0.0] * self.n_blocks
        self._mode = [0.0] * self.n_blocks

    def kernel_vector(self) -> list[float]:
        """The constants of this plant's sub-step law (what the compiled engine is given)."""
        return list(self._pv)

    def friction_force(self, v: float, z: Sequence[float] | NDArray[np.float64]) -> float:
        """F = Σ (k_i z_i + c_i ż_i) + σ2 v [N] (:func:`frictionlib.friction.gms_force`)."""
        return gms_friction_force(self._pv, v, z)

    def acceleration(self, v: float, z: Sequence[float] | NDArray[np.float64], f: float) -> float:
        """dv/dt [m/s²] under the force f [N]."""
        return (f - self.friction_force(v, z)) * self.inv_m

    def _blocks(self, z: Sequence[float] | NDArray[np.float64]) -> list[float]:
        blocks = [float(zi) for zi in z]
        if len(blocks) != self.n_blocks:
            raise ValueError(f"GMSPlant.step: z has {len(blocks)} entries for "
                             f"{self.n_blocks} blocks")
        return blocks

    def substep(self, x: float, v: float, z: Sequence[float] | NDArray[np.float64], f: float,
                h: float) -> tuple[float, float, list[float]]:
        """One step of length h [s] (z a sequence of N deflections; returns a new list)."""
        blocks = self._blocks(z)
        x, v = gms_advance(self._pv, x, v, f, h, blocks, self._stack, self._new, self._mode)
        return x, v, blocks

    def substeps_for(self, dt: float) -> int:
        """Number of equal sub-steps used to cover a step of dt [s]."""
        return _substeps(dt, self.max_substep)

    def step(self, x: float, v: float, z: Sequence[float] | NDArray[np.float64], f: float,
             dt: float) -> tuple[float, float, NDArray[np.float64]]:
        """Advance (x [m], v [m/s], z [N-vector, m]) by dt [s] under the constant force f [N].

        Returns a new array for z (records may keep the old one).
        """
        n = self.substeps_for(dt)
        h = dt / n
        blocks = self._blocks(z)
        pv, stack, new, mode = self._pv, self._stack, self._new, self._mode
        for _ in range(n):
            x, v = gms_advance(pv, x, v, f, h, blocks, stack, new, mode)
        return x, v, np.array(blocks)


#: Any of the plant integrators :func:`make_plant` builds (for type hints).
AnyPlant: TypeAlias = Plant | ElastoPlasticPlant | GMSPlant | RipplePlant | CompliantPlant


def make_plant(friction: fr.FrictionModel, cart: Cart | None = None,
               max_substep: float = DEFAULT_MAX_SUBSTEP,
               rig: Rig | None = None) -> AnyPlant:
    """The plant integrator for a friction model (what :func:`frictionlib.simulate` uses).

    Parameters
    ----------
    friction : LuGre, DirectionalLuGre, ElastoPlastic, GMS
        One model (one scenario); LuGre and DirectionalLuGre go to
        :class:`~frictionlib.plant.Plant`.
    cart : Cart, optional
    max_substep : float
        Longest sub-step [s].
    rig : Rig, optional
        What the real apparatus adds: a ``transmission`` gives a
        :class:`~frictionlib.plant_rig.CompliantPlant`, a ``ripple`` alone a
        :class:`~frictionlib.plant_rig.RipplePlant` (both need a LuGre or DirectionalLuGre
        model); the delay, the amplifier and the encoder faults act outside the plant.

    Returns
    -------
    Plant, ElastoPlasticPlant, GMSPlant, RipplePlant or CompliantPlant

    Examples
    --------
    >>> type(make_plant(LuGre())).__name__, type(make_plant(GMS())).__name__
    ('Plant', 'GMSPlant')
    >>> from frictionlib.params import Rig, Transmission
    >>> type(make_plant(LuGre(), rig=Rig(transmission=Transmission()))).__name__
    'CompliantPlant'
    """
    if rig is not None and rig.transmission is not None:
        # these two take LuGre or DirectionalLuGre and say so (ValueError) for another model
        return CompliantPlant(friction, rig.transmission, cart,  # type: ignore[arg-type]
                              max_substep, rig.ripple)
    if rig is not None and rig.ripple is not None:
        return RipplePlant(friction, rig.ripple, cart, max_substep)  # type: ignore[arg-type]
    if isinstance(friction, (LuGre, DirectionalLuGre)):
        return Plant(friction, cart, max_substep)
    if isinstance(friction, ElastoPlastic):
        return ElastoPlasticPlant(friction, cart, max_substep)
    if isinstance(friction, GMS):
        return GMSPlant(friction, cart, max_substep)
    raise ValueError(f"make_plant: friction {friction!r}: expected one of "
                     f"{', '.join(k.__name__ for k in FRICTION_MODELS)}")
