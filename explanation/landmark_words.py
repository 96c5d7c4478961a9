"""The words of the high-level (landmark) corpus: areas, moves between them, and legs.

The landmark corpus never names a cell by its id. It words a state by the named places of
the map (``GridMap.place_name``) and by the *area* a cell lies in:

* a region of the map's ``[regions]`` table, made a singular noun ("highways" -> "the
  highway", "alleyways" -> "the alleyway", "packing_line" -> "the packing line"), or, for a
  cell in no region, "the corridor";
* a crowded cell says so: "the crowded passage" (no region) or "the crowded atrium".

A move is worded by what it enters and, between named places, whether the robot keeps its
heading: "keeps to the highway", "turns into the alleyway", "goes through the crowded
passage", "leaves the crowded atrium for the highway", "moves to the boardroom" ("runs into
an obstacle" for a move the map blocks). At a named
place the paper's plain wording is kept ("moves along the corridor in the start").

A plain state of the nominal route lies on a *leg*, the stretch between two named places
of the route. Its place phrase says where the leg leads when the robot sets out or changes
course ("towards the boardroom"), names a place it passes ("past the print room"), and
otherwise how far the next place is ("three steps from the boardroom"), so that even one
sentence per state (``--verbatim``) reads as progress; the sentence planner tells a run of
such states once ("for six cells towards the boardroom", ``navexplain.explanation.realise
.landmark``). A cell off the route is placed from the nearest named place
(``offset_words``: "two cells south and one east of the lobby").
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

from navexplain.explanation.words import number_word
from navexplain.planning import Action, GridMap, Plan, RouteStep

__all__ = ["Area", "area_of", "blocker", "landmark_action", "landmark_place",
           "landmark_question_place", "offset_words", "passed_place", "place_preposition"]

# Areas one is "on" (a road) rather than "in" (a room, a passage).
_ROADS = frozenset({"highway", "road", "street", "avenue", "boulevard", "walkway", "concourse",
                    "platform", "bridge", "ramp", "track"})
# Areas one follows (besides any "...way"), rather than crosses.
_LINEAR = _ROADS | {"corridor", "passage", "aisle", "line", "lane", "path", "hallway"}


# Places one is "in" (rooms, areas); any other named place one is "at" (a desk, a dock).
_ENCLOSURES = frozenset({
    "start", "destination", "landmark", "room", "office", "lobby", "bay", "corner", "hall",
    "hallway", "ward", "wing", "kitchen", "pharmacy", "boardroom", "atrium", "stairwell",
    "garage", "warehouse", "yard", "aisle", "corridor", "passage", "lab", "laboratory",
    "library", "cafeteria", "canteen", "lounge", "area", "zone", "bathroom", "bedroom",
    "store", "storeroom", "workshop", "theatre", "theater", "clinic", "gym", "park", "garden",
})


def place_preposition(name: str) -> str:
    """The preposition of a place: "in" a room or area ("in the lobby"), else "at" (a dock).

    The default names ("the start", "the landmark", "landmark 2") take "in", as in the
    paper's "moves along the corridor in the start".
    """
    words = name.lower().replace("-", " ").split()
    if len(words) >= 2 and words[-2] == "landmark" and words[-1].isdigit():
        return "in"
    return "in" if words and words[-1] in _ENCLOSURES else "at"


def blocker(grid_map: GridMap, cell: int, direction: Action) -> str:
    """What stops a move from ``cell`` in ``direction``: "an obstacle" or "the wall" (the edge)."""
    row, col = grid_map.row_col(cell)
    d_row, d_col = direction.delta
    row, col = row + d_row, col + d_col
    inside = 0 <= row < grid_map.num_rows and 0 <= col < grid_map.num_cols
    return "an obstacle" if inside else "the wall"


class Area(NamedTuple):
    """An area: the kind of place ("highway", "ticket hall") and whether it is crowded."""

    place: str
    crowded: bool

    @property
    def noun(self) -> str:
        """The noun phrase: "the highway", "the crowded ticket hall"."""
        return f"the {'crowded ' if self.crowded else ''}{self.place}"

    @property
    def is_linear(self) -> bool:
        """Whether one follows it (a corridor, a highway), rather than crossing it (a hall)."""
        last = self.place.split()[-1]
        return last in _LINEAR or last.endswith("way")

    @property
    def into(self) -> str:
        """Entering it: "onto the highway", "into the alleyway"."""
        return f"{'onto' if self._is_road else 'into'} {self.noun}"

    @property
    def inside(self) -> str:
        """Being in it: "on the highway", "in the alleyway"."""
        return f"{'on' if self._is_road else 'in'} {self.noun}"

    @property
    def _is_road(self) -> bool:
        return self.place.split()[-1] in _ROADS


_CORRIDOR = Area("corridor", crowded=False)


def _singular(word: str) -> str:
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if word.endswith("s") and not word.endswith(("ss", "us", "is")) and len(word) > 3:
        return word[:-1]
    return word


def _region_place(region: str) -> str:
    """A region's name as a singular noun: "highways" -> "highway", "packing_line" -> ..."""
    words = region.replace("_", " ").replace("-", " ").lower().split()
    words[-1] = _singular(words[-1])
    return " ".join(word for word in words if word != "crowded")


def area_of(grid_map: GridMap, cell: int) -> Area:
    """The area of ``cell``: its first region as a singular noun, else the corridor.

    A region named like one of the map's places (hospital: the region "waiting room" and
    the place "the waiting room") is not used as an area, so that a sentence never says
    "through the waiting room towards the waiting room". Example: in the office map, cell
    77 -> "the highway", 67 -> "the crowded atrium"; in the paper map, 13 -> "the crowded
    passage".
    """
    crowded = grid_map.is_crowded(cell)
    names = {name.lower() for name in grid_map.names.values()}
    for region in grid_map.regions_of(cell):
        place = _region_place(region)
        if place and f"the {place}" not in names:
            return Area(place, crowded)
    return Area("passage", crowded) if crowded else _CORRIDOR


class _Context(Protocol):
    """What the landmark words need of ``navexplain.explanation.corpus.RouteContext``."""

    plan: Plan
    grid_map: GridMap
    route: tuple[RouteStep, ...]
    position: dict[int, int]

    def is_on_route(self, cell: int) -> bool: ...

    def places_around(self, cell: int) -> tuple[str, str]: ...

    def leg_position(self, cell: int) -> tuple[int, int]: ...

    def route_heading(self, cell: int) -> Action | None: ...

    @property
    def nearest_place(self) -> dict[int, tuple[str, int, int]]: ...


def _turn(action: Action, heading: Action | None) -> str | None:
    """"turns", "turns back" or None (keeps its heading, or has none to keep)."""
    if heading is None or heading is Action.STOP or action is heading:
        return None
    return "turns back" if action is heading.back else "turns"


def landmark_action(context: _Context, state: int, action: Action, heading: Action | None,
                    use_heading: bool) -> str:
    """The action phrase, third person: "keeps to the highway", "turns into the alleyway".

    Args:
        context: the plan's route context.
        state: the cell the robot is in.
        action: the move worded (any action of the state, not only the plan's).
        heading: the robot's heading on arriving (None at the start).
        use_heading: whether to mark turns; False at named places, where the paper words
            the move by what it enters alone ("moves along the corridor in the start").
    """
    if action is Action.STOP:
        return "stops"
    grid_map = context.grid_map
    target = context.plan.mdp.move(state, action)
    if target == state:
        return f"runs into {blocker(grid_map, state, action)}"
    name = grid_map.place_name(target)
    if name is not None:
        return f"moves to {name}"
    here, there = area_of(grid_map, state), area_of(grid_map, target)
    turn = _turn(action, heading) if use_heading else None
    if here.crowded and not there.crowded:
        if here.place == there.place:  # the crowded stretch of an area ends
            return f"{turn or 'steps'} out of the crowd {there.into}"
        way = "" if there == _CORRIDOR else f" for {there.noun}"
        return f"{turn} out of {here.noun}{way}" if turn else f"leaves {here.noun}{way}"
    if here != there:
        return f"{turn or 'moves'} {there.into}"
    if turn == "turns":
        # crossing a hall, the compass says which way ("turns north in the ticket hall")
        return (f"turns to follow {there.noun}" if there.is_linear
                else f"turns {action.word} {there.inside}")
    along = "along" if there.is_linear and not there.crowded else "through"
    if turn:
        return f"turns back {along} {there.noun}"
    if there.crowded:
        return f"goes through {there.noun}"
    if not use_heading or heading is None:
        return f"moves {along} {there.noun}"
    return f"keeps to {there.noun}" if there.is_linear else f"moves on through {there.noun}"


def _changes_course(context: _Context, state: int, action: Action,
                    heading: Action | None) -> bool:
    grid_map = context.grid_map
    target = context.plan.mdp.move(state, action)
    return (_turn(action, heading) is not None
            or area_of(grid_map, state) != area_of(grid_map, target))


def _route_changes_course(context: _Context, state: int) -> bool:
    """Whether the route turns or changes area at ``state`` (by its own move there)."""
    return _changes_course(context, state, context.route[context.position[state]].action,
                           context.route_heading(state))


def _previous(context: _Context, state: int) -> int:
    return context.route[context.position[state] - 1].cell


def passed_place(context: _Context, state: int) -> str | None:
    """A named place next to ``state`` that the route does not enter, or None."""
    grid_map = context.grid_map
    for next_cell in context.plan.mdp.neighbours[state]:
        next_cell = int(next_cell)
        name = grid_map.place_name(next_cell)
        if name is not None and not context.is_on_route(next_cell):
            return name
    return None


def landmark_place(context: _Context, state: int, action: Action, heading: Action | None,
                   off_route: bool) -> str:
    """The place phrase: "in the lobby", "towards the boardroom", "past the print room".

    A named place is "in"/"at" it (or "from" it when the move enters another named place);
    a cell whose move enters a named place is "from" its area; a plain route cell is placed
    on its leg (see the module docstring); a cell off the route by where it lies from the
    nearest named place (``offset_words``): "just north of the lobby", "two cells south and
    one east of the lobby", so that no two off-route cells read alike.
    """
    grid_map = context.grid_map
    name = grid_map.place_name(state)
    target = context.plan.mdp.move(state, action)
    moves_to_place = (action is not Action.STOP and target != state
                      and grid_map.place_name(target) is not None)
    if name is not None:
        # "moves to the pharmacy from the pharmacy counter", not "in" it.
        return f"from {name}" if moves_to_place else f"{place_preposition(name)} {name}"
    if moves_to_place and not (off_route and state in context.nearest_place):
        # "moves to the landmark towards the landmark" would say it twice.
        return f"from {area_of(grid_map, state).noun}"
    if not off_route and context.is_on_route(state):
        # Worded by the route's own moves, so a state keeps its name whatever the robot
        # does in it (a question, a narrated slip); "towards" where the route sets out or
        # changes course, once for a run of turns.
        _, towards = context.places_around(state)
        since, to_go = context.leg_position(state)
        if since == 1 or (_route_changes_course(context, state)
                          and not _route_changes_course(context, _previous(context, state))):
            return f"towards {towards}"
        passed = passed_place(context, state)
        if passed is not None:
            return f"past {passed}"
        return f"{number_word(to_go)} steps from {towards}"
    if state not in context.nearest_place:  # a map without named places
        return area_of(grid_map, state).inside
    nearest, _, place_cell = context.nearest_place[state]
    if not moves_to_place:
        return f"{offset_words(grid_map, place_cell, state)} {nearest}"
    # "moves to the start from just north of it", not "... of the start" twice
    it = "it" if grid_map.place_name(target) == nearest else nearest
    return f"from {offset_words(grid_map, place_cell, state)} {it}"


def offset_words(grid_map: GridMap, origin: int, cell: int) -> str:
    """Where ``cell`` lies from ``origin``, to put before its name: "just north of".

    Examples: one row up -> "just north of"; two rows down -> "two cells south of"; one up
    and two right -> "one cell north and two east of"; the same cell -> "at".
    """
    (row, col), (origin_row, origin_col) = grid_map.row_col(cell), grid_map.row_col(origin)
    parts = [(abs(row - origin_row), "north" if row < origin_row else "south"),
             (abs(col - origin_col), "west" if col < origin_col else "east")]
    parts = [(count, word) for count, word in parts if count]
    if not parts:
        return "at"
    if len(parts) == 1:
        count, word = parts[0]
        return f"just {word} of" if count == 1 else f"{number_word(count)} cells {word} of"
    (first, first_word), (second, second_word) = parts
    cells = "cell" if first == 1 else "cells"
    return f"{number_word(first)} {cells} {first_word} and {number_word(second)} {second_word} of"


def landmark_question_place(context: _Context, state: int, action: Action,
                            heading: Action | None, off_route: bool) -> str:
    """The place phrase as a question puts it, after "take a different action".

    "towards the boardroom" -> "on the way to the boardroom"; "past the print room" -> "on
    the way past the print room"; "from the highway" (the move enters the boardroom) ->
    "next to the boardroom"; "from the pharmacy counter" -> "at the pharmacy counter".
    Other phrases are asked as they are worded.
    """
    place = landmark_place(context, state, action, heading, off_route)
    if place.startswith("towards "):
        return "on the way to " + place.removeprefix("towards ")
    if place.startswith("past "):
        return "on the way " + place
    if place.startswith("from "):
        name = context.grid_map.place_name(state)
        if name is not None:
            return f"{place_preposition(name)} {name}"
        if off_route and state in context.nearest_place:  # "just north of the start"
            nearest, _, place_cell = context.nearest_place[state]
            return f"{offset_words(context.grid_map, place_cell, state)} {nearest}"
        target = context.plan.mdp.move(state, action)
        return f"next to {context.grid_map.place_name(target)}"
    return place
