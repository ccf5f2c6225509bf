"""What a contender knows, the contenders and how one is built."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .. import thesis
from ..controllers import (
    ADRC,
    ADRC_OBSERVER_RATIO,
    FEEDFORWARD_DEAD_BAND,
    LQI,
    PD,
    AntiWindupPID,
    DynamicFeedback,
    FeedforwardPD,
)
from ..design import check_pole
from ..params import (
    Cart,
    LuGre,
    Sensing,
    validate_number,
)
from ._common import _choice


class _WithContenders(Protocol):
    """What :func:`class_members` reads of a configuration (a :class:`BenchmarkConfig`; typed
    by its one field, so that this module, below ``config``, does not import it)."""

    contenders: tuple

# -- what a contender knows, and the contenders ------------------------------------------------

@dataclass(frozen=True)
class ControllerModel:
    """What a controller is told about the plant: its friction model, its cart and β.

    Attributes
    ----------
    friction : LuGre or DirectionalLuGre
        The friction model (used by the feed-forward and LuGre contenders only).
    cart : Cart
        Model mass m [kg], force constant K [N/V] and voltage limit [V].
    beta : float
        The design constant β [N·s/m] of the PD and PID rule (eq. 6.2 on m s² + β s): the
        identified σ2.
    source : str
        Where the friction model came from (a key of :data:`MODEL_SOURCES`).
    """

    friction: Any
    cart: Cart
    beta: float
    source: str = "identified"


def _nominal_model():
    """The thesis's model (§5.4) as a :class:`ControllerModel` (for examples and the panel)."""
    return ControllerModel(LuGre(), Cart(), LuGre().sigma2, "true")


@dataclass(frozen=True)
class Contender:
    """One controller of the benchmark and how it is tuned: one entry of :data:`CONTENDERS`.

    Attributes
    ----------
    key, label : str
        Short key and the printed name.
    cls : str
        Its class in the verdicts: "no friction model", "static model", "LuGre observer" (or a
        class of its own).
    needs : str
        What it must know of the plant beyond K, as printed.
    uses_friction : bool
        Whether its friction model matters (then it runs with every model source).
    knob, knob_unit : str
        Its own search knob and the knob's unit ("" for a plain number).
    knob_rule : float
        The knob's value by the tuning rule.
    knob_grid : tuple of float
        The knob's three values on the initial grid (geometric, ascending).
    knob_bounds : tuple of float
        (low, high): the knob stays strictly above low and at most high.
    make : callable
        ``make(pole, knob, model)`` → a fresh controller, for the pole −b1 + b2 i [1/s], the
        knob's value and a :class:`ControllerModel`.
    """

    key: str
    label: str
    cls: str
    needs: str
    uses_friction: bool
    knob: str
    knob_unit: str
    knob_rule: float
    knob_grid: tuple
    knob_bounds: tuple
    make: Callable = field(repr=False, compare=False)

    def __post_init__(self):
        grid = tuple(float(g) for g in self.knob_grid)
        if len(grid) != 3 or not grid[0] < grid[1] < grid[2] or self.knob_rule not in grid:
            raise ValueError(f"Contender {self.key!r}: knob_grid {self.knob_grid!r} must be "
                             "three ascending values that include knob_rule")
        low, high = self.knob_bounds
        if not (low < grid[0] and grid[2] <= high):
            raise ValueError(f"Contender {self.key!r}: knob_grid must lie inside knob_bounds "
                             f"{self.knob_bounds!r}")
        object.__setattr__(self, "knob_grid", grid)

    @property
    def knob_ratio(self) -> float:
        """The grid's ratio between neighbouring knob values (a search step)."""
        return math.sqrt(self.knob_grid[2] / self.knob_grid[0])

    def knob_text(self, value: float) -> str:
        """The knob's value with its unit, as printed ("h = 20", "dead band 2 mm/s")."""
        if self.knob_unit == "m/s":
            return f"{self.knob} {value * 1e3:.3g} mm/s"
        unit = f" {self.knob_unit}" if self.knob_unit else ""
        return f"{self.knob} = {value:.3g}{unit}"


def _scaled_pole(pole, c):
    b1, b2 = check_pole(pole)
    return complex(-b1 * c, b2 * c)


def _pole_with_damping(pole, zeta):
    """The pole of the same natural frequency with damping ratio ζ (0 < ζ ≤ 1)."""
    w = abs(complex(pole))
    return complex(-zeta * w, w * math.sqrt(max(0.0, 1.0 - zeta * zeta)))


def _pd(p, zeta, md):
    return PD.from_poles(_pole_with_damping(p, zeta), m=md.cart.m, beta=md.beta, cart=md.cart,
                         feedforward_mass=md.cart.m)


def _pid(p, ratio, md):
    return AntiWindupPID.from_poles(p, ratio, m=md.cart.m, beta=md.beta, cart=md.cart,
                                    feedforward_mass=md.cart.m)


def _ff(shape, drive):
    def make(p, knob, md):
        if drive == "desired":  # knob: the damping ratio ζ; no dead band on ẋ_d
            return FeedforwardPD.from_poles(_pole_with_damping(p, knob), shape, drive, 0.0,
                                            md.cart.m, md.beta, md.friction, md.cart)
        return FeedforwardPD.from_poles(p, shape, drive, knob, md.cart.m, md.beta, md.friction,
                                        md.cart)
    return make


def _adrc(p, ratio, md):
    return ADRC.from_poles(p, ratio, m=md.cart.m, cart=md.cart)


def _coal_by_pole(p, k, md):
    # C-O-A-L's linear part m s² + k2 s + k1 (F̂ cancels the friction): k1 = m|p|², k2 = 2 m b1 —
    # below the SPR bound of Theorem 6.2; the registry builds it without the SPR warning.
    b1, b2 = check_pole(p)
    m = md.cart.m
    return thesis.controller("COAL", k1=m * (b1 * b1 + b2 * b2), k2=2.0 * m * b1, k=k,
                             friction=md.friction, cart=md.cart)


def _df(p, h, md):
    return DynamicFeedback.from_poles(p, m=md.cart.m, h=h, friction=md.friction, cart=md.cart)


def lqi_weights(pole: complex, rho: float, m: float) -> tuple[Any, float]:
    """The LQI contender's stated weights ``Q = diag(q_e, q_ė, ρ q_∫)``, R = 1 1/N².

    At ρ = 1 they are the weights whose LQI optimum places the PID rule's poles, −b1 ± b2 i
    and −b1 (:func:`frictionlib.design.lqr_gains` on ``m ë = f``: the optimum's
    ``Δ(s)Δ(−s) = −m² s⁶ + q_ė s⁴ − q_e s² + q_∫`` for R = 1; with ω² = b1² + b2²):

    ``q_e = m² (ω⁴ + 4 b1⁴ − 2 b1² ω²)`` [1/m²], ``q_ė = m² (5 b1² − 2 ω²)`` [s²/m²],
    ``q_∫ = m² b1² ω⁴`` [1/(m·s)²].

    For the 45° poles −b ± b i, q_e = (m ω²)² is the rule's weight of
    :func:`frictionlib.design.rule_weights`, and the integral gain is the PID rule's 2 m b³. ρ
    [-] scales the integral weight: the contender's own knob (ρ > 1: a stronger integral).

    Raises
    ------
    ValueError
        ρ ≤ 0, or poles damped less than ζ = √0.4 ≈ 0.632 (then q_ė < 0: no diagonal Q has
        them as its optimum).

    Examples
    --------
    >>> Q, R = lqi_weights(-10 + 10j, 1.0, 2.0)
    >>> Q.diagonal().tolist(), R
    ([160000.0, 400.0, 16000000.0], 1.0)
    """
    b1, b2 = check_pole(pole)
    rho = validate_number("lqi_weights", "rho", rho, low=0, low_open=True,
                          allowed="the integral weight ratio must be > 0")
    m = validate_number("lqi_weights", "m", m, low=0, low_open=True,
                        allowed="the model mass must be > 0 kg")
    w2 = b1 * b1 + b2 * b2
    q_d = m * m * (5.0 * b1 * b1 - 2.0 * w2)
    if q_d < 0:
        raise ValueError(f"lqi_weights: the poles −{b1:g} ± {b2:g}i (ζ = "
                         f"{b1 / math.sqrt(w2):.3g}) are the LQI optimum of no diagonal Q; "
                         "the rule's poles must be damped at least ζ = √0.4 ≈ 0.632")
    q_e = m * m * (w2 * w2 + 4.0 * b1 ** 4 - 2.0 * b1 * b1 * w2)
    return np.diag([q_e, q_d, rho * m * m * b1 * b1 * w2 * w2]), 1.0


def _lqi(p, rho, md):
    # gains from the stated weights (LQI.from_weights); the observer gain k stays C-O-A-L's rule
    Q, R = lqi_weights(p, rho, md.cart.m)
    return LQI.from_weights(Q, R, m=md.cart.m, friction=md.friction, cart=md.cart)


_ZETA = math.sqrt(0.5)
_NONE, _STATIC, _LUGRE = "no friction model", "static model", "LuGre observer"
_INF = math.inf


def _c(key, label, cls, needs, uses, knob, unit, rule, grid, bounds, make):
    return Contender(key, label, cls, needs, uses, knob, unit, float(rule), tuple(grid),
                     tuple(bounds), make)


#: The contenders by key, in table order. A new contender is one more entry.
CONTENDERS: dict[str, Contender] = {c.key: c for c in (
    _c("pd", "PD (eq. 6.2)", _NONE, "m, σ2 (the rule's β)", False, "damping ζ", "", _ZETA,
       (0.5, _ZETA, 1.0), (0.0, 1.0), _pd),
    _c("pid", "PID + anti-windup", _NONE, "m, σ2 (the rule's β)", False, "integral pole / b1",
       "", 1.0, (0.25, 1.0, 4.0), (0.0, _INF), _pid),
    _c("ff_coulomb_desired", "PD + Coulomb FF (ẋ_d)", _STATIC, "m, F_C, σ2", True,
       "damping ζ", "", _ZETA, (0.5, _ZETA, 1.0), (0.0, 1.0), _ff("coulomb", "desired")),
    _c("ff_coulomb_estimated", "PD + Coulomb FF (v̂, dead band)", _STATIC, "m, F_C, σ2", True,
       "dead band", "m/s", FEEDFORWARD_DEAD_BAND, (5e-4, 2e-3, 8e-3), (0.0, _INF),
       _ff("coulomb", "estimated")),
    _c("ff_stribeck_desired", "PD + Stribeck FF (ẋ_d)", _STATIC, "m, F_C, F_S, v_s, σ2", True,
       "damping ζ", "", _ZETA, (0.5, _ZETA, 1.0), (0.0, 1.0), _ff("stribeck", "desired")),
    _c("ff_stribeck_estimated", "PD + Stribeck FF (v̂, dead band)", _STATIC,
       "m, F_C, F_S, v_s, σ2", True, "dead band", "m/s", FEEDFORWARD_DEAD_BAND,
       (5e-4, 2e-3, 8e-3), (0.0, _INF), _ff("stribeck", "estimated")),
    _c("adrc", "ADRC (linear ESO)", _NONE, "m", False, "ω_o/ω_c", "", ADRC_OBSERVER_RATIO,
       (2.5, ADRC_OBSERVER_RATIO, 10.0), (0.0, _INF), _adrc),
    _c("coal", "C-O-A-L (§6.4)", _LUGRE, "m and all six LuGre parameters", True,
       "observer gain k", "1/s", 1e-3, (1e-4, 1e-3, 1e-2), (0.0, _INF), _coal_by_pole),
    _c("df", "new controller (eq. 7.49)", _LUGRE, "m and all six LuGre parameters", True, "h",
       "", 20.0, (5.0, 20.0, 80.0), (0.0, _INF), _df),
    # issue 26 item 3: LQI gains (from stated weights) on C-O-A-L's LuGre observer
    _c("lqi", "LQI + LuGre observer (§8.2)", _LUGRE, "m and all six LuGre parameters", True,
       "integral weight ρ", "", 1.0, (1.0 / 16.0, 1.0, 16.0), (0.0, _INF), _lqi),
)}


def _contender(key):
    return CONTENDERS[_choice("benchmark", "contender", key, CONTENDERS)]


def contender_classes(keys: Sequence[str] | None = None) -> dict[str, tuple[str, ...]]:
    """{class: contender keys} in the order the classes first appear among ``keys``.

    Examples
    --------
    >>> list(contender_classes())
    ['no friction model', 'static model', 'LuGre observer']
    """
    out: dict[str, list[str]] = {}
    for key in (CONTENDERS if keys is None else keys):
        out.setdefault(_contender(key).cls, []).append(key)
    return {c: tuple(k) for c, k in out.items()}


def class_members(config: _WithContenders, name: str) -> tuple[str, ...]:
    """The contenders a name stands for in ``config``: a contender key, or a class's members."""
    if name in CONTENDERS and name in config.contenders:
        return (name,)
    classes = contender_classes(config.contenders)
    if name in classes:
        return classes[name]
    raise ValueError(f"compare: {name!r} is neither a contender nor a class of this benchmark; "
                     f"expected one of {', '.join([*config.contenders, *classes])}")


def rule_parameters(key: str) -> dict[str, float]:
    """``{"bandwidth": 1.0, "knob": …}``: a contender's parameters by the tuning rule.

    Examples
    --------
    >>> rule_parameters("adrc")
    {'bandwidth': 1.0, 'knob': 5.0}
    """
    return {"bandwidth": 1.0, "knob": _contender(key).knob_rule}


def build(key: str, pole: complex, bandwidth: float = 1.0, knob: float | None = None,
          model: ControllerModel | None = None) -> Any:
    """A fresh controller of contender ``key``.

    Parameters
    ----------
    key : str
        A key of :data:`CONTENDERS`.
    pole : complex
        The rule's pole −b1 + b2 i [1/s].
    bandwidth : float
        Factor c > 0 on the pole (gains ∝ c², c).
    knob : float, optional
        The contender's own knob (default: the rule's).
    model : ControllerModel, optional
        What the controller knows (default: the thesis's model, §5.4: LuGre(), 2 kg, β = σ2).

    Examples
    --------
    >>> build("pid", -10 + 10j)
    AntiWindupPID(kp=800.0, ki=4000.0, kd=55.4, feedforward_mass=2.0)
    >>> build("coal", -10 + 10j, bandwidth=2.0).k1   # m (b1² + b2²) at −20 ± 20i
    1600.0
    """
    bandwidth = validate_number("build", "bandwidth", bandwidth, low=0, low_open=True,
                                allowed="the bandwidth factor must be > 0")
    c = _contender(key)
    knob = c.knob_rule if knob is None else float(knob)
    low, high = c.knob_bounds
    if not low < knob <= high:
        raise ValueError(f"build: {c.knob} = {knob!r} lies outside its bounds ({low:g}, "
                         f"{high:g}] for {c.label}")
    return c.make(_scaled_pole(pole, bandwidth), knob, model or _nominal_model())


def sensing_for(rate: float, phase: float = 0.0) -> Sensing:
    """The benchmark's apparatus at ``rate`` [Hz]: velocity over 5 ms (N ≥ 1), a = 60 1/s.

    That is the new controller's estimator of §7.4.3 (every 25 cycles at 5 kHz) kept at the same
    5 ms at every rate — :func:`frictionlib.thesis.sensing` ``("DF", phase, rate)``.

    Examples
    --------
    >>> [sensing_for(r).velocity_every for r in (250.0, 1000.0, 3000.0, 5000.0)]
    [1, 5, 15, 25]
    """
    return thesis.sensing("DF", phase=phase, rate=rate)
