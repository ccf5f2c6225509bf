"""The one registry of names: controllers, sensing setups and references built from a name.

Every name-to-object lookup of the suite goes through here: the thesis's
experiment table (:mod:`frictionlib.thesis`), the studies behind the notebooks,
the gain maps (:mod:`frictionlib.maps`) and the compensator benchmark. One set
of canonical keys, with the thesis's spellings as aliases, matched in any
letter case:

==========  ==================================================  ====================================
key         class                                               aliases
==========  ==================================================  ====================================
``PD``      :class:`~frictionlib.controllers.PD`                ``pd``
``COAL``    :class:`~frictionlib.controllers.COAL`              ``C-O-A-L``, ``coal``
``DF``      :class:`~frictionlib.controllers.DynamicFeedback`   ``new``, ``new controller``,
                                                                ``dynamic feedback``,
                                                                ``dynamic_feedback``
``PID``     :class:`~frictionlib.controllers.PID`               ``pid`` (§4.2's regulator)
``AWPID``   :class:`~frictionlib.controllers.AntiWindupPID`     ``anti-windup PID``
``FFPD``    :class:`~frictionlib.controllers.FeedforwardPD`     ``PD+FF``, ``feedforward PD``
``ADRC``    :class:`~frictionlib.controllers.ADRC`              ``ESO``
``ADAPT``   :class:`~frictionlib.controllers.AdaptiveLuGre`     ``adaptive``, ``adaptive LuGre``
``LQI``     :class:`~frictionlib.controllers.LQI`               ``LQR``, ``optimal``
==========  ==================================================  ====================================

A controller is built either from its gains (the class's own constructor) or
from closed-loop poles (its ``from_poles``); poles may be given as ``pole``
(−b1 + b2 i), ``b`` (−b ± b i, the thesis's 45° poles) or ``pole_radius``
(r: −r/√2 (1 ∓ i)).

This module sits just above the controllers, sensing and references and
below :mod:`frictionlib.simulation`, so that every layer above may use it;
:mod:`frictionlib.thesis` re-exports it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .controllers import (
    ADRC,
    COAL,
    LQI,
    PD,
    PID,
    AdaptiveLuGre,
    AntiWindupPID,
    DynamicFeedback,
    FeedforwardPD,
)
from .design import SPRWarning
from .params import Sensing, validate_number
from .references import Sine, Step, thesis_composite_path

if TYPE_CHECKING:
    from .references import Reference

__all__ = ["Apparatus", "APPARATUS", "ControllerKind", "CONTROLLER_KINDS", "NAMES",
           "ALIASES", "CONTROLLER_DEFAULTS", "REFERENCE_ALIASES", "controller_kind", "controller",
           "sensing", "reference", "ControllerSetup"]


@dataclass(frozen=True)
class Apparatus:
    """How the thesis runs one controller: control rate and velocity estimate.

    PD at 250 Hz with the raw difference every cycle (§6.3); C-O-A-L at 3 kHz,
    velocity every 10 cycles filtered with a = 80 (§6.4.3); the new controller
    at 5 kHz, every 25 cycles with a = 60 (§7.4.3). The filter is the corrected
    one of ERRATA E4.

    Where the filter runs (``filter_placement``, see :class:`~frictionlib.params.Sensing`):
    §6.4.3 says of the C-O-A-L that "velocity was estimated and smoothed every
    10 cycles", so its filter steps once per new estimate ("estimate"). For the
    new controller §7.4.3 says "velocity was estimated every 25 cycles" and
    "the velocity signal was smoothed at each step with the first order filter"
    written with δt. That sentence can be read as "at each control step" or as
    "at each estimation step"; we keep "estimate" for it too, because the text
    introduces the filter as the one of ch. 6 (the same recursion, only a
    changed from 80 to 60 "to increase smoothing"), which ch. 6 ran at the
    estimates, and because every DF result of the reproduction table and of
    notebooks 07–08 was read against that setting. ``filter_placement=
    "every_cycle"`` is the other reading; notebook 07 shows what it changes.

    Attributes
    ----------
    sample_rate : float
        Control rate [Hz].
    velocity_every : int
        N, control cycles per velocity estimate.
    filter_a : float or None
        Filter constant a [1/s] of the corrected low-pass (ERRATA E4), None for none.
    filter_placement : {"estimate", "every_cycle"}
        Where the filter runs: at each new estimate (step N δt) or at every control
        cycle (step δt, on the held raw estimate).

    Examples
    --------
    >>> APPARATUS["COAL"].sensing(phase=0.5).velocity_every
    10
    >>> APPARATUS["DF"].sensing(rate=10000.0).velocity_every  # still every 5 ms
    50
    """

    sample_rate: float
    velocity_every: int
    filter_a: float | None
    filter_placement: str = "estimate"

    def sensing(self, phase: float = 0.0, rate: float | None = None) -> Sensing:
        """The quantised apparatus with this estimator at encoder ``phase`` in [0, 1).

        If the control ``rate`` [Hz] differs from :attr:`sample_rate`, N is scaled
        (rounded, at least 1) so that the velocity is still estimated every
        N δt seconds of the thesis; an estimator of N = 1 stays at 1.
        """
        every = self.velocity_every
        if rate is not None:
            rate = validate_number("Apparatus.sensing", "rate", rate, low=0, low_open=True,
                                   allowed="control rate must be > 0 Hz")
            if every > 1:
                every = max(1, int(round(every * rate / self.sample_rate)))
        return Sensing.quantised(every, self.filter_a, encoder_phase=phase,
                                 filter_placement=self.filter_placement)


#: The thesis's apparatus per controller kind: the one statement of each controller's rate,
#: velocity estimate and filter (§6.3, §6.4.3, §7.4.3). The controllers beyond the thesis
#: run on the apparatus of the controller they are compared with (PID-like ones as PD).
APPARATUS: dict[str, Apparatus] = {"PD": Apparatus(250.0, 1, None),
                                   "COAL": Apparatus(3000.0, 10, 80.0),
                                   "DF": Apparatus(5000.0, 25, 60.0)}


def _silently(build):
    """``build`` with the SPR warning muted (see the Notes of :func:`controller`)."""
    def quiet(**settings):
        with warnings.catch_warnings():
            # The thesis explores non-SPR gains on purpose, and so do the gain maps:
            # not a user error here (construct COAL directly to get the warning).
            warnings.simplefilter("ignore", SPRWarning)
            return build(**settings)
    return quiet


@dataclass(frozen=True)
class ControllerKind:
    """One entry of :data:`CONTROLLER_KINDS`: a controller class and how to build it by name.

    Attributes
    ----------
    name : str
        How the thesis (or the benchmark) names it.
    cls : type
        The controller class.
    gains : tuple of str
        Settings that build it directly through ``cls(**settings)``; all of them
        are needed together. Empty: only through ``cls.from_poles``.
    pole_options : tuple of str
        Settings of ``cls.from_poles`` besides the pole.
    common : tuple of str
        Settings accepted either way (model, cart, options).
    defaults : dict
        Settings used when not given.
    aliases : tuple of str
        Other spellings (lower case).
    """

    name: str
    cls: type[Any]
    gains: tuple
    pole_options: tuple = ()
    common: tuple = ()
    defaults: dict = field(default_factory=dict)
    aliases: tuple = ()

    @property
    def options(self) -> tuple[str, ...]:
        """Every setting this kind accepts."""
        poles = ("pole", "b", "pole_radius") if hasattr(self.cls, "from_poles") else ()
        return tuple(dict.fromkeys(self.gains + poles + self.pole_options + self.common))


#: The controllers by canonical key (see the module docstring for the table).
CONTROLLER_KINDS: dict[str, ControllerKind] = {
    "PD": ControllerKind("PD", PD, ("k1", "k2"), ("m", "beta"), ("cart",),
                         dict(pole=-4 + 4j), ("pd",)),
    "COAL": ControllerKind("C-O-A-L", COAL, ("k1", "k2", "k"), (),
                           ("friction", "cart", "cutoff", "integrator"),
                           dict(k1=350.0, k2=450.0, k=1e-3), ("c-o-a-l", "coal")),
    "DF": ControllerKind("new controller", DynamicFeedback, ("alpha", "beta"), ("m",),
                         ("gamma", "h", "l", "friction", "cart", "cutoff", "integrator",
                          "observer_sign"),
                         dict(pole=-4 + 4j, gamma=1e9, h=20.0, l=0.1),
                         ("new", "new controller", "dynamic feedback", "dynamic_feedback",
                          "dynamicfeedback", "df")),
    "PID": ControllerKind("PID", PID, ("kp", "ki", "kd"), ("ki", "m", "beta"), ("cart",),
                          dict(pole=-4 + 4j, ki=400.0), ("pid",)),
    "AWPID": ControllerKind("PID (anti-windup)", AntiWindupPID, ("kp", "ki", "kd"),
                            ("integral_ratio", "m", "beta"), ("cart",), dict(pole=-4 + 4j),
                            ("awpid", "anti-windup pid", "antiwinduppid")),
    "FFPD": ControllerKind("PD + friction feed-forward", FeedforwardPD, ("k1", "k2"),
                           ("m", "beta"), ("shape", "drive", "dead_band", "friction", "cart"),
                           dict(pole=-4 + 4j), ("ffpd", "pd+ff", "feedforward pd",
                                                "feedforwardpd")),
    "ADRC": ControllerKind("ADRC (extended-state observer)", ADRC, ("k1", "k2", "omega_o"),
                           ("observer_ratio", "m"), ("cart",), dict(pole=-4 + 4j),
                           ("adrc", "eso")),
    "ADAPT": ControllerKind("adaptive compensation", AdaptiveLuGre, ("k1", "k2", "lam"),
                            ("lam", "m"), ("gamma", "dead_zone", "theta0", "theta_min",
                                           "theta_max", "k", "friction", "cart", "cutoff",
                                           "integrator"),
                            dict(pole=-10 + 10j),
                            ("adapt", "adaptive", "adaptive lugre", "adaptivelugre")),
    "LQI": ControllerKind("LQR/LQI + LuGre observer", LQI, ("k1", "k2", "ki"),
                          ("integral", "m"), ("k", "friction", "cart", "cutoff", "integrator"),
                          dict(pole=-10 + 10j), ("lqi", "lqr", "optimal")),
}

#: How the thesis (or the benchmark) names each kind.
NAMES: dict[str, str] = {key: kind.name for key, kind in CONTROLLER_KINDS.items()}
#: Other spellings of each kind, lower case (names are matched case-insensitively).
ALIASES: dict[str, str] = {alias: key for key, kind in CONTROLLER_KINDS.items()
                           for alias in (*kind.aliases, " ".join(kind.name.lower().split()))}
#: Default settings of each kind (the first figures of ch. 6 and 7, and §6.5's C-O-A-L).
CONTROLLER_DEFAULTS: dict[str, dict[str, Any]] = {key: dict(kind.defaults)
                                                  for key, kind in CONTROLLER_KINDS.items()}
_TEXT_OPTIONS = ("integrator", "observer_sign", "shape", "drive")


def controller_kind(name: object) -> str:
    """The canonical key of a controller name or alias (a key of :data:`CONTROLLER_KINDS`).

    Accepts the keys of :data:`CONTROLLER_KINDS` and the spellings of :data:`ALIASES`
    (the thesis's "C-O-A-L", "new controller", …), in any letter case.

    Raises
    ------
    ValueError
        For any other name; the message lists the allowed ones.

    Examples
    --------
    >>> controller_kind("C-O-A-L"), controller_kind("new"), controller_kind("pd")
    ('COAL', 'DF', 'PD')
    """
    if isinstance(name, str):
        key = " ".join(name.split())
        if key in CONTROLLER_KINDS:
            return key
        if key.lower() in ALIASES:
            return ALIASES[key.lower()]
    allowed = ", ".join(f"{k!r}" for k in CONTROLLER_KINDS)
    aliases = ", ".join(f"{a!r}" for a in ALIASES if a.upper() not in CONTROLLER_KINDS)
    raise ValueError(f"controller {name!r}: expected one of {allowed} (or, in any case, "
                     f"{aliases})")


def _parse_spec(spec):
    """``"PD pole=-4+4j"`` → ("PD", {"pole": (-4+4j)}); numbers as float, poles complex.

    The name is every word before the first ``name=value`` ("new controller h=5").
    """
    words = spec.split()
    first = next((i for i, w in enumerate(words) if "=" in w), len(words))
    name, pairs = " ".join(words[:first]), words[first:]
    known = ALIASES | {k.lower(): k for k in CONTROLLER_KINDS}
    if first > 1 and " ".join(name.lower().split()) not in known:
        pairs = words[1:]   # "PD -4+4j": a kind and a malformed setting, not a long name
        name = words[0]
    options = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep:
            raise ValueError(f"controller spec {spec!r}: {pair!r} is not name=value")
        try:
            options[key] = text if key in _TEXT_OPTIONS else (
                complex(text) if key == "pole" else float(text))
        except ValueError:
            raise ValueError(f"controller spec {spec!r}: {key} = {text!r} is not a "
                             "number") from None
    return name, options


def _pole_from(options, key):
    """The pole −b1 + b2 i from exactly one of ``pole``, ``b``, ``pole_radius``."""
    given = [n for n in ("pole", "b", "pole_radius") if n in options]
    if len(given) > 1:
        raise ValueError(f"controller {NAMES[key]}: give one of pole, b, pole_radius "
                         f"(got {', '.join(given)})")
    if "b" in options:
        b = validate_number(NAMES[key], "b", options.pop("b"), low=0, low_open=True,
                            allowed="b must be > 0 1/s (poles −b ± b i)")
        return complex(-b, b)
    if "pole_radius" in options:
        r = validate_number(NAMES[key], "pole_radius", options.pop("pole_radius"), low=0,
                            low_open=True, allowed="pole radius must be > 0 1/s")
        b = r / math.sqrt(2.0)
        return complex(-b, b)
    return options.pop("pole")


def controller(kind: str, **overrides: Any) -> Any:
    """A fresh controller of ``kind`` with its defaults and any ``overrides``.

    Parameters
    ----------
    kind : str
        A key of :data:`CONTROLLER_KINDS` ("PD", "COAL", "DF", "PID", "AWPID", "FFPD",
        "ADRC", "ADAPT", "LQI"), an alias (:func:`controller_kind`), or a spec with settings
        as in the experiment table, e.g. ``"PD pole=-13+13j"``,
        ``"COAL k1=350 k2=450 k=0.001"``, ``"LQI pole=-10+10j integral=1e6"``.
    **overrides
        Settings of the kind (they win over the spec's): either its gains (all
        of ``CONTROLLER_KINDS[key].gains`` together, e.g. PD's ``k1``, ``k2``), or a pole
        (``pole``, ``b`` or ``pole_radius``) and the options of its
        ``from_poles``; plus the settings accepted either way
        (``CONTROLLER_KINDS[key].common``: ``friction``, ``cart``, ``integrator``, …).
        Defaults: :data:`CONTROLLER_DEFAULTS`.

    Returns
    -------
    controller
        An instance of ``CONTROLLER_KINDS[key].cls``.

    Raises
    ------
    ValueError
        For an unknown kind or setting (the message lists the allowed ones), a
        mix of gains and pole, and invalid values (the controller's own checks).

    Notes
    -----
    C-O-A-L gains that violate the SPR condition of §6.4.1 (k2 > σ0 m/σ1) are
    built without an :class:`~frictionlib.design.SPRWarning`: the thesis runs
    such gains on purpose (k1 = 100, figs. 6.21–6.22, and k2 below 404 in its
    design discussion), the gain maps cross that line, and the studies that use
    them print :func:`frictionlib.design.spr_test` themselves. Construct
    :class:`~frictionlib.controllers.COAL` directly to get the warning.

    Examples
    --------
    >>> controller("PD pole=-13+13j")
    PD(k1=676.0, k2=47.4)
    >>> controller("C-O-A-L", k1=100.0).k1
    100.0
    >>> controller("new", pole=-10 + 10j).alpha
    -400.0
    >>> controller("dynamic_feedback", b=10.0).beta
    -40.0
    >>> controller("PID", kp=3.0, ki=4.0, kd=6.0)
    PID(kp=3.0, ki=4.0, kd=6.0)
    >>> round(controller("LQI pole=-10+10j integral=1e6").ki, 6)
    1000.0
    """
    if not isinstance(kind, str):
        raise ValueError(f"controller {kind!r}: expected a name such as "
                         f"{', '.join(repr(k) for k in CONTROLLER_KINDS)}")
    name, options = _parse_spec(kind)
    key = controller_kind(name)
    entry = CONTROLLER_KINDS[key]
    options.update(overrides)
    unknown = sorted(set(options) - set(entry.options))
    if unknown:
        raise ValueError(f"controller {entry.name} ({key!r}): unknown setting(s) "
                         f"{', '.join(unknown)}; allowed: {', '.join(entry.options)}")
    has_poles = hasattr(entry.cls, "from_poles")
    # A gain that from_poles also takes (PID's ki) does not choose the constructor.
    by_gains = not has_poles or any(g in options for g in entry.gains
                                    if g not in entry.pole_options)
    if by_gains:
        usable = entry.gains + entry.common if not has_poles else entry.common
        defaults = {k: v for k, v in entry.defaults.items() if k in usable}
        settings = {**defaults, **options}
        missing = [g for g in entry.gains if g not in settings]
        pole_only = [n for n in settings if n not in entry.gains + entry.common]
        if missing or pole_only:
            raise ValueError(f"controller {entry.name}: give either a pole or all of "
                             f"{', '.join(entry.gains)} (missing {', '.join(missing) or '—'}"
                             f"; not with gains: {', '.join(pole_only) or '—'})")
        return _silently(entry.cls)(**settings)
    settings = {**{k: v for k, v in entry.defaults.items() if k not in ("pole",)
                   or not {"b", "pole_radius"} & set(options)}, **options}
    pole = _pole_from(settings, key)
    return _silently(entry.cls.from_poles)(pole=pole, **settings)


def sensing(setting: Sensing | str | None, phase: float = 0.0, rate: float | None = None,
            kind: str | None = None) -> Sensing:
    """The sensing of a run, from a name or a :class:`~frictionlib.params.Sensing`.

    Parameters
    ----------
    setting : str, Sensing or None
        A controller kind or alias with a thesis apparatus (PD, COAL, DF;
        :data:`APPARATUS`): the thesis's quantised apparatus of that controller;
        ``"quantised"``: the same for ``kind``; ``"ideal"`` or None: exact
        position and velocity, no DAC; a Sensing: returned unchanged.
    phase : float
        Encoder phase in [0, 1) of the quantised apparatus.
    rate : float, optional
        Control rate [Hz]; if it is not the thesis's rate for the controller, the
        velocity estimate keeps its interval N δt (:meth:`Apparatus.sensing`).
    kind : str, optional
        The controller of ``"quantised"``.

    Raises
    ------
    ValueError
        For an unknown name, or ``"quantised"`` without a ``kind``.

    Examples
    --------
    >>> s = sensing("C-O-A-L", phase=0.25)
    >>> (s.velocity_every, s.filter_a, s.encoder_phase)
    (10, 80.0, 0.25)
    >>> sensing("ideal").is_ideal
    True
    >>> sensing("quantised", kind="DF", rate=2500.0).velocity_every
    12
    """
    if setting is None or isinstance(setting, Sensing):
        return Sensing.ideal() if setting is None else setting
    if isinstance(setting, str) and setting.strip().lower() == "ideal":
        return Sensing.ideal()
    if isinstance(setting, str) and setting.strip().lower() == "quantised":
        if kind is None:
            raise ValueError("sensing('quantised'): say whose apparatus with kind= "
                             f"(one of {', '.join(APPARATUS)})")
        setting = kind
    try:
        key = controller_kind(setting)
        apparatus = APPARATUS[key]
    except (ValueError, KeyError):
        raise ValueError(f"sensing {setting!r}: expected 'ideal', 'quantised' (with kind=), "
                         f"a controller with a thesis apparatus ({', '.join(APPARATUS)} or "
                         "an alias) or a Sensing") from None
    return apparatus.sensing(phase, rate)


#: Named references: alias → the experiment table's spelling.
REFERENCE_ALIASES: dict[str, str] = {"sine": "sine 0.1 1", "path": "composite"}


def reference(name: Reference | str) -> Reference:
    """A reference trajectory from its name in the experiment table, or an alias.

    Parameters
    ----------
    name : str or reference object
        ``"step A"`` (a step of A [m]), ``"sine A ω"`` (A sin ωt [m], ω in rad/s),
        ``"composite"`` (the path of §7.5.2, :func:`~frictionlib.references.
        thesis_composite_path`); aliases ``"<x> cm"`` and ``"<x> mm"`` (steps),
        ``"sine"`` (the thesis's 0.1 sin t) and ``"path"`` (composite); any case.
        An object with ``evaluate`` (a reference) is returned unchanged.

    Raises
    ------
    ValueError
        For any other name; the message lists the allowed forms.

    Examples
    --------
    >>> reference("10 cm"), reference("step 0.01")
    (Step(amplitude=0.1, t0=0.0, initial=0.0), Step(amplitude=0.01, t0=0.0, initial=0.0))
    >>> reference("sine")
    Sine(amplitude=0.1, omega=1.0, phase=0.0, offset=0.0)
    """
    if hasattr(name, "evaluate"):
        return name
    allowed = ("expected 'step A' [m], 'sine A ω', 'composite', or '<x> cm', '<x> mm', "
               "'sine' (0.1 sin t), 'path'")
    if not isinstance(name, str):
        raise ValueError(f"reference {name!r}: {allowed}")
    text = " ".join(name.lower().split())
    text = REFERENCE_ALIASES.get(text, text)
    words = text.split()
    try:
        if len(words) == 2 and words[1] in ("cm", "mm"):
            return Step(float(words[0]) * (1e-2 if words[1] == "cm" else 1e-3))
        if words[:1] == ["step"] and len(words) == 2:
            return Step(float(words[1]))
        if words[:1] == ["sine"] and len(words) == 3:
            return Sine(float(words[1]), float(words[2]))
    except ValueError:
        raise ValueError(f"reference {name!r}: {allowed}") from None
    if words == ["composite"]:
        return thesis_composite_path()
    raise ValueError(f"reference {name!r}: {allowed}")


@dataclass(frozen=True)
class ControllerSetup:
    """One controller as the thesis runs it: a kind with a thesis apparatus, and its settings.

    The studies that run the thesis's three controllers side by side (notebook 04
    on a GMS plant, notebook 08's mismatch sweep) keep a table of these; the
    control rate, velocity estimate and filter are the thesis's for the kind
    (:data:`APPARATUS`: §6.3, §6.4.3, §7.4.3; the filter of ERRATA E4).

    Attributes
    ----------
    kind : str
        A key of :data:`APPARATUS` ("PD", "COAL", "DF").
    label : str
        Description with gains or poles, as a table prints it.
    settings : dict
        Settings for :func:`controller` (a pole, gains); empty: the kind's
        :data:`CONTROLLER_DEFAULTS`.
    name : str
        The name a study's tables use for it (e.g. the thesis's "C-O-A-L");
        empty: the kind.

    Raises
    ------
    ValueError
        If ``kind`` is not a key of :data:`APPARATUS` or ``settings`` is not a dict.

    Examples
    --------
    >>> new = ControllerSetup("DF", "new controller, poles −10±10i", dict(pole=-10 + 10j))
    >>> new.name, new.sample_rate, new.velocity_every, new.filter_a
    ('DF', 5000.0, 25, 60.0)
    >>> new.make().alpha          # poles −10 ± 10i, eq. (7.47) [N/m]
    -400.0
    >>> new.sensing(0.25).encoder_phase
    0.25
    """

    kind: str
    label: str
    settings: dict[str, Any] = field(default_factory=dict)
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in APPARATUS:
            raise ValueError(f"ControllerSetup: kind {self.kind!r} must be a controller with a "
                             f"thesis apparatus, one of {', '.join(APPARATUS)}")
        if not isinstance(self.settings, dict):
            raise ValueError(f"ControllerSetup {self.kind}: settings = {self.settings!r} must "
                             "be a dict of controller settings (e.g. dict(pole=-10+10j))")
        if not self.name:
            object.__setattr__(self, "name", self.kind)

    @property
    def apparatus(self) -> Apparatus:
        """The thesis's rate, velocity estimate and filter for this kind."""
        return APPARATUS[self.kind]

    @property
    def sample_rate(self) -> float:
        """Control rate [Hz]."""
        return self.apparatus.sample_rate

    @property
    def velocity_every(self) -> int:
        """Control cycles per velocity estimate."""
        return self.apparatus.velocity_every

    @property
    def filter_a(self) -> float | None:
        """Velocity filter constant [1/s] (ERRATA E4), None for none."""
        return self.apparatus.filter_a

    def make(self, friction: Any = None) -> Any:
        """A fresh controller whose friction model is ``friction`` (None: the simulation's)."""
        extra = {} if friction is None else {"friction": friction}
        return controller(self.kind, **self.settings, **extra)

    def sensing(self, phase: float = 0.0) -> Sensing:
        """The quantised apparatus of this controller at encoder ``phase`` (in [0, 1))."""
        return sensing(self.kind, phase)
