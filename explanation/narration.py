"""Narration of an executed run, worded in the user's preference, slips told truthfully."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from explanation.preference import Preference
from planning import Action, Plan, SlipKind

__all__ = ["ExecutedStep", "narrate"]


class ExecutedStep(NamedTuple):
    """One executed step: where the robot was, what it did, where it meant to and did end."""

    cell: int
    action: Action
    intended_cell: int
    outcome_cell: int
    slip: SlipKind


def narrate(steps: Sequence[ExecutedStep], plan: Plan,
            preference: Preference) -> tuple[str | None, ...]:
    """One sentence per executed step, None where the preference does not select its cell."""
    raise NotImplementedError
