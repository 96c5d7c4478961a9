"""``navexplain explain``: the explanation sentences of a plan (Algorithm 1), or the baseline."""

from __future__ import annotations

import argparse

from navexplain.sim.cli.arguments import (
    add_json_argument,
    add_map_argument,
    add_preference_arguments,
    long_job,
    preference_and_plan,
    print_result,
)

HELP = "the explanation sentences of the plan, worded for the preference"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``MAP [prefs] [--coverage nominal|contingency] [--verbatim] [--basic] [--json]``."""
    add_map_argument(parser)
    add_preference_arguments(parser)
    parser.add_argument("--coverage", default="nominal", choices=("nominal", "contingency"),
                        help="explain the nominal route, or also every state the robot can "
                             "slip into (marked off-route); default: nominal")
    parser.add_argument("--verbatim", action="store_true",
                        help="one sentence per state, exactly as the paper's Algorithm 1 "
                             "prints it (default: a run of states that read the same is told "
                             "once)")
    parser.add_argument("--basic", action="store_true",
                        help="the study's baseline instead: one statement of the robot's "
                             "actions, without reasoning, not personalized")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Plan, explain and print."""
    from navexplain.explanation import Coverage, basic_explanation, explain
    from navexplain.sim.cli.commands.plan import plan_document

    preference, plan = preference_and_plan(args)
    document = long_job("computing the route's statistics", lambda: plan_document(plan),
                        plan.mdp.grid_map)
    document["preference"] = preference.to_dict()
    if args.basic:
        text = basic_explanation(plan)
        document.update(basic=True, sentences=[text])
        print_result(args, document, text)
        return 0
    coverage = Coverage(args.coverage)
    explanation = explain(plan, preference, coverage, verbatim=args.verbatim)
    sentences = explanation.texts()
    document.update(basic=False, coverage=coverage.value, verbatim=args.verbatim,
                    sentences=sentences,
                    sentence_states=[list(sentence.states) for sentence in explanation.sentences])
    if not explanation.is_empty:
        text = str(explanation)
    else:
        text = (f"Nothing to explain: no state of the {preference.objective.value} plan's "
                f"{'route' if coverage is Coverage.NOMINAL else 'walk'} matches locality "
                f"{preference.locality} with specificity {preference.specificity.value}.")
    print_result(args, document, text)
    return 0
