"""``sb3-aux dataset capture | import | info``: build and inspect compiled datasets."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from sb3_aux.envs.dataset_format import DEPTH_UNITS
from sb3_aux.envs.dataset_tools import MAX_PER_SLOT, POSE_COLUMNS, dataset_info, import_raw_captures
from sb3_aux.envs.house_capture import DEFAULT_CAPTURE_SEED, DEFAULT_IMAGES_PER_POSE, capture_house


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    dataset = subparsers.add_parser("dataset", help="build and inspect datasets for VisNav-Real-v0")
    commands = dataset.add_subparsers(dest="dataset_command", required=True)

    capture = commands.add_parser("capture", help="render a generated house at every reachable lattice pose")
    capture.add_argument("--house-seed", type=int, required=True, help="house of the generator (0-99: evaluation houses)")
    capture.add_argument("--room", type=int, default=None, help="capture only this room (default: the whole house)")
    capture.add_argument("--out", required=True, help="compiled .hdf5 file to write")
    capture.add_argument("--resolution", type=int, default=84, help="image side in pixels (default 84)")
    capture.add_argument("--images-per-pose", type=int, default=DEFAULT_IMAGES_PER_POSE,
                         help=f"jittered views per cell and heading (default {DEFAULT_IMAGES_PER_POSE})")
    capture.add_argument("--position-jitter", type=float, default=0.04, help="metres per axis, uniform (default 0.04)")
    capture.add_argument("--yaw-jitter", type=float, default=5.0, help="degrees, uniform (default 5)")
    capture.add_argument("--seed", type=int, default=DEFAULT_CAPTURE_SEED, help="seed of the jitter")
    capture.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    capture.set_defaults(handler=run_capture)

    raw = commands.add_parser("import", help="compile raw robot captures (images/, depths/, info.txt)")
    raw.add_argument("folder", help="folder with images/{i}.png, depths/{i}.png and info.txt")
    raw.add_argument("--out", required=True, help="compiled .hdf5 file to write")
    raw.add_argument("--resolution", type=int, default=84, help="image side in pixels (default 84)")
    raw.add_argument("--frame", choices=sorted(POSE_COLUMNS), default="map", help="pose that places images (default map)")
    raw.add_argument("--position-tolerance", type=float, default=0.1, help="metres from a cell centre (default 0.1)")
    raw.add_argument("--angle-tolerance", type=float, default=15.0, help="degrees from a heading (default 15)")
    raw.add_argument("--max-per-slot", type=int, default=MAX_PER_SLOT,
                     help=f"images kept per cell and heading (default {MAX_PER_SLOT})")
    raw.add_argument("--depth-units", choices=sorted(DEPTH_UNITS), default="millimetres", help="units of the depth PNGs")
    raw.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    raw.set_defaults(handler=run_import)

    info = commands.add_parser("info", help="summarise a compiled file and save a contact sheet and occupancy map")
    info.add_argument("path", help="compiled .hdf5 file")
    info.add_argument("--out-dir", default=".", help="folder for the two PNG pictures (default: here)")
    info.set_defaults(handler=run_info)


def _build(build: Callable[[], Path]) -> int:
    """Run a builder and report the file; an existing output is a usage error, not a traceback."""
    try:
        path = build()
    except FileExistsError as error:
        raise ValueError(f"{error} (on the command line: --overwrite)") from None
    print(f"wrote {path}")
    return 0


def run_capture(args: argparse.Namespace) -> int:
    return _build(lambda: capture_house(
        args.out, args.house_seed, room=args.room, resolution=args.resolution, images_per_pose=args.images_per_pose,
        position_jitter=args.position_jitter, yaw_jitter_deg=args.yaw_jitter, seed=args.seed, overwrite=args.overwrite,
    ))


def run_import(args: argparse.Namespace) -> int:
    return _build(lambda: import_raw_captures(
        args.folder, args.out, resolution=args.resolution, frame=args.frame,
        position_tolerance=args.position_tolerance, angle_tolerance_deg=args.angle_tolerance,
        max_per_slot=args.max_per_slot, depth_units=args.depth_units, overwrite=args.overwrite,
    ))


def run_info(args: argparse.Namespace) -> int:
    print(dataset_info(args.path, args.out_dir))
    return 0
