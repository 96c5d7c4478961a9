"""A preference that cannot explain the plan is never accepted (issue 13, defect 3), and
updates given as values stay values (defect 8)."""

import numpy as np
import pytest
from navexplain.explanation.dialogue.session import Session, SessionError, State
from navexplain.planning import GridMap, load_map

OFF_ROUTE_ON_SAFEST = {"objective": "safest", "locality": "segment:13-9", "specificity": "all",
                       "corpus": "concrete"}


def _say(session, *replies):
    turn = None
    for reply in replies:
        turn = session.reply(reply)
    return turn


def test_the_plan_is_not_final_while_the_preference_cannot_explain_it():
    session = Session(load_map("paper"), OFF_ROUTE_ON_SAFEST)
    session.start()
    assert session.misfit is not None and session.misfit.blocking
    turn = _say(session, "done", "no")  # no questions, no update: the plan would be final
    assert not session.is_finalized
    assert session.state is State.UPDATE
    assert turn.rejected.startswith("This preference explains nothing about the plan: "
                                    "segment:13-9: cell 13 is not on the safest route")
    assert session.prompt.render().splitlines()[:3] == [
        "The plan cannot be final yet: pick 1 to 2, the nearest settings that explain "
        "something, or change an element.",
        "  1. locality=segment:12-4: an explanation of 4 sentences",
        "  2. locality=global: an explanation of 6 sentences"]
    _say(session, "1", "yes")  # the first suggestion, confirmed (a soft update)
    assert session.preference.to_dict()["locality"] == "segment:12-4"
    assert session.misfit is None
    _say(session, "done", "no")
    assert session.is_finalized


def test_a_hard_update_that_leaves_the_route_is_refused_when_given():
    session = Session(load_map("paper"), {**OFF_ROUTE_ON_SAFEST, "objective": "shortest"})
    session.start()
    turn = _say(session, "done", "yes", "objective=safest")
    assert turn.rejected.startswith("This preference explains nothing about the plan")
    assert session.state is State.UPDATE
    assert len(session.plans) == 1 and not session.updates  # neither re-planned nor accepted
    _say(session, "1", "yes")  # objective=safest with the nearest segment: re-plan
    assert session.preference.to_dict() == {**OFF_ROUTE_ON_SAFEST, "locality": "segment:12-4"}
    assert len(session.plans) == 2


def test_update_takes_values_whole():
    kinds = np.array([[3, 0, 0, 4]])
    grid_map = GridMap(kinds, name="strip", regions={"a, corpus=landmark": (1, 2)})
    session = Session(grid_map, {"objective": "shortest", "locality": "global",
                                 "specificity": "all", "corpus": "concrete"})
    session.start()
    _say(session, "done", "yes")
    turn = session.update({"locality": "region:a, corpus=landmark"})
    assert not turn.rejected
    assert session.state is State.CONFIRM
    _say(session, "yes")
    assert session.preference.to_dict()["locality"] == "region:a, corpus=landmark"
    assert session.preference.to_dict()["corpus"] == "concrete"


def test_update_outside_the_update_menu_is_refused():
    session = Session(load_map("paper"), {"objective": "shortest", "locality": "global",
                                          "specificity": "all", "corpus": "concrete"})
    session.start()
    with pytest.raises(SessionError, match="update\\(\\) needs the update menu"):
        session.update({"objective": "safest"})
