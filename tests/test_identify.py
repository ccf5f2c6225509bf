"""identification.identify: a full LuGre model from a record, with honest uncertainty.

Proof on known truth: the simulated lab data (lab_truth.json) and simulated records read by a
fine encoder. The fits here use few starts to keep the file near a minute on two cores.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from frictionlib import Cart, DirectionalLuGre, LuGre, simulate_open_loop
from frictionlib import datasets as ds
from frictionlib import identification as idf
from frictionlib.studies import own_data

IDENTIFIED, WEAK, NOT = idf.VERDICTS
COUNT = ds.load_lab_truth()["sensing"]["resolution"]


@pytest.fixture(scope="module")
def lab_fit():
    # The lab sine log (both directions, 6.3 s) with the lab glides for stage (i), per
    # direction, one start (the first start comes from the glides and the IDIM stage). The
    # lab's DAC holds its samples: the input convention is known, the delay held at 0.
    return own_data.lab_identification(("sine",), starts=1, delay=0.0)


@pytest.fixture(scope="module")
def fine_fit():
    # The thesis's model read by a 0.1 µm encoder (EMPS-like): presliding is visible.
    return idf.identify(own_data.fine_encoder_record(1e-7), starts=1)


def test_every_lab_parameter_the_fit_claims_has_the_truth_inside_its_interval(lab_fit):
    truth = own_data.truth_values(directional=True)
    P = lab_fit.parameters
    claimed = P[P.verdict.isin([IDENTIFIED, WEAK])]
    # Mass and both Coulomb levels are what an open-loop sine determines best: they must be
    # among the parameters the fit claims. (The unmodelled ripple leaves a residual ~90 times
    # the encoder's rounding; the robust intervals, which treat it as a random force, are
    # wide enough to make them "weakly identified".)
    assert {"m", "Fc_pos", "Fc_neg"} <= set(claimed.index)
    assert lab_fit.misfit.large and "WARNING" in lab_fit.report()
    for name, row in claimed.iterrows():
        assert row.lower <= truth[name] <= row.upper, (name, row.lower, truth[name], row.upper)


def test_lab_encoder_cannot_see_presliding_so_sigma0_sigma1_are_not_identifiable(lab_fit):
    P = lab_fit.parameters
    truth = ds.load_lab_truth()["friction"]["positive"]
    # The plant's own presliding range is Fs/σ0 = 25 µm, below one 45.4 µm count.
    assert truth["Fs"] / truth["sigma0"] < COUNT
    for name in ("sigma0", "sigma1"):
        assert P.verdict[name] == NOT
        assert "encoder count" in P.why[name] or "relative standard error" in P.why[name]


def test_the_same_presliding_is_identified_by_a_fine_encoder(fine_fit):
    truth = LuGre()
    P = fine_fit.parameters
    floor = 1e-7 / math.sqrt(12)
    # The search reached the global basin: the residual is the encoder's quantisation noise.
    assert fine_fit.fits["RMS error [µm]"].iloc[0] * 1e-6 < 1.5 * floor
    values = dict(m=2.0, sigma0=truth.sigma0, sigma1=truth.sigma1, sigma2=truth.sigma2,
                  Fc=truth.Fc, Fs=truth.Fs, vs=truth.vs)
    assert P.verdict["sigma0"] == IDENTIFIED and P.verdict["sigma1"] == IDENTIFIED
    # The record's input is held samples applied on time: the fitted delay is within a
    # hundredth of a sample of 0 (its interval reflects the integrator, not the plant).
    assert abs(P.estimate["delay"]) < 1e-5
    for name, row in P.drop(index="delay").iterrows():
        # Three reported standard errors: quantisation error is a deterministic, weakly but
        # lengthily correlated residual that even the batch-means estimate does not fully
        # capture (over four encoder phases and resolutions the largest |z| was 2.3).
        assert abs(row.estimate - values[name]) <= 3 * row.se, (name, row.estimate, row.se)


def test_a_poorly_exciting_record_says_what_it_cannot_determine():
    # The ramp u = 2t moves the cart forward only, slowly: nothing in it speaks for v < 0,
    # and its quasi-steady glide hardly shows the inertia.
    fit = own_data.lab_identification(("ramp",), starts=1)
    P = fit.parameters
    for name in ("m", "sigma2_neg", "Fc_neg", "Fs_neg", "vs_neg"):
        assert P.verdict[name] == NOT, (name, P.why[name])
    # The unmodelled ripple pulls F_C and σ2 off the glides' values; the misfit check says
    # the model does not explain the record, and what the fit claims still holds.
    assert fit.misfit.large
    truth = {**own_data.truth_values(), "delay": 0.0}      # the lab DAC: no delay
    for name, row in P[P.verdict.isin([IDENTIFIED, WEAK])].iterrows():
        assert row.lower <= truth[name] <= row.upper, name


def test_tables_print_sentences_not_sentinels(lab_fit):
    text = lab_fit.report()
    for sentinel in ("nan", "inf", "True", "False", "None"):
        assert sentinel not in text.replace("Infinite", ""), sentinel
    table = lab_fit.table()
    assert (table.loc["σ0 [N/m]", "95 % interval"]) == "—"
    assert table.loc["σ0 [N/m]", "verdict"].startswith(NOT + " (")
    assert "identified" in table.loc["m [kg]", "verdict"]
    comparison = own_data.truth_table(lab_fit)
    assert set(comparison["truth inside"]) <= {"yes", "—"}


def test_white_residual_errors_understate_correlated_ones(lab_fit):
    P = lab_fit.parameters
    moving = P.index[P.verdict.isin([IDENTIFIED, WEAK])]
    assert len(moving) >= 3
    # The lab residual is dominated by the unmodelled ripple, correlated over ~800 samples:
    # the correlation-robust errors are several times the white-residual ones.
    assert (P.se_correlated[moving] > 3 * P.se_white[moving]).all()
    assert any("quantisation noise" in n for n in lab_fit.notes)


def test_correlation_matrix_is_symmetric_with_unit_diagonal(fine_fit):
    C = fine_fit.correlation.to_numpy()
    assert np.allclose(C, C.T) and np.allclose(np.diag(C), 1.0)
    assert np.all(np.abs(C) <= 1 + 1e-9)
    assert fine_fit.singular_values[0] == 1.0 and np.all(np.diff(fine_fit.singular_values) <= 0)


def test_the_model_runs_in_simulate_and_round_trips_through_json(lab_fit, tmp_path):
    path = idf.save_model(lab_fit, tmp_path / "model.json")
    doc = json.loads(path.read_text(encoding="utf-8"))  # strict JSON: no NaN or Infinity
    assert doc["format"] == idf.MODEL_FORMAT
    back = idf.load_model(path)
    assert back.friction == lab_fit.friction and back.cart == lab_fit.cart
    assert back.offset == lab_fit.offset
    names = [p["name"] for p in back.parameters]
    assert names == list(lab_fit.parameters.index)
    sigma0 = next(p for p in back.parameters if p["name"] == "sigma0")
    assert sigma0["verdict"] == NOT and sigma0["upper"] is None or math.isfinite(sigma0["upper"])
    run = simulate_open_loop(lambda t: 5.0, 0.5, friction=back.friction, cart=back.cart)
    assert run.data.x.iloc[-1] > 0
    again = idf.load_model(idf.save_model(back, tmp_path / "again.json"))
    assert again == back


def test_load_model_refuses_other_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        idf.load_model(tmp_path / "absent.json")
    (tmp_path / "other.json").write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a frictionlib.identified_model"):
        idf.load_model(tmp_path / "other.json")
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(ValueError, match="not JSON"):
        idf.load_model(tmp_path / "broken.json")


def test_validation_on_other_lab_logs(lab_fit):
    table = own_data.lab_validation(lab_fit)
    assert list(table.index) == ["ramp", "decreasing"]
    # A model fitted on the sine follows the other inputs: the fit index well above 0 %
    # (the mean) even with the unmodelled ripple.
    assert (table["fit index [%]"] > 80).all()


def test_fit_metrics_known_values():
    y = np.sin(np.linspace(0, 2 * np.pi, 1001))[:-1]
    e = 0.1 * np.cos(np.linspace(0, 2 * np.pi, 1001))[:-1]
    m = idf.fit_metrics(y, y + e)
    # y has zero mean and RMS 1/√2, e RMS 0.1/√2: NRMSE 10 %, fit index 90 %.
    assert m.nrmse == pytest.approx(10.0) and m.fit == pytest.approx(90.0)
    assert m.rms == pytest.approx(0.1 / math.sqrt(2)) and m.relative == pytest.approx(10.0)
    with pytest.raises(ValueError, match="constant"):
        idf.fit_metrics(np.ones(10), np.ones(10))


def test_glides_are_found_only_where_the_input_holds_and_the_speed_is_steady():
    step = ds.lab_record("step")
    glides = idf.find_glides(step)
    # One level (12 V from 0.1 s): one glide, at the step's final speed.
    assert len(glides) == 1
    v_end = (step.x[-1] - step.x[-501]) / (step.t[-1] - step.t[-501])
    assert glides.v_ss.iloc[0] == pytest.approx(v_end, rel=0.01)
    assert glides.F_ss.iloc[0] == pytest.approx(0.667 * step.u[-1])
    assert idf.find_glides(ds.lab_record("ramp")).empty  # DAC levels last 94 ms: no glide


def test_simulate_record_replays_the_input_as_the_open_loop_comparison_does():
    rec = ds.lab_record("ramp")
    fr = own_data.truth_values()
    model = idf.build_model(fr, directional=True)
    cart = Cart(m=fr["m"], K=rec.K)
    x = idf.simulate_record(rec, model, cart)
    log = ds.load_open_loop("ramp")
    comp = idf.compare_open_loop(log, {"m": model}, cart=cart)
    assert np.allclose(x, comp.data["x_m"].to_numpy(), atol=1e-12)


def test_robust_loss_and_fixed_parameters():
    rec = own_data.fine_encoder_record(1e-6, duration=1.5)
    fixed = {"sigma0": 1e5, "sigma1": 495.0, "Fc": 2.0, "Fs": 2.15, "vs": 0.005}
    fit = idf.identify(rec, fixed=fixed, loss="soft_l1", starts=1)
    P = fit.parameters
    assert (P.verdict[list(fixed)] == "fixed").all()
    assert P.estimate["m"] == pytest.approx(2.0, rel=1e-3)
    assert P.estimate["sigma2"] == pytest.approx(4.6, rel=1e-2)
    assert fit.table().loc["σ0 [N/m]", "verdict"].startswith("fixed")


@pytest.mark.parametrize("kwargs,match", [
    (dict(starts=0), "starts"), (dict(loss="l3"), "loss"), (dict(fixed={"mu": 1}), "mu"),
    (dict(fixed={"Fs": 2.0}), "together with Fc"), (dict(vs0=1.0), "v_s must lie"),
])
def test_bad_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        idf.identify(ds.lab_record("ramp"), **kwargs)


# -- the command line ------------------------------------------------------------------------

def _write_log(path, seconds, seed):
    rng = np.random.default_rng(seed)
    # A voltage the student might apply: a sine with a seeded random phase and bias.
    bias, phase = rng.uniform(-1.0, 1.0), rng.uniform(0, 2 * np.pi)
    run = simulate_open_loop(lambda t: bias + 6.0 * math.sin(2.5 * t + phase), seconds,
                             500.0, friction=LuGre(), cart=Cart())
    d = run.data
    res = 1e-6
    pd.DataFrame({"time": d.t, "pos": np.floor(d.x / res) * res, "volt": d.u}).to_csv(
        path, index=False)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "frictionlib", "identify", *map(str, args)],
                          capture_output=True, text=True, timeout=600)


def test_cli_identifies_the_lab_data_from_a_csv_written_here(tmp_path):
    # The lab sine and ramp logs, written under a user's own column names; the lab glides for
    # stage (i). The CLI must label what the data cannot determine and keep the truth inside
    # every interval it claims, as identify() does.
    est, val = tmp_path / "sine.csv", tmp_path / "ramp.csv"
    names = {"t": "time", "x_meas": "pos", "u": "volt"}
    for path, kind in ((est, "sine"), (val, "ramp")):
        ds.load_open_loop(kind).rename(columns=names).to_csv(path, index=False)
    glides = tmp_path / "glides.csv"
    ds.load_glides().to_csv(glides, index=False)
    out = tmp_path / "model.json"
    run = _cli(est, "--columns", "t=time,x=pos,u=volt", "--K", 0.667, "--resolution", COUNT,
               "--directional", "--glides", glides, "--starts", 1, "--delay", 0, "--validate", val,
               "--out", out)
    assert run.returncode == 0, run.stderr
    text = run.stdout
    for phrase in ("95 % interval", "not identifiable from this record", "encoder count",
                   "fit index [%]", "Validation", "ramp", "model written to"):
        assert phrase in text, phrase
    for sentinel in ("nan", "inf ", "None"):
        assert sentinel not in text, sentinel
    model = idf.load_model(out)
    truth = own_data.truth_values(directional=True)
    verdicts = {p["name"]: p["verdict"] for p in model.parameters}
    assert verdicts["sigma0"] == verdicts["sigma1"] == NOT and verdicts["m"] in (IDENTIFIED, WEAK)
    for p in model.parameters:
        if p["verdict"] in (IDENTIFIED, WEAK):
            assert p["lower"] <= truth[p["name"]] <= p["upper"], p["name"]
    assert isinstance(model.friction, DirectionalLuGre)


def test_cli_bad_file_and_bad_columns_exit_nonzero_with_a_message(tmp_path):
    run = _cli(tmp_path / "absent.csv", "--out", tmp_path / "m.json")
    assert run.returncode == 2 and "not found" in run.stderr
    path = tmp_path / "log.csv"
    _write_log(path, 0.5, seed=3)
    run = _cli(path, "--columns", "t=time,x=position,u=volt", "--K", 0.667, "--out",
               tmp_path / "m.json")
    assert run.returncode == 2 and "'position'" in run.stderr and "missing" in run.stderr
    run = _cli(path, "--columns", "t=time,x=pos,u=volt", "--out", tmp_path / "m.json")
    assert run.returncode == 2 and "force constant" in run.stderr
    assert not (tmp_path / "m.json").exists()
