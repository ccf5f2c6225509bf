"""The future-work pieces (issue 26) agree between the engines: adaptive compensation, LQI and
the Kalman velocity observer.

The same matrix idea as ``tests/test_engine.py`` (helpers: ``tests/engine_agreement.py``):
every controller variant × every sensing (references and model mismatch rotate), then every
reference × every mismatch (controllers rotate). The kernel repeats each law operation by
operation, so the records are expected to be identical; the bound is |Δx| ≤ 1e-12 m (10⁻⁷
of an encoder count) with identical encoder counts and DAC codes, and the controller's state
(the friction scales, the integral, ẑ) left as the Python loop leaves it. The Kalman
observer also runs under the thesis's own controllers, so that its law is checked with
every kind of controller that reads v̂.
"""

import pandas as pd
import pytest
from engine_agreement import Matrix, assert_agree, assert_same_state

from frictionlib.controllers import COAL, LQI, PD, AdaptiveLuGre, DynamicFeedback
from frictionlib.params import Cart, DirectionalLuGre, LuGre, Sensing
from frictionlib.references import Composite, Hold, Ramp, Sine, Step, thesis_composite_path
from frictionlib.simulation import kernel as eng
from frictionlib.simulation import simulate, simulate_batch

pytestmark = pytest.mark.skipif(not eng.available(), reason="numba is not installed")

CONTROLLERS = {
    "adaptive": lambda: AdaptiveLuGre.from_poles(-10 + 10j),
    "adaptive_fast_no_dead_zone": lambda: AdaptiveLuGre.from_poles(
        -13 + 13j, gamma=(200.0, 50.0), dead_zone=0.0, theta_min=0.9, theta_max=1.1),
    "adaptive_exact_cutoff": lambda: AdaptiveLuGre.from_poles(
        -10 + 10j, lam=15.0, integrator="exact", cutoff=0.05, theta0=1.2),
    "lqr": lambda: LQI.from_weights([400.0 ** 2, 10.0]),
    "lqi": lambda: LQI.from_weights([400.0 ** 2, 0.0, 1e7]),
    "lqi_exact": lambda: LQI(600.0, 50.0, 3000.0, k=5e-3, integrator="exact", cutoff=0.05),
    # the thesis's controllers read the Kalman observer's v̂
    "pd": lambda: PD(676.0, 47.4),
    "coal": lambda: COAL(),
    "df": lambda: DynamicFeedback.from_poles(-10 + 10j),
}

SENSINGS = {
    "ideal": Sensing.ideal(),
    "thesis_df": Sensing.quantised(velocity_every=25, filter_a=60.0, encoder_phase=0.37),
    "kalman": Sensing.kalman(encoder_phase=0.5),
    "kalman_fast_12bit": Sensing.kalman(q=1e4, encoder_phase=0.81, dac_bits=12),
    "kalman_exact_x_no_dac": Sensing(counts_per_rev=None, dac_bits=None,
                                     velocity_estimator="kalman", kalman_q=100.0),
    "kalman_model_cart_r": Sensing.kalman(r=1e-9, observer_cart=Cart(m=2.5, K=0.6),
                                          encoder_phase=0.2),
}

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
    "plant_scaled_down": (LuGre().scaled(0.8), None, None),
    "plant_scaled_up": (LuGre().scaled(1.2), None, None),
    "directional_plant": (_DIRECTIONAL, None, None),
    "directional_both": (_DIRECTIONAL, _DIRECTIONAL, None),
    "model_cart": (LuGre().scaled(0.9), LuGre(delta=1.5), Cart(m=2.4, K=0.7, u_max=20.0)),
}

MATRIX = Matrix(CONTROLLERS, SENSINGS, REFERENCES, MISMATCH)

STATE = ("z_hat", "_z_next", "theta_c", "theta_v", "integral")


@pytest.mark.parametrize("case", MATRIX.cases(), ids=lambda c: "-".join(c))
def test_engines_agree(case):
    py, ctrl_py = MATRIX.run(case, "python")
    co, ctrl_co = MATRIX.run(case, "compiled")
    assert py.settings["engine"] == "python" and co.settings["engine"] == "compiled"
    assert_agree(py, co)
    # In practice bit-identical: recorded, so that a regression is noticed.
    pd.testing.assert_frame_equal(py.data, co.data, check_exact=True)
    assert_same_state(ctrl_py, ctrl_co, STATE)


def test_the_kernel_runs_them_and_adaptation_moves_the_scales():
    for name in CONTROLLERS:
        assert eng.unsupported_reason(CONTROLLERS[name]()) is None
    ctrl = CONTROLLERS["adaptive_fast_no_dead_zone"]()
    run = simulate(ctrl, Sine(0.1, 1.0), 1.0, 5000.0, plant_friction=LuGre().scaled(1.2))
    assert run.settings["engine"] == "compiled"
    # the state written back is the kernel's: the scales moved off 1 (γ > 0, no dead zone)
    # and stayed in the projection's box [0.9, 1.1]
    assert ctrl.theta_c != 1.0 and 0.9 <= ctrl.theta_c <= 1.1


def test_long_path_at_5_khz_agrees_with_the_kalman_observer():
    # 14 s of the §7.5.2 path, every sample: the observer's disturbance state through
    # reversals, holds and the cut-off, under the adaptive controller and the LQI.
    sens = Sensing.kalman(encoder_phase=0.5)
    for name in ("adaptive", "lqi"):
        a = simulate(CONTROLLERS[name](), thesis_composite_path(), 14.0, 5000.0, sensing=sens,
                     engine="python").data
        b = simulate(CONTROLLERS[name](), thesis_composite_path(), 14.0, 5000.0, sensing=sens,
                     engine="compiled").data
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_batch_mixing_estimators_equals_single_runs():
    names = list(CONTROLLERS)
    sens = [list(SENSINGS.values())[i % len(SENSINGS)] for i in range(len(names))]
    batch = simulate_batch([CONTROLLERS[n]() for n in names], Sine(0.1, 1.0), 0.6, 5000.0,
                           sensing=sens, engine="compiled")
    for n, s, r in zip(names, sens, batch):
        single = simulate(CONTROLLERS[n](), Sine(0.1, 1.0), 0.6, 5000.0, sensing=s,
                          engine="python")
        pd.testing.assert_frame_equal(single.data, r.data, check_exact=True)


def test_resumed_kernel_keeps_the_observer_and_the_scales():
    # Two chunks of the kernel (start/stop, as a streamed run) give the record of one call:
    # the Kalman observer's state and the adaptive scales carry over between them.
    import importlib

    import numpy as np

    import frictionlib as fl

    prep = importlib.import_module("frictionlib.simulation.prepare")
    sens = Sensing.kalman(encoder_phase=0.3)

    def scenario():
        ctrl = AdaptiveLuGre.from_poles(-10 + 10j, dead_zone=0.0)
        ctrl.bind_model(LuGre(), Cart())
        ctrl.reset(2e-4)
        return eng.Scenario(ctrl, fl.Plant(LuGre().scaled(1.2)), Cart(), sens, 2e-4,
                            (0.0, 0.0, 0.0), prep._z_bound(0.0, LuGre()))

    times, refs = prep._reference_samples(Sine(0.1, 1.0), 5000, 5000.0)
    full, status, _ = eng.run_scenarios([scenario()], times, refs, 3)
    assert status[0] == eng.OK
    resumed = scenario()
    parts = []
    for k0, k1 in ((0, 1201), (1201, 5001)):
        rec, status, _ = eng.run_scenarios([resumed], times, refs, 3, start=k0, stop=k1)
        assert status[0] == eng.OK
        parts.append(rec)
    np.testing.assert_array_equal(np.concatenate(parts, axis=2), full)
