"""The memory guard: how much a run will hold, and the refusal of one that would not fit.

Before any work, :func:`frictionlib.simulate`, :func:`frictionlib.simulate_batch` and
:func:`frictionlib.maps.gain_map` estimate the memory they will take
(:func:`estimate_record_bytes`) and refuse a call above :func:`memory_limit` with the size,
the limit and the ways out (``record_every``, ``stream_to``, fewer scenarios). The limit is a
share of what the system can still give this process (:func:`available_memory`): the free
memory, a container's memory limit and the process's address-space limit (``ulimit -v``),
whichever is smallest.

The settings live here, in this module (``frictionlib.simulation.memory``), which no
function shadows: ``frictionlib.simulation.memory.MEMORY_LIMIT_FRACTION = 0.8`` takes effect
at the next call.
"""

from __future__ import annotations

import math
import numbers
import os
import pathlib
import shutil
from collections.abc import Iterator
from dataclasses import dataclass

from ..params import validate_number
from .contract import COLUMNS, ENGINES, check_run_args

__all__ = ["MEMORY_LIMIT_FRACTION", "MEMORY_LIMIT_ENV", "FALLBACK_AVAILABLE_BYTES",
           "PY_SEGMENT", "STREAM_CHUNK_BYTES", "ALWAYS_FITS_BYTES", "RecordSize",
           "available_memory", "memory_limit", "estimate_record_bytes", "check_record_size",
           "segments"]

#: Share of the memory available when a call starts (:func:`available_memory`) that one call of
#: :func:`simulate`, :func:`simulate_batch` or :func:`frictionlib.maps.gain_map` may take; above
#: it the call refuses to start with a ValueError that gives the size, the limit and the ways
#: out. To change the limit: ``max_record_bytes=`` in the call, or the environment variable
#: :data:`MEMORY_LIMIT_ENV` (``os.environ["FRICTIONLIB_MAX_RECORD_BYTES"] = "8e9"``, read at
#: each call), or this module's attribute
#: (``frictionlib.simulation.memory.MEMORY_LIMIT_FRACTION = 0.8``, read at each call).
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


def _address_space_available():
    """Bytes of address space left under the process's RLIMIT_AS (``ulimit -v``), or None.

    The soft limit minus the address space the process maps now (``VmSize`` of
    ``/proc/self/status``): an allocation beyond it fails with a MemoryError however
    much memory the machine has free.
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - not on Windows
        return None
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    mapped = 0
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    mapped = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        mapped = 0
    return max(int(soft) - mapped, 0)


def available_memory() -> int | None:
    """Bytes of memory that new allocations can take now, or None if the system does not say.

    Linux: ``MemAvailable`` of ``/proc/meminfo`` (what can be allocated without
    swapping), or less if a container's memory limit (cgroup) leaves less, or if the
    process's address-space limit (``ulimit -v``, RLIMIT_AS) leaves less;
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
    for limit in (_cgroup_available(), _address_space_available()):
        if limit is not None:
            found = limit if found is None else min(found, limit)
    return found


def memory_limit(max_record_bytes: float | None = None) -> tuple[int, str]:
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

    def __str__(self) -> str:
        runs = "" if self.scenarios == 1 else f" in each of {self.scenarios} scenarios"
        kept = ("every one recorded" if self.record_every == 1 else
                f"{self.records:,} recorded (one in {self.record_every})")
        disk = f", {_fmt_bytes(self.disk_bytes)} on disk" if self.disk_bytes else ""
        return (f"about {_fmt_bytes(self.bytes)} in memory for {self.samples:,} control "
                f"samples{runs}, {kept}{disk}")


def _count(duration, sample_rate, record_every, owner):
    duration, sample_rate, n = check_run_args(duration, sample_rate, owner)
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


def estimate_record_bytes(duration: float, sample_rate: float, *, record_every: int = 1,
                          scenarios: int = 1, engine: str = "auto", stream: bool = False,
                          z_size: int = 1) -> RecordSize:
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


def check_record_size(duration: float, sample_rate: float, *, record_every: int = 1,
                      scenarios: int = 1, engine: str = "auto",
                      stream_to: str | os.PathLike[str] | None = None,
                      max_record_bytes: float | None = None, owner: str = "simulate",
                      z_size: int = 1) -> RecordSize:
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


def segments(n: int, length: int, align: int) -> Iterator[tuple[int, int, int, int]]:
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
