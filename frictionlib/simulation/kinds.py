"""The pieces the compiled engine runs, and why it cannot run others.

Importing this module imports no numba; :mod:`frictionlib.simulation.prepare` asks it, before
every run, whether the kernel contains the run's pieces (:func:`kernel_blockers`).
"""

from __future__ import annotations

from ..params import GMS, Cart, DirectionalLuGre, ElastoPlastic, LuGre
from .inputs import ConstantForce

__all__ = ["KERNEL_PLANT_FRICTIONS", "kernel_blockers"]

#: The plant friction models the compiled kernel integrates (exactly these types, not subclasses:
#: a subclass may change what the Python plant computes).
KERNEL_PLANT_FRICTIONS = (LuGre, DirectionalLuGre, ElastoPlastic, GMS)


def kernel_blockers(controller, cart, plant_friction, external_force=None, plant=None):
    """Why the compiled kernel cannot run these pieces (empty if it can)."""
    reasons = []
    cls = type(controller)
    if "_engine_spec" not in cls.__dict__:
        reasons.append(f"the controller {cls.__name__} (the kernel contains only the "
                       "controllers whose class defines _engine_spec; frictionlib.simulation.kernel says "
                       "how to add one)")
    else:
        replaced = [n for n in ("reset", "update", "_engine_spec") if n in vars(controller)]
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
