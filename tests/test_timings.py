"""One source for every quoted run time (issue 27.4): the README, the guide, the book's pages,
the notebooks, ``--help`` and the students' hand-out quote times only from ``benchmarks/*.json``
(through ``benchmarks/quotes.py`` and :mod:`frictionlib.timings`), and a time written by hand
fails here."""

import ast
import importlib.util
import json
import math
import re
import sys
from pathlib import Path

import pytest

from frictionlib import cli, course, timings

ROOT = Path(__file__).resolve().parent.parent


def _load_quotes():
    spec = importlib.util.spec_from_file_location("_quotes", ROOT / "benchmarks" / "quotes.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


quotes = _load_quotes()


def _texts():
    """``{name: text}`` of every text that may quote run times (Markdown cells of notebooks)."""
    out = {rel: (ROOT / rel).read_text(encoding="utf-8") for rel in quotes.TEXTS
           if (ROOT / rel).is_file()}
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        out[path.name] = quotes.notebook_markdown(path)
    return out


def _keys(template):
    return re.findall(r"\{([\w.]+)\}", template)


# -- the search for hand-written times -----------------------------------------------------------

@pytest.mark.parametrize("text", [
    "The first run takes about 24 s on an idle machine.",
    "Run All takes under a minute on a 2-core machine.",
    "`python -m pytest` ran in 8 min 25 s.",
    "A first build takes about 3 minutes when nothing is cached.",
    "The benchmark: ≈ 30 s, --quick ≈ 7 CPU-s.",
    "The suite took about 2½ minutes.",
    "Grading a notebook-00 submission takes 4–9 s.",
    "later runs of the notebook take a few seconds",
    # a quote's mark does not cover text beside it
    "The hand-out took <!--t:cli.handout-->5 s<!--/t--> to build, the install 40 s.",
])
def test_the_search_finds_a_hand_written_run_time(text):
    assert quotes.hand_written(text), text


@pytest.mark.parametrize("text", [
    "The hand-out took <!--t:cli.handout-->5 s<!--/t--> to build.",
    "<!-- quote:performance -->\n| single run takes | 0.267 s |\n<!-- /quote:performance -->",
    "<!-- latency:begin -->\nrelease → figure 54 ms, the panel computes 23 ms\n"
    "<!-- latency:end -->",
    # times of the simulated world, and settings of the code, are not run times
    "A 10 s run at 5 kHz on the compiled engine, runs of 3 s each.",
    "The map computes the mean error over the last second of 5 s.",
    "CPU time (twice the time limit plus 30 s); the grader kills it 60 s after the time limit.",
    "grading takes at most --timeout, default 120 s, within nbmake's time limit of 120 s",
    "Notebook 03 is about friction; it has no duration.",
])
def test_the_search_leaves_quotes_simulated_times_and_settings_alone(text):
    assert quotes.hand_written(text) == []


def _readable(doc):
    """A docstring as its reader sees it: its doctest examples left out (their output is what
    the code printed, checked by the doctests), each paragraph's lines joined."""
    paragraphs, lines, in_example, indent = [], [], False, 0
    for line in doc.splitlines():
        stripped = line.strip()
        in_example = stripped.startswith((">>>", "...")) or (in_example and bool(stripped))
        # a blank line, a numpydoc underline or an entry ("name : type" after an indented
        # description) ends a paragraph
        new_indent = len(line) - len(line.lstrip())
        if not stripped or set(stripped) <= set("-=") or (new_indent == 0 < indent):
            paragraphs.append(" ".join(lines))
            lines = []
        if stripped and not in_example and not set(stripped) <= set("-="):
            lines.append(stripped)
        indent = new_indent if stripped else indent
    paragraphs.append(" ".join(lines))
    return "\n\n".join(p for p in paragraphs if p)


def library_docstrings(package=ROOT / "frictionlib"):
    """``{"module:qualname": text}`` of the docstrings a user of the library reads: each public
    module's own and those of its public classes, functions and methods (read with ``ast``, so
    nothing is imported; private modules and names are left out)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts):
            continue
        todo = [(ast.parse(path.read_text(encoding="utf-8")), "")]
        while todo:
            node, prefix = todo.pop()
            doc = ast.get_docstring(node, clean=True)
            if doc:
                out[f"{'.'.join(parts)}:{prefix or '(module)'}"] = _readable(doc)
            todo += [(child, f"{prefix}.{child.name}" if prefix else child.name)
                     for child in node.body
                     if isinstance(child, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                     and not child.name.startswith("_")]
    return out


@pytest.mark.parametrize("doc, hand_written", [
    ("A fit takes about 1.5 min of CPU, so its result is kept.", True),
    ("Redrawing the figure\n    takes ~0.2 s, so the slider acts on release.", True),
    # what ran: a doctest's output, and a setting named by its constant
    ("Limits.\n\n>>> print(Limits().describe(120))\n270 CPU-s of CPU time", False),
    ("Ctrl-C lands between the kernel's chunks (:data:`CHUNK_SECONDS` of wall time each).",
     False),
])
def test_the_docstring_search_finds_hand_written_run_times_only(tmp_path, doc, hand_written):
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text(f"def f():\n    {doc!r}\n", encoding="utf-8")
    (package / "_private.py").write_text('"""It takes about 3 min to build."""\n',
                                         encoding="utf-8")
    docs = library_docstrings(package)
    assert list(docs) == ["pkg:f"]
    assert bool(quotes.hand_written(docs["pkg:f"])) == hand_written


#: Durations in docstrings that the search takes for run times but are times of the simulated
#: world, each with the sentence that says so (an entry whose duration is gone fails below).
SIMULATED_TIMES = {
    # the record's input: a ramp and two glides that last 3.2 s of simulated time
    "frictionlib.identification.coverage:mismatch_records": "3.2 s",
}


def test_no_hand_written_run_time_in_the_library_docstrings():
    docs = library_docstrings()
    assert "frictionlib.simulation.run:simulate" in docs  # the walk reaches the API
    found = {name: hits for name, text in docs.items() if (hits := quotes.hand_written(text))}
    for name, duration in SIMULATED_TIMES.items():
        assert duration in [d for d, _ in found.pop(name, [])], (
            f"{name} no longer says {duration!r}: remove it from SIMULATED_TIMES")
    assert not found, ("run times written by hand in docstrings (say the work done, or point at "
                       f"the measured figure in benchmarks/*.json): {found}")


def test_no_hand_written_run_time_in_the_texts():
    found = {name: hits for name, text in _texts().items()
             if (hits := quotes.hand_written(text))}
    assert not found, ("run times written by hand (quote them from benchmarks/*.json as "
                       f"<!--t:KEY-->…<!--/t-->, see benchmarks/quotes.py): {found}")


def test_help_quotes_only_measured_times():
    for name, cmd in cli.COMMANDS.items():
        # the template itself has no number of time; each {key} is a measured figure
        assert quotes.hand_written(cmd.timing + " (run time)") == [], name
        assert _keys(cmd.timing), f"{name}: --help gives no measured run time"
        for key in _keys(cmd.timing):
            assert key in quotes.QUOTES, f"{name}: {key!r} is not a quote of benchmarks/quotes.py"
    # wrapped to at most 100 columns: compared with its line breaks as spaces
    text = " ".join(cli.build_parser().format_help().split())
    for cmd in cli.COMMANDS.values():
        for key in _keys(cmd.timing):
            assert timings.quote(key) in text, key
    assert "not measured" not in text


def test_the_handout_readme_quotes_only_measured_times():
    assert quotes.hand_written(course._STUDENT_README) == []
    sentences = " ".join(course._cost_sentences(shipped=True).values())
    assert quotes._DURATION.search(sentences), "the hand-out's README states no measured cost"
    rest = sentences
    for text in sorted({v["text"] for v in timings.figures().values()}, key=len, reverse=True):
        rest = rest.replace(text, "#")
    left = [m.group() for m in quotes._DURATION.finditer(rest)]
    assert not left, (f"durations that are no measured figure: {left}", sentences)
    for key in ("compile.single", "handout.fresh.09", "handout.fallback.09",
                "cli.benchmark.cold"):
        assert timings.quote(key) in sentences, key


# -- the quotes agree with the measurements ------------------------------------------------

def test_every_quote_agrees_with_its_measurement():
    stale = [str(p.relative_to(ROOT)) for p in quotes.changes()]
    assert not stale, (f"{stale} differ from benchmarks/*.json: run "
                       "`python benchmarks/quotes.py --write`")


def test_the_timings_file_is_what_the_json_gives():
    data = json.loads(timings.DATA.read_text(encoding="utf-8"))
    figures = quotes.figures()
    for key, (value, q) in figures.items():
        assert data[key]["text"] == q.text(value), key
        assert data[key]["source"] == f"benchmarks/{q.source}"
        if isinstance(value, float):
            # timings.json rounds to 4 decimals: within 5e-5 s of the benchmark's figure
            assert math.isclose(data[key]["value"], value, abs_tol=5e-5), key
    # every key a text names is measured (an unknown key stops the rewrite)
    for name, text in _texts().items():
        for key in quotes.INLINE.findall(text):
            assert key[0] in figures, (name, key[0])


def test_an_unknown_quote_or_block_is_refused():
    with pytest.raises(ValueError, match="'no.such.key' has no measurement"):
        quotes.rewrite("took <!--t:no.such.key-->3 s<!--/t-->")
    with pytest.raises(ValueError, match="block 'nothing' is not one of"):
        quotes.rewrite("<!-- quote:nothing -->\nx\n<!-- /quote:nothing -->")


def test_rewrite_replaces_a_stale_quote_by_the_measurement():
    key = "nb09.warm"
    fresh = quotes.rewrite(f"later runs took <!--t:{key}-->1 h<!--/t-->.")
    assert fresh == f"later runs took <!--t:{key}-->{timings.quote(key)}<!--/t-->."
    assert timings.quote(key) != "1 h"


# -- frictionlib.timings -------------------------------------------------------------------

def test_duration_text():
    assert [timings.duration_text(s) for s in (0, 0.0996, 0.1, 9.94, 9.96, 59.6, 99.4, 99.6,
                                               3599, 3600)] == [
        "0 ms", "100 ms", "0.1 s", "9.9 s", "10 s", "60 s", "99 s", "1 min 40 s",
        "59 min 59 s", "1 h"]
    for bad in (-1.0, math.nan, math.inf, "3 s", None):
        with pytest.raises(ValueError, match="not a duration"):
            timings.duration_text(bad)


def test_quote_and_measured():
    key = next(iter(timings.figures()))
    assert timings.quote(key) == timings.figures()[key]["text"]
    assert timings.measured("took {" + key + "} ({{sic}})") == (
        f"took {timings.quote(key)} ({{sic}})")
    with pytest.raises(ValueError, match="no measured time 'x.y'"):
        timings.quote("x.y")
