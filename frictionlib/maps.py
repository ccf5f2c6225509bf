"""Gain maps: regulator metrics over a grid of controller gains (and encoder phases).

A gain map runs one closed loop per grid point (per encoder phase) through
:func:`frictionlib.simulate_batch` — the compiled engine on all cores when numba
is installed, the Python loop otherwise — and tabulates the metrics of
:mod:`frictionlib.metrics`: steady-state error, hunting (late reversals, a
limit cycle once the transient is over), settling time, overshoot and the
fraction of samples in saturation. Where a map is quick enough to recompute it
can follow a widget; the 50 × 50 maps of notebooks 06–07 are 2 500 closed-loop runs each,
on the compiled engine (``benchmarks/notebooks.py`` measures notebook 06's gain-map cell:
``nb06.gain_map`` of ``benchmarks/notebooks.json``).

Controllers are built by name through :func:`frictionlib.registry.controller`
(any key or alias of :data:`frictionlib.registry.CONTROLLER_KINDS`) from the grid's
parameters plus ``fixed`` ones:

- ``"pd"``: ``k1``, ``k2`` [N/m, N·s/m] (or a pole);
- ``"pid"``: ``kp``, ``ki``, ``kd``;
- ``"coal"``: ``k1``, ``k2``, ``k`` (``k`` default 10⁻³ 1/s); gains below the SPR
  line k2 = σ0 m/σ1 build without a warning: a map crosses that line on purpose;
- ``"dynamic_feedback"`` (``"DF"``): ``alpha``, ``beta``, or the pole as ``b``
  for −b ± b i or ``pole_radius`` r for −r/√2 (1 ∓ i) (the thesis's 45° poles),
  with ``gamma``, ``h``, ``l``, ``integrator``, … as keywords.

Or ``kind`` may be any callable ``make(**params) -> controller``.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from . import metrics, registry
from .params import LuGre, Rig, Sensing
from .references import Step
from .simulation import (
    SimulationError,
    SimulationInterrupted,
    check_record_size,
    estimate_record_bytes,
    memory_limit,
    simulate_batch,
)
from .simulation.prepare import _check_reference

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.collections import QuadMesh
    from numpy.typing import ArrayLike

    from .distributions import PlantSample
    from .friction import FrictionModel
    from .params import Cart
    from .references import Reference

__all__ = ["CONTROLLER_KEYS", "METRICS", "gain_map", "make_controller", "spr_boundary",
           "complex_pole_boundary", "map_grid", "plot_gain_map"]


#: The canonical keys of the controllers a map builds by name (with their aliases:
#: :data:`frictionlib.registry.CONTROLLER_KINDS`).
CONTROLLER_KEYS: tuple[str, ...] = tuple(registry.CONTROLLER_KINDS)


#: Metric columns of a map, per run (medians over phases; ``<name>_spread`` = max − min).
METRICS: tuple[str, ...] = ("ss_error_m", "abs_ss_error_m", "ss_error_pct", "late_reversals",
                            "limit_cycle_m", "settling_time_s", "overshoot_pct", "saturation")


def make_controller(kind: str | Callable[..., Any], **params: Any) -> Any:
    """One controller of ``kind`` (a name of :data:`CONTROLLER_KEYS` or a callable) with ``params``.

    Examples
    --------
    >>> make_controller("pd", k1=676.0, k2=47.4)
    PD(k1=676.0, k2=47.4)
    >>> round(make_controller("dynamic_feedback", pole_radius=10 * 2 ** 0.5).alpha, 6)
    -400.0
    """
    if isinstance(kind, str):
        try:
            registry.controller_kind(kind)
        except ValueError as error:
            raise ValueError(f"gain_map: kind = {kind!r}: {error}") from None
        return registry.controller(kind, **params)
    if not callable(kind):
        raise ValueError(f"gain_map: kind = {kind!r}: expected a controller name "
                         f"({', '.join(CONTROLLER_KEYS)} or an alias) or a callable "
                         "make(**params) -> controller")
    return kind(**params)


def _run_metrics(result, window):
    """The metrics of one run (see :data:`METRICS`); never reached → +inf."""
    sse = metrics.steady_state_error(result, window)
    hunt = metrics.hunting(result)
    settling = metrics.settling_time(result)
    return {"ss_error_m": sse["error"], "abs_ss_error_m": abs(sse["error"]),
            "ss_error_pct": sse["percent"], "late_reversals": float(hunt["late_reversals"]),
            "limit_cycle_m": hunt["amplitude"],
            "settling_time_s": math.inf if math.isnan(settling) else settling,
            "overshoot_pct": metrics.overshoot(result),
            "saturation": metrics.saturation_fraction(result)}


def _grid_points(grid):
    if not isinstance(grid, dict) or not grid:
        raise ValueError(f"gain_map: grid = {grid!r}: expected a dict of parameter name → "
                         "sequence of values")
    names = list(grid)
    axes = []
    for name in names:
        values = np.atleast_1d(np.asarray(grid[name], dtype=float))
        if values.ndim != 1 or not len(values) or not np.all(np.isfinite(values)):
            raise ValueError(f"gain_map: grid[{name!r}] must be a non-empty 1-D sequence of "
                             "finite numbers")
        axes.append(values.tolist())
    return names, list(itertools.product(*axes))


def gain_map(kind: str | Callable[..., Any], grid: Mapping[str, ArrayLike],
             reference: Reference | str | None = None, *, duration: float = 3.0,
             sample_rate: float = 5000.0, sensing: Sensing | str | None = None,
             phases: Sequence[float] | None = None, fixed: Mapping[str, Any] | None = None,
             friction: LuGre | None = None, plant_friction: FrictionModel | None = None,
             cart: Cart | None = None, window: float = 1.0, record_rate: float = 1000.0,
             block: int = 256, engine: str = "auto",
             progress: Callable[[int, int], object] | None = None,
             max_record_bytes: float | None = None, rig: Rig | None = None,
             plants: Sequence[PlantSample] | None = None, executor: Any = None,
             chunk_size: int | None = None) -> pd.DataFrame:
    """Regulator metrics over a grid of controller parameters.

    Parameters
    ----------
    kind : str or callable
        A name of :data:`CONTROLLER_KEYS` ("pd", "pid", "coal", "dynamic_feedback") or
        ``make(**params) -> controller``.
    grid : dict
        Parameter name → 1-D sequence of values; the map covers their Cartesian
        product (e.g. ``{"k1": …, "k2": …}`` in N/m and N·s/m).
    reference : object, optional
        The task (default ``Step(0.01)``, the 1 cm step of the thesis's tests).
    duration : float
        Length of each run [s].
    sample_rate : float
        Control rate [Hz].
    sensing : Sensing, optional
        The apparatus (default the thesis's quantised one, 8-bit DAC, raw velocity).
    phases : sequence of float, optional
        Encoder phases in [0, 1): each grid point is run at each phase and the map
        holds the median and the spread (max − min) of every metric. ``None``:
        one run at ``sensing.encoder_phase``.
    fixed : dict, optional
        Further keyword arguments of the controller (e.g. ``{"k": 1e-3}``).
    friction, plant_friction, cart
        As for :func:`frictionlib.simulate` (controller's model, plant's friction).
    window : float
        Steady-state window at the end of each run [s].
    record_rate : float
        Rate [Hz] at which the records are kept for the metrics (every
        round(sample_rate/record_rate)-th sample; the loop runs every sample):
        1 kHz resolves settling times to 1 ms and limit cycles of up to 500 Hz.
    block : int
        Scenarios per :func:`frictionlib.simulate_batch` call (bounds the memory):
        lowered, before any run, to as many as fit in the memory limit
        (:func:`frictionlib.simulation.check_record_size`); ``attrs["block"]``
        says what was used. If not even one run fits, a ValueError gives the
        size, the limit and the ways out (a lower ``record_rate``, a shorter run).
    engine : {"auto", "python", "compiled"}
        As for :func:`frictionlib.simulate`.
    progress : callable, optional
        ``progress(done, total)`` in scenarios, after each block.
    max_record_bytes : float, optional
        Memory one block may take [bytes]; default
        :func:`frictionlib.simulation.memory_limit`.
    rig : Rig, optional
        What the real apparatus adds to the plant (:class:`~frictionlib.params.Rig`).
    plants : sequence of PlantSample, optional
        Plants drawn from a :class:`~frictionlib.distributions.PlantDistribution`: each
        grid point runs on every plant (and every phase); the medians and spreads are over
        all of them. Replaces ``plant_friction`` and ``rig`` (give one or the other).
    executor : dask.distributed.Client, concurrent.futures.Executor or str, optional
        Where each block's runs go, in chunks of ``chunk_size`` scenarios: passed to
        :func:`frictionlib.simulate_batch` (``frictionlib.simulation.distributed``; the same
        map, bit for bit). The metrics are computed here from the records sent back, so a
        block still bounds this process's memory. None (default): this process.
    chunk_size : int, optional
        Scenarios per chunk on the executor (default: see :func:`frictionlib.simulate_batch`).

    Returns
    -------
    pandas.DataFrame
        One row per grid point: the grid's parameters, then per metric of
        :data:`METRICS` — ``ss_error_m`` (mean x − x_d over the final
        ``window`` [m]), ``abs_ss_error_m``, ``ss_error_pct`` (% of the step),
        ``late_reversals`` (error sign changes over the last half after
        arrival: hunting), ``limit_cycle_m`` (the limit cycle's amplitude
        [m], :func:`~frictionlib.metrics.hunting`: half the peak-to-peak error over that
        last half when the error reverses there at least
        ``metrics.LIMIT_CYCLE_REVERSALS`` times, else 0.0 — a slow approach or
        a rest is no oscillation; NaN if the cart never arrived),
        ``settling_time_s`` (5 % band
        [s]; **+inf if never reached**, e.g. when hunting or stuck outside the
        band), ``overshoot_pct``, ``saturation`` (fraction of samples the
        apparatus cannot output) — and ``diverged`` (fraction of the runs at
        that point that raised :class:`~frictionlib.simulation.SimulationError`;
        their metrics are left out; all-diverged points have NaN metrics).
        With ``phases``, each metric is the median over phases and
        ``<metric>_spread`` its max − min. ``attrs`` holds the settings and
        ``elapsed_s``, the wall time.

    Raises
    ------
    frictionlib.simulation.SimulationInterrupted
        Ctrl-C or the stop button (delivered between the compiled kernel's chunks of about
        :data:`~frictionlib.simulation.kernel.CHUNK_SECONDS` of wall time): ``.partial`` is the
        table of the grid points whose runs had all finished (``attrs``
        ``interrupted`` True), in grid order.

    Examples
    --------
    >>> m = gain_map("pd", {"k1": [200.0, 676.0], "k2": [20.0, 47.4]}, duration=1.0,
    ...              sample_rate=1000.0)
    >>> list(m.columns[:4]), len(m)
    (['k1', 'k2', 'ss_error_m', 'abs_ss_error_m'], 4)
    """
    start = time.perf_counter()
    names, points = _grid_points(grid)
    fixed = dict(fixed or {})
    clash = set(fixed) & set(names)
    if clash:
        raise ValueError(f"gain_map: {sorted(clash)} both in grid and in fixed")
    reference = Step(0.01) if reference is None else _check_reference(reference, "gain_map")
    sensing = Sensing.quantised() if sensing is None else sensing
    if not isinstance(sensing, Sensing):
        raise ValueError(f"gain_map: sensing = {sensing!r} is not a Sensing")
    phase_list = [sensing.encoder_phase] if phases is None else [float(p) for p in phases]
    if not phase_list:
        raise ValueError("gain_map: phases is empty")
    sensings = [sensing.replace(encoder_phase=p) for p in phase_list]
    variants: list[tuple[Sensing, PlantSample | None]]  # (encoder phase, drawn plant or None)
    if plants is not None:
        plants = list(plants)
        if not plants:
            raise ValueError("gain_map: plants is empty (draw some with "
                             "PlantDistribution.sample)")
        if plant_friction is not None or rig is not None:
            raise ValueError("gain_map: give plants, or plant_friction and rig, not both")
        variants = [(s, q) for q in plants for s in sensings]
    else:
        variants = [(s, None) for s in sensings]
    record_every = max(1, int(round(sample_rate / record_rate)))
    block = int(block)
    if block < 1:
        raise ValueError(f"gain_map: block = {block} must be >= 1")
    # Size before work: as many runs per block as the memory limit allows (at least one).
    frictions = [friction, plant_friction] + [q.friction for _, q in variants if q is not None]
    z_size = max(getattr(p, "n_blocks", 1) for p in frictions)
    check_record_size(duration, sample_rate, record_every=record_every, engine="auto",
                      max_record_bytes=max_record_bytes, owner="gain_map", z_size=z_size)
    one = estimate_record_bytes(duration, sample_rate, record_every=record_every,
                                z_size=z_size).bytes
    block = max(1, min(block, int(memory_limit(max_record_bytes)[0] // one)))
    make_controller(kind, **fixed, **dict(zip(names, points[0])))  # fail early on bad kind/args

    scenarios = [(i, j) for i in range(len(points)) for j in range(len(variants))]
    rows: list[list[dict[str, float]]] = [[] for _ in points]
    diverged = np.zeros(len(points))
    finished = 0  # scenarios whose metrics are in rows (whole blocks)
    try:
        for b0 in range(0, len(scenarios), block):
            chunk = scenarios[b0:b0 + block]
            controllers = [make_controller(kind, **fixed, **dict(zip(names, points[i])))
                           for i, _ in chunk]
            drawn = [q for _, j in chunk if (q := variants[j][1]) is not None]
            plant_kw = (dict(plant_friction=plant_friction, rig=rig) if plants is None else
                        dict(plant_friction=[q.friction for q in drawn],
                             plant_cart=[q.cart for q in drawn], rig=[q.rig for q in drawn]))
            results = simulate_batch(controllers, reference, duration, sample_rate,
                                     sensing=[variants[j][0] for _, j in chunk],
                                     friction=friction, cart=cart, record_every=record_every,
                                     engine=engine, errors="return",
                                     max_record_bytes=max_record_bytes, executor=executor,
                                     chunk_size=chunk_size, **plant_kw)
            metrics_of_block = [None if isinstance(r, SimulationError) else
                                _run_metrics(r, window) for r in results]
            for (i, _), m in zip(chunk, metrics_of_block):
                if m is None:
                    diverged[i] += 1
                else:
                    rows[i].append(m)
            finished = b0 + len(chunk)
            if progress is not None:
                progress(min(b0 + block, len(scenarios)), len(scenarios))
    except KeyboardInterrupt:
        # Ctrl-C: the grid points whose runs all finished, as the table they make.
        done = finished // len(variants)
        frame = _table(names, points[:done], rows[:done], diverged[:done],
                       phases is not None or plants is not None, len(variants))
        frame.attrs.update(interrupted=True, block=block, elapsed_s=time.perf_counter() - start)
        raise SimulationInterrupted(
            f"gain_map was interrupted (Ctrl-C or the stop button) after {done} of "
            f"{len(points)} grid points; their table is this exception's .partial (in a "
            "notebook: import sys; sys.last_value.partial)", frame) from None

    frame = _table(names, points, rows, diverged, phases is not None or plants is not None,
                   len(variants))
    frame.attrs.update(rig=rig, plants=None if plants is None else len(plants),
                       kind=kind if isinstance(kind, str) else getattr(kind, "__name__", "make"),
                       grid=names, fixed=fixed, reference=reference, duration=duration,
                       sample_rate=sample_rate, sensing=sensing, phases=tuple(phase_list),
                       window=window, record_every=record_every, block=block,
                       elapsed_s=time.perf_counter() - start)
    return frame


def _table(names, points, rows, diverged, spreads, runs_per_point):
    """The map's DataFrame from the metrics of each point's runs (with their spreads)."""
    table = {name: [p[k] for p in points] for k, name in enumerate(names)}
    for metric in METRICS:
        values = [np.array([r[metric] for r in runs], dtype=float) for runs in rows]
        values = [v[~np.isnan(v)] for v in values]
        table[metric] = [float(np.median(v)) if len(v) else math.nan for v in values]
        if spreads:
            table[metric + "_spread"] = [_spread(v) for v in values]
    table["diverged"] = np.asarray(diverged, dtype=float) / runs_per_point
    return pd.DataFrame(table)


def _spread(values):
    """max − min, 0 where all agree (also all +inf: never reached at any phase), NaN if empty."""
    if not len(values):
        return math.nan
    hi, lo = float(values.max()), float(values.min())
    return 0.0 if hi == lo else hi - lo


# -- the analytic lines drawn on the maps ---------------------------------------------------------

def spr_boundary(friction: LuGre | None = None, m: float = 2.0) -> float:
    """k2 = σ0 m/σ1 [N·s/m]: G(s) of eq. (6.8) is SPR only above it (C-O-A-L, §6.4.2).

    Examples
    --------
    >>> round(spr_boundary(), 2)
    404.04
    """
    friction = LuGre() if friction is None else friction
    return friction.sigma0 * m / friction.sigma1


def complex_pole_boundary(k1: ArrayLike, m: float = 2.0, beta: float = 0.0) -> np.ndarray:
    """k2 [N·s/m] below which m s² + (k2 + β) s + k1 has complex poles: 2√(m k1) − β.

    The PD of §6.3 on the linear model with viscous β (eq. 6.2); for C-O-A-L the
    same line holds with β = 0 when the estimate cancels the friction.

    Examples
    --------
    >>> round(float(complex_pole_boundary(676.0)), 2)
    73.54
    """
    return 2.0 * np.sqrt(m * np.asarray(k1, dtype=float)) - beta


def map_grid(frame: pd.DataFrame, x: str, y: str,
             metric: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A :func:`gain_map` metric as a 2-D array over its (x, y) grid.

    Returns
    -------
    xs, ys : ndarray
        The grid values of ``x`` and ``y``, increasing.
    values : ndarray, shape (len(ys), len(xs))
        ``metric`` at (xs[j], ys[i]) in row i, column j (NaN where a point is missing).

    Examples
    --------
    >>> import pandas as pd
    >>> m = pd.DataFrame({"k1": [1.0, 1.0, 2.0, 2.0], "k2": [5.0, 6.0, 5.0, 6.0],
    ...                   "e": [0.1, 0.2, 0.3, 0.4]})
    >>> xs, ys, values = map_grid(m, "k1", "k2", "e")
    >>> xs.tolist(), ys.tolist(), values.tolist()
    ([1.0, 2.0], [5.0, 6.0], [[0.1, 0.3], [0.2, 0.4]])
    """
    table = frame.pivot_table(index=y, columns=x, values=metric, aggfunc="first",
                              dropna=False)
    return table.columns.to_numpy(float), table.index.to_numpy(float), table.to_numpy(float)


#: Axis labels, with their units, of the grid parameters a map may have.
_PARAMETER_LABELS = {"k1": "k1 [N/m]", "k2": "k2 [N·s/m]", "kp": "kp [N/m]",
                    "ki": "ki [N/(m·s)]", "kd": "kd [N·s/m]", "k": "observer k [1/s]",
                    "pole_radius": "pole radius r [1/s]", "b": "b [1/s]",
                    "gamma": "γ [SI units]", "h": "h [SI units]", "l": "l [SI units]"}


def plot_gain_map(frame: pd.DataFrame, x: str, y: str, metric: str, ax: Axes | None = None,
                  log: bool = False, cmap: str = "viridis", label: str | None = None,
                  logx: bool = False, logy: bool = False) -> QuadMesh:
    """Draw ``metric`` of a :func:`gain_map` over the (x, y) grid; returns the mesh.

    +inf values (never reached) are drawn in the colour map's "over" colour
    (white) and NaN (diverged) in grey; ``log`` uses a logarithmic colour scale.
    The axes are labelled with their units; a log axis is
    numbered 1, 2, 5 per decade in plain numbers (mathtext minor labels such as
    3×10² overlapped on a narrow map).
    """
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt

    from .figures import plain_log_ticks

    ax = plt.gca() if ax is None else ax
    xs, ys, z = map_grid(frame, x, y, metric)
    finite = z[np.isfinite(z)]
    cm = plt.get_cmap(cmap).with_extremes(over="white", bad="0.6")
    if log:
        positive = finite[finite > 0]
        lo = positive.min() if len(positive) else 1e-12
        hi = positive.max() if len(positive) else 1.0
        top = max(hi, lo * 10)
        norm: mcolors.Normalize = mcolors.LogNorm(vmin=lo, vmax=top)
        z = np.where(np.isfinite(z) & (z <= 0), lo, z)
    else:
        lo = finite.min() if len(finite) else 0.0
        hi = finite.max() if len(finite) else 1.0
        top = hi if hi > lo else lo + 1.0
        norm = mcolors.Normalize(vmin=lo, vmax=top)
    top = float(top)
    z = np.where(np.isposinf(z), top * 10 if log else top + abs(top) + 1, z)
    mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(z), cmap=cm, norm=norm, shading="nearest")
    ax.figure.colorbar(mesh, ax=ax, label=label or metric, extend="max")
    ax.set_xlabel(_PARAMETER_LABELS.get(x, x))
    ax.set_ylabel(_PARAMETER_LABELS.get(y, y))
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    for axis, on in ((ax.xaxis, logx), (ax.yaxis, logy)):
        if on:
            plain_log_ticks(axis)
    return mesh
