"""One move carried out in the physics, and its outcome read from where the robot ended.

Nothing here draws an outcome. A move (``carry_out``):
    1. the robot turns, on its estimate, to face the intended move, and sets off toward the
       centre of the intended neighbour (through an obstacle or the wall, if that is where
       the policy points: the bumper will find it); the move's disturbances
       (``navexplain.sim.disturbances``) start acting;
    2. the drive ends when the odometry says the robot has arrived, when the bumper
       touches something, or when the accelerometer feels a jolt (a push, the tyres
       gripping again after spinning); a turn or drive that does not converge in time
       ends like a jolt. The robot brakes to rest and takes a localisation
       fix (``MoveDisturbances.fix``);
    3. after a jolt, a robot that is still in its starting cell resumes the move (it has
       not left; the move goes on). Otherwise it settles into the cell the fix says it is
       in: after a bump it first backs ``BACK_OFF`` metres away from the contact, then it
       drives to that cell's centre, with a fresh fix after every leg, until a fix lies
       within ``SETTLED_RADIUS`` of the centre (or within three standard deviations of the
       fix's error, when the fix is worse: the robot cannot know its place any better). A
       robot that has not settled within ``SETTLE_TIME`` simulated seconds raises
       ``SettleError``: it is never moved by hand. Settled, it turns to face the compass
       heading the narration assumes (``heading_after``: the side it slipped to after a
       sideways slip, its move's direction otherwise).

The outcome (``classify``), from the cell the true pose ended in:
    * the neighbour a slip kind's move reaches (``intended``, ``left``, ``right``,
      ``back``), or the starting cell (``stay``);
    * back in the starting cell after the bumper touched something in a blocked direction:
      the kind whose direction (relative to the intended move) is nearest to where the
      bumper was touched, a bump (``"bump": true`` in the trace);
    * any other cell (a diagonal neighbour, two cells away): ``other`` (``slip`` None),
      which the MDP has no name for.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from navexplain.explanation.corpus import heading_after
from navexplain.planning import Action, GridMDP, SlipKind
from navexplain.sim.disturbances import MoveDisturbances
from navexplain.sim.errors import SettleError
from navexplain.sim.robot import (
    POSITION_TOLERANCE,
    ControlError,
    Interruption,
    Robot,
    wrap_angle,
)
from navexplain.sim.scene import CELL_SIZE, action_heading, cell_at, cell_center

__all__ = [
    "BACK_OFF",
    "SETTLED_RADIUS",
    "SETTLE_TIME",
    "STOP_DURATION",
    "MoveReport",
    "SettleError",
    "StepOutcome",
    "carry_out",
    "classify",
]

#: A fix this close to a cell's centre, in metres, means the robot has settled there.
SETTLED_RADIUS = 0.05
#: How far the robot backs away from what its bumper touched, in metres.
BACK_OFF = 0.1
#: Simulated seconds a move may take before the robot counts as unable to settle: longer
#: than any traction loss of the shipped calibration at twice its size (9 s) plus the legs.
SETTLE_TIME = 30.0
#: How long the robot rests at the destination when it stops there, in simulated seconds.
STOP_DURATION = 0.5
#: Below this bearing error (radians) the robot drives off without turning first.
_TURN_FIRST = math.radians(20.0)
#: The direction of each slip kind's move relative to the intended one (radians, CCW).
_RELATIVE_ANGLE = {SlipKind.INTENDED: 0.0, SlipKind.LEFT: math.pi / 2,
                   SlipKind.RIGHT: -math.pi / 2, SlipKind.BACK: math.pi}


class StepOutcome(NamedTuple):
    """How a step really ended, read from the pose.

    Attributes:
        cell: the cell the robot's true pose ended in.
        slip: the slip kind whose move reaches ``cell``; None for ``other``.
        bump: it touched an obstacle or the wall in a blocked direction and came back.
        contact: the bumper touched an obstacle or the wall during the step.
        causes: the disturbances that acted during the step, sorted by name.
    """

    cell: int
    slip: SlipKind | None
    bump: bool
    contact: bool = False
    causes: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """The outcome's name in the trace: a slip kind's value, or ``"other"``."""
        return "other" if self.slip is None else self.slip.value


class MoveReport(NamedTuple):
    """What the robot's sensors noticed during a move."""

    contact_angle: float | None
    legs: int


def carry_out(robot: Robot, mdp: GridMDP, cell: int, action: Action,
              disturbances: MoveDisturbances, rng: np.random.Generator) -> MoveReport:
    """Command ``action`` from ``cell`` under ``disturbances``; see the module docstring.

    Returns where the bumper first touched something (relative to the intended move's
    heading, radians, or None) and the number of legs driven.

    Raises:
        SettleError: when the robot does not settle within ``SETTLE_TIME`` seconds.
        ControlError: when a controller does not converge (``navexplain.sim.robot``).
    """
    if action is Action.STOP:
        robot.hold(STOP_DURATION)
        return MoveReport(None, 0)
    grid_map = mdp.grid_map
    heading = action_heading(action)
    centre_x, centre_y = cell_center(grid_map, cell)
    target = (centre_x + CELL_SIZE * math.cos(heading), centre_y + CELL_SIZE * math.sin(heading))
    robot.encoder_errors = disturbances.encoder_errors
    robot.before_tick = disturbances.apply
    contact_angle = None
    try:
        reason = _leg(robot, *target, facing=heading, on_facing=disturbances.arm)
        moving_on = reason is not Interruption.ARRIVED  # the move itself is still under way
        settled = max(SETTLED_RADIUS, 3.0 * disturbances.fix_position)
        deadline = robot.time + SETTLE_TIME
        legs = 0
        while robot.time < deadline:
            legs += 1
            if reason is Interruption.CONTACT:
                bearing = _touch_bearing(robot)
                if contact_angle is None and bearing is not None:
                    contact_angle = wrap_angle(bearing - heading)
                robot.brake()
                if bearing is not None:
                    _back_away(robot, bearing)
            robot.brake()
            disturbances.fix(robot, rng)
            here = cell_at(grid_map, robot.estimate.x, robot.estimate.y)
            if here is None:
                raise SettleError(f"the robot's fix puts it off the map after its move "
                                  f"{action.word} from cell {cell}")
            if reason is Interruption.JOLT and moving_on and here == cell:
                reason = _leg(robot, *target)
                moving_on = reason is not Interruption.ARRIVED
                continue
            moving_on = False
            centre = cell_center(grid_map, here)
            if math.hypot(robot.estimate.x - centre[0],
                          robot.estimate.y - centre[1]) < settled:
                break
            reason = _leg(robot, *centre)
        else:
            pose = robot.pose()
            raise SettleError(
                f"the robot could not settle into a cell within {SETTLE_TIME:g} s ({legs} "
                f"legs) of its move {action.word} from cell {cell}: it is at ({pose.x:.2f}, "
                f"{pose.y:.2f}) m; the disturbances are too strong for the controller (lower "
                "--noise-scale)")
    finally:
        disturbances.finish(robot)
        robot.before_tick = None
        robot.encoder_errors = (0.0, 0.0)
    _square_up(robot, mdp, cell, action, here)
    return MoveReport(contact_angle, legs)


def _square_up(robot: Robot, mdp: GridMDP, cell: int, action: Action, here: int | None) -> None:
    """Face the compass heading the narration tells (``heading_after``), at rest.

    The robot knows from its fix which neighbour it settled in: a sideways one leaves it
    facing that side, anything else facing its move. A turn that does not converge (a
    floor without grip) leaves the heading as it is.
    """
    kinds = [slip for slip in (SlipKind.LEFT, SlipKind.RIGHT)
             if here != cell and mdp.move(cell, slip.direction(action)) == here]
    facing = heading_after(action, kinds[0] if kinds else SlipKind.INTENDED)
    try:
        robot.turn_to(action_heading(facing))
    except ControlError:
        robot.command(0.0, 0.0)


def _leg(robot: Robot, x: float, y: float, facing: float | None = None,
         on_facing: Callable[[Robot], None] | None = None) -> Interruption:
    """One leg toward ``(x, y)``; with ``facing``, a turn to it first, then ``on_facing``.

    ``on_facing(robot)`` runs between the turn and the drive: the move's disturbances start
    as the robot sets off.

    A leg whose turn or drive does not converge in time (the wheels spinning on a slippery
    floor, say) ends like a jolt: the robot stops and takes a fix, and the move goes on
    from where it really is.
    """
    try:
        if facing is not None:
            robot.turn_to(facing)
            if on_facing is not None:
                on_facing(robot)
            return robot.drive_to(x, y)
        return _go_to(robot, x, y)
    except ControlError:
        robot.command(0.0, 0.0)
        return Interruption.JOLT


def _touch_bearing(robot: Robot) -> float | None:
    """The true world bearing of where the bumper touches, as its switches sense it."""
    point = robot.bumper_contact()
    if point is None:
        return None
    pose = robot.pose()
    return math.atan2(point[1] - pose.y, point[0] - pose.x)


def _back_away(robot: Robot, bearing: float) -> None:
    """Back ``BACK_OFF`` metres away from a touch at world ``bearing`` (on the estimate).

    The bumper tells the side of the touch relative to the robot: the world bearing minus
    the true heading. The robot moves that way round from its estimated heading.
    """
    relative = bearing - robot.pose().yaw
    away = robot.estimate.yaw + relative + math.pi
    estimate = robot.estimate
    _go_to(robot, estimate.x + BACK_OFF * math.cos(away), estimate.y + BACK_OFF * math.sin(away),
           watch=False)


def _go_to(robot: Robot, x: float, y: float, watch: bool = True) -> Interruption:
    """Drive to a point on the estimate, forward or in reverse, whichever faces it better."""
    estimate = robot.estimate
    if math.hypot(x - estimate.x, y - estimate.y) < POSITION_TOLERANCE:
        return Interruption.ARRIVED
    bearing = math.atan2(y - estimate.y, x - estimate.x)
    reverse = abs(wrap_angle(bearing - estimate.yaw)) > math.pi / 2
    facing = wrap_angle(bearing + math.pi) if reverse else bearing
    if abs(wrap_angle(facing - estimate.yaw)) > _TURN_FIRST:
        robot.turn_to(facing)
    return robot.drive_to(x, y, reverse=reverse, watch=watch)


def classify(mdp: GridMDP, cell: int, action: Action, outcome_cell: int | None,
             contact_angle: float | None, causes: tuple[str, ...] = ()) -> StepOutcome:
    """The outcome of a step from ``cell`` that ended in ``outcome_cell`` (see the module).

    ``contact_angle`` is where the bumper first touched something, relative to the
    intended move's heading (None: no touch).
    """
    contact = contact_angle is not None
    if outcome_cell is None:
        return StepOutcome(-1, None, False, contact, causes)
    if action is Action.STOP:
        return StepOutcome(outcome_cell, SlipKind.INTENDED if outcome_cell == cell else None,
                           False, contact, causes)
    kinds = [slip for slip in SlipKind if mdp.move(cell, slip.direction(action)) == outcome_cell]
    if outcome_cell == cell:
        blocked = [slip for slip in kinds if slip is not SlipKind.STAY]
        if contact and blocked:
            nearest = min(blocked, key=lambda slip: abs(wrap_angle(
                contact_angle - _RELATIVE_ANGLE[slip])))
            return StepOutcome(outcome_cell, nearest, True, contact, causes)
        return StepOutcome(outcome_cell, SlipKind.STAY, False, contact, causes)
    return StepOutcome(outcome_cell, kinds[0] if kinds else None, False, contact, causes)
