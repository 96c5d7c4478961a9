"""``navexplain calibrate``: validate the disturbances against the MDP, or fit them to it.

Plain ``calibrate [--params FILE]`` runs single-move physics trials on seeds no fit uses,
on open cells and on cells next to obstacles and walls, and tests the observed outcome
counts against the model with a chi-square test (``navexplain.sim.calibration``). Exit
code 0 when the fit is good, 1 when it is bad.

``calibrate --fit --params FILE`` fits the disturbances' rates to the model of
``--success-probability`` and ``--split`` (progress on standard error), writes FILE, and
then validates it the same way.
"""

from __future__ import annotations

import argparse

from navexplain.planning import SlipKind, TransitionModel, load_map
from navexplain.planning.errors import NavexplainError
from navexplain.sim.cli.arguments import (
    add_disturbance_arguments,
    add_json_argument,
    add_seed_argument,
    print_result,
)

HELP = "validate the simulator's disturbances against the MDP (chi-square), or --fit them"

_SPLIT_KINDS = (SlipKind.STAY, SlipKind.LEFT, SlipKind.RIGHT, SlipKind.BACK)


class TransitionModelError(NavexplainError):
    """``--success-probability`` or ``--split`` is not a valid transition model."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--fit] [--params FILE] [--trials N] [--seed N] [--success-probability P] ...``."""
    parser.add_argument("--fit", action="store_true",
                        help="fit the disturbance rates to the model and write them to "
                             "--params FILE, then validate them")
    add_disturbance_arguments(parser)
    parser.add_argument("--trials", type=int, default=1000,
                        help="how many validation trials (default: 1000)")
    parser.add_argument("--fit-trials", type=int, default=None, metavar="N",
                        help="how many trials the fit measures (default: 2500)")
    add_seed_argument(parser, "every random choice")
    parser.add_argument("--success-probability", type=float, default=None, metavar="P",
                        help="the model's probability of the intended move (default: the "
                             "model the calibration file was fitted to, else 0.8)")
    parser.add_argument("--split", default=None, metavar="S:L:R:B",
                        help="relative weights of stay, left, right and back in the rest "
                             "(default: as the calibration file, else 1:1:1:1)")
    parser.add_argument("--map", default=None, metavar="MAP",
                        help="run the trials on this map (default: a 6x6 room with two "
                             "obstacles)")
    parser.add_argument("--force", action="store_true",
                        help="with --fit, overwrite an existing --params FILE")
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


def _model(args: argparse.Namespace, recorded: TransitionModel | None) -> TransitionModel:
    """The model of the flags, falling back on the calibration's recorded model, then 0.8."""
    base = recorded or TransitionModel()
    probability = (base.success_probability if args.success_probability is None
                   else args.success_probability)
    split = args.split or ":".join(repr(weight) for weight in (
        base.stay_weight, base.left_weight, base.right_weight, base.back_weight))
    return parse_model(probability, split)


def run(args: argparse.Namespace) -> int:
    """Fit (with ``--fit``), validate, report; exit 1 on a bad fit."""
    from pathlib import Path

    from navexplain.sim.calibration import FIT_TRIALS, fit, validate
    from navexplain.sim.cli.progress import StderrProgress
    from navexplain.sim.disturbances import load_parameters, save_parameters

    grid_map = load_map(args.map) if args.map else None
    parameters = load_parameters(None if args.fit else args.params)
    model = _model(args, None if args.fit else parameters.model)
    lines = []
    document: dict = {"seed": args.seed}
    if args.fit:
        if args.params is None:
            raise TransitionModelError("--fit needs --params FILE: the calibration file to "
                                       "write (the shipped one is not overwritten)")
        target = Path(args.params)
        if target.exists() and not args.force:
            raise TransitionModelError(f"--params: '{target}' exists; pass --force to "
                                       "overwrite it, or name another file")
        fitted = fit(model, args.seed, parameters, args.fit_trials or FIT_TRIALS, grid_map,
                     progress=StderrProgress())
        parameters = fitted.parameters
        save_parameters(parameters, target)
        rates = parameters.rate_table
        lines.append(f"fitted {fitted.trials} trials in {fitted.wall_seconds:.1f} s; rates "
                     "per move: " + ", ".join(f"{name} {rate:.4f}"
                                              for name, rate in rates.items()))
        lines.append(f"wrote {target}")
        document["fit"] = {"trials": fitted.trials, "rates": rates, "file": str(target),
                           "conversion": fitted.conversion,
                           "wall_seconds": round(fitted.wall_seconds, 3)}
    result = validate(args.trials, args.seed, parameters, model, grid_map, args.noise_scale,
                      progress=StderrProgress())
    lines += _report(result, model, args)
    document.update(result.to_dict())
    print_result(args, document, "\n".join(lines))
    return 0 if result.is_good_fit else 1


def _count(number: int, noun: str) -> str:
    """``1 trial``, ``2 trials``."""
    return f"{number} {noun}{'' if number == 1 else 's'}"


def _report(result, model: TransitionModel, args: argparse.Namespace) -> list[str]:
    """The text report: the overall table, one line per group, the verdict."""
    from navexplain.sim.calibration import OTHER_LIMIT, SIGNIFICANCE

    overall = result.overall
    expected, intervals = overall.expected, overall.intervals
    rows = [f"  {'outcome':<9}{'observed':>9}{'expected':>10}{'95% interval':>16}"]
    rows += [f"  {label:<9}{count:>9}{expected[label]:>10.1f}"
             f"{intervals[label][0]:>8.1f}-{intervals[label][1]:<7.1f}"
             for label, count in overall.observed.items()]
    groups = [f"  {name} cells: {_count(test.trials, 'trial')}, chi2 = {test.chi2:.2f}, p = "
              f"{test.p_value:.4f}, {test.contacts} touched an obstacle or wall"
              for name, test in result.groups.items()]
    if result.is_good_fit:
        verdict = "good fit"
    elif overall.other_share > OTHER_LIMIT:
        verdict = (f"BAD FIT: {overall.other_share:.1%} of moves ended in a cell the MDP "
                   f"cannot name (limit {OTHER_LIMIT:.0%})")
    else:
        verdict = f"BAD FIT: the physics do not follow the model (p < {SIGNIFICANCE})"
    return [
        f"{_count(overall.trials, 'single-move trial')} against success "
        f"{model.success_probability} "
        f"and split {model.stay_weight:g}:{model.left_weight:g}:{model.right_weight:g}:"
        f"{model.back_weight:g}, noise scale {result.noise_scale:g}, seed {args.seed}: "
        f"{result.simulated_time:.0f} simulated seconds in {result.wall_seconds:.1f} s",
        *rows,
        *groups,
        f"chi2 = {overall.chi2:.3f} with {overall.degrees_of_freedom} degrees of freedom, "
        f"p-value = {overall.p_value:.4f}: {verdict}",
    ]
