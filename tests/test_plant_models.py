"""Tests of frictionlib.plant_models: the cart with elasto-plastic and GMS friction.

The defining properties of the two models as plants (no drift below break-away; the
Coulomb/Stribeck steady state at constant velocity; non-local memory), the stability and
accuracy of their integrators, and their use in :func:`frictionlib.simulate` under every
sensing option and both engines (the compiled kernel gives the Python loop's record), with the
controllers keeping their LuGre model.
"""

import math

import numpy as np
import pytest
from engine_agreement import assert_agree
from hypothesis import given, settings
from hypothesis import strategies as st

from frictionlib import friction as fr
from frictionlib import simulate, simulate_batch, simulate_open_loop
from frictionlib.controllers import COAL, PD, DynamicFeedback
from frictionlib.params import GMS, Cart, DirectionalLuGre, ElastoPlastic, LuGre, Sensing
from frictionlib.plant import Plant
from frictionlib.plant_models import ElastoPlasticPlant, GMSPlant, make_plant
from frictionlib.references import Sine, Step
from frictionlib.simulation import SimulationError

EP = ElastoPlastic()
GMS6 = GMS()
NEW_MODELS = {"elasto-plastic": EP, "GMS": GMS6}
CART = Cart()


def _drift_per_cycle(model, bias=0.5, amplitude=0.4, cycles=8, rate=200.0):
    """Mean change of x [m] between the ends of periods 3…cycles of f = bias + A sin(2π t)."""
    def force(t):
        return bias * min(t, 1.0) + amplitude * math.sin(2 * math.pi * t)
    d = simulate_open_loop(lambda t: force(t) / CART.K, float(cycles), rate, friction=model,
                           cart=CART).data
    ends = d["x"].to_numpy()[:: int(rate)]
    return float(np.mean(np.diff(ends[2:])))


# -- the factory --------------------------------------------------------------------------------

def test_make_plant_picks_the_integrator_of_the_model():
    assert type(make_plant(LuGre())) is Plant
    assert type(make_plant(DirectionalLuGre(LuGre(), LuGre(Fs=2.5)))) is Plant
    assert type(make_plant(EP)) is ElastoPlasticPlant
    assert type(make_plant(GMS6)) is GMSPlant
    with pytest.raises(ValueError, match="expected one of LuGre, DirectionalLuGre"):
        make_plant("LuGre")
    with pytest.raises(ValueError, match="expected one of"):   # one model, one scenario
        make_plant([LuGre(), LuGre(Fs=2.5)])


def test_plant_argument_checks():
    with pytest.raises(ValueError, match="is not an ElastoPlastic"):
        ElastoPlasticPlant(GMS6)
    with pytest.raises(ValueError, match="is not a GMS"):
        GMSPlant(EP)
    with pytest.raises(ValueError, match="max_substep"):
        GMSPlant(GMS6, CART, max_substep=0.0)
    with pytest.raises(ValueError, match="is not a Cart"):
        ElastoPlasticPlant(EP, cart=2.0)
    with pytest.raises(ValueError, match="5 entries for 6 blocks"):
        GMSPlant(GMS6).step(0.0, 0.0, np.zeros(5), 0.0, 1e-3)


def test_plants_agree_with_the_model_functions():
    # The plants' scalar friction force and α equal the vectorised definitions of friction.py
    # (random states, both signs, inside and beyond the thresholds; rounding only).
    rng = np.random.default_rng(7)
    ep, gms = ElastoPlasticPlant(EP), GMSPlant(GMS6)
    limits = np.array(GMS6.break_deflections)
    for _ in range(500):
        v = float(rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-7, 0))
        z = float(rng.uniform(-1.2, 1.2) * EP.z_max)
        assert ep.friction_force(v, z) == pytest.approx(float(fr.ep_force(EP, z, v)),
                                                        rel=1e-12, abs=1e-12)
        assert ep.alpha(v, z) == pytest.approx(float(fr.ep_alpha(EP, z, v)), abs=1e-12)
        zs = rng.uniform(-1.2, 1.2, 6) * limits
        assert gms.friction_force(v, zs) == pytest.approx(float(fr.gms_force(GMS6, zs, v)),
                                                          rel=1e-12, abs=1e-12)


# -- defining properties -------------------------------------------------------------------------

def test_elasto_plastic_does_not_drift_below_break_away_lugre_does():
    # 0.5 N ± 0.4 N never exceeds σ0 z_ba = 1 N: the elasto-plastic bristles stay elastic and
    # the step is the exact solution of a linear mass-spring-damper, so x returns to the same
    # value every period up to rounding (measured 1e-22 m; the band is a femtometre). LuGre
    # creeps forward (measured 4.1 µm per period).
    assert abs(_drift_per_cycle(EP)) < 1e-15
    assert _drift_per_cycle(LuGre()) > 1e-6


def test_elasto_plastic_drifts_once_the_force_leaves_the_stiction_region():
    # The property is conditional: 0.9 N ± 0.4 N reaches 1.3 N > σ0 z_ba, so the bristles
    # yield on every crest and the position ratchets forward (measured ≈ 0.4 µm per period).
    assert _drift_per_cycle(EP, bias=0.9) > 1e-8


def test_gms_does_not_drift_under_a_repeated_force_cycle():
    # Non-local memory: after the first period every block repeats its cycle exactly, so the
    # weakest blocks slip back and forth but the position returns (measured 1e-20 m).
    assert abs(_drift_per_cycle(GMS6)) < 1e-15


@pytest.mark.parametrize("name", NEW_MODELS)
@pytest.mark.parametrize("v_star", [0.02, -0.02, 0.1, 1.0, -1.0])
def test_constant_velocity_is_the_stribeck_steady_state(name, v_star):
    # Started on the steady state z_ss(v*) with f = F_ss(v*) (eq. 5.2, ERRATA E1), the cart
    # keeps v* and the friction stays F_ss for 1 s: the Stribeck curve is an equilibrium of
    # both plants (measured: exact to rounding; the band allows 1e-9 relative).
    model = NEW_MODELS[name]
    f = float(fr.steady_state_friction(model, v_star))
    if isinstance(model, GMS):
        s = float(fr.gms_threshold(model, v_star))
        z = np.sign(v_star) * np.array(model.alpha) * s / np.array(model.stiffness)
    else:
        z = float(fr.lugre_z_ss(model, v_star))
    plant = make_plant(model, CART)
    x, v = 0.0, v_star
    for _ in range(100):
        x, v, z = plant.step(x, v, z, f, 0.01)
    assert v == pytest.approx(v_star, rel=1e-9)
    assert plant.friction_force(v, z) == pytest.approx(f, rel=1e-9)


@pytest.mark.parametrize("name", NEW_MODELS)
def test_from_rest_a_large_force_settles_on_the_steady_state(name):
    # f = F_ss(0.2 m/s) > F_s: the cart breaks away and settles at 0.2 m/s with time constant
    # m/σ2 ≈ 0.43 s; after 10 s the remaining error is e^{-23} of the start (band 1e-6).
    model = NEW_MODELS[name]
    f = float(fr.steady_state_friction(model, 0.2))
    plant = make_plant(model, CART, max_substep=1e-3)
    x, v, z = 0.0, 0.0, fr.initial_deflection(model, 0.0)
    for _ in range(1000):
        x, v, z = plant.step(x, v, z, f, 0.01)
    assert v == pytest.approx(0.2, rel=1e-6)


# -- stability and accuracy ------------------------------------------------------------------------

@pytest.mark.parametrize("name", NEW_MODELS)
@pytest.mark.parametrize("substep", [1e-4, 1e-3, 1e-2, 5e-2])
def test_coasting_from_high_velocity_is_stable_at_any_step(name, substep):
    # From 1 m/s with no applied force friction stops the cart after about 0.208 m (the
    # 0.1 ms run; dissipation only). With sub-steps up to 50 ms — p h = 2500 at 1 m/s — the
    # step stays stable: the cart stops within 1 % of the same distance (measured: GMS
    # ≤ 0.36 %, elasto-plastic 0.77 % at 10 and 50 ms) and never coasts backwards beyond
    # presliding ringing (|v| < 3 mm/s after the stop, measured 2.1 mm/s: the bristles
    # unloading).
    model = NEW_MODELS[name]
    ref = make_plant(model, CART)
    plant = make_plant(model, CART, max_substep=substep)
    runs = []
    for p in (ref, plant):
        x, v, z = 0.0, 1.0, fr.initial_deflection(model, 0.0)
        vs = []
        for _ in range(200):
            x, v, z = p.step(x, v, z, 0.0, 0.01)
            vs.append(v)
        runs.append((x, np.array(vs)))
    (x_ref, _), (x, vs) = runs
    assert 0.2 < x_ref < 0.21
    assert x == pytest.approx(x_ref, rel=1e-2)
    assert vs.min() > -3e-3 and abs(vs[-1]) < 1e-6
    assert np.all(np.isfinite(vs))


def _ramp_errors(model, substeps, reference_substep=1e-5):
    """Max |x − x_ref| [m] on the open-loop ramp u = 2 t V (3 s at 250 Hz, break-away ≈ 1.6 s)
    for each sub-step, against a run at ``reference_substep``."""
    def ramp(h):
        return simulate_open_loop(lambda t: 2 * t, 3.0, 250.0, friction=model,
                                  max_substep=h).data["x"].to_numpy()
    ref = ramp(reference_substep)
    return [float(np.abs(ramp(h) - ref).max()) for h in substeps]


def test_elasto_plastic_integrator_is_second_order():
    # As LuGre's (plant.py): the error against a 10 µs run falls by ≈ 3.4–3.7 per halving of
    # the sub-step (measured against 1 µs: 6.97, 2.06, 0.56 µm at 0.4, 0.2, 0.1 ms; the 10 µs
    # reference itself is ≈ 100 times closer); at the default 0.1 ms it meets the 2 µm
    # requirement of DEFAULT_MAX_SUBSTEP.
    e4, e2, e1 = _ramp_errors(EP, (4e-4, 2e-4, 1e-4))
    assert e1 < 1e-6
    assert e4 / e2 > 3.0 and e2 / e1 > 3.0


def _ep_rhs(t, y, f):
    """The elasto-plastic cart from the model's own definitions (friction.ep_zdot), not the
    plant's scalar code: the independent side of the Radau comparison."""
    _, v, z = y
    zdot = float(fr.ep_zdot(EP, z, v))
    return [v, (f - EP.sigma0 * z - EP.sigma1 * zdot - EP.sigma2 * v) / CART.m, zdot]


#: Open-loop inputs [V] of the Radau comparison (3 s at 250 Hz, zero-order hold): a ramp
#: through break-away (K u = F_S at 1.6 s) and a sine with two reversals per second.
EP_OPEN_LOOP = {"u = 2t": lambda t: 2 * t, "u = 6 sin 2t": lambda t: 6 * math.sin(2 * t)}


@pytest.fixture(scope="module")
def ep_radau():
    """x(t_k) [m] of scipy's Radau (rtol 1e-10, atol per component) for each EP_OPEN_LOOP input,
    one solve per held period (about 2 s each)."""
    from scipy.integrate import solve_ivp
    out = {}
    for name, voltage in EP_OPEN_LOOP.items():
        y, xs = np.zeros(3), [0.0]
        for k in range(750):
            t0 = k / 250.0
            # atol per component: x ~ 0.1 m, v ~ 0.3 m/s, z ~ 1e-5 m
            sol = solve_ivp(_ep_rhs, (t0, t0 + 1 / 250.0), y, method="Radau", rtol=1e-10,
                            atol=[1e-12, 1e-10, 1e-15], args=(CART.K * voltage(t0),))
            assert sol.success, sol.message
            y = sol.y[:, -1]
            xs.append(y[0])
        out[name] = np.array(xs)
    return out


@pytest.mark.parametrize("name", EP_OPEN_LOOP)
def test_elasto_plastic_plant_matches_radau(name, ep_radau):
    # The requirement of DEFAULT_MAX_SUBSTEP (max |Δx| ≤ 2 µm against a high-accuracy
    # reference), met as for LuGre: measured 0.56 µm (ramp) and 0.37 µm (sine) at 0.1 ms, and
    # 2.06 / 1.32 µm at 0.2 ms, so the band also catches a sub-step rule that doubled.
    x = simulate_open_loop(EP_OPEN_LOOP[name], 3.0, 250.0, friction=EP, cart=CART)
    assert np.abs(x.data["x"].to_numpy() - ep_radau[name]).max() < 1e-6


def test_gms_integrator_is_accurate_at_the_default_substep():
    # Piecewise linear between events (sticking blocks exact, slipping ones exact
    # exponentials): against a 10 µs run the ramp agrees within a few nm at 0.1 ms and 1 ms
    # (measured against 1 µs: 2.5 nm and 29 nm; band 0.1 µm, 20 times below the 2 µm
    # requirement).
    assert max(_ramp_errors(GMS6, (1e-4, 1e-3))) < 1e-7


def test_a_stuck_gms_cart_never_reaches_subnormal_velocities():
    # Stuck after a 10 cm PD step, the exact step makes v decay geometrically; without
    # plant_models.VELOCITY_FLUSH two thirds of these 50 001 samples were subnormal floats
    # (a run 3× slower); now |v| is either 0 or above the flush.
    from frictionlib.plant_models import VELOCITY_FLUSH
    run = simulate(PD.from_poles(-10 + 10j), Step(0.1), 10.0, 5000.0, friction=LuGre(),
                   plant_friction=GMS6, sensing=Sensing.ideal())
    v = np.abs(run.data["v"].to_numpy())
    assert (v == 0).sum() > 1000                       # it did get stuck and flushed
    assert not ((v > 0) & (v < VELOCITY_FLUSH)).any()


def test_gms_blocks_never_exceed_their_thresholds():
    # The return mapping stops a sticking block at α_i s(v); a slipping one relaxes towards it
    # from above, so |k_i z_i| ≤ α_i F_S always (here through break-away and sliding).
    d = simulate_open_loop(lambda t: 2 * t, 3.0, 250.0, friction=GMS6)
    assert d.data["F"].abs().max() < 10.0  # sliding at ≈ 0.3 m/s: Fc + σ2 v ≈ 3.4 N
    plant = GMSPlant(GMS6)
    x, v, z = 0.0, 0.0, np.zeros(6)
    limits = np.array(GMS6.break_deflections)
    for k in range(750):
        x, v, z = plant.step(x, v, z, 2 * k / 250 * CART.K, 1 / 250)
        assert np.all(np.abs(z) <= limits * (1 + 1e-12))


# -- as plants of simulate -----------------------------------------------------------------------

SENSINGS = {
    "ideal": Sensing.ideal(),
    "quantised (PD)": Sensing(),
    "every 10, a = 80 (C-O-A-L)": Sensing.quantised(10, 80.0, encoder_phase=0.3),
    "every 25, a = 60 (new)": Sensing.quantised(25, 60.0, encoder_phase=0.7),
    "printed filter": Sensing.quantised(5, 60.0, filter_form="printed"),
    "exact velocity": Sensing(exact_velocity=True),
    "no DAC": Sensing(dac_bits=None),
    "exact position, DAC": Sensing(counts_per_rev=None),
}
CONTROLLERS = {"PD": (lambda: PD.from_poles(-10 + 10j), 250.0),
               "C-O-A-L": (lambda: COAL(350.0, 450.0, 1e-3), 3000.0),
               "new": (lambda: DynamicFeedback.from_poles(-10 + 10j), 5000.0)}


#: |Δx| allowed between the engines [m]: the bound of tests/engine_agreement.py (10⁻⁷ of one
#: encoder count; the kernel repeats the plants' arithmetic, measured bit-identical).
ENGINE_BAND = 1e-12


def _assert_engines_agree(python, compiled):
    """The records of both engines agree to the matrix bound of tests/engine_agreement.py
    (|Δx| ≤ 1e-12 m, identical encoder counts and DAC codes), and the commands are identical."""
    assert python.settings["engine"] == "python" and compiled.settings["engine"] == "compiled"
    assert_agree(python, compiled)
    np.testing.assert_array_equal(python.data["u_cmd"], compiled.data["u_cmd"])


def _both_engines(make, *args, **kw):
    return (simulate(make(), *args, engine="python", **kw),
            simulate(make(), *args, engine="compiled", **kw))


@pytest.mark.parametrize("sensing", SENSINGS)
@pytest.mark.parametrize("name", NEW_MODELS)
def test_every_sensing_option_runs_the_new_plants_in_both_engines(sensing, name):
    # Each controller keeps the LuGre model (mismatch of structure) and moves the cart towards
    # the 1 cm target (past 1 mm in 0.3 s: every controller's initial force exceeds F_S); the
    # record is complete and finite, and the compiled kernel gives the Python loop's record.
    for cname, (make, rate) in CONTROLLERS.items():
        python, compiled = _both_engines(make, Step(0.01), 0.3, rate,
                                         sensing=SENSINGS[sensing], friction=LuGre(),
                                         plant_friction=NEW_MODELS[name])
        d = python.data
        assert python.settings["plant_friction"] is NEW_MODELS[name]
        assert np.isfinite(d[["x", "v", "z", "F", "u"]].to_numpy()).all(), cname
        assert d["x"].iloc[-1] > 1e-3, cname
        _assert_engines_agree(python, compiled)


@pytest.mark.parametrize("name", NEW_MODELS)
def test_the_controller_keeps_its_lugre_model(name):
    ctrl = DynamicFeedback.from_poles(-10 + 10j)
    simulate(ctrl, Step(0.01), 0.1, 5000.0, friction=LuGre(), plant_friction=NEW_MODELS[name])
    assert isinstance(ctrl.friction, LuGre)


@pytest.mark.parametrize("name", NEW_MODELS)
def test_auto_picks_the_compiled_engine_and_a_subclass_is_refused(name):
    # "auto" runs the kernel for the built-in models; a subclass of one (it may change what
    # the plant computes) is not in the kernel: "auto" falls back, "compiled" says why.
    args = (Step(0.01), 0.5, 250.0)
    kw = dict(sensing=Sensing(), friction=LuGre(), plant_friction=NEW_MODELS[name])
    auto = simulate(PD.from_poles(-10 + 10j), *args, engine="auto", **kw)
    python = simulate(PD.from_poles(-10 + 10j), *args, engine="python", **kw)
    assert auto.settings["engine"] == "compiled"
    _assert_engines_agree(python, auto)
    model = NEW_MODELS[name]
    own = type("Own" + type(model).__name__, (type(model),), {})(
        **{f.name: getattr(model, f.name) for f in model.__dataclass_fields__.values()})
    kw["plant_friction"] = own
    assert simulate(PD.from_poles(-10 + 10j), *args, engine="auto", **kw) \
        .settings["engine"] == "python"
    with pytest.raises(ValueError, match=f"plant friction of type {type(own).__name__}"):
        simulate(PD.from_poles(-10 + 10j), *args, engine="compiled", **kw)


#: Variants that take the kernel's other branches: δ ≠ 2 (a power instead of a square), a
#: GMS of three unequal blocks (fewer blocks than the default six, in one batch with it).
VARIANTS = {"elasto-plastic δ = 1.5": ElastoPlastic(delta=1.5),
            "GMS δ = 1, 3 blocks": GMS(stiffness=(2e4, 3e4, 5e4), alpha=(0.2, 0.3, 0.5),
                                       delta=1.0)}


@pytest.mark.parametrize("name", VARIANTS)
def test_variants_agree_between_engines(name):
    python, compiled = _both_engines(lambda: COAL(350.0, 450.0, 1e-3), Step(0.01), 0.5,
                                     3000.0, sensing=Sensing.quantised(10, 80.0),
                                     friction=LuGre(), plant_friction=VARIANTS[name])
    _assert_engines_agree(python, compiled)


@pytest.mark.parametrize("name", NEW_MODELS)
def test_event_refinement_agrees_between_engines(name):
    # Long sub-steps (2 ms) through the velocity reversals of a 1 Hz sine: the halving of
    # sub-steps whose end contradicts their frozen regime (plant_models.EVENT_STEP) runs
    # (measured in the Python plants: 156 of the 1 668 sub-steps of either model are halves or
    # shorter), and the kernel's stack of pending lengths visits the same sub-steps as the
    # recursion.
    python, compiled = _both_engines(lambda: PD.from_poles(-20 + 20j), Sine(0.005, 2 * math.pi),
                                     3.0, 250.0, sensing=Sensing.ideal(), friction=LuGre(),
                                     plant_friction=NEW_MODELS[name], max_substep=2e-3)
    assert (np.diff(np.sign(python.data["v"].to_numpy()[50:])) != 0).sum() >= 2  # reversals
    _assert_engines_agree(python, compiled)


#: Deterministic examples (the same on every run), no example database, no per-example deadline.
PROPERTY = settings(max_examples=25, derandomize=True, deadline=None, database=None)


@PROPERTY
@given(n=st.integers(1, 8), seed=st.integers(0, 2**16), fs_ratio=st.floats(1.0, 1.6),
       delta=st.sampled_from([0.7, 1.0, 2.0]), sigma1=st.floats(0.0, 800.0),
       C=st.floats(50.0, 5000.0), pole=st.floats(5.0, 30.0),
       sensing=st.sampled_from(list(SENSINGS)), sine=st.booleans())
def test_random_gms_plants_agree_between_engines(n, seed, fs_ratio, delta, sigma1, C, pole,
                                                  sensing, sine):
    # Any valid GMS (1 to 8 blocks of random stiffness and threshold, any Stribeck shape,
    # damping and attraction rate) under any sensing option and a step or a sine with
    # reversals: the kernel's copy of GMSPlant gives the Python loop's record.
    rng = np.random.default_rng(seed)
    k = rng.uniform(0.2, 1.0, n)
    a = rng.uniform(0.1, 1.0, n)
    model = GMS(stiffness=tuple(1e5 * k / k.sum()), alpha=tuple(a / a.sum()), Fc=2.0,
                Fs=2.0 * fs_ratio, delta=delta, sigma1=sigma1, C=C)
    reference = Sine(0.005, 2 * math.pi) if sine else Step(0.01)
    python, compiled = _both_engines(lambda: PD.from_poles(complex(-pole, pole)), reference,
                                     0.4, 1000.0, sensing=SENSINGS[sensing], friction=LuGre(),
                                     plant_friction=model)
    _assert_engines_agree(python, compiled)


@PROPERTY
@given(z_ba=st.floats(0.05, 0.95), fs_ratio=st.floats(1.0, 1.6),
       delta=st.sampled_from([0.7, 1.0, 2.0]), sigma1=st.floats(0.0, 800.0),
       pole=st.floats(5.0, 30.0), sensing=st.sampled_from(list(SENSINGS)), sine=st.booleans())
def test_random_elasto_plastic_plants_agree_between_engines(z_ba, fs_ratio, delta, sigma1, pole,
                                                             sensing, sine):
    # Any valid elasto-plastic model (z_ba anywhere in (0, F_C/σ0), any Stribeck shape and
    # damping): the kernel's copy of ElastoPlasticPlant gives the Python loop's record.
    model = ElastoPlastic(sigma1=sigma1, Fs=2.0 * fs_ratio, delta=delta, z_ba=z_ba * 2e-5)
    reference = Sine(0.005, 2 * math.pi) if sine else Step(0.01)
    python, compiled = _both_engines(lambda: PD.from_poles(complex(-pole, pole)), reference,
                                     0.4, 1000.0, sensing=SENSINGS[sensing], friction=LuGre(),
                                     plant_friction=model)
    _assert_engines_agree(python, compiled)


def test_batch_with_new_plants_equals_single_runs():
    # One compiled batch mixing LuGre, both new models and a 3-block GMS (state and constants
    # padded to the longest scenario) gives each scenario's single Python run.
    plants = [EP, GMS6, LuGre(), VARIANTS["GMS δ = 1, 3 blocks"]]
    batch = simulate_batch([PD.from_poles(-10 + 10j) for _ in plants], Step(0.01), 0.5, 250.0,
                           sensing=Sensing(), friction=LuGre(), plant_friction=plants,
                           engine="compiled")
    for run, plant in zip(batch, plants):
        single = simulate(PD.from_poles(-10 + 10j), Step(0.01), 0.5, 250.0, sensing=Sensing(),
                          friction=LuGre(), plant_friction=plant, engine="python")
        run.settings["engine"] = "compiled"
        _assert_engines_agree(single, run)


@pytest.mark.parametrize("name", NEW_MODELS)
def test_streamed_compiled_run_of_the_new_plants(name, tmp_path):
    # The kernel resumes a scenario chunk after chunk from its state vector (the GMS blocks
    # included): the streamed record equals the in-memory one of the Python loop.
    args = (Step(0.01), 1.0, 1000.0)
    kw = dict(sensing=Sensing.quantised(5, 60.0), friction=LuGre(),
              plant_friction=NEW_MODELS[name], record_every=3)
    python = simulate(PD.from_poles(-10 + 10j), *args, engine="python", **kw)
    streamed = simulate(PD.from_poles(-10 + 10j), *args, engine="compiled",
                        stream_to=tmp_path / "run", **kw)
    data = streamed.data
    assert streamed.settings["engine"] == "compiled"
    assert np.abs(data["x"].to_numpy() - python.data["x"].to_numpy()).max() <= ENGINE_BAND
    np.testing.assert_allclose(data["z"], python.data["z"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(data["u"], python.data["u"])


def test_open_loop_record_of_a_gms_plant():
    # The z column is Σ k_i z_i/Σ k_i and F the GMS friction: at rest under a held force the
    # friction balances it (to 1e-9 N after 1 s: the presliding transient decays as e^{-139 t}).
    run = simulate_open_loop(lambda t: 0.8 / CART.K, 1.0, 1000.0, friction=GMS6, cart=CART)
    d = run.data
    assert d["F"].iloc[-1] == pytest.approx(0.8, abs=1e-9)
    assert d["z"].iloc[-1] * GMS6.sigma0 == pytest.approx(0.8, abs=1e-6)  # σ1 ż, σ2 v ≈ 0
    assert d["z"].dtype == float and d["z"].ndim == 1


def test_gms_initial_deflection_and_divergence():
    # A scalar z0 puts every block at z0 (clipped to its threshold); a diverging loop raises a
    # SimulationError naming the state, as for LuGre.
    run = simulate_open_loop(lambda t: 0.0, 0.01, 1000.0, friction=GMS6,
                             initial_state=(0.0, 0.0, 5e-6))
    expected = fr.recorded_deflection(GMS6, fr.initial_deflection(GMS6, 5e-6))
    assert run.data["z"].iloc[0] == pytest.approx(expected, rel=1e-12)
    with pytest.raises(SimulationError, match="diverged"):
        simulate(PD(-400.0, 0.0), Step(0.01), 5.0, 250.0, friction=LuGre(),
                 plant_friction=GMS6)


@pytest.mark.parametrize("name", NEW_MODELS)
def test_both_engines_start_from_the_same_deflection_and_diverge_alike(name):
    # The kernel starts GMS from the blocks initial_deflection gives (as the Python loop) and
    # stops a diverging run with the same SimulationError: time, state (for GMS the largest
    # block deflection, the value the bound tests) and message.
    model = NEW_MODELS[name]
    z0 = 0.5 * model.z_max
    python, compiled = _both_engines(lambda: PD.from_poles(-10 + 10j), Step(0.01), 0.2,
                                     1000.0, friction=LuGre(), plant_friction=model,
                                     initial_state=(0.0, 0.0, z0))
    _assert_engines_agree(python, compiled)
    assert compiled.data["z"].iloc[0] == pytest.approx(
        float(fr.recorded_deflection(model, fr.initial_deflection(model, z0))), rel=1e-15)
    errors = []
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError, match="diverged") as caught:
            simulate(PD(-400.0, 0.0), Step(0.01), 5.0, 250.0, friction=LuGre(),
                     plant_friction=model, engine=engine)
        errors.append(caught.value)
    assert str(errors[0]) == str(errors[1])
    assert errors[0].t == errors[1].t
