"""Experiments of notebook 02 (frictionlib.studies.phenomena): friction phenomena, ch. 2 and 4."""

import math

import numpy as np
import pytest

from frictionlib import LuGre, metrics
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


def test_dahl_is_lugre_with_constant_g_and_no_damping():
    dahl = ph.dahl_model(P.Fc, P.sigma0)
    z = np.linspace(-2e-5, 2e-5, 7)
    v = np.linspace(-0.1, 0.1, 7)
    # Same formula written twice: only rounding differs.
    np.testing.assert_allclose(fr.lugre_zdot(dahl, z, v), fr.dahl_zdot(z, v, P.sigma0, P.Fc),
                               rtol=1e-12, atol=1e-18)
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
    assert ph.pid_routh_limit(64.0, 11.4) == pytest.approx(512.0)
    hunt = metrics.hunting(ph.pid_step_run(ki=400.0, duration=20.0))
    calm = metrics.hunting(ph.pid_step_run(ki=100.0, duration=20.0))
    assert hunt["reversals"] >= 4 and hunt["amplitude"] > 1e-3     # mm-size limit cycle
    assert calm["reversals"] == 0
    fine = metrics.hunting(ph.pid_step_run(ki=400.0, duration=20.0, max_substep=1e-4))
    assert fine["reversals"] == hunt["reversals"]
    # 1 %: the sub-step's effect on the limit-cycle amplitude, as the docstring states.
    assert fine["amplitude"] == pytest.approx(hunt["amplitude"], rel=0.01)


def test_bristle_segments_exact_against_fine_quadrature():
    v = np.array([0.003, -0.01, 0.0, 0.2])
    h = np.array([0.01, 0.003, 0.001, 1e-4])
    seg = ph.bristle_segments(v, h, 1e-5)
    fine = ph.bristle_segments(np.repeat(v, 2000), np.repeat(h / 2000, 2000), 1e-5)
    np.testing.assert_allclose(seg["z"][-1], fine["z"][-1], rtol=1e-10)   # both exact
    np.testing.assert_allclose(seg["work"].sum(), fine["work"].sum(), rtol=1e-10)
    with pytest.raises(ValueError):
        ph.bristle_segments([0.1], [0.0])


def test_properties_one_and_two_hold():
    table = ph.check_properties(n_inputs=5, duration=0.3)
    assert table["property1"].all() and table["property2"].all()


def test_passivity_bounds_and_search():
    b = ph.passivity_bounds()
    assert b["sigma2_needed"] == pytest.approx(495 * 0.15 / 2.0)
    assert not b["global_holds"]
    assert 0.01 < b["v_local"] < b["v_margin"] < 0.1
    # Inside |v| ≤ v_margin the margin is ≥ 0, so cycles there cannot be active.
    grid = np.linspace(-b["v_margin"] * 0.999, b["v_margin"] * 0.999, 501)
    assert np.all(ph.dissipation_margin(grid) >= -1e-12)
    search = ph.passivity_search(amplitudes=(1e-3, 1e-2), omegas=(10.0, 1000.0),
                                 bursts=(0.3, 2.0), burst_lengths=(2.0,))
    sines = search[search.family == "sine"]
    assert (sines["work"] > 0).all()
    assert search["work"].min() < -1e-4          # −6.2e-4 J measured: not passive
    # With σ2 above the global bound the same burst is dissipative.
    v, h = ph.pulse_cycle(1e-4, 0.5, 2.0, 2e-5)
    assert ph.cycle_work(v, h, friction=LuGre(sigma2=37.2))[-1] > 0
    assert ph.passivity_bounds(LuGre(sigma2=37.2))["v_margin"] == math.inf
