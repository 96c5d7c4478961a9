"""``python -m navexplain``: the navexplain command line."""

import sys

from navexplain.sim.cli import main

sys.exit(main())
