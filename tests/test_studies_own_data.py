"""studies.own_data (notebook 05b): lab helpers, the EMPS cascade and the EMPS comparison."""

import math

import numpy as np
import pytest

from frictionlib import datasets as ds
from frictionlib import identification as idf
from frictionlib.controllers import EmpsCascade
from frictionlib.records import Record
from frictionlib.studies import own_data


def test_every_broken_copy_of_the_lab_log_is_refused_with_its_row():
    table = own_data.malformed_examples()
    assert "accepted" not in set(table.message)
    assert "row 1234" in table.message["a missing value in the position"]
    assert "row 500" in table.message["time goes backwards"]
    assert "row 2000" in table.message["ten samples missing"]


def test_truth_values_follow_the_truth_file():
    truth = ds.load_lab_truth()
    t = own_data.truth_values(directional=True)
    assert set(t) == set(idf.parameter_names(directional=True))
    assert t["Fc_pos"] == truth["friction"]["positive"]["Fc"]
    sym = own_data.truth_values(directional=False)
    assert sym["sigma2"] == pytest.approx(0.5 * (4.9 + 4.4))


def test_fine_encoder_record_is_quantised_to_its_count():
    rec = own_data.fine_encoder_record(2e-7, duration=1.0)
    counts = rec.x / 2e-7
    assert np.allclose(counts, np.round(counts), atol=1e-6) and rec.resolution == 2e-7
    with pytest.raises(ValueError, match="one count"):
        own_data.fine_encoder_record(0.0)


def test_cascade_stiffness():
    assert own_data.cascade_stiffness(2.0, 3.0, 4.0) == 24.0
    with pytest.raises(ValueError):
        own_data.cascade_stiffness(-1.0, 3.0, 4.0)


def test_emps_functions_return_none_without_the_data(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv(ds.EMPS_ENV_VAR, str(tmp_path))
    assert own_data.emps_comparison() is None
    assert own_data.emps_fit("lugre") is None
    assert ds.load_emps_record() is None
    out = capsys.readouterr().out
    assert "DATA_EMPS.mat" in out and ds.EMPS_ENV_VAR in out


def test_the_cascade_law_reproduces_the_logged_drive_input(emps_dir):
    est, val = ds.load_emps("estimation"), ds.load_emps("validation")
    check = own_data.emps_control_law(est)
    # The law is computed from the logged (quantised) qm: what remains is the drive's own
    # rounding, a few mV against vir's 1.5 V RMS. 10 mV is twice the worst we measured.
    assert check.rms < 0.01 and check.relative < 1.0 and check.pulse_gain is None
    pulsed = own_data.emps_control_law(val)
    assert pulsed.rms < 0.01 and pulsed.pulse_gain == pytest.approx(1.0, abs=0.05)
    assert "mV RMS" in pulsed.sentence() and "pulses_N" in pulsed.sentence()
    # The controller object computes the same law sample by sample.
    cascade = EmpsCascade(est.kp, est.kv, est.qg)
    cascade.reset(float(np.median(np.diff(est.t))))
    u = np.array([cascade.update(t, q, 0.0, None) for t, q in zip(est.t, est.qm)])
    assert np.sqrt(np.mean((u[2:] - est.vir[2:]) ** 2)) == pytest.approx(check.rms, rel=1e-3)


@pytest.mark.parametrize("structure", ["lugre", "coulomb"])
def test_cached_emps_fits_belong_to_this_data_and_this_code(emps_dir, structure):
    model = own_data.emps_fit(structure)          # from the cache: no refit when it matches
    est = ds.load_emps("estimation")
    assert model.metadata["source_sha256"] == own_data._sha256(est.source)
    rec = est.to_record()
    x = idf.simulate_record(rec, model.friction, model.cart, offset=model.offset,
                            controller=own_data.emps_controller(est))
    stored = model.fits[0]["RMS error [µm]"]
    # The same simulation as at fit time (0.1 ms integrator, same cascade): equal to the
    # printed digits of a float; a change of the simulator or the controller shows here.
    assert math.sqrt(np.mean((x - rec.x) ** 2)) * 1e6 == pytest.approx(stored, rel=1e-6)


def test_emps_comparison_table(emps_dir):
    comp = own_data.emps_comparison()
    t = comp.table
    assert list(t.index) == list(own_data.EMPS_MODELS.values())
    col = "closed loop, validation: RMS error [µm]"
    # Every model follows the measured position to a few µm in closed loop (the tracking
    # error itself is tens of µm): the cascade and the models are right to that level.
    assert (t[col] < 5.0).all() and (t["force prediction error, validation [%]"] < 10).all()
    lugre = {p["name"]: p for p in comp.models[own_data.EMPS_MODELS["lugre"]].parameters}
    # The EMPS count (0.05 µm) is far below the fitted presliding range: σ0 is identifiable.
    assert lugre["sigma0"]["verdict"] in idf.VERDICTS[:2]
    assert set(comp.closed_loop.columns) == {"t", "qm", "idim", "coulomb", "lugre"}


def test_emps_is_a_command_of_the_one_command_line(emps_dir, capsys):
    from frictionlib import cli

    assert cli.COMMANDS["emps"].run == "frictionlib.studies.own_data:run_cli"
    assert not hasattr(own_data, "main")        # no second command line beside cli.COMMANDS
    assert cli.main(["emps", "--markdown"]) == 0
    out = capsys.readouterr().out
    assert "mV RMS" in out and "measured tracking error" in out
    # The README's table: a header row and one row per model (the |---| rule is not "| ").
    assert sum(line.startswith("| ") for line in out.splitlines()) == 1 + len(own_data.EMPS_MODELS)
    assert cli.main(["emps", "--cache-dir", "x", "--write-package-data"]) == 2
    assert "not both" in capsys.readouterr().err


def _quick_fit():
    """A fit of a few seconds standing in for the 1.5 min EMPS fit (only its saving is tested)."""
    from frictionlib import Cart, LuGre, simulate_open_loop

    run = simulate_open_loop(lambda t: 4.0 * np.sin(3 * t), 1.0, 500.0,
                             friction=LuGre(Fs=2.0, vs=0.01), cart=Cart(m=1.5))
    rec = idf.Record.from_frame(run.data, {"t": "t", "x": "x", "u": "u"}, K=0.667)
    held = {"sigma0": 1e5, "sigma1": 495.0, "sigma2": 4.6, "Fc": 2.0, "Fs": 2.0, "vs": 0.01}
    return idf.identify(rec, starts=1, fixed=held)


def test_a_refit_rewrites_package_data_only_with_the_flag(emps_dir, monkeypatch, tmp_path,
                                                          capsys):
    quick, calls = _quick_fit(), []
    monkeypatch.setattr(idf, "identify", lambda *a, **k: calls.append(k) or quick)
    package_file = own_data.EMPS_CACHE["lugre"]
    before = package_file.read_bytes()
    model = own_data.emps_fit("lugre", refit=True)
    assert package_file.read_bytes() == before and len(calls) == 1
    assert "not saved" in capsys.readouterr().out
    assert model.friction == quick.friction and model.metadata["command"] == \
        own_data.EMPS_REFIT_COMMAND
    # A folder of the caller's: written there, and read back next time without a refit.
    own_data.emps_fit("lugre", refit=True, cache_dir=tmp_path / "fits")
    assert (tmp_path / "fits" / package_file.name).is_file() and len(calls) == 2
    assert own_data.emps_fit("lugre", cache_dir=tmp_path / "fits").friction == quick.friction
    assert len(calls) == 2 and package_file.read_bytes() == before
    # The flag writes the package's file (pointed at a copy here, to leave the real one).
    monkeypatch.setitem(own_data.EMPS_CACHE, "lugre", tmp_path / "package" / package_file.name)
    own_data.emps_fit("lugre", refit=True, write_package_data=True)
    assert own_data.EMPS_CACHE["lugre"].is_file() and package_file.read_bytes() == before
    with pytest.raises(ValueError, match="not both"):
        own_data.emps_fit("lugre", cache_dir=tmp_path, write_package_data=True)


def test_the_emps_controller_needs_the_records_reference():
    # A synthetic log whose vir is the cascade's own law (no EMPS files needed): the factory
    # builds a cascade for a closed-loop record and refuses one without x_ref, which it
    # follows (before, it built a cascade on NaN and failed later with an IndexError).
    t = np.arange(200) * 1e-3
    qg = 0.01 * np.sin(2.0 * np.pi * t)
    qm = 0.9 * qg
    v = np.concatenate([[0.0, 0.0], (qm[2:] - qm[:-2]) / 2e-3])
    vir = 10.0 * (50.0 * (qg - qm) - v)
    data = ds.EmpsData(kind="estimation", t=t, qm=qm, qg=qg, vir=vir, gtau=35.0, kp=50.0,
                       kv=10.0, pulses=None, source="synthetic.mat")
    make = own_data.emps_controller(data)
    closed = Record(t=t, x=qm, force=data.force, x_ref=qg, name="closed")
    assert isinstance(make(closed), EmpsCascade)
    with pytest.raises(ValueError, match="record 'open' has no reference position x_ref"):
        make(Record(t=t, x=qm, force=data.force, name="open"))
