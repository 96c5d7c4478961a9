"""The grid MDP on the paper map and on tiny maps whose values are worked out by hand."""

import numpy as np
import pytest
from navexplain.planning import (
    Action,
    GridMDP,
    Objective,
    SlipKind,
    Transition,
    TransitionModel,
    parse_map,
    solve,
)
from navexplain.planning import mdp as mdp_module


def transitions(mdp, state, action):
    return [(t.next_state, pytest.approx(t.probability), t.slip)
            for t in mdp.successors(state, action)]


def test_successors_keep_each_slip_kind_apart(paper_mdp):
    # Cell 20 is the bottom-left corner: south and west are off the map.
    assert transitions(paper_mdp, 20, Action.EAST) == [
        (21, 0.8, SlipKind.INTENDED), (20, 0.05, SlipKind.STAY), (15, 0.05, SlipKind.LEFT),
        (20, 0.05, SlipKind.RIGHT), (20, 0.05, SlipKind.BACK)]


def test_a_move_into_an_obstacle_stays_put(paper_mdp):
    # North of the landmark (cell 12) is the obstacle at cell 7.
    assert paper_mdp.successor_distribution(12, Action.NORTH) == {
        12: pytest.approx(0.85), 11: pytest.approx(0.05), 13: pytest.approx(0.05),
        17: pytest.approx(0.05)}
    assert paper_mdp.move(12, Action.NORTH) == 12


def test_neighbour_table_of_a_corner(paper_mdp):
    # MOVES order: north, south, east, west; blocked moves point back at the cell.
    assert paper_mdp.neighbours[0].tolist() == [0, 5, 1, 0]
    assert paper_mdp.neighbours[12].tolist() == [12, 17, 13, 11]


@pytest.mark.parametrize("shape", [(1, 7), (7, 1), (13, 17)])
def test_the_compiled_neighbour_table_is_numpys(shape):
    # Large maps build the table in a compiled pass, small ones in NumPy: the same table,
    # obstacles and edges included (a third of the cells blocked, seeded).
    free = np.random.default_rng(5).random(shape) > 1 / 3
    compiled = mdp_module._neighbour_table(free, compiled=True)
    assert compiled.dtype == np.int32
    assert np.array_equal(compiled, mdp_module._neighbour_table(free, compiled=False))


def test_destination_only_stops(paper_mdp):
    assert paper_mdp.actions(4) == (Action.STOP,)
    assert paper_mdp.successors(4, Action.STOP) == (Transition(4, 1.0, SlipKind.INTENDED),)
    with pytest.raises(ValueError, match=r"stop is only available at the destination \(cell "
                                         r"4\), not in cell 20"):
        paper_mdp.successors(20, Action.STOP)


def test_distances_to_destination(paper_mdp):
    distances = paper_mdp.distances_to_destination()
    assert distances[20] == 8  # the shortest route of the reference table has 8 moves
    assert distances[4] == 0
    assert distances[7] == -1  # an obstacle


def test_step_costs_count_steps_and_crowded_entries(paper_mdp):
    assert paper_mdp.step_cost(12, Action.EAST, 13, crowd_weight=100.0) == 101.0
    assert paper_mdp.step_cost(12, Action.NORTH, 12, crowd_weight=100.0) == 1.0
    assert paper_mdp.step_cost(4, Action.STOP, 4, crowd_weight=100.0) == 0.0


def test_custom_transition_model_splits_the_rest_by_weight():
    model = TransitionModel(success_probability=0.9, stay_weight=3.0, left_weight=1.0,
                            right_weight=0.0, back_weight=0.0)
    probabilities = model.outcome_probabilities()
    assert probabilities[SlipKind.STAY] == pytest.approx(0.075)
    assert probabilities[SlipKind.LEFT] == pytest.approx(0.025)
    assert probabilities[SlipKind.RIGHT] == 0.0
    mdp = GridMDP(parse_map('layout = "S . D"'), model)
    # Zero-probability outcomes are left out.
    assert [t.slip for t in mdp.successors(1, Action.EAST)] == [
        SlipKind.INTENDED, SlipKind.STAY, SlipKind.LEFT]


@pytest.mark.parametrize("arguments, message", [
    ({"success_probability": 0.0}, r"success_probability must be in \(0, 1\], got 0.0"),
    ({"success_probability": 1.5}, r"success_probability must be in \(0, 1\], got 1.5"),
    ({"stay_weight": -1.0}, r"slip weights must be non-negative and not all zero"),
    ({"stay_weight": 0, "left_weight": 0, "right_weight": 0, "back_weight": 0},
     r"slip weights must be non-negative and not all zero, got \(0, 0, 0, 0\)"),
])
def test_transition_model_rejects_bad_parameters(arguments, message):
    with pytest.raises(ValueError, match=message):
        TransitionModel(**arguments)


def test_actions_turn_and_parse():
    assert (Action.NORTH.left, Action.NORTH.right, Action.NORTH.back) == (
        Action.WEST, Action.EAST, Action.SOUTH)
    assert Action.EAST.delta == (0, 1)
    assert [Action.parse(word) for word in ("n", "South", " east ", "STOP")] == [
        Action.NORTH, Action.SOUTH, Action.EAST, Action.STOP]
    with pytest.raises(ValueError, match="unknown action 'up'; expected north, south, east"):
        Action.parse("up")
    assert SlipKind.LEFT.direction(Action.SOUTH) is Action.EAST
    assert SlipKind.STAY.direction(Action.SOUTH) is None


def test_objectives():
    assert [o.default_crowd_weight for o in Objective] == [0.0, 100.0, 1.0]
    assert Objective.parse(" Balanced ").phrase == "the shortest and safest route"
    with pytest.raises(ValueError, match="unknown objective 'fast'; expected one of: shortest, "
                                         "safest, balanced"):
        Objective.parse("fast")


# -- tiny maps solved by hand ----------------------------------------------------------
def test_two_cells_by_hand():
    # From S moving east: 0.8 reaches D, every other outcome stays: V = 1 + 0.2 V.
    plan = solve(GridMDP(parse_map('layout = "S D"')), Objective.SHORTEST)
    assert plan.values.tolist() == pytest.approx([1.25, 0.0])
    assert plan.action(0) is Action.EAST


@pytest.mark.parametrize("objective, start_value", [
    (Objective.SHORTEST, 2.578125), (Objective.BALANCED, 3.828125),
    (Objective.SAFEST, 127.578125)])
def test_crowded_corridor_by_hand(objective, start_value):
    # "S x D", moving east with crowd weight w (cells 0, 1, 2):
    #   V1 = 0.8 * 1 + 0.15 * (1 + w + V1) + 0.05 * (1 + V0)   (stay/left/right stay in x)
    #   V0 = 0.8 * (1 + w + V1) + 0.2 * (1 + V0)
    # gives V1 = 1.328125 + 0.25 w and V0 = 2.578125 + 1.25 w.
    mdp = GridMDP(parse_map('layout = "S x D"'))
    plan = solve(mdp, objective)
    weight = objective.default_crowd_weight
    assert plan.values.tolist() == pytest.approx([start_value, 1.328125 + 0.25 * weight, 0.0])
    backup = mdp.bellman_backup(plan.values, weight)
    assert backup[0, Action.EAST] == pytest.approx(start_value)
    assert backup[1, Action.EAST] == pytest.approx(plan.values[1])


def test_bellman_backup_is_the_expected_cost_after_one_move(paper_mdp):
    values = np.arange(paper_mdp.num_cells, dtype=float)
    backup = paper_mdp.bellman_backup(values, crowd_weight=2.0)
    expected = sum(p * (1 + 2.0 * paper_mdp.crowded[s] + values[s])
                   for s, p in paper_mdp.successor_distribution(12, Action.EAST).items())
    assert backup[12, Action.EAST] == pytest.approx(expected)
