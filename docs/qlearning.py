"""Train tabular Q-learning on ``navexplain/GridNav-v0``, then explain the learned policy.

    pip install 'navexplain[gym]'
    python docs/qlearning.py [MAP] [--episodes N] [--seed S]

The agent learns on the grid MDP alone (no model given to it); navexplain then evaluates
the learned greedy policy exactly (``evaluate_policy``), explains its nominal route in the
paper's sentences, and compares it with the optimal plan state by state: where the
learned action differs, by how many expected steps (and crowded entries) it is worse.
The tests run this file (``tests/sim/test_envs.py``); it takes about a second.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import navexplain as nx
import navexplain.sim.envs
import numpy as np
from navexplain.planning import Action, evaluate_policy, policy_values


def q_learning(env: gym.Env, episodes: int, seed: int, alpha: float = 0.2,
               gamma: float = 1.0, epsilon: float = 0.2) -> np.ndarray:
    """Tabular Q-learning with epsilon-greedy exploration; returns Q (cells x 5).

    Q(s, a) <- Q(s, a) + alpha * (r + gamma * max_a' Q(s', a') - Q(s, a)), with
    Q(s', .) = 0 once the episode terminates at the destination. Undiscounted (gamma = 1),
    as the paper's stochastic-shortest-path objectives are.
    """
    rng = np.random.default_rng(seed)
    q = np.zeros((env.observation_space.n, env.action_space.n))
    for episode in range(episodes):
        cell, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            explore = rng.random() < epsilon
            action = int(rng.integers(4)) if explore else int(np.argmax(q[cell, :4]))
            next_cell, reward, terminated, truncated, _ = env.step(action)
            target = reward + (0.0 if terminated else gamma * q[next_cell, :4].max())
            q[cell, action] += alpha * (target - q[cell, action])
            cell, done = next_cell, terminated or truncated
    return q


def worse_choices(learned: nx.Plan, optimal: nx.Plan) -> list[tuple[float, int, bool]]:
    """Where the learned action is not optimal: ``(extra cost, cell, on the route)``.

    The route's cells come first, then the costliest off-route ones.

    A choice's extra cost is ``Q*(s, learned action) - V*(s)``: how much more the rest of
    the way costs, on average, when the robot takes the learned action there once and then
    acts optimally (zero for an action tied with the optimal one).
    """
    route = {step.cell for step in learned.route}
    worse = []
    for cell in learned.mdp.states.tolist():
        chosen = learned.action(cell)
        if chosen is None or chosen is Action.STOP or not optimal.can_reach(cell):
            continue
        extra = float(optimal.q_values[cell, chosen] - optimal.values[cell])
        if extra > 1e-9:
            worse.append((extra, cell, cell in route))
    return sorted(worse, key=lambda item: (not item[2], -item[0]))


def main(argv: list[str] | None = None) -> int:
    """Train, evaluate, explain, compare; prints the result."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map", nargs="?", default="paper")
    parser.add_argument("--episodes", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    env = gym.make("navexplain/GridNav-v0", map=args.map, objective="shortest")
    q = q_learning(env.unwrapped, args.episodes, args.seed)
    mdp = env.unwrapped.mdp
    policy = np.argmax(q[:, :4], axis=1)
    policy[mdp.destination] = Action.STOP
    learned = evaluate_policy(mdp, policy, "shortest")
    optimal = nx.plan(mdp.grid_map, "shortest")

    print(f"Learned in {args.episodes} episodes: {learned}")
    print(f"Optimal: {optimal}")
    print(nx.explain(learned))
    steps = policy_values(mdp, learned.policy, np.ones(mdp.num_cells))[mdp.start]
    best = optimal.values[mdp.start]
    if learned.optimal:
        print(f"The learned policy is optimal: {steps:.3f} expected steps, as the plan's.")
    else:
        print(f"The learned policy takes {steps:.3f} expected steps from the start, "
              f"{steps - best:.3f} more than the optimal {best:.3f}.")
        for extra, cell, on_route in worse_choices(learned, optimal)[:4]:
            chosen, best = learned.action(cell), optimal.action(cell)
            where = "on the route" if on_route else "off the route (reached by slipping)"
            print(f"- grid {cell}, {where}: moves {chosen.word} where the optimal plan "
                  f"moves {best.word}, {extra:.3f} more expected steps from there.")
        first = next((cell for _, cell, on_route in worse_choices(learned, optimal)
                      if on_route), None)
        if first is not None:
            question = (f"Why does the robot move {learned.action(first).word} rather than "
                        f"{optimal.action(first).word} in grid {first}?")
            print(f"Q: {question}\nA: {nx.ask(learned, question)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
