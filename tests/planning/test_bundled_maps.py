"""A catalogue of every bundled map, planned for every objective.

The study maps (every bundled map but the paper's) are built like the maps of the paper's
user study: a crowded short way, an alleyway with one crowded cell, and a long clear
highway, so shortest, balanced and safest take three different nominal routes.
"""

import functools
import itertools
import math

import pytest
from navexplain.planning import (
    CellKind,
    GridMDP,
    Objective,
    bundled_map_names,
    load_map,
    nominal_route,
    route_statistics,
    solve,
)

MAPS = bundled_map_names()
STUDY_MAPS = tuple(name for name in MAPS if name != "paper")
OBJECTIVES = tuple(Objective)

#: The nominal routes the study maps were designed for (cell, first letter of the move).
ROUTES = {
    "warehouse": {
        Objective.SHORTEST: "45N 38N 31N 24N 17N 10N 3stop",
        Objective.BALANCED: "45W 44N 37N 30N 23N 16N 9N 2E 3stop",
        Objective.SAFEST: "45E 46E 47E 48N 41N 34N 27N 20N 13N 6W 5W 4W 3stop",
    },
    "office": {
        Objective.SHORTEST: "76N 67N 58N 49N 40N 31N 22N 13N 4stop",
        Objective.BALANCED: "76W 75W 74N 65N 56N 47N 38N 29N 20N 11N 2E 3E 4stop",
        Objective.SAFEST: "76E 77E 78E 79E 80N 71N 62N 53N 44N 35N 26N 17N 8W 7W 6W 5W 4stop",
    },
    "hospital": {
        Objective.SHORTEST: "109E 110N 98N 86E 87E 88E 89N 77N 65N 53N 41N 29N 17N 5E 6stop",
        Objective.BALANCED: "109W 108N 96N 84N 72N 60N 48N 36N 24N 12E 13E 14E 15E 16E 17N "
                            "5E 6stop",
        Objective.SAFEST: "109E 110N 98N 86E 87E 88E 89E 90E 91E 92E 93E 94E 95N 83N 71N 59N "
                          "47N 35N 23W 22W 21W 20W 19N 7W 6stop",
    },
    "station": {
        Objective.SHORTEST: "154N 139E 140N 125N 110E 111E 112E 113E 114N 99N 84N 69N 54E 55N "
                            "40N 25N 10E 11E 12E 13stop",
        Objective.BALANCED: "154N 139E 140E 141E 142E 143E 144E 145E 146E 147E 148E 149N 134N "
                            "119N 104N 89W 88N 73N 58N 43N 28N 13stop",
        Objective.SAFEST: "154N 139W 138W 137W 136W 135N 120N 105N 90N 75N 60N 45N 30N 15N 0E "
                          "1E 2E 3E 4E 5E 6E 7E 8E 9E 10E 11E 12E 13stop",
    },
}


@functools.cache
def planned(name, objective):
    """(map, mdp, plan, route) for one bundled map and objective, computed once."""
    grid_map = load_map(name)
    mdp = GridMDP(grid_map)
    plan = solve(mdp, objective)
    return grid_map, mdp, plan, nominal_route(mdp, plan.policy)


def route_text(route):
    return " ".join(f"{s.cell}{'stop' if s.action.word == 'stop' else s.action.word[0].upper()}"
                    for s in route)


@pytest.mark.parametrize("objective", OBJECTIVES, ids=lambda o: o.value)
@pytest.mark.parametrize("name", MAPS, ids=MAPS)
def test_every_map_plans_for_every_objective(name, objective):
    grid_map, mdp, plan, route = planned(name, objective)
    assert route[0].cell == grid_map.start
    assert route[-1].cell == grid_map.destination
    assert route[-1].action.word == "stop"
    for step, following in itertools.pairwise(route):
        assert mdp.move(step.cell, step.action) == following.cell
    statistics = route_statistics(mdp, plan.policy)
    assert math.isfinite(statistics.expected_steps)
    assert math.isfinite(statistics.expected_crowded)
    assert statistics.expected_steps >= mdp.distances_to_destination()[grid_map.start]
    assert statistics.nominal_crowded == sum(grid_map.is_crowded(s.cell) for s in route[1:])


@pytest.mark.parametrize("name", STUDY_MAPS, ids=STUDY_MAPS)
def test_study_map_has_regions_and_place_names(name):
    grid_map = load_map(name)
    assert grid_map.name == name
    assert grid_map.description
    assert grid_map.regions["highways"] and grid_map.regions["alleyways"]
    for cell in grid_map.regions["highways"]:
        assert not grid_map.is_crowded(cell), f"highway cell {cell} is crowded"
    assert not set(grid_map.regions["highways"]) & set(grid_map.regions["alleyways"])
    for cell in grid_map.critical_cells:
        assert cell in grid_map.names, f"critical cell {cell} has no place name"
    assert all(place.startswith("the ") for place in grid_map.names.values())
    assert len(grid_map.landmarks) >= 1
    assert grid_map.cells_of_kind(CellKind.CROWDED)


@pytest.mark.parametrize("name", sorted(ROUTES), ids=sorted(ROUTES))
def test_study_map_routes_trade_steps_for_crowds(name):
    routes = {objective: planned(name, objective)[3] for objective in OBJECTIVES}
    assert {o: route_text(r) for o, r in routes.items()} == ROUTES[name]
    grid_map = load_map(name)
    steps = [len(routes[o]) - 1 for o in (Objective.SHORTEST, Objective.BALANCED,
                                          Objective.SAFEST)]
    crowded = [sum(grid_map.is_crowded(s.cell) for s in routes[o])
               for o in (Objective.SHORTEST, Objective.BALANCED, Objective.SAFEST)]
    assert steps == sorted(set(steps)), "each safer route is longer"
    assert crowded == sorted(set(crowded), reverse=True) and crowded[-1] == 0
    alleyways = set(grid_map.regions["alleyways"])
    assert alleyways & {s.cell for s in routes[Objective.BALANCED]}


def test_at_least_two_maps_give_three_different_routes():
    distinct = [name for name in MAPS
                if len({tuple(planned(name, o)[3]) for o in OBJECTIVES}) == 3]
    assert len(distinct) >= 2, distinct
