"""Benchmarks of the simulation: execution with disturbances, validation, and a fit.

Ratios are measured in this run, on this machine:
    * execution speed-up = simulated seconds / wall seconds of the physics loop
      (``ExecutionResult.speed_up``; the shipped disturbances acting, no GIF, no files),
      goal at least ``SPEED_UP_GOAL``;
    * validation: wall seconds of ``validate(1000 trials)`` of the shipped calibration,
      goal under ``VALIDATION_GOAL_SECONDS``, with its chi-square statistic and p-value;
    * fit: wall seconds of ``calibrate --fit`` (its 2500 trials and the solve) for the
      default model, goal under ``FIT_GOAL_SECONDS``.
"""

from __future__ import annotations

from collections.abc import Iterator

from navexplain.sim.bench import BenchOptions, Row, verdict

__all__ = ["FIT_GOAL_SECONDS", "SPEED_UP_GOAL", "TITLE", "VALIDATION_GOAL_SECONDS",
           "VALIDATION_TRIALS", "rows"]

TITLE = "PyBullet execution with disturbances (physics only), validation and fit"

#: Physics-only execution must run at least this many times faster than real time.
SPEED_UP_GOAL = 100.0
#: Validation of ``VALIDATION_TRIALS`` trials must take less than this, in seconds.
VALIDATION_TRIALS = 1000
VALIDATION_GOAL_SECONDS = 60.0
#: A fit must take less than this, in seconds.
FIT_GOAL_SECONDS = 600.0
#: Maps executed, and runs (seeds) per map when ``--repeat`` is not given.
_MAPS = ("paper", "hospital")
_RUNS = 3


def rows(options: BenchOptions) -> Iterator[Row]:
    """One row per executed map (all its runs together), then validation, then the fit."""
    from navexplain.explanation import Preference
    from navexplain.planning import (
        GridMDP,
        Objective,
        TransitionModel,
        UnknownMapError,
        load_map,
        solve,
    )
    from navexplain.sim.calibration import FIT_TRIALS, fit, validate
    from navexplain.sim.disturbances import load_parameters
    from navexplain.sim.execution import execute_plan

    parameters = load_parameters()
    runs = options.repeat or _RUNS
    for name in _MAPS:
        try:
            grid_map = load_map(name)
        except UnknownMapError:
            yield Row(f"execute {name}", "-", None, note="map not bundled; skipped")
            continue
        plan = solve(GridMDP(grid_map), Objective.SHORTEST)
        execute_plan(plan, Preference(), None, options.seed, gif=False)  # warm-up
        results = [execute_plan(plan, Preference(), None, options.seed + run, gif=False,
                                parameters=parameters) for run in range(runs)]
        simulated = sum(result.simulated_time for result in results)
        wall = sum(result.physics_seconds for result in results)
        steps = sum(len(result.steps) for result in results)
        disturbed = sum(bool(step.outcome.causes) for result in results
                        for step in result.steps)
        speed_up = simulated / wall
        yield Row(f"execute {name} physics", f"{grid_map.num_rows}x{grid_map.num_cols}", wall,
                  goal=f">= {SPEED_UP_GOAL:.0f}x: {verdict(speed_up >= SPEED_UP_GOAL)}",
                  note=f"{speed_up:.0f}x real time: {simulated:.1f} s simulated, {steps} steps "
                       f"({disturbed} disturbed) in {runs} runs (seeds {options.seed}-"
                       f"{options.seed + runs - 1})")
    result = validate(VALIDATION_TRIALS, options.seed, parameters)
    yield Row("validate", f"{VALIDATION_TRIALS} trials", result.wall_seconds,
              goal=f"< {VALIDATION_GOAL_SECONDS:.0f} s: "
                   f"{verdict(result.wall_seconds < VALIDATION_GOAL_SECONDS)}",
              note=f"chi2 {result.overall.chi2:.2f} (df {result.overall.degrees_of_freedom}), "
                   f"p {result.overall.p_value:.3f}, "
                   f"{result.simulated_time / result.wall_seconds:.0f}x real time, seed "
                   f"{options.seed}")
    fitted = fit(TransitionModel(), options.seed, parameters)
    rates = ", ".join(f"{rate:.4f}" for rate in fitted.parameters.rates)
    yield Row("calibrate --fit", f"{FIT_TRIALS} trials", fitted.wall_seconds,
              goal=f"< {FIT_GOAL_SECONDS:.0f} s: "
                   f"{verdict(fitted.wall_seconds < FIT_GOAL_SECONDS)}",
              note=f"rates per move (traction loss, push left, right, back): {rates}")
