"""Plants that are not the model: friction that varies along the track, a compliant belt.

Same stepping interface as :class:`frictionlib.plant.Plant` — ``step(x, v, z, f, dt)``,
``substep``, ``substeps_for``, ``kernel_vector`` — and the same rule for the stiff bristle
states: each sub-step freezes p(v) (and the ripple's factors, and the belt force) at a
predicted midpoint and advances every bristle by the exact 2×2 step
(:func:`frictionlib.plant.frozen_step`), so it is stable at any velocity.
:func:`frictionlib.plant_models.make_plant` builds them from a :class:`~frictionlib.params.Rig`.

- :class:`RipplePlant`: LuGre (symmetric or directional, any δ) whose F_C, F_S and σ0 vary
  with position as :class:`~frictionlib.params.Ripple` says, frozen over a sub-step at the
  predicted midpoint position x + (h/2) v.
- :class:`CompliantPlant`: motor and cart joined by a belt
  (:class:`~frictionlib.params.Transmission`), friction at either or both. The belt force
  k_b (x_m − x) + c_b (ẋ_m − ẋ) is evaluated at the midpoint predicted from the exact
  accelerations at the start and held over the sub-step, while each side's (v, z) is
  advanced exactly; that is second order, and stable for ω_b h < 2 with any positive belt
  damping, so the sub-step is also kept below 0.2/ω_b (ω_b = 2π f_r).

Both are the readable reference; their laws (:func:`ripple_substep`,
:func:`compliant_substep`) are what the compiled engine runs, compiled from the same
source, and ``tests/test_plant_rig.py`` checks both engines agree and that each plant follows
scipy's Radau.
"""

from __future__ import annotations

import math
from collections.abc import MutableSequence, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import friction as fr
from .kernelspec import PlantKernel, shared
from .params import Cart, DirectionalLuGre, LuGre, Ripple, Transmission
from .plant import (
    DEFAULT_MAX_SUBSTEP,
    MV_LEN,
    MV_NEG,
    MV_POS,
    Plant,
    frozen_step,
    model_vector,
)

__all__ = ["RipplePlant", "CompliantPlant", "ripple_substep", "compliant_substep",
           "scaled_rates", "RIPPLE_KERNEL", "COMPLIANT_KERNEL", "BELT_STEP"]

#: Longest sub-step of a compliant plant as a fraction of the belt's period/2π: ω_b h ≤ 0.2.
BELT_STEP = 0.2


def _check(owner: str, friction: object, cart: Cart | None,
           max_substep: float) -> tuple[Cart, float]:
    if not isinstance(friction, (LuGre, DirectionalLuGre)):
        raise ValueError(f"{owner}: friction {friction!r}: a ripple or a transmission needs a "
                         "LuGre or DirectionalLuGre plant friction")
    cart = Cart() if cart is None else cart
    if not isinstance(cart, Cart):
        raise ValueError(f"{owner}: cart = {cart!r} is not a Cart")
    if isinstance(max_substep, bool) or not (isinstance(max_substep, (int, float))
                                             and math.isfinite(max_substep) and max_substep > 0):
        raise ValueError(f"{owner}.max_substep = {max_substep!r}: must be > 0 s")
    return cart, float(max_substep)


def _generic_vector(friction: LuGre | DirectionalLuGre, cart: Cart) -> list[float]:
    """The model vector of a friction model in its generic mode (never the fused one)."""
    fv = model_vector(Plant(friction, cart))
    if fv[0] == 0.0:  # symmetric δ = 2: the generic symmetric arithmetic, v/v_s
        fv[0] = 1.0
    return fv


def _ripple_vector(ripple: Ripple | None) -> list[float]:
    """(a_C, a_S, a_0, 2π/period, phase) of a sine ripple (zeros for none)."""
    if ripple is None:
        return [0.0, 0.0, 0.0, 0.0, 0.0]
    return [ripple.fc_amplitude, ripple.fs_amplitude, ripple.sigma0_amplitude,
            2.0 * math.pi / ripple.period, ripple.phase]


@shared
def scaled_rates(fv: Sequence[float], kc: float, ks: float, k0: float,
                 v: float) -> tuple[float, float]:
    """p(v) [1/s] and σ2 [N·s/m] of a model vector (generic mode) with F_C, F_S, σ0 scaled.

    ``kc``, ``ks``, ``k0``: the factors of F_C, F_S and σ0 (1, 1, 1: :func:`lugre_rates`'s
    generic value).
    """
    o = MV_POS if (fv[0] == 1.0 or v >= 0.0) else MV_NEG
    fc = fv[o] * kc
    d_f = (fv[o] + fv[o + 1]) * ks - fc
    ratio = v / fv[o + 2]
    if fv[1] != 0.0:
        shape = ratio * ratio
    else:
        shape = abs(ratio) ** fv[o + 5]
    return abs(v) * fv[2] * k0 / (fc + d_f * math.exp(-shape)), fv[o + 4]


@shared
def _ripple_factors(rv: Sequence[float], x: float) -> tuple[float, float, float]:
    """(k_C, k_S, k_0) of a sine ripple vector ``rv`` (:func:`_ripple_vector`) at x [m]."""
    s = math.sin(rv[3] * x + rv[4])
    return 1.0 + rv[0] * s, 1.0 + rv[1] * s, 1.0 + rv[2] * s


@shared
def scaled_substep(fv: Sequence[float], inv_m: float, kc: float, ks: float, k0: float, x: float,
                   v: float, z: float, f: float, h: float) -> tuple[float, float, float]:
    """LuGre's sub-step (:func:`frictionlib.plant.lugre_substep`) with F_C, F_S, σ0 scaled."""
    s0, s1 = fv[2] * k0, fv[3]
    p, s2 = scaled_rates(fv, kc, ks, k0, v)
    v_mid = v + 0.5 * h * ((f - s0 * z - s1 * (v - p * z) - s2 * v) * inv_m)
    p, s2 = scaled_rates(fv, kc, ks, k0, v_mid)
    return frozen_step(s0, s1, inv_m, x, v, z, f, h, p, s2)


@shared
def ripple_substep(pv: Sequence[float], x: float, v: float, z: float, f: float, h: float,
                   zs: Sequence[float], work: Sequence[float]) -> tuple[float, float, float]:
    """One sub-step of length h [s] of the cart with LuGre friction rippling along x.

    ``pv`` = the model vector (generic mode), 1/m [1/kg], the sine ripple's vector
    (a_C, a_S, a_0, 2π/period, phase). The factors are frozen at x + (h/2) v.
    """
    kc, ks, k0 = _ripple_factors(pv[MV_LEN + 1:MV_LEN + 6], x + 0.5 * h * v)
    return scaled_substep(pv, pv[MV_LEN], kc, ks, k0, x, v, z, f, h)


#: The compiled engine's kernel of :class:`RipplePlant`.
RIPPLE_KERNEL = PlantKernel("lugre_ripple", ripple_substep)


def _substeps(dt: float, max_substep: float) -> int:
    return max(1, math.ceil(dt / max_substep - 1e-9))


class RipplePlant:
    """Cart + LuGre friction whose F_C, F_S (and σ0) vary along the track, one scenario.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre
        The nominal model (the ripple's factors multiply its levels in each direction).
    ripple : Ripple
        The variation; a ``profile`` function runs only in the Python engine.
    cart : Cart, optional
    max_substep : float
        Longest sub-step [s].

    Examples
    --------
    2.1 N held for 50 ms from rest: above F_S where the ripple lowers it by 10 % (F_S(x) =
    1.94 N a quarter period before x = 0), below where it raises it (2.37 N a quarter period
    after): the cart slides at the first place and is held at the second (v [mm/s]).

    >>> ripple = Ripple(fc_amplitude=0.1, fs_amplitude=0.1, period=0.05)
    >>> [round(RipplePlant(LuGre(), ripple).step(x0, 0.0, 0.0, 2.1, 0.05)[1] * 1e3, 1)
    ...  for x0 in (-0.0125, 0.0125)]
    [8.3, -0.1]
    """

    kernels = (RIPPLE_KERNEL,)
    kernel = RIPPLE_KERNEL

    def __init__(self, friction: LuGre | DirectionalLuGre, ripple: Ripple, cart: Cart | None = None,
                 max_substep: float = DEFAULT_MAX_SUBSTEP) -> None:
        cart, self.max_substep = _check("RipplePlant", friction, cart, max_substep)
        if not isinstance(ripple, Ripple):
            raise ValueError(f"RipplePlant: ripple = {ripple!r} is not a Ripple")
        ripple.check(friction)
        self.friction, self.ripple = friction, ripple
        self.inv_m = 1.0 / cart.m
        self._fv = _generic_vector(friction, cart)
        self._pv = tuple(self._fv + [self.inv_m] + _ripple_vector(ripple))
        self.compiled = ripple.profile is None

    def kernel_vector(self) -> list[float]:
        """The constants of this plant's sub-step law (what the compiled engine is given)."""
        return list(self._pv)

    def substeps_for(self, dt: float) -> int:
        """Number of equal sub-steps used to cover a step of dt [s]."""
        return _substeps(dt, self.max_substep)

    def substep(self, x: float, v: float, z: float, f: float,
                h: float) -> tuple[float, float, float]:
        """One step of length h [s] (:func:`ripple_substep`, or the profile's factors)."""
        if self.ripple.profile is None:
            return ripple_substep(self._pv, x, v, z, f, h, (), ())
        kc, ks, k0 = (float(k) for k in self.ripple.profile(x + 0.5 * h * v))
        return scaled_substep(self._pv, self.inv_m, kc, ks, k0, x, v, z, f, h)

    def step(self, x: float, v: float, z: float, f: float, dt: float) -> tuple[float, float, float]:
        """Advance (x [m], v [m/s], z [m]) by dt [s] under the constant force f [N]."""
        n = self.substeps_for(dt)
        h = dt / n
        for _ in range(n):
            x, v, z = self.substep(x, v, z, f, h)
        return x, v, z

    def recorded(self, x: NDArray[np.float64], v: NDArray[np.float64],
                 z: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """The record's z [m] and F = σ0(x) z + σ1 (v − p(v, x) z) + σ2 v [N] (arrays)."""
        return {"z": z, "F": _rippled_force(self.friction, self.ripple, x, v, z)}


def _rippled_force(friction: LuGre | DirectionalLuGre, ripple: Ripple, x: ArrayLike, v: ArrayLike,
                   z: ArrayLike) -> NDArray[np.float64]:
    kc, ks, k0 = (np.broadcast_to(np.asarray(k, dtype=float), np.shape(x))
                  for k in ripple.factors(x))
    v = np.asarray(v, dtype=float)
    out = np.empty(np.shape(v))
    for sign, where in ((1, v >= 0.0), (-1, v < 0.0)):
        m = friction.for_direction(sign)
        fc = m.Fc * kc[where]
        d_f = m.Fs * ks[where] - fc
        vv = v[where]
        g = (fc + d_f * np.exp(-np.abs(vv / m.vs) ** m.delta)) / (m.sigma0 * k0[where])
        p = np.abs(vv) / g
        zz = np.asarray(z, dtype=float)[where]
        out[where] = m.sigma0 * k0[where] * zz + m.sigma1 * (vv - p * zz) + m.sigma2 * vv
    return out


# -- the compliant transmission ----------------------------------------------------------------

# Compliant vector (CompliantPlant.kernel_vector): 1/m_m, 1/m_c, k_b, c_b, friction at the
# motor, friction at the cart, then the cart's model vector (_CV_CART), the motor's
# (_CV_MOTOR), the sine ripple's vector (_CV_RIPPLE; zeros without one).
_CV_CART = 6
_CV_MOTOR = _CV_CART + MV_LEN
_CV_RIPPLE = _CV_MOTOR + MV_LEN


@shared
def _side_force(fv: Sequence[float], kc: float, ks: float, k0: float, v: float,
                z: float) -> float:
    """The friction force [N] of one side at the start of a sub-step (and its p, σ2)."""
    p, s2 = scaled_rates(fv, kc, ks, k0, v)
    return fv[2] * k0 * z + fv[3] * (v - p * z) + s2 * v


@shared
def _side_step(has_friction: float, fv: Sequence[float], kc: float, ks: float, k0: float,
               inv_m: float, x: float, v: float, z: float, f: float, h: float,
               v_mid: float) -> tuple[float, float, float]:
    """One side's exact step under the held force f [N]: LuGre's frozen step, or a bare mass."""
    if has_friction == 0.0:
        a = f * inv_m
        return x + v * h + 0.5 * a * h * h, v + a * h, 0.0
    p, s2 = scaled_rates(fv, kc, ks, k0, v_mid)
    return frozen_step(fv[2] * k0, fv[3], inv_m, x, v, z, f, h, p, s2)


@shared
def compliant_substep(pv: Sequence[float], x: float, v: float, z: float, f: float, h: float,
                      zs: MutableSequence[float],
                      work: Sequence[float]) -> tuple[float, float, float]:
    """One sub-step of length h [s] of motor and cart joined by a belt; ``zs`` = (x_m, v_m, z_m).

    The motor force f [N] acts on the motor. The belt force at the midpoint predicted from
    the exact accelerations at the start is held over the sub-step; each side's (x, v, z) is
    advanced by its exact frozen step. Returns the cart's (x, v, z); the motor's states in
    ``zs`` (in place).
    """
    inv_mm, inv_mc, k_b, c_b = pv[0], pv[1], pv[2], pv[3]
    has_m, has_c = pv[4], pv[5]
    cart, motor, rv = pv[_CV_CART:_CV_MOTOR], pv[_CV_MOTOR:_CV_RIPPLE], pv[_CV_RIPPLE:]
    xm, vm, zm = zs[0], zs[1], zs[2]
    kc, ks, k0 = _ripple_factors(rv, x + 0.5 * h * v)
    kcm, ksm, k0m = _ripple_factors(rv, xm + 0.5 * h * vm)
    belt = k_b * (xm - x) + c_b * (vm - v)
    f_c = _side_force(cart, kc, ks, k0, v, z) if has_c != 0.0 else 0.0
    f_m = _side_force(motor, kcm, ksm, k0m, vm, zm) if has_m != 0.0 else 0.0
    v_mid = v + 0.5 * h * (belt - f_c) * inv_mc
    vm_mid = vm + 0.5 * h * (f - belt - f_m) * inv_mm
    belt = k_b * ((xm + 0.5 * h * vm) - (x + 0.5 * h * v)) + c_b * (vm_mid - v_mid)
    x, v, z = _side_step(has_c, cart, kc, ks, k0, inv_mc, x, v, z, belt, h, v_mid)
    xm, vm, zm = _side_step(has_m, motor, kcm, ksm, k0m, inv_mm, xm, vm, zm, f - belt, h,
                            vm_mid)
    zs[0] = xm
    zs[1] = vm
    zs[2] = zm
    return x, v, z


#: The compiled engine's kernel of :class:`CompliantPlant`.
COMPLIANT_KERNEL = PlantKernel("compliant", compliant_substep)


class CompliantPlant:
    """Motor and cart joined by a compliant belt, friction at either or both, one scenario.

    State in the loop: (x, v, z) of the cart, and as the plant's further state the motor's
    position x_m [m], velocity v_m [m/s] and bristle deflection z_m [m]; the Python loop holds
    them as ``z = [z, x_m, v_m, z_m]`` (the records' z column is the cart's, the motor's go to
    ``x_motor``, ``v_motor``, ``z_motor``). The encoder reads the side the transmission says.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre
        The plant's friction: a share ``transmission.motor_friction_share`` of it acts at the
        motor (``scaled``), the rest at the cart.
    transmission : Transmission
    cart : Cart, optional
        Its mass is m_m + m_c.
    max_substep : float
        Longest sub-step [s] (also kept below :data:`BELT_STEP`/ω_b).
    ripple : Ripple, optional
        Friction varying along the track, on both sides (a sine only).

    Examples
    --------
    A 1 N push on the motor side, below break-away: the belt stretches by the force over its
    stiffness (1 N / 3.3·10⁵ N/m = 3 µm) once the cart's bristles hold it.

    >>> plant = CompliantPlant(LuGre(), Transmission())
    >>> x, v, z = plant.step(0.0, 0.0, plant.initial_state(0.0, 0.0, 0.0), 1.0, 0.5)
    >>> round(float(z[1] - x) * 1e6, 2)      # x_m − x [µm]
    3.03
    """

    kernels = (COMPLIANT_KERNEL,)
    kernel = COMPLIANT_KERNEL
    #: Record columns of the motor's states, after COLUMNS.
    extra_columns = ("x_motor", "v_motor", "z_motor")

    def __init__(self, friction: LuGre | DirectionalLuGre, transmission: Transmission,
                 cart: Cart | None = None, max_substep: float = DEFAULT_MAX_SUBSTEP,
                 ripple: Ripple | None = None) -> None:
        cart, max_substep = _check("CompliantPlant", friction, cart, max_substep)
        if not isinstance(transmission, Transmission):
            raise ValueError(f"CompliantPlant: transmission = {transmission!r} is not a "
                             "Transmission")
        m_c = transmission.cart_mass(cart)
        omega = 2.0 * math.pi * transmission.resonance(cart)
        self.max_substep = min(max_substep, BELT_STEP / omega)
        self.friction, self.transmission, self.ripple = friction, transmission, ripple
        if ripple is not None:
            if not isinstance(ripple, Ripple) or ripple.profile is not None:
                raise ValueError(f"CompliantPlant: ripple = {ripple!r}: a sine Ripple (a "
                                 "profile function is not supported with a transmission)")
            ripple.check(friction)
        share = transmission.motor_friction_share
        self.motor_friction = friction.scaled(share) if share > 0.0 else None
        self.cart_friction = friction.scaled(1.0 - share) if share < 1.0 else None
        self.inv_m = 1.0 / m_c
        mv = [0.0] * MV_LEN
        self._pv = tuple(
            [1.0 / transmission.motor_mass, 1.0 / m_c, transmission.stiffness,
             transmission.damping, float(self.motor_friction is not None),
             float(self.cart_friction is not None)]
            + (_generic_vector(self.cart_friction, cart) if self.cart_friction else mv)
            + (_generic_vector(self.motor_friction, cart) if self.motor_friction else mv)
            + _ripple_vector(ripple))
        self.compiled = True
        self.encoder_index = 0 if transmission.encoder == "motor" else -1

    def kernel_vector(self) -> list[float]:
        """The constants of this plant's sub-step law (what the compiled engine is given)."""
        return list(self._pv)

    def initial_state(self, x0: float, v0: float, z0: float) -> NDArray[np.float64]:
        """The Python loop's z for a start at (x0, v0, z0): [z0, x_m = x0, v_m = v0, z_m = 0]."""
        return np.array([z0 if self.cart_friction is not None else 0.0, x0, v0, 0.0])

    def kernel_states(self, x0: float, v0: float, z0: float) -> tuple[float, list[float]]:
        """The kernel's z and further states (x_m, v_m, z_m) at the start."""
        return (z0 if self.cart_friction is not None else 0.0), [x0, v0, 0.0]

    def substeps_for(self, dt: float) -> int:
        """Number of equal sub-steps used to cover a step of dt [s]."""
        return _substeps(dt, self.max_substep)

    def step(self, x: float, v: float, z: Sequence[float] | NDArray[np.float64], f: float,
             dt: float) -> tuple[float, float, NDArray[np.float64]]:
        """Advance the cart's (x, v) and the state z = [z, x_m, v_m, z_m] by dt [s] under the
        motor force f [N]; returns a new array for z."""
        n = self.substeps_for(dt)
        h = dt / n
        zs = [float(z[1]), float(z[2]), float(z[3])]
        zc = float(z[0])
        pv = self._pv
        for _ in range(n):
            x, v, zc = compliant_substep(pv, x, v, zc, f, h, zs, ())
        return x, v, np.array([zc, *zs])

    def encoder_position(self, x: float, z: Sequence[float] | NDArray[np.float64]) -> float:
        """The position the encoder reads [m]: the motor's pulley or the cart."""
        return float(z[1]) if self.encoder_index == 0 else x

    def deflection(self, z: Sequence[float] | NDArray[np.float64]) -> float:
        """The cart's bristle deflection [m] (what the divergence test bounds)."""
        return float(z[0])

    def recorded(self, x: NDArray[np.float64], v: NDArray[np.float64],
                 z: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """The record's z [m] and F [N] columns and the motor's columns from the state rows."""
        z = np.asarray(z, dtype=float)
        zc = z[:, 0]
        if self.cart_friction is None:
            force = np.zeros(len(zc))
        elif self.ripple is None:
            force = fr.friction_force(self.cart_friction, zc, v)
        else:
            force = _rippled_force(self.cart_friction, self.ripple, x, v, zc)
        return {"z": zc, "F": force, "x_motor": z[:, 1], "v_motor": z[:, 2], "z_motor": z[:, 3]}
