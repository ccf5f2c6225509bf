"""Notebook 04's plants that are not the model: what each rig effect does to the thesis's claims.

Every comparison of the thesis runs on a plant that is exactly the model its controllers
assume. Here the same three controllers (each with its LuGre model, on its own apparatus)
run the 1 cm step and 0.1 sin t on the model and on plants that add one effect of
:class:`~frictionlib.params.Rig` each — a transport delay, a compliant belt, friction rippling
along the track, amplifier faults, encoder noise — and :func:`claims` checks, per effect,
whether the thesis's two claims about model-based compensation survive. Studies return data;
notebook 04 plots and reads them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import metrics, text
from ..params import Amplifier, Cart, EncoderFaults, LuGre, Rig, Ripple, Transmission
from ..simulation import simulate_batch
from .beyond_lugre import CONTROLLERS, TASKS, TRACKING_START, advantage_table

__all__ = ["EFFECTS", "SEVERE", "EffectStudy", "effects_study", "effect_table", "claims",
           "claim_sentences", "error_traces", "describe"]

#: The effects, each on its own (stated values; see each class for its equations). The model
#: itself is "model".
EFFECTS: dict[str, Rig] = {
    "model": Rig(),
    "delay 1 ms": Rig(delay=1e-3),
    "belt at 149 Hz": Rig(transmission=Transmission()),
    "friction ripple ±10 %": Rig(ripple=Ripple(fc_amplitude=0.1, fs_amplitude=0.1,
                                               period=0.05)),
    "amplifier offset and dead zone": Rig(amplifier=Amplifier(offset=0.05, dead_zone=0.1,
                                                              gain_error=-0.05)),
    "encoder noise": Rig(encoder_faults=EncoderFaults(rate=0.01, mode="jitter", seed=1)),
}


#: The same effects made severe, to see where the claims stop holding: a delay of 4 ms, a belt
#: resonating at 40 Hz (k_b and c_b lowered, ζ kept), ±30 % ripple, a 0.5 V dead zone, and
#: encoder counts that slip (stay) at 2·10⁻⁴ per sample.
SEVERE: dict[str, Rig] = {
    "model": Rig(),
    "delay 4 ms": Rig(delay=4e-3),
    "belt at 40 Hz": Rig(transmission=Transmission(stiffness=3.3e5 / 14, damping=35.0 / 3.74)),
    "friction ripple ±30 %": Rig(ripple=Ripple(fc_amplitude=0.3, fs_amplitude=0.3,
                                               period=0.05)),
    "dead zone 0.5 V": Rig(amplifier=Amplifier(dead_zone=0.5)),
    "encoder slips": Rig(encoder_faults=EncoderFaults(rate=2e-4, mode="slip", seed=1)),
}


def describe(rig: Rig, cart: Cart | None = None) -> str:
    """What a rig adds to the model, as a sentence with its numbers (SI units, stated).

    Examples
    --------
    >>> describe(Rig(delay=1e-3))
    'a transport delay of 1 ms between DAC and force'
    >>> describe(Rig())
    'nothing: the plant is the model'
    """
    cart = Cart() if cart is None else cart
    parts = []
    if rig.delay:
        parts.append(f"a transport delay of {text.fmt_quantity(rig.delay * 1e3, 'ms')} between "
                     "DAC and force")
    if rig.transmission is not None:
        b = rig.transmission
        share = b.motor_friction_share
        where = ("all friction at the cart" if share == 0.0 else "all friction at the motor"
                 if share == 1.0 else f"{text.fmt_number(100 * share, '.0f')} % of the "
                 "friction at the motor")
        parts.append(f"a belt: motor {text.fmt_quantity(b.motor_mass, 'kg')}, k_b = "
                     f"{text.fmt_quantity(b.stiffness / 1e3, 'kN/m')}, c_b = "
                     f"{text.fmt_quantity(b.damping, 'N·s/m')}, resonance "
                     f"{text.fmt_quantity(b.resonance(cart), 'Hz')} (ζ = "
                     f"{text.fmt_number(b.damping_ratio(cart), '.2f')}), encoder on the "
                     f"{b.encoder}, {where}")
    if rig.ripple is not None:
        r = rig.ripple
        parts.append(f"F_C and F_S rippling ±{text.fmt_number(100 * r.fc_amplitude, '.0f')} % "
                     f"and ±{text.fmt_number(100 * r.fs_amplitude, '.0f')} % with a period of "
                     f"{text.fmt_quantity(r.period * 100, 'cm')}")
    if rig.amplifier is not None:
        a = rig.amplifier
        faults = [f"an offset of {text.fmt_quantity(a.offset, 'V')}" if a.offset else "",
                  f"a dead zone of {text.fmt_quantity(a.dead_zone, 'V')}" if a.dead_zone
                  else "",
                  f"a gain error of {text.fmt_number(100 * a.gain_error, '+.0f')} %"
                  if a.gain_error else ""]
        parts.append("an amplifier with " + ", ".join(f for f in faults if f)
                     if any(faults) else "a perfect amplifier")
    if rig.encoder_faults is not None:
        e = rig.encoder_faults
        kind = "that stays (slip)" if e.mode == "slip" else "in that sample only (jitter)"
        parts.append(f"a count error of ±1 {kind} in {text.fmt_number(100 * e.rate, '.3g')} % "
                     "of the samples")
    return "; ".join(parts) if parts else "nothing: the plant is the model"


def _metric(task, result):
    if task.startswith("sine"):
        return metrics.tracking_error(result, start=TRACKING_START)["rms"] * 1e3
    return abs(metrics.steady_state_error(result)["percent"])


@dataclass
class EffectStudy:
    """Result of :func:`effects_study`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per (task, controller, plant = effect, phase): ``error`` in ``unit``
        (step: |e_ss| in % of the step; sine: RMS tracking error [mm]).
    traces : dict
        (task, controller, effect) → the run at the first phase (for the figures).
    elapsed : float
        Wall time [s].
    settings : dict
        effects, phases, tasks, controllers.
    """

    table: pd.DataFrame
    traces: dict = field(default_factory=dict)
    elapsed: float = 0.0
    settings: dict = field(default_factory=dict)


def effects_study(effects: Mapping[str, Rig] | None = None,
                  phases: Sequence[float] = (0.0, 0.5),
                  tasks: Sequence[str] = tuple(TASKS),
                  controllers: Sequence[str] = tuple(CONTROLLERS), engine: str = "auto",
                  progress: Callable[[int, int, str], object] | None = None) -> EffectStudy:
    """The thesis's three controllers on the model and on each effect, over encoder phases.

    One :func:`frictionlib.simulate_batch` per (task, controller) runs every effect at every
    phase side by side; the controllers keep the LuGre model (§5.4) and the 2 kg cart.

    Parameters
    ----------
    effects : dict, optional
        Name → Rig (default :data:`EFFECTS`; must hold ``"model"``, the reference plant).
    phases : sequence of float
        Encoder phases in [0, 1).
    tasks, controllers : sequence of str
        Keys of ``beyond_lugre.TASKS`` and ``beyond_lugre.CONTROLLERS``.
    engine : {"auto", "python", "compiled"}
    progress : callable, optional
        ``progress(i, n, label)`` before batch i of n.

    Returns
    -------
    EffectStudy
    """
    effects = dict(EFFECTS if effects is None else effects)
    if "model" not in effects:
        raise ValueError("effects_study: effects must hold 'model' (the plant the controllers "
                         "model), the reference of every comparison")
    for name, known, given in (("task", TASKS, tasks), ("controller", CONTROLLERS, controllers)):
        unknown = [g for g in given if g not in known]
        if unknown or not given:
            raise ValueError(f"effects_study: {name}s {list(given)!r}: expected some of "
                             f"{', '.join(known)}")
    if not phases:
        raise ValueError("effects_study: phases is empty")
    start = time.perf_counter()
    cases = [(e, ph) for e in effects for ph in phases]
    rows, traces = [], {}
    jobs = [(task, c) for task in tasks for c in controllers]
    for i, (task, c) in enumerate(jobs):
        if progress:
            progress(i, len(jobs), f"{task}: {c}")
        setup = CONTROLLERS[c]
        reference, duration, _, unit = TASKS[task]
        runs = simulate_batch([setup.make() for _ in cases], reference, duration,
                              setup.sample_rate, sensing=[setup.sensing(ph) for _, ph in cases],
                              friction=LuGre(), rig=[effects[e] for e, _ in cases],
                              engine=engine)
        for (effect, ph), run in zip(cases, runs):
            rows.append({"task": task, "controller": c, "plant": effect, "phase": ph,
                         "error": _metric(task, run), "unit": unit, "late_reversals": 0})
            if ph == phases[0]:
                traces[(task, c, effect)] = run
    if progress:
        progress(len(jobs), len(jobs), "done")
    table = pd.DataFrame(rows)
    return EffectStudy(table, traces, time.perf_counter() - start,
                       dict(effects=effects, phases=tuple(phases), tasks=tuple(tasks),
                            controllers=tuple(controllers)))


def effect_table(study: EffectStudy) -> pd.DataFrame:
    """Per effect, task and compensating controller: errors and the advantage over PD.

    The columns of ``beyond_lugre.advantage_table`` (``err_lugre`` is the model plant's,
    ``err_other`` the effect's; ``surviving`` the share of the advantage over PD that is
    left under the effect) with a column ``effect``.
    """
    t = study.table
    model = t[t.plant == "model"]
    parts = []
    for effect in dict.fromkeys(t.plant):
        if effect == "model":
            continue
        both = pd.concat([model, t[t.plant == effect]])
        part = advantage_table(both)
        part.insert(0, "effect", effect)
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


#: The claims of the thesis checked under each effect, with the rule that decides each:
#: "holds" where the rule holds for every compensating controller.
CLAIMS = {
    "step": ("model-based compensation removes most of PD's steady-state error on the 1 cm "
             "step (ch. 6–7)", "more than half of the advantage over PD survives"),
    "sine": ("model-based compensation tracks 0.1 sin t better than PD (figs. 6.23, 7.10)",
             "the compensating controllers' RMS error stays below PD's"),
}


def claims(study: EffectStudy) -> pd.DataFrame:
    """Whether each claim of :data:`CLAIMS` survives each effect, per compensating controller.

    Returns
    -------
    pandas.DataFrame
        One row per (effect, claim, controller): ``holds`` (bool), ``surviving`` (share of
        the advantage over PD), ``error`` and ``pd_error`` under the effect, ``unit``.
    """
    rows = []
    for _, r in effect_table(study).iterrows():
        claim = "sine" if r.task.startswith("sine") else "step"
        holds = (r.surviving > 0.5) if claim == "step" else bool(r.err_other < r.pd_other)
        rows.append({"effect": r.effect, "claim": claim, "controller": r.controller,
                     "holds": bool(holds), "surviving": r.surviving, "error": r.err_other,
                     "pd_error": r.pd_other, "unit": r.unit})
    return pd.DataFrame(rows)


def claim_sentences(study: EffectStudy) -> list[str]:
    """One sentence per effect: which claims survive it, with the numbers that decide.

    Examples
    --------
    >>> rows = pd.DataFrame([dict(effect="delay 1 ms", claim="step", controller="new",
    ...                           holds=True, surviving=0.9, error=2.0, pd_error=40.0,
    ...                           unit="%")])
    >>> class S: pass
    >>> s = S(); s.claims = rows
    >>> claim_sentences(s)[0]
    'delay 1 ms: the step claim holds (new: 2.0 % against PD 40.0 %, 90 % of the advantage left).'
    """
    table = study.claims if hasattr(study, "claims") else claims(study)
    out = []
    for effect, part in table.groupby("effect", sort=False):
        bits = []
        for claim, rows in part.groupby("claim", sort=False):
            verdict = "holds" if rows.holds.all() else (
                "fails" if not rows.holds.any() else "holds for some")
            details = ", ".join(
                f"{r.controller}: {text.fmt_number(r.error, '.2f' if r.unit == 'mm' else '.1f')}"
                f" {r.unit} against PD "
                f"{text.fmt_number(r.pd_error, '.2f' if r.unit == 'mm' else '.1f')} {r.unit}"
                + (f", {text.fmt_number(100 * r.surviving, '.0f')} % of the advantage left"
                   if claim == "step" and np.isfinite(r.surviving) else "")
                for r in rows.itertuples())
            bits.append(f"the {claim} claim {verdict} ({details})")
        out.append(f"{effect}: " + "; ".join(bits) + ".")
    return out


def error_traces(study: EffectStudy, effect: str, task: str) -> dict[str, pd.DataFrame]:
    """Controller → (t [s], error on the model [m], error under the effect [m]) at phase 0."""
    out = {}
    for c in study.settings["controllers"]:
        base = study.traces[(task, c, "model")].data
        other = study.traces[(task, c, effect)].data
        out[c] = pd.DataFrame({"t": base.t, "model": base.x - base.x_d,
                               "effect": other.x - other.x_d})
    return out
