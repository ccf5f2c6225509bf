"""Experiments of notebook 06: the PD baseline and the C-O-A-L controller (thesis ch. 6).

Every function runs the library (:func:`frictionlib.simulate`, the controllers,
:mod:`frictionlib.design`, :mod:`frictionlib.metrics`) and returns plain data
(SimulationResults, dicts, DataFrames) for the notebook to plot and print.
SI units throughout (m, s, V, N); poles are ``−b1 + b2 i`` [1/s].

Settings of the thesis: PD at 250 Hz with the raw velocity (§6.3); C-O-A-L at
3 000 Hz with the velocity estimated every 10 cycles and filtered with
a = 80 1/s (§6.4.3; the filter is the corrected low-pass of ERRATA E4, not
eq. 6.14 as printed). The encoder phase at start is not given (ERRATA "Not
given"), so quantised results are reported over several phases.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import metrics, text
from .. import thesis as th
from ..controllers import COAL
from ..design import check_pole, g_poles, pd_gains_from_poles, pd_stop_prediction, static_error_band
from ..params import Sensing, validate_number
from ..references import Sine, Step
from ..simulation import simulate

if TYPE_CHECKING:
    from ..simulation import SimulationResult

__all__ = ["PD_RATE", "COAL_RATE", "PHASES",
           "pd_step", "pd_error_vs_poles", "sine_run", "reversal_metrics", "coal_step",
           "coal_metrics", "phase_spread", "k_effect",
           "zhat_through_reversals", "chapter6_table", "chapter6_display", "CH6_IDS",
           "error_text", "pd_gains_text", "g_poles_text", "coal_metrics_text",
           "phase_spread_display"]

#: PD sample rate of §6.3 [Hz].
PD_RATE: float = th.APPARATUS["PD"].sample_rate
#: C-O-A-L sample rate of §6.4.3 [Hz] (velocity every 10 cycles, a = 80: thesis.APPARATUS).
COAL_RATE: float = th.APPARATUS["COAL"].sample_rate
#: Encoder phases over which quantised results are spread (ERRATA "Not given").
PHASES: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75)
#: Rows of the thesis experiment table that belong to chapter 6.
CH6_IDS: tuple[str, ...] = ("pd_4_10cm", "pd_13_10cm", "pd_13_1cm", "pd_20_1cm", "pd_20_1cm_u",
                            "pd_2_4_sine", "pd_13_sine", "coal_10cm", "coal_10cm_u", "coal_1cm",
                            "coal_1cm_vs_pd", "coal_k100_u", "coal_k100_slow", "coal_sine")


# --------------------------------------------------------------------------------------
# PD baseline (§6.3)
# --------------------------------------------------------------------------------------

def pd_step(pole: complex, step: float = 0.1, duration: float = 5.0, sample_rate: float = PD_RATE,
            sensing: Sensing | str | None = None) -> SimulationResult:
    """PD (gains of eq. 6.2 for ``pole``) on a step of ``step`` [m].

    Parameters
    ----------
    pole : complex
        −b1 + b2 i [1/s], b1 > 0 (ValueError otherwise).
    step : float
        Step size [m], ≠ 0.
    duration : float
        [s].
    sample_rate : float
        [Hz] (250, §6.3).
    sensing : {None, "ideal", "quantised"} or Sensing
        None / "ideal": exact; "quantised": the PD apparatus of §6.3 (quantised
        encoder, raw velocity every cycle, 8-bit DAC; :func:`frictionlib.thesis.sensing`).

    Returns
    -------
    SimulationResult
    """
    check_pole(pole)
    step = validate_number("pd_step", "step", step, allowed="step in m")
    if step == 0:
        raise ValueError("pd_step: step must be non-zero (m)")
    return simulate(th.controller("PD", pole=pole), Step(step), duration, sample_rate,
                    sensing=th.sensing(sensing, kind="PD"))


def pd_error_vs_poles(b: Sequence[float] = (3, 4, 6, 8, 10, 13, 16, 20, 25, 30),
                      steps: Sequence[float] = (0.1, 0.01), duration: float = 5.0,
                      sensing: Sensing | str | None = None) -> pd.DataFrame:
    """Steady-state error of the PD against pole placement on the 45° line −b ± b i.

    Returns
    -------
    pandas.DataFrame
        One row per (b, step): ``b`` [1/s], ``step`` [m], ``k1`` [N/m],
        ``k2`` [N·s/m], ``error_pct`` (|mean error| over the last second, % of
        the step), ``band_low_pct``, ``band_high_pct`` (:func:`.design.static_error_band`),
        ``saturation`` (fraction of samples at the 24 V limit).
    """
    rows = []
    for bi in b:
        pole = complex(-bi, bi)
        k1, k2 = pd_gains_from_poles(pole)
        for step in steps:
            r = pd_step(pole, step, duration, sensing=sensing)
            band = static_error_band(k1, step)
            rows.append(dict(b=float(bi), step=step, k1=k1, k2=k2,
                             error_pct=metrics.steady_state_error(r)["percent"],
                             band_low_pct=band["low_pct"], band_high_pct=band["high_pct"],
                             predicted_pct=-pd_stop_prediction(pole, step)["percent"],
                             saturation=metrics.saturation_fraction(r)))
    return pd.DataFrame(rows)


def sine_run(controller: Any, amplitude: float = 0.1, omega: float = 1.0,
             duration: float = 4 * math.pi, sample_rate: float = PD_RATE,
             sensing: Sensing | str | None = None) -> SimulationResult:
    """Track ``amplitude·sin(ω t)`` [m] (thesis: 0.1 sin t) for two periods by default.

    ``sensing="quantised"`` is the apparatus of the controller's kind (C-O-A-L:
    §6.4.3; otherwise the PD's of §6.3), see :func:`frictionlib.thesis.sensing`.
    """
    kind = "COAL" if isinstance(controller, COAL) else "PD"
    return simulate(controller, Sine(amplitude, omega), duration, sample_rate,
                    sensing=th.sensing(sensing, kind=kind))


def reversal_metrics(result: SimulationResult, start: float = 2.0) -> dict[str, float]:
    """What figs. 6.6–6.8 and 6.23–6.24 show, as numbers (after the start-up ``start`` s).

    Returns
    -------
    dict
        ``time_stuck`` [s] (|v| < 1 mm/s while the path moves, per
        :func:`metrics.time_stuck`), ``max_error``, ``rms_error`` [m],
        ``lag`` [s] (:func:`frictionlib.metrics.tracking_lag`).
    """
    track = metrics.tracking_error(result, start=start)
    return {"time_stuck": metrics.time_stuck(result, start=start), "max_error": track["max"],
            "rms_error": track["rms"], "lag": metrics.tracking_lag(result, start)}


# --------------------------------------------------------------------------------------
# C-O-A-L (§6.4–6.5)
# --------------------------------------------------------------------------------------

def coal_step(k1: float = 350.0, k2: float = 450.0, k: float = 1e-3, step: float = 0.1,
              duration: float = 5.0, sample_rate: float = COAL_RATE,
              sensing: Sensing | str | None = None, phase: float = 0.0) -> SimulationResult:
    """C-O-A-L, eqs. (6.4)–(6.6), on a step of ``step`` [m].

    Parameters
    ----------
    k1, k2 : float
        H(s) = k2 s + k1 [N/m], [N·s/m]; non-SPR gains are allowed (no warning,
        see :func:`frictionlib.thesis.controller`).
    k : float
        Observer gain [1/s], > 0.
    sensing : {None, "ideal", "quantised"} or Sensing
        "quantised": the C-O-A-L apparatus of §6.4.3 (velocity every 10 cycles,
        a = 80 1/s; :func:`frictionlib.thesis.sensing`) at encoder ``phase``.

    Returns
    -------
    SimulationResult
    """
    step = validate_number("coal_step", "step", step, allowed="step in m")
    if step == 0:
        raise ValueError("coal_step: step must be non-zero (m)")
    return simulate(th.controller("COAL", k1=k1, k2=k2, k=k), Step(step), duration, sample_rate,
                    sensing=th.sensing(sensing, phase, kind="COAL"))


def coal_metrics(result: SimulationResult, window: float = 1.0) -> dict[str, float]:
    """Regulator metrics of figs. 6.16–6.22 as a flat dict.

    ``error_pct`` (mean error over the last ``window`` s, % of the step),
    ``reversals`` and ``amplitude`` [m] of :func:`metrics.hunting`,
    ``du_rms`` [V] (:func:`metrics.voltage_noise`), ``saturation`` (fraction
    of samples at the limit), ``rise_time`` [s] (NaN if 90 % is never reached).
    """
    hunt = metrics.hunting(result)
    return {"error_pct": metrics.steady_state_error(result, window)["percent"],
            "reversals": hunt["reversals"], "amplitude": hunt["amplitude"],
            "du_rms": metrics.voltage_noise(result),
            "saturation": metrics.saturation_fraction(result),
            "rise_time": metrics.rise_time(result)}


def phase_spread(run: Callable[[float], SimulationResult], phases: Sequence[float] = PHASES,
                 measure: Callable[[SimulationResult], Mapping[str, float]] = coal_metrics
                 ) -> pd.DataFrame:
    """``measure(run(phase))`` for each encoder phase, as a DataFrame (one row per phase)."""
    rows = []
    for ph in phases:
        row = {"phase": ph}
        row.update(measure(run(ph)))
        rows.append(row)
    return pd.DataFrame(rows)


def k_effect(ks: Sequence[float] = (1e-3, 1e-5), k1: float = 350.0, k2: float = 450.0,
             step: float = 0.1, duration: float = 5.0,
             sensing: Sensing | str | None = None) -> dict[str, Any]:
    """Fig. 6.9: the C-O-A-L step response for several observer gains k [1/s].

    Returns
    -------
    dict
        ``results`` (k → SimulationResult) and ``max_dx`` [m], the largest
        |x_a(t) − x_b(t)| between any two of them.
    """
    results = {k: coal_step(k1, k2, k, step, duration, sensing=sensing) for k in ks}
    xs = [r.data.x.to_numpy() for r in results.values()]
    max_dx = max((float(np.max(np.abs(a - b))) for i, a in enumerate(xs) for b in xs[i + 1:]),
                 default=0.0)
    return {"results": results, "max_dx": max_dx}


def zhat_through_reversals(k1: float = 300.0, k2: float = 450.0, phase: float = 0.0,
                           duration: float = 4 * math.pi) -> dict[str, Any]:
    """Figs. 6.10–6.11: C-O-A-L tracking 0.1 sin t; ẑ under three kinds of sensing.

    Returns
    -------
    dict
        SimulationResults ``ideal`` (exact x and v), ``quantised`` (the
        §6.4.3 apparatus at ``phase``: velocity every 10 cycles, filtered with
        a = 80 1/s) and ``raw`` (same encoder, raw finite-difference velocity
        every cycle, no filter).
    """
    sensings = {"ideal": Sensing.ideal(), "quantised": th.sensing("COAL", phase),
                "raw": Sensing.quantised(1, None, encoder_phase=phase)}
    return {name: sine_run(th.controller("COAL", k1=k1, k2=k2), duration=duration,
                           sample_rate=COAL_RATE, sensing=sen) for name, sen in sensings.items()}


# --------------------------------------------------------------------------------------
# The numbers as notebook 06 prints them (frictionlib.text's rule)
# --------------------------------------------------------------------------------------

def _never_why(metric, duration=None):
    """Why ``metric`` can be undefined (:data:`frictionlib.thesis.NEVER_WHY`), in the run's time."""
    why = th.NEVER_WHY.get(metric)
    return f"{why} in the {duration:g} s run" if why and duration is not None else why


def _pole_text(pole, fmt="g"):
    """``−b1 ± b2 i`` of a pole [1/s], with a true minus sign."""
    pole = complex(pole)
    return f"{text.fmt_number(pole.real, fmt)} ± {text.fmt_number(abs(pole.imag), fmt)}i"


def error_text(error: float, window: float = 1.0) -> str:
    """A signed steady-state error in % of the step: "−28.3 %" (short of the target).

    Parameters
    ----------
    error : SimulationResult or float
        A run (its mean error over the last ``window`` s,
        :func:`frictionlib.metrics.steady_state_error`), or that error already
        in % of the step (e.g. :func:`pd_error_vs_poles`'s ``predicted_pct``).
    window : float
        [s], for a run.

    Returns
    -------
    str
        Three significant digits, always signed ("+" past the target, "−"
        short of it); "—" where there is no error (NaN, a zero step).

    Examples
    --------
    >>> error_text(pd_step(-4 + 4j, 0.1, duration=3.0))
    '−28.3 %'
    >>> error_text(0.51), error_text(float("nan"))
    ('+0.51 %', '—')
    """
    if error is None or isinstance(error, numbers.Real):
        pct = error
    else:
        pct = metrics.steady_state_error(error, window)["percent"]
    return text.fmt_quantity(pct, "%", "+.3g", missing=text.DASH)


def pd_gains_text(pole: complex, m: float | None = None) -> str:
    """The PD gains of eq. (6.2) for ``pole`` [1/s], as one line.

    Examples
    --------
    >>> pd_gains_text(-4 + 4j)
    'poles −4 ± 4i: k1 = 64.0 N/m, k2 = 11.4 N·s/m'
    """
    k1, k2 = pd_gains_from_poles(pole, m)
    return (f"poles {_pole_text(pole)}: k1 = {text.fmt_quantity(k1, 'N/m', '.1f')}, "
            f"k2 = {text.fmt_quantity(k2, 'N·s/m', '.1f')}")


def g_poles_text(k1: float, k2: float, m: float | None = None) -> str:
    """G(s)'s poles (:func:`.design.g_poles`) [1/s] as text, and what they make of the approach.

    Examples
    --------
    >>> g_poles_text(350, 450)
    '−224 and −0.78 1/s: real, over-damped'
    >>> g_poles_text(25_500, 450)
    '−112 ± 9.68i 1/s: complex, under-damped'
    """
    poles = g_poles(k1, k2, m)
    if np.any(np.iscomplex(poles)):
        return f"{_pole_text(poles[0], '.3g')} 1/s: complex, under-damped"
    slow, fast = sorted(poles.real, key=abs)
    return f"{text.fmt_number(fast)} and {text.fmt_number(slow)} 1/s: real, over-damped"


def coal_metrics_text(result: SimulationResult, window: float = 1.0) -> str:
    """:func:`coal_metrics` of a run as one line of text.

    The error is signed (:func:`error_text`); a rise time the run never
    reaches says so, with the library's reason and the run's length.

    Parameters
    ----------
    result : SimulationResult
    window : float
        [s] over which the steady-state error is averaged.

    Returns
    -------
    str

    Examples
    --------
    >>> print(coal_metrics_text(coal_step(k1=100, duration=1.0)))
    error −89.7 %, rise time never reached (stays below 90 % of the step in the 1 s run),
    hunting reversals 0, RMS Δu 0.0441 V, saturated 0 %
    """
    m = coal_metrics(result, window)
    rise = text.fmt_quantity(m["rise_time"], "s",
                             why=_never_why("rise_time", float(result.data.t.iloc[-1])))
    return (f"error {error_text(m['error_pct'])}, rise time {rise}, "
            f"hunting reversals {m['reversals']}, RMS Δu {text.fmt_quantity(m['du_rms'], 'V')}, "
            f"saturated {text.fmt_quantity(100 * m['saturation'], '%')}")


def _amplitude_text(a):
    """A limit cycle's amplitude [m] (:func:`frictionlib.metrics.hunting`) for a table cell."""
    if text.is_missing(a):
        return f"{text.DASH} (never got half-way)"
    return "no limit cycle" if a == 0 else text.fmt_quantity(a, "µm", ".0f", scale=1e6)


def phase_spread_display(spread: pd.DataFrame, duration: float | None = None) -> pd.DataFrame:
    """:func:`phase_spread` of :func:`coal_metrics` as a reader sees it: every cell text.

    Parameters
    ----------
    spread : pandas.DataFrame
        One row per encoder phase: ``phase``, ``error_pct`` [% of the step],
        ``reversals``, ``amplitude`` [m], ``du_rms`` [V], ``saturation``
        (fraction), ``rise_time`` [s] (NaN: never reached).
    duration : float, optional
        Length of the runs [s], for the reason a rise time is never reached.

    Returns
    -------
    pandas.DataFrame
        Same columns: the error signed (true minus), the amplitude in µm or
        "no limit cycle", the rise time in s or "never reached (stays below
        90 % of the step …)".

    Examples
    --------
    >>> spread = pd.DataFrame({"phase": [0.0, 0.5], "error_pct": [0.49, -16.32],
    ...     "reversals": [1, 0], "amplitude": [0.0, 2.5e-5], "du_rms": [0.293, 0.263],
    ...     "saturation": [0.0, 0.0], "rise_time": [2.6, float("nan")]})
    >>> phase_spread_display(spread, duration=5.0).loc[1].to_dict()
    ... # doctest: +NORMALIZE_WHITESPACE
    {'phase': '0.50', 'error_pct': '−16.32', 'reversals': '0', 'amplitude': '25 µm',
     'du_rms': '0.263', 'saturation': '0.000',
     'rise_time': 'never reached (stays below 90 % of the step in the 5 s run)'}
    """
    why = _never_why("rise_time", duration)
    formats: dict[str, str | Callable[[Any], str]] = {
        "phase": ".2f", "error_pct": "+.2f", "du_rms": ".3f", "saturation": ".3f",
        "amplitude": _amplitude_text,
        "rise_time": lambda t: text.fmt_quantity(t, "s", ".2f", why=why)}
    return text.frame_text(spread, formats={c: f for c, f in formats.items()
                                            if c in spread.columns})


# --------------------------------------------------------------------------------------
# The thesis's chapter-6 numbers beside the simulation
# --------------------------------------------------------------------------------------

def _why_never(exp):
    """Why the row's metric can be +∞ (:data:`frictionlib.thesis.NEVER_WHY`), in the run's time."""
    return _never_why(exp.metric, exp.duration)


def _why(holds_ideal, holds_quantised, ideal, q):
    """Why a row reads as it does: which sensing reproduces the claim ("" if nothing to say)."""
    if holds_quantised is None:
        return ""
    if holds_ideal and holds_quantised:
        if not np.isfinite(ideal) or not np.isfinite(q).all():
            return "it never gets there within the run, so it is slower than any time"
        return ""
    if holds_quantised:
        return ("agrees with the quantised apparatus only: the encoder, the velocity estimate "
                "and the DAC produce the effect, not the control law")
    if holds_ideal:
        return "agrees with ideal sensing only: the quantised apparatus changes the outcome"
    return ("neither sensing reproduces it: the simulated plant has exactly the controller's "
            "friction model, so what the hardware showed needs something the model lacks "
            "(notebook 08 tries a friction mismatch)")


def chapter6_table(phases: Sequence[float] = (0.0, 0.5),
                   ids: Sequence[str] = CH6_IDS) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Run the thesis table's chapter-6 rows (ideal and quantised over ``phases``).

    The runs are those of :func:`frictionlib.thesis.reproduce` (``keep_runs=True``,
    the same scenarios as ``python -m frictionlib reproduce``); this table shows
    each row's metric as a number beside the thesis's statement, and why a row
    differs. :func:`chapter6_display` is the same table in words.

    Returns
    -------
    (table, runs)
        ``table``: DataFrame with columns figure, id, claim, thesis, metric,
        unit, ideal (the number; NaN or ∞ where never reached), quantised
        (median [min–max] over phases, as text), holds_ideal, holds_quantised
        (bool: the claim holds for the simulated number; None for an info row)
        and why (which sensing reproduces the claim, for a row that differs;
        "" otherwise); ``runs``: id → dict(``ideal`` = SimulationResult,
        ``quantised`` = list of SimulationResults, one per phase, and their
        metrics, see :func:`frictionlib.thesis.reproduce`).
    """
    ids = tuple(ids)
    experiments = {e.id: e for e in th.load_experiments()}
    unknown = [i for i in ids if i not in experiments]
    if unknown:
        raise ValueError(f"chapter6_table: unknown experiment ids {unknown}")
    for i in ids:
        other = experiments[i].compare_with
        if experiments[i].predicate in ("lt_row", "gt_row") and other not in ids:
            raise ValueError(f"chapter6_table: row {i} compares with {other}, which is not "
                             "among ids")
    _, runs = th.reproduce(quick=True, phases=phases, ids=ids, keep_runs=True)
    values = {}
    for i in ids:
        metric = experiments[i].metric
        q = np.array([m[metric] for m in runs[i]["quantised_metrics"]], dtype=float)
        values[i] = (runs[i]["ideal_metrics"][metric], float(np.median(q)), q)
    rows = []
    for i in ids:
        exp = experiments[i]
        ideal, q_med, q = values[i]
        shown, scale = th.shown_unit(exp.unit)
        t_ideal: float | None
        t_q: float | None
        if exp.predicate in ("lt_row", "gt_row") and exp.compare_with is not None:
            t_ideal, t_q = values[exp.compare_with][0], values[exp.compare_with][1]
            thesis = f"{'<' if exp.predicate == 'lt_row' else '>'} {exp.compare_with}"
        else:
            t_ideal = t_q = exp.thesis_value
            thesis = {"approx": "≈ ", "below": "< ", "above": "> "}.get(exp.predicate, "") + \
                text.fmt_quantity(exp.thesis_value, shown, "g", scale=scale, missing=text.DASH)
        unit = "mm" if exp.unit == "m" else exp.unit
        holds_ideal = th.holds(exp.predicate, ideal, t_ideal)
        holds_q = th.holds(exp.predicate, q_med, t_q)
        rows.append(dict(figure=exp.figure, id=i, claim=exp.thesis_claim, thesis=thesis,
                         metric=exp.metric, unit=unit, ideal=round(ideal * scale, 4),
                         quantised=th.spread_cell(q, exp.unit, _why_never(exp)),
                         holds_ideal=None if holds_ideal is None else bool(holds_ideal),
                         holds_quantised=None if holds_q is None else bool(holds_q),
                         why=_why(holds_ideal, holds_q, ideal, q)))
    return pd.DataFrame(rows), {i: runs[i] for i in ids}


def chapter6_display(table: pd.DataFrame) -> pd.DataFrame:
    """:func:`chapter6_table` as a reader sees it: units, words, "agrees" / "differs".

    Parameters
    ----------
    table : pandas.DataFrame
        The first element of :func:`chapter6_table`.

    Returns
    -------
    pandas.DataFrame
        Columns figure, id, claim, thesis, ideal (number with its unit, or
        "never reached (stays below 90 % of the step in the T s run)"), quantised
        (as :func:`frictionlib.thesis.spread_cell` says it), "ideal sensing" and
        "quantised sensing" (the verdicts: "agrees" / "differs"), why ("—" where a
        row agrees under both).
    """
    experiments = {e.id: e for e in th.load_experiments()}
    rows = []
    for r in table.itertuples(index=False):
        exp = experiments[r.id]
        shown, _ = th.shown_unit(exp.unit)   # r.ideal is already in the shown unit
        rows.append({"figure": r.figure, "id": r.id, "claim": r.claim, "thesis": r.thesis,
                     "ideal": text.fmt_quantity(r.ideal, shown, ".4g", missing=text.DASH,
                                                why=_why_never(exp)),
                     "quantised": r.quantised,
                     "ideal sensing": text.verdict_word(r.holds_ideal),
                     "quantised sensing": text.verdict_word(r.holds_quantised),
                     "why": r.why or text.DASH})
    return pd.DataFrame(rows)
