"""Algorithm 1 of the paper (section III-C): an ordered list of template sentences.

    S' <- findStates(S, lo, sp);  V <- findCorpus(co);  Q <- [s0]
    while Q: s <- pop head; a <- pi*(s); push every s' with delta(s, a, s') > 0;
             if s in S': append tau(V, s, a)

Beyond the paper, the sentences are planned as structures first (``Sentence``: the states,
the action, the heading, whether off-route, the words last) and a run of consecutive route
states that read the same in the corpus (``Vocabulary.run_key``) is told once with its
extent ("The robot moves north from grid 22 to grid 12."); ``verbatim=True`` gives
Algorithm 1's one sentence per state. Where route states before a told one were not told,
the egocentric corpus first gives the compass heading and the turn left out.

As printed, the walk has no visited set and, under slip noise, reaches every state. The
paper's examples follow the nominal route, so ``Coverage.NOMINAL`` (the default) walks the
nominal route; ``Coverage.CONTINGENCY`` then continues breadth-first over every state the
robot can slip into, each once, marking those sentences as off-route.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from navexplain.explanation.corpus import (
    Resumption,
    RouteContext,
    Vocabulary,
    find_corpus,
    heading_after,
    route_context,
)
from navexplain.explanation.errors import PreferenceError
from navexplain.explanation.preference import LocalityKind, Preference, Specificity, resolve_place
from navexplain.explanation.realise.egocentric import relative_turn
from navexplain.explanation.words import number_word, robot_sentence, strip_article
from navexplain.planning import Action, GridMap, Plan

__all__ = ["Coverage", "Explanation", "Sentence", "WalkStep", "basic_explanation", "explain",
           "find_states", "plan_sentences", "segment_cells", "walk"]


class Coverage(enum.Enum):
    """Which states the walk visits: the nominal route, or also every state slipped into."""

    NOMINAL = "nominal"
    CONTINGENCY = "contingency"


class WalkStep(NamedTuple):
    """One state of the walk, the robot's heading on arriving there, and whether it is off-route."""

    cell: int
    heading: Action | None
    off_route: bool


@dataclass(frozen=True)
class Sentence:
    """One sentence of an explanation as data: the template tau(V, s, a) and its words.

    Attributes:
        state: the (first) cell explained.
        action: the plan's action there.
        heading: the direction the robot faces on arriving (None at the start).
        off_route: whether the state is reached only by slipping.
        action_words: the corpus's words for the action ("moves east").
        place_words: the corpus's words for the state with a preposition ("in grid 12"),
            or for a run its extent ("from grid 22 to grid 12").
        states: every state the sentence tells, in route order (``(state,)`` unless a run).
        end: the cell the last told move enters (None at the destination).
        resumption: the heading (and last turn) the reader was not told, when route
            states before this one were skipped; None otherwise.
        lead: the corpus's words for it ("Heading east,"), "" when it says none.
    """

    state: int
    action: Action
    heading: Action | None
    off_route: bool
    action_words: str
    place_words: str
    states: tuple[int, ...] = ()
    end: int | None = None
    resumption: Resumption | None = None
    lead: str = ""

    @property
    def text(self) -> str:
        """The rendered sentence: "The robot moves east in grid 12."."""
        return robot_sentence(self.action_words, self.place_words, self.lead, self.off_route)

    @property
    def is_run(self) -> bool:
        """Whether it tells several states at once."""
        return len(self.states) > 1

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Explanation:
    """An ordered list of sentences for one plan and preference.

    Attributes:
        plan: the plan explained.
        preference: the preference it was worded for.
        coverage: which states were walked.
        sentences: the sentences, in walk order.
        verbatim: whether it has one sentence per state (Algorithm 1 as printed).
    """

    plan: Plan
    preference: Preference
    coverage: Coverage
    sentences: tuple[Sentence, ...]
    verbatim: bool = False

    def texts(self) -> list[str]:
        """The rendered sentences."""
        return [sentence.text for sentence in self.sentences]

    @property
    def states(self) -> tuple[int, ...]:
        """Every state told, in walk order (a run counts each of its states)."""
        return tuple(state for sentence in self.sentences for state in sentence.states)

    def __str__(self) -> str:
        """The numbered sentences, one a line: "1. The robot moves east in grid 12."."""
        return "\n".join(f"{number}. {text}" for number, text in enumerate(self.texts(), 1))

    @property
    def is_empty(self) -> bool:
        """Whether no state of the walk was selected (e.g. a region the route never enters)."""
        return not self.sentences


def walk(plan: Plan, coverage: Coverage = Coverage.NOMINAL) -> tuple[WalkStep, ...]:
    """The ordered walk of Algorithm 1 (its queue Q), each state once.

    The nominal route comes first, in order; with ``Coverage.CONTINGENCY`` the walk then
    goes on breadth-first through every state the robot can slip into under the policy
    (successors in the order intended, stay, left, right, back). The heading on arriving is
    the direction the robot faces after the move that got it there (``heading_after``).
    """
    context = route_context(plan)
    steps = [WalkStep(step.cell, context.route_heading(step.cell), False)
             for step in context.route]
    if coverage is Coverage.CONTINGENCY:
        visited = set(context.position)
        queue = deque(context.position)
        while queue:
            cell = queue.popleft()
            action = plan.action(cell)
            if action is None or action is Action.STOP:
                continue
            for next_cell, _, slip in plan.mdp.successors(cell, action):
                if next_cell not in visited:
                    visited.add(next_cell)
                    queue.append(next_cell)
                    steps.append(WalkStep(next_cell, heading_after(action, slip), True))
    return tuple(steps)


def segment_cells(context: RouteContext, start: str, end: str) -> tuple[int, ...]:
    """The route cells from place ``start`` to place ``end``, both included.

    Raises:
        PreferenceError: when an end is not on the route or comes after the other; the
            message lists the segments that exist.
    """
    grid_map = context.grid_map
    ends = [resolve_place(start, grid_map), resolve_place(end, grid_map)]
    for written, cell in zip((start, end), ends, strict=True):
        if not context.is_on_route(cell):
            raise PreferenceError(
                f"segment:{start}-{end}: {_describe(grid_map, cell, written)} is not on the "
                f"{context.plan.objective.value} route; {_existing_segments(context)}")
    first, last = (context.position[cell] for cell in ends)
    if first > last:
        raise PreferenceError(
            f"segment:{start}-{end}: the route passes {_describe(grid_map, ends[1], end)} "
            f"before {_describe(grid_map, ends[0], start)}; did you mean "
            f"segment:{end}-{start}?")
    return tuple(step.cell for step in context.route[first:last + 1])


def _describe(grid_map: GridMap, cell: int, written: str) -> str:
    name = grid_map.place_name(cell)
    return f"{name} (cell {cell})" if name and not written.isdigit() else f"cell {cell}"


def _existing_segments(context: RouteContext) -> str:
    named = [step.cell for step in context.route
             if context.grid_map.place_name(step.cell) is not None]
    words = [strip_article(context.grid_map.place_name(cell)) for cell in named]
    pairs = [f"segment:{a}-{b}" for i, a in enumerate(words) for b in words[i + 1:]]
    cells = " ".join(str(step.cell) for step in context.route)
    return (f"segments that exist: {', '.join(pairs)} (or any two cells of the route in "
            f"order: {cells})")


def find_states(plan: Plan, preference: Preference,
                states: Iterable[int] | None = None) -> frozenset[int]:
    """findStates(S, lo, sp) of Algorithm 1: the states of ``S`` the preference selects.

    Args:
        plan: the plan (its route defines segments).
        preference: locality and specificity are used.
        states: ``S``; default every cell from which the plan reaches the destination.

    Returns:
        ``S`` restricted to the locality (the whole of it, the route segment, the region or
        the one position) and, for ``critical``, to the start, landmarks and destination.

    Raises:
        PreferenceError: for a segment that is not on the route, or names not on the map.
    """
    grid_map = plan.mdp.grid_map
    locality = preference.locality
    locality.check(grid_map)
    if states is None:
        states = np.flatnonzero(np.isfinite(plan.values))
    selected = {int(cell) for cell in states}
    if locality.kind is LocalityKind.SEGMENT:
        selected &= set(segment_cells(route_context(plan), locality.start, locality.end))
    elif locality.kind is LocalityKind.REGION:
        selected &= set(grid_map.regions[locality.target])
    elif locality.kind is LocalityKind.POSITION:
        selected &= {resolve_place(locality.target, grid_map)}
    if preference.specificity is Specificity.CRITICAL:
        selected &= grid_map.critical_cells
    return frozenset(selected)


def explain(plan: Plan, preference: Preference, coverage: Coverage = Coverage.NOMINAL,
            verbatim: bool = False) -> Explanation:
    """Algorithm 1: the explanation of ``plan`` worded for ``preference``.

    Walks the states (see ``walk``), keeps those ``find_states`` selects, plans the
    sentences (``plan_sentences``) and words each with the corpus's vocabulary V: the
    template tau(V, s, a) = "The robot <a> in <s>." for one state, or the run's extent.

    Args:
        plan: the plan.
        preference: locality, specificity and corpus.
        coverage: the nominal route, or also every state the robot can slip into.
        verbatim: one sentence per state exactly as Algorithm 1 prints it (no runs, no
            heading lead).

    Raises:
        PreferenceError: for a segment not on the route (the message suggests those that
            exist). A region the route never enters gives an empty explanation.

    Example:
        >>> from navexplain.planning import GridMDP, Objective, load_map, solve
        >>> plan = solve(GridMDP(load_map("paper")), Objective.SHORTEST)
        >>> preference = Preference.parse(locality="segment:landmark-destination")
        >>> explain(plan, preference).texts()[:2]
        ['The robot moves east in grid 12.', 'The robot moves north in grid 13.']
        >>> explain(plan, Preference()).texts()[:2]
        ['The robot moves east from grid 20 to grid 22.', \
'The robot moves north from grid 22 to grid 12.']
    """
    context = route_context(plan)
    vocabulary = find_corpus(preference.corpus)
    steps = walk(plan, coverage)
    selected = find_states(plan, preference, (step.cell for step in steps))
    told = [step for step in steps if step.cell in selected]
    sentences = plan_sentences(context, vocabulary, told, verbatim)
    return Explanation(plan, preference, coverage, tuple(sentences), verbatim)


def plan_sentences(context: RouteContext, vocabulary: Vocabulary, told: list[WalkStep],
                   verbatim: bool = False) -> list[Sentence]:
    """Sentence planning: the told walk steps grouped into sentences, then worded.

    Consecutive route states (adjacent on the route, both told) with the same
    ``vocabulary.run_key`` form one sentence, unless ``verbatim``. A route state whose
    route predecessor was not told carries a ``Resumption`` (the heading, the last skipped
    turn), which the vocabulary may word first (``lead_words``).
    """
    groups: list[list[WalkStep]] = []
    keys: list[object] = []
    for step in told:
        key = None if verbatim or step.off_route else vocabulary.run_key(
            context, step.cell, context.plan.action(step.cell), step.heading)
        previous = groups[-1][-1] if groups else None
        if (key is not None and previous is not None and keys[-1] == key
                and not previous.off_route
                and context.position[previous.cell] + 1 == context.position[step.cell]):
            groups[-1].append(step)
        else:
            groups.append([step])
            keys.append(key)
    sentences = []
    last_told: int | None = None  # route position of the last told route state
    for group in groups:
        sentences.append(_sentence(context, vocabulary, group, last_told, verbatim))
        if not group[0].off_route:
            last_told = context.position[group[-1].cell]
    return sentences


def _sentence(context: RouteContext, vocabulary: Vocabulary, group: list[WalkStep],
              last_told: int | None, verbatim: bool) -> Sentence:
    first = group[0]
    action = context.plan.action(first.cell)
    states = tuple(step.cell for step in group)
    end = None if action is Action.STOP else context.plan.mdp.move(states[-1], action)
    if len(group) == 1:
        words = vocabulary.words(context, first.cell, action, first.heading, first.off_route)
    else:
        end = context.route[context.position[states[-1]] + 1].cell
        words = vocabulary.run_words(context, states, end)
    resumption = None if verbatim or first.off_route else _resumption(
        context, last_told, context.position[first.cell])
    lead = vocabulary.lead_words(resumption) if resumption else ""
    return Sentence(first.cell, action, first.heading, first.off_route, *words, states=states,
                    end=end, resumption=resumption, lead=lead)


def _resumption(context: RouteContext, last_told: int | None, position: int) -> Resumption | None:
    """The heading at route ``position`` and the last turn among the untold states before it.

    None when nothing was skipped: the state is the start or follows the last told one.
    """
    first_skipped = 0 if last_told is None else last_told + 1
    if position == 0 or first_skipped == position:
        return None
    route = context.route
    turn_cell = turn = None
    for index in range(max(first_skipped, 1), position):
        heading, action = route[index - 1].action, route[index].action
        if action is not heading:
            turn_cell, turn = route[index].cell, relative_turn(heading, action)
    return Resumption(route[position - 1].action, turn_cell, turn)


def basic_explanation(plan: Plan) -> str:
    """The study's baseline: one statement of the robot's choice of actions, no reasoning.

    Runs of the same move are counted ("east twice", "north thirteen times"); the
    statement is the same whatever the preference (not personalized).

    Example:
        >>> from navexplain.planning import GridMDP, Objective, load_map, solve
        >>> basic_explanation(solve(GridMDP(load_map("paper")), Objective.SHORTEST))
        'The robot moves east twice, north twice, east, north, east and north, and stops at \
the destination in grid 4.'
    """
    route = route_context(plan).route
    runs: list[list] = []
    for step in route[:-1]:
        if runs and runs[-1][0] is step.action:
            runs[-1][1] += 1
        else:
            runs.append([step.action, 1])
    moves = [action.word + _times(count) for action, count in runs]
    destination = route[-1].cell
    if not moves:
        return f"The robot is already at the destination in grid {destination} and stops."
    if len(moves) == 1:
        return f"The robot moves {moves[0]} and stops at the destination in grid {destination}."
    listed = ", ".join(moves[:-1]) + " and " + moves[-1]
    return f"The robot moves {listed}, and stops at the destination in grid {destination}."


def _times(count: int) -> str:
    """" twice", " three times", " twenty-four times" ("" for once)."""
    return {1: "", 2: " twice"}.get(count, f" {number_word(count)} times")
