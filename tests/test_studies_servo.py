"""frictionlib.studies.servo: the experiments of notebook 03 (the simulated servo, ch. 3, §6.4.3).

Oracles: the open-loop plant does not see the estimate, so every estimator sees the same
motion; forward Euler on ẑ at constant speed has the closed form (1 − p δt)^k; the DAC's
levels are k·2u_max/2^bits.
"""

import math

import numpy as np
import pytest

from frictionlib import LuGre, Sensing, metrics
from frictionlib import friction as fr
from frictionlib.studies import servo

P = LuGre()


def test_step_voltage():
    u = servo.step_voltage(4.0, until=1.0)
    assert (u(0.0), u(0.999), u(1.0), u(5.0)) == (4.0, 4.0, 0.0, 0.0)
    assert servo.step_voltage(-2.0, until=0.0)(0.0) == 0.0
    with pytest.raises(ValueError):
        servo.step_voltage(4.0, until=-1.0)
    with pytest.raises(ValueError):
        servo.step_voltage(math.nan)


def test_velocity_estimate_run_sees_the_same_motion_with_every_estimator():
    raw = servo.velocity_estimate_run(2500, 1)
    smooth = servo.velocity_estimate_run(2500, 10, 80.0)
    printed = servo.velocity_estimate_run(2500, 10, 80.0, "printed")
    # Open loop: the estimate does not feed back, so the true motion is identical.
    for other in (smooth, printed):
        np.testing.assert_array_equal(raw.data.v.to_numpy(), other.data.v.to_numpy())
    s = smooth.settings["sensing"]
    assert (s.velocity_every, s.filter_a, s.filter_form) == (10, 80.0, "corrected")
    assert raw.settings["sensing"].filter_a is None
    # filter_a = 0 means "no filter", like None.
    assert servo.velocity_estimate_run(2500, 1, 0.0).settings["sensing"].filter_a is None
    # 4 V: K u = 2.67 N > F_S, the cart breaks away and approaches (K u − F_C)/σ2 = 0.145 m/s
    # with the time constant m/σ2 = 0.43 s. The Stribeck excess at low speed only slows it, so
    # v(t) stays below the first-order curve v_ss (1 − e^{−σ2 t/m}); measured 94 % of it at
    # t = 1 s, hence the 90 % band.
    glide = (4.0 * 0.667 - P.Fc) / P.sigma2
    d = raw.data.set_index("t")
    for t in (0.3, 0.6, 0.996):
        first_order = glide * (1 - math.exp(-P.sigma2 * t / 2.0))
        assert 0.9 * first_order < d.v.loc[t] < first_order, t


def test_velocity_error_shows_decimation_and_filter_reduce_noise():
    rms = {name: metrics.velocity_error(servo.velocity_estimate_run(2500, n, a))["rms"]
           for name, (n, a) in {"raw": (1, None), "every 10": (10, None),
                                "every 10, a = 80": (10, 80.0)}.items()}
    # Fig. 6.12 → 6.13 → 6.14: the raw difference quotient jumps by one count per δt
    # (113 mm/s); every 10 cycles the quantum is ten times smaller; the filter smooths further.
    assert rms["raw"] > 3 * rms["every 10"] > 3 * rms["every 10, a = 80"] / 2
    err = metrics.velocity_error(servo.velocity_estimate_run(2500, 1), start=0.2, end=0.9)
    assert err["finite"] and err["peak"] >= err["rms"] > 0 and err["rms_relative"] > 0


def test_velocity_error_flags_an_unstable_filter():
    # The printed recursion at c = a N δt = 1.2 > 1: pole −1.2, the estimate blows up.
    run = servo.velocity_estimate_run(2500, 10, 300.0, "printed")
    err = metrics.velocity_error(run)
    assert not err["finite"] and err["rms"] == math.inf


def test_dac_transfer_levels_and_saturation():
    d = servo.dac_transfer(bits=8)
    assert d["levels"] == 256 and d["step"] == pytest.approx(48.0 / 256, rel=1e-15)
    assert (d["bottom"], d["top"]) == (-24.0, pytest.approx(24.0 - 48.0 / 256, rel=1e-15))
    out = d["u_out"]
    assert out.min() == d["bottom"] and out.max() == d["top"]       # saturated at ±24 V
    # Every output is a level: an integer number of steps.
    np.testing.assert_allclose(out / d["step"], np.round(out / d["step"]), atol=1e-9)
    # Inside the range the staircase is within half a step of the command.
    inner = np.abs(d["u_cmd"]) < 23.0
    assert np.all(np.abs(out[inner] - d["u_cmd"][inner]) <= d["step"] / 2 + 1e-12)
    assert servo.dac_transfer(bits=4)["levels"] == 16


@pytest.mark.parametrize("rate", [1000.0, 2000.0, 3000.0, 6000.0])
def test_euler_observer_trace_is_the_closed_form(rate):
    v = 0.1
    tr = servo.euler_observer_trace(v, rate, steps=30)
    p = float(fr.lugre_p(P, v))
    z_ss = float(fr.lugre_z_ss(P, v))
    assert tr["p_dt"] == pytest.approx(p / rate, rel=1e-14)
    # ẑ_k = z_ss (1 − (1 − p δt)^k) from ẑ_0 = 0: rounding only, relative to z_ss·|1 − pδt|^k.
    expected = z_ss * (1 - (1 - p / rate) ** tr["k"])
    scale = z_ss * np.maximum(1.0, np.abs(1 - p / rate) ** tr["k"])
    assert np.all(np.abs(tr["z_hat"] - expected) <= 1e-12 * scale)
    stable = abs(1 - p / rate) < 1
    assert (abs(tr["z_hat"][-1] - z_ss) < 1e-3 * z_ss) == stable     # 30 steps: converged?
    # The exact update reaches z_ss at any rate.
    exact = servo.euler_observer_trace(v, rate, steps=30, exact=True)
    assert exact["z_hat"][-1] == pytest.approx(z_ss, rel=1e-6)


def test_observer_rate_comparison_1_khz_leaves_the_bristle_bound():
    runs = servo.observer_rate_comparison(rates=(1000.0, 3000.0), duration=1.0)
    slow, fast = runs[1000.0], runs[3000.0]
    assert fast["error"] is None and fast["z_hat_max"] <= 1.05 * fast["z_bound"]
    # At 1 kHz p δt = 5 > 2 near the cut-off: ẑ leaves |z| ≤ F_S/σ0 by orders of magnitude
    # (or the run diverges, which is reported rather than raised).
    assert slow["error"] is not None or slow["z_hat_max"] > 100 * slow["z_bound"]
    assert fast["z_bound"] == pytest.approx(P.Fs / P.sigma0, rel=1e-14)
    # Another controller factory and sensing are passed through.
    own = servo.observer_rate_comparison(rates=(3000.0,), duration=0.2,
                                         sensing=Sensing.quantised(10, 80.0))
    assert own[3000.0]["result"].settings["sensing"].velocity_every == 10
