"""The landmark corpus: named places and areas (the words are in ``landmark_words``).

A run of plain route states where the robot keeps its heading within one area, on a leg
towards the same named place, is told once: "keeps to the highway for six cells towards
the platform", "goes through the crowded ticket hall for three cells towards the platform
gate" (a crowded stretch is never merged with a plain one); a run whose last move enters
that place says so: "keeps to the highway for eight cells, to the west stairs". Named
places, turns, changes of area and places passed always get their own sentence.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

from navexplain.explanation.corpus import RouteContext, Vocabulary, Wording
from navexplain.explanation.landmark_words import (
    area_of,
    landmark_action,
    landmark_place,
    landmark_question_place,
    passed_place,
)
from navexplain.explanation.preference import Corpus
from navexplain.explanation.words import number_word
from navexplain.planning import Action

__all__ = ["VOCABULARY", "LandmarkVocabulary"]


class LandmarkVocabulary(Vocabulary):
    """Named places and areas, the paper's high-level corpus (see ``landmark_words``)."""

    corpus = Corpus.LANDMARK

    def action_words(self, context: RouteContext, state: int, action: Action,
                     heading: Action | None) -> str:
        """By what the move enters: "moves to the landmark", "turns into the alleyway"..."""
        named = context.grid_map.place_name(state) is not None
        return landmark_action(context, state, action, heading, use_heading=not named)

    def place_words(self, context: RouteContext, state: int, action: Action,
                    heading: Action | None, off_route: bool) -> str:
        """A named place ("in the start"), else where on its leg ("towards the lobby")."""
        return landmark_place(context, state, action, heading, off_route)

    def question_place_words(self, context: RouteContext, state: int, action: Action,
                             heading: Action | None, off_route: bool) -> str:
        """"on the way to the lobby" for "towards the lobby", "next to the lobby"..."""
        return landmark_question_place(context, state, action, heading, off_route)

    def run_key(self, context: RouteContext, state: int, action: Action,
                heading: Action | None) -> Hashable | None:
        """(move, area, the leg's next place) for a plain straight state; else None."""
        grid_map = context.grid_map
        if (action is Action.STOP or heading is not action
                or grid_map.place_name(state) is not None):
            return None
        target = context.plan.mdp.move(state, action)
        area = area_of(grid_map, state)
        towards = context.places_around(state)[1]
        target_name = grid_map.place_name(target)
        if (target == state or passed_place(context, state)
                or (target_name is None and area_of(grid_map, target) != area)
                or target_name not in (None, towards)):
            return None
        return action, area, towards

    def run_words(self, context: RouteContext, states: Sequence[int], end: int) -> Wording:
        """"keeps to the highway" "for six cells towards the platform".

        A run whose last move enters the place ends ", to the platform".
        """
        first = states[0]
        action_words = self.action_words(context, first, context.plan.action(first),
                                         context.route_heading(first))
        towards = context.places_around(first)[1]
        cells = f"for {number_word(len(states))} cells"
        if context.grid_map.place_name(end) == towards:
            return Wording(action_words, f"{cells}, to {towards}")
        return Wording(action_words, f"{cells} towards {towards}")


VOCABULARY = LandmarkVocabulary()
