"""The ``navexplain`` command line: parses arguments, calls the library, reports errors.

Each command lives in ``sim/commands/<name>.py`` with a ``HELP`` line, an
``add_arguments(parser)`` and a ``run(args) -> int``. Command modules import heavy
dependencies (PyBullet, imageio) inside ``run``, so start-up stays fast.

Exit codes: 0 success, 2 bad input (one line on stderr), 1 anything else.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from navexplain.planning.errors import NavexplainError, shortened

__all__ = ["COMMANDS", "build_parser", "main", "one_line"]

#: The commands, in the order ``--help`` lists them.
COMMANDS = ("plan", "explain", "ask", "chat", "run", "demo", "execute", "calibrate", "identify",
            "bench")

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT,
                  f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


def one_line(message: str) -> str:
    r"""``message`` on one line: line breaks and other unprintable characters escaped.

    An error message may quote what the user gave (a file name, a region name from a map
    file) and that may hold a line break; stderr still gets exactly one line.

    Example:
        >>> one_line("no such map file 'a\nb'")
        "no such map file 'a\\nb'"
    """
    return "".join(char if char.isprintable() else char.encode("unicode_escape").decode("ascii")
                   for char in message)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of the command ``only`` alone.

    Building one command's parser imports only that command's module, which keeps the
    start-up of a quick command such as ``navexplain plan paper`` short.
    """
    parser = _Parser(prog="navexplain", description="Personalized explanations of a robot's "
                     "path plan, and its execution in a PyBullet simulation.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True,
                                     parser_class=_Parser)
    for name in COMMANDS if only is None else (only,):
        module = importlib.import_module(f"navexplain.sim.cli.commands.{name}")
        sub = commands.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    chosen = argv[0] if argv and argv[0] in COMMANDS else None
    args = build_parser(chosen).parse_args(argv)
    try:
        return int(args.handler(args) or EXIT_OK)
    except NavexplainError as error:
        print(f"navexplain: error: {one_line(str(error))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("navexplain: interrupted; nothing half-written was left behind", file=sys.stderr)
        return EXIT_FAILURE
    except BrokenPipeError:
        return EXIT_FAILURE
    except Exception as error:  # a bug, not the user's mistake: one line, traceback on request
        if os.environ.get("NAVEXPLAIN_DEBUG"):
            raise
        print(f"navexplain: internal error: {type(error).__name__}: "
              f"{shortened(one_line(str(error)), 300)} (set "
              "NAVEXPLAIN_DEBUG=1 for a traceback)", file=sys.stderr)
        return EXIT_FAILURE
