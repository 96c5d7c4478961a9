"""``navexplain run``: the dialogue from a session file, headless, then execution.

SESSION is a session file's path or a bundled session's name (``assets/sessions/``), as
MAP is for maps: ``navexplain run hard-yes`` plays ``assets/sessions/hard-yes.json``.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys

from navexplain.explanation.dialogue.session_file import (
    SessionFileError,
    load_session_file,
    play,
)
from navexplain.sim.cli.terminal import add_run_arguments, finish_run, output_folder, turn_printer

HELP = "a headless dialogue from a session file (JSON) or a bundled session, then execution"

#: What a bundled session's name looks like (a file name without ``.json``).
_NAME = re.compile(r"[a-z0-9][a-z0-9-]*")


def bundled_session_names() -> list[str]:
    """The names of the bundled sessions, sorted (``paper-demo``, ``hard-yes``, ...)."""
    from navexplain.assets import asset_path

    return sorted(entry.name.removesuffix(".json") for entry in asset_path("sessions").iterdir()
                  if entry.name.endswith(".json"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``SESSION [--out DIR] [--force] [--no-gif] [--no-execute]``."""
    parser.add_argument("session", metavar="SESSION",
                        help="a session file (JSON, see below) or a bundled session's name: "
                             f"{', '.join(bundled_session_names())}")
    add_run_arguments(parser)
    parser.epilog = (
        'A session file: {"map": "paper", "seed": 7, "preference": {"objective": "shortest", '
        '"locality": "segment:landmark-destination"}, "steps": [{"ask": "What does the robot '
        'do in grid 12?"}, {"update": {"objective": "safest"}, "confirm": "yes"}, {"finish": '
        'true}]}. "map" is a bundled map or a path (beside the session file first); preference '
        "elements left out take their defaults; each update's confirm answers the conflict's "
        "question. Without --out, files go to a new folder navexplain-out/run-<time>.")


def load_session(name_or_path: str):
    """The session file at ``name_or_path``, or the bundled session of that name.

    Raises:
        SessionFileError: for a name that is neither a file nor a bundled session (with the
            nearest bundled names), or a file that is not a valid session file.
    """
    from pathlib import Path

    from navexplain.assets import asset_path
    from navexplain.planning.errors import shortened

    path = Path(name_or_path)
    try:
        exists = path.exists()
    except OSError:  # a name longer than the system allows: load_session_file says so
        exists = True
    if exists or not _NAME.fullmatch(name_or_path):
        return load_session_file(path)
    bundled = asset_path("sessions", f"{name_or_path}.json")
    if bundled.is_file():
        return load_session_file(bundled, source=f"{name_or_path}.json")
    names = bundled_session_names()
    hints = difflib.get_close_matches(name_or_path, names, n=2)
    hint = f"did you mean {' or '.join(repr(name) for name in hints)}? " if hints else ""
    raise SessionFileError(f"no session file or bundled session named "
                           f"'{shortened(name_or_path, 60)}'; {hint}the bundled sessions are "
                           f"{', '.join(names)}")


def run(args: argparse.Namespace) -> int:
    """Validate the file, play its dialogue, write the transcript, execute."""
    session_file = load_session(args.session)
    with output_folder(args, "run") as folder:
        session = play(session_file, turn_printer(sys.stdout))
        finish_run(session, folder, args, "run", session_file.seed, sys.stdout,
                   source=session_file.source)
    return 0
