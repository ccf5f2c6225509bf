"""Experiments of notebook 02 (frictionlib.studies.phenomena): friction phenomena, ch. 2 and 4."""


import numpy as np
import pandas as pd
import pytest

from frictionlib import Cart, LuGre, design, metrics
from frictionlib import friction as fr
from frictionlib.studies import phenomena as ph

P = LuGre()


def test_classical_curves_and_validation():
    c = ph.classical_curves()
    assert 0.0 in c["v"].to_numpy()
    pos = c[c["v"] > 0]
    # The Stribeck curve starts at F_S (E1 corrected) and dips below it: exact formulas.
    # v = 50 µm/s on the grid: σ2 v ≈ 2e-4 N above F_S.
    assert pos["stribeck"].iloc[0] == pytest.approx(P.Fs, abs=1e-3)
    assert pos["stribeck"].min() < P.Fs
    np.testing.assert_allclose(c["coulomb_viscous"], P.Fc * np.sign(c["v"]) + P.sigma2 * c["v"])
    with pytest.raises(ValueError, match="Fs"):
        ph.classical_curves(Fc=2.0, Fs=1.0)
    with pytest.raises(ValueError, match="v_max"):
        ph.classical_curves(v_max=0.0)


def test_dahl_saturates_at_fc_and_lugre_reaches_fs():
    d = ph.dahl_vs_lugre()
    # Dahl saturates at F_C, LuGre reaches F_S (minus a little, the oscillation is slow).
    assert d["F_dahl"].abs().max() < P.Fc
    assert P.Fc < d["F_lugre"].abs().max() < P.Fs + 0.01   # 0.01 N: σ2 v ≤ 4.6·1.2e-4 N


def test_presliding_matches_the_thesis_order_of_magnitude():
    out = ph.presliding_run()
    # Thesis fig. 5.7: "approximately 3.2e-5 m"; the model gives 3.3e-5 at the first peak,
    # 3.4e-5 at the end of the cycle. 15 %: "approximately" read off a figure.
    assert out["x_first_peak"] == pytest.approx(ph.THESIS["presliding_displacement"], rel=0.15)
    assert out["x_max"] == pytest.approx(ph.THESIS["presliding_displacement"], rel=0.15)
    d = out["data"]
    assert d["v"].abs().max() < P.vs       # never slides: presliding only
    virgin = ph.presliding_virgin_curves()
    up, down = (virgin[virgin.direction == s] for s in (1, -1))
    # The model is odd in v: both directions mirror each other (rounding only).
    np.testing.assert_allclose(up["x"].to_numpy(), -down["x"].to_numpy(), atol=1e-15)


def test_frictional_memory_loop_widens_with_frequency():
    w10 = ph.loop_width(ph.frictional_memory(10.0))
    w25 = ph.loop_width(ph.frictional_memory(25.0))
    assert w25["width"] > 1.3 * w10["width"] > 0       # 0.87 N → 1.53 N measured
    with pytest.raises(ValueError):
        ph.frictional_memory(0.0)
    with pytest.raises(ValueError):
        ph.loop_width(ph.frictional_memory(10.0), 0.9, 0.2)


def test_stick_slip_at_the_thesis_settings_and_substep_independence():
    fine = ph.stick_slip_stats(ph.spring_pull(max_substep=1e-4, duration=16.0))
    coarse = ph.stick_slip_stats(ph.spring_pull(duration=16.0))
    widget = ph.stick_slip_stats(ph.spring_pull(max_substep=2e-3, duration=16.0))
    assert fine["slips"] == coarse["slips"] == widget["slips"] == 3
    assert fine["stick_phases"] == 3
    # Break-away force just above F_S (the spring must also accelerate the cart).
    assert P.Fs < fine["breakaway_mean"] < P.Fs + 0.05
    # Sub-steps of 0.5 ms (notebook) and 2 ms (widget): 2 mN and 0.05 s measured differences
    # against 0.1 ms; these bounds are what the docstrings promise.
    for other in (coarse, widget):
        assert abs(other["breakaway_mean"] - fine["breakaway_mean"]) < 2e-3
        np.testing.assert_allclose(other["slip_times"], fine["slip_times"], atol=0.05)
    with pytest.raises(ValueError):
        ph.spring_pull(stiffness=-1.0)


def test_breakaway_versus_rate():
    rows = ph.breakaway_versus_rate((1.0, 10.0, 100.0))
    # The applied force at break-away rises with the rate (inertia and bristle lag).
    assert np.all(np.diff(rows["applied_at_peak"]) > 0)
    slow = ph.breakaway_force(0.1, preload=1.5)
    assert slow["peak_friction"] == pytest.approx(P.Fs, abs=2e-3)   # quasi-static: F_S
    # From rest or from a 1.5 N preload: the same for slow rates (1 mN: sample grid).
    for r in (1.0, 10.0):
        a, b = ph.breakaway_force(r), ph.breakaway_force(r, preload=1.5)
        assert a["applied_at_peak"] == pytest.approx(b["applied_at_peak"], abs=1e-3)
    with pytest.raises(ValueError, match="preload"):
        ph.breakaway_force(1.0, preload=3.0)


def test_pid_hunting_below_the_linear_limit():
    hunt = metrics.hunting(ph.pid_step_run(ki=400.0, duration=20.0))
    calm = metrics.hunting(ph.pid_step_run(ki=100.0, duration=20.0))
    assert hunt["reversals"] >= 4 and hunt["amplitude"] > 1e-3     # mm-size limit cycle
    assert calm["reversals"] == 0
    fine = metrics.hunting(ph.pid_step_run(ki=400.0, duration=20.0, max_substep=1e-4))
    assert fine["reversals"] == hunt["reversals"]
    # 1 %: the sub-step's effect on the limit-cycle amplitude, as the docstring states.
    assert fine["amplitude"] == pytest.approx(hunt["amplitude"], rel=0.01)


def test_properties_one_and_two_hold():
    table = ph.check_properties(n_inputs=5, duration=0.3)
    assert table["property1"].all() and table["property2"].all()


def test_passivity_search_finds_an_active_burst_below_the_global_bound():
    search = ph.passivity_search(amplitudes=(1e-3, 1e-2), omegas=(10.0, 1000.0),
                                 bursts=(0.3, 2.0), burst_lengths=(2.0,))
    sines = search[search.family == "sine"]
    assert (sines["work"] > 0).all()
    assert search["work"].min() < -1e-4          # −6.2e-4 J measured: not passive
    # With σ2 above the global bound the same burst is dissipative.
    v, h = ph.pulse_cycle(1e-4, 0.5, 2.0, 2e-5)
    assert ph.cycle_work(v, h, friction=LuGre(sigma2=37.2))[-1] > 0


# -- definitions made explicit -------------------------------------------------------------------

CLASSIC_SET = ph.PARAMETER_SETS["classic 1995"]
THESIS_SET = ph.PARAMETER_SETS["thesis §5.4"]


def test_parameter_sets():
    assert CLASSIC_SET == (LuGre.canudas1995(), Cart.canudas1995())
    assert THESIS_SET == (LuGre(), Cart())


def test_presliding_definitions():
    r = ph.presliding_run(displacement="first_ramp")
    assert r["displacement"] == r["x_first_peak"] and "first ramp" in r["definition"]
    assert ph.presliding_run()["displacement"] == r["x_max"]        # the default: cycle max
    # The two readings differ because the cycle does not return the cart (LuGre creeps):
    # 34.4 µm against 33.1 µm at 1.7 N (band: more than 1 µm apart).
    assert r["x_max"] - r["x_first_peak"] > 1e-6
    with pytest.raises(ValueError, match="cycle_max"):
        ph.presliding_run(displacement="end")


def test_stick_slip_definitions_at_the_thesis_settings():
    # The numbers of issue 16 at k = 20 N/m, 0.01 m/s: onset 2.17 N with 1 mm/s, 2.11 N with
    # 0.1 mm/s, peak spring force 2.20 N. Band 5 mN: the 0.5 ms sub-step moves break-away forces
    # by ≤ 2 mN against 0.1 ms (test above).
    run = ph.spring_pull(duration=16.0)
    onset = ph.stick_slip_stats(run, v_threshold=1e-3)
    early = ph.stick_slip_stats(run, v_threshold=1e-4)
    peak = ph.stick_slip_stats(run, definition="peak")
    assert onset["breakaway"][0] == pytest.approx(2.17, abs=5e-3)
    assert early["breakaway"][0] == pytest.approx(2.11, abs=5e-3)
    assert peak["breakaway"][0] == pytest.approx(2.20, abs=5e-3)
    # The peak does not depend on the threshold; the onset does.
    np.testing.assert_allclose(early["peak_force"][:1], onset["peak_force"][:1], atol=5e-3)
    assert (onset["peak_force"] >= onset["onset_force"]).all()
    with pytest.raises(ValueError, match="onset"):
        ph.stick_slip_stats(run, definition="mean")


def test_breakaway_definitions_and_thresholds():
    base = ph.breakaway_force(1.0)
    # The largest friction up to the stop grows with the stop (σ2 v at 0.2 m/s adds 0.9 N);
    # the first peak and the applied force at slip do not depend on it (identical runs up to
    # the first stop: equal to rounding).
    later = ph.breakaway_force(1.0, stop_velocity=0.2)
    assert later["peak_friction"] > base["peak_friction"] + 0.5
    assert later["first_peak_friction"] == base["first_peak_friction"]
    assert later["applied_at_slip"] == base["applied_at_slip"]
    # A lower slip threshold is crossed earlier, at a lower applied force.
    early = ph.breakaway_force(1.0, slip_velocity=1e-3)
    assert early["applied_at_slip"] < base["applied_at_slip"]
    # The first peak is the break-away of the friction: just below F_S at 1 N/s (2.147 N).
    assert LuGre().Fs - 0.01 < base["first_peak_friction"] < LuGre().Fs
    for name in ph.BREAKAWAY_DEFINITIONS:
        r = ph.breakaway_force(3.0, definition=name)
        assert r["breakaway"] == r[name] and r["definition"] == ph.BREAKAWAY_DEFINITIONS[name]
    with pytest.raises(ValueError, match="applied_at_slip"):
        ph.breakaway_force(1.0, definition="breakaway")
    with pytest.raises(ValueError, match="slip_velocity"):
        ph.breakaway_force(1.0, slip_velocity=0.1)          # above the stop
    with pytest.raises(ValueError, match="peak_drop"):
        ph.breakaway_force(1.0, peak_drop=0.0)


def test_breakaway_falls_with_rate_for_the_classic_set_and_rises_for_the_thesis_set():
    # Issue 16: with the force applied when sliding begins (v > v_s, the thesis's wording),
    # the classic set of Canudas de Wit et al. (1995) gives the textbook result — the
    # break-away force decreases with the force rate over 0.1–30 N/s (1.49 → 1.09 N
    # measured) — and the thesis's §5.4 set the opposite (2.18 → 2.71 N).
    rates = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)
    classic = ph.breakaway_versus_rate(rates, friction=CLASSIC_SET[0], cart=CLASSIC_SET[1])
    thesis = ph.breakaway_versus_rate(rates, friction=THESIS_SET[0], cart=THESIS_SET[1])
    c, t = ph.breakaway_trend(classic), ph.breakaway_trend(thesis)
    assert c["trend"] == "decreases" and c["first"] - c["last"] > 0.3
    assert t["trend"] == "rises" and t["last"] - t["first"] > 0.3
    # The first friction peak falls with the rate for both sets (thesis: by 2 %).
    assert ph.breakaway_trend(classic, "first_peak_friction")["trend"] == "decreases"
    assert ph.breakaway_trend(thesis, "first_peak_friction")["trend"] == "decreases"
    with pytest.raises(ValueError, match="fewer than two"):
        ph.breakaway_trend(classic, low=100.0, high=200.0)


def test_hysteresis_width_of_a_known_loop():
    # An ellipse v = 1.5 + cos θ, F = 2 + 0.1 sin θ: the branches differ by 0.2 sin θ at
    # the same v, largest (0.2 N) at the mean velocity.
    theta = np.linspace(0.0, 2 * np.pi, 4001)
    frame = pd.DataFrame({"v": 1.5 + np.cos(theta), "F": 2.0 - 0.1 * np.sin(theta)})
    w = ph.hysteresis_width(frame)
    assert w["width"] == pytest.approx(0.2, rel=1e-4)
    assert w["v_at_width"] == pytest.approx(1.5, abs=0.005)
    with pytest.raises(ValueError):
        ph.hysteresis_width(frame, 0.9, 0.1)


@pytest.mark.parametrize("name", ph.PARAMETER_SETS)
def test_classic_memory_loop_widens_with_frequency(name):
    # v = 1e-3 (cos ωt + 1.5) m/s never reverses: the loop is the frictional lag alone, wider
    # at higher ω for both sets (classic 0.008, 0.069, 0.117 N; thesis 0.0003, 0.0032, 0.0065 N).
    friction, _ = ph.PARAMETER_SETS[name]
    widths = [w["width"] for w in ph.classic_memory(friction)["widths"].values()]
    assert widths[0] < widths[1] < widths[2]
    with pytest.raises(ValueError, match="shape"):
        ph.frictional_memory(10.0, shape="square")


@pytest.fixture(scope="module")
def classic_runs():
    return {name: ph.classic_runs(*pair) for name, pair in ph.PARAMETER_SETS.items()}


def test_classic_presliding_below_break_away(classic_runs):
    # Ramped to ±0.95 F_S without pauses both sets stay in presliding (|v| < v_s, x of tens of
    # µm). Held there for 1 s the classic set creeps into sliding (0.95 F_S > F_C, and its
    # Stribeck slope is steep): the cart runs away (0.61 m); the thesis set creeps by 8 µm.
    for name, r in classic_runs.items():
        friction = ph.PARAMETER_SETS[name][0]
        assert r["presliding"]["data"]["v"].abs().max() < friction.vs
        assert 1e-5 < r["presliding"]["x_max"] < 1e-4
    assert classic_runs["classic 1995"]["held"]["x_max"] > 0.01
    assert classic_runs["thesis §5.4"]["held"]["x_max"] < 1e-4


def test_classic_stick_slip(classic_runs):
    # k = 2 N/m pulled at 0.1 m/s: the classic set sticks and slips regularly (3 slips in 25 s,
    # equal break-away forces to 1 mN, period 6.4 s); the thesis set breaks away once and
    # then slides steadily — its viscous σ2 = 4.6 N·s/m outweighs the Stribeck drop — with
    # the spring force at F_ss(0.1 m/s) = F_C + 0.1 σ2 = 2.46 N.
    c = classic_runs["classic 1995"]["stick_slip"]
    assert c["slips"] >= 3 and np.ptp(c["onset_force"]) < 1e-3
    assert np.ptp(np.diff(c["slip_times"])) < 0.05
    t = classic_runs["thesis §5.4"]
    assert t["stick_slip"]["slips"] == 1
    assert t["spring"]["spring_force"].iloc[-1] == pytest.approx(
        float(fr.steady_state_friction(LuGre(), 0.1)), abs=0.01)


def test_classic_pid_hunting(classic_runs):
    # Kp = 3, Ki = 4, Kv = 6 on a 1 m step: with the classic set a limit cycle (equal
    # intervals between error reversals, 12.2 s measured, within 2 %); with the thesis set
    # the cart hunts too but sticks longer each time (intervals grow by ≈ 1.4×).
    gaps = np.diff(classic_runs["classic 1995"]["reversal_times"])
    late = gaps[len(gaps) // 2:]
    assert len(late) >= 3 and np.ptp(late) < 0.02 * late.mean()
    assert classic_runs["classic 1995"]["hunting"]["late_reversals"] >= 3
    thesis_gaps = np.diff(classic_runs["thesis §5.4"]["reversal_times"])
    assert len(thesis_gaps) >= 4 and np.all(np.diff(thesis_gaps[-4:]) > 0)
    # The linear loop s³ + (Kv + σ2) s² + Kp s + Ki (unit mass) is stable: Routh–Hurwitz.
    assert design.pid_routh_limit(3.0, 6.0, m=1.0, sigma2=0.4) > 4.0
