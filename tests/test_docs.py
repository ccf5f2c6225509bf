"""The book (docs/): it builds with warnings as errors, every notebook page has its figures, the
API pages list every public name of frictionlib, and a browser shows the index and a figure.

The build is ``python -m sphinx -W -b html docs docs/_build/html`` (as documented in
docs/labs.md); notebooks are executed once and cached in docs/_build/.jupyter_cache, so a
rebuild takes ~20 s, a first build 2–3 minutes on a 2-core machine.
"""

import html.parser
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
HTML = DOCS / "_build" / "html"
ARTIFACTS = ROOT / "test-artifacts" / "book"
CHROMIUM = Path("/usr/bin/chromium")
sys.path.insert(0, str(DOCS / "_ext"))

import frictionlib_docs  # noqa: E402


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


@pytest.fixture(scope="session")
def book():
    """Build the book once per session (incremental: cached notebooks are not re-run)."""
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
                           "-q", str(DOCS), str(HTML)], capture_output=True, text=True,
                          cwd=ROOT, timeout=900)
    warnings = [line for line in done.stderr.splitlines()
                if "WARNING" in line and "IPKernelApp" not in line or "ERROR" in line]
    assert done.returncode == 0 and not warnings, "\n".join(warnings) or done.stderr[-3000:]
    return HTML


@pytest.mark.slow
def test_book_has_every_part(book):
    for page in ("index.html", "labs.html", "errata.html", "course.html", "api/index.html"):
        assert (book / page).is_file(), page
    index = (book / "index.html").read_text(encoding="utf-8")
    assert "What is here" in index  # the README, included
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert sorted(p.stem for p in (book / "notebooks").glob("*.html")) == notebooks


@pytest.mark.slow
def test_every_notebook_page_has_its_figures(book):
    from jupyter_cache import get_cache

    cache = get_cache(DOCS / "_build" / ".jupyter_cache")
    executed = {}
    for record in cache.list_cache_records():
        nb = cache.get_cache_bundle(record.pk).nb
        executed[Path(record.uri).stem] = sum(
            "image/png" in out.get("data", {}) for cell in nb.cells
            for out in cell.get("outputs", []))
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        page = _Page(book / "notebooks" / f"{path.stem}.html")
        figures = [src for src in page.images if "_images/" in src]
        assert figures, f"{path.name}: no figure on its page"
        # every image the executed notebook produced (plots, and each panel's figure at its
        # defaults, see docs/_ext/ipython_startup/) is on the page
        assert len(figures) == executed.get(path.stem), (path.name, len(figures), executed)
        for src in figures:
            image = (book / "notebooks" / src).resolve()
            assert image.is_file() and image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", src


@pytest.mark.slow
def test_api_pages_list_every_public_name(book):
    missing = []
    all_ids = set()
    pages = {}
    for name in frictionlib_docs.public_modules():
        page = book / "api" / f"{name}.html"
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
@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium (.ci/run installs it)")
def test_browser_shows_the_index_and_a_notebook_figure(book):
    from playwright.sync_api import sync_playwright

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    args = ["--no-sandbox", "--headless", "--disable-gpu", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=args)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto((book / "index.html").as_uri())
            assert "Friction Compensation Lab" in page.title()
            assert page.locator("nav a", has_text="API reference").count() >= 1
            page.screenshot(path=str(ARTIFACTS / "index.png"))
            page.goto((book / "notebooks" / "02_friction_phenomena.html").as_uri())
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
    for shot in ("index.png", "notebook_02.png"):
        assert (ARTIFACTS / shot).stat().st_size > 20_000  # a rendered page, not a blank one
