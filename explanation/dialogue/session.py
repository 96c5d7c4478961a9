"""The paper's feedback loop (Figure 1, sections III-D and III-E) as an I/O-free state machine.

A ``Session`` is driven by text replies: ``start()`` and then ``reply(text)`` each return a
``Turn``, the system messages to show and the next ``Prompt`` (a question with numbered
choices). A front end only prints and reads; the terminal chat, piped input and session
files all go through ``reply``, so they give the same dialogue.

States (``State``), in the paper's order::

    ELICIT --(all four elements chosen)--> plan, explain --> QUESTION
    QUESTION --(a question)--> answer --> QUESTION
    QUESTION --(no more questions)--> OFFER_UPDATE
    OFFER_UPDATE --no--> FINALIZED          --yes--> UPDATE
    UPDATE --(an element)--> UPDATE_VALUE --(a value)--> UPDATE
    UPDATE --(done, or "element=value, ...")--> classify rho' against rho --> CONFIRM
    UPDATE --cancel--> OFFER_UPDATE
    CONFIRM --yes--> soft: explain the same plan --> QUESTION
                     hard: re-plan, explain      --> QUESTION
                     none: FINALIZED
    CONFIRM --no--> UPDATE (revise rho'; after "none", rho' must differ from rho)

Every system message and user reply is kept in ``messages``; every update, with its
conflict kind and answer, in ``updates``; every plan adopted in ``plans``.

A preference that does not fit the plan at all (a segment whose ends are off the route:
nothing could be explained, nor narrated during execution) is never accepted: at every
update (against the plan it would explain, the new one for a hard update) and before the
plan is made final (the first preference may not fit the first plan), the session says
why and goes back to the update menu, its first choices the nearest settings that do
explain something.

Updates come as text (``reply("locality=global, corpus=landmark")``) or, from a program
such as a session file, as values (``update({"locality": "region:a, b"})``), so a value
holding a comma or an equals sign stays one value.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping

from navexplain.explanation.dialogue.conflicts import (
    Conflict,
    ConflictKind,
    PlanConflict,
    Suggestion,
    classify_conflict,
    explanation_or_reason,
    plan_conflicts,
    route_arrows,
)
from navexplain.explanation.dialogue.menus import (
    Choice,
    Prompt,
    element_prompt,
    parse_changes,
    parse_element,
    route_summary,
    yes_no_prompt,
)
from navexplain.explanation.dialogue.transcript import Message, Role, State, Turn, UpdateRecord
from navexplain.explanation.errors import PreferenceError, QuestionError, SessionError
from navexplain.explanation.preference import ELEMENTS, Preference
from navexplain.explanation.questions import answer, questions
from navexplain.planning import GridMap, GridMDP, Objective, Plan, TransitionModel, solve

__all__ = ["Message", "Role", "Session", "SessionError", "State", "Turn", "UpdateRecord"]


def _sentence(text: str) -> str:
    """``text`` ending with a full stop, unless it already ends with punctuation."""
    return text if text.endswith((".", "?", "!")) else text + "."


def _not_understood(text: str, prompt: Prompt) -> str:
    opening = f"Sorry, I did not understand '{text}'" if text else "Please choose"
    return f"{opening}; {prompt.valid_replies()}."


class _Rejected(Exception):
    """A reply the current prompt does not accept; its message says why."""


_QUESTION_DONE = Choice("done", "no more questions", aliases=("no", "n"))
#: The question menu's examples (the most informative kinds first), "done" making eight.
_MENU_QUESTIONS = 7
_UPDATE_DONE = Choice("done", "submit the preference as shown")
_UPDATE_CANCEL = Choice("cancel", "keep your current preference, do not update",
                        aliases=("no", "keep"))


class Session:
    """The dialogue for one map: elicit, plan, explain, answer, update, finalize.

    Args:
        grid_map: the map.
        preset: preference elements fixed in advance (``{"objective": "safest"}``); the
            others are elicited with menus. All four given: the dialogue starts with the
            explanation.
        transition_model: the MDP's slip model (default: the paper's 0.8).

    Raises:
        PreferenceError: for an unknown element name or value in ``preset``.
    """

    def __init__(self, grid_map: GridMap, preset: Mapping[str, str] | None = None,
                 transition_model: TransitionModel | None = None) -> None:
        self._mdp = GridMDP(grid_map, transition_model)
        self._draft = {name: parse_element(grid_map, name, value)
                       for name, value in (preset or {}).items()}
        self._solved: dict[Objective, Plan] = {}
        self._plans: list[Plan] = []
        self._preference: Preference | None = None
        self._state = State.ELICIT
        self._element = ""  # the element being chosen in ELICIT and UPDATE_VALUE
        self._pending: tuple[Conflict, tuple[PlanConflict, ...]] | None = None
        self._must_differ = False  # after "not finished", rho' must differ from rho
        self._suggested: tuple[Suggestion, ...] = ()  # offered at the top of the update menu
        self._updates: list[UpdateRecord] = []
        self._messages: list[Message] = []
        self._prompt: Prompt | None = None
        self._turn: list[Message] = []

    # -- what the front ends read ------------------------------------------------------
    @property
    def grid_map(self) -> GridMap:
        """The map of the dialogue."""
        return self._mdp.grid_map

    @property
    def state(self) -> State:
        """What the session waits for."""
        return self._state

    @property
    def prompt(self) -> Prompt | None:
        """The current prompt; None before ``start`` and once finalized."""
        return self._prompt

    @property
    def is_finalized(self) -> bool:
        """Whether the user has stopped updating: the plan is final."""
        return self._state is State.FINALIZED

    @property
    def preference(self) -> Preference | None:
        """The preference in force (None while it is being elicited)."""
        return self._preference

    @property
    def plan(self) -> Plan | None:
        """The plan in force (None while the preference is being elicited)."""
        return self._plans[-1] if self._plans else None

    @property
    def plans(self) -> tuple[Plan, ...]:
        """Every plan adopted, first to last."""
        return tuple(self._plans)

    @property
    def updates(self) -> tuple[UpdateRecord, ...]:
        """Every update submitted, with its conflict kind and answer."""
        return tuple(self._updates)

    @property
    def messages(self) -> tuple[Message, ...]:
        """The transcript: every system message and user reply, in order."""
        return tuple(self._messages)

    @property
    def misfit(self) -> PlanConflict | None:
        """Why the preference in force cannot explain the plan at all, or None when it can.

        While it is not None the plan cannot be made final (see the module's docstring).
        """
        if self._preference is None or not self._plans:
            return None
        return next((clash for clash in plan_conflicts(self.plan, self._preference)
                     if clash.blocking), None)

    # -- driving it ----------------------------------------------------------------------
    def start(self) -> Turn:
        """Greet, and elicit the first missing element (or explain when none is missing)."""
        grid_map = self.grid_map
        self._say(f"Hello. I plan the robot's route on the map '{grid_map.name}' "
                  f"({grid_map.num_rows}x{grid_map.num_cols}) from the start (grid "
                  f"{grid_map.start}) to the destination (grid {grid_map.destination}) and "
                  "explain it the way you prefer.")
        self._next_element()
        return self._end_turn()

    def reply(self, text: str) -> Turn:
        """Take the user's reply to the current prompt and return the system's answer.

        Raises:
            SessionError: when the session is finalized or not started.
        """
        self._check_running()
        handler = {State.ELICIT: self._on_elicit, State.QUESTION: self._on_question,
                   State.OFFER_UPDATE: self._on_offer_update, State.UPDATE: self._on_update,
                   State.UPDATE_VALUE: self._on_update_value,
                   State.CONFIRM: self._on_confirm}[self._state]
        return self._take(" ".join(text.split()), handler)

    def update(self, changes: Mapping[str, str]) -> Turn:
        """Submit changed elements as values, at the update menu (``State.UPDATE``).

        The same as typing ``element=value, ...`` there, except that each value is taken
        whole: a region named ``"a, corpus=landmark"`` stays one locality.

        Raises:
            SessionError: when the session is not at the update menu.
        """
        self._check_running()
        if self._state is not State.UPDATE:
            raise SessionError(f"update() needs the update menu, but the session waits for "
                               f"{self._state.value}")
        text = ", ".join(f"{name}={value}" for name, value in changes.items()) or "done"
        return self._take(text, lambda _: self._apply_changes(self._checked(changes)))

    def _check_running(self) -> None:
        if self._prompt is None:
            raise SessionError("the session is finalized; start a new one" if self.is_finalized
                               else "call start() before reply()")

    def _take(self, text: str, handler: Callable[[str], None]) -> Turn:
        """Record the user's ``text``, let ``handler`` act on it, and end the turn."""
        self._messages.append(Message(Role.USER, text, self._state))
        try:
            handler(text)
        except _Rejected as rejection:
            self._say(str(rejection))
            return self._end_turn(rejected=str(rejection))
        return self._end_turn()

    # -- the states ------------------------------------------------------------------------
    def _on_elicit(self, text: str) -> None:
        self._draft[self._element] = self._element_value(text)
        self._next_element()

    def _on_question(self, text: str) -> None:
        choice = self._prompt.match(text)
        if choice is _QUESTION_DONE:
            self._ask(State.OFFER_UPDATE,
                      yes_no_prompt("Would you like to update your preference?"))
            return
        question = choice.value if choice is not None else text
        if question.isdigit():
            raise _Rejected(f"There is no question {question}; {self._prompt.valid_replies()}.")
        try:
            self._say(answer(question, self.plan, self._preference).text)
        except (QuestionError, PreferenceError) as error:
            raise _Rejected(str(error)) from None
        self._ask_questions(again=True)

    def _on_offer_update(self, text: str) -> None:
        if self._yes(text):
            self._draft = self._preference.to_dict()
            self._ask_update()
        else:
            self._finalize()

    def _on_update(self, text: str) -> None:
        choice = self._prompt.match(text)
        if choice is _UPDATE_CANCEL:
            self._ask(State.OFFER_UPDATE, yes_no_prompt(
                f"Your preference stays {self._preference}. Would you like to update it?"))
        elif choice is _UPDATE_DONE:
            self._submit()
        elif choice is not None and choice.value in ELEMENTS:
            self._element = choice.value
            self._ask(State.UPDATE_VALUE, self._element_prompt())
        elif choice is not None:  # one of the suggested settings
            self._apply_changes(next(dict(suggested.changes) for suggested in self._suggested
                                     if suggested.reply == choice.value))
        elif "=" in text:
            try:
                changes = parse_changes(self.grid_map, text)
            except PreferenceError as error:
                raise _Rejected(_sentence(str(error))) from None
            self._apply_changes(changes)
        else:
            raise _Rejected(_not_understood(text, self._prompt))

    def _on_update_value(self, text: str) -> None:
        self._draft[self._element] = self._element_value(text)
        self._ask_update()

    def _on_confirm(self, text: str) -> None:
        yes = self._yes(text)
        conflict, clashes = self._pending
        self._pending = None
        answered = len(self._messages) - 1  # the user's yes or no
        if yes:
            self._preference = conflict.updated
            if conflict.kind is ConflictKind.HARD:
                self._adopt(self._solve(conflict.updated.objective))
        self._updates.append(UpdateRecord(conflict, yes, clashes, len(self._plans) - 1,
                                          answered))
        # After "no, I have not finished", the next update must change something.
        self._must_differ = not yes and conflict.kind is ConflictKind.NONE
        if not yes:
            self._draft = self._preference.to_dict()
            self._say(conflict.kind.after_no)
            self._ask_update()
        elif conflict.kind is ConflictKind.NONE:
            self._finalize()
        else:
            self._explain()

    # -- steps -----------------------------------------------------------------------------
    def _checked(self, changes: Mapping[str, str]) -> dict[str, str]:
        """``changes`` with each value checked and normalised (``parse_element``)."""
        checked = {}
        for name, value in changes.items():
            try:
                checked[name] = parse_element(self.grid_map, name, value)
            except PreferenceError as error:
                raise _Rejected(_sentence(f"{name}: {error}" if name in ELEMENTS
                                          else str(error))) from None
        return checked

    def _apply_changes(self, changes: Mapping[str, str]) -> None:
        self._draft.update(changes)
        self._submit()

    def _back_to_update(self, misfit: PlanConflict, draft: dict[str, str], then: str) -> None:
        """Return to the update menu with ``draft``, offering ``misfit``'s suggestions."""
        self._draft = draft
        self._ask_update(misfit.suggestions, then)
        raise _Rejected(misfit.message)

    def _next_element(self) -> None:
        missing = [name for name in ELEMENTS if name not in self._draft]
        if missing:
            self._element = missing[0]
            self._ask(State.ELICIT, self._element_prompt())
            return
        self._preference = Preference.parse(**self._draft, grid_map=self.grid_map)
        self._say(f"Your preference: {self._preference}.")
        self._adopt(self._solve(self._preference.objective))
        self._explain()

    def _submit(self) -> None:
        updated = Preference.parse(**self._draft, grid_map=self.grid_map)
        conflict = classify_conflict(self._preference, updated, self.grid_map)
        if self._must_differ and conflict.kind is ConflictKind.NONE:
            self._draft = self._preference.to_dict()
            raise _Rejected(f"That is still your current preference {self._preference}; "
                            "you said you had not finished, so change at least one element.")
        previous = self.plan if conflict.kind is ConflictKind.HARD else None
        clashes = plan_conflicts(self._solve(updated.objective), updated, previous)
        misfit = next((clash for clash in clashes if clash.blocking), None)
        if misfit is not None:
            self._back_to_update(misfit, updated.to_dict(), "This update cannot be used as it "
                                 "is")
        self._pending = (conflict, clashes)
        for clash in clashes:
            self._say(clash.message)
        self._ask(State.CONFIRM,
                  yes_no_prompt(f"{conflict.describe()} {conflict.kind.confirmation}"))

    def _adopt(self, plan: Plan) -> None:
        self._plans.append(plan)
        self._say(f"I planned {plan.objective.phrase}: {route_arrows(plan)} "
                  f"({route_summary(plan)}).",
                  plan=len(self._plans) - 1)

    def _explain(self) -> None:
        """Say the explanation of the plan in force (or why it is empty); ask for questions."""
        explanation, _ = explanation_or_reason(self.plan, self._preference)
        if explanation is None:
            for clash in plan_conflicts(self.plan, self._preference):
                self._say(clash.message)
        else:
            self._say("Explanation:\n" + textwrap.indent(str(explanation), "  "))
        self._ask_questions()

    def _ask_questions(self, again: bool = False) -> None:
        """Offer the questions about the displayed explanation (listed once, then referred to)."""
        try:
            offered = questions(self.plan, self._preference)[:_MENU_QUESTIONS]
        except PreferenceError:  # nothing to ask about an empty explanation
            offered = []
        choices = (*(Choice(question) for question in offered), _QUESTION_DONE)
        example = "e.g. 'What does the robot do in grid 7?'"
        if not offered:
            question = (f"Do you have a question about the plan? Type it ({example}), or press "
                        "Enter (or type done) if you have none.")
        elif again:
            question = (f"Another question? Pick 1 to {len(offered)} from the list above, "
                        "type your own, or press Enter (or type done) if you have none.")
        else:
            question = ("Do you have a question about the plan? Pick one, or type your own "
                        f"({example}).")
        self._ask(State.QUESTION, Prompt(question, choices, typed="a question",
                                         default=_QUESTION_DONE.value,
                                         listed=bool(offered) and not again))

    def _ask_update(self, suggestions: tuple[Suggestion, ...] = (), refused: str = "") -> None:
        """The update menu; after a ``refused`` preference, ``suggestions`` come first."""
        current = self._preference.to_dict()
        self._suggested = suggestions
        choices = tuple(Choice(suggested.reply, f"an explanation of {suggested.num_sentences} "
                               f"sentence{'' if suggested.num_sentences == 1 else 's'}")
                        for suggested in suggestions)
        choices += tuple(Choice(name, f"now {value}" if value == current[name]
                                else f"now {value} (was {current[name]})")
                         for name, value in self._draft.items())
        if refused and suggestions:
            last = f"1 to {len(suggestions)}" if len(suggestions) > 1 else "1"
            question = (f"{refused}: pick {last}, the nearest settings that explain something, "
                        "or change an element.")
        elif refused:
            question = f"{refused}: change an element so that it explains something."
        elif self._draft == current:
            question = ("Which element do you want to change? You can also type changes such "
                        "as 'locality=global, corpus=landmark'.")
        else:
            question = "Change another element, or pick done to submit this preference."
        self._ask(State.UPDATE, Prompt(question,
                         (*choices, _UPDATE_DONE, _UPDATE_CANCEL),
                         typed="changes such as 'locality=global, objective=safest'"))

    def _finalize(self) -> None:
        misfit = self.misfit
        if misfit is not None:
            self._back_to_update(misfit, self._preference.to_dict(),
                                 "The plan cannot be final yet")
        self._state = State.FINALIZED
        self._prompt = None
        self._say(f"The plan is final: {self.plan.objective.phrase}, {route_arrows(self.plan)}. "
                  "The robot will now execute it.")

    # -- helpers ---------------------------------------------------------------------------
    def _solve(self, objective: Objective) -> Plan:
        if objective not in self._solved:
            self._solved[objective] = solve(self._mdp, objective)
        return self._solved[objective]

    def _element_prompt(self) -> Prompt:
        """The menu of the element being chosen; its examples use the other elements."""
        # While eliciting, the elements not chosen yet take their defaults.
        preference = Preference.parse(**self._draft, grid_map=self.grid_map)
        current = self._draft[self._element] if self._preference is not None else None
        return element_prompt(self._element, self._solve, preference, current)

    def _element_value(self, text: str) -> str:
        choice = self._prompt.match(text)
        if choice is not None:
            return choice.value
        if text.isdigit():
            raise _Rejected(f"There is no choice {text}; {self._prompt.valid_replies()}.")
        if self._prompt.typed and text:
            try:
                return parse_element(self.grid_map, self._element, text)
            except PreferenceError as error:
                raise _Rejected(f"{error}; {self._prompt.valid_replies()}.") from None
        raise _Rejected(_not_understood(text, self._prompt))

    def _yes(self, text: str) -> bool:
        choice = self._prompt.match(text)
        if choice is None:
            raise _Rejected(f"Please answer yes or no (you wrote '{text}')." if text
                            else "Please answer yes or no.")
        return choice.value == "yes"

    def _say(self, text: str, plan: int | None = None) -> None:
        message = Message(Role.SYSTEM, text, self._state, plan)
        self._messages.append(message)
        self._turn.append(message)

    def _ask(self, state: State, prompt: Prompt) -> None:
        self._state = state
        self._prompt = prompt

    def _end_turn(self, rejected: str = "") -> Turn:
        if self._prompt is not None:
            self._say(self._prompt.render())
        turn, self._turn = tuple(self._turn), []
        return Turn(turn, self._prompt, rejected)
