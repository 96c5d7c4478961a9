"""The Gymnasium environments: Gymnasium's own checker, the MDP's dynamics, the example."""

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import navexplain.sim.envs  # noqa: F401  (registers the environments)
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from navexplain.planning import Action, GridMDP, load_map
from navexplain.sim.calibration import chi_square_statistic, chi_square_survival

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "qlearning.py"


@pytest.mark.parametrize("env_id", ["navexplain/GridNav-v0", "navexplain/BulletNav-v0"])
def test_gymnasium_env_checker_passes(env_id):
    env = gym.make(env_id, map="paper", render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_module_prefix_form_registers_without_an_import():
    code = ("import gymnasium as gym; env = gym.make('navexplain.sim.envs:navexplain/GridNav-v0');"
            "print(env.reset(seed=0)[0])")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == str(load_map("paper").start)


def test_grid_env_outcomes_follow_the_transition_model():
    """From grid 12 moving east: 0.8 to 13, 0.05 each to 12 (stay), 7, 17 and 11."""
    env = gym.make("navexplain/GridNav-v0", map="paper").unwrapped
    expected = GridMDP(load_map("paper")).successor_distribution(12, Action.EAST)
    cells = sorted(expected)
    counts = dict.fromkeys(cells, 0)
    env.reset(seed=5)
    trials = 4000
    for _ in range(trials):
        env.reset(options={"cell": 12})
        cell, *_ = env.step(int(Action.EAST))
        counts[cell] += 1
    statistic = chi_square_statistic([counts[c] for c in cells],
                                     [trials * expected[c] for c in cells])
    assert chi_square_survival(statistic, len(cells) - 1) > 0.001, counts


def test_grid_env_rewards_are_minus_the_step_cost():
    env = gym.make("navexplain/GridNav-v0", map="paper", objective="safest").unwrapped
    mdp = env.mdp
    env.reset(seed=1)
    for _ in range(200):
        before = env._cell
        cell, reward, terminated, truncated, _ = env.step(int(env.action_space.sample()))
        assert reward == -(1.0 + 100.0 * mdp.crowded[cell])
        assert terminated == (cell == mdp.destination)
        if terminated or truncated:
            env.reset()
        elif before == cell:
            continue


def test_same_seed_same_episode_in_the_simulator():
    def episode(seed):
        env = gym.make("navexplain/BulletNav-v0", map="paper")
        cells = [env.reset(seed=seed)[0]]
        for action in (Action.EAST, Action.EAST, Action.NORTH, Action.NORTH):
            cells.append(env.step(int(action))[0])
        env.close()
        return cells

    assert episode(4) == episode(4)


def test_bullet_env_frames_come_from_the_camera():
    env = gym.make("navexplain/BulletNav-v0", map="paper", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    env.step(int(Action.EAST))
    second = env.render()
    env.close()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape == second.shape and not np.array_equal(first, second)


def test_q_learning_example_learns_and_explains_honestly(tmp_path):
    result = subprocess.run([sys.executable, str(EXAMPLE), "paper", "--seed", "0"],
                            capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[1] == "Optimal: shortest plan on paper: 20E 21E 22N 17N 12E 13N 8E 9N 4stop"
    assert any(line.startswith("1. The robot moves east from grid 20 to grid ") for line in lines)
    verdict = next(line for line in lines if line.startswith("The learned policy"))
    if "is optimal" not in verdict:
        # "... takes X expected steps from the start, D more than the optimal 10.613."
        words = verdict.split()
        taken, more = float(words[4]), float(words[10])
        assert words[-1] == "10.613." and more == pytest.approx(taken - 10.613, abs=2e-3)
        assert more > 0
