"""Notebook 06's panels: what they report (the shared contract is in tests/test_panels.py)."""

import pytest

from frictionlib.panels import pd_coal


def test_coal_panel_reports_spr_and_pd_panel_the_band(built_panel):
    _, update = built_panel("coal")
    # k2 = 300 < σ0 m/σ1 = 404 N·s/m: G(s) is not SPR (Theorem 6.2).
    assert update(**{**pd_coal.COAL_DEFAULTS, "k2": 300.0})["spr"] is False
    _, update = built_panel("pd")
    out = update(**pd_coal.PD_DEFAULTS)
    assert out["k1"] == pytest.approx(64.0) and out["k2"] == pytest.approx(11.4)
    assert abs(out["error_pct"]) <= out["band_high_pct"]  # |e| ≤ F_S/k1 at rest
