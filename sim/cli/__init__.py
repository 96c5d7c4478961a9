"""The ``navexplain`` command-line app: entry point, commands, terminal dialogue, run folders.

The app imports the library (``navexplain.planning``, ``navexplain.explanation``,
``navexplain.sim``); nothing in the library imports the app.
"""

from navexplain.sim.cli.main import build_parser, console_main, main

__all__ = ["build_parser", "console_main", "main"]
