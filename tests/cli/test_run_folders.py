"""Run folders never mix two runs (issue 13, defects 1 and 2), tested with real processes.

A run claims its folder (``.navexplain-run.lock``, flock'd, holding its process id) before
it checks the folder for earlier results: a second run into a claimed folder is refused
with exit 2, even with ``--force``, while the first lives; a claim left by a killed run is
reported. Default folders are made exclusively, with a suffix when two runs share a second.
"""

from __future__ import annotations

import datetime
import json
import os
import signal

import pytest
from navexplain.sim.cli.folders import LOCK_FILE, claim_default_folder

SECOND = datetime.datetime(2026, 1, 2, 3, 4, 5, tzinfo=datetime.UTC)


def test_a_second_run_into_a_claimed_folder_is_refused_even_with_force(tmp_path, cli):
    out = tmp_path / "out"
    first = cli.start("execute", "paper", "--seed", "0", "--out", str(out), cwd=tmp_path)
    cli.wait_for(out / LOCK_FILE, first)
    second = cli.run("execute", "paper", "--seed", "1", "--no-gif", "--out", str(out),
                     "--force", cwd=tmp_path)
    assert second.returncode == 2
    line = cli.one_error_line(second.stderr)
    assert line == (f"navexplain: error: --out {out}: another navexplain run (process "
                    f"{first.pid}) is writing into it; wait for it to finish or choose another "
                    "folder (--force does not override this)")
    assert second.stdout == ""
    first.communicate(timeout=120)
    assert first.returncode == 0
    # The folder holds the first run alone: its seed, all its files, and no claim left.
    assert cli.left_in(out) == ["narration.txt", "run.gif", "trace.json"]
    assert json.loads((out / "trace.json").read_text(encoding="utf-8"))["seed"] == 0


def test_the_stale_claim_of_a_killed_run_is_reported_and_taken_over(tmp_path, cli):
    out = tmp_path / "out"
    killed = cli.start("execute", "paper", "--out", str(out), cwd=tmp_path)
    cli.wait_for(out / LOCK_FILE, killed)
    killed.send_signal(signal.SIGKILL)  # no handler runs: the lock file stays, unlocked
    killed.communicate(timeout=60)
    assert cli.left_in(out) == [LOCK_FILE]
    again = cli.run("execute", "paper", "--no-gif", "--out", str(out), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert again.stderr.splitlines()[0] == (
        f"navexplain: note: --out {out}: a run (process {killed.pid}) was killed while writing "
        "into it; its claim is taken over")
    assert cli.left_in(out) == ["narration.txt", "trace.json"]


def test_files_left_by_a_killed_run_are_named_as_such(tmp_path, cli):
    out = tmp_path / "out"
    killed = cli.start("demo", "--out", str(out), cwd=tmp_path)
    cli.wait_for(out / "transcript.json", killed)
    killed.send_signal(signal.SIGKILL)
    killed.communicate(timeout=60)
    again = cli.run("demo", "--no-gif", "--out", str(out), cwd=tmp_path)
    assert again.returncode == 2
    assert again.stderr.splitlines()[-1] == (
        f"navexplain: error: --out {out}: already holds transcript.json (left by a run, process "
        f"{killed.pid}, that was killed before it finished); choose another folder or pass "
        "--force to overwrite")
    forced = cli.run("demo", "--no-gif", "--out", str(out), "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert cli.left_in(out) == ["narration.txt", "trace.json", "transcript.json"]


def test_two_runs_without_out_at_once_get_two_folders(tmp_path, cli):
    runs = [cli.start("execute", "paper", "--no-gif", "--seed", str(seed), cwd=tmp_path)
            for seed in (0, 1)]
    for process in runs:
        _, err = process.communicate(timeout=120)
        assert process.returncode == 0, err
        assert "--out" not in err
    folders = sorted((tmp_path / "navexplain-out").iterdir())
    assert len(folders) == 2
    seeds = sorted(json.loads((folder / "trace.json").read_text(encoding="utf-8"))["seed"]
                   for folder in folders)
    assert seeds == [0, 1]
    assert all(cli.left_in(folder) == ["narration.txt", "trace.json"] for folder in folders)


def test_default_folders_in_the_same_second_get_a_suffix(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    first, second, third = (claim_default_folder("execute", SECOND) for _ in range(3))
    assert [str(path) for path in (first, second, third)] == [
        "navexplain-out/execute-20260102-030405", "navexplain-out/execute-20260102-030405-2",
        "navexplain-out/execute-20260102-030405-3"]
    assert all(path.is_dir() for path in (first, second, third))


def test_a_default_folder_problem_does_not_mention_an_out_never_given(tmp_path, cli):
    (tmp_path / "navexplain-out").write_text("a file of mine\n", encoding="utf-8")
    result = cli.run("execute", "paper", "--no-gif", cwd=tmp_path)
    assert result.returncode == 2
    assert cli.one_error_line(result.stderr) == (
        "navexplain: error: navexplain-out: is a file, not a folder; remove it or give "
        "--out DIR")
    assert (tmp_path / "navexplain-out").read_text(encoding="utf-8") == "a file of mine\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_default_parent_names_the_folder_not_out(tmp_path, cli):
    parent = tmp_path / "navexplain-out"
    parent.mkdir()
    parent.chmod(0o500)
    try:
        result = cli.run("execute", "paper", "--no-gif", cwd=tmp_path)
    finally:
        parent.chmod(0o700)
    assert result.returncode == 2
    line = cli.one_error_line(result.stderr)
    assert line.startswith("navexplain: error: the output folder navexplain-out/execute-")
    assert line.endswith(": cannot create the folder: Permission denied; give --out DIR")
