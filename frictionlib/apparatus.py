"""The servo apparatus of ch. 3: the numbers the thesis gives, and what follows from them.

- the motor's no-load speed and resistance (§3.1.2): :data:`NO_LOAD_SPEED_RPM`,
  :data:`MOTOR_RESISTANCE`;
- the pulley radius and the encoder resolution derived from them (ERRATA,
  "Not given"): :func:`pulley_radius_estimates`.

The experiments of notebook 03 on the simulated apparatus are in
:mod:`frictionlib.studies.servo`; how the thesis runs each controller on it
(rates, velocity estimate, filter) is :data:`frictionlib.thesis.APPARATUS`.
SI units throughout.
"""

from __future__ import annotations

import math

from .params import Cart, LuGre, Sensing, validate_number

__all__ = ["NO_LOAD_SPEED_RPM", "MOTOR_RESISTANCE", "pulley_radius_estimates"]

#: No-load motor speed at 24 V [rpm] (thesis §3.1.2).
NO_LOAD_SPEED_RPM: float = 1275.0
#: Terminal resistance of the motor [Ω] (thesis §3.1.2).
MOTOR_RESISTANCE: float = 10.0


def pulley_radius_estimates(cart: Cart | None = None, friction: LuGre | None = None,
                            sensing: Sensing | None = None, no_load_rpm: float = NO_LOAD_SPEED_RPM,
                            resistance: float = MOTOR_RESISTANCE) -> dict[str, float | int | None]:
    """The three estimates of the pulley radius r from the thesis's numbers (ERRATA, "Not given").

    A DC motor with torque and back-EMF constant k (SI, k_t = k_e = k) and
    resistance R on a pulley of radius r gives the cart the force
    ``K u − (k²/(R r²)) v`` with ``K = k/(R r)``.

    (i) no load: at u_max the motor turns at ω_nl, so k = u_max/ω_nl and
        r = k/(R K);
    (ii) glides: the back-EMF damping k²/(R r²) equals K² R, which should be
        (almost all of) σ2;
    (iii) the u_max glide speed (u_max K − F_C)/σ2 cannot exceed the no-load
        cart speed ω_nl r, so r ≥ (u_max K − F_C)/(σ2 ω_nl).

    Parameters
    ----------
    cart : Cart, optional
        Supplies K [N/V] and u_max [V] (thesis defaults).
    friction : LuGre, optional
        Supplies F_C [N] and σ2 [N·s/m].
    sensing : Sensing, optional
        Supplies counts per revolution and the radius the library uses.
    no_load_rpm : float
        No-load speed at u_max [rpm] (1 275).
    resistance : float
        Motor resistance R [Ω] (10).

    Returns
    -------
    dict
        ``omega_no_load`` [rad/s], ``k_motor`` [V·s/rad], ``r_no_load`` [m]
        (estimate i), ``back_emf_damping`` [N·s/m] and ``sigma2`` [N·s/m]
        (estimate ii), ``glide_speed`` [m/s] and ``r_min`` [m] (estimate iii),
        ``r_used`` [m] (the library's ``Sensing.pulley_radius``),
        ``counts_per_rev`` and ``resolution`` [m per count] for ``r_used``.

    Examples
    --------
    >>> est = pulley_radius_estimates()
    >>> round(est["r_no_load"] * 1e3, 1), round(est["r_min"] * 1e3, 1)   # (i), (iii) [mm]
    (26.9, 22.8)
    >>> round(est["back_emf_damping"], 2), est["sigma2"]                  # (ii) [N·s/m]
    (4.45, 4.6)
    """
    cart = Cart() if cart is None else cart
    friction = LuGre() if friction is None else friction
    sensing = Sensing() if sensing is None else sensing
    no_load_rpm = validate_number("pulley_radius_estimates", "no_load_rpm", no_load_rpm, low=0,
                                  low_open=True, allowed="speed must be > 0 rpm")
    resistance = validate_number("pulley_radius_estimates", "resistance", resistance, low=0,
                                 low_open=True, allowed="resistance must be > 0 Ω")
    omega = no_load_rpm * 2.0 * math.pi / 60.0
    k_motor = cart.u_max / omega
    glide = (cart.u_max * cart.K - friction.Fc) / friction.sigma2
    return dict(omega_no_load=omega, k_motor=k_motor,
                r_no_load=k_motor / (resistance * cart.K),
                back_emf_damping=cart.K ** 2 * resistance, sigma2=friction.sigma2,
                glide_speed=glide, r_min=glide / omega,
                r_used=sensing.pulley_radius, counts_per_rev=sensing.counts_per_rev,
                resolution=sensing.resolution)
