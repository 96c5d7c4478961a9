"""Algorithm 1 of the paper (section III-C): an ordered list of template sentences.

    S' <- findStates(S, lo, sp);  V <- findCorpus(co);  Q <- [s0]
    while Q: s <- pop head; a <- pi*(s); push every s' with delta(s, a, s') > 0;
             if s in S': append tau(V, s, a)

As printed, the walk has no visited set and, under slip noise, reaches every state. The
paper's examples follow the nominal route, so ``Coverage.NOMINAL`` (the default) walks the
nominal route; ``Coverage.CONTINGENCY`` then continues breadth-first over every state the
robot can slip into, each once, marking those sentences as off-route.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from explanation.preference import Preference
from planning import Action, Plan

__all__ = ["Coverage", "Explanation", "Sentence", "basic_explanation", "explain", "find_states"]


class Coverage(enum.Enum):
    """Which states the walk visits: the nominal route, or also every state slipped into."""

    NOMINAL = "nominal"
    CONTINGENCY = "contingency"


@dataclass(frozen=True)
class Sentence:
    """One sentence of an explanation as data: the template tau(V, s, a) before rendering.

    Attributes:
        state: the cell explained.
        action: the plan's action there.
        heading: the direction the robot faces on arriving (None at the start).
        off_route: whether the state is reached only by slipping.
        action_words: the corpus's words for the action ("moves east").
        place_words: the corpus's words for the state with a preposition ("in grid 12").
    """

    state: int
    action: Action
    heading: Action | None
    off_route: bool
    action_words: str
    place_words: str

    @property
    def text(self) -> str:
        """The rendered sentence: "The robot moves east in grid 12."."""
        prefix = "(off route) " if self.off_route else ""
        return f"{prefix}The robot {self.action_words} {self.place_words}."


@dataclass(frozen=True)
class Explanation:
    """An ordered list of sentences for one plan and preference.

    Attributes:
        plan: the plan explained.
        preference: the preference it was worded for.
        coverage: which states were walked.
        sentences: the sentences, in walk order.
    """

    plan: Plan
    preference: Preference
    coverage: Coverage
    sentences: tuple[Sentence, ...]

    def texts(self) -> list[str]:
        """The rendered sentences."""
        return [sentence.text for sentence in self.sentences]

    @property
    def is_empty(self) -> bool:
        """Whether no state of the walk was selected (e.g. a region the route never enters)."""
        return not self.sentences


def find_states(plan: Plan, preference: Preference) -> frozenset[int]:
    """findStates(S, lo, sp): the states the preference selects."""
    raise NotImplementedError


def explain(plan: Plan, preference: Preference,
            coverage: Coverage = Coverage.NOMINAL) -> Explanation:
    """Algorithm 1: the explanation of ``plan`` worded for ``preference``."""
    raise NotImplementedError


def basic_explanation(plan: Plan) -> str:
    """The study's baseline: one statement of the robot's actions, no reasoning."""
    raise NotImplementedError
