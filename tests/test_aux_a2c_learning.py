"""The issue's learning check: "ours" on a tiny room reaches success rate >= 0.9 within 200k frames.

On one CPU thread "ours" trains at about 330 frames/s on this 48 px room and gets there in
about 130k frames (6-7 minutes); "paac" on the same room stays near 0.2, as plain A2C does.
Training stops as soon as the success rate of the last 100 training episodes reaches 0.95;
then 200 fresh episodes are evaluated with the stochastic policy.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from aux_helpers import room_dataset, room_env_kwargs  # noqa: F401
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from sb3_aux.aux_a2c import AuxA2C

FRAME_BUDGET = 200_000


class StopAtSuccessRate(BaseCallback):
    """Stops training once the last ``window`` training episodes succeed at ``threshold``."""

    def __init__(self, threshold: float, window: int = 100):
        super().__init__()
        self.threshold = threshold
        self.window = window

    def _on_step(self) -> bool:
        successes = self.model.ep_success_buffer
        return not (len(successes) >= self.window and np.mean(successes) >= self.threshold)


def evaluate_success_rate(model: AuxA2C, env_kwargs: dict, n_episodes: int, seed: int) -> float:
    """Stochastic policy (as A2C-VN evaluates), LSTM reset at every episode start."""
    env = make_vec_env("VisNav-Real-v0", n_envs=8, seed=seed, env_kwargs=env_kwargs)
    obs, state = env.reset(), None
    starts = np.ones(env.num_envs, dtype=bool)
    outcomes: list[bool] = []
    while len(outcomes) < n_episodes:
        actions, state = model.predict(obs, state=state, episode_start=starts, deterministic=False)
        obs, _, starts, infos = env.step(actions)
        outcomes += [bool(info["is_success"]) for info, done in zip(infos, starts) if done]
    return float(np.mean(outcomes[:n_episodes]))


@pytest.fixture
def one_torch_thread():
    """One thread: the same weights on every run (reductions keep their order)."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)


def test_ours_learns_the_tiny_room(room_dataset, one_torch_thread) -> None:  # noqa: F811
    env_kwargs = room_env_kwargs(room_dataset)
    model = AuxA2C("NavPolicy", "VisNav-Real-v0", aux_tasks="ours", env_kwargs=env_kwargs, seed=0, device="cpu")
    model.learn(FRAME_BUDGET, callback=StopAtSuccessRate(0.95))
    assert model.num_timesteps < FRAME_BUDGET, "did not reach a training success rate of 0.95 in 200k frames"
    assert evaluate_success_rate(model, env_kwargs, n_episodes=200, seed=123) >= 0.9
