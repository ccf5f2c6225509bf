"""The servo cart with LuGre friction, eq. (5.1), and its stiff-stable integrator.

State (x, v, z): position [m], velocity [m/s], bristle deflection [m].

    dx/dt = v
    m dv/dt = f − σ0 z − σ1 (v − p(v) z) − σ2 v        (5.1), (4.1), (4.2)
    dz/dt = v − p(v) z,       p(v) = |v| / g(v)          (4.1), (7.24)

with f = K u plus any external force, held constant over a step.

The bristle state is stiff: p reaches |v| σ0/Fc ≈ 5·10⁴ s⁻¹ at 1 m/s. The
integrator freezes p (and the direction-dependent σ2) over a sub-step, which
makes the (v, z) system linear with constant input, and advances it by its
*exact* solution: the 2×2 matrix exponential in closed form, plus the exact
integral of v for x. The frozen matrix has trace < 0 and determinant
(σ0 + σ2 p)/m > 0 for every p ≥ 0, so each sub-step is stable for any
velocity and any step size (the fast mode decays as e^{−p h}, never
overshoots). p is frozen at its value at the sub-step's midpoint velocity,
predicted explicitly from the exact acceleration at the start,
``v_mid = v + (h/2)·dv/dt``: the scheme is second order in h away from
velocity reversals, where p(v) has a kink (measured in ``tests/test_plant.py``).
The prediction only chooses p ≥ 0, so it cannot make a step unstable; it
costs one exponential instead of the half-step solve of the obvious
predictor, and on the open-loop ramp it is three times more accurate
(0.55 µm against 1.59 µm at h = 0.1 ms, thanks to its second-order v_mid).

A :class:`Plant` is one scenario: its state is three Python floats and its
arithmetic uses ``math``. Many scenarios run side by side in the compiled
kernel of :mod:`frictionlib.simulation.kernel`, which repeats this arithmetic operation by
operation; call :func:`frictionlib.simulate_batch` for that, not the kernel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .kernelspec import PlantKernel, shared
from .params import Cart, DirectionalLuGre, LuGre

__all__ = ["Plant", "DEFAULT_MAX_SUBSTEP", "model_vector", "expm_coeffs", "frozen_step",
           "lugre_rates", "lugre_substep", "lugre_fused_substep", "LUGRE_KERNEL",
           "LUGRE_FUSED_KERNEL", "MV_LEN"]

#: Longest sub-step [s] of the plant integrator. The scheme is second order and
#: its error is largest at break-away, where the Stribeck drop amplifies it:
#: on the open-loop ramp u = 2t (3 s, 250 Hz) the max position error against
#: Radau is 6.9 µm at 0.4 ms, 2.0 µm at 0.2 ms and 0.55 µm at 0.1 ms.
#: 0.1 ms meets the 2 µm requirement with margin at half the 5 kHz period.
DEFAULT_MAX_SUBSTEP = 1e-4

# |q h²| below this uses the Taylor form of cosh/sinh: the truncation error
# (q h²)²/120 < 1e-18 and the direct forms would cancel catastrophically.
_TAYLOR_LIMIT = 1e-8


@shared
def expm_coeffs(s: float, q: float, h: float) -> tuple[float, float]:
    """c0, c1 with exp(M h) = c0 I + c1 M for a 2×2 M of eigenvalues s ± √q (h [s]).

    Examples
    --------
    A pure decay at 10 s⁻¹ (s = −10, q = 0): exp(M h) for h = 0.1 s.

    >>> c0, c1 = expm_coeffs(-10.0, 0.0, 0.1)
    >>> round(c0 + c1 * -10.0, 6)             # the eigenvalue's e^{−1}
    0.367879
    """
    qh2 = q * h * h
    if -_TAYLOR_LIMIT < qh2 < _TAYLOR_LIMIT:
        e = math.exp(s * h)
        c1 = e * h * (1.0 + qh2 / 6.0)
        return e * (1.0 + 0.5 * qh2) - s * c1, c1
    if q > 0.0:
        # Real eigenvalues: use e^{λ1 h}, e^{λ2 h} directly so that a very fast
        # mode underflows to 0 instead of forming e^{sh}·cosh(rh) = 0·∞.
        r = math.sqrt(q)
        e1 = math.exp((s + r) * h)
        e2 = math.exp((s - r) * h)
        c1 = (e1 - e2) / (2.0 * r)
        return 0.5 * (e1 + e2) - s * c1, c1
    w = math.sqrt(-q)
    e = math.exp(s * h)
    c1 = e * math.sin(w * h) / w
    return e * math.cos(w * h) - s * c1, c1


@shared
def frozen_step(s0: float, s1: float, inv_m: float, x: float, v: float, z: float, f: float,
                h: float, p: float, s2: float) -> tuple[float, float, float]:
    """The exact step of length h [s] of (x, v, z) with p [1/s] and σ2 [N·s/m] frozen.

    With p and σ2 frozen, eqs. (5.1), (4.1), (4.2) are linear in (v, z) with the constant
    input f [N]: advanced by the closed-form 2×2 matrix exponential about the equilibrium,
    and x by the exact integral of v. s0, s1 [N/m, N·s/m], inv_m = 1/m [1/kg].
    Returns the new (x [m], v [m/s], z [m]).
    """
    a11 = -(s1 + s2) * inv_m
    a12 = -(s0 - s1 * p) * inv_m
    a22 = -p
    det = (s0 + s2 * p) * inv_m
    half_diff = 0.5 * (a11 - a22)
    c0, c1 = expm_coeffs(0.5 * (a11 + a22), half_diff * half_diff + a12, h)
    z_eq = f * inv_m / det
    v_eq = p * z_eq
    dv = v - v_eq
    dz = z - z_eq
    dv_h = c0 * dv + c1 * (a11 * dv + a12 * dz)
    dz_h = c0 * dz + c1 * (dv + a22 * dz)
    x_h = x + v_eq * h + (a22 * (dv_h - dv) - a12 * (dz_h - dz)) / det
    return x_h, v_eq + dv_h, z_eq + dz_h


# Layout of a model vector (model_vector): mode (0 fused δ = 2 symmetric, 1 generic
# symmetric, 2 generic directional), quadratic flag, σ0, σ1, then per direction (positive at
# MV_POS, negative at MV_NEG): F_C, F_S − F_C, v_s, 1/v_s, σ2, δ.
MV_LEN = 16
MV_POS, MV_NEG = 4, 10


@shared
def lugre_rates(fv: Sequence[float], v: float) -> tuple[float, float]:
    """p(v) = |v|/g(v) [1/s] and σ2 [N·s/m] at v [m/s] from a model vector (:func:`model_vector`).

    g(v) = (F_C + (F_S − F_C) e^{−|v/v_s|^δ})/σ0 of eq. (4.3) (ERRATA E1), with the
    constants of the direction of v for a directional model. The fused mode (symmetric,
    δ = 2) computes v·(1/v_s), the others v/v_s, as the two Python paths always did.
    """
    if fv[0] == 0.0:
        r = v * fv[MV_POS + 3]
        return abs(v) * fv[2] / (fv[MV_POS] + fv[MV_POS + 1] * math.exp(-r * r)), fv[MV_POS + 4]
    o = MV_POS if (fv[0] == 1.0 or v >= 0.0) else MV_NEG
    ratio = v / fv[o + 2]
    if fv[1] != 0.0:
        shape = ratio * ratio
    else:
        shape = abs(ratio) ** fv[o + 5]
    return abs(v) * fv[2] / (fv[o] + fv[o + 1] * math.exp(-shape)), fv[o + 4]


@shared
def lugre_substep(pv: Sequence[float], x: float, v: float, z: float, f: float, h: float,
                  zs: Sequence[float], work: Sequence[float]) -> tuple[float, float, float]:
    """One sub-step of length h [s] of the cart with LuGre friction (the generic path).

    p frozen at the predicted midpoint v_mid = v + (h/2) dv/dt (the exact acceleration at
    the start), then :func:`frozen_step`. ``pv`` is the model vector followed by 1/m
    [1/kg] (:meth:`Plant.kernel_vector`); ``zs`` and ``work`` are unused (the plant-kernel
    signature, :class:`~frictionlib.kernelspec.PlantKernel`).
    """
    s0, s1, inv_m = pv[2], pv[3], pv[MV_LEN]
    p, s2 = lugre_rates(pv, v)
    v_mid = v + 0.5 * h * ((f - s0 * z - s1 * (v - p * z) - s2 * v) * inv_m)
    p, s2 = lugre_rates(pv, v_mid)
    return frozen_step(s0, s1, inv_m, x, v, z, f, h, p, s2)


@shared
def lugre_fused_substep(pv: Sequence[float], x: float, v: float, z: float, f: float, h: float,
                        zs: Sequence[float],
                        work: Sequence[float]) -> tuple[float, float, float]:
    """:func:`lugre_substep` for one symmetric model with δ = 2, constants folded (the hot path).

    ``pv`` = (σ0, σ2, F_C, F_S − F_C, 1/v_s, 1/m, m, −(σ1 + σ2)/m, σ0/m, σ1/m, σ2/m)
    (:meth:`Plant.kernel_vector`). The same scheme as the generic path; it agrees with it
    to rounding (``tests/test_plant.py``).
    """
    s0, s2, Fc, dF, inv_vs = pv[0], pv[1], pv[2], pv[3], pv[4]
    inv_m, m, a11, s0m, s1m, s2m = pv[5], pv[6], pv[7], pv[8], pv[9], pv[10]
    # predictor: v at h/2 from the exact acceleration at the start
    r = v * inv_vs
    p = abs(v) * s0 / (Fc + dF * math.exp(-r * r))
    v_mid = v + 0.5 * h * (f * inv_m - s0m * z - s1m * (v - p * z) - s2m * v)
    # the full step with p frozen at the midpoint
    r = v_mid * inv_vs
    p = abs(v_mid) * s0 / (Fc + dF * math.exp(-r * r))
    a12 = s1m * p - s0m
    stiffness = s0 + s2 * p  # m · det of the frozen matrix
    half_diff = 0.5 * (a11 + p)
    c0, c1 = expm_coeffs(0.5 * (a11 - p), half_diff * half_diff + a12, h)
    z_eq = f / stiffness
    v_eq = p * z_eq
    dv = v - v_eq
    dz = z - z_eq
    dv_h = c0 * dv + c1 * (a11 * dv + a12 * dz)
    dz_h = c0 * dz + c1 * (dv - p * dz)
    return (x + v_eq * h + (-p * (dv_h - dv) - a12 * (dz_h - dz)) * m / stiffness,
            v_eq + dv_h, z_eq + dz_h)


#: The compiled engine's kernels of :class:`Plant`: the generic sub-step and the fused one.
LUGRE_KERNEL = PlantKernel("lugre", lugre_substep)
LUGRE_FUSED_KERNEL = PlantKernel("lugre_fused", lugre_fused_substep)
_NO_STATE = ()


def _fused_vector(c: dict[str, float], inv_m: float) -> tuple[float, ...]:
    """The constants of :func:`lugre_fused_substep` (symmetric δ = 2 model, mass 1/inv_m)."""
    s0, s1, s2 = c["sigma0"], c["sigma1"], c["sigma2_pos"]
    return (s0, s2, c["Fc_pos"], c["Fs_pos"] - c["Fc_pos"], 1.0 / c["vs_pos"], inv_m,
            1.0 / inv_m, -(s1 + s2) * inv_m, s0 * inv_m, s1 * inv_m, s2 * inv_m)


def _friction_columns(friction: LuGre | DirectionalLuGre) -> tuple[dict[str, float], bool]:
    """Constants of one friction model as floats, per direction (``_pos``, ``_neg``)."""
    if isinstance(friction, (list, tuple)):
        raise ValueError(f"Plant: friction is a {type(friction).__name__} of "
                         f"{len(friction)} models; a Plant is one scenario with one LuGre or "
                         "DirectionalLuGre model (several scenarios: simulate_batch with a "
                         "list of plant_friction)")
    if not isinstance(friction, (LuGre, DirectionalLuGre)):
        raise ValueError(f"Plant: friction model {friction!r}: expected LuGre or "
                         "DirectionalLuGre (other models: plant_models.make_plant)")
    pos, neg = friction.for_direction(1), friction.for_direction(-1)
    cols = {"sigma0": float(friction.sigma0), "sigma1": float(friction.sigma1)}
    for n in ("Fc", "Fs", "vs", "sigma2", "delta"):
        cols[n + "_pos"] = float(getattr(pos, n))
        cols[n + "_neg"] = float(getattr(neg, n))
    return cols, pos == neg


class Plant:
    """Cart + LuGre friction integrator for one scenario.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre
        The plant's friction (default :class:`~frictionlib.params.LuGre`, the thesis's).
    cart : Cart
        Mass m [kg] (K and u_max are used by the simulator, not here).
    max_substep : float
        Longest sub-step of the integrator [s].

    Examples
    --------
    A constant 1 N, below the break-away force F_S = 2.15 N, for 1 ms from rest: the
    bristles deflect (presliding) and the cart creeps with them, in µm:

    >>> x, v, z = Plant().step(0.0, 0.0, 0.0, 1.0, 1e-3)
    >>> round(x * 1e6, 3), round(z * 1e6, 3)
    (0.23, 0.228)

    Held for 1 s, the bristles settle where σ0 z = f: 10 µm, and half that for a model
    with every force (σ0 too) doubled:

    >>> z_after = lambda model: Plant(model).step(0.0, 0.0, 0.0, 1.0, 1.0)[2]
    >>> round(z_after(LuGre()) * 1e6, 3), round(z_after(LuGre().scaled(2.0)) * 1e6, 3)
    (10.0, 5.0)

    Several scenarios side by side: :func:`frictionlib.simulate_batch`.
    """

    #: The compiled engine's kernels: the generic sub-step, and the fused one that an instance
    #: with one symmetric δ = 2 model uses (its ``kernel``).
    kernels = (LUGRE_KERNEL, LUGRE_FUSED_KERNEL)

    def __init__(self, friction: LuGre | DirectionalLuGre | None = None, cart: Cart | None = None,
                 max_substep: float = DEFAULT_MAX_SUBSTEP) -> None:
        friction = LuGre() if friction is None else friction
        cart = Cart() if cart is None else cart
        if not isinstance(cart, Cart):
            raise ValueError(f"Plant: cart = {cart!r} is not a Cart (one cart per Plant)")
        if isinstance(max_substep, bool) or not (isinstance(max_substep, (int, float))
                                                 and math.isfinite(max_substep)
                                                 and max_substep > 0):
            raise ValueError(f"Plant.max_substep = {max_substep!r}: must be > 0 s")
        self.max_substep = float(max_substep)
        self.inv_m = 1.0 / cart.m
        self.c, self.symmetric = _friction_columns(friction)
        c = self.c
        self._quadratic = c["delta_pos"] == 2.0 and c["delta_neg"] == 2.0
        self._fv = tuple(model_vector(self))
        self._generic = (*self._fv, self.inv_m)
        self._split: dict[float, tuple[int, float]] = {}
        if self.symmetric and self._quadratic:
            # The hot path: the same scheme with the constants folded (tests check that it
            # equals the generic path), bound to this instance.
            self.kernel = LUGRE_FUSED_KERNEL
            fused = _fused_vector(c, self.inv_m)
            self._pv: tuple[float, ...] = fused

            def substep(x: float, v: float, z: float, f: float,
                        h: float) -> tuple[float, float, float]:
                return lugre_fused_substep(fused, x, v, z, f, h, _NO_STATE, _NO_STATE)

            self.substep = substep  # type: ignore[method-assign]  # bound to this instance
            self.step = self._fused_step  # type: ignore[method-assign]
        else:
            self.kernel = LUGRE_KERNEL
            self._pv = self._generic

    def kernel_vector(self) -> list[float]:
        """The constants of this plant's sub-step law (what the compiled engine is given)."""
        return list(self._pv)

    # -- friction rates ------------------------------------------------------------------
    def rates(self, v: float) -> tuple[float, float]:
        """p(v) = |v|/g(v) [1/s] and the viscous σ2 [N·s/m] that apply at velocity v [m/s].

        g(v) = (F_C + (F_S − F_C) e^{−|v/v_s|^δ})/σ0 of eq. (4.3) (ERRATA E1), with the
        constants of the direction of v for a :class:`~frictionlib.params.DirectionalLuGre`
        (:func:`lugre_rates`).

        Examples
        --------
        >>> from frictionlib import DirectionalLuGre
        >>> plant = Plant(DirectionalLuGre(LuGre(), LuGre(sigma2=3.0)))
        >>> plant.rates(0.2)[1], plant.rates(-0.2)[1]    # σ2 of the direction of motion
        (4.6, 3.0)
        >>> round(plant.rates(0.2)[0])                   # 0.2 m/s · σ0 / F_C [1/s]
        10000
        """
        return lugre_rates(self._fv, v)

    def friction_force(self, v: float, z: float) -> float:
        """F = σ0 z + σ1 (v − p z) + σ2 v [N], eq. (4.2)."""
        p, s2 = self.rates(v)
        return self.c["sigma0"] * z + self.c["sigma1"] * (v - p * z) + s2 * v

    # -- integration -----------------------------------------------------------------------
    def _frozen_step(self, x: float, v: float, z: float, f: float, h: float, p: float,
                     s2: float) -> tuple[float, float, float]:
        """Exact step of length h [s] of the (x, v, z) system with p and σ2 frozen."""
        return frozen_step(self.c["sigma0"], self.c["sigma1"], self.inv_m, x, v, z, f, h, p, s2)

    def acceleration(self, v: float, z: float, f: float) -> float:
        """dv/dt = (f − σ0 z − σ1 (v − p z) − σ2 v)/m [m/s²], eqs. (5.1), (4.1), (4.2)."""
        p, s2 = self.rates(v)
        c = self.c
        return (f - c["sigma0"] * z - c["sigma1"] * (v - p * z) - s2 * v) * self.inv_m

    def substep(self, x: float, v: float, z: float, f: float,
                h: float) -> tuple[float, float, float]:
        """One second-order step of length h [s]: p frozen at the predicted midpoint."""
        return lugre_substep(self._generic, x, v, z, f, h, _NO_STATE, _NO_STATE)

    def substeps_for(self, dt: float) -> int:
        """Number of equal sub-steps used to cover a step of dt [s].

        Examples
        --------
        >>> Plant().substeps_for(1 / 250)           # a PD period at the 0.1 ms default
        40
        """
        return max(1, math.ceil(dt / self.max_substep - 1e-9))

    def step(self, x: float, v: float, z: float, f: float,
             dt: float) -> tuple[float, float, float]:
        """Advance the state by dt [s] under the constant force f [N] (zero-order hold).

        Parameters
        ----------
        x, v, z : float
            Position [m], velocity [m/s], bristle deflection [m].
        f : float
            Applied force K u plus external forces [N], held over the step.
        dt : float
            Step length [s].

        Returns
        -------
        tuple
            The new (x, v, z).
        """
        n = self.substeps_for(dt)
        h = dt / n
        for _ in range(n):
            x, v, z = self.substep(x, v, z, f, h)
        return x, v, z

    def _fused_step(self, x: float, v: float, z: float, f: float,
                    dt: float) -> tuple[float, float, float]:
        """:meth:`step` through the fused sub-step, its split of dt remembered (the hot path)."""
        try:
            n, h = self._split[dt]
        except KeyError:
            n = self.substeps_for(dt)
            n, h = self._split.setdefault(dt, (n, dt / n))
        pv = self._pv
        for _ in range(n):
            x, v, z = lugre_fused_substep(pv, x, v, z, f, h, _NO_STATE, _NO_STATE)
        return x, v, z


def model_vector(model_plant: Plant) -> list[float]:
    """The friction constants of a :class:`~frictionlib.plant.Plant` as a float vector.

    Used for the plant and for a controller's own model (``_plant_model``):
    the mode says which arithmetic the Python ``Plant`` uses (the fused
    sub-step for one symmetric model with δ = 2, else the generic one).
    """
    c = model_plant.c
    fused = bool(model_plant.symmetric and model_plant._quadratic)
    mode = 0.0 if fused else (1.0 if model_plant.symmetric else 2.0)
    vec = [mode, float(model_plant._quadratic), c["sigma0"], c["sigma1"]]
    for d in ("pos", "neg"):
        vec += [c["Fc_" + d], c["Fs_" + d] - c["Fc_" + d], c["vs_" + d], 1.0 / c["vs_" + d],
                c["sigma2_" + d], c["delta_" + d]]
    return vec
