"""Tests of frictionlib.datasets and of the packaged lab data (frictionlib.labdata)."""

import json

import numpy as np
import pytest

from frictionlib import datasets as ds
from frictionlib import labdata


def test_every_lab_file_loads_with_documented_columns():
    expected = {
        "glides": ["glide", "direction", "u", "v_ss", "F_ss", "K"],
        "velocity_step": ["t", "u", "x_meas", "v_meas"],
        "open_loop_ramp": ["t", "u", "x_meas", "v_meas"],
        "open_loop_decreasing": ["t", "u", "x_meas", "v_meas"],
        "open_loop_sine": ["t", "u", "x_meas", "v_meas"],
        "presliding": ["t", "u", "force", "x_meas", "x_true"],
    }
    for name, columns in expected.items():
        table = ds.load_lab(name)
        assert list(table.columns) == columns, name
        assert len(table) > 10 and np.isfinite(table.to_numpy()).all(), name


def test_lab_files_are_small():
    folder = ds.lab_data_path("glides").parent
    sizes = {f: (folder / f).stat().st_size for f in list(ds.LAB_FILES.values()) + [ds.TRUTH_FILE]}
    # The brief: tens to a few hundred kB each, < 2 MB in all.
    assert max(sizes.values()) < 400_000
    assert sum(sizes.values()) < 2_000_000


def test_glides_cover_4_to_13_5_volts_in_both_directions():
    g = ds.load_glides()
    assert len(g) == 40
    for direction in (1, -1):
        side = g[g.direction == direction]
        assert len(side) == 20
        # The 8-bit DAC step is 48/256 = 0.1875 V: applied voltages lie within half a step
        # of the requested 4.0 … 13.5 V.
        assert np.all(np.abs(np.abs(side.u) - np.arange(4.0, 13.51, 0.5)) <= 0.1875 / 2 + 1e-9)
        assert np.all(np.sign(side.v_ss) == direction)
    # F_ss = K u (eq. 5.1 with no acceleration); 9 printed digits.
    assert np.allclose(g.F_ss, g.K * g.u, rtol=1e-8)


def test_lab_truth_describes_a_plant_unlike_the_thesis():
    truth = ds.load_lab_truth()
    pos, neg = truth["friction"]["positive"], truth["friction"]["negative"]
    assert pos["Fc"] > neg["Fc"] and pos["Fs"] > neg["Fs"]  # higher for positive motion (§5.4)
    assert truth["ripple"]["amplitude"] > 0
    assert truth["sensing"]["resolution"] == pytest.approx(2 * np.pi * 0.026 / 3600)
    assert "not the thesis" in truth["description"]


def test_positions_are_encoder_counts():
    res = ds.load_lab_truth()["sensing"]["resolution"]
    for name in ("velocity_step", "open_loop_ramp", "presliding"):
        counts = ds.load_lab(name)["x_meas"].to_numpy() / res
        # 7–9 significant digits are printed: a position of ~1 m is exact to ~1e-6 m = 0.02 count.
        assert np.max(np.abs(counts - np.round(counts))) < 0.05, name


def test_presliding_force_stays_below_1_7_newton_and_motion_below_a_count():
    p = ds.load_presliding()
    # 1.7 N plus half a DAC step (0.1875 V · 0.667 N/V / 2).
    assert p.force.abs().max() <= 1.7 + 0.0626
    res = ds.load_lab_truth()["sensing"]["resolution"]
    # The simulated bristle deflection is a few tens of µm: the encoder sees at most one count.
    assert p.x_true.abs().max() < res
    assert p.x_meas.abs().max() <= res * 1.0001


def test_lab_file_is_reproducible_from_the_generator():
    # write_all gives file i the i-th child of the seeded generator; the ramp log is file 2.
    rng = np.random.default_rng(labdata.SEED).spawn(6)[2]
    fresh = labdata.make_open_loop("ramp", rng=rng)
    stored = ds.load_open_loop("ramp")
    # 7 printed significant digits.
    for col in stored.columns:
        assert np.allclose(stored[col], fresh[col], rtol=1e-6, atol=1e-9), col


def test_truth_json_matches_the_default_plant():
    truth = ds.load_lab_truth()
    expected = json.loads(json.dumps(labdata.DEFAULT_LAB_PLANT.to_dict()))
    assert {k: truth[k] for k in expected} == expected
    # Read back, the file is the plant itself: the truth the studies compare fits with.
    assert labdata.shipped_plant() == labdata.DEFAULT_LAB_PLANT


def test_the_generator_writes_only_where_it_is_told(tmp_path, monkeypatch):
    # No folder, no writing: the package's files change only with --write-package-data.
    with pytest.raises(SystemExit):
        labdata.main([])
    with pytest.raises(TypeError):
        labdata.write_all()          # the folder is required
    written = []
    monkeypatch.setattr(labdata, "write_all", lambda folder: written.append(folder) or {})
    assert labdata.main(["--out", str(tmp_path)]) == 0
    assert labdata.main(["--write-package-data"]) == 0
    assert written == [tmp_path, labdata.PACKAGE_DATA]


def test_bad_names_raise_value_errors():
    with pytest.raises(ValueError, match="known names"):
        ds.lab_data_path("no_such_file")
    with pytest.raises(ValueError, match="allowed"):
        ds.load_lab("lab_glides.csv")
    with pytest.raises(ValueError, match="ramp"):
        ds.load_open_loop("square")
    with pytest.raises(ValueError, match="estimation"):
        ds.load_emps("training")


def test_missing_emps_files_say_where_to_get_them(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(ds.EMPS_ENV_VAR, str(tmp_path))
    with pytest.raises(FileNotFoundError) as info:
        ds.load_emps("estimation")
    message = str(info.value)
    assert "Nonlinear System Identification Benchmarks" in message
    assert "data/external/emps" in message and ds.EMPS_ENV_VAR in message
    assert str(tmp_path) in message
    # the studies' form: None, and the same hint printed after what is skipped
    assert ds.load_emps_pair("this comparison") is None
    printed = capsys.readouterr().out
    assert printed.startswith("EMPS data not available — this comparison is skipped.\n")
    assert "Nonlinear System Identification Benchmarks" in printed


def test_default_emps_folder_is_in_the_repository(monkeypatch):
    monkeypatch.delenv(ds.EMPS_ENV_VAR, raising=False)
    assert ds.emps_dir().parts[-3:] == ("data", "external", "emps")


def test_load_emps_reads_both_files(emps_dir):
    est, val = ds.load_emps("estimation"), ds.load_emps("validation")
    for rec in (est, val):
        n = rec.t.size
        assert rec.qm.size == rec.qg.size == rec.vir.size == n > 20_000
        assert np.median(np.diff(rec.t)) == pytest.approx(1e-3, rel=1e-3)  # 1 kHz
        assert rec.gtau > 0 and rec.force.shape == (n,)
    assert est.pulses is None and val.pulses is not None and val.pulses.size == val.t.size


def test_lab_records_carry_encoder_and_force_constant():
    truth = ds.load_lab_truth()
    for name in ds.LAB_RECORDS:
        rec = ds.lab_record(name)
        assert rec.resolution == truth["sensing"]["resolution"] and rec.K == truth["cart"]["K"]
        raw = ds.load_lab(ds.LAB_RECORDS[name])
        assert rec.n == len(raw) and np.array_equal(rec.x, raw.x_meas.to_numpy())
    with pytest.raises(ValueError, match="allowed"):
        ds.lab_record("glides")


def test_emps_files_become_closed_loop_records(emps_dir):
    rec = ds.load_emps("estimation").to_record()
    assert rec.closed_loop and rec.resolution == ds.EMPS_COUNT and rec.n == 24841
    assert rec.K == pytest.approx(35.15, rel=1e-3)
    assert ds.load_emps_record("validation").n == 24841
