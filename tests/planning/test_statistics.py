"""Exact route statistics: hand-computed corridors, both backends, reach probability.

The paper map's reference table is tests/planning/test_reference.py; here: the rest.
Derivations use the default slip model (0.8 intended; 0.05 stay, left, right, back).

Corridor ``S x D`` moving east: E[steps] are the shortest values of test_solver
(2.578125 from S). E[crowded entries]: x0 = 0.8 (1 + x1) + 0.2 x0 and
x1 = 0.15 (1 + x1) + 0.05 x0 (staying in the crowded cell 1 enters it again), so
x1 = 0.25 and x0 = 1.25.
Corridor ``S D``: the robot arrives in each step with probability 0.8, so
P(arrive within k steps) = 1 - 0.2^k.
"""

import itertools

import numpy as np
import pytest
from navexplain.planning import (
    ARRIVAL_TOLERANCE,
    MOVES,
    Action,
    GridMDP,
    Objective,
    PolicyError,
    TransitionModel,
    arrival,
    kernels,
    nominal_route,
    parse_map,
    policy_values,
    reach_probability,
    route_statistics,
    solve,
)
from navexplain.planning.iteration import slip_tables
from navexplain.sim.bench.maps import make_map

BACKENDS = pytest.mark.parametrize("kernel", [False, True], ids=["numpy", "kernel"])
EAST, WEST, STOP = int(Action.EAST), int(Action.WEST), int(Action.STOP)


def corridor(layout: str, model: TransitionModel | None = None) -> GridMDP:
    return GridMDP(parse_map(f'layout = """\n{layout}\n"""'), model)


@BACKENDS
def test_corridor_statistics_by_hand(kernel):
    mdp = corridor("S x D")
    policy = np.array([EAST, EAST, STOP], dtype=np.int8)
    statistics = route_statistics(mdp, policy, kernel=kernel)
    assert statistics.expected_steps == pytest.approx(2.578125, rel=1e-10)
    assert statistics.expected_crowded == pytest.approx(1.25, rel=1e-10)
    assert (statistics.nominal_steps, statistics.nominal_crowded) == (2, 1)
    from_middle = route_statistics(mdp, policy, cell=1, kernel=kernel)
    assert from_middle.expected_crowded == pytest.approx(0.25, rel=1e-10)


@BACKENDS
def test_reach_probability_of_one_step_corridor(kernel):
    mdp = corridor("S D")
    policy = np.array([EAST, STOP], dtype=np.int8)
    for steps in range(6):
        assert reach_probability(mdp, policy, steps, kernel=kernel) == pytest.approx(
            1 - 0.2**steps, abs=1e-15)


@BACKENDS
def test_reach_probability_is_monotone_and_tends_to_one(kernel, paper_mdp, safest_plan):
    arrivals = [arrival(paper_mdp, safest_plan.policy, steps, kernel=kernel)
                for steps in range(0, 200, 5)]
    probabilities = [a.probability for a in arrivals]
    assert probabilities[0] == 0.0
    # Monotone within the stated error bounds (the kernel stops early once the mass
    # left cannot change the answer by more than its bound).
    assert all(b.probability + b.error_bound >= a.probability - a.error_bound
               for a, b in itertools.pairwise(arrivals))
    assert all(0.0 <= a.error_bound <= ARRIVAL_TOLERANCE for a in arrivals)
    assert probabilities[-1] == pytest.approx(1.0, abs=1e-12)
    assert probabilities[2] < 0.5 < probabilities[4]  # E[steps] is 13.5


def test_reach_probability_refuses_negative_steps(paper_mdp, shortest_plan):
    with pytest.raises(ValueError, match="steps must be non-negative, got -1"):
        reach_probability(paper_mdp, shortest_plan.policy, -1)


@BACKENDS
def test_a_policy_trapped_by_a_wall_has_infinite_cost(kernel):
    # Without slips, west in cell 0 bumps into the edge for ever; cell 1 (east) is fine.
    mdp = corridor("S . D", TransitionModel(success_probability=1.0))
    policy = np.array([WEST, EAST, STOP], dtype=np.int8)
    values = policy_values(mdp, policy, np.ones(3), kernel=kernel)
    assert values.tolist() == [np.inf, 1.0, 0.0]
    # With back slips (0.1) cell 0 escapes east: x0 = 1 + 0.9 x0 + 0.1 x1 and
    # x1 = 1 + 0.1 x0, so x1 = 20/9 and x0 = 110/9.
    slipping = corridor("S . D", TransitionModel(success_probability=0.9, stay_weight=0,
                                                 left_weight=0, right_weight=0,
                                                 back_weight=1))
    values = policy_values(slipping, policy, np.ones(3), kernel=kernel)
    assert values.tolist() == pytest.approx([110 / 9, 20 / 9, 0.0], rel=1e-9)


@BACKENDS
@pytest.mark.parametrize("objective", list(Objective), ids=lambda o: o.value)
def test_backends_agree_on_random_maps(kernel, objective):
    mdp = GridMDP(make_map("random", 36, 3))
    plan = solve(mdp, objective)
    reference = policy_values(mdp, plan.policy, mdp.crowded, kernel=False)
    values = policy_values(mdp, plan.policy, mdp.crowded, kernel=kernel)
    proper = np.isfinite(reference)
    assert np.array_equal(proper, np.isfinite(values))
    assert values[proper] == pytest.approx(reference[proper], rel=1e-9, abs=1e-12)
    steps = 2 * len(nominal_route(mdp, plan.policy))
    assert reach_probability(mdp, plan.policy, steps, kernel=kernel) == pytest.approx(
        reach_probability(mdp, plan.policy, steps, kernel=False), abs=1e-12)


@pytest.mark.parametrize("objective", list(Objective), ids=lambda o: o.value)
def test_expected_cost_is_steps_plus_weighted_crowds(paper_mdp, objective):
    plan = solve(paper_mdp, objective)
    statistics = route_statistics(paper_mdp, plan.policy)
    cost = statistics.expected_steps + plan.crowd_weight * statistics.expected_crowded
    assert cost == pytest.approx(plan.values[paper_mdp.start], rel=1e-9)


def test_nominal_route_needs_an_action_on_the_way(paper_mdp, shortest_plan):
    policy = shortest_plan.policy.copy()
    policy[21] = -1
    with pytest.raises(PolicyError, match="the policy has no action in cell 21"):
        nominal_route(paper_mdp, policy)


def test_nominal_route_that_runs_in_a_circle_is_an_error():
    mdp = corridor("S . D")
    with pytest.raises(PolicyError, match="runs in a circle at cell 0"):
        nominal_route(mdp, np.array([EAST, WEST, STOP], dtype=np.int8))


def test_the_coupling_codes_lag_later_neighbours_unless_too_much_would_stay():
    # A corridor numbered 0 (the destination, west), 1, 2 (east); north and south are
    # walls. Cell 1 moving west: north and south are blocked, east (a back slip, 0.05)
    # is numbered later and lags, so 0.05 stay + 0.1 + 0.05 enter through U(s). Moving
    # east, the later neighbour would carry 0.8 more: only the walls couple.
    north, south, east = (1 << MOVES.index(a) for a in (Action.NORTH, Action.SOUTH, Action.EAST))
    neighbours = np.array(  # columns in MOVES order: north, south, east, west
        [[0, 0, 1, 0], [1, 1, 2, 0], [2, 2, 2, 1]], dtype=np.uint32)
    tables = slip_tables(TransitionModel())
    for move, lagged_mask in ((MOVES.index(Action.WEST), north | south | east),
                              (MOVES.index(Action.EAST), north | south)):
        policy = np.array([0, move, MOVES.index(Action.WEST)], dtype=np.int8)
        for lagged, mask in ((True, lagged_mask), (False, north | south)):
            codes = np.empty(3, dtype=np.uint8)
            kernels.policy_couplings(neighbours, tables.weights, tables.stay_probability,
                                     policy, lagged, codes)
            assert codes[1] == 16 * move + mask
            assert codes[2] == 16 * MOVES.index(Action.WEST) + (north | south | east)


@pytest.mark.parametrize("kind", ["random", "band", "maze"])
def test_a_policy_that_descends_its_guide_is_proper_where_it_acts(kind):
    # A plan's greedy policy moves each cell to a neighbour of smaller value, and its
    # slips stay among acting cells: proper everywhere it acts, in one pass, as the
    # reverse searches find. A policy that does not descend (one cell turned back: a
    # loop) or whose slips may end where it does not act is left to the searches.
    mdp = GridMDP(make_map(kind, 60))
    plan = solve(mdp, Objective.SAFEST, kernel=True)
    weights = slip_tables(mdp.transition_model).weights
    searched = np.empty(mdp.num_cells, dtype=np.bool_)
    kernels.proper_cells(mdp.unsigned_neighbours, weights, plan.policy, mdp.destination, searched)
    descended = np.empty(mdp.num_cells, dtype=np.bool_)
    assert kernels.descending_cells(mdp.unsigned_neighbours, weights, plan.policy, plan.values,
                                    mdp.destination, descended)
    assert np.array_equal(descended, searched) and searched.sum() > mdp.num_cells // 3
    turned = plan.policy.copy()
    cell = nominal_route(mdp, plan.policy)[1].cell
    turned[cell] = int(Action(int(turned[cell])).back)
    untouched = np.zeros(mdp.num_cells, dtype=np.bool_)
    assert not kernels.descending_cells(mdp.unsigned_neighbours, weights, turned, plan.values,
                                        mdp.destination, untouched)
    assert not untouched.any()
    dropped = plan.policy.copy()  # a cell on the route without an action: a dead end
    dropped[cell] = -1
    assert not kernels.descending_cells(mdp.unsigned_neighbours, weights, dropped, plan.values,
                                        mdp.destination, untouched)
    guided = policy_values(mdp, turned, np.ones(mdp.num_cells), kernel=True,
                           guide=plan.values)
    exact = policy_values(mdp, turned, np.ones(mdp.num_cells), kernel=False)
    assert np.array_equal(np.isfinite(guided), np.isfinite(exact))
    proper = np.isfinite(exact)
    assert guided[proper] == pytest.approx(exact[proper], rel=1e-8)
