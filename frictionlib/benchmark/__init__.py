"""Is model-based friction compensation worth it? The compensator benchmark, as a reviewer would
accept it (issue 24; notebook 09, ``python -m frictionlib benchmark``).

The thesis compares its new controller with a PD and C-O-A-L only, each handed the plant's exact
model. This module sets every controller an engineer would try instead beside the thesis's two,
and compares them the way a practitioner meets them: with models identified on the rig, tuned on
one set of runs and judged on another, over the whole trade-off between accuracy and control
noise rather than at one weight, and on plants that are not the model. Everything runs through
:func:`frictionlib.simulate_batch` and returns pandas DataFrames;
:mod:`frictionlib.studies.compensators` (notebook 09) and ``python -m frictionlib benchmark``
print the same tables from :func:`run`.

The contenders (:data:`CONTENDERS`)
-----------------------------------
PD (eq. 6.2); PID with conditional-integration anti-windup; PD with Coulomb or Stribeck
(eq. 4.3) feed-forward driven by ẋ_d or by v̂ with a dead band; linear ADRC (an extended-state
observer); the thesis's C-O-A-L (§6.4) and new controller (eq. 7.49, ERRATA E2, E3); and the
optimal control with friction compensation of §8.2's future work (issue 26): LQI gains from
stated weights (:func:`~frictionlib.benchmark.contenders.lqi_weights`: at the rule, those
whose optimum places the PID's poles; its knob scales the integral weight) on C-O-A-L's LuGre
observer. Each entry of :data:`CONTENDERS` is everything the
benchmark needs of a contender — its class, what it must know, its own tuning knob with a grid
and bounds, and ``make(pole, knob, model)`` — so a new contender is one more entry.

*The same feed-forward for all.* Every contender that follows a reference adds the inertia
feed-forward m ẍ_d with its model's mass: the PD and the PID through their
``feedforward_mass`` (the thesis's PD has none), the others by their laws (ADRC's
``ẍ_d/b0``, the feed-forward PDs', C-O-A-L's, the LQI's and the new controller's
``m ẍ_d``), so that the comparison is about friction.

1. Models as a practitioner gets them (:func:`identify_condition`)
------------------------------------------------------------------
Before any control, the identification experiment of :data:`RECORD_DESIGN` is run open loop on
the evaluation rig — break-away ramps both ways, steady glides of both signs, slow voltage
reversals — through the same 45.4 µm encoder and 8-bit DAC at :data:`IDENTIFICATION_RATE`, and
:func:`frictionlib.identification.identify` fits a full LuGre model to the three records. Every
contender then uses what it needs of that fit (:class:`ControllerModel`): the mass m for all
(ADRC's b0 = K/m, every m ẍ_d), the viscous σ2 as the design constant β of the PD and PID rule
(eq. 6.2 on ``m s² + β s``), the static levels for the feed-forward PDs, all six LuGre
parameters for C-O-A-L and the new controller. The stated alternatives for the friction model
(:data:`MODEL_SOURCES`): the true friction of the rig's nominal plant, and that ×0.8 and ×1.2
(the mass stays the identified one in every case). The report prints the identified parameters
with their 95 % intervals and verdicts beside the truth (:func:`identification_table`). Only
the rigs of :data:`ROBUST_INTERVALS` (the one without effects, whose table is printed) get the
robust intervals' bootstrap of 40 re-fits; on the others only the estimates are used, and their
intervals are the correlated-residual sandwich (the estimates do not depend on it).

2. Tuning apart from evaluation (:func:`scenarios`)
---------------------------------------------------
A *scenario* is an encoder phase and a plant drawn from a
:class:`~frictionlib.distributions.PlantDistribution` around the nominal plant (:data:`SPREADS`:
F_C, F_S − F_C, σ2 and v_s ±20 %, mass ±10 %, uniform). The search sees only the *tuning*
scenarios; every number a verdict rests on comes from the *evaluation* scenarios, whose encoder
phases interleave with but never equal the tuning ones and whose plants are drawn with another
seed. The evaluation repeats on the rigs of :data:`CONDITIONS` — no effect, a transport delay, a
compliant belt, friction rippling along the track, encoder faults — each one on with the others
off, each with its own identification. In-sample figures come from the tuning runs,
out-of-sample ones from the evaluation runs, side by side (:func:`in_out_table`). Out of sample
every contender is judged on the same number of settings (:attr:`BenchmarkConfig.evaluated`):
the rule's, each task's most accurate in sample, and others spread evenly along its in-sample
fronts (:func:`evaluation_settings`).

3. No single weight (:func:`front`, :func:`compare`)
----------------------------------------------------
For every task and contender the benchmark keeps the Pareto front of the task's error against
the control noise (RMS Δu, the default axis) or the control effort (RMS u) over all the settings
it ran. A verdict between two contenders (or two classes: the envelope of their members' fronts)
compares their best error at each noise level, E(n) = min{error of a setting with noise ≤ n},
over a stated range of n (default: where both fronts have points; a range outside the searched
one is refused). One *dominates* only where the 95 % bootstrap interval of
log10(E_A(n)/E_B(n)), resampling the evaluation scenarios (paired: every contender ran the same
ones; the settings admitted at n are those whose mean cost over all of them is ≤ n), lies below
zero at every n of the range; otherwise neither does, and the report says on
what share of the range each is better. Errors are floored at one encoder count, below which the
apparatus cannot tell them apart.

4. A search that cannot stop at a corner (:func:`search`)
---------------------------------------------------------
Every contender gets the same budget of settings (:attr:`BenchmarkConfig.budget`). It starts on
the grid of bandwidth factors c (the rule's pole × c, so gains ∝ c² and c) × three values of its
own knob, then spends the rest one setting per round: where a task's most accurate setting lies
on the edge of what was searched, one step beyond that edge (c × 2, or the knob one grid ratio
further within its bounds); otherwise halfway (geometrically) towards its next setting; else one
step quieter (c / 2). A knob that changes no task's error or noise by more than
:data:`NO_EFFECT` at any bandwidth is reported as having no measurable effect and is not extended.
The search table says where a most accurate setting still lies on the edge when the budget runs
out.

Tasks (:data:`TASKS`) and metrics (:func:`task_metrics`)
--------------------------------------------------------
Regulation 1 cm and 10 cm; 0.1 sin t (velocity reversals); a ramp at 1 mm/s (the stick-slip
region); the composite path of §7.5.2 (not in the standard set: it repeats the others' segments
back to back and costs as much as the four together). The error of a task is the residual |e| of
a regulation (mean over the last second) or the RMS tracking error; the other metrics (settling,
hunting, peak and reversal errors, stuck time, saturation) are kept in the runs.

Caching and the settings' fingerprint (:func:`run`, :func:`fingerprint`)
------------------------------------------------------------------------
:func:`fingerprint` is a SHA-256 of everything that defines a benchmark — the configuration and
the tasks, contenders, conditions, spreads and record design it names — and nothing else (the
same settings give the same fingerprint in any process and library version). A result is cached
in the process and on disk under the user's cache directory (``$FRICTIONLIB_CACHE_DIR``, else
``$XDG_CACHE_HOME/frictionlib``, else ``~/.cache/frictionlib``), keyed by the fingerprint and a
hash of the library's source, so a changed library never serves old numbers;
:func:`save_result` and :func:`load_result` write and read a result file checked against the
fingerprint (for results shipped beside a hand-out).
"""

from __future__ import annotations

from ._common import NO_EFFECT
from .config import CONFIGS, QUICK, STANDARD, BenchmarkConfig, Scenario, config_named, scenarios
from .contenders import (
    CONTENDERS,
    Contender,
    ControllerModel,
    build,
    class_members,
    contender_classes,
    rule_parameters,
    sensing_for,
)
from .plants import (
    CONDITIONS,
    IDENTIFICATION_RATE,
    MODEL_SOURCES,
    RECORD_DESIGN,
    ROBUST_INTERVALS,
    SPREADS,
    Condition,
    Identified,
    identification_records,
    identify_condition,
)
from .report import (
    condition_table,
    configure_cli,
    format_spread,
    format_value,
    front_table,
    identification_table,
    in_out,
    in_out_table,
    model_table,
    run_cli,
    search_table,
    tables,
    to_markdown,
    to_terminal,
    verdict_table,
)
from .runner import (
    SHIPPED_RESULTS,
    BenchmarkResult,
    cache_path,
    fingerprint,
    load_result,
    run,
    save_result,
)
from .tasks import AXES, METRICS, TASKS, Task, task_metrics
from .tuning import (
    controller_model,
    evaluate,
    evaluation_settings,
    knob_effects,
    pareto_mask,
    search,
    setting_stats,
)
from .verdicts import Comparison, compare, front, searched_range

__all__ = ["Task", "TASKS", "ControllerModel", "Contender", "CONTENDERS", "contender_classes",
           "class_members", "Condition", "CONDITIONS", "SPREADS", "MODEL_SOURCES",
           "RECORD_DESIGN", "ROBUST_INTERVALS", "IDENTIFICATION_RATE", "identification_records",
           "Identified",
           "identify_condition", "BenchmarkConfig", "STANDARD", "QUICK", "CONFIGS",
           "config_named", "Scenario", "scenarios", "METRICS", "AXES", "NO_EFFECT",
           "task_metrics", "sensing_for", "build", "controller_model", "rule_parameters",
           "pareto_mask", "setting_stats", "knob_effects", "search", "evaluation_settings",
           "evaluate", "SHIPPED_RESULTS", "BenchmarkResult", "fingerprint", "cache_path", "run",
           "save_result", "load_result", "front", "searched_range", "Comparison", "compare",
           "format_value", "format_spread", "identification_table", "search_table",
           "front_table", "verdict_table", "condition_table", "model_table", "in_out",
           "in_out_table",
           "tables", "to_markdown", "to_terminal", "configure_cli", "run_cli"]
