"""Plants that are not the model: the rigs, their spreads, the identification experiment."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..distributions import PlantDistribution, Spread
from ..params import (
    Cart,
    EncoderFaults,
    LuGre,
    Rig,
    Ripple,
    Sensing,
    Transmission,
)
from ..records import Record
from ..simulation import simulate_open_loop
from ._common import _choice
from .contenders import ControllerModel

# -- plants that are not the model -------------------------------------------------------------

#: The spreads of every plant draw around the nominal plant (uniform factors): F_C and the static
#: excess F_S − F_C, σ2 and v_s ±20 %, the mass ±10 %; σ0, σ1 as nominal.
SPREADS: dict[str, Spread] = {"friction": Spread(0.2), "viscous": Spread(0.2),
                              "stribeck": Spread(0.2), "mass": Spread(0.1)}


@dataclass(frozen=True)
class Condition:
    """A rig: one effect the controllers' model does not have (or none), on every plant draw.

    Attributes
    ----------
    key, label : str
    effect : dict
        Keyword arguments of :class:`~frictionlib.distributions.PlantDistribution` that switch
        the effect on (``delay``, ``transmission``, ``ripple``, ``encoder_faults``); empty: none.
    """

    key: str
    label: str
    effect: dict = field(default_factory=dict)

    def distribution(self) -> PlantDistribution:
        """The plant distribution of this rig: the nominal plant, :data:`SPREADS`, the effect."""
        kwargs: dict[str, Any] = {**SPREADS, **self.effect}
        return PlantDistribution(nominal=LuGre(), cart=Cart(), effect_probability=1.0, **kwargs)

    def identification_rig(self) -> Rig:
        """The rig the identification experiment runs on: the effect at its nominal value."""
        e = self.effect
        low, high = e.get("delay", (0.0, 0.0))
        return Rig(delay=0.5 * (low + high), transmission=e.get("transmission"),
                   ripple=e.get("ripple"), encoder_faults=e.get("encoder_faults"))


#: The rigs of the evaluation, each effect on with the others off: a transport delay uniform on
#: 0.3–1 ms (1–3 control periods), the compliant belt of :class:`~frictionlib.params.Transmission`
#: (149 Hz, ζ ≈ 0.05, encoder on the motor), F_C and F_S rippling ±10 % along the track every
#: 5 cm, encoder faults (a count off for one sample with probability 10⁻³ per sample).
CONDITIONS: dict[str, Condition] = {c.key: c for c in (
    Condition("none", "no rig effect"),
    Condition("delay", "delay 0.3–1 ms", {"delay": (3e-4, 1e-3)}),
    Condition("compliance", "compliant belt (149 Hz)", {"transmission": Transmission()}),
    Condition("ripple", "friction ripple ±10 %", {"ripple": Ripple(0.1, 0.1, period=0.05)}),
    Condition("faults", "encoder faults (10⁻³)",
              {"encoder_faults": EncoderFaults(rate=1e-3, mode="jitter")}),
)}

#: Where a contender's friction model comes from: key → label.
MODEL_SOURCES: dict[str, str] = {"identified": "identified", "true": "true friction",
                                 "x0.8": "true friction ×0.8", "x1.2": "true friction ×1.2"}
_SCALES = {"true": 1.0, "x0.8": 0.8, "x1.2": 1.2}


# -- 1. the identification experiment ---------------------------------------------------------

#: Sample rate of the identification records [Hz] (half the thesis's logging rate of §5.2: the
#: fit costs about half as much, and its estimates agree with those at 1 kHz to 0.1 % for F_C,
#: F_S, v_s, σ2 and m).
IDENTIFICATION_RATE = 500.0
#: The identification experiment, open loop: record name → segments (duration [s], waveform,
#: amplitude [V]) of the applied voltage; "ramp" rises linearly from 0 to the amplitude over the
#: segment, "hold" stays at it, "sine" is amplitude · sin(2 t). Break-away ramps to ±3.5 V (past
#: F_S/K = 3.2 V), glides at ±3.5 V and ±4.5 V long enough to settle (1.5 s: 3.5 times m/σ2),
#: and one period of slow reversals.
RECORD_DESIGN: dict[str, tuple[tuple[float, str, float], ...]] = {
    "break-away ramps": ((1.5, "ramp", 3.5), (0.5, "hold", 0.0), (1.5, "ramp", -3.5),
                         (0.5, "hold", 0.0)),
    "glides": ((1.5, "hold", 3.5), (1.5, "hold", -3.5), (1.5, "hold", 4.5),
               (1.5, "hold", -4.5)),
    "reversals": ((math.pi, "sine", 3.5),),
}
#: Encoder phase of the identification records (the rig's, fixed).
_IDENT_PHASE = 0.5


def _segment_voltage(segments):
    edges = np.cumsum([0.0] + [d for d, _, _ in segments])

    def u(t):
        k = min(int(np.searchsorted(edges, t, side="right")) - 1, len(segments) - 1)
        duration, shape, amplitude = segments[k]
        s = t - edges[k]
        if shape == "ramp":
            return amplitude * s / duration
        if shape == "sine":
            return amplitude * math.sin(2.0 * s)
        return amplitude
    return u, float(edges[-1])


def identification_records(friction: Any = None, cart: Cart | None = None,
                           rig: Rig | None = None) -> list[Record]:
    """The records of :data:`RECORD_DESIGN` on a plant, as the apparatus logs them.

    Open loop at :data:`IDENTIFICATION_RATE` through the benchmark's encoder (45.4 µm,
    phase 0.5) and 8-bit DAC: each record holds the quantised position and the applied voltage.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre, optional
        The plant's friction (default §5.4).
    cart : Cart, optional
    rig : Rig, optional
        What the rig adds (delay, belt, ripple, faults).

    Returns
    -------
    list of Record

    Examples
    --------
    >>> [r.name for r in identification_records()], identification_records()[1].n
    (['break-away ramps', 'glides', 'reversals'], 3001)
    """
    cart = cart or Cart()
    sensing = Sensing(encoder_phase=_IDENT_PHASE)
    out = []
    for name, segments in RECORD_DESIGN.items():
        voltage, duration = _segment_voltage(segments)
        d = simulate_open_loop(voltage, duration, IDENTIFICATION_RATE, friction=friction,
                               cart=cart, sensing=sensing, rig=rig).data
        out.append(Record(t=d.t.to_numpy(), x=d.x_meas.to_numpy(), u=d.u.to_numpy(), K=cart.K,
                          resolution=sensing.resolution, name=name,
                          source=f"benchmark identification experiment ({name})"))
    return out


@dataclass(frozen=True)
class Identified:
    """What :func:`identify_condition` found on one rig.

    Attributes
    ----------
    condition : str
    friction : LuGre
        The identified friction.
    cart : Cart
        Identified mass, the records' K, ±24 V.
    parameters : pandas.DataFrame
        :attr:`frictionlib.identification.Identification.parameters` (estimate, se, lower,
        upper, verdict, why per parameter), with the nominal plant's ``truth`` beside.
    rms_error : float
        RMS of the output-error residual [m] over the records.
    seconds : float
        Wall time of the identification [s].
    bootstrap : int
        Re-fits of the robust intervals' bootstrap (0: the intervals are the
        correlated-residual sandwich only, :data:`ROBUST_INTERVALS`).
    """

    condition: str
    friction: Any
    cart: Cart
    parameters: pd.DataFrame
    rms_error: float
    seconds: float
    bootstrap: int = 0

    def model(self, source: str = "identified") -> ControllerModel:
        """The :class:`ControllerModel` of a model source (the mass always the identified)."""
        _choice("Identified.model", "model source", source, MODEL_SOURCES)
        friction = self.friction if source == "identified" else LuGre().scaled(_SCALES[source])
        return ControllerModel(friction, self.cart, float(self.friction.sigma2), source)


_TRUTH = {"m": Cart().m, **{n: getattr(LuGre(), n) for n in
                            ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs")}}
_IDENTIFIED_MEMO: dict[tuple, Identified] = {}
#: Re-fits of the bootstrap behind the robust intervals of the rig whose identification the
#: report prints with its intervals (:func:`~frictionlib.benchmark.identification_table`).
_BOOTSTRAP = 40
#: The rigs whose identification gets robust intervals (a bootstrap of :data:`_BOOTSTRAP`
#: re-fits, about 40 % of an identification's time). On the other rigs only the estimates
#: reach the contenders (:meth:`Identified.model`) and a table (the notebook prints m, F_C and
#: σ2); their intervals are the correlated-residual sandwich, which the estimates do not
#: depend on — identical with or without the bootstrap.
ROBUST_INTERVALS: tuple[str, ...] = ("none",)


def identify_condition(condition: str = "none", seed: int = 0,
                       robust: bool | None = None) -> Identified:
    """Identify the friction of a rig from the experiment of :data:`RECORD_DESIGN`.

    The records (:func:`identification_records`) are run on the rig's nominal plant (§5.4
    friction, 2 kg) with the condition's effect at its nominal value, and
    :func:`frictionlib.identification.identify` fits all seven parameters (one start, seeded).
    Cached in the process.

    Parameters
    ----------
    condition : str
        A key of :data:`CONDITIONS`.
    seed : int
        Seed of the identification (its start and bootstrap).
    robust : bool, optional
        Robust intervals (a bootstrap of 40 re-fits) or the sandwich only; default: robust on
        the rigs of :data:`ROBUST_INTERVALS`. The estimates are the same either way.

    Returns
    -------
    Identified
    """
    from ..identification import identify

    _choice("identify_condition", "condition", condition, CONDITIONS)
    replicates = _BOOTSTRAP if (condition in ROBUST_INTERVALS if robust is None
                                else bool(robust)) else 0
    key = (condition, int(seed), replicates, repr(RECORD_DESIGN), repr(CONDITIONS[condition]))
    if key in _IDENTIFIED_MEMO:
        return _IDENTIFIED_MEMO[key]
    start = time.perf_counter()
    records = identification_records(LuGre(), Cart(), CONDITIONS[condition].identification_rig())
    fit = identify(records, starts=1, seed=seed, bootstrap=replicates)
    params = fit.parameters.copy()
    params["truth"] = [_TRUTH.get(n, math.nan) for n in params.index]
    residual = np.concatenate([np.asarray(r, dtype=float) for r in fit.residuals]) \
        if fit.residuals else np.array([math.nan])
    cart = Cart(m=float(fit.cart.m), K=Cart().K, u_max=Cart().u_max)
    out = Identified(condition, fit.friction, cart, params,
                     float(np.sqrt(np.mean(residual * residual))), time.perf_counter() - start,
                     replicates)
    _IDENTIFIED_MEMO[key] = out
    return out
