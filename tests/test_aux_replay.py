"""SequenceReplayBuffer: compact storage, ring order, episode boundaries, memory budget."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_aux.common.replay import SequenceReplayBuffer
from sb3_aux.envs.nav_env import navigation_observation_space


def _rollout(rng: np.random.Generator, n_rows: int, n_envs: int, first_row: int, start_probability: float, resolution: int):
    """Rows numbered ``first_row + t`` in their reward, so order can be checked after sampling."""
    space = navigation_observation_space(resolution)
    observations = {key: np.stack([space[key].sample() for _ in range(n_rows * n_envs)]) for key in space}
    observations = {key: value.reshape(n_rows, n_envs, *value.shape[1:]).astype(np.float32) for key, value in observations.items()}
    rewards = np.repeat((first_row + np.arange(n_rows, dtype=np.float32))[:, None], n_envs, axis=1)
    starts = (rng.random((n_rows, n_envs)) < start_probability).astype(np.float32)
    actions = rng.integers(0, 5, size=(n_rows, n_envs, 1)).astype(np.float32)
    return observations, actions, rewards, starts


def test_sequences_stay_in_order_within_one_episode_across_the_ring_wrap() -> None:
    rng = np.random.default_rng(0)
    replay = SequenceReplayBuffer(capacity=50, n_envs=3, observation_space=navigation_observation_space(36), seed=0)
    for chunk in range(7):  # 140 rows through a 50-row ring
        replay.add_rollout(*_rollout(rng, 20, 3, 20 * chunk, start_probability=0.15, resolution=36))
    assert replay.size == 50
    for _ in range(50):
        sequences = replay.sample(n_seq=8, seq_len=6, episode_len=5)
        assert sequences is not None
        assert np.all(sequences.episode_starts[:, 1:5] == 0)  # no start inside the episode rows
        assert np.all(np.diff(sequences.rewards, axis=1) == 1)  # consecutive rows, in time order
        assert sequences.rewards.min() >= 140 - 50  # only rows still in the ring
    envs, starts = replay.window_starts(seq_len=6, episode_len=5)
    assert len(envs) > 0
    for env, start in zip(envs, starts):
        rows = replay._physical(start + np.arange(1, 5))
        assert not replay.episode_starts[rows, env].any()


def test_replay_waits_for_enough_sequences() -> None:
    rng = np.random.default_rng(1)
    replay = SequenceReplayBuffer(capacity=100, n_envs=2, observation_space=navigation_observation_space(36), seed=0)
    replay.add_rollout(*_rollout(rng, 20, 2, 0, start_probability=0.0, resolution=36))
    assert replay.sample(n_seq=2, seq_len=21, episode_len=20) is None  # 20 rows: no 21-row window yet
    replay.add_rollout(*_rollout(rng, 20, 2, 20, start_probability=0.0, resolution=36))
    assert replay.sample(n_seq=2, seq_len=21, episode_len=20) is not None


def test_storage_is_compact_and_exact() -> None:
    rng = np.random.default_rng(2)
    replay = SequenceReplayBuffer(capacity=10, n_envs=1, observation_space=navigation_observation_space(36), seed=0)
    observations, actions, rewards, starts = _rollout(rng, 4, 1, 0, start_probability=0.0, resolution=36)
    observations["depth"][:] = 0.0
    observations["depth"][0, 0, 0, :4, :4] = 2.0  # one 4x4 cell of depth 2 m
    replay.add_rollout(observations, actions, rewards, starts)
    assert replay.observations["image"].dtype == np.uint8 and replay.observations["goal"].dtype == np.uint8
    assert replay.observations["depth"].dtype == np.float16 and replay.observations["depth"].shape[2:] == (1, 9, 9)
    assert np.array_equal(replay.observations["image"][:4, 0], observations["image"][:, 0].astype(np.uint8))
    assert replay.observations["depth"][0, 0, 0, 0, 0] == 2.0 and replay.observations["depth"][0, 0, 0, 0, 1] == 0.0
    assert np.array_equal(replay.actions[:4, 0], actions[:, 0, 0])


def test_truncating_last_trajectories_starts_a_new_episode() -> None:
    rng = np.random.default_rng(3)
    replay = SequenceReplayBuffer(capacity=40, n_envs=2, observation_space=navigation_observation_space(36), seed=0)
    replay.add_rollout(*_rollout(rng, 10, 2, 0, start_probability=0.0, resolution=36))
    replay.truncate_last_trajectories()
    replay.add_rollout(*_rollout(rng, 10, 2, 10, start_probability=0.0, resolution=36))
    assert np.all(replay.episode_starts[10] == 1.0) and not replay.episode_starts[11:20].any()


def test_paper_replay_fits_the_memory_budget() -> None:
    replay = SequenceReplayBuffer(capacity=2000, n_envs=16, observation_space=navigation_observation_space(84))
    assert replay.nbytes <= 1.5e9
    with pytest.raises(ValueError, match="not divisible"):
        SequenceReplayBuffer(10, 1, navigation_observation_space(84), pooled_keys={"depth": 5})
