"""Course delivery: a student hand-out without solutions, and a grader for the instructor.

Two commands of ``python -m frictionlib`` (:mod:`frictionlib.cli`) live here:

``handout OUT``
    writes the folder ``OUT`` and ``OUT.zip``: the notebooks with their outputs
    stripped, a wheel of the library (which carries the lab data of
    ``frictionlib/data/``), ``requirements.txt`` and a short README for students.
    Nothing of ``solutions/`` enters it. The notebooks and the library's source
    come from a checkout of the project (``--notebooks DIR`` picks another notebook
    folder): the hand-out is an instructor's tool, and the instructor works from the
    repository, which also holds the solutions the grader needs.
``grade SUBMISSIONS``
    executes every submitted notebook in a fresh kernel (nbclient) with a time limit
    per notebook, reads the answers the notebook's ``check`` cells received
    (:func:`frictionlib.exercises.answers`) and judges them here, on the instructor's
    side, against ``solutions/NN.json``. The outputs stored in a submission are never
    read. One row per submission and exercise goes to a CSV file, and optionally to a
    Gradescope ``results.json``.

What the grader cannot protect against is said in ``docs/labs.md`` ("Handing out
and marking"): the student's notebook runs the student's code, so a student can
redefine ``check`` or write the answer record by hand; and the installed library
computes every reference value, so it can be read from it.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "checkout_root", "strip_notebook", "notebook_title", "handout", "HandoutResult",
    "load_solutions", "answer_forms", "AnswerHit", "scan_for_answers",
    "exercise_ids_in", "find_submissions", "Execution", "execute_notebook", "GradeRow",
    "grade", "write_csv", "gradescope_results", "GRADESCOPE_KEYS", "GRADESCOPE_TEST_KEYS",
    "configure_handout", "run_handout", "configure_grade", "run_grade",
]

#: Top-level keys of Gradescope's autograder ``results.json`` (their "Autograder
#: Specifications", output format).
GRADESCOPE_KEYS = frozenset({
    "score", "execution_time", "output", "output_format", "test_output_format",
    "test_name_format", "visibility", "stdout_visibility", "extra_data", "tests",
    "leaderboard"})
#: Keys of one entry of ``tests`` in Gradescope's ``results.json``.
GRADESCOPE_TEST_KEYS = frozenset({
    "score", "max_score", "status", "name", "name_format", "number", "output",
    "output_format", "tags", "visibility", "extra_data"})

# What the grader appends to a submission: print the answers with a marker around them.
_MARK = "<<frictionlib-answers>>"
_RECORD_CELL = ("import json as _fl_json\n"
                "from frictionlib.exercises import answers as _fl_answers\n"
                f"print({_MARK!r} + _fl_json.dumps(_fl_answers()) + {_MARK!r})")
_NOTEBOOK_FILE = re.compile(r"(\d\d[a-z]?)_")
_EXERCISE_CALL = re.compile(r"""\b(?:check|question)\(\s*["'](\d\d[a-z]?)\.(\d+)["']""")


# --------------------------------------------------------------------------------------
# Where things are
# --------------------------------------------------------------------------------------

def checkout_root():
    """The project checkout the imported library comes from, or None when installed.

    A checkout is the folder above the ``frictionlib`` package when it holds
    ``pyproject.toml`` and ``notebooks/`` (an editable install, or running from the
    repository); a library installed from a wheel has neither beside it.

    Returns
    -------
    pathlib.Path or None

    Examples
    --------
    >>> root = checkout_root()
    >>> root is None or (root / "pyproject.toml").is_file()
    True
    """
    root = Path(__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file() and (root / "notebooks").is_dir():
        return root
    return None


def _require_checkout(what):
    root = checkout_root()
    if root is None:
        raise ValueError(f"{what} needs a checkout of the project (this frictionlib is installed "
                         "without one); run it from the repository or pass the folder "
                         "explicitly (see --help)")
    return root


# --------------------------------------------------------------------------------------
# Notebooks
# --------------------------------------------------------------------------------------

def strip_notebook(nb):
    """A copy of a notebook without outputs, execution counts and run-time metadata.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        A version-4 notebook.

    Returns
    -------
    nbformat.NotebookNode
        Code cells have ``outputs == []`` and ``execution_count is None``; cell metadata
        keeps only ``tags``; notebook metadata keeps only ``kernelspec`` and
        ``language_info`` (widget state and the like are dropped).

    Examples
    --------
    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")])
    >>> nb.cells[0].outputs = [nbformat.v4.new_output("execute_result", {"text/plain": "2"})]
    >>> strip_notebook(nb).cells[0].outputs
    []
    """
    import copy

    out = copy.deepcopy(nb)
    out.metadata = {k: v for k, v in out.metadata.items()
                    if k in ("kernelspec", "language_info")}
    for cell in out.cells:
        cell.metadata = {k: v for k, v in cell.metadata.items() if k == "tags"}
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
    return out


def notebook_title(nb):
    """The first Markdown heading of a notebook (without ``#``), or ``""``.

    Examples
    --------
    >>> import nbformat
    >>> notebook_title(nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# 00 — Hi")]))
    '00 — Hi'
    """
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return ""


def exercise_ids_in(nb):
    """Exercise ids that a notebook's code cells ``check`` or ask (``question``), in order.

    Examples
    --------
    >>> import nbformat
    >>> cell = nbformat.v4.new_code_cell('question("00.1")\\nanswer = 2\\ncheck("00.1", answer)')
    >>> exercise_ids_in(nbformat.v4.new_notebook(cells=[cell]))
    ['00.1']
    """
    found = []
    for cell in nb.cells:
        if cell.cell_type == "code":
            for m in _EXERCISE_CALL.finditer(cell.source):
                i = f"{m.group(1)}.{m.group(2)}"
                if i not in found:
                    found.append(i)
    return found


# --------------------------------------------------------------------------------------
# Solutions and the search for them
# --------------------------------------------------------------------------------------

def load_solutions(folder=None):
    """The reference answers of ``solutions/NN.json``: ``{notebook: {exercise: answer}}``.

    Parameters
    ----------
    folder : path, optional
        Default: ``solutions/`` of the checkout.

    Examples
    --------
    >>> sol = load_solutions()  # doctest: +SKIP
    >>> sorted(sol["00"])  # doctest: +SKIP
    ['00.1', '00.2', '00.3']
    """
    folder = Path(folder) if folder is not None else _require_checkout("reading the solutions") \
        / "solutions"
    if not folder.is_dir():
        raise ValueError(f"no solutions folder at {folder}: pass --solutions DIR, the folder with "
                         "the NN.json files")
    found = {}
    for path in sorted(folder.glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        found[path.stem] = {k: float(v["answer"]) for k, v in data.items()
                            if not k.startswith("_")}
    if not found:
        raise ValueError(f"{folder} holds no NN.json solution files")
    return found


def answer_forms(value, digits=3):
    """The ways a reference answer would be written in a text, for a leak search.

    Only values with at least ``digits`` significant digits are searched: a round number
    such as 500 or 50 (one or two significant digits) is also a setting all over the
    course ("500 Hz"), and finding it says nothing.

    Parameters
    ----------
    value : float
    digits : int
        The fewest significant digits of a searched value.

    Returns
    -------
    set of str
        Empty for a round value; else its shortest repr and ``%.4g`` (how the solution files
        and a printed table would write it).

    Examples
    --------
    >>> sorted(answer_forms(123.4567))
    ['123.4567', '123.5']
    >>> answer_forms(500.0)
    set()
    """
    mantissa = f"{abs(value):.6g}".replace(".", "").lstrip("0").split("e")[0].rstrip("0")
    if len(mantissa) < digits:
        return set()
    forms = {repr(float(value)), f"{value:.4g}"}
    return {f[:-2] if f.endswith(".0") else f for f in forms if "e" not in f}


@dataclass(frozen=True)
class AnswerHit:
    """A reference answer found in a file: where, which exercise, and the words around it."""

    file: str
    exercise: str
    text: str
    context: str


def _texts(path, root, archives=True):
    """(name, text) of every text file under ``path`` (and inside .zip and .whl archives)."""
    suffixes = {".md", ".txt", ".py", ".json", ".ipynb", ".cfg", ".toml", ".rst", ".html"}
    for f in sorted(p for p in Path(path).rglob("*") if p.is_file()):
        name = str(f.relative_to(root))
        if f.suffix in (".zip", ".whl") and archives:
            with zipfile.ZipFile(f) as z:
                for member in z.namelist():
                    if Path(member).suffix in suffixes or member.endswith("METADATA"):
                        yield f"{name}!{member}", z.read(member).decode("utf-8", "replace")
        elif f.suffix in suffixes:
            yield name, f.read_text(encoding="utf-8", errors="replace")


def scan_for_answers(path, solutions=None, digits=3, archives=True):
    """Find reference answers in the text files under ``path`` (archives included).

    Every answer of :func:`load_solutions` with at least ``digits`` significant digits is
    searched in the forms of :func:`answer_forms`, as a whole number (``123.4`` does not
    match ``1123.4``, ``123.45`` or ``ab123.4``; ``2 500`` is one number). Data tables
    (``.csv``) are not searched: their columns are numbers of every kind.

    Parameters
    ----------
    path : path
        A folder (e.g. a hand-out).
    solutions : dict, optional
        ``{notebook: {exercise: answer}}``; default :func:`load_solutions`.
    digits : int
    archives : bool
        Also search inside ``.zip`` and ``.whl`` files.

    Returns
    -------
    list of AnswerHit

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.md").write_text("k = 123.4 N/m, id ab123.4, and 2 500 Hz")
    >>> [h.context for h in scan_for_answers(d, {"99": {"99.1": 123.4, "99.2": 500.0}})]
    ['k = 123.4 N/m, id ab123.4, and 2 500 Hz']
    """
    solutions = load_solutions() if solutions is None else solutions
    patterns = []
    for answers in solutions.values():
        for exercise, value in answers.items():
            for form in sorted(answer_forms(value, digits), key=len, reverse=True):
                pattern = re.compile(r"(?<![\w.])(?<!\d[ \u2009\u202f])" + re.escape(form)
                                     + r"(?!\.?\d)(?![ \u2009\u202f]\d{3})")
                patterns.append((exercise, form, pattern))
    root = Path(path)
    hits = []
    for name, text in _texts(root, root, archives):
        for exercise, form, pattern in patterns:
            for m in pattern.finditer(text):
                context = text[max(0, m.start() - 50):m.end() + 30].replace("\n", " ")
                hits.append(AnswerHit(name, exercise, form, context))
    return hits


# --------------------------------------------------------------------------------------
# The hand-out
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class HandoutResult:
    """What :func:`handout` wrote: the folder, the zip, the notebooks, the wheel (or None)."""

    folder: Path
    archive: Path
    notebooks: tuple
    wheel: Path | None
    answer_hits: tuple = field(default_factory=tuple)


def _runtime_requirements(root):
    """The runtime pins of ``environment.txt`` (its "# Runtime" section)."""
    lines, inside = [], False
    for line in (root / "environment.txt").read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            inside = line.strip().lower().startswith("# runtime")
            continue
        if inside and line.strip() and not line.startswith("-e"):
            lines.append(line.strip())
    return lines


def _build_wheel(root, out):
    """Build the library's wheel from a clean copy of its source; return its path."""
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "src"
        src.mkdir()
        for name in ("pyproject.toml", "README.md"):
            shutil.copy2(root / name, src / name)
        shutil.copytree(root / "frictionlib", src / "frictionlib",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        done = subprocess.run(
            [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
             "--quiet", "-w", str(out), str(src)], capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise RuntimeError(f"building the wheel failed:\n{done.stdout}\n{done.stderr}")
    wheels = sorted(Path(out).glob("frictionlib-*.whl"))
    if not wheels:
        raise RuntimeError("pip wheel reported success but wrote no frictionlib wheel")
    return wheels[-1]


_STUDENT_README = """\
# Friction Compensation Lab — student hand-out

Jupyter notebooks on friction and its compensation in a servo, after the thesis
*Nonlinear Model-Based Friction Compensation in Control Systems: Theory and Experiment*.
The notebooks run on the small Python library `frictionlib`.

## Set up (once)

Python 3.11 or newer. In this folder:

```bash
python -m venv .venv && . .venv/bin/activate      # Windows: .venv\\Scripts\\activate
python -m pip install -r requirements.txt {wheel_line}
jupyter lab notebooks/
```

{wheel_note}The lab data the notebooks load ship inside the library (`frictionlib/data/`),
so no other download is needed. One section of notebook 05 uses the external EMPS
benchmark data (`DATA_EMPS.mat`, `DATA_EMPS_PULSES.mat`); without those files it prints
how to get them and skips.

Do not set `MPLBACKEND` (the figures would not show). When something looks stale, use
*Kernel → Restart Kernel and Run All Cells*.

## The notebooks

{notebook_list}

## Exercises

Each notebook ends with exercises. Replace `None` by your number, in the unit the
question asks, and run the cell: `check` says ✓ or ✗ and why, and never shows the
solution. At any time

```python
from frictionlib.exercises import progress
progress("00")                                   # which exercises are done and correct
progress("00", save="progress_00.json")          # ... and save a record
```

## What to hand in

The notebook file itself (`.ipynb`, saved after your last change), and if your
instructor asks for it, the progress record. Your instructor re-runs your notebook
from the top in a fresh kernel: make sure *Restart Kernel and Run All Cells* works
and finishes, and do not leave a cell that waits or loops for ever.
"""


def handout(out, notebooks=None, repo=None, wheel=True, force=False):
    """Write the student hand-out: a folder ``out`` and ``out.zip``.

    Parameters
    ----------
    out : path
        The folder to write (must not exist, or be empty, unless ``force``).
    notebooks : path, optional
        Where the course notebooks are; default ``notebooks/`` of the checkout.
    repo : path, optional
        The project checkout (for the wheel and ``environment.txt``); default the one the
        imported library comes from (:func:`checkout_root`).
    wheel : bool
        Include a wheel of the library, built from ``repo`` (the students install it; it
        carries the lab data). Without it, the README asks for the instructor's install.
    force : bool
        Replace an existing ``out``.

    Returns
    -------
    HandoutResult
        Also lists, in ``answer_hits``, every reference answer of ``solutions/`` found in
        the notebooks and the README (:func:`scan_for_answers`), for the instructor to
        review: numbers that the course text states and an exercise asks for. (The
        library's own text is not searched: the library computes every reference value by
        design, see :mod:`frictionlib.exercises`.)

    Examples
    --------
    >>> result = handout(tempfile.mkdtemp() + "/lab", wheel=False)  # doctest: +SKIP
    >>> [p.name for p in result.notebooks][:1]  # doctest: +SKIP
    ['00_start_here.ipynb']
    """
    import nbformat

    repo = Path(repo) if repo is not None else _require_checkout("the hand-out")
    notebooks = Path(notebooks) if notebooks is not None else repo / "notebooks"
    sources = sorted(p for p in notebooks.glob("*.ipynb"))
    if not sources:
        raise ValueError(f"no notebooks (*.ipynb) in {notebooks}")
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not force:
            raise ValueError(f"{out} exists and is not empty; choose a new folder or use --force")
        shutil.rmtree(out)
    (out / "notebooks").mkdir(parents=True, exist_ok=True)

    written, listing = [], []
    for src in sources:
        nb = strip_notebook(nbformat.read(src, as_version=4))
        target = out / "notebooks" / src.name
        nbformat.write(nb, target)
        written.append(target)
        listing.append(f"- `notebooks/{src.name}` — {notebook_title(nb) or src.stem}")

    requirements = _runtime_requirements(repo)
    built = None
    if wheel:
        built = _build_wheel(repo, out)
        wheel_line, wheel_note = f"./{built.name}", (
            f"`{built.name}` is the library; `requirements.txt` pins what it needs.\n")
    else:
        wheel_line, wheel_note = "", (
            "Install the library `frictionlib` as your instructor tells you (it is not in "
            "this folder).\n")
    (out / "requirements.txt").write_text(
        "# What the notebooks need (install with: python -m pip install -r requirements.txt)\n"
        + "\n".join(requirements) + "\n", encoding="utf-8")
    (out / "README.md").write_text(_STUDENT_README.format(
        wheel_line=wheel_line, wheel_note=wheel_note, notebook_list="\n".join(listing)),
        encoding="utf-8")

    archive = out.parent / f"{out.name}.zip"
    if archive.exists():
        archive.unlink()
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(p for p in out.rglob("*") if p.is_file()):
            z.write(f, Path(out.name) / f.relative_to(out))
    hits = ()
    root = checkout_root()
    if root is not None and (root / "solutions").is_dir():
        hits = tuple(scan_for_answers(out, load_solutions(root / "solutions"), archives=False))
    return HandoutResult(out, archive, tuple(written), built, hits)


def configure_handout(parser):
    """Options of ``python -m frictionlib handout`` (see :mod:`frictionlib.cli`)."""
    parser.add_argument("out", metavar="OUT", help="folder to write (and OUT.zip beside it)")
    parser.add_argument("--notebooks", metavar="DIR",
                        help="the course notebooks (default: notebooks/ of this checkout)")
    parser.add_argument("--no-wheel", action="store_true",
                        help="leave the library's wheel out (students install it otherwise)")
    parser.add_argument("--force", action="store_true", help="replace an existing OUT")


def run_handout(args):
    """Run ``handout`` with the parsed ``args``; print what was written; return 0."""
    result = handout(args.out, notebooks=args.notebooks, wheel=not args.no_wheel,
                     force=args.force)
    print(f"Wrote {result.folder}/ and {result.archive}: {len(result.notebooks)} notebooks "
          f"(outputs stripped), README.md, requirements.txt"
          + (f", {result.wheel.name}" if result.wheel else " (no wheel)") + ".")
    if result.answer_hits:
        print(f"\nReview: {len(result.answer_hits)} places in the notebooks' text state a number "
              "that an exercise asks for (the course text itself; nothing of solutions/):")
        for hit in result.answer_hits:
            print(f"  {hit.exercise} = {hit.text} in {hit.file}: …{hit.context}…")
    return 0


# --------------------------------------------------------------------------------------
# The grader
# --------------------------------------------------------------------------------------

def find_submissions(folder, student=None):
    """``[(student, path)]`` of every notebook in a submissions folder.

    Layout: ``folder/STUDENT/*.ipynb`` (one folder per student, as learning systems
    download them) or ``folder/STUDENT.ipynb``; with ``student`` given, every notebook
    under ``folder`` is that student's (e.g. Gradescope's ``/autograder/submission``).
    Checkpoint folders are skipped.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> (d / "ana").mkdir(); _ = (d / "ana" / "00_start_here.ipynb").write_text("{}")
    >>> [(s, p.name) for s, p in find_submissions(d)]
    [('ana', '00_start_here.ipynb')]
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{folder} is not a folder of submissions")
    found = []
    for path in sorted(folder.rglob("*.ipynb")):
        rel = path.relative_to(folder)
        if ".ipynb_checkpoints" in rel.parts:
            continue
        name = student or (rel.parts[0] if len(rel.parts) > 1 else path.stem)
        found.append((name, path))
    if not found:
        raise ValueError(f"no notebooks (*.ipynb) under {folder}")
    return found


@dataclass(frozen=True)
class Execution:
    """One re-execution of a submission.

    Attributes
    ----------
    answers : dict or None
        :func:`frictionlib.exercises.answers` at the end, or None when not obtained.
    errors : tuple of str
        Cells that raised, as sentences.
    timed_out : str
        Empty, or a sentence saying where the time limit stopped the notebook.
    seconds : float
        Wall time, kernel start included.
    """

    answers: dict | None
    errors: tuple
    timed_out: str
    seconds: float


def _first_line(source):
    line = next((s for s in source.splitlines() if s.strip()), "")
    return line if len(line) <= 40 else line[:39] + "…"


class _OrphanPollFilter:
    """Drop asyncio's "Task exception was never retrieved" about nbclient's output poller.

    After a cell times out, nbclient leaves its iopub polling task behind; when it is
    collected asyncio logs its ``queue.Empty`` — noise, not a grading problem.
    """

    def filter(self, record):
        exc = record.exc_info[1] if record.exc_info else None
        return not (record.getMessage().startswith("Task exception was never retrieved")
                    and type(exc).__name__ == "Empty")


_ORPHAN_FILTER = _OrphanPollFilter()


def _kernel_env():
    """The grader's environment for the kernel, with this interpreter first on PATH."""
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.pop("MPLBACKEND", None)
    return env


def execute_notebook(nb, timeout=120.0):
    """Run a notebook top to bottom in a fresh kernel within ``timeout`` seconds in all.

    The stored outputs are discarded first; errors in cells do not stop the run (each is
    reported). When the time is up, the kernel is interrupted and the answers checked so
    far are still read.

    Parameters
    ----------
    nb : nbformat.NotebookNode
    timeout : float
        Seconds for the whole notebook, kernel start included (reading the answers after
        an interrupt takes a few seconds more).

    Returns
    -------
    Execution

    Examples
    --------
    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1/0")])
    >>> run = execute_notebook(nb, timeout=60)  # doctest: +SKIP
    >>> run.errors  # doctest: +SKIP
    ('cell 1 ("1/0") raised ZeroDivisionError: division by zero',)
    """
    import nbformat
    from jupyter_core.utils import run_sync
    from nbclient import NotebookClient
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    if timeout <= 0:
        raise ValueError(f"timeout must be positive seconds, got {timeout}")
    logging.getLogger("asyncio").addFilter(_ORPHAN_FILTER)  # idempotent
    nb = strip_notebook(nb)
    record = nbformat.v4.new_code_cell(_RECORD_CELL)
    nb.cells.append(record)  # nbclient stores each executed cell back into nb.cells
    start = time.monotonic()
    deadline = start + timeout
    errors, timed_out, answers = [], "", None
    with tempfile.TemporaryDirectory() as cwd:
        client = NotebookClient(nb, timeout=max(1, int(timeout)), kernel_name="python3",
                                allow_errors=True, startup_timeout=max(10, int(timeout)),
                                resources={"metadata": {"path": cwd}})
        try:
            with client.setup_kernel(env=_kernel_env(), cwd=cwd, stderr=subprocess.DEVNULL):
                for index, cell in enumerate(nb.cells[:-1]):
                    if cell.cell_type != "code":
                        continue
                    remaining = deadline - time.monotonic()
                    if remaining <= 0:
                        timed_out = (f"did not finish within {timeout:g} s (stopped before "
                                     f"cell {index + 1}, \"{_first_line(cell.source)}\")")
                        break
                    client.timeout = max(1, math.ceil(remaining))
                    try:
                        client.execute_cell(cell, index)
                    except CellTimeoutError:
                        timed_out = (f"did not finish within {timeout:g} s (stopped in cell "
                                     f"{index + 1}, \"{_first_line(cell.source)}\")")
                        run_sync(client.km.interrupt_kernel)()
                        break
                    for output in cell.get("outputs", []):
                        if output.output_type == "error":
                            errors.append(f"cell {index + 1} (\"{_first_line(cell.source)}\") "
                                          f"raised {output.ename}: {output.evalue}")
                client.timeout = 30
                # After an interrupt the kernel may still be flushing the stopped cell's
                # messages, and the first request's output can be lost: try twice.
                for _attempt in range(2):
                    if timed_out:
                        time.sleep(1.0)
                    try:
                        client.execute_cell(record, len(nb.cells) - 1)
                    except CellTimeoutError:
                        break
                    text = "".join(o.get("text", "") for o in record.outputs
                                   if o.output_type == "stream")
                    if _MARK in text:
                        try:
                            answers = json.loads(text.split(_MARK)[1])
                        except ValueError:
                            answers = None
                        break
        except DeadKernelError:
            errors.append("the kernel died (the notebook crashed Python or used up the memory)")
    return Execution(answers, tuple(errors), timed_out, time.monotonic() - start)


@dataclass(frozen=True)
class GradeRow:
    """One row of the grade table: a submission's result on one exercise.

    Attributes
    ----------
    student, notebook, exercise : str
        ``exercise`` is ``""`` when a submission could not be matched to a notebook.
    correct : bool
    answer : float, str or None
        What the student's ``check`` received (a number, or what it was instead).
    message : str
        The instructor-side verdict (✓/✗ with why), or why there is none.
    error : str
        What went wrong with the submission ("" when nothing did).
    """

    student: str
    notebook: str
    exercise: str
    correct: bool
    answer: float | str | None
    message: str
    error: str = ""


def _judge(exercise, given, reference):
    """(correct, message) of one answer against the instructor's stored reference."""
    from . import exercises as ex

    value = given.get("answer")
    raw = given.get("given", "None")
    known = exercise in ex.EXERCISES
    rtol = ex.EXERCISES[exercise].rtol if known else 0.01
    correct = value is not None and abs(value - reference) <= rtol * abs(reference)
    if not known:
        return correct, ("✓" if correct else "✗") + f" {exercise}: compared with solutions/ " \
            f"(±{rtol * 100:g} %); this library has no check for it"
    argument = value if value is not None else (None if raw == "None" else raw)
    library = ex.verdict(exercise, argument)
    message = library.message
    if library.correct != correct:
        message += (" [the stored solution says " + ("correct" if correct else "wrong")
                    + ": the library and solutions/ disagree — look at this one]")
    return correct, message


def grade(submissions, solutions=None, timeout=120.0, notebook=None, student=None,
          report=None):
    """Re-execute and grade every submitted notebook.

    Parameters
    ----------
    submissions : path
        A folder laid out as :func:`find_submissions` reads it.
    solutions : path, optional
        The folder of ``NN.json`` reference answers; default ``solutions/`` of the checkout.
    timeout : float
        Seconds per notebook (kernel start included), default 120.
    notebook : str, optional
        The notebook every submission should be (e.g. ``"00"``); otherwise a file named
        ``NN_….ipynb`` should be notebook NN, and any other name is taken for what its
        exercise cells say.
    student : str, optional
        Every notebook under ``submissions`` is this student's.
    report : callable, optional
        ``report(text)`` after each submission (the command line prints).

    Returns
    -------
    list of GradeRow
        One per submission and exercise of its notebook (all of them, answered or not);
        a submission that cannot be matched to a notebook gets one row with
        ``exercise == ""``.

    Examples
    --------
    >>> rows = grade("submissions/", timeout=60)  # doctest: +SKIP
    >>> {r.error for r in rows if not r.correct}  # doctest: +SKIP
    {'', 'cell 5 ("x = 1/0") raised ZeroDivisionError: division by zero'}
    """
    import nbformat

    refs = load_solutions(solutions)
    rows = []
    for name, path in find_submissions(submissions, student):
        expected = notebook
        if expected is None:
            m = _NOTEBOOK_FILE.match(path.name)
            expected = m.group(1) if m else None

        try:
            nb = nbformat.read(path, as_version=4)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is a row, not a crash
            not_json = isinstance(exc, json.JSONDecodeError) or type(exc).__name__ == "NotJSONError"
            kind = "is not valid JSON" if not_json else "is not a readable notebook"
            rows += _failed(name, path, expected, refs,
                            f"{path.name} {kind} ({type(exc).__name__}: {exc})")
            _tell(report, name, path, rows[-1].error)
            continue
        seen = sorted({i.split(".")[0] for i in exercise_ids_in(nb)})
        if expected is None:
            expected = seen[0] if len(seen) == 1 else None
        if expected is None:
            rows += _failed(name, path, None, refs, f"{path.name} has exercise cells of "
                            f"{', '.join(seen) or 'no notebook'}; name the notebook with "
                            "--notebook NN")
            _tell(report, name, path, rows[-1].error)
            continue
        if expected not in refs:
            rows += _failed(name, path, expected, refs, f"no reference answers for notebook "
                            f"{expected} (no solutions/{expected}.json)")
            _tell(report, name, path, rows[-1].error)
            continue
        if seen and expected not in seen:
            rows += _failed(name, path, expected, refs, f"{path.name} is notebook "
                            f"{', '.join(seen)}'s, not {expected}'s (its exercise cells are "
                            f"{', '.join(exercise_ids_in(nb))})")
            _tell(report, name, path, rows[-1].error)
            continue
        run = execute_notebook(nb, timeout)
        problems = [run.timed_out] if run.timed_out else []
        problems += list(run.errors)
        if run.answers is None:
            problems.append("the answers could not be read after the run")
        error = "; ".join(problems)
        for exercise, reference in refs[expected].items():
            given = (run.answers or {}).get(exercise)
            if given is None:
                rows.append(GradeRow(name, expected, exercise, False, None,
                                     f"✗ {exercise}: not answered — its check cell did not run",
                                     error))
                continue
            correct, message = _judge(exercise, given, reference)
            answer = given.get("answer")
            if answer is None and given.get("given") != "None":
                answer = given.get("given")  # not a number: what it was instead, as text
            rows.append(GradeRow(name, expected, exercise, correct, answer, message, error))
        n_ok = sum(r.correct for r in rows if r.student == name and r.notebook == expected)
        _tell(report, name, path, f"{n_ok} of {len(refs[expected])} correct in "
              f"{run.seconds:.1f} s" + (f" — {error}" if error else ""))
    return rows


def _failed(name, path, notebook, refs, error):
    """Rows for a submission that could not be graded: one per exercise when known."""
    if notebook in refs:
        return [GradeRow(name, notebook, i, False, None, f"✗ {i}: not graded", error)
                for i in refs[notebook]]
    return [GradeRow(name, notebook or "", "", False, None, f"{path.name}: not graded", error)]


def _tell(report, name, path, text):
    if report is not None:
        report(f"{name} / {path.name}: {text}")


def write_csv(rows, path):
    """Write grade rows as CSV: student, notebook, exercise, correct (yes/no), answer, message,
    error.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "g.csv"
    >>> write_csv([GradeRow("ana", "00", "00.1", True, 1.8, "✓ 00.1: correct")], f)
    >>> f.read_text(encoding="utf-8").splitlines()[1]
    'ana,00,00.1,yes,1.8,✓ 00.1: correct,'
    """
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["student", "notebook", "exercise", "correct", "answer", "message",
                         "error"])
        for r in rows:
            answer = "" if r.answer is None else (f"{r.answer:.10g}"
                                                  if isinstance(r.answer, float) else r.answer)
            writer.writerow([r.student, r.notebook, r.exercise, "yes" if r.correct else "no",
                             answer, r.message, r.error])


def gradescope_results(rows, execution_time=None):
    """Grade rows as Gradescope's autograder ``results.json`` (one point per exercise).

    Gradescope runs one autograder per submission; with the rows of one student, test
    names are ``"NN.k"``; with several students they start with the student's name.

    Parameters
    ----------
    rows : list of GradeRow
    execution_time : float, optional
        Seconds the grading took.

    Returns
    -------
    dict
        ``score``, ``output``, ``visibility``, ``stdout_visibility``, ``tests`` (each with
        ``name``, ``score``, ``max_score``, ``status``, ``output``, ``visibility``) and,
        when given, ``execution_time`` — keys of :data:`GRADESCOPE_KEYS` and
        :data:`GRADESCOPE_TEST_KEYS` only.

    Examples
    --------
    >>> res = gradescope_results([GradeRow("ana", "00", "00.1", True, 1.8, "✓ 00.1: correct")])
    >>> res["score"], res["tests"][0]["name"], res["tests"][0]["status"]
    (1.0, '00.1', 'passed')
    """
    several = len({r.student for r in rows}) > 1
    tests = []
    for r in rows:
        name = r.exercise or f"{r.notebook or 'submission'} (not graded)"
        output = r.message + (f"\n{r.error}" if r.error else "")
        tests.append({
            "name": f"{r.student}: {name}" if several else name,
            "score": 1.0 if r.correct else 0.0,
            "max_score": 1.0,
            "status": "passed" if r.correct else "failed",
            "output": output,
            "visibility": "visible",
        })
    score = float(sum(t["score"] for t in tests))
    result = {
        "score": score,
        "output": f"{int(score)} of {len(tests)} exercises correct (re-executed in a fresh "
                  "kernel and compared with the instructor's solutions).",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
    }
    if execution_time is not None:
        result["execution_time"] = int(round(execution_time))
    return result


def configure_grade(parser):
    """Options of ``python -m frictionlib grade`` (see :mod:`frictionlib.cli`)."""
    parser.add_argument("submissions", metavar="SUBMISSIONS",
                        help="folder of submitted notebooks (STUDENT/*.ipynb or STUDENT.ipynb)")
    parser.add_argument("--out", default="grades.csv", metavar="FILE",
                        help="CSV with one row per submission and exercise (default grades.csv)")
    parser.add_argument("--gradescope", metavar="FILE",
                        help="also write Gradescope's results.json format to FILE")
    parser.add_argument("--timeout", type=float, default=120.0, metavar="SECONDS",
                        help="time limit per notebook, kernel start included (default 120)")
    parser.add_argument("--solutions", metavar="DIR",
                        help="folder of NN.json reference answers (default solutions/ of this "
                             "checkout)")
    parser.add_argument("--notebook", metavar="NN",
                        help="every submission should be this notebook (default: from the "
                             "file name NN_….ipynb, else from its exercise cells)")
    parser.add_argument("--student", metavar="NAME",
                        help="every notebook in SUBMISSIONS is this student's (Gradescope)")


def run_grade(args):
    """Run ``grade`` with the parsed ``args``; write the CSV (and JSON); return 0."""
    start = time.monotonic()
    rows = grade(args.submissions, solutions=args.solutions, timeout=args.timeout,
                 notebook=args.notebook, student=args.student,
                 report=lambda text: print(text, flush=True))
    write_csv(rows, args.out)
    elapsed = time.monotonic() - start
    print(f"\n{sum(r.correct for r in rows)} of {len(rows)} rows correct; "
          f"{len({r.student for r in rows})} students; written to {args.out} "
          f"({elapsed:.0f} s)")
    if args.gradescope:
        Path(args.gradescope).write_text(
            json.dumps(gradescope_results(rows, elapsed), indent=1, ensure_ascii=False) + "\n",
            encoding="utf-8")
        print(f"Gradescope results written to {args.gradescope}")
    return 0
