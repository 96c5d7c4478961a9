"""Narration of an executed run, worded in the user's preference, slips told truthfully.

One sentence per executed step, in the corpus of the preference, for the steps whose cell
the preference's locality and specificity select (``find_states``); None for the others,
except that a slip out of a segment, region or position is followed to the step that
brings the robot back ("The robot came back into the segment in grid 12."), so no change
of where the robot is goes untold between two told steps.

* a step that went as intended reads like an explanation sentence: "The robot moves east
  in grid 12."; the final stop: "The robot stops in grid 4.";
* a slip in place: "The robot tried to move north in grid 13 but slipped and stayed in
  grid 13.";
* a sideways or backward slip: "... but slipped east into grid 14." (the egocentric corpus
  says "to its left", "to its right", "backwards"; the landmark corpus names what it
  slipped into);
* an outcome the MDP has no name for (``slip`` None: a diagonal cell, two cells away):
  "... but was carried off course into grid 9.";
* a slip into an obstacle or the map's edge: "... but slipped north into an obstacle and
  stayed in grid 13." / "... but slipped east into the wall and stayed in grid 13."; an
  intended move into one (only a policy from elsewhere does that): "... but bumped into an
  obstacle and stayed in grid 13." (landmark: "The robot ran into an obstacle towards the
  landmark and stayed in the corridor.").

The egocentric corpus tracks the robot's real heading (``heading_after``): it turns to
face each intended move; a sideways slip is a wrong turn that leaves it facing the slip's
direction; slipping backwards or in place leaves it facing the intended direction.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from navexplain.explanation.corpus import (
    RouteContext,
    base_form,
    blocker,
    find_corpus,
    heading_after,
    place_preposition,
    route_context,
)
from navexplain.explanation.explain import find_states
from navexplain.explanation.landmark_words import area_of
from navexplain.explanation.preference import Corpus, LocalityKind, Preference, Specificity
from navexplain.explanation.words import robot_sentence
from navexplain.planning import Action, Plan, SlipKind

__all__ = ["ExecutedStep", "narrate"]


class ExecutedStep(NamedTuple):
    """One executed step: where the robot was, what it did, where it meant to and did end."""

    cell: int
    action: Action
    intended_cell: int
    outcome_cell: int
    slip: SlipKind | None  # None: an outcome no slip kind names ("other")


_EGOCENTRIC_SLIPS = {SlipKind.LEFT: "to its left", SlipKind.RIGHT: "to its right",
                     SlipKind.BACK: "backwards"}


def _slip_direction(step: ExecutedStep, corpus: Corpus) -> str:
    """Which way the robot slipped, in the corpus's words."""
    if corpus is Corpus.EGOCENTRIC:
        return _EGOCENTRIC_SLIPS[step.slip]
    if corpus is Corpus.LANDMARK:
        return "backwards" if step.slip is SlipKind.BACK else "sideways"
    return step.slip.direction(step.action).word


def _outcome_place(context: RouteContext, step: ExecutedStep, corpus: Corpus) -> str:
    """Where a slip took the robot: "into grid 14", "onto the highway", "along the highway".

    In the landmark corpus, a slip within one area goes "along" it (or "through" a crowded
    one or a hall); one into another area names it.
    """
    if corpus is not Corpus.LANDMARK:
        return f"into grid {step.outcome_cell}"
    grid_map = context.grid_map
    name = grid_map.place_name(step.outcome_cell)
    if name is not None:
        return f"{'into' if place_preposition(name) == 'in' else 'to'} {name}"
    here, there = area_of(grid_map, step.cell), area_of(grid_map, step.outcome_cell)
    if here != there:
        return there.into
    if there.crowded or not there.is_linear:
        return f"through {there.noun}"
    return f"along {there.noun}"


def _stayed_place(context: RouteContext, step: ExecutedStep, corpus: Corpus) -> str:
    """Where the robot stayed: "in grid 13", "in the landmark", "on the highway"."""
    if corpus is not Corpus.LANDMARK:
        return f"in grid {step.cell}"
    grid_map = context.grid_map
    name = grid_map.place_name(step.cell)
    if name is not None:
        return f"{place_preposition(name)} {name}"
    return area_of(grid_map, step.cell).inside


def _sentence(context: RouteContext, step: ExecutedStep, corpus: Corpus,
              heading: Action | None) -> str:
    vocabulary = find_corpus(corpus)
    off_route = not context.is_on_route(step.cell)
    action_words, place_words = vocabulary.words(context, step.cell, step.action, heading,
                                                 off_route)
    if step.action is Action.STOP or (step.slip is SlipKind.INTENDED
                                      and step.outcome_cell == step.intended_cell
                                      and step.outcome_cell != step.cell):
        return robot_sentence(action_words, place_words)
    tried = f"The robot tried to {base_form(action_words)} {place_words} but"
    if step.slip is None:
        return f"{tried} was carried off course {_outcome_place(context, step, corpus)}."
    if step.outcome_cell == step.cell:
        stayed = _stayed_place(context, step, corpus)
        direction = step.slip.direction(step.action)
        if direction is None:
            return f"{tried} slipped and stayed {stayed}."
        what = blocker(context.grid_map, step.cell, direction)
        if step.slip is SlipKind.INTENDED and corpus is Corpus.LANDMARK:
            # its words for a blocked move already say so: "runs into an obstacle"
            return f"The robot ran into {what} {place_words} and stayed {stayed}."
        if step.slip is SlipKind.INTENDED:
            return f"{tried} bumped into {what} and stayed {stayed}."
        return f"{tried} slipped {_slip_direction(step, corpus)} into {what} and stayed {stayed}."
    return (f"{tried} slipped {_slip_direction(step, corpus)} "
            f"{_outcome_place(context, step, corpus)}.")


def narrate(steps: Sequence[ExecutedStep], plan: Plan,
            preference: Preference) -> tuple[str | None, ...]:
    """One sentence per executed step, None where the preference does not select its cell.

    Args:
        steps: the executed steps, in order (the last one normally the stop).
        plan: the plan that was executed.
        preference: its locality and specificity choose the steps told, its corpus the words.

    Raises:
        PreferenceError: for a segment not on the plan's route (see ``find_states``).

    Example:
        >>> from navexplain.planning import GridMDP, Objective, load_map, solve
        >>> plan = solve(GridMDP(load_map("paper")), Objective.SHORTEST)
        >>> narrate([ExecutedStep(13, Action.NORTH, 8, 13, SlipKind.STAY)], plan, Preference())
        ('The robot tried to move north in grid 13 but slipped and stayed in grid 13.',)
    """
    context = route_context(plan)
    selected = find_states(plan, preference, (step.cell for step in steps))
    heading: Action | None = None
    sentences: list[str | None] = []
    # Slips out of a segment, region or position are followed to the way back; with
    # critical specificity the untold stretches between critical states are the route's.
    follows_excursions = (preference.locality.kind is not LocalityKind.GLOBAL
                          and preference.specificity is Specificity.ALL)
    away = False  # slipped out of the locality and not back yet
    for step in steps:
        step = ExecutedStep(int(step.cell), Action(step.action), int(step.intended_cell),
                            int(step.outcome_cell),
                            None if step.slip is None else SlipKind(step.slip))
        if step.cell in selected:
            sentences.append(_sentence(context, step, preference.corpus, heading))
            away = follows_excursions and step.outcome_cell not in selected and (
                step.outcome_cell != step.intended_cell)
        elif away and step.outcome_cell in selected:
            sentences.append(_came_back(context, step, preference))
            away = False
        else:
            sentences.append(None)
        if step.action is not Action.STOP:
            heading = None if step.slip is None else heading_after(step.action, step.slip)
    return tuple(sentences)


def _came_back(context: RouteContext, step: ExecutedStep, preference: Preference) -> str:
    """The step that brings the robot back into the locality it slipped out of."""
    locality = preference.locality
    what = {LocalityKind.SEGMENT: "the segment", LocalityKind.REGION: f"the region "
            f"'{locality.target}'"}.get(locality.kind)
    back = ExecutedStep(step.outcome_cell, step.action, step.outcome_cell, step.outcome_cell,
                        SlipKind.STAY)
    place = _stayed_place(context, back, preference.corpus)
    if what is None:  # a position: the one cell told
        return f"The robot came back {place}."
    return f"The robot came back into {what} {place}."
