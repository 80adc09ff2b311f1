"""How hard a curriculum value is in each environment: start distance and the random policy's SR.

    python benchmarks/curriculum_starts.py --envs VisNav-Real-v0 VisNav-House-v0 --taus 0.05 0.1

Complexity tau bounds an episode's start-to-goal shortest path to tau times the farthest start
from its goal, so the same tau gives longer starts in a larger world. For each environment and
tau this plays ``--episodes`` episodes of the fixed task list (``evaluate_navigation``, episode k
reset with seed k; in the houses that draws a training house per episode) with the uniform
random agent, the wrong terminate rewarded 0 as in LOG.md sections 4 and 12, and prints a
markdown table: mean and largest shortest path at the start (actions), and the random SR, the
floor a training curve at that tau has to rise above.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import sb3_aux  # noqa: F401  (registers the environments)
from sb3_aux.envs.agents import RandomAgent
from sb3_aux.evaluation import evaluate_navigation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=["VisNav-Real-v0", "VisNav-House-v0"])
    parser.add_argument("--taus", nargs="+", type=float, default=[0.05, 0.1, 0.2])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| env | tau | start: mean actions | start: most actions | random SR | episodes |")
    print("|---|---|---|---|---|---|")
    for env_id in args.envs:
        for tau in args.taus:
            env = gym.make(env_id, complexity=tau, wrong_terminate_reward=0.0)
            metrics = evaluate_navigation(RandomAgent(args.seed), env, n_episodes=args.episodes, seed=args.seed)
            env.close()
            longest = max(episode.shortest_path_length for episode in metrics.episodes)
            print(f"| {env_id} | {tau:g} | {metrics.mean_shortest_path_length:.2f} | {longest} | {metrics.SR:.3f} | {args.episodes} |")


if __name__ == "__main__":
    main()
