"""How a built-in piece declares the kernel that the compiled engine runs for it.

The compiled engine (:mod:`frictionlib.simulation.kernel`) contains no controller, plant or
estimator arithmetic of its own. Each piece keeps its arithmetic in one plain-Python function
beside its readable class — its *law* — which the class's own method calls (the Python
engine) and which numba compiles from the same source (the compiled engine). The class says
what the kernel needs to call that law with a declaration:

- :class:`ControllerKernel` — a controller: the names of its parameters and of its state,
  read from the instance after ``reset``;
- :class:`PlantKernel` — a plant: its sub-step law and the plant's vector of constants;
- :class:`EstimatorKernel` — a velocity estimator: its update law and its constants.

The engine generates the kind codes, the dispatcher and the list of kernel kinds from the
declarations of the classes listed in :mod:`frictionlib.simulation.kinds` (one line each).
Scalar helpers that a law calls (the 2×2 matrix exponential, p(v), the observer step) are
marked :func:`shared`: plain Python for the Python engine, compiled by numba from the same
source for the kernel (``numba.extending.register_jitable``), so no arithmetic has a twin.

This module imports neither numba nor anything of the package: every layer may use it.
``docs/architecture.md`` shows how to add a controller to both engines.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["ControllerKernel", "PlantKernel", "EstimatorKernel", "shared", "SHARED",
           "LOOP_INPUTS"]

#: The scalar helpers marked :func:`shared`, in the order they were defined.
SHARED: list[Callable] = []

#: What the loop passes to every controller law after its parameters and state: time [s],
#: measured position [m], velocity estimate [m/s], x_d [m], ẋ_d [m/s], ẍ_d [m/s²].
LOOP_INPUTS = ("t", "x_meas", "v_est", "xd", "vd", "ad")


def shared(fn: Callable) -> Callable:
    """Mark a scalar helper as compiled by the engine from its Python source; returns ``fn``.

    The function must be numba-compatible (floats, ``math``, indexing of float sequences:
    lists in Python, arrays in the kernel). Calling it from Python is unchanged.

    Examples
    --------
    >>> @shared
    ... def twice(x):
    ...     return 2.0 * x
    >>> twice(1.5), twice in SHARED
    (3.0, True)
    >>> SHARED.remove(twice)  # an example, not a helper of the engine
    """
    if fn not in SHARED:
        SHARED.append(fn)
    return fn


def _names(owner: str, what: str, names: tuple) -> tuple:
    if not isinstance(names, tuple) or not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"{owner}: {what} must be a tuple of attribute names, got {names!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"{owner}: {what} {names!r} repeats a name")
    return names


@dataclass(frozen=True)
class ControllerKernel:
    """What the compiled engine needs to run a controller: its law and the names it reads.

    The engine calls ``law(*params, *state, t, x_meas, v_est, xd, vd, ad)`` once per control
    sample, which returns ``(u [V], ẑ [m] or NaN, *new_state)``. ``params`` are read from the
    controller after ``reset`` (each a float, or a sequence of floats passed to the law as one
    array of ``vectors[name]`` entries), ``state`` too, and the final state is written back
    to the controller after the run, as the Python loop leaves it. The controller's own
    ``update`` calls the same law.

    Parameters
    ----------
    name : str
        The kind, unique among the kernels (e.g. ``"pd"``).
    law : callable
        A plain-Python function of scalars (and float sequences for ``vectors``), marked
        :func:`shared` or not (the engine compiles it either way).
    params : tuple of str
        Attribute names of the parameters, in the law's order.
    state : tuple of str
        Attribute names of the state the law advances, in the law's order.
    vectors : dict, optional
        Parameter name → its fixed length, for parameters that are float sequences.
    plays : bool
        The "controller" plays a voltage sampled before the run (:class:`OpenLoop`): the
        kernel reads the played value instead of calling a law.

    Examples
    --------
    >>> def gain_law(k, t, x_meas, v_est, xd, vd, ad):
    ...     return -k * (x_meas - xd), float("nan")
    >>> ControllerKernel("p_only", gain_law, params=("k",)).arity
    7
    """

    name: str
    law: Callable | None
    params: tuple = ()
    state: tuple = ()
    vectors: dict | None = None
    plays: bool = False

    def __post_init__(self) -> None:
        owner = f"ControllerKernel {self.name!r}"
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"{owner}: the name must be an identifier")
        _names(owner, "params", self.params)
        _names(owner, "state", self.state)
        for name, size in (self.vectors or {}).items():
            if name not in self.params or not isinstance(size, int) or size < 1:
                raise ValueError(f"{owner}: vectors[{name!r}] = {size!r} must name a "
                                 "parameter and give its length, an integer >= 1")
        if self.plays != (self.law is None):
            raise ValueError(f"{owner}: give a law, or plays=True without one")

    @property
    def arity(self) -> int:
        """Arguments of the law: parameters, state, then :data:`LOOP_INPUTS`."""
        return len(self.params) + len(self.state) + len(LOOP_INPUTS)

    def size(self, name: str) -> int:
        """Number of floats parameter ``name`` takes in the parameter vector."""
        return (self.vectors or {}).get(name, 1)


@dataclass(frozen=True)
class PlantKernel:
    """What the compiled engine needs to integrate a plant: its sub-step law.

    The engine calls ``substep(pv, x, v, z, f, h, zs, work)`` n times per control period
    (n = ``plant.substeps_for(dt)``, h = dt/n), which returns the new ``(x, v, z)``: ``pv``
    the plant's constants (``plant.kernel_vector()``, the very floats its Python ``substep``
    uses), ``zs`` the plant's further states (advanced in place: the GMS block deflections;
    empty for LuGre), ``work`` scratch space of :data:`WORK_LEN` floats, ``z`` the value the
    divergence test bounds. The Python plant's ``substep`` calls the same law.

    Parameters
    ----------
    name : str
        The kind, unique among the plant kernels.
    substep : callable
        The sub-step law.
    """

    name: str
    substep: Callable

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"PlantKernel {self.name!r}: the name must be an identifier")


@dataclass(frozen=True)
class EstimatorKernel:
    """What the compiled engine needs to run a velocity estimator: its update law.

    The engine calls ``update(ep, es, k, x_meas)`` at every control cycle k ≥ 1, which
    returns the velocity estimate [m/s] and advances the estimator's state ``es`` in place
    (``ep`` its constants). ``start(ep, es, x_meas, v0)`` is called at k = 0.

    Parameters
    ----------
    name : str
        The kind, unique among the estimator kernels.
    update, start : callable
        The laws.
    """

    name: str
    update: Callable
    start: Callable

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"EstimatorKernel {self.name!r}: the name must be an identifier")
