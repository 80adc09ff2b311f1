"""``VisNav-Real-v0``: navigation by lookup in a dataset of images captured on the lattice.

Semantics follow A2C-VN's image-collection environment (see docs/DATASETS.md):

- a grid cell is usable when all 4 headings have at least one image; the agent moves only
  between usable cells;
- goals are the states facing an unusable cell or the grid's edge (distinctive target views);
- each step shows a random one of the images stored for the state (with ``augment=True`` a
  random stored augmentation, or one made on the fly when the file stores none); the goal image
  is drawn once per episode;
- success is the shared contract's: terminate within 0.3 m of the goal, facing its heading.

World position of grid cell (i, j): ``origin + (i, j) * cell_size`` metres, with ``origin`` and
``cell_size`` from the file's attributes (A2C-VN's file has none: 0.2 m, and the origin is the
median offset between its stored map positions and their cells).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from sb3_aux.envs.augmentation import AugmentationConfig, Augmenter
from sb3_aux.envs.dataset_format import load_dataset, open_dataset_file, resolution_groups
from sb3_aux.envs.house_capture import default_dataset_path
from sb3_aux.envs.house_map import MapFrame, draw_episode
from sb3_aux.envs.lattice import FORWARD, N_HEADINGS, GoalDistances, LatticeGraph
from sb3_aux.envs.nav_env import COLLISION_REWARD, MAX_DEPTH, TURN_REWARD, WRONG_TERMINATE_REWARD, LatticeNavEnv

MAP_PIXELS_PER_METRE = 80
"""Scale of :func:`coverage_map` pictures (16 pixels per 0.2 m cell)."""


@dataclass(frozen=True)
class PreparedDataset:
    """A dataset laid out for per-step lookups; shared, read-only, by every env of a process."""

    source: str
    group: str
    """The file's ``{H}x{W}`` group the images come from."""
    depth_scale: float
    """Metres per depth unit of the file (for its stored augmentations)."""
    images: np.ndarray
    """(N, 3, R, R) uint8 RGB at the environment's resolution, read-only."""
    depths: np.ndarray
    """(N, 1, R, R) float32 metres clipped to MAX_DEPTH, read-only."""
    graph: LatticeGraph
    slot_images: tuple[tuple[int, ...], ...]
    """The stored image indices of each lattice state, in stored order (Python ints, since a
    draw happens on every step and numpy scalar indexing costs microseconds)."""
    goal_states: np.ndarray
    """(G,) states facing an unusable cell or the grid's edge: the goal candidates."""
    goal_distances: dict[int, GoalDistances]
    """Goal state -> (S,) fewest moves into its success region, each computed the first time an
    episode needs it and then shared by every env of the process (instead of each repeating the
    search; a 150 x 150 grid's 600 searches up front took 48 s before the first step)."""

    @functools.cached_property
    def view_confusion(self) -> np.ndarray:
        """(S,) :func:`view_confusion` of every state of this dataset (computed on first use, seconds
        for thousands of images)."""
        return view_confusion(self)

    @functools.cached_property
    def distinct_goal_states(self) -> np.ndarray:
        """The goal states none of whose images :func:`view_confusion` finds nearer to a wrong place
        (computed on first use for the goal states alone: every environment built with
        ``distinct_goals="auto"`` asks)."""
        return _read_only(self.goal_states[view_confusion(self, self.goal_states) == 0.0])

    @functools.cached_property
    def images_hwc(self) -> np.ndarray:
        """(N, R, R, 3) uint8: the layout opencv augments in (built on first use)."""
        return _read_only(np.ascontiguousarray(self.images.transpose(0, 2, 3, 1)))


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def _resize_images(images: np.ndarray, resolution: int) -> np.ndarray:
    """(N, H, W, 3) uint8 -> (N, R, R, 3) with area interpolation (no-op when already R x R)."""
    if images.shape[1:3] == (resolution, resolution):
        return images
    return np.stack([cv2.resize(image, (resolution, resolution), interpolation=cv2.INTER_AREA) for image in images])


def _depths_in_metres(depths: np.ndarray, scale: float, resolution: int) -> np.ndarray:
    """(N, H, W) raw depth -> (N, R, R) float32 metres, clipped to [0, MAX_DEPTH].

    Nearest-neighbour resizing: blending depths across an object's edge would invent surfaces.
    """
    metres = np.clip(depths.astype(np.float32) * np.float32(scale), 0.0, MAX_DEPTH)
    if metres.shape[1:3] == (resolution, resolution):
        return metres
    return np.stack([cv2.resize(d, (resolution, resolution), interpolation=cv2.INTER_NEAREST) for d in metres])


def _group_for(path: Path, resolution: int) -> str:
    """The file's ``RxR`` group if it has one, else its largest (resized on load)."""
    with open_dataset_file(path) as file:
        groups = resolution_groups(file)
    wanted = f"{resolution}x{resolution}"
    return wanted if wanted in groups else (groups[0] if groups else wanted)


@functools.lru_cache(maxsize=4)
def _prepare(path: str, modified_ns: int, resolution: int) -> PreparedDataset:
    """Load and lay out a dataset once per process (``modified_ns`` invalidates a rewritten file)."""
    file_path = Path(path)
    dataset = load_dataset(file_path, group=_group_for(file_path, resolution), with_augmentations=False)
    graph = LatticeGraph(dataset.usable_cells(), origin=dataset.origin, cell_size=dataset.cell_size)
    per_state = dataset.grid[graph.cells[:, 0], graph.cells[:, 1]].reshape(graph.n_states, -1)
    images = _resize_images(dataset.images, resolution)
    states = np.arange(graph.n_states)
    # A state faces an unusable cell or the edge exactly when its forward move is blocked.
    goal_states = states[graph.transitions[:, FORWARD] == states]
    if goal_states.size == 0:
        raise ValueError(f"Dataset {path!r} has no state facing a wall or edge to use as a goal.")
    return PreparedDataset(
        source=dataset.source,
        group=dataset.group,
        depth_scale=dataset.depth_scale,
        images=_read_only(np.ascontiguousarray(images.transpose(0, 3, 1, 2))),
        depths=_read_only(_depths_in_metres(dataset.depths, dataset.depth_scale, resolution)[:, None]),
        graph=graph,
        slot_images=tuple(tuple(index for index in row if index >= 0) for row in per_state.tolist()),
        goal_states=_read_only(goal_states),
        goal_distances={},
    )


def prepared_dataset(path: Path, resolution: int) -> PreparedDataset:
    """The compiled file at ``path`` (resolved, existing) laid out at ``resolution``, shared by the
    process until the file changes."""
    return _prepare(str(path), path.stat().st_mtime_ns, resolution)


def view_confusion(data: PreparedDataset, states: np.ndarray | None = None, rows_per_block: int = 512) -> np.ndarray:
    """(len(states),) for each of the lattice ``states`` (default: every one, (S,)), the share of its
    stored images whose nearest other stored image (squared distance over the raw RGB pixels, no
    augmentation, any heading) shows a state outside the first state's success region.

    A goal whose views score high looks, pixel for pixel, more like some wrong place to terminate
    than like its own success region: A2C-VN picks wall-facing goals as distinctive views, which a
    plain wall can make them not be. ``rows_per_block`` images of ``states`` are compared with all at
    a time, so the goal states alone cost a fraction of every state.
    """
    states = np.arange(data.graph.n_states) if states is None else np.asarray(states)
    pixels = data.images.reshape(len(data.images), -1).astype(np.float32)
    pixels /= 255.0  # in place: one float copy of every image, not two
    squares = (pixels**2).sum(axis=1)
    asked = np.array([index for state in states for index in data.slot_images[state]], dtype=np.int64)
    nearest = np.empty(len(asked), dtype=np.int64)
    for begin in range(0, len(asked), rows_per_block):
        rows = asked[begin:begin + rows_per_block]
        distances = squares[rows, None] + squares[None, :] - 2.0 * pixels[rows] @ pixels.T
        distances[np.arange(len(rows)), rows] = np.inf
        nearest[begin:begin + len(rows)] = distances.argmin(axis=1)
    state_of_image = np.empty(len(pixels), dtype=np.int64)
    for state, indices in enumerate(data.slot_images):
        state_of_image[list(indices)] = state
    ends = np.cumsum([len(data.slot_images[state]) for state in states])
    return np.array([
        np.isin(state_of_image[nearest[end - len(data.slot_images[state]):end]], data.graph.success_states(state),
                invert=True).mean()
        for state, end in zip(states, ends)
    ])


_announced: set[str] = set()
"""Lines the environments have printed: each dataset and augmentation is named once per process."""


class DatasetNavEnv(LatticeNavEnv):
    """Target-driven navigation in a compiled image dataset (``VisNav-Real-v0``).

    :param dataset_path: compiled ``.hdf5`` file (A2C-VN's ``turtle_room_compiled.hdf5`` reads
        unchanged); ``None`` uses the bundled default dataset, built on first use.
    :param augment: show augmented images (stored ones when the file has them, else made on the fly).
    :param augmentation: ranges of the augmentation made on the fly, an :class:`AugmentationConfig`
        or a dict of some of its fields (``{"max_crop": 0.05}``; the rest keep A2C-VN's); ``None``:
        A2C-VN's. Only with ``augment=True`` and a file that stores no augmented copies.
    :param resolution: image side R in pixels; a file without an ``RxR`` group is resized on load.
    :param complexity: curriculum bound in [0, 1] on the start-to-goal shortest path.
    :param render_mode: ``None`` or ``"rgb_array"``.
    :param wrong_terminate_reward: reward of a terminate away from the goal, in [-1, 0]
        (A2C-VN's 0, the default; the paper's -0.1 makes learners stop terminating, docs/LOG.md 1-3).
    :param collision_reward: reward of a forward or backward move that a wall blocks, in [-1, 0]
        (the paper's 0; A2C-VN used -0.01).
    :param turn_reward: reward of every turn, in [-1, 0] (the paper's 0; A2C-VN's environment: -0.01).
    :param verbose: 1 prints which dataset is used (once per process and file), 0 is silent.
    :param distinct_goals: ``True``: draw goals only among the goal states whose stored images are
        each nearest in pixels to a view of their own success region (:func:`view_confusion` 0);
        ``False``: among every state facing a wall or edge (A2C-VN's goals); ``"auto"`` (the
        default recipe's): the distinct ones where the file has any, else every one. Training and
        evaluation alike; :attr:`distinct_goals` is the choice made. Where a plain wall makes a
        goal's view the nearest to a wrong place, its episodes reward telling apart views that the
        pixels cannot, and they slow the learning of every other goal (docs/AUX_A2C.md, "The
        default recipe").
    """

    def __init__(
        self,
        dataset_path: str | os.PathLike | None = None,
        augment: bool = True,
        resolution: int = 84,
        complexity: float = 1.0,
        render_mode: str | None = None,
        verbose: int = 1,
        wrong_terminate_reward: float = WRONG_TERMINATE_REWARD,
        distinct_goals: bool | str = "auto",
        augmentation: AugmentationConfig | dict | None = None,
        collision_reward: float = COLLISION_REWARD,
        turn_reward: float = TURN_REWARD,
    ):
        super().__init__(
            resolution=resolution, complexity=complexity, render_mode=render_mode,
            wrong_terminate_reward=wrong_terminate_reward, collision_reward=collision_reward, turn_reward=turn_reward,
        )
        if not isinstance(augment, (bool, np.bool_)):  # "no" or "False" from a command line is truthy
            raise ValueError(f"augment must be True or False, got {augment!r}.")
        if not (isinstance(distinct_goals, (bool, np.bool_)) or distinct_goals == "auto"):
            raise ValueError(f"distinct_goals must be True, False or 'auto', got {distinct_goals!r}.")
        if verbose not in (0, 1) or isinstance(verbose, float):
            raise ValueError(f"verbose must be 0 (silent) or 1 (name the dataset used), got {verbose!r}.")
        if dataset_path is not None and not isinstance(dataset_path, (str, os.PathLike)):
            raise TypeError(f"dataset_path must be a path (str or os.PathLike) of a compiled .hdf5 file, or None for "
                            f"the bundled dataset; got {dataset_path!r}.")
        if dataset_path is None:
            dataset_path = default_dataset_path(resolution=self.resolution)
        path = Path(dataset_path).expanduser().resolve()
        if not path.is_file():
            open_dataset_file(path)  # raises the clear missing-file / folder error
        self.dataset_path = path
        self.augment = bool(augment)
        self._data = prepared_dataset(path, self.resolution)
        self.graph = self._data.graph
        # Only asked for when it may be used: finding the distinct goals compares images (seconds).
        distinct = self._data.distinct_goal_states if distinct_goals == "auto" or distinct_goals else None
        self.distinct_goals = bool(distinct.size) if distinct_goals == "auto" else bool(distinct_goals)
        """Whether goals are drawn among the distinct goal states only (``"auto"`` resolved)."""
        self.goal_candidates = distinct if self.distinct_goals else self._data.goal_states
        if self.goal_candidates.size == 0:
            raise ValueError(f"Dataset {path} has no goal state whose views are all distinct (nearest in pixels to "
                             "their own success region); use distinct_goals='auto' or False.")
        self._file = self._stored_augmentations = None
        self._map: tuple[np.ndarray, MapFrame] | None = None
        if augmentation is not None and not self.augment:
            raise ValueError("augmentation sets the ranges of augmented images, but augment=False shows the stored "
                             "ones as captured; give augment=True or leave augmentation out.")
        if isinstance(augmentation, dict):
            augmentation = AugmentationConfig.from_fields(augmentation)
        elif not isinstance(augmentation, (AugmentationConfig, type(None))):
            raise ValueError(f"augmentation must be an AugmentationConfig, a dict of its fields or None, got "
                             f"{augmentation!r}.")
        if self.augment:
            self._open_stored_augmentations()
            if augmentation is not None and self._stored_augmentations is not None:
                self.close()
                raise ValueError(f"Dataset {path} stores its own augmented copies, which are shown as they are: "
                                 "augmentation (the ranges of augmentation made on the fly) cannot apply to them; "
                                 "leave it out, or use a file without augmented_images.")
            self._augmenter = Augmenter(self.resolution, self.resolution, augmentation or AugmentationConfig())
        if self._stored_augmentations:
            shown = "stored augmentation"
        elif self.augment:
            changes = self._augmenter.config.changes()
            shown = "on-the-fly augmentation" + "".join(f", {name} {value}" for name, value in changes.items())
        else:
            shown = "no augmentation"
        data = self._data
        goals = (f"{len(distinct)} of its {len(data.goal_states)} goal states, the distinct views" if self.distinct_goals
                 else f"all {len(data.goal_states)} goal states")
        announcement = (f"VisNav-Real-v0: using dataset {path} ({data.source}; {len(self.graph.cells)} usable cells, "
                        f"{len(data.images)} images, group {data.group}, {shown}; goals: {goals})")
        if verbose and announcement not in _announced:
            _announced.add(announcement)
            print(announcement)

    def set_augment(self, augment: bool) -> None:
        """Show augmented images from the next view on (``True``) or the images as stored
        (``False``): what :class:`~sb3_aux.common.callbacks.AugmentationScheduleCallback` switches
        during a run. Turned on, it augments as ``augment=True`` would have from the start (the
        file's stored copies, else A2C-VN's ranges made on the fly); it draws nothing from the
        generator, so that switching is the same in a resumed run."""
        if not isinstance(augment, (bool, np.bool_)):
            raise ValueError(f"set_augment takes True or False, got {augment!r}")
        if augment and self._file is None and not hasattr(self, "_augmenter"):
            self._open_stored_augmentations()
            self._augmenter = Augmenter(self.resolution, self.resolution, AugmentationConfig())
        self.augment = bool(augment)

    def get_state(self) -> dict[str, Any]:
        """:meth:`LatticeNavEnv.get_state`, and whether images are augmented (a schedule may have switched it)."""
        return {**super().get_state(), "augment": self.augment}

    def set_state(self, state: dict[str, Any]) -> None:
        self.set_augment(state["augment"])
        super().set_state(state)

    def _open_stored_augmentations(self) -> None:
        """Keep this env's own read-only handle on the file's augmented arrays, if it has them."""
        file = open_dataset_file(self.dataset_path)
        group = file[self._data.group]
        if "augmented_images" in group:
            self._file = file
            self._stored_augmentations = (group["augmented_images"], group["augmented_depths"])
        else:
            file.close()

    # --- the world ---------------------------------------------------------------------------
    def _begin_episode(self, reseeded: bool) -> None:
        """The world never changes: graph and goal candidates are set once in ``__init__``."""

    def goal_distances(self, goal_state: int) -> GoalDistances:
        shared = self._data.goal_distances
        if goal_state not in shared:
            shared[goal_state] = super().goal_distances(goal_state)
        return shared[goal_state]

    def _draw_image_index(self, state: int) -> int:
        stored = self._data.slot_images[state]
        return stored[int(self.np_random.random() * len(stored))]

    def _view_of_image(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(3, R, R) uint8 and (1, R, R) float32 metres of stored image ``index``, augmented if asked."""
        data = self._data
        if not self.augment:
            return data.images[index], data.depths[index]
        if self._stored_augmentations is not None:
            images, depths = self._stored_augmentations
            copy = int(self.np_random.random() * images.shape[1])
            image = _resize_images(images[index, copy][None], self.resolution)[0]
            depth = _depths_in_metres(depths[index, copy][None], data.depth_scale, self.resolution)[0]
        else:
            image, depth = self._augmenter(data.images_hwc[index], data.depths[index, 0].copy(), self.np_random)
            np.minimum(depth, MAX_DEPTH, out=depth)
        return np.ascontiguousarray(image.transpose(2, 0, 1)), depth[None]

    def _view(self, state: int) -> tuple[np.ndarray, np.ndarray]:
        return self._view_of_image(self._draw_image_index(state))

    def _goal_view(self, state: int) -> np.ndarray:
        return self._view_of_image(self._draw_image_index(state))[0]

    def top_down_map(self, trajectory: bool = True) -> np.ndarray:
        if self._map is None:
            covered = np.where(self.graph.usable, N_HEADINGS, 0)
            self._map = coverage_map(covered, self.graph.origin, self.graph.cell_size)
        picture, frame = self._map
        return draw_episode(picture, frame, self.graph, self.trajectory if trajectory else self.trajectory[-1:], self.goal_state)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = self._stored_augmentations = None
        super().close()


def coverage_map(headings_covered: np.ndarray, origin: tuple[float, float], cell_size: float) -> tuple[np.ndarray, MapFrame]:
    """Top-down picture of a dataset's grid, x to the right and y up, and its pixel frame.

    :param headings_covered: (X, Y) int, how many of the 4 headings of each cell have images.
    :returns: (h, w, 3) uint8 RGB (usable cells light, partly covered grey, empty dark) and the
        :class:`MapFrame` that :func:`draw_episode` needs to draw on it.
    """
    x_cells, y_cells = headings_covered.shape
    half = 0.5 * cell_size
    # A cell of margin all round, so arrows of agents and goals at the edge stay in the picture.
    frame = MapFrame((origin[0] - 3 * half, origin[1] - 3 * half, origin[0] + (x_cells + 0.5) * cell_size,
                      origin[1] + (y_cells + 0.5) * cell_size), pixels_per_metre=MAP_PIXELS_PER_METRE)
    picture = np.full((*frame.size, 3), 60, np.uint8)
    for (i, j), covered in np.ndenumerate(headings_covered):
        if covered:
            x, y = origin[0] + i * cell_size, origin[1] + j * cell_size
            shade = 225 if covered == N_HEADINGS else 140
            frame.rectangle(picture, (x - half, y - half, x + half, y + half), (shade, shade, shade))
            frame.rectangle(picture, (x - half, y - half, x + half, y + half), (180, 180, 180), 1)
    return picture, frame
