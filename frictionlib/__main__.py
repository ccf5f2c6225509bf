"""``python -m frictionlib``: see :mod:`frictionlib.cli` (``--help`` lists the commands)."""

import sys

from .cli import main

sys.exit(main())
