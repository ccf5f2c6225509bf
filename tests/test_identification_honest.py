"""identify() when the model is not the plant (issue 25): the input convention and delay, the
encoder count read from the data, the misfit check, verdicts from what a record excites,
correlations that are correlations, and the seeded coverage study of the robust intervals.

The fits here hold the presliding parameters (a 45 µm encoder cannot see them) and use one
start and few bootstrap re-fits, to keep the file cheap on two shared cores; the coverage
study is marked slow.
"""

import math

import numpy as np
import pytest

from frictionlib import datasets as ds
from frictionlib import identification as idf
from frictionlib.identification import coverage as cv
from frictionlib.identification.excitation import excitation
from frictionlib.identification.parameters import Coordinate
from frictionlib.identification.uncertainty import (
    Covariance,
    excitation_verdicts,
    parameter_rows,
)
from frictionlib.studies import own_data

IDENTIFIED, WEAK, NOT = idf.VERDICTS
TRUTH = dict(m=cv.STUDY_CART.m, sigma0=cv.STUDY_PLANT.sigma0, sigma1=cv.STUDY_PLANT.sigma1,
             sigma2=cv.STUDY_PLANT.sigma2, Fc=cv.STUDY_PLANT.Fc, Fs=cv.STUDY_PLANT.Fs,
             vs=cv.STUDY_PLANT.vs)
# The presliding parameters at the truth: the 45 µm encoder cannot see them (tested below).
HELD = {"sigma0": TRUTH["sigma0"], "sigma1": TRUTH["sigma1"]}


@pytest.fixture(scope="module")
def continuous_fit():
    # A continuous input logged at 1 kHz and replayed as held samples: the fit must find
    # the input about half a sample early (the plant is simulated at 10 kHz, so the held
    # log lags the continuous signal by 0.45 ms on average), with no disturbance.
    rec = cv.mismatch_records(1, seed=3, duration=5.0, disturbance=0.0)[0]
    return idf.identify(rec, starts=1, fixed=HELD, bootstrap=0)


# -- item 1: the input convention and the delay -------------------------------------------------

def test_a_continuous_input_is_found_half_a_sample_early_with_its_interval(continuous_fit):
    P = continuous_fit.parameters
    d = P.loc["delay"]
    # The true effective delay is −0.45 ms (see the fixture); its interval must hold it and
    # be narrower than a sample (the record determines it), and the note must say it.
    assert d.lower <= -0.45e-3 <= d.upper and d.upper - d.lower < 1e-3, (d.lower, d.upper)
    assert continuous_fit.delay == pytest.approx(d.estimate)
    assert any("zero-order hold" in n and "sample periods" in n for n in continuous_fit.notes)
    assert "input delay [s]" in continuous_fit.table().index
    # With the delay taken up the model explains the record to the encoder's rounding.
    assert not continuous_fit.misfit.large


def test_linear_hold_is_the_zero_order_hold_half_a_sample_later():
    rec = cv.mismatch_records(1, seed=3, duration=4.0, disturbance=0.0, continuous=False)[0]
    zoh = idf.input_levels(rec, "zoh")
    lin = idf.input_levels(rec, "linear")
    assert np.array_equal(zoh, rec.u)
    assert np.allclose(lin[:-1], 0.5 * (rec.u[:-1] + rec.u[1:]), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="input_hold"):
        idf.identify(rec, input_hold="foh")


def test_a_held_delay_is_reported_as_fixed():
    rec = cv.mismatch_records(1, seed=4, duration=4.0, disturbance=0.0, continuous=False)[0]
    fit = idf.identify(rec, starts=1, fixed={**HELD, "vs": TRUTH["vs"]}, delay=0.0,
                       bootstrap=0, max_iter=8)
    assert fit.parameters.loc["delay", "verdict"] == "fixed" and fit.delay == 0.0
    assert any("held at the given value" in n for n in fit.notes)


# -- item 2: the encoder count from the data, the misfit check always on ------------------------

def test_the_count_is_read_from_the_data_and_the_misfit_compared_with_it(continuous_fit):
    m = continuous_fit.misfit
    assert m.count_source == "read from the data"
    # Read back to 1e-9: the study's positions are whole multiples of its count.
    assert m.count == pytest.approx(cv.STUDY_COUNT, rel=1e-9)
    assert m.floor == pytest.approx(cv.STUDY_COUNT / math.sqrt(12))
    assert "quantisation noise" in m.sentence() and "WARNING" not in m.sentence()


def test_a_large_misfit_warns_and_says_what_it_means():
    # An unlogged disturbance of 0.3 V RMS per sample: far beyond what the model explains.
    rec = cv.mismatch_records(1, seed=5, duration=4.0, disturbance=0.3, continuous=False)[0]
    fit = idf.identify(rec, starts=1, fixed={**HELD, "vs": TRUTH["vs"]}, delay=0.0,
                       bootstrap=0, max_iter=8)
    assert fit.misfit.large and fit.misfit.ratio > idf.MISFIT_RATIO
    report = fit.report()
    for phrase in ("WARNING", "model error", "timing error", "not logged", "try"):
        assert phrase in report, phrase


# -- item 4: verdicts from what the record excites ----------------------------------------------

def test_a_one_sided_record_says_which_direction_was_not_excited():
    e = excitation(ds.lab_record("ramp"))
    assert e.positive.excited and not e.negative.excited
    assert any("never slides with v < 0" in s for s in e.sentences())
    rows = [dict(name=n, verdict=IDENTIFIED, why="") for n in
            ("m", "sigma0", "sigma1", "sigma2_pos", "sigma2_neg", "Fc_pos", "Fc_neg")]
    notes = excitation_verdicts(rows, [e], directional=True, presliding=2e-5)
    verdict = {r["name"]: r["verdict"] for r in rows}
    assert verdict["sigma2_neg"] == verdict["Fc_neg"] == NOT
    assert verdict["Fc_pos"] == IDENTIFIED and verdict["m"] == IDENTIFIED
    assert any("no record slides with v < 0" in n for n in notes)
    # The symmetric model says its friction was measured with v > 0 only.
    rows = [dict(name="Fc", verdict=IDENTIFIED, why="")]
    excitation_verdicts(rows, [e], directional=False, presliding=2e-5)
    assert "measured with v > 0 only" in rows[0]["why"]


def test_without_presliding_reversals_sigma0_and_sigma1_are_not_identifiable():
    # The lab sine reverses three times, each over tens of centimetres: no presliding loop.
    e = excitation(ds.lab_record("sine"))
    assert e.presliding_reversals(2e-5) == 0 and e.reversals >= 2
    rows = [dict(name=n, verdict=IDENTIFIED, why="") for n in ("sigma0", "sigma1", "m")]
    excitation_verdicts(rows, [e], directional=False, presliding=2e-5)
    assert [r["verdict"] for r in rows] == [NOT, NOT, IDENTIFIED]
    assert "no presliding excitation" in rows[0]["why"]
    # ±1.2 N below break-away read by a 0.1 µm encoder: a presliding loop it sees.
    loops = excitation(own_data.fine_encoder_record(1e-7, duration=1.0))
    assert loops.presliding_reversals(2.15e-5) > 0


def test_correlations_in_the_verdict_text_are_correlations():
    # Sandwich and bootstrap covariances that are not consistent with the white one (the
    # earlier code divided one by the other's standard deviations: |ρ| = 27.89 was printed).
    rng = np.random.default_rng(7)
    names = ("m", "sigma2", "Fc")
    coords = [Coordinate(n, "log", -10.0, 10.0) for n in names]
    for _ in range(20):
        A = rng.normal(size=(3, 3))
        white = A @ A.T * 1e-6
        B = rng.normal(size=(3, 3))
        B[:, 2] = B[:, 1] * (1 + 1e-3)                     # two nearly collinear columns
        hac = B @ B.T * 1e-2 + np.eye(3) * 1e-8
        cov = Covariance(white=white, hac=hac, batch=hac * rng.uniform(0.5, 2.0),
                         singular_values=np.ones(3), unbounded=np.zeros(3, bool),
                         widths=[5])
        values = {n: 1.0 for n in names}
        rows, corr = parameter_rows(names, values, {}, coords, np.zeros(3), cov, np.eye(3),
                                    count=None, presliding=1.0)
        finite = corr[np.isfinite(corr)]
        assert np.all(np.abs(finite) <= 1.0 + 1e-12)
        for r in rows:
            if "|ρ| = " in r["why"]:
                rho = float(r["why"].split("|ρ| = ")[1][:4])
                assert rho <= 1.0, r["why"]


# -- item 3: the seeded coverage study ---------------------------------------------------------

@pytest.mark.slow
def test_robust_intervals_cover_the_truth_under_timing_mismatch_and_a_disturbance():
    # Ten 6 s records of the study plant: a continuous input logged as held samples and an
    # unlogged 0.02 V RMS disturbance, 45.4 µm encoder at random phases (about 5 min on two
    # shared cores). Each is identified with the defaults but one start.
    recs = cv.mismatch_records(10, seed=1, duration=6.0)
    study = cv.coverage_study(recs, TRUTH, starts=1)
    rates = study.rates()
    # 95 % intervals cover in 19 of 20 records in expectation; ≥ 80 % of 10 allows two misses
    # (the chance of more than two at a true 95 % is 1.2 %). Measured here: 10, 9, 9, 10.
    assert (rates["robust coverage"] >= 0.8).all(), rates
    # The nominal s²(JᵀJ)⁻¹ intervals are 10–30 times narrower and fail (at most 3 of 10).
    assert (rates["nominal coverage"] <= 0.3).all(), rates
    assert (rates["median robust half-width [%]"]
            > 5 * rates["median nominal half-width [%]"]).all()
    text = study.summary().to_string()
    assert "nan" not in text and "inf" not in text


# -- item 6: plants that are not the model -----------------------------------------------------

@pytest.mark.slow
def test_which_plant_effects_the_misfit_check_catches():
    # One 6 s record per effect (held input, no disturbance), about 2 min on two shared cores.
    T = cv.plant_effects(starts=1, bootstrap=20)
    delay = T.loc["input delay 2 ms"]
    # A pure delay is a parameter now: found to 0.1 ms and silent (nothing left to warn of).
    assert abs(delay["delay [ms]"] - 2.0) < 0.1 and not delay["warning"]
    # A 149 Hz belt is invisible to a 45 µm encoder at 1 kHz: silent, and harmless here
    # (errors within 0.1 %).
    belt = T.loc["compliant belt (149 Hz)"]
    assert not belt["warning"]
    assert all(abs(belt[f"{p} error [%]"]) < 0.1 for p in ("m", "sigma2", "Fc", "Fs"))
    # A ripple along the track and an amplifier offset the fit does not model: caught.
    assert T.loc["friction ripple ±5 % per 40 mm", "warning"]
    assert T.loc["amplifier offset 0.1 V", "warning"]
