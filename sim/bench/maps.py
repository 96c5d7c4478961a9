"""The benchmark's map kinds, shared by ``navexplain bench`` and the planning tests.

Every map is ``size`` x ``size`` with the destination in the bottom-right corner and the
start near the top-left corner (``band``: the top-right), and each kind stresses the
solver in its own way:

- ``random``: 20% obstacles and 10% crowded cells drawn independently per cell with
  ``numpy.random.default_rng(seed)``; the start is the free cell nearest the top-left
  corner that can reach the destination (a destination walled in by obstacles gets the
  last row and column next to it opened until it is not).
- ``open``: no obstacles, nothing crowded. Many moves tie exactly (by symmetry), which
  makes greedy sweeps cycle.
- ``maze``: a perfect maze by the recursive backtracker (randomised depth-first search,
  seeded): corridors one cell wide between walls, one path between any two cells, so
  routes are long and wind back and forth.
- ``band``: an open floor crossed by a crowded band over the middle fifth of the rows,
  with a gap of one tenth of the width at the left edge: the shortest route goes
  straight through the band, the safest round it through the gap, far from the
  straight line.

``make_map(kind, size, seed)`` builds any of them; ``KINDS`` lists the kinds.
"""

from __future__ import annotations

import numpy as np
from navexplain.planning import CellKind, GridMap, GridMDP

__all__ = ["KINDS", "make_map"]

#: The map kinds, in the order the benchmark runs them.
KINDS = ("random", "open", "maze", "band")
OBSTACLE_SHARE, CROWDED_SHARE = 0.2, 0.1


def make_map(kind: str, size: int, seed: int = 0) -> GridMap:
    """The ``size`` x ``size`` map of ``kind`` (one of ``KINDS``); ``seed`` for random draws."""
    if size < 3:
        raise ValueError(f"maps need a size of at least 3, got {size}")
    builders = {"random": _random_kinds, "open": _open_kinds, "maze": _maze_kinds,
                "band": _band_kinds}
    if kind not in builders:
        raise ValueError(f"unknown map kind '{kind}'; expected one of {', '.join(KINDS)}")
    kinds, description = builders[kind](size, np.random.default_rng(seed))
    suffix = f"-seed-{seed}" if kind in ("random", "maze") else ""
    return GridMap(kinds, name=f"{kind}-{size}{suffix}", description=description)


def _random_kinds(size: int, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """Independent draws per cell; the start moved to a cell that can reach D if need be."""
    draw = rng.random((size, size))
    kinds = np.full((size, size), CellKind.CORRIDOR, dtype=np.uint8)
    kinds[draw < OBSTACLE_SHARE + CROWDED_SHARE] = CellKind.CROWDED
    kinds[draw < OBSTACLE_SHARE] = CellKind.OBSTACLE
    kinds[-1, -1] = CellKind.DESTINATION
    kinds[0, 0] = CellKind.START
    distances = GridMDP(GridMap(kinds.copy())).distances_to_destination().reshape(size, size)
    reach = 1
    while (reach < 2 * size
           and np.count_nonzero(distances >= 0) < np.count_nonzero(draw >= OBSTACLE_SHARE) // 2):
        # The corner is walled in (one map in 25 draws obstacles on both its neighbours;
        # seed 0 at 3000x3000 did): open the last row and column next to it, a cell
        # more each time, until the destination joins the floor.
        kinds[-1, -1 - reach:-1][kinds[-1, -1 - reach:-1] == CellKind.OBSTACLE] = (
            CellKind.CORRIDOR)
        kinds[-1 - reach:-1, -1][kinds[-1 - reach:-1, -1] == CellKind.OBSTACLE] = (
            CellKind.CORRIDOR)
        reach *= 2
        distances = GridMDP(GridMap(kinds.copy())).distances_to_destination().reshape(size,
                                                                                       size)
    if distances[0, 0] < 0:  # the corner is cut off: start from the nearest reachable cell
        rows, cols = np.nonzero(distances >= 0)
        nearest = int(np.argmin(rows + cols))
        kinds[0, 0] = CellKind.CORRIDOR
        kinds[rows[nearest], cols[nearest]] = CellKind.START
    return kinds, f"random {size}x{size}: 20% obstacles, 10% crowded"


def _open_kinds(size: int, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """Nothing but corridor between the corners."""
    kinds = np.full((size, size), CellKind.CORRIDOR, dtype=np.uint8)
    kinds[0, 0], kinds[-1, -1] = CellKind.START, CellKind.DESTINATION
    return kinds, f"open floor {size}x{size}: no obstacles"


def _maze_kinds(size: int, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """Recursive backtracker on the cells of even row and column; walls between them.

    Maze cell ``(i, j)`` is grid cell ``(2i, 2j)``; carving from one to a neighbour opens
    the grid cell between them. An explicit stack replaces recursion (250 000 maze cells
    at 1000x1000). With an even ``size`` the last row and column stay wall; the
    destination is the maze cell nearest the bottom-right corner.
    """
    cells = (size + 1) // 2
    kinds = np.full((size, size), CellKind.OBSTACLE, dtype=np.uint8)
    visited = np.zeros((cells, cells), dtype=bool)
    steps = ((-1, 0), (1, 0), (0, 1), (0, -1))
    stack = [(0, 0)]
    visited[0, 0] = True
    kinds[0, 0] = CellKind.CORRIDOR
    choices = rng.random(cells * cells)  # one draw per carving step, drawn in advance
    draw = 0
    while stack:
        row, col = stack[-1]
        open_steps = [(d_row, d_col) for d_row, d_col in steps
                      if 0 <= row + d_row < cells and 0 <= col + d_col < cells
                      and not visited[row + d_row, col + d_col]]
        if not open_steps:
            stack.pop()
            continue
        d_row, d_col = open_steps[int(choices[draw] * len(open_steps))]
        draw += 1
        new_row, new_col = row + d_row, col + d_col
        visited[new_row, new_col] = True
        kinds[2 * row + d_row, 2 * col + d_col] = CellKind.CORRIDOR
        kinds[2 * new_row, 2 * new_col] = CellKind.CORRIDOR
        stack.append((new_row, new_col))
    kinds[0, 0] = CellKind.START
    kinds[2 * (cells - 1), 2 * (cells - 1)] = CellKind.DESTINATION
    return kinds, f"maze {size}x{size}: recursive backtracker"


def _band_kinds(size: int, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """A crowded band over rows [2/5, 3/5) of the height, open at the left tenth."""
    kinds = np.full((size, size), CellKind.CORRIDOR, dtype=np.uint8)
    top, bottom = 2 * size // 5, max(2 * size // 5 + 1, 3 * size // 5)
    gap = max(1, size // 10)
    kinds[top:bottom, gap:] = CellKind.CROWDED
    kinds[0, -1], kinds[-1, -1] = CellKind.START, CellKind.DESTINATION
    return kinds, f"crowded band {size}x{size}: the safe way round is at the left edge"
