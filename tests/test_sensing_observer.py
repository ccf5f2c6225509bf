"""The Kalman velocity observer (sensing.KalmanVelocityObserver) and its Sensing settings."""

import math

import numpy as np
import pytest

from frictionlib import Cart, Sensing, Step, simulate
from frictionlib.controllers import PD
from frictionlib.params import KALMAN_Q
from frictionlib.sensing import (
    KalmanVelocityObserver,
    VelocityEstimator,
    describe,
    kalman_gains,
    kalman_model,
    make_velocity_estimator,
)

RES = Sensing().resolution


def test_the_gain_is_the_riccati_limit_of_the_kalman_filter():
    # iterate the covariance recursion of the time-varying filter: its gain tends to L
    dt, b, q, r = 2e-4, 0.667 / 2.0, KALMAN_Q, RES ** 2 / 12.0
    A, _, Q = kalman_model(dt, b, q)
    C = np.array([[1.0, 0.0, 0.0]])
    P = np.eye(3)
    for _ in range(20000):
        P = A @ P @ A.T + Q                                   # predict
        K = P @ C.T / (C @ P @ C.T + r)
        P = (np.eye(3) - K @ C) @ P                           # correct
    L, poles = kalman_gains(dt, b, q, r)
    assert np.allclose(K.ravel(), L, rtol=1e-6)               # converged recursion vs DARE
    assert np.abs(poles).max() < 1.0


def test_process_noise_matrix_is_the_integral_of_the_jerk_noise():
    # Q_d = q ∫ Φ(s) G Gᵀ Φ(s)ᵀ ds, by quadrature
    dt, q = 1e-3, 3.0
    s = np.linspace(0.0, dt, 20001)
    phi_g = np.stack([s * s / 2, s, np.ones_like(s)])          # Φ(s) G with G = (0, 0, 1)
    integrand = phi_g[:, None, :] * phi_g[None, :, :]
    expected = q * np.trapezoid(integrand, s, axis=2)
    assert np.allclose(kalman_model(dt, 0.5, q)[2], expected, rtol=1e-6, atol=0)


def test_observer_follows_a_constant_acceleration_without_lag():
    # a type-3 observer: under a constant acceleration (from the model's b u) the estimate
    # converges on v with no steady lag; an exact encoder (r tiny) at 1 kHz
    sens = Sensing(counts_per_rev=None, dac_bits=None, velocity_estimator="kalman",
                   kalman_q=100.0, observer_cart=Cart(m=2.0, K=1.0))
    obs = KalmanVelocityObserver(sens, 1e-3)
    u, b = 2.0, 0.5
    obs.reset(0.0)
    for k in range(1, 3001):
        t = k * 1e-3
        v = obs.update(k, 0.5 * b * u * t * t, u)
    assert v == pytest.approx(b * u * 3.0, rel=1e-6)          # 3 m/s after 3 s
    assert obs.disturbance == pytest.approx(0.0, abs=1e-6)    # the model explains it all


def test_disturbance_estimate_is_the_unmodelled_acceleration():
    # the model says b u, the cart does b u − 0.7 m/s²: d̂ → −0.7
    sens = Sensing(counts_per_rev=None, dac_bits=None, velocity_estimator="kalman")
    obs = KalmanVelocityObserver(sens, 1e-3)
    b = obs.b
    obs.reset(0.0)
    for k in range(1, 5001):
        t = k * 1e-3
        obs.update(k, 0.5 * (b * 1.0 - 0.7) * t * t, 1.0)
    assert obs.disturbance == pytest.approx(-0.7, rel=1e-4)


def test_bandwidth_grows_with_q():
    rates = [KalmanVelocityObserver(Sensing.kalman(q=q), 2e-4).bandwidth
             for q in (1.0, 10.0, 100.0, 1e3)]
    assert all(a < b for a, b in zip(rates, rates[1:]))
    # q/r sets the bandwidth: about (q/r)^(1/6) rad/s up to a factor (here within 1–3)
    r = RES ** 2 / 12
    assert 1.0 < rates[1] / (10.0 / r) ** (1 / 6) < 3.0


def test_default_measurement_noise_is_one_count():
    obs = KalmanVelocityObserver(Sensing.kalman(), 1e-3)
    same = kalman_gains(1e-3, 0.667 / 2.0, KALMAN_Q, RES ** 2 / 12)[0]
    assert obs.gains == pytest.approx(same, rel=1e-12)


def test_make_velocity_estimator_chooses_and_both_engines_use_it():
    assert isinstance(make_velocity_estimator(Sensing(velocity_every=5), 1e-3),
                      VelocityEstimator)
    assert isinstance(make_velocity_estimator(Sensing.kalman(), 1e-3), KalmanVelocityObserver)
    runs = [simulate(PD(676.0, 47.4), Step(0.01), 0.3, 2000.0, sensing=Sensing.kalman(),
                     engine=e) for e in ("python", "compiled")]
    assert runs[0].data.v_est.equals(runs[1].data.v_est)
    # the Kalman estimate is not the finite difference's
    fd = simulate(PD(676.0, 47.4), Step(0.01), 0.3, 2000.0, sensing=Sensing())
    assert not fd.data.v_est.equals(runs[0].data.v_est)


@pytest.mark.parametrize("changes, phrase", [
    (dict(velocity_estimator="luenberger"), "must be one of 'finite_difference', 'kalman'"),
    (dict(velocity_estimator="kalman", velocity_every=25), "use velocity_every=1"),
    (dict(velocity_estimator="kalman", filter_a=60.0), "filter_a=None"),
    (dict(velocity_estimator="kalman", exact_velocity=True), "exact_velocity=False"),
    (dict(kalman_q=0.0), "process noise must be > 0"),
    (dict(kalman_q=-1.0), "its error does not decay"),
    (dict(kalman_r=0.0), "measurement variance must be > 0"),
    (dict(observer_cart=2.0), "must be a Cart"),
])
def test_bad_settings_say_what_is_allowed(changes, phrase):
    with pytest.raises(ValueError) as info:
        Sensing(**changes)
    assert phrase in str(info.value)


def test_gains_refuse_bad_values_and_unstable_settings():
    with pytest.raises(ValueError, match="dt"):
        kalman_gains(0.0, 0.3, 1.0, 1e-10)
    with pytest.raises(ValueError, match="q"):
        kalman_gains(1e-3, 0.3, 0.0, 1e-10)
    with pytest.raises(ValueError, match="r"):
        kalman_gains(1e-3, 0.3, 1.0, -1.0)
    # so little process noise against the measurement that the gain underflows to zero: the
    # error would not decay, which is refused, not run
    with pytest.raises(ValueError, match="not stable|no stabilising"):
        kalman_gains(1e-3, 0.3, 1e-300, 1e300)
    with pytest.raises(ValueError, match="velocity_estimator"):
        KalmanVelocityObserver(Sensing(), 1e-3)


def test_describe_says_which_estimator():
    assert "Kalman observer" in describe(Sensing.kalman())
    assert "velocity every" not in describe(Sensing.kalman())
    assert math.isclose(Sensing.kalman(q=5.0).kalman_q, 5.0)
