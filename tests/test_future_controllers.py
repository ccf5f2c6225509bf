"""The future-work controllers (issue 26): AdaptiveLuGre and LQI — what they do, their checks,
their registry entries. Engine agreement is in tests/test_engine_future.py."""

import numpy as np
import pandas as pd
import pytest

from frictionlib import LuGre, Sensing, Sine, Step, simulate
from frictionlib.controllers import COAL, LQI, AdaptiveLuGre
from frictionlib.registry import controller
from frictionlib.studies.future_lab import scale_trajectory


def test_lqr_without_integral_is_coal_with_the_same_gains():
    # ki = 0 leaves C-O-A-L's law operation by operation (f − 0·∫e is f): identical records
    runs = [simulate(make(), Step(0.01), 1.0, 3000.0, sensing=Sensing.kalman(encoder_phase=0.3))
            for make in (lambda: LQI(400.0, 40.0),
                         lambda: controller("COAL", k1=400.0, k2=40.0, k=1e-3))]
    pd.testing.assert_frame_equal(runs[0].data, runs[1].data, check_exact=True)


def test_lqi_integral_removes_the_steady_state_error_of_the_step():
    # the model as the plant, ideal sensing: the integral state takes the error to ~0 where the
    # LQR leaves the presliding offset
    lqr = simulate(LQI.from_poles(-10 + 10j), Step(0.01), 5.0, 3000.0, sensing=Sensing.ideal())
    lqi = simulate(LQI.from_poles(-10 + 10j, integral=1e6), Step(0.01), 5.0, 3000.0,
                   sensing=Sensing.ideal())
    e_lqr = abs(lqr.data.x.iloc[-1] - 0.01)
    e_lqi = abs(lqi.data.x.iloc[-1] - 0.01)
    assert e_lqi < 0.2 * e_lqr     # a fifth: a clear improvement, not numerical noise


def test_lqi_from_poles_and_from_weights_agree_with_the_design():
    from frictionlib.design import lqr_gains, rule_weights

    g = lqr_gains(*rule_weights(-13 + 13j, integral=4e6))
    c = LQI.from_poles(-13 + 13j, integral=4e6)
    assert (c.k1, c.k2, c.ki) == (g.k1, g.k2, g.ki)
    c = LQI.from_weights([1e6, 10.0, 1e8], R=0.5)
    g = lqr_gains([1e6, 10.0, 1e8], 0.5)
    assert (c.k1, c.k2, c.ki) == (g.k1, g.k2, g.ki)


@pytest.mark.parametrize("make, phrase", [
    (lambda: LQI(400.0, 40.0, ki=-1.0), "integral gain must be >= 0"),
    (lambda: LQI(0.0, 40.0), "k1 must be > 0"),
    (lambda: LQI(400.0, 40.0, k=0.0), "observer gain k must be > 0"),
    (lambda: LQI.from_weights([[1.0, 0.0], [0.0, -1.0]]), "positive semi-definite"),
    (lambda: LQI.from_weights([1.0, 1.0], R=0.0), "R must be > 0"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, gamma=-1.0), "adaptation gain must be >= 0"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, gamma=(1.0, -2.0)), "adaptation gain"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, gamma=(1.0, 2.0, 3.0)), "one gain or two"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, lam=25.0), "0 < λ < k2/m"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, lam=0.0), "0 < λ < k2/m"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, dead_zone=-1e-3), "dead zone must be >= 0"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, theta_min=0.0), "lower bound must be > 0"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, theta_min=1.5, theta_max=1.2),
     "upper bound must be >= theta_min"),
    (lambda: AdaptiveLuGre.from_poles(-10 + 10j, theta0=3.0), "initial scale must lie in"),
])
def test_bad_settings_say_what_is_allowed(make, phrase):
    with pytest.raises(ValueError) as info:
        make()
    assert phrase in str(info.value)


def test_adaptive_recovers_the_scaled_friction():
    # plant friction ×1.2, ideal sensing, 0.1 sin t for 20 s: the bristle scale converges on
    # 1.2 and the tracking error falls far below the fixed model's
    plant = LuGre().scaled(1.2)
    adaptive = AdaptiveLuGre.from_poles(-10 + 10j)
    run = simulate(adaptive, Sine(0.1, 1.0), 20.0, 5000.0, sensing=Sensing.ideal(),
                   plant_friction=plant)
    fixed = simulate(AdaptiveLuGre.from_poles(-10 + 10j, gamma=0.0), Sine(0.1, 1.0), 20.0,
                     5000.0, sensing=Sensing.ideal(), plant_friction=plant)
    # 0.05: the viscous scale is weakly excited at ≤ 0.1 m/s, and the two regressors are not
    # independent, so the bristle scale settles within a few % of the truth, not exactly
    assert adaptive.theta_c == pytest.approx(1.2, abs=0.05)

    def last_period_rms(r):
        d = r.data[r.data.t >= 20.0 - 2 * np.pi]
        return float(np.sqrt(np.mean((d.x - d.x_d) ** 2)))

    assert last_period_rms(run) < 0.2 * last_period_rms(fixed)   # at least 5× better


def test_projection_keeps_the_scales_in_their_box_and_the_dead_zone_freezes_them():
    plant = LuGre().scaled(0.8)
    boxed = AdaptiveLuGre.from_poles(-10 + 10j, gamma=500.0, dead_zone=0.0, theta_min=0.9,
                                     theta_max=1.1)
    run = simulate(boxed, Sine(0.1, 1.0), 4.0, 5000.0, sensing=Sensing.ideal(),
                   plant_friction=plant)
    scales = scale_trajectory(boxed, run)
    assert scales[["theta_c", "theta_v"]].min().min() >= 0.9
    assert scales[["theta_c", "theta_v"]].max().max() <= 1.1
    assert scales.theta_c.min() == 0.9     # the truth (0.8) is outside: the bound binds
    frozen = AdaptiveLuGre.from_poles(-10 + 10j, dead_zone=1e3)   # |ė + λe| never exceeds it
    simulate(frozen, Sine(0.1, 1.0), 2.0, 5000.0, sensing=Sensing.ideal(), plant_friction=plant)
    assert (frozen.theta_c, frozen.theta_v) == (1.0, 1.0)


def test_replay_refuses_a_run_of_another_controller():
    ctrl = AdaptiveLuGre.from_poles(-10 + 10j)
    run = simulate(AdaptiveLuGre.from_poles(-10 + 10j, gamma=0.0), Sine(0.1, 1.0), 0.5, 1000.0,
                   plant_friction=LuGre().scaled(1.2))
    with pytest.raises(ValueError, match="not of this controller"):
        scale_trajectory(ctrl, run)
    with pytest.raises(ValueError, match="not an AdaptiveLuGre"):
        scale_trajectory(COAL(), run)


def test_registry_builds_them_by_name():
    assert isinstance(controller("adaptive"), AdaptiveLuGre)
    assert controller("ADAPT pole=-4+4j").lam == 4.0
    lqr = controller("LQR")
    assert isinstance(lqr, LQI) and lqr.ki == 0.0
    assert lqr.k1 == pytest.approx(400.0, rel=1e-12)   # the Riccati solver's rounding
    assert controller("LQI", integral=1e6).ki == pytest.approx(1e3, rel=1e-9)
    assert controller("optimal k1=300 k2=30 ki=5").ki == 5.0
    with pytest.raises(ValueError, match="unknown setting"):
        controller("LQI", gamma=1.0)
