"""What the non-finite guard costs (issue 54: at most 2 % of frames/s).

The guard checks every environment step's rewards and float observations
(``EnvStepRecorder.check_finite``) and every update's loss and gradient norm (two scalar tests
beside the ``.item()`` calls the logger makes anyway). This times the per-step check inside real
training: ``learn`` runs with ``check_finite`` wrapped by a clock, and the figure is the check's
share of the same ``learn`` call's time, both measured in one process, so a shared machine's
noise falls on both.

    python benchmarks/finite_check_cost.py [--method ours] [--frames 20000] [--env VisNav-Real-v0]
"""

from __future__ import annotations

import argparse
import time

import torch as th

from sb3_aux import AuxA2C
from sb3_aux.aux_a2c.aux_a2c import EnvStepRecorder

N_ENVS = 16


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--method", default="ours", help="aux_tasks preset (default ours)")
    parser.add_argument("--frames", type=int, default=20_000, help="frames timed, after 2,000 untimed (default 20,000)")
    parser.add_argument("--env", default="VisNav-Real-v0")
    args = parser.parse_args()
    th.set_num_threads(1)
    model = AuxA2C("NavPolicy", args.env, aux_tasks=args.method, n_envs=N_ENVS, seed=0, device="cpu",
                   env_kwargs={"verbose": 0} if args.env == "VisNav-Real-v0" else None)
    model.learn(2_000)  # warm-up: the dataset's layout, the first allocations

    checked = {"seconds": 0.0, "calls": 0}
    unguarded = EnvStepRecorder.check_finite

    def timed(self: EnvStepRecorder, observations, rewards) -> None:
        start = time.perf_counter()
        unguarded(self, observations, rewards)
        checked["seconds"] += time.perf_counter() - start
        checked["calls"] += 1

    EnvStepRecorder.check_finite = timed
    start = time.perf_counter()
    model.learn(args.frames, reset_num_timesteps=False)
    total = time.perf_counter() - start
    EnvStepRecorder.check_finite = unguarded
    print(f"{args.method} on {args.env}, {N_ENVS} envs, one thread: {args.frames / total:.0f} frames/s; the per-step "
          f"check took {checked['seconds'] / checked['calls'] * 1e6:.0f} us a step ({checked['calls']} steps of "
          f"{N_ENVS} envs), {100 * checked['seconds'] / total:.2f} % of learn's time")


if __name__ == "__main__":
    main()
