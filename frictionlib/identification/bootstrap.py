"""Intervals that survive misfit: a model-based bootstrap of re-fits, run through the batch kernel.

Why not only a sandwich. An open-loop output-error residual is the plant's response to what
the model does not have — an unlogged force, a timing error, the encoder's rounding —
integrated twice by the cart: a position error that wanders for the whole record, not a
noise with a short correlation. A Newey–West or batch-means sandwich estimates the score's
variance from the residual's own correlation within a bandwidth; a residual correlated over
the whole record has no such bandwidth, and the sandwich then understates the error (the
independent check of issue 25: intervals of m, σ2 and F_C 10–20 times too narrow).

What this module does instead (:func:`bootstrap`). The misfit is given a generating
mechanism and re-generated:

1. the excess of the residual over the encoder's rounding is attributed to an **unlogged
   force on the cart**, white at the sample rate (each sample period an independent
   Gaussian force, held over the period), of the RMS level at which re-fits of records
   generated with it leave the residual the real fit left (calibrated: a pilot batch of
   :data:`PILOT_REPLICATES` and the main batch, each level solved for by bisection);
2. ``replicates`` records are generated from the fitted model: its input replayed with
   a fresh draw of that force, the position read by an encoder of the record's count at a
   random phase (the count's unknown offset);
3. each is **re-fitted** by ``refit_steps`` Gauss–Newton steps from the estimate with the
   Jacobian of the real fit (Andrews 2002, "Higher-order improvements of a computationally
   attractive k-step bootstrap for extremum estimators": k steps suffice for the
   bootstrap's accuracy), each step's simulations one :func:`frictionlib.simulate_batch`;
4. the spread of the re-fitted parameters is the covariance.

The level in step 1 is estimated from one record whose residual wanders: it has few
independent stretches (ν ≈ n/(2 L) for a correlation length of L samples), and its mean
square is then uncertain by a factor χ²_ν/ν. Each replicate draws its own level from that
spread (``level_dof``), so that the intervals carry the uncertainty of the level as well (a
level fixed at its estimate gave intervals that covered the truth in about two records of
three in the coverage study of :mod:`~frictionlib.identification.coverage`).

It assumes that the misfit behaves like a random force entering with the input. A
timing error is removed before (the delay is a parameter); a structural error (a ripple,
compliance) is not random, and the intervals then widen by its size but need not cover
(notebook 05b, "plants that are not the model", measures which effects bias the parameters).

Coordinates are the fit's internal ones (logs, F_S/F_C − 1, the offset, the delay).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ._numerics import correlation_length

__all__ = ["PILOT_REPLICATES", "Bootstrap", "bootstrap", "pseudo_inverse", "BootstrapProblem"]

#: Replicates of the pilot batch that sets the disturbance's level before the main batch.
PILOT_REPLICATES: int = 8

#: Relative singular value below which a direction of the Jacobian is not determined.
RANK_TOLERANCE: float = 1e-10


class BootstrapProblem(Protocol):
    """What :func:`bootstrap` needs of the fit (an ``OutputErrorProblem``)."""

    records: tuple[Any, ...]
    closed: bool

    def simulate(self, thetas: np.ndarray, substep: float,
                 extras: Sequence[Sequence[np.ndarray | None]] | None = None, *,
                 executor: Any = None) -> list[list[np.ndarray | None]]:
        """Positions per θ, per record (None where a run diverged); ``executor``: where the
        batch runs (None: the problem's own)."""
        ...

    def lower(self) -> np.ndarray:
        """Lower bounds of θ."""
        ...

    def upper(self) -> np.ndarray:
        """Upper bounds of θ."""
        ...


@dataclass(frozen=True)
class Bootstrap:
    """The re-fits of :func:`bootstrap`.

    Attributes
    ----------
    replicates : ndarray, shape (B, p)
        The re-fitted internal coordinates.
    covariance : ndarray, shape (p, p)
        Their sample covariance.
    disturbance : float
        RMS of the unlogged force per sample period the misfit was attributed to [N]
        (0: the residual is the encoder's rounding alone).
    residual_rms : float
        The residual of the real fit [m] that the re-fits reproduce.
    refit_steps : int
    seed : int
    dropped : int
        Replicates left out because a run diverged.
    level_dof : float
        Effective degrees of freedom the disturbance's level was drawn with (∞: fixed).
    """

    replicates: np.ndarray
    covariance: np.ndarray
    disturbance: float
    residual_rms: float
    refit_steps: int
    seed: int
    dropped: int = 0
    level_dof: float = math.inf

    @property
    def size(self) -> int:
        """Number of replicates kept."""
        return int(self.replicates.shape[0])

    @property
    def se(self) -> np.ndarray:
        """Standard errors of the internal coordinates."""
        return np.sqrt(np.maximum(np.diag(self.covariance), 0.0))

    def correlation(self) -> np.ndarray:
        """The replicates' correlation matrix in [−1, 1] (NaN: a coordinate that never moved)."""
        sd = self.se
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.covariance / np.outer(sd, sd)
        c = np.clip(c, -1.0, 1.0)
        np.fill_diagonal(c, np.where(sd > 0, 1.0, np.nan))
        return c


def pseudo_inverse(J: np.ndarray) -> np.ndarray:
    """Truncated pseudo-inverse of J with columns scaled to unit norm (directions below
    :data:`RANK_TOLERANCE` of the largest singular value dropped), shape (p, n)."""
    norms = np.linalg.norm(J, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    u, sv, vt = np.linalg.svd(J / safe, full_matrices=False)
    keep = sv > RANK_TOLERANCE * (sv[0] if sv.size else 0.0)
    return ((vt[keep].T / sv[keep]) @ u[:, keep].T) / safe[:, None]


class _Replicates:
    """Generated records, all replicates at once: rows of (B, n) arrays over the stacked
    records, and the residual left by a one-step re-fit of each (one matrix product)."""

    def __init__(self, base: list[np.ndarray], moves: list[list[np.ndarray]],
                 counts: Sequence[float | None], phases: np.ndarray, closed: bool,
                 J: np.ndarray, pinv: np.ndarray) -> None:
        sizes = [x.size for x in base]
        self.blocks = np.cumsum([0] + sizes)
        self.base = np.concatenate(base)
        self.moves = (np.array([np.concatenate(mv) for mv in moves]) if moves
                      else np.zeros((0, self.base.size)))
        # Per sample: the encoder's count (NaN: exact) and each replicate's phase.
        self.count = np.concatenate([np.full(m, np.nan if q is None else float(q))
                                     for m, q in zip(sizes, counts)])
        self.phase = np.repeat(np.asarray(phases, dtype=float).reshape(len(moves), len(sizes)),
                               sizes, axis=1)
        self.closed, self.J, self.pinv = closed, J, pinv

    @property
    def size(self) -> int:
        """Replicates held."""
        return int(self.moves.shape[0])

    def measured(self, scales: np.ndarray) -> np.ndarray:
        """Every replicate's measured positions (B, n) [m], its disturbance's response scaled
        by ``scales[b]``: the encoder's reading floor(x/count + phase)·count."""
        x = self.base + np.asarray(scales, dtype=float)[:, None] * self.moves
        exact = np.isnan(self.count)
        if exact.all():
            return x
        q = np.where(exact, 1.0, self.count)
        return np.where(exact, x, np.floor(x / q + self.phase) * q)

    def errors(self, positions: np.ndarray, measured: np.ndarray) -> np.ndarray:
        """Simulated − measured (B, n) [m], open loop less each record's mean (its start
        offset)."""
        e = positions - measured
        if not self.closed:
            for a, b in zip(self.blocks[:-1], self.blocks[1:]):
                e[:, a:b] -= e[:, a:b].mean(axis=1, keepdims=True)
        return e

    def left(self, e: np.ndarray) -> np.ndarray:
        """What a one-step re-fit leaves of the errors e (B, n): e − J J⁺ e per row."""
        return e - (e @ self.pinv.T) @ self.J.T

    def refit_mean_square(self, scale: float) -> float:
        """Mean square residual left by the one-step re-fits of the replicates at ``scale``."""
        if self.size == 0:
            return 0.0
        left = self.left(self.errors(self.base, self.measured(np.full(self.size, scale))))
        return float(np.mean(left**2))

    def excess_dof(self) -> float:
        """Effective degrees of freedom of the disturbance's response left after a re-fit:
        Σ n/(2 L) over the records, L its correlation length [samples], averaged over the
        replicates."""
        if self.size == 0:
            return 2.0
        left = self.left(self.errors(self.moves, np.zeros_like(self.moves)))
        dofs = [sum((b - a) / (2.0 * correlation_length(row[a:b]))
                    for a, b in zip(self.blocks[:-1], self.blocks[1:])) for row in left]
        return float(np.mean(dofs))

    def calibrate(self, target: float) -> float:
        """The scale at which the re-fits leave the target mean square (bisection; ≥ 0)."""
        if self.refit_mean_square(0.0) >= target:
            return 0.0
        hi = 1.0
        while self.refit_mean_square(hi) < target and hi < 1e6:
            hi *= 2.0
        lo = 0.0 if hi <= 1.0 else hi / 2.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if self.refit_mean_square(mid) < target:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-3 * hi:
                break
        return 0.5 * (lo + hi)


def _responses(problem: BootstrapProblem, theta: np.ndarray, substep: float,
               base: list[np.ndarray], unit: list[list[np.ndarray]],
               level: float, executor: Any = None) -> list[list[np.ndarray] | None]:
    """Each draw's position response to ``level`` × its unit force: x(θ, u + d) − x(θ, u)."""
    extras = [[level * d for d in draw] for draw in unit]
    runs = problem.simulate(np.repeat(theta[None, :], len(unit), axis=0), substep, extras,
                            executor=executor)
    out: list[list[np.ndarray] | None] = []
    for run in runs:
        if any(x is None for x in run):
            out.append(None)
        else:
            out.append([x - b for x, b in zip(run, base) if x is not None])
    return out


def _draws(rng: np.random.Generator, sizes: Sequence[int], n: int) -> list[list[np.ndarray]]:
    return [[rng.standard_normal(m) for m in sizes] for _ in range(n)]


def bootstrap(problem: BootstrapProblem, theta: np.ndarray, J: np.ndarray,
              residual: np.ndarray, *, substep: float, counts: Sequence[float | None],
              level_guess: float, replicates: int = 40, refit_steps: int = 2, seed: int = 0,
              level_dof: float | None = None, executor: Any = None,
              progress: Callable[[str], Any] | None = None) -> Bootstrap:
    """Covariance of the estimate by re-fitting records generated with the misfit (see above).

    Parameters
    ----------
    problem : BootstrapProblem
        The fit (simulates the records at any θ, with an unlogged force).
    theta : ndarray
        The estimate (internal coordinates).
    J : ndarray, shape (n, p)
        Jacobian of the stacked residuals at ``theta``.
    residual : ndarray, shape (n,)
        The residuals there [m].
    substep : float
        Integrator sub-step [s].
    counts : sequence of float or None
        Each record's encoder count [m] (None: an exact position).
    level_guess : float
        A first guess of the disturbance's RMS force per sample [N] for the pilot batch.
    replicates : int
        Records generated and re-fitted (≥ 10).
    refit_steps : int
        Gauss–Newton steps per re-fit (≥ 1; each after the first costs one batch).
    seed : int
        Seed of the draws (forces and encoder phases).
    level_dof : float, optional
        Effective degrees of freedom ν of the residual the level is calibrated on (about
        n/(2 L) for n samples correlated over L). The level is itself an estimate from one
        record: each replicate's level is drawn as the calibrated one times √(ν/χ²_ν), the
        spread of a variance estimated with ν degrees of freedom, so that the intervals
        carry the uncertainty of the level too. Default: from the correlation length of the
        disturbance's response left after the re-fit (:meth:`_Replicates.excess_dof`).
    executor : dask.distributed.Client, concurrent.futures.Executor or str, optional
        Where the re-fits' simulations run: passed on to :func:`frictionlib.simulate_batch`
        (:mod:`frictionlib.simulation.distributed`: chunks of scenarios on the executor's
        workers, the records identical to the local run's, bit for bit, and in order), so
        the re-fits are the local ones. None (default): the problem's own (``identify``'s
        ``executor``), else this process.
    progress : callable, optional
        ``progress(message)`` after each batch.

    Returns
    -------
    Bootstrap
    """
    if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 10:
        raise ValueError(f"bootstrap: replicates = {replicates!r} must be an integer >= 10 "
                         "(fewer cannot estimate a covariance)")
    if isinstance(refit_steps, bool) or not isinstance(refit_steps, int) or refit_steps < 1:
        raise ValueError(f"bootstrap: refit_steps = {refit_steps!r} must be an integer >= 1")
    rng = np.random.default_rng(seed)
    sizes = [r.n for r in problem.records]
    base_run = problem.simulate(theta[None, :], substep, executor=executor)[0]
    if any(x is None for x in base_run):
        raise ValueError("bootstrap: the fitted model diverges on its own record")
    base = [x for x in base_run if x is not None]
    pinv = pseudo_inverse(J)
    target = float(residual @ residual) / residual.size
    say = progress or (lambda message: None)

    def batch(n: int, level: float) -> tuple[_Replicates, int]:
        phases = (np.zeros((n, len(sizes))) if problem.closed
                  else rng.uniform(0.0, 1.0, (n, len(sizes))))
        unit = _draws(rng, sizes, n)
        if level > 0:
            moves = _responses(problem, theta, substep, base, unit, level, executor)
        else:
            moves = [[np.zeros(m) for m in sizes] for _ in range(n)]
        kept = [k for k, mv in enumerate(moves) if mv is not None]
        good = [mv for mv in moves if mv is not None]
        return _Replicates(base, good, counts, phases[kept], problem.closed, J, pinv), n - len(kept)

    quiet, _ = batch(PILOT_REPLICATES, 0.0)
    level = 0.0
    if quiet.refit_mean_square(0.0) < target and level_guess > 0:
        pilot, _ = batch(PILOT_REPLICATES, level_guess)
        level = level_guess * pilot.calibrate(target)
        say(f"robust intervals: pilot batch of {PILOT_REPLICATES} sets the unlogged force at "
            f"{level:.3g} N RMS per sample")
    main, dropped = batch(replicates, level)
    scale = main.calibrate(target) if level > 0 else 0.0
    say(f"robust intervals: {main.size} records generated from the fit")
    lo, hi = problem.lower(), problem.upper()
    if scale > 0:
        nu = max(float(level_dof if level_dof is not None else main.excess_dof()), 2.0)
        spread = np.sqrt(nu / rng.chisquare(nu, main.size))
    else:
        nu, spread = math.inf, np.ones(main.size)
    measured = main.measured(scale * spread)
    current = np.clip(theta - main.errors(main.base, measured) @ pinv.T, lo, hi)
    for step in range(2, refit_steps + 1):
        runs = problem.simulate(current, substep, executor=executor)
        ok = [b for b, run in enumerate(runs) if all(x is not None for x in run)]
        if ok:
            positions = np.array([np.concatenate([x for x in runs[b] if x is not None])
                                  for b in ok])
            current[ok] = np.clip(current[ok] - main.errors(positions, measured[ok]) @ pinv.T,
                                  lo, hi)
        say(f"robust intervals: re-fit step {step} of {refit_steps} done")
    cov = np.atleast_2d(np.cov(current, rowvar=False))
    return Bootstrap(replicates=current, covariance=cov, disturbance=level * scale,
                     residual_rms=math.sqrt(target), refit_steps=refit_steps, seed=seed,
                     dropped=dropped, level_dof=nu)
