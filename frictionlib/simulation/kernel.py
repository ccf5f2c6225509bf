"""The compiled sampled-data loop: the loop of :mod:`frictionlib.simulation.loop`, in numba.

The Python loop is the readable reference that learners study and extend; this module is the same
loop for the built-in pieces, compiled with numba (no ``fastmath``), so that a 10 s run at 5 kHz
costs a small fraction of what the Python loop takes for it (``benchmarks/run.py`` measures both:
``run.compiled_single`` and ``run.python_single`` of ``benchmarks/results.json``, quoted in the
README) and a batch of scenarios runs on all cores (``numba.prange``). It holds no controller, plant
or estimator arithmetic of its own: each built-in piece keeps its arithmetic in one plain-Python
function, its *law*, beside its readable class, which the class calls in the Python engine and which
numba compiles here from the same source (:mod:`frictionlib.kernelspec`: the declarations and
:func:`shared` helpers). So the two engines give the same encoder counts and DAC codes and positions
equal to the last bit (``tests/test_engine.py`` checks |Δx| ≤ 1e-12 m on a matrix of controllers,
sensing, references and model mismatch, and finds the records bit-identical). Users never call
this module: :func:`frictionlib.simulate` (``engine="auto" | "python" | "compiled"``) and
:func:`frictionlib.simulate_batch` do.

What the kernel covers
----------------------
The classes listed in :mod:`frictionlib.simulation.kinds` — each declares its kernel:

- controllers: PD, PID, C-O-A-L, the dynamic feedback (every option: observer sign, Euler or
  exact observer, velocity cut-off, their own friction model and cart), the benchmark's
  anti-windup PID, feed-forward PD and ADRC, and :class:`~frictionlib.simulation.OpenLoop`
  (its voltage u(t) sampled at every control time before the loop, by the same calls the
  Python loop makes);
- plants: symmetric or directional LuGre with any δ (the generic sub-step, or the fused one
  for one symmetric δ = 2 model), the elasto-plastic and the GMS plant (its N block
  deflections as the plant's further state, one record row each), each with its event
  refinement;
- the velocity estimator (finite difference every N cycles, filter in either form and
  placement) or the exact velocity; encoder counts and phase or exact position; DAC bits or
  plain saturation; a :class:`~frictionlib.simulation.ConstantForce` as ``external_force``;
- any reference: it is sampled once before the loop into arrays (x_d, ẋ_d, ẍ_d).

Not covered (``engine="auto"`` then runs the Python loop): a learner's own controller (or a
subclass of a built-in one), an ``external_force`` other than a ConstantForce, a custom
``plant``, friction models or carts other than exactly those listed there.

Generated from the declarations
-------------------------------
:func:`dispatch_source` writes the three dispatchers — the controller update, the plant
sub-step and the estimator update by kind code — from the declarations (a controller law's
parameters are unpacked from its parameter vector by name, its state from the state vector,
and the new state written back); the source is executed in this module and shown in
tracebacks. The kind codes are the positions in :mod:`~frictionlib.simulation.kinds`'s lists.

The kernel is resumable: :func:`run_chunk` advances one scenario from sample k0 to k1 with its
whole state in arrays (``st``: x, v, z, x_meas, v_est, the applied voltage; ``zs``: the
plant's further states; ``es``: the estimator's; ``cs``: the controller's) and keeps every
``record_every``-th sample at record index ``k // record_every − rec_offset``.
:func:`run_scenarios` runs it in chunks of about :data:`CHUNK_SECONDS` of wall time, so a
KeyboardInterrupt (the notebook's stop button) is delivered between chunks.

Compilation and the disk cache
------------------------------
Importing :mod:`frictionlib` imports neither numba nor this module, and importing this module
compiles nothing (``tests/test_engine.py`` checks both in a fresh process). The first call of
a kernel compiles it (``compile.single`` of ``benchmarks/results.json``, measured by
``benchmarks/run.py``) and numba
stores the machine code in a folder named after a *fingerprint* of everything the kernel is
compiled from: this file, :mod:`frictionlib.kernelspec`, every module holding a law or a
shared helper (numba alone would miss an edit of a law in another file and load stale code),
the generated dispatchers, numba's and Python's versions. The folder is, in order of
preference: ``$NUMBA_CACHE_DIR/frictionlib/<fingerprint>``,
``frictionlib/__pycache__/kernels/<fingerprint>`` (older fingerprints there are removed), or
``$XDG_CACHE_HOME/frictionlib/kernels/<fingerprint>`` (default ``~/.cache``) for a read-only
install. Later processes load the code from there instead of compiling it. If no folder is
writable the kernel is compiled without a disk cache, so every process pays the compile time,
and the first run warns once (:class:`~frictionlib.simulation.EngineWarning`) to set
``NUMBA_CACHE_DIR``. Both cases are tested (``tests/test_engine.py::test_read_only_install``).

numba is optional: :func:`available` says whether it can be imported; without it this module
still imports (the kernels are then plain Python functions that nothing calls) and
:mod:`frictionlib.simulation` runs the Python loop.
"""

from __future__ import annotations

import contextlib
import hashlib
import linecache
import math
import os
import pathlib
import shutil
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .. import kernelspec
from ..friction import initial_deflection
from ..kernelspec import LOOP_INPUTS
from ..params import Cart, Rig, Sensing
from ..plant_models import EVENT_STACK, AnyPlant
from ..sensing import (
    Actuator,
    clip_voltage,
    coil_voltage,
    dac_output,
    delay_push,
    encoder_position,
    make_velocity_estimator,
)
from . import kinds
from .contract import (
    BAD_VOLTAGE,
    DIVERGED,
    ERR_LEN,
    OK,
    POSITION_BOUND,
    REC_ROWS,
    VELOCITY_BOUND,
    EngineWarning,
    SimulationError,
    _bad_voltage,
    _divergence,
)
from .inputs import ConstantForce
from .kinds import KernelController
from .memory import segments

if TYPE_CHECKING:
    from .loop import _Emitter, _Sampler

try:  # numba is optional (pip install frictionlib[fast]); nothing is compiled at import
    import numba
    from numba import njit, prange
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover - exercised in a subprocess by tests/test_engine.py
    numba = None  # type: ignore[assignment]
    njit = register_jitable = None  # type: ignore[assignment]
    prange = range  # type: ignore[misc]

__all__ = ["available", "dispatch_source", "fingerprint", "cache_folder", "CONTROLLER_CODES",
           "PLANT_CODES", "ESTIMATOR_CODES", "MAX_CTRL_STATE", "unsupported_reason",
           "controller_spec", "sensing_vector", "run_chunk", "run_batch_chunk", "Scenario",
           "run_scenarios", "compiled_signatures", "kernel_records", "compiled_runs",
           "compiled_segments", "CHUNK_SECONDS"]

#: Why numba could not cache the kernel on disk (no writable folder), if it could not.
CACHE_PROBLEMS = []

#: Kind name → code of every declared controller, plant and estimator kernel.
CONTROLLER_CODES = {k.name: i for i, k in enumerate(kinds.CONTROLLER_KERNELS)}
PLANT_CODES = {k.name: i for i, k in enumerate(kinds.PLANT_KERNELS)}
ESTIMATOR_CODES = {k.name: i for i, k in enumerate(kinds.ESTIMATOR_KERNELS)}
#: Length of the per-scenario controller state array: the longest declared state.
MAX_CTRL_STATE = max([len(k.state) for k in kinds.CONTROLLER_KERNELS] + [1])
#: Scenario state: x, v, z, x_meas, v_est, the voltage applied over the last period, the
#: forces written into the delay line so far.
_ST_LEN = 7
# Sensing vector: has_encoder, res, 1/res, phase, has_dac, step, 1/step, lo, hi, u_max,
# exact_velocity.
_SV_LEN = 11
# Loop vector: K [N/V], the sub-steps and their length h [s] of the first and of the second
# part of a control period (a delay that is not a whole number of periods splits it; the
# first part is empty otherwise), has a constant external force (ConstantForce), its value
# [N], the bound on |z| of the divergence test [m], the index of the plant's further state the
# encoder reads (−1: x), the rig's actuator is not ideal.
_LV_LEN = 10
# Actuator vector (sensing.Actuator.kernel_vector): gain [N/V], has an amplifier, its offset
# [V] and dead zone [V], whole periods of delay, has a fraction of a period, rest force [N].
_AV_LEN = 7


def available() -> bool:
    """True if numba can be imported (the compiled engine can run)."""
    return numba is not None


# -- the dispatchers, generated from the declarations --------------------------------------------

def _controller_branch(code, kernel):
    """The lines of one controller kind in the generated ``controller_update``."""
    if kernel.plays:
        return []
    args, at = [], 0
    for name in kernel.params:
        size = kernel.size(name)
        args.append(f"cp[{at}]" if size == 1 else f"cp[{at}:{at + size}]")
        at += size
    args += [f"cs[{i}]" for i in range(len(kernel.state))] + list(LOOP_INPUTS)
    lines = [f"    if kind == {code}:  # {kernel.name}",
             f"        r = _controller_law_{code}({', '.join(args)})"]
    lines += [f"        cs[{i}] = r[{i + 2}]" for i in range(len(kernel.state))]
    return lines + ["        return r[0], r[1]"]


def dispatch_source() -> str:
    """The Python source of the dispatchers, generated from the declared kernels.

    ``controller_update(kind, cp, cs, t, x_meas, v_est, xd, vd, ad) -> (u, ẑ)``,
    ``plant_substep(kind, pv, x, v, z, f, h, zs, work) -> (x, v, z)``,
    ``estimator_start(kind, ep, es, x_meas, v0)`` and
    ``estimator_update(kind, ep, es, k, x_meas, u_prev) -> v_est``, plus ``PLAYED_KIND``
    (the code of the controller that plays a sampled voltage, or −1).

    Examples
    --------
    >>> print(dispatch_source().splitlines()[2])
    def controller_update(kind, cp, cs, t, x_meas, v_est, xd, vd, ad):
    """
    played = [i for i, k in enumerate(kinds.CONTROLLER_KERNELS) if k.plays]
    lines = ["# generated by frictionlib.simulation.kernel.dispatch_source from the kernels",
             f"PLAYED_KIND = {played[0] if played else -1}",
             "def controller_update(kind, cp, cs, t, x_meas, v_est, xd, vd, ad):"]
    for code, kernel in enumerate(kinds.CONTROLLER_KERNELS):
        lines += _controller_branch(code, kernel)
    lines += ["    return math.nan, math.nan", "",
              "def plant_substep(kind, pv, x, v, z, f, h, zs, work):"]
    for code, kernel in enumerate(kinds.PLANT_KERNELS):
        lines += [f"    if kind == {code}:  # {kernel.name}",
                  f"        return _plant_law_{code}(pv, x, v, z, f, h, zs, work)"]
    lines += ["    return x, v, z", "", "def estimator_start(kind, ep, es, x_meas, v0):"]
    for code, kernel in enumerate(kinds.ESTIMATOR_KERNELS):
        lines += [f"    if kind == {code}:  # {kernel.name}",
                  f"        return _estimator_start_{code}(ep, es, x_meas, v0)"]
    lines += ["    return v0", "", "def estimator_update(kind, ep, es, k, x_meas, u_prev):"]
    for code, kernel in enumerate(kinds.ESTIMATOR_KERNELS):
        lines += [f"    if kind == {code}:  # {kernel.name}",
                  f"        return _estimator_update_{code}(ep, es, k, x_meas, u_prev)"]
    lines += ["    return math.nan", ""]
    return "\n".join(lines)


def _laws():
    """The law functions the generated source calls, by the names it calls them."""
    laws = {f"_controller_law_{i}": k.law for i, k in enumerate(kinds.CONTROLLER_KERNELS)
            if not k.plays}
    laws.update({f"_plant_law_{i}": k.substep for i, k in enumerate(kinds.PLANT_KERNELS)})
    for i, k in enumerate(kinds.ESTIMATOR_KERNELS):
        laws[f"_estimator_start_{i}"] = k.start
        laws[f"_estimator_update_{i}"] = k.update
    return laws


if TYPE_CHECKING:  # what the generated source defines (see dispatch_source), for mypy
    PLAYED_KIND: int

    def controller_update(kind: int, cp: np.ndarray, cs: np.ndarray, t: float, x_meas: float,
                          v_est: float, xd: float, vd: float, ad: float) -> tuple[float, float]:
        ...

    def plant_substep(kind: int, pv: np.ndarray, x: float, v: float, z: float, f: float,
                      h: float, zs: np.ndarray, work: np.ndarray) -> tuple[float, float, float]:
        ...

    def estimator_start(kind: int, ep: np.ndarray, es: np.ndarray, x_meas: float,
                        v0: float) -> float:
        ...

    def estimator_update(kind: int, ep: np.ndarray, es: np.ndarray, k: int, x_meas: float,
                         u_prev: float) -> float:
        ...


_GENERATED = "<frictionlib.simulation.kernel: generated dispatchers>"
_SOURCE = dispatch_source()
globals().update(_laws())
linecache.cache[_GENERATED] = (len(_SOURCE), None, _SOURCE.splitlines(True), _GENERATED)
exec(compile(_SOURCE, _GENERATED, "exec"), globals())  # noqa: S102 - our own generated source
_GENERATED_FUNCTIONS = (controller_update, plant_substep, estimator_start,  # noqa: F821
                        estimator_update)  # noqa: F821


# -- the fingerprint and the cache folder ---------------------------------------------------------

def fingerprint() -> str:
    """16 hex digits naming everything the kernel is compiled from (see the module text).

    Examples
    --------
    >>> len(fingerprint()), fingerprint() == fingerprint()
    (16, True)
    """
    files = {__file__, kernelspec.__file__, kinds.__file__}
    files |= {fn.__code__.co_filename for fn in (*kernelspec.SHARED, *_laws().values())}
    files = {f for f in files if os.path.isfile(f)}  # not a function typed at a prompt
    digest = hashlib.sha256()
    for path in sorted(files):
        digest.update(path.encode() + b"\0" + pathlib.Path(path).read_bytes())
    digest.update(_SOURCE.encode())
    digest.update(f"{getattr(numba, '__version__', '-')} {sys.version}".encode())
    return digest.hexdigest()[:16]


def _writable(folder):
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
        return True
    except OSError:
        return False


def cache_folder() -> pathlib.Path | None:
    """The folder the compiled kernel is cached in, or None if none is writable.

    In order: ``$NUMBA_CACHE_DIR/frictionlib/<fingerprint>``, the package's own
    ``__pycache__/kernels/<fingerprint>`` (its older fingerprints removed), and
    ``$XDG_CACHE_HOME/frictionlib/kernels/<fingerprint>`` (default ``~/.cache``).
    """
    fp = fingerprint()
    in_tree = pathlib.Path(__file__).resolve().parent.parent / "__pycache__" / "kernels"
    user = pathlib.Path(os.environ.get("XDG_CACHE_HOME") or pathlib.Path.home() / ".cache")
    bases = [in_tree, user / "frictionlib" / "kernels"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        bases.insert(0, pathlib.Path(os.environ["NUMBA_CACHE_DIR"]) / "frictionlib")
    for base in bases:
        if _writable(base / fp):
            if base == in_tree:
                for old in base.iterdir():  # a checkout's own stale kernels
                    if old.name != fp and old.is_dir():
                        shutil.rmtree(old, ignore_errors=True)
            return base / fp
    return None


@contextlib.contextmanager
def _numba_cache_dir(folder):
    """numba's cache folder set to ``folder`` while the kernel's entry points are decorated.

    numba reads it when ``cache=True`` is applied (its NUMBA_CACHE_DIR setting).
    """
    old = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(folder)
    try:
        yield
    finally:
        numba.config.CACHE_DIR = old


def _inline(fn):
    """A helper of the kernel, compiled into whatever kernel calls it."""
    return fn if register_jitable is None else register_jitable(error_model="numpy")(fn)


if numba is not None:
    for _fn in (*kernelspec.SHARED, *_laws().values(), *_GENERATED_FUNCTIONS):
        _inline(_fn)
    _CACHE = cache_folder()
    if _CACHE is None:
        CACHE_PROBLEMS.append("none of the package's __pycache__ and $XDG_CACHE_HOME "
                              "(~/.cache) could be written")


def _entry_point(parallel=False):
    """numba's ``njit`` for the kernel's entry points, cached in :func:`cache_folder`."""
    def decorate(fn):
        if njit is None:
            return fn
        if _CACHE is None:
            return njit(cache=False, parallel=parallel, error_model="numpy")(fn)
        with _numba_cache_dir(_CACHE):
            return njit(cache=True, parallel=parallel, error_model="numpy")(fn)
    return decorate


# -- sensing in the loop --------------------------------------------------------------------------

@_inline
def _measure(sv, x):
    """Encoder: floor(x/res + phase)·res, or x itself."""
    if sv[0] == 0.0:
        return x
    return encoder_position(x, sv[1], sv[2], sv[3])


@_inline
def _dac(sv, u):
    """The DAC (compare before floor), or plain saturation without one."""
    if sv[4] == 0.0:
        return clip_voltage(u, sv[9])
    return dac_output(u, sv[5], sv[6], sv[7], sv[8])


# -- the loop -------------------------------------------------------------------------------------

@_inline
def _actuate(av, db, head, u):
    """The rig's force [N] for the DAC's output u [V] pushed into the delay line ``db``;
    returns the forces of the two parts of the period (``sensing.Actuator.pieces``)."""
    f = av[0] * coil_voltage(u, av[2], av[3]) if av[1] != 0.0 else av[0] * u
    return delay_push(db, head, int(av[4]), f)


@_inline
def _advance(pkind, pv, x, v, z, f, n, h, zs, work):
    """n sub-steps of length h [s] of the plant under the force f [N]."""
    for _ in range(n):
        x, v, z = plant_substep(pkind, pv, x, v, z, f, h, zs, work)  # noqa: F821
    return x, v, z


@_entry_point()
def run_chunk(k0: int, k1: int, times: np.ndarray, xd: np.ndarray, vd: np.ndarray, ad: np.ndarray,
              lv: np.ndarray, av: np.ndarray, db: np.ndarray, co: np.ndarray, pkind: int,
              pv: np.ndarray, zs: np.ndarray, work: np.ndarray, sv: np.ndarray, ekind: int,
              ep: np.ndarray, es: np.ndarray, kind: int, cp: np.ndarray, cs: np.ndarray,
              st: np.ndarray, record_every: int, rec_offset: int, rec: np.ndarray, err: np.ndarray,
              played: np.ndarray) -> int:
    """Advance one scenario over control samples k0 ≤ k < k1 (of len(times)).

    ``lv`` the loop vector (see ``_LV_LEN``), ``av`` and ``db`` the rig's actuator and its
    delay line, ``co`` the encoder's count errors at each of ``times`` (empty without),
    ``pv`` and ``zs`` the plant's constants and further states (kind ``pkind``), ``work``
    its scratch, ``sv`` the sensing vector, ``ep``/``es`` the estimator's constants and
    state (kind ``ekind``), ``cp``/``cs`` the controller's (kind ``kind``), ``played`` the
    voltage of an open-loop scenario at each of ``times`` (empty for the others). ``st`` =
    (x, v, z, x_meas, v_est, u over the last period, delay-line writes) is read and written.
    Samples with k % record_every == 0 go to column k // record_every − rec_offset of
    ``rec`` (rows REC_ROWS, then the plant's further states). Returns OK, DIVERGED (``err``
    = t, x, v, z of the new state) or BAD_VOLTAGE (``err`` = t, x, v, z, u_cmd); ``err[5]``
    is then the number of samples recorded in full before the failure (k of this call's
    ``times``) and ``st`` holds the state of the failing sample.
    """
    n = len(times)
    x, v, z = st[0], st[1], st[2]
    x_meas, v_est, u_prev, head = st[3], st[4], st[5], int(st[6])
    K, n1, h1, n2, h2 = lv[0], int(lv[1]), lv[2], int(lv[3]), lv[4]
    has_force, force, z_bound, enc = lv[5] != 0.0, lv[6], lv[7], int(lv[8])
    actuated = lv[9] != 0.0
    exact_velocity = sv[10] != 0.0
    faults = len(co) > 0  # the encoder's count errors of every sample, or none
    n_rows = len(REC_ROWS)
    n_zs = len(zs)
    for k in range(k0, k1):
        t = times[k]
        x_meas = _measure(sv, x if enc < 0 else zs[enc])
        if faults:
            x_meas += sv[1] * co[k]
        if exact_velocity:
            v_est = v
        elif k == 0:
            v_est = estimator_start(ekind, ep, es, x_meas, 0.0)  # noqa: F821
        else:
            v_est = estimator_update(ekind, ep, es, k, x_meas, u_prev)  # noqa: F821
        if kind == PLAYED_KIND:  # noqa: F821
            u_cmd, z_hat = played[k], np.nan
        else:
            u_cmd, z_hat = controller_update(kind, cp, cs, t, x_meas, v_est,  # noqa: F821
                                             xd[k], vd[k], ad[k])
        if not (-1e300 < u_cmd < 1e300):
            err[0], err[1], err[2], err[3], err[4], err[5] = t, x, v, z, u_cmd, k
            st[0], st[1], st[2], st[3], st[4], st[5] = x, v, z, x_meas, v_est, u_prev
            st[6] = head
            return BAD_VOLTAGE
        u = _dac(sv, u_cmd)
        if k % record_every == 0:
            j = k // record_every - rec_offset
            rec[0, j] = x
            rec[1, j] = v
            rec[2, j] = z
            rec[3, j] = u
            rec[4, j] = u_cmd
            rec[5, j] = x_meas
            rec[6, j] = v_est
            rec[7, j] = z_hat
            for i in range(n_zs):
                rec[n_rows + i, j] = zs[i]
        u_prev = u
        if k + 1 < n:
            if not actuated:
                f = K * u + force if has_force else K * u
                x, v, z = _advance(pkind, pv, x, v, z, f, n2, h2, zs, work)
            else:
                f_old, f_new = _actuate(av, db, head, u)
                head += 1
                ext = force if has_force else 0.0
                x, v, z = _advance(pkind, pv, x, v, z, f_old + ext, n1, h1, zs, work)
                x, v, z = _advance(pkind, pv, x, v, z, f_new + ext, n2, h2, zs, work)
            if not (-POSITION_BOUND < x < POSITION_BOUND
                    and -VELOCITY_BOUND < v < VELOCITY_BOUND and -z_bound < z < z_bound):
                err[0], err[1], err[2], err[3], err[5] = times[k + 1], x, v, z, k + 1
                st[0], st[1], st[2], st[3], st[4], st[5] = x, v, z, x_meas, v_est, u_prev
                st[6] = head
                return DIVERGED
    st[0], st[1], st[2], st[3], st[4], st[5] = x, v, z, x_meas, v_est, u_prev
    st[6] = head
    return OK


@_entry_point(parallel=True)
def run_batch_chunk(k0: int, k1: int, times: np.ndarray, xd: np.ndarray, vd: np.ndarray,
                    ad: np.ndarray, lv: np.ndarray, av: np.ndarray, db: np.ndarray, co: np.ndarray,
                    pkind: np.ndarray, pv: np.ndarray, zs: np.ndarray, work: np.ndarray,
                    sv: np.ndarray, ekind: np.ndarray, ep: np.ndarray, es: np.ndarray,
                    kind: np.ndarray, cp: np.ndarray, cs: np.ndarray, st: np.ndarray,
                    record_every: int, rec_offset: int, rec: np.ndarray, err: np.ndarray,
                    status: np.ndarray, played: np.ndarray, n_zs: np.ndarray, n_db: np.ndarray,
                    n_co: np.ndarray) -> None:
    """:func:`run_chunk` for every scenario i whose ``status[i]`` is OK, in parallel.

    The per-scenario arrays are rows of padded 2-D arrays; ``n_zs[i]``, ``n_db[i]`` and
    ``n_co[i]`` say how many of row i of ``zs``, ``db`` and ``co`` are the plant's further
    states, the delay line and the count errors.
    """
    for i in prange(len(kind)):
        if status[i] == OK:
            status[i] = run_chunk(k0, k1, times, xd, vd, ad, lv[i], av[i], db[i, :n_db[i]],
                                  co[i, :n_co[i]], pkind[i], pv[i], zs[i, :n_zs[i]], work[i],
                                  sv[i],
                                  ekind[i], ep[i], es[i], kind[i], cp[i], cs[i], st[i],
                                  record_every, rec_offset, rec[i], err[i], played[i])


# -- Python side: pack the pieces into float vectors ----------------------------------------------

def controller_spec(
    controller: KernelController,
) -> tuple[int, np.ndarray, tuple[str, ...], np.ndarray]:
    """(kind code, parameter vector, state attribute names, initial state) after ``reset``.

    The parameters and state are read from the controller by the names its class's
    ``kernel`` declares (a vector parameter flattened; its length checked).
    """
    kernel = type(controller).kernel
    params = []
    for name in kernel.params:
        value = getattr(controller, name)
        size = kernel.size(name)
        if size == 1:
            params.append(float(value))
            continue
        values = [float(v) for v in value]
        if len(values) != size:
            raise ValueError(f"{type(controller).__name__}.{name}: {len(values)} values, its "
                             f"kernel declares {size}")
        params += values
    cs = np.zeros(MAX_CTRL_STATE)
    for i, name in enumerate(kernel.state):
        cs[i] = float(getattr(controller, name))
    return (CONTROLLER_CODES[kernel.name], np.asarray(params, dtype=np.float64), kernel.state,
            cs)


def sensing_vector(sensing: Sensing, cart: Cart) -> npt.NDArray[np.float64]:
    """Constants of the encoder and the DAC (see ``_SV_LEN``)."""
    res = sensing.resolution
    vec = [0.0, 0.0, 0.0, 0.0] if res is None else [1.0, res, 1.0 / res, sensing.encoder_phase]
    if sensing.dac_bits is None:
        vec += [0.0, 0.0, 0.0, 0.0, 0.0]
    else:
        bits = sensing.dac_bits
        step = 2.0 * cart.u_max / 2 ** bits
        vec += [1.0, step, 1.0 / step, float(-(2 ** (bits - 1))), float(2 ** (bits - 1) - 1)]
    vec += [cart.u_max, float(sensing.exact_velocity)]
    return np.array(vec, dtype=np.float64)


def unsupported_reason(controller: object) -> str | None:
    """Why ``controller`` cannot run in the kernel, or None if it can.

    The rule is :func:`frictionlib.simulation.kinds.kernel_blockers`'s: the class is listed
    there (and declares its kernel) and the instance replaces none of ``reset``, ``update``,
    ``kernel``.
    """
    from ..params import LuGre
    reasons = kinds.kernel_blockers(controller, Cart(), LuGre())
    return "; ".join(reasons) if reasons else None


class Scenario:
    """One run prepared for the kernel (all pieces packed into arrays)."""

    __slots__ = ("kind", "cp", "cs", "state_names", "controller", "pkind", "pv", "zs", "lv",
                 "sv", "ekind", "ep", "es", "st", "av", "db", "faults", "plant")

    def __init__(self, controller: KernelController, plant: AnyPlant, cart: Cart, sensing: Sensing,
                 dt: float, initial_state: tuple[float, float, float | np.ndarray], z_bound: float,
                 external_force: ConstantForce | None = None, rig: Rig | None = None) -> None:
        self.controller, self.plant = controller, plant
        self.kind, self.cp, self.state_names, self.cs = controller_spec(controller)
        self.pkind = kinds.plant_code(plant.kernel)
        self.pv = np.asarray(plant.kernel_vector(), dtype=np.float64)
        actuator = Actuator(rig, cart, dt)
        pieces = [(plant.substeps_for(span), span) for span in actuator.spans]
        (n1, span1), (n2, span2) = [(0, 0.0)] * (2 - len(pieces)) + pieces
        force = 0.0 if external_force is None else float(external_force.force)
        self.lv = np.array([cart.K, float(n1), span1 / n1 if n1 else 0.0, float(n2), span2 / n2,
                            float(external_force is not None), force, z_bound,
                            float(getattr(plant, "encoder_index", -1)),
                            float(not actuator.is_ideal)])
        self.av = np.asarray(actuator.kernel_vector(), dtype=np.float64)
        self.db = np.asarray(actuator.buf, dtype=np.float64)
        self.faults = None if rig is None else rig.encoder_faults
        self.sv = sensing_vector(sensing, cart)
        estimator = make_velocity_estimator(sensing, dt)
        self.ekind = kinds.estimator_code(estimator.kernel)
        self.ep = np.asarray(estimator.kernel_vector(), dtype=np.float64)
        self.es = np.asarray(estimator.kernel_state(), dtype=np.float64)
        x0, v0, z0 = initial_state
        z0, zs = _kernel_states(plant, x0, v0, z0)
        self.zs = np.array(zs, dtype=np.float64)
        self.st = np.array([x0, v0, z0, 0.0, 0.0, 0.0, 0.0])

    def played(self, times: np.ndarray) -> np.ndarray:
        """The open-loop voltage [V] at each of ``times`` (empty for a controller)."""
        if self.kind != PLAYED_KIND:  # noqa: F821 (generated)
            return np.empty(0)
        return self.controller.played(times)  # type: ignore[attr-defined]  # the OpenLoop kind

    def count_offsets(self, n: int) -> np.ndarray:
        """The encoder's count errors at each of n samples (empty without faults)."""
        return np.empty(0) if self.faults is None else self.faults.count_offsets(n)

    @property
    def n_zs(self) -> int:
        """Number of the plant's further states (GMS blocks, a motor's states; 0 for LuGre)."""
        return len(self.zs)

    @property
    def n_db(self) -> int:
        """Length of the rig's delay line."""
        return len(self.db)

    def plant_states(self) -> np.ndarray:
        """The plant's further states where its run stopped (the GMS block deflections [m])."""
        return np.array(self.zs)

    def write_back(self, cs: np.ndarray) -> None:
        """Leave the controller's state attributes as the Python loop would."""
        for i, name in enumerate(self.state_names):
            setattr(self.controller, name, float(cs[i]))


def _kernel_states(plant, x0, v0, z0):
    """(z, further states) at the start: GMS its blocks (z their largest), a compliant plant
    its motor (x_m, v_m, z_m), others none."""
    own = getattr(plant, "kernel_states", None)
    if own is not None:
        return own(x0, v0, z0)
    if getattr(plant, "n_blocks", 0):  # GMS: z0 (a float or the N deflections) as the Python
        blocks = initial_deflection(plant.friction, z0).tolist()  # loop takes it
        return float(np.abs(blocks).max()), blocks
    return z0, []


def _padded(vectors, at_least=0):
    """Vectors of different lengths as the rows of one array, zero-padded on the right."""
    width = max([len(v) for v in vectors] + [at_least])
    out = np.zeros((len(vectors), width))
    for i, v in enumerate(vectors):
        out[i, :len(v)] = v
    return out


_told_cache: list[bool] = []
#: Wall time per chunk [s] between which Python runs (and a KeyboardInterrupt lands).
CHUNK_SECONDS = 0.25
_FIRST_CHUNK = 4096


class _Arrays:
    """The scenarios' pieces as the kernel's arrays (rows of padded 2-D arrays)."""

    def __init__(self, scenarios, times):
        def stacked(name, at_least=1):
            return _padded([getattr(s, name) for s in scenarios], at_least)

        self.kind, self.pkind, self.ekind, self.n_zs, self.n_db = (
            np.array([getattr(s, a) for s in scenarios], dtype=np.int64)
            for a in ("kind", "pkind", "ekind", "n_zs", "n_db"))
        self.cp, self.pv, self.ep, self.es, self.zs, self.db, self.av = (
            stacked(a) for a in ("cp", "pv", "ep", "es", "zs", "db", "av"))
        self.work = np.zeros((len(scenarios), EVENT_STACK + 2 * int(self.n_zs.max())))
        self.played = _padded([s.played(times) for s in scenarios])
        co = [s.count_offsets(len(times)) for s in scenarios]
        self.co, self.n_co = _padded(co), np.array([len(c) for c in co], dtype=np.int64)
        self.lv, self.sv, self.cs, self.st = (np.stack([getattr(s, a) for s in scenarios])
                                              for a in ("lv", "sv", "cs", "st"))

    def run(self, k0, k1, times, refs, record_every, rec_offset, rec, err, status):
        if len(self.kind) == 1:
            status[0] = run_chunk(k0, k1, times, *refs, self.lv[0], self.av[0],
                                  self.db[0, :self.n_db[0]], self.co[0, :self.n_co[0]],
                                  self.pkind[0], self.pv[0], self.zs[0, :self.n_zs[0]],
                                  self.work[0], self.sv[0], self.ekind[0], self.ep[0],
                                  self.es[0], self.kind[0], self.cp[0], self.cs[0], self.st[0],
                                  record_every, rec_offset, rec[0], err[0], self.played[0])
        else:
            run_batch_chunk(k0, k1, times, *refs, self.lv, self.av, self.db, self.co,
                            self.pkind, self.pv, self.zs, self.work, self.sv, self.ekind,
                            self.ep, self.es, self.kind, self.cp, self.cs, self.st,
                            record_every, rec_offset, rec, err, status, self.played,
                            self.n_zs, self.n_db, self.n_co)

    def write_back(self, scenarios):
        for i, s in enumerate(scenarios):
            s.st, s.cs = self.st[i].copy(), self.cs[i].copy()
            s.zs = self.zs[i, :s.n_zs].copy()
            s.es = self.es[i, :len(s.es)].copy()
            s.db = self.db[i, :s.n_db].copy()
            s.write_back(self.cs[i])


def _warn_once_about_the_cache():
    if CACHE_PROBLEMS and not _told_cache:
        _told_cache.append(True)
        warnings.warn("numba found no writable folder for its cache, so the compiled engine "
                      "is compiled again in every process (seconds); set NUMBA_CACHE_DIR to "
                      f"a writable folder ({CACHE_PROBLEMS[0]})", EngineWarning, stacklevel=6)


def run_scenarios(scenarios: Sequence[Scenario], times: np.ndarray,
                  ref_arrays: Sequence[np.ndarray], record_every: int = 1,
                  progress: Callable[[int, int, str], object] | None = None, *, start: int = 0,
                  stop: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run prepared scenarios through the kernel in chunks of about :data:`CHUNK_SECONDS`.

    Returns ``(records, status, errors)``: records of shape
    (n_scenarios, len(REC_ROWS) + most further states, n_rec), status codes, error vectors.
    One scenario runs the serial kernel; several run the parallel one.

    ``start``/``stop`` run only the samples start ≤ k < stop of ``times`` (records of those
    samples; ``stop`` default all), and each scenario's states are left where they got, so
    that a further call resumes it (a streamed run, on arrays of the next samples). A
    KeyboardInterrupt between chunks is re-raised carrying ``engine_partial`` = (records,
    status, errors, k), the records complete for samples before k.
    """
    _warn_once_about_the_cache()
    n = len(times)
    stop = n if stop is None else stop
    rec_first = -(-start // record_every)
    n_rec = -(-stop // record_every) - rec_first
    n_sc = len(scenarios)
    refs = tuple(np.ascontiguousarray(a, dtype=np.float64) for a in ref_arrays)
    times = np.ascontiguousarray(times, dtype=np.float64)
    arrays = _Arrays(scenarios, times)
    # Every column of a completed run is written by the kernel; a failed run's record is
    # discarded, so no fill is needed (a fill is a full pass over pages not yet touched).
    rec = np.empty((n_sc, len(REC_ROWS) + int(arrays.n_zs.max()), n_rec))
    err = np.zeros((n_sc, ERR_LEN))
    status = np.zeros(n_sc, dtype=np.int64)
    # The first chunk: at most _FIRST_CHUNK samples and about 2·10⁵ scenario-samples (a few
    # hundredths of a second), so that even a large batch returns to Python quickly.
    first = int(min(_FIRST_CHUNK, max(64, 200_000 // n_sc)))
    k0, chunk = start, first
    try:
        while k0 < stop:
            k1 = min(stop, k0 + chunk)
            began = time.perf_counter()
            arrays.run(k0, k1, times, refs, record_every, rec_first, rec, err, status)
            elapsed = time.perf_counter() - began
            k0 = k1
            if progress is not None:
                progress(k0, stop, "samples")
            if (status != OK).all():
                break
            # Grow (or shrink) the chunk towards CHUNK_SECONDS of wall time; the first call may
            # include loading the compiled code, so never shrink below the first size.
            if elapsed > 0:
                chunk = int(min(max(chunk * CHUNK_SECONDS / elapsed, first), 64 * chunk))
            else:
                chunk *= 64
    except KeyboardInterrupt as interrupt:  # Ctrl-C lands between chunks: say how far we got
        interrupt.engine_partial = (rec, status, err, k0)  # type: ignore[attr-defined]
        raise
    arrays.write_back(scenarios)
    return rec, status, err


def compiled_signatures() -> dict[str, int]:
    """Number of compiled signatures of each kernel entry point (0 before first use)."""
    if numba is None:
        return {}
    return {"run_chunk": len(run_chunk.signatures),
            "run_batch_chunk": len(run_batch_chunk.signatures)}


# -- from the kernel's arrays to records and errors ------------------------------------------------

def kernel_record(scenario, rec):
    """The record dict of one scenario from its rows of the kernel's record (views)."""
    r = dict(zip(REC_ROWS, rec))
    rows = len(REC_ROWS)
    if getattr(scenario.plant, "extra_columns", None):  # the Python loop's z: (z, *states)
        r["z"] = np.ascontiguousarray(np.vstack([rec[2:3], rec[rows:rows + scenario.n_zs]]).T)
    elif scenario.n_zs:  # GMS: one row per block after REC_ROWS, as (samples, N)
        r["z"] = np.ascontiguousarray(rec[rows:rows + scenario.n_zs].T)
    if not hasattr(scenario.controller, "z_hat"):
        r["z_hat"] = None
    return r


def kernel_records(scenarios: Sequence[Scenario], rec: np.ndarray, status: np.ndarray,
                   err: np.ndarray) -> list[dict[str, np.ndarray | None] | SimulationError]:
    """One record dict (views of ``rec``) or SimulationError per scenario of the kernel."""
    out = []
    z: float | np.ndarray  # a GMS or compliant plant's state holds its further states
    for i, s in enumerate(scenarios):
        if status[i] == DIVERGED:
            t, x, v, z = (float(e) for e in err[i, :4])
            out.append(_divergence(t, x, v, z))
        elif status[i] == BAD_VOLTAGE:
            t, x, v, z, u_cmd = (float(e) for e in err[i, :5])
            if getattr(s.plant, "extra_columns", None):  # as the Python loop's state holds it
                z = np.array([z, *s.plant_states()])
            elif s.n_zs:
                z = s.plant_states()  # GMS: the loop's state holds the N deflections
            out.append(_bad_voltage(t, u_cmd, x, v, z, controller=s.controller))
        else:
            out.append(kernel_record(s, rec[i]))
    return out


def compiled_runs(
    scenarios: Sequence[Scenario],
    times: np.ndarray,
    ref_arrays: Sequence[np.ndarray],
    record_every: int,
    progress: Callable[[int, int, str], object] | None = None,
) -> list[dict[str, np.ndarray | None] | SimulationError]:
    """Run :class:`Scenario` objects: one record dict (or SimulationError) per scenario.

    Ctrl-C (delivered between the kernel's chunks): the KeyboardInterrupt carries
    ``partial_records`` (the samples before it, per scenario) and ``samples_done``.
    """
    try:
        rec, status, err = run_scenarios(scenarios, times, ref_arrays, record_every, progress)
    except KeyboardInterrupt as interrupt:
        partial = getattr(interrupt, "engine_partial", None)
        if partial is not None:
            rec, status, err, done = partial
            interrupt.partial_records = kernel_records(  # type: ignore[attr-defined]
                scenarios, rec[:, :, :-(-done // record_every)], status, err)
            interrupt.samples_done = done  # type: ignore[attr-defined]
        raise
    return kernel_records(scenarios, rec, status, err)


def compiled_segments(scenario: Scenario, sample: _Sampler, n: int, record_every: int,
                      emit: _Emitter, length: int) -> None:
    """The kernel over samples 0 ≤ k < n segment by segment (a streamed run); see
    :func:`frictionlib.simulation.loop.python_segments` for ``sample``, ``emit`` and Ctrl-C."""
    align = math.lcm(record_every, int(scenario.ep[0]))  # ep[0]: the estimator's period N
    done = 0  # samples whose record was emitted
    try:
        for begin, k0, k1, end in segments(n, length, align):
            times, refs = sample(begin, end)
            start, stop = k0 - begin, k1 - begin
            first = -(-start // record_every) * record_every
            try:
                rec, status, err = run_scenarios([scenario], times, refs, record_every,
                                                 start=start, stop=stop)
            except KeyboardInterrupt as interrupt:
                partial = getattr(interrupt, "engine_partial", None)
                if partial is not None and partial[1][0] == OK:
                    k = partial[3]
                    rows = max(0, -(-k // record_every) - first // record_every)
                    r = kernel_records([scenario], partial[0][:, :, :rows], partial[1],
                                       partial[2])[0]
                    emit(r, times[first:k:record_every],  # type: ignore[arg-type]  # status OK
                         tuple(a[first:k:record_every] for a in refs))
                    done = begin + k
                raise
            r = kernel_records([scenario], rec, status, err)[0]
            if isinstance(r, SimulationError):
                # the samples recorded before the failure are emitted (a stream keeps them)
                k = int(err[0, 5])
                rows = max(0, -(-k // record_every) - first // record_every)
                emit(kernel_record(scenario, rec[0, :, :rows]),
                     times[first:k:record_every], tuple(a[first:k:record_every] for a in refs))
                raise r
            emit(r, times[first:stop:record_every],
                 tuple(a[first:stop:record_every] for a in refs))
            done = k1
    except KeyboardInterrupt as interrupt:
        interrupt.samples_done = done  # type: ignore[attr-defined]  # read by run.py
        raise
