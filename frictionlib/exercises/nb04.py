"""Exercises of notebook 04_beyond_lugre (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

from ..params import GMS, ElastoPlastic, LuGre
from ..studies import beyond_lugre as bl
from . import Exercise, Mistake

_BIAS = 0.3          # 04.1: bias force [N] (notebook 04 §2 runs 0.5 N, whose margin equals it)
_X_VIRGIN = 20e-6    # 04.2: displacement from rest [m]
_X_CYCLE = 40e-6     # 04.3: amplitude of the displacement cycle [m]
_K_ONE = 1e5         # 04.3: stiffness of the single element [N/m]


def _elastic_limit():
    """σ0 z_ba [N]: the force at the edge of the elasto-plastic stiction region."""
    ep = ElastoPlastic()
    return ep.sigma0 * ep.z_ba


def _elastic_margin():
    return _elastic_limit() - _BIAS


def _three_blocks():
    return GMS.from_lugre(LuGre(), n_blocks=3)


def _virgin_force():
    """Friction [N] after a slow displacement of 20 µm from rest, simulated."""
    return float(bl.imposed_path(_three_blocks(), [0.0, _X_VIRGIN])["F"].iloc[-1])


def _one_element():
    return GMS(stiffness=(_K_ONE,), alpha=(1.0,))


EXERCISES = (
    Exercise(
        "04.1",
        "The elasto-plastic model with the thesis's σ0 = 10⁵ N/m and z_ba = 10 µm carries a "
        "bias force of 0.3 N plus an oscillation A sin ωt, slow enough that the bristles "
        "follow the force (σ0 z ≈ f). Up to which amplitude A do they stay inside the "
        "stiction region, where the position cannot drift? Answer in N.",
        "N", _elastic_margin,
        mistakes=(
            Mistake(_elastic_limit,
                    "that is the whole elastic limit σ0 z_ba; the bias already uses part of it "
                    "on every crest."),
            Mistake(lambda: LuGre().Fs - _BIAS,
                    "that is the margin to the static level F_S; the elasto-plastic bristles "
                    "start to yield much earlier, at the break-away deflection z_ba."),
            Mistake(lambda: 0.5 * _elastic_margin(),
                    "A is the amplitude, not the peak-to-peak swing: the crest is bias + A."),
        ),
        hint="the largest force of the cycle is bias + A; the bristles yield once σ0 z > σ0 z_ba."),
    Exercise(
        "04.2",
        "A GMS model has three blocks of equal stiffness σ0/3 = 33 333 N/m and thresholds "
        "α_i F_S with α = GMS.from_lugre(LuGre(), n_blocks=3).alpha and F_S = 2.15 N. Starting "
        "from rest it is displaced slowly by 20 µm in one direction. What friction force does "
        "it hold? An answer within 1 % counts. Answer in N.",
        "N", _virgin_force,
        mistakes=(
            Mistake(lambda: LuGre().sigma0 * _X_VIRGIN,
                    "σ0 x treats all three blocks as springs; a block cannot hold more than its "
                    "threshold α_i F_S."),
            Mistake(lambda: LuGre().Fs,
                    "F_S is reached only when every block slips; the strongest one has not "
                    "reached its threshold yet."),
        ),
        hint="each block contributes min(k_i x, α_i F_S)."),
    Exercise(
        "04.3",
        "A single Maxwell element — a spring k = 10⁵ N/m in series with a slip block that "
        "slips at F_y = 2.15 N (GMS with one block) — is moved slowly through the displacement "
        "cycle x = 0 → 40 µm → −40 µm → 40 µm. How much energy does it dissipate per cycle "
        "once the cycle repeats? Answer in µJ.",
        "µJ", lambda: bl.cycle_energy(_one_element(), _X_CYCLE) * 1e6,
        mistakes=(
            Mistake(lambda: 4 * LuGre().Fs * _X_CYCLE * 1e6,
                    "the block does not slip over the whole stroke: after each reversal the "
                    "spring first unloads and reloads elastically over 2 F_y/k."),
            Mistake(lambda: 2 * LuGre().Fs * (_X_CYCLE - LuGre().Fs / _K_ONE) * 1e6,
                    "that is one half of the cycle (one stroke); the loop has two."),
        ),
        hint="the loop is a parallelogram: height 2 F_y, slip distance per stroke 2 (X − F_y/k)."),
)
