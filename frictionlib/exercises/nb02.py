"""Exercises of notebook 02_friction_phenomena (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

from .. import design, friction
from ..params import LuGre
from ..studies import phenomena as ph
from . import Exercise, Mistake

# 02.1: a stiffer PD than the notebook's (kp = 64, kd = 11.4, whose limit §7 prints) [N/m, N·s/m]
_KP, _KD = 100.0, 15.0
# 02.2: the thesis's bristle damping [N·s/m] and a surface with a larger static level than the
# §5.4 one (whose condition notebook 02 §9 prints) [N]
_SIGMA1, _FS = 495.0, 2.5


def _first_slip_time():
    """Time [s] of the first slip of the fig. 5.10 spring pull, simulated."""
    d = ph.spring_pull(20.0, 0.01, duration=12.0)
    return float(ph.stick_slip_stats(d)["slip_times"][0])


EXERCISES = (
    Exercise(
        "02.1",
        "A PID regulator K u = −kp e − ki ∫e − kd ė with kp = 100 N/m, kd = 15 N·s/m drives "
        "the 2 kg cart whose friction is modelled as viscous only (σ2 = 4.6 N·s/m). Up to which "
        "integral gain ki is this linear loop stable (the supremum)? "
        "Answer in N/(m·s).",
        "N/(m·s)", lambda: design.pid_routh_limit(_KP, _KD, 2.0, LuGre().sigma2),
        mistakes=(
            Mistake(lambda: design.pid_routh_limit(_KP, _KD, 2.0, 0.0),
                    "the viscous friction σ2 adds to the damping: the s² coefficient is "
                    "kd + σ2, not kd."),
            Mistake(lambda: design.pid_routh_limit(_KP, _KD, 1.0, LuGre().sigma2),
                    "the mass multiplies s³ in m s³ + (kd + σ2) s² + kp s + ki; do not "
                    "drop it."),
        ),
        hint="write the characteristic polynomial and apply Routh–Hurwitz to a cubic."),
    Exercise(
        "02.2",
        "The notebook's global sufficient condition for passivity of v → F uses |z| ≤ F_S/σ0 "
        "and g(v) ≥ F_C/σ0. With σ1 = 495 N·s/m, F_S = 2.5 N and F_C = 2.0 N, what is the "
        "smallest σ2 for which it holds? Answer in N·s/m.",
        "N·s/m", lambda: friction.passivity_bounds(LuGre(sigma1=_SIGMA1, Fs=_FS))["sigma2_needed"],
        mistakes=(
            Mistake(lambda: _SIGMA1 * (_FS - 2.0) / _FS,
                    "the bound on |z|/g(v) is (F_S/σ0)/(F_C/σ0) = F_S/F_C, so divide the "
                    "difference by F_C (the smallest g), not by F_S."),
            Mistake(lambda: _SIGMA1 * _FS / 2.0,
                    "the σ1 v² of F v cancels part of the cross term: what must be covered is "
                    "σ1 (F_S/F_C − 1) v², not σ1 (F_S/F_C) v²."),
        )),
    Exercise(
        "02.3",
        "The cart of fig. 5.10 starts at rest with the spring relaxed; the spring end moves at "
        "0.01 m/s, k = 20 N/m. At what time does the first slip start (|v| > 1 mm/s) in the "
        "§5.4 model? An estimate within 3 % counts. Answer in s.",
        "s", _first_slip_time, rtol=0.03,
        mistakes=(
            Mistake(lambda: 2.0 / (20.0 * 0.01),
                    "that is when the spring force reaches the Coulomb level F_C; the cart "
                    "is held until it exceeds the static level F_S (and a little more)."),
            Mistake(lambda: 2.15 / 20.0,
                    "that is the spring extension F_S/k in metres; divide by the rate ẏ to "
                    "get a time."),
        ),
        hint="the spring force is k (ẏ t − x) and x stays within tens of µm while stuck."),
)
