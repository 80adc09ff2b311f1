"""The effective weight of each aux task over a run (``aux_weight/<task>``, issue 57), as a figure.

    python benchmarks/aux_weight_curves.py TENSORBOARD_RUN [TENSORBOARD_RUN ...] --out docs/images/aux-weights.png

Each TENSORBOARD_RUN is one run's event folder (e.g. ``logs/tensorboard/VisNav-Real-v0/AuxA2C_1``, or
``-tb``'s); one panel per run, titled by ``--titles`` (default: the folders), one line per task, on a
log scale (the weights of one run span orders of magnitude).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

PREFIX = "aux_weight/"


def weight_curves(run: Path) -> dict[str, tuple[list[int], list[float]]]:
    """(frames, weights) of every ``aux_weight/<task>`` scalar of one TensorBoard run, by task.

    :raises SystemExit: the run logged none (trained before issue 57, or not an AuxA2C run)
    """
    events = EventAccumulator(str(run), size_guidance={"scalars": 0})
    events.Reload()
    tags = [tag for tag in events.Tags()["scalars"] if tag.startswith(PREFIX)]
    if not tags:
        raise SystemExit(f"{run}: no {PREFIX}<task> scalars (a TensorBoard run of an AuxA2C of sb3-aux >= issue 57?)")
    return {tag[len(PREFIX):]: ([e.step for e in events.Scalars(tag)], [e.value for e in events.Scalars(tag)])
            for tag in sorted(tags)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="TensorBoard run folders")
    parser.add_argument("--titles", nargs="*", help="one panel title per run (default: the folders)")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    args = parser.parse_args()
    titles = args.titles or [str(run) for run in args.runs]
    if len(titles) != len(args.runs):
        raise SystemExit(f"--titles gives {len(titles)} titles for {len(args.runs)} runs")
    figure, axes = plt.subplots(1, len(args.runs), figsize=(6 * len(args.runs), 4), squeeze=False, sharey=True)
    for axis, run, title in zip(axes[0], args.runs, titles):
        for task, (frames, weights) in weight_curves(run).items():
            axis.plot(frames, [max(weight, 1e-4) for weight in weights], label=task)  # a gate of 0 drawn at 1e-4
        axis.set(title=title, xlabel="frames", yscale="log")
    axes[0][0].set_ylabel("effective weight")
    axes[0][-1].legend(fontsize="small")
    figure.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out, dpi=80)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
