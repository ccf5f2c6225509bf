"""Plants that are not the model (frictionlib.params.Rig, frictionlib.plant_rig): delay, a
compliant belt, friction rippling along the track, amplifier and encoder faults.

Three kinds of check: each option gives the same record in both engines (the agreement bound
of tests/engine_agreement.py: |Δx| ≤ 1e-12 m, identical counts and DAC codes); each plant
follows an independent reference (its own right-hand side, scipy's Radau at rtol 1e-10,
written here without the library's code) where the right-hand side is smooth between
samples; and what each effect does is what its docstring says (a delay of whole periods
shifts an open-loop record by exactly those periods, a dead zone holds the cart, ...).
"""

import math

import numpy as np
import pytest
from engine_agreement import assert_agree
from scipy.integrate import solve_ivp

import frictionlib as fl
from frictionlib.controllers import COAL, PD, DynamicFeedback
from frictionlib.params import (
    GMS,
    Amplifier,
    Cart,
    DirectionalLuGre,
    EncoderFaults,
    LuGre,
    Rig,
    Ripple,
    Sensing,
    Transmission,
)
from frictionlib.plant_models import make_plant
from frictionlib.plant_rig import CompliantPlant, RipplePlant
from frictionlib.references import Sine, Step
from frictionlib.simulation import COLUMNS, kernel

needs_numba = pytest.mark.skipif(not kernel.available(), reason="numba is not installed")

RIGS = {
    "delay 2.5 periods": Rig(delay=2.5 / 3000),
    "delay 3 periods": Rig(delay=1e-3),
    "amplifier": Rig(amplifier=Amplifier(offset=0.05, dead_zone=0.1, gain_error=-0.05)),
    "ripple": Rig(ripple=Ripple(fc_amplitude=0.1, fs_amplitude=0.12, sigma0_amplitude=0.2)),
    "belt, motor encoder": Rig(transmission=Transmission()),
    "belt, cart encoder, shared friction": Rig(transmission=Transmission(
        encoder="cart", motor_friction_share=0.3)),
    "belt and ripple, friction at the motor": Rig(
        transmission=Transmission(motor_friction_share=1.0), ripple=Ripple()),
    "encoder slips": Rig(encoder_faults=EncoderFaults(rate=0.01, seed=2)),
    "encoder jitter": Rig(encoder_faults=EncoderFaults(rate=0.05, mode="jitter", seed=3)),
    "everything": Rig(delay=0.7e-3, transmission=Transmission(motor_friction_share=0.5),
                      ripple=Ripple(), amplifier=Amplifier(offset=-0.03, dead_zone=0.05),
                      encoder_faults=EncoderFaults(rate=0.005, seed=4)),
}
CONTROLLERS = {"PD": lambda: PD(676.0, 47.4), "C-O-A-L": lambda: COAL(),
               "new controller": lambda: DynamicFeedback.from_poles(-10 + 10j)}
QUANTISED = Sensing.quantised(velocity_every=10, filter_a=80.0, encoder_phase=0.3)


def _agree(py, co):
    """Both engines' records agree (engine_agreement's bound), the motor columns included."""
    extra = [c for c in py.data.columns if c not in COLUMNS]
    assert list(co.data.columns) == list(py.data.columns)
    for c in extra:  # the motor side, to the same 1e-12 of its unit as x and v
        np.testing.assert_allclose(py.data[c], co.data[c], rtol=0, atol=1e-12, err_msg=c)
    keep = list(COLUMNS)
    assert_agree(fl.SimulationResult(py.data[keep], py.settings),
                 fl.SimulationResult(co.data[keep], co.settings))


@needs_numba
@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_rig_option_gives_the_same_record_in_both_engines(rig, controller):
    runs = [fl.simulate(CONTROLLERS[controller](), Step(0.01), 0.6, 3000.0, sensing=QUANTISED,
                        rig=RIGS[rig], engine=engine) for engine in ("python", "compiled")]
    assert runs[1].settings["engine"] == "compiled"
    _agree(*runs)


@needs_numba
def test_a_batch_mixing_rigs_equals_the_single_runs():
    rigs = [None, RIGS["delay 2.5 periods"], RIGS["belt, motor encoder"], RIGS["encoder slips"],
            RIGS["ripple"]]
    kw = dict(sensing=QUANTISED, friction=DirectionalLuGre(LuGre(), LuGre(Fc=1.8, Fs=2.0)))
    batch = fl.simulate_batch([COAL() for _ in rigs], Sine(0.02, 2.0), 0.5, 3000.0, rig=rigs,
                              engine="compiled", **kw)
    for rig, run in zip(rigs, batch):
        single = fl.simulate(COAL(), Sine(0.02, 2.0), 0.5, 3000.0, rig=rig, engine="python",
                             **kw)
        _agree(single, run)


# -- what each effect does ----------------------------------------------------------------------

def _open_loop(rig, voltage=lambda t: 4.0 * math.sin(3.0 * t), duration=1.0, rate=1000.0,
               engine="python", **kw):
    return fl.simulate_open_loop(voltage, duration, rate, rig=rig, engine=engine, **kw).data


def test_a_delay_of_whole_periods_shifts_the_open_loop_record():
    # From rest, with the force before the first command zero, a delay of n periods applies
    # each sample's force n samples later: the record is the undelayed one shifted by n
    # samples, exactly (the same sub-steps on the same forces).
    plain = _open_loop(None)
    delayed = _open_loop(Rig(delay=3e-3))
    np.testing.assert_array_equal(delayed.x.to_numpy()[3:], plain.x.to_numpy()[:-3])
    assert (delayed.x.to_numpy()[:4] == 0.0).all()


def test_a_fractional_delay_lies_between_the_whole_periods():
    # A delay of 2.5 periods: between the records delayed by 2 and by 3 periods while the
    # cart speeds up (the first second of 4 sin 3t after break-away).
    x = {d: _open_loop(Rig(delay=d * 1e-3)).x.to_numpy() for d in (2.0, 2.5, 3.0)}
    moving = slice(300, 500)
    assert np.all(x[3.0][moving] < x[2.5][moving]) and np.all(x[2.5][moving] < x[2.0][moving])


def test_the_dead_zone_holds_the_cart_and_the_gain_error_scales_the_force():
    # 0.3 V into a 0.4 V dead zone: no force at all, the cart stays exactly at rest.
    held = _open_loop(Rig(amplifier=Amplifier(dead_zone=0.4)), voltage=lambda t: 0.3)
    assert (held.x == 0.0).all()
    # A gain error of −25 % on 4 V is the same run as 3 V through a perfect amplifier.
    low = _open_loop(Rig(amplifier=Amplifier(gain_error=-0.25)), voltage=lambda t: 4.0)
    same = _open_loop(None, voltage=lambda t: 3.0)
    np.testing.assert_allclose(low.x, same.x, rtol=0, atol=1e-15)


def test_encoder_faults_move_the_measurement_by_whole_counts_only():
    faults = EncoderFaults(rate=0.02, seed=5)
    run = fl.simulate(PD(676.0, 47.4), Step(0.01), 1.0, 1000.0, sensing=Sensing(),
                      rig=Rig(encoder_faults=faults), engine="python").data
    res = Sensing().resolution
    counts = (run.x_meas.to_numpy() - np.floor(run.x.to_numpy() / res) * res) / res
    np.testing.assert_allclose(counts, faults.count_offsets(len(run)), rtol=0, atol=1e-9)
    assert np.abs(counts).max() >= 1.0


def test_a_compliant_belt_rings_at_its_stated_resonance():
    # A voltage step on the motor side: the belt's stretch x_m − x rings at about f_r (the
    # undamped resonance; the damped one is √(1 − ζ²) = 0.999 of it) — measured from the
    # zero crossings of the stretch about its mean over the first 40 ms.
    belt = Transmission()
    run = _open_loop(Rig(transmission=belt), voltage=lambda t: 12.0, duration=0.05,
                     rate=20_000.0, friction=LuGre(Fc=1e-3, Fs=1e-3, sigma2=0.0))
    stretch = (run.x_motor - run.x).to_numpy()[:800]
    crossings = np.flatnonzero(np.diff(np.sign(stretch - stretch.mean())) != 0)
    period = 2.0 * np.mean(np.diff(crossings)) / 20_000.0
    # 2 %: a 40 ms window holds six periods, and the crossings are read to one sample (50 µs
    # of 6.7 ms).
    assert 1.0 / period == pytest.approx(belt.resonance(Cart()), rel=0.02)


def test_a_stiff_belt_is_the_rigid_cart():
    # k_b × 100 (f_r ≈ 1.5 kHz): the cart's record of a PD step differs from the rigid
    # plant's by less than a micrometre (the belt stretch under the ~5 N of the step is
    # 5 N / 3.3·10⁷ N/m = 0.15 µm).
    stiff = Rig(transmission=Transmission(stiffness=3.3e7, damping=3.5e3, encoder="cart"))
    kw = dict(sensing=Sensing.ideal(), engine="python")
    rigid = fl.simulate(PD(676.0, 47.4), Step(0.01), 0.5, 1000.0, **kw).data
    belt = fl.simulate(PD(676.0, 47.4), Step(0.01), 0.5, 1000.0, rig=stiff, **kw).data
    assert np.abs(belt.x - rigid.x).max() < 1e-6


def test_a_ripple_of_zero_amplitude_is_the_plain_model():
    flat = Rig(ripple=Ripple(fc_amplitude=0.0, fs_amplitude=0.0))
    model = DirectionalLuGre(LuGre(delta=1.5), LuGre(Fc=1.5, Fs=1.8, sigma2=3.0, delta=1.5))
    a = _open_loop(flat, friction=model)
    b = _open_loop(None, friction=model)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.F, b.F)


def test_a_ripple_profile_function_runs_in_the_python_loop_only():
    bumps = Ripple(profile=lambda x: (1.0 + 0.1 * np.cos(40 * np.asarray(x)),
                                      1.0 + 0.1 * np.cos(40 * np.asarray(x)), 1.0))
    run = fl.simulate(PD(676.0, 47.4), Step(0.02), 0.3, 1000.0, rig=Rig(ripple=bumps))
    assert run.settings["engine"] == "python" and np.isfinite(run.data.F).all()
    with pytest.raises(ValueError, match="profile"):
        fl.simulate(PD(676.0, 47.4), Step(0.02), 0.3, 1000.0, rig=Rig(ripple=bumps),
                    engine="compiled")


# -- the independent reference ----------------------------------------------------------------

S0, S1, S2, FC, FS, VS = 1e5, 495.0, 4.6, 2.0, 2.15, 0.005
M, KF = 2.0, 0.667


def _p(v, fc=FC, fs=FS, s0=S0):
    return abs(v) * s0 / (fc + (fs - fc) * math.exp(-(v / VS) ** 2))


def _radau(rhs, y0, forces, dt, atol):
    """States after each period of a piecewise-constant force schedule ((f, t0, t1) per piece)."""
    y = np.array(y0, dtype=float)
    out = [y.copy()]
    for pieces in forces:
        for f, t0, t1 in pieces:
            if t1 > t0:
                sol = solve_ivp(rhs, (t0, t1), y, method="Radau", rtol=1e-10, atol=atol,
                                args=(f,))
                assert sol.success, sol.message
                y = sol.y[:, -1]
        out.append(y.copy())
    return np.array(out)


def _lugre_rhs(t, y, f, ripple=None):
    x, v, z = y
    kc = ks = k0 = 1.0
    if ripple is not None:
        s = math.sin(2 * math.pi * x / ripple.period + ripple.phase)
        kc, ks, k0 = (1 + ripple.fc_amplitude * s, 1 + ripple.fs_amplitude * s,
                      1 + ripple.sigma0_amplitude * s)
    p = _p(v, FC * kc, FS * ks, S0 * k0)
    zdot = v - p * z
    return [v, (f - S0 * k0 * z - S1 * zdot - S2 * v) / M, zdot]


VOLTS = lambda t: 4.0 * math.sin(3.0 * t)  # noqa: E731 - both directions, break-away twice
RATE = 250.0


def test_a_delayed_open_loop_follows_radau():
    # 4 sin 3t delayed by 2.5 periods at 250 Hz (10 ms): the reference applies each held
    # voltage over [t_k + d, t_{k+1} + d).
    n, dt, d = 500, 1 / RATE, 2.5 / RATE
    u = [VOLTS(k * dt) for k in range(n)]
    schedule = [[(KF * (u[k - 3] if k >= 3 else 0.0), k * dt, k * dt + 0.5 * dt),
                 (KF * (u[k - 2] if k >= 2 else 0.0), k * dt + 0.5 * dt, (k + 1) * dt)]
                for k in range(n)]
    ref = _radau(_lugre_rhs, (0, 0, 0), schedule, dt, [1e-12, 1e-10, 1e-15])
    lib = _open_loop(Rig(delay=d), voltage=VOLTS, duration=n * dt, rate=RATE,
                     sensing=Sensing.ideal()).x.to_numpy()
    # The 2 µm of the plain plant (tests/test_plant.py): the same scheme, pieces of half a
    # period (fewer sub-steps per piece, not longer ones).
    assert np.abs(lib - ref[:, 0]).max() <= 2e-6


def test_a_rippling_plant_follows_radau():
    ripple = Ripple(fc_amplitude=0.15, fs_amplitude=0.15, sigma0_amplitude=0.2, period=0.01)
    n, dt = 500, 1 / RATE
    schedule = [[(KF * VOLTS(k * dt), k * dt, (k + 1) * dt)] for k in range(n)]
    ref = _radau(lambda t, y, f: _lugre_rhs(t, y, f, ripple), (0, 0, 0), schedule, dt,
                 [1e-12, 1e-10, 1e-15])
    lib = _open_loop(Rig(ripple=ripple), voltage=VOLTS, duration=n * dt, rate=RATE,
                     sensing=Sensing.ideal()).x.to_numpy()
    # 2 µm as for the plain plant: the factors are frozen at the midpoint position, a
    # second-order error of the same size (the cart covers ~0.15 m, 15 ripple periods).
    assert np.abs(lib - ref[:, 0]).max() <= 2e-6


def _belt_rhs(t, y, f, belt, share):
    x, v, z, xm, vm, zm = y
    m_m, m_c = belt.motor_mass, M - belt.motor_mass
    force = belt.stiffness * (xm - x) + belt.damping * (vm - v)
    pc, pm = _p(v), _p(vm)
    zc_dot, zm_dot = v - pc * z, vm - pm * zm
    f_c = (1 - share) * (S0 * z + S1 * zc_dot + S2 * v)
    f_m = share * (S0 * zm + S1 * zm_dot + S2 * vm)
    return [v, (force - f_c) / m_c, zc_dot, vm, (f - force - f_m) / m_m, zm_dot]


@pytest.mark.parametrize("share", [0.0, 0.5])
def test_a_compliant_plant_follows_radau(share):
    belt = Transmission(motor_friction_share=share)
    n, dt = 250, 1 / RATE
    schedule = [[(KF * VOLTS(k * dt), k * dt, (k + 1) * dt)] for k in range(n)]
    atol = [1e-12, 1e-10, 1e-15, 1e-12, 1e-10, 1e-15]
    ref = _radau(lambda t, y, f: _belt_rhs(t, y, f, belt, share), (0,) * 6, schedule, dt, atol)
    run = _open_loop(Rig(transmission=belt), voltage=VOLTS, duration=n * dt, rate=RATE,
                     sensing=Sensing.ideal())
    # 2 µm on both masses: the belt force held at its predicted midpoint is second order and
    # the sub-step is below 0.2/ω_b (~0.2 ms), so its error is of the plain plant's size.
    assert np.abs(run.x.to_numpy() - ref[:, 0]).max() <= 2e-6
    assert np.abs(run.x_motor.to_numpy() - ref[:, 3]).max() <= 2e-6


# -- bad input --------------------------------------------------------------------------------

@pytest.mark.parametrize("make, match", [
    (lambda: Rig(delay=-1e-3), "delay must be >= 0"),
    (lambda: Transmission(stiffness=-1.0), "stiffness must be > 0"),
    (lambda: Transmission(damping=0.0), "damping must be > 0"),
    (lambda: Transmission(motor_friction_share=1.5), r"in \[0, 1\]"),
    (lambda: Transmission(encoder="belt"), "'motor', 'cart'"),
    (lambda: Ripple(fc_amplitude=1.0), r"in \[0, 1\)"),
    (lambda: Ripple(period=0.0), "period must be > 0"),
    (lambda: EncoderFaults(rate=-0.1), r"in \[0, 1\]"),
    (lambda: EncoderFaults(rate=1.1), r"in \[0, 1\]"),
    (lambda: EncoderFaults(mode="drift"), "'slip', 'jitter'"),
    (lambda: Amplifier(dead_zone=-0.1), "dead zone must be >= 0"),
    (lambda: Amplifier(gain_error=-1.0), "gain error must be > -1"),
    (lambda: Rig(ripple="10 %"), "must be a Ripple"),
])
def test_non_physical_rigs_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_a_ripple_that_breaks_the_model_somewhere_is_refused_before_any_run():
    # F_S − F_C = 0.15 N; a_S F_S − a_C F_C = 0.3 · 2.15 − 0 > 0.15: F_S < F_C at the trough.
    with pytest.raises(ValueError, match="F_S.x. < F_C.x."):
        fl.simulate(PD(676.0, 47.4), Step(0.01), 0.1, 1000.0,
                    rig=Rig(ripple=Ripple(fc_amplitude=0.0, fs_amplitude=0.3)))
    with pytest.raises(ValueError, match="F_C.x. or σ0.x. ≤ 0"):
        RipplePlant(LuGre(), Ripple(profile=lambda x: (np.cos(np.asarray(x)), 2.0, 1.0)))


def test_rig_plants_need_lugre_and_a_motor_lighter_than_the_cart():
    with pytest.raises(ValueError, match="LuGre or DirectionalLuGre"):
        make_plant(GMS(), rig=Rig(ripple=Ripple()))
    with pytest.raises(ValueError, match="below the cart's total mass"):
        CompliantPlant(LuGre(), Transmission(motor_mass=2.0))
    with pytest.raises(ValueError, match="need an encoder"):
        fl.simulate(PD(676.0, 47.4), Step(0.01), 0.1, 1000.0, sensing=Sensing.ideal(),
                    rig=Rig(encoder_faults=EncoderFaults(rate=0.1)))
    with pytest.raises(ValueError, match="is not a Rig"):
        fl.simulate(PD(676.0, 47.4), Step(0.01), 0.1, 1000.0, rig={"delay": 1e-3})
