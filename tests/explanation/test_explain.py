import itertools
import re

import pytest
from navexplain.explanation import (
    Corpus,
    Coverage,
    Preference,
    PreferenceError,
    Specificity,
    basic_explanation,
    explain,
    find_states,
)
from navexplain.planning import (
    GridMDP,
    Objective,
    bundled_map_names,
    load_map,
    nominal_route,
    solve,
)

PAPER_SEGMENT = [
    "The robot moves east in grid 12.",
    "The robot moves north in grid 13.",
    "The robot moves east in grid 8.",
    "The robot moves north in grid 9.",
    "The robot stops in grid 4.",
]
PAPER_CRITICAL = [
    "The robot moves along the corridor in the start.",
    "The robot moves along the corridor in the landmark.",
    "The robot stops in the destination.",
]


def test_paper_first_example(shortest_plan, paper_map):
    preference = Preference.parse("shortest", "segment:landmark-destination", "all", "concrete",
                                  grid_map=paper_map)
    assert explain(shortest_plan, preference).texts() == PAPER_SEGMENT


def test_paper_second_example(safest_plan, paper_map):
    preference = Preference.parse("safest", "global", "critical", "landmark", grid_map=paper_map)
    assert explain(safest_plan, preference).texts() == PAPER_CRITICAL


def test_sentences_are_data_worded_by_every_corpus(shortest_plan):
    segment = "segment:landmark-destination"
    by_corpus = {corpus: explain(shortest_plan, Preference.parse(locality=segment,
                                                                 corpus=corpus.value))
                 for corpus in Corpus}
    states = {tuple(s.state for s in e.sentences) for e in by_corpus.values()}
    assert states == {(12, 13, 8, 9, 4)}
    assert by_corpus[Corpus.EGOCENTRIC].texts() == [
        # the segment starts mid-route: the heading the reader was not told comes first
        "Heading north after turning left in grid 22, the robot turns right in grid 12.",
        "The robot turns left in grid 13.",
        "The robot turns right in grid 8.",
        "The robot turns left in grid 9.",
        "The robot stops in grid 4.",
    ]
    assert by_corpus[Corpus.LANDMARK].texts() == [
        "The robot moves into the crowded passage in the landmark.",
        "The robot turns out of the crowded passage towards the destination.",
        "The robot turns to follow the corridor two steps from the destination.",
        "The robot moves to the destination from the corridor.",
        "The robot stops in the destination.",
    ]
    first = by_corpus[Corpus.LANDMARK].sentences[0]
    assert (first.state, first.action.word, first.heading.word, first.off_route) == (
        12, "east", "north", False)


def test_egocentric_sets_off_from_the_start(shortest_plan):
    texts = explain(shortest_plan, Preference(corpus=Corpus.EGOCENTRIC)).texts()
    assert texts[:2] == ["The robot sets off east from grid 20 to grid 22.",
                         "The robot turns left in grid 22."]
    verbatim = explain(shortest_plan, Preference(corpus=Corpus.EGOCENTRIC), verbatim=True)
    assert verbatim.texts()[:3] == ["The robot sets off east from grid 20.",
                                    "The robot goes straight in grid 21.",
                                    "The robot turns left in grid 22."]


_CASES = [(name, objective, corpus) for name in bundled_map_names() for objective in Objective
          for corpus in Corpus]
_DOUBLED = re.compile(r"\b(\w+) \1\b", re.IGNORECASE)
_SENTENCE = re.compile(r"^(?:The|Heading [a-z]+(?: after turning [a-z]+ in grid [0-9]+)?, the) "
                       r"robot [a-z' -]+ "
                       r"(in|at|from|on|near|next to|towards|past|[a-z]+ steps (?:short of|from)"
                       r"|for [a-z-]+ cells(?: towards|, to)) "
                       r"[a-z0-9' -]+(?:, past [a-z0-9' -]+)?"
                       r"(?:, through the crowded [a-z0-9' ,-]+)?\.$")


@pytest.fixture(scope="module")
def plans():
    cache = {}

    def plan(name, objective):
        if (name, objective) not in cache:
            cache[name, objective] = solve(GridMDP(load_map(name)), objective)
        return cache[name, objective]
    return plan


@pytest.mark.parametrize(("name", "objective", "corpus"), _CASES,
                         ids=[f"{n}-{o.value}-{c.value}" for n, o, c in _CASES])
def test_every_route_state_in_order_in_good_form(plans, name, objective, corpus):
    plan = plans(name, objective)
    verbatim = explain(plan, Preference(objective, corpus=corpus), verbatim=True)
    route = nominal_route(plan.mdp, plan.policy)
    assert [s.state for s in verbatim.sentences] == [step.cell for step in route]
    assert [s.action for s in verbatim.sentences] == [step.action for step in route]
    explanation = explain(plan, Preference(objective, corpus=corpus))
    assert explanation.states == verbatim.states
    texts = explanation.texts()
    assert texts[-1].startswith("The robot stops ")
    for text in texts:
        assert "None" not in text
        assert not _DOUBLED.search(text), text
        assert _SENTENCE.match(text), text
    if corpus is not Corpus.LANDMARK:  # a run never hides a crowded cell it goes through
        for sentence in explanation.sentences:
            crowded = [cell for cell in sentence.states if plan.mdp.crowded[cell]]
            clause = sentence.text.partition(", through the crowded ")[2]
            if len(sentence.states) == 1 or not crowded:
                assert not clause, sentence.text
            else:
                named = [int(number) for number in re.findall(r"grid (\d+)", clause)]
                assert named[0] == crowded[0] and named[-1] == crowded[-1], sentence.text
    if corpus is Corpus.LANDMARK:  # high level: no cell ids, no sentence said twice in a row
        assert not any(re.search(r"\d", text) for text in texts), texts
        assert all(a != b for a, b in itertools.pairwise(texts)), texts


@pytest.mark.parametrize("name", bundled_map_names())
def test_contingency_explains_every_reachable_state_once(plans, name):
    plan = plans(name, Objective.SHORTEST)
    explanation = explain(plan, Preference(), Coverage.CONTINGENCY)
    states = list(explanation.states)
    assert len(states) == len(set(states))
    route = [step.cell for step in nominal_route(plan.mdp, plan.policy)]
    assert states[:len(route)] == route
    # closed under the policy's transitions: every successor of an explained state is explained
    for state in states:
        action = plan.action(state)
        assert set(plan.mdp.successor_distribution(state, action)) <= set(states)
    for sentence in explanation.sentences:
        if sentence.state in route:
            continue
        assert sentence.off_route and sentence.text.startswith("(off route) The robot ")


def test_contingency_off_route_sentence(shortest_plan):
    texts = explain(shortest_plan, Preference(), Coverage.CONTINGENCY, verbatim=True).texts()
    assert texts[9] == "(off route) The robot moves south in grid 15."
    assert "(off route) The robot moves south in grid 15." in explain(
        shortest_plan, Preference(), Coverage.CONTINGENCY).texts()
    landmark = explain(shortest_plan, Preference(corpus=Corpus.LANDMARK),
                       Coverage.CONTINGENCY).texts()
    # off-route sentences name where the cell lies from the nearest place: none read alike
    assert ("(off route) The robot turns into the crowded passage two cells south and one "
            "east of the landmark.") in landmark
    assert "(off route) The robot moves to the start from just north of it." in landmark
    off_route = [text for text in landmark if text.startswith("(off route)")]
    assert len(off_route) == len(set(off_route)) > 5


@pytest.mark.parametrize(("locality", "specificity", "states"), [
    ("global", "all", [20, 21, 22, 17, 12, 13, 8, 9, 4]),
    ("global", "critical", [20, 12, 4]),
    ("segment:start-landmark", "all", [20, 21, 22, 17, 12]),
    ("segment:22-13", "all", [22, 17, 12, 13]),
    ("segment:landmark-landmark", "all", [12]),
    ("segment:22-13", "critical", [12]),
    ("position:13", "all", [13]),
    ("position:the landmark", "all", [12]),
    ("position:13", "critical", []),
    ("position:15", "all", []),  # off the nominal route
])
def test_localities_and_specificities(shortest_plan, locality, specificity, states):
    preference = Preference.parse(locality=locality, specificity=specificity)
    explanation = explain(shortest_plan, preference)
    assert list(explanation.states) == states
    assert explanation.is_empty is (not states)


def test_regions():
    office = load_map("office")
    plan = solve(GridMDP(office), Objective.SAFEST)
    preference = Preference.parse("safest", "region:highways", grid_map=office)
    states = list(explain(plan, preference).states)
    route = [step.cell for step in nominal_route(plan.mdp, plan.policy)]
    assert states == [cell for cell in route if cell in office.regions["highways"]]
    assert states[:3] == [76, 77, 78]
    atrium = Preference.parse("safest", "region:atrium", grid_map=office)
    assert explain(plan, atrium).is_empty  # the safe route never enters the atrium


def test_find_states_is_the_paper_findstates(shortest_plan):
    critical = Preference(specificity=Specificity.CRITICAL)
    assert find_states(shortest_plan, critical) == {20, 12, 4}
    assert find_states(shortest_plan, Preference(), [20, 15]) == {20, 15}


def test_segment_not_on_route_suggests_existing_segments(safest_plan):
    with pytest.raises(PreferenceError, match=(
            r"^segment:13-destination: cell 13 is not on the safest route; segments that "
            r"exist: segment:start-landmark, segment:start-destination, "
            r"segment:landmark-destination \(or any two cells of the route in order: "
            r"20 21 22 17 12 11 6 1 2 3 4\)$")):
        explain(safest_plan, Preference.parse("safest", "segment:13-destination"))


def test_segment_backwards_suggests_the_other_way(shortest_plan):
    with pytest.raises(PreferenceError, match=(
            r"segment:destination-landmark: the route passes the landmark \(cell 12\) before "
            r"the destination \(cell 4\); did you mean segment:landmark-destination\?")):
        explain(shortest_plan, Preference.parse(locality="segment:destination-landmark"))


def test_basic_explanation(shortest_plan, safest_plan):
    assert basic_explanation(shortest_plan) == (
        "The robot moves east twice, north twice, east, north, east and north, and stops at "
        "the destination in grid 4.")
    assert basic_explanation(safest_plan) == (
        "The robot moves east twice, north twice, west, north twice and east three times, and "
        "stops at the destination in grid 4.")


def test_basic_explanation_of_a_straight_route():
    plan = solve(GridMDP(load_map("office")), Objective.SHORTEST)
    assert basic_explanation(plan) == ("The robot moves north eight times and stops at the "
                                       "destination in grid 4.")


def test_named_places_take_the_right_preposition():
    warehouse = load_map("warehouse")
    plan = solve(GridMDP(warehouse), Objective.BALANCED)
    texts = explain(plan, Preference(Objective.BALANCED, corpus=Corpus.LANDMARK,
                                     specificity=Specificity.ALL)).texts()
    assert texts[0] == "The robot moves along the highway at the loading dock."
    assert "The robot steps out of the crowd into the alleyway at the pallet scale." in texts
    assert texts[-1] == "The robot stops in the shipping office."


def test_landmark_corpus_reads_a_long_route_as_progress():
    # Regions name the areas, turns are marked, and a long straight leg is told once with
    # its extent (verbatim: counts down to the next named place).
    plan = solve(GridMDP(load_map("office")), Objective.SAFEST)
    preference = Preference(Objective.SAFEST, corpus=Corpus.LANDMARK)
    assert explain(plan, preference).texts() == [
        "The robot moves along the highway in the lobby.",
        "The robot keeps to the highway for three cells towards the north-east stairwell.",
        "The robot turns to follow the highway towards the north-east stairwell.",
        "The robot keeps to the highway for seven cells, to the north-east stairwell.",
        "The robot moves along the highway in the north-east stairwell.",
        "The robot keeps to the highway for three cells, to the boardroom.",
        "The robot stops in the boardroom.",
    ]
    texts = explain(plan, preference, verbatim=True).texts()  # one sentence per state
    assert texts == [
        "The robot moves along the highway in the lobby.",
        "The robot keeps to the highway towards the north-east stairwell.",
        "The robot keeps to the highway ten steps from the north-east stairwell.",
        "The robot keeps to the highway nine steps from the north-east stairwell.",
        "The robot turns to follow the highway towards the north-east stairwell.",
        "The robot keeps to the highway seven steps from the north-east stairwell.",
        "The robot keeps to the highway six steps from the north-east stairwell.",
        "The robot keeps to the highway five steps from the north-east stairwell.",
        "The robot keeps to the highway four steps from the north-east stairwell.",
        "The robot keeps to the highway three steps from the north-east stairwell.",
        "The robot keeps to the highway two steps from the north-east stairwell.",
        "The robot moves to the north-east stairwell from the highway.",
        "The robot moves along the highway in the north-east stairwell.",
        "The robot keeps to the highway towards the boardroom.",
        "The robot keeps to the highway two steps from the boardroom.",
        "The robot moves to the boardroom from the highway.",
        "The robot stops in the boardroom.",
    ]


def test_landmark_corpus_turns_into_regions_and_crowds():
    plan = solve(GridMDP(load_map("office")), Objective.BALANCED)
    texts = explain(plan, Preference(Objective.BALANCED, corpus=Corpus.LANDMARK)).texts()
    assert texts[1:4] == ["The robot keeps to the highway towards the water cooler.",
                          "The robot turns into the alleyway towards the water cooler.",
                          "The robot keeps to the alleyway for three cells, to the water "
                          "cooler."]
    assert "The robot steps out of the crowd into the alleyway at the water cooler." in texts
    shortest = solve(GridMDP(load_map("office")), Objective.SHORTEST)
    assert explain(shortest, Preference(corpus=Corpus.LANDMARK)).texts()[:2] == [
        "The robot moves into the crowded atrium in the lobby.",
        "The robot goes through the crowded atrium for three cells, to the coffee bar."]


def test_a_region_named_like_a_place_is_not_an_area():
    # The hospital's region "waiting room" and its place "the waiting room": the cells of
    # the region are the crowded passage, so no sentence goes "through the waiting room
    # towards the waiting room".
    plan = solve(GridMDP(load_map("hospital")), Objective.SHORTEST)
    texts = explain(plan, Preference(corpus=Corpus.LANDMARK)).texts()
    assert "The robot turns into the crowded passage towards the waiting room." in texts
    assert "The robot goes through the crowded passage in the waiting room." in texts


def test_paper_examples_word_for_word_verbatim_too(shortest_plan, safest_plan, paper_map):
    segment = Preference.parse("shortest", "segment:landmark-destination", "all", "concrete",
                               grid_map=paper_map)
    critical = Preference.parse("safest", "global", "critical", "landmark", grid_map=paper_map)
    assert explain(shortest_plan, segment, verbatim=True).texts() == PAPER_SEGMENT
    assert explain(safest_plan, critical, verbatim=True).texts() == PAPER_CRITICAL


_NUMBER = re.compile(r"\b(?:[0-9]+|(?:zero|one|two|three|four|five|six|seven|eight|nine|ten|"
                     r"eleven|twelve|thirteen|fourteen|fifteen|sixteen|seventeen|eighteen|"
                     r"nineteen|twenty|thirty|forty|fifty|sixty|seventy|eighty|ninety)"
                     r"(?:-[a-z]+)?)\b")


@pytest.mark.parametrize(("name", "objective", "corpus"), _CASES,
                         ids=[f"{n}-{o.value}-{c.value}" for n, o, c in _CASES])
def test_runs_that_read_the_same_are_told_once(plans, name, objective, corpus):
    plan = plans(name, objective)
    explanation = explain(plan, Preference(objective, corpus=corpus))
    masked = [_NUMBER.sub("#", text) for text in explanation.texts()]
    for first, second in itertools.pairwise(masked):
        assert first != second, explanation.texts()
    verbatim = explain(plan, Preference(objective, corpus=corpus), verbatim=True)
    assert len(explanation.sentences) <= len(verbatim.sentences)
    for sentence in explanation.sentences:  # a run: consecutive route states, one key
        if sentence.is_run:
            route = [step.cell for step in nominal_route(plan.mdp, plan.policy)]
            start = route.index(sentence.states[0])
            assert list(sentence.states) == route[start:start + len(sentence.states)]
            assert sentence.end == route[start + len(sentence.states)]
            grid_map = plan.mdp.grid_map
            for cell in set(sentence.states) & set(grid_map.landmarks):  # named, not hidden
                assert grid_map.place_name(cell) in sentence.text
            assert corpus is not Corpus.LANDMARK or not (
                set(sentence.states) & set(grid_map.landmarks))


def test_a_run_tells_its_extent(shortest_plan):
    texts = explain(shortest_plan, Preference()).texts()
    assert texts[:3] == ["The robot moves east from grid 20 to grid 22.",
                         "The robot moves north from grid 22 to grid 12.",
                         "The robot moves east in grid 12."]  # the landmark: its own sentence
    station = solve(GridMDP(load_map("station")), Objective.SAFEST)
    landmark = explain(station, Preference(Objective.SAFEST, corpus=Corpus.LANDMARK)).texts()
    assert "The robot keeps to the highway for nine cells towards the platform." in landmark
    assert "The robot keeps to the highway past the platform gate." in landmark  # a place passed
    assert "The robot keeps to the highway for eight cells, to the west stairs." in landmark


def test_critical_egocentric_gives_the_heading_and_the_skipped_turn():
    # The hospital's critical states are far apart: "turns right in grid 86" alone would be
    # read against the heading of the sentence before ("sets off east").
    plan = solve(GridMDP(load_map("hospital")), Objective.SHORTEST)
    preference = Preference(corpus=Corpus.EGOCENTRIC, specificity=Specificity.CRITICAL)
    explanation = explain(plan, preference)
    route = nominal_route(plan.mdp, plan.policy)
    cells = [step.cell for step in route]
    for sentence in explanation.sentences[1:]:
        index = cells.index(sentence.state)
        heading = route[index - 1].action
        assert sentence.resumption.heading is heading
        assert sentence.text.startswith(f"Heading {heading.word}")
        turns = [i for i in range(1, index) if route[i].action is not route[i - 1].action
                 and cells[i] not in sentence.states]
        told = [cells.index(s.state) for s in explanation.sentences if s.state in cells]
        skipped_turns = [i for i in turns if told[told.index(index) - 1] < i]
        if skipped_turns:
            assert f"in grid {cells[skipped_turns[-1]]}, the robot" in sentence.text
    assert explanation.texts()[0] == "The robot sets off east from grid 109."
    assert explanation.texts()[1] == ("Heading north after turning left in grid 110, the robot "
                                      "turns right in grid 86.")
    position = explain(plan, Preference.parse(locality="position:86", corpus="egocentric",
                                              grid_map=plan.mdp.grid_map))
    assert position.texts()[0].startswith("Heading north")
    # verbatim: Algorithm 1 exactly, no lead
    verbatim = explain(plan, preference, verbatim=True).texts()
    assert verbatim[1] == "The robot turns right in grid 86."


def test_str_of_sentences_and_explanations(shortest_plan):
    explanation = explain(shortest_plan, Preference())
    assert str(explanation.sentences[0]) == explanation.sentences[0].text
    assert str(explanation).splitlines()[0] == "1. " + explanation.texts()[0]
    assert len(str(explanation).splitlines()) == len(explanation.sentences)
