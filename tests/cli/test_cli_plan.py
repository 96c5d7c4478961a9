"""``navexplain plan`` as a user runs it: a real subprocess of ``python -m sim``."""

import json
import os
import subprocess
import sys

import pytest

LEGEND = ("legend: . corridor  x crowded  # obstacle  S start  D destination  L landmark  "
          "^ v > < the route")


def navexplain(*arguments, cwd=None):
    return subprocess.run([sys.executable, "-m", "navexplain", *map(str, arguments)],
                          capture_output=True, text=True, timeout=60, cwd=cwd, check=False)


def route_text(route):
    return " ".join(f"{s['cell']}{'stop' if s['action'] == 'stop' else s['action'][0].upper()}"
                    for s in route)


def test_plan_prints_route_statistics_and_map():
    result = navexplain("plan", "paper")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    lines = result.stdout.splitlines()
    assert lines[:3] == [
        "paper (5x5), shortest: from the start (cell 20) to the destination (cell 4)",
        "route: 20E 21E 22N 17N 12E 13N 8E 9N 4stop",
        "expected steps 10.613 (nominal route 8), expected crowded entries 1.540 (nominal "
        "route 1)",
    ]
    assert lines[3].startswith("reaches the destination within 16 steps with probability 0.")
    assert lines[4:] == [
        "",
        "  map          route",
        "  . . . . D    . . . . D",
        "  . . # . .    . . # > ^",
        "  # . L x #    # . > ^ #",
        "  . # . x .    . # ^ x .",
        "  S . . . .    S > ^ . .",
        LEGEND,
    ]


def test_plan_json_has_the_spec_fields():
    result = navexplain("plan", "paper", "--objective", "safest", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["route"][:2] == [{"cell": 20, "action": "east"},
                                     {"cell": 21, "action": "east"}]
    assert document["route"][-1] == {"cell": 4, "action": "stop"}
    assert route_text(document["route"]) == "20E 21E 22N 17N 12W 11N 6N 1E 2E 3E 4stop"
    assert document["expected_steps"] == pytest.approx(13.492, abs=1e-3)
    assert document["expected_crowded"] == pytest.approx(0.161, abs=1e-3)
    assert (document["map"], document["objective"], document["crowd_weight"]) == (
        "paper", "safest", 100.0)
    assert (document["start"], document["destination"]) == (20, 4)
    assert document["nominal_steps"] == 10 and document["nominal_crowded"] == 0


def test_plan_names_places_and_crowd_weight_on_a_study_map():
    result = navexplain("plan", "office", "--objective", "balanced")
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[:2] == [
        "office (9x9), balanced (crowd weight 1): from the lobby (cell 76) to the boardroom "
        "(cell 4)",
        "route: 76W 75W 74N 65N 56N 47N 38N 29N 20N 11N 2E 3E 4stop",
    ]


def test_plan_reads_a_map_file(tmp_path):
    path = tmp_path / "corridor.toml"
    path.write_text('name = "corridor"\nlayout = """\nS . x . D\n"""\n', encoding="utf-8")
    result = navexplain("plan", path, "--json")
    assert result.returncode == 0, result.stderr
    assert route_text(json.loads(result.stdout)["route"]) == "0E 1E 2E 3E 4stop"


def assert_one_line_error(result, message):
    assert result.returncode == 2
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    assert result.stderr == f"navexplain: error: {message}\n"


def test_bad_map_file_is_one_line_with_its_position(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('layout = """\nS . D\n. q .\n"""\n', encoding="utf-8")
    assert_one_line_error(navexplain("plan", path), (
        f"{path}:3:3: unknown cell symbol 'q'; the legend is . corridor, x crowded, "
        "# obstacle, S start, D destination, L landmark"))


def test_binary_map_file_is_one_line(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\x7fELF\x02\x01\x01\x00\x00")
    assert_one_line_error(navexplain("plan", path), (
        f"{path}:1:8: not a text file (it contains NUL bytes); a map is a TOML text file"))


def test_unknown_map_name_suggests_a_bundled_one():
    result = navexplain("plan", "hospitl")
    assert result.returncode == 2
    assert result.stderr.startswith("navexplain: error: no map file or bundled map named "
                                    "'hospitl'; did you mean 'hospital'? the bundled maps are ")
    assert result.stderr.count("\n") == 1


def test_folder_is_one_line(tmp_path):
    assert_one_line_error(navexplain("plan", tmp_path), (
        f"{tmp_path}: is a folder, not a map file; give a .toml map file or a bundled map's "
        "name"))


def test_unreachable_destination_is_one_line(tmp_path):
    path = tmp_path / "walled.toml"
    path.write_text('layout = "S # D"\n', encoding="utf-8")
    result = navexplain("plan", path)
    assert result.returncode == 2
    assert result.stderr.startswith("navexplain: error: ")
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


def test_unknown_objective_is_a_usage_error():
    result = navexplain("plan", "paper", "--objective", "fastest")
    assert result.returncode == 2
    assert "invalid choice: 'fastest'" in result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


_HUGE_PAGES_AFTER_MAIN = """
import importlib, sys
import numpy as np
main = importlib.import_module("navexplain.sim.cli.main")
assert main.main(["plan", "paper", "--json"]) == 0
core = getattr(np, "_core", None) or np.core
print(core.multiarray._get_madvise_hugepage(), file=sys.stderr)
"""


@pytest.mark.skipif(sys.platform != "linux", reason="NumPy's huge pages are Linux's")
@pytest.mark.parametrize(("setting", "huge"), [(None, "False"), ("1", "True"), ("0", "False")])
def test_the_command_line_turns_numpy_huge_pages_off_unless_told(setting, huge):
    # A fresh 32 MB array took 0.4 s with huge pages on this project's machine, 15 ms
    # without; NUMPY_MADVISE_HUGEPAGE, when set, is the user's choice and stays.
    env = {key: value for key, value in os.environ.items() if key != "NUMPY_MADVISE_HUGEPAGE"}
    if setting is not None:
        env["NUMPY_MADVISE_HUGEPAGE"] = setting
    done = subprocess.run([sys.executable, "-c", _HUGE_PAGES_AFTER_MAIN], env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip() == huge
