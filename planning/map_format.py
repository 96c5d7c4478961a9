r"""The TOML map format: ``parse_map`` and its mirror ``format_map``.

A map file is TOML with a ``layout`` multi-line string (one row per line, one symbol per
cell, cells separated by spaces; legend in ``navexplain.planning.grid``) and the optional keys
``name``, ``description``, ``[regions]`` (region name -> list of cell ids) and ``[names]``
(cell id as a string key -> place name)::

    name = "tiny"
    layout = '''
    S . x
    # L D
    '''

    [regions]
    highways = [0, 1]

    [names]
    "5" = "the kitchen"

Every problem is a ``MapError`` naming the file, line and column (1-based, in characters).

Speed: the layout of a big map is most of the file. When it is a triple-quoted string
without escapes (every bundled and formatted map), its body is cut out before ``tomllib``
reads the rest, and it is parsed as bytes with NumPy (a 1000x1000 map in a few tens of
milliseconds); any other form goes through ``tomllib`` as a whole, with the same result.
"""

from __future__ import annotations

import datetime
import difflib
import json
import re
import tomllib
import unicodedata
from pathlib import Path

import numpy as np
from navexplain.planning.errors import MapError, shortened
from navexplain.planning.grid import CELL_ID_LIKE, CellKind, GridMap
from navexplain.planning.map_text import Locator

__all__ = ["format_map", "parse_map"]

_KNOWN_KEYS = ("name", "description", "layout", "regions", "names")
_LEGEND = ". corridor, x crowded, # obstacle, S start, D destination, L landmark"
_UNKNOWN_CODE = 255
_OBSTACLE = int(CellKind.OBSTACLE)
# Byte -> kind code, to read a whole layout in one vectorised lookup.
_CODE_OF_BYTE = np.full(256, _UNKNOWN_CODE, dtype=np.uint8)
for _kind in CellKind:
    _CODE_OF_BYTE[ord(_kind.symbol)] = _kind
# Kind code -> symbol byte, to write a layout in one lookup.
_BYTE_OF_CODE = np.array([ord(kind.symbol) for kind in CellKind], dtype=np.uint8)
# Byte -> whether it separates cells (space, tab, line end).
_IS_BLANK = np.zeros(256, dtype=bool)
_IS_BLANK[[ord(" "), ord("\t"), ord("\r"), ord("\n")]] = True
_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)")
_TRIPLE_LAYOUT = re.compile(r"^[ \t]*layout[ \t]*=[ \t]*(\"\"\"|''')", re.MULTILINE)


def parse_map(text: str, source: str = "<string>") -> GridMap:
    r"""Parse a map from the text of a TOML map file.

    Args:
        text: the file's contents.
        source: the file name used in error messages; its stem is the map's default name.

    Returns:
        The map.

    Raises:
        MapError: naming the file, line and column of the first problem found.

    Example:
        >>> grid_map = parse_map("layout = '''\nS . x\n# L D\n'''")
        >>> grid_map.start, grid_map.destination, grid_map.landmarks
        (0, 5, (4,))
    """
    locator = Locator(text, source)
    document, layout_offset = _read_toml(text, locator)
    for key in document:
        if key not in _KNOWN_KEYS:
            hint = difflib.get_close_matches(key, _KNOWN_KEYS, n=1)
            suggestion = (f"did you mean '{hint[0]}'?" if hint
                          else f"the keys are {', '.join(_KNOWN_KEYS)}")
            raise locator.error(f"unknown key '{shortened(key)}'; {suggestion}",
                                locator.key_offset(key))
    for key, expected in (("name", str), ("description", str), ("layout", str),
                          ("regions", dict), ("names", dict)):
        if key in document and not isinstance(document[key], expected):
            what = "a string" if expected is str else f"a table: [{key}]"
            raise locator.error(f"'{key}' must be {what}, got {_describe(document[key])}",
                                locator.value_offset(locator.key_offset(key)))
    if "name" in document and (problem := control_character(document["name"])):
        raise locator.error(f"the map's name {problem}",
                            locator.value_offset(locator.key_offset("name")))
    if "layout" not in document:
        raise locator.error('no \'layout\' key: add layout = """ ... """ with one row of '
                            "cells per line", 0)
    if layout_offset is None:  # escapes or a one-line string: find it in the text if we can
        found = text.find(document["layout"], locator.key_offset("layout") or 0)
        layout_offset = found if found >= 0 and document["layout"] else None
    kinds = _parse_layout(document["layout"], layout_offset, locator)
    regions = _parse_regions(document.get("regions", {}), kinds, locator)
    names = _parse_names(document.get("names", {}), kinds, locator)
    default_name = Path(source).stem if source != "<string>" else ""
    return GridMap(kinds, document.get("name", default_name), document.get("description", ""),
                   regions, names, source)


def _read_toml(text: str, locator: Locator) -> tuple[dict, int | None]:
    """The TOML document, and the offset of the layout's first character when it was cut out.

    A triple-quoted layout without escapes is replaced by as many newlines as it has (so
    later line numbers stay right) before ``tomllib`` reads the text; when the result shows
    the cut was not the document's ``layout`` key, the whole text is read normally.
    """
    cut = _cut_layout(text)
    if cut is not None:
        blanked, body_start, body_end = cut
        try:
            document = _loads(blanked, locator)
        except MapError:
            document = None  # report the error of the untouched text below
        placeholder = "\n" * text.count("\n", body_start, body_end)
        if document is not None and document.get("layout") == placeholder[1:]:
            trimmed = body_start + (1 if text.startswith("\n", body_start) else
                                    2 if text.startswith("\r\n", body_start) else 0)
            document["layout"] = text[trimmed:body_end]
            locator.layout_span = (body_start, body_end)
            return document, trimmed
    return _loads(text, locator), None


def _loads(text: str, locator: Locator) -> dict:
    """``tomllib.loads(text)``, its every failure a ``MapError`` at the offending place.

    Besides malformed TOML, ``tomllib`` fails on numbers of more than 4300 digits (Python's
    limit on ``int``, a ValueError) and on arrays or tables nested about 300 deep (a
    RecursionError).
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        position = _TOML_POSITION.search(message)
        detail = _TOML_POSITION.sub("", message).strip().rstrip(".")
        if position is None:  # "at end of document": point after the last character
            raise locator.error(f"not valid TOML: {detail}", len(text)) from None
        raise MapError(f"not valid TOML: {detail}", locator.source, int(position[1]),
                       int(position[2])) from None
    except ValueError:  # tomllib's int() on a number past Python's digit limit
        digits = re.search(r"[0-9_]{4300,}", text)
        raise locator.error("a number of more than 4300 digits; cell ids are whole numbers "
                            "from 0 to the number of cells less one",
                            digits.start() if digits else None) from None
    except RecursionError:
        nested = re.search(r"(?:[\[{][^\[{\]}\n]{0,20}){100,}", text)
        raise locator.error("arrays or tables nested too deeply for a map file (a map needs at "
                            "most a table of arrays)", nested.start() if nested else None) from None


def _cut_layout(text: str) -> tuple[str, int, int] | None:
    """``(text with the layout's body blanked, body start, body end)``, or None."""
    match = _TRIPLE_LAYOUT.search(text)
    if match is None:
        return None
    quote = match[1]
    body_start = match.end()
    body_end = text.find(quote, body_start)
    if body_end < 0 or text.startswith(quote[0], body_end + 3):
        return None  # unterminated, or quotes inside the body: let tomllib decide
    if quote == '"""' and "\\" in text[body_start:body_end]:
        return None  # escapes change the value: let tomllib decode them
    placeholder = "\n" * text.count("\n", body_start, body_end)
    return text[:body_start] + placeholder + text[body_end:], body_start, body_end


def _describe(value: object) -> str:
    """A TOML value's type in words, for 'expected X, got Y' messages."""
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, int | float):
        return f"a number ({value})"
    if isinstance(value, str):
        return f"a string ({json.dumps(value, ensure_ascii=False)[:40]})"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, datetime.date | datetime.time):
        return f"a date or time ({value})"
    return type(value).__name__


def _parse_layout(layout: str, offset: int | None, locator: Locator) -> np.ndarray:
    """The ``(rows, cols)`` kind codes of a layout whose first character is at ``offset``.

    Vectorised over the layout's characters: a cell is a non-blank character between
    blanks (spaces, tabs, line ends); rows are the lines that hold cells.
    """
    layout_key = locator.key_offset("layout")

    def fail(message: str, index: int | None) -> MapError:
        at_key = index is None or offset is None  # positions inside an escaped string: key
        return locator.error(message, layout_key if at_key else offset + index)

    # One byte per character ("?" stands for a non-ASCII one), so indices are offsets.
    data = np.frombuffer(layout.encode("ascii", "replace"), dtype=np.uint8)
    is_cell = ~_IS_BLANK[data]
    cells = np.flatnonzero(is_cell)
    if cells.size == 0:
        raise fail("the layout has no rows: write one row of cells per line", None)
    problems = []  # (index, message): the first in the layout is reported
    glued = np.flatnonzero(is_cell[:-1] & is_cell[1:])
    if glued.size:
        index = int(glued[0])
        token = re.match(r"\S+", layout[index:])[0]  # type: ignore[index]
        problems.append((index, f"cells are single symbols separated by spaces, got "
                                f"'{token}' (legend: {_LEGEND})"))
    codes = _CODE_OF_BYTE[data[cells]]
    unknown = np.flatnonzero(codes == _UNKNOWN_CODE)
    if unknown.size:
        index = int(cells[unknown[0]])
        problems.append((index, f"unknown cell symbol {layout[index]!r}; the legend is "
                                f"{_LEGEND}"))
    # Cells before each line end give the cells of each line; rows are non-empty lines.
    line_ends = np.flatnonzero(data == ord("\n"))
    bounds = np.concatenate(([0], np.searchsorted(cells, line_ends), [cells.size]))
    per_line = np.diff(bounds)
    row_starts = bounds[:-1][per_line > 0]
    counts = per_line[per_line > 0]
    width = int(counts[0])
    ragged = np.flatnonzero(counts != width)
    if ragged.size:
        row = int(ragged[0])
        count = int(counts[row])
        last = int(cells[row_starts[row] + min(count, width + 1) - 1])
        index = last if count > width else last + 1
        problems.append((index, f"row {row + 1} has {count} cells but row 1 has {width}; all "
                                "rows must be the same length"))
    if problems:
        index, message = min(problems, key=lambda problem: problem[0])
        raise fail(message, index)
    kinds = codes.reshape(len(row_starts), width)
    for kind in (CellKind.START, CellKind.DESTINATION):
        found = np.flatnonzero(codes == kind)
        what = f"{kind.name.lower()} '{kind.symbol}'"
        if found.size == 0:
            raise fail(f"the layout has no {what}; put exactly one in it", None)
        if found.size > 1:
            first_row, first_col = divmod(int(found[0]), width)
            raise fail(f"a second {what} (the first is at row {first_row + 1}, column "
                       f"{first_col + 1} of the layout); a map has exactly one",
                       int(cells[found[1]]))
    return kinds


def _cell_problem(value: object, kinds: np.ndarray) -> str | None:
    """What is wrong with ``value`` as a free cell id of ``kinds``, or None."""
    rows, cols = kinds.shape
    if isinstance(value, bool) or not isinstance(value, int):
        return f"cell ids are whole numbers from 0 to {kinds.size - 1}, got {_describe(value)}"
    if not 0 <= value < kinds.size:
        return f"cell {value} is not on this {rows}x{cols} map (cells 0 to {kinds.size - 1})"
    if kinds.flat[value] == CellKind.OBSTACLE:
        row, col = divmod(value, cols)
        return (f"cell {value} (row {row + 1}, column {col + 1}) is an obstacle; only free "
                "cells can be named")
    return None


def _are_distinct_free_cells(cells: list, kinds: np.ndarray) -> bool:
    """Whether ``cells`` are distinct free cell ids of ``kinds`` (vectorised)."""
    if not all(type(cell) is int for cell in cells):  # not bool, not float
        return False
    try:
        ids = np.array(cells, dtype=np.int64)
    except OverflowError:  # beyond 64 bits: certainly not on the map
        return False
    on_map = (ids >= 0) & (ids < kinds.size)
    return bool(on_map.all() and (kinds.ravel()[ids] != _OBSTACLE).all()
                and np.unique(ids).size == ids.size)


#: Control characters, line and paragraph separators (Unicode categories).
_CONTROL_CATEGORIES = frozenset({"Cc", "Zl", "Zp"})
#: The bidirectional embeddings, overrides and isolates, which reorder the text around them.
_BIDI = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def control_character(name: str) -> str | None:
    r"""Why ``name`` cannot name anything, when it holds a control character; None else.

    A line break or an ANSI escape in a name would reach the terminal raw (a line break
    makes a fake line of output; an escape recolours or moves the cursor; a bidirectional
    override reverses the text after it).

    Example:
        >>> control_character("the\nkitchen")
        "holds a control character ('\\n'); names are one line of printable text"
    """
    for character in name:
        if unicodedata.category(character) in _CONTROL_CATEGORIES or character in _BIDI:
            return (f"holds a control character ({character!r}); names are one line of "
                    "printable text")
    return None


# Positions are looked up only for an error: a region may list many cells.
def _parse_regions(table: dict, kinds: np.ndarray, locator: Locator) -> dict:
    """The ``[regions]`` table: region name -> tuple of free cell ids, without repeats."""
    regions = {}
    for name, cells in table.items():
        if not name.strip():
            raise locator.error("a region needs a name, got an empty one",
                                locator.key_offset(name, "regions"))
        if problem := control_character(name):
            raise locator.error(f"region {shortened(name)!r}: the name {problem}",
                                locator.key_offset(name, "regions"))
        if not isinstance(cells, list):
            raise locator.error(f"region '{shortened(name)}' must be an array of cell ids such as "
                                f"[0, 1, 2], got {_describe(cells)}",
                                locator.value_offset(locator.key_offset(name, "regions")))
        if _are_distinct_free_cells(cells, kinds):
            regions[name] = tuple(cells)
            continue
        seen: set[int] = set()  # something is wrong: find the first problem, item by item
        for index, cell in enumerate(cells):
            problem = _cell_problem(cell, kinds) or (
                f"cell {cell} is listed twice" if cell in seen else None)
            if problem:
                value = locator.value_offset(locator.key_offset(name, "regions"))
                raise locator.error(f"region '{shortened(name)}': {problem}",
                                    locator.item_offset(value, index))
            seen.add(cell)
        regions[name] = tuple(cells)
    return regions


def _parse_names(table: dict, kinds: np.ndarray, locator: Locator) -> dict:
    """The ``[names]`` table: cell id -> place name; names are unique."""
    cells_by_place: dict[str, int] = {}
    for key, place in table.items():
        if re.fullmatch(r"[0-9]{1,18}", key) is None:  # ASCII digits; longer is off every map
            raise locator.error(f"names: keys are cell ids such as \"12\", got "
                                f"{shortened(key)!r}",
                                locator.key_offset(key, "names"))
        problem = _cell_problem(int(key), kinds) or (
            f"cell {int(key)} is already named" if int(key) in cells_by_place.values() else None)
        if problem:
            raise locator.error(f"names '{key}': {problem}", locator.key_offset(key, "names"))
        if not isinstance(place, str) or not place.strip():
            problem = f"the name of cell {key} must be a non-empty string, got {_describe(place)}"
        elif control_character(place):
            problem = f"the name of cell {key}, {shortened(place)!r}, {control_character(place)}"
        elif CELL_ID_LIKE.fullmatch(place.strip()):
            problem = (f"the name of cell {key}, {shortened(place.strip())!r}, reads as a cell "
                       "id; give the place a name with a word in it")
        elif place.strip() in cells_by_place:
            problem = (f"'{place.strip()}' already names cell {cells_by_place[place.strip()]}; "
                       "each place name must be unique")
        if problem:
            raise locator.error(f"names: {problem}",
                                locator.value_offset(locator.key_offset(key, "names")))
        cells_by_place[place.strip()] = int(key)
    return {cell: place for place, cell in cells_by_place.items()}


# -- formatting ---------------------------------------------------------------------------
def _toml_string(value: str) -> str:
    """A TOML basic string: JSON's escapes are TOML's, plus DEL, which TOML forbids raw."""
    return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_key(key: str) -> str:
    """A bare key when TOML allows one, else a quoted key."""
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def format_map(grid_map: GridMap) -> str:
    r"""Write a map in the TOML map format; ``parse_map(format_map(m)) == m``.

    Example:
        >>> print(format_map(parse_map("layout = '''\nS . x\n# L D\n'''")), end="")
        layout = '''
        S . x
        # L D
        '''
    """
    lines = []
    if grid_map.name:
        lines.append(f"name = {_toml_string(grid_map.name)}")
    if grid_map.description:
        lines.append(f"description = {_toml_string(grid_map.description)}")
    rows, cols = grid_map.kinds.shape
    grid = np.full((rows, 2 * cols), ord(" "), dtype=np.uint8)
    grid[:, 0::2] = _BYTE_OF_CODE[grid_map.kinds]
    grid[:, -1] = ord("\n")
    lines.append(f"layout = '''\n{grid.tobytes().decode('ascii')}'''")
    if grid_map.regions:
        lines.append("\n[regions]")
        lines += [f"{_toml_key(name)} = [{', '.join(map(str, cells))}]"
                  for name, cells in grid_map.regions.items()]
    if grid_map.names:
        lines.append("\n[names]")
        lines += [f'"{cell}" = {_toml_string(place)}' for cell, place in grid_map.names.items()]
    return "\n".join(lines) + "\n"
