"""The benchmark runner behind ``navexplain bench``: sections of rows, as a table or JSON.

A section is a module ``sim/bench/<name>.py`` listed in ``SECTIONS``. It defines

- ``TITLE``: one line saying what the section measures;
- ``rows(options: BenchOptions) -> Iterable[Row]``: the measurements, yielded one by one
  (the runner prints each row as it comes, so a long run shows progress).

A section measures inside this (warm) process and warms up its own code first (e.g.
compiled kernels). A peer that cannot be imported is reported by the section in one
``Row`` whose ``note`` says so, and the run goes on.
"""

from __future__ import annotations

import importlib
import json
import platform
import sys
import textwrap
from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple, TextIO

import numpy as np
from navexplain.sim.bench.maps import KINDS
from navexplain.sim.progress import Progress

__all__ = ["DEFAULT_SIZES", "SECTIONS", "BenchOptions", "Row", "format_row", "run_sections",
           "verdict"]

#: The sections, in the order they run.
SECTIONS = ("planning", "simulation", "rendering")
#: Map sizes N of the planning benchmarks (N x N random maps); 1000 only when asked
#: (``--sizes 10,50,100,200,500,1000``), so that ``navexplain bench`` stays short.
DEFAULT_SIZES = (10, 50, 100, 200, 500)
#: The table's width: a row whose note does not fit has it on the lines below, indented.
TABLE_WIDTH = 100


@dataclass(frozen=True)
class BenchOptions:
    """What to measure.

    Attributes:
        sizes: the map sizes N (each an N x N map).
        peers: whether to run the peers (stormpy, pymdptoolbox) as well.
        peer_max_size: the largest N a peer runs on by default (slow peers get a lower
            cap inside their section, stated in the table).
        seed: the seed of every random map.
        repeat: runs per measurement (the fastest is reported); None: by size.
        kinds: the planning map kinds (``navexplain.sim.bench.maps.KINDS``).
    """

    sizes: tuple[int, ...] = DEFAULT_SIZES
    peers: bool = True
    peer_max_size: int = 200
    seed: int = 0
    repeat: int | None = None
    kinds: tuple[str, ...] = KINDS


class Row(NamedTuple):
    """One measurement.

    Attributes:
        case: what ran, e.g. ``"navexplain shortest"`` or ``"stormpy safest"``.
        size: the problem size in words, e.g. ``"200x200"``.
        seconds: wall time of the measured part, or None when it did not run.
        peak_mib: peak memory of the measured part in MiB, or None when not measured.
        goal: the goal and whether it was met, e.g. ``"< 0.02 s: met"``.
        note: anything else (what was measured, checks, why a case was skipped).
    """

    case: str
    size: str
    seconds: float | None
    peak_mib: float | None = None
    goal: str = ""
    note: str = ""


def verdict(met: bool) -> str:
    """A goal's verdict in a row's ``goal`` text: ``"met"`` or ``"MISSED"``."""
    return "met" if met else "MISSED"


_COLUMNS = (("case", 32), ("size", 11), ("time", 10), ("peak MiB", 9), ("goal", 18),
            ("note", 0))


def format_row(row: Row) -> str:
    """The table line for ``row``, at most ``TABLE_WIDTH`` wide (the note wrapped below)."""
    seconds = "-" if row.seconds is None else _format_seconds(row.seconds)
    peak = "-" if row.peak_mib is None else f"{row.peak_mib:.1f}"
    cells = (row.case, row.size, seconds, peak, row.goal, row.note)
    line = "  ".join(cell.ljust(width) for cell, (_, width) in zip(cells, _COLUMNS,
                                                                    strict=True)).rstrip()
    if len(line) <= TABLE_WIDTH:
        return line
    measured = "  ".join(cell.ljust(width) for cell, (_, width) in zip(cells[:-1], _COLUMNS,
                                                                        strict=False)).rstrip()
    return "\n".join([measured, *textwrap.wrap(row.note, TABLE_WIDTH, initial_indent="    ",
                                               subsequent_indent="    ")])


def _format_seconds(seconds: float) -> str:
    """``0.0123`` as ``12.3 ms``, ``4.5`` as ``4.50 s``."""
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def _header() -> str:
    """The table's header line and rule."""
    line = "  ".join(name.ljust(width) for name, width in _COLUMNS).rstrip()
    return f"{line}\n{'-' * len(line)}"


def run_sections(names: Iterable[str], options: BenchOptions, as_json: bool,
                 out: TextIO = sys.stdout, progress: Progress | None = None) -> dict:
    """Run the named sections; print a table as rows come (or JSON at the end).

    ``progress`` is told of each row as it comes (``(n, None, "[section] case size: time")``),
    for ``--json`` runs, whose output comes only at the end.

    Returns the JSON document: ``{"machine": {...}, "options": {...}, "sections":
    [{"name", "title", "rows": [Row as dict]}]}``.
    """
    document: dict = {
        "machine": {"python": platform.python_version(), "numpy": np.__version__,
                    "processor": platform.machine(), "system": platform.system()},
        "options": {"sizes": list(options.sizes), "peers": options.peers,
                    "peer_max_size": options.peer_max_size, "seed": options.seed,
                    "kinds": list(options.kinds)},
        "sections": [],
    }
    for name in names:
        module = importlib.import_module(f"navexplain.sim.bench.{name}")
        section = {"name": name, "title": module.TITLE, "rows": []}
        document["sections"].append(section)
        if not as_json:
            out.write(f"\n[{name}] {module.TITLE}\n{_header()}\n")
            out.flush()
        for row in module.rows(options):
            section["rows"].append(row._asdict())
            if progress is not None:
                seconds = "-" if row.seconds is None else _format_seconds(row.seconds)
                progress(len(section["rows"]), None, f"[{name}] {row.case} {row.size}: {seconds}")
            if not as_json:
                out.write(format_row(row) + "\n")
                out.flush()
    if as_json:
        json.dump(document, out, indent=2)
        out.write("\n")
    return document
