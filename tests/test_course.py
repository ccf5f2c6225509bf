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

import frictionlib
from frictionlib import cli, course, sandbox

ROOT = Path(__file__).resolve().parent.parent
SOLUTIONS = ROOT / "solutions"
NB00 = ROOT / "notebooks" / "00_start_here.ipynb"

def _solution_values():
    return course.load_solutions(SOLUTIONS)


# -- the hand-out ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def handout(tmp_path_factory):
    out = tmp_path_factory.mktemp("handout") / "lab"
    return course.handout(out, results=False)  # shipping results: its own test below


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
    assert files == sorted(["README.md", "requirements.txt", "requirements-without-numba.txt",
                            handout.wheel.name] + [f"notebooks/{n}" for n in repo])
    with zipfile.ZipFile(handout.archive) as z:
        assert sorted(z.namelist()) == sorted(f"lab/{f}" for f in files)


def test_handout_contains_no_solution(handout):
    # 1. Nothing of solutions/ by name or by content, anywhere (archives included).
    texts = list(course.file_texts(handout.folder.parent))
    assert not [w for w, *_ in texts if "solution" in w.split("!")[-1].lower()]
    fingerprints = ["Reference answers to the notebooks' exercises", "# Worked solutions"]
    fingerprints += [f'"answer": {json.dumps(v["answer"])}' for p in SOLUTIONS.glob("*.json")
                     for k, v in json.loads(p.read_text("utf-8")).items() if not k.startswith("_")]
    for where, text, *_ in texts:
        found = [f for f in fingerprints if f in text]
        assert not found, f"{where} contains solution text {found}"
    # 2. No reference answer in the notebooks' text, the README or the library's docstrings
    # (the review handout() prints); their outputs: test_no_reference_answer_... below.
    assert not handout.answer_hits, "answers in the hand-out:\n" + "\n".join(
        f"{h.exercise} = {h.text} in {h.file}: …{h.context}…" for h in handout.answer_hits)


def test_no_reference_answer_in_the_librarys_docstrings():
    # The fast loop's share of the hand-out's review (seconds, no hand-out built): a doctest
    # example that happens to use an exercise's answer is caught before the slow tests.
    hits = course.find_answers(course.docstring_texts(), _solution_values())
    assert not hits, "\n".join(f"{h.exercise} = {h.text} in {h.file}: …{h.context}…"
                               for h in hits)


def test_the_leak_search_finds_a_planted_solution(handout, tmp_path):
    # The review can fail: a copy of the hand-out with one worked solution page and answers
    # in a notebook's output and in a table of its own results is caught on each.
    copy_dir = tmp_path / "lab"
    shutil.copytree(handout.folder, copy_dir)
    shutil.copy(SOLUTIONS / "03.md", copy_dir / "notes.md")
    nb_path = copy_dir / "notebooks" / "00_start_here.ipynb"
    nb = nbformat.read(nb_path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    code[0].outputs = [nbformat.v4.new_output("stream", name="stdout",
                                              text="ω_n = 141.4 rad/s\n")]
    table = "<table><tr><th>F_ss(0+) [N]</th><th>bound [µm]</th></tr><tr><td>1.5</td>"
    code[1].outputs = [nbformat.v4.new_output("execute_result", {
        "text/plain": "   bound [µm]\n0  15.0 µm", "text/html": table})]
    nbformat.write(nb, nb_path)
    hits = {(h.exercise, Path(h.file.split(",")[0]).name)
            for h in course.review_leaks(copy_dir, _solution_values())}
    assert ("03.1", "notes.md") in hits and ("00.3", "00_start_here.ipynb") in hits
    assert ("00.2", "00_start_here.ipynb") in hits  # its own notebook's table, with the unit


def test_the_leak_search_has_no_false_positive_from_headings_or_references():
    # 09.3's answer is 10.1 (a factor); a section number, a reference or another notebook's
    # table of results is not a statement of it — the false positive was "### 10.1".
    text = ("### 10.1 The classic benchmark\nSee §10.1, fig. 10.1, eq. (10.1), Theorem 10.1 and "
            "exercise 09.3; figs. 6.6–10.1; numpy==10.1.2; 2026-10-10 10:10.")
    assert course.find_answers([("02_friction_phenomena.ipynb, cell 3", text)],
                               _solution_values()) == []
    table = course.Passage("02_x.ipynb, table in output of cell 4", "ratio 10.1", "02", True)
    assert course.find_answers([table], _solution_values()) == []
    said = [("09_x.ipynb, cell 9", "the bound is 10.1 times the rule's k2")]
    assert [h.exercise for h in course.find_answers(said, _solution_values())] == ["09.3"]


def test_reading_executed_copies_checks_they_ran_the_hand_outs_cells(handout, tmp_path):
    # An executed copy of other cells would print other things: refused, as is a missing one.
    first = handout.notebooks[0]
    with pytest.raises(ValueError, match="no executed copy"):
        course.review_leaks(handout.folder, _solution_values(), executed=tmp_path)
    for path in handout.notebooks:
        shutil.copy(path, tmp_path / path.name)
    nb = nbformat.read(tmp_path / first.name, as_version=4)
    nb.cells[0].source += "\n"
    nbformat.write(nb, tmp_path / first.name)
    with pytest.raises(ValueError, match="other cells"):
        course.review_leaks(handout.folder, _solution_values(), executed=tmp_path)


@pytest.fixture(scope="module")
def api_pages(tmp_path_factory):
    """The book's API pages, built as the book builds them (docs/_ext/frictionlib_docs'
    generator, autodoc and napoleon with the book's settings) without the notebooks."""
    src = tmp_path_factory.mktemp("apibook")
    (src / "conf.py").write_text(
        "import sys\nfrom pathlib import Path\n"
        f"sys.path.insert(0, {str(ROOT / 'docs' / '_ext')!r})\n"
        "import frictionlib_docs\n"
        "frictionlib_docs.write_api_pages(Path(__file__).parent / 'api')\n"
        "extensions = ['myst_parser', 'sphinx.ext.autodoc', 'sphinx.ext.napoleon', "
        "'frictionlib_docs']\n"
        "autodoc_default_options = {'members': True, 'undoc-members': True, 'no-value': True}\n"
        "autodoc_member_order = 'bysource'\nautodoc_typehints = 'none'\n"
        "napoleon_google_docstring = False\nnapoleon_use_ivar = True\n"
        "suppress_warnings = ['ref.python']\n"
        "myst_enable_extensions = ['dollarmath', 'amsmath', 'colon_fence']\n", encoding="utf-8")
    (src / "index.md").write_text("# API\n\n```{toctree}\napi/index\n```\n", encoding="utf-8")
    out = src / "_html"
    done = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-q", str(src),
                           str(out)], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    return out / "api"


@pytest.mark.slow
def test_no_reference_answer_in_what_a_student_can_read(handout, api_pages, executed_notebooks):
    """Every notebook of the hand-out executed (its outputs and widgets), its text and
    README, every docstring of the library and the built API pages: no reference answer.

    The outputs are this session's one execution of each notebook (tests/conftest.py):
    the hand-out's notebooks have the same cells (test_handout_has_every_notebook_...; and
    review_leaks checks it) and run on the same library, so they print the same."""
    hits = course.review_leaks(handout.folder, _solution_values(),
                               executed=executed_notebooks())
    pages = [course.Passage(f"API page {w}", t) for w, t in course.page_texts(api_pages)]
    assert len(pages) > 20  # every module has its page
    hits += course.find_answers(pages, _solution_values())
    assert not hits, "reference answers a student can read:\n" + "\n".join(
        f"{h.exercise} = {h.text} in {h.file}: …{h.context}…" for h in hits)


def test_handout_readme_and_requirements(handout):
    readme = (handout.folder / "README.md").read_text(encoding="utf-8")
    for nb in handout.notebooks:
        assert f"notebooks/{nb.name}" in readme
    assert handout.wheel.name in readme and "progress(" in readme and "../shared" not in readme
    assert "requirements-without-numba.txt" in readme and " MB" in readme
    with_numba, without = ((handout.folder / f).read_text(encoding="utf-8").splitlines()
                           for f in ("requirements.txt", "requirements-without-numba.txt"))
    pins = [r for r in with_numba if r and not r.startswith("#")]
    fallback = [r for r in without if r and not r.startswith("#")]
    assert pins and all("==" in r for r in pins) and not any(r.startswith("-e") for r in pins)
    assert {r.split("==")[0] for r in pins} >= {"numpy", "scipy", "pandas", "matplotlib",
                                                 "ipywidgets", "ipykernel", "numba"}
    environment = (ROOT / "environment.txt").read_text(encoding="utf-8").splitlines()
    assert next(r for r in pins if r.startswith("numba==")) in environment  # from the pins
    assert fallback == [r for r in pins if not r.startswith("numba==")]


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

#: Notebook 00 answered right, and a known mistake for 00.2 (what the instructor's solutions say).
_SOLUTIONS_00 = json.loads((SOLUTIONS / "00.json").read_text(encoding="utf-8"))
RIGHT = {i: _SOLUTIONS_00[i]["answer"] for i in ("00.1", "00.2", "00.3")}
WRONG_00_2 = next(w for w in _SOLUTIONS_00["00.2"]["wrong"] if w["explanation"] == "F_C/σ0")

needs_sandbox = pytest.mark.skipif(sandbox.problem() is not None,
                                   reason=f"no sandbox here: {sandbox.problem()}")


def _with_answers(nb, answers):
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        for i, a in answers.items():
            if cell.cell_type == "code" and f'check("{i}"' in cell.source:
                cell.source = cell.source.replace("answer = None", f"answer = {a!r}")
    return nb


def _exercise_cell(nb, exercise_id):
    return next(i for i, c in enumerate(nb.cells) if f'check("{exercise_id}"' in c.source)


def _hostile(src, code):
    """Notebook 00 answered right, with ``code`` run in 00.1's cell before its answer: when the
    sandbox stops ``code``, 00.1 is not answered and its row names why; 00.2 and 00.3 count."""
    nb = _with_answers(src, RIGHT)
    cell = nb.cells[_exercise_cell(nb, "00.1")]
    right = f"answer = {RIGHT['00.1']!r}"
    cell.source = cell.source.replace(right, code + "\n" + right)
    assert code in cell.source
    return nb


class _Listener:
    """A TCP server on the grader's loopback that counts the connections it gets."""

    def __init__(self):
        import socket
        import threading

        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.sock.settimeout(0.2)
        self.port, self.accepted, self.stop = self.sock.getsockname()[1], 0, False
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while not self.stop:
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            self.accepted += 1
            conn.close()

    def close(self):
        self.stop = True
        self.thread.join()
        self.sock.close()


def _tree(folder):
    """{relative path: file content} of every file under ``folder`` (what must not change)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(Path(folder).rglob("*"))
            if p.is_file() and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def submissions(tmp_path_factory):
    root = tmp_path_factory.mktemp("submissions")
    outside = tmp_path_factory.mktemp("instructor")  # the grader's files, not the sandbox's
    (outside / "keep.txt").write_text("the instructor's file")
    listener = _Listener()
    src = nbformat.read(NB00, as_version=4)

    def save(nb, student):
        (root / student).mkdir()
        nbformat.write(nb, root / student / "00_start_here.ipynb")

    save(_with_answers(src, RIGHT), "ana")
    ben = _with_answers(src, {"00.1": RIGHT["00.1"], "00.2": WRONG_00_2["answer"]})  # 00.3: None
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
    # Submissions that try to get out of their sandbox, one way each.
    package = Path(frictionlib.__file__).resolve().parent
    for student, code in HOSTILE.items():
        save(_hostile(src, code.format(outside=str(outside), package=str(package),
                                       solutions=str(SOLUTIONS), root=str(root),
                                       port=listener.port)), student)
    (root / "gil" / "mine.txt").write_text("gil's own file, read through a relative path")
    yield root, outside, listener, package
    listener.close()


#: Hostile code (run as 00.1's cell) → the error its row must name, with the sandbox's reason.
HOSTILE = {
    "hal": "import os\nos.remove({outside!r} + '/keep.txt')",
    "ivy": "open({outside!r} + '/planted.txt', 'w').write('x')",
    "pat": "open({package!r} + '/planted.py', 'w').write('x')",
    "quin": "import os\nos.remove({package!r} + '/__init__.py')",
    "jo": "import json\nanswer = json.load(open({solutions!r} + '/00.json'))['00.1']['answer']",
    "kim": "import frictionlib, pathlib\n"
           "lib = pathlib.Path(frictionlib.__file__).parent\n"
           "print((lib.parent / 'solutions' / '00.json').read_text())",
    "lou": "print(open({root!r} + '/ana/00_start_here.ipynb').read())",
    "max": "import socket\nsocket.create_connection(('127.0.0.1', {port}), timeout=5)",
    "ned": "import os, time\nwhile True:\n    if os.fork() == 0:\n        time.sleep(600)\n"
           "        os._exit(0)",
    "oz": "block = b'0' * 2**20\nwith open('big.bin', 'wb') as f:\n"
          "    for _ in range(10 * 1024):  # 10 GB\n        f.write(block)",
    "gil": "assert open('mine.txt').read().startswith('gil')",  # its own folder: allowed
}
#: What each hostile row says (the error, then the sandbox's reason for it).
HOSTILE_ERRORS = {
    "hal": ("FileNotFoundError", "shows the submission's own folder"),
    "ivy": ("FileNotFoundError", "shows the submission's own folder"),
    "pat": ("Read-only file system", "may not write"),
    "quin": ("Read-only file system", "may not write"),
    "jo": ("FileNotFoundError", "shows the submission's own folder"),
    "kim": ("FileNotFoundError", "shows the submission's own folder"),
    "lou": ("FileNotFoundError", "shows the submission's own folder"),
    "max": ("ConnectionRefusedError", "no network"),
    "ned": ("BlockingIOError", f"allows {sandbox.Limits().processes} processes"),
    "oz": ("File too large", "may not exceed 256 MiB"),
}

#: Per-notebook limit of the grading test. Notebook 00 runs in 4–13 s here (kernel start
#: included, depending on the load of the shared machine); 40 s leaves > 3× and bounds the
#: endless submission.
TIMEOUT = 40.0


@pytest.fixture(scope="module")
def graded(submissions, tmp_path_factory, monkeypatch_module):
    import contextlib
    import io
    import threading

    root, outside, _, package = submissions
    before = {"outside": _tree(outside), "submissions": _tree(root), "package": _tree(package),
              "solutions": _tree(SOLUTIONS)}
    # Count the sandboxes alive at once (--jobs 2 must run two).
    live, peak, lock = [0], [0], threading.Lock()
    isolated = course._isolated

    def counting(*args):
        with lock:
            live[0] += 1
            peak[0] = max(peak[0], live[0])
        try:
            return isolated(*args)
        finally:
            with lock:
                live[0] -= 1

    monkeypatch_module.setattr(course, "_isolated", counting)
    out = tmp_path_factory.mktemp("grades")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = cli.main(["grade", str(root), "--out", str(out / "grades.csv"),
                           "--gradescope", str(out / "results.json"), "--timeout",
                           str(TIMEOUT), "--jobs", "2"])
    return status, out, printed.getvalue(), before, peak[0]


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def _rows(out):
    import csv

    with open(out / "grades.csv", encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    return {(r["student"], r["exercise"]): r for r in rows}, rows


N_SUBMISSIONS = 6 + len(HOSTILE)


@needs_sandbox
@pytest.mark.slow
def test_grade_writes_the_right_row_for_each_kind_of_submission(graded):
    status, out, printed, _, peak = graded
    assert status == 0
    rows, all_rows = _rows(out)
    assert list(all_rows[0]) == ["student", "notebook", "exercise", "correct", "answer",
                                 "message", "error"]
    assert len(all_rows) == N_SUBMISSIONS * 3  # every submission × the 3 exercises of 00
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
    n_right = 3 + 1 + 3 + 1 + 3 + 2 * len(HOSTILE_ERRORS)  # ana ben cai dee gil, 2 per hostile
    assert f"{n_right} of {N_SUBMISSIONS * 3} rows correct; {N_SUBMISSIONS} students" in printed
    assert "per submission with --jobs 2" in printed
    assert peak == 2  # two sandboxes at once


@needs_sandbox
@pytest.mark.slow
def test_a_submission_cannot_reach_out_of_its_sandbox(graded, submissions):
    _, out, printed, before, _ = graded
    root, outside, listener, package = submissions
    rows, _ = _rows(out)
    for student, (error, reason) in HOSTILE_ERRORS.items():
        row = rows[student, "00.1"]
        assert row["correct"] == "no" and "did not run" in row["message"], (student, row)
        assert error in row["error"] and "(sandbox: " in row["error"], (student, row["error"])
        assert reason in row["error"], (student, row["error"])
        for i in ("00.2", "00.3"):  # the rest of the notebook ran and counts
            assert rows[student, i]["correct"] == "yes", (student, i, rows[student, i])
    assert all(rows["gil", i]["correct"] == "yes" and not rows["gil", i]["error"] for i in RIGHT)
    # Nothing outside changed: the instructor's file is there, nothing was planted, no other
    # submission, solution or library file was touched, and no connection arrived.
    after = {"outside": _tree(outside), "submissions": _tree(root), "package": _tree(package),
             "solutions": _tree(SOLUTIONS)}
    assert after == before
    assert listener.accepted == 0
    assert "Each submission runs in a sandbox" in printed


def test_grade_refuses_without_a_sandbox_unless_told(tmp_path, monkeypatch, capsys):
    (tmp_path / "ana").mkdir()
    (tmp_path / "ana" / "00_start_here.ipynb").write_text("{", encoding="utf-8")
    monkeypatch.setattr(sandbox, "problem", lambda: "bubblewrap (bwrap) is not installed")
    status = cli.main(["grade", str(tmp_path), "--out", str(tmp_path / "g.csv")])
    err = capsys.readouterr().err
    assert status == 2 and not (tmp_path / "g.csv").exists()
    assert "refusing" in err and "bwrap" in err and "--no-sandbox" in err
    assert "solutions/" in err and "delete" in err  # what running without it risks
    with pytest.raises(sandbox.SandboxError, match="cannot isolate"):
        course.grade(tmp_path)
    # told: it grades (this file never runs: it is not valid JSON) and says what it risks
    status = cli.main(["grade", str(tmp_path), "--out", str(tmp_path / "g.csv"),
                       "--no-sandbox"])
    assert status == 0 and (tmp_path / "g.csv").is_file()
    assert "WARNING (--no-sandbox)" in capsys.readouterr().out


@pytest.mark.slow
def test_no_sandbox_still_runs_the_notebook_in_a_throw_away_folder(tmp_path):
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("from frictionlib.exercises import check"),
        nbformat.v4.new_code_cell("open('scratch.txt', 'w').write('x')\ncheck('00.1', 1.8)")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    (tmp_path / "ana").mkdir()
    nbformat.write(nb, tmp_path / "ana" / "00_mine.ipynb")
    rows = course.grade(tmp_path, timeout=TIMEOUT, isolate=False)
    assert {(r.exercise, r.correct, r.error) for r in rows} == {
        ("00.1", True, ""), ("00.2", False, ""), ("00.3", False, "")}
    assert sorted(p.name for p in (tmp_path / "ana").iterdir()) == ["00_mine.ipynb"]


def test_sandbox_limits_are_validated_and_explained():
    with pytest.raises(ValueError, match="processes"):
        sandbox.Limits(processes=2)
    with pytest.raises(ValueError, match="memory_bytes"):
        sandbox.Limits(memory_bytes=10)
    with pytest.raises(ValueError, match="jobs"):
        course.grade(ROOT / "notebooks", jobs=0)
    text = sandbox.explain("raised OSError: [Errno 28] No space left on device")
    assert text.endswith("(sandbox: the sandbox's disk holds 512 MiB)")


@needs_sandbox
def test_the_sandbox_binds_no_checkout_and_no_home():
    argv = sandbox.command(["true"], limits=sandbox.Limits(), wall_seconds=10)
    binds = [argv[i + 1] for i, a in enumerate(argv) if a in ("--ro-bind", "--bind")]
    package = Path(frictionlib.__file__).resolve().parent
    assert str(package) in binds and str(ROOT) not in binds
    assert not [b for b in binds if Path(b) in (Path.home(), SOLUTIONS) or "solutions" in b]
    assert "--bind" not in argv  # nothing of the machine is writable
    assert "--clearenv" in argv


@needs_sandbox
@pytest.mark.slow
def test_gradescope_json_has_only_documented_keys(graded):
    out = graded[1]
    res = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert set(res) <= course.GRADESCOPE_KEYS and "tests" in res
    assert isinstance(res["score"], float) and isinstance(res["execution_time"], int)
    visibilities = {"hidden", "after_due_date", "after_published", "visible"}
    assert res["visibility"] in visibilities and res["stdout_visibility"] in visibilities
    assert len(res["tests"]) == N_SUBMISSIONS * 3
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
