"""Explanation: preferences, Algorithm 1 with three corpora, answers to questions, narration.

Imports ``planning`` only (no PyBullet).
"""

from navexplain.explanation.errors import (
    PreferenceError,
    QuestionError,
    SessionError,
    SessionFileError,
)
from navexplain.explanation.explain import (
    Coverage,
    Explanation,
    Sentence,
    basic_explanation,
    explain,
    find_states,
)
from navexplain.explanation.narration import ExecutedStep, narrate
from navexplain.explanation.preference import (
    Corpus,
    Locality,
    LocalityKind,
    Preference,
    Specificity,
)
from navexplain.explanation.questions import Answer, QuestionKind, answer, questions

__all__ = [
    "Answer",
    "Corpus",
    "Coverage",
    "ExecutedStep",
    "Explanation",
    "Locality",
    "LocalityKind",
    "Preference",
    "PreferenceError",
    "QuestionError",
    "QuestionKind",
    "Sentence",
    "SessionError",
    "SessionFileError",
    "Specificity",
    "answer",
    "basic_explanation",
    "explain",
    "find_states",
    "narrate",
    "questions",
]
