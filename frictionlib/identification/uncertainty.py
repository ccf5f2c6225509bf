"""Standard errors, intervals and verdicts of an output-error fit.

From the Jacobian J of the stacked residuals r at the optimum:

- :func:`covariance` — ``s² (JᵀJ)⁻¹`` (white residuals) and two sandwiches
  ``(JᵀJ)⁻¹ Ω (JᵀJ)⁻¹`` for correlated residuals, with the score covariance Ω by
  Newey–West out to each record's correlation length (:func:`correlation_length`) and by
  batch means over :data:`SCORE_BATCHES` stretches (:func:`score_meats`);
- :func:`parameter_rows` — per parameter the estimate, standard errors, 95 % interval and a
  verdict (:data:`VERDICTS`, by :data:`IDENTIFIED_REL_SE` and :data:`WEAK_REL_SE`, the
  search bounds and the encoder count), then :func:`check_against_glides` against the
  independent steady glides (:data:`GLIDE_CONSISTENCY_Z`).

The functions work in the fit's internal coordinates (logs of the positive parameters,
F_S/F_C − 1, the offset) and report in SI units.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .glides import DirectionalSteadyStateFit, SteadyStateFit
from .parameters import PARAMETER_INFO, Coordinate, base_name, parameter_label

__all__ = ["IDENTIFIED_REL_SE", "WEAK_REL_SE", "GLIDE_CONSISTENCY_Z", "VERDICTS", "Z95",
           "ROBUST_WEIGHT", "SCORE_BATCHES", "correlation_length", "score_meats", "Covariance",
           "covariance", "parameter_rows", "check_against_glides"]

#: Verdict rule, on the relative standard error (RSE) of a parameter — for the positive
#: parameters fitted in logs, the standard error of its logarithm: RSE ≤ 10 % "identified"
#: (95 % interval within about ±20 %); RSE ≤ 50 % "weakly identified" (interval within a
#: factor e^{±0.98} ≈ 2.7); above, or unbounded, or at a search bound, or (σ0, σ1) a
#: presliding range below one encoder count: "not identifiable from this record".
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

#: Contiguous batches per record of the batch-means score covariance.
SCORE_BATCHES: int = 20


def correlation_length(r: np.ndarray) -> int:
    """First lag at which the autocorrelation of r drops below 1/e (≥ 1, ≤ len/4).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> correlation_length(rng.normal(size=1000))            # white: one sample
    1
    >>> correlation_length(np.sin(np.arange(1000) / 50.0)) > 50
    True
    """
    n = r.size
    r = r - r.mean()
    denom = float(r @ r)
    if denom == 0 or n < 8:
        return 1
    # Autocorrelation by FFT (zero-padded: no wrap-around).
    f = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / denom
    below = np.nonzero(acf < 1.0 / math.e)[0]
    lag = int(below[0]) if below.size else n
    return int(min(max(lag, 1), max(1, n // 4)))


def score_meats(J: np.ndarray, r: np.ndarray,
                blocks: Sequence[slice]) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Two estimates of the covariance of the score Σ_t J_t r_t, summed over records.

    - Newey–West: the Bartlett-weighted autocovariance of the scores out to the
      record's residual correlation length (:func:`correlation_length`);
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
        for lag in range(1, L):
            G = S[lag:].T @ S[:-lag]
            hac += (1.0 - lag / L) * (G + G.T)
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


def _natural(cov: Covariance, G: np.ndarray) -> dict[str, np.ndarray]:
    """Standard errors and correlations of the parameter values from those of the coordinates.

    The correlation matrix comes from the more conservative of the two sandwiches (larger
    variances relative to the white-residual ones, summed over the parameters); each
    parameter's correlated standard error is the larger of the two.
    """
    p = G.shape[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = [np.nansum(np.diag(c) / np.diag(cov.white)) for c in (cov.hac, cov.batch)]
    cov_corr = cov.hac if ratio[0] >= ratio[1] else cov.batch
    cw_nat, cc_nat = G @ cov.white @ G.T, G @ cov_corr @ G.T
    var_corr_nat = np.maximum(np.diag(G @ cov.hac @ G.T), np.diag(G @ cov.batch @ G.T))
    # Unbounded directions: a parameter with any weight on a null direction (and F_S when
    # F_C is unbounded) has no finite standard error.
    unb = np.abs(G) @ cov.unbounded.astype(float) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        sd = np.sqrt(np.diag(cc_nat))
        corr = cc_nat / np.outer(sd, sd)
    corr[unb, :] = np.nan
    corr[:, unb] = np.nan
    return {"se_white": np.sqrt(np.maximum(np.diag(cw_nat), 0.0)),
            "se_correlated": np.sqrt(np.maximum(var_corr_nat, 0.0)),
            "se_internal": np.sqrt(np.maximum.reduce([np.diag(cov.white), np.diag(cov.hac),
                                                      np.diag(cov.batch), np.zeros(p)])),
            "unbounded": unb, "correlation": corr}


def _interval(kind: str, est: float, se: float, se_internal: float,
              fc_scale: float) -> tuple[float, float, float]:
    """(relative standard error, lower, upper) of the 95 % interval, by coordinate kind.

    Multiplicative for a log-coordinate (its standard error is the relative one), clipped
    at F_S = F_C for the ratio, additive for the offset (relative to the mean F_C).
    """
    if kind == "log":
        rel = float(se_internal)
        # exp() overflows beyond ~709: such an interval is unbounded, not a number.
        span = Z95 * rel
        lower = est * math.exp(-span) if span < 700 else 0.0
        upper = est * math.exp(span) if span < 700 else math.inf
    elif kind == "ratio":
        rel = se / est
        lower, upper = max(0.0, est - Z95 * se), est + Z95 * se
    else:
        rel = se / fc_scale
        lower, upper = est - Z95 * se, est + Z95 * se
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
    return f"correlated with {parameter_label(other).split(' [')[0]}, |ρ| = {rho:.2f}"


def _bound_reason(c: Coordinate, theta: float) -> str:
    """Why a parameter at a search bound says nothing: which bound it ran to."""
    bound = c.low if theta - c.low <= c.high - theta else c.high
    if c.kind == "ratio":
        return ("the fit runs to F_S = F_C: the record shows no Stribeck drop"
                if bound == 0.0 else "the fit runs to F_S = 4 F_C, the search bound")
    shown = math.exp(bound) if c.kind == "log" else bound
    unit = PARAMETER_INFO[base_name(c.name)][0]
    return f"the fit runs to the search bound {shown:.3g} {unit}"


def _verdict(c: Coordinate, theta: float, rel: float, count: float | None,
             presliding: float) -> tuple[str, str]:
    """(verdict, why) of one fitted parameter; see :data:`IDENTIFIED_REL_SE`."""
    at_bound = min(theta - c.low, c.high - theta) <= 1e-6 * max(1.0, c.high - c.low)
    if not math.isfinite(rel):
        return VERDICTS[2], "the record does not constrain it: its standard error is unbounded"
    if at_bound:
        return VERDICTS[2], _bound_reason(c, theta)
    if base_name(c.name) in ("sigma0", "sigma1") and count is not None and presliding < count:
        return VERDICTS[2], (f"the whole presliding range F_S/σ0 = {presliding * 1e6:.3g} µm "
                             f"is less than one encoder count, {count * 1e6:.3g} µm")
    if rel <= IDENTIFIED_REL_SE:
        return VERDICTS[0], ""
    if rel <= WEAK_REL_SE:
        return VERDICTS[1], f"relative standard error {100 * rel:.0f} %"
    return VERDICTS[2], f"relative standard error {100 * rel:.0f} %"


def parameter_rows(names: Sequence[str], values: dict[str, float], fixed: dict[str, float],
                   coords: Sequence[Coordinate], theta: np.ndarray, cov: Covariance,
                   G: np.ndarray, *, count: float | None,
                   presliding: float) -> tuple[list[dict[str, Any]], np.ndarray]:
    """One row per parameter (estimate, standard errors, interval, verdict) and correlations.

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

    Returns
    -------
    (list of dict, ndarray)
        The rows (keys ``name, label, estimate, se, se_white, se_correlated, lower, upper,
        rel_se, verdict, why``) and the correlation matrix of the free parameters (NaN
        where unbounded).
    """
    nat = _natural(cov, G)
    free = [c.name for c in coords]
    fc_scale = float(np.mean([values[n] for n in names if base_name(n) == "Fc"]))
    rows = []
    for name in names:
        label = parameter_label(name)
        if name in fixed:
            rows.append(dict(name=name, label=label, estimate=values[name], se=0.0,
                             se_white=0.0, se_correlated=0.0, lower=values[name],
                             upper=values[name], rel_se=0.0, verdict="fixed",
                             why="held at the given value"))
            continue
        j = free.index(name)
        est = values[name]
        sew, sec = float(nat["se_white"][j]), float(nat["se_correlated"][j])
        se = max(sew, sec)
        rel, lower, upper = _interval(coords[j].kind, est, se, nat["se_internal"][j], fc_scale)
        if nat["unbounded"][j] or not math.isfinite(se):
            se = sew = sec = rel = math.inf
            lower, upper = 0.0, math.inf
        verdict, why = _verdict(coords[j], float(theta[j]), rel, count, presliding)
        rows.append(dict(name=name, label=label, estimate=est, se=se, se_white=sew,
                         se_correlated=sec, lower=lower, upper=upper, rel_se=rel,
                         verdict=verdict,
                         why="; ".join(filter(None, (why, _partner(nat["correlation"], j,
                                                                    free))))))
    return rows, nat["correlation"]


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
        row["why"] = (f"the steady glides give {value:.4g} ± {se:.2g} {unit} (eq. 5.8), "
                      f"{z:.1f} standard errors away: the model does not fit both, so the "
                      "interval spans both")
