"""Shared helpers of the AuxA2C tests: a tiny room dataset for VisNav-Real-v0, small learners."""

from __future__ import annotations

import json
import random
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.envs.dataset_format import write_dataset
from sb3_aux.evaluation import evaluate_navigation

HEADING_YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)
FORWARD_STEPS = ((1, 0), (0, 1), (-1, 0), (0, -1))
CELL_METRES = 0.2


def _room_view(
    wall: np.ndarray, cells_ahead: int, lateral: int, resolution: int
) -> tuple[np.ndarray, np.ndarray]:
    """What a camera sees facing a textured wall ``cells_ahead`` cells away, shifted sideways by
    ``lateral`` cells: the wall band shrinks with distance, the texture slides with position."""
    distance = (cells_ahead + 0.5) * CELL_METRES
    image = np.empty((resolution, resolution, 3), dtype=np.uint8)
    half_band = int(round(resolution * 0.45 / (1.0 + 1.5 * cells_ahead)))
    top, bottom = resolution // 2 - half_band, resolution // 2 + half_band
    image[:top] = (200, 200, 210)  # ceiling
    image[bottom:] = (90, 80, 70)  # floor
    band_width = int(round(resolution * 2.0 / (1.0 + 1.5 * cells_ahead)))
    texture = cv2.resize(wall, (band_width, bottom - top), interpolation=cv2.INTER_NEAREST)
    shift = int(round(lateral * band_width / 4)) % band_width
    texture = np.roll(texture, shift, axis=1)
    start = (band_width - resolution) // 2
    columns = (np.arange(resolution) + start) % band_width
    image[top:bottom] = texture[:, columns]
    # Depth: the wall's distance across its band, nearer floor / ceiling towards the edges.
    rows_from_centre = np.abs(np.arange(resolution) - resolution / 2) + 1.0
    row_depth = np.where(rows_from_centre > half_band, 0.3 * resolution / rows_from_centre, distance)
    depth = np.repeat(np.minimum(row_depth, distance)[:, None], resolution, axis=1).astype(np.float32)
    return image, depth


def write_tiny_dataset(path: Path, cells_x: int = 3, cells_y: int = 2, resolution: int = 84, seed: int = 0) -> Path:
    """A fully usable cells_x x cells_y room, one image per (cell, heading).

    The four walls carry four coarse random colour patterns; a view shows the wall the agent
    faces, smaller the farther it is, slid sideways with the agent's position along it.
    """
    rng = np.random.default_rng(seed)
    walls = rng.integers(0, 256, size=(4, 6, 8, 3), dtype=np.uint8)
    n_images = cells_x * cells_y * 4
    grid = -np.ones((cells_x, cells_y, 4, 1), dtype=np.int32)
    positions = np.zeros((n_images, 6), dtype=np.float32)
    images = np.zeros((n_images, resolution, resolution, 3), dtype=np.uint8)
    depths = np.zeros((n_images, resolution, resolution), dtype=np.float32)
    index = 0
    for i in range(cells_x):
        for j in range(cells_y):
            for heading, (dx, dy) in enumerate(FORWARD_STEPS):
                cells_ahead = {1: cells_x - 1 - i, -1: i}[dx] if dx else {1: cells_y - 1 - j, -1: j}[dy]
                lateral = j * dx - i * dy
                images[index], depths[index] = _room_view(walls[heading], cells_ahead, lateral, resolution)
                grid[i, j, heading, 0] = index
                pose = (CELL_METRES * i, CELL_METRES * j, HEADING_YAWS[heading])
                positions[index] = (*pose, *pose)
                index += 1
    return write_dataset(path, grid, positions, images, depths, depth_units="metres", source="sb3-aux test room")


SMALL_RESOLUTION = 48
"""Image side of the fast test environments (the network sizes itself from it)."""


@pytest.fixture(scope="session")
def room_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 3 x 2 room at :data:`SMALL_RESOLUTION` px."""
    return write_tiny_dataset(tmp_path_factory.mktemp("aux_room") / "room.hdf5", resolution=SMALL_RESOLUTION)


def room_env_kwargs(dataset: Path, resolution: int = SMALL_RESOLUTION) -> dict:
    """``env_kwargs`` of VisNav-Real-v0 on ``dataset``: no augmentation, silent, small images."""
    return {"dataset_path": str(dataset), "augment": False, "verbose": 0, "resolution": resolution}


def small_learner(dataset: Path, aux_tasks="ours", n_envs: int = 2, seed: int = 0, resolution: int = SMALL_RESOLUTION,
                  device: str = "cpu", augment: bool = False, **kwargs) -> AuxA2C:
    """An AuxA2C on the room with few envs, short rollouts and a small replay, on ``device``; the
    room's images are resized to ``resolution`` on load, and shown as stored unless ``augment``
    (then no augmentation schedule unless ``kwargs`` give one: AuxA2C refuses to override the
    environments' ``augment=False``)."""
    options = dict(n_steps=5, replay_buffer_size=60, replay_batch_size=2, replay_sequence_length=4,
                   **({} if augment else {"augmentation_start": None}))
    options.update(kwargs)
    return AuxA2C(
        "NavPolicy",
        "VisNav-Real-v0",
        aux_tasks=aux_tasks,
        n_envs=n_envs,
        env_kwargs={**room_env_kwargs(dataset, resolution), "augment": augment},
        seed=seed,
        device=device,
        **options,
    )


class InterruptCallback(BaseCallback):
    """Stops training after ``after_steps`` calls the way Ctrl-C (or SIGTERM, under
    ``sb3-aux train``) does."""

    def __init__(self, after_steps: int):
        super().__init__()
        self.after_steps = after_steps

    def _on_step(self) -> bool:
        if self.n_calls >= self.after_steps:
            raise KeyboardInterrupt
        return True


class InterruptOnceCallback(InterruptCallback):
    """:class:`InterruptCallback` the first time only: it leaves ``flag_file`` behind, and a run
    (or a resumed one) that finds it goes on."""

    def __init__(self, after_steps: int, flag_file: str):
        super().__init__(after_steps)
        self.flag_file = Path(flag_file)

    def _on_step(self) -> bool:
        if self.n_calls >= self.after_steps and not self.flag_file.exists():
            self.flag_file.touch()
            raise KeyboardInterrupt
        return True


class SiblingRunCallback(BaseCallback):
    """Lays out another run's folder, ``run_folder``, as this run starts training: what a second
    trainer of the same label does meanwhile."""

    def __init__(self, run_folder: str, env_id: str, seed: int):
        super().__init__()
        self.run_folder, self.env_id, self.seed = Path(run_folder), env_id, seed

    def _on_training_start(self) -> None:
        (self.run_folder / self.env_id).mkdir(parents=True)
        args = {"algo": "aux_a2c", "env": self.env_id, "seed": self.seed, "n_timesteps": 1000}
        (self.run_folder / self.env_id / "args.yml").write_text(yaml.dump(args))
        (self.run_folder / self.env_id / "config.yml").write_text(yaml.dump({"aux_tasks": "ours"}))

    def _on_step(self) -> bool:
        return True


class StopWhenSolved(BaseCallback):
    """Every ``eval_frames`` frames, plays ``episodes`` episodes of the fixed task list (episode k from
    seed k, the policy's sampled actions) on ``gym.make("VisNav-Real-v0", **env_kwargs)``, appends
    ``{"frames", "SR"}`` to the JSON-lines file ``record``, and stops training once SR reaches
    ``threshold``. The random generators are put back after each reading, so the run trains what it
    would without this callback, up to where it stops."""

    def __init__(self, env_kwargs: dict, record: str, eval_frames: int = 25_000, episodes: int = 200,
                 threshold: float = 0.8, eval_envs: int = 8):
        super().__init__()
        self.env_kwargs, self.record = dict(env_kwargs), Path(record)
        self.eval_frames, self.episodes, self.threshold, self.eval_envs = eval_frames, episodes, threshold, eval_envs
        self._next = eval_frames

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next += self.eval_frames
        states = random.getstate(), np.random.get_state(), th.get_rng_state()
        envs = [gym.make("VisNav-Real-v0", **self.env_kwargs) for _ in range(self.eval_envs)]
        try:
            success_rate = evaluate_navigation(self.model, envs, n_episodes=self.episodes, seed=0, deterministic=False).SR
        finally:
            for env in envs:
                env.close()
            random.setstate(states[0])
            np.random.set_state(states[1])
            th.set_rng_state(states[2])
        with self.record.open("a") as file:
            file.write(json.dumps({"frames": self.num_timesteps, "SR": success_rate}) + "\n")
        return success_rate < self.threshold
