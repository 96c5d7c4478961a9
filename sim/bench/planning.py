"""Planning benchmarks: model build plus exact solve on random N x N maps, and the peers.

Maps: ``random_map(N, seed)``, 20% obstacles and 10% crowded cells drawn independently
per cell with ``numpy.random.default_rng(seed)``; the destination in the bottom-right
corner, the start the free cell nearest the top-left corner that can reach it.

Measured: plan time = ``GridMDP(map)`` + ``solve(mdp, objective)``, the fastest of a few
runs inside this warm process (the compiled kernels are warmed up first), and the peak
memory of one more run by ``tracemalloc``. The peers (``navexplain.sim.bench.peers``) plan the same
MDP; their chosen moves are checked against our Q-values.
"""

from __future__ import annotations

import time
import tracemalloc
from collections.abc import Iterator

import numpy as np
from navexplain.planning import CellKind, GridMap, GridMDP, Objective, solve
from navexplain.sim.bench import BenchOptions, Row, verdict

__all__ = ["GOALS", "MEMORY_GOAL_MIB", "TITLE", "plan_once", "random_map", "rows"]

TITLE = "plan time = GridMDP build + exact solve (residual <= 1e-10), random N x N maps"

#: (N, objective) -> plan-time goal in seconds, from the issue.
GOALS = {(200, "shortest"): 0.02, (500, "shortest"): 0.2, (500, "safest"): 2.0,
         (1000, "shortest"): 1.5}
#: Peak-memory goal at N = 1000, in MiB.
MEMORY_GOAL_MIB = 512
OBSTACLE_SHARE, CROWDED_SHARE = 0.2, 0.1
_OBJECTIVES = (Objective.SHORTEST, Objective.SAFEST)


def random_map(size: int, seed: int) -> GridMap:
    """A seeded random ``size`` x ``size`` map (see the module docstring)."""
    rng = np.random.default_rng(seed)
    draw = rng.random((size, size))
    kinds = np.full((size, size), CellKind.CORRIDOR, dtype=np.uint8)
    kinds[draw < OBSTACLE_SHARE + CROWDED_SHARE] = CellKind.CROWDED
    kinds[draw < OBSTACLE_SHARE] = CellKind.OBSTACLE
    kinds[-1, -1] = CellKind.DESTINATION
    kinds[0, 0] = CellKind.START
    distances = GridMDP(GridMap(kinds.copy())).distances_to_destination().reshape(size, size)
    if distances[0, 0] < 0:  # the corner is cut off: start from the nearest reachable cell
        rows, cols = np.nonzero(distances >= 0)
        nearest = int(np.argmin(rows + cols))
        kinds[0, 0] = CellKind.CORRIDOR
        kinds[rows[nearest], cols[nearest]] = CellKind.START
    return GridMap(kinds, name=f"random-{size}-seed-{seed}",
                   description=f"random {size}x{size}: 20% obstacles, 10% crowded")


def plan_once(grid_map: GridMap, objective: Objective, kernel: bool | None = None):
    """Build the MDP and solve it; returns ``(seconds, plan)``."""
    started = time.perf_counter()
    plan = solve(GridMDP(grid_map), objective, kernel=kernel)
    return time.perf_counter() - started, plan


def _repeats(size: int, options: BenchOptions) -> int:
    """Runs per measurement: more for small maps, whose times are short and noisy."""
    if options.repeat is not None:
        return options.repeat
    return 5 if size <= 200 else 3 if size <= 500 else 1


def _peak_mib(grid_map: GridMap, objective: Objective) -> float:
    """Peak traced memory (NumPy and Python allocations) of one build and solve, in MiB."""
    tracemalloc.start()
    try:
        plan_once(grid_map, objective)
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def _goal(size: int, objective: Objective, seconds: float, peak: float) -> str:
    """The goal text of a row, with met / missed."""
    parts = []
    limit = GOALS.get((size, objective.value))
    if limit is not None:
        parts.append(f"< {limit:g} s: {verdict(seconds < limit)}")
    if size == 1000 and objective is Objective.SHORTEST:
        parts.append(f"< {MEMORY_GOAL_MIB} MiB: "
                     f"{verdict(peak < MEMORY_GOAL_MIB)}")
    return "; ".join(parts)


def _warm_up() -> None:
    """Compile (or load from cache) the kernels, so no row pays Numba's start-up."""
    for objective in _OBJECTIVES:
        plan_once(random_map(12, 0), objective, kernel=True)


def rows(options: BenchOptions) -> Iterator[Row]:
    """Our plan times and memory for every size and objective, then the peers'."""
    started = time.perf_counter()
    _warm_up()
    yield Row("warm-up", "12x12", time.perf_counter() - started,
              note="import and compile (or load cached) Numba kernels, once per process")
    if options.peers:
        from navexplain.sim.bench import peers

        yield from peers.availability()
    for size in options.sizes:
        grid_map = random_map(size, options.seed)
        for objective in _OBJECTIVES:
            runs = [plan_once(grid_map, objective) for _ in range(_repeats(size, options))]
            times = [seconds for seconds, _ in runs]
            plan = runs[-1][1]
            del runs
            peak = _peak_mib(grid_map, objective)
            seconds = min(times)
            free = int(plan.mdp.free.sum())
            reachable = int(np.isfinite(plan.values).sum())
            yield Row(f"navexplain {objective.value}", f"{size}x{size}", seconds, peak,
                      _goal(size, objective, seconds, peak),
                      f"best of {len(times)}; {reachable} of {free} free cells reach D; "
                      f"V(start) {plan.values[plan.mdp.start]:.6g}; "
                      f"error <= {plan.error_bound:.1e} (relative)")
            if options.peers:
                yield from peers.compare(plan, seconds, options)
