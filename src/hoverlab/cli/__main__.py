"""``python -m hoverlab.cli``."""

import sys

from . import main

sys.exit(main())
