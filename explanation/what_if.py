"""What-if questions: re-plan on a map with one more obstacle and compare the two plans."""

from __future__ import annotations

from navexplain.explanation.answers import amount, number
from navexplain.explanation.contrast import policy_expectations
from navexplain.explanation.corpus import route_context
from navexplain.explanation.explain import Coverage, walk
from navexplain.explanation.words import cells_text
from navexplain.planning import CellKind, GridMDP, Plan, UnreachableDestinationError, solve

__all__ = ["blocked_answer"]


def _averages(steps: float, crowded: float, new_steps: float, new_crowded: float) -> str:
    """E[steps] and E[crowded entries] from the start, before and after, in words."""
    def entries(value: float) -> str:
        return amount(value, "crowded entry", "crowded entries")

    if amount(new_steps, "step") == amount(steps, "step") and (
            entries(new_crowded) == entries(crowded)):
        return (f"on average it would still take about {amount(steps, 'step')} and "
                f"{entries(crowded)}")
    text = f"on average it would take {amount(new_steps, 'step')} instead of {number(steps)}"
    if entries(new_crowded) == entries(crowded):
        return f"{text}, and still {entries(crowded)}"
    return f"{text}, and {entries(new_crowded)} instead of {number(crowded)}"


def blocked_answer(plan: Plan, cell: int) -> tuple[str, dict]:
    """The answer to "What if grid ``cell`` were blocked?" and its numbers.

    Re-plans for the same objective and crowd weight on ``GridMap.with_obstacle(cell)``
    with the same transition model, then compares the nominal routes (the cells dropped
    and added), their lengths, and E[steps] and E[crowded entries] from the start.
    """
    grid_map = plan.mdp.grid_map
    kind = grid_map.kind(cell)
    name = grid_map.place_name(cell)
    where = f"{name} (grid {cell})" if name else f"grid {cell}"
    details: dict = {"cell": int(cell)}
    if kind in (CellKind.START, CellKind.DESTINATION):
        role = kind.name.lower()
        return (f"Grid {cell} is the {role}; it cannot be blocked.",
                {**details, "blockable": False})
    if not kind.is_free:
        return (f"Grid {cell} is already an obstacle; the plan stays as it is.",
                {**details, "blockable": False})
    old_route = list(route_context(plan).cells)
    steps, crowded = (float(values[grid_map.start]) for values in policy_expectations(plan))
    details.update(blockable=True, route=old_route, expected_steps=steps,
                   expected_crowded=crowded)
    mdp = GridMDP(grid_map.with_obstacle(cell), plan.mdp.transition_model)
    try:
        new_plan = solve(mdp, plan.objective, plan.crowd_weight)
    except UnreachableDestinationError:
        return (f"If {where} were blocked, the robot could not reach the destination from "
                "the start: the obstacles would cut it off.", {**details, "reachable": False})
    new_route = list(route_context(new_plan).cells)
    new_steps, new_crowded = (float(values[grid_map.start])
                              for values in policy_expectations(new_plan))
    details.update(reachable=True, new_route=new_route, new_expected_steps=new_steps,
                   new_expected_crowded=new_crowded)
    averages = _averages(steps, crowded, new_steps, new_crowded)
    if new_route == old_route:
        if cell not in {step.cell for step in walk(plan, Coverage.CONTINGENCY)}:
            return (f"If {where} were blocked, nothing would change: the plan never takes the "
                    "robot there, not even by slipping.", details)
        return (f"If {where} were blocked, the route would stay the same "
                f"({len(old_route) - 1} steps), and {averages}, as the robot could no "
                f"longer slip into grid {cell}.", details)
    dropped = [c for c in old_route if c not in new_route]
    added = [c for c in new_route if c not in old_route]
    change = f"the robot would no longer pass through {cells_text(dropped)}"
    if added:
        change += f", and would go through {cells_text(added)} instead"
    old_length, new_length = len(old_route) - 1, len(new_route) - 1
    length = (f"still {new_length} steps" if new_length == old_length
              else f"{new_length} steps instead of {old_length}")
    return (f"If {where} were blocked, {change}: {length}. "
            f"{averages[0].upper()}{averages[1:]}.", details)
