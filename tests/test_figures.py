"""The figure check (``frictionlib.figures``) and every figure the notebooks and panels make.

Each check is shown to fail on a figure made to have the fault and to pass on the same figure
mended. Then every panel of :data:`frictionlib.panels.ALL` is drawn at its defaults and at
both ends of each control, and every notebook is run with the check loaded in its kernel
(``%load_ext frictionlib.figures``: each inline figure is checked as it is shown): neither may
have overlapping text, an axis without a unit, a legend over data, text below 8 pt or (for
the panels, whose figure is not cropped to fit) text cut off at the edge.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from frictionlib import figures
from frictionlib.figures import FigureProblem, check_figure, has_unit, numbered
from frictionlib.panels import ALL
from frictionlib.widgets import control_extremes

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def _figure(**subplots):
    fig = Figure(figsize=(5.0, 3.0), dpi=100, layout="constrained")
    return fig, fig.subplots(**subplots)


def _kinds(fig, **kw):
    return sorted({p.kind for p in check_figure(fig, **kw)})


def test_units_are_named_in_brackets_and_numbers_are_told_from_words():
    assert has_unit("time t [s]") and has_unit("G [-]") and has_unit("|e| [% of the step]")
    assert not has_unit("k1") and not has_unit("") and not has_unit("position (m)")
    for tick in ("0.5", "−2", "1e-3", "$\\mathdefault{10^{3}}$", "$\\mathdefault{3\\times10^{2}}$",
                 "20%"):
        assert numbered(tick), tick
    for tick in ("PID", "ADRC", "step 1 cm", ""):
        assert not numbered(tick), tick


def test_an_axis_with_numbers_needs_a_unit_and_one_with_words_does_not():
    fig, ax = _figure()
    ax.plot([0, 1, 2], [3, 1, 2])
    ax.set_xlabel("k1")
    problems = check_figure(fig)
    assert [(p.kind, p.where.split(", ")[-1]) for p in problems] == [
        ("axis without a unit", "x axis"), ("axis without a unit", "y axis")]
    assert "k1" in problems[0].detail and "no label" in problems[1].detail
    ax.set_xlabel("k1 [N/m]")
    ax.set_ylabel("error [mm]")
    assert check_figure(fig) == []
    fig, ax = _figure()
    ax.bar(["PD", "PID", "ADRC"], [1.0, 2.0, 3.0])
    ax.set_ylabel("RMS error [mm]")
    assert check_figure(fig) == []   # controllers on x: words, no unit to name


def test_overlapping_tick_labels_are_found():
    fig, ax = _figure()
    ax.plot([0, 1e5], [0, 1])
    ax.set_xticks(np.linspace(0, 1e5, 40))   # 40 labels of "20000" on 5 inches cannot fit
    ax.set_xlabel("k1 [N/m]")
    ax.set_ylabel("y [m]")
    problems = check_figure(fig)
    assert problems and {p.kind for p in problems} == {"overlapping text"}
    assert "x tick label" in problems[0].detail
    ax.set_xticks(np.linspace(0, 1e5, 3))
    assert check_figure(fig) == []


def test_a_legend_over_the_data_is_found_and_one_below_the_axes_is_not():
    fig, ax = _figure()
    t = np.linspace(0, 1, 200)
    ax.plot(t, np.ones_like(t) * 0.5, label="flat")
    ax.plot([0.5], [0.5], "o", label="the point")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m]")
    ax.legend(loc="center")
    problems = check_figure(fig)
    assert [p.kind for p in problems] == ["legend over data"]
    assert "data point" in problems[0].detail
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncols=2)
    assert check_figure(fig) == []


def test_a_legend_over_a_map_is_found():
    fig, ax = _figure()
    mesh = ax.pcolormesh(np.arange(5.0), np.arange(4.0), np.arange(12.0).reshape(3, 4))
    ax.plot([], [], color="w", label="a line")
    ax.legend(loc="upper right")
    ax.set_xlabel("k1 [N/m]")
    ax.set_ylabel("k2 [N·s/m]")
    fig.colorbar(mesh, label="error [%]")
    assert _kinds(fig) == ["legend over data"]


def test_small_text_and_text_beyond_the_edge_are_found():
    fig, ax = _figure()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("t [s]", fontsize="x-small")
    ax.set_ylabel("x [m]")
    problems = check_figure(fig)
    assert [p.kind for p in problems] == ["text too small"]
    assert "6.9 pt" in problems[0].detail
    ax.set_xlabel("t [s]", fontsize="medium")
    fig.set_layout_engine(None)
    ax.set_position([0.0, 0.3, 1.0, 0.6])   # y tick labels and label left of the figure
    assert _kinds(fig) == ["text cut off"]
    assert check_figure(fig, tight=True) == []   # saved with bbox_inches="tight": it grows


def test_a_figure_wider_than_the_page_is_found():
    fig = Figure(figsize=(7.5, 3.0), dpi=100, layout="constrained")
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1])
    ax.set(xlabel="t [s]", ylabel="x [m]")
    (problem,) = check_figure(fig)
    assert problem.kind == "too wide for the page" and "750 px" in problem.detail
    assert check_figure(fig, max_width_px=None) == []
    fig.set_size_inches(6.0, 3.0)
    assert check_figure(fig, tight=True) == []   # 600 px and the 0.1 in pads: 612 ≤ 624


def test_legend_below_sits_under_the_x_labels_for_any_axes_height():
    for height in (2.0, 5.0):
        fig = Figure(figsize=(6.0, height), dpi=100, layout="constrained")
        ax = fig.subplots()
        for k in range(5):
            ax.plot([0, 1], [k, k + 1], label=f"entry {k}")
        ax.set(xlabel="time t [s]", ylabel="x [m]")
        legend = figures.legend_below(ax)
        assert check_figure(fig) == []
        label = ax.xaxis.label.get_window_extent()
        assert legend.get_window_extent().y1 <= label.y0   # under the label, not over it
        assert legend._ncols == 2


def test_the_check_refuses_what_is_not_a_figure():
    with pytest.raises(ValueError, match="not a matplotlib Figure"):
        check_figure("figure")
    fig, _ = _figure()
    with pytest.raises(ValueError, match="min_font_pt"):
        check_figure(fig, min_font_pt=0)
    assert str(FigureProblem("text too small", "axes 1", "'x' is 5 pt")) == (
        "axes 1: text too small — 'x' is 5 pt")


def _panel_settings(update):
    """The defaults, then each control at both ends of its range (the others at defaults)."""
    base = {name: w.value for name, w in update.controls.items()}
    yield "defaults", base
    for name, control in update.controls.items():
        for value in control_extremes(control):
            if value != base[name]:
                yield f"{name} = {value!r}", {**base, name: value}


@pytest.mark.parametrize("name", list(ALL))
def test_every_panel_figure_is_readable(name, built_panel):
    box, update = built_panel(name)
    found = []
    for where, values in _panel_settings(update):
        update(**values)
        update.plot.render()
        found += [f"{where}: {p}" for p in check_figure(update.plot.fig, draw=False)]
    update(**{n: w.value for n, w in update.controls.items()})
    assert not found, f"{name}:\n" + "\n".join(found)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_notebook_figure_is_readable(path, figure_checks):
    # the session's one execution of the notebook, with the check loaded in its kernel
    # (tests/conftest.py puts `%load_ext frictionlib.figures` first and takes it out again)
    shown = figure_checks(path)
    if shown is None:
        pytest.fail(f"{path.name} did not run to its end (its nbmake test says why)")
    found = [f"cell {r['cell']} {r['figure']!r}: {p['where']}: {p['kind']} — {p['detail']}"
             for r in shown for p in r["problems"]]
    assert not found, f"{path.name}: {len(found)} problem(s)\n" + "\n".join(found)


def test_the_extension_checks_what_ipython_shows():
    # the extension in a plain IPython shell: a figure displayed is checked and recorded
    from IPython.core.interactiveshell import InteractiveShell
    from IPython.display import display

    shell = InteractiveShell.instance()
    try:
        figures.unload_ipython_extension(shell)
        formatter = shell.display_formatter.formatters["image/png"]
        formatter.for_type(Figure, lambda fig: b"png")   # as the inline backend registers one
        figures._install(shell)
        fig, ax = _figure()
        ax.plot([0, 1], [0, 1])
        display(fig)
        (record,) = figures.recorded()
        assert [p["kind"] for p in record["problems"]] == ["axis without a unit"] * 2
        figures._install(shell)   # installing again does not wrap twice
        display(fig)
        assert len(figures.recorded()) == 2
        assert json.loads(figures.recorded_json())[0]["figure"] == "untitled figure"
        figures.unload_ipython_extension(shell)
    finally:
        # no shell left behind: the panels' LivePlot would think it runs in a kernel
        InteractiveShell.clear_instance()
