"""What one benchmark run does, and its scenarios: encoder phases and plant draws (item 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import check_pole
from ..distributions import PlantSample
from ..params import (
    validate_number,
)
from ._common import FILTER_A, VELOCITY_WINDOW, _choice
from .contenders import CONTENDERS, sensing_for
from .plants import CONDITIONS, MODEL_SOURCES
from .tasks import TASKS

# -- configuration -----------------------------------------------------------------------------

@dataclass(frozen=True)
class BenchmarkConfig:
    """What one benchmark run does (every table says which configuration made it).

    Parameters
    ----------
    pole : complex
        The rule's closed-loop pole −b1 + b2 i [1/s] (the thesis's −10 ± 10i).
    sample_rate : float
        Control rate [Hz] (velocity over 5 ms, a = 60 1/s).
    tasks, contenders, conditions, models : tuple of str
        Keys of :data:`TASKS`, :data:`CONTENDERS`, :data:`CONDITIONS` (``"none"`` first: the
        search tunes on it) and :data:`MODEL_SOURCES` (``"identified"`` first).
    bandwidths : tuple of float
        The initial grid's bandwidth factors c (must contain 1.0, the rule).
    budget : int
        Settings per contender, the same for every one: the initial grid
        (``len(bandwidths)`` × 3 knob values) plus the refinements, at most 64.
    tuning, evaluation : int
        Scenarios of the search and of the verdicts (≥ 2 each).
    evaluated : int
        Settings per contender judged out of sample (2–16): the rule's, each task's most
        accurate in sample and others from its in-sample fronts up to this number
        (:func:`~frictionlib.benchmark.evaluation_settings`).
    bootstrap : int
        Bootstrap resamples of the evaluation scenarios (≥ 100).
    seed : int
        Seed of the plant draws (tuning: ``seed``, evaluation: ``seed + 1``), of the
        identification's start and of the bootstrap.
    """

    pole: complex = -10 + 10j
    sample_rate: float = 3000.0
    tasks: tuple = ("step_1cm", "step_10cm", "sine", "ramp")
    contenders: tuple = tuple(CONTENDERS)
    conditions: tuple = tuple(CONDITIONS)
    models: tuple = tuple(MODEL_SOURCES)
    bandwidths: tuple = (1.0, 2.0, 4.0)
    budget: int = 12
    tuning: int = 3
    evaluation: int = 6
    evaluated: int = 5
    bootstrap: int = 400
    seed: int = 0

    def __post_init__(self):
        check_pole(self.pole)
        object.__setattr__(self, "pole", complex(self.pole))
        object.__setattr__(self, "sample_rate", validate_number(
            "BenchmarkConfig", "sample_rate", self.sample_rate, low=0, low_open=True,
            allowed="control rate must be > 0 Hz"))
        for name, known in (("tasks", TASKS), ("contenders", CONTENDERS),
                            ("conditions", CONDITIONS), ("models", MODEL_SOURCES)):
            values = tuple(getattr(self, name)) if not isinstance(getattr(self, name), str) \
                else (getattr(self, name),)
            unknown = [v for v in values if v not in known]
            if unknown or not values or len(set(values)) != len(values):
                raise ValueError(f"BenchmarkConfig.{name} = {values!r}: expected distinct keys "
                                 f"of {', '.join(known)}")
            object.__setattr__(self, name, values)
        for name, first in (("conditions", "none"), ("models", "identified")):
            if getattr(self, name)[0] != first:
                raise ValueError(f"BenchmarkConfig.{name} must start with {first!r} (the search "
                                 f"tunes with it); got {getattr(self, name)!r}")
        self._check_counts()

    def _check_counts(self):
        bws = tuple(float(validate_number("BenchmarkConfig", "bandwidths", b, low=0,
                                          low_open=True, allowed="bandwidth factors are > 0"))
                    for b in self.bandwidths)
        if 1.0 not in bws or len(set(bws)) != len(bws):
            raise ValueError(f"BenchmarkConfig.bandwidths = {self.bandwidths!r}: distinct "
                             "factors that contain 1.0 (the rule)")
        object.__setattr__(self, "bandwidths", tuple(sorted(bws)))
        initial = 3 * len(bws)
        for name, low, high, meaning in (
                ("budget", initial, 64, f"settings per contender: the initial grid of {initial} "
                                        "plus refinements, at most 64"),
                ("tuning", 2, 64, "tuning scenarios (encoder phase and plant draw), 2–64"),
                ("evaluation", 2, 256, "evaluation scenarios, 2–256 (0 would be an empty "
                                       "distribution)"),
                ("evaluated", 2, 16, "settings per contender judged out of sample, 2–16 (the "
                                     "rule's among them)"),
                ("bootstrap", 100, 100_000, "bootstrap resamples, 100–100 000"),
                ("seed", 0, 2**31, "a seed >= 0")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or \
                    not low <= value <= high:
                raise ValueError(f"BenchmarkConfig.{name} = {value!r}: must be an integer "
                                 f"from {low} to {high} ({meaning})")
            object.__setattr__(self, name, int(value))

    @property
    def initial_grid(self) -> int:
        """Settings per contender on the initial grid."""
        return 3 * len(self.bandwidths)

    def phases(self, sample: str) -> tuple[float, ...]:
        """Encoder phases of the ``"tuning"`` or ``"evaluation"`` scenarios, interleaved.

        All ``tuning + evaluation`` phases are (i + ½)/N; every (N/tuning)-th goes to tuning,
        the rest to evaluation, so the two sets never share a phase.

        Examples
        --------
        >>> c = BenchmarkConfig(tuning=2, evaluation=4)
        >>> c.phases("tuning"), c.phases("evaluation")
        ((0.25, 0.75), (0.083333, 0.416667, 0.583333, 0.916667))
        """
        _choice("BenchmarkConfig.phases", "sample", sample, ("tuning", "evaluation"))
        n = self.tuning + self.evaluation
        picks = {min(n - 1, int((j + 0.5) * n / self.tuning)) for j in range(self.tuning)}
        chosen = picks if sample == "tuning" else set(range(n)) - picks
        return tuple(round((i + 0.5) / n, 6) for i in sorted(chosen))

    def describe(self) -> str:
        """One paragraph saying what this configuration runs."""
        b1, b2 = check_pole(self.pole)
        every = sensing_for(self.sample_rate).velocity_every
        return (f"rule poles −{b1:g} ± {b2:g}i; {self.sample_rate:g} Hz, velocity every {every} "
                f"cycles ({VELOCITY_WINDOW * 1e3:g} ms) filtered with a = {FILTER_A:g} 1/s, "
                f"45.4 µm encoder, 8-bit DAC; {len(self.contenders)} contenders on "
                f"{len(self.tasks)} tasks; {self.budget} settings each (bandwidth × "
                f"{', '.join(f'{c:g}' for c in self.bandwidths)} × 3 knob values, then "
                f"{self.budget - self.initial_grid} refinement"
                f"{'' if self.budget - self.initial_grid == 1 else 's'}), tuned on "
                f"{self.tuning} "
                f"scenarios and judged on {self.evaluation} others (encoder phase and plant "
                f"draw) on {len(self.conditions)} rigs; models: "
                f"{', '.join(MODEL_SOURCES[m] for m in self.models)}; {self.bootstrap} "
                f"bootstrap resamples; seed {self.seed}")


#: The configuration of notebook 09 and of ``python -m frictionlib benchmark``.
STANDARD: BenchmarkConfig = BenchmarkConfig()
#: ``--quick``: two tasks, a 6 + 2 search on 2 scenarios, 4 evaluation scenarios, no rig effects
#: but the delay, the identified and the true friction.
QUICK: BenchmarkConfig = BenchmarkConfig(tasks=("step_1cm", "sine"), conditions=("none", "delay"),
                                         models=("identified", "true"), bandwidths=(1.0, 2.0),
                                         budget=8, tuning=2, evaluation=4, evaluated=4,
                                         bootstrap=200)
#: The configurations by name.
CONFIGS: dict[str, BenchmarkConfig] = {"standard": STANDARD, "quick": QUICK}


def config_named(name: str) -> BenchmarkConfig:
    """The configuration called ``name`` (:data:`CONFIGS`); ValueError naming the choices.

    Examples
    --------
    >>> config_named("quick").tasks
    ('step_1cm', 'sine')
    """
    return CONFIGS[_choice("config_named", "configuration", name, CONFIGS)]


# -- 2. scenarios: encoder phases and plant draws ----------------------------------------------

@dataclass(frozen=True)
class Scenario:
    """One run's circumstances: an encoder phase and a drawn plant on one rig."""

    index: int
    phase: float
    plant: PlantSample
    condition: str


def scenarios(config: BenchmarkConfig, sample: str, condition: str = "none") -> list[Scenario]:
    """The tuning or evaluation scenarios of a rig (seeded; see :meth:`BenchmarkConfig.phases`).

    The plants are drawn from the rig's :meth:`Condition.distribution` with seed
    ``config.seed`` (tuning) or ``config.seed + 1`` (evaluation); the draws of the factors do
    not depend on the effect, so every rig's scenario i has the same friction and mass.

    Examples
    --------
    >>> s = scenarios(QUICK, "evaluation", "delay")
    >>> len(s), 0.3e-3 <= s[0].plant.rig.delay <= 1e-3, 1.6 <= s[0].plant.friction.Fc <= 2.4
    (4, True, True)
    """
    _choice("scenarios", "condition", condition, CONDITIONS)
    phases = config.phases(sample)
    seed = config.seed + (0 if sample == "tuning" else 1)
    plants = CONDITIONS[condition].distribution().sample(len(phases), seed)
    return [Scenario(i, ph, p, condition) for i, (ph, p) in enumerate(zip(phases, plants))]
