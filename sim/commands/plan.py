"""``navexplain plan``: the optimal plan, its nominal route and statistics."""

from __future__ import annotations

import argparse

from planning import (
    Action,
    GridMDP,
    Objective,
    Plan,
    load_map,
    nominal_route,
    reach_probability,
    route_statistics,
    solve,
)
from sim.arguments import add_json_argument, add_map_argument, add_objective_argument, print_result

HELP = "plan; print the nominal route and its statistics"

_ARROWS = {Action.NORTH: "^", Action.SOUTH: "v", Action.EAST: ">", Action.WEST: "<"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``MAP [--objective O] [--json]``."""
    add_map_argument(parser)
    add_objective_argument(parser)
    add_json_argument(parser)


def plan_document(plan: Plan) -> dict:
    """The JSON form of a plan: route, expected steps and crowded entries, and more."""
    mdp = plan.mdp
    route = nominal_route(mdp, plan.policy)
    statistics = route_statistics(mdp, plan.policy)
    return {
        "map": mdp.grid_map.name,
        "objective": plan.objective.value,
        "crowd_weight": plan.crowd_weight,
        "route": [{"cell": step.cell, "action": step.action.word} for step in route],
        "expected_steps": statistics.expected_steps,
        "expected_crowded": statistics.expected_crowded,
        "expected_cost": float(plan.values[mdp.start]),
        "nominal_steps": statistics.nominal_steps,
        "nominal_crowded": statistics.nominal_crowded,
        # How likely the robot arrives within twice the nominal route's length.
        "reach_probability": {
            "within_steps": 2 * statistics.nominal_steps,
            "probability": reach_probability(mdp, plan.policy, 2 * statistics.nominal_steps),
        },
    }


def route_text(route: list[dict]) -> str:
    """A route as the spec's table writes it: ``20E 21E 22N ... 4stop``."""
    words = ("stop" if step["action"] == "stop" else step["action"][0].upper() for step in route)
    return " ".join(f"{step['cell']}{word}" for step, word in zip(route, words, strict=True))


def draw_route(plan: Plan) -> str:
    """The map with the nominal route drawn as arrows (^ v > <), one row per line."""
    grid_map = plan.mdp.grid_map
    symbols = [[grid_map.kind(grid_map.cell(r, c)).symbol for c in range(grid_map.num_cols)]
               for r in range(grid_map.num_rows)]
    for step in nominal_route(plan.mdp, plan.policy):
        if step.action in _ARROWS and step.cell != grid_map.start:
            row, col = grid_map.row_col(step.cell)
            symbols[row][col] = _ARROWS[step.action]
    return "\n".join("  " + " ".join(row) for row in symbols)


def run(args: argparse.Namespace) -> int:
    """Plan and print."""
    grid_map = load_map(args.map)
    plan = solve(GridMDP(grid_map), Objective.parse(args.objective))
    document = plan_document(plan)
    text = "\n".join([
        f"map {grid_map.name} ({grid_map.num_rows}x{grid_map.num_cols}), objective "
        f"{plan.objective.value}",
        f"route: {route_text(document['route'])}",
        f"expected steps {document['expected_steps']:.3f}, expected crowded entries "
        f"{document['expected_crowded']:.3f} (nominal route: {document['nominal_steps']} "
        f"steps, {document['nominal_crowded']} crowded); reaches the destination within "
        f"{document['reach_probability']['within_steps']} steps with probability "
        f"{document['reach_probability']['probability']:.3f}",
        "",
        draw_route(plan) if grid_map.num_cols <= 60 else "  (map too wide to draw)",
    ])
    print_result(args, document, text)
    return 0
