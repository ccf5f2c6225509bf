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
   axes whose ranges and texts did not change are pasted from the last
   draw and only their lines drawn (see :meth:`LivePlot.render`). Why:
   the real-browser measurement (``tests/browser/``) found that with the
   inline backend (``display(fig)`` in an ``Output``) every update drew
   the whole figure twice (layout pass and ``bbox_inches="tight"``),
   solving the layout each time, which was most of the 0.4–0.8 s a learner
   waited after releasing a slider; ticks, labels and legends (text) are
   most of a draw, the lines little. No ipympl needed, and the panels'
   figures do not depend on the kernel's matplotlib backend.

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

import ipywidgets as widgets
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.transforms import Bbox
from PIL import Image as _PILImage  # matplotlib's own dependency (its PNG writer)

__all__ = ["clamp", "float_slider", "int_slider", "log_slider", "choice", "control_extremes",
           "LivePlot", "snapshots_equal", "panel", "callback_log"]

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
        Inches.
    sharex : bool
        Share the x axis between rows.
    dpi : float
        Pixels per inch of the PNG (100: a 7.5 in wide figure is 750 px).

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

    def __init__(self, nrows=1, ncols=1, figsize=(7.5, 3.6), sharex=False, dpi=100):
        if not (nrows >= 1 and ncols >= 1):
            raise ValueError(f"LivePlot: grid {nrows}×{ncols} must have at least one axes")
        if not (dpi > 0 and math.isfinite(dpi)):
            raise ValueError(f"LivePlot: dpi = {dpi!r} must be a positive number")
        self.fig = Figure(figsize=figsize, dpi=dpi)
        FigureCanvasAgg(self.fig)  # attaches itself: fig.canvas.draw() renders
        axes = self.fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
        self.axes = list(axes.ravel())
        self.output = widgets.Image(format="png")
        self.lines = {}
        self.meshes = {}
        self._fixed_ylim = {}
        self._layout = ConstrainedLayoutEngine()
        self._label_sizes = None  # text lengths at the last layout; None: never laid out
        self._scaled = False      # update() has rescaled once (later ones keep ranges)
        self._background = None   # (furniture key, pixels without lines, legend pictures)
        self.last_render = None

    def add_line(self, name, ax=0, *args, **style):
        """Create an (empty) line called ``name`` on axes number ``ax``; returns the Line2D."""
        if name in self.lines:
            raise ValueError(f"LivePlot: a line named {name!r} exists already")
        (line,) = self.axes[ax].plot([], [], *args, **style)
        self.lines[name] = line
        return line

    def add_mesh(self, name, ax, x_edges, y_edges, *, cmap="viridis", norm=None, bad="0.75"):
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

    def mesh_data(self, name):
        """A copy of a mesh's values as a 2-D float array (NaN where masked; for tests)."""
        mesh = self.meshes[name]
        values = np.ma.filled(np.ma.asarray(mesh.get_array(), dtype=float), np.nan)
        rows, cols = mesh.get_coordinates().shape[:2]
        return np.array(values, dtype=float).reshape(rows - 1, cols - 1)

    def label(self, ax=0, xlabel=None, ylabel=None, title=None, legend=True):
        """Axis labels (with units), title (e.g. "cf. thesis fig. 6.12") and legend.

        The legend is opaque: :meth:`render` keeps its picture between redraws
        of the lines, which is exact only if nothing shows through it.
        """
        axes = self.axes[ax]
        if xlabel:
            axes.set_xlabel(xlabel)
        if ylabel:
            axes.set_ylabel(ylabel)
        if title:
            axes.set_title(title, fontsize="medium")
        if legend:
            axes.legend(loc="best", fontsize="small", framealpha=1.0)

    def fix_ylim(self, ax, low, high):
        """Keep the y range of axes ``ax`` fixed at [low, high].

        For example, to show a blow-up leave it.
        """
        self._fixed_ylim[ax] = (low, high)
        self.axes[ax].set_ylim(low, high)

    def update(self, **data):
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
                for axis, old, data, get, put in (
                        (ax.xaxis, before[0], lim.intervalx, ax.get_xlim, ax.set_xlim),
                        (ax.yaxis, before[1], lim.intervaly, ax.get_ylim, ax.set_ylim)):
                    if not axis.get_inverted() and np.all(np.isfinite(data)):
                        put(_next_range(old, get(), data, axis.get_scale() == "log",
                                        self.KEEP_FILL, self.GROW),
                            auto=None)  # auto=None: stays autoscaled
            if i in self._fixed_ylim:
                ax.set_ylim(*self._fixed_ylim[i])
        self._scaled = True
        self.redraw()

    def line_data(self, name):
        """Copies of (x, y) of a line (for tests)."""
        line = self.lines[name]
        return np.array(line.get_xdata(), dtype=float), np.array(line.get_ydata(), dtype=float)

    def snapshot(self):
        """{name: (x, y)} copies of every line (and ``(shape, values)`` of every mesh), to tell
        whether an update changed the figure."""
        shot = {name: self.line_data(name) for name in self.lines}
        for name in self.meshes:
            values = self.mesh_data(name)
            shot[name] = (np.array(values.shape, dtype=float), values.ravel())
        return shot

    def _text_sizes(self, ax):
        """Lengths of the texts the layout makes room for in ``ax`` (after a draw)."""
        sizes = []
        for axis in (ax.xaxis, ax.yaxis):
            labels = [t.get_text() for t in axis.get_ticklabels() if t.get_visible()]
            sizes += [max(map(len, labels), default=0), len(axis.get_offset_text().get_text()),
                      len(axis.label.get_text())]
        return sizes + [len(ax.get_title())]

    def _outgrown(self, indices):
        """True if a text of one of these axes got longer than at the last layout."""
        return any(new > old for i in indices
                   for new, old in zip(self._text_sizes(self.axes[i]), self._label_sizes[i]))

    def _furniture(self):
        """What of each axes but its lines can change: limits, scales, texts, artists, and
        where its legend goes (``loc="best"`` follows the data)."""
        renderer = self.fig.canvas.get_renderer()
        keys = []
        for ax in self.axes:
            legend = ax.get_legend()
            place = None
            if legend is not None and legend.get_visible():
                place = (tuple(t.get_text() for t in legend.get_texts()),
                         tuple(np.round(legend.get_window_extent(renderer).bounds, 1)))
            keys.append((ax.get_xlim(), ax.get_ylim(), ax.get_xscale(), ax.get_yscale(),
                         ax.get_title(), ax.get_xlabel(), ax.get_ylabel(),
                         len(ax.get_children()), ax.get_visible(), place))
        return (tuple(self.fig.get_size_inches()), self.fig.dpi), keys

    @contextlib.contextmanager
    def _hidden(self, axes=()):
        """Lines and legends hidden (and ``axes``) inside the block, restored afterwards."""
        artists = (list(self.meshes.values()) + list(self.lines.values())
                   + [ax.get_legend() for ax in self.axes if ax.get_legend() is not None]
                   + list(axes))
        shown = [a.get_visible() for a in artists]
        for a in artists:
            a.set_visible(False)
        try:
            yield
        finally:
            for a, visible in zip(artists, shown):
                a.set_visible(visible)

    def _legend_pictures(self, indices):
        """Draw the legends of these axes on the canvas and cut out their pictures."""
        canvas, pictures = self.fig.canvas, {}
        renderer = canvas.get_renderer()
        for i in indices:
            legend = self.axes[i].get_legend()
            if legend is None:
                continue
            legend.set_visible(True)
            legend.axes.draw_artist(legend)
            pictures[i] = canvas.copy_from_bbox(legend.get_window_extent(renderer).padded(2))
        return pictures

    def _draw_background(self):
        """Draw every axes without lines and legends; keep the pixels, boxes and legends.

        Returns whether the layout was solved again (see :meth:`render`).
        """
        canvas = self.fig.canvas
        every = range(len(self.axes))
        with self._hidden():
            relayout = self._label_sizes is None
            if relayout:
                self._layout.execute(self.fig)
            canvas.draw()
            if not relayout and self._outgrown(every):
                relayout = True
                self._layout.execute(self.fig)
                canvas.draw()
            if relayout:
                self._label_sizes = [self._text_sizes(ax) for ax in self.axes]
            renderer = canvas.get_renderer()
            boxes = [ax.get_tightbbox(renderer) for ax in self.axes]
            pixels = canvas.copy_from_bbox(self.fig.bbox)
            legends = self._legend_pictures(every)
        figure, keys = self._furniture()
        self._background = dict(figure=figure, axes=keys, pixels=pixels, boxes=boxes,
                                legends=legends)
        return relayout

    def _redraw_axes(self, changed):
        """Draw only the ``changed`` axes into the kept background; False if it cannot.

        It cannot when a text of theirs outgrew the layout, or when their old or
        new area (ticks, labels and title included) reaches into another axes'
        area: then the whole background is drawn again.
        """
        canvas, bg = self.fig.canvas, self._background
        others = [ax for i, ax in enumerate(self.axes) if i not in changed]
        with self._hidden(others):
            canvas.draw()
            if self._outgrown(changed):
                return False
            renderer = canvas.get_renderer()
            boxes = {i: self.axes[i].get_tightbbox(renderer) for i in changed}
            areas = {i: Bbox.union([boxes[i], bg["boxes"][i]]).padded(2) for i in changed}
            for area in areas.values():
                if any(area.overlaps(bg["boxes"][j]) for j in range(len(self.axes))
                       if j not in changed):
                    return False
            fresh = [canvas.copy_from_bbox(area) for area in areas.values()]
            legends = self._legend_pictures(changed)
        canvas.restore_region(bg["pixels"])
        for picture in fresh:
            canvas.restore_region(picture)
        bg["pixels"] = canvas.copy_from_bbox(self.fig.bbox)
        bg["legends"].update(legends)
        for i in changed:
            bg["boxes"][i] = boxes[i]
            if i not in legends:
                bg["legends"].pop(i, None)
        bg["figure"], bg["axes"] = self._furniture()
        return True

    def render(self):
        """Draw the figure and return it as PNG bytes.

        Three savings over drawing the whole figure each time. The
        constrained layout is solved on the first call and again only when
        some tick label, offset text, axis label or title got longer than at
        the last layout (it would no longer fit). While no axis range, scale
        or text changed (see :meth:`update`), the axes, ticks, labels and
        legends are pasted from the last draw and only the lines are drawn
        on them. And when some axes changed, only those are drawn again
        (unless their area reaches into another's). The cost is left in
        :attr:`last_render` (``full``: the whole background was drawn;
        ``axes_redrawn``: how many axes were).

        Returns
        -------
        bytes
            The PNG (RGB, ``dpi`` of the constructor).
        """
        canvas = self.fig.canvas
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
        canvas.restore_region(bg["pixels"])
        # meshes under lines (their axes' grid and ticks are on the background below them)
        for artist in sorted(self.meshes.values(), key=lambda a: a.get_zorder()) + \
                sorted(self.lines.values(), key=lambda a: a.get_zorder()):
            if artist.get_visible():
                artist.axes.draw_artist(artist)
        for picture in bg["legends"].values():
            canvas.restore_region(picture)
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

    def redraw(self):
        """Inside IPython draw the figure and send it to the Image; elsewhere do nothing.

        Outside a kernel nothing shows the figure, so the tests and scripts
        that update panels many times do not pay for drawing (call
        :meth:`render` for the PNG).
        """
        if _in_ipython():
            png = self.render()
            self.last_render["ready"] = time.time()
            self.output.value = png   # sends the comm message (unless the picture is the same)
            self.last_render["sent"] = time.time()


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
        plot.last_render = None
        wall, start = time.time(), time.perf_counter()
        try:
            update(**{name: w.value for name, w in controls.items()})
        except Exception as exc:  # shown to the learner, not swallowed silently
            status.value = f"<b style='color:#b00'>error:</b> {type(exc).__name__}: {exc}"
        elapsed = 1e3 * (time.perf_counter() - start)
        owner = change.get("owner") if isinstance(change, dict) else None
        _record(panel=title, control=names.get(id(owner)), callback_ms=elapsed,
                value=None if owner is None else repr(owner.value), start=wall,
                render=plot.last_render)

    for w in controls.values():
        w.observe(callback, names="value")
    children = ([widgets.HTML(f"<b>{title}</b>")] if title else []) + list(controls.values())
    box = widgets.VBox(children + [status, plot.output])
    box.status = status
    box.controls = controls
    update.plot, update.controls = plot, controls
    return box


#: The last control changes handled by :func:`panel` callbacks (oldest first).
_LOG = collections.deque(maxlen=500)


def _record(panel, control, callback_ms, value, start, render):
    render = render or {}
    draw, encode = render.get("draw_ms", 0.0), render.get("encode_ms", 0.0)
    _LOG.append(dict(panel=panel, control=control, value=value, start=start,
                     callback_ms=callback_ms, compute_ms=max(callback_ms - draw - encode, 0.0),
                     draw_ms=draw, encode_ms=encode, png_bytes=render.get("png_bytes", 0),
                     relayout=render.get("relayout", False), full=render.get("full", False),
                     axes_redrawn=render.get("axes_redrawn", 0),
                     render_start=render.get("start"), figure_ready=render.get("ready"),
                     figure_sent=render.get("sent")))


def callback_log(clear=False):
    """The recent control changes handled by panels, with what each one cost in the kernel.

    One dict per callback (the last 500, oldest first): ``panel`` (the
    panel's title), ``control`` (argument name of the control that moved),
    ``value`` (its new value, repr), ``start`` (wall-clock time, s since the
    epoch, to line up with a browser's clock), ``callback_ms`` (the whole
    update), ``draw_ms`` and ``encode_ms`` (drawing the figure and encoding
    the PNG, 0 outside a kernel), ``compute_ms`` (the rest: simulation,
    metrics, status line), ``png_bytes``, ``relayout``, ``full`` and ``axes_redrawn`` (see
    :meth:`LivePlot.render`), ``render_start``, ``figure_ready`` and
    ``figure_sent`` (wall-clock times when drawing began, when the PNG was
    ready and when handing it to the widget, which sends it, returned; None
    if the callback drew nothing).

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
