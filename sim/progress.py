"""Progress of long jobs: the one callback every long-running function of the library takes.

A job calls ``progress(done, total, message)``:

* ``total`` a number: ``done`` of ``total`` units are finished (``"rendering frames"``, 40
  of 200); the last call has ``done == total``;
* ``total`` None: one event worth a line of its own (``"step 3: grid 22 north -> grid
  17"``), ``done`` counting the events from 1.

The library only calls it; showing it is the front end's business
(``navexplain.sim.cli.progress.StderrProgress`` for the command line).
"""

from __future__ import annotations

from typing import Protocol

__all__ = ["Progress"]


class Progress(Protocol):
    """``progress(done, total_or_None, message)``; see the module's docstring."""

    def __call__(self, done: int, total: int | None, message: str) -> None:
        """Report ``done`` of ``total`` (or one event, when ``total`` is None)."""
