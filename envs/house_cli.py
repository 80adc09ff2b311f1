"""``sb3-aux house show``: save a top-down picture of a generated house, or of a layout of
DMHouse's room beside the first-person views from its goal poses (``--room``)."""

from __future__ import annotations

import argparse

import cv2
import numpy as np

from sb3_aux.common.files import atomic_path
from sb3_aux.envs.house_env import HouseNavEnv
from sb3_aux.envs.house_map import draw_house
from sb3_aux.envs.room_env import RoomNavEnv

ROOM_VIEWS = 4
"""First-person views beside a room's map: its first goal poses'."""


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    house = subparsers.add_parser("house", help="look at the generated houses")
    commands = house.add_subparsers(dest="house_command", required=True)
    show = commands.add_parser("show", help="save a top-down map of a house, optionally with an episode drawn on it")
    show.add_argument("--seed", type=int, required=True, help="house seed (0-99: the evaluation houses)")
    show.add_argument("--room", action="store_true",
                      help="a layout of DMHouse's room (VisNav-Room-v0) instead, with the first-person views from "
                           f"its first {ROOM_VIEWS} goal poses (the goal images) to the right of the map")
    show.add_argument("--out", required=True, help="PNG file to write")
    show.add_argument(
        "--episode", type=int, default=None, metavar="EPISODE_SEED",
        help="also draw the shortest-path agent's trajectory for the episode with this seed",
    )
    show.set_defaults(handler=show_house)


def show_house(args: argparse.Namespace) -> int:
    env = (RoomNavEnv if args.room else HouseNavEnv)(house_seed=args.seed)
    try:
        if args.episode is None:
            picture = draw_house(env.layout)
        else:
            env.reset(seed=args.episode)
            done = False
            while not done:
                _, _, terminated, truncated, _ = env.step(env.shortest_path_action())
                done = terminated or truncated
            picture = env.top_down_map()
        if args.room:
            picture = np.hstack([picture, goal_views(env, picture.shape[0])])
    finally:
        env.close()
    with atomic_path(args.out) as temporary:
        if not cv2.imwrite(str(temporary), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR)):
            raise ValueError(f"could not write {args.out!r}: use a writable path ending in .png")
    print(f"house {args.seed}: {len(env.layout.rooms)} rooms, {int(env.layout.free.sum())} free cells -> {args.out}")
    return 0


def goal_views(env: RoomNavEnv, height: int) -> np.ndarray:
    """(height, w, 3) uint8: the goal images of the first :data:`ROOM_VIEWS` goal poses, in two
    columns, each scaled to half of ``height`` (nearest neighbour: the pixels the agent sees)."""
    side = height // 2
    views = [cv2.resize(env._view(int(state))[0].transpose(1, 2, 0), (side, side), interpolation=cv2.INTER_NEAREST)
             for state in env.goal_candidates[:ROOM_VIEWS]]
    views += [np.full((side, side, 3), 255, np.uint8)] * (ROOM_VIEWS - len(views))
    columns = [np.vstack(views[k:k + 2]) for k in range(0, ROOM_VIEWS, 2)]
    return np.pad(np.hstack(columns), ((0, height - 2 * side), (0, 0), (0, 0)), constant_values=255)
