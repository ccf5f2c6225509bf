"""Measurements on a :class:`~frictionlib.simulation.SimulationResult` (SI units).

Error convention e = x − x_d. Every function takes the result (or its
``data`` frame) and returns plain floats, so notebooks print what a run
measured instead of claims written by hand.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .controllers import DynamicFeedback
from .params import validate_number

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .simulation import SimulationResult

__all__ = ["steady_state_error", "overshoot", "rise_time", "settling_time", "hunting",
           "tracking_error", "time_stuck", "saturation_fraction", "voltage_noise",
           "control_effort", "step_size", "summary", "time_to_reach", "breakaway_time",
           "tracking_lag", "LIMIT_CYCLE_REVERSALS", "lyapunov_function", "largest_rise",
           "velocity_error", "zhat_sign_changes", "segment_errors"]


def _frame(result):
    return getattr(result, "data", result)


def _u_max(result):
    """The largest voltage the apparatus can output [V]: u_max, or the DAC's top level."""
    settings = getattr(result, "settings", {})
    cart, sensing = settings.get("cart"), settings.get("sensing")
    u_max = cart.u_max if cart is not None else 24.0
    if sensing is not None and sensing.dac_bits is not None:
        u_max *= 1.0 - 2.0 ** (1 - sensing.dac_bits)
    return u_max


def step_size(result: SimulationResult | pd.DataFrame) -> float:
    """Size of the commanded move, x_d(end) − x(0) [m] (from where the cart starts)."""
    d = _frame(result)
    return float(d["x_d"].iloc[-1] - d["x"].iloc[0])


def steady_state_error(result: SimulationResult | pd.DataFrame,
                       window: float = 1.0) -> dict[str, float]:
    """Mean error over the final ``window`` seconds.

    Returns
    -------
    dict
        ``error`` [m] (mean of x − x_d), ``percent`` of the step (NaN for a
        zero step), ``window`` [s]. A negative value means short of the target
        for a positive step.

    Examples
    --------
    PD at −13±13i on a 10 cm step (cf. thesis fig. 6.3): it overshoots and sticks 0.51 mm
    beyond the target; PD at −4±4i on a 1 cm step never breaks away (k1 e = 0.64 N < F_S):

    >>> from frictionlib import Step, simulate
    >>> from frictionlib.controllers import PD
    >>> run = simulate(PD.from_poles(-13+13j), Step(0.1), 2.0, 250.0)
    >>> round(steady_state_error(run)["error"] * 1e3, 2)          # mm
    0.51
    >>> stuck = simulate(PD.from_poles(-4+4j), Step(0.01), 1.0, 250.0)
    >>> round(steady_state_error(stuck)["percent"])               # % of the step
    -100
    """
    d = _frame(result)
    window = validate_number("steady_state_error", "window", window, low=0, low_open=True,
                             allowed="window must be > 0 s")
    tail = d[d["t"] >= d["t"].iloc[-1] - window]
    err = float((tail["x"] - tail["x_d"]).mean())
    step = step_size(d)
    pct = 100.0 * err / step if step != 0 else float("nan")
    return {"error": err, "percent": pct, "window": window}


def overshoot(result: SimulationResult | pd.DataFrame) -> float:
    """Largest excursion beyond the target, in % of the step (0 if none).

    Examples
    --------
    Any record with columns t, x, x_d will do (a :class:`SimulationResult` or its data):

    >>> import pandas as pd
    >>> d = pd.DataFrame({"t": [0.0, 1.0, 2.0, 3.0], "x": [0.0, 0.08, 0.12, 0.1],
    ...                   "x_d": [0.1] * 4})
    >>> round(overshoot(d), 6)
    20.0
    """
    d = _frame(result)
    step = step_size(d)
    if step == 0:
        return float("nan")
    beyond = (d["x"] - d["x_d"].iloc[-1]) * np.sign(step)
    return max(0.0, 100.0 * float(beyond.max()) / abs(step))


def rise_time(result: SimulationResult | pd.DataFrame, low: float = 0.1,
              high: float = 0.9) -> float:
    """Time [s] from reaching ``low`` to ``high`` of the step (NaN if never reached).

    Examples
    --------
    >>> from frictionlib import Step, simulate
    >>> from frictionlib.controllers import PD
    >>> round(rise_time(simulate(PD.from_poles(-13+13j), Step(0.1), 2.0, 250.0)), 3)
    0.152
    """
    d = _frame(result)
    step = step_size(d)
    if step == 0:
        return float("nan")
    frac = (d["x"] - d["x"].iloc[0]) / step
    t = d["t"].to_numpy()
    i_lo = np.argmax(frac.to_numpy() >= low)
    i_hi = np.argmax(frac.to_numpy() >= high)
    if frac.iloc[i_lo] < low or frac.iloc[i_hi] < high:
        return float("nan")
    return float(t[i_hi] - t[i_lo])


def time_to_reach(result: SimulationResult | pd.DataFrame, fraction: float = 0.9) -> float:
    """First time [s] the cart has covered ``fraction`` of the step (NaN if never).

    Unlike :func:`rise_time` (10 → 90 %) this includes the time spent stuck
    before break-away: what "responds more quickly" means for a cart that
    first has to overcome static friction (thesis §7.5.1).

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"t": [0.0, 0.1, 0.2, 0.3], "x": [0.0, 0.0, 0.5, 0.95],
    ...                   "x_d": 1.0})
    >>> time_to_reach(d), time_to_reach(d, fraction=0.5), time_to_reach(d, fraction=1.0)
    (0.3, 0.2, nan)
    """
    d = _frame(result)
    step = step_size(d)
    if step == 0:
        return float("nan")
    covered = ((d["x"] - d["x"].iloc[0]) / step).to_numpy() >= fraction
    return float(d["t"].iloc[int(np.argmax(covered))]) if covered.any() else float("nan")


def breakaway_time(result: SimulationResult | pd.DataFrame) -> float:
    """First time [s] the *measured* position differs from its start (NaN if never).

    The moment the controller can first see motion: with the quantised
    encoder, the first count (ERRATA E2: the printed observer sign never
    gets there on a 1 cm step).

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"t": [0.0, 0.1, 0.2], "x_meas": [0.0, 0.0, 4.54e-5]})
    >>> breakaway_time(d)
    0.2
    """
    d = _frame(result)
    moved = (d["x_meas"] != d["x_meas"].iloc[0]).to_numpy()
    return float(d["t"].iloc[int(np.argmax(moved))]) if moved.any() else float("nan")


def tracking_lag(result: SimulationResult | pd.DataFrame, start: float = 2.0,
                 max_lag: float = 1.5) -> float:
    """Time shift τ [s] that best aligns x(t) with x_d(t − τ) after ``start`` (least squares).

    Searched on a 1 ms grid over [0, ``max_lag``] s; positive means the cart
    lags the path. Needs the run's reference (``result.settings["reference"]``),
    which is evaluated at the shifted times.

    Examples
    --------
    >>> from frictionlib import Sensing, Sine, simulate
    >>> from frictionlib.controllers import PD
    >>> run = simulate(PD(64.0, 11.4), Sine(0.1, 1.0), 6.0, 250.0, sensing=Sensing.ideal())
    >>> tracking_lag(run)   # the PD of poles −4 ± 4i lags 0.1 sin t by [s]
    0.393
    """
    d = result.data[result.data.t >= start]
    t, x = d.t.to_numpy(), d.x.to_numpy()
    ref = result.settings["reference"]
    lags = np.arange(0.0, max_lag + 1e-12, 1e-3)
    cost = [np.mean((x - ref.evaluate(t - lag)[0]) ** 2) for lag in lags]
    return float(lags[int(np.argmin(cost))])


def settling_time(result: SimulationResult | pd.DataFrame, band: float = 0.05) -> float:
    """First time [s] after which |e| stays within ``band`` × |step| (NaN if never).

    Examples
    --------
    >>> from frictionlib import Step, simulate
    >>> from frictionlib.controllers import PD
    >>> run = simulate(PD.from_poles(-13+13j), Step(0.1), 2.0, 250.0)
    >>> round(settling_time(run), 3)            # into ±5 % of 10 cm
    0.228

    It sticks 0.51 mm off the target, so it never settles into ±0.1 mm:

    >>> import math
    >>> math.isnan(settling_time(run, band=0.001))
    True
    """
    d = _frame(result)
    return _settling_time_of(d["t"].to_numpy(), (d["x"] - d["x_d"]).to_numpy(), step_size(d),
                             band)


def _settling_time_of(t, e, step, band):
    """:func:`settling_time` on arrays: times t [s], errors e [m], the step [m] (NaN if never)."""
    if step == 0:
        return float("nan")
    outside = np.abs(e) > band * abs(step)
    if outside[-1]:
        return float("nan")
    if not outside.any():
        return float(t[0])
    last_out = len(outside) - 1 - np.argmax(outside[::-1])
    return float(t[last_out + 1])


def _arrival_index(x, step, arrival):
    """The first sample at which the cart has covered ``arrival`` of the step (0 for a zero
    step; None if never): where :func:`hunting` starts counting."""
    if step == 0:
        return 0
    reached = (x - x[0]) / step >= arrival
    return int(np.argmax(reached)) if reached.any() else None


def _significant_reversals(e):
    """Sign changes of the error, counting only excursions beyond 1 µm (not numerical chatter)."""
    significant = e[np.abs(e) > 1e-6]
    return int(np.count_nonzero(np.diff(np.sign(significant)) != 0))


#: Error sign reversals over the last half of a record (after arrival) that make a limit
#: cycle: out and back. With fewer the error there is an approach or a rest (amplitude 0).
LIMIT_CYCLE_REVERSALS: int = 2


def hunting(result: SimulationResult | pd.DataFrame, arrival: float = 0.5) -> dict[str, Any]:
    """Hunting after first arrival: error sign reversals and limit-cycle amplitude.

    "Arrival" is the first time the cart has covered ``arrival`` of the step.

    Returns
    -------
    dict
        ``reversals`` (sign changes of e after arrival, counting only
        excursions larger than 1 µm so that numerical chatter is not
        hunting; an underdamped approach contributes its overshoots here),
        ``late_reversals`` (the same over the last half of the record after
        arrival: a sustained limit cycle, hunting in the thesis's sense, once
        the transient is over), ``amplitude`` [m] (the limit cycle's: half the
        peak-to-peak error over that last half when the error reverses there at
        least :data:`LIMIT_CYCLE_REVERSALS` times, out and back; 0.0 when it
        does not — the last half is then a slow approach or a rest, whose range
        is not an oscillation's amplitude; NaN without arrival), ``arrived``
        (bool).

    Examples
    --------
    PD at −13±13i on 10 cm: one reversal (its overshoot), then it sticks — no limit cycle:

    >>> from frictionlib import Step, simulate
    >>> from frictionlib.controllers import PD
    >>> h = hunting(simulate(PD.from_poles(-13+13j), Step(0.1), 2.0, 250.0))
    >>> h["reversals"], h["late_reversals"], h["amplitude"], h["arrived"]
    (1, 0, 0.0, True)
    """
    d = _frame(result)
    e = (d["x"] - d["x_d"]).to_numpy()
    start = _arrival_index(d["x"].to_numpy(), step_size(d), arrival)
    if start is None:
        return {"reversals": 0, "late_reversals": 0, "amplitude": float("nan"),
                "arrived": False}
    tail = e[start:]
    late = tail[len(tail) // 2:]
    late_reversals = _significant_reversals(late)
    if not len(late):
        amplitude = float("nan")
    elif late_reversals >= LIMIT_CYCLE_REVERSALS:
        amplitude = 0.5 * float(late.max() - late.min())
    else:
        amplitude = 0.0  # no limit cycle: the error approaches or rests
    return {"reversals": _significant_reversals(tail),
            "late_reversals": late_reversals, "amplitude": amplitude, "arrived": True}


def tracking_error(result: SimulationResult | pd.DataFrame, start: float = 0.0,
                   end: float | None = None) -> dict[str, float]:
    """Max and RMS of |x − x_d| [m] over the window [start, end] s."""
    d = _frame(result)
    end = d["t"].iloc[-1] if end is None else end
    w = d[(d["t"] >= start) & (d["t"] <= end)]
    e = (w["x"] - w["x_d"]).to_numpy()
    return {"max": float(np.max(np.abs(e))), "rms": float(np.sqrt(np.mean(e * e)))}


def time_stuck(result: SimulationResult | pd.DataFrame, v_tol: float = 1e-3,
               start: float = 0.0) -> float:
    """Total time [s] the cart is stuck (|v| < v_tol m/s) while the reference moves (|ẋ_d| > v_tol).

    For tracking a sine this is the dwell at velocity reversals (figs. 6.6–6.8, 7.5).
    """
    d = _frame(result)
    d = d[d["t"] >= start]
    dt = float(d["t"].diff().median())
    stuck = (d["v"].abs() < v_tol) & (d["v_d"].abs() > v_tol)
    return float(stuck.sum() * dt)


def saturation_fraction(result: SimulationResult | pd.DataFrame) -> float:
    """Fraction of samples whose requested voltage the apparatus cannot output.

    That is |u_cmd| ≥ u_max, or above the DAC's top level u_max (1 − 2^(1−bits))
    (23.81 V for 8 bits) when the DAC is modelled.

    Examples
    --------
    k1 = 676 N/m asks for 676 · 0.1/0.667 ≈ 101 V at the start of a 10 cm step:

    >>> from frictionlib import Step, simulate
    >>> from frictionlib.controllers import PD
    >>> run = simulate(PD.from_poles(-13+13j), Step(0.1), 2.0, 250.0)
    >>> round(100 * saturation_fraction(run), 1)          # % of the samples
    5.2
    """
    d = _frame(result)
    return float((d["u_cmd"].abs() >= _u_max(result)).mean())


def voltage_noise(result: SimulationResult | pd.DataFrame, start: float = 0.0) -> float:
    """RMS of the sample-to-sample change of the applied voltage, Δu [V]."""
    d = _frame(result)
    du = np.diff(d.loc[d["t"] >= start, "u"].to_numpy())
    return float(np.sqrt(np.mean(du * du))) if len(du) else float("nan")


def control_effort(result: SimulationResult | pd.DataFrame) -> dict[str, float]:
    """RMS applied voltage [V] and energy-like ∫u² dt [V²·s]."""
    d = _frame(result)
    u = d["u"].to_numpy()
    dt = float(d["t"].diff().median())
    return {"rms": float(np.sqrt(np.mean(u * u))), "integral_u2": float(np.sum(u * u) * dt)}


def summary(result: SimulationResult | pd.DataFrame, window: float = 1.0) -> dict[str, Any]:
    """The regulator metrics of one run as a flat dict (for tables)."""
    sse = steady_state_error(result, window)
    hunt = hunting(result)
    return {"ss_error_m": sse["error"], "ss_error_pct": sse["percent"],
            "overshoot_pct": overshoot(result), "rise_time_s": rise_time(result),
            "settling_time_s": settling_time(result), "reversals": hunt["reversals"],
            "limit_cycle_m": hunt["amplitude"], "saturation": saturation_fraction(result),
            "du_rms_V": voltage_noise(result), "u_rms_V": control_effort(result)["rms"]}


# -- the Lyapunov function of Theorem 7.2 along a run ---------------------------------------------

def lyapunov_function(result: SimulationResult) -> pd.DataFrame:
    """U(t) = eᵀ P e + γ z̃²/2 (7.41) along a run of the new controller.

    e = (x − x_d, v − ẋ_d) from the true state, z̃ = z − ẑ (true minus
    observed bristle deflection), P of §7.4 for the controller's α, β, h, l
    and model mass.

    Parameters
    ----------
    result : SimulationResult
        A run of :class:`~frictionlib.controllers.DynamicFeedback`
        (``result.settings["controller"]``).

    Returns
    -------
    pandas.DataFrame
        Columns ``t`` [s], ``V`` (= eᵀPe), ``observer`` (= γ z̃²/2) and ``U``.
        Theorem 7.2 (with ERRATA E8): dU/dt = −eᵀTe − γ p z̃² ≤ 0 while the
        observer runs (|v| below the cut-off), the voltage is not saturated
        and sensing is exact — up to the error of sampling.

    Raises
    ------
    ValueError
        If the run's controller is not a DynamicFeedback.
    """
    ctrl = getattr(result, "settings", {}).get("controller")
    if not isinstance(ctrl, DynamicFeedback):
        raise ValueError(f"lyapunov_function: the run's controller {ctrl!r} is not a "
                         "DynamicFeedback (U is defined for the new controller only)")
    d = result.data
    P = ctrl.lyapunov_matrix()
    e1 = (d["x"] - d["x_d"]).to_numpy()
    e2 = (d["v"] - d["v_d"]).to_numpy()
    z_tilde = (d["z"] - d["z_hat"]).to_numpy()
    V = P[0, 0] * e1 ** 2 + 2.0 * P[0, 1] * e1 * e2 + P[1, 1] * e2 ** 2
    obs = 0.5 * float(ctrl.gamma) * z_tilde ** 2
    return pd.DataFrame({"t": d["t"].to_numpy(), "V": V, "observer": obs, "U": V + obs})


def largest_rise(U: ArrayLike) -> float:
    """Largest increase of a sequence above its running minimum (0 if non-increasing).

    How far a quantity that should never increase (the Lyapunov function U of
    Theorem 7.2 along a run, :func:`lyapunov_function`) rose at worst; same unit as ``U``.

    Examples
    --------
    >>> largest_rise([3.0, 1.0, 2.0, 0.0])
    1.0
    """
    U = np.asarray(U, dtype=float)
    if U.size == 0:
        raise ValueError("largest_rise: empty sequence")
    return float(np.max(U - np.minimum.accumulate(U)))


# -- the velocity estimate, the observer's ẑ, tracking on a composite path -----------------------

def velocity_error(result: SimulationResult | pd.DataFrame, start: float = 0.2,
                   end: float | None = None) -> dict[str, Any]:
    """Noise and lag of the velocity estimate of a run.

    Parameters
    ----------
    result : SimulationResult or pandas.DataFrame
        A run with the velocity estimate ``v_est`` beside the true ``v`` (e.g.
        :func:`frictionlib.simulate_open_loop`, notebook 03's experiments).
    start, end : float
        Window [s] (default from 0.2 s, after break-away, to the end).

    Returns
    -------
    dict
        ``rms`` and ``peak`` of v_est − v [m/s] in the window, ``rms_relative``
        (rms over the rms of v), and ``finite`` (False if the estimate blew up,
        e.g. an unstable filter).

    Examples
    --------
    >>> run = pd.DataFrame({"t": [0.0, 0.5, 1.0], "v": [0.0, 0.1, 0.1],
    ...                     "v_est": [0.0, 0.11, 0.09]})
    >>> round(velocity_error(run, start=0.5)["rms"] * 1e3, 2)   # RMS of v_est − v [mm/s]
    10.0
    """
    d = _frame(result)
    mask = d["t"].to_numpy() >= start
    if end is not None:
        mask &= d["t"].to_numpy() <= end
    v = d["v"].to_numpy()[mask]
    err = d["v_est"].to_numpy()[mask] - v
    finite = bool(np.all(np.isfinite(err)) and np.all(np.abs(err) < 1e6))
    if not finite:
        return dict(rms=math.inf, peak=math.inf, rms_relative=math.inf, finite=False)
    rms = float(np.sqrt(np.mean(err ** 2)))
    v_rms = float(np.sqrt(np.mean(v ** 2)))
    return dict(rms=rms, peak=float(np.max(np.abs(err))),
                rms_relative=rms / v_rms if v_rms > 0 else math.inf, finite=True)


def zhat_sign_changes(result: SimulationResult | pd.DataFrame,
                      start: float = 0.0) -> dict[str, Any]:
    """How rough ẑ is through velocity reversals (figs. 6.10–6.11), after ``start`` [s].

    Returns
    -------
    dict
        ``z_hat`` and ``v``: number of sign changes of ẑ and of the true
        velocity (zeros skipped; a smooth observer changes sign once per
        reversal); ``total_variation``: Σ|Δẑ| [m] (a smooth ẑ swings
        2 F_S/σ0 ≈ 43 µm per reversal).

    Examples
    --------
    >>> run = pd.DataFrame({"t": [0.0, 1.0, 2.0, 3.0], "v": [0.1, -0.1, -0.1, 0.1],
    ...                     "z_hat": [1e-5, 0.0, -1e-5, 1e-5]})
    >>> zhat_sign_changes(run)    # one reversal each way; Σ|Δẑ| = 10 + 10 + 20 µm
    {'z_hat': 2, 'v': 2, 'total_variation': 4e-05}
    """
    frame = _frame(result)
    d = frame[frame.t >= start]

    def changes(x):
        s = np.sign(x[x != 0])
        return int(np.count_nonzero(np.diff(s)))

    zh = d.z_hat.to_numpy()
    return {"z_hat": changes(zh), "v": changes(d.v.to_numpy()),
            "total_variation": float(np.sum(np.abs(np.diff(zh))))}


def segment_errors(result: SimulationResult, settle: float = 1.0) -> pd.Series:
    """RMS tracking error [mm] on each segment of a composite path, after ``settle`` s.

    The first ``settle`` s after each jump of the reference are left out, so
    the numbers measure tracking on the segment, not the jump.

    Parameters
    ----------
    result : SimulationResult
        A run whose reference (``result.settings["reference"]``) is a
        :class:`~frictionlib.references.Composite` path (§7.5.2).
    settle : float
        Time left out after each segment's start [s].

    Returns
    -------
    pandas.Series
        Indexed by the segment's kind and start time.

    Raises
    ------
    ValueError
        If the run's reference is not a Composite path.
    """
    ref = result.settings.get("reference")
    segments = getattr(ref, "segments", None)
    if not segments:
        raise ValueError("segment_errors: the run's reference is not a Composite path")
    d = result.data
    starts = [s for s, _ in segments] + [float(d["t"].iloc[-1]) + 1e-12]
    out = {}
    for (start, piece), end in zip(segments, starts[1:]):
        w = d[(d["t"] >= start + settle) & (d["t"] < end)]
        e = (w["x"] - w["x_d"]).to_numpy()
        label = f"{type(piece).__name__} from {start:g} s"
        out[label] = 1e3 * float(np.sqrt(np.mean(e * e))) if len(e) else float("nan")
    return pd.Series(out, name="rms_error_mm")
