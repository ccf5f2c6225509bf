"""Experiments of notebook ``04_beyond_lugre``: the friction models that came after LuGre.

The thesis adopts the LuGre model (ch. 4, Canudas de Wit et al., IEEE TAC
40(3), 1995). Two later models address known limits of it:

- the **elasto-plastic** model (Dupont, Hayward, Armstrong, Altpeter, IEEE TAC
  47(5), 2002): LuGre's bristles creep (a plastic rate −p(v) z acts at any
  deflection), so a bias force plus a small oscillation, always below
  break-away, makes the position *drift*; a stiction region |z| ≤ z_ba where
  the bristles are purely elastic removes it — :func:`presliding_drift`;
- the **Generalized Maxwell-Slip** model (Al-Bender, Lampaert, Swevers, IEEE
  TAC 50(11), 2005): N elasto-plastic blocks give presliding hysteresis with
  *non-local memory* — an inner loop closes at its turning point and the
  outer curve resumes — which a single-state model cannot have —
  :func:`inner_loops`, :func:`cycle_energy`;

and, since the controllers of ch. 6–7 compensate a LuGre model, how much of
their advantage over PD survives on a plant that is not LuGre (a mismatch
of *structure*, not only of numbers) — :func:`controllers_on_gms`,
:func:`advantage_table`.

Every function returns data (DataFrames, dataclasses, sentences built from
computed numbers) and never plots. SI units (m, s, N, J); errors e = x − x_d.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import friction as fr
from .. import metrics, text
from ..params import FRICTION_MODELS, GMS, Cart, ElastoPlastic, LuGre, validate_number
from ..references import Sine, Step
from ..registry import ControllerSetup
from ..simulation import simulate, simulate_open_loop

if TYPE_CHECKING:
    from ..friction import FrictionModel
    from ..references import Reference

__all__ = ["compared_models", "drift_force", "presliding_drift", "drift_sentences", "imposed_path",
           "inner_loop_knots", "inner_loops", "closure_sentences", "cycle_energy",
           "CONTROLLERS", "TASKS", "GMSStudy", "controllers_on_gms",
           "advantage_table", "advantage_report", "advantage_sentences", "CLOSURE_TOLERANCE"]

#: A loop "closes" when the friction at the return to its turning point differs from the
#: friction there before by at most this [N] (GMS closes to rounding, ~1e-15 N; LuGre misses
#: by tens of mN at the default path).
CLOSURE_TOLERANCE: float = 1e-6


def _positive(owner, name, value, unit):
    return validate_number(owner, name, value, low=0, low_open=True,
                           allowed=f"{name} must be > 0 {unit}")


def _check_models(owner, models):
    models = compared_models() if models is None else dict(models)
    if not models:
        raise ValueError(f"{owner}: no friction models given")
    for name, m in models.items():
        if not isinstance(m, FRICTION_MODELS):
            raise ValueError(f"{owner}: model {name!r} = {m!r} is not one of "
                             f"{', '.join(k.__name__ for k in FRICTION_MODELS)}")
    return models


def compared_models(base: LuGre | None = None, z_ba: float | None = None,
                    n_blocks: int = 6) -> dict[str, FrictionModel]:
    """LuGre and the two later models with the same numbers: {"LuGre", "elasto-plastic", "GMS"}.

    Parameters
    ----------
    base : LuGre, optional
        The LuGre model (default: the thesis's §5.4 values).
    z_ba : float, optional
        Break-away deflection of the elasto-plastic model [m] (default 0.5 Fc/σ0).
    n_blocks : int
        Blocks of the GMS model (:meth:`~frictionlib.params.GMS.from_lugre`).

    Examples
    --------
    >>> list(compared_models())
    ['LuGre', 'elasto-plastic', 'GMS']
    """
    base = LuGre() if base is None else base
    if not isinstance(base, LuGre):
        raise ValueError(f"models: base = {base!r} is not a LuGre model")
    return {"LuGre": base, "elasto-plastic": ElastoPlastic.from_lugre(base, z_ba),
            "GMS": GMS.from_lugre(base, n_blocks)}


# -- presliding drift (Dupont et al. 2002) ----------------------------------------------------

def drift_force(bias: float = 0.5, amplitude: float = 0.4,
                frequency: float = 1.0) -> Callable[[float], float]:
    """The applied force f(t) = b·min(f t, 1) + A sin(2π f t) [N] of the drift experiment.

    The bias b [N] is ramped in over the first period so that the cart starts
    from rest without a jerk. Returns a scalar callable of t [s].

    Examples
    --------
    >>> f = drift_force(0.5, 0.4, 1.0)
    >>> f(0.0), round(f(1.25), 3)        # rest, then bias + amplitude at a crest
    (0.0, 0.9)
    """
    bias = validate_number("drift_force", "bias", bias, allowed="bias force in N")
    amplitude = validate_number("drift_force", "amplitude", amplitude, low=0,
                                allowed="amplitude must be >= 0 N")
    frequency = _positive("drift_force", "frequency", frequency, "Hz")
    omega = 2.0 * math.pi * frequency

    def force(t):
        return bias * min(t * frequency, 1.0) + amplitude * math.sin(omega * t)

    return force


def presliding_drift(models: Mapping[str, FrictionModel] | None = None, bias: float = 0.5,
                     amplitude: float = 0.4, frequency: float = 1.0, cycles: int = 10,
                     settle: int = 2, cart: Cart | None = None,
                     sample_rate: float = 200.0) -> dict[str, Any]:
    """Position drift under a bias force plus a small oscillation, always below break-away.

    The cart starts at rest; the force :func:`drift_force` is applied open loop
    (exact sensing, no DAC), the same for every model. The thesis's values
    0.5 N ± 0.4 N stay below the elasto-plastic model's elastic limit
    σ0 z_ba = 1 N and far below F_S = 2.15 N.

    Definition: the *drift per cycle* is the mean change of x between the ends
    of consecutive periods after the first ``settle`` periods (the first
    carries the ramped-in bias, the second the transient of the cart and of
    the GMS blocks' memory).

    Parameters
    ----------
    models : dict, optional
        name → friction model (default :func:`compared_models`).
    bias, amplitude : float
        [N].
    frequency : float
        [Hz].
    cycles : int
        Periods simulated, > settle.
    settle : int
        Periods left out of the drift (≥ 1).
    cart : Cart, optional
    sample_rate : float
        Control rate of the open loop [Hz] (the force is held between samples).

    Returns
    -------
    dict
        ``data``: DataFrame model, t [s], F_applied [N], x [m], F [N] (friction);
        ``table``: one row per model — ``drift_per_cycle_m``, ``x_end_m``,
        ``max_abs_z_m`` (the recorded deflection), ``F_max_N`` (largest applied force).

    Examples
    --------
    >>> r = presliding_drift(cycles=4)
    >>> r["table"].set_index("model").drift_per_cycle_m.gt(1e-6).to_dict()
    {'LuGre': True, 'elasto-plastic': False, 'GMS': False}
    """
    owner = "presliding_drift"
    models = _check_models(owner, models)
    cart = Cart() if cart is None else cart
    if isinstance(settle, bool) or not isinstance(settle, int) or settle < 1:
        raise ValueError(f"{owner}: settle = {settle!r} must be an integer >= 1")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles <= settle:
        raise ValueError(f"{owner}: cycles = {cycles!r} must be an integer > settle = {settle}")
    force = drift_force(bias, amplitude, frequency)
    period = 1.0 / frequency
    sample_rate = _positive(owner, "sample_rate", sample_rate, "Hz")
    per_cycle = sample_rate * period
    if abs(per_cycle - round(per_cycle)) > 1e-9:
        raise ValueError(f"{owner}: sample_rate × period = {per_cycle:g} must be a whole number "
                         "of samples, so that the ends of the periods are samples")
    per_cycle = int(round(per_cycle))
    frames, rows = [], []
    for name, model in models.items():
        run = simulate_open_loop(lambda t: force(t) / cart.K, cycles * period, sample_rate,
                                 friction=model, cart=cart)
        d = run.data
        x = d["x"].to_numpy()
        ends = x[::per_cycle]
        rows.append({"model": name,
                     "drift_per_cycle_m": float(np.mean(np.diff(ends[settle:]))),
                     "x_end_m": float(x[-1]), "max_abs_z_m": float(d["z"].abs().max()),
                     "F_max_N": float((d["u"] * cart.K).max())})
        frames.append(pd.DataFrame({"model": name, "t": d["t"], "F_applied": d["u"] * cart.K,
                                    "x": d["x"], "F": d["F"]}))
    return {"data": pd.concat(frames, ignore_index=True), "table": pd.DataFrame(rows)}


def drift_sentences(table: pd.DataFrame, rounding: float = 1e-12) -> list[str]:
    """One line per model of a :func:`presliding_drift` table: does it drift, and how far.

    Parameters
    ----------
    table : pandas.DataFrame
        ``presliding_drift(...)["table"]``.
    rounding : float
        [m] per period: a smaller change is floating-point rounding, not a drift.

    Returns
    -------
    list of str
        The drift signed (a true minus sign when the cart creeps backwards).

    Examples
    --------
    >>> t = pd.DataFrame([dict(model="LuGre", drift_per_cycle_m=-1.234e-6, F_max_N=0.9,
    ...                        max_abs_z_m=9e-6),
    ...                   dict(model="GMS", drift_per_cycle_m=1.4e-20, F_max_N=0.9,
    ...                        max_abs_z_m=9e-6)])
    >>> for line in drift_sentences(t):
    ...     print(line)
    LuGre: drifts −1.23 µm per period; largest applied force 0.90 N, largest |z| 9.00 µm
    GMS: does not drift (|change per period| = 1.4e−20 m, rounding); largest applied force
    0.90 N, largest |z| 9.00 µm
    """
    out = []
    for r in table.itertuples(index=False):
        moved = abs(r.drift_per_cycle_m)
        if moved > rounding:
            verdict = (f"drifts {text.fmt_quantity(r.drift_per_cycle_m, 'µm', '+.2f', scale=1e6)}"
                       " per period")
        else:
            verdict = (f"does not drift (|change per period| = "
                       f"{text.fmt_quantity(moved, 'm', '.1e')}, rounding)")
        out.append(f"{r.model}: {verdict}; largest applied force "
                   f"{text.fmt_quantity(r.F_max_N, 'N', '.2f')}, largest |z| "
                   f"{text.fmt_quantity(r.max_abs_z_m, 'µm', '.2f', scale=1e6)}")
    return out


# -- hysteresis with inner loops (Al-Bender et al. 2005) ---------------------------------------

def imposed_path(model: FrictionModel, knots: Sequence[float], speed: float = 1e-6,
                 resolution: float = 5e-8) -> pd.DataFrame:
    """Friction along an imposed piecewise-linear displacement through ``knots`` [m].

    The contact moves at the constant speed ``speed`` [m/s] between knots, in
    steps of at most ``resolution`` [m]. The default 1 µm/s is slow enough for
    a rate-independent loop: the Stribeck threshold is within 10⁻⁷ N of F_S
    and the damping σ1 ż ≈ σ1 v is 0.5 mN with the thesis's σ1 = 495 N·s/m.
    The state is advanced by :func:`frictionlib.friction.advance_deflection`
    (exact for a velocity constant on each step, LuGre and GMS).

    Returns
    -------
    pandas.DataFrame
        ``x`` [m], ``v`` [m/s], ``F`` [N], ``z`` [m] (recorded deflection) and
        ``knot`` (index of the knot a row ends on, −1 elsewhere).

    Examples
    --------
    >>> path = imposed_path(LuGre(), [0.0, 1e-6])
    >>> round(float(path.F.iloc[-1]), 4)   # F_S (1 − e^{−x/g}) = 0.0977 N at 1 µm, + σ1 ż
    0.0982
    """
    owner = "imposed_path"
    if not isinstance(model, FRICTION_MODELS):
        raise ValueError(f"{owner}: {model!r} is not a friction model")
    speed = _positive(owner, "speed", speed, "m/s")
    resolution = _positive(owner, "resolution", resolution, "m")
    knots = [validate_number(owner, "knot", k, allowed="positions in m") for k in knots]
    if len(knots) < 2:
        raise ValueError(f"{owner}: need at least two knots, got {len(knots)}")
    z = fr.initial_deflection(model, 0.0)
    x = knots[0]
    xs, vs, Fs, zs, marks = [x], [0.0], [float(fr.friction_force(model, z, 0.0))], \
        [float(fr.recorded_deflection(model, z))], [0]
    for i, (a, b) in enumerate(zip(knots[:-1], knots[1:]), start=1):
        if b == a:
            continue
        n = max(1, math.ceil(abs(b - a) / resolution))
        v = math.copysign(speed, b - a)
        h = abs(b - a) / n / speed
        for j in range(n):
            z = fr.advance_deflection(model, z, v, h)
            x = a + (b - a) * (j + 1) / n
            xs.append(x)
            vs.append(v)
            Fs.append(float(fr.friction_force(model, z, v)))
            zs.append(float(fr.recorded_deflection(model, z)))
            marks.append(i if j == n - 1 else -1)
    return pd.DataFrame({"x": xs, "v": vs, "F": Fs, "z": zs, "knot": marks})


def inner_loop_knots(amplitude: float = 20e-6, inner: Sequence[float] = (0.2, 0.6)) -> list[float]:
    """Knots of a major presliding loop ±X with one inner loop on each branch [m].

    0 → X → aX → bX → aX → −X → −aX → −bX → −aX → X, with (a, b) = ``inner``:
    on the way down from X the motion turns at aX, goes back up to bX and
    returns to aX (the inner loop's turning point), then continues to −X;
    the same mirrored on the way up.

    Examples
    --------
    >>> [round(k * 1e6, 1) for k in inner_loop_knots(10e-6, (0.2, 0.6))]
    [0.0, 10.0, 2.0, 6.0, 2.0, -10.0, -2.0, -6.0, -2.0, 10.0]
    """
    X = _positive("inner_loop_knots", "amplitude", amplitude, "m")
    a, b = inner
    if not -1.0 < a < b < 1.0:
        raise ValueError(f"inner_loop_knots: inner = {inner!r} needs -1 < a < b < 1 "
                         "(fractions of the amplitude)")
    return [0.0, X, a * X, b * X, a * X, -X, -a * X, -b * X, -a * X, X]


def inner_loops(models: Mapping[str, FrictionModel] | None = None, amplitude: float = 20e-6,
                inner: Sequence[float] = (0.2, 0.6), speed: float = 1e-6, resolution: float = 5e-8,
                tolerance: float = CLOSURE_TOLERANCE) -> dict[str, Any]:
    """Presliding hysteresis with inner loops, and whether each loop closes at its turning point.

    Definition: an inner loop leaves its turning point (knot 2: aX on the way
    down; knot 6: −aX on the way up) and comes back to the same position
    (knot 4; knot 8). It *closes* when the friction there on return equals the
    friction at departure, within ``tolerance`` [N] (:data:`CLOSURE_TOLERANCE`).
    A closed loop leaves no trace (non-local memory, "wiping out"): the major
    loop then also returns to its value at X (knot 9 vs knot 1).

    Returns
    -------
    dict
        ``data``: the paths of :func:`imposed_path`, with a ``model`` column;
        ``table``: one row per model — ``gap_down_N`` and ``gap_up_N`` (return
        minus departure at the two inner turning points), ``major_gap_N``
        (knot 9 minus knot 1), ``max_abs_z_down_m`` and ``max_abs_z_up_m`` (the
        largest recorded |z| during each inner loop), ``closes_down``, ``closes_up``
        (each inner loop: "closes" or "does not close") and ``closes`` (both).

    Examples
    --------
    >>> t = inner_loops()["table"].set_index("model")
    >>> t.closes[["LuGre", "GMS"]].to_dict()
    {'LuGre': 'does not close', 'GMS': 'closes'}
    """
    models = _check_models("inner_loops", models)
    tolerance = validate_number("inner_loops", "tolerance", tolerance, low=0,
                                allowed="tolerance must be >= 0 N")
    knots = inner_loop_knots(amplitude, inner)
    frames, rows = [], []
    for name, model in models.items():
        path = imposed_path(model, knots, speed, resolution)
        at = path[path.knot >= 0].set_index("knot")["F"]
        gaps = (float(at[4] - at[2]), float(at[8] - at[6]))
        ends = path.index[path.knot >= 0]
        reach = [float(path["z"].iloc[ends[i]:ends[i + 2] + 1].abs().max()) for i in (2, 6)]
        verdicts = ["closes" if abs(g) <= tolerance else "does not close" for g in gaps]
        rows.append({"model": name, "gap_down_N": gaps[0], "gap_up_N": gaps[1],
                     "major_gap_N": float(at[9] - at[1]), "max_abs_z_down_m": reach[0],
                     "max_abs_z_up_m": reach[1], "closes_down": verdicts[0],
                     "closes_up": verdicts[1],
                     "closes": "closes" if max(map(abs, gaps)) <= tolerance
                     else "does not close"})
        frames.append(path.assign(model=name))
    return {"data": pd.concat(frames, ignore_index=True), "table": pd.DataFrame(rows)}


def _mN(force):
    """A force [N] in mN with three decimals, never "−0.000"."""
    return f"{round(force * 1e3, 3) + 0.0:+.3f} mN"


def closure_sentences(table: pd.DataFrame, tolerance: float = CLOSURE_TOLERANCE) -> list[str]:
    """One line per model of an :func:`inner_loops` table: what closes, with the gaps in mN.

    Examples
    --------
    >>> t = pd.DataFrame([dict(model="GMS", gap_down_N=-2e-17, gap_up_N=1e-17,
    ...                        major_gap_N=0.0, closes_down="closes", closes_up="closes")])
    >>> closure_sentences(t)[0]
    'GMS: both inner loops close (gaps +0.000 mN and +0.000 mN); back at X: +0.000 mN'
    """
    out = []
    for r in table.itertuples(index=False):
        gaps = f"gaps {_mN(r.gap_down_N)} and {_mN(r.gap_up_N)}"
        if r.closes_down == r.closes_up == "closes":
            what = f"both inner loops close ({gaps})"
        elif r.closes_down == r.closes_up:
            what = f"neither inner loop closes ({gaps})"
        else:
            what = (f"the loop on the way down {r.closes_down} ({_mN(r.gap_down_N)}), the one "
                    f"on the way up {r.closes_up} ({_mN(r.gap_up_N)})")
        out.append(f"{r.model}: {what}; back at X: {_mN(r.major_gap_N)}")
    return out


def cycle_energy(model: FrictionModel, amplitude: float, cycles: int = 2, speed: float = 1e-6,
                 resolution: float = 5e-8) -> float:
    """Energy dissipated per cycle, ∮F dx [J], under the imposed cycle 0 → X → −X → X → … .

    The integral is taken over the last of ``cycles`` full cycles (X → −X → X),
    by the trapezoidal rule on the :func:`imposed_path` samples.

    Examples
    --------
    >>> one = GMS(stiffness=(1e5,), alpha=(1.0,))         # a single Maxwell element
    >>> round(cycle_energy(one, 30e-6) * 1e6, 1)           # 4 F_S (X − F_S/k) = 73.1 µJ
    73.1
    """
    X = _positive("cycle_energy", "amplitude", amplitude, "m")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise ValueError(f"cycle_energy: cycles = {cycles!r} must be an integer >= 1")
    knots = [0.0] + [X, -X] * cycles + [X]
    path = imposed_path(model, knots, speed, resolution)
    start = int(path.index[path.knot == len(knots) - 3][0])
    last = path.iloc[start:]
    x = last["x"].to_numpy()
    F = last["F"].to_numpy()
    return float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(x)))


# -- the thesis's controllers on a GMS plant -----------------------------------------------------

#: The three controllers with the gains of the thesis's comparisons at 1 cm and on the sine
#: (figs. 6.18–6.19, 6.23, 7.3, 7.6, 7.10): PD and the new controller at poles −10±10i,
#: C-O-A-L with k1 = 350, k2 = 450, k = 0.001; each at its own rate and velocity estimate.
CONTROLLERS: dict[str, ControllerSetup] = {
    "PD": ControllerSetup("PD", "PD, poles −10±10i", dict(pole=-10 + 10j)),
    "C-O-A-L": ControllerSetup("COAL", "C-O-A-L, k1 = 350, k2 = 450, k = 0.001",
                               dict(k1=350.0, k2=450.0, k=1e-3), name="C-O-A-L"),
    "new": ControllerSetup("DF", "new controller, poles −10±10i", dict(pole=-10 + 10j),
                           name="new"),
}

#: Tasks: reference, duration [s], metric name, unit. The step's metric is |e_ss| in % of the
#: step ("%") (mean over the last second, :func:`frictionlib.metrics.steady_state_error`); the
#: sine's the RMS tracking error over one full period after the first 2 s [mm] (the thesis
#: runs two periods, 12.6 s; one keeps the notebook's cost down and still holds two reversals).
TASKS: dict[str, tuple[Reference, float, str, str]] = {
    "1 cm step": (Step(0.01), 5.0, "steady-state error", "%"),
    "sine 0.1 sin t": (Sine(0.1, 1.0), 2.0 + 2 * math.pi, "RMS tracking error", "mm"),
}

#: The tracking metric skips the start-up from rest [s] (as :data:`frictionlib.thesis`).
TRACKING_START = 2.0


def _task_metric(task, result):
    if task.startswith("sine"):
        return metrics.tracking_error(result, start=TRACKING_START)["rms"] * 1e3
    return abs(metrics.steady_state_error(result)["percent"])


@dataclass
class GMSStudy:
    """Result of :func:`controllers_on_gms`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per (task, controller, plant, phase): ``error`` (in ``unit``),
        ``late_reversals`` (error sign changes over the late record, hunting;
        steps only, 0 for the sine).
    interrupted : bool
        True if stopped by KeyboardInterrupt; ``table`` holds the runs finished.
    elapsed : float
        Wall time [s].
    settings : dict
        phases (task → phases), tasks, controllers, plants (name → model), engine.
    """

    table: pd.DataFrame
    interrupted: bool = False
    elapsed: float = 0.0
    settings: dict = field(default_factory=dict)


def controllers_on_gms(plant: FrictionModel | None = None, model: LuGre | None = None,
                       phases: Sequence[float] | Mapping[str, Sequence[float]] = (
                           0.0, 0.25, 0.5, 0.75),
                       tasks: Sequence[str] = tuple(TASKS),
                       controllers: Sequence[str] = tuple(CONTROLLERS), engine: str = "auto",
                       progress: Callable[[int, int, str], object] | None = None) -> GMSStudy:
    """The three thesis controllers on the LuGre plant they model, and on a GMS plant.

    Each controller keeps the LuGre ``model`` (§5.4) inside it; the plant is
    either that same model (the thesis's setting) or ``plant`` (default
    ``GMS.from_lugre(model)``: the same steady state, stiffness at rest and
    static level F_S, but six blocks instead of one bristle — a mismatch of
    structure, not of numbers). Quantised sensing, each controller on its
    apparatus (:data:`frictionlib.thesis.APPARATUS`), over encoder phases.

    Parameters
    ----------
    plant : friction model, optional
        The non-LuGre plant (default GMS from ``model``).
    model : LuGre, optional
        The controllers' model and the reference plant (default ``LuGre()``).
    phases : sequence of float, or dict task → sequence
        Encoder phases in [0, 1) (the phase at start is not given, ERRATA), for
        every task or per task.
    tasks, controllers : sequence of str
        Keys of :data:`TASKS` and :data:`CONTROLLERS`.
    engine : {"auto", "python", "compiled"}
        Passed to :func:`frictionlib.simulate` for both plants ("auto": the
        compiled kernel, which integrates the GMS plant as well; "python"
        gives the same table from the readable loop).
    progress : callable, optional
        ``progress(i, n, label)`` before run i of n.

    Returns
    -------
    GMSStudy
    """
    owner = "controllers_on_gms"
    model = LuGre() if model is None else model
    if not isinstance(model, LuGre):
        raise ValueError(f"{owner}: model = {model!r} must be a LuGre model (the controllers "
                         "compensate LuGre)")
    plant = GMS.from_lugre(model) if plant is None else plant
    if not isinstance(plant, FRICTION_MODELS):
        raise ValueError(f"{owner}: plant = {plant!r} is not a friction model")
    for name, known, given in (("task", TASKS, tasks), ("controller", CONTROLLERS, controllers)):
        for g in given:
            if g not in known:
                raise ValueError(f"{owner}: {name} {g!r}: expected one of {', '.join(known)}")
    if not tasks or not controllers:
        raise ValueError(f"{owner}: tasks and controllers must not be empty")
    per_task: Mapping[str, Sequence[float]]
    if isinstance(phases, Mapping):
        per_task = phases
    else:
        per_task = {task: phases for task in tasks}
    task_phases: dict[str, tuple[float, ...]] = {}
    for task in tasks:
        listed = tuple(per_task.get(task, ()))
        if not listed:
            raise ValueError(f"{owner}: no encoder phases for the task {task!r}")
        task_phases[task] = tuple(validate_number(owner, "phase", p, low=0, high=1,
                                                  high_open=True,
                                                  allowed="encoder phase must lie in [0, 1)")
                                  for p in listed)
    other = "LuGre plant" if isinstance(plant, LuGre) else type(plant).__name__
    plants = {"LuGre": model, other: plant}
    runs = [(task, c, p, ph) for task in tasks for c in controllers for p in plants
            for ph in task_phases[task]]
    start = time.perf_counter()
    rows, interrupted = [], False
    try:
        for i, (task, c, pname, ph) in enumerate(runs):
            if progress:
                progress(i, len(runs), f"{task}: {c} on {pname}, phase {ph:g}")
            setup = CONTROLLERS[c]
            reference, duration, _, unit = TASKS[task]
            result = simulate(setup.make(), reference, duration, setup.sample_rate,
                              sensing=setup.sensing(ph), friction=model,
                              plant_friction=plants[pname], engine=engine)
            late = 0 if task.startswith("sine") else metrics.hunting(result)["late_reversals"]
            rows.append({"task": task, "controller": c, "plant": pname, "phase": ph,
                         "error": _task_metric(task, result), "unit": unit,
                         "late_reversals": late})
    except KeyboardInterrupt:
        interrupted = True
    if progress and not interrupted:
        progress(len(runs), len(runs), "done")
    table = pd.DataFrame(rows, columns=["task", "controller", "plant", "phase", "error", "unit",
                                        "late_reversals"])
    return GMSStudy(table, interrupted, time.perf_counter() - start,
                    dict(phases=task_phases, tasks=tuple(tasks),
                         controllers=tuple(controllers), plants=plants, engine=engine))


def advantage_table(study: GMSStudy) -> pd.DataFrame:
    """How much of each compensating controller's advantage over PD survives on the other plant.

    Definitions, per task and plant, over the encoder phases: the controller's
    error (median, min, max); its *advantage* = PD's median error − its median
    error (in the task's unit; > 0: better than PD); the *surviving share* =
    advantage on the non-LuGre plant / advantage on the LuGre plant (1: all of
    it, 0: none, < 0: worse than PD there). NaN where the LuGre advantage is ≤ 0
    (nothing to survive) — :func:`advantage_report` words those.

    Returns
    -------
    pandas.DataFrame
        One row per (task, controller ≠ PD): ``unit``, ``pd_lugre``,
        ``pd_other``, ``err_lugre``, ``err_lugre_min``, ``err_lugre_max``,
        ``err_other``, ``err_other_min``, ``err_other_max``, ``adv_lugre``,
        ``adv_other``, ``surviving``, ``late_reversals_lugre``,
        ``late_reversals_other`` (medians).

    Examples
    --------
    >>> runs = pd.DataFrame([dict(task="1 cm step", controller=c, plant=p, phase=0.0, error=e,
    ...                           unit="%", late_reversals=0)
    ...                      for c, p, e in (("PD", "LuGre", 48.0), ("PD", "GMS", 50.0),
    ...                                      ("new", "LuGre", 8.0), ("new", "GMS", 30.0))])
    >>> row = advantage_table(runs).iloc[0]
    >>> [float(row[k]) for k in ("adv_lugre", "adv_other", "surviving")]  # half survives
    [40.0, 20.0, 0.5]
    """
    t = study.table if isinstance(study, GMSStudy) else study
    if t.empty:
        raise ValueError("advantage_table: the study has no runs")
    plants = list(dict.fromkeys(t["plant"]))
    if len(plants) != 2 or "PD" not in set(t["controller"]):
        raise ValueError("advantage_table: need PD and two plants (the LuGre model first)")
    lugre, other = plants
    g = t.groupby(["task", "controller", "plant"], sort=False)
    stats = g.agg(med=("error", "median"), lo=("error", "min"), hi=("error", "max"),
                  rev=("late_reversals", "median"), unit=("unit", "first"))
    rows = []
    for task in dict.fromkeys(t["task"]):
        pd_l, pd_o = stats.loc[(task, "PD", lugre), "med"], stats.loc[(task, "PD", other), "med"]
        for c in dict.fromkeys(t["controller"]):
            if c == "PD" or (task, c, lugre) not in stats.index:
                continue
            sl, so = stats.loc[(task, c, lugre)], stats.loc[(task, c, other)]
            adv_l, adv_o = pd_l - sl["med"], pd_o - so["med"]
            rows.append({"task": task, "controller": c, "unit": sl["unit"], "pd_lugre": pd_l,
                         "pd_other": pd_o, "err_lugre": sl["med"], "err_lugre_min": sl["lo"],
                         "err_lugre_max": sl["hi"], "err_other": so["med"],
                         "err_other_min": so["lo"], "err_other_max": so["hi"],
                         "adv_lugre": adv_l, "adv_other": adv_o,
                         "surviving": adv_o / adv_l if adv_l > 0 else math.nan,
                         "late_reversals_lugre": sl["rev"], "late_reversals_other": so["rev"]})
    out = pd.DataFrame(rows)
    out.attrs["plants"] = (lugre, other)
    return out


def _digits(unit):
    return 2 if unit == "mm" else 1


def _num(value, digits):
    """One of the table's numbers at the unit's decimals, with a true minus (an advantage < 0)."""
    return text.fmt_number(value, f".{digits}f")


def _spread(med, lo, hi, unit):
    """A controller's error over the phases: the library's "median [min–max] unit" sentence."""
    return text.range_text(med, lo, hi, unit=unit)


def advantage_report(adv: pd.DataFrame) -> pd.DataFrame:
    """:func:`advantage_table` as printable text (numbers with units, words for the undefined).

    Returns
    -------
    pandas.DataFrame
        Columns task, controller, "PD" (median error on LuGre → on the other
        plant), "on LuGre" and "on <plant>" (the controller's median error and
        its range over the phases), "advantage over PD" (LuGre → other) and
        "surviving" (a percentage, or why there is none).

    Examples
    --------
    >>> adv = pd.DataFrame([dict(task="1 cm step", controller="new", unit="%", pd_lugre=48.0,
    ...     pd_other=55.0, err_lugre=1.0, err_lugre_min=0.5, err_lugre_max=2.0, err_other=1.0,
    ...     err_other_min=0.9, err_other_max=1.2, adv_lugre=47.0, adv_other=54.0,
    ...     surviving=54 / 47)])
    >>> adv.attrs["plants"] = ("LuGre", "GMS")
    >>> advantage_report(adv).iloc[0].to_dict()  # doctest: +NORMALIZE_WHITESPACE
    {'task': '1 cm step', 'controller': 'new', 'PD': '48.0 → 55.0 %',
     'on LuGre': '1 [0.5–2] %', 'on GMS': '1 [0.9–1.2] %',
     'advantage over PD': '47.0 → 54.0 %', 'surviving': '115 %'}

    The spread is :func:`frictionlib.text.range_text`'s (three significant
    digits, so a small error keeps its digits: "0.0123 [0.00511–0.0984] %");
    the PD and advantage columns keep the unit's decimals, a negative
    advantage (worse than PD) with a true minus sign.
    """
    _, short = adv.attrs.get("plants", ("LuGre", "other"))
    rows = []
    for r in adv.itertuples(index=False):
        d = _digits(r.unit)
        if math.isnan(r.surviving):
            surviving = "— (no advantage on LuGre to keep)"
        else:
            surviving = f"{_num(100 * r.surviving, 0)} %"   # < 0: worse than PD there
        rows.append({"task": r.task, "controller": r.controller,
                     "PD": f"{_num(r.pd_lugre, d)} → {_num(r.pd_other, d)} {r.unit}",
                     "on LuGre": _spread(r.err_lugre, r.err_lugre_min, r.err_lugre_max,
                                         r.unit),
                     f"on {short}": _spread(r.err_other, r.err_other_min, r.err_other_max,
                                            r.unit),
                     "advantage over PD": (f"{_num(r.adv_lugre, d)} → {_num(r.adv_other, d)} "
                                           f"{r.unit}"),
                     "surviving": surviving})
    return pd.DataFrame(rows)


def advantage_sentences(adv: pd.DataFrame) -> list[str]:
    """One sentence per compensating controller and task, with the numbers of ``adv``.

    Examples
    --------
    >>> adv = pd.DataFrame([dict(task="1 cm step", controller="new", unit="%",
    ...     pd_lugre=48.0, pd_other=55.0, err_lugre=1.0, err_other=1.0, adv_lugre=47.0,
    ...     adv_other=54.0, surviving=54 / 47)])
    >>> adv.attrs["plants"] = ("LuGre", "GMS")
    >>> advantage_sentences(adv)[0]  # doctest: +NORMALIZE_WHITESPACE
    '1 cm step, new: PD leaves 48.0 % on LuGre and 55.0 on GMS; the new controller 1.0 and
    1.0, so its advantage goes from 47.0 to 54.0 %: all of it survives (115 %).'
    """
    _, short = adv.attrs.get("plants", ("LuGre", "other"))
    out = []
    for r in adv.itertuples(index=False):
        d = _digits(r.unit)
        who = "the new controller" if r.controller == "new" else f"the {r.controller}"
        head = (f"{r.task}, {r.controller}: PD leaves {_num(r.pd_lugre, d)} {r.unit} on LuGre "
                f"and {_num(r.pd_other, d)} on {short}; {who} {_num(r.err_lugre, d)} and "
                f"{_num(r.err_other, d)}, so its advantage goes from {_num(r.adv_lugre, d)} to "
                f"{_num(r.adv_other, d)} {r.unit}: ")
        if math.isnan(r.surviving):
            tail = "it had no advantage on LuGre to begin with."
        elif r.surviving >= 1.0:
            tail = f"all of it survives ({100 * r.surviving:.0f} %)."
        elif r.surviving > 0.0:
            tail = f"{100 * r.surviving:.0f} % of it survives."
        else:
            tail = f"none survives — it is worse than PD on {short}."
        out.append(head + tail)
    return out
