"""The one registry of names (frictionlib.registry): every controller kind builds by name."""

import math

import pytest

from frictionlib import maps, registry, thesis
from frictionlib.controllers import (
    ADRC,
    COAL,
    PD,
    PID,
    AntiWindupPID,
    DynamicFeedback,
    FeedforwardPD,
)


def test_thesis_reexports_the_registry():
    # One place: the thesis layer and the maps use the registry's objects, not copies.
    for name in ("controller", "controller_kind", "sensing", "reference", "APPARATUS", "NAMES"):
        assert getattr(thesis, name) is getattr(registry, name)
    assert maps.CONTROLLER_KEYS == tuple(registry.CONTROLLER_KINDS)


@pytest.mark.parametrize("key, cls", [("PD", PD), ("COAL", COAL), ("DF", DynamicFeedback),
                                      ("PID", PID), ("AWPID", AntiWindupPID),
                                      ("FFPD", FeedforwardPD), ("ADRC", ADRC)])
def test_every_kind_builds_from_its_defaults_and_its_aliases(key, cls):
    assert type(registry.controller(key)) is cls
    for alias in registry.CONTROLLER_KINDS[key].aliases:
        assert type(registry.controller(alias.upper())) is cls, alias


def test_pole_forms_agree():
    # −b ± b i given three ways gives the same gains (b = 10: radius 10·√2).
    by_pole = registry.controller("DF", pole=-10 + 10j)
    by_b = registry.controller("DF", b=10.0)
    by_radius = registry.controller("DF", pole_radius=10.0 * math.sqrt(2.0))
    assert by_pole.alpha == by_b.alpha == pytest.approx(by_radius.alpha, rel=1e-12)
    assert registry.controller("PD", b=4.0).k1 == pytest.approx(64.0)
    with pytest.raises(ValueError, match="one of pole, b, pole_radius"):
        registry.controller("PD", pole=-4 + 4j, b=4.0)


def test_gains_or_pole_not_both():
    assert registry.controller("PID", kp=3.0, ki=4.0, kd=6.0).ki == 4.0
    assert registry.controller("PID", pole=-4 + 4j, ki=100.0).kp == pytest.approx(64.0)
    with pytest.raises(ValueError, match="give either a pole or all of kp, ki, kd"):
        registry.controller("PID", kp=3.0, kd=6.0, pole=-4 + 4j)
    with pytest.raises(ValueError, match="missing k2"):
        registry.controller("PD", k1=10.0)
    with pytest.raises(ValueError, match="unknown setting"):
        registry.controller("COAL", gamma=1.0)


def test_sensing_only_for_kinds_with_a_thesis_apparatus():
    assert registry.sensing("new").velocity_every == 25
    with pytest.raises(ValueError, match="thesis apparatus"):
        registry.sensing("ADRC")


def test_controller_setup_is_the_thesis_apparatus_of_its_kind():
    # The one ControllerSetup (notebooks 04 and 08): name defaults to the kind, the rate and
    # velocity estimate are the registry's APPARATUS, make() builds through controller().
    coal = registry.ControllerSetup("COAL", "C-O-A-L", dict(k1=300.0), name="C-O-A-L")
    assert coal.name == "C-O-A-L" and coal.apparatus is registry.APPARATUS["COAL"]
    assert (coal.sample_rate, coal.velocity_every, coal.filter_a) == (3000.0, 10, 80.0)
    made = coal.make()
    assert isinstance(made, COAL) and (made.k1, made.k2) == (300.0, 450.0)
    assert registry.ControllerSetup("PD", "PD").name == "PD"
    assert coal.sensing(0.5).encoder_phase == 0.5
    with pytest.raises(ValueError, match="thesis apparatus, one of PD, COAL, DF"):
        registry.ControllerSetup("ADRC", "ADRC")
    with pytest.raises(ValueError, match="must be a dict"):
        registry.ControllerSetup("PD", "PD", settings=(("pole", -4 + 4j),))
