"""The differential-drive robot in real PyBullet (DIRECT): its URDF, sensors and controllers."""

import math

import pybullet as p
import pytest
from navexplain.assets import asset_path
from navexplain.planning import MOVES
from navexplain.sim.robot import (
    AXLE_HEIGHT,
    BODY_RADIUS,
    MASS,
    MAX_SPEED,
    TRACK,
    WHEEL_RADIUS,
    Interruption,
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
def scene(client, paper_map):
    return build_scene(client, paper_map)


@pytest.fixture(scope="module")
def robot(client, scene, paper_map):
    return Robot(client, *cell_center(paper_map, 18), math.pi / 2)


def test_urdf_is_a_kobuki_sized_base(client, robot):
    joints = {p.getJointInfo(robot.body, i, physicsClientId=client)[1].decode():
              p.getJointInfo(robot.body, i, physicsClientId=client)
              for i in range(p.getNumJoints(robot.body, physicsClientId=client))}
    assert {name: info[2] for name, info in joints.items()} == {
        "left_wheel_joint": p.JOINT_REVOLUTE, "right_wheel_joint": p.JOINT_REVOLUTE,
        "front_caster_joint": p.JOINT_FIXED, "back_caster_joint": p.JOINT_FIXED}
    for wheel in robot.wheels:  # continuous: no position limits
        lower, upper = p.getJointInfo(robot.body, wheel, physicsClientId=client)[8:10]
        assert lower > upper or (lower, upper) == (0.0, -1.0)
    left, right = (joints[name][14][1] for name in ("left_wheel_joint", "right_wheel_joint"))
    assert left - right == pytest.approx(TRACK) == pytest.approx(0.23)
    wheel_shape = p.getCollisionShapeData(robot.body, robot.wheels[0], physicsClientId=client)
    assert wheel_shape[0][3][0] == pytest.approx(WHEEL_RADIUS) == pytest.approx(0.035)
    low, high = p.getAABB(robot.body, -1, physicsClientId=client)  # the bumper's box
    assert (high[0] - low[0]) / 2 == pytest.approx(BODY_RADIUS, abs=0.01)
    assert pytest.approx(0.175) == BODY_RADIUS
    masses = [p.getDynamicsInfo(robot.body, link, physicsClientId=client)[0]
              for link in range(-1, 4)]
    assert sum(masses) == pytest.approx(MASS) == pytest.approx(2.4)
    for caster in (2, 3):
        assert p.getDynamicsInfo(robot.body, caster, physicsClientId=client)[1] == 0.0
    assert "Kobuki" in asset_path("robot", "diffbot.urdf").read_text()


def test_base_centre_of_mass_is_at_its_origin(client, robot):
    local_inertial_position = p.getDynamicsInfo(robot.body, -1, physicsClientId=client)[3]
    assert local_inertial_position == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)


def test_robot_rests_on_its_wheels_and_the_bumper_touches_nothing(robot, paper_map):
    robot.place(*cell_center(paper_map, 18), 0.0)
    robot.hold(0.5)
    position, _ = robot.base_state()
    assert position[2] == pytest.approx(AXLE_HEIGHT, abs=2e-3)
    assert robot.pose().x == pytest.approx(3.5, abs=1e-3)
    assert robot.bumper_contact() is None


@pytest.mark.parametrize("start", MOVES, ids=lambda a: a.word)
def test_turn_in_place_to_every_heading(robot, paper_map, start):
    x, y = cell_center(paper_map, 18)
    for target in MOVES:
        robot.place(x, y, action_heading(start))
        robot.turn_to(action_heading(target))
        robot.hold(0.2)
        pose = robot.pose()
        assert abs(wrap_angle(pose.yaw - action_heading(target))) < SQUARE_RADIANS
        assert math.hypot(pose.x - x, pose.y - y) < CENTRED_METRES


@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
def test_drive_to_the_next_cell_centre_within_the_speed_limit(robot, paper_map, reverse):
    heading = math.pi / 2
    robot.place(*cell_center(paper_map, 18), heading)
    target = cell_center(paper_map, 13 if not reverse else 23)
    speeds = []
    robot.on_tick = lambda robot: speeds.append(robot.speed)
    try:
        assert robot.drive_to(*target, reverse=reverse) is Interruption.ARRIVED
    finally:
        robot.on_tick = None
    robot.hold(0.2)
    pose = robot.pose()
    assert math.hypot(pose.x - target[0], pose.y - target[1]) < CENTRED_METRES
    assert abs(wrap_angle(pose.yaw - heading)) < SQUARE_RADIANS
    assert MAX_SPEED * 0.95 < max(speeds) < MAX_SPEED * 1.05


def test_the_controller_corrects_a_sideways_error(robot, paper_map):
    x, y = cell_center(paper_map, 18)
    robot.place(x + 0.15, y, math.pi / 2)  # 15 cm east of the line to the centre of 13
    target = cell_center(paper_map, 13)
    robot.drive_to(target[0], target[1])
    assert abs(robot.pose().x - target[0]) < CENTRED_METRES


def test_spinning_wheels_fool_the_odometry(robot, paper_map):
    x, y = cell_center(paper_map, 18)
    robot.place(x, y, math.pi / 2)
    robot.set_wheel_friction(0.005)
    try:
        assert robot.drive_to(x, y + 1.0) is Interruption.ARRIVED
    finally:
        robot.set_wheel_friction(1.0)
    assert robot.estimate.y - y == pytest.approx(1.0, abs=0.02)  # it believes it arrived
    assert robot.pose().y - y < 0.5  # but it is still in its cell


def test_the_bumper_touches_an_obstacle_for_real(client, robot, scene, paper_map):
    robot.place(*cell_center(paper_map, 17), math.pi)  # obstacle 16 lies west of 17
    assert robot.drive_to(*cell_center(paper_map, 16)) is Interruption.CONTACT
    touching = {point[2] for point in p.getContactPoints(bodyA=robot.body, linkIndexA=-1,
                                                         physicsClientId=client)}
    assert touching == {scene.obstacles[16]}
    assert robot.pose().x - BODY_RADIUS == pytest.approx(2.0, abs=0.01)  # the box's face


def test_a_push_is_felt_as_a_jolt(robot, paper_map):
    x, y = cell_center(paper_map, 18)
    robot.place(x, y, math.pi / 2)
    start = robot.ticks

    def shove(robot):  # 40 N westwards for 6 ticks, 0.2 s after setting off
        if 12 <= robot.ticks - start < 18:
            robot.push(-40.0, 0.0)

    robot.before_tick = shove
    try:
        assert robot.drive_to(x, y + 1.0) is Interruption.JOLT
        robot.brake()
    finally:
        robot.before_tick = None
    assert robot.pose().x < x - 0.05  # shoved west, which the odometry cannot see
    assert abs(robot.estimate.x - x) < 0.01


def test_simulated_clock_counts_ticks(robot):
    ticks = robot.ticks
    robot.hold(0.5)
    assert robot.ticks - ticks == round(0.5 / robot.time_step)
    assert robot.time == robot.ticks * robot.time_step


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(0.25) == 0.25
