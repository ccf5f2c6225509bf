"""Shared pytest fixtures and the suite's plumbing: one execution of each notebook, shared by
nbmake, the output checks and the book, and the order and grouping of the tests on xdist's
workers.

**Notebooks, executed once.** Importing this file wraps ``nbmake``'s
``NotebookRun.execute``: nbmake's item for ``notebooks/NN.ipynb`` (and whoever else asks,
``tests/test_notebook_outputs.py`` and the book in ``tests/test_docs.py``) runs a *copy* of the
notebook in :data:`EXECUTED` (a folder of this session outside the source tree, the copy's
working directory) and leaves the executed copy there. A lock file per notebook
(``fcntl.flock``) makes that one execution per session across the xdist workers: whoever
comes first runs it, and whoever asks while it runs waits for the lock and then reads the
result (the executed notebook and, beside it, the error nbmake reported or none). The book
waits the same way (:func:`executed_notebooks`) and is then built from the copies with
execution off. The committed notebooks are never written.

**Workers.** ``addopts`` runs the suite on two xdist workers with ``--dist loadgroup``: the
tests of a module that sets up something expensive once per module or session (a module- or
session-scoped fixture defined in that module: a JupyterLab server, the book, a graded
course) stay together on one worker, and the rest spread one by one. The notebooks come first
(both workers execute them side by side), then the long groups, then the rest.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

# Every test draws with Agg, set once here before any test module imports pyplot (the panel
# tests render figures; a GUI backend would open windows or fail without a display).
import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent
#: Where the EMPS benchmark files are shared beside the project (see ../shared/data/emps).
SHARED_EMPS = REPO_ROOT.parent / "shared" / "data" / "emps"
NOTEBOOK_DIR = REPO_ROOT / "notebooks"
#: The nbmake cell timeout when the nbmake plugin's option is not there [s] (pyproject: 300).
DEFAULT_TIMEOUT = 300
#: The key under which the controller tells the workers where the executed notebooks go.
_WORKER_KEY = "frictionlib_executed"
#: This session's folder of executed notebooks (set in :func:`pytest_configure`).
EXECUTED: Path | None = None

sys.path.insert(0, str(REPO_ROOT / "docs" / "_ext"))
import frictionlib_docs  # noqa: E402

try:
    import fcntl
except ImportError:  # not POSIX: one process, no lock needed
    fcntl = None

try:
    from nbmake import nb_run
    from nbmake.nb_result import NotebookError, NotebookResult
except ImportError:
    nb_run = None


# -- one execution of each notebook per session ---------------------------------------------------

def _lock(path):
    handle = open(path, "a+")  # noqa: SIM115 - released by the caller
    if fcntl is not None:
        fcntl.flock(handle, fcntl.LOCK_EX)
    return handle


#: The cells the session's execution puts around a notebook so that the figure check
#: (``frictionlib.figures``, tests/test_figures.py) sees every inline figure of the same run;
#: they are taken out again before anything else reads the executed copy.
_CHECK_FIRST = "%load_ext frictionlib.figures"
_CHECK_LAST = "import frictionlib.figures as _figure_check\nprint(_figure_check.recorded_json())"


def _with_figure_check(target):
    import nbformat

    nb = nbformat.read(str(target), as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(_CHECK_FIRST))
    nb.cells.append(nbformat.v4.new_code_cell(_CHECK_LAST))
    nbformat.write(nb, str(target))


def _take_out_figure_check(nb):
    """The figure check's records (None if the notebook stopped early); its cells removed."""
    last = nb.cells[-1] if nb.cells and nb.cells[-1].source == _CHECK_LAST else None
    out = "" if last is None else "".join(o.get("text", "") for o in last.get("outputs", ())
                                          if o.get("name") == "stdout")
    nb.cells = [c for c in nb.cells if c.source not in (_CHECK_FIRST, _CHECK_LAST)]
    if not out.strip():
        return None
    # the extension names a cell by its source; a reader finds it by its number (0-based)
    cell_of = {c.source: i for i, c in enumerate(nb.cells) if c.cell_type == "code"}
    shown = json.loads(out.strip().splitlines()[-1])
    for record in shown:
        record["cell"] = cell_of.get(record["cell"], "?")
    return shown


def _run_copy(source, timeout, kernel):
    """Execute a copy of ``source`` in :data:`EXECUTED` with nbmake, the figure check on; save
    it, its error and the figure check's records."""
    target = EXECUTED / source.name
    shutil.copy2(source, target)
    _with_figure_check(target)
    with frictionlib_docs.kernel_environment():
        result = _ORIGINAL_EXECUTE(nb_run.NotebookRun(target, timeout, kernel=kernel))
    import nbformat

    shown = _take_out_figure_check(result.nb)
    nbformat.write(result.nb, target)
    (EXECUTED / f"{source.stem}.figures.json").write_text(json.dumps(shown), encoding="utf-8")
    error = None if result.error is None else {
        "summary": result.error.summary, "trace": result.error.trace,
        # counted without the figure check's first cell
        "failing_cell_index": max(0, result.error.failing_cell_index - 1)}
    (EXECUTED / f"{source.stem}.error.json").write_text(json.dumps(error), encoding="utf-8")


def figure_check_records(source, timeout=DEFAULT_TIMEOUT, kernel=None):
    """What the figure check found in this session's execution of notebook ``source``: one
    record per inline figure, or None if the notebook did not run to its end."""
    source = Path(source).resolve()
    executed_notebook(source, timeout, kernel)
    return json.loads((EXECUTED / f"{source.stem}.figures.json").read_text(encoding="utf-8"))


def executed_notebook(source, timeout=DEFAULT_TIMEOUT, kernel=None):
    """nbmake's ``NotebookResult`` of this session's one execution of ``source``.

    Runs it if no process of the session has; waits for it if another is running it.
    """
    import nbformat

    source = Path(source).resolve()
    done = EXECUTED / f"{source.stem}.error.json"
    handle = _lock(EXECUTED / f"{source.stem}.lock")
    try:
        if not done.is_file():
            _run_copy(source, timeout, kernel)
    finally:
        handle.close()
    error = json.loads(done.read_text(encoding="utf-8"))
    nb = nbformat.read(EXECUTED / source.name, as_version=4)
    return NotebookResult(nb=nb, error=None if error is None else NotebookError(**error))


def _execute_copy(self):
    """nbmake's ``NotebookRun.execute``, through :func:`executed_notebook`."""
    if self.find_import_errors or EXECUTED is None or \
            Path(self.filename).resolve().parent != NOTEBOOK_DIR:
        return _ORIGINAL_EXECUTE(self)  # another kind of run, or not a notebook of notebooks/
    return executed_notebook(self.filename, self.default_timeout, self.kernel)


if nb_run is not None:
    _ORIGINAL_EXECUTE = nb_run.NotebookRun.execute
    if getattr(_ORIGINAL_EXECUTE, "__name__", "") != "_execute_copy":
        nb_run.NotebookRun.execute = _execute_copy


@pytest.fixture(scope="session")
def figure_checks(request):
    """``figure_checks(path)`` → :func:`figure_check_records` of notebook ``path`` (this
    session's one execution); skips without nbmake."""
    def get(path):
        if nb_run is None:
            pytest.skip("needs nbmake")
        opt = request.config.getoption
        timeout = opt("nbmake_timeout", default=None) or DEFAULT_TIMEOUT
        return figure_check_records(path, timeout, opt("nbmake_kernel", default=None))
    return get


@pytest.fixture(scope="session")
def executed_notebooks(request):
    """``executed_notebooks()`` → the folder holding every notebook of ``notebooks/`` executed.

    Each is this session's one execution (waited for if a worker is running it, run here if
    none has started it). Fails, naming them, if any notebook did not run to its end.
    """
    def get():
        if nb_run is None:
            pytest.skip("needs nbmake")
        opt = request.config.getoption
        timeout = opt("nbmake_timeout", default=None) or DEFAULT_TIMEOUT
        failed = []
        for path in sorted(NOTEBOOK_DIR.glob("*.ipynb")):
            result = executed_notebook(path, timeout, opt("nbmake_kernel", default=None))
            if result.error is not None:
                failed.append(f"{path.name}: {result.error.summary}")
        if failed:
            pytest.fail("notebooks that did not run to the end (their nbmake items have the "
                        "tracebacks): " + "; ".join(failed), pytrace=False)
        return EXECUTED
    return get


# -- session set-up: the folder, the workers --------------------------------------------------

@pytest.hookimpl(trylast=True)
def pytest_configure(config):
    global EXECUTED
    workerinput = getattr(config, "workerinput", None)
    if workerinput is not None and _WORKER_KEY in workerinput:
        EXECUTED = Path(workerinput[_WORKER_KEY])
    else:
        EXECUTED = Path(tempfile.mkdtemp(prefix="frictionlib-executed-"))
        config._frictionlib_executed_owner = True


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """xdist: every worker uses the controller's folder of executed notebooks."""
    node.workerinput[_WORKER_KEY] = str(EXECUTED)


def pytest_unconfigure(config):
    if getattr(config, "_frictionlib_executed_owner", False) and EXECUTED is not None:
        shutil.rmtree(EXECUTED, ignore_errors=True)


# -- marks, groups and order ----------------------------------------------------------------------

#: Tests left out of the fast loop (``-m "not slow"``), by node id (a prefix: every
#: parametrisation of a function, or one of them), with why. Seconds are on one idle core.
SLOW_TESTS = {
    "tests/test_plant.py::test_open_loop_matches_radau": "a Radau reference (≈ 1 s each)",
    "tests/test_plant.py::test_closed_loop_pd_matches_radau": "a Radau reference (≈ 1 s each)",
    "tests/test_plant.py::test_directional_plant_with_delta_and_mass_matches_radau":
        "a Radau reference",
    "tests/test_plant_models.py::test_elasto_plastic_plant_matches_radau": "a Radau reference",
    "tests/test_identify.py::test_cli_": "the identify command in a fresh Python (a full fit)",
    "tests/test_identification.py::test_unseen_plant_with_stribeck_information":
        "an output-error fit",
    "tests/test_reliability.py::test_a_long_recording_goes_through_within_the_limit":
        "a long recording in a fresh Python",
    "tests/test_reliability.py::test_the_estimate_bounds_the_measured_growth":
        "runs measured in fresh Pythons",
    "tests/test_reliability.py::test_ctrl_c_": "long runs interrupted in fresh Pythons",
    "tests/test_studies_beyond_lugre.py::test_controllers_on_gms_is_the_same_table_in_both":
        "every controller on GMS in both engines",
    "tests/test_panels.py::test_every_control_at_both_extremes_runs_and_changes_the_figure"
    "[coal_map]": "the live gain map at every extreme",
    "tests/test_panels.py::test_every_combination_of_extremes_runs":
        "every panel at every combination of its controls' extremes",
    "tests/test_panels.py::test_every_control_at_both_extremes_runs": "every panel at every "
                                                                      "control's extremes",
    "tests/test_panels_pd_coal.py::test_coal_map_panel_is_the_map_of_section_4_coarser":
        "two gain maps",
    # long property tests (hypothesis: many random inputs, each a simulation)
    "tests/test_simulate.py::test_property_one_imposed_velocity": "a long property test",
    "tests/test_simulate.py::test_property_two_passivity": "a long property test",
    "tests/test_plant.py::test_property_one_bristle_bound": "a long property test",
    "tests/test_plant.py::test_constant_force_settles_on_the_steady_state_curve":
        "a long property test",
    "tests/test_plant_models.py::test_random_gms_plants_agree_between_engines":
        "a long property test",
    "tests/test_plant_models.py::test_random_elasto_plastic_plants_agree_between_engines":
        "a long property test",
    # a fresh Python each (import, numba's kernel loaded from its cache)
    "tests/test_cli.py::test_no_command_prints_help_and_exits_zero": "a fresh Python",
    "tests/test_cli.py::test_unknown_command_exits_nonzero": "a fresh Python",
    "tests/test_thesis.py::test_cli_help_exits_zero": "a fresh Python",
    "tests/test_engine.py::test_importing_frictionlib_compiles_nothing": "a fresh Python",
    # long simulations or sweeps
    "tests/test_reliability.py::test_streamed_and_segmented_records_equal_the_record_of_one":
        "long runs streamed to disk in both engines",
    "tests/test_plant_models.py::test_every_sensing_option_runs_the_new_plants_in_both":
        "every sensing option on every plant in both engines",
    "tests/test_studies_beyond_lugre.py::test_cycle_energy_of_one_maxwell_element_is_analytic":
        "fine hysteresis cycles",
    "tests/test_studies_beyond_lugre.py::test_inner_loops_close_for_gms_not_for_lugre":
        "fine hysteresis cycles",
    "frictionlib/studies/beyond_lugre.py::frictionlib.studies.beyond_lugre.cycle_energy":
        "fine hysteresis cycles (a doctest)",
    "tests/test_studies_compensators.py::test_example_runs_are_the_tables_runs":
        "the compensator benchmark's example runs",
    "tests/test_studies_compensators.py::test_spread_and_verdicts_on_the_tiny_result":
        "a compensator benchmark",
    "tests/test_benchmark.py::test_search_": "a tuning search of the benchmark",
    "tests/test_exercises.py::test_messages_never_reveal_the_solution": "every exercise's "
                                                                        "solution, computed",
    "tests/test_exercises.py::test_wrong_answer_fails_with_explanation": "every exercise's "
                                                                         "solution, computed",
    "tests/test_exercises.py::test_solution_passes": "every exercise's solution, computed",
    "tests/test_exercises.py::test_worked_solution_computes_the_stored_answer":
        "every worked solution, executed",
    "tests/test_panels.py::test_moving_the_main_control_goes_through_the_callback[coal_map]":
        "the live gain map, recomputed",
    "tests/test_benchmark.py::test_tables_print_sentences_not_sentinels": "a benchmark run",
    "tests/test_benchmark.py::test_main_runs_cover_every_variant_task_and_phase":
        "a benchmark run",
    "tests/test_studies_compensators.py::test_robustness_and_rate_tables": "benchmark sweeps",
    "tests/test_studies_compensators.py::test_example_run_of_the_panel_matches_the_robustness":
        "benchmark sweeps",
    "tests/test_studies_phenomena.py::test_classic_": "the classic parameter set's runs",
    "tests/test_studies_phenomena.py::test_breakaway_falls_with_rate": "break-away sweeps",
    "tests/test_studies_phenomena.py::test_stick_slip_at_the_thesis_settings": "stick-slip runs "
                                                                              "at two sub-steps",
    "tests/test_metrics.py::test_tracking_lag_recovers_a_known_delay": "a long lag search",
    "tests/test_identify.py::test_a_poorly_exciting_record_says_what_it_cannot_determine":
        "an identification",
    "tests/test_widgets.py::test_render_pastes_what_did_not_change_and_matches_a_plain_draw":
        "full and partial redraws compared",
    "tests/test_thesis.py::test_reproduce_on_a_subset_of_pd_rows": "thesis rows reproduced",
    "tests/test_engine_benchmark_controllers.py::test_long_thesis_path_at_5_khz_agrees":
        "the whole thesis path in both engines",
}
#: Module-scoped fixtures whose set-up takes long: every test that uses one is slow.
SLOW_FIXTURES = {
    ("test_course", "handout"): "builds the hand-out (a wheel, every notebook)",
    ("test_course", "graded"): "grades six submissions, each in a fresh kernel",
    ("test_identify", "lab_fit"): "identifies every LuGre parameter of the lab record",
    ("test_identify", "fine_fit"): "identifies every LuGre parameter of a fine record",
    ("test_reliability", "rows"): "the issue's table, run in a fresh Python",
    ("test_plant", "radau_open_loop"): "Radau references",
    ("test_plant", "radau_pd"): "Radau references",
    ("test_simulate", "spring_pull"): "a 30 s spring pull at 1 kHz",
    ("test_benchmark", "tiny"): "a small compensator benchmark, run",
    ("test_studies_compensators", "tiny"): "a small compensator benchmark, run",
}


def _slow_reason(item):
    """Why ``item`` is slow (:data:`SLOW_TESTS`, :data:`SLOW_FIXTURES`), or None."""
    for prefix, why in SLOW_TESTS.items():
        if item.nodeid.startswith(prefix):
            return why
    info = getattr(item, "_fixtureinfo", None)
    for name, defs in (info.name2fixturedefs.items() if info else ()):
        for d in defs:
            why = SLOW_FIXTURES.get((getattr(d.func, "__module__", None), name))
            if why:
                return why
    if _is_notebook_execution(item):
        return "executes a notebook"
    if _in_browser(item):
        return "JupyterLab in Chromium"
    return None


def _module_fixture_group(item):
    """The module's name when the item uses a module/session fixture defined in its module."""
    info = getattr(item, "_fixtureinfo", None)
    module = getattr(item, "module", None)
    if info is None or module is None:
        return None
    for defs in info.name2fixturedefs.values():
        for d in defs:
            if d.scope in ("module", "session", "package") and \
                    getattr(d.func, "__module__", None) == module.__name__:
                return module.__name__
    return None


def _is_notebook_execution(item):
    """nbmake's item, or a test that asks for an executed notebook."""
    return getattr(item, "nbmake", False) or "executed" in getattr(item, "fixturenames", ())


def _in_browser(item):
    """A test of tests/browser/: JupyterLab and Chromium (minutes)."""
    return (REPO_ROOT / "tests" / "browser") in Path(str(item.path)).parents


@pytest.hookimpl(tryfirst=True)  # before xdist's own, which reads the groups
def pytest_collection_modifyitems(config, items):
    """Mark notebook executions slow, group module-wide set-ups, and order the work."""
    for item in items:
        if _slow_reason(item):
            item.add_marker(pytest.mark.slow)
        if not any(m.name == "xdist_group" for m in item.iter_markers()):
            group = _module_fixture_group(item)
            if group:
                item.add_marker(pytest.mark.xdist_group(group))

    def rank(item):
        if getattr(item, "nbmake", False):
            return 0  # the notebooks first: both workers execute them side by side
        if item.get_closest_marker("slow"):
            return 1  # then the long groups (browser, book, course, reliability)
        return 2
    items.sort(key=rank)  # stable: collection order within each rank


# -- fixtures -------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def emps_dir():
    """Folder of the EMPS ``.mat`` files; sets $FRICTIONLIB_EMPS_DIR, or skips if absent."""
    from frictionlib.datasets import EMPS_ENV_VAR, EMPS_FILES
    from frictionlib.datasets import emps_dir as configured

    if not os.environ.get(EMPS_ENV_VAR) and SHARED_EMPS.is_dir():
        os.environ[EMPS_ENV_VAR] = str(SHARED_EMPS)
    folder = configured()
    missing = [f for f in EMPS_FILES.values() if not (folder / f).is_file()]
    if missing:
        pytest.skip(f"EMPS benchmark files {missing} not found in {folder}: set "
                    f"${EMPS_ENV_VAR} or put them in data/external/emps/ (see data/README.md)")
    return folder


#: What :func:`frictionlib.widgets.panel` writes into the status line when an update raised.
PANEL_ERROR_MARK = "color:#b00"


@pytest.fixture(scope="session")
def built_panel():
    """``built_panel(name)`` → ``(box, update)`` of ``frictionlib.panels.ALL[name]``, built once.

    One build per panel for the whole session (some builders fit or scan at build time).
    Calling ``update`` directly leaves the widgets alone; a test that moves a widget puts it
    back (see ``tests/test_panels.py``).
    """
    from frictionlib.panels import ALL

    cache = {}

    def build(name):
        if name not in cache:
            cache[name] = ALL[name].build()
        return cache[name]

    return build


@pytest.fixture(scope="module")
def benchmark_cache_dir(tmp_path_factory):
    """A fresh FRICTIONLIB_CACHE_DIR for one test module (the benchmark's disk cache); the
    caller's value is restored afterwards."""
    folder = tmp_path_factory.mktemp("benchmark_cache")
    old = os.environ.get("FRICTIONLIB_CACHE_DIR")
    os.environ["FRICTIONLIB_CACHE_DIR"] = str(folder)
    try:
        yield folder
    finally:
        if old is None:
            os.environ.pop("FRICTIONLIB_CACHE_DIR", None)
        else:
            os.environ["FRICTIONLIB_CACHE_DIR"] = old
