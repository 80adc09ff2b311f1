"""Shared helpers of the AuxA2C tests: a tiny dataset for VisNav-Real-v0 and small batches."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sb3_aux.envs.dataset_format import write_dataset

HEADING_YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)


def write_tiny_dataset(path: Path, cells_x: int = 3, cells_y: int = 2, resolution: int = 84, seed: int = 0) -> Path:
    """A fully usable cells_x x cells_y grid, one distinct image per (cell, heading).

    Each view is a coarse random colour pattern (8x8 blocks upscaled), so every state looks
    different and the goal views are recognisable; depth is a per-view constant in mm.
    """
    rng = np.random.default_rng(seed)
    n_images = cells_x * cells_y * 4
    grid = -np.ones((cells_x, cells_y, 4, 1), dtype=np.int32)
    positions = np.zeros((n_images, 6), dtype=np.float32)
    blocks = rng.integers(0, 256, size=(n_images, 8, 8, 3), dtype=np.uint8)
    scale = -(-resolution // 8)
    images = np.ascontiguousarray(blocks.repeat(scale, axis=1).repeat(scale, axis=2)[:, :resolution, :resolution])
    depths = np.repeat(rng.integers(500, 3000, size=(n_images, 1, 1)), resolution, 1).repeat(resolution, 2)
    index = 0
    for i in range(cells_x):
        for j in range(cells_y):
            for heading in range(4):
                grid[i, j, heading, 0] = index
                pose = (0.2 * i, 0.2 * j, HEADING_YAWS[heading])
                positions[index] = (*pose, *pose)
                index += 1
    return write_dataset(path, grid, positions, images, depths.astype(np.uint16), source="sb3-aux test grid")
