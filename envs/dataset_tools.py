"""Build and inspect compiled datasets: import raw robot captures, capture a PyBullet house,
summarise a file, and the bundled default dataset (each also a ``sb3-aux dataset`` command).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from filelock import FileLock
from tqdm.auto import tqdm

from sb3_aux.envs.cache import cache_dir, source_digest
from sb3_aux.envs.dataset_env import coverage_map, prepared_dataset
from sb3_aux.envs.dataset_format import (
    NavDataset,
    check_writable,
    load_dataset,
    open_dataset_file,
    resolution_groups,
    write_dataset,
)
from sb3_aux.envs.lattice import CELL_SIZE, HEADING_YAWS, N_HEADINGS, largest_component

RAW_LOG = "info.txt"
RAW_COLUMNS = ("i", "nom_x", "nom_y", "nom_rot", "odom_x", "odom_y", "odom_yaw", "map_x", "map_y", "map_yaw")
"""One line of a raw capture log (A2C-VN's collector): image id, nominal, odometry and map poses."""
POSE_COLUMNS = {"map": slice(7, 10), "odom": slice(4, 7)}
"""Which pose of a log line places an image on the grid."""
MAX_PER_SLOT = 10
"""A2C-VN's K: images kept per cell and heading."""

DEFAULT_HOUSE_SEED = 4
"""The house the bundled default dataset is captured in (an evaluation-split house)."""
DEFAULT_MAX_CELLS = 250
"""The default dataset covers the house's largest room with at most this many reachable cells."""
DEFAULT_IMAGES_PER_POSE = 3
DEFAULT_CAPTURE_SEED = 0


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
                cv2.imwrite(os.fspath(pictures[-1]), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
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


# --- capture in a PyBullet house ----------------------------------------------------------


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
