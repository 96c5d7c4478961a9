"""Slip noise calibrated to the MDP: draw each step's outcome, then realise it physically.

The draw (the paper's transition model, section III-A):
    ``GridMDP.successors(cell, action)`` lists one ``Transition(next_state, probability,
    slip)`` per ``SlipKind``; one uniform number ``u`` from the run's seeded NumPy
    generator picks the first outcome whose cumulative probability exceeds ``u``. So a
    step ends as the model says with exactly the model's probabilities, whatever the
    success probability and split.

The physical realisation (``stop`` at the destination is a short rest; every other step
starts with the robot turning to face the intended move, as it would obeying the policy):
    * intended: drive to the intended neighbour's centre;
    * stay: the wheels lose traction and spin in place; the robot stays on its centre;
    * left / right: a wrong turn, 90 degrees past the intended heading, and a drive into
      that neighbour;
    * back: a backward skid, reversing into the neighbour behind;
    * a bump, whenever the drawn outcome's move is blocked by an obstacle or the border
      (``next_state == cell``): drive toward the blockage, stop short of it, come back.

The outcome is not copied from the draw: ``realised_slip`` reads it back from the cell the
robot's simulated pose ended in.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from navexplain.planning import Action, GridMDP, SlipKind, Transition
from navexplain.sim.robot import BODY_RADIUS, Robot
from navexplain.sim.scene import CELL_SIZE, action_heading, cell_center

__all__ = [
    "BUMP_REACH",
    "SPIN_DURATION",
    "STOP_DURATION",
    "RealisationError",
    "StepOutcome",
    "draw_transition",
    "is_bump",
    "realise",
    "realised_slip",
]

#: How far a bump drives from the cell centre toward the blockage: to 2 cm short of the
#: cell's edge, where an obstacle box or the border wall begins.
BUMP_REACH = CELL_SIZE / 2 - BODY_RADIUS - 0.02
#: How long the wheels spin in place when the robot stays put, in simulated seconds.
SPIN_DURATION = 0.8
#: How long the robot rests at the destination when it stops there, in simulated seconds.
STOP_DURATION = 0.5


class RealisationError(RuntimeError):
    """The robot ended somewhere no outcome of its step can reach (a simulation fault)."""


class StepOutcome(NamedTuple):
    """How a step really ended, read from the pose: the cell, the slip kind, a bump or not."""

    cell: int
    slip: SlipKind
    bump: bool


def draw_transition(mdp: GridMDP, cell: int, action: Action,
                    rng: np.random.Generator) -> Transition:
    """Draw one outcome of ``action`` in ``cell`` from the MDP's transition model.

    Consumes exactly one ``rng.random()``, so a run's draws depend only on its seed and
    the sequence of steps.

    Raises:
        ValueError: when ``action`` is not available in ``cell`` (from ``successors``).
    """
    transitions = mdp.successors(cell, action)
    threshold = rng.random()
    cumulative = 0.0
    for transition in transitions:
        cumulative += transition.probability
        if threshold < cumulative:
            return transition
    return transitions[-1]  # the probabilities' rounding left u just above their sum


def is_bump(cell: int, transition: Transition) -> bool:
    """Whether the outcome is a blocked move: a slip other than staying that ends in ``cell``."""
    return transition.slip is not SlipKind.STAY and transition.next_state == int(cell)


def realise(robot: Robot, mdp: GridMDP, cell: int, action: Action,
            transition: Transition) -> None:
    """Make the robot, standing centred in ``cell``, physically carry out ``transition``.

    See the module docstring for the manoeuvre of each slip kind. The robot ends centred
    in the outcome cell, at rest, facing the direction it last drove in.

    Raises:
        ControlError: when a controller does not converge (from ``navexplain.sim.robot``).
    """
    if action is Action.STOP:
        robot.hold(STOP_DURATION)
        return
    grid_map = mdp.grid_map
    heading = action_heading(action)
    robot.turn_to(heading)
    centre_x, centre_y = cell_center(grid_map, cell)
    if transition.slip is SlipKind.STAY:
        robot.spin_wheels(SPIN_DURATION)
        robot.drive_to(centre_x, centre_y, heading)
        return
    direction = transition.slip.direction(action)
    if transition.slip in (SlipKind.LEFT, SlipKind.RIGHT):
        heading = action_heading(direction)
        robot.turn_to(heading)
    reverse = transition.slip is SlipKind.BACK
    if is_bump(cell, transition):
        travel = action_heading(direction)
        robot.drive_to(centre_x + BUMP_REACH * math.cos(travel),
                       centre_y + BUMP_REACH * math.sin(travel), heading, reverse=reverse)
        robot.drive_to(centre_x, centre_y, heading, reverse=not reverse)
    else:
        robot.drive_to(*cell_center(grid_map, transition.next_state), heading, reverse=reverse)


def realised_slip(mdp: GridMDP, cell: int, action: Action, outcome_cell: int | None,
                  attempted: SlipKind) -> StepOutcome:
    """The slip kind of a step that started in ``cell`` and ended in ``outcome_cell``.

    ``outcome_cell`` comes from the simulated pose. The kind is the one whose move
    reaches it; where several do (the robot is back in ``cell`` after a bump, and more
    than one move from ``cell`` is blocked), the manoeuvre the robot ``attempted`` says
    which. A step that ends back in ``cell`` after a move other than staying is a bump.

    Raises:
        RealisationError: when no outcome of the step reaches ``outcome_cell``.
    """
    if action is Action.STOP:
        kinds = [SlipKind.INTENDED] if outcome_cell == cell else []
    else:
        kinds = [slip for slip in SlipKind
                 if outcome_cell is not None and mdp.move(cell, slip.direction(action))
                 == outcome_cell]
    if not kinds:
        raise RealisationError(
            f"the robot went from cell {cell} ({action.word}) to "
            f"{'off the map' if outcome_cell is None else f'cell {outcome_cell}'}, which "
            f"no slip of that step reaches; expected one of "
            f"{sorted({t.next_state for t in mdp.successors(cell, action)})}")
    slip = attempted if attempted in kinds else kinds[0]
    bump = action is not Action.STOP and slip is not SlipKind.STAY and outcome_cell == cell
    return StepOutcome(int(outcome_cell), slip, bump)
