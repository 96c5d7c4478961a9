"""The egocentric corpus: turns relative to the robot's heading, "turns left in grid 22".

With no heading yet (at the start) the robot "sets off east from grid 20". A run of route
states where it goes straight is told once ("goes straight from grid 17 to grid 7", naming
a landmark passed; "sets off east from grid 20 to grid 22" from the start). When
route states before a told one were not told (critical specificity, a segment or a
position), the sentence first gives the compass heading and the last turn left out:
"Heading east after turning left in grid 110, the robot turns right in grid 86.", so that
a relative word is never read against a heading the reader was not told.
"""

from __future__ import annotations

from collections.abc import Hashable

from navexplain.explanation.corpus import Resumption, RouteContext, Vocabulary
from navexplain.explanation.preference import Corpus
from navexplain.planning import Action

__all__ = ["VOCABULARY", "EgocentricVocabulary", "relative_turn"]


def relative_turn(heading: Action, action: Action) -> str | None:
    """``action`` relative to ``heading``: "left", "right", "around", or None (straight)."""
    return {heading: None, heading.left: "left", heading.right: "right",
            heading.back: "around"}[action]


class EgocentricVocabulary(Vocabulary):
    """Turns relative to the robot's heading: "turns left in grid 22"."""

    corpus = Corpus.EGOCENTRIC

    def action_words(self, context: RouteContext, state: int, action: Action,
                     heading: Action | None) -> str:
        """Relative to the heading: "goes straight", "turns left"; "sets off east" first."""
        if action is Action.STOP:
            return "stops"
        if heading is None or heading is Action.STOP:
            # No heading yet: at the start the robot sets off; elsewhere (a state no walk
            # of the plan reaches) only the compass can say where it goes.
            at_start = state == context.grid_map.start
            return f"sets off {action.word}" if at_start else f"heads {action.word}"
        turn = relative_turn(heading, action)
        return "goes straight" if turn is None else f"turns {turn}"

    def place_words(self, context: RouteContext, state: int, action: Action,
                    heading: Action | None, off_route: bool) -> str:
        """The cell ("in grid 12"); "from grid 20" when setting off."""
        setting_off = (action is not Action.STOP and state == context.grid_map.start
                       and (heading is None or heading is Action.STOP))
        return f"from grid {state}" if setting_off else f"in grid {state}"

    def question_place_words(self, context: RouteContext, state: int, action: Action,
                             heading: Action | None, off_route: bool) -> str:
        """Always "in grid 12": "a different action in grid 20", not "from grid 20"."""
        return f"in grid {state}"

    def run_key(self, context: RouteContext, state: int, action: Action,
                heading: Action | None) -> Hashable | None:
        """"straight" where the robot keeps its heading or sets off; else None (a turn, the stop).

        Setting off joins the straight run after it: "sets off east from grid 20 to grid 22".
        """
        if action is Action.STOP:
            return None
        setting_off = heading is None and state == context.grid_map.start
        return "straight" if heading is action or setting_off else None

    def lead_words(self, resumption: Resumption) -> str:
        """"Heading east," or "Heading east after turning left in grid 110,"."""
        words = f"Heading {resumption.heading.word}"
        if resumption.turn_cell is not None:
            turned = "turning around" if resumption.turn == "around" else \
                f"turning {resumption.turn}"
            words += f" after {turned} in grid {resumption.turn_cell}"
        return words + ","


VOCABULARY = EgocentricVocabulary()
