"""What a dialogue says and records: messages, turns, updates (see ``session.Session``)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

from navexplain.explanation.dialogue.conflicts import Conflict, PlanConflict
from navexplain.explanation.dialogue.menus import Prompt

__all__ = ["Message", "Role", "State", "Turn", "UpdateRecord"]


class Role(enum.Enum):
    """Who said a message."""

    SYSTEM = "system"
    USER = "user"


class State(enum.Enum):
    """What the session is waiting for."""

    ELICIT = "elicit"
    QUESTION = "question"
    OFFER_UPDATE = "offer_update"
    UPDATE = "update"
    UPDATE_VALUE = "update_value"
    CONFIRM = "confirm"
    FINALIZED = "finalized"


@dataclass(frozen=True)
class Message:
    """One message of the dialogue.

    Attributes:
        role: who said it.
        text: what was said.
        state: the session's state when it was said.
        plan: for the message announcing a plan, its index in ``Session.plans``.
    """

    role: Role
    text: str
    state: State
    plan: int | None = None


@dataclass(frozen=True)
class Turn:
    """The system's answer to one reply.

    Attributes:
        messages: the system messages to show, the prompt's text last.
        prompt: what the session waits for next; None once finalized.
        rejected: why the reply was not accepted ("" when it was); the same prompt is
            then asked again.
    """

    messages: tuple[Message, ...]
    prompt: Prompt | None
    rejected: str = ""


@dataclass(frozen=True)
class UpdateRecord:
    """One update and how it was resolved.

    Attributes:
        conflict: rho -> rho' and its kind.
        confirmed: the answer to the conflict's confirmation question.
        plan_conflicts: clashes between rho' and the plan it would explain.
        plan_index: the index in ``Session.plans`` of the plan in force afterwards.
        message_index: the index in ``Session.messages`` of the user's yes or no.
    """

    conflict: Conflict
    confirmed: bool
    plan_conflicts: tuple[PlanConflict, ...]
    plan_index: int
    message_index: int
