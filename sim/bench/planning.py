"""Planning benchmarks: model build plus exact solve on N x N maps of every kind, and peers.

Maps: ``navexplain.sim.bench.maps`` (``random``: 20% obstacles and 10% crowded cells
drawn independently with the run's seed; ``open``: no obstacles, many exact ties;
``maze``: a seeded recursive-backtracker maze; ``band``: a crowded band that the safest
route goes round). The destination is in the bottom-right corner.

Measured: plan time = ``GridMDP(map)`` + ``solve(mdp, objective)``, the fastest of a few
runs inside this warm process (the compiled kernels are warmed up first), and the peak
memory of one more run by ``tracemalloc`` (skipped at N >= 1000 for the kinds other than
random, where it would cost another long solve). The peers
(``navexplain.sim.bench.peers``) plan the same MDP, each in a process of its own; their
values at the start are compared with ours to 1e-9 relative and their chosen moves
are checked against our Q-values.
"""

from __future__ import annotations

import time
import tracemalloc
from collections.abc import Iterator

import numpy as np
from navexplain.planning import GridMap, GridMDP, Objective, solve
from navexplain.sim.bench import BenchOptions, Row, verdict
from navexplain.sim.bench.maps import make_map

__all__ = ["GOALS", "MEMORY_GOAL_MIB", "PEER_SPEEDUP_GOAL", "TITLE", "plan_once", "rows"]

TITLE = "MDP build + exact solve (residual <= 1e-10): random, open, maze, band maps"

#: (kind, N, objective) -> plan-time goal in seconds, from the issues (None: any kind or
#: objective).
GOALS = {("random", 200, "shortest"): 0.02, ("random", 500, "shortest"): 0.2,
         ("random", 500, "safest"): 2.0, (None, 1000, None): 1.0}
#: Peak-memory goal at N = 1000 (random, shortest), in MiB.
MEMORY_GOAL_MIB = 512
#: At N = 500 ours should solve at least this many times faster than Storm, every case.
PEER_SPEEDUP_GOAL = 50.0
_OBJECTIVES = (Objective.SHORTEST, Objective.SAFEST)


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


def _time_goal(kind: str, size: int, objective: Objective) -> float | None:
    """The plan-time goal of a case, if it has one."""
    for key in ((kind, size, objective.value), (None, size, None)):
        if key in GOALS:
            return GOALS[key]
    return None


def _goal(kind: str, size: int, objective: Objective, seconds: float,
          peak: float | None) -> str:
    """The goal text of a row, with met / missed."""
    parts = []
    limit = _time_goal(kind, size, objective)
    if limit is not None:
        parts.append(f"< {limit:g} s: {verdict(seconds < limit)}")
    if size == 1000 and kind == "random" and objective is Objective.SHORTEST and peak:
        parts.append(f"< {MEMORY_GOAL_MIB} MiB: {verdict(peak < MEMORY_GOAL_MIB)}")
    return "; ".join(parts)


def _warm_up() -> None:
    """Compile (or load from cache) the kernels, so no row pays Numba's start-up."""
    for objective in _OBJECTIVES:
        plan_once(make_map("random", 12, 0), objective, kernel=True)


def rows(options: BenchOptions) -> Iterator[Row]:
    """Our plan times and memory for every size, kind and objective, then the peers'."""
    started = time.perf_counter()
    _warm_up()
    yield Row("warm-up", "12x12", time.perf_counter() - started,
              note="import and compile (or load cached) Numba kernels, once per process")
    if options.peers:
        from navexplain.sim.bench import peers

        yield from peers.availability()
    for size in options.sizes:
        for kind in options.kinds:
            grid_map = make_map(kind, size, options.seed)
            for objective in _OBJECTIVES:
                yield from _case_rows(kind, grid_map, objective, options)


def _case_rows(kind: str, grid_map: GridMap, objective: Objective,
               options: BenchOptions) -> Iterator[Row]:
    """Our row for one map and objective, then the peers' rows."""
    size = grid_map.num_rows
    runs = [plan_once(grid_map, objective) for _ in range(_repeats(size, options))]
    times = [seconds for seconds, _ in runs]
    plan = runs[-1][1]
    del runs
    peak = _peak_mib(grid_map, objective) if size < 1000 or kind == "random" else None
    seconds = min(times)
    free = int(plan.mdp.free.sum())
    reachable = int(np.isfinite(plan.values).sum())
    yield Row(f"navexplain {kind} {objective.value}", f"{size}x{size}", seconds, peak,
              _goal(kind, size, objective, seconds, peak),
              f"best of {len(times)}; {reachable} of {free} free cells reach D; "
              f"V(start) {plan.values[plan.mdp.start]:.12g}; "
              f"error <= {plan.error_bound:.1e} (relative)")
    if options.peers:
        from navexplain.sim.bench import peers

        goal = PEER_SPEEDUP_GOAL if size == 500 else None
        yield from peers.compare(plan, seconds, options, kind, goal)
