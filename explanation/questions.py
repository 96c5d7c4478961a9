"""Questions about a plan and their answers (paper section III-D, and beyond it).

Question kinds (case, extra spaces and the final "?" do not matter; actions and states may
be worded in any corpus, as the displayed sentences word them):

* ``WHY``, the paper's template: "Why does the robot move east rather than take a
  different action in grid 12?" -- answered with the paper's template, then the numbers;
* ``WHY_NOT``: "Why does the robot move east rather than north in grid 12?";
* ``WHAT``: "What does the robot do in grid 7?";
* ``WHEN``: "When does the robot move north?" (on the nominal route);
* ``WHAT_IF_BLOCKED``: "What if grid 13 were blocked?" (re-plans on the changed map).
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass, field

from navexplain.explanation.answers import (
    cell_details,
    contrast_text,
    join_words,
    numbers_text,
    paper_answer,
    state_summary,
)
from navexplain.explanation.contrast import action_outcomes
from navexplain.explanation.corpus import base_form, third_person
from navexplain.explanation.errors import QuestionError, quoted
from navexplain.explanation.explain import Explanation, explain
from navexplain.explanation.phrases import PhraseBook, normalize, phrase_book
from navexplain.explanation.preference import Corpus, Preference
from navexplain.explanation.what_if import blocked_answer
from navexplain.planning import Action, Plan

__all__ = ["EXAMPLE_QUESTIONS", "Answer", "QuestionKind", "answer", "questions"]

#: Shown when a question cannot be parsed.
EXAMPLE_QUESTIONS = (
    "Why does the robot move east rather than take a different action in grid 12?",
    "Why does the robot move east rather than north in grid 12?",
    "What does the robot do in grid 7?",
    "When does the robot move north?",
    "What if grid 13 were blocked?",
)
_MAX_STATES = 3  # states answered in full when a phrase names several


class QuestionKind(enum.Enum):
    """The kinds of question the system answers."""

    WHY = "why"
    WHY_NOT = "why_not"
    WHAT = "what"
    WHEN = "when"
    WHAT_IF_BLOCKED = "what_if_blocked"


@dataclass(frozen=True)
class Answer:
    """An answer: its text, the kind of question, and the numbers behind it (JSON-ready)."""

    text: str
    kind: QuestionKind
    details: dict = field(default_factory=dict)

    def __str__(self) -> str:
        return self.text


def answer(question: str, plan: Plan, preference: Preference) -> Answer:
    """Answer one question about ``plan`` in the words of ``preference.corpus``.

    Raises:
        QuestionError: when the question follows no template, or names a state or an
            action that does not exist; the message gives examples it can answer.

    Example:
        >>> from navexplain.planning import GridMDP, Objective, load_map, solve
        >>> plan = solve(GridMDP(load_map("paper")), Objective.SHORTEST)
        >>> answer("Why does the robot move east rather than take a different action in "
        ...        "grid 12?", plan, Preference()).text.split(", while")[0]
        'The robot moves east in grid 12, because it is part of the optimal robotic plan to \
achieve the shortest route'
    """
    text = normalize(question)
    book = phrase_book(plan)
    for kind, pattern, read in _TEMPLATES:
        match = pattern.match(text)
        if match:
            answer_text, details = read(match.groupdict(), plan, book, preference.corpus,
                                        question)
            return Answer(answer_text, kind, details)
    raise QuestionError(f"cannot read the question {quoted(question.strip())}; questions look "
                        "like: " + " | ".join(EXAMPLE_QUESTIONS))


def _split_tail(book: PhraseBook, text: str, question: str) -> tuple[str, str]:
    """Split "north in grid 12" into an action phrase and the longest place phrase after it."""
    words = text.split()
    for index in range(1, len(words)):
        head, tail = " ".join(words[:index]), " ".join(words[index:])
        cells = book.cells(tail)
        if cells and (any(book.actions(cell, head) for cell in cells if _is_state(book, cell))
                      or not any(_is_state(book, cell) for cell in cells)):
            return head, tail
    raise QuestionError(f"cannot find an action and a state in {quoted(question.strip())} (states "
                        "are worded like 'in grid 12', 'in the landmark'); questions look "
                        "like: " + " | ".join(EXAMPLE_QUESTIONS))


def _is_state(book: PhraseBook, cell: int) -> bool:
    grid_map = book.plan.mdp.grid_map
    return grid_map.is_free(cell) and book.plan.can_reach(cell)


def _cells(book: PhraseBook, place: str) -> list[int]:
    cells = book.cells(place)
    if not cells:
        raise QuestionError(f"no state is called {quoted(place)}; name states as the explanation "
                            "does, e.g. 'in grid 12', 'in the landmark', 'in the start'")
    grid_map = book.plan.mdp.grid_map
    if not grid_map.contains(cells[0]):
        raise QuestionError(f"grid {cells[0]} is not on the map (cells 0 to "
                            f"{grid_map.num_cells - 1})")
    return cells


def _one_cell(book: PhraseBook, place: str) -> int:
    cells = _cells(book, place)
    if len(cells) > 1:
        raise QuestionError(f"{quoted(place)} names {len(cells)} states; name one, e.g. 'What if "
                            f"grid {cells[0]} were blocked?'")
    return cells[0]


def _route_first(book: PhraseBook, cells: list[int]) -> list[int]:
    """The cells on the nominal route when there are any, else all of them."""
    on_route = [cell for cell in cells if book.context.is_on_route(cell)]
    return on_route or cells


def _not_a_state(book: PhraseBook, cell: int) -> str | None:
    """Why ``cell`` has no action to explain, or None when it has one."""
    grid_map = book.plan.mdp.grid_map
    if not grid_map.is_free(cell):
        return f"Grid {cell} is an obstacle: the robot never stands there."
    if not book.plan.can_reach(cell):
        return (f"Grid {cell} is cut off from the destination: the robot cannot reach the "
                "destination from there, so the plan has no action in it.")
    return None


def _why(plan: Plan, book: PhraseBook, corpus: Corpus, action_text: str,
         cells: list[int]) -> tuple[str, dict]:
    states = [cell for cell in cells if _is_state(book, cell)]
    if not states:
        return _not_a_state(book, cells[0]), {"cell": cells[0], "is_state": False}
    matching = _route_first(book, [cell for cell in states
                                   if plan.action(cell) in book.actions(cell, action_text)])
    correction = ""
    if not matching:
        named = [cell for cell in states if book.actions(cell, action_text)]
        if not named:
            raise _unknown_action(action_text)
        matching = named[:1]
        action_words, place_words = book.words(matching[0], corpus)
        correction = (f"The robot does not {base_form(normalize(action_text))} {place_words}; "
                      f"it {action_words} there. ")
    texts, numbers = [], []
    for cell in matching[:_MAX_STATES]:
        template = paper_answer(plan, *book.words(cell, corpus),
                                asked_place=book.question_place(cell, corpus))
        if template not in texts:
            texts.append(template)
        numbers_words = numbers_text(plan, book, cell, corpus)
        if len(matching) > 1:
            numbers_words = f"In grid {cell}, {numbers_words[0].lower()}{numbers_words[1:]}"
        numbers.append(numbers_words)
    more = len(matching) - _MAX_STATES
    tail = [f"({more} more states are worded the same.)"] if more > 0 else []
    text = correction + " ".join(texts + numbers + tail)
    return text, {"objective": plan.objective.value, "crowd_weight": plan.crowd_weight,
                  "states": [cell_details(plan, cell) for cell in matching]}


def _why_not(plan: Plan, book: PhraseBook, corpus: Corpus, action_text: str, foil_text: str,
             cells: list[int]) -> tuple[str, dict]:
    states = [cell for cell in cells if _is_state(book, cell)]
    if not states:
        return _not_a_state(book, cells[0]), {"cell": cells[0], "is_state": False}
    chosen = _route_first(book, [cell for cell in states
                                 if plan.action(cell) in book.actions(cell, action_text)])
    cell = (chosen or states)[0]
    planned = plan.action(cell)
    if planned is Action.STOP:
        return (f"The robot stops {book.words(cell, corpus)[1]}: stopping is the only action "
                "at the destination.", {"cell": cell, "action": "stop", "alternatives": []})
    foils = [a for a in book.actions(cell, foil_text) if a is not planned]
    if not foils:
        if not book.actions(cell, foil_text):
            raise _unknown_action(foil_text)
        raise QuestionError(f"{quoted(foil_text)} is what the robot does in grid {cell}; ask about "
                            "a different action")
    correction = ""
    if not chosen:
        if not book.is_action_phrase(action_text):
            raise _unknown_action(action_text)
        action_words, place_words = book.words(cell, corpus)
        correction = (f"The robot does not {base_form(normalize(action_text))} {place_words}; "
                      f"it {action_words} there. ")
    text = correction + " ".join(contrast_text(plan, book, cell, corpus, foil) for foil in foils)
    details = cell_details(plan, cell)
    details["foils"] = [foil.word for foil in foils]
    return text, details


def _what(plan: Plan, book: PhraseBook, corpus: Corpus, cells: list[int]) -> tuple[str, dict]:
    states = _route_first(book, [cell for cell in cells if _is_state(book, cell)])
    if not states:
        return _not_a_state(book, cells[0]), {"cell": cells[0], "is_state": False}
    texts, details = [], []
    for cell in states[:_MAX_STATES]:
        action_words, place_words = book.words(cell, corpus)
        texts.append(f"The robot {action_words} {place_words}. "
                     f"{state_summary(plan, book, cell)}")
        details.append({**cell_details(plan, cell), "on_route": book.context.is_on_route(cell)})
    return " ".join(texts), {"states": details}


def _when(book: PhraseBook, corpus: Corpus, action_text: str) -> tuple[str, dict]:
    if not book.is_action_phrase(action_text):
        raise _unknown_action(action_text)
    phrase = normalize(action_text)
    verb = phrase.split()[0]
    spoken = third_person(phrase) if third_person(verb) != verb else f"moves {phrase}"
    cells = [step.cell for step in book.context.route
             if step.action in book.actions(step.cell, action_text)]
    places: list[str] = []
    for cell in cells:
        place = book.words(cell, corpus)[1]
        if place not in places:
            places.append(place)
    if not cells:
        text = f"The robot never {spoken} on its nominal route."
    elif len(places) > 1 and all(place.startswith("in grid ") for place in places):
        grids = [place.removeprefix("in grid ") for place in places]
        text = f"The robot {spoken} in grids {join_words(grids)}."
    else:
        text = f"The robot {spoken} {join_words(places)}."
    return text, {"action": phrase, "cells": cells}


def _unknown_action(text: str) -> QuestionError:
    return QuestionError(f"{quoted(text)} is not an action of the robot; say e.g. 'move east', "
                         "'stop', 'turn left', 'go straight' or 'move along the corridor'")


# Readers: (the template's groups, plan, phrase book, corpus, the question as asked) ->
# (answer text, details). The paper's template first: its "take a different action" must not
# be read as a foil.
_Groups = dict[str, str]


def _read_why(groups: _Groups, plan: Plan, book: PhraseBook, corpus: Corpus,
              question: str) -> tuple[str, dict]:
    return _why(plan, book, corpus, groups["action"], _cells(book, groups["place"]))


def _read_why_without_foil(groups: _Groups, plan: Plan, book: PhraseBook, corpus: Corpus,
                           question: str) -> tuple[str, dict]:
    action_text, place_text = _split_tail(book, groups["rest"], question)
    return _why(plan, book, corpus, action_text, _cells(book, place_text))


def _read_why_not(groups: _Groups, plan: Plan, book: PhraseBook, corpus: Corpus,
                  question: str) -> tuple[str, dict]:
    foil, place_text = _split_tail(book, groups["rest"], question)
    return _why_not(plan, book, corpus, groups["action"], foil, _cells(book, place_text))


def _read_what(groups: _Groups, plan: Plan, book: PhraseBook, corpus: Corpus,
               question: str) -> tuple[str, dict]:
    return _what(plan, book, corpus, _cells(book, groups["place"]))


def _read_when(groups: _Groups, plan: Plan, book: PhraseBook, corpus: Corpus,
               question: str) -> tuple[str, dict]:
    return _when(book, corpus, groups["action"])


def _read_what_if(groups: _Groups, plan: Plan, book: PhraseBook, corpus: Corpus,
                  question: str) -> tuple[str, dict]:
    return blocked_answer(plan, _one_cell(book, groups["place"]))


_WHY = r"^why (?:does|did|do|would|will) the robot "
_TEMPLATES = (
    (QuestionKind.WHY, re.compile(
        _WHY + r"(?P<action>.+?) (?:rather than|instead of) (?:take|taking) "
        r"(?:a |any )?(?:different|other) actions? (?P<place>.+)$"), _read_why),
    (QuestionKind.WHY_NOT, re.compile(
        _WHY + r"(?P<action>.+?) (?:rather than|instead of) (?P<rest>.+)$"), _read_why_not),
    (QuestionKind.WHY, re.compile(_WHY + r"(?P<rest>.+)$"), _read_why_without_foil),
    (QuestionKind.WHAT, re.compile(
        r"^what (?:does|did|will|would) the robot do (?P<place>.+)$"), _read_what),
    (QuestionKind.WHEN, re.compile(
        r"^when (?:does|did|will|would) the robot (?P<action>.+)$"), _read_when),
    (QuestionKind.WHAT_IF_BLOCKED, re.compile(
        r"^what if (?P<place>.+?) (?:were|was|is|became|got|gets) "
        r"(?:blocked|an obstacle|closed)$"), _read_what_if),
)


def questions(plan: Plan, preference: Preference) -> list[str]:
    """The questions one can ask about the current explanation (the study offered a list).

    One paper-template question per sentence, worded in the preference's corpus, then one
    of each other kind. Every question listed is one ``answer`` can answer.

    Raises:
        PreferenceError: when the preference does not fit the plan (see ``explain``).
    """
    explanation = explain(plan, preference)
    book = phrase_book(plan)
    listed: list[str] = []

    def offer(question: str) -> None:
        if question not in listed:
            listed.append(question)

    for sentence in explanation.sentences:
        offer(f"Why does the robot {base_form(sentence.action_words)} rather than take a "
              f"different action {book.question_place(sentence.state, preference.corpus)}?")
    cell = _focus(explanation, book)
    action_words, _ = book.words(cell, preference.corpus)
    place_words = book.question_place(cell, preference.corpus)
    others = sorted((o for o in action_outcomes(plan, cell) if o.action is not plan.action(cell)),
                    key=lambda outcome: (outcome.blocked, outcome.expected_cost))
    if others:  # the runner-up action as the foil, a move that does not bump if there is one
        foil = others[0].action
        foil_words = base_form(book.words(cell, preference.corpus, foil)[0])
        if preference.corpus is Corpus.CONCRETE:
            foil_words = foil.word
        elif foil_words == base_form(action_words) or others[0].blocked:
            foil_words = f"move {foil.word}"
        offer(f"Why does the robot {base_form(action_words)} rather than {foil_words} "
              f"{place_words}?")
    offer(f"When does the robot {base_form(action_words)}?")
    slipped_into = [next_cell for step in book.context.route[:-1]
                    for next_cell in plan.mdp.successor_distribution(step.cell, step.action)
                    if not book.context.is_on_route(next_cell)]
    if slipped_into:
        # In the corpus's words when they name that one state ("next to the lobby").
        place = book.question_place(slipped_into[0], preference.corpus)
        if book.cells(place) != [slipped_into[0]]:
            place = f"in grid {slipped_into[0]}"
        offer(f"What does the robot do {place}?")
    plain = [step.cell for step in book.context.route[1:-1]
             if plan.mdp.grid_map.place_name(step.cell) is None]
    if plain:
        offer(f"What if grid {plain[-1]} were blocked?")
    return listed


def _focus(explanation: Explanation, book: PhraseBook) -> int:
    """The state the listed why-not and when questions ask about.

    The first turn of the explanation (the move differs from the heading on arriving: a
    decision a user is likely to wonder about), preferring one its corpus words as a turn
    ("turns into the alleyway"; the landmark corpus does not at named places), else its
    first move after setting off
    ("When does the robot go straight?", not "... set off north?"), else the start.
    """
    moving = [s for s in explanation.sentences if s.action is not Action.STOP]
    turning = [s for s in moving if s.heading not in (None, Action.STOP, s.action)]
    worded_as_turns = [s for s in turning if s.action_words.startswith("turns")]
    under_way = [s for s in moving if s.heading is not None]
    chosen = (worded_as_turns or turning or under_way or moving)[:1]
    return chosen[0].state if chosen else book.context.route[0].cell
