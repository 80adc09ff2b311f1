"""Procedural, seeded house layouts: rooms, doorways, corridors, furniture and wall decorations.

A layout is pure geometry (numpy only): the PyBullet scene, the lattice of free cells, the goal
candidates and the top-down map are all derived from it. ``generate_house(seed)`` returns the
same house for the same seed on every machine.

Coordinates: lattice cell (i, j) sits at world (0.2 i, 0.2 j) metres. Walls lie on the half-cell
lines between cells, so the cells next to a wall are blocked and the nearest free cell centre is
0.25 m from a wall surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sb3_aux.envs import textures
from sb3_aux.envs.lattice import CELL_SIZE, largest_component

N_STANDARD_HOUSES = 1_000_000
"""House seeds are ints in [0, N_STANDARD_HOUSES); seeds 0-99 are the evaluation set."""
EVALUATION_SEEDS = range(100)
AGENT_RADIUS = 0.18
WALL_THICKNESS = 0.1
WALL_HEIGHT = 2.5
DOOR_HEIGHT = 2.1
MIN_ROOM_CELLS = 12
CORRIDOR_CELLS = 6


@dataclass(frozen=True)
class Material:
    """A textured atlas slot (``colour is None``) or a flat palette colour."""

    slot: int = textures.PALETTE_SLOT
    colour: int | None = None


@dataclass(frozen=True)
class Part:
    """A solid primitive in world coordinates: ``shape`` is "box", "cylinder" or "sphere".

    ``half_extents`` are (hx, hy, hz) metres; a cylinder has radius hx and a sphere radius hx.
    """

    shape: str
    centre: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    material: Material


@dataclass
class Room:
    """Cells [i0, i1) x [j0, j1); the walls run on the half-cell lines around them."""

    i0: int
    j0: int
    i1: int
    j1: int
    kind: str
    wall_slot: int = 0
    floor_slot: int = 0

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the inner wall surfaces in metres."""
        inset = WALL_THICKNESS / 2
        return (
            (self.i0 - 0.5) * CELL_SIZE + inset,
            (self.j0 - 0.5) * CELL_SIZE + inset,
            (self.i1 - 0.5) * CELL_SIZE - inset,
            (self.j1 - 0.5) * CELL_SIZE - inset,
        )

    @property
    def area(self) -> int:
        return (self.i1 - self.i0) * (self.j1 - self.j0)


@dataclass
class Item:
    """A piece of furniture, a wall decoration or a mesh: its parts and its floor footprint."""

    kind: str
    footprint: tuple[float, float, float, float]
    parts: list[Part] = field(default_factory=list)
    blocks: bool = True
    mesh: str | None = None
    """pybullet_data file of a mesh item, drawn at ``mesh_pose`` (x, y, z, yaw, scale)."""
    mesh_pose: tuple[float, float, float, float, float] | None = None



@dataclass
class HouseLayout:
    seed: int
    shape: tuple[int, int]
    """(X, Y) cells of the lattice covering the house."""
    rooms: list[Room]
    walls: list[tuple[float, float, float, float]]
    """Wall footprints (x0, y0, x1, y1) in metres, full height, doorways cut out."""
    doors: list[tuple[float, float, float, float]]
    """Doorway openings (x0, y0, x1, y1) in metres."""
    items: list[Item]
    ceiling_slot: int
    door_frame: Material
    free: np.ndarray
    """(X, Y) bool: cells the agent can reach (one connected group)."""
    light_direction: tuple[float, float, float]

    def room_at(self, x: float, y: float) -> int | None:
        """Index of the room whose floor contains (x, y) metres, or None (walls, doorways, outside)."""
        for k, room in enumerate(self.rooms):
            x0, y0, x1, y1 = room.bounds
            if x0 <= x <= x1 and y0 <= y <= y1:
                return k
        return None

    def obstacles(self, kinds: str = "blocking") -> np.ndarray:
        """(M, 4) footprints: walls plus blocking items ("blocking"), or decorations ("decor")."""
        if kinds == "decor":
            boxes = [item.footprint for item in self.items if not item.blocks]
        else:
            boxes = self.walls + [item.footprint for item in self.items if item.blocks]
        return np.asarray(boxes, dtype=np.float64).reshape(-1, 4)


def inside_boxes(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N, M) whether each (N, 2) point lies inside each (M, 4) box."""
    px, py = points[:, :1], points[:, 1:]
    return (boxes[:, 0] <= px) & (px <= boxes[:, 2]) & (boxes[:, 1] <= py) & (py <= boxes[:, 3])


def clearance(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N,) distance in metres from each (N, 2) point to the nearest of the (M, 4) boxes."""
    if len(boxes) == 0:
        return np.full(len(points), np.inf)
    px, py = points[:, :1], points[:, 1:]
    dx = np.maximum(np.maximum(boxes[:, 0] - px, px - boxes[:, 2]), 0.0)
    dy = np.maximum(np.maximum(boxes[:, 1] - py, py - boxes[:, 3]), 0.0)
    return np.hypot(dx, dy).min(axis=1)


def _cell_points(shape: tuple[int, int]) -> np.ndarray:
    grid = np.stack(np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij"), axis=-1)
    return grid.reshape(-1, 2) * CELL_SIZE


def _free_cells(shape: tuple[int, int], boxes: np.ndarray) -> np.ndarray:
    return (clearance(_cell_points(shape), boxes) > AGENT_RADIUS).reshape(shape)


# --- floor plan --------------------------------------------------------------------------------
ROOM_KINDS = ("living", "bedroom", "kitchen", "office", "dining")


def _split_rooms(rng: np.random.Generator, width: int, depth: int, n_rooms: int) -> tuple[list[Room], list]:
    """Binary space partition; returns rooms and wall segments (axis, line, lo, hi) in cells.

    ``axis`` 0 is a wall on the line x = (line - 0.5) cells, running over y cells [lo, hi).
    """
    rooms = [Room(0, 0, width, depth, "room")]
    walls = [(0, 0, 0, depth), (0, width, 0, depth), (1, 0, 0, width), (1, depth, 0, width)]
    axis = 0 if width >= depth else 1
    span = width if axis == 0 else depth
    if n_rooms >= 4 and span >= 2 * MIN_ROOM_CELLS + CORRIDOR_CELLS and rng.random() < 0.6:
        # A corridor through the middle, across the longer side, with rooms on both sides.
        start = int(rng.integers(MIN_ROOM_CELLS, span - MIN_ROOM_CELLS - CORRIDOR_CELLS + 1))
        cuts = (start, start + CORRIDOR_CELLS)
        other = depth if axis == 0 else width
        bands = [(0, cuts[0]), cuts, (cuts[1], span)]
        rooms = []
        for lo, hi in bands:
            cells = (lo, 0, hi, other) if axis == 0 else (0, lo, other, hi)
            rooms.append(Room(*cells, "corridor" if (lo, hi) == cuts else "room"))
        walls += [(axis, cut, 0, other) for cut in cuts]
    while len(rooms) < n_rooms:
        splittable = [
            r for r in rooms if r.kind != "corridor" and max(r.i1 - r.i0, r.j1 - r.j0) >= 2 * MIN_ROOM_CELLS
        ]
        if not splittable:
            break
        room = max(splittable, key=lambda r: (r.area, r.i0, r.j0))
        axis = 0 if room.i1 - room.i0 >= room.j1 - room.j0 else 1
        lo, hi = (room.i0, room.i1) if axis == 0 else (room.j0, room.j1)
        cut = int(rng.integers(lo + MIN_ROOM_CELLS, hi - MIN_ROOM_CELLS + 1))
        rooms.remove(room)
        if axis == 0:
            rooms += [Room(room.i0, room.j0, cut, room.j1, "room"), Room(cut, room.j0, room.i1, room.j1, "room")]
            walls.append((0, cut, room.j0, room.j1))
        else:
            rooms += [Room(room.i0, room.j0, room.i1, cut, "room"), Room(room.i0, cut, room.i1, room.j1, "room")]
            walls.append((1, cut, room.i0, room.i1))
    return rooms, walls


def _shared_walls(rooms: list[Room]) -> list[tuple[int, int, int, int, int, int]]:
    """(room a, room b, axis, line, lo, hi) for every pair of rooms sharing a wall long enough for a door."""
    shared = []
    for a, ra in enumerate(rooms):
        for b, rb in enumerate(rooms[a + 1 :], start=a + 1):
            for axis, (a_lo, a_hi, b_lo, b_hi), (a_s, a_e, b_s, b_e) in (
                (0, (ra.i0, ra.i1, rb.i0, rb.i1), (ra.j0, ra.j1, rb.j0, rb.j1)),
                (1, (ra.j0, ra.j1, rb.j0, rb.j1), (ra.i0, ra.i1, rb.i0, rb.i1)),
            ):
                if a_hi == b_lo or b_hi == a_lo:
                    lo, hi = max(a_s, b_s), min(a_e, b_e)
                    if hi - lo >= 9:
                        shared.append((a, b, axis, a_hi if a_hi == b_lo else a_lo, lo, hi))
    return shared


def _choose_doors(rng: np.random.Generator, rooms: list[Room]) -> list[tuple[int, int, int, int]]:
    """A random spanning tree of the room adjacency plus a few loops: (axis, line, lo, hi) openings."""
    shared = _shared_walls(rooms)
    order = rng.permutation(len(shared))
    parent = list(range(len(rooms)))

    def root(k: int) -> int:
        while parent[k] != k:
            k = parent[k]
        return k

    doors = []
    for index in order:
        a, b, axis, line, lo, hi = shared[index]
        joins = root(a) != root(b)
        if joins or rng.random() < 0.25:
            parent[root(a)] = root(b)
            width = int(rng.integers(4, 6))
            start = int(rng.integers(lo + 2, hi - width - 1))
            doors.append((axis, line, start, start + width))
    if len({root(k) for k in range(len(rooms))}) != 1:
        raise RuntimeError("rooms are not all connected")  # cannot happen with the BSP above
    return doors


def _wall_boxes(walls: list, doors: list) -> list[tuple[float, float, float, float]]:
    """Cut the doorways out of the wall segments and turn them into footprints in metres."""
    boxes = []
    half = WALL_THICKNESS / 2
    for axis, line, lo, hi in walls:
        pieces = [(lo, hi)]
        for d_axis, d_line, d_lo, d_hi in doors:
            if d_axis == axis and d_line == line:
                pieces = [p for s, e in pieces for p in ((s, min(e, d_lo)), (max(s, d_hi), e)) if p[1] > p[0]]
        for s, e in pieces:
            c = (line - 0.5) * CELL_SIZE
            a, b = (s - 0.5) * CELL_SIZE, (e - 0.5) * CELL_SIZE
            # Segments that meet a perpendicular wall extend into it so the corners close.
            a -= half if s == lo else 0.0
            b += half if e == hi else 0.0
            boxes.append((c - half, a, c + half, b) if axis == 0 else (a, c - half, b, c + half))
    return boxes


def _door_boxes(doors: list) -> list[tuple[float, float, float, float]]:
    half = WALL_THICKNESS / 2
    boxes = []
    for axis, line, lo, hi in doors:
        c = (line - 0.5) * CELL_SIZE
        a, b = (lo - 0.5) * CELL_SIZE, (hi - 0.5) * CELL_SIZE
        boxes.append((c - half, a, c + half, b) if axis == 0 else (a, c - half, b, c + half))
    return boxes


# --- furniture ---------------------------------------------------------------------------------
class _Builder:
    """Parts of one item in its local frame: x across its width, y from the wall (0) into the room."""

    def __init__(self) -> None:
        self.parts: list[tuple[str, tuple, tuple, Material]] = []

    def box(self, x0, y0, z0, x1, y1, z1, material: Material) -> None:
        centre = ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
        self.parts.append(("box", centre, ((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2), material))

    def cylinder(self, x, y, z0, z1, radius, material: Material) -> None:
        self.parts.append(("cylinder", (x, y, (z0 + z1) / 2), (radius, radius, (z1 - z0) / 2), material))

    def sphere(self, x, y, z, radius, material: Material) -> None:
        self.parts.append(("sphere", (x, y, z), (radius, radius, radius), material))


def _colour(rng: np.random.Generator) -> Material:
    return Material(colour=int(rng.integers(textures.PALETTE_SIDE**2)))


def _wood(rng: np.random.Generator) -> Material:
    return Material(slot=int(rng.choice(textures.WOOD_SLOTS)))


def _legs(b: _Builder, w: float, d: float, h: float, thickness: float, material: Material) -> None:
    for x in (-w / 2 + thickness, w / 2 - thickness):
        for y in (thickness, d - thickness):
            b.box(x - thickness / 2, y - thickness / 2, 0, x + thickness / 2, y + thickness / 2, h, material)


def table(rng, b: _Builder, w: float, d: float) -> None:
    h, top = rng.uniform(0.7, 0.78), _wood(rng) if rng.random() < 0.6 else _colour(rng)
    b.box(-w / 2, 0, h - 0.04, w / 2, d, h, top)
    _legs(b, w, d, h - 0.04, 0.05, _colour(rng))


def chair(rng, b: _Builder, w: float, d: float) -> None:
    material = _wood(rng) if rng.random() < 0.5 else _colour(rng)
    seat = rng.uniform(0.42, 0.48)
    b.box(-w / 2, 0, seat - 0.05, w / 2, d, seat, material)
    b.box(-w / 2, 0, seat, w / 2, 0.05, seat + rng.uniform(0.35, 0.5), material)
    _legs(b, w, d, seat - 0.05, 0.035, material)


def bed(rng, b: _Builder, w: float, d: float) -> None:
    frame, linen = _wood(rng), _colour(rng)
    b.box(-w / 2, 0, 0, w / 2, d, 0.3, frame)
    b.box(-w / 2 + 0.03, 0.05, 0.3, w / 2 - 0.03, d - 0.03, 0.5, linen)
    b.box(-w / 2, 0, 0, w / 2, 0.06, rng.uniform(0.8, 1.1), frame)
    b.box(-w / 2 + 0.1, 0.1, 0.5, w / 2 - 0.1, 0.45, 0.62, _colour(rng))


def sofa(rng, b: _Builder, w: float, d: float) -> None:
    cover = _colour(rng) if rng.random() < 0.7 else Material(slot=textures.FABRIC_SLOT)
    b.box(-w / 2, 0, 0.08, w / 2, d, 0.42, cover)
    b.box(-w / 2, 0, 0.42, w / 2, 0.22, 0.85, cover)
    for x in (-w / 2, w / 2 - 0.18):
        b.box(x, 0, 0.42, x + 0.18, d, 0.62, cover)
    cushion = _colour(rng)
    b.box(-w / 2 + 0.2, 0.22, 0.42, w / 2 - 0.2, d - 0.05, 0.5, cushion)


def shelf(rng, b: _Builder, w: float, d: float) -> None:
    h, frame = rng.uniform(1.3, 2.0), _wood(rng) if rng.random() < 0.7 else _colour(rng)
    b.box(-w / 2, 0, 0, w / 2, 0.02, h, frame)
    for x in (-w / 2, w / 2 - 0.03):
        b.box(x, 0, 0, x + 0.03, d, h, frame)
    n_boards = int(rng.integers(3, 6))
    for k in range(n_boards + 1):
        z = k * (h - 0.03) / n_boards
        b.box(-w / 2, 0, z, w / 2, d, z + 0.03, frame)
        if k < n_boards and rng.random() < 0.8:
            x = -w / 2 + 0.05
            while x < w / 2 - 0.12:
                width = rng.uniform(0.03, 0.08)
                b.box(x, 0.03, z + 0.03, x + width, d - 0.03, z + rng.uniform(0.15, 0.28), _colour(rng))
                x += width + rng.uniform(0.0, 0.03)


def cabinet(rng, b: _Builder, w: float, d: float) -> None:
    h, body = rng.choice([rng.uniform(0.7, 1.0), rng.uniform(1.6, 2.1)]), _wood(rng)
    b.box(-w / 2, 0, 0, w / 2, d, h, body)
    handle = _colour(rng)
    n_doors = 2 if w > 0.7 else 1
    for k in range(n_doors):
        x = -w / 2 + (k + 0.5) * w / n_doors + (0.1 if k == 0 else -0.1) * (n_doors - 1)
        b.box(x - 0.015, d, h * 0.45, x + 0.015, d + 0.03, h * 0.6, handle)
    if n_doors == 2:
        b.box(-0.005, d, 0.02, 0.005, d + 0.01, h - 0.02, handle)


def counter(rng, b: _Builder, w: float, d: float) -> None:
    body, top = _colour(rng), _colour(rng)
    b.box(-w / 2, 0, 0, w / 2, d - 0.02, 0.86, body)
    b.box(-w / 2, 0, 0.86, w / 2, d, 0.9, top)
    for x in np.arange(-w / 2 + 0.3, w / 2, 0.6):
        b.box(x - 0.08, d - 0.02, 0.7, x + 0.08, d + 0.01, 0.73, top)


def fridge(rng, b: _Builder, w: float, d: float) -> None:
    shell = Material(colour=int(rng.choice([0, 1, 2, 3]) * 64 + int(rng.integers(16))))
    b.box(-w / 2, 0, 0, w / 2, d, rng.uniform(1.6, 1.9), shell)
    b.box(w / 2 - 0.1, d, 0.9, w / 2 - 0.07, d + 0.03, 1.4, _colour(rng))


def lamp(rng, b: _Builder, w: float, d: float) -> None:
    h, metal = rng.uniform(1.4, 1.8), _colour(rng)
    b.cylinder(0, d / 2, 0, 0.04, w / 2, metal)
    b.cylinder(0, d / 2, 0.04, h - 0.2, 0.02, metal)
    b.cylinder(0, d / 2, h - 0.3, h, w / 2, _colour(rng))


def plant(rng, b: _Builder, w: float, d: float) -> None:
    pot_h = rng.uniform(0.25, 0.45)
    b.cylinder(0, d / 2, 0, pot_h, w / 2 * 0.7, _colour(rng))
    green = Material(colour=int(rng.integers(textures.PALETTE_SIDE**2)))
    for _ in range(int(rng.integers(2, 5))):
        offset = rng.uniform(-0.3, 0.3, 2) * w
        b.sphere(offset[0], d / 2 + offset[1], pot_h + rng.uniform(0.15, 0.5), rng.uniform(0.12, 0.22), green)


def desk(rng, b: _Builder, w: float, d: float) -> None:
    table(rng, b, w, d)
    b.box(w / 2 - 0.4, 0.02, 0.0, w / 2 - 0.02, d - 0.02, 0.68, _wood(rng))
    b.box(-0.2, 0.05, 0.76, 0.2, 0.08, 1.05, Material(colour=0))


def tv_stand(rng, b: _Builder, w: float, d: float) -> None:
    b.box(-w / 2, 0, 0, w / 2, d, 0.5, _wood(rng))
    screen = w * rng.uniform(0.6, 0.9)
    b.box(-screen / 2, 0.1, 0.52, screen / 2, 0.14, 0.52 + screen * 0.58, Material(colour=0))


def crates(rng, b: _Builder, w: float, d: float) -> None:
    z = 0.0
    for _ in range(int(rng.integers(1, 4))):
        size = rng.uniform(0.7, 1.0)
        h = rng.uniform(0.25, 0.45)
        b.box(-w / 2 * size, 0, z, w / 2 * size, d * size, z + h, _wood(rng) if rng.random() < 0.5 else _colour(rng))
        z += h


def coat_stand(rng, b: _Builder, w: float, d: float) -> None:
    material = _wood(rng)
    b.cylinder(0, d / 2, 0, 0.03, w / 2, material)
    b.cylinder(0, d / 2, 0.03, 1.75, 0.025, material)
    for k in range(int(rng.integers(1, 4))):
        b.sphere(rng.uniform(-0.1, 0.1), d / 2 + rng.uniform(-0.1, 0.1), 1.45 - 0.15 * k, 0.13, _colour(rng))


# kind -> (builder, width range, depth range) in metres
FURNITURE = {
    "table": (table, (0.8, 1.5), (0.6, 0.9)),
    "chair": (chair, (0.4, 0.5), (0.4, 0.5)),
    "bed": (bed, (0.9, 1.6), (1.8, 2.1)),
    "sofa": (sofa, (1.3, 2.2), (0.8, 0.95)),
    "shelf": (shelf, (0.6, 1.2), (0.28, 0.4)),
    "cabinet": (cabinet, (0.5, 1.2), (0.4, 0.6)),
    "counter": (counter, (1.2, 2.4), (0.55, 0.65)),
    "fridge": (fridge, (0.6, 0.75), (0.6, 0.7)),
    "lamp": (lamp, (0.3, 0.45), (0.3, 0.45)),
    "plant": (plant, (0.35, 0.6), (0.35, 0.6)),
    "desk": (desk, (1.0, 1.5), (0.55, 0.75)),
    "tv_stand": (tv_stand, (0.9, 1.6), (0.4, 0.5)),
    "crates": (crates, (0.4, 0.7), (0.4, 0.6)),
    "coat_stand": (coat_stand, (0.35, 0.45), (0.35, 0.45)),
}
ROOM_FURNITURE = {
    "living": ("sofa", "tv_stand", "shelf", "plant", "lamp", "cabinet", "chair", "crates"),
    "bedroom": ("bed", "cabinet", "lamp", "plant", "shelf", "desk", "chair"),
    "kitchen": ("counter", "fridge", "cabinet", "table", "chair", "plant"),
    "office": ("desk", "shelf", "cabinet", "chair", "plant", "lamp", "crates"),
    "dining": ("table", "chair", "cabinet", "shelf", "plant", "lamp"),
    "corridor": ("plant", "coat_stand", "cabinet", "crates"),
}
MESHES = (
    # pybullet_data visual meshes: (file, scale, footprint half-size m)
    ("duck.obj", 2.5, 0.33),
    ("bunny.obj", 2.0, 0.25),
    ("soccerball.obj", 0.25, 0.25),
)


def _place(builder: _Builder, side: int, anchor: tuple[float, float], w: float, d: float) -> tuple[list[Part], tuple]:
    """Rotate an item's local parts so its back is on wall ``side`` at ``anchor`` (metres).

    Sides: 0 west wall (item faces +x), 1 south (+y), 2 east (-x), 3 north (-y).
    """
    ax, ay = anchor
    parts = []
    for shape, (lx, ly, lz), (hx, hy, hz), material in builder.parts:
        if side == 0:
            centre, half = (ax + ly, ay - lx, lz), (hy, hx, hz)
        elif side == 1:
            centre, half = (ax + lx, ay + ly, lz), (hx, hy, hz)
        elif side == 2:
            centre, half = (ax - ly, ay + lx, lz), (hy, hx, hz)
        else:
            centre, half = (ax - lx, ay - ly, lz), (hx, hy, hz)
        parts.append(Part(shape, centre, half, material))
    if side in (1, 3):
        y0, y1 = (ay, ay + d) if side == 1 else (ay - d, ay)
        footprint = (ax - w / 2, y0, ax + w / 2, y1)
    else:
        x0, x1 = (ax, ax + d) if side == 0 else (ax - d, ax)
        footprint = (x0, ay - w / 2, x1, ay + w / 2)
    return parts, footprint


def _overlaps(box: tuple, boxes: list, margin: float) -> bool:
    return any(
        box[0] < o[2] + margin and o[0] < box[2] + margin and box[1] < o[3] + margin and o[1] < box[3] + margin
        for o in boxes
    )


def _wall_anchor(rng: np.random.Generator, bounds: tuple, side: int, w: float, gap: float) -> tuple[float, float] | None:
    x0, y0, x1, y1 = bounds
    lo, hi = (y0, y1) if side in (0, 2) else (x0, x1)
    if hi - lo < w + 0.02:
        return None
    along = rng.uniform(lo + w / 2 + 0.01, hi - w / 2 - 0.01)
    wall = {0: x0 + gap, 1: y0 + gap, 2: x1 - gap, 3: y1 - gap}[side]
    return (wall, along) if side in (0, 2) else (along, wall)


class _Furnisher:
    """Places items one by one, keeping doorways clear and every free cell connected."""

    def __init__(self, shape: tuple[int, int], walls: list, doors: list):
        self.shape = shape
        self.points = _cell_points(shape)
        self.free = _free_cells(shape, np.asarray(walls))
        self.free = largest_component(self.free)
        self.blocking: list[tuple] = []
        self.keep_clear = [(d[0] - 0.9, d[1] - 0.9, d[2] + 0.9, d[3] + 0.9) for d in doors]
        self.items: list[Item] = []

    def try_add(self, item: Item, min_free_fraction: float = 0.5) -> bool:
        box = item.footprint
        if _overlaps(box, self.blocking, 0.05) or _overlaps(box, self.keep_clear, 0.0):
            return False
        if item.blocks:
            blocked = (clearance(self.points, np.asarray([box])) <= AGENT_RADIUS).reshape(self.shape)
            free = self.free & ~blocked
            component = largest_component(free)
            # Every free cell must stay reachable, and the item must not fill the room.
            if component.sum() != free.sum() or free.sum() < min_free_fraction * self.free.sum():
                return False
            self.free = free
            self.blocking.append(box)
        self.items.append(item)
        return True


def _furnish_room(rng: np.random.Generator, room: Room, furnisher: _Furnisher) -> None:
    bounds = room.bounds
    choices = ROOM_FURNITURE[room.kind]
    area_m2 = room.area * CELL_SIZE**2
    n_items = int(rng.integers(1, 3)) if room.kind == "corridor" else int(np.clip(area_m2 / 2.0, 3, 10))
    for _ in range(n_items):
        kind = choices[int(rng.integers(len(choices)))]
        build, widths, depths = FURNITURE[kind]
        w, d = rng.uniform(*widths), rng.uniform(*depths)
        builder = _Builder()
        build(rng, builder, w, d)
        for _attempt in range(16):
            side = int(rng.integers(4))
            anchor = _wall_anchor(rng, bounds, side, w, gap=0.02)
            if anchor is None:
                continue
            parts, footprint = _place(builder, side, anchor, w, d)
            if furnisher.try_add(Item(kind, footprint, parts)):
                break
    if room.kind in ("dining", "living", "kitchen") and rng.random() < 0.7:
        _centre_table(rng, room, furnisher)


def _centre_table(rng: np.random.Generator, room: Room, furnisher: _Furnisher) -> None:
    x0, y0, x1, y1 = room.bounds
    w, d = rng.uniform(0.8, 1.4), rng.uniform(0.6, 0.9)
    if x1 - x0 < w + 2.0 or y1 - y0 < d + 2.0:
        return
    builder = _Builder()
    table(rng, builder, w, d)
    centre = (rng.uniform(x0 + 1.0 + w / 2, x1 - 1.0 - w / 2), rng.uniform(y0 + 1.0 + d / 2, y1 - 1.0 - d / 2))
    parts, footprint = _place(builder, 1, (centre[0], centre[1] - d / 2), w, d)
    if not furnisher.try_add(Item("table", footprint, parts)):
        return
    builder = _Builder()
    chair(rng, builder, 0.45, 0.45)
    for side, (cx, cy) in ((1, (centre[0], footprint[3] + 0.06)), (3, (centre[0], footprint[1] - 0.06))):
        if rng.random() < 0.8:
            # A chair's back is at its "wall": put that wall on the far side, facing the table.
            wall = cy + 0.45 if side == 1 else cy - 0.45
            parts, chair_footprint = _place(builder, 3 if side == 1 else 1, (cx, wall), 0.45, 0.45)
            furnisher.try_add(Item("chair", chair_footprint, parts))


def _decorate(rng: np.random.Generator, room: Room, furnisher: _Furnisher, outer: tuple) -> None:
    """Pictures and windows on the walls: thin, non-blocking, distinctive goal targets."""
    x0, y0, x1, y1 = room.bounds
    for _ in range(int(rng.integers(1, 4)) if room.kind != "corridor" else 1):
        w = rng.uniform(0.4, 0.9)
        h = rng.uniform(0.35, 0.7)
        z0 = rng.uniform(0.75, 1.25)
        side = int(rng.integers(4))
        anchor = _wall_anchor(rng, room.bounds, side, w, gap=0.0)
        if anchor is None:
            continue
        on_outer_wall = {0: x0 - WALL_THICKNESS <= outer[0], 1: y0 - WALL_THICKNESS <= outer[1],
                         2: x1 + WALL_THICKNESS >= outer[2], 3: y1 + WALL_THICKNESS >= outer[3]}[side]
        is_window = on_outer_wall and rng.random() < 0.5
        slot = int(rng.choice(textures.WINDOW_SLOTS if is_window else textures.PAINTING_SLOTS))
        builder = _Builder()
        builder.box(-w / 2, 0, z0, w / 2, 0.03, z0 + h, Material(slot=slot))
        parts, footprint = _place(builder, side, anchor, w, 0.03)
        furnisher.try_add(Item("window" if is_window else "painting", footprint, parts, blocks=False))


def _add_meshes(rng: np.random.Generator, rooms: list[Room], furnisher: _Furnisher) -> None:
    for _ in range(int(rng.integers(1, 3))):
        name, scale, half = MESHES[int(rng.integers(len(MESHES)))]
        room = rooms[int(rng.integers(len(rooms)))]
        side = int(rng.integers(4))
        anchor = _wall_anchor(rng, room.bounds, side, 2 * half, gap=0.05)
        if anchor is None:
            continue
        _, footprint = _place(_Builder(), side, anchor, 2 * half, 2 * half)
        cx, cy = (footprint[0] + footprint[2]) / 2, (footprint[1] + footprint[3]) / 2
        item = Item(name, footprint, mesh=name, mesh_pose=(cx, cy, 0.0, rng.uniform(0, 2 * np.pi), scale))
        furnisher.try_add(item)


def generate_house(seed: int) -> HouseLayout:
    """The house of ``seed`` (an int >= 0): the same layout on every call and machine."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"house_seed must be a non-negative int, got {seed!r}.")
    rng = np.random.default_rng([int(seed), 0x5B3A])
    width, depth = int(rng.integers(26, 46)), int(rng.integers(22, 38))
    rooms, wall_segments = _split_rooms(rng, width, depth, n_rooms=int(rng.integers(2, 7)))
    kinds = [str(kind) for kind in rng.permutation(ROOM_KINDS)]
    for k, room in enumerate(r for r in rooms if r.kind != "corridor"):
        room.kind = kinds[k % len(kinds)]
    for room in rooms:
        room.wall_slot = int(rng.choice(textures.WALL_SLOTS))
        room.floor_slot = int(rng.choice(textures.FLOOR_SLOTS))
    doors = _choose_doors(rng, rooms)
    walls = _wall_boxes(wall_segments, doors)
    door_boxes = _door_boxes(doors)
    furnisher = _Furnisher((width, depth), walls, door_boxes)
    outer = (-0.5 * CELL_SIZE, -0.5 * CELL_SIZE, (width - 0.5) * CELL_SIZE, (depth - 0.5) * CELL_SIZE)
    for room in rooms:
        _furnish_room(rng, room, furnisher)
    for room in rooms:
        _decorate(rng, room, furnisher, outer)
    _add_meshes(rng, rooms, furnisher)
    azimuth = rng.uniform(0, 2 * np.pi)
    return HouseLayout(
        seed=int(seed),
        shape=(width, depth),
        rooms=rooms,
        walls=walls,
        doors=door_boxes,
        items=furnisher.items,
        ceiling_slot=int(rng.choice(textures.CEILING_SLOTS)),
        door_frame=_colour(rng),
        free=furnisher.free,
        light_direction=(float(np.cos(azimuth)), float(np.sin(azimuth)), 2.0),
    )
