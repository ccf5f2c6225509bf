"""Tests of frictionlib.thesis: the experiment table, its runs, the verdicts and the CLI.

The full ``reproduce()`` takes minutes; here it runs on a subset of the cheap PD rows
(250 Hz) with one encoder phase, and the expensive rows are checked one run at a time.
"""

import csv
import math
import subprocess
import sys
import warnings
from importlib import resources

import numpy as np
import pandas as pd
import pytest

from frictionlib import thesis
from frictionlib.controllers import COAL, PD, DynamicFeedback
from frictionlib.design import SPRWarning
from frictionlib.references import Composite, Sine, Step

PREDICATES = {"approx", "below", "above", "lt_row", "gt_row", "info"}
METRICS = {"ss_error_abs_pct", "saturation", "reversals", "late_reversals", "rise_time",
           "max_tracking_error", "rms_tracking_error", "time_stuck"}


@pytest.fixture(scope="module")
def experiments():
    return {e.id: e for e in thesis.load_experiments()}


def _raw_rows():
    with resources.files("frictionlib").joinpath("data/thesis_experiments.csv").open() as fh:
        return list(csv.DictReader(fh))


# -- the experiment table --------------------------------------------------------------------------

def test_load_experiments_parses_every_row(experiments):
    raw = _raw_rows()
    loaded = thesis.load_experiments()
    assert len(loaded) == len(raw) == len(experiments) >= 30      # ids are unique
    for row, exp in zip(raw, loaded):
        assert exp.id == row["id"] and exp.figure == row["figure"]
        assert exp.controller == row["controller"] and exp.reference == row["reference"]
        assert exp.duration == float(row["duration"]) > 0
        assert exp.sample_rate == float(row["sample_rate"]) > 0
        assert exp.velocity_every == int(row["velocity_every"]) >= 1
        assert exp.filter_a == (float(row["filter_a"]) if row["filter_a"] else None)
        assert exp.metric in METRICS
        assert exp.predicate in PREDICATES
        assert exp.thesis_claim
        if exp.predicate in ("approx", "below", "above"):
            assert exp.thesis_value is not None and math.isfinite(exp.thesis_value)
        if exp.predicate in ("lt_row", "gt_row"):
            # The other run, measured by this row's metric: like for like, same reference.
            assert exp.compare_with in experiments
            assert experiments[exp.compare_with].reference == exp.reference
        else:
            assert exp.compare_with is None


def test_every_row_builds_its_controller_and_reference(experiments):
    for exp in experiments.values():
        with warnings.catch_warnings():
            warnings.simplefilter("error")           # SPR warnings are the row's choice
            ctrl = thesis.controller(exp.controller)
        ref = thesis.reference(exp.reference)
        assert callable(ctrl.update) and callable(ref.evaluate)
        # The thesis's rates and sensing per controller (§6.3, §6.4.3, §7.4.3).
        kind = exp.controller.split()[0]
        expected = {"PD": (250.0, 1, None), "COAL": (3000.0, 10, 80.0),
                    "DF": (5000.0, 25, 60.0)}[kind]
        assert (exp.sample_rate, exp.velocity_every, exp.filter_a) == expected


# -- the registry: controllers, sensing and references by name ---------------------------------

def test_controller_kinds_and_aliases():
    # One set of keys; the thesis's spellings are aliases, in any letter case.
    assert list(thesis.NAMES)[:3] == ["PD", "COAL", "DF"]   # the thesis's three come first
    for name, key in [("PD", "PD"), ("pd", "PD"), ("COAL", "COAL"), ("C-O-A-L", "COAL"),
                      ("c-o-a-l", "COAL"), ("coal", "COAL"), ("DF", "DF"), ("new", "DF"),
                      ("New Controller", "DF"), ("new  controller", "DF"),
                      ("dynamic feedback", "DF")]:
        assert thesis.controller_kind(name) == key, name
    for bad in ("MPC", "", None, 3):
        with pytest.raises(ValueError, match="expected one of 'PD', 'COAL', 'DF', 'PID'"):
            thesis.controller_kind(bad)
    # Every alias names a kind, and each kind's display name is one of its aliases.
    assert set(thesis.ALIASES.values()) == set(thesis.NAMES)
    assert all(thesis.controller_kind(n) == k for k, n in thesis.NAMES.items())


def test_controller_from_spec_and_overrides():
    pd_ = thesis.controller("PD pole=-4+4j")
    assert isinstance(pd_, PD) and (pd_.k1, pd_.k2) == pytest.approx((64.0, 11.4))
    assert (thesis.controller("PD", k1=10.0, k2=2.0).k1, thesis.controller("pd").k1) == \
        (10.0, pytest.approx(64.0))                              # default −4 ± 4i (fig. 6.1)
    df = thesis.controller("DF pole=-10+10j")
    assert isinstance(df, DynamicFeedback) and (df.alpha, df.beta) == pytest.approx((-400, -40))
    assert df.observer_sign == "corrected" and df.integrator == "euler"
    assert (df.gamma, df.h, df.l) == (1e9, 20.0, 0.1)            # §7.4.2
    new = thesis.controller("new", pole=-10 + 10j, observer_sign="printed", integrator="exact")
    assert (new.observer_sign, new.integrator) == ("printed", "exact")
    assert thesis.controller("DF", alpha=-64.0, beta=-16.0).alpha == -64.0
    coal = thesis.controller("COAL k1=100 k2=450 k=0.001")
    assert isinstance(coal, COAL) and (coal.k1, coal.k2, coal.k) == (100.0, 450.0, 0.001)
    assert thesis.controller("C-O-A-L", k1=300.0).k1 == 300.0     # the override wins
    assert (thesis.controller("coal").k1, thesis.controller("coal").k2) == (350.0, 450.0)
    # Each call builds a fresh controller (observer state is not shared between runs).
    assert thesis.controller("COAL") is not thesis.controller("COAL")


def test_controller_mutes_spr_warnings_only_in_the_registry():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        thesis.controller("COAL k1=350 k2=300 k=0.001")          # non-SPR on purpose: silent
    with pytest.warns(SPRWarning):
        COAL(350.0, 300.0)                                       # the class itself still warns


def test_controller_rejects_unknown_kinds_settings_and_values():
    with pytest.raises(ValueError, match="expected one of"):
        thesis.controller("MPC pole=-1+1j")
    with pytest.raises(ValueError, match="allowed: k1, k2, pole, b, pole_radius, m, beta, cart"):
        thesis.controller("PD", gamma=1e9)
    with pytest.raises(ValueError, match="unknown setting"):
        thesis.controller("COAL", pole=-4 + 4j)
    with pytest.raises(ValueError, match="not name=value"):
        thesis.controller("PD -4+4j")
    with pytest.raises(ValueError, match="not a number"):
        thesis.controller("COAL k1=big")
    with pytest.raises(ValueError, match="give either a pole or all of"):
        thesis.controller("PD", k1=10.0)
    with pytest.raises(ValueError, match="give either a pole or all of"):
        thesis.controller("DF", pole=-4 + 4j, alpha=-64.0, beta=-16.0)
    with pytest.raises(ValueError, match="real part"):
        thesis.controller("PD pole=1+1j")                      # the design's own check
    with pytest.raises(ValueError):
        thesis.controller(None)


def test_sensing_by_name():
    for kind, app in thesis.APPARATUS.items():
        s = thesis.sensing(kind, phase=0.3)
        assert (s.velocity_every, s.filter_a, s.encoder_phase) == \
            (app.velocity_every, app.filter_a, 0.3)
        assert s.filter_placement == app.filter_placement and s.dac_bits == 8
        assert s == app.sensing(0.3) == thesis.sensing("quantised", 0.3, kind=kind)
    assert thesis.sensing("C-O-A-L").velocity_every == 10
    assert thesis.sensing("new").filter_a == 60.0
    assert thesis.sensing("ideal").is_ideal and thesis.sensing(None).is_ideal
    own = thesis.sensing("PD").replace(dac_bits=12)
    assert thesis.sensing(own) is own                            # a Sensing passes through
    # Another rate keeps the estimate's interval N δt: 25 cycles at 5 kHz = 5 ms.
    assert thesis.sensing("DF", rate=10000.0).velocity_every == 50
    assert thesis.sensing("DF", rate=5000.0).velocity_every == 25
    assert thesis.sensing("DF", rate=100.0).velocity_every == 1
    assert thesis.sensing("PD", rate=5000.0).velocity_every == 1   # N = 1 stays 1
    with pytest.raises(ValueError, match="kind="):
        thesis.sensing("quantised")
    with pytest.raises(ValueError, match="'ideal', 'quantised'"):
        thesis.sensing("noisy")
    with pytest.raises(ValueError, match="rate"):
        thesis.sensing("DF", rate=0.0)
    with pytest.raises(ValueError, match="phase"):
        thesis.sensing("DF", phase=1.0)


def test_the_filter_placement_of_each_controller_is_stated_once():
    # §6.4.3: "estimated and smoothed every 10 cycles"; §7.4.3 read the same way (the
    # Apparatus docstring says why). PD has no filter.
    assert {k: a.filter_placement for k, a in thesis.APPARATUS.items()} == \
        {"PD": "estimate", "COAL": "estimate", "DF": "estimate"}
    assert "§7.4.3" in thesis.Apparatus.__doc__ and "at each step" in thesis.Apparatus.__doc__


def test_reference_by_name():
    t = np.array([0.0, 0.5, 1.0])
    step = thesis.reference("step 0.1")
    assert isinstance(step, Step)
    np.testing.assert_allclose(step.evaluate(t)[0], 0.1)
    sine = thesis.reference("sine 0.1 1")
    assert isinstance(sine, Sine)
    x, v, a = sine.evaluate(t)
    np.testing.assert_allclose(x, 0.1 * np.sin(t), atol=1e-15)
    np.testing.assert_allclose(v, 0.1 * np.cos(t), atol=1e-15)
    np.testing.assert_allclose(a, -0.1 * np.sin(t), atol=1e-15)
    assert isinstance(thesis.reference("composite"), Composite)
    # Aliases: the notebooks' "10 cm", "1 cm", "sine", "path"; any case and spacing.
    assert thesis.reference("10 cm") == Step(0.1) == thesis.reference("100 mm")
    assert thesis.reference(" 1  CM ") == Step(0.01)
    assert thesis.reference("Sine") == thesis.reference("sine 0.1 1") == Sine(0.1, 1.0)
    assert isinstance(thesis.reference("path"), Composite)
    ramp = Step(0.02)
    assert thesis.reference(ramp) is ramp                        # a reference passes through
    for bad in ("ramp 1", "step", "sine 0.1", "2 km", "step x", "", 3.0):
        with pytest.raises(ValueError, match="expected 'step A'"):
            thesis.reference(bad)


# -- verdict logic ---------------------------------------------------------------------------------

def test_agreement_band_constants():
    # The thesis reads its values off plotted hardware runs ("about", "approximately").
    assert thesis.AGREEMENT_ABS_PP == 2.0 and thesis.AGREEMENT_REL == 0.25


@pytest.mark.parametrize("value, target, expected", [
    (37.5, 30.0, True), (22.5, 30.0, True), (37.6, 30.0, False), (22.4, 30.0, False),
    (4.0, 2.0, True), (0.0, 2.0, True), (4.1, 2.0, False),        # 2 pp floor at small targets
    (125.0, 100.0, True), (74.9, 100.0, False)])
def test_holds_approx_uses_the_agreement_band(value, target, expected):
    assert thesis.holds("approx", value, target) is expected


def test_holds_other_predicates():
    h = thesis.holds
    assert h("below", 4.9, 5.0) and not h("below", 5.0, 5.0)
    assert h("above", 1e-9, 0.0) and not h("above", 0.0, 0.0)
    # Relative claims need a 10 % margin (RELATIVE_MARGIN).
    assert thesis.RELATIVE_MARGIN == 0.10
    assert h("lt_row", 0.89, 1.0) and not h("lt_row", 0.91, 1.0)
    assert h("gt_row", 1.11, 1.0) and not h("gt_row", 1.09, 1.0)
    assert h("gt_row", math.inf, 3.0)               # "never reaches" is slower than any time
    assert h("info", 1.0, None) is None


# -- single experiment runs ------------------------------------------------------------------------

def test_pd_4_10cm_ideal_is_28_percent_and_agrees_with_about_30(experiments):
    exp = experiments["pd_4_10cm"]
    result, values = thesis.run_experiment(exp)
    value = values["ss_error_abs_pct"]
    # The Coulomb-oscillator stop (tests/test_controllers.py): 31.25 − 68.75 e^{−π} = 28.28 mm;
    # the run is within 0.01 percentage points of it.
    assert value == pytest.approx(100 * (0.03125 - 0.06875 * math.exp(-math.pi)) / 0.1, abs=0.01)
    band = max(thesis.AGREEMENT_ABS_PP, thesis.AGREEMENT_REL * exp.thesis_value)
    assert abs(value - exp.thesis_value) <= band
    assert thesis.holds(exp.predicate, value, exp.thesis_value)
    assert result.settings["sensing"].is_ideal
    assert set(values) == METRICS


def test_df_4_10cm_quantised_agrees_with_about_2_percent(experiments):
    exp = experiments["df_4_10cm"]
    result, values = thesis.run_experiment(exp, phase=0.5)
    # Measured 3.0 % (2.9–3.0 % over phases 0, 0.5, 0.8); the thesis's ≈ 2 % with the 2 pp band.
    assert thesis.holds("approx", values["ss_error_abs_pct"], exp.thesis_value)
    assert 1.0 < values["ss_error_abs_pct"] < 4.0
    s = result.settings["sensing"]
    assert (s.velocity_every, s.filter_a, s.encoder_phase, s.dac_bits) == (25, 60.0, 0.5, 8)
    # Under ideal sensing the exact-model controller leaves almost nothing (measured 0.003 %):
    # the thesis's 2 % is the apparatus's quantisation, not the control law.
    _, ideal = thesis.run_experiment(exp, duration=3.0)
    assert ideal["ss_error_abs_pct"] < 0.05


def test_run_experiment_with_plant_mismatch(experiments):
    exp = experiments["pd_4_1cm"]                   # 1 cm at k1 = 64: 0.64 N < Fc, never moves
    _, exact = thesis.run_experiment(exp)
    _, weak = thesis.run_experiment(exp, plant_scale=0.25)    # Fc → 0.5 N: it moves
    assert exact["ss_error_abs_pct"] > 99.0
    assert weak["ss_error_abs_pct"] < 90.0


# -- the table ------------------------------------------------------------------------------------

def test_analytic_checks():
    rows = {r["id"]: r for r in thesis.analytic_checks()}
    assert rows["ki"]["ideal"] == "−3.125" and rows["ki"]["verdict"] == "differs"
    assert "E5" in rows["ki"]["why"]
    assert rows["omega_n"]["ideal"] == "223.6 rad/s" and "E6" in rows["omega_n"]["why"]
    assert rows["spr"]["ideal"] == "404.04" and rows["spr"]["verdict"] == "agrees"
    assert rows["P"]["ideal"] == "P11 = 3.95"


def test_to_markdown():
    table = pd.DataFrame({"id": ["a", "b"], "claim": ["x | y", "2 %"], "n": ["1", "—"]})
    lines = thesis.to_markdown(table).splitlines()
    # A "|" inside a cell would split it: it is written as "/".
    assert lines == ["| id | claim | n |", "|---|---|---|", "| a | x / y | 1 |",
                     "| b | 2 % | — |"]


def test_reproduce_on_a_subset_of_pd_rows(experiments, monkeypatch, tmp_path):
    # Five PD rows at 250 Hz (≈ 1 s in all): approx, below, above and lt_row verdicts.
    ids = ("pd_4_10cm", "pd_13_1cm", "pd_20_1cm", "pd_20_1cm_u", "pd_13_10cm")
    monkeypatch.setattr(thesis, "load_experiments", lambda: [experiments[i] for i in ids])
    calls = []
    table = thesis.reproduce(quick=True, phases=(0.5,), figures_dir=tmp_path / "fig",
                             progress=lambda i, n, name: calls.append((i, n, name)))
    assert calls == [(i, len(ids), name) for i, name in enumerate(ids)] + \
        [(len(ids), len(ids), "done")]
    assert sorted(p.name for p in (tmp_path / "fig").iterdir()) == sorted(f"{i}.png" for i in ids)
    assert list(table.columns) == ["figure", "id", "claim", "thesis", "ideal", "quantised",
                                   "verdict", "why"]
    assert len(table) == len(ids) + len(thesis.analytic_checks())
    rows = table.set_index("id")
    assert rows.loc["pd_4_10cm", "ideal"] == "28.3 %"
    assert rows.loc["pd_4_10cm", "verdict"] == "agrees"
    assert rows.loc["pd_13_10cm", "verdict"] == "holds"
    assert rows.loc["pd_20_1cm", "verdict"] == "holds"
    assert rows.loc["pd_20_1cm", "thesis"].startswith("< pd_13_1cm (26.7 %")
    # −20±20i at 1 cm asks k1·1 cm/K = 23.99 V: just below 24 V with ideal sensing, above the
    # DAC's 23.81 V top level in the quantised run, so the thesis's "truncated" holds there only.
    assert rows.loc["pd_20_1cm_u", "ideal"] == "0"
    assert rows.loc["pd_20_1cm_u", "verdict"] == "holds"
    assert "quantised sensing only" in rows.loc["pd_20_1cm_u", "why"]
    md = thesis.to_markdown(table)
    assert md.count("\n") == len(table) + 1


def test_cli_help_exits_zero():
    proc = subprocess.run([sys.executable, "-m", "frictionlib", "reproduce", "--help"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "--quick" in proc.stdout and "--figures" in proc.stdout


def test_reproduce_ids_selects_rows_and_the_rows_they_compare_with():
    # pd_20_1cm is "< pd_13_1cm": the compared row is run too (two PD rows at 250 Hz, ≈ 0.5 s).
    table = thesis.reproduce(quick=True, phases=(0.5,), ids=("pd_20_1cm",))
    assert list(table["id"][:2]) == ["pd_13_1cm", "pd_20_1cm"]            # table order
    assert len(table) == 2 + len(thesis.analytic_checks())
    assert table.set_index("id").loc["pd_20_1cm", "verdict"] == "holds"
    with pytest.raises(ValueError, match="unknown experiment ids"):
        thesis.reproduce(quick=True, ids=("no_such_row",))
    with pytest.raises(ValueError, match="empty"):
        thesis.reproduce(quick=True, ids=())


def test_a_cart_that_never_reaches_90_percent_counts_as_slowest():
    # Regression: rise time "never" is +inf, and inf must not be treated as a missing value
    # (it was shown as "—" and the claim "k1 = 100 is very slow" was marked as failing).
    table = thesis.reproduce(quick=True, phases=(0.5,), ids=["coal_k100_slow"])
    row = table.set_index("id").loc["coal_k100_slow"]
    assert row["quantised"].startswith("never reached")
    assert row["verdict"] == "holds"


def test_experiment_rows_use_the_thesis_apparatus(experiments):
    # The table transcribes each run's settings; they must be those of thesis.APPARATUS, which
    # the notebooks' studies use, so that both always run the same apparatus.
    for exp in experiments.values():
        kind = exp.controller.split()[0]
        app = thesis.APPARATUS[kind]
        assert (exp.sample_rate, exp.velocity_every, exp.filter_a) == \
            (app.sample_rate, app.velocity_every, app.filter_a), exp.id


def test_reproduce_keep_runs_returns_the_runs_behind_the_table(experiments):
    table, runs = thesis.reproduce(quick=True, phases=(0.0, 0.5), ids=("pd_20_1cm",),
                                   keep_runs=True)
    assert set(runs) == {"pd_13_1cm", "pd_20_1cm"}               # with the compared row
    run = runs["pd_20_1cm"]
    assert run["ideal"].settings["sensing"].is_ideal
    assert [r.settings["sensing"].encoder_phase for r in run["quantised"]] == [0.0, 0.5]
    assert set(run["ideal_metrics"]) == METRICS and len(run["quantised_metrics"]) == 2
    # The table is computed from these very runs: the same ideal value, formatted.
    value = run["ideal_metrics"][experiments["pd_20_1cm"].metric]
    assert table.set_index("id").loc["pd_20_1cm", "ideal"] == f"{value:.3g} %"
    assert isinstance(thesis.reproduce(quick=True, phases=(0.5,), ids=("pd_4_1cm",)),
                      pd.DataFrame)                               # default: the table only


# -- the command line: a summary first, the full table on request --------------------------------

def test_spread_cells_read_as_sentences():
    inf = float("inf")
    # the library's spread sentence (frictionlib.text.spread_text): the unit once, the count
    # of phases that never reached it after "; " with its reason in parentheses
    assert thesis.spread_cell([inf, inf, inf], "s") == "never reached in any of the 3 phases"
    assert thesis.spread_cell([0.2, 0.2], "%") == "0.2 % in both phases"
    assert thesis.spread_cell([1.0, inf], "s") == "1 s; never reached in 1 of 2 phases"
    assert thesis.spread_cell([0.001, 0.003, 0.002], "m") == "2 [1–3] mm"
    assert thesis.spread_cell([], "m") == "—"
    assert thesis.spread_cell([float("nan"), 3.0, 3.0], "count") == "3 in both phases"


def test_cells_print_through_frictionlib_text():
    inf = float("inf")
    assert thesis._fmt(0.00123, "m") == "1.23 mm" and thesis._fmt(3.0, "count") == "3"
    assert thesis._fmt(float("nan"), "%") == "—" and thesis._fmt(None, "s") == "—"
    # the library's sentence for +∞ (it read "not reached" before frictionlib.text served it)
    assert thesis._fmt(inf, "s") == "never reached"
    assert thesis._fmt(inf, "s", thesis.NEVER_WHY["rise_time"]) == \
        "never reached (stays below 90 % of the step)"
    assert thesis.spread_cell([inf, inf], "s", "why") == \
        "never reached in any of the 2 phases (why)"


def test_summary_keeps_a_number_with_its_unit():
    # The non-breaking space between a number and "%" was never written: the pattern ended
    # the unit with \b, which needs a word character on one side, and "%" is none.
    rows = pd.DataFrame([dict(id="b", claim="a claim long enough to wrap " * 2,
                              thesis="≈ 30 %", ideal="28.3 %", quantised="0.2 [0.1–0.3] mm",
                              verdict="differs", why="")])
    out = thesis.summary(rows, width=40)
    # after a range (text.spread_text's "median [min–max] unit") the bracket carries the unit
    assert "30\u00a0%" in out and "28.3\u00a0%" in out and "0.3]\u00a0mm" in out
    # at every width no line starts with a unit torn from its number
    for width in range(30, 61):
        lines = thesis.summary(rows, width=width).splitlines()
        assert not any(line.lstrip().startswith(("%", "mm")) for line in lines), width


def test_progress_ends_at_the_last_row():
    calls = []
    thesis.reproduce(quick=True, phases=(0.5,), ids=("pd_20_1cm",),
                     progress=lambda i, n, name: calls.append((i, n, name)))
    n = calls[0][1]
    assert calls[-1] == (n, n, "done") and [c[0] for c in calls[:-1]] == list(range(n))


def test_reproduce_cli_prints_a_summary_that_fits_100_columns(tmp_path, monkeypatch, capsys):
    # The CLI on a small subset (same code path as the full run): summary lines ≤ 100 columns,
    # the rows that differ with their reason, the full table in --out.
    real = thesis.reproduce
    monkeypatch.setattr(thesis, "reproduce",
                        lambda **kw: real(phases=(0.5,), ids=("pd_10_10cm", "pd_4_1cm"), **kw))
    parser = __import__("frictionlib.cli", fromlist=["build_parser"]).build_parser()
    out_file = tmp_path / "table.csv"
    args = parser.parse_args(["reproduce", "--quick", "--out", str(out_file)])
    assert thesis.run_cli(args) == 0
    text = capsys.readouterr().out
    assert max(len(line) for line in text.splitlines()) <= 100
    assert "Rows that differ or fail:" in text and "pd_10_10cm" in text and "ERRATA E5" in text
    assert "inf" not in text and "nan" not in text
    full = __import__("pandas").read_csv(out_file)
    assert {"pd_10_10cm", "pd_4_1cm", "ki"} <= set(full.id)
    args = parser.parse_args(["reproduce", "--quick", "--format", "markdown"])
    thesis.run_cli(args)
    assert capsys.readouterr().out.startswith("| figure | id |")
