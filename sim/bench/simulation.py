"""Benchmarks of the simulation: physics-only execution speed and a 1000-trial calibration.

Ratios are measured in this run, on this machine:
    * execution speed-up = simulated seconds / wall seconds of the physics loop
      (``ExecutionResult.speed_up``; no GIF, no files), goal at least ``SPEED_UP_GOAL``;
    * calibration: wall seconds of ``calibrate(1000 trials)``, goal under
      ``CALIBRATION_GOAL_SECONDS``, with its chi-square statistic and p-value.
"""

from __future__ import annotations

from collections.abc import Iterator

from navexplain.sim.bench import BenchOptions, Row, verdict

__all__ = ["CALIBRATION_GOAL_SECONDS", "CALIBRATION_TRIALS", "SPEED_UP_GOAL", "TITLE", "rows"]

TITLE = "PyBullet execution (physics only) and calibration, against real time"

#: Physics-only execution must run at least this many times faster than real time.
SPEED_UP_GOAL = 100.0
#: Calibration of ``CALIBRATION_TRIALS`` trials must take less than this, in seconds.
CALIBRATION_TRIALS = 1000
CALIBRATION_GOAL_SECONDS = 60.0
#: Maps executed, and runs (seeds) per map when ``--repeat`` is not given.
_MAPS = ("paper", "hospital")
_RUNS = 3


def rows(options: BenchOptions) -> Iterator[Row]:
    """One row per executed map (all its runs together), then the calibration row."""
    from navexplain.explanation import Preference
    from navexplain.planning import GridMDP, Objective, UnknownMapError, load_map, solve
    from navexplain.sim.calibration import calibrate
    from navexplain.sim.execution import execute_plan

    runs = options.repeat or _RUNS
    for name in _MAPS:
        try:
            grid_map = load_map(name)
        except UnknownMapError:
            yield Row(f"execute {name}", "-", None, note="map not bundled; skipped")
            continue
        plan = solve(GridMDP(grid_map), Objective.SHORTEST)
        execute_plan(plan, Preference(), None, options.seed, gif=False)  # warm-up
        results = [execute_plan(plan, Preference(), None, options.seed + run, gif=False)
                   for run in range(runs)]
        simulated = sum(result.simulated_time for result in results)
        wall = sum(result.physics_seconds for result in results)
        steps = sum(len(result.steps) for result in results)
        speed_up = simulated / wall
        yield Row(f"execute {name} physics", f"{grid_map.num_rows}x{grid_map.num_cols}", wall,
                  goal=f">= {SPEED_UP_GOAL:.0f}x: {verdict(speed_up >= SPEED_UP_GOAL)}",
                  note=f"{speed_up:.0f}x real time: {simulated:.1f} s simulated, {steps} steps "
                       f"in {runs} runs (seeds {options.seed}-{options.seed + runs - 1})")
    result = calibrate(CALIBRATION_TRIALS, options.seed)
    yield Row("calibrate", f"{CALIBRATION_TRIALS} trials", result.wall_seconds,
              goal=f"< {CALIBRATION_GOAL_SECONDS:.0f} s: "
                   f"{verdict(result.wall_seconds < CALIBRATION_GOAL_SECONDS)}",
              note=f"chi2 {result.chi2:.2f} (df {result.degrees_of_freedom}), p "
                   f"{result.p_value:.3f}, {result.simulated_time / result.wall_seconds:.0f}x "
                   f"real time, seed {options.seed}")
