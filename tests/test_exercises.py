"""Every exercise check passes on its reference solution and fails on typical wrong answers.

The solutions live in ``solutions/NN.json``, one file per notebook (outside
``notebooks/``); each wrong answer names a phrase its explanation must contain.
"""

import json
import math
import re
from pathlib import Path

import pytest

from frictionlib import exercises
from frictionlib.exercises import EXERCISES, check, nb03, verdict

SOLUTION_DIR = Path(__file__).resolve().parent.parent / "solutions"
SOLUTIONS = {}
for _path in sorted(SOLUTION_DIR.glob("*.json")):
    SOLUTIONS.update({k: v for k, v in json.loads(_path.read_text(encoding="utf-8")).items()
                      if not k.startswith("_")})
IDS = sorted(EXERCISES)
WRONG = [(i, w["answer"], w["explanation"]) for i in IDS for w in SOLUTIONS[i]["wrong"]]


def _forms(value):
    """Ways the solution could leak into a message."""
    return {f"{value:.{n}g}" for n in (3, 4, 5)} | {f"{value:.2f}", f"{value:.1f}"}


def test_every_exercise_has_a_solution_and_wrong_answers():
    missing = [i for i in IDS if i not in SOLUTIONS or not SOLUTIONS[i].get("wrong")]
    assert not missing, f"exercises without a solution or wrong answers: {missing}"
    assert {i.split(".")[0] for i in IDS} >= {"00", "03"}
    for nb in exercises.NOTEBOOKS:
        assert len(exercises.list_exercises(nb)) >= 2, f"notebook {nb} has < 2 exercises"


@pytest.fixture(autouse=True)
def _fresh_log():
    """Each test starts with no remembered answers (check() records into a session log)."""
    exercises._LOG.clear()
    yield
    exercises._LOG.clear()


@pytest.mark.parametrize("exercise_id", IDS)
def test_solution_passes(exercise_id, capsys):
    assert verdict(exercise_id, SOLUTIONS[exercise_id]["answer"]).correct is True
    assert check(exercise_id, SOLUTIONS[exercise_id]["answer"]) is None
    out = capsys.readouterr().out
    assert out.startswith(f"✓ {exercise_id}")
    assert exercises._in_unit(EXERCISES[exercise_id].unit) in out


@pytest.mark.parametrize("exercise_id,answer,phrase", WRONG)
def test_wrong_answer_fails_with_explanation(exercise_id, answer, phrase, capsys):
    assert verdict(exercise_id, answer).correct is False
    check(exercise_id, answer)
    out = capsys.readouterr().out
    assert out.startswith(f"✗ {exercise_id}")
    assert phrase in out, out


@pytest.mark.parametrize("exercise_id", IDS)
def test_messages_never_reveal_the_solution(exercise_id, capsys):
    ex = EXERCISES[exercise_id]
    expected = ex.solution()
    answers = [SOLUTIONS[exercise_id]["answer"], None, "twelve", -expected, expected * 7.3]
    answers += [w["answer"] for w in SOLUTIONS[exercise_id]["wrong"]]
    for answer in answers:
        check(exercise_id, answer)
    out = capsys.readouterr().out
    leaks = [f for f in _forms(expected) if f in out]
    assert not leaks, f"{exercise_id} message shows the solution ({leaks}):\n{out}"


def test_solutions_are_computed_by_the_library_at_check_time(monkeypatch, capsys):
    # Double the pulley radius of the question: the expected resolution must follow it.
    assert verdict("03.1", SOLUTIONS["03.1"]["answer"]).correct
    monkeypatch.setattr(nb03, "_PULLEY", 0.040)
    assert not verdict("03.1", SOLUTIONS["03.1"]["answer"]).correct
    assert verdict("03.1", 2 * SOLUTIONS["03.1"]["answer"]).correct


@pytest.mark.parametrize("answer,phrase", [(None, "no answer yet"), ("45 µm", "not a number"),
                                           (True, "not a number"), (math.nan, "not a number"),
                                           (-34.91, "sign is wrong"), (99.0, "not within")])
def test_non_answers_and_unknown_mistakes(answer, phrase, capsys):
    assert verdict("03.1", answer).correct is False
    check("03.1", answer)
    assert phrase in capsys.readouterr().out


def test_unknown_id_and_registry_rules():
    with pytest.raises(ValueError, match="no exercise"):
        check("99.9", 1.0)
    with pytest.raises(ValueError, match="listed under notebook"):
        exercises._build_registry({"05": nb03.EXERCISES})
    with pytest.raises(ValueError, match="defined twice"):
        exercises._build_registry({"03": nb03.EXERCISES + nb03.EXERCISES[:1]})


def test_question_prints_the_unit(capsys):
    for i in IDS:
        assert EXERCISES[i].unit in exercises.question(i)
    capsys.readouterr()


@pytest.mark.parametrize("unit", ["-", "dimensionless", ""])
def test_dimensionless_units_read_as_a_sentence(unit, monkeypatch):
    # Issue 12: "replace None by a number in -." — a dimensionless answer is "a plain number".
    ex = EXERCISES["08.1"]
    monkeypatch.setitem(EXERCISES, "08.1", exercises.Exercise(
        ex.id, ex.question, unit, ex.solution, ex.rtol, ex.mistakes, ex.hint))
    for answer in (None, "x", ex.solution(), 1e9):
        message = verdict("08.1", answer).message
        assert "plain number" in message and " in -" not in message and "in ." not in message
    # ... and says it once (it read "replace None by a number, as a plain number (…)").
    assert verdict("08.1", None).message.count("number") == 1


def test_check_returns_nothing_so_no_out_prompt(capsys):
    # An exercise cell ends with check(...): a returned value would show as a red Out[n].
    assert check("00.1", None) is None
    assert capsys.readouterr().out.startswith("✗ 00.1: no answer yet")


def test_answers_keep_the_last_check_per_exercise_as_json(capsys):
    check("00.1", 4.2)
    check("00.1", SOLUTIONS["00.1"]["answer"])
    check("00.2", "21 µm")
    check("00.3", math.nan)
    check("03.1", None)
    got = exercises.answers("00")
    assert got == {"00.1": {"answer": SOLUTIONS["00.1"]["answer"],
                            "given": repr(SOLUTIONS["00.1"]["answer"])},
                   "00.2": {"answer": None, "given": "'21 µm'"},
                   "00.3": {"answer": None, "given": "nan"}}
    assert json.loads(json.dumps(exercises.answers())) == exercises.answers()
    assert set(exercises.answers()) == {"00.1", "00.2", "00.3", "03.1"}
    capsys.readouterr()


def test_progress_shows_status_in_words_and_saves_a_record(tmp_path, capsys):
    check("00.1", SOLUTIONS["00.1"]["answer"])
    check("00.2", 20.0)
    capsys.readouterr()
    exercises.progress(save=tmp_path / "p.json")  # the notebook follows from the checks
    out = capsys.readouterr().out
    assert out.startswith("Notebook 00: 1 of 3 exercises correct.")
    lines = out.splitlines()
    assert "correct" in lines[1] and "not yet correct" in lines[2] and "not attempted" in lines[3]
    for word in ("True", "False", "nan", "None"):
        assert word not in out
    record = json.loads((tmp_path / "p.json").read_text(encoding="utf-8"))
    assert record["format"] == exercises.RECORD_FORMAT and record["notebook"] == "00"
    assert (record["correct"], record["attempted"], record["total"]) == (1, 2, 3)
    assert record["exercises"]["00.2"]["status"] == "not yet correct"
    assert record["exercises"]["00.3"] == {"status": "not attempted"}


def test_progress_without_checks_or_with_several_notebooks(capsys):
    exercises.progress()
    assert "No exercise has been checked" in capsys.readouterr().out
    check("00.1", 1.0)
    check("03.1", 1.0)
    with pytest.raises(ValueError, match="several notebooks"):
        exercises.progress()
    with pytest.raises(ValueError, match="no exercises"):
        exercises.progress_record("99")
    capsys.readouterr()


def test_notebook_ids_with_a_letter():
    # Notebooks such as 05b: ids "05b.1", modules nb05b.py.
    assert exercises.notebook_of("05b.2") == "05b"
    assert exercises.NOTEBOOK_ID.fullmatch("05b") and not exercises.NOTEBOOK_ID.fullmatch("5b")
    with pytest.raises(ValueError, match="not an exercise id"):
        exercises.notebook_of("05-1")


# -- worked solutions: solutions/NN.md, one per solutions/NN.json ----------------------------

WORKED_SECTION = re.compile(r"^## (\d\d[a-z]?\.\d+)\b.*$", re.M)
CODE_BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def _worked_sections(text):
    """[(exercise id or "", section text)]: the page's preamble, then one per ``## NN.k``."""
    parts = WORKED_SECTION.split(text)
    return [("", parts[0])] + list(zip(parts[1::2], parts[2::2]))


@pytest.mark.parametrize("json_path", sorted(SOLUTION_DIR.glob("*.json")), ids=lambda p: p.stem)
def test_worked_solution_computes_the_stored_answer(json_path, capsys):
    page = json_path.with_suffix(".md")
    assert page.is_file(), f"{json_path.name} has no worked solution {page.name}"
    stored = {k: v["answer"] for k, v in json.loads(json_path.read_text("utf-8")).items()
              if not k.startswith("_")}
    sections = _worked_sections(page.read_text(encoding="utf-8"))
    covered = [i for i, _ in sections if i]
    assert covered == sorted(stored), f"{page.name} sections {covered} ≠ exercises {sorted(stored)}"
    namespace = {}
    for exercise_id, body in sections:
        namespace.pop("answer", None)
        blocks = CODE_BLOCK.findall(body)
        for block in blocks:
            exec(compile(block, f"{page.name} § {exercise_id or 'preamble'}", "exec"), namespace)
        if not exercise_id:
            continue
        assert blocks and "answer" in namespace, f"{page.name} § {exercise_id} computes no answer"
        answer = float(namespace["answer"])
        # The stored answer is rounded as a student would type it; the exercise's own tolerance
        # (0.3 %–3 %) is the band within which check() accepts it, so the same band here.
        rtol = EXERCISES[exercise_id].rtol
        assert answer == pytest.approx(stored[exercise_id], rel=rtol), exercise_id
        assert verdict(exercise_id, answer).correct, exercise_id
        # Reasoning, not only a number: some prose beside the code.
        prose = CODE_BLOCK.sub("", body)
        assert len(prose.split()) >= 40, f"{page.name} § {exercise_id} explains too little"
    capsys.readouterr()
