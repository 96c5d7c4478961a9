"""Peers for the planning benchmark: Storm (``stormpy``) and ``pymdptoolbox``.

Benchmark-only extras (``pip install 'navexplain[bench]'``); never imported by the
library or the tests. Each peer gets the same MDP as ``solve``: the states are the cells
that can reach the destination, four moves each with their merged successor
distribution and expected step cost ``sum_s' P(s'|s,a) (1 + w crowded(s'))``, and the
destination absorbing and free.

- Storm: the model is written in Storm's explicit DRN format and parsed
  (``build_model_from_drn``), then ``Rmin=? [F "target"]`` is checked with value
  iteration (Storm's default precision, 1e-6 relative). Build and solve are timed apart.
- pymdptoolbox: one ``scipy.sparse`` matrix per move, ``ValueIteration`` with discount
  1 (it maximises rewards, so the reward is minus the cost). Its constructor checks the
  input, which is quadratic in the number of states for sparse input: that time is
  included, and the sizes are capped (``MDPTOOLBOX_MAX_SIZE``).

Every peer's chosen moves are checked against our Q-values: a move counts as optimal
when its Q-value is within the peer's precision of our optimal value (exact ties allowed).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import resource
import tempfile
import time
import warnings
from collections.abc import Iterator

import numpy as np
from navexplain.planning import GridMDP, Plan
from navexplain.sim.bench import BenchOptions, Row

__all__ = ["MDPTOOLBOX_MAX_SIZE", "availability", "compare"]

#: Largest N pymdptoolbox runs on: its input check is quadratic in the states.
MDPTOOLBOX_MAX_SIZE = 50
_PEER_PRECISION = 1e-6
_INSTALL = {"stormpy": "stormpy", "mdptoolbox": "pymdptoolbox"}


def _installed(module: str) -> bool:
    """Whether ``module`` can be imported."""
    return importlib.util.find_spec(module) is not None


def availability() -> Iterator[Row]:
    """One row per peer that is not installed (the run goes on without it)."""
    for module, package in _INSTALL.items():
        if not _installed(module):
            yield Row(package, "-", None, note=f"not installed (pip install {package}); "
                                               "skipped")


class _Model:
    """The reachable part of the MDP as arrays: per state and move, targets and costs."""

    def __init__(self, plan: Plan) -> None:
        mdp: GridMDP = plan.mdp
        self.cells = np.flatnonzero(np.isfinite(plan.values))
        self.index = np.full(mdp.num_cells, -1, dtype=np.int64)
        self.index[self.cells] = np.arange(self.cells.size)
        self.destination = int(self.index[mdp.destination])
        entry_cost = 1.0 + plan.crowd_weight * mdp.crowded
        outcomes = mdp.slip_targets()
        #: (states, 4, outcomes) target state indices and (outcomes,) probabilities.
        self.targets = np.stack([self.index[cells[self.cells]] for cells, _ in outcomes], 2)
        self.probabilities = np.array([probability for _, probability in outcomes])
        self.costs = sum(probability * entry_cost[cells[self.cells]]
                         for cells, probability in outcomes)

    def distribution(self, state: int, move: int) -> list[tuple[int, float]]:
        """The merged successor distribution of ``move`` in ``state``, sorted by target."""
        merged: dict[int, float] = {}
        for target, probability in zip(self.targets[state, move], self.probabilities,
                                       strict=True):
            merged[int(target)] = merged.get(int(target), 0.0) + float(probability)
        return sorted(merged.items())


def _check(plan: Plan, model: _Model, moves: np.ndarray) -> str:
    """Whether the peer's moves (per state) are optimal by our Q-values, in words."""
    acting = np.arange(model.cells.size) != model.destination
    cells = model.cells[acting]
    chosen = plan.q_values[cells, moves[acting]]
    best = plan.values[cells]
    excess = (chosen - best) / np.maximum(1.0, best)
    worse = int((excess > 10 * _PEER_PRECISION).sum())
    if worse == 0:
        return "optimal moves in every state"
    return f"{worse} states take a worse move (up to {excess.max():.1e} relative)"


def _rss_mib() -> float:
    """This process's peak resident memory so far, in MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _storm(plan: Plan, model: _Model) -> tuple[float, float, np.ndarray, float]:
    """Build and solve with Storm; ``(build s, solve s, moves, V(start))``."""
    import stormpy

    started = time.perf_counter()
    handle, path = tempfile.mkstemp(suffix=".drn")
    try:
        with os.fdopen(handle, "w") as drn:
            drn.write(f"@type: MDP\n@parameters\n\n@reward_models\ncost\n@nr_states\n"
                      f"{model.cells.size}\n@nr_choices\n{4 * model.cells.size - 3}\n@model\n")
            start = int(model.index[plan.mdp.start])
            for state in range(model.cells.size):
                labels = (" init" if state == start else "") + (
                    " target" if state == model.destination else "")
                drn.write(f"state {state}{labels}\n")
                if state == model.destination:
                    drn.write(f"\taction 0 [0]\n\t\t{state} : 1\n")
                    continue
                for move in range(4):
                    drn.write(f"\taction {move} [{float(model.costs[state, move])!r}]\n")
                    drn.writelines(f"\t\t{target} : {probability!r}\n"
                                   for target, probability in model.distribution(state, move))
        storm_model = stormpy.build_model_from_drn(path)
    finally:
        os.unlink(path)
    built = time.perf_counter()
    environment = stormpy.Environment()
    environment.solver().min_max().method = stormpy.environments.MinMaxMethod.VALUE_ITERATION
    formula = stormpy.parse_properties('Rmin=? [F "target"]')[0]
    result = stormpy.model_checking(storm_model, formula, extract_scheduler=True,
                                    environment=environment)
    solved = time.perf_counter()
    scheduler = result.get_scheduler()
    moves = np.array([scheduler.get_choice(state).get_deterministic_choice()
                      for state in range(model.cells.size)], dtype=np.int64)
    value = float(result.get_value(int(model.index[plan.mdp.start])))
    return built - started, solved - built, moves, value


def _mdptoolbox(plan: Plan, model: _Model) -> tuple[float, float, np.ndarray, float]:
    """Build and solve with pymdptoolbox; ``(build and check s, solve s, moves, V(start))``."""
    import mdptoolbox.mdp
    import scipy.sparse

    started = time.perf_counter()
    states = model.cells.size
    rows = np.repeat(np.arange(states), model.probabilities.size)
    transitions = []
    for move in range(4):
        targets = model.targets[:, move, :].ravel()
        weights = np.tile(model.probabilities, states)
        matrix = scipy.sparse.csr_matrix((weights, (rows, targets)), shape=(states, states))
        matrix = matrix.tolil()
        matrix[model.destination] = 0.0
        matrix[model.destination, model.destination] = 1.0
        transitions.append(matrix.tocsr())
    rewards = -model.costs.copy()
    rewards[model.destination] = 0.0
    # It prints a warning about discount 1 on stdout and warns that its own input check
    # is inefficient: keep the table clean.
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.sparse.SparseEfficiencyWarning)
        solver = mdptoolbox.mdp.ValueIteration(transitions, rewards, 1.0,
                                               epsilon=_PEER_PRECISION, max_iter=10**7)
        built = time.perf_counter()
        solver.run()
    solved = time.perf_counter()
    moves = np.asarray(solver.policy, dtype=np.int64)
    return built - started, solved - built, moves, float(-solver.V[model.index[plan.mdp.start]])


def compare(plan: Plan, our_seconds: float, options: BenchOptions) -> Iterator[Row]:
    """Rows of every installed peer on ``plan``'s MDP (or why it was skipped)."""
    size = plan.mdp.grid_map.num_rows
    label = f"{size}x{size}"
    objective = plan.objective.value
    for module, package, run, cap in (("stormpy", "stormpy", _storm, options.peer_max_size),
                                      ("mdptoolbox", "pymdptoolbox", _mdptoolbox,
                                       min(options.peer_max_size, MDPTOOLBOX_MAX_SIZE))):
        if not _installed(module):
            continue
        if size > cap:
            yield Row(f"{package} {objective}", label, None,
                      note=f"skipped: N > {cap}" + (" (quadratic input check)"
                                                    if module == "mdptoolbox" else
                                                    " (raise with --peer-max-size)"))
            continue
        before = _rss_mib()
        model = _Model(plan)
        build, solve_seconds, moves, value = run(plan, model)
        growth = _rss_mib() - before
        ours = float(plan.values[plan.mdp.start])
        ratio = solve_seconds / our_seconds
        yield Row(f"{package} {objective}", label, solve_seconds, None,
                  f"ours {ratio:.1f}x faster" if ratio >= 1 else f"ours {1 / ratio:.1f}x slower",
                  f"solve only; build {build:.2f} s; RSS high-water +{growth:.0f} MiB; "
                  f"V(start) {value:.6g} (ours {ours:.6g}); {_check(plan, model, moves)}")
