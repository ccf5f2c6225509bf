"""Small reusable pieces for the notebooks' interactive panels.

Two ideas:

1. **Slider factories that clamp.** :func:`float_slider`, :func:`int_slider`,
   :func:`log_slider` and :func:`choice` build ipywidgets controls whose
   default is clipped into [min, max] (a default outside the range is a bug
   in the notebook, not a reason to fail in the lab), with
   ``continuous_update=False`` whenever moving the control runs a
   simulation (``simulates=True``, the default): the callback then runs once
   on release instead of for every pixel of the drag.
2. **Build the figure once, update its artists.** :class:`LivePlot` creates a
   matplotlib figure shown inside an ``ipywidgets.Output``; ``update`` sets
   the lines' data, rescales and redraws. With the inline backend the same
   figure object is re-displayed in the Output with
   ``clear_output(wait=True)`` (no flicker, no ipympl needed).

:func:`panel` wires controls to an update function and lays out controls,
a status line and the figure. Per-notebook panels live in
:mod:`frictionlib.panels`; each returns ``(box, update)`` where ``update``
takes the controls' values as arguments, so a notebook (and a test) can call
it directly — nbmake does not see exceptions raised inside widget callbacks.
"""

from __future__ import annotations

import math

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["clamp", "float_slider", "int_slider", "log_slider", "choice", "control_extremes",
           "LivePlot", "snapshots_equal", "panel"]

_LAYOUT = dict(description_width="initial")


def clamp(value, low, high):
    """``value`` clipped into [low, high]; raises ValueError if low > high or not finite."""
    for name, x in (("value", value), ("low", low), ("high", high)):
        if not isinstance(x, (int, float, np.floating, np.integer)) or isinstance(x, bool) \
                or not math.isfinite(x):
            raise ValueError(f"clamp: {name} = {x!r} must be a finite number")
    if low > high:
        raise ValueError(f"clamp: empty range [{low}, {high}]")
    return min(max(value, low), high)


def float_slider(description, value, min, max, step=None, *, simulates=True,
                 readout_format=".3g", width="420px"):
    """A FloatSlider with the default clamped into [min, max].

    Parameters
    ----------
    description : str
        Label, with the unit, e.g. ``"a [1/s]"``.
    value, min, max : float
        Default and range.
    step : float, optional
        Default (max − min)/100.
    simulates : bool
        True if moving it runs a simulation: ``continuous_update=False``.
    """
    step = (max - min) / 100.0 if step is None else step
    return widgets.FloatSlider(value=clamp(value, min, max), min=min, max=max, step=step,
                               description=description, continuous_update=not simulates,
                               readout_format=readout_format, style=_LAYOUT,
                               layout=widgets.Layout(width=width))


def int_slider(description, value, min, max, step=1, *, simulates=True, width="420px"):
    """An IntSlider with the default clamped into [min, max] (see :func:`float_slider`)."""
    return widgets.IntSlider(value=int(clamp(value, min, max)), min=int(min), max=int(max),
                             step=int(step), description=description,
                             continuous_update=not simulates, style=_LAYOUT,
                             layout=widgets.Layout(width=width))


def log_slider(description, value, min, max, *, simulates=True, steps=100,
               readout_format=".3g", width="420px"):
    """A FloatLogSlider over [min, max] (both > 0), default clamped, ``steps`` per range."""
    if not (min > 0 and max > 0):
        raise ValueError(f"log_slider {description!r}: range [{min}, {max}] must be > 0")
    lo, hi = math.log10(min), math.log10(max)
    return widgets.FloatLogSlider(value=clamp(value, min, max), base=10, min=lo, max=hi,
                                  step=(hi - lo) / steps, description=description,
                                  continuous_update=not simulates,
                                  readout_format=readout_format, style=_LAYOUT,
                                  layout=widgets.Layout(width=width))


def choice(description, options, value=None):
    """ToggleButtons over ``options`` (default: the first)."""
    options = list(options)
    value = options[0] if value is None else value
    if value not in options:
        raise ValueError(f"choice {description!r}: {value!r} is not one of {options}")
    return widgets.ToggleButtons(options=options, value=value, description=description,
                                 style=_LAYOUT)


def control_extremes(control):
    """The values a learner can reach at the ends of a control.

    [min, max] of a slider (the actual values for a log slider, base**min and
    base**max), every option of a choice. Tests and the benchmark drive each
    panel through these.
    """
    if isinstance(control, widgets.FloatLogSlider):
        return [control.base ** control.min, control.base ** control.max]
    if isinstance(control, (widgets.FloatSlider, widgets.IntSlider)):
        return [control.min, control.max]
    return [o[1] if isinstance(o, tuple) else o for o in control.options]


def _in_ipython():
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython comes with ipywidgets
        return False
    return get_ipython() is not None


class LivePlot:
    """A matplotlib figure built once, shown in an ``ipywidgets.Output``, updated in place.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes.
    figsize : tuple
        Inches.
    sharex : bool
        Share the x axis between rows.

    Attributes
    ----------
    fig : matplotlib.figure.Figure
    axes : list of Axes (row-major)
    output : ipywidgets.Output
    lines : dict name → Line2D

    Examples
    --------
    >>> plot = LivePlot()
    >>> _ = plot.add_line("v", label="true v")
    >>> plot.update(v=([0, 1], [0, 2]))
    """

    def __init__(self, nrows=1, ncols=1, figsize=(7.5, 3.6), sharex=False):
        self.fig, axes = plt.subplots(nrows, ncols, figsize=figsize, sharex=sharex,
                                      squeeze=False, layout="constrained")
        # Closed at once: pyplot would otherwise display it a second time at
        # the end of the cell; the Output shows it instead.
        plt.close(self.fig)
        self.axes = list(axes.ravel())
        self.output = widgets.Output()
        self.lines = {}
        self._fixed_ylim = {}

    def add_line(self, name, ax=0, *args, **style):
        """Create an (empty) line called ``name`` on axes number ``ax``; returns the Line2D."""
        if name in self.lines:
            raise ValueError(f"LivePlot: a line named {name!r} exists already")
        (line,) = self.axes[ax].plot([], [], *args, **style)
        self.lines[name] = line
        return line

    def label(self, ax=0, xlabel=None, ylabel=None, title=None, legend=True):
        """Axis labels (with units), title (e.g. "cf. thesis fig. 6.12") and legend."""
        axes = self.axes[ax]
        if xlabel:
            axes.set_xlabel(xlabel)
        if ylabel:
            axes.set_ylabel(ylabel)
        if title:
            axes.set_title(title, fontsize="medium")
        if legend:
            axes.legend(loc="best", fontsize="small")

    def fix_ylim(self, ax, low, high):
        """Keep the y range of axes ``ax`` fixed at [low, high].

        For example, to show a blow-up leave it.
        """
        self._fixed_ylim[ax] = (low, high)
        self.axes[ax].set_ylim(low, high)

    def update(self, **data):
        """Set ``name=(x, y)`` for each named line, rescale the free axes, redraw."""
        for name, (x, y) in data.items():
            if name not in self.lines:
                raise ValueError(f"LivePlot.update: no line named {name!r} "
                                 f"(have {sorted(self.lines)})")
            with np.errstate(invalid="ignore", over="ignore"):
                y = np.asarray(y, dtype=float)
                # Non-finite points (a blown-up estimate) are not drawable.
                y = np.where(np.isfinite(y) & (np.abs(y) < 1e12), y, np.nan)
            self.lines[name].set_data(np.asarray(x, dtype=float), y)
        for i, ax in enumerate(self.axes):
            ax.relim()
            ax.autoscale_view()
            if i in self._fixed_ylim:
                ax.set_ylim(*self._fixed_ylim[i])
        self.redraw()

    def line_data(self, name):
        """Copies of (x, y) of a line (for tests)."""
        line = self.lines[name]
        return np.array(line.get_xdata(), dtype=float), np.array(line.get_ydata(), dtype=float)

    def snapshot(self):
        """{name: (x, y)} copies of every line, to tell whether an update changed the figure."""
        return {name: self.line_data(name) for name in self.lines}

    def redraw(self):
        """Draw the figure; inside IPython re-display it in the Output."""
        self.fig.canvas.draw_idle()
        if _in_ipython():
            from IPython.display import clear_output, display
            with self.output:
                clear_output(wait=True)
                display(self.fig)
        else:
            self.fig.canvas.draw()


def snapshots_equal(a, b):
    """True if two :meth:`LivePlot.snapshot` results hold the same data (NaN equals NaN)."""
    return a.keys() == b.keys() and all(
        np.array_equal(a[n][0], b[n][0]) and np.array_equal(a[n][1], b[n][1], equal_nan=True)
        for n in a)


def panel(controls, update, plot, status=None, title=None):
    """Wire ``controls`` (dict argument name → widget) to ``update`` and lay them out.

    Moving any control calls ``update(**{name: control.value})``; exceptions
    inside the callback are shown in the status line (the notebook cell that
    built the panel has already finished, so they would otherwise vanish).

    Returns
    -------
    ipywidgets.VBox
        Title, controls, status line and the figure's Output. The status
        widget is ``box.status``, the controls ``box.controls``; ``update``
        gets ``update.plot`` and ``update.controls`` too, so that a test (or a
        notebook) holding only the update function can reach them.
    """
    status = widgets.HTML() if status is None else status

    def callback(_change=None):
        try:
            update(**{name: w.value for name, w in controls.items()})
        except Exception as exc:  # shown to the learner, not swallowed silently
            status.value = f"<b style='color:#b00'>error:</b> {type(exc).__name__}: {exc}"

    for w in controls.values():
        w.observe(callback, names="value")
    children = ([widgets.HTML(f"<b>{title}</b>")] if title else []) + list(controls.values())
    box = widgets.VBox(children + [status, plot.output])
    box.status = status
    box.controls = controls
    update.plot, update.controls = plot, controls
    return box
