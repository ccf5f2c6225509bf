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
#: The nbmake cell timeout when the nbmake plugin's option is not there [s] (pyproject: 120).
DEFAULT_TIMEOUT = 120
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


def _run_copy(source, timeout, kernel):
    """Execute a copy of ``source`` in :data:`EXECUTED` with nbmake; save it and its error."""
    target = EXECUTED / source.name
    shutil.copy2(source, target)
    with frictionlib_docs.kernel_environment():
        result = _ORIGINAL_EXECUTE(nb_run.NotebookRun(target, timeout, kernel=kernel))
    import nbformat

    nbformat.write(result.nb, target)
    error = None if result.error is None else {
        "summary": result.error.summary, "trace": result.error.trace,
        "failing_cell_index": result.error.failing_cell_index}
    (EXECUTED / f"{source.stem}.error.json").write_text(json.dumps(error), encoding="utf-8")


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


def pytest_collection_modifyitems(config, items):
    """Mark notebook executions slow, group module-wide set-ups, and order the work."""
    for item in items:
        if _is_notebook_execution(item) or _in_browser(item):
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
