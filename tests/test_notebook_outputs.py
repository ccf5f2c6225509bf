"""What a student sees: no raw nan / inf / True / False, and no ``Out[n]`` under an exercise.

Every notebook of ``notebooks/`` is executed **once per session** and the outputs of that run
are checked: stream text, ``text/html`` (tags removed) or else ``text/plain`` of every
displayed value, and the status lines and labels of the widgets (the widget state the run
stores). A standalone ``nan``, ``NaN``, ``inf``, ``True``, ``False`` (``frictionlib.text.
sentinels``; code in backticks or ``<code>`` is not prose) fails the test with the cell and
the line; so does an ``execute_result`` of an exercise cell (one that calls ``check(``).

One execution, shared with nbmake. ``python -m pytest`` collects ``tests/`` before
``notebooks/``, so this module is imported before any notebook runs; importing it wraps
``nbmake.nb_run.NotebookRun.execute`` so that whichever asks first — a test here or nbmake's
item for the notebook — executes it (nbmake's own ``NotebookRun``: same kernel, timeout and
working directory) and the other reuses the result. The whole suite therefore runs each
notebook once, as before; the checks cost a scan of the outputs (milliseconds), and the
executed notebooks stay in memory until the session ends (≈ 1 MB each, mostly PNGs). Run
alone, ``python -m pytest tests/test_notebook_outputs.py`` executes every notebook once
(minutes); ``-k 06_`` picks one. ``python -m pytest notebooks/x.ipynb`` alone does not import
this module, so it runs nbmake without these checks.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from frictionlib.text import sentinels

nb_run = pytest.importorskip("nbmake.nb_run")

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
#: The nbmake timeout per cell when the nbmake plugin is not active [s] (pyproject: 120).
DEFAULT_TIMEOUT = 120
#: Widget models whose value a person reads as text.
TEXT_WIDGETS = ("HTMLModel", "HTMLMathModel", "LabelModel")
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"

_RESULTS = {}   # resolved notebook path → nbmake NotebookResult of this session's run
_original_execute = nb_run.NotebookRun.execute


def _shared_execute(self):
    """nbmake's execute, at most once per notebook and session (see the module docstring)."""
    if self.find_import_errors:          # a different kind of run: not shared
        return _original_execute(self)
    key = Path(self.filename).resolve()
    if key not in _RESULTS:
        _RESULTS[key] = _original_execute(self)
    return _RESULTS[key]


if getattr(nb_run.NotebookRun.execute, "__name__", "") != "_shared_execute":
    nb_run.NotebookRun.execute = _shared_execute


@pytest.fixture(scope="session")
def executed(request):
    """``executed(path)`` → the notebook as this session's run left it (nbformat node)."""
    def get(path):
        opt = request.config.getoption
        run = nb_run.NotebookRun(Path(path), opt("nbmake_timeout", default=None) or
                                 DEFAULT_TIMEOUT, kernel=opt("nbmake_kernel", default=None))
        result = run.execute()
        if result.error is not None:
            pytest.fail(f"{Path(path).name} did not run to the end: {result.error.summary} "
                        f"(cell {result.error.failing_cell_index}; its nbmake item has the "
                        f"traceback)", pytrace=False)
        return result.nb
    return get


def _first_line(cell):
    source = "".join(cell.get("source", ""))
    return source.strip().splitlines()[0][:70] if source.strip() else "(empty)"


def _texts(output):
    """(what, text, is_html) of one output, as a person sees it in JupyterLab."""
    kind = output.get("output_type")
    if kind == "stream":
        yield output.get("name", "stream"), "".join(output.get("text", "")), False
    elif kind in ("execute_result", "display_data"):
        data = output.get("data", {})
        if WIDGET_VIEW in data:      # the widget is shown, not its repr; its state is checked
            return
        if "text/html" in data:
            yield "text/html", "".join(data["text/html"]), True
        elif "text/markdown" in data:
            yield "text/markdown", "".join(data["text/markdown"]), False
        elif "text/plain" in data:
            yield "text/plain", "".join(data["text/plain"]), False


def output_problems(nb):
    """Every raw sentinel a reader meets in an executed notebook, as sentences for a report.

    Returns
    -------
    list of str
        "cell 12 (`print(...)`), stdout: rise time nan s → ['nan']", …
    """
    problems = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        for output in cell.get("outputs", []):
            for what, body, html in _texts(output):
                for line in (body.splitlines() if not html else [body]):
                    found = sentinels(line, html=html)
                    if found:
                        shown = line.strip() if not html else "(HTML table or text)"
                        problems.append(f"cell {i} (`{_first_line(cell)}`), {what}: "
                                        f"{shown[:160]} → {found}")
    state = nb.get("metadata", {}).get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    for model in state.values():
        if model.get("model_name") in TEXT_WIDGETS:
            value = str(model.get("state", {}).get("value", ""))
            found = sentinels(value, html=True)
            if found:
                problems.append(f"widget {model['model_name']}: {value[:200]} → {found}")
        description = model.get("state", {}).get("description")
        if description and sentinels(str(description), html=True):
            problems.append(f"widget label: {description} → {sentinels(description, html=True)}")
    return problems


def exercise_outs(nb):
    """Exercise cells (they call ``check(``) that show an ``Out[n]`` value."""
    return [f"cell {i} (`{_first_line(cell)}`)"
            for i, cell in enumerate(nb.get("cells", []))
            if cell.get("cell_type") == "code" and "check(" in "".join(cell.get("source", ""))
            and any(o.get("output_type") == "execute_result" for o in cell.get("outputs", []))]


#: Notebooks whose owners have yet to reword what this test found (strict: once fixed, the
#: entry must go). Empty: every notebook reads as sentences.
PENDING = {}


def _with_pending(paths):
    return [pytest.param(p, marks=pytest.mark.xfail(strict=True, reason=PENDING[p.stem]))
            if p.stem in PENDING else p for p in paths]


@pytest.mark.parametrize("path", _with_pending(NOTEBOOKS), ids=[p.stem for p in NOTEBOOKS])
def test_no_raw_nan_inf_or_booleans_in_what_a_student_reads(path, executed):
    problems = output_problems(executed(path))
    assert not problems, (f"{path.name} shows raw values to the reader (use frictionlib.text: "
                          f"fmt_quantity, verdict_word, spread_text, frame_text):\n  "
                          + "\n  ".join(problems))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_exercise_cells_show_no_out_value(path, executed):
    outs = exercise_outs(executed(path))
    assert not outs, f"{path.name}: exercise cells with an Out[n] value: {outs}"


# -- the checks themselves, on small made-up notebooks (no kernel) -------------------------------

def _nb(cells, widgets=None):
    nb = {"cells": cells, "metadata": {}}
    if widgets:
        nb["metadata"]["widgets"] = {WIDGET_STATE: {"state": widgets}}
    return json.loads(json.dumps(nb))


def _code(source, *outputs):
    return {"cell_type": "code", "source": source, "outputs": list(outputs)}


def test_the_check_finds_what_a_reader_would_see():
    nb = _nb([
        _code("print(x)", {"output_type": "stream", "name": "stdout",
                           "text": "rise time nan s\nall good\n"}),
        _code("table", {"output_type": "execute_result", "data": {
            "text/html": "<table><td>inf [inf–inf]</td><td>True</td></table>",
            "text/plain": "inf True"}}),
        _code("box", {"output_type": "execute_result", "data": {
            WIDGET_VIEW: {}, "text/plain": "VBox(children=(FloatSlider(value=1.0, "
                                           "continuous_update=False)))"}}),
        {"cell_type": "markdown", "source": "nan in prose is the author's, not an output"},
    ], widgets={"a": {"model_name": "HTMLModel", "state": {"value": "SPR: <b>True</b>"}},
                "b": {"model_name": "FloatSliderModel", "state": {"value": 1.0}}})
    problems = output_problems(nb)
    assert len(problems) == 3
    assert "cell 0" in problems[0] and "['nan']" in problems[0]
    assert "cell 1" in problems[1] and "['inf', 'inf', 'inf', 'True']" in problems[1]
    assert problems[2].startswith("widget HTMLModel") and "['True']" in problems[2]


def test_the_check_passes_sentences():
    nb = _nb([_code("print(x)", {"output_type": "stream", "name": "stdout",
                                 "text": "rise time never reached (within 5 s); agrees\n"}),
              _code("df", {"output_type": "display_data",
                           "data": {"text/html": "<td>—</td><td>no limit cycle</td>"}})],
             widgets={"a": {"model_name": "LabelModel", "state": {"value": "SPR: yes"}}})
    assert output_problems(nb) == []


def test_exercise_cells_with_an_out_value_are_found():
    out = {"output_type": "execute_result", "data": {"text/plain": "False"}}
    printed = {"output_type": "stream", "name": "stdout", "text": "✗ 06.1: no answer yet\n"}
    nb = _nb([_code('answer = None\ncheck("06.1", answer)', out),
              _code('answer = None\ncheck("06.2", answer)', printed),
              _code("1 + 1", out)])
    assert exercise_outs(nb) == ['cell 0 (`answer = None`)']


def test_nbmake_reuses_this_sessions_run():
    assert nb_run.NotebookRun.execute is _shared_execute


def test_notebook_00_installs_as_the_readme_says():
    # Issue 12.3: 00 said `pip install -e .` while the README's set-up installs environment.txt.
    readme = (NOTEBOOK_DIR.parent / "README.md").read_text(encoding="utf-8")
    setup = next(line.split("#")[0].strip() for line in readme.splitlines()
                 if "pip install" in line and "environment.txt" in line)
    start = json.loads((NOTEBOOK_DIR / "00_start_here.ipynb").read_text(encoding="utf-8"))
    prose = "".join("".join(c["source"]) for c in start["cells"] if c["cell_type"] == "markdown")
    assert f"`{setup}`" in prose, f"notebook 00 should tell the README's set-up: {setup}"
    assert "pip install -e ." not in prose
