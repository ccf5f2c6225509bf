"""simulate_batch(executor=...): chunks on a dask LocalCluster of 2 worker processes, a process
pool and a thread pool — identical records, the retry, the loss, a chunk that raises, Ctrl-C,
the numba cache reused by the workers, and no dask in ``import frictionlib``.

The cluster's scheduler reports a worker's death at once (``allowed-failures`` 0, default 3:
dask's own rescheduling would otherwise hide the retry of frictionlib's). A fault that kills
a worker rides on a controller (tests/distributed_faults.py). Every comparison is exact
(bit for bit): the same compiled code runs on the same inputs, so any difference is a bug.
"""

import multiprocessing
import os
import pathlib
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest
from distributed_faults import Fault

from frictionlib.controllers import PD, PID
from frictionlib.distributions import PlantDistribution, Spread, batch_kwargs
from frictionlib.references import Step
from frictionlib.simulation import SimulationInterrupted, simulate, simulate_batch

N = 7
CHUNK = 3  # chunks [0, 1, 2], [3, 4, 5], [6]: the kernel's batch entry point and its single one
PLANTS = PlantDistribution(friction=Spread(0.2), delay=(0.0, 1e-3)).sample(N, seed=3)
RUN = dict(reference=Step(0.01), duration=0.3, sample_rate=1000.0, **batch_kwargs(PLANTS))
TESTS = str(pathlib.Path(__file__).resolve().parent)


def controllers(fault=None, at=4):
    """PDs and PIDs (a PID's integral is state the kernel writes back); ``fault`` on one."""
    out = [PD(676.0 - 40.0 * i, 47.4) if i % 2 else PID(600.0, 2000.0 + 100.0 * i, 40.0)
           for i in range(N)]
    if fault is not None:
        out[at].fault = fault
    return out


def batch(executor=None, fault=None, **kw):
    cs = controllers(fault)
    runs = simulate_batch(cs, executor=executor,
                          chunk_size=None if executor is None else CHUNK, **RUN, **kw)
    return runs, cs


@pytest.fixture(scope="module")
def local():
    """The local batch (and a single run: both kernel entry points are now in the cache)."""
    simulate(PD(676.0, 47.4), Step(0.01), 0.05, 1000.0)
    return batch()


def assert_same(runs, local, ids=range(N)):
    expected_runs, expected_controllers = local
    for i in ids:
        pd.testing.assert_frame_equal(runs[i].data, expected_runs[i].data, check_exact=True)
        assert runs[i].settings["batch_index"] == i
        assert runs[i].settings["engine"] == "compiled"


def assert_same_state(cs, local):
    for mine, theirs in zip(cs, local[1]):
        assert getattr(mine, "integral", None) == getattr(theirs, "integral", None)


# -- no cluster needed -----------------------------------------------------------------------------

def test_import_frictionlib_imports_no_dask():
    code = ("import sys, frictionlib; from frictionlib import simulate_batch, maps; "
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed') "
            "or m == 'frictionlib.simulation.distributed'); print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=dict(os.environ, PYTHONPATH=str(pathlib.Path(TESTS)
                                                                       .parent)))
    assert out.stdout.strip() == "[]"


def test_without_dask_the_import_error_names_the_extra(monkeypatch):
    from frictionlib.simulation import distributed

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed → ImportError
    with pytest.raises(ImportError, match=r"frictionlib\[distributed\]"):
        distributed.connect()
    with pytest.raises(ImportError, match=r"frictionlib\[distributed\]"):
        batch(executor="tcp://127.0.0.1:8786")


def test_bad_executor_and_chunk_size_are_refused():
    with pytest.raises(ValueError, match="expected a dask.distributed.Client"):
        batch(executor=42)
    with pytest.raises(ValueError, match="chunk_size = 0 must be an integer >= 1"):
        simulate_batch(controllers(), chunk_size=0, executor=ThreadPoolExecutor(1), **RUN)
    with pytest.raises(ValueError, match="give executor=... too"):
        simulate_batch(controllers(), chunk_size=2, **RUN)


def test_thread_pool_gives_the_local_records(local):
    with ThreadPoolExecutor(2) as pool:
        runs, cs = batch(pool)
    assert_same(runs, local)
    assert_same_state(cs, local)


def test_a_chunk_that_raises_propagates_naming_its_scenarios():
    with ThreadPoolExecutor(2) as pool:
        cs = controllers()
        # a PID's gain that passes every check of the driver; the kernel's packing refuses it
        cs[4].kp = "not a gain"
        with pytest.raises(ValueError) as caught:
            simulate_batch(cs, executor=pool, chunk_size=CHUNK, **RUN)
    notes = getattr(caught.value, "__notes__", [])
    assert any("scenarios 3–5" in n for n in notes), notes


def test_text_progress_prints_the_last_line():
    import io

    from frictionlib.simulation.distributed import text_progress

    out = io.StringIO()
    show = text_progress(out, every=3600.0)
    show(1, 3, "scenarios")  # the first line is printed, the next ones within the hour not
    show(2, 3, "scenarios")
    show(3, 3, "scenarios")
    lines = out.getvalue().splitlines()
    assert [line.split(" of ")[0] for line in lines] == ["[1", "[3"]


# -- a process pool --------------------------------------------------------------------------------

@pytest.mark.slow
def test_process_pool_gives_the_local_records_and_a_broken_pool_loses(tmp_path, local):
    from frictionlib.simulation.distributed import WorkerLost

    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=spawn) as pool:
        runs, cs = batch(pool)
    assert_same(runs, local)
    assert_same_state(cs, local)
    with ProcessPoolExecutor(2, mp_context=spawn) as pool:
        with pytest.raises(WorkerLost) as lost:
            batch(pool, fault=Fault(tmp_path, times=1))
    # a broken pool runs nothing more: the dead chunk and those not finished are lost
    assert {3, 4, 5} <= set(lost.value.scenarios)
    assert all(lost.value.partial[i] is None for i in lost.value.scenarios)
    assert_same(lost.value.partial, local, [i for i in range(N)
                                            if i not in lost.value.scenarios])


# -- a dask LocalCluster of 2 worker processes -----------------------------------------------------

@pytest.fixture(scope="module")
def cluster_client():
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    path = os.pathsep.join([TESTS] + [p for p in [os.environ.get("PYTHONPATH")] if p])
    # one chunk per worker thread at a time (worker-saturation 1, default 1.1 sends a second
    # ahead): a worker killed by a fault holds no innocent chunk, which would be lost with it
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           dashboard_address=":0", env={"PYTHONPATH": path})
        with distributed.Client(cluster) as c:
            yield c
        cluster.close()


@pytest.fixture
def client(cluster_client):
    """The cluster with both workers up (a killed one restarted by its nanny): a restart that
    fails is a TimeoutError here, not a batch waiting for workers for ever."""
    cluster_client.wait_for_workers(2, timeout=180.0)  # a restart takes seconds; 180: load
    return cluster_client


def test_dask_gives_the_local_records_from_the_cached_kernel(client, local):
    from frictionlib.simulation.distributed import kernel_status

    calls = []
    runs, cs = batch(client, progress=lambda *a: calls.append(a))
    assert_same(runs, local)
    assert_same_state(cs, local)
    assert calls[-1] == (N, N, "scenarios") and len(calls) == 3
    mine = kernel_status()
    for worker, status in client.run(kernel_status).items():
        assert status["fingerprint"] == mine["fingerprint"], worker
        assert status["cache_misses"] == 0, status  # loaded from the cache, not compiled
        assert status["cache_hits"] >= 1, status


def test_ctrl_c_cancels_the_chunks_and_keeps_the_finished(client, local):
    def stop(done, total, unit):
        raise KeyboardInterrupt

    with pytest.raises(SimulationInterrupted, match="chunks not finished") as caught:
        batch(client, progress=stop)
    partial = caught.value.partial
    finished = [i for i, r in enumerate(partial) if r is not None]
    assert len(finished) in (CHUNK, N % CHUNK)  # the one chunk collected before the Ctrl-C
    assert_same(partial, local, finished)

    def chunks_left(dask_scheduler):
        return [str(k) for k in dask_scheduler.tasks if "frictionlib-chunk" in str(k)]

    deadline = time.monotonic() + 30.0  # the scheduler forgets cancelled tasks within seconds
    while client.run_on_scheduler(chunks_left) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert client.run_on_scheduler(chunks_left) == []


@pytest.mark.slow
def test_a_killed_worker_is_retried_once(client, local, tmp_path):
    fault = Fault(tmp_path, times=1)
    runs, cs = batch(client, fault=fault)
    assert fault.arrivals() == 2  # died with the first, ran the second
    assert_same(runs, local)
    assert_same_state(cs, local)


@pytest.mark.slow
def test_a_chunk_whose_worker_dies_twice_is_reported(client, local, tmp_path):
    from frictionlib.simulation.distributed import WorkerLost

    fault = Fault(tmp_path, times=2)
    with pytest.raises(WorkerLost, match="scenarios 3–5 died 2 times") as lost:
        batch(client, fault=fault)
    assert lost.value.scenarios == [3, 4, 5]
    assert [r is None for r in lost.value.partial] == [i in (3, 4, 5) for i in range(N)]
    assert_same(lost.value.partial, local, [0, 1, 2, 6])


def test_a_chunk_that_raises_on_a_worker_is_not_retried(client):
    cs = controllers()
    cs[4].kp = "not a gain"  # as above, on a worker: raised there, re-raised here
    with pytest.raises(ValueError) as caught:
        simulate_batch(cs, executor=client, chunk_size=CHUNK, **RUN)
    assert any("scenarios 3–5" in n for n in getattr(caught.value, "__notes__", []))


def test_gain_map_on_an_executor_gives_the_local_map(client):
    from frictionlib.maps import gain_map

    kw = dict(grid={"k1": [300.0, 676.0], "k2": [20.0, 47.4]}, duration=0.5,
              sample_rate=1000.0, plants=PLANTS[:2])
    here, there = gain_map("pd", **kw), gain_map("pd", executor=client, **kw)
    pd.testing.assert_frame_equal(here, there, check_exact=True)
    assert np.isfinite(here["ss_error_m"]).all()
