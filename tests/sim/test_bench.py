"""``navexplain bench`` as a user runs it: a real subprocess, a quick planning section."""

import json
import subprocess
import sys

import pytest
from navexplain.sim.bench import SECTIONS, Row, format_row
from navexplain.sim.bench.maps import KINDS


def run_bench(*arguments):
    return subprocess.run([sys.executable, "-m", "navexplain", "bench", *arguments],
                          capture_output=True, text=True, timeout=120, check=False)


def test_quick_planning_bench_as_json():
    result = run_bench("--sections", "planning", "--sizes", "10,40", "--no-peers", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["options"]["sizes"] == [10, 40]
    assert document["options"]["kinds"] == list(KINDS) == ["random", "open", "maze", "band"]
    (section,) = document["sections"]
    assert section["name"] == "planning"
    cases = [(row["case"], row["size"]) for row in section["rows"]]
    assert cases == [("warm-up", "12x12")] + [
        (f"navexplain {kind} {objective}", f"{size}x{size}")
        for size in (10, 40) for kind in KINDS for objective in ("shortest", "safest")]
    for row in section["rows"][1:]:
        assert row["seconds"] > 0 and row["peak_mib"] > 0
        assert "free cells reach D" in row["note"]


def test_storm_rows_compare_values_to_1e_9_in_a_process_of_its_own():
    pytest.importorskip("stormpy", reason="the bench extra: pip install 'navexplain[bench]'")
    result = run_bench("--sections", "planning", "--sizes", "12", "--peer-max-size", "12",
                       "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["sections"][0]["rows"]
    storm = {row["case"]: row for row in rows if row["case"].startswith("stormpy ")}
    assert sorted(storm) == sorted(f"stormpy {kind} {objective}" for kind in KINDS
                                   for objective in ("shortest", "safest"))
    for row in storm.values():
        assert row["size"] == "12x12" and row["seconds"] > 0
        # The peak RSS of the peer's own process: an interpreter with stormpy loaded.
        assert row["peak_mib"] > 20
        assert "own process" in row["note"]
        assert " agrees with ours to " in row["note"]
        assert "optimal moves in every state" in row["note"]
        assert row["goal"].startswith("ours ")


def test_an_unknown_section_is_one_line_and_exit_two():
    result = run_bench("--sections", "planing")
    assert result.returncode == 2
    assert result.stderr == ("navexplain: error: unknown bench section 'planing'; expected "
                             f"one of {', '.join(SECTIONS)}; did you mean 'planning'?\n")


def test_bad_sizes_are_a_usage_error():
    result = run_bench("--sizes", "10,x")
    assert result.returncode == 2
    assert "expected comma-separated map sizes such as 10,50,200, got '10,x'" in result.stderr


def test_a_row_reads_as_a_table_line():
    line = format_row(Row("navexplain shortest", "200x200", 0.0169, 7.2, "< 0.02 s: met",
                          "best of 5"))
    assert line.split() == ["navexplain", "shortest", "200x200", "16.9", "ms", "7.2", "<",
                            "0.02", "s:", "met", "best", "of", "5"]
    assert format_row(Row("stormpy", "-", None, note="not installed")).split() == [
        "stormpy", "-", "-", "-", "not", "installed"]
