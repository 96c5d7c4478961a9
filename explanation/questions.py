"""Questions about a plan and their answers (paper section III-D, and beyond it).

A question is read by the grammar of ``navexplain.explanation.grammar`` (case,
punctuation, "grid"/"cell"/bare numbers, compass words in every corpus, left/right/
straight relative to the robot's heading, the displayed sentences' own words), then
answered from the plan's numbers (``contrast``, ``counterfactual``, ``what_if``). The kinds
(``QuestionKind``), one example each:

* ``WHY``, the paper's template: "Why does the robot move east rather than take a
  different action in grid 12?" -- answered with the paper's template (or, where another
  action is equally good, with the tie and its tie-break), then the numbers; "Why east?"
  asks about the first state where the robot moves east;
* ``WHY_NOT``: "Why does the robot move east rather than north in grid 12?", "Why not go
  north at 12?", "Why doesn't the robot turn left in grid 22?";
* ``WHY_LONG_WAY``, ``WHY_AVOID_CROWD``, ``WHY_THROUGH_CROWD``: "Why does the robot take
  the long way?", "Why avoid the red cells?", "Why go through the crowd?" -- against the
  shortest or the safest plan;
* ``WHY_THROUGH``, ``WHY_NOT_THROUGH``: "Why is the robot going through grid 13?", "Why not
  through grid 11?" -- against the best plan around or through that cell;
* ``WHAT``: "What does the robot do in grid 7?"; ``WHERE_NEXT``: "Where does the robot go
  after grid 12?"; ``WHEN``: "When does the robot move north?";
* ``WHAT_IF_BLOCKED``: "What if grid 13 were blocked?" (re-plans on the changed map);
* ``HOW_LONG``, ``HOW_LIKELY``, ``HOW_MANY_CROWDED``: "How long will it take?", "How likely
  is it to arrive within 12 steps?", "How many crowded cells does it enter?".

Every answer is an ``Answer``: the asked fact, the foil, their expected costs, whether they
tie, the kind, the numbers (``details``), and the text worded last in the user's corpus.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from navexplain.explanation import counterfactual
from navexplain.explanation.answers import (
    amount,
    cell_details,
    contrast_text,
    numbers_text,
    state_summary,
    tied_names,
    why_answer,
)
from navexplain.explanation.contrast import action_outcomes, tied
from navexplain.explanation.corpus import base_form, third_person
from navexplain.explanation.errors import QuestionError, quoted
from navexplain.explanation.explain import Explanation, explain
from navexplain.explanation.grammar import DIFFERENT, Query, QuestionKind, parse, refusal
from navexplain.explanation.landmark_words import area_of
from navexplain.explanation.phrases import PhraseBook, normalize, phrase_book
from navexplain.explanation.preference import Corpus, Preference
from navexplain.explanation.what_if import blocked_answer
from navexplain.explanation.words import (
    cells_text,
    join_words,
    number_word,
    robot_clause,
    robot_sentence,
)
from navexplain.planning import Action, Objective, Plan, reach_probability, route_statistics

__all__ = ["Answer", "QuestionKind", "answer", "questions"]

_MAX_STATES = 3  # states answered in full when a phrase names several


@dataclass(frozen=True)
class Answer:
    """An answer as a structure, worded last.

    Attributes:
        text: the answer in the user's corpus.
        kind: the kind of question.
        details: the numbers behind it, JSON-ready.
        fact: what the plan does, as asked about ("moves east in grid 12"), "" if none.
        foil: the alternative compared with ("moving north", "the best route around grid
            13"), "" if none.
        fact_cost: the fact's expected cost under the plan's measure, None if none.
        foil_cost: the foil's, None if none (or it cannot reach the destination).
        tie: whether the two are equally good (``contrast.tied``).
    """

    text: str
    kind: QuestionKind
    details: dict = field(default_factory=dict)
    fact: str = ""
    foil: str = ""
    fact_cost: float | None = None
    foil_cost: float | None = None
    tie: bool = False

    def to_dict(self) -> dict:
        """The structure, JSON-ready."""
        return {"kind": self.kind.value, "text": self.text, "fact": self.fact,
                "foil": self.foil, "fact_cost": self.fact_cost, "foil_cost": self.foil_cost,
                "tie": self.tie, "details": self.details}

    def __str__(self) -> str:
        return self.text


def answer(question: str, plan: Plan, preference: Preference) -> Answer:
    """Answer one question about ``plan`` in the words of ``preference.corpus``.

    Raises:
        QuestionError: one line saying what was understood, what is missing and an
            example of the closest form that works.

    Example:
        >>> from navexplain.planning import GridMDP, Objective, load_map, solve
        >>> plan = solve(GridMDP(load_map("paper")), Objective.SHORTEST)
        >>> answer("Why does the robot move east rather than take a different action in "
        ...        "grid 12?", plan, Preference()).text.split(", while")[0]
        'The robot moves east in grid 12, because it is part of the optimal robotic plan to \
achieve the shortest route'
        >>> answer("how long will it take", plan, Preference()).kind.value
        'how_long'
    """
    book = phrase_book(plan)
    query = parse(question, book)
    return _HANDLERS[query.kind](_Asked(plan, book, preference.corpus, question, query))


@dataclass(frozen=True)
class _Asked:
    """Everything a handler needs: the plan, its phrase book, the corpus, the question."""

    plan: Plan
    book: PhraseBook
    corpus: Corpus
    question: str
    query: Query

    def refuse(self, understood: str, missing: str, example: str) -> QuestionError:
        return QuestionError(refusal(self.question, understood, missing, example))


def _is_state(book: PhraseBook, cell: int) -> bool:
    grid_map = book.plan.mdp.grid_map
    return grid_map.is_free(cell) and book.plan.can_reach(cell)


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


def _no_state(asked: _Asked, cell: int) -> Answer:
    return Answer(_not_a_state(asked.book, cell), asked.query.kind,
                  {"cell": cell, "is_state": False})


def _unknown_action(asked: _Asked, text: str) -> QuestionError:
    return asked.refuse("a why-question" if asked.query.kind is not QuestionKind.WHEN
                        else "a when-question",
                        f"an action of the robot ({quoted(text)} is none)",
                        "Why does the robot move east in grid 12?")


def _where_it_does(asked: _Asked, action_text: str) -> list[int]:
    """The route states where the plan's action is named by ``action_text`` (first first)."""
    book = asked.book
    return [step.cell for step in book.context.route
            if step.action in book.actions(step.cell, action_text)]


def _fact_words(asked: _Asked, cell: int) -> str:
    """The template's words ("moves east in grid 12") for the plan's action in ``cell``."""
    return robot_clause(*asked.book.words(cell, asked.corpus)).removeprefix("The robot ")


def _why(asked: _Asked) -> Answer:
    plan, book, corpus, query = asked.plan, asked.book, asked.corpus, asked.query
    action_text = query.action
    if not query.cells:  # "why east?": the first route state where the robot does it
        cells = _where_it_does(asked, action_text)
        if not cells:
            if not book.is_action_phrase(action_text):
                raise _unknown_action(asked, action_text)
            return Answer(f"The robot never {_spoken(action_text)} on its nominal route.",
                          QuestionKind.WHY, {"action": action_text, "cells": []})
        cells = cells[:1]
    else:
        cells = list(query.cells)
    states = [cell for cell in cells if _is_state(book, cell)]
    if not states:
        return _no_state(asked, cells[0])
    matching = _route_first(book, [cell for cell in states
                                   if plan.action(cell) in book.actions(cell, action_text)])
    correction = ""
    if not matching:
        named = [cell for cell in states if book.actions(cell, action_text)]
        if not named:
            raise _unknown_action(asked, action_text)
        matching = named[:1]
        action_words, place_words = book.words(matching[0], corpus)
        correction = (f"The robot does not {base_form(normalize(action_text))} {place_words}; "
                      f"it {action_words} there. ")
    texts, numbers = [], []
    for cell in matching[:_MAX_STATES]:
        template = why_answer(plan, book, cell, corpus)
        if template not in texts:
            texts.append(template)
        numbers_words = numbers_text(plan, book, cell, corpus)
        if len(matching) > 1:
            numbers_words = f"In grid {cell}, {numbers_words[0].lower()}{numbers_words[1:]}"
        numbers.append(numbers_words)
    more = len(matching) - _MAX_STATES
    tail = [f"({more} more states are worded the same.)"] if more > 0 else []
    first = matching[0]
    tie = bool(tied_names(plan, book, first, corpus))
    return Answer(correction + " ".join(texts + numbers + tail), QuestionKind.WHY,
                  {"objective": plan.objective.value, "crowd_weight": plan.crowd_weight,
                   "states": [cell_details(plan, cell) for cell in matching]},
                  fact=_fact_words(asked, first), foil=DIFFERENT,
                  fact_cost=_outcome(plan, first, plan.action(first)).expected_cost,
                  tie=tie)


def _outcome(plan: Plan, cell: int, action: Action):
    return next(o for o in action_outcomes(plan, cell) if o.action is action)


def _why_not(asked: _Asked) -> Answer:
    plan, book, corpus, query = asked.plan, asked.book, asked.corpus, asked.query
    action_text, foil_text = query.action, query.foil
    cells = list(query.cells) or _foil_states(asked)
    states = [cell for cell in cells if _is_state(book, cell)]
    if not states:
        return _no_state(asked, cells[0])
    chosen = (_route_first(book, [cell for cell in states
                                  if plan.action(cell) in book.actions(cell, action_text)])
              if action_text else _route_first(book, states))
    cell = (chosen or states)[0]
    planned = plan.action(cell)
    if planned is Action.STOP:
        return Answer(f"The robot stops {book.words(cell, corpus)[1]}: stopping is the only "
                      "action at the destination.", QuestionKind.WHY_NOT,
                      {"cell": cell, "action": "stop", "alternatives": []},
                      fact=_fact_words(asked, cell))
    named = book.actions(cell, foil_text)
    foils = [a for a in named if a is not planned]
    if not foils:
        if not named:
            raise asked.refuse(f"a why-not question about grid {cell}",
                               f"an action of the robot there ({quoted(foil_text)} is none)",
                               f"Why does the robot move {planned.word} rather than "
                               f"{planned.left.word} in grid {cell}?")
        if action_text:  # "why east rather than east": no alternative to compare
            raise asked.refuse(f"a why-not question about grid {cell}",
                               f"an alternative ({quoted(foil_text)} is what the robot does "
                               "there)", f"Why does the robot move {planned.word} rather than "
                               f"{planned.left.word} in grid {cell}?")
        return Answer(f"It does: the robot {_fact_words(asked, cell)}.",
                      QuestionKind.WHY_NOT, cell_details(plan, cell),
                      fact=_fact_words(asked, cell))
    correction = ""
    if action_text and not chosen:
        if not book.is_action_phrase(action_text):
            raise _unknown_action(asked, action_text)
        action_words, place_words = book.words(cell, corpus)
        correction = (f"The robot does not {base_form(normalize(action_text))} {place_words}; "
                      f"it {action_words} there. ")
    text = correction + " ".join(contrast_text(plan, book, cell, corpus, foil) for foil in foils)
    details = cell_details(plan, cell)
    details["foils"] = [foil.word for foil in foils]
    mine, theirs = _outcome(plan, cell, planned), _outcome(plan, cell, foils[0])
    return Answer(text, QuestionKind.WHY_NOT, details, fact=_fact_words(asked, cell),
                  foil=foils[0].word, fact_cost=mine.expected_cost,
                  foil_cost=theirs.expected_cost if theirs.can_reach else None,
                  tie=theirs.is_tied)


def _foil_states(asked: _Asked) -> list[int]:
    """For "why not go north?" without a place: the route state where that move comes closest.

    Among the route states where the phrase names a move other than the plan's (and, with
    an action asked, where the plan does that action), the one where the foil's expected
    cost is nearest the plan's: the decision most worth explaining.
    """
    plan, book, query = asked.plan, asked.book, asked.query
    candidates = []
    for step in book.context.route[:-1]:
        if query.action and step.action not in book.actions(step.cell, query.action):
            continue
        outcomes = {o.action: o for o in action_outcomes(plan, step.cell)}
        for foil in book.actions(step.cell, query.foil):
            if foil is not step.action and not outcomes[foil].blocked:
                gap = outcomes[foil].expected_cost - outcomes[step.action].expected_cost
                candidates.append((gap, book.context.position[step.cell], step.cell))
    if not candidates:
        if not book.is_action_phrase(query.foil):
            raise asked.refuse("a why-not question", f"an action of the robot "
                               f"({quoted(query.foil)} is none)", "Why not move north?")
        raise asked.refuse(f"a why-not question about {quoted(query.foil)}",
                           "a state where the robot could do that instead (name one)",
                           "Why not move north in grid 12?")
    return [min(candidates)[2]]


def _what(asked: _Asked) -> Answer:
    plan, book, corpus = asked.plan, asked.book, asked.corpus
    cells = list(asked.query.cells)
    states = _route_first(book, [cell for cell in cells if _is_state(book, cell)])
    if not states:
        return _no_state(asked, cells[0])
    texts, details = [], []
    for cell in states[:_MAX_STATES]:
        action_words, place_words = book.words(cell, corpus)
        texts.append(f"{robot_sentence(action_words, place_words)} "
                     f"{state_summary(plan, book, cell)}")
        details.append({**cell_details(plan, cell), "on_route": book.context.is_on_route(cell)})
    return Answer(" ".join(texts), QuestionKind.WHAT, {"states": details},
                  fact=_fact_words(asked, states[0]))


def _spoken(action_text: str) -> str:
    """The phrase in the third person: "move north" -> "moves north", "north" -> "moves north"."""
    phrase = normalize(action_text)
    verb = phrase.split()[0]
    return third_person(phrase) if third_person(verb) != verb else f"moves {phrase}"


def _when(asked: _Asked) -> Answer:
    book, corpus, action_text = asked.book, asked.corpus, asked.query.action
    spoken = _spoken(action_text)
    cells = _where_it_does(asked, action_text)
    places: list[str] = []
    for cell in cells:
        place = book.words(cell, corpus)[1]
        if place not in places:
            places.append(place)
    if not cells:
        text = f"The robot never {spoken} on its nominal route."
    elif len(places) > 1 and all(place.startswith("in grid ") for place in places):
        grids = [place.removeprefix("in grid ") for place in places]
        text = robot_sentence(spoken, f"in grids {join_words(grids)}")
    else:
        text = robot_sentence(spoken, join_words(places))
    return Answer(text, QuestionKind.WHEN, {"action": normalize(action_text), "cells": cells})


def _what_if(asked: _Asked) -> Answer:
    text, details = blocked_answer(asked.plan, asked.query.cells[0])
    return Answer(text, QuestionKind.WHAT_IF_BLOCKED, details)


def _where_next(asked: _Asked) -> Answer:
    plan, book = asked.plan, asked.book
    cell = _route_first(book, list(asked.query.cells))[0]
    if not _is_state(book, cell):
        return _no_state(asked, cell)
    if plan.mdp.is_terminal(cell):
        return Answer(f"{_place(asked, cell, capital=True)} is the destination: the robot stops "
                      "there.", QuestionKind.WHERE_NEXT, {"cell": cell, "next": None},
                      fact=_fact_words(asked, cell))
    action = plan.action(cell)
    target = plan.mdp.move(cell, action)
    where = "" if book.context.is_on_route(cell) else " (off the nominal route)"
    text = (f"The robot {_fact_words(asked, cell)}{where}, so it goes on to "
            f"{_place(asked, target)} unless it slips.")
    return Answer(text, QuestionKind.WHERE_NEXT,
                  {"cell": cell, "action": action.word, "next": target,
                   "on_route": book.context.is_on_route(cell),
                   "next_distribution": {str(c): p for c, p in
                                         plan.mdp.successor_distribution(cell, action).items()}},
                  fact=_fact_words(asked, cell))


def _place(asked: _Asked, cell: int, capital: bool = False) -> str:
    """A cell as a noun phrase in the corpus: "grid 13", "the landmark", "the highway"."""
    grid_map = asked.plan.mdp.grid_map
    if asked.corpus is Corpus.LANDMARK:
        name = grid_map.place_name(cell)
        words = name if name is not None else f"{area_of(grid_map, cell).noun} (grid {cell})"
    else:
        words = f"grid {cell}"
    return words[:1].upper() + words[1:] if capital else words


def _how_long(asked: _Asked) -> Answer:
    plan = asked.plan
    statistics = route_statistics(plan.mdp, plan.policy)
    moves = statistics.nominal_steps
    text = (f"Without slips the robot takes {amount(moves, 'move')} to reach the destination; "
            f"with slips it takes {amount(statistics.expected_steps, 'step')} on average.")
    return Answer(text, QuestionKind.HOW_LONG,
                  {"nominal_steps": moves, "expected_steps": statistics.expected_steps},
                  fact=f"{moves} moves")


def _how_likely(asked: _Asked) -> Answer:
    plan, steps = asked.plan, asked.query.steps
    probability = reach_probability(plan.mdp, plan.policy, steps)
    moves = route_statistics(plan.mdp, plan.policy).nominal_steps
    if probability <= 0:
        chance = "cannot reach the destination"
    elif probability >= 1 - 5e-5:
        chance = "is certain to reach the destination"
    else:
        chance = f"reaches the destination with probability {probability:.2f} ({probability:.0%})"
    text = (f"Within {amount(steps, 'step')} the robot {chance}; its nominal route takes "
            f"{amount(moves, 'move')}.")
    return Answer(text, QuestionKind.HOW_LIKELY,
                  {"steps": steps, "probability": probability, "nominal_steps": moves})


def _how_many_crowded(asked: _Asked) -> Answer:
    plan = asked.plan
    option = counterfactual.planned(plan)
    crowded = option.crowded_cells(plan.mdp.grid_map)
    count = ("no crowded cells" if not crowded else
             f"{number_word(len(crowded))} crowded cell{'s' * (len(crowded) != 1)} "
             f"({cells_text(crowded)})")
    text = (f"The nominal route enters {count}; with slips the robot makes "
            f"{amount(option.expected_crowded, 'crowded entry', 'crowded entries')} on average.")
    return Answer(text, QuestionKind.HOW_MANY_CROWDED,
                  {"crowded_cells": list(crowded), "expected_crowded": option.expected_crowded})


def _measure_words(plan: Plan) -> str:
    weight = plan.crowd_weight
    if weight == 0:
        return "counting steps"
    return f"counting each crowded entry as {weight:g} extra step{'s' * (weight != 1)}"


def _option_words(plan: Plan, option: counterfactual.RouteOption) -> str:
    """"12 moves (on average 13.49 steps and 0.16 crowded entries)"."""
    return (f"{amount(option.moves, 'move')} (on average "
            f"{amount(option.expected_steps, 'step')} and "
            f"{amount(option.expected_crowded, 'crowded entry', 'crowded entries')})")


def _crowded_words(cells: tuple[int, ...]) -> str:
    """"grids 13 and 8", or for many "twelve crowded cells"."""
    return cells_text(cells) if len(cells) <= 3 else f"{number_word(len(cells))} crowded cells"


def _compare(asked: _Asked, kind: QuestionKind, fact: str, foil: str,
             other: counterfactual.RouteOption | None, reason: str = "") -> Answer:
    """The plan against ``other`` (the best plan doing the opposite), under the plan's measure."""
    plan = asked.plan
    mine = counterfactual.planned(plan)
    goal = f"{plan.objective.phrase} ({_measure_words(plan)})"
    details = {"plan": mine.to_dict(), "alternative": other.to_dict() if other else None}
    if other is None:
        return Answer(f"The robot {fact} because {foil} cannot reach the destination: there is "
                      "no such way.", kind, details, fact=fact, foil=foil,
                      fact_cost=mine.cost)
    tie = tied(other.cost, mine.cost, plan.error_bound)
    head = (f"The robot {fact}: its route takes {_option_words(plan, mine)}, while {foil} "
            f"would take {_option_words(plan, other)}")
    if tie:
        text = (f"{head}. The two are equally good for {goal}, an expected cost of "
                f"{mine.cost:.2f} either way; the plan's tie-break chose this one.")
    elif other.cost < mine.cost:
        text = (f"{head}. That would in fact cost less for {goal}: {other.cost:.2f} against "
                f"{mine.cost:.2f}, so this plan is not optimal.")
    else:
        text = (f"{head}{reason}. For {goal} that is an expected cost of {other.cost:.2f} "
                f"instead of {mine.cost:.2f}.")
    return Answer(text, kind, details, fact=fact, foil=foil, fact_cost=mine.cost,
                  foil_cost=other.cost, tie=tie)


def _why_long_way(asked: _Asked) -> Answer:
    plan = asked.plan
    mine = counterfactual.planned(plan)
    shortest = counterfactual.for_objective(plan, Objective.SHORTEST)
    if shortest.moves >= mine.moves:
        return Answer(f"The robot already takes a shortest route: {amount(mine.moves, 'move')} "
                      "without slips; no route to the destination is shorter.",
                      QuestionKind.WHY_LONG_WAY, {"plan": mine.to_dict(),
                                                  "alternative": shortest.to_dict()},
                      fact=f"takes {mine.moves} moves", fact_cost=mine.cost)
    grid_map = plan.mdp.grid_map
    crowded = len(shortest.crowded_cells(grid_map))
    reason = (f" and enter {number_word(crowded)} crowded cell{'s' * (crowded != 1)} on its "
              f"way" if crowded else "")
    return _compare(asked, QuestionKind.WHY_LONG_WAY, "takes a longer route",
                    "the shortest route", shortest, reason)


def _why_avoid_crowd(asked: _Asked) -> Answer:
    plan = asked.plan
    mine = counterfactual.planned(plan)
    grid_map = plan.mdp.grid_map
    crowded = mine.crowded_cells(grid_map)
    if crowded:
        return Answer(f"It does not avoid the crowd: its nominal route enters "
                      f"{cells_text(crowded)}, which {'is' if len(crowded) == 1 else 'are'} "
                      "crowded.", QuestionKind.WHY_AVOID_CROWD, {"crowded_cells": list(crowded)},
                      fact=f"enters {cells_text(crowded)}")
    shortest = counterfactual.for_objective(plan, Objective.SHORTEST)
    if not shortest.crowded_cells(grid_map):
        return Answer("The robot's route enters no crowded cell, and neither does the shortest "
                      "route: the crowd is not in the way.", QuestionKind.WHY_AVOID_CROWD,
                      {"plan": mine.to_dict(), "alternative": shortest.to_dict()},
                      fact="avoids the crowded cells")
    return _compare(asked, QuestionKind.WHY_AVOID_CROWD, "keeps out of the crowded cells",
                    f"the shortest route, through "
                    f"{_crowded_words(shortest.crowded_cells(grid_map))},",
                    shortest)


def _why_through_crowd(asked: _Asked) -> Answer:
    plan = asked.plan
    mine = counterfactual.planned(plan)
    grid_map = plan.mdp.grid_map
    crowded = mine.crowded_cells(grid_map)
    if not crowded:
        return Answer("The robot's nominal route enters no crowded cell.",
                      QuestionKind.WHY_THROUGH_CROWD, {"crowded_cells": []},
                      fact="avoids the crowded cells")
    safest = counterfactual.for_objective(plan, Objective.SAFEST)
    foil = ("the safest route" + (f", through {_crowded_words(safest.crowded_cells(grid_map))},"
                                  if safest.crowded_cells(grid_map) else ", around the crowd,"))
    return _compare(asked, QuestionKind.WHY_THROUGH_CROWD,
                    f"goes through {_crowded_words(crowded)}", foil, safest)


def _why_through(asked: _Asked) -> Answer:
    plan, book = asked.plan, asked.book
    cell = asked.query.cells[0]
    if not book.context.is_on_route(cell):  # "The robot does not go through grid 13: ..."
        return _why_not_through(asked)
    if cell in (plan.mdp.grid_map.start, plan.mdp.grid_map.destination):
        role = "start" if cell == plan.mdp.grid_map.start else "destination"
        return Answer(f"Grid {cell} is the {role}: every route passes it.",
                      QuestionKind.WHY_THROUGH, {"cell": cell}, fact=f"passes grid {cell}")
    where = _place(asked, cell)
    return _compare(asked, QuestionKind.WHY_THROUGH, f"goes through {where}",
                    f"the best route around {where}", counterfactual.around(plan, cell))


def _why_not_through(asked: _Asked) -> Answer:
    plan, book = asked.plan, asked.book
    cell = asked.query.cells[0]
    if not _is_state(book, cell):
        return _no_state(asked, cell)
    if book.context.is_on_route(cell):
        return Answer(f"The robot's nominal route does go through {_place(asked, cell)}.",
                      QuestionKind.WHY_NOT_THROUGH, {"cell": cell, "on_route": True},
                      fact=f"goes through grid {cell}")
    where = _place(asked, cell)
    result = _compare(asked, QuestionKind.WHY_NOT_THROUGH, f"does not go through {where}",
                      f"the best route through {where}", counterfactual.through(plan, cell))
    return Answer(result.text, result.kind, {**result.details, "cell": cell},
                  result.fact, result.foil, result.fact_cost, result.foil_cost, result.tie)


_HANDLERS = {
    QuestionKind.WHY: _why, QuestionKind.WHY_NOT: _why_not, QuestionKind.WHAT: _what,
    QuestionKind.WHEN: _when, QuestionKind.WHAT_IF_BLOCKED: _what_if,
    QuestionKind.WHERE_NEXT: _where_next, QuestionKind.HOW_LONG: _how_long,
    QuestionKind.HOW_LIKELY: _how_likely, QuestionKind.HOW_MANY_CROWDED: _how_many_crowded,
    QuestionKind.WHY_LONG_WAY: _why_long_way, QuestionKind.WHY_AVOID_CROWD: _why_avoid_crowd,
    QuestionKind.WHY_THROUGH_CROWD: _why_through_crowd, QuestionKind.WHY_THROUGH: _why_through,
    QuestionKind.WHY_NOT_THROUGH: _why_not_through,
}


def questions(plan: Plan, preference: Preference) -> list[str]:
    """The kinds of question one can ask about the current explanation, one example each.

    Worded in the preference's corpus, the most informative first: why the robot turns
    where it first turns (the paper's template), why not the runner-up there, why through
    (or around) a crowded cell, then where next, what if blocked, how long, how likely,
    how many crowded cells, when. Every question listed is one ``answer`` can answer.

    Raises:
        PreferenceError: when the preference does not fit the plan (see ``explain``).
    """
    explanation = explain(plan, preference, verbatim=True)  # the states, one by one
    book = phrase_book(plan)
    corpus = preference.corpus
    listed: list[str] = []

    def offer(question: str) -> None:
        if question not in listed:
            listed.append(question)

    cell = _focus(explanation, book)
    action_words, _ = book.words(cell, corpus)
    place_words = book.question_place(cell, corpus)
    offer(f"Why does the robot {base_form(action_words)} rather than take a different action "
          f"{place_words}?")
    others = sorted((o for o in action_outcomes(plan, cell) if o.action is not plan.action(cell)),
                    key=lambda outcome: (outcome.blocked, outcome.expected_cost))
    if others:  # the runner-up action as the foil, a move that does not bump if there is one
        foil = others[0].action
        foil_words = base_form(book.words(cell, corpus, foil)[0])
        if corpus is Corpus.CONCRETE:
            foil_words = foil.word
        elif foil_words == base_form(action_words) or others[0].blocked:
            foil_words = f"move {foil.word}"
        offer(f"Why does the robot {base_form(action_words)} rather than {foil_words} "
              f"{place_words}?")
    route = list(book.context.cells)
    grid_map = plan.mdp.grid_map
    crowded = [c for c in route if grid_map.is_crowded(c)]
    if crowded:
        offer(f"Why does the robot go through grid {crowded[0]}?")
    elif any(grid_map.is_crowded(c) for c in range(grid_map.num_cells)):
        offer("Why does the robot avoid the crowded cells?")
    if plan.objective is not Objective.SHORTEST:
        offer("Why does the robot take the long way?")
    plain = [c for c in route[1:-1] if grid_map.place_name(c) is None]
    if len(route) > 1:
        offer(f"Where does the robot go after grid {route[0]}?")
    if plain:
        offer(f"What if grid {plain[-1]} were blocked?")
    offer("How long will it take?")
    moves = len(route) - 1
    offer(f"How likely is the robot to arrive within {moves + 2} steps?")
    offer("How many crowded cells does the robot enter?")
    offer(f"When does the robot {base_form(action_words)}?")
    return listed


def _focus(explanation: Explanation, book: PhraseBook) -> int:
    """The state the listed why and why-not questions ask about.

    The first turn of the explanation (the move differs from the heading on arriving: a
    decision a user is likely to wonder about), preferring one its corpus words as a turn
    ("turns into the alleyway"; the landmark corpus does not at named places), else its
    first move after setting off, else the start.
    """
    moving = [s for s in explanation.sentences if s.action is not Action.STOP]
    turning = [s for s in moving if s.heading not in (None, Action.STOP, s.action)]
    worded_as_turns = [s for s in turning if s.action_words.startswith("turns")]
    under_way = [s for s in moving if s.heading is not None]
    chosen = (worded_as_turns or turning or under_way or moving)[:1]
    return chosen[0].state if chosen else book.context.route[0].cell
