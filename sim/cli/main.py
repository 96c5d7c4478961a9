"""The ``navexplain`` command line: parses arguments, calls the library, reports errors.

Each command lives in ``sim/commands/<name>.py`` with a ``HELP`` line, an
``add_arguments(parser)`` and a ``run(args) -> int``. Command modules import heavy
dependencies (PyBullet, imageio) inside ``run``, so start-up stays fast.

Exit codes: 0 success, 2 bad input (one line on stderr), 1 anything else (Ctrl-C
included), 128 + the signal's number when stopped by SIGTERM (143) or SIGHUP (129). Every
error is one line of at most about 300 characters (long names in it are shortened).
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import errno
import importlib
import os
import sys
import threading
from typing import NoReturn

from navexplain import __version__
from navexplain.planning.errors import NavexplainError, shortened
from navexplain.sim.cli.streams import Terminated, repair_standard_streams, stop_signals_interrupt
from navexplain.sim.output import write_error

__all__ = ["COMMANDS", "LINE_LIMIT", "build_parser", "console_main", "error_line", "main",
           "one_line"]

#: The commands, in the order ``--help`` lists them.
COMMANDS = ("plan", "explain", "ask", "chat", "run", "demo", "execute", "calibrate", "identify",
            "bench", "study")

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2

#: The longest error line printed (the message's middle is elided beyond this).
LINE_LIMIT = 299


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, error_line(self.prog, message, suffix=f" (see {self.prog} "
                                                                         "--help)") + "\n")


def error_line(prog: str, message: str, kind: str = "error", suffix: str = "") -> str:
    """``prog: kind: message suffix`` on one line of at most ``LINE_LIMIT`` characters.

    The message's middle is elided when the line would be longer: its start (what is
    wrong) and its end (what to do) are kept.
    """
    head = f"{prog}: {kind}: "
    room = LINE_LIMIT - len(head) - len(suffix) - len("...")
    return head + shortened(one_line(message), room) + suffix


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
    parser.add_argument("-V", "--version", action="version", version=f"navexplain {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True,
                                     parser_class=_Parser)
    for name in COMMANDS if only is None else (only,):
        module = importlib.import_module(f"navexplain.sim.cli.commands.{name}")
        sub = commands.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.set_defaults(handler=module.run)
    return parser


def _without_huge_pages() -> None:
    """NumPy's transparent huge pages off for this run, unless ``NUMPY_MADVISE_HUGEPAGE`` is set.

    NumPy asks Linux for huge pages for every large array; where the kernel compacts
    memory to find them (``defrag`` on ``madvise``, the default) a fresh array pays for
    that when first written: on this project's machine a new 32 MB array took 0.4 s
    with them and 15 ms without, and a 1000x1000 plan makes dozens, while the sweeps ran
    as fast either way (10 sweeps of a 1000x1000 policy: 0.11 s both). The command line
    owns its process and turns them off; the library leaves NumPy as it finds it (set
    ``NUMPY_MADVISE_HUGEPAGE=0`` before starting Python for the same gain).
    """
    if "NUMPY_MADVISE_HUGEPAGE" in os.environ:
        return
    import numpy as np

    core = getattr(np, "_core", None) or getattr(np, "core", None)
    setter = getattr(getattr(core, "multiarray", None), "_set_madvise_hugepage", None)
    if setter is not None:
        setter(False)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module's docstring)."""
    repair_standard_streams()
    _without_huge_pages()
    argv = sys.argv[1:] if argv is None else list(argv)
    chosen = argv[0] if argv and argv[0] in COMMANDS else None
    with stop_signals_interrupt():
        try:
            args = build_parser(chosen).parse_args(argv)
            code = int(args.handler(args) or EXIT_OK)
            sys.stdout.flush()  # a full disk or a file-size limit shows here, not at exit
            return code
        except NavexplainError as error:
            _say(error_line("navexplain", str(error)))
            return EXIT_BAD_INPUT
        except OSError as error:
            if error.filename is not None or error.errno not in _STREAM_ERRORS:
                raise
            _say(error_line("navexplain", str(write_error("standard output", error))))
            _discard_stdout()
            return EXIT_BAD_INPUT
        except Terminated as stop:
            _say(f"navexplain: stopped by {stop}; nothing half-written was left behind")
            return stop.exit_code
        except KeyboardInterrupt:
            _say("navexplain: interrupted; nothing half-written was left behind")
            return EXIT_FAILURE
        except BrokenPipeError:
            return EXIT_FAILURE
        except Exception as error:  # a bug, not the user's mistake: one line, traceback asked
            if os.environ.get("NAVEXPLAIN_DEBUG"):
                raise
            _say(error_line("navexplain", f"{type(error).__name__}: {error}", "internal error",
                            " (set NAVEXPLAIN_DEBUG=1 for a traceback)"))
            return EXIT_FAILURE


def console_main() -> NoReturn:
    """The ``navexplain`` program (console script, ``python -m navexplain``): ``main()``, exit.

    Once the command is done, the atexit handlers run and the standard streams are
    flushed, and the process ends without the interpreter's teardown (``os._exit``):
    with Numba's compiled kernels loaded that teardown took 0.18-0.3 s (LLVM's and
    Numba's objects freed one by one), more than planning a 500x500 map. Nothing of ours
    needs it: files are written and closed in ``with`` blocks, a run folder's lock goes
    with the process. Where a thread that is not a daemon still runs (none of ours is),
    the ordinary exit waits for it instead; daemon threads (a progress timer cancelled
    a moment ago) it would not wait for either.
    """
    code = main()
    if any(thread.is_alive() and not thread.daemon and thread is not threading.main_thread()
           for thread in threading.enumerate()):
        sys.exit(code)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()
    os._exit(code)


#: Errors of a write to standard output that the user can fix (where it is redirected).
_STREAM_ERRORS = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)


def _discard_stdout() -> None:
    """Point standard output at the null device, so the exit's flush fails no second time."""
    with contextlib.suppress(OSError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), 1)


def _say(line: str) -> None:
    """Print ``line`` on stderr; a stderr that cannot be written (a closed pipe) is let be."""
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr, flush=True)
