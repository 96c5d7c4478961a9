"""Grid maps: the TOML map format, the typed map object, and bundled maps.

Map legend (one symbol per cell, cells separated by spaces, one row per line):

    ``.`` corridor, ``x`` crowded passage, ``#`` obstacle, ``S`` start,
    ``D`` destination, ``L`` landmark.

Cell ids are row-major from the top-left, starting at 0: cell ``row * num_cols + col``
(the paper's "grid 12" is row 2, column 2 of the 5x5 map). North is up (row - 1).
"""

from __future__ import annotations

import difflib
import enum
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from planning.errors import MapError, UnknownMapError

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


class CellKind(enum.IntEnum):
    """What occupies a cell; the value is the code stored in ``GridMap.kinds``."""

    CORRIDOR = 0
    CROWDED = 1
    OBSTACLE = 2
    START = 3
    DESTINATION = 4
    LANDMARK = 5

    @property
    def symbol(self) -> str:
        """The one-character symbol of this kind in the map format."""
        return _SYMBOLS[self]

    @property
    def is_free(self) -> bool:
        """Whether the robot may stand in a cell of this kind."""
        return self is not CellKind.OBSTACLE

    @property
    def is_crowded(self) -> bool:
        """Whether entering a cell of this kind costs one safety unit (the paper's R2)."""
        return self is CellKind.CROWDED

    @classmethod
    def from_symbol(cls, symbol: str) -> CellKind:
        """The kind written as ``symbol``; raises KeyError for an unknown symbol."""
        return _KINDS_BY_SYMBOL[symbol]


_SYMBOLS = {
    CellKind.CORRIDOR: ".",
    CellKind.CROWDED: "x",
    CellKind.OBSTACLE: "#",
    CellKind.START: "S",
    CellKind.DESTINATION: "D",
    CellKind.LANDMARK: "L",
}
_KINDS_BY_SYMBOL = {symbol: kind for kind, symbol in _SYMBOLS.items()}
_UNKNOWN_CODE = 255
# Byte -> kind code, for parsing a row of symbols in one vectorised step.
_CODE_OF_BYTE = np.full(256, _UNKNOWN_CODE, dtype=np.uint8)
for _kind, _symbol in _SYMBOLS.items():
    _CODE_OF_BYTE[ord(_symbol)] = _kind


@dataclass(frozen=True, eq=False)
class GridMap:
    """A grid world: cell kinds, named regions and place names.

    Attributes:
        kinds: ``(num_rows, num_cols)`` array of ``CellKind`` codes, dtype uint8.
        name: a short name, e.g. ``"paper"``.
        description: one line saying what the map is.
        regions: region name -> sorted tuple of free cell ids (e.g. ``highways``).
        names: cell id -> place name for the high-level corpus (e.g. ``"the kitchen"``).
        source: the file the map was read from, for messages.
    """

    kinds: np.ndarray
    name: str = ""
    description: str = ""
    regions: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    names: Mapping[int, str] = field(default_factory=dict)
    source: str = "<string>"

    def __post_init__(self) -> None:
        kinds = np.ascontiguousarray(self.kinds, dtype=np.uint8)
        kinds.setflags(write=False)
        object.__setattr__(self, "kinds", kinds)
        regions = {name: tuple(sorted(int(c) for c in cells))
                   for name, cells in self.regions.items()}
        object.__setattr__(self, "regions", MappingProxyType(regions))
        names = {int(cell): str(place) for cell, place in self.names.items()}
        object.__setattr__(self, "names", MappingProxyType(names))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridMap):
            return NotImplemented
        return (
            np.array_equal(self.kinds, other.kinds)
            and self.name == other.name
            and self.description == other.description
            and dict(self.regions) == dict(other.regions)
            and dict(self.names) == dict(other.names)
        )

    __hash__ = None  # type: ignore[assignment]  # mutable-looking array field: not hashable

    # -- geometry -------------------------------------------------------------------------
    @property
    def num_rows(self) -> int:
        """Number of rows."""
        return int(self.kinds.shape[0])

    @property
    def num_cols(self) -> int:
        """Number of columns."""
        return int(self.kinds.shape[1])

    @property
    def num_cells(self) -> int:
        """Number of cells, free or not."""
        return int(self.kinds.size)

    def cell(self, row: int, col: int) -> int:
        """The id of the cell at ``(row, col)``."""
        return int(row) * self.num_cols + int(col)

    def row_col(self, cell: int) -> tuple[int, int]:
        """The ``(row, col)`` of a cell id."""
        row, col = divmod(int(cell), self.num_cols)
        return row, col

    def contains(self, cell: int) -> bool:
        """Whether ``cell`` is a valid cell id of this map."""
        return 0 <= int(cell) < self.num_cells

    def kind(self, cell: int) -> CellKind:
        """The kind of the cell with id ``cell``."""
        return CellKind(int(self.kinds.flat[int(cell)]))

    def is_free(self, cell: int) -> bool:
        """Whether ``cell`` is on the map and not an obstacle."""
        return self.contains(cell) and self.kind(cell).is_free

    def is_crowded(self, cell: int) -> bool:
        """Whether ``cell`` is a crowded passage."""
        return self.kind(cell).is_crowded

    # -- special cells --------------------------------------------------------------------
    @property
    def free_mask(self) -> np.ndarray:
        """Boolean ``(num_rows, num_cols)`` array, True where the robot may stand."""
        return self.kinds != CellKind.OBSTACLE

    @property
    def crowded_mask(self) -> np.ndarray:
        """Boolean ``(num_rows, num_cols)`` array, True on crowded passages."""
        return self.kinds == CellKind.CROWDED

    def cells_of_kind(self, kind: CellKind) -> tuple[int, ...]:
        """Ids of all cells of ``kind``, in increasing order."""
        return tuple(int(c) for c in np.flatnonzero(self.kinds.ravel() == kind))

    @property
    def start(self) -> int:
        """The start cell."""
        return self.cells_of_kind(CellKind.START)[0]

    @property
    def destination(self) -> int:
        """The destination cell."""
        return self.cells_of_kind(CellKind.DESTINATION)[0]

    @property
    def landmarks(self) -> tuple[int, ...]:
        """The landmark cells, in increasing order."""
        return self.cells_of_kind(CellKind.LANDMARK)

    @property
    def critical_cells(self) -> frozenset[int]:
        """The paper's critical states: the start, the landmarks and the destination."""
        return frozenset((self.start, self.destination, *self.landmarks))

    def place_name(self, cell: int) -> str | None:
        """The place name of ``cell`` for the high-level corpus, or None for a plain cell.

        A name from the map's ``[names]`` table wins; otherwise the start, destination and
        landmarks are "the start", "the destination", and "the landmark" (or
        "landmark 1", "landmark 2", ... when there are several).
        """
        cell = int(cell)
        if cell in self.names:
            return self.names[cell]
        kind = self.kind(cell)
        if kind is CellKind.START:
            return "the start"
        if kind is CellKind.DESTINATION:
            return "the destination"
        if kind is CellKind.LANDMARK:
            landmarks = self.landmarks
            if len(landmarks) == 1:
                return "the landmark"
            return f"landmark {landmarks.index(cell) + 1}"
        return None

    def regions_of(self, cell: int) -> tuple[str, ...]:
        """Names of the regions that contain ``cell``, in the map's order."""
        return tuple(name for name, cells in self.regions.items() if int(cell) in cells)

    def with_obstacle(self, cell: int) -> GridMap:
        """A copy of this map with ``cell`` turned into an obstacle (for "what if" questions).

        Raises:
            MapError: when ``cell`` is the start or the destination, or not on the map.
        """
        if not self.contains(cell):
            raise MapError(f"cell {cell} is not on this {self.num_rows}x{self.num_cols} map",
                           self.source)
        if self.kind(cell) in (CellKind.START, CellKind.DESTINATION):
            raise MapError(f"cell {cell} is the {self.kind(cell).name.lower()}; it cannot be "
                           "blocked", self.source)
        kinds = self.kinds.copy()
        kinds.flat[int(cell)] = CellKind.OBSTACLE
        regions = {name: tuple(c for c in cells if c != cell)
                   for name, cells in self.regions.items()}
        names = {c: n for c, n in self.names.items() if c != cell}
        return GridMap(kinds, self.name, self.description, regions, names, self.source)


# -- parsing ------------------------------------------------------------------------------
_TOML_POSITION = re.compile(r"\(at line (\d+), column (\d+)\)")
_LAYOUT_KEY = re.compile(r'^[ \t]*layout[ \t]*=[ \t]*("""|\'\'\'|"|\')', re.MULTILINE)
_KNOWN_KEYS = ("name", "description", "layout", "regions", "names")


class _Locator:
    """Finds the line and column of things in a map file's text, for error messages."""

    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self.lines = text.splitlines()

    def error(self, message: str, line: int | None = None, column: int | None = None) -> MapError:
        return MapError(message, self.source, line, column)

    def find(self, pattern: str, after_line: int = 0) -> tuple[int | None, int | None]:
        """1-based (line, column) of the first match of regex ``pattern`` at or after a line."""
        regex = re.compile(pattern)
        for number, line in enumerate(self.lines[after_line:], start=after_line + 1):
            match = regex.search(line)
            if match:
                return number, match.start() + 1
        return None, None

    def table_entry(self, table: str, key: str) -> tuple[int | None, int | None]:
        """Position of ``key = ...`` inside ``[table]`` (quoted or bare), else of the header."""
        header_line, header_col = self.find(rf"^\s*\[\s*{re.escape(table)}\s*\]")
        after = header_line or 0
        quoted = re.escape(key)
        line, column = self.find(rf"^\s*(\"{quoted}\"|'{quoted}'|{quoted})\s*=", after)
        if line is None:
            return header_line, header_col
        return line, column


def parse_map(text: str, source: str = "<string>") -> GridMap:
    r"""Parse a map from the text of a TOML map file.

    Args:
        text: the file's contents.
        source: the file name used in error messages.

    Returns:
        The map.

    Raises:
        MapError: naming the file, line and column of the first problem found.

    Example:
        >>> grid_map = parse_map("layout = '''\nS . x\n# L D\n'''")
        >>> grid_map.start, grid_map.destination, grid_map.landmarks
        (0, 5, (4,))
    """
    locator = _Locator(text, source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        position = _TOML_POSITION.search(message)
        detail = _TOML_POSITION.sub("", message).strip()
        if position:
            raise locator.error(f"not valid TOML: {detail}", int(position[1]),
                                int(position[2])) from None
        end = len(locator.lines) or 1  # tomllib reports "at end of document" without a line
        raise locator.error(f"not valid TOML: {detail}", end, len(locator.lines[-1]) + 1
                            if locator.lines else 1) from None

    for key in document:
        if key not in _KNOWN_KEYS:
            line, column = locator.find(rf"^\s*\[?\s*{re.escape(key)}\b")
            hint = difflib.get_close_matches(key, _KNOWN_KEYS, n=1)
            suggestion = (f"; did you mean '{hint[0]}'?" if hint
                          else f"; known keys: {', '.join(_KNOWN_KEYS)}")
            raise locator.error(f"unknown key '{key}'{suggestion}", line, column)
    for key in ("name", "description"):
        if key in document and not isinstance(document[key], str):
            line, column = locator.find(rf"^\s*{key}\s*=")
            raise locator.error(f"'{key}' must be a string", line, column)
    if "layout" not in document:
        raise locator.error('missing the \'layout\' key: add layout = """ ... """ with one '
                            "row of cells per line", 1, 1)
    if not isinstance(document["layout"], str):
        line, column = locator.find(r"^\s*layout\s*=")
        raise locator.error("'layout' must be a string of rows", line, column)

    kinds = _parse_layout(document["layout"], locator)
    regions = _parse_regions(document.get("regions", {}), kinds, locator)
    names = _parse_names(document.get("names", {}), kinds, locator)
    return GridMap(kinds, document.get("name", Path(source).stem if source != "<string>" else ""),
                   document.get("description", ""), regions, names, source)


def _layout_rows(layout: str, locator: _Locator) -> list[tuple[str, int, int]]:
    """The non-blank layout rows with the 1-based file line and column offset of each."""
    match = _LAYOUT_KEY.search(locator.text)
    raw_rows = layout.split("\n")
    if match is None:  # layout given in some other TOML form: positions are approximate
        first_line, first_offset = locator.find(r"^\s*layout\s*=")[0] or 1, 0
    else:
        first_line = locator.text.count("\n", 0, match.start()) + 1
        first_offset = match.end() - match.start() + (match.start() - locator.text.rfind(
            "\n", 0, match.start()) - 1)
        if match[1] in ('"""', "'''") and locator.text[match.end():match.end() + 1] == "\n":
            first_line, first_offset = first_line + 1, 0  # TOML trims the first newline
    rows = []
    for index, row in enumerate(raw_rows):
        if row.strip():
            rows.append((row, first_line + index, first_offset if index == 0 else 0))
    return rows


def _parse_layout(layout: str, locator: _Locator) -> np.ndarray:
    rows = _layout_rows(layout, locator)
    if not rows:
        line, column = locator.find(r"^\s*layout\s*=")
        raise locator.error("the layout has no rows", line, column)
    grid = np.empty((len(rows), 0), dtype=np.uint8)
    width = None
    for index, (row, line, offset) in enumerate(rows):
        tokens = row.split()
        if any(len(token) != 1 for token in tokens):
            bad = next(t for t in tokens if len(t) != 1)
            column = offset + _token_column(row, tokens, tokens.index(bad))
            raise locator.error(f"cells must be single symbols separated by spaces, got "
                                f"'{bad}' (legend: . x # S D L)", line, column)
        # Non-ASCII symbols become "?", which the lookup table marks unknown.
        codes = _CODE_OF_BYTE[np.frombuffer("".join(tokens).encode("ascii", "replace"),
                                            dtype=np.uint8)]
        if (codes == _UNKNOWN_CODE).any():
            position = int(np.flatnonzero(codes == _UNKNOWN_CODE)[0])
            column = offset + _token_column(row, tokens, position)
            raise locator.error(f"unknown cell symbol '{tokens[position]}'; the legend is "
                                ". corridor, x crowded, # obstacle, S start, D destination, "
                                "L landmark", line, column)
        if width is None:
            width = len(tokens)
            grid = np.empty((len(rows), width), dtype=np.uint8)
        elif len(tokens) != width:
            column = offset + (_token_column(row, tokens, width) if len(tokens) > width
                               else len(row.rstrip()) + 1)
            raise locator.error(f"row {index + 1} has {len(tokens)} cells but row 1 has "
                                f"{width}; all rows must be the same length", line, column)
        grid[index] = codes
    _check_unique(grid, CellKind.START, "start 'S'", rows, locator)
    _check_unique(grid, CellKind.DESTINATION, "destination 'D'", rows, locator)
    return grid


def _token_column(row: str, tokens: list[str], index: int) -> int:
    """1-based column of ``tokens[index]`` within ``row``."""
    position = 0
    for token_index, token in enumerate(tokens):
        position = row.index(token, position)
        if token_index == index:
            return position + 1
        position += len(token)
    return len(row) + 1


def _check_unique(grid: np.ndarray, kind: CellKind, what: str,
                  rows: list[tuple[str, int, int]], locator: _Locator) -> None:
    found = np.argwhere(grid == kind)
    if len(found) == 0:
        line, column = locator.find(r"^\s*layout\s*=")
        raise locator.error(f"the layout has no {what}; put exactly one in it", line, column)
    if len(found) > 1:
        row, col = (int(v) for v in found[1])
        text, line, offset = rows[row]
        column = offset + _token_column(text, text.split(), col)
        first_row, first_col = (int(v) for v in found[0])
        raise locator.error(f"a second {what} (the first is at row {first_row + 1}, column "
                            f"{first_col + 1} of the layout); a map has exactly one",
                            line, column)


def _check_cell(value: object, kinds: np.ndarray, what: str, position: tuple, locator: _Locator,
                ) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise locator.error(f"{what}: cell ids are integers, got {value!r}", *position)
    rows, cols = kinds.shape
    if not 0 <= value < kinds.size:
        raise locator.error(f"{what}: cell {value} is not on this {rows}x{cols} map "
                            f"(cells 0 to {kinds.size - 1})", *position)
    if kinds.flat[value] == CellKind.OBSTACLE:
        row, col = divmod(value, cols)
        raise locator.error(f"{what}: cell {value} (row {row + 1}, column {col + 1}) is an "
                            "obstacle", *position)
    return value


def _parse_regions(table: object, kinds: np.ndarray, locator: _Locator) -> dict:
    if not isinstance(table, dict):
        raise locator.error("'regions' must be a table: [regions] then name = [cell ids]",
                            *locator.find(r"^\s*regions\s*="))
    regions = {}
    for name, cells in table.items():
        position = locator.table_entry("regions", name)
        if not isinstance(cells, list):
            raise locator.error(f"region '{name}' must be a list of cell ids", *position)
        regions[name] = tuple(_check_cell(c, kinds, f"region '{name}'", position, locator)
                              for c in cells)
    return regions


def _parse_names(table: object, kinds: np.ndarray, locator: _Locator) -> dict:
    if not isinstance(table, dict):
        raise locator.error('\'names\' must be a table: [names] then "12" = "the kitchen"',
                            *locator.find(r"^\s*names\s*="))
    names = {}
    for key, place in table.items():
        position = locator.table_entry("names", key)
        if not key.strip().isdigit():
            raise locator.error(f"names: keys are cell ids such as \"12\", got '{key}'",
                                *position)
        if not isinstance(place, str) or not place.strip():
            raise locator.error(f"names: the name of cell {key} must be a non-empty string",
                                *position)
        cell = _check_cell(int(key), kinds, f"names '{key}'", position, locator)
        names[cell] = place.strip()
    return names


# -- formatting ---------------------------------------------------------------------------
def _toml_string(value: str) -> str:
    escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def format_map(grid_map: GridMap) -> str:
    """Write a map in the TOML map format; ``parse_map(format_map(m)) == m``."""
    lines = []
    if grid_map.name:
        lines.append(f"name = {_toml_string(grid_map.name)}")
    if grid_map.description:
        lines.append(f"description = {_toml_string(grid_map.description)}")
    symbols = np.array([kind.symbol for kind in CellKind])
    rows = "\n".join(" ".join(row) for row in symbols[grid_map.kinds])
    lines.append(f'layout = """\n{rows}\n"""')
    if grid_map.regions:
        lines.append("\n[regions]")
        lines += [f"{_toml_key(name)} = [{', '.join(map(str, cells))}]"
                  for name, cells in grid_map.regions.items()]
    if grid_map.names:
        lines.append("\n[names]")
        lines += [f'"{cell}" = {_toml_string(place)}' for cell, place in grid_map.names.items()]
    return "\n".join(lines) + "\n"


# -- loading ------------------------------------------------------------------------------
def _maps_folder():
    from assets import asset_path  # assets ships with the distribution as package data

    return asset_path("maps")


def bundled_map_names() -> tuple[str, ...]:
    """Names of the maps shipped in ``assets/maps/``, sorted."""
    return tuple(sorted(entry.name[:-5] for entry in _maps_folder().iterdir()
                        if entry.name.endswith(".toml")))


def load_map(map_or_path: str | Path) -> GridMap:
    """Load a map given as a file path or as the name of a bundled map (e.g. ``"paper"``).

    Raises:
        UnknownMapError: when it is neither an existing file nor a bundled map's name.
        MapError: when the file cannot be read as text or is malformed.
    """
    path = Path(map_or_path)
    if not path.exists():
        name = str(map_or_path)
        bundled = _maps_folder().joinpath(f"{name}.toml")
        if name.replace("_", "").replace("-", "").isalnum() and bundled.is_file():
            return _read_map(bundled.read_bytes(), f"{name}.toml")
        names = bundled_map_names()
        hint = difflib.get_close_matches(name, names, n=1)
        suggestion = f"did you mean '{hint[0]}'? " if hint else ""
        raise UnknownMapError(f"no map file or bundled map named '{name}'; {suggestion}"
                              f"bundled maps: {', '.join(names)}")
    if path.is_dir():
        raise MapError("is a folder, not a map file", str(path))
    try:
        size = path.stat().st_size
        if size > MAX_MAP_BYTES:
            raise MapError(f"the file is {size / 2**20:.0f} MB; maps are limited to "
                           f"{MAX_MAP_BYTES // 2**20} MB", str(path))
        data = path.read_bytes()
    except OSError as error:
        raise MapError(f"cannot read the file: {error.strerror}", str(path)) from None
    return _read_map(data, str(path))


def _read_map(data: bytes, source: str) -> GridMap:
    if b"\x00" in data:
        raise MapError("not a text file (it contains NUL bytes); a map is a TOML text file",
                       source)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        column = error.start - (data.rfind(b"\n", 0, error.start) + 1) + 1
        raise MapError("not UTF-8 text; a map is a TOML text file", source, line,
                       column) from None
    return parse_map(text, source)
