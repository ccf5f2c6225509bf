"""Tests of frictionlib.friction: static maps, Dahl, LuGre (eqs. 4.1–4.3, 5.2 with ERRATA E1)."""

import math

import numpy as np
import pytest

from frictionlib import friction as fr
from frictionlib.params import GMS, DirectionalLuGre, ElastoPlastic, LuGre

LUGRE = LuGre()
V = np.array([-1.0, -0.02, -0.005, -1e-4, 0.0, 1e-4, 0.005, 0.02, 1.0])


# -- steady-state curve, ERRATA E1 ---------------------------------------------------------------

def test_steady_state_at_zero_plus_is_static_friction_not_the_misprint():
    # ERRATA E1: F_ss(0+) → Fs = 2.15 N. The printed (Fs + Fc) form would give Fs + 2 Fc = 6.15 N.
    f0 = float(fr.steady_state_friction(LUGRE, 1e-12))
    assert f0 == pytest.approx(2.15, abs=1e-9)   # σ2 v = 4.6e-12 N is below this band
    assert abs(f0 - 6.15) > 3.9
    assert float(fr.steady_state_friction(LUGRE, -1e-12)) == pytest.approx(-2.15, abs=1e-9)


def test_steady_state_values():
    # At v = vs: Fc + (Fs − Fc)/e + σ2 vs; far above vs: Fc + σ2 v (Stribeck term e^{-40000}).
    assert float(fr.steady_state_friction(LUGRE, 0.005)) == \
        pytest.approx(2.0 + 0.15 / math.e + 4.6 * 0.005, rel=1e-14)
    assert float(fr.steady_state_friction(LUGRE, 1.0)) == pytest.approx(2.0 + 4.6, rel=1e-14)
    assert float(fr.steady_state_friction(LUGRE, 0.0)) == 0.0


def test_steady_state_is_odd_and_has_the_stribeck_dip():
    v = np.linspace(1e-5, 0.05, 2000)
    f = fr.steady_state_friction(LUGRE, v)
    np.testing.assert_allclose(fr.steady_state_friction(LUGRE, -v), -f, rtol=0, atol=0)
    # Near 0 the Stribeck term is flat (e^{-(v/vs)^2} has zero slope) so σ2 v lifts the curve a
    # little; then the Stribeck drop dominates; beyond the minimum the viscous term takes over.
    i = int(np.argmin(f))
    j = int(np.argmax(f[:i]))
    assert 0 < j < i < len(v) - 1
    assert np.all(np.diff(f[: j + 1]) > 0)
    assert np.all(np.diff(f[j: i + 1]) < 0) and np.all(np.diff(f[i:]) > 0)
    assert LUGRE.Fc < f.min() < LUGRE.Fs


def test_steady_state_equals_force_at_z_ss():
    # With z = z_ss the bristle derivative vanishes and F = σ0 g sgn v + σ2 v = F_ss.
    z = fr.lugre_z_ss(LUGRE, V)
    np.testing.assert_allclose(fr.lugre_zdot(LUGRE, z, V), 0.0, atol=1e-15)
    np.testing.assert_allclose(fr.lugre_force(LUGRE, z, V), fr.steady_state_friction(LUGRE, V),
                               rtol=1e-13, atol=1e-13)


# -- LuGre building blocks ---------------------------------------------------------------------

def test_g_and_p():
    g = fr.lugre_g(LUGRE, V)
    # σ0 g(0) = Fs, σ0 g(±∞) = Fc: g ranges over [Fc/σ0, Fs/σ0].
    assert float(fr.lugre_g(LUGRE, 0.0)) == pytest.approx(2.15e-5, rel=1e-15)
    assert float(fr.lugre_g(LUGRE, 1.0)) == pytest.approx(2.0e-5, rel=1e-15)
    assert np.all(g >= LUGRE.Fc / LUGRE.sigma0) and np.all(g <= LUGRE.Fs / LUGRE.sigma0)
    np.testing.assert_array_equal(g, fr.lugre_g(LUGRE, -V))          # even
    p = fr.lugre_p(LUGRE, V)
    np.testing.assert_allclose(p, np.abs(V) / g, rtol=1e-15)
    assert float(fr.lugre_p(LUGRE, 0.0)) == 0.0
    # ERRATA "Facts": at 0.1 m/s p ≈ 0.1 / 2.0e-5 = 5000 1/s; at 1 m/s ≈ 5e4 1/s.
    assert float(fr.lugre_p(LUGRE, 0.1)) == pytest.approx(5000.0, rel=1e-12)
    assert float(fr.lugre_p(LUGRE, 1.0)) == pytest.approx(5e4, rel=1e-12)


def test_z_ss_is_signed_g():
    z = fr.lugre_z_ss(LUGRE, V)
    np.testing.assert_array_equal(z, fr.lugre_g(LUGRE, V) * np.sign(V))
    assert float(fr.lugre_z_ss(LUGRE, 0.0)) == 0.0
    assert np.all(np.abs(z) <= LUGRE.z_max)


def test_zdot_and_force_formulas():
    z = np.array([-2e-5, 1e-5, 0.0, 2.1e-5])
    v = np.array([0.01, -0.3, 0.0, 1.0])
    p = np.abs(v) / fr.lugre_g(LUGRE, v)
    zdot = v - p * z
    np.testing.assert_allclose(fr.lugre_zdot(LUGRE, z, v), zdot, rtol=1e-15)
    np.testing.assert_allclose(fr.lugre_force(LUGRE, z, v),
                               1e5 * z + 495.0 * zdot + 4.6 * v, rtol=1e-14)
    # At rest friction is the bristle spring alone.
    assert float(fr.lugre_force(LUGRE, 1e-5, 0.0)) == pytest.approx(1.0, rel=1e-15)


def test_stribeck_exponent():
    fr1 = LuGre(delta=1.0)
    v = 0.01
    expect = (2.0 + 0.15 * math.exp(-v / 0.005)) / 1e5
    assert float(fr.lugre_g(fr1, v)) == pytest.approx(expect, rel=1e-14)
    assert float(fr.stribeck(v, 2.0, 2.15, 0.005, 0.0, delta=1.0)) == \
        pytest.approx(2.0 + 0.15 * math.exp(-2.0), rel=1e-14)


# -- vectorisation -------------------------------------------------------------------------------

@pytest.mark.parametrize("func", [fr.lugre_g, fr.lugre_p, fr.lugre_z_ss, fr.steady_state_friction])
def test_vectorised_over_any_shape(func):
    v = np.linspace(-0.5, 0.5, 24).reshape(2, 3, 4)
    out = func(LUGRE, v)
    assert out.shape == v.shape
    np.testing.assert_array_equal(out.ravel(), [float(func(LUGRE, float(x))) for x in v.ravel()])


def test_vectorised_force_broadcasts():
    z = np.linspace(-2e-5, 2e-5, 5)[:, None]
    v = np.linspace(-0.1, 0.1, 7)[None, :]
    f = fr.lugre_force(LUGRE, z, v)
    assert f.shape == (5, 7)
    assert f[2, 3] == float(fr.lugre_force(LUGRE, 0.0, 0.0))
    assert f[4, 6] == pytest.approx(float(fr.lugre_force(LUGRE, 2e-5, 0.1)), rel=1e-15)


def test_accepts_lists_and_scalars():
    assert np.asarray(fr.steady_state_friction(LUGRE, [0.1, -0.1])).shape == (2,)
    assert np.ndim(fr.lugre_p(LUGRE, 0.1)) == 0


# -- direction-dependent friction ----------------------------------------------------------------

def test_directional_model_uses_the_side_of_the_velocity():
    neg = LuGre(Fc=1.5, Fs=1.8, sigma2=3.0)
    d = DirectionalLuGre(LuGre(), neg)
    v = np.array([-0.2, -1e-3, 0.0, 1e-3, 0.2])
    ss = fr.steady_state_friction(d, v)
    np.testing.assert_allclose(ss[v > 0], fr.steady_state_friction(LUGRE, v[v > 0]), rtol=1e-15)
    np.testing.assert_allclose(ss[v < 0], fr.steady_state_friction(neg, v[v < 0]), rtol=1e-15)
    # v = 0 belongs to the positive side (σ0 g(0) = Fs of the positive model).
    assert float(fr.lugre_g(d, 0.0)) == pytest.approx(2.15e-5, rel=1e-15)
    z = fr.lugre_z_ss(d, v)
    np.testing.assert_allclose(fr.lugre_force(d, z, v), ss, rtol=1e-13, atol=1e-13)


def test_rejects_unknown_model():
    with pytest.raises(ValueError, match="LuGre"):
        fr.lugre_g({"sigma0": 1e5}, 0.1)


# -- classical static maps and Dahl ---------------------------------------------------------------

def test_coulomb_and_viscous():
    v = np.array([-2.0, 0.0, 3.0])
    np.testing.assert_array_equal(fr.coulomb(v, 2.0), [-2.0, 0.0, 2.0])
    np.testing.assert_array_equal(fr.viscous(v, 4.6), 4.6 * v)


def test_static_coulomb_viscous():
    v = np.array([-0.1, 0.0, 0.0, 0.0, 0.1])
    applied = np.array([0.0, 1.0, 5.0, -5.0, 0.0])
    f = fr.static_coulomb_viscous(v, 2.0, 2.15, 4.6, applied_force=applied)
    # Sliding: Fc sgn v + σ2 v; at rest: balances the applied force up to ±Fs.
    np.testing.assert_allclose(f, [-2.46, 1.0, 2.15, -2.15, 2.46], rtol=1e-14)


def test_stribeck_limits():
    assert float(fr.stribeck(1e-12, 2.0, 2.15, 0.005)) == pytest.approx(2.15, rel=1e-12)
    assert float(fr.stribeck(10.0, 2.0, 2.15, 0.005, 4.6)) == pytest.approx(48.0, rel=1e-14)
    assert float(fr.stribeck(0.0, 2.0, 2.15, 0.005, 4.6)) == 0.0
    v = np.linspace(-0.1, 0.1, 11)
    np.testing.assert_array_equal(fr.stribeck(v, 2.0, 2.15, 0.005, 4.6),
                                  fr.steady_state_friction(LUGRE, v))


def test_dahl():
    sigma0, Fc = 1e5, 2.0
    # Steady state z = Fc/σ0 sgn v, force Fc sgn v.
    for v in (0.001, 0.5, -0.3):
        z_ss = Fc / sigma0 * math.copysign(1.0, v)
        assert float(fr.dahl_zdot(z_ss, v, sigma0, Fc)) == pytest.approx(0.0, abs=1e-15)
        assert float(fr.dahl_force(z_ss, sigma0)) == pytest.approx(math.copysign(Fc, v))
    # Rate independence: dz/dx = ż/v is the same at any speed of the same sign.
    z = np.linspace(-2e-5, 2e-5, 9)
    slope_slow = fr.dahl_zdot(z, 1e-3, sigma0, Fc) / 1e-3
    slope_fast = fr.dahl_zdot(z, 1.0, sigma0, Fc) / 1.0
    np.testing.assert_allclose(slope_slow, slope_fast, rtol=1e-12)
    # At rest nothing changes.
    np.testing.assert_array_equal(fr.dahl_zdot(z, 0.0, sigma0, Fc), 0.0)


# -- after LuGre: elasto-plastic (Dupont et al. 2002) and GMS (Al-Bender et al. 2005) ----------

EP = ElastoPlastic()          # thesis numbers, z_ba = 0.5 Fc/σ0 = 10 µm
GMS6 = GMS()                  # six blocks mimicking the thesis-LuGre virgin curve


def test_ep_alpha_regions():
    g0 = float(fr.lugre_g(EP, 1e-4))               # z_max at 0.1 mm/s ≈ 21.5 µm
    z = np.array([0.0, 5e-6, EP.z_ba, 0.5 * (EP.z_ba + g0), g0, 3e-5])
    a = fr.ep_alpha(EP, z, 1e-4)
    # 0 in the stiction region, ½ half-way, 1 from z_max on (the sine ramp of Dupont et al.).
    np.testing.assert_allclose(a, [0.0, 0.0, 0.0, 0.5, 1.0, 1.0], atol=1e-12)
    # Moving against the deflection: elastic whatever z is.
    np.testing.assert_array_equal(fr.ep_alpha(EP, z, -1e-4), 0.0)
    np.testing.assert_array_equal(fr.ep_alpha(EP, -z, 1e-4), 0.0)
    # Odd symmetry, continuity at both edges and monotone in between.
    np.testing.assert_array_equal(fr.ep_alpha(EP, -z, -1e-4), a)
    zz = np.linspace(EP.z_ba, g0, 2001)
    aa = fr.ep_alpha(EP, zz, 1e-4)
    assert aa[0] == pytest.approx(0.0, abs=1e-12) and aa[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(aa) >= 0) and np.max(np.diff(aa)) < 2e-3


def test_ep_rate_is_elastic_inside_and_lugre_beyond():
    v = np.array([1e-4, 0.01, -0.3])
    z_in = 0.5 * EP.z_ba * np.sign(v)
    np.testing.assert_array_equal(fr.ep_zdot(EP, z_in, v), v)      # dz/dt = v: pure bending
    z_out = 1.05 * fr.lugre_z_ss(EP, v)
    np.testing.assert_allclose(fr.ep_zdot(EP, z_out, v), fr.lugre_zdot(EP.lugre, z_out, v),
                               rtol=1e-14)


def test_ep_and_gms_steady_state_is_the_stribeck_curve():
    # Constant velocity: z = z_ss (EP) or every block on its threshold (GMS) is a rest point
    # of the state and F is the corrected eq. (5.2) (ERRATA E1), as for LuGre.
    v = np.array([-1.0, -0.02, -1e-4, 1e-4, 0.005, 0.02, 1.0])
    F_ss = fr.steady_state_friction(LUGRE, v)
    z = fr.lugre_z_ss(EP, v)
    np.testing.assert_allclose(fr.ep_zdot(EP, z, v), 0.0, atol=1e-15)   # v − v: rounding of 1 m/s
    np.testing.assert_allclose(fr.ep_force(EP, z, v), F_ss, rtol=1e-13)
    s = fr.gms_threshold(GMS6, v)
    zg = np.sign(v)[:, None] * np.array(GMS6.alpha) * s[:, None] / np.array(GMS6.stiffness)
    np.testing.assert_allclose(fr.gms_zdot(GMS6, zg, v), 0.0, atol=1e-16)
    np.testing.assert_allclose(fr.gms_force(GMS6, zg, v), F_ss, rtol=1e-13)
    for model in (EP, GMS6):
        np.testing.assert_array_equal(fr.steady_state_friction(model, v), F_ss)


def test_advance_at_constant_velocity_reaches_the_steady_state():
    # Any model, any start: after a long time at constant v the friction is F_ss(v). For GMS
    # the blocks reach their thresholds after at most 2 z_max of travel; LuGre/EP decay as
    # e^{−p t}, slowest at 2 mm/s (p ≈ 95 1/s: after 1 s, e^{−95} of the start; band 1e-9).
    for model in (LUGRE, EP, GMS6):
        for v in (-0.05, 2e-3, 0.3):
            z = fr.initial_deflection(model, -np.sign(v) * 1e-5)
            for _ in range(1000):
                z = fr.advance_deflection(model, z, v, 1e-3)
            assert float(fr.friction_force(model, z, v)) == pytest.approx(
                float(fr.steady_state_friction(model, v)), rel=1e-9), (model, v)


def test_advance_is_stable_for_any_step():
    # p h up to 5·10⁹ (1 m/s for 100 s in one step): the deflection never leaves its bound
    # (F_S/σ0; GMS: each block's threshold) and a long step lands on the steady state.
    for model in (LUGRE, EP, GMS6):
        for h in (1e-6, 1e-2, 100.0):
            z = fr.advance_deflection(model, fr.initial_deflection(model, 0.0), 1.0, h)
            assert np.all(np.isfinite(z))
            if isinstance(model, GMS):
                assert np.all(np.abs(z) <= np.array(model.break_deflections))
            else:
                assert abs(z) <= model.z_max
        assert float(fr.friction_force(model, z, 1.0)) == pytest.approx(
            float(fr.steady_state_friction(model, 1.0)), rel=1e-12)


def test_advance_lugre_is_the_exact_bristle_solution():
    z = fr.advance_deflection(LUGRE, 0.0, 0.01, 1e-3)
    p = float(fr.lugre_p(LUGRE, 0.01))
    assert z == pytest.approx(0.01 / p * (1 - math.exp(-p * 1e-3)), rel=1e-14)
    assert fr.advance_deflection(LUGRE, 3e-6, 0.0, 1.0) == 3e-6     # at rest nothing changes


def _path(model, knots, steps=400):
    z = fr.initial_deflection(model, 0.0)
    F = [float(fr.friction_force(model, z, 0.0))]
    for a, b in zip(knots[:-1], knots[1:]):
        v = math.copysign(1e-6, b - a)
        h = abs(b - a) / steps / 1e-6
        for _ in range(steps):
            z = fr.advance_deflection(model, z, v, h)
        F.append(float(fr.friction_force(model, z, v)))
    return F


def test_gms_closes_inner_loops_lugre_does_not():
    # 0 → 20 µm → 4 µm → 12 µm → 4 µm → 20 µm: the inner loop returns to its turning point
    # (knot 2 → knot 4) and the curve resumes the outer branch at 20 µm (knot 5 = knot 1).
    # GMS: exact to rounding (rate-independent blocks with return-point memory). LuGre (one
    # state) misses by ≈ 60 mN at the turning point; the band 1e-9 N is rounding.
    knots = [0.0, 20e-6, 4e-6, 12e-6, 4e-6, 20e-6]
    g = _path(GMS6, knots)
    assert g[4] == pytest.approx(g[2], abs=1e-9) and g[5] == pytest.approx(g[1], abs=1e-9)
    lu = _path(LUGRE, knots)
    assert abs(lu[4] - lu[2]) > 0.01 and abs(lu[5] - lu[1]) > 0.01


def test_gms_virgin_curve_is_piecewise_linear():
    # From rest, slowly: F(x) = Σ min(k_i x, α_i F_S) (+ σ1 v and σ2 v, 0.5 mN at 1 µm/s).
    k, a = np.array(GMS6.stiffness), np.array(GMS6.alpha)
    for x in (1e-6, 5e-6, 2e-5, 8e-5):
        F = _path(GMS6, [0.0, x])[-1]
        assert F == pytest.approx(np.minimum(k * x, a * GMS6.Fs).sum(), abs=1e-3)


def test_gms_modes_and_rates():
    g = GMS(stiffness=(1e4, 1e4), alpha=(0.5, 0.5), Fc=1.0, Fs=1.0, C=100.0)
    z = np.array([[5e-5, 2e-5], [6e-5, -5e-5], [-5e-5, 0.0]])
    v = np.array([1e-3, 1e-3, 1e-3])
    np.testing.assert_array_equal(fr.gms_slipping(g, z, v),
                                  [[True, False], [True, False], [False, False]])
    # On its threshold a slipping block rests; beyond it relaxes at C (α − k z/s)/k; sticking
    # blocks move with v.
    np.testing.assert_allclose(fr.gms_zdot(g, z, v),
                               [[0.0, 1e-3], [100.0 * (0.5 - 0.6) / 1e4, 1e-3], [1e-3, 1e-3]],
                               rtol=1e-12)
    with pytest.raises(ValueError, match="2 block deflections"):
        fr.gms_force(g, np.zeros(3), 0.0)


def test_recorded_and_initial_deflection():
    z = fr.initial_deflection(GMS6, 1e-5)
    np.testing.assert_allclose(z, np.minimum(1e-5, GMS6.break_deflections))
    assert float(fr.recorded_deflection(GMS6, z)) == pytest.approx(
        float(np.dot(z, GMS6.stiffness)) / GMS6.sigma0, rel=1e-14)
    assert fr.initial_deflection(LUGRE, 1e-6) == 1e-6 and fr.recorded_deflection(EP, 2.0) == 2.0
    np.testing.assert_array_equal(fr.initial_deflection(GMS6, [1e-6] * 6), [1e-6] * 6)


def test_friction_force_dispatch():
    z, v = 3e-6, 2e-3
    assert fr.friction_force(LUGRE, z, v) == fr.lugre_force(LUGRE, z, v)
    assert fr.friction_force(EP, z, v) == fr.ep_force(EP, z, v)
    zg = np.full(6, 1e-6)
    assert fr.friction_force(GMS6, zg, v) == fr.gms_force(GMS6, zg, v)
    for bad in ("LuGre", None, 3.0):
        with pytest.raises(ValueError, match="expected one of"):
            fr.friction_force(bad, z, v)
    with pytest.raises(ValueError, match="is not a ElastoPlastic"):
        fr.ep_alpha(LUGRE, z, v)


# -- the Dahl model as a LuGre model, the exact bristle state (moved from studies.phenomena) ------

def test_dahl_is_lugre_with_constant_g_and_no_damping():
    P = LuGre()
    dahl = fr.dahl_model(P.Fc, P.sigma0)
    assert (dahl.Fs, dahl.sigma1, dahl.sigma2) == (P.Fc, 0.0, 0.0)
    z = np.linspace(-2e-5, 2e-5, 7)
    v = np.linspace(-0.1, 0.1, 7)
    # Same formula written twice: only rounding differs.
    np.testing.assert_allclose(fr.lugre_zdot(dahl, z, v), fr.dahl_zdot(z, v, P.sigma0, P.Fc),
                               rtol=1e-12, atol=1e-18)


def test_bristle_segments_exact_against_fine_quadrature():
    v = np.array([0.003, -0.01, 0.0, 0.2])
    h = np.array([0.01, 0.003, 0.001, 1e-4])
    seg = fr.bristle_segments(v, h, 1e-5)
    fine = fr.bristle_segments(np.repeat(v, 2000), np.repeat(h / 2000, 2000), 1e-5)
    np.testing.assert_allclose(seg["z"][-1], fine["z"][-1], rtol=1e-10)   # both exact
    np.testing.assert_allclose(seg["work"].sum(), fine["work"].sum(), rtol=1e-10)
    with pytest.raises(ValueError):
        fr.bristle_segments([0.1], [0.0])
    with pytest.raises(ValueError, match="is not a LuGre"):
        fr.bristle_segments([0.1], [1e-3], friction=ElastoPlastic())


# -- passivity of the LuGre map (moved from studies.phenomena) -----------------------------------

def test_passivity_bounds_of_the_thesis_model():
    b = fr.passivity_bounds()
    assert b["sigma2_needed"] == pytest.approx(495 * 0.15 / 2.0)   # σ1 (F_S − F_C)/F_C
    assert not b["global_holds"]
    assert 0.01 < b["v_local"] < b["v_margin"] < 0.1
    # Inside |v| ≤ v_margin the margin is ≥ 0, so cycles there cannot be active; -1e-12 W:
    # the minimiser is clipped at the bound, where the form is evaluated to rounding.
    grid = np.linspace(-b["v_margin"] * 0.999, b["v_margin"] * 0.999, 501)
    assert np.all(fr.dissipation_margin(grid) >= -1e-12)
    # With σ2 above the global bound the margin never turns negative.
    assert fr.passivity_bounds(LuGre(sigma2=37.2))["v_margin"] == math.inf
    assert fr.passivity_bounds(LuGre(sigma1=0.0))["global_holds"]
    with pytest.raises(ValueError, match="is not a LuGre"):
        fr.passivity_bounds(ElastoPlastic())
