"""A VisNav-Real-v0 run's success rate by how confusable its goals' views are.

    python benchmarks/goal_confusion.py runs/real-tau01/a2c_vn-tau0.1-wrong0/aux_a2c/VisNav-Real-v0_1 \
        --complexity 0.1 -n 1000 [--checkpoint 500000]

Evaluates the run's model (or a checkpoint) on the fixed task list at curriculum complexity
``--complexity`` (``sb3_aux.runs.evaluate_run``, 16 envs), finds each episode's goal by replaying its
reset seed, and groups the episodes by the goal's :func:`~sb3_aux.envs.dataset_env.view_confusion`:
the share of the goal's stored images whose nearest other image in pixels shows a state outside its
success region. It prints SR per group and the correlation over goals of SR with that share.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import load_env_creator

import sb3_aux  # noqa: F401 - registers the environments
from sb3_aux.envs.dataset_env import DatasetNavEnv, prepared_dataset
from sb3_aux.runs import Run, evaluate_run


def confusion_lines(run: Run, complexity: float, n_episodes: int, checkpoint: int | None = None,
                    n_envs: int = 16) -> list[str]:
    """The report: overall SR, a markdown table of SR by the goal's confusable share, the correlation."""
    env_class = load_env_creator(gym.spec(run.env_id).entry_point)
    if not (isinstance(env_class, type) and issubclass(env_class, DatasetNavEnv)):  # before building a house
        raise ValueError(f"{run.path} trained on {run.env_id}; goal confusion is defined for dataset environments")
    env = gym.make(run.env_id, **{**run.env_kwargs, "complexity": complexity}).unwrapped
    confusion = prepared_dataset(env.dataset_path, env.resolution).view_confusion
    metrics = evaluate_run(run, n_episodes, 0, {"complexity": complexity}, n_envs=n_envs, checkpoint=checkpoint)
    successes_by_goal: dict[int, list[bool]] = defaultdict(list)
    for episode in metrics.episodes:
        env.reset(seed=episode.reset_seed)
        successes_by_goal[env.goal_state].append(episode.success)
    env.close()

    model = f"checkpoint {checkpoint:,}" if checkpoint is not None else "final model"
    lines = [f"{run.path} ({model}), {len(metrics.episodes)} episodes at complexity {complexity}: SR {metrics.SR:.3f}",
             "", "| goal's confusable share | goals | episodes | SR |", "|---|---|---|---|"]
    for share in sorted({confusion[goal] for goal in successes_by_goal}):
        goals = [goal for goal in successes_by_goal if confusion[goal] == share]
        episodes = [success for goal in goals for success in successes_by_goal[goal]]
        lines.append(f"| {share:.2f} | {len(goals)} | {len(episodes)} | {np.mean(episodes):.3f} |")
    goals = list(successes_by_goal)
    rates = [np.mean(successes_by_goal[goal]) for goal in goals]
    shares = confusion[goals]
    correlation = (f"{np.corrcoef(shares, rates)[0, 1]:.3f}" if np.std(shares) > 0 and np.std(rates) > 0
                   else "undefined (SR or the share is the same for every goal)")
    return [*lines, "", f"Correlation over the {len(goals)} goals of SR with the share: {correlation}"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="an rl-zoo3 run directory of VisNav-Real-v0 (holding <env>/args.yml)")
    parser.add_argument("--complexity", type=float, required=True, help="curriculum complexity of the tasks")
    parser.add_argument("-n", "--n-episodes", type=int, default=1000)
    parser.add_argument("--checkpoint", type=int, default=None, help="frames of a checkpoint instead of the final model")
    parser.add_argument("--n-envs", type=int, default=16)
    args = parser.parse_args()
    try:
        lines = confusion_lines(Run.load(args.run), args.complexity, args.n_episodes, args.checkpoint, args.n_envs)
    except ValueError as error:
        parser.error(str(error))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
