"""Reliability (issue 17): runs too large for memory, misbehaving controllers, impossible states
and references, and Ctrl-C get a clear answer, never a dead kernel.

The seven rows of the issue's table are run in one child process (a dead kernel there would be
a failed test here, not a dead test run), each timed and with the growth of the child's peak
memory (VmHWM after resetting it through /proc/self/clear_refs) measured; one test per row
reads its outcome. Interrupts are tested by sending SIGINT to a child running a long
simulation, in both engines.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

import frictionlib as fl
from frictionlib.controllers import COAL, PD, DynamicFeedback
from frictionlib.maps import gain_map
from frictionlib.params import GMS, LuGre
from frictionlib.references import Hold, Sine, Step, thesis_composite_path
from frictionlib.simulation import (
    ControllerError,
    SimulationError,
    SimulationInterrupted,
    SimulationResult,
    StreamedResult,
    check_record_size,
    estimate_record_bytes,
    load_record,
    memory_limit,
    simulate,
    simulate_batch,
)
from frictionlib.simulation.contract import POSITION_BOUND

sim = importlib.import_module("frictionlib.simulation.memory")  # the guard's settings

LINUX_PROC = os.path.exists("/proc/self/clear_refs") and os.path.exists("/proc/self/status")
needs_proc = pytest.mark.skipif(not LINUX_PROC, reason="RSS measured through Linux /proc")

#: The memory limit of the child processes [bytes]: small enough that the refusals are tested
#: whatever the machine's memory, large enough for every run the tests let through.
CHILD_LIMIT = 256e6


def _child(code, env_limit=CHILD_LIMIT, timeout=300):
    """Run ``code`` in a fresh Python with the helpers below; returns its last stdout line."""
    prelude = textwrap.dedent("""
        import importlib, json, math, os, sys, time, traceback
        import numpy as np
        import frictionlib as fl
        from frictionlib.controllers import PD, COAL, DynamicFeedback
        from frictionlib.references import Hold, Step

        def status(key):
            with open("/proc/self/status") as f:
                for line in f:
                    if line.startswith(key):
                        return int(line.split()[1]) * 1024

        def measured(call):
            # (outcome, growth of the peak RSS [bytes]) of call(); how long it took is
            # benchmarks/responsiveness.py's business, not a test's
            rss0 = status("VmRSS:")
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")  # reset VmHWM to the current RSS
            try:
                value = call()
                outcome = {"returned": repr(value)[:300]}
            except BaseException as error:
                outcome = {"raised": type(error).__name__, "message": str(error),
                           "notes": getattr(error, "__notes__", []),
                           "is_simulation_error": isinstance(error, fl.SimulationError),
                           "is_type_error": isinstance(error, TypeError),
                           "trace": traceback.format_exception(error)[-3:]}
            return dict(outcome, growth=status("VmHWM:") - rss0)

        # load numba and the kernel once, so that the growth is the calls' own
        fl.simulate(PD(64.0, 11.4), Step(0.1), 0.01, 1000.0, engine="compiled")
    """)
    env = dict(os.environ)
    env[sim.MEMORY_LIMIT_ENV] = repr(env_limit)
    proc = subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)],
                          capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


# -- the table, row by row ---------------------------------------------------------------

ROWS_CODE = """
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
            if t >= 0.25:
                return {}["gain"]  # a learner's KeyError
            return 0.0

    rows = {}
    for engine in ("python", "compiled"):
        pd_ = lambda: PD(64, 11.4)
        rows[f"ms_duration/{engine}"] = measured(lambda: fl.simulate(
            pd_(), Step(0.1), duration=1e5, sample_rate=5000, engine=engine))
        rows[f"long_duration/{engine}"] = measured(lambda: fl.simulate(
            pd_(), Step(0.1), duration=2e4, sample_rate=5000, engine=engine))
        rows[f"high_rate/{engine}"] = measured(lambda: fl.simulate(
            pd_(), Step(0.1), duration=1.0, sample_rate=1e7, engine=engine))
        rows[f"nan_state/{engine}"] = measured(lambda: fl.simulate(
            pd_(), Step(0.1), 1.0, 1000.0, initial_state=(math.nan, 0, 0), engine=engine))
        rows[f"deflected/{engine}"] = measured(lambda: fl.simulate(
            pd_(), Step(0.1), 1.0, 1000.0, initial_state=(0, 0, 1.0), engine=engine))
        rows[f"number_reference/{engine}"] = measured(lambda: fl.simulate(
            pd_(), 0.1, 1.0, 1000, engine=engine).settings["reference"])
    for name, value in (("none", None), ("string", "1.5"), ("pair", np.array([1.0, 2.0]))):
        rows[f"returns_{name}"] = measured(lambda: fl.simulate(Returns(value), Step(0.1), 1.0,
                                                                1000.0))
    rows["raises"] = measured(lambda: fl.simulate(Raises(), Step(0.1), 1.0, 1000.0))
    print(json.dumps(rows))
"""


@pytest.fixture(scope="module")
def rows():
    if not LINUX_PROC:
        pytest.skip("RSS measured through Linux /proc")
    return _child(ROWS_CODE)


def _small(row):
    # The child's peak memory grows by less than its limit: the call was refused, or failed,
    # before it held what it asked for (the refusals also allocate < 20 MB, tested below).
    assert row["growth"] < CHILD_LIMIT, row


ENGINES = ("python", "compiled")


@pytest.mark.parametrize("engine", ENGINES)
def test_row1_a_duration_typed_in_ms_is_refused_at_once(rows, engine):
    row = rows[f"ms_duration/{engine}"]
    _small(row)
    assert row["raised"] == "ValueError"
    text = row["message"]
    # the size, the limit (the child's $FRICTIONLIB_MAX_RECORD_BYTES) and the ways out
    assert "144 GB" in text and "500,000,001 control samples" in text, text
    assert "256 MB" in text and sim.MEMORY_LIMIT_ENV in text, text
    assert "stream_to" in text and "record_every" in text and "27.8 h" in text, text
    # nothing was allocated: less than 20 MB of growth (imports are done before)
    assert row["growth"] < 20e6, row


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("case,size", [("long_duration", r"about 28\.8 GB"),
                                       ("high_rate", r"about 2\.[89]\d? GB")])
def test_row2_long_runs_and_high_rates_are_refused_with_the_way_out(rows, engine, case, size):
    row = rows[f"{case}/{engine}"]
    _small(row)
    assert row["raised"] == "ValueError"
    text = row["message"]
    assert re.search(size, text) and "256 MB" in text, text
    # under 256 MB the sample times and reference alone (480 MB at least) do not fit: the
    # message says so, and that streaming does
    assert "record_every alone cannot do it" in text and "stream_to = " in text, text
    assert row["growth"] < 20e6, row


@pytest.mark.parametrize("name,shown", [("none", "returned None"),
                                        ("string", "returned '1.5' (a str)"),
                                        ("pair", "an array of shape (2,)")])
def test_row3_update_returning_no_voltage_names_controller_time_state_value(rows, name, shown):
    row = rows[f"returns_{name}"]
    _small(row)
    assert row["raised"] == "ControllerError"
    assert row["is_simulation_error"] and row["is_type_error"]
    text = row["message"]
    assert text.startswith("Returns.update") and shown in text, text
    assert "t = 0.25 s" in text and "x = 0.0 m" in text and "z = 0.0 m" in text, text
    assert "'<' not supported" not in text


def test_row4_update_raising_keeps_its_exception_with_a_note_where(rows):
    row = rows["raises"]
    _small(row)
    assert row["raised"] == "KeyError"  # the learner's own exception, not a wrapper
    (note,) = row["notes"]
    assert "Raises.update" in note and "t = 0.25 s" in note and "x = 0.0 m" in note, note
    # the original traceback: its innermost frame is the learner's update
    assert row["trace"][0].strip().endswith("in update"), row["trace"]
    assert row["trace"][1].startswith("KeyError: 'gain'"), row["trace"]


@pytest.mark.parametrize("engine", ENGINES)
def test_row5_a_nan_initial_state_is_blamed_on_the_state(rows, engine):
    row = rows[f"nan_state/{engine}"]
    _small(row)
    assert row["raised"] == "ValueError"
    assert "initial_state x0 = nan" in row["message"], row["message"]
    assert "controller" not in row["message"]


@pytest.mark.parametrize("engine", ENGINES)
def test_row6_a_deflection_beyond_property_one_is_refused_with_the_bound(rows, engine):
    row = rows[f"deflected/{engine}"]
    _small(row)
    assert row["raised"] == "ValueError"
    text = row["message"]
    assert "z0 = 1.0 m" in text and "Fs/σ0 = 21.5 µm" in text and "Property 1" in text, text


@pytest.mark.parametrize("engine", ENGINES)
def test_row7_a_number_as_reference_is_a_set_point(rows, engine):
    row = rows[f"number_reference/{engine}"]
    _small(row)
    assert row["returned"] == "Hold(value=0.1)", row


# -- the same checks in process: what exactly is accepted -----------------------------------------

class Learner:
    def __init__(self, value=0.0, after=0.0):
        self.value, self.after = value, after

    def reset(self, dt):
        pass

    def update(self, t, x_meas, v_est, ref):
        return self.value if t >= self.after else 0.0


@pytest.mark.parametrize("value", [np.float64(1.5), 2, np.int32(3), np.array(1.5),
                                   np.float32(0.25)])
def test_real_scalars_of_any_type_are_voltages(value):
    run = simulate(Learner(value), Step(0.1), 0.05, 1000.0)
    assert run.data.u_cmd.iloc[-1] == float(value)


@pytest.mark.parametrize("value", [1 + 2j, True, [1.0], "x", np.array([1.0])])
def test_anything_else_raises_a_controller_error(value):
    with pytest.raises(ControllerError, match=r"Learner\.update returned .* at t = 0 s"):
        simulate(Learner(value), Step(0.1), 0.05, 1000.0)


def test_a_controller_error_in_a_batch_names_the_scenario_and_returns():
    out = simulate_batch([PD(64.0, 11.4), Learner(None, 0.02)], Step(0.1), 0.05, 1000.0,
                         errors="return")
    assert isinstance(out[0], SimulationResult)
    assert isinstance(out[1], ControllerError) and "in scenario 1" in str(out[1])
    with pytest.raises(ControllerError, match="scenario 1"):
        simulate_batch([PD(64.0, 11.4), Learner(None, 0.02)], Step(0.1), 0.05, 1000.0)


def test_non_finite_voltage_names_the_controller_in_both_engines():
    messages = []
    for engine in ENGINES:
        with pytest.raises(SimulationError) as info:
            simulate(PD(1e308, 0.0), Step(0.1), 0.1, 1000.0, engine=engine)
        messages.append(str(info.value))
        assert info.value.controller == "PD(k1=1e+308, k2=0.0)"
    assert messages[0] == messages[1] and "controller PD(k1=1e+308" in messages[0]


def test_reset_raising_gets_a_note_and_keeps_its_traceback():
    class BadReset(Learner):
        def reset(self, dt):
            raise RuntimeError("reset failed")

    with pytest.raises(RuntimeError, match="reset failed") as info:
        simulate(BadReset(), Step(0.1), 0.1, 1000.0)
    (note,) = info.value.__notes__
    assert "BadReset.reset(dt = 0.001 s)" in note and "before the run" in note
    assert info.traceback[-1].name == "reset"
    with pytest.raises(RuntimeError) as info:
        simulate_batch([PD(64.0, 11.4), BadReset()], Step(0.1), 0.1, 1000.0)
    assert "simulate_batch" in info.value.__notes__[0]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("state,match", [
    ((math.nan, 0.0, 0.0), "x0 = nan: must be finite"),
    ((0.0, math.inf, 0.0), "v0 = inf: must be finite"),
    ((6.0, 0.0, 0.0), r"x0 = 6.0 is not allowed.*\|x0\| < 5.0 m"),
    ((0.0, 0.0, -3e-5), r"z0 = -3e-05 m cannot exist.*21.5 µm.*2.15e-05 m"),
    ((0.0, 0.0), r"expected \(x0, v0, z0\)"),
    (0.0, r"expected \(x0, v0, z0\)"),
])
def test_impossible_initial_states(engine, state, match):
    with pytest.raises(ValueError, match=match):
        simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, initial_state=state, engine=engine)
    with pytest.raises(ValueError, match=match):
        simulate_batch([PD(64.0, 11.4)], Step(0.1), 0.1, 1000.0, initial_state=state,
                       engine=engine)


def test_the_bound_itself_is_a_state_that_exists():
    z_max = LuGre().z_max
    for z0 in (z_max, -z_max, LuGre().Fs / LuGre().sigma0):
        run = simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, initial_state=(0.0, 0.0, z0))
        assert run.data.z.iloc[0] == z0


def test_the_bound_is_the_plant_friction_s_own():
    # The plant's friction decides (model mismatch): a plant with Fs/σ0 = 2 × 21.5 µm.
    plant = LuGre(sigma0=0.5e5)
    simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, plant_friction=plant,
             initial_state=(0.0, 0.0, 3e-5))
    # GMS: its largest break deflection, named as such
    with pytest.raises(ValueError, match="GMS friction: no block holds more than"):
        simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, plant_friction=GMS.from_lugre(LuGre()),
                 initial_state=(0.0, 0.0, 1e-3))


@pytest.mark.parametrize("engine", ENGINES)
def test_a_number_is_a_held_set_point(engine):
    by_number = simulate(PD(676.0, 47.4), 0.01, 0.5, 1000.0, engine=engine)
    by_step = simulate(PD(676.0, 47.4), Step(0.01), 0.5, 1000.0, engine=engine)
    assert by_number.settings["reference"] == Hold(0.01)
    pd.testing.assert_frame_equal(by_number.data, by_step.data, check_exact=True)


@pytest.mark.parametrize("reference", ["0.1", [0.0, 0.1], True, object()])
def test_what_is_not_a_reference_is_refused_naming_step_and_hold(reference):
    for call in (lambda: simulate(PD(64.0, 11.4), reference, 0.1, 1000.0),
                 lambda: simulate_batch([PD(64.0, 11.4)], reference, 0.1, 1000.0),
                 lambda: gain_map("pd", {"k1": [64.0], "k2": [11.4]}, reference, duration=0.1)):
        with pytest.raises(ValueError, match=r"is not a reference.*Step\(0\.1\).*Hold\(0\.1\)"):
            call()


def test_a_reference_whose_evaluate_misbehaves_is_refused_before_the_run():
    class Short:
        def evaluate(self, t):
            return np.zeros(3), np.zeros(3), np.zeros(3)

    class NotFinite:
        def evaluate(self, t):
            return np.where(t > 0.05, np.nan, 0.0), 0 * t, 0 * t

    class Scalars:  # constants are broadcast: x_d = 0.02 m throughout
        def evaluate(self, t):
            return 0.02, 0.0, 0.0

    with pytest.raises(ValueError, match=r"x_d of shape \(3,\) for \(101,\) times"):
        simulate(PD(64.0, 11.4), Short(), 0.1, 1000.0)
    with pytest.raises(ValueError, match=r"x_d = nan at t = 0.051 s"):
        simulate(PD(64.0, 11.4), NotFinite(), 0.1, 1000.0)
    run = simulate(PD(64.0, 11.4), Scalars(), 0.1, 1000.0)
    np.testing.assert_array_equal(run.data.x_d, 0.02)


# -- size before work -----------------------------------------------------------------------------

def test_memory_limit_sources(monkeypatch):
    monkeypatch.delenv(sim.MEMORY_LIMIT_ENV, raising=False)
    monkeypatch.setattr(sim, "available_memory", lambda: 8 * 10**9)
    assert memory_limit() == (4 * 10**9, "0.5 of the 8 GB available now")
    monkeypatch.setattr(sim, "MEMORY_LIMIT_FRACTION", 0.25)
    assert memory_limit()[0] == 2 * 10**9
    monkeypatch.setattr(sim, "available_memory", lambda: None)
    assert memory_limit()[0] == int(0.25 * sim.FALLBACK_AVAILABLE_BYTES)
    monkeypatch.setenv(sim.MEMORY_LIMIT_ENV, "3e8")
    assert memory_limit() == (300_000_000, f"${sim.MEMORY_LIMIT_ENV} = 300 MB")
    assert memory_limit(1e6)[0] == 1_000_000  # the argument wins
    monkeypatch.setenv(sim.MEMORY_LIMIT_ENV, "lots")
    with pytest.raises(ValueError, match="expected a memory limit in bytes"):
        memory_limit()
    with pytest.raises(ValueError, match="max_record_bytes"):
        memory_limit(-1.0)


@needs_proc
def test_available_memory_is_what_proc_meminfo_says():
    with open("/proc/meminfo") as f:
        info = {line.split(":")[0]: int(line.split()[1]) * 1024 for line in f}
    available = sim.available_memory()
    # MemAvailable, or less under a container limit; it moves between the two reads, so a
    # band of 5 % of the total
    assert 0 < available <= info["MemAvailable"] + 0.05 * info["MemTotal"]


def test_estimate_counts_samples_records_and_scenarios():
    one = estimate_record_bytes(10.0, 5000.0, engine="compiled")
    assert (one.samples, one.records, one.scenarios) == (50_001, 50_001, 1)
    every = estimate_record_bytes(10.0, 5000.0, record_every=10, engine="compiled")
    assert every.records == 5_001 and every.bytes < one.bytes / 3
    batch = estimate_record_bytes(10.0, 5000.0, scenarios=100, engine="compiled")
    assert batch.bytes > 80 * one.bytes  # the sample times and the reference are shared
    # the Python loop adds one segment of lists; a streamed run is one chunk whatever its length
    assert estimate_record_bytes(10.0, 5000.0, engine="python").bytes > one.bytes
    streamed = [estimate_record_bytes(d, 5000.0, stream=True, engine="compiled")
                for d in (1e3, 1e5)]
    assert streamed[0].bytes == streamed[1].bytes <= 1.1 * sim.STREAM_CHUNK_BYTES
    assert streamed[1].disk_bytes == 500_000_001 * 13 * 8
    assert estimate_record_bytes(1.0, 1000.0, engine="auto") == \
        estimate_record_bytes(1.0, 1000.0, engine="python")
    for bad, match in ((dict(record_every=0), "record_every"), (dict(engine="fast"), "engine"),
                       (dict(scenarios=0), "scenarios")):
        with pytest.raises(ValueError, match=match):
            estimate_record_bytes(1.0, 1000.0, **bad)


def test_the_suggested_record_every_fits_and_one_less_does_not():
    limit = 50e6
    with pytest.raises(ValueError, match=r"record_every = (\d+) or more") as info:
        check_record_size(200.0, 5000.0, engine="compiled", max_record_bytes=limit)
    n = int(re.search(r"record_every = (\d+)", str(info.value)).group(1))
    assert n > 1
    check_record_size(200.0, 5000.0, engine="compiled", record_every=n, max_record_bytes=limit)
    with pytest.raises(ValueError):
        check_record_size(200.0, 5000.0, engine="compiled", record_every=n - 1,
                          max_record_bytes=limit)


def test_refusals_of_batches_and_maps_say_their_own_ways_out():
    with pytest.raises(ValueError, match=r"simulate_batch: .*fewer scenarios per call \(about "):
        simulate_batch([PD(64.0, 11.4)] * 50, Step(0.1), 20.0, 5000.0, max_record_bytes=1e8)
    with pytest.raises(ValueError, match=r"gain_map: .*record_rate = [\d.]+ Hz or less"):
        gain_map("pd", {"k1": [64.0], "k2": [11.4]}, duration=300.0, max_record_bytes=1e8)


def test_gain_map_lowers_its_block_to_what_fits():
    grid = {"k1": [200.0, 676.0], "k2": [20.0, 47.4]}
    free = gain_map("pd", grid, duration=1.0, sample_rate=1000.0)
    one = estimate_record_bytes(1.0, 1000.0, record_every=1).bytes
    tight = gain_map("pd", grid, duration=1.0, sample_rate=1000.0, max_record_bytes=2.5 * one)
    assert free.attrs["block"] == 256 and tight.attrs["block"] == 2
    pd.testing.assert_frame_equal(free, tight)  # the same map, computed in blocks of two


def test_a_stream_needs_room_on_disk(tmp_path, monkeypatch):
    class Usage:
        free = 10**9

    monkeypatch.setattr(sim.shutil, "disk_usage", lambda path: Usage())
    with pytest.raises(ValueError, match=r"would take 10.4 GB on disk.*1 GB free"):
        simulate(PD(64.0, 11.4), Step(0.1), 2e4, 5000.0, stream_to=tmp_path / "run")
    assert not (tmp_path / "run").exists()  # refused before anything was written


# -- the ways out: record_every and streaming ------------------------------------------------------

SENSINGS = [fl.Sensing.ideal(), fl.Sensing.quantised(velocity_every=3, filter_a=60.0)]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("every", [2, 7, 25])
def test_record_every_keeps_the_full_run_s_samples(engine, every):
    make = lambda: DynamicFeedback.from_poles(-10 + 10j)  # noqa: E731
    for sensing in SENSINGS:
        full = simulate(make(), Sine(0.05, 2.0), 1.0, 1000.0, sensing=sensing, engine=engine)
        kept = simulate(make(), Sine(0.05, 2.0), 1.0, 1000.0, sensing=sensing, engine=engine,
                        record_every=every)
        pd.testing.assert_frame_equal(kept.data, full.data.iloc[::every].reset_index(drop=True),
                                      check_exact=True)
        assert kept.settings["record_every"] == every


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("every", [1, 7])
def test_streamed_and_segmented_records_equal_the_record_of_one_piece(tmp_path, monkeypatch,
                                                                      engine, every):
    # Chunks of about 100 kB and Python segments of 300 samples: dozens of boundaries, each
    # resuming the loop (state, estimator, controller) and the reference (evaluated per chunk).
    make = lambda: DynamicFeedback.from_poles(-10 + 10j)  # noqa: E731
    sensing = SENSINGS[1]
    for i, reference in enumerate((Sine(0.05, 2.0), thesis_composite_path())):
        whole = simulate(make(), reference, 12.0, 1000.0, sensing=sensing, engine=engine)
        expected = whole.data.iloc[::every].reset_index(drop=True)
        with monkeypatch.context() as m:
            m.setattr(sim, "STREAM_CHUNK_BYTES", 100_000)
            m.setattr(sim, "PY_SEGMENT", 300)
            streamed = simulate(make(), reference, 12.0, 1000.0, sensing=sensing,
                                engine=engine, record_every=every, stream_to=tmp_path / str(i))
            segmented = simulate(make(), reference, 12.0, 1000.0, sensing=sensing,
                                 engine=engine, record_every=every)
        assert isinstance(streamed, StreamedResult) and len(streamed.record.meta["chunks"]) > 10
        pd.testing.assert_frame_equal(streamed.data, expected, check_exact=True)
        pd.testing.assert_frame_equal(segmented.data, expected, check_exact=True)
        assert streamed.settings["stream_to"] == str(tmp_path / str(i))


def test_a_streamed_record_reads_back_by_chunk_column_and_after_a_restart(tmp_path, monkeypatch):
    monkeypatch.setattr(sim, "STREAM_CHUNK_BYTES", 200_000)
    run = simulate(COAL(), Step(0.01), 5.0, 1000.0, stream_to=tmp_path / "run")
    again = load_record(tmp_path / "run")
    assert again.complete and again.stopped is None and len(again) == 5001
    assert "5,001 rows" in repr(again) and "complete" in repr(again)
    np.testing.assert_array_equal(again.column("x"), run.data.x.to_numpy())
    parts = list(again.chunks(columns=["t", "z_hat"]))
    assert len(parts) > 2 and list(parts[0].columns) == ["t", "z_hat"]
    np.testing.assert_array_equal(np.concatenate([p.t for p in parts]), run.data.t)
    meta = json.loads((tmp_path / "run" / "meta.json").read_text())
    assert meta["units"]["F"] == "N" and meta["rows"] == 5001
    with pytest.raises(ValueError, match=r"column\('x'\)"):
        again.load(max_record_bytes=1e5)
    with pytest.raises(ValueError, match="no column 'speed'"):
        again.column("speed")
    with pytest.raises(ValueError, match="holds no record"):
        load_record(tmp_path)


def test_stream_to_refuses_what_it_would_overwrite_or_cannot_write(tmp_path):
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "notes.txt").write_text("mine")
    for target, match in ((tmp_path / "used", "not an empty folder"),
                          (tmp_path / "run.parquet", "Parquet would need pyarrow"),
                          (tmp_path / "run.csv", "give a folder"), (42, "path of a new folder")):
        with pytest.raises(ValueError, match=match):
            simulate(PD(64.0, 11.4), Step(0.1), 0.1, 1000.0, stream_to=target)
    assert (tmp_path / "used" / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("every", [1, 7])
def test_a_streamed_run_that_diverges_keeps_every_sample_before_it(tmp_path, monkeypatch,
                                                                   engine, every):
    # PD with positive feedback runs away at 24 V and leaves |x| < 5 m after about 2 s. The
    # folder keeps every recorded sample before the divergence, the failing chunk's included:
    # the same rows as the in-memory record of the run stopped just before it.
    monkeypatch.setattr(sim, "STREAM_CHUNK_BYTES", 100_000)
    monkeypatch.setattr(sim, "PY_SEGMENT", 300)
    args = (Step(0.1), 10.0, 1000.0)
    with pytest.raises(SimulationError, match="diverged") as caught:
        simulate(PD(-5000.0, -100.0), *args, stream_to=tmp_path / "run", engine=engine,
                 record_every=every)
    record = load_record(tmp_path / "run")
    assert not record.complete and record.stopped.startswith("SimulationError: ")
    assert any("samples recorded before it" in note for note in caught.value.__notes__)
    k = int(round(caught.value.t * 1000.0))           # the first sample beyond the bounds
    before = simulate(PD(-5000.0, -100.0), Step(0.1), (k - 1) / 1000.0, 1000.0, engine=engine)
    expected = before.data.iloc[::every].reset_index(drop=True)
    pd.testing.assert_frame_equal(record.load(), expected, check_exact=True)
    assert np.all(np.abs(record.column("x")) < POSITION_BOUND)


LONG_RECORDING = """
    limit = float(os.environ["FRICTIONLIB_MAX_RECORD_BYTES"])
    folder = sys.argv[1]
    out = {}
    for engine, duration in (("compiled", 400.0), ("python", 40.0)):
        args = (DynamicFeedback.from_poles(-10 + 10j), Step(0.1), duration, 5000.0)
        kw = dict(sensing=fl.Sensing.quantised(velocity_every=25, filter_a=60.0), engine=engine)
        out[engine] = {
            "whole": measured(lambda: fl.simulate(*args, **kw)),
            "every": measured(lambda: len(fl.simulate(*args, record_every=20, **kw).data)),
            "stream": measured(lambda: len(fl.simulate(
                *args, stream_to=os.path.join(folder, engine), **kw).record)),
        }
    print(json.dumps(out))
"""


@needs_proc
def test_a_long_recording_goes_through_within_the_limit(tmp_path):
    # 400 s at 5 kHz (2 × 10⁶ samples) in the kernel, 40 s in the Python loop, under a limit
    # of 150 MB: the kernel's whole record (about 580 MB) is refused; every 20th sample in
    # memory and the whole record streamed to disk go through, as does the Python loop's
    # shorter run in memory (about 90 MB), the process growing by less than the limit.
    limit = 150e6
    code = LONG_RECORDING.replace("folder = sys.argv[1]", f"folder = {str(tmp_path)!r}")
    out = _child(code, env_limit=limit)
    runs = out["compiled"]
    assert runs["whole"]["raised"] == "ValueError", runs["whole"]
    assert "stream_to" in runs["whole"]["message"]
    assert runs["every"]["returned"] == str(-(-2_000_001 // 20)), runs["every"]
    assert runs["stream"]["returned"] == "2000001", runs["stream"]
    runs = out["python"]
    assert runs["whole"]["returned"].startswith("SimulationResult(200001 samples"), runs["whole"]
    assert runs["every"]["returned"] == str(-(-200_001 // 20)), runs["every"]
    assert runs["stream"]["returned"] == "200001", runs["stream"]
    for engine in ENGINES:
        for name, run in out[engine].items():
            assert run["growth"] < limit, (engine, name, run)
        assert load_record(tmp_path / engine).complete


ESTIMATE_CODE = """
    from frictionlib.params import GMS, LuGre
    from frictionlib.simulation import estimate_record_bytes
    engine, duration, every, n, plant, stream = CASE
    kw = dict(engine=engine, sensing=fl.Sensing.quantised(), record_every=every)
    if plant:
        kw["plant_friction"] = GMS.from_lugre(LuGre())
    if n == 1:
        call = lambda: fl.simulate(COAL(), Step(0.01), duration, 5000.0,
                                   stream_to=FOLDER if stream else None, **kw)
    else:
        call = lambda: fl.simulate_batch([COAL() for _ in range(n)], Step(0.01), duration,
                                         5000.0, **kw)
    run = measured(call)
    assert "returned" in run, run
    run["estimate"] = estimate_record_bytes(
        duration, 5000.0, record_every=every, scenarios=n, engine=engine, stream=stream,
        z_size=6 if plant else 1).bytes
    print(json.dumps(run))
"""


@needs_proc
@pytest.mark.parametrize("case", [  # (engine, duration [s], record_every, scenarios, plant, stream)
    ("compiled", 40.0, 1, 1, None, False), ("compiled", 400.0, 100, 1, None, False),
    ("python", 20.0, 1, 1, None, False), ("python", 60.0, 50, 1, None, False),
    ("compiled", 10.0, 1, 20, None, False), ("python", 10.0, 1, 1, "gms", False),
    ("compiled", 200.0, 1, 1, None, True)])
def test_the_estimate_bounds_the_measured_growth(tmp_path, case):
    # Runs of 20-80 MB in both engines, a batch, GMS and a stream, each in a fresh child (a
    # process that ran before reuses its freed memory and grows less). The estimate must bound
    # the growth of the peak RSS (that is what keeps an allowed run from blowing up), and stay
    # within 2.5 times it (+ 10 MB for the arenas of small runs): a much larger estimate would
    # refuse runs that fit. The constants carry a margin of about 1.3 over what was measured.
    code = (f"CASE = {case!r}\nFOLDER = {str(tmp_path / 'run')!r}\n"
            + textwrap.dedent(ESTIMATE_CODE))
    run = _child(code, env_limit=1e12)
    assert run["growth"] <= run["estimate"] <= 2.5 * run["growth"] + 10e6, run


# -- Ctrl-C ---------------------------------------------------------------------------------------

INTERRUPTED_CODE = """
    import json, sys, time
    import pandas as pd
    import frictionlib as fl
    from frictionlib.controllers import DynamicFeedback
    from frictionlib.maps import gain_map
    from frictionlib.simulation import SimulationInterrupted

    engine, what, folder = sys.argv[1], sys.argv[2], sys.argv[3]
    S = fl.Sensing.quantised(velocity_every=25, filter_a=60.0)
    make = lambda: DynamicFeedback.from_poles(-10 + 10j)
    # sub-steps of 1 µs (200 per sample): a run far longer than the second before Ctrl-C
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
            # 6 M samples per run (about a second a block on two idle cores): the map cannot
            # finish before the Ctrl-C a second after "ready", however quiet the machine
            gain_map("dynamic_feedback", grid, duration=120.0, sample_rate=50000.0,
                     engine=engine, block=2)
        out["finished"] = True
    except SimulationInterrupted as stop:
        out["caught"] = True
        out["message"] = str(stop)
        p = stop.partial
        if what in ("single", "stream"):
            data = p.data
            out.update(rows=len(data), interrupted=p.settings["interrupted"],
                       done=p.settings["samples_done"], kind=type(p).__name__)
            if what == "stream":
                out["stopped"] = p.record.stopped
            # the rows kept equal those of an uninterrupted run as long
            again = fl.simulate(make(), fl.Step(0.1), float(data.t.iloc[-1]), 5000.0, **kw)
            out["same"] = bool(again.data.equals(data))
        elif what == "batch":
            out["parts"] = [None if r is None else [len(r.data), r.settings.get("interrupted")]
                            for r in p]
        else:
            out.update(points=len(p), interrupted=p.attrs["interrupted"],
                       pole_radius=p.pole_radius.tolist())
    print(json.dumps(out))
"""


def _cpu_seconds(pid):
    """CPU time [s] the process has used (all its threads), from /proc/<pid>/stat."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_for_work(proc, cpu_s=1.0):
    """Return once the child has computed for ``cpu_s`` of CPU time since now.

    CPU time, not wall time: on a loaded machine a second of wall time may give the child
    no work done at all, and the interrupt must find a run that has computed something.
    """
    if not LINUX_PROC:
        time.sleep(cpu_s)  # no /proc: a second of wall time is the best guess
        return
    start = _cpu_seconds(proc.pid)
    while proc.poll() is None and _cpu_seconds(proc.pid) - start < cpu_s:
        time.sleep(0.02)


def _interrupt(engine, what, folder):
    """Start the child, send SIGINT after a second of its work; its report (what it caught)."""
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(INTERRUPTED_CODE), engine,
                             what, str(folder)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read()[-3000:]
        _wait_for_work(proc)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr[-3000:]
    report = json.loads(stdout.strip().splitlines()[-1])
    # caught as a SimulationInterrupted, before the run finished (how soon after the signal:
    # benchmarks/responsiveness.py)
    assert "caught" in report and "finished" not in report, report
    return report


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("what", ["single", "stream"])
def test_ctrl_c_ends_a_long_run_with_what_was_computed(tmp_path, engine, what):
    report = _interrupt(engine, what, tmp_path / "run")
    assert report["interrupted"] is True and report["kind"] == (
        "StreamedResult" if what == "stream" else "SimulationResult")
    assert 1 < report["rows"] < 100_001 and report["done"] >= 10 * (report["rows"] - 1)
    assert report["same"], report
    assert "interrupted (Ctrl-C or the stop button) at t = " in report["message"]
    assert "sys.last_value.partial" in report["message"]
    if what == "stream":
        assert report["stopped"].startswith("simulate was interrupted")


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
@pytest.mark.parametrize("engine", ENGINES)
def test_ctrl_c_ends_a_batch_with_each_scenario_so_far(tmp_path, engine):
    report = _interrupt(engine, "batch", tmp_path)
    parts = report["parts"]
    if engine == "compiled":  # side by side: all three cut at the same sample
        assert parts[0][1] is True and parts[0] == parts[1] == parts[2], parts
    else:  # one after the other: the first cut short, the others not started
        assert parts[0][1] is True and parts[1:] == [None, None], parts
    assert 1 < parts[0][0] < 100_001


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
def test_ctrl_c_ends_a_gain_map_with_the_points_finished(tmp_path):
    report = _interrupt("compiled", "map", tmp_path)
    assert report["interrupted"] is True and report["points"] < 12
    # the finished points come first in grid order (pole radius, then γ)
    expected = [10.0, 10.0, 14.0, 14.0, 20.0, 20.0, 28.0, 28.0, 40.0, 40.0, 56.0]
    assert report["pole_radius"] == expected[:report["points"]]


class StopsAt(Learner):
    """A learner's controller during which Ctrl-C arrives (at t = ``after``)."""

    def update(self, t, x_meas, v_est, ref):
        if t >= self.after:
            raise KeyboardInterrupt
        return -64.0 * (x_meas - ref.x) / 0.667


def test_an_interrupt_inside_update_keeps_the_samples_before_it():
    with pytest.raises(SimulationInterrupted) as info:
        simulate(StopsAt(after=0.3), Step(0.1), 1.0, 1000.0, record_every=4)
    assert isinstance(info.value, KeyboardInterrupt)  # code that stops on Ctrl-C still stops
    partial = info.value.partial
    assert partial.settings["interrupted"] and partial.settings["samples_done"] == 300
    assert "interrupted" in repr(partial)
    # samples 0, 4, …, 296 (sample 300 was under way): those of an uninterrupted run as long
    assert len(partial.data) == 75
    again = simulate(StopsAt(after=math.inf), Step(0.1), 0.296, 1000.0, record_every=4)
    pd.testing.assert_frame_equal(partial.data, again.data, check_exact=True)


def test_an_interrupt_in_a_batch_keeps_finished_scenarios_whole():
    with pytest.raises(SimulationInterrupted) as info:
        simulate_batch([PD(64.0, 11.4), StopsAt(after=math.inf), StopsAt(after=0.2),
                        StopsAt(after=math.inf)],
                       Step(0.1), 0.5, 1000.0)
    first, second, third, fourth = info.value.partial
    assert first.settings["engine"] == "compiled" and "interrupted" not in first.settings
    assert len(first.data) == len(second.data) == 501  # finished before Ctrl-C
    assert third.settings["interrupted"] and len(third.data) == 200
    assert fourth is None  # not started
    assert "2 of 4 scenarios finished" in str(info.value)


def test_an_interrupt_between_kernel_chunks_keeps_the_record_so_far():
    # The kernel returns to Python after its first chunk (4096 samples for one scenario); a
    # progress callback raising KeyboardInterrupt there stands in for Ctrl-C.
    def stop(done, total, unit):
        raise KeyboardInterrupt

    with pytest.raises(SimulationInterrupted) as info:
        simulate_batch([PD(64.0, 11.4), PD(676.0, 47.4)], Step(0.1), 10.0, 5000.0,
                       progress=stop, engine="compiled", record_every=3)
    parts = info.value.partial
    assert [len(p.data) for p in parts] == [-(-4096 // 3)] * 2
    whole = simulate(PD(676.0, 47.4), Step(0.1), 4095 / 5000.0, 5000.0, record_every=3)
    pd.testing.assert_frame_equal(parts[1].data, whole.data, check_exact=True)


def test_an_interrupt_in_a_gain_map_returns_the_finished_points():
    def stop(done, total):
        if done >= 4:
            raise KeyboardInterrupt

    grid = {"k1": [200.0, 676.0, 1000.0], "k2": [20.0, 47.4]}
    with pytest.raises(SimulationInterrupted, match="after 4 of 6 grid points") as info:
        gain_map("pd", grid, duration=0.5, sample_rate=1000.0, block=2, progress=stop)
    partial = info.value.partial
    whole = gain_map("pd", grid, duration=0.5, sample_rate=1000.0)
    assert partial.attrs["interrupted"] and len(partial) == 4
    pd.testing.assert_frame_equal(partial, whole.iloc[:4], check_exact=True)


def test_a_panel_recovers_on_the_next_change_after_an_interrupt():
    # The stop button pressed during a widget's simulation: the callback stops (the kernel's
    # comm handler logs the KeyboardInterrupt), and the next change draws as usual.
    from frictionlib import widgets

    plot = widgets.LivePlot()
    plot.add_line("x")
    calls = []

    def update(after):
        run = simulate(StopsAt(after=after), Step(0.1), 0.5, 1000.0)
        calls.append(len(run.data))
        plot.update(x=(run.data.t, run.data.x))

    slider = widgets.float_slider("stop at", 1.0, 0.0, 1.0)
    widgets.panel({"after": slider}, update, plot)
    with pytest.raises(SimulationInterrupted):
        slider.value = 0.2
    slider.value = 0.9  # after the end of the run: no interrupt
    assert calls == [501]
    np.testing.assert_array_equal(plot.line_data("x")[0], np.arange(501) / 1000.0)


@needs_proc
def test_an_address_space_limit_is_honoured_before_any_work():
    # Under `ulimit -v` (RLIMIT_AS) of 4 GB, 2 s at 5·10⁶ Hz (10⁷ samples, about 2.9 GB in the
    # Python loop) must be refused before the run with the guard's ValueError, although the
    # machine's free memory alone would let it through (checked first: the limit without
    # RLIMIT_AS is above the estimate, the limit with it below); before the guard read
    # RLIMIT_AS such a run was accepted and ended in a MemoryError.
    code = textwrap.dedent("""
        import resource
        import frictionlib as fl
        from frictionlib.controllers import PD
        from frictionlib.simulation import memory
        need = memory.estimate_record_bytes(2.0, 5e6, engine="python").bytes
        free = memory.memory_limit()[0]
        resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, resource.RLIM_INFINITY))
        print("free", free > need, "capped", need > memory.memory_limit()[0])
        try:
            fl.simulate(PD(64.0, 11.4), 0.01, 2.0, 5e6, engine="python")
        except ValueError as error:
            print("refused", "above the limit" in str(error))
        except MemoryError:
            print("MemoryError")
    """)
    env = {k: v for k, v in os.environ.items() if k != sim.MEMORY_LIMIT_ENV}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    if proc.stdout.split()[:2] == ["free", "False"]:
        pytest.skip("this machine's free memory is itself below the run's estimate")
    assert proc.stdout.split() == ["free", "True", "capped", "True", "refused", "True"], \
        proc.stdout
