"""Capture a PyBullet house of the generator into a compiled dataset, and the bundled default
dataset (``sb3-aux dataset capture``; ``VisNav-Real-v0`` without a ``dataset_path``).

The default dataset's file name digests this module's sources and those it imports, so it holds only
what renders and writes the file: editing the dataset environment or its augmentation reuses it.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
from pathlib import Path

import numpy as np
from filelock import FileLock
from tqdm.auto import tqdm

from sb3_aux.envs.cache import cache_dir, source_digest
from sb3_aux.envs.dataset_format import check_writable, write_dataset
from sb3_aux.envs.lattice import HEADING_YAWS, N_HEADINGS, largest_component
from sb3_aux.envs.nav_env import check_nonnegative

DEFAULT_HOUSE_SEED = 4
"""The house the bundled default dataset is captured in (an evaluation-split house)."""
DEFAULT_MAX_CELLS = 250
"""The default dataset covers the house's largest room with at most this many reachable cells."""
DEFAULT_IMAGES_PER_POSE = 3
DEFAULT_CAPTURE_SEED = 0


def room_cells(layout, free: np.ndarray, room: int) -> np.ndarray:
    """(X, Y) bool: the largest connected group of reachable cells inside room ``room``."""
    if not 0 <= room < len(layout.rooms):
        raise ValueError(f"house {layout.seed} has rooms 0..{len(layout.rooms) - 1}, not {room}.")
    r = layout.rooms[room]
    inside = np.zeros_like(free)
    inside[r.i0:r.i1, r.j0:r.j1] = free[r.i0:r.i1, r.j0:r.j1]
    return largest_component(inside)


def capture_house(
    output: str | os.PathLike,
    house_seed: int,
    room: int | None = None,
    resolution: int = 84,
    images_per_pose: int = DEFAULT_IMAGES_PER_POSE,
    position_jitter: float = 0.04,
    yaw_jitter_deg: float = 5.0,
    seed: int = DEFAULT_CAPTURE_SEED,
    overwrite: bool = False,
    progress: bool = True,
) -> Path:
    """Render a house of the generator at every reachable lattice pose into a compiled file.

    Each (cell, heading) gets ``images_per_pose`` views, each from the pose moved by up to
    ``position_jitter`` metres per axis and turned by up to ``yaw_jitter_deg`` (uniform), like a
    robot's repeated captures; depth is stored in millimetres like A2C-VN's. The same
    arguments give the same file.

    :param room: capture only this room's reachable cells (A2C-VN's dataset is one room);
        ``None`` captures the whole house.
    """
    from sb3_aux.envs.house_env import HouseNavEnv  # imports pybullet: only when capturing

    if images_per_pose < 1:
        raise ValueError(f"images_per_pose must be >= 1, got {images_per_pose}.")
    check_nonnegative("position_jitter", position_jitter)  # metres; NaN would place every view at NaN
    check_nonnegative("yaw_jitter_deg", yaw_jitter_deg)
    check_writable(output, overwrite)
    env = HouseNavEnv(house_seed=house_seed, resolution=resolution)
    try:
        graph = env.graph
        usable = graph.usable if room is None else room_cells(env.layout, graph.usable, room)
        low = np.argwhere(usable).min(axis=0)
        high = np.argwhere(usable).max(axis=0) + 1
        usable = usable[low[0]:high[0], low[1]:high[1]]
        origin = tuple(round(float(o), 6) for o in np.asarray(graph.origin) + low * graph.cell_size)
        cells = np.argwhere(usable)
        n = len(cells) * N_HEADINGS * images_per_pose
        rng = np.random.default_rng(seed)
        jitter = rng.uniform(-1.0, 1.0, size=(n, 3)) * [position_jitter, position_jitter, np.deg2rad(yaw_jitter_deg)]
        grid = np.full((*usable.shape, N_HEADINGS, images_per_pose), -1, dtype=np.int32)
        images = np.empty((n, resolution, resolution, 3), np.uint8)
        depths = np.empty((n, resolution, resolution), np.uint16)
        positions = np.empty((n, 6), np.float32)
        where = f"house {house_seed}" + ("" if room is None else f" room {room}")
        with tqdm(total=n, desc=f"capture {where}", unit="view", disable=not progress) as bar:
            for c, (i, j) in enumerate(cells):
                for r in range(N_HEADINGS):
                    for k in range(images_per_pose):
                        index = (c * N_HEADINGS + r) * images_per_pose + k
                        pose = np.array([origin[0] + i * graph.cell_size, origin[1] + j * graph.cell_size, HEADING_YAWS[r]])
                        pose += jitter[index]
                        rgb, depth = env.render_camera(*pose)
                        images[index] = rgb
                        depths[index] = np.clip(np.rint(depth * 1000.0), 0, np.iinfo(np.uint16).max)
                        positions[index] = np.concatenate([pose, pose])
                        grid[i, j, r, k] = index
                        bar.update()
    finally:
        env.close()
    source = (f"sb3-aux capture of {where}, {images_per_pose} views per pose jittered by "
              f"{position_jitter} m / {yaw_jitter_deg:g} deg, seed {seed}")
    return write_dataset(output, grid, positions, images, depths, origin=origin, source=source, overwrite=overwrite)


# --- the bundled default dataset -------------------------------------------------------


def default_room(layout, free: np.ndarray, max_cells: int = DEFAULT_MAX_CELLS) -> int:
    """The room with the most reachable cells, at most ``max_cells`` of them."""
    sizes = [int(room_cells(layout, free, k).sum()) for k in range(len(layout.rooms))]
    fitting = [k for k, size in enumerate(sizes) if size <= max_cells]
    if not fitting:
        raise RuntimeError(f"house {layout.seed} has no room with at most {max_cells} reachable cells.")
    return max(fitting, key=sizes.__getitem__)


def default_dataset_path(resolution: int = 84) -> Path:
    """The bundled default dataset, built on first use (with a progress bar) and reused after.

    It is house :data:`DEFAULT_HOUSE_SEED`'s largest room of at most 250 reachable cells,
    captured with :func:`capture_house`'s defaults, cached in ``$SB3_AUX_CACHE`` (default
    ``~/.cache/sb3-aux``). Its file name carries a digest of the house layout and the capture
    settings, and one of the sources that capture it (:func:`~sb3_aux.envs.cache.source_digest`)
    and PyBullet's version, so a change of the house generator, the mesh, the textures or the
    renderer builds a new file instead of reusing a stale one. Processes that need it at once wait
    for a single build (file lock).
    """
    from sb3_aux.envs.house_layout import generate_house

    layout = generate_house(DEFAULT_HOUSE_SEED)
    room = default_room(layout, layout.free)
    settings = (DEFAULT_HOUSE_SEED, room, resolution, DEFAULT_IMAGES_PER_POSE, DEFAULT_CAPTURE_SEED)
    digest = hashlib.sha1(repr((settings, layout.rooms, layout.items)).encode() + layout.free.tobytes()).hexdigest()[:10]
    folder = cache_dir() / "datasets"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / (f"visnav-real-default-house{DEFAULT_HOUSE_SEED}-room{room}-{resolution}px-{digest}"
                     f"-code{source_digest(__name__)[:10]}-pybullet{importlib.metadata.version('pybullet')}.hdf5")
    with FileLock(os.fspath(path) + ".lock"):
        if not path.exists():
            print(f"VisNav-Real-v0: building the default dataset (once) into {path}")
            capture_house(path, DEFAULT_HOUSE_SEED, room=room, resolution=resolution)
    return path
