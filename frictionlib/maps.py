"""Gain maps: regulator metrics over a grid of controller gains (and encoder phases).

A gain map runs one closed loop per grid point (per encoder phase) through
:func:`frictionlib.simulate_batch` — the compiled engine on all cores when numba
is installed, the Python loop otherwise — and tabulates the metrics of
:mod:`frictionlib.metrics`: steady-state error, hunting (late reversals, a
limit cycle once the transient is over), settling time, overshoot and the
fraction of samples in saturation. Where a map is quick enough to recompute it
can follow a widget; the 50 × 50 maps of notebooks 06–07 take seconds with the
compiled engine (``benchmarks/run.py``).

Controllers are built by name through :func:`frictionlib.registry.controller`
(any key or alias of :data:`frictionlib.registry.KINDS`) from the grid's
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

import numpy as np
import pandas as pd

from . import metrics, registry
from .params import LuGre, Sensing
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

__all__ = ["KINDS", "METRICS", "gain_map", "make_controller", "spr_boundary",
           "complex_pole_boundary", "map_grid", "plot_gain_map"]


#: Controller names a map accepts: the keys and aliases of :data:`frictionlib.registry.KINDS`.
KINDS = tuple(registry.KINDS)


#: Metric columns of a map, per run (medians over phases; ``<name>_spread`` = max − min).
METRICS = ("ss_error_m", "abs_ss_error_m", "ss_error_pct", "late_reversals", "limit_cycle_m",
           "settling_time_s", "overshoot_pct", "saturation")


def make_controller(kind, **params):
    """One controller of ``kind`` (a name of :data:`KINDS` or a callable) with ``params``.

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
                         f"({', '.join(KINDS)} or an alias) or a callable "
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


def gain_map(kind, grid, reference=None, *, duration=3.0, sample_rate=5000.0, sensing=None,
             phases=None, fixed=None, friction=None, plant_friction=None, cart=None,
             window=1.0, record_rate=1000.0, block=256, engine="auto", progress=None,
             max_record_bytes=None):
    """Regulator metrics over a grid of controller parameters.

    Parameters
    ----------
    kind : str or callable
        A name of :data:`KINDS` ("pd", "pid", "coal", "dynamic_feedback") or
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
        Ctrl-C or the stop button (within about a second): ``.partial`` is the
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
    record_every = max(1, int(round(sample_rate / record_rate)))
    block = int(block)
    if block < 1:
        raise ValueError(f"gain_map: block = {block} must be >= 1")
    # Size before work: as many runs per block as the memory limit allows (at least one).
    z_size = max(getattr(p, "n_blocks", 1) for p in (friction, plant_friction))
    check_record_size(duration, sample_rate, record_every=record_every, engine="auto",
                      max_record_bytes=max_record_bytes, owner="gain_map", z_size=z_size)
    one = estimate_record_bytes(duration, sample_rate, record_every=record_every,
                                z_size=z_size).bytes
    block = max(1, min(block, int(memory_limit(max_record_bytes)[0] // one)))
    make_controller(kind, **fixed, **dict(zip(names, points[0])))  # fail early on bad kind/args

    scenarios = [(i, j) for i in range(len(points)) for j in range(len(sensings))]
    rows = [[] for _ in points]
    diverged = np.zeros(len(points))
    finished = 0  # scenarios whose metrics are in rows (whole blocks)
    try:
        for b0 in range(0, len(scenarios), block):
            chunk = scenarios[b0:b0 + block]
            controllers = [make_controller(kind, **fixed, **dict(zip(names, points[i])))
                           for i, _ in chunk]
            results = simulate_batch(controllers, reference, duration, sample_rate,
                                     sensing=[sensings[j] for _, j in chunk], friction=friction,
                                     plant_friction=plant_friction, cart=cart,
                                     record_every=record_every, engine=engine, errors="return",
                                     max_record_bytes=max_record_bytes)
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
        done = finished // len(sensings)
        frame = _table(names, points[:done], rows[:done], diverged[:done], phases, sensings)
        frame.attrs.update(interrupted=True, block=block, elapsed_s=time.perf_counter() - start)
        raise SimulationInterrupted(
            f"gain_map was interrupted (Ctrl-C or the stop button) after {done} of "
            f"{len(points)} grid points; their table is this exception's .partial (in a "
            "notebook: import sys; sys.last_value.partial)", frame) from None

    frame = _table(names, points, rows, diverged, phases, sensings)
    frame.attrs.update(kind=kind if isinstance(kind, str) else getattr(kind, "__name__", "make"),
                       grid=names, fixed=fixed, reference=reference, duration=duration,
                       sample_rate=sample_rate, sensing=sensing, phases=tuple(phase_list),
                       window=window, record_every=record_every, block=block,
                       elapsed_s=time.perf_counter() - start)
    return frame


def _table(names, points, rows, diverged, phases, sensings):
    """The map's DataFrame from the metrics of each point's runs."""
    table = {name: [p[k] for p in points] for k, name in enumerate(names)}
    for metric in METRICS:
        values = [np.array([r[metric] for r in runs], dtype=float) for runs in rows]
        values = [v[~np.isnan(v)] for v in values]
        table[metric] = [float(np.median(v)) if len(v) else math.nan for v in values]
        if phases is not None:
            table[metric + "_spread"] = [_spread(v) for v in values]
    table["diverged"] = np.asarray(diverged, dtype=float) / len(sensings)
    return pd.DataFrame(table)


def _spread(values):
    """max − min, 0 where all agree (also all +inf: never reached at any phase), NaN if empty."""
    if not len(values):
        return math.nan
    hi, lo = float(values.max()), float(values.min())
    return 0.0 if hi == lo else hi - lo


# -- the analytic lines drawn on the maps ---------------------------------------------------------

def spr_boundary(friction=None, m=2.0):
    """k2 = σ0 m/σ1 [N·s/m]: G(s) of eq. (6.8) is SPR only above it (C-O-A-L, §6.4.2).

    Examples
    --------
    >>> round(spr_boundary(), 2)
    404.04
    """
    friction = LuGre() if friction is None else friction
    return friction.sigma0 * m / friction.sigma1


def complex_pole_boundary(k1, m=2.0, beta=0.0):
    """k2 [N·s/m] below which m s² + (k2 + β) s + k1 has complex poles: 2√(m k1) − β.

    The PD of §6.3 on the linear model with viscous β (eq. 6.2); for C-O-A-L the
    same line holds with β = 0 when the estimate cancels the friction.

    Examples
    --------
    >>> round(float(complex_pole_boundary(676.0)), 2)
    73.54
    """
    return 2.0 * np.sqrt(m * np.asarray(k1, dtype=float)) - beta


def map_grid(frame, x, y, metric):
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


def plot_gain_map(frame, x, y, metric, ax=None, log=False, cmap="viridis", label=None,
                  logx=False, logy=False):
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
        norm = mcolors.LogNorm(vmin=lo, vmax=max(hi, lo * 10))
        z = np.where(np.isfinite(z) & (z <= 0), lo, z)
    else:
        lo = finite.min() if len(finite) else 0.0
        hi = finite.max() if len(finite) else 1.0
        norm = mcolors.Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    z = np.where(np.isposinf(z), norm.vmax * 10 if log else norm.vmax + abs(norm.vmax) + 1, z)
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
