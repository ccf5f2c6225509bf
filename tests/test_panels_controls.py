"""frictionlib.panels._controls: log sliders whose default is a position; one pole convention."""

import math

import pytest

from frictionlib.panels import ALL, _controls


@pytest.mark.parametrize("value, low, high, steps", [
    (350.0, 10.0, 2e4, 100), (450.0, 50.0, 1000.0, 100), (0.005, 1e-4, 0.2, 100),
    (1e-3, 1e-6, 1e-1, 100), (7.0, 1.0, 10.0, 3)])
def test_the_default_is_a_slider_position_and_the_ends_stay_inside(value, low, high, steps):
    s = _controls.exact_log_slider("x", value, low, high, steps=steps)
    assert s.value == value and _controls.on_grid(s)
    # The ends move inwards by less than one step (a relative 1e-9 for the float exponents).
    assert math.log10(low) - 1e-9 <= s.min < math.log10(low) + s.step
    assert math.log10(high) - s.step < s.max <= math.log10(high) + 1e-9
    assert _controls.on_grid(s, 10 ** s.min) and _controls.on_grid(s, 10 ** s.max)


def test_a_plain_log_slider_misses_the_thesis_gain():
    # What the browser did before: 350 between two positions of 10 … 2e4 in 100 steps.
    from frictionlib.widgets import log_slider
    assert not _controls.on_grid(log_slider("k1", 350.0, 10.0, 2e4))


#: Panels not yet moved to exact_log_slider, with whose they are (issue 12: defaults exact).
PENDING = {}


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=PENDING[n])) if n in PENDING
    else n for n in ALL])
def test_every_log_slider_of_a_panel_starts_on_a_position(name, built_panel):
    import ipywidgets as widgets
    _, update = built_panel(name)
    off = [f"{key} = {c.value}" for key, c in update.controls.items()
           if isinstance(c, widgets.FloatLogSlider) and not _controls.on_grid(c)]
    assert not off, f"{name}: log sliders whose default the browser would move: {off}"


def test_pole_sliders_share_one_sign_convention(built_panel):
    for name in ("pd", "new_controller"):
        _, update = built_panel(name)
        for key in ("b1", "b2"):
            control = update.controls[key]
            assert control.description == _controls.POLE_LABELS[key]
            assert control.min >= 0.0          # b1, b2 ≥ 0; the poles are −b1 ± b2 i
