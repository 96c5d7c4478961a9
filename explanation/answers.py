"""The texts of the answers: the paper's contrastive template and the numbers behind it.

The paper's answer template (section III-D), instantiated with the corpus's words:

    "The robot <action> <state>, because it is part of the optimal robotic plan to achieve
    the <objective>, while taking a different action <state> cannot guarantee the
    <objective>."

The "cannot guarantee" clause is said only where it is true: where another action is
equally good (``contrast.tied``: within the solver's error bound, or the same to the two
decimals shown) the answer says so, with the tie-break that chose the plan's action; for a
plan that is not optimal (a policy evaluated from outside) a cheaper action is named, with
by how much.

The numbers come from ``navexplain.explanation.contrast`` (one-step lookahead on the exact policy
values), rounded to two decimals in the text and exact in ``Answer.details``.
"""

from __future__ import annotations

import math

from navexplain.explanation.contrast import ActionOutcome, action_outcomes, policy_expectations
from navexplain.explanation.corpus import blocker, gerund
from navexplain.explanation.phrases import PhraseBook
from navexplain.explanation.preference import Corpus
from navexplain.explanation.words import join_words, robot_clause
from navexplain.planning import Action, Plan
from navexplain.planning.solver import TIE_TOLERANCE

__all__ = ["alternative_names", "amount", "cell_details", "contrast_text", "number",
           "numbers_text", "paper_answer", "state_summary", "tie_break", "tied_names",
           "why_answer"]

#: How the plan breaks ties (planning.solver): the first tied move in this order.
_TIE_RULE = "the plan takes the first of tied moves in the order north, south, east, west"


def tie_break(plan: Plan, cost: float, reference: float) -> str:
    """Why the plan took its move over one that ties with it (``contrast.tied``).

    A tie to the solver's own tolerance is broken by its fixed order; a difference within
    the values' error bound, or too small to show, is said as such, with its size.
    """
    delta = abs(cost - reference)
    scale = max(1.0, abs(reference))
    if delta <= TIE_TOLERANCE * scale:
        return _TIE_RULE
    if delta <= 2.0 * plan.error_bound * scale:
        return (f"they differ by {delta:.1e}, within the solver's error bound, so neither is "
                "known to be better")
    return f"the plan's move is ahead by only {delta:.1e}, too little to show"


_EXACT = 1e-6  # this near a whole number, an expectation is one (a certain outcome)
_SHOWN = 0.005  # below this two decimals would round it away


def number(value: float) -> str:
    """A finite expectation as a number: whole ones whole ("4"), others to two decimals."""
    nearest = round(value)
    return str(nearest) if abs(value - nearest) < _EXACT else f"{value:.2f}"


def amount(value: float, unit: str, plural: str | None = None) -> str:
    """An expectation in words: "1 step", "4 steps", "no crowded entries", "20.17 steps".

    Whole numbers (certain outcomes: the destination reached in a fixed number of moves)
    are written without decimals and with the right number ("1 step"); any other value
    with two decimals ("1.94 steps"), a positive one too small to show as "almost no".
    """
    plural = plural or unit + "s"
    if not math.isfinite(value):
        return f"no bound on the {plural}"
    nearest = round(value)
    if abs(value - nearest) < _EXACT:
        if nearest == 0:
            return f"no {plural}"
        return f"{nearest} {unit if nearest == 1 else plural}"
    if value < _SHOWN:
        return f"almost no {plural}"
    return f"{value:.2f} {plural}"


def _difference(value: float, reference: float) -> str:
    """``value`` against ``reference``: "1.94 more", "1 more", "slightly fewer", "the same"."""
    delta = value - reference
    if abs(delta) < _EXACT:
        return "the same"
    comparison = "more" if delta > 0 else "fewer"
    if abs(delta) < _SHOWN:
        return f"slightly {comparison}"
    return f"{number(abs(delta))} {comparison}"


def _steps_and_crowd(outcome: ActionOutcome) -> str:
    """"21.43 steps and 0.08 crowded entries"."""
    return (f"{amount(outcome.expected_steps, 'step')} and "
            f"{amount(outcome.expected_crowded, 'crowded entry', 'crowded entries')}")


def _compared(outcome: ActionOutcome, mine: ActionOutcome) -> str:
    """An alternative's numbers against the plan's: "23.36 steps (1.94 more) and ..."."""
    steps = _difference(outcome.expected_steps, mine.expected_steps)
    crowd = _difference(outcome.expected_crowded, mine.expected_crowded)
    if steps == crowd == "the same":
        return f"the same {_steps_and_crowd(outcome)}"
    steps_words = f"{amount(outcome.expected_steps, 'step')} ({steps})"
    if max(outcome.expected_crowded, mine.expected_crowded) < _SHOWN:
        return steps_words  # (almost) no crowd either way: nothing to compare
    crowd_words = amount(outcome.expected_crowded, "crowded entry", "crowded entries")
    return f"{steps_words} and {crowd_words} ({crowd})"


def _sentence_start(text: str) -> str:
    """``text`` with a capital first letter, the rest kept ("the X-ray room" stays so)."""
    return text[:1].upper() + text[1:]


def _measure(plan: Plan) -> str:
    """How the objective counts costs, for the reader of the numbers."""
    weight = plan.crowd_weight
    if weight == 0:
        return "counting steps"
    steps = "step" if weight == 1 else "steps"
    return f"counting each crowded entry as {weight:g} extra {steps}"


def paper_answer(plan: Plan, action_words: str, place_words: str,
                 asked_place: str | None = None, tied_names: tuple[str, ...] = (),
                 cost: float | None = None, broken_by: str = _TIE_RULE) -> str:
    """The paper's contrastive answer, exactly (section III-D), where it is true.

    ``asked_place`` words the state after "taking a different action" when the corpus
    asks it differently ("on the way to the lobby" for "towards the lobby"); by default
    the state is worded the same both times, as in the paper. ``tied_names`` are the other
    actions there that are equally good (their gerunds, "moving north"): then no other
    action "cannot guarantee" the objective, and the answer says they tie instead, at
    ``cost``, with the tie-break ``broken_by`` (see ``tie_break``).
    """
    goal = plan.objective.phrase
    asked_place = place_words if asked_place is None else asked_place
    if not plan.optimal:  # a policy evaluated from outside: do not claim optimality
        return (f"{robot_clause(action_words, place_words)}, because it is part of the given "
                f"robotic plan, which is not optimal for {goal}.")
    if tied_names:
        either = "either way" if len(tied_names) == 1 else "each way"
        shown = f" (an expected cost of {cost:.2f} {either})" if cost is not None else ""
        verb = "would" if len(tied_names) == 1 else "would each"
        return (f"{robot_clause(action_words, place_words)}, because it is part of the optimal "
                f"robotic plan to achieve {goal}; {join_words(list(tied_names))} {verb} be "
                f"equally good{shown}, and {broken_by}.")
    return (f"{robot_clause(action_words, place_words)}, because it is part of the optimal "
            f"robotic plan to achieve {goal}, while taking a different action {asked_place} "
            f"cannot guarantee {goal}.")


def alternative_names(book: PhraseBook, cell: int, corpus: Corpus,
                      outcomes: tuple[ActionOutcome, ...]) -> dict[Action, str]:
    """Each action's gerund in the corpus ("moving north", "turning left"), made unambiguous.

    Two moves that the corpus words alike ("moving along the corridor") get their compass
    direction added; a blocked move in the landmark corpus is named by its direction.
    """
    names = {}
    for outcome in outcomes:
        words = gerund(book.words(cell, corpus, outcome.action)[0])
        if outcome.blocked and corpus is Corpus.LANDMARK:
            words = f"moving {outcome.action.word}"
        names[outcome.action] = words
    counts = {words: list(names.values()).count(words) for words in names.values()}
    return {action: f"{words} ({action.word})" if counts[words] > 1 else words
            for action, words in names.items()}


def tied_names(plan: Plan, book: PhraseBook, cell: int, corpus: Corpus) -> tuple[str, ...]:
    """The gerunds of the other actions in ``cell`` that tie with the plan's ("moving north")."""
    return tuple(name for name, _ in _tied(plan, book, cell, corpus))


def _tied(plan: Plan, book: PhraseBook, cell: int,
          corpus: Corpus) -> list[tuple[str, ActionOutcome]]:
    if not plan.optimal or plan.mdp.is_terminal(cell):
        return []
    outcomes = action_outcomes(plan, cell)
    names = alternative_names(book, cell, corpus, outcomes)
    return [(names[o.action], o) for o in outcomes
            if o.action is not plan.action(cell) and o.is_tied and o.can_reach]


def why_answer(plan: Plan, book: PhraseBook, cell: int, corpus: Corpus) -> str:
    """The paper's answer about the plan's action in ``cell``, or the tie where one is."""
    tied = _tied(plan, book, cell, corpus)
    mine = next(o for o in action_outcomes(plan, cell) if o.action is plan.action(cell))
    broken_by = tie_break(plan, tied[0][1].expected_cost, mine.expected_cost) if tied \
        else _TIE_RULE
    return paper_answer(plan, *book.words(cell, corpus),
                        asked_place=book.question_place(cell, corpus),
                        tied_names=tuple(name for name, _ in tied),
                        cost=mine.expected_cost, broken_by=broken_by)


def numbers_text(plan: Plan, book: PhraseBook, cell: int, corpus: Corpus) -> str:
    """What the plan's action and every other action in ``cell`` cost, in words."""
    outcomes = action_outcomes(plan, cell)
    if plan.mdp.is_terminal(cell):
        return "Stopping is the only action at the destination: the route ends there."
    planned = plan.action(cell)
    names = alternative_names(book, cell, corpus, outcomes)
    mine = next(o for o in outcomes if o.action is planned)
    parts = [f"Following the plan from there takes {_steps_and_crowd(mine)} on average to "
             "reach the destination."]
    clauses = []
    for outcome in outcomes:
        if outcome.action is planned:
            continue
        if not outcome.can_reach:
            clauses.append(f"{names[outcome.action]} could leave the robot unable to reach "
                           "the destination")
            continue
        bump = (f"bump into {blocker(plan.mdp.grid_map, cell, outcome.action)} and "
                if outcome.blocked else "")
        clauses.append(f"{names[outcome.action]} would {bump}take {_compared(outcome, mine)}")
    parts.append("Instead, " + "; ".join(clauses) + ".")
    others = [o for o in outcomes if o.action is not planned]
    tied = [names[o.action] for o in others if o.is_tied]
    cheaper = [o for o in others if o.can_reach and not o.is_tied
               and o.expected_cost < mine.expected_cost]
    if cheaper:  # only a plan that is not optimal: say so, and by how much
        parts.append(" ".join(
            f"{_sentence_start(names[o.action])} would cost less for {plan.objective.phrase} "
            f"({_measure(plan)}): {o.expected_cost:.2f} against the plan's "
            f"{mine.expected_cost:.2f}, {mine.expected_cost - o.expected_cost:.2f} less."
            for o in sorted(cheaper, key=lambda o: o.expected_cost)))
    if tied:
        first = next(o for o in others if o.is_tied)
        parts.append(f"{_sentence_start(join_words(tied))} would cost the same ({_measure(plan)}); "
                     f"{tie_break(plan, first.expected_cost, mine.expected_cost)}.")
    elif cheaper:
        pass
    elif all(o.can_reach for o in others):
        parts.append(f"Every other action still reaches the destination, but at a higher "
                     f"expected cost for {plan.objective.phrase} ({_measure(plan)}) than the "
                     f"plan's {mine.expected_cost:.2f}.")
    elif any(o.can_reach for o in others):
        parts.append(f"The others that still reach the destination cost more for "
                     f"{plan.objective.phrase} ({_measure(plan)}) than the plan's "
                     f"{mine.expected_cost:.2f}.")
    return " ".join(parts)


def contrast_text(plan: Plan, book: PhraseBook, cell: int, corpus: Corpus,
                  foil: Action) -> str:
    """Why the plan's action in ``cell`` rather than ``foil``: the two actions' numbers."""
    outcomes = {o.action: o for o in action_outcomes(plan, cell)}
    names = alternative_names(book, cell, corpus, tuple(outcomes.values()))
    planned = plan.action(cell)
    mine, theirs = outcomes[planned], outcomes[foil]
    action_words, place_words = book.words(cell, corpus)
    bump = (f"bump into {blocker(plan.mdp.grid_map, cell, foil)} and "
            if theirs.blocked else "")
    if not theirs.can_reach:
        return (f"{robot_clause(action_words, place_words)} rather than {names[foil]}, because "
                f"{names[foil]} could leave the robot unable to reach the destination.")
    head = (f"{robot_clause(action_words, place_words)} rather than {names[foil]}, because "
            f"{names[foil]} would {bump}take {_steps_and_crowd(theirs)} on average to reach "
            f"the destination, against {_steps_and_crowd(mine)} for {names[planned]}")
    if theirs.is_tied:
        return (f"{head}: the same expected cost, {mine.expected_cost:.2f} either way "
                f"({_measure(plan)}), so the two are equally good; "
                f"{tie_break(plan, theirs.expected_cost, mine.expected_cost)}.")
    if theirs.expected_cost < mine.expected_cost:  # a plan that is not optimal
        return (f"{head}: {names[foil]} would in fact cost less, {theirs.expected_cost:.2f} "
                f"against {mine.expected_cost:.2f} for {plan.objective.phrase} "
                f"({_measure(plan)}); the plan is not optimal there.")
    return (f"{head}: an expected cost of {theirs.expected_cost:.2f} instead of "
            f"{mine.expected_cost:.2f} for {plan.objective.phrase} ({_measure(plan)}).")


def cell_details(plan: Plan, cell: int) -> dict:
    """The numbers behind an answer about ``cell``, JSON-ready."""
    outcomes = action_outcomes(plan, cell)
    planned = plan.action(cell)
    mine = next(o for o in outcomes if o.action is planned)
    return {"cell": int(cell), "action": planned.word,
            "expected_steps": mine.expected_steps, "expected_crowded": mine.expected_crowded,
            "expected_cost": mine.expected_cost,
            "alternatives": [o.to_dict() for o in outcomes if o.action is not planned]}


def state_summary(plan: Plan, book: PhraseBook, cell: int) -> str:
    """Where ``cell`` lies relative to the route, and what is left to go from it."""
    context = book.context
    if plan.mdp.is_terminal(cell):
        return "It is the destination: the route ends there."
    if context.is_on_route(cell):
        index = context.position[cell]
        where = ("It is the start of the nominal route." if index == 0 else
                 f"It is on the nominal route, {index} step{'s' * (index != 1)} from the "
                 "start.")
    elif cell in book.off_route:
        where = "It is off the nominal route: the robot gets there only by slipping."
    else:
        where = "It is off the nominal route, and the plan never leads there."
    steps, crowded = (float(values[cell]) for values in policy_expectations(plan))
    return (f"{where} From there the plan takes {amount(steps, 'step')} and "
            f"{amount(crowded, 'crowded entry', 'crowded entries')} on average to reach the "
            "destination.")

