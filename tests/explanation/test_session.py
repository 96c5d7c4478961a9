"""The dialogue state machine: elicitation, questions, the three conflicts, plan conflicts."""

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from navexplain.explanation import Preference
from navexplain.explanation.dialogue.conflicts import (
    ConflictKind,
    PlanConflictKind,
    classify_conflict,
    plan_conflicts,
)
from navexplain.explanation.dialogue.session import Role, Session, SessionError, State
from navexplain.planning import GridMDP, Objective, load_map, solve

PAPER_EXAMPLE = {"objective": "shortest", "locality": "segment:landmark-destination",
                 "specificity": "all", "corpus": "concrete"}
SHORTEST_ROUTE = (20, 21, 22, 17, 12, 13, 8, 9, 4)
SAFEST_ROUTE = (20, 21, 22, 17, 12, 11, 6, 1, 2, 3, 4)


def route(plan):
    from navexplain.explanation.dialogue.conflicts import route_cells

    return route_cells(plan)


def started(preset=PAPER_EXAMPLE, map_name="paper"):
    session = Session(load_map(map_name), preset)
    session.start()
    return session


def say(session, *replies):
    """Give each reply in turn; return the last turn."""
    turn = None
    for reply in replies:
        turn = session.reply(reply)
    return turn


def texts(turn):
    return [message.text for message in turn.messages]


def to_update(session, changes):
    """From the question step: no more questions, yes I want to update, the changes."""
    return say(session, "done", "yes", changes)


# -- elicitation ------------------------------------------------------------------------------
def test_elicitation_asks_each_element_in_order_with_examples(paper_map):
    session = Session(paper_map)
    turn = session.start()
    assert session.state is State.ELICIT
    assert texts(turn)[-1] == (
        "What should the robot's route optimise?\n"
        "  1. shortest: the shortest route [default]\n"
        "       8 moves, 1 into a crowded cell; with slips, 10.61 steps and 1.54 crowded "
        "entries are expected\n"
        "  2. safest: the safest route\n"
        "       10 moves, none into a crowded cell; with slips, 13.49 steps and 0.16 crowded "
        "entries are expected\n"
        "  3. balanced: the shortest and safest route\n"
        "       8 moves, 1 into a crowded cell; with slips, 10.62 steps and 1.47 crowded "
        "entries are expected")
    turn = say(session, "2")
    assert texts(turn)[-1].splitlines()[:4] == [
        "Which part of the route do you want explained?",
        "  1. global: the whole route [default]",
        '       e.g. "The robot moves east from grid 20 to grid 22." (6 sentences)',
        "  2. segment:start-landmark: from the start to the landmark",
    ]
    turn = say(session, "segment:landmark-destination")  # a choice by name
    assert turn.prompt.question == "How much detail do you want?"
    turn = say(session, "")  # the default: all
    assert turn.prompt.question == "Which words should the explanation use?"
    turn = say(session, "Landmark")
    assert session.preference == Preference.parse("safest", "segment:landmark-destination",
                                                  "all", "landmark")
    assert session.state is State.QUESTION
    assert texts(turn)[:2] == [
        "Your preference: (safest, segment:landmark-destination, all, landmark).",
        "I planned the safest route: 20 -> 21 -> 22 -> 17 -> 12 -> 11 -> 6 -> 1 -> 2 -> 3 -> 4 "
        "(10 moves, none into a crowded cell; with slips, 13.49 steps and 0.16 crowded "
        "entries are expected).",
    ]


def test_typed_locality_is_accepted_while_eliciting(paper_map):
    session = Session(paper_map, {"objective": "shortest"})
    session.start()
    say(session, "position:13", "all", "concrete")
    assert str(session.preference.locality) == "position:13"


def test_unknown_replies_are_asked_again_with_the_valid_choices(paper_map):
    session = Session(paper_map)
    session.start()
    turn = say(session, "fastest")
    assert turn.rejected == ("Sorry, I did not understand 'fastest'; reply with a number from "
                             "1 to 3 or one of: shortest, safest, balanced.")
    assert texts(turn)[-1].startswith("What should the robot's route optimise?\n  1. shortest")
    assert session.state is State.ELICIT
    turn = say(session, "1", "region:highways")
    assert turn.rejected.startswith("unknown region 'highways'; this map has no regions")
    turn = say(session, "9")
    assert turn.rejected == ("There is no choice 9; reply with a number from 1 to 3 or one of: "
                             "global, segment:start-landmark, segment:landmark-destination, or "
                             "type a locality such as position:12 or segment:13-9.")


def test_a_full_preset_starts_with_the_explanation(paper_map):
    session = Session(paper_map, PAPER_EXAMPLE)
    turn = session.start()
    assert session.state is State.QUESTION
    assert texts(turn)[3] == ("Explanation:\n"
                              "  1. The robot moves east in grid 12.\n"
                              "  2. The robot moves north in grid 13.\n"
                              "  3. The robot moves east in grid 8.\n"
                              "  4. The robot moves north in grid 9.\n"
                              "  5. The robot stops in grid 4.")
    assert route(session.plan) == SHORTEST_ROUTE


def test_a_bad_preset_is_a_preference_error(paper_map):
    with pytest.raises(Exception, match=r"unknown objective 'fastest'"):
        Session(paper_map, {"objective": "fastest"})


# -- questions ----------------------------------------------------------------------------------
def test_questions_by_number_and_typed_and_the_paper_answer():
    session = started()
    turn = say(session, "1")
    assert texts(turn)[0].startswith(
        "The robot moves east in grid 12, because it is part of the optimal robotic plan to "
        "achieve the shortest route, while taking a different action in grid 12 cannot "
        "guarantee the shortest route. Following the plan")
    assert texts(turn)[-1].startswith("Another question? Pick 1 to ")
    turn = say(session, "What does the robot do in grid 13?")
    assert not turn.rejected and session.state is State.QUESTION
    turn = say(session, "How fast is the robot?")
    assert turn.rejected and session.state is State.QUESTION
    turn = say(session, "99")
    assert turn.rejected.startswith("There is no question 99; reply with a number from 1 to")
    say(session, "")  # Enter: no more questions
    assert session.state is State.OFFER_UPDATE


# -- the three conflicts, with yes and with no --------------------------------------------------
def test_soft_conflict_yes_explains_the_same_plan_anew():
    session = started()
    turn = to_update(session, "locality=global")
    assert texts(turn)[-1] == ("You changed the locality from segment:landmark-destination to "
                               "global; the objective is still the shortest route, so the plan "
                               "stays the same. Do you want to view a different explanation of "
                               "the same plan? (yes/no)")
    plan = session.plan
    turn = say(session, "yes")
    assert session.plan is plan and len(session.plans) == 1
    assert texts(turn)[0].startswith("Explanation:\n  1. The robot moves east from grid 20 to "
                                     "grid 22.")
    assert texts(turn)[0].count("\n") == 7  # the header and seven sentences (runs told once)
    assert str(session.preference.locality) == "global"
    (record,) = session.updates
    assert (record.conflict.kind, record.confirmed, record.conflict.changed) == (
        ConflictKind.SOFT, True, ("locality",))


def test_soft_conflict_no_asks_for_a_revised_preference():
    session = started()
    to_update(session, "corpus=landmark")
    turn = say(session, "no")
    assert texts(turn)[0] == "Then please revise your update so that it says what you intended."
    assert session.state is State.UPDATE
    assert session.preference == Preference.parse(**PAPER_EXAMPLE)
    assert session.updates[0].confirmed is False


def test_hard_conflict_yes_replans_and_explains():
    session = started()
    turn = to_update(session, "objective=safest, locality=global")
    assert texts(turn)[-1] == ("You changed the objective from shortest to safest and the "
                               "locality from segment:landmark-destination to global, which "
                               "needs a new plan. Do you want to re-plan for the new objective? "
                               "(yes/no)")
    turn = say(session, "y")
    assert [route(plan) for plan in session.plans] == [SHORTEST_ROUTE, SAFEST_ROUTE]
    assert texts(turn)[0].startswith("I planned the safest route: 20 -> 21 -> 22")
    assert texts(turn)[1].endswith("6. The robot stops in grid 4.")
    assert session.updates[0].plan_index == 1
    answered = session.messages[session.updates[0].message_index]
    assert (answered.role, answered.text, answered.state) == (Role.USER, "y", State.CONFIRM)


def test_hard_conflict_no_keeps_the_plan_and_asks_again():
    session = started()
    to_update(session, "objective=safest")
    turn = say(session, "n")
    assert session.state is State.UPDATE and len(session.plans) == 1
    assert texts(turn)[-1].splitlines()[1] == "  1. objective: now shortest"


def test_no_conflict_yes_finalizes():
    session = started()
    turn = to_update(session, "done")
    assert texts(turn)[-1] == ("Your preference stays (shortest, segment:landmark-destination, "
                               "all, concrete). Have you finished updating? (yes/no)")
    turn = say(session, "yes")
    assert session.is_finalized and turn.prompt is None
    assert texts(turn) == ["The plan is final: the shortest route, 20 -> 21 -> 22 -> 17 -> 12 "
                           "-> 13 -> 8 -> 9 -> 4. The robot will now execute it."]
    assert session.updates[0].conflict.kind is ConflictKind.NONE
    with pytest.raises(SessionError, match="finalized"):
        session.reply("hello")


def test_no_conflict_no_needs_a_different_preference():
    session = started()
    to_update(session, "done")
    turn = say(session, "no")
    assert texts(turn)[0] == ("Then please give a preference that differs from your current "
                              "one in at least one element.")
    turn = say(session, "done")
    assert turn.rejected == ("That is still your current preference (shortest, "
                             "segment:landmark-destination, all, concrete); you said you had "
                             "not finished, so change at least one element.")
    turn = say(session, "specificity=critical")
    assert "different explanation of the same plan" in texts(turn)[-1]


def test_update_by_menu_element_then_value():
    session = started()
    say(session, "done", "yes", "2")  # locality
    assert session.state is State.UPDATE_VALUE
    turn = say(session, "global")
    assert texts(turn)[-1].splitlines()[2] == ("  2. locality: now global (was "
                                               "segment:landmark-destination)")
    turn = say(session, "done")
    assert "different explanation of the same plan" in texts(turn)[-1]


def test_update_replies_that_are_not_changes_are_rejected():
    session = started()
    turn = to_update(session, "speed=fast")
    assert turn.rejected == ("'speed=fast' is not a change; write element=value with an "
                             "element among objective, locality, specificity, corpus.")
    turn = say(session, "objective=fastest")
    assert turn.rejected.startswith("objective: unknown objective 'fastest'; did you mean "
                                    "'shortest'?")
    turn = say(session, "cancel")
    assert session.state is State.OFFER_UPDATE
    say(session, "no")
    assert session.is_finalized and session.updates == ()


def test_a_chain_of_updates():
    session = started()
    to_update(session, "locality=global")
    say(session, "yes")                      # soft, yes
    to_update(session, "objective=safest")
    say(session, "no")                       # hard, no
    say(session, "objective=safest", "yes")  # hard, yes
    to_update(session, "corpus=egocentric")
    say(session, "no")                       # soft, no
    say(session, "done", "no")               # none, no
    say(session, "specificity=critical", "yes")  # soft, yes
    say(session, "done", "yes", "done", "yes")   # none, yes: final
    assert [(record.conflict.kind.value, record.confirmed) for record in session.updates] == [
        ("soft", True), ("hard", False), ("hard", True), ("soft", False), ("none", False),
        ("soft", True), ("none", True)]
    assert session.is_finalized
    assert session.preference == Preference.parse("safest", "global", "critical", "concrete")
    assert route(session.plan) == SAFEST_ROUTE


def test_every_message_and_reply_is_recorded():
    session = started()
    say(session, "1", "done", "no")
    roles = [message.role for message in session.messages]
    user = [message.text for message in session.messages if message.role is Role.USER]
    assert user == ["1", "done", "no"]
    assert roles[0] is Role.SYSTEM and roles[-1] is Role.SYSTEM
    assert session.messages[-1].state is State.FINALIZED


# -- classification -------------------------------------------------------------------------------
def test_classification_follows_the_paper(paper_map):
    rho = Preference.parse("shortest", "position:landmark", "all", "concrete")
    assert classify_conflict(rho, rho, paper_map).kind is ConflictKind.NONE
    same_cell = rho.replace(locality="position:12")
    assert classify_conflict(rho, same_cell, paper_map).kind is ConflictKind.NONE
    soft = rho.replace(specificity="critical", corpus="egocentric")
    assert classify_conflict(rho, soft, paper_map).changed == ("specificity", "corpus")
    assert classify_conflict(rho, soft, paper_map).kind is ConflictKind.SOFT
    hard = rho.replace(objective="balanced", corpus="landmark")
    assert classify_conflict(rho, hard, paper_map).kind is ConflictKind.HARD


# -- plan-preference conflicts -------------------------------------------------------------------
def test_a_region_the_route_never_enters_suggests_regions_it_does():
    warehouse = load_map("warehouse")
    session = Session(warehouse, {"objective": "shortest", "locality": "region:highways",
                                  "specificity": "all", "corpus": "concrete"})
    session.start()
    turn = to_update(session, "locality=region:alleyways")
    assert texts(turn)[0] == (
        "This preference explains nothing about the plan: the shortest route never enters the "
        "region 'alleyways'. Nearest settings that do explain something: "
        "locality=region:highways (2 sentences); locality=region:packing_line (1 sentence); "
        "locality=global (2 sentences).")
    turn = say(session, "yes")  # shown anyway: the empty explanation is said, not hidden
    assert texts(turn)[0].startswith("This preference explains nothing about the plan")
    (clash,) = session.updates[0].plan_conflicts
    assert clash.kind is PlanConflictKind.EMPTY_EXPLANATION
    assert [suggestion.reply for suggestion in clash.suggestions] == [
        "locality=region:highways", "locality=region:packing_line", "locality=global"]


def test_a_position_off_the_route_suggests_the_nearest_route_cells(paper_map, shortest_plan):
    preference = Preference.parse("shortest", "position:15", grid_map=paper_map)
    (clash,) = plan_conflicts(shortest_plan, preference)
    assert clash.message == (
        "This preference explains nothing about the plan: grid 15 is not on the shortest route. "
        "Nearest settings that do explain something: locality=position:20 (1 sentence); "
        "locality=position:21 (1 sentence); locality=global (7 sentences).")


def test_a_segment_off_the_new_route_is_said_before_replanning(paper_map):
    session = started({"objective": "shortest", "locality": "segment:13-8",
                       "specificity": "all", "corpus": "concrete"})
    turn = to_update(session, "objective=safest")
    assert texts(turn)[0].startswith("This preference explains nothing about the plan: "
                                     "segment:13-8: cell 13 is not on the safest route")
    assert texts(turn)[0].endswith("Nearest settings that do explain something: "
                                   "locality=segment:12-3 (3 sentences); locality=global "
                                   "(6 sentences).")
    assert session.state is State.UPDATE  # not accepted: asked again, the suggestions first


def test_a_critical_only_position_that_is_not_critical(paper_map, shortest_plan):
    preference = Preference.parse("shortest", "position:13", "critical", grid_map=paper_map)
    (clash,) = plan_conflicts(shortest_plan, preference)
    assert clash.message.startswith("This preference explains nothing about the plan: grid 13 "
                                    "is not a critical state (start, landmark, destination).")
    assert [str(s) for s in clash.suggestions] == [
        "locality=position:12 (1 sentence)", "specificity=all (1 sentence)",
        "locality=global (3 sentences)"]


def test_a_hard_update_that_keeps_the_route_says_so():
    session = started()
    turn = to_update(session, "objective=balanced")
    assert texts(turn)[0] == (
        "Note: re-planning for the shortest and safest route gives the same route as the "
        "shortest route (20 -> 21 -> 22 -> 17 -> 12 -> 13 -> 8 -> 9 -> 4); only the actions "
        "after a slip differ (expected steps 10.61 -> 10.62, expected crowded entries "
        "1.54 -> 1.47).")
    assert "re-plan for the new objective" in texts(turn)[-1]


def test_no_plan_conflict_for_a_fitting_preference(paper_map):
    plan = solve(GridMDP(paper_map), Objective.SAFEST)
    preference = Preference.parse("safest", "global", "critical", "landmark")
    assert plan_conflicts(plan, preference) == ()


def test_an_empty_explanation_still_takes_typed_questions():
    session = started({"objective": "safest", "locality": "segment:13-8", "specificity": "all",
                       "corpus": "concrete"})
    assert session.prompt.render() == (
        "Do you have a question about the plan? Type it (e.g. 'What does the robot do in grid "
        "7?'), or press Enter (or type done) if you have none.")
    turn = say(session, "Why does the robot move west rather than take a different action in "
                        "grid 12?")
    assert texts(turn)[0].startswith("The robot moves west in grid 12, because it is part of "
                                     "the optimal robotic plan to achieve the safest route")
    assert session.state is State.QUESTION


# -- any replies at all: never a crash, every reply recorded, a valid prompt after each ----------
REPLIES = ["", "1", "2", "3", "4", "5", "6", "12", "yes", "no", "y", "n", "done", "cancel",
           "safest", "global", "critical", "landmark", "region:nowhere", "position:15",
           "segment:start-landmark", "objective=safest", "locality=position:15",
           "corpus=egocentric, specificity=critical", "speed=fast", "What does the robot do?",
           "What does the robot do in grid 12?", "What if grid 13 were blocked?", "hello"]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(replies=st.lists(st.sampled_from(REPLIES), max_size=40))
def test_any_replies_keep_the_session_consistent(paper_map, replies):
    session = Session(paper_map)
    session.start()
    given_replies = []
    for reply in replies:
        if session.is_finalized:
            break
        turn = session.reply(reply)
        given_replies.append(" ".join(reply.split()))
        assert (turn.prompt is None) == session.is_finalized
        if turn.prompt is not None:
            assert turn.messages[-1].text == turn.prompt.render()
        if turn.rejected:
            assert turn.messages[0].text == turn.rejected
    assert [m.text for m in session.messages if m.role is Role.USER] == given_replies
    assert all(record.conflict.kind in ConflictKind for record in session.updates)
    if session.preference is not None:
        assert session.plan.objective is session.preference.objective
