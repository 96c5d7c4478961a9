"""The command line's progress reporter: every long job reports on standard error.

``StderrProgress`` is a ``navexplain.sim.progress.Progress``. Standard output carries only
results (what ``--json`` users parse); progress goes to standard error, and is shown on a
terminal and off it alike:

* events (``total`` None, e.g. each executed step) are one line each; a reporter made with
  ``events="overwrite"`` shows them on one rewritten line on a terminal and not at all
  elsewhere (the dialogue commands, whose narration follows anyway);
* counted work (``done`` of ``total``, e.g. GIF frames) is one rewritten line on a
  terminal; elsewhere a line at the first unit, then at most one every ``interval``
  seconds, and one at the end: ``rendering frames 40/200``.
"""

from __future__ import annotations

import shutil
import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO

from navexplain.sim.progress import Progress

__all__ = ["StderrProgress", "timed"]


class StderrProgress:
    """Progress lines on standard error (see the module's docstring).

    Args:
        stream: where to write (default: ``sys.stderr`` at each call).
        events: ``"lines"`` (each event on its own line) or ``"overwrite"``.
        interval: seconds between two lines of counted work off a terminal.
        clock: the time in seconds (``time.monotonic``; a test may pass its own).
    """

    def __init__(self, stream: TextIO | None = None, events: str = "lines",
                 interval: float = 2.0, clock: Callable[[], float] = time.monotonic) -> None:
        if events not in ("lines", "overwrite"):
            raise ValueError(f"events must be 'lines' or 'overwrite', got {events!r}")
        self._stream = stream
        self._events = events
        self._interval = interval
        self._clock = clock
        self._last: dict[str, float] = {}  # counted work: when its last line was written
        self._pending = False  # a rewritten terminal line is showing

    @property
    def stream(self) -> TextIO:
        """The stream written to."""
        return self._stream if self._stream is not None else sys.stderr

    def __call__(self, done: int, total: int | None, message: str) -> None:
        """Report ``done`` of ``total`` (or one event, when ``total`` is None)."""
        terminal = self.stream.isatty()
        if total is None:
            if self._events == "lines":
                self._line(message)
            elif terminal:
                self._rewrite(message)
            return
        counted = f"{message} {done}/{total}"
        if terminal:
            self._rewrite(counted)
            if done >= total:
                self.finish()
            return
        now = self._clock()
        last = self._last.get(message)
        if last is None or done >= total or now - last >= self._interval:
            self._last[message] = now
            self._line(counted)

    def finish(self) -> None:
        """End a rewritten terminal line (call once the job is done)."""
        if self._pending:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._pending = False

    def _line(self, text: str) -> None:
        self.finish()
        self.stream.write(text + "\n")
        self.stream.flush()

    def _rewrite(self, text: str) -> None:
        width = max(1, shutil.get_terminal_size().columns - 1)
        self.stream.write(f"\r\033[K{text[:width]}")
        self.stream.flush()
        self._pending = True


def timed(progress: Progress, what: str, job: Callable[[], object],
          after: float = 1.0) -> object:
    """Run ``job``; if it is still running ``after`` seconds on, say ``what``, and when done.

    For jobs that cannot report as they go (one solver call): ``planning the shortest route
    on the 1000x1000 map...`` then ``...: done in 3.2 s``. A job done sooner (or one that
    fails sooner, whose error is then the only line) says nothing.
    """
    began = time.monotonic()
    said = threading.Event()

    def say_started() -> None:
        said.set()
        progress(1, None, f"{what}...")

    timer = threading.Timer(after, say_started)
    timer.daemon = True
    timer.start()
    try:
        result = job()
    finally:
        timer.cancel()
    if said.is_set():
        timer.join()
        progress(2, None, f"{what}: done in {time.monotonic() - began:.1f} s")
    return result
