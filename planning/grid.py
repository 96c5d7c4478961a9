"""The typed grid map: cell kinds, the map object, named regions and place names.

Map legend (one symbol per cell):

    ``.`` corridor, ``x`` crowded passage, ``#`` obstacle, ``S`` start,
    ``D`` destination, ``L`` landmark.

Cell ids are row-major from the top-left, starting at 0: cell ``row * num_cols + col``
(the paper's "grid 12" is row 2, column 2 of the 5x5 map). North is up (row - 1).
"""

from __future__ import annotations

import enum
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from navexplain.planning.errors import MapError

__all__ = ["CELL_ID_LIKE", "CellKind", "GridMap"]

#: Place names that read as a cell id ("12", "grid 12", "the cell 7"): a user writing one
#: means the cell with that id, so a place may not be called so.
CELL_ID_LIKE = re.compile(r"(?:the\s+)?(?:(?:grid|cell|state)\s*)?#?\s*[0-9]+", re.IGNORECASE)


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


_SYMBOLS = {
    CellKind.CORRIDOR: ".",
    CellKind.CROWDED: "x",
    CellKind.OBSTACLE: "#",
    CellKind.START: "S",
    CellKind.DESTINATION: "D",
    CellKind.LANDMARK: "L",
}


@dataclass(frozen=True, eq=False)
class GridMap:
    """A grid world: cell kinds, named regions and place names.

    Construction checks the map (the parser checks the same with file positions first):
    a non-empty 2-D grid of ``CellKind`` codes with exactly one start and one destination,
    and regions and names that refer to free cells. Region cells are stored sorted and
    without repeats.

    Attributes:
        kinds: ``(num_rows, num_cols)`` array of ``CellKind`` codes, dtype uint8, read-only.
        name: a short name, e.g. ``"paper"``.
        description: one line saying what the map is.
        regions: region name -> sorted tuple of free cell ids (e.g. ``highways``).
        names: cell id -> place name for the high-level corpus (e.g. ``"the kitchen"``).
        source: the file the map was read from, for messages.

    Raises:
        MapError: when the grid, a region or a name breaks the rules above.
    """

    kinds: np.ndarray
    name: str = ""
    description: str = ""
    regions: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    names: Mapping[int, str] = field(default_factory=dict)
    source: str = "<string>"
    _start: int = field(init=False, repr=False)
    _destination: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        kinds = np.array(self.kinds, dtype=np.uint8, order="C")  # a private, frozen copy
        if kinds.ndim != 2 or kinds.size == 0:
            raise MapError(f"a map is a non-empty 2-D grid, got an array of shape "
                           f"{kinds.shape}", self.source)
        if int(kinds.max()) > max(CellKind):
            raise MapError(f"unknown cell code {int(kinds.max())}; the codes are those of "
                           "CellKind (0 to 5)", self.source)
        kinds.setflags(write=False)
        object.__setattr__(self, "kinds", kinds)
        flat = kinds.ravel()
        for kind, attribute in ((CellKind.START, "_start"),
                                (CellKind.DESTINATION, "_destination")):
            cells = np.flatnonzero(flat == kind)
            if len(cells) != 1:
                raise MapError(f"a map has exactly one {kind.name.lower()}, this one has "
                               f"{len(cells)}", self.source)
            object.__setattr__(self, attribute, int(cells[0]))
        regions = {str(name): self._free_cells(cells, f"region '{name}'")
                   for name, cells in self.regions.items()}
        object.__setattr__(self, "regions", MappingProxyType(regions))
        cells = self._free_cells(self.names, "names")  # checked; the order is the map's
        names = {int(cell): str(place) for cell, place in self.names.items()}
        if len(names) != len(cells):
            raise MapError("names: a cell is named twice", self.source)
        for cell, place in names.items():
            if CELL_ID_LIKE.fullmatch(place.strip()):
                raise MapError(f"names: cell {cell} is called {place.strip()!r}, which reads "
                               "as a cell id; give the place a name with a word in it",
                               self.source)
        object.__setattr__(self, "names", MappingProxyType(names))

    def _free_cells(self, cells: object, what: str) -> tuple[int, ...]:
        """``cells`` as sorted distinct ints, after checking they are free cells (vectorised)."""
        ids = np.array([int(cell) for cell in cells], dtype=np.int64)  # type: ignore[attr-defined]
        on_map = (ids >= 0) & (ids < self.num_cells)
        free = np.zeros(len(ids), dtype=bool)
        free[on_map] = self.kinds.ravel()[ids[on_map]] != CellKind.OBSTACLE
        if not free.all():
            raise MapError(f"{what}: cell {int(ids[~free][0])} is not a free cell of this "
                           f"{self.num_rows}x{self.num_cols} map", self.source)
        return tuple(np.unique(ids).tolist())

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

    __hash__ = None  # type: ignore[assignment]  # equality compares arrays: not hashable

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
        return self._start

    @property
    def destination(self) -> int:
        """The destination cell."""
        return self._destination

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
