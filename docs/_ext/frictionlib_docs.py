"""The book's machinery: pages generated from the library, the notebooks as a static page shows
them, MathJax served from the build, and nothing written outside the output folder.

- **Errata.** ``docs/errata.md`` is committed; :func:`errata_markdown` renders it from
  :mod:`frictionlib.errata` and ``tests/test_docs.py`` checks that the two agree. Run
  ``python docs/_ext/frictionlib_docs.py`` to rewrite it after a change of the table (a build
  never writes it).
- **API reference.** One page per public module and an index, written at each build into the
  build's doctree folder (``<output>/.doctrees/generated/api/``) and read from there as the
  documents ``api/…`` (:func:`write_api_pages`); constants are summarised (type, size, keys),
  never dumped.
- **Notebooks.** The book is built from executed copies with myst-nb's execution off: the
  folder ``$FRICTIONLIB_BOOK_EXECUTED`` names (the suite's copies, each executed once by
  nbmake, see ``tests/conftest.py``), or else the notebooks executed here into
  ``<output>/.doctrees/executed/`` (again only when a notebook's source changed).
  :func:`static_outputs` replaces each widget by its final state (a panel's figure, a progress
  bar's last text) so that a page shows no widget repr.
- **MathJax** 3.2.2 from the npm registry (``npm pack``, its sha512 checked against
  :data:`MATHJAX_INTEGRITY`), kept in ``~/.cache/frictionlib/`` (``$XDG_CACHE_HOME``) and copied
  into ``_static/mathjax/`` of each build, so that a built page loads nothing from the network.
  ``$FRICTIONLIB_MATHJAX_DIR`` may name a folder holding MathJax's ``es5`` files instead.

``docs/conf.py`` loads this module as a Sphinx extension (:func:`setup`).
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import html
import importlib
import inspect
import json
import os
import pkgutil
import re
import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent

#: Modules left out of the API reference (a script entry point, nothing to document).
SKIP = {"frictionlib.__main__"}
#: Environment variable: a folder of executed notebooks (``NN_name.ipynb``) to build from.
EXECUTED_ENV = "FRICTIONLIB_BOOK_EXECUTED"
#: Environment variable: a folder holding MathJax's ``es5`` files (``tex-mml-chtml.js`` …).
MATHJAX_ENV = "FRICTIONLIB_MATHJAX_DIR"
MATHJAX_VERSION = "3.2.2"
#: The npm registry's ``dist.integrity`` of ``mathjax@3.2.2`` (``npm view mathjax@3.2.2``).
MATHJAX_INTEGRITY = ("sha512-Bt+SSVU8eBG27zChVewOicYs7Xsdt40qm4+UpHyX7k0/O9NliPc+x77k1/FEsPsjK"
                     "PZGJvtRZM1vO+geW0OhGw==")
#: The parts of MathJax's ``es5`` folder the book loads: the combined TeX component, the TeX
#: extensions it loads on demand, the CommonHTML fonts, and the menu with its accessibility
#: and speech modules (loaded only when a reader opens them). 8 MB of the package's 24.
MATHJAX_PARTS = ("tex-mml-chtml.js", "input", "output/chtml", "ui", "a11y", "sre", "adaptors")
#: Seconds a cell of a notebook may run when the build executes it itself.
CELL_TIMEOUT = 300

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
#: What a repr of a Python object looks like in a signature default: shown by name instead.
_FUNCTION_REPR = re.compile(r"<(?:built-in )?function (<lambda>|[\w.]+)(?: at 0x[0-9a-f]+)?>")


def _cell(text):
    """Text safe inside a Markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def _ref(dotted):
    """A cross-reference to a library object named relative to ``frictionlib``.

    ``"controllers.DynamicFeedback(observer_sign='printed')"`` links to the class and keeps
    the option as text.
    """
    name, paren, option = dotted.partition("(")
    target = f"frictionlib.{name}"
    link = f"{{py:obj}}`{target}`"
    return link + (f" `({option}`" if paren else "")


def errata_markdown():
    """The errata page (Markdown) rendered from :data:`frictionlib.errata.ERRATA`."""
    from frictionlib import errata

    lines = [
        "# The thesis's errata",
        "",
        "The thesis has nine verified misprints. The library follows the corrected form "
        "everywhere and names, in each object's docstring, the item it corrects. This page is "
        "generated from the table in {py:mod}`frictionlib.errata` "
        "(`python docs/_ext/frictionlib_docs.py`; a test checks that it is up to date), so it "
        "says what the code does.",
        "",
        "| item | printed in | correct form | why it matters | implemented in | printed form "
        "available as |",
        "|---|---|---|---|---|---|",
    ]
    for e in errata.ERRATA.values():
        printed = getattr(e, "printed_in", ())
        lines.append("| " + " | ".join([
            _cell(e.number), _cell(e.where), _cell(e.correct), _cell(e.why),
            ", ".join(_ref(n) for n in e.implemented_in),
            ", ".join(_ref(n) for n in printed) or "—",
        ]) + " |")
    lines += [
        "",
        "Notebook 00 shows the same table live (`frictionlib.errata.table()`), and each "
        "notebook contrasts the printed and the corrected form where it matters.",
        "",
    ]
    return "\n".join(lines)


def _write_if_changed(path, text):
    path = Path(path)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        return True
    return False


def write_errata(path=DOCS / "errata.md"):
    """Write :func:`errata_markdown` to ``path`` if it changed; return whether it did."""
    return _write_if_changed(path, errata_markdown())


def public_modules():
    """Names of every public module of ``frictionlib`` (no ``_private`` part), sorted."""
    import frictionlib

    names = ["frictionlib"]
    for info in pkgutil.walk_packages(frictionlib.__path__, "frictionlib."):
        if not any(part.startswith("_") for part in info.name.split(".")) \
                and info.name not in SKIP:
            names.append(info.name)
    return sorted(names)


def split_all(module):
    """(own, re-exported) names of ``module.__all__``: defined there, or imported into it.

    Returns ``(None, [])`` for a module without ``__all__``.
    """
    names = getattr(module, "__all__", None)
    if names is None:
        return None, []
    own, reexported = [], []
    for name in names:
        obj = getattr(module, name)
        home = getattr(obj, "__module__", None)
        if home not in (None, module.__name__) and isinstance(home, str) \
                and home.startswith("frictionlib") and hasattr(obj, "__qualname__"):
            reexported.append((name, f"{home}.{obj.__qualname__}"))
        else:
            own.append(name)
    return own, reexported


def _is_data(obj):
    return not (inspect.isclass(obj) or inspect.isroutine(obj) or inspect.ismodule(obj))


def _short(text, limit=60):
    text = re.sub(r"\s+", " ", str(text))
    return text if len(text) <= limit else text[:limit - 1] + "…"


def summarised_value(obj):
    """A constant as the API page states it: its type and size, never a dump of its contents.

    >>> summarised_value({"00": (1, 2), "02": (3,)})
    "a ``dict`` of 2 entries, keys '00', '02'"
    >>> summarised_value(0.5)
    '``0.5``'
    """
    kind = type(obj).__name__
    if isinstance(obj, dict):
        keys = list(obj)
        shown = ", ".join(_short(repr(k), 30) for k in keys[:6])
        more = f" and {len(keys) - 6} more" if len(keys) > 6 else ""
        return f"a ``{kind}`` of {len(keys)} entries" + (f", keys {shown}{more}" if keys else "")
    if isinstance(obj, (tuple, list, set, frozenset)):
        kinds = sorted({type(x).__name__ for x in obj})
        of = f" ({', '.join(kinds[:3])})" if kinds else ""
        return f"a ``{kind}`` of {len(obj)} items{of}"
    if isinstance(obj, re.Pattern):
        return f"the pattern ``{obj.pattern}``"
    text = repr(obj)
    if isinstance(obj, (bool, int, float, complex, str, bytes, type(None))) and len(text) <= 60:
        return f"``{text}``"
    if isinstance(obj, str):
        return f"a ``str`` of {len(obj)} characters"
    if len(text) <= 60 and " at 0x" not in text and "<" not in text:
        return f"``{text}``"
    return f"a ``{kind}``"


def _module_page(name):
    """The Markdown page of one module: its docstring and members, in ``__all__`` order.

    ``automodule`` documents the classes and functions of ``__all__``; each constant gets a
    ``py:data`` entry with its ``#:`` comment and :func:`summarised_value` (autodoc would print
    its repr: the ``NOTEBOOKS`` table of :mod:`frictionlib.exercises` is 228 lambdas), so that
    every name of ``__all__`` is listed and none is dumped.
    """
    from sphinx.pycode import ModuleAnalyzer

    module = importlib.import_module(name)
    own, reexported = split_all(module)
    lines = [f"# `{name}`", "", "```{eval-rst}", f".. automodule:: {name}"]
    if own is None:
        lines += ["   :members:"]
    else:
        code = [n for n in own if not _is_data(getattr(module, n))]
        data = [n for n in own if _is_data(getattr(module, n))]
        lines += ["   :members: " + ", ".join(code)] if code else ["   :no-members:"]
        if code and data:  # autodoc would document (and dump) them too: they are below
            lines += ["   :exclude-members: " + ", ".join(data)]
        comments = {key: doc for (_, key), doc in ModuleAnalyzer.for_module(name)
                    .find_attr_docs().items()}
        for n in own:
            obj = getattr(module, n)
            if not _is_data(obj):
                continue
            text = list(comments.get(n, [])) or ["A constant of the module; see the module's "
                                                  "text above."]
            plain_text_docstring(text)
            lines += ["", f".. py:data:: {n}", f"   :module: {name}", ""]
            lines += [f"   {line}" if line.strip() else "" for line in text]
            lines += ["", f"   Value: {summarised_value(obj)}."]
    lines += ["```", ""]
    if reexported:
        lines += ["Also importable from here (documented where they are defined):", ""]
        lines += [f"- `{short}`: {{py:obj}}`{target}`" for short, target in reexported]
        lines += [""]
    return "\n".join(lines)


def write_api_pages(folder):
    """Write ``index.md`` and one page per public module into ``folder``; remove gone ones.

    Returns the module names. The pages become the documents ``api/<name>`` of the book
    (:func:`setup` adds them to the project; ``folder`` is inside the build's output).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    modules = public_modules()
    wanted = {f"{m}.md" for m in modules} | {"index.md"}
    for old in folder.glob("*.md"):
        if old.name not in wanted:
            old.unlink()
    for m in modules:
        _write_if_changed(folder / f"{m}.md", _module_page(m))
    rows = []
    for m in modules:
        first = (importlib.import_module(m).__doc__ or "").strip().splitlines()
        summary = re.sub(r"\s+", " ", first[0]) if first else ""
        rows.append(f"| {{doc}}`{m} <{m}>` | {_cell(summary)} |")
    index = "\n".join([
        "# API reference", "",
        "Every public module of `frictionlib`, from its numpydoc docstrings (units and the "
        "thesis equation each function implements are in its docstring).", "",
        "| module | what it holds |", "|---|---|", *rows, "",
        "```{toctree}", ":hidden:", "", *modules, "```", ""])
    _write_if_changed(folder / "index.md", index)
    return modules


def _add_generated_documents(app, folder):
    """Make every ``*.md`` under ``folder`` a document of the book, named by its path there.

    Sphinx finds documents in the source folder only; the generated pages live in the
    output, so the project's discovery is extended to list them too (the same mapping from
    document name to file that discovery fills, with an absolute path). A subclass, not a
    patched method: the project is pickled with the environment.
    """
    app.project.__class__ = GeneratedDocumentsProject
    app.project.generated = Path(folder)


try:
    from sphinx.project import Project as _SphinxProject
except ImportError:  # the errata command needs no Sphinx
    _SphinxProject = object


class GeneratedDocumentsProject(_SphinxProject):
    """Sphinx's project, plus the documents under :attr:`generated` (see above)."""

    generated = None

    def discover(self, *args, **kwargs):
        super().discover(*args, **kwargs)
        for path in sorted(Path(self.generated).rglob("*.md")) if self.generated else []:
            docname = path.relative_to(self.generated).with_suffix("").as_posix()
            self.docnames.add(docname)
            self._docname_to_path[docname] = path
            self._path_to_docname[path] = docname
        return self.docnames


def _clean_signature(app, what, name, obj, options, signature, return_annotation):
    """A function as a default value reads as its name (``measure=coal_metrics``), not a repr."""
    if signature and "function " in signature:
        signature = _FUNCTION_REPR.sub(lambda m: "a function" if m.group(1) == "<lambda>"
                                       else m.group(1), signature)
    return signature, return_annotation


# --------------------------------------------------------------------------------------
# Notebooks: executed copies, shown as a static page shows them
# --------------------------------------------------------------------------------------

def _model(state, ref):
    """The saved state of a widget model named ``IPY_MODEL_<id>`` or by its bare id."""
    return state.get(str(ref).removeprefix("IPY_MODEL_"))


def _images(model_id, state):
    """(mime type, base64 data) of every image widget inside a widget, depth first."""
    model = _model(state, model_id)
    if model is None:
        return []
    found = []
    if model.get("model_name") == "ImageModel":
        for buffer in model.get("buffers", []):
            if buffer.get("path") == ["value"] and buffer.get("encoding", "base64") == "base64":
                fmt = model.get("state", {}).get("format", "png")
                found.append((f"image/{'svg+xml' if fmt == 'svg' else fmt}", buffer["data"]))
    for child in model.get("state", {}).get("children", []):
        found += _images(child, state)
    return found


def _texts(model_id, state):
    """(is_html, text) of what a reader reads in a widget: its labels and HTML."""
    model = _model(state, model_id)
    if model is None:
        return []
    name, values = model.get("model_name", ""), model.get("state", {})
    found = []
    if name in ("HTMLModel", "HTMLMathModel") and values.get("value"):
        found.append((True, str(values["value"])))
    elif name == "LabelModel" and values.get("value"):
        found.append((False, str(values["value"])))
    # a progress bar's own count says nothing after the fact (0 of 1 when the results came
    # from a cache): its label, the sweep's last words, is its final text
    for child in values.get("children", []):
        found += _texts(child, state)
    return found


def static_widget(model_id, state):
    """The mime bundle a static page shows for a widget in its final state, or None.

    A widget holding a figure (a panel: its ``Image``) shows that figure, the last one drawn,
    as the notebook left it after *Run All*; one without a figure shows the text a reader
    reads in it (a progress bar: its label's last text); one with neither shows nothing.
    Controls (sliders, buttons) need a kernel and are never shown.
    """
    images = _images(model_id, state)
    if images:
        mime, data = images[-1]
        return {mime: data}
    texts = _texts(model_id, state)
    if not texts:
        return None
    if not any(is_html for is_html, _ in texts):
        return {"text/plain": "\n".join(text for _, text in texts)}
    return {"text/html": "<br>\n".join(text if is_html else html.escape(text)
                                       for is_html, text in texts)}


def static_outputs(nb):
    """Replace, in place, every widget output of an executed notebook by :func:`static_widget`.

    The saved widget state is removed too (myst-nb would load the widget JavaScript from a
    CDN for it). Returns ``nb``.
    """
    state = nb.get("metadata", {}).get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    for cell in nb.get("cells", []):
        if cell.get("cell_type") != "code":
            continue
        outputs = []
        for output in cell.get("outputs", []):
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view is None:
                outputs.append(output)
                continue
            bundle = static_widget(view.get("model_id", ""), state)
            if bundle:
                outputs.append({"output_type": "display_data", "data": bundle, "metadata": {}})
        cell["outputs"] = outputs
    nb.get("metadata", {}).pop("widgets", None)
    return nb


@contextlib.contextmanager
def kernel_environment():
    """The environment of a kernel that executes a notebook for the book.

    Without ``MPLBACKEND`` (headless CI often sets ``Agg``, with which the kernel draws no
    inline figure). Restored afterwards.
    """
    old = os.environ.pop("MPLBACKEND", None)
    try:
        yield
    finally:
        if old is not None:
            os.environ["MPLBACKEND"] = old


def execute_notebooks(sources, folder, timeout=CELL_TIMEOUT):
    """Execute each notebook of ``sources`` into ``folder`` unless its source is unchanged.

    A copy runs in ``folder`` (its working directory) and is saved there with its outputs,
    beside ``<name>.sha256`` of the source it came from. Raises ``RuntimeError`` naming the
    notebook and the cell when one fails.
    """
    import nbclient
    import nbformat

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for source in sources:
        digest = hashlib.sha256(Path(source).read_bytes()).hexdigest()
        target, stamp = folder / Path(source).name, folder / f"{Path(source).stem}.sha256"
        if target.is_file() and stamp.is_file() and stamp.read_text() == digest:
            continue
        nb = nbformat.read(source, as_version=4)
        client = nbclient.NotebookClient(nb, timeout=timeout,
                                         resources={"metadata": {"path": str(folder)}})
        try:
            with kernel_environment():
                client.execute()
        except nbclient.exceptions.CellExecutionError as error:
            raise RuntimeError(f"{Path(source).name} failed while the book executed it: "
                               f"{str(error)[-2000:]}") from None
        nbformat.write(nb, target)
        stamp.write_text(digest)
    return folder


# --------------------------------------------------------------------------------------
# MathJax, served from the build
# --------------------------------------------------------------------------------------

def _cache_home():
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "frictionlib"


def _npm_integrity(path):
    return "sha512-" + base64.b64encode(hashlib.sha512(Path(path).read_bytes()).digest()).decode()


def mathjax_folder():
    """MathJax's ``es5`` folder: ``$FRICTIONLIB_MATHJAX_DIR``, or the cached download.

    The first call on a machine fetches ``mathjax@3.2.2`` through npm (about 6 MB, 2 s), checks
    it against :data:`MATHJAX_INTEGRITY` and keeps :data:`MATHJAX_PARTS` in the cache.
    """
    given = os.environ.get(MATHJAX_ENV)
    if given:
        folder = Path(given).expanduser()
        if not (folder / "tex-mml-chtml.js").is_file():
            raise RuntimeError(f"${MATHJAX_ENV} = {given}: no tex-mml-chtml.js there (it should "
                               f"be MathJax {MATHJAX_VERSION}'s es5 folder)")
        return folder
    folder = _cache_home() / f"mathjax-{MATHJAX_VERSION}"
    if (folder / "tex-mml-chtml.js").is_file():
        return folder
    npm = shutil.which("npm")
    if npm is None:
        raise RuntimeError(f"the book serves MathJax {MATHJAX_VERSION} itself and fetches it once "
                           "with npm, which is not installed: install Node.js's npm, or set "
                           f"${MATHJAX_ENV} to a folder with MathJax's es5 files")
    folder.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder.parent) as tmp:
        done = subprocess.run([npm, "pack", f"mathjax@{MATHJAX_VERSION}", "--pack-destination",
                               tmp], capture_output=True, text=True, cwd=tmp, timeout=600)
        tgz = Path(tmp) / f"mathjax-{MATHJAX_VERSION}.tgz"
        if done.returncode != 0 or not tgz.is_file():
            raise RuntimeError(f"npm pack mathjax@{MATHJAX_VERSION} failed: "
                               f"{done.stderr[-1500:]}")
        if _npm_integrity(tgz) != MATHJAX_INTEGRITY:
            raise RuntimeError(f"{tgz.name} does not match its pinned sha512: not using it")
        prefixes = tuple(f"package/es5/{part}" for part in MATHJAX_PARTS)
        with tarfile.open(tgz) as tar:
            members = [m for m in tar.getmembers() if m.name.startswith(prefixes)]
            tar.extractall(Path(tmp) / "x", members=members, filter="data")
        os.replace(Path(tmp) / "x" / "package" / "es5", folder)
    return folder


# --------------------------------------------------------------------------------------
# The build: where everything goes
# --------------------------------------------------------------------------------------

def _notebook_sources(app):
    return sorted((Path(app.srcdir) / "notebooks").resolve().glob("*.ipynb"))


def _builder_inited(app):
    """Point every file the build writes into its output folder, and prepare the sources."""
    work = Path(app.doctreedir)
    # myst-nb puts its executed notebooks beside the output folder (``<out>/../
    # jupyter_execute``); nothing executes here, but it writes the outputs' images there
    config = getattr(app.env, "mystnb_config", None)   # None: a build without myst-nb
    if config is not None:                             # (the course's API-page build)
        app.env.mystnb_config = config.copy(output_folder=str(work / "jupyter_execute"),
                                            execution_cache_path=str(work / "jupyter_cache"))
    generated = work / "generated"
    write_api_pages(generated / "api")
    _add_generated_documents(app, generated)
    given = os.environ.get(EXECUTED_ENV)
    if given:
        app.frictionlib_executed = Path(given)
    else:
        app.frictionlib_executed = execute_notebooks(_notebook_sources(app), work / "executed")
    missing = [p.name for p in _notebook_sources(app)
               if not (app.frictionlib_executed / p.name).is_file()]
    if missing:
        raise RuntimeError(f"no executed copy of {missing} in {app.frictionlib_executed}")
    if app.builder.format == "html":
        app.frictionlib_mathjax = mathjax_folder()


def _notebook_source(app, docname, source):
    """A notebook's page is read from its executed copy, its widgets made static."""
    import nbformat

    path = Path(app.env.doc2path(docname))
    if path.suffix != ".ipynb":
        return
    nb = nbformat.read(app.frictionlib_executed / path.name, as_version=4)
    source[0] = json.dumps(static_outputs(nb), ensure_ascii=False)


def _copy_mathjax(app, exception):
    if exception is None and getattr(app, "frictionlib_mathjax", None):
        shutil.copytree(app.frictionlib_mathjax, Path(app.outdir) / "_static" / "mathjax",
                        dirs_exist_ok=True)


# --------------------------------------------------------------------------------------
# Docstrings: plain text for help(), read as reStructuredText by the book
# --------------------------------------------------------------------------------------

_ENUM = re.compile(r"^(\s*)(\((?:[ivx]+|[a-z]|\d+)\)\s+)")


def _in_literal_spans(line):
    """Indices of characters inside ``literal`` or `role` spans of one line."""
    inside = set()
    for m in re.finditer(r"``.+?``|:[\w:]+:`[^`]*`|`[^`]*`", line):
        inside.update(range(m.start(), m.end()))
    return inside


def plain_text_docstring(lines):
    """Make the library's plain-text docstring conventions valid reStructuredText, in place.

    The docstrings are written to be read with ``help()``: ``|v|`` is an absolute value and
    an enumeration ``(i) … (ii) …`` continues with a hanging indent. For the book, ``|`` is
    escaped outside literals, doctests and literal blocks (it would start a substitution),
    and the continuation lines of an enumerated item are indented to its text.
    """
    out, in_doctest, literal_indent, item_indent = [], False, None, None  # item: (enum, body)
    for line in lines:
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                out.append(line)
                continue
        if stripped.startswith(">>>"):
            in_doctest = True
        elif not stripped:
            in_doctest = False
        if in_doctest:
            out.append(line)
            continue
        m = _ENUM.match(line)
        if m:
            item_indent = (len(m.group(1)), len(m.group(1)) + len(m.group(2)))
        elif item_indent is not None:
            enum_at, body_at = item_indent
            if not stripped or indent <= enum_at:
                item_indent = None  # the item ended
            elif indent < body_at:
                line = " " * body_at + line.lstrip()
        if "|" in line:
            keep = _in_literal_spans(line)
            line = "".join("\\|" if ch == "|" and i not in keep else ch
                           for i, ch in enumerate(line))
        out.append(line)
        if stripped.endswith("::"):
            literal_indent = indent
    lines[:] = out


def _process_docstring(app, what, name, obj, options, lines):
    plain_text_docstring(lines)


def _skip_kernel_declaration(app, what, name, obj, skip, options):
    """Leave out a class's ``kernel``/``kernels`` declaration (``ControllerKernel``,
    ``PlantKernel``: plumbing for the compiled engine, docs/architecture.md; autodoc would
    print its repr)."""
    values = obj if isinstance(obj, tuple) else (obj,)
    if name in ("kernel", "kernels") and values and \
            all(type(v).__name__.endswith("Kernel") for v in values):
        return True
    return None


def setup(app):
    """Sphinx extension entry point: the generated pages, the notebooks, MathJax, docstrings."""
    # After myst-nb's own builder-inited (priority 500), which sets its folders.
    app.connect("builder-inited", _builder_inited, priority=600)
    app.connect("source-read", _notebook_source)
    app.connect("build-finished", _copy_mathjax)
    app.connect("autodoc-process-signature", _clean_signature)
    app.connect("autodoc-skip-member", _skip_kernel_declaration)
    # After napoleon (priority 500) has turned the numpydoc sections into fields.
    app.connect("autodoc-process-docstring", _process_docstring, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    changed = write_errata()
    print(("rewrote " if changed else "up to date: ") + str(DOCS / "errata.md"))
