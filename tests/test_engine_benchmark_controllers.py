"""The benchmark's controllers (AntiWindupPID, FeedforwardPD, ADRC) agree between the engines.

The same matrix idea as ``tests/test_engine.py`` (the helpers of both:
``tests/engine_agreement.py``): every controller variant × every sensing (references and
model mismatch rotate), then every reference × every mismatch (controllers rotate). The
kernel repeats each ``update`` operation by operation, so the records are expected to be
identical; the bound is the issue's |Δx| ≤ 1e-12 m (10⁻⁷ of an encoder count) with identical
encoder counts and DAC codes, and the controller's state left as the Python loop leaves it.
"""

import warnings

import pandas as pd
import pytest
from engine_agreement import Matrix, assert_agree, assert_same_state

from frictionlib.controllers import ADRC, AntiWindupPID, FeedforwardPD
from frictionlib.design import SPRWarning
from frictionlib.params import Cart, DirectionalLuGre, LuGre, Sensing
from frictionlib.references import Composite, Hold, Ramp, Sine, Step, thesis_composite_path
from frictionlib.simulation import SimulationError, simulate, simulate_batch
from frictionlib.simulation import kernel as eng

pytestmark = pytest.mark.skipif(not eng.available(), reason="numba is not installed")

CONTROLLERS = {
    "pid_aw": lambda: AntiWindupPID.from_poles(-10 + 10j),
    "pid_aw_slow_integral": lambda: AntiWindupPID.from_poles(-4 + 4j, integral_ratio=0.3),
    "pid_aw_inertia_ff": lambda: AntiWindupPID.from_poles(-10 + 10j, feedforward_mass=2.1),
    "ff_coulomb_desired": lambda: FeedforwardPD.from_poles(-10 + 10j, "coulomb", "desired"),
    "ff_coulomb_estimated": lambda: FeedforwardPD.from_poles(-10 + 10j, "coulomb",
                                                             "estimated"),
    "ff_stribeck_desired": lambda: FeedforwardPD.from_poles(-10 + 10j, "stribeck", "desired",
                                                            dead_band=1e-3),
    "ff_stribeck_estimated": lambda: FeedforwardPD.from_poles(-13 + 13j, "stribeck",
                                                              "estimated", dead_band=5e-4),
    "adrc": lambda: ADRC.from_poles(-10 + 10j),
    "adrc_fast_observer": lambda: ADRC.from_poles(-10 + 10j, observer_ratio=20.0),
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

REFERENCES = {
    "step": Step(0.1),
    "small_step": Step(0.01, t0=0.05),
    "sine": Sine(0.1, 1.0),
    "ramp": Ramp(0.001),
    "hold": Hold(0.0),
    "composite": Composite(((0.0, Hold(0.02)), (0.3, Ramp(0.05, 0.01)),
                            (0.6, Sine(0.03, 6.0)))),
}

# δ = 1.5 exercises the generic |v/vs|^δ branch of the Stribeck feed-forward.
_DIRECTIONAL = DirectionalLuGre(LuGre(), LuGre(Fc=1.5, Fs=1.8, sigma2=3.0, vs=0.004))
_DIR_DELTA = DirectionalLuGre(LuGre(delta=1.5), LuGre(Fc=1.7, Fs=2.5, delta=1.5, vs=0.01))

#: (plant friction, controller's friction model, controller's cart): None = the simulation's.
MISMATCH = {
    "none": (None, None, None),
    "plant_scaled": (LuGre().scaled(1.2), None, None),
    "directional_plant": (_DIRECTIONAL, None, None),
    "directional_both": (_DIRECTIONAL, _DIRECTIONAL, None),
    "delta_model": (LuGre(), _DIR_DELTA, None),
    "model_cart": (LuGre().scaled(0.8), None, Cart(m=2.4, K=0.7, u_max=20.0)),
}


MATRIX = Matrix(CONTROLLERS, SENSINGS, REFERENCES, MISMATCH)


STATE = ("integral", "_x_pred", "_v_pred", "f_hat", "_started")


@pytest.mark.parametrize("case", MATRIX.cases(), ids=lambda c: "-".join(c))
def test_engines_agree(case):
    py, ctrl_py = MATRIX.run(case, "python")
    co, ctrl_co = MATRIX.run(case, "compiled")
    assert py.settings["engine"] == "python" and co.settings["engine"] == "compiled"
    assert_agree(py, co)
    # In practice bit-identical: recorded, so that a regression is noticed.
    pd.testing.assert_frame_equal(py.data, co.data, check_exact=True)
    assert_same_state(ctrl_py, ctrl_co, STATE)


def test_the_kernel_runs_them():
    for name in CONTROLLERS:
        assert eng.unsupported_reason(CONTROLLERS[name]()) is None
        run = simulate(CONTROLLERS[name](), Step(0.01), 0.1, 1000.0)
        assert run.settings["engine"] == "compiled"


def test_long_thesis_path_at_5_khz_agrees():
    # The benchmark's composite task on its apparatus, every sample of 14 s.
    sens = Sensing.quantised(25, 60.0, encoder_phase=0.5)
    for name in ("pid_aw", "ff_stribeck_estimated", "adrc"):
        a = simulate(CONTROLLERS[name](), thesis_composite_path(), 14.0, 5000.0, sensing=sens,
                     engine="python").data
        b = simulate(CONTROLLERS[name](), thesis_composite_path(), 14.0, 5000.0, sensing=sens,
                     engine="compiled").data
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_batch_of_mixed_controllers_equals_single_runs():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SPRWarning)
        names = list(CONTROLLERS)
        sens = [Sensing.quantised(25, 60.0, encoder_phase=i / len(names))
                for i in range(len(names))]
        batch = simulate_batch([CONTROLLERS[n]() for n in names], Sine(0.1, 1.0), 1.0, 5000.0,
                               sensing=sens, engine="compiled")
        for n, s, r in zip(names, sens, batch):
            single = simulate(CONTROLLERS[n](), Sine(0.1, 1.0), 1.0, 5000.0, sensing=s,
                              engine="python")
            pd.testing.assert_frame_equal(single.data, r.data, check_exact=True)


def test_identical_simulation_errors():
    # Positive feedback (k1 < 0) runs the saturated cart (≈ 3 m/s top speed) off the 5 m bound:
    # both engines name the same sample and state.
    errors = []
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as info:
            simulate(FeedforwardPD(-5e4, 0.0), Step(0.01), 4.0, 1000.0, engine=engine)
        errors.append(info.value)
    assert errors[0].t == errors[1].t and errors[0].state == errors[1].state
