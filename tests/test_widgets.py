"""The widget helpers of frictionlib.widgets (Agg backend, set in tests/conftest.py).

Every panel built from them is checked by tests/test_panels.py (the contract over
frictionlib.panels.ALL) and tests/test_panels_<module>.py (what each one reports).
"""

import numpy as np
import pytest

from frictionlib import errata
from frictionlib import widgets as fw
from frictionlib.widgets import LivePlot, control_extremes, snapshots_equal


def test_callback_errors_are_shown_not_swallowed():
    plot = fw.LivePlot()
    plot.add_line("y")
    slider = fw.float_slider("x", 0.5, 0, 1)

    def update(x):
        raise RuntimeError("boom")

    box = fw.panel({"x": slider}, update, plot)
    slider.value = 0.7
    assert "boom" in box.status.value


def test_slider_factories_clamp_and_validate():
    s = fw.float_slider("a [1/s]", 1e6, 0.0, 300.0)
    assert s.value == 300.0 and s.continuous_update is False
    assert fw.float_slider("x", -5, 0, 1, simulates=False).continuous_update is True
    assert fw.int_slider("N", 0, 1, 50).value == 1
    log = fw.log_slider("k", 1e-9, 1e-5, 1e-1)
    assert log.value == pytest.approx(1e-5)
    with pytest.raises(ValueError):
        fw.log_slider("k", 1, 0, 1)
    with pytest.raises(ValueError):
        fw.clamp(1, 2, 1)
    with pytest.raises(ValueError):
        fw.clamp(float("nan"), 0, 1)
    with pytest.raises(ValueError):
        fw.choice("form", ["a", "b"], "c")


def test_liveplot_updates_lines_and_hides_non_finite():
    plot = fw.LivePlot(2, 1)
    plot.add_line("a", ax=0)
    plot.add_line("b", ax=1)
    plot.fix_ylim(1, -1, 1)
    plot.update(a=([0, 1, 2], [0, 1, 4]), b=([0, 1], [np.inf, 0.5]))
    x, y = plot.line_data("a")
    assert list(y) == [0, 1, 4]
    assert np.isnan(plot.line_data("b")[1][0])
    assert plot.axes[1].get_ylim() == (-1, 1)
    assert plot.axes[0].get_ylim()[1] >= 4
    with pytest.raises(ValueError, match="no line or mesh named"):
        plot.update(c=([0], [0]))
    with pytest.raises(ValueError, match="exists already"):
        plot.add_line("a")


def test_errata_point_to_existing_library_objects():
    assert sorted(errata.ERRATA) == [f"E{i}" for i in range(1, 10)]
    for e in errata.ERRATA.values():
        assert e.implemented_in
        for dotted in e.implemented_in:
            assert errata.resolve(dotted) is not None, dotted


def test_control_extremes_and_snapshots():
    import ipywidgets as ipw

    from frictionlib.widgets import LivePlot, snapshots_equal

    assert control_extremes(ipw.FloatSlider(min=-2.0, max=3.0)) == [-2.0, 3.0]
    assert control_extremes(ipw.FloatLogSlider(base=10, min=6, max=11)) == [1e6, 1e11]
    assert control_extremes(ipw.ToggleButtons(options=[("ideal", 0), ("quantised", 1)])) == [0, 1]
    plot = LivePlot()
    plot.add_line("a")
    before = plot.snapshot()
    plot.update(a=([0, 1], [0, np.nan]))
    assert not snapshots_equal(before, plot.snapshot())
    assert snapshots_equal(plot.snapshot(), plot.snapshot())  # NaN counts as equal to NaN


def _pixels(png):
    import io

    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _plain_draw(plot):
    """The figure as matplotlib draws it in one go (every artist in order)."""
    plot.fig.canvas.draw()
    return np.asarray(plot.fig.canvas.buffer_rgba())[..., :3].astype(int)


def test_render_pastes_what_did_not_change_and_matches_a_plain_draw():
    plot = fw.LivePlot(2, 1, figsize=(6.0, 4.0))
    plot.add_line("a", 0, label="a")
    plot.add_line("b", 1, color="C1", label="b")
    plot.label(0, None, "a [m]", "top")
    plot.label(1, "t [s]", "b [V]")
    t = np.linspace(0.0, 1.0, 200)
    steps = [  # (a, b, what render must have done)
        (np.sin(6 * t), np.cos(6 * t), "full"),          # first draw: layout and all axes
        (0.95 * np.sin(6 * t), np.cos(6 * t), "lines"),   # ranges kept: only the lines
        (np.sin(6 * t), 3 * np.cos(6 * t), "partial"),    # b outgrows its range: that axes
        (np.sin(6 * t), 3 * np.cos(7 * t), "lines"),
    ]
    for a, b, expected in steps:
        plot.update(a=(t, a), b=(t, b))
        png = plot.render()
        r = plot.last_render
        done = "full" if r["full"] else ("partial" if r["axes_redrawn"] else "lines")
        assert done == expected, (expected, r)
        assert r["png_bytes"] == len(png) > 1000 and png[:4] == b"\x89PNG"
        differ = np.any(_pixels(png) != _plain_draw(plot), axis=2).mean()
        # The composite draws the lines after the axes' furniture and pastes the legends
        # from pictures drawn on the line-free background: only antialiased pixels where a
        # line crosses a spine or a legend's frame edge may differ. Measured over random
        # control changes of every panel of the notebooks: ≤ 0.16 %, and 1 % where a legend
        # sits on a trace that fills its area (03's raw velocity estimate). These two smooth
        # curves stay far below 0.5 %, which leaves room for other fonts and versions.
        assert differ < 0.005, f"{expected}: {100 * differ:.2f} % of the pixels differ"
        if expected == "partial":
            assert r["axes_redrawn"] == 1


def test_render_lays_out_again_when_a_tick_label_outgrows_its_room():
    plot = fw.LivePlot()
    plot.add_line("y")
    plot.update(y=([0, 1], [0, 1]))
    plot.render()
    assert plot.last_render["relayout"]
    left = plot.axes[0].get_position().x0
    plot.update(y=([0, 1], [0, 123456.0]))   # longer y tick labels need a wider margin
    plot.render()
    assert plot.last_render["relayout"] and plot.axes[0].get_position().x0 > left


def test_update_keeps_an_axis_range_until_the_data_shrink_or_outgrow_it():
    plot = fw.LivePlot()
    plot.add_line("y")
    plot.update(y=([0, 1], [0, 10]))
    first = plot.axes[0].get_ylim()
    plot.update(y=([0, 1], [0, 9]))          # fills 9/10.5 of it: kept
    assert plot.axes[0].get_ylim() == first
    plot.update(y=([0, 1], [0, 5]))          # less than KEEP_FILL: rescaled to the data
    assert plot.axes[0].get_ylim()[1] < 6
    plot.update(y=([0, 1], [0, 12]))         # outgrown: grows at once, with headroom
    low, high = plot.axes[0].get_ylim()
    assert high >= 12 + plot.GROW * 12 * 0.99 and low == pytest.approx(-0.6)


def test_redraw_in_a_kernel_sends_the_png_and_the_log_times_it(monkeypatch):
    monkeypatch.setattr(fw, "_in_ipython", lambda: True)
    plot = fw.LivePlot()
    plot.add_line("y")
    x = fw.float_slider("x", 0.5, 0.0, 1.0)
    box = fw.panel({"x": x}, lambda x: plot.update(y=([0, 1], [0, x])), plot, title="demo")
    assert plot.output in box.children
    fw.callback_log(clear=True)
    x.value = 0.8
    (record,) = fw.callback_log()
    assert plot.output.value[:4] == b"\x89PNG" and len(plot.output.value) == record["png_bytes"]
    assert record["panel"] == "demo" and record["control"] == "x" and record["value"] == "0.8"
    assert record["start"] <= record["render_start"] <= record["figure_ready"]
    assert record["figure_ready"] <= record["figure_sent"]
    assert record["callback_ms"] >= record["draw_ms"] + record["encode_ms"] > 0
    assert len(fw.callback_log(clear=True)) == 1 and fw.callback_log() == []


def test_liveplot_rejects_a_grid_without_axes_and_a_bad_dpi():
    with pytest.raises(ValueError, match="at least one axes"):
        fw.LivePlot(0, 1)
    with pytest.raises(ValueError, match="dpi"):
        fw.LivePlot(dpi=0)


def test_liveplot_mesh_recolours_on_the_kept_background():
    # A mesh update draws on the kept background (no full redraw) and changes the pixels; the
    # axes keep the edges' range; NaN cells take the "bad" colour; the snapshot sees the values.
    from matplotlib.colors import LogNorm
    plot = LivePlot(figsize=(3, 2))
    plot.add_mesh("map", 0, [1.0, 10.0, 100.0], [1.0, 10.0, 100.0], norm=LogNorm(0.1, 100.0))
    plot.add_line("best", 0, "wo")
    ax = plot.axes[0]
    ax.set_xscale("log")
    ax.set_yscale("log")
    plot.update(map=[[1.0, 2.0], [3.0, np.nan]], best=([3.0], [3.0]))
    first = plot.render()
    assert plot.last_render["full"]
    before = plot.snapshot()
    plot.update(map=[[50.0, 2.0], [3.0, 4.0]], best=([3.0], [3.0]))
    second = plot.render()
    assert not plot.last_render["full"] and second != first
    assert not snapshots_equal(before, plot.snapshot())
    assert [float(v) for v in ax.get_xlim()] == [1.0, 10.0 ** 2]
    np.testing.assert_array_equal(plot.mesh_data("map"), [[50.0, 2.0], [3.0, 4.0]])
    with pytest.raises(ValueError, match="exists already"):
        plot.add_mesh("best", 0, [0, 1], [0, 1])


def test_m4_keeps_first_lowest_highest_last_of_each_pixel_column():
    rng = np.random.default_rng(0)
    px = np.sort(rng.uniform(0.0, 50.0, 5000))
    y = rng.normal(size=px.size)
    keep = fw.m4_select(px, y)
    assert np.all(np.diff(keep) > 0) and keep.size <= 4 * 50
    cols = np.floor(px).astype(int)
    for c in np.unique(cols):
        idx = np.flatnonzero(cols == c)
        assert {idx[0], idx[-1], idx[np.argmin(y[idx])], idx[np.argmax(y[idx])]} <= set(keep)


def test_a_dense_line_is_drawn_through_its_m4_points_with_the_same_picture():
    # 20 000 points over a 600 px wide figure: drawn through at most 4 per pixel column, the
    # data kept whole; the picture is the one of all the points (a plain draw).
    t = np.linspace(0.0, 2.0, 20_000)
    y = np.sign(np.sin(40 * t)) * 0.1 + np.sin(3 * t) + 0.02 * np.cos(900 * t)
    plot = fw.LivePlot(figsize=(6.0, 3.0))
    plot.add_line("y", lw=0.8)
    plot.label(0, "t [s]", "y [m]", legend=False)
    plot.update(y=(t, y))
    png = plot.render()
    assert plot.line_data("y")[0].size == t.size     # the data stay whole
    gap = np.abs(_pixels(png) - _plain_draw(plot)).max(axis=2)
    # Only antialiased pixels along the trace differ, where the path through the kept points
    # rounds differently from the one through all: measured 1.5 % of the pixels, 0.007 % by
    # more than 96 of 255 levels. Matplotlib's own path simplification (on by default) changes
    # as much: 1.3 % of the pixels against the same figure drawn without it. The bands leave
    # room for other versions of Agg, not for a missing stroke (a whole column of the trace).
    assert (gap > 0).mean() < 0.02, f"{100 * (gap > 0).mean():.2f} % of the pixels differ"
    assert (gap > 96).mean() < 5e-4, f"{100 * (gap > 96).mean():.3f} % differ strongly"


def test_the_legend_goes_below_the_axes_off_the_data():
    from frictionlib.figures import check_figure

    plot = fw.LivePlot(figsize=(6.0, 3.0))
    t = np.linspace(0.0, 1.0, 300)
    for name in ("a", "b", "c"):
        plot.add_line(name, label=f"a long legend entry {name}")
    plot.label(0, "t [s]", "y [m]", "title")
    plot.update(a=(t, np.sin(6 * t)), b=(t, np.cos(6 * t)), c=(t, t))
    plot.render()
    ax, legend = plot.axes[0], plot.axes[0].get_legend()
    box, leg = ax.get_window_extent(), legend.get_window_extent()
    label = ax.xaxis.label.get_window_extent()
    assert leg.y1 <= label.y0 and leg.width <= box.width        # under the x label, fits across
    assert all(h.get_visible() for h in legend.legend_handles)  # with the lines' samples
    assert check_figure(plot.fig, draw=False) == []
    plot.update(a=(t, 0.9 * np.sin(6 * t)), b=(t, np.cos(6 * t)), c=(t, t))
    plot.render()
    assert not plot.last_render["full"]   # new data never move the legend: lines only


def test_a_callback_that_refines_its_figure_logs_the_first_one(monkeypatch):
    monkeypatch.setattr(fw, "_in_ipython", lambda: True)
    plot = fw.LivePlot()
    plot.add_line("y")

    def update(x):
        plot.update(y=([0, 1], [0, x / 2]))   # a coarse picture first,
        plot.update(y=([0, 1], [0, x]))       # then the final one

    x = fw.float_slider("x", 0.5, 0.0, 1.0)
    fw.panel({"x": x}, update, plot, title="refining")
    fw.callback_log(clear=True)
    x.value = 0.9
    (record,) = fw.callback_log()
    assert record["figures"] == 2
    assert record["figure_ready"] < record["last_figure_ready"]
    assert record["compute_ms"] <= 1e3 * (record["render_start"] - record["start"]) + 1e-6
