"""identify() and its bootstrap of re-fits on an executor (issue 28 item 1): the same fit, bit
for bit, whether the simulations run here, on a thread pool, or on a dask LocalCluster of 2
worker processes (slow); the starts run side by side give the starts run alone.

Every comparison is exact: the executor runs the same compiled kernel on the same scenarios
(frictionlib.simulation.distributed), and the bootstrap draws its random numbers in this
process, so any difference is a bug. The fits hold the presliding parameters and use one
start, a short record and the smallest bootstrap, to stay cheap on two shared cores.
"""

import os
import pathlib
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest

from frictionlib import identification as idf
from frictionlib.identification import coverage as cv
from frictionlib.identification.bootstrap import bootstrap
from frictionlib.identification.together import Cancelled, run_together

HELD = {"sigma0": cv.STUDY_PLANT.sigma0, "sigma1": cv.STUDY_PLANT.sigma1}
FIT = dict(starts=1, fixed=HELD, bootstrap=10, max_iter=4)
TESTS = str(pathlib.Path(__file__).resolve().parent)


@pytest.fixture(scope="module")
def record():
    # A 4 s study record with the unlogged disturbance: the bootstrap calibrates a force.
    return cv.mismatch_records(1, seed=5, duration=4.0)[0]


@pytest.fixture(scope="module")
def local(record):
    return idf.identify(record, **FIT)


def assert_same_fit(a, b):
    pd.testing.assert_frame_equal(a.parameters, b.parameters, check_exact=True)
    assert np.array_equal(a.bootstrap.replicates, b.bootstrap.replicates)
    assert a.bootstrap.disturbance == b.bootstrap.disturbance
    assert a.settings["evaluations"] == b.settings["evaluations"]


def test_the_fit_on_a_thread_pool_is_the_local_fit(record, local):
    assert local.bootstrap is not None and local.bootstrap.disturbance > 0
    with ThreadPoolExecutor(2) as pool:
        there = idf.identify(record, executor=pool, **FIT)
    assert_same_fit(there, local)


class _Spy:
    """A BootstrapProblem whose positions are the input's response of a linear model
    x = θ₀ u + θ₁ (noise-free); it records the executor of each simulate call."""

    closed = False

    def __init__(self, n=400):
        self.t = np.arange(n) / 1000.0
        self.u = np.sin(7.0 * self.t)
        self.records = (type("R", (), {"n": n})(),)
        self.seen = []

    def simulate(self, thetas, substep, extras=None, *, executor=None):
        self.seen.append(executor)
        out = []
        for i, th in enumerate(np.atleast_2d(thetas)):
            x = th[0] * self.u + th[1]
            if extras is not None:
                x = x + np.cumsum(np.cumsum(extras[i][0])) * 1e-6
            out.append([x])
        return out

    def lower(self):
        return np.array([-10.0, -10.0])

    def upper(self):
        return np.array([10.0, 10.0])


def test_bootstrap_sends_every_batch_to_the_executor_given():
    spy = _Spy()
    theta = np.array([1.0, 0.0])
    J = np.column_stack([spy.u, np.ones_like(spy.u)])
    r = np.random.default_rng(1).normal(0.0, 1e-4, spy.u.size)
    marker = object()  # the executor is only passed on: the spy runs every batch itself
    kw = dict(substep=1e-3, counts=[None], level_guess=0.01, replicates=10, seed=3)
    here = bootstrap(spy, theta, J, r, **kw)
    spy.seen.clear()
    there = bootstrap(spy, theta, J, r, executor=marker, **kw)
    assert spy.seen and all(e is marker for e in spy.seen)
    assert np.array_equal(here.replicates, there.replicates)


def test_starts_side_by_side_are_the_starts_alone(record):
    # Three starts together (each round's evaluations one batch, the first start's beside
    # the others') against the first start alone: the same path, so the same optimum and
    # evaluations, bit for bit.
    together = idf.identify(record, starts=3, fixed=HELD, bootstrap=0, max_iter=3)
    alone = idf.identify(record, starts=1, fixed=HELD, bootstrap=0, max_iter=3)
    first = together.starts.iloc[0]
    assert first["cost"] == alone.starts.iloc[0]["cost"]
    assert first["evaluations"] == alone.starts.iloc[0]["evaluations"]
    assert len(together.starts) == 3


def test_a_failing_search_cancels_the_others_and_its_error_propagates():
    def good(evaluate, say):
        for _ in range(50):
            evaluate(np.zeros((1, 1)))
        return "done"

    def bad(evaluate, say):
        evaluate(np.zeros((1, 1)))
        raise RuntimeError("search 2 broke")

    with pytest.raises(RuntimeError, match="search 2 broke"):
        run_together([good, bad], lambda th: th)

    def broken_batch(thetas):
        raise ValueError("the batch failed")

    with pytest.raises(ValueError, match="the batch failed"):
        run_together([good, good], broken_batch)
    assert issubclass(Cancelled, Exception)


# -- a dask LocalCluster of 2 worker processes -----------------------------------------------------

@pytest.mark.slow
def test_the_fit_on_a_dask_local_cluster_is_the_local_fit(record, local):
    distributed = pytest.importorskip("distributed")
    path = os.pathsep.join([TESTS] + [p for p in [os.environ.get("PYTHONPATH")] if p])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", env={"PYTHONPATH": path}) as cluster:
        with distributed.Client(cluster) as client:
            client.wait_for_workers(2, timeout=180.0)  # 180 s: workers start under load
            there = idf.identify(record, executor=client, **FIT)
    assert_same_fit(there, local)
