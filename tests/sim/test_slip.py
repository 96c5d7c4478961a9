"""Slip draws follow the transition model; the physics realise exactly the drawn outcome."""

import math

import numpy as np
import pytest
from navexplain.planning import (
    MOVES,
    Action,
    CellKind,
    GridMDP,
    SlipKind,
    Transition,
    TransitionModel,
)
from navexplain.sim.calibration import chi_square_statistic, chi_square_survival
from navexplain.sim.execution import Simulation
from navexplain.sim.robot import wrap_angle
from navexplain.sim.scene import action_heading, cell_center
from navexplain.sim.slip import (
    RealisationError,
    StepOutcome,
    draw_transition,
    is_bump,
    realise,
    realised_slip,
)

CENTRED_METRES, SQUARE_RADIANS = 0.02, math.radians(2.0)

# One cell of every kind on the paper map (see assets/maps/paper.toml):
#   . . . . D      0 corner: border north and west      12 landmark, obstacle north
#   . . # . .      6 corridor, obstacle east            13 crowded, obstacle east
#   # . L x #      18 crowded, all neighbours free      20 start: border south and west
#   . # . x .      4 destination (stop)
#   S . . . .
CELLS = {"corner": 0, "next-to-obstacle": 6, "landmark": 12, "crowded": 13, "open": 18,
         "start": 20}


@pytest.fixture(scope="module")
def simulation(paper_mdp):
    with Simulation(paper_mdp) as simulation:
        yield simulation


def centred_in(simulation, cell):
    pose = simulation.robot.pose()
    x, y = cell_center(simulation.mdp.grid_map, cell)
    yaw_off_square = wrap_angle(pose.yaw - round(pose.yaw / (math.pi / 2)) * math.pi / 2)
    return math.hypot(pose.x - x, pose.y - y) < CENTRED_METRES and (
        abs(yaw_off_square) < SQUARE_RADIANS)


@pytest.mark.parametrize("cell", CELLS.values(), ids=CELLS.keys())
def test_every_outcome_of_every_action_is_realised_exactly_and_centred(simulation, cell):
    mdp = simulation.mdp
    for action in MOVES:
        for transition in mdp.successors(cell, action):
            simulation.robot.place(*cell_center(mdp.grid_map, cell), math.pi / 2)
            realise(simulation.robot, mdp, cell, action, transition)
            outcome = realised_slip(mdp, cell, action, simulation.cell(), transition.slip)
            label = f"cell {cell} {action.word} {transition.slip.value}"
            assert outcome == StepOutcome(transition.next_state, transition.slip,
                                          is_bump(cell, transition)), label
            assert centred_in(simulation, transition.next_state), label


def test_blocked_moves_bump_and_stay(simulation):
    # The start (20) is in the south-west corner: west and south run into the border.
    mdp = simulation.mdp
    x, y = cell_center(mdp.grid_map, 20)
    for action in (Action.WEST, Action.SOUTH):
        transition = Transition(20, 0.8, SlipKind.INTENDED)
        simulation.robot.place(x, y, 0.0)
        reach: list[float] = []

        def measure(robot, reach=reach):
            reach.append(math.hypot(robot.pose().x - x, robot.pose().y - y))

        simulation.robot.on_tick = measure
        try:
            realise(simulation.robot, mdp, 20, action, transition)
        finally:
            simulation.robot.on_tick = None
        assert 0.3 < max(reach) < 0.5  # drove toward the border, stopped short, came back
        assert realised_slip(mdp, 20, action, simulation.cell(), SlipKind.INTENDED) == (
            StepOutcome(20, SlipKind.INTENDED, True))
        assert centred_in(simulation, 20)
        pose = simulation.robot.pose()
        assert abs(wrap_angle(pose.yaw - action_heading(action))) < SQUARE_RADIANS


def test_stop_at_the_destination_rests_in_place(simulation, paper_mdp):
    simulation.robot.place(*cell_center(paper_mdp.grid_map, 4), 0.0)
    transition = paper_mdp.successors(4, Action.STOP)[0]
    realise(simulation.robot, paper_mdp, 4, Action.STOP, transition)
    assert realised_slip(paper_mdp, 4, Action.STOP, simulation.cell(), transition.slip) == (
        StepOutcome(4, SlipKind.INTENDED, False))


def test_an_unreachable_outcome_cell_is_reported(paper_mdp):
    with pytest.raises(RealisationError, match=r"from cell 18 \(north\) to cell 0, which no "
                       r"slip of that step reaches; expected one of \[13, 17, 18, 19, 23\]"):
        realised_slip(paper_mdp, 18, Action.NORTH, 0, SlipKind.INTENDED)
    with pytest.raises(RealisationError, match="to off the map"):
        realised_slip(paper_mdp, 18, Action.NORTH, None, SlipKind.INTENDED)


def test_a_pose_outcome_that_differs_from_the_attempt_is_told_truthfully(paper_mdp):
    # Attempted a move north from 18 but ended back in 18: that is a stay, not "intended".
    assert realised_slip(paper_mdp, 18, Action.NORTH, 18, SlipKind.INTENDED) == (
        StepOutcome(18, SlipKind.STAY, False))


@pytest.mark.parametrize("model", [TransitionModel(), TransitionModel(0.55, 3, 1, 2, 0)],
                         ids=["default", "skewed"])
def test_draws_follow_the_transition_model(paper_mdp, model):
    mdp = GridMDP(paper_mdp.grid_map, model)
    rng = np.random.default_rng(12345)
    draws = 20000
    counts = dict.fromkeys(SlipKind, 0)
    for _ in range(draws):
        counts[draw_transition(mdp, 18, Action.NORTH, rng).slip] += 1
    probabilities = model.outcome_probabilities()
    kinds = [slip for slip in SlipKind if probabilities[slip] > 0]
    assert counts[SlipKind.BACK] == 0 or SlipKind.BACK in kinds
    statistic = chi_square_statistic([counts[k] for k in kinds],
                                     [draws * probabilities[k] for k in kinds])
    assert chi_square_survival(statistic, len(kinds) - 1) > 0.001


def test_a_draw_consumes_one_number_and_repeats_with_the_seed(paper_mdp):
    first = [draw_transition(paper_mdp, 13, Action.NORTH, np.random.default_rng(3))
             for _ in range(3)]
    assert first[0] == first[1] == first[2]
    rng, reference = np.random.default_rng(9), np.random.default_rng(9)
    draw_transition(paper_mdp, 13, Action.NORTH, rng)
    reference.random()
    assert rng.random() == reference.random()


def test_blocked_slips_are_bumps_not_stays(paper_mdp):
    by_slip = {t.slip: t for t in paper_mdp.successors(13, Action.NORTH)}
    assert paper_mdp.grid_map.kind(14) is CellKind.OBSTACLE
    assert is_bump(13, by_slip[SlipKind.RIGHT])  # east of 13 is obstacle 14
    assert not is_bump(13, by_slip[SlipKind.STAY])
    assert not is_bump(13, by_slip[SlipKind.INTENDED])
