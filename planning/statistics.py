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
from navexplain.planning.iteration import (
    ROUND_OFF,
    SlipTables,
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
from navexplain.planning.mdp import Action, GridMDP

__all__ = [
    "ARRIVAL_TOLERANCE",
    "DENSE_LIMIT",
    "ROUTE_TEXT_LIMIT",
    "Arrival",
    "RouteStatistics",
    "RouteStep",
    "arrival",
    "format_route",
    "nominal_route",
    "policy_values",
    "reach_probability",
    "route_statistics",
]

#: States up to which ``policy_values`` (NumPy path) solves the policy's linear system
#: directly, the fastest exact method there (a dense LU: 20 ms at 1000 states).
DENSE_LIMIT = 1200
_RESIDUAL_TOLERANCE = 1e-10
#: The kernel path's relative residual bound. The certified error, residual times
#: E[steps], is loose; in practice the error follows the residual, and at 1e-10 the
#: expected steps of a 29x29 maze's shortest policy missed its value by 2.4e-10
#: relative, eight times the plan's error bound. At 1e-13 (near round-off) they agree
#: to the plan's bound, for about a third more sweeps.
_KERNEL_RESIDUAL_TOLERANCE = 1e-13
#: The largest error bound of ``arrival`` on the kernel path (the wavefront stops once
#: the mass left and the masses dropped can change the answer by no more).
ARRIVAL_TOLERANCE = 1e-12
#: The wavefront drops masses below this (their total counts in the error bound).
_NEGLIGIBLE_MASS = 1e-24
#: The tail bound's ``z = exp(theta)``: ``theta <= _MAX_LOG_GROWTH`` and ``theta * steps
#: <= _TAIL_EXPONENT``. On a route whose expected steps are two thirds of ``steps``
#: (twice the nominal steps, 0.75 cells of progress a step) the bound at the start is
#: about ``e^-100``, and ``E_s[z^T]`` stays below overflow (``e^690``) from every cell
#: whose expected steps are below 2.3 times ``steps`` (beyond, it counts as infinite).
_MAX_LOG_GROWTH, _TAIL_EXPONENT = 0.05, 300.0
#: ``E[z^T]`` is solved by rounds of sweeps, at most ``_GENERATING_ROUNDS``, until its
#: bound at the origin is below the tolerance; a windowed round makes
#: ``_GENERATING_PASSES`` passes a window (two passes a window needed over 40 rounds
#: on the band's safest route at 1000x1000, where the wavefront the rounds spare took
#: 5-7 s).
_GENERATING_PASSES, _GENERATING_ROUNDS = 6, 24
#: The rounds start with this many lagged sweeps each (``kernels.policy_sweeps``) while
#: they cut the residual, and go on with windowed ones once a round does not: random
#: safest 1000x1000, 3 lagged rounds (0.4 s) where 11 windowed ones took 0.76 s. On open
#: floors (``iteration.windows_first``) each round is a forward and a backward sweep
#: instead (``kernels.symmetric_policy_sweeps``): the band's safest route at 1000x1000,
#: 10 rounds (0.3-0.4 s) where 2 failed lagged and 14 windowed rounds took 1.5 s.
_GENERATING_LAGGED_SWEEPS = 12
#: Before the rounds and after each, ``kernels.generating_worklist`` updates only the
#: cells whose residual exceeds a share of the one the bound needs (and the
#: neighbours their changes reach), each share of ``_WORKLIST_SHARES`` in turn until
#: the bound is enough, if they are at most ``_WORKLIST_MOST`` of the cells, for at
#: most ``_WORKLIST_SWEEPS`` sweeps' worth of updates a share. From
#: ``exp(theta E[steps])`` the error of ``E[z^T]`` is where ``E[steps]`` jumps between
#: neighbours, and about ``theta^2 / 2`` elsewhere: on the band's safest route 0.4
#: sweeps' worth at 1000x1000 (0.04 s, where the rounds took 0.3 s), 0.2 at 2000x2000
#: (0.16 s against 1.3 s); a quarter of the residual needed flagged the whole map at
#: 400x400, half of it left 0.0103 where 0.0092 was needed after a lagged round on a
#: random map (1000x1000; a quarter then: 0.0072, one round instead of three, 2000x2000
#: 0.2 s for two rounds' 1.2 s). The random maps' safest routes start with 12 % of their
#: cells off by half the residual needed (1000x1000; 8 % at 2000x2000), obstacles and
#: crowds all over: a round first, after which 2-4 % are.
_WORKLIST_SHARES, _WORKLIST_MOST, _WORKLIST_SWEEPS = (0.5, 0.25), 1 / 16, 1
#: Scales ``a`` tried for the supersolution ``exp(a E[steps])`` (each capped so that
#: ``a E[steps]`` at the origin stays below ``_TAIL_EXPONENT``).
_SUPERSOLUTION_SCALES = (0.05, 0.1, 0.2, 0.4)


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
                  kernel: bool | None = None, guide: np.ndarray | None = None) -> np.ndarray:
    """Expected total ``entry_cost`` to the destination under ``policy``, for every cell.

    Args:
        mdp: the MDP.
        policy: ``(num_cells,)`` ``Action`` codes, -1 where there is none.
        entry_cost: ``(num_cells,)`` non-negative cost of a step that ends in each cell.
        kernel: use the compiled kernel (True), NumPy (False), or decide by map size (None).
        guide: values that grow along the policy's routes away from the destination (the
            plan's values): on the kernel path the sweeps follow their order.

    Returns:
        ``(num_cells,)`` float array; ``inf`` where the policy is not proper. On the
        kernel path every entry is within ``r * max(1, max x) * E[steps]`` of exact, ``r``
        the residual reached (at most 1e-13 unless round-off stops it first).
    """
    entry_cost = np.asarray(entry_cost, dtype=np.float64)
    if use_kernel(mdp.num_cells, kernel):
        return _kernel_policy_values(mdp, policy, [entry_cost], guide)[:, 0]
    targets = _policy_targets(mdp, policy)
    proper = _proper_cells(mdp, policy, targets)
    inside = proper.copy()
    inside[mdp.destination] = False
    states = np.flatnonzero(inside)
    values = np.zeros(mdp.num_cells)
    step_cost = np.zeros(mdp.num_cells)
    for cells, probability in targets:
        step_cost += probability * entry_cost[cells]
    if states.size <= DENSE_LIMIT:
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


class _Numbering(NamedTuple):
    """The proper cells of a policy renumbered in sweep order, as the kernels read them.

    ``order[i]`` is the cell numbered ``i`` (the destination is 0), ``rank`` the
    inverse (-1 for the cells left out: not proper); ``neighbours`` the
    renumbered int32 neighbour table (a direction towards a cell outside counts as
    blocked: the policy gives it probability 0); ``moves`` the policy's moves;
    ``lagged`` and ``plain`` their ``kernels.policy_couplings`` codes for the lagged
    and the windowed sweeps; ``bounds`` the windows of
    ``kernels.windowed_policy_sweeps`` over that order, and ``lag_beyond`` whether they
    lag the neighbours beyond them (``iteration.reaches_beyond_windows``);
    ``windows_first`` whether the windows start at once (``iteration.windows_first``,
    by where the map is crowded).
    """

    order: np.ndarray
    rank: np.ndarray
    neighbours: np.ndarray
    moves: np.ndarray
    lagged: np.ndarray
    plain: np.ndarray
    tables: SlipTables
    bounds: np.ndarray
    lag_beyond: bool
    windows_first: bool


#: The last numbering made, by its inputs' key, and the expected steps evaluated on
#: it (in its order) if any: ``plan`` asks for the statistics and then the arrival
#: probability of one policy; the sort of a million cells is worth doing once, and the
#: expected steps give the arrival's tail bound for free (``_supersolution_bound``).
_MEMO: dict = {"key": None, "numbering": None, "steps": None}


def _numbering(mdp: GridMDP, policy: np.ndarray, guide: np.ndarray | None) -> _Numbering:
    """Number the proper cells of ``policy`` in sweep order, destination first.

    The order is that of ``guide`` (increasing) when given: the plan's values put each
    cell after the cells its intended move and most slips lead to, so one sweep carries
    the values most of the way; else by how many intended moves lead to the destination.
    """
    policy = np.asarray(policy, dtype=np.int8)
    key = (id(mdp), hash(policy.tobytes()), None if guide is None else hash(guide.tobytes()))
    if _MEMO["key"] != key:
        _MEMO.update(key=None, numbering=None, steps=None)  # free the old ones first
        _MEMO.update(key=key, numbering=_new_numbering(mdp, policy, guide))
    return _MEMO["numbering"]


def _new_numbering(mdp: GridMDP, policy: np.ndarray,
                   guide: np.ndarray | None) -> _Numbering:
    """``_numbering`` without the memo."""
    from navexplain.planning import kernels

    tables = slip_tables(mdp.transition_model)
    proper = np.empty(mdp.num_cells, dtype=np.bool_)
    grid = mdp.unsigned_neighbours  # the grid's table, as the kernels read it
    if guide is None or not kernels.descending_cells(grid, tables.weights, policy,
                                                     guide, mdp.destination, proper):
        kernels.proper_cells(grid, tables.weights, policy, mdp.destination, proper)
    if guide is not None:
        cells = np.flatnonzero(proper & (np.arange(mdp.num_cells) != mdp.destination))
        order = np.concatenate(([mdp.destination],
                                cells[np.argsort(guide[cells])]))
    else:
        acting = np.where(proper, policy, -1).astype(np.int8)
        depth = np.empty(mdp.num_cells, dtype=np.int64)
        order = np.empty(mdp.num_cells, dtype=np.int64)
        count = kernels.policy_order(grid, acting, mdp.destination, depth, order)
        order = order[:count]
    rank = positions(order, mdp.num_cells)
    neighbours = renumbered_table(grid, order, rank)
    moves = np.clip(policy[order], 0, 3).astype(np.int8)
    lagged, plain = np.empty(order.size, dtype=np.uint8), np.empty(order.size, dtype=np.uint8)
    for codes, lag in ((lagged, True), (plain, False)):
        kernels.policy_couplings(neighbours, tables.weights, tables.stay_probability, moves,
                                 lag, codes)
    bounds = window_bounds(order.size, level_width(mdp.distances_to_destination()))
    return _Numbering(order, rank, neighbours, moves, lagged, plain, tables, bounds,
                      reaches_beyond_windows(neighbours, bounds),
                      windows_first(grid, mdp.crowded))  # grid order: no copy


def _kernel_policy_values(mdp: GridMDP, policy: np.ndarray, entry_costs: Sequence[np.ndarray],
                          guide: np.ndarray | None,
                          start: Sequence[np.ndarray | None] = (),
                          factors: Sequence[float] = (), least_scale: float = 1.0) -> np.ndarray:
    """``policy_values`` for ``k`` per-cell entry costs at once (compiled sweeps).

    ``entry_costs``: ``k`` arrays of ``num_cells``, each times its entry of ``factors``
    (default 1); ``start``: values to start from, one array of ``num_cells`` or None (0)
    per cost (default: all 0); ``least_scale``: the least value of the residual's scale
    below (a column evaluated alone for a difference with a larger total). Columns,
    not a grid-order ``(num_cells, k)`` table: each is gathered straight into the sweep
    order (at 2000x2000 the tables and their copies were the peak of ``plan``'s memory).

    Gauss-Seidel sweeps until the relative residual ``max |T_pi x - x| / max(1, max x)``
    (maximum over all columns, relative to the largest value of any) is below
    ``_KERNEL_RESIDUAL_TOLERANCE`` (or stalls at round-off; the scale at least
    ``least_scale``): lagged sweeps while they make progress, windowed ones to finish
    (``iteration.lagged_then_windowed``).
    Returns ``(num_cells, k)``.
    """
    numbering = _numbering(mdp, policy, guide)
    cost = np.empty((numbering.order.size, len(entry_costs)))
    for column, entry_cost in enumerate(entry_costs):
        cost[:, column] = entry_cost[numbering.order]
        if column < len(factors):
            cost[:, column] *= factors[column]
    after = cost.copy()  # after = x + cost
    for column, values in enumerate(start):
        if values is not None:
            after[1:, column] += values[numbering.order[1:]]  # x(D) = 0 stays
    _converge(numbering, cost, after, least_scale)
    swept = np.full((after.shape[0] + 1, after.shape[1]), np.inf)  # inf: left out
    np.subtract(after, cost, out=swept[:-1])
    del after, cost  # before the copy in grid order: the peak of plan (128 MB at 2000x2000)
    values = in_grid_order(swept, numbering.rank)
    values[mdp.destination] = 0.0
    return values


def _converge(numbering: _Numbering, cost: np.ndarray, after: np.ndarray,
              least_scale: float) -> None:
    """The sweeps of ``_kernel_policy_values`` on ``after = x + cost`` (in place)."""
    from navexplain.planning import kernels

    tables, neighbours = numbering.tables, numbering.neighbours
    residuals = np.empty(cost.shape[1])
    largest = [least_scale]  # the largest value at the last residual, at least that

    def scale() -> float:
        """The largest value: the residual and the changes are relative to it."""
        return largest[0]

    def lagged(change_tolerance: float, max_sweeps: int) -> None:
        kernels.policy_sweeps(neighbours, tables.weights, tables.stay_probability, cost,
                              after, numbering.lagged, change_tolerance * scale(), max_sweeps)

    def windowed(change_tolerance: float, max_passes: int) -> None:
        # The kernels compare absolute changes (relative ones made the windows of the
        # band's safest policy sweep 3700 times too long: 18 passes of 13 sweeps).
        kernels.windowed_policy_sweeps(neighbours, tables.weights, tables.stay_probability,
                                       cost, after, numbering.plain, numbering.bounds,
                                       change_tolerance * scale(), max_passes,
                                       numbering.lag_beyond)

    def relative_residual() -> float:
        # Relative to the largest values, as round-off is; one scale for all columns: a
        # small expectation beside a large one (E[crowded] beside the total cost) needs
        # no more absolute precision than the large one has (the band's safest policy at
        # 1000x1000 took 44 windowed passes at a scale of its own, 8 at the total's).
        largest[0] = max(least_scale,
                         kernels.policy_residuals(neighbours, tables.weights,
                                                  tables.stay_probability, cost, after,
                                                  numbering.moves, residuals))
        return float(residuals.max()) / scale()

    lagged_then_windowed(lagged, windowed, relative_residual, _KERNEL_RESIDUAL_TOLERANCE,
                         after, lambda: ROUND_OFF, lagged_first=not numbering.windows_first)


def _fixed_point(mdp: GridMDP, policy: np.ndarray, guide: np.ndarray, entry_cost: np.ndarray,
                 values: np.ndarray) -> bool:
    """Whether ``values`` solve the policy's equations for ``entry_cost`` as they stand.

    To the kernel path's bound: ``max |T_pi x - x|`` at most
    ``_KERNEL_RESIDUAL_TOLERANCE`` times ``max(1, max x)``, one pass of
    ``kernels.policy_residuals`` in the numbering of ``guide`` (memoised for the
    evaluation that follows). A plan's values are its policy's expected costs to its
    Bellman residual (3e-11 on the benchmark's 1000x1000 maps, against 1e-13 relative
    of values of 1e3 to 1e4), and then their column needs no sweeps.
    """
    from navexplain.planning import kernels

    numbering = _numbering(mdp, policy, guide)
    cost = entry_cost[numbering.order][:, None]
    after = cost.copy()
    after[1:, 0] += values[numbering.order[1:]]  # x(D) = 0
    residual = np.empty(1)
    largest = kernels.policy_residuals(numbering.neighbours, numbering.tables.weights,
                                       numbering.tables.stay_probability, cost, after,
                                       numbering.moves, residual)
    return bool(residual[0] <= _KERNEL_RESIDUAL_TOLERANCE * max(1.0, largest))


def route_statistics(mdp: GridMDP, policy: np.ndarray, cell: int | None = None,
                     kernel: bool | None = None, guide: np.ndarray | None = None,
                     crowd_weight: float | None = None) -> RouteStatistics:
    """E[steps] and E[crowded entries] from ``cell`` (default: the start), and the nominal ones.

    ``kernel`` and ``guide`` (values to order the sweeps by) as in ``policy_values``; the
    kernel path evaluates both expectations in one pass. When ``guide`` holds the
    policy's own expected costs for crowd weight ``crowd_weight`` (a plan's values and
    weight), they are the total cost ``E[steps] + w E[crowded]``, the pass evaluates
    ``E[crowded]`` from 0, and ``E[steps]`` is their difference, so the two agree to
    the plan's error bound (from 0, the slow sweeps of a long maze left 2.7e-10 between
    them at 1000x1000). The total is swept too only where it fails the evaluation's
    residual bound as it stands (``_fixed_point``); a plan's values pass, and one
    column instead of two cut the band's safest statistics at 1000x1000 from
    0.89-0.96 s to 0.74-0.79 s. The pass evaluates ``w E[crowded]``, relative to the
    total's largest value, so that E[crowded] converges to ``w`` times the total's
    absolute precision, which the difference needs (at the total's own, E[steps] of the
    band's safest route at 400x400 was 6e-10 off, relative, and E[crowded] 8e-7).
    """
    cell = mdp.start if cell is None else int(cell)
    if use_kernel(mdp.num_cells, kernel):
        own = guide is not None and crowd_weight is not None
        weight = float(crowd_weight) if own else 0.0
        scale = max(1.0, weight)  # w E[crowded]: the precision that E[steps] needs
        total = np.where(np.isfinite(guide), guide, 0.0) if own else None
        if own and _fixed_point(mdp, policy, guide, 1.0 + weight * mdp.crowded, total):
            least = float(total.max(initial=0.0))
            crowded = _kernel_policy_values(mdp, policy, [mdp.crowded], guide, (), (scale,),
                                            least)[:, 0] / scale
            total = np.where(np.isfinite(crowded), total, np.inf)
        else:
            both = _kernel_policy_values(mdp, policy, [1.0 + weight * mdp.crowded, mdp.crowded],
                                         guide, (total, None), (1.0, scale))
            total, crowded = both[:, 0], both[:, 1] / scale
        proper = np.isfinite(total)
        steps = total.copy()  # inf where the policy is not proper
        steps[proper] -= weight * crowded[proper]
        _MEMO["steps"] = steps[_MEMO["numbering"].order]  # the numbering just used
    else:
        steps = policy_values(mdp, policy, np.ones(mdp.num_cells), kernel)
        crowded = policy_values(mdp, policy, mdp.crowded, kernel)
    route = nominal_route(mdp, policy, cell)
    nominal_crowded = sum(int(mdp.crowded[step.cell]) for step in route[1:])
    return RouteStatistics(float(steps[cell]), float(crowded[cell]), len(route) - 1,
                           nominal_crowded)


class Arrival(NamedTuple):
    """The probability of arriving within some steps, and how far it can be off.

    The exact probability lies in ``[probability - error_bound, probability +
    error_bound]``.
    """

    probability: float
    error_bound: float


def reach_probability(mdp: GridMDP, policy: np.ndarray, steps: int,
                      cell: int | None = None, kernel: bool | None = None) -> float:
    """Probability that the policy reaches the destination within ``steps`` steps from ``cell``.

    ``arrival(...).probability``; see ``arrival`` for the method and its error bound.
    """
    return arrival(mdp, policy, steps, cell, kernel).probability


def arrival(mdp: GridMDP, policy: np.ndarray, steps: int, cell: int | None = None,
            kernel: bool | None = None, guide: np.ndarray | None = None) -> Arrival:
    """Probability that the policy reaches the destination within ``steps`` steps from ``cell``.

    Small maps push the state distribution forward ``steps`` times (exact). The kernel
    path (large maps) pushes it over the cells that hold mass only, and stops early
    once a bound on what the mass left can still change is below ``ARRIVAL_TOLERANCE``:
    by Markov's inequality, ``P_s(T > r) <= E_s[z^T] / z^r`` for any ``z > 1``.
    ``E_s[z^T]`` is bounded by ``exp(a E_s[steps])`` when that is a supersolution
    (``kernels.supersolution_growth``; the expected steps of the last
    ``route_statistics`` of this policy and guide), else by sweeps of its linear
    system, certified whatever their residual (``_generating_bound``).
    On long routes the bound at the start is already tiny (``T`` concentrates near
    ``E[T]``, far below twice the nominal steps), and nothing is pushed at all. The
    error bound is exact arithmetic on the dropped masses and that tail bound.
    ``guide`` orders the sweeps as in ``policy_values``.
    """
    if steps < 0:
        raise ValueError(f"steps must be non-negative, got {steps}")
    origin = mdp.start if cell is None else int(cell)
    if use_kernel(mdp.num_cells, kernel):
        return _kernel_arrival(mdp, np.asarray(policy, dtype=np.int8), int(steps), origin,
                               guide)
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
    return Arrival(float(distribution[mdp.destination]), 0.0)


def _kernel_arrival(mdp: GridMDP, policy: np.ndarray, steps: int, origin: int,
                    guide: np.ndarray | None) -> Arrival:
    """``arrival`` on the kernel path: the tail bound, then the wavefront if needed."""
    from navexplain.planning import kernels

    numbering = _numbering(mdp, policy, guide)
    tables = numbering.tables
    bound, log_growth = _supersolution_bound(numbering, steps, origin)
    if bound is None:
        bound, log_growth = _generating_bound(numbering, steps, origin)
    grid_bound = np.empty(0)
    if bound is not None:
        grid_bound = np.full(mdp.num_cells, np.inf)
        grid_bound[numbering.order] = bound
    lower, width, _ = kernels.reach_within(
        mdp.unsigned_neighbours, tables.weights, tables.stay_probability,
        np.clip(policy.astype(np.int64), 0, 3), mdp.destination, origin, steps,
        _NEGLIGIBLE_MASS, grid_bound, log_growth, ARRIVAL_TOLERANCE,
        np.zeros(mdp.num_cells), np.zeros(mdp.num_cells))
    return Arrival(lower + width / 2, width / 2)


def _supersolution_bound(numbering: _Numbering, steps: int,
                         origin: int) -> tuple[np.ndarray | None, float]:
    """``(g, log z)`` with ``g = exp(a x) >= E[z^T]``, from the memo's expected steps ``x``.

    ``kernels.supersolution_growth`` gives the largest ``z`` for each scale ``a``; the
    scale whose bound at the origin is smallest wins, if it shows the tail below
    ``ARRIVAL_TOLERANCE`` at once. ``(None, 0)`` when there are no expected steps for
    this numbering, or no scale is good enough (dead ends make ``x`` jump).
    """
    from navexplain.planning import kernels

    expected = _memo_steps(numbering)
    position = _position(numbering, origin)
    if expected is None or position is None:
        return None, 0.0
    tables = numbering.tables
    here = float(expected[position])
    best = (np.inf, 0.0, 0.0)
    target = np.log(ARRIVAL_TOLERANCE / 2)  # the log of the bound wanted at the origin
    for scale in sorted({min(scale, _TAIL_EXPONENT / max(here, 1.0))
                         for scale in _SUPERSOLUTION_SCALES}):  # capped: some coincide
        enough = max((scale * here - target) / max(steps, 1), 0.0)  # the least log z
        log_growth = kernels.supersolution_growth(numbering.neighbours, tables.weights,
                                                  tables.stay_probability, numbering.moves,
                                                  expected, scale, enough)
        if log_growth > 0:
            best = min(best, (scale * here - log_growth * steps, scale, log_growth))
    log_bound, scale, log_growth = best
    if log_bound > target:
        return None, 0.0
    with np.errstate(over="ignore"):
        return np.exp(scale * expected), log_growth


def _generating_bound(numbering: _Numbering, steps: int,
                      origin: int) -> tuple[np.ndarray | None, float]:
    """``(h, log z')`` with ``z' P h <= h`` off the destination, ``h(D) = 1``, ``h >= 1``.

    Such an ``h`` bounds the tail as ``E[z^T]`` would: ``z'^t h(X_t)`` is a
    supermartingale until the arrival, so ``P_s(T > r) <= h(s) z'^-r``. It comes from
    Gauss-Seidel on ``h = z P h`` (the policy kernels with the weights scaled by ``z``
    and no costs) started from ``exp(theta E[steps]) >= 1``: first only where that is
    off, if that is in few places (``_WORKLIST_SHARES``), and in rounds of sweeps
    (lagged while they cut the residual, then windowed; forward and backward on open
    floors, ``_GENERATING_LAGGED_SWEEPS``). Each ``h`` is raised to at least 1 (a
    lagged sweep can leave less) and whatever residual ``r = max (z P h - h) / h`` it
    has, ``z' = z / (1 + r)`` makes it exact for the claim, so the bound needs no
    convergence, only ``z' > 1``. The work stops once the bound at the origin is below
    ``ARRIVAL_TOLERANCE / 2``, or the residual at round-off (short routes: ``h`` exact
    and the bound still above it; the wavefront does the rest). (The lagged-ratio
    sweeps used before diverged on the band's safest route: values of 1e142 and a
    residual of 1e10 after 2000 sweeps.)
    ``(None, 0)`` when no ``z' > 1`` is reached (``E[z^T]`` infinite or overflowing).
    """
    from navexplain.planning import kernels

    tables = numbering.tables
    # z = e^theta with theta * steps <= _TAIL_EXPONENT: E[z^T] stays far from overflow
    # wherever the route's mass can be, and z^-steps is small enough to bound the tail.
    log_growth = min(_MAX_LOG_GROWTH, _TAIL_EXPONENT / max(steps, 1))
    growth = float(np.exp(log_growth))
    # From exp(theta E[steps]) when the statistics left the expected steps (the first
    # order of E[z^T]; random safest 1000x1000: 14 rounds from 1, 2.3 s), else from 1.
    expected = _memo_steps(numbering)
    start = np.zeros(numbering.order.size) if expected is None else expected
    values = np.exp(np.minimum(log_growth * start, 700.0))[:, None]
    no_cost = np.zeros_like(values)
    here = _position(numbering, origin)
    if here is None:
        return None, 0.0
    lagged, last = not numbering.windows_first, np.inf
    weights, stay = tables.weights * growth, tables.stay_probability * growth
    target = np.log(ARRIVAL_TOLERANCE / 2)  # the log of the bound wanted at the origin

    def certify() -> tuple[np.ndarray, float, float]:
        """``(h, log z', r)``: the values raised to 1, the growth they certify, the residual."""
        certified = np.maximum(values[:, 0], 1.0)  # h >= 1, whatever the sweeps left
        residual = kernels.generating_residual(numbering.neighbours, tables.weights,
                                               tables.stay_probability, numbering.moves,
                                               growth, certified)
        return certified, log_growth - np.log1p(residual), residual

    def enough(certified: np.ndarray, valid: float) -> bool:
        return valid > 0 and np.log(certified[here]) - valid * steps <= target

    def finish() -> tuple[np.ndarray, float, float] | None:
        """The worklist, at each of ``_WORKLIST_SHARES`` of the residual needed in turn.

        That residual, for the current ``h`` at the origin: ``log h - (log z - log1p r)
        steps = target``. Returns ``certify()`` after the last worklist run (None if
        none ran: too many cells off, or no residual is small enough).
        """
        checked = None
        for share in _WORKLIST_SHARES:
            needed = np.expm1(log_growth - (np.log(max(values[here, 0], 1.0)) - target)
                              / max(steps, 1))
            if not needed > 0 or kernels.generating_worklist(
                    numbering.neighbours, weights, stay, numbering.plain, values[:, 0],
                    needed * share, int(_WORKLIST_MOST * values.shape[0]),
                    int(_WORKLIST_SWEEPS * values.shape[0]),
                    np.zeros(values.shape[0], np.bool_)) < 0:
                break
            checked = certify()
            if enough(*checked[:2]):
                break
        return checked

    certified, valid = None, np.nan
    with np.errstate(over="ignore", invalid="ignore"):
        for swept in range(_GENERATING_ROUNDS + 1):  # the worklist alone first, then rounds
            if swept:
                if lagged:
                    kernels.policy_sweeps(numbering.neighbours, weights, stay, no_cost,
                                          values, numbering.lagged, 0.0,
                                          _GENERATING_LAGGED_SWEEPS)
                elif numbering.windows_first:
                    kernels.symmetric_policy_sweeps(numbering.neighbours, weights, stay,
                                                    no_cost, values, numbering.plain, 1)
                else:
                    # Not lagged beyond the windows: 13 rounds instead of 14 on the band's
                    # safest route at 1000x1000, each slower.
                    kernels.windowed_policy_sweeps(numbering.neighbours, weights, stay,
                                                   no_cost, values, numbering.plain,
                                                   numbering.bounds, 0.0, _GENERATING_PASSES,
                                                   False)
                certified, valid, residual = certify()
                lagged, last = lagged and residual < last, residual
                if enough(certified, valid) or residual <= ROUND_OFF:
                    break  # at round-off more rounds change nothing (random 400x400: 19 did)
            checked = finish()
            if checked is not None:
                certified, valid, last = checked
                if enough(certified, valid):
                    break
    if not valid > 0:  # NaN (overflow) included
        return None, 0.0
    return certified, float(valid)


def _position(numbering: _Numbering, cell: int) -> int | None:
    """The number of ``cell`` in ``numbering``, or None where the policy is not proper."""
    number = int(numbering.rank[cell])
    return None if number < 0 else number


def _memo_steps(numbering: _Numbering) -> np.ndarray | None:
    """The expected steps the last ``route_statistics`` left for ``numbering``, if any."""
    return _MEMO["steps"] if _MEMO["numbering"] is numbering else None
