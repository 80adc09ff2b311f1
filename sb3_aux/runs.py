"""Training runs on disk: train or load them, learning curves over seeds, evaluation tables.

The comparison notebooks (``notebooks/``) and scripts build on this module; every run is made
by ``sb3-aux train`` (rl-zoo3's own ``train``), so they read exactly what the CLI writes.

Layout (rl-zoo3's ``-f`` layout, one ``-f`` folder per *label*)::

    <log_root>/<label>/aux_a2c/<env>_<id>/        one run (rl-zoo3 numbers them 1, 2, ...)
        <env>.zip                                 the trained model
        0.monitor.csv ... <n_envs - 1>.monitor.csv  SB3 Monitor: one file per training env (an
                                                  archive's copy: <i>.monitor.csv.gz)
        <env>/args.yml, config.yml, command.txt   rl-zoo3: flags (seed, -n, -i, ...), hyperparameters
        train.log                                 the command and its output (runs made by train_run)
        evaluation_*.csv                          cached evaluations (benchmarks/reproduce_paper.py; an
                                                  archive's copy: evaluation_*.csv.gz)
        model.json                                an archived run's stand-in for <env>.zip (archive_run)
        rl_model_<frames>_steps.zip               checkpoints (rl-zoo3's --save-freq, SB3's CheckpointCallback)
        resume/<frames>/                          the latest resume checkpoint of an unfinished run
    <log_root>/<label>/tensorboard/<env>/AuxA2C_<n>/   TensorBoard (-tb), numbered like the runs

A label is a method name (``ours``, ``paac``, ...) or any experiment name (``ours-finetuned``);
a run's seed, budget, environment keywords and pretrained model come from its ``args.yml``.

Frames are environment steps summed over the training environments (SB3's ``num_timesteps``).
A monitor row is one finished episode of one environment; VecEnvs step every environment in
lockstep, so when environment ``i`` finishes an episode after ``k`` of its own steps the run has
taken ``n_envs * k`` frames. Success is derived from the episode reward: the environments give
+1 only for terminating at the goal, -0.1 (``wrong_terminate_reward``, at most 0) for terminating
elsewhere and 0 otherwise, so an
episode succeeded exactly when its reward is positive (this needs no extra monitor column, so
it works on any run). A ``collision_reward`` below 0 breaks that rule (a success after enough
blocked moves sums to 0 or less), so such runs log ``is_success`` in their monitor files
(rl-zoo3's ``monitor_kwargs: {info_keywords: [is_success]}``) and :func:`load_episodes` reads it
where a file has it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gzip
import hashlib
import io
import json
import math
import shlex
import shutil
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import filelock
import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import yaml

from sb3_aux.cli import main as sb3_aux_main
from sb3_aux.common import resume
from sb3_aux.common.files import atomic_copy, atomic_path, atomic_write_text, read_run_yaml
from sb3_aux.evaluation import METRIC_NAMES, NavigationMetrics, evaluate_navigation
from sb3_aux.evaluation_cli import REFERENCE_AGENTS, load_model, reference_agent
from sb3_aux.zoo import PAPER_CONFIG_FOLDER, TRAINING_LOCK, method_config_path

METHOD_TITLES = {
    "paac": "PAAC",
    "unreal": "UNREAL",
    "a2c_vn": "A2C-VN",
    "ours": "Ours",
    "ours_no_att": "Ours w/o Att",
    "ours_no_att_dyn": "Ours w/o Att and Dyn",
}
"""Row names of the paper's tables, by method."""

TRAIN_LOG = "train.log"
"""The command and output of a run made by :func:`train_run`, in its folder."""
MONITOR_SUFFIX = ".monitor.csv"
"""SB3's monitor files of a run: ``<env index>.monitor.csv``."""
EPISODE_COLUMNS = ("frames", "env", "length", "reward", "success")
"""Columns of :func:`load_episodes`."""

CHECKPOINT_PATTERN = "rl_model_*_steps.zip"
"""Checkpoints of ``sb3-aux train --save-freq N`` (rl-zoo3's ``CheckpointCallback``, prefix ``rl_model``), in the
run directory; ``*`` is the frames (``num_timesteps``) the checkpoint was saved at."""

MODEL_RECORD = "model.json"
"""What an archived run keeps of its model (see :func:`archive_run`): ``num_timesteps``, the
zip's ``sha256`` and ``bytes``."""


@dataclasses.dataclass(frozen=True)
class Run:
    """One rl-zoo3 run directory, ``<log_root>/<label>/<algo>/<env>_<id>/``."""

    path: Path
    args: dict[str, Any]
    """rl-zoo3's ``args.yml``: the command-line flags."""
    config: dict[str, Any]
    """rl-zoo3's ``config.yml``: the hyperparameters after ``-params``."""

    @classmethod
    def load(cls, path: str | Path) -> Run:
        """Read a run directory (the one holding ``<env>/args.yml``)."""
        path = Path(path)
        args_files = sorted(path.glob("*/args.yml"))
        if not args_files:
            raise FileNotFoundError(f"{path} is not an rl-zoo3 run directory (no <env>/args.yml in it)")
        return cls(path, read_run_yaml(args_files[0]), read_run_yaml(args_files[0].with_name("config.yml")))

    @property
    def label(self) -> str:
        """The ``-f`` folder's name: a method or an experiment name."""
        return self.path.parent.parent.name

    @property
    def run_id(self) -> int:
        """The ``<id>`` of ``<env>_<id>`` (rl-zoo3's ``--uuid`` appends ``_<uuid>`` after it)."""
        return int(self.path.name[len(self.env_id) + 1:].split("_")[0])

    @property
    def env_id(self) -> str:
        return str(self.args["env"])

    @property
    def algo(self) -> str:
        return str(self.args["algo"])

    @property
    def method(self) -> str:
        """The aux-task preset trained (``config.yml``'s ``aux_tasks``), else the label."""
        aux_tasks = self.config.get("aux_tasks")
        return aux_tasks if isinstance(aux_tasks, str) else self.label

    @property
    def seed(self) -> int:
        return int(self.args["seed"])

    @property
    def frames(self) -> int:
        """The frame budget: ``-n`` if given, else the hyperparameter file's ``n_timesteps``."""
        n_timesteps = int(self.args["n_timesteps"])
        return n_timesteps if n_timesteps > 0 else int(self.config["n_timesteps"])

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The ``--env-kwargs`` given."""
        return dict(self.args.get("env_kwargs") or {})

    @property
    def training_env_kwargs(self) -> dict[str, Any]:
        """The keyword arguments its environments were built with: the hyperparameter file's
        ``env_kwargs`` updated by ``--env-kwargs`` (``config.yml`` keeps them merged)."""
        return {**dict(self.config.get("env_kwargs") or {}), **self.env_kwargs}

    @property
    def paper(self) -> bool:
        """Whether it trained the paper's configuration (``sb3-aux train --paper``): a file of
        ``zoo_configs/paper/``, or any made before the default recipe existed (no ``curriculum`` key)."""
        return Path(str(self.args.get("conf_file") or "")).parent.name == PAPER_CONFIG_FOLDER or "curriculum" not in self.config

    @property
    def max_episode_steps(self) -> int:
        """The step limit of its training episodes: ``max_episode_steps`` among its environments'
        keyword arguments, else the env's registered one."""
        return int(self.training_env_kwargs.get("max_episode_steps") or gym.spec(self.env_id).max_episode_steps)

    @property
    def hyperparams(self) -> dict[str, Any]:
        """The ``-params`` overrides."""
        return dict(self.args.get("hyperparams") or {})

    @property
    def trained_agent(self) -> Path | None:
        """The model given with ``-i`` (fine-tuning), or None for a run from scratch."""
        return Path(self.args["trained_agent"]) if self.args.get("trained_agent") else None

    @property
    def model_path(self) -> Path:
        return self.path / f"{self.env_id}.zip"

    @property
    def checkpoints(self) -> dict[int, Path]:
        """The run's checkpoints (:data:`CHECKPOINT_PATTERN`), frames -> model file, by frames. SB3
        saves one as its frame is collected, before the update on the rollout that frame ends, so
        the checkpoint at the run's last frame is not its final model."""
        prefix, suffix = CHECKPOINT_PATTERN.split("*")
        found = {int(path.name[len(prefix):-len(suffix)]): path for path in self.path.glob(CHECKPOINT_PATTERN)}
        return dict(sorted(found.items()))

    @property
    def record_path(self) -> Path:
        return self.path / MODEL_RECORD

    @property
    def trained_frames(self) -> int:
        """Frames the saved model was trained for: from the model, else from an archived run's
        :data:`MODEL_RECORD`; 0 without either (still training, or stopped before saving)."""
        if self.model_path.is_file():
            with zipfile.ZipFile(self.model_path) as archive:
                return int(json.loads(archive.read("data"))["num_timesteps"])
        if self.record_path.is_file():
            return int(json.loads(self.record_path.read_text())["num_timesteps"])
        return 0

    @property
    def finished(self) -> bool:
        """The model is saved after its whole budget (rl-zoo3 also saves one on Ctrl-C)."""
        return self.trained_frames >= self.frames


def archive_run(run: Run, destination_root: str | Path) -> Run:
    """Copy a finished run, all but its model and checkpoints (tens of MB each), to
    ``destination_root/<label>/<algo>/<env>_<id>/``: args and config, monitor files (without their
    wall-clock column, :data:`ARCHIVE_DROPPED_MONITOR_COLUMNS`), cached evaluations and
    ``train.log``, gzip-compressed, and :data:`MODEL_RECORD` in the model's place. The copy is a run
    under the log root ``destination_root``: its curves, thresholds and cached evaluations report
    as the original's do, but it cannot be evaluated anew or fine-tuned from.

    Archiving the same model again overwrites its copy, wherever it is. Where ``<env>_<id>``
    already holds another model's record (a run of another machine, numbered there), the copy
    takes the next free id, as rl-zoo3 numbers runs.

    :return: the archived run
    :raises ValueError: when the run is not finished, or already under ``destination_root``
    """
    if not run.finished:
        raise ValueError(f"{run.path} is not finished ({run.trained_frames:,} of {run.frames:,} frames): only a "
                         "finished run can be archived")
    folder = Path(destination_root) / run.label / run.algo
    destination = folder / run.path.name
    if not destination.resolve().is_relative_to(Path(destination_root).resolve()) or \
            any(part in ("", ".", "..") or "/" in part or "\\" in part for part in (run.label, run.algo)):
        raise ValueError(f"{run.path}: its label {run.label!r} and algo {run.algo!r} (args.yml) would archive it to "
                         f"{destination}, outside {destination_root}; a run's label and algo are single folder names")
    if destination.resolve() == run.path.resolve():
        raise ValueError(f"{run.path} is already under {destination_root}: archive it to another log root")
    record = _model_record(run)
    archived = {path: Run.load(path) for path in folder.glob(f"{run.env_id}_*")}
    same_model = [path for path, copy in archived.items() if _model_record(copy) == record]
    if same_model:
        destination = same_model[0]
    elif destination.exists():
        destination = folder / f"{run.env_id}_{max(copy.run_id for copy in archived.values()) + 1}"
    # Lock files: cached evaluations being written right now, the training lock; .zip: the model, replaced by its record, and the
    # checkpoints, whose cached evaluations are kept; CSV files (monitors, cached evaluations) and train.log: kept
    # gzip-compressed below; resume/: a resume checkpoint left by a finished run is a GB of replay.
    ignored = shutil.ignore_patterns(run.model_path.name, CHECKPOINT_PATTERN, "*.lock", "*.csv", TRAIN_LOG,
                                     resume.RESUME_FOLDER)
    shutil.copytree(run.path, destination, ignore=ignored, dirs_exist_ok=True, copy_function=atomic_copy)
    for table in run.path.glob("*.csv"):
        if table.name.endswith(MONITOR_SUFFIX):
            write_gzip(destination / f"{table.name}.gz", monitor_summary(table.read_text()).encode())
            (destination / table.name).unlink(missing_ok=True)
        else:
            compress_csv(table, destination)
    if (run.path / TRAIN_LOG).is_file():
        compress_csv(run.path / TRAIN_LOG, destination)
    atomic_write_text(destination / MODEL_RECORD, json.dumps(record, indent=2) + "\n")
    return Run.load(destination)


def compress_csv(source: Path, folder: Path) -> Path:
    """gzip a CSV file (monitor files and cached evaluations shrink to a fifth) to ``folder/<name>.gz``
    atomically, and remove an earlier uncompressed copy there. No name or time goes in the gzip
    header, so archiving the same file again gives the same bytes; pandas reads either form.

    :return: the compressed copy
    """
    destination = write_gzip(folder / f"{source.name}.gz", source.read_bytes())
    if (folder / source.name).resolve() != source.resolve():
        (folder / source.name).unlink(missing_ok=True)
    return destination


def write_gzip(destination: Path, data: bytes) -> Path:
    """``data`` gzip-compressed to ``destination``, atomically; no name or time in the gzip header,
    so the same data gives the same bytes."""
    with atomic_path(destination) as temporary, temporary.open("wb") as raw, \
            gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as compressed:
        compressed.write(data)
    return destination


ARCHIVE_DROPPED_MONITOR_COLUMNS = ("t",)
"""Monitor columns an archive leaves out: ``t``, the wall-clock seconds at each episode's end, which
no report reads (curves are by frames) and which took five sixths of a compressed monitor file."""


def monitor_summary(text: str) -> str:
    """A monitor file's ``text`` (SB3's JSON line, the column names, a row per episode) without the
    columns of :data:`ARCHIVE_DROPPED_MONITOR_COLUMNS`; the other values as written."""
    header, names, *rows = text.splitlines(keepends=True)
    kept = [index for index, name in enumerate(names.rstrip("\r\n").split(","))
            if name not in ARCHIVE_DROPPED_MONITOR_COLUMNS]

    def cut(line: str) -> str:  # the line's own ending: SB3's csv writer ends rows with \r\n, its JSON line with \n
        values = line.rstrip("\r\n").split(",")  # numbers and booleans: no quoted commas
        return ",".join(values[index] for index in kept) + line[len(line.rstrip("\r\n")):]
    return header + "".join(cut(line) for line in (names, *rows))


def read_stored_text(path: Path) -> str:
    """The text of ``path`` (a file a run writes, e.g. ``train.log``) or of its archived copy ``<name>.gz``.

    :raises FileNotFoundError: naming ``path``, when neither is there
    """
    stored = stored_table(path)
    if stored is None:
        raise FileNotFoundError(f"no {path} (nor {path.name}.gz)")
    return gzip.decompress(stored.read_bytes()).decode() if stored.suffix == ".gz" else stored.read_text()


def stored_table(path: Path) -> Path | None:
    """``path`` (a CSV file a run writes), or its archived copy ``<name>.gz`` (:func:`compress_csv`);
    None where neither is there."""
    return next((candidate for candidate in (path, path.with_name(f"{path.name}.gz")) if candidate.is_file()), None)


def monitor_files(path: Path) -> list[Path]:
    """A run's monitor files: SB3's ``<i>.monitor.csv``, or an archive's ``<i>.monitor.csv.gz``.

    :raises ValueError: both forms of one environment's file are there (its episodes would count twice)
    """
    files = sorted([*path.glob(f"*{MONITOR_SUFFIX}"), *path.glob(f"*{MONITOR_SUFFIX}.gz")])
    envs = [file.name.split(".")[0] for file in files]
    twice = sorted({env for env in envs if envs.count(env) > 1})
    if twice:
        raise ValueError(f"{path} holds environment {', '.join(twice)}'s monitor file both plain and gzip-compressed; "
                         "keep one of each")
    return files


def _model_record(run: Run) -> dict[str, Any] | None:
    """:data:`MODEL_RECORD`'s content for ``run``: of its model, else its own record (None: neither)."""
    if run.model_path.is_file():
        model = run.model_path.read_bytes()
        return {"num_timesteps": run.trained_frames, "sha256": hashlib.sha256(model).hexdigest(), "bytes": len(model)}
    return json.loads(run.record_path.read_text()) if run.record_path.is_file() else None


def find_runs(log_root: str | Path, label: str | None = None, env_id: str | None = None) -> list[Run]:
    """Every run under ``log_root`` (of ``label`` / ``env_id`` when given), finished or not,
    ordered by label, environment, seed and run id."""
    pattern = f"{label or '*'}/*/*/*/args.yml"
    found = [Run.load(args_file.parent.parent) for args_file in Path(log_root).glob(pattern)]
    found = [run for run in found if env_id is None or run.env_id == env_id]
    return sorted(found, key=lambda run: (run.label, run.env_id, run.seed, run.run_id))


def _zoo_items(values: Mapping[str, Any]) -> list[str]:
    """rl-zoo3's ``key:value`` arguments; it evaluates each value as a Python expression."""
    return [f"{key}:{value!r}" for key, value in values.items()]


def _budget(method: str, env_id: str, frames: int | None, paper: bool = False) -> int:
    """The frames a run of ``method`` trains: ``frames``, else its hyperparameter file's budget."""
    if frames is not None:
        return frames
    return int(yaml.safe_load(method_config_path(method, paper=paper).read_text())[env_id]["n_timesteps"])


def _same_path(a: Path | None, b: str | Path | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and a.resolve() == Path(b).resolve())


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run to make: ``sb3-aux train --method M --env E -f LOG_ROOT/LABEL --seed S ...``."""

    label: str
    """The run's ``-f`` folder name under the log root: a method or any experiment name."""
    env_id: str
    seed: int
    frames: int | None = None
    """``-n``; None trains the hyperparameter file's ``n_timesteps`` (the paper's budget)."""
    method: str | None = None
    """The hyperparameter file ``zoo_configs/<method>.yml``; None: ``label``."""
    hyperparams: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """``-params`` overrides, e.g. ``{"n_envs": 4}``."""
    env_kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """``--env-kwargs``, e.g. ``{"resolution": 48}``."""
    trained_agent: str | Path | None = None
    """``-i``: continue training this saved model (fine-tuning)."""
    extra_args: Sequence[str] = ()
    """Other ``sb3-aux train`` flags; they should not change what is trained (``--num-threads``)."""
    paper: bool = False
    """``--paper``: the paper's configuration (``zoo_configs/paper/<method>.yml``), not the default recipe."""

    @property
    def method_name(self) -> str:
        return self.method or self.label

    def argv(self, log_root: str | Path) -> list[str]:
        """The ``sb3-aux train`` arguments of this run under ``log_root``."""
        folder = Path(log_root) / self.label
        argv = ["train", "--method", self.method_name, *(["--paper"] if self.paper else []), "--env", self.env_id,
                "-f", str(folder), "--seed", str(self.seed), "-tb", str(folder / "tensorboard"), "--eval-freq", "-1"]
        if self.frames is not None:
            argv += ["-n", str(self.frames)]
        if self.hyperparams:
            argv += ["-params", *_zoo_items(self.hyperparams)]
        if self.env_kwargs:
            argv += ["--env-kwargs", *_zoo_items(self.env_kwargs)]
        if self.trained_agent is not None:
            argv += ["-i", str(self.trained_agent)]
        return argv + list(self.extra_args)

    def matches(self, run: Run) -> bool:
        """Whether ``run`` has these settings: environment, seed, configuration (the recipe or the
        paper's), frame budget, ``-params``, ``--env-kwargs`` and ``-i`` (not ``extra_args``)."""
        return (
            run.env_id == self.env_id
            and run.seed == self.seed
            and run.paper == self.paper
            and run.frames == _budget(self.method_name, self.env_id, self.frames, self.paper)
            and run.hyperparams == dict(self.hyperparams)
            and run.env_kwargs == dict(self.env_kwargs)
            and _same_path(run.trained_agent, self.trained_agent)
        )

    def made(self, run: Run) -> bool:
        """Whether ``run`` is a finished run of these settings (:meth:`matches`)."""
        return self.matches(run) and run.finished


def train_run(log_root: str | Path, spec: RunSpec) -> Run:
    """Make the run ``spec`` under ``log_root`` with ``sb3-aux train``, in this process.

    rl-zoo3's periodic evaluation is off (``--eval-freq -1``: curves come from the training
    monitors, metrics from :func:`evaluate_run`; an ``--eval-freq`` in ``extra_args`` wins, as
    later flags do in argparse). TensorBoard logs go to ``LOG_ROOT/LABEL/tensorboard``. The
    command and what it prints go to the run's ``train.log`` rather than flooding a notebook
    (rl-zoo3's ``command.txt`` holds this process's command line, e.g. the Jupyter kernel's).

    Other trainers may make runs of the same label meanwhile (other seeds, say); start them a few
    seconds apart, since rl-zoo3 numbers a run when it starts and creates its folder a moment later.

    :return: the new run
    :raises RuntimeError: when the command fails (with the end of its output), or is stopped
        before its budget (Ctrl-C, SIGTERM), so a caller never evaluates a half-trained model
    """
    argv = spec.argv(log_root)
    before = {run.path for run in find_runs(Path(log_root), spec.label, spec.env_id)}
    command, output = _run_sb3_aux(argv)
    # Another trainer of the same label may have started runs meanwhile: ours is the new one of these settings.
    new_runs = [run for run in find_runs(Path(log_root), spec.label, spec.env_id)
                if run.path not in before and spec.matches(run)]
    if len(new_runs) != 1:
        raise RuntimeError(f"{command} made {len(new_runs)} new runs of these settings:\n{output[-4000:]}")
    return _finished(new_runs[0], command, output)


def _run_sb3_aux(argv: list[str]) -> tuple[str, str]:
    """Run ``sb3-aux ARGV`` in this process; its command line and what it printed.

    :raises RuntimeError: it failed (with the end of its output)
    """
    command = shlex.join(["sb3-aux", *argv])
    output = io.StringIO()
    try:
        with contextlib.redirect_stdout(output), contextlib.redirect_stderr(output):
            status = sb3_aux_main(argv)
    except (Exception, SystemExit) as error:  # SystemExit: rl-zoo3's argparse rejected a flag
        raise RuntimeError(f"{command} failed:\n{output.getvalue()[-4000:]}") from error
    if status != 0:
        raise RuntimeError(f"{command} failed (exit status {status}):\n{output.getvalue()[-4000:]}")
    return command, output.getvalue()


def _finished(run: Run, command: str, output: str) -> Run:
    """``run`` after its command, with ``train.log`` written.

    :raises RuntimeError: the command stopped before the run's budget
    """
    run = Run.load(run.path)
    atomic_write_text(run.path / TRAIN_LOG, f"{command}\n\n{output}")
    if not run.finished:  # Ctrl-C or SIGTERM: rl-zoo3 saves the model so far and returns as if done
        raise RuntimeError(f"{command} was stopped after {run.trained_frames} of {run.frames} frames; the model "
                           f"trained so far and the run's resume checkpoint are kept in {run.path}: train_or_load "
                           "(or sb3-aux train --resume) continues it, or delete that folder to train the run anew")
    return run


def resume_run(run: Run) -> Run:
    """Continue an unfinished run from its resume checkpoint (``sb3-aux train --resume``), in this
    process; its ``train.log`` then holds the resumed part's output (TensorBoard holds all of it).

    :return: the finished run
    :raises RuntimeError: the command failed or stopped early (e.g. another process trains the run)
    """
    checkpoint = resume.latest_checkpoint(run.path)
    frames = resume.read_marker(checkpoint)["num_timesteps"] if checkpoint is not None else 0
    command, output = _run_sb3_aux(["train", "--resume", str(run.path)])  # a finished run drops its checkpoint
    return _finished(run, command, f"(resumed from {checkpoint} at {frames:,} frames; the output before it is not kept)\n{output}")


def train_or_load(log_root: str | Path, spec: RunSpec) -> Run:
    """The newest finished run under ``log_root`` made with ``spec``'s settings (see
    :meth:`RunSpec.made`) if one exists; else the newest unfinished one with a resume checkpoint that
    no process is training, continued (:func:`resume_run`); else :func:`train_run`. Delete a run
    directory (or pick another label) to retrain it."""
    candidates = [run for run in reversed(find_runs(log_root, spec.label, spec.env_id)) if spec.matches(run)]
    for run in candidates:
        if run.finished:
            return run
    for run in candidates:
        if resume.latest_checkpoint(run.path) is not None and not _being_trained(run):
            return resume_run(run)
    return train_run(log_root, spec)


def _being_trained(run: Run) -> bool:
    """Whether a live process holds the run's training lock."""
    lock = filelock.FileLock(run.path / TRAINING_LOCK)
    try:
        lock.acquire(timeout=0)
    except filelock.Timeout:
        return True
    lock.release()
    return False


def load_episodes(run: Run | str | Path) -> pd.DataFrame:
    """The finished training episodes of all environments, ordered by frames.

    Columns (:data:`EPISODE_COLUMNS`): ``frames`` (run frames when the episode ended, see the
    module docstring), ``env`` (monitor file index), ``length`` (steps), ``reward``, ``success``
    (the monitor's ``is_success`` column where it logs one, else reward > 0).
    """
    path = run.path if isinstance(run, Run) else Path(run)
    files = monitor_files(path)
    if not files:
        raise FileNotFoundError(f"no *.monitor.csv (or archived *.monitor.csv.gz) in {path}")
    tables = []
    for file in files:
        monitor = pd.read_csv(file, skiprows=1)  # line 1: Monitor's JSON header; pandas reads .gz as well
        tables.append(pd.DataFrame({
            "frames": monitor["l"].cumsum() * len(files),
            "env": int(Path(file).name.split(".")[0]),
            "length": monitor["l"],
            "reward": monitor["r"],
            "success": monitor["is_success"].astype(bool) if "is_success" in monitor else monitor["r"] > 0,
        }))
    episodes = pd.concat(tables, ignore_index=True)
    return episodes.sort_values(["frames", "env"], ignore_index=True)[list(EPISODE_COLUMNS)]


def learning_curve(episodes: pd.DataFrame, window: int = 100) -> pd.DataFrame:
    """Mean episode ``length`` and ``success`` over the last ``window`` episodes (fewer at the
    start), indexed by frames: SB3's ``rollout/ep_len_mean`` and ``rollout/success_rate``."""
    return episodes.set_index("frames")[["length", "success"]].astype(float).rolling(window, min_periods=1).mean()


def on_grid(curve: pd.DataFrame, grid: np.ndarray) -> pd.DataFrame:
    """The curve at each frame of ``grid``: its latest value at or before it (NaN before its first point)."""
    latest = curve[~curve.index.duplicated(keep="last")]
    return latest.reindex(pd.Index(grid, name="frames"), method="ffill")


SPREAD_STATS = ("mean", "std", "min", "max", "count")
"""Statistics over runs of :func:`aggregate_curves` (``count``: runs with a value there)."""


def aggregate_curves(curves: Sequence[pd.DataFrame], grid: np.ndarray | None = None, n_points: int = 100) -> pd.DataFrame:
    """Statistics of several runs' curves (e.g. one per seed) on a common frame grid (``std``:
    pandas' sample standard deviation, NaN for one run).

    :param grid: frames to evaluate at; default ``n_points`` from 0 to the end of the shortest
        curve, so every run covers the whole grid (runs have a value from their first episode)
    :return: indexed by frames; columns ``(metric, stat)``, stat in :data:`SPREAD_STATS`
    """
    if not curves:
        raise ValueError("no curves to aggregate")
    if grid is None:
        grid = np.linspace(0, min(curve.index.max() for curve in curves), n_points)
    sampled = [on_grid(curve, grid) for curve in curves]
    return pd.concat(
        {metric: pd.concat([s[metric] for s in sampled], axis=1).agg(list(SPREAD_STATS), axis=1) for metric in curves[0]},
        axis=1,
    )


def aggregate_runs(runs: Sequence[Run], window: int = 100, n_points: int = 100) -> pd.DataFrame:
    """:func:`aggregate_curves` of the runs' :func:`learning_curve` (e.g. one method, several seeds)."""
    return aggregate_curves([learning_curve(load_episodes(run), window) for run in runs], n_points=n_points)


def frames_to_threshold(episodes: pd.DataFrame, threshold: float, window: int = 100, metric: str = "success") -> float:
    """The first frame at which the mean ``metric`` over the last ``window`` episodes (a full
    window) reaches ``threshold``; NaN if it never does."""
    rolling = episodes.set_index("frames")[metric].astype(float).rolling(window).mean()
    reached = rolling.index[rolling >= threshold]
    return float(reached[0]) if len(reached) else math.nan


def threshold_table(runs_by_name: Mapping[str, Sequence[Run]], threshold: float, window: int = 100) -> pd.DataFrame:
    """:func:`frames_to_threshold` of the training success rate for every run: one row per name,
    one column per seed."""
    return pd.DataFrame.from_dict(
        {name: {run.seed: frames_to_threshold(load_episodes(run), threshold, window) for run in group}
         for name, group in runs_by_name.items()},
        orient="index",
    ).rename(columns=lambda seed: f"seed {seed}")


def late_episodes(episodes: pd.DataFrame, last_frames: int) -> pd.DataFrame:
    """The episodes that ended in the last ``last_frames`` frames up to the run's last finished episode."""
    if last_frames <= 0:
        raise ValueError(f"last_frames must be a positive number of frames, got {last_frames!r}.")
    return episodes[episodes["frames"] > episodes["frames"].max() - last_frames]


def late_training(episodes: pd.DataFrame, last_frames: int) -> pd.Series:
    """Mean ``success`` and ``length`` of the :func:`late_episodes`, and their number (``episodes``).
    Thousands of episodes near the end of training: a steadier score of where a run ended than one
    evaluation of its final model, which may be caught in a swing between early terminates and wandering."""
    return _scores(late_episodes(episodes, last_frames))


def frame_window(episodes: pd.DataFrame, end: int, frames: int) -> pd.Series:
    """Mean ``success`` and ``length`` of the episodes that ended in ``(end - frames, end]``
    (NaN where none did), and their number (``episodes``)."""
    return _scores(episodes[(episodes["frames"] > end - frames) & (episodes["frames"] <= end)])


def _scores(ended: pd.DataFrame) -> pd.Series:
    return pd.Series({"success": ended["success"].mean(), "length": ended["length"].mean(), "episodes": len(ended)})


SUCCESS_STEPS_MEDIAN = "success steps (median)"
"""The column of the median steps of a success, in :func:`training_outcomes` and :func:`episode_outcomes`."""

QUICK_STOP_STEPS = 10
""":func:`training_outcomes`' line between a quick wrong terminate and a later one: fewer steps than
a look around (four turns) and a few moves take."""


def training_outcomes(episodes: pd.DataFrame, step_limit: int, quick_steps: int = QUICK_STOP_STEPS) -> pd.Series:
    """How training episodes end: the shares of ``success``, of wrong terminates in fewer than
    ``quick_steps`` steps and in more, and of the ``step_limit`` (they sum to 1), then the median
    steps of a success. Monitor files hold no distance to the goal, so unlike
    :func:`episode_outcomes` the wrong terminates split by when they came, not where."""
    limited = ~episodes["success"] & (episodes["length"] >= step_limit)
    wrong = ~episodes["success"] & ~limited
    quick = episodes["length"] < quick_steps
    return pd.Series({
        "success": episodes["success"].mean(),
        f"wrong terminate < {quick_steps} steps": (wrong & quick).mean(),
        f"wrong terminate >= {quick_steps} steps": (wrong & ~quick).mean(),
        "step limit": limited.mean(),
        SUCCESS_STEPS_MEDIAN: episodes.loc[episodes["success"], "length"].median(),
    })


def late_training_outcomes(runs_by_name: Mapping[str, Sequence[Run]], last_frames: int) -> pd.DataFrame:
    """:func:`training_outcomes` of every run's :func:`late_episodes`: one row per name, its seeds' episodes pooled.

    :raises ValueError: when a name's runs have different step limits
    """
    rows = {}
    for name, group in runs_by_name.items():
        limits = {run.max_episode_steps for run in group}
        if len(limits) > 1:
            raise ValueError(f"{name}'s runs have different step limits {sorted(limits)}: tabulate them apart.")
        rows[name] = training_outcomes(pd.concat([late_episodes(load_episodes(run), last_frames) for run in group]),
                                       step_limit=limits.pop())
    return pd.DataFrame.from_dict(rows, orient="index")


@dataclasses.dataclass(frozen=True)
class Retrace:
    """How far two runs' training episodes agree (:func:`first_difference`).

    :param identical_episodes: episodes, over all envs, that both runs played alike before
        ``first_difference`` (all that both finished, where they never differ)
    :param first_difference: run frames at the start of the earliest episode, in any env, whose
        length or reward differs; None where none does
    :param compared_frames: frames up to which both runs have finished episodes in every env
    """

    identical_episodes: int
    first_difference: int | None
    compared_frames: int


def first_difference(a: Run | str | Path, b: Run | str | Path) -> Retrace:
    """Compare two runs episode for episode, env by env, from their monitor files: whether one
    retraces the other (the same seed and settings must give the same episodes on CPU), and
    where they part. Runs of different budgets compare up to the shorter one.

    :raises ValueError: when the runs have different numbers of environments
    """
    first, second = load_episodes(a), load_episodes(b)
    envs = sorted(first["env"].unique())
    if envs != sorted(second["env"].unique()):
        raise ValueError(f"{a} and {b} have different environments ({len(envs)} and {second['env'].nunique()} "
                         "monitor files): only runs with the same n_envs can retrace each other.")
    starts, compared, common_episodes = [], [], 0
    for env in envs:
        mine, theirs = (episodes[episodes["env"] == env] for episodes in (first, second))
        common = min(len(mine), len(theirs))
        common_episodes += common
        compared.append(min(mine["frames"].max(), theirs["frames"].max()))
        played = mine[["length", "reward"]].to_numpy()[:common] != theirs[["length", "reward"]].to_numpy()[:common]
        differing = np.flatnonzero(played.any(axis=1))
        if len(differing):
            episode = mine.iloc[differing[0]]
            starts.append(int(episode["frames"] - episode["length"] * len(envs)))
    start = min(starts, default=None)
    identical = common_episodes if start is None else int((first["frames"] <= start).sum())
    return Retrace(identical, start, int(min(compared)))


def late_training_table(runs_by_name: Mapping[str, Sequence[Run]], last_frames: int) -> pd.DataFrame:
    """:func:`late_training` of every run: one row per name, its training SR per seed
    (``SR seed S``, NaN for a seed it lacks), then the means over its seeds of the SR (``SR``),
    the episode length (``length``) and the number of episodes averaged (``episodes``)."""
    rows, seeds = {}, set()
    for name, group in runs_by_name.items():
        late = {run.seed: late_training(load_episodes(run), last_frames) for run in group}
        seeds.update(late)
        means = pd.DataFrame(late.values()).mean()
        rows[name] = {**{f"SR seed {seed}": scores["success"] for seed, scores in late.items()},
                      "SR": means["success"], "length": means["length"], "episodes": means["episodes"]}
    columns = [f"SR seed {seed}" for seed in sorted(seeds)] + ["SR", "length", "episodes"]
    return pd.DataFrame.from_dict(rows, orient="index")[columns]


CURVE_AXES = {"length": "episode length (steps)", "success": "success rate"}
"""Metrics of :func:`plot_learning_curves`, with their axis labels."""


def plot_learning_curves(
    aggregates: Mapping[str, pd.DataFrame], title: str | None = None, band: tuple[str, str] = ("min", "max")
) -> plt.Figure:
    """One panel per metric of :data:`CURVE_AXES`: each name's mean over runs against frames,
    shaded between the ``band`` statistics (default the lowest and highest run).

    :param aggregates: name -> :func:`aggregate_curves` / :func:`aggregate_runs` result
    """
    figure, axes = plt.subplots(1, len(CURVE_AXES), figsize=(6 * len(CURVE_AXES), 4), constrained_layout=True)
    for ax, (metric, axis_label) in zip(axes, CURVE_AXES.items()):
        for name, aggregate in aggregates.items():
            stats = aggregate[metric]
            (line,) = ax.plot(stats.index, stats["mean"], label=name)
            ax.fill_between(stats.index, stats[band[0]], stats[band[1]], color=line.get_color(), alpha=0.2)
        ax.set_xlabel("frames")
        ax.set_ylabel(axis_label)
        ax.grid(alpha=0.3)
    axes[-1].legend()
    if title:
        figure.suptitle(title)
    return figure


def evaluate_run(
    run: Run,
    n_episodes: int,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = False,
    device: str = "cpu",
    n_envs: int = 1,
    checkpoint: int | None = None,
) -> NavigationMetrics:
    """:func:`~sb3_aux.evaluation.evaluate_navigation` of the run's saved model on its environment,
    built with the run's own environment settings (:attr:`Run.training_env_kwargs`) updated by ``env_kwargs``.

    :param n_envs: environments playing the task list at once (batched predictions)
    :param checkpoint: evaluate the checkpoint saved at these frames (:attr:`Run.checkpoints`) instead
    """
    if not run.model_path.is_file() and run.record_path.is_file():
        raise FileNotFoundError(f"{run.path} is an archived run (its {MODEL_RECORD} stands for the model): it reports the "
                                "evaluations cached in it but cannot play new ones; retrain it with the same settings "
                                "for a model")
    model_path = run.model_path
    if checkpoint is not None:
        if checkpoint not in run.checkpoints:
            raise ValueError(f"{run.path} has no checkpoint at {checkpoint:,} frames; it has "
                             f"{', '.join(f'{frames:,}' for frames in run.checkpoints) or 'none'} (train it with "
                             "--save-freq for checkpoints)")
        model_path = run.checkpoints[checkpoint]
    kwargs = {**run.training_env_kwargs, **(env_kwargs or {})}
    model = load_model(str(model_path), run.algo, device, run.env_id, kwargs)
    with _made_envs(run.env_id, kwargs, n_envs) as envs:
        return evaluate_navigation(model, envs, n_episodes=n_episodes, seed=seed, deterministic=deterministic)


TASK_LIST_ENV_KWARGS = ("distinct_goals",)
"""The run environment keywords that change the fixed task list itself, which the reference agents
then play too; the others (rewards, image size) leave the references' episodes as they are."""


def played_task_list(env_kwargs: Mapping[str, Any], played: Sequence[Run] = ()) -> dict[str, Any]:
    """The task-list keywords (:data:`TASK_LIST_ENV_KWARGS`) of the runs ``played``, from their own
    settings (:attr:`Run.training_env_kwargs`: a zoo file's ``env_kwargs`` join ``--env-kwargs``
    there, e.g. ``distinct_goals``), else of ``env_kwargs`` (a plan's): what reference agents play
    beside them.

    :raises ValueError: when the runs played different task lists, naming two that differ
    """
    def task_list(kwargs: Mapping[str, Any]) -> dict[str, Any]:
        return {key: value for key, value in kwargs.items() if key in TASK_LIST_ENV_KWARGS}

    lists = [task_list(run.training_env_kwargs) for run in played]
    other = next((index for index, kwargs in enumerate(lists) if kwargs != lists[0]), None)
    if other is not None:
        raise ValueError(f"the runs played different task lists ({played[0].path}: {lists[0]}; {played[other].path}: "
                         f"{lists[other]}), so no one reference row fits them: report them apart")
    return lists[0] if lists else task_list(env_kwargs)


def evaluate_references(
    env_id: str, n_episodes: int, seed: int = 0, env_kwargs: Mapping[str, Any] | None = None, n_envs: int = 1
) -> dict[str, NavigationMetrics]:
    """The shortest-path and random rows (``sb3_aux.envs.agents``) on the same task list."""
    with _made_envs(env_id, dict(env_kwargs or {}), n_envs) as envs:
        return {
            title: evaluate_navigation(reference_agent(name, envs, seed), envs, n_episodes=n_episodes, seed=seed)
            for name, title in REFERENCE_AGENTS.items()
        }


@contextlib.contextmanager
def _made_envs(env_id: str, env_kwargs: dict[str, Any], n_envs: int) -> Iterator[list[gym.Env]]:
    if n_envs < 1:
        raise ValueError(f"n_envs must be at least 1, got {n_envs}.")
    envs = [gym.make(env_id, **env_kwargs) for _ in range(n_envs)]
    try:
        yield envs
    finally:
        for env in envs:
            env.close()


def metrics_table(results: Mapping[str, NavigationMetrics | Sequence[NavigationMetrics]]) -> pd.DataFrame:
    """Paper Tables 2-3: one row per name, the mean over its evaluations (one per seed) of every
    metric of :data:`~sb3_aux.evaluation.METRIC_NAMES`, ``SR_std`` (over seeds: whether SR
    differences exceed the seed-to-seed spread), ``seeds`` and ``episodes`` (per seed)."""
    rows = {}
    for name, evaluations in results.items():
        if isinstance(evaluations, NavigationMetrics):
            evaluations = [evaluations]
        per_seed = pd.DataFrame([e.summary() for e in evaluations])
        rows[name] = {
            **per_seed[list(METRIC_NAMES)].mean(),
            "SR_std": per_seed["SR"].std(),
            "seeds": len(per_seed),
            "episodes": int(per_seed["n_episodes"].iloc[0]),
        }
    return pd.DataFrame.from_dict(rows, orient="index")


def success_by_path_length(
    results: Mapping[str, NavigationMetrics | Sequence[NavigationMetrics]], edges: Sequence[int] = (0, 4, 8, 12, 16, 24)
) -> pd.DataFrame:
    """SR by the episode's shortest-path length (actions): one row per name (all its evaluations
    pooled), one column per bin ``(edges[i], edges[i + 1]]`` and a last open-ended one, each
    headed by its range and its number of episodes per evaluation (of the first name). Shows
    whether a method fails only the far goals or the near ones too."""
    labels = [f"{low + 1}-{high}" for low, high in zip(edges, edges[1:])] + [f">{edges[-1]}"]
    rows, counts = {}, None
    for name, evaluations in results.items():
        evaluations = _evaluation_list(evaluations)
        episodes = _pooled_episodes(evaluations)
        binned = pd.cut(episodes["shortest_path_length"], [*edges, math.inf], labels=labels)
        grouped = episodes.groupby(binned, observed=False)["success"]
        rows[name] = grouped.mean()
        counts = (grouped.size() // len(evaluations)) if counts is None else counts
    table = pd.DataFrame.from_dict(rows, orient="index")
    return table.rename(columns=lambda label: f"{label} ({counts[label]})")


NEAR_GOAL_METRES = 0.7
""":func:`episode_outcomes`' line between a near and a far wrong terminate: within about three
0.2 m steps of the goal position, where a view facing the goal's way differs little from it."""


def episode_outcomes(
    results: Mapping[str, NavigationMetrics | Sequence[NavigationMetrics]], near: float = NEAR_GOAL_METRES
) -> pd.DataFrame:
    """How the episodes end: one row per name (all its evaluations pooled), the shares of
    ``success``, of wrong terminates ending within ``near`` metres of the goal (GD) and beyond it,
    and of the step limit (they sum to 1), then the median steps of a success. Tells a method
    that stops beside the goal from one that stops anywhere or wanders."""
    rows = {}
    for name, evaluations in results.items():
        episodes = _pooled_episodes(_evaluation_list(evaluations))
        wrong = ~episodes["success"] & ~episodes["truncated"]
        near_goal = episodes["final_distance_to_goal"] <= near
        rows[name] = {
            "success": episodes["success"].mean(),
            f"wrong terminate <= {near:g} m": (wrong & near_goal).mean(),
            f"wrong terminate > {near:g} m": (wrong & ~near_goal).mean(),
            "step limit": episodes["truncated"].mean(),
            SUCCESS_STEPS_MEDIAN: episodes.loc[episodes["success"], "length"].median(),
        }
    return pd.DataFrame.from_dict(rows, orient="index")


def _evaluation_list(evaluations: NavigationMetrics | Sequence[NavigationMetrics]) -> Sequence[NavigationMetrics]:
    return [evaluations] if isinstance(evaluations, NavigationMetrics) else evaluations


def _pooled_episodes(evaluations: Sequence[NavigationMetrics]) -> pd.DataFrame:
    return pd.DataFrame([row for e in evaluations for row in e.episode_rows()])


@dataclasses.dataclass(frozen=True)
class Plan:
    """What a notebook or script trains and evaluates: where, which seeds, how long."""

    log_root: Path
    seeds: tuple[int, ...]
    frames: int | None
    """Frames per run; None: each hyperparameter file's ``n_timesteps`` (the paper's budgets)."""
    hyperparams: Mapping[str, Any]
    """``-params`` overrides of every run."""
    env_kwargs: Mapping[str, Any]
    """``--env-kwargs`` of every run, and of the reference agents' environment."""
    eval_episodes: int
    train_args: tuple[str, ...] = ()
    """Other ``sb3-aux train`` flags of every run (not compared when loading, see :func:`train_or_load`)."""
    eval_seed: int = 0
    eval_envs: int = 1
    """Environments playing the task list at once (batched predictions, see :func:`evaluate_run`)."""
    window: int = 100
    """Episodes per point of the learning curves."""
    late_frames: int = 200_000
    """The notebooks' late-training tables score the episodes of each run's last ``late_frames`` frames."""
    paper: bool = False
    """Train the paper's configurations (``sb3-aux train --paper``) rather than the default recipe."""

    def train_or_load(self, label: str, env_id: str, method: str | None = None, pretrained: Sequence[Run] = ()) -> list[Run]:
        """One :func:`train_or_load` run per seed; with ``pretrained`` (one run per seed, same
        order), each fine-tunes that run's model (``-i``)."""
        return [train_or_load(self.log_root, spec) for spec in self.specs(label, env_id, method, pretrained)]

    def specs(self, label: str, env_id: str, method: str | None = None, pretrained: Sequence[Run] = ()) -> list[RunSpec]:
        """The runs :meth:`train_or_load` makes, one per seed."""
        if pretrained and len(pretrained) != len(self.seeds):
            raise ValueError(f"pretrained has {len(pretrained)} runs for {len(self.seeds)} seeds")
        sources = [run.model_path for run in pretrained] if pretrained else [None] * len(self.seeds)
        return [RunSpec(label, env_id, seed, self.frames, method, self.hyperparams, self.env_kwargs, source, self.train_args,
                        self.paper) for seed, source in zip(self.seeds, sources)]

    def evaluate(self, runs: Sequence[Run]) -> list[NavigationMetrics]:
        """:func:`evaluate_run` of each run on the plan's task list."""
        return [evaluate_run(run, self.eval_episodes, self.eval_seed, n_envs=self.eval_envs) for run in runs]

    def references(self, env_id: str, played: Sequence[Run] = ()) -> dict[str, NavigationMetrics]:
        """:func:`evaluate_references` on the plan's task list, or on the one the runs ``played``
        (:func:`played_task_list`: a zoo file may choose the goals)."""
        env_kwargs = {**self.env_kwargs, **played_task_list(self.env_kwargs, played)}
        return evaluate_references(env_id, self.eval_episodes, self.eval_seed, env_kwargs, self.eval_envs)


FULL_PLAN = Plan(log_root=Path("logs"), seeds=(1, 2, 3), frames=None, hyperparams={}, env_kwargs={}, eval_episodes=1000,
                 eval_envs=16)
"""Real results: the paper's budgets, hyperparameters and 1000 evaluation episodes, three seeds."""

QUICK_PLAN = Plan(
    log_root=Path("logs/quick"),
    seeds=(1, 2),
    frames=1000,
    # Few envs and a small replay: the same code paths, in seconds per run on a CPU.
    hyperparams={"n_envs": 4, "replay_buffer_size": 200},
    env_kwargs={"resolution": 48},
    eval_episodes=5,
    # A second torch thread gains nothing on batches of 4 and, on a busy 2-core machine,
    # made a run 2.5x slower here.
    train_args=("--num-threads", "1"),
    window=20,
)
"""A smoke run of a notebook end to end (CI): every step, tiny budgets, its own log folder."""

