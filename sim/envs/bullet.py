"""``navexplain/BulletNav-v0``: the grid decisions carried out by the PyBullet robot.

The same spaces and rewards as ``GridNav-v0`` (``navexplain.sim.envs.grid``), but a
move is executed by the differential-drive robot in a PyBullet DIRECT client
(``navexplain.sim.execution.Simulation``): it is commanded toward the intended neighbour,
the simulator's physical disturbances (seeded by ``reset(seed=...)``) act on it, and the
next observation is the cell its simulated pose settles in. So the outcome frequencies
are the simulator's, which ``navexplain calibrate`` fits to the MDP's.

``stop`` away from the destination is a wasted step as in ``GridNav-v0``: the robot
stays where it is and pays the step's cost. ``render_mode="rgb_array"`` returns frames
from the off-screen camera (the GIF's renderer) with the trail so far.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from navexplain.planning import Action, GridMap, TransitionModel, nominal_route, solve
from navexplain.sim.envs.grid import GridNavEnv

__all__ = ["BulletNavEnv"]


class BulletNavEnv(GridNavEnv):
    """The grid MDP's decisions executed by the simulated robot (see the module docstring).

    Args:
        map, objective, model, max_steps, render_mode: as for ``GridNavEnv``.
        frame_width: the width of rendered frames in pixels.
    """

    def __init__(self, map: str | Path | GridMap = "paper", objective: str = "shortest",
                 model: TransitionModel | None = None, max_steps: int | None = None,
                 render_mode: str | None = None, frame_width: int = 320):
        super().__init__(map, objective, model, max_steps, render_mode)
        self.frame_width = frame_width
        self._simulation = None
        self._renderer = None
        self._trail: list[tuple[float, float]] = []

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[int, dict]:
        """Start the robot at rest in the start cell (or ``options["cell"]``)."""
        from navexplain.sim.execution import Simulation

        cell, info = super().reset(seed=seed, options=options)
        self.close()
        self._simulation = Simulation(self.mdp, cell=cell)
        pose = self._simulation.robot.pose()
        self._trail = [(pose.x, pose.y)]
        return cell, info

    def _next_cell(self, action: Action) -> int:
        """Drive the robot toward ``action``'s neighbour; the cell is read from its pose."""
        if self._simulation is None:
            raise RuntimeError("call reset() before step()")
        if action is Action.STOP:
            return self._cell
        self._simulation.step(self._steps, self._cell, action, self.np_random)
        pose = self._simulation.robot.pose()
        self._trail.append((pose.x, pose.y))
        cell = self._simulation.cell()
        if cell is None:
            raise RuntimeError(f"the robot left the map at ({pose.x:.2f}, {pose.y:.2f})")
        return cell

    def render(self) -> np.ndarray | None:
        """The off-screen camera's view of the scene, the planned route and the trail."""
        if self.render_mode is None or self._simulation is None:
            return None
        if self._renderer is None:
            from navexplain.sim.render import Renderer

            plan = solve(self.mdp, self.objective)
            route = [step.cell for step in nominal_route(self.mdp, plan.policy)]
            self._renderer = Renderer(self._simulation.scene, route, width=self.frame_width)
        pose = self._simulation.robot.pose()
        frame = self._renderer.capture((pose.x, pose.y), self._trail, f"grid {self._cell}",
                                       f"step {self._steps}")
        return np.array(frame)

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self._simulation is not None:
            self._simulation.close()
        self._simulation, self._renderer = None, None
