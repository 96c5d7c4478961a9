"""``navexplain execute``: plan for the preference and execute the plan in PyBullet, no dialogue.

Writes ``trace.json``, ``narration.txt`` and ``run.gif`` (unless ``--no-gif``) into
``--out DIR`` (default: a new folder ``navexplain-out/execute-<UTC time>``). One line per
executed step goes to standard error as the robot moves, then the GIF's frames as they
are rendered (``navexplain.sim.cli.progress``); the result goes to standard output, as
text or, with ``--json``, as one JSON document.
"""

from __future__ import annotations

import argparse

from navexplain.planning import SlipKind
from navexplain.sim.cli.arguments import (
    add_disturbance_arguments,
    add_json_argument,
    add_map_argument,
    add_preference_arguments,
    add_seed_argument,
    positive_integer,
    preference_and_plan,
    print_result,
)

HELP = "plan and execute in PyBullet, no dialogue: trace.json, narration.txt, run.gif"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``MAP [prefs] [--out DIR] [--seed N] [--no-gif] [--force] [--max-steps N] [--json]``."""
    add_map_argument(parser)
    add_preference_arguments(parser)
    parser.add_argument("--out", metavar="DIR",
                        help="the folder for trace.json, narration.txt and run.gif (default: "
                             "a new folder navexplain-out/execute-<time>)")
    add_seed_argument(parser, "the disturbances")
    add_disturbance_arguments(parser)
    parser.add_argument("--no-gif", action="store_true",
                        help="render no run.gif (physics only, much faster)")
    parser.add_argument("--force", action="store_true",
                        help="overwrite the files of an earlier run in --out")
    parser.add_argument("--max-steps", type=positive_integer, default=None, metavar="N",
                        help="stop after N steps if the destination is not reached (default: "
                             "ten times the nominal route, at least 100)")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Plan, execute, narrate, write, report."""
    from navexplain.sim.cli.progress import StderrProgress
    from navexplain.sim.cli.terminal import output_folder
    from navexplain.sim.disturbances import load_parameters
    from navexplain.sim.execution import execute_plan

    preference, plan = preference_and_plan(args)
    parameters = load_parameters(args.params)
    grid_map = plan.mdp.grid_map
    with output_folder(args, "execute") as folder:
        result = execute_plan(plan, preference, folder, args.seed, gif=not args.no_gif,
                              progress=StderrProgress(), max_steps=args.max_steps,
                              noise_scale=args.noise_scale, parameters=parameters)
    slips = sum(step.outcome.slip is not SlipKind.INTENDED for step in result.steps)
    bumps = sum(step.outcome.bump for step in result.steps)
    narration = [line for line in result.narration if line is not None]
    document = {
        "map": grid_map.name,
        "seed": args.seed,
        "noise_scale": args.noise_scale,
        "preference": preference.to_dict(),
        "reached_destination": result.reached_destination,
        "steps_taken": len(result.steps),
        "slips": slips,
        "bumps": bumps,
        "simulated_time": round(result.simulated_time, 4),
        "frames": result.frame_count,
        "narration": narration,
        "files": {name: str(path) for name, path in sorted(result.files.items())},
        "steps": [step.to_dict() for step in result.steps],
    }
    arrival = "reached the destination" if result.reached_destination else (
        "did not reach the destination")
    text = "\n".join([
        f"map {grid_map.name}, preference {preference}, seed {args.seed}: the robot {arrival} "
        f"in {len(result.steps)} steps ({slips} slipped, {bumps} of them bumps), "
        f"{result.simulated_time:.1f} simulated seconds",
        *(f"  {line}" for line in narration),
        "wrote " + ", ".join(str(path) for _, path in sorted(result.files.items())),
    ])
    print_result(args, document, text)
    return 0 if result.reached_destination else 1
