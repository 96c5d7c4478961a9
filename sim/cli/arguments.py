"""Arguments shared by several commands, and printing a result as text or JSON."""

from __future__ import annotations

import argparse
import json
import sys

from navexplain.explanation.preference import DEFAULTS, ELEMENTS, Corpus, Specificity
from navexplain.planning import Objective

__all__ = [
    "add_disturbance_arguments",
    "add_json_argument",
    "add_map_argument",
    "add_objective_argument",
    "add_preference_arguments",
    "add_seed_argument",
    "long_job",
    "positive_integer",
    "preference_and_plan",
    "preset_from_flags",
    "print_result",
    "seed",
    "solved",
    "transition_model",
]

#: The choices of each enumerated flag, from the enums themselves.
OBJECTIVES = tuple(member.value for member in Objective)
SPECIFICITIES = tuple(member.value for member in Specificity)
CORPORA = tuple(member.value for member in Corpus)


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    """``MAP``: a map file's path or a bundled map's name; ``--model FILE``: its slip model."""
    parser.add_argument("map", metavar="MAP",
                        help="a map file (TOML) or a bundled map's name, e.g. 'paper'")
    parser.add_argument("--model", metavar="FILE", default=None,
                        help="plan with this transition model file (e.g. written by "
                             "'navexplain identify'; default: the paper's 0.8 / 0.05 each)")


def transition_model(args: argparse.Namespace):
    """The ``TransitionModel`` of ``--model FILE``, or None for the default.

    Raises:
        ModelFileError: when the file cannot be read or is not a valid model.
    """
    path = getattr(args, "model", None)
    if path is None:
        return None
    from navexplain.sim.identification import load_model

    return load_model(path)


def noise_scale(text: str) -> float:
    """A noise scale: a finite number at least 0 (anything else is a usage error)."""
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number at least 0, got '{text}'")
    return value


def add_disturbance_arguments(parser: argparse.ArgumentParser) -> None:
    """``--params FILE`` (the calibration) and ``--noise-scale F`` (scales every disturbance)."""
    parser.add_argument("--params", metavar="FILE", default=None,
                        help="the disturbances' calibration file (default: the shipped one, "
                             "fitted to 0.8 / 0.05 each)")
    parser.add_argument("--noise-scale", type=noise_scale, default=1.0, metavar="F",
                        help="multiply every disturbance's probability and size by F (0: "
                             "none, the robot always reaches its intended cell; default: 1)")


def add_objective_argument(parser: argparse.ArgumentParser, asked: bool = False) -> None:
    """``--objective`` (with ``asked``: no default, the dialogue asks when it is not given)."""
    parser.add_argument("--objective", default=_flag_default("objective", asked),
                        choices=OBJECTIVES,
                        help=f"what the plan optimises ({_default('objective', asked)})")


def _flag_default(element: str, asked: bool) -> str | None:
    """The element's default, or None when the dialogue asks for it (``asked``)."""
    return None if asked else DEFAULTS[element]


def _default(element: str, asked: bool) -> str:
    return "asked in the dialogue when not given" if asked else f"default: {DEFAULTS[element]}"


def add_preference_arguments(parser: argparse.ArgumentParser, asked: bool = False) -> None:
    """The preference tuple: ``--objective --locality --specificity --corpus``.

    With ``asked`` (``chat``), an element not given is None, and the dialogue asks for it.
    """
    add_objective_argument(parser, asked)
    parser.add_argument("--locality", default=_flag_default("locality", asked),
                        help="global | segment:FROM-TO | region:NAME | position:CELL "
                             f"({_default('locality', asked)})")
    parser.add_argument("--specificity", default=_flag_default("specificity", asked),
                        choices=SPECIFICITIES,
                        help="every state, or only the start, landmarks and destination "
                             f"({_default('specificity', asked)})")
    parser.add_argument("--corpus", default=_flag_default("corpus", asked), choices=CORPORA,
                        help=f"the vocabulary of the sentences ({_default('corpus', asked)})")


def seed(text: str) -> int:
    """A seed: a non-negative integer (argparse reports anything else as a usage error)."""
    if not text.isdigit() or not text.isascii():
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got '{text}'")
    return int(text)


def positive_integer(text: str) -> int:
    """A count of at least 1 (argparse reports anything else as a usage error)."""
    if not text.isdigit() or not text.isascii() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got '{text}'")
    return int(text)


def add_seed_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--seed N`` (default 0): the seed of ``what``; the same seed gives the same run."""
    parser.add_argument("--seed", type=seed, default=0,
                        help=f"the seed of {what}; the same seed gives the same run (default: 0)")


def preset_from_flags(args: argparse.Namespace, grid_map) -> dict[str, str]:
    """The preference elements given as flags, each checked against the map.

    Raises:
        PreferenceError: naming the flag, e.g. ``--locality: unknown region 'x'; ...``.
    """
    from navexplain.explanation.dialogue.menus import parse_element
    from navexplain.explanation.errors import PreferenceError

    preset = {}
    for name in ELEMENTS:
        value = getattr(args, name)
        if value is not None:
            try:
                preset[name] = parse_element(grid_map, name, value)
            except PreferenceError as error:
                raise PreferenceError(f"--{name}: {error}") from None
    return preset


def preference_and_plan(args: argparse.Namespace):
    """Load ``MAP``, read the preference flags against it, and plan for its objective.

    Returns:
        ``(preference, plan)``; the plan's ``mdp.grid_map`` is the loaded map.
    """
    from navexplain.explanation import Preference
    from navexplain.planning import load_map

    grid_map = load_map(args.map)
    preference = Preference.parse(grid_map=grid_map, **preset_from_flags(args, grid_map))
    return preference, solved(grid_map, preference.objective, transition_model(args))


def long_job(what: str, job, grid_map):
    """``job()`` on ``grid_map``; past a second, progress lines on stderr around it."""
    from navexplain.sim.cli.progress import StderrProgress, timed

    return timed(StderrProgress(), f"{what} on the {grid_map.num_rows}x{grid_map.num_cols} map",
                 job)


def solved(grid_map, objective, model=None):
    """``solve`` the map under ``model`` (default: the paper's) for ``objective``, a ``long_job``.

    A destination the start cannot reach fails at once, its error the only line on stderr.
    """
    from navexplain.planning import GridMDP, solve

    mdp = GridMDP(grid_map, model)
    if mdp.distances_to_destination()[mdp.start] < 0:
        return solve(mdp, objective)  # raises UnreachableDestinationError
    return long_job(f"planning {objective.phrase}", lambda: solve(mdp, objective), grid_map)


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json``: print the result as one JSON document."""
    parser.add_argument("--json", action="store_true",
                        help="print a machine-readable JSON document instead of text")


def print_result(args: argparse.Namespace, document: dict, text: str) -> None:
    """Print ``document`` as JSON when ``--json`` was given, else ``text``.

    JSON is valid whatever the output's encoding: characters it cannot hold are escaped.
    """
    if getattr(args, "json", False):
        text = json.dumps(document, indent=2, ensure_ascii=False)
        try:  # a stream that cannot hold every character (PYTHONIOENCODING=ascii) gets \u escapes
            text.encode(sys.stdout.encoding or "utf-8")
        except (UnicodeEncodeError, LookupError):
            text = json.dumps(document, indent=2)
        sys.stdout.write(text + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
