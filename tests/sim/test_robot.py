"""The differential-drive robot in real PyBullet (DIRECT): its URDF and its controllers."""

import math

import pybullet as p
import pytest
from navexplain.assets import asset_path
from navexplain.planning import MOVES
from navexplain.sim.robot import (
    AXLE_HEIGHT,
    WHEEL_RADIUS,
    ControlError,
    Robot,
    wrap_angle,
)
from navexplain.sim.scene import action_heading, build_scene, cell_center

CENTRED_METRES, SQUARE_RADIANS = 0.02, math.radians(2.0)


@pytest.fixture(scope="module")
def client():
    client = p.connect(p.DIRECT)
    yield client
    p.disconnect(client)


@pytest.fixture(scope="module")
def robot(client, paper_map):
    build_scene(client, paper_map)
    return Robot(client, *cell_center(paper_map, 18), math.pi / 2)


def test_urdf_has_two_continuous_wheels_and_frictionless_casters(client, robot):
    joints = {p.getJointInfo(robot.body, i, physicsClientId=client)[1].decode():
              p.getJointInfo(robot.body, i, physicsClientId=client)[2]
              for i in range(p.getNumJoints(robot.body, physicsClientId=client))}
    assert joints == {"left_wheel_joint": p.JOINT_REVOLUTE, "right_wheel_joint": p.JOINT_REVOLUTE,
                      "front_caster_joint": p.JOINT_FIXED, "back_caster_joint": p.JOINT_FIXED}
    for wheel in robot.wheels:  # continuous: no position limits
        lower, upper = p.getJointInfo(robot.body, wheel, physicsClientId=client)[8:10]
        assert lower > upper or (lower, upper) == (0.0, -1.0)
    for caster in (2, 3):
        assert p.getDynamicsInfo(robot.body, caster, physicsClientId=client)[1] == 0.0
    assert "diffbot" in asset_path("robot", "diffbot.urdf").read_text()


def test_base_centre_of_mass_is_at_its_origin(client, robot):
    local_inertial_position = p.getDynamicsInfo(robot.body, -1, physicsClientId=client)[3]
    assert local_inertial_position == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)


def test_robot_rests_on_its_wheels(robot, paper_map):
    robot.place(*cell_center(paper_map, 18), 0.0)
    robot.hold(0.5)
    position, _ = robot.base_state()
    assert position[2] == pytest.approx(AXLE_HEIGHT, abs=2e-3)
    assert robot.pose().x == pytest.approx(3.5, abs=1e-3)


@pytest.mark.parametrize("start", MOVES, ids=lambda a: a.word)
def test_turn_in_place_to_every_heading(robot, paper_map, start):
    x, y = cell_center(paper_map, 18)
    for target in MOVES:
        robot.place(x, y, action_heading(start))
        pose = robot.turn_to(action_heading(target))
        robot.hold(0.2)
        pose = robot.pose()
        assert abs(wrap_angle(pose.yaw - action_heading(target))) < SQUARE_RADIANS
        assert math.hypot(pose.x - x, pose.y - y) < CENTRED_METRES


@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
def test_drive_to_the_next_cell_centre(robot, paper_map, reverse):
    heading = math.pi / 2
    robot.place(*cell_center(paper_map, 18), heading)
    target = cell_center(paper_map, 13 if not reverse else 23)
    robot.drive_to(*target, heading, reverse=reverse)
    robot.hold(0.2)
    pose = robot.pose()
    assert math.hypot(pose.x - target[0], pose.y - target[1]) < CENTRED_METRES
    assert abs(wrap_angle(pose.yaw - heading)) < SQUARE_RADIANS


def test_spinning_wheels_leave_the_robot_in_place(client, robot, paper_map):
    x, y = cell_center(paper_map, 18)
    robot.place(x, y, 0.0)
    before = p.getJointState(robot.body, robot.wheels[0], physicsClientId=client)[0]
    robot.spin_wheels(0.8)
    after = p.getJointState(robot.body, robot.wheels[0], physicsClientId=client)[0]
    pose = robot.pose()
    assert (after - before) * WHEEL_RADIUS > 0.3  # the tyre turned more than 30 cm ...
    assert math.hypot(pose.x - x, pose.y - y) < CENTRED_METRES  # ... and the robot stayed
    assert p.getDynamicsInfo(robot.body, robot.wheels[0], physicsClientId=client)[1] == 1.0


def test_simulated_clock_counts_ticks(robot):
    ticks = robot.ticks
    robot.hold(0.5)
    assert robot.ticks - ticks == 60
    assert robot.time == robot.ticks * robot.time_step


def test_driving_into_an_obstacle_fails_loudly(robot, paper_map):
    robot.place(*cell_center(paper_map, 17), math.pi)  # obstacle 16 lies west of 17
    with pytest.raises(ControlError, match=r"driving to \(1\.500, 1\.500\) did not arrive"):
        robot.drive_to(*cell_center(paper_map, 16), math.pi)


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(0.25) == 0.25
