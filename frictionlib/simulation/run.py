"""The runs: :func:`simulate`, :func:`simulate_batch` and the open-loop experiments.

Both runs share one preparation (:func:`frictionlib.simulation.prepare.prepare`: every check,
the reference sampled, the engine chosen, the plants built) and one runner
(:func:`_run_cases`): the readable Python loop (:mod:`~frictionlib.simulation.loop`) for a
scenario the kernel does not contain, the compiled kernel
(:mod:`~frictionlib.simulation.kernel`) for the others.
"""

from __future__ import annotations

import contextlib
import numbers
import os
import pathlib
from collections.abc import Callable, Sequence
from typing import Any, Literal, overload

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from .. import friction as fr
from ..friction import FrictionModel
from ..params import Cart, DirectionalLuGre, LuGre, Rig, Sensing, validate_number
from ..plant import DEFAULT_MAX_SUBSTEP, Plant
from ..references import Reference
from .contract import (
    SimulationError,
    SimulationInterrupted,
    SimulationResult,
    _frame,
    _in_scenario,
    _interrupted,
    check_run_args,
)
from .inputs import OpenLoop
from .loop import _scalar_checker, python_run, python_segments
from .memory import _stream_segment
from .prepare import _call_controller, _reference_range, _sample_times, kernel_module, prepare
from .streaming import StreamedRecord, StreamedResult, _DiskSink

__all__ = ["simulate", "simulate_batch", "simulate_open_loop", "simulate_imposed_velocity",
           "simulate_spring_pull"]


def simulate(controller: object, reference: Reference | float | None, duration: float,
             sample_rate: float, sensing: Sensing | None = None,
             friction: FrictionModel | None = None, cart: Cart | None = None,
             plant_friction: FrictionModel | None = None, *,
             initial_state: Sequence[float] = (0.0, 0.0, 0.0),
             max_substep: float = DEFAULT_MAX_SUBSTEP,
             external_force: Callable[[float, float, float], float] | None = None,
             plant: object = None, engine: str = "auto", record_every: int = 1,
             stream_to: str | os.PathLike[str] | None = None, max_record_bytes: float | None = None,
             rig: Rig | None = None, plant_cart: Cart | None = None) -> SimulationResult:
    """Run the closed loop of controller, apparatus and cart.

    Parameters
    ----------
    controller : object
        See the module docstring for the interface.
    reference : object, float or None
        Has ``evaluate(t) -> (x_d, ẋ_d, ẍ_d)`` on an array of times [s]
        (see :mod:`frictionlib.references`: ``Step``, ``Hold``, …); a number r
        is a set point, ``Hold(r)`` (x_d = r m from t = 0, the same as
        ``Step(r)``); ``None`` means hold 0 m. Anything else is refused
        before the run, as is an evaluate that does not give three finite
        arrays.
    duration : float
        Length of the run [s]; samples at t_k = k/f_s for k = 0 … round(duration f_s).
    sample_rate : float
        Control rate f_s [Hz].
    sensing : Sensing, optional
        What the controller sees; default :meth:`Sensing.ideal`.
    friction : LuGre or DirectionalLuGre, optional
        The friction model: the plant's, and the controller's unless the
        controller was built with its own (default §5.4 values).
    cart : Cart, optional
        Mass, force constant and voltage limit (default m = 2 kg, K = 0.667 N/V, 24 V).
    plant_friction : LuGre or DirectionalLuGre, optional
        The plant's friction if it differs from the model (model mismatch).
    initial_state : tuple of float
        (x, v, z) at t = 0 in m, m/s, m: finite, inside the divergence bounds
        (|x| < 5 m, |v| < 100 m/s), and |z| ≤ Fs/σ0 of the plant's friction
        (Property 1: no other deflection can exist; the model's own bound for
        GMS); else a ValueError giving the bound.
    max_substep : float
        Longest integrator sub-step [s].
    external_force : callable, optional
        ``f(t, x, v)`` [N] added to K u, held over each control period.
    plant : object, optional
        Replaces the built-in integrator: anything with
        ``step(x, v, z, f, dt) -> (x, v, z)`` for the plant friction (used by
        ``benchmarks/run.py`` to run the same loop with scipy's Radau).
    engine : {"auto", "python", "compiled"}
        Which loop runs: ``"python"`` the readable loop of this module;
        ``"compiled"`` the numba kernel of :mod:`frictionlib.simulation.kernel` (the same
        arithmetic, 20–40× faster; only for the built-in controllers, sensing,
        friction models (LuGre, DirectionalLuGre, ElastoPlastic, GMS) and
        references, with :class:`OpenLoop` and a :class:`ConstantForce` as
        ``external_force``, without another ``external_force`` or a
        ``plant``); ``"auto"`` the
        kernel when every piece is built in and numba is installed, else the
        Python loop. Same record and errors either
        way (``tests/test_engine.py``); ``settings["engine"]`` says which ran.
    record_every : int
        Keep every N-th control sample in the record (≥ 1, default all): the
        loop itself still runs every sample, so the kept rows equal those of
        the full record.
    stream_to : str or path, optional
        A new (or empty) folder: the record is written there in chunks of
        about :data:`STREAM_CHUNK_BYTES` as it is computed (``.npy`` files and
        ``meta.json``, see :class:`StreamedRecord`), so memory stays at one
        chunk however long the run; a run that stops (Ctrl-C, a divergence)
        leaves there every sample recorded before it.
        Returns a :class:`StreamedResult` whose ``data`` loads the record
        lazily. Reopen a folder later with :func:`load_record`.
    max_record_bytes : float, optional
        Memory this call may take [bytes]; default :func:`memory_limit`
        (:data:`MEMORY_LIMIT_FRACTION` of the memory available).
    rig : Rig, optional
        What the real apparatus adds to the plant (:class:`~frictionlib.params.Rig`): a
        transport delay, a compliant belt, friction rippling along the track, amplifier
        faults, encoder count errors. The controller's model (``friction``, ``cart``) does
        not know of it. Both engines run every option (a ripple given as a Python function
        only the Python loop); a compliant plant's records have ``x_motor``, ``v_motor`` and
        ``z_motor`` columns after :data:`COLUMNS`.
    plant_cart : Cart, optional
        The plant's own mass, force constant and voltage limit where they differ from the
        controller's model (``cart``, which the controller binds to); default ``cart``.

    Returns
    -------
    SimulationResult
        (:class:`StreamedResult` with ``stream_to``.)

    Raises
    ------
    SimulationError
        If the state leaves the bounds or becomes non-finite, or the
        controller returns a non-finite voltage; the message names the time
        and the state.
    ControllerError
        ``update`` returned something that is not one real number (None, a
        string, an array, a complex); a :class:`SimulationError` and a
        :class:`TypeError`, naming the controller, time, state and value.
        An exception raised inside the controller's ``reset`` or ``update``
        propagates as it is, with a note (``add_note``) saying which call, at
        what time and in what state.
    SimulationInterrupted
        Ctrl-C or the notebook's stop button (a :class:`KeyboardInterrupt`,
        delivered between two of the compiled kernel's chunks of about
        :data:`~frictionlib.simulation.kernel.CHUNK_SECONDS` of wall time each, at once in
        the Python loop): ``.partial`` is the result of the samples run before it,
        ``settings["interrupted"]`` True (with ``stream_to``, the folder holds
        them).
    ValueError
        Before any work: the record would exceed the memory limit (the
        message gives the size, the limit and the ways out: ``record_every``,
        ``stream_to``); ``engine="compiled"`` with a piece the kernel does not
        contain (the message says which, and to use ``engine="python"`` or
        ``"auto"``); an impossible initial state or a reference that is not
        one; any other bad argument.
    ImportError
        ``engine="compiled"`` without numba.

    Examples
    --------
    >>> from frictionlib import simulate, Step, Sensing
    >>> from frictionlib.controllers import PD
    >>> run = simulate(PD(676.0, 47.4), Step(0.01), 1.0, 1000.0, sensing=Sensing.ideal(),
    ...                engine="python")
    >>> round(float(run.data.x.iloc[-1]) * 1e3, 1), run.settings["engine"]  # stuck short [mm]
    (7.3, 'python')
    """
    prepared = prepare("simulate", [controller], reference, duration, sample_rate, sensing,
                       friction, cart, plant_friction, initial_state=initial_state,
                       max_substep=max_substep, record_every=record_every, engine=engine,
                       external_force=external_force, plant=plant, stream_to=stream_to,
                       max_record_bytes=max_record_bytes, rig=rig, plant_cart=plant_cart)
    settings = prepared.settings(0)
    if stream_to is not None:
        settings["stream_to"] = str(stream_to)
        return _stream_run(prepared, settings, external_force)
    records, interrupt, partial_ids = _run_cases(prepared, external_force=external_force,
                                                 raise_errors=True)
    if interrupt is not None:
        partial = (_result(prepared, 0, records[0], settings, interrupt)
                   if isinstance(records[0], dict) else None)
        raise SimulationInterrupted(_interrupted("simulate", interrupt, prepared.duration,
                                                 prepared.sample_rate), partial) from None
    return _result(prepared, 0, records[0], settings)


def _result(prepared, i, record, settings, interrupt=None):
    """The SimulationResult of scenario ``i`` from its record (marked partial after a Ctrl-C)."""
    every = prepared.record_every
    if interrupt is not None:
        settings = dict(settings, interrupted=True,
                        samples_done=getattr(interrupt, "samples_done", 0))
    case = prepared.cases[i]
    return SimulationResult(_frame(prepared.times[::every], record,
                                   tuple(a[::every] for a in prepared.ref_arrays),
                                   case.plant_friction, case.plant), settings)


def _run_cases(prepared, *, external_force=None, progress=None, raise_errors=False,
               executor=None, chunk_size=None):
    """Run every scenario: the kernel's together, then the Python loop's one by one.

    With an ``executor`` the kernel's scenarios go to it in chunks
    (:func:`frictionlib.simulation.distributed.run_chunks`: their records arrive as the
    kernel's, a lost chunk's as :class:`~frictionlib.simulation.distributed.WorkerLost`);
    the Python loop's stay in this process.

    Returns ``(records, interrupt, partial_ids)``: per scenario its record (a dict of
    arrays), its SimulationError, or None if it had not started; the KeyboardInterrupt that
    stopped the run (or None); the scenarios whose records stop at the interrupt. With
    ``raise_errors`` a SimulationError of the Python loop propagates at once (a single run:
    its traceback stays the loop's).
    """
    cases = prepared.cases
    records = [None] * len(cases)
    running = []  # the scenarios being run when a Ctrl-C lands
    try:
        kernel_ids = [i for i, c in enumerate(cases) if c.engine == "compiled"]
        if kernel_ids and executor is not None:
            _run_on_executor(prepared, kernel_ids, records, executor, chunk_size, progress)
        elif kernel_ids:
            _run_in_kernel(prepared, kernel_ids, records, running, external_force, progress)
        python_ids = [i for i, c in enumerate(cases) if c.engine != "compiled"]
        for done, i in enumerate(python_ids, 1):
            _run_in_python(prepared, i, records, running, external_force, raise_errors)
            if progress is not None:
                progress(done, len(python_ids), "scenarios")
    except KeyboardInterrupt as stop:
        return records, stop, _keep_partial(stop, running, records)
    if raise_errors:
        for r in records:
            if isinstance(r, SimulationError):
                raise r
    return records, None, set()


def _run_in_kernel(prepared, ids, records, running, external_force, progress):
    """The scenarios ``ids`` side by side in the compiled kernel (their records into
    ``records``); ``running`` holds them while they run."""
    kernel = kernel_module()
    scenarios = []
    for i in ids:
        case = prepared.cases[i]
        _call_controller(case.controller, "reset", (prepared.dt,), prepared.owner,
                         prepared.state)
        scenarios.append(kernel.Scenario(case.controller, case.plant, case.plant_cart,
                                         case.sensing, prepared.dt, prepared.state,
                                         case.z_bound, external_force, case.rig))
    running[:] = ids
    for i, r in zip(ids, kernel.compiled_runs(scenarios, prepared.times, prepared.ref_arrays,
                                              prepared.record_every, progress)):
        records[i] = r
    running.clear()


def _run_on_executor(prepared, ids, records, executor, chunk_size, progress):
    """The scenarios ``ids`` in chunks on ``executor``; each controller reset here first (an
    error in ``reset`` is reported as in a local run, before anything is sent)."""
    from .distributed import run_chunks

    for i in ids:
        _call_controller(prepared.cases[i].controller, "reset", (prepared.dt,), prepared.owner,
                         prepared.state)
    run_chunks(prepared, ids, records, executor, chunk_size, progress)


def _run_in_python(prepared, i, records, running, external_force, raise_errors):
    """Scenario ``i`` in the Python loop; its SimulationError is its record unless
    ``raise_errors``."""
    case = prepared.cases[i]
    running[:] = [i]
    _call_controller(case.controller, "reset", (prepared.dt,), prepared.owner, prepared.state)
    try:
        records[i] = python_run(case.controller, prepared.times, prepared.ref_arrays,
                                prepared.dt, case.sensing, case.plant_cart, case.plant,
                                prepared.initial_state(i), external_force, case.z_bound,
                                prepared.record_every, case.rig)
    except SimulationError as error:
        if raise_errors:
            raise
        records[i] = error
    running.clear()


def _keep_partial(stop, running, records):
    """After a Ctrl-C: the records of the scenarios then running, as far as they got."""
    partial = getattr(stop, "partial_records", None)
    if partial is None and getattr(stop, "partial_record", None) is not None:
        partial = [stop.partial_record]
    partial_ids = set()
    for i, r in zip(running, partial or []):
        records[i] = r
        if isinstance(r, dict):
            partial_ids.add(i)
    return partial_ids


def _stream_run(prepared, settings, external_force):
    """simulate(..., stream_to=folder): the run in chunks, each written as it is done."""
    case = prepared.cases[0]
    record_every, sample_rate = prepared.record_every, prepared.sample_rate
    folder = settings["stream_to"]
    sink = _DiskSink(pathlib.Path(folder), case.plant_friction, settings)
    sample = _reference_range(prepared.reference, sample_rate)
    samples = prepared.n + 1
    length = _stream_segment(record_every, case.engine)
    dt, state = prepared.dt, prepared.state
    _call_controller(case.controller, "reset", (dt,), "simulate", state)
    try:
        if case.engine == "compiled":
            kernel = kernel_module()
            scenario = kernel.Scenario(case.controller, case.plant, case.plant_cart,
                                       case.sensing, dt, state, case.z_bound, external_force,
                                       case.rig)
            kernel.compiled_segments(scenario, sample, samples, record_every, sink.add, length)
        else:
            python_segments(case.controller, sample, samples, dt, case.sensing, case.plant_cart,
                            case.plant, prepared.initial_state(0), external_force,
                            case.z_bound, record_every, sink.add, length, case.rig)
    except KeyboardInterrupt as interrupt:
        message = _interrupted("simulate", interrupt, prepared.duration, sample_rate)
        sink.close(stopped=message)
        partial = StreamedResult(StreamedRecord(folder), dict(
            settings, interrupted=True, samples_done=getattr(interrupt, "samples_done", 0)))
        raise SimulationInterrupted(message, partial) from None
    except BaseException as error:
        sink.close(stopped=f"{type(error).__name__}: {error}")
        if isinstance(error, SimulationError):
            error.add_note(f"(the {sink.meta['rows']:,} samples recorded before it are in "
                           f"{str(folder)!r}: frictionlib.load_record(folder))")
        raise
    sink.close()
    return StreamedResult(StreamedRecord(folder), settings)


@overload
def simulate_batch(
    controllers: Sequence[object],
    reference: Reference | float | None,
    duration: float,
    sample_rate: float,
    sensing: Sensing | Sequence[Sensing] | None = ...,
    friction: FrictionModel | Sequence[FrictionModel] | None = ...,
    cart: Cart | None = ...,
    plant_friction: FrictionModel | Sequence[FrictionModel | None] | None = ...,
    *,
    initial_state: Sequence[float] = (0.0, 0.0, 0.0),
    max_substep: float = ...,
    record_every: int = ...,
    progress: Callable[[int, int, str], object] | None = ...,
    engine: str = ...,
    errors: Literal["raise"] = ...,
    max_record_bytes: float | None = ...,
    rig: Rig | Sequence[Rig | None] | None = ...,
    plant_cart: Cart | Sequence[Cart | None] | None = ...,
    executor: object = ...,
    chunk_size: int | None = ...,
) -> list[SimulationResult]: ...
@overload
def simulate_batch(
    controllers: Sequence[object],
    reference: Reference | float | None,
    duration: float,
    sample_rate: float,
    sensing: Sensing | Sequence[Sensing] | None = ...,
    friction: FrictionModel | Sequence[FrictionModel] | None = ...,
    cart: Cart | None = ...,
    plant_friction: FrictionModel | Sequence[FrictionModel | None] | None = ...,
    *,
    initial_state: Sequence[float] = (0.0, 0.0, 0.0),
    max_substep: float = ...,
    record_every: int = ...,
    progress: Callable[[int, int, str], object] | None = ...,
    engine: str = ...,
    errors: str,
    max_record_bytes: float | None = ...,
    rig: Rig | Sequence[Rig | None] | None = ...,
    plant_cart: Cart | Sequence[Cart | None] | None = ...,
    executor: object = ...,
    chunk_size: int | None = ...,
) -> list[SimulationResult | SimulationError]: ...
def simulate_batch(
    controllers: Sequence[object],
    reference: Reference | float | None,
    duration: float,
    sample_rate: float,
    sensing: Sensing | Sequence[Sensing] | None = None,
    friction: FrictionModel | Sequence[FrictionModel] | None = None,
    cart: Cart | None = None,
    plant_friction: FrictionModel | Sequence[FrictionModel | None] | None = None,
    *,
    initial_state: Sequence[float] = (0.0, 0.0, 0.0),
    max_substep: float = DEFAULT_MAX_SUBSTEP,
    record_every: int = 1,
    progress: Callable[[int, int, str], object] | None = None,
    engine: str = "auto",
    errors: str = "raise",
    max_record_bytes: float | None = None,
    rig: Rig | Sequence[Rig | None] | None = None,
    plant_cart: Cart | Sequence[Cart | None] | None = None,
    executor: object = None,
    chunk_size: int | None = None,
) -> list[SimulationResult] | list[SimulationResult | SimulationError]:
    """Run N scenarios (one per controller), in parallel on all cores where possible.

    Scenarios whose pieces are all built in run in the compiled kernel of
    :mod:`frictionlib.simulation.kernel`, side by side on all cores (``numba.prange``);
    the others (a learner's controller) run one after the other in the Python
    loop of :func:`simulate`. Either way each scenario's record is the one
    :func:`simulate` gives for the same pieces (``tests/test_engine.py``), and
    controllers of different classes may be mixed.

    Parameters
    ----------
    controllers : sequence
        N controllers (fresh instances; each is bound and reset).
    reference, duration, sample_rate, initial_state, max_substep
        As for :func:`simulate` (shared by all scenarios).
    sensing : Sensing or sequence of Sensing
        One for all, or one per scenario (they may differ in anything).
    friction, plant_friction : model or sequence of models
        Per scenario.
    cart : Cart
        Shared by all scenarios.
    record_every : int
        Keep every ``record_every``-th control sample in the records (≥ 1; the
        loop still runs every sample). A sweep of 1 000 scenarios of 10 s at
        5 kHz would otherwise hold about 3 GB of records.
    progress : callable, optional
        ``progress(done, total, unit)``: after each chunk of the kernel
        (``unit="samples"``) and after each scenario of the Python loop
        (``unit="scenarios"``).
    engine : {"auto", "python", "compiled"}
        As for :func:`simulate`; ``"compiled"`` requires every scenario to be
        built in. Without numba, ``"auto"`` runs every scenario through the
        Python loop.
    errors : {"raise", "return"}
        ``"raise"``: a diverging scenario raises its :class:`SimulationError`
        (the earliest in time, then the lowest index, named "scenario i"), after
        all scenarios ran. ``"return"``: its entry in the list is that error
        instead of a result (gain maps chart where runs diverge).
    rig : Rig or sequence of Rig, optional
        As for :func:`simulate`; one for all, or one per scenario.
    plant_cart : Cart or sequence of Cart, optional
        The plant's cart where it differs from the model's (``cart``): one for all, or one
        per scenario (a :class:`~frictionlib.distributions.PlantDistribution`'s draws).
    max_record_bytes : float, optional
        Memory the whole batch may take [bytes]; default :func:`memory_limit`.
        Above it the call refuses to start (ValueError with the size, the
        limit and the ways out: ``record_every``, fewer scenarios per call).
    executor : dask.distributed.Client, concurrent.futures.Executor or str, optional
        Run the compiled kernel's scenarios there, in chunks of ``chunk_size``
        (:mod:`frictionlib.simulation.distributed`; a string is a dask scheduler's
        address, ``"tcp://host:8786"``, connected for this call and closed after it).
        The records are identical to the local run's, bit for bit, and in order;
        ``progress`` is then called after each chunk (``unit="scenarios"``). Scenarios
        the kernel cannot run (a learner's controller) still run here. A dask Client
        needs ``pip install 'frictionlib[distributed]'``. None (default): this process.
    chunk_size : int, optional
        Scenarios per chunk sent to the executor (≥ 1); default two chunks per
        worker thread, at most :data:`~frictionlib.simulation.distributed.MAX_CHUNK`.

    Returns
    -------
    list of SimulationResult (or SimulationError with ``errors="return"``)

    Raises
    ------
    SimulationInterrupted
        Ctrl-C or the stop button: ``.partial`` is the list so far, per
        scenario its result (those cut short have ``settings["interrupted"]``
        True), its SimulationError, or None if it had not started. On an
        executor the chunks not finished are cancelled (their scenarios None).
    frictionlib.simulation.distributed.WorkerLost
        On an executor, after every other chunk finished: the worker holding some
        scenarios died twice (its chunk was sent again once). ``.scenarios`` names
        them; ``.partial`` is the list with None in their places (a diverged
        scenario's entry its SimulationError, whatever ``errors``).

    Examples
    --------
    >>> from frictionlib import simulate_batch, Step, Sensing
    >>> from frictionlib.controllers import PD
    >>> runs = simulate_batch([PD(64.0, 11.4), PD(676.0, 47.4)], Step(0.01), 1.0, 1000.0,
    ...                       sensing=Sensing.ideal(), engine="python")
    >>> [round(float(r.data.x.iloc[-1]) * 1e3, 1) for r in runs]  # k1 e < Fs: 64 N/m never moves
    [0.0, 7.3]
    """
    controllers = list(controllers)
    if not controllers:
        raise ValueError("simulate_batch: no controllers given")
    if errors not in ("raise", "return"):
        raise ValueError(f"simulate_batch: errors = {errors!r}: expected 'raise' or 'return'")
    _check_chunk_size(chunk_size, executor)
    prepared = prepare("simulate_batch", controllers, reference, duration, sample_rate,
                       sensing, friction, cart, plant_friction, initial_state=initial_state,
                       max_substep=max_substep, record_every=record_every, engine=engine,
                       max_record_bytes=max_record_bytes, rig=rig, plant_cart=plant_cart)
    with _executor_for(executor) as pool:
        records, interrupt, partial_ids = _run_cases(prepared, progress=progress,
                                                     executor=pool, chunk_size=chunk_size)
    lost = _lost_scenarios(records, executor)
    failed = [(r.t, i) for i, r in enumerate(records) if isinstance(r, SimulationError)]
    if failed and errors == "raise" and interrupt is None and not lost:
        raise _in_scenario(records[min(failed)[1]], min(failed)[1])
    lost_error = _worker_lost(records, lost) if lost else None
    results = _batch_results(prepared, records, interrupt, partial_ids)
    if interrupt is not None:
        finished = sum(r is not None and i not in partial_ids for i, r in enumerate(results))
        if executor is not None and not partial_ids:
            message = (f"simulate_batch was interrupted (Ctrl-C or the stop button): {finished} "
                       f"of {len(results)} scenarios finished, the chunks not finished on the "
                       "executor were cancelled; the list is this exception's .partial (None "
                       "where a scenario did not finish; in a notebook: import sys; "
                       "sys.last_value.partial)")
        else:
            message = _interrupted("simulate_batch", interrupt, prepared.duration,
                                   prepared.sample_rate).replace(
                " samples run)", f" samples run in the scenario(s) then running; {finished} of "
                f"{len(results)} scenarios finished)")
        raise SimulationInterrupted(message, results) from None
    if lost_error is not None:
        lost_error.partial = results
        raise lost_error
    return results


def _check_chunk_size(chunk_size, executor):
    if chunk_size is None:
        return
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) \
            or chunk_size < 1:
        raise ValueError(f"simulate_batch: chunk_size = {chunk_size!r} must be an integer >= 1 "
                         "(scenarios per chunk sent to the executor) or None")
    if executor is None:
        raise ValueError("simulate_batch: chunk_size is the size of the chunks sent to an "
                         "executor; give executor=... too, or leave chunk_size out")


@contextlib.contextmanager
def _executor_for(executor):
    """The executor checked (None stays None); a scheduler's address connected for the call."""
    if executor is None:
        yield None
        return
    from .distributed import check_executor

    pool = check_executor(executor)
    try:
        yield pool
    finally:
        if pool is not executor:  # connected here to an address: closed here
            pool.close()


def _lost_scenarios(records, executor):
    if executor is None:
        return []
    from .distributed import WorkerLost

    return [i for i, r in enumerate(records) if isinstance(r, WorkerLost)]


def _worker_lost(records, lost):
    """The WorkerLost simulate_batch raises: the first lost chunk's sentence, all the lost."""
    from .distributed import WorkerLost

    first = records[lost[0]]
    chunks = len({id(records[i]) for i in lost})
    more = f" ({chunks} chunks lost, {len(lost)} scenarios)" if chunks > 1 else ""
    return WorkerLost(f"{first}{more}; the other {len(records) - len(lost)} scenarios finished: "
                      "the list is this exception's .partial (None at the scenarios lost, "
                      "listed in .scenarios)", lost)


def _batch_results(prepared, records, interrupt, partial_ids):
    """simulate_batch's list: per scenario its SimulationResult, its SimulationError (named
    "scenario i") or None (not run, or lost with its worker)."""
    results = []
    for i, record in enumerate(records):
        if isinstance(record, SimulationError):
            results.append(_in_scenario(record, i))
        elif isinstance(record, dict):
            results.append(_result(prepared, i, record, prepared.settings(i, batch_index=i),
                                   interrupt if i in partial_ids else None))
        else:  # None, or a WorkerLost
            results.append(None)
        records[i] = None  # the record's arrays are in the frame now
    return results


def simulate_open_loop(voltage: Callable[..., float], duration: float,
                       sample_rate: float = 1000.0, friction: FrictionModel | None = None,
                       cart: Cart | None = None, sensing: Sensing | None = None,
                       **kwargs: Any) -> SimulationResult:
    """Apply u(t) [V], sampled and held at ``sample_rate`` [Hz], to the cart.

    Returns the :class:`SimulationResult` of :func:`simulate` with an
    :class:`OpenLoop` controller (x_d = 0 throughout).

    Examples
    --------
    4 V for 1 s (the open-loop run of figs. 6.12–6.15): K u = 2.67 N breaks the cart away
    and it speeds up towards the glide (K u − F_C)/σ2 = 0.145 m/s:

    >>> run = simulate_open_loop(lambda t: 4.0, 1.0)
    >>> round(float(run.data.v.iloc[-1]), 3)            # velocity at 1 s [m/s]
    0.131
    """
    return simulate(OpenLoop(voltage), None, duration, sample_rate, sensing=sensing,
                    friction=friction, cart=cart, **kwargs)


def simulate_imposed_velocity(velocity: Callable[[np.ndarray], ArrayLike], duration: float,
                              sample_rate: float = 10000.0,
                              friction: LuGre | DirectionalLuGre | None = None,
                              z0: float = 0.0) -> pd.DataFrame:
    """Friction under a prescribed velocity v(t) (frictional memory, fig. 5.9).

    The bristle equation (4.1) is advanced exactly with v frozen at each
    step's midpoint: ``z ← z_ss + (z − z_ss) e^{−p h}`` (second order, stable
    at any p).

    Parameters
    ----------
    velocity : callable
        Vectorised ``v(t)`` [m/s].
    duration : float
        [s].
    sample_rate : float
        Output rate [Hz] (also the integration step).
    friction : LuGre or DirectionalLuGre
    z0 : float
        Initial deflection [m].

    Returns
    -------
    pandas.DataFrame
        Columns t [s], v [m/s], z [m], F [N].

    Examples
    --------
    At a constant 1 cm/s the friction settles on the steady-state curve (5.2):

    >>> d = simulate_imposed_velocity(lambda t: 0.01 + 0 * t, 0.1)
    >>> round(float(d.F.iloc[-1]), 4), round(float(fr.steady_state_friction(LuGre(), 0.01)), 4)
    (2.0487, 2.0487)
    """
    duration, sample_rate, n = check_run_args(duration, sample_rate)
    friction = LuGre() if friction is None else friction
    h = 1.0 / sample_rate
    t = _sample_times(n, sample_rate)
    v_mid = np.asarray(velocity(t[:-1] + 0.5 * h), dtype=float) * np.ones(n)
    p = fr.lugre_p(friction, v_mid)
    decay = np.exp(-p * h)
    moving = p > 0
    z_ss = np.where(moving, v_mid / np.where(moving, p, 1.0), 0.0)
    drift = np.where(moving, 0.0, v_mid * h)
    z = np.empty(n + 1)
    z[0] = zk = float(z0)
    for k in range(n):
        zk = z_ss[k] + (zk - z_ss[k]) * decay[k] + drift[k]
        z[k + 1] = zk
    v = np.asarray(velocity(t), dtype=float) * np.ones(n + 1)
    return pd.DataFrame({"t": t, "v": v, "z": z, "F": fr.lugre_force(friction, z, v)})


def simulate_spring_pull(stiffness: float = 20.0, pull_rate: float = 0.01, duration: float = 10.0,
                         sample_rate: float = 1000.0,
                         friction: LuGre | DirectionalLuGre | None = None, cart: Cart | None = None,
                         max_substep: float = DEFAULT_MAX_SUBSTEP) -> pd.DataFrame:
    """Stick-slip: the cart pulled through a spring whose end moves at constant rate (fig. 5.10).

    The spring force k (y − x) with y = rate·t is evaluated at each
    sub-step's predicted midpoint and held over the sub-step; no motor force.

    Parameters
    ----------
    stiffness : float
        Spring constant k [N/m], > 0 (thesis: 20 N/m).
    pull_rate : float
        ẏ [m/s] (thesis: 0.01 m/s).
    duration, sample_rate : float
        [s], output rate [Hz].
    friction, cart, max_substep
        As for :func:`simulate`.

    Returns
    -------
    pandas.DataFrame
        Columns t [s], x [m], v [m/s], z [m], F [N], y [m], spring_force [N].

    Examples
    --------
    A stiff spring pulled fast (force rate k ẏ = 5 N/s): the cart breaks away at 0.65 s,
    at a spring force above F_S = 2.15 N (LuGre's break-away force grows with the rate):

    >>> d = simulate_spring_pull(stiffness=100.0, pull_rate=0.05, duration=1.0)
    >>> peak = d.spring_force.idxmax()
    >>> round(float(d.t[peak]), 2), round(float(d.spring_force[peak]), 2)
    (0.65, 2.8)
    """
    stiffness = validate_number("simulate_spring_pull", "stiffness", stiffness, low=0,
                                low_open=True, allowed="spring constant must be > 0 N/m")
    pull_rate = validate_number("simulate_spring_pull", "pull_rate", pull_rate,
                                allowed="rate in m/s")
    duration, sample_rate, n = check_run_args(duration, sample_rate)
    friction = LuGre() if friction is None else friction
    plant = Plant(friction, Cart() if cart is None else cart, max_substep)
    dt = 1.0 / sample_rate
    m_sub = plant.substeps_for(dt)
    h = dt / m_sub
    t = _sample_times(n, sample_rate)
    x = v = z = 0.0
    xs, vs, zs = [x], [v], [z]
    check = _scalar_checker(max(friction.z_max * 10, 1e-3))
    for k in range(n):
        tk = t[k]
        for j in range(m_sub):
            t_mid = tk + (j + 0.5) * h
            f = stiffness * (pull_rate * t_mid - (x + 0.5 * h * v))
            x, v, z = plant.substep(x, v, z, f, h)
        check(t[k + 1], x, v, z)
        xs.append(x)
        vs.append(v)
        zs.append(z)
    xa, va, za = np.array(xs), np.array(vs), np.array(zs)
    y = pull_rate * t
    return pd.DataFrame({"t": t, "x": xa, "v": va, "z": za, "F": fr.lugre_force(friction, za, va),
                         "y": y, "spring_force": stiffness * (y - xa)})
