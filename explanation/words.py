"""The small word helpers every corpus and answer shares: one home for each.

* ``robot_sentence``: the paper's template "The robot <action> <place>." (and its variants
  with a leading phrase or an "(off route)" mark), ``robot_clause`` the same without the
  full stop, for the answers that go on ("..., because it is part of ...");
* ``number_word``: counts in words ("three", "twenty-four");
* ``strip_article``: "the start" -> "start";
* ``join_words``: "a, b and c";
* ``cell_id``: the id a phrase writes ("in grid 12", "cell #12", "12"), by the map
  format's ``CELL_ID_LIKE``;
* ``cells_text``: cells in prose ("grid 13", "grids 13, 8 and 9", "16 cells, from grid 125
  to grid 12").
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from navexplain.planning.grid import CELL_ID_LIKE

__all__ = ["cell_id", "cells_text", "join_words", "number_word", "robot_clause",
           "robot_sentence", "strip_article"]

_UNITS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine",
          "ten", "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen",
          "seventeen", "eighteen", "nineteen")
_TENS = ("", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety")
_LISTED_CELLS = 6  # longer lists of cells are summarised by their ends


def robot_clause(action_words: str, place_words: str) -> str:
    """The template's clause without its full stop: "The robot moves east in grid 12"."""
    return " ".join(f"The robot {action_words} {place_words}".split())


def robot_sentence(action_words: str, place_words: str, lead: str = "",
                   off_route: bool = False) -> str:
    """The template tau(V, s, a): "The robot moves east in grid 12.".

    ``lead`` comes first ("Heading east, the robot turns right in grid 86."); an off-route
    sentence is marked "(off route) ".

    Example:
        >>> robot_sentence("moves east", "in grid 12")
        'The robot moves east in grid 12.'
        >>> robot_sentence("turns right", "in grid 86", lead="Heading east,")
        'Heading east, the robot turns right in grid 86.'
    """
    prefix = "(off route) " if off_route else ""
    clause = robot_clause(action_words, place_words)
    if lead:
        clause = f"{lead} the{clause.removeprefix('The')}"
    return f"{prefix}{clause}."


def number_word(count: int) -> str:
    """A count below a hundred in words ("three", "twenty-four"), larger ones in digits.

    Example:
        >>> [number_word(n) for n in (0, 7, 20, 24, 100)]
        ['zero', 'seven', 'twenty', 'twenty-four', '100']
    """
    if not 0 <= count < 100:
        return str(count)
    if count < 20:
        return _UNITS[count]
    tens, units = divmod(count, 10)
    return _TENS[tens] + (f"-{_UNITS[units]}" if units else "")


def strip_article(name: str) -> str:
    """A name without its leading "the ": "the start" -> "start" (any other name as it is)."""
    return name[4:] if name.lower().startswith("the ") else name


_PREPOSITION = re.compile(r"^(?:in|at|from|on|into|to|through|after|past|of)\s+", re.IGNORECASE)
#: More digits than any map's cell id has (and ``int`` refuses more than 4300).
_MAX_CELL_DIGITS = 18
#: The id given for a number too long for any map: off every map, so said as such.
OFF_EVERY_MAP = 10 ** _MAX_CELL_DIGITS


def cell_id(text: str) -> int | None:
    """The cell id ``text`` writes ("grid 12", "in cell #12", "the 12", "12"), or None.

    ASCII digits only ("²" is no id); a number longer than any map's ids is
    ``OFF_EVERY_MAP``, which the caller reports as off the map.

    Example:
        >>> [cell_id(text) for text in ("in grid 12", "Cell #7", "12", "the landmark")]
        [12, 7, 12, None]
    """
    text = _PREPOSITION.sub("", " ".join(text.split()))
    if not CELL_ID_LIKE.fullmatch(text):
        return None
    digits = re.search(r"[0-9]+", text)[0].lstrip("0") or "0"  # type: ignore[index]
    return OFF_EVERY_MAP if len(digits) > _MAX_CELL_DIGITS else int(digits)


def join_words(words: Sequence[str]) -> str:
    """Join words as a list in prose: "a", "a and b", "a, b and c"."""
    words = list(words)
    if len(words) <= 1:
        return "".join(words)
    return ", ".join(words[:-1]) + " and " + words[-1]


def cells_text(cells: Sequence[int]) -> str:
    """Cells in prose: "grid 13", "grids 13, 8 and 9", "16 cells, from grid 125 to grid 12"."""
    cells = list(cells)
    if len(cells) > _LISTED_CELLS:
        return f"{len(cells)} cells, from grid {cells[0]} to grid {cells[-1]}"
    return ("grid " if len(cells) == 1 else "grids ") + join_words([str(c) for c in cells])
