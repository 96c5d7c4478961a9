"""The grid navigation MDP of the paper (section III-A), with its slip transition model.

Description:
    The robot stands in a free cell and picks one of four moves; at the destination its
    only action is ``stop``, which is absorbing and free.

Actions:
    ``NORTH`` (row - 1), ``SOUTH`` (row + 1), ``EAST`` (col + 1), ``WEST`` (col - 1), and
    ``STOP`` at the destination only.

Transitions:
    A move reaches the intended neighbour with probability ``success_probability`` (0.8);
    the rest, ``1 - success_probability``, is split between staying put and slipping to
    the neighbour on the left, on the right or behind (relative to the intended move), by
    the weights of ``TransitionModel`` (equal by default: 0.05 each). A move into an
    obstacle or off the map leaves the robot where it is: that mass goes to "stay".

Costs (the paper's negated rewards), charged on every step ``(state, action, next_state)``
with ``state`` not the destination:
    R1 distance: 1 per step (a step that slips in place still costs 1);
    R2 safety: 1 per step whose ``next_state`` is a crowded cell.
    The objectives weigh them as ``R1 + crowd_weight * R2`` (see ``Objective``).

Termination:
    The destination absorbs; undiscounted (discount 1) stochastic shortest path.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from navexplain.planning.maps import GridMap

__all__ = [
    "MOVES",
    "Action",
    "GridMDP",
    "Objective",
    "SlipKind",
    "Transition",
    "TransitionModel",
]


class Action(enum.IntEnum):
    """The robot's actions; the value indexes the last axis of Q-value arrays."""

    NORTH = 0
    SOUTH = 1
    EAST = 2
    WEST = 3
    STOP = 4

    @property
    def word(self) -> str:
        """The lower-case name, e.g. ``"north"``."""
        return self.name.lower()

    @property
    def delta(self) -> tuple[int, int]:
        """The ``(row, col)`` change of the intended move."""
        return _DELTAS[self]

    @property
    def left(self) -> Action:
        """The move 90 degrees counter-clockwise (north -> west)."""
        return _LEFT[self]

    @property
    def right(self) -> Action:
        """The move 90 degrees clockwise (north -> east)."""
        return _RIGHT[self]

    @property
    def back(self) -> Action:
        """The opposite move (north -> south)."""
        return _RIGHT[_RIGHT[self]]

    @classmethod
    def parse(cls, text: str) -> Action:
        """The action named ``text`` (case-insensitive; ``n``/``s``/``e``/``w`` accepted)."""
        word = text.strip().lower()
        for action in cls:
            if word == action.word or (action in MOVES and word == action.word[0]):
                return action
        raise ValueError(f"unknown action '{text}'; expected north, south, east, west or stop")


#: The four moves, in the order of the Q-value arrays' columns.
MOVES = (Action.NORTH, Action.SOUTH, Action.EAST, Action.WEST)
_DELTAS = {Action.NORTH: (-1, 0), Action.SOUTH: (1, 0), Action.EAST: (0, 1),
           Action.WEST: (0, -1), Action.STOP: (0, 0)}
_RIGHT = {Action.NORTH: Action.EAST, Action.EAST: Action.SOUTH, Action.SOUTH: Action.WEST,
          Action.WEST: Action.NORTH, Action.STOP: Action.STOP}
_LEFT = {value: key for key, value in _RIGHT.items()}


class SlipKind(enum.Enum):
    """Where a move ends, relative to its intended direction."""

    INTENDED = "intended"
    STAY = "stay"
    LEFT = "left"
    RIGHT = "right"
    BACK = "back"

    def direction(self, action: Action) -> Action | None:
        """The move actually made when ``action`` ends this way (None for staying put)."""
        return {SlipKind.INTENDED: action, SlipKind.STAY: None, SlipKind.LEFT: action.left,
                SlipKind.RIGHT: action.right, SlipKind.BACK: action.back}[self]


class Objective(enum.Enum):
    """The planning objectives and their default crowd weight (the weight of R2)."""

    SHORTEST = "shortest"
    SAFEST = "safest"
    BALANCED = "balanced"

    @property
    def default_crowd_weight(self) -> float:
        """Minimise ``E[R1 + w * R2]`` with this ``w``: 0, 100 (crowds dominate) or 1."""
        return {"shortest": 0.0, "safest": 100.0, "balanced": 1.0}[self.value]

    @property
    def phrase(self) -> str:
        """The objective in words, as the paper's answers use it: "the shortest route"."""
        return {"shortest": "the shortest route", "safest": "the safest route",
                "balanced": "the shortest and safest route"}[self.value]

    @classmethod
    def parse(cls, text: str) -> Objective:
        """The objective named ``text``, case-insensitive."""
        try:
            return cls(text.strip().lower())
        except ValueError:
            raise ValueError(f"unknown objective '{text}'; expected one of: "
                             f"{', '.join(o.value for o in cls)}") from None


class Transition(NamedTuple):
    """One outcome of a step: where it ends, with what probability, and how."""

    next_state: int
    probability: float
    slip: SlipKind


@dataclass(frozen=True)
class TransitionModel:
    """The slip model: success probability and how the rest is split.

    Attributes:
        success_probability: probability of reaching the intended neighbour.
        stay_weight, left_weight, right_weight, back_weight: relative weights of the
            other outcomes; ``1 - success_probability`` is divided in these proportions.
    """

    success_probability: float = 0.8
    stay_weight: float = 1.0
    left_weight: float = 1.0
    right_weight: float = 1.0
    back_weight: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 < self.success_probability <= 1.0:
            raise ValueError(f"success_probability must be in (0, 1], got "
                             f"{self.success_probability}")
        weights = (self.stay_weight, self.left_weight, self.right_weight, self.back_weight)
        if min(weights) < 0 or (sum(weights) == 0 and self.success_probability < 1):
            raise ValueError(f"slip weights must be non-negative and not all zero, got {weights}")

    def probability(self, slip: SlipKind) -> float:
        """The probability of an outcome before obstacles are taken into account."""
        if slip is SlipKind.INTENDED:
            return self.success_probability
        weights = {SlipKind.STAY: self.stay_weight, SlipKind.LEFT: self.left_weight,
                   SlipKind.RIGHT: self.right_weight, SlipKind.BACK: self.back_weight}
        total = sum(weights.values())
        return 0.0 if total == 0 else (1.0 - self.success_probability) * weights[slip] / total

    def outcome_probabilities(self) -> dict[SlipKind, float]:
        """Probability of each ``SlipKind``, in enum order; they sum to 1."""
        return {slip: self.probability(slip) for slip in SlipKind}


class GridMDP:
    """The navigation MDP of a ``GridMap`` (see the module docstring for the model).

    Attributes:
        grid_map: the map.
        transition_model: the slip model.
        neighbours: ``(num_cells, 4)`` int32 array (half the memory of int64: 64 MB at
            2000x2000); ``neighbours[c, a]`` is the cell that move ``MOVES[a]`` reaches
            from ``c``, or ``c`` itself when blocked.
        free: boolean ``(num_cells,)`` array, True on free cells (the states).
        crowded: float ``(num_cells,)`` array, 1.0 on crowded cells (R2 of entering it).
    """

    def __init__(self, grid_map: GridMap, transition_model: TransitionModel | None = None):
        self.grid_map = grid_map
        self.transition_model = transition_model or TransitionModel()
        self.free = grid_map.free_mask.ravel()
        self.crowded = grid_map.crowded_mask.ravel().astype(np.float64)
        self.destination = grid_map.destination
        self.start = grid_map.start
        self.neighbours = _neighbour_table(grid_map.free_mask)
        self._distances: np.ndarray | None = None

    @property
    def num_cells(self) -> int:
        """Number of cells, free or not (arrays are indexed by cell id)."""
        return self.grid_map.num_cells

    @property
    def unsigned_neighbours(self) -> np.ndarray:
        """``neighbours`` as uint32, the same memory: the table the compiled kernels read.

        Numba checks every signed index for being negative (to wrap it, as Python does);
        an unsigned one it uses as it is: 40 % of the windowed sweeps' time went on those
        checks (``kernels``; the lagged sweeps, whose update is dearer, gained nothing).
        """
        return self.neighbours.view(np.uint32)

    @property
    def states(self) -> np.ndarray:
        """The free cell ids, increasing."""
        return np.flatnonzero(self.free)

    def is_terminal(self, state: int) -> bool:
        """Whether ``state`` is the absorbing destination."""
        return int(state) == self.destination

    def actions(self, state: int) -> tuple[Action, ...]:
        """The actions available in ``state``: ``(STOP,)`` at the destination, else the moves."""
        return (Action.STOP,) if self.is_terminal(state) else MOVES

    def move(self, state: int, direction: Action | None) -> int:
        """The cell a move in ``direction`` reaches from ``state`` (itself when blocked)."""
        if direction is None or direction is Action.STOP:
            return int(state)
        return int(self.neighbours[int(state), direction])

    def successors(self, state: int, action: Action) -> tuple[Transition, ...]:
        """Every outcome of ``action`` in ``state``, one per slip kind with positive probability.

        Outcomes are not merged: a blocked sideways slip appears as ``Transition(state, p,
        LEFT)``, so callers can tell a bump from a plain stay. Use
        ``successor_distribution`` for the merged distribution.
        """
        if self.is_terminal(state):
            return (Transition(int(state), 1.0, SlipKind.INTENDED),)
        if action is Action.STOP:
            raise ValueError(f"stop is only available at the destination (cell "
                             f"{self.destination}), not in cell {state}")
        return tuple(
            Transition(self.move(state, slip.direction(action)), probability, slip)
            for slip, probability in self.transition_model.outcome_probabilities().items()
            if probability > 0
        )

    def successor_distribution(self, state: int, action: Action) -> dict[int, float]:
        """``next_state -> probability`` for ``action`` in ``state``; the values sum to 1."""
        distribution: dict[int, float] = {}
        for next_state, probability, _ in self.successors(state, action):
            distribution[next_state] = distribution.get(next_state, 0.0) + probability
        return distribution

    def step_cost(self, state: int, action: Action, next_state: int,
                  crowd_weight: float) -> float:
        """Cost ``R1 + crowd_weight * R2`` of one step; 0 for stopping at the destination."""
        if self.is_terminal(state):
            return 0.0
        return 1.0 + crowd_weight * float(self.crowded[int(next_state)])

    def slip_targets(self) -> tuple[tuple[np.ndarray, float], ...]:
        """For vectorised backups: ``(cells, probability)`` per outcome kind.

        ``cells`` is ``(num_cells, 4)``: for each cell and intended move, the cell that
        outcome reaches. ``sum(p * U[cells])`` over the tuple is the expectation of any
        per-cell quantity ``U`` after each move.
        """
        cell_ids = np.arange(self.num_cells)
        targets = []
        for slip, probability in self.transition_model.outcome_probabilities().items():
            if probability == 0:
                continue
            if slip is SlipKind.STAY:
                cells = np.repeat(cell_ids[:, None], 4, axis=1)
            else:
                columns = [slip.direction(action) for action in MOVES]
                cells = self.neighbours[:, columns]
            targets.append((cells, probability))
        return tuple(targets)

    def bellman_backup(self, values: np.ndarray, crowd_weight: float) -> np.ndarray:
        """Q-values ``Q[c, a] = sum_s' P(s' | c, a) (1 + w * crowded(s') + V(s'))``.

        Vectorised over all cells; rows of obstacles and the destination are meaningless
        and left to the caller (the destination's only action, stop, has Q = 0).
        """
        after = values + crowd_weight * self.crowded
        q_values = np.ones((self.num_cells, 4))
        for cells, probability in self.slip_targets():
            q_values += probability * after[cells]
        return q_values

    def distances_to_destination(self) -> np.ndarray:
        """Fewest moves from each cell to the destination (BFS); -1 where unreachable.

        Computed once (read-only); large maps use the compiled search (a 1000x1000 maze:
        1 s level by level in NumPy, 40 ms compiled).
        """
        if self._distances is None:
            from navexplain.planning.iteration import use_kernel

            if use_kernel(self.num_cells):
                self.breadth_first_order()  # fills the cache
            else:
                distances = _bfs_distances(self.neighbours, self.free, self.destination)
                distances.flags.writeable = False
                self._distances = distances
        return self._distances

    def breadth_first_order(self) -> np.ndarray:
        """The cells that reach the destination, by fewest moves to it (destination first).

        The compiled search (the kernel path's sweep order); it also fills the cache of
        ``distances_to_destination``, so a plan searches once, not once for the solver
        and once for the statistics (40 ms at 1000x1000).
        """
        from navexplain.planning import kernels

        distances = np.empty(self.num_cells, dtype=np.int64)
        order = np.empty(self.num_cells, dtype=np.int64)
        count = kernels.bfs_order(self.unsigned_neighbours, self.free, self.destination, distances,
                                  order)
        if self._distances is None:
            distances.flags.writeable = False
            self._distances = distances
        return order[:count]


def _neighbour_table(free_mask: np.ndarray, compiled: bool | None = None) -> np.ndarray:
    """``(num_cells, 4)`` cell reached by each move in ``MOVES`` order; self when blocked.

    Maps as large as the compiled kernels' (or ``compiled``) fill it in one compiled
    pass (``kernels.neighbour_table``: NumPy's slices and strided writes took 0.4 s more
    at 3000x3000); smaller ones, which never start Numba, here.
    """
    from navexplain.planning.iteration import use_kernel

    rows, cols = free_mask.shape
    if use_kernel(rows * cols, compiled):
        from navexplain.planning import kernels

        table = np.empty((rows * cols, 4), dtype=np.int32)
        kernels.neighbour_table(free_mask, table)
        return table
    ids = np.arange(rows * cols, dtype=np.int32).reshape(rows, cols)
    table = np.empty((rows, cols, 4), dtype=np.int32)
    for index, action in enumerate(MOVES):
        d_row, d_col = action.delta
        target = ids.copy()
        allowed = np.zeros_like(free_mask)
        # src: cells whose neighbour in this direction is on the map; dst: those neighbours.
        src = (slice(max(-d_row, 0), rows - max(d_row, 0)),
               slice(max(-d_col, 0), cols - max(d_col, 0)))
        dst = (slice(max(d_row, 0), rows - max(-d_row, 0)),
               slice(max(d_col, 0), cols - max(-d_col, 0)))
        allowed[src] = free_mask[dst] & free_mask[src]
        target[src] = np.where(allowed[src], ids[dst], ids[src])
        table[:, :, index] = target
    return table.reshape(rows * cols, 4)


def _bfs_distances(neighbours: np.ndarray, free: np.ndarray, source: int) -> np.ndarray:
    """Breadth-first move counts from ``source`` over free cells (moves are symmetric)."""
    distances = np.full(len(free), -1, dtype=np.int64)
    distances[source] = 0
    frontier = np.array([source])
    level = 0
    while frontier.size:
        level += 1
        candidates = np.unique(neighbours[frontier].ravel())
        candidates = candidates[distances[candidates] < 0]
        distances[candidates] = level
        frontier = candidates
    return distances

