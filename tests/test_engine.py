"""The compiled engine (frictionlib.simulation.kernel) agrees with the Python loop, and is optional.

Agreement: a matrix of controllers × sensing × references × model mismatch runs through
``simulate(engine="python")`` and ``simulate(engine="compiled")``. The kernel repeats the
Python loop's arithmetic operation by operation (same libm exp/sin/cos/pow, no fastmath), so
the records are expected to be identical; the test allows |Δx| ≤ 1e-12 m (the issue's bound,
10⁻⁷ of one encoder count) and requires identical encoder counts (x_meas) and DAC outputs (u),
which a last-bit difference of x could flip only at an exact count edge. The matrix and the
checks: ``tests/engine_agreement.py`` (shared with ``test_engine_benchmark_controllers.py``).
"""

import importlib
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from engine_agreement import Matrix, assert_agree, assert_same_state

import frictionlib as fl
from frictionlib.controllers import COAL, PD, PID, DynamicFeedback
from frictionlib.params import Cart, DirectionalLuGre, LuGre, Sensing
from frictionlib.references import Composite, Hold, Ramp, Sine, Step, thesis_composite_path
from frictionlib.simulation import SimulationError, simulate, simulate_batch
from frictionlib.simulation import kernel as eng

prep = importlib.import_module("frictionlib.simulation.prepare")

pytestmark = pytest.mark.skipif(not eng.available(), reason="numba is not installed")

ROOT = Path(__file__).resolve().parent.parent

# -- the matrix -----------------------------------------------------------------------------------

#: Factories of every built-in controller with each of its options.
CONTROLLERS = {
    "pd": lambda: PD(676.0, 47.4),
    "pd_inertia_ff": lambda: PD(676.0, 47.4, feedforward_mass=2.0),
    "pid": lambda: PID(64.0, 400.0, 11.4),
    "coal": lambda: COAL(),
    "coal_exact_cutoff": lambda: COAL(200.0, 420.0, 5e-3, cutoff=0.02, integrator="exact"),
    "df": lambda: DynamicFeedback.from_poles(-10 + 10j),
    "df_printed": lambda: DynamicFeedback.from_poles(-10 + 10j, observer_sign="printed"),
    "df_exact": lambda: DynamicFeedback.from_poles(-13 + 13j, integrator="exact", cutoff=0.05),
}

SENSINGS = {
    "ideal": Sensing.ideal(),
    "thesis": Sensing.quantised(),
    "every25_filter": Sensing.quantised(velocity_every=25, filter_a=60.0, encoder_phase=0.37),
    "printed_filter": Sensing.quantised(velocity_every=3, filter_a=80.0, filter_form="printed",
                                        encoder_phase=0.81),
    "encoder_exact_v_12bit": Sensing(encoder_phase=0.5, exact_velocity=True, dac_bits=12),
    "exact_x_no_dac": Sensing(counts_per_rev=None, dac_bits=None, velocity_every=2),
}
if "filter_placement" in Sensing.__dataclass_fields__:  # the filter stepped at every cycle
    SENSINGS["every10_filter_each_cycle"] = Sensing.quantised(
        velocity_every=10, filter_a=80.0, encoder_phase=0.2, filter_placement="every_cycle")

REFERENCES = {
    "step": Step(0.1),
    "small_step": Step(0.01, t0=0.05),
    "sine": Sine(0.1, 1.0),
    "ramp": Ramp(0.02),
    "hold": Hold(0.0),
    "composite": Composite(((0.0, Hold(0.02)), (0.3, Ramp(0.05, 0.01)),
                            (0.6, Sine(0.03, 6.0)))),
}

_DIRECTIONAL = DirectionalLuGre(LuGre(), LuGre(Fc=1.5, Fs=1.8, sigma2=3.0, vs=0.004))

#: (plant friction, controller's friction model, controller's cart): None = the simulation's.
MISMATCH = {
    "none": (None, None, None),
    "plant_scaled": (LuGre().scaled(1.3), None, None),
    "directional_plant": (_DIRECTIONAL, None, None),
    "directional_both": (_DIRECTIONAL, _DIRECTIONAL, None),
    "delta_1_5_plant": (LuGre(delta=1.5), None, None),
    "model_cart": (LuGre().scaled(0.8), LuGre(delta=3.0), Cart(m=2.4, K=0.7)),
}


MATRIX = Matrix(CONTROLLERS, SENSINGS, REFERENCES, MISMATCH)


@pytest.mark.parametrize("case", MATRIX.cases(), ids=lambda c: "-".join(c))
def test_engines_agree(case):
    py, ctrl_py = MATRIX.run(case, "python")
    co, ctrl_co = MATRIX.run(case, "compiled")
    assert py.settings["engine"] == "python" and co.settings["engine"] == "compiled"
    assert_agree(py, co)
    # In practice they are bit-identical: record it, so that a regression is noticed.
    pd.testing.assert_frame_equal(py.data, co.data, check_exact=True)
    # The controller's state is left as the Python loop leaves it.
    assert_same_state(ctrl_py, ctrl_co, ("z_hat", "_z_next", "integral"))


def test_settings_equal_but_for_engine():
    case = ("df", "every25_filter", "step", "none")
    py, _ = MATRIX.run(case, "python", 0.1)
    co, _ = MATRIX.run(case, "compiled", 0.1)
    a = {k: v for k, v in py.settings.items() if k not in ("engine", "controller")}
    b = {k: v for k, v in co.settings.items() if k not in ("engine", "controller")}
    assert a == b


def test_auto_uses_the_kernel_for_built_in_pieces_only():
    assert simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0).settings["engine"] == "compiled"
    assert simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, external_force=lambda t, x, v: 0.1
                    ).settings["engine"] == "python"
    assert simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, plant=fl.Plant()
                    ).settings["engine"] == "python"

    class MyPD(PD):
        def update(self, t, x_meas, v_est, ref):
            return 2.0 * super().update(t, x_meas, v_est, ref)

    assert simulate(MyPD(64.0, 11.4), Step(0.1), 0.1, 1000.0).settings["engine"] == "python"


def test_long_thesis_path_agrees():
    # 14.3 s of the §7.5.2 path at 1 kHz, quantised, dynamic feedback: several chunks of the
    # kernel (the first is 4096 samples), jumps, the cut-off clamp and reversals.
    ref = thesis_composite_path()
    runs = [simulate(DynamicFeedback.from_poles(-10 + 10j), ref, 14.3, 1000.0,
                     sensing=Sensing.quantised(velocity_every=5, filter_a=60.0), engine=e)
            for e in ("python", "compiled")]
    pd.testing.assert_frame_equal(runs[0].data, runs[1].data, check_exact=True)


# -- errors ---------------------------------------------------------------------------------------

def _error(engine, *args, **kwargs):
    with pytest.raises(SimulationError) as info:
        simulate(*args, engine=engine, **kwargs)
    return info.value


@pytest.mark.parametrize("args,kwargs", [
    # The cart runs away at the 24 V limit and leaves |x| < 5 m after about 2 s.
    ((PD(-5000.0, -100.0), Step(0.1), 10.0, 250.0), {}),
    # Unsaturated positive feedback grows like e^{500 t} until |v| > 100 m/s.
    ((PD(-5e5, 0.0), Step(0.1), 5.0, 250.0), dict(cart=Cart(u_max=1e200))),
    # A finite but absurd voltage (1.5e307 V): the controller's output is rejected.
    ((PD(1e308, 0.0), Step(0.1), 1.0, 250.0), {}),
    # Observer controllers at far too low a rate for their gains, nearly unsaturated.
    ((DynamicFeedback.from_poles(-200 + 200j), Step(0.1), 2.0, 100.0),
     dict(sensing=Sensing.quantised(), cart=Cart(u_max=1e6))),
    ((COAL(2e5, 450.0), Step(0.1), 2.0, 100.0),
     dict(sensing=Sensing.quantised(), cart=Cart(u_max=1e6))),
])
def test_identical_simulation_errors(args, kwargs):
    py = _error("python", *args, **kwargs)
    co = _error("compiled", *args, **kwargs)
    assert str(py) == str(co)
    assert "t = " in str(co) and "x = " in str(co)
    assert (py.t, py.state, py.u_cmd) == (co.t, co.state, co.u_cmd)


def test_batch_error_names_the_earliest_scenario_in_both_engines():
    # Scenario 1 leaves |x| < 5 m after about 2 s; scenario 2 asks for 1.5e307 V at t = 0.
    make = lambda: [PD(64.0, 11.4), PD(-5000.0, -100.0), PD(1e308, 0.0)]  # noqa: E731
    messages = []
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError, match="scenario 2") as info:
            simulate_batch(make(), Step(0.1), 3.0, 250.0, engine=engine)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    # errors="return": the results of the others, the errors in place of the failed ones.
    out = simulate_batch(make(), Step(0.1), 3.0, 250.0, errors="return")
    assert isinstance(out[0], fl.SimulationResult)
    assert [isinstance(o, SimulationError) for o in out] == [False, True, True]
    assert out[1].scenario == 1


# -- batches --------------------------------------------------------------------------------------

def test_batch_of_mixed_controllers_equals_single_runs():
    names = list(CONTROLLERS)
    sensings = [list(SENSINGS.values())[i % len(SENSINGS)] for i in range(len(names))]
    plants = [list(MISMATCH.values())[i % len(MISMATCH)][0] for i in range(len(names))]

    class Learner(PD):  # the Python loop runs this one, inside the same batch
        pass

    make = lambda: [CONTROLLERS[n]() for n in names] + [Learner(64.0, 11.4)]  # noqa: E731
    sensings.append(SENSINGS["thesis"])
    plants.append(None)
    batch = simulate_batch(make(), Step(0.05), 0.6, 2000.0, sensing=sensings,
                           plant_friction=plants, record_every=3)
    assert [b.settings["engine"] for b in batch] == ["compiled"] * len(names) + ["python"]
    for ctrl, s, p, b in zip(make(), sensings, plants, batch):
        single = simulate(ctrl, Step(0.05), 0.6, 2000.0, sensing=s, plant_friction=p,
                          engine="python")
        expected = single.data.iloc[::3].reset_index(drop=True)
        pd.testing.assert_frame_equal(b.data, expected, check_exact=True)


def test_batch_progress_and_python_engine():
    calls = []
    out = simulate_batch([PD(64.0, 11.4), COAL()], Step(0.1), 0.5, 1000.0, engine="python",
                         progress=lambda *a: calls.append(a))
    assert [o.settings["engine"] for o in out] == ["python", "python"]
    assert calls[-1] == (2, 2, "scenarios")
    calls.clear()
    simulate_batch([PD(64.0, 11.4), COAL()], Step(0.1), 0.5, 1000.0,
                   progress=lambda *a: calls.append(a))
    assert calls[-1] == (501, 501, "samples")


def test_record_every_with_offset_streams_in_chunks():
    # The kernel can be resumed: two chunks into two small record buffers (start/stop, the
    # record offset) give the record of one call: what a streaming writer does.
    def scenario():
        ctrl = DynamicFeedback.from_poles(-10 + 10j)
        ctrl.bind_model(LuGre(), Cart())
        ctrl.reset(1e-3)
        return eng.Scenario(ctrl, fl.Plant(), Cart(), SENSINGS["every25_filter"], 1e-3,
                            (0.0, 0.0, 0.0), prep._z_bound(0.0, LuGre()))

    times, refs = prep._reference_samples(Step(0.1), 1000, 1000.0)
    full, status, _ = eng.run_scenarios([scenario()], times, refs, 7)
    assert status[0] == eng.OK
    resumed = scenario()
    parts = []
    for k0, k1 in ((0, 350), (350, 1001)):
        rec, status, _ = eng.run_scenarios([resumed], times, refs, 7, start=k0, stop=k1)
        assert status[0] == eng.OK
        parts.append(rec)
    np.testing.assert_array_equal(np.concatenate(parts, axis=2), full)


# -- refusals and messages ------------------------------------------------------------------------

class Learner:
    def reset(self, dt):
        pass

    def update(self, t, x_meas, v_est, ref):
        return 0.0


def test_compiled_refuses_a_learner_controller_and_says_what_to_use():
    with pytest.raises(ValueError, match="Learner.*engine='python'"):
        simulate(Learner(), Step(0.1), 0.1, 1000.0, engine="compiled")
    with pytest.raises(ValueError, match="external_force.*engine='python'"):
        simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, engine="compiled",
                 external_force=lambda t, x, v: 0.0)
    with pytest.raises(ValueError, match="scenario 1.*engine='python'"):
        simulate_batch([PD(64.0, 11.4), Learner()], Step(0.1), 0.1, 1000.0, engine="compiled")
    with pytest.raises(ValueError, match="engine"):
        simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, engine="numba")
    # The Python loop runs them all.
    assert simulate(Learner(), Step(0.1), 0.1, 1000.0).settings["engine"] == "python"


# -- import, cache, numba hidden -----------------------------------------------------------------

def _python(code, env=None, cwd=ROOT, timeout=600):
    full_env = dict(os.environ, PYTHONPATH=str(ROOT))
    full_env.update(env or {})
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd,
                          capture_output=True, text=True, env=full_env, timeout=timeout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout + proc.stderr


def test_importing_frictionlib_compiles_nothing():
    out = _python("""
        import sys
        import frictionlib
        assert "numba" not in sys.modules and "frictionlib.simulation.kernel" not in sys.modules
        from frictionlib.simulation import kernel as engine
        assert engine.compiled_signatures() == {"run_chunk": 0, "run_batch_chunk": 0}
        print("ok")
    """)
    assert "ok" in out


@pytest.mark.slow  # compiles the kernel cold, twice, in fresh processes
def test_read_only_install(tmp_path):
    # The package copied to a folder whose __pycache__ cannot be created (a file is in the
    # way: as root, permissions would not stop numba): the kernel is cached in the per-user
    # folder, under its fingerprint.
    pkg = tmp_path / "site" / "frictionlib"
    import shutil
    shutil.copytree(ROOT / "frictionlib", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "__pycache__").write_text("")
    (tmp_path / "blocked").write_text("")
    code = """
        import warnings
        warnings.simplefilter("always")
        import frictionlib as fl
        from frictionlib.controllers import PD
        assert fl.__file__.startswith({site!r}), fl.__file__
        run = fl.simulate(PD(676.0, 47.4), fl.Step(0.01), 0.05, 1000.0, engine="compiled")
        print(run.settings["engine"])
    """.format(site=str(tmp_path / "site"))
    env = {"PYTHONPATH": str(tmp_path / "site"), "NUMBA_CACHE_DIR": ""}
    out = _python(code, dict(env, XDG_CACHE_HOME=str(tmp_path / "xdg")), cwd=tmp_path)
    assert "compiled" in out and "EngineWarning" not in out
    cached = list((tmp_path / "xdg" / "frictionlib" / "kernels").glob("*/*/kernel.run_chunk-*.nbi"))
    assert cached, list((tmp_path / "xdg").rglob("*"))[:5]
    # Nothing writable at all: still runs, compiled without a disk cache, and says so once.
    out = _python(code, dict(env, XDG_CACHE_HOME=str(tmp_path / "blocked" / "x")), cwd=tmp_path)
    assert "compiled" in out and out.count("NUMBA_CACHE_DIR") == 1, out


@pytest.mark.slow  # runs tests/test_simulate.py and tests/test_controllers.py again
def test_core_checks_with_numba_hidden():
    # numba made unimportable (sys.modules["numba"] = None): the library still works, "auto"
    # says once how to get the fast engine, "compiled" raises ImportError saying the same, and
    # the simulate/controller tests pass on the Python loop.
    out = _python("""
        import sys, warnings
        sys.modules["numba"] = None
        import frictionlib as fl
        from frictionlib.simulation import kernel as engine
        from frictionlib.controllers import PD
        assert not engine.available()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for _ in range(3):
                run = fl.simulate(PD(64.0, 11.4), fl.Step(0.1), 0.1, 1000.0)
                assert run.settings["engine"] == "python"
            batch = fl.simulate_batch([PD(64.0, 11.4), PD(64.0, 11.4)], fl.Step(0.1), 0.1, 1000.0)
        from frictionlib.simulation import EngineWarning
        told = [w for w in caught if issubclass(w.category, EngineWarning)]
        assert len(told) == 1 and "pip install" in str(told[0].message), caught
        try:
            fl.simulate(PD(64.0, 11.4), fl.Step(0.1), 0.1, 1000.0, engine="compiled")
        except ImportError as exc:
            assert "numba" in str(exc) and "pip install" in str(exc)
        else:
            raise AssertionError("no ImportError")
        import pytest
        # the fast loop's share (-m "not slow"): what this run checks is that the library
        # works without numba; the long property tests (slow) are the main run's
        sys.exit(pytest.main(["-q", "-o", "addopts=", "-p", "no:cacheprovider", "-m", "not slow",
                              "-W", "ignore::frictionlib.simulation.EngineWarning",
                              "tests/test_simulate.py", "tests/test_controllers.py"]))
    """)
    assert " passed" in out and "failed" not in out, out[-2000:]


def test_without_numba_compiled_batch_raises_import_error(monkeypatch):
    monkeypatch.setattr(prep, "kernel_module", lambda: None)
    with pytest.raises(ImportError, match="numba"):
        simulate_batch([PD(64.0, 11.4)], Step(0.1), 0.1, 1000.0, engine="compiled")


def test_shared_helpers_compiled_equal_their_python_at_awkward_values():
    # The kernel compiles the plant's and the observer's helpers from their one Python source;
    # its elementary functions are libm's, like Python's math: exp, pow, sin, cos and expm1
    # through those helpers at values spread over their ranges give the same floats.
    from numba import njit

    from frictionlib.controllers import observer_step
    from frictionlib.plant import expm_coeffs, lugre_rates, model_vector

    rates = njit(lambda fv, v: lugre_rates(fv, v))
    step = njit(lambda z, d, p, dt, exact: observer_step(z, d, p, dt, exact))
    expm = njit(lambda s, q, h: expm_coeffs(s, q, h))
    rng = np.random.default_rng(0)
    for model in (LuGre(delta=1.5), LuGre(), _DIRECTIONAL):
        plant = fl.Plant(model)
        fv = np.array(model_vector(plant))
        for v in rng.normal(0, 0.5, 200).tolist() + [0.0, -0.0, 1e-12, 3.0]:
            assert rates(fv, v) == plant.rates(v)
    for p, dt in ((1e-10, 1e-3), (3.0, 2e-4), (5e4, 2e-4)):
        assert step(1e-6, 0.01, p, dt, 1.0) == observer_step(1e-6, 0.01, p, dt, True)
    for args in ((-100.0, -1e6, 1e-4), (-3.0, 1e-20, 1e-3), (-5e4, 2.5e9, 2e-4)):
        assert expm(*args) == expm_coeffs(*args)
    assert math.isfinite(expm(-100.0, -1e6, 1e-4)[0])


def test_python_regains_control_between_chunks():
    # The kernel runs in chunks (the first of 4096 samples): between them Python runs, so a
    # KeyboardInterrupt (the notebook's stop button) or, here, a progress callback that raises
    # one, stops a long batch part-way instead of after the whole run.
    seen = []

    def stop(done, total, unit):
        seen.append((done, total, unit))
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate_batch([PD(64.0, 11.4), PD(676.0, 47.4)], Step(0.1), 10.0, 5000.0,
                       progress=stop)
    assert seen == [(4096, 50001, "samples")]


# -- open loop and a constant force (the identification's output-error fits) --------------------

OPEN_LOOP_INPUTS = {"4 sin 3t": lambda t: 4.0 * math.sin(3.0 * t),
                    "ramp 2t": lambda t: 2.0 * t,
                    "steps": lambda t: 6.0 if (t % 1.0) < 0.5 else -6.0}


@pytest.mark.parametrize("name", OPEN_LOOP_INPUTS)
@pytest.mark.parametrize("force", [None, -0.3])
def test_open_loop_and_constant_force_agree(name, force):
    # OpenLoop is a kernel kind (its u(t) sampled before the run by the calls the Python loop
    # makes) and a ConstantForce is added to K u as the loop adds it: the records agree to the
    # matrix's bound, for the directional model and quantised sensing too.
    kw = dict(friction=DirectionalLuGre(LuGre(), LuGre(Fc=1.8, Fs=2.0)), sensing=Sensing(),
              external_force=None if force is None else fl.ConstantForce(force))
    py = fl.simulate_open_loop(OPEN_LOOP_INPUTS[name], 2.0, 1000.0, engine="python", **kw)
    co = fl.simulate_open_loop(OPEN_LOOP_INPUTS[name], 2.0, 1000.0, engine="auto", **kw)
    assert co.settings["engine"] == "compiled"
    assert_agree(py, co)


def test_open_loop_batch_and_stream(tmp_path):
    # Each scenario of a batch plays its own voltage; a streamed run samples it chunk by chunk.
    from frictionlib.simulation import OpenLoop
    inputs = list(OPEN_LOOP_INPUTS.values())
    batch = simulate_batch([OpenLoop(u) for u in inputs] + [PD(64.0, 11.4)], None, 2.0, 1000.0,
                           engine="compiled")
    for u, run in zip(inputs, batch):
        single = fl.simulate_open_loop(u, 2.0, 1000.0, engine="python")
        assert_agree(single, run)
    streamed = simulate(OpenLoop(inputs[0]), None, 2.0, 1000.0, engine="compiled",
                        stream_to=tmp_path / "run", record_every=7)
    single = fl.simulate_open_loop(inputs[0], 2.0, 1000.0, engine="python", record_every=7)
    np.testing.assert_array_equal(streamed.data["x"], single.data["x"])


def test_open_loop_errors_in_both_engines():
    # A non-finite voltage stops both engines with the same SimulationError; an exception in
    # u(t) propagates from either, the compiled engine's note saying it was sampled before.
    def bad(t):
        return math.nan if t >= 0.5 else 1.0

    messages = []
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as caught:
            fl.simulate_open_loop(bad, 1.0, 100.0, engine=engine)
        messages.append(str(caught.value))
    assert messages[0] == messages[1] and "t = 0.5 s" in messages[0]

    def broken(t):
        if t > 0.2:
            raise RuntimeError("no data after 0.2 s")
        return 0.0

    with pytest.raises(RuntimeError, match="no data") as caught:
        fl.simulate_open_loop(broken, 1.0, 100.0, engine="compiled")
    assert any("sampled before the run" in note for note in caught.value.__notes__)


def test_constant_force_validation_and_other_forces_stay_python():
    with pytest.raises(ValueError, match="ConstantForce.force"):
        fl.ConstantForce(math.inf)
    assert simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0,
                    external_force=fl.ConstantForce(0.1)).settings["engine"] == "compiled"
    with pytest.raises(ValueError, match="other than a ConstantForce"):
        simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, engine="compiled",
                 external_force=lambda t, x, v: 0.1)


# -- every declared kernel is checked against the Python loop ----------------------------------

def test_every_declared_kernel_is_in_an_agreement_matrix():
    # A kernel declared in frictionlib.simulation.kinds but run by no engine-agreement test
    # would let the two engines drift apart unseen: each declared controller, plant and
    # estimator kind must appear in one of the matrices (this module's, the benchmark
    # controllers', the models after LuGre in tests/test_plant_models.py, the rig's plants in
    # tests/test_plant_rig.py, the open-loop cases).
    import test_engine_benchmark_controllers as bench
    import test_engine_future as future
    import test_plant_models as models
    import test_plant_rig as rigs

    from frictionlib.plant_models import make_plant
    from frictionlib.sensing import make_velocity_estimator
    from frictionlib.simulation import kinds

    controllers = {type(make()).kernel.name for matrix in (MATRIX, bench.MATRIX, future.MATRIX)
                   for make in matrix.controllers.values()}
    controllers |= {type(fl.OpenLoop(u)).kernel.name for u in OPEN_LOOP_INPUTS.values()}
    frictions = [LuGre() if p is None else p for p, _, _ in MISMATCH.values()]
    frictions += list(models.NEW_MODELS.values())
    plants = {make_plant(p).kernel.name for p in frictions}
    plants |= {make_plant(LuGre(), rig=r).kernel.name for r in rigs.RIGS.values()}
    estimators = {make_velocity_estimator(s, 1e-3).kernel.name
                  for s in (*SENSINGS.values(), *bench.SENSINGS.values(),
                            *future.SENSINGS.values()) if not s.exact_velocity}
    for declared, covered in ((kinds.CONTROLLER_KERNELS, controllers),
                              (kinds.PLANT_KERNELS, plants),
                              (kinds.ESTIMATOR_KERNELS, estimators)):
        missing = sorted({k.name for k in declared} - covered)
        assert not missing, f"declared kernels no agreement test runs: {missing}"


@pytest.mark.slow  # compiles a kernel with one more controller, cold, in a fresh process
def test_the_worked_example_of_docs_architecture_adds_a_controller_to_both_engines(tmp_path):
    # docs/architecture.md's example, as it is written there: the law and the class, one line
    # in kinds.CONTROLLERS (done here before the kernel is imported, as editing the file
    # would), and nothing else; the compiled run equals the Python loop's.
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    block = doc.split("1. The law and the class")[1].split("```python")[1].split("```")[0]
    code = textwrap.dedent(block)
    out = _python("""
        import math
        import numpy as np
        import frictionlib as fl
        from frictionlib.controllers import _Controller
        from frictionlib.kernelspec import ControllerKernel, shared
        from frictionlib.params import Cart
        from frictionlib.simulation import kinds
    """ + textwrap.indent(code, "        ") + """
        kinds.CONTROLLERS = (*kinds.CONTROLLERS, PDV)
        kinds.CONTROLLER_KERNELS = kinds._declared(kinds.CONTROLLERS, "kernel",
                                                   ControllerKernel)
        runs = [fl.simulate(PDV(676.0, 47.4, 4.6), fl.Sine(0.02, 2.0), 1.0, 1000.0,
                            sensing=fl.Sensing.quantised(), engine=e)
                for e in ("python", "compiled")]
        assert runs[1].settings["engine"] == "compiled"
        assert np.array_equal(runs[0].data.x, runs[1].data.x), "engines differ"
        print("pdv agrees")
    """, env={"NUMBA_CACHE_DIR": str(tmp_path)})
    assert "pdv agrees" in out
