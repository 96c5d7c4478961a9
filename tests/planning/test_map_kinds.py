"""Regression tests per map kind of the benchmark (random, open floor, maze, crowded band).

At sizes that run in seconds, on the compiled path (``kernel=True``, what large maps
use) against the plain NumPy solver and the full propagation of the arrival
probability: the values, the statistics of the policy, exact ties on an open floor,
and the wavefront's error bound.
"""

import numpy as np
import pytest
from navexplain.planning import (
    ARRIVAL_TOLERANCE,
    Action,
    GridMDP,
    Objective,
    TransitionModel,
    arrival,
    kernels,
    nominal_route,
    policy_values,
    route_statistics,
    solve,
    statistics,
)
from navexplain.sim.bench.maps import KINDS, make_map

OBJECTIVES = pytest.mark.parametrize("objective", [Objective.SHORTEST, Objective.SAFEST],
                                     ids=lambda o: o.value)
KIND = pytest.mark.parametrize("kind", KINDS)


@pytest.fixture(scope="module")
def plans():
    """``(kind, objective) -> (compiled plan, NumPy plan)`` on 29x29 maps."""
    solved = {}
    for kind in KINDS:
        mdp = GridMDP(make_map(kind, 29, seed=4))
        for objective in (Objective.SHORTEST, Objective.SAFEST):
            solved[kind, objective] = (solve(mdp, objective, kernel=True),
                                       solve(mdp, objective, kernel=False))
    return solved


@KIND
@OBJECTIVES
def test_compiled_values_agree_with_the_plain_solver(plans, kind, objective):
    compiled, plain = plans[kind, objective]
    reachable = np.isfinite(plain.values)
    assert np.array_equal(reachable, np.isfinite(compiled.values))
    bound = compiled.error_bound + plain.error_bound
    difference = np.abs(compiled.values[reachable] - plain.values[reachable])
    assert np.all(difference <= bound * plain.values[reachable] + 1e-12)


@KIND
@OBJECTIVES
def test_the_policy_costs_what_the_values_say(plans, kind, objective):
    # E[steps] + w E[crowded] of the greedy policy, evaluated on its own, is the plan's
    # value at the start to the plan's error bound (the tie-break loses nothing).
    compiled, _ = plans[kind, objective]
    mdp = compiled.mdp
    statistics = route_statistics(mdp, compiled.policy, kernel=True, guide=compiled.values,
                                  crowd_weight=compiled.crowd_weight)
    cost = statistics.expected_steps + compiled.crowd_weight * statistics.expected_crowded
    value = compiled.values[mdp.start]
    assert abs(cost - value) <= 2 * compiled.error_bound * value + 1e-12
    exact = route_statistics(mdp, compiled.policy, kernel=False)
    assert statistics.expected_steps == pytest.approx(exact.expected_steps, rel=1e-9)
    assert statistics.expected_crowded == pytest.approx(exact.expected_crowded, rel=1e-9,
                                                        abs=1e-12)


@pytest.mark.parametrize("kernel", [False, True], ids=["numpy", "kernel"])
def test_exact_ties_on_an_open_floor_go_to_the_first_move(kernel):
    # The open floor is symmetric under transposition, which swaps south and east (the
    # destination is the bottom-right corner): on the diagonal both tie exactly, and
    # south, the first of them in MOVES order, must win in every diagonal cell.
    size = 33
    mdp = GridMDP(make_map("open", size))
    plan = solve(mdp, Objective.SHORTEST, kernel=kernel)
    values = plan.values.reshape(size, size)
    assert np.allclose(values, values.T, rtol=2 * plan.error_bound, atol=1e-12)
    diagonal = [mdp.grid_map.cell(i, i) for i in range(size - 1)]
    assert {Action(int(plan.policy[cell])) for cell in diagonal} == {Action.SOUTH}
    q_values = plan.q_values[diagonal]
    assert np.allclose(q_values[:, Action.SOUTH], q_values[:, Action.EAST], rtol=1e-9)
    # Every cell has a move, and none steps away from the destination.
    assert np.all(plan.policy >= 0)
    assert not np.any((plan.policy == Action.NORTH) | (plan.policy == Action.WEST))


def _exact_policy_values(mdp, policy, entry_cost):
    """``x = P_pi (c + x)`` solved by a sparse LU (SciPy): exact to round-off."""
    sparse = pytest.importorskip("scipy.sparse")
    sparse_solve = pytest.importorskip("scipy.sparse.linalg").spsolve
    cells = np.flatnonzero((policy >= 0) & (policy != Action.STOP))
    number = np.full(mdp.num_cells, -1)
    number[cells] = np.arange(cells.size)
    moves = np.clip(policy[cells].astype(np.int64), 0, 3)
    matrix, step_cost = sparse.identity(cells.size, format="csr"), np.zeros(cells.size)
    for targets, probability in mdp.slip_targets():
        reached = targets[cells, moves]
        step_cost += probability * entry_cost[reached]
        inside = number[reached] >= 0
        matrix = matrix - sparse.csr_matrix(
            (np.full(np.count_nonzero(inside), probability),
             (np.flatnonzero(inside), number[reached[inside]])), shape=matrix.shape)
    values = np.zeros(mdp.num_cells)
    values[cells] = sparse_solve(matrix.tocsc(), step_cost)
    return values


def test_the_safest_statistics_are_exact_beside_a_crowd():
    # E[steps] is the total cost less w E[crowded] (w = 100): E[crowded] must converge
    # to w times the total's absolute precision. At the total's own (before), E[steps]
    # of the band's safest route at 100x100 was 6e-11 off, relative, and E[crowded]
    # 3e-8; now 1e-13 and 7e-11.
    mdp = GridMDP(make_map("band", 100))
    plan = solve(mdp, Objective.SAFEST, kernel=True)
    statistics = route_statistics(mdp, plan.policy, kernel=True, guide=plan.values,
                                  crowd_weight=plan.crowd_weight)
    steps = _exact_policy_values(mdp, plan.policy, np.ones(mdp.num_cells))[mdp.start]
    crowded = _exact_policy_values(mdp, plan.policy, mdp.crowded)[mdp.start]
    assert statistics.expected_steps == pytest.approx(steps, rel=1e-12)
    assert statistics.expected_crowded == pytest.approx(crowded, rel=1e-9)


@pytest.mark.parametrize("kind", ["band", "random"])
def test_the_statistics_sweep_the_total_only_when_the_guide_is_off(monkeypatch, kind):
    # A plan's values are its policy's total costs already: only E[crowded] is swept
    # (one column). A guide off by 1 % elsewhere is swept as well (two columns) and
    # the statistics are exact either way.
    mdp = GridMDP(make_map(kind, 100))
    plan = solve(mdp, Objective.SAFEST, kernel=True)
    steps = _exact_policy_values(mdp, plan.policy, np.ones(mdp.num_cells))[mdp.start]
    crowded = _exact_policy_values(mdp, plan.policy, mdp.crowded)[mdp.start]
    columns = []
    for name in ("policy_sweeps", "windowed_policy_sweeps"):
        kernel = getattr(kernels, name)
        monkeypatch.setattr(kernels, name, lambda *arguments, kernel=kernel: (
            columns.append(arguments[4].shape[1]), kernel(*arguments))[1])
    off = plan.values.copy()
    off[mdp.start] *= 1.01
    for guide, swept in ((plan.values, 1), (off, 2)):
        columns.clear()
        statistics = route_statistics(mdp, plan.policy, kernel=True, guide=guide,
                                      crowd_weight=plan.crowd_weight)
        assert columns and set(columns) == {swept}, columns
        assert statistics.expected_steps == pytest.approx(steps, rel=1e-11)
        assert statistics.expected_crowded == pytest.approx(crowded, rel=1e-9, abs=1e-12)


def planned_route(kind, size, objective=Objective.SAFEST):
    """``(mdp, plan, steps, numbering)``: a compiled plan on the ``kind`` map of ``size``
    with its statistics evaluated (so the memo holds its expected steps), twice its
    nominal steps, and the numbering of its policy."""
    mdp = GridMDP(make_map(kind, size))
    plan = solve(mdp, objective, kernel=True)
    route_statistics(mdp, plan.policy, kernel=True, guide=plan.values,
                     crowd_weight=plan.crowd_weight)
    steps = 2 * (len(nominal_route(mdp, plan.policy)) - 1)
    return mdp, plan, steps, statistics._numbering(mdp, plan.policy, plan.values)


def checked_arrival(mdp, policy, values, steps):
    """The compiled arrival (guided by ``values``) and the full propagation's, checked to
    agree within the compiled one's error bound."""
    fast = arrival(mdp, policy, steps, kernel=True, guide=values)
    full = arrival(mdp, policy, steps, kernel=False)
    assert abs(fast.probability - full.probability) <= fast.error_bound + 1e-14
    return fast, full


@KIND
@OBJECTIVES
def test_the_wavefront_is_within_its_bound_of_the_full_propagation(plans, kind, objective):
    compiled, _ = plans[kind, objective]
    mdp = compiled.mdp
    nominal = len(nominal_route(mdp, compiled.policy)) - 1
    for steps in (nominal, 2 * nominal, 6 * nominal):
        fast, full = checked_arrival(mdp, compiled.policy, compiled.values, steps)
        assert full.error_bound == 0.0
        assert 0.0 <= fast.error_bound <= ARRIVAL_TOLERANCE


def test_the_tail_bound_ends_the_wavefront_early_on_a_long_route():
    # A maze route of a few hundred steps: the bound on E[z^T] shows at once that the
    # mass cannot miss 2x the nominal steps by more than the tolerance; the answer
    # must still match the full propagation to its stated bound.
    mdp = GridMDP(make_map("maze", 41, seed=1))
    plan = solve(mdp, Objective.SHORTEST, kernel=True)
    steps = 2 * (len(nominal_route(mdp, plan.policy)) - 1)
    fast, _ = checked_arrival(mdp, plan.policy, plan.values, steps)
    assert 0.0 < fast.error_bound <= ARRIVAL_TOLERANCE


@pytest.mark.parametrize("kind", ["open", "band"])
def test_the_expected_steps_bound_the_tail_after_the_statistics(kind):
    # After route_statistics, arrival bounds E[z^T] by exp(a E[steps]) (a supersolution)
    # instead of solving for it; the answer must match the full propagation.
    mdp, plan, steps, _ = planned_route(kind, 45, Objective.SHORTEST)
    fast, _ = checked_arrival(mdp, plan.policy, plan.values, steps)
    assert 0.0 < fast.error_bound <= ARRIVAL_TOLERANCE


def test_a_supersolution_scale_never_claims_the_growth_it_was_told_is_enough():
    # supersolution_growth returns the largest log z a scale allows; told the least one
    # the caller can use, it may stop at the first cell that rules that out, with a value
    # between the true one and that least one, and never claims more.
    _, _, _, numbering = planned_route("band", 45, Objective.SHORTEST)
    tables, steps = numbering.tables, statistics._memo_steps(numbering)

    def growth(scale, enough):
        return kernels.supersolution_growth(numbering.neighbours, tables.weights,
                                            tables.stay_probability, numbering.moves, steps,
                                            scale, enough)

    for scale in (0.05, 0.4):
        full = growth(scale, -np.inf)
        assert growth(scale, full) == full  # enough: the whole pass, the same value
        assert full <= growth(scale, full + 0.01) < full + 0.01


@pytest.mark.parametrize(("rounds", "lagged_sweeps", "worklist"),
                         [(None, None, 1), (1, 2, 0), (3, 0, 0), (1, 2, 0.01)],
                         ids=["converged", "one-lagged-round", "windowed-round",
                              "cut-worklist"])
@pytest.mark.parametrize("kind", ["random", "band"])
def test_the_solved_tail_bound_is_a_supersolution(plans, kind, rounds, lagged_sweeps,
                                                  worklist, monkeypatch):
    # The safest routes of these maps have dead ends beside crowds, so exp(a E[steps])
    # is no supersolution and E[z^T] is solved (the worklist where it is off in few
    # cells, then rounds of sweeps): whatever their residual, h >= 1, h(D) = 1 and
    # z' P h <= h must hold in every cell, checked here with NumPy's own backup, and
    # the arrival must match the full propagation. At this size the rounds converge to
    # round-off; stopped after one round of two lagged sweeps, or after two empty
    # lagged rounds (no change: the windows take over) and one windowed round of three
    # passes (random; the band's rounds sweep forward and backward from the start,
    # iteration.windows_first), or after a worklist cut short, they leave a residual
    # that only the lowered z' covers.
    monkeypatch.setattr(statistics, "_WORKLIST_SWEEPS", worklist)
    if rounds is not None:
        monkeypatch.setattr(statistics, "_GENERATING_ROUNDS", rounds)
        monkeypatch.setattr(statistics, "_GENERATING_LAGGED_SWEEPS", lagged_sweeps)
        monkeypatch.setattr(statistics, "_GENERATING_PASSES", 3)
    compiled, _ = plans[kind, Objective.SAFEST]
    mdp = compiled.mdp
    route_statistics(mdp, compiled.policy, kernel=True, guide=compiled.values,
                     crowd_weight=compiled.crowd_weight)
    steps = 2 * (len(nominal_route(mdp, compiled.policy)) - 1)
    numbering = statistics._numbering(mdp, compiled.policy, compiled.values)
    assert statistics._supersolution_bound(numbering, steps, mdp.start)[0] is None
    assert_tail_bound(mdp, compiled, numbering, steps)
    checked_arrival(mdp, compiled.policy, compiled.values, steps)


def assert_tail_bound(mdp, plan, numbering, steps):
    """``_generating_bound``'s h: at least 1, 1 at D, and ``z' P h <= h`` in every cell."""
    bound, log_growth = statistics._generating_bound(numbering, steps, mdp.start)
    assert bound is not None and log_growth > 0
    h = np.full(mdp.num_cells, np.inf)
    h[numbering.order] = bound
    assert h[mdp.destination] == 1.0 and np.all(bound >= 1.0)
    moves = np.clip(plan.policy.astype(np.int64), 0, 3)
    cells = np.flatnonzero(np.isfinite(plan.values) & (np.arange(mdp.num_cells)
                                                     != mdp.destination))
    backed = sum(probability * h[targets[cells, moves[cells]]]
                 for targets, probability in mdp.slip_targets())
    assert np.all(np.exp(log_growth) * backed <= h[cells] * (1 + 1e-12))
    return bound, log_growth


@pytest.mark.parametrize(("kind", "size", "shares", "worklists", "rounds"),
                         [("band", 400, None, 1, []),
                          ("random", 600, None, 2, ["policy_sweeps"]),
                          ("random", 600, (2.0, 0.25), 3, ["policy_sweeps"])],
                         ids=["band", "random", "random-two-shares"])
def test_the_tail_bound_is_solved_only_where_it_is_off(monkeypatch, kind, size, shares,
                                                        worklists, rounds):
    # From exp(a E[steps]) the error of E[z^T] on the band map's safest route lies
    # beside the watershed in the crowd, where a rare slip leads the long way round:
    # sweeps of those cells alone (and of the neighbours their changes reach) certify
    # the bound the origin needs in a fraction of one sweep's worth of updates, with
    # no rounds of whole sweeps. On a random map the error starts all over (the
    # worklist declines, -1); after one lagged round it is in few places, and the
    # worklist finishes there. Aiming at twice the residual the bound needs leaves it
    # short, and the next share finishes the job without another round.
    if shares is not None:
        monkeypatch.setattr(statistics, "_WORKLIST_SHARES", shares)
    worklist, calls = kernels.generating_worklist, []

    def spy(*arguments):
        calls.append(worklist(*arguments))
        return calls[-1]

    monkeypatch.setattr(kernels, "generating_worklist", spy)
    mdp, plan, steps, numbering = planned_route(kind, size)
    swept = _spy_on_rounds(monkeypatch)
    bound, log_growth = assert_tail_bound(mdp, plan, numbering, steps)
    assert len(calls) == worklists and swept == rounds, (calls, swept)
    declined = len(rounds)  # at the start, where a round comes first
    assert calls[:declined] == [-1] * declined
    assert all(0 < call < numbering.order.size for call in calls[declined:])
    origin = numbering.rank[mdp.start]
    assert np.log(bound[origin]) - log_growth * steps <= np.log(ARRIVAL_TOLERANCE / 2)


def test_the_worklist_reaches_the_fixed_point_or_declines():
    # Sweeps of the flagged cells alone end where whole sweeps do; with more cells off
    # than it may take, the worklist changes nothing and says so (-1).
    _, _, _, numbering = planned_route("band", 60)
    growth = np.exp(0.01)
    weights = numbering.tables.weights * growth
    stay = numbering.tables.stay_probability * growth
    start = np.exp(0.01 * statistics._memo_steps(numbering))
    count = start.size
    solved, flagged = start.copy(), np.zeros(count, dtype=np.bool_)
    arguments = (numbering.neighbours, weights, stay, numbering.plain)
    assert kernels.generating_worklist(*arguments, solved, 1e-13, 0, 1000 * count,
                                       flagged) == -1
    assert np.array_equal(solved, start) and not flagged.any()
    updates = kernels.generating_worklist(*arguments, solved, 1e-13, count, 1000 * count,
                                          flagged)
    assert 0 < updates < 1000 * count and not flagged.any()
    swept = start.copy()[:, None]
    kernels.symmetric_policy_sweeps(*arguments[:3], np.zeros_like(swept), swept,
                                    numbering.plain, 2000)
    assert solved == pytest.approx(swept[:, 0], rel=1e-9)
    assert not np.allclose(start, swept[:, 0], rtol=1e-3)  # the start was off


def test_the_tail_bound_rounds_stop_at_round_off(monkeypatch):
    # A route too short for the bound to be enough, even exact (random 200x200, safest:
    # twice the nominal steps is 400): the rounds converge to round-off in a few, and
    # more of them (24 in all, where they stopped at the cap) change nothing.
    mdp, _, steps, numbering = planned_route("random", 200)
    bounds, counts = [], []
    for round_off in (statistics.ROUND_OFF, -1.0):  # -1: never at round-off
        monkeypatch.setattr(statistics, "ROUND_OFF", round_off)
        rounds = _spy_on_rounds(monkeypatch)
        bounds.append(statistics._generating_bound(numbering, steps, mdp.start))
        counts.append(len(rounds))
    assert counts[0] < counts[1] == statistics._GENERATING_ROUNDS, counts
    origin = numbering.rank[mdp.start]
    assert bounds[0][1] == pytest.approx(bounds[1][1], rel=1e-12)
    assert bounds[0][0][origin] == pytest.approx(bounds[1][0][origin], rel=1e-12)
    assert np.log(bounds[0][0][origin]) - bounds[0][1] * steps > np.log(ARRIVAL_TOLERANCE / 2)


def _spy_on_rounds(monkeypatch) -> list[str]:
    """The names of the round kernels of ``_generating_bound`` called from now on."""
    called = []
    for name in ("policy_sweeps", "symmetric_policy_sweeps", "windowed_policy_sweeps"):
        kernel = getattr(kernels, name)
        monkeypatch.setattr(kernels, name, lambda *arguments, kernel=kernel, name=name: (
            called.append(name), kernel(*arguments))[1])
    return called


def test_the_tail_bound_sweeps_both_ways_beside_a_watershed(monkeypatch):
    # On the band map's safest route E[z^T] at the crowd's lower side hangs on a rare
    # slip north, into cells whose way round is long: there it is e^100 times its first
    # guess exp(a E[steps]), and forward sweeps (lagged or windowed) carried that one
    # row a pass. Rounds of a forward and a backward sweep reach the bound the origin
    # needs in a seventh of the windowed rounds' cell updates at 400x400 (1000x1000:
    # 0.4 s against 1.5 s). That the bound holds is test_the_solved_tail_bound_is_a_
    # supersolution's (the band at 29x29 takes the same rounds).
    mdp, _, steps, numbering = planned_route("band", 400)
    assert numbering.windows_first
    assert statistics._supersolution_bound(numbering, steps, mdp.start)[0] is None
    monkeypatch.setattr(statistics, "_WORKLIST_MOST", 0)  # the rounds alone
    symmetric, windowed = kernels.symmetric_policy_sweeps, kernels.windowed_policy_sweeps
    work = {}
    for windows in (False, True):
        updates = []

        def rounds(neighbours, weights, stay, costs, values, codes, count, windows=windows,
                   updates=updates):
            if windows:  # what the rounds were: windows, six passes each
                updates.append(windowed(neighbours, weights, stay, costs, values, codes,
                                        numbering.bounds, 0.0, statistics._GENERATING_PASSES,
                                        False))
            else:
                updates.append(2 * count * (values.shape[0] - 1))
                symmetric(neighbours, weights, stay, costs, values, codes, count)

        monkeypatch.setattr(kernels, "symmetric_policy_sweeps", rounds)
        bound, log_growth = statistics._generating_bound(numbering, steps, mdp.start)
        origin = numbering.rank[mdp.start]
        assert np.log(bound[origin]) - log_growth * steps <= np.log(ARRIVAL_TOLERANCE / 2)
        work[windows] = sum(updates)
    assert 0 < work[False] <= work[True] / 4, work


@KIND
def test_policy_values_follow_the_guide_or_not_alike(plans, kind):
    compiled, _ = plans[kind, Objective.SAFEST]
    mdp = compiled.mdp
    guided = policy_values(mdp, compiled.policy, mdp.crowded, kernel=True,
                           guide=compiled.values)
    unguided = policy_values(mdp, compiled.policy, mdp.crowded, kernel=True)
    proper = np.isfinite(unguided)
    assert np.array_equal(proper, np.isfinite(guided))
    assert guided[proper] == pytest.approx(unguided[proper], rel=1e-8, abs=1e-10)


@pytest.mark.parametrize("kind", KINDS)
def test_map_kinds_are_seeded_and_solvable(kind):
    first, second = make_map(kind, 21, seed=7), make_map(kind, 21, seed=7)
    assert np.array_equal(first.kinds, second.kinds)
    mdp = GridMDP(first)
    assert mdp.distances_to_destination()[mdp.start] > 0


@pytest.mark.parametrize("seed", [9, 11, 14, 24])
def test_a_random_map_whose_destination_is_walled_in_is_opened(seed):
    # These seeds draw obstacles on both neighbours of the 12x12 corner (3000x3000 with
    # seed 0 did too, and the start then landed on the destination: no map at all).
    draw = np.random.default_rng(seed).random((12, 12))
    assert draw[-1, -2] < 0.2 and draw[-2, -1] < 0.2
    mdp = GridMDP(make_map("random", 12, seed))
    reached = np.count_nonzero(mdp.distances_to_destination() >= 0)
    assert reached >= np.count_nonzero(mdp.free) // 2
    assert mdp.distances_to_destination()[mdp.start] > 0


def test_an_unknown_map_kind_names_the_kinds():
    with pytest.raises(ValueError, match="unknown map kind 'cave'; expected one of random, "
                                         "open, maze, band"):
        make_map("cave", 10)


def test_the_arrival_from_a_cell_the_policy_never_leaves_is_zero_not_an_error():
    # Without slips, two cells whose moves lead into each other never arrive; the tail
    # bounds know no number for such a cell (it is not in their numbering) and must
    # leave the answer to the wavefront, which finds the probability 0 exactly.
    mdp = GridMDP(make_map("open", 40), TransitionModel(success_probability=1.0))
    plan = solve(mdp, Objective.SHORTEST, kernel=True)
    policy = plan.policy.copy()
    left, right = mdp.grid_map.cell(5, 5), mdp.grid_map.cell(5, 6)
    policy[left], policy[right] = Action.EAST, Action.WEST
    route_statistics(mdp, policy, cell=mdp.start, kernel=True, guide=plan.values,
                     crowd_weight=plan.crowd_weight)
    trapped = arrival(mdp, policy, 200, cell=left, kernel=True, guide=plan.values)
    assert trapped == (0.0, 0.0)
    assert arrival(mdp, policy, 200, cell=left, kernel=False) == trapped
