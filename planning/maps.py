"""Grid maps: the typed map object, the TOML map format, and loading maps by path or name.

The map object and cell kinds live in ``navexplain.planning.grid``, the file format in
``navexplain.planning.map_format``; this module is where they meet the file system: ``load_map``
takes a file path or the name of a map bundled in ``assets/maps/`` (e.g. ``"paper"``).

Map legend (one symbol per cell, cells separated by spaces, one row per line):

    ``.`` corridor, ``x`` crowded passage, ``#`` obstacle, ``S`` start,
    ``D`` destination, ``L`` landmark.

Cell ids are row-major from the top-left, starting at 0: cell ``row * num_cols + col``
(the paper's "grid 12" is row 2, column 2 of the 5x5 map). North is up (row - 1).
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path

from navexplain.planning.errors import MapError, UnknownMapError, shortened
from navexplain.planning.grid import CellKind, GridMap
from navexplain.planning.map_format import format_map, parse_map

__all__ = [
    "CellKind",
    "GridMap",
    "bundled_map_names",
    "format_map",
    "load_map",
    "parse_map",
]

#: Largest map file read, in bytes: a 2000x2000 map is about 8 MB.
MAX_MAP_BYTES = 64 * 1024 * 1024
_BUNDLED_NAME = re.compile(r"[A-Za-z0-9_-]+")
#: Longest path or name echoed in full in a message; longer ones lose their middle.
_SHOWN_PATH = 200


def _maps_folder():
    from navexplain.assets import asset_path  # assets ships with the distribution as package data

    return asset_path("maps")


def bundled_map_names() -> tuple[str, ...]:
    """Names of the maps shipped in ``assets/maps/``, sorted."""
    return tuple(sorted(entry.name.removesuffix(".toml") for entry in _maps_folder().iterdir()
                        if entry.name.endswith(".toml")))


def load_map(map_or_path: str | Path) -> GridMap:
    """Load a map given as a file path or as the name of a bundled map (e.g. ``"paper"``).

    A path that exists wins over a bundled map of the same name.

    Raises:
        UnknownMapError: when it is neither an existing file nor a bundled map's name; the
            message suggests the closest bundled names.
        MapError: when the path is a folder, a device or a pipe, the file cannot be read,
            is not UTF-8 text, or is malformed (naming the file, line and column).
    """
    path = Path(map_or_path)
    try:
        exists = path.exists()
    except OSError as error:  # e.g. a name longer than the system allows
        raise MapError(f"cannot read the file: {error.strerror}",
                       shortened(str(path), _SHOWN_PATH)) from None
    if not exists:
        name = str(map_or_path)
        if _BUNDLED_NAME.fullmatch(name):
            bundled = _maps_folder().joinpath(f"{name}.toml")
            if bundled.is_file():
                return read_map_bytes(bundled.read_bytes(), f"{name}.toml")
        names = bundled_map_names()
        hints = difflib.get_close_matches(path.stem, names, n=2)
        suggestion = f"did you mean {' or '.join(repr(h) for h in hints)}? " if hints else ""
        what = "no such map file" if _BUNDLED_NAME.fullmatch(name) is None else (
            "no map file or bundled map named")
        raise UnknownMapError(f"{what} '{shortened(name, _SHOWN_PATH)}'; {suggestion}the "
                              f"bundled maps are {', '.join(names)}")
    if path.is_dir():
        raise MapError("is a folder, not a map file; give a .toml map file or a bundled "
                       "map's name", str(path))
    if not path.is_file():  # a pipe would block the read for ever
        raise MapError("is not a regular file (a device or a pipe); give a .toml map file or "
                       "a bundled map's name", str(path))
    try:
        size = path.stat().st_size
        if size > MAX_MAP_BYTES:
            raise MapError(f"the file is {size / 2**20:.0f} MB; maps are limited to "
                           f"{MAX_MAP_BYTES // 2**20} MB", str(path))
        data = path.read_bytes()
    except OSError as error:
        raise MapError(f"cannot read the file: {error.strerror}", str(path)) from None
    return read_map_bytes(data, str(path))


def read_map_bytes(data: bytes, source: str) -> GridMap:
    """Parse a map file's raw bytes: UTF-8 text (a leading byte-order mark is allowed).

    Raises:
        MapError: at the first NUL byte or invalid UTF-8 sequence (a binary file), or
            wherever ``parse_map`` finds a problem.
    """
    nul = data.find(b"\x00")
    if nul >= 0:
        raise MapError("not a text file (it contains NUL bytes); a map is a TOML text file",
                       source, *_byte_position(data, nul))
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise MapError(f"not UTF-8 text (byte 0x{data[error.start]:02x}); a map is a TOML "
                       "text file saved as UTF-8", source,
                       *_byte_position(data, error.start)) from None
    return parse_map(text, source)


def _byte_position(data: bytes, index: int) -> tuple[int, int]:
    """1-based (line, column in characters) of byte ``index`` of UTF-8-ish ``data``."""
    line_start = data.rfind(b"\n", 0, index) + 1
    prefix = data[line_start:index].decode("utf-8", errors="replace")
    return data.count(b"\n", 0, index) + 1, len(prefix) + 1
