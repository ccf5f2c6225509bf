"""Tests of frictionlib.simulate: the sampled-data loop, batches, divergence, the special runs."""

import math
import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frictionlib import friction as fr
from frictionlib.params import Cart, DirectionalLuGre, LuGre, Sensing
from frictionlib.plant import Plant
from frictionlib.references import Sine, Step, thesis_composite_path
from frictionlib.sensing import apply_dac, dac_levels
from frictionlib.simulation import (
    COLUMNS,
    OpenLoop,
    SimulationError,
    SimulationResult,
    simulate,
    simulate_batch,
    simulate_imposed_velocity,
    simulate_open_loop,
    simulate_spring_pull,
)

K = 0.667
Z_MAX = LuGre().z_max
RES = Sensing().resolution
HYPOTHESIS = settings(max_examples=20, derandomize=True, deadline=None, database=None)


# -- controllers as a learner writes them in a notebook cell --------------------------------------

class PD:
    """K u = −k1 e − k2 ė with e = x − x_d."""

    def __init__(self, k1=64.0, k2=11.4):
        self.k1, self.k2 = k1, k2

    def reset(self, dt):
        self.dt = dt

    def update(self, t, x_meas, v_est, ref):
        return (-self.k1 * (x_meas - ref.x) - self.k2 * (v_est - ref.v)) / K


class RecordingPD(PD):
    """PD that also keeps what it saw, and exposes a (fake) observer state z_hat."""

    def reset(self, dt):
        super().reset(dt)
        self.seen = []
        self.z_hat = 0.0

    def update(self, t, x_meas, v_est, ref):
        self.seen.append((t, x_meas, v_est, ref.x, ref.v, ref.a))
        self.z_hat = 1e-6 * len(self.seen)
        return super().update(t, x_meas, v_est, ref)


class ModelAware(PD):
    """A controller without its own model: simulate() hands it one through bind_model."""

    def bind_model(self, friction, cart):
        self.bound = (friction, cart)


class Returns:
    def __init__(self, value, after=0.5):
        self.value, self.after = value, after

    def reset(self, dt):
        pass

    def update(self, t, x_meas, v_est, ref):
        return self.value if t >= self.after else 0.0


# -- the record -----------------------------------------------------------------------------------

REQUIRED = ["t", "x", "v", "z", "F", "u", "x_d", "v_d", "x_meas", "v_est", "z_hat"]


def test_dataframe_columns_and_one_row_per_sample():
    res = simulate(PD(), Step(0.1), 1.0, 250.0)
    assert isinstance(res, SimulationResult)
    data = res.data
    assert isinstance(data, pd.DataFrame)
    assert list(data.columns) == list(COLUMNS)
    assert set(REQUIRED) <= set(data.columns)
    # Samples at t_k = k/f_s for k = 0 … 250.
    assert len(data) == 251
    np.testing.assert_allclose(data["t"], np.arange(251) / 250.0, rtol=0, atol=1e-15)
    assert data.drop(columns="z_hat").notna().all().all()
    # No observer: z_hat is NaN throughout.
    assert data["z_hat"].isna().all()
    # Settings that produced it.
    s = res.settings
    assert s["duration"] == 1.0 and s["sample_rate"] == 250.0
    assert s["sensing"] == Sensing.ideal() and s["friction"] == LuGre() and s["cart"] == Cart()
    assert s["plant_friction"] == LuGre()
    assert "250" in repr(res)


def test_record_contents_are_consistent():
    data = simulate(PD(), Step(0.1), 1.0, 250.0).data
    # Ideal sensing: the controller sees the exact state.
    np.testing.assert_array_equal(data["x_meas"], data["x"])
    np.testing.assert_array_equal(data["v_est"], data["v"])
    np.testing.assert_array_equal(data["x_d"], 0.1)
    np.testing.assert_array_equal(data["v_d"], 0.0)
    # F is the LuGre force of the recorded state, u the saturated command.
    np.testing.assert_allclose(data["F"], fr.lugre_force(LuGre(), data["z"], data["v"]),
                               rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(data["u"], np.clip(data["u_cmd"], -24.0, 24.0))
    # PD law on the record itself.
    np.testing.assert_allclose(data["u_cmd"],
                               (-64 * (data["x"] - 0.1) - 11.4 * data["v"]) / K, rtol=1e-14)


def test_learner_controller_sees_the_documented_interface():
    ctrl = RecordingPD()
    data = simulate(ctrl, Sine(0.05, 2.0), 0.5, 200.0).data
    seen = np.array(ctrl.seen)
    assert ctrl.dt == pytest.approx(1 / 200.0)
    assert len(seen) == len(data)
    np.testing.assert_allclose(seen[:, 0], data["t"], atol=1e-15)
    np.testing.assert_array_equal(seen[:, 1], data["x_meas"])
    np.testing.assert_array_equal(seen[:, 2], data["v_est"])
    t = data["t"].to_numpy()
    np.testing.assert_allclose(seen[:, 3], 0.05 * np.sin(2 * t), atol=1e-15)
    np.testing.assert_allclose(seen[:, 4], 0.1 * np.cos(2 * t), atol=1e-15)
    np.testing.assert_allclose(seen[:, 5], -0.2 * np.sin(2 * t), atol=1e-15)
    # The z_hat attribute is recorded after each update.
    np.testing.assert_allclose(data["z_hat"], 1e-6 * np.arange(1, len(data) + 1), rtol=1e-14)


def test_bind_model_gets_the_model_not_the_plant():
    model, plant = LuGre(), LuGre().scaled(0.8)
    ctrl = ModelAware()
    res = simulate(ctrl, Step(0.05), 0.2, 250.0, friction=model, plant_friction=plant)
    assert ctrl.bound == (model, Cart())
    assert res.settings["friction"] == model and res.settings["plant_friction"] == plant


def test_plant_friction_differs_from_the_model():
    model, plant = LuGre(), LuGre().scaled(0.7)
    mismatched = simulate(PD(), Step(0.1), 2.0, 250.0, friction=model, plant_friction=plant).data
    # A PD does not use the model: the run is that of a plant with the plant's friction ...
    same = simulate(PD(), Step(0.1), 2.0, 250.0, friction=plant).data
    pd.testing.assert_frame_equal(mismatched, same)
    # ... and not that of the model's friction (the sticking offset differs by millimetres).
    nominal = simulate(PD(), Step(0.1), 2.0, 250.0, friction=model).data
    assert abs(nominal["x"].iloc[-1] - mismatched["x"].iloc[-1]) > 1e-3
    # F is the plant's friction force.
    np.testing.assert_allclose(mismatched["F"],
                               fr.lugre_force(plant, mismatched["z"], mismatched["v"]),
                               rtol=1e-14, atol=1e-14)


def test_zero_order_hold_equals_the_plant_loop():
    # A step of 24 V at t = 0.3 s, sampled at 100 Hz: the loop must apply u(t_k) over [t_k, t_k+1).
    voltage = lambda t: 24.0 if t >= 0.3 - 1e-12 else 0.0          # noqa: E731
    data = simulate_open_loop(voltage, 1.0, 100.0).data
    plant = Plant()
    state = (0.0, 0.0, 0.0)
    for k in range(100):
        assert (data["x"].iloc[k], data["v"].iloc[k], data["z"].iloc[k]) == state
        state = plant.step(*state, K * voltage(k / 100.0), 0.01)
    assert data["v"].iloc[30] == 0.0 and data["v"].iloc[31] > 0.0
    np.testing.assert_array_equal(data["x_d"], 0.0)


def test_open_loop_ramp_breaks_away_when_the_drive_exceeds_static_friction():
    # Figs. 5.2–5.4: u = 2t, K u = Fs at t = 2.15/(2·0.667) = 1.61 s.
    data = simulate_open_loop(lambda t: 2 * t, 3.0, 250.0).data
    before = data[data["t"] < 1.4]
    after = data[data["t"] > 2.0]
    # Presliding only: of the order of Fs/σ0 = 21.5 µm.
    assert before["x"].abs().max() < 3 * Z_MAX
    assert (after["v"] > 0.01).all()
    np.testing.assert_allclose(data["u"], 2 * data["t"], rtol=1e-15)


def test_external_force_is_held_over_the_period():
    # A constant 5 N pull (> Fs) with u = 0 glides like u = 5/K volts.
    pulled = simulate(OpenLoop(lambda t: 0.0), None, 1.0, 250.0,
                      external_force=lambda t, x, v: 5.0).data
    driven = simulate_open_loop(lambda t: 5.0 / K, 1.0, 250.0).data
    np.testing.assert_allclose(pulled["x"], driven["x"], rtol=1e-12, atol=1e-15)


# -- quantised sensing in the loop ----------------------------------------------------------------

@pytest.mark.parametrize("phase", [0.0, 0.4])
def test_quantised_record(phase):
    s = Sensing.quantised(velocity_every=5, filter_a=None, encoder_phase=phase)
    data = simulate(PD(676.0, 47.4), Step(0.1), 1.0, 1000.0, sensing=s).data
    err = (data["x"] - data["x_meas"]).to_numpy()
    # Within one count, shifted by the phase: −φ·res ≤ x − x_meas < (1 − φ)·res (+ rounding).
    slack = 1e-15
    assert err.min() >= -phase * RES - slack and err.max() < (1 - phase) * RES + slack
    counts = data["x_meas"].to_numpy() / RES
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    # Applied voltages are DAC levels within ±24 V.
    assert np.isin(data["u"], dac_levels(24.0, 8)).all()
    np.testing.assert_array_equal(data["u"], apply_dac(data["u_cmd"].to_numpy(), 24.0, 8))
    assert data["u"].max() <= 24.0 and data["u"].min() >= -24.0
    # Velocity estimate recomputed every 5 cycles, held in between, = Δx_meas/(5 δt).
    v_est, x_meas = data["v_est"].to_numpy(), data["x_meas"].to_numpy()
    for k in range(1, len(data)):
        if k % 5:
            assert v_est[k] == v_est[k - 1]
        else:
            assert v_est[k] == pytest.approx((x_meas[k] - x_meas[k - 5]) / 5e-3, rel=1e-12,
                                             abs=1e-12)
    # The cart gets to the target within a few counts.
    assert abs(data["x"].iloc[-1] - 0.1) < 0.01


# -- errors ---------------------------------------------------------------------------------------

def test_controller_returning_nan_raises_naming_the_time():
    with pytest.raises(SimulationError) as excinfo:
        simulate(Returns(math.nan, after=0.5), Step(0.1), 1.0, 250.0)
    text = str(excinfo.value)
    assert "t = 0.5 s" in text and "nan" in text
    assert "x = " in text and "v = " in text and "z = " in text


def test_controller_returning_inf_raises():
    with pytest.raises(SimulationError, match=r"t = 0\.2 s"):
        simulate(Returns(math.inf, after=0.2), None, 1.0, 250.0)


def _assert_names_time_and_state(excinfo, duration):
    text = str(excinfo.value)
    match = re.search(r"t = ([0-9.e+-]+) s", text)
    assert match, text
    assert 0 < float(match.group(1)) <= duration
    for name in ("x = ", "v = ", "z = "):
        assert name in text, text
    assert "nan" not in text.lower(), text


def test_positive_feedback_diverges_with_an_error_not_nan():
    # PD with huge negative gains: the cart runs away at the 24 V limit (≈ 3 m/s) and leaves the
    # |x| < 5 m bound after about 2 s.
    with pytest.raises(SimulationError) as excinfo:
        simulate(PD(-5000.0, -100.0), Step(0.1), 10.0, 250.0)
    _assert_names_time_and_state(excinfo, 10.0)


def test_unsaturated_instability_diverges_with_an_error_not_nan():
    # Without a voltage limit the positive feedback grows like e^{√(k1/m) t} = e^{500 t}.
    cart = Cart(u_max=1e200)
    with pytest.raises(SimulationError) as excinfo:
        simulate(PD(-5e5, 0.0), Step(0.1), 5.0, 250.0, cart=cart)
    _assert_names_time_and_state(excinfo, 5.0)


def test_batch_divergence_names_the_scenario():
    with pytest.raises(SimulationError, match="scenario 1"):
        simulate_batch([PD(), PD(-5000.0, -100.0)], Step(0.1), 3.0, 250.0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(duration=0.0), "duration"), (dict(duration=math.nan), "duration"),
    (dict(sample_rate=-1.0), "sample_rate"), (dict(duration=1e-4), "no sample"),
    (dict(sensing="ideal"), "sensing"), (dict(friction="LuGre"), "friction"),
    (dict(cart=2.0), "cart"), (dict(plant_friction=1), "plant_friction"),
])
def test_argument_validation(kwargs, match):
    args = dict(controller=PD(), reference=Step(0.1), duration=1.0, sample_rate=250.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate(**args)


def test_controller_without_update_is_rejected():
    class NoUpdate:
        def reset(self, dt):
            pass

    with pytest.raises(ValueError, match="update"):
        simulate(NoUpdate(), None, 1.0, 250.0)


# -- batch = N single runs ------------------------------------------------------------------------

FRICTIONS = [LuGre(), LuGre().scaled(1.3), DirectionalLuGre(LuGre(), LuGre(Fc=1.5, Fs=1.8,
                                                                       sigma2=3.0))]
GAINS = [(64.0, 11.4), (676.0, 47.4), (40.0, 3.4)]


def _assert_batch_equals_singles(batch, singles):
    # The learner's controllers of this file run in the Python loop, one scenario after the
    # other, so each record is simulate()'s for the same pieces bit for bit (no tolerance).
    # Built-in controllers run in the compiled kernel: tests/test_engine.py checks those.
    assert len(batch) == len(singles)
    for b, s in zip(batch, singles):
        assert b.settings["engine"] == s.settings["engine"] == "python"
        pd.testing.assert_frame_equal(b.data, s.data, check_exact=True)


@pytest.mark.parametrize("kind", ["ideal", "quantised"])
def test_batch_equals_single_runs(kind):
    if kind == "ideal":
        sensings = Sensing.ideal()
        single_sensing = [Sensing.ideal()] * 3
    else:
        single_sensing = [Sensing.quantised(velocity_every=2, filter_a=80.0, encoder_phase=p)
                          for p in (0.0, 0.37, 0.81)]
        sensings = single_sensing
    batch = simulate_batch([PD(*g) for g in GAINS], Step(0.1), 1.5, 250.0, sensing=sensings,
                           plant_friction=FRICTIONS)
    singles = [simulate(PD(*g), Step(0.1), 1.5, 250.0, sensing=s, plant_friction=f)
               for g, s, f in zip(GAINS, single_sensing, FRICTIONS)]
    _assert_batch_equals_singles(batch, singles)
    for i, b in enumerate(batch):
        assert b.settings["batch_index"] == i and b.settings["plant_friction"] == FRICTIONS[i]


def test_batch_same_controller_different_phases_spread():
    # Same PD, phases 0, ¼, ½, ¾: the runs differ (the thesis's spread over encoder phases) and
    # each equals its single run.
    sens = [Sensing.quantised(encoder_phase=p) for p in (0.0, 0.25, 0.5, 0.75)]
    batch = simulate_batch([PD(676.0, 47.4) for _ in sens], Step(0.01), 1.0, 250.0, sensing=sens)
    singles = [simulate(PD(676.0, 47.4), Step(0.01), 1.0, 250.0, sensing=s) for s in sens]
    _assert_batch_equals_singles(batch, singles)
    finals = {round(b.data["x"].iloc[-1], 9) for b in batch}
    assert len(finals) > 1


def test_batch_records_z_hat_of_learner_controllers():
    # RecordingPD creates z_hat in reset(), as a learner would: the batch must see it like
    # simulate() does (it checks after reset).
    batch = simulate_batch([RecordingPD(), RecordingPD()], Step(0.1), 0.2, 250.0)
    single = simulate(RecordingPD(), Step(0.1), 0.2, 250.0)
    _assert_batch_equals_singles(batch, [single, single])
    for b in batch:
        np.testing.assert_allclose(b.data["z_hat"], 1e-6 * np.arange(1, len(b.data) + 1))
    # Mixed list: each scenario's z_hat is that of its single run (NaN for the plain PD).
    mixed = simulate_batch([RecordingPD(), PD()], Step(0.1), 0.2, 250.0)
    _assert_batch_equals_singles(mixed, [single, simulate(PD(), Step(0.1), 0.2, 250.0)])
    assert mixed[1].data["z_hat"].isna().all()


def test_batch_validation():
    with pytest.raises(ValueError, match="no controllers"):
        simulate_batch([], Step(0.1), 1.0, 250.0)
    # Sensings may differ in anything (issue 18): each scenario equals its single run.
    sensings = [Sensing(velocity_every=1), Sensing(velocity_every=2, filter_a=50.0)]
    _assert_batch_equals_singles(
        simulate_batch([PD(), PD()], Step(0.1), 1.0, 250.0, sensing=sensings),
        [simulate(PD(), Step(0.1), 1.0, 250.0, sensing=s) for s in sensings])
    with pytest.raises(ValueError, match="plant friction"):
        simulate_batch([PD(), PD()], Step(0.1), 1.0, 250.0, plant_friction=[LuGre()])


# -- imposed velocity: Properties 1 and 2, the steady-state curve ---------------------------------

def _velocity_profile(amps, omegas, phases):
    def v(t):
        t = np.asarray(t, dtype=float)
        return sum(a * np.sin(w * t + p) for a, w, p in zip(amps, omegas, phases))
    return v


PROFILE = dict(amps=st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=3),
               omegas=st.lists(st.floats(0.5, 30.0), min_size=3, max_size=3),
               phases=st.lists(st.floats(0.0, 2 * math.pi), min_size=3, max_size=3),
               z0_fraction=st.floats(-2.0, 2.0))


@HYPOTHESIS
@given(**PROFILE)
def test_property_one_imposed_velocity(amps, omegas, phases, z0_fraction):
    """|z(t)| ≤ max(|z(0)|, Fs/σ0) for random bounded velocities (Property 1)."""
    z0 = z0_fraction * Z_MAX
    data = simulate_imposed_velocity(_velocity_profile(amps, omegas, phases), 1.0, 10000.0,
                                     z0=z0)
    bound = max(abs(z0), Z_MAX)
    # Each step is a convex combination of z and z_ss (|z_ss| = g ≤ Fs/σ0): rounding only.
    assert data["z"].abs().max() <= bound * (1 + 1e-12)
    assert np.isfinite(data.to_numpy()).all()


@HYPOTHESIS
@given(**PROFILE)
def test_property_two_passivity(amps, omegas, phases, z0_fraction):
    """∫ v z dt ≥ V(t) − V(0) with V = z²/2 (Property 2), at every sample."""
    scale = 0.05 / max(1e-9, sum(abs(a) for a in amps))     # |v| ≤ 0.05 m/s (see tolerance)
    amps = [a * min(1.0, scale) for a in amps]
    z0 = z0_fraction * Z_MAX
    rate = 1e5
    velocity = _velocity_profile(amps, omegas, phases)
    data = simulate_imposed_velocity(velocity, 1.0, rate, z0=z0)
    z = data["z"].to_numpy()
    h = 1.0 / rate
    # The scheme holds v at each step's midpoint value (simulate_imposed_velocity), so the
    # supply it delivers is v_mid ∫ z dt per step: with V = z²/2, ΔV = v_mid ∫ z dt − ∫ p z² dt
    # exactly. (The samples' own v would add the error of sampling v, not of the scheme: at a
    # start where v is small and changing fast, e.g. v = −0.05 sin t + 0.0008 sin(t + 1), it
    # was 2.3e-4 relative on the first step.)
    v_mid = np.asarray(velocity(data["t"].to_numpy()[:-1] + 0.5 * h), dtype=float)
    step_z = 0.5 * h * (z[1:] + z[:-1])
    supply = np.concatenate([[0.0], np.cumsum(v_mid * step_z)])
    scale_int = np.concatenate([[0.0], np.cumsum(np.abs(v_mid) * 0.5 * h
                                                 * (np.abs(z[1:]) + np.abs(z[:-1])))])
    stored = 0.5 * z ** 2 - 0.5 * z0 ** 2
    # Tolerance: the trapezoid rule on z, whose fastest part decays like e^{-p t}, errs by
    # (p h)²/12 relative per step; p ≤ 0.05·σ0/Fc = 2500 1/s and h = 1e-5 s give 5.2e-5, hence
    # 1e-4 of ∫|v_mid z| dt, plus 1e-22 m² for rounding of z² ≈ 4.6e-10 m².
    tol = 1e-4 * scale_int + 1e-22
    assert np.all(supply - stored >= -tol), (supply - stored + tol).min()


def test_property_two_gap_is_the_dissipation():
    # Stronger: supply − stored = ∫ p z² dt ≥ 0, checked on one slow sinusoid.
    rate = 1e5
    vel = lambda t: 0.02 * np.sin(3 * np.asarray(t))          # noqa: E731
    data = simulate_imposed_velocity(vel, 2.0, rate)
    v, z = data["v"].to_numpy(), data["z"].to_numpy()
    h = 1 / rate
    trap = lambda y: np.sum(0.5 * h * (y[1:] + y[:-1]))      # noqa: E731
    supply = trap(v * z)
    stored = 0.5 * z[-1] ** 2
    dissipated = trap(np.asarray(fr.lugre_p(LuGre(), v)) * z ** 2)
    assert dissipated > 0
    # Same trapezoid error budget as above (5e-5 relative per step), 1e-4 relative.
    assert supply - stored == pytest.approx(dissipated, rel=1e-4)


@settings(max_examples=25, derandomize=True, deadline=None, database=None)
@given(speed=st.floats(1e-3, 1.0), sign=st.sampled_from([-1.0, 1.0]),
       z0_fraction=st.floats(-1.0, 1.0))
def test_constant_velocity_settles_on_the_steady_state_curve(speed, sign, z0_fraction):
    v = sign * speed
    data = simulate_imposed_velocity(lambda t: np.full_like(np.asarray(t, float), v), 0.5,
                                     10000.0, z0=z0_fraction * Z_MAX)
    # p ≥ 1e-3·σ0/Fs = 46.5 1/s: after 0.5 s the transient is e^{-23} ≈ 1e-10 of ≤ 2 Fs/σ0,
    # i.e. ≤ 5e-15 m of z and ≤ 5e-10 N of force (σ0 + σ1 p ≤ 2.5e7 N/m only where p is large
    # and the transient long gone).
    assert data["z"].iloc[-1] == pytest.approx(float(fr.lugre_z_ss(LuGre(), v)), rel=1e-9)
    assert data["F"].iloc[-1] == pytest.approx(float(fr.steady_state_friction(LuGre(), v)),
                                               abs=1e-8)


def test_imposed_velocity_frictional_memory():
    # Fig. 5.9: under a velocity varying quickly in the Stribeck range the friction lags the
    # steady-state curve — higher while accelerating than while decelerating at the same speed.
    vel = lambda t: 0.0025 * (1.0 + 0.9 * np.sin(25.0 * np.asarray(t)))   # noqa: E731
    data = simulate_imposed_velocity(vel, 2.0, 20000.0)
    last = data[data["t"] > 2.0 - 2 * math.pi / 25]
    v, f = last["v"].to_numpy(), last["F"].to_numpy()
    dv = np.gradient(v)
    target = 0.0025
    up = f[(np.abs(v - target) < 5e-5) & (dv > 0)]
    down = f[(np.abs(v - target) < 5e-5) & (dv < 0)]
    assert len(up) and len(down)
    assert up.mean() > down.mean() + 1e-3
    # Slowly, the same profile follows the steady-state curve (quasi-static).
    slow = simulate_imposed_velocity(lambda t: 0.0025 * (1 + 0.9 * np.sin(0.05 * np.asarray(t))),
                                     20.0, 1000.0)
    tail = slow[slow["t"] > 5.0]
    # Lag ≈ v̇/p: |dF| ≲ (σ0 − σ1 p)·g·(v̇/v)/p ≪ 1e-3 N at ω = 0.05 rad/s.
    np.testing.assert_allclose(tail["F"], fr.steady_state_friction(LuGre(), tail["v"]), atol=1e-3)


def test_imposed_zero_velocity_keeps_the_deflection():
    data = simulate_imposed_velocity(lambda t: np.zeros_like(np.asarray(t, float)), 0.1, 1000.0,
                                     z0=1.5e-5)
    np.testing.assert_array_equal(data["z"], 1.5e-5)
    np.testing.assert_allclose(data["F"], 1.5, rtol=1e-14)
    assert list(data.columns) == ["t", "v", "z", "F"]


def test_imposed_velocity_is_stable_at_any_step():
    # 1 m/s at 250 Hz: p·h ≈ 200; the exact exponential update lands on z_ss.
    data = simulate_imposed_velocity(lambda t: np.ones_like(np.asarray(t, float)), 0.1, 250.0)
    assert np.abs(data["z"]).max() <= Z_MAX
    assert data["z"].iloc[-1] == pytest.approx(float(fr.lugre_z_ss(LuGre(), 1.0)), rel=1e-12)


# -- spring pull: stick-slip (fig. 5.10) ----------------------------------------------------------

@pytest.fixture(scope="module")
def spring_pull():
    return simulate_spring_pull(stiffness=20.0, pull_rate=0.01, duration=30.0, sample_rate=1000.0)


def test_spring_pull_columns(spring_pull):
    assert list(spring_pull.columns) == ["t", "x", "v", "z", "F", "y", "spring_force"]
    assert len(spring_pull) == 30001
    np.testing.assert_allclose(spring_pull["y"], 0.01 * spring_pull["t"], rtol=1e-15)
    np.testing.assert_allclose(spring_pull["spring_force"],
                               20.0 * (spring_pull["y"] - spring_pull["x"]), rtol=1e-12)


def test_spring_pull_shows_stick_slip(spring_pull):
    t = spring_pull["t"].to_numpy()
    v = spring_pull["v"].to_numpy()
    # Stick: |v| below 0.1 mm/s (1 % of the pull rate; presliding creep only). Slip: above.
    stuck = np.abs(v) < 1e-4
    changes = np.flatnonzero(np.diff(stuck.astype(int))) + 1
    phases = np.split(stuck, changes)
    kinds = [bool(p[0]) for p in phases]
    # Alternating stick and slip phases over 30 s: at least 5 of each (measured: 9 and 8).
    assert kinds[0] is True                         # starts stuck until the spring exceeds Fs
    assert sum(kinds) >= 5 and sum(not k for k in kinds) >= 5
    assert all(a != b for a, b in zip(kinds, kinds[1:]))
    # The first break-away happens once the spring force reaches about Fs = 2.15 N.
    first = t[changes[0]]
    f_break = spring_pull["spring_force"].iloc[changes[0]]
    assert 2.0 < f_break < 2.3 and 10.0 < first < 11.5
    # While slipping the cart overtakes the pulled end (peak speed > pull rate), then sticks.
    assert v.max() > 0.015
    # Stick phases after the first last a real time (> 0.1 s) — not numerical chatter.
    stick_lengths = [len(p) / 1000.0 for p, k in zip(phases, kinds) if k][1:-1]
    assert min(stick_lengths) > 0.1
    # Bristles within the Property 1 bound throughout (1e-4 relative: integrator truncation).
    assert spring_pull["z"].abs().max() <= Z_MAX * (1 + 1e-4)


def test_spring_pull_validation():
    with pytest.raises(ValueError, match="stiffness"):
        simulate_spring_pull(stiffness=0.0)
    with pytest.raises(ValueError, match="pull_rate"):
        simulate_spring_pull(pull_rate=math.nan)


def test_open_loop_validation():
    with pytest.raises(ValueError, match="voltage"):
        OpenLoop(3.0)


def test_composite_reference_in_the_loop():
    data = simulate(PD(676.0, 47.4), thesis_composite_path(), 9.0, 250.0).data
    jumps = np.flatnonzero(np.abs(np.diff(data["x_d"])) > 1e-3)
    np.testing.assert_allclose(data["t"].to_numpy()[jumps + 1], [4.0, 8.0], atol=1e-9)


def test_custom_plant_hook():
    # simulate(plant=...) replaces the integrator by anything with step(x, v, z, f, dt).
    class Counting:
        def __init__(self):
            self.inner, self.calls = Plant(), 0

        def step(self, x, v, z, f, dt):
            self.calls += 1
            return self.inner.step(x, v, z, f, dt)

    plant = Counting()
    hooked = simulate(PD(), Step(0.1), 0.4, 250.0, plant=plant).data
    plain = simulate(PD(), Step(0.1), 0.4, 250.0).data
    assert plant.calls == 100
    pd.testing.assert_frame_equal(hooked, plain)


def test_batch_record_every_keeps_every_nth_sample():
    controllers = [PD(*g) for g in GAINS]
    full = simulate_batch(controllers, Step(0.1), 1.0, 250.0)
    thinned = simulate_batch([PD(*g) for g in GAINS], Step(0.1), 1.0, 250.0, record_every=5)
    for f, t in zip(full, thinned):
        expected = f.data.iloc[::5].reset_index(drop=True)
        # The same loop runs every sample; only the record is thinned, so rows are identical.
        pd.testing.assert_frame_equal(t.data, expected, check_exact=True)
        assert t.settings["record_every"] == 5
    with pytest.raises(ValueError, match="record_every"):
        simulate_batch([PD(*GAINS[0])], Step(0.1), 1.0, 250.0, record_every=0)


def test_open_loop_takes_a_voltage_s_own_played_and_both_engines_agree():
    # A voltage with a vectorised played(times) (a replayed record) is asked once, not once
    # per sample, and the run is the run of the same voltage called sample by sample.
    class Table:
        calls = 0

        def __call__(self, t):
            return 2.0 * np.sin(3.0 * t)

        def played(self, times):
            Table.calls += 1
            return 2.0 * np.sin(3.0 * times)

    from frictionlib.simulation import kernel

    if not kernel.available():
        pytest.skip("numba hidden (test_engine's run without it): the compiled engine is "
                    "what asks a voltage for played()")
    table = Table()
    compiled = simulate(OpenLoop(table), None, 0.2, 1000.0, engine="compiled")
    assert Table.calls == 1
    loop = simulate(OpenLoop(lambda t: 2.0 * np.sin(3.0 * t)), None, 0.2, 1000.0,
                       engine="python")
    # both engines do the same arithmetic: tests/test_engine.py holds them to |Δx| ≤ 1e-12 m
    np.testing.assert_allclose(compiled.data["x"], loop.data["x"], rtol=0.0, atol=1e-12)
