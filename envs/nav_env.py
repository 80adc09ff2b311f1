"""The environment logic shared by the house and dataset environments.

Subclasses supply the world (a :class:`~sb3_aux.envs.lattice.LatticeGraph`, the goal
candidates and the views); this class owns the episode: goal and start sampling under the
curriculum, moves, reward, observations and ``info``. See docs/ENVIRONMENTS.md.
"""

from __future__ import annotations

import copy
import math
import numbers
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_aux.envs.lattice import FORWARD, BACKWARD, N_ACTIONS, TERMINATE, GoalDistances, LatticeGraph, Pose

MIN_RESOLUTION = 36
"""Smallest image side the policy's convolutions accept (8x8 stride 4, then 4x4 stride 2)."""
MAX_RESOLUTION = 512
"""Largest image side accepted: the policy's fully connected layer grows with its square (63M weights at
512 px, 260M at 1024), and the observation space alone holds four arrays of that size."""
MAX_DEPTH = 10.0
"""Depth observations are clipped to this range in metres."""
SUCCESS_REWARD = 1.0
WRONG_TERMINATE_REWARD = 0.0
"""Reward of a terminate away from the goal: A2C-VN's. The paper's -0.1 (``zoo_configs/paper/``) teaches
every method on the dataset never to terminate (docs/LOG.md sections 1-3); 0 lets them learn."""
COLLISION_REWARD = 0.0
"""Reward of a blocked forward or backward move: none, as in the paper (A2C-VN gave -0.01)."""
TURN_REWARD = 0.0
"""Reward of a turn: none, as in the paper (A2C-VN's environment counts every turn as a collision: -0.01)."""
RESET_OPTIONS = ("goal_state", "start_state")
"""The keys ``reset(options=...)`` takes."""
RENDER_PANEL = 256
"""Height in pixels of each panel of ``render()``."""


def check_resolution(resolution: int) -> int:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)):
        raise TypeError(f"resolution must be an int (image side in pixels), got {resolution!r}.")
    if resolution < MIN_RESOLUTION:
        raise ValueError(
            f"resolution={resolution} is too small: the policy needs images of at least "
            f"{MIN_RESOLUTION}x{MIN_RESOLUTION} pixels (the default is 84)."
        )
    if resolution > MAX_RESOLUTION:
        raise ValueError(f"resolution={resolution} is too large: give at most {MAX_RESOLUTION} pixels (the default is "
                         "84; the policy's fully connected layer grows with the image's area).")
    return int(resolution)


def check_nonnegative(name: str, value: float) -> float:
    """``value`` as a float, or a ValueError naming ``name`` unless it is a finite number >= 0 (here, not
    in :mod:`sb3_aux.common.checks`: the house modules' imports key the default dataset's cache)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not 0 <= value < math.inf:
        raise ValueError(f"{name} must be a number >= 0, got {value!r}.")
    return float(value)


def check_penalty(name: str, reward: float, defaults: str) -> float:
    """``reward`` as a float, or a ValueError naming ``name`` unless it is a number in [-1, 0]."""
    if isinstance(reward, bool) or not isinstance(reward, (int, float, np.integer, np.floating)) or not -1.0 <= reward <= 0.0:
        raise ValueError(f"{name} must be a number in [-1, 0] ({defaults}), got {reward!r}.")
    return float(reward)


def check_wrong_terminate_reward(reward: float) -> float:
    return check_penalty("wrong_terminate_reward", reward, "the paper's -0.1; A2C-VN's 0")


def check_collision_reward(reward: float) -> float:
    return check_penalty("collision_reward", reward, "the paper's 0; A2C-VN's -0.01")


def check_turn_reward(reward: float) -> float:
    return check_penalty("turn_reward", reward, "the paper's 0; A2C-VN's -0.01")


def check_complexity(complexity: float) -> float:
    if (isinstance(complexity, (bool, np.bool_)) or not isinstance(complexity, numbers.Real)
            or not 0.0 <= float(complexity) <= 1.0):  # NaN fails the bounds; "1" from a command line is no number
        raise ValueError(f"complexity must be a number in [0, 1] (1 = no curriculum bound), got {complexity!r}.")
    return float(complexity)


def _whole_number(value: Any) -> int | None:
    """``value`` as an int if it is one (a Python or numpy integer, or a one-element integer array), else None."""
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        return None
    return int(value)


def navigation_observation_space(resolution: int) -> spaces.Dict:
    """The observation space every sb3-aux environment uses, for square images of this side."""
    image = spaces.Box(0, 255, (3, resolution, resolution), dtype=np.uint8)
    return spaces.Dict(
        {
            "image": image,
            "goal": image,
            "depth": spaces.Box(0.0, MAX_DEPTH, (1, resolution, resolution), dtype=np.float32),
            "last_action": spaces.Box(0.0, 1.0, (N_ACTIONS,), dtype=np.float32),
            "last_reward": spaces.Box(-1.0, 1.0, (1,), dtype=np.float32),
        }
    )


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


_NO_ACTION = _read_only(np.zeros(N_ACTIONS, dtype=np.float32))
_ONE_HOT_ACTIONS = [_read_only(np.eye(N_ACTIONS, dtype=np.float32)[a]) for a in range(N_ACTIONS)]


_IMMUTABLE_INFO_TYPES = frozenset({bool, int, float, str, type(None), Pose})


class StepInfo(dict):
    """The ``info`` dict of every step: a plain dict whose deep copy skips immutable values.

    SB3's DummyVecEnv deep-copies all infos on every step; the generic copy of this dict's ten
    entries cost more than the environment's whole step. Values a wrapper adds (SB3's
    ``terminal_observation``, Monitor's ``episode``) are still deep-copied.
    """

    def __deepcopy__(self, memo: dict) -> StepInfo:
        return StepInfo(
            {key: value if type(value) in _IMMUTABLE_INFO_TYPES else copy.deepcopy(value, memo) for key, value in self.items()}
        )


class Observation(dict):
    """The observation of every step: a plain dict of fresh arrays whose deep copy copies them directly.

    SB3's DummyVecEnv deep-copies the last observation of every finished episode (it rides in
    ``info["terminal_observation"]``); the generic deep copy of five arrays cost more than a
    whole step of the dataset environment.
    """

    def __deepcopy__(self, memo: dict) -> Observation:
        return Observation({key: value.copy() for key, value in self.items()})


class LatticeNavEnv(gym.Env):
    """Target-driven navigation on a 0.2 m lattice with 4 headings (docs/ENVIRONMENTS.md).

    :param resolution: side H = W of the image observations in pixels.
    :param complexity: curriculum bound tau in [0, 1] on the start-to-goal shortest path.
    :param render_mode: ``None`` or ``"rgb_array"``.
    :param wrong_terminate_reward: reward of a terminate away from the goal, in [-1, 0]
        (A2C-VN's 0, the default; the paper's -0.1 makes learners stop terminating, docs/LOG.md 1-3).
    :param collision_reward: reward of a forward or backward move that a wall blocks, in [-1, 0]
        (the paper's 0; A2C-VN used -0.01).
    :param turn_reward: reward of every turn left or right, in [-1, 0] (the paper's 0; A2C-VN's
        environment charged -0.01, its collision penalty, for each turn too).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}
    graph: LatticeGraph
    """The lattice of the current world; subclasses set it in :meth:`_begin_episode`."""
    goal_candidates: np.ndarray
    """States that may be drawn as goals in the current world."""

    _DISTANCE_CACHE_SIZE = 256

    def __init__(
        self,
        resolution: int = 84,
        complexity: float = 1.0,
        render_mode: str | None = None,
        wrong_terminate_reward: float = WRONG_TERMINATE_REWARD,
        collision_reward: float = COLLISION_REWARD,
        turn_reward: float = TURN_REWARD,
    ):
        super().__init__()
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}.")
        self.resolution = check_resolution(resolution)
        self.complexity = check_complexity(complexity)
        self.render_mode = render_mode
        self.wrong_terminate_reward = check_wrong_terminate_reward(wrong_terminate_reward)
        self.collision_reward = check_collision_reward(collision_reward)
        self.turn_reward = check_turn_reward(turn_reward)
        self.observation_space = navigation_observation_space(self.resolution)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self._distance_cache: dict[int, GoalDistances] = {}
        self._distance_graph: LatticeGraph | None = None
        self.trajectory: list[int] = []

    # --- what a world provides -------------------------------------------------------------
    def _begin_episode(self, reseeded: bool) -> None:
        """Make ``graph`` and ``goal_candidates`` describe the world of the episode starting now.

        :param reseeded: ``reset`` was given a seed, so the episode RNG starts anew.
        """
        raise NotImplementedError

    def _view(self, state: int) -> tuple[np.ndarray, np.ndarray]:
        """The observation at ``state``: RGB (3, H, W) uint8 and depth (1, H, W) float32 metres."""
        raise NotImplementedError

    def _goal_view(self, state: int) -> np.ndarray:
        """The goal image (3, H, W) uint8 shown for the whole episode."""
        raise NotImplementedError

    def top_down_map(self, trajectory: bool = True) -> np.ndarray:
        """(h, w, 3) uint8 picture of the world from above, with the agent, goal and path."""
        raise NotImplementedError

    # --- the episode -----------------------------------------------------------------------
    def set_complexity(self, complexity: float) -> None:
        """Bound the next episodes' start-to-goal shortest path to ``complexity`` of its maximum."""
        self.complexity = check_complexity(complexity)

    def distances_to_goal(self, goal_state: int) -> np.ndarray:
        """(S,) fewest moves from each state into the success region of ``goal_state`` (-1: unreachable)."""
        return self.goal_distances(goal_state).moves

    def goal_distances(self, goal_state: int) -> GoalDistances:
        """The moves table of ``goal_state`` in the current world, cached for the most recent goals."""
        if self._distance_graph is not self.graph:
            self._distance_cache.clear()
            self._distance_graph = self.graph
        table = self._distance_cache.pop(goal_state, None)
        if table is None:
            table = GoalDistances(self.graph.distances_to(self.graph.success_states(goal_state)))
        if len(self._distance_cache) >= self._DISTANCE_CACHE_SIZE:
            self._distance_cache.pop(next(iter(self._distance_cache)))
        self._distance_cache[goal_state] = table
        return table

    def get_state(self) -> dict[str, Any]:
        """The episode under way, the curriculum bound and the random generator: what a resume
        checkpoint carries (:mod:`sb3_aux.common.resume`) so that the next steps are those an
        uninterrupted run would take."""
        generator = self._np_random
        state: dict[str, Any] = {
            "np_random": None if generator is None else generator.bit_generator.state,
            "np_random_seed": self._np_random_seed,
            "complexity": self.complexity,
        }
        if hasattr(self, "goal_state"):  # reset at least once
            state.update(goal_state=self.goal_state, state=self.state, traveled_distance=self.traveled_distance,
                         trajectory=list(self.trajectory), goal_image=self._goal_image,
                         current_image=getattr(self, "_current_image", None))
        return state

    def set_state(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`get_state` of an environment of the same world."""
        if state["np_random"] is None:
            self._np_random = None
        else:
            generator = getattr(np.random, state["np_random"]["bit_generator"])()
            generator.state = state["np_random"]
            self._np_random = np.random.Generator(generator)
        self._np_random_seed = state["np_random_seed"]
        self.complexity = state["complexity"]
        if "goal_state" in state:
            self.goal_state, self.state = state["goal_state"], state["state"]
            self._goal_distances = self.goal_distances(self.goal_state).moves
            self.traveled_distance = state["traveled_distance"]
            self.trajectory = list(state["trajectory"])
            self._goal_image = state["goal_image"]
            if state["current_image"] is not None:
                self._current_image = state["current_image"]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._begin_episode(reseeded=seed is not None)
        rng = self.np_random
        # options={"goal_state": g, "start_state": s} fixes an episode (tests, fixed evaluation tasks).
        options = options or {}
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"reset options {unknown} are unknown: this environment takes {list(RESET_OPTIONS)} "
                             "(state indices fixing an episode's goal and start), or none.")
        self.goal_state = self._state_option(options, "goal_state")
        if self.goal_state is None:
            self.goal_state = int(self.goal_candidates[int(rng.random() * len(self.goal_candidates))])
        goal = self.goal_distances(self.goal_state)
        self._goal_distances = goal.moves
        self.state = self._state_option(options, "start_state")
        if self.state is None:
            self.state = goal.start_state(max(1, int(round(self.complexity * goal.farthest))), rng.random())
        elif self._goal_distances[self.state] < 0:
            raise ValueError(f"start_state {self.state} cannot reach goal_state {self.goal_state}.")
        self._goal_image = self._goal_view(self.goal_state)
        self.traveled_distance = 0.0
        self.trajectory = [self.state]
        return self._observation(_NO_ACTION, 0.0), self._info(collided=False, success=False)

    def _state_option(self, options: dict[str, Any], key: str) -> int | None:
        if key not in options:
            return None
        state = _whole_number(options[key])
        if state is None or not 0 <= state < self.graph.n_states:
            raise ValueError(f"options[{key!r}]={options[key]!r} is not a state of this world (an integer in "
                             f"0..{self.graph.n_states - 1}).")
        return state

    def step(self, action):
        given, action = action, _whole_number(action)
        if action is None or not 0 <= action < N_ACTIONS:  # 2.5 or True would otherwise pass as a move
            raise ValueError(f"action must be an integer in [0, {N_ACTIONS - 1}] (forward, backward, turn left, turn "
                             f"right, terminate), got {given!r}.")
        collided = success = terminated = False
        reward = 0.0
        if action == TERMINATE:
            terminated = True
            success = bool(self._goal_distances[self.state] == 0)
            reward = SUCCESS_REWARD if success else self.wrong_terminate_reward
        else:
            next_state = int(self.graph.transitions[self.state, action])
            if action in (FORWARD, BACKWARD):
                collided = next_state == self.state
                self.traveled_distance += 0.0 if collided else self.graph.cell_size
                reward = self.collision_reward if collided else 0.0
            else:
                reward = self.turn_reward
            self.state = next_state
            self.trajectory.append(next_state)
        observation = self._observation(_ONE_HOT_ACTIONS[action], reward)
        return observation, reward, terminated, False, self._info(collided=collided, success=success)

    def _observation(self, last_action: np.ndarray, last_reward: float) -> dict[str, np.ndarray]:
        image, depth = self._view(self.state)
        self._current_image = image
        # Fresh arrays every call: users keep what they are given, and gymnasium's checker
        # requires that no two observations share memory.
        return Observation({
            "image": image.copy(),
            "goal": self._goal_image.copy(),
            "depth": depth.copy(),
            "last_action": last_action.copy(),
            "last_reward": np.array([last_reward], dtype=np.float32),
        })

    def _info(self, collided: bool, success: bool) -> StepInfo:
        position = self.graph.pose(self.state)
        goal = self.graph.pose(self.goal_state)
        return StepInfo({
            "position": position,
            "goal_position": goal,
            "distance_to_goal": math.hypot(position.x - goal.x, position.y - goal.y),
            "shortest_path_length": int(self._goal_distances[self.state]) + 1,
            "traveled_distance": self.traveled_distance,
            "collided": collided,
            "success": success,
            # The key SB3's Monitor-based logging and evaluate_policy read for success rates.
            "is_success": success,
        })

    def shortest_path_action(self) -> int:
        """An action on a shortest path to the goal from the current state (terminate there)."""
        here = self._goal_distances[self.state]
        if here == 0:
            return TERMINATE
        following = self._goal_distances[self.graph.transitions[self.state]]
        return int(np.flatnonzero(following == here - 1)[0])

    def render(self) -> np.ndarray | None:
        """Observation | goal | top-down map side by side, (256, w, 3) uint8."""
        if self.render_mode != "rgb_array":
            return None
        panels = [self._current_image.transpose(1, 2, 0), self._goal_image.transpose(1, 2, 0)]
        panels = [cv2.resize(p, (RENDER_PANEL, RENDER_PANEL), interpolation=cv2.INTER_NEAREST) for p in panels]
        world = self.top_down_map()
        width = max(1, round(world.shape[1] * RENDER_PANEL / world.shape[0]))
        panels.append(cv2.resize(world, (width, RENDER_PANEL), interpolation=cv2.INTER_AREA))
        return np.concatenate(panels, axis=1)
