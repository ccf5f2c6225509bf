"""Interactive panels, one module per notebook, and :data:`ALL`, the registry of every panel.

Each builder returns ``(box, update)``: the ipywidgets box to display and the
function the controls call, which takes the controls' values as arguments and
may be called directly (the notebooks call it once at the defaults, the tests
at the extreme slider values). ``update.plot`` is the panel's
:class:`frictionlib.widgets.LivePlot`, ``update.controls`` the widgets by
argument name (with their ranges, for the tests).

- :mod:`frictionlib.panels.start`: notebook 00 (steady-state friction, ERRATA E1).
- :mod:`frictionlib.panels.phenomena`: notebook 02 (Stribeck curve, memory, stick-slip, PID).
- :mod:`frictionlib.panels.servo`: notebook 03 (velocity estimate, Euler observer).
- :mod:`frictionlib.panels.identification`: notebook 05 (glide fit, open-loop validation).
- :mod:`frictionlib.panels.pd_coal`: notebook 06 (PD poles, SPR region, C-O-A-L gains, a
  live C-O-A-L gain map).
- :mod:`frictionlib.panels.new_controller`: notebook 07 (poles, γ, h, l, sensing).
- :mod:`frictionlib.panels.future_work`: notebook 08 (model mismatch, observer integrator) and
  notebook 10 (the Kalman velocity observer's process noise).
- :mod:`frictionlib.panels.benchmark`: notebook 09 (task, controller, tuning, rig).

The contract every panel keeps (checked over :data:`ALL` by ``tests/test_panels.py``):
it builds with its defaults; every control at both ends of its range runs
without an exception or a warning; moving a control changes the figure; a
slider whose change runs a simulation (listed in :attr:`PanelSpec.expensive`)
acts on release (``continuous_update=False``), a cheap one follows the drag.
``benchmarks/run.py --panels`` times each panel's updates from the same list.
A new panel is one more :class:`PanelSpec` in :data:`ALL`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._controls import PanelPair

__all__ = ["PanelSpec", "ALL", "get"]


@dataclass(frozen=True)
class PanelSpec:
    """One interactive panel: where its builder lives, where it is shown, how it is driven.

    Parameters
    ----------
    name : str
        Short unique name, e.g. ``"coal"``.
    module : str
        Module under :mod:`frictionlib.panels`, e.g. ``"pd_coal"``.
    builder_name : str
        The builder function in that module, e.g. ``"coal_panel"``.
    notebook : str
        File name of the notebook under ``notebooks/`` that displays it.
    main : str
        The control a learner moves first (the one a latency measurement drags).
    expensive : frozenset of str
        Controls whose change runs a simulation (sliders among them wait for
        release); every other slider is cheap and follows the drag.
    defaults : str or None
        Name of the module's dict of default control values, if it publishes one.
    needs : dict
        Control → other control values under which it acts at all (e.g. the
        filter form matters only with a filter on); the contract test moves it
        from these settings instead of from the defaults.

    Examples
    --------
    >>> spec = get("coal")
    >>> spec.notebook, spec.main, "k2" in spec.expensive
    ('06_pd_and_coal.ipynb', 'k2', True)
    >>> spec.qualname
    'frictionlib.panels.pd_coal.coal_panel'
    """

    name: str
    module: str
    builder_name: str
    notebook: str
    main: str
    expensive: frozenset[str] = field(default_factory=frozenset)
    defaults: str | None = None
    needs: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self):
        if not self.notebook.endswith(".ipynb"):
            raise ValueError(f"PanelSpec {self.name!r}: notebook {self.notebook!r} must be an "
                             f"ipynb file name")
        object.__setattr__(self, "expensive", frozenset(self.expensive))

    @property
    def qualname(self) -> str:
        """Dotted path of the builder, ``frictionlib.panels.<module>.<builder_name>``."""
        return f"{__name__}.{self.module}.{self.builder_name}"

    @property
    def builder(self) -> Callable[..., PanelPair]:
        """The builder function (its module is imported on first use)."""
        return getattr(importlib.import_module(f"{__name__}.{self.module}"), self.builder_name)

    @property
    def default_values(self) -> dict[str, Any] | None:
        """The module's published defaults (a copy), or None if it publishes none."""
        if self.defaults is None:
            return None
        return dict(getattr(importlib.import_module(f"{__name__}.{self.module}"), self.defaults))

    def build(self, **kwargs: Any) -> PanelPair:
        """Call the builder; returns its ``(box, update)``."""
        return self.builder(**kwargs)


def _spec(name, module, builder, notebook, main, expensive=(), defaults=None, needs=None):
    return PanelSpec(name, module, builder, notebook, main, frozenset(expensive), defaults,
                     dict(needs or {}))


#: Every panel of the notebooks, in notebook order (name → :class:`PanelSpec`).
ALL = {s.name: s for s in (
    _spec("steady_state", "start", "steady_state_panel", "00_start_here.ipynb", "Fc"),
    _spec("stribeck", "phenomena", "stribeck_panel", "02_friction_phenomena.ipynb", "vs",
          defaults="STRIBECK_DEFAULTS"),
    _spec("memory", "phenomena", "memory_panel", "02_friction_phenomena.ipynb", "omega",
          {"omega", "amplitude"}, "MEMORY_DEFAULTS"),
    _spec("stick_slip", "phenomena", "stick_slip_panel", "02_friction_phenomena.ipynb",
          "stiffness", {"stiffness", "pull_rate"}, "STICK_SLIP_DEFAULTS"),
    _spec("pid", "phenomena", "pid_panel", "02_friction_phenomena.ipynb", "ki",
          {"kp", "ki", "kd"}, "PID_DEFAULTS"),
    _spec("velocity_estimate", "servo", "velocity_estimate_panel",
          "03_simulated_servo.ipynb", "velocity_every",
          {"sample_rate", "velocity_every", "filter_a", "form"}, "VELOCITY_DEFAULTS",
          # The printed and the corrected filter differ only when there is a filter.
          needs={"form": {"filter_a": 80.0}}),
    _spec("observer_euler", "servo", "observer_euler_panel", "03_simulated_servo.ipynb",
          "sample_rate"),
    _spec("glide_fit", "identification", "glide_fit_panel", "05_identification.ipynb", "vs",
          # A fit is cheap, redrawing its figure is not (≈ 0.2 s): the slider acts on release.
          {"vs"}, "GLIDE_DEFAULTS"),
    _spec("open_loop", "identification", "open_loop_panel", "05_identification.ipynb",
          "model", {"kind", "model"}, "OPEN_LOOP_DEFAULTS"),
    _spec("pd", "pd_coal", "pd_panel", "06_pd_and_coal.ipynb", "b1",
          {"b1", "b2", "step"}, "PD_DEFAULTS"),
    _spec("spr", "pd_coal", "spr_panel", "06_pd_and_coal.ipynb", "k2",
          defaults="SPR_DEFAULTS"),
    _spec("coal", "pd_coal", "coal_panel", "06_pd_and_coal.ipynb", "k2",
          {"k1", "k2", "k", "step", "sensing"}, "COAL_DEFAULTS"),
    _spec("coal_map", "pd_coal", "coal_map_panel", "06_pd_and_coal.ipynb", "k",
          {"k", "phase"}, "COAL_MAP_DEFAULTS"),
    _spec("new_controller", "new_controller", "new_controller_panel",
          "07_new_controller.ipynb", "gamma",
          {"b1", "b2", "gamma", "h", "l", "sensing", "sample_rate", "scenario"}, "DEFAULTS"),
    _spec("mismatch", "future_work", "mismatch_panel",
          "08_conclusions_and_future_work.ipynb", "scale", {"controller", "scale"},
          "MISMATCH_DEFAULTS"),
    _spec("integrator", "future_work", "integrator_panel",
          "08_conclusions_and_future_work.ipynb", "sample_rate", {"sample_rate", "sensing"},
          "INTEGRATOR_DEFAULTS"),
    _spec("benchmark", "benchmark", "benchmark_panel", "09_compensator_benchmark.ipynb",
          "controller", {"task", "controller", "tuning", "rig"}, "DEFAULTS"),
    _spec("observer", "future_work", "observer_panel", "10_future_work_done.ipynb", "q",
          {"controller", "q"}, "OBSERVER_DEFAULTS"),
)}


def get(name: str) -> PanelSpec:
    """The :class:`PanelSpec` called ``name``; ValueError listing the names if there is none.

    Examples
    --------
    >>> get("pid").builder_name
    'pid_panel'
    >>> get("nope")
    Traceback (most recent call last):
    ...
    ValueError: no panel named 'nope'; the panels are: steady_state, stribeck, ...
    """
    try:
        return ALL[name]
    except KeyError:
        raise ValueError(f"no panel named {name!r}; the panels are: {', '.join(ALL)}") from None
