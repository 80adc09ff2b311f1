"""Navigation metrics of the paper (SR, MT, MS, GD) plus SPL, on a fixed, seeded task list.

Episode ``k`` of an evaluation with ``seed=s`` starts with ``env.reset(seed=s + k)``, so two
models (or a model and a reference agent) evaluated with the same ``seed`` and ``n_episodes``
on the same environment meet exactly the same goals and starts.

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


def _check_single_env(env: Any) -> gym.Env:
    if hasattr(env, "env_method") or not isinstance(env, gym.Env):
        raise TypeError(
            f"evaluate_navigation needs one gymnasium environment, got {type(env).__name__}; "
            "build it with gym.make(env_id, **env_kwargs) (not a VecEnv)."
        )
    return env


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


def run_episode(
    model_or_agent: Predictor, env: gym.Env, reset_seed: int, deterministic: bool, episode: int = 0
) -> EpisodeResult:
    """One episode from ``env.reset(seed=reset_seed)`` until termination or the time limit.

    The recurrent state is handled as sb3-contrib's ``RecurrentPPO`` evaluation does: ``state``
    starts as None, ``episode_start`` is True at the first step only (the policy resets its LSTM
    state there), and the state returned by ``predict`` goes into the next call.
    """
    observation, info = env.reset(seed=reset_seed)
    shortest_path_length = int(info["shortest_path_length"])
    state = None
    episode_start = np.ones((1,), dtype=bool)
    length = 0
    while True:
        action, state = model_or_agent.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        observation, _, terminated, truncated, info = env.step(int(np.asarray(action).item()))
        episode_start = np.zeros((1,), dtype=bool)
        length += 1
        if terminated or truncated:
            return EpisodeResult(
                episode=episode,
                reset_seed=reset_seed,
                success=bool(info["success"]),
                length=length,
                traveled_distance=float(info["traveled_distance"]),
                final_distance_to_goal=float(info["distance_to_goal"]),
                shortest_path_length=shortest_path_length,
                truncated=bool(truncated and not terminated),
            )


def evaluate_navigation(
    model_or_agent: Predictor,
    env: gym.Env,
    n_episodes: int = 1000,
    seed: int = 0,
    deterministic: bool = False,
) -> NavigationMetrics:
    """Run ``n_episodes`` episodes, episode ``k`` from ``env.reset(seed=seed + k)``; return the metrics.

    :param model_or_agent: anything with SB3's ``predict(obs, state, episode_start,
        deterministic)``: an SB3 / sb3-contrib model (recurrent ones included), ``AuxA2C``, or
        :class:`~sb3_aux.envs.agents.ShortestPathAgent` (built on this ``env``) /
        :class:`~sb3_aux.envs.agents.RandomAgent`
    :param env: one sb3-aux environment from ``gym.make`` (its time limit ends long episodes)
    :param n_episodes: episodes to run (the paper: 1000)
    :param seed: seed of the task list (and, for a stochastic SB3 model, of torch's sampling)
    :param deterministic: greedy actions; A2C-VN evaluated the stochastic policy (the default)
    """
    env = _check_single_env(env)
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be at least 1, got {n_episodes}.")
    _check_spaces(model_or_agent, env)
    if hasattr(model_or_agent, "set_random_seed") and hasattr(model_or_agent, "policy"):
        # Seeds torch too, so a stochastic policy's samples repeat from one run to the next.
        from stable_baselines3.common.utils import set_random_seed

        set_random_seed(seed)
    episodes = tuple(
        run_episode(model_or_agent, env, reset_seed=seed + k, deterministic=deterministic, episode=k)
        for k in range(n_episodes)
    )
    return NavigationMetrics(episodes)


def format_metrics_table(rows: dict[str, NavigationMetrics]) -> str:
    """A plain-text table, one row per evaluated model or agent (paper Tables 2-3 style)."""
    header = ["", *METRIC_NAMES, "n"]
    lines = [header]
    for name, metrics in rows.items():
        summary = metrics.summary()
        lines.append([name, *(f"{summary[key]:.3f}" for key in METRIC_NAMES), str(summary["n_episodes"])])
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    return "\n".join("  ".join(cell.rjust(width) for cell, width in zip(line, widths)) for line in lines)
