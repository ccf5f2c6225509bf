"""Notebook 07's panel: what it reports (the shared contract is in tests/test_panels.py)."""

import numpy as np
import pytest

from frictionlib.panels.new_controller import DEFAULTS
from frictionlib.widgets import control_extremes


def test_defaults_give_the_thesis_integral_gain(built_panel):
    _, update = built_panel("new_controller")
    out = update(**DEFAULTS)
    # k_i = σ0² h/(γ α) = 1e10 · 20 / (1e9 · (−64)) = −3.125 N/(m·s) at −4±4i (α = −64 N/m).
    assert out["k_i"] == pytest.approx(-3.125) and not out["diverged"]


def test_no_control_end_diverges(built_panel):
    box, update = built_panel("new_controller")
    for name, control in update.controls.items():
        for value in control_extremes(control):
            out = update(**{**DEFAULTS, name: value})
            assert not out["diverged"], f"{name} = {value}: diverged"
            assert "diverged" not in box.status.value


def test_worst_corners_do_not_diverge(built_panel):
    _, update = built_panel("new_controller")
    # Strongest integral action (γ = 1e6, h = 100) with the slowest and the fastest poles.
    for b1, b2, rate in ((1.0, 0.0, 3000), (20.0, 20.0, 3000), (1.0, 20.0, 10000)):
        for sensing in ("ideal", "quantised"):
            for scenario in ("1 cm", "10 cm", "0.1 sin t"):
                out = update(b1, b2, 1e6, 100.0, 0.01, sensing, rate, scenario)
                assert not out["diverged"], (b1, b2, rate, sensing, scenario)


def test_gamma_slider_is_labelled_and_one_step_visibly_changes_the_figure(built_panel):
    box, update = built_panel("new_controller")
    gamma = update.controls["gamma"]
    assert gamma.description == "γ"                      # the browser test looks for this label
    update(**DEFAULTS)
    before = update.plot.snapshot()
    gamma.value = DEFAULTS["gamma"]
    try:
        gamma.value = 10 ** (np.log10(DEFAULTS["gamma"]) + gamma.step)  # one step, via callback
        after = update.plot.snapshot()
        assert gamma.value == pytest.approx(1e10)
        # U(t) on its log axis moves by more than a factor 1.5 somewhere (measured: ×~10 where
        # γz̃²/2 dominates) — a change one sees, not a rounding difference.
        ratio = np.abs(np.log10(after["U"][1] / before["U"][1]))
        assert np.nanmax(ratio) > np.log10(1.5)
        assert "error" not in box.status.value
    finally:
        gamma.value = DEFAULTS["gamma"]
