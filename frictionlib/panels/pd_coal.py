"""Panels of notebook 06 (the PD baseline and C-O-A-L, thesis ch. 6).

- :func:`pd_panel`: PD step response for a chosen pole −b1 ± b2 i and step
  size (figs. 6.1–6.5), with the control voltage;
- :func:`spr_panel`: the Nyquist plot of G(iω) and the admissible (k1, k2)
  region of Theorem 6.2 for chosen gains (no simulation);
- :func:`coal_panel`: C-O-A-L step response for chosen k1, k2, k, step and
  sensing (figs. 6.16–6.22), with the control voltage;
- :func:`coal_map_panel`: a live C-O-A-L gain map over (k1, k2) for a chosen
  observer gain k and encoder phase (the coarse, live version of §4's map).
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm

from .. import design, maps, text
from ..design import pd_gains_from_poles
from ..references import Step
from ..studies import maps_notebooks as map_study
from ..studies import pd_coal as study
from ..thesis import APPARATUS
from ..widgets import PAGE_WIDTH_IN, LivePlot, choice, float_slider, panel
from ._controls import POLE_LABELS, PanelPair, exact_log_slider

__all__ = ["pd_panel", "spr_panel", "coal_panel", "coal_map_panel", "PD_DEFAULTS",
           "SPR_DEFAULTS", "COAL_DEFAULTS", "COAL_MAP_DEFAULTS", "COAL_MAP_CELLS",
           "COAL_MAP_KEPT"]

#: Defaults of :func:`pd_panel`: fig. 6.1 (poles −4 ± 4i, 10 cm).
PD_DEFAULTS = dict(b1=4.0, b2=4.0, step=0.1)
#: Defaults of :func:`spr_panel`: the thesis's gains k1 = 350, k2 = 450.
SPR_DEFAULTS = dict(k1=350.0, k2=450.0)
#: Defaults of :func:`coal_panel`: fig. 6.16 (k1 = 350, k2 = 450, k = 0.001, 10 cm, quantised).
COAL_DEFAULTS = dict(k1=350.0, k2=450.0, k=1e-3, step="10 cm", sensing="quantised")
_STEPS = {"10 cm": 0.1, "1 cm": 0.01}
#: Defaults of :func:`coal_map_panel`: the thesis's observer gain, encoder phase 0.
COAL_MAP_DEFAULTS = dict(k=1e-3, phase=0.0)
#: Cells per axis of the live map: 8 × 8 = 64 runs of 3 s at 3 kHz (the 16 × 16 map of §4
#: over two phases takes seconds, too slow to follow a slider); its first, coarse pass is
#: 16 of them (benchmarks/latency.py measures the panel in the browser).
COAL_MAP_CELLS = 8
#: Maps the live panel keeps, by (k, phase): a setting seen again is drawn at once.
COAL_MAP_KEPT = 32
#: Gain ranges of the live map, those of §4's map (maps_notebooks.coal_map) [N/m, N·s/m].
_COAL_MAP_K1, _COAL_MAP_K2 = (50.0, 1000.0), (10.0, 1000.0)


def _poles_text(poles):
    """Roots of m s² + k2 s + k1 as a reader writes them: "−224, −0.781" or "−112 ± 90.1i"."""
    poles = np.asarray(poles)
    if np.any(np.abs(np.imag(poles)) > 0):
        p = poles[np.argmax(np.imag(poles))]
        return f"{text.fmt_number(p.real, '.4g')} ± {text.fmt_number(abs(p.imag), '.4g')}i"
    return ", ".join(text.fmt_number(float(np.real(p)), ".4g") for p in poles)


def _voltage_axes(plot, ax, u_max=24.0):
    plot.axes[ax].axhline(u_max, color="k", ls=":", lw=0.8)
    plot.axes[ax].axhline(-u_max, color="k", ls=":", lw=0.8)


def pd_panel(duration: float = 5.0) -> PanelPair:
    """Widget: PD step response at 250 Hz (ideal sensing) for a pole and a step size.

    Controls: b1 [1/s] (1 … 30) and b2 [1/s] (0 … 30) of the poles −b1 ± b2 i
    (the sign convention of notebook 07's panel too), step [m] (0.005 … 0.2).

    Returns
    -------
    (box, update)
        ``update(b1, b2, step)`` runs the PD, redraws and returns dict
        ``k1``, ``k2``, ``error_pct`` (signed, % of step), ``band_low_pct``,
        ``band_high_pct`` (:func:`frictionlib.design.static_error_band`),
        ``saturation``.
    """
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.0), sharex=True)
    plot.add_line("x_d", 0, color="k", ls=":", label="x_d")
    plot.add_line("x", 0, color="C0", label="cart x")
    plot.add_line("u", 1, color="C1", lw=0.8, label="u (applied)")
    plot.label(0, None, "position [cm]", "PD step response (cf. thesis figs. 6.1–6.4)")
    plot.label(1, "time t [s]", "voltage u [V]", "control voltage (cf. fig. 6.5)")
    _voltage_axes(plot, 1)
    controls = dict(
        b1=float_slider(POLE_LABELS["b1"], PD_DEFAULTS["b1"], 1.0, 30.0, 0.5),
        b2=float_slider(POLE_LABELS["b2"], PD_DEFAULTS["b2"], 0.0, 30.0, 0.5),
        step=float_slider("step [m]", PD_DEFAULTS["step"], 0.005, 0.2, 0.005),
    )
    box = None

    def update(b1, b2, step):
        pole = complex(-b1, b2)
        k1, k2 = pd_gains_from_poles(pole)
        r = study.pd_step(pole, step, duration)
        d = r.data
        plot.update(x_d=(d.t, d.x_d * 100), x=(d.t, d.x * 100), u=(d.t, d.u))
        band = design.static_error_band(k1, step)
        out = dict(k1=k1, k2=k2, error_pct=study.metrics.steady_state_error(r)["percent"],
                   band_low_pct=band["low_pct"], band_high_pct=band["high_pct"],
                   saturation=study.metrics.saturation_fraction(r))
        if box is not None:
            box.status.value = (
                f"k1 = {k1:.1f} N/m, k2 = {k2:.1f} N·s/m; steady-state error "
                f"<b>{out['error_pct']:+.1f} %</b> of the step (static band F_C/k1 … F_S/k1: "
                f"{band['low_pct']:.1f}–{band['high_pct']:.1f} %); at the voltage limit "
                f"{100 * out['saturation']:.1f} % of the time"
                + ("; k2 < 0: the model's β supplies the damping" if k2 < 0 else ""))
        return out

    box = panel(controls, update, plot, title="PD baseline: pole placement and step size")
    return box, update


def spr_panel(k1_range: tuple[float, float] = (1.0, 1e5),
              k2_range: tuple[float, float] = (10.0, 2000.0)) -> PanelPair:
    """Widget: Nyquist plot of G(iω), eq. (6.9), and the (k1, k2) plane of Theorem 6.2.

    Cheap (no simulation): updates while dragging. The right-hand plot shows
    the numeric SPR region (shaded), the analytic bound k2 = σ0 m/σ1, the
    complex-pole boundary k1 = k2²/(4m) and the 45° line k1 = k2²/(2m).

    Returns
    -------
    (box, update)
        ``update(k1, k2)`` redraws and returns dict ``analytic``, ``numeric``
        (SPR by Theorem 6.2 and by min Re G(iω) > 0), ``min_re_g`` [-],
        ``complex_poles`` (bool), ``poles`` (ndarray).
    """
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 6.8))
    plot.add_line("nyquist", 0, color="C0", label="G(iω), ω ≥ 0")
    plot.add_line("mirror", 0, color="C0", ls=":", lw=0.8, label="ω < 0")
    plot.add_line("origin", 0, "k+", ms=10, label="origin")
    ax = plot.axes[1]
    k1g = np.logspace(np.log10(k1_range[0]), np.log10(k1_range[1]), 90)
    k2g = np.linspace(k2_range[0], k2_range[1], 90)
    region = design.spr_region(k1g, k2g)
    ax.contourf(k1g, k2g, region.astype(float), levels=[0.5, 1.5], colors=["C2"], alpha=0.25)
    k2_min = design.spr_test(1.0, 1.0).k2_min
    ax.axhline(k2_min, color="C2", lw=1.0, label=f"k2 = σ0 m/σ1 = {k2_min:.2f}")
    ax.plot(design.complex_pole_k1(k2g), k2g, "C3--", lw=1.0, label="k1 = k2²/(4m): complex poles")
    ax.plot(design.line_45_k1(k2g), k2g, "C4:", lw=1.0, label="k1 = k2²/(2m): 45° line")
    ax.set_xscale("log")
    ax.set_xlim(*k1_range)
    ax.set_ylim(*k2_range)   # fixed: moving the chosen point redraws only the point
    plot.add_line("chosen", 1, "ko", ms=7, label="chosen gains")
    plot.label(0, "Re G(iω) [-]", "Im G(iω) [-]", "Nyquist plot of G(s), eq. (6.9)")
    plot.label(1, "k1 [N/m]", "k2 [N·s/m]",
               "Theorem 6.2: SPR region shaded (numeric test)")
    controls = dict(
        k1=exact_log_slider("k1 [N/m]", SPR_DEFAULTS["k1"], *k1_range, simulates=False),
        k2=exact_log_slider("k2 [N·s/m]", SPR_DEFAULTS["k2"], *k2_range, simulates=False),
    )
    omega = np.logspace(-3, 6, 1500)
    box = None

    def update(k1, k2):
        ny = design.nyquist(k1, k2, omega)
        plot.update(nyquist=(ny.re, ny.im), mirror=(ny.re, -ny.im), origin=([0.0], [0.0]),
                    chosen=([k1], [k2]))
        res = design.spr_test(k1, k2)
        poles = design.g_poles(k1, k2)
        out = dict(analytic=res.analytic, numeric=res.numeric, min_re_g=res.min_re_g,
                   complex_poles=bool(np.any(np.abs(np.imag(poles)) > 0)), poles=poles)
        if box is not None:
            fails = "; ".join(res.failures()) or "both inequalities hold"
            box.status.value = (
                f"Theorem 6.2: <b>{text.yes_no(res.analytic, 'SPR', 'not SPR')}</b> ({fails}); "
                f"numeric test: <b>{text.yes_no(res.numeric, 'SPR', 'not SPR')}</b> (min Re G "
                f"= {text.fmt_number(res.min_re_g)}); poles of G {_poles_text(poles)} 1/s "
                f"→ {'complex' if out['complex_poles'] else 'real (over-damped)'}; complex "
                f"needs k1 > k2²/(4m) = {design.complex_pole_k1(k2):.0f} N/m")
        return out

    box = panel(controls, update, plot, title="Is G(s) strictly positive real?")
    return box, update


def coal_panel(duration: float = 3.0) -> PanelPair:
    """Widget: C-O-A-L step response at 3 kHz for chosen k1, k2, k, step and sensing.

    Controls: k1 [N/m] (10 … 20 000, log), k2 [N·s/m] (50 … 1 000, log),
    k [1/s] (10⁻⁶ … 10⁻¹, log), step (10 cm / 1 cm), sensing (ideal /
    quantised = ``Sensing.quantised(10, 80)``, encoder phase 0). ``duration``
    s of simulated time (3 s keeps an update near 0.1 s).

    Returns
    -------
    (box, update)
        ``update(k1, k2, k, step, sensing)`` runs the C-O-A-L, redraws and
        returns :func:`studies.pd_coal.coal_metrics` plus ``spr`` (analytic
        SPR test of Theorem 6.2).
    """
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.0), sharex=True)
    plot.add_line("x_d", 0, color="k", ls=":", label="x_d")
    plot.add_line("x", 0, color="C0", label="cart x")
    plot.add_line("u", 1, color="C1", lw=0.6, label="u (applied)")
    plot.label(0, None, "position [cm]", "C-O-A-L step response (cf. thesis figs. 6.16–6.22)")
    plot.label(1, "time t [s]", "voltage u [V]", "control voltage (cf. figs. 6.20–6.21)")
    _voltage_axes(plot, 1)
    d0 = COAL_DEFAULTS
    controls = dict(
        k1=exact_log_slider("k1 [N/m]", d0["k1"], 10.0, 2e4),
        k2=exact_log_slider("k2 [N·s/m]", d0["k2"], 50.0, 1000.0),
        k=exact_log_slider("observer k [1/s]", d0["k"], 1e-6, 1e-1),
        step=choice("step", list(_STEPS), d0["step"]),
        sensing=choice("sensing", ["quantised", "ideal"], d0["sensing"]),
    )
    box = None

    def update(k1, k2, k, step, sensing):
        size = _STEPS[step]
        r = study.coal_step(k1, k2, k, size, duration, sensing=sensing)
        d = r.data
        plot.update(x_d=(d.t, d.x_d * 100), x=(d.t, d.x * 100), u=(d.t, d.u))
        out = study.coal_metrics(r)
        out["spr"] = design.spr_test(k1, k2).analytic
        if box is not None:
            box.status.value = (
                f"error after {duration:g} s <b>{out['error_pct']:+.2f} %</b>; hunting: "
                f"{out['reversals']} error sign reversals; voltage noise RMS Δu = "
                f"{out['du_rms']:.3g} V; at the limit {100 * out['saturation']:.2f} % of the "
                f"time; G(s) is {text.yes_no(out['spr'], 'SPR', 'not SPR (Theorem 6.2 fails)')}")
        return out

    box = panel(controls, update, plot, title="C-O-A-L: gains k1, k2 and observer gain k")
    return box, update


def _log_edges(centres):
    """Cell edges around log-spaced centres: geometric midpoints, half a step beyond the ends."""
    c = np.log(np.asarray(centres, dtype=float))
    mid = 0.5 * (c[1:] + c[:-1])
    return np.exp(np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]]))


def _coal_map_cells(k, phase, k1s, k2s):
    """|e_ss| [% of the 1 cm step] and whether each run diverged, at every (k2, k1) pair.

    The runs of :func:`frictionlib.studies.maps_notebooks.coal_map` (its step, length and
    the C-O-A-L apparatus of :data:`frictionlib.thesis.APPARATUS`) at exactly these gains,
    one encoder phase. Returns (error, diverged, elapsed_s), rows k2, columns k1.
    """
    app = APPARATUS["COAL"]
    table = maps.gain_map("coal", {"k1": k1s, "k2": k2s}, Step(map_study.STEP),
                          duration=map_study.DURATION, sample_rate=app.sample_rate,
                          sensing=app.sensing(), phases=(phase,), fixed={"k": k})
    # one row per gain pair (one phase): placed by its gains (maps.map_grid's pivot tables
    # cost more than the four runs of a coarse level)
    col = {float(v): i for i, v in enumerate(k1s)}
    row = {float(v): j for j, v in enumerate(k2s)}
    cols = np.array([col[float(v)] for v in table["k1"]], dtype=int)
    rows = np.array([row[float(v)] for v in table["k2"]], dtype=int)
    abs_error = np.full((len(k2s), len(k1s)), np.nan)
    diverged = np.zeros((len(k2s), len(k1s)))
    abs_error[rows, cols] = table["abs_ss_error_m"].to_numpy(float)
    diverged[rows, cols] = table["diverged"].to_numpy(float)
    return (100.0 * abs_error / map_study.STEP, diverged > 0,
            float(table.attrs.get("elapsed_s", 0.0)))


def _coal_map_passes(cells):
    """The runs of a live map in the order they are made: a list of levels, each a list of
    (rows, columns) index sets whose products are the cells it adds, and its stride.

    Level by level the map gets finer: every 4th gain on each axis (``cells`` ≥ 8), then
    every other one, then all; each level adds the cells of its grid that the coarser
    ones lack (so every cell is run once). After each level but the last the figure is
    drawn with each computed cell painting its stride × stride block.

    Examples
    --------
    >>> [(s, [(r.tolist(), c.tolist()) for r, c in sets]) for sets, s in _coal_map_passes(4)]
    [(2, [([0, 2], [0, 2])]), (1, [([0, 2], [1, 3]), ([1, 3], [0, 1, 2, 3])])]
    """
    strides = [4, 2, 1] if cells >= 8 else ([2, 1] if cells > 2 else [1])
    levels, coarser = [], None
    for stride in strides:
        grid = np.arange(0, cells, stride)
        if coarser is None:
            levels.append(([(grid, grid)], stride))
        else:
            new = np.setdiff1d(grid, coarser)
            levels.append(([(coarser, new), (new, grid)], stride))
        coarser = grid
    return levels


def _coarse_fill(error, cells, stride=2):
    """A coarse level shown on the whole grid: each computed cell paints its block."""
    shown = np.repeat(np.repeat(error[::stride, ::stride], stride, axis=0), stride, axis=1)
    return shown[:cells, :cells]


def coal_map_panel(cells: int = COAL_MAP_CELLS) -> PanelPair:
    """Widget: a live C-O-A-L gain map — |e_ss| over (k1, k2) for a chosen k and encoder phase.

    Each change runs ``cells`` × ``cells`` 1 cm steps of 3 s at the C-O-A-L's
    apparatus (3 kHz, velocity every 10 cycles, a = 80 1/s; one encoder
    phase), the runs of :func:`frictionlib.studies.maps_notebooks.coal_map`, on the
    compiled engine and recolours the map; the SPR bound k2 = σ0 m/σ1
    (Theorem 6.2) and the complex-pole line k1 = k2²/(4m) are drawn on it, the
    best cell is marked. Controls: observer gain k [1/s] (10⁻⁵ … 10⁻¹, log)
    and encoder phase (0 … 0.95), both acting on release.

    The trade for speed, said in the panel's title: in a notebook the map comes in
    three steps (:func:`_coal_map_passes`). A coarse map first — every 4th gain on each
    axis, 4 of the default 64 runs, each painting its 4 × 4 block — then every other gain (16
    runs, 2 × 2 blocks), then the full map (the figure changes three times per move; a
    release is answered after a sixteenth of the runs). Maps already computed are kept
    (the last :data:`COAL_MAP_KEPT` settings): going back to one redraws it at once.

    Parameters
    ----------
    cells : int
        Grid points per axis, even, 2 … 16 (the coarse levels take every 4th gain, from 8
        cells, and every other one).

    Returns
    -------
    (box, update)
        ``update(k, phase)`` computes the map, redraws and returns dict
        ``error_pct`` (2-D, |e_ss| in % of the step, rows k2, columns k1; NaN where
        the run diverged), ``best_k1``, ``best_k2``, ``best_error_pct``,
        ``small_cells`` (cells below 1 % of the step), ``diverged_cells``,
        ``elapsed_s`` (the runs' wall time) and ``cached`` (whether the map was kept
        from an earlier change).
    """
    if isinstance(cells, bool) or not isinstance(cells, (int, np.integer)) \
            or not 2 <= cells <= 16 or cells % 2:
        raise ValueError(f"coal_map_panel: cells = {cells!r} must be an even integer from 2 "
                         "to 16 (16 × 16 runs take seconds per change; the coarse first "
                         "pass takes every other cell)")
    k1s, k2s = np.geomspace(*_COAL_MAP_K1, cells), np.geomspace(*_COAL_MAP_K2, cells)
    plot = LivePlot(1, 1, figsize=(PAGE_WIDTH_IN, 4.6))
    ax = plot.axes[0]
    norm = LogNorm(0.01, 100.0)
    mesh = plot.add_mesh("error", 0, _log_edges(k1s), _log_edges(k2s), cmap="viridis_r",
                         norm=norm)
    ax.set_xscale("log")
    ax.set_yscale("log")
    # the colour bar as an inset beside the map: part of the map's axes for the layout
    plot.fig.colorbar(mesh, cax=ax.inset_axes([1.03, 0.0, 0.04, 1.0]), extend="both",
                      label="|e_ss| [% of the 1 cm step] (grey: diverged)")
    # The analytic lines are LivePlot lines (drawn over the mesh, which is drawn over the
    # kept background); their data never change.
    x_edges, y_edges = _log_edges(k1s), _log_edges(k2s)
    spr = maps.spr_boundary()
    k2_line = np.geomspace(y_edges[0], y_edges[-1], 50)
    fixed_lines = dict(spr=([x_edges[0], x_edges[-1]], [spr, spr]),
                       complex=(design.complex_pole_k1(k2_line), k2_line))
    plot.add_line("spr", 0, color="w", ls="--", lw=1.2)
    plot.add_line("complex", 0, color="w", ls=":", lw=1.2)
    plot.add_line("best", 0, "o", mfc="none", mec="r", ms=12, mew=2)
    # no legend: a "best" placement would follow the marker and force a full redraw
    plot.label(0, "k1 [N/m]", "k2 [N·s/m]", "C-O-A-L gain map, 1 cm step\nred ring: best "
               "cell; dashed: SPR bound k2 = σ0 m/σ1; dotted: k1 = k2²/(4m)", legend=False)
    controls = dict(
        k=exact_log_slider("observer k [1/s]", COAL_MAP_DEFAULTS["k"], 1e-5, 1e-1),
        phase=float_slider("encoder phase [counts]", COAL_MAP_DEFAULTS["phase"], 0.0, 0.95,
                           0.05),
    )
    kept = {}
    box = None

    def compute(k, phase):
        """The whole map, the coarse pass drawn as soon as it is done."""
        error, diverged = np.full((cells, cells), np.nan), np.zeros((cells, cells), bool)
        elapsed = 0.0
        levels, done = _coal_map_passes(cells), 0
        for sets, stride in levels:
            for rows, cols in sets:
                e, d, t = _coal_map_cells(k, phase, k1s[cols], k2s[rows])
                error[np.ix_(rows, cols)], diverged[np.ix_(rows, cols)] = e, d
                elapsed += t
                done += rows.size * cols.size
            if stride > 1 and plot.shown:   # a coarse level, drawn where it is seen
                plot.update(error=_coarse_fill(error, cells, stride),
                            best=([np.nan], [np.nan]), **fixed_lines)
                if box is not None:
                    box.status.value = (f"coarse map (every {stride} gains: {done} of "
                                        f"{cells * cells} runs); refining …")
        return error, diverged, elapsed

    def update(k, phase):
        key = (float(k), float(phase))
        cached = key in kept
        if not cached:
            kept[key] = compute(k, phase)
            while len(kept) > COAL_MAP_KEPT:
                kept.pop(next(iter(kept)))
        error, diverged, elapsed = kept[key]
        out = dict(error_pct=error.copy(), small_cells=int((error < 1.0).sum()),
                   diverged_cells=int(diverged.sum()), elapsed_s=elapsed, cached=cached,
                   best_k1=None, best_k2=None, best_error_pct=None)
        if np.isfinite(error).any():
            j, i = np.unravel_index(np.nanargmin(error), error.shape)
            out.update(best_k1=float(k1s[i]), best_k2=float(k2s[j]),
                       best_error_pct=float(error[j, i]))
        plot.update(error=error, best=([out["best_k1"] or np.nan], [out["best_k2"] or np.nan]),
                    **fixed_lines)
        if box is not None:
            best = ("every run diverged" if out["best_k1"] is None else
                    f"best |e_ss| <b>{text.fmt_quantity(out['best_error_pct'], '%')}</b> at "
                    f"k1 = {text.fmt_quantity(out['best_k1'], 'N/m')}, "
                    f"k2 = {text.fmt_quantity(out['best_k2'], 'N·s/m')}")
            took = ("kept from before" if cached else
                    f"{cells * cells} runs in {text.fmt_quantity(elapsed, 's', '.2g')}")
            box.status.value = (
                f"{best}; {out['small_cells']} of {cells * cells} cells below 1 % of the step; "
                f"diverged in {out['diverged_cells']}; {took}")
        return out

    box = panel(controls, update, plot,
                title=f"C-O-A-L gain map, live: observer gain k and encoder phase "
                      f"({cells} × {cells} runs; coarse maps of every 4th, then every other "
                      f"gain come first, then the full map)")
    return box, update
