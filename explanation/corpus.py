"""findCorpus(co) of Algorithm 1: the vocabularies that word a (state, action) pair.

A vocabulary turns the data of one sentence (the state, the action, the robot's heading
on arriving, whether the state is off the nominal route) into two phrases, the action
("moves east") and the place with its preposition ("in grid 12"), which the template
"The robot <action> <place>." joins (paper section III-C). Each corpus is realised by a
module of its own under ``navexplain.explanation.realise``:

* ``concrete``: cardinal directions and cell ids, "moves east in grid 12";
* ``landmark``: the high-level world of the paper's Figure 2, named places (the map's
  ``place_name``: "the start", "the landmark", a ``[names]`` entry) and areas (the map's
  regions, the corridor, the crowded passage): "moves along the corridor in the start",
  "moves into the crowded passage in the landmark", "turns into the alleyway towards the
  boardroom", "keeps to the highway three steps from the boardroom" (the words are
  in ``navexplain.explanation.landmark_words``);
* ``egocentric``: turns relative to the robot's heading (the direction of its last move),
  "turns left in grid 22", "goes straight in grid 21"; with no heading yet (at the start)
  the robot "sets off east from grid 20".

A vocabulary also says which consecutive route states read the same (``run_key``), so the
sentence planner (``navexplain.explanation.explain``) tells such a run once
(``run_words``: "moves north from grid 22 to grid 12"), and how to resume after states
that were not told (``lead_words``: "Heading east after turning left in grid 110,").
"""

from __future__ import annotations

import abc
import functools
from collections import deque
from collections.abc import Hashable, Sequence
from typing import NamedTuple

from navexplain.explanation.landmark_words import blocker, place_preposition
from navexplain.explanation.preference import Corpus
from navexplain.explanation.words import join_words
from navexplain.planning import Action, GridMap, Plan, RouteStep, SlipKind, nominal_route

__all__ = [
    "Resumption",
    "RouteContext",
    "Vocabulary",
    "Wording",
    "base_form",
    "blocker",
    "find_corpus",
    "gerund",
    "heading_after",
    "place_preposition",
    "route_context",
    "third_person",
]


class Wording(NamedTuple):
    """The words of one sentence: the action ("moves east") and the place ("in grid 12")."""

    action: str
    place: str


class Resumption(NamedTuple):
    """Where a told state follows route states that were not told (a gap in the telling).

    Attributes:
        heading: the compass heading on arriving in the state.
        turn_cell: the last skipped state where the robot turned, or None.
        turn: that turn relative to the heading it had there ("left", "right", "around").
    """

    heading: Action
    turn_cell: int | None = None
    turn: str | None = None


# The verbs the vocabularies use: third person -> (base form, gerund).
_VERBS = {
    "moves": ("move", "moving"),
    "goes": ("go", "going"),
    "turns": ("turn", "turning"),
    "sets": ("set", "setting"),
    "stops": ("stop", "stopping"),
    "keeps": ("keep", "keeping"),
    "steps": ("step", "stepping"),
    "leaves": ("leave", "leaving"),
    "stays": ("stay", "staying"),
    "heads": ("head", "heading"),
}
_THIRD_PERSON = {base: third for third, (base, _) in _VERBS.items()}


def _swap_verb(phrase: str, form: int) -> str:
    verb, _, rest = phrase.partition(" ")
    if verb in _VERBS:
        verb = _VERBS[verb][form]
    return f"{verb} {rest}".strip()


def base_form(phrase: str) -> str:
    """"moves east" -> "move east" (the form questions use)."""
    return _swap_verb(phrase, 0)


def gerund(phrase: str) -> str:
    """"moves east" -> "moving east"."""
    return _swap_verb(phrase, 1)


def third_person(phrase: str) -> str:
    """"move east" -> "moves east" (the form sentences use)."""
    verb, _, rest = phrase.partition(" ")
    return f"{_THIRD_PERSON.get(verb, verb)} {rest}".strip()


def heading_after(action: Action, slip: SlipKind) -> Action:
    """The direction the robot faces after trying ``action`` and ending as ``slip``.

    It turns to face the intended move first; a sideways slip is a wrong turn, so it then
    faces the slip's direction; slipping backwards (driven in reverse) or in place leaves it
    facing the intended direction.
    """
    if slip in (SlipKind.LEFT, SlipKind.RIGHT):
        return slip.direction(action)
    return action


class RouteContext:
    """What the vocabularies need to know about a plan: its nominal route and headings.

    Attributes:
        plan: the plan.
        grid_map: its map.
        route: the nominal route, the destination last.
        position: cell -> index on the route.
    """

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.grid_map: GridMap = plan.mdp.grid_map
        self.route: tuple[RouteStep, ...] = nominal_route(plan.mdp, plan.policy)
        self.position = {step.cell: index for index, step in enumerate(self.route)}
        self._named_positions = [index for index, step in enumerate(self.route)
                                 if self.grid_map.place_name(step.cell) is not None]

    @functools.cached_property
    def cells(self) -> tuple[int, ...]:
        """The cells of the nominal route, start first, destination last."""
        return tuple(step.cell for step in self.route)

    def is_on_route(self, cell: int) -> bool:
        """Whether ``cell`` is on the nominal route."""
        return int(cell) in self.position

    def route_heading(self, cell: int) -> Action | None:
        """The heading on arriving in a route cell: the previous step's action (None first)."""
        index = self.position[int(cell)]
        return None if index == 0 else self.route[index - 1].action

    def places_around(self, cell: int) -> tuple[str, str]:
        """The named places on the route before and after a plain route cell."""
        index = self.position[int(cell)]
        before = max(i for i in self._named_positions if i < index)
        after = min(i for i in self._named_positions if i > index)
        names = (self.grid_map.place_name(self.route[before].cell),
                 self.grid_map.place_name(self.route[after].cell))
        return names  # type: ignore[return-value]  # both are named by construction

    def leg_position(self, cell: int) -> tuple[int, int]:
        """Steps from the named place before a plain route cell, and to the one after it."""
        index = self.position[int(cell)]
        before = max(i for i in self._named_positions if i < index)
        after = min(i for i in self._named_positions if i > index)
        return index - before, after - index

    @functools.cached_property
    def nearest_place(self) -> dict[int, tuple[str, int, int]]:
        """Free cell -> (the nearest named place, how many moves away, its cell); BFS."""
        mdp = self.plan.mdp
        named = [c for c in range(self.grid_map.num_cells)
                 if self.grid_map.is_free(c) and self.grid_map.place_name(c) is not None]
        nearest = {cell: (self.grid_map.place_name(cell), 0, cell) for cell in named}
        queue = deque(named)
        while queue:
            cell = queue.popleft()
            name, moves, place_cell = nearest[cell]
            for next_cell in mdp.neighbours[cell]:
                next_cell = int(next_cell)
                if next_cell not in nearest:
                    nearest[next_cell] = (name, moves + 1, place_cell)
                    queue.append(next_cell)
        return nearest  # type: ignore[return-value]  # every name is set by construction


@functools.lru_cache(maxsize=16)
def route_context(plan: Plan) -> RouteContext:
    """The (cached) route context of a plan."""
    return RouteContext(plan)


class Vocabulary(abc.ABC):
    """A corpus's words for actions and places; subclasses define the two phrases."""

    corpus: Corpus

    def words(self, context: RouteContext, state: int, action: Action,
              heading: Action | None, off_route: bool) -> Wording:
        """The action and place phrases of the sentence about ``action`` in ``state``."""
        return Wording(self.action_words(context, state, action, heading),
                       self.place_words(context, state, action, heading, off_route))

    @abc.abstractmethod
    def action_words(self, context: RouteContext, state: int, action: Action,
                     heading: Action | None) -> str:
        """The action phrase, third person: "moves east"."""

    def place_words(self, context: RouteContext, state: int, action: Action,
                    heading: Action | None, off_route: bool) -> str:
        """The place phrase with its preposition: "in grid 12"."""
        return f"in grid {state}"

    def question_place_words(self, context: RouteContext, state: int, action: Action,
                             heading: Action | None, off_route: bool) -> str:
        """The place phrase as a question asks it ("... a different action in grid 12?").

        The same as ``place_words`` unless a corpus words a place in a way that reads badly
        after "take a different action" ("towards the lobby").
        """
        return self.place_words(context, state, action, heading, off_route)

    def run_key(self, context: RouteContext, state: int, action: Action,
                heading: Action | None) -> Hashable | None:
        """What a route state reads as, for telling a run of them once; None: its own sentence.

        Consecutive route states with the same key read the same (they differ at most in a
        number or a cell id) and are told as one sentence (``run_words``).
        """
        return None

    def run_words(self, context: RouteContext, states: Sequence[int], end: int) -> Wording:
        """The words of one sentence telling the run ``states``, whose last move enters ``end``.

        The default: "moves north" (the first state's words) "from grid 22 to grid 12",
        naming a landmark the run starts at or passes ("from the landmark in grid 12 to
        grid 2", "..., past landmark 2 in grid 59") and the crowded cells it goes through
        ("..., through the crowded grid 18 and grid 13"), so a run hides neither.
        """
        first = states[0]
        action_words = self.action_words(context, first, context.plan.action(first),
                                         context.route_heading(first))
        grid_map = context.grid_map
        start = (f"{grid_map.place_name(first)} in grid {first}"
                 if first in grid_map.landmarks else f"grid {first}")
        passed = [f"{grid_map.place_name(cell)} in grid {cell}" for cell in states[1:]
                  if cell in grid_map.landmarks]
        words = f"from {start} to grid {end}"
        if passed:
            words += f", past {join_words(passed)}"
        crowded = _crowded_stretches(context, states)
        if crowded:
            words += f", through the crowded {join_words(crowded)}"
        return Wording(action_words, words)

    def lead_words(self, resumption: Resumption) -> str:
        """The words before "the robot" when earlier route states were not told ("")."""
        return ""


def _crowded_stretches(context: RouteContext, states: Sequence[int]) -> list[str]:
    """The crowded cells among a run's ``states``, consecutive ones as one stretch.

    For example ``["grid 18", "grid 110 to grid 113"]``.
    """
    stretches: list[list[int]] = []
    previous_crowded = False
    for cell in states:
        crowded = bool(context.plan.mdp.crowded[cell])
        if crowded and previous_crowded:
            stretches[-1].append(cell)
        elif crowded:
            stretches.append([cell])
        previous_crowded = crowded
    return [f"grid {stretch[0]}" if len(stretch) == 1 else
            f"grid {stretch[0]} to grid {stretch[-1]}" for stretch in stretches]


@functools.cache
def find_corpus(corpus: Corpus) -> Vocabulary:
    """findCorpus(co): the vocabulary V of a corpus (one realisation module each)."""
    from navexplain.explanation.realise import concrete, egocentric, landmark

    modules = {Corpus.CONCRETE: concrete, Corpus.LANDMARK: landmark,
               Corpus.EGOCENTRIC: egocentric}
    return modules[corpus].VOCABULARY
