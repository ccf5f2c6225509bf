"""Physical parameters as small frozen dataclasses with the thesis's defaults (§5.4).

Every field is in SI units. Construction validates each value and raises
``ValueError`` naming the field, the value and what is allowed, so a
non-physical model never reaches the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["LuGre", "DirectionalLuGre", "Cart", "Sensing", "validate_number"]


def validate_number(owner, name, value, *, low=None, high=None, low_open=False,
                    high_open=False, allowed=""):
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

    def __post_init__(self):
        owner = type(self).__name__
        _set(self, "sigma0", validate_number(owner, "sigma0", self.sigma0, low=0, low_open=True,
                                             allowed="bristle stiffness must be > 0 N/m"))
        _set(self, "sigma1", validate_number(owner, "sigma1", self.sigma1, low=0,
                                             allowed="bristle damping must be >= 0 N·s/m"))
        _set(self, "sigma2", validate_number(owner, "sigma2", self.sigma2, low=0,
                                             allowed="viscous coefficient must be >= 0 N·s/m"))
        _set(self, "Fc", validate_number(owner, "Fc", self.Fc, low=0, low_open=True,
                                         allowed="Coulomb friction must be > 0 N"))
        _set(self, "Fs", validate_number(owner, "Fs", self.Fs, low=self.Fc,
                                         allowed=f"static friction must be >= Fc = {self.Fc} N"))
        _set(self, "vs", validate_number(owner, "vs", self.vs, low=0, low_open=True,
                                         allowed="Stribeck velocity must be > 0 m/s"))
        _set(self, "delta", validate_number(owner, "delta", self.delta, low=0, low_open=True,
                                            allowed="Stribeck exponent must be > 0"))

    @property
    def z_max(self):
        """Bound on the bristle deflection, Fs/σ0 [m] (Property 1)."""
        return self.Fs / self.sigma0

    def scaled(self, factor):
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

    def for_direction(self, sign):
        """The model that applies for motion of the given sign (itself)."""
        return self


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

    def __post_init__(self):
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
    def sigma0(self):
        """Bristle stiffness σ0 [N/m] (common to both directions)."""
        return self.positive.sigma0

    @property
    def sigma1(self):
        """Bristle damping σ1 [N·s/m] (common to both directions)."""
        return self.positive.sigma1

    @property
    def z_max(self):
        """Bound on the bristle deflection, max Fs/σ0 over both directions [m]."""
        return max(self.positive.z_max, self.negative.z_max)

    def for_direction(self, sign):
        """The LuGre model that applies for motion of sign ``sign`` (v ≥ 0 → positive)."""
        return self.positive if sign >= 0 else self.negative

    def scaled(self, factor):
        """Both directions scaled by ``factor`` (see :meth:`LuGre.scaled`)."""
        return DirectionalLuGre(self.positive.scaled(factor), self.negative.scaled(factor))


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

    def __post_init__(self):
        _set(self, "m", validate_number("Cart", "m", self.m, low=0, low_open=True,
                                        allowed="mass must be > 0 kg"))
        K = validate_number("Cart", "K", self.K, allowed="force constant must be a nonzero N/V")
        if K == 0:
            raise ValueError(f"Cart.K = {self.K!r} is not allowed: force constant must be a "
                             "nonzero N/V")
        _set(self, "K", K)
        _set(self, "u_max", validate_number("Cart", "u_max", self.u_max, low=0, low_open=True,
                                            allowed="voltage limit must be > 0 V"))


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

    def __post_init__(self):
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

    @classmethod
    def ideal(cls):
        """Exact position and velocity, unquantised voltage."""
        return cls(counts_per_rev=None, dac_bits=None, exact_velocity=True)

    @classmethod
    def quantised(cls, velocity_every=1, filter_a=None, encoder_phase=0.0, **kw):
        """The thesis apparatus with the given velocity estimator settings."""
        return cls(velocity_every=velocity_every, filter_a=filter_a,
                   encoder_phase=encoder_phase, **kw)

    @property
    def is_ideal(self):
        """True when neither position, velocity nor voltage is quantised."""
        return self.counts_per_rev is None and self.dac_bits is None and self.exact_velocity

    @property
    def resolution(self):
        """Position resolution of one count, 2π r / counts_per_rev [m] (None if exact)."""
        if self.counts_per_rev is None:
            return None
        return 2.0 * math.pi * self.pulley_radius / self.counts_per_rev

    def replace(self, **changes):
        """Copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return type(self)(**values)
