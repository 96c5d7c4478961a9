import itertools

import pytest
from navexplain.explanation import Corpus, ExecutedStep, Preference, PreferenceError, narrate
from navexplain.planning import Action, GridMDP, Objective, SlipKind, load_map, solve

# A synthetic run of the shortest plan on the paper map with every kind of slip:
# (cell, action, slip); the outcome is where the MDP's move takes it.
_RUN = [
    (20, Action.EAST, SlipKind.STAY),       # wheel spin at the start
    (20, Action.EAST, SlipKind.INTENDED),
    (21, Action.EAST, SlipKind.LEFT),       # a wrong turn north, into the obstacle 16
    (21, Action.EAST, SlipKind.INTENDED),
    (22, Action.NORTH, SlipKind.RIGHT),     # skids east, off the route
    (23, Action.NORTH, SlipKind.INTENDED),
    (18, Action.NORTH, SlipKind.INTENDED),
    (13, Action.NORTH, SlipKind.BACK),      # pushed back south
    (18, Action.NORTH, SlipKind.INTENDED),
    (13, Action.NORTH, SlipKind.INTENDED),
    (8, Action.EAST, SlipKind.INTENDED),
    (9, Action.NORTH, SlipKind.RIGHT),      # a wrong turn east, into the map's edge
    (9, Action.NORTH, SlipKind.INTENDED),
    (4, Action.STOP, SlipKind.INTENDED),
]


@pytest.fixture(scope="module")
def trace(shortest_plan, paper_mdp):
    steps = []
    for cell, action, slip in _RUN:
        assert shortest_plan.action(cell) is action
        outcome = paper_mdp.move(cell, slip.direction(action))
        steps.append(ExecutedStep(cell, action, paper_mdp.move(cell, action), outcome, slip))
    for before, after in itertools.pairwise(steps):
        assert before.outcome_cell == after.cell
    return steps


def test_concrete_narration_tells_slips_truthfully(trace, shortest_plan):
    assert narrate(trace, shortest_plan, Preference()) == (
        "The robot tried to move east in grid 20 but slipped and stayed in grid 20.",
        "The robot moves east in grid 20.",
        "The robot tried to move east in grid 21 but slipped north into an obstacle and "
        "stayed in grid 21.",
        "The robot moves east in grid 21.",
        "The robot tried to move north in grid 22 but slipped east into grid 23.",
        "The robot moves north in grid 23.",
        "The robot moves north in grid 18.",
        "The robot tried to move north in grid 13 but slipped south into grid 18.",
        "The robot moves north in grid 18.",
        "The robot moves north in grid 13.",
        "The robot moves east in grid 8.",
        "The robot tried to move north in grid 9 but slipped east into the wall and stayed in "
        "grid 9.",
        "The robot moves north in grid 9.",
        "The robot stops in grid 4.",
    )


def test_egocentric_narration_tracks_the_real_heading(trace, shortest_plan):
    assert narrate(trace, shortest_plan, Preference(corpus=Corpus.EGOCENTRIC)) == (
        "The robot tried to set off east from grid 20 but slipped and stayed in grid 20.",
        "The robot goes straight in grid 20.",  # it faces east after the spin
        "The robot tried to go straight in grid 21 but slipped to its left into an obstacle "
        "and stayed in grid 21.",
        "The robot turns right in grid 21.",  # the wrong turn left it facing north
        "The robot tried to turn left in grid 22 but slipped to its right into grid 23.",
        "The robot turns left in grid 23.",
        "The robot goes straight in grid 18.",
        "The robot tried to go straight in grid 13 but slipped backwards into grid 18.",
        "The robot goes straight in grid 18.",  # pushed back, still facing north
        "The robot goes straight in grid 13.",
        "The robot turns right in grid 8.",
        "The robot tried to turn left in grid 9 but slipped to its right into the wall and "
        "stayed in grid 9.",
        "The robot turns left in grid 9.",
        "The robot stops in grid 4.",
    )


def test_landmark_narration(trace, shortest_plan):
    sentences = narrate(trace, shortest_plan, Preference(corpus=Corpus.LANDMARK))
    assert sentences[0] == ("The robot tried to move along the corridor in the start but "
                            "slipped and stayed in the start.")
    assert sentences[2] == ("The robot tried to keep to the corridor towards the landmark but "
                            "slipped sideways into an obstacle and stayed in the corridor.")
    assert sentences[4] == ("The robot tried to turn to follow the corridor towards the "
                            "landmark but slipped sideways along the corridor.")
    assert sentences[5] == ("The robot turns into the crowded passage two cells south and one "
                            "east of the landmark.")
    assert sentences[6] == ("The robot goes through the crowded passage one cell south and one "
                            "east of the landmark.")
    assert sentences[7] == ("The robot tried to leave the crowded passage towards the "
                            "destination but slipped backwards through the crowded "
                            "passage.")
    assert sentences[11] == ("The robot tried to move to the destination from the corridor but "
                             "slipped sideways into the wall and stayed in the corridor.")
    assert sentences[-1] == "The robot stops in the destination."


def test_locality_and_specificity_select_steps(trace, shortest_plan):
    critical = narrate(trace, shortest_plan, Preference.parse(specificity="critical"))
    assert [index for index, sentence in enumerate(critical) if sentence] == [0, 1, 13]
    segment = narrate(trace, shortest_plan,
                      Preference.parse(locality="segment:landmark-destination"))
    told = [trace[index].cell for index, sentence in enumerate(segment) if sentence]
    # off-route 23 and 18 are outside the segment; the slip back into 18 is followed by
    # the step that brings the robot back into the segment
    assert told == [13, 18, 13, 8, 9, 9, 4]
    assert segment[8] == "The robot came back into the segment in grid 13."
    assert len(segment) == len(trace)


def test_narration_with_a_segment_off_the_route(trace, safest_plan):
    with pytest.raises(PreferenceError, match="cell 13 is not on the safest route"):
        narrate(trace, safest_plan, Preference.parse("safest", "segment:13-destination"))


def test_landmark_narration_names_the_map_regions():
    office = load_map("office")
    mdp = GridMDP(office)
    plan = solve(mdp, Objective.SAFEST)
    steps = [ExecutedStep(cell, action, mdp.move(cell, action),
                          mdp.move(cell, slip.direction(action)), slip)
             for cell, action, slip in ((79, Action.EAST, SlipKind.INTENDED),
                                        (80, Action.NORTH, SlipKind.STAY),
                                        (80, Action.NORTH, SlipKind.BACK))]
    assert narrate(steps, plan, Preference(Objective.SAFEST, corpus=Corpus.LANDMARK)) == (
        "The robot moves along the highway nine steps from the north-east stairwell.",
        "The robot tried to turn to follow the highway towards the north-east stairwell but "
        "slipped and stayed on the highway.",
        # facing north after the spin, the robot now goes straight on
        "The robot tried to keep to the highway towards the north-east stairwell but slipped "
        "backwards into the wall and stayed on the highway.",
    )


def test_an_intended_move_into_an_obstacle(shortest_plan):
    # Only a policy from elsewhere drives into an obstacle; every corpus says it bumped.
    steps = [ExecutedStep(21, Action.NORTH, 21, 21, SlipKind.INTENDED)]
    told = [narrate(steps, shortest_plan, Preference(corpus=corpus))[0] for corpus in Corpus]
    assert told == [
        "The robot tried to move north in grid 21 but bumped into an obstacle and stayed in "
        "grid 21.",
        "The robot ran into an obstacle towards the landmark and stayed in the corridor.",
        "The robot tried to head north in grid 21 but bumped into an obstacle and stayed in "
        "grid 21.",
    ]


def test_a_slip_out_of_the_segment_and_the_way_back_are_told(shortest_plan):
    # 12 is the segment's first cell; slipping south from it lands in 17, before the
    # segment, and the move north brings the robot back into it.
    steps = [ExecutedStep(12, Action.EAST, 13, 17, SlipKind.RIGHT),
             ExecutedStep(17, Action.NORTH, 12, 12, SlipKind.INTENDED),
             ExecutedStep(12, Action.EAST, 13, 13, SlipKind.INTENDED)]
    preference = Preference.parse(locality="segment:landmark-destination")
    sentences = narrate(steps, shortest_plan, preference)
    assert sentences == (
        "The robot tried to move east in grid 12 but slipped south into grid 17.",
        "The robot came back into the segment in grid 12.",
        "The robot moves east in grid 12.")
    # every change of cell between two told steps is told
    assert all(sentence is not None for sentence in sentences)
    landmark = narrate(steps, shortest_plan, Preference.parse(
        locality="segment:landmark-destination", corpus="landmark"))
    assert landmark[1] == "The robot came back into the segment in the landmark."
    # globally, with critical specificity, the route between critical states stays untold
    critical = narrate(steps, shortest_plan, Preference.parse(specificity="critical"))
    assert critical[1] is None
