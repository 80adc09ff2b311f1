"""VisNav-House-v0: the generator, the lattice, rewards, observations, checkers, and the scene's
rendering and memory across house loads."""

import dataclasses
import hashlib
import os
import subprocess
import sys
import warnings

import cv2
import gymnasium as gym
import numpy as np
import pytest

import sb3_aux  # noqa: F401  (registers the environment IDs)
from sb3_aux.cli import main as cli_main
from sb3_aux.envs.house_env import HEADING_YAWS, N_HEADINGS, HouseNavEnv
from sb3_aux.envs.house_layout import generate_house
from sb3_aux.envs.house_scene import HouseScene, house_mesh
from sb3_aux.envs.lattice import BACKWARD, FORWARD, HEADING_STEPS, TERMINATE, TURN_LEFT, TURN_RIGHT, largest_component

FINGERPRINT = """
import hashlib, numpy as np
from sb3_aux.envs.house_env import HouseNavEnv
env = HouseNavEnv(house_seed=7)
obs, info = env.reset(seed=3)
digest = hashlib.sha256()
for step in range(12):
    for key in ("image", "goal", "depth"):
        digest.update(np.ascontiguousarray(obs[key]).tobytes())
    digest.update(repr(info["position"]).encode())
    obs, *_, info = env.step(step % 4)
layout = env.layout
digest.update(repr((layout.shape, layout.walls, [i.footprint for i in layout.items])).encode())
print(digest.hexdigest())
"""


@pytest.fixture(scope="module")
def env():
    environment = HouseNavEnv(house_seed=5)
    yield environment
    environment.close()


def layout_digest(seed: int) -> str:
    layout = generate_house(seed)
    return hashlib.sha256(repr((layout.shape, layout.walls, [i.footprint for i in layout.items])).encode()).hexdigest()


def test_same_seed_same_house_and_images_across_processes():
    runs = [subprocess.run([sys.executable, "-c", FINGERPRINT], capture_output=True, text=True, check=True) for _ in range(2)]
    in_process = {}
    exec(FINGERPRINT.replace("print(digest.hexdigest())", "result = digest.hexdigest()"), in_process)
    assert runs[0].stdout.strip() == runs[1].stdout.strip() == in_process["result"]


def test_a_thousand_distinct_houses():
    assert len({layout_digest(seed) for seed in range(1000)}) == 1000


@pytest.mark.parametrize("seed", [0, 1, 2, 17, 99, 123456])
def test_every_reachable_pose_connects_to_every_other(seed):
    layout = generate_house(seed)
    assert 2 <= len(layout.rooms) <= 6
    assert np.array_equal(largest_component(layout.free), layout.free)
    env = HouseNavEnv(house_seed=seed)
    try:
        dist = env.graph.distances_to(np.array([0]))
        assert np.all(dist >= 0), "some state cannot be reached from state 0"
        assert len(env.goal_candidates) > 0
    finally:
        env.close()


def test_moves_turns_and_collisions(env):
    env.reset(seed=0)
    graph = env.graph
    blocked = np.flatnonzero(graph.transitions[:, FORWARD] == np.arange(graph.n_states))
    free = np.flatnonzero(graph.transitions[:, FORWARD] != np.arange(graph.n_states))
    env.state = int(free[0])
    before = env.graph.pose(env.state)
    _, reward, terminated, _, info = env.step(FORWARD)
    step = HEADING_STEPS[before.heading] * 0.2
    assert info["position"].x == pytest.approx(before.x + step[0]) and info["position"].y == pytest.approx(before.y + step[1])
    assert not info["collided"] and reward == 0.0 and not terminated
    assert info["traveled_distance"] == pytest.approx(0.2)
    _, _, _, _, info = env.step(BACKWARD)
    assert info["position"][:2] == pytest.approx(before[:2])
    _, _, _, _, info = env.step(TURN_LEFT)
    assert info["position"].heading == (before.heading + 1) % 4
    _, _, _, _, info = env.step(TURN_RIGHT)
    _, _, _, _, info = env.step(TURN_RIGHT)
    assert info["position"].heading == (before.heading - 1) % 4
    env.state = int(blocked[0])
    before = env.graph.pose(env.state)
    obs, reward, terminated, _, info = env.step(FORWARD)
    assert info["collided"] and info["position"] == before and reward == 0.0 and not terminated
    assert obs["last_action"].tolist() == [1, 0, 0, 0, 0]


def test_blocked_cells_are_really_near_an_obstacle():
    layout = generate_house(11)
    from sb3_aux.envs.house_layout import AGENT_RADIUS, clearance

    points = np.argwhere(layout.free) * 0.2
    assert clearance(points, layout.obstacles()).min() > AGENT_RADIUS


def test_collision_and_turn_rewards_are_passed_to_the_house_world():
    env = HouseNavEnv(house_seed=5, collision_reward=-0.01, turn_reward=-0.02)
    env.reset(seed=0)
    env.state = int(np.flatnonzero(env.graph.transitions[:, FORWARD] == np.arange(env.graph.n_states))[0])
    _, reward, _, _, info = env.step(FORWARD)
    assert info["collided"] and reward == -0.01
    _, reward, _, _, info = env.step(TURN_LEFT)
    assert not info["collided"] and reward == -0.02
    env.close()


def test_rewards_and_termination(env):
    obs, info = env.reset(seed=1)
    assert info["shortest_path_length"] > 1
    _, reward, terminated, truncated, info = env.step(TERMINATE)
    assert (reward, terminated, truncated, info["success"]) == (0.0, True, False, False)  # A2C-VN's reward, the default
    # The success region: the goal cell and its 8 neighbours, same heading; two cells away fails.
    env.reset(seed=2)
    goal = env.goal_state
    cell, heading = env.graph.cell_and_heading(goal)
    for offset, expected in (((0, 0), True), ((1, 1), True), ((2, 0), False), ((0, 0, 1), False)):
        target = cell + np.array(offset[:2])
        try:
            state = env.graph.state_of(target, heading + (offset[2] if len(offset) > 2 else 0))
        except ValueError:
            continue  # that neighbour is not free in this house
        env.reset(seed=2)
        env.state = state
        _, reward, terminated, _, info = env.step(TERMINATE)
        assert info["success"] is expected and reward == (1.0 if expected else 0.0) and terminated


def test_shortest_path_oracle_reaches_the_goal(env):
    for episode in range(5):
        _, info = env.reset(seed=100 + episode)
        planned = info["shortest_path_length"]
        total, steps, done = 0.0, 0, False
        while not done:
            _, reward, terminated, truncated, info = env.step(env.shortest_path_action())
            total, steps, done = total + reward, steps + 1, terminated or truncated
        assert total == 1.0 and info["success"] and steps == planned
        assert info["distance_to_goal"] <= 0.3 + 1e-9


def test_observation_spaces_dtypes_and_metric_depth(env):
    obs, info = env.reset(seed=4)
    assert env.observation_space.contains(obs)
    assert obs["image"].shape == obs["goal"].shape == (3, 84, 84) and obs["image"].dtype == np.uint8
    assert obs["depth"].shape == (1, 84, 84) and obs["depth"].dtype == np.float32
    assert obs["last_action"].sum() == 0 and obs["last_reward"][0] == 0
    assert set(info) >= {"position", "goal_position", "distance_to_goal", "shortest_path_length", "traveled_distance", "collided"}
    # Facing a wall: the depth at the image centre is the distance to the wall surface.
    graph = env.graph
    for state in range(0, graph.n_states, 7):
        pose = graph.pose(state)
        step = HEADING_STEPS[pose.heading]
        cell = np.round(np.array(pose[:2]) / 0.2).astype(int)
        if not graph.usable[tuple(cell + step)] and env.layout.room_at(*(np.array(pose[:2]) + step * 0.35)) is None:
            _, depth = env._view(state)
            # The wall surface is 0.25 m from a free cell next to it (walls on half-cell lines).
            assert depth[0, 41:43, 41:43].mean() == pytest.approx(0.25, abs=0.03)
            break
    else:
        pytest.fail("no state facing a wall found")


def test_goals_face_furniture_or_a_decoration_within_a_metre(env):
    from sb3_aux.envs.house_layout import inside_boxes

    walls = np.asarray(env.layout.walls)
    items = np.asarray([item.footprint for item in env.layout.items])
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        pose = env.graph.pose(env.goal_state)
        ahead = np.array(pose[:2]) + HEADING_STEPS[pose.heading] * np.linspace(0, 1.0, 101)[:, None]
        hits_item = inside_boxes(ahead, items).any(axis=1)
        hits_wall = inside_boxes(ahead, walls).any(axis=1)
        assert hits_item.any(), f"goal {pose} faces no item within 1 m"
        assert not hits_wall[: np.argmax(hits_item) + 1].any(), f"goal {pose} faces a bare wall first"
        assert obs["goal"].std() > 5  # textured, not a blank frame


def test_checkers_pass():
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("VisNav-House-v0", house_seed=2).unwrapped
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            gym_check_env(env)
        assert [str(w.message) for w in caught] == []
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sb3_check_env(env)
        # Depth is metric float32 (1, H, W) by design; SB3 mistakes any 3-D box for an image.
        assert all("depth" in str(w.message) for w in caught), [str(w.message) for w in caught]
    finally:
        env.close()


def test_gym_make_time_limit_and_render():
    env = gym.make("VisNav-House-v0", house_seed=3, render_mode="rgb_array")
    try:
        assert env.spec.max_episode_steps == 1000
        env.reset(seed=0)
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.shape[0] == 256 and frame.shape[1] > 3 * 256
    finally:
        env.close()


def test_new_house_every_n_episodes_and_reproducible_by_seed():
    env = HouseNavEnv(episodes_per_house=2)
    try:
        env.reset(seed=9)
        seeds = [env.layout.seed]
        for _ in range(5):
            env.reset()
            seeds.append(env.layout.seed)
        assert seeds[0] == seeds[1] and seeds[2] == seeds[3] and seeds[4] == seeds[5]
        assert len(set(seeds)) == 3 and min(seeds) >= 100  # training houses exclude 0-99
        env.reset(seed=9)
        assert env.layout.seed == seeds[0]
    finally:
        env.close()


def test_curriculum_bounds_start_distance(env):
    env.set_complexity(0.0)
    try:
        for seed in range(5):
            _, info = env.reset(seed=seed)
            assert info["shortest_path_length"] == 2  # one move, then terminate
        env.set_complexity(0.3)
        for seed in range(5):
            _, info = env.reset(seed=seed)
            farthest = env._goal_distances.max()
            assert 2 <= info["shortest_path_length"] <= round(0.3 * farthest) + 1
    finally:
        env.set_complexity(1.0)
    with pytest.raises(ValueError, match="complexity"):
        env.set_complexity(1.5)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"house_seed": -1}, "house_seed must be None or a non-negative int"),
        ({"renderer": "opengl"}, "renderer must be one of"),
        ({"resolution": 16}, "resolution=16 is too small"),
        ({"episodes_per_house": 0}, "episodes_per_house must be a positive int"),
        ({"house_split": "test"}, "house_split must be one of"),
    ],
)
def test_bad_arguments_fail_clearly(kwargs, message):
    with pytest.raises(ValueError, match=message):
        HouseNavEnv(**kwargs)


def test_cli_house_show_writes_a_map(tmp_path, capsys):
    out = tmp_path / "map.png"
    assert cli_main(["house", "show", "--seed", "4", "--out", str(out), "--episode", "1"]) == 0
    picture = cv2.imread(str(out))
    assert picture is not None and picture.shape[0] > 100 and picture.shape[1] > 100
    assert "house 4" in capsys.readouterr().out


def test_egl_renderer_shows_the_same_house():
    tiny, egl = HouseNavEnv(house_seed=3), HouseNavEnv(house_seed=3, renderer="egl")
    try:
        for state in (0, 40, 400):
            (rgb_tiny, depth_tiny), (rgb_egl, depth_egl) = tiny._view(state), egl._view(state)
            # Lighting and texture filtering differ between the two renderers; geometry does not.
            assert np.abs(depth_tiny - depth_egl).mean() < 0.1
            assert np.corrcoef(rgb_tiny.ravel(), rgb_egl.ravel())[0, 1] > 0.5
    finally:
        tiny.close()
        egl.close()


def _resident_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="reads resident memory from /proc")
def test_loading_houses_does_not_leak_memory():
    scene = HouseScene(84)
    try:
        for seed in range(5):  # the first loads grow PyBullet's own pools
            scene.show(generate_house(seed))
        before = _resident_mb()
        for seed in range(5, 45):  # distinct houses, as training draws them: a cache of them would grow too
            scene.show(generate_house(seed))
        # A house mesh given to PyBullet as arrays is never freed (about 3 MB per load, 120 MB here),
        # and PyBullet's file cache keeps one per house loaded from a file (about 1 MB each).
        assert _resident_mb() - before < 20
    finally:
        scene.close()


def assert_same_views(views, others):
    """Each (rgb, depth) of ``views`` shows something and equals its counterpart in ``others``."""
    for (rgb, depth), (other_rgb, other_depth) in zip(views, others, strict=True):
        assert rgb.std() > 0
        np.testing.assert_array_equal(rgb, other_rgb)
        np.testing.assert_array_equal(depth, other_depth)


@pytest.mark.parametrize("seed", [5, 874411])
def test_house_mesh_normals_are_unit_vectors(seed):
    _, normals, _, _ = house_mesh(generate_house(seed))
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)


def test_a_view_renders_the_same_every_time():
    """TinyRenderer appears to renormalise a file mesh's normals in place at every render: while
    the decorations' normals were not unit vectors, this view of house 874411 alternated by one
    colour level between renders (LOG section 19)."""
    env = HouseNavEnv(house_seed=874411)
    try:
        x, y = env.graph.positions(2143)
        pose = (float(x), float(y), float(HEADING_YAWS[2143 % N_HEADINGS]))
        first, *again = [env.render_camera(*pose) for _ in range(3)]
        assert_same_views([first, first], again)
    finally:
        env.close()


def test_a_view_does_not_depend_on_other_scenes_in_the_process():
    """A training process holds one scene, one PyBullet client, per environment: what the others
    show and render must not change a view (LOG section 19)."""
    watched, other = HouseScene(84), HouseScene(84)
    poses = ((1.5, 1.5, 0.0), (2.0, 3.0, 1.6), (3.2, 2.1, 3.9), (2.5, 2.5, 4.7))
    try:
        watched.show(generate_house(21))
        alone = [watched.render(*pose) for pose in poses]
        for seed in (22, 23):
            other.show(generate_house(seed))
            other.render(2.0, 2.0, 0.8)
        assert_same_views(alone, [watched.render(*pose) for pose in poses])
    finally:
        watched.close()
        other.close()


def test_the_house_mesh_file_renders_as_its_arrays():
    """The house mesh goes through an OBJ file (see the leak test above); it must render exactly
    as the same mesh given to PyBullet as arrays."""
    layout = generate_house(11)
    bare = dataclasses.replace(layout, items=[item for item in layout.items if item.mesh is None])  # no furniture files
    from_file, from_arrays = HouseScene(84), HouseScene(84)
    try:
        from_file.show(bare)
        client = from_arrays.client
        vertices, normals, uvs, indices = house_mesh(bare)
        shape = client.createVisualShape(
            client.GEOM_MESH, vertices=vertices.tolist(), indices=indices.tolist(), uvs=uvs.tolist(), normals=normals.tolist()
        )
        body = client.createMultiBody(baseVisualShapeIndex=shape)
        client.changeVisualShape(body, -1, textureUniqueId=client.loadTexture(from_arrays._atlas_path), rgbaColor=[1, 1, 1, 1])
        from_arrays.layout = bare
        poses = ((1.5, 1.5, 0.0), (2.0, 3.0, 1.6), (3.2, 2.1, 3.9))
        assert_same_views([from_file.render(*pose) for pose in poses], [from_arrays.render(*pose) for pose in poses])
    finally:
        from_file.close()
        from_arrays.close()
