"""Open-loop validation of thesis figs. 5.2–5.4: a logged voltage replayed on models.

:func:`compare_open_loop` replays a log's applied voltage (zero-order hold) on LuGre
models (eqs. 4.1–4.3, through :func:`frictionlib.simulate_open_loop`) and on the thesis's
"linear model" ``F = β ẋ`` (:class:`LinearViscous`, β = 5.5 N·s/m), and compares the
positions (:class:`ErrorMetrics`).

SI units throughout: s, V, m, N·s/m.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..params import Cart, DirectionalLuGre, LuGre, Sensing, validate_number
from ..simulation import simulate_open_loop
from ._numerics import as_1d

__all__ = ["THESIS_LINEAR_BETA", "LinearViscous", "ErrorMetrics", "OpenLoopComparison",
           "compare_open_loop"]

#: The linear viscous coefficient of the thesis's "linear model" of figs. 5.2–5.4 [N·s/m].
THESIS_LINEAR_BETA: float = 5.5



@dataclass(frozen=True)
class LinearViscous:
    """The thesis's "linear model" friction ``F = β ẋ`` (figs. 5.2–5.4).

    Parameters
    ----------
    beta : float
        Viscous coefficient β [N·s/m], > 0 (5.5 in the thesis).
    """

    beta: float = THESIS_LINEAR_BETA

    def __post_init__(self) -> None:
        object.__setattr__(self, "beta", validate_number(
            "LinearViscous", "beta", self.beta, low=0, low_open=True,
            allowed="viscous coefficient must be > 0 N·s/m"))


@dataclass(frozen=True)
class ErrorMetrics:
    """Position-error measures of one model against a log.

    Attributes
    ----------
    rms : float
        RMS of x_model − x_log over the log [m].
    max_abs : float
        Largest |x_model − x_log| [m].
    final : float
        x_model − x_log at the last sample [m].
    relative_rms : float
        rms / RMS(x_log) [-].
    final_ratio : float
        x_model/x_log at the last sample [-] (thesis: "more than 3 times").
    """

    rms: float
    max_abs: float
    final: float
    relative_rms: float
    final_ratio: float


@dataclass(frozen=True)
class OpenLoopComparison:
    """Simulated vs logged positions.

    Attributes
    ----------
    data : pandas.DataFrame
        ``t`` [s], ``u`` [V], ``x_log`` [m], and per model ``x_<name>`` and
        ``error_<name>`` = x_model − x_log [m], over time.
    metrics : dict
        model name → :class:`ErrorMetrics`.
    """

    data: pd.DataFrame
    metrics: dict[str, ErrorMetrics]


def _simulate_linear(beta: float, cart: Cart, t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Exact ZOH response of ``m v̇ + β v = K u`` from rest, sampled at t [m]."""
    dt = np.diff(t)
    a = np.exp(-beta / cart.m * dt)
    x = np.zeros(t.size)
    v = 0.0
    for k in range(t.size - 1):
        v_eq = cart.K * u[k] / beta
        # Exact integral of v over the step: x gains v_eq dt + (v − v_eq)(1 − a) m/β.
        x[k + 1] = x[k] + v_eq * dt[k] + (v - v_eq) * (1.0 - a[k]) * cart.m / beta
        v = v_eq + (v - v_eq) * a[k]
    return x


def _simulate_lugre(friction: LuGre | DirectionalLuGre, cart: Cart, t: np.ndarray,
                    u: np.ndarray) -> np.ndarray:
    fs = 1.0 / float(np.median(np.diff(t)))
    t0 = float(t[0])

    def voltage(time: float) -> float:
        # Replay the logged (applied) voltage as a zero-order hold.
        return float(u[min(u.size - 1, max(0, int(round((time - t0) * fs))))])

    # Ideal sensing and no DAC: u is already the applied voltage of the log.
    res = simulate_open_loop(voltage, float(t[-1] - t0), fs, friction=friction, cart=cart,
                             sensing=Sensing.ideal())
    return res.data["x"].to_numpy()[: t.size]


def compare_open_loop(log: pd.DataFrame,
                      models: Mapping[str, LuGre | DirectionalLuGre | LinearViscous]
                      | None = None,
                      cart: Cart | None = None) -> OpenLoopComparison:
    """Replay a logged open-loop voltage on friction models and compare positions.

    The thesis's figs. 5.2–5.4 compare the measured cart position with the
    "nonlinear model" (LuGre, eqs. 4.1–4.2) and the "linear model"
    ``F = β ẋ`` with β = 5.5 N·s/m. Each model starts from rest at the log's
    first position; the logged voltage is held between samples.

    Parameters
    ----------
    log : pandas.DataFrame
        Columns ``t`` [s] (uniform), ``u`` [V] (applied), and ``x_meas`` or
        ``x`` [m].
    models : dict, optional
        name → :class:`LuGre`, :class:`DirectionalLuGre` or
        :class:`LinearViscous`. Default: ``{"lugre": LuGre(), "linear":
        LinearViscous(5.5)}`` (the thesis's two).
    cart : Cart, optional
        Mass and force constant (default thesis cart).

    Returns
    -------
    OpenLoopComparison
    """
    if not isinstance(log, pd.DataFrame):
        raise ValueError(f"compare_open_loop: log must be a pandas DataFrame, got {type(log)}")
    xcol = "x_meas" if "x_meas" in log else "x"
    for col in ("t", "u", xcol):
        if col not in log:
            raise ValueError(f"compare_open_loop: log has no column {col!r}; needs t [s], "
                             "u [V] and x_meas or x [m]")
    models = {"lugre": LuGre(), "linear": LinearViscous()} if models is None else models
    if not isinstance(models, dict) or not models:
        raise ValueError("compare_open_loop: models must be a non-empty dict name → model")
    cart = Cart() if cart is None else cart
    if not isinstance(cart, Cart):
        raise ValueError(f"compare_open_loop: cart = {cart!r} is not a Cart")
    t = as_1d("log.t", log["t"], "compare_open_loop")
    u = as_1d("log.u", log["u"], "compare_open_loop")
    x_log = as_1d("log.x", log[xcol], "compare_open_loop")
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise ValueError("compare_open_loop: t must be increasing with at least 3 samples")
    x_rel = x_log - x_log[0]
    out = {"t": t, "u": u, "x_log": x_rel}
    metrics = {}
    for name, model in models.items():
        if isinstance(model, LinearViscous):
            x_sim = _simulate_linear(model.beta, cart, t, u)
        elif isinstance(model, (LuGre, DirectionalLuGre)):
            x_sim = _simulate_lugre(model, cart, t, u)
        else:
            raise ValueError(f"compare_open_loop: model {name!r} = {model!r}; allowed are "
                             "LuGre, DirectionalLuGre and LinearViscous")
        err = x_sim - x_rel
        rms_log = float(np.sqrt(np.mean(x_rel**2)))
        metrics[name] = ErrorMetrics(
            rms=float(np.sqrt(np.mean(err**2))), max_abs=float(np.max(np.abs(err))),
            final=float(err[-1]),
            relative_rms=float(np.sqrt(np.mean(err**2)) / rms_log) if rms_log > 0 else math.inf,
            final_ratio=float(x_sim[-1] / x_rel[-1]) if x_rel[-1] != 0 else math.inf)
        out[f"x_{name}"] = x_sim
        out[f"error_{name}"] = err
    return OpenLoopComparison(pd.DataFrame(out), metrics)
