"""``navexplain identify``: estimate the transition model of the robot as simulated.

Runs single-move trials under a calibration (optionally on a floor of another friction),
prints each outcome's probability with a 95 % interval, and writes the identified model as
a model file that ``plan``, ``explain``, ``ask``, ``execute`` and ``chat`` read with
``--model FILE`` (``navexplain.sim.identification``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from navexplain.planning import load_map
from navexplain.planning.errors import NavexplainError
from navexplain.sim.cli.arguments import (
    add_disturbance_arguments,
    add_json_argument,
    add_seed_argument,
    noise_scale,
    print_result,
)

HELP = "estimate the simulated robot's transition model from trials; write a model file"


class IdentifyError(NavexplainError):
    """The output file exists (without ``--force``)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--params FILE] [--friction MU] [--trials N] [--out FILE] [--json] ...``."""
    add_disturbance_arguments(parser)
    parser.add_argument("--friction", type=noise_scale, default=None, metavar="MU",
                        help="the floor's Coulomb friction coefficient (default: 1.0, rubber "
                             "on a hard floor; e.g. 0.4 for a slippery one)")
    parser.add_argument("--trials", type=int, default=2000,
                        help="how many single-move trials (default: 2000)")
    add_seed_argument(parser, "every random choice")
    parser.add_argument("--map", default=None, metavar="MAP",
                        help="run the trials on this map (default: a 6x6 room with two "
                             "obstacles)")
    parser.add_argument("--out", metavar="FILE", default="identified-model.toml",
                        help="the model file to write (default: identified-model.toml)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out FILE")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Identify, report, write the model file."""
    from navexplain.sim.cli.progress import StderrProgress
    from navexplain.sim.disturbances import load_parameters
    from navexplain.sim.identification import identify, save_model

    out = Path(args.out)
    if out.exists() and not args.force:
        raise IdentifyError(f"--out: '{out}' exists; pass --force to overwrite it, or name "
                            "another file")
    parameters = load_parameters(args.params)
    grid_map = load_map(args.map) if args.map else None

    result = identify(args.trials, args.seed, parameters, args.friction, args.noise_scale,
                      grid_map, progress=StderrProgress())
    model = result.model
    save_model(result, out, note=args.params or "shipped calibration")
    intervals = result.intervals
    rows = [f"  {label:<9}{count:>7}{result.frequencies[label]:>9.3f}   "
            f"[{intervals[label][0]:.3f}, {intervals[label][1]:.3f}]"
            for label, count in result.counts.items()]
    friction = 1.0 if args.friction is None else args.friction
    text = "\n".join([
        f"{result.trials} single-move trials, floor friction {friction:g}, noise scale "
        f"{args.noise_scale:g}, seed {args.seed}: {result.simulated_time:.0f} simulated "
        f"seconds in {result.wall_seconds:.1f} s; {result.contacts} touched an obstacle or "
        "wall",
        f"  {'outcome':<9}{'count':>7}{'p':>9}   95% interval",
        *rows,
        f"identified model: success probability {model.success_probability:.3f}, split "
        f"{model.stay_weight:.3f}:{model.left_weight:.3f}:{model.right_weight:.3f}:"
        f"{model.back_weight:.3f} (stay:left:right:back)",
        f"wrote {out} (plan with it: --model {out})",
    ])
    document = {"seed": args.seed, **result.to_dict(), "file": str(out)}
    print_result(args, document, text)
    return 0
