"""How soon the library answers when a run must not go on: `python benchmarks/responsiveness.py`.

The times the tests used to assert (issue 22, item 7: a test asserts what was done, never how
long it took), measured here and reported:

- **refusals and failures**: each row of ``tests/test_reliability.py``'s table (a duration typed
  in ms, a long run, a high rate, a NaN or impossible initial state, a number as reference, a
  controller that returns no voltage or raises), timed in a fresh Python once numba's kernel
  is loaded: seconds from the call to its exception (or its return);
- **Ctrl-C**: a long run (single, streamed, batch, gain map) interrupted with SIGINT one second
  after it started: seconds from the signal to the ``SimulationInterrupted`` caught in the
  child (``time.time()`` on both sides, one machine clock);
- **the grader's limit**: ``frictionlib.course.execute_notebook`` on notebook 00 as handed out,
  and on a copy with an endless cell under a 20 s limit: how long each took and how far past
  the limit the endless one was stopped.

Prints a Markdown table and writes the figures to ``benchmarks/responsiveness.json`` (``--json``
elsewhere), with the machine's load average before and after (other work on the cores slows
every figure down). ``--repeats N`` repeats the Ctrl-C runs (median and range).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]

PRELUDE = """
    import json, math, sys, time
    import numpy as np
    import frictionlib as fl
    from frictionlib.controllers import PD
    from frictionlib.references import Step

    def timed(call):
        t0 = time.perf_counter()
        try:
            call()
            outcome = "returned"
        except BaseException as error:
            outcome = type(error).__name__
        return {"outcome": outcome, "seconds": time.perf_counter() - t0}

    # load numba and the kernel once, so that the times are the calls' own
    fl.simulate(PD(64.0, 11.4), Step(0.1), 0.01, 1000.0, engine="compiled")
"""

ROWS = """
    class Returns:
        def __init__(self, value):
            self.value = value
        def reset(self, dt):
            pass
        def update(self, t, x_meas, v_est, ref):
            return self.value if t >= 0.25 else 0.0

    class Raises:
        def reset(self, dt):
            pass
        def update(self, t, x_meas, v_est, ref):
            return {}["gain"] if t >= 0.25 else 0.0

    rows = {}
    for engine in ("python", "compiled"):
        pd_ = lambda: PD(64, 11.4)
        calls = {
            "duration typed in ms (1e5 s at 5 kHz)": lambda: fl.simulate(
                pd_(), Step(0.1), duration=1e5, sample_rate=5000, engine=engine),
            "long run (2e4 s at 5 kHz)": lambda: fl.simulate(
                pd_(), Step(0.1), duration=2e4, sample_rate=5000, engine=engine),
            "high rate (1 s at 10 MHz)": lambda: fl.simulate(
                pd_(), Step(0.1), duration=1.0, sample_rate=1e7, engine=engine),
            "NaN initial state": lambda: fl.simulate(
                pd_(), Step(0.1), 1.0, 1000.0, initial_state=(math.nan, 0, 0), engine=engine),
            "deflection beyond Property 1": lambda: fl.simulate(
                pd_(), Step(0.1), 1.0, 1000.0, initial_state=(0, 0, 1.0), engine=engine),
            "a number as the reference (1 s at 1 kHz, runs)": lambda: fl.simulate(
                pd_(), 0.1, 1.0, 1000, engine=engine),
        }
        for name, call in calls.items():
            rows[f"{name} [{engine}]"] = timed(call)
    for name, value in (("None", None), ("a string", "1.5"), ("an array", np.array([1.0, 2.0]))):
        rows[f"update returns {name} at t = 0.25 s [python]"] = timed(
            lambda: fl.simulate(Returns(value), Step(0.1), 1.0, 1000.0))
    rows["update raises at t = 0.25 s [python]"] = timed(
        lambda: fl.simulate(Raises(), Step(0.1), 1.0, 1000.0))
    print(json.dumps(rows))
"""

INTERRUPTED = """
    import json, sys, time
    import frictionlib as fl
    from frictionlib.controllers import DynamicFeedback
    from frictionlib.maps import gain_map
    from frictionlib.simulation import SimulationInterrupted

    engine, what, folder = sys.argv[1], sys.argv[2], sys.argv[3]
    S = fl.Sensing.quantised(velocity_every=25, filter_a=60.0)
    make = lambda: DynamicFeedback.from_poles(-10 + 10j)
    kw = dict(engine=engine, sensing=S, max_substep=1e-6, record_every=10)
    fl.simulate(make(), fl.Step(0.1), 0.01, 5000.0, **kw)  # load the kernels first
    fl.simulate_batch([make(), make()], fl.Step(0.1), 0.01, 5000.0, **kw)
    print("ready", flush=True)
    out = {}
    try:
        if what == "single":
            fl.simulate(make(), fl.Step(0.1), 200.0, 5000.0, **kw)
        elif what == "stream":
            fl.simulate(make(), fl.Step(0.1), 200.0, 5000.0, stream_to=folder, **kw)
        elif what == "batch":
            fl.simulate_batch([make(), make(), make()], fl.Step(0.1), 200.0, 5000.0, **kw)
        else:
            grid = {"pole_radius": [10.0, 14.0, 20.0, 28.0, 40.0, 56.0], "gamma": [1e8, 1e9]}
            gain_map("dynamic_feedback", grid, duration=120.0, sample_rate=50000.0,
                     engine=engine, block=2)
        out["finished"] = time.time()
    except SimulationInterrupted:
        out["caught"] = time.time()
    print(json.dumps(out))
"""

INTERRUPTS = [("python", "single"), ("compiled", "single"), ("python", "stream"),
              ("compiled", "stream"), ("python", "batch"), ("compiled", "batch"),
              ("compiled", "map")]


def load_average():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def refusal_rows():
    """{row: {"outcome", "seconds"}} of the reliability table, in a fresh Python."""
    code = textwrap.dedent(PRELUDE) + textwrap.dedent(ROWS)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-3000:])
    return json.loads(done.stdout.strip().splitlines()[-1])


def interrupt_latency(engine, what):
    """Seconds from SIGINT (one second after the run started) to the exception caught."""
    with tempfile.TemporaryDirectory() as folder:
        proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(INTERRUPTED), engine,
                                 what, str(pathlib.Path(folder) / "run")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                cwd=ROOT)
        try:
            if proc.stdout.readline().strip() != "ready":
                raise RuntimeError(proc.stderr.read()[-3000:])
            time.sleep(1.0)
            sent = time.time()
            proc.send_signal(signal.SIGINT)
            stdout, stderr = proc.communicate(timeout=300)
        finally:
            proc.kill()
    report = json.loads(stdout.strip().splitlines()[-1])
    if "caught" not in report:
        raise RuntimeError(f"{engine} {what}: not interrupted: {report} {stderr[-2000:]}")
    return report["caught"] - sent


def grading(limit=20.0):
    """The grader's execution of notebook 00 as handed out, and of an endless copy."""
    import nbformat

    from frictionlib import course

    nb = nbformat.read(ROOT / "notebooks" / "00_start_here.ipynb", as_version=4)
    plain = course.execute_notebook(nb, timeout=120.0)
    endless = nbformat.read(ROOT / "notebooks" / "00_start_here.ipynb", as_version=4)
    endless.cells.append(nbformat.v4.new_code_cell("while True:\n    pass"))
    stopped = course.execute_notebook(endless, timeout=limit)
    return {"notebook_00_s": plain.seconds, "endless_limit_s": limit,
            "endless_s": stopped.seconds, "endless_timed_out": bool(stopped.timed_out),
            "endless_past_limit_s": stopped.seconds - limit}


def _median_range(values):
    return {"median_s": statistics.median(values), "min_s": min(values), "max_s": max(values),
            "samples_s": values}


def measure(repeats):
    figures = {"measured": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
               "machine": platform.platform(), "cpus": os.cpu_count(),
               "python": platform.python_version(), "load_average_start": load_average()}
    figures["refusals"] = refusal_rows()
    figures["interrupts"] = {f"{what} [{engine}]": _median_range(
        [interrupt_latency(engine, what) for _ in range(repeats)])
        for engine, what in INTERRUPTS}
    figures["grading"] = grading()
    figures["load_average_end"] = load_average()
    return figures


def markdown(f):
    lines = [f"Measured by `python benchmarks/responsiveness.py` on {f['measured'][:10]} "
             f"({f['cpus']} cores; 1-minute load average {f['load_average_start'][0]} at the "
             f"start, {f['load_average_end'][0]} at the end).", "",
             "| what | outcome | seconds |", "|---|---|---|"]
    for name, row in f["refusals"].items():
        lines.append(f"| {name} | {row['outcome']} | {row['seconds']:.3f} |")
    for name, row in f["interrupts"].items():
        lines.append(f"| Ctrl-C → SimulationInterrupted caught, {name} | median (min–max) | "
                     f"{row['median_s']:.3f} ({row['min_s']:.3f}–{row['max_s']:.3f}) |")
    g = f["grading"]
    lines.append(f"| grader: notebook 00 as handed out | ran | {g['notebook_00_s']:.1f} |")
    lines.append(f"| grader: an endless cell, limit {g['endless_limit_s']:g} s | "
                 f"{'stopped' if g['endless_timed_out'] else 'not stopped'} | "
                 f"{g['endless_s']:.1f} ({g['endless_past_limit_s']:+.1f} past the limit) |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="Ctrl-C runs per case (3)")
    parser.add_argument("--json", type=pathlib.Path,
                        default=ROOT / "benchmarks" / "responsiveness.json")
    args = parser.parse_args(argv)
    figures = measure(args.repeats)
    args.json.write_text(json.dumps(figures, indent=1, ensure_ascii=False) + "\n",
                         encoding="utf-8")
    print(markdown(figures))
    print(f"\nfigures: {args.json}")


if __name__ == "__main__":
    main()
