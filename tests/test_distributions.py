"""frictionlib.distributions: seeded plant distributions and batches over their draws."""

import math

import numpy as np
import pytest

import frictionlib as fl
from frictionlib.controllers import COAL
from frictionlib.distributions import PlantDistribution, Spread, batch_kwargs
from frictionlib.params import (
    Cart,
    DirectionalLuGre,
    EncoderFaults,
    LuGre,
    Ripple,
    Sensing,
    Transmission,
)
from frictionlib.references import Step
from frictionlib.simulation import kernel


def test_the_same_seed_draws_the_same_plants_and_another_seed_others():
    dist = PlantDistribution(mass=Spread(0.1), delay=(0.0, 2e-3))
    assert dist.sample(5, seed=3) == dist.sample(5, seed=3)
    assert dist.sample(5, seed=3) != dist.sample(5, seed=4)


def test_a_uniform_spread_stays_in_its_support_and_is_centred():
    plants = PlantDistribution(friction=Spread(0.2)).sample(4000, seed=0)
    fc = np.array([p.friction.Fc for p in plants]) / LuGre().Fc
    assert fc.min() >= 0.8 and fc.max() <= 1.2
    # Mean of U[0.8, 1.2] is 1 with standard deviation 0.4/√12 = 0.115; over 4000 draws the
    # standard error is 0.0018: ±0.01 is more than five of them.
    assert fc.mean() == pytest.approx(1.0, abs=0.01)
    assert all(p.friction.Fs >= p.friction.Fc for p in plants)


def test_a_lognormal_spread_has_median_one_and_the_stated_log_deviation():
    plants = PlantDistribution(viscous=Spread(0.3, "lognormal")).sample(4000, seed=1)
    log = np.log([p.friction.sigma2 / LuGre().sigma2 for p in plants])
    # ln(factor) ~ N(0, 0.3²): the sample median and standard deviation of 4000 draws are
    # within about 0.006 and 0.004 of 0 and 0.3 (one standard error); ±0.03 is five or more.
    assert np.median(log) == pytest.approx(0.0, abs=0.03)
    assert log.std() == pytest.approx(0.3, abs=0.03)
    assert (log != 0).all()


def test_effects_are_present_with_their_probability_and_faults_get_their_own_seeds():
    dist = PlantDistribution(transmission=Transmission(), encoder_faults=EncoderFaults(0.01),
                             mass=Spread(0.2), effect_probability=0.3)
    plants = dist.sample(2000, seed=2)
    belts = [p for p in plants if p.rig.transmission is not None]
    # Binomial(2000, 0.3): standard deviation 20 plants, so ±0.05 of the share is 5 of them.
    assert len(belts) / 2000 == pytest.approx(0.3, abs=0.05)
    # The motor mass scales with the drawn mass: the motor's share of the mass is kept.
    assert all(math.isclose(p.rig.transmission.motor_mass / p.cart.m, 0.25) for p in belts)
    seeds = {p.rig.encoder_faults.seed for p in plants if p.rig.encoder_faults is not None}
    assert len(seeds) > 500


def test_a_directional_nominal_draws_each_direction_on_its_own():
    nominal = DirectionalLuGre(LuGre(), LuGre(Fc=1.5, Fs=1.8))
    plants = PlantDistribution(nominal=nominal).sample(50, seed=4)
    ratio = [p.friction.positive.Fc / p.friction.negative.Fc * 1.5 / 2.0 for p in plants]
    assert np.std(ratio) > 0.05


@pytest.mark.parametrize("make, match", [
    (lambda: Spread(-0.1), "width must be >= 0"),
    (lambda: Spread(0.2, "normal"), "'uniform'"),
    (lambda: PlantDistribution(delay=(2e-3, 1e-3)), "0 ≤ low ≤ high"),
    (lambda: PlantDistribution(delay=-1e-3), r"\(low, high\)"),
    (lambda: PlantDistribution(effect_probability=1.5), "probability"),
    (lambda: PlantDistribution(friction=0.2), "a Spread"),
    # unequal ripple amplitudes with an unbounded (log-normal) friction spread: some draw
    # has F_S − F_C small enough that F_S(x) < F_C(x) somewhere
    (lambda: PlantDistribution(friction=Spread(0.2, "lognormal"),
                               ripple=Ripple(fc_amplitude=0.0, fs_amplitude=0.05)),
     "F_S.x. < F_C.x."),
    # and a bounded one that still reaches it: F_C up to 1.5·2 N over F_S − F_C down to
    # 0.5·0.15 N gives ρ = 40, |0.1·40 + 0.1| > 1
    (lambda: PlantDistribution(friction=Spread(0.5),
                               ripple=Ripple(fc_amplitude=0.0, fs_amplitude=0.1)),
     "F_S.x. < F_C.x."),
])
def test_a_distribution_that_can_draw_a_non_physical_plant_is_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_equal_ripple_amplitudes_are_safe_for_any_spread():
    dist = PlantDistribution(friction=Spread(0.5, "lognormal"), ripple=Ripple())
    for plant in dist.sample(200, seed=5):
        plant.rig.ripple.check(plant.friction)


@pytest.mark.skipif(not kernel.available(), reason="numba is not installed")
def test_a_batch_over_drawn_plants_is_each_plant_run_alone():
    dist = PlantDistribution(mass=Spread(0.1), delay=(0.0, 1e-3), ripple=Ripple(),
                             effect_probability=0.5)
    plants = dist.sample(6, seed=7)
    kw = dict(sensing=Sensing.quantised(velocity_every=10, filter_a=80.0), cart=Cart())
    batch = fl.simulate_batch([COAL() for _ in plants], Step(0.01), 0.4, 3000.0,
                              engine="compiled", **batch_kwargs(plants), **kw)
    for plant, run in zip(plants, batch):
        alone = fl.simulate(COAL(), Step(0.01), 0.4, 3000.0, plant_friction=plant.friction,
                            plant_cart=plant.cart, rig=plant.rig, engine="python", **kw)
        np.testing.assert_array_equal(alone.data.x, run.data.x)
        assert run.settings["plant_cart"] == plant.cart
    with pytest.raises(ValueError, match="no plants"):
        batch_kwargs([])
