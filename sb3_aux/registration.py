"""Gymnasium registration of every sb3-aux environment ID (done on ``import sb3_aux``).

Entry points are strings, so nothing heavy (PyBullet, h5py) loads until ``gym.make``.
"""

import difflib
import inspect
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

ENVIRONMENTS = {
    "VisNav-House-v0": ("sb3_aux.envs.house_env:HouseNavEnv", 1000),
    "VisNav-Room-v0": ("sb3_aux.envs.room_env:RoomNavEnv", 1000),
    "VisNav-Real-v0": ("sb3_aux.envs.dataset_env:DatasetNavEnv", 300),
}
"""ID -> (entry point, time limit in steps)."""


def register_environments() -> None:
    for env_id, (entry_point, max_episode_steps) in ENVIRONMENTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=max_episode_steps)


def env_keywords(env_id: str) -> set[str]:
    """The keyword arguments the registered environment ``env_id`` takes (its creator's; loads its module)."""
    return set(inspect.signature(load_env_creator(gym.spec(env_id).entry_point)).parameters)


def check_env_kwargs(env_id: str, env_kwargs: Mapping[str, Any] | None) -> None:
    """Refuse keywords that sb3-aux's environment ``env_id`` does not take, before any is built (the
    creator's TypeError would name the key but not what it takes); other ids are left to gymnasium.

    :raises ValueError: naming the unknown keys, the nearest known ones and every accepted key
    """
    if env_id not in ENVIRONMENTS or not env_kwargs:
        return
    make_keywords = {name for name, parameter in inspect.signature(gym.make).parameters.items()
                     if name != "id" and parameter.kind is not inspect.Parameter.VAR_KEYWORD}
    accepted = sorted(env_keywords(env_id) | make_keywords)  # gym.make takes its own (max_episode_steps, ...)
    unknown = sorted(set(env_kwargs) - set(accepted))
    render_mode = env_kwargs.get("render_mode")
    if render_mode is not None and not isinstance(render_mode, str):  # gym.make would fail on it with an AttributeError
        raise ValueError(f"render_mode must be None or 'rgb_array' (gymnasium's 'human' needs pygame), got {render_mode!r}")
    if unknown:
        hints = "".join(f" ({key}: did you mean {match[0]}?)" for key in unknown
                        for match in [difflib.get_close_matches(key, accepted, n=1)] if match)
        raise ValueError(f"{env_id} takes no keyword {', '.join(map(repr, unknown))}{hints}; it takes "
                         f"{', '.join(accepted)}")
