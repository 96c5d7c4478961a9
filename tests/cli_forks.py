"""Run many command lines fast: one interpreter imports the CLI once, then forks per command.

Each command runs in its own child process (``os.fork``), in its own working folder, with
its standard input, output and error redirected to files at the descriptor level, and
exits with ``navexplain.sim.cli.main``'s exit code: the same process-level behaviour as
``python -m sim ...`` (exit code, bytes on stderr, files left), without paying the
interpreter and NumPy start-up (about 0.25 s) for each of dozens of commands. Anything
escaping ``main`` is printed as a traceback, which the callers' tests reject.

Run as ``python -m tests.cli_forks SCRATCH`` from the project root (run as a script, the
``tests/planning`` and ``tests/sim`` packages would shadow the real ones). Protocol: a JSON
list of ``{"argv": [...], "cwd": "..."}`` on stdin; a JSON list of
``{"code": int, "stdout": str, "stderr": str}`` on stdout, in the same order.
"""

from __future__ import annotations

import json
import os
import sys
import traceback
from pathlib import Path

import navexplain.sim.cli


def _child(argv: list[str], cwd: str, outputs: Path) -> None:
    """In the forked child: redirect, run the command line, exit with its code."""
    os.chdir(cwd)
    for descriptor, name, mode in ((0, os.devnull, os.O_RDONLY),
                                   (1, outputs / "stdout", os.O_WRONLY | os.O_CREAT),
                                   (2, outputs / "stderr", os.O_WRONLY | os.O_CREAT)):
        os.dup2(os.open(name, mode, 0o644), descriptor)
    sys.stdin = open(0, closefd=False)  # noqa: SIM115 - the process's own descriptors
    sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115
    sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
    code = 70
    try:
        code = navexplain.sim.cli.main(argv)
    except SystemExit as exit_request:  # argparse's usage errors
        code = exit_request.code if isinstance(exit_request.code, int) else 1
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def run_all(commands: list[dict], scratch: Path) -> list[dict]:
    """Run each command in a forked child, one after another; their results in order."""
    navexplain.sim.cli.build_parser()  # import every command module before forking
    results = []
    for index, command in enumerate(commands):
        outputs = scratch / str(index)
        outputs.mkdir()
        pid = os.fork()
        if pid == 0:
            _child(command["argv"], command["cwd"], outputs)
        _, status = os.waitpid(pid, 0)
        results.append({"code": os.waitstatus_to_exitcode(status),
                        **{name: (outputs / name).read_text(errors="replace")
                           for name in ("stdout", "stderr")}})
    return results


if __name__ == "__main__":
    json.dump(run_all(json.load(sys.stdin), Path(sys.argv[1])), sys.stdout)
