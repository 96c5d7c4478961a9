"""navexplain: personalized explanations of a robot's path plan, executed in PyBullet.

Subpackages: ``navexplain.planning`` (maps, the MDP, exact planning), ``navexplain.explanation``
(preferences, Algorithm 1, questions, the dialogue), ``navexplain.sim`` (the PyBullet
simulator; ``navexplain.sim.cli`` is the command line) and ``navexplain.assets`` (data).
"""

__version__ = "0.2.0"
