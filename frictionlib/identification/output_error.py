"""Output error: a full LuGre model from records, with honest uncertainty (:func:`identify`).

:func:`identify` runs three stages (thesis ch. 5 and beyond), each a named step here:

1. :func:`glide_stage` — steady glides (eq. 5.8, ERRATA E1) for F_C and σ2;
2. :func:`idim_stage` — the inverse dynamic model (IDIM-LS) for the mass, and F_C, σ2
   where there were no glides; :func:`complete_start` adds σ0, σ1, F_S, v_s by the
   thesis's rules (§5.3) and the search bounds;
3. output error — :class:`OutputErrorProblem` (the records replayed on the model),
   :func:`search` (seeded starts of ``scipy.optimize.least_squares``),
   :func:`polish_substep` (the integrator's accuracy at the optimum), :func:`jacobian`,
   then :mod:`~frictionlib.identification.uncertainty` for standard errors and verdicts
   and :func:`summarise` for the fit on each record, the starts and the notes.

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

from ..params import Cart, DirectionalLuGre, LuGre, validate_number
from ..plant import DEFAULT_MAX_SUBSTEP
from ..records import Record
from ..simulation import SimulationError
from .glides import (
    DirectionalSteadyStateFit,
    SteadyStateFit,
    find_glides,
    fit_steady_state,
    fit_steady_state_directional,
)
from .idim import idim_records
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
    ControllerFactory,
    FitMetrics,
    fit_metrics,
    position_error,
    simulate_record,
    validate_model,
)
from .uncertainty import (
    ROBUST_WEIGHT,
    SCORE_BATCHES,
    VERDICTS,
    check_against_glides,
    covariance,
    parameter_rows,
)

__all__ = ["Identification", "identify", "glide_stage", "idim_stage", "complete_start",
           "OutputErrorProblem", "search", "polish_substep", "jacobian", "summarise"]

GlideFit = SteadyStateFit | DirectionalSteadyStateFit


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
        One row per parameter (index: names of :func:`parameter_names`):
        ``label``, ``estimate``, ``se`` (the reported standard error, the
        larger of ``se_white`` and ``se_correlated``), ``se_white``,
        ``se_correlated``, ``lower``, ``upper`` (95 % interval), ``rel_se``,
        ``verdict`` (one of :data:`VERDICTS`, or ``"fixed"``), ``why``.
        Numbers only; :meth:`table` turns them into sentences.
    correlation : pandas.DataFrame
        Correlation matrix of the fitted parameters (from the
        correlation-robust covariance).
    singular_values : ndarray
        Singular values of the Jacobian with columns scaled to unit norm,
        relative to the largest (near-zero ones: combinations of parameters
        the record cannot tell apart).
    fits : pandas.DataFrame
        :class:`FitMetrics` rows on each estimation record.
    starts : pandas.DataFrame
        Every start of the output-error search: its final cost, RMS error and
        parameter values (the spread over starts).
    glides : SteadyStateFit, DirectionalSteadyStateFit or None
        Stage (i).
    idim : dict or None
        Stage (ii): ``estimates``, ``se``, ``records``, ``condition_number``.
    notes : tuple of str
        What each stage did or skipped, and why.
    settings : dict
        The options of the call.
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
    #: Output-error residuals (simulated − measured position [m]) per record at the optimum.
    residuals: tuple[np.ndarray, ...] = ()
    #: Jacobian of the stacked residuals w.r.t. the internal coordinates (logs, F_S/F_C − 1).
    jacobian: np.ndarray | None = None

    def table(self) -> pd.DataFrame:
        """The parameter table as text: estimate, ± standard error, 95 % interval, verdict.

        A parameter the record does not determine gets a sentence instead of
        numbers that would claim something (never ``inf`` or ``nan``).
        """
        rows = []
        for _, p in self.parameters.iterrows():
            if p.verdict == "fixed":
                est, se, ci = f"{p.estimate:.5g}", "—", "—"
                verdict = "fixed at the given value, not fitted"
            elif p.verdict == VERDICTS[2]:
                # The number is the search's last value, not a measurement: say so.
                est, se, ci = f"({p.estimate:.3g})", "—", "—"
                verdict = f"{p.verdict} ({p.why})"
            else:
                est, se = f"{p.estimate:.5g}", f"± {p.se:.2g}"
                ci = f"[{p.lower:.4g}, {p.upper:.4g}]"
                verdict = p.verdict + (f" ({p.why})" if p.why else "")
            rows.append({"parameter": p.label, "estimate": est, "standard error": se,
                         "95 % interval": ci, "verdict": verdict})
        return pd.DataFrame(rows).set_index("parameter")

    def report(self, validation: Sequence[FitMetrics] | None = None) -> str:
        """Text report: the parameter table, the fit on each record, the notes.

        Parameters
        ----------
        validation : sequence of FitMetrics, optional
            Also printed, under "validation".
        """
        def metrics_text(rows: list[dict[str, Any]]) -> str:
            return pd.DataFrame(rows).set_index("record").to_string(
                float_format=lambda v: f"{v:.4g}")

        lines = ["Identified model (LuGre, eqs. 4.1–4.3): estimates, standard errors from the "
                 "Jacobian, 95 % intervals and verdicts", "",
                 self.table().to_string(), "",
                 "Fit on the estimation record(s) (simulated vs measured position):",
                 self.fits.to_string(float_format=lambda v: f"{v:.4g}")]
        if validation:
            lines += ["", "Validation (simulated vs measured position):",
                      metrics_text([m.as_row() for m in validation])]
        lines += ["", "Notes:"] + [f"- {n}" for n in self.notes]
        return "\n".join(lines)

    def validate(self, record: Record) -> FitMetrics:
        """:class:`FitMetrics` of the identified model on another record (same experiment kind)."""
        return validate_model(self.friction, self.cart, record, offset=self.offset,
                              controller=self.controller,
                              max_substep=self.settings.get("validation_substep"))

    def simulate(self, record: Record) -> pd.DataFrame:
        """``t``, measured ``x`` and simulated ``x_sim`` [m] of a record (offset as in validate)."""
        x_sim = simulate_record(record, self.friction, self.cart, offset=self.offset,
                                controller=self.controller,
                                max_substep=self.settings.get("validation_substep"))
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
                         f"v_s = {vs0:g} m/s gives F_C and σ2 for each sign")
        elif n_glides >= 4:
            glide_fit = fit_steady_state(v, F, vs0)
            start["Fc"], start["sigma2"] = glide_fit.Fc, glide_fit.sigma2
            notes.append(f"(i) steady glides: {n_glides} {origin}; eq. (5.8) at v_s = {vs0:g} "
                         "m/s gives F_C and σ2" + (" (one model for both directions: fewer "
                                                   "than 4 glides of each sign)"
                                                   if directional else ""))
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
    notes.append(f"(ii) inverse dynamic model (IDIM-LS, {idim_cutoff_hz:g} Hz zero-phase "
                 f"Butterworth, parallel filtering) on {', '.join(idim.records)}: M = "
                 f"{est['M']:.4g} kg (condition number {idim.condition_number:.3g})")
    if not est["M"] > 0:
        raise ValueError(f"identify: the inverse dynamic model gives a mass M = {est['M']:.4g} "
                         "kg ≤ 0; the records do not excite the inertia (no accelerations)")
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
            notes.append(f"(ii) {parameter_label(name)} came out {start[name]:.3g} ≤ 0; the "
                         f"search starts at {floor:.3g} instead")
            start[name] = floor
    return {"estimates": est, "se": idim.se, "records": idim.records,
            "condition_number": idim.condition_number}


def _search_bounds(name: str, v0: float, fc_max: float,
                   crit: float) -> tuple[float, float]:
    """Bounds of one parameter in its coordinate (logs of positive ones) around its start v0."""
    base = base_name(name)
    if base == "Fs":
        return (0.0, 3.0)                           # F_C ≤ F_S ≤ 4 F_C
    if base == "offset":
        return (-10.0 * fc_max, 10.0 * fc_max)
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


def complete_start(start: dict[str, float], names: Sequence[str],
                   vs0: float) -> tuple[dict[str, float], dict[str, tuple[float, float]]]:
    """Starting σ0, σ1, F_S, v_s from the thesis's rules (§5.3) and the bounds of the search.

    F_S starts 10 % above F_C, v_s at ``vs0``, σ0 at a presliding range of
    :data:`~frictionlib.identification.parameters.PRESLIDING_GUESS`, σ1 by eqs.
    (5.14)–(5.15) with ξ = 0.5 (ERRATA E6), at least 1 % of critical damping.

    Returns
    -------
    (dict, dict)
        The completed start (``start`` itself) and name → bounds in the coordinate.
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
    bounds = {name: _search_bounds(name, start[name], fc_max, crit) for name in names}
    return start, bounds


# -- stage (iii): output error --------------------------------------------------------------------

class OutputErrorProblem:
    """The records replayed on the model of a parameter vector: residuals for the search.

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
    """

    def __init__(self, records: Sequence[Record], space: ParameterSpace, *, directional: bool,
                 stribeck: bool, delta: float, vs0: float,
                 controller: ControllerFactory | None, u_max: float) -> None:
        self.records = tuple(records)
        self.space = space
        self.directional, self.stribeck, self.delta, self.vs0 = directional, stribeck, delta, vs0
        self.controller = controller
        self.closed = controller is not None
        self.K = records[0].input_gain
        self.u_max = u_max
        self.blocks: list[slice] = []
        pos = 0
        for r in self.records:
            self.blocks.append(slice(pos, pos + r.n))
            pos += r.n
        self.n_total = pos
        self.x_span = max(float(np.ptp(r.x)) for r in self.records)

    def model(self, values: dict[str, float]) -> tuple[LuGre | DirectionalLuGre, Cart, float]:
        """(friction, cart, offset [N]) of a dict of parameter values."""
        if not self.stribeck:
            # No Stribeck drop: F_S = F_C (v_s then changes nothing; the first guess is kept).
            for s in ("_pos", "_neg") if self.directional else ("",):
                values = {**values, f"Fs{s}": values[f"Fc{s}"], f"vs{s}": self.vs0}
        fr = build_model(values, self.directional, self.delta)
        return fr, Cart(m=values["m"], K=self.K, u_max=self.u_max), values.get("offset", 0.0)

    def residuals(self, theta: np.ndarray, substep: float) -> np.ndarray:
        """Simulated − measured position [m] of every record, stacked, at θ."""
        fr, cart, off = self.model(self.space.values(theta))
        out = np.empty(self.n_total)
        for r, sl in zip(self.records, self.blocks):
            try:
                x_sim = simulate_record(r, fr, cart, offset=off, controller=self.controller,
                                        max_substep=substep)
            except SimulationError:
                out[sl] = 10.0 * self.x_span    # diverged: a large, finite penalty
                continue
            out[sl] = position_error(r, x_sim, self.closed)
        return out

    def rms(self, cost: float) -> float:
        """RMS residual [m] of a least-squares cost ½‖r‖²."""
        return math.sqrt(2 * cost / self.n_total)


def search(problem: OutputErrorProblem, theta0: np.ndarray, *, starts: int, seed: int,
           ls_kw: dict[str, Any], substep: float,
           progress: Callable[[int, int], Any] | None = None) -> list[Any]:
    """``starts`` runs of ``scipy.optimize.least_squares``: from θ0, then seeded perturbations.

    The perturbations are uniform, ±0.3 in the log of m, F_C and σ2, ±0.25 in F_S/F_C − 1,
    ±1 in the other logs (σ0, σ1, v_s: decades apart) and ±0.2 N for the offset, clipped to
    the bounds.

    Returns
    -------
    list of scipy.optimize.OptimizeResult
        One per start, in order.
    """
    space = problem.space
    lo, hi = space.lower(), space.upper()
    rng = np.random.default_rng(seed)
    spread = np.array([0.3 if base_name(c.name) in ("m", "Fc", "sigma2") else
                       0.25 if c.kind == "ratio" else 1.0 if c.kind == "log" else 0.2
                       for c in space.coords])
    results = []
    for i in range(starts):
        if i == 0:
            th = theta0
        else:
            width = np.where(np.isfinite(hi - lo), spread, 0.0)
            th = np.clip(theta0 + rng.uniform(-1, 1, theta0.size) * width, lo, hi)
        results.append(optimize.least_squares(
            lambda t: problem.residuals(t, substep), th, **ls_kw))
        if progress is not None:
            progress(i + 1, starts)
    return results


def polish_substep(problem: OutputErrorProblem, best: Any, max_substep: float,
                   ls_kw: dict[str, Any], notes: list[str]) -> tuple[np.ndarray, float, float]:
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
    theta, substep, rms_best = best.x, max_substep, problem.rms(best.cost)
    if max_substep <= DEFAULT_MAX_SUBSTEP:
        return theta, substep, rms_best
    fine = problem.residuals(theta, DEFAULT_MAX_SUBSTEP)
    drift = float(np.sqrt(np.mean((fine - best.fun) ** 2)))
    if drift > 0.1 * rms_best:
        substep = DEFAULT_MAX_SUBSTEP
        polish = optimize.least_squares(lambda th: problem.residuals(th, substep), theta,
                                        **ls_kw)
        theta = polish.x
        notes.append(f"(iii) the {max_substep * 1e3:.3g} ms sub-step of the search differs "
                     f"from the library's {substep * 1e3:.3g} ms by {drift * 1e6:.3g} µm RMS "
                     f"(residual {rms_best * 1e6:.3g} µm): optimum polished and standard "
                     f"errors taken at {substep * 1e3:.3g} ms")
        rms_best = problem.rms(polish.cost)
    else:
        notes.append(f"(iii) the {max_substep * 1e3:.3g} ms sub-step of the search differs "
                     f"from the library's {DEFAULT_MAX_SUBSTEP * 1e3:.3g} ms by "
                     f"{drift * 1e6:.3g} µm RMS, under a tenth of the residual "
                     f"({rms_best * 1e6:.3g} µm): kept")
    return theta, substep, rms_best


def jacobian(problem: OutputErrorProblem, theta: np.ndarray,
             substep: float) -> tuple[np.ndarray, np.ndarray]:
    """Residuals and their Jacobian at θ by central differences (one-sided at a bound).

    The step is 10⁻³ in each internal coordinate (a 0.1 % change of a log-parameter).

    Returns
    -------
    (ndarray, ndarray)
        r [m], shape (n,), and J, shape (n, p).
    """
    lo, hi = problem.space.lower(), problem.space.upper()
    r = problem.residuals(theta, substep)
    J = np.empty((problem.n_total, theta.size))
    for j in range(theta.size):
        h = 1e-3
        up, down = theta.copy(), theta.copy()
        up[j] = min(theta[j] + h, hi[j])
        down[j] = max(theta[j] - h, lo[j])
        J[:, j] = (problem.residuals(up, substep)
                   - problem.residuals(down, substep)) / (up[j] - down[j])
    return r, J


def summarise(problem: OutputErrorProblem, results: Sequence[Any], best: Any,
              model: tuple[LuGre | DirectionalLuGre, Cart, float]
              ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The identified model's fit on each record and the table of the starts.

    Each record is simulated again with the library's integrator (0.1 ms), as
    :meth:`Identification.validate` does.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        :class:`FitMetrics` rows indexed by record; one row per start (``start``,
        ``cost``, ``RMS error [µm]``, ``evaluations``, ``best`` and the parameter values).
    """
    friction, cart, off = model
    fits = []
    for r_ in problem.records:
        x_sim = simulate_record(r_, friction, cart, offset=off, controller=problem.controller)
        e = position_error(r_, x_sim, problem.closed)
        fits.append(fit_metrics(r_.x, r_.x + e, r_.name).as_row())
    start_rows = []
    for i, sol in enumerate(results):
        row = {"start": i, "cost": float(sol.cost), "RMS error [µm]": 1e6 * problem.rms(sol.cost),
               "evaluations": int(sol.nfev), "best": sol is best}
        row.update(problem.space.values(sol.x))
        start_rows.append(row)
    return pd.DataFrame(fits).set_index("record"), pd.DataFrame(start_rows)


def _misfit_notes(records: Sequence[Record], presliding: float, rms_best: float,
                  widths: Sequence[int]) -> list[str]:
    """How the standard errors were taken; the presliding range and the misfit against the count."""
    notes = [f"standard errors: the largest of the white-residual s²(JᵀJ)⁻¹, the "
             f"Newey–West sandwich (residual correlation length "
             f"{', '.join(str(w) for w in widths)} samples) and the batch-means sandwich "
             f"({SCORE_BATCHES} batches per record)"]
    count = _finest_count(records)
    if count is not None:
        notes.append(f"presliding range F_S/σ0 = {presliding * 1e6:.3g} µm at the estimate; one "
                     f"encoder count = {count * 1e6:.3g} µm")
        floor = count / math.sqrt(12.0)
        if rms_best > 10 * floor:
            notes.append(f"the residual ({rms_best * 1e6:.3g} µm RMS) is {rms_best / floor:.0f} "
                         f"times the encoder's quantisation noise ({floor * 1e6:.3g} µm): the "
                         "model misses something (an unmodelled force, a wrong structure) or "
                         "the search stopped in a local minimum — the intervals include this "
                         "misfit only as far as the correlated-residual estimate captures it")
    return notes


def _finest_count(records: Sequence[Record]) -> float | None:
    """The smallest encoder count [m] among the records, or None if none gives one."""
    resolutions = [r.resolution for r in records if r.resolution is not None]
    return min(resolutions) if resolutions else None


# -- identify(): the steps in order ----------------------------------------------------------------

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
    """Validated held parameters: known names, positive values (any offset), F_S with F_C."""
    out = dict(fixed or {})
    for name, value in out.items():
        if name not in names:
            raise ValueError(f"identify: fixed parameter {name!r} is not one of "
                             f"{', '.join(names)}")
        low = None if name == "offset" else 0
        out[name] = validate_number("identify", f"fixed[{name!r}]", value, low=low,
                                    low_open=low is not None,
                                    allowed=f"{parameter_label(name)} must be > 0")
        if base_name(name) == "Fs" and name.replace("Fs", "Fc") not in out:
            raise ValueError(f"identify: fix {name} only together with "
                             f"{name.replace('Fs', 'Fc')} (F_S is fitted as F_S/F_C − 1)")
    return out


def _check_options(starts: int, loss: str, vs0: float) -> float:
    """Validated number of starts and loss; ``vs0`` [m/s] within the searched range."""
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ValueError(f"identify: starts = {starts!r} must be an integer >= 1")
    if loss not in ROBUST_WEIGHT:
        raise ValueError(f"identify: loss = {loss!r}; allowed: {', '.join(ROBUST_WEIGHT)}")
    vs0 = validate_number("identify", "vs0", vs0, low=STRIBECK_VELOCITY_RANGE[0],
                          high=STRIBECK_VELOCITY_RANGE[1],
                          allowed=f"v_s must lie in {STRIBECK_VELOCITY_RANGE} m/s")
    return vs0


def _search_substep(max_substep: float | None, records: Sequence[Record]) -> float:
    """The search's integrator sub-step [s]: default the records' sample period, ≤ 0.5 ms."""
    if max_substep is None:
        max_substep = min(1.0 / min(r.sample_rate for r in records), 5e-4)
    max_substep = validate_number("identify", "max_substep", max_substep, low=0,
                                  low_open=True, allowed="must be > 0 s")
    return float(max_substep)


def _least_squares_options(problem: OutputErrorProblem, theta0: np.ndarray, loss: str,
                           f_scale: float | None, max_nfev: int | None,
                           substep: float) -> tuple[dict[str, Any], float | None]:
    """Keyword arguments of ``least_squares`` and the robust loss's scale [m].

    The default scale of a robust loss is 1.4826 × the median absolute deviation of the
    residuals at θ0 (the standard deviation of Gaussian residuals).
    """
    if f_scale is None and loss != "linear":
        r0 = problem.residuals(theta0, substep)
        f_scale = max(1.4826 * float(np.median(np.abs(r0 - np.median(r0)))), 1e-12)
    ls_kw: dict[str, Any] = dict(bounds=(problem.space.lower(), problem.space.upper()),
                                 x_scale="jac", diff_step=1e-3, loss=loss, ftol=1e-5,
                                 xtol=1e-5, max_nfev=max_nfev or 100)
    if loss != "linear":
        ls_kw["f_scale"] = f_scale
    return ls_kw, f_scale


def identify(records: Record | Sequence[Record], *, directional: bool = False,
             glides: Any = None, offset: bool = False, fixed: dict[str, float] | None = None,
             starts: int = 3, seed: int = 0, loss: str = "linear",
             f_scale: float | None = None, controller: ControllerFactory | None = None,
             max_substep: float | None = None, vs0: float = 0.005,
             idim_cutoff_hz: float = 100.0, u_max: float | None = None, delta: float = 2.0,
             max_nfev: int | None = None, stribeck: bool = True,
             progress: Callable[[int, int], Any] | None = None) -> Identification:
    """Identify a LuGre model from logged records, with standard errors and verdicts.

    Three stages (thesis ch. 5 and beyond):

    (i) **steady glides** — the least squares of eq. (5.8) (ERRATA E1) on the
        glides given (``glides``) or found in the records
        (:func:`find_glides`), per direction if ``directional``: F_C, σ2;
    (ii) **inverse dynamic model** — IDIM least squares
        (:func:`idim_ls`'s recipe) on all records: the mass, and F_C, σ2
        where (i) had no glides;
    (iii) **output error** — every parameter (m, σ0, σ1, σ2, F_C, F_S, v_s,
        per direction if asked, and an offset force if asked) refined by
        ``scipy.optimize.least_squares`` on the simulated-minus-measured
        position of each record: the record's input replayed on the model
        through :func:`frictionlib.simulate_open_loop` (or its closed loop
        through :func:`frictionlib.simulate`), ``starts`` seeded starts,
        bounds, optional robust loss. Positive parameters are fitted in logs
        (their scales differ by decades), F_S as F_S/F_C − 1 ∈ [0, 3].

    Uncertainty. From the Jacobian J of the residuals at the optimum
    (central differences): ``se_white`` from ``s² (JᵀJ)⁻¹``, which assumes
    white residuals of equal variance — they are not: encoder quantisation
    and any unmodelled force (a ripple, a drift) give residuals correlated
    over hundreds of samples, and then ``s² (JᵀJ)⁻¹`` understates the error,
    often by an order of magnitude. ``se_correlated`` comes from the sandwich
    ``(JᵀJ)⁻¹ Ω (JᵀJ)⁻¹`` with two estimates of the score covariance Ω, the
    larger taken per parameter: Newey–West (Bartlett weights out to each
    record's residual correlation length, the lag where its autocorrelation
    drops below 1/e) and batch means over :data:`SCORE_BATCHES` contiguous
    stretches of each record (which also catches weak but long-lasting
    correlation, as of quantisation error while the position creeps). The
    reported ``se`` is the largest of the three. Intervals: 95 %,
    multiplicative for the log-parameters. All are local (one
    linearisation) and still optimistic when the model misses a force of its
    own shape; the spread over starts (``starts`` table) shows how far the
    search can land apart.

    Verdicts (:data:`IDENTIFIED_REL_SE`, :data:`WEAK_REL_SE`): by the
    relative standard error, and "not identifiable from this record" when
    it is unbounded, when the estimate sits at a search bound, or — for σ0
    and σ1, which act only in presliding — when the presliding range
    F_S/σ0 is smaller than one encoder count of the record (the lab cart:
    about 21.5 µm against 45.4 µm), whatever the statistics say. F_C and σ2
    are also checked against the steady glides of stage (i), independent
    data: beyond :data:`GLIDE_CONSISTENCY_Z` combined standard errors apart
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
        Seed of the perturbations.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        ``least_squares`` loss; robust ones down-weight outliers beyond
        ``f_scale`` [m] (default 1.4826 × the median absolute residual at the
        first start).
    controller : callable, optional
        ``controller(record)`` → a controller: the records are closed-loop
        and the loop is simulated (no offset profiling, absolute positions).
    max_substep : float, optional
        Integrator sub-step of the search [s]; default the record's sample
        period, at most 0.5 ms (the integrator is stable for any step; on the
        lab ramp 1 ms differs from the library's 0.1 ms by 17 µm RMS, less
        than one 45 µm count). The validation uses the library's 0.1 ms.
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
    max_nfev : int, optional
        Iterations (function evaluations besides the Jacobian's) per start (default 100).
    stribeck : bool
        False: no Stribeck drop (F_S = F_C; v_s is then not a parameter) — the
        Coulomb + viscous structure with LuGre's bristles, for a fair
        comparison with an IDIM-LS Coulomb model under the same criterion.
    progress : callable, optional
        ``progress(start, starts)`` after each start.

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        On bad arguments, or records that cannot be identified at all.

    Examples
    --------
    Mass and viscous friction from 2 s of an exactly measured sine response, the rest held
    (a full fit of all seven parameters takes tens of seconds; notebook 05b runs one):

    >>> from frictionlib import LuGre, Cart, simulate_open_loop
    >>> true = LuGre(sigma2=4.0, Fc=1.5, Fs=1.5, vs=0.01)
    >>> run = simulate_open_loop(lambda t: 4.0 * np.sin(3 * t), 2.0, 500.0, friction=true,
    ...                          cart=Cart(m=1.5))
    >>> rec = Record.from_frame(run.data, {"t": "t", "x": "x", "u": "u"}, K=0.667)
    >>> held = {"sigma0": 1e5, "sigma1": 400.0, "Fc": 1.5, "Fs": 1.5, "vs": 0.01}
    >>> fit = identify(rec, starts=1, fixed=held)
    >>> fit.parameters.loc[["m", "sigma2"], "estimate"].round(2).tolist()
    [1.5, 4.0]
    >>> fit.parameters.loc[["m", "sigma2", "Fc"], "verdict"].tolist()
    ['identified', 'identified', 'fixed']
    """
    records = _check_records(records, controller)
    vs0 = _check_options(starts, loss, vs0)
    names = parameter_names(directional, offset, stribeck)
    fixed = _check_fixed(fixed, names)
    max_substep = _search_substep(max_substep, records)
    notes: list[str] = []
    start, glide_fit = glide_stage(records, directional, glides, vs0, notes)
    idim = idim_stage(records, directional, offset, idim_cutoff_hz, start, notes)
    start.update(fixed)
    start, bounds = complete_start(start, names, vs0)
    space = ParameterSpace(names, fixed, start, bounds)
    drive_max = max(float(np.max(np.abs(r.input))) for r in records)
    problem = OutputErrorProblem(
        records, space, directional=directional, stribeck=stribeck, delta=delta, vs0=vs0,
        controller=controller, u_max=u_max if u_max is not None else max(24.0, 1.01 * drive_max))
    theta0 = space.to_theta(start)
    if theta0.size == 0:
        raise ValueError("identify: every parameter is fixed; nothing to fit")
    ls_kw, f_scale = _least_squares_options(problem, theta0, loss, f_scale, max_nfev,
                                            max_substep)
    results = search(problem, theta0, starts=starts, seed=seed, ls_kw=ls_kw,
                     substep=max_substep, progress=progress)
    best = min(results, key=lambda s: s.cost)
    notes.append(f"(iii) output error: {theta0.size} parameters, {starts} start(s) (seed "
                 f"{seed}), loss {loss!r}, integrator sub-step {max_substep * 1e3:.3g} ms; best "
                 f"RMS error {1e6 * problem.rms(best.cost):.4g} µm")
    theta, substep, rms_best = polish_substep(problem, best, max_substep, ls_kw, notes)
    r, J = jacobian(problem, theta, substep)
    cov = covariance(J, r, problem.blocks,
                     problem.n_total - theta.size - (0 if problem.closed else len(records)),
                     loss=loss, f_scale=f_scale)
    values = space.values(theta)
    presliding = max(values[n] for n in names if base_name(n) == ("Fs" if stribeck else "Fc")) \
        / values["sigma0"]
    rows, corr = parameter_rows(names, values, fixed, space.coords, theta, cov,
                                space.gradient(theta), count=_finest_count(records),
                                presliding=presliding)
    check_against_glides(rows, glide_fit, directional)
    model = problem.model(values)
    fits, start_table = summarise(problem, results, best, model)
    notes += _misfit_notes(records, presliding, rms_best, cov.widths)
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
                      records=[r_.name for r_ in records]),
        records=records, controller=controller,
        residuals=tuple(r[sl] for sl in problem.blocks), jacobian=J)
