r"""``navexplain chat``: the paper's dialogue in a terminal, then execution of the final plan.

Preference flags given on the command line fix those elements, and their menus are
skipped; the elements not given are asked with numbered menus. Give all four to go straight
to the explanation. When standard input is not a terminal, one reply is read per line, so
the dialogue can be scripted (``printf '1\\n1\\n1\\n1\\n\\nno\\n' | navexplain chat paper``).
End of input or Ctrl-C before the plan is final: nothing is written, exit code 1. At every
prompt ``help`` says what it takes and ``back`` undoes the last answer; a unique beginning
of a choice picks it ("safe", "land").
"""

from __future__ import annotations

import argparse
import sys

from navexplain.explanation.dialogue.session import Session
from navexplain.planning import load_map
from navexplain.sim.cli.arguments import (
    add_map_argument,
    add_preference_arguments,
    add_seed_argument,
    preset_from_flags,
    transition_model,
)
from navexplain.sim.cli.streams import Terminated
from navexplain.sim.cli.terminal import (
    EndOfInput,
    add_run_arguments,
    finish_run,
    output_folder,
    read_replies,
    talk,
)

HELP = "the interactive dialogue (menus, questions, updates), then execution"

NOT_FINALIZED = "nothing was finalized, executed or written"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``MAP [prefs] [--out DIR] [--seed N] [--force] [--no-gif] [--no-execute]``."""
    add_map_argument(parser)
    add_preference_arguments(parser, asked=True)
    add_seed_argument(parser, "the execution's slip draws")
    add_run_arguments(parser)
    parser.epilog = ("Preference flags fix their element and skip its menu; the others are "
                     "asked. Without --out, files go to a new folder navexplain-out/chat-<time>.")


def run(args: argparse.Namespace) -> int:
    """Talk until the plan is final, write the transcript, execute."""
    grid_map = load_map(args.map)
    preset, model = preset_from_flags(args, grid_map), transition_model(args)
    Session(grid_map, preset, model)  # a preset that does not fit fails before the folder
    with output_folder(args, "chat") as folder:
        try:
            session = talk(lambda: Session(grid_map, preset, model),
                           read_replies(sys.stdin, echo=sys.stdout), sys.stdout)
        except EndOfInput:
            print(f"navexplain: end of input before the plan was final; {NOT_FINALIZED}",
                  file=sys.stderr)
            return 1
        except Terminated:
            raise  # SIGTERM or SIGHUP: main reports it
        except KeyboardInterrupt:
            print(f"\nnavexplain: interrupted; {NOT_FINALIZED}", file=sys.stderr)
            return 1
        finish_run(session, folder, args, "chat", args.seed, sys.stdout)
    return 0
