"""``python -m frictionlib``: see :mod:`frictionlib.cli` (``--help`` lists the commands)."""

import sys

from .cli import main

# Guarded so that importing this module (pytest --doctest-modules, Sphinx autodoc) runs nothing.
if __name__ == "__main__":
    sys.exit(main())
