"""Read, validate and write compiled navigation datasets (A2C-VN's HDF5 layout, unchanged).

Layout (what A2C-VN's ``turtle_room_compiled.hdf5`` holds, and what :func:`write_dataset` writes):

============================== ======================== =========================================
key                            shape / dtype            meaning
============================== ======================== =========================================
``grid``                       (X, Y, 4, K) int32       image indices per cell (x, y) and heading
                                                        r; -1 marks an empty entry
``positions``                  (N, 6) float32           per image: odometry x, y, yaw, then map
                                                        x, y, yaw (metres, radians)
``{H}x{W}/images``             (N, H, W, 3) uint8       RGB
``{H}x{W}/depths``             (N, H, W) uint16/float   depth in ``depth_units``
``{H}x{W}/augmented_images``   (N, A, H, W, 3) uint8    optional: A augmented copies per image
``{H}x{W}/augmented_depths``   (N, A, H, W)             optional: the matching depths
============================== ======================== =========================================

Our own root attributes, which A2C-VN's reader ignores: ``format_version``, ``cell_size``
(metres), ``origin`` (world x, y in metres of cell (0, 0)), ``source`` (free text) and
``depth_units`` (``"millimetres"`` or ``"metres"``). A file without them (A2C-VN's) reads as
0.2 m cells, integer depths in millimetres (float depths in metres) and an origin estimated from
the stored map positions.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from sb3_aux.common.files import atomic_path
from sb3_aux.envs.lattice import CELL_SIZE, N_HEADINGS

FORMAT_VERSION = 1
DEPTH_UNITS = {"millimetres": 0.001, "metres": 1.0}
"""Accepted ``depth_units`` attribute values -> metres per stored unit."""
RESOLUTION_GROUP = re.compile(r"^(\d+)x(\d+)$")
MAX_GRID_CELLS = 500 * 500
"""Most grid cells a file may have (a 100 x 100 m floor at 0.2 m): a lattice of 1M states. Larger
grids are refused before they are read (a 4000 x 4000 grid would allocate gigabytes, then fail)."""
MAX_SLOTS = 64
"""Most stored images per cell and heading (A2C-VN's captures hold a few)."""


class DatasetFormatError(ValueError):
    """A dataset file that cannot be used; the message names the file, the problem and the fix."""

    def __init__(self, path: str | os.PathLike, problem: str):
        super().__init__(f"Dataset file {os.fspath(path)!r}: {problem}")
        self.problem = problem


@dataclass
class NavDataset:
    """A compiled dataset, checked, with the images of one resolution group in memory.

    ``augmented_images`` / ``augmented_depths`` stay h5py datasets (read per step, never loaded:
    A2C-VN's hold 100 copies per image, gigabytes); ``file`` is then kept open, read-only, and
    :meth:`close` closes it.
    """

    path: Path
    grid: np.ndarray
    """(X, Y, 4, K) int32 image indices, -1 = empty."""
    positions: np.ndarray
    """(N, 6) float32 odometry x, y, yaw, map x, y, yaw."""
    images: np.ndarray
    """(N, H, W, 3) uint8 RGB."""
    depths: np.ndarray
    """(N, H, W) raw stored depth; multiply by ``depth_scale`` for metres."""
    depth_scale: float
    """Metres per stored depth unit."""
    cell_size: float
    origin: tuple[float, float]
    """World x, y (m) of grid cell (0, 0)."""
    source: str
    group: str
    """The ``{H}x{W}`` group the images come from."""
    augmented_images: h5py.Dataset | None = None
    """(N, A, H, W, 3) uint8, lazily read, or None."""
    augmented_depths: h5py.Dataset | None = None
    """(N, A, H, W), lazily read, or None."""
    file: h5py.File | None = None

    @property
    def n_images(self) -> int:
        return len(self.images)

    def slot_counts(self) -> np.ndarray:
        """(X, Y, 4) number of images stored per cell and heading."""
        return (self.grid >= 0).sum(axis=-1)

    def usable_cells(self) -> np.ndarray:
        """(X, Y) bool: cells with at least one image for every heading (A2C-VN's rule)."""
        return (self.slot_counts() > 0).all(axis=-1)

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None
            self.augmented_images = self.augmented_depths = None


def resolution_groups(file: h5py.File) -> list[str]:
    """Names of the ``{H}x{W}`` groups in a file, largest first."""
    names = [name for name in file if RESOLUTION_GROUP.match(name) and isinstance(file[name], h5py.Group)]
    return sorted(names, key=lambda name: -int(RESOLUTION_GROUP.match(name).group(1)))


def open_dataset_file(path: str | os.PathLike) -> h5py.File:
    """Open a dataset file read-only, turning every way it can fail into one clear error."""
    path = Path(path).expanduser()
    if not path.exists():
        raise FileNotFoundError(
            f"Dataset file {os.fspath(path)!r} does not exist; pass the path of a compiled .hdf5 file "
            "(build one with `sb3-aux dataset capture` or `sb3-aux dataset import`)."
        )
    if path.is_dir():
        raise DatasetFormatError(
            path, "is a folder, not a compiled .hdf5 file (raw captures go through `sb3-aux dataset import`)."
        )
    if not h5py.is_hdf5(path):
        raise DatasetFormatError(path, "is not an HDF5 file; expected a compiled dataset (.hdf5).")
    try:
        return h5py.File(path, "r")
    except OSError as error:
        raise DatasetFormatError(
            path, f"cannot be opened ({error}); it is probably truncated or corrupt: download or build it again."
        ) from error


def _check_layout(file: h5py.File, path: Path, group: str) -> None:
    """Raise :class:`DatasetFormatError` unless ``file`` has A2C-VN's layout in ``group``."""

    def need(key: str) -> h5py.Dataset:
        if key not in file or not isinstance(file[key], h5py.Dataset):
            raise DatasetFormatError(path, f"has no dataset {key!r}; a compiled file needs 'grid', 'positions', "
                                           "'{H}x{W}/images' and '{H}x{W}/depths'.")
        return file[key]

    grid, positions = need("grid"), need("positions")
    images, depths = need(f"{group}/images"), need(f"{group}/depths")
    if grid.ndim != 4 or grid.shape[2] != N_HEADINGS or not np.issubdtype(grid.dtype, np.integer):
        raise DatasetFormatError(path, f"'grid' must be (X, Y, 4, K) integers, got {grid.shape} {grid.dtype}.")
    cells_x, cells_y, _, slots = grid.shape
    if cells_x * cells_y > MAX_GRID_CELLS or slots > MAX_SLOTS:
        raise DatasetFormatError(path, f"'grid' is {cells_x} x {cells_y} cells with {slots} images per heading: more "
                                       f"than the {MAX_GRID_CELLS:,} cells ({int(MAX_GRID_CELLS ** 0.5)} x "
                                       f"{int(MAX_GRID_CELLS ** 0.5)}) and {MAX_SLOTS} images a dataset may have. Crop "
                                       "the grid to the captured area (its empty rows and columns), or split the floor "
                                       "into several files.")
    if positions.ndim != 2 or positions.shape[1] != 6:
        raise DatasetFormatError(path, f"'positions' must be (N, 6), got {positions.shape}.")
    n = positions.shape[0]
    height, width = (int(side) for side in RESOLUTION_GROUP.match(group).groups())
    expected = {
        "images": ((n, height, width, 3), images),
        "depths": ((n, height, width), depths),
    }
    has_augmented = [key in file[group] for key in ("augmented_images", "augmented_depths")]
    if any(has_augmented) and not all(has_augmented):
        raise DatasetFormatError(path, f"'{group}' has only one of 'augmented_images' / 'augmented_depths'; both or neither.")
    if all(has_augmented):
        copies = file[f"{group}/augmented_images"].shape[1:2] or (0,)
        expected["augmented_images"] = ((n, copies[0], height, width, 3), file[f"{group}/augmented_images"])
        expected["augmented_depths"] = ((n, copies[0], height, width), file[f"{group}/augmented_depths"])
    for key, (shape, dataset) in expected.items():
        if dataset.shape != shape:
            raise DatasetFormatError(
                path, f"'{group}/{key}' has shape {dataset.shape}, but {n} positions and the group name need {shape}."
            )
    if images.dtype != np.uint8 or ("augmented_images" in expected and expected["augmented_images"][1].dtype != np.uint8):
        raise DatasetFormatError(path, f"'{group}' images must be uint8 RGB, got {images.dtype}.")
    if height != width:
        raise DatasetFormatError(path, f"group {group!r} holds {height}x{width} images; the environments show square "
                                       "images (side R, `resolution=R`): resize them to a square group such as '84x84'.")
    depth_dtype = depths.dtype
    if not (np.issubdtype(depth_dtype, np.floating) or (np.issubdtype(depth_dtype, np.unsignedinteger)
                                                        and depth_dtype.itemsize >= 2)):
        raise DatasetFormatError(path, f"'{group}/depths' are {depth_dtype}; depths must be uint16 or wider unsigned "
                                       "integers (millimetres, A2C-VN's) or floats (metres).")
    units = file.attrs.get("depth_units")
    if units is not None and str(units) not in DEPTH_UNITS:
        raise DatasetFormatError(path, f"attribute depth_units={units!r} is not one of {sorted(DEPTH_UNITS)}.")


def _check_grid(grid: np.ndarray, n_images: int, path: Path) -> None:
    if grid.size and (grid.min() < -1 or grid.max() >= n_images):
        raise DatasetFormatError(
            path, f"'grid' holds indices outside [-1, {n_images - 1}] (there are {n_images} images)."
        )
    if not (grid >= 0).any(axis=-1).all(axis=-1).any():
        raise DatasetFormatError(path, "no grid cell has images for all 4 headings, so no cell is usable.")


def _check_geometry(path: Path, grid: np.ndarray, positions: np.ndarray, cell_size: float, origin: object) -> None:
    """Refuse a cell size, origin or used image position that would place the cells nowhere."""
    if not (np.isfinite(cell_size) and cell_size > 0):
        raise DatasetFormatError(path, f"attribute cell_size={cell_size!r} must be a finite number of metres > 0 "
                                       f"(A2C-VN's grid: {CELL_SIZE}); at 0 every cell would be the goal's.")
    if origin is not None:
        values = np.asarray(origin, dtype=np.float64).ravel()
        if values.shape != (2,) or not np.isfinite(values).all():
            raise DatasetFormatError(path, f"attribute origin={origin!r} must be two finite numbers (x, y) in metres.")
    else:
        used = np.unique(grid[grid >= 0])
        bad = used[~np.isfinite(positions[used, 3:5]).all(axis=1)]
        if bad.size:
            raise DatasetFormatError(path, f"'positions' has non-finite map coordinates for {bad.size} image(s) the grid "
                                           f"uses (first: image {bad[0]}); without an 'origin' attribute they place the "
                                           "grid. Fix those rows, or store an 'origin' attribute.")


def _check_depths(path: Path, key: str, depths: np.ndarray) -> None:
    """Refuse NaN, infinite or negative depths: they would be regression targets and observations."""
    if np.issubdtype(depths.dtype, np.floating):
        bad = ~np.isfinite(depths) | (depths < 0)
        if bad.any():
            first = int(np.flatnonzero(bad.reshape(len(depths), -1).any(axis=1))[0])
            raise DatasetFormatError(path, f"'{key}' holds {int(bad.sum())} NaN, infinite or negative values (first in "
                                           f"image {first}); depths must be >= 0, with 0 for no reading.")


def _estimate_origin(grid: np.ndarray, positions: np.ndarray, cell_size: float) -> tuple[float, float]:
    """World (x, y) of cell (0, 0): the median offset between images' map positions and their cells."""
    filled = np.nonzero(grid >= 0)
    offsets = positions[grid[filled], 3:5] - np.stack(filled[:2], axis=1) * cell_size
    return tuple(float(v) for v in np.round(np.median(offsets, axis=0), 3))


def _depth_scale(file: h5py.File, depth_dtype: np.dtype) -> float:
    units = file.attrs.get("depth_units")
    if units is None:
        units = "millimetres" if np.issubdtype(depth_dtype, np.integer) else "metres"
    return DEPTH_UNITS[str(units)]


def load_dataset(
    path: str | os.PathLike, group: str | None = None, with_augmentations: bool = True
) -> NavDataset:
    """Check a compiled file and load ``grid``, ``positions`` and one group's images and depths.

    :param group: ``"{H}x{W}"`` group to read; default the largest in the file.
    :param with_augmentations: keep the file open and expose the stored augmented arrays lazily
        (when the file has them); otherwise the file is closed before returning.
    """
    path = Path(path).expanduser()
    file = open_dataset_file(path)
    try:
        groups = resolution_groups(file)
        if not groups:
            raise DatasetFormatError(path, "has no '{H}x{W}' image group (such as '84x84').")
        if group is None:
            group = groups[0]
        elif group not in groups:
            raise DatasetFormatError(path, f"has no group {group!r}; it has {groups}.")
        _check_layout(file, path, group)
        grid = file["grid"][()].astype(np.int32, copy=False)
        positions = file["positions"][()].astype(np.float32, copy=False)
        _check_grid(grid, len(positions), path)
        cell_size = float(file.attrs.get("cell_size", CELL_SIZE))
        origin = file.attrs.get("origin")
        _check_geometry(path, grid, positions, cell_size, origin)
        depths = file[f"{group}/depths"][()]
        _check_depths(path, f"{group}/depths", depths)
        dataset = NavDataset(
            path=path,
            grid=grid,
            positions=positions,
            images=file[f"{group}/images"][()],
            depths=depths,
            depth_scale=_depth_scale(file, file[f"{group}/depths"].dtype),
            cell_size=cell_size,
            origin=tuple(float(v) for v in origin) if origin is not None else _estimate_origin(grid, positions, cell_size),
            source=str(file.attrs.get("source", "unknown (no 'source' attribute; A2C-VN's format)")),
            group=group,
        )
        if with_augmentations and "augmented_images" in file[group]:
            dataset.augmented_images = file[f"{group}/augmented_images"]
            dataset.augmented_depths = file[f"{group}/augmented_depths"]
            dataset.file = file
    except (KeyError, OSError, TypeError) as error:
        file.close()
        raise DatasetFormatError(path, f"cannot be read ({error}); it is probably truncated or corrupt.") from error
    except BaseException:
        file.close()
        raise
    if dataset.file is None:
        file.close()
    return dataset


def check_writable(path: str | os.PathLike, overwrite: bool) -> Path:
    """``path`` as a Path; an existing file is an error unless ``overwrite`` (checked before long builds)."""
    path = Path(path).expanduser()
    if path.exists() and not overwrite:
        raise FileExistsError(f"Dataset file {os.fspath(path)!r} already exists; choose another path or pass overwrite=True.")
    return path


def write_dataset(
    path: str | os.PathLike,
    grid: np.ndarray,
    positions: np.ndarray,
    images: np.ndarray,
    depths: np.ndarray,
    *,
    augmented_images: np.ndarray | None = None,
    augmented_depths: np.ndarray | None = None,
    depth_units: str = "millimetres",
    cell_size: float = CELL_SIZE,
    origin: tuple[float, float] = (0.0, 0.0),
    source: str = "",
    overwrite: bool = False,
) -> Path:
    """Write a compiled dataset in A2C-VN's layout plus our attributes; returns the path.

    :param grid: (X, Y, 4, K) int image indices, -1 = empty.
    :param positions: (N, 6) odometry x, y, yaw, map x, y, yaw per image.
    :param images: (N, H, W, 3) uint8 RGB.
    :param depths: (N, H, W) depth in ``depth_units`` (uint16 millimetres like A2C-VN, or float metres).
    :param augmented_images: optional (N, A, H, W, 3) uint8; needs ``augmented_depths`` (N, A, H, W).
    :param overwrite: replace an existing file (otherwise an existing path is an error).

    The file is written beside ``path`` under a temporary name and moved into place when
    complete (:func:`~sb3_aux.common.files.atomic_path`), so a crash never leaves a truncated file
    under the real name. It is checked by reading it back with :func:`load_dataset` first.
    """
    path = check_writable(path, overwrite)
    if depth_units not in DEPTH_UNITS:
        raise ValueError(f"depth_units must be one of {sorted(DEPTH_UNITS)}, got {depth_units!r}.")
    if (augmented_images is None) != (augmented_depths is None):
        raise ValueError("Pass both augmented_images and augmented_depths, or neither.")
    images = np.asarray(images)
    if images.ndim != 4 or images.shape[-1] != 3 or images.dtype != np.uint8:
        raise ValueError(f"images must be (N, H, W, 3) uint8, got {images.shape} {images.dtype}.")
    height, width = images.shape[1:3]
    group = f"{height}x{width}"
    try:
        with atomic_path(path) as partial, h5py.File(partial, "w") as file:
            file.create_dataset("grid", data=np.asarray(grid, dtype=np.int32))
            file.create_dataset("positions", data=np.asarray(positions, dtype=np.float32))
            # Chunks of one image keep lazy per-step reads of augmented copies cheap.
            file.create_dataset(f"{group}/images", data=images, chunks=(1, height, width, 3))
            file.create_dataset(f"{group}/depths", data=np.asarray(depths), chunks=(1, height, width))
            if augmented_images is not None:
                file.create_dataset(f"{group}/augmented_images", data=augmented_images, chunks=(1, 1, height, width, 3))
                file.create_dataset(f"{group}/augmented_depths", data=augmented_depths, chunks=(1, 1, height, width))
            file.attrs.update(
                format_version=FORMAT_VERSION,
                cell_size=float(cell_size),
                origin=np.asarray(origin, dtype=np.float64),
                source=str(source),
                depth_units=depth_units,
            )
            file.close()
            load_dataset(partial, group=group, with_augmentations=False)
    except DatasetFormatError as error:
        raise ValueError(f"Cannot write dataset {os.fspath(path)!r}: {error.problem}") from None
    return path
