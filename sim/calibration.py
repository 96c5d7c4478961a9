"""Calibration: does the simulated robot slip as the MDP's transition model says?

Method:
    ``trials`` single-step trials on open cells (free cells whose four neighbours are all
    free, so every outcome kind ends in a different cell). Each trial puts the robot at
    rest on a random open cell facing a random compass heading, picks a random move,
    draws its outcome from the transition model and lets the physics realise it
    (``navexplain.sim.slip``). The outcome kind is then read back from the cell the robot's pose
    ended in. Observed counts ``O_k`` of the kinds ``k`` with model probability ``p_k > 0``
    are compared with the expected counts ``E_k = trials * p_k`` by Pearson's chi-square
    test:

        chi2 = sum_k (O_k - E_k)^2 / E_k,   df = (number of kinds) - 1,
        p-value = Q(df / 2, chi2 / 2),

    where ``Q`` is the regularized upper incomplete gamma function (the chi-square survival
    function; Numerical Recipes, 3rd ed., section 6.2: series below ``a + 1``, Lentz's
    continued fraction above). The fit is bad when the p-value is below ``SIGNIFICANCE``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from navexplain.planning import MOVES, GridMap, GridMDP, SlipKind, TransitionModel, parse_map
from navexplain.planning.errors import NavexplainError
from navexplain.sim.execution import Simulation
from navexplain.sim.progress import Progress
from navexplain.sim.robot import TIME_STEP
from navexplain.sim.scene import action_heading, cell_center

__all__ = [
    "ARENA",
    "MAX_TRIALS",
    "SIGNIFICANCE",
    "CalibrationError",
    "CalibrationResult",
    "calibrate",
    "chi_square_statistic",
    "chi_square_survival",
    "open_cells",
    "regularized_upper_gamma",
]

#: Below this p-value the physics do not fit the model.
SIGNIFICANCE = 0.001

#: The default calibration floor: a 5x5 open room, nine open cells in its middle.
ARENA = parse_map('''
name = "calibration arena"
description = "An open 5x5 room; its nine inner cells have four free neighbours each."
layout = """
S . . . .
. . . . .
. . . . .
. . . . .
. . . . D
"""
''', source="<calibration arena>")

_ITERATIONS, _EPSILON, _TINY = 500, 1e-15, 1e-300


#: Most trials a calibration runs: some twenty minutes of physics (a trial takes about 10 ms
#: of CPU); a larger count is surely a typing slip.
MAX_TRIALS = 100_000


class CalibrationError(NavexplainError):
    """Calibration cannot run as asked: no open cell on the map, or no trials."""


def regularized_upper_gamma(a: float, x: float) -> float:
    """``Q(a, x) = Gamma(a, x) / Gamma(a)``, for ``a > 0`` and ``x >= 0``.

    Example:
        >>> round(regularized_upper_gamma(1.0, 2.0), 12) == round(math.exp(-2.0), 12)
        True

    Raises:
        ValueError: when ``a <= 0`` or ``x < 0``.
    """
    if a <= 0 or x < 0:
        raise ValueError(f"Q(a, x) needs a > 0 and x >= 0, got a={a}, x={x}")
    if x == 0:
        return 1.0
    log_prefactor = -x + a * math.log(x) - math.lgamma(a)
    if x < a + 1:  # the series of the lower function P converges fast here
        term = total = 1.0 / a
        denominator = a
        for _ in range(_ITERATIONS):
            denominator += 1
            term *= x / denominator
            total += term
            if abs(term) < abs(total) * _EPSILON:
                break
        return max(0.0, 1.0 - total * math.exp(log_prefactor))
    # Lentz's method on the continued fraction of Q.
    b = x + 1 - a
    c = 1 / _TINY
    d = 1 / b
    fraction = d
    for index in range(1, _ITERATIONS):
        coefficient = -index * (index - a)
        b += 2
        d = coefficient * d + b
        d = _TINY if abs(d) < _TINY else d
        c = b + coefficient / c
        c = _TINY if abs(c) < _TINY else c
        d = 1 / d
        change = d * c
        fraction *= change
        if abs(change - 1) < _EPSILON:
            break
    return math.exp(log_prefactor) * fraction


def chi_square_survival(statistic: float, degrees_of_freedom: int) -> float:
    """``P(X >= statistic)`` for ``X`` chi-square distributed: ``Q(df / 2, statistic / 2)``.

    Example:
        >>> round(chi_square_survival(3.841458820694124, 1), 6)
        0.05
    """
    if degrees_of_freedom < 1:
        raise ValueError(f"degrees_of_freedom must be at least 1, got {degrees_of_freedom}")
    if math.isinf(statistic):
        return 0.0
    return regularized_upper_gamma(degrees_of_freedom / 2, max(statistic, 0.0) / 2)


def chi_square_statistic(observed: Sequence[int], expected: Sequence[float]) -> float:
    """Pearson's ``sum (O - E)^2 / E``; infinite when a count falls where ``E`` is 0."""
    statistic = 0.0
    for count, mean in zip(observed, expected, strict=True):
        if mean > 0:
            statistic += (count - mean) ** 2 / mean
        elif count > 0:
            return math.inf
    return statistic


def open_cells(mdp: GridMDP) -> tuple[int, ...]:
    """The free cells none of whose four moves is blocked, increasing."""
    cells = np.flatnonzero(mdp.free & (mdp.neighbours != np.arange(mdp.num_cells)[:, None])
                           .all(axis=1))
    return tuple(int(cell) for cell in cells if not mdp.is_terminal(cell))


@dataclass(frozen=True)
class CalibrationResult:
    """The outcome of a calibration run.

    Attributes:
        trials: number of single-step trials.
        observed: outcome kind -> count read from the physics.
        probabilities: outcome kind -> the model's probability.
        chi2: Pearson's statistic over the kinds of positive probability.
        degrees_of_freedom: those kinds' number minus one (0 when only one kind).
        p_value: the chi-square survival function at ``chi2``.
        disagreements: trials whose physical outcome differed from the draw.
        cells: the open cells the trials ran on.
        simulated_time: simulated seconds of all trials.
        wall_seconds: wall-clock seconds of the trials.
    """

    trials: int
    observed: Mapping[SlipKind, int]
    probabilities: Mapping[SlipKind, float]
    chi2: float
    degrees_of_freedom: int
    p_value: float
    disagreements: int
    cells: tuple[int, ...]
    simulated_time: float
    wall_seconds: float

    @property
    def expected(self) -> dict[SlipKind, float]:
        """Outcome kind -> expected count, ``trials * probability``."""
        return {slip: self.trials * p for slip, p in self.probabilities.items()}

    @property
    def is_good_fit(self) -> bool:
        """Whether the test does not reject the model at ``SIGNIFICANCE``."""
        return self.p_value >= SIGNIFICANCE

    def to_dict(self) -> dict:
        """The spec's JSON: trials, observed and expected (counts and probabilities), chi2..."""
        def table(values: Mapping[SlipKind, float], scale: float) -> dict:
            return {slip.value: round(value * scale, 6) for slip, value in values.items()}

        return {
            "trials": self.trials,
            "observed": {"counts": {slip.value: count for slip, count in self.observed.items()},
                         "probabilities": table(self.observed, 1 / self.trials)},
            "expected": {"counts": table(self.expected, 1.0),
                         "probabilities": table(self.probabilities, 1.0)},
            "chi2": None if math.isinf(self.chi2) else round(self.chi2, 6),
            "degrees_of_freedom": self.degrees_of_freedom,
            "p_value": round(self.p_value, 6),
            "significance": SIGNIFICANCE,
            "good_fit": self.is_good_fit,
            "disagreements": self.disagreements,
            "cells": list(self.cells),
            "simulated_time": round(self.simulated_time, 4),
            "wall_seconds": round(self.wall_seconds, 3),
        }


def calibrate(trials: int, seed: int, transition_model: TransitionModel | None = None,
              grid_map: GridMap | None = None, time_step: float = TIME_STEP,
              progress: Progress | None = None) -> CalibrationResult:
    """Run ``trials`` single-step physics trials and test them against the transition model.

    Args:
        trials: how many trials (1 to ``MAX_TRIALS``).
        seed: the seed of the NumPy generator behind every random choice.
        transition_model: the model to test (default: 0.8 and an even split).
        grid_map: where to run (default: ``ARENA``); trials use its open cells.
        time_step: the physics tick, in seconds.
        progress: told ``(n, trials, "calibration trials")`` after each trial.

    Raises:
        CalibrationError: when ``trials`` is not from 1 to ``MAX_TRIALS``, ``seed`` is
            negative, or the map has no open cell.
    """
    if trials < 1:
        raise CalibrationError(f"--trials must be at least 1, got {trials}")
    if trials > MAX_TRIALS:
        raise CalibrationError(f"--trials must be at most {MAX_TRIALS:,} (some twenty minutes "
                               f"of physics), got {trials}")
    if seed < 0:
        raise CalibrationError(f"--seed must be a non-negative integer, got {seed}")
    grid_map = ARENA if grid_map is None else grid_map
    mdp = GridMDP(grid_map, transition_model)
    cells = open_cells(mdp)
    if not cells:
        raise CalibrationError(
            f"map '{grid_map.name}' has no open cell (a free cell, not the destination, "
            "whose four neighbours are all free); calibrate on a roomier map, e.g. the default")
    rng = np.random.default_rng(seed)
    observed = dict.fromkeys(SlipKind, 0)
    disagreements = 0
    began = time.perf_counter()
    with Simulation(mdp, time_step, cells[0]) as simulation:
        for trial in range(trials):
            cell = cells[int(rng.integers(len(cells)))]
            action = MOVES[int(rng.integers(len(MOVES)))]
            arrival_heading = action_heading(MOVES[int(rng.integers(len(MOVES)))])
            simulation.robot.place(*cell_center(grid_map, cell), arrival_heading)
            step = simulation.step(trial, cell, action, rng)
            observed[step.outcome.slip] += 1
            disagreements += step.outcome.cell != step.drawn.next_state
            if progress is not None:
                progress(trial + 1, trials, "calibration trials")
        simulated_time = simulation.robot.time
    wall_seconds = time.perf_counter() - began
    probabilities = mdp.transition_model.outcome_probabilities()
    kinds = [slip for slip in SlipKind if probabilities[slip] > 0 or observed[slip] > 0]
    chi2 = chi_square_statistic([observed[slip] for slip in kinds],
                                [trials * probabilities[slip] for slip in kinds])
    degrees_of_freedom = sum(probabilities[slip] > 0 for slip in SlipKind) - 1
    p_value = chi_square_survival(chi2, degrees_of_freedom) if degrees_of_freedom else (
        1.0 if chi2 == 0 else 0.0)
    return CalibrationResult(trials, observed, probabilities, chi2, degrees_of_freedom,
                             p_value, disagreements, cells, simulated_time, wall_seconds)
