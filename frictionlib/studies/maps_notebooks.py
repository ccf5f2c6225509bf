"""Gain maps of notebooks 06 (PD, C-O-A-L) and 07 (dynamic feedback), with their readings.

Every map is a :func:`frictionlib.maps.gain_map` at the thesis's apparatus for
that controller (:data:`frictionlib.thesis.APPARATUS`: rate, velocity
estimate, filter) on a 1 cm step, over encoder phases (median and spread). The
reading of each map is a list of sentences whose every number is computed from
the map here, so a notebook prints what the map shows rather than a claim
written by hand.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .. import maps, text
from ..design import PD_MODEL_BETA
from ..params import Cart, LuGre
from ..references import Step
from ..thesis import APPARATUS

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

__all__ = ["STEP", "pd_map", "coal_map", "df_pole_gamma_map", "df_h_l_map", "read_pd_map",
           "read_coal_map", "read_df_pole_gamma_map", "read_df_h_l_map", "plot_map_pair"]

#: The task of every map: a 1 cm step (the thesis's small-step tests), 3 s long.
STEP: float = 0.01
DURATION = 3.0
#: The steady-state error counts as "small" below this fraction of the step (1 %).
SMALL = 0.01


def _run(kind, grid, apparatus, phases, fixed=None, duration=DURATION):
    app = APPARATUS[apparatus]
    return maps.gain_map(kind, grid, Step(STEP), duration=duration, sample_rate=app.sample_rate,
                         sensing=app.sensing(), phases=phases, fixed=fixed)


def pd_map(n: int = 16, phases: Sequence[float] = (0.0, 0.5),
           k1: tuple[float, float] = (20.0, 2000.0),
           k2: tuple[float, float] = (2.0, 200.0)) -> pd.DataFrame:
    """PD over (k1 [N/m], k2 [N·s/m]) on log axes, at 250 Hz with the raw velocity (§6.3)."""
    grid = {"k1": np.geomspace(*k1, n), "k2": np.geomspace(*k2, n)}
    return _run("pd", grid, "PD", phases)


def coal_map(n: int = 16, phases: Sequence[float] = (0.0, 0.5),
             k1: tuple[float, float] = (50.0, 1000.0), k2: tuple[float, float] = (10.0, 1000.0),
             k: float = 1e-3) -> pd.DataFrame:
    """C-O-A-L over (k1, k2) on log axes across the SPR and complex-pole lines, at 3 kHz,
    velocity every 10 cycles, a = 80 (§6.4.3)."""
    grid = {"k1": np.geomspace(*k1, n), "k2": np.geomspace(*k2, n)}
    return _run("coal", grid, "COAL", phases, fixed={"k": k})


def df_pole_gamma_map(n: int = 16, phases: Sequence[float] = (0.0, 0.5),
                      radius: tuple[float, float] = (4.0, 30.0),
                      gamma: tuple[float, float] = (1e7, 1e11)) -> pd.DataFrame:
    """Dynamic feedback over pole radius r [1/s] (poles −r/√2 (1 ± i)) and γ, at 5 kHz (§7.4.3)."""
    grid = {"pole_radius": np.linspace(*radius, n), "gamma": np.geomspace(*gamma, n)}
    return _run("dynamic_feedback", grid, "DF", phases)


def df_h_l_map(n: int = 16, phases: Sequence[float] = (0.0, 0.5),
               h: tuple[float, float] = (1.0, 200.0), l: tuple[float, float] = (0.01, 10.0),
               pole: complex = -10 + 10j) -> pd.DataFrame:
    """Dynamic feedback over the weights h and l of T = diag(h, l), poles −10 ± 10i, γ = 10⁹."""
    grid = {"h": np.geomspace(*h, n), "l": np.geomspace(*l, n)}
    return _run("dynamic_feedback", grid, "DF", phases, fixed={"b": -pole.real})


# -- readings ------------------------------------------------------------------------------------

def _mm(x):
    """A length [m] in mm, or in µm below 0.1 mm."""
    return f"{x * 1e6:.1f} µm" if abs(x) < 1e-4 else f"{x * 1e3:.2f} mm"


def _share(mask):
    mask = np.asarray(mask, dtype=bool)
    return f"{int(mask.sum())} of {mask.size} ({100.0 * mask.mean():.0f} %)"


def _small(m):
    return (m.abs_ss_error_m < SMALL * STEP) & (m.diverged == 0)


def _best(m, x, y):
    ok = m[m.diverged == 0]
    row = ok.loc[ok.abs_ss_error_m.idxmin()]
    return (f"The smallest median |e_ss| is {_mm(row.abs_ss_error_m)} at {x} = {_gain(row[x])}, "
            f"{y} = {_gain(row[y])}")


def _gain(value):
    """A gain as a reader writes it: 4 significant digits without an exponent below 10⁴
    (2000, 676, 47.4), else 1e+05 style through frictionlib.text."""
    return text.fmt_number(float(value), ".4g" if 1e-3 <= abs(value) < 1e4 else ".3g")


def _hunting(m):
    return m.late_reversals > 0


def read_pd_map(m: pd.DataFrame, cart: Cart | None = None,
                friction: LuGre | None = None) -> list[str]:
    """Sentences about a :func:`pd_map`: friction dead band, overshoot line, settling."""
    cart = Cart() if cart is None else cart
    friction = LuGre() if friction is None else friction
    ok = m[m.diverged == 0]
    by_k1 = ok.groupby("k1").abs_ss_error_m.median()
    band = friction.Fs / by_k1.index.to_numpy()
    # The PD stops where k1 |e| no longer beats the friction: |e_ss| ≤ Fs/k1, the dead band.
    inside = by_k1.to_numpy() <= np.minimum(band, STEP) * (1 + 1e-9)
    lines = [f"Steady-state error falls as k1 grows: the median |e_ss| over k2 is "
             f"{_mm(by_k1.iloc[0])} at k1 = {_gain(by_k1.index[0])} N/m and "
             f"{_mm(by_k1.iloc[-1])} at k1 = {_gain(by_k1.index[-1])} N/m; at {_share(inside)} "
             f"values of k1 it lies within the dead band min(Fs/k1, step) of a PD against "
             f"static friction (Fs = {friction.Fs:g} N).",
             f"{_best(m, 'k1', 'k2')}."]
    below = ok.k2 < maps.complex_pole_boundary(ok.k1, cart.m, PD_MODEL_BETA)
    if below.any() and (~below).any():
        lines.append(f"Overshoot: median {ok.overshoot_pct[below].median():.1f} % of the step "
                     f"below the complex-pole line k2 = 2√(m k1) − β, "
                     f"{ok.overshoot_pct[~below].median():.1f} % above it; the largest on the "
                     f"map is {ok.overshoot_pct.max():.1f} %.")
    settled = np.isfinite(ok.settling_time_s)
    short = ok.ss_error_m[~settled] < 0
    lines.append(f"Settled within 5 % of the step at {_share(settled)} grid points; the others "
                 f"never do (their settling time: never reached), {_share(short)} of them stuck "
                 "short of the target.")
    lines.append(f"Hunting (late error reversals) at {_share(_hunting(ok))} points: a PD has no "
                 "integral action to wind up against static friction.")
    if (m.diverged > 0).any():
        lines.append(f"Diverged runs at {_share(m.diverged > 0)} points (too stiff for 250 Hz).")
    return lines


def read_coal_map(m: pd.DataFrame, friction: LuGre | None = None,
                  cart: Cart | None = None) -> list[str]:
    """Sentences about a :func:`coal_map`: the SPR line and what the observer achieves."""
    friction = LuGre() if friction is None else friction
    cart = Cart() if cart is None else cart
    k2_spr = maps.spr_boundary(friction, cart.m)
    spr = m.k2 > k2_spr
    small = _small(m)
    lines = [f"SPR line k2 = σ0 m/σ1 = {k2_spr:.1f} N·s/m: |e_ss| below {100 * SMALL:g} % of the "
             f"step at {_share(small[spr])} points above it and {_share(small[~spr])} below.",
             f"{_best(m, 'k1', 'k2')}."]
    hunt = _hunting(m)
    lines.append(f"Hunting (late reversals) at {_share(hunt[spr])} points above the line and "
                 f"{_share(hunt[~spr])} below.")
    finite = np.isfinite(m.settling_time_s)
    if finite.any():
        lines.append(f"Median settling time {m.settling_time_s[finite & spr].median():.2f} s "
                     f"above the line, {m.settling_time_s[finite & ~spr].median():.2f} s below "
                     f"(among the points that settle: {_share(finite)}).")
    spread = m.get("abs_ss_error_m_spread")
    if spread is not None:
        count = m.attrs["sensing"].resolution
        lines.append(f"The encoder phase moves |e_ss| by up to {_mm(float(spread.max()))} "
                     f"(median spread {_mm(float(spread.median()))}; one encoder count is "
                     f"{_mm(count)}).")
    return lines


def _trend(m, axis, metric):
    """Median of ``metric`` at the smallest and at the largest value of ``axis``."""
    ok = m[m.diverged == 0]
    g = ok.groupby(axis)[metric].median()
    return g.index[0], g.iloc[0], g.index[-1], g.iloc[-1]


def read_df_pole_gamma_map(m: pd.DataFrame, friction: LuGre | None = None) -> list[str]:
    """Sentences about a :func:`df_pole_gamma_map`: integral action k_i ∝ 1/γ, pole speed."""
    friction = LuGre() if friction is None else friction
    g0, e0, g1, e1 = _trend(m, "gamma", "abs_ss_error_m")
    _, h0, _, h1 = _trend(m, "gamma", "late_reversals")
    r0, s0, r1, s1 = _trend(m, "pole_radius", "saturation")
    lines = [f"γ sets the integral action k_i = σ0² h/(γ α) (§7.4.2): median |e_ss| over the "
             f"pole radius is {_mm(e0)} at γ = {g0:.2g} and {_mm(e1)} at γ = {g1:.2g}; median "
             f"late reversals {h0:g} and {h1:g}.",
             f"{_best(m, 'pole_radius', 'gamma')}.",
             f"Faster poles saturate more: median saturated fraction {s0:.3f} at r = {r0:.3g} "
             f"1/s, {s1:.3f} at r = {r1:.3g} 1/s.",
             f"|e_ss| below {100 * SMALL:g} % of the step at {_share(_small(m))} grid points; "
             f"hunting at {_share(_hunting(m[m.diverged == 0]))}."]
    if (m.diverged > 0).any():
        lines.append(f"Diverged runs at {_share(m.diverged > 0)} points.")
    return lines


def read_df_h_l_map(m: pd.DataFrame) -> list[str]:
    """Sentences about a :func:`df_h_l_map`: the weights of T = diag(h, l)."""
    lines = []
    for axis in ("h", "l"):
        a0, e0, a1, e1 = _trend(m, axis, "abs_ss_error_m")
        _, t0, _, t1 = _trend(m, axis, "late_reversals")
        lines.append(f"{axis}: median |e_ss| {_mm(e0)} at {axis} = {a0:.3g}, {_mm(e1)} at "
                     f"{axis} = {a1:.3g}; median late reversals {t0:g} and {t1:g}.")
    spread_h = m.groupby("h").abs_ss_error_m.median()
    spread_l = m.groupby("l").abs_ss_error_m.median()
    stronger = "h" if np.ptp(spread_h) > np.ptp(spread_l) else "l"
    lines.append(f"{stronger} moves the error more (range of the medians "
                 f"{_mm(float(np.ptp(spread_h)))} along h, {_mm(float(np.ptp(spread_l)))} along "
                 "l; h scales the integral action k_i = σ0² h/(γ α), l weights only the e2 "
                 "term of q(e)).")
    lines.append(f"{_best(m, 'h', 'l')}; |e_ss| below {100 * SMALL:g} % of the step at "
                 f"{_share(_small(m))} grid points.")
    return lines


# -- figure --------------------------------------------------------------------------------------

_RIGHT_LABELS = {"late_reversals": "median late reversals (hunting) [count]",
                 "settling_time_s": "median settling time, 5 % band [s]",
                 "overshoot_pct": "median overshoot [% of the step]"}


def plot_map_pair(m: pd.DataFrame, x: str, y: str, title: str,
                  lines: Sequence[tuple[str, ArrayLike, ArrayLike, str]] = (), logx: bool = False,
                  logy: bool = False, right: str = "late_reversals",
                  figsize: tuple[float, float] = (6.0, 7.4)) -> Figure:
    """|e_ss| (log colour) above a second metric (``right``) of one map, at the page's width.

    ``lines``: (label, xs, ys, style) drawn on both maps (e.g. the SPR line), named in a
    legend under the lower map (a legend inside would cover cells). Returns the figure.
    """
    import matplotlib.pyplot as plt

    from ..figures import legend_below

    fig, axes = plt.subplots(2, 1, figsize=figsize, layout="constrained")
    maps.plot_gain_map(m, x, y, "abs_ss_error_m", ax=axes[0], log=True,
                       label="median |e_ss| [m]", logx=logx, logy=logy)
    maps.plot_gain_map(m, x, y, right, ax=axes[1], cmap="magma",
                       label=_RIGHT_LABELS.get(right, right), logx=logx, logy=logy)
    for ax in axes:
        for label, xs, ys, style in lines:
            ax.plot(xs, ys, style, lw=2, label=label)
        ax.set_xlim(m[x].min(), m[x].max())
        ax.set_ylim(m[y].min(), m[y].max())
    if lines:
        legend_below(axes[1])
    fig.suptitle(f"{title}\n{len(m)} gain points × {len(m.attrs['phases'])} encoder phases in "
                 f"{m.attrs['elapsed_s']:.1f} s (white: never reached)", fontsize="medium")
    return fig
