"""What a record excites: the diagnostics that decide what it can say about each parameter.

:func:`excitation` reads a record's measured motion (no model): the encoder count
(given, or :func:`~frictionlib.records.encoder_step` of the data), the turning points of
the position (with a hysteresis of two counts, so that a count flickering back and forth
is not a reversal), the monotone stretches between them and their travel, a smoothed
velocity, and per direction the sliding it saw (:class:`DirectionExcitation`: travel,
time, speed range, break-aways from rest). :class:`Excitation` holds it all and the rules
the verdicts apply:

- a direction with no sliding stretch (:data:`SLIDING_TRAVEL`) tells nothing about the
  friction of that direction;
- a direction with no break-away from rest tells nothing about its static friction F_S
  (nor v_s, the speed at which F_S gives way to F_C);
- σ0 and σ1 act in presliding: they need reversals whose travel lies within the presliding
  range (:meth:`Excitation.presliding_reversals`) and that the encoder sees.

SI units throughout: m, s, m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import text
from ..records import Record, encoder_step

__all__ = ["SLIDING_TRAVEL", "REST_WINDOW", "DirectionExcitation", "Excitation", "excitation",
           "turning_points"]

#: A monotone stretch longer than this is sliding, not presliding [m]: 0.5 mm is 25 times
#: the thesis's presliding range F_S/σ0 = 21.5 µm and 50 times the EMPS drive's (~10 µm);
#: the bristles of any servo friction model bend micrometres, not millimetres.
SLIDING_TRAVEL: float = 5e-4

#: Half-width of the window of the smoothed velocity, and the rest that must precede a
#: break-away [s].
REST_WINDOW: float = 0.01

#: Hysteresis of the turning points without an encoder count (an exact position) [m].
_EXACT_HYSTERESIS: float = 1e-7


def turning_points(x: np.ndarray, hysteresis: float) -> np.ndarray:
    """Indices of the turning points of x: where it turns back by at least ``hysteresis``.

    The first index is where the first motion starts (the last sample at the starting
    level), the last is the last sample. At a flat extreme (the cart at rest before it
    turns) the index is the last sample at the extreme, where the new motion starts.

    Examples
    --------
    >>> x = np.array([0.0, 0.0, 1.0, 2.0, 2.0, 1.0, 0.5, 0.6, 0.0, 3.0])
    >>> turning_points(x, 0.8).tolist()
    [1, 4, 8, 9]
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    moved = np.nonzero(np.abs(x - x[0]) >= hysteresis)[0]
    if moved.size == 0:
        return np.array([0, n - 1]) if n > 1 else np.array([0])
    k = int(moved[0])
    still = np.nonzero(np.abs(x[:k] - x[0]) < 0.5 * hysteresis)[0]
    out = [int(still[-1]) if still.size else 0]
    direction = 1 if x[k] > x[0] else -1
    ext_i, ext_x = k, float(x[k])
    for i, xi in enumerate(x[k + 1:].tolist(), start=k + 1):
        if (xi - ext_x) * direction >= 0:
            ext_i, ext_x = i, xi
        elif abs(xi - ext_x) >= hysteresis:
            out.append(ext_i)
            direction = -direction
            ext_i, ext_x = i, xi
    if out[-1] != n - 1:
        out.append(n - 1)
    return np.asarray(out, dtype=int)


@dataclass(frozen=True)
class DirectionExcitation:
    """The sliding a record shows in one direction.

    Attributes
    ----------
    sign : int
        +1 (v > 0) or −1 (v < 0).
    stretches : int
        Monotone stretches longer than :data:`SLIDING_TRAVEL`.
    travel : float
        Their total travel [m].
    time : float
        Their total duration [s].
    v_max : float
        Largest smoothed speed in them [m/s] (0 without any).
    v_median : float
        Median smoothed speed in them while moving (not at rest) [m/s] (0 without any).
    breakaways : int
        Stretches that start from rest (no motion over :data:`REST_WINDOW` before).
    """

    sign: int
    stretches: int
    travel: float
    time: float
    v_max: float
    v_median: float
    breakaways: int

    @property
    def excited(self) -> bool:
        """True when the record slides in this direction at all."""
        return self.stretches > 0

    @property
    def label(self) -> str:
        """``"v > 0"`` or ``"v < 0"``."""
        return "v > 0" if self.sign > 0 else "v < 0"


@dataclass(frozen=True)
class Excitation:
    """What a record's motion excites (:func:`excitation`).

    Attributes
    ----------
    record : str
        Its name.
    count : float or None
        The encoder count used [m] (None: the position is not quantised).
    count_source : str
        ``"given"``, ``"read from the data"`` or ``"none"``.
    hysteresis : float
        Of the turning points [m] (two counts).
    positive, negative : DirectionExcitation
    reversal_travel : ndarray
        Travel of each monotone stretch between turning points [m] (signed).
    rest_time : float
        Time with the smoothed speed below two counts per window [s].
    duration : float
        Of the record [s].
    """

    record: str
    count: float | None
    count_source: str
    hysteresis: float
    positive: DirectionExcitation
    negative: DirectionExcitation
    reversal_travel: np.ndarray
    rest_time: float
    duration: float

    @property
    def reversals(self) -> int:
        """Turning points between the first and the last sample."""
        return max(0, int(self.reversal_travel.size) - 1)

    def side(self, sign: int) -> DirectionExcitation:
        """The :class:`DirectionExcitation` of +1 or −1."""
        return self.positive if sign > 0 else self.negative

    def presliding_reversals(self, presliding_range: float) -> int:
        """Stretches whose travel lies within 2 F_S/σ0 (a bristle loop) and the encoder saw.

        Parameters
        ----------
        presliding_range : float
            F_S/σ0 [m].
        """
        a = np.abs(self.reversal_travel)
        return int(np.sum((a >= self.hysteresis) & (a <= 2.0 * presliding_range)))

    @property
    def sliding(self) -> bool:
        """True when the record slides in at least one direction."""
        return self.positive.excited or self.negative.excited

    def table(self) -> pd.DataFrame:
        """Per direction, the sliding seen, as text (one row per direction)."""
        rows = []
        for d in (self.positive, self.negative):
            rows.append({"direction": d.label, "sliding stretches": str(d.stretches),
                         "travel": text.fmt_quantity(d.travel, "mm", ".4g", scale=1e3),
                         "time": text.fmt_quantity(d.time, "s", ".3g"),
                         "speed range": (f"{text.fmt_number(d.v_median * 1e3, '.3g')} (median)"
                                         f" to {text.fmt_number(d.v_max * 1e3, '.3g')} mm/s"
                                         if d.excited else text.DASH),
                         "break-aways from rest": str(d.breakaways)})
        return pd.DataFrame(rows).set_index("direction")

    def sentences(self, presliding_range: float | None = None) -> list[str]:
        """The diagnostics in words (a note per finding)."""
        rest = text.fmt_quantity(self.rest_time, "s", ".3g")
        out = [f"excitation of {self.record}: {self.reversals} reversals of motion (hysteresis "
               f"{text.fmt_quantity(self.hysteresis, 'µm', '.3g', scale=1e6)}), {rest} of "
               f"{text.fmt_quantity(self.duration, 's', '.3g')} near zero velocity"]
        for d in (self.positive, self.negative):
            if not d.excited:
                out.append(f"{self.record} never slides with {d.label} (no stretch longer "
                           f"than {SLIDING_TRAVEL * 1e3:g} mm that way): its friction for "
                           f"{d.label} is not excited")
            elif d.breakaways == 0:
                out.append(f"{self.record} never breaks away from rest with {d.label}: its "
                           f"static friction F_S for {d.label} is not excited")
        if presliding_range is not None and math.isfinite(presliding_range):
            n = self.presliding_reversals(presliding_range)
            out.append(f"{n} reversal(s) within 2 F_S/σ0 = "
                       f"{text.fmt_quantity(2 * presliding_range, 'µm', '.3g', scale=1e6)} "
                       "(presliding loops) that the encoder sees")
        return out


def _smoothed_velocity(x: np.ndarray, fs: float, half: int) -> np.ndarray:
    """Central difference over ±``half`` samples [m/s] (one-sided at the ends)."""
    n = x.size
    i = np.arange(n)
    hi, lo = np.minimum(i + half, n - 1), np.maximum(i - half, 0)
    return (x[hi] - x[lo]) * fs / np.maximum(hi - lo, 1)


def _direction(sign: int, stretches: list[tuple[int, int, float]], v: np.ndarray,
               rest: np.ndarray, fs: float, window: int) -> DirectionExcitation:
    mine = [(i0, i1, d) for i0, i1, d in stretches if d * sign >= SLIDING_TRAVEL]
    if not mine:
        return DirectionExcitation(sign, 0, 0.0, 0.0, 0.0, 0.0, 0)
    moving = np.concatenate([np.arange(i0, i1 + 1) for i0, i1, _ in mine])
    moving = moving[~rest[moving]]
    speeds = np.abs(v[moving]) if moving.size else np.zeros(1)
    half = window // 2
    breakaways = 0
    for i0, _, _ in mine:
        # The smoothed velocity at i0 already sees the motion after it: the rest is looked
        # for over the window ending half a window earlier; a record starts at rest.
        before = rest[max(0, i0 - half - window):max(0, i0 - half) + 1]
        breakaways += int(i0 <= half or bool(before.all()))
    return DirectionExcitation(sign=sign, stretches=len(mine),
                               travel=float(sum(abs(d) for _, _, d in mine)),
                               time=float(sum(i1 - i0 for i0, i1, _ in mine) / fs),
                               v_max=float(speeds.max()), v_median=float(np.median(speeds)),
                               breakaways=breakaways)


def excitation(record: Record, count: float | None = None) -> Excitation:
    """The excitation diagnostics of a record (see the module docstring).

    Parameters
    ----------
    record : Record
    count : float, optional
        Encoder count [m]; default the record's own, else :func:`encoder_step` of its
        positions.

    Returns
    -------
    Excitation

    Examples
    --------
    A ramp of force that only ever pushes forward:

    >>> from frictionlib import datasets
    >>> e = excitation(datasets.lab_record("ramp"))
    >>> e.positive.excited, e.negative.excited, e.positive.breakaways
    (True, False, 1)
    """
    if not isinstance(record, Record):
        raise ValueError(f"excitation: record = {record!r} must be a Record")
    source = "given"
    if count is None:
        count = record.resolution
    if count is None:
        count = encoder_step(record.x)
        source = "read from the data" if count is not None else "none"
    hysteresis = 2.0 * count if count is not None else _EXACT_HYSTERESIS
    x, fs = record.x, record.sample_rate
    half = max(1, int(round(REST_WINDOW * fs)))
    v = _smoothed_velocity(x, fs, half)
    rest = np.abs(v) * (2 * half / fs) < hysteresis
    tp = turning_points(x, hysteresis)
    stretches = [(int(a), int(b), float(x[b] - x[a])) for a, b in zip(tp[:-1], tp[1:])]
    travel = np.array([d for _, _, d in stretches])
    return Excitation(record=record.name, count=count, count_source=source,
                      hysteresis=hysteresis,
                      positive=_direction(1, stretches, v, rest, fs, 2 * half),
                      negative=_direction(-1, stretches, v, rest, fs, 2 * half),
                      reversal_travel=travel, rest_time=float(rest.sum() / fs),
                      duration=record.duration)


def side_of(name: str) -> int:
    """+1 for a ``_pos`` parameter, −1 for ``_neg``, 0 for a shared one."""
    return 1 if name.endswith("_pos") else -1 if name.endswith("_neg") else 0
