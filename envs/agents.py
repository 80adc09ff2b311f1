"""Reference agents for evaluation tables ("Shortest path" and "Random" rows), on any sb3-aux env.

Both follow SB3's ``predict(observation, state, episode_start, deterministic) -> (actions, state)``
so evaluation code (including ``stable_baselines3.common.evaluation.evaluate_policy``) treats
them like trained models. Actions come back batched, shape (n,), when the observation is a
batch (what a VecEnv returns) and as a 0-d array for a single environment's observation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_aux.envs.lattice import N_ACTIONS


def _batch_size(observation: dict[str, np.ndarray]) -> int | None:
    """Number of observations in a batch, or None for one unbatched observation."""
    if not isinstance(observation, dict) or "last_action" not in observation:
        raise TypeError("Expected an sb3-aux observation dict (with a 'last_action' key).")
    last_action = observation["last_action"]
    return None if np.ndim(last_action) == 1 else len(last_action)


def _shaped(actions: np.ndarray, batch: int | None) -> np.ndarray:
    return actions.reshape(()) if batch is None else actions.reshape(batch)


class ShortestPathAgent:
    """Moves along a shortest path to the goal and terminates there (the oracle reference).

    The path is a breadth-first search over (x, y, heading) states with the environment's own
    move table (``shortest_path_action`` of :class:`~sb3_aux.envs.nav_env.LatticeNavEnv`), so
    it succeeds in every episode and takes ``info["shortest_path_length"]`` actions.

    :param env: the environment it acts in: a gymnasium env (wrapped or not), a list of them (one
        per row of the observation batch, as :func:`~sb3_aux.evaluation.evaluate_navigation`
        plays them) or an SB3 VecEnv of sb3-aux envs (queried with ``env_method``, so it works
        with subprocess VecEnvs too).
    """

    def __init__(self, env: Any):
        self.env = env

    def predict(
        self,
        observation: dict[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        batch = _batch_size(observation)
        if hasattr(self.env, "env_method"):  # a VecEnv
            actions = np.asarray(self.env.env_method("shortest_path_action"), dtype=np.int64)
        elif isinstance(self.env, (list, tuple)):
            # The envs of a batched evaluation, in batch order; with fewer episodes than envs, the first ones.
            actions = np.asarray([env.unwrapped.shortest_path_action() for env in self.env[:batch]], dtype=np.int64)
        else:
            actions = np.asarray(self.env.unwrapped.shortest_path_action(), dtype=np.int64)
        return _shaped(actions, batch), state


class RandomAgent:
    """Uniformly random actions over all 5 (terminate included), the "Random" reference row.

    :param seed: seed of its own generator (actions are reproducible for a given seed).
    """

    def __init__(self, seed: int | None = None):
        self.rng = np.random.default_rng(seed)

    def predict(
        self,
        observation: dict[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        batch = _batch_size(observation)
        return _shaped(self.rng.integers(0, N_ACTIONS, size=batch or 1), batch), state
