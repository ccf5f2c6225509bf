"""What a student can read in a figure: a check of every figure the notebooks and panels make.

:func:`check_figure` draws a matplotlib figure and returns what a reader would stumble on,
one :class:`FigureProblem` each:

- **overlapping text**: two texts of the figure (tick labels, offset texts such as
  "×10⁴", axis labels, titles, annotations, colour-bar labels) drawn over each other — the
  C-O-A-L map's "3×10⁴×10²" was two tick labels on one spot;
- **axis without a unit**: an axis with numbered ticks whose label names no unit in
  square brackets (``"velocity v [m/s]"``; ``"[-]"`` for a dimensionless number, as the
  library writes ``"Re G(iω) [-]"``); an axis whose tick labels are words (controllers,
  tasks) needs none;
- **legend over data**: a legend box over points of the data — the vertices of the
  plotted lines, markers, error bars, the cells of a map or image, annotations inside
  the axes;
- **text too small**: a text below :data:`MIN_FONT_PT` points (``"x-small"`` is 6.9 pt at
  matplotlib's default size 10);
- **text cut off**: a text reaching beyond the figure's edge (not for figures saved with
  ``bbox_inches="tight"``, such as the notebooks' inline figures, which grow to fit);
- **too wide for the page**: a figure wider than :data:`PAGE_WIDTH_PX` pixels, which the
  book's column would shrink (its text with it).

The notebooks' figures are checked where they are shown: :func:`load_ipython_extension`
(``%load_ext frictionlib.figures`` in a kernel) checks each figure as IPython turns it into
a PNG and keeps what it found (:func:`recorded`). ``tests/test_figures.py`` runs every
notebook so, and every panel of :data:`frictionlib.panels.ALL`. Only matplotlib: any layer
may import it; no notebook needs it.

Examples
--------
>>> from matplotlib.figure import Figure
>>> fig = Figure(figsize=(4, 3), layout="constrained")
>>> ax = fig.subplots()
>>> _ = ax.plot([0, 1, 2], [0, 1, 4], label="x²")
>>> _ = ax.set_xlabel("time t [s]"), ax.set_ylabel("position")
>>> [p.kind for p in check_figure(fig)]
['axis without a unit']
>>> _ = ax.set_ylabel("position x [m]")
>>> check_figure(fig)
[]
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["MIN_FONT_PT", "PAGE_WIDTH_PX", "FigureProblem", "check_figure", "has_unit",
           "numbered", "drawn_tick_labels", "legend_below", "plain_log_ticks",
           "load_ipython_extension", "unload_ipython_extension", "recorded", "recorded_json"]

#: Smallest font a reader should be asked to read [pt]: at 100 dpi, 8 pt is 11 px, the size
#: of matplotlib's "small" (8.3 pt); "x-small" (6.9 pt, 10 px) is too small on a laptop screen.
MIN_FONT_PT = 8.0
#: The widest figure a page shows at its own size [px]: the book's column at a 1 280 px window
#: (624 px; 714 px at 1 400 px), measured in Chromium; JupyterLab's output area at 1 400 px is
#: 968 px. A notebook figure 6.0 in wide is 612 px saved with ``bbox_inches="tight"``
#: (its 0.1 in pads included); a panel's 6.2 in figure is 620 px.
PAGE_WIDTH_PX = 624
#: Two texts overlap when their boxes share more than this many pixels in both directions
#: (a pixel of anti-aliasing where two boxes touch is not an overlap).
OVERLAP_PX = 1.0
#: A data point counts as under a legend when it lies this far inside the legend's box [px]
#: (a point on the frame's edge is still readable).
INSIDE_PX = 1.0

_UNIT = re.compile(r"\[[^\[\]]+\]")
# what a numbered tick label may hold: digits, signs, decimal marks, exponents, ×, %, and
# mathtext braces (matplotlib writes 10³ as $\mathdefault{10^{3}}$)
_NUMBER_CHARS = re.compile(r"[\d.,+\-−×·%eE^{}$\s⁰¹²³⁴⁵⁶⁷⁸⁹⁻]*")


@dataclass(frozen=True)
class FigureProblem:
    """One thing a reader would stumble on in a figure.

    Parameters
    ----------
    kind : str
        ``"overlapping text"``, ``"axis without a unit"``, ``"legend over data"``,
        ``"text too small"`` or ``"text cut off"``.
    where : str
        Which axes and element, e.g. ``'axes 2 ("observer"), y axis'``.
    detail : str
        What was found, in a sentence.
    """

    kind: str
    where: str
    detail: str

    def __str__(self) -> str:
        return f"{self.where}: {self.kind} — {self.detail}"


def has_unit(label: str) -> bool:
    """Whether an axis label names its unit in square brackets (``"[-]"``: dimensionless).

    Examples
    --------
    >>> has_unit("velocity v [m/s]"), has_unit("Re G(iω) [-]"), has_unit("k1")
    (True, True, False)
    """
    return bool(_UNIT.search(label or ""))


def numbered(tick_text: str) -> bool:
    """Whether a tick label is a number (``"0.5"``, ``"−2"``, ``"$\\mathdefault{10^{3}}$"``,
    ``"3×10²"``, ``"20 %"``), not a word such as a controller's name.

    Examples
    --------
    >>> numbered("−0.25"), numbered("$\\\\mathdefault{10^{-3}}$"), numbered("PID")
    (True, True, False)
    """
    text = re.sub(r"\\[A-Za-z]+", "", tick_text or "")
    return any(c.isdigit() for c in text) and bool(_NUMBER_CHARS.fullmatch(text))


def _describe_axes(fig, ax) -> str:
    index = fig.axes.index(ax) + 1
    title = ax.get_title() or ax.get_title("left") or ax.get_ylabel() or ax.get_xlabel()
    if getattr(ax, "_colorbar", None) is not None:
        return f"colour bar (axes {index})"
    first = title.strip().splitlines()[0][:40] if title.strip() else ""
    return f'axes {index} ("{first}")' if first else f"axes {index}"


def _visible(artist) -> bool:
    return bool(artist.get_visible()) and (getattr(artist, "get_text", None) is None
                                           or bool(artist.get_text().strip()))


def drawn_tick_labels(axis: Any) -> list[Any]:
    """The tick labels a matplotlib axis draws (major and minor, both sides): those in view.

    An axis keeps spare tick objects (with stale labels) from earlier draws, and its
    locator puts ticks just beyond the view whose labels exist but are not drawn; both
    are left out.
    """
    axis.get_majorticklabels()   # positions and formats the ticks for the current view
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-9 * (hi - lo)
    ticks = (axis.get_major_ticks(len(axis.get_majorticklocs()))
             + axis.get_minor_ticks(len(axis.get_minorticklocs())))
    out, seen = [], set()
    for tick in ticks:
        if not lo - slack <= tick.get_loc() <= hi + slack:
            continue
        for label in (tick.label1, tick.label2):
            key = (label.get_text(), tick.get_loc(), label is tick.label2)
            if _visible(label) and key not in seen:
                seen.add(key)
                out.append(label)
    return out


def _axes_texts(fig, ax):
    """(text artist, description) of everything written on or around one axes."""
    name = _describe_axes(fig, ax)
    items = []
    for axis in (ax.xaxis, ax.yaxis):
        if not axis.get_visible():
            continue
        letter = axis.axis_name
        items += [(t, f"{name}, {letter} tick label") for t in drawn_tick_labels(axis)]
        items += [(t, f"{name}, {letter} axis label") for t in (axis.label,) if _visible(t)]
        offset = axis.get_offset_text()
        if _visible(offset):
            items.append((offset, f"{name}, {letter} offset text"))
    for title in (ax.title, ax._left_title, ax._right_title):
        if _visible(title):
            items.append((title, f"{name}, title"))
    items += [(t, f"{name}, text") for t in ax.texts if _visible(t)]
    legend = ax.get_legend()
    if legend is not None and legend.get_visible():
        items += [(t, f"{name}, legend") for t in legend.get_texts() if _visible(t)]
    return items


def _figure_texts(fig):
    items = []
    for ax in fig.axes:
        if ax.get_visible() and ax.axison:
            items += _axes_texts(fig, ax)
    named = {id(getattr(fig, attr, None)): what
             for attr, what in (("_suptitle", "figure title"), ("_supxlabel", "figure x label"),
                                ("_supylabel", "figure y label"))}
    for t in fig.texts:   # the figure's title and labels are among them
        if _visible(t):
            items.append((t, named.get(id(t), "figure text")))
    for attr in ("_suptitle", "_supxlabel", "_supylabel"):
        t = getattr(fig, attr, None)
        if t is not None and _visible(t) and all(t is not s for s, _ in items):
            items.append((t, named[id(t)]))
    for legend in fig.legends:
        if legend.get_visible():
            items += [(t, "figure legend") for t in legend.get_texts() if _visible(t)]
    return items


def _short(text: str) -> str:
    flat = " ".join(text.split())
    return flat if len(flat) <= 30 else flat[:29] + "…"


def _overlaps(items, boxes):
    """Pairs of texts whose boxes overlap (legend entries among themselves excepted)."""
    if len(items) < 2:
        return []
    b = np.array([[bb.x0, bb.y0, bb.x1, bb.y1] for bb in boxes])
    w = np.minimum(b[:, None, 2], b[None, :, 2]) - np.maximum(b[:, None, 0], b[None, :, 0])
    h = np.minimum(b[:, None, 3], b[None, :, 3]) - np.maximum(b[:, None, 1], b[None, :, 1])
    hits = np.argwhere(np.triu((w > OVERLAP_PX) & (h > OVERLAP_PX), 1))
    problems = []
    for i, j in hits:
        (ti, wi), (tj, wj) = items[i], items[j]
        if wi == wj and wi.endswith("legend"):
            continue   # a legend lays out its own entries
        problems.append(FigureProblem(
            "overlapping text", wi,
            f"'{_short(ti.get_text())}' ({wi}) overlaps '{_short(tj.get_text())}' ({wj})"))
    return problems


def _unit_problems(fig):
    problems = []
    for ax in fig.axes:
        if not (ax.get_visible() and ax.axison) or ax.name != "rectilinear":
            continue
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.get_visible():
                continue
            ticks = [t.get_text() for t in drawn_tick_labels(axis)]
            if not any(numbered(t) for t in ticks):
                continue   # no numbers (categories, or no tick labels): nothing to measure
            label = axis.label.get_text() if axis.label.get_visible() else ""
            if not has_unit(label):
                said = f"its label is '{_short(label)}'" if label.strip() else "it has no label"
                problems.append(FigureProblem(
                    "axis without a unit", f"{_describe_axes(fig, ax)}, {axis.axis_name} axis",
                    f"the ticks are numbers but {said}: name the unit in [ ] ('[-]' if "
                    "dimensionless)"))
    return problems


def _data_points(ax):
    """Display coordinates [px] of the data drawn in ``ax``: line vertices, markers,
    error-bar ends, annotation centres (inside the axes only)."""
    chunks = []
    for line in ax.get_lines():
        if line.get_visible() and line.get_transform() is ax.transData:
            xy = np.asarray(line.get_xydata(), dtype=float)
            if xy.size:
                chunks.append(ax.transData.transform(xy))
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        offsets = np.asarray(coll.get_offsets(), dtype=float)
        if offsets.size and coll.get_offset_transform() is ax.transData:
            chunks.append(ax.transData.transform(offsets.reshape(-1, 2)))
        segments = getattr(coll, "get_segments", None)
        if segments is not None and coll.get_transform() is ax.transData:
            for seg in segments():
                if len(seg):
                    chunks.append(ax.transData.transform(np.asarray(seg, dtype=float)))
    for t in ax.texts:
        if _visible(t):
            bb = t.get_window_extent()
            chunks.append(np.array([[0.5 * (bb.x0 + bb.x1), 0.5 * (bb.y0 + bb.y1)]]))
    if not chunks:
        return np.empty((0, 2))
    pts = np.concatenate(chunks)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    box = ax.get_window_extent()
    inside = ((pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1)
              & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1))
    return pts[inside]


def _map_areas(ax):
    """Window boxes of the colour maps and images drawn in ``ax``."""
    from matplotlib.collections import QuadMesh
    from matplotlib.transforms import Bbox

    areas = [im.get_window_extent() for im in ax.images if im.get_visible()]
    areas += [c.get_window_extent() for c in ax.collections
              if isinstance(c, QuadMesh) and c.get_visible()]
    box = ax.get_window_extent()
    return [a for a in (Bbox.intersection(a, box) for a in areas) if a is not None]


def _legend_problems(fig):
    legends = [(ax.get_legend(), [ax], _describe_axes(fig, ax)) for ax in fig.axes
               if ax.get_legend() is not None and ax.get_legend().get_visible()]
    legends += [(leg, list(fig.axes), "figure") for leg in fig.legends if leg.get_visible()]
    problems = []
    for legend, axes, name in legends:
        lb = legend.get_window_extent().padded(-INSIDE_PX)
        covered, maps = 0, 0
        for ax in axes:
            if not ax.get_visible():
                continue
            pts = _data_points(ax)
            covered += int(((pts[:, 0] > lb.x0) & (pts[:, 0] < lb.x1)
                            & (pts[:, 1] > lb.y0) & (pts[:, 1] < lb.y1)).sum())
            maps += sum(1 for a in _map_areas(ax)
                        if min(a.x1, lb.x1) - max(a.x0, lb.x0) > OVERLAP_PX
                        and min(a.y1, lb.y1) - max(a.y0, lb.y0) > OVERLAP_PX)
        if covered or maps:
            what = ", ".join(x for x in (f"{covered} data point(s)" if covered else "",
                                         "the map's cells" if maps else "") if x)
            problems.append(FigureProblem(
                "legend over data", f"{name}, legend",
                f"the legend covers {what}: place it beside or below the axes"))
    return problems


def _size_problems(items, min_pt):
    problems, seen = [], set()
    for t, where in items:
        size = float(t.get_fontsize())
        if size < min_pt - 1e-9 and (where, round(size, 1)) not in seen:
            seen.add((where, round(size, 1)))
            problems.append(FigureProblem(
                "text too small", where,
                f"'{_short(t.get_text())}' is {size:.1f} pt (at least {min_pt:g} pt)"))
    return problems


def _cut_problems(fig, items, boxes):
    fb = fig.bbox
    problems = []
    for (t, where), bb in zip(items, boxes):
        if (bb.x0 < fb.x0 - OVERLAP_PX or bb.x1 > fb.x1 + OVERLAP_PX
                or bb.y0 < fb.y0 - OVERLAP_PX or bb.y1 > fb.y1 + OVERLAP_PX):
            problems.append(FigureProblem("text cut off", where,
                                          f"'{_short(t.get_text())}' reaches beyond the "
                                          "figure's edge"))
    return problems


def _drop_pt(ax) -> float:
    """How far the x axis's tick labels and label reach below the axes [pt] (from fonts)."""
    import matplotlib as mpl

    axis = ax.xaxis
    tick = axis.get_major_ticks()[0] if axis.get_major_ticks() else None
    drop = 0.0
    if tick is not None and tick.label1.get_visible():
        size = tick.tick1line.get_markersize() if tick.get_tickdir() != "in" else 0.0
        drop += size + tick.get_pad() + 1.3 * tick.label1.get_fontsize()
    label = axis.label
    if label.get_visible() and label.get_text().strip():
        lines = label.get_text().count("\n") + 1
        drop += axis.labelpad + 1.3 * lines * label.get_fontsize()
    return drop + 0.5 * mpl.rcParams["font.size"]


def legend_below(ax: Any, ncols: int | None = None, **kwargs: Any) -> Any:
    """A legend under the axes' x labels, off the data; returns it.

    Placed by a fixed distance in points below the axes (what its x tick labels and label
    take, from their fonts), so it sits under them whatever the axes' height; with
    ``layout="constrained"`` the figure makes room for it.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    ncols : int, optional
        Columns (default: all entries on one line up to 3, then 2 per line).
    **kwargs
        Further arguments of ``Axes.legend`` (e.g. ``fontsize``; default "small").

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(6, 3), layout="constrained")
    >>> ax = fig.subplots()
    >>> _ = ax.plot([0, 1], [0, 1], label="a"), ax.plot([0, 1], [1, 0], label="b")
    >>> _ = ax.set_xlabel("t [s]"), ax.set_ylabel("x [m]")
    >>> _ = legend_below(ax)
    >>> check_figure(fig)
    []
    """
    from matplotlib.transforms import ScaledTranslation

    handles, labels = ax.get_legend_handles_labels()
    n = len(handles)
    ncols = (n if n <= 3 else 2) if ncols is None else ncols
    anchor = ax.transAxes + ScaledTranslation(0.0, -_drop_pt(ax) / 72.0,
                                              ax.figure.dpi_scale_trans)
    options = dict(loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=anchor,
                   ncols=max(1, ncols), fontsize="small", frameon=False, borderaxespad=0.0)
    options.update(kwargs)
    return ax.legend(handles, labels, **options)


def plain_log_ticks(axis: Any) -> None:
    """Number a log axis 1, 2, 5 per decade in plain numbers, without minor labels.

    Matplotlib labels a log axis spanning less than a decade or two with mathtext minor
    labels ("3×10²", "4×10²") that overlap on a narrow axes; these read as the reader
    writes them ("200", "500", "1000", "0.002").

    Parameters
    ----------
    axis : matplotlib.axis.Axis
        ``ax.xaxis`` or ``ax.yaxis`` of a log-scaled axes.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> ax = Figure(figsize=(3, 2)).subplots()
    >>> _ = ax.set(xscale="log", xlim=(250, 4000))
    >>> plain_log_ticks(ax.xaxis)
    >>> [t.get_text() for t in drawn_tick_labels(ax.xaxis)]
    ['500', '1000', '2000']
    """
    import matplotlib.ticker as mticker

    from .text import fmt_number

    axis.set_major_locator(mticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(mticker.FuncFormatter(
        lambda v, _: fmt_number(v, ".4g" if 1e-3 <= abs(v) < 1e5 else ".3g")))
    axis.set_minor_formatter(mticker.NullFormatter())


def _width_problems(fig, renderer, tight, max_px):
    if tight:
        pad = 0.1   # savefig's pad_inches around the tight box [in]
        width = (fig.get_tightbbox(renderer).width + 2 * pad) * fig.dpi
    else:
        width = fig.bbox.width
    if width <= max_px + 0.5:
        return []
    return [FigureProblem("too wide for the page", "figure",
                          f"{width:.0f} px wide, the page shows {max_px} px (make it "
                          f"{max_px / fig.dpi:.1f} in wide at {fig.dpi:g} dpi or less)")]


def check_figure(fig: Figure, *, min_font_pt: float = MIN_FONT_PT,
                 tight: bool = False, draw: bool = True,
                 max_width_px: float | None = PAGE_WIDTH_PX) -> list[FigureProblem]:
    """Everything a reader would stumble on in ``fig`` (see the module docstring).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    min_font_pt : float
        Smallest acceptable font size [pt].
    tight : bool
        The figure is saved with ``bbox_inches="tight"`` (the image grows to fit its
        texts): do not report texts beyond its edge.
    draw : bool
        Draw the figure first (its layout engine runs, tick labels are formatted); False
        when it was just drawn as shown (a panel's :class:`frictionlib.widgets.LivePlot`,
        whose layout is solved only when a text outgrows it).
    max_width_px : float or None
        Widest acceptable figure [px] (with ``tight``, as saved: the tight box and its
        pads); None: any width.

    Returns
    -------
    list of FigureProblem
        Empty when the figure is readable.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(3, 2), layout="constrained")
    >>> ax = fig.subplots()
    >>> _ = ax.plot(range(10), range(10), label="data")
    >>> _ = ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]")
    >>> _ = ax.legend(loc="center", fontsize="x-small")
    >>> sorted({p.kind for p in check_figure(fig)})
    ['legend over data', 'text too small']
    """
    if not isinstance(fig, Figure):
        raise ValueError(f"check_figure: {fig!r} is not a matplotlib Figure")
    if not (min_font_pt > 0):
        raise ValueError(f"check_figure: min_font_pt = {min_font_pt!r} must be > 0 points")
    canvas = fig.canvas
    if not hasattr(canvas, "get_renderer"):
        canvas = FigureCanvasAgg(fig)
    if draw:
        canvas.draw()
    renderer = canvas.get_renderer()
    items = _figure_texts(fig)
    boxes = [t.get_window_extent(renderer) for t, _ in items]
    problems = _overlaps(items, boxes) + _unit_problems(fig) + _legend_problems(fig)
    problems += _size_problems(items, min_font_pt)
    if not tight:
        problems += _cut_problems(fig, items, boxes)
    if max_width_px is not None:
        problems += _width_problems(fig, renderer, tight, max_width_px)
    return problems


# -- the notebooks' figures, checked where IPython shows them ----------------------------

_RECORDED: list[dict[str, Any]] = []
# the source of the cell running (its execution count is not reliable here: ipykernel
# counts up before IPython's hooks run)
_CELL: dict[str, str] = {}


def _figure_name(fig) -> str:
    for t in [getattr(fig, "_suptitle", None)] + [ax.title for ax in fig.axes]:
        if t is not None and t.get_text().strip():
            return _short(t.get_text())
    return "untitled figure"


def _wrap(original, shell):
    def checked(fig, *args, **kwargs):
        try:
            problems = check_figure(fig, tight=True)
        except Exception as exc:  # a check that breaks must not hide the figure
            problems = [FigureProblem("check failed", "figure", f"{type(exc).__name__}: {exc}")]
        _RECORDED.append(dict(cell=_CELL.get("source", ""), figure=_figure_name(fig),
                              problems=[asdict(p) for p in problems]))
        return original(fig, *args, **kwargs)

    checked.__wrapped_by_figure_check__ = True
    return checked


def _install(shell) -> None:
    """Wrap the PNG formatter of matplotlib figures (again if the backend replaced it)."""
    formatter = shell.display_formatter.formatters["image/png"]
    try:
        current = formatter.lookup_by_type(Figure)
    except KeyError:
        return
    if not getattr(current, "__wrapped_by_figure_check__", False):
        formatter.for_type(Figure, _wrap(current, shell))


def load_ipython_extension(ipython: Any) -> None:
    """``%load_ext frictionlib.figures``: check each figure as it is shown (inline backend).

    The inline backend is started at once (a figure made and closed) so that its PNG
    formatter exists; the check wraps it, and re-wraps it before each cell if a
    ``%matplotlib`` or ``%config InlineBackend`` replaced it.
    """
    import matplotlib.pyplot as plt

    plt.close(plt.figure())
    _install(ipython)

    def before(info=None, *_):
        _CELL["source"] = getattr(info, "raw_cell", "") or ""
        _install(ipython)

    ipython.events.register("pre_run_cell", before)


def unload_ipython_extension(ipython: Any) -> None:
    """Forget what was recorded (the formatter keeps its wrapper until the kernel ends)."""
    _RECORDED.clear()
    _CELL.clear()


def recorded() -> list[dict[str, Any]]:
    """What the extension found: one dict per figure shown (``cell``: the source of the cell
    that showed it, ``figure``: its title, ``problems``: dicts of :class:`FigureProblem`'s
    fields)."""
    return [dict(r) for r in _RECORDED]


def recorded_json() -> str:
    """:func:`recorded` as JSON (what a test reads back from a kernel)."""
    return json.dumps(recorded(), ensure_ascii=False)
