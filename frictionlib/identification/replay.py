"""A record's experiment replayed on a model, and how well the model follows the record.

- :func:`input_levels`, :data:`INPUT_HOLDS` — how the logged input reached the plant: held
  over each sample period (zero-order hold, a DAC) or varying linearly between samples (a
  continuous signal logged at its samples), and an input delay;
- :func:`simulate_record` — the logged input replayed on a friction model (open loop), or
  the record's closed loop simulated with its controller; :func:`replay_batch` — many
  models (or disturbances) on one record at once, in parallel through
  :func:`frictionlib.simulate_batch`;
- :func:`position_error` — simulated minus measured position (open loop with the unknown
  start offset profiled out), the residual the output-error fit minimises;
- :func:`fit_metrics`, :func:`validate_model` — RMS error, NRMSE, fit index and the EMPS
  benchmark's relative error (:class:`FitMetrics`);
- :func:`predict_force` — the drive force a LuGre model predicts from the measured motion
  (direct validation, the counterpart of :func:`~frictionlib.identification.idim_predict`).

SI units throughout: s, m, N, V, kg.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import Cart, DirectionalLuGre, LuGre, Rig, Sensing
from ..plant import DEFAULT_MAX_SUBSTEP
from ..records import Record
from ..simulation import (
    ConstantForce,
    OpenLoop,
    SimulationError,
    simulate,
    simulate_batch,
    simulate_imposed_velocity,
)
from ._numerics import as_1d
from .idim import IdimPrediction, _idim_settings, _parallel_filter, idim_regressor

__all__ = ["FitMetrics", "fit_metrics", "INPUT_HOLDS", "input_levels", "Replay",
           "replay_batch", "simulate_record", "position_error", "validate_model",
           "predict_force"]

#: A factory of a record's controller: ``controller(record)`` → a fresh controller.
ControllerFactory = Callable[[Record], Any]

#: How a logged open-loop input reached the plant between its samples: ``"zoh"`` held
#: (a DAC's zero-order hold: sample k acts over [t_k, t_k+1)), ``"linear"`` varying linearly
#: from sample to sample (a continuous signal logged at its samples; a first-order hold).
INPUT_HOLDS: tuple[str, str] = ("zoh", "linear")


@dataclass(frozen=True)
class FitMetrics:
    """How well simulated positions follow measured ones.

    Attributes
    ----------
    name : str
        The record.
    n : int
        Samples compared.
    rms : float
        RMS of simulated − measured [m].
    max_abs : float
        Largest |simulated − measured| [m].
    nrmse : float
        rms / standard deviation of the measured positions [%].
    fit : float
        Fit index ``100 (1 − ‖e‖/‖y − ȳ‖)`` [%] (100 % perfect, 0 % as good as
        the mean; negative: worse than the mean).
    relative : float
        ``100 ‖e‖/‖y‖`` [%], the EMPS benchmark's relative simulation error.
    """

    name: str
    n: int
    rms: float
    max_abs: float
    nrmse: float
    fit: float
    relative: float

    def as_row(self) -> dict[str, Any]:
        """A table row with units in the keys."""
        return {"record": self.name, "samples": self.n, "RMS error [µm]": self.rms * 1e6,
                "max |error| [µm]": self.max_abs * 1e6, "NRMSE [%]": self.nrmse,
                "fit index [%]": self.fit, "relative error [%]": self.relative}


def fit_metrics(measured: Any, simulated: Any, name: str = "record") -> FitMetrics:
    """RMS error [m], NRMSE [%], fit index [%] and relative error [%] of a simulation.

    Parameters
    ----------
    measured, simulated : array_like
        Positions [m], same length.
    name : str
        Label.

    Returns
    -------
    FitMetrics

    Examples
    --------
    >>> import numpy as np
    >>> y = np.sin(np.linspace(0, 6, 601))
    >>> fm = fit_metrics(y, y + 0.05)
    >>> round(fm.rms, 6), round(fm.fit, 2)
    (0.05, 93.08)
    """
    y = as_1d("measured", measured, "fit_metrics")
    s = as_1d("simulated", simulated, "fit_metrics")
    if y.shape != s.shape:
        raise ValueError(f"fit_metrics: {y.size} measured but {s.size} simulated samples")
    e = s - y
    rms = float(np.sqrt(np.mean(e**2)))
    spread = float(np.linalg.norm(y - y.mean()))
    norm_y = float(np.linalg.norm(y))
    if spread == 0 or norm_y == 0:
        raise ValueError("fit_metrics: the measured positions are constant; no fit index")
    return FitMetrics(name=str(name), n=int(y.size), rms=rms, max_abs=float(np.max(np.abs(e))),
                      nrmse=100.0 * rms / float(np.std(y)),
                      fit=100.0 * (1.0 - float(np.linalg.norm(e)) / spread),
                      relative=100.0 * float(np.linalg.norm(e)) / norm_y)


def _record_sensing(record: Record) -> Sensing:
    if record.resolution is None:
        return Sensing.ideal()
    # One count of `resolution` metres: 2π r / counts_per_rev with one count per revolution.
    return Sensing(counts_per_rev=1, pulley_radius=record.resolution / (2.0 * math.pi),
                   dac_bits=None)


def input_levels(record: Record, input_hold: str = "zoh") -> np.ndarray:
    """The input level acting over each sample period [V or N], by the input convention.

    ``"zoh"``: the logged samples themselves (sample k acts over [t_k, t_k+1)).
    ``"linear"``: the mean of the straight line from sample k to sample k + 1 over that
    period, (u_k + u_k+1)/2 — the same impulse per period as the first-order hold; the
    ramp inside the period, which moves the cart by about K Δu δt²/(12 m) (10⁻¹⁰ m for a
    step Δu of 10 mV on the lab cart), is left out. The last sample is held.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(60) / 1000.0
    >>> rec = Record(t=t, x=t**2, force=np.arange(60.0))
    >>> input_levels(rec, "linear")[:3].tolist(), input_levels(rec)[:3].tolist()
    ([0.5, 1.5, 2.5], [0.0, 1.0, 2.0])
    """
    if input_hold not in INPUT_HOLDS:
        raise ValueError(f"input_levels: input_hold = {input_hold!r}; allowed: "
                         f"{', '.join(INPUT_HOLDS)} (held over each sample, or linear between "
                         "samples)")
    a = np.asarray(record.input, dtype=float)
    if input_hold == "zoh":
        return a.copy()
    out = a.copy()
    out[:-1] = 0.5 * (a[:-1] + a[1:])
    return out


def _delayed(levels: np.ndarray, delay: float, dt: float) -> tuple[np.ndarray, float]:
    """(levels, rig delay [s] ≥ 0) that apply ``levels`` ``delay`` seconds late.

    A negative delay (the force leads the logged time stamps) advances the levels by whole
    samples (the last one held) and delays them again by the remaining fraction of a period,
    which :class:`~frictionlib.params.Rig` applies exactly.
    """
    periods = delay / dt
    whole = math.floor(periods + 1e-9)
    if whole >= 0:
        return levels, max(0.0, float(delay))
    ahead = min(-whole, levels.size - 1)
    shifted = np.concatenate([levels[ahead:], np.full(ahead, levels[-1])])
    return shifted, max(0.0, (periods - whole) * dt)


class _SampleTable:
    """Levels by sample time: the voltage an :class:`~frictionlib.simulation.OpenLoop` plays.

    ``table(t)`` is the level of the sample nearest to t, held (the readable loop's call);
    :meth:`played` gives the levels at many times at once by indexing. The compiled engine
    asks an OpenLoop for ``played(times)`` before the run, which calls the voltage once per
    sample in Python (a tenth of a second for 20 000 samples, longer than the kernel's run of
    the record) unless the voltage has a ``played`` of its own, as this table has, with the
    same values (the sample k/f_s of each time, as ``table(t)`` gives).
    """

    def __init__(self, levels: np.ndarray, sample_rate: float) -> None:
        self._levels = np.ascontiguousarray(levels, dtype=float)
        self._rate = float(sample_rate)

    def __call__(self, time: float) -> float:
        k = int(round(time * self._rate))
        return float(self._levels[min(self._levels.size - 1, max(0, k))])

    def played(self, times: np.ndarray) -> np.ndarray:
        """The level [V] of the nearest sample at each of ``times`` [s], held at the ends."""
        k = np.rint(np.asarray(times, dtype=float) * self._rate).astype(np.int64)
        return self._levels[np.clip(k, 0, self._levels.size - 1)]


def open_loop(levels: np.ndarray, sample_rate: float) -> OpenLoop:
    """An :class:`~frictionlib.simulation.OpenLoop` playing ``levels`` [V], sample k held over
    [k/f_s, (k+1)/f_s), whose samples the compiled engine reads by indexing (no Python call
    per sample: the table has a vectorised ``played``, which OpenLoop.played uses).

    Examples
    --------
    >>> ol = open_loop(np.array([0.0, 1.0, 2.0]), 1000.0)
    >>> ol.update(0.0011, 0.0, 0.0, 0.0), ol.played(np.array([0.0, 0.002, 0.01])).tolist()
    (1.0, [0.0, 2.0, 2.0])
    """
    # The table's own played() gathers the same values as calling it at each time, by
    # indexing: OpenLoop.played uses it.
    return OpenLoop(_SampleTable(levels, sample_rate))


@dataclass(frozen=True)
class Replay:
    """One model run on a record by :func:`replay_batch`.

    Attributes
    ----------
    friction : LuGre or DirectionalLuGre
    m : float
        Mass [kg].
    offset : float
        Constant force opposing the drive [N].
    delay : float
        Input delay [s] (negative: the force leads the logged time stamps; open loop only).
    extra : ndarray or None
        A force [N] per sample added to the drive and not logged (an unlogged
        disturbance), held over each sample period.
    """

    friction: LuGre | DirectionalLuGre
    m: float
    offset: float = 0.0
    delay: float = 0.0
    extra: np.ndarray | None = None


def _open_loop_batch(record: Record, cases: Sequence[Replay], input_hold: str,
                     max_substep: float, executor: Any) -> list[Any]:
    fs, K = record.sample_rate, record.input_gain
    dt = 1.0 / fs
    base = input_levels(record, input_hold)
    controllers, rigs, carts = [], [], []
    u_peak = 0.0
    for c in cases:
        levels = base - c.offset / K
        if c.extra is not None:
            levels = levels + np.asarray(c.extra, dtype=float) / K
        levels, lag = _delayed(levels, c.delay, dt)
        u_peak = max(u_peak, float(np.max(np.abs(levels))))
        controllers.append(open_loop(levels, fs))
        rigs.append(Rig(delay=lag) if lag > 0 else None)
        carts.append(c.m)
    # The input is applied as logged, never saturated: a limit far above it.
    u_max = 2.0 * u_peak + 1.0
    kw: dict[str, Any] = {} if executor is None else {"executor": executor}
    runs = simulate_batch(controllers, None, (record.n - 1) / fs, fs, sensing=Sensing.ideal(),
                          friction=[c.friction for c in cases], cart=Cart(K=K, u_max=u_max),
                          plant_cart=[Cart(m=m, K=K, u_max=u_max) for m in carts],
                          rig=rigs if any(r is not None for r in rigs) else None,
                          max_substep=max_substep, errors="return", engine="auto", **kw)
    return [r if isinstance(r, SimulationError) else r.data["x"].to_numpy()[:record.n]
            for r in runs]


class _Disturbed:
    """external_force of a closed-loop replay: −offset plus an unlogged force per sample [N]."""

    def __init__(self, offset: float, extra: np.ndarray, sample_rate: float) -> None:
        self._extra, self._rate, self._offset = extra, sample_rate, offset

    def __call__(self, t: float, x: float, v: float) -> float:
        k = min(self._extra.size - 1, max(0, int(round(t * self._rate))))
        return float(self._extra[k]) - self._offset


def _closed_loop_run(record: Record, case: Replay, controller: ControllerFactory,
                     cart: Cart, max_substep: float) -> Any:
    fs = record.sample_rate
    force: Any = None
    if case.extra is not None:
        force = _Disturbed(case.offset, np.asarray(case.extra, dtype=float), fs)
    elif case.offset:
        force = ConstantForce(-float(case.offset))
    rig = Rig(delay=case.delay) if case.delay > 0 else None
    try:
        res = simulate(controller(record), None, (record.n - 1) / fs, fs,
                       sensing=_record_sensing(record), friction=case.friction,
                       cart=Cart(m=case.m, K=record.input_gain, u_max=cart.u_max),
                       initial_state=(float(record.x[0]), 0.0, 0.0), max_substep=max_substep,
                       external_force=force, rig=rig, engine="auto")
    except SimulationError as error:
        return error
    return res.data["x"].to_numpy()[:record.n]


def _replays(record: Record, cases: Sequence[Replay], input_hold: str,
             controller: ControllerFactory | None, cart: Cart | None,
             max_substep: float | None, executor: Any) -> list[Any]:
    """Positions per case, or the SimulationError of a case that diverged."""
    if not isinstance(record, Record):
        raise ValueError(f"replay_batch: record = {record!r} must be a Record")
    cases = list(cases)
    if not cases:
        return []
    substep = DEFAULT_MAX_SUBSTEP if max_substep is None else float(max_substep)
    if controller is None:
        return _open_loop_batch(record, cases, input_hold, substep, executor)
    if any(c.delay < 0 for c in cases):
        raise ValueError("replay_batch: a closed loop cannot lead its own output: the delay "
                         "must be >= 0 s")
    cart = Cart() if cart is None else cart
    return [_closed_loop_run(record, c, controller, cart, substep) for c in cases]


def replay_batch(record: Record, cases: Sequence[Replay], *, input_hold: str = "zoh",
                 controller: ControllerFactory | None = None, cart: Cart | None = None,
                 max_substep: float | None = None,
                 executor: Any = None) -> list[np.ndarray | None]:
    """Simulated positions [m] of one record's experiment on many models at once.

    Open loop, the scenarios run side by side in the compiled kernel on all cores
    (:func:`frictionlib.simulate_batch`): each replays the record's input by
    ``input_hold`` (:func:`input_levels`), less its offset force, plus its unlogged
    ``extra`` force, ``delay`` seconds late (a :class:`~frictionlib.params.Rig` delay; a
    negative one advances the input), from rest at x = 0 with relaxed bristles. Closed
    loop (``controller``), each runs :func:`frictionlib.simulate` with a fresh
    ``controller(record)`` from rest at ``record.x[0]`` (the readable loop runs a
    controller the kernel does not contain, one scenario after the other).

    Parameters
    ----------
    record : Record
    cases : sequence of Replay
    input_hold : {"zoh", "linear"}
    controller : callable, optional
        ``controller(record)`` for a closed-loop record.
    cart : Cart, optional
        The voltage limit of a closed loop (default :class:`Cart`'s 24 V).
    max_substep : float, optional
        Longest integrator sub-step [s] (default the library's 0.1 ms).
    executor : optional
        Passed on to :func:`frictionlib.simulate_batch` (open loop) when given.

    Returns
    -------
    list of ndarray or None
        Positions at the record's sample times, None for a run that diverged.
    """
    return [None if isinstance(x, SimulationError) else x
            for x in _replays(record, cases, input_hold, controller, cart, max_substep,
                              executor)]


def simulate_record(record: Record, friction: LuGre | DirectionalLuGre, cart: Cart, *,
                    offset: float = 0.0, controller: ControllerFactory | None = None,
                    max_substep: float | None = None, input_hold: str = "zoh",
                    delay: float = 0.0) -> np.ndarray:
    """Simulated position [m] of a record's experiment on a model, one value per sample.

    Open loop (no ``controller``): the logged input is replayed by ``input_hold``
    (:func:`input_levels`: held, or linear between samples), ``delay`` seconds late,
    through the compiled kernel, from rest with relaxed bristles at x = 0; add
    ``record.x[0]`` to compare. Closed loop: ``controller(record)`` makes a fresh
    controller (it reads the record's reference itself) and :func:`frictionlib.simulate`
    runs it on the model from rest at ``record.x[0]``, the controller seeing positions
    quantised to the record's encoder count.

    Parameters
    ----------
    record : Record
    friction : LuGre or DirectionalLuGre
    cart : Cart
        Mass [kg] and force constant [N/V]; for a record whose input is a
        force, K is 1 N per input unit. Open loop the record's input is applied
        as logged (never saturated: u_max is ignored).
    offset : float
        Constant force opposing the drive [N] (the IDIM offset:
        ``K u = m ẍ + F + offset``).
    controller : callable, optional
        ``controller(record)`` → a controller (see :mod:`frictionlib.simulation`).
    max_substep : float, optional
        Longest integrator sub-step [s] (default the library's, 0.1 ms).
    input_hold : {"zoh", "linear"}
        The input convention (:data:`INPUT_HOLDS`), open loop.
    delay : float
        Input delay [s]; negative (open loop only) when the force leads the time stamps.

    Returns
    -------
    ndarray
        Positions [m] at the record's sample times.

    Raises
    ------
    SimulationError
        If the run diverges.
    """
    if not isinstance(record, Record):
        raise ValueError(f"simulate_record: record = {record!r} must be a Record")
    x = _replays(record, [Replay(friction, cart.m, float(offset), float(delay))], input_hold,
                 controller, cart, max_substep, None)[0]
    if isinstance(x, SimulationError):
        raise x
    return x


def position_error(record: Record, x_sim: np.ndarray, closed_loop: bool) -> np.ndarray:
    """Simulated − measured position [m]; open loop the unknown start offset is profiled out."""
    if closed_loop:
        return x_sim - record.x
    e = x_sim + record.x[0] - record.x
    # A constant is not a model property: the start position within the first encoder
    # count (or a sensor offset) is unknown, so its least-squares value is removed.
    return e - e.mean()


def validate_model(friction: LuGre | DirectionalLuGre, cart: Cart, record: Record, *,
                   offset: float = 0.0, controller: ControllerFactory | None = None,
                   max_substep: float | None = None, input_hold: str = "zoh",
                   delay: float = 0.0) -> FitMetrics:
    """Fit metrics of a model on a record: simulate its experiment and compare positions.

    Open loop, the constant offset (start position within a count) is removed
    by least squares before comparing, as in :func:`identify`; closed loop
    the comparison is absolute (the benchmark's simulation error). ``input_hold`` and
    ``delay`` as for :func:`simulate_record`.

    Returns
    -------
    FitMetrics
    """
    x_sim = simulate_record(record, friction, cart, offset=offset, controller=controller,
                            max_substep=max_substep, input_hold=input_hold, delay=delay)
    closed = controller is not None
    e = position_error(record, x_sim, closed)
    return fit_metrics(record.x, record.x + e, record.name)


def predict_force(friction: LuGre | DirectionalLuGre, cart: Cart, record: Record, *,
                  offset: float = 0.0, cutoff_hz: float = 100.0, order: int = 4,
                  decimation: int = 10, edge: int | None = None) -> IdimPrediction:
    """Drive force predicted from the measured motion by a LuGre model (direct validation).

    The counterpart of :func:`idim_predict` for a dynamic friction model:
    ``K u = m q̈ + F + offset`` with q̇, q̈ from the zero-phase filtered
    position (the IDIM recipe), the bristle state z integrated along the
    filtered velocity (eq. 4.1, :func:`frictionlib.simulate_imposed_velocity`,
    from z = 0) and F by eq. (4.2); prediction and measured force are then
    low-passed and decimated alike, as in :func:`idim_ls`.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre
    cart : Cart
        Mass [kg].
    record : Record
    offset : float
        Constant force [N].
    cutoff_hz, order, decimation, edge
        As for :func:`idim_ls`.

    Returns
    -------
    IdimPrediction
    """
    if not isinstance(record, Record):
        raise ValueError(f"predict_force: record = {record!r} must be a Record")
    t = record.t
    fs, cutoff_hz, edge = _idim_settings(t, cutoff_hz, order, decimation, edge)
    _, qd, qdd = idim_regressor(record.x, fs, cutoff_hz=cutoff_hz, order=order)
    tt = t - t[0]
    path = simulate_imposed_velocity(lambda s: np.interp(s, tt, qd), (record.n - 1) / fs,
                                     sample_rate=fs, friction=friction)
    friction_force = path["F"].to_numpy()[:record.n]
    predicted = cart.m * qdd + friction_force + offset
    filtered = _parallel_filter(np.column_stack([predicted, record.drive_force]), decimation,
                                edge)
    t_d = t[edge:t.size - edge][::decimation][:filtered.shape[0]]
    measured = filtered[:, 1]
    return IdimPrediction(t=t_d, measured=measured, predicted=filtered[:, 0],
                          relative_error=float(np.linalg.norm(measured - filtered[:, 0])
                                               / np.linalg.norm(measured)))
