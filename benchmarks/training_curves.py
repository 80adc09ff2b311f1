"""Training success rate / mean length of runs at chosen frames, as a markdown table.

    python benchmarks/training_curves.py runs/investigate2 --marks 50000 100000 200000 --window 500
    python benchmarks/training_curves.py runs/house --marks 25000 50000 75000 --frame-window 25000

Reads every run under each LOG_ROOT (rl-zoo3's ``-f`` layout, see ``sb3_aux.runs``), finished or
stopped, from its monitor files. Each cell is ``SR / length`` over the last ``--window`` training
episodes finished by that frame, or with ``--frame-window F`` over the episodes that ended in the
``F`` frames up to it (``-`` where the run had not reached it). These are the hand-sized tables of
docs/LOG.md; the curves and evaluation tables there come from ``benchmarks/reproduce_paper.py``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from sb3_aux import runs


def curve_cells(run: runs.Run, marks: list[int], window: int, frame_window: int | None = None) -> list[str]:
    """``"SR / length"`` of ``run`` at each mark (over ``window`` episodes, or over the episodes of
    the last ``frame_window`` frames), ``"-"`` beyond the frames it trained."""
    episodes = runs.load_episodes(run)
    if frame_window is None:
        curve = runs.on_grid(runs.learning_curve(episodes, window), np.asarray(marks))
    else:
        curve = pd.DataFrame([runs.frame_window(episodes, mark, frame_window) for mark in marks], index=marks)
    last = max(episodes["frames"].max(), run.trained_frames or 0)
    return [
        "-" if mark > last or np.isnan(row.success) else f"{row.success:.3f} / {row.length:.0f}"
        for mark, row in zip(marks, curve.itertuples())
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("log_roots", nargs="+", type=Path, help="folders of runs (the -f of sb3-aux train, one level up)")
    parser.add_argument("--marks", nargs="+", type=float, default=[5e4, 1e5, 2e5, 3e5, 5e5, 1e6], help="frames")
    parser.add_argument("--window", type=int, default=500, help="training episodes per value (default 500)")
    parser.add_argument("--frame-window", type=float, default=None,
                        help="instead of --window: the episodes that ended in this many frames up to each mark")
    args = parser.parse_args()
    if args.frame_window is not None and args.frame_window <= 0:
        parser.error(f"--frame-window must be a positive number of frames, got {args.frame_window:g}")
    frame_window = None if args.frame_window is None else int(args.frame_window)
    marks = [int(mark) for mark in args.marks]
    found = [run for root in args.log_roots for run in runs.find_runs(root)]
    if not found:
        raise SystemExit(f"no runs under {', '.join(map(str, args.log_roots))}")
    print("| run | " + " | ".join(f"{mark / 1000:g}k" for mark in marks) + " |")
    print("|---" * (len(marks) + 1) + "|")
    for run in found:
        print(f"| {run.label} seed {run.seed} | " + " | ".join(curve_cells(run, marks, args.window, frame_window)) + " |")


if __name__ == "__main__":
    main()
