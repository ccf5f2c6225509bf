"""Panels of notebook 02 (friction phenomena, ch. 2 and 4, figs. 5.9–5.10, §4.2).

- :func:`stribeck_panel`: classical maps and the Stribeck curve, sliders
  F_C, F_S, v_s, δ, σ2 (cheap: updates while dragging);
- :func:`memory_panel`: the friction–velocity loop under v = A sin ωt (fig. 5.9);
- :func:`stick_slip_panel`: the spring-pulled cart (fig. 5.10), sliders k and ẏ;
- :func:`pid_panel`: PID regulator with LuGre friction, hunting (§4.2).
"""

from __future__ import annotations

import numpy as np

from .. import design, metrics, text
from ..params import LuGre
from ..simulation import SimulationError
from ..studies import phenomena as ph
from ..widgets import PAGE_WIDTH_IN, LivePlot, float_slider, panel
from ._controls import PanelPair, exact_log_slider

__all__ = ["stribeck_panel", "memory_panel", "stick_slip_panel", "pid_panel",
           "STRIBECK_DEFAULTS", "MEMORY_DEFAULTS", "STICK_SLIP_DEFAULTS", "PID_DEFAULTS"]

_D = LuGre()
#: Defaults of :func:`stribeck_panel`: the §5.4 values.
STRIBECK_DEFAULTS = dict(Fc=_D.Fc, Fs=_D.Fs, vs=_D.vs, delta=_D.delta, sigma2=_D.sigma2)
#: Defaults of :func:`memory_panel`: fig. 5.9's lower frequency, A = 0.01 m/s.
MEMORY_DEFAULTS = dict(omega=10.0, amplitude=0.01)
#: Defaults of :func:`stick_slip_panel`: fig. 5.10 (k = 20 N/m, ẏ = 0.01 m/s).
STICK_SLIP_DEFAULTS = dict(stiffness=20.0, pull_rate=0.01)
#: Defaults of :func:`pid_panel`: PD −4 ± 4i (eq. 6.2) plus ki = 400 N/(m·s).
PID_DEFAULTS = dict(kp=64.0, ki=400.0, kd=11.4)


def stribeck_panel(v_max: float = 0.03) -> PanelPair:
    """Classical friction maps (ch. 2) and the Stribeck curve (4.3) with five sliders.

    Returns
    -------
    (box, update)
        ``update(Fc, Fs, vs, delta, sigma2)`` [N, N, m/s, -, N·s/m] redraws
        and returns dict(``F0``, the Stribeck curve at v → 0⁺ [N], ``F_min``,
        its minimum for v > 0 [N], ``v_min`` where [m/s]).
    """
    plot = LivePlot()
    plot.add_line("coulomb", color="C7", ls=":", label="Coulomb F_C sgn v")
    plot.add_line("coulomb_viscous", color="C2", ls="--", label="Coulomb + viscous")
    plot.add_line("static", color="C3", lw=3, alpha=0.6,
                  label="static: any F in [−F_S, F_S] at v = 0")
    plot.add_line("stribeck", color="C0", lw=1.8, label="Stribeck / LuGre steady state (5.2)")
    plot.label(0, "velocity v [m/s]", "friction force F [N]",
               "cf. thesis fig. 2.2 (Stribeck curve) and eq. (4.3)")
    controls = dict(
        Fc=float_slider("F_C [N]", _D.Fc, 0.5, 4.0, 0.05, simulates=False),
        Fs=float_slider("F_S [N]", _D.Fs, 0.5, 5.0, 0.05, simulates=False),
        vs=float_slider("v_s [m/s]", _D.vs, 0.001, 0.02, 0.0005, simulates=False),
        delta=float_slider("δ [-]", _D.delta, 0.5, 4.0, 0.1, simulates=False),
        sigma2=float_slider("σ2 [N·s/m]", _D.sigma2, 0.0, 50.0, 0.1, simulates=False),
    )
    box = None

    def update(Fc, Fs, vs, delta, sigma2):
        note = ""
        if Fs < Fc:  # the model needs F_S >= F_C (params.LuGre validates it)
            note, Fs = f" (F_S raised to F_C = {Fc:g} N: the model needs F_S ≥ F_C)", Fc
        c = ph.classical_curves(Fc, Fs, vs, delta, sigma2, v_max)
        plot.update(coulomb=(c["v"], c["coulomb"]),
                    coulomb_viscous=(c["v"], c["coulomb_viscous"]),
                    static=([0.0, 0.0], [-Fs, Fs]), stribeck=(c["v"], c["stribeck"]))
        pos = c[c["v"] > 0]
        i = int(np.argmin(pos["stribeck"].to_numpy()))
        out = dict(F0=float(pos["stribeck"].iloc[0]), F_min=float(pos["stribeck"].iloc[i]),
                   v_min=float(pos["v"].iloc[i]))
        if box is not None:
            box.status.value = (f"Stribeck curve: F(0⁺) ≈ {out['F0']:.3f} N, minimum "
                                f"{out['F_min']:.3f} N at v = {out['v_min'] * 1e3:.2f} mm/s "
                                f"(negative slope below it: the destabilising drop){note}")
        return out

    box = panel(controls, update, plot, title="Classical friction models and the Stribeck curve")
    return box, update


def memory_panel() -> PanelPair:
    """Frictional memory: F versus v under the imposed v = A sin ωt (cf. fig. 5.9).

    Controls ω [rad/s] (1–60) and A [m/s] (0.002–0.05). Each change simulates
    three periods (exact bristle solution, a few ms).

    Returns
    -------
    (box, update)
        ``update(omega, amplitude)`` redraws and returns :func:`ph.loop_width`'s dict.
    """
    plot = LivePlot()
    plot.add_line("loop", color="C0", label="LuGre, last of 3 periods")
    plot.add_line("steady", color="k", ls="--", lw=1, label="steady-state curve (5.2)")
    plot.label(0, "velocity v [m/s]", "friction force F [N]",
               "cf. thesis fig. 5.9 (frictional memory)")
    controls = dict(
        omega=float_slider("ω [rad/s]", MEMORY_DEFAULTS["omega"], 1.0, 60.0, 1.0),
        amplitude=float_slider("A [m/s]", MEMORY_DEFAULTS["amplitude"], 0.002, 0.05, 0.001),
    )
    box = None

    def update(omega, amplitude):
        d = ph.frictional_memory(omega, amplitude)
        plot.update(loop=(d["v"], d["F"]), steady=(d["v"], d["F_ss"]))
        out = ph.loop_width(d)
        if box is not None:
            box.status.value = (f"loop width (max gap between rising and falling branch, "
                                f"0.2A ≤ v ≤ 0.9A): <b>{out['width']:.3f} N</b> at "
                                f"v = {out['v_at_width'] * 1e3:.1f} mm/s")
        return out

    box = panel(controls, update, plot, title="Frictional memory: v = A sin ωt imposed")
    return box, update


def stick_slip_panel(slips: int = 4, max_substep: float = 2e-3,
                     quick_substep: float = 5e-3) -> PanelPair:
    """Stick-slip of the spring-pulled cart (cf. fig. 5.10): sliders k [N/m] and ẏ [m/s].

    The duration follows the settings (about ``slips`` slips); the sub-step is
    2 ms for speed (break-away forces within 2 mN of the 0.1 ms run at the
    thesis's settings, see tests/test_studies_phenomena.py).

    The trade for speed, said in the panel's title: in a notebook a move is answered
    first by a quick run with ``quick_substep`` sub-steps at a 100 Hz record (about a
    third of the work; break-away forces within 0.03 N, slip times within 3 % over the
    sliders' corners, measured),
    then the figure and the status line are replaced by the ``max_substep`` run. The
    run is a Python loop (tens of µs per sub-step) and a slow spring (k = 10 N/m,
    ẏ = 0.005 m/s: 78 s of pulling) needs 39 000 sub-steps of 2 ms.

    Returns
    -------
    (box, update)
        ``update(stiffness, pull_rate)`` redraws and returns :func:`ph.stick_slip_stats`
        of the ``max_substep`` run.
    """
    plot = LivePlot(2, 1, figsize=(PAGE_WIDTH_IN, 5.0), sharex=True)
    plot.add_line("y", 0, color="k", ls="--", label="spring end y = ẏ t")
    plot.add_line("x", 0, color="C0", label="cart position x")
    plot.add_line("force", 1, color="C3", label="spring force k (y − x)")
    plot.label(0, None, "position [cm]", "cf. thesis fig. 5.10 (stick-slip)")  # as notebook 02 §5
    plot.label(1, "time t [s]", "force [N]")
    controls = dict(
        stiffness=float_slider("k [N/m]", STICK_SLIP_DEFAULTS["stiffness"], 10.0, 100.0, 1.0),
        pull_rate=exact_log_slider("ẏ [m/s]", STICK_SLIP_DEFAULTS["pull_rate"], 0.005, 0.05),
    )
    box = None

    def show(d, quick):
        plot.update(y=(d["t"], d["y"] * 100), x=(d["t"], d["x"] * 100),
                    force=(d["t"], d["spring_force"]))
        out = ph.stick_slip_stats(d)
        if box is not None:
            period = "period " + text.fmt_quantity(
                out["period"], "s", ".2f", never="not defined (fewer than two slips in the run)")
            force = text.fmt_quantity(out["breakaway_mean"], "N", ".3f", why="no slip")
            box.status.value = (
                ("quick run (5 ms steps), the 2 ms run follows …: " if quick else "")
                + f"{out['stick_phases']} stick phase(s), {out['slips']} slip(s) in "
                  f"{d['t'].iloc[-1]:.1f} s; break-away spring force {force} "
                  f"(F_S = {_D.Fs} N); {period}")
        return out

    def update(stiffness, pull_rate):
        if plot.shown:   # only where the figure is sent does a quick first answer help
            show(ph.spring_pull(stiffness, pull_rate, slips=slips, max_substep=quick_substep,
                                sample_rate=100.0), quick=True)
        d = ph.spring_pull(stiffness, pull_rate, slips=slips, max_substep=max_substep)
        return show(d, quick=False)

    box = panel(controls, update, plot, title="Stick-slip: a spring pulled at constant rate "
                "(a quick 5 ms-step run is shown first, then the 2 ms run)")
    return box, update


def pid_panel(step: float = 0.01, duration: float = 30.0) -> PanelPair:
    """PID regulator on the cart with LuGre friction (§4.2): sliders kp, ki, kd.

    Returns
    -------
    (box, update)
        ``update(kp, ki, kd)`` runs a ``step`` [m] for ``duration`` [s] (ideal
        sensing), redraws and returns :func:`metrics.hunting`'s dict plus
        ``routh_limit`` [N/(m·s)] and ``diverged`` (bool).
    """
    plot = LivePlot()
    plot.add_line("error", color="C0", label="error e = x − x_d")
    plot.add_line("zero", color="k", lw=0.6)
    plot.label(0, "time t [s]", "error [mm]", "PID with LuGre friction: hunting (cf. §4.2)")
    controls = dict(
        kp=float_slider("kp [N/m]", PID_DEFAULTS["kp"], 10.0, 700.0, 1.0),
        ki=float_slider("ki [N/(m·s)]", PID_DEFAULTS["ki"], 0.0, 1000.0, 10.0),
        kd=float_slider("kd [N·s/m]", PID_DEFAULTS["kd"], 0.0, 80.0, 0.2),
    )
    box = None

    def update(kp, ki, kd):
        limit = design.pid_routh_limit(kp, kd, 2.0, _D.sigma2)
        try:
            r = ph.pid_step_run(kp, ki, kd, step=step, duration=duration)
        except SimulationError as exc:
            plot.update(error=([0.0, duration], [np.nan, np.nan]), zero=([0.0, duration], [0, 0]))
            if box is not None:
                box.status.value = (f"<b>diverged</b> (ki above the linear limit "
                                    f"{limit:.0f}?): {exc}")
            return {"reversals": 0, "amplitude": float("inf"), "arrived": False,
                    "routh_limit": limit, "diverged": True}
        d = r.data
        plot.update(error=(d["t"], (d["x"] - d["x_d"]) * 1e3), zero=([0.0, duration], [0, 0]))
        out = dict(metrics.hunting(r), routh_limit=limit, diverged=False)
        if box is not None:
            box.status.value = (f"hunting: {out['reversals']} sign reversals of e, limit-cycle "
                                f"amplitude {out['amplitude'] * 1e3:.3f} mm; linear "
                                f"(friction-free) loop stable for ki < {limit:.0f} N/(m·s)")
        return out

    box = panel(controls, update, plot, title="PID regulator: hunting")
    return box, update
