"""Exercises of notebook 05_identification (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import math
from functools import cache

from .. import identification as idf
from ..studies import identification_lab as il
from . import Exercise, Mistake

# 05.1: the thesis's numbers (§5.3) with the corrected natural frequency (ERRATA E6), at a
# damping ratio above the thesis's ξ = 0.5 (whose σ1 notebook 05 §4 prints).
_M, _SIGMA0, _XI, _SIGMA2 = 2.0, 1e5, 0.7, 4.6
#: The notebook's questions are about what it prints (05 §3–§6: the mass with F_C, the F_C
#: difference, the ramp's error ratio); the exercises ask a neighbouring number it does not.


# The lab data are fixed files, so each fit is computed once per session (the checks call
# the solution and every mistake; the open-loop replays take ~0.1 s each).
@cache
def _step_fit(coulomb):
    return il.step_study(coulomb=coulomb)


@cache
def _glides():
    return il.glide_study()


def _positive_fc():
    return _glides().directional.positive.Fc


def _mass(coulomb):
    """The mass [kg] of the velocity-step fit with the Coulomb force ``coulomb`` [N]."""
    return _step_fit(coulomb).corrected.m


@cache
def _error_ratio(reference, log="decreasing"):
    """RMS position error of the thesis's linear model over that of ``reference`` on a log."""
    models = il.identified_models()
    comp = il.open_loop_validation(log, {k: models[k] for k in ("linear_thesis", reference)})
    return comp.metrics["linear_thesis"].rms / comp.metrics[reference].rms


EXERCISES = (
    Exercise(
        "05.1",
        "Linearised presliding, eqs. (5.14)–(5.15): with m = 2 kg, σ0 = 10⁵ N/m, σ2 = 4.6 N·s/m "
        "and a damping ratio ξ = 0.7 (instead of the thesis's 0.5), what bristle damping σ1 "
        "follows when ω_n is computed correctly (ERRATA E6)? Answer in N·s/m.",
        "N·s/m", lambda: idf.bristle_damping(_M, _SIGMA0, _XI, _SIGMA2).sigma1,
        mistakes=(
            Mistake(lambda: 2 * _M * _XI * 250.0 - _SIGMA2,
                    "that uses the printed ω_n = 250 rad/s; ω_n = √(σ0/m) (ERRATA E6)."),
            Mistake(lambda: 2 * _M * _XI * math.sqrt(_SIGMA0 / _M),
                    "(5.15) matches the whole damping σ1 + σ2 = 2 m ξ ω_n: subtract σ2."),
            Mistake(lambda: _M * _XI * math.sqrt(_SIGMA0 / _M) - _SIGMA2,
                    "the damping term of s² + 2ξω_n s + ω_n² has a factor 2."),
        ),
        rtol=0.005),
    Exercise(
        "05.2",
        "Fit the lab velocity step (datasets.load_velocity_step, A = 12 V from t = 0.1 s, "
        "K = 0.667 N/V) with the Coulomb force taken into account, m = τ β with β = (K A − "
        "F_C)/v_ss, once with F_C of the positive-direction glide fit (the step moves the cart "
        "forward) and once with F_C of the symmetric glide fit (both at v_s = 5 mm/s). By how "
        "much is the mass from the symmetric F_C larger? Answer in g.",
        "g", lambda: 1e3 * (_mass(_glides().symmetric.Fc) - _mass(_positive_fc())),
        mistakes=(
            Mistake(lambda: 1e3 * (_mass(_glides().directional.negative.Fc)
                                   - _mass(_positive_fc())),
                    "that uses the negative direction's F_C, not the symmetric fit's (which "
                    "averages both directions)."),
            Mistake(lambda: 1e3 * (_step_fit(None).printed.m - _mass(_positive_fc())),
                    "that compares with eq. (5.13) as printed, β = K A/v_ss, which leaves F_C "
                    "out altogether; both masses here take F_C into account."),
        ),
        rtol=0.01, hint="identification.fit_velocity_step(t, v, amplitude, K, t_step=…, "
                        "coulomb=…) gives m for a given F_C; fit_steady_state and "
                        "fit_steady_state_directional give F_C."),
    Exercise(
        "05.3",
        "Glides of both signs, eq. (5.8) fitted per direction at v_s = 5 mm/s: by what factor "
        "is the Coulomb friction for positive motion larger than for negative motion, "
        "F_C(v > 0)/F_C(v < 0)? Answer as a dimensionless ratio.",
        "dimensionless", lambda: _positive_fc() / _glides().directional.negative.Fc,
        mistakes=(
            Mistake(lambda: _positive_fc() / _glides().symmetric.Fc,
                    "that compares the positive fit with the symmetric one, which is neither "
                    "direction; fit v < 0 on its own."),
            Mistake(lambda: _glides().directional.negative.Fc / _positive_fc(),
                    "upside down: that is F_C(v < 0)/F_C(v > 0). The fit of the v < 0 glides "
                    "reports F_C as a magnitude (sgn v is in the regressor)."),
        ),
        rtol=0.005),
    Exercise(
        "05.4",
        "On the lab log with the decreasing input (u = 10/(1 + 2t), fig. 5.3), by what factor "
        "is the RMS position error of the thesis's linear model (β = 5.5 N·s/m, m = 2 kg) "
        "larger than that of the LuGre model identified per direction "
        "(studies.identification_lab.identified_models)? Answer as a dimensionless ratio.",
        "dimensionless", lambda: _error_ratio("lugre_directional"),
        mistakes=(
            Mistake(lambda: _error_ratio("lugre_thesis"),
                    "that is the ratio against the LuGre model with the thesis's §5.4 values; the "
                    "question asks about the model identified per direction."),
            Mistake(lambda: _error_ratio("lugre_symmetric"),
                    "that is the ratio against the symmetric identified LuGre model."),
            Mistake(lambda: 1.0 / _error_ratio("lugre_directional"),
                    "upside down: linear error divided by LuGre error."),
            Mistake(lambda: _error_ratio("lugre_directional", "ramp"),
                    "that is the ramp log of fig. 5.2; the question is about the decreasing "
                    "input of fig. 5.3."),
        ),
        rtol=0.02),
)
