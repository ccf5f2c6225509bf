"""Notebook 02's panels: what they report (the shared contract is in tests/test_panels.py)."""

from frictionlib.panels import phenomena as pp


def test_memory_loop_widens_with_frequency(built_panel):
    _, update = built_panel("memory")
    assert update(25.0, 0.01)["width"] > update(10.0, 0.01)["width"]


def test_stick_slip_at_the_thesis_setting_slips(built_panel):
    _, update = built_panel("stick_slip")
    out = update(**pp.STICK_SLIP_DEFAULTS)
    assert out["slips"] >= 3 and out["stick_phases"] >= 3


def test_pid_at_the_defaults_hunts(built_panel):
    _, update = built_panel("pid")
    hunt = update(**pp.PID_DEFAULTS)
    assert hunt["reversals"] >= 4 and not hunt["diverged"]
