"""Tests of frictionlib.benchmark: tuning rule, metrics, search, tables, cache, command line.

The benchmark's own configuration takes about a minute; these tests run a tiny one
(:data:`TINY`: two tasks, five contenders, two phases) that exercises every code path, and
check the numbers against oracles written here (synthetic records, the rule's formulas).
"""

import argparse
import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import Cart, LuGre, Sensing, SimulationResult
from frictionlib import benchmark as bm
from frictionlib.controllers import ADRC, COAL, PD, AntiWindupPID, DynamicFeedback, FeedforwardPD
from frictionlib.studies import compensators as cs

POLE = -10 + 10j
TINY = bm.BenchmarkConfig(phases=2, search_phases=(0.5,), robust_phases=1,
                          bandwidth_factors=(1.0, 2.0), tasks=("step_1cm", "sine"),
                          contenders=("pd", "pid", "ff_stribeck_estimated", "adrc", "df"),
                          mismatches=("nominal", "friction_1.2"), rates=(1000.0, 3000.0))


@pytest.fixture(scope="module")
def tiny(benchmark_cache_dir):
    return bm.run(TINY)


# -- the tuning rule ----------------------------------------------------------------------------

def test_every_rule_tuned_linear_part_has_the_same_poles():
    m, beta = 2.0, 4.6
    for key in bm.CONTENDERS:
        c = bm.build(key, POLE, model=LuGre())
        if isinstance(c, AntiWindupPID):
            roots = np.roots([m, beta + c.kd, c.kp, c.ki])
            extra = [-10.0]
        elif isinstance(c, (ADRC, COAL)):
            roots, extra = np.roots([m, c.k2, c.k1]), []
        elif isinstance(c, DynamicFeedback):
            roots, extra = np.roots([m, -c.beta, -c.alpha]), []
        else:
            assert isinstance(c, (PD, FeedforwardPD))
            roots, extra = np.roots([m, beta + c.k2, c.k1]), []
        order = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
        np.testing.assert_allclose(sorted(roots, key=order),
                                   sorted([POLE, POLE.conjugate(), *extra], key=order),
                                   atol=1e-9)


def test_rule_knobs_and_the_published_coal():
    assert bm.build("adrc", POLE).omega_o == pytest.approx(5 * abs(POLE))
    assert bm.build("ff_coulomb_estimated", POLE).dead_band == 2e-3
    assert bm.build("ff_coulomb_desired", POLE).dead_band == 0.0
    assert bm.build("df", POLE).h == 20.0 and bm.build("coal", POLE).k == 1e-3
    pub = bm.build("published_coal", POLE)
    assert (pub.k1, pub.k2, pub.k) == (350.0, 450.0, 1e-3)


def test_bandwidth_scales_the_pole_and_knob_grids_contain_the_rule():
    pd2 = bm.build("pd", POLE, bandwidth=2.0)
    assert pd2.k1 == pytest.approx(2.0 * 800.0)  # m |2p|²
    for c in bm.CONTENDERS.values():
        assert c.knob_rule in c.knob_grid and len(c.knob_grid) == 3


def test_damping_knob_keeps_the_natural_frequency():
    p = bm._pole_with_damping(POLE, 1.0)
    assert p == pytest.approx(-abs(POLE)) and bm._pole_with_damping(POLE, 0.5).real == \
        pytest.approx(-0.5 * abs(POLE))


def test_sensing_every_5_ms_at_every_rate():
    for rate, every in ((250.0, 1), (1000.0, 5), (3000.0, 15), (5000.0, 25)):
        s = bm.sensing_for(rate, 0.25)
        assert (s.velocity_every, s.filter_a, s.encoder_phase) == (every, 60.0, 0.25)


@pytest.mark.parametrize("kwargs,match", [
    (dict(pole=1 + 1j), "real part"),
    (dict(phases=0), "phases"),
    (dict(phases=16, robust_phases=3), "divide"),
    (dict(search_phases=(1.0,)), "phases lie"),
    (dict(bandwidth_factors=(2.0, 4.0)), "contain 1.0"),
    (dict(bandwidth_factors=(1.0, -1.0)), "> 0"),
    (dict(tasks=("step_2cm",)), "tasks"),
    (dict(contenders=("pid",)), "include 'pd'"),
    (dict(mismatches=("cold",)), "mismatches"),
    (dict(rates=(0.0,)), "rates"),
    (dict(sample_rate=-1.0), "sample_rate"),
])
def test_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        bm.BenchmarkConfig(**kwargs)


def test_build_rejects_unknown_contenders_and_bad_bandwidth():
    with pytest.raises(ValueError, match="expected one of"):
        bm.build("lqr", POLE)
    with pytest.raises(ValueError, match="bandwidth"):
        bm.build("pd", POLE, bandwidth=0.0)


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
    mask = bm._window_mask(t, task.windows)
    assert not mask[(t >= 8.0) & (t < 8.5)].any() and not mask[t < 1.0].any()


# -- search, tables and formatting ----------------------------------------------------------------

def test_search_picks_the_lowest_objective(tiny):
    s = tiny.search
    assert len(s) == len(TINY.contenders) * len(TINY.bandwidth_factors) * 3
    for _, g in s.groupby("contender"):
        best = g[g.best]
        assert len(best) == 1 and best.J.iloc[0] == g.J.min()
        assert g.rule.sum() == 1
    pd_rule = s[(s.contender == "pd") & s.rule].iloc[0]
    assert pd_rule.J == 0.0  # normalised by itself


def test_objective_scores_a_diverged_point_infinite():
    base = pd.DataFrame([dict(contender="pd", bandwidth=1.0, knob=0.7, task="sine",
                              rms_error=1e-3, noise=0.1, status="ok", ss_error=np.nan)])
    bad = base.assign(contender="pid", status="diverged at t = 1 s", rms_error=np.nan)
    table = bm._objective(pd.concat([base, bad]), base, ("sine",))
    assert table.set_index("contender").J.to_dict() == {"pd": 0.0, "pid": math.inf}


def test_search_table_prints_j_through_frictionlib_text(tiny):
    # J < 0 (better than PD's rule point) read "-1.21" with a hyphen before; +∞ a diverged
    # point, NaN none at all
    assert bm._fmt_j(-1.214) == "−1.21" and bm._fmt_j(0.0) == "+0.00"
    assert bm._fmt_j(math.inf) == "diverged" and bm._fmt_j(math.nan) == "—"
    cells = bm.search_table(tiny)[["J rule", "J best"]].to_numpy().ravel()
    assert all(c == "diverged" or c[0] in "+−" for c in cells), cells
    assert not any("-" in c for c in cells), cells


def test_objective_floors_errors_at_one_encoder_count():
    base = pd.DataFrame([dict(contender="pd", bandwidth=1.0, knob=0.7, task="sine",
                              rms_error=1e-7, noise=0.1, status="ok", ss_error=np.nan)])
    other = base.assign(contender="pid", rms_error=3e-8)
    table = bm._objective(pd.concat([base, other]), base, ("sine",))
    assert (table.J == 0.0).all()  # both below one count: indistinguishable


def test_main_runs_cover_every_variant_task_and_phase(tiny):
    runs = tiny.runs
    n_variants = 2 * len(TINY.contenders) + 1
    assert len(runs) == n_variants * len(TINY.tasks) * TINY.phases
    assert set(runs.variant) == {"rule-tuned", "best-tuned", "as published"}
    assert set(runs.phase) == set(TINY.phase_list)
    assert (runs.status == "ok").all()


def test_ranked_table_is_sorted_by_the_primary_median(tiny):
    for key in TINY.tasks:
        table = bm.ranked_table(tiny, key)
        assert list(table["rank"]) == list(range(1, len(table) + 1))
        assert table.primary_median.is_monotonic_increasing
        task = bm.TASKS[key]
        g = tiny.runs[(tiny.runs.task == key) & (tiny.runs.contender == table.key.iloc[0])
                      & (tiny.runs.variant == table.variant.iloc[0])]
        assert table.primary_median.iloc[0] == pytest.approx(np.median(g[task.primary]))


def test_tables_print_sentences_not_sentinels(tiny):
    for title, table in bm.tables(tiny):
        text = bm.to_markdown(table)
        for word in ("nan", "inf", "True", "False", "None"):
            assert word not in text.replace("Coulomb", "").replace("information", ""), \
                (title, word)


def test_robustness_table_takes_its_nominal_column_from_the_main_runs(tiny):
    table = bm.robustness_table(tiny, "sine")
    row = table[table.controller == bm.CONTENDERS["pid"].label].iloc[0]
    main = tiny.runs[(tiny.runs.task == "sine") & (tiny.runs.contender == "pid")
                     & (tiny.runs.variant == "best-tuned")
                     & tiny.runs.phase.isin(TINY.robust_phase_list)]
    assert row[f"nominal, {TINY.sample_rate:g} Hz"] == bm.format_spread(main.rms_error, "mm")
    # only PD and PID run at 250 Hz
    assert (table["250 Hz"] == "—").sum() == len(TINY.contenders) - 2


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
    pd.testing.assert_frame_equal(again.runs, tiny.runs)
    path = bm.cache_path(TINY)
    assert path.parent == benchmark_cache_dir and path.is_file()
    bm._MEMORY.clear()
    loaded = bm.run(TINY)
    assert loaded.source.startswith("disk cache") and not loaded.interrupted
    pd.testing.assert_frame_equal(loaded.runs, tiny.runs)
    pd.testing.assert_frame_equal(loaded.search, tiny.search)


def test_cache_key_follows_the_settings_and_the_code(monkeypatch):
    other = bm.BenchmarkConfig(**{**TINY.__dict__, "phases": 4})
    assert bm.cache_path(other) != bm.cache_path(TINY)
    before = bm._cache_key(TINY)
    monkeypatch.setattr(bm, "_KEY_MODULES", bm._KEY_MODULES + ("maps",))
    assert bm._cache_key(TINY) != before


def test_an_interrupted_run_is_partial_and_not_cached(benchmark_cache_dir):
    cfg = bm.BenchmarkConfig(**{**TINY.__dict__, "search": False, "robustness": False,
                                "phases": 1, "robust_phases": 1})

    def stop(done, total, what):
        raise KeyboardInterrupt

    result = bm.run(cfg, progress=stop)
    assert result.interrupted and result.source.endswith("(interrupted)")
    assert not bm.cache_path(cfg).exists()


# -- the command line prints the notebook's tables --------------------------------------------

def test_cli_prints_and_writes_the_notebooks_tables(tiny, monkeypatch, tmp_path, capsys):
    # The notebook's cells print compensators.tables(run_benchmark()) with compensators.CONFIG,
    # which is benchmark.STANDARD, the CLI's configuration without --quick.
    assert cs.CONFIG is bm.STANDARD
    monkeypatch.setattr(bm, "STANDARD", TINY)
    status = bm.run_cli(argparse.Namespace(quick=False, out=str(tmp_path), no_cache=False))
    out = capsys.readouterr().out
    assert status == 0
    for title, table in cs.tables(cs.run_benchmark(TINY)):
        assert f"## {title}\n\n{bm.to_markdown(table)}\n" in out
        csv = pd.read_csv(tmp_path / f"{bm._slug(title)}.csv", keep_default_na=False)
        expected = table.astype(str).reset_index(drop=True)
        got = csv.astype(str)
        # numeric columns round-trip through text; compare the printed (text) columns
        text_cols = [c for c in expected.columns if expected[c].dtype == object
                     and c not in ("primary_median",)]
        pd.testing.assert_frame_equal(got[text_cols], expected[text_cols])
    assert (tmp_path / "runs.csv").is_file() and (tmp_path / "search_grid.csv").is_file()


def test_cli_quick_configuration_is_small():
    assert not bm.QUICK.robustness and bm.QUICK.phases == 4
    assert bm._count(bm.QUICK) < bm._count(bm.STANDARD) / 4
    assert bm.STANDARD.phases >= 16  # the issue: encoder phase spread over ≥ 16 phases
