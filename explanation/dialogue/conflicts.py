"""Preference conflicts (paper section III-E) and plan-preference conflicts (beyond it).

The paper compares an updated preference rho' = (ob', lo', sp', co') with the current
rho = (ob, lo, sp, co):

* **soft** when ob' = ob and (lo' != lo or sp' != sp or co' != co): only the wording of the
  explanation changes, the plan stays;
* **hard** when ob' != ob: the plan itself must be recomputed;
* **none** when rho' = rho.

Two localities are equal when they select the same states: ``position:landmark`` and
``position:12`` name the same cell on the paper map.

Beyond the paper, an update can conflict with the *plan*: a preference whose explanation
is empty (a region the route never enters, a position or segment off the route), or a
hard update whose new plan takes the same route as the old one. ``plan_conflicts`` finds
both and, for an empty explanation, suggests the nearest settings that explain something.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from navexplain.explanation.errors import PreferenceError
from navexplain.explanation.explain import Explanation, explain
from navexplain.explanation.preference import (
    ELEMENTS,
    Locality,
    LocalityKind,
    Preference,
    Specificity,
    resolve_place,
)
from navexplain.planning import GridMap, Plan, nominal_route, route_statistics

__all__ = [
    "Conflict",
    "ConflictKind",
    "PlanConflict",
    "PlanConflictKind",
    "Suggestion",
    "classify_conflict",
    "explanation_or_reason",
    "plan_conflicts",
    "route_arrows",
    "route_cells",
]

#: How many alternative settings an empty explanation suggests at most.
MAX_SUGGESTIONS = 3


class ConflictKind(enum.Enum):
    """How rho' differs from rho (section III-E), with the paper's confirmation question."""

    SOFT = "soft"
    HARD = "hard"
    NONE = "none"

    @property
    def confirmation(self) -> str:
        """The yes/no question the system asks before acting on the update."""
        return {
            ConflictKind.SOFT: "Do you want to view a different explanation of the same plan?",
            ConflictKind.HARD: "Do you want to re-plan for the new objective?",
            ConflictKind.NONE: "Have you finished updating?",
        }[self]

    @property
    def after_no(self) -> str:
        """What the system asks for after a "no" (the paper assumes a mistaken entry)."""
        if self is ConflictKind.NONE:
            return ("Then please give a preference that differs from your current one in at "
                    "least one element.")
        return "Then please revise your update so that it says what you intended."


@dataclass(frozen=True)
class Conflict:
    """An update rho -> rho' and its kind.

    Attributes:
        kind: soft, hard or none.
        current: rho, the preference in force.
        updated: rho', the preference the user asked for.
        changed: the elements that differ, in the paper's order.
    """

    kind: ConflictKind
    current: Preference
    updated: Preference
    changed: tuple[str, ...]

    def describe(self) -> str:
        """The change in words, and what it means for the plan (section III-E).

        Example: "You changed the locality from global to region:alleyways; the objective is
        still the shortest route, so the plan stays the same."
        """
        if not self.changed:
            return f"Your preference stays {self.current}."
        before, after = self.current.to_dict(), self.updated.to_dict()
        parts = [f"the {name} from {before[name]} to {after[name]}" for name in self.changed]
        listed = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
        if self.kind is ConflictKind.HARD:
            return f"You changed {listed}, which needs a new plan."
        return (f"You changed {listed}; the objective is still {self.current.objective.phrase}, "
                "so the plan stays the same.")


def _locality_key(locality: Locality, grid_map: GridMap) -> tuple:
    """What a locality selects, with place names resolved to cells."""
    if locality.kind is LocalityKind.SEGMENT:
        return (locality.kind, resolve_place(locality.start, grid_map),
                resolve_place(locality.end, grid_map))
    if locality.kind is LocalityKind.POSITION:
        return (locality.kind, resolve_place(locality.target, grid_map))
    return (locality.kind, locality.target)


def classify_conflict(current: Preference, updated: Preference, grid_map: GridMap) -> Conflict:
    """Classify the update ``current`` -> ``updated`` as the paper's section III-E does.

    Example:
        >>> from navexplain.planning import load_map
        >>> paper = load_map("paper")
        >>> rho = Preference.parse("shortest", "position:landmark")
        >>> classify_conflict(rho, rho.replace(locality="position:12"), paper).kind
        <ConflictKind.NONE: 'none'>
        >>> classify_conflict(rho, rho.replace(objective="safest"), paper).kind
        <ConflictKind.HARD: 'hard'>
    """
    same = {
        "objective": current.objective is updated.objective,
        "locality": (_locality_key(current.locality, grid_map)
                     == _locality_key(updated.locality, grid_map)),
        "specificity": current.specificity is updated.specificity,
        "corpus": current.corpus is updated.corpus,
    }
    changed = tuple(name for name in ELEMENTS if not same[name])
    if "objective" in changed:
        kind = ConflictKind.HARD
    elif changed:
        kind = ConflictKind.SOFT
    else:
        kind = ConflictKind.NONE
    return Conflict(kind, current, updated, changed)


class PlanConflictKind(enum.Enum):
    """Ways a preference can clash with the plan it is meant to explain."""

    EMPTY_EXPLANATION = "empty_explanation"
    ROUTE_UNCHANGED = "route_unchanged"


@dataclass(frozen=True)
class Suggestion:
    """A nearby setting that does explain something, written as the update reply takes it.

    Attributes:
        changes: (element, value) pairs to apply to the preference.
        num_sentences: how many sentences its explanation has.
    """

    changes: tuple[tuple[str, str], ...]
    num_sentences: int

    @property
    def reply(self) -> str:
        """The changes as an update reply: ``locality=region:highways``."""
        return ", ".join(f"{name}={value}" for name, value in self.changes)

    def __str__(self) -> str:
        plural = "" if self.num_sentences == 1 else "s"
        return f"{self.reply} ({self.num_sentences} sentence{plural})"


@dataclass(frozen=True)
class PlanConflict:
    """A clash between a preference and the plan, said in words, with suggestions.

    Attributes:
        kind: which clash.
        message: one or two sentences for the user.
        suggestions: for an empty explanation, nearby settings that explain something.
    """

    kind: PlanConflictKind
    message: str
    suggestions: tuple[Suggestion, ...] = ()


def route_cells(plan: Plan) -> tuple[int, ...]:
    """The cells of the plan's nominal route, start first, destination last."""
    return tuple(step.cell for step in nominal_route(plan.mdp, plan.policy))


def route_arrows(plan: Plan) -> str:
    """The nominal route as ``20 -> 21 -> ... -> 4``; a long one by its first and last 8."""
    cells = [str(cell) for cell in route_cells(plan)]
    if len(cells) > 30:
        cells[8:-8] = [f"... ({len(cells) - 16} more) ..."]
    return " -> ".join(cells)


def _place(grid_map: GridMap, cell: int) -> str:
    return grid_map.place_name(cell) or f"grid {cell}"


def explanation_or_reason(plan: Plan, preference: Preference) -> tuple[Explanation | None, str]:
    """The explanation, or None and why it is empty (a clause such as "grid 7 is not on...").

    A segment whose ends are off the route makes ``explain`` raise; that is an empty
    explanation here, its reason the error's message.
    """
    try:
        explanation = explain(plan, preference)
    except PreferenceError as error:
        return None, str(error)
    if not explanation.is_empty:
        return explanation, ""
    return None, _why_empty(plan, preference)


def _why_empty(plan: Plan, preference: Preference) -> str:
    grid_map, locality = plan.mdp.grid_map, preference.locality
    route = route_cells(plan)
    phrase = plan.objective.phrase
    critical = preference.specificity is Specificity.CRITICAL
    if locality.kind is LocalityKind.REGION:
        if not set(grid_map.regions[locality.target]) & set(route):
            return f"{phrase} never enters the region '{locality.target}'"
        return (f"{phrase} passes no critical state (start, landmark, destination) inside "
                f"the region '{locality.target}'")
    if locality.kind is LocalityKind.POSITION:
        cell = resolve_place(locality.target, grid_map)
        if cell not in route:
            return f"{_place(grid_map, cell)} is not on {phrase}"
        if critical:
            return (f"{_place(grid_map, cell)} is not a critical state (start, landmark, "
                    "destination)")
    if critical:
        return "no critical state (start, landmark, destination) lies in that part of the route"
    return "no state of the route matches it"


def _manhattan(grid_map: GridMap, cell: int, other: int) -> int:
    (row, col), (other_row, other_col) = grid_map.row_col(cell), grid_map.row_col(other)
    return abs(row - other_row) + abs(col - other_col)


def _nearest_on_route(grid_map: GridMap, route: tuple[int, ...], cell: int) -> list[int]:
    """Route cells by distance from ``cell``, ties in route order."""
    return sorted(route, key=lambda on_route: (_manhattan(grid_map, on_route, cell),
                                               route.index(on_route)))


def _candidates(plan: Plan, preference: Preference) -> list[dict[str, str]]:
    """Changes to try, nearest first: a nearby position, segment or region, then broader."""
    grid_map, locality = plan.mdp.grid_map, preference.locality
    route = route_cells(plan)
    candidates: list[dict[str, str]] = []
    if locality.kind is LocalityKind.POSITION:
        cell = resolve_place(locality.target, grid_map)
        nearest = _nearest_on_route(grid_map, route, cell)
        candidates += [{"locality": f"position:{near}"} for near in nearest[:2]]
    elif locality.kind is LocalityKind.SEGMENT:
        ends = (resolve_place(locality.start, grid_map), resolve_place(locality.end, grid_map))
        first, last = sorted(route.index(_nearest_on_route(grid_map, route, end)[0])
                             for end in ends)
        candidates.append({"locality": f"segment:{route[first]}-{route[last]}" if first < last
                           else f"position:{route[first]}"})
    elif locality.kind is LocalityKind.REGION:
        candidates += [{"locality": f"region:{name}"} for name, cells in grid_map.regions.items()
                       if name != locality.target and set(cells) & set(route)]
    if preference.specificity is Specificity.CRITICAL:
        candidates.append({"specificity": Specificity.ALL.value})
    candidates.append({"locality": "global"})
    return candidates


def _suggestions(plan: Plan, preference: Preference) -> tuple[Suggestion, ...]:
    grid_map = plan.mdp.grid_map
    found: dict[str, Suggestion] = {}
    for changes in _candidates(plan, preference):
        changed = preference.replace(grid_map=grid_map, **changes)
        explanation, _ = explanation_or_reason(plan, changed)
        if explanation is not None and str(changed) != str(preference):
            found.setdefault(str(changed), Suggestion(tuple(changes.items()),
                                                      len(explanation.sentences)))
    return tuple(found.values())[:MAX_SUGGESTIONS]


def _empty_explanation(plan: Plan, preference: Preference) -> PlanConflict | None:
    explanation, reason = explanation_or_reason(plan, preference)
    if explanation is not None:
        return None
    suggestions = _suggestions(plan, preference)
    message = f"This preference explains nothing about the plan: {reason}."
    if suggestions:
        message += (" Nearest settings that do explain something: "
                    + "; ".join(str(suggestion) for suggestion in suggestions) + ".")
    return PlanConflict(PlanConflictKind.EMPTY_EXPLANATION, message, suggestions)


def _route_unchanged(old_plan: Plan, new_plan: Plan) -> PlanConflict | None:
    old_route = nominal_route(old_plan.mdp, old_plan.policy)
    if old_route != nominal_route(new_plan.mdp, new_plan.policy):
        return None
    old = route_statistics(old_plan.mdp, old_plan.policy)
    new = route_statistics(new_plan.mdp, new_plan.policy)
    if (old.expected_steps, old.expected_crowded) == (new.expected_steps, new.expected_crowded):
        numbers = "the plan is the same everywhere"
    else:
        numbers = (f"only the actions after a slip differ (expected steps {old.expected_steps:.2f}"
                   f" -> {new.expected_steps:.2f}, expected crowded entries "
                   f"{old.expected_crowded:.2f} -> {new.expected_crowded:.2f})")
    message = (f"Note: re-planning for {new_plan.objective.phrase} gives the same route as "
               f"{old_plan.objective.phrase} ({route_arrows(old_plan)}); {numbers}.")
    return PlanConflict(PlanConflictKind.ROUTE_UNCHANGED, message)


def plan_conflicts(plan: Plan, preference: Preference,
                   previous_plan: Plan | None = None) -> tuple[PlanConflict, ...]:
    """The clashes between ``preference`` and ``plan`` (and ``previous_plan``, for a re-plan).

    Args:
        plan: the plan the preference would explain (the new one, for a hard update).
        preference: the preference.
        previous_plan: the plan in force before a hard update; None otherwise.
    """
    found = [_empty_explanation(plan, preference)]
    if previous_plan is not None:
        found.append(_route_unchanged(previous_plan, plan))
    return tuple(conflict for conflict in found if conflict is not None)
