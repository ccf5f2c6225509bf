"""Exercises of notebook 05_identification (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import math
from functools import cache

from .. import identification as idf
from ..studies import identification_lab as il
from . import Exercise, Mistake

# 05.1: the thesis's numbers (§5.3) with the corrected natural frequency (ERRATA E6).
_M, _SIGMA0, _XI, _SIGMA2 = 2.0, 1e5, 0.5, 4.6


# The lab data are fixed files, so each fit is computed once per session (the checks call
# the solution and every mistake; the open-loop replays take ~0.1 s each).
@cache
def _step_fit(coulomb):
    return il.step_study(coulomb=coulomb)


@cache
def _glides():
    return il.glide_study()


@cache
def _ramp_ratio(reference):
    models = il.identified_models()
    comp = il.open_loop_validation("ramp", {k: models[k] for k in ("linear_thesis", reference)})
    return comp.metrics["linear_thesis"].rms / comp.metrics[reference].rms


EXERCISES = (
    Exercise(
        "05.1",
        "Linearised presliding, eqs. (5.14)–(5.15): with m = 2 kg, σ0 = 10⁵ N/m, σ2 = 4.6 N·s/m "
        "and the thesis's damping ratio ξ = 0.5, what bristle damping σ1 follows when ω_n is "
        "computed correctly (ERRATA E6)? Answer in N·s/m.",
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
        "K = 0.667 N/V) and take the Coulomb force into account: β = (K A − F_C)/v_ss with F_C "
        "of the positive-direction glide fit at v_s = 5 mm/s (the step moves the cart in the "
        "positive direction). What mass m = τ β follows? Answer in kg.",
        "kg", lambda: _step_fit(_glides().directional.positive.Fc).corrected.m,
        mistakes=(
            Mistake(lambda: _step_fit(None).printed.m,
                    "that is eq. (5.13) as printed, β = K A/v_ss: the Coulomb force also opposes "
                    "the drive, so K A − F_C, not K A, balances β v_ss."),
            Mistake(lambda: _step_fit(_glides().symmetric.Fc).corrected.m,
                    "that F_C comes from the symmetric fit, which averages both directions; the "
                    "step moves in the positive direction."),
            Mistake(lambda: _step_fit(_glides().directional.negative.Fc).corrected.m,
                    "that is the negative direction's F_C; the step moves the cart forward."),
        ),
        rtol=0.003, hint="identification.fit_velocity_step(t, v, amplitude, K, t_step=…, "
                         "coulomb=…) gives m; fit_steady_state_directional gives F_C per sign."),
    Exercise(
        "05.3",
        "Glides of both signs, eq. (5.8) fitted per direction at v_s = 5 mm/s: how much larger "
        "is the Coulomb friction for positive motion than for negative motion, F_C(v > 0) − "
        "F_C(v < 0)? Answer in N.",
        "N", lambda: _glides().directional.difference["Fc"],
        mistakes=(
            Mistake(lambda: _glides().directional.positive.Fc - _glides().symmetric.Fc,
                    "that compares the positive fit with the symmetric one, which is neither "
                    "direction; fit v < 0 on its own."),
            Mistake(lambda: _glides().directional.positive.Fc + _glides().directional.negative.Fc,
                    "that is a sum: the fit of the v < 0 glides already reports F_C as a "
                    "magnitude (sgn v is in the regressor), so subtract it."),
        ),
        rtol=0.01),
    Exercise(
        "05.4",
        "On the lab ramp log (u = 2t, fig. 5.2), by what factor is the RMS position error of the "
        "thesis's linear model (β = 5.5 N·s/m, m = 2 kg) larger than that of the LuGre model "
        "identified per direction (studies.identification_lab.identified_models)? Answer as a "
        "dimensionless ratio.",
        "dimensionless", lambda: _ramp_ratio("lugre_directional"),
        mistakes=(
            Mistake(lambda: _ramp_ratio("lugre_thesis"),
                    "that is the ratio against the LuGre model with the thesis's §5.4 values; the "
                    "question asks about the model identified per direction."),
            Mistake(lambda: _ramp_ratio("lugre_symmetric"),
                    "that is the ratio against the symmetric identified LuGre model."),
            Mistake(lambda: 1.0 / _ramp_ratio("lugre_directional"),
                    "upside down: linear error divided by LuGre error."),
        ),
        rtol=0.02),
)
