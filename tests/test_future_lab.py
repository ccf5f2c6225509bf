"""frictionlib.studies.future_lab (notebook 10): the apparatus settings, the row checks, the
reconciliation's bookkeeping and its cache, the estimator comparison."""

import json

import numpy as np
import pandas as pd
import pytest

from frictionlib import thesis
from frictionlib.studies import future_lab as fl


def test_settings_build_the_apparatus_they_name():
    base = fl.BASELINE.sensing("DF", 0.3, 5000.0)
    assert (base.counts_per_rev, base.velocity_every, base.filter_a) == (3600, 25, 60.0)
    s = fl.ApparatusSetting("x", decoding=4, pulley_radius=0.023, velocity_rate=2.0,
                            filter_placement="every_cycle", dac_bits=12)
    q = s.sensing("DF", 0.3, 5000.0)
    assert (q.counts_per_rev, q.pulley_radius, q.velocity_every, q.filter_placement,
            q.dac_bits, q.encoder_phase) == (14400, 0.023, 12, "every_cycle", 12, 0.3)
    assert q.resolution == pytest.approx(base.resolution * 0.023 / 0.026 / 4, rel=1e-12)
    k = fl.ApparatusSetting("k", estimator="kalman").sensing("COAL", 0.0, 3000.0)
    assert (k.velocity_estimator, k.velocity_every, k.filter_a) == ("kalman", 1, None)
    assert fl.BASELINE.rig() is None
    assert fl.ApparatusSetting("a", amplifier_dead_zone=0.1).rig().amplifier.dead_zone == 0.1
    # PD's raw difference every cycle stays at N = 1 when the estimate is made faster
    assert fl.ApparatusSetting("f", velocity_rate=2.0).sensing("PD", 0.0, 250.0).velocity_every == 1


@pytest.mark.parametrize("changes, phrase", [
    (dict(decoding=3), "must be 1, 2 or 4"),
    (dict(pulley_radius=0.03), "within its uncertainty"),
    (dict(filter_placement="each"), "'thesis', 'estimate' or 'every_cycle'"),
    (dict(velocity_rate=0.0), "must be > 0"),
    (dict(amplifier_dead_zone=-0.1), "dead zone must be >= 0"),
    (dict(friction_scale=0.0), "friction scale must be > 0"),
    (dict(estimator="luenberger"), "'thesis' or 'kalman'"),
])
def test_bad_settings_say_what_is_allowed(changes, phrase):
    with pytest.raises(ValueError) as info:
        fl.ApparatusSetting(**changes)
    assert phrase in str(info.value)


def test_row_checks_of_the_baseline_are_the_reproduction_table():
    # the same runs and the same verdict rule as thesis.reproduce on its quantised column;
    # coal_k100_slow compares its rise time with that of coal_10cm (whose own metric is the
    # reversals): the partner's runs are read in the comparing row's metric
    ids = ["pd_13_1cm", "coal_1cm_vs_pd", "coal_k100_slow"]
    checks = fl.row_checks(ids=ids)
    table = thesis.reproduce(quick=True, ids=ids).set_index("id")
    for _, row in checks.iterrows():
        assert row.holds == (table.verdict[row.id] in ("agrees", "holds")), row.id
    partner = {e.id: e for e in thesis.load_experiments()}["coal_10cm"]
    rise = [thesis.run_experiment(partner, phase=p)[1]["rise_time"] for p in thesis.QUICK_PHASES]
    target = checks.set_index("id").target["coal_k100_slow"]
    assert target == float(np.median(rise))     # the same runs: equal, not close
    with pytest.raises(ValueError, match="unknown row"):
        fl.row_checks(ids=["no_such_row"])
    with pytest.raises(ValueError, match="distinct names"):
        fl.row_checks((fl.BASELINE, fl.BASELINE), ids=ids)
    with pytest.raises(ValueError, match="phases"):
        fl.row_checks(ids=ids, phases=(1.0,))


def _checks(rows):
    return pd.DataFrame([dict(setting=s, id=i, claim="", metric="m", unit="%", value=1.0,
                              target=1.0, holds=h) for s, i, h in rows])


def test_summary_counts_gains_and_losses_against_the_baseline():
    checks = _checks([("as derived", "a", True), ("as derived", "b", False),
                      ("as derived", "c", False),
                      ("other", "a", False), ("other", "b", True), ("other", "c", False)])
    summary = fl.reconcile_summary(checks).set_index("setting")
    assert summary.loc["as derived"].tolist() == [3, 1, "", ""]
    assert summary.loc["other"].tolist() == [3, 1, "b", "a"]
    assert fl.unreconciled(checks) == ["c"]
    with pytest.raises(ValueError, match="baseline"):
        fl.reconcile_summary(checks, baseline="nope")


def test_cache_round_trip_and_staleness(tmp_path):
    checks = _checks([(s.name, "a", True) for s in fl.SEARCH])
    checks.loc[0, "value"] = float("nan")
    path = tmp_path / "r.json"
    path.write_text(json.dumps(fl.reconciliation_payload(checks, fl.SEARCH, (0.0, 0.5), 1.0)))
    back, meta = fl.cached_reconciliation(str(path))
    assert meta["phases"] == [0.0, 0.5] and np.isnan(back.value[0])
    pd.testing.assert_frame_equal(back, checks, check_dtype=False)
    path.write_text(json.dumps(fl.reconciliation_payload(checks, fl.SEARCH[:2], (0.0,), 1.0)))
    with pytest.raises(ValueError, match="stale"):
        fl.cached_reconciliation(str(path))


def test_the_packaged_cache_is_the_current_search():
    checks, meta = fl.cached_reconciliation()
    assert list(dict.fromkeys(checks.setting)) == [s.name for s in fl.SEARCH]
    assert meta["phases"] == list(thesis.PHASES)   # what benchmarks/reconcile.py runs


def test_velocity_lag_finds_a_known_delay():
    t = np.arange(0.0, 3.0, 2e-4)
    v = np.sin(2 * t)
    assert fl.velocity_lag(v, np.sin(2 * (t - 0.0076)), 2e-4) == pytest.approx(0.0076, abs=1e-12)
    assert fl.velocity_lag(v, np.sin(2 * (t + 0.003)), 2e-4) == pytest.approx(-0.003, abs=1e-12)
    with pytest.raises(ValueError, match="same length"):
        fl.velocity_lag(v, v[:-1], 2e-4)


def test_kalman_beats_the_thesis_estimate_on_noise_and_lag():
    table = fl.estimator_comparison(kinds=("DF",), duration=4.0).set_index("estimator")
    assert table.lag_s["kalman"] < table.lag_s["thesis"]
    assert table.noise_mps["kalman"] < table.noise_mps["thesis"]
    with pytest.raises(ValueError, match="'COAL' or 'DF'"):
        fl.estimator_comparison(kinds=("PD",))
