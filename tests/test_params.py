"""Tests of frictionlib.params: thesis defaults and validation of every field."""

import dataclasses
import math

import numpy as np
import pytest

from frictionlib.params import (
    FRICTION_MODELS,
    GMS,
    Cart,
    DirectionalLuGre,
    ElastoPlastic,
    LuGre,
    Sensing,
    validate_number,
)

# -- thesis defaults ---------------------------------------------------------------------------

def test_lugre_defaults_are_the_thesis_values():
    # §5.4: σ0 = 1e5 N/m, σ1 = 495 N·s/m, σ2 = 4.6 N·s/m, Fc = 2.0 N, Fs = 2.15 N, vs = 5 mm/s.
    fr = LuGre()
    assert (fr.sigma0, fr.sigma1, fr.sigma2, fr.Fc, fr.Fs, fr.vs, fr.delta) == \
        (1e5, 495.0, 4.6, 2.0, 2.15, 0.005, 2.0)
    # Property 1 bound of ERRATA "Facts": Fs/σ0 = 2.15e-5 m.
    assert fr.z_max == pytest.approx(2.15e-5, rel=1e-15)


def test_cart_defaults_are_the_thesis_values():
    cart = Cart()
    assert (cart.m, cart.K, cart.u_max) == (2.0, 0.667, 24.0)


def test_sensing_defaults_are_the_quantised_apparatus():
    s = Sensing()
    assert s.counts_per_rev == 3600
    assert s.pulley_radius == 0.026
    assert s.dac_bits == 8
    assert s.velocity_every == 1
    assert s.filter_a is None
    assert s.encoder_phase == 0.0
    assert s.filter_placement == "estimate"      # §6.4.3: filtered with each new estimate
    assert not s.is_ideal


def test_sensing_filter_placement_options():
    for placement in ("estimate", "every_cycle"):
        s = Sensing.quantised(25, 60.0, filter_placement=placement)
        assert s.filter_placement == placement
        assert s.replace(encoder_phase=0.5).filter_placement == placement
    with pytest.raises(ValueError, match="'estimate'.*'every_cycle'"):
        Sensing(filter_placement="Every_Cycle")        # exact spelling, as for filter_form


def test_sensing_resolution_is_about_45_micrometres():
    # 2π · 0.026 m / 3600 = 45.379 µm (ERRATA "Not given": r ≈ 0.026 m → ≈ 45 µm per count).
    res = Sensing().resolution
    assert res == pytest.approx(2 * math.pi * 0.026 / 3600, rel=1e-15)
    assert res == pytest.approx(45.4e-6, abs=0.05e-6)


def test_sensing_ideal():
    s = Sensing.ideal()
    assert s.is_ideal
    assert s.resolution is None
    assert s.dac_bits is None
    assert s.exact_velocity is True


def test_sensing_quantised_constructor_and_replace():
    s = Sensing.quantised(velocity_every=10, filter_a=80.0, encoder_phase=0.25)
    assert (s.velocity_every, s.filter_a, s.encoder_phase) == (10, 80.0, 0.25)
    t = s.replace(encoder_phase=0.5)
    assert t.encoder_phase == 0.5 and t.velocity_every == 10
    with pytest.raises(ValueError, match="encoder_phase"):
        s.replace(encoder_phase=1.0)


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        LuGre().sigma0 = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        Cart().m = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        Sensing().dac_bits = 4


def test_integers_are_stored_as_floats():
    fr = LuGre(sigma0=100000, Fc=2, Fs=3)
    assert isinstance(fr.sigma0, float) and isinstance(fr.Fs, float)
    assert isinstance(Cart(m=3).m, float)


def test_boundary_values_that_are_allowed():
    LuGre(sigma1=0.0, sigma2=0.0)          # no damping, no viscous friction: allowed
    LuGre(Fc=2.0, Fs=2.0)                  # Fs = Fc: no Stribeck drop, allowed
    Cart(K=-0.667)                         # reversed motor wiring: K ≠ 0 is all that is required
    Sensing(encoder_phase=0.0)
    Sensing(encoder_phase=0.999)
    Sensing(velocity_every=1)


# -- every non-physical value raises ValueError naming the field and the value ------------------

def _check_message(excinfo, field, value):
    text = str(excinfo.value)
    assert field in text, text
    assert repr(value) in text or str(value) in text, text


LUGRE_BAD = [
    ("sigma0", 0.0), ("sigma0", -1e5),
    ("sigma1", -1.0),
    ("sigma2", -0.1),
    ("Fc", 0.0), ("Fc", -2.0),
    ("vs", 0.0), ("vs", -0.005),
    ("delta", 0.0),
    ("sigma0", math.nan), ("sigma1", math.nan), ("sigma2", math.nan), ("Fc", math.nan),
    ("Fs", math.nan), ("vs", math.nan), ("delta", math.nan),
    ("sigma0", math.inf), ("Fs", -math.inf),
    ("sigma0", True), ("Fc", False), ("Fs", np.True_),
    ("sigma0", "1e5"), ("Fc", "2.0"), ("vs", b"0.005"),
    ("sigma1", None), ("Fs", [2.15]), ("sigma0", 1 + 2j),
]


@pytest.mark.parametrize("field,value", LUGRE_BAD)
def test_lugre_rejects_non_physical_values(field, value):
    with pytest.raises(ValueError) as excinfo:
        LuGre(**{field: value})
    _check_message(excinfo, field, value)


def test_lugre_rejects_static_below_coulomb():
    with pytest.raises(ValueError) as excinfo:
        LuGre(Fc=2.0, Fs=1.9)
    _check_message(excinfo, "Fs", 1.9)
    # ... and says what is allowed.
    assert "Fc" in str(excinfo.value)


CART_BAD = [
    ("m", 0.0), ("m", -2.0), ("m", math.nan),
    ("K", 0.0), ("K", 0), ("K", math.nan), ("K", math.inf),
    ("u_max", 0.0), ("u_max", -24.0), ("u_max", math.nan),
    ("m", True), ("K", "0.667"), ("u_max", "24"),
]


@pytest.mark.parametrize("field,value", CART_BAD)
def test_cart_rejects_non_physical_values(field, value):
    with pytest.raises(ValueError) as excinfo:
        Cart(**{field: value})
    _check_message(excinfo, field, value)


SENSING_BAD = [
    ("velocity_every", 0), ("velocity_every", -3), ("velocity_every", 2.5),
    ("velocity_every", True), ("velocity_every", "10"), ("velocity_every", math.nan),
    ("encoder_phase", 1.0), ("encoder_phase", -0.1), ("encoder_phase", 1.5),
    ("encoder_phase", math.nan), ("encoder_phase", "0.5"),
    ("counts_per_rev", 0), ("counts_per_rev", -3600), ("counts_per_rev", 3600.0),
    ("counts_per_rev", True), ("counts_per_rev", "3600"),
    ("pulley_radius", 0.0), ("pulley_radius", -0.026), ("pulley_radius", math.nan),
    ("dac_bits", 0), ("dac_bits", 33), ("dac_bits", 8.0), ("dac_bits", True),
    ("filter_a", 0.0), ("filter_a", -80.0), ("filter_a", math.nan), ("filter_a", "80"),
    ("filter_form", "eq6.14"), ("filter_form", None),
    ("exact_velocity", "no"), ("exact_velocity", None),
    ("filter_placement", "each step"), ("filter_placement", None), ("filter_placement", 1),
]


@pytest.mark.parametrize("field,value", SENSING_BAD)
def test_sensing_rejects_non_physical_values(field, value):
    with pytest.raises(ValueError) as excinfo:
        Sensing(**{field: value})
    _check_message(excinfo, field, value)


def test_directional_lugre():
    pos, neg = LuGre(), LuGre(Fc=1.5, Fs=1.8, sigma2=3.0, vs=0.004)
    d = DirectionalLuGre(pos, neg)
    assert d.for_direction(1) is pos and d.for_direction(0) is pos and d.for_direction(-1) is neg
    assert d.sigma0 == 1e5 and d.sigma1 == 495.0
    assert d.z_max == pytest.approx(2.15e-5)
    scaled = d.scaled(2.0)
    assert scaled.positive.Fs == pytest.approx(4.3) and scaled.negative.Fc == pytest.approx(3.0)


@pytest.mark.parametrize("field", ["sigma0", "sigma1", "delta"])
def test_directional_lugre_rejects_different_bristles(field):
    neg = dataclasses.replace(LuGre(), **{field: getattr(LuGre(), field) * 2})
    with pytest.raises(ValueError, match=field):
        DirectionalLuGre(LuGre(), neg)


def test_directional_lugre_rejects_non_models():
    with pytest.raises(ValueError, match="negative"):
        DirectionalLuGre(LuGre(), "LuGre()")


def test_scaled():
    fr = LuGre().scaled(0.5)
    assert (fr.sigma0, fr.sigma1, fr.sigma2, fr.Fc, fr.Fs) == \
        pytest.approx((5e4, 247.5, 2.3, 1.0, 1.075))
    assert (fr.vs, fr.delta) == (0.005, 2.0)
    # The deflection bound Fs/σ0 is scale-invariant.
    assert fr.z_max == pytest.approx(LuGre().z_max, rel=1e-14)
    for bad in (0.0, -1.0, math.nan, "2"):
        with pytest.raises(ValueError, match="factor"):
            LuGre().scaled(bad)


def test_validate_number_directly():
    assert validate_number("X", "a", 3) == 3.0
    assert validate_number("X", "a", np.float32(0.5), low=0, high=1, high_open=True) == 0.5
    with pytest.raises(ValueError, match=r"X\.a = 1\.0"):
        validate_number("X", "a", 1.0, low=0, high=1, high_open=True, allowed="in [0, 1)")
    with pytest.raises(ValueError, match=r"X\.a = 0"):
        validate_number("X", "a", 0, low=0, low_open=True)


# -- the classic set of Canudas de Wit et al. (1995) ---------------------------------------------

def test_canudas1995_is_the_classic_set():
    p = LuGre.canudas1995()
    assert (p.sigma0, p.sigma2, p.Fc, p.Fs, p.vs, p.delta) == (1e5, 0.4, 1.0, 1.5, 1e-3, 2.0)
    assert p.sigma1 == math.sqrt(1e5)
    assert Cart.canudas1995() == Cart(m=1.0, K=1.0, u_max=100.0)


# -- the models after LuGre ----------------------------------------------------------------------

def test_elasto_plastic_defaults_and_from_lugre():
    ep = ElastoPlastic()
    base = LuGre()
    assert (ep.sigma0, ep.sigma1, ep.sigma2, ep.Fc, ep.Fs, ep.vs, ep.delta) == \
        (base.sigma0, base.sigma1, base.sigma2, base.Fc, base.Fs, base.vs, base.delta)
    assert ep.z_ba == pytest.approx(0.5 * base.Fc / base.sigma0, rel=1e-15)
    assert ep.lugre == base and ep.z_max == base.z_max
    classic = ElastoPlastic.from_lugre(LuGre.canudas1995(), z_ba=2e-6)
    assert classic.lugre == LuGre.canudas1995() and classic.z_ba == 2e-6
    with pytest.raises(ValueError, match="is not a LuGre"):
        ElastoPlastic.from_lugre(ep)


@pytest.mark.parametrize("field,value,match", [
    ("z_ba", 0.0, "z_ba"), ("z_ba", 2e-5, r"\(0, 2e-05\) m"), ("z_ba", -1e-6, "z_ba"),
    ("z_ba", "1e-6", "expected a number"), ("sigma0", 0.0, "sigma0"), ("Fs", 1.0, "Fs"),
    ("vs", 0.0, "vs"), ("sigma1", -1.0, "sigma1"), ("delta", math.nan, "finite")])
def test_elasto_plastic_rejects_non_physical_values(field, value, match):
    with pytest.raises(ValueError, match=match):
        ElastoPlastic(**{field: value})


def test_gms_defaults():
    g = GMS()
    assert g.n_blocks == 6 and g.sigma0 == pytest.approx(1e5, rel=1e-15)
    assert math.fsum(g.alpha) == pytest.approx(1.0, abs=1e-15)
    assert (g.Fc, g.Fs, g.vs, g.sigma1, g.sigma2, g.C) == (2.0, 2.15, 0.005, 495.0, 4.6, 500.0)
    assert g == GMS.from_lugre(LuGre())
    assert sum(g.damping) == pytest.approx(495.0, rel=1e-14)
    assert g.z_max == max(g.break_deflections)
    # The weakest blocks break first: thresholds grow with the bin of the exponential split.
    assert list(g.break_deflections) == sorted(g.break_deflections)


@pytest.mark.parametrize("n", [1, 3, 6, 20])
def test_gms_from_lugre_mimics_the_virgin_curve(n):
    # Σ min(k_i x, α_i F_S) against LuGre's slow virgin curve F_S (1 − e^{−x/g}), g = F_S/σ0:
    # same slope at 0 and limit F_S; the largest gap shrinks about as 1/n (one block: the
    # elastic-perfectly-plastic curve, 1/e = 37 % of F_S at x = g; measured 0.368, 0.122,
    # 0.061, 0.018 of F_S for 1, 3, 6, 20 blocks; bands 5-10 % above).
    base = LuGre()
    g = GMS.from_lugre(base, n_blocks=n)
    x = np.linspace(0.0, 10 * base.z_max, 4001)
    k, a = np.array(g.stiffness), np.array(g.alpha)
    F = np.minimum(np.outer(x, k), a * base.Fs).sum(axis=1)
    F_lugre = base.Fs * (1 - np.exp(-x / base.z_max))
    assert g.sigma0 == pytest.approx(base.sigma0, rel=1e-14)
    assert F[-1] == pytest.approx(base.Fs, rel=1e-12)
    gap = np.abs(F - F_lugre).max() / base.Fs
    assert gap < {1: 0.38, 3: 0.13, 6: 0.065, 20: 0.02}[n]


@pytest.mark.parametrize("kwargs,match", [
    (dict(stiffness=(), alpha=()), "non-empty sequence"),
    (dict(stiffness="1e5", alpha=(1.0,)), "non-empty sequence"),
    (dict(stiffness=(1e5, 1e5), alpha=(1.0,)), "2 stiffnesses but 1 threshold"),
    (dict(stiffness=(1e5, -1.0), alpha=(0.5, 0.5)), r"stiffness\[1\]"),
    (dict(stiffness=(1e5,), alpha=(0.9,)), "must sum to 1"),
    (dict(stiffness=(1e5, 1e5), alpha=(1.5, -0.5)), r"alpha\[1\]"),
    (dict(C=0.0), "attraction rate"),
    (dict(Fs=1.0), "static friction must be >= Fc"),
    (dict(sigma1=-1.0), "micro-damping"),
])
def test_gms_rejects_non_physical_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GMS(**kwargs)


def test_gms_from_lugre_arguments():
    with pytest.raises(ValueError, match="n_blocks"):
        GMS.from_lugre(LuGre(), n_blocks=0)
    with pytest.raises(ValueError, match="is not a LuGre"):
        GMS.from_lugre(GMS())
    assert GMS.from_lugre(LuGre.canudas1995(), C=50.0).C == 50.0


def test_friction_models_registry():
    assert FRICTION_MODELS == (LuGre, DirectionalLuGre, ElastoPlastic, GMS)
    for cls in (ElastoPlastic, GMS):
        with pytest.raises(dataclasses.FrozenInstanceError):
            cls().Fc = 3.0
