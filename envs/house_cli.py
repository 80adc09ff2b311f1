"""``sb3-aux house show``: save a top-down picture of a generated house."""

from __future__ import annotations

import argparse

import cv2

from sb3_aux.common.files import atomic_path
from sb3_aux.envs.house_env import HouseNavEnv
from sb3_aux.envs.house_map import draw_house


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    house = subparsers.add_parser("house", help="look at the generated houses")
    commands = house.add_subparsers(dest="house_command", required=True)
    show = commands.add_parser("show", help="save a top-down map of a house, optionally with an episode drawn on it")
    show.add_argument("--seed", type=int, required=True, help="house seed (0-99: the evaluation houses)")
    show.add_argument("--out", required=True, help="PNG file to write")
    show.add_argument(
        "--episode", type=int, default=None, metavar="EPISODE_SEED",
        help="also draw the shortest-path agent's trajectory for the episode with this seed",
    )
    show.set_defaults(handler=show_house)


def show_house(args: argparse.Namespace) -> int:
    env = HouseNavEnv(house_seed=args.seed)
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
    finally:
        env.close()
    with atomic_path(args.out) as temporary:
        if not cv2.imwrite(str(temporary), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR)):
            raise ValueError(f"could not write {args.out!r}: use a writable path ending in .png")
    print(f"house {args.seed}: {len(env.layout.rooms)} rooms, {int(env.layout.free.sum())} free cells -> {args.out}")
    return 0
