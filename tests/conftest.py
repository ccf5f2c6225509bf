"""Shared pytest fixtures (keep minimal; add fixtures below)."""

import os
from pathlib import Path

import pytest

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
