"""What :func:`frictionlib.simulate` and :func:`frictionlib.simulate_batch` do before a run.

Argument checks (each refusal says what was wrong and what is allowed), the reference sampled
once into arrays, the engine chosen for each scenario, the controller bound to the model and
reset, and the plant built: one preparation shared by the single run and the batch.
"""

from __future__ import annotations

import numbers
import os
import pathlib
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from .. import friction as fr
from ..friction import FrictionModel
from ..params import FRICTION_MODELS, Cart, LuGre, Rig, Sensing, validate_number
from ..plant_models import make_plant
from ..references import Hold
from .contract import (
    ENGINES,
    INSTALL_HINT,
    POSITION_BOUND,
    VELOCITY_BOUND,
    EngineWarning,
    SimulationInterrupted,
    _controller_name,
    _interrupted,
    check_run_args,
)
from .kinds import kernel_blockers
from .memory import check_record_size

__all__ = ["Prepared", "Case", "prepare", "choose_engines", "kernel_module"]

def _check_models(friction, cart, plant_friction, owner):
    # any model as the plant (ElastoPlastic, GMS: frictionlib.plant_models); a controller that
    # binds the model needs a LuGre one and says so itself
    for name, value, kinds in (("friction", friction, FRICTION_MODELS),
                               ("plant_friction", plant_friction, FRICTION_MODELS),
                               ("cart", cart, (Cart,))):
        if not isinstance(value, kinds):
            raise ValueError(f"{owner}: {name} = {value!r} is not a "
                             f"{' or '.join(k.__name__ for k in kinds)}")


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


def _z_bound(z0, plant_friction):
    return max(abs(z0), plant_friction.z_max) * 10.0 + 1e-3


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



def _check_stream_folder(stream_to):
    """The folder of ``stream_to`` (None without): new or empty; Parquet and CSV names explained."""
    if stream_to is None:
        return None
    if not isinstance(stream_to, (str, os.PathLike)):
        raise ValueError(f"simulate: stream_to = {stream_to!r}: expected the path of a new folder")
    folder = pathlib.Path(stream_to)
    if folder.suffix.lower() in (".parquet", ".csv", ".npy", ".h5", ".feather"):
        raise ValueError(f"simulate: stream_to = {str(folder)!r}: give a folder; the record is "
                         "written there as chunks of .npy (exact floats at disk speed; Parquet "
                         "would need pyarrow, CSV is a hundred times slower to write). Read "
                         "it back with frictionlib.load_record(folder).")
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise ValueError(f"simulate: stream_to = {str(folder)!r} exists and is not an empty "
                         "folder: choose a new folder (a record is never written over)")
    return folder


# -- which engine -------------------------------------------------------------------------------

_told_no_numba: list[bool] = []


def kernel_module() -> ModuleType | None:
    """:mod:`frictionlib.simulation.kernel` if numba imports, else None (imported on first use)."""
    from . import kernel
    return kernel if kernel.available() else None


def _no_numba(owner, engine, stacklevel=3):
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


def _refuse_compiled(owner, reasons):
    raise ValueError(
        f"{owner}(engine='compiled'): the compiled kernel cannot run "
        f"{'; '.join(reasons)}: it contains only the built-in pieces. Use "
        "engine='python' (the readable loop runs any controller, external force and "
        "plant) or engine='auto' (the default, which picks the Python loop here)")


def choose_engines(engine: str, blockers: Sequence[list[str]], owner: str,
                   stacklevel: int = 5) -> list[str]:
    """'python' or 'compiled' for each scenario, from the reasons the kernel cannot run each.

    ``engine="compiled"`` with a scenario the kernel cannot run raises a ValueError naming
    it (and the scenario, in a batch); without numba it raises an ImportError, and
    ``"auto"`` warns once and runs the Python loop.
    """
    if engine == "python":
        return ["python"] * len(blockers)
    if engine == "compiled" and any(blockers):
        i = next(i for i, b in enumerate(blockers) if b)
        _refuse_compiled(owner, blockers[i] if owner == "simulate" else
                         [f"scenario {i}: {'; '.join(blockers[i])}"])
    if all(blockers):
        return ["python"] * len(blockers)
    if kernel_module() is None:
        _no_numba(owner, engine, stacklevel=stacklevel)  # the caller of simulate()
        return ["python"] * len(blockers)
    return ["python" if b else "compiled" for b in blockers]


# -- the shared preparation ---------------------------------------------------------------------

@dataclass
class Case:
    """One scenario of a run, checked and built: what the loop or the kernel needs."""

    controller: object
    sensing: Sensing
    friction: FrictionModel
    plant_friction: FrictionModel
    plant: object
    z_bound: float
    engine: str
    rig: Rig | None = None
    plant_cart: Cart | None = None


@dataclass
class Prepared:
    """A run (one scenario, or a batch) after every check, before the first sample.

    ``times`` and ``ref_arrays`` (the sample times [s] and x_d, ẋ_d, ẍ_d) are None for a
    streamed run, which samples the reference chunk by chunk.
    """

    owner: str
    reference: object
    duration: float
    sample_rate: float
    n: int
    cart: Cart
    state: tuple[float, float, float]
    record_every: int
    max_substep: float
    cases: list[Case]
    times: np.ndarray | None = None
    ref_arrays: tuple[np.ndarray, ...] | None = None

    @property
    def dt(self) -> float:
        """The control period [s]."""
        return 1.0 / self.sample_rate

    def settings(self, i: int, batch_index: int | None = None) -> dict[str, Any]:
        """The settings dict of scenario ``i``'s result (what produced it)."""
        case = self.cases[i]
        out = dict(controller=case.controller, reference=self.reference,
                   duration=self.duration, sample_rate=self.sample_rate, sensing=case.sensing,
                   friction=case.friction, cart=self.cart, plant_friction=case.plant_friction,
                   max_substep=self.max_substep, initial_state=self.state)
        if case.rig is not None:
            out["rig"] = case.rig
        if case.plant_cart is not self.cart:
            out["plant_cart"] = case.plant_cart
        if batch_index is not None:
            out["batch_index"] = batch_index
        out.update(record_every=self.record_every, engine=case.engine)
        return out

    def initial_state(self, i: int) -> tuple[float, float, float | np.ndarray]:
        """(x0, v0, z0) as scenario ``i``'s plant takes it (GMS: one deflection per block)."""
        x0, v0, z0 = self.state
        own = getattr(self.cases[i].plant, "initial_state", None)
        if own is not None:  # a compliant plant: (z, x_m, v_m, z_m)
            return x0, v0, own(x0, v0, z0)
        return x0, v0, fr.initial_deflection(self.cases[i].plant_friction, z0)


def _as_list(value, n, name, owner):
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ValueError(f"{owner}: {len(value)} {name} for {n} controllers")
        return list(value)
    return [value] * n


def _check_controllers(controllers, owner):
    for c in controllers:
        for name in ("reset", "update"):
            if not callable(getattr(c, name, None)):
                raise ValueError(f"{owner}: controller {c!r} has no {name}() method")


def _check_sensings(sensings, owner):
    for s in sensings:
        if not isinstance(s, Sensing):
            what = f"sensing = {s!r}" if owner == "simulate" else f"sensing {s!r}"
            raise ValueError(f"{owner}: {what} is not a Sensing")


def _check_rigs(rigs, sensings, stream_to, owner):
    for rig, sensing in zip(rigs, sensings):
        if rig is None:
            continue
        if not isinstance(rig, Rig):
            raise ValueError(f"{owner}: rig = {rig!r} is not a Rig (frictionlib.params.Rig: "
                             "delay, transmission, ripple, amplifier, encoder faults)")
        if rig.encoder_faults is not None and sensing.resolution is None:
            raise ValueError(f"{owner}: the rig's encoder faults need an encoder: the sensing "
                             "measures the exact position (counts_per_rev=None)")
        if rig.encoder_faults is not None and stream_to is not None:
            raise ValueError(f"{owner}: a rig with encoder faults cannot stream_to a folder "
                             "(the count errors of the whole run are drawn before it): keep "
                             "the record in memory, with record_every = N if it is long")


def _plant_blockers(plant):
    if plant is not None and getattr(plant, "compiled", True) is False:
        return ["a ripple given as a Python function of position (profile)"]
    return []


def prepare(owner: str, controllers: Sequence[object], reference: object, duration: float,
            sample_rate: float, sensing: Sensing | Sequence[Sensing] | None,
            friction: FrictionModel | Sequence[FrictionModel] | None, cart: Cart | None,
            plant_friction: FrictionModel | Sequence[FrictionModel | None] | None, *,
            initial_state: Sequence[float], max_substep: float, record_every: int, engine: str,
            external_force: Callable[[float, float, float], float] | None = None,
            plant: object = None, stream_to: str | os.PathLike[str] | None = None,
            max_record_bytes: float | None = None, rig: Rig | Sequence[Rig | None] | None = None,
            plant_cart: Cart | Sequence[Cart | None] | None = None) -> Prepared:
    """Check every argument and build every scenario of a run, before the first sample.

    The one preparation of :func:`~frictionlib.simulation.run.simulate` (one controller,
    ``owner="simulate"``) and :func:`~frictionlib.simulation.run.simulate_batch`; the
    arguments are theirs (``sensing``, ``friction``, ``plant_friction`` one for all or one
    per controller). In order: the run's length, the engine's name, the models, the
    reference, the initial state, ``record_every``, the engine of each scenario, the memory
    guard; then the reference is sampled, each controller bound to its model
    (``bind_model``) and each plant built. The controllers are not reset here (the runs do
    it, so that an error in ``reset`` is reported where it happens).

    Returns
    -------
    Prepared
    """
    duration, sample_rate, n = check_run_args(duration, sample_rate, owner)
    if engine not in ENGINES:
        raise ValueError(f"{owner}: engine = {engine!r}: expected 'auto', 'python' or "
                         "'compiled'")
    n_sc = len(controllers)
    sensings = _as_list(Sensing.ideal() if sensing is None else sensing, n_sc, "sensings", owner)
    frictions = _as_list(LuGre() if friction is None else friction, n_sc, "friction models",
                         owner)
    plant_frictions = [f if p is None else p for f, p in zip(
        frictions, _as_list(plant_friction, n_sc, "plant friction models", owner))]
    cart = Cart() if cart is None else cart
    if owner != "simulate" and not isinstance(cart, Cart):
        raise ValueError(f"{owner}: cart = {cart!r} must be one Cart shared by all runs")
    _check_sensings(sensings, owner)
    plant_carts = [cart if c is None else c
                   for c in _as_list(plant_cart, n_sc, "plant carts", owner)]
    for f, p, c in zip(frictions, plant_frictions, plant_carts):
        _check_models(f, cart, p, owner)
        if not isinstance(c, Cart):
            raise ValueError(f"{owner}: plant_cart = {c!r} is not a Cart")
    reference = _check_reference(reference, owner)
    state = _check_initial_state(initial_state, plant_frictions, owner)
    record_every = _check_record_every(record_every, owner)
    folder = _check_stream_folder(stream_to)
    _check_controllers(controllers, owner)
    rigs = _as_list(rig, n_sc, "rigs", owner)
    _check_rigs(rigs, sensings, stream_to, owner)
    # the plants are built (and a rig's ripple or transmission checked) before any run starts
    plants = [make_plant(p, c, max_substep, r) if plant is None else plant
              for p, c, r in zip(plant_frictions, plant_carts, rigs)]
    blockers = [kernel_blockers(c, pc, p, external_force, plant) + _plant_blockers(built)
                for c, pc, p, built in zip(controllers, plant_carts, plant_frictions, plants)]
    engines = choose_engines(engine, blockers, owner)
    check_record_size(duration, sample_rate, record_every=record_every, scenarios=n_sc,
                      engine="compiled" if all(e == "compiled" for e in engines) else "python",
                      stream_to=folder, max_record_bytes=max_record_bytes, owner=owner,
                      z_size=max(getattr(p, "n_blocks", 1) for p in plant_frictions))
    prepared = Prepared(owner, reference, duration, sample_rate, n, cart, state, record_every,
                        max_substep, [])
    if folder is None:
        prepared.times, prepared.ref_arrays = _sampled_before_run(reference, n, sample_rate,
                                                                  owner, duration)
    for c, f in zip(controllers, frictions):
        if callable(getattr(c, "bind_model", None)):
            _call_controller(c, "bind_model", (f, cart), owner, state)
    for c, s, f, p, e, built, r, pc in zip(controllers, sensings, frictions, plant_frictions,
                                           engines, plants, rigs, plant_carts):
        prepared.cases.append(Case(c, s, f, p, built, _z_bound(state[2], p), e, r, pc))
    return prepared
