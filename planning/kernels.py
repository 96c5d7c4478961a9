"""Compiled (Numba) kernels for planning on large maps.

Imported lazily by ``planning.solver`` and ``planning.statistics`` only for maps of at
least ``KERNEL_MIN_CELLS`` cells (or when a caller forces the kernel), so small maps never
pay Numba's import and start-up. Every function works on the neighbour table of
``GridMDP`` (no transition matrix is ever built) and fills arrays the caller allocates,
so ``tracemalloc`` sees the memory they use.

The slip model enters as ``weights`` (``(4, 4)``: ``weights[a, m]`` is the probability
that intended move ``a`` goes in direction ``m``, both indexing ``MOVES``) and
``stay_probability``. A move into an obstacle or off the map reaches the cell itself
(``neighbours[c, m] == c``), so its weight joins the self-loop. With ``U = V + c``
(``c`` the cost of entering a cell) and ``n_m`` the neighbours:

    Q(s, a) = unit + stay_probability * U(s) + sum_m weights[a, m] * U(n_m),

``unit`` = 1 (one step) for planning and 0 for a pure entry cost. Gauss-Seidel solves
each cell's self-loop exactly: with ``p_self`` the probability of ending in ``s``,
``V(s) = (unit + p_self * c(s) + sum_{n_m != s} weights[a, m] U(n_m)) / (1 - p_self)``
has the same fixed point and the same minimising moves as ``V(s) = min_a Q(s, a)``.

Neighbour tables are 32-bit (half the memory traffic of a sweep and half the memory of
int64) and unsigned: the grid's as ``GridMDP.unsigned_neighbours``, those the callers
renumber in sweep order as ``iteration.renumbered_table`` makes them; and the sweeps'
loops index by ``cell = np.uint32(index)``. Numba checks every signed index for being
negative, to wrap it as Python would; an unsigned one it uses as it is (the band map's
safest solve at 1000x1000: 1.22 -> 0.87-0.91 s, the same updates and values).

Why one module of some 1200 lines: these are all the code that Numba compiles, and they
share small inlined helpers; keeping them together keeps Numba out of every other
module and gives one place for its on-disk cache (``cache=True``: next to this file in
``__pycache__``, or Numba's per-user cache directory where site-packages is read-only).
A fresh process loads the compiled code instead of compiling it; what remains is
Numba's own start-up (import and code loading, 0.3-1.3 s on the shared 2-core machine).
"""

from __future__ import annotations

import heapq

import numba
import numpy as np

__all__ = [
    "bellman_residual",
    "bfs_order",
    "descending_cells",
    "dijkstra_order",
    "equal_split_sweeps",
    "generating_residual",
    "generating_worklist",
    "irregular_cells",
    "neighbour_table",
    "numbered_beyond",
    "optimal_sweeps",
    "policy_couplings",
    "policy_order",
    "policy_residuals",
    "policy_sweeps",
    "proper_cells",
    "reach_within",
    "renumbered_neighbours",
    "supersolution_growth",
    "symmetric_policy_sweeps",
    "windowed_policy_sweeps",
    "windowed_sweeps",
]

_JIT = {"cache": True, "nogil": True}
#: A lagged update divides by ``1 - coupling``: where the coupled (self and lagged)
#: probability exceeds this, the old differences' errors would be amplified more than
#: twice, and the policy kernels use the plain update (with 1 - 1e-9 here, the
#: arrival-time sweeps of the safest policy on a random 1000x1000 map diverged).
_MAX_LAGGED_COUPLING = 0.5


@numba.njit(**_JIT)
def bfs_order(neighbours, free, source, distances, order):  # pragma: no cover - compiled
    """Breadth-first search over free cells from ``source`` (moves are symmetric).

    Fills ``distances`` (-1 where unreachable) and ``order`` (the reached cells in BFS
    order, ``source`` first); returns how many cells were reached.
    """
    distances[:] = -1
    distances[source] = 0
    order[0] = source
    head, tail = 0, 1
    while head < tail:
        cell = order[head]
        head += 1
        for move in range(4):
            other = neighbours[cell, move]
            if distances[other] < 0 and free[other]:
                distances[other] = distances[cell] + 1
                order[tail] = other
                tail += 1
    return tail


#: ``dijkstra_order`` keeps its cells in Dial's buckets while the costs of entering a cell
#: differ by at most this factor (a crowd weight up to 10^4), in a binary heap beyond.
_MAX_BUCKETS = 10**4


@numba.njit(**_JIT)
def neighbour_table(free, table):  # pragma: no cover - compiled
    """The neighbour table of ``GridMDP``: where each move leads, the cell where blocked.

    ``table[cell, m]`` is the cell that move ``m`` (``MOVES`` order: north, south, east,
    west) reaches from ``cell``; the cell itself at the map's edge or where either cell
    is not free. ``free``: the ``(rows, cols)`` mask.
    """
    rows, cols = free.shape
    for row in range(rows):
        for col in range(cols):
            cell = row * cols + col
            here = free[row, col]
            table[cell, 0] = cell - cols if here and row > 0 and free[row - 1, col] else cell
            table[cell, 1] = cell + cols if here and row + 1 < rows and free[row + 1, col] else cell
            table[cell, 2] = cell + 1 if here and col + 1 < cols and free[row, col + 1] else cell
            table[cell, 3] = cell - 1 if here and col > 0 and free[row, col - 1] else cell


@numba.njit(**_JIT)
def irregular_cells(neighbours, entry_cost, most):  # pragma: no cover - compiled
    """How many cells have a blocked direction or neighbours that differ in entry cost.

    ``neighbours``: a blocked direction is the cell itself. Counts up to ``most + 1``
    and stops there (the caller's limit: between obstacles at once). One pass; NumPy's
    comparisons column by column took 0.2 s at 3000x3000.
    """
    count = 0
    for cell in range(neighbours.shape[0]):
        first = entry_cost[neighbours[cell, 0]]
        for direction in range(4):
            target = neighbours[cell, direction]
            if target == cell or entry_cost[target] != first:
                count += 1
                break
        if count > most:
            break
    return count


@numba.njit(**_JIT)
def numbered_beyond(neighbours, length):  # pragma: no cover - compiled
    """Whether some cell ``i`` has a neighbour numbered above ``i + length``.

    Stops at the first (NumPy's column maxima took 0.06-0.25 s at 3000x3000).
    """
    for cell in range(neighbours.shape[0]):
        for direction in range(4):
            if neighbours[cell, direction] > cell + length:
                return True
    return False


@numba.njit(**_JIT)
def dijkstra_order(neighbours, free, source, weights, stay_probability, step_cost,
                   progress, costs, order):  # pragma: no cover - compiled
    """Cheapest costs to ``source`` of a relaxed problem: slips cost, but never lead astray.

    A move from ``s`` towards ``n`` costs its expected one-step cost
    ``q(s, a) = stay * c(s) + sum_m weights[a, m] c(n_m)`` (``c = step_cost``, the cost
    of entering a cell, ``1 + w crowded``; a blocked direction enters ``s``) divided by
    ``progress`` (the expected cells of progress per step, ``p_intended - p_back``), and
    always arrives. The cost of a move that risks a slip into a crowd is in it, so for a
    crowd weight > 0 these costs and their order are far closer to the optimal values
    than plain shortest paths (the safest solve on a random map needed 2.4 times fewer
    sweeps from them). Dijkstra from the source outwards (moves are symmetric: the move
    from ``s = neighbours[t, m]`` to ``t`` is the opposite of ``m``), in Dial's buckets
    (``_dial_search``) or, where entry costs differ too much for them, a binary heap
    (``_heap_search``). Fills ``costs`` (inf where unreachable) and ``order`` (by
    increasing cost, ``source`` first); returns how many cells were reached.
    """
    costs[:] = np.inf
    costs[source] = 0.0
    lowest, highest = np.inf, 0.0
    for cell in range(costs.shape[0]):
        if free[cell]:
            lowest, highest = min(lowest, step_cost[cell]), max(highest, step_cost[cell])
    if highest <= _MAX_BUCKETS * lowest:
        return _dial_search(neighbours, free, source, weights, stay_probability, step_cost,
                            progress, lowest / progress, int(highest / lowest) + 2, costs,
                            order)
    return _heap_search(neighbours, free, source, weights, stay_probability, step_cost,
                        progress, costs, order)


@numba.njit(**_JIT)
def _move_cost(neighbours, weights, stay_probability, step_cost, progress, cell,
               move):  # pragma: no cover - compiled
    """The relaxed cost of the move from ``cell`` in direction ``move`` (see above)."""
    expected = stay_probability * step_cost[cell]
    for direction in range(4):
        expected += weights[move, direction] * step_cost[neighbours[cell, direction]]
    return expected / progress


@numba.njit(**_JIT)
def _dial_search(neighbours, free, source, weights, stay_probability, step_cost, progress,
                 width, slots, costs, order):  # pragma: no cover - compiled
    """``dijkstra_order`` in Dial's buckets: costs ``[b w, (b + 1) w)`` in bucket ``b``.

    ``width`` is the cheapest a move can be (the cheapest entry cost over ``progress``),
    so a bucket's cells are final when it is reached: they are taken out at once, sorted
    by cost, and expanded; ``slots`` buckets in a ring cover the dearest move. A cell
    whose cost falls moves to its new bucket (doubly linked lists). Twice as fast as the
    heap (random 1000x1000, safest: 0.12 s against 0.23; 2000x2000: 0.56 against
    1.07): a heap's sift touches memory all over a million entries.
    """
    count = costs.shape[0]
    head = np.full(slots, -1, dtype=np.int32)
    after, before = np.empty(count, dtype=np.int32), np.empty(count, dtype=np.int32)
    where = np.empty(count, dtype=np.int32)  # the slot of a cell in a bucket
    state = np.zeros(count, dtype=np.uint8)  # 0 unseen, 1 in a bucket, 2 taken out, 3 done
    batch = np.empty(count, dtype=np.int32)
    head[0], after[source], before[source], where[source], state[source] = source, -1, -1, 0, 1
    queued, reached, bucket = 1, 0, 0
    while queued > 0:
        slot = bucket % slots
        if head[slot] == -1:
            bucket += 1
            continue
        size, cell = 0, head[slot]
        while cell != -1:
            batch[size], state[cell] = cell, 2
            size += 1
            cell = after[cell]
        head[slot] = -1
        queued -= size
        taken = batch[:size][np.argsort(costs[batch[:size]])] if size > 1 else batch[:size]
        for cell in taken:
            state[cell] = 3
            order[reached] = cell
            reached += 1
            for move in range(4):
                other = neighbours[cell, move]
                if other == cell or state[other] == 3 or not free[other]:
                    continue
                # MOVES pairs opposites (north 0 / south 1, east 2 / west 3): move ^ 1
                # is the move from ``other`` to ``cell``.
                through = costs[cell] + _move_cost(neighbours, weights, stay_probability,
                                                   step_cost, progress, other, move ^ 1)
                if through >= costs[other]:
                    continue
                if state[other] == 1:  # out of its old bucket
                    if before[other] == -1:
                        head[where[other]] = after[other]
                    else:
                        after[before[other]] = after[other]
                    if after[other] != -1:
                        before[after[other]] = before[other]
                    queued -= 1
                costs[other] = through
                if state[other] != 2:  # into the new one (a cell taken out stays out)
                    target = max(int(through / width), bucket) % slots  # round-off: >= now
                    after[other], before[other], where[other] = head[target], -1, target
                    if head[target] != -1:
                        before[head[target]] = other
                    head[target], state[other] = other, 1
                    queued += 1
    return reached


@numba.njit(**_JIT)
def _heap_search(neighbours, free, source, weights, stay_probability, step_cost, progress,
                 costs, order):  # pragma: no cover - compiled
    """``dijkstra_order`` on a binary heap (``heapq``), for any spread of entry costs."""
    done = np.zeros(costs.shape[0], dtype=np.bool_)
    heap = [(0.0, np.int64(source))]
    count = 0
    while heap:
        cost, cell = heapq.heappop(heap)
        if done[cell]:
            continue
        done[cell] = True
        order[count] = cell
        count += 1
        for move in range(4):
            other = neighbours[cell, move]
            if other == cell or done[other] or not free[other]:
                continue
            through = cost + _move_cost(neighbours, weights, stay_probability, step_cost,
                                        progress, other, move ^ 1)
            if through < costs[other]:
                costs[other] = through
                heapq.heappush(heap, (through, np.int64(other)))
    return count


@numba.njit(**_JIT)
def _neighbourhood(neighbours, entry_cost, values, cell,
                   paid=False):  # pragma: no cover - compiled
    """The four neighbours' ``U`` (0 where blocked) and blocked flags (1.0 where blocked).

    ``paid``: ``values`` already hold ``U = V + entry_cost``.
    """
    t0, t1, t2, t3 = (neighbours[cell, 0], neighbours[cell, 1], neighbours[cell, 2],
                      neighbours[cell, 3])
    if paid:
        u0 = 0.0 if t0 == cell else values[t0]
        u1 = 0.0 if t1 == cell else values[t1]
        u2 = 0.0 if t2 == cell else values[t2]
        u3 = 0.0 if t3 == cell else values[t3]
        return (u0, u1, u2, u3, 1.0 if t0 == cell else 0.0, 1.0 if t1 == cell else 0.0,
                1.0 if t2 == cell else 0.0, 1.0 if t3 == cell else 0.0)
    u0 = 0.0 if t0 == cell else values[t0] + entry_cost[t0]
    u1 = 0.0 if t1 == cell else values[t1] + entry_cost[t1]
    u2 = 0.0 if t2 == cell else values[t2] + entry_cost[t2]
    u3 = 0.0 if t3 == cell else values[t3] + entry_cost[t3]
    return (u0, u1, u2, u3, 1.0 if t0 == cell else 0.0, 1.0 if t1 == cell else 0.0,
            1.0 if t2 == cell else 0.0, 1.0 if t3 == cell else 0.0)


@numba.njit(**_JIT)
def _solved_move(weights, stay_probability, entry_cost, cell, move, unit,
                 around):  # pragma: no cover - compiled
    """The self-loop-eliminated value of ``move`` in ``cell`` (inf if it never leaves)."""
    u0, u1, u2, u3, b0, b1, b2, b3 = around
    w0, w1, w2, w3 = weights[move, 0], weights[move, 1], weights[move, 2], weights[move, 3]
    total = unit + w0 * u0 + w1 * u1 + w2 * u2 + w3 * u3
    self_probability = stay_probability + w0 * b0 + w1 * b1 + w2 * b2 + w3 * b3
    if self_probability >= 1.0:
        return np.inf
    return (total + self_probability * entry_cost[cell]) / (1.0 - self_probability)


@numba.njit(**_JIT)
def _backed_move(weights, stay_probability, entry_cost, values, cell, move, unit,
                 around):  # pragma: no cover - compiled
    """``Q(cell, move)``: one plain Bellman backup, no self-loop elimination."""
    u0, u1, u2, u3, b0, b1, b2, b3 = around
    w0, w1, w2, w3 = weights[move, 0], weights[move, 1], weights[move, 2], weights[move, 3]
    here = values[cell] + entry_cost[cell]
    self_probability = stay_probability + w0 * b0 + w1 * b1 + w2 * b2 + w3 * b3
    return unit + w0 * u0 + w1 * u1 + w2 * u2 + w3 * u3 + self_probability * here


@numba.njit(**_JIT)
def _lagged_terms(neighbours, after, cell):  # pragma: no cover - compiled
    """Per direction: the value part and the self-coupling (0 or 1) of ``U(n_m)``.

    A blocked direction is the cell itself: ``U(n) = U(s)``. A neighbour later in the
    sweep order with a larger ``U`` has not been updated yet; it enters as
    ``U(s) + (U(n) - U(s))`` with the difference lagged (from before this update), so
    a sweep stops feeding back the stale level of values upstream (see
    ``optimal_sweeps``). Any other neighbour enters with its current value.
    """
    here = after[cell]
    t0, t1, t2, t3 = (neighbours[cell, 0], neighbours[cell, 1], neighbours[cell, 2],
                      neighbours[cell, 3])
    u0, u1, u2, u3 = after[t0], after[t1], after[t2], after[t3]
    c0 = 1.0 if t0 == cell or (t0 > cell and u0 > here) else 0.0
    c1 = 1.0 if t1 == cell or (t1 > cell and u1 > here) else 0.0
    c2 = 1.0 if t2 == cell or (t2 > cell and u2 > here) else 0.0
    c3 = 1.0 if t3 == cell or (t3 > cell and u3 > here) else 0.0
    return (u0 - c0 * here, u1 - c1 * here, u2 - c2 * here, u3 - c3 * here, c0, c1, c2, c3)


@numba.njit(**_JIT)
def _lagged_value(weights, stay_probability, cost, terms):  # pragma: no cover - compiled
    """``min_a`` of the move values with the self-coupling of ``terms`` solved exactly.

    Returns inf when every move's mass stays or goes upstream (the caller then uses the
    plain update).
    """
    v0, v1, v2, v3, c0, c1, c2, c3 = terms
    best = np.inf
    for move in range(4):
        w0, w1, w2, w3 = weights[move, 0], weights[move, 1], weights[move, 2], weights[move, 3]
        coupling = stay_probability + w0 * c0 + w1 * c1 + w2 * c2 + w3 * c3
        if coupling < 1.0 - 1e-12:
            value = (1.0 + cost + w0 * v0 + w1 * v1 + w2 * v2 + w3 * v3) / (1.0 - coupling)
            best = min(best, value)
    return best


@numba.njit(**_JIT)
def _plain_update(neighbours, weights, stay_probability, entry_cost, after,
                  cell):  # pragma: no cover - compiled
    """``U(s)`` from the current neighbour values, only the true self-loop solved."""
    around = _neighbourhood(neighbours, entry_cost, after, cell, True)
    best = np.inf
    for move in range(4):
        best = min(best, _solved_move(weights, stay_probability, entry_cost, cell, move, 1.0,
                                      around))
    return best + entry_cost[cell]


@numba.njit(**_JIT)
def optimal_sweeps(neighbours, weights, stay_probability, entry_cost, after, tolerance,
                   max_sweeps):  # pragma: no cover - compiled
    """Lagged Gauss-Seidel sweeps of the optimal Bellman equation on ``after = V + c``.

    The cells must be numbered in sweep order (the destination 0, not swept; every other
    cell in turn). Each sweep runs forward (destination side first; alternating
    directions took 1.7 times as many sweeps) and updates each cell to the fixed point
    of its own equation, ``U(s) = c(s) + min_a Q(s, a)``, in which the not yet updated
    upstream neighbours enter as ``U(s) + (U(n) - U(s))_lagged``: their lagged
    difference, not their stale value. Plain Gauss-Seidel moves a wrong level of values
    out by a few breadth-first levels per sweep (every upstream weight feeds it back);
    lagging differences instead removed it in one sweep and cut the sweeps 3-5 times on
    random maps. The fixed point is the same (at it, lagged and current agree). Stops
    when the largest change of a sweep is below ``tolerance``; returns the sweep count.

    Where several moves tie (open floors) these sweeps can settle into a cycle a little
    off the fixed point, because which neighbours count as upstream switches with the
    values: ``windowed_sweeps`` finishes from there.
    """
    for sweep in range(max_sweeps):
        change = 0.0
        for index in range(1, after.shape[0]):
            cell = np.uint32(index)
            best = _lagged_value(weights, stay_probability, entry_cost[cell],
                                 _lagged_terms(neighbours, after, cell))
            if best == np.inf:
                best = _plain_update(neighbours, weights, stay_probability, entry_cost,
                                     after, cell)
            change = max(change, abs(best - after[cell]))
            after[cell] = best
        if change < tolerance:
            return sweep + 1
    return max_sweeps


@numba.njit(**_JIT)
def _window_terms(neighbours, after, cell, beyond, started):  # pragma: no cover - compiled
    """``_lagged_terms`` for ``windowed_sweeps``: which neighbours enter lagged there.

    Coupled: the blocked directions, and the neighbours numbered ``beyond`` or later
    whose ``U`` is larger than ``started`` (the cell's ``U`` before the pass): they
    enter as ``U(s) + (U(n) - started)``. Kept apart from the update that uses it and
    its fallback: as one function with them, Numba left it a call, and such a cell
    cost 60 ns more.
    """
    t0, t1, t2, t3 = (neighbours[cell, 0], neighbours[cell, 1], neighbours[cell, 2],
                      neighbours[cell, 3])
    u0, u1, u2, u3 = after[t0], after[t1], after[t2], after[t3]
    c0 = 1.0 if t0 == cell or (t0 >= beyond and u0 > started) else 0.0
    c1 = 1.0 if t1 == cell or (t1 >= beyond and u1 > started) else 0.0
    c2 = 1.0 if t2 == cell or (t2 >= beyond and u2 > started) else 0.0
    c3 = 1.0 if t3 == cell or (t3 >= beyond and u3 > started) else 0.0
    return (u0 - c0 * (u0 if t0 == cell else started), u1 - c1 * (u1 if t1 == cell else started),
            u2 - c2 * (u2 if t2 == cell else started), u3 - c3 * (u3 if t3 == cell else started),
            c0, c1, c2, c3)


@numba.njit(**_JIT)
def windowed_sweeps(neighbours, weights, stay_probability, side_probability, entry_cost,
                    after, bounds, tolerance, max_passes,
                    lag_beyond):  # pragma: no cover - compiled
    """Plain Gauss-Seidel on ``after = V + c`` in overlapping windows of the sweep order.

    Window ``k`` is the cells ``bounds[k] .. bounds[k + 2] - 1`` (numbered in sweep
    order, so a window is a band of similar values; consecutive windows overlap by
    half). Each window is swept, forward, until a pass changes no value by
    ``tolerance`` or more, or ``max_passes`` passes have run, before the next one starts.

    Why: in a plain forward sweep every cell reads the stale values of the cells
    upstream of it (a slip back or to the side; about a tenth of the mass), so a wrong
    level of values far from the destination is corrected only a few levels further
    out per sweep (about 9 with the paper's slips: 180 sweeps on a 500x500 open floor
    from a perturbed solution). A window that is swept until it settles passes the
    corrected level through all its cells at once, while it sits in the cache: on a
    1000x1000 open floor 36 sweeps' worth of updates from where the lagged sweeps
    stall, against 300 and more plain sweeps.

    A cell with no blocked direction has the self-loop ``stay_probability`` for every
    move, so one division serves all four; with ``side_probability`` >= 0 (left, right
    and back slips equally likely) the best move is simply the neighbour with the
    smallest ``U``, ``Q = 1 + p_stay U(s) + p_side sum_m U(n_m) + (p_int - p_side)
    U(n_a)``; -1 for any other split. Blocked cells solve their self-coupling
    (``_window_terms``). (5.7 and 10 ns a cell against 36 ns for ``_plain_update``
    everywhere: a 1000x1000 open floor.)

    ``lag_beyond``: neighbours beyond the window with a larger ``U`` enter lagged, as
    ``U(s) + (U(n) - U(s))`` with the difference from before this pass (both values
    from then, as in ``optimal_sweeps``), for orders where values jump between
    neighbours (``iteration.reaches_beyond_windows``). On the safest objective a step
    into a crowd costs 101, so a crowded cell's neighbour one row deeper is a hundred
    levels of values on, windows away, and its stale value fed a wrong level back into
    the whole crowd each pass: on the band map at 1000x1000 the residual fell 3x a pass
    (330 sweeps' worth from the start), lagged 15-20x (141; 7 ns an update against
    5.5). Where neighbours lie a level or two apart lagging gains nothing, and the
    slower update at each window's end cost 20 % more per update (open floor).
    Returns the number of cell updates.
    """
    gain = weights[0, 0] - side_probability  # p_int - p_side (north intended, north taken)
    updates = 0
    started = np.empty(after.shape[0] if lag_beyond else 0)
    if lag_beyond:
        started[:] = after
    for window in range(bounds.shape[0] - 2):
        first, last = bounds[window], bounds[window + 2]
        beyond = last if lag_beyond else after.shape[0]  # lagged from here on
        for _ in range(max_passes):
            change = 0.0
            for index in range(first, last):
                cell = np.uint32(index)
                t0, t1, t2, t3 = (neighbours[cell, 0], neighbours[cell, 1],
                                  neighbours[cell, 2], neighbours[cell, 3])
                if (t0 == cell or t1 == cell or t2 == cell or t3 == cell
                        or (lag_beyond and max(max(t0, t1), max(t2, t3)) >= beyond)):
                    terms = _window_terms(neighbours, after, cell, beyond,
                                          started[cell] if lag_beyond else 0.0)
                    if side_probability >= 0.0:
                        best = _equal_split_value(weights[0, 0], side_probability,
                                                  stay_probability, entry_cost[cell], terms)
                    else:
                        best = _lagged_value(weights, stay_probability, entry_cost[cell],
                                             terms)
                    if best == np.inf:  # every move coupled: the plain update
                        best = _plain_update(neighbours, weights, stay_probability,
                                             entry_cost, after, cell)
                else:
                    u0, u1, u2, u3 = after[t0], after[t1], after[t2], after[t3]
                    if side_probability >= 0.0:
                        moved = (side_probability * (u0 + u1 + u2 + u3)
                                 + gain * min(min(u0, u1), min(u2, u3)))
                    else:
                        moved = np.inf
                        for move in range(4):
                            moved = min(moved, weights[move, 0] * u0 + weights[move, 1] * u1
                                        + weights[move, 2] * u2 + weights[move, 3] * u3)
                    best = (1.0 + entry_cost[cell] + moved) / (1.0 - stay_probability)
                change = max(change, abs(best - after[cell]))
                after[cell] = best
            updates += last - first
            if change < tolerance:
                break
    return updates


@numba.njit(**_JIT)
def _equal_split_value(success_probability, side_probability, stay_probability, cost,
                       terms):  # pragma: no cover - compiled
    """``_lagged_value`` for equal left, right and back weights (see ``equal_split_sweeps``).

    Two candidates, the best move among the directions without self-coupling and the
    best among those with it, compared by cross-multiplying: one division.
    """
    v0, v1, v2, v3, c0, c1, c2, c3 = terms
    gain = success_probability - side_probability
    coupled = c0 + c1 + c2 + c3
    base = 1.0 + cost + side_probability * (v0 + v1 + v2 + v3)
    shared = stay_probability + side_probability * coupled
    free_best = min(min(np.inf if c0 else v0, np.inf if c1 else v1),
                    min(np.inf if c2 else v2, np.inf if c3 else v3))
    coupled_best = min(min(v0 if c0 else np.inf, v1 if c1 else np.inf),
                       min(v2 if c2 else np.inf, v3 if c3 else np.inf))
    free, free_share = base + gain * free_best, 1.0 - shared
    lagged, lagged_share = base + gain * coupled_best, 1.0 - shared - gain
    has_free = coupled < 4.0 and free_share > 0.0
    has_lagged = coupled > 0.0 and lagged_share > 1e-12
    if has_free and (not has_lagged or free * lagged_share <= lagged * free_share):
        return free / free_share
    if has_lagged:
        return lagged / lagged_share
    return np.inf


@numba.njit(**_JIT)
def equal_split_sweeps(neighbours, weights, success_probability, side_probability,
                       stay_probability, entry_cost, after, tolerance,
                       max_sweeps):  # pragma: no cover - compiled
    """``optimal_sweeps`` for slip models whose left, right and back weights are equal.

    With ``p`` the probability of each sideways or backward slip,
    ``Q(s, a) = 1 + p_stay U(s) + p * sum_m U(n_m) + (p_int - p) U(n_a)``: the move
    enters only through ``U(n_a)``, so two candidates per cell replace four, the best
    move among directions without self-coupling and the best among those with it. The
    two are compared by cross-multiplying, so a cell costs one division (18 ns against
    24 with two, random 1000x1000, safest).
    """
    for sweep in range(max_sweeps):
        change = 0.0
        for index in range(1, after.shape[0]):
            cell = np.uint32(index)
            best = _equal_split_value(success_probability, side_probability,
                                      stay_probability, entry_cost[cell],
                                      _lagged_terms(neighbours, after, cell))
            if best == np.inf:  # every direction upstream or blocked: the plain update
                best = _plain_update(neighbours, weights, stay_probability, entry_cost,
                                     after, cell)
            change = max(change, abs(best - after[cell]))
            after[cell] = best
        if change < tolerance:
            return sweep + 1
    return max_sweeps


@numba.njit(**_JIT)
def bellman_residual(neighbours, weights, stay_probability, side_probability, entry_cost,
                     after, order, q_values):  # pragma: no cover - compiled
    """``max |min_a Q(s, a) - V(s)|`` over cells ``1 .. n-1``, from ``after = V + c``.

    Numbered in sweep order (the destination 0). Fills ``q_values[order[s], a]`` (grid
    order: no renumbered copy of a table of ``4 n`` floats) unless it has no rows (the
    checks between sweeps need the residual alone: storing four Q-values a cell doubled
    their cost). Without them, and with ``side_probability`` >= 0 (left, right and back
    slips equally likely, as in ``windowed_sweeps``), ``min_a Q = 1 + p_stay U(s) +
    p_side sum_m U(n_m) + (p_int - p_side) min_m U(n_m)``: one sum for four (a check on
    the band map at 1000x1000: 11 -> 7 ms).
    """
    store = q_values.shape[0] > 0
    gain = weights[0, 0] - side_probability
    residual = 0.0
    for index in range(1, after.shape[0]):
        cell = np.uint32(index)
        here = after[cell]
        if side_probability >= 0.0 and not store:
            u0, u1, u2, u3 = (after[neighbours[cell, 0]], after[neighbours[cell, 1]],
                              after[neighbours[cell, 2]], after[neighbours[cell, 3]])
            best = (1.0 + stay_probability * here + side_probability * (u0 + u1 + u2 + u3)
                    + gain * min(min(u0, u1), min(u2, u3)))
        else:
            best = np.inf
            for move in range(4):
                q = 1.0 + stay_probability * here
                for direction in range(4):
                    q += weights[move, direction] * after[neighbours[cell, direction]]
                if store:
                    q_values[order[cell], move] = q
                best = min(best, q)
        residual = max(residual, abs(best - (here - entry_cost[cell])))
    return residual


@numba.njit(**_JIT)
def renumbered_neighbours(neighbours, order, position, out):  # pragma: no cover - compiled
    """``out[i, m] = position[neighbours[order[i], m]]``, or ``i`` where that is negative.

    The neighbour table of the cells ``order`` (cell ``order[i]`` numbered ``i``;
    ``position`` the inverse, -1 for cells left out: a direction towards one counts as
    blocked). One pass; NumPy's gathers took 0.18 s at 1000x1000.
    """
    for index in range(order.shape[0]):
        cell = order[index]
        for move in range(4):
            target = position[neighbours[cell, move]]
            out[index, move] = target if target >= 0 else index


@numba.njit(**_JIT)
def policy_order(neighbours, policy, destination, depth, order):  # pragma: no cover
    """Order the cells by how many intended moves of ``policy`` lead them to the destination.

    A good Gauss-Seidel order for evaluating a policy: the cells whose intended move
    leads to the destination first. Fills ``depth`` (-1 for cells whose intended moves
    never reach it) and ``order``: first the reached cells by depth, then the others with
    an action. Returns how many cells ``order`` holds.
    """
    num_cells = policy.shape[0]
    # Reverse the intended-move graph as a linked list of predecessors.
    first = np.full(num_cells, -1, dtype=np.int64)
    following = np.full(num_cells, -1, dtype=np.int64)
    for cell in range(num_cells):
        move = policy[cell]
        if 0 <= move < 4 and cell != destination:
            target = neighbours[cell, move]
            if target != cell:
                following[cell] = first[target]
                first[target] = cell
    depth[:] = -1
    depth[destination] = 0
    order[0] = destination
    head, tail = 0, 1
    while head < tail:
        cell = order[head]
        head += 1
        predecessor = first[cell]
        while predecessor >= 0:
            depth[predecessor] = depth[cell] + 1
            order[tail] = predecessor
            tail += 1
            predecessor = following[predecessor]
    for cell in range(num_cells):
        if depth[cell] < 0 and 0 <= policy[cell] < 4:
            order[tail] = cell
            tail += 1
    return tail


@numba.njit(**_JIT)
def descending_cells(neighbours, weights, policy, guide, destination,
                     proper):  # pragma: no cover - compiled
    """``proper_cells`` in one pass where the policy descends ``guide``; False if it does not.

    Descends: every acting cell's intended move leads to a cell with a smaller
    ``guide``, and every move with positive probability to an acting cell or the
    destination. Then from every acting cell the intended moves alone reach the
    destination (the guide falls at each, over finitely many cells) and no slip
    leaves the acting cells, so all of them are proper. A plan's values and its
    greedy policy descend (the band map's safest route, 2000x2000: 0.05 s, against
    0.25 s for the reverse searches; 1000x1000: 0.012 s against 0.083). Fills
    ``proper`` only when it returns True.
    """
    for cell in range(policy.shape[0]):
        move = policy[cell]
        if cell == destination or not 0 <= move < 4:
            continue
        if not guide[neighbours[cell, move]] < guide[cell]:
            return False
        for direction in range(4):
            target = neighbours[cell, direction]
            if (weights[move, direction] > 0.0 and target != cell and target != destination
                    and not 0 <= policy[target] < 4):
                return False
    for cell in range(policy.shape[0]):
        proper[cell] = 0 <= policy[cell] < 4 or cell == destination
    return True


@numba.njit(**_JIT)
def proper_cells(neighbours, weights, policy, destination, proper):  # pragma: no cover
    """Mark the cells from which ``policy`` reaches the destination with probability 1.

    ``A`` = cells with a positive-probability path to the destination (reverse search
    from it); a cell is proper when it cannot reach any acting cell outside ``A``
    (reverse search from those). Cells without an action are not proper; the
    destination is.
    """
    num_cells = policy.shape[0]
    # Reverse edges t -> s of every positive-probability move, as a CSR table (int32:
    # at most 4 a cell; half the memory of int64, 144 MB less at 3000x3000).
    counts = np.zeros(num_cells + 1, dtype=np.int32)
    for cell in range(num_cells):
        move = policy[cell]
        if 0 <= move < 4 and cell != destination:
            for direction in range(4):
                target = neighbours[cell, direction]
                if weights[move, direction] > 0.0 and target != cell:
                    counts[target + 1] += 1
    for cell in range(num_cells):
        counts[cell + 1] += counts[cell]
    sources = np.empty(counts[num_cells], dtype=np.int32)
    filled = counts[:-1].copy()
    for cell in range(num_cells):
        move = policy[cell]
        if 0 <= move < 4 and cell != destination:
            for direction in range(4):
                target = neighbours[cell, direction]
                if weights[move, direction] > 0.0 and target != cell:
                    sources[filled[target]] = cell
                    filled[target] += 1
    can_reach = np.zeros(num_cells, dtype=np.bool_)
    queue = np.empty(num_cells, dtype=np.int32)
    can_reach[destination] = True
    queue[0] = destination
    _reverse_search(counts, sources, queue, 0, 1, can_reach)
    doomed = np.zeros(num_cells, dtype=np.bool_)
    tail = 0
    for cell in range(num_cells):
        if not can_reach[cell] and 0 <= policy[cell] < 4:
            doomed[cell] = True
            queue[tail] = cell
            tail += 1
    _reverse_search(counts, sources, queue, 0, tail, doomed)
    for cell in range(num_cells):
        acting = (0 <= policy[cell] < 4) or cell == destination
        proper[cell] = acting and can_reach[cell] and not doomed[cell]


@numba.njit(**_JIT)
def _reverse_search(counts, sources, queue, head, tail, marked):  # pragma: no cover
    """Mark every cell with a path into the queued cells; returns the queue's end."""
    while head < tail:
        cell = queue[head]
        head += 1
        for index in range(counts[cell], counts[cell + 1]):
            source = sources[index]
            if not marked[source]:
                marked[source] = True
                queue[tail] = source
                tail += 1
    return tail


@numba.njit(**_JIT)
def policy_couplings(neighbours, weights, stay_probability, policy, lagged,
                     codes):  # pragma: no cover - compiled
    """Per cell: its move and the directions whose ``U(n_m)`` enters through ``U(s)``.

    ``codes[cell] = 16 * move + mask``, bit ``m`` of ``mask`` set where direction ``m``
    is blocked (the cell itself) or, with ``lagged``, numbered after the cell: not yet
    updated in a sweep, such a neighbour enters by its lagged difference ``U(s) + (U(n) -
    U(s))_old``, so a sweep does not feed the stale level of the values upstream back
    (three times fewer sweeps than plain Gauss-Seidel on random maps). Where more than
    ``_MAX_LAGGED_COUPLING`` would enter through ``U(s)``, only the blocked directions
    do (plain Gauss-Seidel). The policy and the numbering are fixed for all the sweeps
    of an evaluation, so this is worked out once, not in every sweep (8 ns a cell and
    sweep for two costs against 18: random 1000x1000).
    """
    codes[0] = 0  # the destination: never swept
    for index in range(1, policy.shape[0]):
        cell = np.uint32(index)
        move = policy[cell]
        blocked, later = 0, 0
        coupling = stay_probability  # with every blocked and later direction
        for direction in range(4):
            target = neighbours[cell, direction]
            if target == cell:
                blocked |= 1 << direction
            elif target > cell:
                later |= 1 << direction
            else:
                continue
            coupling += weights[move, direction]
        mask = blocked | later if lagged and coupling <= _MAX_LAGGED_COUPLING else blocked
        codes[cell] = 16 * move + mask


@numba.njit(**_JIT)
def _coupling_tables(weights, stay_probability):  # pragma: no cover - compiled
    """For each code of ``policy_couplings``: the coupled weight and ``1 / (1 - coupling)``.

    ``coupled = sum of weights[move, m]`` over the mask's directions, ``coupling =
    stay_probability + coupled``: the probability that enters through ``U(s)`` (below 1
    in every cell swept: a proper policy's move leaves the cell with some probability).
    """
    coupled = np.zeros(64)
    inverse = np.zeros(64)
    for code in range(64):
        move, mask = code >> 4, code & 15
        for direction in range(4):
            if mask & (1 << direction):
                coupled[code] += weights[move, direction]
        kept = 1.0 - stay_probability - coupled[code]
        inverse[code] = 1.0 / kept if kept > 0.0 else np.inf  # no proper cell has kept 0
    return coupled, inverse


@numba.njit(**_JIT)
def _policy_pass(neighbours, weights, stay_probability, coupled, inverse, entry_costs, after,
                 codes, first, last, beyond, started,
                 backward):  # pragma: no cover - compiled
    """One pass of ``policy_sweeps`` over cells ``first .. last - 1``, forward unless ``backward``.

    A neighbour numbered ``beyond`` or later (the windows with ``lag_beyond``; the cell
    count otherwise: none) enters as ``U(s) + (U(n) - started(s))``, ``started`` the
    values before the pass, where the coupling stays within ``_MAX_LAGGED_COUPLING``
    (see ``windowed_sweeps``' ``lag_beyond``). Returns the largest change.
    """
    costs = after.shape[1]
    change = 0.0
    for index in range(first, last):
        cell = np.uint32(first + last - 1 - index if backward else index)
        code = codes[cell]
        move = code >> 4
        t0, t1, t2, t3 = (neighbours[cell, 0], neighbours[cell, 1], neighbours[cell, 2],
                          neighbours[cell, 3])
        lagged = code
        if max(max(t0, t1), max(t2, t3)) >= beyond:  # about a tenth of a window's cells
            lagged |= ((1 if t0 >= beyond else 0) | (2 if t1 >= beyond else 0)
                       | (4 if t2 >= beyond else 0) | (8 if t3 >= beyond else 0))
            if stay_probability + coupled[lagged] > _MAX_LAGGED_COUPLING:
                lagged = code
        shared, scale = coupled[code], inverse[lagged]
        beyond_weight = coupled[lagged] - shared
        w0, w1, w2, w3 = (weights[move, 0], weights[move, 1], weights[move, 2],
                          weights[move, 3])
        for cost in range(costs):
            here = after[cell, cost]
            value = (entry_costs[cell, cost] + w0 * after[t0, cost] + w1 * after[t1, cost]
                     + w2 * after[t2, cost] + w3 * after[t3, cost] - shared * here)
            if lagged != code:  # read the values before the pass only where lagged
                value -= beyond_weight * started[cell, cost]
            value *= scale
            change = max(change, abs(value - here))
            after[cell, cost] = value
    return change


@numba.njit(**_JIT)
def policy_sweeps(neighbours, weights, stay_probability, entry_costs, after, codes,
                  tolerance, max_sweeps):  # pragma: no cover - compiled
    """Lagged Gauss-Seidel sweeps of ``x_j(s) = sum_s' P(s'|s, pi(s)) (c_j(s') + x_j(s'))``.

    Several per-entry costs ``j`` at once (columns of ``entry_costs``, ``(n, k)``), on
    ``after = U_j = x_j + c_j``: they share the policy, the neighbour reads and the
    couplings. The cells are numbered in sweep order, the destination 0 (its row of
    ``after`` must be its entry costs, ``x(D) = 0``, and stays); each sweep runs over
    ``1 .. n-1`` in that order, and each cell's equation is solved for ``U_j(s)``:

        U_j(s) (1 - coupling) = c_j(s) + sum_m w_m (U_j(n_m) - l_m U_j(s)_old),

    ``l_m`` (the mask) and the move from ``codes`` (``policy_couplings`` with
    ``lagged``), ``coupling = stay + sum_m w_m l_m``. Stops when a sweep's largest
    change is below ``tolerance``; returns the number of sweeps.
    """
    coupled, inverse = _coupling_tables(weights, stay_probability)
    for sweep in range(max_sweeps):
        if _policy_pass(neighbours, weights, stay_probability, coupled, inverse, entry_costs,
                        after, codes, 1, after.shape[0], after.shape[0], after[:0],
                        False) < tolerance:
            return sweep + 1
    return max_sweeps


@numba.njit(**_JIT)
def symmetric_policy_sweeps(neighbours, weights, stay_probability, entry_costs, after, codes,
                            rounds):  # pragma: no cover - compiled
    """``rounds`` times a plain forward and a plain backward sweep of ``policy_sweeps``' equations.

    ``codes`` from ``policy_couplings`` without ``lagged``. A forward sweep carries values
    out along the policy's routes, each cell after the cells its move leads to; a
    backward sweep carries them the other way, from cells late in the order to the
    cells before them. That way is the one that matters where a cell's value hangs on a
    rare slip towards much larger values: the tail bound's ``E[z^T]`` beside a
    watershed (on the band map's safest route, cells at the crowd's lower side whose
    slip north leads the long way round: ``h`` there is ``e^100`` times its first
    guess, and forward sweeps, lagged or windowed, moved that one row a pass).
    """
    coupled, inverse = _coupling_tables(weights, stay_probability)
    count = after.shape[0]
    for _ in range(rounds):
        for backward in (False, True):
            _policy_pass(neighbours, weights, stay_probability, coupled, inverse, entry_costs,
                         after, codes, 1, count, count, after[:0], backward)


@numba.njit(**_JIT)
def windowed_policy_sweeps(neighbours, weights, stay_probability, entry_costs, after, codes,
                           bounds, tolerance, max_passes,
                           lag_beyond):  # pragma: no cover - compiled
    """Plain Gauss-Seidel for ``policy_sweeps``' equations, window by window.

    ``codes`` from ``policy_couplings`` without ``lagged`` (only the blocked directions
    enter through ``U(s)``). Windows as in ``windowed_sweeps`` (and for the same reason:
    a plain sweep carries a wrong level of values outwards only a few levels at a time);
    ``lag_beyond`` as there (``_policy_pass``). Returns the number of cell updates.
    """
    coupled, inverse = _coupling_tables(weights, stay_probability)
    started = np.empty((after.shape[0] if lag_beyond else 0, after.shape[1]))
    if lag_beyond:
        started[:] = after
    updates = 0
    for window in range(bounds.shape[0] - 2):
        first, last = bounds[window], bounds[window + 2]
        for _ in range(max_passes):
            updates += last - first
            if _policy_pass(neighbours, weights, stay_probability, coupled, inverse,
                            entry_costs, after, codes, first, last,
                            last if lag_beyond else after.shape[0], started, False) < tolerance:
                break
    return updates


@numba.njit(**_JIT)
def policy_residuals(neighbours, weights, stay_probability, entry_costs, after, policy,
                     residuals):  # pragma: no cover - compiled
    """``residuals[j] = max_s |(T_pi x_j)(s) - x_j(s)|`` over cells ``1 .. n-1``.

    Same numbering and ``after = x + c`` as ``policy_sweeps``. Returns the largest
    ``x_j(s)`` there (0 if none is positive), the scale the residuals are relative to,
    read in the same pass (apart, ``(after - c).max()`` took 41 ms a check at 2000x2000).
    """
    count, costs = after.shape
    residuals[:] = 0.0
    largest = 0.0
    for index in range(1, count):
        cell = np.uint32(index)
        move = policy[cell]
        for cost in range(costs):
            backed = stay_probability * after[cell, cost]
            for direction in range(4):
                backed += weights[move, direction] * after[neighbours[cell, direction], cost]
            # after - c = x: the backup of x is ``backed``; compare with x(s).
            value = after[cell, cost] - entry_costs[cell, cost]
            residuals[cost] = max(residuals[cost], abs(backed - value))
            largest = max(largest, value)
    return largest


@numba.njit(**_JIT)
def generating_residual(neighbours, weights, stay_probability, policy, growth,
                        values):  # pragma: no cover - compiled
    """``max_s |z (P_pi h)(s) - h(s)| / h(s)`` over the cells ``1 .. n-1`` with finite h."""
    residual = 0.0
    for index in range(1, values.shape[0]):
        cell = np.uint32(index)
        if values[cell] == np.inf:
            continue
        move = policy[cell]
        backed = stay_probability * values[cell]
        for direction in range(4):
            backed += weights[move, direction] * values[neighbours[cell, direction]]
        residual = max(residual, abs(growth * backed - values[cell]) / values[cell])
    return residual


@numba.njit(**_JIT)
def generating_worklist(neighbours, weights, stay_probability, codes, values, tolerance, most,
                        max_updates, flagged):  # pragma: no cover - compiled
    """Gauss-Seidel on ``h = P h`` only where it is off: sweeps that skip the cells that are not.

    ``weights`` and ``stay_probability`` already times ``z`` (as the policy kernels take
    them for ``E[z^T]``), ``codes`` from ``policy_couplings`` without ``lagged``. The
    cells whose relative residual ``|(P h)(s) - h(s)| / h(s)`` exceeds ``tolerance`` are
    flagged; sweeps, forward and backward in turn (see ``symmetric_policy_sweeps``),
    update the flagged cells alone (each cell's own equation solved, blocked directions
    included), and an update flags every neighbour whose ``h`` its change exceeds
    ``tolerance`` times (a cell's residual moves by at most its slip weight times a
    neighbour's change). So the work follows the cells that are off: on the band map's
    safest route, started from ``exp(theta E[steps])``, the cells beside the watershed
    in the crowd, half a percent of them, where the slip that leads the long way round
    makes ``h`` grow by ``e^100``: 0.4 sweeps' worth of updates in 30 sweeps that skip
    the rest, where whole-map rounds took 20 sweeps and 10 residual passes. Returns -1
    without a change when more than ``most`` cells start flagged (the error is all
    over: whole sweeps do better), else the number of updates, stopping at
    ``max_updates`` or when no cell is flagged. ``flagged`` (bool, all False) has a row
    per cell and is left all False unless ``max_updates`` stopped the sweeps.
    """
    coupled, inverse = _coupling_tables(weights, stay_probability)
    count = values.shape[0]
    waiting = 0
    for index in range(1, count):
        cell = np.uint32(index)
        here = values[cell]
        if here == np.inf:
            continue
        move = codes[cell] >> 4
        backed = stay_probability * here
        for direction in range(4):
            backed += weights[move, direction] * values[neighbours[cell, direction]]
        if abs(backed - here) > tolerance * here:
            flagged[cell] = True
            waiting += 1
    if waiting > most:
        flagged[:] = False
        return -1
    updates, backward = 0, False
    while waiting > 0 and updates < max_updates:
        for index in range(1, count):
            cell = np.uint32(count - index if backward else index)
            if not flagged[cell]:
                continue
            flagged[cell] = False
            waiting -= 1
            code = codes[cell]
            move = code >> 4
            here = values[cell]
            value = (weights[move, 0] * values[neighbours[cell, 0]]
                     + weights[move, 1] * values[neighbours[cell, 1]]
                     + weights[move, 2] * values[neighbours[cell, 2]]
                     + weights[move, 3] * values[neighbours[cell, 3]]
                     - coupled[code] * here) * inverse[code]
            values[cell] = value
            updates += 1
            change = abs(value - here)
            for direction in range(4):
                target = neighbours[cell, direction]
                if (target != cell and target != 0 and not flagged[target]
                        and change > tolerance * values[target]):
                    flagged[target] = True
                    waiting += 1
        backward = not backward
    return updates


@numba.njit(**_JIT)
def supersolution_growth(neighbours, weights, stay_probability, policy, steps, scale,
                         enough):  # pragma: no cover - compiled
    """The largest ``log z`` for which ``g = exp(scale * x)`` satisfies ``g >= z P_pi g``.

    ``x`` = ``steps``, the policy's expected steps, numbered as in ``policy_sweeps``
    (``x(D) = 0``). Such a ``g`` (a supersolution, ``g(D) = 1``) bounds ``E_s[z^T]``
    from above: ``z^t g(X_t)`` is a supermartingale until the arrival. Per cell
    ``sum_s' P(s'|s) exp(scale (x(s') - x(s)))`` must be at most ``1 / z``; the drift of
    ``x`` is -1 a step, so on a route without dead ends this holds for ``log z`` close
    to ``scale``. Returns ``-log`` of the largest per-cell sum (negative: no ``z > 1``),
    or as soon as one cell shows it below ``enough`` (the least ``log z`` the caller can
    use), that cell's: a scale that fails stops there.
    """
    largest, limit = 0.0, np.exp(-enough)
    for index in range(1, steps.shape[0]):
        cell = np.uint32(index)
        move = policy[cell]
        here = steps[cell]
        total = stay_probability
        for direction in range(4):
            total += weights[move, direction] * np.exp(
                scale * (steps[neighbours[cell, direction]] - here))
        largest = max(largest, total)
        if largest > limit:
            break
    return -np.log(largest)


@numba.njit(**_JIT)
def reach_within(neighbours, weights, stay_probability, policy, destination, start, steps,
                 negligible, generating, log_growth, tolerance, mass,
                 spare):  # pragma: no cover - compiled
    """Bounds on the probability of reaching ``destination`` within ``steps`` steps.

    Pushes the state distribution forward over the cells that hold mass (a moving
    wavefront: an active list, so a step costs the cells that hold mass, not the map),
    dropping masses below ``negligible`` (their total is kept). Every few steps it
    bounds what the mass left can still add: with ``h(s) = E_s[z^T]`` (``generating``,
    ``log_growth = log z``; an empty array for none), Markov's inequality on ``z^T``
    gives ``P_s(T > r) <= h(s) z^-r`` for the ``r`` steps to go, so the mass ``mu`` left
    arrives in time with probability at least ``sum mu - sum mu h z^-r``. It stops as
    soon as that tail bound plus the dropped mass is at most ``tolerance`` (or all mass
    has arrived, or the steps are done).

    Returns ``(lower, width, steps_run)``: the exact probability lies in
    ``[lower, lower + width]`` (``width`` apart, so that a width far below the
    probability's last digit still shows). ``mass`` and ``spare`` are zeroed work
    arrays of ``num_cells`` floats.
    """
    num_cells = policy.shape[0]
    if start == destination:
        return 1.0, 0.0, 0
    active = np.empty(num_cells, dtype=np.uint32)
    following = np.empty(num_cells, dtype=np.uint32)
    listed = np.zeros(num_cells, dtype=np.bool_)
    bounded = generating.shape[0] == num_cells
    arrived, dropped = 0.0, 0.0
    mass[start] = 1.0
    active[0] = start
    count = 1
    step = 0
    while step < steps and count > 0:
        if step % 16 == 0:
            left, tail = 0.0, 0.0
            shrink = np.exp(-(steps - step) * log_growth) if bounded else 1.0
            for position in range(count):
                cell = active[position]
                left += mass[cell]
                tail += mass[cell] * (generating[cell] * shrink if bounded else 1.0)
            tail = min(tail, left)
            if tail + dropped <= tolerance:
                for position in range(count):
                    mass[active[position]] = 0.0
                return arrived + left - tail, tail + dropped, step
        step += 1
        next_count = 0
        for position in range(count):
            cell = active[position]
            weight = mass[cell]
            mass[cell] = 0.0
            move = policy[cell]
            spare[cell] += stay_probability * weight
            if not listed[cell]:
                listed[cell] = True
                following[next_count] = cell
                next_count += 1
            for direction in range(4):
                probability = weights[move, direction]
                target = neighbours[cell, direction]
                if probability == 0.0:
                    continue
                if target == destination:
                    arrived += probability * weight
                    continue
                spare[target] += probability * weight
                if not listed[target]:
                    listed[target] = True
                    following[next_count] = target
                    next_count += 1
        count = 0
        for position in range(next_count):
            cell = following[position]
            listed[cell] = False
            if spare[cell] < negligible:
                dropped += spare[cell]
                spare[cell] = 0.0
            else:
                active[count] = cell
                count += 1
        mass, spare = spare, mass
    for position in range(count):  # the mass left did not arrive in time
        mass[active[position]] = 0.0
    return arrived, dropped, step
