"""frictionlib — friction models, a simulated servo cart and model-based friction compensation.

The companion library of the Friction Compensation Lab, after the thesis
*Nonlinear Model-Based Friction Compensation in Control Systems: Theory and
Experiment*. SI units throughout.
"""

from .params import GMS, Cart, DirectionalLuGre, ElastoPlastic, LuGre, Sensing
from .plant import Plant
from .references import Composite, Hold, Ramp, RefSample, Sine, Step, thesis_composite_path
from .simulation import (
    ConstantForce,
    ControllerError,
    OpenLoop,
    SimulationError,
    SimulationInterrupted,
    SimulationResult,
    load_record,
    simulate,
    simulate_batch,
    simulate_imposed_velocity,
    simulate_open_loop,
    simulate_spring_pull,
)

__all__ = [
    "Cart", "DirectionalLuGre", "LuGre", "ElastoPlastic", "GMS", "Sensing", "Plant",
    "Composite", "Hold", "Ramp", "RefSample", "Sine", "Step", "thesis_composite_path",
    "OpenLoop", "ConstantForce", "SimulationError", "ControllerError", "SimulationInterrupted",
    "SimulationResult", "load_record", "simulate", "simulate_batch",
    "simulate_imposed_velocity", "simulate_open_loop", "simulate_spring_pull",
]

__version__ = "0.1.0"
