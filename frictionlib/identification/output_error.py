"""Output error: a LuGre model from records, with intervals that survive misfit (:func:`identify`).

:func:`identify` runs three stages (thesis ch. 5 and beyond), each a named step here:

1. :func:`glide_stage` — steady glides (eq. 5.8, ERRATA E1) for F_C and σ2;
2. :func:`idim_stage` — the inverse dynamic model (IDIM-LS) for the mass, and F_C, σ2
   where there were no glides; :func:`complete_start` adds σ0, σ1, F_S, v_s by the
   thesis's rules (§5.3), the input delay, and the search bounds;
3. output error — :class:`OutputErrorProblem` (the records replayed on the model, many
   parameter vectors at once through :func:`frictionlib.simulate_batch`), :func:`search`
   (seeded starts of :func:`refine`, trust-region least squares whose Jacobian columns are
   one batch, :func:`~frictionlib.identification.levenberg.forward_jacobians`),
   :func:`polish_substep`
   (the integrator's accuracy at the optimum), :func:`jacobian`; then the nominal and the
   robust uncertainty (:mod:`~frictionlib.identification.uncertainty`,
   :mod:`~frictionlib.identification.bootstrap`), what the record excites
   (:mod:`~frictionlib.identification.excitation`), the misfit check and
   :func:`summarise` (the fit on each record, the starts).

SI units throughout: m, m/s, N, V, kg, s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import optimize

from .. import text
from ..params import Cart, DirectionalLuGre, LuGre, validate_number
from ..plant import DEFAULT_MAX_SUBSTEP
from ..records import Record, encoder_step
from ._numerics import blas_threads
from .bootstrap import Bootstrap, bootstrap
from .excitation import SLIDING_TRAVEL, Excitation, excitation
from .glides import (
    DirectionalSteadyStateFit,
    SteadyStateFit,
    find_glides,
    fit_steady_state,
    fit_steady_state_directional,
)
from .idim import idim_records
from .levenberg import StartResult, forward_jacobians
from .parameters import (
    PRESLIDING_GUESS,
    STRIBECK_VELOCITY_RANGE,
    ParameterSpace,
    base_name,
    build_model,
    parameter_label,
    parameter_names,
)
from .replay import (
    INPUT_HOLDS,
    ControllerFactory,
    FitMetrics,
    Replay,
    fit_metrics,
    position_error,
    replay_batch,
    simulate_record,
    validate_model,
)
from .together import run_together
from .uncertainty import (
    ROBUST_LOSS,
    ROBUST_WEIGHT,
    SCORE_BATCHES,
    VERDICTS,
    Misfit,
    check_against_glides,
    covariance,
    excitation_verdicts,
    parameter_rows,
)

__all__ = ["Identification", "identify", "glide_stage", "idim_stage", "complete_start",
           "OutputErrorProblem", "refine", "search", "polish_substep", "jacobian", "summarise",
           "DELAY_RANGE"]

GlideFit = SteadyStateFit | DirectionalSteadyStateFit

#: Range of the fitted input delay, in sample periods: open loop from two periods early (the
#: force leads the time stamps: an input logged after it was applied, or a continuous
#: input replayed as held) to twenty late; closed loop from 0 (a loop cannot lead itself).
DELAY_RANGE: tuple[float, float] = (-2.0, 20.0)


def _interval(low: float, high: float, num: Callable[[float], str]) -> str:
    """An interval's text: :func:`frictionlib.text.interval_text` (never "[2, 2]") when both
    ends are numbers, else each end as ``num`` words it ("unbounded")."""
    if text.is_missing(low) or text.is_missing(high):
        return f"[{num(low)}, {num(high)}]"
    return text.interval_text(low, high)


@dataclass(frozen=True)
class Identification:
    """Result of :func:`identify`: a LuGre model, its uncertainty, and what the data cannot say.

    Attributes
    ----------
    friction : LuGre or DirectionalLuGre
        The identified friction, usable by :func:`frictionlib.simulate`.
    cart : Cart
        Identified mass [kg] and the records' force constant [N/V].
    offset : float
        Constant force opposing the drive [N] (0 unless fitted).
    parameters : pandas.DataFrame
        One row per parameter (index: names of :func:`parameter_names`, the input delay
        last): ``label``, ``estimate``; the **robust** ``se``, ``lower``, ``upper`` (95 %
        interval) and ``rel_se`` (the verdicts use these): per parameter the larger of the
        correlated-residual sandwich ``se_correlated`` and the bootstrap of re-fits
        ``se_bootstrap``; the **nominal** Gauss–Newton ``se_white``, ``lower_nominal``,
        ``upper_nominal`` (s²(JᵀJ)⁻¹, white residuals); ``verdict`` (one of
        :data:`VERDICTS`, or ``"fixed"``) and ``why``. Numbers only; :meth:`table` turns
        them into sentences, :meth:`intervals` picks one kind.
    correlation : pandas.DataFrame
        Correlation matrix of the fitted parameters (of the bootstrap's re-fits, else of
        the sandwich); every entry in [−1, 1], NaN where a parameter is unbounded.
    singular_values : ndarray
        Singular values of the Jacobian with columns scaled to unit norm,
        relative to the largest (near-zero ones: combinations of parameters
        the record cannot tell apart).
    fits : pandas.DataFrame
        :class:`FitMetrics` rows on each estimation record.
    starts : pandas.DataFrame
        Every start of the output-error search: its final cost, RMS error, evaluations,
        how it stopped and its parameter values (the spread over starts).
    glides : SteadyStateFit, DirectionalSteadyStateFit or None
        Stage (i).
    idim : dict or None
        Stage (ii): ``estimates``, ``se``, ``records``, ``condition_number``.
    notes : tuple of str
        What each stage did or skipped, and why.
    settings : dict
        The options of the call.
    records : tuple of Record
        The estimation records (with the encoder count used).
    controller : callable or None
        The closed loop's controller factory.
    residuals : tuple of ndarray
        Output-error residuals (simulated − measured position [m]) per record at the optimum.
    jacobian : ndarray or None
        Jacobian of the stacked residuals w.r.t. the internal coordinates (logs,
        F_S/F_C − 1, the offset, the delay).
    misfit : Misfit or None
        The residual against the encoder's quantisation noise (always computed).
    excitation : tuple of Excitation
        What each record excites (:func:`~frictionlib.identification.excitation`).
    bootstrap : Bootstrap or None
        The re-fits behind the robust intervals (None with ``bootstrap=0``).
    """

    friction: LuGre | DirectionalLuGre
    cart: Cart
    offset: float
    parameters: pd.DataFrame
    correlation: pd.DataFrame
    singular_values: np.ndarray
    fits: pd.DataFrame
    starts: pd.DataFrame
    glides: GlideFit | None
    idim: dict[str, Any] | None
    notes: tuple[str, ...]
    settings: dict[str, Any]
    records: tuple[Record, ...] = ()
    controller: ControllerFactory | None = None
    residuals: tuple[np.ndarray, ...] = ()
    jacobian: np.ndarray | None = None
    misfit: Misfit | None = None
    excitation: tuple[Excitation, ...] = ()
    bootstrap: Bootstrap | None = None

    @property
    def delay(self) -> float:
        """The input delay [s] (fitted or held)."""
        return float(self.parameters.loc["delay", "estimate"])

    @property
    def input_hold(self) -> str:
        """The input convention of the fit (:data:`~frictionlib.identification.INPUT_HOLDS`)."""
        return str(self.settings.get("input_hold", "zoh"))

    def intervals(self, kind: str = "robust") -> pd.DataFrame:
        """``estimate``, ``lower``, ``upper`` [SI] and ``verdict`` of every parameter: the
        robust 95 % intervals (the verdicts') or the nominal Gauss–Newton ones
        (``kind="nominal"``)."""
        if kind not in ("robust", "nominal"):
            raise ValueError(f"intervals: kind = {kind!r}; allowed: 'robust', 'nominal'")
        P = self.parameters
        lo, hi = ("lower", "upper") if kind == "robust" else ("lower_nominal", "upper_nominal")
        return pd.DataFrame({"estimate": P.estimate, "lower": P[lo], "upper": P[hi],
                             "verdict": P.verdict})

    def table(self) -> pd.DataFrame:
        """The parameter table as text: estimate, robust ± and 95 % interval, the nominal
        interval, and the verdict.

        A parameter the record does not determine gets a sentence instead of
        numbers that would claim something (never ``inf`` or ``nan``).
        """
        rows = []
        for _, p in self.parameters.iterrows():
            def num(v: float, fmt: str = ".4g") -> str:
                return text.fmt_number(v, fmt, missing="unbounded")
            if p.verdict == "fixed":
                est, se, ci, nominal = num(p.estimate, ".5g"), "—", "—", "—"
                verdict = "fixed at the given value, not fitted"
            elif p.verdict == VERDICTS[2]:
                # The number is the search's last value, not a measurement: say so.
                est, se, ci, nominal = f"({num(p.estimate, '.3g')})", "—", "—", "—"
                verdict = f"{p.verdict} ({p.why})"
            else:
                est, se = num(p.estimate, ".5g"), f"± {num(p.se, '.2g')}"
                ci = _interval(p.lower, p.upper, num)
                nominal = _interval(p.lower_nominal, p.upper_nominal, num)
                verdict = p.verdict + (f" ({p.why})" if p.why else "")
            rows.append({"parameter": p.label, "estimate": est, "standard error": se,
                         "95 % interval": ci, "nominal 95 % interval": nominal,
                         "verdict": verdict})
        return pd.DataFrame(rows).set_index("parameter")

    def report(self, validation: Sequence[FitMetrics] | None = None) -> str:
        """Text report: the parameter table, the misfit check, the excitation, the fit on
        each record, the notes.

        Parameters
        ----------
        validation : sequence of FitMetrics, optional
            Also printed, under "validation".
        """
        def metrics_text(frame: pd.DataFrame) -> str:
            return text.frame_text(frame).to_string()

        how = ("held samples (zero-order hold)" if self.input_hold == "zoh"
               else "linear between samples")
        lines = [f"Identified model (LuGre, eqs. 4.1–4.3; input replayed as {how}"
                 "): estimates, robust standard errors and 95 % intervals (the verdicts use "
                 "these), the nominal Gauss–Newton intervals beside them", "",
                 self.table().to_string(), ""]
        if self.misfit is not None:
            lines += [self.misfit.sentence(), ""]
        for e in self.excitation:
            lines += [f"What {e.record} excites:", e.table().to_string(), ""]
        lines += ["Fit on the estimation record(s) (simulated vs measured position):",
                  metrics_text(self.fits)]
        if validation:
            frame = pd.DataFrame([m.as_row() for m in validation]).set_index("record")
            lines += ["", "Validation (simulated vs measured position):", metrics_text(frame)]
        lines += ["", "Notes:"] + [f"- {n}" for n in self.notes]
        return "\n".join(lines)

    def _replay(self) -> dict[str, Any]:
        return dict(offset=self.offset, controller=self.controller,
                    max_substep=self.settings.get("validation_substep"),
                    input_hold=self.input_hold, delay=self.delay)

    def validate(self, record: Record) -> FitMetrics:
        """:class:`FitMetrics` of the identified model on another record (same experiment kind)."""
        return validate_model(self.friction, self.cart, record, **self._replay())

    def simulate(self, record: Record) -> pd.DataFrame:
        """``t``, measured ``x`` and simulated ``x_sim`` [m] of a record (offset as in validate)."""
        x_sim = simulate_record(record, self.friction, self.cart, **self._replay())
        e = position_error(record, x_sim, self.controller is not None)
        return pd.DataFrame({"t": record.t, "x": record.x, "x_sim": record.x + e})


# -- stages (i) and (ii): the starting values ---------------------------------------------------

def glide_stage(records: Sequence[Record], directional: bool, glides: Any, vs0: float,
                notes: list[str]) -> tuple[dict[str, float], GlideFit | None]:
    """Stage (i): F_C and σ2 from steady glides (eq. 5.8), given or found in the records.

    Parameters
    ----------
    records : sequence of Record
    directional : bool
        Fit each direction separately when both have at least 4 glides.
    glides : pandas.DataFrame, mapping or None
        Columns ``v_ss`` [m/s] and ``F_ss`` [N]; None: :func:`find_glides` on each record.
    vs0 : float
        Stribeck velocity of the regressor [m/s].
    notes : list of str
        What the stage did is appended.

    Returns
    -------
    (dict, SteadyStateFit or DirectionalSteadyStateFit or None)
        Starting values by parameter name, and the glide fit (None without one).
    """
    start: dict[str, float] = {}
    if glides is None:
        found = [find_glides(r) for r in records]
        table = pd.concat(found, ignore_index=True) if found else pd.DataFrame()
        origin = "found in the record(s)"
    else:
        table = pd.DataFrame(glides) if not isinstance(glides, pd.DataFrame) else glides
        origin = "given"
        for col in ("v_ss", "F_ss"):
            if col not in table:
                raise ValueError(f"identify: glides must have columns v_ss [m/s] and F_ss [N]; "
                                 f"{col!r} is missing (has {', '.join(map(str, table.columns))})")
    n_glides = len(table)
    if n_glides:
        v, F = table["v_ss"].to_numpy(float), table["F_ss"].to_numpy(float)
    glide_fit: GlideFit | None = None
    try:
        if directional and n_glides and min((v > 0).sum(), (v < 0).sum()) >= 4:
            glide_fit = fit_steady_state_directional(v, F, vs0)
            for s, side in (("pos", glide_fit.positive), ("neg", glide_fit.negative)):
                start[f"Fc_{s}"], start[f"sigma2_{s}"] = side.Fc, side.sigma2
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) per direction at "
                         f"v_s = {text.fmt_number(vs0, 'g')} m/s gives F_C and σ2 for each sign")
        elif n_glides >= 4:
            glide_fit = fit_steady_state(v, F, vs0)
            start["Fc"], start["sigma2"] = glide_fit.Fc, glide_fit.sigma2
            both = " (one model for both directions: fewer than 4 glides of each sign)"
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) at v_s = "
                         f"{text.fmt_number(vs0, 'g')} m/s gives F_C and σ2"
                         + (both if directional else ""))
        else:
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) needs at least 4, "
                         "so F_C and σ2 start from the inverse dynamic model")
    except ValueError as exc:
        notes.append(f"(i) steady glides: the least squares of eq. (5.8) failed ({exc}); "
                     "F_C and σ2 start from the inverse dynamic model")
        glide_fit = None
    return start, glide_fit


def idim_stage(records: Sequence[Record], directional: bool, offset: bool,
               idim_cutoff_hz: float, start: dict[str, float],
               notes: list[str]) -> dict[str, Any]:
    """Stage (ii): the mass by IDIM-LS, and F_C, σ2 (and the offset) where stage (i) gave none.

    ``start`` is completed in place (an F_C or σ2 that comes out ≤ 0 starts at a small
    positive value instead, said in ``notes``).

    Returns
    -------
    dict
        ``estimates``, ``se`` (by IDIM parameter name), ``records`` (names used) and
        ``condition_number``.

    Raises
    ------
    ValueError
        If every record is too short for the IDIM, or the mass comes out ≤ 0.
    """
    idim = idim_records(records, directional, idim_cutoff_hz)
    if idim is None:
        raise ValueError("identify: every record is too short for the inverse dynamic model "
                         "(stage ii); give longer records")
    est = idim.estimates
    notes.append(f"(ii) inverse dynamic model (IDIM-LS, {text.fmt_number(idim_cutoff_hz, 'g')} "
                 f"Hz zero-phase Butterworth, parallel filtering) on {', '.join(idim.records)}: "
                 f"M = {text.fmt_number(est['M'], '.4g')} kg (condition number "
                 f"{text.fmt_number(idim.condition_number, '.3g')})")
    if not est["M"] > 0:
        raise ValueError(f"identify: the inverse dynamic model gives a mass M = "
                         f"{text.fmt_number(est['M'], '.4g')} kg ≤ 0; the records do not excite "
                         "the inertia (no accelerations)")
    start["m"] = est["M"]
    pairs = ((("pos", "Fv_pos", "Fc_pos"), ("neg", "Fv_neg", "Fc_neg")) if directional
             else (("", "Fv", "Fc"),))
    for s, fv, fc in pairs:
        fc_name, s2_name = (f"Fc_{s}", f"sigma2_{s}") if s else ("Fc", "sigma2")
        if fc_name not in start:
            start[fc_name] = est[fc]
            start[s2_name] = est[fv]
    if offset:
        start["offset"] = est.get("offset", 0.0)
    for name in list(start):
        base = base_name(name)
        if base in ("Fc", "sigma2") and not start[name] > 0:
            scale = max(abs(float(start[k])) for k in start if base_name(k) == "Fc") or 1.0
            floor = 0.05 * scale if base == "Fc" else 0.01 * scale / 0.1
            notes.append(f"(ii) {parameter_label(name)} came out "
                         f"{text.fmt_number(start[name], '.3g')} ≤ 0; the search starts at "
                         f"{text.fmt_number(floor, '.3g')} instead")
            start[name] = floor
    return {"estimates": est, "se": idim.se, "records": idim.records,
            "condition_number": idim.condition_number}


def _search_bounds(name: str, v0: float, fc_max: float, crit: float,
                   dt: float, closed: bool) -> tuple[float, float]:
    """Bounds of one parameter in its coordinate (logs of positive ones) around its start v0."""
    base = base_name(name)
    if base == "Fs":
        return (0.0, 3.0)                           # F_C ≤ F_S ≤ 4 F_C
    if base == "offset":
        return (-10.0 * fc_max, 10.0 * fc_max)
    if base == "delay":
        return (0.0 if closed else DELAY_RANGE[0] * dt, DELAY_RANGE[1] * dt)
    if base == "m":
        b = (v0 / 5, v0 * 5)
    elif base == "sigma0":
        b = (fc_max / 1e-3, fc_max / 1e-8)          # presliding range from 1 mm down to 10 nm
    elif base == "sigma1":
        b = (1e-4 * crit, 100.0 * crit)
    elif base in ("sigma2", "Fc"):
        b = (v0 / 10, v0 * 10)
    else:                                            # vs
        b = STRIBECK_VELOCITY_RANGE
    return (math.log(b[0]), math.log(b[1]))


def complete_start(start: dict[str, float], names: Sequence[str], vs0: float, *,
                   dt: float = 1e-3, closed: bool = False
                   ) -> tuple[dict[str, float], dict[str, tuple[float, float]],
                              dict[str, float]]:
    """Starting σ0, σ1, F_S, v_s from the thesis's rules (§5.3), the delay, and the search's
    bounds and finite-difference steps.

    F_S starts 10 % above F_C, v_s at ``vs0``, σ0 at a presliding range of
    :data:`~frictionlib.identification.parameters.PRESLIDING_GUESS`, σ1 by eqs.
    (5.14)–(5.15) with ξ = 0.5 (ERRATA E6), at least 1 % of critical damping; the delay at
    0 within :data:`DELAY_RANGE` sample periods ``dt`` [s].

    Returns
    -------
    (dict, dict, dict)
        The completed start (``start`` itself), name → bounds in the coordinate, and
        name → finite-difference step in the coordinate.
    """
    sides = [n.split("_", 1)[1] for n in names if n.startswith("Fc_")] or [""]

    def key(p: str, s: str) -> str:
        return f"{p}_{s}" if s else p

    fc_max = max(start[key("Fc", s)] for s in sides)
    for s in sides:
        start.setdefault(key("Fs", s), 1.1 * start[key("Fc", s)])
        start.setdefault(key("vs", s), vs0)
    fs_max = max(start[key("Fs", s)] for s in sides)
    s2_mean = float(np.mean([start[key("sigma2", s)] for s in sides]))
    start.setdefault("sigma0", fs_max / PRESLIDING_GUESS)
    crit = 2.0 * math.sqrt(start["sigma0"] * start["m"])
    start.setdefault("sigma1", max(0.5 * crit - s2_mean, 0.01 * crit))
    if "delay" in names:
        start.setdefault("delay", 0.0)
    bounds = {name: _search_bounds(name, start[name], fc_max, crit, dt, closed)
              for name in names}
    # A fiftieth of a sample for the delay, 10⁻³ F_C for the offset, 10⁻³ in the others.
    steps = {name: 0.02 * dt if name == "delay" else 1e-3 * fc_max if name == "offset"
             else 1e-3 for name in names}
    return start, bounds, steps


# -- stage (iii): output error --------------------------------------------------------------------

class OutputErrorProblem:
    """The records replayed on the model of many parameter vectors at once: the search's residuals.

    Parameters
    ----------
    records : sequence of Record
    space : ParameterSpace
        Internal coordinates θ ↔ parameter values.
    directional, stribeck : bool
        The model structure (see :func:`identify`).
    delta : float
        Stribeck exponent.
    vs0 : float
        v_s [m/s] kept when ``stribeck`` is False.
    controller : callable or None
        ``controller(record)`` for closed-loop records.
    u_max : float
        Voltage limit of the identified cart [V].
    input_hold : {"zoh", "linear"}
        How the logged input is replayed (open loop).
    executor : optional
        Passed on to :func:`frictionlib.simulate_batch`.
    """

    def __init__(self, records: Sequence[Record], space: ParameterSpace, *, directional: bool,
                 stribeck: bool, delta: float, vs0: float,
                 controller: ControllerFactory | None, u_max: float, input_hold: str = "zoh",
                 executor: Any = None) -> None:
        self.records = tuple(records)
        self.space = space
        self.directional, self.stribeck, self.delta, self.vs0 = directional, stribeck, delta, vs0
        self.controller = controller
        self.closed = controller is not None
        self.K = records[0].input_gain
        self.u_max = u_max
        self.input_hold, self.executor = input_hold, executor
        self.blocks: list[slice] = []
        pos = 0
        for r in self.records:
            self.blocks.append(slice(pos, pos + r.n))
            pos += r.n
        self.n_total = pos
        self.x_span = max(float(np.ptp(r.x)) for r in self.records)
        #: Residual evaluations so far (one per record and parameter vector).
        self.evaluations = 0

    def model(self, values: dict[str, float]) -> tuple[LuGre | DirectionalLuGre, Cart, float]:
        """(friction, cart, offset [N]) of a dict of parameter values."""
        if not self.stribeck:
            # No Stribeck drop: F_S = F_C (v_s then changes nothing; the first guess is kept).
            for s in ("_pos", "_neg") if self.directional else ("",):
                values = {**values, f"Fs{s}": values[f"Fc{s}"], f"vs{s}": self.vs0}
        fr = build_model(values, self.directional, self.delta)
        return fr, Cart(m=values["m"], K=self.K, u_max=self.u_max), values.get("offset", 0.0)

    def lower(self) -> np.ndarray:
        """Lower bounds of θ."""
        return self.space.lower()

    def upper(self) -> np.ndarray:
        """Upper bounds of θ."""
        return self.space.upper()

    def simulate(self, thetas: np.ndarray, substep: float,
                 extras: Sequence[Sequence[np.ndarray | None]] | None = None, *,
                 executor: Any = None) -> list[list[np.ndarray | None]]:
        """Simulated positions [m] per θ (rows of ``thetas``), per record; None if diverged.

        ``extras[i][j]``: an unlogged force [N] per sample added on record j for θ i.
        ``executor``: where this batch runs (None: the problem's ``executor``).
        """
        executor = self.executor if executor is None else executor
        thetas = np.atleast_2d(thetas)
        cases_by_record: list[list[Replay]] = [[] for _ in self.records]
        for i, theta in enumerate(thetas):
            values = self.space.values(theta)
            fr, cart, off = self.model(values)
            for j in range(len(self.records)):
                extra = None if extras is None else extras[i][j]
                cases_by_record[j].append(Replay(fr, cart.m, float(off),
                                                 float(values.get("delay", 0.0)), extra))
        per_record = [replay_batch(r, cases, input_hold=self.input_hold,
                                   controller=self.controller,
                                   cart=Cart(K=self.K, u_max=self.u_max), max_substep=substep,
                                   executor=executor)
                      for r, cases in zip(self.records, cases_by_record)]
        self.evaluations += len(thetas) * len(self.records)
        return [[per_record[j][i] for j in range(len(self.records))] for i in range(len(thetas))]

    def residuals_many(self, thetas: np.ndarray, substep: float) -> np.ndarray:
        """Simulated − measured position [m] of every record, stacked, one row per θ."""
        runs = self.simulate(thetas, substep)
        out = np.empty((len(runs), self.n_total))
        for i, run in enumerate(runs):
            for r, sl, x in zip(self.records, self.blocks, run):
                # diverged: a large, finite penalty
                out[i, sl] = 10.0 * self.x_span if x is None else position_error(r, x,
                                                                                 self.closed)
        return out

    def residuals(self, theta: np.ndarray, substep: float) -> np.ndarray:
        """Simulated − measured position [m] of every record, stacked, at θ."""
        return self.residuals_many(theta[None, :], substep)[0]

    def rms(self, cost: float) -> float:
        """RMS residual [m] of a least-squares cost ½‖r‖²."""
        return math.sqrt(2 * cost / self.n_total)


def _pseudo_residuals(loss: str, f_scale: float | None) -> Callable[[np.ndarray], np.ndarray]:
    """r ↦ f sgn(r) √ρ((r/f)²): their squared norm is 2 Σ ρ, the robust loss's cost."""
    if loss == "linear":
        return lambda r: r
    rho, f = ROBUST_LOSS[loss], float(f_scale or 1.0)
    return lambda r: f * np.sign(r) * np.sqrt(rho((r / f) ** 2))


_STATUS = {0: "iteration limit", 1: "converged (gradient)", 2: "converged (cost)",
           3: "converged (step)", 4: "converged (cost and step)"}


def refine(problem: OutputErrorProblem, theta0: np.ndarray, *, substep: float,
           loss: str = "linear", f_scale: float | None = None, max_nfev: int = 90,
           report: Callable[[int, float], Any] | None = None,
           evaluate: Callable[[np.ndarray], np.ndarray] | None = None) -> StartResult:
    """One trust-region reflective least squares (``scipy.optimize.least_squares``) from θ0,
    its Jacobian's columns simulated in one batch.

    Forward differences with each coordinate's step
    (:meth:`~frictionlib.identification.parameters.ParameterSpace.steps`, backwards at an
    upper bound), all p columns one :func:`frictionlib.simulate_batch`
    (:func:`~frictionlib.identification.levenberg.forward_jacobians`); ``x_scale="jac"``,
    ``ftol = xtol = 10⁻⁵``, the bounds of the search, the robust ``loss``.

    Parameters
    ----------
    evaluate : callable, optional
        ``evaluate(thetas)`` → residual rows [m]; default the problem's
        (:meth:`OutputErrorProblem.residuals_many` at ``substep``). :func:`search` passes
        one that batches the evaluations of all starts
        (:func:`~frictionlib.identification.together.run_together`).

    Returns
    -------
    StartResult
    """
    lo, hi, steps = problem.space.lower(), problem.space.upper(), problem.space.steps()
    many = evaluate or (lambda th: problem.residuals_many(th, substep))
    cache: dict[bytes, np.ndarray] = {}
    calls = [0]

    def fun(theta: np.ndarray) -> np.ndarray:
        r = many(theta[None, :])[0]
        cache.clear()
        cache[theta.tobytes()] = r
        return r

    def jac(theta: np.ndarray) -> np.ndarray:
        r = cache.get(theta.tobytes())
        if r is None:
            r = many(theta[None, :])[0]
        calls[0] += 1
        if report is not None:
            report(calls[0], float(np.sqrt(np.mean(r**2))))
        return forward_jacobians(many, theta[None, :], r[None, :], lo, hi, steps)[0]

    sol = optimize.least_squares(fun, np.clip(theta0, lo, hi), jac=jac, bounds=(lo, hi),
                                 x_scale="jac", loss=loss, f_scale=f_scale or 1.0,
                                 ftol=1e-5, xtol=1e-5, max_nfev=max_nfev)
    return StartResult(x=np.asarray(sol.x), fun=np.asarray(sol.fun), cost=float(sol.cost),
                       nfev=int(sol.nfev + (sol.njev or 0) * steps.size),
                       iterations=int(sol.njev or 0), status=_STATUS.get(sol.status, "stopped"))


def search(problem: OutputErrorProblem, theta0: np.ndarray, *, starts: int, seed: int,
           substep: float, loss: str = "linear", f_scale: float | None = None,
           max_iter: int = 30, progress: Callable[[str], Any] | None = None
           ) -> list[StartResult]:
    """``starts`` runs of :func:`refine`: from θ0, then seeded perturbations — side by side.

    The perturbations are uniform, ±0.3 in the log of m, F_C and σ2, ±0.25 in F_S/F_C − 1,
    ±1 in the other logs (σ0, σ1, v_s: decades apart), ±0.2 N for the offset and ±half a
    sample for the delay, clipped to the bounds. The starts run together
    (:func:`~frictionlib.identification.together.run_together`): each round's evaluations
    of every start still running — a residual vector, or a Jacobian's p columns — are one
    batch of simulations on all cores; each start's path is the one it takes alone.
    ``max_iter`` rounds allow ``3 max_iter`` residual evaluations per start.

    Returns
    -------
    list of StartResult
        One per start, in order.
    """
    space = problem.space
    lo, hi = space.lower(), space.upper()
    rng = np.random.default_rng(seed)
    dt = 1.0 / min(r.sample_rate for r in problem.records)
    spread = np.array([0.3 if base_name(c.name) in ("m", "Fc", "sigma2") else
                       0.25 if c.kind == "ratio" else 1.0 if c.kind == "log" else
                       0.5 * dt if c.name == "delay" else 0.2 for c in space.coords])
    points = [theta0]
    for _ in range(1, starts):
        points.append(np.clip(theta0 + rng.uniform(-1, 1, theta0.size) * spread, lo, hi))

    def one(i: int, point: np.ndarray) -> Callable[..., StartResult]:
        def run(evaluate: Callable[[np.ndarray], np.ndarray],
                say: Callable[[str], Any]) -> StartResult:
            def report(k: int, rms: float) -> None:
                say(f"output error: start {i + 1} of {len(points)}, Jacobian {k}, RMS "
                    f"{text.fmt_number(1e6 * rms, '.4g')} µm")
            return refine(problem, point, substep=substep, loss=loss, f_scale=f_scale,
                          max_nfev=3 * max_iter, report=report, evaluate=evaluate)
        return run

    return run_together([one(i, p) for i, p in enumerate(points)],
                        lambda thetas: problem.residuals_many(thetas, substep),
                        progress=progress)


def polish_substep(problem: OutputErrorProblem, best: StartResult, max_substep: float,
                   notes: list[str], *, loss: str = "linear", f_scale: float | None = None
                   ) -> tuple[np.ndarray, float, float]:
    """Is the coarse sub-step of the search accurate enough at the optimum? Polish if not.

    The residual at the optimum is recomputed with the library's integrator
    (:data:`frictionlib.plant.DEFAULT_MAX_SUBSTEP`); if the two differ by more than a
    tenth of the residual, the optimum is polished (and the Jacobian taken) with the
    accurate integrator, so that integration error is not fitted as if it were a property
    of the friction.

    Returns
    -------
    (ndarray, float, float)
        θ, the sub-step for the Jacobian [s], the RMS residual there [m].
    """
    theta, substep = best.x, max_substep
    raw = problem.residuals(theta, max_substep)
    rms_best = float(np.sqrt(np.mean(raw**2)))
    if max_substep <= DEFAULT_MAX_SUBSTEP:
        return theta, substep, rms_best
    fine = problem.residuals(theta, DEFAULT_MAX_SUBSTEP)
    drift = float(np.sqrt(np.mean((fine - raw) ** 2)))
    ms, lib = (text.fmt_number(v * 1e3, ".3g") for v in (max_substep, DEFAULT_MAX_SUBSTEP))
    shown = (text.fmt_number(drift * 1e6, ".3g"), text.fmt_number(rms_best * 1e6, ".3g"))
    if drift > 0.1 * rms_best:
        substep = DEFAULT_MAX_SUBSTEP
        theta = refine(problem, theta, substep=substep, loss=loss, f_scale=f_scale,
                       max_nfev=30).x
        rms_best = float(np.sqrt(np.mean(problem.residuals(theta, substep) ** 2)))
        notes.append(f"(iii) the {ms} ms sub-step of the search differs from the library's "
                     f"{lib} ms by {shown[0]} µm RMS (residual {shown[1]} µm): optimum "
                     f"polished and standard errors taken at {lib} ms")
    else:
        notes.append(f"(iii) the {ms} ms sub-step of the search differs from the library's "
                     f"{lib} ms by {shown[0]} µm RMS, under a tenth of the residual "
                     f"({shown[1]} µm): kept")
    return theta, substep, rms_best


def jacobian(problem: OutputErrorProblem, theta: np.ndarray,
             substep: float) -> tuple[np.ndarray, np.ndarray]:
    """Residuals and their Jacobian at θ by central differences (one-sided at a bound), in
    one batch of 2p + 1 simulations per record.

    The step is each coordinate's (10⁻³ in a log: a 0.1 % change; a fiftieth of a sample
    for the delay).

    Returns
    -------
    (ndarray, ndarray)
        r [m], shape (n,), and J, shape (n, p).
    """
    lo, hi = problem.space.lower(), problem.space.upper()
    h = problem.space.steps()
    p = theta.size
    up = np.repeat(theta[None, :], p, axis=0)
    down = up.copy()
    idx = np.arange(p)
    up[idx, idx] = np.minimum(theta + h, hi)
    down[idx, idx] = np.maximum(theta - h, lo)
    values = problem.residuals_many(np.vstack([theta[None, :], up, down]), substep)
    r = values[0]
    width = up[idx, idx] - down[idx, idx]
    J = ((values[1:p + 1] - values[p + 1:]) / width[:, None]).T
    return r, J


def summarise(problem: OutputErrorProblem, results: Sequence[StartResult], best: StartResult,
              model: tuple[LuGre | DirectionalLuGre, Cart, float],
              delay: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The identified model's fit on each record and the table of the starts.

    Each record is simulated again with the library's integrator (0.1 ms), as
    :meth:`Identification.validate` does.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        :class:`FitMetrics` rows indexed by record; one row per start (``start``,
        ``cost``, ``RMS error [µm]``, ``evaluations``, ``stopped``, ``best`` and the
        parameter values).
    """
    friction, cart, off = model
    fits = []
    for r_ in problem.records:
        x_sim = simulate_record(r_, friction, cart, offset=off, controller=problem.controller,
                                input_hold=problem.input_hold, delay=delay)
        e = position_error(r_, x_sim, problem.closed)
        fits.append(fit_metrics(r_.x, r_.x + e, r_.name).as_row())
    start_rows = []
    for i, sol in enumerate(results):
        row: dict[str, Any] = {"start": i, "cost": float(sol.cost),
                               "RMS error [µm]": 1e6 * problem.rms(sol.cost),
                               "evaluations": int(sol.nfev), "stopped": sol.status,
                               "best": sol is best}
        row.update(problem.space.values(sol.x))
        start_rows.append(row)
    return pd.DataFrame(fits).set_index("record"), pd.DataFrame(start_rows)


# -- identify(): the checks ------------------------------------------------------------------------

def _check_records(records: Record | Sequence[Record],
                   controller: ControllerFactory | None) -> tuple[Record, ...]:
    """The records as a tuple, one input kind and one force constant, or ValueError."""
    if isinstance(records, Record):
        records = (records,)
    records = tuple(records)
    if not records or not all(isinstance(r, Record) for r in records):
        raise ValueError("identify: records must be a Record or a non-empty sequence of them")
    if controller is not None and not callable(controller):
        raise ValueError("identify: controller must be a callable record → controller")
    if open_u := [r.name for r in records if (r.u is None) != (records[0].u is None)]:
        raise ValueError(f"identify: records {open_u} give the input differently (voltage or "
                         "force) from the first; use one kind")
    Ks = {r.input_gain for r in records}
    if len(Ks) > 1:
        raise ValueError(f"identify: the records have different force constants {sorted(Ks)}")
    return records


def _check_fixed(fixed: dict[str, float] | None, names: Sequence[str]) -> dict[str, float]:
    """Validated held parameters: known names, positive values (any offset, delay), F_S with F_C."""
    out = dict(fixed or {})
    for name, value in out.items():
        if name not in names:
            raise ValueError(f"identify: fixed parameter {name!r} is not one of "
                             f"{', '.join(names)}")
        low = None if name in ("offset", "delay") else 0
        out[name] = validate_number("identify", f"fixed[{name!r}]", value, low=low,
                                    low_open=low is not None,
                                    allowed=f"{parameter_label(name)} must be > 0")
        if base_name(name) == "Fs" and name.replace("Fs", "Fc") not in out:
            raise ValueError(f"identify: fix {name} only together with "
                             f"{name.replace('Fs', 'Fc')} (F_S is fitted as F_S/F_C − 1)")
    return out


def _check_options(starts: int, loss: str, vs0: float, input_hold: str, bootstrap_: int,
                   refit_steps: int) -> float:
    """Validated starts, loss, input convention and bootstrap; ``vs0`` [m/s] within range."""
    for name, value, low in (("starts", starts, 1), ("bootstrap", bootstrap_, 0),
                             ("refit_steps", refit_steps, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"identify: {name} = {value!r} must be an integer >= {low}")
    if 0 < bootstrap_ < 10:
        raise ValueError(f"identify: bootstrap = {bootstrap_} replicates cannot estimate a "
                         "covariance; give 0 (none) or at least 10")
    if loss not in ROBUST_WEIGHT:
        raise ValueError(f"identify: loss = {loss!r}; allowed: {', '.join(ROBUST_WEIGHT)}")
    if input_hold not in INPUT_HOLDS:
        raise ValueError(f"identify: input_hold = {input_hold!r}; allowed: "
                         f"{', '.join(INPUT_HOLDS)} (samples held, or linear between them)")
    return validate_number("identify", "vs0", vs0, low=STRIBECK_VELOCITY_RANGE[0],
                           high=STRIBECK_VELOCITY_RANGE[1],
                           allowed=f"v_s must lie in {STRIBECK_VELOCITY_RANGE} m/s")


def _search_substep(max_substep: float | None, records: Sequence[Record]) -> float:
    """The search's integrator sub-step [s]: default the records' sample period, ≤ 0.5 ms."""
    if max_substep is None:
        max_substep = min(1.0 / min(r.sample_rate for r in records), 5e-4)
    max_substep = validate_number("identify", "max_substep", max_substep, low=0,
                                  low_open=True, allowed="must be > 0 s")
    return float(max_substep)


def _with_counts(records: Sequence[Record], resolution: float | None,
                 notes: list[str]) -> tuple[tuple[Record, ...], list[str]]:
    """Each record with its encoder count: given, the record's, or read from its data."""
    out, sources = [], []
    for r in records:
        if resolution is not None:
            r, source = r.with_resolution(resolution), "given"
        elif r.resolution is not None:
            source = "given"
        else:
            step = encoder_step(r.x)
            source = "read from the data" if step is not None else "none"
            if step is not None:
                r = r.with_resolution(step)
                notes.append(f"{r.name}: encoder count read from the data (the step of its "
                             f"position increments): "
                             f"{text.fmt_number(step * 1e6, '.4g')} µm")
            else:
                notes.append(f"{r.name}: the position is not quantised (no common step in its "
                             "increments): no encoder count, no quantisation noise floor")
        out.append(r)
        sources.append(source)
    return tuple(out), sources


def _check_excited(excitations: Sequence[Excitation], fixed: dict[str, float]) -> None:
    """A record set that never slides cannot say anything about sliding friction: refuse."""
    if any(e.sliding for e in excitations) or {"Fc", "sigma2"} <= set(fixed):
        return
    names = ", ".join(e.record for e in excitations)
    raise ValueError(f"identify: {names}: the position never moves more than "
                     f"{text.fmt_number(SLIDING_TRAVEL * 1e3, 'g')} mm in one direction, so "
                     "no record slides: "
                     "F_C, σ2 and the mass cannot be identified from it. Record a slide (a "
                     "ramp of the input through break-away), or fix F_C and σ2 (fixed=...) "
                     "to fit the presliding parameters alone")


def _f_scale(problem: OutputErrorProblem, theta0: np.ndarray, loss: str,
             f_scale: float | None, substep: float) -> float | None:
    """The robust loss's scale [m]: given, or 1.4826 × the median absolute deviation of the
    residuals at θ0 (the standard deviation of Gaussian residuals)."""
    if f_scale is not None or loss == "linear":
        return f_scale
    r0 = problem.residuals(theta0, substep)
    return max(1.4826 * float(np.median(np.abs(r0 - np.median(r0)))), 1e-12)


def _level_guess(problem: OutputErrorProblem, values: dict[str, float],
                 misfit: Misfit) -> float:
    """First guess [N RMS per sample] of the unlogged force that would leave this residual.

    A white force of RMS f per sample period δt on a cart damped by σ2 moves it like a
    random walk: about f √(δt T)/σ2 over a record of T seconds (the pilot batch corrects it).
    """
    floor = misfit.floor or 0.0
    excess = math.sqrt(max(misfit.rms**2 - floor**2, 0.0))
    damping = float(np.mean([v for k, v in values.items() if base_name(k) == "sigma2"]))
    r = problem.records[0]
    return excess * max(damping, 1e-6) * math.sqrt(3.0) / math.sqrt(r.duration / r.sample_rate)


def _robust(problem: OutputErrorProblem, theta: np.ndarray, J: np.ndarray, r: np.ndarray,
            substep: float, misfit: Misfit, replicates: int, refit_steps: int, seed: int,
            progress: Callable[[str], Any] | None, notes: list[str]) -> Bootstrap | None:
    """The bootstrap of re-fits behind the robust intervals (None with no replicates)."""
    if replicates == 0 or theta.size == 0:
        notes.append("robust intervals: the correlated-residual sandwich only (bootstrap=0)")
        return None
    values = problem.space.values(theta)
    boot = bootstrap(problem, theta, J, r, substep=substep,
                     counts=[rec.resolution for rec in problem.records],
                     level_guess=_level_guess(problem, values, misfit), replicates=replicates,
                     refit_steps=refit_steps, seed=seed, progress=progress)
    force = text.fmt_quantity(boot.disturbance, "N", ".3g")
    notes.append(f"robust intervals: per parameter the larger of the correlated-residual "
                 f"sandwich and a bootstrap of {boot.size} re-fits ({refit_steps} Gauss–Newton "
                 f"step(s) each, seed {seed}) of records generated from the fit with the "
                 f"misfit as an unlogged random force ({force} RMS per sample, its level "
                 f"drawn per re-fit with the uncertainty of "
                 f"{text.fmt_number(boot.level_dof, '.3g')} effective degrees of freedom) "
                 f"and the encoder's rounding; Student's t with {boot.size - 1} degrees of freedom")
    return boot


def _delay_note(rows: list[dict[str, Any]], hold: str, dt: float) -> str:
    """The input convention and the delay in words (milliseconds and sample periods)."""
    row = next(r for r in rows if r["name"] == "delay")
    ms = text.fmt_number(row["estimate"] * 1e3, ".3g")
    samples = text.fmt_number(row["estimate"] / dt, ".3g")
    how = ("held at the given value" if row["verdict"] == "fixed" else
           f"fitted, 95 % interval [{text.fmt_number(row['lower'] * 1e3, '.3g')}, "
           f"{text.fmt_number(row['upper'] * 1e3, '.3g')}] ms, {row['verdict']}")
    convention = ("each logged sample held until the next (zero-order hold)" if hold == "zoh"
                  else "linear from each logged sample to the next (first-order hold)")
    return (f"input replayed {convention}, {ms} ms ({samples} sample periods) late ({how}); a "
            "negative delay is a force that leads the logged time stamps")


# BLAS on one thread while identify runs (blas_threads is a context manager, so also a
# decorator): its small, frequent SVDs cost a tenth of the CPU time that way.
@blas_threads(1)
def identify(records: Record | Sequence[Record], *, directional: bool = False,
             glides: Any = None, offset: bool = False, fixed: dict[str, float] | None = None,
             starts: int = 3, seed: int = 0, loss: str = "linear",
             f_scale: float | None = None, controller: ControllerFactory | None = None,
             max_substep: float | None = None, vs0: float = 0.005,
             idim_cutoff_hz: float = 100.0, u_max: float | None = None, delta: float = 2.0,
             max_iter: int = 30, stribeck: bool = True, input_hold: str = "zoh",
             delay: float | None = None, resolution: float | None = None,
             bootstrap: int = 40, refit_steps: int = 2, executor: Any = None,
             progress: Callable[[str], Any] | None = None) -> Identification:
    """Identify a LuGre model from logged records, with nominal and robust intervals and verdicts.

    Three stages (thesis ch. 5 and beyond):

    (i) **steady glides** — the least squares of eq. (5.8) (ERRATA E1) on the
        glides given (``glides``) or found in the records
        (:func:`find_glides`), per direction if ``directional``: F_C, σ2;
    (ii) **inverse dynamic model** — IDIM least squares
        (:func:`idim_ls`'s recipe) on all records: the mass, and F_C, σ2
        where (i) had no glides;
    (iii) **output error** — every parameter (m, σ0, σ1, σ2, F_C, F_S, v_s,
        per direction if asked, an offset force if asked, and the input delay)
        refined by trust-region least squares (:func:`refine`) on the
        simulated-minus-measured position of each record: the record's input replayed on
        the model by ``input_hold`` and the delay (or its closed loop through
        :func:`frictionlib.simulate`), ``starts`` seeded starts, each Jacobian's columns
        one :func:`frictionlib.simulate_batch` on all cores, bounds, optional robust loss.
        Positive parameters are fitted in logs (their scales differ by decades), F_S as
        F_S/F_C − 1 ∈ [0, 3], the delay in seconds within :data:`DELAY_RANGE` samples.

    Uncertainty. The **nominal** intervals are Gauss–Newton's, ``s² (JᵀJ)⁻¹`` from the
    Jacobian J of the residuals at the optimum (central differences): they assume white
    residuals of equal variance. An output-error residual is nothing like that: an
    unlogged force, a timing error or the encoder's rounding, integrated twice by the
    cart, wanders for the whole record, and ``s² (JᵀJ)⁻¹`` then understates the error by
    an order of magnitude. The **robust** intervals, which the verdicts use, take per
    parameter the larger of two estimates: the correlated-residual sandwich
    ``(JᵀJ)⁻¹ Ω (JᵀJ)⁻¹`` (Ω by Newey–West out to each record's correlation length and
    by batch means over :data:`SCORE_BATCHES` stretches) and a bootstrap of ``bootstrap``
    re-fits of records generated from the fitted model with the misfit as an unlogged
    random force (:func:`~frictionlib.identification.bootstrap.bootstrap`: why the
    sandwich alone is not enough, and what the bootstrap assumes). Intervals: 95 %,
    multiplicative for the log-parameters, Student's t for the bootstrap.

    Misfit check (always): the residual RMS against the encoder's quantisation noise
    count/√12, the count given (``resolution`` or the records') or read from the data
    (:func:`~frictionlib.records.encoder_step`); above
    :data:`~frictionlib.identification.uncertainty.MISFIT_RATIO` a warning says what a
    large ratio means and what to try (:class:`Misfit`).

    Verdicts (:data:`IDENTIFIED_REL_SE`, :data:`WEAK_REL_SE`), from the robust relative
    standard error; "not identifiable from this record" also when the estimate sits at a
    search bound, when — for σ0 and σ1 — the presliding range F_S/σ0 is smaller than one
    encoder count or the record has no reversal within it that the encoder sees, for the
    friction of a direction the record never slides in (directional), and for F_S and
    v_s of a direction with no break-away from rest
    (:func:`~frictionlib.identification.excitation.excitation`: the diagnostics are in
    the report). F_C and σ2 are also checked against the steady glides of stage (i),
    independent data: beyond :data:`GLIDE_CONSISTENCY_Z` combined standard errors apart
    they are "weakly identified" with an interval spanning both estimates.

    Parameters
    ----------
    records : Record or sequence of Record
        Each starts at rest. Open-loop records replay their input; with
        ``controller`` they are closed-loop records.
    directional : bool
        Separate σ2, F_C, F_S, v_s for v > 0 and v < 0 (σ0, σ1 shared).
    glides : pandas.DataFrame, optional
        Steady glides with columns ``v_ss`` [m/s], ``F_ss`` [N]
        (e.g. :func:`frictionlib.datasets.load_glides`); default: look for
        them in the records.
    offset : bool
        Also fit a constant force opposing the drive [N] (IDIM's offset).
    fixed : dict, optional
        Parameter name → value (SI) held fixed, e.g. ``{"sigma0": 1e5}``;
        F_S only together with F_C.
    starts : int
        Number of output-error starts (≥ 1): the first from stages (i)–(ii),
        the others seeded random perturbations of it.
    seed : int
        Seed of the perturbations and of the bootstrap.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        Least-squares loss (scipy's definitions); robust ones down-weight outliers beyond
        ``f_scale`` [m] (default 1.4826 × the median absolute residual at the first start).
    controller : callable, optional
        ``controller(record)`` → a controller: the records are closed-loop
        and the loop is simulated (no offset profiling, absolute positions).
    max_substep : float, optional
        Integrator sub-step of the search [s]; default the record's sample
        period, at most 0.5 ms (the integrator is stable for any step; the optimum
        is checked, and polished if needed, with the library's 0.1 ms).
    vs0 : float
        Stribeck velocity of the glide regressor and of the first start [m/s]
        (the thesis's 5 mm/s).
    idim_cutoff_hz : float
        Butterworth cut-off of stage (ii) [Hz].
    u_max : float, optional
        Voltage limit of the returned cart [V]; default the larger of 24 V and
        the largest logged input.
    delta : float
        Stribeck exponent δ (2 in eq. 4.3), not fitted.
    max_iter : int
        Rounds of the search per start (each: a Jacobian and three trial steps).
    stribeck : bool
        False: no Stribeck drop (F_S = F_C; v_s is then not a parameter) — the
        Coulomb + viscous structure with LuGre's bristles, for a fair
        comparison with an IDIM-LS Coulomb model under the same criterion.
    input_hold : {"zoh", "linear"}
        How the logged input reached the plant between samples (:data:`INPUT_HOLDS`):
        held (a DAC), or linear from sample to sample (a continuous signal logged at its
        samples). Open loop; a closed loop's controller output is held.
    delay : float, optional
        The input delay [s], held at this value; default None: fitted with its interval
        (open loop from −2 to 20 sample periods, closed loop from 0).
    resolution : float, optional
        Encoder count [m] of every record; default each record's own, else read from its
        positions (:func:`~frictionlib.records.encoder_step`).
    bootstrap : int
        Replicates of the bootstrap of re-fits (0: none, the sandwich alone; else ≥ 10).
    refit_steps : int
        Gauss–Newton steps per bootstrap re-fit.
    executor : dask.distributed.Client, concurrent.futures.Executor or str, optional
        Where the open-loop simulations run — the search's rounds and the bootstrap's
        batches of re-fits: passed on to :func:`frictionlib.simulate_batch`
        (:mod:`frictionlib.simulation.distributed`), whose records are the local run's, bit
        for bit, and in order; so the fit is the local fit
        (``tests/test_identification_executor.py``). Default None, the local batch.
    progress : callable, optional
        ``progress(message)``: a line of text after each round of the search and each
        batch of the bootstrap (``progress=print`` in a notebook; the CLI prints them).

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        On bad arguments, or records that cannot be identified at all (too short, never
        sliding).

    Examples
    --------
    Mass and viscous friction from 2 s of an exactly measured sine response, the rest held
    (``python -m frictionlib identify`` and notebook 05b run full fits):

    >>> from frictionlib import LuGre, Cart, simulate_open_loop
    >>> true = LuGre(sigma2=4.0, Fc=1.5, Fs=1.5, vs=0.01)
    >>> run = simulate_open_loop(lambda t: 4.0 * np.sin(3 * t), 2.0, 500.0, friction=true,
    ...                          cart=Cart(m=1.5))
    >>> rec = Record.from_frame(run.data, {"t": "t", "x": "x", "u": "u"}, K=0.667)
    >>> held = {"sigma0": 1e5, "sigma1": 400.0, "Fc": 1.5, "Fs": 1.5, "vs": 0.01}
    >>> fit = identify(rec, starts=1, fixed=held, delay=0.0, bootstrap=0)
    >>> fit.parameters.loc[["m", "sigma2"], "estimate"].round(2).tolist()
    [1.5, 4.0]
    >>> fit.parameters.loc[["m", "sigma2", "Fc"], "verdict"].tolist()
    ['identified', 'identified', 'fixed']
    """
    records = _check_records(records, controller)
    vs0 = _check_options(starts, loss, vs0, input_hold, bootstrap, refit_steps)
    names = parameter_names(directional, offset, stribeck, delay=True)
    fixed = _check_fixed({**(fixed or {}), **({} if delay is None else {"delay": delay})},
                         names)
    max_substep = _search_substep(max_substep, records)
    notes: list[str] = []
    records, sources = _with_counts(records, resolution, notes)
    excitations = tuple(excitation(r) for r in records)
    _check_excited(excitations, fixed)
    start, glide_fit = glide_stage(records, directional, glides, vs0, notes)
    idim = idim_stage(records, directional, offset, idim_cutoff_hz, start, notes)
    start.update(fixed)
    dt = 1.0 / min(r.sample_rate for r in records)
    start, bounds, steps = complete_start(start, names, vs0, dt=dt, closed=controller is not None)
    space = ParameterSpace(names, fixed, start, bounds, steps)
    drive_max = max(float(np.max(np.abs(r.input))) for r in records)
    problem = OutputErrorProblem(
        records, space, directional=directional, stribeck=stribeck, delta=delta, vs0=vs0,
        controller=controller, u_max=u_max if u_max is not None else max(24.0, 1.01 * drive_max),
        input_hold=input_hold, executor=executor)
    theta0 = space.to_theta(start)
    if theta0.size == 0:
        raise ValueError("identify: every parameter is fixed; nothing to fit")
    f_scale = _f_scale(problem, theta0, loss, f_scale, max_substep)
    results = search(problem, theta0, starts=starts, seed=seed, substep=max_substep, loss=loss,
                     f_scale=f_scale, max_iter=max_iter, progress=progress)
    best = min(results, key=lambda s: s.cost)
    notes.append(f"(iii) output error: {theta0.size} parameters, {starts} start(s) (seed "
                 f"{seed}), loss {loss!r}, integrator sub-step "
                 f"{text.fmt_number(max_substep * 1e3, '.3g')} ms; best RMS error "
                 f"{text.fmt_number(1e6 * problem.rms(best.cost), '.4g')} µm")
    theta, substep, rms_best = polish_substep(problem, best, max_substep, notes, loss=loss,
                                              f_scale=f_scale)
    r, J = jacobian(problem, theta, substep)
    counts = [rec.resolution for rec in records if rec.resolution is not None]
    count = min(counts) if counts else None
    misfit = Misfit(rms=float(np.sqrt(np.mean(r**2))), count=count,
                    count_source=sources[0] if len(set(sources)) == 1 else "given or read")
    cov = covariance(J, r, problem.blocks,
                     problem.n_total - theta.size - (0 if problem.closed else len(records)),
                     loss=loss, f_scale=f_scale)
    boot = _robust(problem, theta, J, r, substep, misfit, bootstrap, refit_steps, seed,
                   progress, notes)
    values = space.values(theta)
    presliding = max(values[n] for n in names if base_name(n) == ("Fs" if stribeck else "Fc")) \
        / values["sigma0"]
    rows, corr = parameter_rows(names, values, fixed, space.coords, theta, cov,
                                space.gradient(theta), count=count, presliding=presliding,
                                boot=boot, sample_period=dt)
    notes += excitation_verdicts(rows, excitations, directional, presliding)
    check_against_glides(rows, glide_fit, directional)
    model = problem.model(values)
    fits, start_table = summarise(problem, results, best, model, values["delay"])
    notes.append(_delay_note(rows, input_hold, dt))
    notes += [s for e in excitations for s in e.sentences(presliding)]
    notes.append(f"standard errors: nominal s²(JᵀJ)⁻¹; sandwich the larger of Newey–West "
                 f"(residual correlation length {', '.join(str(w) for w in cov.widths)} "
                 f"samples) and batch means ({SCORE_BATCHES} batches per record)")
    notes.append(misfit.sentence())
    sv = cov.singular_values
    return Identification(
        friction=model[0], cart=model[1], offset=float(model[2]),
        parameters=pd.DataFrame(rows).set_index("name"),
        correlation=pd.DataFrame(corr, index=space.free, columns=space.free),
        singular_values=sv / sv[0] if sv.size and sv[0] > 0 else sv, fits=fits,
        starts=start_table, glides=glide_fit, idim=idim, notes=tuple(notes),
        settings=dict(directional=directional, offset=offset, fixed=fixed, starts=starts,
                      seed=seed, loss=loss, f_scale=f_scale, closed_loop=problem.closed,
                      max_substep=max_substep, vs0=vs0, idim_cutoff_hz=idim_cutoff_hz,
                      delta=delta, stribeck=stribeck, validation_substep=None,
                      input_hold=input_hold, delay=values["delay"], bootstrap=bootstrap,
                      refit_steps=refit_steps, evaluations=problem.evaluations,
                      records=[r_.name for r_ in records]),
        records=records, controller=controller,
        residuals=tuple(r[sl] for sl in problem.blocks), jacobian=J, misfit=misfit,
        excitation=excitations, bootstrap=boot)
