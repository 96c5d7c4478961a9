"""Exact route statistics of any policy: nominal route, expected costs, reach probability.

Everything here is computed exactly (linear algebra, or iteration to a residual bound
with a stated error bound), never by sampling. For a proper policy ``pi`` and a
per-entry cost ``c`` (the cost of a step that ends in ``s'``), the expected total cost to
the destination solves

    x(D) = 0,   x(s) = sum_s' P(s' | s, pi(s)) * (c(s') + x(s')).

``c = 1`` gives E[steps] and ``c = crowded`` gives E[crowded entries]. Small problems are
solved directly (dense LU); large ones by Gauss-Seidel sweeps in a compiled kernel
(``navexplain.planning.kernels``), ordered by how many intended moves lead each cell to the
destination, until the residual ``r = max |T_pi x - x|`` is below a bound. Then the error
is at most ``r * E[steps]`` in every cell (``x - x* = sum_t P^t (T_pi x - x)`` summed
over the expected number of steps).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from navexplain.planning.errors import PolicyError
from navexplain.planning.iteration import converge, slip_tables, use_kernel
from navexplain.planning.mdp import Action, GridMDP

__all__ = [
    "ROUTE_TEXT_LIMIT",
    "RouteStatistics",
    "RouteStep",
    "format_route",
    "nominal_route",
    "policy_values",
    "reach_probability",
    "route_statistics",
]

_DENSE_LIMIT = 1200  # states up to which a dense direct solve is the fastest exact method
_RESIDUAL_TOLERANCE = 1e-10
#: Reach probability on the kernel path drops masses below this; the dropped total is
#: bounded and is at most ``steps * num_cells * _NEGLIGIBLE_MASS`` (far below 1e-15).
_NEGLIGIBLE_MASS = 1e-30


class RouteStep(NamedTuple):
    """One state of a route and the action the policy takes there."""

    cell: int
    action: Action

    def __str__(self) -> str:
        """The spec's route notation: ``20E`` (cell and the move's initial), ``4stop``."""
        return f"{self.cell}{'stop' if self.action is Action.STOP else self.action.name[0]}"


#: Routes longer than this are written by their ends (see ``format_route``).
ROUTE_TEXT_LIMIT = 40


def format_route(route: Sequence[RouteStep], limit: int = ROUTE_TEXT_LIMIT) -> str:
    """A route as the spec's table writes it: ``20E 21E 22N 17N 12E 13N 8E 9N 4stop``.

    A route of more than ``limit`` states shows its first and last ``limit // 4``, with
    the number left out between them.

    Example:
        >>> format_route([RouteStep(20, Action.EAST), RouteStep(21, Action.STOP)])
        '20E 21stop'
    """
    words = [str(step) for step in route]
    if len(words) > limit:
        keep = limit // 4
        words[keep:-keep] = [f"... ({len(words) - 2 * keep} more) ..."]
    return " ".join(words)


class RouteStatistics(NamedTuple):
    """Expected costs from one cell under a policy, and those of the nominal route."""

    expected_steps: float
    expected_crowded: float
    nominal_steps: int
    nominal_crowded: int


def nominal_route(mdp: GridMDP, policy: np.ndarray, start: int | None = None
                  ) -> tuple[RouteStep, ...]:
    """The route the policy takes when every move reaches its intended cell.

    Starts at ``start`` (default: the map's start) and ends with the destination and
    ``STOP``.

    Raises:
        PolicyError: when the policy has no action on the way, or runs in a circle.
    """
    cell = mdp.start if start is None else int(start)
    route, seen = [], set()
    while True:
        code = int(policy[cell])
        if code < 0:
            raise PolicyError(f"the policy has no action in cell {cell}: the destination "
                              "is unreachable from there")
        action = Action(code)
        route.append(RouteStep(cell, action))
        if action is Action.STOP:
            return tuple(route)
        seen.add(cell)
        cell = mdp.move(cell, action)
        if cell in seen:
            raise PolicyError(f"the policy's nominal route runs in a circle at cell {cell}")


def _policy_targets(mdp: GridMDP, policy: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Per outcome kind: the cell each cell's policy move reaches, and its probability."""
    moving = np.clip(policy.astype(np.int64), 0, 3)
    rows = np.arange(mdp.num_cells)
    return [(cells[rows, moving], probability) for cells, probability in mdp.slip_targets()]


def _proper_cells(mdp: GridMDP, policy: np.ndarray,
                  targets: list[tuple[np.ndarray, float]]) -> np.ndarray:
    """Cells from which the policy reaches the destination with probability 1 (small maps)."""
    acting = (policy >= 0) & (policy != Action.STOP)
    # Reverse reachability: cells that can reach the destination with positive probability.
    can_reach = np.zeros(mdp.num_cells, dtype=bool)
    can_reach[mdp.destination] = True
    while True:
        grown = can_reach.copy()
        for cells, _ in targets:
            grown |= acting & can_reach[cells]
        if np.array_equal(grown, can_reach):
            break
        can_reach = grown
    # A cell is proper when no outcome ever leads to a cell that cannot reach it.
    proper = can_reach.copy()
    while True:
        shrunk = proper.copy()
        for cells, _ in targets:
            shrunk &= ~acting | proper[cells]
        if np.array_equal(shrunk, proper):
            return proper
        proper = shrunk


def policy_values(mdp: GridMDP, policy: np.ndarray, entry_cost: np.ndarray,
                  kernel: bool | None = None) -> np.ndarray:
    """Expected total ``entry_cost`` to the destination under ``policy``, for every cell.

    Args:
        mdp: the MDP.
        policy: ``(num_cells,)`` ``Action`` codes, -1 where there is none.
        entry_cost: ``(num_cells,)`` non-negative cost of a step that ends in each cell.
        kernel: use the compiled kernel (True), NumPy (False), or decide by map size (None).

    Returns:
        ``(num_cells,)`` float array; ``inf`` where the policy is not proper. On the
        kernel path every entry is within ``1e-10 * max(1, max x) * E[steps]`` of exact.
    """
    entry_cost = np.asarray(entry_cost, dtype=np.float64)
    if use_kernel(mdp, kernel):
        return _kernel_policy_values(mdp, np.asarray(policy, dtype=np.int8), entry_cost)
    targets = _policy_targets(mdp, policy)
    proper = _proper_cells(mdp, policy, targets)
    inside = proper.copy()
    inside[mdp.destination] = False
    states = np.flatnonzero(inside)
    values = np.zeros(mdp.num_cells)
    step_cost = np.zeros(mdp.num_cells)
    for cells, probability in targets:
        step_cost += probability * entry_cost[cells]
    if states.size <= _DENSE_LIMIT:
        index = np.full(mdp.num_cells, -1)
        index[states] = np.arange(states.size)
        matrix = np.eye(states.size)
        for cells, probability in targets:
            columns = index[cells[states]]
            keep = columns >= 0
            np.add.at(matrix, (np.flatnonzero(keep), columns[keep]), -probability)
        values[states] = np.linalg.solve(matrix, step_cost[states])
    else:
        while True:  # Jacobi: only for mid-size maps forced onto the NumPy path
            updated = step_cost.copy()
            for cells, probability in targets:
                updated += probability * values[cells]
            residual = np.abs(updated[states] - values[states]).max(initial=0.0)
            values[states] = updated[states]
            if residual < _RESIDUAL_TOLERANCE * max(1.0, float(values.max())):
                break
    values[~proper] = np.inf
    return values


def _kernel_policy_values(mdp: GridMDP, policy: np.ndarray,
                          entry_cost: np.ndarray) -> np.ndarray:
    """``policy_values`` by compiled Gauss-Seidel sweeps, certified by the residual."""
    from navexplain.planning import kernels

    tables = slip_tables(mdp.transition_model)
    proper = np.empty(mdp.num_cells, dtype=np.bool_)
    kernels.proper_cells(mdp.neighbours, tables.weights, policy, mdp.destination, proper)
    acting = np.where(proper, policy, -1).astype(np.int8)
    depth = np.empty(mdp.num_cells, dtype=np.int64)
    order = np.empty(mdp.num_cells, dtype=np.int64)
    count = kernels.policy_order(mdp.neighbours, acting, mdp.destination, depth, order)
    # Renumber the proper cells in sweep order (the destination first), as the solver
    # does; a zero-probability direction towards a cell outside counts as blocked.
    order = order[:count]
    position = np.full(mdp.num_cells, -1, dtype=np.int64)
    position[order] = np.arange(count)
    neighbours = position[mdp.neighbours[order]]
    neighbours = np.where(neighbours >= 0, neighbours, np.arange(count)[:, None])
    cost = entry_cost[order]
    moves = acting[order]
    sweep = np.arange(1, count)
    after = cost.copy()  # x = 0 to start: after = x + cost

    def sweeps(change_tolerance: float, max_sweeps: int) -> None:
        kernels.policy_sweeps(neighbours, tables.weights, tables.stay_probability, cost, sweep,
                              after, moves, change_tolerance, max_sweeps)

    def relative_residual() -> float:
        # Relative to the values, as round-off is: entry costs may all be 0 or all be 1.
        swept = after - cost
        residual = kernels.policy_residual(neighbours, tables.weights,
                                           tables.stay_probability, cost, sweep, swept, moves)
        return residual / max(1.0, float(swept.max(initial=0.0)))

    converge(sweeps, relative_residual, _RESIDUAL_TOLERANCE)
    values = np.full(mdp.num_cells, np.inf)
    values[order] = after - cost
    values[order[0]] = 0.0  # the destination
    return values


def route_statistics(mdp: GridMDP, policy: np.ndarray, cell: int | None = None,
                     kernel: bool | None = None) -> RouteStatistics:
    """E[steps] and E[crowded entries] from ``cell`` (default: the start), and the nominal ones.

    ``kernel`` chooses the compiled or NumPy path as in ``policy_values``.
    """
    cell = mdp.start if cell is None else int(cell)
    steps = policy_values(mdp, policy, np.ones(mdp.num_cells), kernel)
    crowded = policy_values(mdp, policy, mdp.crowded, kernel)
    route = nominal_route(mdp, policy, cell)
    nominal_crowded = sum(int(mdp.crowded[step.cell]) for step in route[1:])
    return RouteStatistics(float(steps[cell]), float(crowded[cell]), len(route) - 1,
                           nominal_crowded)


def reach_probability(mdp: GridMDP, policy: np.ndarray, steps: int,
                      cell: int | None = None, kernel: bool | None = None) -> float:
    """Probability that the policy reaches the destination within ``steps`` steps from ``cell``.

    The state distribution is pushed forward ``steps`` times (exact; no sampling). The
    kernel path (large maps) visits only cells that hold probability and drops masses
    below 1e-30, so its answer is low by less than ``steps * num_cells * 1e-30``.
    """
    if steps < 0:
        raise ValueError(f"steps must be non-negative, got {steps}")
    origin = mdp.start if cell is None else int(cell)
    if use_kernel(mdp, kernel):
        from navexplain.planning import kernels

        tables = slip_tables(mdp.transition_model)
        arrived, _ = kernels.reach_within(
            mdp.neighbours, tables.weights, tables.stay_probability,
            np.clip(np.asarray(policy, dtype=np.int64), 0, 3),
            mdp.destination, origin, int(steps), _NEGLIGIBLE_MASS,
            np.zeros(mdp.num_cells), np.zeros(mdp.num_cells))
        return float(arrived)
    targets = _policy_targets(mdp, policy)
    distribution = np.zeros(mdp.num_cells)
    distribution[origin] = 1.0
    for _ in range(steps):
        moved = np.zeros(mdp.num_cells)
        moved[mdp.destination] = distribution[mdp.destination]
        active = distribution.copy()
        active[mdp.destination] = 0.0
        for cells, probability in targets:
            moved += np.bincount(cells, weights=probability * active, minlength=mdp.num_cells)
        distribution = moved
    return float(distribution[mdp.destination])
