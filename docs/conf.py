"""Sphinx configuration of the book: ``python -m sphinx -W -b html docs docs/_build/html``.

The book has the README, the instructor's guide (``labs.md``), the errata (generated from
:mod:`frictionlib.errata`), every notebook executed once and cached (myst-nb with
jupyter-cache in ``docs/_build/.jupyter_cache``: a notebook runs again only when its code
changes), and the API reference of every public module from its numpydoc docstrings
(pages generated into ``docs/api/`` at each build). The notebooks are not copied:
``docs/notebooks`` is a symbolic link to ``../notebooks`` (committed). Everything builds
offline.
"""

import os
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

import frictionlib_docs  # noqa: E402

import frictionlib  # noqa: E402

# The kernels that execute the notebooks inherit this environment: with MPLBACKEND=Agg (as
# headless CI sometimes sets) they would draw no inline figure.
os.environ.pop("MPLBACKEND", None)
# ... and an IPython profile whose startup lets a panel show its figure as a PNG on the static
# page (docs/_ext/ipython_startup/); the profile lives under _build, not in the sources.
_ipython = DOCS / "_build" / "ipython"
(_ipython / "profile_default" / "startup").mkdir(parents=True, exist_ok=True)
for _f in (DOCS / "_ext" / "ipython_startup").glob("*.py"):
    shutil.copy2(_f, _ipython / "profile_default" / "startup" / _f.name)
os.environ["IPYTHONDIR"] = str(_ipython)

frictionlib_docs.write_errata(DOCS / "errata.md")
frictionlib_docs.write_api_pages(DOCS / "api")

project = "Friction Compensation Lab"
author = "the Friction Compensation Lab"
copyright = "the Friction Compensation Lab"  # noqa: A001
release = version = frictionlib.__version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax",
              "frictionlib_docs"]
exclude_patterns = ["_build", "_ext", "notebooks/README.md", "**/.ipynb_checkpoints"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}

# MyST: $…$ and $$…$$ as in the notebooks; headings get anchors for links.
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

# myst-nb: execute each notebook once and cache it; a notebook that raises fails the build.
nb_execution_mode = "cache"
nb_execution_cache_path = str(DOCS / "_build" / ".jupyter_cache")
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
# A panel's static figure (the PNG above) instead of a widget view that needs a live kernel.
nb_mime_priority_overrides = [("html", "image/png", 0),
                              ("html", "application/vnd.jupyter.widget-view+json", None)]

# autodoc + napoleon read the numpydoc docstrings.
autodoc_default_options = {"members": True, "undoc-members": True, "no-value": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True
napoleon_use_rtype = False

# The docstrings' type fields name things in words ("(friction, cart)", "str or reference"),
# and Sphinx links each word to any attribute of that name: where several classes have one
# (``LabPlant.friction``, ``Identification.friction``) it warns of an ambiguous target. Those
# words were never meant as links; every other warning stays an error under -W.
suppress_warnings = ["ref.python"]

html_theme = "pydata_sphinx_theme"
html_title = "Friction Compensation Lab"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
}
html_static_path = []
