"""Prompts with numbered choices, and the menus that elicit each preference element.

The study elicited the preference "by having the user choose from a drop-down list with
explanation examples for each element" (paper section IV). Each element's menu here shows
every option with an example worked out on the actual map: the route and its numbers for
an objective, the first sentence and the sentence count for a locality, specificity or
corpus, or why that option would explain nothing.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable
from dataclasses import dataclass

from navexplain.explanation.dialogue.conflicts import explanation_or_reason, route_cells
from navexplain.explanation.errors import PreferenceError, suggestion
from navexplain.explanation.preference import DEFAULTS, ELEMENTS, Corpus, Preference, Specificity
from navexplain.explanation.words import strip_article
from navexplain.planning import GridMap, Objective, Plan, route_statistics

__all__ = ["Choice", "Prompt", "element_prompt", "parse_changes", "parse_element",
           "route_summary", "yes_no_prompt"]

#: A reply picking a choice by number: ASCII digits ("²" is a digit to ``str.isdigit`` but
#: not to ``int``), few enough for ``int`` (which refuses more than 4300).
_CHOICE_NUMBER = re.compile(r"[0-9]{1,9}")
_QUESTIONS = {
    "objective": "What should the robot's route optimise?",
    "locality": "Which part of the route do you want explained?",
    "specificity": "How much detail do you want?",
    "corpus": "Which words should the explanation use?",
}

_LABELS = {
    "all": "every state on the route",
    "critical": "only the critical states: the start, the landmarks and the destination",
    "concrete": "compass directions and grid numbers",
    "landmark": "places and what they are (corridor, crowded passage, landmark)",
    "egocentric": "turns relative to the robot's heading",
}


@dataclass(frozen=True)
class Choice:
    """One option of a prompt.

    Attributes:
        value: the option's name; a reply may give it instead of the number.
        label: what it means ("" for options that are their own text, like questions).
        example: an example of what it gives, shown under it.
        aliases: other replies that pick it ("y" for "yes").
    """

    value: str
    label: str = ""
    example: str = ""
    aliases: tuple[str, ...] = ()


@dataclass(frozen=True)
class Prompt:
    """A question and its numbered choices.

    Attributes:
        question: the question.
        choices: the options, numbered from 1 when rendered.
        typed: what else may be typed instead of a choice ("a question"); "" for none.
        default: the value an empty reply picks; "" for no default.
        inline: render the choices on the question's line, "(yes/no)".
        listed: render the numbered choices (False: the question refers to a list shown
            before).
    """

    question: str
    choices: tuple[Choice, ...]
    typed: str = ""
    default: str = ""
    inline: bool = False
    listed: bool = True

    def render(self) -> str:
        """The prompt as the user sees it."""
        if self.inline:
            return f"{self.question} ({'/'.join(choice.value for choice in self.choices)})"
        if not self.listed:
            return self.question
        lines = [self.question]
        for number, choice in enumerate(self.choices, 1):
            label = f": {choice.label}" if choice.label else ""
            default = " [default]" if choice.value == self.default else ""
            lines.append(f"  {number}. {choice.value}{label}{default}")
            if choice.example:
                lines.append(f"       {choice.example}")
        return "\n".join(lines)

    def match(self, reply: str) -> Choice | None:
        """The choice ``reply`` picks by number, name, alias or unique prefix; None if none.

        Any case. A prefix ("safe" for "safest", "land" for "landmark") picks the one
        one-word choice it begins; choices that are sentences (questions) are picked by
        number or in full, so a question typed by the user is never taken for another.
        """
        word = " ".join(reply.split()).lower()
        if not word and self.default:
            word = self.default
        if _CHOICE_NUMBER.fullmatch(word) and 1 <= int(word) <= len(self.choices):
            return self.choices[int(word) - 1]
        for choice in self.choices:
            if word == choice.value.lower() or word in choice.aliases:
                return choice
        begun = [choice for choice in self.choices if word and " " not in choice.value
                 and choice.value.lower().startswith(word)]
        return begun[0] if len(begun) == 1 else None

    def valid_replies(self) -> str:
        """The replies it takes, for a message after one it did not understand."""
        if self.inline:
            return "answer " + " or ".join(choice.value for choice in self.choices)
        names = ", ".join(choice.value for choice in self.choices)
        text = (f"reply with a number from 1 to {len(self.choices)}" if len(names) > 60
                else f"reply with a number from 1 to {len(self.choices)} or one of: {names}")
        return text + (f", or type {self.typed}" if self.typed else "")


def yes_no_prompt(question: str) -> Prompt:
    """A yes/no question."""
    return Prompt(question, (Choice("yes", aliases=("y",)), Choice("no", aliases=("n",))),
                  inline=True)


def parse_element(grid_map: GridMap, name: str, value: str) -> str:
    """``value`` checked as the preference element ``name`` on ``grid_map``, normalised.

    Raises:
        PreferenceError: for an unknown element or value (with the nearest valid one).

    Example:
        >>> from navexplain.planning import load_map
        >>> parse_element(load_map("paper"), "locality", "Segment: Landmark - Destination")
        'segment:landmark-destination'
    """
    if name not in ELEMENTS:
        raise PreferenceError(f"unknown preference element '{name}'{suggestion(name, ELEMENTS)}")
    return Preference.parse(grid_map=grid_map, **{name: value}).to_dict()[name]


def route_summary(plan: Plan) -> str:
    """The nominal route's length and crowding, then the expected numbers under slips."""
    statistics = route_statistics(plan.mdp, plan.policy)
    crowded = {0: "none into a crowded cell", 1: "1 into a crowded cell"}.get(
        statistics.nominal_crowded, f"{statistics.nominal_crowded} into crowded cells")
    return (f"{statistics.nominal_steps} moves, {crowded}; with slips, "
            f"{statistics.expected_steps:.2f} steps and {statistics.expected_crowded:.2f} "
            "crowded entries are expected")


def parse_changes(grid_map: GridMap, text: str) -> dict[str, str]:
    """An update typed as ``objective=safest, locality=global``: element -> checked value.

    Raises:
        PreferenceError: for a part that is not ``element=value`` or a value that is wrong.

    Example:
        >>> from navexplain.planning import load_map
        >>> parse_changes(load_map("paper"), "Objective = Safest, corpus=landmark")
        {'objective': 'safest', 'corpus': 'landmark'}
    """
    changes = {}
    for part in filter(None, (piece.strip() for piece in text.split(","))):
        name, equals, value = (side.strip() for side in part.partition("="))
        name = name.lower()
        if not equals or name not in ELEMENTS:
            raise PreferenceError(f"'{part}' is not a change; write element=value with an "
                                  f"element among {', '.join(ELEMENTS)}")
        try:
            changes[name] = parse_element(grid_map, name, value)
        except PreferenceError as error:
            raise PreferenceError(f"{name}: {error}") from None
    return changes


def _objective_choice(solve: Callable[[Objective], Plan], objective: Objective) -> Choice:
    return Choice(objective.value, objective.phrase, route_summary(solve(objective)))


def _example(plan: Plan, preference: Preference) -> str:
    explanation, reason = explanation_or_reason(plan, preference)
    if explanation is None:
        return f"explains nothing here: {reason}"
    count = len(explanation.sentences)
    return f"e.g. \"{explanation.texts()[0]}\" ({count} sentence{'' if count == 1 else 's'})"


def _localities(plan: Plan) -> list[tuple[str, str]]:
    """(locality, label): the whole route, its segments between critical states, regions."""
    grid_map = plan.mdp.grid_map
    options = [("global", "the whole route")]
    critical = [cell for cell in route_cells(plan) if cell in grid_map.critical_cells]
    words = {cell: strip_article(grid_map.place_name(cell)) for cell in critical}
    if len(critical) > 2:  # a landmark on the route splits it into segments
        options += [(f"segment:{words[first]}-{words[last]}",
                     f"from {grid_map.place_name(first)} to {grid_map.place_name(last)}")
                    for first, last in itertools.pairwise(critical)]
    options += [(f"region:{name}", f"inside the region '{name}'") for name in grid_map.regions]
    return options


def element_prompt(element: str, solve: Callable[[Objective], Plan], preference: Preference,
                   current: str | None = None) -> Prompt:
    """The menu for one preference element, with an example per option.

    Args:
        element: "objective", "locality", "specificity" or "corpus".
        solve: the plan for an objective (the session's cached solver).
        preference: the other elements, for the examples.
        current: the value in force (an update's menu marks it and an empty reply keeps
            it); None while eliciting (an empty reply takes the spec's default).
    """
    default = current or DEFAULTS[element]
    if element == "objective":
        choices = [_objective_choice(solve, objective) for objective in Objective]
    else:
        plan = solve(preference.objective)
        options = {"locality": _localities(plan) if element == "locality" else [],
                   "specificity": [(member.value, _LABELS[member.value])
                                   for member in Specificity],
                   "corpus": [(member.value, _LABELS[member.value]) for member in Corpus]}[element]
        if current and all(value != current for value, _ in options):
            options.append((current, "your current setting"))
        choices = [Choice(value, label,
                          _example(plan, preference.replace(grid_map=plan.mdp.grid_map,
                                                            **{element: value})))
                   for value, label in options]
    if current:
        choices = [Choice(c.value, f"{c.label} (current)", c.example) if c.value == current
                   else c for c in choices]
    typed = "a locality such as position:12 or segment:13-9" if element == "locality" else ""
    return Prompt(_QUESTIONS[element], tuple(choices), typed=typed, default=default)
