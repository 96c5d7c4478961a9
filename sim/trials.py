"""Single-move physics trials: the measurements behind calibration, fitting and identification.

A trial puts the robot at rest on a cell's centre facing a random compass heading, commands
one random move and lets the disturbances and the physics decide where it ends
(``Simulation.step``); the outcome is read from the pose. Trials alternate between the two
groups of start cells:

    * ``open``: free cells whose four neighbours are free, so every outcome ends in a
      different cell;
    * ``edge``: free cells next to an obstacle or the border wall, where some moves end
      with the bumper touching it (a bump, read from the contact).

The destination is never a start cell (its only action is ``stop``).

Every random choice comes from one NumPy generator; callers seed it from a
``numpy.random.SeedSequence`` of ``(seed, purpose)`` so that fitting and validation never
share a seed (``trial_generator``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from navexplain.planning import MOVES, GridMap, GridMDP, parse_map
from navexplain.sim.disturbances import DisturbanceParameters
from navexplain.sim.errors import TrialError
from navexplain.sim.execution import Simulation
from navexplain.sim.progress import Progress
from navexplain.sim.robot import TIME_STEP
from navexplain.sim.scene import action_heading

__all__ = [
    "ARENA",
    "GROUPS",
    "MAX_TRIALS",
    "OUTCOMES",
    "TrialError",
    "TrialRecord",
    "TrialRun",
    "edge_cells",
    "open_cells",
    "run_trials",
    "trial_generator",
]

#: The default trial floor: a 6x6 room with two obstacles, so that start cells next to an
#: obstacle and next to the wall are both common.
ARENA = parse_map('''
name = "calibration arena"
description = "A 6x6 room with two obstacles: open cells, and cells next to obstacles and walls."
layout = """
S . . . . .
. . . . . .
. . # . . .
. . . . . .
. . . . # .
. . . . . D
"""
''', source="<calibration arena>")

#: The outcome classes counted, in report order: the MDP's five and ``other``.
OUTCOMES = ("intended", "stay", "left", "right", "back", "other")
#: The start-cell groups, in report order.
GROUPS = ("open", "edge")
#: Most trials one run may take: some twenty minutes of physics; more is surely a slip.
MAX_TRIALS = 100_000
#: Purposes of the seed sequences: fitting and validation never draw the same numbers.
FIT_PURPOSE, VALIDATION_PURPOSE, IDENTIFICATION_PURPOSE = 1, 2, 3


@dataclass(frozen=True)
class TrialRecord:
    """One trial: its start group and cell, the move, the outcome label, contact, causes."""

    group: str
    cell: int
    outcome: str
    contact: bool
    causes: tuple[str, ...]


@dataclass(frozen=True)
class TrialRun:
    """The records of a batch of trials, with the simulated and wall-clock seconds."""

    records: tuple[TrialRecord, ...]
    simulated_time: float
    wall_seconds: float

    def counts(self, group: str | None = None) -> dict[str, int]:
        """Outcome label -> count, over ``group``'s trials (all when None)."""
        counts = dict.fromkeys(OUTCOMES, 0)
        for record in self.records:
            if group is None or record.group == group:
                counts[record.outcome] += 1
        return counts


def trial_generator(seed: int, purpose: int) -> np.random.Generator:
    """The generator of a batch of trials: ``SeedSequence((seed, purpose))``."""
    return np.random.default_rng(np.random.SeedSequence((int(seed), int(purpose))))


def open_cells(mdp: GridMDP) -> tuple[int, ...]:
    """The free cells, not the destination, none of whose four moves is blocked."""
    return _cells(mdp, blocked=False)


def edge_cells(mdp: GridMDP) -> tuple[int, ...]:
    """The free cells, not the destination, with at least one move blocked."""
    return _cells(mdp, blocked=True)


def _cells(mdp: GridMDP, blocked: bool) -> tuple[int, ...]:
    has_blocked = (mdp.neighbours == np.arange(mdp.num_cells)[:, None]).any(axis=1)
    cells = np.flatnonzero(mdp.free & (has_blocked == blocked))
    return tuple(int(cell) for cell in cells if not mdp.is_terminal(cell))


def check_trials(trials: int, seed: int, flag: str = "--trials", least: int = 1) -> None:
    """Refuse a trial count outside ``least``..``MAX_TRIALS`` or a negative seed.

    Raises:
        TrialError: naming ``flag``, the option the count came from.
    """
    if trials < least:
        raise TrialError(f"{flag} must be at least {least}, got {trials}")
    if trials > MAX_TRIALS:
        raise TrialError(f"{flag} must be at most {MAX_TRIALS:,} (some twenty minutes of "
                         f"physics), got {trials}")
    if seed < 0:
        raise TrialError(f"--seed must be a non-negative integer, got {seed}")


def run_trials(trials: int, rng: np.random.Generator, parameters: DisturbanceParameters,
               grid_map: GridMap | None = None, noise_scale: float = 1.0,
               floor_friction: float | None = None, time_step: float = TIME_STEP,
               variants: Sequence[DisturbanceParameters] | None = None,
               progress: Progress | None = None, label: str = "trials") -> TrialRun:
    """Run ``trials`` single-move trials (see the module docstring).

    Args:
        trials: how many.
        rng: the generator behind every choice and every disturbance.
        parameters: the disturbances' parameters.
        grid_map: where (default: ``ARENA``).
        noise_scale: multiplies every disturbance.
        floor_friction: the floor's Coulomb friction coefficient, if not the scene's 1.0.
        time_step: the physics tick.
        variants: when given, trial ``t`` runs under ``variants[t % len(variants)]``
            instead of ``parameters`` (the fit's forced incidents).
        progress: told ``(done, trials, label)`` after each trial.
        label: what the progress lines call the trials (``"validation trials"``).

    Raises:
        TrialError: when the map has no start cell.
    """
    grid_map = ARENA if grid_map is None else grid_map
    mdp = GridMDP(grid_map)
    groups = {name: cells for name, cells in zip(GROUPS, (open_cells(mdp), edge_cells(mdp)),
                                                 strict=True) if cells}
    if not groups:
        raise TrialError(f"map '{grid_map.name}' has no free cell to start a trial on "
                         "(other than the destination)")
    names = list(groups)
    records = []
    began = time.perf_counter()
    with Simulation(mdp, time_step, groups[names[0]][0], parameters=parameters,
                    noise_scale=noise_scale) as simulation:
        if floor_friction is not None:
            simulation.set_floor_friction(floor_friction)
        for trial in range(trials):
            group = names[trial % len(names)]
            cells = groups[group]
            cell = cells[int(rng.integers(len(cells)))]
            action = MOVES[int(rng.integers(len(MOVES)))]
            simulation.reset(cell, action_heading(MOVES[int(rng.integers(len(MOVES)))]))
            if variants:
                simulation.parameters = variants[trial % len(variants)]
            step = simulation.step(trial, cell, action, rng)
            records.append(TrialRecord(group, cell, step.outcome.label, step.outcome.contact,
                                       step.outcome.causes))
            if progress is not None:
                progress(trial + 1, trials, label)
        simulated_time = simulation.robot.time
    return TrialRun(tuple(records), simulated_time, time.perf_counter() - began)
