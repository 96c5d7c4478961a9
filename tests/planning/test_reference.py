"""The spec's reference table for the paper map: the acceptance test of the model."""

import pytest
from navexplain.planning import Objective, nominal_route, route_statistics, solve

REFERENCE = {
    Objective.SHORTEST: ("20E 21E 22N 17N 12E 13N 8E 9N 4stop", 10.613, 1.540),
    Objective.SAFEST: ("20E 21E 22N 17N 12W 11N 6N 1E 2E 3E 4stop", 13.492, 0.161),
}


def route_string(route):
    return " ".join(f"{s.cell}{'stop' if s.action.word == 'stop' else s.action.word[0].upper()}"
                    for s in route)


@pytest.mark.parametrize("objective", list(REFERENCE), ids=lambda o: o.value)
def test_paper_map_reproduces_reference_table(paper_mdp, objective):
    route, steps, crowded = REFERENCE[objective]
    plan = solve(paper_mdp, objective)
    assert route_string(nominal_route(paper_mdp, plan.policy)) == route
    statistics = route_statistics(paper_mdp, plan.policy)
    assert statistics.expected_steps == pytest.approx(steps, abs=1e-3)
    assert statistics.expected_crowded == pytest.approx(crowded, abs=1e-3)
