"""Notebook 03's panels: what they report (the shared contract is in tests/test_panels.py)."""

import pytest

from frictionlib.panels import servo


def test_velocity_panel_reports_the_thesis_settings(built_panel):
    _, update = built_panel("velocity_estimate")
    raw = update(**servo.VELOCITY_DEFAULTS)
    decimated = update(2500, 10, 0.0, "corrected")
    filtered = update(2500, 10, 80.0, "corrected")
    printed = update(2500, 10, 80.0, "printed")
    assert raw["rms"] > 3 * decimated["rms"]          # fig. 6.12 versus fig. 6.13
    assert filtered["rms"] < printed["rms"]           # ERRATA E4
    unstable = update(250, 50, 300.0, "corrected")    # a N δt = 60 > 2
    assert not unstable["stable"] and not unstable["finite"]


def test_euler_panel_stability_boundary(built_panel):
    _, update = built_panel("observer_euler")
    assert not update(1000, 0.1)["stable"]
    assert update(3000, 0.1)["stable"]
    assert update(3000, 0.1)["min_rate"] == pytest.approx(2500, rel=1e-3)
