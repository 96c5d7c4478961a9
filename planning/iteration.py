"""What the solver and the statistics share: slip tables, kernel switch, iteration loop.

``slip_tables`` flattens a transition model into the arrays the compiled kernels read;
``use_kernel`` decides by map size whether to use them; ``positions`` and
``renumbered_table`` number cells in a sweep order; ``lagged_then_windowed`` runs
Gauss-Seidel sweeps (lagged, then in the windows of ``window_bounds``) until the
residual, the stopping rule's certificate, meets a bound: the schedule of both the
solver and the policy evaluation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from navexplain.planning.mdp import MOVES, SlipKind, TransitionModel

__all__ = [
    "KERNEL_MIN_CELLS",
    "LAGGED_BLOWUP",
    "LAGGED_NEAR_FALL",
    "LAGGED_PATIENCE",
    "LAGGED_SWEEPS_PER_CHECK",
    "MAX_WINDOWED_PASSES",
    "OPEN_FLOOR_EDGES",
    "RENUMBER_BELOW",
    "ROUND_OFF",
    "WINDOWED_BELOW",
    "WINDOW_LEVELS",
    "WINDOW_PASSES",
    "SlipTables",
    "in_grid_order",
    "lagged_then_windowed",
    "level_width",
    "positions",
    "reaches_beyond_windows",
    "renumbered_table",
    "slip_tables",
    "use_kernel",
    "window_bounds",
    "windows_first",
]

#: Maps with at least this many cells use the compiled kernels (Numba); smaller maps
#: never import Numba, so they start fast.
KERNEL_MIN_CELLS = 1024
#: Lagged sweeps (see ``kernels``) run ``LAGGED_SWEEPS_PER_CHECK`` between residual
#: checks and stop after ``LAGGED_PATIENCE`` checks without a new minimum: near exact
#: ties they settle into a cycle a little off the fixed point, and checking often keeps
#: the sweeps spent in it few (on a 600x600 open floor, half of an 8 s solve went on
#: 256 sweeps of the cycle with 64 sweeps a check). Demanding that the residual halve
#: gave up on slow starts (the safest objective on random maps: 30, 40, 40, 30, ...).
LAGGED_PATIENCE, LAGGED_SWEEPS_PER_CHECK = 3, 16
#: Windowed sweeps take over from lagged ones that no longer cut a residual that has
#: been below this (absolute, in steps of cost): on a 1000x1000 open floor the lagged
#: sweeps went from 0.1 to a cycle at 0.1 in 200 sweeps (3.7 s), where windows settle
#: everything in 125 sweeps' worth of cell updates (1 s); far from the fixed point (the
#: safest objective on crowded maps, residuals of 10 and more) windows crawl and
#: lagged sweeps do better.
WINDOWED_BELOW = 1.0
#: Below ``WINDOWED_BELOW`` the lagged sweeps go on only while no two checks in a row
#: fail to cut the residual at least this much: windows gain a factor of 10 in about 10
#: sweeps' worth of updates; lagged sweeps that merely halved it in 16 (the expected
#: crowded entries from 0 on a random 1000x1000 map) took 0.9 s where windows took 0.2.
LAGGED_NEAR_FALL = 0.1
#: The solver's cells are renumbered by their values (``renumber`` of
#: ``lagged_then_windowed``) at the first lagged check at most this residual (absolute,
#: in steps of cost): there the values know where slips lead, and their order is worth
#: following. Random maps, safest: at 1000x1000 the first check (3.3; 57 -> 41 sweeps);
#: at 3000x3000 the third (4.4, after 47: renumbered at 47 the solve took 25.6 s, at
#: 4.4 18.0 s, not at all 21.4 s); 700x700 maps with 1-30 % of the cells crowded: the
#: same or one check fewer; the balanced objective (crowd weight 1): no change.
RENUMBER_BELOW = 10.0
#: A lagged check above this many times the start's residual ends the lagged sweeps at
#: once (the windows start from the start): they amplify a transient there. The policy
#: evaluation of the band's shortest route, started from its exact expected steps and
#: E[crowded] = 0: 3.8e-4 (relative), 0.11, 0.16, then the windows from the start; the
#: solver's largest rise that went on to converge lagged: 0.9 to 10 (random 3000x3000).
LAGGED_BLOWUP = 100.0
#: Breadth-first levels per window of ``windowed_sweeps`` and the most passes per
#: window between residual checks. Measured on 1000x1000 open floors: 8-16 levels and
#: 10-30 passes change little; 2 levels need 3 times the work.
WINDOW_LEVELS, WINDOW_PASSES = 16, 30
#: The most passes of windowed sweeps (a bound on a run that round-off or a cycle
#: keeps from the tolerance; the benchmark's 1000x1000 cases took at most 30).
MAX_WINDOWED_PASSES = 1000
#: ``windows_first``: a map counts as an open floor where its irregular cells (a blocked
#: direction, or neighbours that cost differently to enter) number at most this many
#: times its side, the square root of its cells: they lie along a few lines (the map's
#: edges: 4; the band map's edges and crowd: 6), not scattered over the floor (1 % of
#: the cells crowded or obstacles: 35 at 700x700, where lagged sweeps took 84-87 sweeps
#: against 93-134 windowed sweeps' worth from the start).
OPEN_FLOOR_EDGES = 16
#: Round-off in units of the largest value: the residual below which the iteration
#: may stop short of the tolerance when it no longer falls (64 ulps).
ROUND_OFF = 64 * np.finfo(np.float64).eps
_SIDEWAYS = (SlipKind.INTENDED, SlipKind.LEFT, SlipKind.RIGHT, SlipKind.BACK)


class SlipTables(NamedTuple):
    """The slip model as arrays for the compiled kernels.

    Attributes:
        weights: ``(4, 4)``; ``weights[a, m]`` is the probability that intended move
            ``a`` goes in direction ``m`` (both index ``MOVES``).
        stay_probability: probability of staying put.
    """

    weights: np.ndarray
    stay_probability: float


def slip_tables(transition_model: TransitionModel) -> SlipTables:
    """The ``SlipTables`` of a transition model (any success probability and weights)."""
    weights = np.zeros((4, 4))
    for move, action in enumerate(MOVES):
        for slip in _SIDEWAYS:
            weights[move, MOVES.index(slip.direction(action))] += transition_model.probability(
                slip)
    return SlipTables(weights, transition_model.probability(SlipKind.STAY))


def use_kernel(cells: int, kernel: bool | None = None) -> bool:
    """Whether a map of ``cells`` cells uses the compiled kernels.

    Forced by ``kernel``, else by size (``KERNEL_MIN_CELLS``): the one rule for the
    solver, the statistics and ``GridMDP``'s tables.
    """
    return cells >= KERNEL_MIN_CELLS if kernel is None else bool(kernel)


def window_bounds(count: int, level_width: float, levels: float = WINDOW_LEVELS) -> np.ndarray:
    """Bounds of the windows of ``windowed_sweeps`` over cells ``1 .. count - 1``.

    Window ``k`` runs from ``bounds[k]`` to ``bounds[k + 2]``: consecutive windows
    overlap by half and each holds ``levels`` breadth-first levels' worth of cells,
    ``level_width`` being the mean number of cells per level (cells reached over
    levels). Windows count levels rather than values: a step into a crowd costs 101
    for the safest objective, so a band of values 16 wide can hold a single level
    there, and windows that thin gain nothing over plain sweeps.
    """
    half = max(1, round(levels * level_width / 2))
    return np.append(np.arange(1, count, half), [count, count]).astype(np.int64)


def reaches_beyond_windows(neighbours: np.ndarray, bounds: np.ndarray) -> bool:
    """Whether some cell has a neighbour numbered more than a window's length after it.

    ``neighbours``: the table in sweep order; ``bounds`` from ``window_bounds``. Where
    the values jump between neighbours (the safest objective in and around crowds: a
    step out of a crowd costs 101) a neighbour can lie windows beyond its cell, and the
    windowed sweeps lag such neighbours (``lag_beyond`` of ``kernels.windowed_sweeps``);
    with unit costs neighbours differ by a level or two and none does (measured on the
    benchmark's maps, shortest objective: none; safest: 0 to 4 % of the cells).
    """
    from navexplain.planning import kernels

    return kernels.numbered_beyond(neighbours, int(bounds[min(2, bounds.size - 1)] - bounds[0]))


def windows_first(neighbours: np.ndarray, entry_cost: np.ndarray) -> bool:
    """Whether the windowed sweeps should start at once, without lagged sweeps first.

    Yes on open floors: where the irregular cells, those with a blocked direction or
    with neighbours that differ in what they cost to enter, are at most
    ``OPEN_FLOOR_EDGES`` times the map's side. There moves tie exactly or
    nearly, and the lagged sweeps cycle a little off the fixed point before they give
    way (16-32 sweeps on a 1000x1000 open floor, 0.4 s of a 1.4 s solve; on the band
    map, safest, 96 sweeps stalled at a residual of 10-20, where windows from the start
    took 141 sweeps' worth in all against 96 + 78), while the windows take their fast
    path in nearly every cell. Elsewhere the lagged sweeps come first: among scattered
    crowds windows from the start crawl (700x700 maps, safest, 1 %, 3 %, 10 % and 30 %
    of the cells crowded: 134, 182, 330 and 419 windowed sweeps' worth against 87, 64,
    55 and 64 lagged ones), and between obstacles the lagged sweeps converge alone (20 %
    obstacles: 45 sweeps). The policy evaluations follow the same rule: on the band map
    their lagged sweeps amplify the error of the expected crowded entries started from
    0 (relative residual 6.5e-5, 4e-4, 0.15 on the safest route at 1000x1000: 0.45 s
    lost before the windows start from the start again). ``neighbours`` and
    ``entry_cost`` in one numbering, grid or sweep order (a blocked direction is the
    cell itself).
    """
    from navexplain.planning import kernels

    most = int(OPEN_FLOOR_EDGES * np.sqrt(neighbours.shape[0]))
    return kernels.irregular_cells(neighbours, entry_cost, most) <= most


def level_width(distances: np.ndarray) -> float:
    """Mean cells per breadth-first level, from the distances (-1 where unreachable).

    Counted, not gathered: a copy of the reached distances took 0.2 s at 3000x3000.
    """
    return np.count_nonzero(distances >= 0) / (1.0 + max(int(distances.max(initial=0)), 0))


def in_grid_order(rows: np.ndarray, rank: np.ndarray) -> np.ndarray:
    """Rows numbered in sweep order back in grid order: ``out[cell] = rows[rank[cell]]``.

    ``rank[cell]`` is the cell's number, -1 for a cell left out; ``rows`` holds one row
    per numbered cell and one more, its last, for the cells left out (``inf``): -1
    takes it. A gather along the first axis (``np.take``) instead of assigning rows at
    fancy indices: a quarter of the time for a 4-million-cell map.
    """
    return np.take(rows, rank, axis=0)


def positions(order: np.ndarray, count: int) -> np.ndarray:
    """``position[order[i]] = i`` over ``count`` entries, -1 where ``order`` leaves one out."""
    position = np.full(count, -1, dtype=np.int32)
    position[order] = np.arange(order.size, dtype=np.int32)
    return position


def renumbered_table(neighbours: np.ndarray, order: np.ndarray,
                     position: np.ndarray) -> np.ndarray:
    """The rows ``order`` of the neighbour table ``neighbours``, renumbered in that order.

    ``position``: the inverse of ``order`` (``positions``); a direction towards a cell it
    leaves out counts as blocked (``kernels.renumbered_neighbours``). From the grid's
    table, or from one already in a sweep order (its rows nearly in the new order, so
    read almost in sequence: 8 ms against 45 from the grid's at 1000x1000). Unsigned, as
    the kernels read it best (see ``kernels``).
    """
    from navexplain.planning import kernels

    table = np.empty((order.size, 4), dtype=np.uint32)
    kernels.renumbered_neighbours(neighbours, order, position, table)
    return table


def lagged_then_windowed(lagged, windowed, residual, tolerance: float, values: np.ndarray,
                         round_off=lambda: 0.0, patience: int = 4,
                         lagged_first: bool = True, renumber=None) -> float:
    """Converge with lagged sweeps while they make progress, then with windowed ones.

    ``lagged(change_tolerance, max_sweeps)`` runs lagged sweeps (see ``kernels``);
    ``windowed(change_tolerance, max_passes)`` one pass of windowed sweeps over the whole
    order. Lagged sweeps run ``LAGGED_SWEEPS_PER_CHECK`` at a time and give way to the
    windows once they stall (``LAGGED_PATIENCE`` checks without a new minimum) or, once
    a check has been below ``WINDOWED_BELOW``, as soon as two checks in a row there do
    not cut it by ``LAGGED_NEAR_FALL``: close to the fixed point windows gain more; and
    at once after a check above ``LAGGED_BLOWUP`` times the start's residual. The
    start's residual does not count as close: the solver starts above the optimum, from
    smooth values 50 % off whose residual is below 1 (random 3000x3000: 0.9, then 10, 5,
    2, 0.5, 1e-2, ...; counted as close, it handed over to the windows after 10 and 5,
    and they took 27 s where the lagged sweeps take 7).
    Traces (residual per check of 16): open floor 1000x1000 0.1 (start), 2, 2, 0.3,
    0.8, then 0.1 for ever (exact ties), 2000x2000 0.1, 10, 3, 2; maze 0.1, 3e-11;
    random 1000x1000 0.3, 1e-2, 5e-9, 2000x2000 0.3, 0.6, 4e-4, 9e-10 (one bad check:
    windows from there took 15 s, the lagged sweeps 3 s); random safest 30, 40, 40, 30,
    ..., 2, 1e-5, 5e-11 (far from the fixed point windows crawl: this one stays lagged).

    ``lagged_first=False`` skips the lagged sweeps: the windows start at once (for the
    solver on open floors, see ``windows_first``).

    ``renumber()``, if given, is called once, after the first lagged check at most
    ``RENUMBER_BELOW`` and below the start's residual: it numbers the cells anew by
    their values and returns the array the sweeps update from then on (the start is not
    needed again: a check has improved on it). For the solver on crowded maps, whose
    first order, from costs that leave out where slips lead, is off where the values
    are (random 1000x1000, safest: 57 -> 41 sweeps; 300x300: a quarter fewer).

    ``values``: the array the sweeps update in place; where no lagged check improved on
    the start's residual, the windows start from the start's values (on a 2000x2000
    open floor one check took the start's 0.1 to 5, and windows from there stayed at 0.6
    for 100 passes: 41 s, against 5.6 s from the start). Only the start is kept: on the
    band's safest route the residual rises and falls (10, 7, 8, 10, 10) and the last
    values are the better start, whatever their residual says.

    The lagged sweeps stop once no value changes by half the tolerance or by
    ``round_off()`` (the residual that round-off of the current values alone can
    leave), whichever is more, and a check at or below ``round_off()`` ends the
    iteration: random 3000x3000, safest, values up to 1.3e4, 64 ulps of them 1.9e-10
    against the tolerance of 1e-10; there the residual went 6e-11, 1e-10, 1.4e-10,
    9e-11, ... sweep after sweep, and the last 16 sweeps (2.5 s) only shuffled it.

    The windows run until the residual is at most ``tolerance``. Their residual is not
    monotone (0.4, 2, 0.7, 1, 0.5 in the first passes on an open floor), so they stop
    early only at round-off: ``patience`` passes without a new smallest residual once it
    is below ``round_off()``, or after ``MAX_WINDOWED_PASSES``. Returns the last
    residual: above ``tolerance`` only then, and callers state it in their error bounds.
    """
    reached = start = residual()
    smallest, stalled, slow = np.inf, 0, 0  # smallest: of the checks, not the start
    swept_lagged = lagged_first and reached > tolerance
    started = values.copy() if swept_lagged else values
    while swept_lagged and reached > tolerance:
        floor = round_off()
        lagged(max(tolerance / 2, floor), LAGGED_SWEEPS_PER_CHECK)
        current = residual()
        near = min(smallest, current) <= WINDOWED_BELOW
        slow = slow + 1 if near and current >= reached * LAGGED_NEAR_FALL else 0
        stalled = 0 if current < smallest else stalled + 1
        reached, smallest = current, min(smallest, current)
        if current <= floor:  # as small as the arithmetic allows: done
            return current
        if stalled >= LAGGED_PATIENCE or slow >= 2 or current > LAGGED_BLOWUP * start:
            break
        if renumber is not None and tolerance < current <= RENUMBER_BELOW and current < start:
            values, started, renumber = renumber(), None, None  # the start is not needed
    if swept_lagged and start < smallest:  # no check improved on the start: start again
        values[...] = started
        reached = residual()  # the start's again, and what the callers read with it
    del started
    best, stalled = reached, 0
    for _ in range(MAX_WINDOWED_PASSES):
        if reached <= tolerance or (stalled >= patience and best <= round_off()):
            break
        windowed(reached / 4, WINDOW_PASSES)
        reached = residual()
        best, stalled = (reached, 0) if reached < best else (best, stalled + 1)
    return reached
