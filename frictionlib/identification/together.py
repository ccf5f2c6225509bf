"""Several least-squares searches whose simulations run together, one batch per round.

The output-error fit runs ``starts`` searches (``scipy.optimize.least_squares`` each, whose
loop asks for one residual vector or one Jacobian at a time). Run one after the other, a
search's single residual evaluations each run one simulation on one core, and its Jacobian's
p columns one small batch. :func:`run_together` runs the searches side by side instead: each
in a thread of its own that only does the search's arithmetic, and whenever every search
still running has asked for its next evaluations, the calling thread runs all of them as one
``evaluate`` call — one :func:`frictionlib.simulate_batch` on all cores. A search's path
depends on its own evaluations only, and the batch kernel gives each scenario the same
record whatever runs beside it (``tests/test_engine.py``), so the searches' results are the
ones run one after the other would give, bit for bit.

The simulations (and so the compiled kernel, an executor's futures and a Ctrl-C) stay in the
calling thread; the threads hold no simulation. Progress lines the searches write are
passed on by the calling thread, between batches, by search.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np

__all__ = ["run_together", "Cancelled"]

R = TypeVar("R")

#: A search: given the shared ``evaluate(thetas)`` and ``say(message)``, returns its result.
Search = Callable[[Callable[[np.ndarray], np.ndarray], Callable[[str], Any]], R]


class Cancelled(Exception):
    """Raised in a search whose evaluations will not come (the caller stopped: Ctrl-C, or
    another search's evaluation raised)."""


class _Rounds:
    """The searches' requests of one round, answered together by the calling thread."""

    def __init__(self, evaluate: Callable[[np.ndarray], np.ndarray], parties: int) -> None:
        self.evaluate = evaluate
        self.cond = threading.Condition()
        self.live = parties
        self.pending: list[tuple[int, np.ndarray]] = []
        self.answers: dict[int, np.ndarray] = {}
        self.messages: list[tuple[int, str]] = []
        self.stop: BaseException | None = None

    def ask(self, who: int, thetas: np.ndarray) -> np.ndarray:
        """A search's evaluation (called in its thread): wait for the round's batch."""
        with self.cond:
            if self.stop is not None:
                raise Cancelled("the searches were stopped") from self.stop
            self.pending.append((who, np.atleast_2d(np.asarray(thetas, dtype=float))))
            self.cond.notify_all()
            while who not in self.answers and self.stop is None:
                self.cond.wait()
            if who not in self.answers:
                raise Cancelled("the searches were stopped") from self.stop
            return self.answers.pop(who)

    def say(self, who: int, message: str) -> None:
        with self.cond:
            self.messages.append((who, message))

    def leave(self) -> None:
        with self.cond:
            self.live -= 1
            self.cond.notify_all()

    def next_batch(self) -> list[tuple[int, np.ndarray]] | None:
        """Wait until every running search has asked (their requests, by search), or none
        runs (None)."""
        with self.cond:
            while self.live > 0 and len(self.pending) < self.live and self.stop is None:
                self.cond.wait()
            if not self.pending or self.stop is not None:
                return None
            batch = sorted(self.pending, key=lambda item: item[0])
            self.pending = []
            return batch

    def answer(self, batch: list[tuple[int, np.ndarray]], values: np.ndarray) -> None:
        with self.cond:
            pos = 0
            for who, thetas in batch:
                self.answers[who] = values[pos:pos + len(thetas)]
                pos += len(thetas)
            self.cond.notify_all()

    def cancel(self, reason: BaseException) -> None:
        with self.cond:
            self.stop = reason
            self.cond.notify_all()

    def flush(self, progress: Callable[[str], Any] | None) -> None:
        with self.cond:
            messages, self.messages = self.messages, []
        if progress is not None:
            # By search, in the order each said them (the threads' timing varies).
            for _, message in sorted(messages, key=lambda item: item[0]):
                progress(message)


def run_together(searches: Sequence[Search[R]], evaluate: Callable[[np.ndarray], np.ndarray],
                 *, progress: Callable[[str], Any] | None = None) -> list[R]:
    """Run ``searches`` side by side, their evaluations batched (see the module's text).

    Parameters
    ----------
    searches : sequence of callable
        ``search(evaluate, say)`` → its result; ``evaluate(thetas)`` with thetas of shape
        (k, p) returns residuals of shape (k, n) and blocks until the round's batch ran;
        ``say(message)`` queues a progress line.
    evaluate : callable
        ``evaluate(thetas)`` of shape (N, p) → (N, n): the batch, run in this thread.
    progress : callable, optional
        ``progress(message)``: the searches' lines, after each batch.

    Returns
    -------
    list
        The searches' results, in order.

    Raises
    ------
    Exception
        The first search's exception (by position), or ``evaluate``'s; the other searches
        are cancelled first. A KeyboardInterrupt cancels them and propagates.

    Examples
    --------
    Two Newton searches for a root of x² − 2, from either side, each asking for one value
    at a time; every batch holds one row of each:

    >>> def newton(x):
    ...     def run(evaluate, say):
    ...         nonlocal x
    ...         for _ in range(8):
    ...             x -= float(evaluate(np.array([[x]]))[0, 0]) / (2.0 * x)
    ...         return round(x, 6)
    ...     return run
    >>> sizes = []
    >>> def f(thetas):
    ...     sizes.append(len(thetas))
    ...     return thetas**2 - 2.0
    >>> run_together([newton(1.0), newton(-3.0)], f), set(sizes)
    ([1.414214, -1.414214], {2})
    """
    rounds = _Rounds(evaluate, len(searches))
    results: list[Any] = [None] * len(searches)
    errors: list[BaseException | None] = [None] * len(searches)

    def worker(i: int, search: Search[R]) -> None:
        try:
            results[i] = search(lambda thetas: rounds.ask(i, thetas),
                                lambda message: rounds.say(i, message))
        except BaseException as exc:  # noqa: BLE001 - handed to the calling thread
            errors[i] = exc
            rounds.cancel(exc)
        finally:
            rounds.leave()

    threads = [threading.Thread(target=worker, args=(i, s), daemon=True,
                                name=f"frictionlib search {i + 1}")
               for i, s in enumerate(searches)]
    for t in threads:
        t.start()
    try:
        while (batch := rounds.next_batch()) is not None:
            rounds.flush(progress)
            values = rounds.evaluate(np.vstack([thetas for _, thetas in batch]))
            rounds.answer(batch, np.asarray(values))
    except BaseException as exc:
        rounds.cancel(exc)
        for t in threads:
            t.join()
        raise
    for t in threads:
        t.join()
    rounds.flush(progress)
    first = next((e for e in errors if e is not None and not isinstance(e, Cancelled)), None)
    if first is not None:
        raise first
    return results
