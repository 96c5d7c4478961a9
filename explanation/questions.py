"""Questions about a plan and contrastive answers (paper section III-D, and beyond)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from explanation.preference import Preference
from planning import Plan

__all__ = ["Answer", "QuestionKind", "answer", "questions"]


class QuestionKind(enum.Enum):
    """The kinds of question the system answers."""

    WHY = "why"                  # Why does the robot <action> rather than take a different ...
    WHY_NOT = "why_not"          # Why does the robot move east rather than north in grid 12?
    WHAT = "what"                # What does the robot do in grid 7?
    WHEN = "when"                # When does the robot move north?
    WHAT_IF_BLOCKED = "what_if_blocked"  # What if grid 13 were blocked?


@dataclass(frozen=True)
class Answer:
    """An answer: its text, the kind of question, and the numbers behind it (JSON-ready)."""

    text: str
    kind: QuestionKind
    details: dict = field(default_factory=dict)


def answer(question: str, plan: Plan, preference: Preference) -> Answer:
    """Answer one question about ``plan`` in the words of ``preference.corpus``."""
    raise NotImplementedError


def questions(plan: Plan, preference: Preference) -> list[str]:
    """The questions one can ask about the current explanation."""
    raise NotImplementedError
