"""Regenerate every generated block of docs/LOG.md: one experiment file of experiments/log/ each.

    python benchmarks/regenerate_results.py --from-records            # the archived blocks, from their records
    python benchmarks/regenerate_results.py                           # from scratch: trains every run first
    python benchmarks/regenerate_results.py --sections house05s2 housegate1m --from-records

Each block of the log is an experiment file, ``experiments/log/NN-<block>.yml``: the options of
``benchmarks/reproduce_paper.py --experiment`` (methods, seeds, budget, schedules, evaluation),
and under ``log:`` what this script needs besides: the ``records`` (the log root of its runs'
archived records, if they were kept), its ``trainings`` (the methods and seeds of each training
command, where the block reports fewer runs than every method with every seed; none: one command
trains them all) and ``rereads`` (its runs are an earlier block's, read again: it trains nothing).
The files are numbered in the order their runs must be trained in.

From scratch, each block trains its runs under its log root (``runs/...``, git-ignored), one
``reproduce_paper.py`` call per training (a finished run is reused, so a block that reports
earlier blocks' runs trains only its new ones), then rewrites its block from every run it reports.
That is 150 runs of 300k-1M frames, about 165 core-hours on this project's CPU machines by the run
times the log reports (an estimate, not a measured rerun). The runs are made with the code checked
out, so where the code has changed since a block was written (the log names the changes) its
figures come out as new samples, not copies; the prose around the blocks is written by hand.

``--from-records`` rewrites the blocks whose runs are archived under ``docs/results/runs/`` (sections
14 on) from those records, in minutes, and lists the blocks it cannot (their runs are gone with
their machines).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "reproduce_paper.py"
EXPERIMENTS = ROOT / "experiments" / "log"
"""One experiment file per generated block of docs/LOG.md, numbered in training order."""


@dataclasses.dataclass(frozen=True)
class Section:
    """One generated block of docs/LOG.md and the runs behind it, as its experiment file has them."""

    name: str
    """The file's ``section``: the block's marker."""
    log_root: str
    """Where its runs are trained."""
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    experiment: Path
    """Its experiment file, every other option of its commands."""
    records: str | None = None
    """The log root of its runs' archived records, if they were kept."""
    groups: tuple[tuple[tuple[str, ...], tuple[int, ...]], ...] = ()
    """(methods, seeds) of each training command, where the block reports fewer runs than every
    method with every seed; none: one command trains them all."""
    rereads: bool = False
    """Its runs are an earlier block's, read again: it trains nothing, from scratch too."""

    @classmethod
    def load(cls, path: Path) -> Section:
        """The block of experiment file ``path``."""
        experiment = yaml.safe_load(path.read_text())
        log = experiment.get("log", {})
        return cls(experiment["section"], experiment["log_root"], tuple(experiment["methods"]),
                   tuple(experiment["seeds"]), path, log.get("records"),
                   tuple((tuple(training["methods"]), tuple(training["seeds"])) for training in log.get("trainings", ())),
                   log.get("rereads", False))

    def commands(self, from_records: bool) -> list[list[str]]:
        """The ``reproduce_paper.py`` argument lists that rewrite this block."""
        experiment = ["--experiment", self.experiment.relative_to(ROOT).as_posix()]
        if from_records or self.rereads:
            return [[*experiment, "--log-root", self.records if from_records else self.log_root, "--report-only"]]
        trainings = [[*experiment, "--methods", *methods, "--seeds", *map(str, seeds)] for methods, seeds in self.groups]
        return [*trainings, [*experiment, *(["--report-only"] if trainings else [])]]


SECTIONS = tuple(Section.load(path) for path in sorted(EXPERIMENTS.glob("*.yml")))
"""Every block, in the order its runs must be trained in."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    names = [section.name for section in SECTIONS]
    parser.add_argument("--sections", nargs="+", choices=names, help="the blocks to rewrite, in this script's "
                        "order whatever the order given (default: all)")
    parser.add_argument("--from-records", action="store_true",
                        help="rewrite the sections with archived records from them, without training")
    parser.add_argument("--results", type=Path, default=ROOT / "docs" / "LOG.md",
                        help="the results file (its figures go to results/ beside it)")
    args = parser.parse_args()
    chosen = [section for section in SECTIONS if args.sections is None or section.name in args.sections]
    if args.from_records:
        unarchived = [section.name for section in chosen if section.records is None]
        if unarchived and args.sections is not None:
            parser.error(f"no records of {', '.join(unarchived)}: their runs are gone; leave out --from-records "
                         "to retrain them")
        if unarchived:
            print(f"no records of {', '.join(unarchived)} (their runs are gone): left as they are")
        chosen = [section for section in chosen if section.records is not None]
    # One process for every block: a process of its own each would spend most of a regeneration
    # from records importing torch and the libraries again (3-5 s a block, 70-odd blocks).
    spec = importlib.util.spec_from_file_location("reproduce_paper", SCRIPT)
    reproduce_paper = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reproduce_paper)
    results = args.results.resolve()
    os.chdir(ROOT)  # the experiment files name their log roots and records relative to the repository
    for section in chosen:
        for command in section.commands(args.from_records):
            argv = [*command, "--results", str(results)]
            print("+", SCRIPT.relative_to(ROOT).as_posix(), " ".join(argv), flush=True)
            reproduce_paper.main(argv)


if __name__ == "__main__":
    main()
