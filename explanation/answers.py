"""The texts of the answers: the paper's contrastive template and the numbers behind it.

The paper's answer template (section III-D), instantiated with the corpus's words:

    "The robot <action> <state>, because it is part of the optimal robotic plan to achieve
    the <objective>, while taking a different action <state> cannot guarantee the
    <objective>."

The numbers come from ``explanation.contrast`` (one-step lookahead on the exact policy
values), rounded to two decimals in the text and exact in ``Answer.details``.
"""

from __future__ import annotations

from explanation.contrast import ActionOutcome, action_outcomes, policy_expectations
from explanation.corpus import blocker, gerund
from explanation.phrases import PhraseBook
from explanation.preference import Corpus
from planning import Action, Plan

__all__ = ["alternative_names", "cell_details", "contrast_text", "join_words", "numbers_text",
           "paper_answer", "state_summary"]

#: How the plan breaks ties (planning.solver): the first tied move in this order.
_TIE_RULE = "the plan takes the first of tied moves in the order north, south, east, west"


def join_words(words: list[str]) -> str:
    """Join words as a list in prose: "a", "a and b", "a, b and c"."""
    if len(words) <= 1:
        return "".join(words)
    return ", ".join(words[:-1]) + " and " + words[-1]


def _difference(value: float, reference: float, unit: str) -> str:
    delta = value - reference
    if abs(delta) < 0.005:
        return "the same"
    return f"{abs(delta):.2f} {'more' if delta > 0 else 'fewer'}" if unit else f"{delta:+.2f}"


def _measure(plan: Plan) -> str:
    """How the objective counts costs, for the reader of the numbers."""
    weight = plan.crowd_weight
    if weight == 0:
        return "counting steps"
    steps = "step" if weight == 1 else "steps"
    return f"counting each crowded entry as {weight:g} extra {steps}"


def paper_answer(plan: Plan, action_words: str, place_words: str) -> str:
    """The paper's contrastive answer, exactly (section III-D)."""
    goal = plan.objective.phrase
    if not plan.optimal:  # a policy evaluated from outside: do not claim optimality
        return (f"The robot {action_words} {place_words}, because it is part of the given "
                f"robotic plan, which is not optimal for {goal}.")
    return (f"The robot {action_words} {place_words}, because it is part of the optimal "
            f"robotic plan to achieve {goal}, while taking a different action {place_words} "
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


def numbers_text(plan: Plan, book: PhraseBook, cell: int, corpus: Corpus) -> str:
    """What the plan's action and every other action in ``cell`` cost, in words."""
    outcomes = action_outcomes(plan, cell)
    if plan.mdp.is_terminal(cell):
        return "Stopping is the only action at the destination: the route ends there."
    planned = plan.action(cell)
    names = alternative_names(book, cell, corpus, outcomes)
    mine = next(o for o in outcomes if o.action is planned)
    parts = [f"Following the plan from there takes {mine.expected_steps:.2f} steps and "
             f"{mine.expected_crowded:.2f} crowded entries on average to reach the "
             f"destination."]
    clauses = []
    for outcome in outcomes:
        if outcome.action is planned:
            continue
        bump = (f"bump into {blocker(plan.mdp.grid_map, cell, outcome.action)} and "
                if outcome.blocked else "")
        clauses.append(
            f"{names[outcome.action]} would {bump}take {outcome.expected_steps:.2f} steps "
            f"({_difference(outcome.expected_steps, mine.expected_steps, 'steps')}) and "
            f"{outcome.expected_crowded:.2f} crowded entries "
            f"({_difference(outcome.expected_crowded, mine.expected_crowded, 'entries')})")
    parts.append("Instead, " + "; ".join(clauses) + ".")
    others = [o for o in outcomes if o.action is not planned]
    tied = [names[o.action] for o in others if o.is_tied]
    if tied:
        parts.append(f"{join_words(tied).capitalize()} would cost the same ({_measure(plan)}); "
                     f"{_TIE_RULE}.")
    elif all(o.can_reach for o in others):
        parts.append(f"Every other action still reaches the destination, but at a higher "
                     f"expected cost for {plan.objective.phrase} ({_measure(plan)}) than the "
                     f"plan's {mine.expected_cost:.2f}.")
    else:
        lost = [names[o.action] for o in others if not o.can_reach]
        parts.append(f"{join_words(lost).capitalize()} could leave the robot unable to reach "
                     "the destination.")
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
    head = (f"The robot {action_words} rather than {names[foil]} {place_words}, because "
            f"{names[foil]} would {bump}take {theirs.expected_steps:.2f} steps and "
            f"{theirs.expected_crowded:.2f} crowded entries on average to reach the "
            f"destination, against {mine.expected_steps:.2f} steps and "
            f"{mine.expected_crowded:.2f} crowded entries for {names[planned]}")
    if theirs.is_tied:
        return f"{head}: the same expected cost ({_measure(plan)}); {_TIE_RULE}."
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
    return (f"{where} From there the plan takes {steps:.2f} steps and {crowded:.2f} crowded "
            "entries on average to reach the destination.")

