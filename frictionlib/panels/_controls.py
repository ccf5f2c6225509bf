"""Controls the panels share beyond :mod:`frictionlib.widgets`: a log slider whose default is exact.

A ``FloatLogSlider`` has the positions ``min + n·step`` (exponents, base 10); the browser
snaps its value to the nearest one. A default between two positions is therefore shown as —
and, once the slider is touched, replaced by — another number: the thesis's k1 = 350 read
355 in notebook 06, k2 = 450 read 454, v_s = 5 mm/s read 4.8 mm/s in notebook 05.
:func:`exact_log_slider` shifts the grid so that the default is a position; the ends move
inwards by less than one step. :data:`POLE_LABELS` are the pole sliders' labels.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeAlias

from ..widgets import log_slider

__all__ = ["exact_log_slider", "on_grid", "POLE_LABELS"]

#: What a panel builder returns: the ipywidgets box to show and the function its controls call
#: (``update.plot``, ``update.controls`` on it; see :mod:`frictionlib.panels`).
PanelPair: TypeAlias = tuple[Any, Callable[..., Any]]

#: Labels of the pole sliders of notebooks 06 and 07, one sign convention: b1, b2 ≥ 0 and
#: the poles −b1 ± b2 i (DESIGN: a pole has a negative real part).
POLE_LABELS = {"b1": "b1 [1/s] (poles −b1 ± b2 i)", "b2": "b2 [1/s] (poles −b1 ± b2 i)"}


def exact_log_slider(description, value, min, max, *, simulates=True, steps=100):
    """:func:`frictionlib.widgets.log_slider` with a grid through ``value``.

    Parameters
    ----------
    description : str
        Label with the unit, e.g. ``"k1 [N/m]"``.
    value : float
        The default (> 0), clamped into [min, max]; it becomes a slider position.
    min, max : float
        Nominal range (> 0); the ends used are the grid positions just inside it.
    simulates : bool
        True if moving it runs a simulation (acts on release).
    steps : int
        Positions per nominal range, as for ``log_slider``.

    Returns
    -------
    ipywidgets.FloatLogSlider

    Examples
    --------
    >>> s = exact_log_slider("k1 [N/m]", 350.0, 10.0, 2e4)
    >>> on_grid(s), s.value, 10.0 <= 10 ** s.min < 10.0 * 10 ** s.step
    (True, 350.0, True)
    """
    slider = log_slider(description, value, min, max, simulates=simulates, steps=steps)
    x, step = math.log10(slider.value), slider.step
    below = math.floor((x - slider.min) / step + 1e-9)
    above = math.floor((slider.max - x) / step + 1e-9)
    slider.min, slider.max = x - below * step, x + above * step
    return slider


def on_grid(slider, value=None, tol=1e-9):
    """Whether ``value`` (default the slider's) is one of a FloatLogSlider's positions."""
    value = slider.value if value is None else value
    n = (math.log(value, slider.base) - slider.min) / slider.step
    return abs(n - round(n)) < tol
