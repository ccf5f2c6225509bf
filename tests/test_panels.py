"""The panel contract, one parametrised test over ``frictionlib.panels.ALL``.

Every panel of every notebook: builds with its defaults; every control at both
ends of its range runs without an exception and without a warning (warnings
are errors in this module); moving a control changes the figure; sliders that
run a simulation act on release, cheap ones follow the drag. nbmake does not
see exceptions raised inside widget callbacks, so this is where a broken
panel is caught. Physics and wording of single panels live in
``tests/test_panels_<module>.py``; speed is measured by ``benchmarks/run.py
--panels``, never asserted here.
"""

import ast
import itertools
import json
from pathlib import Path

import ipywidgets as widgets
import numpy as np
import pytest
from conftest import PANEL_ERROR_MARK, REPO_ROOT

import frictionlib.panels as panels
from frictionlib.widgets import control_extremes, snapshots_equal

#: Every warning is an error here, except the engine's once-per-process install hint (numba
#: absent: the Python loop runs, slower but the same numbers), which says nothing about a panel.
pytestmark = pytest.mark.filterwarnings("error",
                                        "ignore::frictionlib.simulation.EngineWarning")

NAMES = list(panels.ALL)
SLIDERS = (widgets.FloatSlider, widgets.IntSlider, widgets.FloatLogSlider)
#: Panels whose every combination of control ends is run too, when there are at most this
#: many combinations (2⁶; the new controller's 8 controls give 2⁷·3: its corners that matter
#: are in tests/test_panels_new_controller.py).
MAX_CORNERS = 64


def _state(plot):
    """What the figure shows: every line's data and every axes' title."""
    return plot.snapshot(), [ax.get_title() for ax in plot.fig.axes]


def _same(a, b):
    return snapshots_equal(a[0], b[0]) and a[1] == b[1]


def _values(update):
    return {name: w.value for name, w in update.controls.items()}


def _check_status(box, where):
    assert box.status.value, f"{where}: empty status line"
    assert PANEL_ERROR_MARK not in box.status.value, f"{where}: {box.status.value}"


@pytest.fixture(scope="module", params=NAMES)
def built(request):
    """(spec, box, update, the widgets' values at build time) for one panel.

    Built here, not taken from conftest's shared ``built_panel``, so that the build itself
    runs under this module's warnings-as-errors and with untouched widgets.
    """
    spec = panels.ALL[request.param]
    box, update = spec.build()
    return spec, box, update, _values(update)


def test_the_registry_lists_every_panel_builder_once():
    found = set()
    for path in sorted(Path(panels.__file__).parent.glob("*.py")):
        tree = ast.parse(path.read_text())
        found |= {(path.stem, node.name) for node in tree.body
                  if isinstance(node, ast.FunctionDef) and node.name.endswith("_panel")}
    registered = [(s.module, s.builder_name) for s in panels.ALL.values()]
    assert len(set(registered)) == len(registered), "a builder is registered twice"
    assert set(registered) == found


@pytest.mark.parametrize("name", NAMES)
def test_the_notebook_of_each_panel_builds_it(name):
    spec = panels.ALL[name]
    assert spec.name == name
    path = REPO_ROOT / "notebooks" / spec.notebook
    assert path.is_file(), f"{name}: no notebook {spec.notebook}"
    code = "\n".join("".join(c["source"]) for c in json.loads(path.read_text())["cells"]
                     if c["cell_type"] == "code")
    assert f"{spec.builder_name}(" in code, f"{spec.notebook} does not call {spec.builder_name}"


def test_get_names_what_there_is():
    assert panels.get("coal") is panels.ALL["coal"]
    with pytest.raises(ValueError, match="steady_state, stribeck"):
        panels.get("Coal")
    with pytest.raises(ValueError, match="ipynb"):
        panels.PanelSpec("x", "start", "steady_state_panel", "00_start_here", "Fc")


def test_builds_with_its_defaults(built):
    spec, box, update, initial = built
    assert isinstance(box, widgets.VBox)
    assert box.controls is update.controls and update.plot.output in box.children
    assert spec.main in update.controls, f"{spec.name}: main control {spec.main!r} missing"
    assert spec.expensive <= set(update.controls), spec.expensive - set(update.controls)
    assert set(spec.needs) <= set(update.controls)
    for name, w in update.controls.items():
        if isinstance(w, SLIDERS):
            low, high = control_extremes(w)
            assert low <= w.value <= high, name
    published = spec.default_values
    if published is not None:
        assert set(published) == set(update.controls)
        for name, value in published.items():
            if isinstance(value, str):
                assert initial[name] == value, name
            else:  # log sliders hold base**x: equal to the default within rounding
                assert initial[name] == pytest.approx(value, rel=1e-9), name
    out = update(**initial)
    assert isinstance(out, dict) and out
    snap, _ = _state(update.plot)
    assert any(len(x) > 0 for x, _ in snap.values()), f"{spec.name}: nothing drawn"
    _check_status(box, f"{spec.name} at its defaults")


def test_every_control_at_both_extremes_runs_and_changes_the_figure(built):
    spec, box, update, initial = built
    unchanged = []
    for name, control in update.controls.items():
        base = {**initial, **spec.needs.get(name, {})}
        update(**base)
        before = _state(update.plot)
        moved = False
        for value in control_extremes(control):
            if value == base[name]:
                continue
            out = update(**{**base, name: value})
            where = f"{spec.name}: {name} = {value!r}"
            assert isinstance(out, dict), where
            _check_status(box, where)
            moved |= not _same(before, _state(update.plot))
        if not moved and any(v != base[name] for v in control_extremes(control)):
            unchanged.append(name)
    update(**initial)
    assert not unchanged, f"{spec.name}: the figure did not change when moving {unchanged}"


def test_every_combination_of_extremes_runs(built):
    spec, box, update, initial = built
    names = list(update.controls)
    ends = [control_extremes(update.controls[n]) for n in names]
    if np.prod([len(e) for e in ends]) > MAX_CORNERS:
        pytest.skip(f"{spec.name}: {np.prod([len(e) for e in ends])} combinations")
    for combo in itertools.product(*ends):
        out = update(**dict(zip(names, combo)))
        assert isinstance(out, dict)
        _check_status(box, f"{spec.name} at {combo}")
    update(**initial)


def test_expensive_sliders_wait_for_release_cheap_ones_follow(built):
    spec, _, update, _ = built
    for name, w in update.controls.items():
        if isinstance(w, SLIDERS):
            expected = name not in spec.expensive
            assert w.continuous_update is expected, (
                f"{spec.name}.{name}: continuous_update={w.continuous_update}, but it is "
                f"{'expensive' if name in spec.expensive else 'cheap'}")


def test_moving_the_main_control_goes_through_the_callback(built):
    spec, box, update, initial = built
    update(**initial)
    before = _state(update.plot)
    control = update.controls[spec.main]
    target = next(v for v in reversed(control_extremes(control)) if v != initial[spec.main])
    try:
        control.value = target
        assert not _same(before, _state(update.plot)), f"{spec.name}: {spec.main} moved nothing"
        _check_status(box, f"{spec.name}: {spec.main} → {target!r} through the widget")
    finally:
        control.value = initial[spec.main]


# -- panels that answer a move with a quick figure first (only where a figure is sent) -----

def test_the_live_map_levels_run_every_cell_once():
    from frictionlib.panels.pd_coal import _coal_map_passes, _coarse_fill
    for cells in (2, 4, 6, 8, 16):
        runs = [(r, c) for sets, _ in _coal_map_passes(cells) for rows, cols in sets
                for r in rows for c in cols]
        assert sorted(runs) == [(r, c) for r in range(cells) for c in range(cells)], cells
    levels = _coal_map_passes(8)
    assert [stride for _, stride in levels] == [4, 2, 1]
    assert sum(rows.size * cols.size for rows, cols in levels[0][0]) == 4   # 4 of 64 first
    error = np.arange(64.0).reshape(8, 8)
    coarse = _coarse_fill(error, 8, 4)
    assert coarse.shape == (8, 8) and np.all(coarse[:4, :4] == error[0, 0])


def test_a_refining_panel_sends_its_quick_figures_first_and_ends_on_the_exact_one(
        monkeypatch):
    import frictionlib.widgets as fw
    from frictionlib.panels.pd_coal import coal_map_panel
    from frictionlib.panels.phenomena import stick_slip_panel

    box, update = coal_map_panel(cells=4)
    exact = update(k=1e-3, phase=0.0)["error_pct"]       # outside a kernel: the full map only
    monkeypatch.setattr(fw, "_in_ipython", lambda: True)
    fw.callback_log(clear=True)
    update.controls["k"].value = 1e-2
    (record,) = fw.callback_log()
    assert record["figures"] == 2                         # every other gain, then all 16 runs
    out = update(k=1e-3, phase=0.0)                       # kept: drawn at once, the same map
    assert out["cached"] and np.array_equal(out["error_pct"], exact, equal_nan=True)

    box, update = stick_slip_panel()
    monkeypatch.setattr(fw, "_in_ipython", lambda: False)
    plain = update(stiffness=60.0, pull_rate=0.02)
    monkeypatch.setattr(fw, "_in_ipython", lambda: True)
    fw.callback_log(clear=True)
    update.controls["stiffness"].value = 60.0
    update.controls["pull_rate"].value = 0.02
    assert [r["figures"] for r in fw.callback_log()][-1] == 2   # the quick run, then the 2 ms
    refined = update(stiffness=60.0, pull_rate=0.02)
    assert refined["breakaway_mean"] == plain["breakaway_mean"]   # the answer is the 2 ms run's
    assert "quick run" not in box.status.value


def test_the_observer_panel_trades_lag_for_noise_with_q():
    # issue 26 item 5: the Kalman observer's process noise q as a slider (notebook 10)
    from frictionlib.panels.future_work import OBSERVER_Q_RANGE, observer_panel

    box, update = observer_panel()
    name = update.controls["controller"].options[0]
    low, high = update(name, OBSERVER_Q_RANGE[0]), update(name, OBSERVER_Q_RANGE[1])
    # a larger q trusts the counts more: a faster observer with more noise in v̂. Its slowest
    # mode grows with q (by ×6.8 over these five decades at 5 kHz); ×3 is far from any
    # rounding and fails if the slider stopped reaching the observer. (The lag is not
    # monotonic: at a small q the model's prediction leads, a negative lag.)
    assert high["bandwidth"] > 3 * low["bandwidth"]
    assert high["kalman"]["noise_mps"] > low["kalman"]["noise_mps"]
    assert all(np.isfinite(out["kalman"]["lag_s"]) for out in (low, high))
    # the thesis's estimate does not depend on q: the same run both times, bit for bit
    assert low["thesis"] == high["thesis"]
    assert "m²/s⁵" in box.status.value and "nan" not in box.status.value
