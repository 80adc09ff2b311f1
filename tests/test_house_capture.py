"""Capture in a PyBullet house and the bundled default dataset."""

from __future__ import annotations

import importlib.metadata
import time

import numpy as np
import pytest

from sb3_aux.envs.agents import ShortestPathAgent
from sb3_aux.envs.cache import source_digest
from sb3_aux.envs.dataset_env import DatasetNavEnv
from sb3_aux.envs.dataset_format import load_dataset
from sb3_aux.envs.house_capture import DEFAULT_HOUSE_SEED, capture_house, default_dataset_path, room_cells
from sb3_aux.envs.house_layout import generate_house
from sb3_aux.envs.lattice import HEADING_YAWS


@pytest.fixture(scope="module")
def small_room():
    """The house of the default dataset and its smallest room (a quick capture)."""
    layout = generate_house(DEFAULT_HOUSE_SEED)
    sizes = [room_cells(layout, layout.free, k).sum() for k in range(len(layout.rooms))]
    return DEFAULT_HOUSE_SEED, int(np.argmin(sizes)), int(min(sizes))


def test_capture_renders_every_pose_with_jitter_deterministically(tmp_path, small_room):
    house, room, cells = small_room
    first = capture_house(tmp_path / "a.hdf5", house, room=room, resolution=36, images_per_pose=2, progress=False)
    second = capture_house(tmp_path / "b.hdf5", house, room=room, resolution=36, images_per_pose=2, progress=False)
    a, b = load_dataset(first), load_dataset(second)
    for name in ("grid", "positions", "images", "depths"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.usable_cells().sum() == cells and (a.slot_counts()[a.usable_cells()] == 2).all()
    assert a.depths.dtype == np.uint16 and a.depth_scale == 0.001 and 100 < np.median(a.depths) < 10_000
    # Each view is within the jitter of its lattice pose, and the two views of a slot differ.
    (i, j), r = np.argwhere(a.usable_cells())[0], 1
    poses = a.positions[a.grid[i, j, r]]
    centre = np.asarray(a.origin) + np.array([i, j]) * a.cell_size
    assert np.abs(poses[:, :2] - centre).max() <= 0.04 + 1e-6
    assert np.abs(poses[:, 2] - HEADING_YAWS[r]).max() <= np.deg2rad(5) + 1e-6
    assert not np.array_equal(a.images[a.grid[i, j, r, 0]], a.images[a.grid[i, j, r, 1]])
    env = DatasetNavEnv(first, resolution=36, verbose=0)
    agent = ShortestPathAgent(env)
    for seed in range(5):
        observation, _ = env.reset(seed=seed)
        terminated = False
        while not terminated:
            observation, reward, terminated, _, _ = env.step(agent.predict(observation)[0])
        assert reward == 1.0


def test_default_dataset_is_built_once_and_reused(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SB3_AUX_CACHE", str(tmp_path / "cache"))
    start = time.perf_counter()
    env = DatasetNavEnv()
    build_seconds = time.perf_counter() - start
    out = capsys.readouterr().out
    path = default_dataset_path()
    assert str(path) in out and "building the default dataset" in out and f"house {DEFAULT_HOUSE_SEED}" in out
    assert path.parent.parent == tmp_path / "cache"
    code = f"-code{source_digest('sb3_aux.envs.house_capture')[:10]}-pybullet{importlib.metadata.version('pybullet')}"
    assert path.name.endswith(f"{code}.hdf5")
    assert 100 <= env.graph.usable.sum() <= 250
    assert path.stat().st_size < 300 * 2**20
    assert build_seconds < 120
    modified = path.stat().st_mtime_ns
    observation, _ = DatasetNavEnv().reset(seed=0)
    assert path.stat().st_mtime_ns == modified and "building" not in capsys.readouterr().out
    assert observation["image"].shape == (3, 84, 84)
