"""Auto-checked exercises for the notebooks: ``check("03.1", answer)``.

Each exercise has an id ``"NN.k"`` (NN = the notebook), a question with the
unit the answer is asked in, and a *solution function* that computes the
reference value with the library at check time (nothing is hard-coded, so
a change of the library's defaults changes the expected answer with it).
:func:`check` prints ✓ or ✗ with why — the tolerance, the unit, the common
mistake the answer matches — and never the solution itself. It returns
nothing, so an exercise cell shows the sentence and no ``Out[n]:`` value;
:func:`verdict` gives the same judgement as a value, without printing.

Every :func:`check` of the session is remembered: :func:`progress` shows which
exercises of a notebook are done and correct and can save a small JSON record
for the student to submit; :func:`answers` is what the instructor's grader
(:mod:`frictionlib.course`) reads after re-executing a submitted notebook.

Adding exercises for another notebook NN (two digits, optionally a letter:
``05b``): create ``frictionlib/exercises/nbNN.py`` defining ``EXERCISES``, a
tuple of :class:`Exercise` (see ``nb03.py``), give each a reference answer and
typical wrong answers in ``solutions/NN.json`` (tests check every exercise
against its solution and against each listed wrong answer), and write its
worked solution in ``solutions/NN.md`` (a test executes it and compares). The
module is found automatically; no other file changes.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import pkgutil
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Exercise", "Mistake", "Verdict", "NOTEBOOKS", "EXERCISES", "check", "verdict",
           "question", "list_exercises", "notebook_of", "answers", "progress",
           "progress_record", "RECORD_FORMAT"]

#: A notebook's id in an exercise id and a module name: two digits and an optional letter.
NOTEBOOK_ID = re.compile(r"\d\d[a-z]?")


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
    """{"NN": EXERCISES tuple} of every ``nbNN`` (or ``nbNNx``) module of this package."""
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("nb") and NOTEBOOK_ID.fullmatch(info.name[2:]):
            module = importlib.import_module(f"{__name__}.{info.name}")
            found[info.name[2:]] = tuple(module.EXERCISES)
    return found


#: Exercises by notebook, discovered from the ``nbNN`` modules.
NOTEBOOKS: tuple[str, ...] = _discover()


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
EXERCISES: dict[str, Exercise] = _build_registry(NOTEBOOKS)


def _get(exercise_id):
    try:
        return EXERCISES[exercise_id]
    except KeyError:
        raise ValueError(f"no exercise {exercise_id!r}; known: {', '.join(EXERCISES)}") from None


def question(exercise_id: str) -> str:
    """Print the question of an exercise, with the unit of its answer (and return the text).

    Parameters
    ----------
    exercise_id : str
        e.g. ``"03.1"`` (see :func:`list_exercises`).

    Returns
    -------
    str
        ``"NN.k: question"``.

    Examples
    --------
    >>> text = question("00.2")  # doctest: +ELLIPSIS
    00.2: Property 1 bounds the bristle deflection: ... Answer in µm.
    """
    ex = _get(exercise_id)
    text = f"{ex.id}: {ex.question}"
    print(text)
    return text


def list_exercises(notebook: str | None = None) -> list[str]:
    """Ids of all exercises, or of one notebook's.

    Parameters
    ----------
    notebook : str, optional
        The notebook's id, e.g. ``"03"``.

    Returns
    -------
    list of str

    Examples
    --------
    >>> list_exercises("00")
    ['00.1', '00.2', '00.3']
    """
    return [i for i in EXERCISES if notebook is None or notebook_of(i) == notebook]


def notebook_of(exercise_id: str) -> str:
    """The notebook id of an exercise id (``"05b.2"`` → ``"05b"``).

    Examples
    --------
    >>> notebook_of("03.4")
    '03'
    """
    notebook, dot, number = str(exercise_id).partition(".")
    if not (dot and NOTEBOOK_ID.fullmatch(notebook) and number.isdigit()):
        raise ValueError(f"{exercise_id!r} is not an exercise id; ids look like '03.1' "
                         "(notebook, dot, number)")
    return notebook


def _as_number(answer):
    if answer is None or isinstance(answer, (bool, np.bool_, str, bytes)):
        return None
    try:
        value = float(answer)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _dimensionless(unit):
    return unit.strip() in ("", "-", "1", "dimensionless")


def _in_unit(unit):
    """How a message names the unit: "in N", or "as a plain number" when dimensionless."""
    if _dimensionless(unit):
        return "as a plain number (dimensionless)"
    return f"in {unit}"


def _a_number(unit, finite=False):
    """What to type: "a number, in N", or "a plain number (dimensionless)" (said once)."""
    kind = "finite " if finite else ""
    if _dimensionless(unit):
        return f"a {kind}plain number (dimensionless)"
    return f"a {kind}number, in {unit}" + (" (without the unit)" if finite else "")


@dataclass(frozen=True)
class Verdict:
    """The judgement of one answer: what :func:`check` prints, as a value.

    Attributes
    ----------
    exercise : str
        The exercise id.
    correct : bool
        Whether the answer is within the exercise's tolerance.
    message : str
        The sentence :func:`check` prints (✓ or ✗ with why; never the solution).
    """

    exercise: str
    correct: bool
    message: str

    def __str__(self):
        return self.message


def _verdict(ex, answer):
    """(ok, message) without printing."""
    tol = f"±{ex.rtol * 100:g} %"
    unit = _in_unit(ex.unit)
    value = _as_number(answer)
    if value is None:
        if answer is None:
            return False, f"✗ {ex.id}: no answer yet — replace None by {_a_number(ex.unit)}."
        return False, (f"✗ {ex.id}: {answer!r} is not a number; give "
                       f"{_a_number(ex.unit, finite=True)}.")
    expected = float(ex.solution())
    if _near(value, expected, ex.rtol):
        return True, f"✓ {ex.id}: correct — within {tol} of the library's value, {unit}."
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
                           f"answer is asked {unit}.")
    hint = f" Hint: {ex.hint}" if ex.hint else ""
    return False, (f"✗ {ex.id}: not within {tol} of the library's value ({unit}), and "
                   f"not a mistake this check knows.{hint}")


def verdict(exercise_id: str, answer: object) -> Verdict:
    """Judge an answer without printing or remembering it.

    Parameters
    ----------
    exercise_id : str
        e.g. ``"03.1"``.
    answer : float
        In the unit the question asks for.

    Returns
    -------
    Verdict
        ``correct`` and the ``message`` :func:`check` would print.

    Examples
    --------
    >>> verdict("00.1", None).correct
    False
    >>> print(verdict("00.1", None))
    ✗ 00.1: no answer yet — replace None by a number, in N.
    """
    ok, message = _verdict(_get(exercise_id), answer)
    return Verdict(exercise_id, ok, message)


#: The answers given to :func:`check` in this session: {exercise id: (answer, Verdict)}.
_LOG: dict[str, tuple[object, Verdict]] = {}


def check(exercise_id: str, answer: object) -> None:
    """Check an answer: print ✓ or ✗ with the reason (never the solution) and remember it.

    Returns nothing, so an exercise cell shows the sentence and no ``Out[n]:`` value
    (:func:`verdict` gives the judgement as a value). The last answer per exercise is
    what :func:`progress` reports and the grader reads (:func:`answers`).

    Parameters
    ----------
    exercise_id : str
        e.g. ``"03.1"`` (see :func:`list_exercises`).
    answer : float
        In the unit the question asks for.

    Examples
    --------
    >>> check("00.3", 1.0)  # doctest: +ELLIPSIS
    ✗ 00.3: not within ±1 % of the library's value (in rad/s), and not a mistake this ...
    """
    result = verdict(exercise_id, answer)
    _LOG[exercise_id] = (answer, result)
    print(result.message)


def _jsonable(answer):
    """An answer as JSON can hold it: a finite float, or None when it is not a number."""
    return _as_number(answer)


def answers(notebook: str | None = None) -> dict[str, dict[str, Any]]:
    """The answers checked in this session, as the grader reads them.

    Parameters
    ----------
    notebook : str, optional
        Only this notebook's exercises.

    Returns
    -------
    dict
        ``{exercise id: {"answer": float or None, "given": repr of what was passed}}``;
        ``answer`` is None when what was passed is not a finite number (``given`` says
        what it was: ``'None'``, ``"'45 µm'"``, ``'nan'`` …).

    Examples
    --------
    >>> check("00.1", 4.2)  # doctest: +ELLIPSIS
    ✗ 00.1: not quite — ...
    >>> answers("00")["00.1"]
    {'answer': 4.2, 'given': '4.2'}
    """
    return {i: {"answer": _jsonable(a), "given": repr(a)}
            for i, (a, _) in sorted(_LOG.items())
            if notebook is None or notebook_of(i) == notebook}


#: The ``format`` field of a progress record (:func:`progress_record`).
RECORD_FORMAT: str = "frictionlib-progress/1"


def _status(exercise_id):
    if exercise_id not in _LOG:
        return "not attempted"
    answer, result = _LOG[exercise_id]
    if result.correct:
        return "correct"
    return "no answer yet" if answer is None else "not yet correct"


def _current_notebook():
    seen = sorted({notebook_of(i) for i in _LOG})
    return seen[0] if len(seen) == 1 else None


def progress_record(notebook: str) -> dict[str, Any]:
    """This session's progress on one notebook as a small JSON-ready record.

    Parameters
    ----------
    notebook : str
        e.g. ``"03"``.

    Returns
    -------
    dict
        ``format`` (:data:`RECORD_FORMAT`), ``notebook``, ``saved`` (UTC time), counts
        ``correct``/``attempted``/``total``, and per exercise its ``status`` (``"correct"``,
        ``"not yet correct"``, ``"no answer yet"``, ``"not attempted"``), ``answer`` and
        ``message``. It is the student's own account: the grader re-executes the notebook
        and does not trust it.

    Examples
    --------
    >>> record = progress_record("00")
    >>> record["format"], record["total"]
    ('frictionlib-progress/1', 3)
    """
    ids = list_exercises(notebook)
    if not ids:
        raise ValueError(f"notebook {notebook!r} has no exercises; notebooks with exercises: "
                         f"{', '.join(NOTEBOOKS)}")
    exercises = {}
    for i in ids:
        entry = {"status": _status(i)}
        if i in _LOG:
            answer, result = _LOG[i]
            entry.update(answer=_jsonable(answer), given=repr(answer), message=result.message)
        exercises[i] = entry
    return {
        "format": RECORD_FORMAT,
        "notebook": notebook,
        "saved": datetime.now(UTC).isoformat(timespec="seconds"),
        "correct": sum(e["status"] == "correct" for e in exercises.values()),
        "attempted": sum(e["status"] != "not attempted" for e in exercises.values()),
        "total": len(ids),
        "exercises": exercises,
    }


def progress(notebook: str | None = None, save: str | os.PathLike[str] | None = None) -> None:
    """Print which exercises of a notebook are done and correct; optionally save a record.

    Parameters
    ----------
    notebook : str, optional
        e.g. ``"03"``; by default the notebook whose exercises were checked in this session.
    save : str or path, optional
        Write :func:`progress_record` as JSON to this file (to submit with the notebook).

    Examples
    --------
    >>> check("00.2", 10.0)  # doctest: +ELLIPSIS
    ✗ 00.2: not quite — ...
    >>> progress("00")  # doctest: +ELLIPSIS
    Notebook 00: ... of 3 exercises correct.
    ...
      00.2  not yet correct  your answer 10.0
    ...
    """
    if notebook is None:
        notebook = _current_notebook()
        if notebook is None:
            if not _LOG:
                print("No exercise has been checked in this session yet: run the exercise "
                      "cells first, or name the notebook, e.g. progress(\"03\").")
                return
            raise ValueError("exercises of several notebooks were checked in this session "
                             f"({', '.join(sorted({notebook_of(i) for i in _LOG}))}); name "
                             "one, e.g. progress(\"03\")")
    record = progress_record(notebook)
    print(f"Notebook {notebook}: {record['correct']} of {record['total']} exercises correct.")
    for i, entry in record["exercises"].items():
        given = f"your answer {entry['given']}" if "given" in entry else ""
        print(f"  {i:<5} {entry['status']:<16} {given}".rstrip())
    if save is not None:
        path = Path(save)
        path.write_text(json.dumps(record, indent=1, ensure_ascii=False) + "\n",
                        encoding="utf-8")
        print(f"Saved to {path} — submit it together with the notebook.")
