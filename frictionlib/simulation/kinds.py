"""The pieces the compiled engine runs — one line each — and why it cannot run others.

Each class listed here declares its kernel beside its readable Python code (a
:class:`~frictionlib.kernelspec.ControllerKernel`, :class:`~frictionlib.kernelspec.PlantKernel`
or :class:`~frictionlib.kernelspec.EstimatorKernel`, see :mod:`frictionlib.kernelspec`); the
kind codes are the positions in these lists, and :mod:`frictionlib.simulation.kernel`
generates its dispatchers from them. Adding a built-in controller to both engines is its class
(with its law and its ``kernel`` declaration) and one line in :data:`CONTROLLERS`
(``docs/architecture.md`` shows it worked through); ``tests/test_engine.py`` then fails until
the controller is in the engine-agreement matrix.

Importing this module imports no numba: :mod:`frictionlib.simulation.prepare` asks it, before
every run, whether the kernel contains the run's pieces (:func:`kernel_blockers`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from ..controllers import (
    ADRC,
    COAL,
    LQI,
    PD,
    PID,
    AdaptiveLuGre,
    AntiWindupPID,
    DynamicFeedback,
    FeedforwardPD,
)
from ..kernelspec import ControllerKernel, EstimatorKernel, PlantKernel
from ..params import GMS, Cart, DirectionalLuGre, ElastoPlastic, LuGre
from ..plant import Plant
from ..plant_models import ElastoPlasticPlant, GMSPlant
from ..plant_rig import CompliantPlant, RipplePlant
from ..sensing import KalmanVelocityObserver, VelocityEstimator
from .inputs import ConstantForce, OpenLoop

__all__ = ["CONTROLLERS", "PLANTS", "ESTIMATORS", "CONTROLLER_KERNELS", "PLANT_KERNELS",
           "ESTIMATOR_KERNELS", "KERNEL_PLANT_FRICTIONS", "controller_code", "plant_code",
           "estimator_code", "kernel_blockers"]

class KernelController(Protocol):
    """What the compiled engine reads from a controller: its class's kernel declaration.

    Every class of :data:`CONTROLLERS` has one (a
    :class:`~frictionlib.kernelspec.ControllerKernel`); the kernel reads the parameters and
    state it names from the instance after ``reset``.
    """

    kernel: ControllerKernel


#: The controllers the compiled engine runs, one line each (the kind codes follow this order).
CONTROLLERS = (
    PD,
    PID,
    COAL,
    DynamicFeedback,
    AntiWindupPID,
    FeedforwardPD,
    ADRC,
    OpenLoop,
    AdaptiveLuGre,
    LQI,
)
#: The plants it integrates (a :class:`Plant` has two kernels: the generic and the fused one).
PLANTS = (
    Plant,
    ElastoPlasticPlant,
    GMSPlant,
    RipplePlant,
    CompliantPlant,
)
#: The velocity estimators it runs.
ESTIMATORS = (
    VelocityEstimator,
    KalmanVelocityObserver,
)

#: The plant friction models whose plants the kernel integrates (exactly these types, not
#: subclasses: a subclass may change what the Python plant computes).
KERNEL_PLANT_FRICTIONS = (LuGre, DirectionalLuGre, ElastoPlastic, GMS)


def _declared(classes, attribute, kind):
    """The declarations of ``classes`` in order, checked: the right type, unique names."""
    out = []
    for cls in classes:
        found = cls.__dict__.get(attribute)
        for declaration in (found if isinstance(found, tuple) else (found,)):
            if not isinstance(declaration, kind):
                raise TypeError(f"{cls.__name__}.{attribute} must be a {kind.__name__} "
                                f"(frictionlib.kernelspec), not {declaration!r}")
            out.append(declaration)
    names = [d.name for d in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"kernel names declared twice: {', '.join(twice)}")
    return tuple(out)


#: Every declared kernel, in kind-code order.
CONTROLLER_KERNELS = _declared(CONTROLLERS, "kernel", ControllerKernel)
PLANT_KERNELS = _declared(PLANTS, "kernels", PlantKernel)
ESTIMATOR_KERNELS = _declared(ESTIMATORS, "kernel", EstimatorKernel)


def controller_code(kernel: ControllerKernel) -> int:
    """The kind code of a controller's kernel (its position in :data:`CONTROLLER_KERNELS`)."""
    return CONTROLLER_KERNELS.index(kernel)


def plant_code(kernel: PlantKernel) -> int:
    """The kind code of a plant's kernel (its position in :data:`PLANT_KERNELS`)."""
    return PLANT_KERNELS.index(kernel)


def estimator_code(kernel: EstimatorKernel) -> int:
    """The kind code of an estimator's kernel (its position in :data:`ESTIMATOR_KERNELS`)."""
    return ESTIMATOR_KERNELS.index(kernel)


def kernel_blockers(controller: object, cart: Cart, plant_friction: object,
                    external_force: Callable[[float, float, float], float] | None = None,
                    plant: object | None = None) -> list[str]:
    """Why the compiled kernel cannot run these pieces (an empty list if it can).

    Examples
    --------
    >>> class Mine:
    ...     def reset(self, dt): pass
    ...     def update(self, t, x, v, ref): return 0.0
    >>> kernel_blockers(PD(64.0, 11.4), Cart(), LuGre())
    []
    >>> kernel_blockers(Mine(), Cart(), LuGre())[0].split(" (")[0]
    'the controller Mine'
    """
    reasons = []
    cls = type(controller)
    if cls not in CONTROLLERS:
        reasons.append(f"the controller {cls.__name__} (the kernel contains the controllers "
                       "of frictionlib.simulation.kinds.CONTROLLERS, each declaring its "
                       "kernel; docs/architecture.md says how to add one)")
    else:
        replaced = [n for n in ("reset", "update", "kernel") if n in vars(controller)]
        if replaced:
            reasons.append(f"a {cls.__name__} whose {', '.join(replaced)} was replaced on "
                           "the instance")
    if external_force is not None and type(external_force) is not ConstantForce:
        reasons.append("an external_force callable (other than a ConstantForce)")
    if plant is not None:
        reasons.append("a custom plant")
    if type(cart) is not Cart:
        reasons.append(f"a cart of type {type(cart).__name__}")
    if type(plant_friction) not in KERNEL_PLANT_FRICTIONS:
        reasons.append(f"plant friction of type {type(plant_friction).__name__}")
    return reasons
