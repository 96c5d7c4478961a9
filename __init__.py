"""navexplain: personalized explanations of a robot's path plan, executed in PyBullet.

The Python API in four calls (every choice takes a string or its enum)::

    import navexplain as nx
    plan = nx.plan("paper", objective="safest")      # a map name, a path or a GridMap
    print(nx.explain(plan, corpus="landmark"))        # the numbered sentences
    print(nx.ask(plan, "Why does the robot move west rather than take a different action "
                       "in grid 12?"))
    run = nx.execute(plan, seed=3)                    # PyBullet; run.frames() -> RGB arrays
    run.save_gif("run.gif")

The objective is given once, to ``plan``; ``explain``, ``ask`` and ``execute`` take the
other preference elements (locality, specificity, corpus), or a whole ``Preference``
whose objective must be the plan's.

Subpackages: ``navexplain.planning`` (maps, the MDP, exact planning; NumPy only),
``navexplain.explanation`` (preferences, Algorithm 1, questions, narration;
``navexplain.explanation.dialogue`` is the paper's feedback loop), ``navexplain.sim`` (the
PyBullet simulator; ``navexplain.sim.cli`` is the command line, ``navexplain.sim.envs``
the Gymnasium environments) and ``navexplain.assets`` (bundled data). Importing
``navexplain`` imports none of them: each loads when first used, so
``import navexplain.planning`` stays free of PyBullet.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.2.0"

if TYPE_CHECKING:  # pragma: no cover - for type checkers and readers only
    from pathlib import Path

    import numpy as np
    from navexplain.explanation import Answer, Explanation, Preference
    from navexplain.planning import GridMap, Plan, TransitionModel
    from navexplain.sim.execution import ExecutionResult

__all__ = ["Run", "__version__", "ask", "execute", "explain", "load_map", "plan"]

#: Names re-exported from the subpackages, loaded on first access.
_LAZY = {
    "load_map": "navexplain.planning",
    "GridMap": "navexplain.planning",
    "GridMDP": "navexplain.planning",
    "Objective": "navexplain.planning",
    "Plan": "navexplain.planning",
    "TransitionModel": "navexplain.planning",
    "Preference": "navexplain.explanation",
    "Explanation": "navexplain.explanation",
    "Answer": "navexplain.explanation",
    "Session": "navexplain.explanation.dialogue",
}


def __getattr__(name: str) -> object:
    """Load a re-exported name (``nx.Preference``, ``nx.load_map``, ...) on first use."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'navexplain' has no attribute {name!r}")


def plan(map: str | Path | GridMap, objective: str = "shortest", *,
         model: TransitionModel | None = None, crowd_weight: float | None = None) -> Plan:
    """The optimal plan on ``map`` for ``objective`` (``shortest``, ``safest``, ``balanced``).

    Args:
        map: a bundled map's name (``"paper"``), a map file's path, or a ``GridMap``.
        objective: what the plan minimises, as a string or an ``Objective``.
        model: the transition model (default: 0.8 to the intended cell, 0.05 each other).
        crowd_weight: the weight of a crowded entry (default: the objective's).

    Raises:
        MapError, UnknownMapError: for a map that cannot be read.
        UnreachableDestinationError: when the start cannot reach the destination.

    Example:
        >>> import navexplain as nx
        >>> [step.cell for step in nx.plan("paper", "safest").route]
        [20, 21, 22, 17, 12, 11, 6, 1, 2, 3, 4]
    """
    from navexplain.planning import GridMap, GridMDP, load_map, solve

    grid_map = map if isinstance(map, GridMap) else load_map(map)
    return solve(GridMDP(grid_map, model), objective, crowd_weight)


def _preference(plan: Plan, preference: Preference | None, elements: dict) -> Preference:
    """The preference for ``plan``: ``preference`` or the given elements, the plan's objective.

    Raises:
        PreferenceError: when ``preference``'s objective is not the plan's (the objective is
            given once, to ``plan``), when both a preference and elements are given, or for
            an element that is not valid on the plan's map.
    """
    from navexplain.explanation import Preference, PreferenceError

    given = {name: value for name, value in elements.items() if value is not None}
    if preference is None:
        return Preference.parse(plan.objective, grid_map=plan.mdp.grid_map, **given)
    if given:
        raise PreferenceError(f"give either a preference or its elements, not both "
                              f"(got a preference and {', '.join(given)})")
    if preference.objective is not plan.objective:
        raise PreferenceError(f"the preference's objective is {preference.objective.value}, "
                              f"but the plan was made for {plan.objective.value}; plan again "
                              f"with nx.plan(map, {preference.objective.value!r})")
    return preference


def explain(plan: Plan, *, locality: str | None = None, specificity: str | None = None,
            corpus: str | None = None, coverage: str = "nominal",
            preference: Preference | None = None) -> Explanation:
    """Algorithm 1: the explanation of ``plan`` worded for the given preference elements.

    ``str()`` of the result is its numbered sentences.

    Example:
        >>> import navexplain as nx
        >>> print(nx.explain(nx.plan("paper", "safest"), specificity="critical",
        ...                  corpus="landmark"))
        1. The robot moves along the corridor in the start.
        2. The robot moves along the corridor in the landmark.
        3. The robot stops in the destination.
    """
    from navexplain.explanation import Coverage
    from navexplain.explanation import explain as explain_plan

    chosen = _preference(plan, preference, {"locality": locality, "specificity": specificity,
                                            "corpus": corpus})
    return explain_plan(plan, chosen, Coverage(coverage))


def ask(plan: Plan, question: str, *, locality: str | None = None,
        specificity: str | None = None, corpus: str | None = None,
        preference: Preference | None = None) -> Answer:
    """The answer to one question about ``plan``; ``str()`` of it is its text.

    Raises:
        QuestionError: for a question it cannot read; the message says what it understood.
    """
    from navexplain.explanation import answer

    chosen = _preference(plan, preference, {"locality": locality, "specificity": specificity,
                                            "corpus": corpus})
    return answer(question, plan, chosen)


class Run:
    """An executed plan: the trace, the narration and the frames, in memory.

    Attributes:
        result: the simulator's ``ExecutionResult`` (steps, narration, timing).
    """

    def __init__(self, result: ExecutionResult):
        self.result = result

    def __str__(self) -> str:
        return "\n".join(sentence for sentence in self.result.narration if sentence)

    @property
    def steps(self) -> tuple:
        """Every executed step (``TraceStep``: cell, action, outcome cell, slip, pose)."""
        return self.result.steps

    @property
    def reached_destination(self) -> bool:
        """Whether the robot stopped at the destination."""
        return self.result.reached_destination

    def frames(self) -> list[np.ndarray]:
        """The captioned frames: ``(height, width, 3)`` uint8 RGB arrays, none without frames."""
        return list(self.result.frames)

    def save_gif(self, path: str | Path) -> Path:
        """Write the frames to ``path`` as an animated GIF (atomically); returns the path."""
        from pathlib import Path

        from navexplain.sim.gif import write_gif

        if not self.result.frames:
            raise ValueError("this run has no frames; execute it with frames=True")
        write_gif(path, self.result.frames)
        return Path(path)


def execute(plan: Plan, seed: int = 0, *, frames: bool = True, locality: str | None = None,
            specificity: str | None = None, corpus: str | None = None,
            preference: Preference | None = None) -> Run:
    """Execute ``plan`` in PyBullet (DIRECT mode, no display) and narrate it; writes nothing.

    Args:
        plan: the finalized plan.
        seed: the seed of the physical disturbances; the same seed gives the same run.
        frames: render the captioned frames (off-screen camera) into memory.
        locality: the narration's locality (default: global).
        specificity: the narration's specificity (default: all).
        corpus: the narration's corpus (default: concrete).
        preference: a whole preference instead of the three elements; its objective must
            be the plan's.
    """
    from navexplain.sim.execution import execute_plan

    chosen = _preference(plan, preference, {"locality": locality, "specificity": specificity,
                                            "corpus": corpus})
    return Run(execute_plan(plan, chosen, None, seed, gif=frames))


def __dir__() -> list[str]:
    return sorted({*__all__, *_LAZY})
