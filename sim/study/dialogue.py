"""Each map instance's feedback loop: the chat's own ``Session``, kept in memory, rebuilt on demand.

A participant's dialogue on an instance is ``Session(instance map, preset=<the preference
in force when the instance began>)``, started, then given the participant's replies one at
a time, exactly as ``navexplain chat`` gives it typed lines. The replies are stored in the
database (table ``replies``) in the same transaction as the answer that caused them, so a
session lost with the server's memory (a restart) is rebuilt by replaying them: the
``Session`` is deterministic, so the replay ends in the same state.

The web forms become replies as follows (``InstanceDialogue``):

* a question picked from the list: the question's text, in state QUESTION;
* a preference update (the four drop-downs): ``done`` and ``yes`` to leave the questions
  and accept the offer to update (when in QUESTION), then ``objective=..., locality=...,
  specificity=..., corpus=...``; the session classifies it (soft, hard, none) and asks
  its confirmation question;
* the answer to that question: ``yes`` or ``no``.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

from navexplain.explanation import basic_explanation
from navexplain.explanation.dialogue import Session, State, Turn
from navexplain.explanation.dialogue.conflicts import explanation_or_reason
from navexplain.explanation.preference import ELEMENTS
from navexplain.sim.study.protocol import Instance

__all__ = ["FINISHED_UPDATING", "Dialogues", "InstanceDialogue"]

#: Shown instead of the chat's "The plan is final ... the robot will now execute it" when a
#: participant confirms that they have finished updating on a map (the study goes on).
FINISHED_UPDATING = ("You have finished updating your preference on this map; please rate "
                     "the two explanations below.")


@dataclass
class InstanceDialogue:
    """One participant's ``Session`` on one instance, and what its last answer caused.

    Attributes:
        session: the dialogue.
        last_messages: the system's messages in answer to the last form (without the
            explanation and the prompt, which the page shows in their own places).

    The server holds the participant's lock while it reads or changes one.
    """

    session: Session
    last_messages: list[str] = field(default_factory=list)

    def replies_for_update(self, preference: dict[str, str]) -> list[str]:
        """The replies that submit ``preference`` as an update, from QUESTION or UPDATE."""
        changes = ", ".join(f"{name}={preference[name]}" for name in ELEMENTS)
        lead = ["done", "yes"] if self.session.state is State.QUESTION else []
        return [*lead, changes]

    def give(self, replies: list[str]) -> list[Turn]:
        """Give the session ``replies`` in order; remember the messages they caused."""
        turns = [self.session.reply(text) for text in replies]
        self.last_messages = _shown_messages(turns)
        return turns

    @property
    def can_ask(self) -> bool:
        """Whether a question may be asked now."""
        return self.session.state is State.QUESTION

    @property
    def can_update(self) -> bool:
        """Whether an update may be submitted now."""
        return self.session.state in (State.QUESTION, State.UPDATE)

    @property
    def revising(self) -> bool:
        """Whether the session waits for a revised update (after a "no" to a conflict)."""
        return self.session.state is State.UPDATE

    @property
    def awaits_confirmation(self) -> bool:
        """Whether the session waits for the yes or no to a conflict's question."""
        return self.session.state is State.CONFIRM

    def personalized(self) -> tuple[list[str], str]:
        """The personalized explanation's sentences, or [] and why it is empty."""
        explanation, reason = explanation_or_reason(self.session.plan, self.session.preference)
        return (list(explanation.texts()), "") if explanation is not None else ([], reason)

    def basic(self) -> str:
        """The basic explanation of the same plan."""
        return basic_explanation(self.session.plan)


def _shown_messages(turns: list[Turn]) -> list[str]:
    """The system messages of ``turns`` worth showing: answers, conflicts, new plans."""
    shown = []
    for turn in turns:
        messages = list(turn.messages)
        if turn.prompt is not None and messages:
            messages.pop()  # the prompt's text, shown as the form itself
        if turn.prompt is None and messages:  # "none" confirmed: no more updates here
            messages.pop()  # "The plan is final ... will now execute it": not yet, here
            shown.append(FINISHED_UPDATING)
        shown += [message.text for message in messages
                  if not message.text.startswith("Explanation:")]
    return shown


class Dialogues:
    """The live instance dialogues of every participant, rebuilt from stored replies.

    Args:
        protocol_instances: the protocol's instances, by id.
    """

    def __init__(self, protocol_instances: dict[str, Instance]) -> None:
        self._instances = protocol_instances
        self._live: dict[tuple[int, str], InstanceDialogue] = {}
        self._lock = threading.Lock()

    def get(self, participant_id: int, instance_id: str, preset: dict[str, str],
            replies: list[str]) -> InstanceDialogue:
        """The dialogue, from memory or built by replaying ``replies`` on a new session."""
        key = (participant_id, instance_id)
        with self._lock:
            live = self._live.get(key)
        if live is not None:
            return live
        session = Session(self._instances[instance_id].grid_map, preset=preset)
        session.start()
        dialogue = InstanceDialogue(session)
        if replies:
            dialogue.give(replies)
        with self._lock:
            return self._live.setdefault(key, dialogue)

    def forget(self, participant_id: int, instance_id: str) -> None:
        """Drop a dialogue from memory (it is rebuilt from the database when next needed)."""
        with self._lock:
            self._live.pop((participant_id, instance_id), None)
