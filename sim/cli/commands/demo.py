"""``navexplain demo``: the paper's example dialogue end to end, then execution and a GIF.

Plays ``assets/sessions/paper-demo.json`` (the spec's example session on the paper map):
the explanation of the shortest route from the landmark to the destination, the paper's
question and answer, a soft update, a hard update answered "no" and then "yes", and the
finalized safest plan executed in PyBullet.
"""

from __future__ import annotations

import argparse
import sys

from navexplain.explanation.dialogue.session_file import load_session_file, play
from navexplain.sim.cli.terminal import add_run_arguments, finish_run, output_folder, turn_printer

HELP = "the paper's example end to end: dialogue, execution, GIF"

#: The bundled session the demo plays.
DEMO_SESSION = "paper-demo.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--out DIR] [--force] [--no-gif] [--no-execute]``."""
    add_run_arguments(parser)
    parser.epilog = "Without --out, files go to a new folder navexplain-out/demo-<time>."


def run(args: argparse.Namespace) -> int:
    """Play the demo session and say where its files are."""
    from navexplain.assets import asset_path

    session_file = load_session_file(asset_path("sessions") / DEMO_SESSION)
    with output_folder(args, "demo") as folder:
        session = play(session_file, turn_printer(sys.stdout))
        finish_run(session, folder, args, "demo", session_file.seed, sys.stdout,
                   source=DEMO_SESSION)
        updates = ", ".join(f"{record.conflict.kind.value} "
                            f"({'yes' if record.confirmed else 'no'})"
                            for record in session.updates)
        watch = (f"open {folder / 'run.gif'} to watch the robot and "
                 if (folder / "run.gif").is_file() else "")
        print(f"Demo done: {len(session.updates)} updates ({updates}) and "
              f"{len(session.plans)} plans; {watch}read {folder / 'transcript.json'} for the "
              "whole dialogue.")
    return 0
