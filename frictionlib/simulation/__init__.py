"""The simulation: the sampled-data loop of controller, apparatus and cart, in two engines.

Stacked one way, each module importing only those above it in this list:

- :mod:`~frictionlib.simulation.contract` — errors, warnings, status codes, bounds, the
  record's layout (what every other module shares);
- :mod:`~frictionlib.simulation.inputs` — inputs that are not controllers (:class:`OpenLoop`,
  :class:`ConstantForce`);
- :mod:`~frictionlib.simulation.memory` — the memory guard and its settings;
- :mod:`~frictionlib.simulation.streaming` — a record written to disk in chunks;
- :mod:`~frictionlib.simulation.loop` — the readable Python loop;
- :mod:`~frictionlib.simulation.kinds` — the pieces the compiled engine runs, declared by
  their classes; :mod:`~frictionlib.simulation.kernel` — the compiled loop (numba);
- :mod:`~frictionlib.simulation.prepare` — the checks and set-up shared by every run;
- :mod:`~frictionlib.simulation.run` — :func:`simulate`, :func:`simulate_batch` and the
  open-loop experiments.

``import frictionlib`` imports neither numba nor the kernel; the kernel is imported, and
compiled, at the first run that uses it. ``docs/architecture.md`` describes the layers.

A controller is any object with

- ``reset(dt)``: called once before the run with the control period [s];
- ``update(t, x_meas, v_est, ref) -> u``: the voltage [V] at time t [s] from
  the measured position [m], the velocity estimate [m/s] and ``ref`` with
  fields ``.x, .v, .a`` (x_d [m], ẋ_d [m/s], ẍ_d [m/s²]);
- optionally ``z_hat``: read after each update and recorded;
- optionally ``bind_model(friction, cart)``: called before ``reset`` with the
  simulation's model, so that a controller built without a model uses it.

A learner's controller written in a notebook cell needs nothing more.
"""

from .contract import (
    COLUMNS,
    ENGINES,
    ControllerError,
    EngineWarning,
    SimulationError,
    SimulationInterrupted,
    SimulationResult,
)
from .inputs import ConstantForce, OpenLoop
from .memory import (
    RecordSize,
    available_memory,
    check_record_size,
    estimate_record_bytes,
    memory_limit,
)
from .run import (
    simulate,
    simulate_batch,
    simulate_imposed_velocity,
    simulate_open_loop,
    simulate_spring_pull,
)
from .streaming import StreamedRecord, StreamedResult, load_record

__all__ = ["SimulationError", "ControllerError", "SimulationInterrupted", "SimulationResult",
           "StreamedResult", "StreamedRecord", "load_record", "simulate", "simulate_batch",
           "OpenLoop", "ConstantForce", "simulate_open_loop", "simulate_imposed_velocity",
           "simulate_spring_pull", "COLUMNS", "ENGINES", "EngineWarning", "RecordSize",
           "estimate_record_bytes", "check_record_size", "memory_limit", "available_memory"]
