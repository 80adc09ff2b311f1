"""What a run needs beyond its model to continue as itself: the environments' episodes under way
(the base environment's own state and every wrapper's counters), the monitor files' lengths, the
random generators, and the layout of resume checkpoints on disk.

A resume checkpoint is a folder ``<run>/resume/<frames>/`` holding ``model.zip`` (SB3's save),
``replay.pkl`` (when the model has a replay), ``state.pkl`` (this module's states, the LSTM states
and the callbacks') and, written last, ``checkpoint.json``: a folder without it is incomplete (its
writer was killed) and is ignored. Every file is written atomically (:mod:`sb3_aux.common.files`).
Like SB3's zip, ``state.pkl`` and ``replay.pkl`` are pickles: resume only checkpoints you made.
"""

from __future__ import annotations

import json
import random
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecEnvWrapper, VecTransposeImage

RESUME_FOLDER = "resume"
"""Folder of a run (rl-zoo3's ``<log>/<algo>/<env>_<id>``) that holds its resume checkpoints."""
MARKER = "checkpoint.json"
"""Written last into a checkpoint folder: what it holds (frames, the command that made the run)."""

WRAPPER_STATE: dict[type[gym.Wrapper], tuple[str, ...]] = {
    TimeLimit: ("_elapsed_steps",),
    OrderEnforcing: ("_has_reset",),
    PassiveEnvChecker: ("checked_reset", "checked_step", "checked_render", "checked_data_reuse", "_previous_data"),
    Monitor: ("t_start", "rewards", "needs_reset", "episode_returns", "episode_lengths", "episode_times",
              "total_steps", "current_reset_info"),
}
"""The attributes that make up each known wrapper's state (the rest is configuration)."""

STATELESS_VEC_WRAPPERS = (VecTransposeImage,)
"""VecEnv wrappers that keep nothing from one step to the next."""


def _dummy_vec_env(venv: VecEnv) -> DummyVecEnv:
    """The DummyVecEnv under ``venv``'s stateless wrappers.

    :raises ValueError: for a VecEnv whose state cannot be carried (subprocesses, a VecNormalize)
    """
    while isinstance(venv, VecEnvWrapper):
        if not isinstance(venv, STATELESS_VEC_WRAPPERS):
            raise ValueError(f"a resume checkpoint cannot carry the state of {type(venv).__name__} (only of "
                             f"{', '.join(c.__name__ for c in STATELESS_VEC_WRAPPERS)}); train without it, or without resume checkpoints "
                             "(resume_checkpoint_frames: 0)")
        venv = venv.venv
    if not isinstance(venv, DummyVecEnv):
        raise ValueError(f"a resume checkpoint carries the environments' episodes under way, which it can read only "
                         f"from a DummyVecEnv (the default), not a {type(venv).__name__}: train with --vec-env dummy, "
                         "or without resume checkpoints (resume_checkpoint_frames: 0)")
    return venv


def _layers(env: gym.Env) -> list[gym.Env]:
    """``env`` and the environments it wraps, outermost first."""
    layers = [env]
    while isinstance(layers[-1], gym.Wrapper):
        layers.append(layers[-1].env)
    return layers


def _state_attributes(layer: gym.Env) -> tuple[str, ...] | None:
    """The state attributes of a known wrapper or a subclass of one (rl-zoo3's ``PatchedTimeLimit``
    changes how TimeLimit steps, not what it keeps); None for a layer with its own ``get_state``."""
    if hasattr(layer, "get_state"):
        return None
    known = next((kind for kind in type(layer).__mro__ if kind in WRAPPER_STATE), None)
    if known is None:
        raise ValueError(f"a resume checkpoint cannot carry the state of {type(layer).__name__}: give it get_state() and "
                         f"set_state(state) (as the sb3-aux environments have), or train without resume checkpoints "
                         "(resume_checkpoint_frames: 0)")
    return WRAPPER_STATE[known]


def _layer_state(layer: gym.Env) -> dict[str, Any]:
    names = _state_attributes(layer)
    if names is not None:
        state = {name: getattr(layer, name) for name in names}
        if isinstance(layer, Monitor) and layer.results_writer is not None:
            layer.results_writer.file_handler.flush()
            state["monitor_file"] = (layer.results_writer.file_handler.name, layer.results_writer.file_handler.tell())
        return state
    return layer.get_state()


def env_states(venv: VecEnv) -> list[list[dict[str, Any]]]:
    """Per environment, the state of each layer (wrappers outermost first, then the base environment),
    with each monitor file's name and length so far.

    :raises ValueError: naming a VecEnv or wrapper whose state cannot be carried
    """
    return [[_layer_state(layer) for layer in _layers(env)] for env in _dummy_vec_env(venv).envs]


def check_env_layout(venv: VecEnv, states: list[list[dict[str, Any]]]) -> None:
    """Refuse environments that are not built as the ones :func:`env_states` read.

    :raises ValueError: another number of environments, or of wrappers around them
    """
    envs = _dummy_vec_env(venv).envs
    layered = [[type(layer).__name__ for layer in _layers(env)] for env in envs]
    if len(states) != len(envs) or any(len(saved) != len(layers) for saved, layers in zip(states, layered)):
        raise ValueError(f"the checkpoint holds {len(states)} environments of {[len(s) for s in states]} layers, but "
                         f"these are {len(envs)} of {[len(layers) for layers in layered]} ({layered[0]}): build them "
                         "as the run did (same n_envs, wrappers and environment)")


def restore_env_states(venv: VecEnv, states: list[list[dict[str, Any]]]) -> None:
    """Put :func:`env_states` back into environments built the same way (their monitor files already
    cut back with :func:`truncate_monitor_files`).

    :raises ValueError: when the environments are not layered as the saved ones were
    """
    check_env_layout(venv, states)
    for env, saved in zip(_dummy_vec_env(venv).envs, states):
        for layer, state in zip(_layers(env), saved):
            names = _state_attributes(layer)
            if names is None:
                layer.set_state(state)
            for name in names or ():
                setattr(layer, name, state[name])


def truncate_monitor_files(states: list[list[dict[str, Any]]]) -> None:
    """Cut each monitor file back to its length at the checkpoint: the episodes a killed run logged
    after it are logged again, identically, by the resumed run.

    :raises ValueError: a monitor file is gone or shorter than at the checkpoint
    """
    for saved in states:
        for state in saved:
            if "monitor_file" not in state:
                continue
            name, length = state["monitor_file"]
            path = Path(name)
            if not path.is_file() or path.stat().st_size < length:
                size = f"holds {path.stat().st_size} bytes" if path.is_file() else "is missing"
                raise ValueError(f"monitor file {path} {size}, less than the {length} it held at the checkpoint: build "
                                 "the environments' Monitor with override_existing=False (rl-zoo3: monitor_kwargs), so "
                                 "that it appends to the run's files, and leave the run's folder as the run left it")
            with path.open("r+b") as file:
                file.truncate(length)


def rng_states() -> dict[str, Any]:
    """The global generators a training step draws from: Python's, NumPy's, torch's (CPU and CUDA)."""
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": th.get_rng_state(),
        "cuda": th.cuda.get_rng_state_all() if th.cuda.is_available() else None,
    }


def restore_rng_states(states: dict[str, Any]) -> None:
    random.setstate(states["python"])
    np.random.set_state(states["numpy"])
    th.set_rng_state(states["torch"])
    if states["cuda"] is not None and th.cuda.is_available() and len(states["cuda"]) == th.cuda.device_count():
        th.cuda.set_rng_state_all(states["cuda"])


def checkpoint_folder(run: str | Path, frames: int) -> Path:
    return Path(run) / RESUME_FOLDER / str(frames)


def read_marker(checkpoint: str | Path) -> dict[str, Any]:
    """The ``checkpoint.json`` of a complete checkpoint folder.

    :raises FileNotFoundError: the folder is no complete checkpoint
    """
    path = Path(checkpoint) / MARKER
    if not path.is_file():
        raise FileNotFoundError(f"{checkpoint} is no complete resume checkpoint (it has no {MARKER}; its writer may "
                                "have been killed)")
    return json.loads(path.read_text(encoding="utf-8"))


def latest_checkpoint(run: str | Path) -> Path | None:
    """The complete checkpoint of ``run`` with the most frames, or None."""
    folder = Path(run) / RESUME_FOLDER
    complete = [child for child in folder.iterdir() if child.name.isdigit() and (child / MARKER).is_file()] if folder.is_dir() else []
    return max(complete, key=lambda child: int(child.name), default=None)


def remove_other_checkpoints(run: str | Path, keep: Path) -> None:
    """Delete every checkpoint folder of ``run`` but ``keep`` (older ones, and incomplete ones)."""
    for child in (Path(run) / RESUME_FOLDER).iterdir():
        if child.is_dir() and child.resolve() != keep.resolve():
            shutil.rmtree(child, ignore_errors=True)
