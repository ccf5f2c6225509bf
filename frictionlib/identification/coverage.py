"""Do the intervals cover the truth when the model is not the plant? A seeded coverage study.

:func:`mismatch_records` makes records of a LuGre plant whose parameters nobody here tuned
the fit to (:data:`STUDY_PLANT`), with the two faults of the independent check of issue 25:

- a **timing mismatch**: the input acts on the plant as a continuous signal (the plant is
  simulated at ten times the logging rate) while the log holds its samples — the fit's
  zero-order hold is then half a sample late (the fitted input delay can take it up);
- an **unlogged disturbance**: a white voltage of :data:`STUDY_DISTURBANCE` RMS per logged
  sample, added to the input and not logged;

read by an encoder of :data:`STUDY_COUNT` (45.4 µm, the lab's) at a random phase.
:func:`coverage_study` identifies each record and counts, per parameter, how often the
robust and the nominal 95 % intervals contain the truth (:class:`Coverage`).

SI units throughout: s, m, V, N, kg.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .. import text
from ..params import Amplifier, Cart, LuGre, Rig, Ripple, Sensing, Transmission, validate_number
from ..records import Record
from ..simulation import simulate_batch
from .replay import open_loop

__all__ = ["STUDY_PLANT", "STUDY_CART", "STUDY_COUNT", "STUDY_DISTURBANCE", "study_input",
           "mismatch_records", "Coverage", "coverage_study", "PLANT_EFFECTS", "plant_effects"]

#: The plant of the study: a LuGre model no default of the library was tuned to.
STUDY_PLANT: LuGre = LuGre(sigma0=1.2e5, sigma1=380.0, sigma2=5.6, Fc=2.05, Fs=2.55, vs=0.007)

#: Its cart: mass [kg], force constant [N/V].
STUDY_CART: Cart = Cart(m=1.85, K=0.667, u_max=24.0)

#: The encoder count of the study's records [m] (the lab's 45.4 µm).
STUDY_COUNT: float = 2.0 * math.pi * 0.026 / 3600.0

#: RMS of the unlogged disturbance per logged sample [V].
STUDY_DISTURBANCE: float = 0.02

#: Times faster than the log the plant is simulated when the input is continuous.
_OVERSAMPLE: int = 10


def study_input(t: Any) -> np.ndarray:
    """The study's input [V]: a ramp through break-away, glides of both signs, a slow sine.

    A continuous signal (no steps: a signal a plant receives continuously has none, and a
    step would be applied at a sample instant whatever the convention): 0–1.2 s a ramp from
    0 to 5.5 V (K u = 3.7 N passes F_S = 2.55 N at 0.83 s), down to a glide at +4.5 V until
    2.2 s, across to one at −4.5 V from 2.4 s to 3.2 s, then −4.5 cos(π (t − 3.2)) V.

    Examples
    --------
    >>> study_input([0.6, 1.5, 2.3, 2.8, 4.2]).round(2).tolist()
    [2.75, 4.5, 0.0, -4.5, 4.5]
    """
    t = np.asarray(t, dtype=float)
    knots_t = [0.0, 1.2, 1.3, 2.2, 2.4, 3.2]
    knots_u = [0.0, 5.5, 4.5, 4.5, -4.5, -4.5]
    return np.where(t < 3.2, np.interp(t, knots_t, knots_u),
                    -4.5 * np.cos(math.pi * (t - 3.2)))


def mismatch_records(n: int, *, seed: int = 0, duration: float = 6.0,
                     disturbance: float = STUDY_DISTURBANCE, continuous: bool = True,
                     count: float = STUDY_COUNT, friction: LuGre = STUDY_PLANT,
                     cart: Cart = STUDY_CART, sample_rate: float = 1000.0,
                     rig: Rig | None = None) -> list[Record]:
    """``n`` seeded records of the study plant with a timing mismatch and an unlogged input.

    Parameters
    ----------
    n : int
        Records (≥ 1); all simulated in one :func:`frictionlib.simulate_batch`.
    seed : int
        Seed of the disturbances and the encoder phases.
    duration : float
        [s], ≥ 4 (the ramp and both glides take 3.2 s).
    disturbance : float
        RMS of the unlogged voltage per logged sample [V] (≥ 0).
    continuous : bool
        True: the input acts as a continuous signal (simulated at ten times the log's rate);
        False: held over each logged sample, as the fit assumes.
    count : float
        Encoder count [m] (> 0).
    friction, cart
        The plant.
    sample_rate : float
        Of the log [Hz].
    rig : Rig, optional
        What the plant adds to the model (:class:`~frictionlib.params.Rig`: a delay, a
        compliant belt, a ripple, an amplifier offset), in every record.

    Returns
    -------
    list of Record
        Logged time, quantised position and input (without the disturbance); the
        resolution is left unset (the fit reads it from the data).

    Examples
    --------
    >>> recs = mismatch_records(2, duration=4.0)
    >>> len(recs), recs[0].n, recs[0].resolution is None
    (2, 4001, True)
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"mismatch_records: n = {n!r} must be an integer >= 1")
    duration = validate_number("mismatch_records", "duration", duration, low=4.0,
                               allowed="the ramp and both glides need at least 4 s")
    disturbance = validate_number("mismatch_records", "disturbance", disturbance, low=0.0,
                                  allowed="an RMS voltage must be >= 0 V")
    count = validate_number("mismatch_records", "count", count, low=0.0, low_open=True,
                            allowed="one count must be > 0 m")
    rng = np.random.default_rng(seed)
    m_log = int(round(duration * sample_rate)) + 1
    over = _OVERSAMPLE if continuous else 1
    fs_sim = sample_rate * over
    controllers, logs, phases = [], [], []
    for _ in range(n):
        d = disturbance * rng.standard_normal(m_log)
        phases.append(float(rng.uniform()))
        t_fine = np.arange((m_log - 1) * over + 1) / fs_sim
        # The disturbance is held over each logged sample; the input itself is evaluated at
        # the fine rate (continuous) or at the logged samples (held).
        k_log = np.minimum((t_fine * sample_rate + 1e-9).astype(int), m_log - 1)
        u_fine = study_input(t_fine if continuous else k_log / sample_rate) + d[k_log]
        controllers.append(open_loop(u_fine, fs_sim))
        logs.append(study_input(np.arange(m_log) / sample_rate))
    runs = simulate_batch(controllers, None, (m_log - 1) / sample_rate, fs_sim,
                          sensing=Sensing.ideal(), friction=friction,
                          cart=Cart(m=cart.m, K=cart.K, u_max=100.0),
                          record_every=over, rig=rig)
    out = []
    t_log = np.arange(m_log) / sample_rate
    for i, (run, u, phase) in enumerate(zip(runs, logs, phases)):
        x = run.data["x"].to_numpy()[:m_log]
        xq = np.floor(x / count + phase) * count
        xq -= xq[0]
        out.append(Record(t=t_log, x=xq, u=u, K=cart.K, name=f"study record {i}"))
    return out


def _percent(fraction: float) -> str:
    return f"{text.fmt_number(100.0 * fraction, '.0f')} %"


@dataclass(frozen=True)
class Coverage:
    """The result of :func:`coverage_study`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per record and parameter: ``record``, ``parameter``, ``truth``,
        ``estimate``, ``lower``, ``upper`` (robust), ``lower_nominal``, ``upper_nominal``,
        ``covered``, ``covered_nominal``, ``verdict``, ``misfit_ratio``.
    fits : tuple of Identification
        The fit of each record.
    """

    table: pd.DataFrame
    fits: tuple[Any, ...] = ()

    def rates(self) -> pd.DataFrame:
        """Per parameter: the fraction of records whose robust / nominal interval holds the
        truth, and the median half-widths relative to the truth [%]."""
        T = self.table
        half = 50.0 * (T.upper - T.lower) / T.truth
        half_n = 50.0 * (T.upper_nominal - T.lower_nominal) / T.truth
        bias = 100.0 * (T.estimate - T.truth) / T.truth
        frame = pd.DataFrame({"parameter": T.parameter, "robust": T.covered,
                              "nominal": T.covered_nominal, "half": half, "half_n": half_n,
                              "bias": bias})
        g = frame.groupby("parameter", sort=False)
        return pd.DataFrame({"robust coverage": g.robust.mean(),
                             "nominal coverage": g.nominal.mean(),
                             "median robust half-width [%]": g.half.median(),
                             "median nominal half-width [%]": g.half_n.median(),
                             "median error [%]": g.bias.median()})

    def summary(self) -> pd.DataFrame:
        """:meth:`rates` as text (percentages)."""
        R = self.rates()
        return pd.DataFrame({
            "robust 95 % intervals cover": [_percent(v) for v in R.iloc[:, 0]],
            "nominal 95 % intervals cover": [_percent(v) for v in R.iloc[:, 1]],
            "robust half-width": [f"{text.fmt_number(v, '.2g')} %" for v in R.iloc[:, 2]],
            "nominal half-width": [f"{text.fmt_number(v, '.2g')} %" for v in R.iloc[:, 3]],
            "median error": [f"{text.fmt_number(v, '+.2g')} %" for v in R.iloc[:, 4]],
        }, index=R.index)


def coverage_study(records: Sequence[Record], truth: dict[str, float], *,
                   parameters: Sequence[str] = ("m", "sigma2", "Fc", "Fs"),
                   progress: Callable[[str], Any] | None = None,
                   **identify_kwargs: Any) -> Coverage:
    """Identify each record on its own and check every interval against the truth.

    Parameters
    ----------
    records : sequence of Record
        E.g. :func:`mismatch_records`.
    truth : dict
        Parameter name → true value (SI).
    parameters : sequence of str
        The parameters checked.
    progress : callable, optional
        ``progress(message)`` after each record.
    **identify_kwargs
        Passed to :func:`~frictionlib.identification.identify`.

    Returns
    -------
    Coverage
    """
    from .output_error import identify

    missing = [p for p in parameters if p not in truth]
    if missing:
        raise ValueError(f"coverage_study: no true value for {', '.join(missing)}")
    rows, fits = [], []
    for i, rec in enumerate(records):
        fit = identify(rec, **identify_kwargs)
        fits.append(fit)
        P = fit.parameters
        ratio = fit.misfit.ratio if fit.misfit is not None else None
        for p in parameters:
            row = P.loc[p]
            rows.append(dict(record=rec.name, parameter=p, truth=truth[p],
                             estimate=float(row.estimate), lower=float(row.lower),
                             upper=float(row.upper), lower_nominal=float(row.lower_nominal),
                             upper_nominal=float(row.upper_nominal),
                             covered=bool(row.lower <= truth[p] <= row.upper),
                             covered_nominal=bool(row.lower_nominal <= truth[p]
                                                  <= row.upper_nominal),
                             verdict=str(row.verdict),
                             misfit_ratio=math.nan if ratio is None else float(ratio)))
        if progress is not None:
            progress(f"coverage study: record {i + 1} of {len(records)} identified")
    return Coverage(pd.DataFrame(rows), tuple(fits))


#: Plants that are not the model (issue 22's rig options), one effect each, on the study plant.
PLANT_EFFECTS: dict[str, Rig] = {
    "input delay 2 ms": Rig(delay=2e-3),
    "compliant belt (149 Hz)": Rig(transmission=Transmission()),
    "friction ripple ±5 % per 40 mm": Rig(ripple=Ripple(fc_amplitude=0.05, fs_amplitude=0.05,
                                                        period=0.04)),
    "amplifier offset 0.1 V": Rig(amplifier=Amplifier(offset=0.1)),
}


def plant_effects(effects: dict[str, Rig] | None = None, *, seed: int = 2,
                  duration: float = 6.0, parameters: Sequence[str] = ("m", "sigma2", "Fc", "Fs"),
                  progress: Callable[[str], Any] | None = None,
                  **identify_kwargs: Any) -> pd.DataFrame:
    """What the fit says on records of plants that are not the model: caught or silent?

    One record per effect (held input, no disturbance, so that the effect is all the
    misfit), identified with the defaults (``identify_kwargs`` override them).

    Returns
    -------
    pandas.DataFrame
        One row per effect: ``misfit ratio`` (residual / quantisation noise), ``warning``
        (the misfit check fired), ``delay [ms]``, and per parameter its error [%] of the
        truth and whether the robust interval holds the truth (``<p> covered``).
    """
    from .output_error import identify

    truth = {"m": STUDY_CART.m, "sigma0": STUDY_PLANT.sigma0, "sigma1": STUDY_PLANT.sigma1,
             "sigma2": STUDY_PLANT.sigma2, "Fc": STUDY_PLANT.Fc, "Fs": STUDY_PLANT.Fs,
             "vs": STUDY_PLANT.vs}
    rows = []
    for name, rig in (PLANT_EFFECTS if effects is None else effects).items():
        rec = mismatch_records(1, seed=seed, duration=duration, disturbance=0.0,
                               continuous=False, rig=rig)[0]
        fit = identify(rec, **identify_kwargs)
        P = fit.parameters
        row: dict[str, Any] = {"effect": name,
                               "misfit ratio": fit.misfit.ratio if fit.misfit else math.nan,
                               "warning": bool(fit.misfit and fit.misfit.large),
                               "delay [ms]": 1e3 * fit.delay}
        for p in parameters:
            row[f"{p} error [%]"] = 100.0 * (P.estimate[p] - truth[p]) / truth[p]
            row[f"{p} covered"] = bool(P.lower[p] <= truth[p] <= P.upper[p])
        rows.append(row)
        if progress is not None:
            progress(f"plants that are not the model: {name} identified")
    return pd.DataFrame(rows).set_index("effect")
