"""Build and inspect compiled datasets: import raw robot captures and summarise a file (each also a
``sb3-aux dataset`` command; captures of a PyBullet house are in :mod:`sb3_aux.envs.house_capture`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm.auto import tqdm

from sb3_aux.common.checks import check_number
from sb3_aux.common.files import atomic_path
from sb3_aux.envs.dataset_env import coverage_map, prepared_dataset
from sb3_aux.envs.dataset_format import (
    NavDataset,
    check_writable,
    load_dataset,
    open_dataset_file,
    resolution_groups,
    write_dataset,
)
from sb3_aux.envs.lattice import CELL_SIZE, N_HEADINGS

RAW_LOG = "info.txt"
RAW_COLUMNS = ("i", "nom_x", "nom_y", "nom_rot", "odom_x", "odom_y", "odom_yaw", "map_x", "map_y", "map_yaw")
"""One line of a raw capture log (A2C-VN's collector): image id, nominal, odometry and map poses."""
POSE_COLUMNS = {"map": slice(7, 10), "odom": slice(4, 7)}
"""Which pose of a log line places an image on the grid."""
MAX_PER_SLOT = 10
"""A2C-VN's K: images kept per cell and heading."""


# --- import of raw captures -----------------------------------------------------------------


def read_capture_log(folder: Path) -> np.ndarray:
    """(M, 10) float64 rows of ``folder/info.txt`` (columns :data:`RAW_COLUMNS`)."""
    log = folder / RAW_LOG
    if not log.is_file():
        raise FileNotFoundError(
            f"Raw capture folder {os.fspath(folder)!r} has no {RAW_LOG} (one line per capture: {' '.join(RAW_COLUMNS)})."
        )
    rows = []
    for number, line in enumerate(log.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        fields = line.split()
        try:
            if len(fields) != len(RAW_COLUMNS):
                raise ValueError(f"{len(fields)} fields")
            rows.append([float(field) for field in fields])
        except ValueError as error:
            raise ValueError(
                f"{os.fspath(log)!r} line {number}: expected {len(RAW_COLUMNS)} numbers "
                f"({' '.join(RAW_COLUMNS)}), got {line.strip()!r} ({error})."
            ) from None
    if not rows:
        raise ValueError(f"{os.fspath(log)!r} lists no captures.")
    return np.asarray(rows)


def bin_to_grid(
    poses: np.ndarray,
    cell_size: float = CELL_SIZE,
    position_tolerance: float = 0.1,
    angle_tolerance: float = np.deg2rad(15),
    max_per_slot: int = MAX_PER_SLOT,
) -> tuple[np.ndarray, tuple[float, float]]:
    """Assign captures to grid slots the way A2C-VN compiled its dataset.

    A capture joins slot (cell, heading) when it lies within ``position_tolerance`` metres of the
    cell centre and ``angle_tolerance`` radians of the heading; each slot keeps its
    ``max_per_slot`` nearest captures (by distance, then angle), the rest are dropped.

    :param poses: (M, 3) x, y (m), yaw (rad) per capture.
    :returns: grid (X, Y, 4, K) int32 of capture row indices (-1 = empty) over the bounding box
        of the kept captures, and the world position (x, y) of its cell (0, 0).
    """
    cells = np.rint(poses[:, :2] / cell_size).astype(np.int64)
    distance = np.hypot(*(poses[:, :2] - cells * cell_size).T)
    quarter_turns = np.rint(poses[:, 2] / (np.pi / 2)).astype(np.int64)
    angle_error = np.abs(np.angle(np.exp(1j * (poses[:, 2] - quarter_turns * np.pi / 2))))
    kept = np.flatnonzero((distance <= position_tolerance + 1e-9) & (angle_error <= angle_tolerance + 1e-9))
    if kept.size == 0:
        raise ValueError(
            f"No capture lies within {position_tolerance} m and {np.rad2deg(angle_tolerance):.0f} degrees of a grid "
            "pose; check the pose columns (--frame) and the tolerances."
        )
    low = cells[kept].min(axis=0)
    grid_cells = cells[kept] - low
    headings = quarter_turns[kept] % N_HEADINGS
    shape = (*(grid_cells.max(axis=0) + 1), N_HEADINGS)
    slots = np.ravel_multi_index((grid_cells[:, 0], grid_cells[:, 1], headings), shape)
    order = np.lexsort((angle_error[kept], distance[kept], slots))
    sorted_slots = slots[order]
    first_of_slot = np.searchsorted(sorted_slots, sorted_slots, side="left")
    rank = np.arange(len(order)) - first_of_slot
    within = rank < max_per_slot
    grid = np.full((*shape, int(min(max_per_slot, rank.max() + 1))), -1, dtype=np.int32)
    grid.reshape(-1, grid.shape[-1])[sorted_slots[within], rank[within]] = kept[order[within]]
    return grid, (float(low[0] * cell_size), float(low[1] * cell_size))


def _read_image(path: Path, flags: int) -> np.ndarray:
    image = cv2.imread(os.fspath(path), flags)
    if image is None:
        raise FileNotFoundError(f"Cannot read capture image {os.fspath(path)!r} (missing or not an image).")
    return image


def import_raw_captures(
    folder: str | os.PathLike,
    output: str | os.PathLike,
    resolution: int = 84,
    frame: str = "map",
    position_tolerance: float = 0.1,
    angle_tolerance_deg: float = 15.0,
    max_per_slot: int = MAX_PER_SLOT,
    depth_units: str = "millimetres",
    overwrite: bool = False,
    progress: bool = True,
) -> Path:
    """Compile raw robot captures (``images/{i}.png``, ``depths/{i}.png``, ``info.txt``) into a file.

    Images of any size are resized to ``resolution`` x ``resolution`` (area interpolation for RGB,
    nearest for depth, which must be a single-channel PNG in ``depth_units``). Only the images
    that land in a slot are read. The raw folder is only read.

    :param frame: which logged pose bins the images: ``"map"`` (localised) or ``"odom"``.
    """
    folder = Path(folder).expanduser()
    check_number("position_tolerance", position_tolerance, 0)  # NaN would bin no capture, without a word why
    check_number("angle_tolerance_deg", angle_tolerance_deg, 0)
    check_writable(output, overwrite)
    if frame not in POSE_COLUMNS:
        raise ValueError(f"frame must be one of {sorted(POSE_COLUMNS)}, got {frame!r}.")
    log = read_capture_log(folder)
    grid, origin = bin_to_grid(log[:, POSE_COLUMNS[frame]], CELL_SIZE, position_tolerance,
                               np.deg2rad(angle_tolerance_deg), max_per_slot)
    rows = np.unique(grid[grid >= 0])
    renumber = np.full(len(log), -1, dtype=np.int32)
    renumber[rows] = np.arange(len(rows))
    images = np.empty((len(rows), resolution, resolution, 3), np.uint8)
    depths = np.empty((len(rows), resolution, resolution), np.uint16)
    for n, row in enumerate(tqdm(rows, desc=f"import {folder.name}", unit="image", disable=not progress)):
        capture = int(log[row, 0])
        rgb = cv2.cvtColor(_read_image(folder / "images" / f"{capture}.png", cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        images[n] = cv2.resize(rgb, (resolution, resolution), interpolation=cv2.INTER_AREA)
        depth_path = folder / "depths" / f"{capture}.png"
        depth = _read_image(depth_path, cv2.IMREAD_UNCHANGED)
        if depth.ndim != 2:
            raise ValueError(f"Depth image {os.fspath(depth_path)!r} has {depth.shape[2]} channels; expected one (16-bit depth).")
        depths[n] = cv2.resize(depth, (resolution, resolution), interpolation=cv2.INTER_NEAREST)
    positions = log[rows][:, 4:10].astype(np.float32)  # odometry x, y, yaw, then map x, y, yaw
    return write_dataset(
        output, np.where(grid >= 0, renumber[np.maximum(grid, 0)], -1), positions, images, depths,
        depth_units=depth_units, origin=origin, overwrite=overwrite,
        source=f"import of raw captures {folder.resolve()} ({frame} poses, {position_tolerance} m / {angle_tolerance_deg:g} deg)",
    )


# --- summary --------------------------------------------------------------------------------


@dataclass
class DatasetSummary:
    """What ``sb3-aux dataset info`` prints; ``pictures`` are the files it wrote."""

    path: Path
    source: str
    groups: list[str]
    cells_with_images: int
    usable_cells: int
    cells_by_headings: dict[int, int]
    """Number of cells with images for exactly 1, 2, 3 and 4 headings."""
    images: int
    images_per_slot: tuple[int, float, int]
    """Min, mean and max over slots that hold any image."""
    augmented_copies: int
    depth_range_m: tuple[float, float]
    """Smallest non-zero and largest depth in metres (zero = no reading)."""
    cell_size: float
    origin: tuple[float, float]
    confusable_views: tuple[float, float]
    """Share of the goal states' stored images, then of the other states', whose nearest other image
    in pixels shows a state outside their success region (:func:`~sb3_aux.envs.dataset_env.view_confusion`)."""
    pictures: list[Path]

    def __str__(self) -> str:
        low, mean, high = self.images_per_slot
        headings = ", ".join(f"{k}: {v}" for k, v in self.cells_by_headings.items())
        return "\n".join([
            f"dataset          {self.path}",
            f"source           {self.source}",
            f"resolutions      {', '.join(self.groups)}",
            f"cells            {self.cells_with_images} with images, {self.usable_cells} usable (all 4 headings)",
            f"headings/cell    {headings}",
            f"images           {self.images} ({low}-{high} per slot, mean {mean:.2f}); "
            f"{self.augmented_copies} stored augmentations each",
            f"depth            {self.depth_range_m[0]:.3f} - {self.depth_range_m[1]:.3f} m",
            f"grid             {self.cell_size} m cells, cell (0, 0) at {self.origin} m",
            f"confusable views {self.confusable_views[0]:.3f} of the goal states' images, {self.confusable_views[1]:.3f} "
            "of the others', are nearest in pixels to a view outside their success region",
            *(f"wrote            {picture}" for picture in self.pictures),
        ])


def _contact_sheet(data: NavDataset, max_cells: int = 6) -> np.ndarray:
    """(rows*H, 8*W, 3) uint8: for a few usable cells, the first RGB then depth of each heading."""
    usable = np.argwhere(data.usable_cells())
    picks = usable[np.linspace(0, len(usable) - 1, min(max_cells, len(usable))).round().astype(int)]
    depth_scale = data.depth_scale
    rows = []
    for i, j in picks:
        views = [data.images[data.grid[i, j, r, 0]] for r in range(N_HEADINGS)]
        metres = [data.depths[data.grid[i, j, r, 0]] * depth_scale for r in range(N_HEADINGS)]
        depth_pictures = [
            cv2.cvtColor(cv2.applyColorMap(np.uint8(np.clip(m / 5.0, 0, 1) * 255), cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB)
            for m in metres
        ]
        row = np.concatenate(views + depth_pictures, axis=1)
        cv2.putText(row, f"cell {i},{j}", (2, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (255, 255, 255), 1, cv2.LINE_AA)
        rows.append(row)
    return np.concatenate(rows, axis=0)


def _confusable_views(path: Path, resolution: int) -> tuple[float, float]:
    """:attr:`DatasetSummary.confusable_views` of the compiled file at ``path``."""
    prepared = prepared_dataset(path.resolve(), resolution)
    confusion = prepared.view_confusion
    images = np.array([len(indices) for indices in prepared.slot_images])
    is_goal = np.zeros(len(confusion), dtype=bool)
    is_goal[prepared.goal_states] = True
    return tuple(float(np.average(confusion[where], weights=images[where])) for where in (is_goal, ~is_goal))


def dataset_info(path: str | os.PathLike, output_dir: str | os.PathLike | None = ".") -> DatasetSummary:
    """Summarise a compiled file; save ``<name>_contact_sheet.png`` and ``<name>_occupancy.png``
    (RGB and depth of each heading for a few cells; the grid from above) into ``output_dir``
    (``None``: no pictures)."""
    path = Path(path).expanduser()
    if output_dir is not None and Path(output_dir).expanduser().exists() and not Path(output_dir).expanduser().is_dir():
        raise ValueError(f"the pictures' folder {output_dir} is a file: give a folder (--out-dir), new or existing")
    with open_dataset_file(path) as file:
        groups = resolution_groups(file)
    data = load_dataset(path)
    try:
        counts = data.slot_counts()
        covered = (counts > 0).sum(axis=-1)
        filled = counts[counts > 0]
        valid = data.depths[data.depths > 0]
        pictures = []
        if output_dir is not None:
            output_dir = Path(output_dir).expanduser()
            output_dir.mkdir(parents=True, exist_ok=True)
            occupancy, _ = coverage_map(covered, data.origin, data.cell_size)
            for suffix, picture in (("contact_sheet", _contact_sheet(data)), ("occupancy", occupancy)):
                pictures.append(output_dir / f"{path.stem}_{suffix}.png")
                with atomic_path(pictures[-1]) as temporary:
                    cv2.imwrite(os.fspath(temporary), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
        return DatasetSummary(
            path=path,
            source=data.source,
            groups=groups,
            cells_with_images=int((covered > 0).sum()),
            usable_cells=int(data.usable_cells().sum()),
            cells_by_headings={k: int((covered == k).sum()) for k in range(1, N_HEADINGS + 1)},
            images=data.n_images,
            images_per_slot=(int(filled.min()), float(filled.mean()), int(filled.max())),
            augmented_copies=0 if data.augmented_images is None else int(data.augmented_images.shape[1]),
            depth_range_m=(float(valid.min()) * data.depth_scale if valid.size else 0.0, float(data.depths.max()) * data.depth_scale),
            cell_size=data.cell_size,
            origin=data.origin,
            confusable_views=_confusable_views(path, int(groups[0].split("x")[0])),
            pictures=pictures,
        )
    finally:
        data.close()


