"""The exact SSP planner: hand-computed values, both backends, errors, external policies.

Hand derivations use the default slip model: the intended move 0.8; stay, left, right and
back 0.05 each; a slip into a wall or off the map stays.

Corridor ``S . D`` (cells 0, 1, 2), moving east everywhere:
  from 0: reach 1 with 0.8; stay with 0.2 (stay 0.05, both sideways 0.1, back 0.05 into
  the west edge);
  from 1: reach D with 0.8; stay with 0.15 (stay, both sideways); back to 0 with 0.05.
  With ``w`` the crowd weight and cell 1 crowded (``S x D``), every step that ends in 1
  costs ``1 + w``:
    V0 = 1 + 0.8 (w + V1) + 0.2 V0            => V0 = 1.25 + w + V1
    V1 = 1 + 0.15 (w + V1) + 0.05 V0          => 0.8 V1 = 1.0625 + 0.2 w
  so V1 = 1.328125 + 0.25 w and V0 = 2.578125 + 1.25 w.
  Q at cell 1: north (and south, by symmetry) stays with 0.8 + 0.05 (back) + 0.05 (stay),
  slips west 0.05 and east 0.05: Q = 1 + 0.9 V1 + 0.05 V0 = 2.32421875 for w = 0;
  west: Q = 1 + 0.8 V0 + 0.15 V1 + 0.05 * 0 = 3.26171875.
Corridor ``S D``: V0 = 1 + 0.2 V0, so V0 = 1.25.
"""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from navexplain.planning import (
    Action,
    CellKind,
    ConvergenceError,
    GridMap,
    GridMDP,
    Objective,
    PolicyError,
    TransitionModel,
    UnreachableDestinationError,
    evaluate_policy,
    parse_map,
    route_statistics,
    solve,
    solver,
)
from navexplain.planning.solver import RESIDUAL_TOLERANCE
from navexplain.sim.bench.maps import make_map

BACKENDS = pytest.mark.parametrize("kernel", [False, True], ids=["numpy", "kernel"])


def corridor(layout: str, model: TransitionModel | None = None) -> GridMDP:
    return GridMDP(parse_map(f'layout = """\n{layout}\n"""'), model)


@BACKENDS
def test_two_cell_corridor(kernel):
    plan = solve(corridor("S D"), Objective.SHORTEST, kernel=kernel)
    assert plan.values.tolist() == pytest.approx([1.25, 0.0], abs=1e-12)
    assert plan.action(0) is Action.EAST
    assert plan.action(1) is Action.STOP


@BACKENDS
@pytest.mark.parametrize(("layout", "objective", "expected"), [
    ("S . D", Objective.SHORTEST, [2.578125, 1.328125, 0.0]),
    ("S x D", Objective.SHORTEST, [2.578125, 1.328125, 0.0]),
    ("S x D", Objective.BALANCED, [2.578125 + 1.25, 1.328125 + 0.25, 0.0]),
    ("S x D", Objective.SAFEST, [2.578125 + 125, 1.328125 + 25, 0.0]),
], ids=["plain", "crowded-shortest", "crowded-balanced", "crowded-safest"])
def test_three_cell_corridor_values(kernel, layout, objective, expected):
    plan = solve(corridor(layout), objective, kernel=kernel)
    assert plan.values.tolist() == pytest.approx(expected, rel=1e-10)
    assert [plan.action(cell) for cell in range(3)] == [Action.EAST, Action.EAST, Action.STOP]


@BACKENDS
def test_three_cell_corridor_q_values(kernel):
    plan = solve(corridor("S . D"), Objective.SHORTEST, kernel=kernel)
    assert plan.q_values[1].tolist() == pytest.approx(
        [2.32421875, 2.32421875, 1.328125, 3.26171875], rel=1e-10)
    assert plan.q_values[2].tolist() == [0.0, 0.0, 0.0, 0.0]


@BACKENDS
def test_a_crowd_weight_of_zero_ignores_crowds(kernel):
    plan = solve(corridor("S x D"), Objective.SAFEST, crowd_weight=0, kernel=kernel)
    assert plan.crowd_weight == 0.0
    assert plan.values[0] == pytest.approx(2.578125, rel=1e-10)


@BACKENDS
def test_exact_ties_go_to_the_first_move_in_moves_order(kernel):
    # Symmetric under transposition, which swaps north and west: from S both tie.
    plan = solve(corridor(". . .\n. D .\n. . S"), Objective.SHORTEST, kernel=kernel)
    start = plan.mdp.start
    assert plan.q_values[start, Action.NORTH] == pytest.approx(
        plan.q_values[start, Action.WEST], rel=1e-12)
    assert plan.action(start) is Action.NORTH


@BACKENDS
def test_unreachable_cells_are_infinite_and_have_no_action(kernel):
    plan = solve(corridor("S . D # ."), Objective.SHORTEST, kernel=kernel)
    assert plan.values[4] == np.inf and plan.values[3] == np.inf
    assert np.all(plan.q_values[4] == np.inf)
    assert plan.action(4) is None and not plan.can_reach(4)
    assert plan.can_reach(0)
    assert plan.values[0] == pytest.approx(2.578125, rel=1e-10)


@BACKENDS
def test_an_unreachable_destination_is_a_clear_error(kernel):
    with pytest.raises(UnreachableDestinationError,
                       match=r"the destination \(cell 2\) cannot be reached from the start "
                             r"\(cell 0\): obstacles separate them"):
        solve(corridor("S # D"), Objective.SHORTEST, kernel=kernel)


@BACKENDS
def test_the_error_bound_follows_from_the_residual(kernel, paper_mdp):
    plan = solve(paper_mdp, Objective.SAFEST, kernel=kernel)
    assert 0.0 <= plan.error_bound <= RESIDUAL_TOLERANCE / (1 - RESIDUAL_TOLERANCE)
    loose = solve(paper_mdp, Objective.SAFEST, tolerance=1e-3, kernel=kernel)
    assert loose.error_bound <= 1e-3 / (1 - 1e-3)
    reachable = np.isfinite(plan.values)
    difference = np.abs(loose.values[reachable] - plan.values[reachable])
    assert np.all(difference <= 2 * loose.error_bound * plan.values[reachable] + 1e-9)


def test_a_tolerance_outside_zero_one_is_refused(paper_mdp):
    with pytest.raises(ValueError, match=r"tolerance must be in \(0, 1\), got 0"):
        solve(paper_mdp, Objective.SHORTEST, tolerance=0)


@pytest.mark.parametrize("model", [
    TransitionModel(),
    TransitionModel(success_probability=0.6, stay_weight=0, left_weight=1, right_weight=1,
                    back_weight=3),
    TransitionModel(success_probability=0.9, stay_weight=2, left_weight=1, right_weight=0,
                    back_weight=1),
], ids=["default", "unequal-split", "no-right-slip"])
@pytest.mark.parametrize("objective", list(Objective), ids=lambda o: o.value)
def test_kernel_and_numpy_agree_on_random_maps(model, objective):
    mdp = GridMDP(make_map("random", 23, 5), model)
    compiled = solve(mdp, objective, kernel=True)
    reference = solve(mdp, objective, kernel=False)
    reachable = np.isfinite(reference.values)
    assert np.array_equal(reachable, np.isfinite(compiled.values))
    assert compiled.values[reachable] == pytest.approx(reference.values[reachable], rel=1e-9)
    assert compiled.q_values[reachable] == pytest.approx(reference.q_values[reachable],
                                                         rel=1e-9)
    assert np.array_equal(compiled.policy, reference.policy)


def _relaxed_search(search, mdp: GridMDP, crowd_weight: float) -> tuple[np.ndarray, np.ndarray]:
    """The relaxed costs and order of ``kernels.<search>`` from the destination."""
    from navexplain.planning import kernels
    from navexplain.planning.iteration import slip_tables
    from navexplain.planning.mdp import SlipKind

    tables, model = slip_tables(mdp.transition_model), mdp.transition_model
    progress = model.success_probability - model.probability(SlipKind.BACK)
    step_cost = 1.0 + crowd_weight * mdp.crowded
    costs = np.full(mdp.num_cells, np.inf)
    costs[mdp.destination] = 0.0
    order = np.empty(mdp.num_cells, dtype=np.int64)
    arguments = (mdp.unsigned_neighbours, mdp.free, mdp.destination, tables.weights,
                 tables.stay_probability, step_cost, progress)
    if search == "_dial_search":
        width = step_cost[mdp.free].min() / progress
        arguments += (width, int(step_cost[mdp.free].max() / step_cost[mdp.free].min()) + 2)
    count = getattr(kernels, search)(*arguments, costs, order)
    return costs, order[:count]


@pytest.mark.parametrize("kind", ["random", "band"])
def test_dials_buckets_find_the_heaps_costs_in_order(kind):
    # The relaxed Dijkstra behind the compiled solver's start: in Dial's buckets (crowd
    # weights up to 10^4) the same costs as on the binary heap, cells in cost order.
    mdp = GridMDP(make_map(kind, 60, 2))
    heap_costs, heap_order = _relaxed_search("_heap_search", mdp, 100.0)
    costs, order = _relaxed_search("_dial_search", mdp, 100.0)
    assert np.array_equal(np.isfinite(costs), np.isfinite(heap_costs))
    assert costs[np.isfinite(costs)] == pytest.approx(heap_costs[np.isfinite(costs)],
                                                      rel=1e-12)
    assert sorted(order) == sorted(heap_order)
    assert (np.diff(costs[order]) >= 0).all()


def test_a_crowd_weight_beyond_the_buckets_searches_on_the_heap():
    # Entry costs 1 and 10^9 + 1: Dial would need a billion buckets (4 GB); the search
    # takes the heap and finds its costs.
    mdp = GridMDP(make_map("random", 40, 3))
    heap_costs, _ = _relaxed_search("_heap_search", mdp, 1e9)
    costs, order = _relaxed_search("dijkstra_order", mdp, 1e9)
    assert np.array_equal(costs, heap_costs)
    assert (np.diff(costs[order]) >= 0).all()


@settings(derandomize=True, max_examples=40, deadline=None)
@given(rows=st.integers(1, 7), cols=st.integers(2, 7), seed=st.integers(0, 10**6),
       success=st.floats(0.3, 1.0), weights=st.tuples(*[st.integers(0, 3)] * 4),
       crowd_weight=st.sampled_from([0.0, 1.0, 100.0, 1e6]), kernel=st.booleans())
# A cell walled in on three sides whose move north stays with probability 1 + 2e-16
# (round-off): the NumPy sweeps divided by -2e-16 and never converged.
@example(rows=4, cols=7, seed=2773, success=1 / 3, weights=(2, 1, 1, 0), crowd_weight=1.0,
         kernel=False)
def test_values_satisfy_the_bellman_equation(rows, cols, seed, success, weights, crowd_weight,
                                             kernel):
    rng = np.random.default_rng(seed)
    kinds = rng.choice([0, 0, 0, 1, 2], size=(rows, cols)).astype(np.uint8)
    kinds.flat[0], kinds.flat[-1] = 3, 4  # start, destination
    layout = "\n".join(" ".join(".x#SDL"[k] for k in row) for row in kinds)
    if sum(weights) == 0 and success < 1:
        weights = (1, 1, 1, 1)
    model = TransitionModel(success, *weights)
    mdp = corridor(layout, model)
    try:
        plan = solve(mdp, Objective.BALANCED, crowd_weight, kernel=kernel)
    except UnreachableDestinationError:
        assert mdp.distances_to_destination()[mdp.start] < 0
        return
    reachable = np.isfinite(plan.values)
    inside = reachable.copy()
    inside[mdp.destination] = False
    backed = mdp.bellman_backup(np.where(reachable, plan.values, 0.0), crowd_weight)
    assert plan.values[mdp.destination] == 0.0
    assert plan.q_values[inside] == pytest.approx(backed[inside], rel=1e-9, abs=1e-9)
    assert plan.values[inside] == pytest.approx(backed[inside].min(axis=1), rel=1e-9)
    assert np.all(plan.values[~reachable] == np.inf)
    chosen = plan.q_values[inside, plan.policy[inside].astype(int)]
    assert chosen == pytest.approx(plan.values[inside], rel=1e-9)


@BACKENDS
@pytest.mark.parametrize("objective", list(Objective), ids=lambda o: o.value)
def test_evaluating_the_optimal_policy_reproduces_its_values(kernel, paper_mdp, objective):
    plan = solve(paper_mdp, objective, kernel=kernel)
    evaluated = evaluate_policy(paper_mdp, plan.policy, objective, kernel=kernel)
    reachable = np.isfinite(plan.values)
    assert evaluated.optimal
    assert evaluated.values[reachable] == pytest.approx(plan.values[reachable], rel=1e-9)
    assert evaluated.q_values[reachable] == pytest.approx(plan.q_values[reachable], rel=1e-8)


def test_a_policy_given_as_words_on_the_grid(paper_mdp, shortest_plan):
    words = [[(shortest_plan.action(r * 5 + c) or Action.NORTH).word for c in range(5)]
             for r in range(5)]
    evaluated = evaluate_policy(paper_mdp, words, Objective.SHORTEST)
    assert evaluated.optimal
    assert np.array_equal(evaluated.policy, shortest_plan.policy)


@BACKENDS
def test_a_proper_but_poor_policy_is_evaluated_exactly(kernel):
    # The long way round the bottom row: 0 south, 3 east, 4 east, 5 north, 2 stop. Its
    # values solve x = 1 + P x (x(D) = 0), here by a dense solve of (I - P) x = 1.
    mdp = corridor("S . D\n. . .")
    policy = ["south", "north", "stop", "east", "east", "north"]
    plan = evaluate_policy(mdp, policy, Objective.SHORTEST, kernel=kernel)
    acting = [0, 1, 3, 4, 5]
    matrix = np.eye(len(acting))
    for row, cell in enumerate(acting):
        for target, probability in mdp.successor_distribution(cell, plan.action(cell)).items():
            if target in acting:
                matrix[row, acting.index(target)] -= probability
    expected = np.linalg.solve(matrix, np.ones(len(acting)))
    assert plan.values[acting].tolist() == pytest.approx(expected.tolist(), rel=1e-9)
    assert [step.cell for step in plan.route] == [0, 3, 4, 5, 2]
    assert not plan.optimal


@BACKENDS
def test_a_policy_whose_nominal_route_runs_in_a_circle_is_refused_as_explain_would(kernel):
    # S . D with east in cell 0 and west in cell 1: slips carry the robot to D in the end
    # (its values are finite), but the route an explanation tells never gets there.
    mdp = corridor("S . D")
    with pytest.raises(PolicyError, match="nominal route runs in a circle at cell 0"):
        evaluate_policy(mdp, ["east", "west", "stop"], Objective.SHORTEST, kernel=kernel)


@BACKENDS
def test_a_policy_that_never_arrives_is_refused(kernel, paper_map):
    # With slips every policy arrives (a slip goes any way); without them, west from the
    # start (row 4, column 0) bumps into the edge forever.
    mdp = GridMDP(paper_map, TransitionModel(success_probability=1.0))
    with pytest.raises(PolicyError, match="does not reach the destination from the start "
                                          "with probability 1"):
        evaluate_policy(mdp, ["west"] * 25, Objective.SHORTEST, kernel=kernel)


@pytest.mark.parametrize(("policy", "message"), [
    (["east"] * 24, r"the policy has shape \(24,\); expected \(5, 5\) or \(25,\)"),
    (["east"] * 20 + ["up"] + ["east"] * 4,
     r"entry for cell 20 \(row 4, column 0\) is 'up', not an action"),
    (["stop"] * 25, r"the policy stops in cell 0; only the destination \(cell 4\) may stop"),
], ids=["shape", "not-an-action", "stop-outside"])
def test_malformed_policies_are_refused(paper_mdp, policy, message):
    with pytest.raises(PolicyError, match=message):
        evaluate_policy(paper_mdp, policy, Objective.SHORTEST)


def test_an_open_floor_with_many_ties_converges_to_the_residual_bound():
    # A 300x300 room without obstacles, corner to corner: many moves tie exactly, where
    # the lagged sweeps cycle a little off the fixed point; plain sweeps must finish the
    # job (this map once never converged), and the values must satisfy Bellman's equation.
    kinds = np.zeros((300, 300), dtype=np.uint8)
    kinds[0, 0], kinds[-1, -1] = CellKind.START, CellKind.DESTINATION
    mdp = GridMDP(GridMap(kinds))
    plan = solve(mdp, Objective.SHORTEST, kernel=True)
    assert plan.error_bound <= 2 * RESIDUAL_TOLERANCE
    backed = mdp.bellman_backup(plan.values, 0.0).min(axis=1)
    inside = np.arange(mdp.num_cells) != mdp.destination
    assert np.abs(backed[inside] - plan.values[inside]).max() <= 1e-9
    # Policy evaluation's own bound: residual (1e-10 of the values) times E[steps].
    value = plan.values[mdp.start]
    assert route_statistics(mdp, plan.policy).expected_steps == pytest.approx(
        value, abs=1e-10 * value * value)


@pytest.mark.parametrize("objective", [Objective.SHORTEST, Objective.SAFEST])
def test_a_plan_and_its_statistics_search_breadth_first_once(monkeypatch, objective):
    # The solver's sweep order (shortest) or its windows' width (safest) and the
    # statistics' windows all read the breadth-first distances of one search.
    from navexplain.planning import kernels

    searches = []
    bfs_order = kernels.bfs_order

    def spy(*arguments):
        searches.append(arguments[2])
        return bfs_order(*arguments)

    mdp = GridMDP(make_map("random", 60, 4))  # the map's maker searches on its own MDPs
    monkeypatch.setattr(kernels, "bfs_order", spy)
    plan = solve(mdp, objective, kernel=True)
    route_statistics(mdp, plan.policy, kernel=True, guide=plan.values,
                     crowd_weight=plan.crowd_weight)
    assert searches == [mdp.destination]
    order = mdp.breadth_first_order()  # a second call searches again, for its order
    distances = mdp.distances_to_destination()
    assert (np.diff(distances[order]) >= 0).all() and order[0] == mdp.destination
    assert order.size == np.count_nonzero(distances >= 0)


@BACKENDS
@pytest.mark.parametrize("crowd_weight", [1e6, 1e8])
def test_values_too_large_for_the_tolerance_stop_at_round_off(kernel, crowd_weight):
    # The start must cross the crowd: values of 10^6 and 10^8, whose round-off alone
    # exceeds the tolerance of 1e-10; the NumPy sweeps went on for ever.
    mdp = corridor("S x .\n. x .\n. x D")
    plan = solve(mdp, Objective.BALANCED, crowd_weight, kernel=kernel)
    assert RESIDUAL_TOLERANCE < plan.error_bound <= 1e-6
    assert crowd_weight < plan.values[mdp.start] < 2 * crowd_weight  # one crowded cell
    reference = solve(mdp, Objective.BALANCED, crowd_weight, kernel=not kernel)
    assert plan.values[mdp.start] == pytest.approx(reference.values[mdp.start],
                                                   rel=2 * plan.error_bound)


def test_large_crowd_weights_on_a_small_map_agree_with_the_compiled_solver():
    # Crowd weight 10^6 on a 31x31 random map: the optimal policy waits for slips that
    # avoid the crowds, where Jacobi sweeps crawl (76 s of them; 0.3 s with policy
    # iteration after JACOBI_CHECKS certifications).
    mdp = GridMDP(make_map("random", 31, 3))
    plan = solve(mdp, Objective.BALANCED, 1e6, kernel=False)
    compiled = solve(mdp, Objective.BALANCED, 1e6, kernel=True)
    reachable = np.isfinite(compiled.values)
    assert np.array_equal(np.isfinite(plan.values), reachable)
    bound = plan.error_bound + compiled.error_bound
    assert plan.values[reachable] == pytest.approx(compiled.values[reachable], rel=bound)
    assert plan.values[mdp.start] > 1e6  # the route crosses a crowd
    assert np.array_equal(plan.policy, compiled.policy)


def test_policy_iteration_mends_a_policy_that_runs_in_a_circle():
    # Deterministic moves: east from S and west from the cell beside it never reach D;
    # those cells take their breadth-first move, and the improvements reach the optimum.
    mdp = corridor("S . .\n. x .\n. . D", TransitionModel(1.0, 0, 0, 0, 0))
    policy = np.full(mdp.num_cells, Action.SOUTH, dtype=np.int8)
    policy[[0, 1]] = Action.EAST, Action.WEST
    policy[mdp.destination] = Action.STOP
    values, _, residual = solver._policy_iteration(mdp, 100.0, RESIDUAL_TOLERANCE, policy)
    reference = solve(mdp, Objective.BALANCED, 100.0)
    assert residual <= RESIDUAL_TOLERANCE
    assert values == pytest.approx(reference.values, rel=1e-12)
    assert values[mdp.start] == 4.0  # round the crowd, not through it


@pytest.mark.parametrize("kind", ["random", "maze", "band"])
def test_policy_iteration_from_the_breadth_first_policy_reaches_the_optimum(kind):
    mdp = GridMDP(make_map(kind, 12, 5))
    shortest = solve(mdp, Objective.SHORTEST)
    values, q_values, residual = solver._policy_iteration(mdp, 100.0, RESIDUAL_TOLERANCE,
                                                          shortest.policy.copy())
    reference = solve(mdp, Objective.SAFEST, 100.0)
    reachable = np.isfinite(reference.values)
    assert residual <= RESIDUAL_TOLERANCE
    assert values[reachable] == pytest.approx(reference.values[reachable], rel=1e-9)
    assert np.array_equal(solver._greedy(mdp, q_values, reachable), reference.policy)


def test_compiled_sweeps_that_cycle_on_a_small_map_finish_by_policy_iteration():
    # The band map at 32x32 (1024 cells: the compiled path) with a crowd weight of 2e7:
    # the windowed sweeps cycled at a residual of 7.6-9.7 and returned the start's value
    # at 19721 against 47807, with an error bound of -1.15.
    mdp = GridMDP(make_map("band", 32, 573))
    plan = solve(mdp, Objective.BALANCED, 2e7)
    exact = solve(mdp, Objective.BALANCED, 2e7, kernel=False)
    reachable = np.isfinite(exact.values)
    assert 0.0 < plan.error_bound < 1e-6
    assert plan.values[reachable] == pytest.approx(exact.values[reachable],
                                                   rel=plan.error_bound + exact.error_bound)
    assert np.array_equal(plan.policy, exact.policy)


def test_compiled_sweeps_that_cycle_on_a_large_map_raise_rather_than_mislead():
    # Success 0.34, back slips as likely as side ones, crowd weight 10^5, 3600 cells
    # (beyond a direct solve): the sweeps cycle at a residual of about 24.
    mdp = GridMDP(make_map("band", 60, 1), TransitionModel(0.34, 0, 1, 1, 1))
    with pytest.raises(ConvergenceError, match=r"did not converge on band-60 .* kernel=False"):
        solve(mdp, Objective.BALANCED, 1e5)


def test_policy_iteration_repairs_evaluations_too_near_singular_to_be_costs(monkeypatch):
    # Crowd weight 2e7 on a 30x30 random map: the sweeps' greedy policy nearly never
    # leaves some cells (cond 7e16), and its LU gave values of -3.6e16, below any cost;
    # taken as costs they led the improvements astray for 135 evaluations.
    evaluations = []
    evaluate = solver.policy_values
    monkeypatch.setattr(solver, "policy_values",
                        lambda *args, **kwargs: evaluations.append(1) or evaluate(*args, **kwargs))
    mdp = GridMDP(make_map("random", 30, 314))
    plan = solve(mdp, Objective.BALANCED, 2e7, kernel=False)
    reachable = np.isfinite(plan.values)
    assert len(evaluations) <= 30
    assert np.all(plan.values[reachable] >= mdp.distances_to_destination()[reachable])
    backed = mdp.bellman_backup(np.where(reachable, plan.values, 0.0), 2e7)
    inside = reachable.copy()
    inside[mdp.destination] = False
    assert backed[inside].min(axis=1) == pytest.approx(plan.values[inside], rel=1e-9)
