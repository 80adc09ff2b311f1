"""Run an experiment of docs/LOG.md from its file: train (or reuse), evaluate, tabulate, plot.

    python benchmarks/reproduce_paper.py --experiment experiments/table3-recipe.yml   # every run, then the report
    python benchmarks/reproduce_paper.py --experiment experiments/table3-recipe.yml --methods ours --seeds 1   # one run
    python benchmarks/reproduce_paper.py --experiment FILE --report-only      # tables and plots from the finished runs
    python benchmarks/reproduce_paper.py --experiment FILE --report-only --archive docs/results/runs/NAME   # ... kept
    python benchmarks/reproduce_paper.py --experiment FILE --report-only --log-root docs/results/runs/NAME  # ... reread

An experiment is a YAML file (``experiments/``, the log's blocks under ``experiments/log/``): its
methods, seeds, environments, budget, schedules, hyperparameters and evaluation, each a key
(``python benchmarks/reproduce_paper.py --help`` lists them), e.g.::

    section: recipe-5m            # the block of the results file it writes
    log_root: runs/recipe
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
import dataclasses
import io
import math
import multiprocessing
import re
import sys
import textwrap
import time
import zipfile
from collections.abc import Callable, Mapping, Sequence
from typing import NoReturn
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on a server

import pandas as pd
import torch as th
import yaml
from filelock import FileLock
from PIL import Image
from rl_zoo3.utils import StoreDict

from sb3_aux import runs
from sb3_aux.aux_tasks import LEGACY_PREFIX, resolve_aux_tasks
from sb3_aux.common.files import atomic_path, atomic_write_text
from sb3_aux.common.torch_layers import TARGET_POOLING
from sb3_aux.evaluation import EpisodeResult, NavigationMetrics
from sb3_aux.registration import env_keywords
from sb3_aux.envs.augmentation import AugmentationConfig
from sb3_aux.envs.nav_env import MIN_RESOLUTION, check_collision_reward, check_wrong_terminate_reward
from sb3_aux.evaluation_cli import REFERENCE_AGENTS

MAIN_METHODS = ("paac", "unreal", "a2c_vn", "ours")
ABLATIONS = ("ours", "ours_no_att", "ours_no_att_dyn")
FRAMES = {"VisNav-Real-v0": 1_000_000, "VisNav-House-v0": 1_000_000}
"""Default frames per run: the least issue 6 asks for on 2 CPU cores (the paper: 1e7 and 8e6)."""
EVALUATION_ENV_KWARGS = {"VisNav-Real-v0": {}, "VisNav-House-v0": {"house_split": "evaluation"}}
"""Evaluation settings per environment: the houses are evaluated on houses 0-99, never trained on."""
TASK_LIST_ENV_KWARGS = ("distinct_goals",)
"""The run environment keywords that change the fixed task list itself, which the reference agents
then play too; the others (rewards, image size) leave the references' episodes as they are."""
SUCCESS_THRESHOLDS = (0.8,)
"""Training success rates whose first frame is tabulated: the paper's speed claim is about 0.8."""
MAX_LABEL_LENGTH = 255
"""Characters of a run label, a folder name (NAME_MAX on Linux and macOS)."""


def reference_env_kwargs(env_id: str, plan: runs.Plan) -> dict:
    """The environment keywords of the shortest-path and random rows beside ``plan``'s runs."""
    return {**EVALUATION_ENV_KWARGS[env_id], **{key: value for key, value in plan.env_kwargs.items()
                                                if key in TASK_LIST_ENV_KWARGS}}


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
    so a figure regenerated from the same records has the same bytes)."""
    drawn = io.BytesIO()
    figure.savefig(drawn, dpi=100, format="png")
    with atomic_path(path) as temporary:
        Image.open(drawn).convert("RGB").quantize(256).save(temporary, format="png", optimize=True)


def outcomes_table(outcomes: pd.DataFrame) -> str:
    """:func:`runs.episode_outcomes` or :func:`runs.late_training_outcomes` in markdown; a median of
    whole steps is whole or a half, so one decimal."""
    return markdown_table(outcomes, column_digits={runs.SUCCESS_STEPS_MEDIAN: 1})


def evaluation_name(n_episodes: int, seed: int, env_kwargs: dict, n_envs: int) -> str:
    """File name of one evaluation's episodes: everything its episodes depend on (a dict of
    settings, e.g. ``augmentation``, as in run labels: ``augmentation_max_crop0.05``)."""
    settings = "-".join(hyperparameter_label({key: value})[1:] if isinstance(value, dict) else f"{key}={value}"
                        for key, value in sorted(env_kwargs.items()))
    batch = f"_envs{n_envs}" if n_envs > 1 else ""  # a stochastic policy's samples depend on the batch
    return f"evaluation_n{n_episodes}_seed{seed}{batch}{'_' + settings if settings else ''}.csv"


def read_episodes(path: Path) -> NavigationMetrics:
    rows = pd.read_csv(path).drop(columns="spl").to_dict("records")
    return NavigationMetrics(tuple(EpisodeResult(**row) for row in rows))


def write_episodes(path: Path, metrics: NavigationMetrics) -> None:
    with atomic_path(path) as temporary:
        pd.DataFrame(metrics.episode_rows()).to_csv(temporary, index=False)


CHECKPOINT_EVALUATION_PREFIX = "checkpoint"
"""A checkpoint's cached evaluation is ``checkpoint<frames>_<evaluation_name>`` in its run directory."""


def cached_evaluation(run: runs.Run, n_episodes: int, seed: int, env_kwargs: dict, n_envs: int,
                      checkpoint: int | None = None) -> NavigationMetrics:
    """:func:`sb3_aux.runs.evaluate_run` (of the final model, or of the ``checkpoint`` saved at
    these frames), its episodes kept in the run directory: a report re-run (or a notebook)
    reuses them instead of replaying 1000 episodes."""
    path = evaluation_path(run, n_episodes, seed, env_kwargs, n_envs, checkpoint)
    # A checkpoint reader (--read-checkpoints-alongside) may be evaluating the same one: wait for its file.
    with FileLock(path.with_name(path.name + ".lock")):
        stored = runs.stored_table(path)
        if stored is not None:
            return read_episodes(stored)
        metrics = runs.evaluate_run(run, n_episodes, seed, env_kwargs, n_envs=n_envs, checkpoint=checkpoint)
        write_episodes(path, metrics)
    return metrics


def evaluation_path(run: runs.Run, n_episodes: int, seed: int, env_kwargs: dict, n_envs: int,
                    checkpoint: int | None = None) -> Path:
    """Where :func:`cached_evaluation` keeps the episodes of the final model or of ``checkpoint``."""
    name = evaluation_name(n_episodes, seed, env_kwargs, n_envs)
    return run.path / (name if checkpoint is None else f"{CHECKPOINT_EVALUATION_PREFIX}{checkpoint}_{name}")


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


def reference_paths(log_root: Path, env_id: str, name: str) -> dict[str, Path]:
    """Where :func:`cached_references` keeps each reference agent's episodes, by row name."""
    return {title: log_root / "references" / env_id / agent / name for agent, title in REFERENCE_AGENTS.items()}


def archive(by_method: dict[str, list[runs.Run]], plan: runs.Plan, env_id: str, destination: Path) -> None:
    """:func:`sb3_aux.runs.archive_run` of every reported run, and the reference episodes beside
    them: ``destination`` is then a log root that ``--report-only`` reads."""
    for group in by_method.values():
        for run in group:
            runs.archive_run(run, destination)
    name = evaluation_name(plan.eval_episodes, plan.eval_seed, reference_env_kwargs(env_id, plan), plan.eval_envs)
    for source, copy in zip(reference_paths(plan.log_root, env_id, name).values(),
                            reference_paths(destination, env_id, name).values()):
        copy.parent.mkdir(parents=True, exist_ok=True)
        runs.compress_csv(source, copy.parent)


def cached_references(log_root: Path, env_id: str, n_episodes: int, seed: int, env_kwargs: dict,
                      n_envs: int) -> dict[str, NavigationMetrics]:
    """:func:`sb3_aux.runs.evaluate_references`, their episodes kept in
    ``LOG_ROOT/references/<env>/<agent>/`` (the houses take minutes per 1000 episodes: every
    episode of the task list loads a house). Delete that folder to replay them, e.g. after
    rebuilding the default dataset."""
    name = evaluation_name(n_episodes, seed, env_kwargs, n_envs)
    paths = reference_paths(log_root, env_id, name)
    folder = log_root / "references" / env_id
    folder.mkdir(parents=True, exist_ok=True)
    # Two reports started together (one per method, say) would otherwise both replay the
    # references; the second waits here and reads the first one's files.
    with FileLock(folder / f"{name}.lock"):
        stored = {title: runs.stored_table(path) for title, path in paths.items()}
        if all(path is not None for path in stored.values()):
            return {title: read_episodes(path) for title, path in stored.items()}
        references = runs.evaluate_references(env_id, n_episodes, seed, env_kwargs, n_envs)
        for title, path in paths.items():
            write_episodes(path, references[title])
    return references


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
    results.update(cached_references(plan.log_root, env_id, plan.eval_episodes, plan.eval_seed,
                                     reference_env_kwargs(env_id, plan), plan.eval_envs))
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


class HyperparamsAction(StoreDict):
    """rl-zoo3's ``KEY:VALUE`` parsing (VALUE a Python expression), with one clear error for a bad VALUE."""

    example = "learning_rate_decay_frames:1e6 ent_coef:0.01"

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            super().__call__(parser, namespace, values, option_string)
        except Exception as error:  # eval() of a user's text can raise anything
            parser.error(f"{option_string} takes KEY:VALUE pairs whose VALUE is a Python expression "
                         f"({self.example}); {values} gives {error!r}")


class EnvKwargsAction(HyperparamsAction):
    """``KEY:VALUE`` environment keywords."""

    example = "augment:True complexity:0.5"


class AugmentationAction(HyperparamsAction):
    """``KEY:VALUE`` fields of :class:`~sb3_aux.envs.augmentation.AugmentationConfig`."""

    example = "max_crop:0.05 'contrast:(0.9, 1.1)'"


class PerMethodAction(argparse.Action):
    """``METHOD VALUE ...``, repeatable, gathered as ``{method: parsed values}``; a subclass names
    its values (``what``, ``example``) and parses them (:meth:`parse`)."""

    what: str
    example: str

    def parse(self, parser, namespace, values, option_string):
        raise NotImplementedError

    def __call__(self, parser, namespace, values, option_string=None):
        method, *rest = values
        if method not in runs.METHOD_TITLES or not rest:
            parser.error(f"{option_string} takes a method ({', '.join(runs.METHOD_TITLES)}), then {self.what} "
                         f"({self.example}); got {' '.join(values)}")
        by_method = dict(getattr(namespace, self.dest))
        if method in by_method:
            parser.error(f"{option_string} {method} is given twice: give all of its {self.what} once")
        by_method[method] = self.parse(parser, namespace, rest, option_string)
        setattr(namespace, self.dest, by_method)


class MethodHyperparamsAction(PerMethodAction, HyperparamsAction):
    """``METHOD KEY:VALUE ...``: :class:`HyperparamsAction`'s pairs for one method's runs."""

    what = "KEY:VALUE pairs"
    example = "ours \"aux_weights:{'attention_reconstruction': 0.1}\""

    def parse(self, parser, namespace, values, option_string):
        HyperparamsAction.__call__(self, parser, namespace, values, option_string)
        return getattr(namespace, self.dest)


class MethodSeedsAction(PerMethodAction):
    """``METHOD SEED ...``: the seeds of one method's runs, instead of ``--seeds``."""

    what = "seeds"
    example = "ours 1"

    def parse(self, parser, namespace, values, option_string):
        if not all(value.isdigit() for value in values):
            parser.error(f"{option_string} takes a method, then whole-number seeds ({self.example}); got {values}")
        return tuple(int(value) for value in values)


def method_overrides(methods: Sequence[str], every_run: Mapping[str, object],
                     by_method: Mapping[str, Mapping[str, object]], trains: bool = True) -> dict[str, dict[str, object]]:
    """The ``-params`` overrides of each method's runs: ``every_run``'s, then the method's own.

    :param trains: the runs are to be trained: their tasks' weights and options are checked against
        today's presets (a report of finished runs may read runs of the ``legacy_`` presets)

    :raises ValueError: naming the problem, for a method of ``by_method`` not in ``methods``, a key
        given both for every run and for a method, ``aux_tasks`` other than the method's ``legacy_``
        preset (``methods`` choose them), or ``aux_weights`` / ``aux_options`` naming a task the
        method does not have.
    """
    unknown = sorted(set(by_method) - set(methods))
    if unknown:
        raise ValueError(f"method_hyperparams for {unknown}, which are not among methods {list(methods)}: "
                         "add them to methods or drop their entries")
    overrides = {}
    for method in methods:
        own = by_method.get(method, {})
        twice = sorted(set(own) & set(every_run))
        if twice:
            raise ValueError(f"{twice} are given both by hyperparams and by method_hyperparams' {method}: "
                             "give each key in one place")
        overrides[method] = {**every_run, **own}
        tasks = overrides[method].get("aux_tasks", method)
        if tasks not in (method, f"{LEGACY_PREFIX}{method}"):
            raise ValueError(f"aux_tasks would replace the tasks of a method; methods chooses them (aux_tasks: "
                             f"{LEGACY_PREFIX}{method} gives what the log's sections 1-71 trained as {method}), and "
                             "aux_weights: {depth_prediction: 0.2} changes weights of each method's own")
        try:
            if trains:
                resolve_aux_tasks(tasks, overrides[method].get("aux_weights"), overrides[method].get("aux_options"))
        except ValueError as error:
            raise ValueError(f"aux_weights or aux_options for {method}: {error}") from None
    return overrides


def hyperparameter_label(overrides: dict) -> str:
    """The run-label suffix of ``hyperparams`` overrides, ``-<key><value>`` each in the given order
    (``{"learning_rate_decay_frames": 1e6}``: ``-learning_rate_decay_frames1e6``); a dict value gives
    ``_<key><value>`` per entry (``{"aux_weights": {"depth_prediction": 0.2}}``:
    ``-aux_weights_depth_prediction0.2``) and a range ``<low>to<high>``."""
    def text(value: object) -> str:
        if isinstance(value, dict):
            return "".join(f"_{key}{text(entry)}" for key, entry in value.items())
        if isinstance(value, (list, tuple)):
            return "to".join(text(entry) for entry in value)
        return f"{value:g}".replace("e+0", "e").replace("e+", "e") if isinstance(value, float) else str(value)
    return "".join(f"-{key}{text(value)}" for key, value in overrides.items())


def env_settings(wrong_terminate_reward: float | None, resolution: int | None,
                 distinct_goals: bool = False, augment: bool = True,
                 augmentation: Mapping | None = None, collision_reward: float | None = None) -> tuple[dict, str]:
    """The environment keywords of every run (training and evaluation) that the flags set, and
    the run-label suffix that names them (``-wrong<R>``, ``-collide<R>``, ``-res<R>``, ``-distinct``,
    ``-noaug``, ``-aug_<field><value>``); none by default. ``augmentation``'s ranges become lists,
    as a run's args.yml gives them back."""
    env_kwargs, suffix = {}, ""
    if wrong_terminate_reward is not None:
        env_kwargs["wrong_terminate_reward"] = wrong_terminate_reward
        suffix += f"-wrong{wrong_terminate_reward:g}"
    if collision_reward is not None:
        env_kwargs["collision_reward"] = collision_reward
        suffix += f"-collide{collision_reward:g}"
    if resolution is not None:
        env_kwargs["resolution"] = resolution
        suffix += f"-res{resolution}"
    if distinct_goals:
        env_kwargs["distinct_goals"] = True
        suffix += "-distinct"
    if not augment:
        env_kwargs["augment"] = False
        suffix += "-noaug"
    if augmentation:
        env_kwargs["augmentation"] = {key: list(value) if isinstance(value, tuple) else value
                                      for key, value in augmentation.items()}
        suffix += hyperparameter_label({"aug": augmentation})
    return env_kwargs, suffix


def pretrained_runs(log_root: Path, label: str, env_id: str, frames: int, seeds: Sequence[int]) -> list[runs.Run]:
    """For each seed, the finished run of ``label`` on ``env_id`` with a budget of ``frames`` (the
    latest where several are): the models that ``fine_tune`` continues.

    :raises ValueError: naming the seeds that have none, and how to train them.
    """
    found = {run.seed: run for run in runs.find_runs(log_root, label, env_id) if run.frames == frames and run.finished}
    missing = [seed for seed in seeds if seed not in found]
    if missing:
        raise ValueError(f"fine_tune: {log_root / label} holds no finished {env_id} run of {frames:,} frames with "
                         f"seed {', '.join(map(str, missing))}; train it first (reproduce_paper.py with its own "
                         "experiment file and log root), or name another LABEL_SUFFIX or FRAMES")
    return [found[seed] for seed in seeds]


def refuse_other_sources(log_root: Path, label: str, env_id: str, sources: Sequence[runs.Run]) -> None:
    """Check that the runs already labelled ``label`` fine-tune runs of ``sources``' label and budget
    (under ``fine_tune_label`` the label no longer says which), so a report never pools two sources.

    :raises ValueError: naming such a run, its source, and the way out.
    """
    wanted = {(source.label, source.frames) for source in sources}
    for run in runs.find_runs(log_root, label, env_id):
        agent = run.trained_agent
        source = runs.Run.load(agent.parent) if agent is not None and agent.parent.is_dir() else None
        if source is None or (source.label, source.frames) not in wanted:
            raise ValueError(f"fine_tune: {run.path} fine-tunes {agent or 'no model'}, not a run of "
                             f"{log_root / sources[0].label} with {sources[0].frames:,} frames; give another "
                             "fine_tune_label")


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


PER_METHOD_KEYS = ("method_seeds", "method_hyperparams")
RUN_DEFAULTS = {"methods": list(runs.METHOD_TITLES), "seeds": [1, 2], "log_root": Path("runs/paper"),
                "results": Path("docs/LOG.md"), "threads": 1}
"""The run options of an experiment whose file and command line leave them out."""

LOG_KEY = "log"
"""An experiment file's key that is no option: how ``benchmarks/regenerate_results.py`` remakes the
log's block (its ``records``, its ``trainings``, whether it ``rereads`` another block's runs)."""


class UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last silently)."""

    def construct_mapping(self, node, deep=False):
        keys = [self.construct_object(key, deep=True) for key, _ in node.value]
        twice = sorted({str(key) for key in keys if keys.count(key) > 1})
        if twice:
            raise yaml.constructor.ConstructorError(None, None, f"{twice} given twice in one mapping", node.start_mark)
        return super().construct_mapping(node, deep)


class ExperimentKeysParser(argparse.ArgumentParser):
    """Parses an experiment file's keys, as the flags that :func:`experiment_arguments` makes of them;
    its errors name the file and the keys, not those flags."""

    def __init__(self, path: Path) -> None:
        super().__init__(prog="reproduce_paper.py", add_help=False)
        self.path = path
        add_run_options(self)
        add_experiment_keys(self)
        self.set_defaults(**RUN_DEFAULTS)

    def error(self, message: str) -> NoReturn:
        keys = {action.option_strings[0]: action.dest for action in self._actions if action.option_strings}
        message = re.sub(r"--[a-z][a-z-]*", lambda flag: keys.get(flag.group(0), flag.group(0)), message)
        super().error(f"--experiment {self.path}: {message.replace('argument ', 'key ')}")


def experiment_arguments(parser: ExperimentKeysParser) -> list[str]:
    """The flags of ``parser``'s experiment file, for ``parser`` to parse.

    :raises SystemExit: through ``parser.error``, naming the file and the key, for a file that is no
        YAML mapping, a key that is no option, or a value of the wrong shape for its key
    """
    try:
        experiment = yaml.load(parser.path.read_text(), Loader=UniqueKeyLoader)
    except (OSError, yaml.YAMLError) as error:
        parser.error(f"cannot be read as YAML ({error})")
    if not isinstance(experiment, dict):
        parser.error(f"an experiment is a YAML mapping of its keys, got {type(experiment).__name__}")
    options = {action.dest: action for action in parser._actions if action.option_strings}
    arguments: list[str] = []
    for key, value in experiment.items():
        if key == LOG_KEY:
            continue
        action = options.get(key)
        if action is None:
            parser.error(f"{key!r} is no key of an experiment; the keys are {sorted(options)}")
        flag = action.option_strings[0]

        def shape(expected: str) -> NoReturn:
            parser.error(f"{key} takes {expected}, got {value!r}")

        if isinstance(action, argparse._StoreTrueAction):
            if not isinstance(value, bool):
                shape("true or false")
            arguments += [flag] if value else []
        elif isinstance(action, PerMethodAction):
            if not isinstance(value, dict):
                shape("a mapping of methods to their values")
            for method, values in value.items():
                if isinstance(action, MethodHyperparamsAction):
                    if not isinstance(values, dict):
                        shape(f"a mapping of KEY: VALUE pairs for {method}")
                    arguments += [flag, str(method), *(f"{name}:{setting!r}" for name, setting in values.items())]
                else:
                    arguments += [flag, str(method), *map(str, values if isinstance(values, list) else [values])]
        elif isinstance(action, StoreDict):
            if not isinstance(value, dict):
                shape("a mapping of KEY: VALUE pairs")
            if isinstance(action, AugmentationAction):  # its ranges are pairs, which YAML writes as lists
                value = {name: tuple(setting) if isinstance(setting, list) else setting for name, setting in value.items()}
            arguments += [flag, *(f"{name}:{setting!r}" for name, setting in value.items())]
        elif action.nargs is not None:
            values = value if isinstance(value, list) else [value]
            if isinstance(action.nargs, int) and len(values) != action.nargs:
                shape(f"a list of {action.nargs} values ({', '.join(action.metavar)})")
            arguments += [flag, *map(str, values)]
        else:
            if isinstance(value, (list, dict)):
                shape("one value")
            arguments += [flag, str(value)]
    return arguments


def parse_arguments(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.Namespace:
    """The experiment of ``argv``'s ``--experiment`` file, with the run options that ``argv`` gives
    over the file's. ``--methods`` and ``--seeds`` pick runs of the experiment: methods among its
    ``methods``, seeds among each picked method's (its ``method_seeds``, else ``seeds``); a picked
    method keeps its own ``method_hyperparams``. The file's :data:`LOG_KEY` is
    regenerate_results.py's, not a key of the experiment.

    :raises SystemExit: through ``parser.error``, for a key of the experiment given as a flag (it
        names the key to set in the file), or a method or seed that the experiment does not have
    """
    keys = {action.dest for action in ExperimentKeysParser(Path())._actions} - {
        action.dest for action in parser._actions}
    for argument in argv:
        key = argument.removeprefix("--").split("=", 1)[0].replace("-", "_")
        if argument.startswith("--") and key in keys:
            parser.error(f"{argument.split('=', 1)[0]} describes the experiment: set its key {key} in the "
                         "--experiment file (experiments/*.yml); the command line gives run options only")
    command_line = parser.parse_args(argv)
    keys_parser = ExperimentKeysParser(command_line.experiment)
    args = keys_parser.parse_args(experiment_arguments(keys_parser))
    for key in PER_METHOD_KEYS:
        unknown = sorted(set(getattr(args, key)) - set(args.methods))
        if unknown:
            keys_parser.error(f"{key} for {unknown}, which are not among its methods {args.methods}: add them to "
                              "methods or drop their entries")
    picked = getattr(command_line, "methods", args.methods)
    unknown = [method for method in picked if method not in args.methods]
    if unknown:
        parser.error(f"--methods {' '.join(unknown)}: not among the methods of {command_line.experiment} "
                     f"({' '.join(args.methods)}); add them to its methods to train them")
    if hasattr(command_line, "seeds"):
        for method in picked:
            own = args.method_seeds.get(method, tuple(args.seeds))
            unknown = [seed for seed in command_line.seeds if seed not in own]
            if unknown:
                parser.error(f"--seeds {' '.join(map(str, unknown))}: {method}'s seeds in {command_line.experiment} "
                             f"are {' '.join(map(str, own))}; add the seed to the file to train it")
        args.method_seeds = {}  # the picked seeds, for every picked method
    args.method_hyperparams = {method: own for method, own in args.method_hyperparams.items() if method in picked}
    args.method_seeds = {method: own for method, own in args.method_seeds.items() if method in picked}
    vars(args).update(vars(command_line))
    return args


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """The options of how an experiment is run (given on the command line, or in its file)."""
    parser.add_argument("--methods", nargs="+", choices=list(runs.METHOD_TITLES),
                        help="train or report these methods of the experiment (default: its methods)")
    parser.add_argument("--seeds", nargs="+", type=int,
                        help="train or report these seeds of the experiment (default: its seeds)")
    parser.add_argument("--log-root", type=Path,
                        help="where the runs are trained and found (default: the experiment's log_root)")
    parser.add_argument("--results", type=Path,
                        help="the file whose block the report rewrites, its figures in results/ beside it "
                             "(default: the experiment's results, else docs/LOG.md)")
    parser.add_argument("--threads", type=int,
                        help="torch threads (training: rl-zoo3 --num-threads; evaluation; default 1)")
    parser.add_argument("--report-only", action="store_true", help="no training: report the finished runs found")
    parser.add_argument("--checkpoints-only", action="store_true",
                        help="with --report-only, for an experiment with checkpoint_eval: the block lists the runs "
                             "and their checkpoint tables (and robustness_eval's) without the main tables and "
                             "figures: another reading of runs whose own block reports them in full")
    parser.add_argument("--include-stopped", action="store_true",
                        help="with --report-only, also report runs stopped early (Ctrl-C saves their model)")
    parser.add_argument("--archive", type=Path,
                        help="also copy every reported run, all but its model (sb3_aux.runs.archive_run), and the "
                             "reference episodes to this log root, which --report-only reads (runs/ is git-ignored "
                             "and lives only on its machine)")
    parser.add_argument("--read-checkpoints-alongside", action="store_true",
                        help="for an experiment with checkpoint_frames and checkpoint_eval, a second process reads "
                             "each checkpoint as training saves it (it takes a core), so the report need not read "
                             "them all after training")


def add_experiment_keys(parser: argparse.ArgumentParser) -> None:
    """The keys of an experiment file, as flags (``experiment_arguments`` makes them of the file)."""
    parser.add_argument("--section", default="paper", help="name of the generated block in the results file")
    parser.add_argument("--envs", nargs="+", default=list(FRAMES), choices=list(FRAMES),
                        help=f"the environments, each trained and reported on its own (default: {', '.join(FRAMES)})")
    parser.add_argument("--method-seeds", nargs="+", action=MethodSeedsAction, default={}, metavar="METHOD SEED",
                        help="one method's seeds instead of seeds, e.g. {ours: [1]}: a block that reports fewer "
                             "seeds of one method than its log root holds")
    parser.add_argument("--frames", type=float, help="frames per run (default: 1e6 on either environment)")
    parser.add_argument("--recipe", action="store_true",
                        help="train the default recipe (zoo_configs/<method>.yml: sb3-aux train without --paper) "
                             "rather than the paper's configuration; runs are labelled <method>-recipe... The keys "
                             "that schedule what the recipe schedules itself (curriculum, gated_curriculum, "
                             "fine_tune) are refused with it")
    parser.add_argument("--curriculum", nargs=2, type=float, metavar=("START", "HOLD_FRAMES"),
                        help="curriculum of every environment given: tau held at START for HOLD_FRAMES, then linear "
                             "to 1 at the end (the files': VisNav-Real-v0 0.3 rising from the start, the houses none); "
                             "runs are labelled <method>-tau<START>")
    parser.add_argument("--gated-curriculum", nargs=3, type=float, metavar=("START", "STEP", "THRESHOLD"),
                        help="curriculum of every environment given: tau starts at START and rises by STEP each "
                             "time the training success rate of 500 episodes at the current tau reaches THRESHOLD "
                             "(SuccessGatedCurriculumCallback); runs are labelled <method>-gate<START>s<STEP>t<THRESHOLD>")
    parser.add_argument("--wrong-terminate-reward", type=float,
                        help="reward of a wrong terminate in both environments (the paper's -0.1 by default; "
                             "A2C-VN's 0); runs are labelled <method>...-wrong<R>")
    parser.add_argument("--collision-reward", type=float,
                        help="reward of a forward or backward move that a wall blocks, in both environments (the "
                             "paper's 0 by default; A2C-VN's -0.01); runs are labelled <method>...-collide<R>")
    parser.add_argument("--resolution", type=int,
                        help="image side in pixels of both environments, for training and evaluation (default 84; a "
                             "multiple of 4, the pooling of the regression targets); runs are labelled <method>...-res<R>")
    parser.add_argument("--distinct-goals", action="store_true",
                        help="VisNav-Real-v0 only: goals only among the goal states whose views are distinct "
                             "(sb3_aux.envs.dataset_env.view_confusion 0), for training and evaluation; runs are "
                             "labelled <method>...-distinct")
    parser.add_argument("--no-augmentation", action="store_true",
                        help="VisNav-Real-v0 only: show the stored images as captured, without A2C-VN's crop, "
                             "contrast, brightness and noise (the environment's augment=False), for training and "
                             "evaluation; runs are labelled <method>...-noaug")
    parser.add_argument("--augmentation", nargs="+", action=AugmentationAction, default={}, metavar="KEY:VALUE",
                        help="VisNav-Real-v0 only: ranges of the augmentation, for training and evaluation (fields of "
                             "sb3_aux.envs.augmentation.AugmentationConfig, e.g. {max_crop: 0.05} for a crop of at "
                             "most 5%% per side; the rest keep A2C-VN's); runs are labelled <method>...-aug_<field><value>")
    parser.add_argument("--learning-starts", type=int, default=0,
                        help="frames collected before the first update (AuxA2C learning_starts; A2C-VN: 32000); "
                             "runs are labelled <method>...-warm<N>")
    parser.add_argument("--fine-tune", nargs=2, metavar=("LABEL_SUFFIX", "FRAMES"),
                        help="each run continues (rl-zoo3 -i) the final model of the finished run of its method and "
                             "seed labelled <method>-LABEL_SUFFIX (\"\": <method>) under the log root with FRAMES "
                             "frames (e.g. [tau0.1-wrong0-distinct-noaug, 1000000]); frames then counts the new "
                             "frames only, and the policy and its aux tasks are the model's. Runs are labelled "
                             "<method>...-from_<LABEL_SUFFIX>_<FRAMES>")
    parser.add_argument("--fine-tune-label", metavar="NAME",
                        help="with fine_tune, label the runs <method>...-from_NAME rather than "
                             "-from_<LABEL_SUFFIX>_<FRAMES>, whose chains of fine-tunes outgrow the 255-character limit "
                             "on a folder name; each run's args.yml still names its source model (trained_agent), and "
                             "a NAME whose runs fine-tune other runs is refused")
    parser.add_argument("--hyperparams", nargs="+", action=HyperparamsAction, default={}, metavar="KEY:VALUE",
                        help="hyperparameters over the files' of every run (rl-zoo3's -params, e.g. "
                             "{learning_rate_decay_frames: 1.0e+6, ent_coef: 0.01}); runs are labelled "
                             "<method>...-<KEY><VALUE> each")
    parser.add_argument("--method-hyperparams", nargs="+", action=MethodHyperparamsAction, default={},
                        metavar="METHOD KEY:VALUE",
                        help="hyperparameters of one method's runs, after hyperparams', e.g. "
                             "{ours: {aux_weights: {attention_reconstruction: 0.1}}}; labelled as hyperparams are, "
                             "after them")
    parser.add_argument("--eval-episodes", type=int, default=1000,
                        help="episodes of the fixed task list that every final model is evaluated on (the paper's 1000)")
    parser.add_argument("--eval-envs", type=int, default=16, help="environments evaluated at once (batched predictions)")
    parser.add_argument("--late-frames", type=int, default=200_000,
                        help="the training SR table averages the episodes of each run's last LATE_FRAMES frames")
    parser.add_argument("--success-thresholds", nargs="+", type=float, default=list(SUCCESS_THRESHOLDS),
                        help="tabulate the frames until the training SR first reaches each (default: the paper's 0.8)")
    parser.add_argument("--threshold-window", type=int, default=None,
                        help="training episodes averaged for success_thresholds (default: the curves' 100, "
                             "SB3's rollout/success_rate)")
    parser.add_argument("--checkpoint-frames", type=int,
                        help="every run also saves a checkpoint every CHECKPOINT_FRAMES frames (rl-zoo3 --save-freq; "
                             "a finished run without them is reused as it is)")
    parser.add_argument("--checkpoint-eval", nargs=2, type=float, metavar=("EPISODES", "TAU"),
                        help="evaluate every checkpoint and final model on EPISODES episodes of the fixed task list at "
                             "curriculum complexity TAU, and tabulate the frames until that SR first reaches each "
                             "of success_thresholds")
    parser.add_argument("--late-readings", type=int, default=4,
                        help="with checkpoint_eval, also tabulate each run's mean SR over its last LATE_READINGS "
                             "readings (its final model and the checkpoints before it; default 4)")
    parser.add_argument("--robustness-eval", nargs="+", action=EnvKwargsAction, default={}, metavar="KEY:VALUE",
                        help="also evaluate every final model as the main table does, with these environment keywords "
                             "over its run's own (e.g. {augment: true}: models trained on the images as stored, on "
                             "A2C-VN's augmented images); cached beside the run and tabulated")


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


def main() -> None:
    parser = argument_parser()
    args = parse_arguments(parser, sys.argv[1:])
    refuse = ExperimentKeysParser(args.experiment).error  # a key's value: the file's to change
    if not all(0 < threshold <= 1 for threshold in args.success_thresholds):
        refuse(f"success_thresholds are success rates in (0, 1], got {args.success_thresholds}")
    if args.threshold_window is not None and args.threshold_window < 1:
        refuse(f"threshold_window is a number of episodes, at least 1; got {args.threshold_window}")
    if args.checkpoint_frames is not None and args.checkpoint_frames < 1:
        refuse(f"checkpoint_frames is a number of frames, at least 1; got {args.checkpoint_frames}")
    if args.checkpoint_eval and not (args.checkpoint_eval[0] >= 1 and args.checkpoint_eval[0].is_integer()
                                     and 0 <= args.checkpoint_eval[1] <= 1):
        refuse(f"checkpoint_eval is [EPISODES, TAU]: EPISODES a whole number, at least 1, and TAU in [0, 1]; "
                     f"got {args.checkpoint_eval}")
    if args.late_readings < 1:
        refuse(f"late_readings is a number of readings to average, at least 1; got {args.late_readings}")
    if args.read_checkpoints_alongside and not (args.checkpoint_frames and args.checkpoint_eval and not args.report_only):
        parser.error("--read-checkpoints-alongside reads the checkpoints of runs being trained: give it for an "
                     "experiment with checkpoint_frames and checkpoint_eval, without --report-only")
    if args.resolution is not None and (args.resolution < MIN_RESOLUTION or args.resolution % TARGET_POOLING):
        refuse(f"resolution must be a multiple of {TARGET_POOLING} (the pooling of the regression targets) "
                     f"and at least {MIN_RESOLUTION} (the policy's convolutions); got {args.resolution}")
    for reward, check in ((args.wrong_terminate_reward, check_wrong_terminate_reward),
                          (args.collision_reward, check_collision_reward)):
        try:
            if reward is not None:
                check(reward)
        except ValueError as error:  # it names the key
            refuse(str(error))
    for env_id in args.envs:
        keywords = env_keywords(env_id)
        unknown = sorted(set(args.robustness_eval) - keywords)
        if unknown:
            refuse(f"robustness_eval: {env_id} takes no {unknown}; its keywords are {sorted(keywords)}")
    if args.checkpoints_only and not (args.report_only and args.checkpoint_eval):
        parser.error("--checkpoints-only reports the checkpoint readings of finished runs: give it with --report-only, "
                     "for an experiment with checkpoint_eval")
    if args.archive and args.include_stopped:
        parser.error("--archive keeps finished runs only (sb3_aux.runs.archive_run); "
                     "drop --include-stopped")
    th.set_num_threads(args.threads)

    chain = [key for key, given in (("curriculum", args.curriculum), ("gated_curriculum", args.gated_curriculum),
                                    ("fine_tune", args.fine_tune)) if given]
    if args.recipe and chain:
        refuse(f"recipe trains the default recipe as one run, whose curriculum is its own: drop {', '.join(chain)} "
               "(or change the recipe's curriculum with hyperparams: {curriculum: ...})")

    figures = args.results.parent / "results"
    figures.mkdir(parents=True, exist_ok=True)
    hyperparams, label_suffix = {}, "-recipe" if args.recipe else ""  # -params and run label of every run
    if args.curriculum:
        start, hold = args.curriculum
        schedule = {"start": start, "end": 1.0, "ramp_start_frames": int(hold)}
        hyperparams["callback"] = [{"sb3_aux.common.callbacks.CurriculumCallback": schedule}]
        label_suffix = f"-tau{start:g}"
    if args.gated_curriculum:
        if args.curriculum:
            refuse("curriculum and gated_curriculum are two curricula: give one")
        start, step, threshold = args.gated_curriculum
        gate = {"start": start, "step": step, "threshold": threshold, "verbose": 1}  # train.log lists the rises
        hyperparams["callback"] = [{"sb3_aux.common.callbacks.SuccessGatedCurriculumCallback": gate}]
        label_suffix = f"-gate{start:g}s{step:g}t{threshold:g}"
    if args.collision_reward:  # a success after many blocked moves has a reward <= 0: log success itself
        hyperparams["monitor_kwargs"] = {"info_keywords": ("is_success",)}
    if args.learning_starts:
        hyperparams["learning_starts"] = args.learning_starts
        label_suffix += f"-warm{args.learning_starts}"
    if args.fine_tune:
        source_suffix, source_frames = args.fine_tune
        if not source_frames.isdigit() or int(source_frames) < 1:
            refuse(f"fine_tune is the source runs' label without their method and its dash, then their frames as a "
                   f"whole number ([tau0.1-wrong0-distinct-noaug, 1000000]); got {args.fine_tune}")
    if args.fine_tune_label is not None and not (args.fine_tune and re.fullmatch(r"[\w.-]+", args.fine_tune_label)):
        refuse(f"fine_tune_label names the runs of fine_tune with letters, digits, '.', '_' and '-' "
               f"(e.g. section51); got {args.fine_tune_label!r}{'' if args.fine_tune else ' without fine_tune'}")
    seeds = {method: args.method_seeds.get(method, tuple(args.seeds)) for method in args.methods}
    try:  # before any run trains, not when a later method's run starts
        overrides = method_overrides(args.methods, args.hyperparams, args.method_hyperparams, trains=not args.report_only)
    except ValueError as error:
        refuse(str(error))
    taken = sorted({key for own in overrides.values() for key in own} & set(hyperparams))
    if taken:
        refuse(f"{taken} are set by curriculum, gated_curriculum, learning_starts or collision_reward: "
               "give them there, not in hyperparams or method_hyperparams")
    dataset_only = {"distinct_goals": (args.distinct_goals, "goals"),
                    "no_augmentation": (args.no_augmentation, "stored images (the houses render theirs unaugmented)"),
                    "augmentation": (args.augmentation, "augmented images (the houses render theirs unaugmented)")}
    for key, (given, what) in dataset_only.items():
        if given and set(args.envs) != {"VisNav-Real-v0"}:
            refuse(f"{key} is an option of VisNav-Real-v0's {what}: give envs: [VisNav-Real-v0] alone")
    if args.augmentation and args.no_augmentation:
        refuse("augmentation sets the ranges of augmented images and no_augmentation shows none: give one")
    try:
        AugmentationConfig.from_fields(args.augmentation)
    except ValueError as error:
        refuse(f"augmentation: {error}")
    env_kwargs, env_suffix = env_settings(args.wrong_terminate_reward, args.resolution, args.distinct_goals,
                                          augment=not args.no_augmentation, augmentation=args.augmentation,
                                          collision_reward=args.collision_reward)
    if args.fine_tune:
        source = args.fine_tune_label or (f"{source_suffix}_{source_frames}" if source_suffix else source_frames)
        env_suffix += f"-from_{source}"
    labels = {method: method + label_suffix + hyperparameter_label(own) + env_suffix
              for method, own in overrides.items()}
    too_long = [label for label in labels.values() if len(label) > MAX_LABEL_LENGTH]
    if too_long:
        refuse(f"the run label {too_long[0]} has {len(too_long[0])} characters, over the {MAX_LABEL_LENGTH} of "
               "a folder name; name the runs of fine_tune with fine_tune_label")
    checkpoint_args = ("--save-freq", str(args.checkpoint_frames)) if args.checkpoint_frames else ()
    plans = {env_id: runs.Plan(log_root=args.log_root, seeds=tuple(args.seeds), frames=int(args.frames or FRAMES[env_id]),
                               hyperparams=hyperparams, env_kwargs=env_kwargs, eval_episodes=args.eval_episodes,
                               eval_envs=args.eval_envs, train_args=("--num-threads", str(args.threads), *checkpoint_args),
                               paper=not args.recipe)  # the log's sections: the paper's files, the flags above over them
             for env_id in args.envs}

    def method_plan(env_id: str, method: str) -> runs.Plan:
        return dataclasses.replace(plans[env_id], hyperparams={**plans[env_id].hyperparams, **overrides[method]},
                                   seeds=seeds[method])
    pretrained = {}  # (env, method): the runs each seed fine-tunes, found before any run trains
    if args.fine_tune and not args.report_only:
        try:
            pretrained = {(env_id, method): pretrained_runs(args.log_root, "-".join(filter(None, (method, source_suffix))),
                                                            env_id, int(source_frames), seeds[method])
                          for env_id in plans for method in args.methods}
            for (env_id, method), sources in pretrained.items():
                refuse_other_sources(args.log_root, labels[method], env_id, sources)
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
