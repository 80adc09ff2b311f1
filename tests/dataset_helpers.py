"""Dataset files for the dataset tests, laid out by hand with h5py exactly as A2C-VN's.

Every stored image is a flat colour that encodes its slot, so a test can tell from an
observation which cell, heading and stored copy it shows: red = 10 + 40 x, green = 10 + 50 y,
blue = 10 + 60 r + 10 k. Depth is 1000 + 100 x + 10 y + r millimetres.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

CELLS_X, CELLS_Y, SLOTS = 5, 4, 3
RESOLUTION = 84
A2CVN_OFFSET = (2, 3)
"""A2C-VN's cell index is round(x / 0.2) + 2, round(y / 0.2) + 3: cell (0, 0) lies at (-0.4, -0.6) m."""
PARTIAL_CELL = (2, 2)
"""Has images for headings 0-2 only, so it is not usable."""
EMPTY_CELL = (4, 3)
HEADING_YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)


def images_per_slot(x: int, y: int, r: int) -> int:
    """1, 2 or 3 stored images, varying over the grid."""
    return 1 + (x + 2 * y + r) % SLOTS


def slot_colour(x: int, y: int, r: int, k: int) -> tuple[int, int, int]:
    return 10 + 40 * x, 10 + 50 * y, 10 + 60 * r + 10 * k


def decode_view(image: np.ndarray) -> tuple[int, int, int, int]:
    """(x, y, r, k) of a (3, H, W) observation of an un-augmented stored image."""
    red, green, blue = (int(v) for v in image[:, image.shape[1] // 2, image.shape[2] // 2])
    return (red - 10) // 40, (green - 10) // 50, (blue - 10) // 60, ((blue - 10) % 60) // 10


def depth_metres(x: int, y: int, r: int) -> float:
    return (1000 + 100 * x + 10 * y + r) / 1000.0


def write_a2cvn_file(path: Path, augmented_copies: int = 0) -> Path:
    """A compiled file with only A2C-VN's keys and dtypes (no attributes of ours).

    With ``augmented_copies`` > 0 it also stores (N, A, ...) augmented arrays, copy a of an image
    being its colour with red + a (so tests can tell stored augmentations apart).
    """
    grid = np.full((CELLS_X, CELLS_Y, 4, SLOTS), -1, dtype=np.int32)
    images, depths, positions = [], [], []
    rng = np.random.default_rng(0)
    for x in range(CELLS_X):
        for y in range(CELLS_Y):
            for r in range(4):
                if (x, y) == EMPTY_CELL or ((x, y) == PARTIAL_CELL and r == 3):
                    continue
                for k in range(images_per_slot(x, y, r)):
                    grid[x, y, r, k] = len(images)
                    images.append(np.full((RESOLUTION, RESOLUTION, 3), slot_colour(x, y, r, k), dtype=np.uint8))
                    depths.append(np.full((RESOLUTION, RESOLUTION), round(depth_metres(x, y, r) * 1000), dtype=np.uint16))
                    map_x, map_y = (x - A2CVN_OFFSET[0]) * 0.2, (y - A2CVN_OFFSET[1]) * 0.2
                    noise = rng.uniform(-0.05, 0.05, 3)
                    pose = (map_x + noise[0], map_y + noise[1], HEADING_YAWS[r] + noise[2])
                    positions.append(pose + pose)
    images, depths = np.stack(images), np.stack(depths)
    with h5py.File(path, "w") as file:
        file["grid"] = grid
        file["positions"] = np.asarray(positions, dtype=np.float32)
        file[f"{RESOLUTION}x{RESOLUTION}/images"] = images
        file[f"{RESOLUTION}x{RESOLUTION}/depths"] = depths
        if augmented_copies:
            copies = np.arange(augmented_copies, dtype=np.uint8).reshape(1, -1, 1, 1, 1)
            augmented = np.repeat(images[:, None], augmented_copies, axis=1)
            augmented[..., 0] += copies[..., 0]
            file[f"{RESOLUTION}x{RESOLUTION}/augmented_images"] = augmented
            file[f"{RESOLUTION}x{RESOLUTION}/augmented_depths"] = np.repeat(depths[:, None], augmented_copies, axis=1)
    return path


def confuse_one_goal(path: Path) -> tuple[int, int]:
    """Overwrite, in the compiled file at ``path``, the one stored image of a goal state whose views
    are distinct with the first image of the farthest state facing another way; returns (that goal
    state, the far state). Its view is then nearest in pixels to a wrong place."""
    from sb3_aux.envs.dataset_env import prepared_dataset

    data = prepared_dataset(path, RESOLUTION)
    goal = next(int(g) for g in data.goal_states if len(data.slot_images[g]) == 1 and data.view_confusion[g] == 0.0)
    states = np.arange(data.graph.n_states)
    distances = np.hypot(*(data.graph.positions(states) - data.graph.positions(goal)).T)
    far = int(np.argmax(np.where(states % 4 != goal % 4, distances, -1.0)))
    with h5py.File(path, "r+") as file:
        images = file[f"{RESOLUTION}x{RESOLUTION}/images"]
        images[data.slot_images[goal][0]] = images[data.slot_images[far][0]]
    return goal, far


def confuse_every_goal(path: Path) -> None:
    """Overwrite, in the compiled file at ``path``, every stored image of every goal state with the
    first image of a state that is no goal and lies outside the goal's success region, a state of
    its own for each image: then no goal's view is nearest to its own success region (an exact copy
    is nearer than any other view, and no two images copy one, so no tie is left to rounding)."""
    from sb3_aux.envs.dataset_env import prepared_dataset

    data = prepared_dataset(path, RESOLUTION)
    sources = iter(sorted(set(range(data.graph.n_states)) - set(data.goal_states.tolist())))
    with h5py.File(path, "r+") as file:
        images = file[f"{RESOLUTION}x{RESOLUTION}/images"]
        for goal in data.goal_states:
            region = set(data.graph.success_states(goal).tolist())
            for index in data.slot_images[goal]:
                source = next(state for state in sources if state not in region)
                images[index] = images[data.slot_images[source][0]]
