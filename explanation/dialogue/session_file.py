"""Session files for ``navexplain run``: read, validate, and play them into a ``Session``.

The format (the spec's "Session file")::

    {
      "map": "paper",
      "seed": 7,
      "preference": {"objective": "shortest", "locality": "segment:landmark-destination",
                     "specificity": "all", "corpus": "concrete"},
      "steps": [
        {"ask": "Why does the robot move east rather than take a different action in grid 12?"},
        {"update": {"locality": "global"}, "confirm": "yes"},
        {"finish": true}
      ]
    }

``map`` is a bundled map's name or a map file's path (relative to the session file's
folder first); ``seed`` (default 0) seeds the execution; ``preference`` elements left out
take the spec's defaults. A step is an ``ask`` (a question about the explanation), an
``update`` (the changed elements) with its ``confirm`` ("yes" or "no", the answer to the
conflict's question), or ``finish`` (``true``: no further updates, the plan is final).

Every mistake is reported as ``FILE: FIELD: what is wrong``, e.g.
``session.json: steps[2].update.objective: unknown objective 'fastest'; ...``.
"""

from __future__ import annotations

import enum
import functools
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from navexplain.explanation.dialogue.menus import parse_element
from navexplain.explanation.dialogue.session import Session, State
from navexplain.explanation.dialogue.transcript import Turn
from navexplain.explanation.errors import PreferenceError, SessionFileError, quoted, suggestion
from navexplain.explanation.preference import DEFAULTS, ELEMENTS
from navexplain.planning import GridMap, NavexplainError, UnreachableDestinationError, load_map

__all__ = ["SessionFile", "SessionFileError", "SessionStep", "StepKind", "load_session_file",
           "play"]

#: ``on_turn(session, reply, turn)``: told of each turn of a played session file.
TurnCallback = Callable[[Session, "str | None", Turn], None]

_TOP_KEYS = ("map", "seed", "preference", "steps")
_STEP_KEYS = ("ask", "update", "confirm", "finish")


class StepKind(enum.Enum):
    """What a step of a session file does."""

    ASK = "ask"
    UPDATE = "update"
    FINISH = "finish"


@dataclass(frozen=True)
class SessionStep:
    """One step: a question, an update with its confirmation, or the end of updating.

    Attributes:
        kind: ask, update or finish.
        question: the question of an ``ask``.
        changes: the changed elements of an ``update`` (checked, normalised values).
        confirm: the answer to an update's confirmation question.
    """

    kind: StepKind
    question: str = ""
    changes: tuple[tuple[str, str], ...] = ()
    confirm: bool = False


@dataclass(frozen=True)
class SessionFile:
    """A validated session file.

    Attributes:
        source: the file's path as given (used in messages).
        grid_map: the map.
        seed: the execution's seed.
        preference: the initial preference, all four elements.
        steps: the steps, in order.
    """

    source: str
    grid_map: GridMap
    seed: int
    preference: dict[str, str]
    steps: tuple[SessionStep, ...]


def _kind_of(value: object) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean",
            int: "a number", float: "a number", type(None): "null"}.get(type(value), "a value")


class _Checker:
    """Raises ``SessionFileError`` prefixed with the file's name and a field path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, field: str, message: str) -> SessionFileError:
        return SessionFileError(f"{self.source}: {field}: {message}" if field
                                else f"{self.source}: {message}")

    def expect(self, field: str, value: object, kind: type, what: str) -> None:
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise self.fail(field, f"expected {what}, got {_kind_of(value)} "
                                   f"{json.dumps(value)[:40]}")

    def known_keys(self, field: str, document: dict, allowed: tuple[str, ...]) -> None:
        for key in document:
            if key not in allowed:
                raise self.fail(field, f"unknown key '{key}'{suggestion(key, allowed)}")

    def elements(self, field: str, document: object, grid_map: GridMap) -> dict[str, str]:
        self.expect(field, document, dict, "an object of preference elements")
        self.known_keys(field, document, ELEMENTS)
        checked = {}
        for name, value in document.items():
            self.expect(f"{field}.{name}", value, str, "a string")
            try:
                checked[name] = parse_element(grid_map, name, value)
            except PreferenceError as error:
                raise self.fail(f"{field}.{name}", str(error)) from None
        return checked


def load_session_file(path: str | Path) -> SessionFile:
    """Read and validate a session file.

    Raises:
        SessionFileError: naming the file and the field, for every kind of mistake.
    """
    source, path = str(path), Path(path)
    check = _Checker(source)
    try:
        if path.exists() and not path.is_file() and not path.is_dir():  # a pipe would block
            raise check.fail("", "not a regular file (a device or a pipe); a session file is "
                                 "a JSON file")
        document = json.loads(path.read_bytes().decode("utf-8-sig"),
                              object_pairs_hook=functools.partial(_object, check))
    except OSError as error:
        raise check.fail("", f"cannot read the file: {error.strerror}") from None
    except UnicodeDecodeError:
        raise check.fail("", "not UTF-8 text; a session file is JSON") from None
    except json.JSONDecodeError as error:
        raise check.fail("", f"not valid JSON: {error.msg} (line {error.lineno}, column "
                             f"{error.colno})") from None
    except ValueError:  # json's int() on a number past Python's digit limit
        raise check.fail("", "a number of more than 4300 digits; seeds are whole numbers "
                             "such as 7") from None
    except RecursionError:
        raise check.fail("", "lists or objects nested too deeply for a session file (it "
                             "needs at most three levels)") from None
    try:  # "\ud800" is valid JSON but no text: it could be neither printed nor saved
        json.dumps(document, ensure_ascii=False).encode("utf-8")
    except UnicodeEncodeError as error:
        raise check.fail("", f"a string holds an unpaired surrogate escape "
                             f"({error.object[error.start]!r}); write the character itself"
                         ) from None
    check.expect("", document, dict, "a JSON object with 'map' and 'steps'")
    check.known_keys("", document, _TOP_KEYS)
    for key in ("map", "steps"):
        if key not in document:
            raise check.fail(key, "missing; a session file needs 'map' and 'steps'")
    check.expect("map", document["map"], str, "a bundled map's name or a map file's path")
    if not document["map"].strip():
        raise check.fail("map", "empty; give a bundled map's name such as \"paper\" or a map "
                                "file's path")
    grid_map = _load_map(document["map"], path, check)
    seed = document.get("seed", 0)
    check.expect("seed", seed, int, "a non-negative integer")
    if seed < 0:
        raise check.fail("seed", f"expected a non-negative integer, got {seed}")
    preference = {**DEFAULTS, **check.elements("preference", document.get("preference", {}),
                                               grid_map)}
    check.expect("steps", document["steps"], list, "a list of steps")
    steps = tuple(_step(check, f"steps[{index}]", step, grid_map)
                  for index, step in enumerate(document["steps"]))
    return SessionFile(source, grid_map, seed, preference, steps)


def _object(check: _Checker, pairs: list[tuple[str, object]]) -> dict:
    """A JSON object from its key-value pairs: a key given twice is an error, not overwritten."""
    document: dict = {}
    for key, value in pairs:
        if key in document:
            raise check.fail("", f"the key {quoted(key)} appears twice in one object; keep one")
        document[key] = value
    return document


def _load_map(name: str, path: Path, check: _Checker) -> GridMap:
    beside = path.parent / name
    try:
        found = beside.is_file()
    except OSError:  # e.g. a name longer than the system allows: load_map says so
        found = False
    try:
        return load_map(beside if found else name)
    except NavexplainError as error:
        raise check.fail("map", str(error)) from None


def _step(check: _Checker, field: str, step: object, grid_map: GridMap) -> SessionStep:
    check.expect(field, step, dict, "an object such as {\"ask\": ...}, {\"update\": ..., "
                                    "\"confirm\": ...} or {\"finish\": true}")
    check.known_keys(field, step, _STEP_KEYS)
    actions = [key for key in ("ask", "update", "finish") if key in step]
    if len(actions) != 1:
        given = " and ".join(actions) if actions else "none of them"
        raise check.fail(field, f"expected exactly one of ask, update or finish, got {given}")
    kind = StepKind(actions[0])
    if "confirm" in step and kind is not StepKind.UPDATE:
        raise check.fail(f"{field}.confirm", "only an update takes a confirm")
    if kind is StepKind.ASK:
        check.expect(f"{field}.ask", step["ask"], str, "a question (a string)")
        if not step["ask"].strip():
            raise check.fail(f"{field}.ask", "the question is empty")
        return SessionStep(kind, question=step["ask"])
    if kind is StepKind.FINISH:
        if step["finish"] is not True:
            raise check.fail(f"{field}.finish", f"expected true, got {json.dumps(step['finish'])}")
        return SessionStep(kind)
    changes = check.elements(f"{field}.update", step["update"], grid_map)
    if "confirm" not in step:
        raise check.fail(f"{field}.confirm", "missing; an update needs \"confirm\": \"yes\" "
                                             "or \"no\"")
    confirm = step["confirm"]
    if not isinstance(confirm, str) or confirm.strip().lower() not in ("yes", "no"):
        raise check.fail(f"{field}.confirm", f"expected \"yes\" or \"no\", got "
                                             f"{json.dumps(confirm)}")
    return SessionStep(kind, changes=tuple(changes.items()),
                       confirm=confirm.strip().lower() == "yes")


def _replies(step: SessionStep, state: State) -> list[str]:
    """The replies that carry out ``step`` from ``state``, as a user would type them."""
    if step.kind is StepKind.ASK:
        return [step.question]
    replies = ["done"] if state is State.QUESTION else []  # no more questions
    if step.kind is StepKind.FINISH:  # decline to update (leaving a revision unmade)
        return [*replies, *(["cancel", "no"] if state is State.UPDATE else ["no"])]
    if state is not State.UPDATE:
        replies.append("yes")  # would you like to update your preference?
    changes = ", ".join(f"{name}={value}" for name, value in step.changes) or "done"
    return [*replies, changes, "yes" if step.confirm else "no"]


def play(session_file: SessionFile,
         on_turn: TurnCallback | None = None) -> Session:
    """Carry out the file's dialogue; returns the session.

    ``on_turn(session, reply, turn)`` is called after each turn (``reply`` is ``None`` for the
    opening turn), e.g. to print the dialogue as ``chat`` would; nothing is printed here.

    Raises:
        SessionFileError: when a step cannot be carried out where it stands (a question the
            system cannot answer, a question while a revised update is awaited, a step
            after the plan is final, or no final step), naming the step.
    """
    check = _Checker(session_file.source)
    session = Session(session_file.grid_map, session_file.preference)
    try:
        opening = session.start()  # the first plan is made here
    except UnreachableDestinationError as error:
        raise check.fail("map", str(error)) from None
    if on_turn is not None:
        on_turn(session, None, opening)
    for index, step in enumerate(session_file.steps):
        field = f"steps[{index}]"
        if session.is_finalized:
            raise check.fail(field, "the plan is already final here; remove the steps after "
                                    "the last finish (or the update confirmed at no change)")
        if step.kind is StepKind.ASK and session.state is not State.QUESTION:
            raise check.fail(f"{field}.ask", "a question must follow an explanation, but the "
                                             "update before was answered \"no\", so a revised "
                                             "update (or finish) must come here")
        for reply in _replies(step, session.state):
            turn = session.reply(reply)
            if on_turn is not None:
                on_turn(session, reply, turn)
            if turn.rejected:
                raise check.fail(f"{field}.{step.kind.value}", turn.rejected)
    if not session.is_finalized:
        raise check.fail("steps", "the dialogue ends before the plan is final; end it with "
                                  "{\"finish\": true}")
    return session
