"""Every panel's update function at its extreme slider values, and the widget helpers.

Runs with matplotlib's Agg backend. nbmake does not see exceptions inside
widget callbacks, so the update functions are exercised here directly.
"""

import itertools

import matplotlib

matplotlib.use("Agg")

import ipywidgets as widgets  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from frictionlib import errata  # noqa: E402
from frictionlib import widgets as fw
from frictionlib.panels import servo, start  # noqa: E402
from frictionlib.widgets import control_extremes

PANELS = {
    "start.steady_state_panel": start.steady_state_panel,
    "servo.velocity_estimate_panel": servo.velocity_estimate_panel,
    "servo.observer_euler_panel": servo.observer_euler_panel,
}


def _defaults(controls):
    return {name: w.value for name, w in controls.items()}


@pytest.fixture(params=sorted(PANELS))
def built(request):
    box, update = PANELS[request.param]()
    return request.param, box, update


def test_panel_shape(built):
    name, box, update = built
    assert isinstance(box, widgets.VBox)
    assert box.controls is update.controls
    assert update.plot.output in box.children
    for w in update.controls.values():
        if isinstance(w, (widgets.FloatSlider, widgets.IntSlider)):
            assert w.min <= w.value <= w.max


def test_update_at_every_combination_of_extremes(built):
    name, box, update = built
    controls = update.controls
    update(**_defaults(controls))
    before = update.plot.snapshot()
    assert all(len(x) > 1 for x, _ in before.values()), f"{name}: empty line at defaults"
    names = list(controls)
    changed = False
    for combo in itertools.product(*(control_extremes(controls[n]) for n in names)):
        update(**dict(zip(names, combo)))
        after = update.plot.snapshot()
        changed |= any(
            before[k][1].shape != after[k][1].shape
            or not np.allclose(before[k][1], after[k][1], equal_nan=True) for k in before)
        assert "error" not in box.status.value
    assert changed, f"{name}: no line changed at the extreme slider values"


def test_slider_change_triggers_update_through_the_callback(built):
    name, box, update = built
    update(**_defaults(update.controls))
    before = update.plot.snapshot()
    slider = next(w for w in update.controls.values() if isinstance(w, widgets.IntSlider)
                  or isinstance(w, widgets.FloatSlider))
    slider.value = slider.max
    after = update.plot.snapshot()
    assert any(not np.array_equal(before[k][1], after[k][1], equal_nan=True) for k in before)
    assert box.status.value and "error" not in box.status.value


def test_simulating_sliders_do_not_update_continuously():
    _, update = servo.velocity_estimate_panel()
    for w in update.controls.values():
        if isinstance(w, (widgets.FloatSlider, widgets.IntSlider)):
            assert w.continuous_update is False


def test_velocity_panel_reports_the_thesis_settings():
    _, update = servo.velocity_estimate_panel()
    raw = update(**servo.VELOCITY_DEFAULTS)
    decimated = update(2500, 10, 0.0, "corrected")
    filtered = update(2500, 10, 80.0, "corrected")
    printed = update(2500, 10, 80.0, "printed")
    assert raw["rms"] > 3 * decimated["rms"]          # fig. 6.12 versus fig. 6.13
    assert filtered["rms"] < printed["rms"]           # ERRATA E4
    unstable = update(250, 50, 300.0, "corrected")    # a N δt = 60 > 2
    assert not unstable["stable"] and not unstable["finite"]


def test_euler_panel_stability_boundary():
    _, update = servo.observer_euler_panel()
    assert not update(1000, 0.1)["stable"]
    assert update(3000, 0.1)["stable"]
    assert update(3000, 0.1)["min_rate"] == pytest.approx(2500, rel=1e-3)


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
    with pytest.raises(ValueError, match="no line named"):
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
