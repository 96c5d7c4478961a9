"""The question parser: a tokenizer and a small grammar over the corpus's words.

No language model and no regular expression per template: a question is split into
words (``tokens``: lower case, punctuation dropped, contractions opened, "grid"/"cell"/
"#" before a number kept with it), then read by a recursive-descent grammar whose
terminals are a few function words and the plan's own vocabulary (``PhraseBook``: every
way the three corpora word a state or an action, compass words, left/right/straight):

    question  := why | what-if | how | where | what | when
    why       := "why" ["not"] [aux [subject] ["not"]] why-body
    why-body  := "take" LONG-WAY | "avoid" CROWD | "avoid" place
               | [move-verb] ("through" | "via") (CROWD | place)
               | action [contrast foil] [place] | action place contrast foil
    contrast  := "rather than" | "instead of" | "and not" | "not" | "over"
    foil      := ["take" | "taking"] ("a" | "any")? ("different" | "other") "action"
               | action
    what-if   := ("what if" | "what happens if" | "what would happen if" | "suppose" | "if")
                 (place BLOCKED | ("we" | "you" | "i")? ("block" | "close") place)
    how       := "how long" ... | "how many steps" ... | "how far" ...
               | "how many" CROWD ... | ("how likely" | "what is the chance") ... NUMBER
    where     := "where" aux? subject? ("go" | "head") ("after" | "from") place
               | "what comes after" place
    what      := "what" aux subject "do" place | "what happens" place
    when      := "when" aux? subject? action

The parser returns a ``Query`` (the kind and the phrases it found); it names no cell
itself beyond what the phrase book resolves, so a question is understood in every corpus.
A ``QuestionError`` says in one line what was understood, what is missing and an example of
the closest form that works (``refusal``).
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass, field

from navexplain.explanation.errors import QuestionError, quoted
from navexplain.explanation.phrases import PhraseBook
from navexplain.explanation.words import OFF_EVERY_MAP

__all__ = ["Query", "QuestionKind", "parse", "refusal", "tokens"]


class QuestionKind(enum.Enum):
    """What a question asks (the grammar's top-level choices)."""

    WHY = "why"                      # why the plan's action (paper template, "why east?")
    WHY_NOT = "why_not"              # why the plan's action rather than a foil
    WHY_LONG_WAY = "why_long_way"    # why not the shortest route
    WHY_AVOID_CROWD = "why_avoid_crowd"
    WHY_THROUGH_CROWD = "why_through_crowd"
    WHY_THROUGH = "why_through"      # why through cell N
    WHY_NOT_THROUGH = "why_not_through"  # why not through cell N (or: why avoid N)
    WHAT = "what"                    # what does the robot do at N
    WHERE_NEXT = "where_next"        # where does it go after N
    WHEN = "when"                    # when does it do A
    WHAT_IF_BLOCKED = "what_if_blocked"
    HOW_LONG = "how_long"
    HOW_LIKELY = "how_likely"        # within k steps
    HOW_MANY_CROWDED = "how_many_crowded"


@dataclass(frozen=True)
class Query:
    """A parsed question.

    Attributes:
        kind: what it asks.
        action: the action phrase asked about ("move east", "turn left"), "" if none.
        foil: the alternative phrase ("north"); "" if none; ``DIFFERENT`` for the paper's
            "take a different action".
        place: the place phrase as written ("in grid 12", "at the landmark"), "" if none.
        cells: the cells the place names (route order first); () without a place.
        steps: the k of "within k steps", or None.
    """

    kind: QuestionKind
    action: str = ""
    foil: str = ""
    place: str = ""
    cells: tuple[int, ...] = field(default=())
    steps: int | None = None


#: The foil of the paper's template: "rather than take a different action".
DIFFERENT = "a different action"

_CONTRACTIONS = {"doesn't": "does not", "don't": "do not", "didn't": "did not",
                 "isn't": "is not", "won't": "will not", "wouldn't": "would not",
                 "can't": "can not", "cannot": "can not", "what's": "what is",
                 "where's": "where is", "how's": "how is", "it's": "it is",
                 "robot's": "robot is", "whats": "what is", "doesnt": "does not",
                 "dont": "do not", "isnt": "is not"}
_AUXILIARIES = {"does", "did", "do", "is", "was", "would", "will", "has", "should", "can",
                "could", "must", "are"}
_SUBJECTS = (("the", "robot"), ("robot",), ("it",), ("you",), ("we",), ("she",), ("he",),
             ("they",))
_CONTRASTS = (("rather", "than"), ("instead", "of"), ("and", "not"), ("but", "not"),
              ("not",), ("over",))
_MOVE_VERBS = {"go", "move", "pass", "walk", "drive", "travel", "head", "cut", "route",
               "going", "moving", "passing", "driving", "heading", "travelling", "traveling"}
_CROWD_WORDS = {"crowd", "crowds", "crowded", "red", "busy", "people"}
_BLOCKED = {"blocked", "closed", "shut", "obstacle", "unavailable", "impassable",
            "obstructed", "inaccessible", "off-limits", "occupied"}
_FILLER = {"please", "exactly", "actually", "really", "now"}
_GERUNDS = {"going": "go", "moving": "move", "turning": "turn", "heading": "head",
            "taking": "take", "keeping": "keep", "avoiding": "avoid", "passing": "pass",
            "stopping": "stop", "setting": "set", "leaving": "leave", "stepping": "step",
            "walking": "walk", "driving": "drive"}
_NUMBER = re.compile(r"#?[0-9]{1,18}")


def tokens(question: str) -> list[str]:
    """The words of a question: lower case, punctuation and quotes dropped, contractions open.

    Example:
        >>> tokens("Why doesn't the robot go north in Grid #12?")
        ['why', 'does', 'not', 'the', 'robot', 'go', 'north', 'in', 'grid', '12']
    """
    text = question.lower().replace("’", "'").replace("‘", "'")
    text = re.sub(r"[?!.,;:()\"“”]+", " ", text)
    words = []
    for word in text.split():
        word = word.strip("'") if word.count("'") != 1 or not word.endswith("s'") else word
        if not word:
            continue
        words.extend(_CONTRACTIONS.get(word, word).split())
    return [word.removeprefix("#") if _NUMBER.fullmatch(word) else word for word in words
            if word not in _FILLER]


class _Reader:
    """A cursor over the tokens with the grammar's small helpers."""

    def __init__(self, words: list[str]) -> None:
        self.words = words
        self.at = 0

    @property
    def rest(self) -> list[str]:
        return self.words[self.at:]

    def peek(self, *sequence: str) -> bool:
        return tuple(self.words[self.at:self.at + len(sequence)]) == sequence

    def take(self, *sequence: str) -> bool:
        if self.peek(*sequence):
            self.at += len(sequence)
            return True
        return False

    def take_any(self, options: tuple[tuple[str, ...], ...]) -> bool:
        return any(self.take(*option) for option in options)

    def take_word(self, options: set[str]) -> str | None:
        if self.at < len(self.words) and self.words[self.at] in options:
            self.at += 1
            return self.words[self.at - 1]
        return None


def _refuse(question: str, understood: str, missing: str, example: str) -> QuestionError:
    return QuestionError(refusal(question, understood, missing, example))


def refusal(question: str, understood: str, missing: str, example: str) -> str:
    """The one line said for a question that cannot be answered.

    Example:
        >>> refusal("why fly?", "a why-question", "an action of the robot", "Why east?")
        "cannot answer 'why fly?': understood a why-question; missing an action of the \
robot; e.g. 'Why east?'"
    """
    return (f"cannot answer {quoted(question.strip())}: understood {understood}; missing "
            f"{missing}; e.g. '{example}'")


def parse(question: str, book: PhraseBook) -> Query:
    """The ``Query`` a question asks, its places resolved to cells by ``book``.

    Raises:
        QuestionError: one line saying what was understood, what is missing and an
            example of the closest form that works.
    """
    reader = _Reader(tokens(question))
    if reader.take("why") or reader.take("how", "come"):
        return _why(reader, book, question)
    if reader.take_any((("what", "would", "happen", "if"), ("what", "happens", "if"),
                        ("what", "if"), ("suppose",), ("imagine",), ("if",))):
        return _what_if(reader, book, question)
    if reader.peek("how") or reader.peek("what", "is", "the", "chance") or reader.peek(
            "what", "is", "the", "probability") or reader.peek("what", "are", "the", "chances"):
        return _how(reader, question)
    if reader.take("where") or reader.take("what", "comes", "after") or reader.take(
            "what", "is", "next", "after"):
        return _where(reader, book, question)
    if reader.take("what"):
        return _what(reader, book, question)
    if reader.take("when"):
        reader.take_word(_AUXILIARIES)
        reader.take_any(_SUBJECTS)
        action = " ".join(_base(reader.rest))
        if not action or not book.is_action_phrase(action):
            what = f" ({quoted(action)} is none)" if action else ""
            raise _refuse(question, "a when-question", f"an action of the robot{what}",
                          "When does the robot move north?")
        return Query(QuestionKind.WHEN, action=action)
    raise _refuse(question, "no question word (why, what, what if, how, where, when)",
                  "what is asked", "Why does the robot move east in grid 12?")


def _base(words: list[str]) -> list[str]:
    """The first word in its base form ("going north" -> "go north")."""
    if words and words[0] in _GERUNDS:
        return [_GERUNDS[words[0]], *words[1:]]
    return words


def _why(reader: _Reader, book: PhraseBook, question: str) -> Query:
    negated = reader.take("not")
    if reader.take_word(_AUXILIARIES):
        negated = reader.take("not") or negated  # "why does not the robot" (doesn't)
    reader.take_any(_SUBJECTS)  # also without an auxiliary: "how come the robot goes east"
    negated = reader.take("not") or negated
    body = _base(reader.rest)
    if not body:
        raise _refuse(question, "a why-question", "what the robot does (an action)",
                      "Why does the robot move east in grid 12?")
    action, foil, place, cells = _action_foil_place(body, book, question)
    if not book.is_action_phrase(action):  # the long way, the crowd, through a cell
        special = _why_special(body, book, negated, question)
        if special is not None:
            return special
    if negated:  # "why not north in grid 12": north is the foil, the plan's action the fact
        if foil:
            raise _refuse(question, f"why not {quoted(action)} rather than {quoted(foil)}",
                          "one alternative", "Why not move north in grid 12?")
        return Query(QuestionKind.WHY_NOT, foil=action, place=place, cells=cells)
    if foil and foil != DIFFERENT:
        return Query(QuestionKind.WHY_NOT, action=action, foil=foil, place=place, cells=cells)
    return Query(QuestionKind.WHY, action=action, foil=foil, place=place, cells=cells)


def _why_special(body: list[str], book: PhraseBook, negated: bool,
                 question: str) -> Query | None:
    """The long way, the crowd, through or around a cell; None for an action question."""
    if _long_way(body) or (negated and _shortest(body)):  # "the long way", "so long"
        return Query(QuestionKind.WHY_LONG_WAY)
    reader = _Reader(body)
    avoid = reader.take_word({"avoid", "skip", "bypass"}) is not None
    if avoid:
        if set(reader.rest) & _CROWD_WORDS and not book.cells(" ".join(reader.rest)):
            return Query(QuestionKind.WHY_AVOID_CROWD)
        place = " ".join(reader.rest)
        return Query(QuestionKind.WHY_NOT_THROUGH, place=place,
                     cells=tuple(_place_cells(book, place, question)))
    reader = _Reader(body)
    reader.take_word(_MOVE_VERBS)
    if reader.take_word({"through", "via", "across", "into", "to", "past"}):
        rest = [word for word in reader.rest if word != "crowded"] or reader.rest
        place = " ".join(reader.rest)
        if book.cells(place) or book.cells(" ".join(rest)):
            cells = book.cells(place) or book.cells(" ".join(rest))
            kind = QuestionKind.WHY_NOT_THROUGH if negated else QuestionKind.WHY_THROUGH
            return Query(kind, place=place, cells=tuple(_checked(book, cells, place)))
        if set(reader.rest) & _CROWD_WORDS:
            return Query(QuestionKind.WHY_AVOID_CROWD if negated
                         else QuestionKind.WHY_THROUGH_CROWD)
        raise _refuse(question, "a why-question about going through a place",
                      f"a place called {quoted(place)}",
                      "Why does the robot go through grid 13?")
    return None


def _long_way(words: list[str]) -> bool:
    """Whether the words ask about the long way: "a longer route", "so long", "the detour"."""
    found = set(words)
    return bool(found & {"detour", "roundabout"} or (
        found & {"long", "longer"} and found & {"way", "route", "path", "road", "trip"}))


def _shortest(words: list[str]) -> bool:
    return any(word in {"shortest", "shorter", "direct", "quickest", "fastest"}
               for word in words)


def _action_foil_place(words: list[str], book: PhraseBook,
                       question: str) -> tuple[str, str, str, tuple[int, ...]]:
    """(action, foil, place, cells) of "move east rather than north in grid 12" and kin."""
    for index in range(len(words)):
        reader = _Reader(words[index:])
        if reader.take_any(_CONTRASTS):
            head, tail = words[:index], reader.rest
            foil_words, place, cells = _split_place(tail, book, question)
            head_words, head_place, head_cells = _split_place(head, book, question)
            if head_cells and not cells:  # "move east in grid 12 rather than north"
                place, cells = head_place, head_cells
            foil = DIFFERENT if _is_different(foil_words) else " ".join(_base(foil_words))
            return " ".join(head_words), foil, place, cells
    action_words, place, cells = _split_place(words, book, question)
    return " ".join(action_words), "", place, cells


def _is_different(words: list[str]) -> bool:
    """Whether the words are the paper's foil: "take a different action", "something else"."""
    text = " ".join(words)
    return bool(re.fullmatch(r"(?:(?:take|taking|do|doing|make|making) )?"
                             r"(?:(?:a |any |another |some )?(?:different|other|another|else)? ?"
                             r"(?:actions?|moves?|thing)|(?:something|anything) else|otherwise)",
                             text))


_PREPOSITIONS = {"in", "at", "on", "from", "into", "near", "by", "around", "next", "to"}
_CELL_WORDS = {"grid", "cell", "state", "square", "tile"}


def _split_place(words: list[str], book: PhraseBook,
                 question: str) -> tuple[list[str], str, tuple[int, ...]]:
    """Split off the longest tail that names a place: (head words, place, its cells).

    Words that are an action phrase as a whole have no place ("move along the corridor":
    the corridor belongs to the action). A preposition left at the end of the head goes
    unless the head needs it ("turn around").
    """
    if words and book.is_action_phrase(" ".join(_base(words))):
        return _base(words), "", ()  # "move into the alleyway": all action, no place
    for index in range(len(words)):
        tail = words[index:]
        place = " ".join(tail)
        cells = book.cells(place)
        if not cells:
            continue
        head = words[:index]
        while head and head[-1] in _PREPOSITIONS and not book.is_action_phrase(
                " ".join(_base(head))):
            head = head[:-1]  # "go left at 12": "at" is the place's
        return _base(head), place, tuple(_checked(book, cells, place))
    for index in range(1, len(words)):  # "... a different action in the kitchen": say which
        head = " ".join(_base(words[:index]))
        if words[index] in _PREPOSITIONS and (
                _is_different(words[:index]) or book.is_action_phrase(head)):
            raise _refuse(question, f"a question about {quoted(head)}",
                          f"a place called {quoted(' '.join(words[index:]))} (places are "
                          "worded like 'in grid 12', 'at the landmark')",
                          "Why does the robot move east in grid 12?")
    return _base(words), "", ()


def _checked(book: PhraseBook, cells: list[int], place: str) -> list[int]:
    grid_map = book.plan.mdp.grid_map
    if cells[0] >= OFF_EVERY_MAP:
        raise QuestionError(f"{quoted(place, 30)} is not on the map (cells 0 to "
                            f"{grid_map.num_cells - 1})")
    if not grid_map.contains(cells[0]):
        raise QuestionError(f"grid {cells[0]} is not on the map (cells 0 to "
                            f"{grid_map.num_cells - 1}); e.g. 'What does the robot do in grid "
                            f"{grid_map.start}?'")
    return cells


def _place_cells(book: PhraseBook, place: str, question: str) -> list[int]:
    return _required_place(book, place, question, "a question about a place", "a place",
                           "Why does the robot avoid grid 13?")


def _what_if(reader: _Reader, book: PhraseBook, question: str) -> Query:
    words = reader.rest
    example = "What if grid 13 were blocked?"
    if words and words[0] in {"we", "you", "i", "someone", "they"}:
        words = words[1:]
    if words and words[0] in {"block", "close", "blocked", "closed", "shut"}:
        place = " ".join(words[1:])
        return Query(QuestionKind.WHAT_IF_BLOCKED, place=place,
                     cells=tuple(_one(book, place, question, example)))
    for index, word in enumerate(words):
        if word in _BLOCKED or (word == "an" and words[index + 1:index + 2] == ["obstacle"]):
            head = [w for w in words[:index]
                    if w not in {"is", "were", "was", "became", "becomes", "got", "gets",
                                 "get", "be", "are", "had", "been", "turned", "into",
                                 "suddenly", "completely"}]
            place = " ".join(head)
            return Query(QuestionKind.WHAT_IF_BLOCKED, place=place,
                         cells=tuple(_one(book, place, question, example)))
    raise _refuse(question, "a what-if question", "what changes ('... were blocked')", example)


def _one(book: PhraseBook, place: str, question: str, example: str) -> list[int]:
    cells = _required_place(book, place, question, "a what-if question about a blocked place",
                            "the place that is blocked", example)
    if len(cells) > 1:
        raise _refuse(question, f"a what-if question; {quoted(place)} names {len(cells)} "
                      "states", "one state", f"What if grid {cells[0]} were blocked?")
    return cells


def _how(reader: _Reader, question: str) -> Query:
    words = reader.rest
    text = " ".join(words)
    numbers = [int(word) for word in words if _NUMBER.fullmatch(word)]
    if any(word in {"likely", "chance", "chances", "probability", "probable"} for word in words):
        if not numbers:
            raise _refuse(question, "a how-likely question", "the number of steps",
                          "How likely is the robot to arrive within 12 steps?")
        return Query(QuestionKind.HOW_LIKELY, steps=numbers[-1])
    if text.startswith("how many") and set(words) & _CROWD_WORDS:
        return Query(QuestionKind.HOW_MANY_CROWDED)
    if text.startswith(("how long", "how many steps", "how many moves", "how far",
                        "how many cells", "how quickly", "how soon")):
        return Query(QuestionKind.HOW_LONG)
    raise _refuse(question, "a how-question", "one the robot can answer (how long, how many "
                  "steps, how likely within k steps, how many crowded cells)",
                  "How long will it take?")


def _where(reader: _Reader, book: PhraseBook, question: str) -> Query:
    reader.take_word(_AUXILIARIES)
    reader.take_any(_SUBJECTS)
    reader.take_word({"go", "head", "move", "goes", "heads", "moves", "next"})
    reader.take("next")
    if not reader.take_word({"after", "from", "past", "beyond"}):
        reader.take_word({"leaving"})
    place = " ".join(reader.rest)
    cells = _required_place(book, place, question, "a where-question", "the place to go on from",
                            "Where does the robot go after grid 12?")
    return Query(QuestionKind.WHERE_NEXT, place=place, cells=tuple(cells))


def _what(reader: _Reader, book: PhraseBook, question: str) -> Query:
    reader.take_word(_AUXILIARIES)
    reader.take_any(_SUBJECTS)
    reader.take_word({"do", "happens", "happen", "does", "doing"})
    place = " ".join(reader.rest)
    cells = _required_place(book, place, question, "a what-question", "the place asked about",
                            "What does the robot do in grid 12?")
    return Query(QuestionKind.WHAT, place=place, cells=tuple(cells))


def _required_place(book: PhraseBook, place: str, question: str, understood: str,
                    unnamed: str, example: str) -> list[int]:
    """The cells ``place`` names; a refusal when it is empty (``unnamed``) or names none."""
    cells = book.cells(place) if place else []
    if not cells:
        missing = f"a place called {quoted(place)}" if place else unnamed
        raise _refuse(question, understood, missing, example)
    return _checked(book, cells, place)
