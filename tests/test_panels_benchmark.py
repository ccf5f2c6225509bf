"""Notebook 09's panel (frictionlib.panels.benchmark): what its status line and figure report.

The contract every panel keeps (builds, every control end runs, the figure changes) is
checked over frictionlib.panels.ALL by tests/test_panels.py; here: the run shown is the
benchmark's run, the status line quotes the benchmark's mean, and the choices beyond the
rule appear only with a result.
"""

import numpy as np
import pytest

from frictionlib import benchmark as bm
from frictionlib.panels.benchmark import DEFAULTS, benchmark_panel
from frictionlib.studies import compensators as cs

#: The tiny configuration of tests/test_benchmark.py (one session computes it once).
TINY = bm.BenchmarkConfig(tasks=("step_1cm",), contenders=("pd", "ff_coulomb_estimated", "coal"),
                          conditions=("none", "delay"), models=("identified", "x1.2"),
                          bandwidths=(1.0,), budget=4, tuning=2, evaluation=3, evaluated=3,
                          bootstrap=100)


@pytest.fixture(scope="module")
def tiny(benchmark_cache_dir):
    return cs.run_benchmark(TINY)


def test_without_a_result_only_the_rule_is_offered():
    box, update = benchmark_panel()
    assert list(update.controls["tuning"].options) == ["rule"]
    out = update(**DEFAULTS)
    assert not out["diverged"] and "PID" in box.status.value
    assert "evaluation scenarios" not in box.status.value


def test_the_status_line_quotes_the_benchmarks_mean(tiny):
    box, update = benchmark_panel(tiny)
    assert list(update.controls["tuning"].options) == ["rule", "most accurate"]
    out = update(task="step_1cm", controller="coal", tuning="rule", rig="delay")
    ev = tiny.stats("evaluation")
    row = ev[(ev.task == "step_1cm") & (ev.contender == "coal") & (ev.condition == "delay")
             & (ev.model == "identified") & (ev.bandwidth == 1.0)
             & (ev.knob == bm.CONTENDERS["coal"].knob_rule)].iloc[0]
    if not row.diverged:
        assert bm.format_value(row.error, "mm") in box.status.value
    # the panel's run is the benchmark's scenario 0 on that rig
    runs = tiny.evaluation
    first = runs[(runs.task == "step_1cm") & (runs.contender == "coal") & (runs.scenario == 0)
                 & (runs.condition == "delay") & (runs.model == "identified")
                 & (runs.bandwidth == 1.0) & (runs.knob == bm.CONTENDERS["coal"].knob_rule)]
    # the same engine and inputs, a single run against a batch: equal up to rounding
    assert out["error"] == pytest.approx(float(first.error.iloc[0]), rel=1e-9)
    x, y = update.plot.line_data("e")
    assert len(x) and np.isfinite(y).all()
    for word in ("nan", "inf", "True", "False"):
        assert word not in box.status.value
