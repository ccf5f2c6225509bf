"""Tests of frictionlib.metrics on hand-built records with known answers.

Each frame has the columns the metrics read (t, x, x_d, v, v_d, u, u_cmd), sampled at
DT = 0.01 s; answers are exact or within one sample where a time is measured.
"""

import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import Cart, Sensing, SimulationResult, Step, metrics, simulate
from frictionlib.controllers import PD, DynamicFeedback
from frictionlib.design import dynamic_feedback_gains, lyapunov_P
from frictionlib.references import thesis_composite_path
from frictionlib.sensing import apply_dac

DT = 0.01
T = np.round(np.arange(0, 1001) * DT, 10)        # 0 … 10 s


def frame(x, x_d=1.0, v=None, v_d=None, u=None, u_cmd=None, t=T):
    n = len(t)
    col = lambda value: np.broadcast_to(np.asarray(value, dtype=float), n).copy()  # noqa: E731
    x = col(x)
    return pd.DataFrame({
        "t": t, "x": x, "x_d": col(x_d),
        "v": col(np.gradient(x, t) if v is None else v),
        "v_d": col(0.0 if v_d is None else v_d),
        "u": col(0.0 if u is None else u),
        "u_cmd": col((0.0 if u is None else u) if u_cmd is None else u_cmd)})


# -- steady-state error, overshoot, rise and settling time -----------------------------------------

def test_steady_state_error_absolute_and_percent():
    x = np.minimum(T / 5.0, 1.0) * 0.9            # ramps to 0.9 at t = 5 s, then holds
    d = frame(x)
    sse = metrics.steady_state_error(d, window=1.0)
    assert sse["error"] == pytest.approx(-0.1, abs=1e-12)
    assert sse["percent"] == pytest.approx(-10.0, abs=1e-10)
    assert sse["window"] == 1.0
    # The window is the final one: a 7 s window reaches into the ramp (mean over t ≥ 3 s).
    tail = x[T >= 3.0]
    assert metrics.steady_state_error(d, window=7.0)["error"] == pytest.approx(tail.mean() - 1.0)
    # The step is measured from where the cart starts.
    d2 = frame(x + 0.5, x_d=1.5)
    assert metrics.steady_state_error(d2)["percent"] == pytest.approx(-10.0, abs=1e-10)
    assert math.isnan(metrics.steady_state_error(frame(0.0, x_d=0.0))["percent"])
    with pytest.raises(ValueError):
        metrics.steady_state_error(d, window=0.0)


def test_overshoot():
    # Rises to 1.2 at t = 1, back to the target 1 at t = 2: 20 % overshoot.
    x = np.interp(T, [0, 1, 2, 10], [0, 1.2, 1.0, 1.0])
    assert metrics.overshoot(frame(x)) == pytest.approx(20.0, abs=1e-9)
    assert metrics.overshoot(frame(np.minimum(T, 0.8))) == 0.0        # never reaches the target
    # Negative steps: overshoot is beyond the target in the direction of motion.
    assert metrics.overshoot(frame(-x, x_d=-1.0)) == pytest.approx(20.0, abs=1e-9)
    assert math.isnan(metrics.overshoot(frame(0.0, x_d=0.0)))


def test_rise_time():
    x = np.minimum(T / 10.0, 1.0)                  # 10 % at 1 s, 90 % at 9 s
    # Within one sample: the thresholds are crossed between samples.
    assert metrics.rise_time(frame(x)) == pytest.approx(8.0, abs=DT)
    assert metrics.rise_time(frame(x), low=0.0, high=0.5) == pytest.approx(5.0, abs=DT)
    assert math.isnan(metrics.rise_time(frame(0.85 * x)))   # never reaches 90 %
    assert metrics.rise_time(frame(-x, x_d=-1.0)) == pytest.approx(8.0, abs=DT)


def test_settling_time():
    x = 1.0 - np.exp(-T)                           # |e| = e^{−t} ≤ 5 % from t = ln 20
    assert metrics.settling_time(frame(x)) == pytest.approx(math.log(20.0), abs=DT)
    assert metrics.settling_time(frame(x), band=0.01) == pytest.approx(math.log(100.0), abs=DT)
    # Leaving the band late counts: a 10 % excursion at t = 6 s.
    x2 = x.copy()
    x2[600] = 1.1
    assert metrics.settling_time(frame(x2)) == pytest.approx(6.01, abs=1e-9)
    assert math.isnan(metrics.settling_time(frame(0.5 * x)))  # never settles


# -- hunting ---------------------------------------------------------------------------------------

def test_hunting_counts_reversals_and_amplitude_after_arrival():
    # Arrival (half the step) at t = 0.5 s with e < 0; at t = 1 s a square-wave limit cycle of
    # ±2 mm with period 1 s starts on +, switching at 1.0, 1.5, …, 10.0 s: 19 sign changes.
    x = np.where(T < 1.0, T, 1.0 + 0.002 * np.where((T - 1.0) % 1.0 < 0.5, 1.0, -1.0))
    h = metrics.hunting(frame(x))
    assert h["arrived"] is True
    assert h["reversals"] == 19
    # Arrival at 90 % (t = 0.9 s) sees the same 19.
    assert metrics.hunting(frame(x), arrival=0.9)["reversals"] == 19
    assert h["amplitude"] == pytest.approx(0.002, rel=1e-9)


def test_hunting_ignores_sub_micron_chatter():
    # ±0.5 µm alternation every sample is numerical chatter, not hunting (1 µm threshold).
    chatter = 5e-7 * np.where(np.arange(len(T)) % 2 == 0, 1.0, -1.0)
    x = np.where(T < 1.0, T, 1.0 + chatter)
    h = metrics.hunting(frame(x))
    assert h["reversals"] == 0
    assert h["amplitude"] == 0.0   # and no limit cycle


def test_hunting_without_arrival():
    h = metrics.hunting(frame(0.3 * np.minimum(T, 1.0)))
    assert h == {"reversals": 0, "late_reversals": 0, "amplitude": h["amplitude"],
                 "arrived": False}
    assert math.isnan(h["amplitude"])


def test_hunting_counts_an_error_crossing_once():
    # Arrive, overshoot by 1 cm, come back short by 1 cm, settle on the short side: 2 reversals.
    x = np.interp(T, [0, 1, 2, 3, 4, 10], [0, 1.0, 1.01, 0.99, 0.99, 0.99])
    h = metrics.hunting(frame(x))
    assert h["reversals"] == 2
    # A transient that is over before the last half of the record is not a limit cycle.
    assert h["late_reversals"] == 0


def test_late_reversals_see_a_sustained_limit_cycle():
    # The ±2 mm square wave of the first test goes on to the end: the last half after arrival
    # (t ≈ 5.25…10 s) holds the switches at 5.5, 6.0, …, 10.0 s: 10 sign changes.
    x = np.where(T < 1.0, T, 1.0 + 0.002 * np.where((T - 1.0) % 1.0 < 0.5, 1.0, -1.0))
    assert metrics.hunting(frame(x))["late_reversals"] == 10


def test_no_limit_cycle_amplitude_without_late_reversals():
    # A slow approach (C-O-A-L at k1 = 350, notebook 07 §6): arrival at half the step, then the
    # error still shrinks by 4 mm over the last half without changing sign. That range is an
    # approach, not a limit cycle: the amplitude is 0, not 2 mm.
    x = 1.0 - 0.01 * np.exp(-T / 20.0) - np.where(T < 0.5, 1.0 - 2.0 * T, 0.0)
    h = metrics.hunting(frame(x))
    assert h["arrived"] and h["late_reversals"] == 0
    assert np.ptp((x - 1.0)[len(T) // 2:]) > 1e-3
    assert h["amplitude"] == 0.0
    # One late crossing (a slow overshoot that stays) is not a cycle either: it needs out and back.
    x = np.where(T < 1.0, T, 1.0 + 0.002 * np.tanh(T - 7.0))
    h = metrics.hunting(frame(x))
    assert h["late_reversals"] == 1 and h["amplitude"] == 0.0
    # Two late crossings are: the amplitude is half the peak-to-peak error over the last half.
    x = np.where(T < 1.0, T, 1.0 + 0.002 * np.sin(2 * np.pi * (T - 6.0) / 3.0))
    h = metrics.hunting(frame(x))
    assert h["late_reversals"] >= metrics.LIMIT_CYCLE_REVERSALS
    assert h["amplitude"] == pytest.approx(0.002, rel=1e-3)


# -- tracking, stiction at reversals ---------------------------------------------------------------

def test_tracking_error_max_and_rms_over_a_window():
    x_d = 0.1 * np.sin(T)
    e = np.where(T < 2.0, 0.5, 0.01 * np.sin(2 * math.pi * T))   # large before 2 s, sine after
    d = frame(x_d + e, x_d=x_d)
    tr = metrics.tracking_error(d, start=2.0)
    assert tr["max"] == pytest.approx(0.01, rel=1e-6)
    # RMS of a sine over 8 whole periods (801 samples incl. both ends): A/√2 to 1e-3.
    assert tr["rms"] == pytest.approx(0.01 / math.sqrt(2), rel=1e-3)
    assert metrics.tracking_error(d)["max"] == pytest.approx(0.5)
    assert metrics.tracking_error(d, start=0.0, end=1.0)["rms"] == pytest.approx(0.5)


def test_time_stuck_at_reversals():
    v_d = np.cos(T)
    v = v_d.copy()
    v[(T >= 1.0) & (T < 1.5)] = 0.0                # stuck for 0.5 s while the reference moves
    v[(T >= 4.0) & (T < 4.2)] = 1e-4               # below 1 mm/s: stuck too (0.2 s)
    d = frame(np.sin(T), x_d=np.sin(T), v=v, v_d=v_d)
    # Sample counts × δt: 50 + 20 samples.
    assert metrics.time_stuck(d) == pytest.approx(0.7, abs=1e-9)
    assert metrics.time_stuck(d, start=2.0) == pytest.approx(0.2, abs=1e-9)
    assert metrics.time_stuck(d, v_tol=1e-5) == pytest.approx(0.5, abs=1e-9)
    # Zero velocity while the reference is at rest too is not stiction.
    assert metrics.time_stuck(frame(0.0, x_d=0.0, v=0.0, v_d=0.0)) == 0.0


# -- the voltage: saturation, noise, effort --------------------------------------------------------

U_CMD = np.array([0.0, 10.0, 23.8, 23.8125, 23.9, 24.0, 30.0, -23.9, -24.0, -31.0])


def test_saturation_fraction_without_dac():
    t = np.arange(len(U_CMD)) * DT
    d = frame(0.0, u_cmd=U_CMD, t=t)
    # A bare frame: u_max = 24 V, |u_cmd| ≥ 24 counts (24, 30, −24, −31).
    assert metrics.saturation_fraction(d) == pytest.approx(4 / 10)
    ideal = SimulationResult(d, {"cart": Cart(), "sensing": Sensing.ideal()})
    assert metrics.saturation_fraction(ideal) == pytest.approx(4 / 10)
    # The cart's limit is used.
    low = SimulationResult(d, {"cart": Cart(u_max=12.0), "sensing": Sensing.ideal()})
    assert metrics.saturation_fraction(low) == pytest.approx(8 / 10)


def test_saturation_fraction_with_the_dac_top_level():
    # 8-bit mid-tread DAC over ±24 V: top level 127 · 48/256 = 23.8125 V. A request at or above
    # it cannot be output beyond it: 23.8125, 23.9, 24, 30 and their negatives' magnitudes.
    top = 24.0 * (1 - 2.0 ** -7)
    assert top == 23.8125
    assert apply_dac(30.0, 24.0, 8) == pytest.approx(top)         # the apparatus's largest output
    t = np.arange(len(U_CMD)) * DT
    d = frame(0.0, u_cmd=U_CMD, t=t)
    result = SimulationResult(d, {"cart": Cart(), "sensing": Sensing()})
    # Counted: 23.8125, 23.9, 24, 30, −23.9, −24, −31 (|u_cmd| ≥ 23.8125); not 0, 10, 23.8.
    assert metrics.saturation_fraction(result) == pytest.approx(7 / 10)
    # 4 bits: top = 24 (1 − 1/8) = 21 V, so 23.8 now counts as well.
    assert metrics.saturation_fraction(SimulationResult(
        d, {"cart": Cart(), "sensing": Sensing(dac_bits=4)})) == pytest.approx(8 / 10)
    assert metrics.saturation_fraction(SimulationResult(
        frame(0.0, u_cmd=[21.0, 20.9], t=t[:2]), {"cart": Cart(),
                                                  "sensing": Sensing(dac_bits=4)})) == 0.5


def test_voltage_noise_is_rms_of_sample_to_sample_change():
    u = np.where(np.arange(len(T)) % 2 == 0, 1.0, -1.0)      # Δu = ±2 V every sample
    assert metrics.voltage_noise(frame(0.0, u=u)) == pytest.approx(2.0, rel=1e-14)
    # A smooth ramp of 0.01 V per sample after 5 s: RMS Δu 0.01 V from there on.
    u2 = np.where(T < 5.0, u, 0.01 * np.arange(len(T)))
    assert metrics.voltage_noise(frame(0.0, u=u2), start=5.0) == pytest.approx(0.01, rel=1e-9)
    assert math.isnan(metrics.voltage_noise(frame(0.0, u=u), start=11.0))


def test_control_effort():
    effort = metrics.control_effort(frame(0.0, u=3.0))
    assert effort["rms"] == pytest.approx(3.0, rel=1e-14)
    # Σ u² δt over the 1 001 samples (rectangle rule): 9 · 1001 · 0.01.
    assert effort["integral_u2"] == pytest.approx(9.0 * 1001 * DT, rel=1e-12)
    u = np.sin(2 * math.pi * T)
    assert metrics.control_effort(frame(0.0, u=u))["rms"] == pytest.approx(1 / math.sqrt(2),
                                                                          rel=1e-3)


def test_summary_collects_the_regulator_metrics():
    x = np.interp(T, [0, 1, 2, 10], [0, 1.2, 0.9, 0.9])
    s = metrics.summary(frame(x))
    assert s["ss_error_m"] == pytest.approx(-0.1)
    assert s["overshoot_pct"] == pytest.approx(20.0)
    assert set(s) == {"ss_error_m", "ss_error_pct", "overshoot_pct", "rise_time_s",
                      "settling_time_s", "reversals", "limit_cycle_m", "saturation",
                      "du_rms_V", "u_rms_V"}


def test_metrics_accept_a_simulation_result_or_its_frame():
    d = frame(np.minimum(T, 0.9))
    result = SimulationResult(d, {})
    assert metrics.steady_state_error(result) == metrics.steady_state_error(d)
    assert metrics.step_size(result) == 1.0


# -- time to reach, break-away, tracking lag (moved from the studies of notebooks 06–07) ---------

def test_time_to_reach_counts_the_time_stuck_before_break_away():
    t = np.linspace(0, 1, 11)
    still = pd.DataFrame({"t": t, "x_d": 1.0, "x": [0, .6, .9, .95, .99, .999, 1, 1, 1, 1, 1]})
    assert metrics.time_to_reach(still) == pytest.approx(0.2)          # x = 0.9 at t = 0.2
    assert metrics.time_to_reach(still, fraction=0.99) == pytest.approx(0.4)
    # Stuck for 3 s, then a ramp: rise time 10→90 % is 0.8 s but reaching 90 % takes 3.9 s.
    x = np.clip(T - 3.0, 0.0, 1.0)
    d = frame(x)
    # Within one sample (1.5 DT: 3.9 − 3 rounds below 0.9, so the crossing is the next sample).
    assert metrics.time_to_reach(d) == pytest.approx(3.9, abs=1.5 * DT)
    assert metrics.rise_time(d) == pytest.approx(0.8, abs=1.5 * DT)
    assert math.isnan(metrics.time_to_reach(frame(0.5 * x)))           # never covers 90 %
    assert math.isnan(metrics.time_to_reach(frame(0.0, x_d=0.0)))      # no step
    # From where the cart starts: a step from 0.2 m to 1 m covers 90 % at x = 0.92 m.
    assert metrics.time_to_reach(frame(0.2 + 0.8 * np.clip(T / 8, 0, 1))) == \
        pytest.approx(7.2, abs=1.5 * DT)


def test_breakaway_time_is_the_first_change_of_the_measured_position():
    d = frame(0.0).assign(x_meas=np.where(T >= 2.5, 4.54e-5, 0.0))
    assert metrics.breakaway_time(d) == pytest.approx(2.5)
    assert math.isnan(metrics.breakaway_time(d.assign(x_meas=0.0)))    # never moves
    # Relative to the first sample, not to zero.
    assert metrics.breakaway_time(d.assign(x_meas=d.x_meas + 1.0)) == pytest.approx(2.5)


def test_tracking_lag_recovers_a_known_delay():
    from frictionlib.references import Sine

    ref = Sine(0.1, 1.0)
    t = np.round(np.arange(0, 8001) * 1e-3, 10)                       # 0 … 8 s at 1 kHz
    for lag in (0.0, 0.137, 0.5):
        x = ref.evaluate(t - lag)[0]
        run = SimulationResult(pd.DataFrame({"t": t, "x": x, "x_d": ref.evaluate(t)[0]}),
                               {"reference": ref})
        # Exact on the 1 ms grid: x(t) = x_d(t − τ) with τ a multiple of 1 ms.
        assert metrics.tracking_lag(run) == pytest.approx(lag, abs=1e-9)
    # The search stops at max_lag: a 0.5 s lag searched up to 0.2 s ends at the bound.
    assert metrics.tracking_lag(run, max_lag=0.2) == pytest.approx(0.2, abs=1e-9)


# -- the Lyapunov function of Theorem 7.2 (moved from studies.new_controller) ---------------------

def test_lyapunov_function_matches_its_definition():
    result = simulate(DynamicFeedback.from_poles(-10 + 10j), Step(0.01), 0.2, 5000,
                      sensing=Sensing.ideal())
    U = metrics.lyapunov_function(result)
    d = result.data.iloc[100]
    P = lyapunov_P(*dynamic_feedback_gains(-10 + 10j))     # h = 20, l = 0.1, m = 2 kg
    e = np.array([d.x - d.x_d, d.v - d.v_d])
    expected = e @ P @ e + 1e9 * (d.z - d.z_hat) ** 2 / 2
    assert U.U.iloc[100] == pytest.approx(expected, rel=1e-12)  # same arithmetic, rounding only


def test_lyapunov_function_needs_the_new_controller():
    result = simulate(PD.from_poles(-4 + 4j), Step(0.01), 0.1, 250)
    with pytest.raises(ValueError, match="DynamicFeedback"):
        metrics.lyapunov_function(result)


def test_largest_rise():
    assert metrics.largest_rise([3, 2, 2, 1]) == 0.0
    assert metrics.largest_rise([3, 1, 2, 0]) == 1.0
    with pytest.raises(ValueError):
        metrics.largest_rise([])


# -- velocity estimate, ẑ through reversals, composite paths (moved from studies/) ---------------

def test_velocity_error_in_a_window_and_for_a_blown_up_estimate():
    d = pd.DataFrame({"t": [0.0, 0.5, 1.0, 1.5], "v": [0.0, 0.1, 0.1, 0.2],
                      "v_est": [0.0, 0.13, 0.06, 0.2]})
    err = metrics.velocity_error(d, start=0.5, end=1.0)
    # errors +0.03 and −0.04 m/s: rms 0.035355…, peak 0.04, over the rms of v (0.1)
    assert err["rms"] == pytest.approx(math.sqrt((0.03 ** 2 + 0.04 ** 2) / 2), rel=1e-12)
    assert err["peak"] == pytest.approx(0.04) and err["finite"]
    assert err["rms_relative"] == pytest.approx(err["rms"] / 0.1, rel=1e-12)
    d.loc[2, "v_est"] = 1e9                     # an unstable filter's estimate
    assert metrics.velocity_error(d) == dict(rms=math.inf, peak=math.inf,
                                             rms_relative=math.inf, finite=False)


def test_zhat_sign_changes_skip_zeros_and_start():
    d = pd.DataFrame({"t": [0.0, 1.0, 2.0, 3.0, 4.0], "v": [0.1, 0.0, -0.1, -0.1, 0.1],
                      "z_hat": [2e-5, 0.0, -2e-5, -1e-5, 2e-5]})
    out = metrics.zhat_sign_changes(d)
    assert (out["z_hat"], out["v"]) == (2, 2)
    assert out["total_variation"] == pytest.approx(2e-5 + 2e-5 + 1e-5 + 3e-5)
    assert metrics.zhat_sign_changes(d, start=2.0)["z_hat"] == 1


def test_segment_errors_one_rms_per_piece_of_a_composite_path():
    r = simulate(PD.from_poles(-10 + 10j), thesis_composite_path(), 14.283, 250)
    seg = metrics.segment_errors(r)
    assert list(seg.index) == ["Hold from 0 s", "Ramp from 4 s", "Sine from 8 s"]
    assert np.all(np.isfinite(seg)) and (seg > 0).all()
    with pytest.raises(ValueError, match="Composite"):
        metrics.segment_errors(simulate(PD.from_poles(-10 + 10j), Step(0.01), 0.5, 250))
