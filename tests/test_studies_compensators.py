"""Tests of frictionlib.studies.compensators (notebook 09's experiments) on a tiny benchmark."""

import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import benchmark as bm
from frictionlib.studies import compensators as cs
from frictionlib.text import spread_text

TINY = bm.BenchmarkConfig(phases=2, search_phases=(0.5,), robust_phases=1,
                          bandwidth_factors=(1.0, 2.0), tasks=("step_1cm", "sine"),
                          contenders=("pd", "pid", "ff_coulomb_desired", "adrc", "coal"),
                          mismatches=("nominal", "friction_0.8"), rates=(1000.0, 3000.0))


@pytest.fixture(scope="module")
def tiny(benchmark_cache_dir):
    return cs.run_benchmark(TINY)


def test_the_notebook_runs_the_command_lines_configuration():
    assert cs.CONFIG is bm.STANDARD
    assert set(cs.CLASS_OF) == set(bm.CONTENDERS)


def test_contender_table_shows_the_rule_poles_computed_from_the_gains():
    table = cs.contender_table()
    assert list(table.controller) == [c.label for c in bm.CONTENDERS.values()]
    assert table["linear-part poles [1/s]"].str.contains("-10 ± 10i", regex=False).all()
    pid = table[table.controller == bm.CONTENDERS["pid"].label].iloc[0]
    assert pid["linear-part poles [1/s]"] == "-10 ± 10i, -10"
    adrc = table[table.controller == bm.CONTENDERS["adrc"].label].iloc[0]
    assert "-70.71 (×3)" in adrc["linear-part poles [1/s]"]


@pytest.mark.parametrize("key", list(bm.CONTENDERS))
def test_linear_part_poles(key):
    roots = cs.linear_part_poles(key)
    pair = roots[np.abs(roots - (-10 + 10j)) < 1e-6]
    assert len(pair) == 1 and np.any(np.abs(roots - (-10 - 10j)) < 1e-6)


def test_example_runs_are_the_tables_runs(tiny):
    # phase 0.5 is one of the tiny configuration's phases: same controller, same metrics
    for task in TINY.tasks:
        runs = cs.example_runs(tiny, task, variant="best-tuned", phase=0.5)
        for key in TINY.contenders:
            got = bm.task_metrics(runs[bm.CONTENDERS[key].label], bm.TASKS[task])
            row = tiny.runs[(tiny.runs.task == task) & (tiny.runs.contender == key)
                            & (tiny.runs.variant == "best-tuned") & (tiny.runs.phase == 0.5)]
            for name, value in got.items():
                expected = float(row[name].iloc[0])
                assert (math.isnan(value) and math.isnan(expected)) or value == expected, name


def test_example_run_of_the_panel_matches_the_robustness_sweep(tiny):
    run = cs.example_run(tiny, "sine", "pid", "best-tuned", "friction_0.8", phase=0.0)
    row = tiny.robustness[(tiny.robustness.task == "sine") & (tiny.robustness.contender == "pid")
                          & (tiny.robustness.case == "friction_0.8")].iloc[0]
    assert bm.task_metrics(run, bm.TASKS["sine"])["rms_error"] == row.rms_error


def test_spread_and_verdicts_on_the_tiny_result(tiny):
    sp = cs.spread(tiny, "sine")
    assert (sp["min"] <= sp["median"]).all() and (sp["median"] <= sp["max"]).all()
    v = cs.verdicts(tiny)
    assert list(v.task) == [bm.TASKS[k].label for k in TINY.tasks]
    allowed = {"static model wins", "LuGre observer wins", "no friction model wins",
               "as good (spreads overlap)"}
    assert set(v["static vs none"]) <= allowed and set(v["LuGre vs none"]) <= allowed


def _fake_result(values):
    """A result whose sine RMS errors per phase are ``values[key]`` (best-tuned)."""
    rows = []
    for key, errs in values.items():
        for i, e in enumerate(errs):
            rows.append(dict(contender=key, variant="best-tuned", bandwidth=1.0, knob=1.0,
                             case="nominal", rate=3000.0, task="sine", phase=i / len(errs),
                             rms_error=e, noise=0.1, status="ok"))
    cfg = bm.BenchmarkConfig(tasks=("sine",), contenders=tuple(values), search=False,
                             robustness=False)
    search = pd.DataFrame({"contender": list(values)})
    return bm.BenchmarkResult(cfg, pd.DataFrame(rows), search=search)


def test_a_class_wins_only_with_non_overlapping_spreads():
    wins = _fake_result({"pd": [3e-4, 4e-4], "pid": [2e-4, 2.5e-4],
                         "ff_stribeck_desired": [1e-4, 1.5e-4], "df": [1.8e-4, 3e-4]})
    row = cs.verdicts(wins).iloc[0]
    assert row["no friction model"] == bm.CONTENDERS["pid"].label
    assert row["static vs none"] == "static model wins"
    assert row["LuGre vs none"] == "as good (spreads overlap)"
    loses = _fake_result({"pd": [1e-4, 1.2e-4], "df": [2e-4, 3e-4]})
    assert cs.verdicts(loses).iloc[0]["LuGre vs none"] == "no friction model wins"


def test_robustness_and_rate_tables(tiny):
    ratios = cs.robustness_ratios(tiny, "sine")
    assert list(ratios.columns) == [bm.MISMATCHES["friction_0.8"].label]
    assert (ratios.to_numpy() > 0).all()
    rates = cs.rate_table(tiny, "sine")
    assert list(rates.columns) == [250.0, 1000.0, 3000.0]
    low = rates[250.0]
    assert low.notna().sum() == 2  # PD and PID only
    assert np.isfinite(rates[3000.0]).all()


def test_costs_and_discussion_are_numbers_from_the_result(tiny):
    c = cs.costs(tiny)
    assert c.loc[bm.CONTENDERS["pid"].label, "noise_ratio"] == 1.0
    assert set(c.columns) >= {"class", "noise_ratio", "rate_ratio", "mismatch_ratio", "model"}
    lines = cs.discussion(tiny)
    assert len(lines) == len(TINY.tasks) + len(cs.CLASSES)
    for line in lines:
        for word in ("nan", "inf ", "True", "False", "None"):
            assert word not in line, (word, line)
    text = cs.costs_table(tiny).to_string()
    for word in ("nan", "inf", "True", "False", "None"):
        assert word not in text, word
    v = cs.verdicts(tiny)
    first = v.iloc[0]
    assert f"{first['no friction model median']:.3g}" in lines[0]
    # the spread reads as the library says it (frictionlib.text.spread_text), as in the tables
    key = cs.leaders(tiny, TINY.tasks[0])["no friction model"]
    g = tiny.runs[(tiny.runs.task == TINY.tasks[0]) & (tiny.runs.contender == key)
                  & (tiny.runs.variant == "best-tuned")]
    assert spread_text(g.ss_error, unit="% of the step") in lines[0]


def test_tables_are_the_benchmarks(tiny):
    a, b = cs.tables(tiny), bm.tables(tiny)
    assert [t for t, _ in a] == [t for t, _ in b]
    for (_, x), (_, y) in zip(a, b):
        pd.testing.assert_frame_equal(x, y)
