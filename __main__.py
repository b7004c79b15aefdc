"""``python -m letitroll``: the command line, as the ``letitroll`` script runs it."""

import sys

from .cli import main

sys.exit(main())
