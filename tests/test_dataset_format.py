"""The compiled HDF5 format: round trip, A2C-VN compatibility and every malformed-file case."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from dataset_helpers import write_a2cvn_file

from sb3_aux.envs.dataset_env import DatasetNavEnv
from sb3_aux.envs.dataset_format import FORMAT_VERSION, DatasetFormatError, load_dataset, write_dataset

A2CVN_KEYS = {"grid", "positions", "84x84", "84x84/images", "84x84/depths"}


def small_arrays(n_cells_x: int = 3, n_cells_y: int = 2, side: int = 40, seed: int = 0):
    rng = np.random.default_rng(seed)
    grid = np.full((n_cells_x, n_cells_y, 4, 2), -1, dtype=np.int32)
    n = n_cells_x * n_cells_y * 4
    grid[..., 0] = np.arange(n).reshape(n_cells_x, n_cells_y, 4)
    positions = rng.normal(size=(n, 6)).astype(np.float32)
    images = rng.integers(0, 256, (n, side, side, 3), dtype=np.uint8)
    depths = rng.integers(0, 6000, (n, side, side), dtype=np.uint16)
    return grid, positions, images, depths


def keys_of(path) -> set[str]:
    names = set()
    with h5py.File(path, "r") as file:
        file.visit(names.add)
    return names


def test_round_trip_keeps_arrays_and_attributes(tmp_path):
    grid, positions, images, depths = small_arrays()
    path = write_dataset(tmp_path / "d.hdf5", grid, positions, images, depths, origin=(1.5, -2.0), source="unit test")
    data = load_dataset(path)
    np.testing.assert_array_equal(data.grid, grid)
    np.testing.assert_array_equal(data.positions, positions)
    np.testing.assert_array_equal(data.images, images)
    np.testing.assert_array_equal(data.depths, depths)
    assert (data.group, data.source, data.origin) == ("40x40", "unit test", (1.5, -2.0))
    assert (data.cell_size, data.depth_scale) == (0.2, 0.001)
    assert data.augmented_images is None and data.file is None
    with h5py.File(path, "r") as file:
        assert file.attrs["format_version"] == FORMAT_VERSION and file.attrs["depth_units"] == "millimetres"
    assert [entry.name for entry in tmp_path.iterdir()] == ["d.hdf5"], "the temporary file is moved into place"


def test_a_writer_killed_mid_write_leaves_the_old_file_and_its_temporary_goes_next_time(tmp_path):
    grid, positions, images, depths = small_arrays()
    path = write_dataset(tmp_path / "d.hdf5", grid, positions, images, depths, source="first")
    code = ("import os, sys; import numpy as np; sys.path.insert(0, {tests!r}); from test_dataset_format import small_arrays; "
            "from sb3_aux.envs import dataset_format as f; import h5py; "
            "h5py.File.create_dataset = lambda *a, **k: os.kill(os.getpid(), 9); "  # dies in the middle of the write
            "f.write_dataset({path!r}, *small_arrays(), source='second', overwrite=True)")
    died = subprocess.run([sys.executable, "-c", code.format(tests=str(Path(__file__).parent), path=str(path))])
    assert died.returncode == -9
    left = [entry.name for entry in tmp_path.iterdir() if entry.name != "d.hdf5"]
    assert len(left) == 1 and left[0].startswith(".d.hdf5."), left  # SIGKILL cannot clean up after itself
    assert load_dataset(path).source == "first"  # the real name still holds the old, whole file
    write_dataset(path, grid, positions, images, depths, source="third", overwrite=True)
    assert [entry.name for entry in tmp_path.iterdir()] == ["d.hdf5"] and load_dataset(path).source == "third"


def test_written_file_has_exactly_a2cvn_keys_and_dtypes(tmp_path):
    grid, positions, images, depths = small_arrays(side=84)
    path = write_dataset(tmp_path / "d.hdf5", grid, positions, images, depths)
    assert keys_of(path) == A2CVN_KEYS
    with h5py.File(path, "r") as file:
        assert file["grid"].dtype == np.int32 and file["positions"].dtype == np.float32
        assert file["84x84/images"].dtype == np.uint8 and file["84x84/depths"].dtype == np.uint16


def test_round_trip_with_augmentations_reads_them_lazily(tmp_path):
    grid, positions, images, depths = small_arrays()
    augmented = np.repeat(images[:, None], 3, axis=1)
    path = write_dataset(tmp_path / "d.hdf5", grid, positions, images, depths,
                         augmented_images=augmented, augmented_depths=np.repeat(depths[:, None], 3, axis=1))
    data = load_dataset(path)
    assert isinstance(data.augmented_images, h5py.Dataset) and data.augmented_images.shape == (24, 3, 40, 40, 3)
    np.testing.assert_array_equal(data.augmented_images[5, 2], images[5])
    data.close()
    assert data.file is None


def test_float_depths_in_metres(tmp_path):
    grid, positions, images, depths = small_arrays()
    path = write_dataset(tmp_path / "d.hdf5", grid, positions, images, depths / 1000.0, depth_units="metres")
    assert load_dataset(path).depth_scale == 1.0


def test_a2cvn_file_without_our_attributes_reads_with_a2cvn_defaults(tmp_path):
    data = load_dataset(write_a2cvn_file(tmp_path / "turtle_room_compiled.hdf5"))
    assert data.cell_size == 0.2 and data.depth_scale == 0.001 and "A2C-VN" in data.source


def test_refuses_to_overwrite_unless_asked(tmp_path):
    arrays = small_arrays()
    path = write_dataset(tmp_path / "d.hdf5", *arrays)
    with pytest.raises(FileExistsError, match="overwrite=True"):
        write_dataset(path, *arrays)
    write_dataset(path, *small_arrays(seed=1), overwrite=True)
    np.testing.assert_array_equal(load_dataset(path).images, small_arrays(seed=1)[2])


def test_inconsistent_arrays_are_refused_before_anything_is_written(tmp_path):
    grid, positions, images, depths = small_arrays()
    with pytest.raises(ValueError, match="depths.*shape"):
        write_dataset(tmp_path / "d.hdf5", grid, positions, images, depths[:-1])
    assert list(tmp_path.iterdir()) == []


def test_reading_never_modifies_the_file(tmp_path):
    path = write_a2cvn_file(tmp_path / "a.hdf5")
    before = (path.read_bytes(), path.stat().st_mtime_ns)
    env = DatasetNavEnv(path, augment=True, verbose=0)
    env.reset(seed=0)
    for action in range(4):
        env.step(action)
    env.close()
    assert (path.read_bytes(), path.stat().st_mtime_ns) == before


# --- malformed files: one clear error naming the file and the problem ------------------------


def make_valid(tmp_path):
    return write_a2cvn_file(tmp_path / "broken.hdf5")


def edit(path, change):
    with h5py.File(path, "r+") as file:
        change(file)
    return path


def replace(key, data):
    def change(file):
        del file[key]
        file[key] = data

    return change


def replace_lazily(key, shape):
    """A change replacing ``key`` by an int32 dataset of ``shape`` full of -1 that costs no memory to write."""
    def change(file):
        del file[key]
        file.create_dataset(key, shape=shape, dtype=np.int32, fillvalue=-1, chunks=True, compression="gzip")

    return change


MALFORMED = {
    "missing grid": (lambda f: f.__delitem__("grid"), "no dataset 'grid'"),
    "missing positions": (lambda f: f.__delitem__("positions"), "no dataset 'positions'"),
    "missing images": (lambda f: f.__delitem__("84x84/images"), "no dataset '84x84/images'"),
    "missing depths": (lambda f: f.__delitem__("84x84/depths"), "no dataset '84x84/depths'"),
    "no image group": (lambda f: f.__delitem__("84x84"), "no '{H}x{W}' image group"),
    "grid not 4-D": (replace("grid", np.zeros((5, 4, 4), np.int32)), "'grid' must be"),
    "grid with 3 headings": (replace("grid", np.zeros((5, 4, 3, 3), np.int32)), "'grid' must be"),
    "positions with 3 columns": (replace("positions", np.zeros((10, 3), np.float32)), "'positions' must be"),
    "fewer images than positions": (
        lambda f: replace("84x84/images", f["84x84/images"][:-1])(f), "'84x84/images' has shape"),
    "depths of another size": (
        lambda f: replace("84x84/depths", f["84x84/depths"][:, :42])(f), "'84x84/depths' has shape"),
    "images not uint8": (
        lambda f: replace("84x84/images", f["84x84/images"][()].astype(np.float32))(f), "must be uint8"),
    "index beyond the images": (
        lambda f: f["grid"].__setitem__((0, 0, 0, 0), len(f["positions"])), "indices outside"),
    "no usable cell": (lambda f: f["grid"].__setitem__((slice(None), slice(None), 3), -1), "no grid cell"),
    "half the augmentations": (
        lambda f: f.create_dataset("84x84/augmented_images", data=np.zeros((1,), np.uint8)), "only one of"),
    "augmentations of another count": (
        lambda f: [f.create_dataset("84x84/augmented_images", data=np.zeros((len(f["positions"]), 2, 84, 84, 3), np.uint8)),
                   f.create_dataset("84x84/augmented_depths", data=np.zeros((len(f["positions"]), 3, 84, 84), np.uint16))],
        "'84x84/augmented_depths' has shape"),
    "unknown depth units": (lambda f: f.attrs.__setitem__("depth_units", "feet"), "depth_units='feet'"),
    "images not square": (lambda f: [f.move("84x84", "84x40"), replace("84x40/images", f["84x40/images"][:, :, :40])(f),
                                     replace("84x40/depths", f["84x40/depths"][:, :, :40])(f)],
                          "group '84x40' holds 84x40 images; the environments show square images"),
    "depths int8": (lambda f: replace("84x84/depths", f["84x84/depths"][()].astype(np.int8))(f),
                    "depths must be uint16 or wider unsigned integers (millimetres, A2C-VN's) or floats (metres)"),
    "depths NaN": (lambda f: replace("84x84/depths", _with(f["84x84/depths"][()].astype(np.float32), (3, 5, 5), np.nan))(f),
                   "'84x84/depths' holds 1 NaN, infinite or negative values (first in image 3)"),
    "depths negative": (lambda f: replace("84x84/depths", _with(f["84x84/depths"][()].astype(np.float32), (0, 0, 0), -1.0))(f),
                        "depths must be >= 0, with 0 for no reading"),
    "cell size 0": (lambda f: f.attrs.__setitem__("cell_size", 0.0), "cell_size=0.0 must be a finite number of metres > 0"),
    "cell size NaN": (lambda f: f.attrs.__setitem__("cell_size", np.nan), "cell_size=nan must be a finite number"),
    "origin NaN": (lambda f: f.attrs.__setitem__("origin", [0.0, np.nan]), "must be two finite numbers (x, y) in metres"),
    "positions NaN": (lambda f: f["positions"].__setitem__((int(f["grid"][0, 0, 0, 0]), 3), np.nan),
                      "'positions' has non-finite map coordinates for 1 image(s) the grid uses"),
    # 4000 x 4000 cells: 256 MB of indices, never read (stored chunked and compressed, a few kB on disk).
    "grid of 4000 x 4000 cells": (replace_lazily("grid", (4000, 4000, 4, 1)), "'grid' is 4000 x 4000 cells with 1 images "
                                  "per heading: more than the 250,000 cells (500 x 500)"),
    "grid of 100 images per heading": (replace_lazily("grid", (5, 4, 4, 100)), "more than the 250,000 cells (500 x 500) "
                                       "and 64 images a dataset may have"),
}


def _with(array: np.ndarray, index: tuple, value: float) -> np.ndarray:
    array[index] = value
    return array


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_file_gets_one_clear_error(tmp_path, case):
    change, problem = MALFORMED[case]
    path = edit(make_valid(tmp_path), change)
    for load in (load_dataset, lambda p: DatasetNavEnv(p, verbose=0)):
        with pytest.raises(DatasetFormatError) as error:
            load(path)
        assert str(path) in str(error.value) and problem in str(error.value)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.hdf5"
    for load in (load_dataset, lambda p: DatasetNavEnv(p, verbose=0)):
        with pytest.raises(FileNotFoundError, match="nowhere.hdf5.*does not exist"):
            load(path)


def test_folder_instead_of_file(tmp_path):
    with pytest.raises(DatasetFormatError, match="is a folder"):
        DatasetNavEnv(tmp_path, verbose=0)


def test_not_hdf5(tmp_path):
    path = tmp_path / "notes.hdf5"
    path.write_text("grid positions images depths\n")
    with pytest.raises(DatasetFormatError, match="notes.hdf5.*is not an HDF5 file"):
        load_dataset(path)


@pytest.mark.parametrize("keep", [0.5, 0.98])
def test_truncated_file(tmp_path, keep):
    path = make_valid(tmp_path)
    truncated = tmp_path / "truncated.hdf5"
    shutil.copy(path, truncated)
    os.truncate(truncated, int(truncated.stat().st_size * keep))
    with pytest.raises(DatasetFormatError, match="truncated.hdf5.*truncated or corrupt"):
        load_dataset(truncated)
