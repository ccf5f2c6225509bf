"""Is model-based friction compensation worth it? A fair benchmark on the simulated apparatus.

The thesis compares its new controller with a PD and C-O-A-L only. This module sets every
controller an engineer would try instead beside the thesis's three, on the same quantised
apparatus, tuned by one stated rule and — because "a well-tuned PID is as good" is the
argument to answer — also by a search over each one's gains. Everything runs through
:func:`frictionlib.simulate_batch` (the compiled engine when numba is installed) and returns
pandas DataFrames; :mod:`frictionlib.studies.compensators` (notebook 09) and
``python -m frictionlib benchmark`` print the same tables from :func:`run`.

The contenders (:data:`CONTENDERS`)
-----------------------------------
PD (eq. 6.2); PID with conditional-integration anti-windup; PD with Coulomb or Stribeck
(eq. 4.3) feed-forward driven by ẋ_d or by v̂ with a dead band; linear ADRC (an
extended-state observer); the thesis's C-O-A-L (§6.4) and new controller (eq. 7.49, ERRATA
E2, E3). C-O-A-L with the thesis's published gains (k1 = 350, k2 = 450) is an extra row,
"as published", beside the rule-tuned and best-tuned ones.

The tuning rule (:func:`rule_parameters`)
-----------------------------------------
Every controller's *linear part* places the same closed-loop poles ``−b1 ± b2 i`` (default
the thesis's −10 ± 10i: ω_n = 14.1 rad/s, ζ = 0.707):

- PD and the feed-forward PDs: eq. (6.2) on ``m s² + β s``, β = 4.6 N·s/m;
- PID: the same pair plus a real integral pole at −b1 (same decay rate; see
  :meth:`~frictionlib.controllers.AntiWindupPID.gains_from_poles`);
- ADRC: ``m s² + k2 s + k1`` (the observer removes β), observer bandwidth ω_o = 5 |pole|;
- C-O-A-L: ``m s² + k2 s + k1`` (F̂ cancels the friction), i.e. k1 = m|p|², k2 = 2 m b1 —
  below the SPR bound k2 > σ0 m/σ1 = 404 of Theorem 6.2, so its stability proof does not
  cover it (the published 350/450 row does); observer gain k = 0.001 (§6.4.2);
- new controller: α, β of eqs. (7.47)–(7.48), γ = 10⁹, h = 20, l = 0.1 (§7.4.2).

Each one's own knob (the dead band, the integral pole, ω_o, k, h) takes the value above.

The search (:func:`search`)
---------------------------
Best-tuned: the same grid size for every contender (equal effort): the pole scaled by a
bandwidth factor c (:attr:`BenchmarkConfig.bandwidth_factors`; gains ∝ c² and c) times
three values of its own knob (:data:`CONTENDERS`, ``knob_grid``), each point run on every
task at :attr:`BenchmarkConfig.search_phases` encoder phases. The search minimises

    J = mean over tasks of log10(E_t / E_t^PD) + λ · mean over tasks of log10(N_t / N_t^PD)

with E_t the task's primary error (:data:`TASKS`: the residual |e| of a regulation, the
RMS tracking error otherwise; floored at one encoder count, below which the apparatus
cannot tell errors apart), N_t the voltage noise (RMS Δu, floored at 1 mV), both medians
over the search phases, normalised by the rule-tuned PD's, and λ = :data:`NOISE_WEIGHT` =
0.5: halving the error is worth up to four times the voltage noise (0.5·log10 4 = log10 2),
so a search may buy accuracy with gain, but not at any price in chatter. A diverging grid
point scores +∞. Ties keep the rule point.

Tasks (:data:`TASKS`) and metrics (:func:`task_metrics`)
--------------------------------------------------------
Regulation 1 cm and 10 cm; 0.1 sin t (velocity reversals); a ramp at 1 mm/s (the
stick-slip region); the composite path of §7.5.2. Metrics per run: steady-state error (mean
|e| over the last second, % of the step, so a limit cycle counts as error), settling time
(±5 %), hunting (late reversals, :func:`frictionlib.metrics.hunting`), RMS and peak
tracking error over the evaluation windows, the error at velocity reversals (peak |e|
within 0.5 s after ẋ_d changes sign), stuck time (stick-slip), voltage noise and the
saturation fraction.

Robustness (:func:`robustness`)
-------------------------------
Plant friction ×0.8 and ×1.2 against the controllers' model, direction-dependent plant
friction (:class:`~frictionlib.params.DirectionalLuGre`, ±20 %), plant mass ±20 %, the
encoder phase spread (every table is median [min–max] over :attr:`BenchmarkConfig.phases`
phases), and control rates 1, 3 and 5 kHz (PD and PID also 250 Hz), the velocity estimated
over 5 ms at every rate (N = rate × 5 ms, at least 1) and filtered with a = 60 1/s (the
new controller's §7.4.3 setting).

Caching (:func:`run`)
---------------------
A result is cached in the process (a dict) and on disk under the user's cache directory
(``$FRICTIONLIB_CACHE_DIR``, else ``$XDG_CACHE_HOME/frictionlib``, else
``~/.cache/frictionlib``), one pickle per configuration, keyed by a SHA-256 of the
configuration, the library version and the source of every module a result depends on —
so any change of the library's code computes afresh. ``cache=False`` bypasses both.
Last, :data:`SHIPPED_RESULTS` (``frictionlib/data/results/``, read-only) is looked in for
the same file: the students' hand-out ships the instructor's results there
(:func:`frictionlib.course.handout`), used only while the configuration and the code match.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import metrics, text, thesis
from .controllers import (
    ADRC_OBSERVER_RATIO,
    FEEDFORWARD_DEAD_BAND,
)
from .design import check_pole
from .params import Cart, DirectionalLuGre, LuGre, Sensing, validate_number
from .references import Ramp
from .simulation import SimulationError, simulate_batch

__all__ = ["Task", "TASKS", "Contender", "CONTENDERS", "Case", "MISMATCHES", "RATES",
           "LOW_RATE", "BenchmarkConfig", "STANDARD", "QUICK", "NOISE_WEIGHT",
           "rule_parameters", "build", "sensing_for", "task_metrics", "evaluate", "search",
           "robustness", "BenchmarkResult", "run", "ranked_table", "search_table",
           "robustness_table", "format_value", "format_spread", "to_markdown", "cache_path",
           "configure_cli", "run_cli", "METRICS"]

#: Weight λ of the voltage noise against the error in the search objective (module doc).
NOISE_WEIGHT = 0.5
#: Floor of the position errors in the objective [m]: one encoder count (2π·0.026/3600).
_COUNT = Sensing().resolution
#: Floor of the voltage noise in the objective [V].
_NOISE_FLOOR = 1e-3
#: Window after a velocity reversal of ẋ_d in which the reversal error is taken [s].
REVERSAL_WINDOW = 0.5
#: |v| below which the cart counts as stuck while the reference moves faster [m/s].
STUCK_SPEED = 2.5e-4
#: The velocity estimate's window at every rate [s] and its filter [1/s] (§7.4.3).
VELOCITY_WINDOW = thesis.APPARATUS["DF"].velocity_every / thesis.APPARATUS["DF"].sample_rate
FILTER_A = thesis.APPARATUS["DF"].filter_a


# -- tasks --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """One control task of the benchmark.

    Attributes
    ----------
    key, label : str
        Short key and the name printed in tables.
    reference : object
        The reference (:mod:`frictionlib.references`).
    duration : float
        Run length [s].
    kind : {"regulation", "tracking"}
        Which metrics apply and which is primary (the residual |e| of a regulation, the
        RMS tracking error of a tracking task).
    windows : tuple of (float, float)
        Evaluation windows [s]: the final second of a regulation; for tracking the part
        after the start-up transient, without the 0.5 s after each jump of x_d (those are
        steps, the regulation tasks' business).
    """

    key: str
    label: str
    reference: object
    duration: float
    kind: str
    windows: tuple

    @property
    def primary(self):
        """Name of the metric the task's table is ranked by."""
        return "ss_error" if self.kind == "regulation" else "rms_error"


def _tasks():
    # The thesis's references by their names in the registry; the slow ramp is not the
    # thesis's (it is the stick-slip region of fig. 5.10 as a tracking task).
    path = thesis.reference("composite")
    end = path.segments[-1][0] + 2.0 * math.pi  # the sine segment runs one period
    return {t.key: t for t in (
        Task("step_1cm", "regulation 1 cm", thesis.reference("1 cm"), 2.5, "regulation",
             ((1.5, 2.5),)),
        Task("step_10cm", "regulation 10 cm", thesis.reference("10 cm"), 2.5, "regulation",
             ((1.5, 2.5),)),
        Task("sine", "tracking 0.1 sin t", thesis.reference("sine"), 2.0 * math.pi, "tracking",
             ((1.0, 2.0 * math.pi),)),
        Task("ramp", "slow ramp 1 mm/s", Ramp(0.001), 3.0, "tracking", ((1.0, 3.0),)),
        Task("composite", "composite path (§7.5.2)", path, end, "tracking",
             ((1.0, 4.0), (4.5, 8.0), (8.5, end))),
    )}


#: The tasks by key, in table order.
TASKS = _tasks()


# -- contenders ---------------------------------------------------------------------------------

def _scaled_pole(pole, c):
    b1, b2 = check_pole(pole)
    return complex(-b1 * c, b2 * c)


def _pole_with_damping(pole, zeta):
    """The pole of the same natural frequency with damping ratio ζ (0 < ζ ≤ 1)."""
    w = abs(complex(pole))
    return complex(-zeta * w, w * math.sqrt(max(0.0, 1.0 - zeta * zeta)))


@dataclass(frozen=True)
class Contender:
    """One controller of the benchmark and how it is tuned.

    Attributes
    ----------
    key, label : str
        Short key and the printed name.
    family : str
        "linear", "feed-forward", "observer" or "model-based" (the thesis's observers of
        the LuGre state).
    model : str
        What it needs to know beyond m and K: "none", "static levels" (F_C, F_S, v_s, σ2)
        or "LuGre" (all six parameters).
    knob, knob_unit : str
        Its own search knob and the knob's unit ("" for a plain number).
    knob_rule : float
        The knob's value by the tuning rule.
    knob_grid : tuple of float
        The knob's values in the search.
    make : callable
        ``make(pole, knob, model, cart)`` → a fresh controller.
    """

    key: str
    label: str
    family: str
    model: str
    knob: str
    knob_unit: str
    knob_rule: float
    knob_grid: tuple
    make: Callable = field(repr=False)


def _c(key, label, family, model, knob, unit, rule, grid, make):
    return Contender(key, label, family, model, knob, unit, float(rule),
                     tuple(float(g) for g in grid), make)


#: The contenders by key, in table order.
CONTENDERS = {c.key: c for c in (
    _c("pd", "PD (eq. 6.2)", "linear", "none", "damping ζ", "", math.sqrt(0.5),
       (0.5, math.sqrt(0.5), 1.0),
       lambda p, z, f, cart: thesis.controller("PD", pole=_pole_with_damping(p, z), cart=cart)),
    _c("pid", "PID + anti-windup", "linear", "none", "integral pole / b1", "", 1.0,
       (0.25, 1.0, 4.0),
       lambda p, r, f, cart: thesis.controller("AWPID", pole=p, integral_ratio=r, cart=cart)),
    _c("ff_coulomb_desired", "PD + Coulomb FF (ẋ_d)", "feed-forward", "static levels",
       "damping ζ", "", math.sqrt(0.5), (0.5, math.sqrt(0.5), 1.0),
       lambda p, z, f, cart: thesis.controller("FFPD", pole=_pole_with_damping(p, z),
                                               shape="coulomb", drive="desired", friction=f,
                                               cart=cart)),
    _c("ff_coulomb_estimated", "PD + Coulomb FF (v̂, dead band)", "feed-forward",
       "static levels", "dead band", "m/s", FEEDFORWARD_DEAD_BAND, (5e-4, 2e-3, 8e-3),
       lambda p, db, f, cart: thesis.controller("FFPD", pole=p, shape="coulomb",
                                                drive="estimated", dead_band=db, friction=f,
                                                cart=cart)),
    _c("ff_stribeck_desired", "PD + Stribeck FF (ẋ_d)", "feed-forward", "static levels",
       "damping ζ", "", math.sqrt(0.5), (0.5, math.sqrt(0.5), 1.0),
       lambda p, z, f, cart: thesis.controller("FFPD", pole=_pole_with_damping(p, z),
                                               shape="stribeck", drive="desired", friction=f,
                                               cart=cart)),
    _c("ff_stribeck_estimated", "PD + Stribeck FF (v̂, dead band)", "feed-forward",
       "static levels", "dead band", "m/s", FEEDFORWARD_DEAD_BAND, (5e-4, 2e-3, 8e-3),
       lambda p, db, f, cart: thesis.controller("FFPD", pole=p, shape="stribeck",
                                                drive="estimated", dead_band=db, friction=f,
                                                cart=cart)),
    _c("adrc", "ADRC (linear ESO)", "observer", "none", "ω_o/ω_c", "",
       ADRC_OBSERVER_RATIO, (2.5, ADRC_OBSERVER_RATIO, 10.0),
       lambda p, r, f, cart: thesis.controller("ADRC", pole=p, observer_ratio=r, cart=cart)),
    _c("coal", "C-O-A-L (§6.4)", "model-based", "LuGre", "observer gain k", "1/s", 1e-3,
       (1e-4, 1e-3, 1e-2),
       # the registry builds C-O-A-L without the SPR warning the rule's k2 would raise
       lambda p, k, f, cart: thesis.controller("COAL", **_coal_gains(p, cart), k=k,
                                               friction=f, cart=cart)),
    _c("df", "new controller (eq. 7.49)", "model-based", "LuGre", "h", "", 20.0,
       (5.0, 20.0, 80.0),
       lambda p, h, f, cart: thesis.controller("DF", pole=p, h=h, friction=f, cart=cart)),
)}

#: C-O-A-L as the thesis published it (the registry's defaults: k1 = 350 N/m, k2 = 450 N·s/m,
#: k = 0.001, §6.5).
PUBLISHED_COAL = dict(thesis.CONTROLLER_DEFAULTS["COAL"])


def _coal_gains(pole, cart):
    b1, b2 = check_pole(pole)
    m = (cart or Cart()).m
    return {"k1": m * (b1 * b1 + b2 * b2), "k2": 2.0 * m * b1}


def rule_parameters(key):
    """``{"bandwidth": 1.0, "knob": …}``: a contender's parameters by the tuning rule.

    Examples
    --------
    >>> rule_parameters("adrc")
    {'bandwidth': 1.0, 'knob': 5.0}
    """
    return {"bandwidth": 1.0, "knob": _contender(key).knob_rule}


def _contender(key):
    try:
        return CONTENDERS[key]
    except KeyError:
        raise ValueError(f"contender {key!r}: expected one of {', '.join(CONTENDERS)}"
                         ) from None


def build(key, pole, bandwidth=1.0, knob=None, model=None, cart=None):
    """A fresh controller of contender ``key`` (``"published_coal"`` too).

    Parameters
    ----------
    key : str
        A key of :data:`CONTENDERS`, or ``"published_coal"`` (C-O-A-L 350/450/0.001).
    pole : complex
        The rule's pole −b1 + b2 i [1/s].
    bandwidth : float
        Factor c > 0 on the pole (gains ∝ c², c).
    knob : float, optional
        The contender's own knob (default: the rule's).
    model : LuGre or DirectionalLuGre, optional
        The controller's friction model (default: the simulation's).
    cart : Cart, optional
        The controller's cart (m, K, u_max); default the simulation's.

    Examples
    --------
    >>> build("pid", -10 + 10j)
    AntiWindupPID(kp=800.0, ki=4000.0, kd=55.4)
    >>> build("coal", -10 + 10j, bandwidth=2.0).k1   # m (b1² + b2²) at −20 ± 20i
    1600.0
    """
    bandwidth = validate_number("build", "bandwidth", bandwidth, low=0, low_open=True,
                                allowed="the bandwidth factor must be > 0")
    if key == "published_coal":
        return thesis.controller("COAL", friction=model, cart=cart)
    c = _contender(key)
    knob = c.knob_rule if knob is None else knob
    return c.make(_scaled_pole(pole, bandwidth), knob, model, cart)


def sensing_for(rate, phase=0.0):
    """The benchmark's apparatus at ``rate`` [Hz]: velocity over 5 ms (N ≥ 1), a = 60 1/s.

    That is the new controller's estimator of §7.4.3 (every 25 cycles at 5 kHz) kept at the
    same 5 ms at every rate — :func:`frictionlib.thesis.sensing` ``("DF", phase, rate)``.

    Examples
    --------
    >>> [sensing_for(r).velocity_every for r in (250.0, 1000.0, 3000.0, 5000.0)]
    [1, 5, 15, 25]
    """
    return thesis.sensing("DF", phase=phase, rate=rate)


# -- robustness cases ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """A plant that differs from the controllers' model (which stays ``LuGre()``, 2 kg).

    Attributes
    ----------
    key, label : str
    plant_friction : LuGre or DirectionalLuGre
    plant_mass : float
        [kg]
    """

    key: str
    label: str
    plant_friction: object
    plant_mass: float = 2.0


def _directional():
    base = LuGre()
    up = LuGre(Fc=1.2 * base.Fc, Fs=1.2 * base.Fs, sigma2=1.2 * base.sigma2)
    down = LuGre(Fc=0.8 * base.Fc, Fs=0.8 * base.Fs, sigma2=0.8 * base.sigma2)
    return DirectionalLuGre(up, down)


#: The plant cases: nominal first. The directional plant has F_C, F_S, σ2 × 1.2 for v ≥ 0 and
#: × 0.8 for v < 0 (higher for positive motion, as the thesis's cart, §5.4 and §8.2).
MISMATCHES = {c.key: c for c in (
    Case("nominal", "nominal", LuGre()),
    Case("friction_0.8", "plant friction ×0.8", LuGre().scaled(0.8)),
    Case("friction_1.2", "plant friction ×1.2", LuGre().scaled(1.2)),
    Case("directional", "directional friction ±20 %", _directional()),
    Case("mass_0.8", "plant mass −20 %", LuGre(), 1.6),
    Case("mass_1.2", "plant mass +20 %", LuGre(), 2.4),
)}
#: Control rates of the rate sweep [Hz]; PD and PID also run at :data:`LOW_RATE`.
RATES = (1000.0, 3000.0, 5000.0)
LOW_RATE = 250.0
_LOW_RATE_KEYS = ("pd", "pid")


# -- configuration ------------------------------------------------------------------------------

@dataclass(frozen=True)
class BenchmarkConfig:
    """What one benchmark run does (every table says which configuration made it).

    Parameters
    ----------
    pole : complex
        The rule's closed-loop pole −b1 + b2 i [1/s].
    sample_rate : float
        Control rate of the main comparison [Hz] (velocity over 5 ms, a = 60 1/s).
    phases : int
        Encoder phases k/phases of the main tables (≥ 1; the issue asks for ≥ 16).
    search_phases : tuple of float
        Encoder phases of each search point.
    robust_phases : int
        Encoder phases k/robust_phases of the robustness sweep (2: phases 0 and 0.5, so
        that notebook 09 computes everything in about half a minute); must divide
        ``phases`` so that its nominal column reuses main-table runs.
    bandwidth_factors : tuple of float
        The search's factors c on the pole.
    tasks, contenders : tuple of str
        Keys of :data:`TASKS`, :data:`CONTENDERS`.
    search, robustness, published : bool
        Run the search (else "best-tuned" rows are absent), the robustness sweep, the
        published C-O-A-L row.
    mismatches : tuple of str
        Keys of :data:`MISMATCHES` in the robustness sweep.
    rates : tuple of float
        Rates of the sweep [Hz].
    """

    pole: complex = -10 + 10j
    sample_rate: float = 3000.0
    phases: int = 16
    search_phases: tuple = (0.0, 0.5)
    robust_phases: int = 2
    bandwidth_factors: tuple = (1.0, 2.0, 4.0)
    tasks: tuple = tuple(TASKS)
    contenders: tuple = tuple(CONTENDERS)
    search: bool = True
    robustness: bool = True
    published: bool = True
    mismatches: tuple = tuple(MISMATCHES)
    rates: tuple = RATES

    def __post_init__(self):
        check_pole(self.pole)
        object.__setattr__(self, "pole", complex(self.pole))
        validate_number("BenchmarkConfig", "sample_rate", self.sample_rate, low=0,
                        low_open=True, allowed="control rate must be > 0 Hz")
        for name in ("phases", "robust_phases"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"BenchmarkConfig.{name} = {value!r}: must be an integer >= 1")
        if self.phases % self.robust_phases:
            raise ValueError(f"BenchmarkConfig.robust_phases = {self.robust_phases} must "
                             f"divide phases = {self.phases} (the sweep reuses those runs)")
        for phase in self.search_phases:
            validate_number("BenchmarkConfig", "search_phases", phase, low=0, high=1,
                            high_open=True, allowed="encoder phases lie in [0, 1)")
        for factor in self.bandwidth_factors:
            validate_number("BenchmarkConfig", "bandwidth_factors", factor, low=0,
                            low_open=True, allowed="bandwidth factors must be > 0")
        if 1.0 not in self.bandwidth_factors:
            raise ValueError("BenchmarkConfig.bandwidth_factors must contain 1.0 (the rule)")
        for name, known in (("tasks", TASKS), ("contenders", CONTENDERS),
                            ("mismatches", MISMATCHES)):
            values = tuple(getattr(self, name))
            unknown = [v for v in values if v not in known]
            if unknown or not values:
                raise ValueError(f"BenchmarkConfig.{name} = {values!r}: expected keys of "
                                 f"{', '.join(known)}")
            object.__setattr__(self, name, values)
        if "pd" not in self.contenders:
            raise ValueError("BenchmarkConfig.contenders must include 'pd' (the baseline the "
                             "search objective normalises by)")
        for rate in self.rates:
            validate_number("BenchmarkConfig", "rates", rate, low=0, low_open=True,
                            allowed="rates must be > 0 Hz")
        for name in ("search_phases", "bandwidth_factors", "rates"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))

    @property
    def phase_list(self):
        """The main tables' encoder phases."""
        return tuple(k / self.phases for k in range(self.phases))

    @property
    def robust_phase_list(self):
        """The robustness sweep's encoder phases (a subset of :attr:`phase_list`)."""
        return tuple(k / self.robust_phases for k in range(self.robust_phases))

    def describe(self):
        """One paragraph saying what this configuration runs."""
        b1, b2 = check_pole(self.pole)
        every = sensing_for(self.sample_rate).velocity_every
        parts = [f"poles −{b1:g} ± {b2:g}i for every linear part; {self.sample_rate:g} Hz, "
                 f"velocity every {every} cycles ({VELOCITY_WINDOW * 1e3:g} ms) filtered with "
                 f"a = {FILTER_A:g} 1/s, 45.4 µm encoder, 8-bit DAC; {self.phases} encoder "
                 "phases"]
        if self.search:
            n = len(self.bandwidth_factors) * 3
            parts.append(f"search: {n} points per contender (bandwidth × "
                         f"{', '.join(f'{c:g}' for c in self.bandwidth_factors)} × 3 knob "
                         f"values) at phases {', '.join(f'{p:g}' for p in self.search_phases)}")
        if self.robustness:
            parts.append(f"robustness: {len(self.mismatches) - ('nominal' in self.mismatches)}"
                         f" plant cases and rates {', '.join(f'{r:g}' for r in self.rates)} Hz "
                         f"(PD, PID also {LOW_RATE:g} Hz) at {self.robust_phases} phases")
        return "; ".join(parts)


#: The configuration of notebook 09 and of ``python -m frictionlib benchmark``.
STANDARD = BenchmarkConfig()
#: ``--quick``: 4 phases, a 2-point bandwidth search at one phase, no robustness sweep.
QUICK = BenchmarkConfig(phases=4, search_phases=(0.5,), robust_phases=4,
                        bandwidth_factors=(1.0, 2.0), robustness=False)


# -- metrics ------------------------------------------------------------------------------------

#: Metrics of a run: name → (label, unit, tasks kind it applies to, what "never" means).
METRICS = {
    "ss_error": ("steady-state error", "% of step", "regulation", None),
    "settling_time": ("settling time (±5 %)", "s", "regulation",
                      "stays outside ±5 % of the step"),
    "late_reversals": ("hunting (late reversals)", "", "regulation", None),
    "rms_error": ("RMS error", "mm", "tracking", None),
    "peak_error": ("peak error", "mm", "tracking", None),
    "reversal_error": ("error at reversals", "mm", "tracking", None),
    "stuck_fraction": ("stuck time", "%", "tracking", None),
    "noise": ("voltage noise RMS Δu", "V", "both", None),
    "saturation": ("at the voltage limit", "%", "both", None),
}


def _window_mask(t, windows):
    mask = np.zeros(len(t), dtype=bool)
    for start, end in windows:
        mask |= (t >= start) & (t < end)
    return mask


def _reversal_times(t, v_d):
    s = np.sign(v_d)
    k = np.nonzero((s[1:] * s[:-1]) < 0)[0] + 1
    return t[k]


def task_metrics(result, task):
    """The benchmark's metrics of one run on ``task`` (SI units; NaN: does not apply).

    Regulation: ``ss_error`` (mean |e| over the final window, % of the step),
    ``ss_error_signed`` (mean e, %, metrics.steady_state_error), ``settling_time``
    (:func:`frictionlib.metrics.settling_time` at ±5 %, +inf if never), ``late_reversals``
    (:func:`frictionlib.metrics.hunting`). Tracking: ``rms_error``, ``peak_error`` [m]
    over the windows, ``reversal_error`` [m] (peak |e| within 0.5 s after each sign change
    of ẋ_d inside the windows, the worst one; NaN without reversals), ``stuck_fraction``
    (of the window time with |v| < 0.25 mm/s while |ẋ_d| > 0.25 mm/s). Both: ``noise``
    (RMS Δu [V] over the windows) and ``saturation`` (fraction of samples at the limit,
    :func:`frictionlib.metrics.saturation_fraction`).

    Examples
    --------
    >>> from frictionlib import simulate
    >>> r = simulate(build("pd", -10 + 10j), TASKS["step_1cm"].reference, 3.0, 1000.0,
    ...              sensing=Sensing.ideal())
    >>> m = task_metrics(r, TASKS["step_1cm"])
    >>> round(m["ss_error"], 1), m["settling_time"]   # stuck half-way: never within ±5 %
    (48.4, inf)
    """
    d = result.data
    t = d["t"].to_numpy()
    e = (d["x"] - d["x_d"]).to_numpy()
    u = d["u"].to_numpy()
    mask = _window_mask(t, task.windows)
    du = np.diff(u)[mask[1:] & mask[:-1]]
    out = dict.fromkeys(("ss_error", "ss_error_signed", "settling_time", "late_reversals",
                         "rms_error", "peak_error", "reversal_error", "stuck_fraction"),
                        math.nan)
    out["noise"] = float(np.sqrt(np.mean(du * du))) if len(du) else math.nan
    out["saturation"] = metrics.saturation_fraction(result)
    if task.kind == "regulation":
        step = metrics.step_size(result)
        out["ss_error"] = 100.0 * float(np.mean(np.abs(e[mask]))) / abs(step)
        window = task.windows[0][1] - task.windows[0][0]
        out["ss_error_signed"] = metrics.steady_state_error(result, window)["percent"]
        settle = metrics.settling_time(result, band=0.05)
        out["settling_time"] = math.inf if math.isnan(settle) else settle
        out["late_reversals"] = float(metrics.hunting(result)["late_reversals"])
        return out
    ew = e[mask]
    out["rms_error"] = float(np.sqrt(np.mean(ew * ew)))
    out["peak_error"] = float(np.max(np.abs(ew)))
    v_d = d["v_d"].to_numpy()
    reversals = [tr for tr in _reversal_times(t, v_d)
                 if any(a <= tr < b for a, b in task.windows)]
    if reversals:
        out["reversal_error"] = max(
            float(np.max(np.abs(e[(t >= tr) & (t <= tr + REVERSAL_WINDOW)])))
            for tr in reversals)
    v = d["v"].to_numpy()
    moving = mask & (np.abs(v_d) > STUCK_SPEED)
    out["stuck_fraction"] = (float(np.mean(np.abs(v[moving]) < STUCK_SPEED))
                             if moving.any() else math.nan)
    return out


# -- running sets of scenarios ------------------------------------------------------------------

#: Scenarios per simulate_batch call (bounds the records held at once: 64 × 20 s at 5 kHz
#: × 8 rows × 8 bytes ≈ 0.4 GB).
_BATCH = 48


@dataclass(frozen=True)
class _Entry:
    """One controller setting to run: which contender, which variant, which parameters."""

    contender: str
    variant: str
    bandwidth: float
    knob: float


def _run_entries(entries, config, tasks, phases, case_key="nominal", rate=None,
                 progress=None, counter=None):
    """Every entry × task × phase on one plant case and rate: a long DataFrame of metrics."""
    rate = config.sample_rate if rate is None else rate
    case = MISMATCHES[case_key]
    sim_cart = Cart(m=case.plant_mass)
    model_cart = Cart()
    model = LuGre()
    rows = []
    for task_key in tasks:
        task = TASKS[task_key]
        jobs = [(en, ph) for en in entries for ph in phases]
        for start in range(0, len(jobs), _BATCH):
            chunk = jobs[start:start + _BATCH]
            ctrls = [build(en.contender, config.pole, en.bandwidth, en.knob, model, model_cart)
                     for en, _ in chunk]
            sens = [sensing_for(rate, ph) for _, ph in chunk]
            results = simulate_batch(ctrls, task.reference, task.duration, rate, sensing=sens,
                                     friction=model, cart=sim_cart,
                                     plant_friction=case.plant_friction, errors="return")
            for (en, ph), res in zip(chunk, results):
                row = dict(contender=en.contender, variant=en.variant, bandwidth=en.bandwidth,
                           knob=en.knob, case=case_key, rate=float(rate), task=task_key,
                           phase=float(ph))
                if isinstance(res, SimulationError):
                    row.update(dict.fromkeys(_METRIC_COLUMNS, math.nan))
                    row["status"] = f"diverged at t = {res.t:.3g} s"
                else:
                    row.update(task_metrics(res, task))
                    row["status"] = "ok"
                rows.append(row)
            if counter is not None:
                counter[0] += len(chunk)
                if progress is not None:
                    progress(counter[0], counter[1], f"{task.label}, {MISMATCHES[case_key].label}"
                             f", {rate:g} Hz")
    return pd.DataFrame(rows, columns=_RUN_COLUMNS)


_METRIC_COLUMNS = ("ss_error", "ss_error_signed", "settling_time", "late_reversals",
                   "rms_error", "peak_error", "reversal_error", "stuck_fraction", "noise",
                   "saturation")
_RUN_COLUMNS = ("contender", "variant", "bandwidth", "knob", "case", "rate", "task", "phase",
                *_METRIC_COLUMNS, "status")


def _primary_values(frame, task_key):
    """Primary error [m] (floored at one count) of a task's runs, as numbers."""
    task = TASKS[task_key]
    if task.kind == "regulation":
        values = frame["ss_error"] / 100.0 * abs(float(task.reference.amplitude))
    else:
        values = frame["rms_error"]
    return np.maximum(values.to_numpy(dtype=float), _COUNT)


def _objective(runs, baseline, tasks):
    """J of the module docstring for each (contender, bandwidth, knob) group of ``runs``."""
    ref = {}
    for task_key in tasks:
        b = baseline[baseline.task == task_key]
        ref[task_key] = (float(np.median(_primary_values(b, task_key))),
                         float(np.median(np.maximum(b["noise"], _NOISE_FLOOR))))
    rows = []
    for (key, bw, knob), g in runs.groupby(["contender", "bandwidth", "knob"], sort=False):
        errs, noises, diverged = [], [], (g.status != "ok").any()
        per_task = {}
        for task_key in tasks:
            gt = g[g.task == task_key]
            e = float(np.median(_primary_values(gt, task_key)))
            n = float(np.median(np.maximum(gt["noise"].to_numpy(dtype=float), _NOISE_FLOOR)))
            errs.append(math.log10(e / ref[task_key][0]))
            noises.append(math.log10(n / ref[task_key][1]))
            per_task[task_key] = e
        J = math.inf if diverged else float(np.mean(errs) + NOISE_WEIGHT * np.mean(noises))
        rows.append(dict(contender=key, bandwidth=bw, knob=knob, J=J,
                         error_term=float(np.mean(errs)) if not diverged else math.inf,
                         noise_term=float(np.mean(noises)) if not diverged else math.inf,
                         diverged=bool(diverged), **{f"E_{k}": v for k, v in per_task.items()}))
    return pd.DataFrame(rows)


def search(config=STANDARD, progress=None, counter=None):
    """The best-tuned parameters of every contender by the search of the module docstring.

    Returns
    -------
    pandas.DataFrame
        One row per grid point: contender, bandwidth, knob, J, error_term, noise_term,
        diverged, E_<task> (median primary error [m]), rule (bool), best (bool), edge
        (bool: the best point lies on the grid's edge, so a wider grid might do better).
    """
    entries = []
    for key in config.contenders:
        c = CONTENDERS[key]
        for bw in config.bandwidth_factors:
            for knob in c.knob_grid:
                entries.append(_Entry(key, "grid", bw, knob))
    if counter is None:
        counter = [0, len(entries) * len(config.search_phases) * len(config.tasks)]
    runs = _run_entries(entries, config, config.tasks, config.search_phases,
                        progress=progress, counter=counter)
    base = runs[(runs.contender == "pd") & (runs.bandwidth == 1.0)
                & (runs.knob == CONTENDERS["pd"].knob_rule)]
    table = _objective(runs, base, config.tasks)
    table["rule"] = [(bw == 1.0 and kn == CONTENDERS[k].knob_rule)
                     for k, bw, kn in zip(table.contender, table.bandwidth, table.knob)]
    best = []
    edge = []
    for key, g in table.groupby("contender", sort=False):
        # lowest J; the rule point wins ties (stable sort keeps grid order after it)
        order = g.assign(_r=~g.rule).sort_values(["J", "_r"], kind="stable")
        i = order.index[0]
        best.append(i)
        c = CONTENDERS[key]
        edge.append((i, table.loc[i, "bandwidth"] in (min(config.bandwidth_factors),
                                                      max(config.bandwidth_factors))
                     or table.loc[i, "knob"] in (min(c.knob_grid), max(c.knob_grid))))
    table["best"] = table.index.isin(best)
    table["edge"] = False
    for i, on_edge in edge:
        table.loc[i, "edge"] = bool(on_edge)
    return table


def _best_entries(search_frame):
    return [_Entry(r.contender, "best-tuned", float(r.bandwidth), float(r.knob))
            for r in search_frame[search_frame.best].itertuples()]


def _rule_entries(config):
    return [_Entry(k, "rule-tuned", 1.0, CONTENDERS[k].knob_rule) for k in config.contenders]


def evaluate(config=STANDARD, best=None, progress=None, counter=None):
    """Main-table runs: rule-tuned (and best-tuned, and published C-O-A-L) × tasks × phases.

    ``best`` is :func:`search`'s table (or None: rule-tuned only). Returns the long
    DataFrame of :func:`task_metrics` per run (columns contender, variant, bandwidth, knob,
    case, rate, task, phase, the metrics, status).
    """
    entries = _rule_entries(config)
    if best is not None:
        entries += _best_entries(best)
    if config.published:
        entries.append(_Entry("published_coal", "as published", 1.0, PUBLISHED_COAL["k"]))
    return _run_entries(entries, config, config.tasks, config.phase_list, progress=progress,
                        counter=counter)


def robustness(config=STANDARD, best=None, progress=None, counter=None):
    """Runs of the best-tuned contenders (rule-tuned without a search) on every case and rate.

    The fair comparison is between well-tuned controllers, so that is what the sweep
    stresses. The nominal case at :attr:`BenchmarkConfig.sample_rate` is not run here: the
    tables take it from :func:`evaluate`'s runs at the same phases. Returns the same long
    DataFrame.
    """
    entries = _best_entries(best) if best is not None else _rule_entries(config)
    frames = []
    phases = config.robust_phase_list
    for case_key in config.mismatches:
        if case_key == "nominal":
            continue
        frames.append(_run_entries(entries, config, config.tasks, phases, case_key,
                                   progress=progress, counter=counter))
    for rate in config.rates:
        if rate == config.sample_rate:
            continue
        frames.append(_run_entries(entries, config, config.tasks, phases, "nominal", rate,
                                   progress=progress, counter=counter))
    low = [en for en in entries if en.contender in _LOW_RATE_KEYS]
    if low and LOW_RATE not in config.rates:
        frames.append(_run_entries(low, config, config.tasks, phases, "nominal", LOW_RATE,
                                   progress=progress, counter=counter))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=_RUN_COLUMNS)


# -- the whole benchmark, cached ----------------------------------------------------------------

@dataclass
class BenchmarkResult:
    """Everything one benchmark run produced.

    Attributes
    ----------
    config : BenchmarkConfig
    runs : pandas.DataFrame
        Main-table runs (:func:`evaluate`).
    search : pandas.DataFrame or None
        The search grid (:func:`search`).
    robustness : pandas.DataFrame or None
        Robustness runs (:func:`robustness`).
    elapsed : float
        Wall time of the computation [s] (of the original run if loaded from a cache).
    source : str
        "computed", "memory cache" or "disk cache: <path>".
    interrupted : bool
        True if a KeyboardInterrupt stopped it (partial; never cached).
    """

    config: BenchmarkConfig
    runs: pd.DataFrame
    search: pd.DataFrame | None = None
    robustness: pd.DataFrame | None = None
    elapsed: float = 0.0
    source: str = "computed"
    interrupted: bool = False

    def best(self, key):
        """{"bandwidth", "knob"} of a contender's best-tuned point (the rule's without a search)."""
        if self.search is None:
            return rule_parameters(key)
        row = self.search[self.search.best & (self.search.contender == key)].iloc[0]
        return {"bandwidth": float(row.bandwidth), "knob": float(row.knob)}

    def variants(self):
        """The variants present in :attr:`runs`, in table order."""
        order = ("rule-tuned", "best-tuned", "as published")
        return [v for v in order if v in set(self.runs.variant)]


_MEMORY = {}
#: Results shipped inside the package (the hand-out's wheel): read after the user's cache, with
#: the same file names and the same check of the configuration (module docstring, "Caching").
SHIPPED_RESULTS = Path(__file__).resolve().parent / "data" / "results"
#: Modules whose source decides a result (their text is part of the cache key).
_KEY_MODULES = ("benchmark", "controllers", "design", "engine", "friction", "metrics",
                "params", "plant", "references", "registry", "sensing", "simulate", "thesis")


def _cache_key(config):
    from . import __version__
    h = hashlib.sha256()
    h.update(repr(dataclasses.astuple(config)).encode())
    h.update(__version__.encode())
    here = Path(__file__).resolve().parent
    for name in _KEY_MODULES:
        path = here / f"{name}.py"
        h.update(path.read_bytes() if path.is_file() else name.encode())
    return h.hexdigest()[:20]


def cache_path(config=STANDARD):
    """The disk cache file of a configuration (it may not exist yet).

    ``$FRICTIONLIB_CACHE_DIR``, else ``$XDG_CACHE_HOME/frictionlib``, else
    ``~/.cache/frictionlib``; file ``benchmark-<key>.pkl``.
    """
    base = os.environ.get("FRICTIONLIB_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "frictionlib")
    return Path(base) / f"benchmark-{_cache_key(config)}.pkl"


def _load(path):
    try:
        with open(path, "rb") as fh:
            data = pickle.load(fh)
        return BenchmarkResult(**data)
    except (OSError, pickle.UnpicklingError, EOFError, TypeError, AttributeError):
        return None


def _save(path, result):
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        data = {f.name: getattr(result, f.name) for f in dataclasses.fields(result)}
        data["source"] = "computed"
        with open(tmp, "wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
        return True
    except OSError:
        return False


def _count(config):
    """Number of simulated runs of a configuration (for the progress bar)."""
    n_tasks = len(config.tasks)
    n_c = len(config.contenders)
    search_n = n_c * len(config.bandwidth_factors) * 3 * len(config.search_phases) * n_tasks \
        if config.search else 0
    variants = n_c * (2 if config.search else 1)
    main = (variants + int(config.published)) * config.phases * n_tasks
    robust = 0
    if config.robustness:
        cases = sum(1 for m in config.mismatches if m != "nominal")
        rates = sum(1 for r in config.rates if r != config.sample_rate)
        low = sum(1 for k in config.contenders if k in _LOW_RATE_KEYS) * (
            LOW_RATE not in config.rates)
        robust = (n_c * (cases + rates) + low) * config.robust_phases * n_tasks
    return search_n + main + robust


def run(config=STANDARD, progress=None, cache=True):
    """The whole benchmark: search, main tables, robustness — cached (module docstring).

    Parameters
    ----------
    config : BenchmarkConfig
    progress : callable, optional
        ``progress(done, total, what)`` after each batch of runs.
    cache : bool
        Use and fill the in-process and the disk cache.

    Returns
    -------
    BenchmarkResult
        On KeyboardInterrupt: the parts finished so far, ``interrupted=True`` (not cached).
    """
    if not isinstance(config, BenchmarkConfig):
        raise ValueError(f"run: config = {config!r} is not a BenchmarkConfig")
    path = None
    if cache:
        key = _cache_key(config)
        if key in _MEMORY:
            return dataclasses.replace(_MEMORY[key], source="memory cache")
        path = cache_path(config)
        for found, said in ((path, f"disk cache: {path}"),
                            (SHIPPED_RESULTS / path.name, "results shipped with the hand-out "
                             "(cache=False computes them afresh)")):
            loaded = _load(found) if found.is_file() else None
            if loaded is not None and loaded.config == config:
                _MEMORY[key] = loaded
                return dataclasses.replace(loaded, source=said)
    start = time.perf_counter()
    counter = [0, _count(config)]
    best = runs = robust = None
    try:
        if config.search:
            best = search(config, progress, counter)
        runs = evaluate(config, best, progress, counter)
        if config.robustness:
            robust = robustness(config, best, progress, counter)
    except KeyboardInterrupt:
        empty = pd.DataFrame(columns=_RUN_COLUMNS)
        return BenchmarkResult(config, runs if runs is not None else empty, best, robust,
                               time.perf_counter() - start, "computed (interrupted)", True)
    result = BenchmarkResult(config, runs, best, robust, time.perf_counter() - start)
    if cache:
        _MEMORY[_cache_key(config)] = result
        _save(path, result)
    return result


# -- formatting: sentences, not sentinels -------------------------------------------------------

#: A METRICS unit → (the unit printed, the factor from the stored value): "%" metrics are
#: stored as fractions, "% of step" ones already in percent.
_SHOWN = {"mm": ("mm", 1e3), "%": ("%", 100.0), "% of step": ("%", 1.0)}


def format_value(value, unit, never=None):
    """One metric value as text: SI value shown in ``unit``; NaN → "—"; +inf → "never
    reached (why)".

    The benchmark's name for :func:`frictionlib.text.fmt_quantity` with its units (the
    library's one rule for printing a quantity: 3 significant digits, a true minus sign).

    Parameters
    ----------
    value : float
        In SI units (m, s, V, fraction) or already in % for "% of step".
    unit : str
        "mm" (value in m), "%" (value a fraction), "% of step" (value in %), "s", "V", "".
    never : str, optional
        Why +inf means "never reached".

    Examples
    --------
    >>> format_value(0.00123, "mm"), format_value(float("inf"), "s", "stays outside ±5 %")
    ('1.23 mm', 'never reached (stays outside ±5 %)')
    >>> format_value(float("nan"), "V"), format_value(0.25, "%"), format_value(3.0, "")
    ('—', '25 %', '3')
    """
    shown, scale = _SHOWN.get(unit, (unit, 1.0))
    return text.fmt_quantity(value, shown, ".3g", scale=scale, missing=text.DASH, why=never)


def format_spread(values, unit, never=None, statuses=None):
    """``median [min–max]`` of a metric over encoder phases, as text.

    The library's spread sentence (:func:`frictionlib.text.spread_text`) in the metric's
    unit (:func:`format_value`): NaN entries (the metric does not apply) are left out, "—"
    if all are; the median and range are over the phases that reached a value, and the
    phases that never did (+inf) are counted, with ``never`` saying why. Diverged runs
    (``statuses`` not "ok") are left out and counted as diverged.

    Examples
    --------
    >>> format_spread([0.001, 0.002, 0.004], "mm")
    '2 [1–4] mm'
    >>> format_spread([0.3, 0.4, float("inf")], "s", "stays outside ±5 %")
    '0.35 [0.3–0.4] s; never reached in 1 of 3 phases (stays outside ±5 %)'
    >>> format_spread([0.3, float("nan")], "s", statuses=["ok", "diverged at t = 1.2 s"])
    '0.3 s; diverged in 1 of 2 phases'
    """
    shown, scale = _SHOWN.get(unit, (unit, 1.0))
    excluded = None if statuses is None else {"diverged": [s != "ok" for s in statuses]}
    return text.spread_text(values, ".3g", shown, scale=scale, why=never, missing=text.DASH,
                            excluded=excluded)


_LABELS = {**{k: c.label for k, c in CONTENDERS.items()},
           "published_coal": "C-O-A-L (§6.4)"}


def _columns_for(task):
    if task.kind == "regulation":
        return ("ss_error", "settling_time", "late_reversals", "noise", "saturation")
    cols = ["rms_error", "peak_error"]
    if task.key != "ramp":
        cols.append("reversal_error")
    cols.append("stuck_fraction")
    return (*cols, "noise", "saturation")


def _parameters_text(contender, bandwidth, knob):
    if contender == "published_coal":
        return "k1 = 350, k2 = 450, k = 0.001"
    c = CONTENDERS[contender]
    unit = f" {c.knob_unit}" if c.knob_unit else ""
    knob_text = f"{knob * 1e3:g} mm/s" if c.knob_unit == "m/s" else f"{knob:.3g}{unit}"
    return f"bandwidth ×{bandwidth:g}, {c.knob} {knob_text}"


def ranked_table(result, task_key, runs=None):
    """The ranked table of one task: median [min–max] over the encoder phases.

    Rows: every contender and variant, ranked by the median of the task's primary metric
    (:attr:`Task.primary`; ties by its worst phase). Columns: rank, controller, variant,
    parameters, then each applicable metric as text (:func:`format_spread`), then the
    numeric ``primary_median`` [SI] the rank came from.

    Parameters
    ----------
    result : BenchmarkResult
    task_key : str
    runs : pandas.DataFrame, optional
        Other runs of the same shape (e.g. one robustness case); default ``result.runs``.
    """
    task = TASKS[task_key]
    runs = result.runs if runs is None else runs
    frame = runs[runs.task == task_key]
    rows = []
    for (key, variant), g in frame.groupby(["contender", "variant"], sort=False):
        prim = g[task.primary].to_numpy(dtype=float)
        ok = (g.status == "ok").to_numpy()
        med = float(np.median(prim[ok])) if ok.any() else math.inf
        worst = float(np.max(prim[ok])) if ok.any() else math.inf
        row = {"controller": _LABELS[key], "variant": variant,
               "parameters": _parameters_text(key, float(g.bandwidth.iloc[0]),
                                              float(g.knob.iloc[0]))}
        for col in _columns_for(task):
            label, unit, _, never = METRICS[col]
            values = g[col].to_numpy(dtype=float)
            row[label] = format_spread(values, unit, never, list(g.status))
        row["_key"], row["_med"], row["_worst"] = key, med, worst
        rows.append(row)
    table = pd.DataFrame(rows).sort_values(["_med", "_worst"], kind="stable")
    table.insert(0, "rank", range(1, len(table) + 1))
    table = table.rename(columns={"_key": "key", "_med": "primary_median"})
    return table.drop(columns=["_worst"]).reset_index(drop=True)


def search_table(result):
    """The best-tuned point of every contender beside its rule point, as text.

    Columns: controller, rule J, best J, best parameters, on grid edge ("yes: a wider grid
    might do better" / "no").
    """
    if result.search is None:
        return pd.DataFrame(columns=["controller", "J rule", "J best", "best parameters",
                                     "on the grid's edge"])
    rows = []
    for key, g in result.search.groupby("contender", sort=False):
        rule = g[g.rule].iloc[0]
        best = g[g.best].iloc[0]
        rows.append({"controller": _LABELS[key],
                     "J rule": _fmt_j(rule.J), "J best": _fmt_j(best.J),
                     "best parameters": ("the rule's" if bool(best.rule) else
                                         _parameters_text(key, best.bandwidth, best.knob)),
                     "on the grid's edge": ("yes: a wider grid might do better"
                                            if bool(best.edge) else "no")})
    return pd.DataFrame(rows)


def _fmt_j(value):
    """A search objective J [-] as text: "+0.00", "−1.21", "diverged" for +∞, "—" for NaN."""
    return text.fmt_quantity(value, fmt="+.2f", never="diverged", missing=text.DASH)


def robustness_table(result, task_key, metric=None):
    """One task's metric (default its primary) per contender across plant cases and rates.

    The contenders are the sweep's (:func:`robustness`: best-tuned after a search). Cells:
    median [min–max] over the robustness phases (:attr:`BenchmarkConfig.
    robust_phase_list`); the nominal column at the main rate comes from the main runs at
    those phases. Rates where a contender was not run read "—".
    """
    if result.robustness is None:
        raise ValueError("robustness_table: this result has no robustness sweep "
                         "(BenchmarkConfig(robustness=True))")
    variant = "best-tuned" if result.search is not None else "rule-tuned"
    task = TASKS[task_key]
    metric = task.primary if metric is None else metric
    label, unit, _, never = METRICS[metric]
    cfg = result.config
    phases = set(cfg.robust_phase_list)
    main = result.runs[(result.runs.task == task_key) & result.runs.phase.isin(phases)]
    rob = result.robustness[result.robustness.task == task_key]
    columns = [("nominal", cfg.sample_rate, f"nominal, {cfg.sample_rate:g} Hz")]
    columns += [(k, cfg.sample_rate, MISMATCHES[k].label) for k in cfg.mismatches
                if k != "nominal"]
    rates = sorted({*cfg.rates, LOW_RATE} - {cfg.sample_rate})
    columns += [("nominal", r, f"{r:g} Hz") for r in rates]
    rows = []
    for key in [*cfg.contenders]:
        row = {"controller": _LABELS[key]}
        for case_key, rate, title in columns:
            src = main if (case_key == "nominal" and rate == cfg.sample_rate) else rob
            g = src[(src.contender == key) & (src.variant == variant) & (src.case == case_key)
                    & (src.rate == rate)]
            row[title] = "—" if g.empty else format_spread(g[metric].to_numpy(dtype=float),
                                                           unit, never, list(g.status))
        rows.append(row)
    return pd.DataFrame(rows)


def to_markdown(table):
    """A DataFrame as a Markdown table (no extra dependency)."""
    cols = [c for c in table.columns if c not in ("key", "primary_median")]
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for row in table[cols].itertuples(index=False):
        lines.append("| " + " | ".join(str(v).replace("|", "/") for v in row) + " |")
    return "\n".join(lines)


# -- command line -------------------------------------------------------------------------------

def configure_cli(parser):
    """Options of ``python -m frictionlib benchmark`` (see :mod:`frictionlib.cli`)."""
    parser.add_argument("--quick", action="store_true",
                        help="4 phases, 2-point search, no robustness sweep (under a minute)")
    parser.add_argument("--out", metavar="DIR", help="write every table and the raw runs "
                        "as CSV files into DIR")
    parser.add_argument("--no-cache", action="store_true",
                        help="compute afresh and do not store the result")


def tables(result):
    """Every printed table of a result, in order: [(title, DataFrame), …].

    The notebook (through :mod:`frictionlib.studies.compensators`) and the command line
    print exactly these.
    """
    out = [("search: best-tuned point of each contender (J: lower is better)",
            search_table(result))] if result.search is not None else []
    for key in result.config.tasks:
        out.append((f"{TASKS[key].label}: ranked by {METRICS[TASKS[key].primary][0]}",
                    ranked_table(result, key)))
    if result.robustness is not None:
        for key in result.config.tasks:
            task = TASKS[key]
            which = "best-tuned" if result.search is not None else "rule-tuned"
            out.append((f"robustness, {task.label}: {METRICS[task.primary][0]} ({which})",
                        robustness_table(result, key)))
    return out


def _slug(title):
    keep = "".join(ch if ch.isalnum() else "_" for ch in title.split(":")[0].lower())
    return "_".join(p for p in keep.split("_") if p)


def run_cli(args):
    """Run the benchmark, print the ranked tables as Markdown, optionally write CSV."""
    import sys

    config = QUICK if args.quick else STANDARD
    last = [0.0]

    def progress(done, total, what):
        now = time.perf_counter()
        if now - last[0] > 2.0 or done == total:
            last[0] = now
            print(f"[{done}/{total} runs] {what}", file=sys.stderr, flush=True)

    start = time.perf_counter()
    result = run(config, progress=progress, cache=not args.no_cache)
    print(f"Benchmark ({'quick' if args.quick else 'standard'}): {config.describe()}.\n")
    written = []
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    for title, table in tables(result):
        print(f"## {title}\n\n{to_markdown(table)}\n")
        if out_dir is not None:
            path = out_dir / f"{_slug(title)}.csv"
            table.to_csv(path, index=False)
            written.append(path)
    if out_dir is not None:
        for name, frame in (("runs", result.runs), ("search_grid", result.search),
                            ("robustness_runs", result.robustness)):
            if frame is not None:
                frame.to_csv(out_dir / f"{name}.csv", index=False)
                written.append(out_dir / f"{name}.csv")
        print(f"wrote {len(written)} CSV files to {out_dir}")
    print(f"({result.source}; computed in {result.elapsed:.1f} s; this command "
          f"{time.perf_counter() - start:.1f} s)")
    return 1 if result.interrupted else 0
