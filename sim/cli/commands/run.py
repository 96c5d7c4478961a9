"""``navexplain run``: the dialogue from a session file, headless, then execution."""

from __future__ import annotations

import argparse
import sys

from navexplain.explanation.dialogue.session_file import load_session_file, play
from navexplain.sim.cli.terminal import add_run_arguments, finish_run, output_folder, turn_printer

HELP = "a headless dialogue from a session file (JSON), then execution"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``SESSION.json [--out DIR] [--force] [--no-gif] [--no-execute]``."""
    parser.add_argument("session", metavar="SESSION.json",
                        help="a session file: map, seed, preference and steps (see the spec)")
    add_run_arguments(parser)
    parser.epilog = "Without --out, files go to a new folder navexplain-out/run-<time>."


def run(args: argparse.Namespace) -> int:
    """Validate the file, play its dialogue, write the transcript, execute."""
    session_file = load_session_file(args.session)
    with output_folder(args, "run") as folder:
        session = play(session_file, turn_printer(sys.stdout))
        finish_run(session, folder, args, "run", session_file.seed, sys.stdout,
                   source=session_file.source)
    return 0
