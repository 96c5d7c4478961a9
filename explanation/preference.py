"""The user preference tuple rho = (objective, locality, specificity, corpus), paper III-A.

Written as strings on the command line and in session files:

* objective: ``shortest`` | ``safest`` | ``balanced``;
* locality: ``global`` | ``segment:FROM-TO`` (cell ids or place names: ``start``,
  ``landmark``, ``destination``, ``landmark 2``, a ``[names]`` entry) | ``region:NAME`` |
  ``position:CELL`` (a cell id or a place name);
* specificity: ``all`` | ``critical`` (the start, the landmarks and the destination);
* corpus: ``concrete`` | ``landmark`` | ``egocentric``.

A preference parsed with a map is checked against it (region and place names); a segment's
ends are checked against the route when an explanation is made (see ``explain``).
"""

from __future__ import annotations

import enum
import re
from collections.abc import Iterable
from dataclasses import dataclass
from dataclasses import replace as _replace_fields

from navexplain.explanation.errors import PreferenceError, quoted, shortened, suggestion
from navexplain.explanation.words import OFF_EVERY_MAP, cell_id, strip_article
from navexplain.planning import GridMap, Objective

__all__ = ["DEFAULTS", "ELEMENTS", "Corpus", "Locality", "LocalityKind", "Preference",
           "Specificity", "resolve_place"]


class Specificity(enum.Enum):
    """How much detail: every state, or only the critical ones (start, landmarks, destination)."""

    ALL = "all"
    CRITICAL = "critical"


class Corpus(enum.Enum):
    """The vocabulary of the sentences (see ``navexplain.explanation.corpus``)."""

    CONCRETE = "concrete"
    LANDMARK = "landmark"
    EGOCENTRIC = "egocentric"


class LocalityKind(enum.Enum):
    """Which part of the route the user is interested in."""

    GLOBAL = "global"
    SEGMENT = "segment"
    REGION = "region"
    POSITION = "position"


def _parse_enum(enum_type: type[enum.Enum], value: object, element: str) -> enum.Enum:
    """``value`` (an enum member or its string) as a member of ``enum_type``."""
    if isinstance(value, enum_type):
        return value
    text = str(value).strip().lower()
    try:
        return enum_type(text)
    except ValueError:
        allowed = [member.value for member in enum_type]
        raise PreferenceError(f"unknown {element} {quoted(str(value))}"
                              f"{suggestion(text, allowed)}") from None


def _place_words(grid_map: GridMap) -> dict[str, int]:
    """Place name (without a leading "the ") -> cell, for every named cell of the map."""
    words = {}
    for cell in sorted({grid_map.start, grid_map.destination, *grid_map.landmarks,
                        *grid_map.names}):
        name = grid_map.place_name(cell)
        if name:
            words[_without_article(name)] = cell
    return words


def _without_article(text: str) -> str:
    return strip_article(" ".join(text.strip().lower().split()))


def resolve_place(text: str, grid_map: GridMap) -> int:
    """The free cell that ``text`` names: a cell id ("12") or a place name ("the landmark").

    Raises:
        PreferenceError: when ``text`` names no free cell of the map; the message lists the
            place names the map has.
    """
    word = _without_article(text)
    cell = cell_id(word)
    if cell is not None:
        if cell == OFF_EVERY_MAP:  # too long for any map (and for int())
            raise PreferenceError(f"cell {shortened(word, 20)} is not on the map (cells 0 to "
                                  f"{grid_map.num_cells - 1})")
        if not grid_map.contains(cell):
            raise PreferenceError(f"cell {cell} is not on the map (cells 0 to "
                                  f"{grid_map.num_cells - 1})")
        if not grid_map.is_free(cell):
            raise PreferenceError(f"cell {cell} is an obstacle; pick a free cell")
        return cell
    places = _place_words(grid_map)
    if word in places:
        return places[word]
    if word == "landmark" and len(grid_map.landmarks) > 1:
        raise PreferenceError(f"this map has {len(grid_map.landmarks)} landmarks; say which: "
                              + ", ".join(n for n in places if n.startswith("landmark")))
    if re.fullmatch(r"-[0-9]+", word):
        raise PreferenceError(f"cell {shortened(word, 20)} is not on the map (cells 0 to "
                              f"{grid_map.num_cells - 1})")
    raise PreferenceError(f"unknown place {quoted(text)}{suggestion(word, places)}; or give a "
                          "cell id")


@dataclass(frozen=True)
class Locality:
    """A locality: the whole route, a segment of it, a named region or one position.

    Attributes:
        kind: which of the four.
        start: for a segment, its first place as written (a cell id or a place name).
        end: for a segment, its last place as written.
        target: for a region, its name; for a position, the cell id or place name.
    """

    kind: LocalityKind = LocalityKind.GLOBAL
    start: str = ""
    end: str = ""
    target: str = ""

    def __str__(self) -> str:
        if self.kind is LocalityKind.GLOBAL:
            return "global"
        if self.kind is LocalityKind.SEGMENT:
            return f"segment:{self.start}-{self.end}"
        return f"{self.kind.value}:{self.target}"

    @classmethod
    def parse(cls, text: str | Locality, grid_map: GridMap | None = None) -> Locality:
        """Parse ``global``, ``segment:FROM-TO``, ``region:NAME`` or ``position:CELL``.

        With ``grid_map``, region and place names are checked against the map.

        Raises:
            PreferenceError: saying what is allowed and suggesting the nearest valid value.

        Example:
            >>> str(Locality.parse("Segment: Landmark - Destination"))
            'segment:landmark-destination'
        """
        locality = text if isinstance(text, Locality) else cls._parse_text(str(text), grid_map)
        if grid_map is not None:
            if locality.kind is LocalityKind.REGION:  # the map's spelling of the name
                spelled = {" ".join(name.split()): name for name in grid_map.regions}
                locality = _replace_fields(locality, target=spelled.get(locality.target,
                                                                        locality.target))
            locality.check(grid_map)
        return locality

    @classmethod
    def _parse_text(cls, text: str, grid_map: GridMap | None) -> Locality:
        raw = " ".join(text.strip().split())
        head, colon, rest = raw.partition(":")
        kind_word = head.strip().lower()
        kinds = [kind.value for kind in LocalityKind]
        if kind_word not in kinds:
            raise PreferenceError(f"unknown locality {quoted(text)}"
                                  f"{suggestion(kind_word, kinds)} (global | segment:FROM-TO | "
                                  "region:NAME | position:CELL)")
        kind = LocalityKind(kind_word)
        rest = rest.strip()
        if kind is LocalityKind.GLOBAL:
            if colon and rest:
                raise PreferenceError("the locality 'global' takes no argument, got "
                                      f"{quoted(text)}")
            return cls()
        if not rest:
            example = {"segment": "segment:landmark-destination", "region": "region:highways",
                       "position": "position:12"}[kind_word]
            raise PreferenceError(f"the locality '{kind_word}' needs an argument, e.g. "
                                  f"'{example}'")
        if kind is LocalityKind.REGION:
            return cls(kind, target=rest)
        if kind is LocalityKind.POSITION:
            return cls(kind, target=_without_article(rest))
        return cls._parse_segment(rest, grid_map)

    @classmethod
    def _parse_segment(cls, rest: str, grid_map: GridMap | None) -> Locality:
        # Place names may themselves contain '-': take the first split whose ends both
        # name places of the map (without a map, the first '-').
        splits = [(rest[:i], rest[i + 1:]) for i, char in enumerate(rest) if char == "-"]
        splits = [(a.strip(), b.strip()) for a, b in splits if a.strip() and b.strip()]
        if not splits:
            raise PreferenceError("a segment is written FROM-TO, e.g. "
                                  "'segment:landmark-destination'; got "
                                  f"{quoted('segment:' + rest)}")
        if grid_map is not None:
            for start, end in splits:
                try:
                    resolve_place(start, grid_map)
                    resolve_place(end, grid_map)
                except PreferenceError:
                    continue
                return cls(LocalityKind.SEGMENT, _without_article(start), _without_article(end))
        start, end = splits[0]
        return cls(LocalityKind.SEGMENT, _without_article(start), _without_article(end))

    def check(self, grid_map: GridMap) -> None:
        """Raise ``PreferenceError`` unless every name in this locality exists on the map."""
        if self.kind is LocalityKind.REGION:
            if self.target not in grid_map.regions:
                regions = list(grid_map.regions)
                known = (f"this map has: {', '.join(shortened(name, 40) for name in regions)}"
                         if regions
                         else "this map has no regions (add a [regions] table to the map)")
                raise PreferenceError(f"unknown region {quoted(self.target)}; {known}")
        elif self.kind is LocalityKind.POSITION:
            resolve_place(self.target, grid_map)
        elif self.kind is LocalityKind.SEGMENT:
            resolve_place(self.start, grid_map)
            resolve_place(self.end, grid_map)


def _check_element_names(names: Iterable[str]) -> None:
    """Raise PreferenceError for the first of ``names`` that is not a preference element."""
    unknown = [name for name in names if name not in ELEMENTS]
    if unknown:
        raise PreferenceError(f"unknown preference element '{unknown[0]}'"
                              f"{suggestion(unknown[0], ELEMENTS)}")


@dataclass(frozen=True)
class Preference:
    """The paper's preference tuple rho = (ob, lo, sp, co) (section III-A).

    Attributes:
        objective: what the plan optimises.
        locality: which part of the route to explain.
        specificity: every state or only the critical ones.
        corpus: the vocabulary of the sentences.
    """

    objective: Objective = Objective.SHORTEST
    locality: Locality = Locality()
    specificity: Specificity = Specificity.ALL
    corpus: Corpus = Corpus.CONCRETE

    def __str__(self) -> str:
        return (f"({self.objective.value}, {self.locality}, {self.specificity.value}, "
                f"{self.corpus.value})")

    @classmethod
    def parse(cls, objective: str | Objective | None = None, locality: str | Locality | None = None,
              specificity: str | Specificity | None = None, corpus: str | Corpus | None = None,
              grid_map: GridMap | None = None) -> Preference:
        """The preference written as the spec's strings (enum members are accepted too).

        An element left out (None) takes its default, the dataclass field's.

        Raises:
            PreferenceError: naming the element that is wrong, what is allowed, and the
                nearest valid value.

        Example:
            >>> Preference.parse("safest", "global", "critical", "landmark").to_dict()
            {'objective': 'safest', 'locality': 'global', 'specificity': 'critical', \
'corpus': 'landmark'}
        """
        default = _DEFAULT
        return cls(_parse_enum(Objective, objective or default.objective, "objective"),
                   Locality.parse(locality or default.locality, grid_map),
                   _parse_enum(Specificity, specificity or default.specificity, "specificity"),
                   _parse_enum(Corpus, corpus or default.corpus, "corpus"))

    def replace(self, grid_map: GridMap | None = None, **changes: object) -> Preference:
        """A copy with some elements changed (strings or enum members), validated as ``parse``.

        Raises:
            PreferenceError: for an unknown element name or value.
        """
        _check_element_names(changes)
        merged = {**self.to_dict(), **changes}
        return _replace_fields(self, **vars(Preference.parse(**merged, grid_map=grid_map)))

    @classmethod
    def from_dict(cls, document: dict, grid_map: GridMap | None = None) -> Preference:
        """The inverse of ``to_dict``; missing elements take their defaults."""
        _check_element_names(document)
        return cls.parse(**document, grid_map=grid_map)

    def to_dict(self) -> dict[str, str]:
        """The four elements as the spec's strings; ``Preference.parse(**d)`` round trips."""
        return {"objective": self.objective.value, "locality": str(self.locality),
                "specificity": self.specificity.value, "corpus": self.corpus.value}


_DEFAULT = Preference()
#: The preference elements, in the paper's order (rho = (ob, lo, sp, co)).
ELEMENTS: tuple[str, ...] = tuple(_DEFAULT.to_dict())
#: Each element's default as the spec's string: the ``Preference`` fields' defaults.
DEFAULTS: dict[str, str] = _DEFAULT.to_dict()
