"""Steady glides, thesis eqs. (5.7)–(5.8): the least squares of F_C, F_S, σ2 (ERRATA E1).

- :func:`steady_state_regressor` — the rows a(v) of eq. (5.7), corrected sign (E1);
- :func:`fit_steady_state` — eq. (5.8) for both directions at once, with standard errors
  that stay honest when one glide carries a parameter (HC3);
- :func:`fit_steady_state_directional` — the same per direction (thesis §5.4, §8.2);
- :func:`scan_stribeck_velocity` — the residual against the hand-picked v_s (§5.3);
- :func:`find_glides` — the steady glides inside a :class:`~frictionlib.records.Record`.

SI units throughout: m/s, N, N·s/m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import pandas as pd

from ..params import DirectionalLuGre, LuGre, validate_number
from ..records import Record
from ._numerics import as_1d, ols

__all__ = ["MIN_STRIBECK_WEIGHT", "steady_state_regressor", "SteadyStateFit",
           "fit_steady_state", "DirectionalSteadyStateFit", "fit_steady_state_directional",
           "StribeckScan", "scan_stribeck_velocity", "find_glides"]

#: Smallest useful max_i e^{−(v_i/v_s)²}: below it the F_S column changes no
#: prediction by more than this fraction of (F_S − F_C), far below any force
#: resolution, so F_S is reported as not identifiable instead of as a number
#: amplified by 1/e (the thesis's "F_S found by extrapolation", §5.3).
MIN_STRIBECK_WEIGHT: float = 1e-3



def steady_state_regressor(v: Any, vs: float, delta: float = 2.0) -> np.ndarray:
    """Rows a(v) of eq. (5.7) for both signs of v (ERRATA E1).

    ``F_ss = a(v)ᵀ [F_C, F_S, σ2]`` with
    ``a = [(1 − e) sgn v, e sgn v, v]`` and ``e = exp(−|v/v_s|^δ)``, i.e.
    ``F_ss = (F_C + (F_S − F_C) e) sgn v + σ2 v`` — the printed (5.2), (5.6)
    have ``+`` where ``−`` belongs (ERRATA E1); the vector ``a`` printed
    after (5.6) is the correct one.

    Parameters
    ----------
    v : array_like
        Steady velocities [m/s], nonzero.
    vs : float
        Stribeck velocity v_s [m/s], > 0.
    delta : float
        Stribeck exponent δ (2 in the thesis).

    Returns
    -------
    ndarray, shape (n, 3)

    Examples
    --------
    At v = v_s the Stribeck weight is e^{−1}; at −0.1 m/s only Coulomb and viscous remain:

    >>> steady_state_regressor([0.005, -0.1], 0.005).round(4).tolist()
    [[0.6321, 0.3679, 0.005], [-1.0, -0.0, -0.1]]
    """
    v = as_1d("v", v, "steady_state_regressor")
    vs = validate_number("steady_state_regressor", "vs", vs, low=0, low_open=True,
                         allowed="Stribeck velocity must be > 0 m/s")
    delta = validate_number("steady_state_regressor", "delta", delta, low=0, low_open=True,
                            allowed="Stribeck exponent must be > 0")
    if np.any(v == 0):
        raise ValueError("steady_state_regressor: v contains zeros; a glide has a nonzero "
                         "steady velocity (sgn v must be ±1)")
    e = np.exp(-np.abs(v / vs) ** delta)
    s = np.sign(v)
    return np.column_stack([(1.0 - e) * s, e * s, v])


@dataclass(frozen=True)
class SteadyStateFit:
    """Result of the steady-glide least squares, eqs. (5.7)–(5.8).

    Attributes
    ----------
    Fc, Fs : float
        Coulomb and static friction [N]; when the glides carry no Stribeck
        information (``Fs_identifiable`` false) ``Fs`` is set to ``Fc`` (no
        Stribeck drop) with ``Fs_se = inf``.
    sigma2 : float
        Viscous coefficient σ2 [N·s/m].
    Fc_se, Fs_se, sigma2_se : float
        Standard errors [N, N, N·s/m]: per parameter the larger of the
        classical ``s² (AᵀA)⁻¹`` (``s² = ‖r‖²/(n − p)``) and the HC3 sandwich
        estimate, which does not assume equal errors and stays honest when a
        parameter rests on one glide (F_S, when a single glide reaches the
        Stribeck region: its error cannot show in the residuals); ∞ for a
        parameter that is not identifiable.
    vs, delta : float
        The Stribeck velocity [m/s] and exponent the regressor was built with.
    residuals : ndarray
        ``F − A θ`` [N], one per glide.
    rms_residual : float
        ``‖r‖/√n`` [N].
    condition_number : float
        2-norm condition number of the matrix actually solved.
    Fs_identifiable : bool
        False when max e^{−|v/v_s|^δ} < :data:`MIN_STRIBECK_WEIGHT`: F_S was
        then dropped from the regressor (the limit v_s → 0) and F_C, σ2 come
        from the two remaining columns.
    n : int
        Number of glides.
    """

    Fc: float
    Fs: float
    sigma2: float
    Fc_se: float
    Fs_se: float
    sigma2_se: float
    vs: float
    delta: float
    residuals: np.ndarray
    rms_residual: float
    condition_number: float
    Fs_identifiable: bool
    n: int

    def to_lugre(self, sigma0: float = 1e5, sigma1: float = 495.0) -> LuGre:
        """A :class:`LuGre` with these steady-state values and the given σ0 [N/m], σ1 [N·s/m].

        If F_S is not identifiable it is F_C (no Stribeck drop).
        """
        Fs = self.Fs if self.Fs_identifiable else self.Fc
        return LuGre(sigma0=sigma0, sigma1=sigma1, sigma2=self.sigma2, Fc=self.Fc,
                     Fs=max(Fs, self.Fc), vs=self.vs, delta=self.delta)


def _check_glides(v: Any, F: Any, owner: str) -> tuple[np.ndarray, np.ndarray]:
    v = as_1d("v", v, owner)
    F = as_1d("F", F, owner)
    if v.shape != F.shape:
        raise ValueError(f"{owner}: v has {v.size} values but F has {F.size}; one force per "
                         "steady velocity is required")
    return v, F


def fit_steady_state(v: Any, F: Any, vs: float, delta: float = 2.0, *,
                     min_stribeck_weight: float = MIN_STRIBECK_WEIGHT) -> SteadyStateFit:
    """Least-squares F_C, F_S, σ2 from steady glides, eqs. (5.7)–(5.8) with ERRATA E1.

    Solves ``F_ss = A x`` for ``x = [F_C, F_S, σ2]`` with the rows of
    :func:`steady_state_regressor` — the same model for both signs of v
    (symmetric friction). In a steady glide ``m ẍ = 0`` so ``F_ss = K u``
    (eq. 5.1).

    Parameters
    ----------
    v : array_like
        Steady velocities [m/s], nonzero, either sign.
    F : array_like
        Steady friction forces [N] (``K u`` of each glide), same length.
    vs : float
        Stribeck velocity [m/s] (chosen by hand in the thesis; see
        :func:`scan_stribeck_velocity`).
    delta : float
        Stribeck exponent δ.
    min_stribeck_weight : float
        See :data:`MIN_STRIBECK_WEIGHT`.

    Returns
    -------
    SteadyStateFit

    Raises
    ------
    ValueError
        On mismatched or non-finite input, zero velocities, or fewer glides
        than parameters + 1 (no residual left to estimate the uncertainty).

    Examples
    --------
    Exact glides of the §5.4 model, two of them inside the Stribeck region, give back
    F_C, F_S and σ2:

    >>> from frictionlib.friction import steady_state_friction
    >>> v = np.array([-0.3, -0.1, -0.005, -0.002, 0.002, 0.005, 0.1, 0.3])
    >>> fit = fit_steady_state(v, steady_state_friction(LuGre(), v), vs=0.005)
    >>> round(fit.Fc, 6), round(fit.Fs, 6), round(fit.sigma2, 6), fit.Fs_identifiable
    (2.0, 2.15, 4.6, True)

    Glides far above v_s carry no information on F_S, and the fit says so:

    >>> fast = np.array([-0.3, -0.1, -0.05, 0.05, 0.1, 0.3])
    >>> fit = fit_steady_state(fast, steady_state_friction(LuGre(), fast), vs=0.005)
    >>> fit.Fs_identifiable, fit.Fs_se
    (False, inf)
    """
    owner = "fit_steady_state"
    v, F = _check_glides(v, F, owner)
    weight = validate_number(owner, "min_stribeck_weight", min_stribeck_weight, low=0,
                             allowed="must be >= 0")
    A = steady_state_regressor(v, vs, delta)
    identifiable = float(np.max(A[:, 1] * np.sign(v))) >= weight
    cols = [0, 1, 2] if identifiable else [0, 2]
    if v.size < len(cols) + 1:
        raise ValueError(f"{owner}: {v.size} glides for {len(cols)} parameters; at least "
                         f"{len(cols) + 1} are needed to estimate the uncertainty")
    # Without F_S the first column (1 − e) sgn v is sgn v to within the weight: the
    # Coulomb-plus-viscous limit of (5.2).
    theta, se, resid, _, cond, _ = ols(A[:, cols], F, robust=True)
    if identifiable:
        Fc, Fs, s2 = theta
        Fc_se, Fs_se, s2_se = se
    else:
        (Fc, s2), (Fc_se, s2_se) = theta, se
        # No information on F_S: report the no-Stribeck-drop value F_S = F_C with an
        # infinite standard error, so that the estimate is finite but claims nothing.
        Fs, Fs_se = Fc, math.inf
    return SteadyStateFit(Fc=float(Fc), Fs=float(Fs), sigma2=float(s2), Fc_se=float(Fc_se),
                          Fs_se=float(Fs_se), sigma2_se=float(s2_se), vs=float(vs),
                          delta=float(delta), residuals=resid,
                          rms_residual=float(np.sqrt(np.mean(resid**2))),
                          condition_number=cond, Fs_identifiable=bool(identifiable), n=v.size)


@dataclass(frozen=True)
class DirectionalSteadyStateFit:
    """Separate steady-state fits for v > 0 and v < 0 (thesis §5.4, §8.2).

    Attributes
    ----------
    positive, negative : SteadyStateFit
        Fits on the glides of each sign; the negative one is fitted on
        (−v, −F) so its F_C, F_S, σ2 are magnitudes, comparable with the
        positive ones.
    difference : dict
        ``{"Fc", "Fs", "sigma2"}`` → positive − negative [N, N, N·s/m].
    difference_se : dict
        Standard errors of the differences (independent fits: root sum of squares).
    z_scores : dict
        difference / difference_se (NaN where a parameter is not identifiable).
    """

    positive: SteadyStateFit
    negative: SteadyStateFit
    difference: dict[str, float]
    difference_se: dict[str, float]
    z_scores: dict[str, float]

    def direction_dependent(self, z_threshold: float = 3.0) -> bool:
        """Whether any parameter differs between directions by > ``z_threshold`` standard errors."""
        return any(abs(z) > z_threshold for z in self.z_scores.values() if math.isfinite(z))

    def to_lugre(self, sigma0: float = 1e5, sigma1: float = 495.0) -> DirectionalLuGre:
        """A :class:`DirectionalLuGre` with these values and the given σ0 [N/m], σ1 [N·s/m]."""
        return DirectionalLuGre(self.positive.to_lugre(sigma0, sigma1),
                                self.negative.to_lugre(sigma0, sigma1))


def fit_steady_state_directional(v: Any, F: Any, vs: float | tuple[float, float],
                                 delta: float = 2.0, *,
                                 min_stribeck_weight: float = MIN_STRIBECK_WEIGHT
                                 ) -> DirectionalSteadyStateFit:
    """Direction-dependent F_C, F_S, σ2: eq. (5.8) on each sign of v separately.

    Parameters
    ----------
    v, F : array_like
        Steady velocities [m/s] and forces [N]; both signs must be present,
        each with at least 4 glides.
    vs : float or (float, float)
        Stribeck velocity [m/s], or (v_s for v > 0, v_s for v < 0).
    delta : float
        Stribeck exponent δ.
    min_stribeck_weight : float
        See :data:`MIN_STRIBECK_WEIGHT`.

    Returns
    -------
    DirectionalSteadyStateFit
    """
    owner = "fit_steady_state_directional"
    v, F = _check_glides(v, F, owner)
    if np.ndim(vs) == 0:
        vs_pos = vs_neg = cast(float, vs)
    else:
        pair = list(cast(Sequence[float], vs))
        if len(pair) != 2:
            raise ValueError(f"{owner}: vs = {vs!r}; give one value or (vs_pos, vs_neg)")
        vs_pos, vs_neg = pair
    pos, neg = v > 0, v < 0
    if pos.sum() < 4 or neg.sum() < 4:
        raise ValueError(f"{owner}: {int(pos.sum())} glides with v > 0 and {int(neg.sum())} "
                         "with v < 0; each direction needs at least 4")
    fit_p = fit_steady_state(v[pos], F[pos], vs_pos, delta, min_stribeck_weight=min_stribeck_weight)
    fit_n = fit_steady_state(-v[neg], -F[neg], vs_neg, delta,
                             min_stribeck_weight=min_stribeck_weight)
    diff, diff_se, z = {}, {}, {}
    for name in ("Fc", "Fs", "sigma2"):
        diff[name] = getattr(fit_p, name) - getattr(fit_n, name)
        diff_se[name] = math.hypot(getattr(fit_p, name + "_se"), getattr(fit_n, name + "_se"))
        ok = math.isfinite(diff[name]) and math.isfinite(diff_se[name]) and diff_se[name] > 0
        z[name] = diff[name] / diff_se[name] if ok else math.nan
    return DirectionalSteadyStateFit(fit_p, fit_n, diff, diff_se, z)


@dataclass(frozen=True)
class StribeckScan:
    """Residual of eq. (5.8) as a function of the hand-picked v_s.

    Attributes
    ----------
    vs : ndarray
        The scanned Stribeck velocities [m/s].
    rms_residual : ndarray
        RMS residual [N] of the fit at each v_s.
    Fs_identifiable : ndarray of bool
        Whether F_S was estimable at each v_s.
    fits : tuple of SteadyStateFit
        The fit at each v_s.
    best_vs : float
        The v_s of the smallest residual [m/s]. When the residual is flat
        (glides far above v_s) this choice means nothing: look at the curve.
    """

    vs: np.ndarray
    rms_residual: np.ndarray
    Fs_identifiable: np.ndarray
    fits: tuple[SteadyStateFit, ...]
    best_vs: float


def scan_stribeck_velocity(v: Any, F: Any, vs_values: Any,
                           delta: float = 2.0) -> StribeckScan:
    """Fit eq. (5.8) for each v_s in ``vs_values`` and tabulate the residual.

    The thesis picks v_s by hand (0.01 m/s, later 0.005 m/s, §5.3): glides
    far faster than v_s carry no information on it, which this scan makes
    visible as a flat residual.

    Parameters
    ----------
    v, F : array_like
        Steady velocities [m/s] and forces [N].
    vs_values : array_like
        Stribeck velocities to try [m/s], all > 0.
    delta : float
        Stribeck exponent δ.

    Returns
    -------
    StribeckScan
    """
    grid = as_1d("vs_values", vs_values, "scan_stribeck_velocity")
    if np.any(grid <= 0):
        raise ValueError("scan_stribeck_velocity: every v_s must be > 0 m/s")
    fits = tuple(fit_steady_state(v, F, float(vs), delta) for vs in grid)
    rms = np.array([f.rms_residual for f in fits])
    return StribeckScan(vs=grid, rms_residual=rms,
                        Fs_identifiable=np.array([f.Fs_identifiable for f in fits]),
                        fits=fits, best_vs=float(grid[int(np.argmin(rms))]))


def find_glides(record: Record, *, min_duration: float = 0.5, tolerance: float = 0.02,
                min_counts: float = 20) -> pd.DataFrame:
    """Steady glides inside a record: constant input long enough for a constant velocity.

    A glide is a run of at least ``min_duration`` seconds of identical input
    samples (a DAC holds its level exactly) whose second half moves at a
    constant velocity: the velocities fitted to its two quarters agree within
    ``tolerance`` (relative) and it travels at least ``min_counts`` encoder
    counts. Its steady friction is the drive force (eq. 5.1 with ẍ = 0).

    Parameters
    ----------
    record : Record
    min_duration : float
        [s], > 0.
    tolerance : float
        Relative velocity change allowed over the window, > 0.
    min_counts : float
        Travel over the window in encoder counts (or in 1 µm units without
        an encoder), > 0.

    Returns
    -------
    pandas.DataFrame
        ``t_start``, ``t_stop`` [s] of each window, ``v_ss`` [m/s], ``F_ss``
        [N]; empty when there are none.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(2000) / 1000.0
    >>> x = np.where(t < 1, 0.0, 0.1 * (t - 1))       # glides at 0.1 m/s after t = 1 s
    >>> rec = Record(t=t, x=x, force=np.where(t < 1, 0.0, 2.5))
    >>> find_glides(rec)[["v_ss", "F_ss"]].round(3).values.tolist()
    [[0.1, 2.5]]
    """
    if not isinstance(record, Record):
        raise ValueError(f"find_glides: record = {record!r} must be a Record")
    min_duration = validate_number("find_glides", "min_duration", min_duration, low=0,
                                   low_open=True, allowed="must be > 0 s")
    tolerance = validate_number("find_glides", "tolerance", tolerance, low=0, low_open=True,
                                allowed="must be > 0")
    a = record.input
    F = record.drive_force
    edges = np.nonzero(np.diff(a) != 0)[0] + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [a.size]])
    need = int(math.ceil(min_duration * record.sample_rate))
    count = record.resolution if record.resolution is not None else 1e-6
    rows = []
    for i0, i1 in zip(starts, stops):
        if i1 - i0 < need or F[i0] == 0:
            continue
        w0 = i0 + (i1 - i0) // 2
        t, x = record.t[w0:i1], record.x[w0:i1]
        if abs(x[-1] - x[0]) < min_counts * count:
            continue
        half = t.size // 2
        v1 = np.polyfit(t[:half], x[:half], 1)[0]
        v2 = np.polyfit(t[half:], x[half:], 1)[0]
        v = np.polyfit(t, x, 1)[0]
        if np.sign(v) != np.sign(F[i0]) or abs(v2 - v1) > tolerance * abs(v):
            continue
        rows.append({"t_start": float(t[0]), "t_stop": float(t[-1]), "v_ss": float(v),
                     "F_ss": float(F[i0])})
    return pd.DataFrame(rows, columns=["t_start", "t_stop", "v_ss", "F_ss"])
