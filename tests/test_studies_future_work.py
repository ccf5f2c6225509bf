"""Tests of frictionlib.studies.future_work (notebook 08: conclusions and future work).

Short runs (1.5–2 s, one encoder phase) so that the file stays within a few seconds.
"""

import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import DirectionalLuGre, LuGre, labdata
from frictionlib.controllers import COAL, PD, DynamicFeedback
from frictionlib.studies import future_work as fw


def test_controllers_are_the_thesis_settings():
    assert list(fw.CONTROLLERS) == ["PD", "COAL", "DF"]          # the registry's keys
    pd_, coal, new = (fw.CONTROLLERS[k] for k in ("PD", "COAL", "DF"))
    assert [c.name for c in (pd_, coal, new)] == ["PD", "COAL", "DF"]
    assert (pd_.sample_rate, pd_.velocity_every, pd_.filter_a) == (250.0, 1, None)
    assert (coal.sample_rate, coal.velocity_every, coal.filter_a) == (3000.0, 10, 80.0)
    assert (new.sample_rate, new.velocity_every, new.filter_a) == (5000.0, 25, 60.0)
    assert isinstance(pd_.make(None), PD) and pd_.make(None).k1 == pytest.approx(400.0)
    c = coal.make(None)
    assert isinstance(c, COAL) and (c.k1, c.k2, c.k) == (350.0, 450.0, 1e-3)
    d = new.make(LuGre().scaled(2))
    assert isinstance(d, DynamicFeedback) and d.friction == LuGre().scaled(2)
    assert new.sensing(0.25).encoder_phase == 0.25


def test_mismatch_sweep_batch_equals_single_runs_and_pd_obeys_the_static_band():
    kw = dict(scales=(0.8, 1.2), controllers=("PD",), duration=1.5, phases=(0.5,))
    calls = []
    batch = fw.mismatch_sweep(method="batch", progress=lambda i, n, s: calls.append((i, n)), **kw)
    single = fw.mismatch_sweep(method="single", **kw)
    assert calls == [(0, 1), (1, 1)]                       # per group, then "done"
    assert not batch.interrupted and batch.completed == ["PD"]
    # The batch evaluates the same arithmetic on arrays: equal to rounding (1e-9 m).
    np.testing.assert_allclose(batch.table["ss_error_m"], single.table["ss_error_m"], atol=1e-9)
    k1 = 400.0                                             # PD −10±10i, eq. (6.2)
    res = 2 * math.pi * 0.026 / 3600
    for row in batch.table.itertuples():
        # A PD stops where k1|e| ≤ the static friction s·Fs (Property 1); one count for the
        # encoder (quantised measurement).
        assert abs(row.ss_error_m) <= row.scale * LuGre().Fs / k1 + res
        assert row.ss_error_m < 0                          # short of the target
    s = batch.summary()
    assert list(s["scale"]) == [0.8, 1.2] and set(s["controller"]) == {"PD"}
    # More friction, more error.
    assert s["ss_error_pct"].iloc[1] < s["ss_error_pct"].iloc[0]


def test_mismatch_sweep_interrupt_returns_the_finished_groups():
    def progress(i, n, label):
        if i == 1:
            raise KeyboardInterrupt
    sweep = fw.mismatch_sweep(scales=(1.0,), controllers=("PD", "C-O-A-L"), duration=1.5,
                              method="single", progress=progress)
    assert sweep.interrupted and sweep.completed == ["PD"]
    assert set(sweep.table["controller"]) == {"PD"} and len(sweep.table) == 1
    empty = fw.MismatchSweep(pd.DataFrame(columns=sweep.table.columns))
    assert empty.summary().empty


@pytest.mark.parametrize("kwargs", [dict(scales=(0.0,)), dict(scales=()),
                                    dict(controllers=("MPC",)), dict(controllers=("LQR",)),
                                    dict(controllers=()),
                                    dict(step=0.0), dict(duration=1.0), dict(phases=(1.0,)),
                                    dict(phases=()), dict(method="fast")])
def test_mismatch_sweep_rejects_bad_input(kwargs):
    with pytest.raises(ValueError):
        fw.mismatch_sweep(**kwargs)


def test_matching_scales_uses_the_reproduction_agreement_rule():
    summary = pd.DataFrame(dict(controller=["DF"] * 4 + ["PD"], scale=[0.7, 0.8, 1.0, 1.2, 0.8],
                                ss_error_pct=[-16.0, 11.6, 1.0, -7.4, 10.0]))
    # |e| within max(2 pp, 25 % of 10 %) = 2.5 pp of 10 %: 11.6 and 7.5 agree, 7.4 does not.
    assert fw.matching_scales(summary) == [(0.8, 11.6)]
    summary.loc[3, "ss_error_pct"] = -7.5
    assert fw.matching_scales(summary) == [(0.8, 11.6), (1.2, -7.5)]
    assert fw.matching_scales(summary, "new controller") == fw.matching_scales(summary, "DF")


def test_mismatch_run_uses_the_controller_settings():
    r = fw.mismatch_run("new", 1.0, duration=1.5)
    assert r.settings["sample_rate"] == 5000.0
    assert r.settings["plant_friction"] == LuGre()
    with pytest.raises(ValueError):
        fw.mismatch_run("new", -1.0)


def test_plants_and_glide_models():
    lab = labdata.shipped_plant().friction
    assert isinstance(lab, DirectionalLuGre)
    assert lab.positive.Fc == 2.3 and lab.negative.Fc == 1.8      # lab_truth.json
    asym = fw.asymmetric_plant(0.15, 0.15)
    assert asym.positive.Fc == pytest.approx(2.3) and asym.negative.Fc == pytest.approx(1.7)
    assert asym.positive.sigma0 == asym.negative.sigma0 == LuGre().sigma0
    models = fw.glide_models()
    d, s = models["directional"], models["symmetric"]
    # 20 noisy glides per direction: the per-direction fit recovers F_C to 0.05 N (the fit's
    # standard errors are ~0.01 N), the symmetric one lies between the two directions.
    assert d.positive.Fc == pytest.approx(2.3, abs=0.05)
    assert d.negative.Fc == pytest.approx(1.8, abs=0.05)
    assert 1.8 < s.Fc < 2.3
    with pytest.raises(ValueError):
        fw.asymmetric_plant(plus=-1.0)


def test_directional_model_removes_the_direction_dependent_error():
    plant = fw.asymmetric_plant()
    table = fw.directional_experiment(plant=plant, models={"symmetric": LuGre(),
                                                           "directional": plant},
                                      steps=(0.01, -0.01), duration=2.0, phases=(0.5,),
                                      sine_duration=0)
    ideal = table[table["sensing"] == "ideal"].set_index(["model", "reference"])["ss_error_pct"]
    # Exact directional model under ideal sensing: at rest on target to 0.01 % (integration
    # error only). The symmetric model under-compensates +15 % friction moving forward (short
    # of +1 cm) and over-compensates −15 % moving back (past −1 cm): > 1 % either way.
    assert abs(ideal["directional", "step +1 cm"]) < 0.01
    assert abs(ideal["directional", "step -1 cm"]) < 0.01
    assert ideal["symmetric", "step +1 cm"] < -1.0
    assert ideal["symmetric", "step -1 cm"] > 1.0
    with pytest.raises(ValueError):
        fw.directional_experiment(steps=(0.0,))
    with pytest.raises(ValueError):
        fw.directional_experiment(models={})


def test_cutoff_p_dt():
    # p(0.1 m/s) = 0.1/(Fc/σ0) = 5 000 1/s (ERRATA "consistent facts").
    assert fw.cutoff_p_dt(5000) == pytest.approx(1.0, rel=1e-9)
    assert fw.cutoff_p_dt(2500) == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ValueError):
        fw.cutoff_p_dt(0)


def test_exact_update_tracks_at_1_khz_where_euler_fails():
    t = fw.integrator_vs_rate(rates=(1000.0,), sensings=("ideal",), duration=1.5)
    euler, exact = (t[t["integrator"] == k].iloc[0] for k in ("euler", "exact"))
    assert not euler["euler_stable"] and euler["p_dt"] == pytest.approx(5.0)
    # Ideal sensing: the exact update stays within the bound |ẑ| ≤ Fs/σ0 (+1 % for the
    # steady-state shortcut above the cut-off) and tracks to 0.2 mm; Euler at p·δt = 5
    # blows ẑ up by orders of magnitude and the error by > 10×.
    assert exact["z_hat_max_m"] <= LuGre().z_max * 1.01
    assert exact["max_error_m"] < 2e-4
    assert euler["z_hat_max_m"] > 1e3 * LuGre().z_max
    assert euler["max_error_m"] > 10 * exact["max_error_m"]
    with pytest.raises(ValueError):
        fw.integrator_vs_rate(integrators=("rk4",))
    with pytest.raises(ValueError):
        fw.integrator_vs_rate(sensings=("perfect",))


def test_integrator_pair_and_divergence_is_reported():
    out = fw.integrator_pair(5000.0, duration=0.6)
    assert set(out) == {"euler", "exact"}
    for r, row in out.values():
        assert r is not None and not row["diverged"]
    with pytest.raises(ValueError):
        fw.integrator_pair(1000.0, sensing="perfect")


def test_raw_velocity_makes_the_voltage_noisy():
    t = fw.velocity_variants({"raw": (1, None), "both": (25, 60.0)}, phases=(0.5,),
                             duration=1.5, step=None).set_index("variant")
    # The raw estimate jumps in quanta of 45 µm × 5 kHz = 0.23 m/s: Δu noise > 10× that of
    # decimation plus filter (measured: ≈ 8 V versus ≈ 0.04 V).
    assert t.loc["raw", "du_rms_V"] > 10 * t.loc["both", "du_rms_V"]
    assert "step_ss_error_pct" not in t.columns
    with pytest.raises(ValueError):
        fw.velocity_variants({})


def test_reproduction_subset_explains_a_difference_from_a_run():
    table = fw.reproduction_subset(ids=("pd_10_10cm",), phases=(0.5,))
    row = table.set_index("id").loc["pd_10_10cm"]
    assert row["verdict"] == "differs"
    assert "model mismatch" in row["why"]                  # the probe ran (not quick mode)
    assert list(fw.disagreements(table)["id"][:1]) == ["pd_10_10cm"]
    with pytest.raises(ValueError):
        fw.disagreements(pd.DataFrame({"a": [1]}))


def test_lowest_rate_needs_a_small_error_and_a_physical_observer():
    zmax = LuGre().z_max
    rows = []
    for rate, integ, err, zh in [(5000.0, "euler", 1.0, zmax), (2000.0, "euler", 1.1, 1e3),
                                 (3000.0, "euler", 1.2, zmax), (1000.0, "exact", 1.2, zmax),
                                 (2000.0, "exact", 2.0, zmax), (5000.0, "exact", 1.0, zmax)]:
        rows.append(dict(sensing="ideal", rate=rate, integrator=integ, phase=None,
                         max_error_m=err, z_hat_max_m=zh, diverged=False))
    t = pd.DataFrame(rows)
    # Euler at 2 kHz has a small error but ẑ far beyond Fs/σ0: not acceptable.
    assert fw.lowest_rate(t, "ideal", "euler") == 3000.0
    assert fw.lowest_rate(t, "ideal", "exact") == 1000.0
    assert math.isnan(fw.lowest_rate(t, "ideal", "exact", tolerance=0.5))
    with pytest.raises(ValueError):
        fw.lowest_rate(t, "quantised", "exact")
    summary = fw.integrator_summary(t)
    assert summary.loc[("ideal", 5000.0), "exact"] == 1.0
