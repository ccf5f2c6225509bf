"""Speed of the simulation core: `python benchmarks/run.py [--quick] [--json FILE]`.

Measures on this machine (medians of repeated runs) a 10 s closed loop at
5 kHz with the dynamic-feedback controller and quantised sensing (velocity
every 25 cycles, a = 60) in both engines side by side — the Python loop and
the compiled kernel (frictionlib.simulation.kernel) — their speed-up and agreement,
against the same loop with the plant integrated by scipy's Radau (rtol 1e-10,
analytic Jacobian), and the max |Δx| to Radau under ideal sensing; batches of
1 to 1 000 such runs on all cores, a 50 × 50 gain map of 3 s runs, and the
first compiled call in a fresh process with the warm cache and cold; the same run on the
elasto-plastic and GMS plants in both engines, and the elasto-plastic plant against Radau;
every plant option of params.Rig (delay, compliant belt, ripple, amplifier and encoder
faults) against the plain compiled run of the same scenario.
Prints a Markdown table and writes the same figures to a JSON file. What a learner waits
for after moving a slider is measured in a real browser by ``benchmarks/latency.py`` (the
README's panel latency table); ``--panels`` here times the panels' Python side only.
Speed is reported here, never asserted in tests.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import platform
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

import frictionlib as fl
from frictionlib.controllers import DynamicFeedback


class RadauPlant:
    """Reference integrator: the cart with LuGre friction stepped by solve_ivp(Radau)."""

    def __init__(self, friction=None, cart=None, rtol=1e-10, atol=1e-14):
        self.fr = friction or fl.LuGre()
        self.cart = cart or fl.Cart()
        self.rtol, self.atol = rtol, atol

    def _g_sigma0(self, v):
        fr = self.fr
        return fr.Fc + (fr.Fs - fr.Fc) * math.exp(-(v / fr.vs) ** 2)

    def _rhs(self, t, y, f):
        fr, m = self.fr, self.cart.m
        _, v, z = y
        p = abs(v) * fr.sigma0 / self._g_sigma0(v)
        zdot = v - p * z
        return [v, (f - fr.sigma0 * z - fr.sigma1 * zdot - fr.sigma2 * v) / m, zdot]

    def _jac(self, t, y, f):
        fr, m = self.fr, self.cart.m
        _, v, z = y
        g0 = self._g_sigma0(v)
        dg0 = -(fr.Fs - fr.Fc) * 2 * v / fr.vs ** 2 * math.exp(-(v / fr.vs) ** 2)
        p = abs(v) * fr.sigma0 / g0
        dp = fr.sigma0 * (math.copysign(1.0, v) * g0 - abs(v) * dg0) / g0 ** 2 if v else 0.0
        dzdot_dv, dzdot_dz = 1.0 - dp * z, -p
        return [[0.0, 1.0, 0.0],
                [0.0, (-fr.sigma1 * dzdot_dv - fr.sigma2) / m,
                 (-fr.sigma0 - fr.sigma1 * dzdot_dz) / m],
                [0.0, dzdot_dv, dzdot_dz]]

    def step(self, x, v, z, f, dt):
        sol = solve_ivp(self._rhs, (0.0, dt), [x, v, z], method="Radau", rtol=self.rtol,
                        atol=self.atol, jac=self._jac, args=(f,))
        return tuple(float(c) for c in sol.y[:, -1])


class RadauElastoPlasticPlant(RadauPlant):
    """Reference integrator for the elasto-plastic cart: its model's own ż
    (:func:`frictionlib.friction.ep_zdot`, not the plant's scalar code) by Radau, numerical
    Jacobian."""

    _jac = None  # Radau's finite differences

    def __init__(self, friction=None, cart=None, rtol=1e-10):
        super().__init__(friction or fl.ElastoPlastic(), cart, rtol)
        self.atol = [1e-12, 1e-10, 1e-15]  # x ~ 0.1 m, v ~ 0.3 m/s, z ~ 1e-5 m

    def _rhs(self, t, y, f):
        fr, m = self.fr, self.cart.m
        _, v, z = y
        zdot = float(fl.friction.ep_zdot(fr, z, v))
        return [v, (f - fr.sigma0 * z - fr.sigma1 * zdot - fr.sigma2 * v) / m, zdot]


def closed_loop(sensing, plant=None, duration=10.0, engine="python", plant_friction=None):
    controller = DynamicFeedback.from_poles(-10 + 10j)
    return fl.simulate(controller, fl.Step(0.1), duration, 5000.0, sensing=sensing, plant=plant,
                       engine=engine, friction=fl.LuGre(), plant_friction=plant_friction)


def timed(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def grid_controllers(n):
    """n dynamic-feedback controllers over a γ × pole grid (−4…−12 ± same i, γ = 10⁸…10¹⁰)."""
    gammas = np.logspace(8, 10, 10)
    poles = np.linspace(4.0, 12.0, max(1, -(-n // len(gammas))))
    combos = [(g, b) for b in poles for g in gammas][:n]
    return [DynamicFeedback.from_poles(complex(-b, b), gamma=float(g)) for g, b in combos]


def _max_dx(a, b):
    return float(np.max(np.abs(a.x.to_numpy() - b.x.to_numpy())))


def timed_cpu(fn, repeats):
    """Median wall time [s], median CPU time of this process [s] (all threads), and the result.

    On a machine shared with other work the wall time includes waiting for a core; the CPU
    time does not, so it says what an idle machine would give.
    """
    walls, cpus = [], []
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus), out


def _load():
    """1-minute load average (other processes competing for the cores)."""
    import os
    return os.getloadavg()[0]


def bench_single(repeats, radau_seconds):
    """The 10 s run at 5 kHz in both engines, side by side, and both against Radau."""
    quantised = fl.Sensing.quantised(velocity_every=25, filter_a=60.0)
    closed_loop(quantised, duration=0.1, engine="compiled")  # load (or compile) the kernel
    t_fast, py = timed(lambda: closed_loop(quantised), repeats)
    t_comp, cpu_comp, co = timed_cpu(lambda: closed_loop(quantised, engine="compiled"),
                                     4 * repeats)
    dx_engines = _max_dx(py.data, co.data)
    same_codes = bool((py.data.u == co.data.u).all() and (py.data.x_meas == co.data.x_meas).all())
    speedup = t_fast / t_comp
    t_fast_short, _ = timed(lambda: closed_loop(quantised, duration=radau_seconds), repeats)
    t_radau, _ = timed(lambda: closed_loop(quantised, RadauPlant(), radau_seconds), 1)
    ideal = fl.Sensing.ideal()
    radau_ideal = closed_loop(ideal, RadauPlant(), radau_seconds).data
    dx = _max_dx(closed_loop(ideal, duration=radau_seconds).data, radau_ideal)
    dx_comp = _max_dx(closed_loop(ideal, duration=radau_seconds, engine="compiled").data,
                      radau_ideal)
    ratio = t_radau / t_fast_short
    # the compiled engine on the same quantised run of radau_seconds, for its ratio to Radau
    t_comp_short, _, _ = timed_cpu(lambda: closed_loop(quantised, duration=radau_seconds,
                                                       engine="compiled"), 4 * repeats)
    ratio_compiled = t_radau / t_comp_short
    figures = {"single_run_10s_5kHz_quantised_s": t_fast,
               "compiled_single_run_10s_5kHz_quantised_s": t_comp,
               "compiled_single_run_10s_5kHz_quantised_cpu_s": cpu_comp,
               "load_average_1min_at_single_run": _load(),
               "speedup_compiled_over_python_loop": speedup,
               "max_abs_dx_compiled_vs_python_quantised_m": dx_engines,
               "identical_dac_codes_and_encoder_counts": same_codes,
               f"library_loop_{radau_seconds:g}s_s": t_fast_short,
               f"radau_loop_{radau_seconds:g}s_s": t_radau,
               "speed_ratio_radau_over_library": ratio,
               "speed_ratio_radau_over_compiled": ratio_compiled,
               f"max_abs_dx_ideal_{radau_seconds:g}s_m": dx,
               f"max_abs_dx_compiled_ideal_{radau_seconds:g}s_m": dx_comp}
    rows = [("1-minute load average when this section ran (other work on the cores)",
             f"{figures['load_average_1min_at_single_run']:.1f}", "", None),
            (f"single run: 10 s, 5 kHz, dynamic feedback, quantised, Python loop (median of "
             f"{repeats})", f"{t_fast:.3f} s", "≤ 0.25 s", t_fast <= 0.25),
            (f"same run, compiled engine, warm (median of {4 * repeats}; CPU time in "
             "parentheses)", f"{t_comp * 1e3:.1f} ms ({cpu_comp * 1e3:.1f} ms)", "≤ 15 ms",
             t_comp <= 0.015),
            ("speed-up compiled / Python loop (same run, same process)", f"{speedup:.0f}×",
             "≥ 15×", speedup >= 15),
            ("compiled vs Python loop: max |Δx|; DAC codes and encoder counts",
             f"{dx_engines:.1e} m; {'identical' if same_codes else '**differ**'}",
             "≤ 1e-12 m; identical", dx_engines <= 1e-12 and same_codes),
            (f"Python loop, {radau_seconds:g} s", f"{t_fast_short:.3f} s", "", None),
            (f"same loop, plant by Radau (rtol 1e-10, analytic Jacobian), {radau_seconds:g} s",
             f"{t_radau:.2f} s", "", None),
            ("ratio Radau / Python loop", f"{ratio:.0f}×", "≥ 50×", ratio >= 50),
            (f"ratio Radau / compiled engine (the same {radau_seconds:g} s run)",
             f"{ratio_compiled:.0f}×", "≥ 50×", ratio_compiled >= 50),
            (f"max |Δx| Python loop vs Radau, ideal sensing, {radau_seconds:g} s",
             f"{dx * 1e6:.3f} µm", "≤ 2 µm", dx <= 2e-6),
            (f"max |Δx| compiled engine vs Radau, ideal sensing, {radau_seconds:g} s",
             f"{dx_comp * 1e6:.3f} µm", "≤ 2 µm", dx_comp <= 2e-6)]
    return figures, rows


def bench_rig(repeats):
    """Each plant option of params.Rig against the plain compiled run of the same scenario.

    The scenario: C-O-A-L at 3 kHz, velocity every 10 cycles filtered (a = 80), quantised
    sensing, 20 s of 0.1 sin t, every 10th sample recorded (so that the loop, not building the
    record, is what is timed); the issue's target: each option at most 2x the plain run.
    """
    from frictionlib.controllers import COAL
    from frictionlib.params import Amplifier, EncoderFaults, Rig, Ripple, Transmission

    options = {"plain": None, "delay 1 ms": Rig(delay=1e-3),
               "delay 2.5 periods": Rig(delay=2.5 / 3000),
               "compliant belt": Rig(transmission=Transmission()),
               "friction ripple": Rig(ripple=Ripple()),
               "amplifier faults": Rig(amplifier=Amplifier(0.05, 0.1, -0.05)),
               "encoder faults": Rig(encoder_faults=EncoderFaults(rate=0.01, seed=1))}
    sensing = fl.Sensing.quantised(velocity_every=10, filter_a=80.0)

    def run(rig):
        return fl.simulate(COAL(), fl.Sine(0.1, 1.0), 20.0, 3000.0, sensing=sensing, rig=rig,
                           engine="compiled", record_every=10)

    for rig in options.values():  # compile and load every plant kind first
        run(rig)
    figures, rows, plain = {}, [], None
    for name, rig in options.items():
        t, _ = timed(lambda rig=rig: run(rig), repeats)
        plain = t if plain is None else plain
        ratio = t / plain
        key = name.replace(" ", "_").replace(".", "_")
        figures[f"rig_{key}_20s_3kHz_s"] = t
        figures[f"rig_{key}_ratio"] = ratio
        rows.append((f"rig option: {name} (C-O-A-L, 20 s at 3 kHz, compiled)",
                     f"{t * 1e3:.1f} ms ({ratio:.2f}x plain)",
                     "≤ 2x the plain run" if name != "plain" else "",
                     None if name == "plain" else ratio <= 2.0))
    return figures, rows


def bench_plant_models(repeats, radau_seconds):
    """The run of bench_single on the models after LuGre as the plant (the controller keeps
    its LuGre model): both engines, and the elasto-plastic plant against Radau."""
    quantised = fl.Sensing.quantised(velocity_every=25, filter_a=60.0)
    figures, rows = {}, []
    for name, model in (("elasto-plastic", fl.ElastoPlastic()), ("GMS", fl.GMS())):
        key = name.replace("-", "_").lower()
        closed_loop(quantised, duration=0.1, engine="compiled", plant_friction=model)  # load
        t_py, py = timed(lambda m=model: closed_loop(quantised, plant_friction=m), repeats)
        t_co, cpu_co, co = timed_cpu(lambda m=model: closed_loop(quantised, engine="compiled",
                                                                 plant_friction=m), 4 * repeats)
        dx = _max_dx(py.data, co.data)
        same = bool((py.data.u == co.data.u).all() and (py.data.x_meas == co.data.x_meas).all())
        figures.update({f"{key}_python_loop_10s_5kHz_s": t_py,
                        f"{key}_compiled_10s_5kHz_s": t_co,
                        f"{key}_compiled_10s_5kHz_cpu_s": cpu_co,
                        f"{key}_speedup_compiled_over_python_loop": t_py / t_co,
                        f"{key}_max_abs_dx_compiled_vs_python_m": dx,
                        f"{key}_identical_codes_and_counts": same})
        rows += [(f"{name} plant: the same run, Python loop / compiled (CPU time in "
                  "parentheses)", f"{t_py:.3f} s / {t_co * 1e3:.1f} ms ({cpu_co * 1e3:.1f} ms)",
                  "", None),
                 (f"{name} plant: speed-up compiled / Python loop", f"{t_py / t_co:.0f}×",
                  "≥ 15×", t_py / t_co >= 15),
                 (f"{name} plant: compiled vs Python loop, max |Δx|; DAC codes and counts",
                  f"{dx:.1e} m; {'identical' if same else '**differ**'}",
                  "≤ 1e-12 m; identical", dx <= 1e-12 and same)]
    ideal, model = fl.Sensing.ideal(), fl.ElastoPlastic()
    t_radau, radau = timed(lambda: closed_loop(ideal, RadauElastoPlasticPlant(model),
                                               radau_seconds, plant_friction=model), 1)
    t_co, _, co = timed_cpu(lambda: closed_loop(ideal, duration=radau_seconds,
                                                engine="compiled", plant_friction=model),
                            4 * repeats)
    dx = _max_dx(co.data, radau.data)
    figures.update({f"elasto_plastic_radau_loop_{radau_seconds:g}s_s": t_radau,
                    "elasto_plastic_speed_ratio_radau_over_compiled": t_radau / t_co,
                    f"elasto_plastic_max_abs_dx_compiled_vs_radau_{radau_seconds:g}s_m": dx})
    rows += [(f"elasto-plastic plant by Radau (rtol 1e-10), ideal sensing, {radau_seconds:g} s "
              "/ compiled", f"{t_radau:.2f} s / {t_co * 1e3:.2f} ms", "", None),
             ("ratio Radau / compiled, elasto-plastic", f"{t_radau / t_co:.0f}×", "", None),
             (f"max |Δx| compiled vs Radau, elasto-plastic, ideal, {radau_seconds:g} s",
              f"{dx * 1e6:.3f} µm", "≤ 2 µm", dx <= 2e-6),
             ("GMS against Radau", "no reference: its blocks ride their thresholds (a sliding "
              "mode, a discontinuous right-hand side); tests/test_plant_models.py checks it "
              "against a 100× finer run of itself and its defining properties", "", None)]
    return figures, rows


def bench_batches(sizes, duration, record_every):
    """simulate_batch (the compiled kernel on all cores) against Python-loop single runs."""
    quantised = fl.Sensing.quantised(velocity_every=25, filter_a=60.0)
    figures, rows = {}, []
    for n in sizes:
        total, cpu, batch = timed_cpu(
            lambda n=n: fl.simulate_batch(grid_controllers(n), fl.Step(0.1), duration, 5000.0,
                                          sensing=quantised, record_every=record_every), 1)
        # Batch and single runs agree: compare up to three scenarios with the Python loop.
        worst = 0.0
        for i in sorted({0, n // 2, n - 1}):
            single = fl.simulate(grid_controllers(n)[i], fl.Step(0.1), duration, 5000.0,
                                 sensing=quantised, engine="python").data.iloc[::record_every]
            worst = max(worst, float(np.max(np.abs(batch[i].data.x.to_numpy()
                                                   - single.x.to_numpy()))))
        per = total / n
        figures[f"batch_{n}_total_s"] = total
        figures[f"batch_{n}_per_scenario_s"] = per
        figures[f"batch_{n}_cpu_per_scenario_s"] = cpu / n
        figures[f"batch_{n}_max_abs_dx_vs_single_m"] = worst
        target = n == max(sizes)
        rows.append((f"batch of {n} (compiled, {numba_threads()} threads): {duration:g} s at "
                     f"5 kHz each, total / per scenario (|Δx| vs Python loop {worst:.1e} m); "
                     "CPU per scenario, all threads", f"{total:.2f} s / {per * 1e3:.1f} ms; "
                     f"{cpu / n * 1e3:.1f} ms",
                     "≤ 4 ms per scenario" if target else "", per <= 0.004 if target else None))
    return figures, rows


def numba_threads():
    import numba
    return numba.get_num_threads()


def bench_map(n, duration=3.0):
    """An n × n gain map (dynamic feedback, pole radius × γ) of `duration` s runs at 5 kHz."""
    from frictionlib.maps import gain_map

    grid = {"pole_radius": np.linspace(4.0, 30.0, n), "gamma": np.logspace(7.0, 11.0, n)}
    sensing = fl.Sensing.quantised(velocity_every=25, filter_a=60.0)
    gain_map("dynamic_feedback", {"pole_radius": [10.0], "gamma": [1e9]}, duration=0.1,
             sensing=sensing)  # warm
    total, cpu, m = timed_cpu(lambda: gain_map("dynamic_feedback", grid, duration=duration,
                                               sample_rate=5000.0, sensing=sensing), 1)
    figures = {f"gain_map_{n}x{n}_{duration:g}s_s": total,
               f"gain_map_{n}x{n}_{duration:g}s_cpu_s": cpu,
               f"gain_map_{n}x{n}_diverged_points": int((m.diverged > 0).sum())}
    target = n >= 50
    return figures, [(f"gain map {n}×{n} (dynamic feedback, pole radius × γ), {duration:g} s "
                      "runs at 5 kHz, quantised, metrics included; CPU, all threads",
                      f"{total:.1f} s; {cpu:.1f} s",
                      "≤ 15 s" if target else "", total <= 15 if target else None)]


_FIRST_CALL = """
import time
start = time.perf_counter()
import frictionlib as fl
from frictionlib.controllers import DynamicFeedback
imported = time.perf_counter()
fl.simulate(DynamicFeedback.from_poles(-10 + 10j), fl.Step(0.1), 0.01, 5000.0,
            sensing=fl.Sensing.quantised(), engine="compiled")
single = time.perf_counter()
fl.simulate_batch([DynamicFeedback.from_poles(-10 + 10j) for _ in range(2)], fl.Step(0.1),
                  0.01, 5000.0, sensing=fl.Sensing.quantised(), engine="compiled")
batch = time.perf_counter()
print(imported - start, single - imported, batch - single)
"""


def bench_compile():
    """First compiled calls in a fresh process: with the warm disk cache, and cold."""
    import subprocess
    import sys
    import tempfile

    def fresh(env):
        out = subprocess.run([sys.executable, "-c", _FIRST_CALL], capture_output=True,
                             text=True, check=True, env=env).stdout.split()
        return [float(v) for v in out]

    import os
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    imp, warm_single, warm_batch = fresh(env)
    with tempfile.TemporaryDirectory() as cache:
        _, cold_single, cold_batch = fresh(dict(env, NUMBA_CACHE_DIR=cache))
    figures = {"import_frictionlib_s": imp, "first_compiled_call_warm_cache_s": warm_single,
               "first_batch_call_warm_cache_s": warm_batch,
               "cold_compile_single_kernel_s": cold_single,
               "cold_compile_batch_kernel_s": cold_batch}
    rows = [("`import frictionlib` in a fresh process (imports no numba)", f"{imp:.2f} s", "",
             None),
            ("first compiled call in a fresh process, warm cache (imports numba, loads the "
             "kernel)", f"{warm_single:.2f} s", "≤ 2 s", warm_single <= 2.0),
            ("first batch call after it, warm cache (loads the parallel kernel)",
             f"{warm_batch:.2f} s", "", None),
            ("cold compilation: single-run kernel / parallel batch kernel",
             f"{cold_single:.1f} s / {cold_batch:.1f} s", "", None)]
    return figures, rows


def bench_panels(repeats=3):
    """`--panels`: each panel of frictionlib.panels.ALL, build and update times.

    Per panel: the build, the update at the defaults (median of ``repeats``), the slowest
    update over every control at both ends (others at the defaults; which control; a first
    visit of a choice that a panel caches counts as it is), and the main control moved
    through its widget. Each time includes drawing the figure once on its Agg canvas (outside
    a kernel the panels do not draw by themselves); sending the PNG to a browser is not in
    it. Targets: 250 ms for an update (the course's budget).
    """
    import os

    import matplotlib
    matplotlib.use("Agg")

    from frictionlib.panels import ALL
    from frictionlib.widgets import control_extremes

    def drawn(plot, action):
        """Seconds for ``action()`` plus one draw of the figure (what a learner waits for)."""
        render = getattr(plot, "render", None) or plot.fig.canvas.draw
        start = time.perf_counter()
        action()
        render()
        return time.perf_counter() - start

    # Load the compiled engine (if numba is there) before timing: its first call pays
    # for loading the kernel, which would otherwise be charged to whichever panel came first.
    fl.simulate(fl.controllers.PD(64.0, 11.4), fl.Step(0.01), 0.01, 250.0)
    # Wall times on a shared machine: the load beside them says how far to trust them.
    load = os.getloadavg()[0]
    figures = {"panels_load_average_1min": load}
    rows = [(f"load average (1 min) at the start, {os.cpu_count()} cores", f"{load:.2f}", "",
             None)]
    for name, spec in ALL.items():
        builder = spec.builder  # imports the panel's module (not part of a build)
        start = time.perf_counter()
        _, update = builder()
        build = time.perf_counter() - start
        plot, defaults = update.plot, {k: w.value for k, w in update.controls.items()}
        t_default = statistics.median(
            drawn(plot, lambda: update(**defaults)) for _ in range(repeats))  # noqa: B023
        worst, worst_at = 0.0, ""
        for key, control in update.controls.items():
            for value in control_extremes(control):
                elapsed = drawn(plot, lambda: update(**{**defaults, key: value}))  # noqa: B023
                if elapsed > worst:
                    worst, worst_at = elapsed, f"{key} = {value:.4g}" if isinstance(
                        value, float) else f"{key} = {value!r}"
        main = update.controls[spec.main]
        target = next(v for v in reversed(control_extremes(main)) if v != defaults[spec.main])
        t_main = drawn(plot, lambda: setattr(main, "value", target))  # noqa: B023
        main.value = defaults[spec.main]
        figures.update({f"panel_{name}_build_s": build, f"panel_{name}_default_update_s":
                        t_default, f"panel_{name}_worst_update_s": worst,
                        f"panel_{name}_main_control_s": t_main})
        kind = "on release" if spec.main in spec.expensive else "while dragging"
        rows += [(f"panel {name} ({spec.notebook}): build", f"{build * 1e3:.0f} ms", "", None),
                 (f"panel {name}: update at the defaults (median of {repeats})",
                  f"{t_default * 1e3:.0f} ms", "≤ 250 ms", t_default <= 0.25),
                 (f"panel {name}: slowest control end ({worst_at})", f"{worst * 1e3:.0f} ms",
                  "≤ 250 ms", worst <= 0.25),
                 (f"panel {name}: main control {spec.main} moved {kind}, through the widget",
                  f"{t_main * 1e3:.0f} ms", "≤ 250 ms", t_main <= 0.25)]
    return figures, rows


def bench_idim(repeats=3):
    """`--panels`: notebook 05's IDIM-LS fit and prediction on EMPS (if its files are present)."""
    from frictionlib import datasets
    from frictionlib import identification as idf

    try:
        est, val = datasets.load_emps("estimation"), datasets.load_emps("validation")
    except FileNotFoundError:
        return {}, [("IDIM-LS on EMPS", "not measured (EMPS files absent: set "
                     f"${datasets.EMPS_ENV_VAR})", "", None)]

    def fit_and_predict():
        for asymmetric in (False, True):
            fit = idf.idim_ls(est.t, est.qm, est.force, asymmetric=asymmetric)
            idf.idim_predict(fit, val.t, val.qm, val.force)

    t, _ = timed(fit_and_predict, repeats)
    return ({"idim_emps_fit_and_predict_s": t},
            [(f"IDIM-LS on EMPS, symmetric and asymmetric, fit + prediction (median of "
              f"{repeats})", f"{t:.2f} s", "≤ 10 s", t <= 10.0)])


def bench_suite():
    """Wall time of `python -m pytest` and each notebook's nbmake time."""
    import re
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parent.parent
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "--durations=0",
                           "-p", "no:cacheprovider"], cwd=root, capture_output=True, text=True)
    total = time.perf_counter() - start
    figures = {"suite_total_s": total, "suite_exit_code": proc.returncode}
    rows = [(f"`python -m pytest` (exit code {proc.returncode})", f"{total:.0f} s", "≤ 5 min",
             total <= 300 and proc.returncode == 0)]
    for line in proc.stdout.splitlines():
        m = re.match(r"\s*([\d.]+)s call\s+(notebooks/\S+\.ipynb)", line)
        if m:
            figures[f"nbmake_{m.group(2)}_s"] = float(m.group(1))
            rows.append((f"nbmake {m.group(2)}", f"{float(m.group(1)):.1f} s", "≤ 60 s",
                         float(m.group(1)) <= 60))
    return figures, rows


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true",
                        help="1 s Radau loop, 3 repeats, batches of 1 and 100 over 1 s")
    parser.add_argument("--suite", action="store_true", help="also time `python -m pytest`")
    parser.add_argument("--panels", action="store_true",
                        help="only the interactive costs: every panel of frictionlib.panels.ALL "
                             "(build, update, slowest control end, main control through its "
                             "widget) and notebook 05's IDIM-LS on EMPS; figures to panels.json "
                             "beside this file unless --json")
    parser.add_argument("--json", default=str(pathlib.Path(__file__).with_name("results.json")))
    args = parser.parse_args()
    figures = {"machine": platform.platform(), "python": platform.python_version(),
               "date": time.strftime("%Y-%m-%d")}
    rows = []
    sections = [lambda: bench_single(3 if args.quick else 5, 1.0 if args.quick else 10.0),
                lambda: bench_plant_models(3 if args.quick else 5, 0.5 if args.quick else 2.0),
                lambda: bench_batches((1, 100) if args.quick else (1, 100, 1000),
                                      1.0 if args.quick else 10.0, 10),
                lambda: bench_map(10 if args.quick else 50),
                lambda: bench_rig(3 if args.quick else 7),
                bench_compile]
    if args.suite:
        sections.append(bench_suite)
    if args.panels:  # quick on its own, and kept apart from the simulation core's figures
        sections = [bench_panels, bench_idim]
        if args.json == parser.get_default("json"):
            args.json = str(pathlib.Path(__file__).with_name("panels.json"))
    for section in sections:
        f, r = section()
        figures.update(f)
        rows.extend(r)
    print("| measurement | value | target | met |\n|---|---|---|---|")
    for name, value, target, met in rows:
        mark = "" if met is None else ("yes" if met else "**no**")
        print(f"| {name} | {value} | {target} | {mark} |")
    pathlib.Path(args.json).write_text(json.dumps(figures, indent=2))
    print(f"\n(figures written to {args.json})")


if __name__ == "__main__":
    main()
