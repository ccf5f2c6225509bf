"""Every notebook of the repository is stored with its outputs stripped.

Outputs in a committed notebook go stale (they are not what the code shows today), bloat the
diffs and hide real changes in review; nbmake runs the notebooks in CI, so nothing is lost.
``.pre-commit-config.yaml`` strips them (nbstripout) before a commit; this test catches a
notebook committed without the hook.
"""

import json
import os

import pytest
from conftest import REPO_ROOT

#: Folders never searched: virtual environments, caches, checkpoints, built docs.
SKIP_DIRS = {"build", "_build", "node_modules", "__pycache__"}


def _notebooks():
    found = []
    for folder, dirs, files in os.walk(REPO_ROOT):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d not in SKIP_DIRS)
        found += [os.path.relpath(os.path.join(folder, f), REPO_ROOT)
                  for f in sorted(files) if f.endswith(".ipynb")]
    return found


NOTEBOOKS = _notebooks()


def test_the_notebooks_are_found():
    assert any(p.startswith("notebooks" + os.sep) for p in NOTEBOOKS), NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS)
def test_outputs_are_stripped(path):
    nb = json.loads((REPO_ROOT / path).read_text(encoding="utf-8"))
    dirty = [i for i, cell in enumerate(nb["cells"]) if cell["cell_type"] == "code"
             and (cell.get("outputs") or cell.get("execution_count") is not None)]
    assert not dirty, (f"{path}: code cells {dirty} hold outputs or an execution count; strip "
                       f"them (`nbstripout {path}`, or install the pre-commit hooks)")
    # Saved widget state is an output too (the panels' last values, often megabytes).
    assert "widgets" not in nb.get("metadata", {}), f"{path}: saved widget state in metadata"
