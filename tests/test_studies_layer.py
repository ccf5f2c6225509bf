"""The place of frictionlib.studies in the layers (DESIGN.md, "Where new parts go").

``studies/`` holds the notebooks' experiments only: nothing in the library below the panels
imports it, it defines no controller and none of the pieces that were moved to their layer,
and controllers, sensing and references are looked up by name in one registry
(:mod:`frictionlib.registry`, re-exported by :mod:`frictionlib.thesis`). Read from the
source with ``ast``, so the test sees imports inside functions too.
"""

import ast
import functools
import pathlib

import pytest

import frictionlib

ROOT = pathlib.Path(frictionlib.__file__).parent
#: Packages that sit above the studies and may use them (with the notebooks, not scanned here).
ABOVE = ("studies", "panels", "exercises")


@functools.cache
def _parsed():
    return tuple((path.relative_to(ROOT),
                  ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
                 for path in sorted(ROOT.rglob("*.py")))


def _modules():
    """(path relative to frictionlib/, ast) of every module of the package."""
    return _parsed()


def _package(rel):
    """Dotted package of a module path relative to frictionlib/ (for relative imports)."""
    return ["frictionlib", *rel.parts[:-1]]


def _imported_modules(rel, tree):
    """(line, absolute module name, imported names) of every import in the module."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package(rel)[:len(_package(rel)) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            yield node.lineno, module, tuple(a.name for a in node.names)


def _uses_studies(module, names):
    if module == "frictionlib.studies" or module.startswith("frictionlib.studies."):
        return True
    return module == "frictionlib" and "studies" in names


def test_no_library_module_below_the_panels_imports_the_studies():
    offenders = []
    for rel, tree in _modules():
        if rel.parts[0] in ABOVE:
            continue
        for line, module, names in _imported_modules(rel, tree):
            if _uses_studies(module, names):
                offenders.append(f"frictionlib/{rel}:{line} imports {module} {names or ''}")
    assert not offenders, "\n".join(offenders)


def test_the_scan_sees_relative_and_absolute_imports():
    # The detector itself: a module below the studies that imported them would be caught.
    for source in ("from .studies import servo", "from frictionlib.studies.servo import x",
                   "import frictionlib.studies.pd_coal", "from . import studies",
                   "def f():\n    from .studies import pd_coal\n"):
        tree = ast.parse(source)
        found = [m for _, m, n in _imported_modules(pathlib.Path("thesis.py"), tree)
                 if _uses_studies(m, n)]
        assert found, source
    tree = ast.parse("from ..studies import servo")
    assert [m for _, m, _ in _imported_modules(pathlib.Path("panels/servo.py"), tree)] == \
        ["frictionlib.studies"]


def _studies():
    return [(rel, tree) for rel, tree in _modules() if rel.parts[0] == "studies"]


def test_studies_define_no_controller():
    # A controller is a class with the simulate interface: reset(dt) and update(...).
    for rel, tree in _studies():
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                methods = {f.name for f in node.body if isinstance(f, ast.FunctionDef)}
                assert not {"reset", "update"} <= methods, f"{rel}: class {node.name}"


#: Pieces that moved out of studies/ (issues 11 and 22) and where they live now.
MOVED = {"PID": "controllers", "time_to_reach": "metrics", "breakaway_time": "metrics",
         "tracking_lag": "metrics", "spr_im_g": "design", "min_observer_rate": "design",
         "re_g_printed": "errata", "PrintedFeedforward": "errata",
         "filter_pole": "sensing", "max_stable_filter_a": "sensing",
         "filter_time_constant": "sensing", "counts_to_metres": "sensing",
         # issue 22: the identification's leftovers ("module:new name" where it was renamed)
         "truth_friction": "labdata:shipped_plant", "truth_cart": "labdata:shipped_plant",
         "lab_directional_plant": "labdata:shipped_plant",
         "idim_as_lugre": "identification:IdimFit.to_lugre",
         "main": "cli",          # own_data.main: now `python -m frictionlib emps` (cli.COMMANDS)
         # issue 22: design maths, model building, measurements and text of notebooks 02–09, and
         # the one ControllerSetup.
         "nyquist": "design", "g_poles": "design", "complex_pole_k1": "design",
         "line_45_k1": "design", "spr_region": "design", "static_error_band": "design",
         "pd_stop_prediction": "design", "ControllerSetup": "registry",
         "pid_routh_limit": "design", "dahl_model": "friction", "bristle_segments": "friction",
         "lyapunov_function": "metrics", "largest_rise": "metrics",
         "velocity_error": "metrics", "zhat_sign_changes": "metrics",
         "segment_errors": "metrics", "passivity_bounds": "friction",
         "dissipation_margin": "friction", "ratio_text": "text"}
#: Name-to-object lookups replaced by the registry (registry.controller, sensing, reference).
#: (maps.make_controller stays: it passes names to registry.controller, tests/test_registry.py.)
REPLACED = ("thesis_sensing", "reference", "coal_sensing", "pd_sensing", "_coal",
            "_dynamic_feedback", "_sensing", "build_controller", "build_reference")


@pytest.mark.parametrize("name, home", sorted(MOVED.items()))
def test_moved_pieces_live_in_their_layer_only(name, home):
    import importlib

    module, _, new_name = home.partition(":")
    obj = importlib.import_module(f"frictionlib.{module}")
    for part in (new_name or name).split("."):
        assert hasattr(obj, part), f"frictionlib.{module} has no {new_name or name}"
        obj = getattr(obj, part)
    for rel, tree in _studies():
        defined = {n.name for n in tree.body
                   if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        assert name not in defined, f"{rel} still defines {name}"


REGISTRY = pathlib.Path("registry.py")


def test_no_copy_of_the_registry_outside_it():
    # The registry sits just above the controllers, so every layer may use it: no module
    # keeps its own name-to-object table.
    checked = 0
    for rel, tree in _modules():
        if rel == REGISTRY:
            continue
        checked += 1
        defined = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        assert not defined & set(REPLACED), f"{rel}: {sorted(defined & set(REPLACED))}"
    assert checked >= 30                      # the whole package was seen


def test_spr_warning_is_muted_only_in_the_registry():
    muted = set()
    for rel, _ in _modules():
        text = (ROOT / rel).read_text(encoding="utf-8")
        if any("simplefilter" in line and "SPRWarning" in line for line in text.splitlines()):
            muted.add(rel)
    assert muted == {REGISTRY}, f"SPRWarning muted outside the registry: {sorted(muted)}"


def test_apparatus_keeps_only_facts():
    # Notebook 03's experiments moved to studies/servo.py: the apparatus module runs nothing.
    tree = ast.parse((ROOT / "apparatus.py").read_text(encoding="utf-8"))
    imported = {m for _, m, _ in _imported_modules(pathlib.Path("apparatus.py"), tree)}
    assert not {"frictionlib.simulate", "frictionlib.controllers"} & imported
