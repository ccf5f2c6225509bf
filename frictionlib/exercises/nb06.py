"""Exercises of notebook 06_pd_and_coal (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

from .. import design
from ..design import pd_gains_from_poles, spr_test
from ..params import Cart, LuGre
from . import Exercise, Mistake

_POLE = -10 + 10j  # 06.1: PD poles [1/s]
_STEP = 0.015  # 06.1: step [m] (notebook 06 §1 tabulates the band for 1 cm and 10 cm)
_K2 = 500.0  # 06.2: a derivative gain above the thesis's 450 N·s/m (§2 prints that one's)
_K = 5e-4  # 06.3: a halved observer gain [1/s]


def _k1():
    return pd_gains_from_poles(_POLE)[0]


EXERCISES = (
    Exercise(
        "06.1",
        "A PD with poles −10 ± 10i (eq. 6.2, m = 2 kg, β = 4.6 N·s/m) is asked to move the cart "
        "1.5 cm. Once the cart has stopped, it stays stuck as long as the spring force k1·|e| is "
        "below the break-away force F_S. What is the largest error, in % of the step, at which "
        "it can stay stuck (§5.4 parameters, ideal sensing)?",
        "%", lambda: design.static_error_band(_k1(), _STEP)["high_pct"],
        mistakes=(
            Mistake(lambda: design.static_error_band(_k1(), _STEP)["low_pct"],
                    "that uses the Coulomb level F_C; a cart at rest breaks away only at F_S."),
            Mistake(lambda: 100 * LuGre().Fs / (_k1() / Cart().m) / _STEP,
                    "k1 = m(b1² + b2²) includes the mass: the gain is in N/m, not N/(m·kg)."),
            Mistake(lambda: 100 * LuGre().Fs / pd_gains_from_poles(_POLE)[1] / _STEP,
                    "k2 multiplies the velocity error; at rest only the k1 term pushes."),
        ),
        rtol=0.01,
        hint="k1 = m (b1² + b2²) (eq. 6.2); the error is F_S/k1."),
    Exercise(
        "06.2",
        "With k2 = 500 N·s/m (a little above the thesis's 450), how large must k1 be for the "
        "poles of "
        "G(s) = (σ1 s + σ0)/(m s² + k2 s + k1) to be complex (the threshold)? Answer in N/m.",
        "N/m", lambda: design.complex_pole_k1(_K2),
        mistakes=(
            Mistake(lambda: design.line_45_k1(_K2),
                    "that puts the poles on the 45° line (ξ = 0.707); the poles become complex "
                    "earlier, where the discriminant k2² − 4 m k1 changes sign."),
            Mistake(lambda: design.complex_pole_k1(spr_test(1, 1).k2_min),
                    "that is the threshold at the SPR bound k2 = σ0 m/σ1 (the thesis's "
                    "≈ 20 000); the question is about k2 = 500."),
        ),
        rtol=0.01),
    Exercise(
        "06.3",
        "At rest (v = 0) the C-O-A-L observer (6.4) reduces to dẑ/dt = −k e, so σ0 ẑ acts as "
        "integral action (§6.4.2). What is its integral gain for k = 0.0005 1/s? Answer in "
        "N/(m·s).",
        "N/(m·s)", lambda: LuGre().sigma0 * _K,
        mistakes=(
            Mistake(lambda: LuGre().sigma1 * _K,
                    "σ1 k multiplies e itself (a proportional term), not its integral; the "
                    "integral acts through σ0 ẑ."),
            Mistake(lambda: LuGre().sigma0 * 1e-3,
                    "that is the thesis's ≈ 100 at k = 0.001; the question halves k."),
            Mistake(lambda: LuGre().sigma0 / _K,
                    "ẑ = −k ∫e, so the gain is σ0 times k, not divided by it."),
        )),
)
