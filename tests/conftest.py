"""Shared pytest fixtures (keep minimal; add fixtures below)."""

import os
from pathlib import Path

# Every test draws with Agg, set once here before any test module imports pyplot (the panel
# tests render figures; a GUI backend would open windows or fail without a display).
import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent
#: Where the EMPS benchmark files are shared beside the project (see ../shared/data/emps).
SHARED_EMPS = REPO_ROOT.parent / "shared" / "data" / "emps"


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
