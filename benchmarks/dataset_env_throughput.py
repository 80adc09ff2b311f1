"""Steps per second of ``VisNav-Real-v0``: one env, and 16 envs in an SB3 DummyVecEnv.

Usage: ``python benchmarks/dataset_env_throughput.py [--dataset PATH] [--steps N]``. Without
``--dataset`` it builds a synthetic 150-cell dataset in a temporary folder (so the figure does
not depend on the default dataset's build), with 3 images per slot like a capture.
Random actions (terminate is 1 in 5, so episodes are short and resets frequent); both with and
without on-the-fly augmentation; then a random walk without terminate (episodes run to the
time limit, as once an agent stops terminating at random). A last line times an environment that does nothing but return
copies of one observation and info of the same spaces and keys: DummyVecEnv's own cost per step
(buffer copies, deep copies of every info), the floor under any environment's figure.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_aux.envs.dataset_env import DatasetNavEnv
from sb3_aux.envs.dataset_format import write_dataset
from sb3_aux.envs.nav_env import Observation, StepInfo

N_ENVS = 16


def synthetic_dataset(folder: Path, cells_x: int = 15, cells_y: int = 10, per_slot: int = 3, side: int = 84) -> Path:
    """A full cells_x x cells_y grid of random images, ``per_slot`` per cell and heading."""
    rng = np.random.default_rng(0)
    grid = np.arange(cells_x * cells_y * 4 * per_slot, dtype=np.int32).reshape(cells_x, cells_y, 4, per_slot)
    n = grid.size
    images = rng.integers(0, 256, (n, side, side, 3), dtype=np.uint8)
    depths = rng.integers(200, 5000, (n, side, side), dtype=np.uint16)
    return write_dataset(folder / "synthetic.hdf5", grid, np.zeros((n, 6)), images, depths, source="benchmark")


class NullEnv(gym.Env):
    """Returns copies of one real observation and info; terminates on action 4 like the real env."""

    def __init__(self, path: Path):
        real = DatasetNavEnv(path, augment=False, verbose=0)
        self.observation_space, self.action_space = real.observation_space, real.action_space
        self._observation, self._info = real.reset(seed=0)

    def _copies(self):
        return Observation({key: value.copy() for key, value in self._observation.items()}), StepInfo(self._info)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._copies()

    def step(self, action):
        observation, info = self._copies()
        return observation, 0.0, int(action) == 4, False, info


def single_env_rate(path: Path, augment: bool, steps: int) -> float:
    env = DatasetNavEnv(path, augment=augment, verbose=0)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 5, steps)
    start = time.perf_counter()
    for action in actions:
        if env.step(action)[2]:
            env.reset()
    return steps / (time.perf_counter() - start)


def vec_env_rate(make_env, steps: int, n_actions: int = 5) -> float:
    """16 envs stepped with uniform actions among the first ``n_actions`` (4: never terminate)."""
    venv = DummyVecEnv([make_env] * N_ENVS)
    venv.seed(0)
    venv.reset()
    rounds = max(1, steps // N_ENVS)
    actions = np.random.default_rng(0).integers(0, n_actions, (rounds, N_ENVS))
    start = time.perf_counter()
    for action in actions:
        venv.step(action)
    return rounds * N_ENVS / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, help="compiled .hdf5 file (default: a synthetic one)")
    parser.add_argument("--steps", type=int, default=100_000, help="env steps per measurement")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = args.dataset or synthetic_dataset(Path(folder))
        for augment in (False, True):
            one = single_env_rate(path, augment, args.steps)
            many = vec_env_rate(lambda: DatasetNavEnv(path, augment=augment, verbose=0), args.steps)
            print(f"augment={augment!s:5}  1 env: {one:8,.0f} steps/s   {N_ENVS} envs (DummyVecEnv): {many:8,.0f} steps/s")
        walk = vec_env_rate(lambda: DatasetNavEnv(path, augment=False, verbose=0), args.steps, n_actions=4)
        print(f"augment=False  random walk without terminate, {N_ENVS} envs (DummyVecEnv): {walk:8,.0f} steps/s")
        floor = vec_env_rate(lambda: NullEnv(path), args.steps)
        print(f"floor: an env doing nothing, {N_ENVS} envs (DummyVecEnv): {floor:8,.0f} steps/s")


if __name__ == "__main__":
    main()
