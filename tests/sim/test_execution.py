"""Executing the paper's plan in PyBullet: the closed loop, the trace, determinism, narration."""

import json
import math
import subprocess
import sys

import pytest
from navexplain.explanation import ExecutedStep, Preference, narrate
from navexplain.planning import Action, SlipKind
from navexplain.sim.disturbances import load_parameters
from navexplain.sim.execution import execute_plan
from navexplain.sim.scene import cell_at, cell_center

SEED = 1  # this seed's run meets disturbances: a stay, sideways and backward slips, bumps
#: A noise scale and seed whose run ends two moves in cells the MDP cannot name.
OTHER_SCALE, OTHER_SEED = 1.8, 0


@pytest.fixture(scope="module")
def run(shortest_plan, tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    return folder, execute_plan(shortest_plan, Preference(), folder, SEED, gif=False)


@pytest.fixture(scope="module")
def off_course(shortest_plan, tmp_path_factory):
    folder = tmp_path_factory.mktemp("other")
    return folder, execute_plan(shortest_plan, Preference(), folder, OTHER_SEED, gif=False,
                                noise_scale=OTHER_SCALE)


def test_the_paper_plan_reaches_the_destination(run, paper_map):
    _, result = run
    assert result.reached_destination
    assert result.steps[0].cell == paper_map.start
    assert result.steps[-1].cell == paper_map.destination
    assert result.steps[-1].action is Action.STOP
    assert result.frame_count == 0 and result.frames == ()


def test_policy_is_applied_in_the_cell_the_pose_reached(run, shortest_plan, paper_map):
    _, result = run
    for previous, step in zip(result.steps, result.steps[1:], strict=False):
        assert step.cell == previous.outcome.cell
        assert step.action is shortest_plan.action(step.cell)
        assert step.intended_cell == shortest_plan.mdp.move(step.cell, step.action)
        assert step.start_time == previous.end_time
    for step in result.steps:
        assert step.outcome.cell == cell_at(paper_map, step.pose.x, step.pose.y)
        x, y = cell_center(paper_map, step.outcome.cell)
        assert math.hypot(step.pose.x - x, step.pose.y - y) < 0.12  # settled on the centre


def test_the_run_meets_disturbances_and_its_outcomes_follow_from_them(run):
    _, result = run
    slips = [step for step in result.steps if step.outcome.slip is not SlipKind.INTENDED]
    assert len(slips) >= 3
    for step in slips:
        assert step.outcome.causes, step  # nothing goes wrong without a cause
    assert any(step.outcome.bump and step.outcome.contact for step in result.steps)


def test_trace_json_has_one_entry_per_step(run):
    folder, result = run
    document = json.loads((folder / "trace.json").read_text())
    assert document["map"] == "paper" and document["seed"] == SEED
    assert document["noise_scale"] == 1.0
    assert document["disturbance_rates"] == load_parameters().rate_table
    assert document["reached_destination"] is True
    assert len(document["steps"]) == document["steps_taken"] == len(result.steps)
    first = document["steps"][0]
    assert set(first) == {"step", "cell", "action", "intended_cell", "outcome_cell", "slip",
                          "bump", "contact", "causes", "start_time", "time", "pose"}
    assert (first["cell"], first["action"], first["intended_cell"]) == (20, "east", 21)
    assert set(first["pose"]) == {"x", "y", "yaw"}
    assert document["steps"][-1]["action"] == "stop"
    for entry, step in zip(document["steps"], result.steps, strict=True):
        assert entry["slip"] == step.outcome.label and entry["outcome_cell"] == step.outcome.cell


def test_same_seed_same_trace_byte_for_byte(run, shortest_plan, tmp_path):
    folder, _ = run
    execute_plan(shortest_plan, Preference(), tmp_path, SEED, gif=False)
    assert (tmp_path / "trace.json").read_bytes() == (folder / "trace.json").read_bytes()
    assert (tmp_path / "narration.txt").read_bytes() == (folder / "narration.txt").read_bytes()


def test_another_seed_gives_another_run(run, shortest_plan):
    _, result = run
    other = execute_plan(shortest_plan, Preference(), None, SEED + 1, gif=False)
    assert [s.outcome for s in other.steps] != [s.outcome for s in result.steps]


def _narrated_from_trace(folder, plan):
    """narration.txt, and the narration of trace.json's entries (``other``: slip None)."""
    entries = json.loads((folder / "trace.json").read_text())["steps"]
    steps = [ExecutedStep(entry["cell"], Action.parse(entry["action"]), entry["intended_cell"],
                          entry["outcome_cell"],
                          None if entry["slip"] == "other" else SlipKind(entry["slip"]))
             for entry in entries]
    lines = (folder / "narration.txt").read_text().splitlines()
    return entries, lines, [line for line in narrate(steps, plan, Preference()) if line]


@pytest.mark.parametrize("which", ["run", "off_course"])
def test_narration_matches_the_trace_step_by_step(which, request, shortest_plan):
    folder, _ = request.getfixturevalue(which)
    entries, lines, from_trace = _narrated_from_trace(folder, shortest_plan)
    assert lines == from_trace and len(lines) == len(entries)
    for entry, line in zip(entries, lines, strict=True):
        if entry["slip"] == "intended" and not entry["bump"]:
            assert line.startswith("The robot moves") or line.startswith("The robot stops")
        elif entry["outcome_cell"] == entry["cell"]:
            assert line.endswith(f"stayed in grid {entry['cell']}.")
        elif entry["slip"] == "other":
            assert line.endswith(f"was carried off course into grid {entry['outcome_cell']}.")
        else:
            assert line.endswith(f"into grid {entry['outcome_cell']}.")


def test_other_outcomes_are_traced_and_narrated(off_course, shortest_plan):
    folder, result = off_course
    entries, lines, _ = _narrated_from_trace(folder, shortest_plan)
    others = [index for index, entry in enumerate(entries) if entry["slip"] == "other"]
    assert others
    for index in others:
        step = result.steps[index]
        assert step.outcome.slip is None and step.outcome.causes
        assert step.outcome.cell not in {shortest_plan.mdp.move(step.cell, kind.direction(
            step.action)) for kind in SlipKind}
        assert "carried off course" in lines[index]


def test_narration_follows_the_preference(shortest_plan, paper_map, tmp_path):
    preference = Preference.parse("shortest", "segment:landmark-destination", "all",
                                  "concrete", grid_map=paper_map)
    result = execute_plan(shortest_plan, preference, tmp_path, SEED, gif=False)
    told = [(step.cell, line) for step, line in zip(result.steps, result.narration,
                                                    strict=True) if line is not None]
    segment = {12, 13, 8, 9, 4, 3, 7, 14}
    assert told and {cell for cell, _ in told} <= segment
    assert told[-1] == (4, "The robot stops in grid 4.")
    assert (tmp_path / "narration.txt").read_text().splitlines() == [line for _, line in told]


def test_the_step_cap_stops_a_run(shortest_plan):
    result = execute_plan(shortest_plan, Preference(), None, SEED, gif=False, max_steps=3)
    assert len(result.steps) == 3 and not result.reached_destination
    assert result.files == {}


def test_a_negative_seed_or_noise_scale_is_refused(shortest_plan):
    with pytest.raises(ValueError, match="seed must be a non-negative integer, got -1"):
        execute_plan(shortest_plan, Preference(), None, -1, gif=False)
    with pytest.raises(ValueError, match="noise_scale must be a finite number >= 0, got -1"):
        execute_plan(shortest_plan, Preference(), None, 0, gif=False, noise_scale=-1)


def test_execute_command(run, tmp_path):
    _, result = run
    command = [sys.executable, "-m", "navexplain", "execute", "paper", "--seed", str(SEED),
               "--no-gif", "--out", str(tmp_path), "--json"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=120,
                               check=False)
    assert completed.returncode == 0, completed.stderr
    document = json.loads(completed.stdout)
    assert document["reached_destination"] is True and document["noise_scale"] == 1.0
    assert document["steps_taken"] == len(result.steps)
    assert document["slips"] == sum(s.outcome.slip is not SlipKind.INTENDED
                                    for s in result.steps)
    assert sorted(document["files"]) == ["narration.txt", "trace.json"]
    progress = completed.stderr.splitlines()
    assert len(progress) == len(result.steps) and all(line.startswith("step ")
                                                        for line in progress)
    for line, step in zip(progress, result.steps, strict=True):
        if step.outcome.slip is SlipKind.STAY:
            assert "stayed put: the wheels lost grip" in line
        if step.outcome.bump:
            assert "and came back" in line
    trace = json.loads((tmp_path / "trace.json").read_text(encoding="utf-8"))
    assert [step["step"] for step in trace["steps"]] == list(range(1, len(result.steps) + 1))
    again = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert again.returncode == 2
    assert "already holds trace.json, narration.txt; choose another folder or pass --force" in (
        again.stderr)
    quiet = subprocess.run([*command, "--force", "--noise-scale", "0"], capture_output=True,
                           text=True, timeout=120, check=False)
    assert quiet.returncode == 0, quiet.stderr
    quiet_document = json.loads(quiet.stdout)
    assert quiet_document["slips"] == 0 and quiet_document["noise_scale"] == 0.0


def test_a_bad_noise_scale_is_one_line_and_exit_2():
    completed = subprocess.run([sys.executable, "-m", "navexplain", "execute", "paper",
                                "--noise-scale", "-1"], capture_output=True, text=True,
                               timeout=60, check=False)
    assert completed.returncode == 2
    assert completed.stderr.count("\n") == 1 and "expected a number at least 0" in (
        completed.stderr)


def test_same_seed_same_files_across_processes(tmp_path):
    def execute(folder):
        completed = subprocess.run([sys.executable, "-m", "navexplain", "execute", "paper",
                                    "--seed", "1", "--max-steps", "4", "--out", str(folder)],
                                   capture_output=True, text=True, timeout=300, check=False)
        assert completed.returncode == 1, completed.stderr  # 4 steps: not at the destination
        return {name: (folder / name).read_bytes()
                for name in ("trace.json", "narration.txt", "run.gif")}

    assert execute(tmp_path / "a") == execute(tmp_path / "b")


def test_frames_stay_in_memory_without_a_folder(shortest_plan):
    result = execute_plan(shortest_plan, Preference(), None, SEED, gif=True, max_steps=2,
                          width=240)
    assert result.files == {}
    assert len(result.frames) == result.frame_count > 10
    assert all(frame.dtype.name == "uint8" and frame.shape[1:] == (240, 3)
               for frame in result.frames)


def test_gif_decodes_with_the_frames_and_captions_of_the_run(shortest_plan, tmp_path):
    from PIL import Image

    result = execute_plan(shortest_plan, Preference(), tmp_path, SEED, gif=True, width=240,
                          max_steps=3)
    assert result.files["run.gif"] == tmp_path / "run.gif"
    with Image.open(tmp_path / "run.gif") as gif:
        assert 10 < gif.n_frames <= result.frame_count  # still frames are merged
        assert gif.size[0] == 240
        durations = []
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
    # Real time at 5 frames per simulated second, the last frame held 2 s longer.
    assert sum(durations) / 1000 == pytest.approx(result.frame_count * 0.2 + 2.0)
    first, last = result.frames[0], result.frames[-1]
    # The caption band: blank while the first step is under way, its outcome at the end.
    assert first[-30:].tobytes() != last[-30:].tobytes()


def test_a_plan_runs_only_in_the_simulation_of_its_mdp(shortest_plan, paper_map):
    from navexplain.planning import GridMDP
    from navexplain.sim.execution import Simulation

    with Simulation(GridMDP(paper_map)) as simulation, pytest.raises(
            ValueError, match="the plan was made for another MDP than this simulation's"):
        simulation.run(shortest_plan, SEED)
