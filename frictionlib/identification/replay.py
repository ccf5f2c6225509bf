"""A record's experiment replayed on a model, and how well the model follows the record.

- :func:`simulate_record` — the logged input replayed on a friction model (open loop), or
  the record's closed loop simulated with its controller;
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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import Cart, DirectionalLuGre, LuGre, Sensing
from ..plant import DEFAULT_MAX_SUBSTEP
from ..records import Record
from ..simulation import ConstantForce, simulate, simulate_imposed_velocity, simulate_open_loop
from ._numerics import as_1d
from .idim import IdimPrediction, _idim_settings, _parallel_filter, idim_regressor

__all__ = ["FitMetrics", "fit_metrics", "simulate_record", "position_error", "validate_model",
           "predict_force"]

#: A factory of a record's controller: ``controller(record)`` → a fresh controller.
ControllerFactory = Callable[[Record], Any]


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


def _held_input(record: Record) -> Callable[[float], float]:
    """The logged input as a function of time since the record's start, held between samples.

    Zero-order hold: at ``time`` [s] the value of sample ``round(time · f_s)`` (clipped to
    the record), each logged level held for one sample period as a DAC holds it.
    """
    n, fs, drive = record.n, record.sample_rate, record.input

    def voltage(time: float) -> float:
        return float(drive[min(n - 1, max(0, int(round(time * fs))))])

    return voltage


def simulate_record(record: Record, friction: LuGre | DirectionalLuGre, cart: Cart, *,
                    offset: float = 0.0, controller: ControllerFactory | None = None,
                    max_substep: float | None = None) -> np.ndarray:
    """Simulated position [m] of a record's experiment on a model, one value per sample.

    Open loop (no ``controller``): the logged input is replayed as a
    zero-order hold through :func:`frictionlib.simulate_open_loop`, from rest
    with relaxed bristles at x = 0; add ``record.x[0]`` to compare. Closed
    loop: ``controller(record)`` makes a fresh controller (it reads the
    record's reference itself) and :func:`frictionlib.simulate` runs it on the
    model from rest at ``record.x[0]``, the controller seeing positions
    quantised to the record's encoder count.

    Parameters
    ----------
    record : Record
    friction : LuGre or DirectionalLuGre
    cart : Cart
        Mass [kg] and force constant [N/V]; for a record whose input is a
        force, K is 1 N per input unit. The record's input is applied as
        logged (never saturated here: u_max is ignored).
    offset : float
        Constant force opposing the drive [N] (the IDIM offset:
        ``K u = m ẍ + F + offset``).
    controller : callable, optional
        ``controller(record)`` → a controller (see :mod:`frictionlib.simulation`).
    max_substep : float, optional
        Longest integrator sub-step [s] (default the library's, 0.1 ms).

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
    fs = record.sample_rate
    duration = (record.n - 1) / fs
    K = record.input_gain
    drive = record.input
    u_max = 2.0 * float(np.max(np.abs(drive))) + 1.0
    sim_cart = Cart(m=cart.m, K=K, u_max=u_max if controller is None else cart.u_max)
    kw: dict[str, Any] = dict(
        max_substep=DEFAULT_MAX_SUBSTEP if max_substep is None else max_substep, engine="auto")
    if offset:
        kw["external_force"] = ConstantForce(-float(offset))
    if controller is None:
        res = simulate_open_loop(_held_input(record), duration, fs, friction=friction,
                                 cart=sim_cart, sensing=Sensing.ideal(), **kw)
    else:
        res = simulate(controller(record), None, duration, fs, sensing=_record_sensing(record),
                       friction=friction, cart=sim_cart,
                       initial_state=(float(record.x[0]), 0.0, 0.0), **kw)
    x = res.data["x"].to_numpy()
    return x[:record.n]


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
                   max_substep: float | None = None) -> FitMetrics:
    """Fit metrics of a model on a record: simulate its experiment and compare positions.

    Open loop, the constant offset (start position within a count) is removed
    by least squares before comparing, as in :func:`identify`; closed loop
    the comparison is absolute (the benchmark's simulation error).

    Returns
    -------
    FitMetrics
    """
    x_sim = simulate_record(record, friction, cart, offset=offset, controller=controller,
                            max_substep=max_substep)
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
