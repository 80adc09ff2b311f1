"""Run an experiment of docs/LOG.md from its file: train (or reuse), evaluate, tabulate, plot.

    python benchmarks/reproduce_paper.py --experiment experiments/table3-recipe.yml   # every run, then the report
    python benchmarks/reproduce_paper.py --experiment experiments/table3-recipe.yml --methods ours --seeds 1   # one run
    python benchmarks/reproduce_paper.py --experiment FILE --report-only      # tables and plots from the finished runs
    python benchmarks/reproduce_paper.py --experiment FILE --report-only --archive docs/results/runs/NAME   # ... kept
    python benchmarks/reproduce_paper.py --experiment FILE --report-only --log-root docs/results/runs/NAME  # ... reread

An experiment is a YAML file (``experiments/``, the log's blocks under ``experiments/log/``): its
methods, seeds, environments, budget, schedules, hyperparameters and evaluation, each a key
(``python benchmarks/reproduce_paper.py --help`` lists them), e.g.::

    section: table3               # the block of the results file it writes
    log_root: runs/table3
    recipe: true                  # the default recipe (zoo_configs/), not the paper's configuration
    envs: [VisNav-Real-v0]
    methods: [paac, unreal, a2c_vn, ours]
    seeds: [1, 2]
    method_seeds: {paac: [1], unreal: [1]}
    frames: 5.0e+6
    checkpoint_frames: 250000
    checkpoint_eval: [200, 1]     # EPISODES, TAU
    method_hyperparams: {ours: {aux_weights: {attention_reconstruction: 0.1}}}

The command line says how to run it, never what it is: ``--methods`` and ``--seeds`` pick runs of
the file's, and ``--log-root``, ``--results``, ``--threads``, ``--report-only``, ``--archive``, ...
(``--help``) replace the file's or add to them. A key given as a flag is refused, naming the key.

Every run is ``sb3-aux train --method M --paper --env E -f LOG_ROOT/M --seed S -n FRAMES``: the paper's
configuration (``zoo_configs/paper/``) that every section of the log (docs/LOG.md) before the default
recipe started from, with the experiment's keys over it; with ``recipe: true``, ``sb3-aux train``
without ``--paper``: the default recipe (``zoo_configs/``), as one run (through
:func:`sb3_aux.runs.train_or_load`, so a finished run with the same settings is reused and the
notebooks read the same runs). Each finished run's model is evaluated on the fixed task list
(``eval_episodes``, the paper's 1000; the houses on the held-out evaluation houses 0-99) and
the episodes are cached beside the run (the reference agents' under LOG_ROOT/references/). The
script then rewrites the part of docs/LOG.md between its markers (tables, frames to SR 0.8)
and the figures under docs/results/; the prose around them is written by hand. ``--archive`` copies
what the report read, all but the models, to a log root of its own (docs/results/runs/ is
committed), from which ``--report-only`` regenerates the same block on any machine.

With ``checkpoint_frames`` every run also saves a checkpoint that often (rl-zoo3's ``--save-freq``;
it does not change what is trained), and ``checkpoint_eval: [EPISODES, TAU]`` evaluates each
checkpoint and final model at one fixed curriculum complexity TAU: the frames until a method
reaches an SR there. Under a curriculum the training SR cannot show that, since each episode's
difficulty moves with the curriculum (a success gate raises tau whenever the training SR reaches
its threshold). ``--read-checkpoints-alongside`` reads the checkpoints in a second process while
the runs train, on a core of their own, so that the report does not wait for them afterwards.
``--report-only --checkpoints-only`` makes a block of the checkpoint tables alone, for another
reading (more episodes, another TAU) of runs that another block reports in full.
"""

from __future__ import annotations

import argparse
import io
import math
import multiprocessing
import sys
import textwrap
import time
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on a server

import matplotlib.pyplot as plt
import pandas as pd
import torch as th
from PIL import Image

from sb3_aux import runs
from sb3_aux.common.files import atomic_path, atomic_write_text
from sb3_aux.evaluation import NavigationMetrics
from sb3_aux.experiments import (CHECKPOINT_EVALUATION_PREFIX, EVALUATION_ENV_KWARGS, SUCCESS_THRESHOLDS,
                                 ExperimentKeysParser, add_run_options, cached_evaluation, cached_references,
                                 evaluation_name, evaluation_path, parse_arguments, reference_env_kwargs,
                                 reference_paths, setup)

MAIN_METHODS = ("paac", "unreal", "a2c_vn", "ours")
ABLATIONS = ("ours", "ours_no_att", "ours_no_att_dyn")


def markdown_table(table: pd.DataFrame, digits: int = 3, column_digits: Mapping[str, int] | None = None) -> str:
    """A GitHub markdown table of a DataFrame (index as the first column); floats to ``digits``
    decimals, or to ``column_digits[column]``."""
    def cell(column: str, value: object) -> str:
        if isinstance(value, float):
            return "-" if pd.isna(value) else f"{value:,.{(column_digits or {}).get(column, digits)}f}"
        return str(value)

    header = ["", *map(str, table.columns)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    # object dtype: a row keeps each column's type (ints stay ints)
    lines += ["| " + " | ".join([str(name), *(cell(column, value) for column, value in row.items())]) + " |"
              for name, row in table.astype(object).iterrows()]
    return "\n".join(lines)


def save_png(figure: matplotlib.figure.Figure, path: Path) -> None:
    """``figure`` as a PNG at 100 dpi in a palette of 256 colours, atomically: a third of the bytes of
    matplotlib's RGBA for these line plots, and the same look (Pillow's quantizer is deterministic,
    so a figure regenerated from the same records has the same bytes). The figure is closed: one
    process regenerates every block of the log (benchmarks/regenerate_results.py)."""
    drawn = io.BytesIO()
    figure.savefig(drawn, dpi=100, format="png")
    plt.close(figure)
    with atomic_path(path) as temporary:
        Image.open(drawn).convert("RGB").quantize(256).save(temporary, format="png", optimize=True)


def outcomes_table(outcomes: pd.DataFrame) -> str:
    """:func:`runs.episode_outcomes` or :func:`runs.late_training_outcomes` in markdown; a median of
    whole steps is whole or a half, so one decimal."""
    return markdown_table(outcomes, column_digits={runs.SUCCESS_STEPS_MEDIAN: 1})


def checkpoint_evaluations(run: runs.Run, n_episodes: int, seed: int, env_kwargs: dict,
                           n_envs: int) -> dict[int, NavigationMetrics]:
    """:func:`cached_evaluation` of every checkpoint of ``run`` and of its final model, by frames:
    its checkpoint files, the checkpoints whose evaluations are cached (an archived run keeps
    those, not the files), and the final model at its frames. The final model stands for a
    checkpoint saved at its last frame, which had not learned from the last rollout yet."""
    pattern = f"{CHECKPOINT_EVALUATION_PREFIX}*_{evaluation_name(n_episodes, seed, env_kwargs, n_envs)}"
    cached = {int(path.name.split("_", 1)[0][len(CHECKPOINT_EVALUATION_PREFIX):])
              for path in [*run.path.glob(pattern), *run.path.glob(f"{pattern}.gz")]}
    checkpoints = sorted((cached | set(run.checkpoints)) - {run.trained_frames})
    return {**{frames: cached_evaluation(run, n_episodes, seed, env_kwargs, n_envs, checkpoint=frames)
               for frames in checkpoints},
            run.trained_frames: cached_evaluation(run, n_episodes, seed, env_kwargs, n_envs)}


def checkpoint_env_kwargs(env_id: str, tau: float) -> dict:
    """The environment of ``checkpoint_eval``'s readings: the evaluation's, at complexity ``tau``."""
    return {**EVALUATION_ENV_KWARGS[env_id], "complexity": tau}


def saved_checkpoints(run: runs.Run) -> list[int]:
    """The frames of the checkpoints of ``run`` that :func:`checkpoint_evaluations` reads (all
    but the one at the budget) and that are saved whole: a zip's directory is written last, so
    a file still being written is not a zip yet."""
    return [frames for frames, path in run.checkpoints.items() if frames < run.frames and zipfile.is_zipfile(path)]


def read_checkpoints(log_root: Path, jobs: Sequence[tuple[runs.RunSpec, dict]], n_episodes: int, seed: int,
                     n_envs: int, poll_seconds: float = 30.0) -> list[tuple[Path, int]]:
    """Evaluate (:func:`cached_evaluation`) the checkpoints of runs being trained as each is saved,
    the most trained first, until every job's run is finished and all its checkpoints are read.
    A job is a run's spec (its newest run under ``log_root`` that :meth:`~sb3_aux.runs.RunSpec.matches`
    it) and the environment kwargs of its readings. With this in a second process, the report
    finds the readings made when training ends (each process waits for the other's file).

    :return: (run directory, frames) of each checkpoint this call read
    """
    read = []
    while True:
        try:
            made = [next((run for run in reversed(runs.find_runs(log_root, spec.label, spec.env_id)) if spec.matches(run)),
                         None) for spec, _ in jobs]
            finished = all(run is not None and run.finished for run in made)
        # A file being written: a new run's args.yml is empty (no "env") until rl-zoo3 closes it, and a model
        # is not a zip until SB3 writes the zip's directory, last.
        except (KeyError, zipfile.BadZipFile):
            time.sleep(poll_seconds)
            continue
        unread = [(frames, run, env_kwargs) for run, (_, env_kwargs) in zip(made, jobs) if run is not None
                  for frames in saved_checkpoints(run)
                  if runs.stored_table(evaluation_path(run, n_episodes, seed, env_kwargs, n_envs, frames)) is None]
        if unread:
            frames, run, env_kwargs = max(unread, key=lambda job: job[0])
            cached_evaluation(run, n_episodes, seed, env_kwargs, n_envs, checkpoint=frames)
            read.append((run.path, frames))
        elif finished:
            return read
        else:
            time.sleep(poll_seconds)


def checkpoint_reader(threads: int, *args) -> None:
    """:func:`read_checkpoints` as a process of its own (``--read-checkpoints-alongside``)."""
    th.set_num_threads(threads)
    read_checkpoints(*args)


def archive(by_method: dict[str, list[runs.Run]], plan: runs.Plan, env_id: str, destination: Path) -> None:
    """:func:`sb3_aux.runs.archive_run` of every reported run, and the reference episodes beside
    them: ``destination`` is then a log root that ``--report-only`` reads."""
    reported = [run for group in by_method.values() for run in group]
    for run in reported:
        runs.archive_run(run, destination)
    name = evaluation_name(plan.eval_episodes, plan.eval_seed, reference_env_kwargs(env_id, plan, reported),
                           plan.eval_envs)
    for source, copy in zip(reference_paths(plan.log_root, env_id, name).values(),
                            reference_paths(destination, env_id, name).values()):
        copy.parent.mkdir(parents=True, exist_ok=True)
        runs.compress_csv(source, copy.parent)


def runs_lines(env_id: str, by_method: dict[str, list[runs.Run]]) -> list[str]:
    """Markdown: one environment's heading and the runs reported under it (their seeds, frames and log root)."""
    trained = {m: group for m, group in by_method.items() if group}
    if not trained:
        return [f"### {env_id}", "", "No finished runs yet.", ""]
    return [f"### {env_id}", "",
            "Runs: " + ", ".join(f"{runs.METHOD_TITLES[m]} seeds {[r.seed for r in g]} "
                                 f"({', '.join(f'{r.trained_frames:,}' for r in g)} frames, `{g[0].path.parent.parent}`)"
                                 for m, g in trained.items()), ""]


def env_section(env_id: str, by_method: dict[str, list[runs.Run]], plan: runs.Plan, section: str,
                figures: Path, docs: Path, late_frames: int, success_thresholds: tuple[float, ...] = SUCCESS_THRESHOLDS,
                threshold_window: int | None = None) -> list[str]:
    """Markdown (tables, figure links) for one environment; writes its figures."""
    lines = runs_lines(env_id, by_method)
    trained = {m: group for m, group in by_method.items() if group}
    if not trained:
        return lines
    drawn: set[str] = set()
    for name, group in (("main", MAIN_METHODS), ("ablations", ABLATIONS)):
        methods = [m for m in group if m in trained]
        if drawn.issuperset(methods):  # nothing new: Ours alone would make an "ablations" figure without an ablation
            continue
        drawn.update(methods)
        chosen = {runs.METHOD_TITLES[m]: runs.aggregate_runs(trained[m], plan.window) for m in methods}
        figure = runs.plot_learning_curves(chosen, title=f"{env_id}, {section}: {name} (mean and min-max over seeds)")
        path = figures / f"{section}-{env_id}-{name}.png"
        save_png(figure, path)
        lines += [f"![{env_id} {name}]({path.relative_to(docs).as_posix()})", ""]

    evaluation_kwargs = EVALUATION_ENV_KWARGS[env_id]
    results: dict[str, NavigationMetrics | list[NavigationMetrics]] = {
        runs.METHOD_TITLES[m]: [cached_evaluation(run, plan.eval_episodes, plan.eval_seed, evaluation_kwargs, plan.eval_envs)
                                   for run in group]
        for m, group in trained.items()
    }
    played = [run for group in trained.values() for run in group]
    results.update(cached_references(plan.log_root, env_id, plan.eval_episodes, plan.eval_seed,
                                     reference_env_kwargs(env_id, plan, played), plan.eval_envs))
    lines += [f"Evaluation: {plan.eval_episodes} episodes of the fixed task list (seed {plan.eval_seed}), stochastic "
              f"policy, {plan.eval_envs} envs per batch; mean over seeds, SR_std over seeds.", "",
              evaluation_table(results), ""]
    lines += ["SR by the task's shortest-path length (actions), seeds pooled:", "",
              markdown_table(runs.success_by_path_length(results)), ""]
    lines += ["How the evaluation episodes end, seeds pooled: shares of the episodes (GD: the final distance to the "
              "goal), and the median steps of a success:", "", outcomes_table(runs.episode_outcomes(results)), ""]

    named = {runs.METHOD_TITLES[m]: group for m, group in trained.items()}
    late = runs.late_training_table(named, late_frames)
    late["episodes"] = late["episodes"].round().astype(int)
    lines += [f"Training episodes of the last {late_frames:,} frames of each run (every episode that ended there; "
              "sampled actions; at the curriculum's difficulty then, not the evaluation's full one): SR per seed, then "
              "means over seeds of SR, episode length and episodes averaged. A steadier score of where a run ended "
              "than one evaluation of its final model:", "",
              markdown_table(late), ""]
    lines += ["How those training episodes end, seeds pooled: shares of the episodes, and the median steps of a "
              "success:", "", outcomes_table(runs.late_training_outcomes(named, late_frames)), ""]

    window = threshold_window or plan.window
    for threshold in success_thresholds:
        lines += threshold_lines(f"Frames until the training success rate (last {window} episodes) first reaches "
                                 f"{threshold:g}", "not within the run", runs.threshold_table(named, threshold, window))
    return lines


def evaluation_table(results: Mapping[str, NavigationMetrics | Sequence[NavigationMetrics]]) -> str:
    """:func:`sb3_aux.runs.metrics_table` of ``results`` as Markdown, its counts as whole numbers."""
    table = runs.metrics_table(results)
    table[["seeds", "episodes"]] = table[["seeds", "episodes"]].astype(int)
    return markdown_table(table)


def robustness_lines(trained: dict[str, list[runs.Run]], plan: runs.Plan, env_id: str,
                     overrides: Mapping[str, object]) -> list[str]:
    """Markdown: every final model evaluated as :func:`env_section` does, but with ``overrides`` over its
    run's environment keywords (``robustness_eval``): how it fares on what it was not trained on,
    e.g. ``augment=True`` for a model trained on the images as stored."""
    env_kwargs = {**EVALUATION_ENV_KWARGS[env_id], **overrides}
    results = {runs.METHOD_TITLES[m]: [cached_evaluation(run, plan.eval_episodes, plan.eval_seed, env_kwargs, plan.eval_envs)
                                       for run in group]
               for m, group in trained.items()}
    settings = ", ".join(f"{key}={value!r}" for key, value in overrides.items())
    return [f"Robustness: the final models on {plan.eval_episodes} episodes of the fixed task list (seed "
            f"{plan.eval_seed}) with {settings} over their runs' environment keywords, stochastic policy, "
            f"{plan.eval_envs} envs per batch; mean over seeds, SR_std over seeds.", "", evaluation_table(results), "",
            "How those episodes end, seeds pooled: shares of the episodes (GD: the final distance to the goal), and "
            "the median steps of a success:", "", outcomes_table(runs.episode_outcomes(results)), ""]


def first_reaching(by_frames: dict[int, NavigationMetrics], threshold: float) -> float:
    """The frames of the first checkpoint whose SR reaches ``threshold``; NaN if none does."""
    return next((float(frames) for frames, metrics in by_frames.items() if metrics.SR >= threshold), math.nan)


def late_readings_mean(by_frames: dict[int, NavigationMetrics], readings: int) -> float:
    """The mean SR of the last ``readings`` of ``by_frames`` (the final model's among them); NaN if
    there are fewer."""
    late = [by_frames[frames].SR for frames in sorted(by_frames)[-readings:]]
    return sum(late) / readings if len(late) == readings else math.nan


def by_method_and_seed(evaluations: dict[str, dict[int, dict[int, NavigationMetrics]]],
                       reading: Callable[[dict[int, NavigationMetrics]], float]) -> pd.DataFrame:
    """A row per method and a column per seed: ``reading`` of each run's evaluations by frames."""
    return pd.DataFrame.from_dict({runs.METHOD_TITLES[m]: {f"seed {seed}": reading(by_frames)
                                                           for seed, by_frames in by_seed.items()}
                                   for m, by_seed in evaluations.items()}, orient="index")


def with_seed_mean(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` (a column per seed) with a ``mean`` column over the seeds where there are several;
    NaN where any seed's is, so that a seed which never got there does not pass for a fast one."""
    return table.assign(mean=table.mean(axis=1, skipna=False)) if table.shape[1] > 1 else table


def threshold_lines(heading: str, missed: str, reached: pd.DataFrame) -> list[str]:
    """Markdown: ``reached`` (frames to a threshold, a column per seed, NaN for ``missed``) under
    ``heading``, with the seeds' mean where there are several."""
    seeds = reached.shape[1]
    legend = f"- : {missed}" + ("; mean over the seeds, - where any seed's is -" if seeds > 1 else "")
    return [f"{heading} ({legend}):", "", markdown_table(with_seed_mean(reached), digits=0), ""]


def checkpoint_lines(env_id: str, trained: dict[str, list[runs.Run]], plan: runs.Plan, n_episodes: int, tau: float,
                     success_thresholds: tuple[float, ...], late_readings: int = 4) -> list[str]:
    """Markdown: the SR of every checkpoint and final model at complexity ``tau``, each run's mean
    over its last ``late_readings`` of them, and the frames until it first reaches each threshold
    (:func:`checkpoint_evaluations`)."""
    env_kwargs = checkpoint_env_kwargs(env_id, tau)
    evaluations = {m: {run.seed: checkpoint_evaluations(run, n_episodes, plan.eval_seed, env_kwargs, plan.eval_envs)
                       for run in group}
                   for m, group in trained.items()}
    success = pd.DataFrame.from_dict(
        {f"{runs.METHOD_TITLES[m]} seed {seed}": {frames: metrics.SR for frames, metrics in by_frames.items()}
         for m, by_seed in evaluations.items() for seed, by_frames in by_seed.items()},
        orient="index")
    success = success[sorted(success.columns)].rename(columns=lambda frames: f"{frames:,}")
    lines = [f"Checkpoints and final models evaluated at tau {tau:g}: {n_episodes} episodes of the fixed task list "
             f"(seed {plan.eval_seed}), stochastic policy, {plan.eval_envs} envs per batch; SR by frames trained "
             "(- : no checkpoint there):", "", markdown_table(success), ""]
    # One final model can sit far from its neighbours (section 54); the late mean is the steadier reading.
    late = with_seed_mean(by_method_and_seed(evaluations, lambda by_frames: late_readings_mean(by_frames, late_readings)))
    lines += [f"Mean SR at tau {tau:g} of each run's last {late_readings} readings above (its final model and the "
              f"checkpoints before it; - : fewer readings):", "", markdown_table(late), ""]
    for threshold in success_thresholds:
        lines += threshold_lines(f"Frames until the SR at tau {tau:g} first reaches {threshold:g}",
                                 "no checkpoint or final model did",
                                 by_method_and_seed(evaluations, lambda by_frames: first_reaching(by_frames, threshold)))
    final_models = {f"{runs.METHOD_TITLES[m]} seed {seed}": by_frames[max(by_frames)]
                    for m, by_seed in evaluations.items() for seed, by_frames in by_seed.items()}
    lines += [f"How the final models' episodes at tau {tau:g} end: shares of the episodes (GD: the final distance to "
              "the goal), and the median steps of a success:", "",
              outcomes_table(runs.episode_outcomes(final_models)), ""]
    return lines


def pretrained_runs(log_root: Path, label: str, env_id: str, frames: int, seeds: Sequence[int],
                    key: str = "fine_tune") -> list[runs.Run]:
    """For each seed, the finished run of ``label`` on ``env_id`` with a budget of ``frames`` (the
    latest where several are): the models that ``fine_tune`` (or ``key``) continues.

    :raises ValueError: naming the seeds that have none, and how to train them.
    """
    found = {run.seed: run for run in runs.find_runs(log_root, label, env_id) if run.frames == frames and run.finished}
    missing = [seed for seed in seeds if seed not in found]
    if missing:
        how = ("(reproduce_paper.py --experiment on the file of fine_tune_from)" if key == "fine_tune_from" else
               "(reproduce_paper.py with its own experiment file and log root), or name another LABEL_SUFFIX or FRAMES")
        raise ValueError(f"{key}: {log_root / label} holds no finished {env_id} run of {frames:,} frames with "
                         f"seed {', '.join(map(str, missing))}; train it first {how}")
    return [found[seed] for seed in seeds]


def refuse_other_sources(log_root: Path, label: str, env_id: str, sources: Sequence[runs.Run],
                         key: str = "fine_tune") -> None:
    """Check that the runs already labelled ``label`` fine-tune runs of ``sources``' label,
    environment and budget (under ``fine_tune_label``, or ``fine_tune_from``'s section, the label no
    longer says which), so a report never pools two sources.

    :raises ValueError: naming such a run, its source, and the way out.
    """
    wanted = {(source.label, source.env_id, source.frames) for source in sources}
    way_out = ("give the file of fine_tune_from another section" if key == "fine_tune_from"
               else "give another fine_tune_label")
    for run in runs.find_runs(log_root, label, env_id):
        agent = run.trained_agent
        source = runs.Run.load(agent.parent) if agent is not None and agent.parent.is_dir() else None
        if source is None or (source.label, source.env_id, source.frames) not in wanted:
            raise ValueError(f"{key}: {run.path} fine-tunes {agent or 'no model'}, not a {sources[0].env_id} run of "
                             f"{sources[0].path.parents[1]} with {sources[0].frames:,} frames; {way_out}")


def block_markers(section: str) -> tuple[str, str]:
    """The lines that open and close the generated block of ``section``."""
    return f"<!-- reproduce_paper.py {section}: begin -->", f"<!-- reproduce_paper.py {section}: end -->"


def generated_block(document: Path, section: str) -> str | None:
    """What ``document`` holds between the markers of ``section`` (None: no such block)."""
    text = document.read_text() if document.exists() else ""
    begin, end = block_markers(section)
    if begin not in text or end not in text:
        return None
    return text.split(begin, 1)[1].split(end, 1)[0]


def replace_generated(document: Path, section: str, generated: str) -> None:
    """Put ``generated`` between the markers of ``section`` in ``document`` (appended with them if absent)."""
    text = document.read_text() if document.exists() else ""
    begin, end = block_markers(section)
    block = f"{begin}\n{generated}\n{end}"
    if begin in text and end in text:
        before, rest = text.split(begin, 1)
        text = before + block + rest.split(end, 1)[1]
    else:
        text = f"{text.rstrip()}\n\n{block}\n" if text else f"{block}\n"
    atomic_write_text(document, text)


def argument_parser() -> argparse.ArgumentParser:
    """The command line: an experiment file and the options of how to run it. Its other keys
    (:func:`add_experiment_keys`) are the file's alone."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                     argument_default=argparse.SUPPRESS)  # what is not given is the file's
    parser.add_argument("--experiment", type=Path, metavar="FILE", required=True,
                        help="the experiment, a YAML file of the keys below and of these options (experiments/)")
    add_run_options(parser)
    run_options = {action.dest for action in parser._actions}
    parser.epilog = "the other keys of an experiment file:\n" + "\n".join(
        textwrap.fill(action.help.replace("%%", "%"), width=100, initial_indent=f"  {action.dest}: ",
                      subsequent_indent=" " * 6) for action in ExperimentKeysParser(Path())._actions
        if action.option_strings and action.dest not in run_options)
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    """Run the experiment of command line ``argv`` (default: this process's)."""
    parser = argument_parser()
    args = parse_arguments(parser, sys.argv[1:] if argv is None else argv)
    refuse = ExperimentKeysParser(args.experiment).error  # a key's value: the file's to change
    experiment = setup(args, refuse)
    if args.read_checkpoints_alongside and not (args.checkpoint_frames and args.checkpoint_eval and not args.report_only):
        parser.error("--read-checkpoints-alongside reads the checkpoints of runs being trained: give it for an "
                     "experiment with checkpoint_frames and checkpoint_eval, without --report-only")
    if args.checkpoints_only and not (args.report_only and args.checkpoint_eval):
        parser.error("--checkpoints-only reports the checkpoint readings of finished runs: give it with --report-only, "
                     "for an experiment with checkpoint_eval")
    if args.archive and args.include_stopped:
        parser.error("--archive keeps finished runs only (sb3_aux.runs.archive_run); "
                     "drop --include-stopped")
    th.set_num_threads(args.threads)
    figures = args.results.parent / "results"
    figures.mkdir(parents=True, exist_ok=True)
    plans, labels, seeds, method_plan = experiment.plans, experiment.labels, experiment.seeds, experiment.method_plan
    pretrained = {}  # (env, method): the runs each seed fine-tunes, found before any run trains
    if (args.fine_tune or experiment.sources) and not args.report_only:
        try:
            if experiment.sources:
                pretrained = {(env_id, method): pretrained_runs(source.log_root, source.label, source.env_id,
                                                                source.frames, seeds[method], key="fine_tune_from")
                              for env_id in plans for method, source in experiment.sources.items()}
            else:
                source_suffix, source_frames = args.fine_tune
                pretrained = {(env_id, method): pretrained_runs(args.log_root,
                                                                "-".join(filter(None, (method, source_suffix))),
                                                                env_id, int(source_frames), seeds[method])
                              for env_id in plans for method in args.methods}
            for (env_id, method), sources in pretrained.items():
                refuse_other_sources(args.log_root, labels[method], env_id, sources,
                                     key="fine_tune_from" if experiment.sources else "fine_tune")
        except ValueError as error:
            parser.error(str(error))
    reader = None
    if args.read_checkpoints_alongside:
        episodes, tau = int(args.checkpoint_eval[0]), args.checkpoint_eval[1]
        jobs = [(spec, checkpoint_env_kwargs(env_id, tau)) for env_id in plans for method in args.methods
                for spec in method_plan(env_id, method).specs(labels[method], env_id, method,
                                                              pretrained.get((env_id, method), ()))]
        eval_seed = plans[args.envs[0]].eval_seed  # every plan's
        # spawn: a fork of a process that has started torch's threads can hang
        reader = multiprocessing.get_context("spawn").Process(
            target=checkpoint_reader, args=(args.threads, args.log_root, jobs, episodes, eval_seed, args.eval_envs),
            daemon=True)  # ends with this process if training fails
        reader.start()
    generated = []
    reported = False  # a run found for any environment
    for env_id, plan in plans.items():
        by_method = {}
        for method in args.methods:
            if args.report_only:
                found = {r.seed: r for r in runs.find_runs(args.log_root, labels[method], env_id)
                         if r.frames == plan.frames and (r.finished or (args.include_stopped and r.trained_frames))}
                by_method[method] = [found[seed] for seed in seeds[method] if seed in found]
            else:
                by_method[method] = method_plan(env_id, method).train_or_load(
                    labels[method], env_id, method=method, pretrained=pretrained.get((env_id, method), ()))
        reported = reported or any(by_method.values())
        if args.checkpoints_only:
            generated += runs_lines(env_id, by_method)
        else:
            generated += env_section(env_id, by_method, plan, args.section, figures, args.results.parent,
                                     args.late_frames, tuple(args.success_thresholds), args.threshold_window)
        trained = {m: group for m, group in by_method.items() if group}
        if args.robustness_eval and trained:
            generated += robustness_lines(trained, plan, env_id, args.robustness_eval)
        if args.checkpoint_eval:
            generated += checkpoint_lines(env_id, trained, plan, int(args.checkpoint_eval[0]), args.checkpoint_eval[1],
                                          tuple(args.success_thresholds), args.late_readings)
        if args.archive:
            archive(by_method, plan, env_id, args.archive)
    existing = generated_block(args.results, args.section)
    if args.report_only and not reported and existing is not None and "\nRuns: " in existing:
        parser.error(f"--report-only found none of the runs of block {args.section!r} under {args.log_root}, and "
                     f"{args.results} reports runs there: left as it is. Give the log root that holds them "
                     "(--log-root, e.g. the block's records under docs/results/runs/)")
    replace_generated(args.results, args.section, "\n".join(generated))
    if reader is not None:
        reader.join()
        if reader.exitcode != 0:
            raise RuntimeError(f"the checkpoint reader failed (exit code {reader.exitcode}; its error is printed above)")
    print(f"wrote {args.results} and {figures}/")


if __name__ == "__main__":
    main()
