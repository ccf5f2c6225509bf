"""Auto-checked exercises for the notebooks: ``check("03.1", answer)``.

Each exercise has an id ``"NN.k"`` (NN = the notebook), a question with the
unit the answer is asked in, and a *solution function* that computes the
reference value with the library at check time (nothing is hard-coded, so
a change of the library's defaults changes the expected answer with it).
:func:`check` prints ✓ or ✗ with why — the tolerance, the unit, the common
mistake the answer matches — and never the solution itself; it returns True
or False.

Adding exercises for another notebook NN: create ``frictionlib/exercises/nbNN.py``
defining ``EXERCISES``, a tuple of :class:`Exercise` (see ``nb03.py``), and give
each a reference answer and typical wrong answers in ``solutions/NN.json``
(tests check every exercise against its solution and against each listed wrong
answer). The module is found automatically; no other file changes.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Exercise", "Mistake", "NOTEBOOKS", "EXERCISES", "check", "question",
           "list_exercises"]


@dataclass(frozen=True)
class Mistake:
    """A typical wrong answer: ``value()`` computes what the mistake gives, ``why`` explains it.

    ``why`` must not reveal the solution's value.
    """

    value: Callable[[], float]
    why: str


@dataclass(frozen=True)
class Exercise:
    """One auto-checked exercise.

    Attributes
    ----------
    id : str
        ``"NN.k"``.
    question : str
        What is asked, including the unit.
    unit : str
        The unit the answer is expected in (shown in messages).
    solution : callable
        ``solution() -> float``: the reference value, computed by the library.
    rtol : float
        Relative tolerance of a correct answer.
    mistakes : tuple of Mistake
        Recognised wrong answers, each with its explanation.
    hint : str
        Shown when a wrong answer matches no known mistake.
    """

    id: str
    question: str
    unit: str
    solution: Callable[[], float]
    rtol: float = 0.01
    mistakes: tuple = field(default_factory=tuple)
    hint: str = ""


def _near(a, b, rtol):
    return abs(a - b) <= rtol * max(abs(b), 1e-300)


def _discover():
    """{"NN": EXERCISES tuple} of every ``nbNN`` module of this package."""
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("nb") and info.name[2:].isdigit():
            module = importlib.import_module(f"{__name__}.{info.name}")
            found[info.name[2:]] = tuple(module.EXERCISES)
    return found


#: Exercises by notebook, discovered from the ``nbNN`` modules.
NOTEBOOKS = _discover()


def _build_registry(notebooks):
    registry = {}
    for nb, exercises in notebooks.items():
        for ex in exercises:
            if not ex.id.startswith(nb + "."):
                raise ValueError(f"exercise {ex.id!r} is listed under notebook {nb!r}")
            if ex.id in registry:
                raise ValueError(f"exercise id {ex.id!r} is defined twice")
            registry[ex.id] = ex
    return registry


#: All exercises by id.
EXERCISES = _build_registry(NOTEBOOKS)


def _get(exercise_id):
    try:
        return EXERCISES[exercise_id]
    except KeyError:
        raise ValueError(f"no exercise {exercise_id!r}; known: {', '.join(EXERCISES)}") from None


def question(exercise_id):
    """Print the question of an exercise (and return it)."""
    ex = _get(exercise_id)
    text = f"{ex.id}: {ex.question}"
    print(text)
    return text


def list_exercises(notebook=None):
    """Ids of all exercises, or of one notebook's (``"03"``)."""
    return [i for i in EXERCISES if notebook is None or i.startswith(f"{notebook}.")]


def _as_number(answer):
    if answer is None or isinstance(answer, (bool, np.bool_, str, bytes)):
        return None
    try:
        value = float(answer)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _verdict(ex, answer):
    """(ok, message) without printing."""
    tol = f"±{ex.rtol * 100:g} %"
    value = _as_number(answer)
    if value is None:
        if answer is None:
            return False, f"✗ {ex.id}: no answer yet — replace None by a number in {ex.unit}."
        return False, (f"✗ {ex.id}: {answer!r} is not a number; give a finite number in "
                       f"{ex.unit} (without the unit).")
    expected = float(ex.solution())
    if _near(value, expected, ex.rtol):
        return True, (f"✓ {ex.id}: correct — within {tol} of the library's value, in {ex.unit}.")
    for mistake in ex.mistakes:
        wrong = float(mistake.value())
        if _near(value, wrong, ex.rtol) and not _near(wrong, expected, ex.rtol):
            return False, f"✗ {ex.id}: not quite — {mistake.why}"
    if expected != 0 and value != 0:
        ratio = value / expected
        if _near(-value, expected, ex.rtol):
            return False, f"✗ {ex.id}: the magnitude is right but the sign is wrong."
        exponent = math.log10(abs(ratio))
        nearest = round(exponent)
        if nearest != 0 and abs(exponent - nearest) < math.log10(1 + ex.rtol) and nearest % 3 == 0:
            return False, (f"✗ {ex.id}: off by a factor 10^{nearest:+d} — check the units: the "
                           f"answer is asked in {ex.unit}.")
    hint = f" Hint: {ex.hint}" if ex.hint else ""
    return False, (f"✗ {ex.id}: not within {tol} of the library's value (unit {ex.unit}), and "
                   f"not a mistake this check knows.{hint}")


def check(exercise_id, answer):
    """Check an answer; prints ✓ or ✗ with the reason, never the solution.

    Parameters
    ----------
    exercise_id : str
        e.g. ``"03.1"`` (see :func:`list_exercises`).
    answer : float
        In the unit the question asks for.

    Returns
    -------
    bool
        True if correct within the exercise's tolerance.
    """
    ok, message = _verdict(_get(exercise_id), answer)
    print(message)
    return ok
