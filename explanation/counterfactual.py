"""The best plan that does the opposite: through a cell, around it, or for another objective.

"Why through grid 13?" is answered against the best plan that avoids grid 13 (the MDP
re-solved with the cell made an obstacle), "why not through grid 13?" against the best
plan that must pass it, "why the long way?" against the shortest plan. Every option is
costed under the asked plan's own measure, ``E[steps] + w * E[crowded entries]`` from the
start, so the numbers compare like with like.

The best plan through cell c: reaching c first and then following the plan is a two-phase
problem; the optimal first phase is the plan for the map whose destination is c (once
there the cost to go, V(c), no longer depends on how c was reached), so

    cost_through(c) = V_c(start) + w * crowded(c) + V(c),

(the first leg ends by entering c, whose crowd the first leg's map, with c as its
destination, does not count), with the expected steps and crowded entries split the same
way.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from navexplain.explanation.contrast import policy_expectations
from navexplain.planning import (
    CellKind,
    GridMap,
    GridMDP,
    Objective,
    Plan,
    UnreachableDestinationError,
    nominal_route,
    solve,
)

__all__ = ["RouteOption", "around", "for_objective", "planned", "through"]


class RouteOption(NamedTuple):
    """One way from the start to the destination, costed under the asked plan's measure.

    Attributes:
        route: its nominal route (cells, the destination last).
        expected_steps: E[steps] from the start, with slips.
        expected_crowded: E[crowded entries] from the start, with slips.
        cost: ``expected_steps + w * expected_crowded`` with the asked plan's weight w.
    """

    route: tuple[int, ...]
    expected_steps: float
    expected_crowded: float
    cost: float

    @property
    def moves(self) -> int:
        """Moves on the nominal route."""
        return len(self.route) - 1

    def crowded_cells(self, grid_map: GridMap) -> tuple[int, ...]:
        """The crowded cells its nominal route enters."""
        return tuple(cell for cell in self.route[1:] if grid_map.is_crowded(cell))

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"route": list(self.route), "expected_steps": self.expected_steps,
                "expected_crowded": self.expected_crowded, "expected_cost": self.cost}


def _option(plan: Plan, weight: float, start: int | None = None) -> RouteOption:
    start = plan.mdp.grid_map.start if start is None else start
    steps, crowded = (float(values[start]) for values in policy_expectations(plan))
    route = tuple(step.cell for step in nominal_route(plan.mdp, plan.policy, start))
    return RouteOption(route, steps, crowded, steps + weight * crowded)


def planned(plan: Plan) -> RouteOption:
    """The plan itself."""
    return _option(plan, plan.crowd_weight)


def for_objective(plan: Plan, objective: Objective) -> RouteOption:
    """The optimal plan for ``objective`` on the same MDP, costed under ``plan``'s measure."""
    other = solve(plan.mdp, objective)
    return _option(other, plan.crowd_weight)


def around(plan: Plan, cell: int) -> RouteOption | None:
    """The best plan that never enters ``cell`` (None when the cell cannot be avoided)."""
    mdp = GridMDP(plan.mdp.grid_map.with_obstacle(cell), plan.mdp.transition_model)
    try:
        other = solve(mdp, plan.objective, plan.crowd_weight)
    except UnreachableDestinationError:
        return None
    return _option(other, plan.crowd_weight)


def through(plan: Plan, cell: int) -> RouteOption | None:
    """The best plan that passes ``cell`` and then follows ``plan`` (None if it cannot)."""
    grid_map = plan.mdp.grid_map
    if cell == grid_map.start or cell == grid_map.destination:
        return planned(plan)
    if not plan.can_reach(cell):
        return None
    kinds = grid_map.kinds.copy()
    kinds.flat[grid_map.destination] = CellKind.CORRIDOR
    kinds.flat[int(cell)] = CellKind.DESTINATION
    first_leg_map = GridMap(kinds, grid_map.name, grid_map.description, grid_map.regions,
                            {c: n for c, n in grid_map.names.items() if c != cell},
                            grid_map.source)
    first_mdp = GridMDP(first_leg_map, plan.mdp.transition_model)
    try:
        first = solve(first_mdp, plan.objective, plan.crowd_weight)
    except UnreachableDestinationError:
        return None
    to_cell = _option(first, plan.crowd_weight)
    steps, crowded = (float(values[cell]) for values in policy_expectations(plan))
    if not np.isfinite(to_cell.cost):
        return None
    onward = tuple(step.cell for step in nominal_route(plan.mdp, plan.policy, cell))[1:]
    # the first leg's map has no crowd in ``cell`` (it is the destination there), yet the
    # robot enters it once, at the end of that leg
    entered = float(grid_map.is_crowded(cell))
    return RouteOption(to_cell.route + onward, to_cell.expected_steps + steps,
                       to_cell.expected_crowded + entered + crowded,
                       to_cell.cost + plan.crowd_weight * entered + steps
                       + plan.crowd_weight * crowded)
