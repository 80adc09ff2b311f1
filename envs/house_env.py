"""``VisNav-House-v0``: target-driven navigation in procedurally generated PyBullet houses."""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np

from sb3_aux.envs.house_layout import EVALUATION_SEEDS, N_STANDARD_HOUSES, HouseLayout, generate_house
from sb3_aux.envs.house_map import draw_episode, draw_house, house_frame
from sb3_aux.envs.house_scene import RENDERERS, HouseScene
from sb3_aux.envs.lattice import HEADING_YAWS, N_HEADINGS, LatticeGraph
from sb3_aux.envs.nav_env import (COLLISION_REWARD, MAX_DEPTH, TURN_REWARD, WRONG_TERMINATE_REWARD, LatticeNavEnv,
                                   check_nonnegative)

GOAL_VIEW_DISTANCE = 1.0
"""A goal pose faces furniture or a wall decoration at most this far away (m)."""
HOUSE_SPLITS = {"train": range(len(EVALUATION_SEEDS), N_STANDARD_HOUSES), "evaluation": EVALUATION_SEEDS}


def goal_candidates(layout: HouseLayout, graph: LatticeGraph) -> np.ndarray:
    """States whose straight-ahead view meets furniture or a wall decoration within 1 m."""
    walls = np.asarray(layout.walls)
    blocking = layout.obstacles("blocking")[len(walls) :]
    decor = layout.obstacles("decor")
    boxes = np.concatenate([walls, blocking, decor])
    is_wall = np.arange(len(boxes)) < len(walls)
    positions = graph.positions(np.arange(0, graph.n_states, N_HEADINGS))  # (C, 2) one per cell
    px, py = positions[:, :1], positions[:, 1:]
    x0, y0, x1, y1 = boxes.T
    # Axis-aligned rays against axis-aligned boxes: (C, M) distance along each heading.
    rays = (
        np.where((y0 <= py) & (py <= y1) & (x1 > px), np.maximum(x0 - px, 0), np.inf),
        np.where((x0 <= px) & (px <= x1) & (y1 > py), np.maximum(y0 - py, 0), np.inf),
        np.where((y0 <= py) & (py <= y1) & (x0 < px), np.maximum(px - x1, 0), np.inf),
        np.where((x0 <= px) & (px <= x1) & (y0 < py), np.maximum(py - y1, 0), np.inf),
    )
    candidates = []
    for heading, distance in enumerate(rays):
        nearest = distance.argmin(axis=1)
        near = distance[np.arange(len(nearest)), nearest] <= GOAL_VIEW_DISTANCE
        cells = np.flatnonzero(near & ~is_wall[nearest])
        candidates.append(cells * N_HEADINGS + heading)
    candidates = np.sort(np.concatenate(candidates))
    if candidates.size == 0:
        raise RuntimeError(f"house {layout.seed} has no pose facing furniture or a decoration")
    return candidates


class HouseNavEnv(LatticeNavEnv):
    """Navigate a PyBullet house to the pose where the goal image was taken, then terminate.

    :param house_seed: one fixed house, or ``None`` to draw a new house every
        ``episodes_per_house`` episodes from the episode RNG.
    :param house_split: houses drawn when ``house_seed`` is None: "train" (seeds >= 100) or
        "evaluation" (seeds 0-99, the standard evaluation set).
    :param episodes_per_house: episodes before the next house is drawn (DMHouse: 50).
    :param resolution: image side in pixels (default 84).
    :param complexity: curriculum bound in [0, 1] on the start-to-goal shortest path.
    :param renderer: "tiny" (TinyRenderer on the CPU) or "egl" (OpenGL, for machines with a GPU).
    :param render_cache_mb: memory bound of the per-house cache of rendered views.
    :param render_mode: ``None`` or "rgb_array" (observation | goal | top-down map).
    :param wrong_terminate_reward: reward of a terminate away from the goal, in [-1, 0]
        (A2C-VN's 0, the default; the paper's -0.1 makes learners stop terminating, docs/LOG.md 1-3).
    :param collision_reward: reward of a forward or backward move that a wall blocks, in [-1, 0]
        (the paper's 0; A2C-VN used -0.01).
    :param turn_reward: reward of every turn, in [-1, 0] (the paper's 0; A2C-VN's environment: -0.01).
    """

    def __init__(
        self,
        house_seed: int | None = None,
        house_split: str = "train",
        episodes_per_house: int = 50,
        resolution: int = 84,
        complexity: float = 1.0,
        renderer: str = "tiny",
        render_cache_mb: float = 64.0,
        render_mode: str | None = None,
        wrong_terminate_reward: float = WRONG_TERMINATE_REWARD,
        collision_reward: float = COLLISION_REWARD,
        turn_reward: float = TURN_REWARD,
    ):
        super().__init__(
            resolution=resolution, complexity=complexity, render_mode=render_mode,
            wrong_terminate_reward=wrong_terminate_reward, collision_reward=collision_reward, turn_reward=turn_reward,
        )
        if house_seed is not None and (isinstance(house_seed, bool) or not isinstance(house_seed, (int, np.integer)) or house_seed < 0):
            raise ValueError(f"house_seed must be None or a non-negative int, got {house_seed!r}.")
        if house_split not in HOUSE_SPLITS:
            raise ValueError(f"house_split must be one of {sorted(HOUSE_SPLITS)}, got {house_split!r}.")
        if not isinstance(episodes_per_house, (int, np.integer)) or episodes_per_house < 1:
            raise ValueError(f"episodes_per_house must be a positive int, got {episodes_per_house!r}.")
        if renderer not in RENDERERS:
            raise ValueError(f"renderer must be one of {RENDERERS}, got {renderer!r}.")
        check_nonnegative("render_cache_mb", render_cache_mb)
        self.house_seed = house_seed
        self.house_split = house_split
        self.episodes_per_house = int(episodes_per_house)
        self.renderer = renderer
        bytes_per_view = resolution * resolution * (3 + 4)
        self._cache_capacity = int(render_cache_mb * 2**20 // bytes_per_view)
        self._views: OrderedDict[int, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self.cache_hits = self.cache_misses = 0
        self._scene: HouseScene | None = None
        self.layout: HouseLayout | None = None
        self._map: np.ndarray | None = None
        self._episodes_in_house = 0
        if house_seed is not None:
            self.load_house(int(house_seed))

    def load_house(self, seed: int) -> None:
        """Build house ``seed`` and make it the world of the next episodes."""
        if self._scene is None:
            self._scene = HouseScene(self.resolution, self.renderer)
        self.layout = self._generate(seed)
        self._scene.show(self.layout)
        self.graph = LatticeGraph(self.layout.free)
        self.goal_candidates = self._goal_candidates(self.layout, self.graph)
        self._views.clear()
        self._map = None
        self._episodes_in_house = 0

    def _generate(self, seed: int) -> HouseLayout:
        """The layout of ``seed``: a generated house (:class:`~sb3_aux.envs.room_env.RoomNavEnv`: a room)."""
        return generate_house(seed)

    def _goal_candidates(self, layout: HouseLayout, graph: LatticeGraph) -> np.ndarray:
        """The goal states of ``layout``: :func:`goal_candidates`."""
        return goal_candidates(layout, graph)

    def _begin_episode(self, reseeded: bool) -> None:
        if self.house_seed is None and (reseeded or self.layout is None or self._episodes_in_house >= self.episodes_per_house):
            split = HOUSE_SPLITS[self.house_split]
            self.load_house(int(self.np_random.integers(split.start, split.stop)))
        self._episodes_in_house += 1

    def get_state(self) -> dict[str, Any]:
        """The lattice episode's state (:meth:`LatticeNavEnv.get_state`), the house it runs in and how
        many episodes that house has served."""
        return {**super().get_state(), "house": None if self.layout is None else self.layout.seed,
                "episodes_in_house": self._episodes_in_house}

    def set_state(self, state: dict[str, Any]) -> None:
        if state["house"] is not None and (self.layout is None or self.layout.seed != state["house"]):
            self.load_house(state["house"])  # before the episode, whose distances are the house's
        super().set_state(state)
        self._episodes_in_house = state["episodes_in_house"]

    def render_camera(self, x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Any camera pose (x, y m; yaw rad): RGB (H, W, 3) uint8 and depth (H, W) float32 m."""
        if self.layout is None:
            raise RuntimeError("No house yet: call reset() or pass house_seed=.")
        return self._scene.render(x, y, yaw)

    def _view(self, state: int) -> tuple[np.ndarray, np.ndarray]:
        view = self._views.get(state)
        if view is not None:
            self.cache_hits += 1
            self._views.move_to_end(state)
            return view
        self.cache_misses += 1
        x, y = self.graph.positions(state)
        rgb, depth = self._scene.render(float(x), float(y), float(HEADING_YAWS[state % N_HEADINGS]))
        image = np.ascontiguousarray(rgb.transpose(2, 0, 1))
        depth = np.clip(depth, 0.0, MAX_DEPTH)[None]
        # Views are shared between steps and the cache, so nobody may write into them.
        image.flags.writeable = depth.flags.writeable = False
        if self._cache_capacity:
            if len(self._views) >= self._cache_capacity:
                self._views.popitem(last=False)
            self._views[state] = (image, depth)
        return image, depth

    def _goal_view(self, state: int) -> np.ndarray:
        return self._view(state)[0]

    def top_down_map(self, trajectory: bool = True) -> np.ndarray:
        if self.layout is None:
            raise RuntimeError("No house yet: call reset() or pass house_seed=.")
        if self._map is None:
            self._map = draw_house(self.layout)
        path = self.trajectory if trajectory else self.trajectory[-1:]
        return draw_episode(self._map, house_frame(self.layout), self.graph, path, getattr(self, "goal_state", None))

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None
        super().close()
