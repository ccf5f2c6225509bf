"""Tests of frictionlib.identification: thesis ch. 5 fits, IDIM-LS on EMPS, open-loop comparison."""

import math
from dataclasses import replace

import numpy as np
import pytest

from frictionlib import Cart, DirectionalLuGre, LuGre, labdata
from frictionlib import datasets as ds
from frictionlib import identification as idf
from frictionlib.friction import steady_state_friction

# Coverage factor for "within the reported uncertainty": 3 standard errors (99.7 % for a
# Gaussian estimate); about ten such comparisons are made per plant.
K_SIGMA = 3.0


def _glide_velocities(low=1e-3, high=1.5, n=25):
    v = np.geomspace(low, high, n)
    return np.concatenate([v, -v])


def _truth():
    return ds.load_lab_truth()


# -- steady glides, eqs. (5.7)-(5.8) ------------------------------------------------------

def test_noise_free_glides_fit_exactly():
    model = LuGre(sigma2=3.9, Fc=1.7, Fs=2.3, vs=0.02)
    v = _glide_velocities()
    fit = idf.fit_steady_state(v, steady_state_friction(model, v), vs=0.02)
    assert fit.Fs_identifiable
    # cond(A) ≈ 10: the solution is exact to a few ulps of the ~2 N values.
    for name in ("Fc", "Fs", "sigma2"):
        assert getattr(fit, name) == pytest.approx(getattr(model, name), rel=1e-12, abs=1e-12)
    assert fit.rms_residual < 1e-13
    assert fit.condition_number < 100


def test_noise_free_directional_glides_fit_exactly():
    model = DirectionalLuGre(LuGre(sigma2=5.0, Fc=2.4, Fs=2.6, vs=0.01),
                             LuGre(sigma2=4.2, Fc=1.9, Fs=2.0, vs=0.015))
    v = _glide_velocities()
    fit = idf.fit_steady_state_directional(v, steady_state_friction(model, v), vs=(0.01, 0.015))
    for side, truth in ((fit.positive, model.positive), (fit.negative, model.negative)):
        for name in ("Fc", "Fs", "sigma2"):
            assert getattr(side, name) == pytest.approx(getattr(truth, name), rel=1e-12)
    assert fit.difference["Fc"] == pytest.approx(0.5, rel=1e-10)


def test_the_printed_sign_of_eq_5_2_would_not_fit():
    # ERRATA E1: data from the printed form F_C + (F_S + F_C) e leave a residual with the
    # corrected regressor unless F_S is read as F_S + 2 F_C.
    v = _glide_velocities()
    vs, Fc, Fs, s2 = 0.01, 2.0, 2.15, 4.6
    e = np.exp(-(v / vs) ** 2)
    printed = (Fc + (Fs + Fc) * e) * np.sign(v) + s2 * v
    fit = idf.fit_steady_state(v, printed, vs)
    assert fit.Fs == pytest.approx(Fs + 2 * Fc, rel=1e-10)


def test_fast_glides_leave_Fs_unidentified():
    model = LuGre()  # vs = 5 mm/s; glides at 0.1 m/s and more carry e^{-400} of F_S
    v = _glide_velocities(0.1, 1.5, 20)
    fit = idf.fit_steady_state(v, steady_state_friction(model, v), vs=model.vs)
    assert not fit.Fs_identifiable and math.isinf(fit.Fs_se) and fit.Fs == fit.Fc
    assert fit.Fc == pytest.approx(model.Fc, rel=1e-12)
    assert fit.sigma2 == pytest.approx(model.sigma2, rel=1e-12)


def test_lab_glides_recover_the_truth_within_reported_uncertainty():
    g = ds.load_glides()
    truth = _truth()["friction"]
    fit = idf.fit_steady_state_directional(
        g.v_ss, g.F_ss, vs=(truth["positive"]["vs"], truth["negative"]["vs"]))
    for side, key in ((fit.positive, "positive"), (fit.negative, "negative")):
        for name in ("Fc", "sigma2"):
            est, se = getattr(side, name), getattr(side, name + "_se")
            assert abs(est - truth[key][name]) <= K_SIGMA * se, (key, name, est, se)
        # The slowest lab glide is ~0.07 m/s, ~10 v_s: no Stribeck information (§5.3:
        # "the low velocity region ... was found by extrapolation").
        assert not side.Fs_identifiable
    assert fit.direction_dependent()
    assert fit.difference["Fc"] > 0 and fit.z_scores["Fc"] > 10


def test_symmetric_fit_misses_direction_dependence():
    g = ds.load_glides()
    sym = idf.fit_steady_state(g.v_ss, g.F_ss, vs=0.005)
    d = idf.fit_steady_state_directional(g.v_ss, g.F_ss, vs=0.005)
    # One model for both directions leaves the 0.5 N Coulomb asymmetry in the residual.
    assert sym.rms_residual > 20 * max(d.positive.rms_residual, d.negative.rms_residual)


def test_unseen_plant_with_stribeck_information():
    # A plant the data files were not made from: lower friction, a wide Stribeck region
    # that the slowest positive glide reaches, another mass and ripple phase.
    pos = LuGre(sigma2=4.0, Fc=2.2, Fs=2.55, vs=0.1)
    neg = LuGre(sigma2=3.6, Fc=1.6, Fs=2.0, vs=0.08)
    plant = replace(labdata.DEFAULT_LAB_PLANT, friction=DirectionalLuGre(pos, neg),
                    cart=Cart(m=1.8), ripple_phase=2.0)
    g = labdata.make_glides(plant, np.random.default_rng(7), voltages=np.arange(4.0, 13.6, 1.0))
    fit = idf.fit_steady_state_directional(g.v_ss, g.F_ss, vs=(pos.vs, neg.vs))
    assert fit.positive.Fs_identifiable
    for side, truth in ((fit.positive, pos), (fit.negative, neg)):
        for name in ("Fc", "Fs", "sigma2"):
            est, se = getattr(side, name), getattr(side, name + "_se")
            assert abs(est - getattr(truth, name)) <= K_SIGMA * se, (name, est, se)


def test_vs_scan_is_flat_when_glides_are_fast_and_finds_vs_otherwise():
    g = ds.load_glides()
    pos = g[g.direction > 0]
    scan = idf.scan_stribeck_velocity(pos.v_ss, pos.F_ss, [0.001, 0.003, 0.005, 0.008])
    # All these v_s give the same (Coulomb + viscous) fit: the residual cannot choose v_s.
    assert not scan.Fs_identifiable.any()
    assert np.ptp(scan.rms_residual) < 1e-9
    model = LuGre(sigma2=4.0, Fc=2.0, Fs=2.5, vs=0.03)
    v = np.geomspace(0.005, 1.0, 30)
    grid = [0.01, 0.02, 0.03, 0.04, 0.06]
    scan = idf.scan_stribeck_velocity(v, steady_state_friction(model, v), grid)
    assert scan.best_vs == 0.03 and scan.rms_residual.min() < 1e-12


def test_fit_steady_state_rejects_bad_input():
    with pytest.raises(ValueError, match="same|one force"):
        idf.fit_steady_state([0.1, 0.2], [1.0], 0.01)
    with pytest.raises(ValueError, match="zeros"):
        idf.fit_steady_state([0.0, 0.1, 0.2, 0.3, 0.4], [0, 1, 2, 3, 4], 0.01)
    with pytest.raises(ValueError, match="Stribeck velocity"):
        idf.fit_steady_state([0.1, 0.2, 0.3, 0.4, 0.5], [1, 2, 3, 4, 5], -0.01)
    with pytest.raises(ValueError, match="NaN"):
        idf.fit_steady_state([0.1, np.nan, 0.3, 0.4], [1, 2, 3, 4], 0.01)
    with pytest.raises(ValueError, match="at least"):
        idf.fit_steady_state([0.1, 0.2, 0.3], [1, 2, 3], 0.5)
    with pytest.raises(ValueError, match="each direction"):
        idf.fit_steady_state_directional([0.1, 0.2, 0.3, 0.4, 0.5], [1, 2, 3, 4, 5], 0.01)


# -- velocity step, eqs. (5.9)-(5.13) -----------------------------------------------------

def test_noise_free_step_recovers_m_and_beta():
    m, beta, K, A = 2.0, 5.5, 0.667, 10.0
    t = np.arange(0, 3.0, 1e-3)
    v = K * A / beta * (1 - np.exp(-t * beta / m))
    fit = idf.fit_velocity_step(t, v, A, K)
    # curve_fit's default tolerances (1e-8 relative) bound the agreement.
    assert fit.m == pytest.approx(m, rel=1e-6)
    assert fit.beta == pytest.approx(beta, rel=1e-6)
    assert fit.tau == pytest.approx(m / beta, rel=1e-6)


def test_noisy_step_recovers_m_and_beta_within_uncertainty():
    m, beta, K, A = 2.0, 4.6, 0.667, 12.0
    rng = np.random.default_rng(3)
    t = np.arange(0, 3.0, 1e-3)
    v = K * A / beta * (1 - np.exp(-t * beta / m)) + rng.normal(0, 0.02, t.size)
    fit = idf.fit_velocity_step(t, v, A, K)
    assert abs(fit.m - m) <= K_SIGMA * fit.m_se
    assert abs(fit.beta - beta) <= K_SIGMA * fit.beta_se


def test_lab_step_recovers_mass_and_viscous_friction():
    step = ds.load_velocity_step()
    truth = _truth()
    K, Fc = truth["cart"]["K"], truth["friction"]["positive"]["Fc"]
    # v_meas is a backward difference: it describes the velocity half a sample earlier.
    t = step.t.to_numpy() - 0.5 / truth["sample_rate"]
    fit = idf.fit_velocity_step(t, step.v_meas, 12.0, K, t_step=0.1, coulomb=Fc)
    assert abs(fit.m - truth["cart"]["m"]) <= K_SIGMA * fit.m_se
    assert abs(fit.beta - truth["friction"]["positive"]["sigma2"]) <= K_SIGMA * fit.beta_se
    # The thesis's eq. (5.13) without the Coulomb force overestimates both by K A/(K A − F_C).
    thesis = idf.fit_velocity_step(t, step.v_meas, 12.0, K, t_step=0.1)
    factor = K * 12.0 / (K * 12.0 - Fc)
    assert thesis.m / fit.m == pytest.approx(factor, rel=1e-9)
    assert thesis.m > truth["cart"]["m"] * 1.3


def test_fit_velocity_step_rejects_bad_input():
    t = np.arange(0, 1, 0.01)
    with pytest.raises(ValueError, match="nonzero"):
        idf.fit_velocity_step(t, t, 0.0, 0.667)
    with pytest.raises(ValueError, match="increasing"):
        idf.fit_velocity_step(t[::-1], t, 1.0, 0.667)
    with pytest.raises(ValueError, match="would not move"):
        idf.fit_velocity_step(t, t, 1.0, 0.667, coulomb=1.0)
    with pytest.raises(ValueError, match="direction"):
        idf.fit_velocity_step(t, -t, 1.0, 0.667)


# -- presliding damping, eqs. (5.14)-(5.15) -----------------------------------------------

def test_bristle_damping_uses_the_corrected_natural_frequency():
    b = idf.bristle_damping(m=2.0, sigma0=1e5, xi=0.5, sigma2=4.6)
    # ERRATA E6: ω_n = √(σ0/m) = 223.6 rad/s, not the printed 250.
    assert b.omega_n == pytest.approx(math.sqrt(5e4), rel=1e-15)
    assert b.sigma1 == pytest.approx(2 * 2.0 * 0.5 * math.sqrt(5e4) - 4.6, rel=1e-15)
    # The thesis's σ1 = 495 N·s/m corresponds to ξ ≈ 0.56.
    xi_thesis = (495 + 4.6) / (2 * 2.0 * math.sqrt(5e4))
    assert round(xi_thesis, 2) == 0.56
    assert idf.bristle_damping(2.0, 1e5, xi_thesis, 4.6).sigma1 == pytest.approx(495, rel=1e-12)


def test_bristle_damping_rejects_bad_input():
    with pytest.raises(ValueError, match="mass"):
        idf.bristle_damping(0.0, 1e5, 0.5, 4.6)
    with pytest.raises(ValueError, match="< 0"):
        idf.bristle_damping(2.0, 1e5, 1e-4, 4.6)


# -- inverse dynamic model LS ---------------------------------------------------------------

def test_idim_recovers_a_known_model():
    # An exactly known rigid-body + friction force along a smooth trajectory at 1 kHz.
    t = np.arange(0, 20, 1e-3)
    w = 2 * np.pi * 0.3
    q = 0.1 * np.sin(w * t) + 0.03 * np.sin(3.1 * w * t)
    qd = 0.1 * w * np.cos(w * t) + 0.03 * 3.1 * w * np.cos(3.1 * w * t)
    qdd = -0.1 * w**2 * np.sin(w * t) - 0.03 * (3.1 * w) ** 2 * np.sin(3.1 * w * t)
    theta = dict(M=95.0, Fv=200.0, Fc=20.0, offset=-3.0)
    force = theta["M"] * qdd + theta["Fv"] * qd + theta["Fc"] * np.sign(qd) + theta["offset"]
    fit = idf.idim_ls(t, q, force)
    # Only the sign column differs from the truth (its jumps are smoothed by the
    # parallel filter identically on both sides); 0.5 % is well above that effect.
    for name, value in theta.items():
        assert fit.as_dict()[name] == pytest.approx(value, rel=5e-3), name
    assert fit.relative_residual < 1e-2


def test_idim_on_emps_predicts_validation(emps_dir, capsys):
    # How long it takes is measured by `python benchmarks/run.py --panels`, not asserted here.
    est, val = ds.load_emps("estimation"), ds.load_emps("validation")
    results = {}
    for asym in (False, True):
        fit = idf.idim_ls(est.t, est.qm, est.force, asymmetric=asym)
        pred = idf.idim_predict(fit, val.t, val.qm, val.force)
        results[asym] = (fit, pred)
    sym, asym = results[False][0], results[True][0]
    # Physical signs and a well-determined fit; these are sanity bounds, not target values.
    assert sym.as_dict()["M"] > 0 and sym.as_dict()["Fv"] > 0 and sym.as_dict()["Fc"] > 0
    assert np.all(sym.relative_std < 0.05) and np.all(asym.relative_std < 0.05)
    assert sym.condition_number < 1e4
    # The symmetric model is the asymmetric one with equal (Fv, Fc) and the offset absorbed:
    # the richer model cannot fit worse.
    assert asym.relative_residual <= sym.relative_residual + 1e-12
    for asym_flag, (fit, pred) in results.items():
        assert pred.relative_error < 0.2
        with capsys.disabled():
            print(f"\nEMPS IDIM-LS ({'asymmetric' if asym_flag else 'symmetric'}): "
                  f"{ {k: round(v, 3) for k, v in fit.as_dict().items()} }, relative residual "
                  f"{fit.relative_residual:.4f}, cond {fit.condition_number:.1f}, "
                  f"validation relative error {pred.relative_error:.4f}")


def test_idim_rejects_bad_input():
    t = np.arange(0, 2, 1e-3)
    with pytest.raises(ValueError, match="same length"):
        idf.idim_ls(t, t[:-1], t)
    with pytest.raises(ValueError, match="Nyquist"):
        idf.idim_ls(t, t, t, cutoff_hz=600.0)
    with pytest.raises(ValueError, match="uniformly"):
        idf.idim_ls(np.sort(np.random.default_rng(0).uniform(0, 2, t.size)), t, t)
    with pytest.raises(ValueError, match="IdimFit"):
        idf.idim_predict("fit", t, t, t)


def test_idim_fit_runs_as_lugre_at_the_encoder_resolution():
    fit = idf.IdimFit(names=("M", "Fv", "Fc", "offset"), theta=np.array([95.0, 200.0, 20.0, -3.0]),
                      std=np.ones(4), relative_std=np.ones(4), relative_residual=0.04,
                      condition_number=26.0, n_samples=100, settings={})
    friction, cart, offset = fit.to_lugre(ds.EMPS_COUNT)
    # Coulomb at the encoder's resolution: the whole presliding range is one count.
    assert friction.Fs == friction.Fc == 20.0 and friction.Fc / friction.sigma0 == ds.EMPS_COUNT
    assert friction.sigma2 == 200.0 and cart.m == 95.0 and cart.K == 1.0 and offset == -3.0
    # Critically damped presliding (ξ = 1, eqs. 5.14–5.15): σ1 + σ2 = 2 √(σ0 m).
    assert friction.sigma1 + friction.sigma2 == pytest.approx(2 * math.sqrt(friction.sigma0 * 95))
    asym = replace(fit, names=idf.IDIM_PARAMETERS["asymmetric"], theta=np.ones(5))
    with pytest.raises(ValueError, match="symmetric IDIM fit"):
        asym.to_lugre(ds.EMPS_COUNT)
    with pytest.raises(ValueError, match="encoder count"):
        fit.to_lugre(0.0)


# -- the package: every name it exported as one module, each defined in one place -------------

#: frictionlib.identification.__all__ as it was when it was one module (before issue 22).
ONE_MODULE_NAMES = (
    "SteadyStateFit", "DirectionalSteadyStateFit", "StribeckScan", "fit_steady_state",
    "fit_steady_state_directional", "scan_stribeck_velocity", "steady_state_regressor",
    "StepFit", "fit_velocity_step", "BristleDamping", "bristle_damping", "IdimFit",
    "IdimPrediction", "idim_regressor", "idim_ls", "idim_predict", "LinearViscous",
    "ErrorMetrics", "OpenLoopComparison", "compare_open_loop", "THESIS_LINEAR_BETA", "Record",
    "RECORD_ROLES", "MIN_RECORD_SAMPLES", "UNIFORM_TOLERANCE", "FitMetrics", "fit_metrics",
    "simulate_record", "validate_model", "predict_force", "find_glides", "identify",
    "SCORE_BATCHES", "Identification", "IDENTIFIED_REL_SE", "WEAK_REL_SE", "VERDICTS",
    "PARAMETER_INFO", "STRIBECK_VELOCITY_RANGE", "parameter_names", "parameter_label",
    "build_model", "model_values", "IdentifiedModel", "save_model", "load_model",
    "MODEL_FORMAT", "configure_cli", "run_cli")


def test_the_package_still_exports_every_name_of_the_module():
    import frictionlib.records as records

    assert set(ONE_MODULE_NAMES) <= set(idf.__all__)
    assert len(set(idf.__all__)) == len(idf.__all__)
    assert all(hasattr(idf, name) for name in idf.__all__)
    assert idf.Record is records.Record          # one record type, from the layer below


def test_every_exported_name_comes_from_one_submodule():
    import importlib
    import pkgutil

    homes = {}
    for info in pkgutil.iter_modules(idf.__path__):
        module = importlib.import_module(f"{idf.__name__}.{info.name}")
        for name in getattr(module, "__all__", ()):
            homes.setdefault(name, []).append(info.name)
    assert not {n: h for n, h in homes.items() if len(h) > 1}
    # Every name of the package is a submodule's own, except the record's (frictionlib.records).
    record_names = {"Record", "RECORD_ROLES", "MIN_RECORD_SAMPLES", "UNIFORM_TOLERANCE"}
    assert set(idf.__all__) - record_names <= set(homes)
    for name in set(idf.__all__) - record_names:
        assert getattr(idf, name) is getattr(
            importlib.import_module(f"{idf.__name__}.{homes[name][0]}"), name), name


# -- open-loop validation, figs. 5.2-5.4 ---------------------------------------------------

def test_linear_model_error_is_several_times_lugre_on_the_ramp():
    log = ds.load_open_loop("ramp")
    cmp_ = idf.compare_open_loop(log)  # thesis LuGre (§5.4) and linear β = 5.5 N·s/m
    lugre, linear = cmp_.metrics["lugre"], cmp_.metrics["linear"]
    # Thesis §5.4: the linear model predicts "more than 3 times" the actual position.
    assert linear.final_ratio > 3
    assert linear.rms > 3 * lugre.rms
    assert {"t", "u", "x_log", "x_lugre", "error_linear"} <= set(cmp_.data.columns)


def test_identified_model_beats_the_thesis_model_on_lab_logs():
    g = ds.load_glides()
    truth = _truth()
    model = idf.fit_steady_state_directional(g.v_ss, g.F_ss, vs=0.005).to_lugre()
    cart = Cart(m=truth["cart"]["m"], K=truth["cart"]["K"])
    for kind in ("ramp", "decreasing"):
        cmp_ = idf.compare_open_loop(ds.load_open_loop(kind),
                                     {"thesis": LuGre(), "identified": model}, cart=cart)
        assert cmp_.metrics["identified"].rms < cmp_.metrics["thesis"].rms, kind


def test_linear_replay_matches_the_analytic_response():
    # u = const from rest: x(t) = v∞ (t − τ (1 − e^{−t/τ})), exact for a ZOH of a constant.
    t = np.arange(0, 2, 1e-3)
    import pandas as pd
    log = pd.DataFrame({"t": t, "u": np.full(t.size, 6.0), "x": np.zeros(t.size)})
    cart = Cart()
    x = idf.compare_open_loop(log, {"lin": idf.LinearViscous(5.5)}, cart=cart).data["x_lin"]
    tau, vinf = cart.m / 5.5, cart.K * 6.0 / 5.5
    assert np.allclose(x, vinf * (t - tau * (1 - np.exp(-t / tau))), rtol=1e-10, atol=1e-14)


def test_compare_open_loop_rejects_bad_input():
    log = ds.load_open_loop("ramp")
    with pytest.raises(ValueError, match="column"):
        idf.compare_open_loop(log.drop(columns="u"))
    with pytest.raises(ValueError, match="allowed"):
        idf.compare_open_loop(log, {"bad": 5.5})
    with pytest.raises(ValueError, match="> 0"):
        idf.LinearViscous(-1.0)


# -- the fit's fast paths give what the plain computations give ---------------------------------

def test_the_replayed_input_read_by_indexing_is_the_per_sample_call():
    from frictionlib.identification.replay import open_loop

    levels = np.random.default_rng(4).normal(size=50)
    ol = open_loop(levels, 1000.0)
    # The kernel's sample times, times between samples and beyond the ends: the indexed
    # played() must equal the voltage called at each time, exactly (the same sample).
    times = np.concatenate([np.arange(50) / 1000.0, [0.00049, 0.0005, 0.0125, -0.003, 0.2]])
    assert ol.played(times).tolist() == [ol.voltage(t) for t in times.tolist()]


def test_newey_west_by_fft_is_the_sum_over_lags():
    from frictionlib.identification.uncertainty import score_meats

    rng = np.random.default_rng(2)
    n, p = 2000, 3
    J = rng.normal(size=(n, p))
    r = np.cumsum(rng.normal(size=n)) * 1e-3          # a wandering residual: L of tens
    hac, _, widths = score_meats(J, r, [slice(0, n)])
    S, L = J * r[:, None], widths[0]
    assert L > 5
    ref = S.T @ S
    for lag in range(1, L):
        G = S[lag:].T @ S[:-lag]
        ref += (1.0 - lag / L) * (G + G.T)
    # Rounding only: the FFT sums the same products in another order.
    np.testing.assert_allclose(hac, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def test_blas_threads_restores_the_thread_count():
    from frictionlib.identification import _numerics

    libraries = _numerics._openblas_libraries()
    before = [int(get()) for _, get in libraries]
    with _numerics.blas_threads(1):
        if libraries and not _has_threadpoolctl():
            assert all(int(get()) == 1 for _, get in libraries)
    assert [int(get()) for _, get in libraries] == before


def _has_threadpoolctl():
    try:
        import threadpoolctl  # noqa: F401
    except ImportError:
        return False
    return True
