"""Gymnasium environments of the navigation MDP (``pip install 'navexplain[gym]'``).

* ``navexplain/GridNav-v0``: the grid MDP itself (``GridNavEnv``), no PyBullet;
* ``navexplain/BulletNav-v0``: the same decisions carried out by the PyBullet robot
  (``BulletNavEnv``), the next cell read from its simulated pose.

Both observe the robot's cell (``Discrete(num_cells)``), take ``Discrete(5)`` actions
(``Action`` codes: 0 north, 1 south, 2 east, 3 west, 4 stop), and reward minus the
objective's step cost ``R1 + w * R2``. Importing this module registers them::

    import gymnasium as gym
    import navexplain.sim.envs  # noqa: F401  (registers navexplain/GridNav-v0, BulletNav-v0)
    env = gym.make("navexplain/GridNav-v0", map="paper", objective="safest")

or, without the import, ``gym.make("navexplain.sim.envs:navexplain/GridNav-v0")``. The
package also declares Gymnasium's ``gymnasium.envs`` entry point, which Gymnasium before
1.0 loads by itself (1.0 dropped entry-point plugins in favour of the forms above).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry
from navexplain.sim.envs.grid import GridNavEnv

__all__ = ["GridNavEnv", "register_envs"]


def register_envs() -> None:
    """Register ``navexplain/GridNav-v0`` and ``navexplain/BulletNav-v0`` (idempotent)."""
    for name, entry_point in (("GridNav-v0", "navexplain.sim.envs.grid:GridNavEnv"),
                              ("BulletNav-v0", "navexplain.sim.envs.bullet:BulletNavEnv")):
        env_id = f"navexplain/{name}"
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)


register_envs()
