"""Sequence replay for the auxiliary tasks: one ring buffer per environment, compact storage.

Row t of environment e holds ``(o_t, a_t, r_t, r^env_t, start_t)``: the observation the agent
acted on, its action, the reward the learner credits that action with (at a time limit, the
environment's reward plus sb3-contrib's bootstrap ``gamma * V(last observation)``), the reward the
environment paid for it, and whether o_t began an episode. Sequences
are read in time order inside one environment's ring and never run across an episode start
(except, when asked, into a final "bootstrap" row that may begin the next episode).

Storage per observation key: uint8 image spaces stay uint8; keys listed in ``pooled_keys``
(``depth``) are average-pooled and kept as float16; small vectors stay float32. At 84x84, 16
environments x 2000 rows take about 1.4 GB (float32 images would take 5.5 GB).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space

from sb3_aux.common.torch_layers import TARGET_POOLING


class ReplaySequences(NamedTuple):
    """n_seq sequences of seq_len consecutive rows, batch-first, in storage dtypes."""

    observations: dict[str, np.ndarray]
    """each (n_seq, seq_len, *stored_shape)."""
    actions: np.ndarray
    """(n_seq, seq_len) int64."""
    rewards: np.ndarray
    """(n_seq, seq_len) float32, the reward credited to each row's action (timeouts bootstrapped)."""
    env_rewards: np.ndarray
    """(n_seq, seq_len) float32, the reward the environment paid for each row's action."""
    episode_starts: np.ndarray
    """(n_seq, seq_len) float32, 1 where the row's observation began an episode."""


class SequenceReplayBuffer:
    """Per-environment ring buffers of rollout rows, sampled as within-episode sequences.

    :param capacity: rows kept per environment (the paper: 2000)
    :param n_envs: number of environments, all added to in lockstep
    :param observation_space: Dict observation space of the environments
    :param pooled_keys: observation keys stored average-pooled by the given factor as float16
    :param seed: seed of the buffer's own sampling generator (pickled with the buffer, so a
        reloaded buffer continues the same draws)
    """

    def __init__(
        self,
        capacity: int,
        n_envs: int,
        observation_space: spaces.Dict,
        pooled_keys: dict[str, int] | None = None,
        seed: int | None = None,
    ):
        self.capacity = capacity
        self.n_envs = n_envs
        self.pooled_keys = {"depth": TARGET_POOLING} if pooled_keys is None else dict(pooled_keys)
        self.observations = {
            key: np.zeros((capacity, n_envs, *shape), dtype=dtype)
            for key, (shape, dtype) in self._storage_layout(observation_space).items()
        }
        self.actions = np.zeros((capacity, n_envs), dtype=np.int64)
        self.rewards = np.zeros((capacity, n_envs), dtype=np.float32)
        self.env_rewards = np.zeros((capacity, n_envs), dtype=np.float32)
        self.episode_starts = np.zeros((capacity, n_envs), dtype=np.float32)
        self.pos = 0
        self.size = 0
        self._start_next_row = np.zeros(n_envs, dtype=bool)
        self.rng = np.random.default_rng(seed)

    def _storage_layout(self, observation_space: spaces.Dict) -> dict[str, tuple[tuple[int, ...], type]]:
        layout = {}
        for key, space in observation_space.spaces.items():
            if key in self.pooled_keys:
                factor = self.pooled_keys[key]
                channels, height, width = space.shape
                if height % factor or width % factor:
                    raise ValueError(f"replay: {key!r} of size {height}x{width} is not divisible by its pooling {factor}: give "
                                     "a replay_depth_pooling that divides the image side (1 keeps full size)")
                layout[key] = ((channels, height // factor, width // factor), np.float16)
            elif is_image_space(space, check_channels=False):
                layout[key] = (space.shape, np.uint8)
            else:
                layout[key] = (space.shape, np.float32)
        return layout

    @property
    def nbytes(self) -> int:
        """Bytes allocated by the stored arrays."""
        arrays = [*self.observations.values(), self.actions, self.rewards, self.env_rewards, self.episode_starts]
        return sum(array.nbytes for array in arrays)

    def _compact(self, key: str, values: np.ndarray) -> np.ndarray:
        """(T, n_envs, *obs_shape) observations -> storage shape and dtype."""
        if key in self.pooled_keys:
            factor = self.pooled_keys[key]
            *lead, height, width = values.shape
            blocks = values.reshape(*lead, height // factor, factor, width // factor, factor)
            return blocks.mean(axis=(-3, -1))
        return values

    def add_rollout(
        self,
        observations: dict[str, np.ndarray],
        actions: np.ndarray,
        rewards: np.ndarray,
        episode_starts: np.ndarray,
        env_rewards: np.ndarray | None = None,
    ) -> None:
        """Append T rows to every environment's ring (the oldest rows are overwritten).

        :param observations: each (T, n_envs, *obs_shape), e.g. a rollout buffer's arrays
        :param actions: (T, n_envs) or (T, n_envs, 1) discrete actions
        :param rewards: (T, n_envs) rewards the learner credits (a rollout buffer's)
        :param episode_starts: (T, n_envs)
        :param env_rewards: (T, n_envs) rewards the environment paid; ``rewards`` when None (no timeout
            bootstrap in them)
        """
        n_rows = len(rewards)
        rows = (self.pos + np.arange(n_rows)) % self.capacity
        for key, stored in self.observations.items():
            stored[rows] = self._compact(key, observations[key])
        self.actions[rows] = actions.reshape(n_rows, self.n_envs)
        self.rewards[rows] = rewards
        self.env_rewards[rows] = rewards if env_rewards is None else env_rewards
        self.episode_starts[rows] = episode_starts
        self.episode_starts[rows[0], self._start_next_row] = 1.0
        self._start_next_row[:] = False
        self.pos = (self.pos + n_rows) % self.capacity
        self.size = min(self.size + n_rows, self.capacity)

    def truncate_last_trajectories(self) -> None:
        """Treat every environment's stored episode as finished: the next row added starts a new
        one, so no sequence joins stored rows to rows from a fresh environment."""
        self._start_next_row[:] = True

    def _physical(self, logical: np.ndarray) -> np.ndarray:
        """Row index in the ring of logical (oldest = 0) positions."""
        oldest = self.pos if self.size == self.capacity else 0
        return (oldest + logical) % self.capacity

    def window_starts(self, seq_len: int, episode_len: int) -> tuple[np.ndarray, np.ndarray]:
        """Every (env, logical start) of a window of ``seq_len`` rows whose first
        ``episode_len`` rows belong to one episode (no start among rows 1..episode_len-1).

        :return: env indices (M,) and logical start positions (M,)
        """
        n_starts = self.size - seq_len + 1
        if n_starts <= 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        starts = self.episode_starts[self._physical(np.arange(self.size))]
        # cumulative[i] = number of episode starts among logical rows 0..i-1
        cumulative = np.concatenate([np.zeros((1, self.n_envs)), np.cumsum(starts, axis=0)])
        first = np.arange(n_starts)
        starts_inside = cumulative[first + episode_len] - cumulative[first + 1]
        logical, envs = np.nonzero(starts_inside == 0)
        return envs, logical

    def rewards_at(self, envs: np.ndarray, logical: np.ndarray, bootstrapped: bool = False) -> np.ndarray:
        """(M,) rewards the environment paid at (env, logical position) pairs; ``bootstrapped``: the
        credited rewards (timeouts bootstrapped) instead."""
        return (self.rewards if bootstrapped else self.env_rewards)[self._physical(logical), envs]

    def gather(self, envs: np.ndarray, logical_starts: np.ndarray, seq_len: int) -> ReplaySequences:
        """The ``seq_len`` rows from each (env, logical start), batch-first."""
        rows = self._physical(logical_starts[:, None] + np.arange(seq_len))
        columns = envs[:, None]
        return ReplaySequences(
            observations={key: stored[rows, columns] for key, stored in self.observations.items()},
            actions=self.actions[rows, columns],
            rewards=self.rewards[rows, columns],
            env_rewards=self.env_rewards[rows, columns],
            episode_starts=self.episode_starts[rows, columns],
        )

    def sample(self, n_seq: int, seq_len: int, episode_len: int) -> ReplaySequences | None:
        """``n_seq`` windows drawn uniformly among :meth:`window_starts`, or None while the
        buffer holds fewer than ``n_seq`` of them."""
        envs, logical = self.window_starts(seq_len, episode_len)
        if len(envs) < n_seq:
            return None
        chosen = self.rng.choice(len(envs), size=n_seq, replace=False)
        return self.gather(envs[chosen], logical[chosen], seq_len)
