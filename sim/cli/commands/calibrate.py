"""``navexplain calibrate``: measure the simulator's slip against the MDP's transition model.

Runs single-step physics trials on open cells and tests the observed outcome counts
against the model with a chi-square test (``navexplain.sim.calibration``). Exit code 0 when the fit
is good, 1 when the p-value falls below the significance level.
"""

from __future__ import annotations

import argparse

from navexplain.planning import SlipKind, TransitionModel, load_map
from navexplain.planning.errors import NavexplainError
from navexplain.sim.cli.arguments import add_json_argument, add_seed_argument, print_result

HELP = "measure the simulator's slip against the MDP (chi-square test)"

_SPLIT_KINDS = (SlipKind.STAY, SlipKind.LEFT, SlipKind.RIGHT, SlipKind.BACK)


class TransitionModelError(NavexplainError):
    """``--success-probability`` or ``--split`` is not a valid transition model."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--trials N] [--seed N] [--success-probability P] [--split S:L:R:B] [--map MAP]``."""
    parser.add_argument("--trials", type=int, default=1000,
                        help="how many single-step trials (default: 1000)")
    add_seed_argument(parser, "every random choice")
    parser.add_argument("--success-probability", type=float, default=0.8, metavar="P",
                        help="the model's probability of the intended move (default: 0.8)")
    parser.add_argument("--split", default="1:1:1:1", metavar="S:L:R:B",
                        help="relative weights of stay, left, right and back in the rest "
                             "(default: 1:1:1:1, an even split)")
    parser.add_argument("--map", default=None, metavar="MAP",
                        help="run the trials on this map's open cells (default: an open 5x5 "
                             "room)")
    add_json_argument(parser)


def parse_model(success_probability: float, split: str) -> TransitionModel:
    """The transition model of ``--success-probability`` and ``--split``.

    Raises:
        TransitionModelError: for a split that is not four non-negative numbers, or a
            probability outside (0, 1].
    """
    parts = split.split(":")
    try:
        weights = [float(part) for part in parts]
    except ValueError:
        weights = []
    if len(weights) != len(_SPLIT_KINDS):
        raise TransitionModelError(f"--split: expected four numbers STAY:LEFT:RIGHT:BACK such "
                                   f"as 1:1:1:1, got '{split}'")
    try:
        return TransitionModel(success_probability, *weights)
    except ValueError as error:
        raise TransitionModelError(f"--success-probability/--split: {error}") from None


def run(args: argparse.Namespace) -> int:
    """Calibrate and report; exit 1 on a bad fit."""
    from navexplain.sim.calibration import SIGNIFICANCE, calibrate
    from navexplain.sim.cli.progress import StderrProgress

    model = parse_model(args.success_probability, args.split)
    grid_map = load_map(args.map) if args.map else None
    result = calibrate(args.trials, args.seed, model, grid_map, progress=StderrProgress())
    expected = result.expected
    rows = [f"  {'outcome':<9}{'observed':>9}{'expected':>10}{'model p':>9}"]
    rows += [f"  {slip.value:<9}{result.observed[slip]:>9}{expected[slip]:>10.1f}"
             f"{result.probabilities[slip]:>9.3f}" for slip in SlipKind]
    verdict = ("good fit" if result.is_good_fit
               else f"BAD FIT: the physics do not follow the model (p < {SIGNIFICANCE})")
    text = "\n".join([
        f"{result.trials} single-step trial{'' if result.trials == 1 else 's'} on "
        f"{len(result.cells)} open cell{'' if len(result.cells) == 1 else 's'}, seed "
        f"{args.seed}: {result.simulated_time:.0f} simulated seconds in "
        f"{result.wall_seconds:.1f} s",
        *rows,
        f"chi2 = {result.chi2:.3f} with {result.degrees_of_freedom} degrees of freedom, "
        f"p-value = {result.p_value:.4f}: {verdict}",
    ])
    document = {"seed": args.seed, **result.to_dict()}
    print_result(args, document, text)
    return 0 if result.is_good_fit else 1
