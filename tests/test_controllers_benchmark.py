"""Tests of the benchmark's controllers (issue 14): AntiWindupPID, FeedforwardPD, ADRC.

Oracles:

- the linear part's closed-loop poles, identified from a simulated closed loop on a plant
  without friction (Coulomb level 10⁻⁹ N, so only the viscous σ2 v the design model knows
  remains) by a least-squares linear-prediction (Prony) fit of the free error response, and
  compared with the design poles; the thesis's PD, C-O-A-L and new controller are checked the
  same way at the benchmark's rule poles;
- behaviour: anti-windup under saturation against the plain PID, the dead band of the
  velocity-driven feed-forward, the feed-forward levels against :func:`friction.stribeck`,
  ESO convergence on a known constant force;
- every controller runs through :func:`simulate` with every sensing option, in both engines.
"""

import math
import warnings

import numpy as np
import pytest

from frictionlib import Cart, LuGre, RefSample, Sensing, Sine, Step, simulate
from frictionlib import friction as fr
from frictionlib.controllers import (
    ADRC,
    ADRC_OBSERVER_RATIO,
    COAL,
    FEEDFORWARD_DEAD_BAND,
    PD,
    PID,
    AntiWindupPID,
    DynamicFeedback,
    FeedforwardPD,
)
from frictionlib.design import SPRWarning
from frictionlib.params import DirectionalLuGre

M, K, U_MAX, BETA = 2.0, 0.667, 24.0, 4.6
POLE = -10 + 10j

#: A plant without friction for the pole tests: F_C = F_S = 10⁻⁶ N and a soft bristle
#: (σ0 = 1 N/m, no damping), so |F| ≤ 10⁻⁶ N besides σ2 v even while the velocity reverses
#: (the thesis's σ0 = 10⁵ N/m would act as a stiff spring there); σ2 = 4.6 N·s/m is the
#: viscous β the PD design model (6.2) has. (With σ2 = 0 and F_C = 10⁻⁹ N the plant's
#: integrator loses x to cancellation, p z_eq h ≈ |v| f h/F_C; 10⁻⁶ N keeps it exact.)
VISCOUS_ONLY = LuGre(sigma0=1.0, sigma1=0.0, sigma2=BETA, Fc=1e-6, Fs=1e-6)
#: The same without the viscous term: the double integrator the ESO's model assumes.
DOUBLE_INTEGRATOR = LuGre(sigma0=1.0, sigma1=0.0, sigma2=0.0, Fc=1e-6, Fs=1e-6)
#: Exact position and velocity, no DAC (saturation only): the loop is linear.
LINEAR = Sensing(counts_per_rev=None, dac_bits=None, exact_velocity=True)


def identified_poles(result, order, decimate):
    """Continuous-equivalent poles [1/s] of the error's free response, by linear prediction.

    A linear sampled loop of order n gives e[k] = −a1 e[k−1] − … − an e[k−n] exactly; the
    roots z of z^n + a1 z^{n−1} + … are its discrete poles, s = ln(z)/T. Decimating by
    ``decimate`` keeps the poles away from z = 1, where the fit is ill-conditioned.
    """
    d = result.data
    e = (d.x - d.x_d).to_numpy()[1::decimate]
    T = decimate / result.settings["sample_rate"]
    rows = np.column_stack([e[order - 1 - i:len(e) - 1 - i] for i in range(order)])
    a, *_ = np.linalg.lstsq(rows, -e[order:], rcond=None)
    z = np.roots(np.concatenate([[1.0], a])).astype(complex)
    return np.log(z) / T


def _match(found, expected, rtol):
    """Each expected pole has a found one within rtol·|expected| (greedy, by distance)."""
    found = list(found)
    for p in expected:
        i = int(np.argmin([abs(f - p) for f in found]))
        assert abs(found[i] - p) <= rtol * abs(p), (p, found)
        found.pop(i)


# At 5 kHz the zero-order hold and the sampling act like a delay of about δt/2, which moves a
# pole p by roughly |p|·δt/2 relative (0.14 % at |p| = 14 1/s): 1 % leaves room for that and
# for the least-squares fit, and is far below what a wrong gain would give (a 10 % gain error
# moves the poles by ≈ 5 %).
POLE_RTOL = 0.01
RATE = 5000.0


def _linear_run(ctrl, plant, duration=1.5, initial_state=(0.0, 0.0, 0.0)):
    return simulate(ctrl, Step(1e-3), duration, RATE, sensing=LINEAR, friction=plant,
                    initial_state=initial_state)


def test_pd_poles_on_the_frictionless_loop():
    found = identified_poles(_linear_run(PD.from_poles(POLE), VISCOUS_ONLY), 2, 25)
    _match(found, [POLE, POLE.conjugate()], POLE_RTOL)


@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_pid_poles_are_the_pair_and_the_integral_pole(ratio):
    pid = AntiWindupPID.from_poles(POLE, integral_ratio=ratio)
    found = identified_poles(_linear_run(pid, VISCOUS_ONLY, 2.0), 3, 25)
    _match(found, [POLE, POLE.conjugate(), -ratio * 10.0], POLE_RTOL)


@pytest.mark.parametrize("shape", ["coulomb", "stribeck"])
@pytest.mark.parametrize("drive", ["desired", "estimated"])
def test_feedforward_keeps_the_pd_poles(shape, drive):
    # The controller's model is the frictionless plant itself: the feed-forward adds < 1e-9 N.
    ff = FeedforwardPD.from_poles(POLE, shape, drive, friction=VISCOUS_ONLY)
    found = identified_poles(_linear_run(ff, VISCOUS_ONLY), 2, 25)
    _match(found, [POLE, POLE.conjugate()], POLE_RTOL)


def test_adrc_controller_poles_on_the_double_integrator():
    # The ESO's own model: started at the measured position at rest, the observer error stays
    # zero, and the loop is m s² + k2 s + k1 (its triple pole is checked by the gains test).
    run = _linear_run(ADRC.from_poles(POLE), DOUBLE_INTEGRATOR)
    _match(identified_poles(run, 2, 25), [POLE, POLE.conjugate()], POLE_RTOL)


def _adrc_continuous_loop(adrc, m=M, beta=BETA):
    """Eigenvalues of the continuous ADRC loop on m ẍ = K u − β v, ESO gains (3ω, 3ω², ω³)."""
    w, b0 = adrc.omega_o, K / m
    gain = np.array([-adrc.k1 / m, -adrc.k2 / m, -1.0]) / b0  # u on (x̂, v̂, f̂)
    A = np.zeros((5, 5))  # x, v, x̂, v̂, f̂
    A[0, 1] = 1.0
    A[1, 1], A[1, 2:] = -beta / m, K * gain / m
    A[2, 0], A[2, 2], A[2, 3] = 3 * w, -3 * w, 1.0
    A[3, 0], A[3, 2], A[3, 4] = 3 * w * w, -3 * w * w, 1.0
    A[3, 2:] += b0 * gain
    A[4, 0], A[4, 2] = w ** 3, -(w ** 3)
    return np.linalg.eigvals(A)


@pytest.mark.parametrize("ratio", [3.0, ADRC_OBSERVER_RATIO])
def test_adrc_poles_with_the_viscous_drag_it_estimates(ratio):
    # σ2 v is part of the total disturbance, so the loop is not controller ∪ observer: all
    # five poles are compared with the continuous closed loop's. The discrete ESO's gains
    # approach (3ω_o, 3ω_o², ω_o³) as ω_o δt → 0; at ω_o δt ≤ 0.014 they differ by ~1.5 %,
    # hence 3 %. (At ω_o = 5|pole| the pair moves to ≈ −8.7 ± 9.5i: ADRC places its poles
    # only for the disturbance its observer can follow.)
    adrc = ADRC.from_poles(POLE, observer_ratio=ratio)
    run = _linear_run(adrc, VISCOUS_ONLY, 1.5, initial_state=(0.0, 2e-3, 0.0))
    _match(identified_poles(run, 5, 10), _adrc_continuous_loop(adrc), 0.03)


def test_thesis_controllers_at_the_rule_poles():
    # C-O-A-L with k1 = m|p|², k2 = 2 m b1 and the new controller, both with the frictionless
    # model (F̂ = σ2 v) and the exact observer update (Euler is unstable at p δt ≫ 2).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SPRWarning)
        coal = COAL(M * 200.0, M * 20.0, 1e-3, friction=VISCOUS_ONLY, integrator="exact")
    df = DynamicFeedback.from_poles(POLE, friction=VISCOUS_ONLY, integrator="exact")
    for ctrl in (coal, df):
        found = identified_poles(_linear_run(ctrl, VISCOUS_ONLY), 2, 25)
        _match(found, [POLE, POLE.conjugate()], POLE_RTOL)


# -- gains and validation ------------------------------------------------------------------------

def test_pid_gains_solve_the_characteristic_polynomial():
    kp, ki, kd = AntiWindupPID.gains_from_poles(-4 + 3j, integral_ratio=0.7, m=1.5, beta=2.0)
    roots = np.roots([1.5, 2.0 + kd, kp, ki])
    _match(roots, [-4 + 3j, -4 - 3j, -2.8], 1e-9)


def test_adrc_rule():
    adrc = ADRC.from_poles(-3 + 4j, cart=Cart(m=1.2))
    assert adrc.k1 == pytest.approx(1.2 * 25.0) and adrc.k2 == pytest.approx(1.2 * 6.0)
    assert adrc.omega_o == pytest.approx(ADRC_OBSERVER_RATIO * 5.0)
    assert adrc.omega_c == pytest.approx(5.0)


def test_eso_gains_place_a_triple_pole_at_exp_minus_omega_dt():
    dt, w = 2e-4, 300.0
    L = np.array(ADRC.observer_gains(w, dt))[:, None]
    phi = np.array([[1, dt, dt * dt / 2], [0, 1, dt], [0, 0, 1]])
    error_map = (np.eye(3) - L @ np.array([[1.0, 0, 0]])) @ phi
    np.testing.assert_allclose(np.poly(error_map), np.poly([math.exp(-w * dt)] * 3),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("make,match", [
    (lambda: AntiWindupPID(0.0, 1.0, 1.0), "kp"),
    (lambda: AntiWindupPID(1.0, -1.0, 1.0), "ki"),
    (lambda: AntiWindupPID(1.0, 1.0, math.nan), "kd"),
    (lambda: AntiWindupPID.from_poles(POLE, integral_ratio=0.0), "integral_ratio"),
    (lambda: AntiWindupPID.from_poles(POLE, beta=-1.0), "beta"),
    (lambda: AntiWindupPID.from_poles(POLE, m=0.0), "mass"),
    (lambda: AntiWindupPID.from_poles(1 + 1j), "real part"),
    (lambda: FeedforwardPD(1.0, "x"), "k2"),
    (lambda: FeedforwardPD(1.0, 1.0, shape="viscous"), "shape"),
    (lambda: FeedforwardPD(1.0, 1.0, drive="measured"), "drive"),
    (lambda: FeedforwardPD(1.0, 1.0, dead_band=-1e-3), "dead_band"),
    (lambda: FeedforwardPD(math.inf, 1.0), "k1"),
    (lambda: ADRC(0.0, 1.0, 10.0), "k1"),
    (lambda: ADRC(1.0, -1.0, 10.0), "k2"),
    (lambda: ADRC(1.0, 1.0, 0.0), "omega_o"),
    (lambda: ADRC(1.0, 1.0, True), "omega_o"),
    (lambda: ADRC.from_poles(POLE, observer_ratio=-2.0), "observer_ratio"),
])
def test_non_physical_parameters_raise_saying_what_is_allowed(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# -- anti-windup ---------------------------------------------------------------------------------

def _plain_pid(aw):
    return PID(aw.kp, aw.ki, aw.kd)


def test_anti_windup_freezes_the_integral_while_saturated():
    aw = AntiWindupPID.from_poles(POLE)
    run = simulate(aw, Step(0.1), 2.0, 1000.0, sensing=Sensing.ideal())
    d = run.data
    # Replay the record: the integral may grow only in samples where it would not push
    # further into saturation.
    f_limit = K * U_MAX
    integral, frozen = 0.0, 0
    for e, v, vd in zip(d.x - d.x_d, d.v_est, d.v_d):
        f_next = -aw.kp * e - aw.kd * (v - vd) - aw.ki * (integral + e * 1e-3)
        if (f_next > f_limit and e < 0) or (f_next < -f_limit and e > 0):
            frozen += 1
        else:
            integral += e * 1e-3
    assert frozen > 50  # the 10 cm step saturates for a while
    assert aw.integral == pytest.approx(integral, rel=1e-12)


def test_anti_windup_reduces_the_overshoot_of_a_saturating_step():
    aw = AntiWindupPID.from_poles(POLE)
    sens = Sensing.quantised(25, 60.0)
    with_aw = simulate(aw, Step(0.1), 3.0, 5000.0, sensing=sens).data
    plain = simulate(_plain_pid(aw), Step(0.1), 3.0, 5000.0, sensing=sens).data
    over_aw = (with_aw.x - 0.1).max()
    over_plain = (plain.x - 0.1).max()
    # Windup of the plain PID over the saturated rise adds overshoot (≈ 7 mm against < 2 mm
    # here); "less than half" is a margin against the encoder phase, not a measured ratio.
    assert over_aw < 0.5 * over_plain
    assert (with_aw.u_cmd.abs() > U_MAX).any()  # the test does saturate


def test_anti_windup_is_a_plain_pid_without_saturation():
    aw = AntiWindupPID.from_poles(-4 + 4j)
    a = simulate(aw, Step(0.005), 1.0, 1000.0, sensing=Sensing.ideal()).data
    b = simulate(_plain_pid(aw), Step(0.005), 1.0, 1000.0, sensing=Sensing.ideal()).data
    assert (a.u_cmd.abs() < U_MAX).all()
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-15)


# -- feed-forward --------------------------------------------------------------------------------

def _ready(ctrl, friction=None):
    ctrl.bind_model(friction or LuGre(), Cart())
    ctrl.reset(1e-3)
    return ctrl


@pytest.mark.parametrize("shape", ["coulomb", "stribeck"])
def test_feedforward_levels_match_the_static_friction_curve(shape):
    model = LuGre()
    ff = _ready(FeedforwardPD(1.0, 1.0, shape, "estimated"), model)
    v = np.array([-0.2, -0.01, -0.004, -1e-4, 1e-4, 0.003, 0.02, 0.5])
    got = np.array([ff.feedforward_force(w) for w in v])
    Fs = model.Fs if shape == "stribeck" else model.Fc
    expected = fr.stribeck(v, model.Fc, Fs, model.vs, 0.0, model.delta)
    np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_feedforward_per_direction():
    model = DirectionalLuGre(LuGre(), LuGre(Fc=1.5, Fs=1.7, sigma2=3.0))
    ff = _ready(FeedforwardPD(0.0, 0.0, "coulomb", "desired"), model)
    assert ff.feedforward_force(0.05) == 2.0 and ff.feedforward_force(-0.05) == -1.5
    # u = (F + σ2 ẋ_d + m ẍ_d)/K, σ2 of the reference's direction
    u = ff.update(0.0, 0.0, 0.0, RefSample(0.0, -0.05, 1.0))
    assert u == pytest.approx((-1.5 - 3.0 * 0.05 + 2.0 * 1.0) / K)


def test_dead_band():
    ff = _ready(FeedforwardPD(0.0, 0.0, "stribeck", "estimated", dead_band=3e-3))
    assert ff.feedforward_force(3e-3) == 0.0 and ff.feedforward_force(-3e-3) == 0.0
    assert ff.feedforward_force(0.0) == 0.0
    assert ff.feedforward_force(3.0001e-3) > 2.0 and ff.feedforward_force(-3.0001e-3) < -2.0
    # In a closed loop: inside the band the voltage is the PD's alone (ẋ_d = ẍ_d = 0 here).
    ctrl = FeedforwardPD.from_poles(POLE, "coulomb", "estimated", dead_band=5e-3)
    d = simulate(ctrl, Step(0.01), 1.0, 5000.0, sensing=Sensing.quantised(25, 60.0)).data
    pd_u = (-ctrl.k1 * (d.x_meas - d.x_d) - ctrl.k2 * d.v_est) / K
    inside = d.v_est.abs() <= 5e-3
    assert inside.any() and (~inside).any()
    np.testing.assert_allclose(d.u_cmd[inside], pd_u[inside], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose((d.u_cmd - pd_u)[~inside].abs(), LuGre().Fc / K, rtol=1e-9)


def test_rule_dead_band_only_for_the_estimated_drive():
    assert FeedforwardPD.from_poles(POLE, drive="estimated").dead_band == FEEDFORWARD_DEAD_BAND
    assert FeedforwardPD.from_poles(POLE, drive="desired").dead_band == 0.0


def test_desired_velocity_feedforward_leaves_a_regulator_a_pd():
    # ẋ_d = 0 for a step: nothing to feed forward, the run is the PD's.
    a = simulate(FeedforwardPD.from_poles(POLE, "stribeck", "desired"), Step(0.01), 1.0, 1000.0,
                 sensing=Sensing.quantised()).data
    b = simulate(PD.from_poles(POLE), Step(0.01), 1.0, 1000.0, sensing=Sensing.quantised()).data
    np.testing.assert_array_equal(a.x, b.x)


def test_feedforward_cuts_the_sine_tracking_error_of_the_pd():
    ref, sens = Sine(0.1, 1.0), Sensing.ideal()
    pd_err = simulate(PD.from_poles(POLE), ref, 4.0, 2000.0, sensing=sens).data
    ff_err = simulate(FeedforwardPD.from_poles(POLE, "stribeck", "desired"), ref, 4.0, 2000.0,
                      sensing=sens).data
    rms = [float(np.sqrt(((d.x - d.x_d)[d.t > 1] ** 2).mean())) for d in (pd_err, ff_err)]
    # The PD lags by (F_C + σ2 ẋ_d)/k1 ≈ 5 mm; the feed-forward removes most of it. A factor
    # 3 is far inside what a working compensation gives and far outside a broken one.
    assert rms[1] < rms[0] / 3


# -- ESO -----------------------------------------------------------------------------------------

def test_eso_converges_to_a_known_constant_force_and_rejects_it():
    force = 1.5  # N, pushing the cart forward
    adrc = ADRC.from_poles(POLE)
    run = simulate(adrc, Step(0.0), 2.0, 5000.0, sensing=LINEAR, friction=DOUBLE_INTEGRATOR,
                   external_force=lambda t, x, v: force)
    # f̂ → F/m (the friction-free plant has no other disturbance); the observer's triple pole
    # at ω_o = 70.7 1/s has decayed by e^{-140} after 2 s: the bound is the float rounding.
    assert adrc.f_hat == pytest.approx(force / M, rel=1e-6)
    assert abs(run.data.x.iloc[-1]) < 1e-9  # rejected: no steady-state error
    assert run.data.u.iloc[-1] == pytest.approx(-force / K, rel=1e-6)


def test_eso_uses_only_the_encoder():
    adrc = _ready(ADRC(100.0, 10.0, 50.0))
    u1 = adrc.update(0.0, 0.01, 0.0, RefSample(0.0, 0.0, 0.0))
    adrc2 = _ready(ADRC(100.0, 10.0, 50.0))
    u2 = adrc2.update(0.0, 0.01, 5.0, RefSample(0.0, 0.0, 0.0))
    assert u1 == u2


def test_eso_input_is_clipped_so_f_hat_does_not_wind_up():
    adrc = ADRC.from_poles(POLE)
    d = simulate(adrc, Step(0.1), 2.0, 5000.0, sensing=Sensing.quantised()).data
    assert (d.u_cmd.abs() > U_MAX).any()
    # After the saturated rise the disturbance estimate is of the friction's size (F_C = 2 N
    # ↔ 1 m/s²), not of the saturation's deficit.
    assert abs(adrc.f_hat) * M < 3 * LuGre().Fs


# -- every sensing option, both engines ----------------------------------------------------------

SENSINGS = {
    "ideal": Sensing.ideal(),
    "thesis_raw": Sensing.quantised(),
    "every25_a60": Sensing.quantised(25, 60.0, encoder_phase=0.3),
    "every10_a80": Sensing.quantised(10, 80.0, encoder_phase=0.7),
    "printed_filter": Sensing.quantised(5, 80.0, filter_form="printed"),
    "encoder_exact_v": Sensing(exact_velocity=True, encoder_phase=0.5),
    "exact_x_no_dac": Sensing(counts_per_rev=None, dac_bits=None, velocity_every=3),
    "dac_12bit": Sensing(dac_bits=12, velocity_every=2, filter_a=100.0),
}
CONTROLLERS = {
    "pid_aw": lambda: AntiWindupPID.from_poles(POLE),
    "ff_coulomb_desired": lambda: FeedforwardPD.from_poles(POLE, "coulomb", "desired"),
    "ff_stribeck_estimated": lambda: FeedforwardPD.from_poles(POLE, "stribeck", "estimated"),
    "adrc": lambda: ADRC.from_poles(POLE),
}


@pytest.mark.parametrize("sensing", list(SENSINGS))
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_runs_through_simulate_with_every_sensing(name, sensing):
    runs = [simulate(CONTROLLERS[name](), Sine(0.05, 2.0), 1.0, 2000.0,
                     sensing=SENSINGS[sensing], engine=engine) for engine in ("python", "auto")]
    for run in runs:
        d = run.data
        assert np.isfinite(d[["x", "v", "u", "u_cmd"]].to_numpy()).all()
        # It tracks: the error stays below the 5 cm amplitude's tenth after the start.
        assert (d.x - d.x_d)[d.t > 0.5].abs().max() < 5e-3
    assert runs[1].settings["engine"] == "compiled"
    np.testing.assert_array_equal(runs[0].data.x, runs[1].data.x)
