"""Tests of frictionlib.controllers: PD, C-O-A-L, the dynamic feedback controller, observer_step.

Three kinds of oracle:

- unit level: an independent implementation of eqs. (6.2)–(6.6), (7.49)–(7.52) written here
  from the thesis (with ERRATA E2, E3) and fed the same measurement sequence;
- physics: Property 1 (|σ0 z| ≤ Fs at rest) for PD steady states, the Lyapunov function of
  Theorem 7.2 along simulated trajectories, the linear error dynamics for sine tracking;
- regressions of the misprints: E2 (printed observer sign leaves the cart stuck), E3 (m ẍ_d).
"""

import functools
import math

import numpy as np
import pytest

from frictionlib import (
    Cart,
    LuGre,
    RefSample,
    Sensing,
    Sine,
    Step,
    metrics,
    simulate,
)
from frictionlib.controllers import (
    COAL,
    PD,
    PID,
    VELOCITY_CUTOFF,
    DynamicFeedback,
    observer_step,
)

# Thesis values (§5.4, ch. 5), written out so that the oracles do not read the library.
S0, S1, S2, FC, FS, VS = 1e5, 495.0, 4.6, 2.0, 2.15, 0.005
M, K, U_MAX = 2.0, 0.667, 24.0
Z_MAX = FS / S0
RES = 2 * math.pi * 0.026 / 3600          # one encoder count, 45.4 µm (ERRATA "Not given")


def g(v):
    """g(v) of eq. (4.3) with ERRATA E1 [m]."""
    return (FC + (FS - FC) * math.exp(-(v / VS) ** 2)) / S0


def p_of(v):
    """p(v) = |v|/g(v) [1/s]."""
    return abs(v) / g(v)


# -- an independent implementation of the thesis's control laws ---------------------------------

class RefDF:
    """Eq. (7.49) with m ẍ_d (E3) and the observer of (7.51)–(7.52) (E2) or as printed (7.44)."""

    def __init__(self, alpha, beta, dt, sign=-1.0, exact=False, gamma=1e9, h=20.0, l=0.1,
                 cutoff=0.1):
        self.__dict__.update(alpha=alpha, beta=beta, dt=dt, sign=sign, exact=exact,
                             gamma=gamma, h=h, l=l, cutoff=cutoff)
        self.zs = 0.0

    def update(self, x, v, xd, vd, ad):
        a, b, h, l, gam = self.alpha, self.beta, self.h, self.l, self.gamma
        e1, e2 = x - xd, v - vd
        p = p_of(v)
        zh = math.copysign(g(v), v) if abs(v) > self.cutoff else self.zs
        u = (a * e1 + b * e2 + S0 * zh + S1 * (v - p * zh) + S2 * v + M * ad) / K
        q = (-S0 + S1 * p) * (h * e1 * b + e2 * a * l - e2 * M * h) / (gam * a * b)
        drive = v + self.sign * q
        if self.exact and p > 0:
            self.zs = drive / p + (zh - drive / p) * math.exp(-p * self.dt)
        else:
            self.zs = zh + self.dt * (drive - p * zh)
        return u, zh


class RefCOAL:
    """Eqs. (6.4)–(6.6) with H(s) = k2 s + k1 and m ẍ_d, forward Euler observer."""

    def __init__(self, k1, k2, k, dt, cutoff=0.1):
        self.k1, self.k2, self.k, self.dt, self.cutoff = k1, k2, k, dt, cutoff
        self.zs = 0.0

    def update(self, x, v, xd, vd, ad):
        e, ed = x - xd, v - vd
        p = p_of(v)
        zh = math.copysign(g(v), v) if abs(v) > self.cutoff else self.zs
        zdot = v - p * zh - self.k * e
        F_hat = S0 * zh + S1 * zdot + S2 * v
        self.zs = zh + self.dt * zdot
        return (-self.k1 * e - self.k2 * ed + F_hat + M * ad) / K, zh


def _inputs(n=400, seed=1):
    """A measurement sequence that crosses the cut-off, reverses and sits at rest."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 2e-4
    v = 0.15 * np.sin(7 * t * 2 * np.pi) + 0.01 * rng.standard_normal(n)
    v[100:140] = 0.0                          # at rest: p = 0, pure integral action
    x = 0.02 * np.sin(3 * t) + 1e-4 * rng.standard_normal(n)
    xd, vd, ad = 0.03 * np.sin(t), 0.03 * np.cos(t), -0.03 * np.sin(t)
    return t, x, v, xd, vd, ad


@pytest.mark.parametrize("sign, integrator", [("corrected", "euler"), ("corrected", "exact"),
                                              ("printed", "euler"), ("printed", "exact")])
def test_dynamic_feedback_equals_independent_implementation(sign, integrator):
    dt = 2e-4
    ctrl = DynamicFeedback.from_poles(-10 + 10j, observer_sign=sign, integrator=integrator)
    ctrl.reset(dt)
    ref = RefDF(-400.0, -40.0, dt, sign=-1.0 if sign == "corrected" else 1.0,
                exact=integrator == "exact")
    t, x, v, xd, vd, ad = _inputs()
    assert (np.abs(v) > VELOCITY_CUTOFF).sum() > 50      # the cut-off branch is exercised
    for k in range(len(t)):
        u = ctrl.update(t[k], x[k], v[k], RefSample(xd[k], vd[k], ad[k]))
        u_ref, zh_ref = ref.update(x[k], v[k], xd[k], vd[k], ad[k])
        # 1e-12 relative (plus 1e-12 of the bound Fs/σ0 for ẑ): same formulas, different
        # order of the floating-point operations.
        assert u == pytest.approx(u_ref, rel=1e-12, abs=1e-12)
        assert ctrl.z_hat == pytest.approx(zh_ref, rel=1e-12, abs=1e-12 * Z_MAX)


def test_coal_equals_independent_implementation():
    dt = 1 / 3000
    ctrl = COAL(350.0, 450.0, 1e-3)
    ctrl.reset(dt)
    ref = RefCOAL(350.0, 450.0, 1e-3, dt)
    t, x, v, xd, vd, ad = _inputs()
    for k in range(len(t)):
        u = ctrl.update(t[k], x[k], v[k], RefSample(xd[k], vd[k], ad[k]))
        u_ref, zh_ref = ref.update(x[k], v[k], xd[k], vd[k], ad[k])
        assert u == pytest.approx(u_ref, rel=1e-12, abs=1e-12)      # as above
        assert ctrl.z_hat == pytest.approx(zh_ref, rel=1e-12, abs=1e-12 * Z_MAX)


def test_pd_control_law():
    pd = PD(64.0, 11.4)
    pd.bind_model(LuGre(), Cart())
    pd.reset(4e-3)
    u = pd.update(0.0, 0.03, 0.2, RefSample(0.1, 0.05, 3.0))
    assert u == pytest.approx((-64.0 * (0.03 - 0.1) - 11.4 * (0.2 - 0.05)) / K, rel=1e-14)
    # K of the given cart (the simulation's otherwise).
    pd = PD(64.0, 11.4, cart=Cart(K=1.0))
    pd.bind_model(LuGre(), Cart())
    pd.reset(4e-3)
    assert pd.update(0.0, 0.0, 0.0, RefSample(0.1, 0.0, 0.0)) == pytest.approx(6.4, rel=1e-14)


def test_pid_control_law_against_the_rectangle_sum():
    # PID of §4.2: K u = −kp e − ki Σ e δt − kd (v − ẋ_d); the integral includes this sample's e.
    pid = PID(64.0, 400.0, 11.4)
    pid.bind_model(LuGre(), Cart())
    dt = 2e-3
    pid.reset(dt)
    rng = np.random.default_rng(3)
    total = 0.0
    for k in range(50):
        x, v, xd, vd = rng.normal(0.0, [0.01, 0.05, 0.01, 0.05])
        total += (x - xd) * dt
        u = pid.update(k * dt, x, v, RefSample(xd, vd, 1.0))
        # 1e-12 relative: the same products summed in the same order, rounding only.
        assert u == pytest.approx((-64.0 * (x - xd) - 400.0 * total - 11.4 * (v - vd)) / K,
                                  rel=1e-12, abs=1e-12)
    assert pid.integral == pytest.approx(total, rel=1e-12)
    pid.reset(dt)                                   # reset zeroes the integral
    assert pid.integral == 0.0
    # K of the given cart (the simulation's otherwise), as for PD.
    own = PID(64.0, 0.0, 0.0, cart=Cart(K=1.0))
    own.bind_model(LuGre(), Cart())
    own.reset(dt)
    assert own.update(0.0, 0.0, 0.0, RefSample(0.1, 0.0, 0.0)) == pytest.approx(6.4, rel=1e-14)


def test_pid_from_poles_and_validation():
    # Eq. (6.2) for −4 ± 4i: kp = 64 N/m, kd = 2·2·4 − 4.6 = 11.4 N·s/m (exact in binary to 1e-14).
    pid = PID.from_poles(-4 + 4j, ki=400.0)
    assert (pid.kp, pid.ki, pid.kd) == pytest.approx((64.0, 400.0, 11.4), rel=1e-14)
    assert PID.from_poles(-4 + 4j, 0.0, cart=Cart(m=1.0)).kp == pytest.approx(32.0, rel=1e-14)
    assert "ki=2.0" in repr(PID(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="kp"):
        PID("a", 1.0, 1.0)
    with pytest.raises(ValueError, match="ki"):
        PID(1.0, float("nan"), 1.0)
    with pytest.raises(ValueError):
        PID.from_poles(4 + 4j, 1.0)                 # unstable pole


def test_controllers_reject_bad_settings():
    with pytest.raises(ValueError, match="alpha"):
        DynamicFeedback(64.0, -16.0)
    with pytest.raises(ValueError, match="beta"):
        DynamicFeedback(-64.0, 0.0)
    with pytest.raises(ValueError, match="observer_sign"):
        DynamicFeedback(-64.0, -16.0, observer_sign="plus")
    with pytest.raises(ValueError, match="integrator"):
        DynamicFeedback(-64.0, -16.0, integrator="rk4")
    with pytest.raises(ValueError, match="cutoff"):
        COAL(cutoff=0.0)
    with pytest.raises(ValueError, match="k"):
        COAL(k=0.0)


# -- E2 at the unit level: the integral action at rest ---------------------------------------------

@pytest.mark.parametrize("sign, factor", [("corrected", 1.0), ("printed", -1.0)])
def test_integral_action_at_rest_is_k_i_e(sign, factor):
    # At rest (v = 0, so p = 0) the observer (7.51) gives σ0 dẑ/dt = σ0² h e1/(γ α) = k_i e1:
    # with k_i = −3.125 (E5) and e1 = −1 cm the force ramps up at +0.031 N/s, towards the
    # target. With the printed sign (7.44) it ramps the other way: positive feedback (E2).
    dt = 2e-4
    ctrl = DynamicFeedback.from_poles(-4 + 4j, observer_sign=sign)
    ctrl.reset(dt)
    ref = RefSample(0.01, 0.0, 0.0)
    u0 = ctrl.update(0.0, 0.0, 0.0, ref)
    u1 = ctrl.update(dt, 0.0, 0.0, ref)
    k_i = ctrl.integral_gain
    assert k_i == pytest.approx(-3.125, rel=1e-14)
    force_rate = K * (u1 - u0) / dt
    assert force_rate == pytest.approx(factor * k_i * (0.0 - 0.01), rel=1e-9)  # ≈ 0.031 N/s
    assert S0 * ctrl.z_hat / dt == pytest.approx(factor * 0.03125, rel=1e-9)


# -- the feedforward m ẍ_d (E3) --------------------------------------------------------------------

@pytest.mark.filterwarnings("ignore::frictionlib.design.SPRWarning")   # m = 3: k2_min = 606
@pytest.mark.parametrize("make", [lambda cart: COAL(cart=cart),
                                  lambda cart: DynamicFeedback.from_poles(-10 + 10j, cart=cart)])
@pytest.mark.parametrize("mass", [2.0, 3.0])
def test_feedforward_is_m_times_desired_acceleration(make, mass):
    cart = Cart(m=mass)
    outputs = []
    for a in (0.0, 0.7):
        ctrl = make(cart)
        ctrl.reset(2e-4)
        outputs.append(ctrl.update(0.0, 0.01, 0.02, RefSample(0.015, 0.03, a)))
    # Only the m ẍ_d term depends on ẍ_d (not the printed ẍ_d of eq. 7.49).
    assert outputs[1] - outputs[0] == pytest.approx(mass * 0.7 / K, rel=1e-12)


class PrintedFeedforwardDF(DynamicFeedback):
    """Eq. (7.49) as printed: + ẍ_d instead of + m ẍ_d (ERRATA E3)."""

    def update(self, t, x_meas, v_est, ref):
        return super().update(t, x_meas, v_est, ref._replace(a=ref.a / self._m))


class NoFeedforwardDF(DynamicFeedback):
    """Eq. (7.49) with the feedforward dropped."""

    def update(self, t, x_meas, v_est, ref):
        return super().update(t, x_meas, v_est, ref._replace(a=0.0))


class NoFeedforwardCOAL(COAL):
    """Eq. (6.6) with the feedforward dropped."""

    def update(self, t, x_meas, v_est, ref):
        return super().update(t, x_meas, v_est, ref._replace(a=0.0))


def _peak_sine_error(ctrl, rate):
    result = simulate(ctrl, Sine(0.1, 1.0), 2 * math.pi, rate, sensing=Sensing.ideal())
    return metrics.tracking_error(result, start=2.0)["max"]


def test_e3_dynamic_feedback_tracks_a_sine_with_m_times_acceleration():
    # Ideal sensing, exact model, −10±10i, 0.1 sin t (ERRATA E3: ≈ 0.01 mm; measured 0.0093 mm).
    # 0.05 mm: five times the E3 value, still a fifth of the printed version's error.
    exact = _peak_sine_error(DynamicFeedback.from_poles(-10 + 10j), 5000)
    assert exact < 0.05e-3
    # A missing feedforward force d(t) acts on the linear error dynamics m ë − β ė − α e = d;
    # at ω = 1 rad/s the gain is 1/|m (i)² − β i − α| = 1/|398 + 40i| = 1/400 m/N.
    gain = 1.0 / abs(M * 1j ** 2 - (-40.0) * 1j - (-400.0))
    printed = _peak_sine_error(PrintedFeedforwardDF.from_poles(-10 + 10j), 5000)
    dropped = _peak_sine_error(NoFeedforwardDF.from_poles(-10 + 10j), 5000)
    # (m − 1)·0.1 N and m·0.1 N missing: 0.25 mm and 0.50 mm (ERRATA E3: ≈ 0.26 mm printed).
    # 10 %: the friction compensation's own residual (≈ 0.01 mm, the exact run) adds to it.
    assert printed == pytest.approx((M - 1) * 0.1 * gain, rel=0.10)
    assert dropped == pytest.approx(M * 0.1 * gain, rel=0.10)
    assert printed > 10 * exact


def test_e3_coal_tracks_better_with_the_feedforward():
    # C-O-A-L (350, 450) at 3 kHz: measured 0.17 mm with m ẍ_d, 0.36 mm without. The factor
    # 1.5 leaves room for the observer's own error, which dominates at the reversals.
    with_ff = _peak_sine_error(COAL(), 3000)
    without = _peak_sine_error(NoFeedforwardCOAL(), 3000)
    assert without > 1.5 * with_ff


# -- the cut-off ----------------------------------------------------------------------------------

@pytest.mark.parametrize("make", [lambda **kw: COAL(**kw),
                                  lambda **kw: DynamicFeedback.from_poles(-4 + 4j, **kw)])
def test_cutoff_sets_z_hat_to_its_steady_state(make):
    ref = RefSample(0.0, 0.0, 0.0)
    for v, expected in ((0.2, g(0.2)), (-0.2, -g(0.2)), (0.1000001, g(0.1000001)),
                        (-1.5, -g(1.5)), (0.1, 0.0), (-0.05, 0.0)):
        ctrl = make()
        ctrl.reset(2e-4)
        ctrl.update(0.0, 0.0, v, ref)
        # g(v) sgn(v) = v/p(v) in the library: equal to 1e-14 relative.
        assert ctrl.z_hat == pytest.approx(expected, rel=1e-14, abs=0), v
    # The cut-off is a parameter: at 0.3 m/s the state (0) is used for v = 0.2.
    ctrl = make(cutoff=0.3)
    ctrl.reset(2e-4)
    ctrl.update(0.0, 0.0, 0.2, ref)
    assert ctrl.z_hat == 0.0


def test_cutoff_along_a_simulated_run():
    result = simulate(DynamicFeedback.from_poles(-10 + 10j), Step(0.1), 0.5, 5000,
                      sensing=Sensing.ideal())
    d = result.data
    fast = d[d.v_est.abs() > 0.1]
    assert len(fast) > 100
    expected = np.array([math.copysign(g(v), v) for v in fast.v_est])
    np.testing.assert_allclose(fast.z_hat, expected, rtol=1e-14, atol=0)


# -- observer_step: exact vs forward Euler ---------------------------------------------------------

def test_observer_step_exact_is_the_exact_solution():
    for z0, drive, p, dt in ((1e-5, 0.02, 3000.0, 2e-4), (-2e-5, -0.1, 5e4, 2e-4),
                             (0.0, 0.01, 1e-3, 1e-4)):
        z_ss = drive / p
        expected = z_ss + (z0 - z_ss) * math.exp(-p * dt)
        # 1e-12 relative (1e-9 at p·dt = 1e-7, where the closed form itself cancels).
        assert observer_step(z0, drive, p, dt, exact=True) == pytest.approx(expected, rel=1e-9)
        assert observer_step(z0, drive, p, dt, exact=False) == z0 + dt * (drive - p * z0)
    # p = 0 (at rest): both are ẑ + dt·drive, the integral action.
    assert observer_step(1e-6, 0.3, 0.0, 1e-3, exact=True) == pytest.approx(1e-6 + 3e-4,
                                                                             rel=1e-15)
    # Around the switch at p·dt = x = 1e-8 (below it the series 1 − x/2 replaces
    # (1 − e^{−x})/x, which is 0/0 at p = 0): both sides equal the closed form evaluated
    # with expm1 here. The series drops x²/6 ≤ 1.7e-17 relative, so 1e-15 is rounding only.
    z0, drive, dt = 3e-6, 0.05, 2e-4
    for x in (2e-10, 0.999e-8, 1.001e-8, 1e-6):
        p = x / dt
        exact = z0 + dt * (drive - p * z0) * (-math.expm1(-x) / x)
        assert observer_step(z0, drive, p, dt, exact=True) == pytest.approx(exact, rel=1e-15)


@pytest.mark.parametrize("p_dt", [0.5, 1.0, 1.9, 2.1, 3.0, 10.0])
def test_observer_step_stability(p_dt):
    dt = 2e-4
    p = p_dt / dt
    drive = 0.01                                  # steady state drive/p
    z_ss = drive / p
    z_exact = z_euler = z_ss + 1e-5               # start off the steady state
    dev_exact, dev_euler = [], []
    for _ in range(30):
        z_exact = observer_step(z_exact, drive, p, dt, exact=True)
        z_euler = observer_step(z_euler, drive, p, dt, exact=False)
        dev_exact.append(z_exact - z_ss)
        dev_euler.append(z_euler - z_ss)
    dev_exact, dev_euler = np.abs(dev_exact), np.abs(dev_euler)
    # Exact: decays monotonically by e^{−p dt} per step, at any p·dt, and never overshoots.
    assert np.all(np.diff(dev_exact) <= 0)
    assert dev_exact[0] == pytest.approx(1e-5 * math.exp(-p_dt), rel=1e-6)
    # Euler multiplies the deviation by (1 − p·dt): stable below 2, growing above
    # (ERRATA "Facts": f_s > 2 500 Hz at the 0.1 m/s cut-off).
    if p_dt < 2:
        assert dev_euler[-1] < dev_euler[0]
    else:
        assert np.all(np.diff(dev_euler) > 0)
        assert dev_euler[-1] > 1e-5 * abs(1 - p_dt) ** 29 * 0.99
    if p_dt == 10.0:
        # Euler: ×9 per step; exact: e^{−10} per step, down to the rounding of z_ss (2e-7 m).
        assert dev_euler[-1] / 1e-5 > 1e20
        assert dev_exact[-1] <= 1e-15 * z_ss


def test_exact_observer_keeps_tracking_where_euler_fails():
    # 2 kHz: p·dt = 5 000 s⁻¹ · 0.5 ms = 2.5 just below the 0.1 m/s cut-off, so the thesis's
    # Euler observer is unstable there; the exact update (§8.2) is not. Measured: Euler 15.6 mm
    # peak error with |ẑ| up to 5.7 mm (≫ Fs/σ0 = 21.5 µm); exact 0.028 mm.
    def run(integrator):
        ctrl = DynamicFeedback.from_poles(-10 + 10j, integrator=integrator)
        return simulate(ctrl, Sine(0.1, 1.0), 2 * math.pi, 2000, sensing=Sensing.ideal())
    euler, exact = run("euler"), run("exact")
    assert metrics.tracking_error(euler, start=2.0)["max"] > 1e-3
    assert euler.data.z_hat.abs().max() > 10 * Z_MAX
    assert metrics.tracking_error(exact, start=2.0)["max"] < 0.1e-3
    assert exact.data.z_hat.abs().max() <= Z_MAX * (1 + 1e-9)


# -- model mismatch --------------------------------------------------------------------------------
# (Batches of these controllers equal their single runs: tests/test_engine.py, which runs every
# built-in controller variant in one simulate_batch against simulate(engine="python").)

def test_model_mismatch_is_one_keyword_away():
    plant = LuGre().scaled(1.2)
    args = (Step(0.1), 1.0, 5000)
    # The controller's own model is kept when the simulation's friction differs …
    own = simulate(DynamicFeedback.from_poles(-10 + 10j, friction=LuGre()), *args, friction=plant)
    # … which is the same as giving the plant's friction separately.
    sep = simulate(DynamicFeedback.from_poles(-10 + 10j), *args, friction=LuGre(),
                   plant_friction=plant)
    np.testing.assert_array_equal(own.data.to_numpy(), sep.data.to_numpy())
    assert own.settings["plant_friction"] == plant
    # With the exact model (both ×1.2) the run differs.
    matched = simulate(DynamicFeedback.from_poles(-10 + 10j), *args, friction=plant)
    assert np.abs(matched.data.x - own.data.x).max() > 1e-4


def test_model_mismatch_leaves_a_steady_state_error():
    def sse(scale):
        result = simulate(DynamicFeedback.from_poles(-10 + 10j), Step(0.1), 5.0, 5000,
                          sensing=Sensing.ideal(), plant_friction=LuGre().scaled(scale))
        return abs(metrics.steady_state_error(result)["error"])
    # Exact model: measured 0.6 µm (the integral action is slow but the estimate is exact);
    # 5 µm is the agreement level. ±20 % friction: measured 0.23 mm and 0.99 mm.
    assert sse(1.0) < 5e-6
    assert sse(0.8) > 0.1e-3 and sse(1.2) > 0.1e-3


# -- PD steady states: Property 1 and the stopping point -------------------------------------------

def _pd_sse(pole, step):
    result = simulate(PD.from_poles(pole), Step(step), 5.0, 250, sensing=Sensing.ideal())
    d = result.data
    assert abs(d.v.iloc[-1]) < 1e-9                     # at rest
    return metrics.steady_state_error(result)["error"], metrics.saturation_fraction(result)


PD_CASES = [(pole, step) for pole in (-2 + 4j, -4 + 4j, -10 + 10j, -13 + 13j, -20 + 20j, -8 + 2j,
                                      -6 + 1j)
            for step in (0.005, 0.01, 0.05, 0.1, -0.1)]


@pytest.mark.parametrize("pole, step", PD_CASES)
def test_pd_steady_state_error_is_within_the_static_bound(pole, step):
    k1 = PD.from_poles(pole).k1
    err, _ = _pd_sse(pole, step)
    # At rest K u = −k1 e is balanced by σ0 z, and |z| ≤ Fs/σ0 (Property 1): |e| ≤ Fs/k1.
    # 1e-6 relative: the bristle bound holds to integrator accuracy (tests/test_plant.py).
    assert abs(err) <= FS / k1 * (1 + 1e-6)
    if k1 * abs(step) < FC:
        # Below the Coulomb level the cart never slides: the error is the step less the
        # presliding displacement, which the underdamped bristles (ξ ≈ 0.56, ERRATA E6) may
        # overshoot up to twice the static deflection k1|step|/σ0 (measured 26 µm at −8±2i,
        # 1 cm). Steps with Fc ≤ k1|step| < Fs (e.g. −2±4i at 5 cm, 2.0 N) are not included:
        # LuGre creeps under such forces (measured 0.13 mm).
        assert abs(step) - 2 * k1 * abs(step) / S0 <= abs(err) <= abs(step)


@pytest.mark.parametrize("pole", [-8 + 2j, -6 + 1j])
@pytest.mark.parametrize("step", [0.05, 0.1, -0.1])
def test_well_damped_pd_stops_between_fc_and_fs_over_k1(pole, step):
    # ζ ≈ 0.97–0.99: a slow, non-overshooting approach, where the cart stops as soon as k1|e|
    # falls to the friction level: Fc/k1 ≤ |e| ≤ Fs/k1 (the thesis's static band).
    k1 = PD.from_poles(pole).k1
    err, _ = _pd_sse(pole, step)
    assert FC / k1 <= abs(err) <= FS / k1 * (1 + 1e-6)
    assert math.copysign(1.0, err) == -math.copysign(1.0, step)     # short of the target


@pytest.mark.parametrize("pole, step", [(-4 + 4j, 0.1), (-4 + 4j, 0.05), (-4 + 4j, 0.2),
                                        (-2 + 4j, 0.1), (-10 + 10j, 0.03)])
def test_underdamped_pd_stops_below_fc_over_k1_by_the_coulomb_overshoot(pole, step):
    # The lower edge Fc/k1 of the static band is not a bound for an underdamped design. While
    # sliding, the distance d to go obeys m d̈ + (k2 + σ2) ḋ + k1 d = Fc (Coulomb friction), a
    # damped oscillator about d* = Fc/k1 with the design poles; the cart stops (and sticks,
    # as k1 d < Fs) at its first extremum, d* − (|step| − d*)·exp(−π ζ/√(1 − ζ²)).
    # At −4±4i, 10 cm: 31.25 − 68.75·e^{−π} = 28.28 mm, the 28.3 % of fig. 6.1 ("about 30 %").
    b1, b2 = -pole.real, abs(pole.imag)
    zeta = b1 / math.hypot(b1, b2)
    k1 = PD.from_poles(pole).k1
    d_star = FC / k1
    predicted = d_star - (abs(step) - d_star) * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    err, saturation = _pd_sse(pole, step)
    assert saturation == 0.0                              # the oscillator model holds throughout
    # The Stribeck excess Fs − Fc acts only in the last mm/s of the approach: it cannot shift
    # the stop by more than (Fs − Fc)/k1 and shifts it by ≤ 8 % of that in these cases
    # (measured 0.00, 0.18, 0.09, 0.15, 0.005 mm); the band is a quarter of it.
    assert abs(err) == pytest.approx(predicted, abs=0.25 * (FS - FC) / k1)
    assert abs(err) < d_star


# -- ERRATA E2: the observer sign decides break-away under quantised sensing -----------------------

@functools.cache
def _e2_run(sign, phase):
    """1 cm step, −4±4i, 20 s at 5 kHz, the thesis's quantised sensing (N = 25, a = 60)."""
    ctrl = DynamicFeedback.from_poles(-4 + 4j, observer_sign=sign)
    return simulate(ctrl, Step(0.01), 20.0, 5000,
                    sensing=Sensing.quantised(25, 60, encoder_phase=phase)).data


# Why the phase matters: from rest, presliding moves the cart by at most 21.5 µm ≈ Fs/σ0 within
# 20 s (8.7 µm with the printed sign), less than one count (45.4 µm). The encoder reports the
# first count only once x > (1 − φ)·45.4 µm, i.e. for φ > ≈ 0.53 with the corrected observer.
# Below that neither controller breaks away within 20 s (measured: φ = 0.5 stays stuck; 0.55 and
# 0.58 do break away, at 17.8 s, so "φ < 0.6" is a conservative edge): the controller sees
# e = −1 cm, v = 0, and only the integral action acts, k_i e = 0.031 N/s on top of α e = 0.64 N,
# which needs (2.15 − 0.64)/0.031 ≈ 48 s to reach Fs. (Measured at φ = 0: the first count is
# crossed at 37.6 s, at K u ≈ 1.75 N < Fs, because LuGre creeps under a sustained sub-Fs force —
# x = 45 µm while z = 17.5 µm — helped by the 0.125 N DAC steps; 39.7 s without the DAC.) So the
# regression pins φ = 0.7, where the first count is crossed, and sweeps 0.6–0.8. The printed
# sign's 8.7 µm crosses the first count only for φ > 0.81 (at 0.8 the margin is 0.4 µm).
E2_PHASES = (0.6, 0.7, 0.8)


def test_e2_corrected_observer_breaks_away_and_settles_printed_stays_stuck():
    corrected = _e2_run("corrected", 0.7)
    printed = _e2_run("printed", 0.7)
    # Corrected: breaks away (measured at 9.6 s) and settles near 1 cm (measured 10.25 mm).
    # 5 % of the step (0.5 mm, 11 counts): the thesis reports ≈ 10 % at 1 cm (fig. 7.3) and
    # quantised steady states vary with the phase by a few counts (ERRATA "Not given").
    assert abs(corrected.x.iloc[-1] - 0.01) < 0.05 * 0.01
    tail = corrected[corrected.t >= 18.0]
    assert tail.x.max() - tail.x.min() <= RES          # at rest within one count for 2 s
    # Printed sign: never leaves presliding (measured max |x| = 8.7 µm).
    assert printed.x.abs().max() < RES


@pytest.mark.parametrize("phase", E2_PHASES)
def test_e2_across_encoder_phases(phase):
    corrected = _e2_run("corrected", phase)
    printed = _e2_run("printed", phase)
    # Corrected: moves most of the way and ends near 1 cm (at φ = 0.6 it breaks away only at
    # 17.6 s and is still settling at 20 s: measured 10.23 mm). Band as above.
    assert corrected.x.max() > 0.005
    assert abs(corrected.x.iloc[-1] - 0.01) < 0.05 * 0.01
    # Printed: stuck, |x| below one count for the whole 20 s.
    assert printed.x.abs().max() < RES


# -- Theorem 7.2 made numeric ----------------------------------------------------------------------

def _lyapunov_along(ctrl, rate, max_substep=1e-5, step=0.01, duration=2.0):
    """U(t) = eᵀ P e + γ z̃²/2 with z̃ = z − ẑ along an ideal-sensing run with the exact model."""
    result = simulate(ctrl, Step(step), duration, rate, sensing=Sensing.ideal(),
                      max_substep=max_substep)
    d = result.data
    # Preconditions of the theorem: ẑ follows its observer throughout (|v| below the cut-off,
    # where ẑ would be reset) and the voltage is not saturated.
    assert d.v.abs().max() < VELOCITY_CUTOFF
    assert d.u_cmd.abs().max() < U_MAX
    P = ctrl.lyapunov_matrix()
    e1 = (d.x - d.x_d).to_numpy()
    e2 = (d.v - d.v_d).to_numpy()
    z_tilde = (d.z - d.z_hat).to_numpy()
    return P[0, 0] * e1 ** 2 + 2 * P[0, 1] * e1 * e2 + P[1, 1] * e2 ** 2 \
        + ctrl.gamma * z_tilde ** 2 / 2


def _largest_rise(U):
    """Largest increase of U above its running minimum (0 for a non-increasing sequence)."""
    return float(np.max(U - np.minimum.accumulate(U)))


@pytest.mark.parametrize("pole", [-4 + 4j, -10 + 10j])
def test_theorem_7_2_lyapunov_function_is_non_increasing(pole):
    # dU/dt = −eᵀ T e − γ p z̃² ≤ 0 in continuous time (ERRATA E8). The simulation integrates the
    # plant exactly with p frozen over 10 µs sub-steps, but holds the voltage over each 50 µs
    # sample (20 kHz) and advances ẑ with v frozen over the sample ('exact' integrator), so U
    # may rise by an integration error. Measured largest rise above the running minimum:
    # 4.6e-6 U(0) at −4±4i, 3.0e-3 U(0) at −10±10i (during break-away, in the z̃ term), while
    # U falls by 6–7 decades. 1e-2 U(0) bounds the worst case with a factor 3; the next test
    # shows the rise is an integration error: it vanishes as the sample time shrinks.
    ctrl = DynamicFeedback.from_poles(pole, integrator="exact")
    U = _lyapunov_along(ctrl, 20000)
    assert _largest_rise(U) <= 1e-2 * U[0]
    assert U[-1] < 1e-5 * U[0]
    assert np.all(np.isfinite(U)) and U.min() >= 0


def test_theorem_7_2_violation_shrinks_with_the_sample_time():
    # −10±10i: the rise at 40 kHz must be less than half that at 20 kHz (measured 5.3× smaller),
    # i.e. at least first order in dt, as the frozen-velocity update of ẑ is.
    rises = [_largest_rise(_lyapunov_along(DynamicFeedback.from_poles(-10 + 10j,
                                                                      integrator="exact"), rate))
             for rate in (20000, 40000)]
    assert rises[0] > 0
    assert rises[1] < 0.5 * rises[0]

