"""Training success rate / mean length of runs at chosen frames, as a markdown table.

    python benchmarks/training_curves.py runs/investigate2 --marks 50000 100000 200000 --window 500

Reads every run under each LOG_ROOT (rl-zoo3's ``-f`` layout, see ``sb3_aux.runs``), finished or
stopped, from its monitor files. Each cell is ``SR / length`` over the last ``--window`` training
episodes finished by that frame (``-`` where the run had not reached it). These are the hand-sized
tables of docs/RESULTS.md; the curves and evaluation tables there come from
``benchmarks/reproduce_paper.py``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_aux import runs


def curve_cells(run: runs.Run, marks: list[int], window: int) -> list[str]:
    """``"SR / length"`` of ``run`` at each mark, ``"-"`` beyond the frames it trained."""
    episodes = runs.load_episodes(run)
    curve = runs.on_grid(runs.learning_curve(episodes, window), np.asarray(marks))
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
    args = parser.parse_args()
    marks = [int(mark) for mark in args.marks]
    found = [run for root in args.log_roots for run in runs.find_runs(root)]
    if not found:
        raise SystemExit(f"no runs under {', '.join(map(str, args.log_roots))}")
    print("| run | " + " | ".join(f"{mark / 1000:g}k" for mark in marks) + " |")
    print("|---" * (len(marks) + 1) + "|")
    for run in found:
        print(f"| {run.label} seed {run.seed} | " + " | ".join(curve_cells(run, marks, args.window)) + " |")


if __name__ == "__main__":
    main()
