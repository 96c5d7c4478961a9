"""Stop signals, closed or odd standard streams, narrow terminals, full disks (issue 13).

Real processes throughout: real SIGTERM and SIGHUP, descriptors closed in the child before
it starts, a pseudo-terminal with ``COLUMNS=1``, ``PYTHONIOENCODING=ascii``, a file-size
limit (``ulimit -f``) and ``/dev/full``.
"""

from __future__ import annotations

import json
import os
import pty
import resource
import signal
import subprocess
import sys

import pytest

STOPPED = "navexplain: stopped by {}; nothing half-written was left behind"
PAPER_FLAGS = ("--objective", "shortest", "--locality", "global", "--specificity", "all",
               "--corpus", "concrete")


# -- defect 4: SIGTERM and SIGHUP are handled as Ctrl-C is ------------------------------------
@pytest.mark.parametrize(("name", "code"), [("SIGTERM", 143), ("SIGHUP", 129)])
def test_a_stop_signal_during_execute_leaves_nothing(tmp_path, cli, name, code):
    out = tmp_path / "run"
    process = cli.start("execute", "paper", "--out", str(out), cwd=tmp_path)
    assert process.stderr.readline() == "step 1: grid 20 east -> grid 21\n"
    process.send_signal(getattr(signal, name))
    _, rest = process.communicate(timeout=60)
    assert process.returncode == code
    assert rest.splitlines()[-1] == STOPPED.format(name)
    assert rest.count("navexplain:") == 1 and "Traceback" not in rest
    assert not out.exists()


def test_a_run_under_nohup_outlives_its_terminal(tmp_path, cli):
    # nohup starts the run with SIGHUP ignored, so that closing the terminal does not end
    # it; our handler for SIGHUP must not undo that (it did: exit 129, nothing written).
    out = tmp_path / "run"
    process = cli.start("execute", "paper", "--out", str(out), "--no-gif", cwd=tmp_path,
                        preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    assert process.stderr.readline() == "step 1: grid 20 east -> grid 21\n"
    process.send_signal(signal.SIGHUP)
    _, rest = process.communicate(timeout=120)
    assert process.returncode == 0, rest
    assert (out / "trace.json").exists() and "navexplain:" not in rest


def test_sigterm_after_the_demo_wrote_its_transcript_removes_it(tmp_path, cli):
    out = tmp_path / "demo"
    process = cli.start("demo", "--out", str(out), cwd=tmp_path)
    cli.wait_for(out / "transcript.json", process)
    process.send_signal(signal.SIGTERM)
    _, rest = process.communicate(timeout=60)
    assert process.returncode == 143
    assert rest.splitlines()[-1] == STOPPED.format("SIGTERM")
    assert cli.left_in(out) == []
    rerun = cli.run("demo", "--no-gif", "--no-execute", "--out", str(out), cwd=tmp_path)
    assert rerun.returncode == 0, rerun.stderr  # no --force needed: nothing was left


def test_sigterm_while_chat_waits_for_a_reply(tmp_path, cli):
    out = tmp_path / "chat"
    process = subprocess.Popen(cli.command("chat", "paper", "--out", str(out)), cwd=tmp_path,
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    for line in process.stdout:  # the first menu, then it waits on standard input
        if "[default]" in line:
            break
    process.send_signal(signal.SIGTERM)
    _, rest = process.communicate(timeout=60)
    assert process.returncode == 143
    assert rest == STOPPED.format("SIGTERM") + "\n"
    assert not out.exists()


# -- defect 5: closed standard streams ------------------------------------------------------
def _closing(*descriptors: int):
    return lambda: [os.close(descriptor) for descriptor in descriptors]


def test_plan_with_standard_output_closed(tmp_path, cli):
    result = cli.run("plan", "paper", cwd=tmp_path, stdout=None,
                     preexec_fn=_closing(1))
    assert result.returncode == 0
    assert result.stderr == ""


def test_execute_with_standard_output_closed_writes_every_file(tmp_path, cli):
    out = tmp_path / "run"
    result = cli.run("execute", "paper", "--no-gif", "--json", "--out", str(out), cwd=tmp_path,
                     stdout=None, preexec_fn=_closing(1))
    assert result.returncode == 0, result.stderr
    assert "internal error" not in result.stderr
    assert cli.left_in(out) == ["narration.txt", "trace.json"]
    assert json.loads((out / "trace.json").read_text(encoding="utf-8"))["seed"] == 0


def test_chat_with_standard_input_closed_ends_cleanly(tmp_path, cli):
    out = tmp_path / "chat"
    result = subprocess.run(cli.command("chat", "paper", "--out", str(out)), cwd=tmp_path,
                            capture_output=True, text=True, timeout=120,
                            preexec_fn=_closing(0))
    assert result.returncode == 1
    assert result.stderr == ("navexplain: end of input before the plan was final; nothing was "
                             "finalized, executed or written\n")
    assert not out.exists()


def test_an_error_with_standard_error_closed_still_exits_2(tmp_path, cli):
    result = subprocess.run(cli.command("plan", "nowhere"), cwd=tmp_path, stdout=subprocess.PIPE,
                            timeout=60, preexec_fn=_closing(2))
    assert result.returncode == 2
    assert result.stdout == b""


# -- defect 6: a terminal one column wide -------------------------------------------------
def test_chat_in_a_one_column_terminal(tmp_path, cli):
    primary, secondary = pty.openpty()
    process = subprocess.Popen(cli.command("chat", "paper", *PAPER_FLAGS, "--no-execute",
                                           "--out", str(tmp_path / "chat")),
                               cwd=tmp_path, stdin=subprocess.PIPE, stdout=secondary,
                               stderr=secondary, env={**os.environ, "COLUMNS": "1"})
    os.close(secondary)
    process.stdin.write(b"\nno\n")
    process.stdin.close()
    output = b""
    while True:
        try:
            chunk = os.read(primary, 65536)
        except OSError:  # the terminal is closed once the process has ended
            break
        if not chunk:
            break
        output += chunk
    os.close(primary)
    assert process.wait(timeout=60) == 0, output
    text = output.decode("utf-8")
    assert "internal error" not in text and "invalid width" not in text
    assert "Wrote" in text
    assert (tmp_path / "chat" / "transcript.json").is_file()


# -- defect 7: encodings, odd files, full disks ---------------------------------------------
EMOJI_MAP = '''name = "robot lab \N{ROBOT FACE}"
layout = """
S . x
. L D
"""

[regions]
"\N{ROCKET} launch" = [0, 1]

[names]
"5" = "the \N{DOOR} door"
'''


def test_an_ascii_terminal_and_names_with_emoji(tmp_path, cli):
    (tmp_path / "lab.toml").write_text(EMOJI_MAP, encoding="utf-8")
    ascii_only = {"PYTHONIOENCODING": "ascii"}
    text = cli.run("plan", "lab.toml", cwd=tmp_path, env=ascii_only)
    assert text.returncode == 0, text.stderr
    assert text.stdout.startswith("robot lab \\U0001f916 (2x3), shortest: from the start")
    document = cli.run("plan", "lab.toml", "--json", cwd=tmp_path, env=ascii_only)
    assert document.returncode == 0, document.stderr
    assert json.loads(document.stdout)["map"] == "robot lab \N{ROBOT FACE}"
    error = cli.run("explain", "lab.toml", "--locality", "region:\N{ROCKET}", cwd=tmp_path,
                    env=ascii_only)
    assert error.returncode == 2
    assert cli.one_error_line(error.stderr).startswith(
        "navexplain: error: --locality: unknown region '\\U0001f680'; this map has: "
        "\\U0001f680 launch")
    session = cli.run("chat", "lab.toml", "--no-execute", "--out",
                      str(tmp_path / "chat"), cwd=tmp_path, env=ascii_only,
                      stdin="1\n1\n1\n1\n\nno\n")
    assert session.returncode == 0, session.stderr
    assert session.stdout.startswith("Hello. I plan the robot's route on the map 'robot lab "
                                     "\\U0001f916'")


@pytest.mark.parametrize("odd", ["narration.txt", "trace.json"])
def test_a_run_file_that_is_a_folder_is_refused_before_anything_is_written(tmp_path, cli, odd):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "trace.json" if odd != "trace.json" else out / "narration.txt").write_text(
        "an earlier run's file\n", encoding="utf-8")
    (out / odd).mkdir()
    (out / odd / "keep.txt").write_text("mine\n", encoding="utf-8")
    before = cli.left_in(out)
    result = cli.run("execute", "paper", "--no-gif", "--out", str(out), "--force", cwd=tmp_path)
    assert result.returncode == 2
    assert cli.one_error_line(result.stderr) == (
        f"navexplain: error: --out {out}: {out / odd} is not a regular file (a folder or a "
        "link); move it away, a run writes a file there")
    assert cli.left_in(out) == before
    assert (out / odd / "keep.txt").read_text(encoding="utf-8") == "mine\n"


def _file_size_limit(limit: int):
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def test_a_file_size_limit_names_the_file_and_leaves_nothing(tmp_path, cli):
    out = tmp_path / "run"
    result = cli.run("execute", "paper", "--out", str(out), cwd=tmp_path,
                     preexec_fn=_file_size_limit(20_000))  # run.gif is larger
    assert result.returncode == 2
    assert result.stderr.splitlines()[-1] == (
        f"navexplain: error: cannot write {out / 'run.gif'}: the file is larger than allowed "
        "(a file-size limit such as ulimit -f, or the file system's)")
    assert "internal error" not in result.stderr
    assert not out.exists()


def test_a_file_size_limit_in_a_forced_folder_keeps_the_users_files(tmp_path, cli):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes\n", encoding="utf-8")
    result = cli.run("execute", "paper", "--out", str(out), "--force", cwd=tmp_path,
                     preexec_fn=_file_size_limit(20_000))
    assert result.returncode == 2
    assert cli.left_in(out) == ["notes.txt"]  # no run file, no temporary file, no claim
    assert (out / "notes.txt").read_text(encoding="utf-8") == "my notes\n"


def test_standard_output_on_a_full_disk(tmp_path, cli):
    with open("/dev/full", "w") as full:
        result = subprocess.run(cli.command("plan", "paper", "--json"), cwd=tmp_path,
                                stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
    assert result.returncode == 2
    assert cli.one_error_line(result.stderr) == (
        "navexplain: error: cannot write standard output: the disk is full; free some space")


# -- the quick exit: no interpreter teardown after the command (console_main) ------------
def _console_main_with(tmp_path, prelude: str, *arguments: str) -> subprocess.CompletedProcess:
    """``console_main()`` in a real process, after ``prelude`` and with ``arguments``."""
    script = (f"import sys\n{prelude}\nsys.argv = ['navexplain', *{list(arguments)!r}]\n"
              "from navexplain.sim.cli import console_main\nconsole_main()\n")
    buffered = {name: value for name, value in os.environ.items()
                if name != "PYTHONUNBUFFERED"}  # stdout buffered, as a user's pipe is
    return subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env=buffered)


def test_the_quick_exit_runs_the_atexit_handlers_and_keeps_the_exit_code(tmp_path):
    # The handler's line sits in stdout's buffer (a pipe) until the quick exit flushes it.
    marker = tmp_path / "atexit-ran"
    handler = (f"import atexit\natexit.register(lambda: (open({str(marker)!r}, 'w').close(), "
               "print('handled')))")
    result = _console_main_with(tmp_path, handler, "plan", "nowhere")
    assert result.returncode == 2
    assert result.stderr.startswith("navexplain: error: no map file or bundled map named 'nowhere'")
    assert marker.exists() and result.stdout == "handled\n"


def test_the_quick_exit_skips_the_teardown_whatever_daemon_threads_run(tmp_path):
    # A finaliser that the interpreter's teardown would run, and a daemon thread that
    # never ends (the progress timer of a job done in under a second is one, cancelled).
    prelude = ("import threading, time\n"
               "threading.Thread(target=time.sleep, args=(60,), daemon=True).start()\n"
               "class Finalised:\n"
               "    def __del__(self):\n"
               "        sys.stderr.write('torn down\\n')\n"
               "kept = Finalised()")
    result = _console_main_with(tmp_path, prelude, "plan", "paper")
    assert result.returncode == 0 and result.stdout.startswith("paper (5x5), shortest")
    assert result.stderr == ""
    # The ordinary exit would have: the same script ending with sys.exit instead.
    script = f"import sys\n{prelude}\nsys.exit(0)\n"
    ordinary = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              timeout=60)
    assert ordinary.stderr == "torn down\n"


def test_a_thread_still_running_gets_the_ordinary_exit(tmp_path):
    marker = tmp_path / "thread-done"
    late = (f"import threading, time\ndef late():\n    time.sleep(0.5)\n"
            f"    open({str(marker)!r}, 'w').close()\n"
            "threading.Thread(target=late).start()")
    result = _console_main_with(tmp_path, late, "plan", "paper")
    assert result.returncode == 0 and result.stdout.startswith("paper (5x5), shortest")
    assert marker.exists()


def test_the_quick_exit_leaves_no_output_behind(tmp_path):
    # A few lines that sit in stdout's buffer, and more than a pipe holds (64 KiB): a
    # maze's winding route (2213 steps) in JSON.
    result = _console_main_with(tmp_path, "", "plan", "paper")
    assert result.returncode == 0 and result.stdout.startswith("paper (5x5), shortest")
    assert result.stdout.endswith("^ v > < the route\n")
    from navexplain.planning.map_format import format_map
    from navexplain.sim.bench.maps import make_map

    (tmp_path / "maze.toml").write_text(format_map(make_map("maze", 101)), encoding="utf-8")
    result = _console_main_with(tmp_path, "", "plan", str(tmp_path / "maze.toml"), "--json")
    assert result.returncode == 0, result.stderr
    assert len(result.stdout) > 65536
    assert json.loads(result.stdout)["route"][-1]["action"] == "stop"
