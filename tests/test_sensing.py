"""Tests of frictionlib.sensing: encoder, DAC, saturation, velocity estimate, ERRATA E4 filter."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frictionlib import sensing as sn
from frictionlib.params import Sensing

RES = Sensing().resolution          # 45.38 µm
HYPOTHESIS = settings(max_examples=200, derandomize=True, deadline=None, database=None)


def _ulps(x):
    # Rounding slack of x/res, count·res and their difference: a few units in the last place of
    # |x| + res (e.g. x = −1e-160 gives count −1 and x − x_meas = res exactly after rounding).
    return 4 * np.spacing(np.abs(x) + RES)


# -- encoder --------------------------------------------------------------------------------------

@HYPOTHESIS
@given(x=st.floats(-2.0, 2.0))
def test_quantisation_error_within_one_count_at_phase_zero(x):
    xm = sn.quantise_position(x, Sensing())
    assert -_ulps(x) <= x - xm < RES + _ulps(x)
    count = sn.encoder_count(x, RES)
    assert count == math.floor(x / RES) and xm == count * RES


@HYPOTHESIS
@given(x=st.floats(-2.0, 2.0), phase=st.floats(0.0, 0.999999))
def test_quantisation_error_with_phase(x, phase):
    # count = floor(x/res + φ): the error window is one count wide, shifted by the phase,
    # −φ·res ≤ x − x_meas < (1 − φ)·res (at φ = 0 this is 0 ≤ x − x_meas < res).
    s = Sensing(encoder_phase=phase)
    err = x - sn.quantise_position(x, s)
    assert -phase * RES - _ulps(x) <= err < (1 - phase) * RES + _ulps(x)


def test_quantisation_on_arrays_matches_scalars_and_is_a_staircase():
    x = np.linspace(-0.01, 0.01, 10001)
    for phase in (0.0, 0.3):
        s = Sensing(encoder_phase=phase)
        xm = sn.quantise_position(x, s)
        np.testing.assert_array_equal(xm, [sn.quantise_position(float(v), s) for v in x])
        err = x - xm
        assert err.min() >= -phase * RES - 1e-18 and err.max() < (1 - phase) * RES
        # Monotone staircase with steps of exactly one count.
        steps = np.unique(np.round(np.diff(xm) / RES, 9))
        assert set(steps) <= {0.0, 1.0}
        assert len(np.unique(xm)) == pytest.approx(0.02 / RES, abs=2)


def test_encoder_at_count_boundaries():
    assert sn.encoder_count(0.0, RES) == 0.0
    assert sn.encoder_count(-1e-12, RES) == -1.0
    assert sn.encoder_count(RES * 0.5, RES, phase=0.5) == 1.0
    assert sn.encoder_count(RES * 0.49, RES, phase=0.5) == 0.0


def test_ideal_sensing_is_exact():
    assert sn.quantise_position(0.0123456789, Sensing.ideal()) == 0.0123456789


# -- DAC and saturation ---------------------------------------------------------------------------

def test_dac_has_256_levels_over_plus_minus_u_max():
    levels = sn.dac_levels(24.0, 8)
    assert len(levels) == 256 and len(np.unique(levels)) == 256
    step = 48.0 / 256
    np.testing.assert_allclose(np.diff(levels), step, rtol=1e-12)
    assert 0.0 in levels                                   # mid-tread: 0 V is a level
    assert levels[0] == -24.0 and levels[-1] == pytest.approx(24.0 - step, rel=1e-15)


def test_apply_dac_outputs_exactly_the_levels():
    u = np.linspace(-40.0, 40.0, 200001)
    out = sn.apply_dac(u, 24.0, 8)
    levels = sn.dac_levels(24.0, 8)
    assert len(np.unique(out)) == 256
    assert np.isin(out, levels).all()
    # Inside the range the DAC rounds to the nearest level: error ≤ half a step (+ rounding).
    inside = np.abs(u) <= 24.0 - 48.0 / 256
    assert np.abs(out[inside] - u[inside]).max() <= 0.5 * 48.0 / 256 + 1e-12
    # Clipping: never beyond ±u_max; far outside it gives the extreme levels.
    assert out.min() == -24.0 and out.max() == levels[-1]
    assert np.abs(out).max() <= 24.0
    # Monotone.
    assert np.all(np.diff(out) >= 0)
    # Scalar path equals the array path.
    for v in (-40.0, -24.0, -0.09375, -0.0937, 0.0, 0.09375, 3.3, 23.9, 24.0, 100.0):
        assert sn.apply_dac(v, 24.0, 8) == sn.apply_dac(np.array([v]), 24.0, 8)[0]


def test_saturate():
    assert sn.saturate(30.0, 24.0) == 24.0 and sn.saturate(-30.0, 24.0) == -24.0
    assert sn.saturate(3.0, 24.0) == 3.0
    np.testing.assert_array_equal(sn.saturate(np.array([-30.0, 1.0, 30.0]), 24.0),
                                  [-24.0, 1.0, 24.0])


# -- ERRATA E4 filter -----------------------------------------------------------------------------

THESIS_FILTERS = [(80.0, 10 / 3000), (60.0, 25 / 5000)]   # C-O-A-L and dynamic feedback (§6–7)


@pytest.mark.parametrize("a,dtf", THESIS_FILTERS)
def test_filter_gain_dc_and_nyquist(a, dtf):
    c = a * dtf
    nyquist = math.pi / dtf
    # Both forms have unity DC gain.
    assert sn.filter_gain(a, dtf, 0.0, "corrected") == pytest.approx(1.0, rel=1e-14)
    assert sn.filter_gain(a, dtf, 0.0, "printed") == pytest.approx(1.0, rel=1e-14)
    # Corrected low-pass attenuates at Nyquist: c/(2 − c) < 1.
    g_corr = sn.filter_gain(a, dtf, nyquist, "corrected")
    assert g_corr == pytest.approx(c / (2 - c), rel=1e-12) and g_corr < 0.2
    # The printed recursion amplifies there: (1 + c)/(1 − c) > 1.
    g_print = sn.filter_gain(a, dtf, nyquist, "printed")
    assert g_print == pytest.approx((1 + c) / (1 - c), rel=1e-12) and g_print > 1.5
    # The corrected filter is monotone decreasing over the whole band, the printed one increasing.
    w = np.linspace(0, nyquist, 500)
    assert np.all(np.diff(sn.filter_gain(a, dtf, w, "corrected")) < 0)
    assert np.all(np.diff(sn.filter_gain(a, dtf, w, "printed")) > 0)


def test_filter_gain_rejects_bad_arguments():
    with pytest.raises(ValueError, match="form"):
        sn.filter_gain(80.0, 1e-3, 0.0, "eq6.14")
    with pytest.raises(ValueError, match="a"):
        sn.filter_gain(0.0, 1e-3, 0.0)


def _alternating_positions(amplitude, every, dt, n_updates):
    """Positions whose N-cycle difference quotient alternates +A, −A, +A, … (Nyquist input)."""
    xs = [0.0]
    for j in range(n_updates):
        target = amplitude * every * dt if j % 2 == 0 else 0.0
        xs.extend([xs[-1]] * (every - 1) + [target])
    return np.array(xs)


@pytest.mark.parametrize("form", ["corrected", "printed"])
@pytest.mark.parametrize("a,every,rate",
                         [(80.0, 10, 3000.0), (60.0, 25, 5000.0), (80.0, 1, 3000.0)])
def test_estimator_on_alternating_sequence_has_the_nyquist_gain(form, a, every, rate):
    dt = 1.0 / rate
    s = Sensing(velocity_every=every, filter_a=a, filter_form=form)
    x = _alternating_positions(0.01, every, dt, 3000)
    v = sn.estimate_velocity(x, s, dt)
    updates = v[every::every]
    # The raw estimate alternates ±0.01 m/s (mean 0). After the start-up transient (pole 1 − c
    # or −c with c = a·N·δt ≥ 0.027: |pole|^2900 < 1e-30) the output alternates ±gain·0.01, so
    # half its peak-to-peak over the last 100 updates is the Nyquist gain.
    tail = updates[-100:]
    amplitude = 0.5 * (tail.max() - tail.min()) / 0.01
    expected = sn.filter_gain(a, every * dt, math.pi / (every * dt), form)
    assert amplitude == pytest.approx(expected, rel=1e-9)
    if form == "corrected":
        assert amplitude < 1.0
    else:
        assert amplitude > 1.0


@pytest.mark.parametrize("form", ["corrected", "printed"])
@pytest.mark.parametrize("omega", [20.0, 80.0, 300.0])
def test_estimator_matches_filter_gain_for_a_sine(form, omega):
    # Raw difference quotients sin(ω t_j) at the update instants t_j = j·N·δt.
    dt, every, a = 1 / 3000, 10, 80.0
    dtf = every * dt
    j = np.arange(1, 4001)
    raw = np.sin(omega * j * dtf)
    x_updates = np.concatenate([[0.0], np.cumsum(raw * dtf)])
    x = np.repeat(x_updates, every)[: 4000 * every + 1]      # x[k] = x_updates[k // N]
    s = Sensing(velocity_every=every, filter_a=a, filter_form=form)
    out = sn.estimate_velocity(x, s, dt)[every::every][:4000]
    tail = out[-1000:]                     # 1000 updates ≫ transient (|pole| ≤ 0.74)
    expected = sn.filter_gain(a, dtf, omega, form)
    # Peak of a sampled sine: the samples miss the crest by at most ω·Δ/2 in phase, so the
    # amplitude from max|·| is low by at most 1 − cos(ωΔ/2) (0.05 % at 300 rad/s) → 1e-3.
    assert np.abs(tail).max() == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("form", ["corrected", "printed"])
def test_estimator_has_unity_dc_gain(form):
    dt, every, speed = 1 / 3000, 10, 0.05
    s = Sensing(velocity_every=every, filter_a=80.0, filter_form=form)
    t = np.arange(3001) * dt
    v = sn.estimate_velocity(speed * t, s, dt)
    # 1 s = 80 time constants: the start-up transient is e^{-80}.
    assert v[-1] == pytest.approx(speed, rel=1e-12)


# -- velocity every N cycles ----------------------------------------------------------------------

def test_velocity_recomputed_every_n_cycles_and_held_in_between():
    dt, every = 1 / 3000, 4
    s = Sensing(velocity_every=every)
    k = np.arange(41)
    x = 1e-3 * k.astype(float) ** 2
    v = sn.estimate_velocity(x, s, dt, v0=0.7)
    assert np.all(v[:every] == 0.7)                    # initial estimate held until cycle N
    for j in range(1, 11):
        block = v[j * every: (j + 1) * every]
        assert np.all(block == block[0])               # held between updates
        assert block[0] == pytest.approx((x[j * every] - x[(j - 1) * every]) / (every * dt),
                                         rel=1e-14)


def test_velocity_estimator_on_arrays():
    dt = 1e-3
    s = Sensing(velocity_every=2, filter_a=50.0)
    est = sn.VelocityEstimator(s, dt)
    est.reset(np.zeros(3), np.zeros(3))
    singles = [sn.VelocityEstimator(s, dt) for _ in range(3)]
    for e in singles:
        e.reset(0.0, 0.0)
    for k in range(1, 30):
        x = np.array([1e-4, -2e-4, 3e-4]) * k ** 1.5
        out = est.update(k, x)
        ref = [e.update(k, float(xi)) for e, xi in zip(singles, x)]
        np.testing.assert_allclose(out, ref, rtol=1e-15, atol=0)


def test_describe():
    assert sn.describe(Sensing.ideal()) == "ideal sensing"
    text = sn.describe(Sensing(velocity_every=10, filter_a=80.0, filter_form="printed"))
    assert "45.4 µm" in text and "every 10" in text and "printed" in text and "8-bit" in text


# -- where the filter runs: at each estimate or at every cycle (§6.4.3 vs §7.4.3) -----------------

def _every_cycle_reference(x, every, dt, a, printed=False):
    """The filter stepped each cycle with a δt on the raw estimate held between updates."""
    raw, value, out, last = 0.0, 0.0, [0.0], x[0]
    for k in range(1, len(x)):
        if k % every == 0:
            raw, last = (x[k] - last) / (every * dt), x[k]
        value = raw + a * dt * (raw - value) if printed else value + a * dt * (raw - value)
        out.append(value)
    return np.array(out)


@pytest.mark.parametrize("form", ["corrected", "printed"])
def test_every_cycle_filter_steps_at_each_cycle_on_the_held_estimate(form):
    rng = np.random.default_rng(7)
    dt, every, a = 1 / 5000, 25, 60.0
    x = np.cumsum(rng.normal(1e-5, 2e-5, 2001))
    s = Sensing(velocity_every=every, filter_a=a, filter_form=form,
                filter_placement="every_cycle")
    got = sn.estimate_velocity(x, s, dt)
    want = _every_cycle_reference(x, every, dt, a, printed=form == "printed")
    # The same recursion in the same order: rounding only.
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    # It differs from the "estimate" placement, which changes only at the updates: between
    # the first and the second update that one is constant, this one moves (the printed form
    # converges within ~8 cycles, its error × −a δt per cycle, so look at the first 5).
    held = sn.estimate_velocity(x, s.replace(filter_placement="estimate"), dt)
    between = slice(every, every + 5)
    assert np.all(held[between] == held[every]) and np.all(np.diff(got[between]) != 0)


def test_every_cycle_filter_has_the_same_time_constant_and_dc_gain():
    # A constant speed: both placements settle on it (unity DC gain); after 1/a the
    # every-cycle filter has covered 1 − (1 − a δt)^(1/(a δt)) ≈ 1 − e^{−1} of the step.
    dt, every, a, speed = 1 / 5000, 25, 60.0, 0.05
    t = np.arange(5001) * dt
    s = Sensing(velocity_every=every, filter_a=a, filter_placement="every_cycle")
    v = sn.estimate_velocity(speed * t, s, dt)
    assert v[-1] == pytest.approx(speed, rel=1e-12)          # 1 s = 60 time constants
    k = int(round(1 / (a * dt)))                              # 83 cycles ≈ 1/a
    # The raw estimate is 0 until its first update at cycle N; the filter takes its first
    # step on it in that same cycle, so k cycles later it has taken k + 1 steps.
    covered = v[every + k] / speed
    assert covered == pytest.approx(1 - (1 - a * dt) ** (k + 1), rel=1e-9)
    assert covered == pytest.approx(1 - math.exp(-1), abs=0.01)


def test_placements_agree_without_decimation_or_filter():
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(0.0, 3e-5, 500))
    dt = 1 / 3000
    for every, a in ((1, 80.0), (10, None), (1, None)):
        s = Sensing(velocity_every=every, filter_a=a)
        same = sn.estimate_velocity(x, s.replace(filter_placement="every_cycle"), dt)
        # N = 1: one step per cycle either way; no filter: nothing to place. Bit for bit.
        assert np.array_equal(sn.estimate_velocity(x, s, dt), same)


def test_every_cycle_estimator_on_arrays_matches_scalars():
    dt, every = 1 / 5000, 5
    s = Sensing(velocity_every=every, filter_a=60.0, filter_placement="every_cycle")
    xs = np.cumsum(np.random.default_rng(1).normal(0, 1e-5, (40, 3)), axis=0)
    est = sn.VelocityEstimator(s, dt)
    est.reset(xs[0].copy(), np.zeros(3))
    batch = [est.update(k, xs[k]) for k in range(1, 40)]
    for j in range(3):
        single = sn.estimate_velocity(xs[:, j], s, dt)[1:]
        np.testing.assert_array_equal(np.array(batch)[:, j], single)


def test_describe_names_the_every_cycle_filter():
    s = Sensing(velocity_every=25, filter_a=60.0, filter_placement="every_cycle")
    assert "filtered every cycle" in sn.describe(s)
    assert "every cycle" not in sn.describe(s.replace(filter_placement="estimate"))


# -- the filter's pole and stability limit, counts to metres (from the apparatus module) ----------

def test_filter_pole_and_stability_limit():
    # §6.4.3: a = 80, every 10 cycles at 3 kHz: c = 80/300 = 0.267.
    c = 80.0 * 10 / 3000.0
    assert sn.filter_pole(80.0, 10 / 3000.0) == pytest.approx(1 - c, rel=1e-14)
    assert sn.filter_pole(80.0, 10 / 3000.0, "printed") == pytest.approx(-c, rel=1e-14)
    for form, c_limit in (("corrected", 2.0), ("printed", 1.0)):
        dtf = 10 / 2500.0
        a_max = sn.max_stable_filter_a(dtf, form)
        assert a_max == pytest.approx(c_limit / dtf, rel=1e-14)
        # |pole| = 1 at the limit, < 1 just below, > 1 just above.
        assert abs(sn.filter_pole(a_max, dtf, form)) == pytest.approx(1.0, abs=1e-12)
        assert abs(sn.filter_pole(0.99 * a_max, dtf, form)) < 1.0
        assert abs(sn.filter_pole(1.01 * a_max, dtf, form)) > 1.0
    assert sn.filter_time_constant(80.0) == pytest.approx(0.0125, rel=1e-14)  # ERRATA E4
    assert sn.filter_time_constant(60.0) == pytest.approx(1 / 60.0, rel=1e-14)
    for bad in (lambda: sn.filter_pole(0.0, 0.01), lambda: sn.filter_pole(80.0, 0.0),
                lambda: sn.filter_pole(80.0, 0.01, "median"),
                lambda: sn.max_stable_filter_a(0.01, "median"),
                lambda: sn.max_stable_filter_a(-1.0), lambda: sn.filter_time_constant(0.0)):
        with pytest.raises(ValueError):
            bad()


def test_counts_to_metres():
    assert float(sn.counts_to_metres(1000)) == pytest.approx(1000 * RES, rel=1e-14)
    np.testing.assert_allclose(sn.counts_to_metres([0, -3]), [0.0, -3 * RES], rtol=1e-14)
    # 2π r / counts: r = 26 mm, 3 600 counts → 45.38 µm per count (ERRATA "Not given").
    assert RES == pytest.approx(2 * math.pi * 0.026 / 3600, rel=1e-14)
    assert float(sn.counts_to_metres(1, Sensing(pulley_radius=0.02))) == \
        pytest.approx(2 * math.pi * 0.02 / 3600, rel=1e-14)
    with pytest.raises(ValueError, match="exact encoder"):
        sn.counts_to_metres(1, Sensing.ideal())
