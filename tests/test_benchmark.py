"""Tests of frictionlib.benchmark (issue 24): the rule, the metrics, identified models, tuning
apart from evaluation, fronts and verdicts, the search, the tables, the cache, the command line.

The benchmark's own configuration takes minutes; these tests run a tiny one (:data:`TINY`: one
task, one contender per class, two rigs, a 3 + 1 search on two scenarios, three evaluation
scenarios) that passes through every code path, and check the numbers against oracles written
here (synthetic records, the rule's formulas, hand-made fronts).
"""

import argparse
import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import Cart, LuGre, Sensing, SimulationResult
from frictionlib import benchmark as bm
from frictionlib.benchmark import report, runner, tuning
from frictionlib.benchmark.tasks import _window_mask as window_mask
from frictionlib.controllers import (
    ADRC,
    COAL,
    LQI,
    PD,
    AntiWindupPID,
    DynamicFeedback,
    FeedforwardPD,
)
from frictionlib.design import lqr_gains
from frictionlib.studies import compensators as cs

POLE = -10 + 10j
TINY = bm.BenchmarkConfig(tasks=("step_1cm",), contenders=("pd", "ff_coulomb_estimated", "coal"),
                          conditions=("none", "delay"), models=("identified", "x1.2"),
                          bandwidths=(1.0,), budget=4, tuning=2, evaluation=3, evaluated=3,
                          bootstrap=100)


@pytest.fixture(scope="module")
def tiny(benchmark_cache_dir):
    return bm.run(TINY)


# -- the tuning rule and the same feed-forward for all ------------------------------------------

def test_every_rule_tuned_linear_part_has_the_same_poles():
    m, beta = 2.0, 4.6
    for key in bm.CONTENDERS:
        c = bm.build(key, POLE)
        if isinstance(c, AntiWindupPID):
            roots = np.roots([m, beta + c.kd, c.kp, c.ki])
            extra = [-10.0]
        elif isinstance(c, (ADRC, COAL)):
            roots, extra = np.roots([m, c.k2, c.k1]), []
        elif isinstance(c, DynamicFeedback):
            roots, extra = np.roots([m, -c.beta, -c.alpha]), []
        elif isinstance(c, LQI):  # F̂ cancels the friction; the optimum of its weights
            roots, extra = np.roots([m, c.k2, c.k1, c.ki]), [-10.0]
        else:
            assert isinstance(c, (PD, FeedforwardPD))
            roots, extra = np.roots([m, beta + c.k2, c.k1]), []
        order = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
        # 1e-9: the gains are closed-form; only rounding separates the roots from the poles
        np.testing.assert_allclose(sorted(roots, key=order),
                                   sorted([POLE, POLE.conjugate(), *extra], key=order),
                                   atol=1e-9)


def test_every_reference_follower_feeds_forward_the_models_mass():
    # issue 24, item 5: PD and PID get m ẍ_d like the feed-forward PDs, C-O-A-L and the new
    # controller (whose laws have it); ADRC's ẍ_d/b0 is m ẍ_d/K.
    model = bm.ControllerModel(LuGre(), Cart(m=2.3), 4.6, "identified")
    assert bm.build("pd", POLE, model=model).feedforward_mass == 2.3
    assert bm.build("pid", POLE, model=model).feedforward_mass == 2.3
    # the others take m from the model's cart: FeedforwardPD's m ẍ_d, ADRC's b0 = K/m
    for key in ("ff_coulomb_desired", "ff_stribeck_estimated", "adrc", "coal", "df", "lqi"):
        assert bm.build(key, POLE, model=model).cart.m == 2.3, key


def test_lqi_gains_come_from_its_stated_weights():
    # issue 26 item 3: the LQI contender's gains are lqr_gains of its stated weights
    model = bm.ControllerModel(LuGre(Fc=2.2, Fs=2.4), Cart(m=2.3), 4.6, "identified")
    for bandwidth, rho in ((1.0, 1.0), (2.0, 16.0), (1.0, 1 / 16)):
        c = bm.build("lqi", POLE, bandwidth=bandwidth, knob=rho, model=model)
        g = lqr_gains(*bm.contenders.lqi_weights(POLE * bandwidth, rho, 2.3), m=2.3)
        assert (c.k1, c.k2, c.ki) == (g.k1, g.k2, g.ki)
        assert c.friction is model.friction and c.cart is model.cart
        # the optimum is stable: the compensated cart m s³ + k2 s² + k1 s + ki
        assert np.roots([2.3, c.k2, c.k1, c.ki]).real.max() < 0
    # ρ = 1 places the PID rule's poles: the PID's gains with β folded into k2 (F̂ cancels
    # the viscous force the PID's rule leaves to β); 1e-9: the Riccati solution's rounding
    pid, lqi = bm.build("pid", POLE), bm.build("lqi", POLE)
    assert (lqi.k1, lqi.ki) == pytest.approx((pid.kp, pid.ki), rel=1e-9)
    assert lqi.k2 == pytest.approx(pid.kd + LuGre().sigma2, rel=1e-9)
    Q, _ = bm.contenders.lqi_weights(POLE, 1.0, 2.0)
    assert Q[0, 0] == pytest.approx((2.0 * abs(POLE) ** 2) ** 2, rel=1e-12)  # the rule's q_e
    with pytest.raises(ValueError, match="integral weight ratio must be > 0"):
        bm.contenders.lqi_weights(POLE, 0.0, 2.0)
    with pytest.raises(ValueError, match="damped at least"):
        bm.contenders.lqi_weights(-10 + 20j, 1.0, 2.0)   # ζ = 0.447
    with pytest.raises(ValueError, match="outside its bounds"):
        bm.build("lqi", POLE, knob=0.0)


def test_knob_grids_contain_the_rule_and_the_damping_knob_keeps_the_frequency():
    for c in bm.CONTENDERS.values():
        assert c.knob_rule in c.knob_grid and len(c.knob_grid) == 3
    p = bm.contenders._pole_with_damping(POLE, 1.0)
    assert p == pytest.approx(-abs(POLE))
    # eq. (6.2): k1 = m |c p|² = 2 · 800 at c = 2 (closed form: only rounding)
    assert bm.build("pd", POLE, bandwidth=2.0).k1 == pytest.approx(1600.0, rel=1e-12)


def test_sensing_every_5_ms_at_every_rate():
    for rate, every in ((250.0, 1), (1000.0, 5), (3000.0, 15), (5000.0, 25)):
        s = bm.sensing_for(rate, 0.25)
        assert (s.velocity_every, s.filter_a, s.encoder_phase) == (every, 60.0, 0.25)


@pytest.mark.parametrize("kwargs,match", [
    (dict(pole=1 + 1j), "real part"),
    (dict(tasks=("step_2cm",)), "step_1cm, step_10cm, sine, ramp, composite"),
    (dict(contenders=("lqr",)), "pd, pid"),
    (dict(conditions=("delay", "none")), "start with 'none'"),
    (dict(models=("true",)), "start with 'identified'"),
    (dict(conditions=("none", "cold")), "none, delay, compliance, ripple, faults"),
    (dict(bandwidths=(2.0, 4.0)), "contain 1.0"),
    (dict(budget=3), "budget"),
    (dict(budget=65), "at most 64"),
    (dict(evaluation=0), "empty distribution"),
    (dict(tuning=1), "tuning"),
    (dict(bootstrap=10), "bootstrap"),
    (dict(evaluated=1), "evaluated"),
])
def test_config_validation_names_the_choices(kwargs, match):
    with pytest.raises(ValueError, match=match):
        bm.BenchmarkConfig(**kwargs)


def test_build_and_config_named_reject_what_they_do_not_know():
    with pytest.raises(ValueError, match="expected one of pd, pid"):
        bm.build("lqr", POLE)
    with pytest.raises(ValueError, match="bandwidth"):
        bm.build("pd", POLE, bandwidth=0.0)
    with pytest.raises(ValueError, match="outside its bounds"):
        bm.build("pd", POLE, knob=1.5)  # a damping ratio above 1
    with pytest.raises(ValueError, match="standard, quick"):
        bm.config_named("huge")


# -- tuning apart from evaluation -----------------------------------------------------------------

def test_tuning_and_evaluation_scenarios_never_share_a_phase_or_a_plant():
    cfg = bm.STANDARD
    tune, ev = cfg.phases("tuning"), cfg.phases("evaluation")
    assert len(tune) == cfg.tuning and len(ev) == cfg.evaluation and not set(tune) & set(ev)
    st, se = bm.scenarios(cfg, "tuning"), bm.scenarios(cfg, "evaluation")
    assert {s.plant.friction.Fc for s in st}.isdisjoint({s.plant.friction.Fc for s in se})
    # every rig's scenario i is the same draw of friction and mass, with the rig's effect on
    d = bm.scenarios(cfg, "evaluation", "delay")
    assert [s.plant.friction.Fc for s in d] == [s.plant.friction.Fc for s in se]
    assert all(3e-4 <= s.plant.rig.delay <= 1e-3 for s in d)
    with pytest.raises(ValueError, match="tuning, evaluation"):
        cfg.phases("both")


def test_the_search_sees_only_tuning_runs_and_the_verdicts_only_evaluation_runs(tiny):
    assert set(tiny.tuning["sample"]) == {"tuning"}
    assert set(tiny.evaluation["sample"]) == {"evaluation"}
    assert set(tiny.tuning.phase).isdisjoint(set(tiny.evaluation.phase))
    assert set(tiny.tuning.condition) == {"none"} and set(tiny.tuning.model) == {"identified"}
    # every rig ran, the model-free PD with the identified model only
    ev = tiny.evaluation
    assert set(ev.condition) == {"none", "delay"}
    assert set(ev[ev.contender == "pd"].model) == {"identified"}
    assert set(ev[(ev.contender == "coal") & (ev.condition == "none")].model) == \
        {"identified", "x1.2"}


def test_identification_comes_from_the_stated_records(tiny):
    ident = tiny.identified["none"]
    table = bm.identification_table(tiny)
    assert list(table.parameter)[:1] == ["m [kg]"] and "95 % interval" in table
    # a noise-free rig: F_C and σ2 of the fit within 2 % of the truth (the records' encoder
    # quantisation alone leaves errors of that order, ERRATA facts of chapter 5)
    assert ident.friction.Fc == pytest.approx(LuGre().Fc, rel=0.02)
    assert ident.friction.sigma2 == pytest.approx(LuGre().sigma2, rel=0.02)
    records = bm.identification_records()
    assert [r.name for r in records] == list(bm.RECORD_DESIGN)
    assert all(r.resolution == Sensing().resolution for r in records)


# -- metrics on synthetic records -----------------------------------------------------------------

def _synthetic(t, x, x_d, v_d, u, v=None):
    data = pd.DataFrame({"t": t, "x": x, "v": np.zeros_like(t) if v is None else v,
                         "x_d": x_d, "v_d": v_d, "u": u, "u_cmd": u})
    return SimulationResult(data, {"cart": Cart(), "sensing": Sensing()})


def test_regulation_metrics_on_a_known_record():
    t = np.arange(0, 3.0, 1e-3)
    x_d = np.full_like(t, 0.01)
    # arrives at 0.5 s, then sits 0.2 mm short for good: 2 % of the step, inside ±5 %.
    x = np.where(t < 0.5, 0.02 * t, 0.0098)
    u = np.where(t < 0.5, 24.0, 1.0)
    m = bm.task_metrics(_synthetic(t, x, x_d, 0 * t, u), bm.TASKS["step_1cm"])
    assert m["ss_error"] == pytest.approx(2.0)
    assert m["ss_error_signed"] == pytest.approx(-2.0)
    assert m["settling_time"] == pytest.approx(0.475, abs=2e-3)  # |e| ≤ 0.5 mm from x = 9.5 mm
    assert m["late_reversals"] == 0 and m["noise"] == 0.0
    assert m["saturation"] == pytest.approx(0.5 / 3.0, abs=1e-3)
    assert math.isnan(m["rms_error"]) and math.isnan(m["reversal_error"])


def test_regulation_metrics_equal_the_metrics_modules_on_real_runs():
    # task_metrics computes them from the record's arrays once; on the same runs every value
    # must be frictionlib.metrics' own, bit for bit (no tolerance: the same arithmetic)
    from frictionlib import metrics, simulate_batch
    for key in ("step_1cm", "step_10cm"):
        task = bm.TASKS[key]
        # PDs stuck short and settling, C-O-A-L, and an LQI at ×2 that hunts (late reversals)
        ctrls = [bm.build("pd", POLE, 0.25), bm.build("pd", POLE), bm.build("pd", POLE, 4.0),
                 bm.build("coal", POLE, knob=1e-2), bm.build("lqi", POLE, 2.0)]
        runs = simulate_batch(ctrls, task.reference, task.duration, 3000.0,
                              sensing=bm.sensing_for(3000.0, 0.3))
        for run in runs:
            got = bm.task_metrics(run, task)
            window = task.windows[0][1] - task.windows[0][0]
            settle = metrics.settling_time(run, band=0.05)
            want = {"ss_error_signed": metrics.steady_state_error(run, window)["percent"],
                    "settling_time": math.inf if math.isnan(settle) else settle,
                    "late_reversals": float(metrics.hunting(run)["late_reversals"]),
                    "ss_error": 100.0 * got["error"] / abs(metrics.step_size(run))}
            assert {k: got[k] for k in want} == want, (key, run.settings.get("controller"))
        assert {math.isinf(bm.task_metrics(r, task)["settling_time"]) for r in runs} == \
            {True, False}


def test_never_settling_is_infinite():
    t = np.arange(0, 3.0, 1e-3)
    m = bm.task_metrics(_synthetic(t, 0.0 * t, np.full_like(t, 0.01), 0 * t, 0 * t),
                        bm.TASKS["step_1cm"])
    assert m["settling_time"] == math.inf and m["ss_error"] == pytest.approx(100.0)


def test_tracking_metrics_and_reversal_error():
    task = bm.TASKS["sine"]
    t = np.arange(0, task.duration, 1e-3)
    x_d, v_d = 0.1 * np.sin(t), 0.1 * np.cos(t)
    # 1 mm of error everywhere, 3 mm in the 0.5 s after the reversal at π/2 only.
    bump = (t >= np.pi / 2) & (t < np.pi / 2 + 0.3)
    e = np.where(bump, 3e-3, 1e-3)
    u = np.where(np.arange(len(t)) % 2, 0.1, -0.1)  # Δu = ±0.2 V every sample
    m = bm.task_metrics(_synthetic(t, x_d + e, x_d, v_d, u, v=v_d), task)
    mask = t >= 1.0
    assert m["rms_error"] == pytest.approx(np.sqrt(np.mean(e[mask] ** 2)), rel=1e-12)
    assert m["peak_error"] == pytest.approx(3e-3)
    assert m["reversal_error"] == pytest.approx(3e-3)
    assert m["noise"] == pytest.approx(0.2, rel=1e-9)
    assert m["stuck_fraction"] == pytest.approx(0.0, abs=2e-3)  # v = v_d: it never sticks
    assert math.isnan(m["settling_time"])


def test_composite_windows_leave_out_the_jumps():
    task = bm.TASKS["composite"]
    for start, end in task.windows:
        for jump in (4.0, 8.0):
            assert not (start <= jump < end) or jump - start >= 0.5
    t = np.arange(0, task.duration, 1e-3)
    mask = window_mask(t, task.windows)
    assert not mask[(t >= 8.0) & (t < 8.5)].any() and not mask[t < 1.0].any()



# -- fronts and verdicts --------------------------------------------------------------------------

def test_pareto_mask():
    assert bm.pareto_mask([3.0, 2.0, 2.5, 1.0], [1.0, 2.0, 2.5, 4.0]).tolist() == \
        [True, True, False, True]
    assert bm.pareto_mask([1.0, math.nan], [1.0, 0.5]).tolist() == [True, False]


def _fake_result(errors_a, errors_b, cost_a, cost_b, n=6, seed=0):
    """A result whose evaluation runs hold contenders pd (a) and coal (b), one setting per
    (error, cost) pair, each the same in every scenario up to ±5 % noise (seeded)."""
    rng = np.random.default_rng(seed)
    rows = []
    for key, errs, costs in (("pd", errors_a, cost_a), ("coal", errors_b, cost_b)):
        for j, (e, c) in enumerate(zip(errs, costs)):
            for s in range(n):
                f = 1.0 + 0.05 * rng.uniform(-1, 1)
                rows.append(dict(contender=key, bandwidth=float(j + 1), knob=1e-3 if key ==
                                 "coal" else bm.CONTENDERS["pd"].knob_rule, sample="evaluation",
                                 condition="none", model="identified", task="sine",
                                 scenario=s, phase=s / n, error=e * f, noise=c, effort=1.0,
                                 status="ok"))
    runs = pd.DataFrame(rows).reindex(columns=list(bm.tasks._RUN_COLUMNS))
    runs["status"] = "ok"
    cfg = bm.BenchmarkConfig(tasks=("sine",), contenders=("pd", "coal"), conditions=("none",),
                             models=("identified",), bootstrap=200)
    return bm.BenchmarkResult(cfg, {}, tuning=None, evaluation=runs)


def test_a_front_below_the_other_everywhere_dominates():
    r = _fake_result([1e-3, 5e-4, 2e-4], [2e-3, 1e-3, 4e-4], [0.1, 0.2, 0.4], [0.1, 0.2, 0.4])
    c = bm.compare(r, "sine", "pd", "coal")
    assert c.winner == "pd" and c.share_a == 1.0 and c.share_b == 0.0
    # the geometric mean ratio is 1/2 by construction; ±5 % noise per run moves it little
    assert c.ratio == pytest.approx(0.5, rel=0.1) and c.ratio_low < c.ratio < c.ratio_high
    assert (c.low, c.high) == pytest.approx((0.1, 0.4))


def test_crossing_fronts_give_no_verdict():
    r = _fake_result([1e-3, 1e-4], [5e-4, 5e-4], [0.1, 0.4], [0.1, 0.4])
    c = bm.compare(r, "sine", "pd", "coal")
    assert c.winner is None and 0 < c.share_a < 1 and 0 < c.share_b < 1
    assert c.verdict.startswith("neither dominates")


def test_a_pareto_range_outside_the_searched_one_is_refused():
    r = _fake_result([1e-3, 5e-4], [2e-3, 1e-3], [0.1, 0.2], [0.1, 0.2])
    with pytest.raises(ValueError, match="outside the searched one"):
        bm.compare(r, "sine", "pd", "coal", cost_range=(0.01, 0.2))
    with pytest.raises(ValueError, match="expected one of sine"):
        bm.compare(r, "ramp", "pd", "coal")
    with pytest.raises(ValueError, match="neither a contender nor a class"):
        bm.compare(r, "sine", "pd", "lqr")
    with pytest.raises(ValueError, match="noise, effort"):
        bm.compare(r, "sine", "pd", "coal", axis="price")
    # a range inside: only its part where both fronts have points is compared
    c = bm.compare(r, "sine", "pd", "coal", cost_range=(0.15, 0.2))
    assert (c.low, c.high) == pytest.approx((0.15, 0.2)) and c.winner == "pd"


def test_both_at_the_one_count_floor_is_no_verdict():
    count = Sensing().resolution
    r = _fake_result([count / 2, count / 3], [count / 4, count / 5], [0.1, 0.2], [0.1, 0.2])
    c = bm.compare(r, "sine", "pd", "coal")
    assert c.winner is None and "one-count floor" in c.verdict


# -- the search -----------------------------------------------------------------------------------

def test_every_contender_spends_the_same_budget(tiny):
    log = tiny.log
    assert (log.groupby("contender").size() == TINY.budget).all()
    assert (log[log["round"] == 0].groupby("contender").size() == TINY.initial_grid).all()
    runs = tiny.tuning
    per = runs.groupby("contender")[["bandwidth", "knob"]].apply(
        lambda g: len(g.drop_duplicates()))
    assert (per == TINY.budget).all()


def test_lqi_runs_the_same_pipeline_and_changes_no_other_contenders_result(tiny):
    # issue 26 item 3: LQI is tuned like the others (the same budget on the tuning scenarios,
    # judged on the evaluation ones); adding it leaves PD's runs exactly as they were
    cfg = dataclasses.replace(TINY, contenders=("pd", "lqi"), conditions=("none",),
                              models=("identified",))
    res = bm.run(cfg)
    assert (res.log.groupby("contender").size() == cfg.budget).to_dict() == \
        {"lqi": True, "pd": True}
    ev = res.evaluation
    assert set(ev[ev.contender == "lqi"].phase) == set(cfg.phases("evaluation"))
    assert set(res.tuning[res.tuning.contender == "lqi"].phase) == set(cfg.phases("tuning"))
    for frame, old in ((res.tuning, tiny.tuning),
                       (ev, tiny.evaluation[tiny.evaluation.condition == "none"])):
        mine = frame[frame.contender == "pd"].reset_index(drop=True)
        pd.testing.assert_frame_equal(mine, old[old.contender == "pd"].reset_index(drop=True))
    label = bm.CONTENDERS["lqi"].label
    assert label in set(bm.front_table(res, "step_1cm").controller)
    assert label in set(bm.search_table(res).controller)
    assert bm.contender_classes(cfg.contenders)["LuGre observer"] == ("lqi",)


def test_a_new_contender_changes_the_cache_key():
    # the fingerprint (and so the cache file) names every contender of the configuration:
    # a cached result made before LQI joined is never read for the configuration with it
    without = dataclasses.replace(bm.QUICK, contenders=tuple(k for k in bm.QUICK.contenders
                                                             if k != "lqi"))
    assert "lqi" in bm.QUICK.contenders and "lqi" in bm.STANDARD.contenders
    assert bm.fingerprint(without) != bm.fingerprint(bm.QUICK)
    assert bm.cache_path(without) != bm.cache_path(bm.QUICK)
    assert "lqi" in runner._settings_document(bm.QUICK)["contenders"]


def _stats(rows):
    frame = pd.DataFrame(rows, columns=["bandwidth", "knob", "task", "error", "noise"])
    return frame.assign(contender="df")


def test_an_edge_optimum_is_refined_beyond_the_edge():
    c = bm.CONTENDERS["df"]
    rows = [(bw, k, "sine", 1.0 / bw, 0.1 * bw) for bw in (1.0, 2.0) for k in c.knob_grid]
    (bw, knob), why = tuning._proposal(_stats(rows), c, knob_matters=True)
    assert (bw, knob) == (4.0, 5.0) and "beyond the largest bandwidth" in why


def test_an_interior_optimum_is_refined_halfway():
    c = bm.CONTENDERS["pd"]
    rows = [(bw, k, "sine", abs(math.log(bw)) + 1.0 + k, 0.1 * bw)
            for bw in (0.5, 1.0, 2.0) for k in c.knob_grid]
    # knob matters and the best knob (0.5) is the grid's lowest: so first a knob step
    (bw, knob), why = tuning._proposal(_stats(rows), c, knob_matters=True)
    assert knob < c.knob_grid[0] and "below the smallest" in why
    # a knob without effect is never extended: then halfway towards the better neighbour
    (bw, knob), why = tuning._proposal(_stats(rows), c, knob_matters=False)
    assert bw in (math.sqrt(0.5), math.sqrt(2.0)) and "halfway" in why


def test_a_knob_without_effect_is_reported_as_such():
    cfg = bm.BenchmarkConfig(contenders=("pd", "df"), bandwidths=(1.0, 2.0))
    rows = []
    for key in ("pd", "df"):
        for bw in cfg.bandwidths:
            for k in bm.CONTENDERS[key].knob_grid:
                effect = 0.3 if key == "pd" else 0.001  # df's h moves nothing measurably
                rows.append(dict(contender=key, bandwidth=bw, knob=k, task="sine",
                                 error=1e-3 * (1 + effect * k / bm.CONTENDERS[key].knob_grid[2]),
                                 noise=0.1))
    eff = bm.knob_effects(pd.DataFrame(rows), cfg)
    assert eff[eff.contender == "pd"].measurable.all()
    assert not eff[eff.contender == "df"].measurable.any()
    assert "no measurable effect" in report._effect_text(eff, "df")


def test_evaluation_settings_keep_the_rule_and_the_most_accurate(tiny):
    settings = bm.evaluation_settings(tiny.tuning, TINY)
    stats = tiny.stats("tuning")
    for key in TINY.contenders:
        mine = {(b, k) for c, b, k in settings if c == key}
        assert (1.0, bm.CONTENDERS[key].knob_rule) in mine
        assert len(mine) <= max(TINY.evaluated, 1 + len(TINY.tasks))
        best = stats[stats.contender == key].dropna(subset=["error"]).sort_values(
            ["error", "noise"]).iloc[0]
        assert (best.bandwidth, best.knob) in mine


# -- tables and formatting ------------------------------------------------------------------------

def test_tables_print_sentences_not_sentinels(tiny):
    from frictionlib import text
    for title, table in bm.tables(tiny):
        assert len(table.columns), title
        for cell in table.astype(str).to_numpy().ravel():
            assert not text.sentinels(cell), (title, cell)


def test_in_out_compares_the_same_setting_in_and_out_of_sample(tiny):
    io = bm.in_out(tiny)
    ev = tiny.stats("evaluation")
    for r in io.itertuples():
        e = ev[(ev.contender == r.contender) & (ev.task == r.task) & (ev.bandwidth == r.bandwidth)
               & (ev.knob == r.knob) & (ev.condition == "none") & (ev.model == "identified")]
        assert float(e.error.iloc[0]) == r.out_of_sample
        assert r.ratio == pytest.approx(r.out_of_sample / r.in_sample)


def test_format_value_and_spread():
    assert bm.format_value(math.nan, "mm") == "—"
    assert bm.format_value(math.inf, "s", "why") == "never reached (why)"
    # one formatter for the library (frictionlib.text): a true minus sign, "—" for -inf
    assert bm.format_value(-0.002, "mm") == "−2 mm"
    assert bm.format_value(-math.inf, "s", "why") == "—"
    assert bm.format_spread([math.nan, math.nan], "mm") == "—"
    # the library's spread sentence (frictionlib.text.spread_text), as the thesis table says it
    assert bm.format_spread([math.inf, math.inf], "s", "why") == \
        "never reached in any of the 2 phases (why)"
    assert bm.format_spread([1.0, 2.0], "s", statuses=["ok", "diverged at t = 1 s"]) == \
        "1 s; diverged in 1 of 2 phases"
    assert bm.format_spread([math.nan], "s", statuses=["diverged at t = 1 s"]) == "diverged"
    assert bm.format_spread([math.nan] * 3, "s", statuses=["diverged at t = 1 s"] * 3) == \
        "diverged in all 3 phases"
    assert bm.format_spread([1.0, math.inf, math.inf], "s", "w") == \
        "1 s; never reached in 2 of 3 phases (w)"
    assert bm.format_spread([0.1, 0.2, 0.3], "%") == "20 [10–30] %"



# -- cache ------------------------------------------------------------------------------------

def test_cache_in_memory_and_on_disk(tiny, benchmark_cache_dir):
    again = bm.run(TINY)
    assert again.source == "memory cache"
    pd.testing.assert_frame_equal(again.evaluation, tiny.evaluation)
    path = bm.cache_path(TINY)
    assert path.parent == benchmark_cache_dir and path.is_file()
    runner._MEMORY.clear()
    loaded = bm.run(TINY)
    assert loaded.source.startswith("disk cache") and not loaded.interrupted
    pd.testing.assert_frame_equal(loaded.tuning, tiny.tuning)
    assert bm.load_result(path, bm.QUICK) is None  # another configuration's fingerprint


def test_fingerprint_follows_the_settings_only():
    same = bm.BenchmarkConfig(**dataclasses.asdict(TINY))
    assert bm.fingerprint(same) == bm.fingerprint(TINY)
    assert bm.fingerprint(dataclasses.replace(TINY, seed=1)) != bm.fingerprint(TINY)
    with pytest.raises(ValueError, match="BenchmarkConfig"):
        bm.fingerprint("quick")


def test_an_interrupted_run_is_partial_and_not_cached(benchmark_cache_dir):
    cfg = dataclasses.replace(TINY, bootstrap=101)  # not cached yet; same identification

    def stop(done, total, what):
        if done > 0:
            raise KeyboardInterrupt

    result = bm.run(cfg, progress=stop)
    assert result.identified and result.tuning is None  # stopped in the search's first batch
    assert result.interrupted and result.source.endswith("(interrupted)")
    assert not bm.cache_path(cfg).exists()


def test_the_executor_goes_to_simulate_batch_only_when_given(monkeypatch):
    seen = []

    def fake_batch(ctrls, *args, **kwargs):
        seen.append("executor" in kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(tuning, "simulate_batch", fake_batch)
    bm.run(TINY, cache=False)
    bm.run(TINY, cache=False, executor=object())
    assert seen == [False, True]


# -- the command line prints the notebook's tables --------------------------------------------

def test_cli_prints_and_writes_the_notebooks_tables(tiny, monkeypatch, tmp_path, capsys):
    # The notebook prints compensators.tables(run_benchmark()) with compensators.CONFIG,
    # which is benchmark.STANDARD, the CLI's configuration without --quick.
    assert cs.CONFIG is bm.STANDARD
    monkeypatch.setattr(report, "STANDARD", TINY)
    status = bm.run_cli(argparse.Namespace(quick=False, out=str(tmp_path), no_cache=False))
    captured = capsys.readouterr()
    assert status == 0
    for title, table in cs.tables(cs.run_benchmark(TINY)):
        assert f"## {title}\n\n{bm.to_terminal(table)}\n" in captured.out
        csv = pd.read_csv(tmp_path / f"{report._slug(title)}.csv", keep_default_na=False,
                          dtype=str)
        pd.testing.assert_frame_equal(csv, table.astype(str).reset_index(drop=True))
    assert (tmp_path / "evaluation_runs.csv").is_file()


def test_to_terminal_keeps_every_cell_and_fits_the_width():
    wide = pd.DataFrame({"task": ["sine", "sine", "ramp"], "comparison": ["a vs b", "a vs c",
                                                                         "a vs b"],
                         "verdict": ["neither dominates: v̂ better on 12 % of the range " * 3,
                                     "x", "a|b"]})
    out = bm.to_terminal(wide, width=60)
    assert out.startswith("- **sine · a vs b**") and "- **ramp · a vs b**" in out
    assert all(report._columns(line) <= 60 for line in out.splitlines())
    # every word of every cell is printed (wrapping moves words, never drops one)
    words = " ".join(out.split())
    for cell in wide.verdict:
        assert " ".join(cell.split()) in words
    narrow = wide.assign(verdict=["x", "y", "z"])
    assert bm.to_terminal(narrow, width=60) == bm.to_markdown(narrow)
    # one wide character (two columns) and a combining mark (none) are counted as shown
    assert report._columns("表v̂") == 3
    with pytest.raises(ValueError, match="integer >= 40"):
        bm.to_terminal(wide, width=20)


def test_cli_quick_configuration_is_small():
    q, s = bm.QUICK, bm.STANDARD
    assert runner._search_count(q) < runner._search_count(s) / 4
    assert len(q.tasks) < len(s.tasks) and len(q.conditions) < len(s.conditions)
    assert set(s.models) == set(bm.MODEL_SOURCES) and set(s.conditions) == set(bm.CONDITIONS)


def test_the_cache_key_leaves_out_only_what_the_benchmark_never_imports():
    # runner._ABOVE is skipped by the code hash: no module of the benchmark may import it
    import ast
    import pathlib
    here = pathlib.Path(bm.__file__).parent
    for path in here.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level >= 2:
                top = (node.module or "").split(".")[0]
                names = [top] if top else [a.name for a in node.names]
                for name in names:
                    assert name not in runner._ABOVE and f"{name}.py" not in runner._ABOVE, \
                        (path.name, name)
