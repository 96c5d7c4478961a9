"""The iteration schedule shared by the solver and the policy evaluation, and its windows.

``lagged_then_windowed`` is driven here by scripted residuals (what the sweeps would
report), so each rule of the schedule is checked on its own; the windowed kernels are
checked on real maps against the plain NumPy solver, with a spy proving they ran.
"""

import itertools

import numpy as np
import pytest
from navexplain.planning import (
    CellKind,
    GridMap,
    GridMDP,
    Objective,
    SlipKind,
    TransitionModel,
    kernels,
    route_statistics,
    solve,
    solver,
    statistics,
)
from navexplain.planning.iteration import (
    LAGGED_PATIENCE,
    LAGGED_SWEEPS_PER_CHECK,
    MAX_WINDOWED_PASSES,
    RENUMBER_BELOW,
    WINDOW_PASSES,
    lagged_then_windowed,
    level_width,
    positions,
    reaches_beyond_windows,
    renumbered_table,
    slip_tables,
    window_bounds,
)
from navexplain.planning.solver import RESIDUAL_TOLERANCE
from navexplain.sim.bench.maps import make_map


class Script:
    """Callbacks for ``lagged_then_windowed`` that replay scripted residuals.

    ``residuals``: the residual before any sweep, then one per lagged check or windowed
    pass, in the order they run; the last one repeats when the script runs out.
    """

    def __init__(self, *residuals: float) -> None:
        self.residuals = list(residuals)
        self.calls: list[str] = []
        self.values = np.zeros(1)  # each lagged check adds 1, each windowed pass 100
        self.checks = 0
        self.change_tolerances: list[float] = []  # of the lagged checks

    def lagged(self, change_tolerance: float, max_sweeps: int) -> None:
        assert max_sweeps == LAGGED_SWEEPS_PER_CHECK
        self.calls.append("lagged")
        self.change_tolerances.append(change_tolerance)
        self.values += 1

    def windowed(self, change_tolerance: float, max_passes: int) -> None:
        assert max_passes == WINDOW_PASSES and change_tolerance > 0
        self.calls.append("windowed")
        self.values += 100

    def residual(self) -> float:
        self.checks += 1
        return self.residuals.pop(0) if len(self.residuals) > 1 else self.residuals[0]

    def run(self, tolerance: float = 1e-10, round_off: float = 0.0,
            lagged_first: bool = True) -> float:
        return lagged_then_windowed(self.lagged, self.windowed, self.residual, tolerance,
                                    self.values, lambda: round_off,
                                    lagged_first=lagged_first)


def test_a_start_within_the_tolerance_sweeps_nothing():
    script = Script(1e-11)
    assert script.run() == 1e-11
    assert script.calls == []


def test_windows_first_check_the_start_once():
    # Without lagged sweeps there is nothing to go back from: one check of the start,
    # then one a windowed pass (a second check of the start cost 10-20 ms at 1000x1000).
    script = Script(1e-4, 1e-7, 1e-11)
    assert script.run(lagged_first=False) == 1e-11
    assert script.calls == ["windowed"] * 2
    assert script.checks == 3


def test_lagged_sweeps_that_converge_finish_alone():
    # The maze's trace: 0.1, then 3e-11 after one check.
    script = Script(0.1, 3e-11)
    assert script.run() == 3e-11
    assert script.calls == ["lagged"]


def test_close_to_the_fixed_point_lagged_sweeps_must_fall_tenfold_a_check():
    # Once a check is below WINDOWED_BELOW, two checks in a row there that do not cut
    # the residual tenfold hand over to the windows, on from the last check.
    script = Script(5.0, 0.8, 0.3, 1e-3, 1e-6, 1e-9, 1e-11)
    assert script.run() == 1e-11
    assert script.calls == ["lagged"] * 2 + ["windowed"] * 4
    assert script.values[0] == 402
    # One bad check is forgiven (the 2000x2000 random map: 0.3, 0.6, 4e-4, 9e-10, ...).
    script = Script(0.3, 0.6, 4e-4, 9e-10, 2e-11)
    assert script.run() == 2e-11
    assert script.calls == ["lagged"] * 4


def test_lagged_sweeps_end_at_round_off():
    # Values up to 1.3e4 (random 3000x3000, safest): 64 ulps of them are 1.9e-10, above
    # the tolerance of 1e-10, and sweep after sweep the residual went 6e-11, 1e-10,
    # 1.4e-10, 9e-11, ... (16 sweeps, 2.5 s, for a check that landed below 1e-10 by
    # luck). A check at round-off ends the iteration, windows and all, and the sweeps
    # stop once no value changes by round-off (half the tolerance, where that is more).
    script = Script(90.0, 1e-3, 1.4e-10, 1e-11)
    assert script.run(round_off=2e-10) == 1.4e-10
    assert script.calls == ["lagged"] * 2
    assert script.change_tolerances == [2e-10, 2e-10]
    script = Script(90.0, 1e-3, 1e-11)
    assert script.run(round_off=1e-12) == 1e-11
    assert script.change_tolerances == [5e-11, 5e-11]


def test_a_start_below_one_does_not_count_as_close_to_the_fixed_point():
    # The solver starts above the optimum from smooth values: a random 3000x3000 map
    # went 0.9, 10, 5, 2, 0.5, 1e-2, ...; the windows, had they taken over after 10 and
    # 5, would have crawled between the obstacles.
    trace = [0.9, 10.0, 5.0, 2.0, 0.5, 1e-2, 1e-5, 1e-8, 1e-11]
    script = Script(*trace)
    assert script.run() == 1e-11
    assert script.calls == ["lagged"] * (len(trace) - 1)


def test_where_no_check_improves_on_the_start_the_windows_start_from_it():
    # 0.1 at the start, then 10 and 3 and never below 3 again; back at the start, its
    # residual is checked again (the policy evaluation's scale is read with it).
    trace = [0.1, 10.0, 3.0] + [5.0] * LAGGED_PATIENCE + [0.1, 1e-3, 1e-11]
    script = Script(*trace)
    assert script.run() == 1e-11
    assert script.calls == ["lagged"] * (2 + LAGGED_PATIENCE) + ["windowed"] * 2
    assert script.values[0] == 200


def test_the_cells_are_renumbered_once_at_the_first_check_close_enough_to_the_fixed_point():
    renumbered = []

    def renumber() -> np.ndarray:
        renumbered.append(len(script.calls))
        return np.zeros(1)

    def run() -> list[int]:
        renumbered.clear()
        lagged_then_windowed(script.lagged, script.windowed, script.residual, 1e-10,
                             script.values, renumber=renumber)
        return renumbered

    script = Script(30.0, 3.0, 1.0, 1e-11)
    assert run() == [1] and script.calls == ["lagged"] * 3
    # The random 3000x3000 map, safest: 90 at the start, 47 after one check (too far
    # from the fixed point for its order to help), 4.4 after two.
    script = Script(90.0, 47.0, RENUMBER_BELOW * 0.44, 1.2, 1e-11)
    assert run() == [2]
    # Checks above the start keep the start's numbering (the windows may have to start
    # from it again, see the test above); a check within the tolerance ends the sweeps.
    script = Script(0.1, 10.0, 3.0, 1e-11)
    assert run() == []
    script = Script(30.0, 1e-11)
    assert run() == []


def test_a_lagged_check_far_above_the_start_hands_over_to_the_windows_at_once():
    # The policy evaluation of the band's shortest route: 3.8e-4 at the start, 0.11 after
    # one lagged check (a transient the lagged sweeps amplify); the windows start from
    # the start's values, checked again.
    script = Script(3.8e-4, 0.11, 3.8e-4, 1e-6, 1e-11)
    assert script.run() == 1e-11
    assert script.calls == ["lagged", "windowed", "windowed"]
    assert script.values[0] == 200
    # Below that rise the lagged sweeps go on (the solver's 0.9, 10, 5, ... on the random
    # 3000x3000 map).
    script = Script(0.9, 10.0, 5.0, 1e-11)
    assert script.run() == 1e-11
    assert script.calls == ["lagged"] * 3


def test_far_from_the_fixed_point_lagged_sweeps_go_on_while_they_reach_new_minima():
    # The safest route on a random map: 30, 40, 40, 30, ... then a sudden fall.
    trace = [30.0, 40.0, 40.0, 30.0, 30.0, 20.0, 20.0, 10.0, 2.0, 1e-5, 5e-11]
    script = Script(*trace)
    assert script.run() == 5e-11
    assert script.calls == ["lagged"] * (len(trace) - 1)


def test_lagged_sweeps_that_stall_far_away_give_way_to_the_windows():
    trace = [10.0, 7.0] + [9.0] * LAGGED_PATIENCE + [1e-11]
    script = Script(*trace)
    assert script.run() == 1e-11
    assert script.calls == ["lagged"] * (1 + LAGGED_PATIENCE) + ["windowed"]
    assert script.values[0] == 1 + LAGGED_PATIENCE + 100  # on from the last check


def test_windows_go_on_through_a_residual_that_rises_and_falls():
    # The first windowed passes on an open floor: 0.4, 2, 0.7, 1, 0.5, ... (once, four
    # passes without a new minimum ended the solve with an error bound of 1.7).
    # Two lagged checks above the start's 0.1: the windows start from it (checked again).
    trace = [0.1, 0.4, 2.0, 0.1, 0.7, 1.0, 0.5, 0.45, 0.6, 0.2, 1e-3, 1e-11]
    script = Script(*trace)
    assert script.run() == 1e-11
    assert script.calls == ["lagged"] * 2 + ["windowed"] * (len(trace) - 4)


def test_windows_stop_short_only_at_round_off_or_after_their_limit():
    # Round-off keeps the residual at 3e-10 above a tolerance of 1e-10 (after lagged
    # checks above the start, the windows start from it): four passes without a new
    # minimum, then the residual reached is returned.
    script = Script(0.1, 0.5, 0.6, 0.1, 3e-10)
    assert script.run(round_off=1e-9) == 3e-10
    assert script.calls == ["lagged"] * 2 + ["windowed"] * 5
    # Above round-off the windows go on, to their limit.
    script = Script(0.1, 0.5, 0.6, 0.1, 3e-3)
    assert script.run(round_off=1e-9) == 3e-3
    assert script.calls.count("windowed") == MAX_WINDOWED_PASSES


@pytest.mark.parametrize(("count", "width"), [(2, 1.0), (50, 1.0), (1000, 7.5), (10**5, 800.0)])
def test_windows_cover_the_order_and_overlap_by_half(count, width):
    bounds = window_bounds(count, width, levels=16)
    assert bounds[0] == 1 and bounds[-1] == bounds[-2] == count
    windows = [(bounds[k], bounds[k + 2]) for k in range(bounds.size - 2)]
    covered = np.zeros(count, dtype=int)
    for first, last in windows:
        covered[first:last] += 1
    assert covered[0] == 0 and np.all(covered[1:] >= 1)  # the destination is never swept
    half = max(1, round(16 * width / 2))
    for (first, last), (after, _) in itertools.pairwise(windows):
        assert after - first == half and last - first <= 2 * half


def test_level_width_is_cells_per_breadth_first_level():
    mdp = GridMDP(make_map("open", 30))
    distances = mdp.distances_to_destination()
    assert level_width(distances) == pytest.approx(900 / 59)  # 0 .. 58 moves away
    walled = distances.copy()
    walled[:30] = -1  # a row cut off: counted out, and the farthest level is 57 now
    assert level_width(walled) == pytest.approx(870 / 58)


@pytest.mark.parametrize("kind", ["random", "band"])
def test_the_bellman_residual_of_equal_slips_is_that_of_the_four_moves(kind):
    # With equal left, right and back slips the best move's Q-value is one sum and the
    # smallest neighbour (kernels.bellman_residual's check between sweeps); the four
    # Q-values, as the final check stores them, give the same residual, here of values
    # off the fixed point by a few percent.
    mdp = GridMDP(make_map(kind, 60))
    plan = solve(mdp, Objective.SAFEST, kernel=True)
    reached = np.isfinite(plan.values)
    order = np.concatenate(([mdp.destination],
                            np.flatnonzero(reached & (np.arange(mdp.num_cells)
                                                      != mdp.destination))))
    neighbours = renumbered_table(mdp.unsigned_neighbours, order, positions(order, mdp.num_cells))
    cost = plan.crowd_weight * mdp.crowded[order]
    noise = np.random.default_rng(3).uniform(0.97, 1.03, order.size)
    after = plan.values[order] * noise + cost
    after[0] = cost[0]
    tables = slip_tables(mdp.transition_model)
    side = mdp.transition_model.probability(SlipKind.LEFT)
    q_values = np.full((mdp.num_cells, 4), np.inf)
    four = kernels.bellman_residual(neighbours, tables.weights, tables.stay_probability,
                                    side, cost, after, order, q_values)
    one = kernels.bellman_residual(neighbours, tables.weights, tables.stay_probability,
                                   side, cost, after, order, np.empty((0, 4)))
    general = kernels.bellman_residual(neighbours, tables.weights, tables.stay_probability,
                                       -1.0, cost, after, order, np.empty((0, 4)))
    assert four > 1.0  # far from the fixed point: the check has something to find
    assert one == pytest.approx(four, rel=1e-12) and general == four
    best = q_values[order[1:]].min(axis=1)
    assert four == pytest.approx(np.abs(best - (after[1:] - cost[1:])).max(), rel=1e-12)


def test_irregular_cells_are_counted_up_to_the_limit():
    # A 5x5 open floor: its 16 edge cells have a blocked direction; a crowded centre
    # makes its 4 neighbours irregular (their neighbours differ in cost), not itself.
    mdp = GridMDP(make_map("open", 5))
    costs = np.zeros(25)
    assert kernels.irregular_cells(mdp.unsigned_neighbours, costs, 100) == 16
    costs[12] = 1.0
    assert kernels.irregular_cells(mdp.unsigned_neighbours, costs, 100) == 20
    assert kernels.irregular_cells(mdp.unsigned_neighbours, costs, 3) == 4  # stops past 3


def test_a_neighbour_beyond_is_one_numbered_more_than_the_length_on():
    # Row by row, a cell's south neighbour is numbered 5 on: beyond 4, not beyond 5.
    neighbours = GridMDP(make_map("open", 5)).unsigned_neighbours
    assert kernels.numbered_beyond(neighbours, 4)
    assert not kernels.numbered_beyond(neighbours, 5)
    assert reaches_beyond_windows(neighbours, window_bounds(25, 1.0, levels=4)) is True
    assert reaches_beyond_windows(neighbours, window_bounds(25, 1.0, levels=10)) is False


@pytest.mark.parametrize(("model", "size"), [
    (TransitionModel(), 300),
    (TransitionModel(success_probability=0.6, stay_weight=0, left_weight=1, right_weight=1,
                     back_weight=3), 200),
], ids=["equal-split", "unequal-split"])
def test_the_windowed_sweeps_solve_the_bellman_equation(monkeypatch, model, size):
    # From these sizes on the lagged sweeps on an open floor stop short (exact ties) and
    # the windows must finish (started above the optimum, the paper's split solves a
    # 200x200 floor without them); the paper's equal split and a general one take their
    # own branch there.
    # The values must satisfy Bellman's equation to the residual bound (its solution is
    # unique), checked by the vectorised NumPy backup.
    passes = []
    windowed_sweeps = kernels.windowed_sweeps

    def spy(*arguments):
        passes.append(arguments[3])  # the side probability (-1 for a general split)
        return windowed_sweeps(*arguments)

    monkeypatch.setattr(kernels, "windowed_sweeps", spy)
    mdp = GridMDP(make_map("open", size), model)
    plan = solve(mdp, Objective.SHORTEST, kernel=True)
    assert passes, "the windowed sweeps did not run"
    assert (passes[0] >= 0) == (model == TransitionModel())
    assert plan.error_bound <= 2 * RESIDUAL_TOLERANCE
    inside = np.arange(mdp.num_cells) != mdp.destination
    backed = mdp.bellman_backup(plan.values, 0.0)
    assert np.abs(backed[inside].min(axis=1) - plan.values[inside]).max() <= RESIDUAL_TOLERANCE
    assert plan.q_values[inside] == pytest.approx(backed[inside], rel=1e-12)


def test_starting_above_the_optimum_takes_fewer_sweeps_on_crowded_maps(monkeypatch):
    # From the relaxed costs themselves (below the optimum on crowded maps) the minimum
    # prefers neighbours not yet swept, whose values are stale underestimates; from above
    # it does not (see ``solver.START_ABOVE``). Both starts reach the same values.
    sweeps = []
    equal_split_sweeps = kernels.equal_split_sweeps

    def spy(*arguments):
        sweeps.append(equal_split_sweeps(*arguments))
        return sweeps[-1]

    monkeypatch.setattr(kernels, "equal_split_sweeps", spy)
    chosen, counts, values = solver.START_ABOVE, {}, {}
    for above in (1.0, chosen):
        monkeypatch.setattr(solver, "START_ABOVE", above)
        counts[above] = 0
        for seed in range(3):
            mdp = GridMDP(make_map("random", 300, seed))
            sweeps.clear()
            plan = solve(mdp, Objective.SAFEST, kernel=True)
            counts[above] += sum(sweeps)
            values[above, seed] = plan.values
    assert counts[chosen] <= 0.75 * counts[1.0], counts
    for seed in range(3):  # the same fixed point, within the residual bounds
        finite = np.isfinite(values[1.0, seed])
        assert values[chosen, seed][finite] == pytest.approx(values[1.0, seed][finite],
                                                             rel=1e-9)


def test_renumbering_by_the_values_after_a_check_takes_fewer_sweeps_on_crowded_maps(
        monkeypatch):
    # Dijkstra's relaxed costs leave out where slips lead, so on crowded maps their order
    # is off where the values are; a few lagged checks later the values know better. The
    # same fixed point; the shortest objective (breadth-first order, no crowd costs) is
    # never renumbered.
    sweeps = []
    equal_split_sweeps, schedule = kernels.equal_split_sweeps, solver.lagged_then_windowed

    def spy(*arguments):
        sweeps.append(equal_split_sweeps(*arguments))
        return sweeps[-1]

    def never_renumbered(*arguments, **options):
        return schedule(*arguments, **{**options, "renumber": None})

    monkeypatch.setattr(kernels, "equal_split_sweeps", spy)
    for objective in (Objective.SAFEST, Objective.SHORTEST):
        counts, first = {}, {}
        for renumbered in (True, False):
            monkeypatch.setattr(solver, "lagged_then_windowed",
                                schedule if renumbered else never_renumbered)
            counts[renumbered] = 0
            for seed in range(3):
                mdp = GridMDP(make_map("random", 300, seed))
                sweeps.clear()
                plan = solve(mdp, objective, kernel=True)
                counts[renumbered] += sum(sweeps)
                finite = np.isfinite(plan.values)
                values = first.setdefault(seed, plan.values)
                assert plan.values[finite] == pytest.approx(values[finite], rel=1e-9)
        if objective is Objective.SAFEST:
            assert counts[True] <= 0.85 * counts[False], counts
        else:
            assert counts[True] == counts[False], counts


def _scattered_crowds(size: int, share: float) -> GridMap:
    """An open floor with ``share`` of its cells crowded, drawn independently (seed 1)."""
    kinds = np.full((size, size), CellKind.CORRIDOR, dtype=np.uint8)
    kinds[np.random.default_rng(1).random((size, size)) < share] = CellKind.CROWDED
    kinds[0, 0], kinds[-1, -1] = CellKind.START, CellKind.DESTINATION
    return GridMap(kinds, name="scattered-crowds")


def _spy_on(monkeypatch, *names: str) -> list[str]:
    """The names of the kernels ``names`` in the order they are called from now on."""
    calls = []

    def spied(name):
        kernel = getattr(kernels, name)

        def spy(*arguments):
            calls.append(name)
            return kernel(*arguments)
        return spy

    for name in names:
        monkeypatch.setattr(kernels, name, spied(name))
    return calls


@pytest.mark.parametrize(("grid_map", "objective", "windows_at_once"), [
    (make_map("open", 120), Objective.SHORTEST, True),
    (make_map("band", 120), Objective.SHORTEST, True),  # crowds cost nothing to shortest
    (make_map("band", 120), Objective.SAFEST, True),  # one crowd: its edges are lines
    (_scattered_crowds(120, 0.1), Objective.SAFEST, False),
    (_scattered_crowds(120, 0.1), Objective.SHORTEST, True),
    (make_map("random", 120), Objective.SHORTEST, False),
], ids=["open", "band-shortest", "band-safest", "crowds-safest", "crowds-shortest", "random"])
def test_windows_start_at_once_only_on_open_floors(monkeypatch, grid_map, objective,
                                                   windows_at_once):
    calls = _spy_on(monkeypatch, "equal_split_sweeps", "windowed_sweeps")
    mdp = GridMDP(grid_map)
    plan = solve(mdp, objective, kernel=True)
    assert (calls[:1] == ["windowed_sweeps"]) == windows_at_once, calls
    assert ("equal_split_sweeps" not in calls) == windows_at_once
    reference = solve(mdp, objective, kernel=False)
    finite = np.isfinite(reference.values)
    assert plan.values[finite] == pytest.approx(reference.values[finite], rel=1e-9)


@pytest.mark.parametrize(("kind", "windows_at_once"), [("band", True), ("random", False)])
def test_the_statistics_start_with_windows_on_open_floors(monkeypatch, kind,
                                                          windows_at_once):
    # The rule of the solver (iteration.windows_first), by where the map is crowded: on
    # the band map the lagged policy sweeps amplify the error of E[crowded] from 0
    # (relative residual 6.5e-5, 4e-4, 0.15 on the safest route at 1000x1000: 0.45 s
    # lost before the windows start again); between obstacles they converge alone.
    mdp = GridMDP(make_map(kind, 120))
    plan = solve(mdp, Objective.SAFEST, kernel=True)
    calls = _spy_on(monkeypatch, "policy_sweeps", "windowed_policy_sweeps")
    swept = route_statistics(mdp, plan.policy, kernel=True, guide=plan.values,
                             crowd_weight=plan.crowd_weight)
    assert calls and (calls[0] == "windowed_policy_sweeps") == windows_at_once, calls
    assert ("policy_sweeps" not in calls) == windows_at_once
    cost = swept.expected_steps + plan.crowd_weight * swept.expected_crowded
    assert cost == pytest.approx(plan.values[mdp.start], rel=2 * plan.error_bound)


def _windowed_work(monkeypatch, name: str, lag_beyond: bool | None) -> list[int]:
    """Spy on the windowed kernel ``name``: its updates, its ``lag_beyond`` forced if given."""
    kernel, updates = getattr(kernels, name), []

    def spy(*arguments):
        arguments = (*arguments[:-1], arguments[-1] if lag_beyond is None else lag_beyond)
        updates.append(kernel(*arguments))
        return updates[-1]

    monkeypatch.setattr(kernels, name, spy)
    return updates


@pytest.mark.parametrize(("size", "name"), [(150, "windowed_sweeps"),
                                            (400, "windowed_policy_sweeps")],
                         ids=["solver", "statistics"])
def test_windows_lag_the_neighbours_beyond_them_where_values_jump(monkeypatch, size, name):
    # On the band map's safest route a crowded cell's neighbour one row deeper is a
    # hundred levels of values on, windows away; plain windows fed its stale value back
    # and the residual fell a few times a pass. Lagged (kernels.windowed_sweeps), the
    # windows do the same job in at most 3/4 of the updates, to the same values.
    mdp = GridMDP(make_map("band", size))
    results, work = {}, {}
    for lag_beyond in (None, False):  # as the solver decides (it lags here), then never
        updates = _windowed_work(monkeypatch, name, lag_beyond)
        plan = solve(mdp, Objective.SAFEST, kernel=True)
        results[lag_beyond] = (plan.values,
                               route_statistics(mdp, plan.policy, guide=plan.values,
                                                crowd_weight=plan.crowd_weight, kernel=True))
        work[lag_beyond] = sum(updates)
    assert 0 < work[None] <= 0.75 * work[False], work
    assert results[None][0] == pytest.approx(results[False][0], rel=1e-9)
    lagged, plain = results[None][1], results[False][1]
    assert lagged.expected_steps == pytest.approx(plain.expected_steps, rel=1e-9)
    assert lagged.expected_crowded == pytest.approx(plain.expected_crowded, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize(("objective", "lagged"), [(Objective.SHORTEST, False),
                                                  (Objective.SAFEST, True)])
def test_windows_lag_only_where_neighbours_lie_windows_apart(objective, lagged):
    # With unit costs (shortest) every neighbour is a level or two from its cell, inside
    # the next window, and the windows keep their plain, faster update; the safest
    # values jump by a crowd's cost at the band's cells.
    mdp = GridMDP(make_map("band", 150))
    plan = solve(mdp, objective, kernel=True)
    numbering = statistics._numbering(mdp, plan.policy, plan.values)
    assert reaches_beyond_windows(numbering.neighbours, numbering.bounds) == lagged
    assert numbering.lag_beyond == lagged


def test_the_kernels_read_unsigned_tables_with_the_grid_s_entries():
    # Numba checks a signed index for being negative on every read; the tables the
    # kernels read are unsigned: the grid's a view of its int32 table, a renumbered one
    # made so, each entry the new number of the cell a move reaches (itself if blocked).
    mdp = GridMDP(make_map("random", 40, 2))
    grid = mdp.unsigned_neighbours
    assert grid.dtype == np.uint32 and np.shares_memory(grid, mdp.neighbours)
    assert np.array_equal(grid, mdp.neighbours)
    order = mdp.breadth_first_order()
    position = positions(order, mdp.num_cells)
    table = renumbered_table(grid, order, position)
    assert table.dtype == np.uint32
    expected = position[mdp.neighbours[order]]
    assert np.array_equal(table, np.where(expected >= 0, expected, np.arange(order.size)[:, None]))
