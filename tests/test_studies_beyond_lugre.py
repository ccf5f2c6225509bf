"""Tests of frictionlib.studies.beyond_lugre, the experiments of notebook 04."""

import math
import re

import numpy as np
import pandas as pd
import pytest

from frictionlib import text as text_lib
from frictionlib.params import GMS, ElastoPlastic, LuGre
from frictionlib.studies import beyond_lugre as bl


def test_compared_models_share_the_numbers():
    m = bl.compared_models()
    assert list(m) == ["LuGre", "elasto-plastic", "GMS"]
    assert m["elasto-plastic"].lugre == m["LuGre"] == LuGre()
    assert m["GMS"] == GMS.from_lugre(LuGre())
    classic = bl.compared_models(LuGre.canudas1995(), z_ba=4e-6, n_blocks=3)
    assert classic["elasto-plastic"].z_ba == 4e-6 and classic["GMS"].n_blocks == 3
    with pytest.raises(ValueError, match="not a LuGre"):
        bl.compared_models(GMS())


def test_drift_force():
    f = bl.drift_force(0.5, 0.4, 2.0)
    assert f(0.0) == 0.0
    assert f(0.125) == pytest.approx(0.125 + 0.4, rel=1e-12)     # bias half ramped in, crest
    assert f(1.0) == pytest.approx(0.5, abs=1e-12)
    with pytest.raises(ValueError, match="frequency"):
        bl.drift_force(frequency=0.0)
    with pytest.raises(ValueError, match="amplitude"):
        bl.drift_force(amplitude=-0.1)


@pytest.fixture(scope="module")
def drift():
    return bl.presliding_drift(cycles=6)


def test_presliding_drift_lugre_drifts_the_others_do_not(drift):
    # 0.5 ± 0.4 N, below the elasto-plastic limit σ0 z_ba = 1 N: LuGre creeps ≈ 4.1 µm per
    # period; the elasto-plastic model is elastic (exact linear steps) and GMS repeats its
    # blocks' cycle, both to rounding (measured < 1e-19 m; band a femtometre).
    t = drift["table"].set_index("model")
    assert t.loc["LuGre", "drift_per_cycle_m"] == pytest.approx(4.1e-6, rel=0.05)
    assert abs(t.loc["elasto-plastic", "drift_per_cycle_m"]) < 1e-15
    assert abs(t.loc["GMS", "drift_per_cycle_m"]) < 1e-15
    assert t["F_max_N"].max() == pytest.approx(0.9, abs=1e-9)
    assert (t["max_abs_z_m"] < ElastoPlastic().z_ba).all()


def test_presliding_drift_record(drift):
    d = drift["data"]
    assert set(d["model"]) == {"LuGre", "elasto-plastic", "GMS"}
    assert list(d.columns) == ["model", "t", "F_applied", "x", "F"]
    one = d[d.model == "GMS"]
    assert len(one) == 6 * 200 + 1 and one["t"].iloc[-1] == pytest.approx(6.0)


def test_drift_sentences_say_who_drifts(drift):
    lines = dict(zip(drift["table"].model, bl.drift_sentences(drift["table"])))
    assert lines["LuGre"].startswith("LuGre: drifts +4.")           # ≈ 4.1 µm per period
    for name in ("elasto-plastic", "GMS"):
        assert "does not drift (|change per period| = " in lines[name], lines[name]
        assert ", rounding); largest applied force 0.90 N" in lines[name]
    # backwards and to rounding: true minus signs, in the mantissa and in the exponent
    t = drift["table"].assign(drift_per_cycle_m=[-2e-6, 3e-20, 0.0])
    back, tiny, zero = bl.drift_sentences(t)
    assert "drifts −2.00 µm per period" in back and "= 3.0e−20 m, rounding" in tiny
    assert "= 0.0e+00 m" in zero
    assert not re.search(r"-\d", back + tiny + zero)


def test_presliding_drift_validation():
    with pytest.raises(ValueError, match="cycles"):
        bl.presliding_drift(cycles=2, settle=2)
    with pytest.raises(ValueError, match="whole number"):
        bl.presliding_drift(frequency=3.0, sample_rate=200.0)
    with pytest.raises(ValueError, match="is not one of"):
        bl.presliding_drift(models={"bad": "LuGre"})


def test_imposed_path_hits_its_knots():
    knots = [0.0, 2e-6, -1e-6, 1e-6]
    path = bl.imposed_path(LuGre(), knots, resolution=1e-7)
    at = path[path.knot >= 0]
    np.testing.assert_allclose(at["x"], knots, atol=1e-18)
    assert list(at["knot"]) == [0, 1, 2, 3]
    assert (np.sign(path["v"].iloc[1:]) == np.sign(np.diff(path["x"]))).all()
    with pytest.raises(ValueError, match="two knots"):
        bl.imposed_path(LuGre(), [0.0])
    with pytest.raises(ValueError, match="not a friction model"):
        bl.imposed_path("LuGre", knots)


def test_inner_loop_knots_validation():
    with pytest.raises(ValueError, match="-1 < a < b < 1"):
        bl.inner_loop_knots(1e-5, (0.6, 0.2))


def test_inner_loops_close_for_gms_not_for_lugre():
    # GMS: return-point memory, gaps are rounding (≈ 1e-17 N). LuGre: 60 mN and 13 mN at the
    # two turning points with the default 20 µm path (bands: ten times below those).
    r = bl.inner_loops()
    t = r["table"].set_index("model")
    assert t.loc["GMS", "closes"] == "closes"
    assert max(abs(t.loc["GMS", "gap_down_N"]), abs(t.loc["GMS", "major_gap_N"])) < 1e-12
    assert t.loc["LuGre", "closes"] == "does not close"
    assert abs(t.loc["LuGre", "gap_down_N"]) > 6e-3 and abs(t.loc["LuGre", "gap_up_N"]) > 1e-3
    # The single-state elasto-plastic model closes a loop that stays elastic (the one on the
    # way down) but not one that reaches |z| > z_ba (the way up goes to −12 µm − …).
    assert abs(t.loc["elasto-plastic", "gap_down_N"]) < 1e-12
    assert abs(t.loc["elasto-plastic", "gap_up_N"]) > 1e-6
    # … because the first stays inside |z| ≤ z_ba (9.5 µm) and the second does not (10.4 µm).
    z_ba = ElastoPlastic().z_ba
    assert t.loc["elasto-plastic", "max_abs_z_down_m"] < z_ba < \
        t.loc["elasto-plastic", "max_abs_z_up_m"]
    assert (t.loc["elasto-plastic", ["closes_down", "closes_up"]] ==
            ["closes", "does not close"]).all()
    assert set(r["data"]["model"]) == set(t.index)
    sentences = bl.closure_sentences(r["table"])
    assert sentences[2].startswith("GMS: both inner loops close")
    assert sentences[0].startswith("LuGre: neither inner loop closes")
    assert not any("-0.000" in s for s in sentences)


def test_cycle_energy_of_one_maxwell_element_is_analytic():
    # Elastic-perfectly-plastic element (k, F_y): ∮F dx = 4 F_y (X − F_y/k). The damping σ1 v
    # at 1 µm/s adds σ1 v · 4X = 0.08 µJ on 159 µJ (band 0.1 %).
    one = GMS(stiffness=(1e5,), alpha=(1.0,))
    for X in (30e-6, 60e-6):
        expected = 4 * 2.15 * (X - 2.15 / 1e5)
        assert bl.cycle_energy(one, X) == pytest.approx(expected, rel=1e-3)
    assert bl.cycle_energy(one, 1e-5) == pytest.approx(0.0, abs=1e-7)   # elastic: no loop
    assert bl.cycle_energy(LuGre(), 30e-6) > 0
    with pytest.raises(ValueError, match="cycles"):
        bl.cycle_energy(one, 1e-5, cycles=0)


@pytest.fixture(scope="module")
def study():
    return bl.controllers_on_gms(phases=(0.5,), tasks=("1 cm step",))


def test_controllers_on_gms_table(study):
    t = study.table
    assert not study.interrupted
    assert set(t["plant"]) == {"LuGre", "GMS"} and set(t["controller"]) == set(bl.CONTROLLERS)
    assert len(t) == 6 and (t["unit"] == "%").all()
    # PD leaves about half of the 1 cm step on both plants (kp e < F_S for e < 5.4 mm);
    # the new controller a few % at most.
    pd_err = t[t.controller == "PD"].set_index("plant")["error"]
    assert (pd_err > 40).all() and (pd_err < 60).all()
    assert (t[t.controller == "new"]["error"] < 5).all()


def test_advantage_table_and_report(study):
    adv = bl.advantage_table(study)
    assert list(adv["controller"]) == ["C-O-A-L", "new"]
    row = adv.set_index("controller").loc["new"]
    assert row["adv_lugre"] == pytest.approx(row["pd_lugre"] - row["err_lugre"])
    assert row["surviving"] == pytest.approx(row["adv_other"] / row["adv_lugre"])
    report = bl.advantage_report(adv)
    text = report.to_string()
    assert "nan" not in text.lower() and "inf" not in text.lower()
    # the spread over phases is the library's sentence (frictionlib.text), from the table's
    # median, min and max
    assert report.set_index("controller").loc["new", "on LuGre"] == text_lib.range_text(
        row["err_lugre"], row["err_lugre_min"], row["err_lugre_max"], unit="%")
    sentences = bl.advantage_sentences(adv)
    assert len(sentences) == 2
    assert f"{row['pd_lugre']:.1f} %" in sentences[1] and f"{row['adv_other']:.1f}" in sentences[1]


def test_report_words_a_missing_advantage():
    t = pd.DataFrame([dict(task="1 cm step", controller=c, plant=p, phase=0.0, error=e,
                           unit="%", late_reversals=0)
                      for c, p, e in (("PD", "LuGre", 10.0), ("PD", "GMS", 10.0),
                                      ("new", "LuGre", 12.0), ("new", "GMS", 8.0))])
    adv = bl.advantage_table(t)
    assert math.isnan(adv["surviving"].iloc[0])
    assert "no advantage on LuGre" in bl.advantage_report(adv)["surviving"].iloc[0]
    assert "no advantage on LuGre to begin with" in bl.advantage_sentences(adv)[0]
    # worse than PD on LuGre: a negative advantage, printed with a true minus sign
    report = bl.advantage_report(adv).iloc[0]
    assert report["advantage over PD"] == "−2.0 → 2.0 %"
    assert report["on LuGre"] == "12 %" and report["on GMS"] == "8 %"
    assert "from −2.0 to 2.0 %" in bl.advantage_sentences(adv)[0]


def test_report_prints_a_negative_range_and_share_with_true_minus_signs():
    adv = pd.DataFrame([dict(task="1 cm step", controller="new", unit="mm", pd_lugre=1.0,
                             pd_other=1.0, err_lugre=0.5, err_lugre_min=-0.25,
                             err_lugre_max=0.75, err_other=1.5, err_other_min=1.25,
                             err_other_max=2.0, adv_lugre=0.5, adv_other=-0.5,
                             surviving=-1.0)])
    row = bl.advantage_report(adv).iloc[0]
    assert row["on LuGre"] == "0.5 [−0.25 to 0.75] mm"
    assert row["advantage over PD"] == "0.50 → −0.50 mm" and row["surviving"] == "−100 %"
    assert "-" not in "".join(row.astype(str))


def test_controllers_on_gms_is_the_same_table_in_both_engines(study):
    # The default "auto" runs both plants in the compiled kernel; the readable loop gives the
    # same errors (the kernel is bit-identical on these runs; the band is rounding only).
    assert study.settings["engine"] == "auto"
    python = bl.controllers_on_gms(phases=(0.5,), tasks=("1 cm step",), engine="python")
    pd.testing.assert_frame_equal(study.table, python.table, check_exact=False, rtol=1e-12)


def test_controllers_on_gms_validation_and_interrupt():
    with pytest.raises(ValueError, match="task 'ramp'"):
        bl.controllers_on_gms(tasks=("ramp",))
    with pytest.raises(ValueError, match="must be a LuGre"):
        bl.controllers_on_gms(model=GMS())
    with pytest.raises(ValueError, match="no encoder phases"):
        bl.controllers_on_gms(phases={"1 cm step": ()}, tasks=("1 cm step",))
    with pytest.raises(ValueError, match="encoder phase"):
        bl.controllers_on_gms(phases=(1.0,))

    def stop(i, n, label):
        if i == 1:
            raise KeyboardInterrupt

    r = bl.controllers_on_gms(phases=(0.0,), tasks=("1 cm step",), controllers=("PD",),
                              progress=stop)
    assert r.interrupted and len(r.table) == 1
