"""The simulation's contract: what the loop, the compiled kernel and their callers share.

Errors and warnings, the status codes and error vector of the kernel, the divergence
bounds, the layout of a record (its columns and the kernel's rows) and the sentences that
name a failure. Everything in :mod:`frictionlib.simulation` imports this module; it
imports nothing of the package (no circle: ``tests/test_architecture.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .. import friction as fr
from ..params import validate_number

__all__ = ["SimulationError", "ControllerError", "SimulationInterrupted", "EngineWarning",
           "SimulationResult", "COLUMNS", "REC_ROWS", "POSITION_BOUND", "VELOCITY_BOUND",
           "OK", "DIVERGED", "BAD_VOLTAGE", "ERR_LEN", "ENGINES", "INSTALL_HINT",
           "check_run_args"]

#: Columns of :attr:`SimulationResult.data`, one row per control sample.
COLUMNS = ("t", "x", "v", "z", "F", "u", "u_cmd", "x_d", "v_d", "a_d", "x_meas", "v_est",
           "z_hat")


#: Default bound on |x| [m] beyond which a run is declared divergent (the
#: track is about 2 m long).
POSITION_BOUND = 5.0


#: Bound on |v| [m/s]: the no-load speed of the cart is about 3.5 m/s.
VELOCITY_BOUND = 100.0


class SimulationError(RuntimeError):
    """A run diverged: a non-finite or out-of-bound state or control voltage.

    The message names the time and the state; the same values are attributes.

    Attributes
    ----------
    t : float or None
        Time of the offending sample [s].
    state : tuple of float or None
        (x, v, z) there [m, m/s, m].
    u_cmd : float or None
        The controller's voltage [V] when that was the problem.
    scenario : int or None
        Index in a batch (:func:`simulate_batch`).
    """

    def __init__(self, message: str, t: float | None = None,
                 state: tuple[float, float, float] | None = None, u_cmd: float | None = None,
                 scenario: int | None = None, controller: str | None = None) -> None:
        super().__init__(message)
        self.t, self.state, self.u_cmd, self.scenario = t, state, u_cmd, scenario
        #: The controller as the message names it (a string), if it was the culprit.
        self.controller = controller

    def __reduce__(self):
        return type(self), (str(self), self.t, self.state, self.u_cmd, self.scenario,
                            self.controller)


class ControllerError(SimulationError, TypeError):
    """A controller broke its contract: ``update`` returned something that is not a voltage.

    ``update`` must return one real, finite number [V]; ``None`` (a missing
    ``return``), a string, an array, a complex number raise this (a
    :class:`SimulationError` and a :class:`TypeError`), naming the controller,
    the time, the state and the value returned (attribute ``value``).
    """

    def __init__(self, message: str, t: float | None = None,
                 state: tuple[float, float, float] | None = None, value: object = None,
                 scenario: int | None = None, controller: str | None = None) -> None:
        super().__init__(message, t, state, None, scenario, controller)
        self.value = value

    def __reduce__(self):
        return type(self), (str(self), self.t, self.state, self.value, self.scenario,
                            self.controller)


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C (the notebook's stop button) ended a run: what was computed is ``partial``.

    A :class:`KeyboardInterrupt`, so code that stops on Ctrl-C still stops.
    ``partial`` is what was computed before it: for :func:`simulate` a
    :class:`SimulationResult` of the samples before the interrupt, with
    ``settings["interrupted"]`` True (a :class:`StreamedResult` whose folder
    holds them for ``stream_to``); for :func:`simulate_batch` a list with, per
    scenario, its result (partial ones marked so), its
    :class:`SimulationError`, or None if it had not started; for
    :func:`frictionlib.maps.gain_map` the table of the grid points finished.
    In a notebook the exception is ``sys.last_value`` after the cell stopped::

        import sys
        run = sys.last_value.partial
    """

    def __init__(self, message: str, partial: object = None) -> None:
        super().__init__(message)
        self.partial = partial


class EngineWarning(UserWarning):
    """The compiled engine is unavailable, so a run falls back to the Python loop."""


@dataclass
class SimulationResult:
    """The record of one run.

    Attributes
    ----------
    data : pandas.DataFrame
        One row per control sample, columns :data:`COLUMNS` (SI units: s, m,
        m/s, m, N, V, V, m, m/s, m/s², m, m/s, m); ``z_hat`` is NaN where the
        controller has no observer, ``u`` is the applied voltage (after
        saturation and DAC), ``u_cmd`` the controller's request.
    settings : dict
        Everything that produced it: controller, reference, duration, sample
        rate, sensing, friction models, cart, integrator sub-step, and
        ``engine`` (``"python"`` or ``"compiled"``: which loop ran it).
    """

    data: pd.DataFrame
    settings: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        s = self.settings
        stopped = ", interrupted" if s.get("interrupted") else ""
        return (f"SimulationResult({len(self.data)} samples, {s.get('duration')} s at "
                f"{s.get('sample_rate')} Hz, controller={s.get('controller')!r}{stopped})")


#: Rows of the compiled kernel's record, in this order (the GMS blocks follow, one row each).
REC_ROWS = ("x", "v", "z", "u", "u_cmd", "x_meas", "v_est", "z_hat")
#: Status codes returned by the kernel for each scenario.
OK, DIVERGED, BAD_VOLTAGE = 0, 1, 2
#: Length of the error vector of a failed scenario: t, x, v, z, u_cmd, samples recorded before
#: the failure.
ERR_LEN = 6
#: The values of ``engine``.
ENGINES = ("auto", "python", "compiled")
#: What to do to get the compiled engine (used in messages).
INSTALL_HINT = ("install numba for the compiled engine (pip install 'frictionlib[fast]' or "
                "pip install numba)")


def check_run_args(duration: float, sample_rate: float,
                   owner: str = "simulate") -> tuple[float, float, int]:
    """``(duration [s], sample_rate [Hz], n)``: both checked > 0, n = round(duration·rate) ≥ 1.

    Raises ``ValueError`` naming ``owner`` when a value is not a positive number or the run
    holds no sample.

    Examples
    --------
    >>> check_run_args(0.5, 1000)
    (0.5, 1000.0, 500)
    """
    duration = validate_number(owner, "duration", duration, low=0, low_open=True,
                               allowed="duration must be > 0 s")
    sample_rate = validate_number(owner, "sample_rate", sample_rate, low=0, low_open=True,
                                  allowed="sample rate must be > 0 Hz")
    product = duration * sample_rate
    if not math.isfinite(product):
        raise ValueError(f"{owner}: duration {duration} s at {sample_rate} Hz is more samples "
                         "than a number can count")
    n = int(round(product))
    if n < 1:
        raise ValueError(f"{owner}: duration {duration} s at {sample_rate} Hz gives no sample")
    return duration, sample_rate, n


def _divergence(t, x, v, z, scenario=None):
    what = "state" if scenario is None else f"scenario {scenario}:"
    return SimulationError(
        f"simulation diverged at t = {t:.6g} s: {what} x = {x!r} m, v = {v!r} m/s, "
        f"z = {z!r} m (bounds |x| < {POSITION_BOUND} m, |v| < {VELOCITY_BOUND} m/s; "
        "check gains, poles and sample rate)", t, (x, v, z), None, scenario)


def _controller_name(controller):
    """How messages name a controller: its repr, or its class for the default object repr."""
    if isinstance(controller, str):
        return controller
    text = repr(controller)
    if text.startswith("<") or len(text) > 120:
        return type(controller).__name__
    return text


def _bad_voltage(t, u_cmd, x, v, z, scenario=None, controller=None):
    where = "" if scenario is None else f" in scenario {scenario}"
    who = "controller" if controller is None else f"controller {_controller_name(controller)}"
    return SimulationError(f"{who} returned u = {u_cmd!r} V at t = {t:.6g} s{where} "
                           f"(x = {x!r} m, v = {v!r} m/s, z = {z!r} m): not a usable voltage "
                           "(finite, |u| < 1e300 V)", t, (x, v, z), u_cmd, scenario,
                           None if controller is None else _controller_name(controller))


def _not_a_voltage(t, value, x, v, z, scenario=None, controller=None):
    name = _controller_name(controller)
    where = "" if scenario is None else f" in scenario {scenario}"
    hint = ""
    if value is None:
        what, hint = "None", " (a missing return statement?)"
    elif isinstance(value, np.ndarray):
        what = f"an array of shape {value.shape}, {value!r}"
        hint = " (e.g. float(u[0]) for its first element)"
    elif isinstance(value, (complex, np.complexfloating)):
        what = f"the complex number {value!r}"
    elif isinstance(value, (bool, np.bool_)):
        what = f"{value!r}, a truth value"
    else:
        what = f"{value!r} (a {type(value).__name__})"
    return ControllerError(f"{name}.update returned {what} at t = {t:.6g} s{where} "
                           f"(x = {x!r} m, v = {v!r} m/s, z = {z!r} m): update must return "
                           f"the voltage as one real, finite number [V]{hint}", t, (x, v, z),
                           value, scenario, name)


def _in_scenario(error, i):
    """The same error, named as scenario i of a batch."""
    x, v, z = error.state
    if isinstance(error, ControllerError):
        return _not_a_voltage(error.t, error.value, x, v, z, i, error.controller)
    if error.u_cmd is not None:
        return _bad_voltage(error.t, error.u_cmd, x, v, z, i, error.controller)
    return _divergence(error.t, x, v, z, i)


def _interrupted(owner, interrupt, duration, sample_rate):
    """The sentence of a SimulationInterrupted: where the run stopped."""
    done = getattr(interrupt, "samples_done", 0)
    total = int(round(duration * sample_rate)) + 1
    return (f"{owner} was interrupted (Ctrl-C or the stop button) at t = "
            f"{max(done - 1, 0) / sample_rate:.6g} s of {duration:g} s ({done:,} of {total:,} "
            "samples run); what was computed is this exception's .partial "
            "(in a notebook: import sys; sys.last_value.partial)")


def _columns(times, rec, ref_arrays, friction_model, plant=None):
    """The columns of one run's record (lists or arrays per column; the first rows of times).

    A plant that records more than the model's z and F (``plant.recorded(x, v, z)``: a
    ripple's position-dependent F, a compliant plant's cart side and motor columns) gives
    those columns itself.
    """
    def col(name):
        return np.asarray(rec[name], dtype=float)

    x, v, z = col("x"), col("v"), col("z")
    rows = len(x)
    out = {"t": times[:rows], "x": x, "v": v}
    recorded = getattr(plant, "recorded", None)
    if recorded is None:
        own = {"z": fr.recorded_deflection(friction_model, z),
               "F": fr.friction_force(friction_model, z, v)}
    elif rows:
        own = recorded(x, v, z)
    else:
        own = {name: np.empty(0) for name in ("z", "F", *getattr(plant, "extra_columns", ()))}
    extra = {k: own.pop(k) for k in list(own) if k not in COLUMNS}
    out.update(own)
    out.update({"u": col("u"), "u_cmd": col("u_cmd"),
                "x_d": ref_arrays[0][:rows], "v_d": ref_arrays[1][:rows],
                "a_d": ref_arrays[2][:rows], "x_meas": col("x_meas"), "v_est": col("v_est"),
                "z_hat": col("z_hat") if rec["z_hat"] is not None else np.full(rows, np.nan)})
    out.update(extra)
    return out


def _frame(times, rec, ref_arrays, friction_model, plant=None):
    """DataFrame of one run from its record; a partial record takes the first rows of times.

    The columns are :data:`COLUMNS`, then a plant's own (a compliant plant's motor side).
    """
    cols = _columns(times, rec, ref_arrays, friction_model, plant)
    return pd.DataFrame(cols, columns=list(COLUMNS) + [c for c in cols if c not in COLUMNS])
