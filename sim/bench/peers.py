"""Peers for the planning benchmark: Storm (``stormpy``) and ``pymdptoolbox``.

Benchmark-only extras (``pip install 'navexplain[bench]'``); never imported by the
library or the tests. Each peer gets the same MDP as ``solve``: the states are the cells
that can reach the destination, four moves each with their merged successor
distribution and expected step cost ``sum_s' P(s'|s,a) (1 + w crowded(s'))``, and the
destination absorbing and free.

Each peer runs in a process of its own (``python -m navexplain.sim.bench.peers PEER
MODEL OUT``, the model handed over as a ``.npz`` file), so that its peak resident memory
(the child's ``ru_maxrss``, interpreter and imports included) is its own, not a
high-water mark that an earlier run already set.

- Storm: the model is written in Storm's explicit DRN format and parsed
  (``build_model_from_drn``), then ``Rmin=? [F "target"]`` is checked with value
  iteration to a relative precision of 1e-10, so that its value at the start can be
  compared with ours to 1e-9 relative. Build and solve are timed apart.
- pymdptoolbox: one ``scipy.sparse`` matrix per move, ``ValueIteration`` with discount
  1 (it maximises rewards, so the reward is minus the cost). Its constructor checks the
  input, which is quadratic in the number of states for sparse input: that time is
  included, and the sizes are capped (``MDPTOOLBOX_MAX_SIZE``).

Every peer's chosen moves are checked against our Q-values: a move counts as optimal
when its Q-value is within ten times the peer's precision of our optimal value (exact
ties allowed), and its value at the start against ours (``VALUE_AGREEMENT``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from navexplain.planning import GridMDP, Plan
from navexplain.sim.bench import BenchOptions, Row

__all__ = ["MDPTOOLBOX_MAX_SIZE", "VALUE_AGREEMENT", "availability", "compare"]

#: Largest N pymdptoolbox runs on: its input check is quadratic in the states.
MDPTOOLBOX_MAX_SIZE = 50
#: A peer's value at the start agrees with ours when within this, relative.
VALUE_AGREEMENT = 1e-9
#: Per peer: its module, and the precision it is asked for (relative for Storm; the
#: span of one sweep's change for pymdptoolbox, which has no finer criterion).
_PEERS = {"stormpy": ("stormpy", 1e-10), "pymdptoolbox": ("mdptoolbox", 1e-6)}


def _installed(module: str) -> bool:
    """Whether ``module`` can be imported."""
    return importlib.util.find_spec(module) is not None


def availability() -> Iterator[Row]:
    """One row per peer that is not installed (the run goes on without it)."""
    for package, (module, _) in _PEERS.items():
        if not _installed(module):
            yield Row(package, "-", None, note=f"not installed (pip install {package}); "
                                               "skipped")


class _Model(NamedTuple):
    """The reachable part of the MDP as arrays, as a peer's process receives it.

    Attributes:
        targets: ``(states, 4, outcomes)`` target state of each outcome of each move.
        probabilities: ``(outcomes,)`` the outcomes' probabilities.
        costs: ``(states, 4)`` expected step cost of each move.
        destination, start: state indices.
    """

    targets: np.ndarray
    probabilities: np.ndarray
    costs: np.ndarray
    destination: int
    start: int


def _model(plan: Plan) -> tuple[_Model, np.ndarray]:
    """The peers' model of ``plan``'s MDP, and the cell of each state."""
    mdp: GridMDP = plan.mdp
    cells = np.flatnonzero(np.isfinite(plan.values))
    index = np.full(mdp.num_cells, -1, dtype=np.int64)
    index[cells] = np.arange(cells.size)
    entry_cost = 1.0 + plan.crowd_weight * mdp.crowded
    outcomes = mdp.slip_targets()
    model = _Model(np.stack([index[targets[cells]] for targets, _ in outcomes], 2),
                   np.array([probability for _, probability in outcomes]),
                   sum(probability * entry_cost[targets[cells]]
                       for targets, probability in outcomes),
                   int(index[mdp.destination]), int(index[mdp.start]))
    return model, cells


def _distribution(model: _Model, state: int, move: int) -> list[tuple[int, float]]:
    """The merged successor distribution of ``move`` in ``state``, sorted by target."""
    merged: dict[int, float] = {}
    for target, probability in zip(model.targets[state, move], model.probabilities,
                                   strict=True):
        merged[int(target)] = merged.get(int(target), 0.0) + float(probability)
    return sorted(merged.items())


def _check(plan: Plan, cells: np.ndarray, model: _Model, moves: np.ndarray,
           precision: float) -> str:
    """Whether the peer's moves (per state) are optimal by our Q-values, in words."""
    acting = np.arange(cells.size) != model.destination
    chosen = plan.q_values[cells[acting], moves[acting]]
    best = plan.values[cells[acting]]
    excess = (chosen - best) / np.maximum(1.0, best)
    worse = int((excess > 10 * precision).sum())
    if worse == 0:
        return "optimal moves in every state"
    return f"{worse} states take a worse move (up to {excess.max():.1e} relative)"


def _storm(model: _Model, precision: float) -> tuple[float, float, np.ndarray, float]:
    """Build and solve with Storm; ``(build s, solve s, moves, V(start))``."""
    import stormpy

    started = time.perf_counter()
    states = model.costs.shape[0]
    handle, path = tempfile.mkstemp(suffix=".drn")
    try:
        with os.fdopen(handle, "w") as drn:
            drn.write(f"@type: MDP\n@parameters\n\n@reward_models\ncost\n@nr_states\n"
                      f"{states}\n@nr_choices\n{4 * states - 3}\n@model\n")
            for state in range(states):
                labels = (" init" if state == model.start else "") + (
                    " target" if state == model.destination else "")
                drn.write(f"state {state}{labels}\n")
                if state == model.destination:
                    drn.write(f"\taction 0 [0]\n\t\t{state} : 1\n")
                    continue
                for move in range(4):
                    drn.write(f"\taction {move} [{float(model.costs[state, move])!r}]\n")
                    drn.writelines(f"\t\t{target} : {probability!r}\n"
                                   for target, probability in _distribution(model, state, move))
        storm_model = stormpy.build_model_from_drn(path)
    finally:
        os.unlink(path)
    built = time.perf_counter()
    environment = stormpy.Environment()
    min_max = environment.solver().min_max()
    min_max.method = stormpy.environments.MinMaxMethod.VALUE_ITERATION
    min_max.precision = stormpy.Rational(f"1/{round(1 / precision)}")
    formula = stormpy.parse_properties('Rmin=? [F "target"]')[0]
    result = stormpy.model_checking(storm_model, formula, extract_scheduler=True,
                                    environment=environment)
    solved = time.perf_counter()
    scheduler = result.get_scheduler()
    moves = np.array([scheduler.get_choice(state).get_deterministic_choice()
                      for state in range(states)], dtype=np.int64)
    return built - started, solved - built, moves, float(result.get_value(model.start))


def _mdptoolbox(model: _Model, precision: float) -> tuple[float, float, np.ndarray, float]:
    """Build and solve with pymdptoolbox; ``(build and check s, solve s, moves, V(start))``."""
    import mdptoolbox.mdp
    import scipy.sparse

    started = time.perf_counter()
    states = model.costs.shape[0]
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
                                               epsilon=precision, max_iter=10**7)
        built = time.perf_counter()
        solver.run()
    solved = time.perf_counter()
    moves = np.asarray(solver.policy, dtype=np.int64)
    return built - started, solved - built, moves, float(-solver.V[model.start])


_RUNNERS = {"stormpy": _storm, "pymdptoolbox": _mdptoolbox}


def _run_in_own_process(package: str, model: _Model) -> dict:
    """Run one peer on ``model`` in a fresh process; its result, or ``{"error": ...}``.

    The result: ``build``, ``solve`` (seconds), ``value`` (at the start), ``peak_mib``
    (the process's peak resident memory) and ``moves`` (per state).
    """
    with tempfile.TemporaryDirectory(prefix="navexplain-peer-") as folder:
        model_path, moves_path = os.path.join(folder, "model.npz"), os.path.join(
            folder, "moves.npy")
        np.savez(model_path, **model._asdict())
        finished = subprocess.run(
            [sys.executable, "-m", "navexplain.sim.bench.peers", package, model_path,
             moves_path], capture_output=True, text=True, check=False)
        if finished.returncode != 0:
            lines = finished.stderr.strip().splitlines() or ["no message"]
            return {"error": f"exit {finished.returncode}: {lines[-1]}"}
        result = json.loads(finished.stdout)
        result["moves"] = np.load(moves_path)
        return result


def compare(plan: Plan, our_seconds: float, options: BenchOptions, kind: str,
            goal: float | None = None) -> Iterator[Row]:
    """Rows of every installed peer on ``plan``'s MDP (or why it was skipped).

    ``kind``: the map kind, for the row's case; ``goal``: the speed-up over the peer's
    solve that ours should reach, if any.
    """
    from navexplain.sim.bench import verdict

    size = plan.mdp.grid_map.num_rows
    label = f"{size}x{size}"
    objective = plan.objective.value
    for package, (module, precision) in _PEERS.items():
        cap = options.peer_max_size if package == "stormpy" else min(
            options.peer_max_size, MDPTOOLBOX_MAX_SIZE)
        if not _installed(module):
            continue
        case = f"{package} {kind} {objective}"
        if size > cap:
            yield Row(case, label, None,
                      note=f"skipped: N > {cap}" + (" (quadratic input check)"
                                                    if package == "pymdptoolbox" else
                                                    " (raise with --peer-max-size)"))
            continue
        model, cells = _model(plan)
        result = _run_in_own_process(package, model)
        if "error" in result:
            yield Row(case, label, None, note=f"failed: {result['error']}")
            continue
        ours = float(plan.values[plan.mdp.start])
        difference = abs(result["value"] - ours) / max(1.0, abs(ours))
        ratio = result["solve"] / our_seconds
        speed = (f"ours {ratio:.1f}x faster" if ratio >= 1 else
                 f"ours {1 / ratio:.1f}x slower")
        if goal is not None:
            speed += f" (>= {goal:g}x: {verdict(ratio >= goal)})"
        agrees = "agrees" if difference <= VALUE_AGREEMENT else "DISAGREES"
        yield Row(case, label, result["solve"], result["peak_mib"], speed,
                  f"solve only; build {result['build']:.2f} s; own process; "
                  f"V(start) {result['value']:.12g} {agrees} with ours to "
                  f"{difference:.1e} relative (<= {VALUE_AGREEMENT:g}); "
                  f"{_check(plan, cells, model, result['moves'], precision)}")


def main(arguments: list[str]) -> int:
    """``PEER MODEL.npz MOVES.npy``: solve, save the moves, print the result as JSON."""
    package, model_path, moves_path = arguments
    with np.load(model_path) as data:
        model = _Model(data["targets"], data["probabilities"], data["costs"],
                       int(data["destination"]), int(data["start"]))
    build, solve_seconds, moves, value = _RUNNERS[package](model, _PEERS[package][1])
    np.save(moves_path, moves)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
    print(json.dumps({"build": build, "solve": solve_seconds, "value": value,
                      "peak_mib": peak}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
