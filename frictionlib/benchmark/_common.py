"""Constants and the one check of a key that every part of the benchmark shares."""

from __future__ import annotations

from .. import thesis
from ..params import (
    Sensing,
)

#: A knob "has no measurable effect" when no task's mean error or noise moves by more than this
#: fraction over its grid at any bandwidth (2 %: the scenario-to-scenario spread of the errors
#: is several times larger, so a smaller change could not be told from it).
NO_EFFECT = 0.02
#: Floor of the errors [m]: one encoder count (2π·0.026/3600): below it the apparatus cannot
#: tell two errors apart.
_COUNT = Sensing().count_length
#: Floor of the noise and effort axes [V]: a voltage that never changes reads 1 mV, so that a
#: log axis holds it (one DAC step is 188 mV).
_COST_FLOOR = 1e-3
#: Window after a velocity reversal of ẋ_d in which the reversal error is taken [s].
REVERSAL_WINDOW = 0.5
#: |v| below which the cart counts as stuck while the reference moves faster [m/s].
STUCK_SPEED = 2.5e-4
#: The velocity estimate's window at every rate [s] and its filter [1/s] (§7.4.3).
VELOCITY_WINDOW = thesis.APPARATUS["DF"].velocity_every / thesis.APPARATUS["DF"].sample_rate
FILTER_A = thesis.APPARATUS["DF"].filter_a
#: Scenarios per simulate_batch call (bounds the records held at once: 48 × 6.3 s at 3 kHz
#: × 13 columns × 8 bytes ≈ 95 MB).
_BATCH = 48
#: Cost levels of a comparison's grid between the ends of its range.
_GRID = 25
#: Version of the result's layout (part of the cache key: an old pickle is never read).
RESULT_FORMAT = 3



def _choice(owner, what, value, known):
    """``value`` if it is a key of ``known``, else ValueError naming the choices."""
    if isinstance(value, str) and value in known:
        return value
    raise ValueError(f"{owner}: {what} {value!r} is not one the benchmark knows; expected one "
                     f"of {', '.join(map(str, known))}")
