"""The differential-drive robot: its URDF, its sensors, and control on its own pose estimate.

The robot is sized after a Kobuki base (``assets/robot/diffbot.urdf``): 0.35 m across,
wheel radius 0.035 m, track 0.23 m, 2.4 kg, at most 0.7 m/s and 180 deg/s.

Kinematics (unicycle model of a differential drive):
    With wheel radius ``r`` and track ``b``, wheel angular velocities ``w_left, w_right``
    give the forward speed ``v = r (w_right + w_left) / 2`` and the turn rate
    ``omega = r (w_right - w_left) / b``. The controllers choose ``(v, omega)`` and command
    the inverse, ``w_left = (v - omega b / 2) / r``, ``w_right = (v + omega b / 2) / r``,
    as PyBullet velocity-control targets under a torque limit, once per physics tick.

Sensors (what the controllers see; they never read the ground-truth pose):
    * wheel encoders and a gyro -> odometry (as a Kobuki fuses them): each tick the wheel
      angle increments ``d_left, d_right`` (from the joint states, scaled by the encoders'
      per-move scale errors ``1 + e_left``, ``1 + e_right``) advance the estimate by
      ``ds = r (d_r + d_l) / 2`` along the estimated heading, which the gyro's turn rate
      (the base's angular velocity) turns by ``omega dt``. Spinning wheels therefore fool
      it: the estimate moves while the robot does not; a sideways shove it does not see;
    * a localisation fix (``Robot.take_fix``), e.g. from a ceiling camera or a laser map
      match, taken when the robot is at rest: the true pose plus Gaussian errors; it
      replaces the odometry estimate;
    * the bumper: the base link's collision cylinder touching anything
      (``getContactPoints`` of the base link; the base never touches the floor);
    * an accelerometer: the base's horizontal acceleration, from its velocity once per
      tick; an ``IMPACT_ACCELERATION`` well above what the motors produce is a jolt (a
      push, or the wheels gripping again after spinning).

Controllers (closed loop on the estimate):
    ``turn_to``: turn in place, ``omega`` on a braking curve toward the estimated heading
    error, under the rate and turn-acceleration limits.
    ``drive_to``: follow the straight line from where the estimate is to a point, forward
    or in reverse: ``v`` on a braking curve of the distance left along the line
    (acceleration limited), ``omega = k (heading error + atan(k_cross * cross-track
    error))``, which steers back onto the line when the robot has been shoved sideways.
    It returns early, with the robot braking, when the bumper touches or a jolt is felt.

The pose is the base link's frame (its centre of mass): ``x, y`` in metres, ``yaw`` in
radians, 0 facing east, counter-clockwise positive (the convention of
``navexplain.sim.scene``).
"""

from __future__ import annotations

import enum
import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import NamedTuple

from navexplain.assets import asset_path
from navexplain.sim.errors import ControlError

__all__ = [
    "AXLE_HEIGHT",
    "BODY_RADIUS",
    "IMPACT_ACCELERATION",
    "MASS",
    "MAX_SPEED",
    "MAX_TURN_RATE",
    "TIME_STEP",
    "TRACK",
    "WHEEL_FRICTION",
    "WHEEL_RADIUS",
    "ControlError",
    "Interruption",
    "Pose",
    "Robot",
    "import_pybullet",
    "wrap_angle",
    "yaw_of",
]

#: Geometry and mass of ``assets/robot/diffbot.urdf`` (a Kobuki base), in metres and kg.
WHEEL_RADIUS = 0.035
TRACK = 0.23
BODY_RADIUS = 0.175
AXLE_HEIGHT = 0.035
MASS = 2.4
#: The physics tick, in seconds: 60 Hz is stable for this robot (its wheels stay on the
#: floor through pushes and bumps) and keeps a one-cell move at about 150 ticks.
TIME_STEP = 1.0 / 60.0
#: Constraint-solver iterations per tick (PyBullet's default is 50).
SOLVER_ITERATIONS = 10
#: Kobuki's limits: top speed (m/s), acceleration (m/s^2), top turn rate (rad/s, 180 deg/s)
#: and turn acceleration (rad/s^2).
MAX_SPEED = 0.7
MAX_ACCELERATION = 1.0
MAX_TURN_RATE = math.pi
MAX_TURN_ACCELERATION = 2.0 * math.pi
#: Motor torque limit per wheel, in N m: 2 * 0.5 / 0.035 = 29 N at the rim, a little more
#: than the 24 N the floor's friction can take, so the wheels can also brake to a skid.
WHEEL_TORQUE = 0.5
#: Coulomb friction of the wheels' tyres (PyBullet multiplies it with the floor's 1.0).
WHEEL_FRICTION = 1.0
#: Gains: speed per metre near the goal, turn rate per radian, and the cross-track gain
#: (radians of heading correction per metre off the line, through an arctangent).
SPEED_GAIN = 4.0
TURN_GAIN = 6.0
STEER_GAIN = 4.0
CROSS_TRACK_GAIN = 3.0
#: Where a manoeuvre counts as done on the estimate: 1 cm, 1 degree.
POSITION_TOLERANCE = 0.01
YAW_TOLERANCE = math.radians(1.0)
#: A horizontal acceleration above this (m/s^2) is a jolt: the motors give at most
#: ``MAX_ACCELERATION`` forward and ``MAX_SPEED * MAX_TURN_RATE`` (2.2 m/s^2) sideways.
IMPACT_ACCELERATION = 5.0
#: Speeds under which the robot counts as at rest (m/s, rad/s), from the accelerometer's
#: integrated velocity (here the simulated base velocity) and the gyro.
_STOPPED_SPEED, _STOPPED_TURN_RATE = 0.01, 0.03
#: The longest a single manoeuvre may take, in simulated seconds, before it is a fault.
_MANOEUVRE_TIMEOUT = 12.0
_URDF = ("robot", "diffbot.urdf")


class Interruption(enum.Enum):
    """Why ``drive_to`` ended: it arrived, the bumper touched something, or a jolt was felt."""

    ARRIVED = "arrived"
    CONTACT = "contact"
    JOLT = "jolt"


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


def yaw_of(quaternion: Sequence[float]) -> float:
    """The yaw (rotation about z) of a quaternion ``(x, y, z, w)``."""
    x, y, z, w = quaternion
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _clip(value: float, limit: float) -> float:
    """``value`` clipped to ``[-limit, limit]``."""
    return max(-limit, min(limit, value))


def _approach(error: float, gain: float, deceleration: float, limit: float) -> float:
    """The velocity toward a goal ``error`` away: the braking curve, then proportional.

    ``sign(e) * min(limit, sqrt(a |e|), k |e|)``: at most the speed from which half the
    deceleration ``a`` stops on the goal, and proportional in the last stretch.
    """
    size = abs(error)
    return math.copysign(min(limit, math.sqrt(deceleration * size), gain * size), error)


class Robot:
    """The differential-drive robot in one PyBullet client, driven tick by tick.

    Every physics tick goes through ``tick``: it calls ``before_tick`` (disturbances
    apply their forces there), steps the simulation, advances the simulated clock ``time``
    (an integer count of ticks times ``time_step``, so it never drifts), reads the
    sensors (odometry, bumper, accelerometer) and calls ``on_tick`` (a frame recorder).

    Args:
        client: the PyBullet physics client id (``p.connect(p.DIRECT)``).
        x, y, yaw: the starting pose on the floor (z = 0); the estimate starts there too.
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
        self.before_tick: Callable[[Robot], None] | None = None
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
        #: The encoders' scale errors ``(e_left, e_right)`` for the current move.
        self.encoder_errors = (0.0, 0.0)
        #: The wheels' friction coefficient now (``set_wheel_friction``).
        self.wheel_friction = WHEEL_FRICTION
        self.place(x, y, yaw)

    # -- state ----------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the robot was created."""
        return self.ticks * self.time_step

    def pose(self) -> Pose:
        """The base's true pose, read from the simulation (not for the controllers)."""
        position, orientation = self._p.getBasePositionAndOrientation(
            self.body, physicsClientId=self.client)
        return Pose(position[0], position[1], yaw_of(orientation))

    def base_state(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """The base's position and orientation quaternion, as PyBullet reports them."""
        return self._p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)

    def show(self, position: Sequence[float], orientation: Sequence[float]) -> None:
        """Put the base at a recorded pose, for rendering only (the physics are not stepped)."""
        self._p.resetBasePositionAndOrientation(self.body, position, orientation,
                                                physicsClientId=self.client)

    def place(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at rest at a pose, its estimate exact (a trial's clean start)."""
        self._p.resetBasePositionAndOrientation(self.body, [x, y, AXLE_HEIGHT],
                                                self._orientation(yaw),
                                                physicsClientId=self.client)
        self._p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        for wheel in self.wheels:
            self._p.resetJointState(self.body, wheel, 0.0, 0.0, physicsClientId=self.client)
        self.set_wheel_friction(WHEEL_FRICTION)
        self.command(0.0, 0.0)
        # the bumper must not report the contacts of the pose before (PyBullet keeps the
        # last step's contact list until the next collision pass)
        self._p.performCollisionDetection(physicsClientId=self.client)
        self.estimate = Pose(x, y, yaw)
        self._wheel_angles = (0.0, 0.0)
        self._velocity = (0.0, 0.0)
        self.speed = 0.0
        self.turn_rate = 0.0
        self.jolt = False

    def take_fix(self, dx: float, dy: float, dyaw: float) -> Pose:
        """Replace the estimate by a localisation fix: the true pose offset by ``dx, dy, dyaw``."""
        truth = self.pose()
        self.estimate = Pose(truth.x + dx, truth.y + dy, wrap_angle(truth.yaw + dyaw))
        return self.estimate

    def bumper_contact(self) -> tuple[float, float] | None:
        """Where the bumper touches something now (a world ``(x, y)``), or None."""
        points = self._p.getContactPoints(bodyA=self.body, linkIndexA=-1,
                                          physicsClientId=self.client)
        return (points[0][5][0], points[0][5][1]) if points else None

    # -- low level --------------------------------------------------------------------------
    def command(self, speed: float, turn_rate: float) -> None:
        """Set the wheel velocity targets for a body speed (m/s) and turn rate (rad/s)."""
        self._speed, self._turn_rate = speed, turn_rate
        half_track = turn_rate * TRACK / 2.0
        self.set_wheels((speed - half_track) / WHEEL_RADIUS,
                        (speed + half_track) / WHEEL_RADIUS)

    def set_wheels(self, left: float, right: float) -> None:
        """Velocity targets for the two wheel joints, in rad/s, under the torque limit."""
        self._p.setJointMotorControlArray(
            self.body, self.wheels, self._p.VELOCITY_CONTROL, targetVelocities=[left, right],
            forces=[WHEEL_TORQUE, WHEEL_TORQUE], physicsClientId=self.client)

    def set_wheel_friction(self, friction: float) -> None:
        """The Coulomb friction of both tyres on the floor (a traction loss lowers it)."""
        self.wheel_friction = friction
        for wheel in self.wheels:
            self._p.changeDynamics(self.body, wheel, lateralFriction=friction,
                                   physicsClientId=self.client)

    def push(self, force_x: float, force_y: float) -> None:
        """Apply a horizontal force (N, world frame) at the base's centre for this tick."""
        position, _ = self.base_state()
        self._p.applyExternalForce(self.body, -1, [force_x, force_y, 0.0], position,
                                   self._p.WORLD_FRAME, physicsClientId=self.client)

    def tick(self) -> None:
        """Step the physics once and read the sensors (odometry, accelerometer, gyro)."""
        if self.before_tick is not None:
            self.before_tick(self)
        self._p.stepSimulation(physicsClientId=self.client)
        self.ticks += 1
        (left, _, _, _), (right, _, _, _) = self._p.getJointStates(
            self.body, self.wheels, physicsClientId=self.client)
        d_left = (left - self._wheel_angles[0]) * (1.0 + self.encoder_errors[0])
        d_right = (right - self._wheel_angles[1]) * (1.0 + self.encoder_errors[1])
        self._wheel_angles = (left, right)
        linear, angular = self._p.getBaseVelocity(self.body, physicsClientId=self.client)
        distance = WHEEL_RADIUS * (d_right + d_left) / 2.0
        turn = angular[2] * self.time_step  # the gyro
        x, y, yaw = self.estimate
        middle = yaw + turn / 2.0
        self.estimate = Pose(x + distance * math.cos(middle), y + distance * math.sin(middle),
                             wrap_angle(yaw + turn))
        acceleration = math.hypot(linear[0] - self._velocity[0],
                                  linear[1] - self._velocity[1]) / self.time_step
        self._velocity = (linear[0], linear[1])
        self.speed = math.hypot(linear[0], linear[1])
        self.turn_rate = angular[2]
        self.jolt = acceleration > IMPACT_ACCELERATION
        if self.on_tick is not None:
            self.on_tick(self)

    def hold(self, duration: float) -> None:
        """Stand still, wheels braked, for ``duration`` simulated seconds."""
        self.command(0.0, 0.0)
        for _ in range(round(duration / self.time_step)):
            self.tick()

    def brake(self) -> None:
        """Command the wheels to a halt and wait until the robot is at rest.

        Raises:
            ControlError: when the robot is still moving after the time limit.
        """
        self.command(0.0, 0.0)
        deadline = self._deadline()
        self.tick()
        while self.speed > _STOPPED_SPEED or abs(self.turn_rate) > _STOPPED_TURN_RATE:
            if self.ticks >= deadline:
                raise ControlError(f"the robot did not come to rest within "
                                   f"{_MANOEUVRE_TIMEOUT:g} s (still moving at {self.speed:.3f}"
                                   " m/s), so it cannot settle into a cell; the disturbances "
                                   "are too strong (lower --noise-scale)")
            self.tick()

    def _orientation(self, yaw: float) -> list[float]:
        """The quaternion of an upright robot facing ``yaw``."""
        return [0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)]

    def _deadline(self) -> int:
        """The tick count by which the current manoeuvre must have finished."""
        return self.ticks + round(_MANOEUVRE_TIMEOUT / self.time_step)

    # -- controllers ----------------------------------------------------------------------
    def turn_to(self, yaw: float) -> None:
        """Turn in place until the estimate faces ``yaw`` (within ``YAW_TOLERANCE``), at rest.

        Raises:
            ControlError: when the turn does not settle within the time limit.
        """
        deadline = self._deadline()
        rate_step = MAX_TURN_ACCELERATION * self.time_step
        while True:
            error = wrap_angle(yaw - self.estimate.yaw)
            if abs(error) < YAW_TOLERANCE and abs(self._turn_rate) < _STOPPED_TURN_RATE:
                break
            if self.ticks >= deadline:
                raise ControlError(f"turning to {math.degrees(yaw):.1f} deg did not settle; "
                                   f"the estimate faces {math.degrees(self.estimate.yaw):.1f} "
                                   "deg")
            wanted = _approach(error, TURN_GAIN, MAX_TURN_ACCELERATION, MAX_TURN_RATE)
            self.command(0.0, _clip(wanted - self._turn_rate, rate_step) + self._turn_rate)
            self.tick()
        self.command(0.0, 0.0)

    def drive_to(self, x: float, y: float, reverse: bool = False,
                 watch: bool = True) -> Interruption:
        """Follow the line from the estimate to ``(x, y)``, forward or in reverse.

        The robot is expected to face along the line already (roughly). With ``watch``, the
        drive ends early, braking, when the bumper touches something (``CONTACT``) or a
        jolt is felt (``JOLT``); otherwise it ends at rest on the point (``ARRIVED``).

        Raises:
            ControlError: when the robot does not arrive within the time limit.
        """
        deadline = self._deadline()
        start_x, start_y = self.estimate.x, self.estimate.y
        length = math.hypot(x - start_x, y - start_y)
        if length < POSITION_TOLERANCE:
            return Interruption.ARRIVED
        line = math.atan2(y - start_y, x - start_x)
        facing = wrap_angle(line + math.pi) if reverse else line
        sign = -1.0 if reverse else 1.0
        speed_step = MAX_ACCELERATION * self.time_step
        while True:
            ex, ey, yaw = self.estimate
            along = (x - ex) * math.cos(line) + (y - ey) * math.sin(line)
            cross = -(x - ex) * math.sin(line) + (y - ey) * math.cos(line)  # line left of robot: +
            if abs(along) < POSITION_TOLERANCE and abs(self._speed) < _STOPPED_SPEED:
                break
            if watch and self.bumper_contact() is not None:
                self.command(0.0, 0.0)
                return Interruption.CONTACT
            if watch and self.jolt:
                self.command(0.0, 0.0)
                return Interruption.JOLT
            if self.ticks >= deadline:
                raise ControlError(f"driving to ({x:.3f}, {y:.3f}) did not arrive; the "
                                   f"estimate is at ({ex:.3f}, {ey:.3f})")
            steer = wrap_angle(facing + math.atan(CROSS_TRACK_GAIN * cross) - yaw)
            wanted = sign * _approach(along, SPEED_GAIN, MAX_ACCELERATION, MAX_SPEED)
            self.command(_clip(wanted - self._speed, speed_step) + self._speed,
                         _clip(STEER_GAIN * steer, MAX_TURN_RATE))
            self.tick()
        self.command(0.0, 0.0)
        return Interruption.ARRIVED
