"""Reference trajectories x_d(t) with their derivatives ẋ_d, ẍ_d (SI units).

Each reference is a small frozen dataclass with ``evaluate(t) -> (x, v, a)``
on a numpy array of times [s]. At the jumps of a step or composite path the
derivatives are those of the pieces (the impulses at the jump are not part of
ẋ_d, ẍ_d): a controller sees the jump only through the position error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .params import validate_number

__all__ = ["RefSample", "Step", "Ramp", "Sine", "Hold", "Composite", "thesis_composite_path"]


class RefSample(NamedTuple):
    """The reference at one control sample: x_d [m], ẋ_d [m/s], ẍ_d [m/s²]."""

    x: float
    v: float
    a: float


class Reference(Protocol):
    """What the simulation needs of a reference: ``evaluate(t) -> (x_d, ẋ_d, ẍ_d)``.

    Every class of this module has it, and so may a user's own (for type hints;
    the loop checks only that ``evaluate`` exists).
    """

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d [m], ẋ_d [m/s], ẍ_d [m/s²] at times t [s]."""
        ...


def _times(t: ArrayLike) -> np.ndarray:
    return np.asarray(t, dtype=float)


@dataclass(frozen=True)
class Hold:
    """Constant position ``x_d = value`` [m] (zero derivatives)."""

    value: float = 0.0

    def __post_init__(self):
        validate_number("Hold", "value", self.value, allowed="position in m")

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d, ẋ_d, ẍ_d at times t [s]."""
        t = _times(t)
        return np.full_like(t, self.value), np.zeros_like(t), np.zeros_like(t)


@dataclass(frozen=True)
class Step:
    """Step of ``amplitude`` [m] at ``t0`` [s] from ``initial`` [m] (a regulator task).

    Examples
    --------
    >>> x_d, v_d, a_d = Step(0.1, t0=0.5).evaluate([0.0, 1.0])
    >>> x_d.tolist(), v_d.tolist()
    ([0.0, 0.1], [0.0, 0.0])
    """

    amplitude: float = 0.1
    t0: float = 0.0
    initial: float = 0.0

    def __post_init__(self):
        validate_number("Step", "amplitude", self.amplitude, allowed="step size in m")
        validate_number("Step", "t0", self.t0, low=0, allowed="start time must be >= 0 s")
        validate_number("Step", "initial", self.initial, allowed="position in m")

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d, ẋ_d, ẍ_d at times t [s]."""
        t = _times(t)
        x = np.where(t >= self.t0, self.initial + self.amplitude, self.initial)
        return x, np.zeros_like(t), np.zeros_like(t)


@dataclass(frozen=True)
class Ramp:
    """``x_d = start + rate·t`` [m] with rate [m/s].

    Examples
    --------
    >>> [a.tolist() for a in Ramp(rate=0.01).evaluate([0.0, 2.0])]   # x_d, ẋ_d, ẍ_d
    [[0.0, 0.02], [0.01, 0.01], [0.0, 0.0]]
    """

    rate: float = 0.01
    start: float = 0.0

    def __post_init__(self):
        validate_number("Ramp", "rate", self.rate, allowed="rate in m/s")
        validate_number("Ramp", "start", self.start, allowed="position in m")

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d, ẋ_d, ẍ_d at times t [s]."""
        t = _times(t)
        return self.start + self.rate * t, np.full_like(t, self.rate), np.zeros_like(t)


@dataclass(frozen=True)
class Sine:
    """``x_d = offset + amplitude·sin(ω t + phase)`` (thesis: 0.1 sin t m).

    Examples
    --------
    At t = π/2 the thesis's 0.1 sin t is at its top, at rest, decelerating at 0.1 m/s²:

    >>> [round(float(a[0]), 4) for a in Sine().evaluate([np.pi / 2])]
    [0.1, 0.0, -0.1]
    """

    amplitude: float = 0.1
    omega: float = 1.0
    phase: float = 0.0
    offset: float = 0.0

    def __post_init__(self):
        validate_number("Sine", "amplitude", self.amplitude, allowed="amplitude in m")
        validate_number("Sine", "omega", self.omega, low=0, low_open=True,
                        allowed="angular frequency must be > 0 rad/s")
        validate_number("Sine", "phase", self.phase, allowed="phase in rad")
        validate_number("Sine", "offset", self.offset, allowed="offset in m")

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d, ẋ_d, ẍ_d at times t [s]."""
        t = _times(t)
        arg = self.omega * t + self.phase
        a, w = self.amplitude, self.omega
        return self.offset + a * np.sin(arg), a * w * np.cos(arg), -a * w * w * np.sin(arg)


@dataclass(frozen=True)
class Composite:
    """Piecewise path: ``segments`` is a tuple of (start time [s], reference).

    Each piece is evaluated in its own time ``t − start`` from its start until
    the next piece begins, so jumps between pieces are discontinuities of x_d.
    """

    segments: tuple = ()

    def __post_init__(self):
        if not self.segments:
            raise ValueError("Composite.segments is empty: give (start time, reference) pairs")
        starts = [validate_number("Composite", "segment start", s, low=0,
                                  allowed="start times must be >= 0 s") for s, _ in self.segments]
        if starts[0] != 0.0 or any(b <= a for a, b in zip(starts, starts[1:])):
            raise ValueError(f"Composite segment starts {starts}: must begin at 0 and increase")
        for _, ref in self.segments:
            if not hasattr(ref, "evaluate"):
                raise ValueError(f"Composite segment {ref!r}: has no evaluate(t)")

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d, ẋ_d, ẍ_d at times t [s]."""
        t = _times(t)
        x, v, a = np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)
        starts = [s for s, _ in self.segments] + [np.inf]
        for (start, ref), end in zip(self.segments, starts[1:]):
            mask = (t >= start) & (t < end)
            if mask.any():
                xs, vs, as_ = ref.evaluate(t[mask] - start)
                x[mask], v[mask], a[mask] = xs, vs, as_
        return x, v, a


def thesis_composite_path() -> Composite:
    """A path like §7.5.2 (figs. 7.7–7.8): step, ramp and sine segments with jumps.

    The thesis does not print its path; this one has the same ingredients at
    the scale of its other tests: hold 5 cm for 4 s, jump to a ramp from 2 cm
    at 1 cm/s for 4 s, then jump to 0.05 sin(t) for 2π s, ending at 0 m.

    Examples
    --------
    x_d [m] in the hold, at the start of the ramp and at the top of the sine:

    >>> thesis_composite_path().evaluate([1.0, 4.0, 8.0 + np.pi / 2])[0].round(4).tolist()
    [0.05, 0.02, 0.05]
    """
    return Composite(((0.0, Hold(0.05)), (4.0, Ramp(rate=0.01, start=0.02)),
                      (8.0, Sine(amplitude=0.05, omega=1.0))))
