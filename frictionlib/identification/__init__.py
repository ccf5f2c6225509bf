"""Model identification of thesis ch. 5, and the inverse-dynamic-model LS of the EMPS benchmark.

One package, a module per method (each importable on its own; every public name is also
importable from here):

- :mod:`~frictionlib.identification.glides` — :func:`fit_steady_state`, least squares on
  steady glides, eqs. (5.7)–(5.8), with the Stribeck term in its corrected form (ERRATA
  E1); its direction-dependent variant :func:`fit_steady_state_directional` (the thesis's
  future work, §8.2); :func:`scan_stribeck_velocity`, which shows how the residual depends
  on the hand-picked v_s; :func:`find_glides` in a record.
- :mod:`~frictionlib.identification.step` — :func:`fit_velocity_step`, τ and v_ss of
  eq. (5.12) by nonlinear least squares, β and m from eq. (5.13); :func:`bristle_damping`,
  σ1 from the linearised presliding dynamics, eqs. (5.14)–(5.15), with ω_n = √(σ0/m)
  (ERRATA E6).
- :mod:`~frictionlib.identification.idim` — :func:`idim_ls`, :func:`idim_predict`:
  inverse-dynamic-model least squares (zero-phase Butterworth, central differences,
  parallel filtering and decimation), the recipe published with the EMPS benchmark
  (Janot, Gautier, Brunot 2019); :meth:`IdimFit.to_lugre` runs its model in the simulator.
- :mod:`~frictionlib.identification.open_loop` — :func:`compare_open_loop`: replay a
  logged open-loop voltage on models and compare positions (figs. 5.2–5.4).
- :mod:`~frictionlib.identification.replay` — :func:`simulate_record`,
  :func:`validate_model`, :func:`predict_force`, :func:`fit_metrics`: a record's experiment
  on a model, and how well the model follows it.
- :mod:`~frictionlib.identification.output_error` — :func:`identify`: a full LuGre model
  from records (:class:`~frictionlib.records.Record`: glides by eq. 5.8, the mass by IDIM,
  then output error on every parameter), in named steps;
  :mod:`~frictionlib.identification.parameters` (names, labels, the search space) and
  :mod:`~frictionlib.identification.uncertainty` (standard errors, 95 % intervals,
  correlations and a verdict per parameter).
- :mod:`~frictionlib.identification.excitation` (what a record excites: the verdicts' data),
  :mod:`~frictionlib.identification.bootstrap` (the re-fits behind the robust intervals),
  :mod:`~frictionlib.identification.levenberg` (Jacobian columns in one batch; a
  lockstep Levenberg–Marquardt of several starts),
  :mod:`~frictionlib.identification.coverage` (the seeded coverage study).
- :mod:`~frictionlib.identification.model_io` — :func:`save_model`, :func:`load_model`.
- :mod:`~frictionlib.identification.cli` — the ``identify`` command
  (:func:`configure_cli`, :func:`run_cli`).

:class:`Record` itself lives in :mod:`frictionlib.records` (below the identification in the
layers, so that :mod:`frictionlib.datasets` can make records) and is re-exported here.

SI units throughout: m, m/s, m/s², N, V, kg, s.
"""

from ..records import MIN_RECORD_SAMPLES, RECORD_ROLES, UNIFORM_TOLERANCE, Record
from .cli import configure_cli, run_cli
from .excitation import Excitation, excitation
from .glides import (
    MIN_STRIBECK_WEIGHT,
    DirectionalSteadyStateFit,
    SteadyStateFit,
    StribeckScan,
    find_glides,
    fit_steady_state,
    fit_steady_state_directional,
    scan_stribeck_velocity,
    steady_state_regressor,
)
from .idim import (
    IDIM_PARAMETERS,
    IdimFit,
    IdimPrediction,
    IdimRecords,
    idim_ls,
    idim_predict,
    idim_records,
    idim_regressor,
)
from .model_io import (
    MODEL_FORMAT,
    IdentifiedModel,
    load_model,
    model_document,
    model_from_document,
    save_model,
)
from .open_loop import (
    THESIS_LINEAR_BETA,
    ErrorMetrics,
    LinearViscous,
    OpenLoopComparison,
    compare_open_loop,
)
from .output_error import DELAY_RANGE, Identification, identify
from .parameters import (
    PARAMETER_INFO,
    STRIBECK_VELOCITY_RANGE,
    build_model,
    model_values,
    parameter_label,
    parameter_names,
)
from .replay import (
    INPUT_HOLDS,
    FitMetrics,
    fit_metrics,
    input_levels,
    position_error,
    predict_force,
    simulate_record,
    validate_model,
)
from .step import BristleDamping, StepFit, bristle_damping, fit_velocity_step
from .uncertainty import (
    GLIDE_CONSISTENCY_Z,
    IDENTIFIED_REL_SE,
    MISFIT_RATIO,
    SCORE_BATCHES,
    VERDICTS,
    WEAK_REL_SE,
    Misfit,
)

__all__ = [
    "SteadyStateFit", "DirectionalSteadyStateFit", "StribeckScan", "fit_steady_state",
    "fit_steady_state_directional", "scan_stribeck_velocity", "steady_state_regressor",
    "StepFit", "fit_velocity_step", "BristleDamping", "bristle_damping",
    "IdimFit", "IdimPrediction", "idim_regressor", "idim_ls", "idim_predict",
    "LinearViscous", "ErrorMetrics", "OpenLoopComparison", "compare_open_loop",
    "THESIS_LINEAR_BETA",
    # a user's own record and the full LuGre identification (issue 15)
    "Record", "RECORD_ROLES", "MIN_RECORD_SAMPLES", "UNIFORM_TOLERANCE", "FitMetrics",
    "fit_metrics", "simulate_record", "validate_model", "predict_force", "find_glides",
    "identify", "SCORE_BATCHES",
    "Identification", "IDENTIFIED_REL_SE", "WEAK_REL_SE", "VERDICTS", "PARAMETER_INFO",
    "STRIBECK_VELOCITY_RANGE", "parameter_names", "parameter_label", "build_model",
    "model_values", "IdentifiedModel", "save_model", "load_model", "MODEL_FORMAT",
    "configure_cli", "run_cli",
    # made public when the module became a package (issue 22)
    "MIN_STRIBECK_WEIGHT", "IDIM_PARAMETERS", "IdimRecords", "idim_records", "position_error",
    "GLIDE_CONSISTENCY_Z", "model_document", "model_from_document",
    # identification that stays honest when the model is not the plant (issue 25)
    "INPUT_HOLDS", "input_levels", "DELAY_RANGE", "MISFIT_RATIO", "Misfit", "Excitation",
    "excitation",
]
