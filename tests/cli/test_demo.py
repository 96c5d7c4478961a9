"""``navexplain demo``: the paper's example session end to end."""

import json
import subprocess
import sys

from navexplain.sim.cli import main


def test_the_demo_plays_the_paper_example_and_executes(tmp_path):
    completed = subprocess.run([sys.executable, "-m", "navexplain", "demo", "--out", str(tmp_path),
                                "--no-gif"], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    out = completed.stdout
    assert ("> Why does the robot move east rather than take a different action in grid 12?\n"
            "The robot moves east in grid 12, because it is part of the optimal robotic plan "
            "to achieve the shortest route, while taking a different action in grid 12 cannot "
            "guarantee the shortest route.") in out
    assert "Execution (seed 7): " in out
    assert out.endswith("Demo done: 3 updates (soft (yes), hard (no), hard (yes)) and 2 plans; "
                        f"read {tmp_path / 'transcript.json'} for the whole dialogue.\n")
    assert {"transcript.json", "trace.json", "narration.txt"} <= {
        path.name for path in tmp_path.iterdir()}
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert transcript["command"] == "demo" and transcript["source"] == "paper-demo.json"


def test_the_demo_refuses_to_overwrite_a_run(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--no-execute"]) == 0
    capsys.readouterr()
    assert main(["demo", "--out", str(tmp_path), "--no-execute"]) == 2
    assert "already holds transcript.json" in capsys.readouterr().err
