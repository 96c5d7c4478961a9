"""Planning: grid maps, the navigation MDP, exact planners and route statistics.

Imports nothing of navexplain's other packages and needs only NumPy.
"""

from navexplain.planning.errors import (
    ConvergenceError,
    MapError,
    NavexplainError,
    PolicyError,
    UnknownMapError,
    UnreachableDestinationError,
)
from navexplain.planning.maps import (
    CellKind,
    GridMap,
    bundled_map_names,
    format_map,
    load_map,
    parse_map,
)
from navexplain.planning.mdp import (
    MOVES,
    Action,
    GridMDP,
    Objective,
    SlipKind,
    Transition,
    TransitionModel,
)
from navexplain.planning.solver import Plan, evaluate_policy, solve
from navexplain.planning.statistics import (
    ARRIVAL_TOLERANCE,
    Arrival,
    RouteStatistics,
    RouteStep,
    arrival,
    format_route,
    nominal_route,
    policy_values,
    reach_probability,
    route_statistics,
)

# Sorted, as ruff's RUF022 wants; the imports above group the names by module.
__all__ = [
    "ARRIVAL_TOLERANCE",
    "MOVES",
    "Action",
    "Arrival",
    "CellKind",
    "ConvergenceError",
    "GridMDP",
    "GridMap",
    "MapError",
    "NavexplainError",
    "Objective",
    "Plan",
    "PolicyError",
    "RouteStatistics",
    "RouteStep",
    "SlipKind",
    "Transition",
    "TransitionModel",
    "UnknownMapError",
    "UnreachableDestinationError",
    "arrival",
    "bundled_map_names",
    "evaluate_policy",
    "format_map",
    "format_route",
    "load_map",
    "nominal_route",
    "parse_map",
    "policy_values",
    "reach_probability",
    "route_statistics",
    "solve",
]
