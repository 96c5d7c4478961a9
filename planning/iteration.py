"""What the solver and the statistics share: slip tables, kernel switch, iteration loop.

``slip_tables`` flattens a transition model into the arrays the compiled kernels read;
``use_kernel`` decides by map size whether to use them; ``converge`` runs Gauss-Seidel
sweeps until the Bellman residual, the stopping rule's certificate, meets a bound.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from navexplain.planning.mdp import MOVES, GridMDP, SlipKind, TransitionModel

__all__ = ["KERNEL_MIN_CELLS", "LAGGED_PATIENCE", "LAGGED_SWEEPS_PER_CHECK", "SWEEPS_PER_CHECK",
           "SlipTables", "converge", "lagged_then_plain", "slip_tables", "use_kernel"]

#: Maps with at least this many cells use the compiled kernels (Numba); smaller maps
#: never import Numba, so they start fast.
KERNEL_MIN_CELLS = 1024
#: Compiled sweeps between two residual checks. A sweep's largest change can hover at
#: round-off above a tight tolerance long after the residual is met (seen on open maps
#: from 300x300), so the iteration never sweeps blind for long.
SWEEPS_PER_CHECK = 64
#: Lagged sweeps (see ``kernels``) give way to plain ones once their residual has
#: reached no new minimum (``LAGGED_FALL`` = 1) in ``LAGGED_PATIENCE`` checks of
#: ``LAGGED_SWEEPS_PER_CHECK`` sweeps each: near exact ties they settle into a cycle a
#: little off the fixed point, and checking often keeps the sweeps spent in it few (on
#: a 600x600 open floor, half of an 8 s solve went on 256 sweeps of the cycle with 64
#: sweeps a check). Demanding that the residual halve instead gave up on slow starts
#: (the safest objective on random maps): 4-5x slower there at 500x500. Measured at
#: 500x500 and 1000x1000 against (2, 8), (2, 32), (2, 64) and (1, 8).
LAGGED_PATIENCE, LAGGED_SWEEPS_PER_CHECK = 3, 16
#: Progress of the lagged sweeps: a residual below this times the best so far.
LAGGED_FALL = 1.0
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


def use_kernel(mdp: GridMDP, kernel: bool | None) -> bool:
    """Whether to use the compiled kernels: forced by ``kernel``, else by map size."""
    return mdp.num_cells >= KERNEL_MIN_CELLS if kernel is None else bool(kernel)


def converge(sweeps, residual, tolerance: float, patience: int = 8,
             fall: float = 0.5, per_check: int = SWEEPS_PER_CHECK) -> float:
    """Sweep until ``residual()`` is at most ``tolerance``, checking every few sweeps.

    Args:
        sweeps: ``sweeps(change_tolerance, max_sweeps)`` runs Gauss-Seidel sweeps in place
            until a sweep changes no value by ``change_tolerance`` or more, or
            ``max_sweeps`` have run.
        residual: the current Bellman residual (the certificate of the stopping rule).
        tolerance: the residual to reach.
        patience: give up after this many checks in a row without progress.
        fall: progress means a residual below ``fall`` times the best so far (0.5: it
            halved; 1.0: any new minimum).
        per_check: the most sweeps between two residual checks.

    Returns:
        The last residual. It exceeds ``tolerance`` only when the iteration stalled (at
        round-off, or in a cycle): callers then finish another way or report the
        residual reached in their error bound.
    """
    change_tolerance, best, stalled = tolerance / 2, np.inf, 0
    while True:
        sweeps(change_tolerance, per_check)
        current = residual()
        if current <= tolerance:
            return current
        best, stalled = (current, 0) if current < best * fall else (best, stalled + 1)
        if stalled >= patience:
            return current
        change_tolerance /= 4


def lagged_then_plain(sweeps, residual, tolerance: float, patience: int = 16) -> float:
    """Converge with lagged sweeps while they halve the residual, then with plain ones.

    ``sweeps(lagged, change_tolerance, max_sweeps)`` runs the kernel's sweeps;
    ``patience`` is that of the plain sweeps; the rest as in ``converge``. Returns the
    last residual.
    """
    reached = converge(lambda change, most: sweeps(True, change, most), residual, tolerance,
                       patience=LAGGED_PATIENCE, fall=LAGGED_FALL,
                       per_check=LAGGED_SWEEPS_PER_CHECK)
    if reached <= tolerance:
        return reached
    return converge(lambda change, most: sweeps(False, change, most), residual, tolerance,
                    patience=patience)
