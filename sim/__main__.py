"""``python -m sim``: the navexplain command line."""

import sys

from sim.cli import main

sys.exit(main())
