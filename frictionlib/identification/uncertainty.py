"""Standard errors, intervals and verdicts of an output-error fit, and the misfit check.

From the Jacobian J of the stacked residuals r at the optimum:

- :func:`covariance` — the **nominal** Gauss–Newton covariance ``s² (JᵀJ)⁻¹`` (white
  residuals) and two sandwiches ``(JᵀJ)⁻¹ Ω (JᵀJ)⁻¹`` for correlated residuals, with the
  score covariance Ω by Newey–West out to each record's correlation length
  (the package's ``correlation_length``) and by batch means over :data:`SCORE_BATCHES` stretches
  (:func:`score_meats`);
- the **robust** covariance: per parameter the larger of the sandwich and the bootstrap of
  re-fits (:mod:`~frictionlib.identification.bootstrap`);
- :func:`parameter_rows` — per parameter the estimate, the nominal and the robust standard
  errors and 95 % intervals, and a verdict from the robust ones (:data:`VERDICTS`, by
  :data:`IDENTIFIED_REL_SE` and :data:`WEAK_REL_SE`, the search bounds and the encoder
  count); :func:`excitation_verdicts` applies what the record excites
  (:mod:`~frictionlib.identification.excitation`) and :func:`check_against_glides` the
  independent steady glides (:data:`GLIDE_CONSISTENCY_Z`);
- :class:`Misfit` — the residual against the encoder's quantisation noise, always
  computed, with a warning that says what a large ratio means.

The functions work in the fit's internal coordinates (logs of the positive parameters,
F_S/F_C − 1, the offset, the delay) and report in SI units.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from .. import text
from ._numerics import correlation_length
from .bootstrap import Bootstrap
from .excitation import Excitation, side_of
from .glides import DirectionalSteadyStateFit, SteadyStateFit
from .parameters import PARAMETER_INFO, Coordinate, base_name, parameter_label

__all__ = ["IDENTIFIED_REL_SE", "WEAK_REL_SE", "GLIDE_CONSISTENCY_Z", "VERDICTS", "Z95",
           "ROBUST_WEIGHT", "ROBUST_LOSS", "SCORE_BATCHES", "MISFIT_RATIO",
           "score_meats", "Covariance", "covariance", "parameter_rows", "excitation_verdicts",
           "check_against_glides", "Misfit"]

#: Verdict rule, on the robust relative standard error (RSE) of a parameter — for the
#: positive parameters fitted in logs, the standard error of its logarithm; for the delay,
#: its standard error in sample periods: RSE ≤ 10 % "identified" (95 % interval within
#: about ±20 %); RSE ≤ 50 % "weakly identified" (interval within a factor e^{±0.98} ≈ 2.7);
#: above, or unbounded, or at a search bound, or (σ0, σ1) a presliding range below one
#: encoder count, or an effect the record does not excite: "not identifiable from this
#: record".
IDENTIFIED_REL_SE: float = 0.10
WEAK_REL_SE: float = 0.50

#: Output-error F_C and σ2 that differ from the steady glides' (stage i) by more than this
#: many combined standard errors are two inconsistent measurements: the verdict becomes
#: "weakly identified" and the interval spans both 95 % intervals.
GLIDE_CONSISTENCY_Z: float = 3.0

#: The three verdicts.
VERDICTS: tuple[str, str, str] = ("identified", "weakly identified",
                                  "not identifiable from this record")

#: Two-sided 95 % quantile of the standard normal distribution.
Z95: float = 1.959963984540054

#: ``least_squares`` loss → the weight ρ'(z) of a squared, scaled residual z (IRLS weights of
#: the robust losses, for the covariance at the optimum).
ROBUST_WEIGHT: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "linear": lambda z: np.ones_like(z),
    "soft_l1": lambda z: 1.0 / np.sqrt(1.0 + z),
    "huber": lambda z: np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1.0))),
    "cauchy": lambda z: 1.0 / (1.0 + z),
    "arctan": lambda z: 1.0 / (1.0 + z**2),
}

#: ``least_squares`` loss → ρ(z) of a squared, scaled residual z (scipy's definitions): the
#: search minimises Σ ρ((r/f)²), through the pseudo-residuals f sgn(r) √ρ((r/f)²).
ROBUST_LOSS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "linear": lambda z: z,
    "soft_l1": lambda z: 2.0 * (np.sqrt(1.0 + z) - 1.0),
    "huber": lambda z: np.where(z <= 1.0, z, 2.0 * np.sqrt(np.maximum(z, 1.0)) - 1.0),
    "cauchy": lambda z: np.log1p(z),
    "arctan": lambda z: np.arctan(z),
}

#: Contiguous batches per record of the batch-means score covariance.
SCORE_BATCHES: int = 20

#: Residual RMS above this many times the encoder's quantisation noise (count/√12) draws
#: the misfit warning. A model that explains a record leaves the rounding of the encoder,
#: about 1× (the search's own integrator error adds a few tenths); 3× is a residual nine
#: times the rounding's power: something the model does not have.
MISFIT_RATIO: float = 3.0


def score_meats(J: np.ndarray, r: np.ndarray,
                blocks: Sequence[slice]) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Two estimates of the covariance of the score Σ_t J_t r_t, summed over records.

    - Newey–West: the Bartlett-weighted autocovariance of the scores out to the
      record's residual correlation length (the package's ``correlation_length``);
    - batch means: the scores summed over :data:`SCORE_BATCHES` contiguous
      batches, ``B/(B − 1) Σ_b s_b s_bᵀ`` — it also sees weak correlation
      that lasts long (quantisation error while the position creeps), which an
      autocorrelation threshold misses.

    Returns (Newey–West, batch means, bandwidth per record).
    """
    p = J.shape[1]
    hac, batch = np.zeros((p, p)), np.zeros((p, p))
    widths = []
    for sl in blocks:
        S = J[sl] * r[sl][:, None]
        L = correlation_length(r[sl])
        widths.append(L)
        hac += S.T @ S
        if L > 1:
            # Σ_lag w_lag (G_lag + G_lagᵀ), G_lag[a, b] = Σ_t S[t+lag, a] S[t, b]: every
            # cross-correlation at once by FFT (zero-padded: no wrap-around).
            n_fft = 2 * S.shape[0]
            F = np.fft.rfft(S, n_fft, axis=0)
            w = 1.0 - np.arange(1, L) / L
            weights = np.zeros(n_fft)
            weights[1:L] = w
            # Σ_lag w_lag c_ab(lag) = Σ_f F_a(f) conj(F_b(f)) conj(W(f)) / n_fft, W the FFT of
            # the weights (Parseval).
            Wc = np.conj(np.fft.rfft(weights))
            scale = np.full(F.shape[0], 2.0)
            scale[0] = 1.0
            if n_fft % 2 == 0:
                scale[-1] = 1.0
            G = np.real(np.einsum("fa,fb,f->ab", F, np.conj(F), Wc * scale)) / n_fft
            hac += G + G.T
        B = max(2, min(SCORE_BATCHES, S.shape[0] // 10))
        sums = np.array([s.sum(axis=0) for s in np.array_split(S, B)])
        batch += sums.T @ sums * B / (B - 1)
    return hac, batch, widths


@dataclass(frozen=True)
class Covariance:
    """Covariances of the internal coordinates at the optimum.

    Attributes
    ----------
    white, hac, batch : ndarray
        ``s² (JᵀJ)⁻¹``, the Newey–West and the batch-means sandwich.
    singular_values : ndarray
        Of the weighted Jacobian with unit-norm columns (largest first).
    unbounded : ndarray of bool
        Per coordinate: no column, or weight on a direction the data do not determine.
    widths : list of int
        Newey–West bandwidth per record [samples].
    """

    white: np.ndarray
    hac: np.ndarray
    batch: np.ndarray
    singular_values: np.ndarray
    unbounded: np.ndarray
    widths: list[int]


def covariance(J: np.ndarray, r: np.ndarray, blocks: Sequence[slice], dof: int, *,
               loss: str = "linear", f_scale: float | None = None) -> Covariance:
    """White-residual and correlation-robust covariances of a least-squares optimum.

    Parameters
    ----------
    J : ndarray, shape (n, p)
        Jacobian of the residuals with respect to the internal coordinates.
    r : ndarray, shape (n,)
        Residuals at the optimum [m].
    blocks : sequence of slice
        The rows of each record.
    dof : int
        Degrees of freedom of ``s² = ‖r‖²/dof`` (at least 1 is used).
    loss, f_scale
        The robust loss of the fit and its scale [m]: rows are weighted by
        √ρ'((r/f_scale)²) (:data:`ROBUST_WEIGHT`).

    Returns
    -------
    Covariance
    """
    if loss != "linear":
        w = np.sqrt(ROBUST_WEIGHT[loss]((r / f_scale) ** 2))
        Jw, rw = J * w[:, None], r * w
    else:
        Jw, rw = J, r
    s2 = float(rw @ rw) / max(dof, 1)
    norms = np.linalg.norm(Jw, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    _, sv, vt = np.linalg.svd(Jw / safe, full_matrices=False)
    rank_tol = sv[0] * 1e-10 if sv.size and sv[0] > 0 else 0.0
    good = sv > rank_tol
    inv_s = (vt[good].T / sv[good] ** 2) @ vt[good] / np.outer(safe, safe)
    null = vt[~good]
    unbounded = (norms == 0) | (np.any(np.abs(null) > 1e-6, axis=0) if null.size else False)
    meat_hac, meat_batch, widths = score_meats(Jw, rw, blocks)
    return Covariance(white=s2 * inv_s, hac=inv_s @ meat_hac @ inv_s,
                      batch=inv_s @ meat_batch @ inv_s, singular_values=sv,
                      unbounded=np.asarray(unbounded, dtype=bool), widths=widths)


def _natural(cov: Covariance, G: np.ndarray, boot: Bootstrap | None) -> dict[str, np.ndarray]:
    """Nominal, sandwich, bootstrap and robust standard errors of the parameter values, and
    the correlations (of the bootstrap when it ran, else of the sandwich), from those of the
    coordinates.

    The sandwich's correlations come from the more conservative of its two estimates (larger
    variances relative to the white-residual ones, summed over the parameters); each
    parameter's sandwich standard error is the larger of the two.
    """
    p = G.shape[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = [np.nansum(np.diag(c) / np.diag(cov.white)) for c in (cov.hac, cov.batch)]
    cov_corr = cov.hac if ratio[0] >= ratio[1] else cov.batch
    cw_nat = G @ cov.white @ G.T
    var_sandwich = np.maximum(np.diag(G @ cov.hac @ G.T), np.diag(G @ cov.batch @ G.T))
    internal_sandwich = np.maximum.reduce([np.diag(cov.hac), np.diag(cov.batch), np.zeros(p)])
    var_boot, internal_boot = np.zeros(p), np.zeros(p)
    corr_source = G @ cov_corr @ G.T
    if boot is not None:
        cb = G @ boot.covariance @ G.T
        var_boot, internal_boot = np.diag(cb), np.diag(boot.covariance)
        corr_source = cb
    # Unbounded directions: a parameter with any weight on a null direction (and F_S when
    # F_C is unbounded) has no finite standard error.
    unb = np.abs(G) @ cov.unbounded.astype(float) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        sd = np.sqrt(np.maximum(np.diag(corr_source), 0.0))
        corr = np.clip(corr_source / np.outer(sd, sd), -1.0, 1.0)
    np.fill_diagonal(corr, 1.0)
    corr[unb, :] = np.nan
    corr[:, unb] = np.nan
    robust = np.maximum(var_sandwich, var_boot)
    return {"se_white": np.sqrt(np.maximum(np.diag(cw_nat), 0.0)),
            "se_correlated": np.sqrt(np.maximum(var_sandwich, 0.0)),
            "se_bootstrap": np.sqrt(np.maximum(var_boot, 0.0)),
            "se_robust": np.sqrt(np.maximum(robust, 0.0)),
            "internal_white": np.sqrt(np.maximum(np.diag(cov.white), 0.0)),
            "internal_robust": np.sqrt(np.maximum(internal_sandwich, internal_boot)),
            "unbounded": unb, "correlation": corr}


def _interval(kind: str, est: float, se: float, se_internal: float, scale: float,
              z: float) -> tuple[float, float, float]:
    """(relative standard error, lower, upper) of the interval ±z standard errors, by kind.

    Multiplicative for a log-coordinate (its standard error is the relative one), clipped
    at F_S = F_C for the ratio, additive for the offset and the delay (relative to
    ``scale``: the mean F_C, one sample period).
    """
    if not math.isfinite(se) or not math.isfinite(se_internal):
        return math.inf, (0.0 if kind != "linear" else -math.inf), math.inf
    if kind == "log":
        rel = float(se_internal)
        # exp() overflows beyond ~709: such an interval is unbounded, not a number.
        span = z * rel
        lower = est * math.exp(-span) if span < 700 else 0.0
        upper = est * math.exp(span) if span < 700 else math.inf
    elif kind == "ratio":
        rel = se / est
        lower, upper = max(0.0, est - z * se), est + z * se
    else:
        rel = se / scale
        lower, upper = est - z * se, est + z * se
    return rel, lower, upper


def _partner(corr: np.ndarray, j: int, free: Sequence[str]) -> str:
    """The parameter most correlated with parameter j, if |ρ| > 0.95, in words."""
    if not np.isfinite(corr[j]).any():
        return ""
    others = [(abs(corr[j, k]), free[k]) for k in range(len(free)) if k != j
              and np.isfinite(corr[j, k])]
    if not others:
        return ""
    rho, other = max(others)
    if rho <= 0.95:
        return ""
    return (f"correlated with {parameter_label(other).split(' [')[0]}, "
            f"|ρ| = {text.fmt_number(rho, '.2f')}")


def _bound_reason(c: Coordinate, theta: float) -> str:
    """Why a parameter at a search bound says nothing: which bound it ran to."""
    bound = c.low if theta - c.low <= c.high - theta else c.high
    if c.kind == "ratio":
        return ("the fit runs to F_S = F_C: the record shows no Stribeck drop"
                if bound == 0.0 else "the fit runs to F_S = 4 F_C, the search bound")
    shown = math.exp(bound) if c.kind == "log" else bound
    unit = PARAMETER_INFO[base_name(c.name)][0]
    return f"the fit runs to the search bound {text.fmt_number(shown, '.3g')} {unit}"


def _verdict(c: Coordinate, theta: float, rel: float, count: float | None,
             presliding: float) -> tuple[str, str]:
    """(verdict, why) of one fitted parameter; see :data:`IDENTIFIED_REL_SE`."""
    at_bound = min(theta - c.low, c.high - theta) <= 1e-6 * max(1.0, c.high - c.low)
    if not math.isfinite(rel):
        return VERDICTS[2], "the record does not constrain it: its standard error is unbounded"
    if at_bound:
        return VERDICTS[2], _bound_reason(c, theta)
    if base_name(c.name) in ("sigma0", "sigma1") and count is not None and presliding < count:
        return VERDICTS[2], (f"the whole presliding range F_S/σ0 = "
                             f"{text.fmt_number(presliding * 1e6, '.3g')} µm is less than one "
                             f"encoder count, {text.fmt_number(count * 1e6, '.3g')} µm")
    size = (f"standard error {text.fmt_number(rel, '.2g')} sample periods"
            if base_name(c.name) == "delay" else f"relative standard error "
            f"{text.fmt_number(100 * rel, '.0f')} %")
    if rel <= IDENTIFIED_REL_SE:
        return VERDICTS[0], ""
    if rel <= WEAK_REL_SE:
        return VERDICTS[1], size
    return VERDICTS[2], size


def parameter_rows(names: Sequence[str], values: dict[str, float], fixed: dict[str, float],
                   coords: Sequence[Coordinate], theta: np.ndarray, cov: Covariance,
                   G: np.ndarray, *, count: float | None, presliding: float,
                   boot: Bootstrap | None = None,
                   sample_period: float = 1.0) -> tuple[list[dict[str, Any]], np.ndarray]:
    """One row per parameter (estimate, nominal and robust errors and intervals, verdict).

    Parameters
    ----------
    names : sequence of str
        Every parameter, fitted or fixed, in order.
    values : dict
        Name → value at the optimum (SI).
    fixed : dict
        The parameters held fixed.
    coords : sequence of Coordinate
        The free parameters, in the order of ``theta``.
    theta : ndarray
        The optimum in internal coordinates.
    cov : Covariance
        From :func:`covariance`.
    G : ndarray
        d(values of the free parameters)/dθ at the optimum.
    count : float or None
        The records' finest encoder count [m], if known.
    presliding : float
        The presliding range F_S/σ0 at the optimum [m].
    boot : Bootstrap, optional
        The bootstrap of re-fits; its intervals use Student's t with B − 1 degrees of
        freedom (the standard error is itself estimated from B replicates).
    sample_period : float
        [s]: the delay's "relative" standard error is in sample periods.

    Returns
    -------
    (list of dict, ndarray)
        The rows (keys ``name, label, estimate, se, se_white, se_correlated, se_bootstrap,
        lower, upper, lower_nominal, upper_nominal, rel_se, verdict, why``; ``se``,
        ``lower``, ``upper`` and ``rel_se`` the robust ones) and the correlation matrix of
        the free parameters (NaN where unbounded; every entry in [−1, 1]).
    """
    nat = _natural(cov, G, boot)
    free = [c.name for c in coords]
    fc_scale = float(np.mean([values[n] for n in names if base_name(n) == "Fc"]))
    z_robust = float(stats.t.ppf(0.975, boot.size - 1)) if boot is not None else Z95
    rows = []
    for name in names:
        label = parameter_label(name)
        if name in fixed:
            v = values[name]
            rows.append(dict(name=name, label=label, estimate=v, se=0.0, se_white=0.0,
                             se_correlated=0.0, se_bootstrap=0.0, lower=v, upper=v,
                             lower_nominal=v, upper_nominal=v, rel_se=0.0, verdict="fixed",
                             why="held at the given value"))
            continue
        j = free.index(name)
        est, c = values[name], coords[j]
        scale = sample_period if base_name(name) == "delay" else fc_scale
        sew, sec, seb = (float(nat[k][j]) for k in ("se_white", "se_correlated",
                                                       "se_bootstrap"))
        se = float(nat["se_robust"][j])
        if nat["unbounded"][j] or not math.isfinite(se):
            se = sew = sec = seb = math.inf
        _, lo_n, hi_n = _interval(c.kind, est, sew, float(nat["internal_white"][j]), scale, Z95)
        rel, lower, upper = _interval(c.kind, est, se, float(nat["internal_robust"][j]) if
                                      math.isfinite(se) else math.inf, scale, z_robust)
        verdict, why = _verdict(c, float(theta[j]), rel, count, presliding)
        rows.append(dict(name=name, label=label, estimate=est, se=se, se_white=sew,
                         se_correlated=sec, se_bootstrap=seb, lower=lower, upper=upper,
                         lower_nominal=lo_n, upper_nominal=hi_n, rel_se=rel, verdict=verdict,
                         why="; ".join(filter(None, (why, _partner(nat["correlation"], j,
                                                                    free))))))
    return rows, nat["correlation"]


def _downgrade(row: dict[str, Any], why: str) -> None:
    """Make a fitted parameter "not identifiable from this record", saying why first."""
    if row["verdict"] == "fixed":
        return
    row["verdict"] = VERDICTS[2]
    row["why"] = "; ".join(filter(None, (why, row["why"])))


def excitation_verdicts(rows: list[dict[str, Any]], excitations: Sequence[Excitation],
                        directional: bool, presliding: float) -> list[str]:
    """Apply what the records excite to the verdicts (``rows`` changed in place); the notes.

    - a direction no record slides in: its parameters (directional fit) are not
      identifiable; a symmetric fit's friction parameters say that they hold for the other
      direction only;
    - a direction with no break-away from rest: its F_S and v_s are not identifiable (a
      symmetric fit: when neither direction breaks away);
    - no reversal within the presliding range that the encoder sees (all records together):
      σ0 and σ1 are not identifiable.

    Returns
    -------
    list of str
        One note per rule that applied.
    """
    notes: list[str] = []
    excited = {s: any(e.side(s).excited for e in excitations) for s in (1, -1)}
    breaks = {s: any(e.side(s).breakaways > 0 for e in excitations) for s in (1, -1)}
    label = {1: "v > 0", -1: "v < 0"}
    friction = ("sigma2", "Fc", "Fs", "vs")
    for s in (1, -1):
        if excited[s]:
            continue
        other = label[-s]
        notes.append(f"no record slides with {label[s]}: the friction for {label[s]} is not "
                     f"excited" + ("" if directional else f"; the symmetric model's friction "
                                   f"is measured with {other} only"))
        for row in rows:
            if base_name(row["name"]) not in friction:
                continue
            if directional and side_of(row["name"]) == s:
                _downgrade(row, f"the record never slides with {label[s]}")
            elif not directional and row["verdict"] != "fixed":
                row["why"] = "; ".join(filter(None, (
                    f"measured with {other} only: the record never slides with {label[s]}",
                    row["why"])))
    for s in (1, -1):
        if not excited[s] or breaks[s] or (not directional and breaks[-s]):
            continue
        notes.append(f"no break-away from rest with {label[s]}: static friction "
                     + (f"for {label[s]} " if directional else "") + "is not excited")
        for row in rows:
            if base_name(row["name"]) in ("Fs", "vs") and (not directional
                                                            or side_of(row["name"]) == s):
                _downgrade(row, f"no break-away from rest with {label[s]} in the record")
    seen = sum(e.presliding_reversals(presliding) for e in excitations) \
        if math.isfinite(presliding) else 0
    if seen == 0:
        span = text.fmt_quantity(2 * presliding, "µm", ".3g", scale=1e6)
        notes.append(f"no reversal of motion within the presliding range (2 F_S/σ0 = {span} "
                     "at the estimate) that the encoder sees: σ0 and σ1 are not excited")
        for row in rows:
            if row["name"] in ("sigma0", "sigma1"):
                _downgrade(row, f"no presliding excitation: no reversal within 2 F_S/σ0 = "
                                f"{span} that the encoder sees")
    return notes


def check_against_glides(rows: list[dict[str, Any]],
                         glide_fit: SteadyStateFit | DirectionalSteadyStateFit | None,
                         directional: bool) -> None:
    """Compare the output-error F_C, σ2 with the glides' (independent data); widen if they differ.

    Two estimates of one quantity from different experiments that disagree by
    more than :data:`GLIDE_CONSISTENCY_Z` combined standard errors mean the
    model does not describe both (an unmodelled force, a parameter the record
    cannot pin down pulling the others): neither interval alone is honest, so
    the reported one spans both and the verdict says why. ``rows`` are changed in place.
    """
    if glide_fit is None:
        return
    sides: dict[str, SteadyStateFit]
    if directional and isinstance(glide_fit, DirectionalSteadyStateFit):
        sides = {"_pos": glide_fit.positive, "_neg": glide_fit.negative}
    elif not directional and isinstance(glide_fit, SteadyStateFit):
        sides = {"": glide_fit}
    else:
        return
    for row in rows:
        base, side = base_name(row["name"]), row["name"][len(base_name(row["name"])):]
        if base not in ("Fc", "sigma2") or side not in sides or row["verdict"] not in \
                VERDICTS[:2]:
            continue
        g = sides[side]
        value, se = getattr(g, base), getattr(g, base + "_se")
        z = abs(row["estimate"] - value) / math.hypot(row["se"], se)
        if z <= GLIDE_CONSISTENCY_Z:
            continue
        unit = PARAMETER_INFO[base][0]
        row["lower"] = min(row["lower"], value - Z95 * se)
        row["upper"] = max(row["upper"], value + Z95 * se)
        row["verdict"] = VERDICTS[1]
        row["why"] = (f"the steady glides give {text.fmt_number(value, '.4g')} ± "
                      f"{text.fmt_number(se, '.2g')} {unit} (eq. 5.8), "
                      f"{text.fmt_number(z, '.1f')} standard errors away: the model does not "
                      "fit both, so the interval spans both")


@dataclass(frozen=True)
class Misfit:
    """The residual of a fit against the encoder's quantisation noise (always computed).

    Attributes
    ----------
    rms : float
        RMS residual over every record [m].
    count : float or None
        The encoder count [m] (None: the position is not quantised).
    count_source : str
        ``"given"``, ``"read from the data"`` or ``"none"``.
    """

    rms: float
    count: float | None
    count_source: str

    @property
    def floor(self) -> float | None:
        """The encoder's quantisation noise count/√12 [m] (None without a count)."""
        return None if self.count is None else self.count / math.sqrt(12.0)

    @property
    def ratio(self) -> float | None:
        """rms / floor (None without a count)."""
        floor = self.floor
        return None if floor is None or floor == 0 else self.rms / floor

    @property
    def large(self) -> bool:
        """True when the ratio exceeds :data:`MISFIT_RATIO`."""
        return self.ratio is not None and self.ratio > MISFIT_RATIO

    def sentence(self) -> str:
        """The check in words."""
        rms = text.fmt_quantity(self.rms, "µm", ".3g", scale=1e6)
        if self.count is None:
            return (f"misfit: residual {rms} RMS; the position is not quantised (no common "
                    "step in its increments), so there is no encoder noise to compare it with")
        floor = text.fmt_quantity(self.floor, "µm", ".3g", scale=1e6)
        count = text.fmt_quantity(self.count, "µm", ".3g", scale=1e6)
        head = (f"misfit: residual {rms} RMS = {text.fmt_number(self.ratio, '.3g')} × the "
                f"encoder's quantisation noise ({floor} = one count of {count}/√12; count "
                f"{self.count_source})")
        if self.large:
            return head + ". " + self.warning()
        return head + ": the model explains the record down to the encoder's rounding"

    def warning(self) -> str:
        """What a large ratio means and what to try ("" when it is not large)."""
        if not self.large:
            return ""
        return ("WARNING: the model does not explain the record. A residual this far above "
                "the encoder's rounding means a model error (a force the model lacks: ripple "
                "or cogging along the track, a compliant drive, friction that differs by "
                "direction), a timing error (the input acted earlier or later than logged, "
                "or between samples differently: fit the delay, try input_hold='linear'), or "
                "an input that was not logged (a disturbance, an amplifier offset: fit a "
                "constant offset force, the offset option). The robust intervals include "
                "the misfit as if it were an unlogged random force; a structural error "
                "can still bias the estimates beyond them. The nominal intervals ignore it.")
