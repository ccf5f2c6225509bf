"""Tests of frictionlib.plant: the cart with LuGre friction and its stiff-stable integrator.

The reference is an independent implementation of the thesis's loop: its own right-hand side
of eqs. (5.1), (4.1)–(4.3) (ERRATA E1), integrated by scipy's Radau (rtol 1e-10, analytic
Jacobian) between control samples, with the voltage held (zero-order hold) over each period.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from frictionlib import friction as fr
from frictionlib.params import Cart, DirectionalLuGre, LuGre
from frictionlib.plant import DEFAULT_MAX_SUBSTEP, Plant
from frictionlib.references import Step
from frictionlib.simulation import simulate

# Thesis values (§5.4, ch. 5), written out again so that the reference does not read the library.
S0, S1, S2, FC, FS, VS = 1e5, 495.0, 4.6, 2.0, 2.15, 0.005
M, K, U_MAX = 2.0, 0.667, 24.0
RATE = 250.0          # the PD rate of the thesis, also used for the open-loop inputs' ZOH
DURATION = 3.0        # includes break-away on the ramp (K·2t = Fs at t ≈ 1.6 s)
Z_MAX = FS / S0

HYPOTHESIS = settings(max_examples=20, derandomize=True, deadline=None, database=None)


# -- the independent reference --------------------------------------------------------------------

def _sigma0_g(v):
    return FC + (FS - FC) * math.exp(-(v / VS) ** 2)


def _rhs(t, y, f):
    _, v, z = y
    p = abs(v) * S0 / _sigma0_g(v)
    zdot = v - p * z
    return [v, (f - S0 * z - S1 * zdot - S2 * v) / M, zdot]


def _jac(t, y, f):
    _, v, z = y
    G = _sigma0_g(v)
    dG = (FS - FC) * math.exp(-(v / VS) ** 2) * (-2.0 * v / VS ** 2)
    p = abs(v) * S0 / G
    dp = S0 * (math.copysign(1.0, v) * G - abs(v) * dG) / G ** 2 if v != 0.0 else 0.0
    dzdv = 1.0 - dp * z
    return [[0.0, 1.0, 0.0],
            [0.0, (-S1 * dzdv - S2) / M, (-S0 + S1 * p) / M],
            [0.0, dzdv, -p]]


def radau_loop(control, duration=DURATION, rate=RATE, rhs=_rhs, jac=_jac):
    """States at t_k = k/rate; u = control(t_k, x, v) saturated to ±24 V and held until t_{k+1}."""
    n = int(round(duration * rate))
    dt = 1.0 / rate
    y = np.zeros(3)
    out = [y.copy()]
    for k in range(n):
        t0 = k * dt
        u = min(U_MAX, max(-U_MAX, control(t0, y[0], y[1])))
        # Tight atol per component: x ~ 0.1 m, v ~ 0.3 m/s, z ~ 2e-5 m.
        sol = solve_ivp(rhs, (t0, t0 + dt), y, method="Radau", rtol=1e-10,
                        atol=[1e-12, 1e-10, 1e-15], jac=jac, args=(K * u,))
        assert sol.success, sol.message
        y = sol.y[:, -1]
        out.append(y.copy())
    return np.array(out)


def plant_loop(voltage, duration=DURATION, rate=RATE, max_substep=DEFAULT_MAX_SUBSTEP,
               state=(0.0, 0.0, 0.0), plant=None):
    """The library's Plant driven by the same zero-order-held open-loop voltage."""
    plant = Plant(LuGre(), Cart(), max_substep) if plant is None else plant
    n = int(round(duration * rate))
    dt = 1.0 / rate
    x, v, z = state
    out = [(x, v, z)]
    for k in range(n):
        u = min(U_MAX, max(-U_MAX, voltage(k * dt)))
        x, v, z = plant.step(x, v, z, K * u, dt)
        out.append((x, v, z))
    return np.array(out)


OPEN_LOOP = {
    "ramp 2t": lambda t: 2.0 * t,
    "10/(1+2t)": lambda t: 10.0 / (1.0 + 2.0 * t),
    "6 sin 2t": lambda t: 6.0 * math.sin(2.0 * t),
}


class LearnerPD:
    """PD as a learner writes it against the documented interface: K u = −k1 e − k2 ė."""

    def __init__(self, k1, k2):
        self.k1, self.k2 = k1, k2

    def reset(self, dt):
        pass

    def update(self, t, x_meas, v_est, ref):
        e = x_meas - ref.x
        e_dot = v_est - ref.v
        return (-self.k1 * e - self.k2 * e_dot) / 0.667


# ERRATA "Facts": poles −4±4i → (64, 11.4); −13±13i → (676, 47.4) with m = 2 kg, β = 4.6.
PD_GAINS = {"-4±4i": (64.0, 11.4), "-13±13i": (676.0, 47.4)}


@pytest.fixture(scope="module")
def radau_open_loop():
    """Radau reference for each open-loop input (about 1 s each), computed once."""
    return {name: radau_loop(lambda t, x, v, u=u: u(t)) for name, u in OPEN_LOOP.items()}


@pytest.fixture(scope="module")
def radau_pd():
    step = 0.1
    return {name: radau_loop(lambda t, x, v, k1=k1, k2=k2: (-k1 * (x - step) - k2 * v) / K)
            for name, (k1, k2) in PD_GAINS.items()}


# -- agreement with the reference: max |Δx| ≤ 2 µm ------------------------------------------------

@pytest.mark.parametrize("name", list(OPEN_LOOP))
def test_open_loop_matches_radau(name, radau_open_loop):
    ref = radau_open_loop[name]
    lib = plant_loop(OPEN_LOOP[name])
    dx = np.abs(lib[:, 0] - ref[:, 0]).max()
    # Issue 2 requirement: 2 µm. Measured ≈ 1.6 µm (ramp), 0.6 µm, 1.1 µm at the 0.1 ms sub-step.
    assert dx <= 2e-6, f"max |Δx| = {dx:.3g} m"
    # The inputs must include break-away and real motion, or the comparison says little.
    assert np.abs(ref[:, 0]).max() > 0.05
    # Velocity agrees to the same relative order (0.3 m/s peak, 2e-5 m/s ≈ 1e-4 relative).
    assert np.abs(lib[:, 1] - ref[:, 1]).max() <= 2e-5
    # Bristle deflection: 1e-7 m is 0.5 % of Fs/σ0; the error is concentrated at break-away.
    assert np.abs(lib[:, 2] - ref[:, 2]).max() <= 1e-7


@pytest.mark.parametrize("name", list(PD_GAINS))
def test_closed_loop_pd_matches_radau(name, radau_pd):
    ref = radau_pd[name]
    k1, k2 = PD_GAINS[name]
    data = simulate(LearnerPD(k1, k2), Step(0.1), DURATION, RATE).data
    dx = np.abs(data["x"].to_numpy() - ref[:, 0]).max()
    # Issue 2: 2 µm (Done-when: 5 µm for an independent loop). Measured ≈ 0.12 µm for both.
    assert dx <= 2e-6, f"max |Δx| = {dx:.3g} m"
    assert len(data) == len(ref)
    # The run must move the cart to near the target and stick (PD leaves a friction offset).
    assert 0.05 < ref[-1, 0] < 0.11


# -- measured convergence order -------------------------------------------------------------------

@pytest.mark.parametrize("name", list(OPEN_LOOP))
def test_convergence_order_is_two(name, radau_open_loop):
    ref = radau_open_loop[name]
    hs = (1e-4, 5e-5, 2.5e-5)      # 40, 80, 160 sub-steps per 4 ms control period
    errors = [np.abs(plant_loop(OPEN_LOOP[name], max_substep=h)[:, 0] - ref[:, 0]).max()
              for h in hs]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    # Second order away from velocity reversals. With the explicit midpoint predictor the
    # errors are smaller than with the former half-step predictor at every h, but where the
    # cart sticks (10/(1+2t), the kink of p(v) at v = 0) the asymptotic regime starts later:
    # orders 1.65/1.83 over 0.2–0.05 ms, hence the finer steps here. The band 1.7–2.3
    # excludes first order (1.0) with room for the kink; the Radau
    # error (~1e-13 m) is far below the smallest error here (~1e-8 m).
    for order in orders:
        assert 1.7 <= order <= 2.3, f"errors {errors}, orders {orders}"


# -- stability at any step ------------------------------------------------------------------------

def test_large_step_at_one_metre_per_second_is_stable():
    # u = 10 V: K u = 6.67 N balances Fc + σ2 v at v∞ ≈ 1.015 m/s, where p ≈ 5.1e4 1/s. With a
    # single 4 ms sub-step per sample p·h ≈ 200 ≫ 2, where forward Euler would amplify by 199.
    fri = LuGre()
    v_inf = (K * 10.0 - FC) / S2
    z_inf = float(fr.lugre_z_ss(fri, v_inf))
    assert float(fr.lugre_p(fri, v_inf)) * 4e-3 > 100
    states = plant_loop(lambda t: 10.0, max_substep=4e-3, state=(0.0, v_inf, z_inf))
    assert np.isfinite(states).all()
    assert np.abs(states[:, 2]).max() <= Z_MAX
    # The exact frozen step keeps the sliding equilibrium to rounding (relative 1e-12).
    np.testing.assert_allclose(states[:, 1], v_inf, rtol=1e-12)
    np.testing.assert_allclose(states[:, 2], z_inf, rtol=1e-10)


def test_large_step_from_rest_and_through_reversals_stays_bounded():
    # Break-away at 24 V, then a reversal from +3 m/s to −3 m/s, at 4 ms steps (p·h up to 600).
    states = plant_loop(lambda t: 24.0 if t < 1.5 else -24.0, duration=6.0, max_substep=4e-3)
    assert np.isfinite(states).all()
    # Stability, not accuracy: with p frozen over a 4 ms step z can overshoot g(v) during
    # break-away and reversal (measured up to 1.22 Fs/σ0 here); it stays of the order of the
    # bound and returns to the steady-state curve. At the default sub-step Property 1 holds
    # (next test and the property test below).
    assert np.abs(states[:, 2]).max() < 2 * Z_MAX
    # 4.5 s after the reversal (10 mechanical time constants m/σ2) the glide is at −3.045 m/s:
    # 1e-3 relative covers the e^{-10} residue of the transient.
    assert states[-1, 1] == pytest.approx(-(K * 24.0 - FC) / S2, rel=1e-3)
    assert states[-1, 2] == pytest.approx(-FC / S0, rel=1e-6)


def test_default_step_keeps_property_one_through_reversals():
    states = plant_loop(lambda t: 24.0 if t < 1.5 else -24.0)
    assert np.abs(states[:, 2]).max() <= Z_MAX


# -- property-based: Property 1 and the steady-state curve ----------------------------------------

@HYPOTHESIS
@given(voltages=st.lists(st.floats(-24.0, 24.0), min_size=2, max_size=8),
       hold=st.floats(0.02, 0.15),
       v0=st.floats(-1.0, 1.0),
       z0_fraction=st.floats(-2.0, 2.0))
def test_property_one_bristle_bound(voltages, hold, v0, z0_fraction):
    """|z(t)| ≤ max(|z(0)|, Fs/σ0) for bounded piecewise-constant inputs (Property 1)."""
    plant = Plant()
    x, v, z = 0.0, v0, z0_fraction * Z_MAX
    bound = max(abs(z), Z_MAX)
    worst = abs(z)
    h = DEFAULT_MAX_SUBSTEP
    for u in voltages:
        f = K * u
        for _ in range(int(hold / h)):
            x, v, z = plant.substep(x, v, z, f, h)
            worst = max(worst, abs(z))
    assert math.isfinite(worst)
    # The scheme is second order, not structure-preserving: started exactly on the bound at rest
    # and pushed away, z overshoots Fs/σ0 by its local truncation error, measured 2.0e-5
    # relative at 24 V (6.5e-6 at 4 V) with h = 0.1 ms, shrinking like h³ (4e-8 at 10 µs). 1e-4
    # relative (2 pm) allows that and nothing else: a larger overshoot needs p·h ≳ 1, i.e.
    # |v| ≳ 0.2 m/s, where g(v) = Fc/σ0 is already 7 % below the bound.
    assert worst <= bound * (1 + 1e-4)


@settings(max_examples=8, derandomize=True, deadline=None, database=None)
@given(u=st.one_of(st.floats(3.5, 24.0), st.floats(-24.0, -3.5)))
def test_constant_force_settles_on_the_steady_state_curve(u):
    """Above break-away (K u > Fs) the cart glides at v∞ with K u = F_ss(v∞)."""
    plant = Plant()
    fri = LuGre()
    x = v = z = 0.0
    # Mechanical time constant m/σ2 = 0.43 s; 8 s leaves e^{-18} ≈ 1.5e-8 of the transient.
    for _ in range(80):
        x, v, z = plant.step(x, v, z, K * u, 0.1)
    assert np.sign(v) == np.sign(u)
    f_ss = float(fr.steady_state_friction(fri, v))
    # 1e-6 N: the residual transient (≲ 3 m/s · 1.5e-8 · σ2) plus O(h²) error of the glide.
    assert f_ss == pytest.approx(K * u, abs=1e-6)
    assert z == pytest.approx(float(fr.lugre_z_ss(fri, v)), rel=1e-9)
    assert float(plant.friction_force(v, z)) == pytest.approx(K * u, abs=1e-6)


def test_below_break_away_the_cart_sticks_on_the_bristle_spring():
    # K u = 1.334 N < Fc: the presliding equilibrium is v = 0, σ0 z = K u.
    plant = Plant()
    x = v = z = 0.0
    for _ in range(250):
        x, v, z = plant.step(x, v, z, K * 2.0, 0.004)
    assert abs(v) < 1e-12        # presliding mode ξ ≈ 0.56, ω_n ≈ 224 rad/s: e^{-125} after 1 s
    assert S0 * z == pytest.approx(K * 2.0, rel=1e-9)
    assert abs(x) < 2 * Z_MAX    # microscopic presliding displacement only


def test_rest_is_exact():
    plant = Plant()
    assert plant.step(0.0, 0.0, 0.0, 0.0, 0.004) == (0.0, 0.0, 0.0)


# -- plant interface ------------------------------------------------------------------------------

def test_friction_force_and_rates_match_friction_module():
    plant = Plant()
    fri = LuGre()
    for v, z in ((0.0, 1e-5), (0.01, -1e-5), (-0.5, 2e-5), (1.0, 2e-5)):
        assert plant.friction_force(v, z) == pytest.approx(float(fr.lugre_force(fri, z, v)),
                                                           rel=1e-13, abs=1e-13)
        p, s2 = plant.rates(v)
        assert p == pytest.approx(float(fr.lugre_p(fri, v)), rel=1e-14)
        assert s2 == 4.6


def test_directional_friction_in_the_plant():
    neg = LuGre(Fc=1.5, Fs=1.8, sigma2=3.0)
    plant = Plant(DirectionalLuGre(LuGre(), neg))
    assert plant.rates(-0.2)[1] == 3.0 and plant.rates(0.2)[1] == 4.6
    assert plant.rates(-0.2)[0] == pytest.approx(float(fr.lugre_p(neg, -0.2)), rel=1e-14)


# -- the generic path: direction-dependent friction, δ ≠ 2, another mass -------------------------

# A DirectionalLuGre with δ = 1.5 on a 3 kg cart: the plant takes the generic rates() and
# substep() (the fused closure serves only symmetric δ = 2 models), with the constants of the
# direction of v. Written out again for the reference: (Fc, Fs, vs, σ2) for v ≥ 0 and v < 0.
DIR_POS, DIR_NEG = (2.0, 2.15, 0.005, 4.6), (1.5, 1.8, 0.004, 3.0)
DIR_DELTA, DIR_M = 1.5, 3.0


def _directional_terms(v):
    """p(v) [1/s], dp/dv, σ2 of the direction of v, eq. (4.3) with |v/vs|^δ."""
    fc, fs, vs, s2 = DIR_POS if v >= 0.0 else DIR_NEG
    r = abs(v) / vs
    e = math.exp(-r ** DIR_DELTA)
    G = fc + (fs - fc) * e
    dG = (fs - fc) * e * (-DIR_DELTA * r ** (DIR_DELTA - 1.0)) * math.copysign(1.0, v) / vs
    p = abs(v) * S0 / G
    dp = S0 * (math.copysign(1.0, v) * G - abs(v) * dG) / G ** 2 if v != 0.0 else 0.0
    return p, dp, s2


def _rhs_directional(t, y, f):
    _, v, z = y
    p, _, s2 = _directional_terms(v)
    zdot = v - p * z
    return [v, (f - S0 * z - S1 * zdot - s2 * v) / DIR_M, zdot]


def _jac_directional(t, y, f):
    _, v, z = y
    p, dp, s2 = _directional_terms(v)
    dzdv = 1.0 - dp * z
    return [[0.0, 1.0, 0.0],
            [0.0, (-S1 * dzdv - s2) / DIR_M, (-S0 + S1 * p) / DIR_M],
            [0.0, dzdv, -p]]


def test_directional_plant_with_delta_and_mass_matches_radau():
    voltage = OPEN_LOOP["6 sin 2t"]            # both directions, four reversals in 3 s
    ref = radau_loop(lambda t, x, v: voltage(t), rhs=_rhs_directional, jac=_jac_directional)
    model = DirectionalLuGre(LuGre(delta=DIR_DELTA),
                             LuGre(Fc=1.5, Fs=1.8, vs=0.004, sigma2=3.0, delta=DIR_DELTA))
    plant = Plant(model, Cart(m=DIR_M))
    assert plant.substep.__func__ is Plant.substep        # the generic path is what runs
    lib = plant_loop(voltage, plant=plant)
    # Both directions are exercised, with sliding well above v_s in each.
    assert ref[:, 1].max() > 0.05 and ref[:, 1].min() < -0.05
    dx = np.abs(lib[:, 0] - ref[:, 0]).max()
    # The 2 µm requirement of the symmetric plant (issue 2) holds here too: same scheme, same
    # sub-step. Measured 0.20 µm; the symmetric model with the positive side's constants is
    # 11 cm off, so the band does see the direction-dependent constants.
    assert dx <= 2e-6, f"max |Δx| = {dx:.3g} m"
    # v and z to the bands of test_open_loop_matches_radau (same scales: 0.3 m/s, Fs/σ0).
    assert np.abs(lib[:, 1] - ref[:, 1]).max() <= 2e-5
    assert np.abs(lib[:, 2] - ref[:, 2]).max() <= 1e-7
    # Second order, as for the fused path: halving the sub-step divides the error by about 4
    # (measured 3.8, order 1.93). 1.7–2.3 as in test_convergence_order_is_two.
    finer = plant_loop(voltage, plant=Plant(model, Cart(m=DIR_M), DEFAULT_MAX_SUBSTEP / 2))
    order = math.log2(dx / np.abs(finer[:, 0] - ref[:, 0]).max())
    assert 1.7 <= order <= 2.3, order


def test_substeps_for():
    plant = Plant(max_substep=1e-4)
    assert plant.substeps_for(0.004) == 40          # exact multiple: no extra sub-step
    assert plant.substeps_for(1 / 3000) == 4
    assert plant.substeps_for(1e-5) == 1


@pytest.mark.parametrize("bad", [0.0, -1e-4, math.nan, math.inf, "1e-4"])
def test_max_substep_validation(bad):
    with pytest.raises(ValueError, match="max_substep"):
        Plant(max_substep=bad)


def test_a_plant_is_one_scenario():
    # A list of models was a batch before the compiled engine; now it says where batches are.
    with pytest.raises(ValueError, match="one scenario.*simulate_batch"):
        Plant([LuGre(), LuGre().scaled(2.0)])
    with pytest.raises(ValueError, match="cart .* is not a Cart"):
        Plant(LuGre(), [Cart(), Cart()])
    with pytest.raises(ValueError, match="expected LuGre or DirectionalLuGre"):
        Plant("LuGre")


def test_fused_scalar_path_equals_the_generic_substep():
    # Single symmetric δ = 2 models use a fused closure; the generic method must agree. The
    # arithmetic is the same except v/vs versus v·(1/vs) (measured: bitwise equal at vs = 5 mm/s);
    # 1e-13 relative allows last-bit differences and nothing else.
    plant = Plant()
    assert plant.substep is not Plant.substep.__get__(plant)
    rng = np.random.default_rng(2)
    for _ in range(200):
        x, v, z = rng.uniform(-0.1, 0.1), rng.uniform(-1.5, 1.5), rng.uniform(-2e-5, 2e-5)
        f, h = rng.uniform(-16, 16), rng.choice([1e-5, 1e-4, 4e-3])
        fused = plant.substep(x, v, z, f, h)
        generic = Plant.substep(plant, x, v, z, f, h)
        np.testing.assert_allclose(fused, generic, rtol=1e-13, atol=1e-20)
    # A whole open-loop run through both paths.
    generic_plant = Plant()
    generic_plant.substep = Plant.substep.__get__(generic_plant)
    a = b = (0.0, 0.0, 0.0)
    for k in range(750):
        f = K * 6.0 * math.sin(2.0 * k / 250)
        a = plant.step(*a, f, 0.004)
        b = generic_plant.step(*b, f, 0.004)
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-20)
