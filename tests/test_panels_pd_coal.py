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


def test_coal_map_panel_is_the_map_of_section_4_coarser(built_panel):
    # The live map is maps_notebooks.coal_map at 8 × 8 and one phase: its cells are that
    # table's |e_ss| in % of the 1 cm step (rows k2, columns k1), the ring marks the smallest,
    # the counts are the table's, and the status line is a sentence (no nan/inf/bool).
    import numpy as np

    from frictionlib.studies import maps_notebooks as mn
    from frictionlib.text import sentinels

    box, update = built_panel("coal_map")
    out = update(**pd_coal.COAL_MAP_DEFAULTS)
    table = mn.coal_map(n=pd_coal.COAL_MAP_CELLS, phases=(0.0,), k=1e-3)
    n = pd_coal.COAL_MAP_CELLS
    expected = 100.0 * table["abs_ss_error_m"].to_numpy().reshape(n, n).T / mn.STEP
    np.testing.assert_array_equal(out["error_pct"], expected)   # same runs, same floats
    assert out["best_error_pct"] == np.nanmin(expected)
    assert out["small_cells"] == int((expected < 1.0).sum())
    assert np.array_equal(update.plot.mesh_data("error"), expected, equal_nan=True)
    ring = update.plot.line_data("best")
    assert (ring[0][0], ring[1][0]) == (out["best_k1"], out["best_k2"])
    assert not sentinels(box.status.value, html=True)
    with pytest.raises(ValueError, match="cells = 40"):
        pd_coal.coal_map_panel(cells=40)
    with pytest.raises(ValueError, match="cells = 7 must be an even"):
        pd_coal.coal_map_panel(cells=7)


def test_coal_map_panel_answers_with_a_coarse_map_then_the_full_one(monkeypatch):
    # In a kernel a change sends two figures: every other cell first (each painting its
    # 2 × 2 block), then the whole map; the callback log times the first. A setting seen
    # before is drawn from the kept map, without running anything.
    import numpy as np

    from frictionlib import widgets

    monkeypatch.setattr(widgets, "_in_ipython", lambda: True)
    box, update = pd_coal.coal_map_panel(cells=4)
    shown = []
    redraw = update.plot.redraw

    def spy():
        shown.append(update.plot.mesh_data("error"))
        redraw()

    monkeypatch.setattr(update.plot, "redraw", spy)
    widgets.callback_log(clear=True)
    update.controls["phase"].value = 0.5
    (record,) = widgets.callback_log()
    assert record["figures"] == 2 and len(shown) == 2
    coarse, full = shown
    np.testing.assert_array_equal(coarse[:2, :2], np.full((2, 2), full[0, 0]))
    np.testing.assert_array_equal(coarse[::2, ::2], full[::2, ::2])
    again = update(k=pd_coal.COAL_MAP_DEFAULTS["k"], phase=0.5)
    assert again["cached"] and "kept from before" in box.status.value
    np.testing.assert_array_equal(again["error_pct"], full)
