"""The differential-drive robot: its URDF, its pose, and closed-loop wheel-velocity control.

Kinematics (unicycle model of a differential drive):
    With wheel radius ``r`` and track ``b`` (the distance between the wheels), wheel angular
    velocities ``w_left, w_right`` give the forward speed ``v = r (w_right + w_left) / 2``
    and the turn rate ``omega = r (w_right - w_left) / b``. The controllers below choose
    ``(v, omega)`` from the pose and command the inverse,
    ``w_left = (v - omega b / 2) / r`` and ``w_right = (v + omega b / 2) / r``, as
    PyBullet velocity-control targets under a torque limit, once per physics tick.

Controllers (all closed loop on the simulated base pose, re-read every tick):
    ``turn_to``: turn in place, ``omega = clip(k_turn * yaw_error)`` with a rate limit,
    until the heading is within ``YAW_TOLERANCE`` and the turn has stopped.
    ``drive_to``: move to a point, forward or in reverse: ``v`` proportional to the
    signed distance along the heading (clipped, acceleration limited), ``omega``
    steering toward the point while far from it and holding the heading near it; then a
    final ``turn_to`` squares the heading up.

The pose is the base link's frame (its centre of mass, see ``assets/robot/diffbot.urdf``):
``x, y`` in metres and ``yaw`` in radians, 0 facing east, counter-clockwise positive
(the convention of ``navexplain.sim.scene``).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import NamedTuple

from navexplain.assets import asset_path

__all__ = [
    "AXLE_HEIGHT",
    "BODY_RADIUS",
    "POSITION_TOLERANCE",
    "TIME_STEP",
    "TRACK",
    "WHEEL_RADIUS",
    "YAW_TOLERANCE",
    "ControlError",
    "Pose",
    "Robot",
    "import_pybullet",
    "wrap_angle",
]

#: Geometry of ``assets/robot/diffbot.urdf``, in metres.
WHEEL_RADIUS = 0.05
TRACK = 0.33
BODY_RADIUS = 0.15
AXLE_HEIGHT = 0.05
#: The physics tick, in seconds: 120 Hz is stable for this robot and twice as fast as 240 Hz.
TIME_STEP = 1.0 / 120.0
#: Constraint-solver iterations per tick: 10 keeps the robot within 3 mm of its goals at
#: 1.6 times the speed of PyBullet's default 50.
SOLVER_ITERATIONS = 10
#: Top forward speed (m/s), forward acceleration (m/s^2) and top turn rate (rad/s).
MAX_SPEED = 1.0
MAX_ACCELERATION = 3.0
MAX_TURN_RATE = 4.5
MAX_TURN_ACCELERATION = 18.0
#: Motor torque limit per wheel, in N m.
WHEEL_TORQUE = 4.0
#: Proportional gains near the goal: speed per metre of distance, turn rate per radian.
SPEED_GAIN = 10.0
TURN_GAIN = 12.0
#: Steering gain while driving: turn rate per radian of bearing error.
STEER_GAIN = 6.0
#: Where a manoeuvre counts as done: the controllers aim well inside the 2 cm / 2 degree
#: promise so that the settled pose keeps it.
POSITION_TOLERANCE = 0.004
YAW_TOLERANCE = math.radians(0.4)
#: Below this distance to the goal point, steer to hold the heading instead of the bearing.
_STEER_RADIUS = 0.05
#: Speeds under which the robot counts as stopped (m/s, rad/s).
_STOPPED_SPEED, _STOPPED_TURN_RATE = 0.01, 0.02
#: The longest any single manoeuvre may take, in simulated seconds, before it is a bug.
_MANOEUVRE_TIMEOUT = 20.0
_WHEEL_FRICTION = 1.0
#: How long spinning wheels take to brake to a halt, in simulated seconds.
_SPIN_DOWN = 0.25
_URDF = ("robot", "diffbot.urdf")


class ControlError(RuntimeError):
    """A controller did not converge within its time limit (a simulation fault, not input)."""


class Pose(NamedTuple):
    """The robot's planar pose: position in metres, yaw in radians (0 east, CCW positive)."""

    x: float
    y: float
    yaw: float


def import_pybullet():
    """Import PyBullet, keeping its build-time banner off standard error (fd 2)."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped into ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _yaw_of(quaternion: tuple[float, float, float, float]) -> float:
    """The yaw (rotation about z) of a quaternion ``(x, y, z, w)``."""
    x, y, z, w = quaternion
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _clip(value: float, limit: float) -> float:
    """``value`` clipped to ``[-limit, limit]``."""
    return max(-limit, min(limit, value))


def _approach(error: float, gain: float, deceleration: float, limit: float) -> float:
    """The velocity toward a goal ``error`` away: the braking curve, then proportional.

    ``sign(e) * min(limit, sqrt(2 a |e|), k |e|)``: at most the speed from which a
    deceleration ``a`` (here half the available one, for margin) stops exactly on the goal,
    and proportional in the last stretch, so the goal is reached fast and without overshoot.
    """
    size = abs(error)
    return math.copysign(min(limit, math.sqrt(deceleration * size), gain * size), error)


class Robot:
    """The differential-drive robot in one PyBullet client, driven tick by tick.

    Every physics tick goes through ``tick``, which steps the simulation, advances the
    simulated clock ``time`` (an integer count of ticks times ``time_step``, so it never
    drifts) and calls ``on_tick`` (e.g. a frame recorder) with the robot.

    Args:
        client: the PyBullet physics client id (``p.connect(p.DIRECT)``).
        x, y, yaw: the starting pose on the floor (z = 0).
        time_step: the physics tick in seconds; it is set on the client, with gravity and
            ``SOLVER_ITERATIONS``.
        on_tick: called as ``on_tick(robot)`` after every tick, or None.
    """

    def __init__(self, client: int, x: float, y: float, yaw: float,
                 time_step: float = TIME_STEP,
                 on_tick: Callable[[Robot], None] | None = None):
        pybullet = import_pybullet()
        self._p = pybullet
        self.client = client
        self.time_step = time_step
        self.on_tick = on_tick
        self.ticks = 0
        pybullet.setTimeStep(time_step, physicsClientId=client)
        pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS,
                                           physicsClientId=client)
        self.body = pybullet.loadURDF(
            str(asset_path(*_URDF)), [x, y, AXLE_HEIGHT], self._orientation(yaw),
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        joints = {pybullet.getJointInfo(self.body, index, physicsClientId=client)[1].decode():
                  index for index in range(pybullet.getNumJoints(self.body,
                                                                  physicsClientId=client))}
        self.wheels = (joints["left_wheel_joint"], joints["right_wheel_joint"])
        for joint in joints.values():
            # Velocity control replaces PyBullet's default joint motors, which would brake.
            pybullet.setJointMotorControl2(self.body, joint, pybullet.VELOCITY_CONTROL, force=0,
                                           physicsClientId=client)
        self._last = self.pose()
        self._speed = 0.0
        self._turn_rate = 0.0

    # -- state ----------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the robot was created."""
        return self.ticks * self.time_step

    def pose(self) -> Pose:
        """The base's pose, read from the simulation."""
        position, orientation = self._p.getBasePositionAndOrientation(
            self.body, physicsClientId=self.client)
        return Pose(position[0], position[1], _yaw_of(orientation))

    def base_state(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """The base's position and orientation quaternion, as PyBullet reports them."""
        return self._p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)

    def show(self, position: Sequence[float], orientation: Sequence[float]) -> None:
        """Put the base at a recorded pose, for rendering only (the physics are not stepped)."""
        self._p.resetBasePositionAndOrientation(self.body, position, orientation,
                                                physicsClientId=self.client)

    def place(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at rest at a pose (calibration trials start from a clean pose)."""
        self._p.resetBasePositionAndOrientation(self.body, [x, y, AXLE_HEIGHT],
                                                self._orientation(yaw),
                                                physicsClientId=self.client)
        self._p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        for wheel in self.wheels:
            self._p.resetJointState(self.body, wheel, 0.0, 0.0, physicsClientId=self.client)
        self.command(0.0, 0.0)
        self._last = self.pose()

    # -- low level --------------------------------------------------------------------------
    def command(self, speed: float, turn_rate: float) -> None:
        """Set the wheel velocity targets for a body speed (m/s) and turn rate (rad/s)."""
        self._speed, self._turn_rate = speed, turn_rate
        half_track = turn_rate * TRACK / 2.0
        self._set_wheels((speed - half_track) / WHEEL_RADIUS,
                         (speed + half_track) / WHEEL_RADIUS)

    def _set_wheels(self, left: float, right: float) -> None:
        """Velocity targets for the two wheel joints, in rad/s, under the torque limit."""
        self._p.setJointMotorControlArray(
            self.body, self.wheels, self._p.VELOCITY_CONTROL, targetVelocities=[left, right],
            forces=[WHEEL_TORQUE, WHEEL_TORQUE], physicsClientId=self.client)

    def tick(self) -> tuple[Pose, float, float]:
        """Step the physics once; returns the new pose and the measured speed and turn rate.

        The speeds are finite differences of the pose over the tick (no extra query).
        """
        self._p.stepSimulation(physicsClientId=self.client)
        self.ticks += 1
        pose = self.pose()
        last, self._last = self._last, pose
        speed = ((pose.x - last.x) * math.cos(pose.yaw)
                 + (pose.y - last.y) * math.sin(pose.yaw)) / self.time_step
        turn_rate = wrap_angle(pose.yaw - last.yaw) / self.time_step
        if self.on_tick is not None:
            self.on_tick(self)
        return pose, speed, turn_rate

    def hold(self, duration: float) -> None:
        """Stand still, wheels braked, for ``duration`` simulated seconds."""
        self.command(0.0, 0.0)
        for _ in range(round(duration / self.time_step)):
            self.tick()

    def spin_wheels(self, duration: float, wheel_speed: float = 12.0) -> None:
        """Spin both wheels forward on a slippery patch: traction lost, the robot stays put.

        The wheels' friction is zero while they spin up, turn at ``wheel_speed`` rad/s for
        ``duration`` simulated seconds and brake to a halt; only then does the grip come
        back, so that the robot does not lurch.
        """
        self._set_friction(0.0)
        try:
            self._set_wheels(wheel_speed, wheel_speed)
            for _ in range(round(duration / self.time_step)):
                self.tick()
            self.hold(_SPIN_DOWN)
        finally:
            self._set_friction(_WHEEL_FRICTION)

    def _set_friction(self, friction: float) -> None:
        """The lateral friction of both wheels' contacts with the floor."""
        for wheel in self.wheels:
            self._p.changeDynamics(self.body, wheel, lateralFriction=friction,
                                   physicsClientId=self.client)

    def _orientation(self, yaw: float) -> list[float]:
        """The quaternion of an upright robot facing ``yaw``."""
        return [0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)]

    def _deadline(self) -> int:
        """The tick count by which the current manoeuvre must have finished."""
        return self.ticks + round(_MANOEUVRE_TIMEOUT / self.time_step)

    # -- controllers ----------------------------------------------------------------------
    def turn_to(self, yaw: float) -> Pose:
        """Turn in place until facing ``yaw`` (within ``YAW_TOLERANCE``) and at rest.

        Raises:
            ControlError: when the turn does not settle within the time limit.
        """
        deadline = self._deadline()
        pose, turn_rate = self._last, 0.0
        rate_step = MAX_TURN_ACCELERATION * self.time_step
        while True:
            error = wrap_angle(yaw - pose.yaw)
            if abs(error) < YAW_TOLERANCE and abs(turn_rate) < _STOPPED_TURN_RATE:
                break
            if self.ticks >= deadline:
                raise ControlError(f"turning to {math.degrees(yaw):.1f} deg did not settle; "
                                   f"the robot faces {math.degrees(pose.yaw):.1f} deg")
            wanted = _approach(error, TURN_GAIN, MAX_TURN_ACCELERATION, MAX_TURN_RATE)
            self.command(0.0, _clip(wanted - self._turn_rate, rate_step) + self._turn_rate)
            pose, _, turn_rate = self.tick()
        self.command(0.0, 0.0)
        return pose

    def drive_to(self, x: float, y: float, heading: float, reverse: bool = False) -> Pose:
        """Drive to the point ``(x, y)`` facing ``heading``, forward or in reverse.

        The robot is expected to face ``heading`` already (roughly): it moves along it,
        steering onto the point, stops on it and squares up to ``heading`` at the end.

        Raises:
            ControlError: when the robot does not arrive within the time limit.
        """
        deadline = self._deadline()
        pose, speed = self._last, 0.0
        speed_step = MAX_ACCELERATION * self.time_step
        while True:
            dx, dy = x - pose.x, y - pose.y
            along = dx * math.cos(pose.yaw) + dy * math.sin(pose.yaw)
            if abs(along) < POSITION_TOLERANCE and abs(speed) < _STOPPED_SPEED:
                break
            if self.ticks >= deadline:
                raise ControlError(f"driving to ({x:.3f}, {y:.3f}) did not arrive; the robot "
                                   f"is at ({pose.x:.3f}, {pose.y:.3f})")
            if math.hypot(dx, dy) > _STEER_RADIUS:
                bearing = math.atan2(dy, dx) + (math.pi if reverse else 0.0)
                steer = wrap_angle(bearing - pose.yaw)
            else:
                steer = wrap_angle(heading - pose.yaw)
            wanted = _approach(along, SPEED_GAIN, MAX_ACCELERATION, MAX_SPEED)
            self.command(_clip(wanted - self._speed, speed_step) + self._speed,
                         _clip(STEER_GAIN * steer, MAX_TURN_RATE))
            pose, speed, _ = self.tick()
        self.command(0.0, 0.0)
        return self.turn_to(heading)
