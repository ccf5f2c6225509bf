"""Levenberg–Marquardt on several starts at once, every evaluation of a step in one batch.

The output-error fit spends its time simulating records. :func:`lockstep_lm` runs the
seeded starts side by side so that each round of simulations is one call of the caller's
``evaluate`` (one :func:`frictionlib.simulate_batch` on all cores): first the forward-
difference Jacobian columns of every running start, then three trial steps per start (the
damping λ/10, λ and 10 λ, of which the best is kept). The method is Moré's scaled
Levenberg–Marquardt (Moré 1978, "The Levenberg–Marquardt algorithm: implementation and
theory"): the scaling D is the running maximum of the column norms of J, as in MINPACK and
``scipy.optimize.least_squares(x_scale="jac")``; bounds are kept by fixing a coordinate at a
bound whose gradient points outwards and clipping the others (a projected step).

Coordinates are the caller's (the fit's internal ones: logs, ratios, the offset and the
delay); ``evaluate`` returns residuals, one row per parameter vector.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["StartResult", "lockstep_lm", "forward_jacobians", "TRIAL_FACTORS"]

#: The damping factors tried per step, relative to each start's current λ.
TRIAL_FACTORS: tuple[float, ...] = (0.1, 1.0, 10.0)

#: Largest damping before a start is declared stuck (no step of any size lowers the cost).
_MAX_DAMPING = 1e12


@dataclass
class StartResult:
    """One start of :func:`lockstep_lm` (the attributes of a ``scipy`` ``OptimizeResult``).

    Attributes
    ----------
    x : ndarray
        The optimum found, in the caller's coordinates.
    fun : ndarray
        Residuals there.
    cost : float
        ½‖fun‖².
    nfev : int
        Residual evaluations spent on this start (Jacobian columns included).
    iterations : int
        Accepted steps.
    status : str
        Why it stopped: "converged (cost)", "converged (step)", "no decrease",
        "iteration limit".
    """

    x: np.ndarray
    fun: np.ndarray
    cost: float
    nfev: int = 0
    iterations: int = 0
    status: str = "running"
    damping: float = 1e-3
    scale: np.ndarray = field(default_factory=lambda: np.zeros(0))
    jac: np.ndarray | None = None

    @property
    def done(self) -> bool:
        """True once the start stopped."""
        return self.status != "running"


def forward_jacobians(evaluate: Callable[[np.ndarray], np.ndarray], points: np.ndarray,
                      residuals: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                      steps: np.ndarray) -> list[np.ndarray]:
    """Forward-difference Jacobians at each of ``points`` (rows), all columns in one batch.

    A column steps backwards where the forward step would leave the bounds.

    Returns
    -------
    list of ndarray
        One (n, p) Jacobian per point.
    """
    points = np.atleast_2d(points)
    k, p = points.shape
    shifted = np.repeat(points, p, axis=0)
    h = np.tile(steps, k).astype(float)
    cols = np.tile(np.arange(p), k)
    ahead = shifted[np.arange(k * p), cols] + h
    h = np.where(ahead > np.tile(hi, k), -h, h)
    shifted[np.arange(k * p), cols] += h
    values = evaluate(shifted)
    out = []
    for i in range(k):
        block = values[i * p:(i + 1) * p]
        out.append(((block - residuals[i]) / h[i * p:(i + 1) * p, None]).T)
    return out


def _step(res: StartResult, lo: np.ndarray, hi: np.ndarray,
          factor: float) -> tuple[np.ndarray, float]:
    """A projected, scaled Levenberg–Marquardt step of damping ``factor`` · λ; (θ', predicted)."""
    J, r, x = res.jac, res.fun, res.x
    assert J is not None
    g = J.T @ r
    A = J.T @ J
    blocked = ((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0))
    free = ~blocked
    delta = np.zeros_like(x)
    if free.any():
        M = A[np.ix_(free, free)] + factor * res.damping * np.diag(res.scale[free])
        try:
            delta[free] = np.linalg.solve(M, -g[free])
        except np.linalg.LinAlgError:
            delta[free] = -np.linalg.lstsq(M, g[free], rcond=None)[0]
    trial = np.clip(x + delta, lo, hi)
    d = trial - x
    predicted = -(g @ d + 0.5 * d @ A @ d)
    return trial, float(predicted)


def _accept(res: StartResult, trials: list[tuple[np.ndarray, float, float]],
            values: np.ndarray, ftol: float, xtol: float) -> bool:
    """Keep the best trial if it lowers the cost (True); adapt λ; decide whether to stop."""
    costs = 0.5 * np.einsum("ij,ij->i", values, values)
    best = int(np.argmin(costs))
    trial, predicted, factor = trials[best]
    if not costs[best] < res.cost:
        res.damping *= 10.0 * max(TRIAL_FACTORS)
        if res.damping > _MAX_DAMPING:
            res.status = "no decrease"
        return False
    gain = (res.cost - costs[best]) / predicted if predicted > 0 else 0.0
    step = float(np.max(np.abs(trial - res.x)))
    drop = res.cost - float(costs[best])
    res.damping *= factor * (1 / 3 if gain > 0.75 else 1.0 if gain > 0.25 else 2.0)
    res.damping = max(res.damping, 1e-12)
    res.x, res.fun, res.cost = trial, values[best].copy(), float(costs[best])
    res.iterations += 1
    if drop <= ftol * res.cost:
        res.status = "converged (cost)"
    elif step <= xtol * (xtol + float(np.max(np.abs(res.x)))):
        res.status = "converged (step)"
    return True


def lockstep_lm(evaluate: Callable[[np.ndarray], np.ndarray], starts: np.ndarray,
                lo: np.ndarray, hi: np.ndarray, steps: np.ndarray, *, max_iter: int = 30,
                ftol: float = 1e-5, xtol: float = 1e-5,
                progress: Callable[[int, int, list[StartResult]], Any] | None = None
                ) -> list[StartResult]:
    """Minimise ½‖r(θ)‖² from each of ``starts`` by Levenberg–Marquardt, in lockstep.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(thetas)`` with ``thetas`` of shape (N, p) → residuals of shape (N, n).
    starts : ndarray, shape (S, p)
        The starting points (clipped to the bounds).
    lo, hi : ndarray
        Bounds of each coordinate.
    steps : ndarray
        Finite-difference step of each coordinate.
    max_iter : int
        Rounds (each: Jacobians, then trial steps) before a start stops.
    ftol, xtol : float
        A start has converged when an accepted step lowers the cost by at most ``ftol``
        times the cost, or moves no coordinate by more than ``xtol`` (1 + max |θ|).
    progress : callable, optional
        ``progress(round, max_iter, results)`` after each round.

    Returns
    -------
    list of StartResult
        One per start, in order.

    Examples
    --------
    The exponential decay y = a e^{−b t} from two starts, both to a = 2, b = 0.5:

    >>> t = np.linspace(0.0, 4.0, 40)
    >>> y = 2.0 * np.exp(-0.5 * t)
    >>> def residuals(thetas):
    ...     return np.array([a * np.exp(-b * t) - y for a, b in thetas])
    >>> out = lockstep_lm(residuals, np.array([[1.0, 1.0], [4.0, 0.1]]), np.array([0.0, 0.0]),
    ...                   np.array([10.0, 5.0]), np.array([1e-7, 1e-7]), ftol=1e-12)
    >>> [np.round(r.x, 6).tolist() for r in out]
    [[2.0, 0.5], [2.0, 0.5]]
    """
    starts = np.clip(np.atleast_2d(np.asarray(starts, dtype=float)), lo, hi)
    first = evaluate(starts)
    results = [StartResult(x=s.copy(), fun=f.copy(), cost=0.5 * float(f @ f), nfev=1,
                           scale=np.zeros(s.size)) for s, f in zip(starts, first)]
    for round_ in range(1, max_iter + 1):
        running = [r for r in results if not r.done]
        if not running:
            break
        fresh = [r for r in running if r.jac is None]
        if fresh:
            jacs = forward_jacobians(evaluate, np.array([r.x for r in fresh]),
                                     np.array([r.fun for r in fresh]), lo, hi, steps)
            for r, J in zip(fresh, jacs):
                r.jac, r.nfev = J, r.nfev + steps.size
                r.scale = np.maximum(r.scale, np.maximum(np.einsum("ij,ij->j", J, J), 1e-300))
        trials = [[(*_step(r, lo, hi, f), f) for f in TRIAL_FACTORS] for r in running]
        values = evaluate(np.array([t[0] for per in trials for t in per]))
        k = len(TRIAL_FACTORS)
        for i, r in enumerate(running):
            r.nfev += k
            if _accept(r, trials[i], values[i * k:(i + 1) * k], ftol, xtol):
                r.jac = None
            if not r.done and round_ == max_iter:
                r.status = "iteration limit"
        if progress is not None:
            progress(round_, max_iter, results)
    for r in results:
        if not r.done:
            r.status = "iteration limit"
    return results


def cost_rms(cost: float, n: int) -> float:
    """RMS residual of a cost ½‖r‖² over n residuals."""
    return math.sqrt(2.0 * cost / n)
