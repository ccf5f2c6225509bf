"""The simulated apparatus between plant and controller (ch. 3, §6.4.3).

Encoder quantisation, the finite-difference velocity estimate recomputed every
N control cycles, its first-order low-pass filter (ERRATA E4), and the DAC with
±u_max saturation. Every function works on Python floats and numpy arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable, MutableSequence, Sequence
from typing import Literal, TypeAlias, overload

import numpy as np
import numpy.typing as npt

from .kernelspec import EstimatorKernel, shared
from .params import Cart, Rig, Sensing, validate_number

#: A float array (what the functions below give for an array input).
FloatArray: TypeAlias = npt.NDArray[np.float64]

__all__ = ["encoder_count", "quantise_position", "counts_to_metres", "dac_levels", "dac",
           "apply_dac", "saturate", "VelocityEstimator", "filter_gain", "filter_pole",
           "max_stable_filter_a", "filter_time_constant", "estimate_velocity", "describe",
           "encoder_position", "dac_output", "clip_voltage", "fd_velocity_start",
           "fd_velocity_update", "FINITE_DIFFERENCE_KERNEL", "coil_voltage", "delay_push",
           "Actuator", "kalman_velocity_start", "kalman_velocity_update", "KALMAN_KERNEL",
           "EXACT_ENCODER_VARIANCE", "kalman_model", "kalman_gains", "KalmanVelocityObserver",
           "make_velocity_estimator"]


@shared
def encoder_position(x: float, res: float, inv_res: float, phase: float) -> float:
    """The measured position floor(x/res + phase)·res [m] of a position x [m] (res [m]).

    The loop's hot path (both engines): ``inv_res`` = 1/res is passed in.

    Examples
    --------
    >>> res = Sensing().resolution
    >>> round(encoder_position(1e-3, res, 1.0 / res, 0.0) * 1e6, 2)   # 22 counts [µm]
    998.33
    """
    return math.floor(x * inv_res + phase) * res


@shared
def clip_voltage(u: float, u_max: float) -> float:
    """u [V] clipped to ±u_max [V] (a finite float; :func:`saturate` for arrays).

    Examples
    --------
    >>> clip_voltage(30.0, 24.0), clip_voltage(-30.0, 24.0), clip_voltage(1.0, 24.0)
    (24.0, -24.0, 1.0)
    """
    lim = u if u < u_max else u_max
    return lim if lim > -u_max else -u_max


@shared
def dac_output(u: float, step: float, inv_step: float, lo: float, hi: float) -> float:
    """The DAC's output [V] for a request u [V]: the code floor(u/step + ½) clamped to [lo, hi].

    Clamping the code is the same as saturating u first: the code is monotone in u, and
    ±u_max map to codes at or beyond the ends. Comparing before floor() also handles
    u = ±inf. ``step`` [V] = 2 u_max/2^bits, ``inv_step`` its inverse, ``lo``, ``hi`` the
    lowest and highest codes.

    Examples
    --------
    >>> step = 2 * 24.0 / 2**8
    >>> dac_output(1.0, step, 1 / step, -128, 127), dac_output(-100.0, step, 1 / step, -128, 127)
    (0.9375, -24.0)
    """
    level = u * inv_step + 0.5
    if level >= hi + 1.0:
        return hi * step
    if level < lo:
        return lo * step
    return math.floor(level) * step


@overload
def encoder_count(x: float, resolution: float, phase: float = 0.0) -> float: ...
@overload
def encoder_count(x: FloatArray, resolution: float, phase: float = 0.0) -> FloatArray: ...
def encoder_count(x: float | FloatArray, resolution: float,
                  phase: float = 0.0) -> float | FloatArray:
    """Encoder count ``floor(x/resolution + phase)`` (integer-valued float or array).

    Parameters
    ----------
    x : float or ndarray
        Position [m].
    resolution : float
        One count [m].
    phase : float
        Encoder phase in [0, 1) at x = 0.

    Examples
    --------
    1 mm on the thesis's 45.4 µm encoder is 22 whole counts:

    >>> encoder_count(1e-3, Sensing().resolution)
    22.0
    """
    if isinstance(x, np.ndarray):
        return np.floor(x / resolution + phase)
    return float(math.floor(x / resolution + phase))


@overload
def quantise_position(x: float, sensing: Sensing) -> float: ...
@overload
def quantise_position(x: FloatArray, sensing: Sensing) -> FloatArray: ...
def quantise_position(x: float | FloatArray, sensing: Sensing) -> float | FloatArray:
    """Measured position ``count · resolution`` [m] (exact if the encoder is ideal).

    Examples
    --------
    >>> round(quantise_position(1e-3, Sensing()) * 1e6, 2)      # what the controller sees [µm]
    998.33
    >>> quantise_position(1e-3, Sensing.ideal())
    0.001
    """
    res = sensing.resolution
    if res is None:
        return x
    return encoder_count(x, res, sensing.encoder_phase) * res


def counts_to_metres(counts: npt.ArrayLike, sensing: Sensing | None = None) -> FloatArray:
    """Encoder counts to cart position [m]: ``counts · 2π r / counts_per_rev``.

    Parameters
    ----------
    counts : float or array_like
        Encoder counts.
    sensing : Sensing, optional
        Supplies the resolution (default: the thesis's encoder, 45.4 µm per count).

    Raises
    ------
    ValueError
        If the sensing has an exact encoder (no counts).

    Examples
    --------
    >>> round(float(counts_to_metres(1000)) * 1e3, 2)   # 1 000 counts [mm]
    45.38
    """
    sensing = Sensing() if sensing is None else sensing
    if sensing.resolution is None:
        raise ValueError("counts_to_metres: this Sensing has an exact encoder (no counts); "
                         "use one with counts_per_rev set")
    return np.asarray(counts, dtype=float) * sensing.resolution


@overload
def saturate(u: float, u_max: float) -> float: ...
@overload
def saturate(u: FloatArray, u_max: float) -> FloatArray: ...
def saturate(u: float | FloatArray, u_max: float) -> float | FloatArray:
    """Clip a voltage to ±u_max [V].

    Examples
    --------
    >>> saturate(30.0, 24.0), saturate(np.array([-30.0, 1.0]), 24.0).tolist()
    (24.0, [-24.0, 1.0])
    """
    if isinstance(u, np.ndarray):
        return np.clip(u, -u_max, u_max)
    return clip_voltage(u, u_max)


def dac_levels(u_max: float, bits: int) -> FloatArray:
    """The 2^bits output levels of a mid-tread DAC over ±u_max [V].

    Codes run from −2^(bits−1) to 2^(bits−1) − 1 with step 2 u_max / 2^bits, so
    0 V is a level (an amplifier at rest gets no offset) and the largest
    output is u_max·(1 − 2^(1−bits)) (23.81 V for 8 bits at 24 V).

    Examples
    --------
    >>> levels = dac_levels(24.0, 8)
    >>> len(levels), float(levels[0]), float(levels[-1]), float(levels[1] - levels[0])
    (256, -24.0, 23.8125, 0.1875)
    """
    step = 2.0 * u_max / 2 ** bits
    return np.arange(-(2 ** (bits - 1)), 2 ** (bits - 1)) * step


@overload
def dac(u_max: float, bits: int,
        batch: Literal[False] = False) -> Callable[[float], float]: ...
@overload
def dac(u_max: float, bits: int,
        batch: Literal[True]) -> Callable[[FloatArray], FloatArray]: ...
@overload
def dac(u_max: float, bits: int,
        batch: bool) -> Callable[[float], float] | Callable[[FloatArray], FloatArray]: ...
def dac(u_max: float, bits: int,
        batch: bool = False) -> Callable[[float], float] | Callable[[FloatArray], FloatArray]:
    """The DAC as a function ``u ↦ output`` [V] with its constants bound (the loop's hot path).

    Saturates to ±u_max, then rounds to the nearest of the 2^bits levels of
    :func:`dac_levels`. ``batch=True`` gives the numpy version, for an array of
    voltages such as a record's ``u_cmd`` (what :func:`apply_dac` uses on arrays).

    Examples
    --------
    >>> to_dac = dac(24.0, 8)
    >>> to_dac(1.0), to_dac(-100.0)                 # 8-bit steps of 0.1875 V
    (0.9375, -24.0)
    >>> dac(24.0, 8, batch=True)(np.array([1.0, 100.0])).tolist()
    [0.9375, 23.8125]
    """
    step = 2.0 * u_max / 2 ** bits
    lo, hi = -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
    inv_step = 1.0 / step
    if batch:
        def convert_array(u: FloatArray) -> FloatArray:
            return np.clip(np.floor(u * inv_step + 0.5), lo, hi) * step
        return convert_array

    def convert(u: float) -> float:
        return dac_output(u, step, inv_step, lo, hi)
    return convert


@overload
def apply_dac(u: float, u_max: float, bits: int) -> float: ...
@overload
def apply_dac(u: FloatArray, u_max: float, bits: int) -> FloatArray: ...
def apply_dac(u: float | FloatArray, u_max: float, bits: int) -> float | FloatArray:
    """Saturate to ±u_max, then round to the nearest DAC level [V] (see :func:`dac_levels`).

    Examples
    --------
    >>> apply_dac(1.0, 24.0, 8), apply_dac(100.0, 24.0, 8)   # 8-bit steps of 0.1875 V
    (0.9375, 23.8125)
    """
    if isinstance(u, np.ndarray):
        return dac(u_max, bits, batch=True)(u)
    return dac(u_max, bits)(u)


@shared
def fd_velocity_start(ep: Sequence[float], es: MutableSequence[float], x_meas: float,
                      v0: float) -> float:
    """Start :func:`fd_velocity_update` at x_meas [m] with the estimate v0 [m/s]."""
    es[0] = x_meas
    es[1] = v0
    es[2] = v0
    return v0


@shared
def fd_velocity_update(ep: Sequence[float], es: MutableSequence[float], k: int, x_meas: float,
                       u_prev: float) -> float:
    """The finite-difference estimate [m/s] at cycle k ≥ 1 (the law of :class:`VelocityEstimator`).

    ``ep`` = (N, N δt [s], has filter, a δt_f, printed form, filter every cycle),
    ``es`` = (x_last [m], value [m/s], raw [m/s]) advanced in place; ``u_prev`` unused.
    """
    every = int(ep[0])
    if k % every:
        if ep[5] == 0.0:
            return es[1]
        raw = es[2]
    else:
        raw = (x_meas - es[0]) / ep[1]
        es[0] = x_meas
        es[2] = raw
    if ep[2] == 0.0:
        es[1] = raw
    elif ep[4] != 0.0:
        es[1] = raw + ep[3] * (raw - es[1])
    else:
        es[1] = es[1] + ep[3] * (raw - es[1])
    return es[1]


#: The compiled engine's kernel of :class:`VelocityEstimator`.
FINITE_DIFFERENCE_KERNEL = EstimatorKernel("finite_difference", fd_velocity_update,
                                           fd_velocity_start)


class VelocityEstimator:
    """Finite-difference velocity every N cycles, optionally low-pass filtered.

    At every N-th control cycle the raw estimate is the change of the measured
    position over the last N cycles divided by N δt; in between, the last
    raw estimate is held. The filter runs, by ``sensing.filter_placement``,

    - ``"estimate"``: at the same instants as the estimate, with step
      δt_f = N δt (§6.4.3: "velocity was estimated and smoothed every 10
      cycles"); between estimates the filtered value is held;
    - ``"every_cycle"``: at every control cycle, with step δt_f = δt, on the
      held raw estimate (a reading of §7.4.3: "smoothed at each step"),

    in one of two forms:

    - corrected (ERRATA E4): ``v_s ← v_s + a δt_f (v_n − v_s)``, a first-order
      low-pass with time constant 1/a and unity DC gain;
    - printed eq. (6.14): ``v_s ← δt_f (a v_n − a v_s) + v_n``, unity DC gain
      but gain (1 + a δt_f)/(1 − a δt_f) > 1 at Nyquist.

    With N = 1 the two placements are the same filter. Works on floats (the
    simulation loop) and equally on numpy arrays of positions (several records
    stepped together).

    Parameters
    ----------
    sensing : Sensing
        Supplies ``velocity_every``, ``filter_a`` and ``filter_form``.
    dt : float
        Control period δt [s].

    Examples
    --------
    >>> from frictionlib import Sensing
    >>> held = VelocityEstimator(Sensing(velocity_every=2, filter_a=50.0), dt=0.01)
    >>> cycle = VelocityEstimator(Sensing(velocity_every=2, filter_a=50.0,
    ...                                   filter_placement="every_cycle"), dt=0.01)
    >>> for est in (held, cycle):
    ...     _ = est.reset(0.0)
    >>> [round(held.update(k, 0.001 * k), 4) for k in (1, 2, 3, 4)]   # true v = 0.1 m/s
    [0.0, 0.1, 0.1, 0.1]
    >>> [round(cycle.update(k, 0.001 * k), 4) for k in (1, 2, 3, 4)]
    [0.0, 0.05, 0.075, 0.0875]
    """

    kernel = FINITE_DIFFERENCE_KERNEL

    def __init__(self, sensing: Sensing, dt: float) -> None:
        self.every = sensing.velocity_every
        self.dt_est = self.every * dt
        # Filter at every cycle (step δt) on the held raw estimate, or at each estimate (N δt).
        self.every_cycle = (sensing.filter_placement == "every_cycle"
                            and sensing.filter_a is not None and self.every > 1)
        step = dt if self.every_cycle else self.dt_est
        self.a_dt: float | None = None if sensing.filter_a is None else sensing.filter_a * step
        self.printed = sensing.filter_form == "printed"
        # the law's constants and state (fd_velocity_update): (x_last, value, raw)
        self._ep = (float(self.every), self.dt_est, float(self.a_dt is not None),
                    0.0 if self.a_dt is None else self.a_dt, float(self.printed),
                    float(self.every_cycle))
        self._es = [0.0, 0.0, 0.0]

    @property
    def x_last(self) -> float:
        """Position of the last estimate [m]."""
        return self._es[0]

    @property
    def value(self) -> float:
        """The estimate [m/s]."""
        return self._es[1]

    @property
    def raw(self) -> float:
        """The unfiltered finite difference [m/s]."""
        return self._es[2]

    def kernel_vector(self) -> list[float]:
        """The constants of the estimator's law (what the compiled engine is given)."""
        return list(self._ep)

    def kernel_state(self) -> list[float]:
        """The law's state (x_last [m], value [m/s], raw [m/s])."""
        return list(self._es)

    def reset(self, x_meas: float, v0: float = 0.0) -> float:
        """Start from the measured position x_meas [m] and velocity estimate v0 [m/s]."""
        return fd_velocity_start(self._ep, self._es, x_meas, v0)

    def update(self, k: int, x_meas: float, u_prev: float = 0.0) -> float:
        """The estimate [m/s] at control cycle k ≥ 1 given the measured position [m]
        (``u_prev``, the voltage applied over the last period, is not used)."""
        return fd_velocity_update(self._ep, self._es, k, x_meas, u_prev)




def estimate_velocity(x_meas: npt.ArrayLike, sensing: Sensing, dt: float,
                      v0: float = 0.0) -> FloatArray:
    """Run :class:`VelocityEstimator` over a sampled position record.

    Parameters
    ----------
    x_meas : array_like
        Measured positions [m] at t_k = k δt.
    sensing : Sensing
        Estimator settings.
    dt : float
        Sample period δt [s].
    v0 : float
        Initial estimate [m/s].

    Returns
    -------
    ndarray
        The estimate the controller would see at each sample [m/s].
    """
    x_meas = np.asarray(x_meas, dtype=float)
    est = VelocityEstimator(sensing, dt)
    out = np.empty_like(x_meas)
    out[0] = est.reset(float(x_meas[0]), v0)
    for k in range(1, len(x_meas)):
        out[k] = est.update(k, float(x_meas[k]))
    return out


def filter_gain(a: float, dt_filter: float, omega: npt.ArrayLike,
                form: str = "corrected") -> FloatArray:
    """Magnitude of the velocity filter's frequency response (ERRATA E4).

    Parameters
    ----------
    a : float
        Filter constant [1/s].
    dt_filter : float
        Filter update interval N δt [s].
    omega : array_like
        Angular frequency [rad/s], up to the Nyquist value π/dt_filter.
    form : {"corrected", "printed"}

    Returns
    -------
    ndarray
        |H(e^{iωδt})| with c = a δt: 1 at ω = 0 for both forms; at Nyquist
        c/(2 − c) < 1 for the corrected and (1 + c)/(1 − c) > 1 for the
        printed one.

    Examples
    --------
    The C-O-A-L's filter (a = 80 1/s, every 10 cycles at 3 kHz) at ω = 0 and at Nyquist:
    the corrected form attenuates the quantisation noise, the printed eq. (6.14) amplifies it.

    >>> dt_f = 10 / 3000
    >>> filter_gain(80.0, dt_f, [0.0, np.pi / dt_f]).round(4).tolist()
    [1.0, 0.1538]
    >>> filter_gain(80.0, dt_f, [0.0, np.pi / dt_f], form="printed").round(4).tolist()
    [1.0, 1.7273]
    """
    a = validate_number("filter_gain", "a", a, low=0, low_open=True, allowed="a must be > 0 1/s")
    zinv = np.exp(-1j * np.asarray(omega, dtype=float) * dt_filter)
    c = a * dt_filter
    if form == "corrected":
        h = c / (1.0 - (1.0 - c) * zinv)
    elif form == "printed":
        h = (1.0 + c) / (1.0 + c * zinv)
    else:
        raise ValueError(f"form = {form!r}: must be 'corrected' or 'printed'")
    return np.abs(h)


def filter_pole(a: float, dt_filter: float, form: str = "corrected") -> float:
    """Pole of the velocity filter's recursion, stepped every dt_filter [s] (ERRATA E4).

    Corrected, ``v_s[k] = (1 − c) v_s[k−1] + c v_n[k]``: pole 1 − c.
    Printed (6.14), ``v_s[k] = (1 + c) v_n[k] − c v_s[k−1]``: pole −c.
    Here c = a dt_filter; the filter is stable when |pole| < 1. dt_filter is
    N δt when the filter runs at the estimates, δt when it runs every cycle
    (``Sensing.filter_placement``).

    Parameters
    ----------
    a : float
        Filter constant [1/s], > 0.
    dt_filter : float
        Filter step [s], > 0.
    form : {"corrected", "printed"}

    Examples
    --------
    >>> filter_pole(80.0, 10 / 3000.0), filter_pole(80.0, 10 / 3000.0, "printed")  # §6.4.3
    (0.7333333333333334, -0.26666666666666666)
    """
    a = validate_number("filter_pole", "a", a, low=0, low_open=True, allowed="a must be > 0 1/s")
    dt_filter = validate_number("filter_pole", "dt_filter", dt_filter, low=0, low_open=True,
                                allowed="interval must be > 0 s")
    c = a * dt_filter
    if form == "corrected":
        return 1.0 - c
    if form == "printed":
        return -c
    raise ValueError(f"form = {form!r}: must be 'corrected' or 'printed'")


def max_stable_filter_a(dt_filter: float, form: str = "corrected") -> float:
    """Largest filter constant a [1/s] with a stable filter at step dt_filter [s].

    The supremum of a with |:func:`filter_pole`| < 1: 2/dt_filter for the
    corrected form (pole 1 − c reaches −1 at c = 2), 1/dt_filter for the
    printed (6.14) (pole −c reaches −1 at c = 1).

    Examples
    --------
    >>> max_stable_filter_a(10 / 2500.0), max_stable_filter_a(10 / 2500.0, "printed")
    (500.0, 250.0)
    """
    dt_filter = validate_number("max_stable_filter_a", "dt_filter", dt_filter, low=0,
                                low_open=True, allowed="interval must be > 0 s")
    c_limit = {"corrected": 2.0, "printed": 1.0}.get(form)
    if c_limit is None:
        raise ValueError(f"form = {form!r}: must be 'corrected' or 'printed'")
    return c_limit / dt_filter


def filter_time_constant(a: float) -> float:
    """Time constant 1/a [s] of the corrected filter (ERRATA E4).

    Examples
    --------
    >>> filter_time_constant(80.0), round(filter_time_constant(60.0), 4)   # C-O-A-L, new
    (0.0125, 0.0167)
    """
    a = validate_number("filter_time_constant", "a", a, low=0, low_open=True,
                        allowed="a must be > 0 1/s")
    return 1.0 / a


def describe(sensing: Sensing) -> str:
    """One-line description of a sensing configuration, for plot titles and tables.

    Examples
    --------
    >>> describe(Sensing.quantised(velocity_every=10, filter_a=80.0))
    'encoder 45.4 µm (phase 0), velocity every 10, filter a = 80/s, 8-bit DAC'
    >>> describe(Sensing.ideal())
    'ideal sensing'
    >>> describe(Sensing.kalman())
    'encoder 45.4 µm (phase 0), Kalman observer (q = 10 m²/s⁵), 8-bit DAC'
    """
    if sensing.is_ideal:
        return "ideal sensing"
    parts = []
    if sensing.resolution is not None:
        parts.append(f"encoder {sensing.resolution * 1e6:.1f} µm (phase {sensing.encoder_phase:g})")
    if sensing.exact_velocity:
        parts.append("exact velocity")
    elif sensing.velocity_estimator == "kalman":
        parts.append(f"Kalman observer (q = {sensing.kalman_q:g} m²/s⁵)")
    else:
        parts.append(f"velocity every {sensing.velocity_every}")
        if sensing.filter_a is not None:
            form = "" if sensing.filter_form == "corrected" else ", printed eq. 6.14"
            if sensing.filter_placement == "every_cycle" and sensing.velocity_every > 1:
                form += ", filtered every cycle"
            parts.append(f"filter a = {sensing.filter_a:g}/s{form}")
    if sensing.dac_bits is not None:
        parts.append(f"{sensing.dac_bits}-bit DAC")
    return ", ".join(parts)


# -- the drive as it is: amplifier faults and a transport delay (params.Rig) --------------------

@shared
def coil_voltage(u: float, offset: float, dead_zone: float) -> float:
    """The amplifier's output a(u) [V] for the DAC's output u [V] (``params.Amplifier``).

    Examples
    --------
    >>> coil_voltage(0.05, 0.1, 0.2), round(coil_voltage(1.0, 0.1, 0.2), 3)
    (0.0, 0.9)
    """
    w = u + offset
    if abs(w) <= dead_zone:
        return 0.0
    return w - dead_zone if w > 0.0 else w + dead_zone


@shared
def delay_push(buf: MutableSequence[float], head: int, n_d: int,
               f: float) -> tuple[float, float]:
    """Write the force f [N] of this sample into the delay line ``buf`` at ``head`` (the count
    of forces written before it); returns the forces (f_{k−n_d−1}, f_{k−n_d}) [N] that act over
    the two parts of this control period (:class:`Actuator`)."""
    n = len(buf)
    i = head % n
    buf[i] = f
    return buf[(i - n_d - 1) % n], buf[(i - n_d) % n]


class Actuator:
    """From the DAC's output u [V] to the force on the motor [N]: amplifier and transport delay.

    The force is ``(1 + gain_error) K a(u)`` (:func:`coil_voltage`; ``K u`` without an
    amplifier). A delay d = (n + φ) δt (n whole control periods, 0 ≤ φ < 1) makes the force
    over the period [t_k, t_{k+1}) the one commanded at sample k − n − 1 for the first φ δt
    and at sample k − n for the rest; before the first command the amplifier's rest output
    acts (its offset through the dead zone). :meth:`pieces` gives the (force, duration) pairs
    of one period; both engines integrate the plant over them, the compiled one with the
    same numbers (:meth:`kernel_vector`).

    Parameters
    ----------
    rig : Rig or None
    cart : Cart
    dt : float
        Control period δt [s].

    Examples
    --------
    A delay of 1.5 periods: the first half-period still carries the force of two samples ago.

    >>> act = Actuator(Rig(delay=1.5e-3), Cart(K=1.0), 1e-3)
    >>> for u in (1.0, 2.0, 3.0):
    ...     print(act.pieces(u))
    ((0.0, 0.0005), (0.0, 0.0005))
    ((0.0, 0.0005), (1.0, 0.0005))
    ((1.0, 0.0005), (2.0, 0.0005))
    """

    def __init__(self, rig: Rig | None, cart: Cart, dt: float) -> None:
        rig = Rig() if rig is None else rig
        if not isinstance(rig, Rig) or not isinstance(cart, Cart):
            raise ValueError(f"Actuator: rig = {rig!r} and cart = {cart!r}: expected a Rig and "
                             "a Cart")
        amp = rig.amplifier
        self.gain = cart.K if amp is None else cart.K * (1.0 + amp.gain_error)
        self.offset, self.dead_zone = (0.0, 0.0) if amp is None else (amp.offset,
                                                                         amp.dead_zone)
        self.has_amplifier = amp is not None
        periods = rig.delay / dt
        self.n_d = int(math.floor(periods + 1e-9))
        phi = periods - self.n_d
        self.phi = 0.0 if phi < 1e-9 else phi
        self.spans: tuple[float, ...] = ((dt,) if self.phi == 0.0 else
                                         (self.phi * dt, dt - self.phi * dt))
        self.rest = self.force(0.0) if self.has_amplifier else 0.0
        self.buf = [self.rest] * (self.n_d + 2)
        self.head = 0

    @property
    def is_ideal(self) -> bool:
        """True when the force is K u at once (no amplifier, no delay)."""
        return not self.has_amplifier and self.n_d == 0 and self.phi == 0.0

    def force(self, u: float) -> float:
        """The force [N] that the DAC's output u [V] commands (before the delay)."""
        if not self.has_amplifier:
            return self.gain * u
        return self.gain * coil_voltage(u, self.offset, self.dead_zone)

    def pieces(self, u: float) -> tuple[tuple[float, float], ...]:
        """((force [N], duration [s]), ...) over this control period, u the DAC's output [V]."""
        f_old, f_new = delay_push(self.buf, self.head, self.n_d, self.force(u))
        self.head += 1
        if self.phi == 0.0:
            return ((f_new, self.spans[0]),)
        return ((f_old, self.spans[0]), (f_new, self.spans[1]))

    def kernel_vector(self) -> list[float]:
        """(gain [N/V], has amplifier, offset [V], dead zone [V], n, has φ, rest force [N])."""
        return [self.gain, float(self.has_amplifier), self.offset, self.dead_zone,
                float(self.n_d), float(self.phi != 0.0), self.rest]


# -- a velocity observer instead of the finite difference (thesis §8.2, issue 26) --------------

@shared
def kalman_velocity_start(ep: Sequence[float], es: MutableSequence[float], x_meas: float,
                          v0: float) -> float:
    """Start :func:`kalman_velocity_update` at x_meas [m], velocity v0 [m/s], no disturbance."""
    es[0] = x_meas
    es[1] = v0
    es[2] = 0.0
    return v0


@shared
def kalman_velocity_update(ep: Sequence[float], es: MutableSequence[float], k: int,
                           x_meas: float, u_prev: float) -> float:
    """The Kalman observer's velocity [m/s] at cycle k ≥ 1 (:class:`KalmanVelocityObserver`'s law).

    Predict with the cart model over the last period under the voltage ``u_prev`` [V] that
    was applied over it, then correct with the measured position x_meas [m]:
    ``x̄ = x̂ + δt v̂ + δt²/2 (b u + d̂)``, ``v̄ = v̂ + δt (b u + d̂)``, ``d̄ = d̂``;
    ``(x̂, v̂, d̂) = (x̄, v̄, d̄) + L (x_meas − x̄)``. ``ep`` = (1: the period in cycles,
    δt [s], b = K/m [m/(s²·V)], L1 [-], L2 [1/s], L3 [1/s²]); ``es`` = (x̂ [m], v̂ [m/s],
    d̂ [m/s²]) advanced in place.
    """
    dt = ep[1]
    acc = ep[2] * u_prev + es[2]
    x_pred = es[0] + dt * es[1] + 0.5 * dt * dt * acc
    v_pred = es[1] + dt * acc
    innov = x_meas - x_pred
    es[0] = x_pred + ep[3] * innov
    es[1] = v_pred + ep[4] * innov
    es[2] = es[2] + ep[5] * innov
    return es[1]


#: The compiled engine's kernel of :class:`KalmanVelocityObserver`.
KALMAN_KERNEL = EstimatorKernel("kalman", kalman_velocity_update, kalman_velocity_start)

#: Measurement variance of an exact encoder in the Kalman observer [m²]: (1 nm)²/12.
EXACT_ENCODER_VARIANCE = 1e-18 / 12.0


def kalman_model(dt: float, b: float, q: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(A, B, Q_d) of the observer's cart model sampled at δt [s] (zero-order hold).

    State (x [m], v [m/s], d [m/s²]) with ``ẋ = v``, ``v̇ = b u + d``, ``ḋ = w``, w white of
    spectral density q [m²/s⁵]; b = K/m [m/(s²·V)]. Q_d is the covariance the noise adds
    over one period: q ∫₀^δt Φ(s) G Gᵀ Φ(s)ᵀ ds with G = (0, 0, 1).

    Examples
    --------
    >>> A, B, Q = kalman_model(1e-3, 0.5, 1.0)
    >>> A[0].tolist(), B.tolist()            # x̄ = x + δt v + δt²/2 (b u + d)
    ([1.0, 0.001, 5e-07], [2.5e-07, 0.0005, 0.0])
    """
    A = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([0.5 * dt * dt * b, dt * b, 0.0])
    Q = q * np.array([[dt ** 5 / 20.0, dt ** 4 / 8.0, dt ** 3 / 6.0],
                      [dt ** 4 / 8.0, dt ** 3 / 3.0, dt ** 2 / 2.0],
                      [dt ** 3 / 6.0, dt ** 2 / 2.0, dt]])
    return A, B, Q


def kalman_gains(dt: float, b: float, q: float,
                 r: float) -> tuple[tuple[float, ...], np.ndarray]:
    """The steady-state Kalman gain L = (L1 [-], L2 [1/s], L3 [1/s²]) and the error's poles.

    L = P Cᵀ/(C P Cᵀ + r) with P the stabilising solution of the discrete Riccati equation
    of :func:`kalman_model` (C = (1, 0, 0)): the gain of the *current* estimator (predict,
    then correct with this sample's position), whose error obeys ẽ ← (I − L C) A ẽ.

    Parameters
    ----------
    dt : float
        Control period δt [s], > 0.
    b : float
        K/m [m/(s²·V)], nonzero.
    q : float
        Process noise density [m²/s⁵], > 0.
    r : float
        Measurement variance [m²], > 0.

    Returns
    -------
    (tuple of float, ndarray)
        L, and the eigenvalues of (I − L C) A (inside the unit circle).

    Raises
    ------
    ValueError
        For a setting outside those ranges, or if the Riccati equation has no stabilising
        solution (an observer whose error would not decay).

    Examples
    --------
    At 5 kHz on the thesis's encoder with the default q, the error's slowest mode
    decays at about 130 rad/s:

    >>> from frictionlib.params import KALMAN_Q
    >>> L, poles = kalman_gains(2e-4, 0.667 / 2.0, KALMAN_Q, Sensing().resolution ** 2 / 12)
    >>> round(float(-np.log(np.abs(poles).max()) / 2e-4), -1)
    130.0
    """
    from scipy.linalg import solve_discrete_are

    owner = "kalman_gains"
    dt = validate_number(owner, "dt", dt, low=0, low_open=True, allowed="period must be > 0 s")
    b = validate_number(owner, "b", b, allowed="K/m in m/(s²·V), nonzero")
    q = validate_number(owner, "q", q, low=0, low_open=True,
                        allowed="the process noise must be > 0 m²/s⁵")
    r = validate_number(owner, "r", r, low=0, low_open=True,
                        allowed="the measurement variance must be > 0 m²")
    A, _, Q = kalman_model(dt, b, q)
    C = np.array([[1.0, 0.0, 0.0]])
    try:
        with np.errstate(all="ignore"):  # a hopeless setting fails below, with a sentence
            P = solve_discrete_are(A.T, C.T, Q, np.array([[r]]))
    except (np.linalg.LinAlgError, ValueError) as error:
        raise ValueError(f"{owner}: no stabilising Kalman gain for q = {q!r} m²/s⁵, "
                         f"r = {r!r} m² at δt = {dt!r} s ({error}); choose q/r nearer 1e12 "
                         "1/s⁵") from None
    gain = (P @ C.T / (C @ P @ C.T + r)).ravel()
    poles = np.linalg.eigvals((np.eye(3) - np.outer(gain, C)) @ A)
    if not np.all(np.isfinite(gain)) or np.abs(poles).max() >= 1.0:
        raise ValueError(f"{owner}: the observer for q = {q!r} m²/s⁵, r = {r!r} m² at "
                         f"δt = {dt!r} s is not stable (|pole| = {np.abs(poles).max():.6g}); "
                         "choose q/r nearer 1e12 1/s⁵")
    return tuple(float(g) for g in gain), poles


class KalmanVelocityObserver:
    """A steady-state Kalman filter on the encoder position: the velocity for the controller.

    The observer the thesis asks for in §8.2 ("an observer for velocity … performance may
    be improved"), kept linear: the cart model ``ẍ = b u + d`` (b = K/m of
    ``sensing.observer_cart``) with the voltage u applied over the last period (what the DAC
    put out) and the unknown acceleration d — friction, the amplifier's faults, model error —
    as a random walk of density q (``sensing.kalman_q``). The position is measured with the
    variance r (``sensing.kalman_r``; one count's quantisation noise res²/12 by default).
    The constant gain L of :func:`kalman_gains` is the limit of the Kalman filter's gain
    (Kalman 1960; e.g. Franklin, Powell & Workman, *Digital Control of Dynamic Systems*,
    3rd ed., 1998, §9.4 "the current estimator"), computed once per run; each cycle
    predicts with the model and corrects with the new count (:func:`kalman_velocity_update`).

    Assumptions: d changes slowly against the observer's bandwidth (friction does not: it
    switches sign with v, which the estimate then follows with a lag set by q); the
    quantisation error is white with variance res²/12 (it is not at rest, where the count
    does not change: the model's prediction then carries the estimate).

    Parameters
    ----------
    sensing : Sensing
        With ``velocity_estimator="kalman"`` (its q, r and observer cart).
    dt : float
        Control period δt [s].

    Examples
    --------
    A cart at 0.1 m/s seen through an exact encoder at 1 kHz: the estimate converges on it.

    >>> from frictionlib import Sensing
    >>> obs = KalmanVelocityObserver(Sensing(counts_per_rev=None, velocity_estimator="kalman",
    ...                                      dac_bits=None), dt=1e-3)
    >>> _ = obs.reset(0.0)
    >>> v = [obs.update(k, 1e-4 * k) for k in range(1, 301)]
    >>> round(v[-1], 4)
    0.1
    """

    kernel = KALMAN_KERNEL

    def __init__(self, sensing: Sensing, dt: float) -> None:
        if sensing.velocity_estimator != "kalman":
            raise ValueError("KalmanVelocityObserver: the sensing's velocity_estimator is "
                             f"{sensing.velocity_estimator!r}; use Sensing.kalman() or "
                             "velocity_estimator='kalman'")
        cart = sensing.observer_cart or Cart()
        res = sensing.resolution
        r = sensing.kalman_r
        if r is None:
            r = EXACT_ENCODER_VARIANCE if res is None else res * res / 12.0
        self.b = cart.K / cart.m
        self.dt = dt
        self.gains, self.poles = kalman_gains(dt, self.b, sensing.kalman_q, r)
        self._ep = (1.0, float(dt), self.b, *self.gains)
        self._es = [0.0, 0.0, 0.0]

    @property
    def position(self) -> float:
        """The estimated position x̂ [m]."""
        return self._es[0]

    @property
    def value(self) -> float:
        """The estimate v̂ [m/s]."""
        return self._es[1]

    @property
    def disturbance(self) -> float:
        """The estimated disturbance acceleration d̂ [m/s²]."""
        return self._es[2]

    @property
    def bandwidth(self) -> float:
        """Decay rate of the observer's slowest error mode, −ln|λ|max/δt [rad/s]."""
        return float(-np.log(np.abs(self.poles).max()) / self.dt)

    def kernel_vector(self) -> list[float]:
        """The constants of the observer's law (what the compiled engine is given)."""
        return list(self._ep)

    def kernel_state(self) -> list[float]:
        """The law's state (x̂ [m], v̂ [m/s], d̂ [m/s²])."""
        return list(self._es)

    def reset(self, x_meas: float, v0: float = 0.0) -> float:
        """Start at the measured position x_meas [m] with velocity v0 [m/s], d̂ = 0."""
        return kalman_velocity_start(self._ep, self._es, x_meas, v0)

    def update(self, k: int, x_meas: float, u_prev: float = 0.0) -> float:
        """The estimate [m/s] at cycle k ≥ 1 from the measured position [m] and the voltage
        applied over the last period, u_prev [V]."""
        return kalman_velocity_update(self._ep, self._es, k, x_meas, u_prev)


def make_velocity_estimator(sensing: Sensing,
                            dt: float) -> VelocityEstimator | KalmanVelocityObserver:
    """The velocity estimator that ``sensing`` chooses, for control period dt [s].

    The one place both engines build it (:mod:`frictionlib.simulation.loop` and
    :mod:`frictionlib.simulation.kernel`): :class:`VelocityEstimator` (the thesis's finite
    difference and filter) or :class:`KalmanVelocityObserver`.

    Examples
    --------
    >>> type(make_velocity_estimator(Sensing(), 1e-3)).__name__
    'VelocityEstimator'
    >>> type(make_velocity_estimator(Sensing.kalman(), 1e-3)).__name__
    'KalmanVelocityObserver'
    """
    if sensing.velocity_estimator == "kalman":
        return KalmanVelocityObserver(sensing, dt)
    return VelocityEstimator(sensing, dt)
