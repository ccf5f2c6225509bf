"""Physical parameters as small frozen dataclasses with the thesis's defaults (§5.4).

Every field is in SI units. Construction validates each value and raises
``ValueError`` naming the field, the value and what is allowed, so a
non-physical model never reaches the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["LuGre", "DirectionalLuGre", "ElastoPlastic", "GMS", "FRICTION_MODELS", "Cart",
           "Sensing", "validate_number", "Transmission", "Ripple", "Amplifier", "EncoderFaults",
           "Rig", "VELOCITY_ESTIMATORS", "KALMAN_Q"]


def validate_number(owner: str, name: str, value: Any, *, low: float | None = None,
                    high: float | None = None, low_open: bool = False, high_open: bool = False,
                    allowed: str = "") -> float:
    """Check that ``value`` is a finite real number inside the given bounds.

    Parameters
    ----------
    owner : str
        Name of the class or function the value belongs to (for the message).
    name : str
        Field name (for the message).
    value : float
        The value to check.
    low, high : float, optional
        Bounds; ``None`` means unbounded.
    low_open, high_open : bool
        Whether the bound itself is excluded.
    allowed : str
        Human description of the allowed range, used in the message.

    Returns
    -------
    float
        ``value`` converted to ``float``.

    Raises
    ------
    ValueError
        If the value is not a finite real number or lies outside the bounds.
    """
    # float() would accept "1e5" and True: a string or a flag is never a physical value.
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ValueError(f"{owner}.{name} = {value!r}: expected a number, {allowed}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} = {value!r}: expected a number, {allowed}") from None
    if not math.isfinite(number):
        raise ValueError(f"{owner}.{name} = {value!r}: must be finite, {allowed}")
    too_low = low is not None and (number <= low if low_open else number < low)
    too_high = high is not None and (number >= high if high_open else number > high)
    if too_low or too_high:
        raise ValueError(f"{owner}.{name} = {value!r} is not allowed: {allowed}")
    return number


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


def _stribeck_fields(obj, owner):
    """Validate σ2, Fc, Fs, vs and δ: the steady-state curve LuGre shares with the later models."""
    _set(obj, "sigma2", validate_number(owner, "sigma2", obj.sigma2, low=0,
                                        allowed="viscous coefficient must be >= 0 N·s/m"))
    _set(obj, "Fc", validate_number(owner, "Fc", obj.Fc, low=0, low_open=True,
                                    allowed="Coulomb friction must be > 0 N"))
    _set(obj, "Fs", validate_number(owner, "Fs", obj.Fs, low=obj.Fc,
                                    allowed=f"static friction must be >= Fc = {obj.Fc} N"))
    _set(obj, "vs", validate_number(owner, "vs", obj.vs, low=0, low_open=True,
                                    allowed="Stribeck velocity must be > 0 m/s"))
    _set(obj, "delta", validate_number(owner, "delta", obj.delta, low=0, low_open=True,
                                       allowed="Stribeck exponent must be > 0"))


@dataclass(frozen=True)
class LuGre:
    """LuGre (bristle) friction model, eqs. (4.1)–(4.3), thesis values of §5.4.

    ``dz/dt = v − |v| z / g(v)``, ``F = σ0 z + σ1 dz/dt + σ2 v`` and
    ``σ0 g(v) = Fc + (Fs − Fc) exp(−|v/vs|^δ)`` (δ = 2 in the thesis).

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness σ0 [N/m], > 0.
    sigma1 : float
        Bristle damping σ1 [N·s/m], ≥ 0.
    sigma2 : float
        Viscous friction coefficient σ2 [N·s/m], ≥ 0.
    Fc : float
        Coulomb friction level [N], > 0.
    Fs : float
        Static (break-away) friction level [N], ≥ Fc.
    vs : float
        Stribeck velocity [m/s], > 0.
    delta : float
        Stribeck exponent δ [-], > 0 (2 in eq. 4.3).

    Examples
    --------
    >>> round(LuGre().z_max * 1e6, 2)          # Property 1: |z| ≤ F_S/σ0 [µm]
    21.5
    >>> LuGre(Fs=1.0)
    Traceback (most recent call last):
    ...
    ValueError: LuGre.Fs = 1.0 is not allowed: static friction must be >= Fc = 2.0 N
    """

    sigma0: float = 1e5
    sigma1: float = 495.0
    sigma2: float = 4.6
    Fc: float = 2.0
    Fs: float = 2.15
    vs: float = 0.005
    delta: float = 2.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        _set(self, "sigma0", validate_number(owner, "sigma0", self.sigma0, low=0, low_open=True,
                                             allowed="bristle stiffness must be > 0 N/m"))
        _set(self, "sigma1", validate_number(owner, "sigma1", self.sigma1, low=0,
                                             allowed="bristle damping must be >= 0 N·s/m"))
        _stribeck_fields(self, owner)

    @property
    def z_max(self) -> float:
        """Bound on the bristle deflection, Fs/σ0 [m] (Property 1)."""
        return self.Fs / self.sigma0

    def scaled(self, factor: float) -> LuGre:
        """Return a copy with all friction forces scaled by ``factor`` (> 0).

        σ0, σ1, σ2, Fc and Fs are multiplied, vs and δ are kept: the steady-state
        curve is scaled by ``factor`` while the bristle deflection bound Fs/σ0 and
        the presliding natural frequency per unit mass stay comparable. Used for
        model-mismatch studies.

        Examples
        --------
        >>> half = LuGre().scaled(0.5)
        >>> half.Fc, half.Fs, half.sigma2, half.vs
        (1.0, 1.075, 2.3, 0.005)
        """
        factor = validate_number(type(self).__name__, "scaled(factor)", factor, low=0,
                                 low_open=True, allowed="the scale factor must be > 0")
        return LuGre(sigma0=self.sigma0 * factor, sigma1=self.sigma1 * factor,
                     sigma2=self.sigma2 * factor, Fc=self.Fc * factor, Fs=self.Fs * factor,
                     vs=self.vs, delta=self.delta)

    def for_direction(self, sign: float) -> LuGre:
        """The model that applies for motion of the given sign (itself)."""
        return self

    @classmethod
    def canudas1995(cls) -> LuGre:
        """The classic parameter set of Canudas de Wit, Olsson, Åström and Lischinsky (1995).

        σ0 = 10⁵ N/m, σ1 = √10⁵ ≈ 316.2 N·s/m, σ2 = 0.4 N·s/m, Fc = 1 N,
        Fs = 1.5 N, vs = 10⁻³ m/s, δ = 2: the values with which "A new model
        for control of systems with friction" (IEEE Trans. Automatic Control
        40(3), 1995, pp. 419–425) shows its benchmark figures — presliding,
        frictional memory, break-away force versus force rate, stick-slip and
        PID hunting — for a unit mass (:meth:`Cart.canudas1995`). Thesis ch. 4
        retells those figures ([7] there); §5.4 repeats them with its own
        identified values (the defaults of this class). With the 1 kg mass,
        σ1 = √(σ0 m) damps the presliding oscillation (ω_n = √(σ0/m) ≈ 316 rad/s)
        with ξ = σ1/(2√(σ0 m)) = 0.5.

        Examples
        --------
        >>> p = LuGre.canudas1995()
        >>> p.Fs, p.Fc, p.vs, round(p.sigma1, 2)
        (1.5, 1.0, 0.001, 316.23)
        """
        return cls(sigma0=1e5, sigma1=math.sqrt(1e5), sigma2=0.4, Fc=1.0, Fs=1.5, vs=1e-3,
                   delta=2.0)


@dataclass(frozen=True)
class DirectionalLuGre:
    """LuGre friction whose parameters depend on the direction of motion.

    The thesis's §5.4 and §8.2 note that the cart's friction is higher for
    positive motion. ``positive`` applies for v ≥ 0, ``negative`` for v < 0;
    σ0 and σ1 must be the same in both (they describe the bristles at rest,
    where the direction is undefined).

    Parameters
    ----------
    positive, negative : LuGre
        The models for v ≥ 0 and v < 0.
    """

    positive: LuGre = LuGre()
    negative: LuGre = LuGre()

    def __post_init__(self) -> None:
        for name in ("positive", "negative"):
            if not isinstance(getattr(self, name), LuGre):
                raise ValueError(f"DirectionalLuGre.{name} = {getattr(self, name)!r}: "
                                 "must be a LuGre instance")
        for name in ("sigma0", "sigma1", "delta"):
            a, b = getattr(self.positive, name), getattr(self.negative, name)
            if a != b:
                raise ValueError(f"DirectionalLuGre: {name} differs between directions "
                                 f"({a} vs {b}); only Fc, Fs, sigma2 and vs may differ")

    @property
    def sigma0(self) -> float:
        """Bristle stiffness σ0 [N/m] (common to both directions)."""
        return self.positive.sigma0

    @property
    def sigma1(self) -> float:
        """Bristle damping σ1 [N·s/m] (common to both directions)."""
        return self.positive.sigma1

    @property
    def z_max(self) -> float:
        """Bound on the bristle deflection, max Fs/σ0 over both directions [m]."""
        return max(self.positive.z_max, self.negative.z_max)

    def for_direction(self, sign: float) -> LuGre:
        """The LuGre model that applies for motion of sign ``sign`` (v ≥ 0 → positive)."""
        return self.positive if sign >= 0 else self.negative

    def scaled(self, factor: float) -> DirectionalLuGre:
        """Both directions scaled by ``factor`` (see :meth:`LuGre.scaled`)."""
        return DirectionalLuGre(self.positive.scaled(factor), self.negative.scaled(factor))


@dataclass(frozen=True)
class ElastoPlastic:
    """Elasto-plastic friction: LuGre with a purely elastic stiction region |z| ≤ z_ba.

    Dupont, Hayward, Armstrong and Altpeter, "Single state elastoplastic friction
    models", IEEE Trans. Automatic Control 47(5), 2002, pp. 787–792::

        dz/dt = v (1 − α(z, v) z / z_ss(v)),   z_ss(v) = g(v) sgn(v)
        F = σ0 z + σ1 dz/dt + σ2 v,            σ0 g(v) = Fc + (Fs − Fc) e^{−|v/vs|^δ}

    α(z, v) = 0 when |z| ≤ z_ba or z and v have opposite signs (the bristles
    deform elastically: no slip, so a force below break-away cannot make the
    position drift); α rises smoothly as ½ + ½ sin(π (|z| − (z_max + z_ba)/2) /
    (z_max − z_ba)) for z_ba < |z| < z_max = |z_ss(v)| and is 1 beyond (LuGre's
    sliding). With α ≡ 1 this is LuGre, eqs. (4.1)–(4.3) of the thesis; the
    steady state at constant velocity is the same Stribeck curve (5.2).

    Parameters
    ----------
    sigma0, sigma1, sigma2, Fc, Fs, vs, delta : float
        As for :class:`LuGre` [N/m, N·s/m, N·s/m, N, N, m/s, -] (thesis §5.4 defaults).
    z_ba : float, optional
        Break-away deflection [m], 0 < z_ba < Fc/σ0 (Dupont et al. require
        z_ba < |z_ss(v)| for every v, and min |z_ss| = Fc/σ0). Default
        ``0.5 Fc/σ0`` (10 µm with the thesis's values): a modelling choice, the
        thesis identifies no such parameter.

    Examples
    --------
    >>> ep = ElastoPlastic()
    >>> ep.z_ba, round(ep.z_max, 12)   # 0.5 Fc/σ0 and Fs/σ0 [m]
    (1e-05, 2.15e-05)
    >>> ElastoPlastic(z_ba=3e-5)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: ElastoPlastic.z_ba = 3e-05 is not allowed: ... (0, Fc/sigma0) = (0, 2e-05) m
    """

    sigma0: float = 1e5
    sigma1: float = 495.0
    sigma2: float = 4.6
    Fc: float = 2.0
    Fs: float = 2.15
    vs: float = 0.005
    delta: float = 2.0
    z_ba: float | None = None

    def __post_init__(self) -> None:
        owner = type(self).__name__
        _set(self, "sigma0", validate_number(owner, "sigma0", self.sigma0, low=0, low_open=True,
                                             allowed="bristle stiffness must be > 0 N/m"))
        _set(self, "sigma1", validate_number(owner, "sigma1", self.sigma1, low=0,
                                             allowed="bristle damping must be >= 0 N·s/m"))
        _stribeck_fields(self, owner)
        limit = self.Fc / self.sigma0
        z_ba = 0.5 * limit if self.z_ba is None else self.z_ba
        _set(self, "z_ba", validate_number(owner, "z_ba", z_ba, low=0, high=limit, low_open=True,
                                           high_open=True,
                                           allowed="break-away deflection must lie in "
                                                   f"(0, Fc/sigma0) = (0, {limit:.6g}) m"))

    @classmethod
    def from_lugre(cls, model: LuGre, z_ba: float | None = None) -> ElastoPlastic:
        """The elasto-plastic model with the numbers of a :class:`LuGre` ``model``.

        Examples
        --------
        >>> ElastoPlastic.from_lugre(LuGre.canudas1995()).z_ba
        5e-06
        """
        if not isinstance(model, LuGre):
            raise ValueError(f"ElastoPlastic.from_lugre: {model!r} is not a LuGre model")
        return cls(model.sigma0, model.sigma1, model.sigma2, model.Fc, model.Fs, model.vs,
                   model.delta, z_ba)

    @property
    def lugre(self) -> LuGre:
        """The LuGre model with the same σ0, σ1, σ2, Fc, Fs, vs, δ (α ≡ 1)."""
        return LuGre(self.sigma0, self.sigma1, self.sigma2, self.Fc, self.Fs, self.vs,
                     self.delta)

    @property
    def z_max(self) -> float:
        """Bound on the deflection, Fs/σ0 [m] (as LuGre's Property 1)."""
        return self.Fs / self.sigma0


def _exponential_fractions(n: int) -> tuple[float, ...]:
    """Threshold fractions α_i of n equal-stiffness blocks that mimic LuGre's virgin curve.

    LuGre's slow virgin curve is F(x) = Fs (1 − e^{−x/g}) with g = Fs/σ0. A
    continuum of elasto-plastic blocks reproduces it when the stiffness with
    break deflection above x is σ0 e^{−x/g}, i.e. break deflections δ
    exponentially distributed with mean g. Split that distribution into n
    bins of equal probability (equal stiffness σ0/n each) and give each
    block the bin's mean deflection: α_i = E[δ/g | bin i]/n, and Σ α_i = 1
    exactly (the bins' means average to the mean).
    """
    edges = [-math.log1p(-i / n) for i in range(n)] + [math.inf]
    mass = [(a + 1.0) * math.exp(-a) - ((b + 1.0) * math.exp(-b) if b < math.inf else 0.0)
            for a, b in zip(edges[:-1], edges[1:])]
    return tuple(mass)


#: Number of blocks of the default GMS model.
GMS_DEFAULT_BLOCKS = 6


@dataclass(frozen=True)
class GMS:
    """Generalized Maxwell-Slip friction: N elementary blocks with their stiffness and threshold.

    Al-Bender, Lampaert and Swevers, "The generalized Maxwell-slip model: a novel
    model for friction simulation and compensation", IEEE Trans. Automatic
    Control 50(11), 2005, pp. 1883–1887. Block i is a spring k_i [N/m] with
    deflection z_i [m] (force F_i = k_i z_i) and the threshold α_i s(v) [N],
    where s(v) = Fc + (Fs − Fc) e^{−|v/vs|^δ} is the Stribeck curve and Σ α_i = 1:

    - it *sticks* (dz_i/dt = v) while |F_i| < α_i s(v), or while v moves it back
      towards zero (z_i v ≤ 0);
    - it *slips* once its force reaches the threshold in the direction of
      motion, with the Stribeck-shaped slip law of the paper,
      dF_i/dt = C (α_i sgn(v) − F_i/s(v)): the force is drawn to α_i s(v) at
      the attraction rate C [N/s] (it stays on the threshold at constant v).

    Total friction ``F = Σ (k_i z_i + c_i dz_i/dt) + σ2 v`` with the micro-damping
    c_i = σ1 k_i/Σk (σ1 shared in proportion to stiffness, so that while all
    blocks stick the cart sees LuGre's linear presliding dynamics). At constant
    velocity every block slips on its threshold: F = s(v) sgn(v) + σ2 v, the
    Stribeck curve (5.2). Below every threshold the model is a set of elastic
    springs with *non-local memory*: a reversal leaves the blocks' state at the
    turning point intact, and returning there closes the inner loop.

    The stick/slip mode is read off the state (z_i, v) — no hidden flag — so
    that F and the record are functions of (z, v). In the paper a slipping
    block stays slipping until the velocity reverses; the two rules agree
    except while the threshold *rises* during a slip (deceleration towards
    v = 0), where this version follows the rising threshold elastically (at
    k_i v) instead of at the rate C.

    Parameters
    ----------
    stiffness : sequence of float
        k_i [N/m], each > 0 (default: σ0/6 for each of six blocks, σ0 = 10⁵ N/m).
    alpha : sequence of float
        Threshold fractions α_i, each > 0, summing to 1 (default: the six
        fractions that make the virgin curve a six-segment piecewise-linear
        copy of the thesis-LuGre's ``Fs (1 − e^{−σ0 x/Fs})``, see
        :meth:`from_lugre`).
    Fc, Fs, vs, delta : float
        Stribeck curve s(v) [N, N, m/s, -] (thesis §5.4 values).
    sigma1 : float
        Total micro-damping [N·s/m], ≥ 0 (thesis σ1 = 495).
    sigma2 : float
        Viscous coefficient [N·s/m], ≥ 0.
    C : float
        Attraction rate of the slip law [N/s], > 0 (default σ0 vs = 500 N/s: the
        force of a block relaxes towards its threshold in s(v)/C ≈ 4 ms, LuGre's
        1/p(v_s) at the Stribeck velocity).

    Examples
    --------
    >>> gms = GMS()
    >>> gms.n_blocks, round(gms.sigma0), round(sum(gms.alpha), 12)
    (6, 100000, 1.0)
    >>> GMS(stiffness=(1e4, 2e4), alpha=(0.5, 0.6))
    Traceback (most recent call last):
    ...
    ValueError: GMS.alpha = (0.5, 0.6): the threshold fractions must sum to 1 (they sum to 1.1)
    """

    stiffness: tuple[float, ...] = (1e5 / GMS_DEFAULT_BLOCKS,) * GMS_DEFAULT_BLOCKS
    alpha: tuple[float, ...] = _exponential_fractions(GMS_DEFAULT_BLOCKS)
    Fc: float = 2.0
    Fs: float = 2.15
    vs: float = 0.005
    delta: float = 2.0
    sigma1: float = 495.0
    sigma2: float = 4.6
    C: float = 500.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name, allowed in (("stiffness", "block stiffnesses k_i must be > 0 N/m"),
                              ("alpha", "threshold fractions α_i must be > 0")):
            values = getattr(self, name)
            if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") \
                    or len(values) == 0:
                raise ValueError(f"{owner}.{name} = {values!r}: expected a non-empty sequence "
                                 f"of numbers ({allowed})")
            _set(self, name, tuple(validate_number(owner, f"{name}[{i}]", x, low=0,
                                                   low_open=True, allowed=allowed)
                                   for i, x in enumerate(values)))
        if len(self.stiffness) != len(self.alpha):
            raise ValueError(f"{owner}: {len(self.stiffness)} stiffnesses but {len(self.alpha)} "
                             "threshold fractions; give one of each per block")
        total = math.fsum(self.alpha)
        if abs(total - 1.0) > 1e-9:
            raise ValueError(f"{owner}.alpha = {self.alpha!r}: the threshold fractions must sum "
                             f"to 1 (they sum to {total:.6g})")
        _stribeck_fields(self, owner)
        _set(self, "sigma1", validate_number(owner, "sigma1", self.sigma1, low=0,
                                             allowed="micro-damping must be >= 0 N·s/m"))
        _set(self, "C", validate_number(owner, "C", self.C, low=0, low_open=True,
                                        allowed="attraction rate must be > 0 N/s"))

    @classmethod
    def from_lugre(cls, model: LuGre, n_blocks: int = GMS_DEFAULT_BLOCKS,
                   C: float | None = None) -> GMS:
        """A GMS model with LuGre's steady state and, at rest, its stiffness and virgin curve.

        ``n_blocks`` equal blocks k_i = σ0/n whose thresholds α_i Fs make the
        slow virgin curve Σ min(k_i x, α_i Fs) an n-segment piecewise-linear
        copy of LuGre's Fs (1 − e^{−σ0 x/Fs}): same initial stiffness σ0, same
        limit Fs (see ``_exponential_fractions``). Fc, Fs, vs, δ, σ1, σ2 are
        LuGre's; C defaults to σ0 vs [N/s].

        Examples
        --------
        >>> g = GMS.from_lugre(LuGre.canudas1995(), n_blocks=3)
        >>> [round(a, 3) for a in g.alpha], g.C
        ([0.063, 0.237, 0.7], 100.0)
        """
        if not isinstance(model, LuGre):
            raise ValueError(f"GMS.from_lugre: {model!r} is not a LuGre model")
        if isinstance(n_blocks, bool) or not isinstance(n_blocks, int) or n_blocks < 1:
            raise ValueError(f"GMS.from_lugre: n_blocks = {n_blocks!r} must be an integer >= 1")
        C = model.sigma0 * model.vs if C is None else C
        return cls(stiffness=(model.sigma0 / n_blocks,) * n_blocks,
                   alpha=_exponential_fractions(n_blocks), Fc=model.Fc, Fs=model.Fs,
                   vs=model.vs, delta=model.delta, sigma1=model.sigma1, sigma2=model.sigma2, C=C)

    @property
    def n_blocks(self) -> int:
        """Number of blocks N."""
        return len(self.stiffness)

    @property
    def sigma0(self) -> float:
        """Σ k_i [N/m]: the stiffness while every block sticks (LuGre's σ0)."""
        return math.fsum(self.stiffness)

    @property
    def damping(self) -> tuple[float, ...]:
        """Micro-damping of each block, c_i = σ1 k_i/Σk [N·s/m]."""
        total = self.sigma0
        return tuple(self.sigma1 * k / total for k in self.stiffness)

    @property
    def break_deflections(self) -> tuple[float, ...]:
        """Deflection at which each block slips from rest, α_i Fs/k_i [m]."""
        return tuple(a * self.Fs / k for a, k in zip(self.alpha, self.stiffness))

    @property
    def z_max(self) -> float:
        """Largest deflection any block can hold, max α_i Fs/k_i [m] (s(v) ≤ Fs)."""
        return max(self.break_deflections)


#: The friction models a plant can have (:func:`frictionlib.plant_models.make_plant`).
FRICTION_MODELS = (LuGre, DirectionalLuGre, ElastoPlastic, GMS)


@dataclass(frozen=True)
class Cart:
    """The servo cart and its drive, eq. (5.1): ``m ẍ = K u − F``.

    Parameters
    ----------
    m : float
        Total equivalent mass [kg], > 0 (2.0 kg, §5.3).
    K : float
        Force constant of motor and pulley [N/V], nonzero (0.667 N/V, ch. 5).
    u_max : float
        Symmetric voltage limit of the amplifier [V], > 0 (±24 V, ch. 3).

    Examples
    --------
    >>> cart = Cart()
    >>> round(cart.K * cart.u_max, 3)           # the largest motor force K u_max [N]
    16.008
    >>> Cart(m=0)
    Traceback (most recent call last):
    ...
    ValueError: Cart.m = 0 is not allowed: mass must be > 0 kg
    """

    m: float = 2.0
    K: float = 0.667
    u_max: float = 24.0

    def __post_init__(self) -> None:
        _set(self, "m", validate_number("Cart", "m", self.m, low=0, low_open=True,
                                        allowed="mass must be > 0 kg"))
        K = validate_number("Cart", "K", self.K, allowed="force constant must be a nonzero N/V")
        if K == 0:
            raise ValueError(f"Cart.K = {self.K!r} is not allowed: force constant must be a "
                             "nonzero N/V")
        _set(self, "K", K)
        _set(self, "u_max", validate_number("Cart", "u_max", self.u_max, low=0, low_open=True,
                                            allowed="voltage limit must be > 0 V"))

    @classmethod
    def canudas1995(cls) -> Cart:
        """The unit mass of Canudas de Wit et al. (IEEE TAC 40(3), 1995), to go with
        :meth:`LuGre.canudas1995`.

        m = 1 kg. The paper applies forces, not voltages: K = 1 N/V makes the
        "voltage" the force in newtons, and u_max = 100 V (= 100 N) is far
        above any force of its five experiments (the largest is the PID's
        Kp·e = 3 N at the start of a 1 m step), so nothing saturates.

        Examples
        --------
        >>> Cart.canudas1995()
        Cart(m=1.0, K=1.0, u_max=100.0)
        """
        return cls(m=1.0, K=1.0, u_max=100.0)


#: The velocity estimators a :class:`Sensing` may choose (``velocity_estimator``).
VELOCITY_ESTIMATORS = ("finite_difference", "kalman")
#: Default process noise of the Kalman velocity observer, q [m²/s⁵] (``Sensing.kalman_q``):
#: with one count's quantisation noise (45.4 µm, r = res²/12) it puts the observer's slowest
#: error mode at 80–130 rad/s for control rates of 250 Hz–5 kHz (the thesis's filters:
#: a = 60–80 1/s); notebook 10 compares the two on noise and lag
#: (:func:`frictionlib.studies.future_lab.estimator_comparison`).
KALMAN_Q = 10.0


@dataclass(frozen=True)
class Sensing:
    """What the controller sees: encoder, velocity estimate and DAC.

    The default instance is the thesis's quantised apparatus (ch. 3, §6.4.3):
    a 3 600 counts/rev encoder on the drive pulley, velocity by finite
    difference, an 8-bit DAC over ±u_max. ``Sensing.ideal()`` gives exact
    position and velocity and an unquantised (but still saturated) voltage.

    Pulley radius (ERRATA, "Not given"): the thesis gives 3 600 counts/rev but
    not the radius r of the pulley. With a DC motor of resistance R = 10 Ω,
    torque and back-EMF constant k (SI, k_t = k_e = k), the cart sees
    ``K u − (k²/(R r²)) v`` with ``K = k/(R r)``. Three estimates agree:

    (i) no-load speed 1 275 rpm = 133.5 rad/s at 24 V gives k = 24/133.5 =
        0.180 V·s/rad, so r = k/(R K) = 0.180/(10 · 0.667) ≈ 0.027 m;
    (ii) steady glides: the back-EMF damping k²/(R r²) = K² R = 4.45 N·s/m is
        almost all of σ2 = 4.6 N·s/m, so (i)'s k and r are consistent;
    (iii) the 24 V glide speed (24 K − Fc)/σ2 ≈ 3.0 m/s cannot exceed the
        no-load cart speed 133.5 r, so r ≥ 0.023 m.

    Hence r = 0.026 m and one count is 2π · 0.026/3600 ≈ 45.4 µm.

    Parameters
    ----------
    counts_per_rev : int or None
        Encoder counts per revolution; ``None`` means exact position.
    pulley_radius : float
        Drive pulley radius r [m], > 0.
    encoder_phase : float
        Fraction of a count in [0, 1) added before truncation,
        ``count = floor(x/res + phase)``: the unknown phase at start.
    dac_bits : int or None
        DAC resolution in bits; ``None`` means an unquantised voltage.
    velocity_every : int
        N ≥ 1: the velocity estimate is recomputed every N control cycles as
        the difference of the measured position over those N cycles.
    filter_a : float or None
        Corner a [1/s] of the first-order velocity filter (ERRATA E4), or
        ``None`` for no filter.
    filter_form : {"corrected", "printed"}
        ``"corrected"``: ``v_s[k] = v_s[k−1] + a δt (v_n[k] − v_s[k−1])``
        (ERRATA E4); ``"printed"``: eq. (6.14) as printed,
        ``v_s[k] = δt (a v_n[k] − a v_s[k−1]) + v_n[k]``, kept so that a
        notebook can show why it is wrong.
    filter_placement : {"estimate", "every_cycle"}
        Where the filter runs. ``"estimate"``: once per new raw estimate, with
        step δt_f = N δt (§6.4.3 for the C-O-A-L: "velocity was estimated and
        smoothed every 10 cycles"). ``"every_cycle"``: at every control cycle,
        with step δt, on the raw estimate held between updates (one reading of
        §7.4.3 for the new controller: "the velocity signal was smoothed at
        each step"). The same time constant 1/a either way; with N = 1 the
        two are identical. Which one the thesis's runs use:
        :data:`frictionlib.thesis.APPARATUS`.
    exact_velocity : bool
        If true, the controller sees the exact velocity (ideal sensing).
    velocity_estimator : {"finite_difference", "kalman"}
        ``"finite_difference"`` (the thesis's, above). ``"kalman"``: a steady-state Kalman
        filter on the encoder position at every control cycle, with the cart model
        ``ẍ = (K/m) u + d`` and the disturbance acceleration d (friction, model error) a
        random walk (thesis §8.2, "an observer for velocity";
        :class:`frictionlib.sensing.KalmanVelocityObserver`). It replaces the difference
        and its filter: it needs ``velocity_every = 1`` and ``filter_a = None``.
    kalman_q : float
        Spectral density q of the disturbance's rate of change ḋ [m²/s⁵], > 0 (the
        process noise; :data:`KALMAN_Q` by default). Larger q: a faster, noisier observer.
    kalman_r : float or None
        Variance r of the position measurement [m²], > 0; None: one count's quantisation
        noise, res²/12 (or (1 nm)²/12 with an exact encoder).
    observer_cart : Cart or None
        The observer's model of the cart (m, K); None: the thesis's ``Cart()``.

    Examples
    --------
    >>> s = Sensing.quantised(velocity_every=10, filter_a=80.0)
    >>> round(s.resolution * 1e6, 1), s.filter_placement   # one count [µm]
    (45.4, 'estimate')
    >>> Sensing(filter_placement="each")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Sensing.filter_placement = 'each': must be 'estimate' (filter at each ...
    """

    counts_per_rev: int | None = 3600
    pulley_radius: float = 0.026
    encoder_phase: float = 0.0
    dac_bits: int | None = 8
    velocity_every: int = 1
    filter_a: float | None = None
    filter_form: str = "corrected"
    exact_velocity: bool = False
    filter_placement: str = "estimate"
    velocity_estimator: str = "finite_difference"
    kalman_q: float = KALMAN_Q
    kalman_r: float | None = None
    observer_cart: Cart | None = None

    def __post_init__(self) -> None:
        if self.counts_per_rev is not None:
            if isinstance(self.counts_per_rev, bool) or not isinstance(self.counts_per_rev, int) \
                    or self.counts_per_rev < 1:
                raise ValueError(f"Sensing.counts_per_rev = {self.counts_per_rev!r}: "
                                 "must be a positive integer or None (exact position)")
        _set(self, "pulley_radius", validate_number("Sensing", "pulley_radius",
                                                    self.pulley_radius, low=0, low_open=True,
                                                    allowed="pulley radius must be > 0 m"))
        _set(self, "encoder_phase", validate_number("Sensing", "encoder_phase",
                                                    self.encoder_phase, low=0, high=1,
                                                    high_open=True,
                                                    allowed="phase must lie in [0, 1)"))
        if self.dac_bits is not None:
            if isinstance(self.dac_bits, bool) or not isinstance(self.dac_bits, int) \
                    or not 1 <= self.dac_bits <= 32:
                raise ValueError(f"Sensing.dac_bits = {self.dac_bits!r}: must be an integer "
                                 "from 1 to 32, or None (no DAC quantisation)")
        if isinstance(self.velocity_every, bool) or not isinstance(self.velocity_every, int) \
                or self.velocity_every < 1:
            raise ValueError(f"Sensing.velocity_every = {self.velocity_every!r}: must be an "
                             "integer >= 1 (control cycles per velocity update)")
        if self.filter_a is not None:
            _set(self, "filter_a", validate_number("Sensing", "filter_a", self.filter_a, low=0,
                                                   low_open=True,
                                                   allowed="filter constant must be > 0 1/s "
                                                           "or None"))
        if not isinstance(self.exact_velocity, (bool, np.bool_)):
            raise ValueError(f"Sensing.exact_velocity = {self.exact_velocity!r}: must be True "
                             "or False")
        _set(self, "exact_velocity", bool(self.exact_velocity))
        if self.filter_form not in ("corrected", "printed"):
            raise ValueError(f"Sensing.filter_form = {self.filter_form!r}: must be "
                             "'corrected' (ERRATA E4) or 'printed' (eq. 6.14)")
        if self.filter_placement not in ("estimate", "every_cycle"):
            raise ValueError(f"Sensing.filter_placement = {self.filter_placement!r}: must be "
                             "'estimate' (filter at each new velocity estimate, step N δt, "
                             "§6.4.3) or 'every_cycle' (at every control cycle, step δt, on "
                             "the held estimate, §7.4.3)")
        self._check_estimator()

    def _check_estimator(self):
        """The velocity estimator's choice and the Kalman observer's settings."""
        _choice("Sensing", "velocity_estimator", self.velocity_estimator, VELOCITY_ESTIMATORS,
                "the thesis's finite difference, or a Kalman observer on the counts")
        _set(self, "kalman_q", validate_number(
            "Sensing", "kalman_q", self.kalman_q, low=0, low_open=True,
            allowed="the process noise must be > 0 m²/s⁵: with q = 0 the observer never "
                    "corrects its disturbance estimate and its error does not decay"))
        if self.kalman_r is not None:
            _set(self, "kalman_r", validate_number(
                "Sensing", "kalman_r", self.kalman_r, low=0, low_open=True,
                allowed="the measurement variance must be > 0 m² (or None: res²/12)"))
        if self.observer_cart is not None and not isinstance(self.observer_cart, Cart):
            raise ValueError(f"Sensing.observer_cart = {self.observer_cart!r}: must be a Cart "
                             "or None (the thesis's cart)")
        if self.velocity_estimator == "kalman" and (self.velocity_every != 1
                                                    or self.filter_a is not None
                                                    or self.exact_velocity):
            raise ValueError(
                f"Sensing(velocity_estimator='kalman', velocity_every={self.velocity_every!r}, "
                f"filter_a={self.filter_a!r}, exact_velocity={self.exact_velocity!r}): the "
                "Kalman observer runs at every control cycle on the encoder position and "
                "replaces the finite difference and its filter; use velocity_every=1, "
                "filter_a=None, exact_velocity=False (Sensing.kalman() does)")

    @classmethod
    def kalman(cls, q: float = KALMAN_Q, r: float | None = None, encoder_phase: float = 0.0,
               observer_cart: Cart | None = None, **kw: Any) -> Sensing:
        """The thesis's encoder and DAC with the Kalman velocity observer (§8.2).

        Examples
        --------
        >>> s = Sensing.kalman(encoder_phase=0.5)
        >>> s.velocity_estimator, s.velocity_every, s.filter_a, s.kalman_q == KALMAN_Q
        ('kalman', 1, None, True)
        """
        return cls(encoder_phase=encoder_phase, velocity_estimator="kalman", kalman_q=q,
                   kalman_r=r, observer_cart=observer_cart, **kw)

    @classmethod
    def ideal(cls) -> Sensing:
        """Exact position and velocity, unquantised voltage."""
        return cls(counts_per_rev=None, dac_bits=None, exact_velocity=True)

    @classmethod
    def quantised(cls, velocity_every: int = 1, filter_a: float | None = None,
                  encoder_phase: float = 0.0, **kw: Any) -> Sensing:
        """The thesis apparatus with the given velocity estimator settings."""
        return cls(velocity_every=velocity_every, filter_a=filter_a,
                   encoder_phase=encoder_phase, **kw)

    @property
    def is_ideal(self) -> bool:
        """True when neither position, velocity nor voltage is quantised."""
        return self.counts_per_rev is None and self.dac_bits is None and self.exact_velocity

    @property
    def resolution(self) -> float | None:
        """Position resolution of one count, 2π r / counts_per_rev [m] (None if exact)."""
        if self.counts_per_rev is None:
            return None
        return 2.0 * math.pi * self.pulley_radius / self.counts_per_rev

    @property
    def count_length(self) -> float:
        """One encoder count, 2π r / counts_per_rev [m]; ``ValueError`` without an encoder.

        :attr:`resolution` for callers that need a number (an ideal sensor has no count).

        Examples
        --------
        >>> round(Sensing().count_length * 1e6, 1)
        45.4
        """
        if self.resolution is None:
            raise ValueError("Sensing.count_length: this sensing measures position exactly "
                             "(counts_per_rev=None), so it has no count; give counts_per_rev")
        return self.resolution

    def replace(self, **changes: Any) -> Sensing:
        """Copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return type(self)(**values)


# -- the rig: what the real apparatus adds to the model (issue 23) ------------------------------

def _choice(owner: str, name: str, value: object, choices: tuple[str, ...],
            meaning: str) -> None:
    if value not in choices:
        raise ValueError(f"{owner}.{name} = {value!r}: must be one of "
                         f"{', '.join(repr(c) for c in choices)} ({meaning})")


@dataclass(frozen=True)
class Transmission:
    """A compliant belt between motor and cart: two masses joined by a spring and a damper.

    ``m_m ẍ_m = K u − k_b (x_m − x) − c_b (ẋ_m − ẋ) − F_m``,
    ``m_c ẍ = k_b (x_m − x) + c_b (ẋ_m − ẋ) − F_c``, with m_m + m_c = ``Cart.m`` (the rigid
    model's mass, so the two agree at low frequency), F_m and F_c the friction at the motor
    and at the cart: a share ``motor_friction_share`` of the plant's friction model acts at the
    motor (``LuGre.scaled``), the rest at the cart. The encoder reads the motor's pulley
    (``encoder="motor"``, the thesis's rig) or the cart.

    The defaults put the belt resonance at f_r = √(k_b (1/m_m + 1/m_c))/2π ≈ 149 Hz with a
    damping ratio ≈ 0.05 (for the 2 kg cart): inside the control bandwidth of the 3–5 kHz
    loops, far above the position loops' 1–3 Hz.

    *Estimating f_r from a record*: in a velocity-step or a voltage-step record of your rig
    the motor-side encoder shows a decaying ringing at f_r on top of the rigid response — its
    period in the velocity estimate (or the peak of the FFT of the velocity minus a smoothed
    copy) gives f_r; a swept-sine (chirp) record gives the resonance and, on the motor side,
    the antiresonance f_a = √(k_b/m_c)/2π, from which k_b = (2π f_a)² m_c and
    m_m = k_b/((2π f_r)² − k_b/m_c). The damping ratio is the decay of the ringing:
    ζ ≈ ln(A_k/A_{k+1})/(2π).

    Parameters
    ----------
    motor_mass : float
        m_m [kg], the motor's and pulley's inertia seen at the belt (J/r²), > 0 and below
        the cart's total mass (checked when the plant is built).
    stiffness : float
        k_b [N/m], > 0.
    damping : float
        c_b [N·s/m], > 0.
    motor_friction_share : float
        Share of the plant's friction acting at the motor, in [0, 1] (0: all at the cart).
    encoder : {"motor", "cart"}
        Which side the encoder reads.

    Examples
    --------
    >>> round(Transmission().resonance(Cart()), 1)       # f_r [Hz] with the 2 kg cart
    149.3
    >>> Transmission(stiffness=0.0)
    Traceback (most recent call last):
    ...
    ValueError: Transmission.stiffness = 0.0 is not allowed: belt stiffness must be > 0 N/m
    """

    motor_mass: float = 0.5
    stiffness: float = 3.3e5
    damping: float = 35.0
    motor_friction_share: float = 0.0
    encoder: str = "motor"

    def __post_init__(self) -> None:
        owner = "Transmission"
        _set(self, "motor_mass", validate_number(owner, "motor_mass", self.motor_mass, low=0,
                                                 low_open=True,
                                                 allowed="motor mass must be > 0 kg"))
        _set(self, "stiffness", validate_number(owner, "stiffness", self.stiffness, low=0,
                                                low_open=True,
                                                allowed="belt stiffness must be > 0 N/m"))
        _set(self, "damping", validate_number(owner, "damping", self.damping, low=0,
                                              low_open=True,
                                              allowed="belt damping must be > 0 N·s/m"))
        _set(self, "motor_friction_share", validate_number(
            owner, "motor_friction_share", self.motor_friction_share, low=0, high=1,
            allowed="the share of friction at the motor must lie in [0, 1]"))
        _choice(owner, "encoder", self.encoder, ("motor", "cart"), "the side the encoder reads")

    def cart_mass(self, cart: Cart) -> float:
        """m_c = m − m_m [kg] for a cart of total mass m (ValueError if m_m ≥ m)."""
        if self.motor_mass >= cart.m:
            raise ValueError(f"Transmission.motor_mass = {self.motor_mass!r} kg: must be below "
                             f"the cart's total mass m = {cart.m!r} kg (m_m + m_c = m)")
        return cart.m - self.motor_mass

    def resonance(self, cart: Cart) -> float:
        """The belt resonance f_r = √(k_b (1/m_m + 1/m_c))/2π [Hz] for this cart."""
        inv_mu = 1.0 / self.motor_mass + 1.0 / self.cart_mass(cart)
        return math.sqrt(self.stiffness * inv_mu) / (2.0 * math.pi)

    def damping_ratio(self, cart: Cart) -> float:
        """ζ = c_b/(2 √(k_b μ)) of the belt mode, μ = m_m m_c/(m_m + m_c) [-]."""
        mu = 1.0 / (1.0 / self.motor_mass + 1.0 / self.cart_mass(cart))
        return self.damping / (2.0 * math.sqrt(self.stiffness * mu))


@dataclass(frozen=True)
class Ripple:
    """Friction that varies along the track: F_C, F_S (and σ0) as a periodic ripple in x.

    ``F_C(x) = F_C (1 + a_C s(x))``, ``F_S(x) = F_S (1 + a_S s(x))``,
    ``σ0(x) = σ0 (1 + a_0 s(x))`` with ``s(x) = sin(2π x/period + phase)``, for each direction
    of a :class:`DirectionalLuGre` alike (the direction dependence stays); or a user's
    ``profile(x) -> (k_C, k_S, k_0)``, the three factors as functions of position (the Python
    engine only: the compiled one cannot run a Python function). The amplitudes are fractions
    of the nominal values: 0.1 is ±10 %.

    Parameters
    ----------
    fc_amplitude, fs_amplitude : float
        a_C, a_S [-], in [0, 1).
    sigma0_amplitude : float
        a_0 [-], in [0, 1) (0: σ0 uniform).
    period : float
        Ripple period along the track [m], > 0.
    phase : float
        Phase at x = 0 [rad].
    profile : callable, optional
        x [m] (float or array) → (k_C, k_S, k_0); replaces the sine.

    Examples
    --------
    >>> Ripple(fc_amplitude=0.1, fs_amplitude=0.1).factors(0.0125)   # a quarter period
    (1.1, 1.1, 1.0)
    >>> Ripple(fc_amplitude=0.5, fs_amplitude=0.0).check(LuGre())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Ripple: F_S(x) < F_C(x) somewhere on the track for LuGre(...
    """

    fc_amplitude: float = 0.1
    fs_amplitude: float = 0.1
    sigma0_amplitude: float = 0.0
    period: float = 0.05
    phase: float = 0.0
    profile: Callable[[Any], tuple[Any, Any, Any]] | None = None

    def __post_init__(self) -> None:
        owner = "Ripple"
        for name in ("fc_amplitude", "fs_amplitude", "sigma0_amplitude"):
            _set(self, name, validate_number(owner, name, getattr(self, name), low=0, high=1,
                                             high_open=True,
                                             allowed="a ripple amplitude must lie in [0, 1)"))
        _set(self, "period", validate_number(owner, "period", self.period, low=0, low_open=True,
                                             allowed="the ripple period must be > 0 m"))
        _set(self, "phase", validate_number(owner, "phase", self.phase,
                                            allowed="the phase in rad"))
        if self.profile is not None and not callable(self.profile):
            raise ValueError(f"Ripple.profile = {self.profile!r}: must be a function of the "
                             "position x [m] giving the factors (k_C, k_S, k_0), or None")

    def factors(self, x: ArrayLike) -> tuple[float | NDArray[np.float64],
                                             float | NDArray[np.float64],
                                             float | NDArray[np.float64]]:
        """(k_C, k_S, k_0) at position x [m] (floats, or arrays for an array x)."""
        if self.profile is not None:
            kc, ks, k0 = self.profile(x)
            return kc, ks, k0
        s: float | NDArray[np.float64] = np.sin(2.0 * math.pi * np.asarray(x, dtype=float)
                                                / self.period + self.phase)
        if np.ndim(s) == 0:
            s = float(s)
            return (1.0 + self.fc_amplitude * s, 1.0 + self.fs_amplitude * s,
                    1.0 + self.sigma0_amplitude * s)
        return (1.0 + self.fc_amplitude * s, 1.0 + self.fs_amplitude * s,
                1.0 + self.sigma0_amplitude * s)

    def check(self, friction: LuGre | DirectionalLuGre, track: float = 5.0) -> None:
        """ValueError unless F_C(x) > 0, F_S(x) ≥ F_C(x) and σ0(x) > 0 everywhere on the track.

        The sine is checked exactly (F_S − F_C + (a_S F_S − a_C F_C) s ≥ 0 for s in [−1, 1]);
        a profile on 20 001 points over |x| ≤ ``track`` [m] (the divergence bound).
        """
        directions = {id(friction.for_direction(s)): friction.for_direction(s)
                      for s in (1, -1)}.values()
        if self.profile is None:
            s = np.array([-1.0, 1.0])
        else:
            s = None
        x = np.linspace(-track, track, 20_001)
        for model in directions:
            if s is not None:
                kc, ks, k0 = 1.0 + self.fc_amplitude * s, 1.0 + self.fs_amplitude * s, \
                    1.0 + self.sigma0_amplitude * s
            else:
                kc, ks, k0 = (np.broadcast_to(np.asarray(f, dtype=float), x.shape)
                              for f in self.profile(x))  # type: ignore[misc]  # set: s is None
            fc, fs = model.Fc * kc, model.Fs * ks
            if not (np.all(np.isfinite(fc)) and np.all(np.isfinite(fs))
                    and np.all(np.isfinite(k0))):
                raise ValueError(f"Ripple: the profile gives a non-finite factor on the track "
                                 f"|x| ≤ {track} m")
            if np.any(fc <= 0) or np.any(np.asarray(k0) <= 0):
                raise ValueError(f"Ripple: F_C(x) or σ0(x) ≤ 0 somewhere on the track for "
                                 f"{model!r}; the factors must keep both > 0")
            if np.any(fs < fc * (1.0 - 1e-12)):
                swing = abs(self.fs_amplitude * model.Fs - self.fc_amplitude * model.Fc)
                raise ValueError(f"Ripple: F_S(x) < F_C(x) somewhere on the track for "
                                 f"{model!r}; keep |a_S F_S − a_C F_C| ≤ F_S − F_C "
                                 f"(here {swing:.4g} N against {model.Fs - model.Fc:.4g} N)")


@dataclass(frozen=True)
class Amplifier:
    """The power amplifier as it is, not as designed: an offset, a dead zone, a gain error.

    The coil sees ``a(u) = 0`` for ``|u + offset| ≤ dead_zone`` and
    ``a(u) = u + offset − dead_zone sgn(u + offset)`` beyond; the force is
    ``(1 + gain_error) K a(u)``. The controller's model keeps K.

    Parameters
    ----------
    offset : float
        [V] added to the DAC's output.
    dead_zone : float
        [V], ≥ 0.
    gain_error : float
        Relative error of K [-], > −1 (−0.1: the force constant is 10 % low).

    Examples
    --------
    >>> Amplifier(offset=0.1, dead_zone=0.2).coil_voltage(0.05)   # inside the dead zone [V]
    0.0
    >>> round(Amplifier(offset=0.1, dead_zone=0.2).coil_voltage(1.0), 3)
    0.9
    """

    offset: float = 0.0
    dead_zone: float = 0.0
    gain_error: float = 0.0

    def __post_init__(self) -> None:
        owner = "Amplifier"
        _set(self, "offset", validate_number(owner, "offset", self.offset,
                                             allowed="an offset in V"))
        _set(self, "dead_zone", validate_number(owner, "dead_zone", self.dead_zone, low=0,
                                                allowed="the dead zone must be >= 0 V"))
        _set(self, "gain_error", validate_number(owner, "gain_error", self.gain_error, low=-1,
                                                 low_open=True,
                                                 allowed="the gain error must be > -1 (a "
                                                         "force constant that keeps its sign)"))

    def coil_voltage(self, u: float) -> float:
        """a(u) [V] for the DAC's output u [V] (a float)."""
        w = u + self.offset
        if abs(w) <= self.dead_zone:
            return 0.0
        return w - self.dead_zone if w > 0.0 else w + self.dead_zone


@dataclass(frozen=True)
class EncoderFaults:
    """Encoder count errors: a count missed or an extra one at a stated rate, seeded.

    At each control sample, with probability ``rate``, the count is off by one (up or down
    alike). ``mode="slip"``: the error stays (a missed or spurious edge shifts the count for
    good, as on a real quadrature counter); ``mode="jitter"``: it lasts that sample only
    (electrical noise on a latched reading). The errors are drawn before the run from
    ``numpy.random.default_rng(seed)``, so both engines see the same ones.

    Parameters
    ----------
    rate : float
        Probability per control sample, in [0, 1].
    mode : {"slip", "jitter"}
    seed : int

    Examples
    --------
    >>> EncoderFaults(rate=0.5, mode="jitter", seed=1).count_offsets(6).tolist()
    [0.0, 0.0, -1.0, 0.0, 1.0, 1.0]
    >>> EncoderFaults(rate=0.5, mode="slip", seed=1).count_offsets(6).tolist()   # they stay
    [0.0, 0.0, -1.0, -1.0, 0.0, 1.0]
    >>> EncoderFaults(rate=1.5)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: EncoderFaults.rate = 1.5 is not allowed: the rate is a probability per ...
    """

    rate: float = 0.0
    mode: str = "slip"
    seed: int = 0

    def __post_init__(self) -> None:
        _set(self, "rate", validate_number("EncoderFaults", "rate", self.rate, low=0, high=1,
                                           allowed="the rate is a probability per sample, "
                                                   "in [0, 1]"))
        _choice("EncoderFaults", "mode", self.mode, ("slip", "jitter"),
                "errors that stay, or last one sample")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            raise ValueError(f"EncoderFaults.seed = {self.seed!r}: must be an integer >= 0")

    def count_offsets(self, n: int) -> NDArray[np.float64]:
        """The count error [counts] at each of n control samples (floats)."""
        draw = np.random.default_rng(int(self.seed)).random(n)
        # one uniform draw per sample: below rate/2 a count down, below rate a count up
        step = np.where(draw < 0.5 * self.rate, -1.0, np.where(draw < self.rate, 1.0, 0.0))
        return np.cumsum(step) if self.mode == "slip" else step


@dataclass(frozen=True)
class Rig:
    """What the real apparatus adds to the model: delay, compliance, ripple and faults.

    Every field is an effect the thesis's rig may have (§8.2: asymmetric, non-uniform
    friction, noisy velocity) and the controllers and the identifier do not model; ``None``
    (or 0) is its absence, and ``Rig()`` is the model itself. A plant option of
    :func:`frictionlib.simulate`, :func:`frictionlib.simulate_batch`, the gain maps and the
    benchmark (``rig=``), in both engines; the controller's model stays ``friction``/``cart``.

    Parameters
    ----------
    delay : float
        Transport delay d [s] between the DAC and the force, ≥ 0 (fractional control
        periods allowed: the force changes at t_k + d).
    transmission : Transmission, optional
        A compliant belt (two masses).
    ripple : Ripple, optional
        Friction that varies along the track.
    amplifier : Amplifier, optional
        Offset, dead zone, gain error.
    encoder_faults : EncoderFaults, optional
        Missed or extra counts.

    Examples
    --------
    >>> Rig().is_ideal, Rig(delay=2e-3).is_ideal
    (True, False)
    >>> Rig(delay=-1e-3)
    Traceback (most recent call last):
    ...
    ValueError: Rig.delay = -0.001 is not allowed: the delay must be >= 0 s
    """

    delay: float = 0.0
    transmission: Transmission | None = None
    ripple: Ripple | None = None
    amplifier: Amplifier | None = None
    encoder_faults: EncoderFaults | None = None

    def __post_init__(self) -> None:
        _set(self, "delay", validate_number("Rig", "delay", self.delay, low=0,
                                            allowed="the delay must be >= 0 s"))
        for name, kind in (("transmission", Transmission), ("ripple", Ripple),
                           ("amplifier", Amplifier), ("encoder_faults", EncoderFaults)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise ValueError(f"Rig.{name} = {value!r}: must be a {kind.__name__} or None")

    @property
    def is_ideal(self) -> bool:
        """True when the rig adds nothing to the model."""
        return (self.delay == 0.0 and self.transmission is None and self.ripple is None
                and self.amplifier is None and self.encoder_faults is None)

    def replace(self, **changes: Any) -> Rig:
        """Copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return type(self)(**values)
