"""The friction of issue 13: --version, progress on stderr for every long job (never on
stdout), bundled sessions by name, counts and words that agree, a bench table that fits."""

from __future__ import annotations

import io
import json
import time

import navexplain
from navexplain.sim.bench import TABLE_WIDTH, Row, format_row
from navexplain.sim.cli.progress import StderrProgress, timed

ALL_FLAGS = ("--objective", "shortest", "--locality", "global", "--specificity", "all",
             "--corpus", "concrete")


def test_version_flags(tmp_path, cli):
    for flag in ("--version", "-V"):
        result = cli.run(flag, cwd=tmp_path)
        assert result.returncode == 0
        assert result.stdout == f"navexplain {navexplain.__version__}\n"


def test_execute_json_keeps_progress_on_stderr(tmp_path, cli):
    out = tmp_path / "run"
    result = cli.run("execute", "paper", "--json", "--out", str(out), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)  # stdout is the document alone
    lines = result.stderr.splitlines()
    steps = [line for line in lines if line.startswith("step ")]
    frames = [line for line in lines if line.startswith("rendering frames ")]
    assert len(steps) == document["steps_taken"] and len(lines) == len(steps) + len(frames)
    assert frames[0] == f"rendering frames 1/{document['frames']}"
    assert frames[-1] == f"rendering frames {document['frames']}/{document['frames']}"
    # Steps are counted alike in the progress lines, trace.json and the GIF's captions.
    trace = json.loads((out / "trace.json").read_text(encoding="utf-8"))
    assert [step["step"] for step in trace["steps"]] == [
        int(line.split(":")[0].removeprefix("step ")) for line in steps]


def test_a_slip_has_the_same_words_in_progress_and_narration(tmp_path, cli):
    result = cli.run("execute", "paper", "--seed", "1", "--no-gif", "--json", "--out",
                     str(tmp_path / "run"), cwd=tmp_path)
    document = json.loads(result.stdout)
    sideways = [step for step in document["steps"] if step["slip"] in ("left", "right", "back")
                and not step["bump"]]
    assert sideways, "seed 1 has a sideways slip on the paper map"
    lines = result.stderr.splitlines()
    for step in sideways:
        line = lines[step["step"] - 1]
        direction = line.rsplit("(slipped ", 1)[1].rstrip(")").split(":")[0]
        assert direction in ("north", "south", "east", "west"), line
        assert any(f"slipped {direction} into grid {step['outcome_cell']}" in sentence
                   for sentence in document["narration"]), (line, document["narration"])


def test_chat_shows_the_gif_frames_on_stderr_off_a_terminal(tmp_path, cli):
    result = cli.run("chat", "paper", *ALL_FLAGS, "--out", str(tmp_path / "chat"),
                     cwd=tmp_path, stdin="\nno\n")
    assert result.returncode == 0, result.stderr
    lines = result.stderr.splitlines()
    assert lines and all(line.startswith("rendering frames ") for line in lines)
    assert "rendering frames" not in result.stdout


def test_bench_json_reports_each_row_on_stderr(tmp_path, cli):
    result = cli.run("bench", "--sections", "planning", "--sizes", "10", "--no-peers", "--json",
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["sections"][0]["rows"]
    lines = result.stderr.splitlines()
    assert len(lines) == len(rows)
    assert all(line.startswith("[planning] ") for line in lines)
    assert lines[-1].startswith(f"[planning] {rows[-1]['case']} {rows[-1]['size']}: ")


def test_bench_rows_fit_in_the_table_width():
    note = "best of 5; 1961 of 1974 free cells reach D; V(start) 129.936; error <= 2.0e-12"
    text = format_row(Row("navexplain shortest", "50x50", 0.001, 0.5, "", note))
    lines = text.splitlines()
    assert max(map(len, lines)) <= TABLE_WIDTH
    assert lines[0].split() == ["navexplain", "shortest", "50x50", "1.0", "ms", "0.5"]
    assert " ".join(line.strip() for line in lines[1:]) == note


def test_run_plays_a_bundled_session_by_name(tmp_path, cli):
    result = cli.run("run", "hard-yes", "--no-execute", "--out", "out", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    transcript = json.loads((tmp_path / "out" / "transcript.json").read_text(encoding="utf-8"))
    assert transcript["source"] == "hard-yes.json" and transcript["finalized"]
    unknown = cli.run("run", "hard-ye", cwd=tmp_path)
    assert unknown.returncode == 2
    assert cli.one_error_line(unknown.stderr).startswith(
        "navexplain: error: no session file or bundled session named 'hard-ye'; did you mean "
        "'hard-yes' or 'hard-no'? the bundled sessions are hard-no, hard-yes,")
    help_text = cli.run("run", "--help", cwd=tmp_path).stdout
    assert "spec" not in help_text and '"steps": [' in help_text


def test_calibrate_counts_one_trial_in_the_singular(tmp_path, cli):
    (tmp_path / "room.toml").write_text('layout = """\nS . .\n. . .\n. . D\n"""\n',
                                        encoding="utf-8")
    result = cli.run("calibrate", "--trials", "1", "--map", "room.toml", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr  # one trial: the fit may be bad
    assert result.stdout.startswith("1 single-move trial against success 0.8")
    assert any(line.startswith("  open cells: 1 trial,") for line in result.stdout.splitlines())
    assert result.stderr == "validation trials 1/1\n"


def test_calibrate_json_reports_its_trials_on_stderr(tmp_path, cli):
    result = cli.run("calibrate", "--trials", "30", "--json", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    assert json.loads(result.stdout)["trials"] == 30
    lines = result.stderr.splitlines()
    assert lines[0] == "validation trials 1/30" and lines[-1] == "validation trials 30/30"


# -- the reporter itself ----------------------------------------------------------------------
class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_counted_work_off_a_terminal_is_a_line_now_and_then():
    stream, clock = io.StringIO(), _Clock()
    progress = StderrProgress(stream, interval=2.0, clock=clock)
    for done in range(1, 101):
        clock.now = done * 0.25  # a frame every quarter second: a line every eighth frame
        progress(done, 100, "rendering frames")
    assert stream.getvalue().splitlines() == [
        f"rendering frames {done}/100" for done in (*range(1, 100, 8), 100)]


def test_events_are_lines_or_nothing_off_a_terminal():
    lines, quiet = io.StringIO(), io.StringIO()
    StderrProgress(lines)(1, None, "step 1: grid 20 east -> grid 21")
    StderrProgress(quiet, events="overwrite")(1, None, "step 1: grid 20 east -> grid 21")
    assert lines.getvalue() == "step 1: grid 20 east -> grid 21\n"
    assert quiet.getvalue() == ""


def test_timed_says_nothing_of_a_quick_job_and_brackets_a_slow_one():
    stream = io.StringIO()
    progress = StderrProgress(stream)
    assert timed(progress, "quick", lambda: 7, after=5.0) == 7
    assert stream.getvalue() == ""
    assert timed(progress, "slow", lambda: time.sleep(0.4) or 8, after=0.05) == 8
    first, second = stream.getvalue().splitlines()
    assert first == "slow..."
    assert second.startswith("slow: done in ") and second.endswith(" s")
