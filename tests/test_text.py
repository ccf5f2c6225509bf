"""frictionlib.text: numbers in words, verdicts as words, and the sentinel finder."""

import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import text

NAN, INF = math.nan, math.inf


@pytest.mark.parametrize("value", [None, NAN, INF, -INF, np.float64("nan"), pd.NA,
                                   complex(NAN, 0)])
def test_missing_values(value):
    assert text.is_missing(value)


@pytest.mark.parametrize("value", [0.0, -1.5, 3, np.int64(2), True, "text", np.float32(1e30)])
def test_present_values(value):
    assert not text.is_missing(value)


def test_fmt_number_uses_a_true_minus_and_words_for_the_undefined():
    assert text.fmt_number(-0.5, ".2f") == "−0.50"
    assert text.fmt_number(1234.5, "{:.3g}") == "1.23e+03"
    assert text.fmt_number(NAN) == text.DASH
    assert text.fmt_number(INF, missing="not defined") == "not defined"
    with pytest.raises(ValueError, match="boolean"):
        text.fmt_number(True)
    with pytest.raises(ValueError, match="format"):
        text.fmt_number(1.0, fmt=3)


def test_fmt_quantity():
    assert text.fmt_quantity(0.1692, "s") == "0.169 s"
    assert text.fmt_quantity(0.0, "µm") == "0 µm"
    assert text.fmt_quantity(4.1e-3, "mm", fmt=".1f", scale=1e3) == "4.1 mm"
    assert text.fmt_quantity(3.0) == "3"
    assert text.fmt_quantity(NAN, "s") == text.NEVER
    assert text.fmt_quantity(INF, "s", never="never (within 5 s)") == "never (within 5 s)"
    assert text.fmt_quantity(INF, "s", why="stays below 90 % of the step") == \
        "never reached (stays below 90 % of the step)"


@pytest.mark.parametrize("value", [None, NAN, -INF, pd.NA, np.float32("nan")])
def test_fmt_quantity_missing_is_for_does_not_apply(value):
    # thesis and benchmark cells: NaN is "does not apply" ("—"), only +∞ "never reached (why)"
    assert text.fmt_quantity(value, "s", never="never reached (why)", missing=text.DASH) == \
        text.DASH


@pytest.mark.parametrize("value", [INF, np.float64("inf"), np.float32("inf")])
def test_fmt_quantity_missing_leaves_plus_infinity_to_never(value):
    assert text.fmt_quantity(value, "s", never="never reached (why)", missing=text.DASH) == \
        "never reached (why)"


def test_verdict_words():
    assert [text.verdict_word(v) for v in (True, False, np.bool_(True), None)] == \
        ["agrees", "differs", "agrees", text.DASH]
    assert text.yes_no(np.bool_(False)) == "no"
    assert text.yes_no(True, yes="SPR", no="not SPR") == "SPR"
    for bad in (1, 0.0, "True", NAN):
        with pytest.raises(ValueError, match="not a boolean"):
            text.verdict_word(bad)
        with pytest.raises(ValueError, match="not a boolean"):
            text.yes_no(bad)


def test_spread_text_median_and_range():
    assert text.spread_text([1.0, 3.0, 2.0]) == "2 [1–3]"
    assert text.spread_text([0.25, 0.5], fmt=".2f", unit="V") == "0.38 [0.25–0.50] V"
    # A negative bound: "to" so that the range's dash is not read as a minus sign.
    assert text.spread_text([-16.3, 0.5], fmt=".3g", unit="%") == "−7.9 [−16.3 to 0.5] %"


def test_spread_text_counts_the_phases_that_never_reach():
    assert text.spread_text([3.0, NAN, 2.0, INF], fmt=".3g", unit="s") == \
        "2.5 [2–3] s; never reached in 2 of 4 phases"
    assert text.spread_text([INF, INF]) == "never reached in any of the 2 phases"
    assert text.spread_text([NAN], never="never settles") == "never settles"
    assert text.spread_text([1.0, NAN], never="no limit cycle", over="runs") == \
        "1; no limit cycle in 1 of 2 runs"
    assert text.spread_text([1.0, INF], unit="s", why="stays below 90 % of the step") == \
        "1 s; never reached in 1 of 2 phases (stays below 90 % of the step)"
    assert text.spread_text([INF, INF, INF], why="why") == \
        "never reached in any of the 3 phases (why)"
    with pytest.raises(ValueError, match="no values"):
        text.spread_text([])


def test_spread_text_says_when_every_phase_gives_the_same():
    assert text.spread_text([0.2, 0.2], unit="%") == "0.2 % in both phases"
    assert text.spread_text([5.0, 5.0, 5.0], unit="s") == "5 s in all 3 phases"
    # equal as printed, not as floats: the reader sees one number
    assert text.spread_text([0.12301, 0.12299]) == "0.123 in both phases"
    assert text.spread_text([0.7], unit="s") == "0.7 s"


def test_spread_text_scales_and_marks_negative_exponents_as_a_range_in_words():
    assert text.spread_text([0.001, 0.003, 0.002], unit="mm", scale=1e3) == "2 [1–3] mm"
    assert text.spread_text([1e-9, 3e-9]) == "2e−09 [1e−09 to 3e−09]"


def test_spread_text_missing_is_for_does_not_apply():
    # thesis and benchmark cells: NaN does not apply (out of the counts), +∞ is never reached
    assert text.spread_text([NAN, NAN], missing=text.DASH) == text.DASH
    assert text.spread_text([], missing=text.DASH) == text.DASH
    assert text.spread_text([1.0, NAN, INF], unit="s", missing=text.DASH) == \
        "1 s; never reached in 1 of 2 phases"
    assert text.spread_text([-INF, 2.0], missing=text.DASH) == "2"


def test_spread_text_counts_excluded_phases_under_their_word():
    diverged = [False, True, False]
    assert text.spread_text([1.0, NAN, 3.0], unit="s", missing=text.DASH,
                            excluded={"diverged": diverged}) == \
        "2 [1–3] s; diverged in 1 of 3 phases"
    assert text.spread_text([NAN, NAN], excluded={"diverged": [True, True]}) == \
        "diverged in both phases"
    assert text.spread_text([NAN], excluded={"diverged": [True]}) == "diverged"
    assert text.spread_text([INF, NAN, 1.0], missing=text.DASH,
                            excluded={"diverged": [False, True, False]}) == \
        "1; never reached in 1 of 3 phases; diverged in 1 of 3 phases"
    with pytest.raises(ValueError, match="2 entries for 3 values"):
        text.spread_text([1.0, 2.0, 3.0], excluded={"diverged": [True, False]})


def test_range_text_reads_as_spread_text_from_the_summary_numbers():
    # the same sentence as spread_text when only the median, min and max were kept
    for values, kw in (([1.0, 3.0, 2.0], {}), ([0.25, 0.5], dict(fmt=".2f", unit="V")),
                       ([-16.3, 0.5], dict(unit="%")), ([0.7], dict(unit="s")),
                       ([0.001, 0.003, 0.002], dict(unit="mm", scale=1e3)),
                       ([1e-9, 3e-9], {})):
        v = np.asarray(values)
        assert text.range_text(np.median(v), v.min(), v.max(), **kw) == \
            text.spread_text(values, **kw)
    # collapsed as printed: one number (the phase count is spread_text's, not known here)
    assert text.range_text(0.123, 0.12299, 0.12301, unit="%") == "0.123 %"


def test_range_text_words_the_undefined():
    assert text.range_text(NAN, 1.0, 2.0) == text.DASH
    assert text.range_text(None, 1.0, 2.0, missing="no runs") == "no runs"
    # a bound that is not a number: a dash of its own, so the range says "to"
    assert text.range_text(1.0, 0.5, INF, unit="%") == "1 [0.5 to —] %"
    assert text.range_text(-2.5, -3.0, -2.0, fmt="+.1f") == "−2.5 [−3.0 to −2.0]"


def test_a_signed_range_reads_to_not_a_dash_before_a_plus():
    # "+0.02–+1.95" runs the dash into the sign: a signed format says "to", as a negative does
    assert text.range_text(0.98, 0.02, 1.95, fmt="+.2f", unit="%") == "+0.98 [+0.02 to +1.95] %"
    assert text.spread_text([0.5, 1.5], fmt="+.1f") == "+1.0 [+0.5 to +1.5]"
    assert text.spread_text([0.5, 1.5], fmt=".1f") == "1.0 [0.5–1.5]"


def test_frame_text_turns_every_cell_into_words():
    df = pd.DataFrame({"t": [0.5, NAN, INF], "ok": [True, False, True], "n": [1, -2, 3],
                       "name": ["a", "b", None]}, index=["r1", "r2", "r3"])
    out = text.frame_text(df, missing={"t": "never reached"},
                          formats={"ok": lambda v: text.verdict_word(v), "t": ".2f"})
    assert list(out.index) == ["r1", "r2", "r3"] and list(out.columns) == list(df.columns)
    assert out["t"].tolist() == ["0.50", "never reached", "never reached"]
    assert out["ok"].tolist() == ["agrees", "differs", "agrees"]
    assert out["n"].tolist() == ["1", "−2", "3"]
    assert out["name"].tolist() == ["a", "b", text.DASH]
    assert text.frame_text(df[["ok"]])["ok"].tolist() == ["yes", "no", "yes"]
    assert text.frame_text(df[["t"]], missing="—")["t"].tolist()[1] == "—"
    # What a reader sees of the frame has no sentinel left, in plain text and in HTML.
    assert text.sentinels(out.to_string()) == []
    assert text.sentinels(out.to_html(), html=True) == []


def test_frame_text_rejects_what_it_cannot_use():
    df = pd.DataFrame({"a": [1.0]})
    with pytest.raises(ValueError, match="columns"):
        text.frame_text(df, formats={"b": ".2f"})
    with pytest.raises(ValueError, match="columns"):
        text.frame_text(df, missing={"b": "never"})
    with pytest.raises(ValueError, match="DataFrame"):
        text.frame_text([1.0])


@pytest.mark.parametrize("line, found", [
    ("rise time nan s", ["nan"]),
    ("inf [inf–inf]", ["inf", "inf", "inf"]),
    ("ratio_at_1s inf", ["inf"]),
    ("SPR: analytic True, numeric False", ["True", "False"]),
    ("x = -inf and +inf", ["-inf", "+inf"]),
    ("value <NA>, time NaT", ["<NA>", "NaT"]),
    ("NaN", ["NaN"]),
    ("information, infinite, Truest, nanometre, inflow", []),
    ("never reached (within 5 s); agrees; differs; yes", []),
    ("`DynamicFeedback(observer_sign=True)` and np.nan and 'False' and \"inf\"", []),
    ("math.inf", []),
])
def test_sentinels_in_plain_text(line, found):
    assert text.sentinels(line) == found


def test_sentinels_in_html():
    html = ("<table><tr><td>NaN</td><td>2.5</td><td>True</td></tr></table>"
            "<code>x = nan</code><pre>False</pre>")
    assert text.sentinels(html, html=True) == ["NaN", "True"]
    assert text.sentinels("<td>2.5 mm</td><td>never reached</td>", html=True) == []


def test_markdown_table_is_the_one_writer():
    # The reproduction table, the benchmark's tables and the EMPS comparison all print
    # through it: a "|" inside a cell would split it, so it reads "/"; numbers are str()-ed.
    lines = text.markdown_table(["id", "claim", "n"],
                                [("a", "x | y", 1), ("b", "2 %", "—")]).splitlines()
    assert lines == ["| id | claim | n |", "|---|---|---|", "| a | x / y | 1 |",
                     "| b | 2 % | — |"]
    assert text.markdown_table(["only"], []) == "| only |\n|---|"
    with pytest.raises(ValueError, match="row 0 has 1 cells, the header 2"):
        text.markdown_table(["a", "b"], [("x",)])
    with pytest.raises(ValueError, match="header is empty"):
        text.markdown_table([], [])


def test_ratio_text_says_diverged_for_inf_and_dash_for_the_rest():
    # The benchmark's ratios (moved from studies.compensators): +∞ means every run diverged;
    # −∞ and None do not apply (−∞ printed "-inf×" once).
    assert text.ratio_text(2.345) == "2.35×"
    assert text.ratio_text(math.inf) == "diverged" and text.ratio_text(math.nan) == "—"
    assert text.ratio_text(-math.inf) == "—" and text.ratio_text(None) == "—"
    assert text.ratio_text(0.5) == "0.5×" and text.ratio_text(-0.5) == "−0.5×"


def test_interval_text_never_prints_two_equal_ends():
    # 05b's 0.1 µm encoder: m = 2 ± 7.6e-07 kg printed "[2, 2]" at 4 digits
    low, high = 2.0 - 1.49e-6, 2.0 + 1.49e-6
    out = text.interval_text(low, high)
    lo, hi = out[1:out.index("]")].split(", ")
    assert lo != hi and float(lo) < 2.0 < float(hi), out
    assert "narrow" in out
    # an ordinary interval keeps its 4 digits and says nothing more
    assert text.interval_text(4.216, 5.86) == "[4.216, 5.86]"
    assert text.interval_text(3.518, 5.502, unit="N") == "[3.518, 5.502] N"


def test_interval_text_says_why_an_interval_has_zero_width():
    assert text.interval_text(4.6, 4.6) == "4.6 exactly (an interval of zero width)"
    assert "fixed" in text.interval_text(2.0, 2.0, why="fixed")


def test_interval_text_words_missing_ends_and_refuses_bad_input():
    assert text.interval_text(NAN, 1.0) == f"[{text.DASH}, 1]"
    with pytest.raises(ValueError, match="above"):
        text.interval_text(2.0, 1.0)
    with pytest.raises(ValueError, match="'g' format"):
        text.interval_text(1.0, 2.0, fmt=".2f")
