"""Exercises of notebook 03_simulated_servo (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import math

from .. import friction as fr
from ..controllers import VELOCITY_CUTOFF
from ..design import min_observer_rate
from ..params import LuGre, Sensing
from ..sensing import max_stable_filter_a
from . import Exercise, Mistake

# --------------------------------------------------------------------------------------
# Notebook 03: the simulated servo
# --------------------------------------------------------------------------------------

_PULLEY = 0.020  # 03.1: a smaller pulley than the library's [m]
_CUTOFF = 0.3  # 03.2: a raised observer cut-off [m/s] (at 0.2 m/s the rate is the thesis's 5 kHz)
_RATE_A = 3000.0  # 03.3: control rate [Hz] (the velocity every 10 cycles)


def _encoder(**kw):
    return Sensing(pulley_radius=_PULLEY, **kw)


EXERCISES = (
    Exercise(
        "03.1",
        "The same encoder (3 600 quadrature counts per revolution) on a drive pulley of radius "
        "r = 20 mm: how far does the cart move per count? Answer in µm.",
        "µm", lambda: _encoder().resolution * 1e6,
        mistakes=(
            Mistake(lambda: _PULLEY / _encoder().counts_per_rev * 1e6,
                    "one revolution moves the cable by the circumference 2πr, not by r."),
            Mistake(lambda: math.pi * _PULLEY / _encoder().counts_per_rev * 1e6,
                    "you treated the radius as a diameter: the circumference is 2πr."),
            Mistake(lambda: _encoder().resolution / 4 * 1e6,
                    "the 3 600 are already quadrature counts: do not multiply by 4 again."),
            Mistake(lambda: Sensing().count_length * 1e6,
                    "that is the resolution with the library's 26 mm pulley; the question is "
                    "about r = 20 mm."),
        ),
        rtol=0.002),
    Exercise(
        "03.2",
        "ẑ is integrated by forward Euler while |v| is below the cut-off. If the cut-off were "
        "raised from 0.1 to 0.3 m/s, what would be the smallest control rate at which the "
        "integration is stable at the cut-off speed (§5.4 parameters)? Answer in Hz.",
        "Hz", lambda: min_observer_rate(_CUTOFF),
        mistakes=(
            Mistake(lambda: float(fr.lugre_p(LuGre(), _CUTOFF)),
                    "that is the rate p(v) itself, i.e. p·δt < 1 (no overshoot); forward Euler "
                    "is *stable* as long as |1 − p·δt| < 1."),
            Mistake(lambda: min_observer_rate(VELOCITY_CUTOFF),
                    "that is the bound at the thesis's cut-off of 0.1 m/s; p(v) = |v|/g(v) grows "
                    "with the speed."),
            Mistake(lambda: 1.0 / min_observer_rate(_CUTOFF),
                    "that looks like the largest time step in s; the answer is asked as a rate "
                    "in Hz."),
        ),
        hint="p(v) = |v|/g(v) of eq. (7.24); Euler multiplies the error by (1 − p·δt) per step."),
    Exercise(
        "03.3",
        "The velocity is estimated every N = 10 cycles at f = 3 000 Hz and filtered by the "
        "corrected first-order filter of ERRATA E4. What is the largest filter constant a for "
        "which the filter is still stable (the supremum)? Answer in 1/s.",
        "1/s", lambda: max_stable_filter_a(10 / _RATE_A, "corrected"),
        mistakes=(
            Mistake(lambda: max_stable_filter_a(10 / _RATE_A, "printed"),
                    "that is a·N·δt < 1: the limit of the *printed* recursion (6.14), whose "
                    "pole is −a·N·δt (or of keeping the pole positive). The corrected filter's "
                    "pole is 1 − a·N·δt, and stability needs only |pole| < 1."),
            Mistake(lambda: max_stable_filter_a(1 / _RATE_A, "corrected"),
                    "the filter runs once per velocity update, every N·δt, not every δt."),
        )),
    Exercise(
        "03.4",
        "At f = 2 500 Hz with the velocity estimated every N = 10 cycles, the raw estimate can "
        "only take multiples of a velocity quantum (library encoder). How large is it? Answer "
        "in m/s.",
        "m/s", lambda: Sensing().count_length * 2500.0 / 10,
        mistakes=(
            Mistake(lambda: Sensing().count_length * 2500.0,
                    "that is the quantum of the raw estimate with N = 1; over N cycles the "
                    "position difference is divided by N·δt."),
            Mistake(lambda: Sensing().count_length * 2500.0 * 10,
                    "the difference is divided by N·δt (a longer interval), so N makes the "
                    "quantum smaller, not larger."),
        ),
        rtol=0.005),
)
