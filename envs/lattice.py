"""The navigation lattice shared by every environment: cells, headings, moves and shortest paths.

A *state* is a (cell, heading) pair, numbered ``cell_index * 4 + heading``. Moves are looked
up in a precomputed transition table, so a step costs an array read, and shortest paths to a
goal are one vectorised breadth-first search per goal.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import cv2
import numpy as np

CELL_SIZE = 0.2
"""Grid spacing in metres."""
N_HEADINGS = 4
N_ACTIONS = 5
FORWARD, BACKWARD, TURN_LEFT, TURN_RIGHT, TERMINATE = range(N_ACTIONS)
HEADING_STEPS = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)], dtype=np.int64)
"""Cell offset of a forward move for headings 0..3 (yaw 0, +90°, 180°, -90°)."""
HEADING_YAWS = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])
SUCCESS_RADIUS = 0.3
"""Terminating within this Euclidean distance (m) of the goal, facing its heading, succeeds."""


class Pose(NamedTuple):
    """A lattice pose in world units: x and y in metres, heading index 0..3."""

    x: float
    y: float
    heading: int

    def __deepcopy__(self, memo: dict) -> Pose:
        # Immutable, so a copy is itself; SB3's DummyVecEnv deep-copies every info on every step
        # and the generic namedtuple path (reduce + reconstruct) dominated the step cost.
        return self


class LatticeGraph:
    """Moves between the usable cells of a grid.

    :param usable: (X, Y) bool, cells the agent may stand on.
    :param origin: world (x, y) in metres of cell (0, 0).
    :param cell_size: grid spacing in metres.
    """

    def __init__(self, usable: np.ndarray, origin: tuple[float, float] = (0.0, 0.0), cell_size: float = CELL_SIZE):
        usable = np.asarray(usable, dtype=bool)
        if usable.ndim != 2 or not usable.any():
            raise ValueError("A lattice needs a 2-D grid with at least one usable cell.")
        self.usable = usable
        self.origin = (float(origin[0]), float(origin[1]))
        self.cell_size = float(cell_size)
        self.cells = np.argwhere(usable)  # (C, 2) grid indices, row-major order
        self.cell_index = np.full(usable.shape, -1, dtype=np.int64)
        self.cell_index[tuple(self.cells.T)] = np.arange(len(self.cells))
        self.n_states = len(self.cells) * N_HEADINGS
        self.transitions = self._build_transitions()

    def _build_transitions(self) -> np.ndarray:
        """(S, 4) next state for actions forward, backward, left, right; a blocked move stays."""
        states = np.arange(self.n_states)
        cell, heading = np.divmod(states, N_HEADINGS)
        table = np.empty((self.n_states, 4), dtype=np.int64)
        for action, sign in ((FORWARD, 1), (BACKWARD, -1)):
            target = self.cells[cell] + sign * HEADING_STEPS[heading]
            inside = np.all((target >= 0) & (target < self.usable.shape), axis=1)
            target_cell = np.full(self.n_states, -1, dtype=np.int64)
            target_cell[inside] = self.cell_index[target[inside, 0], target[inside, 1]]
            table[:, action] = np.where(target_cell >= 0, target_cell * N_HEADINGS + heading, states)
        table[:, TURN_LEFT] = cell * N_HEADINGS + (heading + 1) % N_HEADINGS
        table[:, TURN_RIGHT] = cell * N_HEADINGS + (heading - 1) % N_HEADINGS
        return table

    def state_of(self, cell: tuple[int, int] | np.ndarray, heading: int) -> int:
        """State number of grid cell (i, j) facing ``heading``; raises if the cell is not usable."""
        i, j = int(cell[0]), int(cell[1])
        inside = 0 <= i < self.usable.shape[0] and 0 <= j < self.usable.shape[1]
        if not inside or self.cell_index[i, j] < 0:
            raise ValueError(f"Cell ({i}, {j}) is not a usable cell of this lattice.")
        return int(self.cell_index[i, j]) * N_HEADINGS + int(heading) % N_HEADINGS

    def cell_and_heading(self, state: int) -> tuple[np.ndarray, int]:
        """Grid cell (i, j) and heading of a state."""
        cell, heading = divmod(int(state), N_HEADINGS)
        return self.cells[cell], heading

    def positions(self, states: np.ndarray | int) -> np.ndarray:
        """(..., 2) world x, y in metres of the states' cells."""
        cells = self.cells[np.asarray(states) // N_HEADINGS]
        return np.asarray(self.origin) + cells * self.cell_size

    def pose(self, state: int) -> Pose:
        return self._poses[int(state)]

    @functools.cached_property
    def _poses(self) -> list[Pose]:
        # Built once: pose() runs twice per environment step, and numpy on scalars is slow.
        xy = self.positions(np.arange(self.n_states)).tolist()
        return [Pose(x, y, state % N_HEADINGS) for state, (x, y) in enumerate(xy)]

    def success_states(self, goal_state: int) -> np.ndarray:
        """States that succeed when terminating for this goal: same heading, within 0.3 m."""
        heading = goal_state % N_HEADINGS
        same_heading = np.arange(heading, self.n_states, N_HEADINGS)
        offsets = self.positions(same_heading) - self.positions(goal_state)
        near = np.hypot(offsets[:, 0], offsets[:, 1]) <= SUCCESS_RADIUS + 1e-6
        return same_heading[near]

    def distances_to(self, targets: np.ndarray) -> np.ndarray:
        """(S,) fewest moves from each state to any of ``targets`` (-1 where unreachable).

        Every move has an inverse (forward/backward, left/right), so a search outwards from the
        targets over the transition table gives distances *to* them.
        """
        dist = np.full(self.n_states, -1, dtype=np.int64)
        frontier = np.unique(np.asarray(targets, dtype=np.int64))
        dist[frontier] = 0
        depth = 0
        while frontier.size:
            depth += 1
            reached = self.transitions[frontier].ravel()
            reached = np.unique(reached[dist[reached] < 0])
            dist[reached] = depth
            frontier = reached
        return dist


class GoalDistances:
    """Fewest moves from every state into one goal's success region, with starts grouped by them.

    Built once per goal: a reset then draws a start under the curriculum bound with one index
    instead of masking all states (resets are a fifth of the steps under a random policy).

    :param moves: (S,) fewest moves into the success region (0 inside it, -1 unreachable).
    """

    def __init__(self, moves: np.ndarray):
        moves.flags.writeable = False
        self.moves = moves
        self.farthest = int(moves.max())
        order = np.argsort(moves, kind="stable")
        sorted_moves = moves[order]
        is_start = sorted_moves >= 1
        self._starts = order[is_start].tolist()
        # _within[k]: how many starts lie at most k moves away (entries 0..farthest).
        self._within = np.searchsorted(sorted_moves[is_start], np.arange(self.farthest + 1), side="right").tolist()

    def start_state(self, bound: int, uniform: float) -> int:
        """The start at ``uniform`` in [0, 1) among those at most ``bound`` (>= 1) moves away."""
        count = self._within[min(bound, self.farthest)]
        if count == 0:
            raise RuntimeError("This world has no start state outside the goal's success region.")
        return self._starts[int(uniform * count)]


def largest_component(usable: np.ndarray) -> np.ndarray:
    """(X, Y) bool mask of the largest 4-connected group of usable cells."""
    n_labels, labels = cv2.connectedComponents(np.asarray(usable, dtype=np.uint8), connectivity=4)
    if n_labels < 2:
        return np.zeros(labels.shape, dtype=bool)
    sizes = np.bincount(labels.ravel(), minlength=n_labels)
    sizes[0] = 0
    return labels == int(np.argmax(sizes))
