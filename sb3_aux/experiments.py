"""Experiments as files: the keys of an experiment (``experiments/*.yml``), the runs they stand for,
and their cached evaluations.

An experiment file names its methods, seeds, environments, budget, schedules, hyperparameters and
evaluation (:func:`add_experiment_keys` lists its keys), e.g. ``experiments/table3-recipe.yml``;
``benchmarks/reproduce_paper.py --experiment FILE`` trains and reports it. :func:`setup` turns
one into the :class:`~sb3_aux.runs.Plan` of each environment and the run label of each method,
the same labels on every machine, so that :class:`Report` finds an experiment's runs again in
its archived records (``docs/results/runs/``) without training: the notebooks' report mode
(:func:`notebook_plan`).

Each finished run's model is evaluated on the fixed task list once and its episodes are cached
beside the run (:func:`cached_evaluation`), the reference agents' under
``LOG_ROOT/references/`` (:func:`cached_references`).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple, NoReturn

import pandas as pd
import yaml
from filelock import FileLock
from rl_zoo3.utils import StoreDict

from sb3_aux import runs
from sb3_aux.aux_tasks import LEGACY_PREFIX, resolve_aux_tasks
from sb3_aux.common.files import atomic_path
from sb3_aux.common.torch_layers import TARGET_POOLING
from sb3_aux.envs.augmentation import AugmentationConfig
from sb3_aux.envs.nav_env import MIN_RESOLUTION, check_collision_reward, check_wrong_terminate_reward
from sb3_aux.evaluation import EpisodeResult, NavigationMetrics
from sb3_aux.evaluation_cli import REFERENCE_AGENTS
from sb3_aux.registration import env_keywords

FRAMES = {"VisNav-Real-v0": 1_000_000, "VisNav-House-v0": 1_000_000, "VisNav-Room-v0": 1_000_000}
"""Default frames per run: the least issue 6 asks for on 2 CPU cores (the paper: 1e7 and 8e6)."""
EVALUATION_ENV_KWARGS = {"VisNav-Real-v0": {}, "VisNav-House-v0": {"house_split": "evaluation"},
                         "VisNav-Room-v0": {"house_split": "evaluation"}}
"""Evaluation settings per environment: the houses are evaluated on houses 0-99, never trained on."""
SUCCESS_THRESHOLDS = (0.8,)
"""Training success rates whose first frame is tabulated: the paper's speed claim is about 0.8."""
MAX_LABEL_LENGTH = 255
"""Characters of a run label, a folder name (NAME_MAX on Linux and macOS)."""


def reference_env_kwargs(env_id: str, plan: runs.Plan, trained: Sequence[runs.Run] = ()) -> dict:
    """The environment keywords of the shortest-path and random rows beside ``plan``'s runs: the
    evaluation's, and the task list the ``trained`` runs played (:func:`sb3_aux.runs.played_task_list`).

    :raises ValueError: when the runs played different task lists
    """
    return {**EVALUATION_ENV_KWARGS[env_id], **runs.played_task_list(plan.env_kwargs, trained)}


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


def reference_paths(log_root: Path, env_id: str, name: str) -> dict[str, Path]:
    """Where :func:`cached_references` keeps each reference agent's episodes, by row name."""
    return {title: log_root / "references" / env_id / agent / name for agent, title in REFERENCE_AGENTS.items()}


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
    """The environment keywords of every run (training and evaluation) that an experiment's keys set, and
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


PER_METHOD_KEYS = ("method_seeds", "method_hyperparams")
"""The keys that hold one value per method, kept for the methods the command line picks."""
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
                             "labelled <method>...-distinct. Without it, the zoo file's goals: the default recipe's "
                             "distinct ones where the dataset has any (distinct_goals: auto), the paper's every one")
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
    parser.add_argument("--fine-tune-from", type=Path, metavar="EXPERIMENT",
                        help="each run continues (rl-zoo3 -i) the final model of the finished run of its method and "
                             "seed in the experiment file EXPERIMENT (a path from this file's folder; its one "
                             "environment, log root and budget), which trains from scratch: e.g. Table 2's room runs "
                             "fine-tuned on the dataset for Table 4. With recipe the runs' schedules start again on "
                             "the new environment; frames counts the new frames only, and the policy and its aux "
                             "tasks are the model's. Runs are labelled <method>...-from_<EXPERIMENT's section>")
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


class SourceRuns(NamedTuple):
    """Where the runs are that one method's runs fine-tune (``fine_tune_from``): another experiment's."""

    section: str
    log_root: Path
    label: str
    env_id: str
    frames: int


@dataclasses.dataclass(frozen=True)
class Setup:
    """What an experiment trains and reports: each environment's plan, each method's run label,
    seeds and hyperparameter overrides."""

    plans: dict[str, runs.Plan]
    """By environment: where, how long, the environment keywords and evaluation of every run."""
    labels: dict[str, str]
    """By method: the label of its runs (their folder under the log root), which names the settings."""
    seeds: dict[str, tuple[int, ...]]
    overrides: dict[str, dict]
    """By method: its ``-params`` over its file's, the experiment's ``hyperparams`` and its own."""
    sources: dict[str, SourceRuns] = dataclasses.field(default_factory=dict)
    """By method, with ``fine_tune_from``: the runs that its runs fine-tune."""

    def method_plan(self, env_id: str, method: str) -> runs.Plan:
        """``env_id``'s plan for ``method``'s runs: its seeds, its overrides over the plan's hyperparameters."""
        plan = self.plans[env_id]
        return dataclasses.replace(plan, hyperparams={**plan.hyperparams, **self.overrides[method]},
                                   seeds=self.seeds[method])


def setup(args: argparse.Namespace, refuse: Callable[[str], NoReturn]) -> Setup:
    """The runs of the experiment ``args`` (:func:`parse_arguments`' or :func:`load_experiment`'s),
    its keys checked first: ``refuse`` is called with one message naming the key and the fix for
    a value no run can take, before anything trains."""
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
    chain = [key for key, given in (("curriculum", args.curriculum), ("gated_curriculum", args.gated_curriculum),
                                    ("fine_tune", args.fine_tune)) if given]
    if args.recipe and chain:
        refuse(f"recipe trains the default recipe as one run, whose curriculum is its own: drop {', '.join(chain)} "
               "(or change the recipe's curriculum with hyperparams: {curriculum: ...})")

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
    sources = fine_tune_sources(args, seeds, refuse) if args.fine_tune_from else {}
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
    if sources:
        env_suffix += f"-from_{next(iter(sources.values())).section}"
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
                               paper=not args.recipe)  # the log's sections: the paper's files, the keys above over them
             for env_id in args.envs}
    return Setup(plans, labels, seeds, overrides, sources)


def fine_tune_sources(args: argparse.Namespace, seeds: Mapping[str, Sequence[int]],
                      refuse: Callable[[str], NoReturn]) -> dict[str, SourceRuns]:
    """By method, where the runs are that ``args.fine_tune_from``'s experiment trains of it: the
    runs of ``args``' methods fine-tune those of the same seeds. ``refuse`` is called, naming the
    key, for a file that is no experiment, one of several environments or of fine-tunes itself, and
    one without a method or seed of ``args``'."""
    path = args.experiment.parent / args.fine_tune_from  # as the file says it, from any working directory
    if args.fine_tune:
        refuse("fine_tune and fine_tune_from name two sources of the models to fine-tune: give one")

    def refuse_source(message: str) -> NoReturn:
        refuse(f"fine_tune_from {path}: {message}")

    try:
        source = load_experiment(path)
    except ValueError as error:
        refuse_source(str(error))
    if source.fine_tune or source.fine_tune_from:
        refuse_source("its runs fine-tune others' themselves; fine-tune from an experiment that trains from scratch")
    if len(source.envs) != 1:
        refuse_source(f"it trains on {source.envs}; fine-tune from an experiment of one environment")
    source_setup = setup(source, refuse_source)
    absent = [method for method in args.methods if method not in source_setup.labels]
    if absent:
        refuse_source(f"it trains no {absent} (its methods: {list(source_setup.labels)})")
    for method in args.methods:
        unseeded = sorted(set(seeds[method]) - set(source_setup.seeds[method]))
        if unseeded:
            refuse_source(f"it trains {method} with seeds {list(source_setup.seeds[method])}, not {unseeded}")
    env_id = source.envs[0]
    frames = source_setup.plans[env_id].frames
    return {method: SourceRuns(source.section, source.log_root, source_setup.labels[method], env_id, frames)
            for method in args.methods}


def load_experiment(path: Path, log_root: Path | None = None) -> argparse.Namespace:
    """The experiment of the file ``path``, its runs under ``log_root`` (default: the file's
    ``log_root``), to report them (``report_only``); as :func:`parse_arguments` reads it.

    :raises ValueError: naming the file and the key, for a file that is no experiment
    """
    parser = ExperimentKeysParser(path)
    try:
        args = parser.parse_args(experiment_arguments(parser))
    except SystemExit:  # argparse printed the message; a notebook's traceback should hold it too
        raise ValueError(f"{path} is no experiment file that reproduce_paper.py reads (its error is printed above)") \
            from None
    args.experiment, args.report_only = path, True
    if log_root is not None:
        args.log_root = log_root
    return args


class Report:
    """The finished runs of an experiment and their cached evaluations, read without training or
    evaluating: the notebooks' report mode, on the records that ``reproduce_paper.py --archive``
    keeps (``docs/results/runs/``). It answers what a notebook asks a :class:`~sb3_aux.runs.Plan`
    (``train_or_load``, ``evaluate``, ``references``, ``seeds``, ``window``), by the experiment's
    own settings: each method's run label, seeds and budget, its evaluation's episodes."""

    def __init__(self, experiment: Path, records: Path) -> None:
        self.experiment = load_experiment(Path(experiment), Path(records))

        def refuse(message: str) -> NoReturn:
            raise ValueError(f"{experiment}: {message}")

        self.setup = setup(self.experiment, refuse)
        self.window = self.experiment.threshold_window or runs.Plan.window
        self.late_frames = self.experiment.late_frames

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(self.experiment.seeds)

    def __repr__(self) -> str:
        return f"Report({self.experiment.experiment}, records {self.experiment.log_root})"

    def train_or_load(self, label: str, env_id: str, method: str | None = None,
                      pretrained: Sequence[runs.Run] = ()) -> list[runs.Run]:
        """The finished runs of the experiment's method ``label``, one per seed of its experiment.
        A plan's other arguments have no place here: a run's label is its method's, and an
        experiment's fine-tunes are its own runs (its ``fine_tune`` key), found as these are.

        :raises ValueError: for a method or environment the experiment does not have, another
            ``method`` or a ``pretrained`` run, or a seed the records lack, naming what they hold
        """
        if label not in self.setup.labels or env_id not in self.setup.plans or (method or label) != label or pretrained:
            raise ValueError(f"{self.experiment.experiment} trains {sorted(self.setup.labels)} on "
                             f"{sorted(self.setup.plans)}, each from scratch or as its fine_tune key says, not "
                             f"{label} on {env_id}{f' as {method}' if method and method != label else ''}"
                             f"{' from the given pretrained runs' if pretrained else ''}")
        plan, run_label = self.setup.plans[env_id], self.setup.labels[label]
        found = {run.seed: run for run in runs.find_runs(plan.log_root, run_label, env_id)
                 if run.frames == plan.frames and run.finished}
        missing = [seed for seed in self.setup.seeds[label] if seed not in found]
        if missing:
            raise ValueError(f"{plan.log_root / run_label} holds no finished {env_id} run of "
                             f"{plan.frames:,} frames with seed {', '.join(map(str, missing))}")
        return [found[seed] for seed in self.setup.seeds[label]]

    def evaluate(self, method_runs: Sequence[runs.Run]) -> list[NavigationMetrics]:
        """The cached evaluation of each run's final model, as ``reproduce_paper.py`` made it.

        :raises FileNotFoundError: naming the evaluation a run's records lack
        """
        plan = self.setup.plans[method_runs[0].env_id] if method_runs else None
        return [read_stored(evaluation_path(run, plan.eval_episodes, plan.eval_seed,
                                            EVALUATION_ENV_KWARGS[run.env_id], plan.eval_envs))
                for run in method_runs]

    def references(self, env_id: str) -> dict[str, NavigationMetrics]:
        """The shortest-path and random agents' cached episodes on the experiment's task list."""
        plan = self.setup.plans[env_id]
        trained = [run for label in self.setup.labels.values() for run in runs.find_runs(plan.log_root, label, env_id)
                   if run.frames == plan.frames and run.finished]
        name = evaluation_name(plan.eval_episodes, plan.eval_seed, reference_env_kwargs(env_id, plan, trained),
                               plan.eval_envs)
        return {title: read_stored(path) for title, path in reference_paths(plan.log_root, env_id, name).items()}


def read_stored(path: Path) -> NavigationMetrics:
    """The episodes cached at ``path`` (or its gzip-compressed copy).

    :raises FileNotFoundError: naming ``path``, when neither is there
    """
    stored = runs.stored_table(path)
    if stored is None:
        raise FileNotFoundError(f"no cached episodes at {path} (nor {path.name}.gz): evaluate the run with "
                                "reproduce_paper.py first")
    return read_episodes(stored)


NOTEBOOK_MODE_VARIABLE = "SB3_AUX_NOTEBOOK"
"""The notebooks' mode: ``report`` (the default: the archived runs of the log, no training),
``quick`` (:data:`~sb3_aux.runs.QUICK_PLAN`, minutes on a CPU) or ``full``
(:data:`~sb3_aux.runs.FULL_PLAN`, the paper's budgets)."""


def notebook_plan(experiment: Path | str | None, records: Path | str | None) -> Report | runs.Plan:
    """What a notebook reads or trains, by :data:`NOTEBOOK_MODE_VARIABLE`: the :class:`Report` of
    ``experiment``'s runs archived under ``records`` (None: the notebook has none yet), or the
    quick or full plan.

    :raises ValueError: for a mode that is none of the three, or report mode without records
    """
    mode = os.environ.get(NOTEBOOK_MODE_VARIABLE, "report")
    plans = {"quick": runs.QUICK_PLAN, "full": runs.FULL_PLAN}
    if mode not in {"report", *plans}:
        raise ValueError(f"{NOTEBOOK_MODE_VARIABLE}={mode!r}: the notebooks' modes are report, quick and full")
    if mode != "report":
        return plans[mode]
    if experiment is None or records is None:
        raise ValueError(f"this notebook has no archived runs to report yet: set {NOTEBOOK_MODE_VARIABLE}=quick "
                         "(minutes on a CPU) or full (the paper's budgets) to train them")
    return Report(Path(experiment), Path(records))
