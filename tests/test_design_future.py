"""design's future-work additions (issue 26): LQR/LQI gains from weights, Bryson's rule, the
rule's weights, and the SPR condition of the adaptive update."""

import math

import numpy as np
import pytest

from frictionlib import design


def test_lqr_with_position_weight_only_is_the_closed_form():
    # Q = diag(q, 0), R = r on m ë = f: k1 = √(q/r), k2 = √(2 m k1) (damping 1/√2)
    for q, r, m in ((1e4, 1.0, 2.0), (4e6, 0.5, 1.3), (1.0, 1e-4, 5.0)):
        g = design.lqr_gains([q, 0.0], r, m)
        k1 = math.sqrt(q / r)
        assert g.k1 == pytest.approx(k1, rel=1e-9)     # Riccati solver's rounding
        assert g.k2 == pytest.approx(math.sqrt(2 * m * k1), rel=1e-9)
        assert g.ki == 0.0
        zeta = g.k2 / (2 * math.sqrt(g.k1 * m))
        assert zeta == pytest.approx(1 / math.sqrt(2), rel=1e-9)
        # the closed-loop poles are those of m s² + k2 s + k1
        assert np.allclose(sorted(g.poles.real), sorted(np.roots([m, g.k2, g.k1]).real))


def test_lqi_solves_the_riccati_equation():
    from scipy.linalg import solve_continuous_are

    Q = np.diag([1e5, 10.0, 1e7])
    g = design.lqr_gains(Q, 2.0, 2.0)
    A = np.array([[0, 1, 0], [0, 0, 0], [1, 0, 0]], dtype=float)
    B = np.array([[0.0], [0.5], [0.0]])
    P = solve_continuous_are(A, B, Q, np.array([[2.0]]))
    assert np.allclose([g.k1, g.k2, g.ki], (B.T @ P / 2.0).ravel(), rtol=1e-12)
    assert g.ki == pytest.approx(math.sqrt(1e7 / 2.0), rel=1e-9)   # √(q_∫/R), the solver's rounding
    assert (g.poles.real < 0).all()


def test_rule_weights_give_the_rule_gains():
    for pole in (-10 + 10j, -4 + 4j, -13 + 13j):
        Q, R = design.rule_weights(pole)
        g = design.lqr_gains(Q, R)
        b = -pole.real
        assert g.k1 == pytest.approx(2.0 * 2 * b * b, rel=1e-9)   # m (b1² + b2²)
        assert g.k2 == pytest.approx(2.0 * 2 * b, rel=1e-9)       # 2 m b1 on the 45° line
    Q, _ = design.rule_weights(-10 + 10j, integral=1e6)
    assert Q.shape == (3, 3) and Q[2, 2] == 1e6


@pytest.mark.parametrize("Q, R, phrase", [
    ([[1.0, 2.0], [2.0, 1.0]], 1.0, "positive semi-definite"),
    ([[1.0, 0.5], [0.0, 1.0]], 1.0, "symmetric"),
    ([1.0, 1.0], 0.0, "must be > 0 1/N²"),
    ([1.0, 1.0], -2.0, "positive definite"),
    ([0.0, 1.0], 1.0, "weight the position error Q[0, 0] > 0"),
    ([1.0, 1.0, 0.0], 1.0, "weight the integral of the error Q[2, 2] > 0"),
    ([1.0], 1.0, "2×2 (e, ė) or 3×3"),
    ("big", 1.0, "array of numbers"),
    ([[1.0, float("nan")], [float("nan"), 1.0]], 1.0, "finite"),
])
def test_bad_weights_are_refused_with_what_is_allowed(Q, R, phrase):
    with pytest.raises(ValueError, match="lqr_gains") as info:
        design.lqr_gains(Q, R)
    assert phrase in str(info.value)


def test_bryson_weights():
    Q, R = design.bryson_weights(1e-3, 1e-2, 16.0, i_max=1e-4)
    assert Q.diagonal().tolist() == [1e6, 1e4, 1e8] and R == 1 / 256
    with pytest.raises(ValueError, match="v_max"):
        design.bryson_weights(1e-3, 0.0, 16.0)


def test_adaptation_lambda_limit_is_the_spr_boundary():
    # Re G(iω) of (s + λ)/(m s² + k2 s + k1) stays > 0 for all ω below the limit, and turns
    # negative at high ω just above it
    k1, k2, m = 400.0, 40.0, 2.0
    limit = design.adaptation_lambda_limit(k2, m)
    w = np.logspace(-2, 5, 2000)

    def re_g(lam):
        s = 1j * w
        return ((s + lam) / (m * s * s + k2 * s + k1)).real

    assert (re_g(0.999 * limit) > 0).all()
    assert (re_g(1.001 * limit) < 0).any()
    assert design.check_adaptation_lambda(0.5 * limit, k1, k2, m) == 0.5 * limit
    for bad in (0.0, limit, 2 * limit, -1.0):
        with pytest.raises(ValueError, match="0 < λ < k2/m"):
            design.check_adaptation_lambda(bad, k1, k2, m)
