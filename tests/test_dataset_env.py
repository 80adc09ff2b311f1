"""VisNav-Real-v0 on a file laid out by hand exactly like A2C-VN's."""

from __future__ import annotations

import copy
import warnings

import gymnasium as gym
import numpy as np
import pytest
from dataset_helpers import (
    A2CVN_OFFSET,
    EMPTY_CELL,
    PARTIAL_CELL,
    RESOLUTION,
    confuse_every_goal,
    confuse_one_goal,
    decode_view,
    depth_metres,
    images_per_slot,
    slot_colour,
    write_a2cvn_file,
)
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import sb3_aux  # noqa: F401  (registers the environment IDs)
from sb3_aux.envs.agents import RandomAgent, ShortestPathAgent
from sb3_aux.envs.dataset_env import DatasetNavEnv, prepared_dataset
from sb3_aux.envs.lattice import BACKWARD, FORWARD, HEADING_STEPS, TERMINATE, TURN_LEFT, TURN_RIGHT, GoalDistances


@pytest.fixture(scope="module")
def a2cvn_file(tmp_path_factory):
    return write_a2cvn_file(tmp_path_factory.mktemp("a2cvn") / "turtle_room_compiled.hdf5")


@pytest.fixture()
def env(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0)
    yield env
    env.close()


def start_at(env: DatasetNavEnv, cell: tuple[int, int], heading: int, goal: tuple[int, int, int] = (0, 0, 2)):
    goal_state = env.graph.state_of(goal[:2], goal[2])
    return env.reset(seed=0, options={"start_state": env.graph.state_of(cell, heading), "goal_state": goal_state})


def where(observation) -> tuple[int, int, int]:
    x, y, r, _ = decode_view(observation["image"])
    return x, y, r


def test_usable_cells_and_goals_follow_a2cvn(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0, distinct_goals=False)  # A2C-VN's goals
    usable = env.graph.usable
    assert usable.sum() == 5 * 4 - 2
    assert not usable[PARTIAL_CELL] and not usable[EMPTY_CELL]
    for state in env.goal_candidates:
        (i, j), r = env.graph.cell_and_heading(state)
        ahead = np.array([i, j]) + HEADING_STEPS[r]
        inside = (0 <= ahead).all() and (ahead < usable.shape).all()
        assert not inside or not usable[tuple(ahead)], "a goal must face an edge or an unusable cell"
    # Every state facing an edge or an unusable cell is a goal candidate.
    facing_edges, facing_partial_cell, facing_empty_cell = 4 + 3 + 5 + 4, 4, 2
    assert len(env.goal_candidates) == facing_edges + facing_partial_cell + facing_empty_cell


def test_world_positions_follow_the_stored_map_positions(env):
    assert env.graph.origin == pytest.approx((-0.2 * A2CVN_OFFSET[0], -0.2 * A2CVN_OFFSET[1]), abs=0.02)
    _, info = start_at(env, (3, 1), 0)
    assert (info["position"].x, info["position"].y) == pytest.approx(((3 - 2) * 0.2, (1 - 3) * 0.2), abs=0.02)


@pytest.mark.parametrize("heading", range(4))
def test_forward_and_backward_along_each_heading(env, heading):
    observation, _ = start_at(env, (1, 1), heading)
    assert where(observation) == (1, 1, heading)
    observation, reward, terminated, truncated, info = env.step(FORWARD)
    expected = np.array([1, 1]) + HEADING_STEPS[heading]
    assert where(observation) == (*expected, heading)
    assert not info["collided"] and info["traveled_distance"] == pytest.approx(0.2)
    assert (reward, terminated, truncated) == (0.0, False, False)
    observation, *_ = env.step(BACKWARD)
    assert where(observation) == (1, 1, heading)


def test_turns_change_only_the_heading(env):
    observation, _ = start_at(env, (1, 2), 0)
    for expected_heading in (1, 2, 3, 0):
        observation, *_ = env.step(TURN_LEFT)
        assert where(observation) == (1, 2, expected_heading)
    for expected_heading in (3, 2, 1, 0):
        observation, *_, info = env.step(TURN_RIGHT)
        assert where(observation) == (1, 2, expected_heading)
    assert info["traveled_distance"] == 0.0


@pytest.mark.parametrize(
    "cell, heading, action",
    [
        ((0, 1), 2, FORWARD),  # the grid's edge
        ((0, 1), 0, BACKWARD),
        ((2, 1), 1, FORWARD),  # into the cell that lacks heading 3
        ((3, 2), 0, BACKWARD),
        ((4, 2), 1, FORWARD),  # into the empty cell
    ],
)
def test_blocked_moves_stay_put(env, cell, heading, action):
    start_at(env, cell, heading)
    observation, reward, terminated, _, info = env.step(action)
    assert where(observation) == (*cell, heading)
    assert info["collided"] and info["traveled_distance"] == 0.0
    assert reward == 0.0 and not terminated


@pytest.mark.parametrize(
    "cell, heading, success",
    [
        ((0, 0), 2, True),  # the goal itself
        ((1, 1), 2, True),  # diagonal neighbour (0.28 m): success under the paper's Euclidean rule
        ((0, 1), 2, True),
        ((2, 0), 2, False),  # one cell further (0.4 m)
        ((1, 2), 2, False),  # 0.45 m
        ((0, 0), 1, False),  # right place, wrong heading
    ],
)
def test_terminate_succeeds_within_0_3_m_with_the_goal_heading(env, cell, heading, success):
    start_at(env, cell, heading, goal=(0, 0, 2))
    _, reward, terminated, _, info = env.step(TERMINATE)
    assert terminated and info["success"] is success and info["is_success"] is success
    assert reward == (1.0 if success else 0.0)  # A2C-VN's reward, the default


def test_distinct_goals_leave_out_a_goal_whose_view_matches_a_wrong_place(tmp_path, capsys):
    path = write_a2cvn_file(tmp_path / "confused.hdf5").resolve()
    goal, _ = confuse_one_goal(path)
    every = DatasetNavEnv(path, augment=False, verbose=0, distinct_goals=False)
    distinct = DatasetNavEnv(path, augment=False, verbose=0, distinct_goals=True)
    confusion = prepared_dataset(path, RESOLUTION).view_confusion
    assert goal in every.goal_candidates and goal not in distinct.goal_candidates
    assert set(distinct.goal_candidates) == {int(g) for g in every.goal_candidates if confusion[g] == 0.0}
    assert not every.distinct_goals and distinct.distinct_goals
    default = DatasetNavEnv(path, augment=False)  # "auto": the distinct ones, since the file has some
    assert default.distinct_goals and np.array_equal(default.goal_candidates, distinct.goal_candidates)
    assert capsys.readouterr().out.rstrip().endswith(
        f"goals: {len(distinct.goal_candidates)} of its {len(every.goal_candidates)} goal states, the distinct views)")
    drawn = set()
    for seed in range(60):
        distinct.reset(seed=seed)
        drawn.add(distinct.goal_state)
    assert drawn <= set(distinct.goal_candidates) and len(drawn) > 1
    with pytest.raises(ValueError, match="distinct_goals must be True, False or 'auto', got 'yes'"):
        DatasetNavEnv(path, augment=False, verbose=0, distinct_goals="yes")
    confuse_every_goal(path)
    with pytest.raises(ValueError, match="has no goal state whose views are all distinct .* use distinct_goals='auto' "
                                         "or False"):
        DatasetNavEnv(path, augment=False, verbose=0, distinct_goals=True)
    default = DatasetNavEnv(path, augment=False)  # "auto" on a file without distinct views: every goal
    assert not default.distinct_goals and np.array_equal(default.goal_candidates, every.goal_candidates)
    assert capsys.readouterr().out.rstrip().endswith(f"goals: all {len(every.goal_candidates)} goal states)")


def test_wrong_terminate_reward_is_configurable_and_checked(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0, wrong_terminate_reward=-0.1)  # the paper's reward
    start_at(env, (2, 0), 2, goal=(0, 0, 2))
    _, reward, terminated, _, info = env.step(TERMINATE)
    assert (reward, terminated, info["success"]) == (-0.1, True, False)
    start_at(env, (0, 0), 2, goal=(0, 0, 2))
    assert env.step(TERMINATE)[1] == 1.0
    for bad in (0.5, -2.0, "0", True):
        with pytest.raises(ValueError, match="wrong_terminate_reward must be a number in"):
            DatasetNavEnv(a2cvn_file, augment=False, verbose=0, wrong_terminate_reward=bad)


def test_collision_reward_charges_blocked_moves_only(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0, wrong_terminate_reward=0.0, collision_reward=-0.01)
    start_at(env, (0, 1), 2)  # facing the grid's edge
    observation, reward, terminated, _, info = env.step(FORWARD)
    assert info["collided"] and (reward, terminated) == (-0.01, False)
    assert observation["last_reward"].tolist() == [pytest.approx(-0.01)]
    for action in (TURN_LEFT, FORWARD):  # a turn, then a free move
        _, reward, _, _, info = env.step(action)
        assert not info["collided"] and reward == 0.0
    for bad in (0.01, -1.5, None):
        with pytest.raises(ValueError, match="collision_reward must be a number in \\[-1, 0\\] \\(the paper's 0; A2C-VN's -0.01\\)"):
            DatasetNavEnv(a2cvn_file, augment=False, verbose=0, collision_reward=bad)


@pytest.mark.parametrize("name, choices", [("augment", "True or False"), ("distinct_goals", "True, False or 'auto'")])
def test_switches_take_booleans_only(a2cvn_file, name, choices):
    """A command line's "no" or "False" is a truthy string: refused, not read as True."""
    for bad in ("no", "False", 0, None):
        with pytest.raises(ValueError, match=f"{name} must be {choices}, got {bad!r}"):
            DatasetNavEnv(a2cvn_file, verbose=0, **{name: bad})


def test_dataset_path_and_verbose_of_the_wrong_kind_are_named(a2cvn_file):
    with pytest.raises(TypeError, match="dataset_path must be a path .* or None for the bundled dataset; got 5"):
        DatasetNavEnv(5, verbose=0)
    for bad in ("yes", 2, 1.0):
        with pytest.raises(ValueError, match=f"verbose must be 0 \\(silent\\) or 1 \\(name the dataset used\\), got {bad!r}"):
            DatasetNavEnv(a2cvn_file, verbose=bad)


def test_turn_reward_charges_every_turn_as_a2c_vns_environment_does(a2cvn_file):
    """A2C-VN's reward (its _move reports every turn as a collision): -0.01 per turn and per blocked
    move, 0 for a free move and for a wrong terminate, 1 for a success."""
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0, wrong_terminate_reward=0.0, collision_reward=-0.01,
                        turn_reward=-0.01)
    start_at(env, (0, 1), 2)  # facing the grid's edge
    rewards = [env.step(action)[1] for action in (FORWARD, TURN_LEFT, TURN_RIGHT, TURN_LEFT, FORWARD)]
    assert rewards == [-0.01, -0.01, -0.01, -0.01, 0.0]
    assert env.step(TERMINATE)[1] == 0.0
    assert DatasetNavEnv(a2cvn_file, augment=False, verbose=0).turn_reward == 0.0  # the paper's: turns are free
    for bad in (0.01, float("nan"), "-0.01"):
        with pytest.raises(ValueError, match="turn_reward must be a number in \\[-1, 0\\] \\(the paper's 0; A2C-VN's -0.01\\)"):
            DatasetNavEnv(a2cvn_file, augment=False, verbose=0, turn_reward=bad)


def test_each_step_shows_one_of_the_images_stored_for_the_state(env):
    cell, heading = (3, 1), 0  # 3 stored images
    assert images_per_slot(*cell, heading) == 3
    observation, _ = start_at(env, cell, heading)
    seen = set()
    for _ in range(60):
        for _ in range(4):
            observation, *_ = env.step(TURN_LEFT)
        x, y, r, k = decode_view(observation["image"])
        assert (x, y, r) == (*cell, heading)
        seen.add(k)
    assert seen == {0, 1, 2}


def test_goal_image_is_fixed_for_the_episode_and_shows_the_goal(env):
    observation, _ = start_at(env, (1, 2), 0, goal=(3, 0, 3))
    goal = observation["goal"]
    assert decode_view(goal)[:3] == (3, 0, 3)
    for action in (TURN_LEFT, FORWARD, TURN_RIGHT, FORWARD, BACKWARD):
        observation, *_ = env.step(action)
        np.testing.assert_array_equal(observation["goal"], goal)


def test_depth_is_in_metres(env):
    observation, _ = start_at(env, (3, 2), 1)
    assert observation["depth"].dtype == np.float32 and observation["depth"].shape == (1, 84, 84)
    np.testing.assert_allclose(observation["depth"], depth_metres(3, 2, 1), rtol=1e-6)


def test_curriculum_bounds_the_start_distance(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, complexity=0.0, verbose=0)
    lengths = []
    for seed in range(20):
        _, info = env.reset(seed=seed)
        lengths.append(info["shortest_path_length"])
    assert max(lengths) == 2  # one move, then terminate
    env.set_complexity(1.0)
    lengths = [env.reset(seed=seed)[1]["shortest_path_length"] for seed in range(40)]
    assert max(lengths) > 6


def test_info_deep_copy_shares_immutables_and_copies_what_wrappers_add(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0)
    _, info = env.reset(seed=0)
    info["terminal_observation"] = {"image": np.zeros(3)}  # as SB3's DummyVecEnv adds it
    copied = copy.deepcopy(info)
    assert copied.keys() == info.keys() and copied["position"] is info["position"]
    assert copied["terminal_observation"]["image"] is not info["terminal_observation"]["image"]
    info["terminal_observation"]["image"][0] = 1.0
    assert copied["terminal_observation"]["image"][0] == 0.0


def test_observation_deep_copy_is_independent_and_keeps_its_type(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, verbose=0)
    observation, _ = env.reset(seed=0)
    copied = copy.deepcopy({"terminal_observation": observation})["terminal_observation"]
    assert type(copied) is type(observation) and copied.keys() == observation.keys()
    for key, value in observation.items():
        assert np.array_equal(copied[key], value) and not np.shares_memory(copied[key], value)
    assert env.observation_space.contains(copied)


def test_start_draws_cover_exactly_the_states_within_the_bound():
    # states: 0 at the goal, 4 unreachable; the rest 1, 2, 2, 3 moves away.
    table = GoalDistances(np.array([0, 1, 2, 2, -1, 3]))
    uniforms = np.linspace(0.0, 1.0, 100, endpoint=False)
    assert {table.start_state(1, u) for u in uniforms} == {1}
    assert {table.start_state(2, u) for u in uniforms} == {1, 2, 3}
    assert {table.start_state(99, u) for u in uniforms} == {1, 2, 3, 5}
    with pytest.raises(RuntimeError, match="no start state"):
        GoalDistances(np.array([0, 0, -1])).start_state(1, 0.5)


def test_same_seed_gives_the_same_episodes_with_augmentation(a2cvn_file):
    def rollout(seed: int):
        env = DatasetNavEnv(a2cvn_file, augment=True, verbose=0)
        observation, info = env.reset(seed=seed)
        frames, positions = [observation["image"], observation["goal"], observation["depth"]], [info["position"]]
        actions = np.random.default_rng(1).integers(0, 4, 30)
        for action in actions:
            observation, _, _, _, info = env.step(action)
            frames.append(observation["image"])
            frames.append(observation["depth"])
            positions.append(info["position"])
        return frames, positions

    frames_a, positions_a = rollout(7)
    frames_b, positions_b = rollout(7)
    frames_c, positions_c = rollout(8)
    assert positions_a == positions_b
    for a, b in zip(frames_a, frames_b):
        np.testing.assert_array_equal(a, b)
    assert positions_a != positions_c or any(not np.array_equal(a, c) for a, c in zip(frames_a, frames_c))


def test_on_the_fly_augmentation_changes_views_within_the_spaces(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=True, verbose=0)
    observation, _ = env.reset(seed=3)
    plain = DatasetNavEnv(a2cvn_file, augment=False, verbose=0)
    for _ in range(20):
        assert env.observation_space.contains(observation)
        observation, *_ = env.step(TURN_LEFT)
    # Flat colours: the crop changes nothing, so a difference comes from contrast/brightness/noise.
    (x, y), r = env.graph.cell_and_heading(env.state)
    stored = plain.reset(seed=0, options={"start_state": env.state})[0]["image"]
    assert not np.array_equal(observation["image"], stored)
    assert np.abs(observation["depth"] - depth_metres(x, y, r)).max() <= 0.1 * depth_metres(x, y, r) + 1e-6


IDENTITY_AUGMENTATION = {"max_crop": 0.0, "contrast": [1, 1], "brightness": [1, 1], "max_noise_std": 0.0,
                         "depth_multiply": [1, 1]}


def test_the_dataset_line_names_augmentation_ranges_other_than_a2cvn_s(a2cvn_file, capsys):
    DatasetNavEnv(a2cvn_file, augmentation={"max_crop": 0.0, "contrast": [1, 1]})
    line = capsys.readouterr().out
    assert "using dataset" in line and line.rstrip().endswith(
        "on-the-fly augmentation, max_crop 0.0, contrast (1, 1); goals: 19 of its 22 goal states, the distinct views)")
    DatasetNavEnv(a2cvn_file, augmentation={"max_crop": 0.0, "contrast": [1, 1]})
    DatasetNavEnv(a2cvn_file, augmentation={"max_crop": 0.1})  # A2C-VN's: the plain line
    assert capsys.readouterr().out.rstrip().endswith(", on-the-fly augmentation; goals: 19 of its 22 goal states, "
                                                     "the distinct views)")  # printed once each


@pytest.mark.parametrize("brightness", [1.0, 1.2])
def test_augmentation_ranges_set_the_views_made_on_the_fly(a2cvn_file, brightness):
    # One brightness factor for all channels, nothing else: each view is its stored image times it.
    env = gym.make("VisNav-Real-v0", dataset_path=a2cvn_file, verbose=0, augmentation={
        **IDENTITY_AUGMENTATION, "brightness": [brightness, brightness], "per_channel_brightness_probability": 0.0})
    observation, _ = env.reset(seed=0)
    for action in [TURN_LEFT, FORWARD, TURN_RIGHT, BACKWARD] * 5:
        (x, y), r = env.unwrapped.graph.cell_and_heading(env.unwrapped.state)
        stored = [np.multiply(slot_colour(x, y, r, k), brightness).round().clip(0, 255)
                  for k in range(images_per_slot(x, y, r))]
        assert any(np.array_equal(observation["image"], np.broadcast_to(np.reshape(colour, (3, 1, 1)), (3, RESOLUTION, RESOLUTION)))
                   for colour in stored)
        np.testing.assert_allclose(observation["depth"], depth_metres(x, y, r), rtol=1e-6)
        observation, *_ = env.step(action)


@pytest.mark.parametrize("kwargs, message", [
    ({"augmentation": {"max_cropping": 0.05}}, r"Unknown augmentation field\(s\) \['max_cropping'\]; the fields are"),
    ({"augmentation": {"max_crop": 0.6}}, r"max_crop must be a fraction in \[0, 0.5\)"),
    ({"augmentation": {"contrast": [1.5, 0.75]}}, r"contrast must be a pair \(low, high\) of factors with 0 < low <= high"),
    ({"augmentation": {"max_crop": 0.05}, "augment": False}, "augment=False shows the stored ones as captured"),
    ({"augmentation": "weak"}, "augmentation must be an AugmentationConfig, a dict of its fields or None"),
])
def test_bad_augmentation_is_refused(a2cvn_file, kwargs, message):
    with pytest.raises(ValueError, match=message):
        DatasetNavEnv(a2cvn_file, verbose=0, **kwargs)


def test_augmentation_is_refused_for_stored_augmented_copies(tmp_path):
    path = write_a2cvn_file(tmp_path / "augmented.hdf5", augmented_copies=2)
    with pytest.raises(ValueError, match="stores its own augmented copies, which are shown as they are"):
        DatasetNavEnv(path, verbose=0, augmentation={"max_crop": 0.05})


def test_stored_augmentations_are_used_when_present(tmp_path):
    path = write_a2cvn_file(tmp_path / "augmented.hdf5", augmented_copies=4)
    env = DatasetNavEnv(path, augment=True, verbose=0)
    observation, _ = env.reset(seed=0, options={"start_state": env.graph.state_of((1, 1), 0)})
    copies = set()
    for _ in range(40):
        for _ in range(4):
            observation, *_ = env.step(TURN_LEFT)
        red = int(observation["image"][0, 0, 0])
        copies.add(red - (10 + 40 * 1))
    assert copies == {0, 1, 2, 3}
    env.close()
    assert env._file is None


def test_resolution_other_than_the_file_group_is_resized(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, resolution=64, verbose=0)
    observation, _ = env.reset(seed=0)
    assert observation["image"].shape == (3, 64, 64) and observation["depth"].shape == (1, 64, 64)
    assert env.observation_space.contains(observation)


def test_render_shows_observation_goal_and_map(a2cvn_file):
    env = DatasetNavEnv(a2cvn_file, augment=False, render_mode="rgb_array", verbose=0)
    env.reset(seed=0)
    env.step(FORWARD)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape[0] == 256 and frame.shape[1] > 2 * 256


def test_says_which_dataset_it_uses(tmp_path, capsys):
    path = write_a2cvn_file(tmp_path / "announced.hdf5")
    DatasetNavEnv(path)
    DatasetNavEnv(path)
    out = capsys.readouterr().out
    assert out.count(str(path.resolve())) == 1 and "18 usable cells" in out


# Both checkers flag a float depth map shaped like an image; depth is a metric training target,
# never a policy input (docs/ENVIRONMENTS.md), so these two are expected and nothing else is.
SB3_DEPTH_WARNINGS = ("observation depth is an image but its `dtype`", "observation space depth is an image but the upper")


@pytest.mark.parametrize("augment", [False, True])
def test_gymnasium_and_sb3_checkers_pass(a2cvn_file, augment):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make("VisNav-Real-v0", dataset_path=a2cvn_file, augment=augment, verbose=0).unwrapped)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(gym.make("VisNav-Real-v0", dataset_path=a2cvn_file, augment=augment, verbose=0))
    unexpected = [str(w.message) for w in caught if not any(s in str(w.message) for s in SB3_DEPTH_WARNINGS)]
    assert unexpected == []


def test_time_limit_is_300_steps(a2cvn_file):
    env = gym.make("VisNav-Real-v0", dataset_path=a2cvn_file, verbose=0)
    env.reset(seed=0)
    for step in range(300):
        *_, truncated, _ = env.step(TURN_LEFT)
    assert truncated and step == 299


def test_shortest_path_agent_succeeds_every_episode(a2cvn_file):
    venv = DummyVecEnv([lambda: Monitor(DatasetNavEnv(a2cvn_file, augment=True, verbose=0))] * 4)
    venv.seed(0)
    agent = ShortestPathAgent(venv)
    rewards, lengths = evaluate_policy(agent, venv, n_eval_episodes=40, return_episode_rewards=True)
    assert rewards == [1.0] * 40
    assert max(lengths) <= 20

    single = DatasetNavEnv(a2cvn_file, augment=False, verbose=0)
    agent = ShortestPathAgent(single)
    for seed in range(10):
        observation, info = single.reset(seed=seed)
        for step in range(info["shortest_path_length"]):
            action, _ = agent.predict(observation)
            assert action.shape == ()
            observation, reward, terminated, _, _ = single.step(action)
        assert terminated and reward == 1.0


def test_random_agent_acts_uniformly_and_is_reproducible(a2cvn_file):
    venv = DummyVecEnv([lambda: DatasetNavEnv(a2cvn_file, augment=False, verbose=0)] * 3)
    observation = venv.reset()
    actions, _ = RandomAgent(seed=0).predict(observation)
    assert actions.shape == (3,)
    agent_a, agent_b = RandomAgent(seed=5), RandomAgent(seed=5)
    drawn = np.concatenate([agent_a.predict(observation)[0] for _ in range(500)])
    np.testing.assert_array_equal(drawn, np.concatenate([agent_b.predict(observation)[0] for _ in range(500)]))
    counts = np.bincount(drawn, minlength=5)
    assert counts.min() > 200  # 1500 draws over 5 actions: ~300 each
    single_observation, _ = DatasetNavEnv(a2cvn_file, augment=False, verbose=0).reset(seed=0)
    assert RandomAgent(seed=0).predict(single_observation)[0].shape == ()


def test_a_large_grid_searches_only_the_goals_its_episodes_draw(tmp_path):
    """A 150 x 150 grid has about 600 goal states; searching them all up front took 48 s before the
    first step. Each goal's moves table is made the first time an episode draws it, then shared."""
    from sb3_aux.envs.dataset_format import write_dataset

    side = 150
    grid = np.zeros((side, side, 4, 1), dtype=np.int32)  # every view shows the one stored image
    positions = np.zeros((1, 6), dtype=np.float32)
    path = write_dataset(tmp_path / "floor.hdf5", grid, positions, np.zeros((1, 36, 36, 3), np.uint8),
                         np.ones((1, 36, 36), np.float32), depth_units="metres", source="a large empty floor")
    envs = [DatasetNavEnv(path, augment=False, resolution=36, verbose=0) for _ in range(2)]
    shared = prepared_dataset(path.resolve(), 36).goal_distances
    assert len(envs[0].goal_candidates) == 4 * side and not shared  # each border cell's outward view; none searched yet
    goals = set()
    for seed, env in enumerate(envs):
        env.reset(seed=seed)
        goals.add(env.goal_state)
        assert env.step(TERMINATE)[1] in (1.0, 0.0)
    assert set(shared) == goals  # one search per goal drawn, shared by both environments
