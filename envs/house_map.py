"""Top-down pictures: a house's floor plan, and an agent's episode drawn on any lattice map."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from sb3_aux.envs import textures
from sb3_aux.envs.house_layout import HouseLayout
from sb3_aux.envs.lattice import HEADING_STEPS, LatticeGraph

PIXELS_PER_METRE = 40


class MapFrame:
    """World metres -> picture pixels for a picture covering ``bounds`` (x0, y0, x1, y1); y points up."""

    def __init__(self, bounds: tuple[float, float, float, float], pixels_per_metre: float = PIXELS_PER_METRE):
        self.x0, self.y0, self.x1, self.y1 = bounds
        self.scale = pixels_per_metre
        self.size = (int(np.ceil((self.y1 - self.y0) * self.scale)), int(np.ceil((self.x1 - self.x0) * self.scale)))

    def pixel(self, x: float, y: float) -> tuple[int, int]:
        return int(round((x - self.x0) * self.scale)), int(round((self.y1 - y) * self.scale))

    def rectangle(self, image: np.ndarray, box: Sequence[float], colour, thickness: int = -1) -> None:
        cv2.rectangle(image, self.pixel(box[0], box[3]), self.pixel(box[2], box[1]), colour, thickness)


def house_frame(layout: HouseLayout) -> MapFrame:
    width, depth = layout.shape
    return MapFrame((-0.3, -0.3, (width - 0.7) * 0.2 + 0.2, (depth - 0.7) * 0.2 + 0.2))


def draw_house(layout: HouseLayout, frame: MapFrame | None = None) -> np.ndarray:
    """(h, w, 3) uint8 RGB floor plan: room floors, walls, furniture, decorations, reachable cells."""
    frame = frame or house_frame(layout)
    atlas = textures.cached_atlas()
    image = np.full((*frame.size, 3), 255, np.uint8)
    for room in layout.rooms:
        frame.rectangle(image, room.bounds, textures.slot_mean_colour(atlas, room.floor_slot))
    for door in layout.doors:
        frame.rectangle(image, door, (200, 200, 200))
    for item in layout.items:
        material = item.parts[0].material if item.parts else None
        if material is None:
            colour = (230, 160, 40)
        elif material.colour is not None:
            colour = textures.palette_colour(atlas, material.colour)
        else:
            colour = textures.slot_mean_colour(atlas, material.slot)
        frame.rectangle(image, item.footprint, colour)
        frame.rectangle(image, item.footprint, (40, 40, 40), 1)
    for wall in layout.walls:
        frame.rectangle(image, wall, (20, 20, 20))
    for i, j in np.argwhere(layout.free):
        cv2.circle(image, frame.pixel(i * 0.2, j * 0.2), 1, (120, 120, 120), -1)
    return image


def draw_episode(
    image: np.ndarray, frame: MapFrame, graph: LatticeGraph, trajectory: Sequence[int], goal_state: int | None
) -> np.ndarray:
    """Draw a path (blue), the agent (red arrow) and the goal (green arrow) on a copy of ``image``."""
    image = image.copy()
    if len(trajectory) > 1:
        points = np.array([frame.pixel(*graph.positions(s)) for s in trajectory], np.int32)
        cv2.polylines(image, [points], False, (40, 90, 230), 2, cv2.LINE_AA)
    for state, colour in ((goal_state, (20, 170, 40)), (trajectory[-1] if trajectory else None, (220, 30, 30))):
        if state is None:
            continue
        x, y = graph.positions(state)
        dx, dy = HEADING_STEPS[state % 4] * 0.25
        cv2.circle(image, frame.pixel(x, y), 5, colour, -1, cv2.LINE_AA)
        cv2.arrowedLine(image, frame.pixel(x, y), frame.pixel(x + dx, y + dy), colour, 2, cv2.LINE_AA, tipLength=0.4)
    return image
