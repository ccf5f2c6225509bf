"""Notebook 08's panels: what they report (the shared contract is in tests/test_panels.py)."""

import numpy as np
import pytest

from frictionlib.panels import future_work as pf


def test_mismatch_panel_reports_the_sign_of_the_error(built_panel):
    _, update = built_panel("mismatch")
    low, high = update("PD", 0.6), update("PD", 1.2)
    # A PD stops short of a positive step (negative error), more so with more friction.
    assert high["ss_error_pct"] < low["ss_error_pct"] < 0


def test_integrator_panel_euler_unstable_below_2500_hz(built_panel):
    _, update = built_panel("integrator")
    out = update(500, "ideal")
    assert out["p_dt"] == pytest.approx(10.0)
    # p·δt = 10: Euler's error (or divergence) is far above the exact update's.
    assert not np.isfinite(out["euler"]) or out["euler"] > 10 * out["exact"]


def test_progress_bar():
    box, callback = pf.progress_bar("sweep")
    callback(1, 3, "C-O-A-L")
    assert (box.bar.value, box.bar.max) == (1, 3) and "C-O-A-L" in box.text.value
    callback(3, 3, "done")
    assert box.bar.value == 3
