"""Batches on an executor: chunks of scenarios run by the compiled kernel on other processes.

:func:`frictionlib.simulate_batch` (``executor=...``) hands the scenarios that the compiled
kernel runs to an executor in chunks, and this module is how: a ``dask.distributed.Client``
(a :class:`~distributed.LocalCluster` on a laptop, the same code on a SLURM or Kubernetes
cluster through dask-jobqueue or dask-kubernetes) or any :class:`concurrent.futures.Executor`.
The maps (:func:`frictionlib.maps.gain_map`) pass their ``executor`` on to
:func:`~frictionlib.simulate_batch`; nothing else reaches it. ``docs/distributed.md`` is the
guide (install, use, failures, SLURM and Kubernetes, the throughput measured by
``benchmarks/distributed.py``).

What is shipped
---------------
The driver prepares the batch as for a local run (every check, the reference sampled once, the
controllers bound to their models and reset). Each chunk is the pieces of its scenarios —
controller, plant friction, plant cart, sensing, rig: small picklable objects — and the
sampled reference arrays (4 × 8 bytes a sample: 32 kB for 1 s at 1 kHz), sent with each chunk
(not scattered once: scattered data dies with the workers holding it). A worker rebuilds the
plants
(:func:`frictionlib.plant_models.make_plant`, deterministic), runs the kernel
(:func:`~frictionlib.simulation.kernel.compiled_runs`), and returns each scenario's record as
the kernel gives it (a dict of arrays, the cheapest to send: no DataFrame is pickled per
scenario) or its :class:`~frictionlib.simulation.SimulationError`, with the controller's
final state, which the driver writes back as a local run leaves it; the driver builds each
record's table as a local run does. The same compiled code on the
same inputs: the records are identical to the local run's, bit for bit, and in order
(``tests/test_distributed.py``).

The compiled code is not compiled per chunk: a worker imports the kernel once and numba loads
it from the fingerprint folder (:func:`~frictionlib.simulation.kernel.cache_folder`), shared
by every process of one checkout or install on a machine (compiled once by whichever process
came first). :func:`kernel_status` says, for the process it runs in, whether it compiled or
loaded (``client.run(kernel_status)`` asks every worker).

A worker runs one chunk at a time on as many numba threads as it has dask threads (its
``nthreads``); a process pool's process on ``cores / processes`` threads; a thread pool in
this process on all cores, one chunk after the other.

Failures
--------
A worker that dies while it holds a chunk (its process killed, its machine lost: dask's
``KilledWorker``, a broken process pool) — the chunk is submitted once more. If it dies again,
the batch still finishes the other chunks and then raises :class:`WorkerLost`, naming the
scenarios the lost chunk held; its ``partial`` is the batch's list with None in their places.
(dask's scheduler itself reschedules a task whose worker died up to
``distributed.scheduler.allowed-failures`` times, default 3, before it reports
``KilledWorker``; the retry here comes after those.) Any other exception raised in a chunk is
a bug or a bad piece, not bad luck: the other chunks are cancelled and it propagates, with a
note naming the chunk's scenarios.

Ctrl-C (the notebook's stop button) cancels the chunks not yet finished and
:func:`~frictionlib.simulate_batch` raises :class:`~frictionlib.simulation.SimulationInterrupted`
whose ``partial`` holds every finished chunk's results (None for the others: a chunk still
running on a worker keeps its partial records there).

``import frictionlib`` imports neither dask nor this module's optional dependencies; dask is
imported by :func:`connect` or when a scheduler's address is given as the executor
(``pip install 'frictionlib[distributed]'``, else an :class:`ImportError` saying so).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor
from concurrent.futures import wait as _wait_any
from typing import Any, TextIO

import numpy as np

from ..plant_models import make_plant
from .contract import SimulationError
from .prepare import Prepared, kernel_module

__all__ = ["INSTALL_EXTRA", "WorkerLost", "connect", "check_executor", "executor_slots",
           "default_chunk_size", "run_chunks", "run_chunk", "kernel_status", "text_progress",
           "MAX_CHUNK", "ATTEMPTS"]

#: How to get the optional dependency that a Client needs.
INSTALL_EXTRA: str = "pip install 'frictionlib[distributed]' (dask and distributed)"
#: Largest default chunk [scenarios]: a chunk's records stay a fraction of a worker's memory.
MAX_CHUNK: int = 1000
#: Times a chunk is submitted before its scenarios are reported lost (the first and one retry).
ATTEMPTS: int = 2
# Wall time [s] between checks for finished chunks (and for a Ctrl-C).
_POLL = 0.25
# One chunk at a time in the kernel per process: numba's workqueue threading layer cannot run
# two parallel launches from two threads at once, and one launch uses the process's threads.
_KERNEL_LOCK = threading.Lock()


class WorkerLost(RuntimeError):
    """The workers holding some scenarios died, twice: those scenarios were not run.

    Attributes
    ----------
    scenarios : list of int
        The batch indices of the scenarios lost.
    partial : list
        The batch's results (as :func:`~frictionlib.simulate_batch` returns them), None at
        the scenarios lost; every other chunk finished.
    """

    def __init__(self, message: str, scenarios: Sequence[int] = (),
                 partial: list | None = None) -> None:
        super().__init__(message)
        self.scenarios = list(scenarios)
        self.partial = partial

    def __reduce__(self):
        return type(self), (str(self), self.scenarios, self.partial)


# -- the executors ---------------------------------------------------------------------------------

def _dask():
    """The ``distributed`` package, or an ImportError naming the extra."""
    try:
        import distributed
    except ImportError as error:
        raise ImportError(f"a dask cluster needs dask.distributed, which is not installed: "
                          f"{INSTALL_EXTRA}") from error
    return distributed


def connect(address: str | None = None, *, workers: int = 2,
            threads_per_worker: int = 1) -> Any:
    """A ``dask.distributed.Client``: to the scheduler at ``address``, or to a new LocalCluster.

    Parameters
    ----------
    address : str, optional
        A running scheduler (``"tcp://host:8786"``; what ``dask scheduler`` prints, or a
        dask-jobqueue / dask-kubernetes cluster's ``scheduler_address``). None: start a
        :class:`distributed.LocalCluster` of ``workers`` processes on this machine.
    workers, threads_per_worker : int
        The LocalCluster's processes and the threads of each (≥ 1; ignored with ``address``).

    Raises
    ------
    ImportError
        dask.distributed is not installed (the message says how to get it).
    """
    distributed = _dask()
    if address is not None:
        return distributed.Client(address)
    for name, value in (("workers", workers), ("threads_per_worker", threads_per_worker)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"connect: {name} = {value!r} must be an integer >= 1")
    # the Client starts the LocalCluster and owns it: client.close() stops its workers too
    # (its dashboard on a free port: ":8787" may be another cluster's)
    return distributed.Client(n_workers=workers, threads_per_worker=threads_per_worker,
                              processes=True, dashboard_address=":0")


def _is_dask_client(executor):
    return type(executor).__module__.split(".")[0] == "distributed" and all(
        callable(getattr(executor, name, None)) for name in ("submit", "scatter", "cancel"))


def check_executor(executor: Any, owner: str = "simulate_batch") -> Any:
    """The executor to use: a Client or Executor as it is; an address string connected.

    Raises a ValueError for anything else, saying what is allowed.

    Examples
    --------
    >>> check_executor(None) is None
    True
    >>> check_executor(4)
    Traceback (most recent call last):
    ...
    ValueError: simulate_batch: executor = 4: expected a dask.distributed.Client, ...
    """
    if executor is None or _is_dask_client(executor) or isinstance(executor, Executor):
        return executor
    if isinstance(executor, str):
        return connect(executor)
    raise ValueError(f"{owner}: executor = {executor!r}: expected a dask.distributed.Client, "
                     "a concurrent.futures.Executor, a scheduler's address ('tcp://host:8786') "
                     "or None (this process)")


class _DaskRunner:
    """Chunks on a dask Client: futures polled, killed workers seen."""

    def __init__(self, client):
        self.client = client
        self.distributed = _dask()
        self.token = uuid.uuid4().hex[:8]

    def slots(self):
        return max(1, sum(self.client.nthreads().values()))

    def share(self, value):
        # Sent with each chunk, not scattered: data scattered to the workers dies with them,
        # and every chunk that needs it would be cancelled ("lost dependencies") with it.
        return value

    def submit(self, fn, j, attempt, *args):
        return self.client.submit(fn, *args, pure=False,
                                  key=f"frictionlib-chunk-{self.token}-{j}-{attempt}")

    def wait_any(self, handles, timeout):
        done, _ = self.distributed.wait(handles, timeout=timeout, return_when="FIRST_COMPLETED") \
            if handles else (set(), set())
        return done

    def wait_any_safe(self, handles, timeout):
        try:
            return self.wait_any(handles, timeout)
        except self.distributed.TimeoutError:  # nothing finished within ``timeout``
            return set()

    def result(self, handle):
        return handle.result()

    def cancel(self, handles):
        if handles:
            self.client.cancel(list(handles))

    def release(self, handle):
        handle.release()  # its records are here now: the worker may drop them

    def is_lost(self, error):
        from distributed.comm.core import CommClosedError
        return isinstance(error, (self.distributed.KilledWorker, CommClosedError))

    def threads(self):
        return "worker"


class _ExecutorRunner:
    """Chunks on a concurrent.futures Executor (the reference sent with every chunk)."""

    def __init__(self, executor):
        self.executor = executor

    def slots(self):
        return max(1, int(getattr(self.executor, "_max_workers", 0) or os.cpu_count() or 1))

    def share(self, value):
        return value

    def submit(self, fn, j, attempt, *args):
        return self.executor.submit(fn, *args)

    def wait_any_safe(self, handles, timeout):
        return _wait_any(handles, timeout=timeout, return_when=FIRST_COMPLETED)[0] \
            if handles else set()

    def result(self, handle):
        return handle.result()

    def cancel(self, handles):
        for h in handles:
            h.cancel()

    def release(self, handle):
        pass  # a concurrent.futures future holds nothing outside this process

    def is_lost(self, error):
        return isinstance(error, BrokenExecutor)

    def threads(self):
        # A pool of other processes shares the cores among them; threads of this process
        # take one chunk at a time (the kernel lock) on all of them.
        if type(self.executor).__name__ == "ThreadPoolExecutor":
            return None
        return max(1, (os.cpu_count() or 1) // self.slots())


def _runner(executor):
    return _DaskRunner(executor) if _is_dask_client(executor) else _ExecutorRunner(executor)


def executor_slots(executor: Any) -> int:
    """How many chunks ``executor`` runs at once (a Client: its workers' threads).

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> with ThreadPoolExecutor(3) as pool:
    ...     executor_slots(pool)
    3
    """
    return _runner(executor).slots()


def default_chunk_size(n: int, slots: int) -> int:
    """Scenarios per chunk: two chunks per slot (a late one is not alone at the end), at most
    :data:`MAX_CHUNK`.

    Examples
    --------
    >>> default_chunk_size(100_000, 2), default_chunk_size(10, 2), default_chunk_size(1, 4)
    (1000, 3, 1)
    """
    return max(1, min(MAX_CHUNK, math.ceil(n / (2 * slots))))


# -- on the worker ---------------------------------------------------------------------------------

def _worker_threads(threads):
    if threads != "worker":
        return threads
    try:
        from distributed import get_worker
        return get_worker().state.nthreads
    except (ImportError, ValueError, AttributeError):  # not inside a dask worker
        return None


@contextlib.contextmanager
def _numba_threads(threads):
    """numba's threads of this thread set to ``threads`` (None: unchanged) during the block."""
    import numba
    if threads is None:
        yield
        return
    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)


def run_chunk(pieces: Sequence[tuple], times: np.ndarray, ref_arrays: tuple, dt: float,
              state: tuple, max_substep: float, record_every: int,
              threads: int | str | None = None) -> tuple[list, list]:
    """Run one chunk of a batch in the compiled kernel (what a worker does).

    Parameters
    ----------
    pieces : sequence of tuple
        Per scenario ``(controller, plant_friction, plant_cart, sensing, z_bound, rig)``; the
        controller bound and reset.
    times, ref_arrays : ndarray, tuple of ndarray
        The sample times [s] and x_d, ẋ_d, ẍ_d [m, m/s, m/s²] of the batch.
    dt, state, max_substep, record_every
        The control period [s], (x0, v0, z0), the integrator's longest sub-step [s] and the
        record's decimation, as prepared.
    threads : int, "worker" or None
        numba threads for the kernel: a number, the dask worker's ``nthreads``, or unchanged.

    Returns
    -------
    (entries, states)
        Per scenario its record (a dict of arrays, the kernel's) or SimulationError,
        and the controller's final state ``{attribute: value}``.
    """
    kernel = kernel_module()
    if kernel is None:
        raise ImportError(f"numba is not installed on the worker {os.uname().nodename} "
                          f"(pid {os.getpid()}): the compiled kernel cannot run there; install "
                          "the environment of the driver on every worker")
    scenarios, plants = [], []
    for controller, plant_friction, cart, sensing, z_bound, rig in pieces:
        plants.append(make_plant(plant_friction, cart, max_substep, rig))
        scenarios.append(kernel.Scenario(controller, plants[-1], cart, sensing, dt, state,
                                         z_bound, None, rig))
    with _KERNEL_LOCK, _numba_threads(_worker_threads(threads)):
        records = kernel.compiled_runs(scenarios, times, ref_arrays, record_every)
    # the kernel's records are views of one array of the whole chunk: copies, so that each
    # pickles as its own samples only
    entries = [r if isinstance(r, SimulationError) else
               {k: None if a is None else np.array(a) for k, a in r.items()} for r in records]
    states = [{name: getattr(s.controller, name) for name in s.state_names} for s in scenarios]
    return entries, states


def kernel_status() -> dict[str, Any]:
    """What the compiled kernel did in this process: loaded from the disk cache, or compiled.

    ``signatures``: compiled signatures of each entry point (0 before its first use);
    ``cache_hits`` / ``cache_misses``: signatures numba loaded from the cache folder /
    compiled here. Ask every dask worker with ``client.run(kernel_status)``.
    """
    kernel = kernel_module()
    if kernel is None:
        return {"pid": os.getpid(), "numba": False}
    entry = (kernel.run_chunk, kernel.run_batch_chunk)
    return {"pid": os.getpid(), "numba": True, "fingerprint": kernel.fingerprint(),
            "cache_folder": str(kernel.cache_folder()),
            "signatures": kernel.compiled_signatures(),
            "cache_hits": sum(sum(f.stats.cache_hits.values()) for f in entry),
            "cache_misses": sum(sum(f.stats.cache_misses.values()) for f in entry)}


# -- on the driver ---------------------------------------------------------------------------------

def _pieces(prepared, ids):
    return [(c.controller, c.plant_friction, c.plant_cart, c.sensing, c.z_bound, c.rig)
            for c in (prepared.cases[i] for i in ids)]


def _scenario_span(ids):
    return f"scenario {ids[0]}" if len(ids) == 1 else f"scenarios {ids[0]}–{ids[-1]}"


class _Batch:
    """The chunks of one batch on one executor: submitted, retried, collected into records."""

    def __init__(self, runner, prepared, chunks, records, progress, total):
        self.runner, self.prepared, self.chunks = runner, prepared, chunks
        self.records, self.progress, self.total = records, progress, total
        self.attempts = [0] * len(chunks)
        self.running = {}  # handle → chunk index
        self.done = 0
        shared = runner.share([prepared.times, prepared.ref_arrays])
        self.args = (shared[0], shared[1], prepared.dt, prepared.state, prepared.max_substep,
                     prepared.record_every, runner.threads())

    def submit(self, j):
        """Submit chunk j (True), or count a failed attempt (False: a broken pool)."""
        self.attempts[j] += 1
        try:
            handle = self.runner.submit(run_chunk, j, self.attempts[j],
                                        _pieces(self.prepared, self.chunks[j]), *self.args)
        except BaseException as error:
            if not self.runner.is_lost(error):
                raise
            return self.lost_or_again(j, error)
        self.running[handle] = j
        return True

    def lost_or_again(self, j, error):
        """After chunk j's worker died: False to submit it again, else its scenarios lost."""
        if self.attempts[j] < ATTEMPTS:
            return False
        ids = self.chunks[j]
        lost = WorkerLost(f"simulate_batch: the worker running {_scenario_span(ids)} died "
                          f"{self.attempts[j]} times ({type(error).__name__}: {error})", ids)
        for i in ids:
            self.records[i] = lost
        self.finished(j)
        return True

    def collect(self, handle):
        """Chunk ``handle``'s records into place (or its retry, or its loss)."""
        j = self.running.pop(handle)
        try:
            entries, states = self.runner.result(handle)
        except BaseException as error:
            self.runner.release(handle)
            if isinstance(error, KeyboardInterrupt) or not self.runner.is_lost(error):
                error.add_note(f"(raised in the chunk of {_scenario_span(self.chunks[j])} of "
                               "simulate_batch, on the executor)")
                raise
            return self.lost_or_again(j, error)
        self.runner.release(handle)
        for i, entry, values in zip(self.chunks[j], entries, states):
            self.records[i] = entry
            controller = self.prepared.cases[i].controller
            for name, value in values.items():  # as the kernel leaves a local run's
                setattr(controller, name, value)
        self.finished(j)
        return True

    def finished(self, j):
        self.done += len(self.chunks[j])
        if self.progress is not None:
            self.progress(self.done, self.total, "scenarios")

    def run(self, window):
        pending = deque(range(len(self.chunks)))
        try:
            while pending or self.running:
                while pending and len(self.running) < window:
                    j = pending.popleft()
                    if not self.submit(j):
                        pending.appendleft(j)
                for handle in self.runner.wait_any_safe(list(self.running), _POLL):
                    j = self.running[handle]
                    if not self.collect(handle):
                        pending.appendleft(j)
        except BaseException:
            self.runner.cancel(list(self.running))  # Ctrl-C, or a chunk that raised
            raise


def run_chunks(prepared: Prepared, ids: Sequence[int], records: list, executor: Any,
               chunk_size: int | None = None,
               progress: Callable[[int, int, str], object] | None = None) -> None:
    """Run the scenarios ``ids`` of a prepared batch on ``executor``, chunk by chunk.

    Each scenario's entry of ``records`` becomes its record (a dict of arrays), its SimulationError,
    or a :class:`WorkerLost` (its chunk's worker died twice); it stays None if its chunk had
    not finished when a KeyboardInterrupt (Ctrl-C) came, which propagates after the unfinished
    chunks are cancelled. ``progress(done, total, "scenarios")`` after each chunk.
    """
    runner = _runner(executor)
    slots = runner.slots()
    size = default_chunk_size(len(ids), slots) if chunk_size is None else chunk_size
    chunks = [list(ids[k:k + size]) for k in range(0, len(ids), size)]
    # two chunks per slot in flight: none idles while the driver collects, and a Ctrl-C
    # cancels few; the others wait on the driver (memory: a chunk's pieces each)
    _Batch(runner, prepared, chunks, records, progress, len(ids)).run(window=2 * slots)


def _duration_text(seconds):
    """``"40 s"``, ``"1.7 min"``, ``"2.3 h"``: a time left, to two figures."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.2g} min"
    return f"{seconds / 3600:.2g} h"


def text_progress(file: TextIO | None = None, every: float = 2.0) -> Callable[..., None]:
    """A ``progress(done, total, unit)`` callback that prints a line at most every ``every`` s.

    For the command line and scripts (stderr by default): ``[12,000 of 100,000 scenarios,
    850 per s, 1.7 min to go]``; always the last. In a notebook,
    :func:`frictionlib.panels.future_work.progress_bar` draws a bar from the same calls.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> show = text_progress(out)
    >>> show(10, 10, "scenarios")
    >>> out.getvalue().startswith("[10 of 10 scenarios")
    True
    """
    start, last = time.perf_counter(), [-math.inf]

    def show(done, total, unit="scenarios"):
        now = time.perf_counter()
        if now - last[0] < every and done < total:
            return
        last[0] = now
        rate = done / (now - start) if now > start and done else 0.0
        line = f"[{done:,} of {total:,} {unit}"
        if rate:
            line += f", {rate:,.0f} per s"
            if done < total:
                line += f", {_duration_text((total - done) / rate)} to go"
        print(line + "]", file=sys.stderr if file is None else file, flush=True)

    return show
