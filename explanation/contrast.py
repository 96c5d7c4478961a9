"""The numbers behind a contrastive answer: what each action in a state would cost.

For a plan with policy pi and a state s, taking action a once and then following pi costs,
in expectation (one-step lookahead on the exact policy values of ``planning``):

    E[steps | s, a]   = sum_s' P(s' | s, a) * (1 + steps_pi(s')),
    E[crowded | s, a] = sum_s' P(s' | s, a) * (crowded(s') + crowded_pi(s')),
    Q(s, a)           = E[steps | s, a] + w * E[crowded | s, a]

where ``steps_pi`` and ``crowded_pi`` are ``planning.policy_values`` with entry costs 1 and
``crowded``, and w is the plan's crowd weight. The last line is the plan's Q-value, so these
numbers split ``Plan.q_values`` into its two parts.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from navexplain.planning import Action, Plan, policy_values
from navexplain.planning.solver import TIE_TOLERANCE

__all__ = ["ActionOutcome", "action_outcomes", "policy_expectations", "tied"]

#: Costs are shown to two decimals; two that show alike are told as a tie, never as
#: "9.60 instead of 9.60".
SHOWN_DECIMALS = 2


def tied(cost: float, reference: float, error_bound: float = 0.0) -> bool:
    """Whether two expected costs are equally good as far as the plan can tell.

    They tie when they differ by at most the solver's tie tolerance or twice its
    certified relative error bound (each value may be off by ``error_bound``), relative to
    ``max(1, |reference|)``, or when they show the same to ``SHOWN_DECIMALS`` decimals.

    Example:
        >>> tied(9.600004, 9.6), tied(9.61, 9.6), tied(2.0, 2.0 + 1e-12)
        (True, False, True)
    """
    if not (np.isfinite(cost) and np.isfinite(reference)):
        return bool(cost == reference)
    bound = max(TIE_TOLERANCE, 2.0 * error_bound) * max(1.0, abs(reference))
    return bool(abs(cost - reference) <= bound
                or f"{cost:.{SHOWN_DECIMALS}f}" == f"{reference:.{SHOWN_DECIMALS}f}")


class ActionOutcome(NamedTuple):
    """What taking ``action`` once in a state, then following the plan, would cost.

    Attributes:
        action: the action.
        expected_steps: expected steps to the destination.
        expected_crowded: expected crowded entries to the destination.
        expected_cost: ``expected_steps + w * expected_crowded`` (the plan's Q-value).
        can_reach: whether the destination is still reached with probability 1.
        blocked: whether the intended move runs into an obstacle or the map's edge.
        is_tied: whether its expected cost ties with the plan's action (``tied``).
    """

    action: Action
    expected_steps: float
    expected_crowded: float
    expected_cost: float
    can_reach: bool
    blocked: bool
    is_tied: bool

    def to_dict(self) -> dict:
        """JSON-ready numbers (None for an infinite expectation)."""
        return {"action": self.action.word, "expected_steps": _finite(self.expected_steps),
                "expected_crowded": _finite(self.expected_crowded),
                "expected_cost": _finite(self.expected_cost), "can_reach": self.can_reach,
                "blocked": self.blocked, "ties_with_plan": self.is_tied}


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


@functools.lru_cache(maxsize=16)
def policy_expectations(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """``(steps_pi, crowded_pi)``: E[steps] and E[crowded entries] to go, for every cell."""
    mdp = plan.mdp
    steps = policy_values(mdp, plan.policy, np.ones(mdp.num_cells))
    crowded = policy_values(mdp, plan.policy, mdp.crowded)
    return steps, crowded


def action_outcomes(plan: Plan, cell: int) -> tuple[ActionOutcome, ...]:
    """One ``ActionOutcome`` per action available in ``cell`` (only stop at the destination).

    Example:
        >>> from navexplain.planning import GridMDP, Objective, load_map, solve
        >>> plan = solve(GridMDP(load_map("paper")), Objective.SHORTEST)
        >>> [round(o.expected_steps, 3) for o in action_outcomes(plan, 4)]
        [0.0]
    """
    mdp = plan.mdp
    cell = int(cell)
    steps_to_go, crowded_to_go = policy_expectations(plan)
    if mdp.is_terminal(cell):
        return (ActionOutcome(Action.STOP, 0.0, 0.0, 0.0, True, False, True),)
    planned = plan.action(cell)
    costs = {}
    outcomes = []
    for action in mdp.actions(cell):
        steps = crowded = 0.0
        for next_state, probability in mdp.successor_distribution(cell, action).items():
            steps += probability * (1.0 + steps_to_go[next_state])
            crowded += probability * (mdp.crowded[next_state] + crowded_to_go[next_state])
        cost = steps + plan.crowd_weight * crowded
        costs[action] = cost
        outcomes.append((action, float(steps), float(crowded), float(cost)))
    best = costs.get(planned, min(costs.values()))
    return tuple(
        ActionOutcome(action, steps, crowded, cost, bool(np.isfinite(cost)),
                      mdp.move(cell, action) == cell, tied(cost, best, plan.error_bound))
        for action, steps, crowded, cost in outcomes)
