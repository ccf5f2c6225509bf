"""Tests of frictionlib.studies.compensators (notebook 09's experiments) on a tiny benchmark."""

import math

import numpy as np
import pytest

from frictionlib import benchmark as bm
from frictionlib.studies import compensators as cs

#: One task, one contender per class, two rigs (the same as tests/test_benchmark.py's, so one
#: pytest session computes it once).
TINY = bm.BenchmarkConfig(tasks=("step_1cm",), contenders=("pd", "ff_coulomb_estimated", "coal"),
                          conditions=("none", "delay"), models=("identified", "x1.2"),
                          bandwidths=(1.0,), budget=4, tuning=2, evaluation=3, evaluated=3,
                          bootstrap=100)


@pytest.fixture(scope="module")
def tiny(benchmark_cache_dir):
    return cs.run_benchmark(TINY)


def test_the_notebook_runs_the_command_lines_configuration():
    assert cs.CONFIG is bm.STANDARD
    assert set(cs.CLASS_OF) == set(bm.CONTENDERS)
    assert list(cs.CLASSES) == ["no friction model", "static model", "LuGre observer"]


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
    # 1e-6: the roots of a polynomial with closed-form coefficients, np.roots' rounding only
    pair = roots[np.abs(roots - (-10 + 10j)) < 1e-6]
    assert len(pair) == 1 and np.any(np.abs(roots - (-10 - 10j)) < 1e-6)


def test_example_run_is_the_benchmarks_run(tiny):
    ev = tiny.evaluation
    for condition in TINY.conditions:
        for key in TINY.contenders:
            run = cs.example_run(tiny, "step_1cm", key, "rule", condition, scenario=0)
            got = bm.task_metrics(run, bm.TASKS["step_1cm"])
            row = ev[(ev.task == "step_1cm") & (ev.contender == key) & (ev.scenario == 0)
                     & (ev.condition == condition) & (ev.model == "identified")
                     & (ev.bandwidth == 1.0) & (ev.knob == bm.CONTENDERS[key].knob_rule)]
            for name, value in got.items():
                expected = float(row[name].iloc[0])
                # the same engine on the same inputs, one run against a batch: equal numbers
                assert (math.isnan(value) and math.isnan(expected)) or \
                    value == pytest.approx(expected, rel=1e-9, abs=1e-15), (key, name)


def test_example_run_rejects_what_the_result_does_not_have(tiny):
    with pytest.raises(ValueError, match="step_1cm"):
        cs.example_run(tiny, "sine", "pd")
    with pytest.raises(ValueError, match="'rule' or 'most accurate'"):
        cs.example_run(tiny, "step_1cm", "pd", tuning="best")


def test_front_points_and_the_class_curve(tiny):
    pts = cs.front_points(tiny, "step_1cm")
    assert set(pts.key) == set(TINY.contenders)
    for cls in cs.CLASSES:
        curve = cs.class_curve(tiny, "step_1cm", cls)
        members = pts[pts["class"] == cls].dropna(subset=["error"])
        if members.empty:
            continue
        # a staircase: cost rising, error falling, ending at the class's most accurate
        assert np.all(np.diff(curve.cost) >= 0) and np.all(np.diff(curve.error) < 0)
        assert curve.error.iloc[-1] == members.error.min()


def test_most_accurate_is_the_lowest_in_sample_error(tiny):
    stats = tiny.stats("tuning")
    for key in TINY.contenders:
        p = cs.most_accurate(tiny, "step_1cm", key)
        sub = stats[(stats.contender == key) & (stats.task == "step_1cm")]
        best = sub[(sub.bandwidth == p["bandwidth"]) & (sub.knob == p["knob"])].error.iloc[0]
        assert best == sub.error.min()


def test_discussion_is_sentences_from_the_result(tiny):
    from frictionlib import text
    lines = cs.discussion(tiny)
    assert len(lines) == len(TINY.tasks) + 1
    assert lines[0].startswith(bm.TASKS["step_1cm"].label)
    c = bm.compare(tiny, "step_1cm", "static model", "no friction model")
    assert c.verdict in lines[0] and c.ratio_text() in lines[0]
    for line in lines:
        assert not text.sentinels(line), line


def test_tables_are_the_benchmarks(tiny):
    mine, theirs = cs.tables(tiny), bm.tables(tiny)
    assert [t for t, _ in mine] == [t for t, _ in theirs]
    for (_, a), (_, b) in zip(mine, theirs):
        assert a.equals(b)
