"""Ctrl-C (SIGINT) during a run: exit 1, one line saying so, and no file left behind.

Real subprocesses (``python -m sim``) interrupted at three moments: during the physics
(after the first step's progress line), during the rendering of the GIF (after the last
step's line, while frames are rendered and encoded), and during the demo's execution
(once its transcript is written). A run is all or nothing: the folder it created is
removed with whatever it had written; no ``run.gif`` or ``*.tmp`` remains; a user's own
files stay, and a folder never holds a mix of two runs' files
(``navexplain.sim.output.run_output_folder``, also tested directly).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli.conftest import as_from_a_terminal

ROOT = Path(__file__).resolve().parents[2]
INTERRUPTED = "navexplain: interrupted; nothing half-written was left behind\n"


def _start(*arguments: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "navexplain", *arguments], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=as_from_a_terminal)


def _interrupt(process: subprocess.Popen) -> tuple[int, str]:
    """Send SIGINT; the exit code and the rest of stderr."""
    process.send_signal(signal.SIGINT)
    _, rest = process.communicate(timeout=60)
    return process.returncode, rest


def _without_progress(stderr: str) -> str:
    """``stderr`` less the progress lines of the GIF's frames ("rendering frames 3/40")."""
    return "".join(line for line in stderr.splitlines(keepends=True)
                   if not line.startswith("rendering frames "))


def _left_in(folder: Path) -> list[str]:
    return sorted(path.name for path in folder.rglob("*")) if folder.exists() else []


def test_sigint_during_the_physics_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    process = _start("execute", "paper", "--out", str(out))
    first = process.stderr.readline()
    assert first == "step 1: grid 20 east -> grid 21\n"
    code, rest = _interrupt(process)
    assert code == 1
    assert rest.endswith(INTERRUPTED) and rest.count("navexplain:") == 1
    assert "Traceback" not in rest
    assert not out.exists()


def _interrupt_while_rendering(*arguments: str) -> tuple[int, str]:
    """``execute paper ARGUMENTS``, interrupted once the physics is done and frames render."""
    process = _start("execute", "paper", *arguments)
    for line in process.stderr:  # the physics runs first, then the frames are rendered
        if "(arrived at the destination)" in line:
            break
    time.sleep(0.3)
    return _interrupt(process)


def test_sigint_during_the_rendering_leaves_no_partial_gif(tmp_path):
    out = tmp_path / "run"
    code, rest = _interrupt_while_rendering("--out", str(out))
    assert code == 1
    assert _without_progress(rest) == INTERRUPTED
    assert _left_in(out) == []
    assert not out.exists()


def test_sigint_during_the_demo_execution_removes_its_transcript_too(tmp_path):
    out = tmp_path / "demo"
    process = _start("demo", "--out", str(out))
    deadline = time.monotonic() + 60
    while not (out / "transcript.json").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert (out / "transcript.json").exists(), process.stderr.read()
    time.sleep(0.5)
    code, rest = _interrupt(process)
    assert code == 1
    assert rest.endswith(INTERRUPTED)
    assert "Traceback" not in rest
    assert _left_in(out) == []


def test_sigint_in_a_forced_folder_before_any_write_changes_nothing(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes\n", encoding="utf-8")
    (out / "run.gif").write_bytes(b"an earlier run's GIF")
    (out / "trace.json").write_text("{}\n", encoding="utf-8")
    code, rest = _interrupt_while_rendering("--out", str(out), "--force")
    assert code == 1
    assert _without_progress(rest) == INTERRUPTED
    # Nothing new was written yet (the GIF was still being rendered): all stays as it was.
    assert _left_in(out) == ["notes.txt", "run.gif", "trace.json"]
    assert (out / "notes.txt").read_text(encoding="utf-8") == "my notes\n"
    assert (out / "run.gif").read_bytes() == b"an earlier run's GIF"


def test_a_run_interrupted_after_writing_leaves_no_mix_of_two_runs(tmp_path):
    from navexplain.sim.cli.folders import run_output_folder
    from navexplain.sim.output import atomic_write_text

    (tmp_path / "notes.txt").write_text("my notes\n", encoding="utf-8")
    (tmp_path / "run.gif").write_bytes(b"an earlier run's GIF")
    with pytest.raises(KeyboardInterrupt), run_output_folder(tmp_path, force=True) as folder:
        atomic_write_text(folder / "trace.json", "{}\n")  # the new run's first file
        raise KeyboardInterrupt
    assert _left_in(tmp_path) == ["notes.txt"]


def test_a_run_that_fails_removes_the_folders_it_created(tmp_path):
    from navexplain.sim.cli.folders import run_output_folder
    from navexplain.sim.output import atomic_write_text

    with pytest.raises(RuntimeError), run_output_folder(tmp_path / "a" / "b") as folder:
        atomic_write_text(folder / "transcript.json", "{}\n")
        raise RuntimeError("a bug")
    assert _left_in(tmp_path) == []
