"""Experiments of notebook 07: the new dynamic-feedback controller of thesis ch. 7.

- the design made concrete: α, β (7.47–7.48), the Lyapunov matrix P of §7.4
  in closed form and by scipy, the integral gain k_i at rest (ERRATA E5)
  (:func:`design_summary`);
- the observer's sign, ERRATA E2 and E8: the Lyapunov derivative
  ``U̇ = 2 eᵀ P ė + γ z̃ dz̃/dt`` evaluated at random states for the corrected
  and for the printed sign (:func:`lyapunov_derivative_samples`);
- the Lyapunov function ``U = eᵀ P e + γ z̃²/2`` along a run
  (:func:`frictionlib.metrics.lyapunov_function`, :func:`frictionlib.metrics.largest_rise`);
- the thesis's runs at its settings (PD at 250 Hz, C-O-A-L at 3 kHz with the
  velocity every 10 cycles and a = 80, the new controller at 5 kHz with the
  velocity every 25 cycles and a = 60, eq. 7.49 with m ẍ_d, ERRATA E3)
  (:func:`run`, with the registry's controllers and sensing,
  :func:`frictionlib.thesis.controller`, :func:`frictionlib.thesis.sensing`),
  their metrics (:func:`metrics_table`) and comparison claims computed from
  them (:func:`compare`, :func:`no_hunting`, :func:`hunts`);
- what the printed observer sign does under quantised sensing
  (:func:`e2_regression`, :func:`first_count_distance`), and the printed
  feed-forward (:func:`e3_comparison`, with :class:`frictionlib.errata.PrintedFeedforward`);
- where the velocity filter runs, the two readings of §7.4.3
  (:func:`filter_placement_effect`).

Error convention e = x − x_d, e1 = e, e2 = ė; SI units throughout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import friction as fr
from .. import metrics, text
from .. import thesis as th
from ..controllers import DynamicFeedback
from ..design import dynamic_feedback_gains, integral_gain, lyapunov_P, lyapunov_P_scipy
from ..errata import PrintedFeedforward
from ..params import Cart, LuGre, Sensing, validate_number
from ..references import RefSample, Sine, Step
from ..simulation import simulate

if TYPE_CHECKING:
    from ..references import Reference
    from ..simulation import SimulationResult

__all__ = ["THESIS_RATES", "THESIS_GAMMA", "E2_PHASE", "TRACKING_START", "design_summary",
           "lyapunov_derivative_samples", "run",
           "metrics_table", "Claim", "compare", "no_hunting", "hunts", "e2_regression",
           "first_count_distance", "ideal_lyapunov_run", "e3_comparison", "thesis_values",
           "regulator_summary", "filter_placement_effect", "readable"]

#: Control rates of the thesis [Hz]: PD §6.3, C-O-A-L §6.4.3, new controller §7.4.3.
THESIS_RATES: dict[str, float] = {kind: a.sample_rate for kind, a in th.APPARATUS.items()}
#: γ = σ0·10⁴ (§7.4.2).
THESIS_GAMMA: float = 1e9
#: Encoder phase of the E2 regression scenario (tests/test_controllers.py).
E2_PHASE: float = 0.7
#: Start of the window of tracking metrics [s]: the first 2 s are the start-up transient.
TRACKING_START: float = 2.0
#: A relative claim ("faster", "smaller error") holds only with this margin, as in
#: :data:`frictionlib.thesis.RELATIVE_MARGIN`.
MARGIN = 0.10

#: Error sign reversals after arrival that count as hunting (one is a single overshoot).
HUNTING_REVERSALS = 2


def _cart(cart):
    return Cart() if cart is None else cart


def _friction(friction):
    return LuGre() if friction is None else friction


# -- design ---------------------------------------------------------------------------------

def design_summary(pole: complex = -4 + 4j, gamma: float = THESIS_GAMMA, h: float = 20.0,
                   l: float = 0.1, cart: Cart | None = None,
                   friction: LuGre | None = None) -> dict[str, Any]:
    """α, β, P and k_i of the new controller for one pole pair (§7.4).

    Parameters
    ----------
    pole : complex
        −b1 + b2 i [1/s], b1 > 0.
    gamma : float
        Observer weight γ > 0 (10⁹ in the thesis).
    h, l : float
        T = diag(h, l) > 0 (20 and 0.1).
    cart, friction : Cart, LuGre, optional
        Model mass and σ0 (defaults §5.4).

    Returns
    -------
    dict
        ``alpha`` [N/m], ``beta`` [N·s/m] (eqs. 7.47–7.48); ``P`` (closed form,
        §7.4), ``P_scipy`` (``scipy.linalg.solve_continuous_lyapunov``),
        ``max_difference`` between them, ``residual`` = max |P A + Aᵀ P + T|,
        ``P_eigenvalues`` (both > 0: P is positive definite); ``k_i`` =
        σ0² h/(γ α) [N/(m·s)] (ERRATA E5) and ``k_i_without_m`` (α with m
        dropped, the thesis's 6.25 ≈ 6.3 in magnitude).
    """
    cart, friction = _cart(cart), _friction(friction)
    m = cart.m
    alpha, beta = dynamic_feedback_gains(pole, m)
    P = lyapunov_P(alpha, beta, h, l, m)
    P_scipy = lyapunov_P_scipy(alpha, beta, h, l, m)
    A = np.array([[0.0, 1.0], [alpha / m, beta / m]])
    residual = float(np.max(np.abs(P @ A + A.T @ P + np.diag([h, l]))))
    alpha_no_m, _ = dynamic_feedback_gains(pole, 1.0)
    return dict(alpha=alpha, beta=beta, P=P, P_scipy=P_scipy,
                max_difference=float(np.max(np.abs(P - P_scipy))), residual=residual,
                P_eigenvalues=np.linalg.eigvalsh(P),
                k_i=integral_gain(alpha, gamma, h, friction),
                k_i_without_m=integral_gain(alpha_no_m, gamma, h, friction))


def lyapunov_derivative_samples(pole: complex = -4 + 4j, gamma: float = THESIS_GAMMA,
                                h: float = 20.0, l: float = 0.1, n: int = 2000, seed: int = 0,
                                e1_max: float = 0.01, e2_max: float = 0.05, v_max: float = 0.1,
                                cart: Cart | None = None,
                                friction: LuGre | None = None) -> pd.DataFrame:
    """U̇ at random states for the corrected and the printed observer sign (ERRATA E2, E8).

    The closed loop is evaluated from its parts, not from the proof: the
    plant ``m ẍ = K u − σ0 z − σ1 (v − p z) − σ2 v`` (7.25), the voltage
    returned by :class:`~frictionlib.controllers.DynamicFeedback` for the
    state (fresh controller, so ẑ = 0 and z̃ = z − ẑ = z), and ``dẑ/dt =
    v − p ẑ ∓ q(e)`` with the library's ``q`` (7.51). Then
    ``U̇ = 2 eᵀ P ė + γ z̃ (ż − dẑ/dt)``. With the corrected sign the cross
    terms cancel, ``U̇ = −eᵀ T e − γ p z̃²`` (E8); with the printed sign
    ``U̇ = −eᵀ T e − γ p z̃² + 4 z̃ A1ᵀ P e`` (E2), A1 = (0, (σ1 p − σ0)/m).

    Parameters
    ----------
    pole, gamma, h, l, cart, friction
        As for :func:`design_summary`.
    n : int
        Number of random states (≥ 1).
    seed : int
        Seed of ``numpy.random.default_rng``.
    e1_max, e2_max, v_max : float
        Uniform ranges ±e1_max [m], ±e2_max [m/s], ±v_max [m/s]; v_max ≤ 0.1
        m/s (the cut-off: above it ẑ is not integrated), 0 for a cart at rest;
        z is drawn in ±F_S/σ0.
        Near rest (small v_max) p(v) → 0, so −γ p z̃² no longer masks the
        cross term of the printed sign.

    Returns
    -------
    pandas.DataFrame
        Columns ``e1, e2, v, z_tilde, p``, ``Udot_corrected``,
        ``Udot_printed``, ``Udot_theorem`` (= −eᵀTe − γ p z̃²) and
        ``cross_term`` (= 4 z̃ A1ᵀ P e), all in the units of U per second.
    """
    n = int(validate_number("lyapunov_derivative_samples", "n", n, low=1,
                            allowed="number of states must be >= 1"))
    cart, friction = _cart(cart), _friction(friction)
    m, K = cart.m, cart.K
    rng = np.random.default_rng(seed)
    e1 = rng.uniform(-e1_max, e1_max, n)
    e2 = rng.uniform(-e2_max, e2_max, n)
    v_max = validate_number("lyapunov_derivative_samples", "v_max", v_max, low=0, high=0.1,
                            allowed="0 <= v_max <= 0.1 m/s (the cut-off)")
    v = rng.uniform(-v_max, v_max, n)
    z = rng.uniform(-friction.z_max, friction.z_max, n)
    s0, s1, s2 = friction.sigma0, friction.sigma1, friction.sigma2
    rows = {k: np.empty(n) for k in ("p", "Udot_corrected", "Udot_printed", "Udot_theorem",
                                     "cross_term")}
    alpha, beta = dynamic_feedback_gains(pole, m)
    P = lyapunov_P(alpha, beta, h, l, m)
    T = np.diag([h, l])
    for i in range(n):
        ctrl = DynamicFeedback(alpha, beta, gamma, h, l, friction=friction, cart=cart)
        ctrl.reset(1e-4)
        x_d, v_d = 0.0, v[i] - e2[i]                 # x = e1, v = v_d + e2, ẍ_d = 0
        u = ctrl.update(0.0, e1[i], v[i], RefSample(x_d, v_d, 0.0))
        z_hat = ctrl.z_hat                           # 0: a fresh observer
        p = float(fr.lugre_p(friction, v[i]))
        accel = (K * u - s0 * z[i] - s1 * (v[i] - p * z[i]) - s2 * v[i]) / m
        e = np.array([e1[i], e2[i]])
        e_dot = np.array([e2[i], accel])
        z_dot = v[i] - p * z[i]
        q = ctrl.q(e1[i], e2[i], p)
        z_tilde = z[i] - z_hat
        common = 2.0 * e @ P @ e_dot
        rows["p"][i] = p
        rows["Udot_corrected"][i] = common + gamma * z_tilde * (z_dot - (v[i] - p * z_hat - q))
        rows["Udot_printed"][i] = common + gamma * z_tilde * (z_dot - (v[i] - p * z_hat + q))
        rows["Udot_theorem"][i] = -e @ T @ e - gamma * p * z_tilde ** 2
        A1 = np.array([0.0, (s1 * p - s0) / m])
        rows["cross_term"][i] = 4.0 * z_tilde * (A1 @ P @ e)
    return pd.DataFrame({"e1": e1, "e2": e2, "v": v, "z_tilde": z, **rows})


def ideal_lyapunov_run(pole: complex = -4 + 4j, step: float = 0.01, duration: float = 2.0,
                       sample_rate: float = 20000.0, gamma: float = THESIS_GAMMA, h: float = 20.0,
                       l: float = 0.1,
                       integrator: str = "exact") -> tuple[SimulationResult, pd.DataFrame]:
    """A run where Theorem 7.2 applies: ideal sensing, exact model, small step, fast sampling.

    Returns
    -------
    (SimulationResult, pandas.DataFrame)
        The run and its :func:`frictionlib.metrics.lyapunov_function`.
    """
    ctrl = DynamicFeedback.from_poles(pole, gamma=gamma, h=h, l=l, integrator=integrator)
    result = simulate(ctrl, Step(step), duration, sample_rate, sensing=Sensing.ideal(),
                      max_substep=min(1e-5, 0.5 / sample_rate))
    return result, metrics.lyapunov_function(result)


# -- runs at the thesis's settings ----------------------------------------------------------

def run(kind: str, ref: Reference | str, duration: float, *,
        sensing: Sensing | str | None = "quantised", phase: float = E2_PHASE,
        sample_rate: float | None = None, **settings: Any) -> SimulationResult:
    """One run of controller ``kind`` at the thesis's settings.

    Parameters
    ----------
    kind : str
        "PD", "COAL", "DF" or an alias (:func:`frictionlib.thesis.controller_kind`).
    ref : str or reference object
        A name for :func:`frictionlib.thesis.reference` ("10 cm", "1 cm",
        "sine", "path", "step 0.05", …) or any reference object.
    duration : float
        [s].
    sensing : {"quantised", "ideal"} or Sensing
        "quantised": the controller's apparatus (:data:`frictionlib.thesis.APPARATUS`:
        PD every cycle unfiltered; C-O-A-L every 10 cycles, a = 80; new
        controller every 25 cycles, a = 60); at another ``sample_rate`` the
        velocity keeps its interval N δt (5 ms for the new controller).
    phase : float
        Encoder phase in [0, 1) (quantised sensing).
    sample_rate : float, optional
        Control rate [Hz]; default the thesis's (:data:`THESIS_RATES`).
    **settings
        For :func:`frictionlib.thesis.controller`: ``pole`` (PD and new
        controller, default −4 ± 4i), ``gamma``, ``h``, ``l``, ``observer_sign``
        (new controller), ``k1``, ``k2``, ``k`` (C-O-A-L), …

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> r = run("PD", "1 cm", 0.5, pole=-10 + 10j)
    >>> r.settings["sample_rate"], r.settings["sensing"].velocity_every
    (250.0, 1)
    """
    key = th.controller_kind(kind)
    if sample_rate is None and key not in THESIS_RATES:
        raise ValueError(f"run: the thesis gives no control rate for {kind!r} ({key}); give "
                         f"sample_rate, or one of {', '.join(THESIS_RATES)}")
    rate = THESIS_RATES[key] if sample_rate is None else sample_rate
    return simulate(th.controller(key, **settings), th.reference(ref), duration, rate,
                    sensing=th.sensing(sensing, phase, rate=rate, kind=key))


def metrics_table(results: Mapping[str, SimulationResult], tracking: bool = False,
                  start: float = TRACKING_START) -> pd.DataFrame:
    """Metrics of several runs, one row per run.

    Parameters
    ----------
    results : dict
        label → SimulationResult.
    tracking : bool
        False: regulator metrics (steady-state error over the last second in
        mm and % of the step, rise time 10–90 % [s], overshoot [%], error sign
        reversals after arrival, limit-cycle amplitude [µm], 0 where there is none:
        :func:`frictionlib.metrics.hunting`). True: tracking
        metrics from ``start`` s (max and RMS |e| [mm], time stuck [s]).

    Returns
    -------
    pandas.DataFrame
    """
    rows = {}
    for label, r in results.items():
        if tracking:
            track = metrics.tracking_error(r, start=start)
            rows[label] = {"max_error_mm": 1e3 * track["max"], "rms_error_mm": 1e3 * track["rms"],
                           "time_stuck_s": metrics.time_stuck(r, start=start)}
        else:
            sse = metrics.steady_state_error(r)
            hunt = metrics.hunting(r)
            rows[label] = {"ss_error_mm": 1e3 * sse["error"], "ss_error_pct": sse["percent"],
                           "rise_time_s": metrics.rise_time(r),
                           "overshoot_pct": metrics.overshoot(r),
                           "reversals": hunt["reversals"],
                           "limit_cycle_um": 1e6 * hunt["amplitude"]}
    return pd.DataFrame.from_dict(rows, orient="index")


# -- claims ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Claim:
    """A comparison claim and whether this run supports it.

    ``label`` is the claim ("new controller faster than PD"), ``holds`` the
    verdict computed from metrics, ``evidence`` the numbers behind it.
    """

    label: str
    holds: bool
    evidence: str

    def __str__(self):
        mark = "✓ supported" if self.holds else "✗ NOT supported"
        return f"{self.label}? {mark} — {self.evidence}"


def compare(label: str, what: str, a_name: str, a: pd.DataFrame, b_name: str, b: pd.DataFrame,
            unit: str = "", scale: float = 1.0, margin: float = MARGIN) -> Claim:
    """Claim that quantity ``what`` is smaller for ``a`` than for ``b`` by more than ``margin``.

    NaN counts as infinity (a rise time that is never reached is slower than
    any). Magnitudes are compared (|steady-state error|).

    Returns
    -------
    Claim
    """
    def mag(x):
        return math.inf if x is None or math.isnan(x) else abs(x)

    holds = mag(a) < (1.0 - margin) * mag(b)
    evidence = (f"{what}: {a_name} {text.fmt_quantity(mag(a), unit, scale=scale)}, "
                f"{b_name} {text.fmt_quantity(mag(b), unit, scale=scale)}"
                f" (needs a {text.fmt_number(100 * margin, '.3g')} % margin)")
    return Claim(label, bool(holds), evidence)


def _reversals(result):
    return metrics.hunting(result)["reversals"]


def no_hunting(label: str, result: SimulationResult) -> Claim:
    """Claim "no hunting": fewer than :data:`HUNTING_REVERSALS` error sign reversals after arrival.

    Hunting is the error changing sign back and forth after arrival
    (:func:`frictionlib.metrics.hunting`); a single reversal is one overshoot
    that then stays.
    """
    rev = _reversals(result)
    return Claim(label, bool(rev < HUNTING_REVERSALS),
                 f"error sign reversals after arrival: {rev} (hunting = ≥ {HUNTING_REVERSALS})")


def hunts(label: str, result: SimulationResult) -> Claim:
    """Claim "hunts": at least :data:`HUNTING_REVERSALS` error sign reversals after arrival."""
    rev = _reversals(result)
    return Claim(label, bool(rev >= HUNTING_REVERSALS),
                 f"error sign reversals after arrival: {rev} (hunting = ≥ {HUNTING_REVERSALS})")


# -- ERRATA E2 by simulation ------------------------------------------------------------------

def first_count_distance(phase: float, sensing: Sensing | None = None) -> float:
    """How far [m] the cart must move from 0 before the encoder reports a count.

    The count is ``floor(x/res + φ)``, so the first count appears at
    x = (1 − φ)·res (45.4 µm per count, ERRATA "Not given").
    """
    phase = validate_number("first_count_distance", "phase", phase, low=0, high=1,
                            high_open=True, allowed="phase must lie in [0, 1)")
    res = (sensing or Sensing()).count_length
    return (1.0 - phase) * res


def e2_regression(phase: float = E2_PHASE, duration: float = 20.0, pole: complex = -4 + 4j,
                  step: float = 0.01) -> tuple[dict[str, SimulationResult], pd.DataFrame]:
    """The ERRATA E2 scenario: both observer signs, quantised sensing, a 1 cm step.

    New controller at 5 kHz, ``Sensing.quantised(25, 60)`` with the given
    encoder phase, poles −4±4i, 20 s.

    Returns
    -------
    (dict, pandas.DataFrame)
        ``{"corrected": result, "printed": result}`` and one row per sign:
        ``breakaway_s`` (first count seen, NaN if never), ``max_x_um`` (largest
        |x| [µm]), ``final_x_mm`` [mm], ``ss_error_pct`` (last second),
        ``at_rest_last_2s`` (x within one count over the last 2 s),
        ``first_count_um`` = (1 − φ)·res, the distance presliding must cover
        before the controller sees any motion.
    """
    results, rows = {}, {}
    res = Sensing().resolution
    for sign in ("corrected", "printed"):
        r = run("DF", Step(step), duration, pole=pole, phase=phase, observer_sign=sign)
        d = r.data
        tail = d[d["t"] >= d["t"].iloc[-1] - 2.0]
        results[sign] = r
        rows[sign] = {"breakaway_s": metrics.breakaway_time(r),
                      "max_x_um": 1e6 * float(d["x"].abs().max()),
                      "final_x_mm": 1e3 * float(d["x"].iloc[-1]),
                      "ss_error_pct": metrics.steady_state_error(r)["percent"],
                      "at_rest_last_2s": bool(tail["x"].max() - tail["x"].min() <= res),
                      "first_count_um": 1e6 * first_count_distance(phase)}
    return results, pd.DataFrame.from_dict(rows, orient="index")


# -- ERRATA E3 by simulation ------------------------------------------------------------------

def e3_comparison(pole: complex = -10 + 10j, duration: float = 2 * math.pi,
                  sample_rate: float = 5000.0, start: float = TRACKING_START
                  ) -> tuple[dict[str, SimulationResult], pd.DataFrame]:
    """Track 0.1 sin t under ideal sensing with m ẍ_d (E3, corrected) and with ẍ_d (printed).

    The printed form is :class:`frictionlib.errata.PrintedFeedforward`.

    Returns
    -------
    (dict, pandas.DataFrame)
        The two runs and their tracking metrics from ``start`` s (max and RMS
        |e| [mm]).
    """
    runs = {}
    for form in ("m·ẍ_d (corrected, E3)", "ẍ_d (as printed)"):
        ctrl = th.controller("DF", pole=pole)
        if form.startswith("ẍ_d"):
            ctrl = PrintedFeedforward(ctrl)
        runs[form] = simulate(ctrl, Sine(0.1, 1.0), duration, sample_rate,
                              sensing=Sensing.ideal())
    return runs, metrics_table(runs, tracking=True, start=start)[["max_error_mm",
                                                                   "rms_error_mm"]]


# -- thesis values and path segments ----------------------------------------------------------

def thesis_values(figure: str) -> dict[str, Any]:
    """What the thesis states for ``figure`` (e.g. "7.1"), from the library's experiment table.

    Returns
    -------
    dict
        Controller kind ("PD", "COAL", "DF") → dict(``value`` (number or
        None), ``unit``, ``metric``, ``claim``).
    """
    from ..thesis import load_experiments

    out: dict[str, dict[str, Any]] = {}
    for exp in load_experiments():
        if exp.figure == str(figure):
            out.setdefault(exp.controller.split()[0], dict(
                value=exp.thesis_value, unit=exp.unit, metric=exp.metric,
                claim=exp.thesis_claim))
    if not out:
        raise ValueError(f"thesis_values: no experiment for figure {figure!r}")
    return out


def regulator_summary(runs: Mapping[str, Any]) -> pd.DataFrame:
    """Steady-state error of each figure's runs beside the thesis's statement.

    Parameters
    ----------
    runs : dict
        Figure id → {kind: SimulationResult}.

    Returns
    -------
    pandas.DataFrame
        One row per (figure, controller): the simulated |steady-state error| in
        % of the step (last second), the time to 90 % of the step [s] (NaN:
        never), the overshoot [%] and the thesis's value and claim.
    """
    rows = []
    for figure, by_kind in runs.items():
        thesis = thesis_values(figure)
        for kind, result in by_kind.items():
            t = thesis.get(kind, {})
            rows.append(dict(figure=figure, controller=th.NAMES[th.controller_kind(kind)],
                             simulated_ss_error_pct=abs(
                                 metrics.steady_state_error(result)["percent"]),
                             thesis_ss_error_pct=t.get("value"),
                             time_to_90pct_s=metrics.time_to_reach(result),
                             overshoot_pct=metrics.overshoot(result),
                             thesis_says=t.get("claim", "")))
    return pd.DataFrame(rows).set_index(["figure", "controller"])


# -- where the velocity filter runs (§6.4.3 versus §7.4.3) -------------------------------------

def filter_placement_effect(pole: complex = -4 + 4j, ref: Reference | str = "10 cm",
                            duration: float = 5.0,
                            phases: Sequence[float] = th.PHASES) -> pd.DataFrame:
    """The new controller's steady-state error under the two readings of §7.4.3.

    §7.4.3: "velocity was estimated every 25 cycles" and "smoothed at each
    step". ``"estimate"`` filters each new estimate (step 25 δt, as §6.4.3 does
    for the C-O-A-L, and :data:`frictionlib.thesis.APPARATUS`'s choice);
    ``"every_cycle"`` filters at every control cycle (step δt) the held raw
    estimate. Both: 5 kHz, a = 60 1/s, quantised sensing at each encoder phase.

    Parameters
    ----------
    pole : complex
        Closed-loop poles −b1 ± b2 i.
    ref : str or reference object
        As for :func:`run` (default the 10 cm step of fig. 7.1).
    duration : float
        [s]; the steady-state error is the mean over the last second.
    phases : sequence of float
        Encoder phases in [0, 1).

    Returns
    -------
    pandas.DataFrame
        Indexed by ``phase``: ``estimate_mm`` and ``every_cycle_mm`` (signed
        steady-state error x − x_d [mm]), ``difference_mm`` (every_cycle −
        estimate), and ``estimate_pct``, ``every_cycle_pct`` (the errors in % of
        the step).
    """
    phases = tuple(phases)
    if not phases:
        raise ValueError("filter_placement_effect: phases is empty")
    rows = []
    for phase in phases:
        row = {"phase": phase}
        for placement in ("estimate", "every_cycle"):
            sens = th.sensing("DF", phase).replace(filter_placement=placement)
            result = run("DF", ref, duration, sensing=sens, pole=pole)
            sse = metrics.steady_state_error(result)
            row[f"{placement}_mm"] = 1e3 * sse["error"]
            row[f"{placement}_pct"] = sse["percent"]
        row["difference_mm"] = row["every_cycle_mm"] - row["estimate_mm"]
        rows.append(row)
    columns = ["estimate_mm", "every_cycle_mm", "difference_mm", "estimate_pct",
               "every_cycle_pct"]
    return pd.DataFrame(rows).set_index("phase")[columns]


# -- tables as a reader sees them ---------------------------------------------------------------

#: Columns of this module's tables where NaN means the run never got there, and what it reads as.
NEVER_COLUMNS = {"rise_time_s": "never reached (10 → 90 %)",
                 "time_to_90pct_s": "never reached (90 %)",
                 "breakaway_s": "never (no encoder count)",
                 "settling_time_s": "never settles"}


def _limit_cycle(value):
    if text.is_missing(value):
        return "not arrived"
    return "no limit cycle" if value == 0 else text.fmt_number(value, ".4g")


def readable(frame: pd.DataFrame, digits: str = ".4g") -> pd.DataFrame:
    """A table of this module (:func:`metrics_table`, :func:`regulator_summary`,
    :func:`e2_regression`, …) with words where a number is undefined.

    A time the run never reached (:data:`NEVER_COLUMNS`) says so, a thesis value
    the thesis does not give (its claim is in words) reads "—", a limit-cycle
    amplitude of 0 (:func:`frictionlib.metrics.hunting`: no sustained
    reversals) reads "no limit cycle", booleans read "yes" / "no".

    Parameters
    ----------
    frame : pandas.DataFrame
    digits : str
        Format spec of the other numbers.

    Returns
    -------
    pandas.DataFrame
        Same index and columns, every cell a string.

    Examples
    --------
    >>> t = pd.DataFrame({"rise_time_s": [0.17, float("nan")], "limit_cycle_um": [0.0, 393.1],
    ...                   "at_rest_last_2s": [True, False]}, index=["new", "C-O-A-L"])
    >>> readable(t)
                        rise_time_s  limit_cycle_um at_rest_last_2s
    new                        0.17  no limit cycle             yes
    C-O-A-L  never reached (10 → 90 %)          393.1              no
    """
    missing = {c: word for c, word in NEVER_COLUMNS.items() if c in frame.columns}
    missing.update({c: text.DASH for c in frame.columns if str(c).startswith("thesis")})
    formats = {c: _limit_cycle for c in frame.columns if str(c).startswith("limit_cycle")}
    return text.frame_text(frame, formats=formats, missing=missing, fmt=digits)
