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
import dataclasses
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
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import sandbox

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

def find_submissions(folder: str | os.PathLike, student: str | None = None
                     ) -> list[tuple[str, Path]]:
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


def _own_files(folder, path, student):
    """What of the submissions folder belongs to this submission: its student's folder,
    the whole folder (``--student``), or the notebook file alone (``STUDENT.ipynb``)."""
    folder = Path(folder)
    if student:
        return folder
    rel = path.relative_to(folder)
    return folder / rel.parts[0] if len(rel.parts) > 1 else path


@dataclass(frozen=True)
class Execution:
    """One re-execution of a submission.

    Attributes
    ----------
    answers : dict or None
        :func:`frictionlib.exercises.answers` at the end, or None when not obtained.
    errors : tuple of str
        Cells that raised, as sentences (and, in the sandbox, the limit each hit).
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


#: Why a kernel ended, by the signal that ended it (the sandbox's limits send the first two).
_KERNEL_SIGNALS = {
    24: "it used up its CPU time (SIGXCPU)",
    25: "it wrote a file over the size limit (SIGXFSZ)",
    9: "it was killed (SIGKILL: out of memory, or stopped from outside)",
    11: "it crashed (SIGSEGV)",
    6: "it aborted (SIGABRT)",
}


def _death(client):
    """The sentence for a kernel that died, with the signal or status it ended with."""
    process = getattr(getattr(client.km, "provisioner", None), "process", None)
    code = process.poll() if process is not None else None
    if code is not None and code < 0:
        why = _KERNEL_SIGNALS.get(-code, f"signal {-code}")
    elif code is not None:
        why = f"it exited with status {code}"
    else:
        why = "it crashed Python or used up the memory"
    return f"the kernel died: {why}"


def _run_cells(client, cells, deadline, timeout):
    """Execute the code cells in order until the deadline: (errors, timed_out)."""
    from jupyter_core.utils import run_sync
    from nbclient.exceptions import CellTimeoutError

    errors, timed_out = [], ""
    for index, cell in enumerate(cells):
        if cell.cell_type != "code":
            continue
        remaining = deadline - time.monotonic()
        where = f"cell {index + 1}, \"{_first_line(cell.source)}\""
        if remaining <= 0:
            timed_out = f"did not finish within {timeout:g} s (stopped before {where})"
            break
        client.timeout = max(1, math.ceil(remaining))
        try:
            client.execute_cell(cell, index)
        except CellTimeoutError:
            timed_out = f"did not finish within {timeout:g} s (stopped in {where})"
            run_sync(client.km.interrupt_kernel)()
            break
        for output in cell.get("outputs", []):
            if output.output_type == "error":
                evalue = f": {output.evalue}" if output.evalue else ""
                errors.append(f"cell {index + 1} (\"{_first_line(cell.source)}\") "
                              f"raised {output.ename}{evalue}")
    return errors, timed_out


def _read_answers(client, record, index, interrupted):
    """Run the answer-record cell; the answers it printed, or None."""
    from nbclient.exceptions import CellTimeoutError

    client.timeout = 30
    # After an interrupt the kernel may still be flushing the stopped cell's messages, and
    # the first request's output can be lost: try twice.
    for _attempt in range(2):
        if interrupted:
            time.sleep(1.0)
        try:
            client.execute_cell(record, index)
        except CellTimeoutError:
            return None
        text = "".join(o.get("text", "") for o in record.outputs if o.output_type == "stream")
        if _MARK in text:
            try:
                return json.loads(text.split(_MARK)[1])
            except ValueError:
                return None
    return None


def execute_notebook(nb: Any, timeout: float = 120.0, cwd: str | os.PathLike | None = None
                     ) -> Execution:
    """Run a notebook top to bottom in a fresh kernel within ``timeout`` seconds in all.

    The stored outputs are discarded first; errors in cells do not stop the run (each is
    reported). When the time is up, the kernel is interrupted and the answers checked so
    far are still read. This runs the notebook with the caller's rights: the grader
    calls it inside the sandbox (:func:`grade`).

    Parameters
    ----------
    nb : nbformat.NotebookNode
    timeout : float
        Seconds for the whole notebook, kernel start included (reading the answers after
        an interrupt takes a few seconds more).
    cwd : path, optional
        The kernel's working directory; default a new temporary folder.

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
    from nbclient import NotebookClient
    from nbclient.exceptions import DeadKernelError

    if not timeout > 0:
        raise ValueError(f"timeout must be positive seconds, got {timeout}")
    logging.getLogger("asyncio").addFilter(_ORPHAN_FILTER)  # idempotent
    nb = strip_notebook(nb)
    record = nbformat.v4.new_code_cell(_RECORD_CELL)
    nb.cells.append(record)  # nbclient stores each executed cell back into nb.cells
    start = time.monotonic()
    errors, timed_out, answers = [], "", None
    with tempfile.TemporaryDirectory() as scratch:
        cwd = str(cwd) if cwd is not None else scratch
        client = NotebookClient(nb, timeout=max(1, int(timeout)), kernel_name="python3",
                                allow_errors=True, startup_timeout=max(10, int(timeout)),
                                resources={"metadata": {"path": cwd}})
        try:
            with client.setup_kernel(env=_kernel_env(), cwd=cwd, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL):
                try:
                    errors, timed_out = _run_cells(client, nb.cells[:-1], start + timeout,
                                                   timeout)
                    answers = _read_answers(client, record, len(nb.cells) - 1,
                                            bool(timed_out))
                except DeadKernelError:
                    errors.append(_death(client))
        except DeadKernelError:  # while starting or shutting down
            errors.append("the kernel died (it crashed Python or used up the memory)")
        except RuntimeError as exc:  # e.g. "Kernel didn't respond in N seconds"
            errors.append(f"the kernel did not start: {exc}")
    return Execution(answers, tuple(errors), timed_out, time.monotonic() - start)


# --------------------------------------------------------------------------------------
# One submission in its sandbox
# --------------------------------------------------------------------------------------

#: What the runner inside the sandbox prints around its result.
_RESULT = "<<frictionlib-result>>"


def _seed_numba_cache(target):
    """Copy the instructor's compiled kernels (``__pycache__/*.nbi, *.nbc`` of this package,
    read-only in the sandbox) to where numba looks with ``NUMBA_CACHE_DIR=target``.

    numba names that folder after the source folder (its name and a SHA-1 of its path);
    files whose source is gone (an old module's) are left out. Without this, every
    sandboxed kernel would compile the engine again (seconds per notebook).
    """
    import hashlib

    package = Path(__file__).resolve().parent
    for cache in package.rglob("__pycache__"):
        source = cache.parent
        files = [f for f in cache.iterdir() if f.suffix in (".nbi", ".nbc")
                 and (source / (f.name.split(".")[0] + ".py")).is_file()]
        if not files:
            continue
        dest = Path(target) / f"{source.name}_{hashlib.sha1(str(source).encode()).hexdigest()}"
        dest.mkdir(parents=True, exist_ok=True)
        for f in files:
            shutil.copy2(f, dest / f.name)


def _runner_main(stdin=None, stdout=None):
    """``python -m frictionlib.course --run``: the grader's runner (inside the sandbox).

    Reads a job (JSON: the notebook, the time limit, where the submission's own files
    are and which sub-folder the notebook is in) from ``stdin``, copies those files into
    a throw-away folder, runs :func:`execute_notebook` there and prints its
    :class:`Execution` as JSON between :data:`_RESULT` marks.
    """
    import nbformat

    job = json.loads((stdin or sys.stdin).read())
    stdout = stdout or sys.stdout
    with tempfile.TemporaryDirectory(prefix="submission-") as work:
        source = Path(job["files"])
        try:
            if source.is_dir():
                shutil.copytree(source, work, dirs_exist_ok=True)
            elif source.is_file():
                shutil.copy2(source, work)
        except OSError as exc:
            stdout.write(_RESULT + json.dumps(dataclasses.asdict(Execution(
                None, (f"the submission's files could not be copied ({exc})",), "", 0.0)))
                + _RESULT)
            return
        if os.environ.get("NUMBA_CACHE_DIR") and os.environ.get("FRICTIONLIB_SANDBOX_UID"):
            _seed_numba_cache(os.environ["NUMBA_CACHE_DIR"])
        cwd = Path(work) / job.get("subfolder", "")
        nb = nbformat.reads(job["notebook"], as_version=4)
        run = execute_notebook(nb, job["timeout"], cwd=cwd if cwd.is_dir() else work)
    stdout.write(_RESULT + json.dumps(dataclasses.asdict(run)) + _RESULT)
    stdout.flush()


def _isolated(nb, files, subfolder, timeout, limits, job, isolate):
    """Execute one submission through the runner, in the sandbox unless ``isolate`` is False.

    The grader's own wall-clock limit is the notebook's plus 60 s (kernel start, reading
    the answers, the copy); past it the whole sandbox is killed.
    """
    import nbformat

    files = Path(files).resolve()
    inside = sandbox.SUBMISSION if isolate else str(files)
    if isolate and files.is_file():
        inside = f"{sandbox.SUBMISSION}/{files.name}"
    payload = json.dumps({"notebook": nbformat.writes(nb), "timeout": timeout, "files": inside,
                          "subfolder": subfolder})
    outcome = sandbox.run([sys.executable, "-m", "frictionlib.course", "--run"],
                          stdin=payload, wall_seconds=timeout + 60, limits=limits,
                          submission=files if isolate else None, job=job, sandbox=isolate)
    parts = outcome.stdout.split(_RESULT)
    if outcome.returncode is not None and len(parts) >= 3:
        try:
            data = json.loads(parts[-2])
            errors = tuple(sandbox.explain(e, limits) if isolate else e for e in data["errors"])
            return Execution(data["answers"], errors, data["timed_out"], data["seconds"])
        except (ValueError, KeyError, TypeError):
            pass
    if outcome.returncode is None:
        why = f"stopped by the grader after {outcome.seconds:.0f} s (the notebook's limit + 60 s)"
    else:
        status = (f"signal {-outcome.returncode}" if outcome.returncode < 0
                  else f"exit status {outcome.returncode}")
        tail = outcome.stderr.strip().splitlines()[-1:] or [""]
        why = f"the {'sandbox' if isolate else 'runner'} ended without a result ({status}" \
              + (f": {tail[0][:200]}" if tail[0] else "") + ")"
    return Execution(None, (why,), "", outcome.seconds)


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


def _match(name, path, notebook, refs):
    """(notebook id, the notebook) of a submission, or (id or None, rows saying why not)."""
    import nbformat

    expected = notebook
    if expected is None:
        m = _NOTEBOOK_FILE.match(path.name)
        expected = m.group(1) if m else None
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is a row, not a crash
        not_json = isinstance(exc, json.JSONDecodeError) or type(exc).__name__ == "NotJSONError"
        kind = "is not valid JSON" if not_json else "is not a readable notebook"
        return expected, _failed(name, path, expected, refs,
                                 f"{path.name} {kind} ({type(exc).__name__}: {exc})")
    seen = sorted({i.split(".")[0] for i in exercise_ids_in(nb)})
    if expected is None:
        expected = seen[0] if len(seen) == 1 else None
    if expected is None:
        return None, _failed(name, path, None, refs, f"{path.name} has exercise cells of "
                             f"{', '.join(seen) or 'no notebook'}; name the notebook with "
                             "--notebook NN")
    if expected not in refs:
        return expected, _failed(name, path, expected, refs, "no reference answers for "
                                 f"notebook {expected} (no solutions/{expected}.json)")
    if seen and expected not in seen:
        return expected, _failed(name, path, expected, refs, f"{path.name} is notebook "
                                 f"{', '.join(seen)}'s, not {expected}'s (its exercise cells "
                                 f"are {', '.join(exercise_ids_in(nb))})")
    return expected, nb


def _graded_rows(name, expected, run, refs):
    """The rows of one executed submission, one per exercise of its notebook."""
    problems = [run.timed_out] if run.timed_out else []
    problems += list(run.errors)
    if run.answers is None:
        problems.append("the answers could not be read after the run")
    error = "; ".join(problems)
    rows = []
    for exercise, reference in refs[expected].items():
        given = (run.answers or {}).get(exercise)
        if not isinstance(given, dict):
            rows.append(GradeRow(name, expected, exercise, False, None,
                                 f"✗ {exercise}: not answered — its check cell did not run",
                                 error))
            continue
        correct, message = _judge(exercise, given, reference)
        answer = given.get("answer")
        if answer is None and given.get("given") != "None":
            answer = str(given.get("given"))  # not a number: what it was instead, as text
        rows.append(GradeRow(name, expected, exercise, correct, answer, message, error))
    return rows, error


def grade(submissions: str | os.PathLike, solutions: str | os.PathLike | None = None,
          timeout: float = 120.0, notebook: str | None = None, student: str | None = None,
          report: Callable[[str], Any] | None = None, *, isolate: bool = True, jobs: int = 1,
          limits: sandbox.Limits | None = None) -> list[GradeRow]:
    """Re-execute and grade every submitted notebook, each in its own sandbox.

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
    isolate : bool
        Run each submission in a sandbox (:mod:`frictionlib.sandbox`: its own throw-away
        folder, an unprivileged user, no network, limits, nothing of the machine but
        Python and its packages). False runs them with your rights
        (:data:`frictionlib.sandbox.NO_SANDBOX_RISK`).
    jobs : int
        Submissions graded at the same time (each in its own sandbox), default 1.
    limits : frictionlib.sandbox.Limits, optional
        CPU, memory, file, disk and process limits of each submission.

    Returns
    -------
    list of GradeRow
        One per submission and exercise of its notebook (all of them, answered or not),
        in the order of :func:`find_submissions`; a submission that cannot be matched to a
        notebook gets one row with ``exercise == ""``.

    Raises
    ------
    frictionlib.sandbox.SandboxError
        ``isolate`` and no sandbox can be made here (the message says why).

    Examples
    --------
    >>> rows = grade("submissions/", timeout=60, jobs=2)  # doctest: +SKIP
    >>> {r.error for r in rows if not r.correct}  # doctest: +SKIP
    {'', 'cell 5 ("x = 1/0") raised ZeroDivisionError: division by zero'}
    """
    import queue
    from concurrent.futures import ThreadPoolExecutor, as_completed

    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs = {jobs!r}: must be a whole number ≥ 1 (submissions graded "
                         "at the same time)")
    if not timeout > 0:
        raise ValueError(f"timeout must be positive seconds, got {timeout}")
    limits = limits or sandbox.Limits()
    if isolate and sandbox.problem() is not None:
        raise sandbox.SandboxError(f"cannot isolate the submissions: {sandbox.problem()}. "
                                   "Grading without isolation (--no-sandbox) means "
                                   f"{sandbox.NO_SANDBOX_RISK[len('without the sandbox '):]}.")
    refs = load_solutions(solutions)
    found = find_submissions(submissions, student)
    results: dict[int, list[GradeRow]] = {}
    todo = []
    for i, (name, path) in enumerate(found):
        expected, nb = _match(name, path, notebook, refs)
        if isinstance(nb, list):
            results[i] = nb
            _tell(report, name, path, nb[-1].error)
        else:
            files = _own_files(submissions, path, student)
            sub = str(path.parent.relative_to(files)) if files.is_dir() else ""
            todo.append((i, name, path, expected, nb, files, sub))
    slots: queue.Queue[int] = queue.Queue()
    for j in range(jobs):
        slots.put(j)

    def one(item):
        _, _, _, _, nb, files, sub = item
        job = slots.get()
        try:
            return _isolated(nb, files, sub, timeout, limits, job, isolate)
        finally:
            slots.put(job)

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(one, item): item for item in todo}
        for future in as_completed(futures):
            i, name, path, expected, _, _, _ = futures[future]
            run = future.result()
            results[i], error = _graded_rows(name, expected, run, refs)
            n_ok = sum(r.correct for r in results[i])
            _tell(report, name, path, f"{n_ok} of {len(refs[expected])} correct in "
                  f"{run.seconds:.1f} s" + (f" — {error}" if error else ""))
    return [row for i in sorted(results) for row in results[i]]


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


def configure_grade(parser: Any) -> None:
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
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="grade N submissions at the same time, each in its own sandbox "
                             "(default 1; at most one per core is useful)")
    parser.add_argument("--no-sandbox", action="store_true",
                        help="run the submissions with your own rights, without bubblewrap: "
                             "only on a throw-away machine (see docs/labs.md)")
    defaults = sandbox.Limits()
    parser.add_argument("--memory-mb", type=int, default=defaults.memory_bytes >> 20,
                        metavar="MB", help="address space of each process of a submission "
                                           f"(default {defaults.memory_bytes >> 20})")
    parser.add_argument("--processes", type=int, default=defaults.processes, metavar="N",
                        help="processes and threads of a submission "
                             f"(default {defaults.processes})")
    parser.add_argument("--disk-mb", type=int, default=defaults.disk_bytes >> 20, metavar="MB",
                        help="size of a submission's throw-away home and of its /tmp "
                             f"(default {defaults.disk_bytes >> 20}); files are limited to "
                             f"{defaults.file_bytes >> 20} MB")


def run_grade(args: Any) -> int:
    """Run ``grade`` with the parsed ``args``; write the CSV (and JSON); return the status.

    0 when graded; 2, with the reason and what ``--no-sandbox`` would risk, when no
    sandbox can be made and ``--no-sandbox`` was not given.
    """
    try:
        limits = sandbox.Limits(memory_bytes=args.memory_mb << 20, processes=args.processes,
                                disk_bytes=args.disk_mb << 20)
    except ValueError as exc:
        print(f"grade: {exc}", file=sys.stderr)
        return 2
    isolate = not args.no_sandbox
    if isolate and sandbox.problem() is not None:
        print(f"grade: refusing to run the submissions: {sandbox.problem()}.\n"
              f"Install it, or pass --no-sandbox — but {sandbox.NO_SANDBOX_RISK}.",
              file=sys.stderr)
        return 2
    if isolate:
        print(f"Each submission runs in a sandbox (bubblewrap): {limits.describe(args.timeout)}.")
    else:
        print(f"WARNING (--no-sandbox): {sandbox.NO_SANDBOX_RISK}.", flush=True)
    start = time.monotonic()
    rows = grade(args.submissions, solutions=args.solutions, timeout=args.timeout,
                 notebook=args.notebook, student=args.student,
                 report=lambda text: print(text, flush=True), isolate=isolate, jobs=args.jobs,
                 limits=limits)
    write_csv(rows, args.out)
    elapsed = time.monotonic() - start
    n = len({(r.student, r.notebook) for r in rows})
    print(f"\n{sum(r.correct for r in rows)} of {len(rows)} rows correct; "
          f"{len({r.student for r in rows})} students; written to {args.out} "
          f"({elapsed:.0f} s for {n} submission{'s' if n != 1 else ''}, "
          f"{elapsed / max(n, 1):.1f} s per submission with --jobs {args.jobs})")
    if args.gradescope:
        Path(args.gradescope).write_text(
            json.dumps(gradescope_results(rows, elapsed), indent=1, ensure_ascii=False) + "\n",
            encoding="utf-8")
        print(f"Gradescope results written to {args.gradescope}")
    return 0


# ``python -m frictionlib.course --run``: the grader's runner, started in each sandbox.
if __name__ == "__main__" and sys.argv[1:] == ["--run"]:
    # nbformat's validator imports jsonschema, whose optional IRI check builds a parser at
    # import (rfc3987_syntax: 2–5 s per submission); the notebook schema has no IRI field.
    sys.modules.setdefault("rfc3987_syntax", None)  # type: ignore[arg-type]
    _runner_main()
