"""``python -m letitroll.cli``: the command line, as the ``letitroll`` script runs it."""

import sys

from . import main

sys.exit(main())
