"""Dataset tools: import of raw captures and info."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from dataset_helpers import RESOLUTION, confuse_one_goal, write_a2cvn_file

from sb3_aux.cli import main as cli_main
from sb3_aux.envs.dataset_env import DatasetNavEnv, prepared_dataset, view_confusion
from sb3_aux.envs.dataset_format import load_dataset
from sb3_aux.envs.dataset_tools import dataset_info, import_raw_captures
from sb3_aux.envs.lattice import HEADING_YAWS

RAW_CELLS = [(i, j) for i in range(4) for j in range(3)]
"""World cells (i, j) at (i * 0.2 - 0.2, j * 0.2 + 0.4) m of the synthetic capture run."""
RAW_OFFSET = np.array([-0.2, 0.4])
CROWDED = ((1, 1), 0)
"""This slot gets 12 captures, more than the 10 kept."""


def colour_of(i: int, j: int, r: int) -> tuple[int, int, int]:
    return 20 + 50 * i, 20 + 60 * j, 20 + 60 * r


def write_raw_captures(folder, rng_seed: int = 0):
    """A raw capture folder like A2C-VN's collector writes: 640x480 PNGs, 16-bit depth PNGs, info.txt.

    Each slot gets 2 captures near the pose (the crowded one 12, at growing distances), plus two
    that must be dropped: one 0.127 m off the cell centre and one turned 30 degrees.
    Returns {capture id: (i, j, r, distance from the cell centre)} of the ones that must be kept.
    """
    rng = np.random.default_rng(rng_seed)
    (folder / "images").mkdir(parents=True)
    (folder / "depths").mkdir()
    lines, kept = [], {}

    def capture(i, j, r, offset, yaw_error):
        capture_id = len(lines)
        x, y = RAW_OFFSET + np.array([i, j]) * 0.2 + offset
        yaw = HEADING_YAWS[r] + yaw_error
        odom = (x + 0.5, y - 0.3, yaw)  # odometry drifts; the map pose is what places images
        lines.append(f"{capture_id} {i} {j} {r} {odom[0]:.4f} {odom[1]:.4f} {odom[2]:.4f} {x:.4f} {y:.4f} {yaw:.4f}")
        image = np.full((480, 640, 3), colour_of(i, j, r)[::-1], np.uint8)  # BGR on disk
        cv2.imwrite(str(folder / "images" / f"{capture_id}.png"), image)
        cv2.imwrite(str(folder / "depths" / f"{capture_id}.png"), np.full((480, 640), 1000 + 100 * i + r, np.uint16))
        return capture_id

    for i, j in RAW_CELLS:
        for r in range(4):
            count = 12 if ((i, j), r) == CROWDED else 2
            for n in range(count):
                distance = 0.005 * (n + 1) if count == 12 else rng.uniform(0.0, 0.06)
                angle = rng.uniform(0, 2 * np.pi)
                offset = distance * np.array([np.cos(angle), np.sin(angle)])
                capture_id = capture(i, j, r, offset, np.deg2rad(rng.uniform(-10, 10)))
                kept[capture_id] = (i, j, r, distance)
    capture(2, 1, 0, np.array([0.09, 0.09]), 0.0)
    capture(2, 1, 1, np.zeros(2), np.deg2rad(30))
    (folder / "info.txt").write_text("\n".join(lines) + "\n")
    return kept


def test_import_bins_raw_captures_like_a2cvn(tmp_path):
    raw = tmp_path / "raw"
    kept = write_raw_captures(raw)
    path = import_raw_captures(raw, tmp_path / "imported.hdf5", progress=False)
    data = load_dataset(path)
    assert data.grid.shape == (4, 3, 4, 10)
    assert data.origin == pytest.approx(tuple(RAW_OFFSET))
    assert data.images.shape[1:] == (84, 84, 3)
    assert data.n_images == len(kept) - 2  # the crowded slot keeps its 10 nearest of 12
    for i, j in RAW_CELLS:
        for r in range(4):
            slot = data.grid[i, j, r]
            assert (slot >= 0).sum() == (10 if ((i, j), r) == CROWDED else 2)
            for index in slot[slot >= 0]:
                assert tuple(data.images[index, 40, 40]) == colour_of(i, j, r)
                assert data.depths[index, 40, 40] == 1000 + 100 * i + r
                map_xy = data.positions[index, 3:5]
                assert np.hypot(*(map_xy - (RAW_OFFSET + np.array([i, j]) * 0.2))) <= 0.1
    # Nearest first: the crowded slot's entries have growing distance from the cell centre.
    (i, j), r = CROWDED
    centre = RAW_OFFSET + np.array([i, j]) * 0.2
    distances = np.hypot(*(data.positions[data.grid[i, j, r], 3:5] - centre).T)
    assert np.all(np.diff(distances) > 0) and distances[-1] < 0.055
    env = DatasetNavEnv(path, augment=False, verbose=0)
    assert env.graph.usable.all()


def test_import_errors_name_the_problem(tmp_path):
    raw = tmp_path / "raw"
    write_raw_captures(raw)
    with pytest.raises(FileNotFoundError, match="no info.txt"):
        import_raw_captures(tmp_path, tmp_path / "out.hdf5")
    log = (raw / "info.txt").read_text().splitlines()
    (raw / "info.txt").write_text("\n".join(log[:3] + ["7 0.1 0.2"] + log[3:]))
    with pytest.raises(ValueError, match="info.txt' line 4: expected 10 numbers"):
        import_raw_captures(raw, tmp_path / "out.hdf5")
    (raw / "info.txt").write_text("\n".join(log))
    (raw / "images" / "5.png").unlink()
    with pytest.raises(FileNotFoundError, match="5.png"):
        import_raw_captures(raw, tmp_path / "out.hdf5", progress=False)
    assert not (tmp_path / "out.hdf5").exists()


def test_info_summarises_and_saves_pictures(tmp_path):
    path = write_a2cvn_file(tmp_path / "a2cvn.hdf5")
    summary = dataset_info(path, tmp_path / "pictures")
    assert (summary.cells_with_images, summary.usable_cells) == (19, 18)
    assert summary.cells_by_headings == {1: 0, 2: 0, 3: 1, 4: 18}
    assert summary.images_per_slot[0] == 1 and summary.images_per_slot[2] == 3
    assert summary.groups == ["84x84"] and summary.augmented_copies == 0
    assert summary.depth_range_m == pytest.approx((1.0, 1.423))
    sheet, occupancy = (cv2.imread(str(p)) for p in summary.pictures)
    assert sheet.shape[1] == 8 * 84 and sheet.shape[0] % 84 == 0
    assert occupancy.shape[0] > 4 * 16 and occupancy.shape[1] > 5 * 16
    text = str(summary)
    assert "19 with images, 18 usable" in text and "1.000 - 1.423 m" in text
    assert "confusable views" in text and all(0.0 <= share <= 1.0 for share in summary.confusable_views)


def test_view_confusion_finds_a_goal_view_copied_from_a_wrong_place(tmp_path):
    path = write_a2cvn_file(tmp_path / "a2cvn.hdf5").resolve()
    data = prepared_dataset(path, RESOLUTION)
    goal, far = confuse_one_goal(path)
    after = view_confusion(prepared_dataset(path, RESOLUTION))
    assert after[goal] == 1.0
    assert after[far] == pytest.approx(1 / len(data.slot_images[far]))
    summary_shares = dataset_info(path, None).confusable_views
    goal_images = sum(len(data.slot_images[g]) for g in data.goal_states)
    assert summary_shares[0] > 0.0 and summary_shares[0] * goal_images == pytest.approx(
        sum(after[g] * len(data.slot_images[g]) for g in data.goal_states))


def test_cli_import_and_info(tmp_path, capsys):
    raw = tmp_path / "raw"
    write_raw_captures(raw)
    out = tmp_path / "cli.hdf5"
    assert cli_main(["dataset", "import", str(raw), "--out", str(out), "--resolution", "48"]) == 0
    assert cli_main(["dataset", "import", str(raw), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert cli_main(["dataset", "info", str(out), "--out-dir", str(tmp_path)]) == 0
    assert "48x48" in capsys.readouterr().out
    assert cli_main(["dataset", "info", str(tmp_path / "missing.hdf5")]) == 2
    assert "does not exist" in capsys.readouterr().err
