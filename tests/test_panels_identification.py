"""Notebook 05's panels: what they report (the shared contract is in tests/test_panels.py)."""

import ipywidgets as widgets
import pytest

from frictionlib.panels import identification as pi
from frictionlib.studies import identification_lab as il


def test_glide_panel_symmetric_versus_directional(built_panel):
    _, update = built_panel("glide_fit")
    sym = update(**pi.GLIDE_DEFAULTS)
    per = update(pi.GLIDE_DEFAULTS["vs"], "per direction")
    # Lab friction is direction dependent: 0.45 N against ≈ 1.2 mN; 100× is a safe floor.
    assert sym["rms"] > 100 * per["rms"]
    assert per["Fc"] == pytest.approx(2.3, abs=0.01)  # lab truth F_C(v > 0), 10 × its se
    # rms_over_best divides by the smallest RMS of a 60-point v_s scan: never below 1.
    assert sym["rms_over_best"] >= 1.0


def test_open_loop_panel_linear_worse_than_lugre(built_panel):
    _, update = built_panel("open_loop")
    linear = update("ramp", "linear_thesis")
    lugre = update("ramp", "lugre_directional")
    assert linear["rms"] > 10 * lugre["rms"]  # thesis: "more than 3 times"; here ≈ 370


def test_precomputed_comparisons_are_reused():
    models = il.identified_models()
    comp = il.open_loop_validation("sine", models)
    _, update = pi.open_loop_panel(models, {"sine": comp})
    assert all(isinstance(w, widgets.ToggleButtons) for w in update.controls.values())
    out = update("sine", "lugre_directional")
    assert out["rms"] == comp.metrics["lugre_directional"].rms  # the same run, not a new one
