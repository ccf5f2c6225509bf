"""Friction phenomena of thesis ch. 2 and 4, with the simulations of §5.4 (figs. 5.5–5.11).

The experiments behind notebook ``02_friction_phenomena``; each returns plain
data (DataFrames, dicts) and never plots.

- classical static maps and the Stribeck curve: :func:`classical_curves`;
- Dahl versus LuGre: :func:`frictionlib.friction.dahl_model`, :func:`dahl_vs_lugre`;
- presliding displacement (figs. 5.5–5.7): :func:`presliding_force`,
  :func:`presliding_run`, :func:`presliding_virgin_curves`;
- frictional memory (fig. 5.9): :func:`frictional_memory`, :func:`loop_width`;
- stick-slip (figs. 5.10, 5.11): :func:`spring_pull`, :func:`stick_slip_stats`;
- rising static friction: :func:`breakaway_force`, :func:`breakaway_versus_rate`;
- PID hunting (§4.2): :func:`pid_step_run` (the regulator is
  :class:`frictionlib.controllers.PID`; the linear loop's bound on ki is
  :func:`frictionlib.design.pid_routh_limit`);
- the classic benchmark of Canudas de Wit, Olsson, Åström and Lischinsky (IEEE TAC
  40(3), 1995) — the five experiments the thesis's §4.2 retells, run with either
  parameter set: :data:`PARAMETER_SETS`, :data:`CLASSIC`, :func:`classic_runs`,
  :func:`classic_memory`, :func:`hysteresis_width`, :func:`breakaway_trend`;
- Properties 1 and 2 (§4.1) on seeded random inputs: :func:`random_velocity`,
  :func:`check_properties`;
- passivity of the map v → F: :func:`cycle_work`, :func:`pulse_cycle`,
  :func:`sine_cycle`, :func:`passivity_search` (the model's sufficient conditions are
  :func:`frictionlib.friction.passivity_bounds` and
  :func:`frictionlib.friction.dissipation_margin`).

For imposed velocities the bristle equation (4.1) is solved *exactly* for a
piecewise-constant velocity (:func:`frictionlib.friction.bristle_segments`): with v
frozen on a segment, ``z(t) = z_ss + (z0 − z_ss) e^{−p t}``, and the integrals ∫z dt,
∫v z dt and ∫F v dt over the segment have closed forms. A staircase velocity
is a legitimate input, so a work integral computed this way is a property of
the model, not of a quadrature. SI units throughout (m, m/s, s, N, J).

Every measured quantity says what it measures and exposes its threshold as a
parameter with a documented default: the presliding displacement
(:func:`presliding_run`, ``displacement``), the break-away force under a force
ramp (:func:`breakaway_force`: ``definition``, ``slip_velocity``,
``peak_drop``, ``stop_velocity``), the stick-slip break-away force
(:func:`stick_slip_stats`: ``definition``, ``v_threshold``) and the width of a
memory loop (:func:`loop_width`, :func:`hysteresis_width`: ``low``, ``high``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import friction as fr
from .. import metrics
from ..controllers import PID
from ..params import Cart, LuGre, validate_number
from ..plant import DEFAULT_MAX_SUBSTEP, Plant
from ..references import Step
from ..simulation import (
    simulate,
    simulate_imposed_velocity,
    simulate_open_loop,
    simulate_spring_pull,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..simulation import SimulationResult

__all__ = ["classical_curves", "dahl_vs_lugre",
           "presliding_force", "presliding_run", "presliding_virgin_curves",
           "frictional_memory", "loop_width",
           "spring_pull", "stick_slip_stats",
           "breakaway_force", "breakaway_versus_rate",
           "pid_step_run", "random_velocity", "check_properties", "cycle_work", "pulse_cycle",
           "sine_cycle",
           "passivity_search", "THESIS", "CLASSIC", "PARAMETER_SETS", "classic_memory",
           "hysteresis_width", "PRESLIDING_DEFINITIONS", "BREAKAWAY_DEFINITIONS",
           "STICK_SLIP_DEFINITIONS", "breakaway_trend", "classic_runs"]

#: Numbers the thesis states for these experiments (§5.4).
THESIS: dict[str, Any] = dict(
    presliding_force=1.7,            # N, figs. 5.5–5.7
    presliding_displacement=3.2e-5,  # m, "approximately 3.2×10⁻⁵", fig. 5.7
    memory_omegas=(10.0, 25.0),      # rad/s, fig. 5.9
    spring_stiffness=20.0,           # N/m, fig. 5.10
    pull_rate=0.01)                  # m/s, fig. 5.10

#: The settings of the five benchmark experiments of Canudas de Wit, Olsson, Åström and
#: Lischinsky, "A new model for control of systems with friction", IEEE TAC 40(3), 1995
#: (retold in thesis §4.2), to be run with either parameter set.
CLASSIC: dict[str, Any] = dict(
    presliding_fraction=0.95,          # force ramped to ±0.95 F_S
    memory_omegas=(1.0, 10.0, 25.0),   # rad/s, v = 1e-3 (cos ωt + 1.5) m/s
    memory_amplitude=1e-3,             # m/s
    memory_offset=1.5e-3,              # m/s
    breakaway_rates=(0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 50.0, 100.0, 300.0),  # N/s
    spring_stiffness=2.0,              # N/m
    pull_rate=0.1,                     # m/s
    pid_gains=(3.0, 4.0, 6.0),         # Kp [N/m], Ki [N/(m·s)], Kv [N·s/m]
    pid_step=1.0,                      # m (the size of the step is our choice)
    pid_duration=150.0,                # s (the classic cycle's period is ≈ 24 s)
    presliding_ramp=1.0,               # s per F_max of force change
    presliding_hold=0.0,               # s: a triangle, no pauses (see classic_runs)
    spring_duration=25.0)              # s

#: The two parameter sets, each a (friction, cart) pair: the thesis's identified §5.4 values
#: with its 2 kg cart, and the classic set of the 1995 paper with its unit mass.
PARAMETER_SETS: dict[str, tuple[LuGre, Cart]] = {
    "thesis §5.4": (LuGre(), Cart()),
    "classic 1995": (LuGre.canudas1995(), Cart.canudas1995())}

#: The definitions of the presliding displacement (:func:`presliding_run`).
PRESLIDING_DEFINITIONS: dict[str, str] = {
    "cycle_max": "the largest |x| over the whole force cycle",
    "first_ramp": "x at the end of the first ramp up to F_max",
}
#: The definitions of the break-away force under a force ramp (:func:`breakaway_force`).
BREAKAWAY_DEFINITIONS: dict[str, str] = {
    "applied_at_slip": "the applied force when v first exceeds slip_velocity (sliding begins)",
    "applied_at_first_peak": "the applied force when the friction reaches its first peak",
    "first_peak_friction": "the friction force at its first peak (the first maximum after "
                           "which it falls by peak_drop)",
    "peak_friction": "the largest friction force up to the run's stop (v > stop_velocity): "
                     "depends on where the run stops",
}
#: The definitions of the stick-slip break-away force (:func:`stick_slip_stats`).
STICK_SLIP_DEFINITIONS: dict[str, str] = {
    "onset": "the spring force when |v| first exceeds v_threshold in a slip",
    "peak": "the largest spring force of each stick-slip cycle (it keeps rising a little "
            "after the onset, until the cart has caught up)",
}


def _positive(owner, name, value, unit):
    return validate_number(owner, name, value, low=0, low_open=True,
                           allowed=f"{name} must be > 0 {unit}")


def _model(friction):
    friction = LuGre() if friction is None else friction
    if not isinstance(friction, LuGre):
        raise ValueError(f"friction = {friction!r}: expected a LuGre model")
    return friction


# -- classical models ----------------------------------------------------------------------------

def classical_curves(Fc: float = 2.0, Fs: float = 2.15, vs: float = 0.005, delta: float = 2.0,
                     sigma2: float = 4.6, v_max: float = 0.03, n: int = 1201) -> pd.DataFrame:
    """The classical friction maps of ch. 2 and the Stribeck curve (4.3), on a velocity grid.

    Parameters
    ----------
    Fc, Fs : float
        Coulomb and static levels [N], 0 < Fc ≤ Fs.
    vs : float
        Stribeck velocity [m/s].
    delta : float
        Stribeck exponent δ (2 in eq. 4.3).
    sigma2 : float
        Viscous coefficient [N·s/m].
    v_max : float
        The grid spans [−v_max, v_max] [m/s].
    n : int
        Number of grid points (odd, so that v = 0 is on the grid).

    Returns
    -------
    pandas.DataFrame
        Columns ``v`` [m/s], ``coulomb``, ``viscous``, ``coulomb_viscous``,
        ``stribeck`` [N] (the LuGre steady state, eq. 5.2 with ERRATA E1 for δ = 2).
        At v = 0 the static + Coulomb + viscous model is the interval [−Fs, Fs]:
        see :func:`frictionlib.friction.static_coulomb_viscous`.

    Raises
    ------
    ValueError
        For non-physical parameters (Fs < Fc, vs ≤ 0, …): :class:`LuGre` validates them.
    """
    model = LuGre(Fc=Fc, Fs=Fs, vs=vs, delta=delta, sigma2=sigma2)
    v_max = _positive("classical_curves", "v_max", v_max, "m/s")
    if not isinstance(n, int) or n < 3:
        raise ValueError(f"classical_curves: n = {n!r} must be an integer >= 3")
    v = np.linspace(-v_max, v_max, n | 1)
    return pd.DataFrame({"v": v, "coulomb": fr.coulomb(v, model.Fc),
                         "viscous": fr.viscous(v, model.sigma2),
                         "coulomb_viscous": fr.coulomb(v, model.Fc) + fr.viscous(v, model.sigma2),
                         "stribeck": fr.stribeck(v, model.Fc, model.Fs, model.vs, model.sigma2,
                                                 model.delta)})


def dahl_vs_lugre(amplitude: float = 6e-5, omega: float = 2.0, cycles: int = 2,
                  friction: LuGre | None = None, sample_rate: float = 20000.0) -> pd.DataFrame:
    """Dahl and LuGre friction under the same imposed small oscillation x = X sin(ωt).

    Parameters
    ----------
    amplitude : float
        Displacement amplitude X [m] (default 60 µm, about three bristle
        deflections F_S/σ0: beyond presliding, into sliding).
    omega : float
        Angular frequency ω [rad/s].
    cycles : int
        Number of periods.
    friction : LuGre, optional
        The LuGre model (§5.4 default); the Dahl model shares its σ0 and F_C.
    sample_rate : float
        [Hz].

    Returns
    -------
    pandas.DataFrame
        Columns t [s], x [m], v [m/s], F_dahl, F_lugre [N].
    """
    friction = _model(friction)
    amplitude = _positive("dahl_vs_lugre", "amplitude", amplitude, "m")
    omega = _positive("dahl_vs_lugre", "omega", omega, "rad/s")
    duration = cycles * 2 * math.pi / omega
    vel = lambda t: amplitude * omega * np.cos(omega * np.asarray(t, dtype=float))  # noqa: E731
    lugre = simulate_imposed_velocity(vel, duration, sample_rate, friction)
    dahl = simulate_imposed_velocity(vel, duration, sample_rate,
                                     fr.dahl_model(friction.Fc, friction.sigma0))
    t = lugre["t"].to_numpy()
    return pd.DataFrame({"t": t, "x": amplitude * np.sin(omega * t), "v": lugre["v"],
                         "F_dahl": dahl["F"], "F_lugre": lugre["F"]})


# -- presliding (figs. 5.5–5.7) ----------------------------------------------------------------

def presliding_force(F_max: float = 1.7, ramp: float = 1.0,
                     hold: float = 1.0) -> tuple[Callable[[ArrayLike], np.ndarray], float]:
    """The applied force of figs. 5.5–5.7 as a function f(t) [N], and its duration [s].

    Up from 0 to F_max in ``ramp`` s, held for ``hold`` s, down to −F_max in
    2·ramp s, back up to +F_max in 2·ramp s (the same slow rate F_max/ramp
    throughout, "ramped slowly", §5.4), then held for ``hold`` s.

    Returns
    -------
    (callable, float)
        Vectorised f(t) [N] and the total duration [s].
    """
    F_max = _positive("presliding_force", "F_max", F_max, "N")
    ramp = _positive("presliding_force", "ramp", ramp, "s")
    hold = validate_number("presliding_force", "hold", hold, low=0, allowed="hold must be >= 0 s")
    knots_t = np.cumsum([0.0, ramp, hold, 2 * ramp, 2 * ramp, hold])
    knots_f = np.array([0.0, F_max, F_max, -F_max, F_max, F_max])
    return (lambda t: np.interp(t, knots_t, knots_f)), float(knots_t[-1])


def presliding_run(F_max: float = 1.7, ramp: float = 1.0, hold: float = 1.0,
                   friction: LuGre | None = None, cart: Cart | None = None,
                   sample_rate: float = 1000.0, displacement: str = "cycle_max") -> dict[str, Any]:
    """The cart from rest under the slow force cycle of :func:`presliding_force` (figs. 5.5–5.7).

    Open loop with exact sensing and no DAC (the force itself is the input).

    The *presliding displacement* has two readings (:data:`PRESLIDING_DEFINITIONS`):
    ``"cycle_max"``, the largest |x| over the cycle (default: the thesis's wording
    fits it — "the maximum predicted deflection is approximately 3.2×10⁻⁵,
    corresponding to the maximum applied force of approximately 1.7 N", §5.4),
    and ``"first_ramp"``, x at the end of the first ramp up. They differ because
    the cycle does not return the cart to where it was (LuGre's bristles creep).

    Parameters
    ----------
    F_max, ramp, hold : float
        As for :func:`presliding_force` [N, s, s].
    friction : LuGre, optional
    cart : Cart, optional
    sample_rate : float
        [Hz].
    displacement : {"cycle_max", "first_ramp"}
        Which definition ``displacement`` reports.

    Returns
    -------
    dict
        ``data``: DataFrame t [s], F_applied [N], x [m], v [m/s], z [m], F [N]
        (friction); ``x_max`` [m], the largest |x| (thesis: ≈ 3.2·10⁻⁵ m at 1.7 N);
        ``x_first_peak`` [m], x at the end of the first ramp up; ``displacement``
        [m], the one chosen, and ``definition`` (its wording); ``F_s`` [N]
        the model's static level (F_max < F_s: no sliding).

    Examples
    --------
    >>> r = presliding_run(F_max=1.7)
    >>> round(r["x_max"] * 1e6, 1), round(r["x_first_peak"] * 1e6, 1)   # [µm]
    (34.4, 33.1)
    """
    if displacement not in PRESLIDING_DEFINITIONS:
        raise ValueError(f"presliding_run: displacement = {displacement!r}: expected one of "
                         f"{', '.join(map(repr, PRESLIDING_DEFINITIONS))}")
    friction = _model(friction)
    cart = Cart() if cart is None else cart
    force, duration = presliding_force(F_max, ramp, hold)
    K = cart.K
    result = simulate_open_loop(lambda t: float(force(t)) / K, duration, sample_rate,
                                friction=friction, cart=cart)
    d = result.data
    out = pd.DataFrame({"t": d["t"], "F_applied": d["u"] * K, "x": d["x"], "v": d["v"],
                        "z": d["z"], "F": d["F"]})
    i_peak = int(np.argmin(np.abs(out["t"].to_numpy() - ramp)))
    values = {"cycle_max": float(out["x"].abs().max()),
              "first_ramp": float(out["x"].iloc[i_peak])}
    return {"data": out, "x_max": values["cycle_max"], "x_first_peak": values["first_ramp"],
            "displacement": values[displacement],
            "definition": PRESLIDING_DEFINITIONS[displacement], "F_s": friction.Fs}


def presliding_virgin_curves(F_max: float = 1.7, ramp: float = 1.0, friction: LuGre | None = None,
                             cart: Cart | None = None, sample_rate: float = 1000.0) -> pd.DataFrame:
    """Friction versus displacement from zero initial conditions, both directions (fig. 5.6).

    Returns
    -------
    pandas.DataFrame
        Columns direction (+1, −1), F_applied [N], x [m], F [N].
    """
    friction = _model(friction)
    cart = Cart() if cart is None else cart
    F_max = _positive("presliding_virgin_curves", "F_max", F_max, "N")
    ramp = _positive("presliding_virgin_curves", "ramp", ramp, "s")
    frames = []
    for sign in (1.0, -1.0):
        r = simulate_open_loop(lambda t, s=sign: s * F_max * min(t / ramp, 1.0) / cart.K, ramp,
                               sample_rate, friction=friction, cart=cart)
        d = r.data
        frames.append(pd.DataFrame({"direction": int(sign), "F_applied": d["u"] * cart.K,
                                    "x": d["x"], "F": d["F"]}))
    return pd.concat(frames, ignore_index=True)


# -- frictional memory (fig. 5.9) --------------------------------------------------------------

def frictional_memory(omega: float = 10.0, amplitude: float = 0.01, cycles: int = 3,
                      friction: LuGre | None = None, points_per_cycle: int = 4000,
                      offset: float = 0.0, shape: str = "sin") -> pd.DataFrame:
    """Friction under an imposed oscillating velocity (fig. 5.9, after Hess and Soom).

    ``v = offset + A sin(ωt)`` (``shape="sin"``, the thesis's fig. 5.9 input
    with offset 0) or ``v = offset + A cos(ωt)`` (``"cos"``: the 1995 paper's
    v = 10⁻³ (cos ωt + 1.5) m/s is ``amplitude=1e-3, offset=1.5e-3``).

    Parameters
    ----------
    omega : float
        ω [rad/s] (thesis: 10 and 25; 1995 paper: 1, 10 and 25).
    amplitude : float
        A [m/s] (not given in the thesis; default 0.01 m/s = 2 v_s, where the
        bristle rate p(v) = |v|/g(v) ≈ 250–500 1/s is comparable to ω, so the lag shows).
    cycles : int
        Periods simulated; the last one is returned (transients from z(0) = 0 gone).
    friction : LuGre, optional
    points_per_cycle : int
    offset : float
        Mean velocity [m/s].
    shape : {"sin", "cos"}

    Returns
    -------
    pandas.DataFrame
        The last period: t [s] (from its start), v [m/s], z [m], F [N], and
        ``F_ss`` [N], the steady-state curve at the same v.
    """
    friction = _model(friction)
    omega = _positive("frictional_memory", "omega", omega, "rad/s")
    amplitude = _positive("frictional_memory", "amplitude", amplitude, "m/s")
    offset = validate_number("frictional_memory", "offset", offset, allowed="offset in m/s")
    if shape not in ("sin", "cos"):
        raise ValueError(f"frictional_memory: shape = {shape!r}: expected 'sin' or 'cos'")
    if not isinstance(cycles, int) or cycles < 2:
        raise ValueError(f"frictional_memory: cycles = {cycles!r} must be an integer >= 2")
    period = 2 * math.pi / omega
    rate = points_per_cycle / period
    wave = np.sin if shape == "sin" else np.cos
    d = simulate_imposed_velocity(
        lambda t: offset + amplitude * wave(omega * np.asarray(t, float)), cycles * period,
        rate, friction)
    last = d[d["t"] >= (cycles - 1) * period - 0.5 / rate].reset_index(drop=True)
    last["t"] = last["t"] - last["t"].iloc[0]
    last["F_ss"] = fr.steady_state_friction(friction, last["v"].to_numpy())
    return last


def loop_width(frame: pd.DataFrame, low: float = 0.2, high: float = 0.9) -> dict[str, float]:
    """Width of the friction–velocity hysteresis loop of one period of v = A sin ωt.

    On the positive half period v rises (0 → A) and falls (A → 0); at the same
    velocity the two branches give different friction: the friction lags the
    velocity. The width is the largest |F_rising(v) − F_falling(v)| [N] for v in
    [low·A, high·A]; the default excludes |v| < 0.2 A, where the reversal of the
    bristles (z from −g to +g) dominates rather than the lag while sliding.

    Parameters
    ----------
    frame : DataFrame
        One period from :func:`frictional_memory` (columns v, F), starting at v = 0.
    low, high : float
        The velocity band, as fractions of the amplitude, 0 ≤ low ≤ high ≤ 1.

    Returns
    -------
    dict
        ``width`` [N], ``v_at_width`` [m/s] where it occurs, ``amplitude`` [m/s].
    """
    if not 0.0 <= low <= high <= 1.0:
        raise ValueError(f"loop_width: need 0 <= low <= high <= 1, got {low}, {high}")
    v = frame["v"].to_numpy()
    F = frame["F"].to_numpy()
    i_top = int(np.argmax(v))
    after = v[i_top:] <= 0.0
    i_half = i_top + int(np.argmax(after)) if after.any() else len(v) - 1
    A = v[i_top]
    grid = np.linspace(low * A, high * A, 400)
    rise = np.interp(grid, v[:i_top + 1], F[:i_top + 1])
    fall = np.interp(grid, v[i_top:i_half + 1][::-1], F[i_top:i_half + 1][::-1])
    gap = np.abs(rise - fall)
    i = int(np.argmax(gap))
    return {"width": float(gap[i]), "v_at_width": float(grid[i]), "amplitude": float(A)}


def hysteresis_width(frame: pd.DataFrame, low: float = 0.1, high: float = 0.9) -> dict[str, float]:
    """Width of the friction–velocity loop of one period of any oscillating velocity [N].

    The period is split at its lowest and highest velocity into an
    accelerating and a decelerating branch; the width is the largest
    |F_accelerating(v) − F_decelerating(v)| for v in [v_min + low·Δv,
    v_min + high·Δv], Δv = v_max − v_min (the default leaves out the 10 % at
    each turn, where the branches meet). For v = offset + A cos ωt that never
    changes sign (the 1995 paper's memory experiment) there is no bristle
    reversal, and the width is the frictional lag alone.

    Returns
    -------
    dict
        ``width`` [N], ``v_at_width`` [m/s], ``v_min``, ``v_max`` [m/s].

    Examples
    --------
    >>> m = frictional_memory(10.0, amplitude=1e-3, offset=1.5e-3, shape="cos",
    ...                       friction=LuGre.canudas1995())
    >>> round(hysteresis_width(m)["width"], 3)
    0.069
    """
    if not 0.0 <= low <= high <= 1.0:
        raise ValueError(f"hysteresis_width: need 0 <= low <= high <= 1, got {low}, {high}")
    v = frame["v"].to_numpy()
    F = frame["F"].to_numpy()
    i_lo, i_hi = int(np.argmin(v)), int(np.argmax(v))
    v2, F2 = np.concatenate([v, v]), np.concatenate([F, F])   # one period, wrapped
    if i_hi < i_lo:
        i_hi += len(v)
    up_v, up_F = v2[i_lo:i_hi + 1], F2[i_lo:i_hi + 1]
    j_lo = i_lo + len(v) if i_lo < i_hi else i_lo
    down_v, down_F = v2[i_hi:j_lo + 1][::-1], F2[i_hi:j_lo + 1][::-1]
    v_min, v_max = float(v[i_lo % len(v)]), float(v2[i_hi])
    grid = np.linspace(v_min + low * (v_max - v_min), v_min + high * (v_max - v_min), 400)
    gap = np.abs(np.interp(grid, up_v, up_F) - np.interp(grid, down_v, down_F))
    i = int(np.argmax(gap))
    return {"width": float(gap[i]), "v_at_width": float(grid[i]), "v_min": v_min,
            "v_max": v_max}


def classic_memory(friction: LuGre | None = None, omegas: Sequence[float] | None = None,
                   cycles: int = 3, points_per_cycle: int = 4000) -> dict[str, Any]:
    """The 1995 paper's frictional-memory experiment, v = 10⁻³ (cos ωt + 1.5) m/s.

    For each ω of :data:`CLASSIC` (1, 10, 25 rad/s, or ``omegas``): the last
    period of :func:`frictional_memory` and its :func:`hysteresis_width`.

    Returns
    -------
    dict
        ``data``: DataFrame omega [rad/s] + the columns of :func:`frictional_memory`;
        ``widths``: {ω: :func:`hysteresis_width` dict}.
    """
    friction = _model(friction)
    omegas = CLASSIC["memory_omegas"] if omegas is None else tuple(omegas)
    frames, widths = [], {}
    for omega in omegas:
        m = frictional_memory(omega, CLASSIC["memory_amplitude"], cycles, friction,
                              points_per_cycle, offset=CLASSIC["memory_offset"], shape="cos")
        widths[omega] = hysteresis_width(m)
        frames.append(m.assign(omega=omega))
    return {"data": pd.concat(frames, ignore_index=True), "widths": widths}


def breakaway_trend(table: pd.DataFrame, column: str = "applied_at_slip", low: float = 0.1,
                    high: float = 30.0) -> dict[str, Any]:
    """Whether a break-away definition falls or rises with the force rate over [low, high] N/s.

    Returns
    -------
    dict
        ``trend``: "decreases" (every step down), "rises" (every step up) or "is not
        monotone"; ``first``, ``last`` [N] at the ends of the range; ``rates`` used.

    Examples
    --------
    >>> t = pd.DataFrame({"rate": [1.0, 10.0, 30.0], "applied_at_slip": [1.5, 1.3, 1.1]})
    >>> breakaway_trend(t)["trend"]
    'decreases'
    """
    if column not in table or "rate" not in table:
        raise ValueError(f"breakaway_trend: the table has no {column!r} or 'rate' column")
    t = table[(table["rate"] >= low) & (table["rate"] <= high)].sort_values("rate")
    if len(t) < 2:
        raise ValueError(f"breakaway_trend: fewer than two rates in [{low}, {high}] N/s")
    steps = np.diff(t[column].to_numpy())
    trend = ("decreases" if np.all(steps < 0) else "rises" if np.all(steps > 0)
             else "is not monotone")
    return {"trend": trend, "first": float(t[column].iloc[0]), "last": float(t[column].iloc[-1]),
            "rates": (float(t["rate"].iloc[0]), float(t["rate"].iloc[-1]))}


def classic_runs(friction: LuGre | None = None, cart: Cart | None = None,
                 settings: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The five experiments of the 1995 benchmark (:data:`CLASSIC`) for one parameter set.

    Parameters
    ----------
    friction, cart : LuGre, Cart
        A parameter set (:data:`PARAMETER_SETS`; default the thesis's).
    settings : dict, optional
        Overrides of :data:`CLASSIC`.

    Returns
    -------
    dict
        ``presliding``: :func:`presliding_run` with the force ramped to ±0.95 F_S
        (a triangle of ``presliding_ramp`` s per F_max, no pauses) and ``held``:
        the same with a 1 s hold at each extreme, where the classic set creeps
        into sliding (F_C < 0.95 F_S: LuGre has a steady creep speed there);
        ``memory``: :func:`classic_memory`; ``breakaway``:
        :func:`breakaway_versus_rate` over ``breakaway_rates``; ``spring`` and
        ``stick_slip``: :func:`spring_pull` (k = 2 N/m, 0.1 m/s) and its
        :func:`stick_slip_stats`; ``pid`` and ``hunting``: :func:`pid_step_run`
        with Kp = 3, Ki = 4, Kv = 6 and its :func:`frictionlib.metrics.hunting`;
        ``reversal_times`` [s], when the error e = x − x_d changes sign (equal
        intervals: a limit cycle; growing ones: hunting that slows down).
    """
    friction = _model(friction)
    cart = Cart() if cart is None else cart
    c = {**CLASSIC, **(settings or {})}
    F_max = c["presliding_fraction"] * friction.Fs
    out = {"presliding": presliding_run(F_max, c["presliding_ramp"], c["presliding_hold"],
                                        friction, cart),
           "held": presliding_run(F_max, c["presliding_ramp"], 1.0, friction, cart),
           "memory": classic_memory(friction, c["memory_omegas"]),
           "breakaway": breakaway_versus_rate(c["breakaway_rates"], friction=friction,
                                              cart=cart)}
    out["spring"] = spring_pull(c["spring_stiffness"], c["pull_rate"], c["spring_duration"],
                                friction=friction, cart=cart)
    out["stick_slip"] = stick_slip_stats(out["spring"])
    kp, ki, kd = c["pid_gains"]
    out["pid"] = pid_step_run(kp, ki, kd, step=c["pid_step"], duration=c["pid_duration"],
                              friction=friction, cart=cart)
    out["hunting"] = metrics.hunting(out["pid"])
    d = out["pid"].data
    e = (d["x"] - d["x_d"]).to_numpy()
    out["reversal_times"] = d["t"].to_numpy()[1:][np.diff(np.sign(e)) != 0]
    return out


# -- stick-slip (figs. 5.10, 5.11) ------------------------------------------------------------

def spring_pull(stiffness: float = 20.0, pull_rate: float = 0.01, duration: float | None = None,
                slips: int = 6, friction: LuGre | None = None, sample_rate: float = 200.0,
                max_substep: float = 5e-4, cart: Cart | None = None) -> SimulationResult:
    """The cart pulled through a spring whose end moves at a constant rate (fig. 5.10).

    Wraps :func:`frictionlib.simulation.simulate_spring_pull`. Without a
    ``duration``, it is chosen for about ``slips`` slips: the first break-away
    comes when k·ẏ·t reaches F_S, then each cycle needs the spring force to climb
    back by roughly 0.5 N (k·ẏ times the 2.3 s period at the thesis's settings).

    Parameters
    ----------
    stiffness : float
        k [N/m] (thesis: 20).
    pull_rate : float
        ẏ [m/s], > 0 (thesis: 0.01).
    duration : float, optional
        [s].
    slips : int
        Used only to choose the duration.
    friction : LuGre, optional
    sample_rate : float
        Output rate [Hz].
    max_substep : float
        Integrator sub-step [s]. 0.5 ms reproduces the 0.1 ms run's break-away
        forces to 1 mN and slip times to 0.02 s (``tests/test_studies_phenomena.py``).
    cart : Cart, optional
        The mass (default the thesis's 2 kg; :meth:`Cart.canudas1995` for the classic 1 kg).

    Returns
    -------
    pandas.DataFrame
        As :func:`simulate_spring_pull`: t, x, v, z, F, y, spring_force.
    """
    friction = _model(friction)
    stiffness = _positive("spring_pull", "stiffness", stiffness, "N/m")
    pull_rate = _positive("spring_pull", "pull_rate", pull_rate, "m/s")
    if duration is None:
        force_rate = stiffness * pull_rate
        duration = (friction.Fs + 0.5 * (slips - 0.5)) / force_rate
    return simulate_spring_pull(stiffness, pull_rate, duration, sample_rate, friction,
                                cart=cart, max_substep=max_substep)


def stick_slip_stats(frame: pd.DataFrame, v_threshold: float = 1e-3,
                     definition: str = "onset") -> dict[str, Any]:
    """Stick phases and break-away forces of a spring-pull run.

    A *stick phase* is a maximal interval with |v| < ``v_threshold`` [m/s]
    (the cart creeps in presliding, ≪ 1 mm/s); a *slip* starts when |v| rises
    above it. Two break-away forces per slip (:data:`STICK_SLIP_DEFINITIONS`):

    - ``"onset"`` (default): the spring force at the start of each slip. It
      depends on the threshold: at the thesis's settings (k = 20 N/m, 0.01 m/s)
      2.17 N with 1 mm/s, 2.11 N with 0.1 mm/s (presliding creep reaches 0.1 mm/s
      before the slip proper). The thesis's wording fits this one: "the force
      applied by the spring increases linearly with time until it exceeds the
      break-away force and the mass slides" (ch. 2);
    - ``"peak"``: the largest spring force of each cycle (from one onset to the
      next), 2.20 N there: the spring keeps stretching until the accelerating cart
      has caught up. It does not depend on the threshold.

    Parameters
    ----------
    frame : DataFrame
        A :func:`spring_pull` run (t, v, spring_force).
    v_threshold : float
        [m/s], > 0.
    definition : {"onset", "peak"}
        Which force ``breakaway`` and ``breakaway_mean`` report.

    Returns
    -------
    dict
        ``stick_phases`` (int), ``slips`` (int), ``onset_force`` and
        ``peak_force`` (arrays [N], one per slip), ``breakaway`` (the chosen one)
        and ``breakaway_mean`` [N] (NaN without slip), ``definition`` (its
        wording), ``slip_times`` (array [s]), ``period`` [s] (mean time between
        slips, NaN with fewer than two), ``v_max`` [m/s].

    Examples
    --------
    >>> run = spring_pull(duration=12.0)
    >>> [round(float(stick_slip_stats(run, th)["breakaway"][0]), 2) for th in (1e-3, 1e-4)]
    [2.17, 2.11]
    >>> round(float(stick_slip_stats(run, definition="peak")["breakaway"][0]), 2)
    2.2
    """
    v_threshold = _positive("stick_slip_stats", "v_threshold", v_threshold, "m/s")
    if definition not in STICK_SLIP_DEFINITIONS:
        raise ValueError(f"stick_slip_stats: definition = {definition!r}: expected one of "
                         f"{', '.join(map(repr, STICK_SLIP_DEFINITIONS))}")
    v = frame["v"].to_numpy()
    t = frame["t"].to_numpy()
    moving = np.abs(v) >= v_threshold
    onsets = np.flatnonzero(moving[1:] & ~moving[:-1]) + 1
    stuck = ~moving
    stick_phases = int(np.count_nonzero(stuck[1:] & ~stuck[:-1]) + (1 if stuck[0] else 0))
    spring = frame["spring_force"].to_numpy()
    onset_force = spring[onsets]
    ends = list(onsets[1:]) + [len(spring)]
    peak_force = np.array([spring[a:b].max() for a, b in zip(onsets, ends)], dtype=float)
    force = onset_force if definition == "onset" else peak_force
    times = t[onsets]
    return {"stick_phases": stick_phases, "slips": int(len(onsets)), "onset_force": onset_force,
            "peak_force": peak_force, "breakaway": force,
            "breakaway_mean": float(force.mean()) if len(force) else float("nan"),
            "definition": STICK_SLIP_DEFINITIONS[definition], "slip_times": times,
            "period": float(np.diff(times).mean()) if len(times) > 1 else float("nan"),
            "v_max": float(np.abs(v).max())}


# -- rising static friction ------------------------------------------------------------------

def breakaway_force(force_rate: float, preload: float = 0.0, friction: LuGre | None = None,
                    cart: Cart | None = None, stop_velocity: float = 0.02,
                    slip_velocity: float | None = None, peak_drop: float = 1e-3,
                    definition: str = "applied_at_slip") -> dict[str, Any]:
    """Break-away under a force ramp f = preload + r·t applied to the cart at rest.

    The cart starts at rest in equilibrium with the preload (z = preload/σ0).
    "Break-away force" needs a definition; four are measured
    (:data:`BREAKAWAY_DEFINITIONS`):

    - ``applied_at_slip`` [N] (default): the applied force when v first
      exceeds ``slip_velocity`` (default the model's v_s): sliding, not
      presliding. The thesis's wording fits this one — "the asperity junctions
      will deflect until the applied force exceeds the break-away force and
      sliding begins" (ch. 2). It is meaningful only while presliding speeds,
      about r/σ0, stay well below the threshold (r ≪ σ0 v_s: 100 N/s for the
      classic set, 500 N/s for the thesis's);
    - ``first_peak_friction`` [N]: the friction force F = σ0 z + σ1 ż + σ2 v at
      its first peak — the first maximum after which F falls by ``peak_drop``
      [N] (friction stops following the applied force and drops towards the
      sliding level); NaN if it never falls that much before the stop;
    - ``applied_at_first_peak`` [N]: the applied force at that instant;
    - ``peak_friction`` [N] (and ``applied_at_peak``): the largest friction up
      to the run's stop. It depends on ``stop_velocity``: where σ2 v grows
      faster than the Stribeck drop, raising the stop raises it.

    Parameters
    ----------
    force_rate : float
        r [N/s], > 0.
    preload : float
        Initial applied force [N], 0 ≤ preload < F_S (a shortcut for slow
        rates; from rest and from a preload the results agree for r ≤ 10 N/s, see tests).
    friction : LuGre, optional
    cart : Cart, optional
    stop_velocity : float
        The run stops once v exceeds this [m/s] (well into sliding).
    slip_velocity : float, optional
        Threshold of ``applied_at_slip`` [m/s], < stop_velocity (default v_s).
    peak_drop : float
        Fall [N] that marks the first peak, > 0.
    definition : str
        Which of the four ``breakaway`` reports.

    Returns
    -------
    dict
        The forces above [N], ``breakaway`` [N] (the chosen one), ``definition``
        (its wording), ``rate`` [N/s], ``slip_velocity`` [m/s] and ``time`` [s]
        of the stop.

    Examples
    --------
    >>> r = breakaway_force(10.0)                                  # thesis set, 10 N/s
    >>> round(r["applied_at_slip"], 3), round(r["first_peak_friction"], 3)
    (2.495, 2.124)
    >>> c = breakaway_force(10.0, friction=LuGre.canudas1995(), cart=Cart.canudas1995())
    >>> round(c["breakaway"], 3)                                   # classic set
    1.305
    """
    owner = "breakaway_force"
    if definition not in BREAKAWAY_DEFINITIONS:
        raise ValueError(f"{owner}: definition = {definition!r}: expected one of "
                         f"{', '.join(map(repr, BREAKAWAY_DEFINITIONS))}")
    friction = _model(friction)
    cart = Cart() if cart is None else cart
    rate = _positive(owner, "force_rate", force_rate, "N/s")
    preload = validate_number(owner, "preload", preload, low=0, high=friction.Fs,
                              high_open=True, allowed=f"preload must be in [0, F_S = "
                                                      f"{friction.Fs} N)")
    stop_velocity = _positive(owner, "stop_velocity", stop_velocity, "m/s")
    slip_velocity = friction.vs if slip_velocity is None else slip_velocity
    slip_velocity = validate_number(owner, "slip_velocity", slip_velocity, low=0,
                                    high=stop_velocity, low_open=True,
                                    allowed=f"slip_velocity must lie in (0, stop_velocity = "
                                            f"{stop_velocity} m/s]")
    peak_drop = _positive(owner, "peak_drop", peak_drop, "N")
    dt = min(1e-3, 0.01 / rate)           # the force changes by ≤ 10 mN per sample
    plant = Plant(friction, cart, min(DEFAULT_MAX_SUBSTEP, 0.1 * dt))
    x = v = 0.0
    z = preload / friction.sigma0
    t, peak, at_peak, at_slip = 0.0, -math.inf, math.nan, math.nan
    first, at_first = math.nan, math.nan
    t_limit = 10.0 * (friction.Fs + 1.0) / rate + 1.0
    while v <= stop_velocity:
        if t > t_limit:
            raise RuntimeError(f"breakaway_force: no sliding after {t:.3g} s at {rate} N/s")
        f = preload + rate * (t + 0.5 * dt)
        x, v, z = plant.step(x, v, z, f, dt)
        t += dt
        F = plant.friction_force(v, z)
        if F > peak:
            peak, at_peak = F, f
        elif math.isnan(first) and F < peak - peak_drop:
            first, at_first = peak, at_peak
        if math.isnan(at_slip) and v > slip_velocity:
            at_slip = f
    out = {"rate": rate, "applied_at_slip": at_slip, "first_peak_friction": first,
           "applied_at_first_peak": at_first, "peak_friction": peak, "applied_at_peak": at_peak,
           "time": t, "slip_velocity": slip_velocity}
    out["breakaway"] = out[definition]
    out["definition"] = BREAKAWAY_DEFINITIONS[definition]
    return out


def breakaway_versus_rate(rates: Sequence[float] = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0),
                          preload: float = 0.0, friction: LuGre | None = None,
                          cart: Cart | None = None, **definition: Any) -> pd.DataFrame:
    """:func:`breakaway_force` for each force rate [N/s]; a DataFrame, one row per rate.

    ``definition`` passes ``stop_velocity``, ``slip_velocity``, ``peak_drop``
    and ``definition`` on (the ``definition`` column then holds its wording).
    """
    return pd.DataFrame([breakaway_force(r, preload, friction, cart, **definition)
                         for r in rates])


# -- PID hunting (§4.2) ----------------------------------------------------------------------

def pid_step_run(kp: float = 64.0, ki: float = 400.0, kd: float = 11.4, step: float = 0.01,
                 duration: float = 30.0, sample_rate: float = 500.0, friction: LuGre | None = None,
                 max_substep: float = 5e-4, cart: Cart | None = None) -> SimulationResult:
    """A PID regulator moving the cart by ``step`` [m] with LuGre friction (§4.2 hunting).

    Ideal sensing (exact x and v, no DAC), so any limit cycle is due to the
    friction. The default gains are the PD of poles −4 ± 4i (eq. 6.2:
    kp = 64 N/m, kd = 11.4 N·s/m) with ki = 400 N/(m·s), below the linear
    stability limit (kd + σ2) kp / m = 512.

    ``max_substep`` 0.5 ms: the hunting metrics agree with the 0.1 ms run to
    1 % (``tests/test_studies_phenomena.py``). ``cart``: the mass and the force
    constant (default the thesis's; :meth:`Cart.canudas1995` for the 1995 paper's
    Kp = 3, Ki = 4, Kv = 6 on a unit mass, :data:`CLASSIC`).

    Returns
    -------
    SimulationResult
    """
    return simulate(PID(kp, ki, kd), Step(step), duration, sample_rate, friction=friction,
                    cart=cart, max_substep=max_substep)


# -- exact solution for piecewise-constant velocity ------------------------------------------

# -- Properties 1 and 2 (§4.1) ---------------------------------------------------------------

def random_velocity(seed: int, terms: int = 4, v_max: float = 0.05,
                    omega_range: tuple[float, float] = (0.5, 60.0)
                    ) -> Callable[[ArrayLike], np.ndarray]:
    """A seeded random velocity signal: a sum of sines with |v| ≤ v_max [m/s].

    Returns a vectorised callable v(t) [m/s].
    """
    v_max = _positive("random_velocity", "v_max", v_max, "m/s")
    rng = np.random.default_rng(seed)
    amps = rng.uniform(-1.0, 1.0, terms)
    amps *= v_max / np.sum(np.abs(amps))
    omegas = rng.uniform(*omega_range, terms)
    phases = rng.uniform(0.0, 2 * math.pi, terms)

    def velocity(t):
        t = np.asarray(t, dtype=float)[..., None]
        return np.sum(amps * np.sin(omegas * t + phases), axis=-1)

    return velocity


def check_properties(n_inputs: int = 20, seed: int = 0, duration: float = 1.0,
                     sample_rate: float = 20000.0, v_max: float = 0.05,
                     friction: LuGre | None = None) -> pd.DataFrame:
    """Properties 1 and 2 of §4.1 on seeded random velocity inputs, solved exactly.

    Each input is :func:`random_velocity` (seed + i), held piecewise constant
    at its midpoint values on segments of 1/sample_rate s, with a random z(0)
    with |z(0)| ≤ F_S/σ0. Property 1: max |z(t)| ≤ F_S/σ0. Property 2:
    ``∫₀ᵗ v z dτ − (V(t) − V(0)) ≥ 0`` with V = z²/2, at every segment end
    (the left side equals ∫ p z² dτ).

    Returns
    -------
    pandas.DataFrame
        One row per input: ``seed``, ``z0`` [m], ``z_max`` [m], ``bound`` [m],
        ``property1`` (bool), ``min_gap`` [m²·s] (the smallest value of the
        Property-2 difference over t), ``property2`` (bool: min_gap ≥ −1e-24,
        rounding of z² ≈ 5·10⁻¹⁰ m² over 10⁴ segments).
    """
    friction = _model(friction)
    rng = np.random.default_rng(seed)
    n = int(round(duration * sample_rate))
    h = 1.0 / sample_rate
    t_mid = (np.arange(n) + 0.5) * h
    bound = friction.z_max
    rows = []
    for i in range(n_inputs):
        v = random_velocity(seed + i, v_max=v_max)(t_mid)
        z0 = float(rng.uniform(-1.0, 1.0)) * bound
        seg = fr.bristle_segments(v, h, z0, friction)
        z = seg["z"]
        supply = np.concatenate([[0.0], np.cumsum(v * seg["int_z"])])
        gap = supply - 0.5 * (z ** 2 - z0 ** 2)
        z_max = float(np.abs(z).max())
        rows.append({"seed": seed + i, "z0": z0, "z_max": z_max, "bound": bound,
                     "property1": z_max <= bound * (1 + 1e-12), "min_gap": float(gap.min()),
                     "property2": bool(gap.min() >= -1e-24)})
    return pd.DataFrame(rows)


# -- passivity of v → F ------------------------------------------------------------------------

def cycle_work(v: ArrayLike, h: ArrayLike, cycles: int = 6, friction: LuGre | None = None,
               z0: float = 0.0) -> np.ndarray:
    """∮ F v dt [J] over each repetition of one period of a piecewise-constant velocity.

    Parameters
    ----------
    v, h : array_like
        One period: velocities [m/s] and durations [s] of its segments.
    cycles : int
        Repetitions (the last ones are the periodic steady state).

    Returns
    -------
    ndarray
        The work per cycle [J]; negative means friction did net positive work
        on the body over that cycle (∮F v dt < 0: the map is then not passive).
    """
    friction = _model(friction)
    v = np.asarray(v, dtype=float).ravel()
    h = np.broadcast_to(np.asarray(h, dtype=float), v.shape)
    seg = fr.bristle_segments(np.tile(v, cycles), np.tile(h, cycles), z0, friction)
    return seg["work"].reshape(cycles, len(v)).sum(axis=1)


def pulse_cycle(v_low: float, t_low: float, v_high: float, t_high: float, ramp: float = 0.0,
                ramp_steps: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """One period of a two-level velocity wave: creep at v_low, a short burst at v_high.

    Optionally with linear ramps of ``ramp`` [s] between the levels (as
    ``ramp_steps`` constant segments). Returns (v [m/s], h [s]) arrays.
    """
    for name, value in (("t_low", t_low), ("t_high", t_high)):
        _positive("pulse_cycle", name, value, "s")
    ramp = validate_number("pulse_cycle", "ramp", ramp, low=0, allowed="ramp must be >= 0 s")
    v, h = [v_low], [t_low]
    if ramp > 0:
        s = (np.arange(ramp_steps) + 0.5) / ramp_steps
        v += list(v_low + (v_high - v_low) * s)
        h += [ramp / ramp_steps] * ramp_steps
    v.append(v_high)
    h.append(t_high)
    if ramp > 0:
        v += list(v_high + (v_low - v_high) * s)
        h += [ramp / ramp_steps] * ramp_steps
    return np.array(v, dtype=float), np.array(h, dtype=float)


def sine_cycle(amplitude: float, omega: float, offset: float = 0.0,
               segments: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """One period of v = offset + A sin(ωt), as ``segments`` midpoint-held segments."""
    amplitude = validate_number("sine_cycle", "amplitude", amplitude, allowed="m/s")
    omega = _positive("sine_cycle", "omega", omega, "rad/s")
    h = 2 * math.pi / omega / segments
    t = (np.arange(segments) + 0.5) * h
    return offset + amplitude * np.sin(omega * t), np.full(segments, h)


def passivity_search(friction: LuGre | None = None,
                     amplitudes: Sequence[float] = (2e-4, 1e-3, 3e-3, 1e-2, 3e-2),
                     omegas: Sequence[float] = (1.0, 10.0, 100.0, 1000.0, 1e4),
                     offsets: Sequence[float] = (0.0, 1.0),
                     bursts: Sequence[float] = (0.1, 0.3, 0.5, 1.0, 2.0),
                     burst_lengths: Sequence[float] = (1.0, 2.0, 3.0), creep: float = 1e-4,
                     creep_time: float = 0.5, cycles: int = 6) -> pd.DataFrame:
    """Search periodic velocity inputs for the most negative ∮F v dt per cycle (steady state).

    Two families, both solved exactly (:func:`cycle_work`):

    - ``"sine"``: v = b·A + A sin(ωt) for each amplitude A [m/s], ω [rad/s]
      and offset factor b (0: through zero; 1: one-sided, 0 ≤ v ≤ 2A) — small
      amplitudes near zero velocity;
    - ``"pulse"``: creep at ``creep`` [m/s] for ``creep_time`` [s] (bristles load
      to ≈ F_S/σ0), then a burst at V [m/s] for n·(F_C/σ0)/V seconds, i.e.
      n bristle lengths of travel, for V in ``bursts`` and n in ``burst_lengths``.

    Returns
    -------
    pandas.DataFrame
        One row per input: family, amplitude or burst velocity ``v_peak``
        [m/s], ``omega`` [rad/s] or ``burst_time`` [s], ``offset``, ``work``
        [J] (last cycle), ``change`` [J] (last minus previous cycle: the
        transient left), sorted by work (most negative first).
    """
    friction = _model(friction)
    rows = []
    for A in amplitudes:
        for w in omegas:
            for b in offsets:
                v, h = sine_cycle(A, w, b * A)
                work = cycle_work(v, h, cycles, friction)
                rows.append({"family": "sine", "v_peak": A * (1 + b), "omega": w,
                             "burst_time": np.nan, "offset": b * A, "work": work[-1],
                             "change": work[-1] - work[-2]})
    g_c = friction.Fc / friction.sigma0
    for V in bursts:
        for n in burst_lengths:
            t_high = n * g_c / V
            v, h = pulse_cycle(creep, creep_time, V, t_high)
            work = cycle_work(v, h, cycles, friction)
            rows.append({"family": "pulse", "v_peak": V, "omega": np.nan, "burst_time": t_high,
                         "offset": creep, "work": work[-1], "change": work[-1] - work[-2]})
    return pd.DataFrame(rows).sort_values("work", ignore_index=True)
