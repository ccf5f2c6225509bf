"""Sphinx configuration of the book: ``python -m sphinx -W -b html docs docs/_build/html``.

The book has the README, the instructor's guide (``labs.md``), the errata (``errata.md``,
rendered from :mod:`frictionlib.errata`), every notebook executed with its figures, and the
API reference of every public module from its numpydoc docstrings. ``docs/notebooks`` is a
symbolic link to ``../notebooks`` (committed). The build writes only into its output folder
(and its doctree folder, ``<output>/.doctrees`` unless ``-d`` says otherwise): the API pages,
the executed notebooks and myst-nb's files go there (``docs/_ext/frictionlib_docs.py`` says
how). A built page loads nothing from the network: MathJax is served from ``_static/``.
"""

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
# The extension's bytecode would be written into the source tree (docs/_ext/__pycache__).
sys.dont_write_bytecode = True
sys.path.insert(0, str(DOCS / "_ext"))

import frictionlib  # noqa: E402

project = "Friction Compensation Lab"
author = "the Friction Compensation Lab"
copyright = "the Friction Compensation Lab"  # noqa: A001
release = version = frictionlib.__version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax",
              "frictionlib_docs"]
# ``api`` is generated into the output at each build (an old build may have left a copy here).
exclude_patterns = ["_build", "_ext", "api", "notebooks/README.md", "**/.ipynb_checkpoints"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}

# MyST: $…$ and $$…$$ as in the notebooks; headings get anchors for links.
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

# MathJax 3 from the build itself (frictionlib_docs copies it into _static/mathjax/): no CDN.
mathjax_path = "mathjax/tex-mml-chtml.js"
mathjax3_config = {"tex": {"inlineMath": [["\\(", "\\)"]], "displayMath": [["\\[", "\\]"]]}}

# myst-nb reads the executed copies the extension provides (the suite's, or its own): it
# executes nothing itself. No widget JavaScript (it comes from a CDN; the widgets are made
# static before myst-nb sees them).
nb_execution_mode = "off"
nb_merge_streams = True
nb_ipywidgets_js = {}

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
# Light: the figures are drawn on white. (Unset, the theme's script reports "invalid theme
# mode" in the console of every page.)
html_context = {"default_mode": "light"}
html_static_path = []
