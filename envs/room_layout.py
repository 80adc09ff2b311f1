"""DMHouse's room (A2C-VN's simulator, the paper's Table 2) as a house layout of one room.

One room of 5 x 6 *room cells* (DMHouse's 1.12 m cells) with fixed wall, floor and ceiling
textures and light; 6-12 objects of 7 kinds (bedside table, chair, shoe cabinet, coat stand,
box, bookcase and, the seventh of our choice, a potted plant), each in its own cell along the
walls with its back to the wall. A kind looks the same in every layout, as DMHouse's models do,
so two objects of one kind differ only by where they stand. The goal poses face an object from
the room cell in front of it, as DMHouse takes its goal images. ``generate_room(seed)`` returns
the same room for the same seed on every machine (numpy only; the scene, lattice and map are
derived from it as for a house).

The agent's lattice is every environment's (0.2 m cells, 0.2 m steps, 90 degree turns), so the
room is 28 x 34 lattice cells, 5.5 x 6.7 m inside its walls: room cells of 1.10 x 1.12 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sb3_aux.envs import textures
from sb3_aux.envs.house_layout import (HouseLayout, Item, Material, Room, _Builder, _Furnisher,
                                       _place, _wall_boxes, chair, coat_stand, plant, shelf)
from sb3_aux.envs.lattice import CELL_SIZE, N_HEADINGS

ROOM_CELLS = (5, 6)
"""DMHouse's room in its cells, along x and y."""
LATTICE_SHAPE = (28, 34)
"""The room in lattice cells (0.2 m): the nearest whole numbers to 5 and 6 cells of 1.12 m."""
N_OBJECTS = (6, 12)
"""Fewest and most objects of a layout (DMHouse: 6-12)."""
WALL_SLOT, FLOOR_SLOT, CEILING_SLOT = textures.WALL_SLOTS[3], textures.FLOOR_SLOTS[2], textures.CEILING_SLOTS[0]
"""The room's fixed textures (DMHouse's room never changes; only its objects do)."""
LIGHT_DIRECTION = (0.6, 0.8, 2.0)


def bedside_table(rng, b: _Builder, w: float, d: float) -> None:
    body, handle = Material(slot=textures.WOOD_SLOTS[1]), Material(colour=5)
    b.box(-w / 2, 0, 0, w / 2, d, 0.58, body)
    b.box(-w / 2 - 0.02, -0.02, 0.58, w / 2 + 0.02, d + 0.02, 0.62, body)
    for z in (0.18, 0.42):  # two drawers
        b.box(-0.06, d, z, 0.06, d + 0.03, z + 0.03, handle)


def shoe_cabinet(rng, b: _Builder, w: float, d: float) -> None:
    body, trim = Material(colour=200), Material(colour=70)
    b.box(-w / 2, 0, 0.05, w / 2, d, 1.0, body)
    b.box(-w / 2, 0, 0, w / 2, d - 0.02, 0.05, trim)
    for z in (0.35, 0.68):  # the flaps' edges
        b.box(-w / 2 + 0.03, d, z, w / 2 - 0.03, d + 0.02, z + 0.03, trim)


def cardboard_box(rng, b: _Builder, w: float, d: float) -> None:
    cardboard, tape = Material(colour=135), Material(colour=140)
    b.box(-w / 2, 0, 0, w / 2, d, 0.5, cardboard)
    b.box(-0.04, -0.005, 0.49, 0.04, d + 0.005, 0.51, tape)


def bookcase(rng, b: _Builder, w: float, d: float) -> None:
    shelf(rng, b, w, d)


OBJECTS = {
    # kind -> (builder, width, depth) in metres, drawn with the kind's own generator: one look
    "bedside_table": (bedside_table, 0.5, 0.4),
    "chair": (chair, 0.45, 0.45),
    "shoe_cabinet": (shoe_cabinet, 0.9, 0.35),
    "coat_stand": (coat_stand, 0.4, 0.4),
    "box": (cardboard_box, 0.6, 0.5),
    "bookcase": (bookcase, 0.9, 0.35),
    "plant": (plant, 0.5, 0.5),
}


@dataclass
class RoomLayout(HouseLayout):
    """A house layout of DMHouse's room, with the goal pose of each object."""

    goal_poses: tuple[tuple[int, int, int], ...] = ()
    """(i, j, heading) per object, in :attr:`items` order: the lattice pose facing it from the room
    cell in front of it (every one of them usable)."""


def _object_builder(kind: str) -> _Builder:
    """The parts of ``kind`` in its local frame, the same every time (its generator is seeded by the kind)."""
    build, width, depth = OBJECTS[kind]
    builder = _Builder()
    build(np.random.default_rng([list(OBJECTS).index(kind), 0xD3]), builder, width, depth)
    return builder


def wall_cells() -> list[tuple[int, int, int]]:
    """(a, b, side) of every room cell along a wall, once per wall it touches (corners twice);
    sides as in house layouts: 0 west, 1 south, 2 east, 3 north."""
    columns, rows = ROOM_CELLS
    cells = []
    for a in range(columns):
        for b in range(rows):
            for side, touches in enumerate((a == 0, b == 0, a == columns - 1, b == rows - 1)):
                if touches:
                    cells.append((a, b, side))
    return cells


def generate_room(seed: int) -> RoomLayout:
    """The room of ``seed`` (an int >= 0): the same objects in the same cells on every call and machine."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"house_seed must be a non-negative int, got {seed!r}.")
    rng = np.random.default_rng([int(seed), 0xD3A0])
    width, depth = LATTICE_SHAPE
    room = Room(0, 0, width, depth, "room", wall_slot=WALL_SLOT, floor_slot=FLOOR_SLOT)
    walls = _wall_boxes([(0, 0, 0, depth), (0, width, 0, depth), (1, 0, 0, width), (1, depth, 0, width)], [])
    furnisher = _Furnisher(LATTICE_SHAPE, walls, [])
    x0, y0, x1, y1 = room.bounds
    cell_x, cell_y = (x1 - x0) / ROOM_CELLS[0], (y1 - y0) / ROOM_CELLS[1]
    candidates = wall_cells()
    taken: set[tuple[int, int]] = set()
    goal_poses = []
    n_objects = int(rng.integers(N_OBJECTS[0], N_OBJECTS[1] + 1))
    for index in rng.permutation(len(candidates)):
        a, b, side = candidates[index]
        if (a, b) in taken:
            continue
        kind = list(OBJECTS)[int(rng.integers(len(OBJECTS)))]
        _, w, d = OBJECTS[kind]
        centre = (x0 + (a + 0.5) * cell_x, y0 + (b + 0.5) * cell_y)
        wall = {0: x0 + 0.02, 1: y0 + 0.02, 2: x1 - 0.02, 3: y1 - 0.02}[side]
        anchor = (wall, centre[1]) if side in (0, 2) else (centre[0], wall)
        parts, footprint = _place(_object_builder(kind), side, anchor, w, d)
        # The goal: the lattice pose nearest the centre of the room cell in front, facing the wall.
        inward = {0: (cell_x, 0.0), 1: (0.0, cell_y), 2: (-cell_x, 0.0), 3: (0.0, -cell_y)}[side]
        goal = (round((centre[0] + inward[0]) / CELL_SIZE), round((centre[1] + inward[1]) / CELL_SIZE),
                (side + 2) % N_HEADINGS)
        before = (furnisher.free, list(furnisher.blocking), list(furnisher.items))
        if not furnisher.try_add(Item(kind, footprint, parts)):
            continue
        if not all(furnisher.free[i, j] for i, j, _ in (*goal_poses, goal)):  # it would block a goal pose
            furnisher.free, furnisher.blocking, furnisher.items = before
            continue
        taken.add((a, b))
        goal_poses.append(goal)
        if len(goal_poses) == n_objects:
            break
    return RoomLayout(
        seed=int(seed), shape=LATTICE_SHAPE, rooms=[room], walls=walls, doors=[], items=furnisher.items,
        ceiling_slot=CEILING_SLOT, door_frame=Material(colour=0), free=furnisher.free,
        light_direction=LIGHT_DIRECTION, goal_poses=tuple(goal_poses),
    )

