"""The issue's learning check: "ours" on a tiny room reaches success rate >= 0.9 within 200k frames.

On one CPU thread "ours" trains at about 330 frames/s on this 48 px room and gets there in
about 130k frames (6-7 minutes); "paac" on the same room stays near 0.2, as plain A2C does.
Every 16k frames SB3's EvalCallback plays 200 fresh episodes with the stochastic policy (as
A2C-VN evaluates); training stops once their mean reward reaches 0.9. A success pays +1 and any
other ending 0 or -0.1, so a mean reward of 0.9 means a success rate of at least 0.9. (The
training episodes' own success rate is no stopping rule: the last 100 episodes to finish are
biased toward short, easy ones, and read 0.95 where fresh episodes gave 0.83.)
"""

from __future__ import annotations

import pytest
import torch as th
from aux_helpers import room_dataset, room_env_kwargs  # noqa: F401
from stable_baselines3.common.callbacks import EvalCallback, StopTrainingOnRewardThreshold
from stable_baselines3.common.env_util import make_vec_env

from sb3_aux.aux_a2c import AuxA2C

FRAME_BUDGET = 200_000
N_ENVS = 16
EVAL_EVERY_FRAMES = 16_000


@pytest.fixture
def one_torch_thread():
    """One thread: the same weights on every run (reductions keep their order)."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)


def test_ours_learns_the_tiny_room(room_dataset, one_torch_thread) -> None:  # noqa: F811
    env_kwargs = room_env_kwargs(room_dataset)
    model = AuxA2C("NavPolicy", "VisNav-Real-v0", aux_tasks="ours", n_envs=N_ENVS, env_kwargs=env_kwargs, seed=0, device="cpu")
    evaluation = EvalCallback(
        make_vec_env("VisNav-Real-v0", n_envs=8, seed=123, env_kwargs=env_kwargs),
        callback_on_new_best=StopTrainingOnRewardThreshold(reward_threshold=0.9),
        n_eval_episodes=200,
        eval_freq=EVAL_EVERY_FRAMES // N_ENVS,
        deterministic=False,
        verbose=0,
    )
    model.learn(FRAME_BUDGET, callback=evaluation)
    # learn stops at the budget; by then some evaluation must have reached 0.9
    assert evaluation.best_mean_reward >= 0.9, f"best evaluation mean reward {evaluation.best_mean_reward:.2f} in 200k frames"
