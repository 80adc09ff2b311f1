"""rl-zoo3 integration: importing this module makes ``--algo aux_a2c`` work in rl-zoo3.

rl-zoo3 looks algorithms up in one plain dict, ``rl_zoo3.ALGOS`` (the same object that
``rl_zoo3.train``, ``rl_zoo3.enjoy`` and ``rl_zoo3.exp_manager`` import), and samplers for
``-optimize`` in ``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER`` / ``HYPERPARAMS_CONVERTER``.
This module adds ``aux_a2c`` to all three, which is the pattern rl-zoo3 documents for external
algorithms, and makes ``rl_zoo3.train`` use :class:`NavExperimentManager`::

    import sb3_aux.zoo  # noqa: F401
    import rl_zoo3.train

    rl_zoo3.train.train()   # python my_train.py --algo aux_a2c --env VisNav-Real-v0 -conf zoo_configs/ours.yml

Hyperparameter files, one per method, live in ``zoo_configs/`` (:func:`method_config_path`).
"""

from __future__ import annotations

import difflib
import importlib.resources
import inspect
import os
import shutil
import sys
from pathlib import Path
from typing import Any

import filelock
import optuna
import yaml
import rl_zoo3
import rl_zoo3.train
import torch as th
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

import sb3_aux  # noqa: F401  (registers the env ids for rl-zoo3's registry check)
from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.aux_tasks import AUX_TASK_PRESETS, METHOD_PRESETS
from sb3_aux.common import resume
from sb3_aux.common.callbacks import DEFAULT_RESUME_CHECKPOINT_FRAMES, ResumeCheckpointCallback
from sb3_aux.common.checks import check_count
from sb3_aux.common.files import read_run_yaml
from sb3_aux.registration import ENVIRONMENTS, check_env_kwargs

ALGO_NAME = "aux_a2c"
"""The ``--algo`` name of :class:`~sb3_aux.aux_a2c.AuxA2C` in rl-zoo3."""

ZOO_CONFIG_DIR = Path(str(importlib.resources.files("sb3_aux.zoo_configs")))
"""The rl-zoo3 hyperparameter files (``<method>.yml``: the default recipe; ``paper/<method>.yml``:
the paper's literal configuration): the repository's ``zoo_configs/``, installed as package data."""
PAPER_CONFIG_FOLDER = "paper"
"""The folder of ``ZOO_CONFIG_DIR`` with the paper's configurations (``sb3-aux train --paper``)."""

METHODS = METHOD_PRESETS
"""Methods with a hyperparameter file: the paper's configurations (aux-task presets)."""

TUNED_AUX_TASKS = "ours"
"""The preset whose task weights ``-optimize`` samples (the paper's full method)."""

RESUME_CHECKPOINT_KEY = "resume_checkpoint_frames"
"""Hyperparameter-file key (also ``-params``): frames between resume checkpoints, 0 for none."""
TRAINING_LOCK = ".training.lock"
"""Held in a run's folder by the process training it, so that no second one resumes it meanwhile."""


def method_config_path(method: str, paper: bool = False) -> Path:
    """``zoo_configs/<method>.yml`` (the default recipe), or with ``paper`` ``zoo_configs/paper/<method>.yml``.

    :raises ValueError: for an unknown method or a missing file
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; methods: {', '.join(METHODS)}")
    path = (ZOO_CONFIG_DIR / PAPER_CONFIG_FOLDER if paper else ZOO_CONFIG_DIR) / f"{method}.yml"
    if not path.is_file():
        raise ValueError(f"hyperparameter file {path} not found; pass your own with -conf FILE")
    return path


def sample_aux_a2c_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """rl-zoo3 sampler for ``aux_a2c``: learning rate, entropy, rollout length and every aux weight.

    The weights of :data:`TUNED_AUX_TASKS` are sampled log-uniformly within a factor of 10 of
    Table 1's value (they span 0.01 to 1, so a common absolute range would starve the small ones).
    The returned keyword arguments replace the YAML entry's, ``aux_tasks`` included.
    """
    params = {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True),
        "ent_coef": trial.suggest_float("ent_coef", 1e-4, 1e-2, log=True),
        "n_steps": trial.suggest_categorical("n_steps", [10, 20, 40]),
    }
    for task, options in AUX_TASK_PRESETS[TUNED_AUX_TASKS].items():
        weight = options.get("weight", 1.0)
        params[f"weight_{task}"] = trial.suggest_float(f"weight_{task}", weight / 10, weight * 10, log=True)
    return convert_aux_a2c_params(params)


def convert_aux_a2c_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """Optuna trial parameters (flat ``weight_<task>`` floats) -> ``AuxA2C`` keyword arguments.

    rl-zoo3 calls it on a stored trial's parameters for ``--trial-id`` and for the best trial's
    reported hyperparameters. The weights come back as ``aux_weights`` over the
    :data:`TUNED_AUX_TASKS` preset, so a trained trial's ``config.yml`` still names its method.
    """
    prefix = "weight_"
    return {
        **{key: value for key, value in sampled_params.items() if not key.startswith(prefix)},
        "aux_tasks": TUNED_AUX_TASKS,
        "aux_weights": {key[len(prefix):]: value for key, value in sampled_params.items() if key.startswith(prefix)},
    }


OPTUNA_HEARTBEAT_SECONDS = 60
"""How often a sweep worker on an RDB storage marks its trial alive; a trial silent for twice that
(its worker was killed) is marked failed when another worker starts its next trial."""


class HeartbeatRDBStorage(optuna.storages.RDBStorage):
    """Optuna's RDB storage (PostgreSQL, MySQL, SQLite URLs) with its heartbeat on, so that the trial of
    a killed worker ends FAIL instead of RUNNING for ever. rl-zoo3 takes ``--storage`` as text and
    asks it ``endswith(".log")`` (its journal-file case); this storage answers for itself."""

    def endswith(self, suffix: str) -> bool:
        return False


class NavExperimentManager(ExperimentManager):
    """rl-zoo3's experiment manager, sampling actions when it evaluates an sb3-aux environment.

    rl-zoo3 evaluates greedily (``--eval-freq``, and the score of every ``-optimize`` trial) except
    on Atari and MiniGrid. A greedy navigation policy early in training rarely terminates: on
    ``VisNav-Real-v0`` at tau 0.1 after 100k frames, every greedy evaluation episode ran to the
    300-step limit (SR 0) while the same model's sampled actions succeeded in 13 % of episodes.
    A2C-VN and :func:`sb3_aux.evaluation.evaluate_navigation` sample, and so does this. Other
    environments keep rl-zoo3's choice.
    """

    def __init__(self, args: Any, algo: str, env_id: str, *more: Any, resume_from: Path | None = None,
                 optuna_heartbeat: int = OPTUNA_HEARTBEAT_SECONDS, **kwargs: Any) -> None:
        super().__init__(args, algo, env_id, *more, **kwargs)
        if env_id in ENVIRONMENTS:
            self.deterministic_eval = False
        if isinstance(self.storage, str) and "://" in self.storage and not self.storage.endswith(".log"):
            check_count("--optuna-heartbeat", optuna_heartbeat)
            self.storage = HeartbeatRDBStorage(self.storage, heartbeat_interval=optuna_heartbeat,
                                               grace_period=2 * optuna_heartbeat)
        self.train_argv = list(sys.argv[1:])  # what rl-zoo3 parsed: a checkpoint's way back to this run
        self.resume_checkpoint_frames = DEFAULT_RESUME_CHECKPOINT_FRAMES
        self.resume_from = resume_from
        self._training_lock: filelock.BaseFileLock | None = None
        if resume_from is not None:
            # The run goes on in its own folder, from its checkpoint, appending to its monitor files.
            run = resume_from.parent.parent
            self.save_path, self.params_path = str(run), str(run / self.env_name)
            self.trained_agent, self.continue_training = str(resume_from / "model.zip"), True

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """rl-zoo3's, with two changes. ``--env-kwargs`` add to (and override) the file's ``env_kwargs``
        rather than replace them all, so a file's environment settings survive a ``dataset_path`` given
        on the command line. A resumed run reads the hyperparameters it started with (its
        ``config.yml``, ``-params`` applied), not the file again: an edit of the file since, or a
        new sb3-aux's defaults, must not change a run half way."""
        if self.resume_from is not None:
            self._take_training_lock()  # before anything of the run is read: another process may be training it
            config = Path(self.params_path) / "config.yml"
            if not config.is_file():
                raise ValueError(f"{config} is missing: --resume continues runs that sb3-aux train made (their "
                                 "hyperparameters are kept there); continue this one with AuxA2C.load_checkpoint")
            saved = read_run_yaml(config)
            print(f"Resuming with the hyperparameters the run started with: {Path(self.params_path) / 'config.yml'}")
            self.env_kwargs = dict(saved.get("env_kwargs") or self.env_kwargs)
            return dict(saved), dict(sorted(saved.items()))
        if self.env_kwargs and self.config.endswith((".yml", ".yaml")):
            entry = (yaml.safe_load(Path(self.config).read_text()) or {}).get(self.env_name.gym_id) or {}
            if isinstance(entry.get("env_kwargs"), dict):
                self.env_kwargs = {**entry["env_kwargs"], **self.env_kwargs}
                if self._eval_env_kwargs_args is None:
                    self.eval_env_kwargs = self.env_kwargs
        return super().read_hyperparameters()

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> tuple[dict[str, Any], Any, Any, Any]:
        """rl-zoo3's, then a check of what is left for ``AuxA2C(...)``: a misspelt key (in a file
        or ``--hyperparams``) would otherwise end the run with a TypeError traceback.

        :raises ValueError: naming the unknown keys, the nearest known ones and every accepted key
        """
        if self.algo == ALGO_NAME and RESUME_CHECKPOINT_KEY in hyperparams:
            frames = hyperparams.pop(RESUME_CHECKPOINT_KEY)
            check_count(RESUME_CHECKPOINT_KEY, frames, minimum=0)
            self.resume_checkpoint_frames = frames
        preprocessed = super()._preprocess_hyperparams(hyperparams)
        check_count("n_envs", self.n_envs)  # rl-zoo3 divides by it
        check_count("n_timesteps", self.n_timesteps)
        check_env_kwargs(self.env_name.gym_id, self.env_kwargs)
        check_env_kwargs(self.env_name.gym_id, self.eval_env_kwargs)
        if self.resume_from is not None:
            self.monitor_kwargs = {**self.monitor_kwargs, "override_existing": False}
        if self.algo == ALGO_NAME:
            # rl-zoo3 builds the envs itself (n_envs and env_kwargs never get here; --vec-env picks the class).
            built_by_zoo = {"self", "env", "_init_setup_model", "n_envs", "env_kwargs", "vec_env_cls"}
            accepted = sorted(set(inspect.signature(AuxA2C.__init__).parameters) - built_by_zoo)
            unknown = sorted(set(preprocessed[0]) - set(accepted))
            if unknown:
                nearest = {key: difflib.get_close_matches(key, accepted, n=1) for key in unknown}
                hints = "".join(f" ({key}: did you mean {match[0]}?)" for key, match in nearest.items() if match)
                raise ValueError(f"unknown {ALGO_NAME} hyperparameter(s) {unknown}{hints}; it takes {', '.join(accepted)}, "
                                 "besides rl-zoo3's own (n_timesteps, n_envs, env_kwargs, callback, ...)")
        return preprocessed

    def create_log_folder(self) -> None:
        """rl-zoo3's, then this process takes the run's training lock (a resume checks it first). A sweep
        trains no run there, and its workers may share the folder rl-zoo3 numbered for each: no lock."""
        super().create_log_folder()
        if not self.optimize_hyperparameters:
            self._take_training_lock()

    def _take_training_lock(self) -> None:
        """Hold the run's :data:`TRAINING_LOCK` (once).

        :raises ValueError: another process holds it
        """
        if self._training_lock is not None:
            return
        lock = filelock.FileLock(Path(self.save_path) / TRAINING_LOCK)
        try:
            lock.acquire(timeout=0)
        except filelock.Timeout:
            raise ValueError(f"{self.save_path} is being trained by another process (it holds {TRAINING_LOCK}); "
                             "wait for it to end, or stop it, before resuming the run") from None
        self._training_lock = lock

    def create_callbacks(self) -> None:
        """rl-zoo3's, then (for aux_a2c, unless ``resume_checkpoint_frames`` is 0) a resume checkpoint
        every ``resume_checkpoint_frames`` frames, carrying the other callbacks' states."""
        super().create_callbacks()
        if self.algo == ALGO_NAME and self.resume_checkpoint_frames and not self.optimize_hyperparameters:
            self._resumed_callbacks = list(self.callbacks)
            self.callbacks.append(ResumeCheckpointCallback(self.save_path, self.resume_checkpoint_frames,
                                                           callbacks=self._resumed_callbacks,
                                                           metadata={"argv": self.train_argv, "cwd": os.getcwd(),
                                                                     "torch_threads": th.get_num_threads()}))
        else:
            self._resumed_callbacks = list(self.callbacks)

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: Any) -> Any:
        """rl-zoo3's ``-i``, or with ``resume_from`` the run's checkpoint: the model, its replay, its
        environments' episodes, its callbacks' states and generators, and the frames it has left."""
        if self.resume_from is None:
            return super()._load_pretrained_agent(hyperparams, env)
        print(f"Resuming {self.save_path} from {self.resume_from}")
        options = {key: value for key, value in hyperparams.items() if key not in ("policy", "policy_kwargs")}
        model = AuxA2C.load_checkpoint(self.resume_from, env, callbacks=self._resumed_callbacks, seed=self.seed,
                                       tensorboard_log=self.tensorboard_log, verbose=self.verbose, device=self.device,
                                       **options)
        self.n_timesteps = model._total_timesteps - model.num_timesteps
        return model

    def save_trained_model(self, model: Any) -> None:
        """rl-zoo3's; a run that trained its whole budget then drops its resume checkpoint (its replay
        is a GB), and lets go of its training lock."""
        super().save_trained_model(model)
        if model.num_timesteps >= getattr(model, "_total_timesteps", float("inf")):
            shutil.rmtree(Path(self.save_path) / resume.RESUME_FOLDER, ignore_errors=True)
        if self._training_lock is not None:
            self._training_lock.release()


def register_aux_a2c() -> None:
    """Put ``aux_a2c`` into rl-zoo3's algorithm table and optimizer samplers, and
    :class:`NavExperimentManager` into ``rl_zoo3.train`` (idempotent)."""
    rl_zoo3.ALGOS[ALGO_NAME] = AuxA2C
    HYPERPARAMS_SAMPLER[ALGO_NAME] = sample_aux_a2c_params
    HYPERPARAMS_CONVERTER[ALGO_NAME] = convert_aux_a2c_params
    rl_zoo3.train.ExperimentManager = NavExperimentManager  # train() offers no other way to pass it


register_aux_a2c()
