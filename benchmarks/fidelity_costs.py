"""What the fidelity choices of docs/FIDELITY.md cost in training frames/s, on CPU.

Each variant is an AuxA2C on VisNav-Real-v0 (16 environments, images as stored); after an untimed
warm-up, the variants train in turn, ``--rounds`` times round robin (A B C A B C: the machine's
noise falls on all alike), and the median frames/s of each is printed with its ratio to the
first variant's, measured in the same run:

    python benchmarks/fidelity_costs.py [--frames 1920] [--rounds 3] [--threads 1] [--variants ours ours_mean ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch as th

from sb3_aux.aux_a2c import AuxA2C

VARIANTS: dict[str, dict] = {
    "ours": {"aux_tasks": "ours"},
    "ours_mean": {"aux_tasks": "ours", "aux_options": {"attention_reconstruction": {"reduction": "mean"}}},
    "ours_decoded_84": {"aux_tasks": "ours", "aux_options": {"attention_reconstruction": {"size": 84}}},
    "legacy_ours": {"aux_tasks": "legacy_ours"},
    "ours_per_task_8": {"aux_tasks": "ours", "replay_batching": "per_task"},
    "ours_per_task_16": {"aux_tasks": "ours", "replay_batching": "per_task", "replay_batch_size": 16},
    "a2c_vn_shared_8": {"aux_tasks": "a2c_vn"},
    "a2c_vn_per_task_16": {"aux_tasks": "a2c_vn", "replay_batching": "per_task", "replay_batch_size": 16},
}
"""AuxA2C keyword arguments of each variant: the defaults, the legacy ones, and the A2C-VN-like ones."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=1920, help="timed frames per variant and round")
    parser.add_argument("--warmup-frames", type=int, default=1280, help="untimed frames first (replay fill, allocation)")
    parser.add_argument("--rounds", type=int, default=3, help="round-robin rounds (the median is reported)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS),
                        help="variants to time; ratios are to the first")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    env_kwargs = {"verbose": 0, "augment": False}  # the images as stored, at full difficulty: no schedules
    models = {name: AuxA2C("NavPolicy", "VisNav-Real-v0", env_kwargs=env_kwargs, seed=0, device="cpu", curriculum=None,
                           augmentation_start=None, **VARIANTS[name])
              for name in args.variants}
    for model in models.values():
        model.learn(args.warmup_frames)
    rates: dict[str, list[float]] = {name: [] for name in models}
    for _ in range(args.rounds):
        for name, model in models.items():
            start = time.perf_counter()
            model.learn(args.frames, reset_num_timesteps=False)
            rates[name].append(args.frames / (time.perf_counter() - start))
    baseline = args.variants[0]
    print(f"VisNav-Real-v0, 16 envs, CPU, {args.threads} thread(s), {args.rounds} rounds of {args.frames} frames")
    print(f"{'variant':<22}{'frames/s':>10}{'/ ' + baseline:>16}  rounds")
    for name, values in rates.items():
        ratio = np.median(values) / np.median(rates[baseline])
        print(f"{name:<22}{np.median(values):>10.0f}{ratio:>16.2f}  {', '.join(f'{value:.0f}' for value in values)}")


if __name__ == "__main__":
    main()
