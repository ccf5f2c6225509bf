"""Inputs that are not controllers: a played voltage (:class:`OpenLoop`) and a constant force."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from ..kernelspec import ControllerKernel
from ..params import validate_number
from ..references import RefSample

__all__ = ["OpenLoop", "ConstantForce"]

class OpenLoop:
    """A "controller" that plays a given voltage u(t) [V] (open-loop tests, figs. 5.2–5.4).

    Parameters
    ----------
    voltage : callable
        ``u(t)`` in volts for t in seconds (scalar in, scalar out). If it also has a
        ``played(times)`` method (an array of times [s] in, the array of volts out, the
        same values as calling it at each), the compiled engine takes every sample from it
        at once instead of calling ``u(t)`` once per sample in Python (a replayed record).
    """

    #: The compiled engine plays :meth:`played` instead of calling a law.
    kernel = ControllerKernel("open_loop", None, plays=True)

    def __init__(self, voltage: Callable[[float], float]) -> None:
        if not callable(voltage):
            raise ValueError(f"OpenLoop: voltage {voltage!r} must be a callable u(t) in V")
        self.voltage = voltage

    def reset(self, dt: float) -> None:
        """Nothing to reset: the input depends on time only."""

    def update(self, t: float, x_meas: float, v_est: float, ref: RefSample) -> float:
        """u(t) [V]."""
        return float(self.voltage(t))

    def played(self, times: npt.NDArray[np.float64] | Sequence[float]) -> npt.NDArray[np.float64]:
        """u(t) [V] at each of ``times`` [s]: the calls :meth:`update` makes, made before the
        run (the compiled engine plays them).

        Examples
        --------
        >>> OpenLoop(lambda t: 2.0 * t).played(np.array([0.0, 0.5, 1.0])).tolist()
        [0.0, 1.0, 2.0]
        """
        voltage = self.voltage
        vectorised = getattr(voltage, "played", None)
        if callable(vectorised):
            return np.asarray(vectorised(np.asarray(times, dtype=float)), dtype=float)
        out = np.empty(len(times))
        t = 0.0
        try:
            for k, t in enumerate(np.asarray(times, dtype=float).tolist()):
                out[k] = float(voltage(t))
        except Exception as error:
            error.add_note(f"(raised in OpenLoop.voltage(t) at t = {t:.6g} s, sampled before "
                           "the run by the compiled engine)")
            raise
        return out


class ConstantForce:
    """A constant external force [N] on the cart: ``external_force=ConstantForce(f)``.

    The same as ``lambda t, x, v: f``, but the compiled engine knows it (any
    other callable makes :func:`simulate` run the Python loop); the
    identification's force offset is one.

    Parameters
    ----------
    force : float
        Force [N], positive along x.

    Examples
    --------
    >>> ConstantForce(-0.5)(0.0, 0.1, 0.0)
    -0.5
    """

    def __init__(self, force: float) -> None:
        self.force = validate_number("ConstantForce", "force", force,
                                     allowed="a finite force in N")

    def __call__(self, t: float, x: float, v: float) -> float:
        """The force [N], whatever t [s], x [m] and v [m/s]."""
        return self.force

    def __repr__(self) -> str:
        return f"ConstantForce({self.force!r})"


