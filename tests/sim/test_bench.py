"""``navexplain bench`` as a user runs it: a real subprocess, a quick planning section."""

import json
import subprocess
import sys

from navexplain.sim.bench import SECTIONS, Row, format_row


def run_bench(*arguments):
    return subprocess.run([sys.executable, "-m", "navexplain", "bench", *arguments],
                          capture_output=True, text=True, timeout=120, check=False)


def test_quick_planning_bench_as_json():
    result = run_bench("--sections", "planning", "--sizes", "10,40", "--no-peers", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["options"]["sizes"] == [10, 40]
    (section,) = document["sections"]
    assert section["name"] == "planning"
    cases = [(row["case"], row["size"]) for row in section["rows"]]
    assert cases == [("warm-up", "12x12"),
                     ("navexplain shortest", "10x10"), ("navexplain safest", "10x10"),
                     ("navexplain shortest", "40x40"), ("navexplain safest", "40x40")]
    for row in section["rows"][1:]:
        assert row["seconds"] > 0 and row["peak_mib"] > 0
        assert "free cells reach D" in row["note"]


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
