"""Faults for tests/test_distributed.py: a worker that dies.

A :class:`Fault` rides on a controller as an extra attribute (the kernel ignores it: it reads
only the declared parameters). When it is unpickled in a process other than the test's — on a
worker, receiving its chunk — it counts its arrival in ``folder`` and, for the first ``times``
arrivals, ends that process at once (a killed worker). In the test's own process it does
nothing. (It dies while the worker reads its chunk off the wire, so it cannot stand for a
chunk that raises: an exception there breaks the worker's connection, not the task.) The workers
import this module by name, so its folder (tests/) is put on their PYTHONPATH.
"""

from __future__ import annotations

import os
import pathlib
import uuid


class Fault:
    """Ends the worker process it arrives in, the first ``times`` times."""

    def __init__(self, folder, times=1, home=None):
        self.folder, self.times = str(folder), int(times)
        self.home = os.getpid() if home is None else home

    def __reduce__(self):
        return _arrive, (self.folder, self.times, self.home)

    def arrivals(self):
        """How many times it was unpickled on a worker so far."""
        return len(list(pathlib.Path(self.folder).glob("arrival-*")))


def _arrive(folder, times, home):
    fault = Fault(folder, times, home)
    if os.getpid() == home:
        return fault
    before = fault.arrivals()
    (pathlib.Path(folder) / f"arrival-{os.getpid()}-{uuid.uuid4().hex}").touch()
    if before < times:
        os._exit(17)  # as a worker killed by the kernel's OOM killer, or a node lost
    return fault
