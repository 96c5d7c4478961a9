"""The ``cli`` fixture: run ``python -m navexplain`` as a real process, look at what it left."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

#: Every error line stays shorter than this (issue 13, defect 9).
LINE_LIMIT = 300


def as_from_a_terminal() -> None:
    """In the child before it starts: SIGINT at its default, as a terminal's foreground has.

    A shell starts its background jobs (a CI runner's, a test run with ``&``) with SIGINT
    ignored, the child inherits that, and Python then leaves it ignored: Ctrl-C could
    not reach the run, which is right for such a job but not what these tests are about.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def command(*arguments: str) -> list[str]:
    """The command line of ``navexplain ARGUMENTS`` in this interpreter."""
    return [sys.executable, "-m", "navexplain", *arguments]


def run(*arguments: str, cwd: Path, stdin: str = "", env: dict | None = None,
        **options) -> subprocess.CompletedProcess:
    """Run to the end; text output captured unless ``stdout``/``stderr`` say otherwise."""
    options = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, **options}
    return subprocess.run(command(*arguments), cwd=cwd, input=stdin, text=True, timeout=300,
                          env={**os.environ, **(env or {})}, **options)


def start(*arguments: str, cwd: Path, **options) -> subprocess.Popen:
    """Start in the background; stdout and stderr piped as text."""
    return subprocess.Popen(command(*arguments), cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **options)


def wait_for(path: Path, process: subprocess.Popen, timeout: float = 60) -> None:
    """Wait until ``path`` exists (and is not empty), failing if ``process`` ends first."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size:
            return
        if process.poll() is not None:
            raise AssertionError(f"the process ended ({process.returncode}) before {path} "
                                 f"appeared: {process.stderr.read()}")
        time.sleep(0.02)
    raise AssertionError(f"{path} did not appear within {timeout} s")


def left_in(folder: Path) -> list[str]:
    """The names of every file and folder under ``folder`` (hidden ones too), sorted."""
    return sorted(path.name for path in folder.rglob("*")) if folder.exists() else []


def one_error_line(stderr: str) -> str:
    """The single line of ``stderr``, checked to be one short error line without a traceback."""
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    assert len(lines[0]) < LINE_LIMIT, len(lines[0])
    return lines[0]


@pytest.fixture
def cli() -> SimpleNamespace:
    """The helpers of this module: ``cli.run(...)``, ``cli.start(...)``, ``cli.left_in(...)``."""
    return SimpleNamespace(run=run, start=start, wait_for=wait_for, left_in=left_in,
                           one_error_line=one_error_line, command=command,
                           LINE_LIMIT=LINE_LIMIT)
