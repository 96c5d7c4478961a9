import json

import pytest
from navexplain.explanation import (
    Corpus,
    Preference,
    QuestionError,
    QuestionKind,
    answer,
    explain,
    questions,
)
from navexplain.explanation.answers import amount
from navexplain.explanation.corpus import base_form
from navexplain.explanation.phrases import phrase_book
from navexplain.planning import (
    MOVES,
    GridMDP,
    Objective,
    TransitionModel,
    bundled_map_names,
    load_map,
    parse_map,
    solve,
)

PAPER_ANSWER = ("The robot moves east in grid 12, because it is part of the optimal robotic plan "
                "to achieve the shortest route, while taking a different action in grid 12 "
                "cannot guarantee the shortest route.")


@pytest.mark.parametrize("question", [
    "Why does the robot move east rather than take a different action in grid 12?",
    "why does the robot move east rather than taking a different action in grid 12",
    "  WHY DOES THE ROBOT MOVE EAST RATHER THAN TAKE A DIFFERENT ACTION IN GRID 12 ?? ",
    "Why does the robot moves east rather than take a different action in grid 12?",
    "Why does the robot move east in grid 12?",
])
def test_paper_question_gets_the_paper_answer(shortest_plan, question):
    result = answer(question, shortest_plan, Preference())
    assert result.kind is QuestionKind.WHY
    assert result.text.startswith(PAPER_ANSWER + " ")


def test_answer_numbers_follow(shortest_plan):
    result = answer("Why does the robot move east rather than take a different action in "
                    "grid 12?", shortest_plan, Preference())
    assert result.text[len(PAPER_ANSWER) + 1:] == (
        "Following the plan from there takes 5.43 steps and 1.41 crowded entries on average "
        "to reach the destination. Instead, moving north would bump into an obstacle and take "
        "6.48 steps (1.05 more) and 1.41 crowded entries (slightly fewer); moving south would "
        "take "
        "7.42 steps (1.99 more) and 1.46 crowded entries (0.05 more); moving west would take "
        "7.37 steps (1.94 more) and 1.35 crowded entries (0.06 fewer). Every other action "
        "still reaches the destination, but at a higher expected cost for the shortest route "
        "(counting steps) than the plan's 5.43.")


@pytest.mark.parametrize("objective", list(Objective))
def test_answer_numbers_are_the_q_values(paper_mdp, objective):
    plan = solve(paper_mdp, objective)
    route_cells = list(explain(plan, Preference(objective)).states)[:-1]
    for cell in route_cells:
        result = answer(f"why does the robot {plan.action(cell).word} rather than take a "
                        f"different action in grid {cell}", plan, Preference(objective))
        (state,) = result.details["states"]
        assert state["cell"] == cell
        assert state["expected_cost"] == pytest.approx(plan.values[cell], abs=1e-9)
        for alternative in state["alternatives"]:
            column = MOVES.index(next(a for a in MOVES if a.word == alternative["action"]))
            assert alternative["expected_cost"] == pytest.approx(
                plan.q_values[cell, column], abs=1e-9)
            assert alternative["expected_cost"] == pytest.approx(
                alternative["expected_steps"]
                + plan.crowd_weight * alternative["expected_crowded"], abs=1e-9)
            assert alternative["expected_cost"] >= state["expected_cost"] - 1e-9
            assert alternative["can_reach"] is True
        json.dumps(result.details, allow_nan=False)


def test_start_numbers_are_the_reference_statistics(shortest_plan):
    result = answer("Why does the robot move east rather than take a different action in grid "
                    "20?", shortest_plan, Preference())
    (state,) = result.details["states"]
    assert state["expected_steps"] == pytest.approx(10.613, abs=1e-3)
    assert state["expected_crowded"] == pytest.approx(1.540, abs=1e-3)


def test_question_in_every_corpus_wording(shortest_plan):
    landmark = answer("Why does the robot move into the crowded passage rather than take a "
                      "different action in the landmark?", shortest_plan,
                      Preference(corpus=Corpus.LANDMARK))
    assert landmark.text.startswith(
        "The robot moves into the crowded passage in the landmark, because it is part of the "
        "optimal robotic plan to achieve the shortest route, while taking a different action "
        "in the landmark cannot guarantee the shortest route. ")
    egocentric = answer("Why does the robot turn right rather than take a different action in "
                        "grid 12?", shortest_plan, Preference(corpus=Corpus.EGOCENTRIC))
    assert egocentric.text.startswith("The robot turns right in grid 12, because")
    assert "going straight would bump into an obstacle" in egocentric.text
    # worded in one corpus, answered in another
    mixed = answer("why does the robot turn right rather than take a different action in the "
                   "landmark", shortest_plan, Preference())
    assert mixed.text.startswith(PAPER_ANSWER)


def test_ambiguous_landmark_wording_answers_each_state(shortest_plan):
    # "towards the landmark" (asked "on the way to the landmark") names grids 21 and 22;
    # "move along the corridor", the plain wording, names the move in both.
    result = answer("Why does the robot move along the corridor rather than take a different "
                    "action on the way to the landmark?", shortest_plan,
                    Preference(corpus=Corpus.LANDMARK))
    assert [s["cell"] for s in result.details["states"]] == [21, 22]
    assert result.text.startswith(
        "The robot keeps to the corridor towards the landmark, because it is part of the "
        "optimal robotic plan to achieve the shortest route, while taking a different action "
        "on the way to the landmark cannot guarantee the shortest route. The robot turns to "
        "follow the corridor towards the landmark, because")
    assert "In grid 21, following the plan" in result.text
    assert "In grid 22, following the plan" in result.text


def test_why_about_an_action_the_robot_does_not_take(shortest_plan):
    result = answer("Why does the robot move north rather than take a different action in "
                    "grid 12?", shortest_plan, Preference())
    assert result.text.startswith("The robot does not move north in grid 12; it moves east "
                                  "there. " + PAPER_ANSWER)


def test_why_not(shortest_plan):
    result = answer("Why does the robot move east rather than north in grid 12?",
                    shortest_plan, Preference())
    assert result.kind is QuestionKind.WHY_NOT
    assert result.text == (
        "The robot moves east in grid 12 rather than moving north, because moving north would "
        "bump into an obstacle and take 6.48 steps and 1.41 crowded entries on average to "
        "reach the destination, against 5.43 steps and 1.41 crowded entries for moving east: "
        "an expected cost of 6.48 instead of 5.43 for the shortest route (counting steps).")
    assert result.details["foils"] == ["north"]


def test_why_not_safest_counts_crowds(safest_plan):
    result = answer("Why does the robot move west rather than east in grid 12?", safest_plan,
                    Preference(Objective.SAFEST))
    assert "counting each crowded entry as 100 extra steps" in result.text
    alternative = {a["action"]: a for a in result.details["alternatives"]}["east"]
    assert alternative["expected_steps"] < result.details["expected_steps"]
    assert alternative["expected_cost"] > result.details["expected_cost"]


def test_what(shortest_plan):
    on_route = answer("What does the robot do in grid 13?", shortest_plan, Preference())
    assert on_route.kind is QuestionKind.WHAT
    assert on_route.text == ("The robot moves north in grid 13. It is on the nominal route, 5 "
                             "steps from the start. From there the plan takes 4.03 steps and "
                             "0.41 crowded entries on average to reach the destination.")
    off_route = answer("what does the robot do in grid 15", shortest_plan,
                       Preference(corpus=Corpus.LANDMARK))
    assert off_route.text.startswith("The robot moves to the start from just north of it. It "
                                     "is off the nominal route: the robot gets there only by "
                                     "slipping.")
    obstacle = answer("What does the robot do in grid 7?", shortest_plan, Preference())
    assert obstacle.text == "Grid 7 is an obstacle: the robot never stands there."
    named = answer("What does the robot do at the landmark?", shortest_plan, Preference())
    assert named.text.startswith("The robot moves east in grid 12.")


def test_when(shortest_plan):
    result = answer("When does the robot move north?", shortest_plan, Preference())
    assert result.kind is QuestionKind.WHEN
    assert result.text == "The robot moves north in grids 22, 17, 13 and 9."
    assert result.details["cells"] == [22, 17, 13, 9]
    turning = answer("When does the robot turn left?", shortest_plan,
                     Preference(corpus=Corpus.EGOCENTRIC))
    assert turning.text == "The robot turns left in grids 22, 13 and 9."
    landmark = answer("When does the robot turn to follow the corridor?", shortest_plan,
                      Preference(corpus=Corpus.LANDMARK))
    assert landmark.text == ("The robot turns to follow the corridor towards the landmark and "
                             "two steps from the destination.")
    never = answer("When does the robot move west?", shortest_plan, Preference())
    assert never.text == "The robot never moves west on its nominal route."


def test_what_if_blocked(shortest_plan, safest_plan):
    result = answer("What if grid 13 were blocked?", shortest_plan, Preference())
    assert result.kind is QuestionKind.WHAT_IF_BLOCKED
    assert result.text == (
        "If grid 13 were blocked, the robot would no longer pass through grids 13, 8 and 9, "
        "and would go through grids 11, 6, 1, 2 and 3 instead: 10 steps instead of 8. On "
        "average it would take 13.74 steps instead of 10.61, and 0.16 crowded entries instead "
        "of 1.54.")
    assert result.details["new_route"] == [20, 21, 22, 17, 12, 11, 6, 1, 2, 3, 4]
    same = answer("What if grid 18 were blocked?", safest_plan, Preference(Objective.SAFEST))
    assert same.text.startswith("If grid 18 were blocked, the route would stay the same (10 "
                                "steps), and on average it would take")
    office = load_map("office")
    office_plan = solve(GridMDP(office), Objective.SAFEST)
    named = answer("what if the coffee bar were blocked", office_plan,
                   Preference(Objective.SAFEST, corpus=Corpus.LANDMARK))
    assert named.text == ("If the coffee bar (grid 40) were blocked, the route would stay the "
                          "same (16 steps), and on average it would still take about 21.43 "
                          "steps and 0.08 crowded entries, as the robot could no longer slip "
                          "into grid 40.")
    cut = answer("What if grid 21 were blocked?", shortest_plan, Preference())
    assert cut.text == ("If grid 21 were blocked, the robot could not reach the destination "
                        "from the start: the obstacles would cut it off.")
    assert cut.details["reachable"] is False
    start = answer("what if the start were blocked", shortest_plan, Preference())
    assert start.text == "Grid 20 is the start; it cannot be blocked."


@pytest.mark.parametrize(("question", "message"), [
    ("How are you?", r"understood a how-question; missing one the robot can answer .*; e\.g\. "
                     r"'How long will it take\?'"),
    ("Why does the robot fly rather than take a different action in grid 12?",
     r"missing an action of the robot \('fly' is none\)"),
    ("Why does the robot move east rather than take a different action in the kitchen?",
     r"missing a place called 'in the kitchen'"),
    ("When does the robot dance?", r"missing an action of the robot \('dance' is none\)"),
    ("What if the corridor were blocked?", r"'the corridor' names \d+ states; missing one "
                                           r"state; e\.g\. 'What if grid \d+ were blocked\?'"),
    ("What does the robot do in grid 99?", r"grid 99 is not on the map \(cells 0 to 24\)"),
    ("Why does the robot move east rather than east in grid 12?",
     r"missing an alternative \('east' is what the robot does there\)"),
])
def test_questions_that_cannot_be_answered(shortest_plan, question, message):
    with pytest.raises(QuestionError, match=message):
        answer(question, shortest_plan, Preference())


def test_questions_lists_each_kind_once(shortest_plan):
    preference = Preference.parse(locality="segment:landmark-destination")
    listed = questions(shortest_plan, preference)
    assert listed == [
        "Why does the robot move east rather than take a different action in grid 12?",
        "Why does the robot move east rather than west in grid 12?",
        "Why does the robot go through grid 13?",
        "Where does the robot go after grid 20?",
        "What if grid 9 were blocked?",
        "How long will it take?",
        "How likely is the robot to arrive within 10 steps?",
        "How many crowded cells does the robot enter?",
        "When does the robot move east?",
    ]
    kinds = [answer(question, shortest_plan, preference).kind for question in listed]
    assert len(set(kinds)) == len(kinds)  # one example per kind


_CASES = [(name, objective, corpus) for name in bundled_map_names()
          for objective in (Objective.SHORTEST, Objective.SAFEST) for corpus in Corpus]


@pytest.mark.parametrize(("name", "objective", "corpus"), _CASES,
                         ids=[f"{n}-{o.value}-{c.value}" for n, o, c in _CASES])
def test_every_listed_question_is_answered(name, objective, corpus):
    plan = solve(GridMDP(load_map(name)), objective)
    preference = Preference(objective, corpus=corpus)
    sentences = explain(plan, preference, verbatim=True).sentences
    listed = questions(plan, preference)
    book = phrase_book(plan)
    for sentence in sentences:
        question = (f"Why does the robot {base_form(sentence.action_words)} rather than take a "
                    f"different action {book.question_place(sentence.state, corpus)}?")
        result = answer(question, plan, preference)
        assert result.kind is QuestionKind.WHY
        assert f"The robot {sentence.action_words} {sentence.place_words}, because it is part " \
            "of the optimal robotic plan" in result.text
        assert sentence.state in [s["cell"] for s in result.details["states"]]
    others = [question for question in listed if "take a different action" not in question]
    assert len(others) >= 5
    for question in others:
        result = answer(question, plan, preference)
        assert result.kind is not QuestionKind.WHY
        assert result.text and "None" not in result.text
        json.dumps(result.details, allow_nan=False)


def test_what_if_a_cell_the_plan_never_reaches(paper_map):
    certain = solve(GridMDP(paper_map, TransitionModel(success_probability=1.0)),
                    Objective.SHORTEST)
    result = answer("What if grid 15 were blocked?", certain, Preference())
    assert result.text == ("If grid 15 were blocked, nothing would change: the plan never "
                           "takes the robot there, not even by slipping.")


def test_listed_questions_read_naturally_in_every_corpus():
    plan = solve(GridMDP(load_map("office")), Objective.SAFEST)
    landmark = questions(plan, Preference(Objective.SAFEST, corpus=Corpus.LANDMARK))
    assert landmark[:2] == [
        "Why does the robot turn to follow the highway rather than take a different action on "
        "the way to the north-east stairwell?",
        "Why does the robot turn to follow the highway rather than turn back along the highway "
        "on the way to the north-east stairwell?"]
    assert "When does the robot turn to follow the highway?" in landmark
    assert not any(f"different action {word} " in question for question in landmark
                   for word in ("towards", "from", "past"))
    egocentric = questions(plan, Preference(Objective.SAFEST, corpus=Corpus.EGOCENTRIC))
    assert egocentric[0] == ("Why does the robot turn left rather than take a different "
                             "action in grid 80?")
    assert "Why does the robot turn left rather than turn around in grid 80?" in egocentric
    assert "When does the robot turn left?" in egocentric
    assert not any("from grid" in question for question in egocentric)
    concrete = questions(plan, Preference(Objective.SAFEST))
    assert "Why does the robot move north rather than west in grid 80?" in concrete
    assert "Why does the robot take the long way?" in concrete  # the safest is not shortest
    assert answer("When does the robot move north?", plan, Preference()).text == (
        "The robot moves north in grids 80, 71, 62, 53, 44, 35, 26 and 17.")


def test_numbers_are_worded_whole_or_to_two_decimals():
    assert [amount(1.0, "step"), amount(4.0 + 1e-9, "step"), amount(1.004, "step"),
            amount(0.0, "crowded entry", "crowded entries"),
            amount(0.003, "crowded entry", "crowded entries")] == [
        "1 step", "4 steps", "1.00 steps", "no crowded entries", "almost no crowded entries"]
    # Next to the office's boardroom no slip can lead into a crowd: "no crowded entries",
    # not "0.00"; a near tie is "slightly more", not "0.00 more" nor "the same".
    plan = solve(GridMDP(load_map("office")), Objective.SAFEST)
    text = answer("Why does the robot move west rather than take a different action in "
                  "grid 5?", plan, Preference(Objective.SAFEST)).text
    assert ("Following the plan from there takes 1.33 steps and no crowded entries on "
            "average to reach the destination.") in text
    assert "0.00" not in text
    tie = answer("Why does the robot move east rather than take a different action in grid "
                 "76?", plan, Preference(Objective.SAFEST)).text
    assert ("moving west would take 21.43 steps (slightly more) and 0.08 crowded entries "
            "(slightly more)") in tie


def test_what_if_without_crowds_says_no_crowded_entries():
    ring = parse_map('name = "ring"\nlayout = """\nS . .\n. # .\n. . D\n"""\n', "ring.toml")
    plan = solve(GridMDP(ring), Objective.SHORTEST)
    assert answer("What if grid 7 were blocked?", plan, Preference()).text == (
        "If grid 7 were blocked, the robot would no longer pass through grids 3, 6 and 7, and "
        "would go through grids 1, 2 and 5 instead: still 4 steps. On average it would take "
        "5.33 steps instead of 5.17, and still no crowded entries.")
    # the two ways round tie at the start: said so, with the tie rule
    tie = answer("Why does the robot move south rather than take a different action in grid "
                 "0?", plan, Preference()).text
    assert ("moving east would take the same 5.17 steps and no crowded entries; moving west "
            "would bump into the wall") in tie
    assert tie.endswith("Moving east would cost the same (counting steps); the plan takes the "
                        "first of tied moves in the order north, south, east, west.")


def test_a_straight_route_asks_about_going_straight():
    plan = solve(GridMDP(load_map("office")), Objective.SHORTEST)
    listed = questions(plan, Preference(corpus=Corpus.EGOCENTRIC))
    assert listed[1] == "Why does the robot go straight rather than turn around in grid 67?"
    assert listed[-1] == "When does the robot go straight?"
    assert answer(listed[-1], plan, Preference(corpus=Corpus.EGOCENTRIC)).text == (
        "The robot goes straight in grids 67, 58, 49, 40, 31, 22 and 13.")


def test_landmark_questions_on_the_paper_map(shortest_plan):
    preference = Preference(corpus=Corpus.LANDMARK)
    listed = questions(shortest_plan, preference)
    assert listed[1] == ("Why does the robot turn to follow the corridor rather than keep to the "
                         "corridor on the way to the landmark?")
    assert listed[-1] == "When does the robot turn to follow the corridor?"
    why_not = answer(listed[1], shortest_plan, preference)
    assert why_not.details["cell"] == 22
    assert why_not.text.startswith("The robot turns to follow the corridor towards the landmark "
                                   "rather than keeping to the corridor, because keeping to the "
                                   "corridor would take 8.12 steps")
    off_route = answer("What does the robot do just north of the start?", shortest_plan,
                       preference)
    assert off_route.details["states"][0]["cell"] == 15
