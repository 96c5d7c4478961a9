"""Reading the user's words back: which states and actions a phrase of any corpus names.

Questions instantiate the paper's template with words "taken from the displayed
explanation sentences" (section III-D), so a phrase is understood in every corpus at once:
"grid 12", "the landmark", "towards the landmark" and its question form "on the way to
the landmark" name states;
"move east", "turn left" and "move into the crowded passage" name actions, the last two
relative to the state (the robot's heading there, the cell the move enters).
"""

from __future__ import annotations

import functools
import re

from navexplain.explanation.corpus import RouteContext, base_form, find_corpus, route_context
from navexplain.explanation.explain import Coverage, WalkStep, walk
from navexplain.explanation.preference import Corpus
from navexplain.explanation.words import cell_id, strip_article
from navexplain.planning import Action, Plan

__all__ = ["PhraseBook", "normalize", "phrase_book"]

_PREPOSITIONS = ("in ", "at ", "from ", "into ")
_VOCABULARIES = tuple(find_corpus(corpus) for corpus in Corpus)


def normalize(text: str) -> str:
    """Lower case, single spaces, no quotes or final punctuation: "Grid 12?" -> "grid 12"."""
    text = text.strip().strip("\"'“”‘’").strip()
    text = re.sub(r"[?.!]+$", "", text).strip().strip("\"'“”‘’")
    return " ".join(text.lower().replace(",", " ").split())


def _place_key(text: str) -> str:
    """A place phrase without its leading preposition and article: "in the start" -> "start"."""
    text = normalize(text)
    for preposition in _PREPOSITIONS:
        if text.startswith(preposition):
            text = text[len(preposition):]
            break
    return strip_article(text)


def _add_place(index: dict[str, list[int]], phrase: str, cell: int) -> None:
    cells = index.setdefault(_place_key(phrase), [])
    if cell not in cells:
        cells.append(cell)


#: North and south as the map is drawn (row 0 at the top).
_MAP_WORDS = {Action.NORTH: "up", Action.SOUTH: "down"}
#: What a person types for a move relative to the robot's heading (any corpus).
_RELATIVE_PHRASES = {
    "left": {"left", "go left", "turn left", "move left", "take a left", "head left",
             "veer left", "bear left", "turn to the left", "go to the left"},
    "right": {"right", "go right", "turn right", "move right", "take a right", "head right",
              "veer right", "bear right", "turn to the right", "go to the right"},
    "straight": {"straight", "go straight", "straight on", "go straight on", "ahead",
                 "go ahead", "straight ahead", "go straight ahead", "forward", "forwards",
                 "go forward", "move forward", "keep going", "carry on", "continue",
                 "keep straight", "move straight", "move ahead"},
    "back": {"back", "go back", "turn back", "turn around", "turn round", "reverse",
             "go backwards", "move back", "u-turn", "make a u-turn", "about turn"},
}


class PhraseBook:
    """Every way the three corpora word the states and actions of one plan.

    The contingency walk (headings off the route) and the index of place phrases are built
    on first use, so a question about "grid 12" on a large map stays cheap.

    Attributes:
        plan: the plan.
        context: its route context.
    """

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.context: RouteContext = route_context(plan)

    @functools.cached_property
    def _walk(self) -> tuple[WalkStep, ...]:
        return walk(self.plan, Coverage.CONTINGENCY)

    @functools.cached_property
    def order(self) -> list[int]:
        """Every state of the contingency walk, the route first."""
        return [step.cell for step in self._walk]

    @functools.cached_property
    def off_route(self) -> frozenset[int]:
        """The states of the contingency walk reached only by slipping."""
        return frozenset(step.cell for step in self._walk if step.off_route)

    @functools.cached_property
    def _headings(self) -> dict[int, Action | None]:
        return {step.cell: step.heading for step in self._walk}

    @functools.cached_property
    def _places(self) -> dict[str, list[int]]:
        index: dict[str, list[int]] = {}
        grid_map = self.plan.mdp.grid_map
        for cell in self.order:
            action = self.plan.action(cell)
            for vocabulary in _VOCABULARIES:
                for wording in (vocabulary.place_words, vocabulary.question_place_words):
                    place = wording(self.context, cell, action, self.heading(cell),
                                    cell in self.off_route)
                    _add_place(index, place, cell)
            name = grid_map.place_name(cell)
            if name is not None:
                _add_place(index, name, cell)
        for cell in grid_map.names:  # named places the walk never reaches
            _add_place(index, grid_map.names[cell], cell)
        # the start and the destination by their roles, whatever the map calls them
        _add_place(index, "the start", grid_map.start)
        _add_place(index, "the destination", grid_map.destination)
        return index

    def cells(self, phrase: str) -> list[int]:
        """The cells ``phrase`` names, route order first; [] when it names none.

        A cell id ("grid 7", "cell 7", "7") names that cell even when it is an obstacle or
        off the map (the caller says so); other phrases name the free cells worded so.
        """
        text = normalize(phrase)
        cell = cell_id(text)
        if cell is not None:
            return [cell]
        return list(self._places.get(_place_key(text), []))

    def heading(self, cell: int) -> Action | None:
        """The robot's heading on arriving in ``cell`` (None at the start or off every walk)."""
        cell = int(cell)
        if self.context.is_on_route(cell):
            return self.context.route_heading(cell)
        return self._headings.get(cell)

    def words(self, cell: int, corpus: Corpus, action: Action | None = None) -> tuple[str, str]:
        """The (action, place) phrases of ``corpus`` for ``action`` (default: the plan's)."""
        action = self.plan.action(cell) if action is None else action
        return find_corpus(corpus).words(self.context, cell, action, self.heading(cell),
                                         not self.context.is_on_route(cell))

    def question_place(self, cell: int, corpus: Corpus, action: Action | None = None) -> str:
        """The place phrase of ``corpus`` as a question asks it ("on the way to the lobby")."""
        action = self.plan.action(cell) if action is None else action
        return find_corpus(corpus).question_place_words(
            self.context, cell, action, self.heading(cell), not self.context.is_on_route(cell))

    def actions(self, cell: int, phrase: str) -> list[Action]:
        """The actions available in ``cell`` that ``phrase`` names in any corpus.

        "east", "move east", "go east", "head east", "turn left", "go straight",
        "move along the corridor", "stop" ...; third-person forms are accepted too.
        """
        text = base_form(normalize(phrase))
        named = []
        for action in self.plan.mdp.actions(cell):
            if text in self._action_phrases(cell, action):
                named.append(action)
        return named

    def _action_phrases(self, cell: int, action: Action) -> set[str]:
        # With the robot's heading there, and without it: the plain wording ("move along
        # the corridor") names a move as well as the one that marks a turn ("keep to ...").
        phrases = {base_form(vocabulary.action_words(self.context, cell, action, heading))
                   for vocabulary in _VOCABULARIES for heading in (self.heading(cell), None)}
        if action is Action.STOP:
            return phrases | {"stop", "stop there", "halt", "wait", "stay"}
        word = action.word
        if action in _MAP_WORDS:  # up and down as on the map drawing (north is up)
            phrases |= {f"{verb}{_MAP_WORDS[action]}".strip() for verb in ("", "go ", "move ")}
        phrases |= {word, f"move {word}", f"go {word}", f"head {word}", f"turn {word}",
                    f"move {word}ward", f"go {word}ward",
                    f"{word}ward", f"{word}wards", f"drive {word}", f"travel {word}"}
        heading = self.heading(cell)
        if heading is not None and heading is not Action.STOP:
            relative = {heading: "straight", heading.left: "left", heading.right: "right",
                        heading.back: "back"}[action]
            phrases |= _RELATIVE_PHRASES[relative]
        return phrases

    def is_action_phrase(self, phrase: str) -> bool:
        """Whether ``phrase`` names an action in at least one state the walk reaches."""
        route = self.context.cells
        return (any(self.actions(cell, phrase) for cell in route)
                or any(self.actions(cell, phrase) for cell in self.order))


@functools.lru_cache(maxsize=16)
def phrase_book(plan: Plan) -> PhraseBook:
    """The (cached) phrase book of a plan."""
    return PhraseBook(plan)
