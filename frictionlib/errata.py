"""The thesis's verified misprints (ERRATA E1–E9) and where the library implements each.

``ERRATA`` maps the item number to a short record: where it is printed, what
is correct, why it matters, and the library objects (dotted names under
``frictionlib``) that follow the corrected form. :func:`resolve` turns those
names into the objects, so a notebook can link to their docstrings and a test
can check that every reference exists. The printed forms that a notebook
contrasts with the corrected ones live here too (:func:`printed_steady_state_friction`).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from .friction import _params_for

__all__ = ["Erratum", "ERRATA", "resolve", "printed_steady_state_friction", "table"]


@dataclass(frozen=True)
class Erratum:
    """One misprint: ``where`` printed, ``correct`` form, ``why`` it matters, ``implemented_in``."""

    number: str
    where: str
    correct: str
    why: str
    implemented_in: tuple


ERRATA = {e.number: e for e in (
    Erratum("E1", "eqs. (5.2), (5.6)",
            "F_ss = (F_C + (F_S − F_C) e^{−(v/v_s)²}) sgn v + σ2 v (printed: F_S + F_C)",
            "the printed form gives F_ss(0⁺) = F_S + 2F_C = 6.15 N instead of F_S = 2.15 N, "
            "and a least-squares fit with it identifies the wrong F_S",
            ("friction.steady_state_friction", "friction.stribeck", "friction.lugre_g",
             "identification.steady_state_regressor")),
    Erratum("E2", "eqs. (7.44), (7.49)",
            "observer ẑ̇ = x2 − p ẑ − q(e), the sign of (7.51)–(7.52), from (7.36)",
            "with the printed + sign the σ0 ẑ integral action at rest is positive feedback: "
            "a quantised 1 cm step never breaks away",
            ("controllers.DynamicFeedback", "controllers.DynamicFeedback.q")),
    Erratum("E3", "eq. (7.49) (and 7.39)",
            "feed-forward m ẍ_d, not ẍ_d",
            "irrelevant for steps; raises the 0.1 sin t tracking error from ≈0.01 to ≈0.26 mm",
            ("controllers.DynamicFeedback.update", "controllers.COAL.update")),
    Erratum("E4", "eq. (6.14), §7.4.3",
            "low-pass v_s[k] = v_s[k−1] + a δt (v_n[k] − v_s[k−1]), time constant 1/a",
            "the printed recursion amplifies noise at Nyquist by (1+aδt)/(1−aδt) > 1 "
            "instead of smoothing it",
            ("sensing.VelocityEstimator", "sensing.filter_gain", "params.Sensing",
             "apparatus.filter_pole", "apparatus.max_stable_filter_a")),
    Erratum("E5", "§7.4.2, last paragraph",
            "k_i = σ0² h/(γ α) = −3.125 for α = −64 (printed ≈ 6.3)",
            "the size (and sign convention) of the new controller's integral action at rest",
            ("design.integral_gain", "controllers.DynamicFeedback.integral_gain")),
    Erratum("E6", "§5.3, after (5.15)",
            "ω_n = √(σ0/m) = 223.6 rad/s (printed 250); σ1 = 495 then means ξ ≈ 0.56",
            "the presliding damping the identified σ1 really gives",
            ("identification.bristle_damping",)),
    Erratum("E7", "eq. (7.29)",
            "ẋ2 = (1/m)(α x1 + β x2): α multiplies position, β velocity",
            "notation only; the gains of (7.47)–(7.48) follow the corrected form",
            ("design.dynamic_feedback_gains", "design.lyapunov_P")),
    Erratum("E8", "eq. (7.42)",
            "observer term 2 Â1ᵀ P e/γ; the cross terms cancel: U̇ = −eᵀTe − γ p z̃²",
            "proof step only: the Lyapunov argument behind the new controller holds",
            ("design.lyapunov_P", "design.lyapunov_P_scipy")),
    Erratum("E9", "§6.4.1, Re G(iω)",
            "denominator (k1 − mω²)² + k2² ω² (printed k2 ω²)",
            "harmless: the SPR condition k1 > 0, k2 > σ0 m/σ1 = 404.04 kg/s is unaffected",
            ("design.spr_re_g", "design.spr_test")),
)}


def resolve(dotted):
    """The library object for a dotted name relative to ``frictionlib``.

    For example ``"design.spr_test"``.
    """
    parts = dotted.split(".")
    obj = importlib.import_module(f"frictionlib.{parts[0]}")
    for name in parts[1:]:
        obj = getattr(obj, name)
    return obj


def table():
    """Rows (number, where, correct, why, implemented_in as text) for display."""
    return [(e.number, e.where, e.correct, e.why,
             ", ".join(f"frictionlib.{name}" for name in e.implemented_in))
            for e in ERRATA.values()]


def printed_steady_state_friction(model, v):
    """Eq. (5.2) *as printed* (ERRATA E1): ``(F_C + (F_S + F_C) e^{−(v/v_s)^δ}) sgn v + σ2 v`` [N].

    Kept only to show the misprint; the library's model is
    :func:`frictionlib.friction.steady_state_friction`.
    """
    v = np.asarray(v, dtype=float)
    Fc, Fs, vs, sigma2, delta = _params_for(model, v)
    level = Fc + (Fs + Fc) * np.exp(-np.abs(v / vs) ** delta)
    return level * np.sign(v) + sigma2 * v
