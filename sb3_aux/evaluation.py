"""Navigation metrics of the paper (SR, MT, MS, GD) plus SPL, on a fixed, seeded task list.

Episode ``k`` of an evaluation with ``seed=s`` starts with ``env.reset(seed=s + k)``, so two
models (or a model and a reference agent) evaluated with the same ``seed`` and ``n_episodes``
on the same environment meet exactly the same goals and starts, however many environments
play the list at once.

Definitions (one value per episode, then the mean over episodes):

- ``SR``: success rate (the agent terminated at the goal: ``info["success"]``).
- ``MT``: traveled distance in metres at the end of the episode (``info["traveled_distance"]``).
- ``MS``: episode length in actions (terminate included), over all episodes;
  ``MS_success`` over successful episodes only (what A2C-VN reported; NaN without success).
- ``GD``: distance to the goal position in metres at the end of the episode.
- ``SPL``: success weighted by path length, ``S * l / max(p, l)`` with ``l`` the shortest path
  length *in actions* at the start (``info["shortest_path_length"]``: moves, turns and the
  final terminate) and ``p`` the episode length in actions. On this lattice actions, not metres,
  measure the cost of a path (a turn moves nowhere but costs a step), so SPL is 1 exactly when
  the agent succeeds in the fewest possible actions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, Protocol

import gymnasium as gym
import numpy as np


class Predictor(Protocol):
    """What can be evaluated: an SB3 model (recurrent or not) or a reference agent."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]: ...


METRIC_NAMES = ("SR", "MT", "MS", "MS_success", "GD", "SPL")
"""Keys of :meth:`NavigationMetrics.summary`, in table order."""


@dataclasses.dataclass(frozen=True)
class EpisodeResult:
    """One evaluation episode."""

    episode: int
    reset_seed: int
    success: bool
    length: int
    """Actions taken, terminate included."""
    traveled_distance: float
    final_distance_to_goal: float
    shortest_path_length: int
    """Fewest actions from the start to success (terminate included)."""
    truncated: bool
    """Ended by the time limit."""

    @property
    def spl(self) -> float:
        if not self.success:
            return 0.0
        return self.shortest_path_length / max(self.length, self.shortest_path_length)


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


@dataclasses.dataclass(frozen=True)
class NavigationMetrics:
    """The episodes of one evaluation and their means (see the module docstring for each metric)."""

    episodes: tuple[EpisodeResult, ...]
    SR: float = dataclasses.field(init=False)  # noqa: N815 - the paper's names
    MT: float = dataclasses.field(init=False)  # noqa: N815
    MS: float = dataclasses.field(init=False)  # noqa: N815
    MS_success: float = dataclasses.field(init=False)  # noqa: N815
    GD: float = dataclasses.field(init=False)  # noqa: N815
    SPL: float = dataclasses.field(init=False)  # noqa: N815
    mean_shortest_path_length: float = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        episodes = self.episodes
        means = {
            "SR": _mean([e.success for e in episodes]),
            "MT": _mean([e.traveled_distance for e in episodes]),
            "MS": _mean([e.length for e in episodes]),
            "MS_success": _mean([e.length for e in episodes if e.success]),
            "GD": _mean([e.final_distance_to_goal for e in episodes]),
            "SPL": _mean([e.spl for e in episodes]),
            "mean_shortest_path_length": _mean([e.shortest_path_length for e in episodes]),
        }
        for name, value in means.items():
            object.__setattr__(self, name, value)  # frozen: computed once from the episodes

    def summary(self) -> dict[str, float]:
        """``{"SR": ..., "MT": ..., "MS": ..., "MS_success": ..., "GD": ..., "SPL": ..., "n_episodes": n}``."""
        return {**{name: getattr(self, name) for name in METRIC_NAMES}, "n_episodes": len(self.episodes)}

    def episode_rows(self) -> list[dict[str, Any]]:
        """One flat dict per episode (CSV rows), SPL included."""
        return [{**dataclasses.asdict(e), "spl": e.spl} for e in self.episodes]


def _check_envs(env: Any) -> list[gym.Env]:
    envs = list(env) if isinstance(env, (list, tuple)) else [env]
    for one in envs:
        if hasattr(one, "env_method") or not isinstance(one, gym.Env):
            raise TypeError(
                f"evaluate_navigation needs a gymnasium environment or a list of them, got {type(one).__name__}; "
                "build each with gym.make(env_id, **env_kwargs) (not a VecEnv: its automatic resets "
                "would break the fixed task list)."
            )
    if not envs:
        raise ValueError("evaluate_navigation got an empty list of environments.")
    return envs


def _check_spaces(model_or_agent: Any, env: gym.Env) -> None:
    """A model trained at another resolution fails deep inside torch: say so up front."""
    model_space = getattr(model_or_agent, "observation_space", None)
    if model_space is None or not isinstance(env.observation_space, gym.spaces.Dict):
        return
    for key, space in env.observation_space.spaces.items():
        trained = model_space.spaces.get(key) if isinstance(model_space, gym.spaces.Dict) else None
        if trained is None or trained.shape != space.shape:
            raise ValueError(
                f"the model was trained on observations {key!r} of shape "
                f"{None if trained is None else trained.shape}, the environment gives {space.shape}; "
                "build the environment with the model's settings (e.g. env_kwargs resolution)."
            )


@dataclasses.dataclass
class _Slot:
    """One environment of a lockstep evaluation and the episode it is playing."""

    env: gym.Env
    observation: dict[str, np.ndarray] | None = None
    episode: int | None = None
    """Index in the task list; None once the list is used up."""
    length: int = 0
    shortest_path_length: int = 0


def _play(
    model_or_agent: Predictor, envs: list[gym.Env], n_episodes: int, seed: int, deterministic: bool
) -> list[EpisodeResult]:
    """Episodes ``0..n_episodes-1`` of the task list, each env taking the next one when it finishes.

    All envs step in lockstep, one batched ``predict`` per step. The recurrent state is handled
    as sb3-contrib's evaluation does: ``state`` starts as None, ``episode_start`` is True at the
    first step of each env's episode (the policy resets that env's LSTM state), and the state
    ``predict`` returns goes into the next call. Envs whose task list is used up keep feeding
    their last observation, and their actions are dropped; envs beyond ``n_episodes`` are not
    played at all.
    """
    slots = [_Slot(env) for env in envs[:n_episodes]]
    next_episode = 0
    results: list[EpisodeResult] = []

    def begin(slot: _Slot) -> None:
        nonlocal next_episode
        if next_episode >= n_episodes:
            slot.episode = None
            return
        slot.episode, next_episode = next_episode, next_episode + 1
        slot.observation, info = slot.env.reset(seed=seed + slot.episode)
        slot.length, slot.shortest_path_length = 0, int(info["shortest_path_length"])

    for slot in slots:
        begin(slot)
    state = None
    episode_start = np.ones((len(slots),), dtype=bool)
    while any(slot.episode is not None for slot in slots):
        batch = {key: np.stack([slot.observation[key] for slot in slots]) for key in slots[0].observation}
        actions, state = model_or_agent.predict(batch, state=state, episode_start=episode_start, deterministic=deterministic)
        actions = np.asarray(actions).reshape(len(slots))
        episode_start = np.zeros((len(slots),), dtype=bool)
        for index, slot in enumerate(slots):
            if slot.episode is None:
                continue
            slot.observation, _, terminated, truncated, info = slot.env.step(int(actions[index]))
            slot.length += 1
            if terminated or truncated:
                results.append(
                    EpisodeResult(
                        episode=slot.episode,
                        reset_seed=seed + slot.episode,
                        success=bool(info["success"]),
                        length=slot.length,
                        traveled_distance=float(info["traveled_distance"]),
                        final_distance_to_goal=float(info["distance_to_goal"]),
                        shortest_path_length=slot.shortest_path_length,
                        truncated=bool(truncated and not terminated),
                    )
                )
                begin(slot)
                episode_start[index] = True
    return sorted(results, key=lambda result: result.episode)


def evaluate_navigation(
    model_or_agent: Predictor,
    env: gym.Env | Sequence[gym.Env],
    n_episodes: int = 1000,
    seed: int = 0,
    deterministic: bool = False,
) -> NavigationMetrics:
    """Run ``n_episodes`` episodes, episode ``k`` from ``reset(seed=seed + k)``; return the metrics.

    :param model_or_agent: anything with SB3's ``predict(obs, state, episode_start,
        deterministic)``: an SB3 / sb3-contrib model (recurrent ones included), ``AuxA2C``, or
        :class:`~sb3_aux.envs.agents.ShortestPathAgent` (built on the same env or list) /
        :class:`~sb3_aux.envs.agents.RandomAgent`
    :param env: one sb3-aux environment from ``gym.make`` (its time limit ends long episodes), or
        a list of them to play several episodes at once with batched predictions (much faster
        for a model; the task list is the same, though a stochastic model's samples, and so its
        episodes, depend on how many envs share the batch)
    :param n_episodes: episodes to run (the paper: 1000)
    :param seed: seed of the task list (and, for a stochastic SB3 model, of torch's sampling)
    :param deterministic: greedy actions; A2C-VN evaluated the stochastic policy (the default)
    """
    envs = _check_envs(env)
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be at least 1, got {n_episodes}.")
    _check_spaces(model_or_agent, envs[0])
    if hasattr(model_or_agent, "set_random_seed") and hasattr(model_or_agent, "policy"):
        # Seeds torch too, so a stochastic policy's samples repeat from one run to the next.
        from stable_baselines3.common.utils import set_random_seed

        set_random_seed(seed)
    return NavigationMetrics(tuple(_play(model_or_agent, envs, n_episodes, seed, deterministic)))


def format_metrics_table(rows: dict[str, NavigationMetrics]) -> str:
    """A plain-text table, one row per evaluated model or agent (paper Tables 2-3 style)."""
    header = ["", *METRIC_NAMES, "n"]
    lines = [header]
    for name, metrics in rows.items():
        summary = metrics.summary()
        lines.append([name, *(f"{summary[key]:.3f}" for key in METRIC_NAMES), str(summary["n_episodes"])])
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    return "\n".join("  ".join(cell.rjust(width) for cell, width in zip(line, widths)) for line in lines)
