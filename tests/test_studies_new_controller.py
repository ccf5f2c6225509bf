"""frictionlib.studies.new_controller: the experiments of notebook 07 (thesis ch. 7)."""

import math

import numpy as np
import pandas as pd
import pytest

from frictionlib import Sensing, metrics
from frictionlib.studies import new_controller as nc
from frictionlib.text import sentinels

RES = Sensing().resolution  # one encoder count, 45.4 µm


# -- design ----------------------------------------------------------------------------------

@pytest.mark.parametrize("pole", [-4 + 4j, -10 + 10j, -2 + 7j])
def test_design_summary_closed_form_equals_scipy(pole):
    s = nc.design_summary(pole)
    # Both solve the same 2×2 linear system: they agree to rounding (entries are O(1)).
    assert s["max_difference"] < 1e-12
    assert s["residual"] < 1e-12
    assert np.all(s["P_eigenvalues"] > 0)


def test_design_summary_errata_e5():
    s = nc.design_summary(-4 + 4j)
    assert (s["alpha"], s["beta"]) == (-64.0, -16.0)
    assert s["k_i"] == pytest.approx(-3.125, rel=1e-12)        # exact arithmetic, rounding only
    assert s["k_i_without_m"] == pytest.approx(-6.25, rel=1e-12)


def test_lyapunov_derivative_samples_cross_term():
    for kw in (dict(v_max=0.1), dict(v_max=0.0, e2_max=1e-3)):
        u = nc.lyapunov_derivative_samples(n=300, seed=3, **kw)
        scale = u.Udot_theorem.abs().max()
        # Evaluated from the plant, the controller's voltage and q(e): equal to the theorem's
        # closed form up to rounding of terms of size `scale` (measured ≈ 1e-15 relative).
        assert (u.Udot_corrected - u.Udot_theorem).abs().max() < 1e-10 * scale
        assert (u.Udot_printed - u.Udot_theorem - u.cross_term).abs().max() < 1e-10 * scale
        assert (u.Udot_corrected <= 0).all()
    # At rest the cross term of the printed sign makes U̇ > 0 in a large share of states
    # (measured 0.47: the cross term is odd in z̃ and dominates −eᵀTe); 0.3 leaves room for
    # the sampling of 300 states.
    assert (u.Udot_printed > 0).mean() > 0.3


def test_lyapunov_derivative_samples_rejects_bad_input():
    with pytest.raises(ValueError):
        nc.lyapunov_derivative_samples(n=0)
    with pytest.raises(ValueError):
        nc.lyapunov_derivative_samples(v_max=0.5)    # above the cut-off the observer is reset


# -- U(t) along a run ------------------------------------------------------------------------

def test_lyapunov_function_non_increasing_under_ideal_sensing():
    # Theorem 7.2 with ERRATA E8: dU/dt = −eᵀTe − γpz̃² ≤ 0 in continuous time. The run samples
    # at 20 kHz with the exact ẑ update, so U may rise by an integration error: measured
    # 4.6e-6 U(0) while U falls by six decades (9e-7 U(0)). 1e-4 U(0) allows a factor 20 for
    # other platforms' rounding; U(end) < 1e-5 U(0) a factor 10.
    result, U = nc.ideal_lyapunov_run(-4 + 4j, step=0.01)
    assert list(U.columns) == ["t", "V", "observer", "U"]
    assert np.all(np.isfinite(U.U)) and U.U.min() >= 0
    assert metrics.largest_rise(U.U) <= 1e-4 * U.U.iloc[0]
    assert U.U.iloc[-1] < 1e-5 * U.U.iloc[0]
    # Preconditions of the theorem held along the run (observer integrated, no saturation).
    assert result.data.v.abs().max() < 0.1 and result.data.u_cmd.abs().max() < 24.0


# -- settings, runs, metrics, claims ---------------------------------------------------------

def test_run_uses_the_registry_settings():
    # The thesis's apparatus per controller (thesis.APPARATUS), at the thesis's rate.
    r = nc.run("new", "1 cm", 0.05)
    s = r.settings["sensing"]
    assert r.settings["sample_rate"] == 5000.0
    assert (s.velocity_every, s.filter_a, s.encoder_phase) == (25, 60.0, nc.E2_PHASE)
    # At 10 kHz the velocity is still estimated every 5 ms; "ideal" is exact sensing.
    assert nc.run("DF", "1 cm", 0.05, sample_rate=10000.0).settings["sensing"].velocity_every == 50
    assert nc.run("DF", "1 cm", 0.05, sensing="ideal").settings["sensing"].is_ideal
    ctrl = nc.run("PD", "1 cm", 0.05, pole=-10 + 10j).settings["controller"]
    assert ctrl.k1 == pytest.approx(400.0)                      # 2·(10² + 10²), eq. (6.2)


def test_run_rejects_bad_names():
    with pytest.raises(ValueError):
        nc.run("MPC", "1 cm", 0.1)
    with pytest.raises(ValueError, match="no control rate"):  # a kind after the thesis
        nc.run("LQR", "1 cm", 0.1)
    with pytest.raises(ValueError):
        nc.run("PD", "2 km", 0.1)


def test_compare_and_claims():
    assert nc.compare("a", "x", "a", 1.0, "b", 2.0).holds
    assert not nc.compare("a", "x", "a", 1.95, "b", 2.0).holds      # within the 10 % margin
    assert nc.compare("a", "x", "a", -1.0, "b", 2.0).holds          # magnitudes
    assert nc.compare("a", "t", "a", 1.0, "b", float("nan")).holds  # never = ∞
    assert not nc.compare("a", "t", "a", float("nan"), "b", 1.0).holds
    assert "never" in str(nc.compare("a", "t", "a", 1.0, "b", float("nan")))
    t = np.linspace(0, 1, 11)
    hunting = pd.DataFrame({"t": t, "x_d": 1.0, "x": [0, .6, 1.1, .9, 1.1, .9, 1.1, .9, 1, 1, 1]})
    still = hunting.assign(x=[0, .6, .9, .95, .99, .999, 1, 1, 1, 1, 1])
    assert nc.hunts("h", hunting).holds and not nc.no_hunting("h", hunting).holds
    assert nc.no_hunting("n", still).holds and not nc.hunts("n", still).holds


def test_metrics_table_and_thesis_values():
    r = nc.run("PD", "1 cm", 1.0, pole=-10 + 10j)
    table = nc.metrics_table({"PD": r})
    assert {"ss_error_pct", "rise_time_s", "reversals"} <= set(table.columns)
    assert nc.thesis_values("7.1")["PD"]["value"] == 35.0
    with pytest.raises(ValueError):
        nc.thesis_values("9.9")


# -- ERRATA E2 and E3 by simulation ----------------------------------------------------------

def test_e2_regression_at_phase_0_7():
    _, table = nc.e2_regression(phase=0.7)
    c, p = table.loc["corrected"], table.loc["printed"]
    # Corrected: breaks away (measured 9.54 s) and settles near
    # 1 cm (measured 10.25 mm). ±1.5 s and 5 % of the step (11 counts; quantised steady states
    # depend on the phase by a few counts) are bands, not fits.
    assert 8.0 < c.breakaway_s < 11.0
    assert abs(c.final_x_mm - 10.0) < 0.5 and c.at_rest_last_2s
    # Printed: the encoder never sees a count (measured max |x| 8.7 µm < 45.4 µm).
    assert math.isnan(p.breakaway_s) and p.max_x_um < 1e6 * RES


def test_e2_below_phase_0_53_neither_breaks_away():
    _, table = nc.e2_regression(phase=0.5)
    assert table.breakaway_s.isna().all()
    # Why: presliding (≤ F_S/σ0 = 21.5 µm) stays short of the first count, (1 − φ)·res.
    assert (table.max_x_um < table.first_count_um).all()
    assert nc.first_count_distance(0.5) == pytest.approx(0.5 * RES)
    with pytest.raises(ValueError):
        nc.first_count_distance(1.0)


def test_e3_feedforward():
    _, table = nc.e3_comparison(-10 + 10j)
    corrected, printed = table.max_error_mm.iloc[0], table.max_error_mm.iloc[1]
    # ERRATA E3: ≈ 0.01 mm with m ẍ_d, ≈ 0.26 mm with ẍ_d (measured 0.0093 and 0.259 mm);
    # bands of a factor 2 and 20 % around those values.
    assert corrected < 0.02
    assert 0.2 < printed < 0.32


def test_filter_placement_effect_compares_the_two_readings_of_7_4_3():
    table = nc.filter_placement_effect(phases=(0.5,), duration=3.0)
    row = table.loc[0.5]
    # The same runs as nc.run with the APPARATUS setting ("estimate") and the other reading.
    ref = nc.run("DF", "10 cm", 3.0, phase=0.5, pole=-4 + 4j)
    assert row["estimate_mm"] == pytest.approx(
        1e3 * (ref.data.x - ref.data.x_d)[ref.data.t >= ref.data.t.iloc[-1] - 1.0].mean(),
        rel=1e-12)                                              # the same arithmetic
    assert row["difference_mm"] == row["every_cycle_mm"] - row["estimate_mm"]
    # Both stop ~3 mm past the 10 cm target (fig. 7.1, ≈ 2 %); the readings differ by a
    # fraction of a mm (measured −0.44 mm at phase 0.5): more than one encoder count
    # (45.4 µm) apart, less than the 3 mm error itself.
    assert 2.0 < row["estimate_mm"] < 4.0 and 2.0 < row["every_cycle_mm"] < 4.0
    assert RES * 1e3 < abs(row["difference_mm"]) < 1.0
    with pytest.raises(ValueError, match="empty"):
        nc.filter_placement_effect(phases=())


def test_readable_tables_say_never_and_no_limit_cycle():
    # C-O-A-L at k1 = 350 on 10 cm approaches slowly without reversing (notebook 07 §6): its
    # limit cycle is "no limit cycle", not the 4 mm the error still moves over the last half.
    coal = nc.run("COAL", "10 cm", 5.0)
    table = nc.metrics_table({"C-O-A-L 10 cm": coal})
    assert table.loc["C-O-A-L 10 cm", "reversals"] == 0
    assert table.loc["C-O-A-L 10 cm", "limit_cycle_um"] == 0.0
    shown = nc.readable(table)
    assert shown.loc["C-O-A-L 10 cm", "limit_cycle_um"] == "no limit cycle"
    _, e2 = nc.e2_regression(phase=0.5, duration=2.0)
    shown = nc.readable(e2)
    assert shown.loc["printed", "breakaway_s"] == nc.NEVER_COLUMNS["breakaway_s"]
    assert shown.loc["printed", "at_rest_last_2s"] == "yes"
    summary = nc.readable(nc.regulator_summary({"7.3": {"PD": nc.run("PD", "1 cm", 1.0,
                                                                    pole=-10 + 10j)}}))
    assert summary.iloc[0]["thesis_ss_error_pct"] == "—"       # the thesis's claim is in words
    assert summary.iloc[0]["time_to_90pct_s"] == "never reached (90 %)"
    for frame in (shown, summary):
        assert sentinels(frame.to_string()) == []
