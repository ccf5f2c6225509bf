"""Panel of notebook 00: the steady-state friction curve, corrected versus printed (ERRATA E1)."""

from __future__ import annotations

import numpy as np

from .. import friction as fr
from ..errata import printed_steady_state_friction
from ..params import LuGre
from ..widgets import LivePlot, float_slider, panel
from ._controls import PanelPair

__all__ = ["steady_state_panel"]


def steady_state_panel(v_max: float = 0.05) -> PanelPair:
    """Sliders for F_C, F_S, v_s, σ2; plots F_ss(v) by eq. (5.2) corrected and as printed.

    Cheap (no simulation), so the sliders update while dragging.

    Returns
    -------
    (box, update)
        ``update(Fc, Fs, vs, sigma2)`` [N, N, m/s, N·s/m] redraws and returns
        dict(``F0_corrected``, ``F0_printed``) [N], the limits at v → 0⁺.
    """
    plot = LivePlot()
    plot.add_line("corrected", color="C0", label="eq. (5.2) corrected (ERRATA E1)")
    plot.add_line("printed", color="C3", ls="--", label="eq. (5.2) as printed")
    plot.label(0, "velocity v [m/s]", "steady-state friction F_ss [N]",
               "cf. thesis fig. 5.1 / fig. 2.2 (Stribeck curve)")
    v = np.linspace(-v_max, v_max, 801)
    default = LuGre()
    controls = dict(
        Fc=float_slider("F_C [N]", default.Fc, 0.5, 4.0, 0.05, simulates=False),
        Fs=float_slider("F_S [N]", default.Fs, 0.5, 5.0, 0.05, simulates=False),
        vs=float_slider("v_s [m/s]", default.vs, 0.001, 0.02, 0.0005, simulates=False),
        sigma2=float_slider("σ2 [N·s/m]", default.sigma2, 0.0, 10.0, 0.1, simulates=False),
    )
    box = None

    def update(Fc, Fs, vs, sigma2):
        note = ""
        if Fs < Fc:  # the model requires F_S >= F_C (params.LuGre validates it)
            note, Fs = f" (F_S raised to F_C = {Fc:g} N: the model needs F_S ≥ F_C)", Fc
        model = LuGre(Fc=Fc, Fs=Fs, vs=vs, sigma2=sigma2)
        plot.update(corrected=(v, fr.steady_state_friction(model, v)),
                    printed=(v, printed_steady_state_friction(model, v)))
        tiny = 1e-9
        out = dict(F0_corrected=float(fr.steady_state_friction(model, tiny)),
                   F0_printed=float(printed_steady_state_friction(model, tiny)))
        if box is not None:
            box.status.value = (f"F_ss(0⁺): corrected {out['F0_corrected']:.3f} N (= F_S), "
                                f"printed {out['F0_printed']:.3f} N (= F_S + 2F_C){note}")
        return out

    box = panel(controls, update, plot, title="Steady-state friction, ERRATA E1")
    return box, update
