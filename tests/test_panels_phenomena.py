"""Notebook 02's panels: what they report (the shared contract is in tests/test_panels.py)."""

from frictionlib.panels import phenomena as pp


def test_memory_loop_widens_with_frequency(built_panel):
    _, update = built_panel("memory")
    assert update(25.0, 0.01)["width"] > update(10.0, 0.01)["width"]


def test_stick_slip_at_the_thesis_setting_slips(built_panel):
    _, update = built_panel("stick_slip")
    out = update(**pp.STICK_SLIP_DEFAULTS)
    assert out["slips"] >= 3 and out["stick_phases"] >= 3


def test_stick_slip_status_reads_as_a_sentence_with_a_single_slip(built_panel):
    # k = 100 N/m at the fastest pull slips once in the run: its period is not defined (was
    # "period nan s"). The panel is shared by the session: put back at its defaults after.
    from frictionlib.text import sentinels
    box, update = built_panel("stick_slip")
    fastest = 10 ** update.controls["pull_rate"].max
    try:
        out = update(100.0, fastest)
        assert out["slips"] < 2 and "period not defined" in box.status.value
        assert not sentinels(box.status.value, html=True)
    finally:
        update(**pp.STICK_SLIP_DEFAULTS)


def test_pid_at_the_defaults_hunts(built_panel):
    _, update = built_panel("pid")
    hunt = update(**pp.PID_DEFAULTS)
    assert hunt["reversals"] >= 4 and not hunt["diverged"]
