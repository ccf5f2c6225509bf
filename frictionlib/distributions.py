"""Plants drawn from a distribution: how far a result holds over the rigs it might meet.

A :class:`PlantDistribution` is a seeded distribution over plants — the friction parameters,
the mass and each effect of :class:`~frictionlib.params.Rig` — around a nominal model.
``sample(n, seed)`` gives n :class:`PlantSample` (friction, cart, rig); ``batch_kwargs``
turns a list of them into the ``plant_friction``, ``plant_cart`` and ``rig`` arguments of
:func:`frictionlib.simulate_batch`, so that one batch runs a controller (with its nominal
model) over every drawn plant.

What "±20 %" means here: a :class:`Spread` of width 0.2 draws a factor uniform on
[0.8, 1.2] (``law="uniform"``), or, with ``law="lognormal"``, a log-normal factor of median 1
whose logarithm has standard deviation 0.2 (about ±20 % for one standard deviation, never
below zero). Every parameter's factor is drawn independently.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .params import (
    Amplifier,
    Cart,
    DirectionalLuGre,
    EncoderFaults,
    LuGre,
    Rig,
    Ripple,
    Transmission,
    validate_number,
)

__all__ = ["Spread", "PlantDistribution", "PlantSample", "batch_kwargs"]

_LAWS = ("uniform", "lognormal")


@dataclass(frozen=True)
class Spread:
    """How one multiplicative factor is drawn: uniform on [1 − w, 1 + w], or log-normal.

    Parameters
    ----------
    width : float
        w [-]: the half-width of the uniform law (< 1, so a factor stays > 0), or the
        standard deviation of ln(factor) for the log-normal law (median 1). 0: no spread.
    law : {"uniform", "lognormal"}

    Examples
    --------
    >>> Spread(0.2).support()
    (0.8, 1.2)
    >>> Spread(1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Spread.width = 1.0: a uniform factor on [1 − w, 1 + w] needs w < 1 (it ...
    """

    width: float = 0.0
    law: str = "uniform"

    def __post_init__(self):
        w = validate_number("Spread", "width", self.width, low=0,
                            allowed="the width must be >= 0")
        object.__setattr__(self, "width", w)
        if self.law not in _LAWS:
            raise ValueError(f"Spread.law = {self.law!r}: must be 'uniform' (on [1 − w, 1 + w]) "
                             "or 'lognormal' (median 1, σ of ln = w)")
        if self.law == "uniform" and w >= 1.0:
            raise ValueError(f"Spread.width = {self.width!r}: a uniform factor on [1 − w, 1 + w] "
                             "needs w < 1 (it must stay > 0)")

    def support(self) -> tuple[float, float]:
        """The smallest and largest factor it can draw (0 and ∞ for a log-normal law)."""
        if self.width == 0.0:
            return 1.0, 1.0
        if self.law == "uniform":
            return 1.0 - self.width, 1.0 + self.width
        return 0.0, math.inf

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n factors from ``rng`` (a numpy Generator); one draw per factor even at width 0."""
        u = rng.random(n)
        if self.width == 0.0:
            return np.ones(n)
        if self.law == "uniform":
            return 1.0 + self.width * (2.0 * u - 1.0)
        return np.exp(self.width * _normal_quantile(u))


def _normal_quantile(u):
    """The standard normal quantile of u in (0, 1) (scipy's, imported when needed)."""
    from scipy.special import ndtri
    return ndtri(np.clip(u, 1e-300, 1.0 - 1e-16))


@dataclass(frozen=True)
class PlantSample:
    """One drawn plant: its friction, its cart and its rig (the arguments of a run)."""

    friction: object
    cart: Cart
    rig: Rig


def _scaled_model(model, factors):
    kc, ke, k0, k1, k2, kv = factors
    return LuGre(sigma0=model.sigma0 * k0, sigma1=model.sigma1 * k1,
                 sigma2=model.sigma2 * k2, Fc=model.Fc * kc,
                 Fs=model.Fc * kc + (model.Fs - model.Fc) * ke, vs=model.vs * kv,
                 delta=model.delta)


@dataclass(frozen=True)
class PlantDistribution:
    """A seeded distribution over plants around a nominal model.

    Each plant draws, independently: a factor on F_C and one on the static excess
    F_S − F_C (``friction``; F_S ≥ F_C always holds), one on σ2 (``viscous``), one each on
    σ0 and σ1 (``bristles``), one on v_s (``stribeck``), one on the mass (``mass``; a
    transmission's motor mass scales with it), a delay uniform on ``delay`` = (low, high)
    [s], and each effect given (``transmission``, ``ripple``, ``amplifier``,
    ``encoder_faults``) present with probability ``effect_probability`` (encoder faults get
    a seed of their own per plant). A directional model draws its two directions
    independently.

    Parameters
    ----------
    nominal : LuGre or DirectionalLuGre
    cart : Cart
    friction, viscous, bristles, stribeck, mass : Spread
    delay : tuple of float
        (low, high) [s], 0 ≤ low ≤ high.
    transmission, ripple, amplifier, encoder_faults : optional
        The effect as it is when present.
    effect_probability : float
        Probability in [0, 1] that each effect given is present in a draw.

    Raises
    ------
    ValueError
        Before any draw, if the distribution can draw a non-physical plant (a ripple that
        would make F_S < F_C for some drawn F_C and F_S, ...).

    Examples
    --------
    >>> dist = PlantDistribution(friction=Spread(0.2), delay=(0.0, 1e-3))
    >>> plants = dist.sample(3, seed=1)
    >>> [round(p.friction.Fc, 3) for p in plants], [round(p.rig.delay * 1e3, 2) for p in plants]
    ([2.009, 2.36, 1.715], [0.06, 0.64, 0.85])
    """

    nominal: object = LuGre()
    cart: Cart = Cart()
    friction: Spread = Spread(0.2)
    viscous: Spread = Spread(0.2)
    bristles: Spread = Spread(0.0)
    stribeck: Spread = Spread(0.0)
    mass: Spread = Spread(0.0)
    delay: tuple = (0.0, 0.0)
    transmission: Transmission | None = None
    ripple: Ripple | None = None
    amplifier: Amplifier | None = None
    encoder_faults: EncoderFaults | None = None
    effect_probability: float = 1.0

    def __post_init__(self):
        if not isinstance(self.nominal, (LuGre, DirectionalLuGre)):
            raise ValueError(f"PlantDistribution.nominal = {self.nominal!r}: a LuGre or "
                             "DirectionalLuGre model")
        if not isinstance(self.cart, Cart):
            raise ValueError(f"PlantDistribution.cart = {self.cart!r} is not a Cart")
        for f in ("friction", "viscous", "bristles", "stribeck", "mass"):
            if not isinstance(getattr(self, f), Spread):
                raise ValueError(f"PlantDistribution.{f} = {getattr(self, f)!r}: a Spread")
        low, high = self._delay()
        object.__setattr__(self, "delay", (low, high))
        validate_number("PlantDistribution", "effect_probability", self.effect_probability,
                        low=0, high=1, allowed="a probability in [0, 1]")
        Rig(delay=high, transmission=self.transmission, ripple=self.ripple,
            amplifier=self.amplifier, encoder_faults=self.encoder_faults)
        self._check_ripple()

    def _delay(self):
        try:
            low, high = (float(d) for d in self.delay)
        except (TypeError, ValueError):
            raise ValueError(f"PlantDistribution.delay = {self.delay!r}: (low, high) in s") \
                from None
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high):
            raise ValueError(f"PlantDistribution.delay = {self.delay!r}: (low, high) with "
                             "0 ≤ low ≤ high [s]")
        return low, high

    def _check_ripple(self):
        """A ripple keeps F_S(x) ≥ F_C(x) for every F_C, F_S the distribution can draw.

        With ρ = F_C/(F_S − F_C) the condition |a_S F_S − a_C F_C| ≤ F_S − F_C reads
        |(a_S − a_C) ρ + a_S| ≤ 1, monotone in ρ ≥ 0: only the largest ρ that can be drawn
        matters (unbounded for a log-normal spread, which then needs a_S = a_C).
        """
        r = self.ripple
        if r is None or r.profile is not None:
            return
        slope = r.fs_amplitude - r.fc_amplitude
        if slope == 0.0:
            return
        lo, hi = self.friction.support()
        for sign in (1, -1):
            m = self.nominal.for_direction(sign)
            excess = m.Fs - m.Fc
            rho = math.inf if excess == 0.0 or lo == 0.0 else m.Fc * hi / (excess * lo)
            if math.isinf(rho) or abs(slope * rho + r.fs_amplitude) > 1.0 + 1e-12:
                raise ValueError(
                    "PlantDistribution: its ripple can make F_S(x) < F_C(x) for some drawn F_C "
                    f"and F_S (a_C = {r.fc_amplitude}, a_S = {r.fs_amplitude}, F_C/(F_S − F_C) "
                    f"up to {rho:.3g}): narrow the friction spread, or give the ripple equal "
                    "amplitudes a_C = a_S")

    def _directional_factors(self, rng, n):
        return np.stack([self.friction.draw(rng, n), self.friction.draw(rng, n),
                         self.bristles.draw(rng, n), self.bristles.draw(rng, n),
                         self.viscous.draw(rng, n), self.stribeck.draw(rng, n)], axis=1)

    def sample(self, n: int, seed: int | None) -> list[PlantSample]:
        """n plants, drawn from ``numpy.random.default_rng(seed)`` (the same seed, the same list).

        Returns
        -------
        list of PlantSample
        """
        n = int(validate_number("PlantDistribution.sample", "n", n, low=1,
                                allowed="the number of plants, >= 1"))
        rng = np.random.default_rng(seed)
        pos = self._directional_factors(rng, n)
        neg = self._directional_factors(rng, n)
        masses = self.mass.draw(rng, n)
        delays = self.delay[0] + (self.delay[1] - self.delay[0]) * rng.random(n)
        present = rng.random((n, 4)) < self.effect_probability
        fault_seeds = rng.integers(0, 2**31, n)
        out = []
        for i in range(n):
            out.append(self._plant(pos[i], neg[i], masses[i], delays[i], present[i],
                                   int(fault_seeds[i])))
        return out

    def _plant(self, pos, neg, mass, delay, present, fault_seed):
        m = self.nominal
        if isinstance(m, DirectionalLuGre):
            friction = DirectionalLuGre(_scaled_model(m.positive, pos),
                                        _scaled_model(m.negative, neg))
        else:
            friction = _scaled_model(m, pos)
        cart = Cart(m=self.cart.m * mass, K=self.cart.K, u_max=self.cart.u_max)
        belt = self.transmission if present[0] else None
        if belt is not None:
            values = {f.name: getattr(belt, f.name) for f in fields(belt)}
            values["motor_mass"] = belt.motor_mass * mass
            belt = Transmission(**values)
        faults = self.encoder_faults if present[3] else None
        if faults is not None:
            faults = EncoderFaults(rate=faults.rate, mode=faults.mode, seed=fault_seed)
        rig = Rig(delay=float(delay), transmission=belt,
                  ripple=self.ripple if present[1] else None,
                  amplifier=self.amplifier if present[2] else None, encoder_faults=faults)
        return PlantSample(friction, cart, rig)


def batch_kwargs(samples: Iterable[PlantSample]) -> dict[str, list[Any]]:
    """The ``plant_friction``, ``plant_cart`` and ``rig`` arguments of
    :func:`frictionlib.simulate_batch` for a list of :class:`PlantSample`.

    Examples
    --------
    >>> kw = batch_kwargs(PlantDistribution().sample(2, seed=0))
    >>> sorted(kw), len(kw["rig"])
    (['plant_cart', 'plant_friction', 'rig'], 2)
    """
    samples = list(samples)
    if not samples:
        raise ValueError("batch_kwargs: no plants (an empty sample)")
    return {"plant_friction": [s.friction for s in samples],
            "plant_cart": [s.cart for s in samples], "rig": [s.rig for s in samples]}
