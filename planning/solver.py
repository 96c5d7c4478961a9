"""Exact undiscounted stochastic-shortest-path planning for the grid MDP.

For an objective with crowd weight ``w`` the optimal values solve the Bellman equation
(discount 1, because the task ends at the destination and only proper policies count):

    V(D) = 0,
    V(s) = min_a Q(s, a),   Q(s, a) = sum_s' P(s' | s, a) * (1 + w * crowded(s') + V(s')).

Cells outside the destination's connected component cannot reach it and get ``inf``;
they are left out of every computation, so they cost nothing. Every cell inside it can
(a move reaches its intended neighbour with positive probability), so the optimal
policy is proper there.

Method: value iteration with each cell's self-loop (staying put, bumping into a wall)
solved exactly. Small maps use vectorised Jacobi sweeps in NumPy from the breadth-first
distances, and where those crawl (large crowd weights) policy iteration whose
evaluations are direct solves (``JACOBI_CHECKS``, ``_policy_iteration``); large maps
(``KERNEL_MIN_CELLS``) use Gauss-Seidel sweeps in a compiled kernel
(``navexplain.planning.kernels``) from above, ``START_ABOVE`` times the costs of a
relaxed deterministic problem (breadth-first distances over the expected progress per
step where no cell costs anything to enter; Dijkstra on the expected one-step costs
otherwise), in the order of those costs, with the cells renumbered in that order
(forward sweeps): lagged sweeps first (renumbered in the order of their values once
they are close, ``iteration.RENUMBER_BELOW``, where cells cost to enter: the relaxed
costs leave out where slips lead), then, renumbered in the order of their values,
plain sweeps window by window to finish (``iteration.lagged_then_windowed``); on open
floors (their irregular cells along a few lines: the map's edges, a crowd's edges) the
windows start at once (``windows_first``), and where values jump between neighbours they
lag the neighbours beyond them (``kernels.windowed_sweeps``). No transition matrix is
built: the neighbour table of ``GridMDP`` is the model.

Stopping rule and error bound: iteration stops when the Bellman residual
``eps = max_s |(BV)(s) - V(s)|`` is at most ``tolerance`` (not when values stop
changing), or at round-off where the values are so large that round-off alone leaves
more (``iteration.ROUND_OFF``: 64 ulps of the largest value, 1.9e-10 for the 1.3e4 of a
random 3000x3000 map's safest values). Every step costs at least 1, so a policy's
expected number of steps is at most its cost, and (Bertsekas' SSP bounds with unit
costs) ``V / (1 + eps) <= V* <= V / (1 - eps)``: the values are within a relative
``eps / (1 - eps)`` of the optimum, stated in ``Plan.error_bound``.

Tie-break: the greedy policy takes the move with the smallest Q-value; moves whose Q-values
are within ``GREEDY_TIE_TOLERANCE`` (relative) of the smallest count as tied, and the first
of them in ``MOVES`` order (north, south, east, west) wins. This makes the policy
deterministic and independent of round-off. The tolerance is tight because every step
of the policy may lose it: a greedy policy that takes moves up to ``delta`` worse has
expected costs up to ``delta * E[steps]`` above the values, and on an open floor a
looser 1e-9 cost 7e-9 relative at 1000x1000, 70 times the residual bound (the policy
slid along the walls). ``TIE_TOLERANCE`` (looser) is for callers that compare the
costs of moves computed another way, with more round-off.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np
from navexplain.planning.errors import ConvergenceError, PolicyError, UnreachableDestinationError
from navexplain.planning.iteration import (
    MAX_WINDOWED_PASSES,
    ROUND_OFF,
    in_grid_order,
    lagged_then_windowed,
    level_width,
    positions,
    reaches_beyond_windows,
    renumbered_table,
    slip_tables,
    use_kernel,
    window_bounds,
    windows_first,
)
from navexplain.planning.mdp import Action, GridMDP, Objective, SlipKind
from navexplain.planning.statistics import (
    DENSE_LIMIT,
    RouteStep,
    format_route,
    nominal_route,
    policy_values,
)

__all__ = ["GREEDY_TIE_TOLERANCE", "RESIDUAL_TOLERANCE", "START_ABOVE", "TIE_TOLERANCE", "Plan",
           "evaluate_policy", "solve"]

#: Relative tolerance under which two move costs count as tied when compared by callers.
TIE_TOLERANCE = 1e-9
#: Relative tolerance under which two Q-values tie for the greedy policy (see above).
GREEDY_TIE_TOLERANCE = 1e-13
#: Default bound on the Bellman residual (absolute): values within relative 1e-10.
RESIDUAL_TOLERANCE = 1e-10
#: The compiled solver starts from the relaxed problem's costs times this, above the
#: optimal values: the relaxation leaves out where slips lead, so its costs are close to
#: the optimum on open floors (within 0.5 %) and far below it where slips lead into
#: crowds or round obstacles. From below, value iteration converges slowly on crowded
#: maps: a cell takes the move towards its lowest neighbour, and a neighbour not yet swept
#: holds a stale underestimate, so the minimum picks it, and the correct values reach out
#: from the destination a few levels a sweep (random 1000x1000, safest: a front of
#: unconverged cells, 240 sweeps). From above a stale neighbour looks worse than it is and
#: the minimum takes the updated one: 63 sweeps; shortest 45 either way, a maze 16, open
#: floors' windows as many. 1.3 to 2 made no difference there; 1 is the old start.
START_ABOVE = 1.5
#: The NumPy path's Jacobi certifications (8 sweeps each) before policy iteration takes
#: over: the benchmark's map kinds at 10x10 and 31x31 (seeds 0 and 3), every objective,
#: took 7-45 (random 31x31 safest the most; a 31x31 maze 40-41); crowd weights of 10^4
#: and more 180-1400, or for ever.
JACOBI_CHECKS = 64
#: A bound on policy iteration's improvements (random 20x20 to 34x34 maps with crowd
#: weights of 10^4 to 10^8: at most 17 with the repair of ``_policy_iteration``).
MAX_POLICY_ITERATIONS = 1000
_NO_ACTION = -1


@dataclass(frozen=True, eq=False)
class Plan:
    """A policy for one objective with its values and Q-values.

    Attributes:
        mdp: the MDP planned on.
        objective: the objective planned for.
        crowd_weight: the weight ``w`` of R2 in the cost ``R1 + w * R2``.
        values: ``(num_cells,)`` expected cost to go; ``inf`` where the destination is
            unreachable (and on obstacles), 0 at the destination.
        q_values: ``(num_cells, 4)`` expected cost of each move then following the policy;
            ``inf`` where unreachable.
        policy: ``(num_cells,)`` int8 ``Action`` codes; -1 where there is no action.
        optimal: whether the policy is optimal for the objective (False for a policy
            evaluated from outside that is not).
        error_bound: the values are within this relative error of the exact ones (from
            the certified Bellman residual; 0 for an evaluated policy, solved directly or
            to round-off).
    """

    mdp: GridMDP
    objective: Objective
    crowd_weight: float
    values: np.ndarray
    q_values: np.ndarray
    policy: np.ndarray
    optimal: bool = True
    error_bound: float = 0.0

    def action(self, cell: int) -> Action | None:
        """The policy's action in ``cell``, or None where the destination is unreachable."""
        code = int(self.policy[int(cell)])
        return None if code == _NO_ACTION else Action(code)

    def can_reach(self, cell: int) -> bool:
        """Whether the destination is reachable from ``cell``."""
        return bool(np.isfinite(self.values[int(cell)]))

    @functools.cached_property
    def route(self) -> tuple[RouteStep, ...]:
        """The nominal route from the start, every move to its intended cell."""
        return nominal_route(self.mdp, self.policy)

    def __str__(self) -> str:
        """``safest plan on paper: 20E 21E 22N ... 4stop``: the objective and the route."""
        route = format_route(self.route)
        return f"{self.objective.value} plan on {self.mdp.grid_map.name}: {route}"


def solve(mdp: GridMDP, objective: Objective | str, crowd_weight: float | None = None, *,
          tolerance: float = RESIDUAL_TOLERANCE, kernel: bool | None = None) -> Plan:
    """The optimal plan for ``objective`` (crowd weight: the objective's default if None).

    Args:
        mdp: the MDP.
        objective: what to minimise (an ``Objective`` or its name, e.g. ``"safest"``).
        crowd_weight: the weight ``w`` of R2 (default: the objective's).
        tolerance: stop when the Bellman residual is at most this (absolute, in (0, 1)).
        kernel: use the compiled kernel (True), NumPy (False), or decide by map size (None).

    Raises:
        UnreachableDestinationError: when the start cannot reach the destination.
        ConvergenceError: when the compiled sweeps cycle short of the fixed point on a
            map too large for a direct solve (slip models far from the paper's, with
            large crowd weights; see ``_unconverged``).
    """
    objective = Objective.parse(objective) if isinstance(objective, str) else objective
    weight = objective.default_crowd_weight if crowd_weight is None else float(crowd_weight)
    if weight < 0:
        raise ValueError(f"crowd_weight must be non-negative, got {weight}")
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance}")
    if use_kernel(mdp.num_cells, kernel):
        values, q_values, residual = _kernel_iteration(mdp, weight, tolerance)
    else:
        values, q_values, residual = _numpy_iteration(mdp, weight, tolerance)
    policy = _greedy(mdp, q_values, np.isfinite(values))
    return Plan(mdp, objective, weight, values, q_values, policy,
                error_bound=residual / (1.0 - residual))


def evaluate_policy(mdp: GridMDP, policy: object, objective: Objective | str,
                    crowd_weight: float | None = None, *, kernel: bool | None = None) -> Plan:
    """Evaluate a policy from elsewhere (e.g. a user's RL agent) for ``objective``.

    Args:
        mdp: the MDP.
        policy: one action per cell, as an array of shape ``(num_rows, num_cols)`` or
            ``(num_cells,)``, of ``Action``, action names ("north", "n") or codes; entries
            on obstacles and unreachable cells are ignored.
        objective: the objective whose costs to evaluate (an ``Objective`` or its name).
        crowd_weight: the R2 weight (default: the objective's).
        kernel: as in ``solve``.

    Returns:
        A ``Plan`` whose values are the policy's expected costs (``inf`` where it does not
        reach the destination with probability 1), whose Q-values are those of each move
        followed by the policy, and whose ``optimal`` says whether it is optimal.

    Raises:
        PolicyError: when the shape does not fit, an entry is not an action, the policy
            stops outside the destination, does not reach the destination from the start
            with probability 1, or its nominal route (every move as intended, the route
            an explanation tells) runs in a circle.
    """
    objective = Objective.parse(objective) if isinstance(objective, str) else objective
    weight = objective.default_crowd_weight if crowd_weight is None else float(crowd_weight)
    reachable = _reachable(mdp)
    codes = _policy_codes(mdp, policy, reachable)
    values = policy_values(mdp, codes, 1.0 + weight * mdp.crowded, kernel)
    if not np.isfinite(values[mdp.start]):
        raise PolicyError("the policy does not reach the destination from the start with "
                          "probability 1: it can get stuck in a loop it never leaves; "
                          "check the moves that lead away from the destination")
    nominal_route(mdp, codes)  # refuses a route that runs in a circle, as explaining it would
    q_values = _q_values(mdp, values, weight, reachable)
    optimal_values = solve(mdp, objective, weight, kernel=kernel).values
    optimal = bool(np.allclose(values[reachable], optimal_values[reachable], rtol=1e-7))
    return Plan(mdp, objective, weight, values, q_values, codes, optimal)


def _reachable(mdp: GridMDP, reachable: np.ndarray | None = None) -> np.ndarray:
    """Boolean mask of the cells that can reach the destination; raises if the start cannot."""
    if reachable is None:
        reachable = mdp.distances_to_destination() >= 0
    if not reachable[mdp.start]:
        raise UnreachableDestinationError(
            f"the destination (cell {mdp.destination}) cannot be reached from the start "
            f"(cell {mdp.start}): obstacles separate them; open a path between them")
    return reachable


def _numpy_iteration(mdp: GridMDP, weight: float,
                     tolerance: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Jacobi value iteration with self-loops solved exactly, from the BFS distances.

    Stops when the residual is at most ``tolerance`` or no longer falls at round-off
    (see the module's docstring). Where the sweeps crawl, after ``JACOBI_CHECKS``
    certifications, ``_policy_iteration`` takes over from their greedy policy. Returns
    the values, the Q-values and the certified Bellman residual.
    """
    distances = mdp.distances_to_destination()
    reachable = _reachable(mdp, distances >= 0)
    cells = _interior(mdp, reachable)
    entry_cost = weight * mdp.crowded
    # Per (cell, move): the probability of ending in the cell itself, and the other targets.
    targets = [(cells_of[cells], probability) for cells_of, probability in mdp.slip_targets()]
    self_probability = sum(probability * (moved == cells[:, None])
                           for moved, probability in targets)
    # A move whose every outcome stays (1 + 2e-16 in sum, by round-off: a cell walled
    # in on three sides, stay and slips weighted so) never leaves: its value is inf, not
    # the huge negative number that dividing by -2e-16 gave (the sweeps then diverged).
    moving = np.where(self_probability >= 1.0 - 1e-12, 0.0, 1.0 - self_probability)
    values = np.where(reachable, distances.astype(np.float64), 0.0)
    last = np.inf  # the last certification's residual
    # Policy iteration only where its evaluations are direct solves (``DENSE_LIMIT``).
    checks = range(JACOBI_CHECKS) if cells.size <= DENSE_LIMIT else itertools.count()
    for _ in checks:
        after = values + entry_cost
        for _ in range(8):  # sweeps between certifications (each certification is a backup)
            total = 1.0 + self_probability * entry_cost[cells, None]
            for moved, probability in targets:
                total += probability * np.where(moved == cells[:, None], 0.0, after[moved])
            with np.errstate(divide="ignore"):
                values[cells] = (total / moving).min(axis=1)
            after = values + entry_cost
        q_values = _q_values(mdp, values, weight, reachable)
        residual = _residual(values, q_values, cells)
        # Or once it no longer falls at round-off: with a crowd weight of 10^6 the values
        # reach 10^7, whose round-off alone is 2e-9 (the sweeps went on for ever).
        at_round_off = residual <= ROUND_OFF * float(values[cells].max(initial=0.0))
        if residual <= tolerance or (at_round_off and residual >= last):
            values[~reachable] = np.inf
            return values, q_values, residual
        last = residual
    return _policy_iteration(mdp, weight, tolerance, _greedy(mdp, q_values, reachable))


def _policy_iteration(mdp: GridMDP, weight: float, tolerance: float,
                      policy: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Howard's policy iteration from ``policy``, each evaluation a direct solve.

    For small maps whose Jacobi sweeps crawl: with large crowd weights the optimal
    policy waits between cells for a slip that avoids a crowd, and the sweeps' error
    there falls by a factor near 1 per sweep (a 31x31 random map, crowd weight 10^6:
    76 s of sweeps; 14 evaluations here, 0.2 s); and where the compiled sweeps cycle
    short of the fixed point (``_unconverged``). Evaluation: ``policy_values`` (a dense
    LU; at most ``DENSE_LIMIT`` states). Cells whose evaluation cannot be the
    policy's cost take their breadth-first move instead (it reaches a cell one move
    nearer with positive probability, so the new policy is proper): those the policy
    does not lead to the destination with probability 1 (``inf``), and those below
    their breadth-first distance, which every policy's cost is at least (each step
    costs 1 or more), where the system was too near singular for the LU: a greedy
    policy from the sweeps that nearly never leaves some cells (cond 7e16 on a 30x30
    map at crowd weight 2e7: values of -3.6e16, and 135 evaluations without this
    repair, 17 with it). From a proper policy every improvement is proper (SSP, every
    step costing at least 1). Improvement: a cell changes its move only where another is
    better by more than half the tolerance or the round-off of its value, so no cycle
    between moves tied to round-off; the residual returned is the one reached, at most
    that margin when the evaluations are exact.
    """
    distances = mdp.distances_to_destination()
    reachable = distances >= 0
    cells = _interior(mdp, reachable)
    step_cost = 1.0 + weight * mdp.crowded
    nearer = np.argmax(distances[mdp.neighbours] == distances[:, None] - 1, axis=1)
    for _ in range(MAX_POLICY_ITERATIONS):
        values = policy_values(mdp, policy, step_cost, kernel=False)
        stuck = reachable & ~(np.isfinite(values) & (values >= distances))
        if stuck.any():
            policy[stuck] = nearer[stuck]
            values = policy_values(mdp, policy, step_cost, kernel=False)
        q_values = _q_values(mdp, values, weight, reachable)
        kept = q_values[cells, policy[cells]]
        best = q_values[cells].min(axis=1)
        better = best < kept - np.maximum(tolerance / 2, ROUND_OFF * kept)
        if not better.any():
            break
        policy[cells[better]] = np.argmin(q_values[cells[better]], axis=1)
    return values, q_values, _residual(values, q_values, cells)


def _interior(mdp: GridMDP, reachable: np.ndarray) -> np.ndarray:
    """The reachable cells but the destination, increasing: the states that act."""
    inside = reachable.copy()
    inside[mdp.destination] = False
    return np.flatnonzero(inside)


def _residual(values: np.ndarray, q_values: np.ndarray, cells: np.ndarray) -> float:
    """The Bellman residual ``max |min_a Q(s, a) - V(s)|`` over ``cells``."""
    return float(np.abs(q_values[cells].min(axis=1) - values[cells]).max(initial=0.0))


def _kernel_iteration(mdp: GridMDP, weight: float,
                      tolerance: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Compiled Gauss-Seidel value iteration, certified by the Bellman residual.

    Sweep order: breadth-first distances divided by the expected progress per step
    ``p_intended - p_back`` where no cell costs anything to enter (``w = 0`` or no
    crowds); otherwise the costs of the relaxed problem of
    ``kernels.dijkstra_order`` (expected one-step costs, no slips astray), which are
    the same there but need a priority queue. Starting values: those costs times
    ``START_ABOVE`` (see there).
    """
    from navexplain.planning import kernels

    entry_cost = weight * mdp.crowded
    model = mdp.transition_model
    tables = slip_tables(model)
    progress = model.success_probability - model.probability(SlipKind.BACK)
    progress = progress if progress > 0 else 1.0
    if not entry_cost.any():  # w = 0 or no crowds: Dijkstra's costs are these
        order = mdp.breadth_first_order()
        distances = mdp.distances_to_destination()
        values = np.where(distances >= 0, distances / progress, np.inf)
    else:
        distances = mdp.distances_to_destination()
        order, values = np.empty(mdp.num_cells, dtype=np.int64), np.empty(mdp.num_cells)
        count = kernels.dijkstra_order(mdp.unsigned_neighbours, mdp.free, mdp.destination,
                                       tables.weights, tables.stay_probability,
                                       1.0 + entry_cost, progress, values, order)
        order = order[:count]
    _reachable(mdp, np.isfinite(values))  # the destination first; its value stays 0
    numbered = _Numbered.of_grid(mdp, order, entry_cost,
                                START_ABOVE * values[order] + entry_cost[order])
    side = model.probability(SlipKind.LEFT)
    equal_split = (model.left_weight == model.right_weight == model.back_weight
                   and model.success_probability > side)

    def lagged(change_tolerance: float, max_sweeps: int) -> None:
        n = numbered
        if equal_split:
            kernels.equal_split_sweeps(n.neighbours, tables.weights, model.success_probability,
                                       side, tables.stay_probability, n.cost, n.after,
                                       change_tolerance, max_sweeps)
        else:
            kernels.optimal_sweeps(n.neighbours, tables.weights, tables.stay_probability,
                                   n.cost, n.after, change_tolerance, max_sweeps)

    windowed_calls = 0  # all MAX_WINDOWED_PASSES of them: the windows never settled

    def windowed(change_tolerance: float, max_passes: int) -> None:
        nonlocal numbered, windowed_calls
        windowed_calls += 1
        if numbered.bounds is None:  # the lagged sweeps are done: order by their values
            numbered = numbered.renumbered(level_width(distances))
        kernels.windowed_sweeps(numbered.neighbours, tables.weights, tables.stay_probability,
                                side if equal_split else -1.0, numbered.cost, numbered.after,
                                numbered.bounds, change_tolerance, max_passes,
                                numbered.lag_beyond)

    def renumber() -> np.ndarray:
        nonlocal numbered
        numbered = numbered.renumbered()
        return numbered.after

    no_q_values = np.empty((0, 4))

    def bellman_residual(q_values: np.ndarray = no_q_values) -> float:
        n = numbered
        return kernels.bellman_residual(n.neighbours, tables.weights, tables.stay_probability,
                                        side if equal_split else -1.0, n.cost, n.after,
                                        n.order, q_values)

    residual = lagged_then_windowed(lagged, windowed, bellman_residual, tolerance,
                                    numbered.after,
                                    lambda: ROUND_OFF * float(numbered.after.max()),
                                    lagged_first=not windows_first(numbered.neighbours,
                                                                   numbered.cost),
                                    renumber=renumber if entry_cost.any() else None)
    q_values = np.full((mdp.num_cells, 4), np.inf)
    bellman_residual(q_values)  # the same residual, now with the Q-values (grid order)
    q_values[mdp.destination] = 0.0
    values = in_grid_order(np.append(numbered.after - numbered.cost, np.inf), numbered.rank)
    if residual > tolerance and windowed_calls >= MAX_WINDOWED_PASSES:
        return _unconverged(mdp, weight, tolerance, residual, values, q_values)
    return values, q_values, float(residual)


def _unconverged(mdp: GridMDP, weight: float, tolerance: float, residual: float,
                 values: np.ndarray,
                 q_values: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Where the compiled sweeps cycled short of the fixed point: exact, or an error.

    Seen with slip models far from the paper's and large crowd weights: the band map at
    32x32 with the paper's slips and a crowd weight of 2e7 (values of 8.5e7; residuals
    cycling through 7.6-9.7 for ``MAX_WINDOWED_PASSES`` passes, the start's value 19721
    against 47807), and at 60x60 and more with success 0.34 and back slips as likely as
    side ones at 10^5. Below ``DENSE_LIMIT`` states policy iteration finishes from the
    sweeps' greedy policy, its evaluations direct solves; above, policy iteration on
    the compiled evaluations stalled too (they stop at 3e-6 relative there), so the
    solver says so rather than return values whose error bound means nothing.
    """
    reachable = np.isfinite(values)
    if _interior(mdp, reachable).size <= DENSE_LIMIT:
        return _policy_iteration(mdp, weight, tolerance, _greedy(mdp, q_values, reachable))
    raise ConvergenceError(
        f"the plan did not converge on {mdp.grid_map.name} ({mdp.grid_map.num_rows}x"
        f"{mdp.grid_map.num_cols}) with crowd weight {weight:g} and slips "
        f"{mdp.transition_model}: its sweeps cycle at a Bellman residual of {residual:.3g} "
        f"(wanted {tolerance:g}); lower the crowd weight, use a slip model nearer the "
        f"paper's, or solve with kernel=False (exact, but slow on large maps)")


class _Numbered:
    """The reachable cells renumbered in sweep order, with ``after = V + c`` in that order.

    Renumbered so that a sweep reads memory in order and a cell's neighbours (one level
    nearer or farther) lie close by: 1.5-2x faster sweeps on large maps than indexing
    the grid directly. ``order[i]`` is the cell numbered ``i`` (the destination 0),
    ``rank`` the inverse (-1 for the cells left out);
    ``bounds`` the windows of ``windowed_sweeps`` once the order follows ``after``, and
    ``lag_beyond`` whether they lag the neighbours beyond them
    (``iteration.reaches_beyond_windows``).
    """

    def __init__(self, rank: np.ndarray, order: np.ndarray, neighbours: np.ndarray,
                 cost: np.ndarray, after: np.ndarray) -> None:
        self.rank, self.order, self.neighbours = rank, order, neighbours
        self.cost, self.after = cost, after
        self.bounds, self.lag_beyond = None, False

    @classmethod
    def of_grid(cls, mdp: GridMDP, order: np.ndarray, entry_cost: np.ndarray,
                after: np.ndarray) -> _Numbered:
        """The cells ``order`` of ``mdp`` numbered in that order, ``after`` already so."""
        rank = positions(order, mdp.num_cells)
        return cls(rank, order, renumbered_table(mdp.unsigned_neighbours, order, rank),
                   entry_cost[order], after)

    def _window(self, bounds: np.ndarray) -> None:
        """Set the windows, and whether they lag the neighbours beyond them."""
        self.bounds, self.lag_beyond = bounds, reaches_beyond_windows(self.neighbours, bounds)

    def renumbered(self, width: float | None = None) -> _Numbered:
        """The same cells numbered by their current values (destination first).

        ``width``: the mean cells per breadth-first level, for the windows (None: no
        windows). Where the values are in order already (the start of windows on an
        open floor), only the windows are new: the same arrays, not a sort and a copy.
        The new table comes from this one, not from the grid's (``renumbered_table``).
        """
        values = self.after - self.cost
        bounds = None if width is None else window_bounds(values.size, width)
        if (values[2:] >= values[1:-1]).all():
            renumbered = self
        else:
            ranked = np.concatenate(([0], 1 + np.argsort(values[1:])))
            order = self.order[ranked]
            table = renumbered_table(self.neighbours, ranked, positions(ranked, ranked.size))
            renumbered = _Numbered(positions(order, self.rank.size), order, table,
                                   self.cost[ranked], self.after[ranked])
        if bounds is not None:
            renumbered._window(bounds)
        return renumbered


def _q_values(mdp: GridMDP, values: np.ndarray, weight: float,
              reachable: np.ndarray) -> np.ndarray:
    """One vectorised Bellman backup of ``values``: inf where unreachable, 0 at D."""
    safe = np.where(reachable, values, 0.0)
    q_values = mdp.bellman_backup(safe, weight)
    q_values[~reachable] = np.inf
    q_values[mdp.destination] = 0.0
    return q_values


def _greedy(mdp: GridMDP, q_values: np.ndarray, reachable: np.ndarray) -> np.ndarray:
    """The greedy policy with the module's tie-break (first tied move in MOVES order)."""
    north, south, east, west = q_values.T  # four columns: 8 ms against 42 for min(axis=1)
    best = np.minimum(np.minimum(north, south), np.minimum(east, west))[:, None]
    tied = q_values <= best + GREEDY_TIE_TOLERANCE * np.maximum(1.0, np.abs(best))
    policy = np.argmax(tied, axis=1).astype(np.int8)  # first tied move in MOVES order
    policy[~reachable] = _NO_ACTION
    policy[mdp.destination] = Action.STOP
    return policy


def _policy_codes(mdp: GridMDP, policy: object, reachable: np.ndarray) -> np.ndarray:
    """A user's policy as int8 ``Action`` codes on the reachable cells, -1 elsewhere."""
    array = np.asarray(policy, dtype=object)
    if array.shape not in ((mdp.grid_map.num_rows, mdp.grid_map.num_cols), (mdp.num_cells,)):
        raise PolicyError(f"the policy has shape {array.shape}; expected "
                          f"({mdp.grid_map.num_rows}, {mdp.grid_map.num_cols}) or "
                          f"({mdp.num_cells},), one action per cell")
    codes = np.full(mdp.num_cells, _NO_ACTION, dtype=np.int8)
    for cell, entry in enumerate(array.ravel()):
        if not reachable[cell]:
            continue
        try:
            action = Action.parse(entry) if isinstance(entry, str) else Action(int(entry))
        except (ValueError, TypeError):
            row, col = mdp.grid_map.row_col(cell)
            raise PolicyError(f"the policy's entry for cell {cell} (row {row}, column {col}) "
                              f"is {entry!r}, not an action") from None
        if action is Action.STOP and cell != mdp.destination:
            raise PolicyError(f"the policy stops in cell {cell}; only the destination "
                              f"(cell {mdp.destination}) may stop")
        codes[cell] = action
    codes[mdp.destination] = Action.STOP  # the destination's only action
    return codes
