"""Training throughput of AuxA2C presets beside SB3's A2C("MultiInputPolicy"), against their compute
floor and, with ``--baseline REF``, against another commit measured in the same run.

Each measurement is a fresh process (``--worker``) that trains one learner on 16 environments: the
frames/s of ``learn`` (median of ``--segments`` timed pieces after an untimed warm-up), the peak
resident memory, the replay's bytes, and the **floor**: the time of the update's compute alone
(``AuxA2C._gradient_step``: forward passes, losses, backward, clip and optimizer step, repeated on one
stored update's tensors; no environment, no acting, no replay sampling, no conversions), as the
frames/s it would allow (``n_envs * n_steps`` frames per update) and the learner's share of it.

``--baseline REF`` checks REF out into a temporary git worktree and measures it in the same run,
interleaved per learner (new, old, new, old, ... over ``--rounds``), so that the noise of a shared
machine falls on both alike; the ratio new/old of the medians is the figure that counts.

``--profile PRESET`` samples one worker per tree with py-spy and prints where the time of its ``learn``
calls goes (acting, environment, replay add, update data, update forward, backward, optimizer + clip,
other: callbacks, logging) as shares (py-spy: ``pip install -e ".[benchmarks]"``).

Targets (issue 52, same-run ratios): ours >= 2x the baseline; ours >= 0.75 of its floor; ours / paac
>= 0.7; houses >= 0.8x the dataset env. A learner ``PRESET+WEIGHTING`` (e.g. ``ours+gradient_cosine``)
is the preset with that ``aux_weighting``, and its frames/s are printed against the preset's (issue 57:
>= 0.75 for the gradient-based weightings, >= 0.95 for the others).

    python benchmarks/train_throughput.py [--frames 20000] [--presets ours paac] [--baseline REF]
        [--rounds 2] [--device cpu|cuda|auto] [--env VisNav-Real-v0] [--profile ours]
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import inspect
import json
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
N_ENVS = 16
SB3_A2C = "sb3_a2c"
"""The learner name of SB3's A2C("MultiInputPolicy") (the others are AuxA2C presets)."""
FLOOR_STEPS = 12
"""Gradient steps timed for the floor (median), after two untimed ones."""
PROFILE_CATEGORIES = ("acting", "environment", "replay add", "update data", "update forward", "backward",
                      "optimizer + clip", "other")


def peak_memory_gib() -> float:
    """Peak resident set size of this process (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def _synchronize(device: str) -> None:
    import torch as th

    if th.device(device).type == "cuda":
        th.cuda.synchronize()


def floor_frames_per_second(model, device: str) -> float | None:
    """Frames/s the update's compute alone allows: ``_gradient_step`` repeated on one update's data
    (None for a learner without it: SB3's A2C, a tree from before the floor existed)."""
    if not (hasattr(model, "_gradient_step") and hasattr(model, "_update_data")):
        return None
    model.policy.set_training_mode(True)
    data = model._update_data()
    times = []
    for step in range(FLOOR_STEPS + 2):
        _synchronize(device)
        start = time.perf_counter()
        model._gradient_step(data)
        _synchronize(device)
        if step >= 2:
            times.append(time.perf_counter() - start)
    return model.n_envs * model.n_steps / float(np.median(times))


def worker(spec: dict) -> dict:
    """One measurement, in this process: ``spec`` as :func:`worker_command` writes it."""
    import torch as th
    from stable_baselines3 import A2C
    from stable_baselines3.common.env_util import make_vec_env

    import sb3_aux
    from sb3_aux.aux_a2c import AuxA2C

    th.set_num_threads(spec["threads"])
    env_kwargs = {"verbose": 0} if spec["dataset"] is None else {"dataset_path": spec["dataset"], "verbose": 0}
    if spec["env"] != "VisNav-Real-v0":
        env_kwargs = {}
    if spec["learner"] == SB3_A2C:
        env = make_vec_env(spec["env"], n_envs=N_ENVS, seed=0, env_kwargs=env_kwargs)
        model = A2C("MultiInputPolicy", env, seed=0, device=spec["device"])
    else:
        # One workload on every commit: the environments as built (full difficulty, augmented images), so
        # the default recipe's schedules are off where the commit has them.
        schedules = {name: None for name in ("curriculum", "augmentation_start")
                     if name in inspect.signature(AuxA2C.__init__).parameters}
        preset, _, weighting = spec["learner"].partition("+")  # "ours+gradient_cosine": Ours with that weighting
        model = AuxA2C("NavPolicy", spec["env"], aux_tasks=preset, env_kwargs=env_kwargs, seed=0,
                       device=spec["device"], **schedules, **({"aux_weighting": weighting} if weighting else {}))
    model.learn(spec["warmup_frames"])
    rates = []
    piece = spec["frames"] // spec["segments"]
    for _ in range(spec["segments"]):
        start = time.perf_counter()
        model.learn(piece, reset_num_timesteps=False)
        rates.append(piece / (time.perf_counter() - start))
    replay = getattr(model, "replay_buffer", None)
    return {
        "fps": float(np.median(rates)),
        "floor_fps": None if spec["profile"] else floor_frames_per_second(model, spec["device"]),
        "peak_rss_gib": peak_memory_gib(),
        "replay_gb": None if replay is None else replay.nbytes / 1e9,
        "package": str(pathlib.Path(sb3_aux.__file__).parent),
    }


def worker_command(tree: pathlib.Path, spec: dict) -> tuple[list[str], dict[str, str]]:
    """The command and environment that measure ``spec`` on the code of ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return [sys.executable, str(pathlib.Path(__file__).resolve()), "--worker", json.dumps(spec)], env


def run_worker(tree: pathlib.Path, spec: dict) -> dict:
    command, env = worker_command(tree, spec)
    done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"measuring {spec['learner']} on {tree} failed:\n{done.stderr[-3000:]}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    expected = tree / "sb3_aux"
    if pathlib.Path(result["package"]).resolve() != expected.resolve():
        raise RuntimeError(f"the worker for {tree} imported sb3_aux from {result['package']}, not {expected}")
    return result


@contextlib.contextmanager
def baseline_tree(ref: str) -> Iterator[pathlib.Path]:
    """A temporary git worktree of this repository at ``ref``, removed afterwards."""
    folder = pathlib.Path(tempfile.mkdtemp(prefix="sb3-aux-baseline-")) / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(folder), ref], check=True,
                   capture_output=True, text=True)
    try:
        yield folder
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(folder)], check=False,
                       capture_output=True)


def profile_category(stack: list[str]) -> str:
    """The category of one sampled stack (outermost frame first), from py-spy's frame names."""
    text = ";".join(stack)
    if "collect_rollouts" in text:
        if "dummy_vec_env.py" in text:
            return "environment"
        if "add_rollout" in text:
            return "replay add"
        return "acting"
    if "train (" in text:
        if "_engine_run_backward" in text or "backward (torch/_tensor.py" in text:
            return "backward"
        if "clip_grad_norm_" in text or "optim/" in text:
            return "optimizer + clip"
        if "_update_data" in text or "replay.py" in text or "sample (" in text:
            return "update data"
        return "update forward"
    return "other"


def profile(tree: pathlib.Path, spec: dict) -> dict[str, float]:
    """Shares of the sampled time per :data:`PROFILE_CATEGORIES` for one worker run under py-spy."""
    if shutil.which("py-spy") is None:
        raise SystemExit('--profile samples with py-spy, which is not installed: pip install -e ".[benchmarks]"')
    command, env = worker_command(tree, {**spec, "profile": True})
    with tempfile.TemporaryDirectory() as folder:
        output = pathlib.Path(folder) / "stacks.txt"
        subprocess.run(["py-spy", "record", "--format", "raw", "--rate", "50", "--output", str(output), "--", *command],
                       cwd=tree, env=env, check=True, capture_output=True)
        counts: collections.Counter[str] = collections.Counter()
        for line in output.read_text().splitlines():
            stack, _, count = line.rpartition(" ")
            if "learn (" in stack:  # not the imports, the environments' construction, the warm-up's allocation
                counts[profile_category(stack.split(";"))] += int(count)
    total = sum(counts.values())
    return {category: counts[category] / total for category in PROFILE_CATEGORIES}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--frames", type=int, default=20_000, help="timed frames per measurement")
    parser.add_argument("--warmup-frames", type=int, default=1_280, help="untimed frames first (replay fill, allocation)")
    parser.add_argument("--segments", type=int, default=3, help="timed pieces per measurement (median reported)")
    parser.add_argument("--rounds", type=int, default=1, help="measurements per learner and tree (median over them)")
    parser.add_argument("--dataset", default=None, help="dataset file of VisNav-Real-v0 (default: the bundled one)")
    parser.add_argument("--env", default="VisNav-Real-v0", help="environment id (VisNav-Real-v0, VisNav-House-v0)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--device", default="cpu", help="cpu, cuda or auto")
    parser.add_argument("--presets", nargs="*", default=None,
                        help="AuxA2C presets (default: every method); PRESET+WEIGHTING for a preset with that aux_weighting")
    parser.add_argument("--no-sb3", action="store_true", help=f"leave out SB3's A2C ({SB3_A2C})")
    parser.add_argument("--baseline", metavar="REF", help="git commit to measure beside this tree, interleaved")
    parser.add_argument("--profile", metavar="PRESET", help="profile one preset with py-spy instead of timing")
    args = parser.parse_args()
    if args.worker is not None:
        print(json.dumps(worker(json.loads(args.worker))))
        return
    if args.device == "auto":
        import torch as th

        args.device = "cuda" if th.cuda.is_available() else "cpu"
    if args.presets is None:
        sys.path.insert(0, str(ROOT))
        from sb3_aux.aux_tasks import METHOD_PRESETS

        args.presets = list(METHOD_PRESETS)
    learners = ([] if args.no_sb3 or args.profile else [SB3_A2C]) + (args.presets if not args.profile else [args.profile])
    spec = {"frames": args.frames, "warmup_frames": args.warmup_frames, "segments": args.segments,
            "dataset": args.dataset, "env": args.env, "threads": args.threads, "device": args.device, "profile": False}

    with contextlib.ExitStack() as stack:
        trees = {"new": ROOT}
        if args.baseline:
            trees["old"] = stack.enter_context(baseline_tree(args.baseline))
        print(f"{args.env}, {N_ENVS} envs, {args.device}, {args.threads} torch thread(s), {args.frames} timed frames "
              f"per measurement, {args.rounds} round(s)" + (f", baseline {args.baseline} interleaved" if args.baseline else ""))
        if args.profile:
            shares = {name: profile(tree, {**spec, "learner": args.profile}) for name, tree in trees.items()}
            print(f"time split of {args.profile} (py-spy samples):")
            print(f"{'':<18}" + "".join(f"{name:>8}" for name in shares))
            for category in PROFILE_CATEGORIES:
                print(f"{category:<18}" + "".join(f"{shares[name][category]:>8.1%}" for name in shares))
            return
        results: dict[tuple[str, str], list[dict]] = collections.defaultdict(list)
        for _ in range(args.rounds):
            for learner in learners:
                for name, tree in trees.items():
                    results[learner, name].append(run_worker(tree, {**spec, "learner": learner}))

    def median(learner: str, tree: str, key: str) -> float | None:
        values = [run[key] for run in results[learner, tree] if run[key] is not None]
        return float(np.median(values)) if values else None

    header = f"{'learner':<18}{'frames/s':>10}{'floor f/s':>11}{'of floor':>10}{'peak RSS GiB':>14}{'replay GB':>11}"
    print(header + ("".join(f"{column:>12}" for column in ("old f/s", "new/old", "old floor")) if args.baseline else ""))
    for learner in learners:
        fps, floor = median(learner, "new", "fps"), median(learner, "new", "floor_fps")
        replay = median(learner, "new", "replay_gb")
        row = (f"{learner:<18}{fps:>10.0f}{'-' if floor is None else f'{floor:.0f}':>11}"
               f"{'-' if floor is None else f'{fps / floor:.2f}':>10}{median(learner, 'new', 'peak_rss_gib'):>14.2f}"
               f"{'-' if replay is None else f'{replay:.2f}':>11}")
        if args.baseline:
            old, old_floor = median(learner, "old", "fps"), median(learner, "old", "floor_fps")
            row += f"{old:>12.0f}{fps / old:>12.2f}{'-' if old_floor is None else f'{old_floor:.0f}':>12}"
        print(row)
    fps = {learner: median(learner, "new", "fps") for learner in learners}
    if "ours" in fps and "paac" in fps:
        print(f"ours / paac: {fps['ours'] / fps['paac']:.2f} (target >= 0.7)")
    if "paac" in fps and SB3_A2C in fps:
        print(f"paac / SB3 A2C: {fps['paac'] / fps[SB3_A2C]:.2f}")
    for learner in learners:  # issue 57: a weighting's cost against the preset's fixed weights
        preset, _, weighting = learner.partition("+")
        if weighting and preset in fps:
            target = 0.75 if weighting == "gradient_cosine" else 0.95
            print(f"{learner} / {preset}: {fps[learner] / fps[preset]:.2f} (target >= {target})")


if __name__ == "__main__":
    main()
