"""studies.own_data (notebook 05b): lab helpers, the EMPS cascade and the EMPS comparison."""

import math

import numpy as np
import pytest

from frictionlib import datasets as ds
from frictionlib import identification as idf
from frictionlib.controllers import EmpsCascade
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


def test_cascade_stiffness_and_idim_as_lugre():
    assert own_data.cascade_stiffness(2.0, 3.0, 4.0) == 24.0
    with pytest.raises(ValueError):
        own_data.cascade_stiffness(-1.0, 3.0, 4.0)
    fit = idf.IdimFit(names=("M", "Fv", "Fc", "offset"), theta=np.array([95.0, 200.0, 20.0, -3.0]),
                      std=np.ones(4), relative_std=np.ones(4), relative_residual=0.04,
                      condition_number=26.0, n_samples=100, settings={})
    friction, cart, offset = own_data.idim_as_lugre(fit)
    # Coulomb at the encoder's resolution: the whole presliding range is one count.
    assert friction.Fs == friction.Fc == 20.0 and friction.Fc / friction.sigma0 == ds.EMPS_COUNT
    assert cart.m == 95.0 and offset == -3.0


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
