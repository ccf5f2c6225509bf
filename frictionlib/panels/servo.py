"""Panels of notebook 03 (the simulated servo, ch. 3 and §6.4.3).

- :func:`velocity_estimate_panel`: the velocity estimate versus the true
  velocity for a chosen sample rate, decimation N, filter constant a and
  filter form (analogues of thesis figs. 6.12–6.15, ERRATA E4);
- :func:`observer_euler_panel`: forward Euler on ẑ at a chosen rate and
  speed (why the observer needs ≥ 2.5 kHz).
"""

from __future__ import annotations

from typing import Any

from .. import design, metrics
from .. import sensing as sn
from ..studies import servo
from ..widgets import LivePlot, choice, float_slider, int_slider, panel
from ._controls import PanelPair

__all__ = ["velocity_estimate_panel", "observer_euler_panel", "VELOCITY_DEFAULTS"]

#: Defaults of :func:`velocity_estimate_panel`: fig. 6.12's setting (2 500 Hz, raw).
VELOCITY_DEFAULTS = dict(sample_rate=2500, velocity_every=1, filter_a=0.0, form="corrected")


def velocity_estimate_panel(duration: float = 1.5, **defaults: Any) -> PanelPair:
    """Widget for the open-loop velocity-estimate experiment.

    Runs :func:`frictionlib.studies.servo.velocity_estimate_run`.

    Controls: sample rate f [Hz] (250–10 000), N (1–50 cycles per
    estimate), a [1/s] (0 = no filter, up to 300), filter form
    (corrected, ERRATA E4, or printed eq. 6.14).

    Returns
    -------
    (box, update)
        ``update(sample_rate, velocity_every, filter_a, form)`` runs the
        experiment, redraws and returns the :func:`frictionlib.metrics.velocity_error`
        dict plus ``c`` (= a N δt), ``pole`` and ``stable`` of the filter.
    """
    d = {**VELOCITY_DEFAULTS, **defaults}
    plot = LivePlot()
    plot.add_line("v_est", color="C1", lw=0.8, label="estimate v_est (what the controller sees)")
    plot.add_line("v", color="k", lw=1.5, label="true velocity v")
    plot.label(0, "time t [s]", "velocity [m/s]",
               "cf. thesis figs. 6.12–6.15 (open loop, 4 V for 1 s)")
    plot.fix_ylim(0, -0.05, 0.35)
    controls = dict(
        sample_rate=int_slider("sample rate f [Hz]", d["sample_rate"], 250, 10000, 250),
        velocity_every=int_slider("velocity every N cycles", d["velocity_every"], 1, 50),
        filter_a=float_slider("filter a [1/s] (0 = off)", d["filter_a"], 0.0, 300.0, 5.0),
        form=choice("filter form", ["corrected", "printed"], d["form"]),
    )
    box = None

    def update(sample_rate, velocity_every, filter_a, form):
        result = servo.velocity_estimate_run(sample_rate, velocity_every, filter_a, form,
                                             duration=duration)
        data = result.data
        plot.update(v=(data["t"], data["v"]), v_est=(data["t"], data["v_est"]))
        stats = metrics.velocity_error(result)
        dt_filter = velocity_every / sample_rate
        if filter_a:
            stats.update(c=filter_a * dt_filter, pole=sn.filter_pole(filter_a, dt_filter, form),
                         a_max=sn.max_stable_filter_a(dt_filter, form))
            stats["stable"] = abs(stats["pole"]) < 1.0
            filt = (f"c = a·N·δt = {stats['c']:.3g}, pole {stats['pole']:+.3g} "
                    f"({'stable' if stats['stable'] else 'UNSTABLE'}; "
                    f"a < {stats['a_max']:.4g} 1/s)")
        else:
            stats.update(c=0.0, pole=0.0, a_max=float("inf"), stable=True)
            filt = "no filter"
        if box is not None:
            rms = f"{stats['rms'] * 1e3:.2f} mm/s" if stats["finite"] else "∞ (blew up)"
            box.status.value = (f"RMS(v_est − v) after 0.2 s: <b>{rms}</b>; "
                                f"estimate every {1e3 * dt_filter:.3g} ms; {filt}")
        return stats

    box = panel(controls, update, plot, title="Velocity estimate from a quantised encoder")
    return box, update


def observer_euler_panel(steps: int = 40) -> PanelPair:
    """Widget: ẑ by forward Euler under constant v, versus its steady state g(v) sgn v.

    Controls: control rate f [Hz] (500–6 000) and speed v [m/s] (0.01–0.1,
    the band where ẑ is integrated). Cheap, so it updates while dragging.

    Returns
    -------
    (box, update)
        ``update(sample_rate, v)`` redraws and returns dict(``p_dt``,
        ``stable``, ``min_rate`` [Hz]).
    """
    plot = LivePlot()
    plot.add_line("z_hat", color="C0", marker=".", label="ẑ, forward Euler")
    plot.add_line("z_ss", color="k", ls="--", label="z_ss = g(v) sgn v")
    plot.label(0, "time t [ms]", "ẑ [µm]", "Euler integration of the observer (§6.4.3)")
    plot.fix_ylim(0, -60.0, 60.0)
    controls = dict(
        sample_rate=int_slider("control rate f [Hz]", 3000, 500, 6000, 100, simulates=False),
        v=float_slider("speed v [m/s]", 0.1, 0.01, 0.1, 0.005, simulates=False),
    )
    box = None

    def update(sample_rate, v):
        trace = servo.euler_observer_trace(v, sample_rate, steps)
        t_ms = trace["t"] * 1e3
        plot.update(z_hat=(t_ms, trace["z_hat"] * 1e6),
                    z_ss=(t_ms, 0 * t_ms + trace["z_ss"] * 1e6))
        out = dict(p_dt=trace["p_dt"], stable=trace["p_dt"] < 2.0,
                   min_rate=design.min_observer_rate(v))
        if box is not None:
            box.status.value = (f"p·δt = {out['p_dt']:.3g} → "
                                f"{'stable' if out['stable'] else '<b>UNSTABLE</b>'} "
                                f"(needs f > p/2 = {out['min_rate']:.0f} Hz at {v:g} m/s)")
        return out

    box = panel(controls, update, plot, title="Why the observer needs a fast loop")
    return box, update
