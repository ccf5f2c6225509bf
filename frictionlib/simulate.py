"""The sampled-data loop: plant, sensing, controller and zero-order hold.

At t_k = k/f_s the controller sees the measurements taken at t_k; its voltage
passes saturation and the DAC and is held until t_{k+1}, while the plant is
integrated by :class:`frictionlib.plant.Plant`. One record per control sample.

A controller is any object with

- ``reset(dt)``: called once before the run with the control period [s];
- ``update(t, x_meas, v_est, ref) -> u``: the voltage [V] at time t [s] from
  the measured position [m], the velocity estimate [m/s] and ``ref`` with
  fields ``.x, .v, .a`` (x_d [m], ẋ_d [m/s], ẍ_d [m/s²]);
- optionally ``z_hat``: read after each update and recorded;
- optionally ``bind_model(friction, cart)``: called before ``reset`` with the
  simulation's model, so that a controller built without a model uses it.

A learner's controller written in a notebook cell needs nothing more.

Two engines run this loop. ``_loop`` below is the readable reference, in
plain Python, that learners study and extend; :mod:`frictionlib.engine` is the
same arithmetic compiled with numba for the built-in controllers, sensing,
friction models and references (about 20–40 times faster, batches on all
cores). ``simulate(..., engine="auto")`` (the default) uses the compiled one
when every piece is built in and numba is installed, the Python loop
otherwise; the record and the errors are the same either way
(``tests/test_engine.py``), and ``settings["engine"]`` says which ran.

Reliability: before any work a call estimates the memory it will take
(:func:`estimate_record_bytes`) and refuses one above :func:`memory_limit`
with the size, the limit and the ways out — ``record_every`` (keep every N-th
sample) and ``stream_to`` (the record to disk in chunks, :class:`StreamedRecord`).
``update`` must return one real finite number (else :class:`ControllerError`);
an exception in ``reset`` or ``update`` gets a note saying where; an initial
state must exist (|z0| ≤ Fs/σ0); Ctrl-C raises :class:`SimulationInterrupted`
carrying what was computed (``tests/test_reliability.py``).
"""

from __future__ import annotations

import json
import math
import numbers
import os
import pathlib
import shutil
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import friction as fr
from .params import (
    FRICTION_MODELS,
    GMS,
    Cart,
    DirectionalLuGre,
    ElastoPlastic,
    LuGre,
    Sensing,
    validate_number,
)
from .plant import DEFAULT_MAX_SUBSTEP, Plant
from .plant_models import make_plant
from .references import Hold, RefSample
from .sensing import VelocityEstimator, dac, saturate

__all__ = ["SimulationError", "ControllerError", "SimulationInterrupted", "SimulationResult",
           "StreamedResult", "StreamedRecord", "load_record", "simulate", "simulate_batch",
           "OpenLoop", "ConstantForce", "simulate_open_loop", "simulate_imposed_velocity",
           "simulate_spring_pull",
           "COLUMNS", "ENGINES", "EngineWarning", "RecordSize", "estimate_record_bytes",
           "check_record_size", "memory_limit", "available_memory", "MEMORY_LIMIT_FRACTION",
           "MEMORY_LIMIT_ENV"]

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

    def __init__(self, message, t=None, state=None, u_cmd=None, scenario=None, controller=None):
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

    def __init__(self, message, t=None, state=None, value=None, scenario=None,
                 controller=None):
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

    def __init__(self, message, partial=None):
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
    settings: dict = field(default_factory=dict)

    def __repr__(self):
        s = self.settings
        stopped = ", interrupted" if s.get("interrupted") else ""
        return (f"SimulationResult({len(self.data)} samples, {s.get('duration')} s at "
                f"{s.get('sample_rate')} Hz, controller={s.get('controller')!r}{stopped})")


# -- size before work ---------------------------------------------------------------------------

#: Share of the memory available when a call starts (:func:`available_memory`) that one call of
#: :func:`simulate`, :func:`simulate_batch` or :func:`frictionlib.maps.gain_map` may take; above
#: it the call refuses to start with a ValueError that gives the size, the limit and the ways
#: out. To change the limit: ``max_record_bytes=`` in the call, or the environment variable
#: :data:`MEMORY_LIMIT_ENV` (``os.environ["FRICTIONLIB_MAX_RECORD_BYTES"] = "8e9"``, read at
#: each call), or this module's attribute (the module, not the function ``frictionlib.simulate``:
#: ``importlib.import_module("frictionlib.simulate").MEMORY_LIMIT_FRACTION = 0.8``).
MEMORY_LIMIT_FRACTION = 0.5
#: Environment variable holding a limit in bytes (e.g. ``2e9``) that replaces the fraction.
MEMORY_LIMIT_ENV = "FRICTIONLIB_MAX_RECORD_BYTES"
#: Memory assumed available where the system does not say [bytes].
FALLBACK_AVAILABLE_BYTES = 2 * 10**9

# Peak bytes of a call, with a margin of about 1.3 over what was measured (growth of the peak
# RSS, 2 × 10⁵ samples: 34 bytes per sample, 185 per record and scenario in either engine;
# tests/test_reliability.py checks that the estimate bounds the measured growth): per control
# sample, the sample times and the reference arrays (x_d, ẋ_d, ẍ_d: 32 bytes) with the
# temporaries of evaluate; per recorded sample and scenario, the engine's record (8 floats),
# the DataFrame (13 float columns) and the temporaries of building it; per further deflection
# state of a record (GMS blocks); a streamed chunk is also stacked into one array for np.save.
_BYTES_PER_SAMPLE = 48
_BYTES_PER_RECORD = 240
_BYTES_PER_Z = 24
_STREAM_RECORD_BYTES = 13 * 8
# The Python loop holds its segment as Python objects: the reference samples (a RefSample of
# three floats and four list slots) and the record lists (a float object and a slot each).
_PY_SAMPLE_BYTES = 240
_PY_RECORD_BYTES = 8 * 32
#: Control samples per segment of the Python loop (its lists are converted to arrays after each).
PY_SEGMENT = 1 << 16
#: Memory a streamed run (``stream_to``) holds per chunk, at most [bytes].
STREAM_CHUNK_BYTES = 32 * 10**6
#: A call estimated below this [bytes] is not weighed against the available memory (reading
#: it costs about 30 µs, a tenth of a short compiled run); an explicit limit still applies.
ALWAYS_FITS_BYTES = 16 * 10**6


def _fmt_bytes(n):
    """'1.5 GB', '320 kB' (decimal units)."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{int(n)} bytes"


def _cgroup_available():
    """Bytes left under the container's memory limit (cgroup v2 or v1), or None if unlimited."""
    for limit_file, usage_file in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                                   ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                                    "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            with open(limit_file) as f:
                limit = f.read().strip()
            with open(usage_file) as f:
                usage = int(f.read().strip())
        except (OSError, ValueError):
            continue
        if limit == "max" or int(limit) >= 2**60:  # "max" (v2) or the v1 "no limit" value
            return None
        return max(int(limit) - usage, 0)
    return None


def available_memory():
    """Bytes of memory that new allocations can take now, or None if the system does not say.

    Linux: ``MemAvailable`` of ``/proc/meminfo`` (what can be allocated without
    swapping), or less if a container's memory limit (cgroup) leaves less;
    elsewhere ``os.sysconf`` free physical pages × page size where it exists.

    Examples
    --------
    >>> n = available_memory()
    >>> n is None or n > 0
    True
    """
    found = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    found = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        found = None
    if found is None:
        try:
            found = int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
        except (AttributeError, ValueError, OSError):
            found = None
    cgroup = _cgroup_available()
    if cgroup is not None:
        found = cgroup if found is None else min(found, cgroup)
    return found


def memory_limit(max_record_bytes=None):
    """The memory one call may take [bytes], and a sentence saying where that figure comes from.

    In order: ``max_record_bytes`` if given; else the environment variable
    :data:`MEMORY_LIMIT_ENV` (bytes, e.g. ``2e9``); else
    :data:`MEMORY_LIMIT_FRACTION` of :func:`available_memory` (of
    :data:`FALLBACK_AVAILABLE_BYTES` where the system does not say).

    Examples
    --------
    >>> memory_limit(5e8)
    (500000000, 'max_record_bytes = 500 MB')
    """
    if max_record_bytes is not None:
        value = validate_number("simulate", "max_record_bytes", max_record_bytes, low=0,
                                low_open=True, allowed="a memory limit in bytes, > 0")
        return int(value), f"max_record_bytes = {_fmt_bytes(value)}"
    text = os.environ.get(MEMORY_LIMIT_ENV, "").strip()
    if text:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"${MEMORY_LIMIT_ENV} = {text!r}: expected a memory limit in bytes, "
                             "> 0 (e.g. 2e9)")
        return int(value), f"${MEMORY_LIMIT_ENV} = {_fmt_bytes(value)}"
    fraction = validate_number("frictionlib.simulate", "MEMORY_LIMIT_FRACTION",
                               MEMORY_LIMIT_FRACTION, low=0, low_open=True,
                               allowed="a share of the available memory, > 0")
    available = available_memory()
    if available is None:
        return (int(fraction * FALLBACK_AVAILABLE_BYTES),
                f"{fraction:g} of {_fmt_bytes(FALLBACK_AVAILABLE_BYTES)}, as the system does "
                "not say how much memory is free")
    return int(fraction * available), f"{fraction:g} of the {_fmt_bytes(available)} available now"


@dataclass(frozen=True)
class RecordSize:
    """What a call will hold, estimated before it starts (:func:`estimate_record_bytes`).

    Attributes
    ----------
    samples : int
        Control samples per scenario, round(duration f_s) + 1.
    records : int
        Recorded samples per scenario (every ``record_every``-th).
    scenarios : int
        Runs held at once.
    record_every : int
    bytes : int
        Estimated peak memory of the call [bytes].
    disk_bytes : int
        What ``stream_to`` writes to disk [bytes] (0 when the record stays in memory).
    """

    samples: int
    records: int
    scenarios: int
    record_every: int
    bytes: int
    disk_bytes: int = 0

    def __str__(self):
        runs = "" if self.scenarios == 1 else f" in each of {self.scenarios} scenarios"
        kept = ("every one recorded" if self.record_every == 1 else
                f"{self.records:,} recorded (one in {self.record_every})")
        disk = f", {_fmt_bytes(self.disk_bytes)} on disk" if self.disk_bytes else ""
        return (f"about {_fmt_bytes(self.bytes)} in memory for {self.samples:,} control "
                f"samples{runs}, {kept}{disk}")


def _count(duration, sample_rate, record_every, owner):
    duration, sample_rate, n = _check_run_args(duration, sample_rate, owner)
    if isinstance(record_every, bool) or not isinstance(record_every, numbers.Integral) \
            or record_every < 1:
        raise ValueError(f"{owner}: record_every = {record_every!r} must be an integer >= 1")
    samples = n + 1
    return samples, -(-samples // int(record_every))


def _stream_segment(record_every, engine, align=1):
    """Control samples per chunk of a streamed run: STREAM_CHUNK_BYTES, a multiple of align."""
    per = _BYTES_PER_SAMPLE + (_BYTES_PER_RECORD + _STREAM_RECORD_BYTES) / record_every
    if engine == "python":
        per += _PY_SAMPLE_BYTES + _PY_RECORD_BYTES / record_every
    length = int(STREAM_CHUNK_BYTES // per)
    return max(align, length // align * align)


def _bytes(samples, records, scenarios, record_every, engine, stream, z_size):
    per_record = _BYTES_PER_RECORD + _BYTES_PER_Z * (z_size - 1)
    if stream:  # one chunk at a time, stacked into one array to be written
        length = _stream_segment(record_every, engine)
        samples = min(samples, length + 2)
        records = min(records, -(-samples // record_every) + 1)
        per_record += _STREAM_RECORD_BYTES
    total = samples * _BYTES_PER_SAMPLE + records * per_record * scenarios
    if engine == "python":  # the lists of one segment, then float arrays
        seg = min(samples, PY_SEGMENT + 2)
        total += seg * _PY_SAMPLE_BYTES + -(-seg // record_every) * _PY_RECORD_BYTES
    return int(total)


def estimate_record_bytes(duration, sample_rate, *, record_every=1, scenarios=1,
                          engine="auto", stream=False, z_size=1):
    """How much memory a run will take, before it starts.

    The estimate bounds the growth of the process's peak memory during the
    call (the loop's buffers, the DataFrame and the temporaries of building
    it; ``tests/test_reliability.py`` measures it): 48 bytes per control
    sample (sample times and reference) plus 240 bytes per recorded sample
    and scenario, about 1.3 times what was measured; the Python loop adds its
    lists for one segment of :data:`PY_SEGMENT` samples (about 30 MB). A
    streamed run (``stream=True``) holds one chunk at a time
    (:data:`STREAM_CHUNK_BYTES`) and writes 104 bytes per recorded sample to disk.

    Parameters
    ----------
    duration : float
        Length of each run [s].
    sample_rate : float
        Control rate [Hz].
    record_every : int
        Keep every N-th sample (≥ 1).
    scenarios : int
        Runs whose records are held at once (a batch).
    engine : {"auto", "python", "compiled"}
        Which loop; ``"auto"`` takes the larger (Python loop) estimate.
    stream : bool
        The record goes to disk in chunks (``simulate(..., stream_to=...)``).
    z_size : int
        Deflection states per sample (1; the number of blocks for GMS).

    Returns
    -------
    RecordSize

    Examples
    --------
    A 10 s run at 5 kHz, and the same typed as 10 000 s (ms meant as s):

    >>> str(estimate_record_bytes(10.0, 5000.0, engine="compiled"))
    'about 14.4 MB in memory for 50,001 control samples, every one recorded'
    >>> estimate_record_bytes(1e4, 5000.0, engine="compiled").bytes > 10**10
    True
    """
    samples, records = _count(duration, sample_rate, record_every, "estimate_record_bytes")
    if engine not in ENGINES:
        raise ValueError(f"estimate_record_bytes: engine = {engine!r}: expected 'auto', 'python' "
                         "or 'compiled'")
    scenarios = int(validate_number("estimate_record_bytes", "scenarios", scenarios, low=1,
                                    allowed="number of runs, >= 1"))
    z_size = int(validate_number("estimate_record_bytes", "z_size", z_size, low=1,
                                 allowed="deflection states per sample, >= 1"))
    engine = "python" if engine == "auto" else engine
    disk = records * len(COLUMNS) * 8 * scenarios if stream else 0
    return RecordSize(samples, records, scenarios, int(record_every),
                      _bytes(samples, records, scenarios, int(record_every), engine, stream,
                             z_size), disk)


def _fitting_record_every(samples, scenarios, engine, limit, z_size):
    """The smallest record_every that brings a run under ``limit``, or None if none does."""
    lo, hi = 1, samples
    if _bytes(samples, 1, scenarios, samples, engine, False, z_size) > limit:
        return None
    while lo < hi:
        mid = (lo + hi) // 2
        if _bytes(samples, -(-samples // mid), scenarios, mid, engine, False, z_size) <= limit:
            hi = mid
        else:
            lo = mid + 1
    return lo


def check_record_size(duration, sample_rate, *, record_every=1, scenarios=1, engine="auto",
                      stream_to=None, max_record_bytes=None, owner="simulate", z_size=1):
    """Refuse, before any work, a call whose record would not fit in memory (or on disk).

    :func:`simulate`, :func:`simulate_batch` and :func:`frictionlib.maps.gain_map`
    call it; a sweep that holds many runs at once (e.g. a benchmark) can call it
    with its own ``scenarios`` and ``owner`` first.

    Parameters
    ----------
    duration, sample_rate, record_every, scenarios, engine, z_size
        As for :func:`estimate_record_bytes`.
    stream_to : path, optional
        The folder a streamed run writes to: memory is one chunk, and the disk
        there must have room for the record.
    max_record_bytes : float, optional
        The limit [bytes]; default :func:`memory_limit`.
    owner : str
        Who asks (named in the message).

    Returns
    -------
    RecordSize
        The estimate, if it fits.

    Raises
    ------
    ValueError
        Above the limit: the message gives the size, the limit and where it
        comes from, and the ways out (``record_every``, ``stream_to``, fewer
        scenarios, a shorter run). A call estimated below
        :data:`ALWAYS_FITS_BYTES` is only held to an explicit limit
        (``max_record_bytes``, :data:`MEMORY_LIMIT_ENV`).

    Examples
    --------
    >>> check_record_size(1e5, 5000.0, max_record_bytes=1e9)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: simulate: this call would take about 144 GB in memory for 500,000,001 control ...
    """
    size = estimate_record_bytes(duration, sample_rate, record_every=record_every,
                                 scenarios=scenarios, engine=engine,
                                 stream=stream_to is not None, z_size=z_size)
    if (size.bytes <= ALWAYS_FITS_BYTES and stream_to is None and max_record_bytes is None
            and not os.environ.get(MEMORY_LIMIT_ENV, "").strip()):
        return size  # a short run: not worth reading the system's memory (30 µs)
    limit, source = memory_limit(max_record_bytes)
    engine = "python" if engine == "auto" else engine
    if stream_to is not None:
        folder = pathlib.Path(stream_to)
        existing = next((p for p in [folder, *folder.parents] if p.exists()), pathlib.Path("."))
        free = shutil.disk_usage(existing).free
        if size.disk_bytes > 0.95 * free:
            raise ValueError(
                f"{owner}: the streamed record would take {_fmt_bytes(size.disk_bytes)} on disk "
                f"({size.records:,} recorded samples), more than the {_fmt_bytes(free)} free "
                f"at {existing}: keep fewer samples (record_every = N divides it by N) or "
                "stream to a disk with room")
    if size.bytes <= limit:
        return size
    seconds = float(duration)
    ways = []
    fit = _fitting_record_every(size.samples, size.scenarios, engine, limit, z_size)
    if fit is not None and fit > size.record_every and owner != "gain_map":
        ways.append(f"record_every = {fit} or more (one sample in {fit} kept; the loop still "
                    "runs every sample)")
    elif fit is not None and fit > size.record_every:
        ways.append(f"record_rate = {float(sample_rate) / fit:.4g} Hz or less")
    elif fit is None:
        ways.append("record_every alone cannot do it: the sample times and the reference of "
                    f"{size.samples:,} samples take "
                    f"{_fmt_bytes(size.samples * _BYTES_PER_SAMPLE)} themselves")
    if owner == "simulate":
        ways.append(f"stream_to = 'a new folder' (the record goes to disk in chunks of about "
                    f"{_fmt_bytes(STREAM_CHUNK_BYTES)}: "
                    f"{_fmt_bytes(size.records * len(COLUMNS) * 8)} on disk, or that divided "
                    "by N with record_every = N)")
    if size.scenarios > 1:
        one = estimate_record_bytes(duration, sample_rate, record_every=record_every,
                                    engine=engine, z_size=z_size).bytes
        ways.append(f"fewer scenarios per call (about {max(1, int(limit // one))} fit)"
                    if one <= limit else "fewer scenarios per call")
    ways.append(f"a shorter duration or a lower sample rate (duration is in seconds: "
                f"{seconds:g} s is {seconds / 3600:.3g} h)" if seconds >= 3600 else
                "a shorter duration or a lower sample rate")
    raise ValueError(f"{owner}: this call would take {size}, above the limit of "
                     f"{_fmt_bytes(limit)} ({source}; to change it pass max_record_bytes= or "
                     f"set os.environ[{MEMORY_LIMIT_ENV!r}] in bytes). Ways out: "
                     + "; ".join(ways) + ".")


# -- a record streamed to disk --------------------------------------------------------------------

_META = "meta.json"
_FORMAT = "frictionlib record, chunks of .npy (columns × rows), version 1"
_UNITS = dict(t="s", x="m", v="m/s", z="m", F="N", u="V", u_cmd="V", x_d="m", v_d="m/s",
              a_d="m/s²", x_meas="m", v_est="m/s", z_hat="m")


class StreamedRecord:
    """A run's record on disk (``simulate(..., stream_to=folder)``), read chunk by chunk.

    The folder holds ``chunk_000000.npy``, ``chunk_000001.npy``, … — each a
    float64 array of shape (13, rows): the columns :data:`COLUMNS` in that
    order, SI units — and ``meta.json`` (the columns, their units, the rows of
    each chunk, whether the run completed and why it stopped if not, the
    settings as text). ``meta.json`` is rewritten after each chunk, so a run
    stopped by anything — Ctrl-C, a divergence, a killed kernel — leaves every
    finished chunk readable. NumPy's own format: exact floats, written at disk
    speed, read back memory-mapped; Parquet would need pyarrow and CSV is
    about a hundred times slower to write.

    Parameters
    ----------
    path : str or path
        The folder.

    Attributes
    ----------
    path : pathlib.Path
    rows : int
        Recorded samples on disk.
    complete : bool
        The run reached its end.
    stopped : str or None
        Why it did not (Ctrl-C, the SimulationError), if it did not.
    """

    def __init__(self, path):
        self.path = pathlib.Path(path)
        try:
            meta = json.loads((self.path / _META).read_text())
        except FileNotFoundError:
            raise ValueError(f"load_record: {self.path} holds no record ({_META} is missing; "
                             "simulate(..., stream_to=folder) writes one)") from None
        except json.JSONDecodeError as error:
            raise ValueError(f"load_record: {self.path / _META} is not readable JSON: "
                             f"{error}") from None
        if meta.get("format") != _FORMAT:
            raise ValueError(f"load_record: {self.path} holds {meta.get('format')!r}, not "
                             f"{_FORMAT!r}")
        self.meta = meta

    @property
    def rows(self):
        return int(self.meta["rows"])

    @property
    def complete(self):
        return bool(self.meta["complete"])

    @property
    def stopped(self):
        return self.meta["stopped"]

    def __len__(self):
        return self.rows

    def __repr__(self):
        state = "complete" if self.complete else f"incomplete: {self.stopped}"
        return (f"StreamedRecord('{self.path}', {self.rows:,} rows in "
                f"{len(self.meta['chunks'])} chunks, {state})")

    def _arrays(self):
        for chunk in self.meta["chunks"]:
            yield np.load(self.path / chunk["file"], mmap_mode="r")

    def _index(self, name):
        if name not in COLUMNS:
            raise ValueError(f"StreamedRecord: no column {name!r}; columns: {', '.join(COLUMNS)}")
        return COLUMNS.index(name)

    def chunks(self, columns=None):
        """The record as DataFrames, one per chunk (each a few MB); ``columns`` to pick some."""
        names = list(COLUMNS) if columns is None else list(columns)
        index = [self._index(c) for c in names]
        for arr in self._arrays():
            yield pd.DataFrame({c: np.array(arr[i]) for c, i in zip(names, index)})

    def column(self, name):
        """One column over the whole run, as an array (8 bytes per row in memory)."""
        i = self._index(name)
        parts = [np.array(arr[i]) for arr in self._arrays()]
        return np.concatenate(parts) if parts else np.empty(0)

    def load(self, max_record_bytes=None):
        """The whole record as one DataFrame, if it fits the memory limit (:func:`memory_limit`).

        Raises
        ------
        ValueError
            If it does not: then read it with :meth:`chunks` or :meth:`column`.
        """
        need = self.rows * len(COLUMNS) * 8 * 2  # the chunks and the frame built from them
        limit, source = memory_limit(max_record_bytes)
        if need > limit:
            raise ValueError(f"StreamedRecord.load: {self.rows:,} rows take about "
                             f"{_fmt_bytes(need)} to load, above the limit of "
                             f"{_fmt_bytes(limit)} ({source}): read it a chunk at a time "
                             "(.chunks()) or a column at a time (.column('x'))")
        if not self.rows:
            return pd.DataFrame({c: np.empty(0) for c in COLUMNS})
        parts = list(self._arrays())
        return pd.DataFrame({c: np.concatenate([np.asarray(a[i]) for a in parts])
                             for i, c in enumerate(COLUMNS)})


def load_record(path):
    """Open a record that ``simulate(..., stream_to=path)`` wrote (e.g. after a restart).

    Returns
    -------
    StreamedRecord
    """
    return StreamedRecord(path)


class StreamedResult(SimulationResult):
    """The result of ``simulate(..., stream_to=folder)``: the settings here, the record on disk.

    ``record`` is the :class:`StreamedRecord`; ``data`` loads it on first use
    (a ValueError if it would exceed the memory limit: then read
    ``record.chunks()`` or ``record.column(name)``).
    """

    def __init__(self, record, settings):
        self.record = record
        self.settings = settings
        self._data = None

    @property
    def data(self):
        if self._data is None:
            self._data = self.record.load()
        return self._data

    def __repr__(self):
        s = self.settings
        stopped = ", interrupted" if s.get("interrupted") else ""
        return (f"StreamedResult({self.record.rows:,} samples in '{self.record.path}', "
                f"{s.get('duration')} s at {s.get('sample_rate')} Hz, "
                f"controller={s.get('controller')!r}{stopped})")


class _DiskSink:
    """Writes the chunks of a streamed run and keeps meta.json current."""

    def __init__(self, folder, model, settings):
        folder.mkdir(parents=True, exist_ok=True)
        self.folder, self.model = folder, model
        self.meta = dict(format=_FORMAT, columns=list(COLUMNS), units=_UNITS, rows=0, chunks=[],
                         complete=False,
                         stopped="running (or the process ended before the run did)",
                         settings={k: repr(v) for k, v in settings.items()})
        self._write_meta()

    def add(self, rec, times, refs):
        cols = _columns(times, rec, refs, self.model)
        rows = len(cols["t"])
        if not rows:
            return
        name = f"chunk_{len(self.meta['chunks']):06d}.npy"
        np.save(self.folder / name, np.stack([cols[c] for c in COLUMNS]))
        self.meta["chunks"].append({"file": name, "rows": rows})
        self.meta["rows"] += rows
        self._write_meta()

    def close(self, stopped=None):
        self.meta["complete"] = stopped is None
        self.meta["stopped"] = stopped
        self._write_meta()

    def _write_meta(self):
        tmp = self.folder / (_META + ".tmp")
        tmp.write_text(json.dumps(self.meta, indent=1))
        os.replace(tmp, self.folder / _META)


def _stream_folder(stream_to):
    """The folder of ``stream_to``: new or empty; Parquet and CSV names are explained."""
    if stream_to is None:
        return None
    if not isinstance(stream_to, (str, os.PathLike)):
        raise ValueError(f"simulate: stream_to = {stream_to!r}: expected the path of a new folder")
    folder = pathlib.Path(stream_to)
    if folder.suffix.lower() in (".parquet", ".csv", ".npy", ".h5", ".feather"):
        raise ValueError(f"simulate: stream_to = {str(folder)!r}: give a folder; the record is "
                         "written there as chunks of .npy (exact floats at disk speed; Parquet "
                         "would need pyarrow, CSV is a hundred times slower to write). Read "
                         "it back with frictionlib.simulate.load_record(folder).")
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise ValueError(f"simulate: stream_to = {str(folder)!r} exists and is not an empty "
                         "folder: choose a new folder (a record is never written over)")
    return folder


def _check_run_args(duration, sample_rate, owner="simulate"):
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


def _check_models(friction, cart, plant_friction, sensing):
    friction = LuGre() if friction is None else friction
    cart = Cart() if cart is None else cart
    plant_friction = friction if plant_friction is None else plant_friction
    # any model as the plant (ElastoPlastic, GMS: frictionlib.plant_models); a controller that
    # binds the model needs a LuGre one and says so itself
    for name, value, kinds in (("friction", friction, FRICTION_MODELS),
                               ("plant_friction", plant_friction, FRICTION_MODELS),
                               ("cart", cart, (Cart,))):
        if not isinstance(value, kinds):
            raise ValueError(f"simulate: {name} = {value!r} is not a "
                             f"{' or '.join(k.__name__ for k in kinds)}")
    return friction, cart, plant_friction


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


def _call_controller(controller, method, args, owner, state):
    """controller.method(*args) before the run (bind_model, reset), noting where it raised."""
    try:
        return getattr(controller, method)(*args)
    except Exception as error:
        call = f"reset(dt = {args[0]!r} s)" if method == "reset" else f"{method}(friction, cart)"
        x, v, z = state
        error.add_note(f"(raised in {_controller_name(controller)}.{call}, called by {owner} "
                       f"before the run; initial state x = {x!r} m, v = {v!r} m/s, z = {z!r} m)")
        raise


def _scalar_checker(z_bound):
    def check(t, x, v, z):
        if not (-POSITION_BOUND < x < POSITION_BOUND and -VELOCITY_BOUND < v < VELOCITY_BOUND
                and -z_bound < z < z_bound):
            raise _divergence(t, x, v, z)
    return check


def _loop(plant, controller, refs, times, dt, cart, measure, dac, estimator, state,
          external_force, check, exact_velocity, record_every=1, start=0, stop=None):
    """The sampled-data loop of one run (Python floats): the readable reference.

    Runs the control samples ``start ≤ k < stop`` of ``times`` (all by
    default) and records every ``record_every``-th one; returns the record
    (lists) with ``"state"``, the (x, v, z) the plant reached. Long runs call
    it once per segment (:func:`_python_segments`).
    ``frictionlib/engine.py`` compiles the same loop for the built-in pieces.
    """
    n = len(times)
    stop = n if stop is None else stop
    first = -(-start // record_every)
    n_rec = -(-stop // record_every) - first
    x, v, z = state
    K = cart.K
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
            x_meas = measure(x)
            if k:
                v_est = v if exact_velocity else estimator.update(k, x_meas)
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
            if k + 1 < n:
                f = K * u if external_force is None else K * u + external_force(t, x, v)
                x, v, z = step(x, v, z, f, dt)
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
    return rec


def _columns(times, rec, ref_arrays, friction_model):
    """The columns of one run's record (lists or arrays per column; the first rows of times)."""
    def col(name):
        return np.asarray(rec[name], dtype=float)

    x, v, z = col("x"), col("v"), col("z")
    rows = len(x)
    return {"t": times[:rows], "x": x, "v": v, "z": fr.recorded_deflection(friction_model, z),
            "F": fr.friction_force(friction_model, z, v),
            "u": col("u"), "u_cmd": col("u_cmd"),
            "x_d": ref_arrays[0][:rows], "v_d": ref_arrays[1][:rows],
            "a_d": ref_arrays[2][:rows], "x_meas": col("x_meas"), "v_est": col("v_est"),
            "z_hat": col("z_hat") if rec["z_hat"] is not None else np.full(rows, np.nan)}


def _frame(times, rec, ref_arrays, friction_model):
    """DataFrame of one run from its record; a partial record takes the first rows of times."""
    return pd.DataFrame(_columns(times, rec, ref_arrays, friction_model), columns=list(COLUMNS))


def _make_dac(sensing, cart):
    if sensing.dac_bits is None:
        return lambda u: saturate(u, cart.u_max)
    return dac(cart.u_max, sensing.dac_bits)


def _sample_times(n, sample_rate):
    return np.arange(n + 1) / sample_rate


def _evaluate_reference(reference, times):
    """(x_d, ẋ_d, ẍ_d) at ``times`` as float arrays, checked: three, finite, one per time."""
    name = _controller_name(reference)
    try:
        out = reference.evaluate(times)
    except Exception as error:
        error.add_note(f"(raised in {name}.evaluate(t), for the sample times of the run "
                       "before it started)")
        raise
    try:
        arrays = [np.asarray(a, dtype=float) for a in out]
    except (TypeError, ValueError):
        arrays = None
    if arrays is None or len(arrays) != 3:
        raise ValueError(f"simulate: reference {name}: evaluate(t) returned "
                         f"{type(out).__name__}; expected three arrays x_d, ẋ_d, ẍ_d "
                         "[m, m/s, m/s²] of real numbers, one value per time")
    for i, (column, a) in enumerate(zip(("x_d", "ẋ_d", "ẍ_d"), arrays)):
        if a.shape != times.shape:
            if a.ndim:
                raise ValueError(f"simulate: reference {name}: evaluate(t) gave {column} of "
                                 f"shape {a.shape} for {times.shape} times; one value per time")
            arrays[i] = a = np.full(times.shape, float(a))
        bad = ~np.isfinite(a)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"simulate: reference {name} gives {column} = {float(a[k])!r} at "
                             f"t = {times[k]:.6g} s; a reference must be finite")
    return tuple(arrays)


def _reference_samples(reference, n, sample_rate):
    """Sample times [s] and the (x_d, ẋ_d, ẍ_d) arrays, sampled once before the loop."""
    times = _sample_times(n, sample_rate)
    return times, _evaluate_reference(reference, times)


def _reference_range(reference, sample_rate):
    """sample(B, E): the times and reference of samples B ≤ k < E (a streamed run's chunks)."""
    def sample(begin, end):
        times = np.arange(begin, end) / sample_rate
        return times, _evaluate_reference(reference, times)
    return sample


def _slices(times, ref_arrays):
    """sample(B, E) over arrays sampled before the run."""
    def sample(begin, end):
        return times[begin:end], tuple(a[begin:end] for a in ref_arrays)
    return sample


def _z_bound(z0, plant_friction):
    return max(abs(z0), plant_friction.z_max) * 10.0 + 1e-3


def _segments(n, length, align):
    """(B, K0, K1, E) per segment: samples K0 ≤ k < K1 of n, on arrays of samples B ≤ k < E.

    B is a multiple of ``align`` (divisible by record_every and the velocity
    estimator's period, so k % every and k % record_every are the same in the
    segment's own numbering). A later segment's arrays start one sample early,
    so that its first sample is not the loop's k = 0 (the start), and every
    segment's arrays end one sample late, so that its last sample steps the
    plant to times[k + 1].
    """
    length = max(align, length // align * align)
    k0 = 0
    while k0 < n:
        begin = k0 - 1 if k0 else 0
        k1 = min(n, begin + length + 1)
        yield begin, k0, k1, min(n, k1 + 1)
        k0 = k1


def _as_arrays(rec, rows=None):
    """A record of lists as float arrays (the first ``rows``); z_hat stays None if absent."""
    return {name: None if values is None else np.array(values[:rows], dtype=float)
            for name, values in rec.items() if name != "state"}


def _python_segments(controller, sample, n, dt, sensing, cart, plant, state, external_force,
                     z_bound, record_every, emit, length=None):
    """Run the Python loop over samples 0 ≤ k < n segment by segment (:func:`_segments`).

    ``sample(B, E)`` gives the times and reference arrays of samples B ≤ k < E;
    ``emit(record, times, refs)`` gets each segment's record (float arrays)
    with the times and reference of its recorded samples. Only one segment's
    Python lists exist at a time. Ctrl-C: the part of the segment recorded so
    far is emitted and the KeyboardInterrupt re-raised with ``samples_done``.
    """
    res = sensing.resolution
    if res is None:
        measure = float
    else:
        inv_res, phase = 1.0 / res, sensing.encoder_phase
        measure = lambda x: math.floor(x * inv_res + phase) * res  # noqa: E731
    check = scalar_check = _scalar_checker(z_bound)
    if np.ndim(state[2]):  # a GMS plant: z holds one deflection per block; bound the largest

        def check(t, x, v, z):
            scalar_check(t, x, v, float(np.abs(z).max()))

    dac_fn = _make_dac(sensing, cart)
    estimator = VelocityEstimator(sensing, dt)
    length = PY_SEGMENT if length is None else length
    done = 0  # samples whose record was emitted
    try:
        for begin, k0, k1, end in _segments(n, length, math.lcm(record_every,
                                                               sensing.velocity_every)):
            times, refs = sample(begin, end)
            start, stop = k0 - begin, k1 - begin
            first = -(-start // record_every) * record_every  # first recorded sample, local
            try:
                rec = _loop(plant, controller, list(map(RefSample, *(a.tolist() for a in refs))),
                            times.tolist(), dt, cart, measure, dac_fn, estimator, state,
                            external_force, check, sensing.exact_velocity, record_every, start,
                            stop)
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
            state = rec["state"]
            emit(_as_arrays(rec), times[first:stop:record_every],
                 tuple(a[first:stop:record_every] for a in refs))
            done = k1
    except KeyboardInterrupt as interrupt:
        interrupt.samples_done = done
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


def _python_run(controller, times, ref_arrays, dt, sensing, cart, plant, state, external_force,
                z_bound, record_every=1):
    """One run through the Python loop: the record as a dict of float arrays.

    Ctrl-C: the KeyboardInterrupt carries ``partial_record`` (the samples before
    it) and ``samples_done``.
    """
    sink = _MemorySink()
    try:
        _python_segments(controller, _slices(times, ref_arrays), len(times), dt, sensing, cart,
                         plant, state, external_force, z_bound, record_every, sink.add)
    except KeyboardInterrupt as interrupt:
        interrupt.partial_record = sink.record()
        raise
    return sink.record()


# -- which engine -------------------------------------------------------------------------------

#: The values of ``engine``.
ENGINES = ("auto", "python", "compiled")
_told_no_numba = []


#: The plant friction models the compiled kernel integrates (exactly these types, not subclasses:
#: a subclass may change what the Python plant computes).
KERNEL_PLANT_FRICTIONS = (LuGre, DirectionalLuGre, ElastoPlastic, GMS)


def _kernel_blockers(controller, cart, plant_friction, external_force=None, plant=None):
    """Why the compiled kernel cannot run these pieces (empty if it can)."""
    reasons = []
    cls = type(controller)
    if "_engine_spec" not in cls.__dict__:
        reasons.append(f"the controller {cls.__name__} (the kernel contains only the "
                       "controllers whose class defines _engine_spec; frictionlib.engine says "
                       "how to add one)")
    else:
        replaced = [n for n in ("reset", "update", "_engine_spec") if n in vars(controller)]
        if replaced:
            reasons.append(f"a {cls.__name__} whose {', '.join(replaced)} was replaced on "
                           "the instance")
    if external_force is not None and type(external_force) is not ConstantForce:
        reasons.append("an external_force callable (other than a ConstantForce)")
    if plant is not None:
        reasons.append("a custom plant")
    if type(cart) is not Cart:
        reasons.append(f"a cart of type {type(cart).__name__}")
    if type(plant_friction) not in KERNEL_PLANT_FRICTIONS:
        reasons.append(f"plant friction of type {type(plant_friction).__name__}")
    return reasons


def _engine_module():
    """frictionlib.engine if numba imports, else None (imported on first use only)."""
    from . import engine
    return engine if engine.available() else None


def _no_numba(owner, engine, stacklevel=3):
    from .engine import INSTALL_HINT
    if engine == "compiled":
        raise ImportError(f"{owner}(engine='compiled'): numba is not installed; "
                          f"{INSTALL_HINT}")
    if not _told_no_numba:
        # Once per process: a sweep of a thousand runs should not repeat it. A warning (not a
        # print) so that it shows in notebooks and scripts alike and can be filtered.
        _told_no_numba.append(True)
        warnings.warn(f"numba is not installed: the built-in controllers run in the Python "
                      f"loop (about 40 times slower); {INSTALL_HINT}. Said once per process.",
                      EngineWarning, stacklevel=stacklevel)


def _select_engine(engine, reasons, owner):
    """'python' or 'compiled' for one run; raises for an impossible ``engine="compiled"``."""
    if engine not in ENGINES:
        raise ValueError(f"{owner}: engine = {engine!r}: expected 'auto', 'python' or "
                         "'compiled'")
    if engine == "python":
        return "python"
    if reasons:
        if engine == "compiled":
            raise ValueError(
                f"{owner}(engine='compiled'): the compiled kernel cannot run "
                f"{'; '.join(reasons)}: it contains only the built-in pieces. Use "
                "engine='python' (the readable loop runs any controller, external force and "
                "plant) or engine='auto' (the default, which picks the Python loop here)")
        return "python"
    if _engine_module() is None:
        _no_numba(owner, engine, stacklevel=4)  # the caller of simulate()
        return "python"
    return "compiled"


def _kernel_record(engine, scenario, rec):
    """The record dict of one scenario from its rows of the kernel's record (views)."""
    r = dict(zip(engine.REC_ROWS, rec))
    if scenario.n_blocks:  # GMS: one row per block after REC_ROWS, as (samples, N)
        rows = len(engine.REC_ROWS)
        r["z"] = np.ascontiguousarray(rec[rows:rows + scenario.n_blocks].T)
    if not hasattr(scenario.controller, "z_hat"):
        r["z_hat"] = None
    return r


def _kernel_records(engine, scenarios, rec, status, err):
    """One record dict (views of ``rec``) or SimulationError per scenario of the kernel."""
    out = []
    for i, s in enumerate(scenarios):
        if status[i] == engine.DIVERGED:
            t, x, v, z = (float(e) for e in err[i, :4])
            out.append(_divergence(t, x, v, z))
        elif status[i] == engine.BAD_VOLTAGE:
            t, x, v, z, u_cmd = (float(e) for e in err[i, :5])
            if s.n_blocks:  # GMS: the loop's state holds the N deflections, as Python's does
                z = s.blocks()
            out.append(_bad_voltage(t, u_cmd, x, v, z, controller=s.controller))
        else:
            out.append(_kernel_record(engine, s, rec[i]))
    return out


def _compiled_runs(scenarios, times, ref_arrays, record_every, progress=None):
    """Run engine.Scenario objects: one record dict (or SimulationError) per scenario.

    Ctrl-C (delivered between the kernel's chunks): the KeyboardInterrupt carries
    ``partial_records`` (the samples before it, per scenario) and ``samples_done``.
    """
    engine = _engine_module()
    try:
        rec, status, err = engine.run_scenarios(scenarios, times, ref_arrays, record_every,
                                                progress)
    except KeyboardInterrupt as interrupt:
        partial = getattr(interrupt, "engine_partial", None)
        if partial is not None:
            rec, status, err, done = partial
            interrupt.partial_records = _kernel_records(
                engine, scenarios, rec[:, :, :-(-done // record_every)], status, err)
            interrupt.samples_done = done
        raise
    return _kernel_records(engine, scenarios, rec, status, err)


def _compiled_segments(scenario, sample, n, record_every, emit, length):
    """The kernel over samples 0 ≤ k < n segment by segment (a streamed run); see
    :func:`_python_segments` for ``sample``, ``emit`` and Ctrl-C."""
    engine = _engine_module()
    align = math.lcm(record_every, int(scenario.sv[11]))  # sv[11]: the estimator's period
    done = 0  # samples whose record was emitted
    try:
        for begin, k0, k1, end in _segments(n, length, align):
            times, refs = sample(begin, end)
            start, stop = k0 - begin, k1 - begin
            first = -(-start // record_every) * record_every
            try:
                rec, status, err = engine.run_scenarios([scenario], times, refs, record_every,
                                                        start=start, stop=stop)
            except KeyboardInterrupt as interrupt:
                partial = getattr(interrupt, "engine_partial", None)
                if partial is not None and partial[1][0] == engine.OK:
                    k = partial[3]
                    rows = max(0, -(-k // record_every) - first // record_every)
                    r = _kernel_records(engine, [scenario], partial[0][:, :, :rows],
                                        partial[1], partial[2])[0]
                    emit(r, times[first:k:record_every],
                         tuple(a[first:k:record_every] for a in refs))
                    done = begin + k
                raise
            r = _kernel_records(engine, [scenario], rec, status, err)[0]
            if isinstance(r, SimulationError):
                # the samples recorded before the failure are emitted (a stream keeps them)
                k = int(err[0, 5])
                rows = max(0, -(-k // record_every) - first // record_every)
                emit(_kernel_record(engine, scenario, rec[0, :, :rows]),
                     times[first:k:record_every], tuple(a[first:k:record_every] for a in refs))
                raise r
            emit(r, times[first:stop:record_every],
                 tuple(a[first:stop:record_every] for a in refs))
            done = k1
    except KeyboardInterrupt as interrupt:
        interrupt.samples_done = done
        raise


def _interrupted(owner, interrupt, duration, sample_rate):
    """The sentence of a SimulationInterrupted: where the run stopped."""
    done = getattr(interrupt, "samples_done", 0)
    total = int(round(duration * sample_rate)) + 1
    return (f"{owner} was interrupted (Ctrl-C or the stop button) at t = "
            f"{max(done - 1, 0) / sample_rate:.6g} s of {duration:g} s ({done:,} of {total:,} "
            "samples run); what was computed is this exception's .partial "
            "(in a notebook: import sys; sys.last_value.partial)")


def _sampled_before_run(reference, n, sample_rate, owner, duration):
    """_reference_samples, a Ctrl-C during it being a SimulationInterrupted with nothing run."""
    try:
        return _reference_samples(reference, n, sample_rate)
    except KeyboardInterrupt as interrupt:
        raise SimulationInterrupted(_interrupted(owner, interrupt, duration, sample_rate)
                                    + " (None: it stopped while sampling the reference, before "
                                    "the first sample)", None) from None


def _check_reference(reference, owner):
    """The reference as an object with evaluate: None holds 0 m, a number r holds r m (Hold)."""
    if reference is None:
        return Hold(0.0)
    if isinstance(reference, numbers.Real) and not isinstance(reference, (bool, np.bool_)):
        return Hold(float(reference))
    if not callable(getattr(reference, "evaluate", None)):
        raise ValueError(f"{owner}: reference = {reference!r} is not a reference: give an "
                         "object with evaluate(t) -> (x_d, ẋ_d, ẍ_d), e.g. Step(0.1) (a 0.1 m "
                         "step) or Hold(0.1) (hold 0.1 m) from frictionlib, a number (a set "
                         "point held from t = 0 [m]) or None (hold 0 m)")
    return reference


def _check_initial_state(initial_state, plant_frictions, owner):
    """(x0, v0, z0) as floats: finite, inside the divergence bounds, |z0| ≤ Fs/σ0 (Property 1)."""
    try:
        values = tuple(initial_state)
    except TypeError:
        values = None
    if values is None or len(values) != 3:
        raise ValueError(f"{owner}: initial_state = {initial_state!r}: expected (x0, v0, z0) in "
                         "m, m/s, m")
    x0 = validate_number(owner, "initial_state x0", values[0], low=-POSITION_BOUND,
                         high=POSITION_BOUND, low_open=True, high_open=True,
                         allowed=f"position in m, |x0| < {POSITION_BOUND} m (the divergence "
                         "bound)")
    v0 = validate_number(owner, "initial_state v0", values[1], low=-VELOCITY_BOUND,
                         high=VELOCITY_BOUND, low_open=True, high_open=True,
                         allowed=f"velocity in m/s, |v0| < {VELOCITY_BOUND} m/s (the divergence "
                         "bound)")
    z0 = validate_number(owner, "initial_state z0", values[2],
                         allowed="bristle deflection in m, |z0| ≤ Fs/σ0 (Property 1)")
    for model in plant_frictions:
        bound = getattr(model, "z_max", None)
        # 1e-12 relative: z0 = model.z_max computed another way is still the bound itself
        if bound is not None and abs(z0) > bound * (1.0 + 1e-12):
            if hasattr(model, "break_deflections"):  # GMS: the model's own bound
                why = (f"no block holds more than its break deflection, max α_i Fs/k_i = "
                       f"{bound * 1e6:.4g} µm")
            else:
                why = (f"Fs/σ0 = {bound * 1e6:.4g} µm bounds the deflection (Property 1: "
                       "|z(0)| ≤ Fs/σ0 keeps |z(t)| ≤ Fs/σ0)")
            raise ValueError(f"{owner}: initial_state z0 = {z0!r} m cannot exist in the plant's "
                             f"{type(model).__name__} friction: {why}; give |z0| ≤ "
                             f"{bound:.6g} m")
    return x0, v0, z0


def _check_record_every(record_every, owner):
    if isinstance(record_every, bool) or not isinstance(record_every, numbers.Integral) \
            or record_every < 1:
        raise ValueError(f"{owner}: record_every = {record_every!r} must be an integer >= 1")
    return int(record_every)


def simulate(controller, reference, duration, sample_rate, sensing=None, friction=None,
             cart=None, plant_friction=None, *, initial_state=(0.0, 0.0, 0.0),
             max_substep=DEFAULT_MAX_SUBSTEP, external_force=None, plant=None, engine="auto",
             record_every=1, stream_to=None, max_record_bytes=None):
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
        ``"compiled"`` the numba kernel of :mod:`frictionlib.engine` (the same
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
        within about 0.25 s in the compiled engine, at once in the Python
        loop): ``.partial`` is the result of the samples run before it,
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
    duration, sample_rate, n = _check_run_args(duration, sample_rate)
    if engine not in ENGINES:
        raise ValueError(f"simulate: engine = {engine!r}: expected 'auto', 'python' or "
                         "'compiled'")
    sensing = Sensing.ideal() if sensing is None else sensing
    if not isinstance(sensing, Sensing):
        raise ValueError(f"simulate: sensing = {sensing!r} is not a Sensing")
    friction, cart, plant_friction = _check_models(friction, cart, plant_friction, sensing)
    reference = _check_reference(reference, "simulate")
    x0, v0, z0 = _check_initial_state(initial_state, [plant_friction], "simulate")
    record_every = _check_record_every(record_every, "simulate")
    folder = _stream_folder(stream_to)
    for name in ("reset", "update"):
        if not callable(getattr(controller, name, None)):
            raise ValueError(f"simulate: controller {controller!r} has no {name}() method")
    chosen = _select_engine(engine, _kernel_blockers(controller, cart, plant_friction,
                                                     external_force, plant), "simulate")
    check_record_size(duration, sample_rate, record_every=record_every, engine=chosen,
                      stream_to=folder, max_record_bytes=max_record_bytes,
                      z_size=getattr(plant_friction, "n_blocks", 1))

    dt = 1.0 / sample_rate
    if folder is None:
        times, ref_arrays = _sampled_before_run(reference, n, sample_rate, "simulate", duration)

    bind = getattr(controller, "bind_model", None)
    if callable(bind):
        _call_controller(controller, "bind_model", (friction, cart), "simulate", (x0, v0, z0))
    _call_controller(controller, "reset", (dt,), "simulate", (x0, v0, z0))

    plant = make_plant(plant_friction, cart, max_substep) if plant is None else plant
    z_bound = _z_bound(z0, plant_friction)
    settings = dict(controller=controller, reference=reference, duration=duration,
                    sample_rate=sample_rate, sensing=sensing, friction=friction, cart=cart,
                    plant_friction=plant_friction, max_substep=max_substep,
                    initial_state=(x0, v0, z0), record_every=record_every, engine=chosen)
    state = (x0, v0, fr.initial_deflection(plant_friction, z0))
    if folder is not None:
        settings["stream_to"] = str(folder)
        return _stream_run(folder, chosen, controller, reference, n + 1, dt, sensing, cart,
                           plant, plant_friction, state, external_force, z_bound, settings)
    try:
        if chosen == "compiled":
            from .engine import Scenario
            rec = _compiled_runs([Scenario(controller, plant, cart, sensing, dt, (x0, v0, z0),
                                           z_bound, external_force)], times, ref_arrays,
                                 record_every)[0]
            if isinstance(rec, SimulationError):
                raise rec
        else:
            rec = _python_run(controller, times, ref_arrays, dt, sensing, cart, plant, state,
                              external_force, z_bound, record_every)
    except KeyboardInterrupt as interrupt:
        rec = getattr(interrupt, "partial_record", None)
        if rec is None:
            rec = (getattr(interrupt, "partial_records", None) or [None])[0]
        partial = None
        if isinstance(rec, dict):
            partial = SimulationResult(
                _frame(times[::record_every], rec,
                       tuple(a[::record_every] for a in ref_arrays), plant_friction),
                dict(settings, interrupted=True,
                     samples_done=getattr(interrupt, "samples_done", 0)))
        raise SimulationInterrupted(_interrupted("simulate", interrupt, duration, sample_rate),
                                    partial) from None
    return SimulationResult(_frame(times[::record_every], rec,
                                   tuple(a[::record_every] for a in ref_arrays), plant_friction),
                            settings)


def _stream_run(folder, chosen, controller, reference, samples, dt, sensing, cart, plant,
                plant_friction, state, external_force, z_bound, settings):
    """simulate(..., stream_to=folder): the run in chunks, each written as it is done."""
    record_every, sample_rate = settings["record_every"], settings["sample_rate"]
    sink = _DiskSink(folder, plant_friction, settings)
    sample = _reference_range(reference, sample_rate)
    length = _stream_segment(record_every, chosen)
    try:
        if chosen == "compiled":
            from .engine import Scenario
            scenario = Scenario(controller, plant, cart, sensing, dt,
                                settings["initial_state"], z_bound, external_force)
            _compiled_segments(scenario, sample, samples, record_every, sink.add, length)
        else:
            _python_segments(controller, sample, samples, dt, sensing, cart, plant, state,
                             external_force, z_bound, record_every, sink.add, length)
    except KeyboardInterrupt as interrupt:
        message = _interrupted("simulate", interrupt, settings["duration"], sample_rate)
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


def _as_list(value, n, name):
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ValueError(f"simulate_batch: {len(value)} {name} for {n} controllers")
        return list(value)
    return [value] * n


def simulate_batch(controllers, reference, duration, sample_rate, sensing=None, friction=None,
                   cart=None, plant_friction=None, *, initial_state=(0.0, 0.0, 0.0),
                   max_substep=DEFAULT_MAX_SUBSTEP, record_every=1, progress=None,
                   engine="auto", errors="raise", max_record_bytes=None):
    """Run N scenarios (one per controller), in parallel on all cores where possible.

    Scenarios whose pieces are all built in run in the compiled kernel of
    :mod:`frictionlib.engine`, side by side on all cores (``numba.prange``);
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
    max_record_bytes : float, optional
        Memory the whole batch may take [bytes]; default :func:`memory_limit`.
        Above it the call refuses to start (ValueError with the size, the
        limit and the ways out: ``record_every``, fewer scenarios per call).

    Returns
    -------
    list of SimulationResult (or SimulationError with ``errors="return"``)

    Raises
    ------
    SimulationInterrupted
        Ctrl-C or the stop button: ``.partial`` is the list so far, per
        scenario its result (those cut short have ``settings["interrupted"]``
        True), its SimulationError, or None if it had not started.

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
    if engine not in ENGINES:
        raise ValueError(f"simulate_batch: engine = {engine!r}: expected 'auto', 'python' or "
                         "'compiled'")
    if errors not in ("raise", "return"):
        raise ValueError(f"simulate_batch: errors = {errors!r}: expected 'raise' or 'return'")
    record_every = _check_record_every(record_every, "simulate_batch")
    n_sc = len(controllers)
    duration, sample_rate, n = _check_run_args(duration, sample_rate)
    sensings = _as_list(Sensing.ideal() if sensing is None else sensing, n_sc, "sensings")
    frictions = _as_list(LuGre() if friction is None else friction, n_sc, "friction models")
    plant_frictions = [f if p is None else p for f, p in
                       zip(frictions, _as_list(plant_friction, n_sc, "plant friction models"))]
    cart = Cart() if cart is None else cart
    if not isinstance(cart, Cart):
        raise ValueError(f"simulate_batch: cart = {cart!r} must be one Cart shared by all runs")
    for f, p, s in zip(frictions, plant_frictions, sensings):
        _check_models(f, cart, p, s)
        if not isinstance(s, Sensing):
            raise ValueError(f"simulate_batch: sensing {s!r} is not a Sensing")
    for c in controllers:
        for name in ("reset", "update"):
            if not callable(getattr(c, name, None)):
                raise ValueError(f"simulate_batch: controller {c!r} has no {name}() method")
    reference = _check_reference(reference, "simulate_batch")
    state = _check_initial_state(initial_state, plant_frictions, "simulate_batch")
    blockers = [_kernel_blockers(c, cart, p) for c, p in zip(controllers, plant_frictions)]
    if engine == "compiled" and any(blockers):
        i = next(i for i, b in enumerate(blockers) if b)
        _select_engine("compiled", [f"scenario {i}: {'; '.join(blockers[i])}"],
                       "simulate_batch")
    use_kernel = [False] * n_sc
    if engine != "python" and not all(blockers):
        if _engine_module() is None:
            _no_numba("simulate_batch", engine)
        else:
            use_kernel = [not b for b in blockers]
    check_record_size(duration, sample_rate, record_every=record_every, scenarios=n_sc,
                      engine="compiled" if all(use_kernel) else "python",
                      max_record_bytes=max_record_bytes, owner="simulate_batch",
                      z_size=max(getattr(p, "n_blocks", 1) for p in plant_frictions))
    dt = 1.0 / sample_rate
    times, ref_arrays = _sampled_before_run(reference, n, sample_rate, "simulate_batch",
                                            duration)
    plants = [make_plant(p, cart, max_substep) for p in plant_frictions]
    z_bounds = [_z_bound(state[2], p) for p in plant_frictions]
    for c, f in zip(controllers, frictions):
        bind = getattr(c, "bind_model", None)
        if callable(bind):
            _call_controller(c, "bind_model", (f, cart), "simulate_batch", state)

    records = [None] * n_sc
    partial_ids, interrupt = set(), None
    kernel_ids = [i for i in range(n_sc) if use_kernel[i]]
    python_ids = [i for i in range(n_sc) if not use_kernel[i]]
    current = None
    try:
        if kernel_ids:
            from .engine import Scenario
            scenarios = []
            for i in kernel_ids:
                _call_controller(controllers[i], "reset", (dt,), "simulate_batch", state)
                scenarios.append(Scenario(controllers[i], plants[i], cart, sensings[i], dt,
                                          state, z_bounds[i]))
            current = kernel_ids
            for i, r in zip(kernel_ids, _compiled_runs(scenarios, times, ref_arrays,
                                                       record_every, progress)):
                records[i] = r
        for done, i in enumerate(python_ids, 1):
            current = [i]
            _call_controller(controllers[i], "reset", (dt,), "simulate_batch", state)
            try:
                records[i] = _python_run(controllers[i], times, ref_arrays, dt, sensings[i],
                                         cart, plants[i], (*state[:2], fr.initial_deflection(
                                             plant_frictions[i], state[2])), None,
                                         z_bounds[i], record_every)
            except SimulationError as error:
                records[i] = error
            if progress is not None:
                progress(done, len(python_ids), "scenarios")
        current = None
    except KeyboardInterrupt as stop:
        interrupt = stop
        if current is not None:
            partial = getattr(stop, "partial_records", None)
            if partial is None and getattr(stop, "partial_record", None) is not None:
                partial = [stop.partial_record]
            for i, r in zip(current, partial or []):
                records[i] = r
                if isinstance(r, dict):
                    partial_ids.add(i)

    failed = [(r.t, i) for i, r in enumerate(records) if isinstance(r, SimulationError)]
    if failed and errors == "raise" and interrupt is None:
        raise _in_scenario(records[min(failed)[1]], min(failed)[1])
    times = times[::record_every]
    ref_arrays = tuple(a[::record_every] for a in ref_arrays)
    results = []
    for i in range(n_sc):
        if records[i] is None or isinstance(records[i], SimulationError):
            results.append(None if records[i] is None else _in_scenario(records[i], i))
            continue
        settings = dict(controller=controllers[i], reference=reference, duration=duration,
                        sample_rate=sample_rate, sensing=sensings[i], friction=frictions[i],
                        cart=cart, plant_friction=plant_frictions[i], max_substep=max_substep,
                        initial_state=state, batch_index=i, record_every=record_every,
                        engine="compiled" if use_kernel[i] else "python")
        if i in partial_ids:
            settings.update(interrupted=True, samples_done=getattr(interrupt, "samples_done", 0))
        results.append(SimulationResult(_frame(times, records[i], ref_arrays,
                                               plant_frictions[i]), settings))
        records[i] = None  # the record's arrays are in the frame now
    if interrupt is not None:
        finished = sum(r is not None and i not in partial_ids for i, r in enumerate(results))
        raise SimulationInterrupted(
            _interrupted("simulate_batch", interrupt, duration, sample_rate).replace(
                " samples run)", f" samples run in the scenario(s) then running; {finished} of "
                f"{n_sc} scenarios finished)"), results) from None
    return results


class OpenLoop:
    """A "controller" that plays a given voltage u(t) [V] (open-loop tests, figs. 5.2–5.4).

    Parameters
    ----------
    voltage : callable
        ``u(t)`` in volts for t in seconds (scalar in, scalar out).
    """

    def __init__(self, voltage):
        if not callable(voltage):
            raise ValueError(f"OpenLoop: voltage {voltage!r} must be a callable u(t) in V")
        self.voltage = voltage

    def reset(self, dt):
        """Nothing to reset: the input depends on time only."""

    def update(self, t, x_meas, v_est, ref):
        """u(t) [V]."""
        return float(self.voltage(t))

    def _engine_spec(self):
        """Kind ``open_loop`` for the compiled engine, which plays :meth:`played`."""
        return "open_loop", (), ()

    def played(self, times):
        """u(t) [V] at each of ``times`` [s]: the calls :meth:`update` makes, made before the
        run (the compiled engine plays them).

        Examples
        --------
        >>> OpenLoop(lambda t: 2.0 * t).played(np.array([0.0, 0.5, 1.0])).tolist()
        [0.0, 1.0, 2.0]
        """
        voltage = self.voltage
        out = np.empty(len(times))
        t = 0.0
        try:
            for k, t in enumerate(np.asarray(times, dtype=float).tolist()):
                out[k] = float(voltage(t))
        except Exception as error:
            error.add_note(f"(raised in OpenLoop.voltage(t) at t = {t:.6g} s, sampled before "
                           "the run by the compiled engine)")
            raise
        return out


class ConstantForce:
    """A constant external force [N] on the cart: ``external_force=ConstantForce(f)``.

    The same as ``lambda t, x, v: f``, but the compiled engine knows it (any
    other callable makes :func:`simulate` run the Python loop); the
    identification's force offset is one.

    Parameters
    ----------
    force : float
        Force [N], positive along x.

    Examples
    --------
    >>> ConstantForce(-0.5)(0.0, 0.1, 0.0)
    -0.5
    """

    def __init__(self, force):
        self.force = validate_number("ConstantForce", "force", force,
                                     allowed="a finite force in N")

    def __call__(self, t, x, v):
        """The force [N], whatever t [s], x [m] and v [m/s]."""
        return self.force

    def __repr__(self):
        return f"ConstantForce({self.force!r})"


def simulate_open_loop(voltage, duration, sample_rate=1000.0, friction=None, cart=None,
                       sensing=None, **kwargs):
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


def simulate_imposed_velocity(velocity, duration, sample_rate=10000.0, friction=None, z0=0.0):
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
    duration, sample_rate, n = _check_run_args(duration, sample_rate)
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


def simulate_spring_pull(stiffness=20.0, pull_rate=0.01, duration=10.0, sample_rate=1000.0,
                         friction=None, cart=None, max_substep=DEFAULT_MAX_SUBSTEP):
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
    duration, sample_rate, n = _check_run_args(duration, sample_rate)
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
    x, v, z = np.array(xs), np.array(vs), np.array(zs)
    y = pull_rate * t
    return pd.DataFrame({"t": t, "x": x, "v": v, "z": z, "F": fr.lugre_force(friction, z, v),
                         "y": y, "spring_force": stiffness * (y - x)})
