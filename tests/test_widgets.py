"""The widget helpers of frictionlib.widgets (Agg backend, set in tests/conftest.py).

Every panel built from them is checked by tests/test_panels.py (the contract over
frictionlib.panels.ALL) and tests/test_panels_<module>.py (what each one reports).
"""

import numpy as np
import pytest

from frictionlib import errata
from frictionlib import widgets as fw
from frictionlib.widgets import control_extremes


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
