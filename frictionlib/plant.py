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

from .params import Cart, DirectionalLuGre, LuGre

__all__ = ["Plant", "DEFAULT_MAX_SUBSTEP", "model_vector"]

#: Longest sub-step [s] of the plant integrator. The scheme is second order and
#: its error is largest at break-away, where the Stribeck drop amplifies it:
#: on the open-loop ramp u = 2t (3 s, 250 Hz) the max position error against
#: Radau is 6.9 µm at 0.4 ms, 2.0 µm at 0.2 ms and 0.55 µm at 0.1 ms.
#: 0.1 ms meets the 2 µm requirement with margin at half the 5 kHz period.
DEFAULT_MAX_SUBSTEP = 1e-4

# |q h²| below this uses the Taylor form of cosh/sinh: the truncation error
# (q h²)²/120 < 1e-18 and the direct forms would cancel catastrophically.
_TAYLOR_LIMIT = 1e-8


def _expm_coeffs_scalar(s, q, h):
    """c0, c1 with exp(M h) = c0 I + c1 M for a 2×2 M of eigenvalues s ± √q."""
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


def _fused_scalar(c, inv_m, substeps_for):
    """:meth:`Plant.rates`, :meth:`Plant.substep` and :meth:`Plant.step` for one symmetric
    LuGre model with δ = 2, as closures over local constants (the single-run hot path).

    The arithmetic is that of the generic methods with the constants folded
    (it agrees with them to rounding, ``tests/test_plant.py``).
    """
    s0, s1, s2 = c["sigma0"], c["sigma1"], c["sigma2_pos"]
    Fc, dF, inv_vs = c["Fc_pos"], c["Fs_pos"] - c["Fc_pos"], 1.0 / c["vs_pos"]
    exp, expm = math.exp, _expm_coeffs_scalar
    a11 = -(s1 + s2) * inv_m

    def rates(v):
        r = v * inv_vs
        return abs(v) * s0 / (Fc + dF * exp(-r * r)), s2

    s0m, s1m, s2m = s0 * inv_m, s1 * inv_m, s2 * inv_m
    m = 1.0 / inv_m

    def substep(x, v, z, f, h):
        # predictor: v at h/2 from the exact acceleration at the start
        r = v * inv_vs
        p = abs(v) * s0 / (Fc + dF * exp(-r * r))
        v_mid = v + 0.5 * h * (f * inv_m - s0m * z - s1m * (v - p * z) - s2m * v)
        # the full step with p frozen at the midpoint
        r = v_mid * inv_vs
        p = abs(v_mid) * s0 / (Fc + dF * exp(-r * r))
        a12 = s1m * p - s0m
        stiffness = s0 + s2 * p  # m · det of the frozen matrix
        half_diff = 0.5 * (a11 + p)
        c0, c1 = expm(0.5 * (a11 - p), half_diff * half_diff + a12, h)
        z_eq = f / stiffness
        v_eq = p * z_eq
        dv = v - v_eq
        dz = z - z_eq
        dv_h = c0 * dv + c1 * (a11 * dv + a12 * dz)
        dz_h = c0 * dz + c1 * (dv - p * dz)
        return (x + v_eq * h + (-p * (dv_h - dv) - a12 * (dz_h - dz)) * m / stiffness,
                v_eq + dv_h, z_eq + dz_h)

    split = {}

    def step(x, v, z, f, dt):
        try:
            n, h = split[dt]
        except KeyError:
            n = substeps_for(dt)
            n, h = split.setdefault(dt, (n, dt / n))
        for _ in range(n):
            x, v, z = substep(x, v, z, f, h)
        return x, v, z

    return rates, substep, step


def _friction_columns(friction):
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

    def __init__(self, friction=None, cart=None, max_substep=DEFAULT_MAX_SUBSTEP):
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
        # (F_C, F_S − F_C, v_s, σ2, δ) of each direction, for rates()
        self._pos, self._neg = ((c["Fc" + d], c["Fs" + d] - c["Fc" + d], c["vs" + d],
                                 c["sigma2" + d], c["delta" + d]) for d in ("_pos", "_neg"))
        if self.symmetric and self._quadratic:
            # The hot path: the same arithmetic, fused into one closure over local
            # constants (tests check it equals the generic path).
            self.rates, self.substep, self.step = _fused_scalar(self.c, self.inv_m,
                                                                self.substeps_for)

    # -- friction rates ------------------------------------------------------------------
    def rates(self, v):
        """p(v) = |v|/g(v) [1/s] and the viscous σ2 [N·s/m] that apply at velocity v [m/s].

        g(v) = (F_C + (F_S − F_C) e^{−|v/v_s|^δ})/σ0 of eq. (4.3) (ERRATA E1), with the
        constants of the direction of v for a :class:`~frictionlib.params.DirectionalLuGre`.

        Examples
        --------
        >>> from frictionlib import DirectionalLuGre
        >>> plant = Plant(DirectionalLuGre(LuGre(), LuGre(sigma2=3.0)))
        >>> plant.rates(0.2)[1], plant.rates(-0.2)[1]    # σ2 of the direction of motion
        (4.6, 3.0)
        >>> round(plant.rates(0.2)[0])                   # 0.2 m/s · σ0 / F_C [1/s]
        10000
        """
        Fc, dF, vs, s2, delta = self._pos if self.symmetric or v >= 0.0 else self._neg
        ratio = v / vs
        shape = ratio * ratio if self._quadratic else abs(ratio) ** delta
        g_sigma0 = Fc + dF * math.exp(-shape)
        return abs(v) * self.c["sigma0"] / g_sigma0, s2

    def friction_force(self, v, z):
        """F = σ0 z + σ1 (v − p z) + σ2 v [N], eq. (4.2)."""
        p, s2 = self.rates(v)
        return self.c["sigma0"] * z + self.c["sigma1"] * (v - p * z) + s2 * v

    # -- integration -----------------------------------------------------------------------
    def _frozen_step(self, x, v, z, f, h, p, s2):
        """Exact step of length h [s] of the (x, v, z) system with p and σ2 frozen."""
        s0, s1, inv_m = self.c["sigma0"], self.c["sigma1"], self.inv_m
        a11 = -(s1 + s2) * inv_m
        a12 = -(s0 - s1 * p) * inv_m
        a22 = -p
        det = (s0 + s2 * p) * inv_m
        half_diff = 0.5 * (a11 - a22)
        c0, c1 = _expm_coeffs_scalar(0.5 * (a11 + a22), half_diff * half_diff + a12, h)
        z_eq = f * inv_m / det
        v_eq = p * z_eq
        dv = v - v_eq
        dz = z - z_eq
        dv_h = c0 * dv + c1 * (a11 * dv + a12 * dz)
        dz_h = c0 * dz + c1 * (dv + a22 * dz)
        x_h = x + v_eq * h + (a22 * (dv_h - dv) - a12 * (dz_h - dz)) / det
        return x_h, v_eq + dv_h, z_eq + dz_h

    def acceleration(self, v, z, f):
        """dv/dt = (f − σ0 z − σ1 (v − p z) − σ2 v)/m [m/s²], eqs. (5.1), (4.1), (4.2)."""
        p, s2 = self.rates(v)
        c = self.c
        return (f - c["sigma0"] * z - c["sigma1"] * (v - p * z) - s2 * v) * self.inv_m

    def substep(self, x, v, z, f, h):
        """One second-order step of length h [s]: p frozen at the predicted midpoint."""
        v_mid = v + 0.5 * h * self.acceleration(v, z, f)
        p_mid, s2_mid = self.rates(v_mid)
        return self._frozen_step(x, v, z, f, h, p_mid, s2_mid)

    def substeps_for(self, dt):
        """Number of equal sub-steps used to cover a step of dt [s].

        Examples
        --------
        >>> Plant().substeps_for(1 / 250)           # a PD period at the 0.1 ms default
        40
        """
        return max(1, math.ceil(dt / self.max_substep - 1e-9))

    def step(self, x, v, z, f, dt):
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


def model_vector(model_plant):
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
