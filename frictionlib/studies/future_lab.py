"""Experiments of notebook 10: the thesis's future work, done (thesis §8.2, issue 26).

Every function runs the library and returns plain data (DataFrames, dataclasses) for the
notebook to print and plot. SI units throughout (m, s, V, N, Hz); e = x − x_d.

- :func:`estimator_comparison`: the Kalman velocity observer
  (:class:`~frictionlib.sensing.KalmanVelocityObserver`) against the thesis's finite
  difference and filter, on noise and lag, and what it does to the tracking;
- :func:`row_checks`, :func:`kalman_rows`: rows of the experiment table
  (:mod:`frictionlib.thesis`) under another apparatus setting, e.g. the three rows the
  quantised simulation does not reproduce (:data:`FAILING_ROWS`) with the Kalman observer;
- :func:`adaptive_mismatch`, :func:`scale_trajectory`, :func:`adaptation_drift`: the
  adaptive compensation (:class:`~frictionlib.controllers.AdaptiveLuGre`) against the
  ×0.8/×1.2 friction mismatch, its scales over time, and where a plain gradient law fails;
- :func:`optimal_comparison`: LQR/LQI with the LuGre observer
  (:class:`~frictionlib.controllers.LQI`) beside C-O-A-L with the same rule gains, under mismatch;
- :class:`ApparatusSetting`, :func:`reconcile`, :func:`reconcile_summary`: the search over
  the apparatus details the thesis does not state.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .. import metrics, text
from .. import thesis as th
from ..controllers import LQI, AdaptiveLuGre
from ..params import KALMAN_Q, Amplifier, LuGre, Rig, Sensing, validate_number
from ..references import RefSample, Sine, Step
from ..registry import APPARATUS, NAMES, controller, reference, sensing
from ..simulation import SimulationError, simulate, simulate_batch

__all__ = ["FAILING_ROWS", "estimator_comparison", "velocity_lag", "ApparatusSetting",
           "BASELINE", "SEARCH", "row_checks", "checks_text", "kalman_rows", "reconcile",
           "reconcile_summary",
           "unreconciled", "adaptive_mismatch", "scale_trajectory", "adaptation_drift",
           "optimal_comparison", "RECONCILIATION_FILE", "reconciliation_payload",
           "json_records", "cached_reconciliation"]

#: The rows of the experiment table that fail under the quantised apparatus (issue 26): the
#: new controller at −4 ± 4i on the 1 cm step, its sine against C-O-A-L's, C-O-A-L's hunting.
FAILING_ROWS = ("df_4_1cm", "df_vs_coal_sine", "coal_10cm")

_ESTIMATORS = ("thesis", "kalman")


# -- the velocity observer ----------------------------------------------------------------------

def velocity_lag(v: np.ndarray, v_est: np.ndarray, dt: float, max_lag: float = 0.05) -> float:
    """The delay [s] that best aligns the estimate with the true velocity (least squares).

    The lag ℓ δt minimising mean (v_est[k + ℓ] − v[k])² over |ℓ| ≤ max_lag/δt; negative: the
    estimate leads (a model-based prediction can).

    Examples
    --------
    >>> t = np.arange(0.0, 2.0, 1e-3)
    >>> velocity_lag(np.sin(t), np.sin(t - 0.012), 1e-3)
    0.012
    """
    v, v_est = np.asarray(v, dtype=float), np.asarray(v_est, dtype=float)
    dt = validate_number("velocity_lag", "dt", dt, low=0, low_open=True,
                         allowed="the sample period must be > 0 s")
    n = min(int(round(max_lag / dt)), len(v) - 2)
    if n < 0 or len(v) != len(v_est):
        raise ValueError("velocity_lag: v and v_est need the same length, at least 2 samples")
    lags = range(-n, n + 1)
    cost = [np.mean((v_est[lag:] - v[:len(v) - lag]) ** 2) if lag >= 0 else
            np.mean((v_est[:lag] - v[-lag:]) ** 2) for lag in lags]
    return round(lags[int(np.argmin(cost))] * dt, 12)


def _estimator_sensing(kind, estimator, phase, q):
    if estimator == "kalman":
        return Sensing.kalman(q=q, encoder_phase=phase)
    return APPARATUS[kind].sensing(phase)


def estimator_comparison(kinds: Sequence[str] = ("COAL", "DF"), phase: float = 0.5,
                         q: float = KALMAN_Q, duration: float = 12.566,
                         keep_runs: bool = False) -> Any:
    """The thesis's velocity estimate against the Kalman observer, on 0.1 sin t.

    Each controller of the thesis (C-O-A-L 350/450 at 3 kHz, the new controller at
    −10 ± 10i at 5 kHz) tracks the sine of figs. 6.23 and 7.11 on the quantised apparatus
    with its own estimate (§6.4.3, §7.4.3) and with the Kalman observer of process noise q
    [m²/s⁵]; after the first 2 s:

    Returns
    -------
    pandas.DataFrame
        kind (the registry's key), controller, estimator, ``lag_s`` (:func:`velocity_lag`),
        ``noise_mps`` (RMS of v̂ − v once that lag is removed), ``rms_error_mps`` (RMS of
        v̂ − v),
        ``max_tracking_error_m`` (the rows' metric). With ``keep_runs``, also a dict
        (controller key, estimator) → SimulationResult.
    """
    rows, runs = [], {}
    for kind in kinds:
        if kind not in ("COAL", "DF"):
            raise ValueError(f"estimator_comparison: kind {kind!r}: expected 'COAL' or 'DF'")
        rate = APPARATUS[kind].sample_rate
        spec = "COAL k1=350 k2=450 k=0.001" if kind == "COAL" else "DF pole=-10+10j"
        for estimator in _ESTIMATORS:
            run = simulate(controller(spec), Sine(0.1, 1.0), duration, rate,
                           sensing=_estimator_sensing(kind, estimator, phase, q))
            if keep_runs:
                runs[kind, estimator] = run
            d = run.data[run.data.t >= th.TRACKING_START]
            v, ve = d.v.to_numpy(), d.v_est.to_numpy()
            lag = velocity_lag(v, ve, 1.0 / rate)
            shift = int(round(lag * rate))
            aligned = (ve[shift:] - v[:len(v) - shift]) if shift >= 0 else (ve[:shift]
                                                                             - v[-shift:])
            rows.append(dict(kind=kind, controller=NAMES[kind],
                             estimator=estimator, lag_s=lag,
                             noise_mps=float(np.sqrt(np.mean(aligned ** 2))),
                             rms_error_mps=float(np.sqrt(np.mean((ve - v) ** 2))),
                             max_tracking_error_m=metrics.tracking_error(
                                 run, start=th.TRACKING_START)["max"]))
    table = pd.DataFrame(rows)
    return (table, runs) if keep_runs else table


# -- rows of the experiment table under an apparatus setting --------------------------------

@dataclass(frozen=True)
class ApparatusSetting:
    """One guess at the apparatus details the thesis does not state (ERRATA, "Not given").

    Attributes
    ----------
    name : str
        How a table names it.
    decoding : {1, 2, 4}
        Quadrature decoding: counts per revolution = 3 600 × decoding (the thesis gives
        3 600 and not whether that is before or after decoding).
    pulley_radius : float
        r [m] in [0.023, 0.029] (derived: 0.026, :class:`~frictionlib.params.Sensing`).
    filter_placement : {"thesis", "estimate", "every_cycle"}
        Where the velocity filter runs; "thesis": :data:`~frictionlib.registry.APPARATUS`'s.
    velocity_rate : float
        Factor on the rate of the velocity estimate, > 0 (2: twice as often; N ≥ 1).
    dac_bits : int or None
        DAC resolution (8 in the thesis); None: unquantised.
    amplifier_dead_zone : float
        Dead zone of the amplifier [V], ≥ 0 (:class:`~frictionlib.params.Amplifier`).
    friction_scale : float
        The plant's friction against the identified model's, > 0.
    estimator : {"thesis", "kalman"}
        The thesis's finite difference and filter, or the Kalman observer.
    """

    name: str = "as derived"
    decoding: int = 1
    pulley_radius: float = 0.026
    filter_placement: str = "thesis"
    velocity_rate: float = 1.0
    dac_bits: int | None = 8
    amplifier_dead_zone: float = 0.0
    friction_scale: float = 1.0
    estimator: str = "thesis"

    def __post_init__(self) -> None:
        owner = "ApparatusSetting"
        if self.decoding not in (1, 2, 4):
            raise ValueError(f"{owner}.decoding = {self.decoding!r}: must be 1, 2 or 4 "
                             "(quadrature decoding ×1, ×2, ×4)")
        validate_number(owner, "pulley_radius", self.pulley_radius, low=0.023, high=0.029,
                        allowed="the radius must lie within its uncertainty, 0.023–0.029 m")
        if self.filter_placement not in ("thesis", "estimate", "every_cycle"):
            raise ValueError(f"{owner}.filter_placement = {self.filter_placement!r}: must be "
                             "'thesis', 'estimate' or 'every_cycle'")
        validate_number(owner, "velocity_rate", self.velocity_rate, low=0, low_open=True,
                        allowed="the factor on the estimate's rate must be > 0")
        validate_number(owner, "amplifier_dead_zone", self.amplifier_dead_zone, low=0,
                        allowed="the dead zone must be >= 0 V")
        validate_number(owner, "friction_scale", self.friction_scale, low=0, low_open=True,
                        allowed="the friction scale must be > 0")
        if self.estimator not in _ESTIMATORS:
            raise ValueError(f"{owner}.estimator = {self.estimator!r}: must be 'thesis' or "
                             "'kalman'")

    def sensing(self, kind: str, phase: float, rate: float) -> Sensing:
        """The quantised apparatus of controller ``kind`` at ``rate`` [Hz] under this setting."""
        base = sensing(kind, phase, rate=rate)
        changes: dict[str, Any] = dict(counts_per_rev=3600 * self.decoding,
                                       pulley_radius=self.pulley_radius, dac_bits=self.dac_bits)
        if self.estimator == "kalman":
            changes.update(velocity_estimator="kalman", velocity_every=1, filter_a=None)
        else:
            changes["velocity_every"] = max(1, int(round(base.velocity_every
                                                         / self.velocity_rate)))
            if self.filter_placement != "thesis":
                changes["filter_placement"] = self.filter_placement
        return dataclasses.replace(base, **changes)

    def rig(self) -> Rig | None:
        """The amplifier's dead zone as a :class:`~frictionlib.params.Rig` (None: none)."""
        if self.amplifier_dead_zone == 0.0:
            return None
        return Rig(amplifier=Amplifier(dead_zone=self.amplifier_dead_zone))


#: The setting the library's defaults stand for.
BASELINE = ApparatusSetting()

#: The search of :func:`reconcile`: one unknown at a time away from :data:`BASELINE`, each to
#: the ends of its range (a full grid of these seven unknowns would be 3·3·2·3·2·2·3 = 648
#: settings × 36 rows × phases: hours, not a notebook).
SEARCH: tuple[ApparatusSetting, ...] = (
    BASELINE,
    ApparatusSetting("decoding ×2", decoding=2),
    ApparatusSetting("decoding ×4", decoding=4),
    ApparatusSetting("pulley r = 0.023 m", pulley_radius=0.023),
    ApparatusSetting("pulley r = 0.029 m", pulley_radius=0.029),
    ApparatusSetting("filter every cycle", filter_placement="every_cycle"),
    ApparatusSetting("velocity estimate 2× as often", velocity_rate=2.0),
    ApparatusSetting("velocity estimate 2× as rarely", velocity_rate=0.5),
    ApparatusSetting("12-bit DAC", dac_bits=12),
    ApparatusSetting("amplifier dead zone 0.1 V", amplifier_dead_zone=0.1),
    ApparatusSetting("friction ×0.8", friction_scale=0.8),
    ApparatusSetting("friction ×1.2", friction_scale=1.2),
    ApparatusSetting("Kalman observer", estimator="kalman"),
)


def _experiments(ids):
    table = th.load_experiments()
    known = {e.id: e for e in table}
    if ids is None:
        return table
    wanted = set()
    for i in ids:
        if i not in known:
            raise ValueError(f"row_checks: unknown row {i!r}; the rows are the ids of "
                             "frictionlib/data/thesis_experiments.csv, e.g. "
                             f"{', '.join(list(known)[:4])}")
        wanted.add(i)
        if known[i].compare_with:
            wanted.add(known[i].compare_with)
    return [e for e in table if e.id in wanted]


def _row_metrics(exp, settings, phases):
    """{setting name: [metrics of each phase's run]} (:func:`frictionlib.thesis.all_metrics`;
    None for a run that diverged)."""
    kind = exp.controller.split()[0]
    cases = [(s, ph) for s in settings for ph in phases]
    runs = simulate_batch([controller(exp.controller) for _ in cases], reference(exp.reference),
                          exp.duration, exp.sample_rate,
                          sensing=[s.sensing(kind, ph, exp.sample_rate) for s, ph in cases],
                          friction=LuGre(),
                          plant_friction=[LuGre().scaled(s.friction_scale) for s, _ in cases],
                          rig=[s.rig() for s, _ in cases], errors="return")
    found: dict[str, list[dict[str, float] | None]] = {s.name: [] for s in settings}
    for (s, _), run in zip(cases, runs):
        found[s.name].append(None if isinstance(run, SimulationError) else th.all_metrics(run))
    return found


def _median(runs, metric):
    """Median over the phases' runs of one metric (NaN if every run diverged)."""
    v = np.array([math.nan if m is None else m[metric] for m in runs], dtype=float)
    return float(np.nanmedian(v)) if not np.isnan(v).all() else math.nan


def row_checks(settings: Sequence[ApparatusSetting] = (BASELINE,),
               ids: Sequence[str] | None = None,
               phases: Sequence[float] = th.QUICK_PHASES) -> pd.DataFrame:
    """Each row of the experiment table under each setting: its value and whether it holds.

    The verdict of :func:`frictionlib.thesis.reproduce` on the quantised runs (median over
    the encoder ``phases``; a comparison row against its partner's median under the same
    setting), here for any :class:`ApparatusSetting`. Rows with predicate "info" are left
    out (they state no claim); ``ids``: only these rows and the rows they compare with.

    Returns
    -------
    pandas.DataFrame
        setting, id, claim, metric, unit, value (median), target (the thesis's number or
        the partner row's median), holds (bool).
    """
    settings = tuple(settings)
    if not settings or not all(isinstance(s, ApparatusSetting) for s in settings):
        raise ValueError("row_checks: settings must be a non-empty sequence of "
                         "ApparatusSetting")
    if len({s.name for s in settings}) != len(settings):
        raise ValueError("row_checks: the settings need distinct names")
    phases = tuple(float(p) for p in phases)
    if not phases or not all(0.0 <= p < 1.0 for p in phases):
        raise ValueError(f"row_checks: phases = {phases!r}: at least one, each in [0, 1)")
    experiments = _experiments(ids)
    found = {e.id: _row_metrics(e, settings, phases) for e in experiments}
    rows = []
    for exp in experiments:
        if exp.predicate == "info" or (ids is not None and exp.id not in ids):
            continue
        for s in settings:
            value = _median(found[exp.id][s.name], exp.metric)
            # a comparison row reads its own metric off its partner's runs
            target = (_median(found[exp.compare_with][s.name], exp.metric)
                      if exp.predicate in ("lt_row", "gt_row") else exp.thesis_value)
            ok = False if math.isnan(value) or target is None or math.isnan(target) else \
                bool(th.holds(exp.predicate, value, target))
            rows.append(dict(setting=s.name, id=exp.id, claim=exp.thesis_claim,
                             metric=exp.metric, unit=exp.unit, value=value, target=target,
                             holds=ok))
    return pd.DataFrame(rows, columns=["setting", "id", "claim", "metric", "unit", "value",
                                       "target", "holds"])


def checks_text(checks: pd.DataFrame) -> pd.DataFrame:
    """:func:`row_checks` for reading: each value and target in its row's unit, verdicts as words.

    Returns
    -------
    pandas.DataFrame
        setting, id, claim, simulated, thesis / partner, verdict ("holds" / "fails"), all
        strings.
    """
    def cell(value, unit):
        shown, scale = th.shown_unit(unit)
        return text.fmt_quantity(value, shown, ".3g", scale=scale, missing=text.DASH)

    out = pd.DataFrame(dict(
        setting=checks.setting, id=checks.id, claim=checks.claim,
        simulated=[cell(v, u) for v, u in zip(checks.value, checks.unit)],
        target=[cell(v, u) for v, u in zip(checks.target, checks.unit)],
        verdict=[text.verdict_word(h, "holds", "fails") for h in checks.holds]))
    return out.rename(columns={"target": "thesis / partner row"})


def kalman_rows(ids: Sequence[str] = FAILING_ROWS,
                phases: Sequence[float] = th.QUICK_PHASES) -> pd.DataFrame:
    """The rows ``ids`` with the thesis's velocity estimate and with the Kalman observer.

    Returns
    -------
    pandas.DataFrame
        :func:`row_checks` of :data:`BASELINE` and of the Kalman observer (settings
        "as derived", "Kalman observer").
    """
    return row_checks((BASELINE, ApparatusSetting("Kalman observer", estimator="kalman")),
                      ids, phases)


def reconcile(settings: Sequence[ApparatusSetting] = SEARCH, ids: Sequence[str] | None = None,
              phases: Sequence[float] = th.QUICK_PHASES) -> pd.DataFrame:
    """The search: :func:`row_checks` over every setting of ``settings`` (:data:`SEARCH`)."""
    return row_checks(settings, ids, phases)


def reconcile_summary(checks: pd.DataFrame, baseline: str = BASELINE.name) -> pd.DataFrame:
    """Per setting: how many rows hold, which rows it gains and loses against ``baseline``.

    Returns
    -------
    pandas.DataFrame
        setting, rows (checked), hold, gained, lost (ids joined by ", "; "" for none), in
        the order of the settings.
    """
    if baseline not in set(checks.setting):
        raise ValueError(f"reconcile_summary: baseline {baseline!r} is not among the settings "
                         f"{sorted(set(checks.setting))}")
    base = checks[checks.setting == baseline].set_index("id").holds
    rows = []
    for name, group in checks.groupby("setting", sort=False):
        held = group.set_index("id").holds
        gained = [i for i in held.index if held[i] and not base.get(i, False)]
        lost = [i for i in held.index if base.get(i, False) and not held[i]]
        rows.append(dict(setting=name, rows=len(group), hold=int(group.holds.sum()),
                         gained=", ".join(gained), lost=", ".join(lost)))
    return pd.DataFrame(rows)


def unreconciled(checks: pd.DataFrame) -> list[str]:
    """The rows that hold under none of the settings of ``checks``."""
    held = checks.groupby("id", sort=False).holds.any()
    return [i for i, ok in held.items() if not ok]


# -- adaptive compensation --------------------------------------------------------------------

def _adaptive(**kw):
    return AdaptiveLuGre.from_poles(-10 + 10j, **kw)


def _fixed():
    """The same controller with γ = 0: C-O-A-L's observer and fixed model at the rule gains."""
    return AdaptiveLuGre.from_poles(-10 + 10j, gamma=0.0)


def scale_trajectory(ctrl: AdaptiveLuGre, run: Any) -> pd.DataFrame:
    """The friction scales θ̂_c, θ̂_v over the run, by replaying the controller on its record.

    The record holds what the controller saw at each sample (t, x_meas, v_est, x_d, v_d,
    a_d); the controller's own ``update`` is called on it again from its reset, and its
    voltage is checked against the recorded command (the replay is the run, not a model of
    it; ValueError otherwise). ``run`` must have kept every sample (``record_every=1``) of
    a run of ``ctrl``.

    Returns
    -------
    pandas.DataFrame
        t [s], theta_c, theta_v [-] after each sample's update.
    """
    if not isinstance(ctrl, AdaptiveLuGre):
        raise ValueError(f"scale_trajectory: {type(ctrl).__name__} is not an AdaptiveLuGre")
    if run.settings.get("record_every", 1) != 1:
        raise ValueError("scale_trajectory: the run must record every sample "
                         "(record_every=1)")
    d = run.data
    ctrl.reset(1.0 / run.settings["sample_rate"])
    cols = [d[c].to_numpy() for c in ("t", "x_meas", "v_est", "x_d", "v_d", "a_d", "u_cmd")]
    tc, tv = np.empty(len(d)), np.empty(len(d))
    for i, (t, xm, ve, xd, vd, ad, uc) in enumerate(zip(*cols)):
        u = ctrl.update(float(t), float(xm), float(ve), RefSample(float(xd), float(vd),
                                                                  float(ad)))
        if u != uc:
            raise ValueError(f"scale_trajectory: the replay's voltage {u!r} V at t = {t:g} s "
                             f"is not the run's {uc!r} V: the run was not of this controller")
        tc[i], tv[i] = ctrl.theta_c, ctrl.theta_v
    return pd.DataFrame(dict(t=d.t.to_numpy(), theta_c=tc, theta_v=tv))


def adaptive_mismatch(scales: Sequence[float] = th.MISMATCH_SCALES, duration: float = 20.0,
                      sample_rate: float = 5000.0, phase: float | None = None,
                      **adaptive: Any) -> tuple[pd.DataFrame, dict[float, pd.DataFrame]]:
    """The fixed model and the adaptive one on 0.1 sin t when the plant's friction is scaled.

    Both controllers are :class:`~frictionlib.controllers.AdaptiveLuGre` at the rule poles
    −10 ± 10i, the fixed one with γ = 0 (its model stays at the identified LuGre, which the
    plant exceeds or falls short of by ``scale``). ``phase``: None for ideal sensing, else
    the Kalman-observed quantised apparatus at that encoder phase. ``adaptive``: settings
    of the adaptive controller (γ, dead zone, bounds).

    Returns
    -------
    (pandas.DataFrame, dict)
        scale, controller ("fixed" / "adaptive"), ``rms_first_m`` / ``rms_last_m`` (RMS
        tracking error over the first and the last period 2π s after the first 2 s),
        ``theta_c``, ``theta_v`` (final scales); and per scale the adaptive controller's
        :func:`scale_trajectory` (every 10th sample).
    """
    duration = validate_number("adaptive_mismatch", "duration", duration, low=2 * math.pi + 2,
                               allowed="the run needs at least 2 s and one period 2π s")
    sens = Sensing.ideal() if phase is None else Sensing.kalman(encoder_phase=phase)
    rows, trajectories = [], {}
    period = 2 * math.pi
    for scale in scales:
        for name, make in (("fixed", _fixed), ("adaptive", lambda: _adaptive(**adaptive))):
            ctrl = make()
            run = simulate(ctrl, Sine(0.1, 1.0), duration, sample_rate, sensing=sens,
                           friction=LuGre(), plant_friction=LuGre().scaled(scale))
            first = metrics.tracking_error(run, start=2.0, end=2.0 + period)["rms"]
            last = metrics.tracking_error(run, start=duration - period)["rms"]
            rows.append(dict(scale=scale, controller=name, rms_first_m=first, rms_last_m=last,
                             theta_c=ctrl.theta_c, theta_v=ctrl.theta_v))
            if name == "adaptive":
                trajectories[scale] = scale_trajectory(ctrl, run).iloc[::10].reset_index(
                    drop=True)
    return pd.DataFrame(rows), trajectories


def adaptation_drift(duration: float = 10.0, step: float = 0.01, phase: float = 0.5,
                     sample_rate: float = 5000.0) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Where the gradient law fails: a held step (no excitation) on the quantised apparatus.

    Adaptive controllers hold a ``step`` [m] with the Kalman observer on the thesis's
    encoder and DAC, the plant as modelled (the true scales are 1): a plain gradient law
    (no dead zone, a box of [0.01, 100] that never binds) at γ = 200 and at the default
    γ = 20, the fast one with the projection onto [0.5, 2], the default law with the
    thesis-sized dead zone of 1 mm/s, and the library's default (dead zone
    :data:`~frictionlib.controllers.ADAPTATION_DEAD_ZONE` and projection, γ = 20).

    Returns
    -------
    (pandas.DataFrame, dict)
        variant, theta_c, theta_v (final), ``ss_error_pct`` (steady-state error, % of the
        step); and per variant its :func:`scale_trajectory` (every 10th sample).
    """
    free = dict(theta_min=0.01, theta_max=100.0)
    variants = {
        "plain gradient, γ = 200": dict(gamma=200.0, dead_zone=0.0, **free),
        "plain gradient, γ = 20": dict(dead_zone=0.0, **free),
        "projection only, γ = 200": dict(gamma=200.0, dead_zone=0.0),
        "dead zone 1 mm/s + projection": dict(dead_zone=1e-3),
        "default: dead zone + projection": {},
    }
    rows, trajectories = [], {}
    for name, kw in variants.items():
        ctrl = _adaptive(**kw)
        run = simulate(ctrl, Step(step), duration, sample_rate,
                       sensing=Sensing.kalman(encoder_phase=phase))
        rows.append(dict(variant=name, theta_c=ctrl.theta_c, theta_v=ctrl.theta_v,
                         ss_error_pct=metrics.steady_state_error(run)["percent"]))
        trajectories[name] = scale_trajectory(ctrl, run).iloc[::10].reset_index(drop=True)
    return pd.DataFrame(rows), trajectories


# -- optimal control with compensation --------------------------------------------------------

def optimal_comparison(scales: Sequence[float] = (0.8, 1.0, 1.2), phase: float = 0.5,
                       integral: float = 1e6) -> pd.DataFrame:
    """C-O-A-L at the rule gains, the LQR and the LQI (both with its observer) under mismatch.

    All at 3 kHz on the quantised apparatus with the Kalman observer; the C-O-A-L and the
    LQR have the same gains (the LQR of :func:`~frictionlib.design.rule_weights` at
    −10 ± 10i); the LQI adds the integral weight ``integral`` [1/(m·s)²]. The tasks are
    the thesis's: the 1 cm step (steady-state error after 5 s) and 0.1 sin t (max tracking
    error after 2 s).

    Returns
    -------
    pandas.DataFrame
        scale, controller, ``ss_error_pct`` (1 cm step), ``max_tracking_error_m`` (sine).
    """
    makers = {
        "C-O-A-L (rule gains)": lambda: controller("COAL", k1=400.0, k2=40.0, k=1e-3),
        "LQR + observer": lambda: LQI.from_poles(-10 + 10j),
        "LQI + observer": lambda: LQI.from_poles(-10 + 10j, integral=integral),
    }
    sens = Sensing.kalman(encoder_phase=phase)
    rows = []
    for scale in scales:
        plant = LuGre().scaled(scale)
        for name, make in makers.items():
            step = simulate(make(), Step(0.01), 5.0, 3000.0, sensing=sens, friction=LuGre(),
                            plant_friction=plant)
            sine = simulate(make(), Sine(0.1, 1.0), 12.566, 3000.0, sensing=sens,
                            friction=LuGre(), plant_friction=plant)
            rows.append(dict(scale=scale, controller=name,
                             ss_error_pct=abs(metrics.steady_state_error(step)["percent"]),
                             max_tracking_error_m=metrics.tracking_error(
                                 sine, start=th.TRACKING_START)["max"]))
    return pd.DataFrame(rows)


# -- the cached search ------------------------------------------------------------------------

#: Where :func:`cached_reconciliation` reads the search's result (written by
#: ``benchmarks/reconcile.py``): package data, so that an installed library has it too.
RECONCILIATION_FILE = "reconciliation.json"


def reconciliation_payload(checks: pd.DataFrame, settings: Sequence[ApparatusSetting],
                           phases: Sequence[float], seconds: float) -> dict[str, Any]:
    """What ``benchmarks/reconcile.py`` stores: the settings, the phases, the checks, the time."""
    return dict(phases=[float(p) for p in phases],
                settings=[dataclasses.asdict(s) for s in settings],
                cpu_seconds=float(seconds),
                checks=json_records(checks))


def json_records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """Rows as JSON-safe dicts (NaN → None)."""
    return [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            for r in frame.to_dict(orient="records")]


def cached_reconciliation(path: str | None = None) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The stored search (:func:`reconcile` over :data:`SEARCH`): (checks, its metadata).

    ``path``: a JSON file of :func:`reconciliation_payload`; default the package's
    ``data/reconciliation.json``. ValueError if the file's settings are not :data:`SEARCH`
    (the cache is stale: run ``python benchmarks/reconcile.py``).
    """
    import json
    from importlib import resources

    if path is None:
        with resources.files("frictionlib").joinpath("data", RECONCILIATION_FILE).open() as fh:
            payload = json.load(fh)
    else:
        with open(path, encoding="utf-8") as fh:
            payload = json.load(fh)
    stored = [ApparatusSetting(**s) for s in payload["settings"]]
    if tuple(stored) != SEARCH:
        raise ValueError("cached_reconciliation: the stored settings are not SEARCH's; the "
                         "cache is stale: run `python benchmarks/reconcile.py`")
    checks = pd.DataFrame(payload["checks"])
    checks["value"] = checks["value"].astype(float)
    checks["target"] = checks["target"].astype(float)
    meta = {k: v for k, v in payload.items() if k != "checks"}
    return checks, meta
