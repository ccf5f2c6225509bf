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
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from . import sandbox

if TYPE_CHECKING:
    from nbformat import NotebookNode

__all__ = [
    "checkout_root", "strip_notebook", "notebook_title", "handout", "HandoutResult",
    "load_solutions", "Passage", "AnswerHit", "find_answers", "file_texts", "notebook_texts",
    "docstring_texts", "page_texts", "executed_notebook", "scan_for_answers",
    "exercise_ids_in", "find_submissions", "Execution", "execute_notebook", "GradeRow",
    "grade", "write_csv", "gradescope_results", "GRADESCOPE_KEYS", "GRADESCOPE_TEST_KEYS",
    "review_leaks", "configure_handout", "run_handout", "configure_grade", "run_grade",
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

def checkout_root() -> Path | None:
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

def strip_notebook(nb: NotebookNode) -> NotebookNode:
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


def notebook_title(nb: NotebookNode) -> str:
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


def exercise_ids_in(nb: NotebookNode) -> list[str]:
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

def load_solutions(folder: str | os.PathLike[str] | None = None) -> dict[str, dict[str, float]]:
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


class Passage(NamedTuple):
    """A text to search (:func:`find_answers`), with the notebook it is part of.

    Attributes
    ----------
    where : str
        Where it is, for the report.
    text : str
    notebook : str or None
        The notebook id (``"05"``) whose text or output it is; None for a docstring or page.
    own_only : bool
        Search it for that notebook's exercises only (a table of its results).
    """

    where: str
    text: str
    notebook: str | None = None
    own_only: bool = False


@dataclass(frozen=True)
class AnswerHit:
    """A reference answer found in a text: where, which exercise, the number, its context.

    Attributes
    ----------
    file : str
        Where: a file of the hand-out, ``"notebooks/02_….ipynb, output of cell 14"``, a
        docstring (``"docstring of frictionlib.x.f"``) or an API page.
    exercise : str
        The exercise whose reference answer the number states.
    text : str
        The number as written, with its unit when one follows.
    context : str
        The words around it.
    """

    file: str
    exercise: str
    text: str
    context: str


# A number as the course writes one: a sign (true minus too), digits with optional groups of
# three (2 500, 25 312.5), a decimal part, an exponent (1e-05, 2.5e+04); not part of a word,
# a dotted version (2.4.6) or a longer number.
_NUMBER = re.compile(
    r"(?<![\w.\d])(?P<sign>[−\-+]?)"
    r"(?P<int>\d{1,3}(?:[ \u2009\u202f]\d{3})+(?!\d)|\d+)(?:\.(?P<frac>\d+))?"
    r"(?:[eE](?P<exp>[−\-+]?\d+))?(?![\w.]\d|\d|\.\w)")
# What a number is followed by when it carries a unit: the next token (µm, N/(m·s), %, …).
_UNIT = re.compile(r"[ \u2009\u202f]?(?P<unit>%|1/[A-Za-z]\w*|[A-Za-zµμΩ°][\w·/()^²³⁻¹µμ]*)")
# Numbers that count something in the document, not a value: section, figure, equation,
# table, theorem and item references, errata and issue numbers, versions.
_REFERENCE = re.compile(
    r"(?:§|\bsec(?:tion)?s?\.?|\bch(?:apter)?s?\.?|\bfig(?:ure)?s?\.?|\beqs?\.?|"
    r"\bequations?|\btables?|\btheorems?|\bpropert(?:y|ies)|\blemmas?|\bitems?|"
    r"\bexercises?|\bissues?|\bparts?|\bversions?|\bpython|==|\bnotebooks?|\blabs?|"
    r"\bcells?|\bpp?\.|\blines?|\brows?)[ \u00a0]*\(?$", re.IGNORECASE)
#: Words that follow a number without being its unit.
_NOT_UNITS = frozenset({"in", "of", "to", "and", "or", "for", "at", "is", "the", "per", "with",
                        "a", "an", "on", "by", "as", "if", "it", "so", "be", "are", "was",
                        "than", "from", "into", "then", "when", "s.", "x"})
#: Nouns a number counts (a delay of "1.28 sample periods" is a count of samples, not a
#: dimensionless answer such as a ratio of forces): units however long they are.
_COUNT_UNITS = frozenset({"sample", "samples", "period", "periods", "cycle", "cycles", "step",
                          "steps", "count", "counts", "bit", "bits", "iteration", "iterations",
                          "evaluation", "evaluations", "draw", "draws", "seed", "seeds",
                          "point", "points", "run", "runs", "trial", "trials"})
# Dates, clock times, exercise ids ("09.3": a leading zero is never a value) and the format
# specifications of code.
_MASKED = re.compile(r"\b\d{4}-\d\d-\d\d(?:[T ]\d\d:\d\d(?::\d\d)?)?|\b\d\d:\d\d(?::\d\d)?\b"
                     r"|(?<![\d.])0\d[a-z]?\.\d+\b"
                     r"|\{[^{}\n]*:[^{}\n]*\}")  # and format specs ({label:11s}, {x:.3f})
# A Markdown heading's own number ("### 10.1 Regulation"), however deep.
_HEADING_NUMBER = re.compile(r"^(#{1,6}[ \t]+)([\d.]+\.?\d*)", re.MULTILINE)
_SI_PREFIX = {"p": 1e-12, "n": 1e-9, "µ": 1e-6, "μ": 1e-6, "u": 1e-6, "m": 1e-3, "k": 1e3,
              "M": 1e6, "G": 1e9}
_NO_UNIT = ("", "-", "1", "dimensionless", "si units")


def _blank(text):
    """``text`` with what is never a value blanked out (same length, so positions hold)."""
    text = _MASKED.sub(lambda m: " " * len(m.group()), text)
    return _HEADING_NUMBER.sub(lambda m: m.group(1) + " " * len(m.group(2)), text)


def _significant(m):
    """Significant digits of a number as written (3000 → 1, 777 → 3, 12.5 → 3); zeros
    that end a decimal part do not count (10.0 → 1: it is how code writes ten)."""
    digits = re.sub(r"[ \u2009\u202f]", "", m.group("int"))
    frac = (m.group("frac") or "").rstrip("0")  # 10.0 is how code writes 10
    if frac:
        return len((digits + frac).lstrip("0"))
    return len(digits.lstrip("0").rstrip("0")) or 1


def _resolution(m):
    """Half a unit of a number's last written digit: how far from it a value may lie and
    still be written so (12.3 → 0.05, 4000 → 500, 2.5e+04 → 500)."""
    digits = re.sub(r"[ \u2009\u202f]", "", m.group("int"))
    frac = m.group("frac") or ""
    step = 10.0 ** -len(frac) if frac else 10.0 ** (len(digits) - len(digits.rstrip("0"))
                                                    if digits.strip("0") else 0)
    if m.group("exp"):
        step *= 10.0 ** int(m.group("exp").replace("−", "-"))
    return 0.5 * step * (1 + 1e-9)


def _value(m):
    digits = re.sub(r"[ \u2009\u202f]", "", m.group("int"))
    text = digits + ("." + m.group("frac") if m.group("frac") else "")
    if m.group("exp"):
        text += "e" + m.group("exp").replace("−", "-")
    value = float(text)
    return -value if m.group("sign") in ("−", "-") else value


def _splits(unit):
    """(factor, base) readings of a unit: itself, and an SI prefix on its first symbol."""
    yield 1.0, unit
    if len(unit) > 1 and unit[0] in _SI_PREFIX:
        yield _SI_PREFIX[unit[0]], unit[1:]


def _scale(written, unit):
    """The factor that turns a value in unit ``written`` into unit ``unit``, or None when
    they are not the same quantity (``mm`` → ``µm``: 1000; ``Hz`` and ``1/s`` are not
    merged; ``ms`` is not ``m``·s).

    Examples
    --------
    >>> _scale("mm", "µm"), _scale("mm/s", "m/s"), _scale("s", "µm")
    (1000.0, 0.001, None)
    """
    for wf, wb in _splits(written):
        for uf, ub in _splits(unit):
            if wb == ub:
                return wf / uf
    return None


_GREEK = {"alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "sigma": "σ", "omega": "ω",
          "zeta": "ζ", "xi": "ξ", "mu": "μ", "tau": "τ", "varphi": "φ", "phi": "φ",
          "theta": "θ", "lambda": "λ", "rho": "ρ"}
_SYMBOL = re.compile(r"\\?[^\W\d][\w₀-₉']*")


def _symbol(name):
    """One spelling of a symbol: ``\\sigma_1``, ``sigma1``, ``σ₁`` → ``σ1``."""
    name = name.lstrip("\\").replace("_", "").replace("{", "").replace("}", "")
    name = name.translate(str.maketrans("₀₁₂₃₄₅₆₇₈₉", "0123456789"))
    for word, letter in _GREEK.items():
        if name.startswith(word):
            return letter + name[len(word):]
    return name


@dataclass(frozen=True)
class _Answer:
    exercise: str
    value: float
    rtol: float
    unit: str | None
    symbols: frozenset | None


def _answers(solutions):
    """Each reference answer with its check's tolerance, unit and the symbols its question
    names (from :data:`frictionlib.exercises.EXERCISES`; 1 %, any unit and no symbols
    when unknown) — except answers that their own question states (00.1 gives F_S and
    asks for F_ss(0⁺) = F_S): no text can leak those."""
    from . import exercises as ex

    found = []
    for answers in solutions.values():
        for exercise, value in answers.items():
            known = ex.EXERCISES.get(exercise)
            unit: str | None = known.unit.strip() if known else ""
            words = ({_symbol(w) for w in _SYMBOL.findall(known.question) if _is_symbol(w)}
                     if known else None)
            if known is None:
                unit = None  # any unit: an unknown exercise's is not known
            elif unit.lower() in _NO_UNIT:
                unit = ""
            answer = _Answer(exercise, float(value), known.rtol if known else 0.01, unit,
                             frozenset(words) if words is not None else None)
            if known is not None and _given(answer, known.question):
                continue  # the question states it: nothing can leak what it gives away
            found.append(answer)
    return found


def _given(answer, question):
    """Whether a question states its own answer among its numbers (in any unit)."""
    clean = _blank(question)
    return any(abs(_value(m) - answer.value) <= answer.rtol * abs(answer.value)
               for m in _NUMBER.finditer(clean))


def _states(answer, m, unit, before, at_home=False):
    """Whether the number ``m`` (followed by ``unit``, preceded by ``before``) states
    ``answer``: within the check's tolerance and the answer rounded to the digits written
    (37.12 and 37 state 37.125; 37.3 is another number, even if the check would take it),
    in the answer's unit (or a prefixed form of it), and either precise (three significant
    digits or more), or named by a symbol of the exercise's question ("ki = 4000"), or —
    in the exercise's own notebook (``at_home``) — written with the unit ("5 kHz"). A
    keyword argument of another name (``sample_rate=500.0``) is another quantity."""
    value, half = _value(m), _resolution(m)
    if unit and answer.unit:
        factor = _scale(unit, answer.unit)
        if factor is None:
            return False
        value, half = value * factor, half * factor
    elif unit and answer.unit == "":
        return False
    miss = abs(value - answer.value)
    if miss > answer.rtol * abs(answer.value) or miss > half:
        return False  # outside the check's tolerance, or not a rounding of the answer
    keyword = re.search(r"([^\W\d]\w*)=$", before)  # sample_rate=500.0: a named setting
    if keyword and answer.symbols is not None and _symbol(keyword.group(1)) not in answer.symbols:
        return False
    if _significant(m) >= 3 or (unit and at_home):
        return True
    named = re.search(r"(\\?[^\W\d][\w₀-₉'{}]*)\s*[=:≈]\s*\$?$", before)
    return bool(named and answer.symbols and _symbol(named.group(1)) in answer.symbols)


def _is_symbol(word):
    """Whether a word of a question is a symbol (ki, k1, σ1, F_S, P22), not a word (LuGre)."""
    return len(word) <= 4 or bool(re.search(r"[\d_α-ωΑ-Ω]", word))


def _unit_after(text, end):
    """The unit a number at ``text[:end]`` is written in, or "" (after a bracket that closes
    a range, the range's: ``[0.4–0.5] %``)."""
    # the rest of a range this number starts ("0.4–0.5 %", "0.4 to 0.5 %"), the spread that
    # follows a median ("0.45 [0.4–0.5] %"), the bracket that closes a range it ends
    rest = re.match(r"(?:[ ]?(?:–|to)[ ]?[−\-+]?\d[\d.]*(?:e[−\-+]?\d+)?)?"
                    r"(?: ?\[[^\[\]\n]{0,40}\])?", text[end:end + 60])
    end += rest.end()
    bracket = re.match(r"[\])]+", text[end:end + 3])
    if bracket and re.search(r"[\[(][^\[\]()]*$", text[max(0, end - 60):end]):
        end += bracket.end()
    u = _UNIT.match(text, end)
    if not u:
        return ""
    unit = u.group("unit").rstrip(".,;:)")
    if unit.count("(") < unit.count(")"):
        unit = unit[:unit.rfind(")")] if ")" in unit else unit
    # A following word is a unit only when it is short or has a unit's marks.
    if unit.lower() in _NOT_UNITS:
        return ""
    if unit.lower() in _COUNT_UNITS:
        return unit
    return unit if (len(unit) <= 4 or re.search(r"[/·()^%µμ]", unit)) else ""


def find_answers(texts: Any, solutions: dict | None = None) -> list[AnswerHit]:
    """Find reference answers stated in texts: the hand-out's review and the leak test.

    A number in a text states an exercise's answer when it is within that exercise's
    check tolerance (:attr:`frictionlib.exercises.Exercise.rtol`) and is the answer
    rounded to the digits it shows (``37.12`` and ``37`` state 37.125, ``37.3`` does not:
    a table's other numbers are not answers by coincidence), written in its unit or
    a prefixed form of it (``0.0123 mm`` for ``12.3 µm``; a number followed by another
    unit is another quantity), and either precise (three significant digits or more:
    ``777``, ``12.3``), or named by a symbol of the question (``ki = 3000`` for "What is
    the integral gain ki"), or — in the exercise's own notebook — a round number with its
    unit (``5 kHz``). A notebook's tables of results are searched for its own exercises
    only (:func:`notebook_texts`): their numbers of every kind say nothing about another
    notebook's. Numbers that count things are
    never values: a heading's section number (``### 12.3``), references (``§12.3``,
    ``fig. 6.10``, ``eq. (7.44)``, ``Theorem 6.2``, ``E2``), exercise ids (``09.3``),
    versions (``2.4.6``), dates and times.

    Parameters
    ----------
    texts : iterable of (str, str) or Passage
        ``(where, text)`` pairs — see :func:`notebook_texts`, :func:`docstring_texts`,
        :func:`file_texts` — or :class:`Passage` tuples that also say which notebook the
        text is part of.
    solutions : dict, optional
        ``{notebook: {exercise: answer}}``; default :func:`load_solutions`.

    Returns
    -------
    list of AnswerHit

    Examples
    --------
    >>> sol = {"99": {"99.1": 123.4, "99.2": 500.0}}
    >>> text = "### 123.4 A heading\\nk = 123.4 N/m; 500 Hz; 123.9; id ab123.4; §123.4, fig. 123.4"
    >>> [(h.exercise, h.text) for h in find_answers([("a.md", text)], sol)]
    [('99.1', '123.4 N/m')]

    A count is not a ratio: were exercise 05.3's dimensionless answer 7.77 (it is not),
    ``7.77 sample periods`` would not state it.

    >>> ratio = {"05": {"05.3": 7.771}}
    >>> [h.text for h in find_answers([("b.md", "late by 7.77 sample periods; 7.77")], ratio)]
    ['7.77']
    """
    solutions = load_solutions() if solutions is None else solutions
    answers = _answers(solutions)
    hits = []
    for item in texts:
        where, text, home, own_only = (tuple(item) + (None, False))[:4]
        searched = [a for a in answers if not own_only or a.exercise.split(".")[0] == home]
        clean = _blank(text)
        skipped_end = None
        for m in _NUMBER.finditer(clean):
            before = clean[max(0, m.start() - 24):m.start()]
            gap: str | None = (clean[skipped_end:m.start()] if skipped_end is not None
                               else None)
            if _REFERENCE.search(before) or (
                    gap is not None and re.fullmatch(r" ?(?:[–\-,/]|and|to) ?", gap)):
                skipped_end = m.end()  # a reference, or a range or list that continues one
                continue
            unit = _unit_after(clean, m.end())
            for answer in searched:
                if _states(answer, m, unit, before, answer.exercise.split(".")[0] == home):
                    shown = text[m.start():m.end()] + (f" {unit}" if unit else "")
                    context = text[max(0, m.start() - 50):m.end() + 30].replace("\n", " ")
                    hits.append(AnswerHit(where, answer.exercise, shown, context))
    return hits


def file_texts(path: str | os.PathLike,
               archives: bool = True) -> Iterator[tuple[str, str] | Passage]:
    """``(name, text)`` of every text file under ``path``, for :func:`find_answers`.

    Markdown, text, Python, JSON, reStructuredText, HTML and TOML files, and inside
    ``.zip`` and ``.whl`` archives too when ``archives``; a notebook gives its cells'
    sources and outputs (:func:`notebook_texts`) rather than its raw JSON. Data tables
    (``.csv``) are not read: their columns are numbers of every kind.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.md").write_text("hello")
    >>> list(file_texts(d))
    [('a.md', 'hello')]
    """
    root = Path(path)
    suffixes = {".md", ".txt", ".py", ".json", ".cfg", ".toml", ".rst", ".html"}
    for f in sorted(p for p in root.rglob("*") if p.is_file()):
        name = str(f.relative_to(root))
        if f.suffix in (".zip", ".whl") and archives:
            with zipfile.ZipFile(f) as z:
                for member in z.namelist():
                    if Path(member).suffix in suffixes or member.endswith("METADATA"):
                        yield f"{name}!{member}", z.read(member).decode("utf-8", "replace")
        elif f.suffix == ".ipynb":
            import nbformat

            try:
                nb = nbformat.read(f, as_version=4)
            except Exception:  # noqa: BLE001 - not a notebook: read it as text
                yield name, f.read_text(encoding="utf-8", errors="replace")
            else:
                yield from notebook_texts(nb, name)
        elif f.suffix in suffixes:
            yield name, f.read_text(encoding="utf-8", errors="replace")


def _html_text(html):
    """The text a reader sees of an HTML fragment (tags dropped, entities decoded)."""
    import html as html_lib

    html = re.sub(r"(?is)<(script|style)\b.*?</\1>", " ", html)
    return html_lib.unescape(re.sub(r"<[^>]+>", " ", html))


def _output_text(output):
    if output.get("output_type") == "stream":
        return output.get("text", "")
    if output.get("output_type") == "error":
        return f"{output.get('ename', '')}: {output.get('evalue', '')}"
    data = output.get("data", {})
    for kind in ("text/plain", "text/markdown", "text/latex"):
        if kind in data:
            text = data[kind]
            return "".join(text) if isinstance(text, list) else text
    if "text/html" in data:
        html = data["text/html"]
        return _html_text("".join(html) if isinstance(html, list) else html)
    return ""


def _widget_texts(nb):
    """What the saved widget state shows: each widget's description with its value, labels."""
    state = nb.metadata.get("widgets", {}).get(
        "application/vnd.jupyter.widget-state+json", {}).get("state", {})
    for key, model in state.items():
        st = model.get("state", {})
        parts = [f"{st.get('description', '')} = {st['value']}" if "value" in st else "",
                 *(str(st[k]) for k in ("placeholder", "tooltip") if st.get(k))]
        text = " ; ".join(p for p in parts if p.strip(" ="))
        if text:
            yield key, _html_text(text)


def notebook_texts(nb: Any, name: str) -> Iterator[Passage]:
    """The passages of a notebook for :func:`find_answers`: every cell's source, every
    output a reader sees (streams, plain text, Markdown, HTML as text, errors) and the
    saved widget state (a slider's description and value), each marked with the notebook
    of ``name`` (``NN_….ipynb``); a table of results (a DataFrame) is searched for that
    notebook's exercises only.

    Examples
    --------
    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("print(2)")])
    >>> nb.cells[0].outputs = [nbformat.v4.new_output("stream", name="stdout", text="2\\n")]
    >>> [tuple(p) for p in notebook_texts(nb, "07_x.ipynb")]  # doctest: +NORMALIZE_WHITESPACE
    [('07_x.ipynb, cell 1', 'print(2)', '07', False),
     ('07_x.ipynb, output of cell 1', '2\\n', '07', False)]
    """
    m = _NOTEBOOK_FILE.match(Path(name).name)
    home = m.group(1) if m else None
    for index, cell in enumerate(nb.cells):
        yield Passage(f"{name}, cell {index + 1}", cell.source, home)
        for output in cell.get("outputs", []):
            text = _output_text(output)
            table = "<table" in str(output.get("data", {}).get("text/html", ""))
            if text:
                yield Passage(f"{name}, {'table in ' if table else ''}output of cell "
                              f"{index + 1}", text, home, table and home is not None)
    for key, text in _widget_texts(nb):
        yield Passage(f"{name}, widget {key[:8]}", text, home)


def docstring_texts(package: str = "frictionlib") -> Iterator[tuple[str, str]]:
    """``(where, text)`` of every docstring and signature a student can read with ``help()``:
    each module of ``package`` and each class, function, method and property defined in it,
    private ones included (the hand-out's wheel carries them all), for
    :func:`find_answers`.

    Examples
    --------
    >>> where = dict(docstring_texts())
    >>> "frictionlib.course.find_answers" in where
    True
    """
    import importlib
    import inspect
    import pkgutil

    root = importlib.import_module(package)
    names = [package] + [m.name for m in pkgutil.walk_packages(root.__path__, package + ".")]
    for name in names:
        module = importlib.import_module(name)
        yield name, inspect.getdoc(module) or ""
        for qual, obj in _members(module):
            try:
                sig = str(inspect.signature(obj)) if callable(obj) else ""
            except (TypeError, ValueError):
                sig = ""
            yield f"{name}.{qual}", f"{qual}{sig}\n{inspect.getdoc(obj) or ''}"


def _members(module):
    """(qualified name, object) of the classes and functions a module defines, and their
    methods and properties."""
    import inspect

    for name, obj in vars(module).items():
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            yield name, obj
            for attr, member in vars(obj).items():
                target = member.fget if isinstance(member, property) else member
                if isinstance(target, (staticmethod, classmethod)):
                    target = target.__func__
                if inspect.isfunction(target):
                    yield f"{name}.{attr}", target


def page_texts(folder: str | os.PathLike) -> Iterator[tuple[str, str]]:
    """``(page, text)`` of every HTML page under ``folder`` (e.g. the built API pages), as a
    reader sees it, for :func:`find_answers`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "p.html").write_text("<p>k = <b>777</b></p>")
    >>> [(w, " ".join(t.split())) for w, t in page_texts(d)]
    [('p.html', 'k = 777')]
    """
    root = Path(folder)
    for page in sorted(root.rglob("*.html")):
        yield str(page.relative_to(root)), _html_text(page.read_text(encoding="utf-8"))


def executed_notebook(path: str | os.PathLike, timeout: float = 600.0,
                      cwd: str | os.PathLike | None = None) -> Any:
    """A notebook executed top to bottom in a fresh kernel, with its outputs and widget
    state: what a student sees after *Run All* (for :func:`notebook_texts`).

    Runs with the caller's rights (the course's own notebooks, not submissions); a cell
    that raises stops it with nbclient's ``CellExecutionError``.

    Parameters
    ----------
    path : path
    timeout : float
        Seconds per cell.
    cwd : path, optional
        Working directory; default the notebook's folder.

    Examples
    --------
    >>> nb = executed_notebook("notebooks/00_start_here.ipynb")  # doctest: +SKIP
    >>> any(c.get("outputs") for c in nb.cells)  # doctest: +SKIP
    True
    """
    import nbformat
    from nbclient import NotebookClient

    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    cwd = str(cwd if cwd is not None else path.parent)
    client = NotebookClient(nb, timeout=int(timeout), kernel_name="python3",
                            resources={"metadata": {"path": cwd}}, store_widget_state=True)
    with client.setup_kernel(env=_kernel_env(), cwd=cwd, stderr=subprocess.DEVNULL):
        for index, cell in enumerate(nb.cells):
            client.execute_cell(cell, index)
    client.set_widgets_metadata()
    return nb


def scan_for_answers(path: str | os.PathLike, solutions: dict | None = None,
                     archives: bool = True) -> list[AnswerHit]:
    """:func:`find_answers` in the text files under ``path`` (:func:`file_texts`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.md").write_text("k = 123.4 N/m, id ab123.4, and 2 512 Hz")
    >>> [h.context for h in scan_for_answers(d, {"99": {"99.1": 123.4, "99.2": 2512.0}})]
    ['k = 123.4 N/m, id ab123.4, and 2 512 Hz', 'k = 123.4 N/m, id ab123.4, and 2 512 Hz']
    """
    return find_answers(file_texts(path, archives), solutions)


# --------------------------------------------------------------------------------------
# The hand-out
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class HandoutResult:
    """What :func:`handout` wrote.

    Attributes
    ----------
    folder, archive : Path
        The hand-out folder and its zip.
    notebooks : tuple of Path
        The notebooks written (outputs stripped).
    wheel : Path or None
        The library's wheel.
    answer_hits : tuple of AnswerHit
        The review: reference answers that what the students get states
        (:func:`review_leaks`), for the instructor.
    shipped : tuple of str
        The cached benchmark results shipped inside the wheel (file names).
    executed : bool
        Whether the review ran the notebooks (their outputs were read too).
    """

    folder: Path
    archive: Path
    notebooks: tuple
    wheel: Path | None
    answer_hits: tuple = field(default_factory=tuple)
    shipped: tuple = field(default_factory=tuple)
    executed: bool = False


def _environment_pins(root):
    """``{name: "name==version"}`` of every pin of ``environment.txt``, and the runtime ones."""
    pins, runtime, inside = {}, [], False
    for line in (root / "environment.txt").read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            inside = line.strip().lower().startswith("# runtime")
            continue
        pin = line.strip()
        if "==" in pin and not pin.startswith("-e"):
            pins[pin.split("==")[0].strip().lower()] = pin
            if inside:
                runtime.append(pin)
    return pins, runtime


def _requirements(root):
    """(with numba, without numba): the hand-out's two requirement lists, from the pins."""
    pins, runtime = _environment_pins(root)
    if "numba" not in pins:
        raise ValueError("environment.txt pins no numba: the hand-out's requirements.txt "
                         "installs the compiled engine from that pin")
    return runtime + [pins["numba"]], list(runtime)


def _installed_mb(names):
    """Megabytes the distributions ``names`` and everything they require take installed in
    this environment (what a fresh install of them costs on disk)."""
    from importlib import metadata

    seen, todo, total = set(), [n.lower() for n in names], 0
    while todo:
        name = re.split(r"[<>=!~;\[ ]", todo.pop())[0].strip().lower().replace("_", "-")
        if not name or name in seen:
            continue
        seen.add(name)
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            continue
        for f in dist.files or ():
            try:
                total += f.locate().stat().st_size
            except OSError:
                pass
        todo += [r for r in (dist.requires or ()) if "extra ==" not in r]
    return total / 1e6


def _valid_results():
    """The benchmark results cached for this code, and the default configuration's computed
    when absent: what notebook 09 reads (:data:`frictionlib.benchmark.SHIPPED_RESULTS`).

    Every ``benchmark-<key>.pkl`` of the user's cache whose key is that of its own
    configuration with this library's code is valid (so whatever configurations the
    instructor ran ship with it); :data:`frictionlib.benchmark.STANDARD`, the notebook's and
    the command line's default, is computed if it is missing (``python -m frictionlib
    benchmark --help`` says how long that took on the test machine).
    """
    from . import benchmark as bm

    folder = bm.cache_path(bm.STANDARD).parent
    valid = []
    for path in sorted(folder.glob("benchmark-*.pkl")) if folder.is_dir() else ():
        loaded = bm.load_result(path)
        if loaded is not None and path.name == bm.cache_path(loaded.config).name \
                and not loaded.interrupted:
            valid.append(path)
    standard = bm.cache_path(bm.STANDARD)
    if standard not in valid:
        bm.run(bm.STANDARD)  # computes and caches it
        if standard.is_file():
            valid.append(standard)
    return valid


def _build_wheel(root, out, results=()):
    """Build the library's wheel from a clean copy of its source, with ``results`` (cached
    benchmark results) in its ``data/results/``; return its path."""
    from . import benchmark as bm

    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "src"
        src.mkdir()
        for name in ("pyproject.toml", "README.md"):
            shutil.copy2(root / name, src / name)
        shutil.copytree(root / "frictionlib", src / "frictionlib",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        shipped = src / bm.SHIPPED_RESULTS.relative_to(bm.SHIPPED_RESULTS.parents[2])
        shipped.mkdir(parents=True, exist_ok=True)
        for path in results:
            shutil.copy2(path, shipped / Path(path).name)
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

**What it installs.** `requirements.txt` pins the notebooks' packages (NumPy, SciPy,
pandas, Matplotlib, ipywidgets, JupyterLab and what they need: about {base_mb:.0f} MB
installed) and numba, the compiler of the library's fast simulation engine (numba and
llvmlite: about {numba_mb:.0f} MB more). {compile_sentence}{fresh_sentence}

**If numba does not install** (no build of it for your computer or Python version), install
without it — every notebook still runs, on the library's plain Python simulation loop:

```bash
python -m pip install -r requirements-without-numba.txt {wheel_line}
```

{fallback_sentence}{results_sentence}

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


def _cost_sentences(shipped):
    """The README's sentences on what the two installs cost in time, from the measurements
    (:mod:`frictionlib.timings`; a sentence whose figures were not measured is left out)."""
    from . import timings

    known = timings.figures()

    def have(*keys):
        return all(k in known for k in keys)

    out = {"compile_sentence": "", "fresh_sentence": "", "fallback_sentence": "",
           "results_sentence": ""}
    if have("compile.single", "compile.batch"):
        out["compile_sentence"] = timings.measured(
            "The first simulation of a fresh install compiles the engine once (about "
            "{compile.single} and {compile.batch} on the course's 2-core test machine) and "
            "keeps the machine code for later sessions. ")
    if have("handout.install"):
        out["compile_sentence"] += timings.measured(
            "The install itself took {handout.install} there, from the package index. ")
    cpu = {kind: timings.measured(
        f"{{handout.{kind}.06.cpu}} and {{handout.{kind}.09.cpu}} of CPU time, the part "
        "that does not depend on what else the machine was doing")
           if have(f"handout.{kind}.06.cpu", f"handout.{kind}.09.cpu") else ""
           for kind in ("fresh", "fallback")}
    if have("handout.fresh.09", "handout.fresh.06"):
        out["fresh_sentence"] = timings.measured(
            "Measured on that machine right after such an install, with nothing cached: "
            "notebook 06 ran in {handout.fresh.06} and notebook 09 in {handout.fresh.09} "
            "(Run All") + (f"; {cpu['fresh']}" if cpu["fresh"] else "") + ")."
    if have("handout.fallback.06", "handout.fallback.09"):
        out["fallback_sentence"] = timings.measured(
            "It costs time: without numba notebook 06 took {handout.fallback.06} and notebook "
            "09 {handout.fallback.09} on the same machine") + (
                f" ({cpu['fallback']})" if cpu["fallback"] else "") + ". "
    if shipped:
        out["results_sentence"] = (
            "Notebook 09's benchmark results ship inside the library (computed by your "
            "instructor with the same code and settings), so its benchmark cell reads them "
            "instead of simulating about 3 000 runs; `cs.run_benchmark(cache=False)` in the "
            "notebook, or `python -m frictionlib benchmark --no-cache`, computes them afresh"
            + (timings.measured(" ({cli.benchmark.cold} with numba on the test machine).")
               if have("cli.benchmark.cold") else "."))
    return out


def review_leaks(folder: str | os.PathLike, solutions: dict | None = None,
                 execute: bool = False, timeout: float = 600.0,
                 executed: str | os.PathLike | None = None) -> list[AnswerHit]:
    """Reference answers a student can read: the hand-out's review, and the leak test's.

    Searches (:func:`find_answers`) the hand-out's files — its README, requirements and
    notebooks (sources; :func:`file_texts`, archives left out) —, every docstring and
    signature of the library a student gets (:func:`docstring_texts`), and with
    ``execute`` what the notebooks print when run: each is executed in a fresh kernel in a
    scratch folder (:func:`executed_notebook`), its outputs and widget state read
    (:func:`notebook_texts`).

    Parameters
    ----------
    folder : path
        A hand-out folder (with ``notebooks/``).
    solutions : dict, optional
        ``{notebook: {exercise: answer}}``; default :func:`load_solutions`.
    execute : bool
        Also run every notebook and read its outputs (minutes).
    timeout : float
        Seconds per cell when executing.
    executed : path, optional
        A folder holding every notebook of the hand-out already executed top to bottom
        (same file names, same cell sources: a test suite's own run of them). Their outputs
        are read instead of running the notebooks again; implies ``execute``.

    Returns
    -------
    list of AnswerHit

    Raises
    ------
    ValueError
        When ``executed`` lacks one of the hand-out's notebooks, or holds it with other cell
        sources (its outputs would not be what the hand-out prints).

    Examples
    --------
    >>> hits = review_leaks("lab-handout", execute=True)  # doctest: +SKIP
    >>> [(h.exercise, h.file) for h in hits]  # doctest: +SKIP
    []
    """
    solutions = load_solutions() if solutions is None else solutions
    folder = Path(folder)
    texts: list[tuple[str, str] | Passage] = (list(file_texts(folder, archives=False))
                                              + list(docstring_texts()))
    if execute or executed is not None:
        for path in sorted((folder / "notebooks").glob("*.ipynb")):
            if executed is not None:
                nb = _executed_copy_of(path, Path(executed))
            else:
                with tempfile.TemporaryDirectory() as scratch:
                    nb = executed_notebook(path, timeout=timeout, cwd=scratch)
            texts += [Passage(f"{p.where} (executed)", *p[1:])
                      for p in notebook_texts(nb, f"notebooks/{path.name}")]
    return find_answers(texts, solutions)


def _executed_copy_of(path: Path, executed: Path) -> Any:
    """The executed copy of hand-out notebook ``path`` in folder ``executed``, checked to run
    the same cells (ValueError otherwise)."""
    import nbformat

    copy_path = executed / path.name
    if not copy_path.is_file():
        raise ValueError(f"no executed copy of {path.name} in {executed}: every notebook of "
                         "the hand-out must have been run there")
    copy = nbformat.read(copy_path, as_version=4)
    if [c.source for c in copy.cells] != [c.source for c in
                                          nbformat.read(path, as_version=4).cells]:
        raise ValueError(f"{copy_path} was executed from other cells than the hand-out's "
                         f"{path.name}: its outputs are not what the hand-out prints")
    return copy


def _write_notebooks(notebooks, out):
    """Write every notebook of ``notebooks`` stripped into ``out/notebooks``; (paths, list)."""
    import nbformat

    sources = sorted(p for p in Path(notebooks).glob("*.ipynb"))
    if not sources:
        raise ValueError(f"no notebooks (*.ipynb) in {notebooks}")
    (out / "notebooks").mkdir(parents=True, exist_ok=True)
    written, listing = [], []
    for src in sources:
        nb = strip_notebook(nbformat.read(src, as_version=4))
        target = out / "notebooks" / src.name
        nbformat.write(nb, target)
        written.append(target)
        listing.append(f"- `notebooks/{src.name}` — {notebook_title(nb) or src.stem}")
    return written, listing


def handout(out: str | os.PathLike, notebooks: str | os.PathLike | None = None,
            repo: str | os.PathLike | None = None, wheel: bool = True, force: bool = False,
            results: bool = True, review: bool = False) -> HandoutResult:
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
    results : bool
        Ship the cached benchmark results in the wheel (:func:`_valid_results`; computes
        the default configuration's when it is not cached), so that notebook 09 reads them
        instead of computing them on the students' machines.
    review : bool
        Also run every notebook for the review of ``answer_hits`` (minutes); without it
        the review reads the notebooks' text, the README and the library's docstrings.

    Returns
    -------
    HandoutResult
        ``answer_hits`` lists every reference answer of ``solutions/`` that what the
        students get states (:func:`review_leaks`), for the instructor to fix.

    Examples
    --------
    >>> result = handout(tempfile.mkdtemp() + "/lab", wheel=False)  # doctest: +SKIP
    >>> [p.name for p in result.notebooks][:1]  # doctest: +SKIP
    ['00_start_here.ipynb']
    """
    repo = Path(repo) if repo is not None else _require_checkout("the hand-out")
    notebooks = Path(notebooks) if notebooks is not None else repo / "notebooks"
    if not any(notebooks.glob("*.ipynb")):
        raise ValueError(f"no notebooks (*.ipynb) in {notebooks}")
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not force:
            raise ValueError(f"{out} exists and is not empty; choose a new folder or use --force")
        shutil.rmtree(out)
    written, listing = _write_notebooks(notebooks, out)
    with_numba, without_numba = _requirements(repo)
    shipped = _valid_results() if (results and wheel) else []
    built = _build_wheel(repo, out, shipped) if wheel else None
    if built is not None:
        wheel_line, wheel_note = f"./{built.name}", (
            f"`{built.name}` is the library; `requirements.txt` pins what it needs.\n")
    else:
        wheel_line, wheel_note = "", (
            "Install the library `frictionlib` as your instructor tells you (it is not in "
            "this folder).\n")
    head = "# What the notebooks need (install with: python -m pip install -r {})\n"
    (out / "requirements.txt").write_text(head.format("requirements.txt")
                                          + "\n".join(with_numba) + "\n", encoding="utf-8")
    (out / "requirements-without-numba.txt").write_text(
        head.format("requirements-without-numba.txt") + "# The same without numba: the "
        "library's Python loop runs every simulation (slower; see README.md)\n"
        + "\n".join(without_numba) + "\n", encoding="utf-8")
    (out / "README.md").write_text(_STUDENT_README.format(
        wheel_line=wheel_line, wheel_note=wheel_note, notebook_list="\n".join(listing),
        base_mb=_installed_mb(without_numba), numba_mb=_installed_mb(with_numba)
        - _installed_mb(without_numba), **_cost_sentences(shipped)), encoding="utf-8")
    archive = out.parent / f"{out.name}.zip"
    if archive.exists():
        archive.unlink()
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(p for p in out.rglob("*") if p.is_file()):
            z.write(f, Path(out.name) / f.relative_to(out))
    hits: tuple[AnswerHit, ...] = ()
    if (repo / "solutions").is_dir():
        hits = tuple(review_leaks(out, load_solutions(repo / "solutions"), execute=review))
    return HandoutResult(out, archive, tuple(written), built, hits,
                         tuple(Path(p).name for p in shipped), review)


def configure_handout(parser: Any) -> None:
    """Options of ``python -m frictionlib handout`` (see :mod:`frictionlib.cli`)."""
    parser.add_argument("out", metavar="OUT", help="folder to write (and OUT.zip beside it)")
    parser.add_argument("--notebooks", metavar="DIR",
                        help="the course notebooks (default: notebooks/ of this checkout)")
    parser.add_argument("--no-wheel", action="store_true",
                        help="leave the library's wheel out (students install it otherwise)")
    parser.add_argument("--no-results", action="store_true",
                        help="do not ship the cached benchmark results in the wheel (notebook "
                             "09 then computes them on the students' machines)")
    parser.add_argument("--review", action="store_true",
                        help="also run every notebook and search its outputs for reference "
                             "answers (minutes; see docs/labs.md)")
    parser.add_argument("--force", action="store_true", help="replace an existing OUT")


def run_handout(args: Any) -> int:
    """Run ``handout`` with the parsed ``args``; print what was written; return 0."""
    result = handout(args.out, notebooks=args.notebooks, wheel=not args.no_wheel,
                     force=args.force, results=not args.no_results, review=args.review)
    print(f"Wrote {result.folder}/ and {result.archive}: {len(result.notebooks)} notebooks "
          f"(outputs stripped), README.md, requirements.txt (with numba), "
          f"requirements-without-numba.txt"
          + (f", {result.wheel.name}" if result.wheel else " (no wheel)")
          + (f" with {len(result.shipped)} cached benchmark result"
             f"{'s' if len(result.shipped) != 1 else ''}" if result.shipped else "") + ".")
    read = ("the notebooks run and their outputs" if result.executed else
            "the notebooks' text (--review also runs them and reads their outputs)")
    if result.answer_hits:
        print(f"\nReview: {len(result.answer_hits)} places state a number that an exercise "
              f"asks for (searched: {read}, the README and the library's docstrings):")
        for hit in result.answer_hits:
            print(f"  {hit.exercise} = {hit.text} in {hit.file}: …{hit.context}…")
    else:
        print(f"\nReview: no reference answer found in {read}, the README or the library's "
              "docstrings.")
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
        Seconds for the whole notebook, kernel start included (after an interrupt, reading
        the answers the kernel still holds adds to it).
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


def write_csv(rows: Sequence[GradeRow], path: str | os.PathLike[str]) -> None:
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


def gradescope_results(rows: Sequence[GradeRow],
                       execution_time: float | None = None) -> dict[str, Any]:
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
    tests: list[dict[str, Any]] = []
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
    result: dict[str, Any] = {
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
