"""Tests of frictionlib.maps: gain maps over a grid of gains and encoder phases."""

import math

import matplotlib
import numpy as np
import pandas as pd
import pytest

from frictionlib import metrics
from frictionlib.controllers import PD, DynamicFeedback
from frictionlib.maps import (
    METRICS,
    complex_pole_boundary,
    gain_map,
    make_controller,
    plot_gain_map,
    spr_boundary,
)
from frictionlib.params import LuGre, Sensing
from frictionlib.references import Step
from frictionlib.simulation import simulate

matplotlib.use("Agg")

# 1 s at 1 kHz keeps each map to a few hundred milliseconds; 0.5 s steady-state window.
RUN = dict(duration=1.0, sample_rate=1000.0, window=0.5)


def test_columns_and_values_equal_the_single_runs():
    grid = {"k1": [64.0, 676.0], "k2": [11.4, 47.4]}
    m = gain_map("pd", grid, Step(0.01), **RUN)
    assert list(m.columns) == ["k1", "k2", *METRICS, "diverged"]
    assert len(m) == 4 and (m.diverged == 0).all()
    # Each row is the metrics of the single run with those gains (records kept at 1 kHz =
    # every sample here, so the figures are the same computations on the same record).
    for row in m.itertuples():
        run = simulate(PD(row.k1, row.k2), Step(0.01), 1.0, 1000.0, sensing=Sensing.quantised())
        sse = metrics.steady_state_error(run, 0.5)["error"]
        assert row.ss_error_m == sse and row.abs_ss_error_m == abs(sse)
        assert row.overshoot_pct == metrics.overshoot(run)
        assert row.late_reversals == metrics.hunting(run)["late_reversals"]
        settling = metrics.settling_time(run)
        assert row.settling_time_s == (math.inf if math.isnan(settling) else settling)


def test_never_reached_is_inf():
    # k1 = 100 N/m: at 1 cm the spring force 1 N is below Fs = 2.15 N: the cart never moves
    # into the 5 % band, so its settling time is +inf (not NaN: it is a value, "never").
    m = gain_map("pd", {"k1": [100.0], "k2": [20.0]}, Step(0.01), **RUN)
    assert m.settling_time_s.iloc[0] == math.inf
    assert m.ss_error_pct.iloc[0] < -90


def test_phases_give_median_and_spread():
    phases = (0.0, 0.3, 0.6)
    m = gain_map("pd", {"k1": [676.0], "k2": [47.4]}, Step(0.01), phases=phases, **RUN)
    singles = [metrics.steady_state_error(
        simulate(PD(676.0, 47.4), Step(0.01), 1.0, 1000.0,
                 sensing=Sensing.quantised(encoder_phase=p)), 0.5)["error"] for p in phases]
    assert m.ss_error_m.iloc[0] == float(np.median(singles))
    assert m.ss_error_m_spread.iloc[0] == max(singles) - min(singles)
    assert m.attrs["phases"] == phases


def test_diverged_runs_are_counted_not_raised():
    m = gain_map("pd", {"k1": [676.0, -5000.0], "k2": [-100.0]}, Step(0.01), duration=3.0,
                 sample_rate=250.0)
    assert m.diverged.tolist() == [0.0, 1.0]
    assert math.isnan(m.ss_error_m.iloc[1])


def test_engines_give_the_same_map():
    grid = {"pole_radius": [8.0, 14.0], "gamma": [1e8, 1e9]}
    sens = Sensing.quantised(velocity_every=5, filter_a=60.0)
    maps = [gain_map("dynamic_feedback", grid, Step(0.01), sensing=sens, engine=e, **RUN)
            for e in ("python", "compiled")]
    pd.testing.assert_frame_equal(maps[0], maps[1], check_exact=True)


def test_fixed_and_factories():
    ctrl = make_controller("dynamic_feedback", pole_radius=10 * math.sqrt(2), gamma=1e8, h=5.0)
    ref = DynamicFeedback.from_poles(-10 + 10j, gamma=1e8, h=5.0)
    assert (ctrl.alpha, ctrl.beta, ctrl.gamma, ctrl.h) == (ref.alpha, ref.beta, 1e8, 5.0)
    assert make_controller("dynamic_feedback", b=10.0).alpha == ref.alpha
    m = gain_map(lambda k2: PD(676.0, k2), {"k2": [30.0, 47.4]}, Step(0.01), **RUN)
    assert len(m) == 2
    # C-O-A-L below the SPR line: no SPRWarning from the map (it crosses that line on purpose).
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gain_map("coal", {"k2": [100.0]}, Step(0.01), fixed={"k1": 350.0}, **RUN)


@pytest.mark.parametrize("kwargs,match", [
    (dict(kind="pdq", grid={"k1": [1.0]}), "kind"),
    (dict(kind="pd", grid={}), "grid"),
    (dict(kind="pd", grid={"k1": [math.nan], "k2": [1.0]}), "finite"),
    (dict(kind="pd", grid={"k1": [1.0]}, fixed={"k1": 2.0, "k2": 1.0}), "both"),
    (dict(kind="pd", grid={"k1": [1.0], "k2": [1.0]}, phases=()), "phases"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gain_map(**kwargs)


def test_analytic_lines():
    f = LuGre()
    assert spr_boundary(f, 2.0) == f.sigma0 * 2.0 / f.sigma1
    # On the line the discriminant (k2 + β)² − 4 m k1 vanishes.
    k2 = complex_pole_boundary(676.0, 2.0, 4.6)
    assert (k2 + 4.6) ** 2 == pytest.approx(4 * 2.0 * 676.0, rel=1e-14)


def test_plot_gain_map_draws_inf_and_nan():
    import matplotlib.pyplot as plt
    m = gain_map("pd", {"k1": [100.0, 676.0], "k2": [-100.0, 47.4]}, Step(0.01), duration=3.0,
                 sample_rate=250.0)
    fig, ax = plt.subplots()
    mesh = plot_gain_map(m, "k1", "k2", "settling_time_s", ax=ax)
    assert mesh.get_array().shape == (2, 2)
    plot_gain_map(m, "k1", "k2", "abs_ss_error_m", ax=ax, log=True)
    plt.close(fig)


def test_notebook_maps_and_readings_on_small_grids():
    # The maps of notebooks 06-07 at 3 × 3 (2 × 2) points: every reading is text with the
    # map's numbers in it, and the figure draws.
    import matplotlib.pyplot as plt

    from frictionlib.studies import maps_notebooks as mn
    cases = [(mn.pd_map(n=3, phases=(0.0,)), mn.read_pd_map, ("k1", "k2")),
             (mn.coal_map(n=3, phases=(0.0, 0.5)), mn.read_coal_map, ("k1", "k2")),
             (mn.df_pole_gamma_map(n=2, phases=(0.5,)), mn.read_df_pole_gamma_map,
              ("pole_radius", "gamma")),
             (mn.df_h_l_map(n=2, phases=(0.5,)), mn.read_df_h_l_map, ("h", "l"))]
    for m, read, (x, y) in cases:
        lines = read(m)
        assert lines and all(isinstance(s, str) and any(c.isdigit() for c in s) for s in lines)
        fig = mn.plot_map_pair(m, x, y, "test", logx=True, logy=True)
        plt.close(fig)
    # The C-O-A-L reading names the SPR line's value from the model, not a typed number.
    assert f"{spr_boundary(LuGre(), 2.0):.1f}" in mn.read_coal_map(cases[1][0])[0]


def test_a_map_over_drawn_plants_takes_the_median_and_spread_over_them():
    # Each grid point runs on every drawn plant: the map's median and spread are those of
    # the single runs (the same records: simulate_batch equals simulate, tests/test_engine.py).
    from frictionlib.distributions import PlantDistribution, Spread
    from frictionlib.params import Rig

    plants = PlantDistribution(friction=Spread(0.3), delay=(0.0, 2e-3)).sample(5, seed=2)
    m = gain_map("pd", {"k1": [676.0], "k2": [47.4]}, duration=1.0, sample_rate=1000.0,
                 plants=plants)
    errors = [metrics.steady_state_error(simulate(PD(676.0, 47.4), Step(0.01), 1.0, 1000.0,
                                                  sensing=Sensing.quantised(),
                                                  plant_friction=p.friction, plant_cart=p.cart,
                                                  rig=p.rig), window=1.0)["error"]
              for p in plants]
    assert m.ss_error_m[0] == pytest.approx(np.median(errors), rel=1e-12, abs=1e-15)
    assert m.ss_error_m_spread[0] == pytest.approx(np.ptp(errors), rel=1e-12, abs=1e-15)
    with pytest.raises(ValueError, match="not both"):
        gain_map("pd", {"k1": [676.0], "k2": [47.4]}, plants=plants, rig=Rig(delay=1e-3))
    with pytest.raises(ValueError, match="plants is empty"):
        gain_map("pd", {"k1": [676.0], "k2": [47.4]}, plants=[])
