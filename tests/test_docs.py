"""The book (docs/): it builds with warnings as errors from the notebooks the suite executed,
writes only into its output folder, every notebook page has its figures, the API pages list
every public name and dump no internals, and Chromium with the network blocked shows the
pages with their math typeset and no console error.

The suite builds it as a person would (``python -m sphinx -W -b html docs OUT``), into a
temporary folder, with ``$FRICTIONLIB_BOOK_EXECUTED`` naming the notebooks this session's
nbmake items executed (``tests/conftest.py``): the :func:`book` fixture waits for those
executions (a lock per notebook; it runs any that no worker has started) and myst-nb executes
nothing, so each notebook runs once per session. Alone, ``python -m pytest tests/test_docs.py``
executes the ten notebooks itself first (about a minute on two idle cores).
"""

import html
import html.parser
import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
ARTIFACTS = ROOT / "test-artifacts" / "book"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--disable-quic"]
needs_chromium = pytest.mark.skipif(not CHROMIUM.exists(),
                                    reason="needs Debian's chromium (.ci/run installs it)")
sys.path.insert(0, str(DOCS / "_ext"))

import frictionlib_docs  # noqa: E402

#: What a page must never show (issue 29.2): a Python repr of a function or an object, or a
#: widget that a static page cannot run. "<function " with its space: a repr
#: (``<function <lambda>>``), not a placeholder such as numba's ``engine.<function>-<line>``.
INTERNALS = ("<function ", "<bound method", "object at 0x", "HBox(children", "VBox(children",
             "IntProgress(", "FloatProgress(")


def test_errata_page_is_generated_from_the_library_table():
    committed = (DOCS / "errata.md").read_text(encoding="utf-8")
    assert committed == frictionlib_docs.errata_markdown(), (
        "docs/errata.md is out of date: run `python docs/_ext/frictionlib_docs.py`")
    from frictionlib import errata

    for number in errata.ERRATA:
        assert f"| {number} |" in committed


def test_docstring_conventions_become_valid_rst():
    lines = ["|v| and ``|x|`` and :math:`|y|`", "(ii) glides: the damping", "    continues",
             "", ">>> print('|a|')", "|a|", "", "Literal::", "", "    a | b", "", "end |z|"]
    frictionlib_docs.plain_text_docstring(lines)
    assert lines[0] == "\\|v\\| and ``|x|`` and :math:`|y|`"
    assert lines[2] == "     continues"  # aligned with the item's text after "(ii) "
    assert lines[4:6] == [">>> print('|a|')", "|a|"] and lines[9] == "    a | b"
    assert lines[-1] == "end \\|z\\|"


# -- the static page's view of widgets and constants (no build needed) ---------------------------

def _state(**models):
    return {key: {"model_name": name, "state": values, **extra}
            for key, (name, values, extra) in models.items()}


def test_a_progress_bar_leaves_its_final_text():
    state = _state(box=("HBoxModel", {"children": ["IPY_MODEL_bar", "IPY_MODEL_label"]}, {}),
                   bar=("IntProgressModel", {"description": "rows", "value": 12, "max": 12}, {}),
                   label=("LabelModel", {"value": "12/12: E2 printed sign"}, {}))
    assert frictionlib_docs.static_widget("box", state) == {
        "text/plain": "12/12: E2 printed sign"}
    state["label"]["state"]["value"] = ""  # a sweep that never reported (its results cached)
    assert frictionlib_docs.static_widget("box", state) is None


def test_a_panel_shows_its_last_figure_and_controls_show_nothing():
    state = _state(
        panel=("VBoxModel", {"children": ["IPY_MODEL_slider", "IPY_MODEL_img", "IPY_MODEL_s"]},
               {}),
        slider=("FloatSliderModel", {"value": 1.0, "description": "k1"}, {}),
        img=("ImageModel", {"format": "png"},
             {"buffers": [{"path": ["value"], "encoding": "base64", "data": "iVBORw0K"}]}),
        s=("HTMLModel", {"value": "<b>stable</b>"}, {}),
        button=("ButtonModel", {"description": "run"}, {}))
    assert frictionlib_docs.static_widget("panel", state) == {"image/png": "iVBORw0K"}
    assert frictionlib_docs.static_widget("button", state) is None
    nb = {"metadata": {"widgets": {frictionlib_docs.WIDGET_STATE: {"state": state}}},
          "cells": [{"cell_type": "code", "source": "", "outputs": [
              {"output_type": "display_data", "data": {
                  "text/plain": "Button(description='run')",
                  frictionlib_docs.WIDGET_VIEW: {"model_id": "button"}}},
              {"output_type": "stream", "name": "stdout", "text": "kept\n"}]}]}
    frictionlib_docs.static_outputs(nb)
    assert nb["cells"][0]["outputs"] == [
        {"output_type": "stream", "name": "stdout", "text": "kept\n"}]
    assert "widgets" not in nb["metadata"]  # myst-nb would load the widget JavaScript for it


def test_constants_are_summarised_not_dumped():
    summary = frictionlib_docs.summarised_value({"a": lambda: 1, "b": 2})
    assert summary == "a ``dict`` of 2 entries, keys 'a', 'b'"
    assert frictionlib_docs.summarised_value((lambda: 1,) * 3) == "a ``tuple`` of 3 items " \
        "(function)"
    assert frictionlib_docs.summarised_value(object()) == "a ``object``"
    signature, _ = frictionlib_docs._clean_signature(
        None, "function", "f", None, {},
        "(run, measure=<function coal_metrics>, make=<function <lambda>>)", None)
    assert signature == "(run, measure=coal_metrics, make=a function)"


# -- the built book ------------------------------------------------------------------------------

class _Page(html.parser.HTMLParser):
    """Element ids and <img> sources of one HTML page."""

    def __init__(self, path):
        super().__init__()
        self.ids, self.images = set(), []
        self.feed(Path(path).read_text(encoding="utf-8"))

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "img":
            self.images.append(attrs.get("src", ""))


def _tree_status():
    """``git status`` of the repository, ignored files too, minus what other tests write.

    Left out: ``__pycache__`` (Python's bytecode, written by any import of the library) and
    the output folders of other tests that may run on the other worker meanwhile
    (``test-artifacts/``, ``.hypothesis/``).
    """
    done = subprocess.run(["git", "status", "--porcelain", "--ignored"], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    skip = ("test-artifacts/", ".hypothesis/")
    return sorted(line for line in done.stdout.splitlines()
                  if "__pycache__" not in line and not line[3:].startswith(skip))


@pytest.fixture(scope="session")
def book(tmp_path_factory, executed_notebooks):
    """Build the book once per session from this session's executed notebooks.

    Returns ``(html folder, git status before, git status after)``.
    """
    executed = executed_notebooks()
    out = tmp_path_factory.mktemp("book") / "html"
    before = _tree_status() if (ROOT / ".git").exists() else None
    env = dict(os.environ, **{frictionlib_docs.EXECUTED_ENV: str(executed)})
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
                           "-q", str(DOCS), str(out)], capture_output=True, text=True,
                          cwd=ROOT, timeout=900, env=env)
    after = _tree_status() if before is not None else None
    warnings = [line for line in done.stderr.splitlines() if "WARNING" in line or "ERROR" in line]
    assert done.returncode == 0 and not warnings, "\n".join(warnings) or done.stderr[-3000:]
    return out, before, after


@pytest.mark.slow
def test_book_has_every_part(book):
    html_dir = book[0]
    for page in ("index.html", "labs.html", "errata.html", "course.html", "api/index.html"):
        assert (html_dir / page).is_file(), page
    index = (html_dir / "index.html").read_text(encoding="utf-8")
    assert "What is here" in index  # the README, included
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert sorted(p.stem for p in (html_dir / "notebooks").glob("*.html")) == notebooks
    # MathJax is part of the build, not a CDN's
    assert (html_dir / "_static" / "mathjax" / "tex-mml-chtml.js").is_file()
    page = (html_dir / "notebooks" / "06_pd_and_coal.html").read_text(encoding="utf-8")
    assert "_static/mathjax/tex-mml-chtml.js" in page
    assert not re.findall(r"<script[^>]+src=\"https?://", page), "a script from the network"


@pytest.mark.slow
def test_the_build_writes_only_into_its_output_folder(book):
    html_dir, before, after = book
    # nothing beside the output folder (myst-nb's jupyter_execute/ used to land there)
    assert sorted(p.name for p in html_dir.parent.iterdir()) == ["html"]
    if before is None:
        pytest.skip("not a git checkout")
    assert after == before, ("the build changed the source tree:\n"
                             + "\n".join(sorted(set(after) ^ set(before))))


@pytest.mark.slow
def test_every_notebook_page_has_its_figures(book, executed_notebooks):
    import nbformat

    html_dir, folder = book[0], executed_notebooks()
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = frictionlib_docs.static_outputs(nbformat.read(folder / path.name, as_version=4))
        produced = sum("image/png" in out.get("data", {}) for cell in nb.cells
                       for out in cell.get("outputs", []))
        page = _Page(html_dir / "notebooks" / f"{path.stem}.html")
        figures = [src for src in page.images if "_images/" in src]
        assert figures, f"{path.name}: no figure on its page"
        # every image the executed notebook produced (plots, and each panel's last figure) is
        # on the page
        assert len(figures) == produced, (path.name, len(figures), produced)
        for src in figures:
            image = (html_dir / "notebooks" / src).resolve()
            assert image.is_file() and image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", src


@pytest.mark.slow
def test_api_pages_list_every_public_name(book):
    html_dir = book[0]
    missing = []
    all_ids = set()
    pages = {}
    for name in frictionlib_docs.public_modules():
        page = html_dir / "api" / f"{name}.html"
        assert page.is_file(), f"no API page for {name}"
        pages[name] = _Page(page)
        all_ids |= pages[name].ids
    for name, page in pages.items():
        module = importlib.import_module(name)
        own, reexported = frictionlib_docs.split_all(module)
        for attr in own or []:
            if f"{name}.{attr}" not in page.ids:
                missing.append(f"{name}.{attr}")
        for short, target in reexported:
            if target not in all_ids:
                missing.append(f"{name}.{short} (→ {target})")
    assert not missing, f"not in the API reference: {missing}"


@pytest.mark.slow
def test_no_page_shows_internals(book):
    html_dir = book[0]
    found = []
    for page in sorted(html_dir.rglob("*.html")):
        # an author's `literal` in prose (the guide names `VBox(children=…)` as a symptom) is
        # not an output; outputs and signatures are <pre> and <span>s, read in full
        source = re.sub(r'<code class="docutils literal[^"]*">.*?</code>', "",
                        page.read_text(encoding="utf-8"), flags=re.S)
        text = html.unescape(re.sub(r"<[^>]+>", "", source))
        for pattern in INTERNALS:
            for m in re.finditer(re.escape(pattern), text):
                context = text[max(0, m.start() - 60):m.end() + 40]
                found.append(f"{page.relative_to(html_dir)}: …{context}…")
    assert not found, "pages that show a repr or a widget:\n" + "\n".join(found[:20])
    exercises = (html_dir / "api" / "frictionlib.exercises.html").read_text(encoding="utf-8")
    assert "entries, keys" in exercises  # NOTEBOOKS, summarised


def _offline_page(browser, log):
    """A page whose every request off the built files is refused and logged, with its console
    errors and uncaught exceptions logged too."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})

    def route(r):
        if r.request.url.startswith("file://"):
            r.continue_()
        else:
            log.append(f"network request: {r.request.url}")
            r.abort()

    page.route("**/*", route)
    page.on("console", lambda m: m.type == "error" and log.append(f"console: {m.text}"))
    page.on("pageerror", lambda e: log.append(f"page error: {e}"))
    return page


@pytest.mark.slow
@needs_chromium
def test_pages_typeset_their_math_offline(book):
    from playwright.sync_api import sync_playwright

    html_dir = book[0]
    pages = ["index.html", "labs.html", "errata.html", "api/index.html",
             "api/frictionlib.friction.html",
             *(f"notebooks/{p.stem}.html" for p in sorted((ROOT / "notebooks").glob("*.ipynb")))]
    typeset, log = {}, []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            page = _offline_page(browser, log)
            for name in pages:
                page.goto((html_dir / name).as_uri())
                page.wait_for_load_state("load")
                # MathJax's own promise: resolved once every formula of the page is typeset
                counts = page.evaluate("""async () => {
                    const math = document.querySelectorAll('span.math, div.math');
                    if (math.length && window.MathJax && MathJax.startup)
                        await MathJax.startup.promise;
                    const raw = [...math].filter(e => !e.querySelector('mjx-container'));
                    return [math.length, raw.map(e => e.textContent.slice(0, 60))];
                }""")
                typeset[name] = counts
        finally:
            browser.close()
    assert not log, "offline, the pages asked for or reported:\n" + "\n".join(log[:20])
    raw = {name: c[1] for name, c in typeset.items() if c[1]}
    assert not raw, f"formulas left raw: {raw}"
    # the pages with formulas were checked (06 has about a hundred)
    assert typeset["notebooks/06_pd_and_coal.html"][0] > 50, typeset
    assert sum(c[0] for c in typeset.values()) > 200, typeset


@pytest.mark.slow
@needs_chromium
def test_browser_shows_the_index_and_a_notebook_figure(book):
    from playwright.sync_api import sync_playwright

    html_dir = book[0]
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    log = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            page = _offline_page(browser, log)
            page.goto((html_dir / "index.html").as_uri())
            assert "Friction Compensation Lab" in page.title()
            assert page.locator("nav a", has_text="API reference").count() >= 1
            page.screenshot(path=str(ARTIFACTS / "index.png"))
            page.goto((html_dir / "notebooks" / "02_friction_phenomena.html").as_uri())
            figure = page.locator("img[src*='_images/']").nth(1)
            figure.scroll_into_view_if_needed()
            page.wait_for_function("img => img.complete && img.naturalWidth > 0",
                                   arg=figure.element_handle(), timeout=10_000)
            box = figure.bounding_box()
            assert box and box["width"] > 300 and box["height"] > 150
            assert 0 <= box["y"] and box["y"] + box["height"] <= 900  # in the screenshot
            page.screenshot(path=str(ARTIFACTS / "notebook_02.png"))
        finally:
            browser.close()
    assert not log, log
    for shot in ("index.png", "notebook_02.png"):
        assert (ARTIFACTS / shot).stat().st_size > 20_000  # a rendered page, not a blank one
