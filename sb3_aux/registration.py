"""Gymnasium registration of every sb3-aux environment ID (done on ``import sb3_aux``).

Entry points are strings, so nothing heavy (PyBullet, h5py) loads until ``gym.make``.
"""

import gymnasium as gym

ENVIRONMENTS = {
    "VisNav-House-v0": ("sb3_aux.envs.house_env:HouseNavEnv", 1000),
    "VisNav-Real-v0": ("sb3_aux.envs.dataset_env:DatasetNavEnv", 300),
}
"""ID -> (entry point, time limit in steps)."""


def register_environments() -> None:
    for env_id, (entry_point, max_episode_steps) in ENVIRONMENTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=max_episode_steps)
