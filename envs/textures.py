"""The texture atlas of the houses: wallpapers, paints, floors, paintings and furniture colours.

Every texture is generated with numpy and OpenCV from a fixed seed and packed into one atlas
image, so a whole house renders as a single textured mesh (one draw call). The atlas is
written once to the cache directory and loaded once per PyBullet client.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import cv2
import numpy as np

from sb3_aux.common.files import atomic_path
from sb3_aux.envs.cache import cache_dir, source_digest

TILE = 128
"""Side in pixels of one texture in the atlas."""
GRID = 8
"""The atlas holds GRID x GRID tiles."""
ATLAS_SEED = 20230701
PALETTE_SIDE = 16
"""The palette tile holds PALETTE_SIDE x PALETTE_SIDE flat colours."""

Texture = Callable[[np.random.Generator], np.ndarray]


def _noise(rng: np.random.Generator, scale: float, blur: int = 0) -> np.ndarray:
    """(TILE, TILE) float32 noise in [-scale, scale], optionally smoothed, tiling seamlessly."""
    field = rng.uniform(-1.0, 1.0, (TILE, TILE)).astype(np.float32)
    if blur:
        # Blur a 3x3 tiling and keep the centre so the texture repeats without seams.
        field = cv2.GaussianBlur(np.tile(field, (3, 3)), (0, 0), blur)[TILE : 2 * TILE, TILE : 2 * TILE]
        field /= max(float(np.abs(field).max()), 1e-6)
    return field * scale


def _colour(rng: np.random.Generator, saturation: tuple[float, float], value: tuple[float, float]) -> np.ndarray:
    hsv = np.uint8([[[rng.integers(0, 180), rng.uniform(*saturation) * 255, rng.uniform(*value) * 255]]])
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0].astype(np.float32)


def _finish(image: np.ndarray) -> np.ndarray:
    return np.clip(image, 0, 255).astype(np.uint8)


def paint(rng: np.random.Generator) -> np.ndarray:
    base = _colour(rng, (0.05, 0.45), (0.55, 0.95))
    return _finish(base + _noise(rng, 6.0, blur=2)[..., None])


def stripes(rng: np.random.Generator) -> np.ndarray:
    a, b = _colour(rng, (0.1, 0.6), (0.5, 0.95)), _colour(rng, (0.1, 0.6), (0.4, 0.9))
    period = int(rng.choice([8, 16, 32, 64]))
    width = rng.uniform(0.2, 0.6) * period
    column = (np.arange(TILE) % period) < width
    image = np.where(column[None, :, None], a, b) * np.ones((TILE, 1, 1), np.float32)
    return _finish(image + _noise(rng, 5.0)[..., None])


def dots(rng: np.random.Generator) -> np.ndarray:
    background, ink = _colour(rng, (0.05, 0.4), (0.6, 0.95)), _colour(rng, (0.3, 0.8), (0.3, 0.8))
    image = np.ones((TILE, TILE, 3), np.float32) * background
    spacing = int(rng.choice([16, 32]))
    radius = int(rng.integers(2, spacing // 3))
    for row, y in enumerate(range(0, TILE, spacing)):
        for x in range(0, TILE, spacing):
            offset = spacing // 2 if row % 2 else 0
            cv2.circle(image, ((x + offset) % TILE, y + spacing // 2), radius, ink.tolist(), -1, cv2.LINE_AA)
    return _finish(image)


def diamonds(rng: np.random.Generator) -> np.ndarray:
    a, b = _colour(rng, (0.1, 0.6), (0.5, 0.9)), _colour(rng, (0.1, 0.6), (0.5, 0.9))
    period = int(rng.choice([16, 32, 64]))
    y, x = np.mgrid[0:TILE, 0:TILE]
    inside = (np.abs((x % period) - period / 2) + np.abs((y % period) - period / 2)) < period / 2
    return _finish(np.where(inside[..., None], a, b) + _noise(rng, 4.0)[..., None])


def bricks(rng: np.random.Generator) -> np.ndarray:
    mortar, brick = _colour(rng, (0.0, 0.1), (0.6, 0.8)), _colour(rng, (0.4, 0.8), (0.35, 0.7))
    image = np.ones((TILE, TILE, 3), np.float32) * mortar
    height, width = 16, 32
    for row, y in enumerate(range(0, TILE, height)):
        for x in range(-width, TILE, width):
            x0 = x + (width // 2 if row % 2 else 0)
            tone = brick * rng.uniform(0.85, 1.15)
            cv2.rectangle(image, (x0 + 1, y + 1), (x0 + width - 2, y + height - 2), tone.tolist(), -1)
    return _finish(image + _noise(rng, 8.0)[..., None])


def planks(rng: np.random.Generator) -> np.ndarray:
    wood = _colour(rng, (0.35, 0.75), (0.35, 0.8))
    wood[[0, 1, 2]] = np.sort(wood)[::-1]  # wood is red-dominant: R >= G >= B
    grain = np.sin(np.linspace(0, rng.uniform(20, 60), TILE))[:, None] * 0.5 + _noise(rng, 0.5, blur=1)
    image = wood * (1.0 + 0.12 * grain[..., None])
    board = int(rng.choice([16, 32]))
    image[:, ::board] *= 0.6  # the seams between boards
    return _finish(image)


def tiles(rng: np.random.Generator) -> np.ndarray:
    grout, tile = _colour(rng, (0.0, 0.2), (0.3, 0.9)), _colour(rng, (0.0, 0.7), (0.4, 0.95))
    image = np.ones((TILE, TILE, 3), np.float32) * grout
    size = int(rng.choice([16, 32, 64]))
    for y in range(0, TILE, size):
        for x in range(0, TILE, size):
            tone = tile * rng.uniform(0.9, 1.1)
            cv2.rectangle(image, (x + 1, y + 1), (x + size - 2, y + size - 2), tone.tolist(), -1)
    return _finish(image)


def carpet(rng: np.random.Generator) -> np.ndarray:
    base = _colour(rng, (0.2, 0.7), (0.25, 0.7))
    return _finish(base * (1.0 + _noise(rng, 0.15)[..., None] + _noise(rng, 0.2, blur=3)[..., None]))


def painting(rng: np.random.Generator) -> np.ndarray:
    image = np.ones((TILE, TILE, 3), np.float32) * _colour(rng, (0.1, 0.9), (0.3, 1.0))
    for _ in range(int(rng.integers(4, 12))):
        colour = _colour(rng, (0.3, 1.0), (0.2, 1.0)).tolist()
        x, y = (int(v) for v in rng.integers(0, TILE, 2))
        size = int(rng.integers(8, 48))
        shape = rng.integers(0, 3)
        if shape == 0:
            cv2.circle(image, (x, y), size // 2, colour, -1, cv2.LINE_AA)
        elif shape == 1:
            cv2.rectangle(image, (x, y), (x + size, y + size // 2), colour, -1)
        else:
            cv2.line(image, (x, y), tuple(int(v) for v in rng.integers(0, TILE, 2)), colour, 4, cv2.LINE_AA)
    frame = _colour(rng, (0.0, 0.5), (0.1, 0.6)).tolist()
    cv2.rectangle(image, (0, 0), (TILE - 1, TILE - 1), frame, 8)
    return _finish(image)


def window(rng: np.random.Generator) -> np.ndarray:
    sky = np.linspace(1.0, 0.7, TILE)[:, None, None] * np.array([150.0, 200.0, 255.0], np.float32)
    image = np.ones((TILE, TILE, 3), np.float32) * sky
    frame = _colour(rng, (0.0, 0.2), (0.7, 1.0)).tolist()
    cv2.rectangle(image, (0, 0), (TILE - 1, TILE - 1), frame, 10)
    cv2.line(image, (TILE // 2, 0), (TILE // 2, TILE), frame, 6)
    cv2.line(image, (0, TILE // 2), (TILE, TILE // 2), frame, 6)
    return _finish(image)


def palette(rng: np.random.Generator) -> np.ndarray:
    """Flat colours for furniture: PALETTE_SIDE**2 patches of TILE / PALETTE_SIDE pixels."""
    patch = TILE // PALETTE_SIDE
    colours = [_colour(rng, (0.0, 0.9), (0.15, 0.95)) for _ in range(PALETTE_SIDE**2)]
    grid = np.array(colours, np.float32).reshape(PALETTE_SIDE, PALETTE_SIDE, 3)
    return _finish(np.repeat(np.repeat(grid, patch, axis=0), patch, axis=1))


WALL_STYLES: tuple[Texture, ...] = (paint, stripes, dots, diamonds, bricks)
FLOOR_STYLES: tuple[Texture, ...] = (planks, tiles, carpet)

# Atlas slots, by role; the counts fill the GRID x GRID atlas exactly.
WALL_SLOTS = range(0, 24)
FLOOR_SLOTS = range(24, 38)
CEILING_SLOTS = range(38, 40)
PAINTING_SLOTS = range(40, 54)
WOOD_SLOTS = range(54, 60)
WINDOW_SLOTS = range(60, 62)
FABRIC_SLOT = 62
PALETTE_SLOT = 63


def _slot_texture(slot: int, rng: np.random.Generator) -> np.ndarray:
    if slot in WALL_SLOTS:
        return WALL_STYLES[slot % len(WALL_STYLES)](rng)
    if slot in FLOOR_SLOTS:
        return FLOOR_STYLES[slot % len(FLOOR_STYLES)](rng)
    if slot in CEILING_SLOTS:
        return paint(rng)
    if slot in PAINTING_SLOTS:
        return painting(rng)
    if slot in WOOD_SLOTS:
        return planks(rng)
    if slot in WINDOW_SLOTS:
        return window(rng)
    if slot == FABRIC_SLOT:
        return carpet(rng)
    return palette(rng)


def generate_atlas() -> np.ndarray:
    """(GRID * TILE, GRID * TILE, 3) uint8 RGB atlas; the same on every call and machine."""
    atlas = np.zeros((GRID * TILE, GRID * TILE, 3), np.uint8)
    for slot in range(GRID * GRID):
        row, column = divmod(slot, GRID)
        rng = np.random.default_rng([ATLAS_SEED, slot])
        atlas[row * TILE : (row + 1) * TILE, column * TILE : (column + 1) * TILE] = _slot_texture(slot, rng)
    return atlas


@functools.cache
def cached_atlas() -> np.ndarray:
    """The atlas, generated once per process."""
    return generate_atlas()


def atlas_path() -> str:
    """Path of the cached atlas PNG, generated on first use; its name carries this module's
    :func:`~sb3_aux.envs.cache.source_digest`, so an edited texture makes a new atlas."""
    path = cache_dir() / f"texture_atlas_{source_digest(__name__)[:10]}.png"
    if not path.exists():
        with atomic_path(path) as temporary:  # parallel processes never read a half-written file
            cv2.imwrite(str(temporary), cv2.cvtColor(cached_atlas(), cv2.COLOR_RGB2BGR))
    return str(path)


def slot_uv_rect(slot: int) -> tuple[float, float, float, float]:
    """(u0, v0, u1, v1) of a slot in texture coordinates, inset half a texel against bleeding.

    Texture coordinates follow OpenGL: v grows from the bottom row of the image, so (u0, v0)
    is the slot's bottom-left corner.
    """
    row, column = divmod(slot, GRID)
    inset = 0.5 / (GRID * TILE)
    return (column / GRID + inset, 1 - (row + 1) / GRID + inset, (column + 1) / GRID - inset, 1 - row / GRID - inset)


def palette_uv(colour_index: int) -> tuple[float, float]:
    """Texture coordinate of the centre of one flat palette colour."""
    u0, v0, u1, v1 = slot_uv_rect(PALETTE_SLOT)
    row, column = divmod(colour_index % PALETTE_SIDE**2, PALETTE_SIDE)
    return (u0 + (column + 0.5) * (u1 - u0) / PALETTE_SIDE, v1 - (row + 0.5) * (v1 - v0) / PALETTE_SIDE)


def palette_colour(atlas: np.ndarray, colour_index: int) -> tuple[int, int, int]:
    """RGB of a palette colour, for the top-down map."""
    u, v = palette_uv(colour_index)
    side = atlas.shape[0]
    return tuple(int(c) for c in atlas[int((1 - v) * side), int(u * side)])


def slot_mean_colour(atlas: np.ndarray, slot: int) -> tuple[int, int, int]:
    row, column = divmod(slot, GRID)
    tile = atlas[row * TILE : (row + 1) * TILE, column * TILE : (column + 1) * TILE]
    return tuple(int(c) for c in tile.reshape(-1, 3).mean(axis=0))
