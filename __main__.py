"""``python -m navexplain``: the navexplain command line."""

from navexplain.sim.cli import console_main

console_main()
