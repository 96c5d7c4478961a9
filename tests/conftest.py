"""Shared fixtures: the paper map, its MDP and plans."""

import pytest
from navexplain.planning import GridMDP, Objective, load_map, solve


@pytest.fixture(scope="session")
def paper_map():
    return load_map("paper")


@pytest.fixture(scope="session")
def paper_mdp(paper_map):
    return GridMDP(paper_map)


@pytest.fixture(scope="session")
def shortest_plan(paper_mdp):
    return solve(paper_mdp, Objective.SHORTEST)


@pytest.fixture(scope="session")
def safest_plan(paper_mdp):
    return solve(paper_mdp, Objective.SAFEST)
