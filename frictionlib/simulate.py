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
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import friction as fr
from .params import FRICTION_MODELS, Cart, DirectionalLuGre, LuGre, Sensing, validate_number
from .plant import DEFAULT_MAX_SUBSTEP, Plant
from .plant_models import make_plant
from .references import Hold, RefSample
from .sensing import VelocityEstimator, dac, saturate

__all__ = ["SimulationError", "SimulationResult", "simulate", "simulate_batch", "OpenLoop",
           "simulate_open_loop", "simulate_imposed_velocity", "simulate_spring_pull",
           "COLUMNS", "ENGINES", "EngineWarning"]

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

    def __init__(self, message, t=None, state=None, u_cmd=None, scenario=None):
        super().__init__(message)
        self.t, self.state, self.u_cmd, self.scenario = t, state, u_cmd, scenario

    def __reduce__(self):
        return type(self), (str(self), self.t, self.state, self.u_cmd, self.scenario)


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
        return (f"SimulationResult({len(self.data)} samples, {s.get('duration')} s at "
                f"{s.get('sample_rate')} Hz, controller={s.get('controller')!r})")


def _check_run_args(duration, sample_rate):
    duration = validate_number("simulate", "duration", duration, low=0, low_open=True,
                               allowed="duration must be > 0 s")
    sample_rate = validate_number("simulate", "sample_rate", sample_rate, low=0, low_open=True,
                                  allowed="sample rate must be > 0 Hz")
    n = int(round(duration * sample_rate))
    if n < 1:
        raise ValueError(f"simulate: duration {duration} s at {sample_rate} Hz gives no sample")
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


def _bad_voltage(t, u_cmd, x, v, z, scenario=None):
    where = "" if scenario is None else f" in scenario {scenario}"
    return SimulationError(f"controller returned u = {u_cmd!r} V at t = {t:.6g} s{where} "
                           f"(x = {x!r} m, v = {v!r} m/s, z = {z!r} m)", t, (x, v, z), u_cmd,
                           scenario)


def _in_scenario(error, i):
    """The same error, named as scenario i of a batch."""
    x, v, z = error.state
    if error.u_cmd is not None:
        return _bad_voltage(error.t, error.u_cmd, x, v, z, i)
    return _divergence(error.t, x, v, z, i)


def _scalar_checker(z_bound):
    def check(t, x, v, z):
        if not (-POSITION_BOUND < x < POSITION_BOUND and -VELOCITY_BOUND < v < VELOCITY_BOUND
                and -z_bound < z < z_bound):
            raise _divergence(t, x, v, z)
    return check


def _check_voltage(t, u_cmd, x, v, z):
    if not (-1e300 < u_cmd < 1e300):
        raise _bad_voltage(t, u_cmd, x, v, z)


def _loop(plant, controller, refs, times, dt, cart, measure, dac, estimator, state,
          external_force, check, exact_velocity, record_every=1):
    """The sampled-data loop of one run (Python floats): the readable reference.

    Records every ``record_every``-th sample (all by default).
    ``frictionlib/engine.py`` compiles the same loop for the built-in pieces.
    """
    n = len(times)
    n_rec = -(-n // record_every)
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
    x_meas = measure(x)
    v_est = v if exact_velocity else estimator.reset(x_meas, 0.0 * v)
    for k in range(n):
        t = times[k]
        if k:
            x_meas = measure(x)
            v_est = v if exact_velocity else estimator.update(k, x_meas)
        u_cmd = update(t, x_meas, v_est, refs[k])
        _check_voltage(t, u_cmd, x, v, z)
        u = dac(u_cmd)
        if not k % record_every:
            j = k // record_every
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
    return rec


def _frame(times, rec, ref_arrays, friction_model):
    """DataFrame of one run from its record (lists or arrays per column)."""
    def col(name):
        return np.asarray(rec[name], dtype=float)

    x, v, z = col("x"), col("v"), col("z")
    data = {"t": times, "x": x, "v": v, "z": fr.recorded_deflection(friction_model, z),
            "F": fr.friction_force(friction_model, z, v),
            "u": col("u"), "u_cmd": col("u_cmd"),
            "x_d": ref_arrays[0], "v_d": ref_arrays[1], "a_d": ref_arrays[2],
            "x_meas": col("x_meas"), "v_est": col("v_est"),
            "z_hat": col("z_hat") if rec["z_hat"] is not None else np.full(len(times), np.nan)}
    return pd.DataFrame(data, columns=list(COLUMNS))


def _make_dac(sensing, cart):
    if sensing.dac_bits is None:
        return lambda u: saturate(u, cart.u_max)
    return dac(cart.u_max, sensing.dac_bits)


def _sample_times(n, sample_rate):
    return np.arange(n + 1) / sample_rate


def _reference_samples(reference, n, sample_rate):
    """Sample times [s] and the (x_d, ẋ_d, ẍ_d) arrays, sampled once before the loop."""
    times = _sample_times(n, sample_rate)
    return times, tuple(np.asarray(a, dtype=float) for a in reference.evaluate(times))


def _z_bound(z0, plant_friction):
    return max(abs(z0), plant_friction.z_max) * 10.0 + 1e-3


def _python_run(controller, times, ref_arrays, dt, sensing, cart, plant, state, external_force,
                z_bound, record_every=1):
    """One run through the Python loop: the record as a dict of lists."""
    refs = list(map(RefSample, *(a.tolist() for a in ref_arrays)))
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

    return _loop(plant, controller, refs, times.tolist(), dt, cart, measure,
                 _make_dac(sensing, cart), VelocityEstimator(sensing, dt), state,
                 external_force, check, sensing.exact_velocity,
                 record_every)


# -- which engine -------------------------------------------------------------------------------

#: The values of ``engine``.
ENGINES = ("auto", "python", "compiled")
_told_no_numba = []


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
    if external_force is not None:
        reasons.append("an external_force callable")
    if plant is not None:
        reasons.append("a custom plant")
    if type(cart) is not Cart:
        reasons.append(f"a cart of type {type(cart).__name__}")
    if type(plant_friction) not in (LuGre, DirectionalLuGre):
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


def _compiled_runs(scenarios, times, ref_arrays, record_every, progress=None):
    """Run engine.Scenario objects: one record dict (or SimulationError) per scenario."""
    engine = _engine_module()
    rec, status, err = engine.run_scenarios(scenarios, times, ref_arrays, record_every,
                                            progress)
    out = []
    for i, s in enumerate(scenarios):
        if status[i] == engine.DIVERGED:
            t, x, v, z = (float(e) for e in err[i, :4])
            out.append(_divergence(t, x, v, z))
        elif status[i] == engine.BAD_VOLTAGE:
            t, x, v, z, u_cmd = (float(e) for e in err[i])
            out.append(_bad_voltage(t, u_cmd, x, v, z))
        else:
            r = dict(zip(engine.REC_ROWS, rec[i]))
            if not hasattr(s.controller, "z_hat"):
                r["z_hat"] = None
            out.append(r)
    return out


def simulate(controller, reference, duration, sample_rate, sensing=None, friction=None,
             cart=None, plant_friction=None, *, initial_state=(0.0, 0.0, 0.0),
             max_substep=DEFAULT_MAX_SUBSTEP, external_force=None, plant=None, engine="auto"):
    """Run the closed loop of controller, apparatus and cart.

    Parameters
    ----------
    controller : object
        See the module docstring for the interface.
    reference : object
        Has ``evaluate(t) -> (x_d, ẋ_d, ẍ_d)`` on an array of times [s]
        (see :mod:`frictionlib.references`); ``None`` means hold 0 m.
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
        (x, v, z) at t = 0 in m, m/s, m.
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
        friction models and references, without ``external_force`` or
        ``plant``); ``"auto"`` the kernel when every piece is built in and
        numba is installed, else the Python loop. Same record and errors either
        way (``tests/test_engine.py``); ``settings["engine"]`` says which ran.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        If the state leaves the bounds or becomes non-finite, or the
        controller returns a non-finite voltage; the message names the time
        and the state.
    ValueError
        ``engine="compiled"`` with a piece the kernel does not contain (the
        message says which, and to use ``engine="python"`` or ``"auto"``).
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
    reference = Hold(0.0) if reference is None else reference
    x0, v0, z0 = (float(s) for s in initial_state)
    for name in ("reset", "update"):
        if not callable(getattr(controller, name, None)):
            raise ValueError(f"simulate: controller {controller!r} has no {name}() method")
    chosen = _select_engine(engine, _kernel_blockers(controller, cart, plant_friction,
                                                     external_force, plant), "simulate")

    dt = 1.0 / sample_rate
    times, ref_arrays = _reference_samples(reference, n, sample_rate)

    bind = getattr(controller, "bind_model", None)
    if callable(bind):
        bind(friction, cart)
    controller.reset(dt)

    plant = make_plant(plant_friction, cart, max_substep) if plant is None else plant
    z_bound = _z_bound(z0, plant_friction)
    if chosen == "compiled":
        from .engine import Scenario
        rec = _compiled_runs([Scenario(controller, plant, cart, sensing, dt, (x0, v0, z0),
                                       z_bound)], times, ref_arrays, 1)[0]
        if isinstance(rec, SimulationError):
            raise rec
    else:
        rec = _python_run(controller, times, ref_arrays, dt, sensing, cart, plant,
                          (x0, v0, fr.initial_deflection(plant_friction, z0)), external_force,
                          z_bound)
    settings = dict(controller=controller, reference=reference, duration=duration,
                    sample_rate=sample_rate, sensing=sensing, friction=friction, cart=cart,
                    plant_friction=plant_friction, max_substep=max_substep,
                    initial_state=(x0, v0, z0), engine=chosen)
    return SimulationResult(_frame(times, rec, ref_arrays, plant_friction), settings)


def _as_list(value, n, name):
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ValueError(f"simulate_batch: {len(value)} {name} for {n} controllers")
        return list(value)
    return [value] * n


def simulate_batch(controllers, reference, duration, sample_rate, sensing=None, friction=None,
                   cart=None, plant_friction=None, *, initial_state=(0.0, 0.0, 0.0),
                   max_substep=DEFAULT_MAX_SUBSTEP, record_every=1, progress=None,
                   engine="auto", errors="raise"):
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

    Returns
    -------
    list of SimulationResult (or SimulationError with ``errors="return"``)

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
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise ValueError(f"simulate_batch: record_every = {record_every!r} must be an integer "
                         ">= 1")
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
    reference = Hold(0.0) if reference is None else reference
    dt = 1.0 / sample_rate
    times, ref_arrays = _reference_samples(reference, n, sample_rate)
    state = tuple(float(s) for s in initial_state)
    plants = [make_plant(p, cart, max_substep) for p in plant_frictions]
    z_bounds = [_z_bound(state[2], p) for p in plant_frictions]
    for c, f in zip(controllers, frictions):
        bind = getattr(c, "bind_model", None)
        if callable(bind):
            bind(f, cart)

    records = [None] * n_sc
    kernel_ids = [i for i in range(n_sc) if use_kernel[i]]
    if kernel_ids:
        from .engine import Scenario
        scenarios = []
        for i in kernel_ids:
            controllers[i].reset(dt)
            scenarios.append(Scenario(controllers[i], plants[i], cart, sensings[i], dt, state,
                                      z_bounds[i]))
        for i, r in zip(kernel_ids, _compiled_runs(scenarios, times, ref_arrays, record_every,
                                                   progress)):
            records[i] = r
    python_ids = [i for i in range(n_sc) if not use_kernel[i]]
    for done, i in enumerate(python_ids, 1):
        controllers[i].reset(dt)
        try:
            records[i] = _python_run(controllers[i], times, ref_arrays, dt, sensings[i], cart,
                                     plants[i], (*state[:2], fr.initial_deflection(
                                         plant_frictions[i], state[2])), None, z_bounds[i],
                                     record_every)
        except SimulationError as error:
            records[i] = error
        if progress is not None:
            progress(done, len(python_ids), "scenarios")

    failed = [(r.t, i) for i, r in enumerate(records) if isinstance(r, SimulationError)]
    if failed and errors == "raise":
        raise _in_scenario(records[min(failed)[1]], min(failed)[1])
    times = times[::record_every]
    ref_arrays = tuple(a[::record_every] for a in ref_arrays)
    results = []
    for i in range(n_sc):
        if isinstance(records[i], SimulationError):
            results.append(_in_scenario(records[i], i))
            continue
        settings = dict(controller=controllers[i], reference=reference, duration=duration,
                        sample_rate=sample_rate, sensing=sensings[i], friction=frictions[i],
                        cart=cart, plant_friction=plant_frictions[i], max_substep=max_substep,
                        initial_state=state, batch_index=i, record_every=record_every,
                        engine="compiled" if use_kernel[i] else "python")
        results.append(SimulationResult(_frame(times, records[i], ref_arrays,
                                               plant_frictions[i]), settings))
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
