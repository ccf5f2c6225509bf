"""Exercises of notebook 00_start_here (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import math

from .. import friction as fr
from ..errata import printed_steady_state_friction
from ..params import Cart, LuGre
from . import Exercise, Mistake

# --------------------------------------------------------------------------------------
# Notebook 00: start here
# --------------------------------------------------------------------------------------

_V0 = 1e-9  # "0⁺": a velocity small enough that σ2 v and the exponent's decay vanish
_SURFACE = dict(Fc=1.2, Fs=1.8)  # 00.1: another surface than the thesis's
_LOADED_MASS = 5.0  # 00.3: the cart with extra load [kg]
# 00.2: the classic parameter set (the notebooks state the bound for the §5.4 one)
_CLASSIC = LuGre.canudas1995()

EXERCISES = (
    Exercise(
        "00.1",
        "Another surface has F_C = 1.2 N and F_S = 1.8 N (σ2, v_s as in §5.4). What is its "
        "steady-state friction F_ss(v) in the limit v → 0⁺, by eq. (5.2) as corrected in "
        "ERRATA E1? Answer in N.",
        "N", lambda: float(fr.steady_state_friction(LuGre(**_SURFACE), _V0)),
        mistakes=(
            Mistake(lambda: float(printed_steady_state_friction(LuGre(**_SURFACE), _V0)),
                    "that is eq. (5.2) *as printed*, F_C + (F_S + F_C) at v = 0⁺, i.e. "
                    "F_S + 2F_C. ERRATA E1: the bracket is F_S − F_C, as in eq. (4.3)."),
            Mistake(lambda: LuGre(**_SURFACE).Fc,
                    "that is the Coulomb level F_C, the limit for large |v| (without σ2 v); "
                    "at v → 0⁺ the exponential is 1, not 0."),
        ),
        hint="set v → 0⁺ in eq. (4.3)/(5.2): the exponential tends to 1 and sgn v to +1."),
    Exercise(
        "00.2",
        "Property 1 bounds the bristle deflection: |z(t)| ≤ max g(v). What is this bound for "
        "the classic parameter set of Canudas de Wit et al. (1995), LuGre.canudas1995(): "
        "σ0 = 10⁵ N/m, F_C = 1 N, F_S = 1.5 N? Answer in µm.",
        "µm", lambda: _CLASSIC.z_max * 1e6,
        mistakes=(
            Mistake(lambda: _CLASSIC.Fc / _CLASSIC.sigma0 * 1e6,
                    "that is F_C/σ0, the value of g(v) at high speed; g(v) is largest at v = 0, "
                    "where the Stribeck term is largest."),
            Mistake(lambda: (_CLASSIC.Fs + 2 * _CLASSIC.Fc) / _CLASSIC.sigma0 * 1e6,
                    "that uses the printed eq. (5.2) (ERRATA E1): g(0) is F_S/σ0 only with the "
                    "corrected sign."),
        ),
        hint="g(v) of eq. (4.3) is decreasing in |v| when F_S > F_C; evaluate it at its maximum."),
    Exercise(
        "00.3",
        "Linearised presliding dynamics m ẍ + (σ1 + σ2) ẋ + σ0 x = 0 (eq. 5.14): what is the "
        "natural frequency ω_n with σ0 = 10⁵ N/m when the cart is loaded to m = 5 kg? Answer in "
        "rad/s (ERRATA E6 shows the thesis's own value for 2 kg is misprinted).",
        "rad/s", lambda: math.sqrt(LuGre().sigma0 / _LOADED_MASS),
        mistakes=(
            Mistake(lambda: math.sqrt(LuGre().sigma0 / Cart().m),
                    "that is ω_n of the unloaded 2 kg cart; the question is about m = 5 kg."),
            Mistake(lambda: 250.0,
                    "that is the value printed in §5.3 for the unloaded cart, which ERRATA E6 "
                    "corrects; compute ω_n from σ0 and the loaded mass."),
            Mistake(lambda: math.sqrt(LuGre().sigma0 / _LOADED_MASS) / (2 * math.pi),
                    "that is the frequency in Hz (ω_n/2π); the answer is asked in rad/s."),
            Mistake(lambda: math.sqrt(LuGre().sigma0 * _LOADED_MASS),
                    "the mass belongs in the denominator: ω_n² = stiffness/mass."),
        )),
)
