"""The drop-downs of the preference elicitation: each option's words and an example.

The paper elicited the preference "by having the user choose from a drop-down list with
explanation examples for each element". Each option is worded as in the paper's Table I
where it has one, and shown with what it gives on the protocol's elicitation map (the
other elements at their first options): an objective's route and expected numbers, any
other option's first sentence and sentence count, or why it would explain nothing there.
"""

from __future__ import annotations

from navexplain.explanation import Preference
from navexplain.explanation.dialogue.conflicts import explanation_or_reason
from navexplain.explanation.dialogue.menus import route_summary
from navexplain.explanation.preference import ELEMENTS
from navexplain.planning import GridMDP, Objective, Plan, solve
from navexplain.sim.study.protocol import Protocol

__all__ = ["elicitation_menus", "option_label"]

_QUESTIONS = {
    "objective": "What should the robot's route optimise?",
    "locality": "Which part of the route do you want explained?",
    "specificity": "How much detail do you want?",
    "corpus": "Which words should the explanation use?",
}
_FIXED_LABELS = {
    "global": "the whole route",
    "all": "all information: every state on the route",
    "critical": "important information: the start, the landmarks and the destination",
    "egocentric": "lefts and rights: turns relative to the robot's heading",
    "landmark": "landmarks: places and what they are",
    "concrete": "compass directions and grid numbers",
}


def option_label(element: str, value: str) -> str:
    """An option's words in the drop-down (the paper's Table I wording where it has one)."""
    if element == "objective":
        return Objective.parse(value).phrase
    if value in _FIXED_LABELS:
        return _FIXED_LABELS[value]
    kind, _, target = value.partition(":")
    return {"region": f"only the {target.replace('_', ' ')}",
            "segment": "from {} to {}".format(*target.split("-", 1)) if "-" in target else value,
            "position": f"only at {target}"}.get(kind, value)


def elicitation_menus(protocol: Protocol) -> list[dict]:
    """Each element's menu: ``name``, ``question``, ``options`` (value, label, example)."""
    grid_map = protocol.elicitation_map
    mdp = GridMDP(grid_map)
    plans = {}
    defaults = {name: values[0] for name, values in protocol.options.items()}
    menus = []
    for name in ELEMENTS:
        options = []
        for value in protocol.options[name]:
            preference = Preference.parse(grid_map=grid_map, **{**defaults, name: value})
            objective = preference.objective
            plan = plans.setdefault(objective, solve(mdp, objective))
            options.append({"value": value, "label": option_label(name, value),
                            "example": _example(name, plan, preference)})
        menus.append({"name": name, "question": _QUESTIONS[name], "options": options,
                      "selected": defaults[name]})
    return menus


def _example(name: str, plan: Plan, preference: Preference) -> str:
    """The example shown under an option."""
    if name == "objective":
        return route_summary(plan) + "."
    explanation, reason = explanation_or_reason(plan, preference)
    if explanation is None:
        return f"explains nothing on this map ({reason})"
    texts = explanation.texts()
    more = {1: "", 2: " (and 1 more sentence)"}.get(len(texts),
                                                   f" (and {len(texts) - 1} more sentences)")
    return f"\u201c{texts[0]}\u201d{more}"
