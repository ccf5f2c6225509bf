"""Exercises of notebook 08_conclusions_and_future_work (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import math

from .. import friction as fr
from ..params import LuGre, Sensing
from ..studies import future_work as fw
from . import Exercise, Mistake

_RATE = 800.0  # 08.1: a control rate below the Euler limit [Hz]
_SCALE = 0.8  # 08.2: plant friction / model friction
_SPEED = 0.05  # 08.2: steady glide speed [m/s]
_FAST = 5000.0  # 08.3: the new controller's rate [Hz]


def _excess(factor):
    return factor * float(fr.steady_state_friction(LuGre(), _SPEED))


EXERCISES = (
    Exercise(
        "08.1",
        "At a control rate of 800 Hz the observer's ẑ is advanced by forward Euler while the "
        "cart moves at the cut-off speed 0.1 m/s (§5.4 parameters). By what factor does one "
        "step multiply an error of ẑ, in magnitude |1 − p·δt|? (dimensionless)",
        "dimensionless", lambda: abs(1.0 - fw.cutoff_p_dt(_RATE)),
        mistakes=(
            Mistake(lambda: fw.cutoff_p_dt(_RATE),
                    "that is p·δt itself; the Euler step multiplies the error by (1 − p·δt)."),
            Mistake(lambda: math.exp(-fw.cutoff_p_dt(_RATE)),
                    "that is the factor e^(−p·δt) of the exact update, which always shrinks the "
                    "error; the question is about forward Euler."),
            Mistake(lambda: abs(1.0 - fw.cutoff_p_dt(3000.0)),
                    "that is the factor at the thesis's 3 000 Hz; the question is about 800 Hz."),
        ),
        hint="p(v) = |v|/g(v) (eq. 7.24) with σ0 g(v) ≈ F_C at 0.1 m/s; δt = 1/f."),
    Exercise(
        "08.2",
        "The plant's friction is 0.8 × the controller's model (LuGre().scaled(0.8): the model "
        "over-estimates friction). While the cart glides steadily at 0.05 m/s, how much more "
        "force does the model-based compensation supply than the plant's friction needs "
        "(model's steady-state friction minus the plant's)? Answer in N.",
        "N", lambda: _excess(1.0 - _SCALE),
        mistakes=(
            Mistake(lambda: (1.0 - _SCALE) * LuGre().Fc,
                    "you left out the viscous part σ2·v of the steady-state friction."),
            Mistake(lambda: (1.0 - _SCALE) * LuGre().Fs,
                    "that uses the static level F_S; at 0.05 m/s = 10 v_s the Stribeck term "
                    "has vanished and the level is F_C."),
            Mistake(lambda: _excess(1.0 / _SCALE - 1.0),
                    "the difference is 0.2 × the model's force (or 0.25 × the plant's), not "
                    "0.25 × the model's."),
        ),
        hint="Steady state: F = F_C + (F_S − F_C) e^(−(v/v_s)²) + σ2 v (eq. 4.3, ERRATA E1)."),
    Exercise(
        "08.3",
        "At 5 kHz with the raw velocity estimate (a position difference every cycle, no "
        "filter), the smallest nonzero speed the controller can see is one encoder count per "
        "sample. How many times the observer's cut-off speed 0.1 m/s is it? (dimensionless)",
        "dimensionless", lambda: Sensing().count_length * _FAST / 0.1,
        mistakes=(
            Mistake(lambda: Sensing().count_length * _FAST / 25 / 0.1,
                    "that is with the velocity every 25 cycles (N = 25); the raw estimate "
                    "differences every cycle."),
            Mistake(lambda: 0.1 / (Sensing().count_length * _FAST),
                    "that is the cut-off divided by the quantum; the question asks the other "
                    "way round."),
            Mistake(lambda: Sensing(pulley_radius=0.026).count_length / 4 * _FAST / 0.1,
                    "the 3 600 are already quadrature counts: do not divide by 4."),
        ),
        rtol=0.005),
)
