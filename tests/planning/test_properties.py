"""Hypothesis properties on random maps: format round trip, MDP invariants, Bellman optimality.

Random maps have random cell kinds with exactly one start and one destination, random
regions (names that need quoting included) and random unique place names.
"""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from navexplain.planning import (
    MOVES,
    Action,
    CellKind,
    GridMap,
    GridMDP,
    Objective,
    SlipKind,
    Transition,
    TransitionModel,
    UnreachableDestinationError,
    format_map,
    nominal_route,
    parse_map,
    route_statistics,
    solve,
)
from navexplain.planning.grid import CELL_ID_LIKE

# Seeded and bounded: the same examples on every run, well inside the time budget.
PROPERTY = settings(derandomize=True, max_examples=60, deadline=None)

_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=16)
# Names hold no control characters (refused by the map format, issue 13).
_NAME_TEXT = st.text(st.characters(blacklist_categories=("Cs", "Cc", "Cf", "Zl", "Zp")),
                     max_size=16)
_LABEL = _NAME_TEXT.map(str.strip).filter(bool)
_PLACE = _LABEL.filter(lambda name: not CELL_ID_LIKE.fullmatch(name))  # "12" means cell 12
_FILLING = st.sampled_from([CellKind.CORRIDOR, CellKind.CORRIDOR, CellKind.CROWDED,
                            CellKind.OBSTACLE, CellKind.LANDMARK])


@st.composite
def grid_maps(draw, max_side=7):
    """A random valid map of up to ``max_side`` x ``max_side`` cells."""
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(2 if rows == 1 else 1, max_side))
    kinds = draw(st.lists(_FILLING, min_size=rows * cols, max_size=rows * cols))
    start, destination = draw(st.lists(st.integers(0, rows * cols - 1), min_size=2,
                                       max_size=2, unique=True))
    kinds[start], kinds[destination] = CellKind.START, CellKind.DESTINATION
    free = [cell for cell, kind in enumerate(kinds) if kind is not CellKind.OBSTACLE]
    regions = draw(st.dictionaries(_LABEL, st.lists(st.sampled_from(free), unique=True),
                                   max_size=3))
    places = draw(st.lists(_PLACE, max_size=min(4, len(free)), unique=True))
    cells = draw(st.permutations(free))
    return GridMap(np.array(kinds, dtype=np.uint8).reshape(rows, cols), draw(_NAME_TEXT),
                   draw(_TEXT), regions, dict(zip(cells, places, strict=False)))


@PROPERTY
@given(grid_maps())
def test_parse_format_round_trip(grid_map):
    text = format_map(grid_map)
    assert parse_map(text) == grid_map
    assert format_map(parse_map(text)) == text


@PROPERTY
@given(grid_maps(), st.floats(0.3, 1.0), st.lists(st.floats(0.0, 3.0), min_size=4, max_size=4))
def test_successor_probabilities_sum_to_one(grid_map, success, weights):
    if sum(weights) == 0:
        weights[0] = 1.0
    mdp = GridMDP(grid_map, TransitionModel(success, *weights))
    for state in mdp.states:
        for action in mdp.actions(state):
            transitions = mdp.successors(state, action)
            assert math.fsum(t.probability for t in transitions) == pytest.approx(1.0)
            distribution = mdp.successor_distribution(state, action)
            assert math.fsum(distribution.values()) == pytest.approx(1.0)
            allowed = {int(state), *(int(n) for n in mdp.neighbours[state])}
            assert set(distribution) <= allowed
            assert all(grid_map.is_free(next_state) for next_state in distribution)


@PROPERTY
@given(grid_maps())
def test_destination_absorbs(grid_map):
    mdp = GridMDP(grid_map)
    destination = grid_map.destination
    assert mdp.actions(destination) == (Action.STOP,)
    assert mdp.successors(destination, Action.STOP) == (
        Transition(destination, 1.0, SlipKind.INTENDED),)
    assert mdp.step_cost(destination, Action.STOP, destination, 100.0) == 0.0


@PROPERTY
@given(grid_maps())
def test_blocked_moves_stay_and_free_moves_arrive(grid_map):
    mdp = GridMDP(grid_map)
    for state in mdp.states:
        row, col = grid_map.row_col(state)
        for action in MOVES:
            d_row, d_col = action.delta
            target_row, target_col = row + d_row, col + d_col
            on_map = 0 <= target_row < grid_map.num_rows and 0 <= target_col < grid_map.num_cols
            target = grid_map.cell(target_row, target_col) if on_map else None
            expected = target if on_map and grid_map.is_free(target) else int(state)
            assert mdp.move(state, action) == expected


@PROPERTY
@given(grid_maps())
def test_neighbours_are_symmetric(grid_map):
    mdp = GridMDP(grid_map)
    for state in mdp.states:
        for index, action in enumerate(MOVES):
            neighbour = int(mdp.neighbours[state, index])
            if neighbour != state:
                assert mdp.neighbours[neighbour, MOVES.index(action.back)] == state


def _reaches(grid_map):
    return GridMDP(grid_map).distances_to_destination()[grid_map.start] >= 0


@PROPERTY
@given(grid_maps(), st.sampled_from(list(Objective)))
def test_values_satisfy_the_bellman_equation(grid_map, objective):
    mdp = GridMDP(grid_map)
    if not _reaches(grid_map):
        with pytest.raises(UnreachableDestinationError):
            solve(mdp, objective)
        return
    plan = solve(mdp, objective)
    finite = np.isfinite(plan.values)
    assert plan.values[grid_map.destination] == 0.0
    assert finite[grid_map.start]
    reachable = np.flatnonzero(finite & (np.arange(mdp.num_cells) != grid_map.destination))
    with np.errstate(invalid="ignore"):
        backup = mdp.bellman_backup(np.where(finite, plan.values, 0.0), plan.crowd_weight)
    np.testing.assert_allclose(backup[reachable].min(axis=1), plan.values[reachable],
                               rtol=1e-8)
    assert all(backup[cell, plan.policy[cell]] == pytest.approx(backup[cell].min(), rel=1e-8)
               for cell in reachable)


@PROPERTY
@given(grid_maps(), st.sampled_from(list(Objective)))
def test_nominal_route_ends_at_the_destination(grid_map, objective):
    if not _reaches(grid_map):
        return
    mdp = GridMDP(grid_map)
    plan = solve(mdp, objective)
    route = nominal_route(mdp, plan.policy)
    assert route[0].cell == grid_map.start
    assert route[-1] == (grid_map.destination, Action.STOP)
    for step, following in itertools.pairwise(route):
        assert mdp.move(step.cell, step.action) == following.cell != step.cell
    statistics = route_statistics(mdp, plan.policy)
    assert statistics.nominal_steps == len(route) - 1
    fewest_moves = mdp.distances_to_destination()[grid_map.start]
    assert fewest_moves <= statistics.expected_steps < math.inf
