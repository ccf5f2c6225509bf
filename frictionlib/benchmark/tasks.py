"""The benchmark's tasks and the metrics of one run (see :mod:`frictionlib.benchmark`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import metrics, thesis
from ..references import Ramp, Reference
from ._common import REVERSAL_WINDOW, STUCK_SPEED

# -- tasks --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """One control task of the benchmark.

    Attributes
    ----------
    key, label : str
        Short key and the name printed in tables.
    reference : object
        The reference (:mod:`frictionlib.references`).
    duration : float
        Run length [s].
    kind : {"regulation", "tracking"}
        Which metrics apply and which is the task's error: the residual |e| of a regulation
        (mean over the final window), the RMS tracking error of a tracking task.
    windows : tuple of (float, float)
        Evaluation windows [s]: the final second of a regulation; for tracking the part after
        the start-up transient, without the 0.5 s after each jump of x_d (those are steps, the
        regulation tasks' business).
    """

    key: str
    label: str
    reference: Reference
    duration: float
    kind: str
    windows: tuple

    @property
    def primary(self) -> str:
        """Name of the metric the task's error is (``"ss_error"`` or ``"rms_error"``)."""
        return "ss_error" if self.kind == "regulation" else "rms_error"


def _tasks():
    # The thesis's references by their names in the registry; the slow ramp is not the
    # thesis's (it is the stick-slip region of fig. 5.10 as a tracking task).
    path = thesis.reference("composite")
    end = path.segments[-1][0] + 2.0 * math.pi  # the sine segment runs one period
    return {t.key: t for t in (
        Task("step_1cm", "regulation 1 cm", thesis.reference("1 cm"), 2.5, "regulation",
             ((1.5, 2.5),)),
        Task("step_10cm", "regulation 10 cm", thesis.reference("10 cm"), 2.5, "regulation",
             ((1.5, 2.5),)),
        Task("sine", "tracking 0.1 sin t", thesis.reference("sine"), 2.0 * math.pi, "tracking",
             ((1.0, 2.0 * math.pi),)),
        Task("ramp", "slow ramp 1 mm/s", Ramp(0.001), 3.0, "tracking", ((1.0, 3.0),)),
        Task("composite", "composite path (§7.5.2)", path, end, "tracking",
             ((1.0, 4.0), (4.5, 8.0), (8.5, end))),
    )}


#: The tasks by key, in table order.
TASKS: dict[str, Task] = _tasks()


# -- metrics ------------------------------------------------------------------------------------

#: Metrics of a run: name → (label, unit, kind of task it applies to, what "never" means).
METRICS: dict[str, tuple[str, str, str, str | None]] = {
    "error": ("error", "mm", "both", None),
    "ss_error": ("steady-state error", "% of step", "regulation", None),
    "settling_time": ("settling time (±5 %)", "s", "regulation",
                      "stays outside ±5 % of the step"),
    "late_reversals": ("hunting (late reversals)", "", "regulation", None),
    "rms_error": ("RMS error", "mm", "tracking", None),
    "peak_error": ("peak error", "mm", "tracking", None),
    "reversal_error": ("error at reversals", "mm", "tracking", None),
    "stuck_fraction": ("stuck time", "%", "tracking", None),
    "noise": ("control noise (RMS Δu)", "V", "both", None),
    "effort": ("control effort (RMS u)", "V", "both", None),
    "saturation": ("at the voltage limit", "%", "both", None),
}
#: The cost axes of a front: key → the metric.
AXES: dict[str, str] = {"noise": "noise", "effort": "effort"}


def _window_mask(t, windows):
    mask = np.zeros(len(t), dtype=bool)
    for start, end in windows:
        mask |= (t >= start) & (t < end)
    return mask


def _reversal_times(t, v_d):
    s = np.sign(v_d)
    k = np.nonzero((s[1:] * s[:-1]) < 0)[0] + 1
    return t[k]


def _tracking_metrics(out, t, e, mask, v, v_d, task):
    ew = e[mask]
    out["rms_error"] = float(np.sqrt(np.mean(ew * ew)))
    out["peak_error"] = float(np.max(np.abs(ew)))
    reversals = [tr for tr in _reversal_times(t, v_d)
                 if any(a <= tr < b for a, b in task.windows)]
    if reversals:
        out["reversal_error"] = max(
            float(np.max(np.abs(e[(t >= tr) & (t <= tr + REVERSAL_WINDOW)])))
            for tr in reversals)
    moving = mask & (np.abs(v_d) > STUCK_SPEED)
    out["stuck_fraction"] = (float(np.mean(np.abs(v[moving]) < STUCK_SPEED))
                             if moving.any() else math.nan)
    out["error"] = out["rms_error"]


#: The settling band of a regulation (:func:`frictionlib.metrics.settling_time`'s default).
_SETTLING_BAND = 0.05
#: The arrival fraction of :func:`frictionlib.metrics.hunting` (its default).
_ARRIVAL = 0.5


def _regulation_metrics(out, t, x, x_d, e, mask, task):
    """The regulation metrics of :func:`task_metrics` from the record's arrays.

    The same arithmetic as :func:`frictionlib.metrics.step_size`, ``steady_state_error``
    (``percent``), ``settling_time`` (±5 %) and ``hunting`` (``late_reversals``) on the
    record's DataFrame, on its arrays taken once (the functions index the frame a dozen times,
    which cost more than the rest of a run's metrics): settling, arrival and reversals are
    the metrics module's own array steps; tests/test_benchmark.py checks that every value
    equals theirs on the same runs.
    """
    step = float(x_d[-1] - x[0])
    out["error"] = float(np.mean(np.abs(e[mask])))
    out["ss_error"] = 100.0 * out["error"] / abs(step)
    window = task.windows[0][1] - task.windows[0][0]
    signed = float(np.mean(e[t >= t[-1] - window]))
    out["ss_error_signed"] = 100.0 * signed / step if step != 0 else math.nan
    settling = metrics._settling_time_of(t, e, step, _SETTLING_BAND)
    out["settling_time"] = math.inf if math.isnan(settling) else settling
    start = metrics._arrival_index(x, step, _ARRIVAL)
    tail = e[len(e) if start is None else start:]
    out["late_reversals"] = float(metrics._significant_reversals(tail[len(tail) // 2:]))


def task_metrics(result: Any, task: Task) -> dict[str, float]:
    """The benchmark's metrics of one run on ``task`` (SI units; NaN: does not apply).

    ``error`` [m] is the task's error: the mean |e| over the final window of a regulation, the
    RMS tracking error over the windows otherwise. Regulation: ``ss_error`` (the same, % of the
    step), ``ss_error_signed`` (mean e, %), ``settling_time``
    (:func:`frictionlib.metrics.settling_time` at ±5 %, +inf if never), ``late_reversals``
    (:func:`frictionlib.metrics.hunting`). Tracking: ``rms_error``, ``peak_error`` [m] over the
    windows, ``reversal_error`` [m] (the worst peak |e| within 0.5 s after a sign change of ẋ_d
    inside the windows; NaN without reversals), ``stuck_fraction`` (of the window time with
    |v| < 0.25 mm/s while |ẋ_d| > 0.25 mm/s). Both: ``noise`` (RMS Δu [V] over the windows),
    ``effort`` (RMS u [V] over the windows), ``saturation`` (fraction of samples at the limit,
    :func:`frictionlib.metrics.saturation_fraction`).

    Examples
    --------
    >>> from frictionlib import Sensing, simulate
    >>> from frictionlib.benchmark import build
    >>> r = simulate(build("pd", -10 + 10j), TASKS["step_1cm"].reference, 3.0, 1000.0,
    ...              sensing=Sensing.ideal())
    >>> m = task_metrics(r, TASKS["step_1cm"])
    >>> round(m["ss_error"], 1), m["settling_time"]   # stuck half-way: never within ±5 %
    (48.4, inf)
    """
    d = result.data
    t, x, x_d = d["t"].to_numpy(), d["x"].to_numpy(), d["x_d"].to_numpy()
    e = x - x_d
    u = d["u"].to_numpy()
    mask = _window_mask(t, task.windows)
    du = np.diff(u)[mask[1:] & mask[:-1]]
    out = dict.fromkeys(_METRIC_COLUMNS, math.nan)
    out["noise"] = float(np.sqrt(np.mean(du * du))) if len(du) else math.nan
    out["effort"] = float(np.sqrt(np.mean(u[mask] ** 2))) if mask.any() else math.nan
    out["saturation"] = metrics.saturation_fraction(result)
    if task.kind == "tracking":
        _tracking_metrics(out, t, e, mask, d["v"].to_numpy(), d["v_d"].to_numpy(), task)
        return out
    _regulation_metrics(out, t, x, x_d, e, mask, task)
    return out


_METRIC_COLUMNS = ("error", "ss_error", "ss_error_signed", "settling_time", "late_reversals",
                   "rms_error", "peak_error", "reversal_error", "stuck_fraction", "noise",
                   "effort", "saturation")
_RUN_COLUMNS = ("contender", "bandwidth", "knob", "sample", "condition", "model", "task",
                "scenario", "phase", *_METRIC_COLUMNS, "status")
