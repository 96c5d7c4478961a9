"""Exact undiscounted stochastic-shortest-path planning for the grid MDP.

For an objective with crowd weight ``w`` the optimal values solve the Bellman equation
(discount 1, because the task ends at the destination and only proper policies count):

    V(D) = 0,
    V(s) = min_a Q(s, a),   Q(s, a) = sum_s' P(s' | s, a) * (1 + w * crowded(s') + V(s')).

Cells outside the destination's connected component cannot reach it and get ``inf``.
Every cell inside it can (a move reaches its intended neighbour with positive
probability), so the optimal policy is proper there.

Tie-break: the greedy policy takes the move with the smallest Q-value; moves whose Q-values
are within ``TIE_TOLERANCE`` (relative) of the smallest count as tied, and the first of
them in ``MOVES`` order (north, south, east, west) wins. This makes the policy
deterministic and independent of round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.errors import PolicyError, UnreachableDestinationError
from planning.mdp import Action, GridMDP, Objective

__all__ = ["TIE_TOLERANCE", "Plan", "evaluate_policy", "solve"]

#: Relative tolerance under which two Q-values count as tied.
TIE_TOLERANCE = 1e-9
#: Stop iterating when the Bellman residual is below this (absolute, per cell).
RESIDUAL_TOLERANCE = 1e-10
_NO_ACTION = -1


@dataclass(frozen=True, eq=False)
class Plan:
    """A policy for one objective with its values and Q-values.

    Attributes:
        mdp: the MDP planned on.
        objective: the objective planned for.
        crowd_weight: the weight ``w`` of R2 in the cost ``R1 + w * R2``.
        values: ``(num_cells,)`` expected cost to go; ``inf`` where the destination is
            unreachable (and on obstacles), 0 at the destination.
        q_values: ``(num_cells, 4)`` expected cost of each move then following the policy;
            ``inf`` where unreachable.
        policy: ``(num_cells,)`` int8 ``Action`` codes; -1 where there is no action.
        optimal: whether the policy is optimal for the objective (False for a policy
            evaluated from outside that is not).
    """

    mdp: GridMDP
    objective: Objective
    crowd_weight: float
    values: np.ndarray
    q_values: np.ndarray
    policy: np.ndarray
    optimal: bool = True

    def action(self, cell: int) -> Action | None:
        """The policy's action in ``cell``, or None where the destination is unreachable."""
        code = int(self.policy[int(cell)])
        return None if code == _NO_ACTION else Action(code)

    def can_reach(self, cell: int) -> bool:
        """Whether the destination is reachable from ``cell``."""
        return bool(np.isfinite(self.values[int(cell)]))


def solve(mdp: GridMDP, objective: Objective, crowd_weight: float | None = None) -> Plan:
    """The optimal plan for ``objective`` (crowd weight: the objective's default if None).

    Raises:
        UnreachableDestinationError: when the start cannot reach the destination.
    """
    weight = objective.default_crowd_weight if crowd_weight is None else float(crowd_weight)
    if weight < 0:
        raise ValueError(f"crowd_weight must be non-negative, got {weight}")
    reachable = _reachable(mdp)
    values = _value_iteration(mdp, weight, reachable)
    q_values = _q_values(mdp, values, weight, reachable)
    policy = _greedy(mdp, q_values, reachable)
    return Plan(mdp, objective, weight, values, q_values, policy)


def evaluate_policy(mdp: GridMDP, policy: object, objective: Objective,
                    crowd_weight: float | None = None) -> Plan:
    """Evaluate a policy from elsewhere (e.g. a user's RL agent) for ``objective``.

    Args:
        mdp: the MDP.
        policy: one action per cell, as an array of shape ``(num_rows, num_cols)`` or
            ``(num_cells,)``, of ``Action``, action names ("north", "n") or codes; entries
            on obstacles and unreachable cells are ignored.
        objective: the objective whose costs to evaluate.
        crowd_weight: the R2 weight (default: the objective's).

    Raises:
        PolicyError: when the shape does not fit, an entry is not an action, the policy
            stops outside the destination, or it does not reach the destination from the
            start with probability 1.
    """
    from planning.statistics import policy_values

    weight = objective.default_crowd_weight if crowd_weight is None else float(crowd_weight)
    codes = _policy_codes(mdp, policy)
    reachable = _reachable(mdp)
    values = policy_values(mdp, codes, 1.0 + weight * mdp.crowded)
    if not np.isfinite(values[mdp.start]):
        raise PolicyError("the policy does not reach the destination from the start with "
                          "probability 1")
    q_values = _q_values(mdp, values, weight, reachable)
    optimal_values = solve(mdp, objective, weight).values
    optimal = bool(np.allclose(values[reachable], optimal_values[reachable], rtol=1e-7))
    return Plan(mdp, objective, weight, values, q_values, codes, optimal)


def _reachable(mdp: GridMDP) -> np.ndarray:
    """Boolean mask of the cells that can reach the destination; raises if the start cannot."""
    reachable = mdp.distances_to_destination() >= 0
    if not reachable[mdp.start]:
        raise UnreachableDestinationError(
            f"the destination (cell {mdp.destination}) cannot be reached from the start "
            f"(cell {mdp.start}): obstacles separate them")
    return reachable


def _value_iteration(mdp: GridMDP, weight: float, reachable: np.ndarray) -> np.ndarray:
    """Jacobi value iteration from the BFS distances until the residual bound is met."""
    values = np.where(reachable, mdp.distances_to_destination().astype(np.float64), np.inf)
    inside = reachable.copy()
    inside[mdp.destination] = False
    safe = np.where(reachable, values, 0.0)
    while True:
        backed = mdp.bellman_backup(safe, weight).min(axis=1)
        residual = np.abs(backed[inside] - safe[inside]).max(initial=0.0)
        safe[inside] = backed[inside]
        if residual < RESIDUAL_TOLERANCE * max(1.0, float(safe.max(initial=0.0))):
            break
    return np.where(reachable, safe, np.inf)


def _q_values(mdp: GridMDP, values: np.ndarray, weight: float,
              reachable: np.ndarray) -> np.ndarray:
    safe = np.where(reachable, values, 0.0)
    q_values = mdp.bellman_backup(safe, weight)
    q_values[~reachable] = np.inf
    q_values[mdp.destination] = 0.0
    return q_values


def _greedy(mdp: GridMDP, q_values: np.ndarray, reachable: np.ndarray) -> np.ndarray:
    best = q_values.min(axis=1, keepdims=True)
    tied = q_values <= best + TIE_TOLERANCE * np.maximum(1.0, np.abs(best))
    policy = np.argmax(tied, axis=1).astype(np.int8)  # first tied move in MOVES order
    policy[~reachable] = _NO_ACTION
    policy[mdp.destination] = Action.STOP
    return policy


def _policy_codes(mdp: GridMDP, policy: object) -> np.ndarray:
    array = np.asarray(policy, dtype=object)
    if array.shape not in ((mdp.grid_map.num_rows, mdp.grid_map.num_cols), (mdp.num_cells,)):
        raise PolicyError(f"the policy has shape {array.shape}; expected "
                          f"({mdp.grid_map.num_rows}, {mdp.grid_map.num_cols}) or "
                          f"({mdp.num_cells},), one action per cell")
    codes = np.full(mdp.num_cells, _NO_ACTION, dtype=np.int8)
    reachable = mdp.distances_to_destination() >= 0
    for cell, entry in enumerate(array.ravel()):
        if not reachable[cell]:
            continue
        try:
            action = Action.parse(entry) if isinstance(entry, str) else Action(int(entry))
        except (ValueError, TypeError):
            row, col = mdp.grid_map.row_col(cell)
            raise PolicyError(f"the policy's entry for cell {cell} (row {row}, column {col}) "
                              f"is {entry!r}, not an action") from None
        if action is Action.STOP and cell != mdp.destination:
            raise PolicyError(f"the policy stops in cell {cell}; only the destination "
                              f"(cell {mdp.destination}) may stop")
        codes[cell] = action
    codes[mdp.destination] = Action.STOP  # the destination's only action
    return codes
