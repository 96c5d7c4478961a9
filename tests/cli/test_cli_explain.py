import json
import subprocess
import sys

import pytest


def navexplain(*arguments):
    return subprocess.run([sys.executable, "-m", "navexplain", *arguments], capture_output=True,
                          text=True, timeout=60, check=False)


def test_explain_paper_first_example():
    result = navexplain("explain", "paper", "--locality", "segment:landmark-destination")
    assert result.returncode == 0, result.stderr
    assert result.stdout == ("1. The robot moves east in grid 12.\n"
                             "2. The robot moves north in grid 13.\n"
                             "3. The robot moves east in grid 8.\n"
                             "4. The robot moves north in grid 9.\n"
                             "5. The robot stops in grid 4.\n")


def test_explain_json_has_the_plan_and_the_sentences():
    result = navexplain("explain", "paper", "--objective", "safest", "--specificity",
                        "critical", "--corpus", "landmark", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["sentences"] == ["The robot moves along the corridor in the start.",
                                     "The robot moves along the corridor in the landmark.",
                                     "The robot stops in the destination."]
    assert document["preference"] == {"objective": "safest", "locality": "global",
                                      "specificity": "critical", "corpus": "landmark"}
    assert [step["cell"] for step in document["route"]] == [20, 21, 22, 17, 12, 11, 6, 1, 2,
                                                             3, 4]
    assert document["route"][-1]["action"] == "stop"
    assert document["expected_steps"] == pytest.approx(13.492, abs=1e-3)
    assert document["expected_crowded"] == pytest.approx(0.161, abs=1e-3)


def test_explain_contingency_and_basic():
    contingency = navexplain("explain", "paper", "--coverage", "contingency", "--json")
    sentences = json.loads(contingency.stdout)["sentences"]
    assert "(off route) The robot moves south in grid 15." in sentences
    basic = navexplain("explain", "paper", "--basic")
    assert basic.stdout == ("The robot moves east twice, north twice, east, north, east and "
                            "north, and stops at the destination in grid 4.\n")


def test_explain_empty_region_says_so():
    result = navexplain("explain", "office", "--objective", "safest", "--locality",
                        "region:atrium")
    assert result.returncode == 0
    assert result.stdout.startswith("Nothing to explain: no state of the safest plan's route "
                                     "matches locality region:atrium")


def test_ask_paper_question():
    result = navexplain("ask", "paper", "Why does the robot move east rather than take a "
                                        "different action in grid 12?")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(
        "The robot moves east in grid 12, because it is part of the optimal robotic plan to "
        "achieve the shortest route, while taking a different action in grid 12 cannot "
        "guarantee the shortest route. Following the plan")


def test_ask_json():
    result = navexplain("ask", "paper", "--json", "What if grid 13 were blocked?")
    document = json.loads(result.stdout)
    assert document["kind"] == "what_if_blocked"
    assert document["answer"].startswith("If grid 13 were blocked, the robot would no longer")
    assert document["details"]["new_route"] == [20, 21, 22, 17, 12, 11, 6, 1, 2, 3, 4]


def test_ask_json_has_the_answers_structure():
    result = navexplain("ask", "station", "--json",
                        "Why does the robot move east rather than north in grid 54?")
    document = json.loads(result.stdout)
    assert document["kind"] == "why_not"
    assert document["tie"] is True  # 9.60 either way: a tie, not a reason
    assert document["fact"] == "moves east in grid 54" and document["foil"] == "north"
    assert abs(document["fact_cost"] - document["foil_cost"]) < 0.005
    assert document["answer"].startswith("The robot moves east in grid 54 rather than moving ")


def test_explain_verbatim_is_one_sentence_per_state():
    told = navexplain("explain", "paper", "--json")
    verbatim = navexplain("explain", "paper", "--verbatim", "--json")
    runs, states = (json.loads(result.stdout) for result in (told, verbatim))
    assert verbatim.returncode == 0 and states["verbatim"] is True
    assert [cell for run in runs["sentence_states"] for cell in run] == [
        cell for run in states["sentence_states"] for cell in run] == [
        20, 21, 22, 17, 12, 13, 8, 9, 4]
    assert len(states["sentences"]) == 9 > len(runs["sentences"]) == 7
    assert states["sentences"][0] == "The robot moves east in grid 20."
    assert runs["sentences"][0] == "The robot moves east from grid 20 to grid 22."


@pytest.mark.parametrize(("arguments", "message"), [
    (("explain", "paper", "--locality", "region:highways"),
     "navexplain: error: --locality: unknown region 'highways'; this map has no regions"),
    (("explain", "office", "--locality", "region:highway"),
     "navexplain: error: --locality: unknown region 'highway'; this map has: highways, "
     "alleyways, atrium"),
    (("explain", "paper", "--objective", "safest", "--locality", "segment:13-destination"),
     "navexplain: error: segment:13-destination: cell 13 is not on the safest route;"),
    (("ask", "paper", "How are you?"),
     "navexplain: error: cannot answer 'How are you?': understood a how-question; missing"),
    (("ask", "paper", "What does the robot do in grid 99?"),
     "navexplain: error: grid 99 is not on the map (cells 0 to 24)"),
])
def test_bad_input_is_one_line_and_exit_2(arguments, message):
    result = navexplain(*arguments)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.startswith(message)
    assert result.stderr.count("\n") == 1
