"""Training throughput of every AuxA2C preset beside SB3's A2C("MultiInputPolicy"), on CPU.

Each learner trains a fixed number of frames on VisNav-Real-v0 with 16 environments, one
after the other in this process; printed per learner: frames/s (after a short warm-up) and
the peak resident memory of the process so far, plus the replay's allocated bytes.
Targets (issue 4): "paac" at least as fast as SB3 A2C; "ours" at least half as fast as
"paac"; a 16 x 2000 replay at most 1.5 GB.

    python benchmarks/train_throughput.py --frames 20000 [--segments 3] [--dataset PATH] [--threads 2]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
import torch as th
from stable_baselines3 import A2C
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.aux_tasks import AUX_TASK_PRESETS

ENV_ID = "VisNav-Real-v0"
N_ENVS = 16


def peak_memory_gib() -> float:
    """Peak resident set size of this process (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def frames_per_second(model: BaseAlgorithm, frames: int, warmup_frames: int, segments: int) -> float:
    """Median frames/s of ``model.learn`` over ``segments`` timed runs of ``frames / segments``
    frames each, after ``warmup_frames`` untimed ones (the median damps a shared machine's noise)."""
    model.learn(warmup_frames)
    rates = []
    for _ in range(segments):
        start = time.perf_counter()
        model.learn(frames // segments, reset_num_timesteps=False)
        rates.append(frames // segments / (time.perf_counter() - start))
    return float(np.median(rates))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=20_000, help="timed frames per learner")
    parser.add_argument("--warmup-frames", type=int, default=1_280, help="untimed frames first (replay fill, allocation)")
    parser.add_argument("--segments", type=int, default=3, help="timed segments per learner (median reported)")
    parser.add_argument("--dataset", default=None, help="dataset file of VisNav-Real-v0 (default: the bundled one)")
    parser.add_argument("--threads", type=int, default=th.get_num_threads(), help="torch CPU threads")
    parser.add_argument("--presets", nargs="*", default=list(AUX_TASK_PRESETS), help="AuxA2C presets to run")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    env_kwargs = {"verbose": 0} if args.dataset is None else {"dataset_path": args.dataset, "verbose": 0}

    print(f"{ENV_ID}, {N_ENVS} envs, CPU, {args.threads} threads, {args.frames} timed frames per learner")
    print(f"{'learner':<28}{'frames/s':>10}{'peak RSS GiB':>14}{'replay GB':>11}")
    sb3 = A2C("MultiInputPolicy", make_vec_env(ENV_ID, n_envs=N_ENVS, seed=0, env_kwargs=env_kwargs), seed=0, device="cpu")
    results = {"SB3 A2C MultiInputPolicy": frames_per_second(sb3, args.frames, args.warmup_frames, args.segments)}
    print(f"{'SB3 A2C MultiInputPolicy':<28}{results['SB3 A2C MultiInputPolicy']:>10.0f}{peak_memory_gib():>14.2f}{'-':>11}")
    del sb3
    for preset in args.presets:
        model = AuxA2C("NavPolicy", ENV_ID, aux_tasks=preset, env_kwargs=env_kwargs, seed=0, device="cpu")
        results[preset] = frames_per_second(model, args.frames, args.warmup_frames, args.segments)
        replay = "-" if model.replay_buffer is None else f"{model.replay_buffer.nbytes / 1e9:.2f}"
        print(f"{'AuxA2C ' + preset:<28}{results[preset]:>10.0f}{peak_memory_gib():>14.2f}{replay:>11}")
        del model
    if "paac" in results:
        print(f"paac / SB3 A2C: {results['paac'] / results['SB3 A2C MultiInputPolicy']:.2f} (target >= 1)")
        if "ours" in results:
            print(f"ours / paac: {results['ours'] / results['paac']:.2f} (target >= 0.5)")


if __name__ == "__main__":
    main()
