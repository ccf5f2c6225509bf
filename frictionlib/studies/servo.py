"""Experiments of notebook 03_simulated_servo: the simulated apparatus (ch. 3, §6.4.3).

What the controller sees of the cart, as small experiments that return data
(the panels are :mod:`frictionlib.panels.servo`):

- the open-loop velocity-estimate experiment behind figs. 6.12–6.15:
  :func:`step_voltage`, :func:`velocity_estimate_run` (measured by
  :func:`frictionlib.metrics.velocity_error`);
- the DAC staircase and ±u_max saturation: :func:`dac_transfer`;
- why the observer needs ≥ 2.5 kHz (forward-Euler stability of ẑ, p δt < 2):
  :func:`euler_observer_trace`, :func:`observer_rate_comparison`.

The apparatus's own numbers and the pulley radius derived from them are in
:mod:`frictionlib.apparatus`; the filter's pole and stability limit in
:mod:`frictionlib.sensing` (:func:`~frictionlib.sensing.filter_pole`,
:func:`~frictionlib.sensing.max_stable_filter_a`); the observer's rate bound in
:func:`frictionlib.design.min_observer_rate`. SI units throughout (m, m/s, s,
Hz, V, N).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import friction as fr
from .. import thesis as th
from ..controllers import VELOCITY_CUTOFF, observer_step
from ..params import Cart, LuGre, Sensing, validate_number
from ..references import Step
from ..sensing import apply_dac, dac_levels
from ..simulation import SimulationError, simulate, simulate_open_loop

if TYPE_CHECKING:
    from ..simulation import SimulationResult

__all__ = ["step_voltage", "velocity_estimate_run", "dac_transfer",
           "euler_observer_trace", "observer_rate_comparison"]


def step_voltage(level: float = 4.0, until: float = 1.0) -> Callable[[float], float]:
    """Open-loop test input: ``level`` [V] for 0 ≤ t < ``until`` [s], then 0 V.

    With 4 V (K u = 2.67 N > F_S) the cart breaks away and glides towards
    (K u − F_C)/σ2 ≈ 0.15 m/s, slow enough for the encoder's counts to show in
    the velocity estimate (cf. the thesis's open-loop tests of §6.4.3).

    Examples
    --------
    >>> u = step_voltage(4.0, until=1.0)
    >>> u(0.5), u(1.0)   # [V]
    (4.0, 0.0)
    """
    level = validate_number("step_voltage", "level", level, allowed="voltage in V")
    until = validate_number("step_voltage", "until", until, low=0, allowed="time must be >= 0 s")
    return lambda t: level if t < until else 0.0

def _filter_setting(filter_a):
    """None, 0 or a positive number → None or float (0 means "no filter")."""
    if filter_a is None or filter_a == 0:
        return None
    return float(filter_a)

def velocity_estimate_run(sample_rate: float = 2500.0, velocity_every: int = 1,
                          filter_a: float | None = None, form: str = "corrected",
                          duration: float = 1.5, level: float = 4.0, until: float = 1.0,
                          encoder_phase: float = 0.0, friction: LuGre | None = None,
                          cart: Cart | None = None) -> SimulationResult:
    """The open-loop experiment behind figs. 6.12–6.15: true v versus the estimate v_est.

    The cart is driven by :func:`step_voltage` (open loop, so the estimate does
    not feed back and every setting sees the same motion); the controller's
    view uses the thesis's quantised sensing with the given estimator.

    Parameters
    ----------
    sample_rate : float
        Control rate f [Hz].
    velocity_every : int
        N: velocity recomputed every N cycles.
    filter_a : float or None
        Filter constant a [1/s]; None or 0 for no filter.
    form : {"corrected", "printed"}
        Filter form (ERRATA E4 versus eq. 6.14 as printed).
    duration, level, until : float
        Run length [s] and the input of :func:`step_voltage`.
    encoder_phase : float
        Encoder phase in [0, 1).
    friction, cart : optional
        Plant models (thesis defaults).

    Returns
    -------
    SimulationResult
        Columns ``v`` (true) and ``v_est`` (what the controller sees), among others.
    """
    sensing = Sensing.quantised(velocity_every=int(velocity_every),
                                filter_a=_filter_setting(filter_a),
                                encoder_phase=encoder_phase, filter_form=form)
    return simulate_open_loop(step_voltage(level, until), duration, sample_rate,
                              friction=friction, cart=cart, sensing=sensing)

def dac_transfer(bits: int = 8, cart: Cart | None = None, span: float = 1.25,
                 n: int = 4001) -> dict[str, Any]:
    """Commanded versus applied voltage through saturation and the DAC.

    Parameters
    ----------
    bits : int
        DAC resolution (8 in the thesis).
    cart : Cart, optional
        Supplies u_max [V] (24).
    span : float
        Commanded range as a multiple of u_max.
    n : int
        Number of points.

    Returns
    -------
    dict
        ``u_cmd``, ``u_out`` [V] arrays; ``step`` [V] (one DAC code), ``top``
        and ``bottom`` [V] (extreme levels), ``levels`` (number of codes).

    Examples
    --------
    >>> d = dac_transfer(bits=8)
    >>> d["levels"], d["step"], d["top"], d["bottom"]   # codes, [V], [V], [V]
    (256, 0.1875, 23.8125, -24.0)
    """
    cart = Cart() if cart is None else cart
    u_cmd = np.linspace(-span * cart.u_max, span * cart.u_max, int(n))
    levels = dac_levels(cart.u_max, bits)
    return dict(u_cmd=u_cmd, u_out=apply_dac(u_cmd, cart.u_max, bits),
                step=float(levels[1] - levels[0]), top=float(levels[-1]),
                bottom=float(levels[0]), levels=len(levels))

def euler_observer_trace(v: float = VELOCITY_CUTOFF, sample_rate: float = 3000.0, steps: int = 40,
                         friction: LuGre | None = None, exact: bool = False) -> dict[str, Any]:
    """ẑ under a constant velocity v [m/s], from ẑ = 0, by :func:`controllers.observer_step`.

    The exact solution tends to z_ss = g(v) sgn(v); forward Euler does too
    while p δt < 2 and oscillates with growing amplitude otherwise.

    Returns
    -------
    dict
        ``k`` (step index), ``t`` [s], ``z_hat`` [m], ``z_ss`` [m], ``p_dt``
        (p δt, the stability number).

    Examples
    --------
    >>> trace = euler_observer_trace(sample_rate=2000.0, steps=4)   # p δt = 2.5 > 2
    >>> trace["p_dt"], [round(float(z) * 1e6, 2) for z in trace["z_hat"]]  # ẑ [µm]: flips, grows
    (2.5, [0.0, 50.0, -25.0, 87.5, -81.25])
    """
    friction = LuGre() if friction is None else friction
    dt = 1.0 / validate_number("euler_observer_trace", "sample_rate", sample_rate, low=0,
                               low_open=True, allowed="rate must be > 0 Hz")
    p = float(fr.lugre_p(friction, v))
    z = np.empty(int(steps) + 1)
    z[0] = 0.0
    for k in range(int(steps)):
        z[k + 1] = observer_step(z[k], v, p, dt, exact)
    ks = np.arange(len(z))
    return dict(k=ks, t=ks * dt, z_hat=z, z_ss=float(fr.lugre_z_ss(friction, v)), p_dt=p * dt)

def observer_rate_comparison(rates: Sequence[float] = (1000.0, 3000.0), step: float = 0.1,
                             duration: float = 1.5, sensing: Sensing | None = None,
                             controller: Callable[[], Any] | None = None
                             ) -> dict[float, dict[str, Any]]:
    """C-O-A-L (k1 = 350, k2 = 450) on a step at several control rates.

    Parameters
    ----------
    rates : sequence of float
        Control rates [Hz].
    step : float
        Step size [m] (10 cm: the cart passes through the band |v| < 0.1 m/s
        where ẑ is integrated).
    duration : float
        [s].
    sensing : Sensing, optional
        Default ideal, so that only the observer's integration differs.
    controller : callable, optional
        Factory of a fresh controller (default: the thesis's C-O-A-L,
        :func:`frictionlib.thesis.controller`).

    Returns
    -------
    dict
        rate → dict(``result`` (SimulationResult or None), ``error`` (message
        if the run diverged), ``z_hat_max`` [m], ``z_bound`` [m] = F_S/σ0).
    """
    make = (lambda: th.controller("COAL")) if controller is None else controller
    out: dict[float, dict[str, Any]] = {}
    for rate in rates:
        try:
            res = simulate(make(), Step(step), duration, rate, sensing=sensing)
            zmax = float(np.nanmax(np.abs(res.data["z_hat"].to_numpy())))
            out[rate] = dict(result=res, error=None, z_hat_max=zmax, z_bound=LuGre().z_max)
        except SimulationError as exc:
            out[rate] = dict(result=None, error=str(exc), z_hat_max=math.inf,
                             z_bound=LuGre().z_max)
    return out
