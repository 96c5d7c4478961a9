"""The process's standard streams and stop signals, made safe for the command line.

* A closed standard descriptor (``navexplain plan paper >&-``, ``chat paper <&-``) is
  opened on the null device, so writes go nowhere instead of crashing, a closed input
  reads as its end, and no file the run opens later lands on descriptor 1 (where
  PyBullet's own output would then be written into it).
* Output that the stream's encoding cannot hold (``PYTHONIOENCODING=ascii`` and a map
  whose names hold emoji) is written as backslash escapes, never a crash.
* SIGTERM (sent by ``timeout``, systemd, Docker and CI) and SIGHUP (a closed terminal)
  raise ``Terminated``, a ``KeyboardInterrupt``, so a run stops as at Ctrl-C: all or
  nothing (``navexplain.sim.cli.folders``), one line on stderr, exit code 128 + the
  signal's number (143 for SIGTERM, 129 for SIGHUP).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Iterator

__all__ = ["STOP_SIGNALS", "Terminated", "repair_standard_streams", "stop_signals_interrupt"]

#: The signals that stop a run the way Ctrl-C does.
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Terminated(KeyboardInterrupt):
    """The process received a stop signal (``STOP_SIGNALS``); ``signal`` is its number."""

    def __init__(self, number: int) -> None:
        super().__init__(signal.Signals(number).name)
        self.signal = number

    @property
    def exit_code(self) -> int:
        """128 + the signal's number, as shells report a process killed by it."""
        return 128 + self.signal


def repair_standard_streams() -> None:
    """Open closed standard descriptors on the null device; escape what cannot be encoded."""
    for descriptor, name in ((0, "stdin"), (1, "stdout"), (2, "stderr")):
        try:
            os.fstat(descriptor)
        except OSError:  # closed: the lowest free descriptor is this one
            opened = os.open(os.devnull, os.O_RDONLY if descriptor == 0 else os.O_WRONLY)
            if opened != descriptor:
                os.dup2(opened, descriptor)
                os.close(opened)
            setattr(sys, name, None)
        if getattr(sys, name) is None:
            setattr(sys, name, open(descriptor, "r" if descriptor == 0 else "w",  # noqa: SIM115
                                    encoding="utf-8", errors="replace", closefd=False))
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError):  # a test's capture, or closed
            stream.reconfigure(errors="backslashreplace")


def _stop(number: int, frame: object) -> None:
    """The stop signals' handler: further stop signals and Ctrl-C are ignored, then raise."""
    for other in (*STOP_SIGNALS, signal.SIGINT):
        signal.signal(other, signal.SIG_IGN)
    raise Terminated(number)


@contextlib.contextmanager
def stop_signals_interrupt() -> Iterator[None]:
    """While inside: SIGTERM and SIGHUP raise ``Terminated`` (main thread only).

    A stop signal the process started with ignored stays ignored: ``nohup`` ignores
    SIGHUP so that a run outlives its terminal, and a handler of ours would end it there.
    """
    try:
        previous = {signal.SIGINT: signal.getsignal(signal.SIGINT),
                    **{number: signal.signal(number, _stop) for number in STOP_SIGNALS
                       if signal.getsignal(number) is not signal.SIG_IGN}}
    except ValueError:  # not the main thread: signals stay as they are
        yield
        return
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
