"""Notebook 09's panel (frictionlib.panels.benchmark): what its status line and figure report.

The contract every panel keeps (builds, every control end runs, the figure changes) is
checked over frictionlib.panels.ALL by tests/test_panels.py; here: the run shown is the
benchmark's run, the status line quotes the table, and the best-tuned choice appears only
with a result.
"""


import numpy as np
import pytest

from frictionlib import benchmark as bm
from frictionlib.panels.benchmark import DEFAULTS, benchmark_panel
from frictionlib.studies import compensators as cs

TINY = bm.BenchmarkConfig(phases=2, search_phases=(0.5,), robust_phases=2,
                          bandwidth_factors=(1.0, 2.0), tasks=("step_1cm", "ramp"),
                          contenders=("pd", "pid", "adrc"), mismatches=("nominal", "mass_1.2"),
                          rates=(3000.0,), published=False)


@pytest.fixture(scope="module")
def tiny(benchmark_cache_dir):
    return cs.run_benchmark(TINY)


def test_without_a_result_only_the_rule_is_offered():
    box, update = benchmark_panel()
    assert list(update.controls["variant"].options) == ["rule-tuned"]
    out = update(**DEFAULTS)
    assert not out["diverged"] and "PID" in box.status.value
    assert "in the table" not in box.status.value


def test_the_status_line_quotes_the_tables_cell(tiny):
    box, update = benchmark_panel(tiny)
    assert list(update.controls["variant"].options) == ["rule-tuned", "best-tuned"]
    out = update(task="ramp", controller="adrc", variant="best-tuned", plant="nominal")
    g = tiny.runs[(tiny.runs.task == "ramp") & (tiny.runs.contender == "adrc")
                  & (tiny.runs.variant == "best-tuned")]
    assert bm.format_spread(g.rms_error, "mm") in box.status.value
    # the panel's run is the table's run at phase 0.5
    assert out["rms_error"] == float(g[g.phase == 0.5].rms_error.iloc[0])
    x, y = update.plot.line_data("e")
    assert len(x) and np.isfinite(y).all()


def test_a_mismatch_cell_comes_from_the_sweep_and_rule_cells_say_they_are_not_in_it(tiny):
    box, update = benchmark_panel(tiny)
    update(task="step_1cm", controller="pd", variant="best-tuned", plant="mass_1.2")
    assert "in the table (2 phases)" in box.status.value
    update(task="step_1cm", controller="pd", variant="rule-tuned", plant="mass_1.2")
    assert "not in the benchmark's tables" in box.status.value
    for word in ("nan", "inf", "True", "False"):
        assert word not in box.status.value
