"""evaluate_navigation: the metrics on hand-made episodes, the fixed task list, recurrent models."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from aux_helpers import SMALL_RESOLUTION, room_env_kwargs, small_learner, write_tiny_dataset

import sb3_aux  # noqa: F401  (registers the env ids)
from sb3_aux.envs.agents import RandomAgent, ShortestPathAgent
from sb3_aux.envs.lattice import TERMINATE
from sb3_aux.evaluation import EpisodeResult, NavigationMetrics, evaluate_navigation, format_metrics_table

N_EPISODES = 12


@pytest.fixture(scope="module")
def big_room(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 6 x 4 room: large enough that random actions rarely end at the goal."""
    return write_tiny_dataset(tmp_path_factory.mktemp("eval_room") / "room.hdf5", cells_x=6, cells_y=4,
                              resolution=SMALL_RESOLUTION)


def make_env(dataset: Path, max_episode_steps: int | None = None) -> gym.Env:
    return gym.make("VisNav-Real-v0", max_episode_steps=max_episode_steps, **room_env_kwargs(dataset))


class ScriptedAgent:
    """Plays a fixed action list, then terminates; records what ``predict`` was given."""

    def __init__(self, actions: list[int]):
        self.actions = actions
        self.step = 0
        self.calls: list[tuple[object, bool]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        if episode_start[0]:
            self.step = 0
        self.calls.append((state, bool(episode_start[0])))
        action = self.actions[self.step] if self.step < len(self.actions) else TERMINATE
        self.step += 1
        return np.array(action), ("state", len(self.calls))


def start_infos(dataset: Path, n: int, seed: int) -> list[dict]:
    env = make_env(dataset)
    return [env.reset(seed=seed + k)[1] for k in range(n)]


def test_shortest_path_agent_is_perfect(big_room):
    env = make_env(big_room)
    metrics = evaluate_navigation(ShortestPathAgent(env), env, n_episodes=N_EPISODES, seed=3)
    infos = start_infos(big_room, N_EPISODES, seed=3)
    shortest = [info["shortest_path_length"] for info in infos]
    assert metrics.SR == 1.0
    assert metrics.SPL == 1.0
    assert metrics.MS == metrics.MS_success == pytest.approx(np.mean(shortest))
    assert [e.length for e in metrics.episodes] == shortest
    assert metrics.GD <= 0.3 + 1e-9  # success = within 0.3 m
    assert not any(e.truncated for e in metrics.episodes)


def test_terminating_at_once_scores_what_the_start_was(big_room):
    # Starts are never inside the success region, so an immediate terminate always fails.
    env = make_env(big_room)
    metrics = evaluate_navigation(ScriptedAgent([]), env, n_episodes=N_EPISODES, seed=0)
    infos = start_infos(big_room, N_EPISODES, seed=0)
    assert metrics.SR == 0.0 and metrics.SPL == 0.0 and metrics.MT == 0.0
    assert metrics.MS == 1.0
    assert math.isnan(metrics.MS_success)
    assert metrics.GD == pytest.approx(np.mean([info["distance_to_goal"] for info in infos]))


def test_time_limit_and_traveled_distance(big_room):
    # Forward 3 times then turn forever: at most 3 moves of 0.2 m (fewer where a wall blocks).
    env = make_env(big_room, max_episode_steps=7)
    metrics = evaluate_navigation(ScriptedAgent([0, 0, 0] + [2] * 100), env, n_episodes=4, seed=0)
    assert all(e.truncated and e.length == 7 and not e.success for e in metrics.episodes)
    assert all(0.0 <= e.traveled_distance <= 0.6 + 1e-9 for e in metrics.episodes)
    assert metrics.MS == 7.0 and metrics.SR == 0.0


def test_spl_of_one_episode_is_shortest_over_taken():
    def episode(success: bool, length: int, shortest: int) -> EpisodeResult:
        return EpisodeResult(0, 0, success, length, 0.0, 0.0, shortest, False)

    metrics = NavigationMetrics((episode(True, 10, 5), episode(True, 4, 4), episode(False, 3, 3)))
    assert [e.spl for e in metrics.episodes] == [0.5, 1.0, 0.0]
    assert metrics.SPL == pytest.approx(0.5)
    assert metrics.SR == pytest.approx(2 / 3)
    assert metrics.MS == pytest.approx(17 / 3) and metrics.MS_success == 7.0
    assert "SPL" in format_metrics_table({"x": metrics}).splitlines()[0]


def test_random_agent_is_poor_and_meets_the_same_tasks(big_room):
    env = make_env(big_room)
    random_metrics = evaluate_navigation(RandomAgent(seed=0), env, n_episodes=40, seed=10)
    oracle = evaluate_navigation(ShortestPathAgent(env), env, n_episodes=40, seed=10)
    assert random_metrics.SR < 0.5
    assert random_metrics.SPL < oracle.SPL
    # Same seeds -> the same goals and starts, whatever acts in them.
    assert [e.shortest_path_length for e in random_metrics.episodes] == [e.shortest_path_length for e in oracle.episodes]
    again = evaluate_navigation(RandomAgent(seed=0), env, n_episodes=40, seed=10)
    assert again.episodes == random_metrics.episodes


def test_recurrent_state_is_carried_and_reset_per_episode(big_room):
    agent = ScriptedAgent([2, 0, 3])
    env = make_env(big_room)
    metrics = evaluate_navigation(agent, env, n_episodes=3, seed=0)
    calls_per_episode = [e.length for e in metrics.episodes]
    assert agent.calls[0] == (None, True)
    index = 0
    for length in calls_per_episode:
        if index:  # sb3-contrib's convention: the state goes on, episode_start tells the policy to reset it
            assert agent.calls[index] == (("state", index), True)
        for step in range(1, length):
            assert agent.calls[index + step] == (("state", index + step), False)  # the state it returned
        index += length
    assert len(agent.calls) == index


def test_batched_evaluation_plays_the_same_task_list(big_room):
    envs = [make_env(big_room) for _ in range(3)]
    metrics = evaluate_navigation(ShortestPathAgent(envs), envs, n_episodes=N_EPISODES, seed=3)
    infos = start_infos(big_room, N_EPISODES, seed=3)
    assert [e.episode for e in metrics.episodes] == list(range(N_EPISODES))
    assert [e.shortest_path_length for e in metrics.episodes] == [i["shortest_path_length"] for i in infos]
    assert metrics.SR == 1.0 and metrics.SPL == 1.0
    # More envs than episodes: the spare ones are never reset, and the agent leaves them alone.
    fresh = [make_env(big_room) for _ in range(3)]
    assert evaluate_navigation(ShortestPathAgent(fresh), fresh, n_episodes=2, seed=3).episodes == metrics.episodes[:2]


def test_batched_greedy_model_matches_one_env_at_a_time(big_room):
    # Any mix-up of LSTM states between the batch's rows, or a state not reset when a row starts
    # a new episode, changes the greedy actions of some episode.
    model = small_learner(big_room, aux_tasks="paac", n_envs=1)
    one = evaluate_navigation(model, make_env(big_room, max_episode_steps=30), n_episodes=8, seed=0, deterministic=True)
    envs = [make_env(big_room, max_episode_steps=30) for _ in range(3)]
    batched = evaluate_navigation(model, envs, n_episodes=8, seed=0, deterministic=True)
    assert batched.episodes == one.episodes
    # More envs than episodes: the spare one plays nothing.
    assert evaluate_navigation(model, envs, n_episodes=2, seed=0, deterministic=True).episodes == one.episodes[:2]


def test_recurrent_auxa2c_model_is_reproducible(big_room):
    model = small_learner(big_room, aux_tasks="paac", n_envs=1)
    env = make_env(big_room, max_episode_steps=30)
    first = evaluate_navigation(model, env, n_episodes=3, seed=0, deterministic=False)
    second = evaluate_navigation(model, env, n_episodes=3, seed=0, deterministic=False)
    assert first.episodes == second.episodes
    assert 0.0 <= first.SR <= 1.0 and 1 <= first.MS <= 30


def test_bad_inputs_are_explained(big_room, tmp_path):
    env = make_env(big_room)
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate_navigation(RandomAgent(0), env, n_episodes=0)
    with pytest.raises(TypeError, match="not a VecEnv"):
        evaluate_navigation(RandomAgent(0), object(), n_episodes=1)
    model = small_learner(big_room, aux_tasks="paac", n_envs=1)
    other_resolution = gym.make("VisNav-Real-v0", **{**room_env_kwargs(big_room), "resolution": 64})
    with pytest.raises(ValueError, match="resolution"):
        evaluate_navigation(model, other_resolution, n_episodes=1)
