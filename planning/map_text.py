"""Where things are in a map file's text: offsets, keys and array items as line and column.

Used by ``navexplain.planning.map_format`` for its error messages. Lines and columns are 1-based and
count characters; a key is found bare (``highways``), quoted (``"main hall"``), dotted
(``regions.highways``), in a table (``[regions]``) or in an inline table.
"""

from __future__ import annotations

import functools
import json
import re

import numpy as np
from navexplain.planning.errors import MapError

__all__ = ["Locator"]


class Locator:
    """Turns character offsets and keys of a map file's text into (line, column)."""

    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self.layout_span = (0, 0)  # the layout's body, where no key is searched

    @functools.cached_property
    def line_starts(self) -> np.ndarray:
        """Offset of the first character of each line (computed for the first error only)."""
        return np.array([0] + [match.end() for match in re.finditer("\n", self.text)])

    def position(self, offset: int) -> tuple[int, int]:
        """1-based (line, column) of the character at ``offset``."""
        line = int(np.searchsorted(self.line_starts, offset, side="right"))
        return line, offset - int(self.line_starts[line - 1]) + 1

    def error(self, message: str, offset: int | None) -> MapError:
        """A MapError at ``offset`` (the start of the file when None)."""
        return MapError(message, self.source, *self.position(offset or 0))

    def key_offset(self, key: str, table: str | None = None) -> int | None:
        """Offset of ``key = ...`` (bare, quoted or dotted) at the top level or in ``[table]``.

        Falls back to the table's header, then None. Matches inside the layout are skipped.
        """
        forms = "|".join(re.escape(form) for form in (
            key, json.dumps(key), json.dumps(key, ensure_ascii=False), f"'{key}'"))
        start, end = 0, len(self.text)
        if table is not None:
            header = self._search(rf"^[ \t]*\[[ \t]*{re.escape(table)}[ \t]*\]", 0, end)
            dotted = self._search(rf"^[ \t]*{re.escape(table)}[ \t]*\.[ \t]*(?:{forms})"
                                  r"[ \t]*=", 0, end)
            if header is None:  # a dotted key, an inline table, or the table is missing
                if dotted is not None:
                    return _key_start(dotted)
                outer = self.key_offset(table)
                inline = None if outer is None else re.compile(
                    rf"[{{,][ \t]*((?:{forms})[ \t]*=)").search(self.text, outer)
                return inline.start(1) if inline else outer
            start = header.end()
            following = self._search(r"^[ \t]*\[", start, end)
            end = following.start() if following else end
        else:
            first_table = self._search(r"^[ \t]*\[", 0, end)
            end = first_table.start() if first_table else end
        match = self._search(rf"^[ \t]*(?:{forms})[ \t]*=", start, end)
        if match is None and table is None:  # a table header or a dotted key
            match = self._search(rf"^[ \t]*(?:\[[ \t]*(?:{forms})[ \t]*\]|(?:{forms})[ \t]*\.)",
                                 0, len(self.text))
        if match is None:
            return start if table is not None else None
        return _key_start(match)

    def value_offset(self, key_offset: int | None) -> int | None:
        """Offset of the value after ``key =`` at ``key_offset``."""
        if key_offset is None:
            return None
        match = re.compile(r"[^=\n]*=[ \t]*").match(self.text, key_offset)
        return match.end() if match else key_offset

    def item_offset(self, list_offset: int | None, index: int) -> int | None:
        """Offset of item ``index`` of the TOML array that starts at ``list_offset``."""
        if list_offset is None:
            return None
        item = re.compile(r"""\s+|#[^\n]*|[,\[]|"(?:[^"\\\n]|\\.)*"|'[^'\n]*'|[^\s,\[\]#]+""")
        offset, seen = list_offset + 1, 0
        while offset < len(self.text) and self.text[offset] != "]":
            match = item.match(self.text, offset)
            if match is None:
                break
            if match[0][0] not in " \t\r\n#,[":
                if seen == index:
                    return offset
                seen += 1
            offset = match.end()
        return list_offset

    def _search(self, pattern: str, start: int, end: int) -> re.Match | None:
        """First match of ``pattern`` in ``text[start:end]`` outside the layout's body."""
        regex = re.compile(pattern, re.MULTILINE)
        body_start, body_end = self.layout_span
        for part_start, part_end in ((start, min(end, body_start)), (max(start, body_end), end)):
            if part_start < part_end:
                match = regex.search(self.text, part_start, part_end)
                if match:
                    return match
        return None


def _key_start(match: re.Match) -> int:
    """Offset of the key in a ``key =`` match (after the indentation)."""
    return match.start() + len(match[0]) - len(match[0].lstrip())
