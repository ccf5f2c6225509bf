"""The shape of the package, read from its code: typed public API, no import circle.

- :func:`test_public_api_is_annotated`: every function, and every public method of every
  class, named in a public module's ``__all__`` has type hints on each parameter and on its
  return (issue 22, item 5; mypy checks what the hints say, in ``.ci/run``). Modules still
  being annotated are listed in :data:`NOT_YET_ANNOTATED`; the list only shrinks: a module
  that leaves it is held to the rule, and a listed module that already passes fails
  :func:`test_the_allow_list_only_names_modules_still_unannotated` until its entry goes.
- :func:`test_no_import_circle`: every module of ``frictionlib`` parsed with ``ast`` (imports
  inside functions too, so a lazy import does not hide a circle), and no cycle in the graph of
  who imports whom (issue 22, item 1; the layers are in ``docs/architecture.md`` and
  ``/work``'s DESIGN).
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import frictionlib

ROOT = Path(frictionlib.__file__).resolve().parent

#: Public modules whose ``__all__`` still holds functions or methods without full type hints:
#: none since 2026-12-22 (issue 22, item 5). Kept, empty, so that the two tests below say so
#: if a module is ever let off again (and pyproject's mypy configuration with it).
NOT_YET_ANNOTATED: frozenset[str] = frozenset()

#: Dunder methods held to the rule (the others are protocol plumbing: ``__repr__``, ``__eq__``).
CHECKED_DUNDERS = ("__init__", "__call__")


# -- type hints on the public API -----------------------------------------------------------------

def public_modules():
    """Every importable public module of frictionlib (no ``_private`` part, no ``__main__``)."""
    names = ["frictionlib"]
    for info in pkgutil.walk_packages(frictionlib.__path__, "frictionlib."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def _missing_hints(func, skip_first):
    """Names of the parameters of ``func`` without an annotation, and 'return' if it has none."""
    try:
        signature = inspect.signature(func, eval_str=False)
    except (TypeError, ValueError):  # a builtin or C function: nothing to read
        return []
    params = list(signature.parameters.values())[1 if skip_first else 0:]
    missing = [p.name for p in params if p.annotation is inspect.Parameter.empty]
    if signature.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


def _class_problems(cls, module_name):
    """(qualified name, missing) of each checked method defined in ``cls`` itself."""
    for name, raw in vars(cls).items():
        if name.startswith("_") and name not in CHECKED_DUNDERS:
            continue
        if isinstance(raw, property):
            func, skip_first = raw.fget, True
        elif isinstance(raw, staticmethod):
            func, skip_first = raw.__func__, False
        elif isinstance(raw, classmethod):
            func, skip_first = raw.__func__, True
        elif inspect.isfunction(raw):
            func, skip_first = raw, True
        else:
            continue
        if func is None or getattr(func, "__module__", module_name) != module_name:
            continue  # a method borrowed from elsewhere is checked where it is defined
        missing = _missing_hints(func, skip_first)
        if missing:
            yield f"{cls.__name__}.{name}", missing


def unannotated(module_name):
    """``["name (missing: a, return)", …]`` for the module's own public functions and methods."""
    module = importlib.import_module(module_name)
    problems = []
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name)
        if getattr(obj, "__module__", None) != module_name:
            continue  # re-exported: checked in the module that defines it
        if inspect.isclass(obj):
            found = list(_class_problems(obj, module_name))
        elif inspect.isfunction(obj):
            missing = _missing_hints(obj, skip_first=False)
            found = [(name, missing)] if missing else []
        else:
            continue
        problems += [f"{qual} (missing: {', '.join(missing)})" for qual, missing in found]
    return problems


def test_public_api_is_annotated():
    modules = public_modules()
    pending = {m: unannotated(m) for m in sorted(NOT_YET_ANNOTATED) if m in modules}
    print(f"not yet annotated ({len(pending)} modules; NOT_YET_ANNOTATED in "
          f"tests/test_architecture.py):")
    for name, problems in pending.items():
        print(f"  {name}: {len(problems)} functions or methods without full hints")
    failures = {m: unannotated(m) for m in modules if m not in NOT_YET_ANNOTATED}
    failures = {m: p for m, p in failures.items() if p}
    assert not failures, "public names without type hints (parameters and return):\n" + \
        "\n".join(f"  {m}: " + "; ".join(p) for m, p in failures.items())


def test_the_allow_list_only_names_modules_still_unannotated():
    modules = set(public_modules())
    gone = sorted(NOT_YET_ANNOTATED - modules)
    done = sorted(m for m in NOT_YET_ANNOTATED & modules if not unannotated(m))
    assert not gone, f"NOT_YET_ANNOTATED names modules that no longer exist: {gone}"
    assert not done, (f"{done} passed: remove them from NOT_YET_ANNOTATED in "
                      "tests/test_architecture.py, so that they stay annotated")


def test_mypy_skips_exactly_the_modules_not_yet_annotated():
    # pyproject.toml's [[tool.mypy.overrides]] with ignore_errors: the same modules (and the
    # exercise modules below a listed package), so that mypy checks a module once it leaves.
    import tomllib

    config = tomllib.loads((ROOT.parent / "pyproject.toml").read_text(encoding="utf-8"))
    skipped = set()
    for override in config["tool"]["mypy"].get("overrides", []):
        if override.get("ignore_errors"):
            skipped |= set(override["module"])
    packages = {m.removesuffix(".*") for m in skipped if m.endswith(".*")}
    assert packages <= NOT_YET_ANNOTATED, packages - NOT_YET_ANNOTATED
    assert {m for m in skipped if not m.endswith(".*")} == NOT_YET_ANNOTATED


def test_the_check_finds_missing_hints():
    def typed(x: float, *rest: int, scale: float = 1.0, **kw: str) -> float:
        return x

    def untyped(x, y: int):
        return x

    class Box:
        def __init__(self, size: float) -> None:
            self.size = size

        def grow(self, by):
            return self.size + by

        @property
        def area(self):
            return self.size ** 2

        @staticmethod
        def unit() -> Box:
            return Box(1.0)

        def _private(self, anything):
            return anything

    assert _missing_hints(typed, skip_first=False) == []
    assert _missing_hints(untyped, skip_first=False) == ["x", "return"]
    found = dict(_class_problems(Box, __name__))
    assert found == {"Box.grow": ["by", "return"], "Box.area": ["return"]}


# -- no import circle -----------------------------------------------------------------------------

def _module_name(path, root):
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test):
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _runtime_nodes(tree):
    """Every node of ``tree`` except the bodies of ``if TYPE_CHECKING:`` blocks.

    Those imports never run (they exist for the type checker only), so they cannot close a
    circle at import time; everything else counts, imports inside functions included.
    """
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def import_graph(root=ROOT):
    """``{module: {imported module: first line}}`` over the frictionlib modules under ``root``."""
    files = {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    graph = {}
    for name, path in files.items():
        is_package = path.name == "__init__.py"
        package = name if is_package else name.rpartition(".")[0]
        edges = {}
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in _runtime_nodes(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                # ``from pkg import sub`` imports the module pkg.sub when there is one
                subs = [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in files]
                plain = len(subs) < len(node.names)
                targets = subs + ([module] if plain else [])
            for target in targets:
                if target in files and target != name:
                    edges.setdefault(target, node.lineno)
        graph[name] = edges
    return graph


def find_cycles(graph):
    """One cycle ``[a, b, …, a]`` per strongly connected component of more than one module."""
    index, low, on_stack, stack, components = {}, {}, set(), [], []

    def connect(v):  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(component)

    for v in sorted(graph):
        if v not in index:
            connect(v)
    cycles = []
    for component in components:
        start = min(component)
        # the shortest way back to start inside the component (breadth first)
        previous, frontier = {start: None}, [start]
        while frontier and start not in [w for v in frontier for w in graph[v]]:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v]):
                    if w in component and w not in previous:
                        previous[w] = v
                        nxt.append(w)
            frontier = nxt
        last = next(v for v in frontier if start in graph[v])
        path = [last]
        while previous[path[-1]] is not None:
            path.append(previous[path[-1]])
        cycles.append([*reversed(path), start])
    return cycles


def _describe(cycle, graph):
    steps = [f"{a} (line {graph[a][b]}) → {b}" for a, b in zip(cycle, cycle[1:])]
    return " ; ".join(steps)


def test_no_import_circle():
    graph = import_graph()
    assert len(graph) > 40 and "frictionlib.simulation.run" in graph  # the walk saw the package
    cycles = find_cycles(graph)
    assert not cycles, "import circles in frictionlib:\n" + "\n".join(
        "  " + _describe(c, graph) for c in cycles)


def test_the_cycle_finder_names_a_circle(tmp_path):
    pkg = tmp_path / "frictionlib"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import b\n")       # lazy: still counts
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("from frictionlib import c\n")
    (pkg / "c.py").write_text("import frictionlib.a\n")
    (pkg / "d.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                              "    from . import e\n")
    (pkg / "e.py").write_text("from . import d\n")   # d → e only for the type checker
    graph = import_graph(pkg)
    assert graph["frictionlib.a"] == {"frictionlib.sub.b": 2}
    cycles = find_cycles(graph)
    assert cycles == [["frictionlib.a", "frictionlib.sub.b", "frictionlib.c", "frictionlib.a"]]
    assert "frictionlib.sub.b (line 1) → frictionlib.c" in _describe(cycles[0], graph)


@pytest.mark.parametrize("name", ["frictionlib.simulation", "frictionlib.panels"])
def test_packages_are_walked(name):
    assert name in public_modules()
