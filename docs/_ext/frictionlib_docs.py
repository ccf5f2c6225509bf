"""Pages of the book generated from the library: the errata and the API reference.

``docs/conf.py`` calls :func:`write_errata` and :func:`write_api_pages` before Sphinx reads
the sources; ``tests/test_docs.py`` checks that the committed ``docs/errata.md`` is what
:func:`errata_markdown` renders now. Run ``python docs/_ext/frictionlib_docs.py`` to
regenerate ``docs/errata.md`` after a change of :mod:`frictionlib.errata`.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent

#: Modules left out of the API reference (a script entry point, nothing to document).
SKIP = {"frictionlib.__main__"}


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


def _module_page(name):
    """The Markdown page of one module: its docstring and members, in ``__all__`` order.

    ``automodule`` documents the members of ``__all__`` that have a docstring or a ``#:``
    comment; a constant without either gets a plain ``py:data`` entry naming its type (autodoc
    would show the docstring of its type, ``dict`` or ``int``), so that every name of
    ``__all__`` is listed.
    """
    from sphinx.pycode import ModuleAnalyzer

    module = importlib.import_module(name)
    own, reexported = split_all(module)
    lines = [f"# `{name}`", "", "```{eval-rst}", f".. automodule:: {name}"]
    if own is None:
        lines += ["   :members:"]
    else:
        lines += ["   :members: " + ", ".join(own)] if own else ["   :no-members:"]
        commented = {key for (_, key) in ModuleAnalyzer.for_module(name).find_attr_docs()}
        for n in own:
            obj = getattr(module, n)
            if _is_data(obj) and n not in commented:
                lines += ["", f".. py:data:: {n}", f"   :module: {name}", "",
                          f"   A constant of the module (``{type(obj).__name__}``); see the "
                          "module's text above."]
    lines += ["```", ""]
    if reexported:
        lines += ["Also importable from here (documented where they are defined):", ""]
        lines += [f"- `{short}`: {{py:obj}}`{target}`" for short, target in reexported]
        lines += [""]
    return "\n".join(lines)


def write_api_pages(folder=DOCS / "api"):
    """Write ``api/index.md`` and one page per public module; remove pages of gone modules."""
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


if __name__ == "__main__":
    changed = write_errata()
    print(("rewrote " if changed else "up to date: ") + str(DOCS / "errata.md"))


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


def setup(app):
    """Sphinx extension entry point: the docstring conventions above."""
    # After napoleon (priority 500) has turned the numpydoc sections into fields.
    app.connect("autodoc-process-docstring", _process_docstring, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
