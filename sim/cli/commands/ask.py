"""``navexplain ask``: answer one question about the plan (paper section III-D and beyond)."""

from __future__ import annotations

import argparse

from navexplain.sim.cli.arguments import (
    add_json_argument,
    add_map_argument,
    add_preference_arguments,
    preference_and_plan,
    print_result,
)

HELP = "answer one question about the plan, e.g. \"What if grid 13 were blocked?\""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``MAP [prefs] "QUESTION" [--json]`` (JSON: the answer's text and its structure)."""
    add_map_argument(parser)
    add_preference_arguments(parser)
    parser.add_argument("question", metavar="QUESTION",
                        help="in your own words, e.g. \"Why does the robot move east rather "
                             "than take a different action in grid 12?\", \"why not north at "
                             "12?\", \"why the long way?\", \"why through grid 13?\", "
                             "\"what if 13 is blocked?\", \"how likely within 10 steps?\", "
                             "\"where does it go after grid 12?\"")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Plan, answer and print."""
    from navexplain.explanation import answer

    preference, plan = preference_and_plan(args)
    result = answer(args.question, plan, preference)
    structure = result.to_dict()
    document = {"map": plan.mdp.grid_map.name, "question": args.question,
                "preference": preference.to_dict(), "answer": structure.pop("text"),
                **structure}
    print_result(args, document, result.text)
    return 0
