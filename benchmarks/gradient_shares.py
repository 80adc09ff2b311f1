"""The gradient each auxiliary task puts on the shared first conv, as a share of the actor-critic
loss's, over a run: read from the runs' ``train.log`` (runs trained with
``gradient_share_interval``, which logs ``grad_share/<task>`` and ``grad_norm/*``).

rl-zoo3 prints SB3's logger table every 100 updates (32,000 frames with 16 x 20 rollouts); each
table carries the shares measured at the last measured update before it (with an interval of
100: the first table holds update 0's, the first update of the run).

    python benchmarks/gradient_shares.py RUN_DIR [RUN_DIR ...] [--frames 32000 320000 992000] [--keys grad_share/attention_reconstruction]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from sb3_aux.runs import Run, read_stored_text

def logged_tables(train_log: Path) -> pd.DataFrame:
    """Every logger table of a ``train.log`` (or of an archive's ``train.log.gz``) as one row,
    indexed by ``time/total_timesteps``.

    SB3 prints each section's header (``| train/ |``) on a row of its own and its keys indented
    under it; a full key is header + key.
    """
    rows, current, section = [], {}, ""
    for line in read_stored_text(train_log).splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 2:
            if cells[0].endswith("/") and not cells[1]:
                section = cells[0]
            else:
                try:
                    current[section + cells[0]] = float(cells[1])
                except ValueError:  # a text value (none in SB3's train tables)
                    pass
        elif line.startswith("-----") and current:
            if "time/total_timesteps" in current:
                rows.append(current)
            current, section = {}, ""
    table = pd.DataFrame(rows)
    return table.set_index("time/total_timesteps") if len(table) else table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (e.g. LOG_ROOT/LABEL/aux_a2c/VisNav-Real-v0_1)")
    parser.add_argument("--frames", nargs="*", type=int, default=None,
                        help="tables to print, by the frames they were printed at (default: every fifth)")
    parser.add_argument("--keys", nargs="*", default=None, help="columns (default: every grad_share/ and grad_norm/ key)")
    args = parser.parse_args()
    for path in args.runs:
        run = Run.load(path)
        table = logged_tables(run.path / "train.log")
        if table.empty or not any(column.startswith("grad_share/") for column in table.columns):
            raise SystemExit(f"{run.path}: no grad_share/ values in train.log; train it with gradient_share_interval")
        keys = args.keys or sorted(column for column in table.columns if column.startswith(("grad_share/", "grad_norm/")))
        frames = args.frames or list(table.index[::5]) + ([table.index[-1]] if (len(table) - 1) % 5 else [])
        missing = sorted(set(frames) - set(table.index))
        if missing:
            raise SystemExit(f"{run.path}: no table at frames {missing}; tables at {list(map(int, table.index))}")
        print(f"{run.path} (seed {run.seed})")
        print(table.loc[frames, keys].to_string(float_format=lambda value: f"{value:.3g}"))


if __name__ == "__main__":
    main()
