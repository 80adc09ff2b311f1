"""Throughput of the simulated environments in one process: raw render time, steps/s, cache hit
rate, memory; VisNav-House-v0 and VisNav-Room-v0 in the same run, the room's steps/s also as a
ratio of the houses' (issue 56: at least 1).

Usage: python benchmarks/env_throughput.py [--steps 5000] [--resolution 84] [--envs VisNav-Room-v0]

Two random policies are measured: uniform over the 5 actions (episodes end after about 5
steps, so most steps see a pose for the first time) and a random walk that never terminates
(episodes run to the time limit and revisit poses, as a learning agent does once it stops
terminating at random).

Layout loads are timed on their own, with the memory they leave behind: a house (or room layout)
is loaded every ``episodes_per_house`` episodes (50) in each environment, thousands of times in a
long run, so any memory a load does not give back adds up over training.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import sb3_aux  # noqa: F401  (registers the environment IDs)

from sb3_aux.envs.house_env import HouseNavEnv
from sb3_aux.envs.house_layout import HouseLayout, generate_house
from sb3_aux.envs.house_scene import HouseScene
from sb3_aux.envs.lattice import N_HEADINGS, TERMINATE
from sb3_aux.envs.room_env import RoomNavEnv
from sb3_aux.envs.room_layout import generate_room

ENVIRONMENTS: dict[str, tuple[type[HouseNavEnv], Callable[[int], HouseLayout]]] = {
    "VisNav-House-v0": (HouseNavEnv, generate_house), "VisNav-Room-v0": (RoomNavEnv, generate_room)}
"""Environment id -> its class and layout generator."""


def raw_render_ms(env_id: str, resolution: int, n: int = 200) -> float:
    env = ENVIRONMENTS[env_id][0](house_seed=0, resolution=resolution, render_cache_mb=0)
    states = np.random.default_rng(0).integers(0, env.graph.n_states, n)
    start = time.perf_counter()
    for state in states:
        x, y = env.graph.positions(state)
        env.render_camera(float(x), float(y), float(np.pi / 2 * (state % N_HEADINGS)))
    env.close()
    return (time.perf_counter() - start) / n * 1000


def resident_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def house_loads(env_id: str, resolution: int, n_houses: int = 30, n_warm: int = 5) -> tuple[float, float]:
    """Milliseconds per layout load and MB of memory each load keeps, over ``n_houses`` distinct
    layouts (as training draws them, so a per-layout cache would show) after ``n_warm`` others."""
    scene = HouseScene(resolution)
    layouts = [ENVIRONMENTS[env_id][1](seed) for seed in range(n_warm + n_houses)]
    for layout in layouts[:n_warm]:
        scene.show(layout)
    before, start = resident_mb(), time.perf_counter()
    for layout in layouts[n_warm:]:
        scene.show(layout)
    elapsed_ms, kept_mb = (time.perf_counter() - start) / n_houses * 1000, (resident_mb() - before) / n_houses
    scene.close()
    return elapsed_ms, kept_mb


def steps_per_second(env_id: str, resolution: int, steps: int, terminate: bool) -> tuple[float, float]:
    env = gym.make(env_id, resolution=resolution, episodes_per_house=50)
    rng = np.random.default_rng(0)
    n_actions = TERMINATE + 1 if terminate else TERMINATE
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(n_actions)))
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    house = env.unwrapped
    hit_rate = house.cache_hits / max(1, house.cache_hits + house.cache_misses)
    env.close()
    return steps / elapsed, hit_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--resolution", type=int, default=84)
    parser.add_argument("--envs", nargs="+", default=list(ENVIRONMENTS), choices=list(ENVIRONMENTS))
    args = parser.parse_args()
    rates: dict[tuple[str, str], float] = {}
    for env_id in args.envs:
        render_ms = raw_render_ms(env_id, args.resolution)
        print(f"{env_id} raw render ({args.resolution}x{args.resolution}, TinyRenderer): {render_ms:.2f} ms/frame = "
              f"{1000 / render_ms:.0f} frames/s")
        load_ms, kept_mb = house_loads(env_id, args.resolution)
        print(f"{env_id} layout load: {load_ms:.0f} ms, memory kept per load {kept_mb:.2f} MB")
        for terminate, label in ((True, "uniform random (5 actions)"), (False, "random walk, no terminate")):
            rate, hits = steps_per_second(env_id, args.resolution, args.steps, terminate)
            rates[env_id, label] = rate
            print(f"{env_id} {label:28s}: {rate:7.0f} steps/s = {rate * render_ms / 1000:.2f}x raw render rate, "
                  f"cache hit rate {hits:.1%}")
    for (env_id, label), rate in rates.items():
        if env_id != "VisNav-House-v0" and ("VisNav-House-v0", label) in rates:
            print(f"{env_id} / VisNav-House-v0, {label}: {rate / rates['VisNav-House-v0', label]:.2f}x steps/s")
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory (RSS): {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
