"""``navexplain/GridNav-v0``: the navigation MDP as a Gymnasium environment (no PyBullet).

The dynamics are the planning model's, exactly: from cell ``s`` with move ``a`` the robot
reaches ``s'`` with ``P(s' | s, a)`` (0.8 to the intended neighbour, 0.05 staying put and
0.05 each other neighbour by default; blocked moves stay), and the reward is minus the
objective's step cost, ``-(1 + w * crowded(s'))``. The episode terminates when the robot
enters the destination (where the MDP's only action, ``stop``, is free and absorbing),
and is truncated after ``max_steps`` steps. ``stop`` away from the destination is a
wasted step: the robot stays and pays the step's cost, so no policy gains by it.

A policy learnt here is an array of ``Action`` codes per cell, which
``navexplain.planning.evaluate_policy`` turns into a ``Plan`` that navexplain explains.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from navexplain.planning import (
    MOVES,
    Action,
    GridMap,
    GridMDP,
    Objective,
    TransitionModel,
    load_map,
    nominal_route,
    solve,
)

__all__ = ["GridNavEnv", "make_mdp"]


def make_mdp(map: str | Path | GridMap, model: TransitionModel | None = None) -> GridMDP:
    """The MDP of ``map`` (a bundled name, a path or a ``GridMap``) under ``model``."""
    grid_map = map if isinstance(map, GridMap) else load_map(map)
    return GridMDP(grid_map, model)


class GridNavEnv(gym.Env):
    """The grid MDP: observe the cell, choose one of five actions, pay the step cost.

    Args:
        map: a bundled map's name, a map file's path, or a ``GridMap``.
        objective: ``shortest``, ``safest`` or ``balanced``; sets the crowd weight ``w``.
        model: the transition model (default: the paper's 0.8 model).
        max_steps: steps before truncation (default: 4 x the number of free cells).
        render_mode: None or ``"rgb_array"`` (the map, route and robot as a picture).

    Spaces:
        observation: ``Discrete(num_cells)``, the robot's cell id (row-major, as the
            explanations' "grid N").
        action: ``Discrete(5)``, ``Action`` codes 0 north, 1 south, 2 east, 3 west, 4 stop.
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, map: str | Path | GridMap = "paper", objective: str = "shortest",
                 model: TransitionModel | None = None, max_steps: int | None = None,
                 render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.mdp = make_mdp(map, model)
        self.objective = Objective.parse(objective) if isinstance(objective, str) else objective
        self.crowd_weight = self.objective.default_crowd_weight
        self.max_steps = 4 * len(self.mdp.states) if max_steps is None else int(max_steps)
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(self.mdp.num_cells)
        self.action_space = spaces.Discrete(len(Action))
        # Per cell and move: the outcome cells and their probabilities (the MDP's own table).
        targets = self.mdp.slip_targets()
        self._next_cells = np.stack([cells for cells, _ in targets], axis=-1)  # (cells, 4, k)
        self._probabilities = np.array([probability for _, probability in targets])
        self._cell = self.mdp.start
        self._steps = 0
        self._route: tuple[int, ...] | None = None

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[int, dict]:
        """Start at the map's start (or at ``options["cell"]``); ``seed`` seeds the slips."""
        super().reset(seed=seed)
        cell = self.mdp.start if not options or "cell" not in options else int(options["cell"])
        if not self.mdp.grid_map.contains(cell) or cell not in set(self.mdp.states.tolist()):
            raise ValueError(f"options['cell'] = {cell} is not a free cell of the map")
        self._cell, self._steps = cell, 0
        return self._cell, self._info()

    def _info(self) -> dict:
        return {"steps": self._steps, "crowded": bool(self.mdp.crowded[self._cell])}

    def _next_cell(self, action: Action) -> int:
        """Sample where ``action`` takes the robot from its cell (the MDP's distribution)."""
        if action is Action.STOP:
            return self._cell
        outcomes = self._next_cells[self._cell, MOVES.index(action)]
        return int(outcomes[self.np_random.choice(len(outcomes), p=self._probabilities)])

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        """One decision: returns ``(cell, reward, terminated, truncated, info)``."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an int in 0..4, got {action!r}")
        chosen = Action(int(action))
        next_cell = self._next_cell(chosen)
        reward = -(1.0 + self.crowd_weight * float(self.mdp.crowded[next_cell]))
        self._cell, self._steps = next_cell, self._steps + 1
        terminated = self.mdp.is_terminal(next_cell)
        truncated = not terminated and self._steps >= self.max_steps
        return self._cell, reward, terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        """The map with its cell ids, the optimal nominal route and the robot (RGB array)."""
        if self.render_mode is None:
            return None
        from navexplain.sim.picture import map_picture

        if self._route is None:
            plan = solve(self.mdp, self.objective)
            self._route = tuple(step.cell for step in nominal_route(self.mdp, plan.policy))
        return np.asarray(map_picture(self.mdp.grid_map, 48, route=self._route,
                                      robot=self._cell))
