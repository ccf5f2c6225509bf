"""The sampled-data loop in plain Python: the readable reference of both engines.

At t_k = k/f_s the controller sees the measurements taken at t_k; its voltage passes
saturation and the DAC and is held until t_{k+1}, while the plant is integrated by its
``step``. One record per control sample (or per ``record_every``). The compiled kernel,
:mod:`frictionlib.simulation.kernel`, runs the same arithmetic for the built-in pieces.

This module knows no controller, no plant class and no experiment: it calls
``controller.update``, ``plant.step`` and the sensing functions it is given.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ..params import Cart, Rig, Sensing
from ..references import RefSample
from ..sensing import Actuator, dac, encoder_position, make_velocity_estimator, saturate
from . import memory
from .contract import (
    POSITION_BOUND,
    VELOCITY_BOUND,
    SimulationError,
    _bad_voltage,
    _controller_name,
    _divergence,
    _not_a_voltage,
)
from .memory import segments

__all__ = ["python_run", "python_segments", "segments"]

_Arrays = npt.NDArray[np.float64]
#: (x [m], v [m/s], z [m]): z a float, or an array for a GMS plant's blocks.
_State = tuple[float, float, float | _Arrays]
#: ``sample(B, E)``: the times and reference arrays of samples B ≤ k < E.
_Sampler = Callable[[int, int], tuple[_Arrays, tuple[_Arrays, ...]]]
#: ``emit(record, times, refs)``: one segment's record with its times and reference.
_Emitter = Callable[[dict[str, np.ndarray | None], _Arrays, tuple[_Arrays, ...]], object]

def _checked_voltage(controller, t, u_cmd, x, v, z):
    """u_cmd [V] as a float if it is one real finite number, else the error (the slow path).

    The loop calls it only when ``type(u_cmd) is not float`` or it is out of range, so a
    controller that returns floats costs one type test per sample.
    """
    if isinstance(u_cmd, np.ndarray) and u_cmd.ndim == 0 and u_cmd.dtype.kind in "fiu":
        u_cmd = u_cmd[()]
    if isinstance(u_cmd, (bool, np.bool_)) or not isinstance(u_cmd, numbers.Real):
        raise _not_a_voltage(t, u_cmd, x, v, z, controller=controller)
    u = float(u_cmd)
    if not -1e300 < u < 1e300:
        raise _bad_voltage(t, u, x, v, z, controller=controller)
    return u




def _note_where(error, controller, call, t, state):
    """Say on ``error`` (add_note, the traceback kept) which call raised it, when and where."""
    x, v, z = state
    error.add_note(f"(raised in {_controller_name(controller)}.{call} at t = {t:.6g} s of the "
                   f"simulation, state x = {x!r} m, v = {v!r} m/s, z = {z!r} m)")




def _scalar_checker(z_bound):
    def check(t, x, v, z):
        if not (-POSITION_BOUND < x < POSITION_BOUND and -VELOCITY_BOUND < v < VELOCITY_BOUND
                and -z_bound < z < z_bound):
            raise _divergence(t, x, v, z)
    return check


class _Apparatus:
    """What stands between plant and controller in one segment of the Python loop.

    ``measure(x)`` the encoder; ``sense(x, z, k)`` instead of it where the rig moves the
    encoder (to the motor's pulley) or adds count errors (None otherwise); ``dac(u)``;
    the velocity ``estimator`` (or the exact velocity); ``actuator`` the amplifier and delay
    of the rig (None: the force is K u at once).
    """

    __slots__ = ("measure", "sense", "dac", "estimator", "exact_velocity", "actuator")

    def __init__(self, measure, sense, dac, estimator, exact_velocity, actuator):
        self.measure, self.sense, self.dac = measure, sense, dac
        self.estimator, self.exact_velocity, self.actuator = estimator, exact_velocity, actuator


def _loop(plant, controller, refs, times, dt, cart, apparatus, state, external_force, check,
          record_every=1, start=0, stop=None, u_prev=0.0):
    """The sampled-data loop of one run (Python floats): the readable reference.

    Runs the control samples ``start ≤ k < stop`` of ``times`` (all by
    default) and records every ``record_every``-th one; returns the record
    (lists) with ``"state"``, the (x, v, z) the plant reached, and ``"u_last"``, the
    voltage applied over the last period (``u_prev`` of the next segment: the estimator
    is told the voltage applied before each measurement). Long runs call it once per
    segment (:func:`python_segments`). :mod:`frictionlib.simulation.kernel` compiles the
    same loop for the built-in pieces.
    """
    n = len(times)
    stop = n if stop is None else stop
    first = -(-start // record_every)
    n_rec = -(-stop // record_every) - first
    x, v, z = state
    K = cart.K
    measure, sense, dac = apparatus.measure, apparatus.sense, apparatus.dac
    estimator, exact_velocity = apparatus.estimator, apparatus.exact_velocity
    actuator = apparatus.actuator
    update = controller.update
    step = plant.step
    has_zhat = hasattr(controller, "z_hat")
    rec = {name: [None] * n_rec for name in ("x", "v", "z", "u", "u_cmd", "x_meas", "v_est")}
    rec["z_hat"] = [None] * n_rec if has_zhat else None
    rx, rv, rz, ru, ruc, rxm, rve = (rec[k] for k in ("x", "v", "z", "u", "u_cmd", "x_meas",
                                                      "v_est"))
    rzh = rec["z_hat"]
    k = start
    try:
        for k in range(start, stop):
            t = times[k]
            x_meas = measure(x) if sense is None else sense(x, z, k)
            if k:
                v_est = v if exact_velocity else estimator.update(k, x_meas, u_prev)
            else:
                v_est = v if exact_velocity else estimator.reset(x_meas, 0.0)
            try:
                u_cmd = update(t, x_meas, v_est, refs[k])
            except Exception as error:  # the learner's bug, with where and when it happened
                _note_where(error, controller, "update", t, (x, v, z))
                raise
            if type(u_cmd) is not float or not -1e300 < u_cmd < 1e300:
                u_cmd = _checked_voltage(controller, t, u_cmd, x, v, z)
            u = dac(u_cmd)
            if not k % record_every:
                j = k // record_every - first
                rx[j] = x
                rv[j] = v
                rz[j] = z
                ru[j] = u
                ruc[j] = u_cmd
                rxm[j] = x_meas
                rve[j] = v_est
                if has_zhat:
                    rzh[j] = controller.z_hat
            u_prev = u
            if k + 1 < n:
                if actuator is None:
                    f = K * u if external_force is None else K * u + external_force(t, x, v)
                    x, v, z = step(x, v, z, f, dt)
                else:  # the rig's amplifier and delay: the period in one or two pieces
                    ext = 0.0 if external_force is None else external_force(t, x, v)
                    for f, span in actuator.pieces(u):
                        x, v, z = step(x, v, z, f + ext, span)
                check(times[k + 1], x, v, z)
    except KeyboardInterrupt as interrupt:
        # Ctrl-C (the notebook's stop button): hand up the record of the samples before k.
        interrupt.loop_record = (rec, k)
        raise
    except SimulationError as error:
        # Diverged after recording sample k (the error's time is the next sample's), or a bad
        # voltage at sample k before recording it: hand up the samples recorded in full.
        error.loop_record = (rec, k + 1 if error.t is not None and error.t > times[k] else k)
        raise
    rec["state"] = (x, v, z)
    rec["u_last"] = u_prev
    return rec



def _make_dac(sensing, cart):
    if sensing.dac_bits is None:
        return lambda u: saturate(u, cart.u_max)
    return dac(cart.u_max, sensing.dac_bits)


def _as_arrays(rec, rows=None):
    """A record of lists as float arrays (the first ``rows``); z_hat stays None if absent."""
    return {name: None if values is None else np.array(values[:rows], dtype=float)
            for name, values in rec.items() if name not in ("state", "u_last")}


def _measurer(sensing):
    """The encoder as a function x [m] → x_meas [m]."""
    res = sensing.resolution
    if res is None:
        return float
    inv_res, phase = 1.0 / res, sensing.encoder_phase

    def measure(x):
        return encoder_position(x, res, inv_res, phase)
    return measure


def _sensor(plant, measure, resolution, offsets, begin):
    """``sense(x, z, k)`` for the rig's encoder (side and count errors), or None without one.

    ``offsets`` are the count errors of every sample (None without faults); ``begin`` the
    global index of this segment's local sample 0.
    """
    side = getattr(plant, "encoder_position", None)
    if side is None and offsets is None:
        return None

    def sense(x, z, k):
        x_meas = measure(x if side is None else side(x, z))
        if offsets is not None:
            x_meas += resolution * offsets[begin + k]
        return x_meas
    return sense


def _checker(plant, z_bound, z0):
    """The divergence check of a plant: z itself, its largest block (GMS), or its own
    ``deflection(z)`` (a compliant plant's cart side)."""
    check = scalar_check = _scalar_checker(z_bound)
    deflection = getattr(plant, "deflection", None)
    if deflection is not None:

        def check(t, x, v, z):
            scalar_check(t, x, v, deflection(z))
    elif np.ndim(z0):  # a GMS plant: z holds one deflection per block; bound the largest

        def check(t, x, v, z):
            scalar_check(t, x, v, float(np.abs(z).max()))
    return check


def python_segments(controller: object, sample: _Sampler, n: int, dt: float, sensing: Sensing,
                    cart: Cart, plant: object, state: _State,
                    external_force: Callable[[float, float, float], float] | None, z_bound: float,
                    record_every: int, emit: _Emitter, length: int | None = None,
                    rig: Rig | None = None) -> None:
    """Run the Python loop over samples 0 ≤ k < n segment by segment (:func:`segments`).

    ``sample(B, E)`` gives the times and reference arrays of samples B ≤ k < E;
    ``emit(record, times, refs)`` gets each segment's record (float arrays)
    with the times and reference of its recorded samples. Only one segment's
    Python lists exist at a time. Ctrl-C: the part of the segment recorded so
    far is emitted and the KeyboardInterrupt re-raised with ``samples_done``.
    ``rig`` (a :class:`~frictionlib.params.Rig`) adds its amplifier, delay and encoder
    faults; its plant effects are in ``plant`` already.
    """
    measure = _measurer(sensing)
    check = _checker(plant, z_bound, state[2])
    faults = None if rig is None else rig.encoder_faults
    offsets = None if faults is None else faults.count_offsets(n).tolist()
    actuator = Actuator(rig, cart, dt)
    dac_fn = _make_dac(sensing, cart)
    estimator = make_velocity_estimator(sensing, dt)
    length = memory.PY_SEGMENT if length is None else length
    done = 0  # samples whose record was emitted
    u_prev = 0.0
    try:
        for begin, k0, k1, end in segments(n, length, math.lcm(record_every,
                                                               sensing.velocity_every)):
            times, refs = sample(begin, end)
            start, stop = k0 - begin, k1 - begin
            first = -(-start // record_every) * record_every  # first recorded sample, local
            apparatus = _Apparatus(measure, _sensor(plant, measure, sensing.resolution,
                                                    offsets, begin), dac_fn, estimator,
                                   sensing.exact_velocity,
                                   None if actuator.is_ideal else actuator)
            try:
                rec = _loop(plant, controller, list(map(RefSample, *(a.tolist() for a in refs))),
                            times.tolist(), dt, cart, apparatus, state, external_force, check,
                            record_every, start, stop, u_prev)
            except (KeyboardInterrupt, SimulationError) as stop_:
                # what was recorded before the stop (Ctrl-C, divergence) is emitted: a stream
                # keeps it
                rec, k = stop_.__dict__.pop("loop_record", (None, start))
                if rec is not None:
                    rows = max(0, -(-k // record_every) - first // record_every)
                    emit(_as_arrays(rec, rows), times[first:k:record_every],
                         tuple(a[first:k:record_every] for a in refs))
                    done = begin + k
                raise
            state, u_prev = rec["state"], rec["u_last"]
            emit(_as_arrays(rec), times[first:stop:record_every],
                 tuple(a[first:stop:record_every] for a in refs))
            done = k1
    except KeyboardInterrupt as interrupt:
        interrupt.samples_done = done  # type: ignore[attr-defined]  # read by run.py
        raise


class _MemorySink:
    """Collects the segments of a run's record; ``record()`` joins them."""

    def __init__(self):
        self.parts = []

    def add(self, rec, times=None, refs=None):
        self.parts.append(rec)

    def record(self):
        if not self.parts:
            return {name: np.empty(0) for name in ("x", "v", "z", "u", "u_cmd", "x_meas",
                                                   "v_est", "z_hat")}
        out = {}
        for name in self.parts[0]:
            if self.parts[0][name] is None:
                out[name] = None
            else:
                out[name] = np.concatenate([p[name] for p in self.parts])
                for p in self.parts:  # free each segment as soon as it is copied
                    p[name] = None
        self.parts = []
        return out


def _slices(times, ref_arrays):
    """sample(B, E) over arrays sampled before the run."""
    def sample(begin, end):
        return times[begin:end], tuple(a[begin:end] for a in ref_arrays)
    return sample


def python_run(controller: object, times: _Arrays, ref_arrays: tuple[_Arrays, ...], dt: float,
               sensing: Sensing, cart: Cart, plant: object, state: _State,
               external_force: Callable[[float, float, float], float] | None, z_bound: float,
               record_every: int = 1, rig: Rig | None = None) -> dict[str, _Arrays | None]:
    """One run through the Python loop: the record as a dict of float arrays.

    Ctrl-C: the KeyboardInterrupt carries ``partial_record`` (the samples before
    it) and ``samples_done``.
    """
    sink = _MemorySink()
    try:
        python_segments(controller, _slices(times, ref_arrays), len(times), dt, sensing, cart,
                        plant, state, external_force, z_bound, record_every, sink.add,
                        rig=rig)
    except KeyboardInterrupt as interrupt:
        interrupt.partial_record = sink.record()  # type: ignore[attr-defined]  # run.py
        raise
    return sink.record()


