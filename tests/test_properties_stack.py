"""Hypothesis properties across the stack: random maps, preferences, dialogues, executions.

* Random small maps (``tests.planning.test_properties.grid_maps``: exactly one S and one D,
  the destination reachable or not, random regions and place names) and random valid
  preferences for that map and route never crash: a map whose start cannot reach the
  destination is an ``UnreachableDestinationError``, nothing else escapes.
* Every explanation sentence names a state of the route: its state is on the nominal
  route (or, in contingency coverage, marked off-route exactly when it is not), and its
  place words read back to that state through the question parser's phrase book.
* Every conflict is classified as the paper's section III-E says: objective changed ->
  hard; else anything changed (places compared as cells) -> soft; else none; and random
  update sequences through ``Session`` keep to it and never crash.
* Every executed trace (PyBullet, physics only) is consistent with the map: each outcome
  cell is free and one of the MDP's successors of (cell, action), and steps chain.

Seeded (``derandomize``) and bounded, so the same examples run every time in a few seconds.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from navexplain.explanation import Corpus, Coverage, Preference, Specificity, explain
from navexplain.explanation.dialogue.conflicts import ConflictKind, classify_conflict
from navexplain.explanation.dialogue.session import Session
from navexplain.explanation.dialogue.transcript import Role
from navexplain.explanation.phrases import phrase_book
from navexplain.explanation.preference import resolve_place
from navexplain.planning import (
    GridMDP,
    Objective,
    UnreachableDestinationError,
    load_map,
    nominal_route,
    solve,
)

from tests.planning.test_properties import grid_maps

PROPERTY = settings(derandomize=True, max_examples=100, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _plans(grid_map) -> dict[Objective, object] | None:
    """The plan of every objective, or None when the start cannot reach the destination."""
    mdp = GridMDP(grid_map)
    if mdp.distances_to_destination()[grid_map.start] < 0:
        for objective in Objective:
            with pytest.raises(UnreachableDestinationError):
                solve(mdp, objective)
        return None
    return {objective: solve(mdp, objective) for objective in Objective}


def _route(plan) -> list[int]:
    return [step.cell for step in nominal_route(plan.mdp, plan.policy)]


def _written(grid_map, cell: int, draw) -> str:
    """A cell as a user may write it: its id, or its place name when it has one."""
    name = grid_map.place_name(cell)
    return draw(st.sampled_from([str(cell), name] if name else [str(cell)]))


@st.composite
def localities(draw, grid_map, route: list[int]) -> str:
    """A locality valid for ``grid_map`` and the plan's ``route``, as the user writes it."""
    kinds = ["global", "segment", "position"] + (["region"] if grid_map.regions else [])
    kind = draw(st.sampled_from(kinds))
    if kind == "global":
        return "global"
    if kind == "region":
        return f"region:{draw(st.sampled_from(sorted(grid_map.regions)))}"
    if kind == "position":
        free = [cell for cell in range(grid_map.num_cells) if grid_map.is_free(cell)]
        return f"position:{_written(grid_map, draw(st.sampled_from(free)), draw)}"
    first = draw(st.integers(0, len(route) - 1))
    last = draw(st.integers(first, len(route) - 1))
    return (f"segment:{_written(grid_map, route[first], draw)}-"
            f"{_written(grid_map, route[last], draw)}")


@st.composite
def preferences(draw, grid_map, plans) -> Preference:
    """A random preference valid for the map (its locality fits its objective's route)."""
    objective = draw(st.sampled_from(list(Objective)))
    locality = draw(localities(grid_map, _route(plans[objective])))
    return Preference.parse(objective, locality, draw(st.sampled_from(list(Specificity))),
                            draw(st.sampled_from(list(Corpus))), grid_map=grid_map)


@PROPERTY
@given(grid_maps(), st.sampled_from(list(Coverage)), st.data())
def test_every_sentence_names_a_state_of_the_route(grid_map, coverage, data):
    plans = _plans(grid_map)
    if plans is None:
        return
    preference = data.draw(preferences(grid_map, plans))
    plan = plans[preference.objective]
    route = _route(plan)
    explanation = explain(plan, preference, coverage, verbatim=True)
    assert explain(plan, preference, coverage).states == explanation.states
    book = phrase_book(plan)
    states = [sentence.state for sentence in explanation.sentences]
    assert len(states) == len(set(states))  # each state once
    on_route = [state for state in states if state in route]
    assert on_route == sorted(on_route, key=route.index)  # the route's order
    for sentence in explanation.sentences:
        assert sentence.off_route == (sentence.state not in route)
        if coverage is Coverage.NOMINAL:
            assert not sentence.off_route
        assert sentence.action is plan.action(sentence.state)
        assert sentence.text.startswith("(off route) The robot " if sentence.off_route
                                        else "The robot ")
        assert sentence.text.endswith(f" {sentence.place_words}.")
        assert sentence.state in book.cells(sentence.place_words), sentence.text


def _canonical(preference: Preference, grid_map) -> dict[str, object]:
    """The preference with every place written as its cell id."""
    document = preference.to_dict()
    kind, _, rest = document["locality"].partition(":")
    if kind == "position":
        document["locality"] = ("position", resolve_place(rest, grid_map))
    elif kind == "segment":
        locality = preference.locality
        document["locality"] = ("segment", resolve_place(locality.start, grid_map),
                                resolve_place(locality.end, grid_map))
    return document


def _paper_kind(current: Preference, updated: Preference, grid_map) -> ConflictKind:
    """Section III-E: objective changed -> hard; else anything changed -> soft; else none."""
    if current.objective is not updated.objective:
        return ConflictKind.HARD
    if _canonical(current, grid_map) != _canonical(updated, grid_map):
        return ConflictKind.SOFT
    return ConflictKind.NONE


@PROPERTY
@given(grid_maps(), st.data())
def test_every_conflict_is_classified_as_the_paper_says(grid_map, data):
    plans = _plans(grid_map)
    if plans is None:
        return
    current = data.draw(preferences(grid_map, plans))
    other = data.draw(preferences(grid_map, plans)).to_dict()
    names = data.draw(st.lists(st.sampled_from(list(other)), unique=True, min_size=1))
    updated = Preference.parse(**{**current.to_dict(), **{name: other[name] for name in names}},
                               grid_map=grid_map)
    conflict = classify_conflict(current, updated, grid_map)
    event(f"conflict: {conflict.kind.value}")
    assert conflict.kind is _paper_kind(current, updated, grid_map)
    assert (conflict.kind is ConflictKind.NONE) == (not conflict.changed)
    assert ("objective" in conflict.changed) == (conflict.kind is ConflictKind.HARD)


@st.composite
def replies(draw, grid_map, plans) -> list[str]:
    """A random dialogue: update rounds (no more questions, yes, typed changes, yes or no)
    mixed with questions, numbers, yes, no and garbage, typed wherever they fall."""
    typed: list[str] = []
    for kind in draw(st.lists(st.sampled_from(["round", "round", "round", "question", "number",
                                               "word", "text"]), max_size=12)):
        if kind == "round":
            changes = data_changes(draw, grid_map, plans)
            typed += ["done", "yes", changes, draw(st.sampled_from(["yes", "no"]))]
        elif kind == "question":
            cell = draw(st.integers(0, grid_map.num_cells))
            typed.append(draw(st.sampled_from([
                f"Why does the robot move east rather than take a different action in "
                f"grid {cell}?", f"What does the robot do in grid {cell}?",
                f"What if grid {cell} were blocked?", "When does the robot stop?"])))
        elif kind == "number":
            typed.append(str(draw(st.integers(0, 12))))
        elif kind == "word":
            typed.append(draw(st.sampled_from(["yes", "no", "done", "cancel", ""])))
        else:
            typed.append(draw(st.text(max_size=30)))
    return typed


def data_changes(draw, grid_map, plans) -> str:
    """Typed changes ("objective=safest, corpus=landmark") toward a random preference."""
    document = draw(preferences(grid_map, plans)).to_dict()
    names = draw(st.lists(st.sampled_from(list(document)), unique=True, min_size=1))
    return ", ".join(f"{name}={document[name]}" for name in names)


@settings(derandomize=True, max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(grid_maps(max_side=5), st.data())
def test_random_update_sequences_never_crash_and_keep_the_rules(grid_map, data):
    plans = _plans(grid_map)
    if plans is None:
        with pytest.raises(UnreachableDestinationError):
            Session(grid_map, {"objective": "shortest", "locality": "global",
                               "specificity": "all", "corpus": "concrete"}).start()
        return
    preset = data.draw(preferences(grid_map, plans)).to_dict()
    session = Session(grid_map, preset)
    session.start()
    given_replies = []
    for reply in data.draw(replies(grid_map, plans)):
        if session.is_finalized:
            break
        before = (session.plan, session.preference)
        turn = session.reply(reply)
        given_replies.append(" ".join(reply.split()))
        assert session.plan.objective is session.preference.objective
        if turn.rejected:  # a rejected reply changes nothing but the prompt
            assert (session.plan, session.preference) == before
    assert [message.text for message in session.messages
            if message.role is Role.USER] == given_replies
    for record in session.updates:
        conflict = record.conflict
        event(f"update: {conflict.kind.value} ({'yes' if record.confirmed else 'no'})")
        assert conflict.kind is _paper_kind(conflict.current, conflict.updated, grid_map)
        if record.confirmed and conflict.kind is ConflictKind.SOFT:
            assert session.plans[record.plan_index].objective is conflict.current.objective
        if record.confirmed and conflict.kind is ConflictKind.HARD:
            assert session.plans[record.plan_index].objective is conflict.updated.objective


@settings(derandomize=True, max_examples=6, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(grid_maps(max_side=4), st.sampled_from(list(Objective)), st.integers(0, 2**16))
def test_executed_traces_are_consistent_with_the_map(grid_map, objective, seed):
    plans = _plans(grid_map)
    if plans is None:
        grid_map, plans = load_map("paper"), _plans(load_map("paper"))
    _check_trace(plans[objective], seed)


def test_an_executed_trace_on_the_paper_map_is_consistent():
    plan = solve(GridMDP(load_map("paper")), Objective.SAFEST)
    _check_trace(plan, seed=11)


def _check_trace(plan, seed: int) -> None:
    from navexplain.sim.execution import execute_plan

    mdp, grid_map = plan.mdp, plan.mdp.grid_map
    result = execute_plan(plan, Preference(objective=plan.objective), None, seed, gif=False,
                          max_steps=60)
    assert result.steps and result.files == {}
    assert result.steps[0].cell == grid_map.start
    for step, following in zip(result.steps, result.steps[1:], strict=False):
        assert following.cell == step.outcome.cell
        assert following.index == step.index + 1
    for step in result.steps:
        assert grid_map.is_free(step.outcome.cell)
        assert step.action is plan.action(step.cell)
        assert mdp.successor_distribution(step.cell, step.action).get(step.outcome.cell, 0) > 0
        assert step.intended_cell == mdp.move(step.cell, step.action)
    assert result.reached_destination == (result.steps[-1].cell == grid_map.destination)
