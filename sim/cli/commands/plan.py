"""``navexplain plan``: the optimal plan, its nominal route and statistics.

Text output (``navexplain plan paper``)::

    paper (5x5), shortest: from the start (cell 20) to the destination (cell 4)
    route: 20E 21E 22N 17N 12E 13N 8E 9N 4stop
    expected steps 10.613 (nominal route 8), expected crowded entries 1.540 (nominal route 1)
    reaches the destination within 16 steps with probability 0.9...

      map          route
      . . . . D    . . . . D
      ...

``--json`` prints ``plan_document``: ``route`` (a list of ``{"cell", "action"}``, the
destination last with ``stop``), ``expected_steps``, ``expected_crowded`` and more.
"""

from __future__ import annotations

import argparse

from navexplain.planning import (
    Action,
    Objective,
    Plan,
    RouteStep,
    arrival,
    format_route,
    load_map,
    route_statistics,
)
from navexplain.sim.cli.arguments import (
    add_json_argument,
    add_map_argument,
    add_objective_argument,
    long_job,
    print_result,
    solved,
    transition_model,
)

HELP = "plan; print the nominal route and its statistics"

_ARROWS = {Action.NORTH: "^", Action.SOUTH: "v", Action.EAST: ">", Action.WEST: "<"}
#: Widest map drawn beside its route; wider ones show the route alone, up to _MAX_DRAWN.
_MAX_SIDE_BY_SIDE, _MAX_DRAWN = 40, 80
_LEGEND = ("legend: . corridor  x crowded  # obstacle  S start  D destination  L landmark  "
           "^ v > < the route")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``MAP [--objective O] [--json]``."""
    add_map_argument(parser)
    add_objective_argument(parser)
    add_json_argument(parser)


def plan_document(plan: Plan) -> dict:
    """The JSON form of a plan: route, expected steps and crowded entries, and more.

    Keys: ``map``, ``objective``, ``crowd_weight``, ``start``, ``destination``, ``route``
    (``[{"cell": int, "action": str}]``, ending with the destination and ``stop``),
    ``expected_steps``, ``expected_crowded``, ``expected_cost`` (the objective's value at
    the start), ``nominal_steps``, ``nominal_crowded`` and ``reach_probability`` (of
    arriving within twice the nominal route's number of steps: ``within_steps``,
    ``probability`` and its ``error_bound``, the exact value lying within it).
    """
    mdp = plan.mdp
    route = plan.route
    # The plan's values order the evaluation sweeps (each cell after those its moves lead to).
    statistics = route_statistics(mdp, plan.policy, guide=plan.values,
                                  crowd_weight=plan.crowd_weight)
    within = 2 * statistics.nominal_steps
    arrives = arrival(mdp, plan.policy, within, guide=plan.values)
    return {
        "map": mdp.grid_map.name,
        "objective": plan.objective.value,
        "crowd_weight": plan.crowd_weight,
        "start": mdp.start,
        "destination": mdp.destination,
        "route": [{"cell": step.cell, "action": step.action.word} for step in route],
        "expected_steps": statistics.expected_steps,
        "expected_crowded": statistics.expected_crowded,
        "expected_cost": float(plan.values[mdp.start]),
        "nominal_steps": statistics.nominal_steps,
        "nominal_crowded": statistics.nominal_crowded,
        "reach_probability": {
            "within_steps": within,
            "probability": arrives.probability,
            "error_bound": arrives.error_bound,
        },
    }


def draw_route(plan: Plan, route: tuple[RouteStep, ...] | None = None,
               numbered: bool = False) -> str:
    """The map and, beside it, the nominal route drawn as arrows (^ v > <).

    Maps wider than 40 cells show the route alone; wider than 80, a note instead.
    ``numbered``: the route on the map with rulers instead, so every cell can be named:
    each row starts with the id of its first cell and each column is headed by what it
    adds ("+3"), so the cell under "+3" in row "10" is grid 13.
    """
    grid_map = plan.mdp.grid_map
    if grid_map.num_cols > _MAX_DRAWN:
        return f"  (the map is {grid_map.num_cols} cells wide: too wide to draw)"
    symbols = [[grid_map.kind(grid_map.cell(r, c)).symbol for c in range(grid_map.num_cols)]
               for r in range(grid_map.num_rows)]
    drawn = [row.copy() for row in symbols]
    for step in route or plan.route:
        if step.action in _ARROWS and step.cell != grid_map.start:
            row, col = grid_map.row_col(step.cell)
            drawn[row][col] = _ARROWS[step.action]
    if numbered:
        label = len(str(grid_map.num_cells - 1))
        column = max(len(f"+{grid_map.num_cols - 1}"), 2)
        lines = ["  cell id = the row's number + the column's"]
        lines.append(" " * (label + 3) + "".join(f"{f'+{c}':>{column + 1}}"
                                                  for c in range(grid_map.num_cols)))
        lines += [f"  {grid_map.cell(r, 0):>{label}} " + "".join(f"{symbol:>{column + 1}}"
                                                                for symbol in row)
                  for r, row in enumerate(drawn)]
        return "\n".join([*lines, _LEGEND])
    if grid_map.num_cols > _MAX_SIDE_BY_SIDE:
        return "\n".join("  " + " ".join(row) for row in drawn)
    width = 2 * grid_map.num_cols - 1
    lines = [f"  {'map':<{width}}    route"]
    lines += [f"  {' '.join(plain)}    {' '.join(route_row)}"
              for plain, route_row in zip(symbols, drawn, strict=True)]
    return "\n".join([*lines, _LEGEND])


def _place(plan: Plan, cell: int) -> str:
    place = plan.mdp.grid_map.place_name(cell)
    return f"{place} (cell {cell})" if place else f"cell {cell}"


def plan_text(plan: Plan, document: dict) -> str:
    """The text form of ``plan_document(plan)``: a header, the route, its statistics, a map."""
    grid_map = plan.mdp.grid_map
    objective = plan.objective.value
    if plan.crowd_weight != plan.objective.default_crowd_weight or (
            plan.objective is Objective.BALANCED):
        objective += f" (crowd weight {plan.crowd_weight:g})"
    reach = document["reach_probability"]
    return "\n".join([
        f"{grid_map.name} ({grid_map.num_rows}x{grid_map.num_cols}), {objective}: from "
        f"{_place(plan, document['start'])} to {_place(plan, document['destination'])}",
        f"route: {format_route(plan.route)}",
        f"expected steps {document['expected_steps']:.3f} (nominal route "
        f"{document['nominal_steps']}), expected crowded entries "
        f"{document['expected_crowded']:.3f} (nominal route {document['nominal_crowded']})",
        f"reaches the destination within {reach['within_steps']} steps with probability "
        f"{reach['probability']:.3f}",
        "",
        draw_route(plan),
    ])


def run(args: argparse.Namespace) -> int:
    """Plan and print."""
    grid_map = load_map(args.map)
    plan = solved(grid_map, Objective.parse(args.objective), transition_model(args))
    document = long_job("computing the route's statistics", lambda: plan_document(plan),
                        grid_map)
    print_result(args, document, plan_text(plan, document))
    return 0
