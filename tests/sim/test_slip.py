"""Outcomes decided by the physics: each disturbance alone, bumps with real contact, settling."""

import math

import numpy as np
import pybullet as p
import pytest
from navexplain.explanation import Preference
from navexplain.planning import (
    MOVES,
    Action,
    GridMDP,
    Objective,
    SlipKind,
    bundled_map_names,
    load_map,
    solve,
)
from navexplain.sim.disturbances import (
    DisturbanceParameters,
    MoveDisturbances,
    Push,
    TractionLoss,
)
from navexplain.sim.execution import Simulation, execute_plan
from navexplain.sim.robot import ControlError, wrap_angle
from navexplain.sim.scene import action_heading, cell_center
from navexplain.sim.slip import SettleError, carry_out, classify
from navexplain.sim.trials import ARENA, open_cells

INCIDENTS = {"stay": 0, "left": 1, "right": 2, "back": 3}
TRIALS = 24


def only(incident: int) -> DisturbanceParameters:
    """The shipped magnitudes with one incident certain and the others impossible."""
    return DisturbanceParameters().with_rates(*(1.0 if index == incident else 0.0
                                                for index in range(4)))


@pytest.mark.parametrize("name", bundled_map_names())
def test_without_noise_every_move_reaches_its_intended_cell(name):
    plan = solve(GridMDP(load_map(name)), Objective.SHORTEST)
    result = execute_plan(plan, Preference(), None, 0, gif=False, noise_scale=0.0)
    assert result.reached_destination
    assert all(step.outcome.slip is SlipKind.INTENDED and not step.outcome.bump
               and step.outcome.causes == () for step in result.steps)
    assert [step.outcome.cell for step in result.steps[:-1]] == [
        step.intended_cell for step in result.steps[:-1]]


@pytest.mark.parametrize("outcome", INCIDENTS)
def test_each_disturbance_alone_produces_its_outcome(outcome):
    mdp = GridMDP(ARENA)
    cells = open_cells(mdp)
    rng = np.random.default_rng(11)
    labels = []
    with Simulation(mdp, parameters=only(INCIDENTS[outcome])) as simulation:
        for trial in range(TRIALS):
            cell = cells[trial % len(cells)]
            simulation.reset(cell, action_heading(MOVES[trial % 4]))
            step = simulation.step(trial, cell, MOVES[(trial // 4) % 4], rng)
            labels.append(step.outcome.label)
            assert step.outcome.cell == simulation.cell()  # read from the pose
    assert labels.count(outcome) >= TRIALS - 2, labels


def test_no_disturbance_means_the_intended_cell_from_open_cells():
    mdp = GridMDP(ARENA)
    rng = np.random.default_rng(3)
    with Simulation(mdp, parameters=DisturbanceParameters().with_rates(0, 0, 0, 0)) as sim:
        for trial, cell in enumerate(open_cells(mdp)):
            sim.reset(cell)
            step = sim.step(trial, cell, MOVES[trial % 4], rng)
            assert step.outcome.label == "intended"


def test_a_move_into_an_obstacle_touches_it_and_the_robot_recovers(paper_mdp):
    # obstacle 16 lies west of 17 on the paper map
    touched = set()
    with Simulation(paper_mdp, cell=17, noise_scale=0.0) as simulation:
        robot = simulation.robot

        def watch(robot):
            touched.update(point[2] for point in p.getContactPoints(
                bodyA=robot.body, linkIndexA=-1, physicsClientId=robot.client))

        robot.on_tick = watch
        step = simulation.step(0, 17, Action.WEST, np.random.default_rng(0))
        assert touched == {simulation.scene.obstacles[16]}
        assert (step.outcome.cell, step.outcome.slip, step.outcome.bump,
                step.outcome.contact) == (17, SlipKind.INTENDED, True, True)
        x, y = cell_center(paper_mdp.grid_map, 17)
        assert math.hypot(step.pose.x - x, step.pose.y - y) < 0.08  # settled on its centre
        assert robot.bumper_contact() is None


def test_a_shove_into_the_wall_is_a_sideways_bump(paper_mdp):
    # cell 0 is the north-west corner: a shove to the left of a robot moving east hits the
    # northern wall
    touched = set()
    with Simulation(paper_mdp, cell=0, parameters=only(INCIDENTS["left"])) as simulation:
        simulation.robot.on_tick = lambda robot: touched.update(
            point[2] for point in p.getContactPoints(bodyA=robot.body, linkIndexA=-1,
                                                     physicsClientId=robot.client))
        step = simulation.step(0, 0, Action.SOUTH, np.random.default_rng(5))
    # moving south, the robot's left is east: the shove takes it into cell 1
    assert step.outcome.slip is SlipKind.LEFT and step.outcome.cell == 1
    with Simulation(paper_mdp, cell=0, parameters=only(INCIDENTS["left"])) as simulation:
        simulation.robot.on_tick = lambda robot: touched.update(
            point[2] for point in p.getContactPoints(bodyA=robot.body, linkIndexA=-1,
                                                     physicsClientId=robot.client))
        step = simulation.step(0, 0, Action.EAST, np.random.default_rng(5))
    assert touched & set(simulation.scene.walls)
    assert (step.outcome.cell, step.outcome.slip, step.outcome.bump, step.outcome.contact) == (
        0, SlipKind.LEFT, True, True)


def test_strong_shoves_carry_the_robot_to_cells_the_mdp_cannot_name():
    mdp = GridMDP(ARENA)
    rng = np.random.default_rng(8)
    labels = []
    with Simulation(mdp, parameters=only(INCIDENTS["left"]), noise_scale=1.6) as simulation:
        for trial in range(8):
            simulation.reset(21, 0.0)  # row 3, col 3: two free cells on every side
            labels.append(simulation.step(trial, 21, Action.EAST, rng).outcome.label)
    assert "other" in labels


def test_classify_names_each_neighbour_and_calls_the_rest_other(paper_mdp):
    # from 18 (row 3, col 3) moving north: 13 ahead, 17 left, 19 right, 23 behind
    assert [classify(paper_mdp, 18, Action.NORTH, cell, None).label
            for cell in (13, 17, 19, 23, 18, 12, 24)] == [
        "intended", "left", "right", "back", "stay", "other", "other"]
    bumped = classify(paper_mdp, 17, Action.WEST, 17, 0.05)
    assert (bumped.slip, bumped.bump) == (SlipKind.INTENDED, True)


def test_a_robot_that_cannot_settle_is_an_error(paper_mdp):
    # a shove on a floor without any friction: the wheels cannot take the robot anywhere
    endless_ice = MoveDisturbances(TractionLoss(0.0, 1e9, 0.0),
                                   (Push(0.0, 0.1, 20.0, math.pi / 2, "push_left"),))
    with Simulation(paper_mdp, cell=18) as simulation, pytest.raises(
            (SettleError, ControlError), match="settle"):
        carry_out(simulation.robot, paper_mdp, 18, Action.NORTH, endless_ice,
                  np.random.default_rng(0))


@pytest.mark.parametrize("outcome, facing", [("left", Action.WEST), ("right", Action.EAST),
                                             ("back", Action.NORTH), ("stay", Action.NORTH)],
                         ids=["left", "right", "back", "stay"])
def test_a_settled_robot_faces_the_heading_the_narration_tells(outcome, facing):
    # heading_after: a sideways slip leaves it facing the slip's side, else its move
    mdp = GridMDP(ARENA)
    with Simulation(mdp, cell=21, parameters=only(INCIDENTS[outcome])) as simulation:
        simulation.reset(21, 0.0)  # row 3, col 3: four free neighbours; facing east
        step = simulation.step(0, 21, Action.NORTH, np.random.default_rng(4))
    assert step.outcome.label == outcome
    assert abs(wrap_angle(step.pose.yaw - action_heading(facing))) < math.radians(3)


def test_reset_puts_the_robot_on_a_free_cell_only(paper_mdp):
    with Simulation(paper_mdp) as simulation:
        simulation.reset(18, 0.0)
        assert simulation.cell() == 18 and simulation.robot.estimate == (3.5, 1.5, 0.0)
        with pytest.raises(ValueError, match="cell 16 is an obstacle"):
            simulation.reset(16)
        with pytest.raises(ValueError, match="cell 99 is not on the 5x5 map"):
            simulation.reset(99)
