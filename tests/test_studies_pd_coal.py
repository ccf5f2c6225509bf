"""Experiment functions of notebook 06 (frictionlib.studies.pd_coal)."""

import math
import re

import pytest

from frictionlib import design, metrics
from frictionlib.controllers import PD
from frictionlib.studies import pd_coal as s
from frictionlib.text import sentinels


def test_pd_step_error_matches_the_coulomb_oscillator():
    # Ideal sensing, −4±4i, 10 cm: |e| ≤ F_S/k1 always; the underdamped approach overshoots
    # F_C/k1 and stops at the oscillator's first extremum (28.28 %, fig. 6.1 "about 30 %").
    r = s.pd_step(-4 + 4j, 0.1, duration=5.0)
    band = design.static_error_band(64.0, 0.1)
    err = abs(s.metrics.steady_state_error(r)["percent"])
    assert err <= band["high_pct"]
    # 0.25 pp: the Stribeck excess F_S − F_C, ignored by the prediction, shifts the stop by
    # well under a quarter of (F_S − F_C)/k1 = 2.3 pp (tests/test_controllers.py).
    assert err == pytest.approx(design.pd_stop_prediction(-4 + 4j, 0.1)["percent"], abs=0.25)
    assert band["high"] == pytest.approx(2.15 / 64.0)
    assert design.pd_stop_prediction(-4 + 4j, 0.01)["percent"] == 100.0  # k1·1 cm < F_S


def test_pd_error_vs_poles_shrinks_with_gain():
    df = s.pd_error_vs_poles(b=(4, 13, 20), steps=(0.01,), duration=4.0)
    assert list(df.k1) == pytest.approx([64.0, 676.0, 1600.0])
    assert df.error_pct.abs().is_monotonic_decreasing
    assert df.error_pct.abs().iloc[0] > 99.0  # F_S/k1 = 3.4 cm > 1 cm: the cart never moves


def test_bad_inputs_raise():
    with pytest.raises(ValueError):
        s.pd_step(4 + 4j)
    with pytest.raises(ValueError):
        s.pd_step(-4 + 4j, step=0.0)
    with pytest.raises(ValueError):
        s.coal_step(step=0.0)
    with pytest.raises(ValueError):
        s.coal_step(sensing="noisy")
    with pytest.raises(ValueError):
        s.chapter6_table(ids=("no_such_row",))


def test_k_effect_is_small():
    out = s.k_effect(duration=2.0)
    # Thesis fig. 6.9: "the same"; 20 µm is under half an encoder count (45 µm).
    assert out["max_dx"] < 20e-6
    assert set(out["results"]) == {1e-3, 1e-5}


def test_phase_spread_and_text():
    df = s.phase_spread(lambda ph: s.coal_step(step=0.01, duration=1.0, sensing="quantised",
                                               phase=ph), phases=(0.0, 0.5))
    assert list(df.phase) == [0.0, 0.5]
    assert {"error_pct", "reversals", "du_rms"} <= set(df.columns)


def test_notebook_lines_print_through_frictionlib_text():
    # Notebook 06 printed these with its own f-strings: "error -36.81 %" (a hyphen for the
    # minus) and "never reached (90 % within 5 s)"; they are the library's rule now.
    stuck = s.pd_step(-4 + 4j, 0.01, duration=1.0)   # k1·1 cm < F_S: never breaks away
    pct = s.metrics.steady_state_error(stuck)["percent"]
    assert pct < -99      # k1·1 cm = 0.64 N < F_S: presliding alone, well under 1 % of the step
    assert s.error_text(stuck) == s.error_text(pct) == f"−{abs(pct):.3g} %"
    assert s.error_text(0.0) == "+0 %" and s.error_text(None) == "—"
    assert s.pd_gains_text(-13 + 13j) == "poles −13 ± 13i: k1 = 676.0 N/m, k2 = 47.4 N·s/m"
    assert s.g_poles_text(350, 450).endswith("1/s: real, over-damped")
    assert "complex" in s.g_poles_text(3e4, 450)
    slow = s.coal_step(k1=100, duration=1.0)               # far from 90 % after 1 s
    line = s.coal_metrics_text(slow)
    assert line.startswith("error −") and "hunting reversals 0" in line
    assert "rise time never reached (stays below 90 % of the step in the 1 s run)" in line
    for shown in (line, s.pd_gains_text(-4 + 4j), s.g_poles_text(350, 450)):
        assert not re.search(r"-\d", shown) and not sentinels(shown), shown


def test_phase_spread_display_words_every_cell():
    df = s.phase_spread(lambda ph: s.coal_step(k1=100, step=0.01, duration=1.0,
                                               sensing="quantised", phase=ph),
                        phases=(0.0, 0.5))
    out = s.phase_spread_display(df, duration=1.0)
    assert list(out.columns) == list(df.columns) and out.map(type).eq(str).all().all()
    assert (out.rise_time == "never reached (stays below 90 % of the step in the 1 s run)").all()
    cells = " ".join(out.to_numpy().ravel())
    assert not re.search(r"-\d", cells) and not sentinels(cells), cells
    # a run that never got half-way has no limit cycle to measure
    never = df.assign(amplitude=math.nan, rise_time=2.0)
    shown = s.phase_spread_display(never)
    assert (shown.amplitude == "— (never got half-way)").all()
    assert (shown.rise_time == "2.00 s").all()
    assert s.phase_spread_display(df).rise_time.iloc[0] == \
        "never reached (stays below 90 % of the step)"


def test_raw_velocity_roughens_zhat():
    out = s.zhat_through_reversals(duration=3.5)  # one reversal at t = π/2
    tv = {k: metrics.zhat_sign_changes(r)["total_variation"] for k, r in out.items()}
    # A smooth ẑ swings about 2 F_S/σ0 = 43 µm per reversal; the raw estimate at least doubles it.
    assert tv["raw"] > 2 * tv["ideal"]
    assert metrics.zhat_sign_changes(out["ideal"])["z_hat"] == 1


def test_reversal_metrics_show_pd_stick_slip():
    r = s.sine_run(PD.from_poles(-2 + 4j), duration=6.0)
    m = s.reversal_metrics(r)
    assert m["time_stuck"] > 0.5 and m["lag"] > 0.0


def test_chapter6_table_subset():
    table, runs = s.chapter6_table(phases=(0.0,), ids=("pd_4_10cm", "pd_13_1cm"))
    assert list(table.id) == ["pd_4_10cm", "pd_13_1cm"]
    assert table.holds_ideal.all()  # ≈ 30 % within the reproduce() band of max(2 pp, 25 %)
    assert len(runs["pd_4_10cm"]["quantised"]) == 1


def test_chapter6_table_reuses_the_reproduction_runs():
    # pd_20_1cm is "< pd_13_1cm": both must be among ids, and the verdict is reproduce()'s.
    table, runs = s.chapter6_table(phases=(0.5,), ids=("pd_13_1cm", "pd_20_1cm"))
    full = s.th.reproduce(quick=True, phases=(0.5,), ids=("pd_20_1cm",)).set_index("id")
    row = table.set_index("id").loc["pd_20_1cm"]
    assert (full.loc["pd_20_1cm", "verdict"] == "holds") == row["holds_quantised"]
    assert row["thesis"] == "< pd_13_1cm"
    assert set(runs["pd_20_1cm"]) >= {"ideal", "quantised"}
    with pytest.raises(ValueError, match="not among ids"):
        s.chapter6_table(phases=(0.5,), ids=("pd_20_1cm",))


def test_chapter6_rows_say_why_they_differ_and_read_as_words():
    # fig. 6.5 "truncated at the 24 V limit": the ideal voltage peaks a hair below 24 V, the
    # 8-bit DAC's top level is 23.81 V: the claim holds with the quantised apparatus only.
    # fig. 6.22 "very slow" at k1 = 100: the C-O-A-L never reaches 90 % of 10 cm in 5 s.
    table, _ = s.chapter6_table(phases=(0.0,), ids=("pd_20_1cm_u", "coal_10cm",
                                                    "coal_k100_slow"))
    rows = table.set_index("id")
    assert not rows.loc["pd_20_1cm_u", "holds_ideal"] and rows.loc["pd_20_1cm_u",
                                                                     "holds_quantised"]
    assert rows.loc["pd_20_1cm_u", "why"].startswith("agrees with the quantised apparatus only")
    assert rows.loc["coal_k100_slow", "ideal"] == math.inf
    # the thesis table's sentence (frictionlib.thesis.spread_cell), with the run's length
    never = "never reached (stays below 90 % of the step in the 5 s run)"
    assert rows.loc["coal_k100_slow", "quantised"] == never
    shown = s.chapter6_display(table).set_index("id")
    assert shown.loc["pd_20_1cm_u", ["ideal sensing", "quantised sensing"]].tolist() == \
        ["differs", "agrees"]
    assert shown.loc["coal_k100_slow", "ideal"] == never
    # a count and a fraction print bare (frictionlib.thesis.shown_unit)
    assert shown.loc[["coal_10cm", "pd_20_1cm_u"], "thesis"].tolist() == ["> 0", "> 0"]
    # The simulated C-O-A-L does not hunt at 10 cm with either sensing (notebook 08 asks why).
    assert shown.loc["coal_10cm", "why"].startswith("neither sensing reproduces it")
    assert sentinels(shown.to_string()) == [] and sentinels(shown.to_html(), html=True) == []
