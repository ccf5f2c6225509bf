"""Tests of frictionlib.design: pole placement, the SPR test of Theorem 6.2, P of §7.4, k_i (E5).

Oracles are the thesis's numbers (ERRATA "Facts that are consistent") and independent
computations written here: scipy's Lyapunov solver, complex arithmetic for Re G(iω).
"""

import math
import warnings

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from frictionlib import design
from frictionlib.controllers import COAL, PD, DynamicFeedback
from frictionlib.design import (
    PD_MODEL_BETA,
    SPRWarning,
    check_pole,
    dynamic_feedback_gains,
    integral_gain,
    lyapunov_P,
    lyapunov_P_scipy,
    min_observer_rate,
    pd_gains_from_poles,
    spr_im_g,
    spr_re_g,
    spr_test,
    warn_if_not_spr,
)
from frictionlib.params import LuGre

# Thesis values (§5.4), written out so that the oracles do not read the library.
S0, S1, M = 1e5, 495.0, 2.0
K2_MIN = S0 * M / S1            # 404.0404… kg/s

POLES = (-4 + 4j, -13 + 13j, -20 + 20j, -2 + 4j, -10 + 10j, -6 + 1j, -30 + 5j)


# -- PD gains, eq. (6.2) ---------------------------------------------------------------------------

# ERRATA "Facts": β = 4.6 N·s/m, m = 2 kg.
PD_TABLE = [(-4 + 4j, 64.0, 11.4), (-13 + 13j, 676.0, 47.4), (-20 + 20j, 1600.0, 75.4),
            (-2 + 4j, 40.0, 3.4)]


@pytest.mark.parametrize("pole, k1, k2", PD_TABLE)
def test_pd_gain_table(pole, k1, k2):
    # 1e-12: the gains are sums of a few exact products; only rounding of 4.6 remains.
    assert pd_gains_from_poles(pole) == pytest.approx((k1, k2), rel=1e-12)
    pd = PD.from_poles(pole)
    assert (pd.k1, pd.k2) == pytest.approx((k1, k2), rel=1e-12)
    # The conjugate names the same pair of poles.
    assert pd_gains_from_poles(pole.conjugate()) == pytest.approx((k1, k2), rel=1e-12)


def test_pd_gains_place_the_poles_of_the_linear_model():
    for pole in POLES:
        k1, k2 = pd_gains_from_poles(pole, m=M)
        roots = np.roots([M, PD_MODEL_BETA + k2, k1])
        # 1e-9 relative: np.roots of a quadratic is accurate to a few ulps of |pole|.
        assert sorted(roots, key=lambda r: r.imag) == pytest.approx(
            sorted([pole, pole.conjugate()], key=lambda r: r.imag), rel=1e-9)


def test_pd_gains_use_the_given_mass_and_beta():
    assert pd_gains_from_poles(-4 + 4j, m=1.0, beta=0.0) == pytest.approx((32.0, 8.0))


# -- dynamic feedback gains, eqs. (7.47)–(7.48) ----------------------------------------------------

@pytest.mark.parametrize("pole, alpha, beta", [(-4 + 4j, -64.0, -16.0), (-10 + 10j, -400.0, -40.0),
                                               (-13 + 13j, -676.0, -52.0)])
def test_dynamic_feedback_gains(pole, alpha, beta):
    assert dynamic_feedback_gains(pole) == pytest.approx((alpha, beta), rel=1e-14)
    df = DynamicFeedback.from_poles(pole)
    assert (df.alpha, df.beta) == pytest.approx((alpha, beta), rel=1e-14)
    # m s² − β s − α has the design poles (ERRATA E7: α multiplies position, β velocity).
    roots = np.roots([M, -beta, -alpha])
    for target in (pole, pole.conjugate()):
        assert min(abs(r - target) for r in roots) < 1e-9 * abs(pole)


# -- unstable poles --------------------------------------------------------------------------------

@pytest.mark.parametrize("pole", [0 + 4j, 4 + 4j, 1e-9 + 1j, 0j, 3.0, complex("nan"), "abc", None])
def test_unstable_or_invalid_poles_raise(pole):
    for fn in (check_pole, pd_gains_from_poles, dynamic_feedback_gains, PD.from_poles,
               DynamicFeedback.from_poles):
        with pytest.raises(ValueError, match="pole"):
            fn(pole)


def test_real_part_message_names_the_condition():
    with pytest.raises(ValueError, match="real part must be < 0"):
        check_pole(0.5 + 2j)
    assert check_pole(-3 - 2j) == (3.0, 2.0)


# -- Lyapunov matrix P of §7.4 ---------------------------------------------------------------------

@pytest.mark.parametrize("pole", POLES)
@pytest.mark.parametrize("h, l", [(20.0, 0.1), (1.0, 1.0), (100.0, 1e-3), (0.5, 7.0)])
def test_closed_form_P_equals_scipy(pole, h, l):
    alpha, beta = dynamic_feedback_gains(pole, M)
    P = lyapunov_P(alpha, beta, h, l, M)
    A = np.array([[0.0, 1.0], [alpha / M, beta / M]])
    T = np.diag([h, l])
    # Independent solve: scipy solves a X + X aᴴ = q; a = Aᵀ gives Aᵀ P + P A = −T.
    P_scipy = solve_continuous_lyapunov(A.T, -T)
    # rtol 1e-10: both are exact up to rounding; entries range over ~6 decades (h, l, |α|),
    # and scipy's Bartels–Stewart loses a few digits to the conditioning of A.
    np.testing.assert_allclose(P, P_scipy, rtol=1e-10, atol=1e-12 * np.abs(P_scipy).max())
    np.testing.assert_allclose(P, lyapunov_P_scipy(alpha, beta, h, l, M), rtol=1e-10,
                               atol=1e-12 * np.abs(P_scipy).max())
    # The residual of the equation itself, relative to the size of its terms.
    residual = P @ A + A.T @ P + T
    assert np.abs(residual).max() <= 1e-12 * (np.abs(P).max() * np.abs(A).max() + max(h, l))
    # Symmetric and positive definite (ERRATA "Facts").
    assert P[0, 1] == P[1, 0]
    assert np.linalg.eigvalsh(P).min() > 0


def test_P_of_the_controller_uses_its_gains_and_mass():
    df = DynamicFeedback.from_poles(-4 + 4j)
    np.testing.assert_allclose(df.lyapunov_matrix(), lyapunov_P(-64.0, -16.0, 20.0, 0.1, 2.0))
    # §7.4 numbers at −4±4i, h = 20, l = 0.1: P11 = (256·20 + 4096·0.1 + 64·2·20)/(2·1024).
    assert df.lyapunov_matrix()[0, 0] == pytest.approx(8089.6 / 2048.0, rel=1e-14)


@pytest.mark.parametrize("args", [(64.0, -16.0), (-64.0, 0.0), (-64.0, -16.0, -1.0),
                                  (-64.0, -16.0, 20.0, 0.0), (-64.0, -16.0, 20.0, 0.1, 0.0)])
def test_P_rejects_unstable_gains_and_nonpositive_weights(args):
    with pytest.raises(ValueError):
        lyapunov_P(*args)


# -- SPR test of Theorem 6.2 -----------------------------------------------------------------------

def test_spr_bound_is_404_04():
    assert spr_test(350, 450).k2_min == pytest.approx(404.04, abs=5e-3)
    assert spr_test(350, 450).k2_min == pytest.approx(K2_MIN, rel=1e-14)


def _g_independent(omega, k1, k2):
    s = 1j * np.asarray(omega)
    return (S1 * s + S0) / (M * s * s + k2 * s + k1)


def _re_g_independent(omega, k1, k2):
    return _g_independent(omega, k1, k2).real


def test_re_g_equals_complex_arithmetic():
    # ERRATA E9: the denominator is (k1 − mω²)² + k2² ω². The printed k2 ω² would differ here.
    omega = np.logspace(-2, 6, 500)
    for k1, k2 in ((350, 450), (100, 300), (20406, 404.05), (1.0, 10.0)):
        # Both are closed forms of the same rational function, exact up to rounding; near the
        # zero crossings of Re G the real part cancels, so the error is relative to |G|.
        G = _g_independent(omega, k1, k2)
        assert np.all(np.abs(spr_re_g(omega, k1, k2) - G.real) <= 1e-12 * np.abs(G))


def test_im_g_completes_re_g_to_the_transfer_function():
    omega = np.logspace(-2, 6, 500)
    for k1, k2 in ((350, 450), (100, 300), (20406, 404.05), (1.0, 10.0)):
        G = _g_independent(omega, k1, k2)
        # The same rational function in closed form: rounding only, relative to |G| (as above).
        assert np.all(np.abs(spr_im_g(omega, k1, k2) - G.imag) <= 1e-12 * np.abs(G))
    # Another mass and model enter as for Re G: G(s) = (σ1 s + σ0)/(m s² + k2 s + k1).
    fr = LuGre(sigma0=2e5, sigma1=300.0)
    s_ = 1j * omega
    G = (300.0 * s_ + 2e5) / (3.0 * s_ * s_ + 450.0 * s_ + 350.0)
    np.testing.assert_allclose(spr_re_g(omega, 350, 450, fr, 3.0)
                               + 1j * spr_im_g(omega, 350, 450, fr, 3.0), G, rtol=1e-12)
    assert spr_im_g(0.0, 350, 450) == 0.0                       # G(0) = σ0/k1 is real


def test_min_observer_rate_is_half_the_bristle_rate():
    # Forward Euler on ẑ is stable for p δt < 2, p = |v|/g(v): at the 0.1 m/s cut-off
    # g = F_C/σ0 (the Stribeck term is e^{−400}), so p = 0.1 σ0/F_C = 5 000 1/s → 2 500 Hz.
    assert min_observer_rate(0.1) == pytest.approx(0.1 * S0 / 2.0 / 2.0, rel=1e-12)
    # At v_s the Stribeck term is e^{−1}: g = (F_C + (F_S − F_C)/e)/σ0.
    g_vs = (2.0 + 0.15 * math.exp(-1.0)) / S0
    assert min_observer_rate(0.005) == pytest.approx(0.005 / g_vs / 2.0, rel=1e-12)
    assert min_observer_rate(-0.1) == min_observer_rate(0.1)       # |v|
    assert min_observer_rate(0.1, LuGre(Fc=1.0, Fs=1.1)) == pytest.approx(5000.0, rel=1e-12)


@pytest.mark.parametrize("k1", [1.0, 100.0, 350.0, 20406.0])
@pytest.mark.parametrize("dk2", [-100.0, -10.0, -0.01, 0.01, 10.0, 100.0])
def test_spr_analytic_and_numeric_agree_on_both_sides_of_404(k1, dk2):
    k2 = K2_MIN + dk2
    result = spr_test(k1, k2)
    expected = dk2 > 0
    assert result.k1_positive
    assert result.k2_large_enough is expected
    assert result.analytic is expected
    assert result.numeric is expected
    # Just below the bound Re G(iω) turns negative above ω² = σ0 k1/(σ0 m − σ1 k2) (≈ 5·10⁴
    # rad/s for k1 = 350, dk2 = −0.01), inside the default grid up to 10⁷ rad/s.
    assert (result.min_re_g > 0) is expected
    # The independent evaluation on the same grid says the same.
    assert bool(_re_g_independent(np.logspace(-3, 7, 4000), k1, k2).min() > 0) is expected


@pytest.mark.parametrize("k1", [0.0, -10.0])
def test_spr_fails_for_nonpositive_k1(k1):
    result = spr_test(k1, 450.0)
    assert not result.analytic and not result.numeric
    assert result.failures() == [f"k1 = {k1:g} N/m must be > 0"]


def test_spr_bound_follows_the_model():
    # σ1 doubled halves the bound.
    fr = LuGre(sigma1=990.0)
    assert spr_test(350, 300, friction=fr).k2_min == pytest.approx(K2_MIN / 2, rel=1e-14)
    assert spr_test(350, 300, friction=fr).analytic
    assert spr_test(350, 300, m=1.0).analytic


def test_coal_with_k2_300_warns_naming_the_k2_inequality():
    with pytest.warns(SPRWarning) as record:
        COAL(k1=350.0, k2=300.0)
    assert len(record) == 1
    message = str(record[0].message)
    assert "k2 = 300" in message and "404.04" in message
    assert "k1" not in message          # only the failing inequality is named


def test_coal_with_nonpositive_k1_warns_naming_k1():
    for k1 in (0.0, -5.0):
        with pytest.warns(SPRWarning, match=f"k1 = {k1:g} N/m must be > 0") as record:
            COAL(k1=k1, k2=450.0)
        assert "k2 =" not in str(record[0].message)
    with pytest.warns(SPRWarning) as record:
        COAL(k1=-1.0, k2=10.0)
    assert "k1 = -1" in str(record[0].message) and "k2 = 10" in str(record[0].message)


def test_thesis_coal_gains_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        COAL()                                  # k1 = 350, k2 = 450 > 404.04
        COAL(k1=100.0, k2=450.0)
        warn_if_not_spr(1.0, K2_MIN + 1e-6)


def test_warning_points_at_the_code_that_built_the_controller():
    with pytest.warns(SPRWarning) as record:
        COAL(k1=350.0, k2=300.0)
    assert record[0].filename == __file__


# -- integral gain, ERRATA E5 ----------------------------------------------------------------------

def test_integral_gain_is_minus_3_125_at_minus_4_pm_4i():
    alpha, _ = dynamic_feedback_gains(-4 + 4j)
    assert integral_gain(alpha) == pytest.approx(-3.125, rel=1e-14)
    assert DynamicFeedback.from_poles(-4 + 4j).integral_gain == pytest.approx(-3.125, rel=1e-14)
    # The thesis's "≈ 6.3" is 6.25 in magnitude: what α without m (−32) would give.
    assert integral_gain(alpha / M) == pytest.approx(-6.25, rel=1e-14)
    # k_i = σ0² h/(γ α) scales with h/γ.
    assert integral_gain(alpha, gamma=2e9, h=40.0) == pytest.approx(-3.125, rel=1e-14)
    assert math.copysign(1.0, integral_gain(-1.0)) == -1.0


def test_integral_gain_rejects_positive_alpha():
    with pytest.raises(ValueError):
        integral_gain(64.0)
    with pytest.raises(ValueError):
        integral_gain(-64.0, gamma=0.0)


# -- where a PD stops (§6.3), G(s) of the SPR condition (§6.4.1): moved from studies.pd_coal ---

def test_static_error_band_is_fc_and_fs_over_k1():
    band = design.static_error_band(64.0, 0.1)
    # F_C = 2 N, F_S = 2.15 N (§5.4) over k1 = 64 N/m, in % of 10 cm; capped at 100 %.
    assert (band["low"], band["high"]) == pytest.approx((2.0 / 64.0, 2.15 / 64.0))
    assert (band["low_pct"], band["high_pct"]) == pytest.approx((31.25, 33.59375))
    assert design.static_error_band(64.0, 0.01)["low_pct"] == 100.0
    with pytest.raises(ValueError, match="k1 must be > 0"):
        design.static_error_band(-1.0, 0.1)
    with pytest.raises(ValueError, match="step must be non-zero"):
        design.static_error_band(64.0, 0.0)


def test_pd_stop_prediction_is_the_first_extremum_of_the_coulomb_oscillator():
    # −4±4i: ζ = 1/√2, decay e^{−π} ; d* = F_C/k1 = 3.125 cm; 10 cm → d* − (10 − d*) e^{−π}.
    d_star = 2.0 / 64.0
    expected = d_star - (0.1 - d_star) * math.exp(-math.pi)
    out = design.pd_stop_prediction(-4 + 4j, 0.1)
    assert out["error"] == pytest.approx(expected, rel=1e-12)   # the same formula: rounding
    assert out["percent"] == pytest.approx(100 * expected / 0.1, rel=1e-12)
    assert design.pd_stop_prediction(-4 + 4j, 0.01)["percent"] == 100.0  # k1·1 cm < F_S
    with pytest.raises(ValueError, match="step must be non-zero"):
        design.pd_stop_prediction(-4 + 4j, 0.0)
    with pytest.raises(ValueError, match="real part must be < 0"):
        design.pd_stop_prediction(4 + 4j, 0.1)


def test_nyquist_is_g_of_i_omega():
    w = np.logspace(-2, 5, 50)
    k1, k2, fr, m = 350.0, 450.0, LuGre(), 2.0
    s_ = 1j * w
    g = (fr.sigma1 * s_ + fr.sigma0) / (m * s_ ** 2 + k2 * s_ + k1)
    ny = design.nyquist(k1, k2, w)
    # 1e-12 relative: the same rational function evaluated two ways in double precision.
    np.testing.assert_allclose(ny.re + 1j * ny.im, g, rtol=1e-12)


def test_spr_region_boundary_at_404():
    region = design.spr_region([1.0, 350.0, 2e4], [403.5, 404.5])
    assert not region[0].any() and region[1].all()
    assert design.spr_test(1, 1).k2_min == pytest.approx(404.04, abs=0.01)


def test_complex_pole_thresholds():
    k2 = design.spr_test(1, 1).k2_min
    assert design.complex_pole_k1(k2) == pytest.approx(20406, abs=1)  # ERRATA "≈ 20 000"
    assert design.line_45_k1(k2) == pytest.approx(2 * 20406, abs=2)
    assert np.all(np.isreal(design.g_poles(350, 450)))
    assert not np.any(np.isreal(design.g_poles(design.complex_pole_k1(450) * 1.01, 450)))


def test_g_poles_and_the_k1_lines_reject_a_bad_mass():
    for call in (lambda: design.g_poles(350.0, 450.0, m=0.0),
                 lambda: design.complex_pole_k1(450.0, m=-2.0),
                 lambda: design.line_45_k1(450.0, m=float("nan"))):
        with pytest.raises(ValueError, match="m"):
            call()
    with pytest.raises(ValueError, match="k1"):
        design.g_poles("350", 450.0)


def test_pid_routh_limit_is_kd_plus_sigma2_times_kp_over_m():
    # Routh–Hurwitz of m s³ + (kd + σ2) s² + kp s + ki: ki < (kd + σ2) kp / m.
    assert design.pid_routh_limit(64.0, 11.4) == pytest.approx(512.0)
    assert design.pid_routh_limit(3.0, 6.0, m=1.0, sigma2=0.4) == pytest.approx(19.2)
    for bad in (dict(kp=0.0, kd=1.0), dict(kp=1.0, kd=-1.0), dict(kp=1.0, kd=1.0, m=0.0)):
        with pytest.raises(ValueError):
            design.pid_routh_limit(**bad)
