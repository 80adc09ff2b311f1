"""VisNav-Room-v0: DMHouse's room (one 5 x 6-cell room, 6-12 objects of 7 kinds on wall cells, the
goal one room cell in front of an object, a new layout every 50 episodes, layouts 0-99 held out)."""

import cv2
import gymnasium as gym
import numpy as np
import pytest

import sb3_aux  # noqa: F401  (registers the environment IDs)
from sb3_aux.cli import main as cli_main
from sb3_aux.envs.house_map import draw_house
from sb3_aux.envs.house_layout import inside_boxes
from sb3_aux.envs.lattice import HEADING_STEPS, largest_component
from sb3_aux.envs.room_env import RoomNavEnv
from sb3_aux.envs.room_layout import LATTICE_SHAPE, N_OBJECTS, OBJECTS, ROOM_CELLS, generate_room
from sb3_aux.registration import env_keywords


@pytest.fixture(scope="module")
def env():
    environment = RoomNavEnv(house_seed=3)
    yield environment
    environment.close()


def test_a_room_is_one_fixed_room_with_six_to_twelve_objects_of_seven_kinds_on_wall_cells():
    kinds, counts = set(), []
    for seed in range(60):
        room = generate_room(seed)
        again = generate_room(seed)  # by the seed alone
        assert repr(again.items) == repr(room.items) and (again.free == room.free).all()
        assert room.shape == LATTICE_SHAPE and len(room.rooms) == 1 and room.doors == []
        assert (room.rooms[0].wall_slot, room.rooms[0].floor_slot, room.ceiling_slot) == \
            (generate_room(0).rooms[0].wall_slot, generate_room(0).rooms[0].floor_slot, generate_room(0).ceiling_slot)
        counts.append(len(room.items))
        kinds |= {item.kind for item in room.items}
        x0, y0, x1, y1 = room.rooms[0].bounds
        cell = ((x1 - x0) / ROOM_CELLS[0], (y1 - y0) / ROOM_CELLS[1])
        cells = []
        for item in room.items:
            fx0, fy0, fx1, fy1 = item.footprint
            assert min(fx0 - x0, fy0 - y0, x1 - fx1, y1 - fy1) < 0.05, item  # its back against a wall
            centre = ((fx0 + fx1) / 2 - x0, (fy0 + fy1) / 2 - y0)
            column, row = int(centre[0] // cell[0]), int(centre[1] // cell[1])
            assert column in (0, ROOM_CELLS[0] - 1) or row in (0, ROOM_CELLS[1] - 1), item  # a wall cell
            cells.append((column, row))
        assert len(set(cells)) == len(cells)  # one object per cell
        assert (largest_component(room.free) == room.free).all()  # every free cell reachable
    assert N_OBJECTS[0] <= min(counts) and max(counts) <= N_OBJECTS[1] and len(set(counts)) > 3
    assert kinds == set(OBJECTS) and len(OBJECTS) == 7
    assert generate_room(1).items != generate_room(2).items
    # A kind looks the same in every layout: its parts differ by where it stands and which way it faces only.
    for kind in OBJECTS:
        shapes = {tuple(sorted((part.shape, *np.round(sorted(part.half_extents[:2]), 9), round(part.half_extents[2], 9),
                                repr(part.material)) for part in item.parts))
                  for seed in range(30) for item in generate_room(seed).items if item.kind == kind}
        assert len(shapes) == 1, kind


def test_each_goal_faces_its_object_from_the_room_cell_in_front(env):
    room = env.layout
    footprints = np.asarray([item.footprint for item in room.items])
    assert len(room.goal_poses) == len(room.items)
    for k, (i, j, heading) in enumerate(room.goal_poses):
        state = env.graph.state_of((i, j), heading)
        assert state in env.goal_candidates
        position = np.array([i, j]) * 0.2
        ahead = position + HEADING_STEPS[heading] * np.linspace(0, 2.0, 201)[:, None]
        hits = inside_boxes(ahead, footprints)
        first = int(np.argmax(hits.any(axis=1)))
        assert hits.any() and hits[first, k], f"goal {k} at {(i, j, heading)} does not face its {room.items[k].kind}"
        # A room cell (1.1 m) from the object's cell centre: its front face 1.5 cells from the wall, less its depth.
        assert 0.9 <= first / 100 <= 1.5, (k, first)


def test_the_shortest_path_agent_reaches_every_goal_and_the_contract_is_the_houses(env):
    for episode in range(4):
        obs, info = env.reset(seed=200 + episode)
        assert env.observation_space.contains(obs) and obs["image"].shape == obs["goal"].shape == (3, 84, 84)
        assert np.array_equal(obs["goal"], env._view(env.goal_state)[0])  # the view from the goal pose
        planned, total, steps, done = info["shortest_path_length"], 0.0, 0, False
        while not done:
            _, reward, terminated, truncated, info = env.step(env.shortest_path_action())
            total, steps, done = total + reward, steps + 1, terminated or truncated
        assert total == 1.0 and info["success"] and steps == planned


def test_a_new_layout_every_fifty_episodes_and_evaluation_layouts_held_out():
    env = gym.make("VisNav-Room-v0").unwrapped
    evaluation = gym.make("VisNav-Room-v0", house_split="evaluation").unwrapped
    try:
        assert gym.spec("VisNav-Room-v0").max_episode_steps == 1000 and env.episodes_per_house == 50
        env.reset(seed=5)
        seeds = [env.layout.seed]
        for _ in range(100):
            env.reset()
            seeds.append(env.layout.seed)
        assert len(set(seeds[:50])) == 1 and len(set(seeds[50:100])) == 1 and seeds[100] != seeds[99]
        assert min(seeds) >= 100
        evaluation.reset(seed=5)
        assert evaluation.layout.seed < 100
    finally:
        env.close()
        evaluation.close()
    assert env_keywords("VisNav-Room-v0") == env_keywords("VisNav-House-v0")


def test_cli_draws_a_room_beside_its_goal_images(tmp_path, capsys):
    out = tmp_path / "room.png"
    assert cli_main(["house", "show", "--room", "--seed", "4", "--out", str(out)]) == 0
    picture = cv2.imread(str(out))
    map_only = draw_house(generate_room(4))
    assert picture.shape[0] == map_only.shape[0] and picture.shape[1] > map_only.shape[1] + map_only.shape[0] // 2
    assert "house 4: 1 rooms" in capsys.readouterr().out
