"""The thesis's verified misprints (ERRATA E1–E9) and where the library implements each.

``ERRATA`` maps the item number to a short record: where it is printed, what
is correct, why it matters, the library objects (dotted names under
``frictionlib``) that follow the corrected form, and those that reproduce the
printed form so that a notebook can show what it does (``printed_in``; an
option is named with it, e.g. ``DynamicFeedback(observer_sign='printed')``).
:func:`resolve` turns those names into the objects, so a notebook can link to
their docstrings and a test can check that every reference exists. The
printed forms that are not an option of a library object live here:
:func:`printed_steady_state_friction` (E1), :class:`PrintedFeedforward` (E3),
:func:`re_g_printed` (E9).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .controllers import DynamicFeedback
from .friction import _params_for
from .params import Cart, LuGre
from .references import RefSample

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Erratum", "ERRATA", "resolve", "printed_steady_state_friction",
           "PrintedFeedforward", "re_g_printed", "table"]


@dataclass(frozen=True)
class Erratum:
    """One misprint: ``where`` printed, ``correct`` form, ``why`` it matters, ``implemented_in``.

    ``printed_in`` names the objects (or the option of one) that reproduce the
    printed form, for the notebooks that contrast the two; empty where only
    the corrected form exists.
    """

    number: str
    where: str
    correct: str
    why: str
    implemented_in: tuple
    printed_in: tuple = ()


ERRATA: dict[str, Erratum] = {e.number: e for e in (
    Erratum("E1", "eqs. (5.2), (5.6)",
            "F_ss = (F_C + (F_S − F_C) e^{−(v/v_s)²}) sgn v + σ2 v (printed: F_S + F_C)",
            "the printed form gives F_ss(0⁺) = F_S + 2F_C = 6.15 N instead of F_S = 2.15 N, "
            "and a least-squares fit with it identifies the wrong F_S",
            ("friction.steady_state_friction", "friction.stribeck", "friction.lugre_g",
             "identification.steady_state_regressor"),
            ("errata.printed_steady_state_friction",)),
    Erratum("E2", "eqs. (7.44), (7.49)",
            "observer ẑ̇ = x2 − p ẑ − q(e), the sign of (7.51)–(7.52), from (7.36)",
            "with the printed + sign the σ0 ẑ integral action at rest is positive feedback: "
            "a quantised 1 cm step never breaks away",
            ("controllers.DynamicFeedback", "controllers.DynamicFeedback.q"),
            ("controllers.DynamicFeedback(observer_sign='printed')",)),
    Erratum("E3", "eq. (7.49) (and 7.39)",
            "feed-forward m ẍ_d, not ẍ_d",
            "irrelevant for steps; raises the 0.1 sin t tracking error from ≈0.01 to ≈0.26 mm",
            ("controllers.DynamicFeedback.update", "controllers.COAL.update"),
            ("errata.PrintedFeedforward",)),
    Erratum("E4", "eq. (6.14), §7.4.3",
            "low-pass v_s[k] = v_s[k−1] + a δt (v_n[k] − v_s[k−1]), time constant 1/a",
            "the printed recursion amplifies noise at Nyquist by (1+aδt)/(1−aδt) > 1 "
            "instead of smoothing it",
            ("sensing.VelocityEstimator", "sensing.filter_gain", "params.Sensing",
             "sensing.filter_pole", "sensing.max_stable_filter_a"),
            ("params.Sensing(filter_form='printed')", "sensing.filter_gain(form='printed')",
             "sensing.filter_pole(form='printed')")),
    Erratum("E5", "§7.4.2, last paragraph",
            "k_i = σ0² h/(γ α) = −3.125 for α = −64 (printed ≈ 6.3)",
            "the size (and sign convention) of the new controller's integral action at rest",
            ("design.integral_gain", "controllers.DynamicFeedback.integral_gain")),
    Erratum("E6", "§5.3, after (5.15)",
            "ω_n = √(σ0/m) = 223.6 rad/s (printed 250); σ1 = 495 then means ξ ≈ 0.56",
            "the presliding damping the identified σ1 really gives",
            ("identification.bristle_damping",),
            ("studies.identification_lab.bristle_table",)),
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
            ("design.spr_re_g", "design.spr_im_g", "design.spr_test"),
            ("errata.re_g_printed",)),
)}


def resolve(dotted: str) -> Any:
    """The library object for a dotted name relative to ``frictionlib``.

    For example ``"design.spr_test"``; an option written after the name, as in
    ``"params.Sensing(filter_form='printed')"``, is ignored (the object is
    ``params.Sensing``).

    Examples
    --------
    >>> resolve("design.spr_test").__name__
    'spr_test'
    >>> resolve("controllers.DynamicFeedback(observer_sign='printed')").__name__
    'DynamicFeedback'
    """
    parts = dotted.split("(", 1)[0].split(".")
    obj = importlib.import_module(f"frictionlib.{parts[0]}")
    for i, name in enumerate(parts[1:], start=1):
        if not hasattr(obj, name) and hasattr(obj, "__path__"):     # a sub-package's module
            importlib.import_module(f"frictionlib.{'.'.join(parts[:i + 1])}")
        obj = getattr(obj, name)
    return obj


def table(printed: bool = False) -> list[tuple[str, ...]]:
    """Rows (number, where, correct, why, implemented_in as text) for display.

    With ``printed=True`` each row also ends with ``printed_in`` as text ("—"
    where the library has only the corrected form).
    """
    rows = []
    for e in ERRATA.values():
        row: tuple[str, ...] = (e.number, e.where, e.correct, e.why,
               ", ".join(f"frictionlib.{name}" for name in e.implemented_in))
        if printed:
            row += (", ".join(f"frictionlib.{name}" for name in e.printed_in) or "—",)
        rows.append(row)
    return rows


def printed_steady_state_friction(model: LuGre, v: ArrayLike) -> np.ndarray:
    """Eq. (5.2) *as printed* (ERRATA E1): ``(F_C + (F_S + F_C) e^{−(v/v_s)^δ}) sgn v + σ2 v`` [N].

    Kept only to show the misprint; the library's model is
    :func:`frictionlib.friction.steady_state_friction`.
    """
    v = np.asarray(v, dtype=float)
    Fc, Fs, vs, sigma2, delta = _params_for(model, v)
    level = Fc + (Fs + Fc) * np.exp(-np.abs(v / vs) ** delta)
    return level * np.sign(v) + sigma2 * v


class PrintedFeedforward:
    """The new controller with ẍ_d instead of m ẍ_d: eq. (7.49) as printed (ERRATA E3).

    Wraps a :class:`~frictionlib.controllers.DynamicFeedback` and hands it the
    reference acceleration divided by the model mass, so its ``m ẍ_d`` becomes
    ``ẍ_d``; everything else is the wrapped controller's. Kept only to show
    the misprint (notebook 07): tracking 0.1 sin t, the missing (m − 1) ẍ_d
    of force leaves an error of about 0.26 mm.

    Parameters
    ----------
    inner : DynamicFeedback

    Raises
    ------
    ValueError
        If ``inner`` is not a DynamicFeedback.

    Examples
    --------
    >>> from frictionlib import Sensing, Sine, metrics, simulate
    >>> def max_error_mm(ctrl):     # tracking 0.1 sin t, ideal sensing, from t = 2 s
    ...     run = simulate(ctrl, Sine(0.1, 1.0), 3.0, 5000.0, sensing=Sensing.ideal())
    ...     return round(metrics.tracking_error(run, start=2.0)["max"] * 1e3, 3)
    >>> max_error_mm(DynamicFeedback.from_poles(-10 + 10j))                      # m ẍ_d
    0.0
    >>> max_error_mm(PrintedFeedforward(DynamicFeedback.from_poles(-10 + 10j)))  # ẍ_d
    0.236
    """

    def __init__(self, inner: DynamicFeedback) -> None:
        if not isinstance(inner, DynamicFeedback):
            raise ValueError(f"PrintedFeedforward: {inner!r} is not a DynamicFeedback "
                             "(eq. 7.49 is the new controller's law)")
        self.inner = inner

    def bind_model(self, friction: LuGre, cart: Cart) -> None:
        """Bind the wrapped controller to the simulation's model."""
        self.inner.bind_model(friction, cart)

    def reset(self, dt: float) -> None:
        """Reset the wrapped controller."""
        self.inner.reset(dt)
        self._inv_m = 1.0 / (self.inner.cart or Cart()).m

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """The wrapped controller's voltage with ẍ_d/m passed as the acceleration [V]."""
        return self.inner.update(t, x_meas, v_est, RefSample(ref.x, ref.v, ref.a * self._inv_m))

    @property
    def z_hat(self) -> float:
        """The wrapped controller's ẑ [m]."""
        return self.inner.z_hat


def re_g_printed(omega: ArrayLike, k1: float, k2: float, friction: LuGre | None = None,
                 m: float | None = None) -> np.ndarray:
    """Re G(iω) with the denominator as printed in §6.4.1, (k1 − mω²)² + k2 ω² (ERRATA E9).

    Wrong, but positive like the correct one, so the sign of Re G — and the
    SPR condition — is the same; kept to show that in notebook 06. The
    library's form is :func:`frictionlib.design.spr_re_g`.

    Parameters
    ----------
    omega : array_like
        Angular frequency ω [rad/s].
    k1, k2 : float
        H(s) = k2 s + k1: [N/m], [N·s/m].
    friction : LuGre, optional
        Supplies σ0, σ1 (§5.4 default).
    m : float, optional
        Model mass [kg] (2 kg).

    Examples
    --------
    >>> from frictionlib.design import spr_re_g   # different values, the same sign
    >>> float(re_g_printed(10.0, 350.0, 450.0)), float(spr_re_g(10.0, 350.0, 450.0))
    (552.2222222222222, 1.8386977432482428)
    """
    friction = LuGre() if friction is None else friction
    m = Cart().m if m is None else m
    w2 = np.asarray(omega, dtype=float) ** 2
    a = k1 - m * w2
    return (friction.sigma0 * a + friction.sigma1 * k2 * w2) / (a * a + k2 * w2)
