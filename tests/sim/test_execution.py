"""Executing the paper's plan in PyBullet: the closed loop, the trace, determinism, narration."""

import json
import math
import subprocess
import sys

import pytest
from navexplain.explanation import Preference, narrate
from navexplain.planning import Action, SlipKind
from navexplain.sim.execution import execute_plan
from navexplain.sim.scene import cell_center

SEED = 7  # this seed's run slips: a bump in 21, a bump in 12, wheel spin in 13


@pytest.fixture(scope="module")
def run(shortest_plan, tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    return folder, execute_plan(shortest_plan, Preference(), folder, SEED, gif=False)


def test_the_paper_plan_reaches_the_destination(run, paper_map):
    _, result = run
    assert result.reached_destination
    assert result.steps[0].cell == paper_map.start
    assert result.steps[-1].cell == paper_map.destination
    assert result.steps[-1].action is Action.STOP
    assert result.frame_count == 0


def test_policy_is_applied_in_the_cell_the_pose_reached(run, shortest_plan):
    _, result = run
    for previous, step in zip(result.steps, result.steps[1:], strict=False):
        assert step.cell == previous.outcome.cell
        assert step.action is shortest_plan.action(step.cell)
        assert step.intended_cell == shortest_plan.mdp.move(step.cell, step.action)
        assert step.start_time == previous.end_time


def test_the_physics_realise_exactly_the_drawn_outcomes(run, paper_map):
    _, result = run
    for step in result.steps:
        assert step.outcome.cell == step.drawn.next_state
        assert step.outcome.slip is step.drawn.slip
        x, y = cell_center(paper_map, step.outcome.cell)
        assert math.hypot(step.pose.x - x, step.pose.y - y) < 0.02
    slips = [(s.cell, s.outcome.slip, s.outcome.bump) for s in result.steps
             if s.outcome.slip is not SlipKind.INTENDED]
    assert slips == [(21, SlipKind.LEFT, True), (12, SlipKind.LEFT, True),
                     (13, SlipKind.STAY, False)]


def test_trace_json_has_one_entry_per_step(run):
    folder, result = run
    document = json.loads((folder / "trace.json").read_text())
    assert document["map"] == "paper" and document["seed"] == SEED
    assert document["reached_destination"] is True
    assert len(document["steps"]) == document["steps_taken"] == len(result.steps)
    first = document["steps"][0]
    assert set(first) == {"step", "cell", "action", "intended_cell", "outcome_cell", "slip",
                          "bump", "start_time", "time", "pose"}
    assert (first["cell"], first["action"], first["intended_cell"]) == (20, "east", 21)
    assert set(first["pose"]) == {"x", "y", "yaw"}
    assert document["steps"][-1]["action"] == "stop"
    bump = document["steps"][1]
    assert (bump["cell"], bump["outcome_cell"], bump["slip"], bump["bump"]) == (
        21, 21, "left", True)


def test_same_seed_same_trace_byte_for_byte(run, shortest_plan, tmp_path):
    folder, _ = run
    execute_plan(shortest_plan, Preference(), tmp_path, SEED, gif=False)
    assert (tmp_path / "trace.json").read_bytes() == (folder / "trace.json").read_bytes()
    assert (tmp_path / "narration.txt").read_bytes() == (folder / "narration.txt").read_bytes()


def test_another_seed_gives_another_run(run, shortest_plan):
    _, result = run
    other = execute_plan(shortest_plan, Preference(), None, SEED + 1, gif=False)
    assert [s.outcome for s in other.steps] != [s.outcome for s in result.steps]


def test_narration_matches_the_trace_step_by_step(run, shortest_plan):
    folder, result = run
    lines = (folder / "narration.txt").read_text().splitlines()
    assert lines == [
        "The robot moves east in grid 20.",
        "The robot tried to move east in grid 21 but slipped north into an obstacle and "
        "stayed in grid 21.",
        "The robot moves east in grid 21.",
        "The robot moves north in grid 22.",
        "The robot moves north in grid 17.",
        "The robot tried to move east in grid 12 but slipped north into an obstacle and "
        "stayed in grid 12.",
        "The robot moves east in grid 12.",
        "The robot tried to move north in grid 13 but slipped and stayed in grid 13.",
        "The robot moves north in grid 13.",
        "The robot moves east in grid 8.",
        "The robot moves north in grid 9.",
        "The robot stops in grid 4.",
    ]
    assert tuple(lines) == narrate([s.executed_step for s in result.steps], shortest_plan,
                                   Preference())


def test_narration_follows_the_preference(shortest_plan, paper_map, tmp_path):
    preference = Preference.parse("shortest", "segment:landmark-destination", "all",
                                  "concrete", grid_map=paper_map)
    result = execute_plan(shortest_plan, preference, tmp_path, SEED, gif=False)
    told = [(step.cell, line) for step, line in zip(result.steps, result.narration,
                                                    strict=True) if line is not None]
    assert [cell for cell, _ in told] == [12, 12, 13, 13, 8, 9, 4]
    assert (tmp_path / "narration.txt").read_text().splitlines() == [line for _, line in told]


def test_the_step_cap_stops_a_run(shortest_plan):
    result = execute_plan(shortest_plan, Preference(), None, SEED, gif=False, max_steps=3)
    assert len(result.steps) == 3 and not result.reached_destination
    assert result.files == {}


def test_a_negative_seed_is_refused(shortest_plan):
    with pytest.raises(ValueError, match="seed must be a non-negative integer, got -1"):
        execute_plan(shortest_plan, Preference(), None, -1, gif=False)


def test_execute_command(tmp_path):
    command = [sys.executable, "-m", "navexplain", "execute", "paper", "--seed", str(SEED),
               "--no-gif", "--out", str(tmp_path), "--json"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=120,
                               check=False)
    assert completed.returncode == 0, completed.stderr
    document = json.loads(completed.stdout)
    assert document["reached_destination"] is True
    assert document["steps_taken"] == 12 and document["slips"] == 3 and document["bumps"] == 2
    assert sorted(document["files"]) == ["narration.txt", "trace.json"]
    progress = completed.stderr.splitlines()
    assert len(progress) == 12 and all(line.startswith("step ") for line in progress)
    assert progress[1] == ("step 2: grid 21 east -> grid 21 (slipped north into an obstacle "
                           "and stayed)")
    assert progress[7] == "step 8: grid 13 north -> grid 13 (slipped and stayed)"
    trace = json.loads((tmp_path / "trace.json").read_text(encoding="utf-8"))
    assert [step["step"] for step in trace["steps"]] == list(range(1, 13))  # as the lines count
    again = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert again.returncode == 2
    assert "already holds trace.json, narration.txt; choose another folder or pass --force" in (
        again.stderr)
    forced = subprocess.run([*command, "--force"], capture_output=True, text=True, timeout=120,
                            check=False)
    assert forced.returncode == 0, forced.stderr
    assert json.loads(forced.stdout)["steps"] == document["steps"]


def test_gif_decodes_with_the_frames_and_captions_of_the_run(shortest_plan, tmp_path):
    from PIL import Image

    result = execute_plan(shortest_plan, Preference(), tmp_path, SEED, gif=True, width=240)
    assert result.files["run.gif"] == tmp_path / "run.gif"
    with Image.open(tmp_path / "run.gif") as gif:
        assert 50 < gif.n_frames <= result.frame_count  # still frames are merged
        assert gif.size[0] == 240
        durations, bands = [], []
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
            if index in (0, gif.n_frames - 1):
                frame = gif.convert("RGB")
                bands.append(frame.crop((0, frame.height - 30, frame.width, frame.height)))
    # Real time at 5 frames per simulated second, the last frame held 2 s longer.
    assert sum(durations) / 1000 == pytest.approx(result.frame_count * 0.2 + 2.0)
    ticks = round(result.simulated_time * 120)  # 120 Hz physics, a frame every 24 ticks
    assert result.frame_count == ticks // 24 + 1
    # The caption band changes with the narration: the first move, then the stop.
    assert bands[0].tobytes() != bands[1].tobytes()


def test_a_plan_runs_only_in_the_simulation_of_its_mdp(shortest_plan, paper_map):
    from navexplain.planning import GridMDP
    from navexplain.sim.execution import Simulation

    with Simulation(GridMDP(paper_map)) as simulation, pytest.raises(
            ValueError, match="the plan was made for another MDP than this simulation's"):
        simulation.run(shortest_plan, SEED)
