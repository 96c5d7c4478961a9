"""Questions in the words people use: each phrasing checked against the plan's numbers.

Every case names the facts the answer must carry (the cell, the foil, the expected costs),
and the check recomputes them from the Q-values, the re-solved MDPs or the route, never
from the answer's text.
"""

import json
import re

import numpy as np
import pytest
from navexplain.explanation import Corpus, Preference, QuestionError, QuestionKind, answer
from navexplain.explanation.contrast import tied
from navexplain.explanation.grammar import tokens
from navexplain.planning import (
    MOVES,
    Action,
    GridMDP,
    Objective,
    PolicyError,
    evaluate_policy,
    load_map,
    nominal_route,
    parse_map,
    reach_probability,
    route_statistics,
    solve,
)
from navexplain.planning.statistics import policy_values

_PLANS: dict = {}


def _plan(name: str, objective: Objective):
    if (name, objective) not in _PLANS:
        _PLANS[name, objective] = solve(GridMDP(load_map(name)), objective)
    return _PLANS[name, objective]


def _route(plan) -> list[int]:
    return [step.cell for step in nominal_route(plan.mdp, plan.policy)]


def _q(plan, cell: int, action: Action) -> float:
    return float(plan.q_values[cell, MOVES.index(action)])


def _start_cost(plan, weight: float) -> float:
    """E[steps] + weight * E[crowded] from the start under ``plan``'s policy, recomputed."""
    mdp = plan.mdp
    steps = policy_values(mdp, plan.policy, np.ones(mdp.num_cells))[mdp.grid_map.start]
    crowded = policy_values(mdp, plan.policy, mdp.crowded)[mdp.grid_map.start]
    return float(steps + weight * crowded)


def why(cell=None, action=None):
    """A WHY answer about ``cell`` (default: the first route cell doing ``action``)."""
    def check(result, plan):
        assert result.kind is QuestionKind.WHY
        expected = cell if cell is not None else next(
            c for c in _route(plan) if plan.action(c) is action)
        state = result.details["states"][0]
        assert state["cell"] == expected
        assert state["expected_cost"] == pytest.approx(float(plan.values[expected]), abs=1e-9)
        assert result.fact_cost == pytest.approx(float(plan.values[expected]), abs=1e-9)
    return check


def why_not(cell, foil):
    def check(result, plan):
        assert result.kind is QuestionKind.WHY_NOT
        found = cell if cell is not None else result.details["cell"]
        assert result.details["cell"] == found
        assert foil.word in result.details["foils"]
        assert result.fact_cost == pytest.approx(float(plan.values[found]), abs=1e-9)
        assert result.foil_cost == pytest.approx(_q(plan, found, foil), abs=1e-9)
        assert result.tie is tied(_q(plan, found, foil), float(plan.values[found]),
                                  plan.error_bound)
        if cell is None:  # no place asked: a route state where the foil is possible
            assert found in _route(plan) and plan.action(found) is not foil
    return check


def what_if(cell):
    def check(result, plan):
        assert result.kind is QuestionKind.WHAT_IF_BLOCKED
        assert result.details["cell"] == cell
        if result.details.get("reachable"):
            blocked = solve(GridMDP(plan.mdp.grid_map.with_obstacle(cell)), plan.objective)
            assert result.details["new_route"] == _route(blocked)
            assert cell not in result.details["new_route"]
    return check


def how_long(result, plan):
    assert result.kind is QuestionKind.HOW_LONG
    statistics = route_statistics(plan.mdp, plan.policy)
    assert result.details["nominal_steps"] == len(_route(plan)) - 1
    assert result.details["expected_steps"] == pytest.approx(statistics.expected_steps)


def how_likely(steps):
    def check(result, plan):
        assert result.kind is QuestionKind.HOW_LIKELY
        assert result.details["steps"] == steps
        assert result.details["probability"] == pytest.approx(
            reach_probability(plan.mdp, plan.policy, steps), abs=1e-12)
    return check


def how_many_crowded(result, plan):
    assert result.kind is QuestionKind.HOW_MANY_CROWDED
    route = _route(plan)
    assert result.details["crowded_cells"] == [c for c in route[1:]
                                               if plan.mdp.grid_map.is_crowded(c)]


def where_next(cell):
    def check(result, plan):
        assert result.kind is QuestionKind.WHERE_NEXT
        assert result.details["cell"] == cell
        assert result.details["next"] == plan.mdp.move(cell, plan.action(cell))
    return check


def what(cell):
    def check(result, plan):
        assert result.kind is QuestionKind.WHAT
        assert result.details["states"][0]["cell"] == cell
        assert result.details["states"][0]["action"] == plan.action(cell).word
    return check


def when(action):
    def check(result, plan):
        assert result.kind is QuestionKind.WHEN
        route = nominal_route(plan.mdp, plan.policy)
        assert result.details["cells"] == [step.cell for step in route if step.action is action]
    return check


def through(cell):
    """Why through ``cell``: against the best plan around it (the MDP re-solved)."""
    def check(result, plan):
        assert result.kind is QuestionKind.WHY_THROUGH
        assert cell in _route(plan)
        around = solve(GridMDP(plan.mdp.grid_map.with_obstacle(cell)), plan.objective)
        assert result.foil_cost == pytest.approx(_start_cost(around, plan.crowd_weight))
        assert result.fact_cost == pytest.approx(float(plan.values[plan.mdp.grid_map.start]))
        assert cell not in result.details["alternative"]["route"]
    return check


def not_through(cell):
    """Why not through ``cell``: the best plan that passes it costs more (the plan is optimal)."""
    def check(result, plan):
        assert result.kind is QuestionKind.WHY_NOT_THROUGH
        assert cell not in _route(plan)
        assert cell in result.details["alternative"]["route"]
        assert result.foil_cost >= result.fact_cost - 1e-9
        assert result.fact_cost == pytest.approx(float(plan.values[plan.mdp.grid_map.start]))
        # no cheaper way through: at least going there (BFS moves) and on from there
        distances = plan.mdp.distances_to_destination()
        alternative = result.details["alternative"]
        assert alternative["expected_steps"] >= distances[cell]
        if plan.mdp.grid_map.is_crowded(cell):  # entering it is one crowded entry at least
            assert alternative["expected_crowded"] >= 1.0
        assert alternative["expected_cost"] == pytest.approx(
            alternative["expected_steps"] + plan.crowd_weight * alternative["expected_crowded"])
    return check


def against(objective, kind):
    """The plan against the optimal plan for ``objective``, costed under the plan's weight."""
    def check(result, plan):
        assert result.kind is kind
        other = solve(plan.mdp, objective)
        assert result.foil_cost == pytest.approx(_start_cost(other, plan.crowd_weight))
        assert result.foil_cost >= result.fact_cost - 1e-9
    return check


def kind_only(kind):
    def check(result, plan):
        assert result.kind is kind
    return check


P, S = Objective.SHORTEST, Objective.SAFEST
C, L, E = Corpus.CONCRETE, Corpus.LANDMARK, Corpus.EGOCENTRIC
N, So, Ea, W = Action.NORTH, Action.SOUTH, Action.EAST, Action.WEST

PHRASINGS = [
    # why, the paper's template and shorter forms
    ("paper", P, C, "Why does the robot move east rather than take a different action in grid "
                    "12?", why(12)),
    ("paper", P, C, "why does the robot move east in grid 12", why(12)),
    ("paper", P, C, "Why east at 12?", why(12)),
    ("paper", P, C, "WHY DOES IT GO EAST IN CELL 12??", why(12)),
    ("paper", P, L, "why does the robot go east at the landmark", why(12)),
    ("paper", P, E, "Why does the robot turn right in grid 12?", why(12)),
    ("paper", P, E, "why turn right at the landmark", why(12)),
    ("paper", P, L, "why move into the crowded passage at the landmark", why(12)),
    ("paper", P, C, "Why east?", why(action=Ea)),
    ("paper", P, C, "why north?", why(action=N)),
    ("paper", P, C, "why does the robot go right at 12", why(12)),
    ("paper", P, C, "Why is the robot moving east in grid #12?", why(12)),
    ("paper", P, C, "why does the robot move east rather than doing something else at 12",
     why(12)),
    # why not, why doesn't, instead of
    ("paper", P, C, "Why does the robot move east rather than north in grid 12?", why_not(12, N)),
    ("paper", P, C, "why not north in grid 12", why_not(12, N)),
    ("paper", P, C, "Why doesn't the robot go north in grid 12?", why_not(12, N)),
    ("paper", P, E, "why not go straight at 12", why_not(12, N)),
    ("paper", P, C, "why does the robot go east instead of north at 12", why_not(12, N)),
    ("paper", P, C, "why east and not north at grid 12", why_not(12, N)),
    ("paper", P, C, "Why does the robot not move north in cell 12?", why_not(12, N)),
    ("paper", P, E, "why not go left at 12?", why_not(12, W)),
    ("paper", P, C, "why doesn't it go straight in grid 22", why_not(22, Ea)),
    ("paper", P, C, "why not west?", why_not(None, W)),
    ("paper", P, C, "Why does the robot move north rather than east in grid 13?", why_not(13, Ea)),
    ("paper", P, L, "Why doesn't the robot turn left at the landmark?", why_not(12, W)),
    ("paper", P, C, "why move east in grid 12 rather than west", why_not(12, W)),
    ("station", P, C, "Why does the robot move east rather than north in grid 54?",
     why_not(54, N)),
    ("paper", S, C, "why not east in grid 12?", why_not(12, Ea)),
    # what if
    ("paper", P, C, "What if grid 13 were blocked?", what_if(13)),
    ("paper", P, C, "what happens if 13 is blocked", what_if(13)),
    ("paper", P, C, "What if cell 13 is closed?", what_if(13)),
    ("paper", P, C, "what would happen if we block 13", what_if(13)),
    ("paper", P, C, "if grid 13 was an obstacle?", what_if(13)),
    ("paper", P, L, "what if the landmark were blocked", what_if(12)),
    ("hospital", P, L, "What if the lift lobby got closed?",
     what_if(load_map("hospital").names and next(
         c for c, n in load_map("hospital").names.items() if n == "the lift lobby"))),
    # how long, how likely, how many crowded
    ("paper", P, C, "How long will it take?", how_long),
    ("paper", P, C, "how many steps does the robot need", how_long),
    ("paper", S, L, "How far is it?", how_long),
    ("station", S, C, "how long does it take", how_long),
    ("paper", P, C, "How likely is the robot to arrive within 10 steps?", how_likely(10)),
    ("paper", P, C, "what is the chance of reaching the destination in 12 steps",
     how_likely(12)),
    ("paper", S, C, "how likely is it to get there within 8 steps", how_likely(8)),
    ("office", S, L, "What's the probability it arrives within 20 steps?", how_likely(20)),
    ("paper", P, C, "How many crowded cells does the robot enter?", how_many_crowded),
    ("paper", P, C, "how many red cells does it go through", how_many_crowded),
    ("warehouse", P, C, "how many crowded cells will the robot enter", how_many_crowded),
    # where next, what at, when
    ("paper", P, C, "Where does the robot go after grid 12?", where_next(12)),
    ("paper", P, C, "where does it go from 13", where_next(13)),
    ("paper", P, L, "what comes after the landmark", where_next(12)),
    ("hospital", P, E, "where does the robot go after the information desk?", where_next(
        next(c for c, n in load_map("hospital").names.items() if n == "the information desk"))),
    ("paper", P, C, "What does the robot do at 12?", what(12)),
    ("paper", P, C, "what happens in grid 13", what(13)),
    ("paper", P, C, "What does the robot do in cell 15?", what(15)),
    ("paper", P, C, "When does the robot move north?", when(N)),
    ("paper", P, E, "when does it go north", when(N)),
    # through, around, the long way, the crowd
    ("paper", P, C, "Why is the robot going through grid 13?", through(13)),
    ("paper", P, C, "why go through cell 13", through(13)),
    ("paper", P, E, "why does the robot pass through 13", through(13)),
    ("paper", P, C, "why not through grid 11", not_through(11)),
    ("paper", P, C, "why doesn't the robot go through 11", not_through(11)),
    ("paper", P, C, "why avoid grid 11", not_through(11)),
    ("paper", S, C, "why not go through 13?", not_through(13)),
    ("paper", S, C, "Why does the robot go to grid 13?", not_through(13)),
    ("paper", S, C, "how come the robot goes east at 12?", why(12)),
    ("paper", S, C, "why the detour?", against(P, QuestionKind.WHY_LONG_WAY)),
    ("paper", S, C, "why is the route so long?", against(P, QuestionKind.WHY_LONG_WAY)),
    ("paper", S, C, "what's the robot doing at 12?", what(12)),
    ("paper", P, C, "Why did the robot go up at 22?", why(22)),
    ("paper", P, C, "why does the robot go through the crowd", against(S, QuestionKind
                                                                      .WHY_THROUGH_CROWD)),
    ("paper", P, C, "why do you go through the red cells?", against(S, QuestionKind
                                                                    .WHY_THROUGH_CROWD)),
    ("paper", S, C, "why does the robot take the long way", against(P, QuestionKind
                                                                    .WHY_LONG_WAY)),
    ("paper", S, C, "why not take the shortest route", against(P, QuestionKind.WHY_LONG_WAY)),
    ("station", S, L, "Why does the robot take the long way?", against(P, QuestionKind
                                                                       .WHY_LONG_WAY)),
    ("paper", S, C, "why do you avoid the red cells?", against(P, QuestionKind
                                                               .WHY_AVOID_CROWD)),
    ("paper", S, L, "why avoid the crowd", against(P, QuestionKind.WHY_AVOID_CROWD)),
    ("office", S, C, "why does the robot avoid the crowded cells", against(
        P, QuestionKind.WHY_AVOID_CROWD)),
    ("paper", P, C, "why do you avoid the crowd?", kind_only(QuestionKind.WHY_AVOID_CROWD)),
]


@pytest.mark.parametrize(("name", "objective", "corpus", "question", "check"), PHRASINGS,
                         ids=[f"{n}-{q}" for n, _, _, q, _ in PHRASINGS])
def test_a_phrasing_gets_the_right_facts(name, objective, corpus, question, check):
    plan = _plan(name, objective)
    result = answer(question, plan, Preference(objective, corpus=corpus))
    check(result, plan)
    assert result.text and "None" not in result.text
    assert str(result) == result.text
    json.dumps(result.to_dict(), allow_nan=False)


def test_there_are_sixty_phrasings_over_several_maps_and_corpora():
    assert len(PHRASINGS) >= 60
    assert len({name for name, *_ in PHRASINGS}) >= 4
    assert {corpus for _, _, corpus, *_ in PHRASINGS} == set(Corpus)


REFUSALS = [
    ("How are you?", "a how-question"),
    ("why fly?", "an action of the robot ('fly' is none)"),
    ("What if the corridor were blocked?", "one state"),
    ("What does the robot do in grid 99?", "not on the map"),
    ("Why does the robot move east rather than east in grid 12?", "an alternative"),
    ("how likely is it to arrive?", "the number of steps"),
    ("what if?", "what changes"),
    ("where does it go after the kitchen", "a place called 'the kitchen'"),
    ("When does the robot dance?", "('dance' is none)"),
    ("why does the robot move east rather than take a different action in the kitchen",
     "a place called 'in the kitchen'"),
    ("why not go through the kitchen", "a place called 'the kitchen'"),
    ("tell me a joke", "no question word"),
    ("what does the robot do", "the place asked about"),
    ("Why?", "what the robot does"),
]


@pytest.mark.parametrize(("question", "missing"), REFUSALS, ids=[q for q, _ in REFUSALS])
def test_a_refusal_says_what_was_understood_what_is_missing_and_an_example(
        shortest_plan, question, missing):
    with pytest.raises(QuestionError) as caught:
        answer(question, shortest_plan, Preference())
    message = str(caught.value)
    assert "\n" not in message
    assert missing in message
    example = re.search(r"e\.g\. '([^']+)'$", message)
    if "not on the map" in message:
        example = re.search(r"e\.g\. '([^']+)'\)?$", message) or example
    if example:  # the example given is one that works on this map
        assert answer(example[1], shortest_plan, Preference()).text
    else:
        assert "not on the map" in message


def test_an_exact_tie_is_told_as_a_tie():
    # Two ways round the pillar are exactly as long and as safe: the plan's south and the
    # east tie at the start, to the last bit.
    ring = parse_map('name = "ring"\nlayout = """\nS . .\n. # .\n. . D\n"""\n', "ring.toml")
    plan = solve(GridMDP(ring), Objective.SHORTEST)
    assert plan.q_values[0, MOVES.index(Action.SOUTH)] == plan.q_values[0, MOVES.index(Action.EAST)]
    why_result = answer("Why does the robot move south in grid 0?", plan, Preference())
    assert why_result.tie is True
    assert "cannot guarantee" not in why_result.text
    assert "moving east would be equally good" in why_result.text
    assert "the plan takes the first of tied moves in the order north, south, east, west" in \
        why_result.text
    why_not_result = answer("why not east at 0?", plan, Preference())
    assert why_not_result.tie is True
    assert why_not_result.fact_cost == why_not_result.foil_cost
    assert "either way" in why_not_result.text and "instead of" not in why_not_result.text


def test_a_near_tie_is_never_shown_as_two_equal_numbers():
    plan = _plan("station", Objective.SHORTEST)
    result = answer("Why does the robot move east rather than north in grid 54?", plan,
                    Preference())
    assert result.tie is True
    assert not re.search(r"(\d+\.\d\d) instead of \1", result.text)
    assert "too little to show" in result.text  # the solver did not see a tie: no tie rule


def test_a_plan_that_is_not_optimal_says_what_is_cheaper(paper_mdp):
    optimal = solve(paper_mdp, Objective.SHORTEST)
    plan = cell = better = None
    for step in nominal_route(paper_mdp, optimal.policy)[:-1]:  # a worse move that still
        for worse in MOVES:                                     # reaches the destination
            if worse is step.action or paper_mdp.move(step.cell, worse) == step.cell:
                continue
            policy = optimal.policy.copy()
            policy[step.cell] = MOVES.index(worse)
            try:
                plan = evaluate_policy(paper_mdp, policy, Objective.SHORTEST)
                nominal_route(paper_mdp, plan.policy)  # no circle on the way
            except PolicyError:
                continue
            cell, better, moved = step.cell, step.action, worse
            break
        if cell is not None:
            break
    assert not plan.optimal
    result = answer(f"why does the robot move {moved.word} in grid {cell}", plan, Preference())
    assert "not optimal" in result.text
    assert "Every other action still reaches the destination" not in result.text
    cheaper = plan.q_values[cell, MOVES.index(better)]
    assert cheaper < plan.values[cell]
    assert (f"would cost less for the shortest route (counting steps): {cheaper:.2f}"
            in result.text)
    assert f"{plan.values[cell] - cheaper:.2f} less" in result.text
    contrast = answer(f"Why does the robot move {moved.word} rather than {better.word} in grid "
                      f"{cell}?", plan, Preference())
    assert "would in fact cost less" in contrast.text
    assert contrast.foil_cost < contrast.fact_cost


def test_tokens_open_contractions_and_keep_names():
    assert tokens("Why doesn't the robot go to the nurses' station?") == [
        "why", "does", "not", "the", "robot", "go", "to", "the", "nurses'", "station"]
    assert tokens("What's next after cell #7?!") == ["what", "is", "next", "after", "cell", "7"]
