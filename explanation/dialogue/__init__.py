"""The paper's feedback loop (section III-E): explain, answer, update, finalize.

``Session`` is the dialogue as a state machine that does no I/O: it takes one reply at a
time and returns the ``Turn`` it causes (messages, a conflict, a new plan). The terminal
(``navexplain chat``), session files (``navexplain run``) and the study server all drive
the same ``Session``. ``classify_conflict`` compares an updated preference with the current
one: soft (same objective), hard (objective changed) or none (unchanged).
"""

from navexplain.explanation.dialogue.conflicts import (
    Conflict,
    ConflictKind,
    PlanConflict,
    PlanConflictKind,
    classify_conflict,
)
from navexplain.explanation.dialogue.session import Session
from navexplain.explanation.dialogue.session_file import (
    SessionFile,
    SessionFileError,
    load_session_file,
    play,
)
from navexplain.explanation.dialogue.transcript import Message, Role, State, Turn, UpdateRecord

__all__ = [
    "Conflict",
    "ConflictKind",
    "Message",
    "PlanConflict",
    "PlanConflictKind",
    "Role",
    "Session",
    "SessionFile",
    "SessionFileError",
    "State",
    "Turn",
    "UpdateRecord",
    "classify_conflict",
    "load_session_file",
    "play",
]
