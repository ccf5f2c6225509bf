"""Course delivery (frictionlib.course): the hand-out carries no solution, the library installs
without the repository, and the grader marks re-executed submissions against solutions/."""

import copy
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import nbformat
import pytest

from frictionlib import cli, course

ROOT = Path(__file__).resolve().parent.parent
SOLUTIONS = ROOT / "solutions"
NB00 = ROOT / "notebooks" / "00_start_here.ipynb"

#: Numbers that the course notebooks themselves state and an exercise also asks for, found by
#: scan_for_answers in the hand-out: (exercise, notebook file) → why it is there. Anything else
#: found fails the test (a new leak: rephrase the notebook, or add it here with a reason).
KNOWN_IN_COURSE_TEXT = {
    ("00.2", "02_friction_phenomena.ipynb"):
        "02 states Property 1's bound F_S/σ0 = 21.5 µm; 00.2 is pre-lab work done before 02",
    ("00.2", "03_simulated_servo.ipynb"): "03 quotes the same bound, after 00",
    ("00.2", "07_new_controller.ipynb"): "07 quotes the same bound, after 00",
    ("00.2", "05b_your_own_data.ipynb"):
        "05b compares the same bound with one encoder count (why σ0, σ1 are not identifiable), "
        "after 00",
    ("09.3", "02_friction_phenomena.ipynb"):
        "a coincidence: '10.1' is the number of a section heading of 02, not 09.3's answer",
}


def _solution_values():
    return course.load_solutions(SOLUTIONS)


# -- the hand-out ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def handout(tmp_path_factory):
    out = tmp_path_factory.mktemp("handout") / "lab"
    return course.handout(out)


def test_handout_has_every_notebook_without_outputs(handout):
    repo = sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert [p.name for p in handout.notebooks] == repo
    for path in handout.notebooks:
        nb = nbformat.read(path, as_version=4)
        source = nbformat.read(ROOT / "notebooks" / path.name, as_version=4)
        assert [c.source for c in nb.cells] == [c.source for c in source.cells]
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None, path.name
        assert set(nb.metadata) <= {"kernelspec", "language_info"}
    files = sorted(str(p.relative_to(handout.folder)) for p in handout.folder.rglob("*")
                   if p.is_file())
    assert files == sorted(["README.md", "requirements.txt", handout.wheel.name]
                           + [f"notebooks/{n}" for n in repo])
    with zipfile.ZipFile(handout.archive) as z:
        assert sorted(z.namelist()) == sorted(f"lab/{f}" for f in files)


def test_handout_contains_no_solution(handout):
    # 1. Nothing of solutions/ by name or by content, anywhere (archives included).
    every = [n for n, _ in course._texts(handout.folder.parent, handout.folder.parent)]
    assert not [n for n in every if "solution" in n.split("!")[-1].lower()]
    fingerprints = ["Reference answers to the notebooks' exercises", "# Worked solutions"]
    fingerprints += [f'"answer": {json.dumps(v["answer"])}' for p in SOLUTIONS.glob("*.json")
                     for k, v in json.loads(p.read_text("utf-8")).items() if not k.startswith("_")]
    for name, text in course._texts(handout.folder.parent, handout.folder.parent):
        found = [f for f in fingerprints if f in text]
        assert not found, f"{name} contains solution text {found}"
    # 2. Every stored answer value (≥ 3 significant digits) grepped in the notebooks and the
    # README: only the known places where the course text itself states the number.
    hits = course.scan_for_answers(handout.folder, _solution_values(), archives=False)
    unknown = [h for h in hits if (h.exercise, Path(h.file).name) not in KNOWN_IN_COURSE_TEXT]
    assert not unknown, "answers in the hand-out:\n" + "\n".join(
        f"{h.exercise} = {h.text} in {h.file}: …{h.context}…" for h in unknown)
    # handout() reports the same places to the instructor
    assert set(hits) == set(handout.answer_hits)


def test_the_leak_search_finds_a_planted_solution(handout, tmp_path):
    # The search of the test above can fail: a copy of the hand-out with one worked solution
    # page and one answer in a notebook output is caught on both.
    copy_dir = tmp_path / "lab"
    shutil.copytree(handout.folder, copy_dir)
    shutil.copy(SOLUTIONS / "03.md", copy_dir / "notes.md")
    nb_path = copy_dir / "notebooks" / "00_start_here.ipynb"
    nb = nbformat.read(nb_path, as_version=4)
    code = next(c for c in nb.cells if c.cell_type == "code")
    code.outputs = [nbformat.v4.new_output("stream", name="stdout", text="σ1 = 141.4 rad/s\n")]
    nbformat.write(nb, nb_path)
    hits = {(h.exercise, Path(h.file).name)
            for h in course.scan_for_answers(copy_dir, _solution_values())}
    assert ("03.1", "notes.md") in hits and ("00.3", "00_start_here.ipynb") in hits


def test_handout_readme_and_requirements(handout):
    readme = (handout.folder / "README.md").read_text(encoding="utf-8")
    for nb in handout.notebooks:
        assert f"notebooks/{nb.name}" in readme
    assert handout.wheel.name in readme and "progress(" in readme and "../shared" not in readme
    reqs = (handout.folder / "requirements.txt").read_text(encoding="utf-8").splitlines()
    pins = [r for r in reqs if r and not r.startswith("#")]
    assert pins and all("==" in r for r in pins) and not any(r.startswith("-e") for r in pins)
    assert {r.split("==")[0] for r in pins} >= {"numpy", "scipy", "pandas", "matplotlib",
                                                 "ipywidgets", "ipykernel"}


def test_handout_wheel_carries_the_data_and_no_instructor_material(handout):
    with zipfile.ZipFile(handout.wheel) as z:
        names = z.namelist()
    data = sorted(p.name for p in (ROOT / "frictionlib" / "data").iterdir() if p.is_file())
    assert sorted(Path(n).name for n in names if n.startswith("frictionlib/data/")) == data
    assert not [n for n in names if not (n.startswith("frictionlib/")
                                         or n.startswith("frictionlib-"))]


def test_handout_refuses_to_overwrite(handout, tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        course.handout(tmp_path / "x", wheel=False)
    with pytest.raises(ValueError, match="no notebooks"):
        course.handout(tmp_path / "y", notebooks=tmp_path, wheel=False)


# -- the library without the repository ------------------------------------------------------

def _copy_tree(dst):
    """The working tree as a clean clone would have it (solutions/ included), minus caches."""
    ignore = shutil.ignore_patterns(".git", ".venv*", "__pycache__", "*.egg-info", "build",
                                    "dist", "_build", "test-artifacts", ".ipynb_checkpoints",
                                    ".hypothesis", "external")
    shutil.copytree(ROOT, dst, ignore=ignore, symlinks=True)
    return dst


def _run(cmd, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert done.returncode == 0, f"{cmd}\n{done.stdout}\n{done.stderr}"
    return done.stdout


@pytest.mark.slow
def test_wheel_and_plain_install_in_a_fresh_venv_run_notebook_00(tmp_path):
    """`pip install .` (not editable) and the built wheel both carry frictionlib/data and never
    solutions/; notebook 00 runs against the installed wheel (≈ 25 s)."""
    src = _copy_tree(tmp_path / "src")
    env_dir = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", str(env_dir)])
    py = str(env_dir / "bin" / "python")
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
                .strip())
    offline = ["--no-deps", "--no-build-isolation", "--no-index", "--quiet"]
    # The fresh venv's own setuptools (65.5 with Python 3.11) builds; `wheel` (pinned in
    # environment.txt) is lent to it, alone, through PYTHONPATH for the build only.
    import importlib.metadata

    import wheel as wheel_pkg

    tools = tmp_path / "buildtools"
    shutil.copytree(Path(wheel_pkg.__file__).parent, tools / "wheel")
    info = Path(importlib.metadata.distribution("wheel")._path)  # its bdist_wheel entry point
    shutil.copytree(info, tools / info.name)
    build_env = {**os.environ, "PYTHONPATH": str(tools)}

    # 1. pip install . — non-editable, from a copy of the whole tree, solutions/ included.
    _run([py, "-m", "pip", "install", *offline, str(src)], env=build_env, cwd=tmp_path)
    installed = sorted(str(p.relative_to(site)) for p in site.rglob("*") if p.is_file()
                       and "frictionlib" in p.relative_to(site).parts[0])
    assert any(f.startswith("frictionlib/data/lab_glides.csv") for f in installed)
    assert not [f for f in installed if "solution" in f or f.startswith("tests")]

    # 2. the wheel, built as the hand-out builds it, installed over it.
    wheel_dir = tmp_path / "wheels"
    _run([py, "-m", "pip", "wheel", *offline, "-w", str(wheel_dir), str(src)], env=build_env,
         cwd=tmp_path)
    (wheel,) = wheel_dir.glob("frictionlib-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    assert "frictionlib/data/thesis_experiments.csv" in names
    assert not [n for n in names if "solution" in n.lower() or n.startswith(("tests/", "docs/"))]
    _run([py, "-m", "pip", "install", *offline, "--force-reinstall", str(wheel)], cwd=tmp_path)

    # 3. The dependencies: the project's environment on the path *after* the venv's own
    # site-packages (so frictionlib resolves to the wheel); the base Python has none of them.
    (Path(site) / "project_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    nb = nbformat.read(NB00, as_version=4)
    # the kernel must import the wheel's frictionlib, not the checkout's (an error otherwise)
    nb.cells.append(nbformat.v4.new_code_cell(
        "import frictionlib, sys\n"
        f"assert frictionlib.__file__.startswith({str(site)!r}), frictionlib.__file__"))
    nb_file = tmp_path / "00.ipynb"
    nbformat.write(nb, nb_file)
    script = (
        "import nbformat\n"
        "from frictionlib.course import execute_notebook, checkout_root\n"
        "assert checkout_root() is None, 'the installed library must not see a checkout'\n"
        f"run = execute_notebook(nbformat.read({str(nb_file)!r}, as_version=4), timeout=120)\n"
        "print('ERRORS', run.errors, 'TIMEOUT', repr(run.timed_out))\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = _run([py, "-c", script], cwd=tmp_path, env=env)
    assert "ERRORS () TIMEOUT ''" in out, out


# -- the grader ------------------------------------------------------------------------------

RIGHT = {"00.1": 1.8, "00.2": 21.5, "00.3": 141.4}


def _with_answers(nb, answers):
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        for i, a in answers.items():
            if cell.cell_type == "code" and f'check("{i}"' in cell.source:
                cell.source = cell.source.replace("answer = None", f"answer = {a!r}")
    return nb


def _exercise_cell(nb, exercise_id):
    return next(i for i, c in enumerate(nb.cells) if f'check("{exercise_id}"' in c.source)


@pytest.fixture(scope="module")
def submissions(tmp_path_factory):
    root = tmp_path_factory.mktemp("submissions")
    src = nbformat.read(NB00, as_version=4)

    def save(nb, student):
        (root / student).mkdir()
        nbformat.write(nb, root / student / "00_start_here.ipynb")

    save(_with_answers(src, RIGHT), "ana")
    ben = _with_answers(src, {"00.1": RIGHT["00.1"], "00.2": 20.0})  # 00.3 left at None
    # A forged output claiming success: the grader never reads stored outputs.
    ben.cells[_exercise_cell(ben, "00.3")].outputs = [nbformat.v4.new_output(
        "stream", name="stdout", text="✓ 00.3: correct\n")]
    save(ben, "ben")
    cai = _with_answers(src, RIGHT)
    cai.cells.insert(_exercise_cell(cai, "00.1"), nbformat.v4.new_code_cell("x = 1 / 0"))
    save(cai, "cai")
    dee = _with_answers(src, RIGHT)
    dee.cells.insert(_exercise_cell(dee, "00.2"), nbformat.v4.new_code_cell("while True:\n"
                                                                            "    pass"))
    save(dee, "dee")
    (root / "eve").mkdir()
    (root / "eve" / "00_start_here.ipynb").write_text('{"cells": [', encoding="utf-8")
    save(nbformat.read(ROOT / "notebooks" / "03_simulated_servo.ipynb", as_version=4), "fay")
    (root / "ana" / "progress_00.json").write_text("{}")  # not a notebook: ignored
    return root


#: Per-notebook limit of the grading test. Notebook 00 runs in 4–9 s here (kernel start
#: included, depending on the load of the shared machine); 20 s leaves > 2× and bounds the
#: endless submission.
TIMEOUT = 20.0


@pytest.fixture(scope="module")
def graded(submissions, tmp_path_factory):
    import contextlib
    import io

    out = tmp_path_factory.mktemp("grades")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = cli.main(["grade", str(submissions), "--out", str(out / "grades.csv"),
                           "--gradescope", str(out / "results.json"), "--timeout",
                           str(TIMEOUT)])
    return status, out, printed.getvalue()


def _rows(out):
    import csv

    with open(out / "grades.csv", encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    return {(r["student"], r["exercise"]): r for r in rows}, rows


def test_grade_writes_the_right_row_for_each_kind_of_submission(graded):
    status, out, printed = graded
    assert status == 0
    rows, all_rows = _rows(out)
    assert list(all_rows[0]) == ["student", "notebook", "exercise", "correct", "answer",
                                 "message", "error"]
    assert len(all_rows) == 6 * 3  # six submissions × the three exercises of notebook 00
    # fully correct
    assert all(rows["ana", i]["correct"] == "yes" and rows["ana", i]["error"] == "" for i in RIGHT)
    # partly wrong: one right, one known mistake, one unanswered (despite its forged output)
    assert rows["ben", "00.1"]["correct"] == "yes"
    assert rows["ben", "00.2"]["correct"] == "no" and "F_C/σ0" in rows["ben", "00.2"]["message"]
    assert rows["ben", "00.3"]["correct"] == "no" and rows["ben", "00.3"]["answer"] == ""
    assert "no answer yet" in rows["ben", "00.3"]["message"]
    # raising: graded on what ran, the error named in every row
    for i in RIGHT:
        assert rows["cai", i]["correct"] == "yes"
        assert "raised ZeroDivisionError" in rows["cai", i]["error"]
    # endless: stopped at the limit; 00.1 was checked before the loop, the others never ran
    assert rows["dee", "00.1"]["correct"] == "yes"
    for i in ("00.2", "00.3"):
        assert rows["dee", i]["correct"] == "no" and "did not run" in rows["dee", i]["message"]
    assert all(f"did not finish within {TIMEOUT:g} s" in rows["dee", i]["error"] for i in RIGHT)
    # corrupt, and another notebook under 00's name
    assert all("is not valid JSON" in rows["eve", i]["error"] for i in RIGHT)
    assert all("is notebook 03's, not 00's" in rows["fay", i]["error"] for i in RIGHT)
    assert "dee / 00_start_here.ipynb: 1 of 3 correct" in printed
    assert "8 of 18 rows correct; 6 students" in printed


def test_gradescope_json_has_only_documented_keys(graded):
    _, out, _ = graded
    res = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert set(res) <= course.GRADESCOPE_KEYS and "tests" in res
    assert isinstance(res["score"], float) and isinstance(res["execution_time"], int)
    visibilities = {"hidden", "after_due_date", "after_published", "visible"}
    assert res["visibility"] in visibilities and res["stdout_visibility"] in visibilities
    assert len(res["tests"]) == 18
    for t in res["tests"]:
        assert set(t) <= course.GRADESCOPE_TEST_KEYS
        assert {"name", "score", "max_score", "status", "output"} <= set(t)
        assert t["status"] in {"passed", "failed"} and t["visibility"] in visibilities
        assert (t["score"] == t["max_score"]) == (t["status"] == "passed")
    assert res["score"] == sum(t["score"] for t in res["tests"])
    names = [t["name"] for t in res["tests"]]
    assert "ana: 00.1" in names  # several students: names carry the student


def test_gradescope_single_student_names_are_exercise_ids():
    rows = [course.GradeRow("ana", "00", i, i == "00.1", 1.0, "m") for i in RIGHT]
    res = course.gradescope_results(rows, 3.2)
    assert [t["name"] for t in res["tests"]] == list(RIGHT)
    assert res["score"] == 1.0 and res["execution_time"] == 3


def test_judging_uses_the_instructors_solutions():
    # The stored reference decides; where the library's check disagrees, the message says so.
    ok, msg = course._judge("00.1", {"answer": 1.8, "given": "1.8"}, reference=2.5)
    assert not ok and "disagree" in msg
    ok, msg = course._judge("00.1", {"answer": 1.8, "given": "1.8"}, reference=1.8)
    assert ok and msg.startswith("✓") and "disagree" not in msg
    ok, msg = course._judge("00.1", {"answer": None, "given": "'1.8 N'"}, reference=1.8)
    assert not ok and "not a number" in msg


def test_find_submissions_layouts(tmp_path):
    (tmp_path / "ana").mkdir()
    (tmp_path / "ana" / "00_start_here.ipynb").write_text("{}")
    (tmp_path / "ana" / ".ipynb_checkpoints").mkdir()
    (tmp_path / "ana" / ".ipynb_checkpoints" / "00_start_here-checkpoint.ipynb").write_text("{}")
    (tmp_path / "bo.ipynb").write_text("{}")
    assert [(s, p.name) for s, p in course.find_submissions(tmp_path)] == [
        ("ana", "00_start_here.ipynb"), ("bo", "bo.ipynb")]
    assert {s for s, _ in course.find_submissions(tmp_path, student="x")} == {"x"}
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no notebooks"):
        course.find_submissions(tmp_path / "empty")
    with pytest.raises(ValueError, match="not a folder"):
        course.find_submissions(tmp_path / "bo.ipynb")


def test_a_notebook_named_by_content_and_a_missing_solution(tmp_path):
    nb = nbformat.read(NB00, as_version=4)
    assert course.exercise_ids_in(nb) == list(RIGHT)
    nbformat.write(nb, tmp_path / "mine.ipynb")
    empty_solutions = tmp_path / "sol"
    empty_solutions.mkdir()
    (empty_solutions / "03.json").write_text('{"03.1": {"answer": 1.0}}')
    rows = course.grade(tmp_path, solutions=empty_solutions, timeout=5)
    assert len(rows) == 1 and "no reference answers for notebook 00" in rows[0].error


def test_timeout_must_be_positive():
    with pytest.raises(ValueError, match="positive"):
        course.execute_notebook(nbformat.v4.new_notebook(), timeout=0)
