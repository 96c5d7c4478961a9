"""The concrete corpus: cardinal directions and cell ids, "moves east in grid 12".

A run of route states with the same move is told once: "moves north from grid 22 to grid
12"; a landmark it starts at or passes is named ("..., past the landmark in grid 12").
"""

from __future__ import annotations

from collections.abc import Hashable

from navexplain.explanation.corpus import RouteContext, Vocabulary
from navexplain.explanation.preference import Corpus
from navexplain.planning import Action

__all__ = ["VOCABULARY", "ConcreteVocabulary"]


class ConcreteVocabulary(Vocabulary):
    """Cardinal directions and cell ids: "moves east in grid 12"."""

    corpus = Corpus.CONCRETE

    def action_words(self, context: RouteContext, state: int, action: Action,
                     heading: Action | None) -> str:
        """The cardinal move ("moves east"), or "stops" at the destination."""
        return "stops" if action is Action.STOP else f"moves {action.word}"

    def run_key(self, context: RouteContext, state: int, action: Action,
                heading: Action | None) -> Hashable | None:
        """The move, for any route state but the destination (a landmark is named in the run)."""
        return None if action is Action.STOP else action


VOCABULARY = ConcreteVocabulary()
