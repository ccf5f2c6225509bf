"""Exercises of notebook 09_compensator_benchmark (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

from .. import benchmark as bm
from ..controllers import AntiWindupPID
from ..design import PD_MODEL_BETA, spr_test
from ..params import Cart, Sensing
from . import Exercise, Mistake

_POLE = -10 + 10j  # 09.3: the benchmark's rule pole [1/s]
# 09.1: the same rule at a faster pole (notebook 09 §1 prints the PID's gains at −10 ± 10i)
_POLE_PID = -12 + 12j
_RATE = 3000.0  # 09.2: the benchmark's control rate [Hz]


def _ki(ratio=1.0, m=None, beta=PD_MODEL_BETA):
    return AntiWindupPID.gains_from_poles(_POLE_PID, ratio, m, beta)[1]


def _quantum(rate, radius=None):
    """One encoder count per velocity window [m/s] (the smallest nonzero raw estimate)."""
    sensing = bm.sensing_for(rate)
    res = sensing.resolution if radius is None else Sensing(pulley_radius=radius).count_length
    return res / (sensing.velocity_every / rate)


def _coal_k2():
    return bm.build("coal", _POLE).k2


EXERCISES = (
    Exercise(
        "09.1",
        "The benchmark's PID rule places a pair of closed-loop poles at −b1 ± b2 i and a "
        "third, real pole at −b1: m s³ + (β + kd) s² + kp s + ki = m (s² + 2 b1 s + b1² + "
        "b2²)(s + b1), with m = 2 kg and β = 4.6 N·s/m. Applied to the pair −12 ± 12i (a "
        "faster one than the benchmark's), what is the integral gain ki, in N/(m·s)?",
        "N/(m·s)", lambda: _ki(),
        mistakes=(
            Mistake(lambda: _ki(m=1.0),
                    "the polynomial is m times the product: ki carries the mass."),
            Mistake(lambda: Cart().m * abs(_POLE_PID) ** 3,
                    "that puts the integral pole at −|pole| = −17.0 1/s; the rule puts it "
                    "at the real part, −b1."),
            Mistake(lambda: AntiWindupPID.gains_from_poles(_POLE_PID)[0] * -_POLE_PID.real,
                    "that is kp · b1; expand the product: the constant term is "
                    "m (b1² + b2²) · b1."),
        ),
        hint="expand m (s² + 2 b1 s + ω²)(s + c) with ω² = b1² + b2², c = b1: the constant "
             "term is ki."),
    Exercise(
        "09.2",
        "The feed-forward driven by the velocity estimate needs a dead band because v̂ is "
        "quantised. On the benchmark's apparatus (3 kHz, velocity every 15 cycles = 5 ms, "
        "one encoder count = 2π · 0.026 m / 3600), what is the smallest nonzero raw "
        "velocity estimate, one count per estimator window, in mm/s?",
        "mm/s", lambda: 1e3 * _quantum(_RATE),
        mistakes=(
            Mistake(lambda: 1e3 * Sensing().count_length * _RATE,
                    "that divides the count by one control period; the estimate is the "
                    "difference over the whole window of 15 cycles."),
            Mistake(lambda: 1e3 * 0.026 / 3600 / 5e-3,
                    "a count is an arc of the pulley, 2π r / 3600, not r / 3600."),
        ),
        hint="one count ≈ 45.4 µm; the window is N/f = 15/3000 s."),
    Exercise(
        "09.3",
        "By the benchmark's rule, C-O-A-L's linear part is m s² + k2 s + k1 with poles "
        "−10 ± 10i, so k2 = 2 m b1. Theorem 6.2 (SPR of G(s) = (σ1 s + σ0)/(m s² + k2 s + "
        "k1)) needs k2 > σ0 m/σ1. By what factor is the rule's k2 below that bound "
        "(bound ÷ k2, a plain number)?",
        "-", lambda: spr_test(1.0, 1.0).k2_min / _coal_k2(),
        mistakes=(
            Mistake(lambda: _coal_k2() / spr_test(1.0, 1.0).k2_min,
                    "that is k2 ÷ bound, the inverse: the question asks how many times "
                    "the bound is larger."),
            Mistake(lambda: spr_test(1.0, 1.0).k2_min / (2 * Cart().m * 10.0
                                                        - PD_MODEL_BETA),
                    "that uses the PD's k2 = 2 m b1 − β; C-O-A-L's compensation cancels "
                    "the viscous term, so its rule has no β."),
            Mistake(lambda: 1e5 / 495.0 / _coal_k2(),
                    "the bound σ0 m/σ1 has the mass in it (m = 2 kg)."),
        ),
        rtol=0.005),  # ±1 % would take 10, the pole's real part the question states
)
