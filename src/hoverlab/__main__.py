"""``python -m hoverlab``: the same command line as ``hoverlab``."""

import sys

from .cli import main

sys.exit(main())
