"""Small reusable pieces for the notebooks' interactive panels.

Two ideas:

1. **Slider factories that clamp.** :func:`float_slider`, :func:`int_slider`,
   :func:`log_slider` and :func:`choice` build ipywidgets controls whose
   default is clipped into [min, max] (a default outside the range is a bug
   in the notebook, not a reason to fail in the lab), with
   ``continuous_update=False`` whenever moving the control runs a
   simulation (``simulates=True``, the default): the callback then runs once
   on release instead of for every pixel of the drag.
2. **Build the figure once, update its artists, send one PNG.** :class:`LivePlot`
   creates a matplotlib figure on its own Agg canvas, shown by an
   ``ipywidgets.Image``; ``update`` sets the lines' data, rescales, draws
   the figure and sends the PNG as the Image's value (a binary comm
   message, no base64, no output-area churn). The constrained layout is
   solved on the first draw and again only when a text outgrows its room;
   axes whose ranges and texts did not change are pasted from the last draw
   and only their lines drawn (see :meth:`LivePlot.render`). Why: the
   real-browser measurement (``tests/browser/``) found that with the inline
   backend (``display(fig)`` in an ``Output``) every update drew the whole
   figure twice (layout pass and ``bbox_inches="tight"``), solving the layout
   each time, which was most of what a learner waited for after releasing a
   slider (``benchmarks/latency.py`` measures release → figure in Chromium);
   ticks, labels and legends (text) are most of a draw. Legends sit below
   their axes, fixed (a ``loc="best"`` legend covered data and searched every
   point for its place at each draw), and a line denser than its pixel
   columns is drawn through its M4 points (:func:`m4_select`: at most four
   points per pixel column, however many samples).
   No ipympl needed, and the panels' figures do not depend on the kernel's
   matplotlib backend.

:func:`panel` wires controls to an update function and lays out controls,
a status line and the figure. Per-notebook panels live in
:mod:`frictionlib.panels`; each returns ``(box, update)`` where ``update``
takes the controls' values as arguments, so a notebook (and a test) can call
it directly — nbmake does not see exceptions raised inside widget callbacks.
Every control change handled by a panel is timed (the update, and the part
spent drawing and encoding the figure); :func:`callback_log` returns the
recent ones, for the latency measurement.
"""

from __future__ import annotations

import collections
import contextlib
import io
import math
import time
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, TypeAlias, cast

import ipywidgets as widgets
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.transforms import Bbox
from numpy.typing import ArrayLike
from PIL import Image as _PILImage  # matplotlib's own dependency (its PNG writer)

from .figures import drawn_tick_labels

if TYPE_CHECKING:
    from matplotlib.collections import QuadMesh
    from matplotlib.colors import Colormap, Normalize
    from matplotlib.lines import Line2D
    from matplotlib.typing import ColorType

__all__ = ["clamp", "float_slider", "int_slider", "log_slider", "choice", "control_extremes",
           "PAGE_WIDTH_IN", "LivePlot", "snapshots_equal", "m4_select", "panel",
           "callback_log"]

_LAYOUT = dict(description_width="initial")

#: The width every panel figure is designed for [in]: at 100 dpi 620 px, what the book's
#: column shows without shrinking at a 1 280 px window (624 px; 714 px at 1 400 px) and well
#: inside JupyterLab's output area at 1 400 px (968 px). Measured in Chromium by
#: tests/browser (the harness's figures_unfit).
PAGE_WIDTH_IN = 6.2

#: :meth:`LivePlot.snapshot`: name → (x, y) of a line, (shape, values) of a mesh.
Snapshot: TypeAlias = dict[str, tuple[np.ndarray, np.ndarray]]


def clamp(value: float, low: float, high: float) -> float:
    """``value`` clipped into [low, high]; raises ValueError if low > high or not finite."""
    for name, x in (("value", value), ("low", low), ("high", high)):
        if not isinstance(x, (int, float, np.floating, np.integer)) or isinstance(x, bool) \
                or not math.isfinite(x):
            raise ValueError(f"clamp: {name} = {x!r} must be a finite number")
    if low > high:
        raise ValueError(f"clamp: empty range [{low}, {high}]")
    return min(max(value, low), high)


def float_slider(description: str, value: float, min: float, max: float, step: float | None = None,
                 *, simulates: bool = True, readout_format: str = ".3g",
                 width: str = "420px") -> widgets.FloatSlider:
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


def int_slider(description: str, value: float, min: float, max: float, step: float = 1, *,
               simulates: bool = True, width: str = "420px") -> widgets.IntSlider:
    """An IntSlider with the default clamped into [min, max] (see :func:`float_slider`)."""
    return widgets.IntSlider(value=int(clamp(value, min, max)), min=int(min), max=int(max),
                             step=int(step), description=description,
                             continuous_update=not simulates, style=_LAYOUT,
                             layout=widgets.Layout(width=width))


def log_slider(description: str, value: float, min: float, max: float, *, simulates: bool = True,
               steps: int = 100, readout_format: str = ".3g",
               width: str = "420px") -> widgets.FloatLogSlider:
    """A FloatLogSlider over [min, max] (both > 0), default clamped, ``steps`` per range."""
    if not (min > 0 and max > 0):
        raise ValueError(f"log_slider {description!r}: range [{min}, {max}] must be > 0")
    lo, hi = math.log10(min), math.log10(max)
    return widgets.FloatLogSlider(value=clamp(value, min, max), base=10, min=lo, max=hi,
                                  step=(hi - lo) / steps, description=description,
                                  continuous_update=not simulates,
                                  readout_format=readout_format, style=_LAYOUT,
                                  layout=widgets.Layout(width=width))


def choice(description: str, options: Iterable[Any], value: Any = None) -> widgets.ToggleButtons:
    """ToggleButtons over ``options`` (default: the first)."""
    options = list(options)
    value = options[0] if value is None else value
    if value not in options:
        raise ValueError(f"choice {description!r}: {value!r} is not one of {options}")
    return widgets.ToggleButtons(options=options, value=value, description=description,
                                 style=_LAYOUT)


def control_extremes(control: widgets.ValueWidget) -> list[Any]:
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
    """A matplotlib figure built once, shown by an ``ipywidgets.Image``, updated in place.

    The figure is not a pyplot figure (nothing displays it a second time at the
    end of a cell) and has its own Agg canvas. Each :meth:`redraw` inside a
    kernel draws it once and sends the PNG to the browser; outside IPython
    (tests, scripts) nothing can show it, so only :meth:`render` draws.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes.
    figsize : tuple
        Inches (default :data:`PAGE_WIDTH_IN` wide).
    sharex : bool
        Share the x axis between rows.
    dpi : float
        Pixels per inch of the PNG (100: a 6.2 in wide figure is 620 px).

    Attributes
    ----------
    fig : matplotlib.figure.Figure
    axes : list of Axes (row-major)
    output : ipywidgets.Image
        The widget that shows the figure (the PNG of the last redraw).
    lines : dict name → Line2D
    last_render : dict or None
        Cost of the last :meth:`render`: ``draw_ms``, ``encode_ms``,
        ``png_bytes``, ``relayout`` (whether the layout was solved again).
    renders : list of dict
        The ``last_render`` of every figure :meth:`redraw` sent since a panel's
        callback began (a panel that refines its figure sends more than one).

    Examples
    --------
    >>> plot = LivePlot()
    >>> _ = plot.add_line("v", label="true v")
    >>> plot.update(v=([0, 1], [0, 2]))
    >>> png = plot.render()
    >>> png[:8] == b"\\x89PNG\\r\\n\\x1a\\n", plot.last_render["relayout"]
    (True, True)
    >>> _ = plot.render(); plot.last_render["relayout"]   # same labels: layout kept
    False
    """

    #: :meth:`update` keeps an axis range while the data fill at least this fraction of it,
    KEEP_FILL = 0.7
    #: and when the data outgrow it, widens the side they left by this fraction of their span.
    GROW = 0.1

    def __init__(self, nrows: int = 1, ncols: int = 1,
                 figsize: tuple[float, float] = (PAGE_WIDTH_IN, 3.4), sharex: bool = False,
                 dpi: float = 100) -> None:
        if not (nrows >= 1 and ncols >= 1):
            raise ValueError(f"LivePlot: grid {nrows}×{ncols} must have at least one axes")
        if not (dpi > 0 and math.isfinite(dpi)):
            raise ValueError(f"LivePlot: dpi = {dpi!r} must be a positive number")
        self.fig = Figure(figsize=figsize, dpi=dpi)
        FigureCanvasAgg(self.fig)  # attaches itself: fig.canvas.draw() renders
        axes = self.fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
        self.axes = list(axes.ravel())
        # At its own pixel size: the box around it (as wide as its widest control or status
        # line) stretched it (a 640 px figure shown 844 px wide, blurred); at most as wide
        # as the page, where a narrow window shrinks it rather than scrolling sideways.
        self.output = widgets.Image(format="png", layout=widgets.Layout(
            width=f"{round(figsize[0] * dpi)}px", max_width="100%", height="auto"))
        self.lines: dict[str, Line2D] = {}
        self.meshes: dict[str, QuadMesh] = {}
        self._fixed_ylim: dict[int, tuple[float, float]] = {}
        self._layout = ConstrainedLayoutEngine()
        # text lengths at the last layout; None: never laid out
        self._label_sizes: list[Any] | None = None
        self._scaled = False      # update() has rescaled once (later ones keep ranges)
        # furniture key, pixels without lines, axes' areas
        self._background: dict[str, Any] | None = None
        self._legend_axes: list[int] = []    # axes whose legend goes below them (see label())
        self._legend_drops: dict[int, float] = {}  # axes → how far below it its legend went [px]
        self._legend_pixels: dict[int, Any] = {}   # axes → (box, pixels) of its legend as drawn
        for ax in self.axes:
            # no offset text ("+1e3" over the axis): the title is not re-placed above it
            ax.ticklabel_format(useOffset=False)
        self.last_render: dict[str, Any] | None = None
        # what each redraw cost since the panel's callback began
        self.renders: list[dict[str, Any]] = []

    def add_line(self, name: str, ax: int = 0, *args: Any, **style: Any) -> Line2D:
        """Create an (empty) line called ``name`` on axes number ``ax``; returns the Line2D."""
        if name in self.lines:
            raise ValueError(f"LivePlot: a line named {name!r} exists already")
        (line,) = self.axes[ax].plot([], [], *args, **style)
        self.lines[name] = line
        return line

    def add_mesh(self, name: str, ax: int, x_edges: ArrayLike, y_edges: ArrayLike, *,
                 cmap: str | Colormap = "viridis", norm: Normalize | None = None,
                 bad: ColorType = "0.75") -> QuadMesh:
        """Create an (empty) colour mesh called ``name`` over cells with these edges.

        For a map such as a gain map: :meth:`update` with ``name=values``
        (a 2-D array, one row per y cell, one column per x cell; NaN drawn in
        the ``bad`` colour) recolours the cells and nothing else. The axes
        ``ax`` keeps the range of the edges (it is not autoscaled), and the
        mesh is drawn under the lines, like them on the kept background.

        Parameters
        ----------
        name : str
        ax : int
            Number of the axes.
        x_edges, y_edges : array_like
            Cell edges, increasing (n + 1 for n cells).
        cmap : str or Colormap
        norm : matplotlib.colors.Normalize, optional
            Fixed colour scale (a colour bar drawn for it stays right).
        bad : color
            Colour of NaN cells.

        Returns
        -------
        matplotlib.collections.QuadMesh

        Examples
        --------
        >>> plot = LivePlot()
        >>> _ = plot.add_mesh("map", 0, [0.0, 1.0, 2.0], [0.0, 1.0])
        >>> plot.update(map=[[1.0, np.nan]])
        >>> plot.mesh_data("map").tolist(), [float(x) for x in plot.axes[0].get_xlim()]
        ([[1.0, nan]], [0.0, 2.0])
        """
        import matplotlib as mpl

        if name in self.lines or name in self.meshes:
            raise ValueError(f"LivePlot: a line or mesh named {name!r} exists already")
        x_edges, y_edges = np.asarray(x_edges, dtype=float), np.asarray(y_edges, dtype=float)
        colours = mpl.colormaps[cmap] if isinstance(cmap, str) else cmap
        colours = colours.with_extremes(bad=bad)
        axes = self.axes[ax]
        empty = np.ma.masked_invalid(np.full((len(y_edges) - 1, len(x_edges) - 1), np.nan))
        mesh = axes.pcolormesh(x_edges, y_edges, empty, cmap=colours, norm=norm, shading="flat",
                               zorder=0.5)
        axes.set_xlim(x_edges[0], x_edges[-1])
        axes.set_ylim(y_edges[0], y_edges[-1])
        axes.set_autoscale_on(False)
        self.meshes[name] = mesh
        return mesh

    def mesh_data(self, name: str) -> np.ndarray:
        """A copy of a mesh's values as a 2-D float array (NaN where masked; for tests)."""
        mesh = self.meshes[name]
        values: np.ndarray = np.ma.filled(np.ma.asarray(mesh.get_array(), dtype=float), np.nan)
        rows, cols = np.shape(mesh.get_coordinates())[:2]
        return np.array(values, dtype=float).reshape(rows - 1, cols - 1)

    def label(self, ax: int = 0, xlabel: str | None = None, ylabel: str | None = None,
              title: str | None = None, legend: bool = True) -> None:
        """Axis labels (with units), title (e.g. "cf. thesis fig. 6.12") and legend.

        The legend goes below the axes (under its x axis's labels), in as many columns as
        fit the axes' width: never over the data, and fixed, so that drawing new data
        never moves it (a ``loc="best"`` legend inside the axes covered data, searched
        every line's points for a place at each draw and made the whole figure be drawn
        again whenever it moved). It is made at the first :meth:`render`, from the
        labelled lines of the axes then.
        """
        axes = self.axes[ax]
        if xlabel:
            axes.set_xlabel(xlabel)
        if ylabel:
            axes.set_ylabel(ylabel)
        if title:
            # y given: matplotlib no longer re-places the title above the top tick labels
            # at each draw (there are none: offsets are off, ticks are below and left)
            axes.set_title(title, fontsize="medium", y=1.0)
        if legend and ax not in self._legend_axes:
            self._legend_axes.append(ax)

    def fix_ylim(self, ax: int, low: float, high: float) -> None:
        """Keep the y range of axes ``ax`` fixed at [low, high].

        For example, to show a blow-up leave it.
        """
        self._fixed_ylim[ax] = (low, high)
        self.axes[ax].set_ylim(low, high)

    def update(self, **data: Any) -> None:
        """Set ``name=(x, y)`` for each named line, rescale the free axes, redraw.

        Rescaling grows an axis at once to fit the data (with :attr:`GROW`
        of headroom on the side that grew), but keeps its range while the new
        data fill at least :attr:`KEEP_FILL` of it (a few percent of change
        does not move every tick). Dragging a slider then mostly leaves the
        axes as they are, and :meth:`render` redraws only the lines.
        """
        for name, value in data.items():
            if name in self.meshes:
                values = np.asarray(value, dtype=float)
                with np.errstate(invalid="ignore"):
                    self.meshes[name].set_array(np.ma.masked_invalid(values).ravel())
                continue
            if name not in self.lines:
                raise ValueError(f"LivePlot.update: no line or mesh named {name!r} "
                                 f"(have {sorted(self.lines) + sorted(self.meshes)})")
            x, y = value
            with np.errstate(invalid="ignore", over="ignore"):
                y = np.asarray(y, dtype=float)
                # Non-finite points (a blown-up estimate) are not drawable.
                y = np.where(np.isfinite(y) & (np.abs(y) < 1e12), y, np.nan)
            self.lines[name].set_data(np.asarray(x, dtype=float), y)
        for i, ax in enumerate(self.axes):
            if not (ax.get_autoscalex_on() or ax.get_autoscaley_on()):
                continue  # a fixed range (a mesh's axes): the lines on it do not move it
            before = (ax.get_xlim(), ax.get_ylim()) if self._scaled else None
            ax.relim()
            ax.autoscale_view()
            if before is not None:
                lim = ax.dataLim
                for axis, old, extent, get, put in (
                        (ax.xaxis, before[0], lim.intervalx, ax.get_xlim, ax.set_xlim),
                        (ax.yaxis, before[1], lim.intervaly, ax.get_ylim, ax.set_ylim)):
                    if not axis.get_inverted() and np.all(np.isfinite(extent)):
                        put(_next_range(old, get(), extent, axis.get_scale() == "log",
                                        self.KEEP_FILL, self.GROW),
                            auto=None)  # auto=None: stays autoscaled
            if i in self._fixed_ylim:
                ax.set_ylim(*self._fixed_ylim[i])
        self._scaled = True
        self.redraw()

    def line_data(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Copies of (x, y) of a line (for tests)."""
        line = self.lines[name]
        return np.array(line.get_xdata(), dtype=float), np.array(line.get_ydata(), dtype=float)

    def snapshot(self) -> Snapshot:
        """{name: (x, y)} copies of every line (and ``(shape, values)`` of every mesh), to tell
        whether an update changed the figure."""
        shot = {name: self.line_data(name) for name in self.lines}
        for name in self.meshes:
            values = self.mesh_data(name)
            shot[name] = (np.array(values.shape, dtype=float), values.ravel())
        return shot

    def _text_sizes(self, ax):
        """The room ``ax``'s texts take across the layout's margins [px] (tick labels formatted
        for the current ranges, not drawn).

        The widest y tick label and the tallest x tick label (10³ is taller than 10), the
        offset texts, the x label's and the title's height, the y label's width: a longer
        title or axis label on one line takes no more room across (it is centred), so it
        does not make the layout be solved again; a y tick label of as many characters but
        wider glyphs ("1000" after "−0.5") does.
        """
        renderer = self.fig.canvas.get_renderer()

        def extent(texts, side):
            boxes = [t.get_window_extent(renderer) for t in texts
                     if t.get_visible() and t.get_text()]
            return max((b.width if side == "w" else b.height for b in boxes), default=0.0)

        sizes = []
        for axis, side in ((ax.xaxis, "h"), (ax.yaxis, "w")):
            sizes += [extent(drawn_tick_labels(axis), side),
                      extent([axis.get_offset_text()], side), extent([axis.label], side)]
        return sizes + [extent([ax.title], "h")]

    def _outgrown(self, indices):
        """True if a text of one of these axes needs more room than at the last layout."""
        return any(new > old + 0.5 for i in indices
                   for new, old in zip(self._text_sizes(self.axes[i]), self._label_sizes[i]))

    def _furniture(self):
        """What of each axes but its lines can change: limits, scales, texts, artists."""
        keys = []
        for ax in self.axes:
            legend = ax.get_legend()
            entries = None if legend is None else tuple(t.get_text() for t in legend.get_texts())
            keys.append((ax.get_xlim(), ax.get_ylim(), ax.get_xscale(), ax.get_yscale(),
                         ax.get_title(), ax.get_xlabel(), ax.get_ylabel(),
                         len(ax.get_children()), ax.get_visible(), entries))
        return (tuple(self.fig.get_size_inches()), self.fig.dpi), keys

    @contextlib.contextmanager
    def _hidden(self, axes=()):
        """Lines and meshes hidden (and ``axes``) inside the block, restored afterwards."""
        artists = list(self.meshes.values()) + list(self.lines.values()) + list(axes)
        shown = [a.get_visible() for a in artists]
        for a in artists:
            a.set_visible(False)
        try:
            yield
        finally:
            for a, visible in zip(artists, shown):
                a.set_visible(visible)

    def _place_legends(self, renderer):
        """Legends of the labelled axes below their x axis, as many columns as fit.

        Returns whether a legend was made or moved (the layout must then make room).
        """
        from matplotlib.transforms import Affine2D

        moved = False
        for i in self._legend_axes:
            ax = self.axes[i]
            handles, labels = ax.get_legend_handles_labels()
            if not handles:
                continue
            box = ax.get_window_extent(renderer)
            under = ax.xaxis.get_tightbbox(renderer)
            # below the tick marks too (the x axis's box holds its labels only), so that a
            # partial redraw of the axes (their area padded by 2 px) stays off the legend
            tick = ax.xaxis.get_major_ticks()[0]
            marks = (tick.tick1line.get_markersize() * self.fig.dpi / 72.0
                     if tick.get_tickdir() != "in" else 0.0)
            drop = round(max(marks, 0.0 if under is None else box.y0 - under.y0), 1)
            legend, placed = ax.get_legend(), self._legend_drops.get(i)
            if (legend is not None and placed == drop
                    and legend.get_window_extent(renderer).width <= box.width):
                continue   # where it was, and it still fits across
            # in pixels below the axes' bottom edge: under its tick labels and x label
            anchor = ax.transAxes + Affine2D().translate(0.0, -(drop + LEGEND_GAP_PX))
            # the legend's samples copy their line's style, visibility included: the lines
            # are hidden while the background is drawn, not when their samples are made
            shown = [h.get_visible() for h in handles]
            for h in handles:
                h.set_visible(True)
            try:
                for ncols in range(len(handles), 0, -1):
                    legend = ax.legend(handles, labels, loc="upper center", ncols=ncols,
                                       bbox_to_anchor=(0.5, 0.0), bbox_transform=anchor,
                                       fontsize="small", frameon=False, borderaxespad=0.0,
                                       borderpad=0.2, columnspacing=1.2, handlelength=1.6)
                    if legend.get_window_extent(renderer).width <= box.width:
                        break
            finally:
                for h, visible in zip(handles, shown):
                    h.set_visible(visible)
            self._legend_drops[i] = drop
            moved = True
        return moved

    def _reserve_y_tick_room(self, renderer):
        """Put each left y label at a fixed distance from its axes, leaving its tick labels
        :data:`Y_TICK_SPARE` more room than they take now; {axes number: that room [px]}.

        The layout makes room for the label where it is, so tick labels that grow by up
        to two characters ("5" → "−20", the most common change when a slider moves a
        range) still fit and do not make it be solved again (measured: a solve is 2–3 ×
        the cost of a draw; 02's stick-slip solved it on 2 of 7 moves).
        """
        from matplotlib.transforms import Affine2D

        room = {}
        for i, ax in enumerate(self.axes):
            axis = ax.yaxis
            label = axis.label
            if (not label.get_visible() or not label.get_text()
                    or axis.get_label_position() != "left"):
                continue
            ticks = drawn_tick_labels(axis)
            ticks = [t for t in ticks if t.get_text()]
            if not ticks:
                continue
            width = max(t.get_window_extent(renderer).width for t in ticks)
            spare = renderer.get_text_width_height_descent(
                Y_TICK_SPARE, ticks[0].get_fontproperties(), ismath=False)[0]
            tick = axis.get_major_ticks()[0]
            px = self.fig.dpi / 72.0
            length = tick.tick1line.get_markersize() if tick.get_tickdir() != "in" else 0.0
            room[i] = width + spare
            offset = (length + tick.get_pad() + axis.labelpad) * px + room[i]
            axis.set_label_coords(0.0, 0.5, transform=ax.transAxes
                                  + Affine2D().translate(-offset, 0.0))
        return room

    def _solve_layout(self, renderer):
        """Constrained layout, with the legends below their axes; the texts' room kept."""
        self._legend_pixels = {}   # the legends move with the layout: drawn again
        room = self._reserve_y_tick_room(renderer)
        self._layout.execute(self.fig)
        for _ in range(2):   # a new legend takes room, the room moves the x labels: twice
            if not self._place_legends(renderer):
                break
            self._layout.execute(self.fig)
        self._label_sizes = [self._text_sizes(ax) for ax in self.axes]
        for i, width in room.items():   # field 3: the y tick labels' width
            self._label_sizes[i][3] = max(self._label_sizes[i][3], width)

    def _legends(self):
        """{axes number: legend} of the axes with a visible legend."""
        found = {}
        for i, ax in enumerate(self.axes):
            legend = ax.get_legend()
            if legend is not None and legend.get_visible():
                found[i] = legend
        return found

    @contextlib.contextmanager
    def _pasted_legends(self, indices):
        """Inside the block the legends of axes ``indices`` are hidden if their pictures are
        kept (they are pasted back by :meth:`_paste_legends`); yields the numbers hidden.

        A legend never changes between layouts (its entries are fixed, it sits below its
        axes, off the data), but drawing one lays out and renders all its texts again:
        measured, 40 % of drawing 02's stick-slip figure without its lines.
        """
        legends = self._legends()
        hidden = [i for i in indices if i in legends and i in self._legend_pixels]
        for i in hidden:
            legends[i].set_visible(False)
        try:
            yield hidden
        finally:
            for i in hidden:
                legends[i].set_visible(True)

    def _paste_legends(self, indices):
        canvas = self.fig.canvas
        for i in indices:
            canvas.restore_region(self._legend_pixels[i][1])

    def _keep_legends(self, renderer, indices):
        """Keep the pictures of the legends of axes ``indices`` just drawn, if not kept yet."""
        canvas = self.fig.canvas
        for i, legend in self._legends().items():
            if i in indices and i not in self._legend_pixels:
                box = legend.get_window_extent(renderer).padded(1)
                self._legend_pixels[i] = (box, canvas.copy_from_bbox(box))

    def _draw_background(self):
        """Draw every axes without lines and meshes; keep the pixels and, for partial
        redraws, each axes' area. Returns whether the layout was solved again.

        A legend drawn before since the last layout is pasted from its kept picture."""
        canvas = self.fig.canvas
        renderer = canvas.get_renderer()
        with self._hidden():
            relayout = (self._label_sizes is None
                        or self._outgrown(range(len(self.axes))))
            if relayout:
                self._solve_layout(renderer)
            every = range(len(self.axes))
            with self._pasted_legends(every) as pasted:
                canvas.draw()
                # the axes' areas without their legends (whose boxes are kept with them)
                boxes = ([_decorations(ax, renderer, legend=False) for ax in self.axes]
                         if len(self.axes) > 1 else [None])
            self._paste_legends(pasted)
            self._keep_legends(renderer, every)
            pixels = canvas.copy_from_bbox(self.fig.bbox)
        figure, keys = self._furniture()
        self._background = dict(figure=figure, axes=keys, pixels=pixels, boxes=boxes)
        return relayout

    def _redraw_axes(self, changed):
        """Draw only the ``changed`` axes into the kept background; False if it cannot.

        It cannot when a text of theirs outgrew the layout, or when their old or
        new area (ticks, labels and title included) reaches into another axes' area
        or into a legend (each stays as the background has it: its picture is kept,
        see :meth:`_pasted_legends`): then the whole background is drawn again.
        """
        canvas, bg = self.fig.canvas, self._background
        if self._outgrown(changed):
            return False
        others = [ax for i, ax in enumerate(self.axes) if i not in changed]
        renderer = canvas.get_renderer()
        # where the changed axes will draw, from their texts placed for the new ranges (not
        # drawn: a partial redraw that turns out impossible would cost a whole draw)
        boxes = {i: _decorations(self.axes[i], renderer, legend=False) for i in changed}
        areas = {i: Bbox.union([boxes[i], bg["boxes"][i]]).padded(2) for i in changed}
        drawn = {i: legend for i, legend in self._legends().items()
                 if i in changed and i not in self._legend_pixels}
        for i, legend in drawn.items():   # a legend not kept yet is drawn with its axes
            areas[i] = Bbox.union([areas[i], legend.get_window_extent(renderer)])
        keep_off = [bg["boxes"][j] for j in range(len(self.axes)) if j not in changed]
        keep_off += [box for i, (box, _) in self._legend_pixels.items() if i not in drawn]
        for area in areas.values():
            if any(area.overlaps(box) for box in keep_off):
                return False
        with self._hidden(others), self._pasted_legends(changed):
            canvas.draw()
            fresh = [canvas.copy_from_bbox(area) for area in areas.values()]
            self._keep_legends(renderer, list(drawn))
        canvas.restore_region(bg["pixels"])
        for picture in fresh:
            canvas.restore_region(picture)
        bg["pixels"] = canvas.copy_from_bbox(self.fig.bbox)
        for i in changed:
            bg["boxes"][i] = boxes[i]
        bg["figure"], bg["axes"] = self._furniture()
        return True

    def render(self) -> bytes:
        """Draw the figure and return it as PNG bytes.

        Four savings over drawing the whole figure each time. The constrained
        layout is solved on the first call and again only when some tick label,
        offset text, axis label or title got longer than at the last layout (it
        would no longer fit). While no axis range, scale or text changed (see
        :meth:`update`), the axes, ticks, labels and legends are pasted from the
        last draw and only the lines (and meshes) are drawn on them. When some axes
        changed, only those are drawn again (unless their area reaches into
        another's). And a line with more points than pixel columns to show them
        is drawn through its M4 points (:func:`m4_select`: the same pixels). The
        cost is left in :attr:`last_render` (``full``: the whole background was
        drawn; ``axes_redrawn``: how many axes were).

        Returns
        -------
        bytes
            The PNG (RGB, ``dpi`` of the constructor).
        """
        canvas = cast(FigureCanvasAgg, self.fig.canvas)  # attached in __init__
        wall, start = time.time(), time.perf_counter()
        figure, keys = self._furniture()
        bg, relayout = self._background, False
        changed = (list(range(len(self.axes))) if bg is None or bg["figure"] != figure
                   else [i for i, key in enumerate(keys) if key != bg["axes"][i]])
        full = len(changed) == len(self.axes) or (
            bool(changed) and not self._redraw_axes(changed))
        if full:
            relayout = self._draw_background()
        bg = self._background
        assert bg is not None  # _draw_background() has drawn it
        canvas.restore_region(bg["pixels"])
        # meshes under lines (their axes' grid and ticks are on the background below them)
        for artist in sorted(self.meshes.values(), key=lambda a: a.get_zorder()):
            if artist.get_visible():
                artist.axes.draw_artist(artist)  # type: ignore[union-attr]  # on its axes
        for line in sorted(self.lines.values(), key=lambda a: a.get_zorder()):
            if line.get_visible():
                _draw_line(line)
        drawn = time.perf_counter()
        width, height = canvas.get_width_height()
        image = _PILImage.frombuffer("RGBA", (width, height), canvas.buffer_rgba(),
                                     "raw", "RGBA", 0, 1).convert("RGB")
        buffer = io.BytesIO()
        # Level 1: a third faster to encode than the default 6, a few % larger (measured
        # 07's figure: 25 vs 29 ms, 69 vs 64 kB); the bytes go over localhost or a LAN.
        image.save(buffer, format="png", compress_level=1)
        png = buffer.getvalue()
        self.last_render = dict(draw_ms=1e3 * (drawn - start),
                                encode_ms=1e3 * (time.perf_counter() - drawn),
                                png_bytes=len(png), relayout=relayout, full=full,
                                axes_redrawn=len(self.axes) if full else len(changed),
                                start=wall, ready=None, sent=None)
        return png

    @property
    def shown(self) -> bool:
        """True inside IPython, where :meth:`redraw` draws the figure and sends it (a panel
        that answers a move with a quick figure before the exact one does so only then)."""
        return _in_ipython()

    def redraw(self) -> None:
        """Inside IPython draw the figure and send it to the Image; elsewhere do nothing.

        Outside a kernel nothing shows the figure, so the tests and scripts
        that update panels many times do not pay for drawing (call
        :meth:`render` for the PNG).
        """
        if _in_ipython():
            png = self.render()
            last = self.last_render
            assert last is not None  # render() has just set it
            last["ready"] = time.time()
            self.output.value = png   # sends the comm message (unless the picture is the same)
            last["sent"] = time.time()
            self.renders.append(last)


#: The y tick labels get room for this text more than they take at a layout (see
#: :meth:`LivePlot._reserve_y_tick_room`).
Y_TICK_SPARE = "−0"
#: Gap between a legend placed below its axes and the x axis's labels above it [px].
LEGEND_GAP_PX = 4.0


def _decorations(ax, renderer, legend=True):
    """The area an axes draws into [px]: itself and its visible texts and (``legend``) legend.

    The union of the boxes of what was just drawn (a cheaper stand-in for
    ``get_tightbbox``, which formats every tick again), for a partial redraw to
    tell whether two axes' areas meet.
    """
    boxes = [ax.get_window_extent(renderer)]
    for axis in (ax.xaxis, ax.yaxis):
        texts = drawn_tick_labels(axis) + [axis.label, axis.get_offset_text()]
        boxes += [t.get_window_extent(renderer) for t in texts
                  if t.get_visible() and t.get_text()]
    boxes += [t.get_window_extent(renderer) for t in (ax.title, ax._left_title, ax._right_title)
              if t.get_visible() and t.get_text()]
    shown = ax.get_legend()
    if legend and shown is not None and shown.get_visible():
        boxes.append(shown.get_window_extent(renderer))
    return Bbox.union(boxes)


#: A line is drawn through at most four of its points per pixel column (see :func:`m4_select`)
#: once it has more than this many points per column of its axes.
DECIMATE_ABOVE = 4


def m4_select(px: ArrayLike, y: ArrayLike) -> np.ndarray:
    """Indices of the points that draw a time series exactly at the pixel columns ``px``.

    M4 (Jugel et al., "M4: a visualization-oriented time series data aggregation",
    VLDB 2014): in each pixel column keep the first, lowest, highest and last point, in
    their order. A line through them lights the same pixels as the line through every
    point — the column's vertical extent and its joins to the neighbouring columns are
    kept — at a cost that no longer grows with the number of samples (a 10 kHz run of
    1.5 s is 15 000 points; Agg draws its ≤ 3 000 M4 points instead).

    Parameters
    ----------
    px : array_like
        The points' x in display pixels, non-decreasing.
    y : array_like
        Their values (finite).

    Returns
    -------
    numpy.ndarray
        Increasing indices of the points to draw.

    Examples
    --------
    >>> px = np.array([0.1, 0.5, 0.7, 0.9, 1.2, 1.4])
    >>> y = np.array([0.0, 5.0, -1.0, 2.0, 3.0, 3.0])
    >>> m4_select(px, y).tolist()     # column 0: first 0, max 1, min 2, last 3; column 1
    [0, 1, 2, 3, 4, 5]
    >>> m4_select(np.linspace(0, 1.99, 100), np.sin(np.arange(100))).size <= 8
    True
    """
    px, y = np.asarray(px, dtype=float), np.asarray(y, dtype=float)
    n = px.size
    if n <= 4:
        return np.arange(n)
    cols = np.floor(px).astype(np.int64)
    seg = np.concatenate([[0], np.cumsum(cols[1:] != cols[:-1])])
    starts = np.flatnonzero(np.concatenate([[True], seg[1:] != seg[:-1]]))
    ends = np.concatenate([starts[1:], [n]]) - 1
    order = np.lexsort((y, seg))          # by column, then by y within it
    lows = order[starts]                   # first of each column in that order: its minimum
    highs = order[ends]                    # last: its maximum
    return np.unique(np.concatenate([starts, ends, lows, highs]))


def _draw_line(line):
    """Draw ``line`` on its axes, through its M4 points when it is dense (data kept)."""
    x, y = line.get_xdata(orig=False), line.get_ydata(orig=False)
    ax = line.axes
    width = max(1.0, ax.get_window_extent().width)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    dense = (x.size > DECIMATE_ABOVE * width and line.get_marker() in ("None", None, "", " ")
             and line.get_transform() is ax.transData and line.get_drawstyle() == "default")
    if dense:
        with np.errstate(invalid="ignore"):
            px = ax.transData.transform(np.column_stack([x, np.zeros_like(x)]))[:, 0]
        dense = bool(np.all(np.isfinite(px)) and np.all(np.isfinite(y))
                     and np.all(np.diff(px) >= 0))
    if not dense:
        ax.draw_artist(line)
        return
    keep = m4_select(px, y)
    full = line.get_data(orig=True)
    line.set_data(x[keep], y[keep])
    try:
        ax.draw_artist(line)
    finally:
        line.set_data(*full)


def _next_range(old, new, data, log, fill, grow):
    """The range to show after autoscaling proposed ``new`` in place of ``old``.

    ``old`` if the data (``data``: their smallest and largest value) lie
    within it (to rounding) and ``new`` spans at least ``fill`` of it; else
    ``new``, widened by ``grow`` of its span on each side where the data
    went beyond ``old``, so that the next small growth fits. Spans are
    measured in decades on a log axis.
    """
    if log:
        if min(old) <= 0 or min(new) <= 0 or min(data) <= 0:
            return new
        old, new, data = np.log10(old), np.log10(new), np.log10(data)
    (a, b), (c, d), (lo, hi) = sorted(old), sorted(new), sorted(data)
    tol = 1e-9 * max(b - a, d - c)
    if a - tol <= lo and hi <= b + tol and (d - c) >= fill * (b - a):
        out = (a, b)
    else:
        pad = grow * (d - c)
        out = (c - pad if lo < a - tol else c, d + pad if hi > b + tol else d)
    return tuple(10.0 ** np.asarray(out)) if log else out


def snapshots_equal(a: Snapshot, b: Snapshot) -> bool:
    """True if two :meth:`LivePlot.snapshot` results hold the same data (NaN equals NaN)."""
    return a.keys() == b.keys() and all(
        np.array_equal(a[n][0], b[n][0]) and np.array_equal(a[n][1], b[n][1], equal_nan=True)
        for n in a)


def panel(controls: dict[str, widgets.ValueWidget], update: Callable[..., object], plot: LivePlot,
          status: widgets.HTML | None = None, title: str | None = None) -> widgets.VBox:
    """Wire ``controls`` (dict argument name → widget) to ``update`` and lay them out.

    Moving any control calls ``update(**{name: control.value})``; exceptions
    inside the callback are shown in the status line (the notebook cell that
    built the panel has already finished, so they would otherwise vanish).
    Each call is timed into :func:`callback_log`.

    Returns
    -------
    ipywidgets.VBox
        Title, controls, status line and the figure's Image. The status
        widget is ``box.status``, the controls ``box.controls``; ``update``
        gets ``update.plot`` and ``update.controls`` too, so that a test (or a
        notebook) holding only the update function can reach them.
    """
    status = widgets.HTML() if status is None else status
    names = {id(w): name for name, w in controls.items()}

    def callback(change=None):
        plot.last_render, plot.renders = None, []
        wall, start = time.time(), time.perf_counter()
        try:
            update(**{name: w.value for name, w in controls.items()})
        except Exception as exc:  # shown to the learner, not swallowed silently
            status.value = f"<b style='color:#b00'>error:</b> {type(exc).__name__}: {exc}"
        elapsed = 1e3 * (time.perf_counter() - start)
        owner = change.get("owner") if isinstance(change, dict) else None
        _record(panel=title, control=names.get(id(owner)), callback_ms=elapsed,
                value=None if owner is None else repr(owner.value), start=wall,
                renders=plot.renders or ([plot.last_render] if plot.last_render else []))

    for w in controls.values():
        w.observe(callback, names="value")
    children = ([widgets.HTML(f"<b>{title}</b>")] if title else []) + list(controls.values())
    box = widgets.VBox(children + [status, plot.output])
    box.status = status
    box.controls = controls
    update.plot, update.controls = plot, controls  # type: ignore[attr-defined]  # for tests
    return box


#: The last control changes handled by :func:`panel` callbacks (oldest first).
_LOG: collections.deque[dict] = collections.deque(maxlen=500)


def _record(panel, control, callback_ms, value, start, renders):
    """Log one callback; its first figure is the one that answers the change."""
    first = renders[0] if renders else {}
    draw, encode = first.get("draw_ms", 0.0), first.get("encode_ms", 0.0)
    began = first.get("start")
    compute = (1e3 * (began - start) if began is not None
               else max(callback_ms - draw - encode, 0.0))
    _LOG.append(dict(panel=panel, control=control, value=value, start=start,
                     callback_ms=callback_ms, compute_ms=max(compute, 0.0),
                     draw_ms=draw, encode_ms=encode, png_bytes=first.get("png_bytes", 0),
                     relayout=first.get("relayout", False), full=first.get("full", False),
                     axes_redrawn=first.get("axes_redrawn", 0),
                     render_start=began, figure_ready=first.get("ready"),
                     figure_sent=first.get("sent"), figures=len(renders),
                     last_figure_ready=renders[-1].get("ready") if renders else None))


def callback_log(clear: bool = False) -> list[dict[str, Any]]:
    """The recent control changes handled by panels, with what each one cost in the kernel.

    One dict per callback (the last 500, oldest first): ``panel`` (the
    panel's title), ``control`` (argument name of the control that moved),
    ``value`` (its new value, repr), ``start`` (wall-clock time, s since the
    epoch, to line up with a browser's clock), ``callback_ms`` (the whole
    update), ``draw_ms`` and ``encode_ms`` (drawing the figure and encoding
    the PNG, 0 outside a kernel), ``compute_ms`` (before the drawing:
    simulation, metrics), ``png_bytes``, ``relayout``, ``full`` and ``axes_redrawn`` (see
    :meth:`LivePlot.render`), ``render_start``, ``figure_ready`` and
    ``figure_sent`` (wall-clock times when drawing began, when the PNG was
    ready and when handing it to the widget, which sends it, returned; None
    if the callback drew nothing) — all of the callback's first figure, the
    one that answers the change; ``figures`` (how many it sent: a panel that
    refines its figure sends a coarse one first) and ``last_figure_ready``.

    Parameters
    ----------
    clear : bool
        Empty the log after reading it.

    Examples
    --------
    >>> plot = LivePlot()
    >>> _ = plot.add_line("y")
    >>> x = float_slider("x", 0.5, 0.0, 1.0)
    >>> box = panel({"x": x}, lambda x: plot.update(y=([0, 1], [0, x])), plot, title="demo")
    >>> _ = callback_log(clear=True)
    >>> x.value = 0.7
    >>> [(r["panel"], r["control"], r["value"]) for r in callback_log()]
    [('demo', 'x', '0.7')]
    """
    records = [dict(r) for r in _LOG]
    if clear:
        _LOG.clear()
    return records
