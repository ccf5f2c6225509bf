"""Notebook 05's experiments (frictionlib.studies.identification_lab) on the lab data and EMPS."""

import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import identification as idf
from frictionlib import labdata
from frictionlib.params import DirectionalLuGre, LuGre
from frictionlib.studies import identification_lab as il


@pytest.fixture(scope="module")
def glides():
    return il.glide_study()


@pytest.fixture(scope="module")
def step(glides):
    return il.step_study(glides.directional.positive.Fc)


@pytest.fixture(scope="module")
def comparisons(glides, step):
    models = il.identified_models(glides, step)
    return {kind: il.open_loop_validation(kind, models) for kind in il.OPEN_LOOP_FIGURES}


def test_glide_study_recovers_the_lab_plant_per_direction(glides):
    truth = labdata.shipped_plant().friction
    for fit, true in ((glides.directional.positive, truth.positive),
                      (glides.directional.negative, truth.negative)):
        for name in ("Fc", "sigma2"):
            # Within 4 of the fit's own standard errors: the README's claim is "within the
            # uncertainty it reports"; 4 se leaves room for the ripple and the DAC, whose
            # errors are not white, without admitting a wrong direction (Fc differs by 0.5 N
            # = several hundred se).
            assert abs(getattr(fit, name) - getattr(true, name)) < 4 * getattr(fit, name + "_se")
        assert not fit.Fs_identifiable  # all glides are > 8 v_s: no Stribeck information
    assert glides.directional.direction_dependent()
    # The symmetric fit cannot describe both directions: its residual is hundreds of times
    # the per-direction one (0.45 N against ≈ 1 mN on these files; 100 is a safe floor).
    rms_dir = math.hypot(glides.directional.positive.rms_residual,
                         glides.directional.negative.rms_residual)
    assert glides.symmetric.rms_residual > 100 * rms_dir
    assert list(glides.table.index) == ["Fc [N]", "Fs [N]", "σ2 [N·s/m]"]
    assert glides.table.loc["σ2 [N·s/m]", "thesis §5.4"] == 4.6


def test_glide_curves_and_vs_scan(glides):
    curves = il.glide_curves(glides, [-0.5, 0.5])
    truth = labdata.shipped_plant().friction
    # Per-direction fit against the true curve at ±0.5 m/s: the fit errors (≈ 1 mN in
    # F_C, ≈ 1 mN·s/m in σ2) give a few mN; 0.02 N is an order above.
    assert np.allclose(curves["directional"], curves["truth"], atol=0.02)
    assert curves["thesis"].iloc[1] == pytest.approx(2.0 + 4.6 * 0.5, abs=1e-6)  # e^{-10⁴} = 0
    assert curves["truth"].iloc[1] == pytest.approx(truth.positive.Fc + truth.positive.sigma2 * 0.5)
    scan = il.vs_scan(np.geomspace(1e-4, 0.01, 8))
    # Glides far above v_s carry no information on it: the residual is flat to 1e-6 N
    # (the weights e^{−(v/v_s)²} are below 1e-19 for v ≥ 0.066 m/s, v_s ≤ 0.01 m/s).
    assert np.ptp(scan["rms_symmetric"]) < 1e-6
    assert not scan["Fs_identifiable"].any()
    with pytest.raises(ValueError):
        il.glide_study(vs=0.0)
    with pytest.raises(ValueError):
        il.glide_curves("not a study")


def test_step_study_printed_versus_corrected(step):
    truth_m, truth_beta = 2.1, 4.9  # lab_truth.json: cart mass, σ2 for v > 0
    c, p = step.corrected, step.printed
    # With F_C the step fit recovers m and β; 1 % covers the ripple and the DAC step.
    assert c.m == pytest.approx(truth_m, rel=0.01)
    assert c.beta == pytest.approx(truth_beta, rel=0.01)
    # As printed (5.13) both are too large by K A/(K A − F_C), exactly (same τ, v_ss).
    factor = c.K * c.amplitude / (c.K * c.amplitude - c.coulomb)
    assert p.m == pytest.approx(c.m * factor, rel=1e-12)
    assert p.beta == pytest.approx(c.beta * factor, rel=1e-12)
    assert step.amplitude == 12.0 and step.t_step == pytest.approx(0.1)
    assert step.data["v_fit"].iloc[0] == 0.0
    assert set(step.table.index) == {"τ [s]", "v_ss [m/s]", "β [N·s/m]", "m [kg]"}


def test_bristle_table_errata_e6():
    table = il.bristle_table(2.1, 4.9)
    col = table["σ1 [N·s/m]"]
    assert col.iloc[0] == pytest.approx(495.4)  # 2·2·0.5·250 − 4.6, the printed route
    assert col.iloc[1] == pytest.approx(2 * 2 * 0.5 * math.sqrt(5e4) - 4.6)  # E6
    assert table["ξ"].iloc[2] == pytest.approx(0.5586, abs=1e-4)  # E6: "ξ ≈ 0.56"
    assert col.iloc[3] == pytest.approx(2 * 2.1 * 0.5 * math.sqrt(1e5 / 2.1) - 4.9)
    with pytest.raises(ValueError):
        il.bristle_table(-1.0, 4.9)


def test_identified_models(glides, step):
    models = il.identified_models(glides, step)
    assert set(models) == set(il.MODEL_LABELS)
    assert isinstance(models["lugre_directional"][0], DirectionalLuGre)
    assert isinstance(models["lugre_symmetric"][0], LuGre)
    assert models["linear_thesis"][0].beta == 5.5
    assert models["lugre_directional"][1].m == pytest.approx(step.corrected.m)


def test_open_loop_reproduces_the_thesis_findings(comparisons):
    table = il.open_loop_table(comparisons)
    ramp = table.loc["ramp"]
    # Issue 4: "the linear model's position error is several times the LuGre model's on the
    # ramp"; here ≥ 10 times for every LuGre model (about 15 to 370 on these files).
    for key in ("lugre_thesis", "lugre_symmetric", "lugre_directional"):
        assert ramp.loc["linear_thesis", "rms_mm"] > 10 * ramp.loc[key, "rms_mm"]
    assert ramp.loc["linear_thesis", "final_ratio"] > 3  # thesis: "more than 3 times"
    # The per-direction model is within 10 % at the end of every log (thesis: "within 10 %").
    assert (table.xs("lugre_directional", level="model")["final_error_pct"] < 10).all()
    assert table.loc[("decreasing", "linear_thesis"), "ratio_at_1s"] > 1.5  # thesis: ≈ 2
    # The ramp log has not moved at 1 s (stiction): the ratio is not defined, not infinite.
    assert comparisons["ramp"].data.set_index("t").x_log.loc[:1.0].abs().max() == 0
    assert ramp.ratio_at_1s.isna().all()
    d = comparisons["ramp"].data
    assert {"t", "u", "x_log", "x_linear_thesis", "error_lugre_directional"} <= set(d.columns)
    with pytest.raises(ValueError):
        il.open_loop_validation("square")
    with pytest.raises(ValueError):
        il.open_loop_validation("ramp", {"bad": LuGre()})


def test_travel_asymmetry_fig_5_4(comparisons):
    asym = il.travel_asymmetry(comparisons["sine"])
    # The lab plant has higher friction for v > 0: it travels farther left (ratio ≈ 1.65);
    # the symmetric models stay within 2 % of 1 on this symmetric input, and the
    # per-direction model matches the log within 5 %.
    assert asym.loc["log", "left_over_right"] > 1.3
    assert asym.loc["lugre_symmetric", "left_over_right"] == pytest.approx(1.0, abs=0.02)
    assert asym.loc["lugre_directional", "left_over_right"] == pytest.approx(
        asym.loc["log", "left_over_right"], rel=0.05)


def test_emps_study_without_data(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("FRICTIONLIB_EMPS_DIR", str(tmp_path))
    assert il.emps_study() is None
    out = capsys.readouterr().out
    assert "not available" in out and "FRICTIONLIB_EMPS_DIR" in out and "download" in out


def test_emps_study_with_data(emps_dir):
    study = il.emps_study()
    assert isinstance(study, il.EmpsStudy)
    assert list(study.table.loc["symmetric"].index) == ["M", "Fv", "Fc", "offset"]
    assert len(study.table.loc["asymmetric"]) == 5
    s = study.summary
    # The recipe fits the estimation data to a few per cent (4.0 % and 3.1 % here) and
    # predicts the pulse file to ≈ 6 %; 10 % bounds both without pinning the values.
    assert (s["relative residual (estimation) [%]"] < 10).all()
    assert (s["relative error (pulse file) [%]"] < 10).all()
    assert isinstance(study.validation["asymmetric"], idf.IdimPrediction)
    sens = il.emps_cutoff_sensitivity(study, cutoffs=(50.0, 150.0))
    # The mass hardly depends on the cut-off well above the loop bandwidth (0.02 % here; 1 %
    # would already flag a recipe problem).
    assert np.ptp(sens["M"]) < 0.01 * sens["M"].mean()
    assert isinstance(sens, pd.DataFrame)
    with pytest.raises(ValueError):
        il.emps_cutoff_sensitivity(None)


def test_bristle_sensitivity_is_small(glides, step):
    base = il.identified_models(glides, step)["lugre_directional"]
    table = il.bristle_sensitivity("ramp", (0.5e5, 2e5), (442.6, 495.0), base=base)
    assert table.shape == (2, 2)
    # Thesis §5.3: minor variations of σ0, σ1 hardly change the open-loop response. Here
    # a factor 4 in σ0 moves the RMS error by ≈ 0.2 mm on a ramp of ≈ 0.12 m travel;
    # 2 mm (< 2 % of the travel) is the bound.
    assert np.ptp(table.to_numpy()) < 2.0
    with pytest.raises(ValueError):
        il.bristle_sensitivity(base=(idf.LinearViscous(5.5), None))
