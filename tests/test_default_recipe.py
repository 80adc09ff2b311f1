"""The defaults train a navigator on a small task: the default command, given only a small grid file
of the tests' (8 cells, 32 views, every wall-facing state a goal) and a budget of 200k frames,
reaches a success rate of 0.8 on the fixed task list (1,000 frames/s would make this a minute; on one
CPU thread at 48 px it takes 6-10 minutes).

The readings play 200 episodes of the environment as the command builds it (full difficulty, A2C-VN's
augmented images: the environment's defaults) with the policy's sampled actions, every 25k frames;
training stops at the first reading of 0.8 or more.
With the default recipe since session 60 (the chain's schedule at 1.4e-3) seed 1 reads 0.435 / 0.425 /
0.535 / 0.74 / 0.845 at 100k / 125k / 150k / 175k / 200k frames on torch's AVX-512 kernels (CI's);
on its AVX2 ones (a seed follows another trajectory on each kernel set) 0.495 at 200k, and the
schedule passes on three trajectories of five (docs/AUX_A2C.md, "The default recipe"). The default
before it passed on seven of seven. A change to the learner or the recipe that slows it fails here.
With Table 1's learning rate (7e-4) the chain's schedule read 0.475 at 200k on AVX-512.
"""

from __future__ import annotations

import json

from aux_helpers import write_tiny_dataset

from sb3_aux.cli import main

FRAME_BUDGET = 200_000
SOLVED = 0.8


def test_the_default_command_solves_a_small_grid(tmp_path) -> None:
    grid = write_tiny_dataset(tmp_path / "grid.hdf5", cells_x=4, cells_y=2, resolution=48)
    env_kwargs = {"dataset_path": str(grid), "resolution": 48, "verbose": 0}
    record = tmp_path / "readings.jsonl"
    stop = {"aux_helpers.StopWhenSolved": {"env_kwargs": env_kwargs, "record": str(record), "threshold": SOLVED}}
    assert main(["train", "--env", "VisNav-Real-v0", "-n", str(FRAME_BUDGET), "-f", str(tmp_path / "logs"), "--seed", "1",
                 "--eval-freq", "-1", "--num-threads", "1", "-params", f"callback:[{stop!r}]",
                 "--env-kwargs", *[f"{key}:{value!r}" for key, value in env_kwargs.items()]]) == 0
    readings = [json.loads(line) for line in record.read_text().splitlines()]
    assert readings[-1]["SR"] >= SOLVED and readings[-1]["frames"] <= FRAME_BUDGET, readings
