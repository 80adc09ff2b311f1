"""AuxA2C: synchronous A2C (PAAC) with a recurrent NavPolicy, sequence replay and auxiliary tasks."""

from __future__ import annotations

import inspect
import io
import json
import math
import numbers
import pathlib
import warnings
import zipfile
from collections.abc import Iterable, Sequence
from typing import Any, ClassVar, NamedTuple, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.buffers import RecurrentDictRolloutBuffer
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3 import A2C
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import TensorBoardOutputFormat, configure
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import load_from_pkl, save_to_pkl
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance, update_learning_rate
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from sb3_aux.aux_a2c.policies import NavPolicy
from sb3_aux.aux_tasks.base import (
    AuxBatch,
    AuxTaskContext,
    DataSource,
    build_aux_tasks,
    resolve_aux_tasks,
)
from sb3_aux.aux_weighting import build_aux_weighting, resolve_aux_weighting
from sb3_aux.common.checks import check_count, check_number
from sb3_aux.common import resume
from sb3_aux.common.callbacks import (
    AugmentationScheduleCallback,
    CurriculumCallback,
    SuccessGatedCurriculumCallback,
)
from sb3_aux.common.files import atomic_path, atomic_write_text
from sb3_aux.common.replay import ReplaySequences, SequenceReplayBuffer
from sb3_aux.registration import check_env_kwargs

SelfAuxA2C = TypeVar("SelfAuxA2C", bound="AuxA2C")

DEFAULT_N_ENVS = 16
"""Environments built for an environment id (Table 1)."""
DEFAULT_CURRICULUM: dict[str, Any] = {"start": 0.1, "step": 0.1, "threshold": 0.7, "window": 500, "hold_until": 0.2,
                                      "full_difficulty_by": 0.4}
"""The default recipe's curriculum (docs/AUX_A2C.md): tau held at 0.1 for the first fifth of the frames,
so that the learner masters the easiest tasks before any rise (on the dataset's distinct goals the
gate then opened level after level, LOG section 75; without a hold the deadline's ramp drove tau), then
up 0.1 each time 500 training episodes at the current tau succeed at 0.7 or more (sections 45-49),
and no later than a ramp that reaches full difficulty at two fifths of the frames (on small grids the
gate alone held tau below 1 for 90% of a run, docs/AUX_A2C.md)."""
AFTER_CURRICULUM = "curriculum"
"""``augmentation_start`` for images augmented once the curriculum's gate opens at full difficulty."""
DEFAULT_AUGMENTATION_START = (AFTER_CURRICULUM, 0.5)
"""The default recipe shows the images as stored until the learner masters full difficulty on them,
augmented ones after (LOG 43-46 and 50-54), and from half the frames at the latest, so that the
learner has half the run on the images it is evaluated on (section 75); a task whose training
success stays below the gate's 0.7 at full difficulty would otherwise never see them."""
DEFAULT_LEARNING_RATE = 1.4e-3
"""The default recipe's initial learning rate, twice Table 1's 7e-4: with 7e-4 the small grid of
docs/AUX_A2C.md was still learning at 200k frames (0.66-0.77 on three seeds with AVX-512 kernels),
with 1.4e-3 every seed passed 0.8 by 200k on both kernel sets under the schedules before session 60,
and three trajectories of five under today's. On the bundled dataset 7e-4 trains better (LOG
sections 75-76)."""
DEFAULT_LEARNING_RATE_DROPS = ((0.6, 0.5),)
"""The default recipe halves the learning rate for the last two fifths of the frames (LOG 53-54, 61:
the last 1M of 4M; section 75: the last 2M of 5M, after which the success rate rose most)."""
SCHEDULE_OPTIONS = ("curriculum", "augmentation_start", "learning_rate_drops")
"""The default recipe's schedules: a model saved before they existed trained without them."""

PAPER_TRAINING_FRAMES: dict[str, int] = {"VisNav-Real-v0": 10_000_000, "VisNav-House-v0": 8_000_000,
                                         "VisNav-Room-v0": 8_000_000}
"""The paper's training budget per environment id (``learn()`` without an argument)."""


def _with_default_suffix(path: str | pathlib.Path, suffix: str) -> pathlib.Path:
    """``path``, with ``suffix`` added when it has none (what SB3's writers do)."""
    path = pathlib.Path(path)
    return path if path.suffix else path.with_name(path.name + suffix)


def _flattened(callback: MaybeCallback) -> list[BaseCallback]:
    """The callbacks in ``callback`` (a callback, a list of them, or None), CallbackLists opened."""
    if callback is None:
        return []
    if isinstance(callback, CallbackList):
        return [inner for c in callback.callbacks for inner in _flattened(c)]
    if isinstance(callback, BaseCallback):
        return [callback]
    if not isinstance(callback, (list, tuple)):
        raise TypeError(f"callback must be a BaseCallback, a list of them, a function (locals, globals) -> bool "
                        f"or None, got {callback!r}")
    return [inner for c in callback for inner in _flattened(c)]


def _saved_attribute_names(path: str | pathlib.Path | io.BufferedIOBase) -> set[str]:
    """The learner attributes a saved zip holds (the keys of its ``data`` JSON), the zip left unread."""
    if isinstance(path, io.BufferedIOBase):
        position = path.tell()
        try:
            with zipfile.ZipFile(path) as archive:
                return set(json.loads(archive.read("data")))
        finally:
            path.seek(position)
    with _model_archive(path) as archive:
        return set(json.loads(archive.read("data")))


def _model_archive(path: str | pathlib.Path) -> zipfile.ZipFile:
    """The saved model at ``path`` (``.zip`` added without a suffix, as SB3 does), opened.

    :raises FileNotFoundError: there is no such file
    :raises ValueError: it is no model zip (not a zip, or a zip without SB3's ``data``)
    """
    file = _with_default_suffix(path, ".zip")
    if not file.is_file():
        raise FileNotFoundError(f"no model file {file}: give the .zip that AuxA2C.save or sb3-aux train wrote "
                                "(rl-zoo3 saves logs/aux_a2c/<env>_<id>/<env>.zip)")
    if not zipfile.is_zipfile(file):
        raise ValueError(f"{file} is no model zip (not a zip file): give the .zip that AuxA2C.save or sb3-aux train wrote")
    archive = zipfile.ZipFile(file)
    if "data" not in archive.namelist():
        archive.close()
        raise ValueError(f"{file} is a zip but no saved SB3 model (it has no 'data' entry): give the .zip that "
                         "AuxA2C.save or sb3-aux train wrote")
    return archive


def paper_training_frames(env: VecEnv) -> int:
    """The paper's budget for ``env``, looked up by its gymnasium id.

    :raises ValueError: when the environment has no id with a known budget
    """
    spec = env.get_attr("spec", indices=[0])[0]
    env_id = None if spec is None else spec.id
    if env_id not in PAPER_TRAINING_FRAMES:
        raise ValueError(
            f"no paper training budget for environment id {env_id!r} (known: {', '.join(PAPER_TRAINING_FRAMES)}); "
            "pass total_timesteps to learn()"
        )
    return PAPER_TRAINING_FRAMES[env_id]


class SequenceData(NamedTuple):
    """n_seq sequences of seq_len rows as tensors, before the trunk pass (fields as in :class:`AuxBatch`)."""

    observations: dict[str, th.Tensor]
    """raw observations, each (n_seq * seq_len, ...)."""
    actions: th.Tensor
    """(n_seq * seq_len,) int64."""
    rewards: th.Tensor | None
    """(n_seq * seq_len,) credited rewards; None for the rollout."""
    env_rewards: th.Tensor | None
    """(n_seq * seq_len,) rewards the environment paid; None for the rollout."""
    episode_starts: th.Tensor
    """(n_seq * seq_len,) 1 where a row's observation began an episode."""
    initial_states: tuple[th.Tensor, th.Tensor]
    """(n_layers, n_seq, hidden) LSTM hidden and cell states before each sequence."""
    trunk_starts: th.Tensor
    """(n_seq * seq_len,) 1 where the trunk resets the LSTM state before the row."""
    n_seq: int
    seq_len: int


class UpdateData(NamedTuple):
    """What one update reads: the rollout, its (n_envs * n_steps,) advantages and returns in the
    rollout's row order, and each aux task's batch by task name (tasks sharing a batch share the
    object, and its trunk pass)."""

    rollout: SequenceData
    advantages: th.Tensor
    returns: th.Tensor
    task_data: dict[str, SequenceData]


REPLAY_BATCHING = ("shared", "per_task")
"""How replay tasks that do not sample for themselves get their sequences: one batch (one trunk
pass) for all of them, or a batch each (A2C-VN)."""


class EnvStepRecorder(VecEnvWrapper):
    """Keeps the rewards the environments return during one rollout, before sb3-contrib adds its
    time-limit bootstrap to them in place, and stops the rollout at the first reward or float
    observation that is not finite (NaN, inf), naming it: past that step it would reach the policy,
    the returns and the replay, and turn every weight into NaN within one update.

    :param venv: the environments a rollout steps
    :param n_steps: steps of the rollout
    :param first_frame: ``num_timesteps`` at the rollout's start (for the error message)
    """

    def __init__(self, venv: VecEnv, n_steps: int, first_frame: int = 0):
        super().__init__(venv)
        self.rewards = np.zeros((n_steps, venv.num_envs), dtype=np.float32)
        self._step = 0
        self._first_frame = first_frame

    def reset(self) -> VecEnvObs:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        observations, rewards, dones, infos = self.venv.step_wait()
        self.check_finite(observations, rewards)
        self.rewards[self._step] = rewards
        self._step += 1
        return observations, rewards, dones, infos

    def check_finite(self, observations: VecEnvObs, rewards: np.ndarray) -> None:
        """Raise at the first non-finite reward (n_envs,) or float observation (n_envs, ...) of this step.

        :raises ValueError: naming the environment, the value, the step and the frame
        """
        values = {"reward": np.asarray(rewards, dtype=np.float64)}
        if isinstance(observations, dict):
            values.update({f"observation {key!r}": np.asarray(array) for key, array in observations.items()
                           if np.issubdtype(np.asarray(array).dtype, np.floating)})
        for what, array in values.items():
            rows = array.reshape(self.num_envs, -1)
            finite = np.isfinite(rows)
            if not finite.all():
                env = int(np.flatnonzero(~finite.all(axis=1))[0])
                raise ValueError(
                    f"environment {env} returned a non-finite {what} ({rows[env][~finite[env]][0]}) at rollout step {self._step} "
                    f"(frame {self._first_frame + self._step * self.num_envs:,}): rewards and observations must be "
                    "finite. Check the environment and its wrappers (a reward-shaping wrapper, a dataset with NaN "
                    "depths). Training stopped before the value reached the policy, the replay or the weights."
                )


def _check_learner_numbers(gamma: float, ent_coef: float, vf_coef: float, max_grad_norm: float, rms_prop_eps: float,
                           learning_rate: float | Schedule) -> None:
    """Refuse A2C's numbers that make every update NaN, or no update at all, before anything is built.

    :raises ValueError: naming the option, the value and the range it needs
    """
    check_number("gamma", gamma, 0, 1)
    check_number("ent_coef", ent_coef, 0)
    check_number("vf_coef", vf_coef, 0)
    # A zero learning rate or clip leaves the weights as they are; a zero eps divides by zero at the first step.
    positive = {"max_grad_norm": max_grad_norm, "rms_prop_eps": rms_prop_eps,
                **({} if callable(learning_rate) else {"learning_rate": learning_rate})}
    for name, value in positive.items():
        check_number(name, value, 0)
        if value == 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")


def _check_setup(policy: str | type[NavPolicy], policy_kwargs: dict[str, Any] | None, stats_window_size: int,
                 verbose: int, seed: int | None, device: th.device | str) -> None:
    """Refuse SB3's own options where SB3 fails later without naming them (an unknown policy name,
    ``verbose="loud"``, a negative seed, ``device="tpu"``) or keeps no statistics (a window of 0).

    :raises ValueError: naming the option, the value and what to give instead
    """
    if isinstance(policy, str) and policy not in AuxA2C.policy_aliases:
        raise ValueError(f"AuxA2C trains {sorted(AuxA2C.policy_aliases)} (its image + goal recurrent policy), or a "
                         f"subclass of it given as a class; got policy={policy!r}")
    if isinstance(policy, type) and not issubclass(policy, NavPolicy):
        raise ValueError(f"policy={policy.__name__} is no NavPolicy: AuxA2C's tasks read NavPolicy's features, so "
                         "it trains 'NavPolicy' or a subclass of it (a model another algorithm saved loads with that "
                         "algorithm's load)")
    check_count("stats_window_size", stats_window_size)
    if policy_kwargs is not None and not isinstance(policy_kwargs, dict):
        raise ValueError(f"policy_kwargs must be a dict of NavPolicy options (e.g. {{'lstm_hidden_size': 256}}) or "
                         f"None, got {policy_kwargs!r}")
    if isinstance(verbose, bool) or verbose not in (0, 1, 2):
        raise ValueError(f"verbose must be 0 (silent), 1 (info) or 2 (debug), got {verbose!r}")
    if seed is not None:
        check_count("seed", seed, minimum=0)
    if isinstance(device, str) and device != "auto":
        try:
            requested = th.device(device)
        except RuntimeError as error:
            raise ValueError(f"device={device!r} is no torch device: give 'auto', 'cpu' or 'cuda' ({error})") from None
        if requested.type == "cuda" and not th.cuda.is_available():
            warnings.warn(f"device={device!r} asks for CUDA, which this machine lacks: training on the CPU (SB3's "
                          "fallback); give device='auto' to use CUDA where there is one, quietly", stacklevel=3)


def _task_weights(aux_task_config: dict[str, dict[str, Any]]) -> dict[str, float]:
    """Each task's configured weight, in the config's order."""
    return {name: options["weight"] for name, options in aux_task_config.items()}


def _checked_learning_rate_drops(drops: Sequence[Sequence[float]] | None) -> list[list[float]] | None:
    """``learning_rate_drops`` as ``[[progress, factor], ...]`` (as JSON keeps them in a saved model), or None.

    :raises ValueError: an entry is no (progress in [0, 1], factor > 0) pair of finite numbers
    """
    if drops is None:
        return None
    example = "e.g. [[0.6, 0.5]] halves the learning rate for the last 40% of the frames"
    if isinstance(drops, (str, bytes)) or not isinstance(drops, Sequence):
        raise ValueError(f"learning_rate_drops must be a list of [progress, factor] pairs ({example}), got {drops!r}")
    checked = []
    for entry in drops:
        if isinstance(entry, (str, bytes)) or not isinstance(entry, Sequence) or len(entry) != 2:
            raise ValueError(f"learning_rate_drops: each entry is a [progress, factor] pair ({example}), got {entry!r}")
        progress, factor = entry
        check_number("learning_rate_drops progress (a fraction of the frames to train)", progress, 0, 1)
        check_number("learning_rate_drops factor", factor, 0)
        if factor == 0:  # every later update would change nothing
            raise ValueError(f"learning_rate_drops: a factor must be > 0, got {factor!r} ({example})")
        checked.append([float(progress), float(factor)])
    return checked


AugmentationStart = float | str | tuple | list | None
"""``augmentation_start``: ``"curriculum"``, a fraction of the frames, both (the first of them), or None."""


def _augmentation_triggers(start: AugmentationStart) -> tuple[bool, float | None]:
    """Whether ``augmentation_start`` waits for the curriculum's gate, and the fraction of the frames
    from which it augments at the latest (None: no such fraction)."""
    if start is None:
        return False, None
    triggers = list(start) if isinstance(start, (list, tuple)) else [start]
    fractions = [trigger for trigger in triggers if trigger != AFTER_CURRICULUM]
    return AFTER_CURRICULUM in triggers, (fractions[0] if fractions else None)


def _checked_augmentation_start(start: AugmentationStart, curriculum: dict[str, Any] | None) -> AugmentationStart:
    """``augmentation_start``: :data:`AFTER_CURRICULUM`, a fraction of the frames to train, the pair of
    them (whichever comes first; returned as a list), or None.

    :raises ValueError: it is none of these, or waits for the curriculum without one
    """
    if start is None:
        return None
    if isinstance(start, (list, tuple)):
        if len(start) != 2 or list(start).count(AFTER_CURRICULUM) != 1:
            raise ValueError(f"augmentation_start as a list is [{AFTER_CURRICULUM!r}, fraction] (augmented from "
                             f"whichever comes first: the gate at full difficulty, or that fraction of the frames), "
                             f"got {start!r}")
        start = list(start)
    waits, fraction = _augmentation_triggers(start)
    if waits and curriculum is None:
        raise ValueError(f"augmentation_start={start!r} waits for the curriculum, and curriculum is None: "
                         "give a fraction of the frames (e.g. 0.5) or None (the environments' own augment)")
    if fraction is not None:
        check_number(f"augmentation_start ({AFTER_CURRICULUM!r}, a fraction of the frames to train, or the two in "
                     "a list)", fraction, 0, 1)
    return start


def _checked_curriculum(curriculum: dict[str, Any] | None) -> dict[str, Any] | None:
    """``curriculum`` as a plain dict of :class:`SuccessGatedCurriculumCallback` options, or None.

    :raises ValueError: it is no dict, names an option the gate lacks, or gives a value it refuses
    """
    if curriculum is None:
        return None
    if not isinstance(curriculum, dict):
        raise ValueError(f"curriculum must be a dict of SuccessGatedCurriculumCallback options (e.g. {DEFAULT_CURRICULUM}) "
                         f"or None for no curriculum, got {curriculum!r}")
    # augment_last and augment_by are augmentation_start's to set.
    options = (set(inspect.signature(SuccessGatedCurriculumCallback.__init__).parameters)
               - {"self", "verbose", "augment_last", "augment_by"})
    unknown = sorted(set(curriculum) - options)
    if unknown:
        raise ValueError(f"curriculum: unknown option(s) {unknown}; SuccessGatedCurriculumCallback takes {sorted(options)}")
    SuccessGatedCurriculumCallback(**curriculum)  # its own checks, before any training
    return dict(curriculum)


def _check_options(
    n_steps: int,
    learning_rate_decay_frames: float | None,
    replay_buffer_size: int,
    replay_batch_size: int,
    replay_sequence_length: int,
    replay_depth_pooling: int,
    learning_starts: int,
    replay_batching: str,
    gradient_share_interval: int | None,
) -> None:
    """Refuse option values that would fail deep inside training, or train something else
    without a word (a negative decay frame count raises the learning rate; a replay sequence
    longer than the replay is never sampled, so the replay tasks never train).

    :raises ValueError: naming the option, the value and what to give instead
    """
    counts = {"n_steps": n_steps, "replay_buffer_size": replay_buffer_size, "replay_batch_size": replay_batch_size,
              "replay_depth_pooling": replay_depth_pooling}
    for name, value in counts.items():
        check_count(name, value)
    # Pixel control and dynamics learn from a change between two steps of one episode.
    check_count("replay_sequence_length", replay_sequence_length, minimum=2)
    if replay_sequence_length >= replay_buffer_size:
        raise ValueError(
            f"replay_sequence_length={replay_sequence_length} needs {replay_sequence_length + 1} rows per replay "
            f"sequence, more than the replay_buffer_size={replay_buffer_size} rows kept per environment; give a "
            f"replay_buffer_size > {replay_sequence_length} or a shorter replay_sequence_length"
        )
    if learning_rate_decay_frames is not None and (isinstance(learning_rate_decay_frames, bool) or not isinstance(
            learning_rate_decay_frames, numbers.Real) or not 0 < learning_rate_decay_frames < math.inf):
        raise ValueError(
            f"learning_rate_decay_frames must be > 0 frames, or None for no decay, got {learning_rate_decay_frames!r}"
        )
    check_number("learning_starts", learning_starts, 0)
    if replay_batching not in REPLAY_BATCHING:
        raise ValueError(f"replay_batching must be one of {', '.join(map(repr, REPLAY_BATCHING))} (one replay batch "
                         f"for all replay tasks, or one each), got {replay_batching!r}")
    if gradient_share_interval is not None:
        check_count("gradient_share_interval", gradient_share_interval)


def _plain_policy_kwargs(path: str | pathlib.Path, data: dict[str, Any]) -> dict[str, Any]:
    """The policy options of a saved model's ``data`` that are plain values: SB3 pickles the whole dict,
    and writes each JSON-able entry beside the pickle (the others as their ``str``). The optimizer's
    are dropped (no update follows); any other option that is no plain value is refused.

    :raises ValueError: naming the option only unpickling can restore
    """
    saved = data.get("policy_kwargs") or {}
    if ":serialized:" not in saved:
        return dict(saved)
    options = {key: value for key, value in saved.items()
               if key not in (":type:", ":serialized:", "optimizer_class", "optimizer_kwargs")}
    opaque = {key: value for key, value in options.items() if isinstance(value, str) and value.startswith("<")}
    if opaque:
        raise ValueError(f"{path}: policy_kwargs {opaque} are objects only unpickling restores; load a file you trust "
                         "with AuxA2C.load")
    return options


class AuxA2C(A2C):
    """A2C on sequences with one shared LSTM, trained jointly with auxiliary tasks.

    Every update is one gradient step on ``policy loss + vf_coef * value loss + ent_coef *
    entropy loss + sum_i weight_i * aux_loss_i`` over the whole ``n_envs x n_steps`` rollout
    (one sequence per environment) plus, for replay tasks, one shared batch of replay
    sequences (one trunk pass) and any batch a task samples itself. Defaults are the paper's
    ("ours", Table 1), with the default recipe (twice Table 1's learning rate, and schedules: curriculum,
    augmentation, learning-rate drop; docs/AUX_A2C.md) on top; ``learning_rate=7e-4, curriculum=None,
    augmentation_start=None, learning_rate_drops=None`` (with the paper's curriculum as a callback) is
    the paper's configuration.

    :param policy: ``"NavPolicy"`` or a NavPolicy subclass
    :param env: an environment, or a registered id: then ``n_envs`` copies are built with
        SB3's ``make_vec_env`` (``env_kwargs``, ``vec_env_cls``, ``seed`` passed on)
    :param learning_rate: initial learning rate, or an SB3 schedule of the progress remaining (the
        default recipe's 1.4e-3; Table 1's is 7e-4)
    :param learning_rate_decay_frames: the learning rate is further multiplied by
        ``1 - frames / learning_rate_decay_frames`` (Table 1: toward 0 over 4e7 frames, whatever
        the length of the run); None disables it
    :param learning_rate_drops: ``[[progress, factor], ...]``: once that fraction of the ``learn``
        call's frames is trained, the learning rate is further multiplied by ``factor`` (the default
        ``[[0.6, 0.5]]``: half for the last two fifths); None: no drops
    :param curriculum: options of the :class:`~sb3_aux.common.callbacks.SuccessGatedCurriculumCallback`
        that every ``learn`` call runs (the default: tau 0.1 for the first fifth of the frames, then
        up 0.1 whenever 500 training episodes at the current tau succeed at 0.7, and at full
        difficulty by two fifths of the frames at the latest); applied to environments with
        ``set_complexity`` (the sb3-aux envs), others are left at their own difficulty. None: no
        curriculum (e.g. to give a ``CurriculumCallback`` of your own, as the paper's configuration does)
    :param augmentation_start: when the environments start to show augmented images, the images as
        stored before: ``"curriculum"`` once the curriculum's gate opens at full difficulty (its last
        level), a fraction of the ``learn`` call's frames (an
        :class:`~sb3_aux.common.callbacks.AugmentationScheduleCallback`), or both,
        ``["curriculum", fraction]``: whichever comes first (the default ``("curriculum", 0.5)``).
        Applied to environments with
        ``set_augment`` (``VisNav-Real-v0``), others are left as they are. None: the environments'
        own ``augment`` throughout
    :param n_steps: rollout length per environment
    :param gamma: discount
    :param ent_coef: entropy weight
    :param vf_coef: value-loss weight
    :param max_grad_norm: gradient-norm clip (over the policy and every aux head together)
    :param rms_prop_eps: RMSprop epsilon (alpha is 0.99)
    :param aux_tasks: a preset name (``paac``, ``unreal``, ``a2c_vn``, ``ours``, ``ours_no_att``,
        ``ours_no_att_dyn``) or ``{task_name: {"weight": w, **options}}``
    :param aux_weights: ``{task_name: w}`` replacing some weights of ``aux_tasks``, e.g. a preset
        with one weight changed: ``aux_tasks="ours", aux_weights={"depth_prediction": 0.2}``
    :param aux_options: ``{task_name: {option: value}}`` replacing some options of ``aux_tasks``, e.g.
        ``{"attention_reconstruction": {"reduction": "sum"}}``
    :param aux_weighting: how the tasks' losses are weighted (:mod:`sb3_aux.aux_weighting`): ``"fixed"``
        (their configured weights, the paper's), ``"gradient_cosine"``, ``"uncertainty"``, or
        ``{name: {option: value}}``; the effective weights are logged as ``aux_weight/<task>``
    :param replay_buffer_size: replay rows kept per environment
    :param replay_batch_size: replay sequences per batch (the shared batch, each own-sampled batch)
    :param replay_batching: ``"shared"``: the replay tasks without their own sampling share one
        batch and its trunk pass; ``"per_task"``: each draws its own (A2C-VN; more trunk passes)
    :param replay_sequence_length: steps L >= 2 of a shared replay sequence (it holds L + 1 rows)
    :param replay_depth_pooling: average-pooling factor of the depth kept in the replay
    :param learning_starts: frames collected before the first update (SB3's name for it): the
        initial policy fills the replay first (the replay warm-up). A2C-VN waits for a full replay,
        2000 x 16 = 32,000 frames; 0 (the default) updates from the first rollout
    :param gradient_share_interval: every this many updates, log the gradient norm each weighted
        loss puts on the shared first conv (the one layer every task reaches) as ``grad_norm/<loss>``,
        and each auxiliary task's as a share of the actor-critic loss's, ``grad_share/<task>``
        (one extra backward pass per loss); None: not measured
    :param n_envs: environments built for a string ``env`` (16 when None, the paper's)
    :param env_kwargs: keyword arguments of the environment, for a string ``env``
    :param vec_env_cls: VecEnv class for a string ``env`` (DummyVecEnv when None)
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"NavPolicy": NavPolicy}
    policy: NavPolicy
    rollout_buffer: RecurrentDictRolloutBuffer

    def __init__(
        self,
        policy: str | type[NavPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = DEFAULT_LEARNING_RATE,
        learning_rate_decay_frames: float | None = 4e7,
        learning_rate_drops: Sequence[Sequence[float]] | None = DEFAULT_LEARNING_RATE_DROPS,
        curriculum: dict[str, Any] | None = DEFAULT_CURRICULUM,
        augmentation_start: AugmentationStart = DEFAULT_AUGMENTATION_START,
        n_steps: int = 20,
        gamma: float = 0.99,
        ent_coef: float = 0.001,
        vf_coef: float = 0.5,
        max_grad_norm: float = 0.5,
        rms_prop_eps: float = 1e-5,
        aux_tasks: str | dict[str, dict[str, Any]] | None = "ours",
        aux_weights: dict[str, float] | None = None,
        aux_weighting: str | dict[str, Any] | None = "fixed",
        aux_options: dict[str, dict[str, Any]] | None = None,
        replay_buffer_size: int = 2000,
        replay_batch_size: int = 8,
        replay_batching: str = "shared",
        replay_sequence_length: int = 20,
        replay_depth_pooling: int = 4,
        learning_starts: int = 0,
        gradient_share_interval: int | None = None,
        n_envs: int | None = None,
        env_kwargs: dict[str, Any] | None = None,
        vec_env_cls: type[VecEnv] | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        _check_setup(policy, policy_kwargs, stats_window_size, verbose, seed, device)
        _check_learner_numbers(gamma, ent_coef, vf_coef, max_grad_norm, rms_prop_eps, learning_rate)
        _check_options(n_steps, learning_rate_decay_frames, replay_buffer_size, replay_batch_size,
                       replay_sequence_length, replay_depth_pooling, learning_starts, replay_batching,
                       gradient_share_interval)
        drops = _checked_learning_rate_drops(learning_rate_drops)
        curriculum = _checked_curriculum(curriculum)
        augmentation_start = _checked_augmentation_start(augmentation_start, curriculum)
        aux_task_config = resolve_aux_tasks(aux_tasks, aux_weights, aux_options)
        aux_weighting_config = resolve_aux_weighting(aux_weighting)
        build_aux_weighting(aux_weighting_config, _task_weights(aux_task_config))  # its own checks, before the env
        if isinstance(env, str):
            n_envs = DEFAULT_N_ENVS if n_envs is None else n_envs
            check_count("n_envs", n_envs)
            check_env_kwargs(env, env_kwargs)
            env = make_vec_env(env, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, vec_env_cls=vec_env_cls)
        else:
            unused = [name for name, value in (("n_envs", n_envs), ("env_kwargs", env_kwargs), ("vec_env_cls", vec_env_cls))
                      if value is not None]
            if unused:
                raise ValueError(
                    f"{', '.join(unused)} only apply when env is an environment id that AuxA2C builds; with an "
                    "environment given, build it with them (e.g. stable_baselines3.common.env_util.make_vec_env)"
                )
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            gamma=gamma,
            gae_lambda=1.0,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            rms_prop_eps=rms_prop_eps,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            # A copy: A2C writes its RMSprop settings into the dict it is given.
            policy_kwargs=None if policy_kwargs is None else dict(policy_kwargs),
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.learning_rate_decay_frames = learning_rate_decay_frames
        self.learning_rate_drops = drops
        self.curriculum = curriculum
        self.augmentation_start = augmentation_start
        self._schedules: list[BaseCallback] = []  # this run's, built by learn() (not saved: a checkpoint holds their state)
        self.aux_task_config = aux_task_config
        self.aux_weighting_config = aux_weighting_config
        self.replay_buffer_size = replay_buffer_size
        self.replay_batch_size = replay_batch_size
        self.replay_batching = replay_batching
        self.gradient_share_interval = gradient_share_interval
        self.replay_sequence_length = replay_sequence_length
        self.replay_depth_pooling = replay_depth_pooling
        self.learning_starts = learning_starts
        self._last_lstm_states: RNNStates | None = None
        self.replay_buffer: SequenceReplayBuffer | None = None
        self._continues_run = False  # set by load_checkpoint: the next learn() goes on with the run
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        """Build the policy, the recurrent rollout buffer, the replay and every aux task from
        this object's attributes (``load`` calls this after restoring them), then rebuild the
        optimizer over the policy and the aux heads together."""
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        self.policy = self.policy_class(  # type: ignore[assignment]
            self.observation_space, self.action_space, self.lr_schedule, use_sde=self.use_sde, **self.policy_kwargs
        ).to(self.device)
        self._last_lstm_states = RNNStates(self.policy.zero_lstm_states(self.n_envs), self.policy.zero_lstm_states(self.n_envs))
        lstm = self.policy.lstm_actor
        self.rollout_buffer = RecurrentDictRolloutBuffer(
            self.n_steps,
            self.observation_space,
            self.action_space,
            (self.n_steps, lstm.num_layers, self.n_envs, lstm.hidden_size),
            self.device,
            gae_lambda=self.gae_lambda,
            gamma=self.gamma,
            n_envs=self.n_envs,
        )

        rollout_shapes = {key: space.shape for key, space in self.observation_space.spaces.items()}
        replay = SequenceReplayBuffer(
            self.replay_buffer_size,
            self.n_envs,
            self.observation_space,
            pooled_keys={"depth": self.replay_depth_pooling},
            seed=int(np.random.randint(2**31)),
        )
        replay_shapes = {key: stored.shape[2:] for key, stored in replay.observations.items()}
        context = AuxTaskContext(self.policy.feature_shapes, int(self.action_space.n), self.gamma, rollout_shapes,
                                 replay_shapes, self.replay_buffer_size)
        self.aux_tasks = build_aux_tasks(self.aux_task_config, context).to(self.device)
        self.aux_weighting = build_aux_weighting(self.aux_weighting_config, _task_weights(self.aux_task_config)).to(self.device)
        uses_replay = any(task.data_source is DataSource.REPLAY for task in self.aux_tasks.values())
        self.replay_buffer = replay if uses_replay else None

        # ActorCriticPolicy made its optimizer before the aux heads existed.
        self.policy.optimizer = self.policy.optimizer_class(
            self._trained_parameters(), lr=self.lr_schedule(1), **self.policy.optimizer_kwargs
        )

    def _trained_parameters(self) -> list[th.nn.Parameter]:
        return [*self.policy.parameters(), *self.aux_tasks.parameters(), *self.aux_weighting.parameters()]

    def _trunk_parameters(self) -> list[th.nn.Parameter]:
        """The parameters the aux tasks share with the actor-critic: the convs, the FC and the LSTM."""
        return [*self.policy.features_extractor.parameters(), *self.policy.lstm_actor.parameters()]

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RecurrentDictRolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """sb3-contrib's recurrent collection (per-step LSTM states, timeout bootstrap), then a
        copy of the rollout into the replay, before ``train`` flattens the buffer in place.

        Rewards of time-limit steps carry sb3-contrib's bootstrap ``gamma * V(terminal obs)``; the
        replay keeps them (value replay wants exactly that) and, beside them, the rewards the
        environments paid (reward prediction classifies those).
        """
        recorder = EnvStepRecorder(env, n_rollout_steps, self.num_timesteps)
        if not RecurrentPPO.collect_rollouts(self, recorder, callback, rollout_buffer, n_rollout_steps):  # type: ignore[arg-type]
            return False
        if self.replay_buffer is not None:
            self.replay_buffer.add_rollout(rollout_buffer.observations, rollout_buffer.actions, rollout_buffer.rewards,
                                           rollout_buffer.episode_starts, recorder.rewards)
        return True

    def _update_learning_rate(self, optimizers: list[th.optim.Optimizer] | th.optim.Optimizer) -> None:
        """SB3's schedule, times the linear decay over ``learning_rate_decay_frames`` frames and the
        factors of the ``learning_rate_drops`` passed."""
        learning_rate = self.lr_schedule(self._current_progress_remaining)
        if self.learning_rate_decay_frames is not None:
            learning_rate *= max(0.0, 1.0 - self.num_timesteps / self.learning_rate_decay_frames)
        for progress, factor in self.learning_rate_drops or ():
            if 1.0 - self._current_progress_remaining >= progress:
                learning_rate *= factor
        self.logger.record("train/learning_rate", learning_rate)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            update_learning_rate(optimizer, learning_rate)

    def _rollout_data(self) -> SequenceData:
        """The rollout as ``n_envs`` sequences of ``n_steps`` rows (no padding: the LSTM state is
        reset inside a sequence at episode starts), each from the LSTM state stored at its first step."""
        buffer = self.rollout_buffer

        def by_env(array: np.ndarray) -> th.Tensor:
            """(n_steps, n_envs, ...) -> (n_envs * n_steps, ...), sequence-major."""
            return th.as_tensor(array.swapaxes(0, 1).reshape(-1, *array.shape[2:]), device=self.device)

        episode_starts = by_env(buffer.episode_starts)
        return SequenceData(
            observations={key: by_env(value) for key, value in buffer.observations.items()},
            actions=by_env(buffer.actions).long().flatten(),
            rewards=None,
            env_rewards=None,
            episode_starts=episode_starts,
            initial_states=(th.as_tensor(buffer.hidden_states_pi[0], device=self.device),
                            th.as_tensor(buffer.cell_states_pi[0], device=self.device)),
            trunk_starts=episode_starts,
            n_seq=self.n_envs,
            seq_len=self.n_steps,
        )

    def _replay_data(self, sequences: ReplaySequences) -> SequenceData:
        """Replay sequences as tensors, each run from a zero LSTM state."""
        n_seq, seq_len = sequences.rewards.shape
        episode_starts = th.as_tensor(sequences.episode_starts, device=self.device)
        # The state is already zero at row 0; a reset marked there too would only make
        # lstm_over_episodes (off the CPU) split the sequence into pieces for nothing.
        trunk_starts = episode_starts.clone()
        trunk_starts[:, 0] = 0.0
        return SequenceData(
            observations={key: th.as_tensor(value, device=self.device).flatten(0, 1)
                          for key, value in sequences.observations.items()},
            actions=th.as_tensor(sequences.actions, device=self.device).flatten(),
            rewards=th.as_tensor(sequences.rewards, device=self.device).flatten(),
            env_rewards=th.as_tensor(sequences.env_rewards, device=self.device).flatten(),
            episode_starts=episode_starts.flatten(),
            initial_states=self.policy.zero_lstm_states(n_seq),
            trunk_starts=trunk_starts.flatten(),
            n_seq=n_seq,
            seq_len=seq_len,
        )

    def _trunk_pass(self, data: SequenceData) -> AuxBatch:
        """``data`` with the policy's features of one trunk pass over it."""
        features = self.policy.extract_nav_features(data.observations, data.initial_states, data.trunk_starts)
        return AuxBatch(
            observations=data.observations,
            features=features,
            actions=data.actions,
            rewards=data.rewards,
            env_rewards=data.env_rewards,
            episode_starts=data.episode_starts,
            n_seq=data.n_seq,
            seq_len=data.seq_len,
        )

    def _rollout_batch(self) -> AuxBatch:
        """The rollout (:meth:`_rollout_data`) with one trunk pass over it."""
        return self._trunk_pass(self._rollout_data())

    def _replay_batch(self, sequences: ReplaySequences) -> AuxBatch:
        """Replay sequences (:meth:`_replay_data`) with one trunk pass over them."""
        return self._trunk_pass(self._replay_data(sequences))

    def _sequence_data(self) -> SequenceData | None:
        """``replay_batch_size`` replay sequences of ``replay_sequence_length + 1`` rows, or None
        while the replay holds too few."""
        length = self.replay_sequence_length
        sequences = self.replay_buffer.sample(self.replay_batch_size, length + 1, length)
        return None if sequences is None else self._replay_data(sequences)

    def _update_data(self) -> UpdateData:
        """Everything one update reads, as tensors: the rollout, its advantages and returns, and
        each aux task's batch (rollout, shared replay batch, own replay batch); the replay sampling
        happens here. Replay tasks are left out while the replay holds too few sequences for them."""
        rollout = self._rollout_data()
        buffer = self.rollout_buffer
        task_data: dict[str, SequenceData] = {}
        shared_replay: SequenceData | None = None
        for name, task in self.aux_tasks.items():
            if task.data_source is DataSource.ROLLOUT:
                data = rollout
            elif task.own_sampling:
                sequences = task.sample(self.replay_buffer, self.replay_batch_size)
                data = None if sequences is None else self._replay_data(sequences)
            elif self.replay_batching == "per_task":
                data = self._sequence_data()
            else:
                if shared_replay is None:
                    shared_replay = self._sequence_data()
                data = shared_replay
            if data is not None:
                task_data[name] = data
        return UpdateData(
            rollout=rollout,
            advantages=th.as_tensor(buffer.advantages.swapaxes(0, 1).flatten(), device=self.device),
            returns=th.as_tensor(buffer.returns.swapaxes(0, 1).flatten(), device=self.device),
            task_data=task_data,
        )

    def _aux_losses(self, data: UpdateData, rollout_batch: AuxBatch) -> dict[str, th.Tensor]:
        """Every task's unweighted loss on its batch, by task name, with one trunk pass per distinct
        batch (the rollout's is ``rollout_batch``; each task reads it through
        ``aux_weighting.task_batch``); logs ``aux/<name>`` (and the task's extras as ``aux/<name>/<key>``)."""
        losses: dict[str, th.Tensor] = {}
        batches = {id(data.rollout): rollout_batch}
        for name, task_data in data.task_data.items():
            if id(task_data) not in batches:
                batches[id(task_data)] = self._trunk_pass(task_data)
            result = self.aux_tasks[name].loss(self.aux_weighting.task_batch(name, batches[id(task_data)]), self.policy)
            self.logger.record(f"aux/{name}", result.loss.item())
            for key, value in result.logs.items():
                self.logger.record(f"aux/{name}/{key}", value)
            losses[name] = result.loss
        return losses

    def _record_gradient_shares(self, a2c_loss: th.Tensor, aux_losses: dict[str, th.Tensor]) -> None:
        """Log each weighted loss's gradient norm on the shared first conv, and each aux task's as a
        share of the actor-critic loss's (before clipping; the graph is kept for the real backward)."""
        first_conv = list(self.policy.features_extractor.shared_conv[0].parameters())

        def norm(loss: th.Tensor) -> float:
            grads = th.autograd.grad(loss, first_conv, retain_graph=True, allow_unused=True)
            return float(th.sqrt(sum((grad ** 2).sum() for grad in grads if grad is not None)))

        a2c_norm = norm(a2c_loss)
        self.logger.record("grad_norm/a2c", a2c_norm)
        for name, loss in aux_losses.items():
            task_norm = norm(loss)
            self.logger.record(f"grad_norm/{name}", task_norm)
            self.logger.record(f"grad_share/{name}", task_norm / a2c_norm if a2c_norm > 0 else float("inf"))

    def _non_finite_loss_message(self, policy_loss: th.Tensor, value_loss: th.Tensor, entropy_loss: th.Tensor,
                                 aux_losses: dict[str, th.Tensor]) -> str:
        """Which loss is not finite, for the error that stops training before it reaches the weights."""
        terms = {"the policy loss": policy_loss, "the value loss": value_loss, "the entropy loss": entropy_loss,
                 **{f"aux task {name!r}'s weighted loss": loss for name, loss in aux_losses.items()}}
        bad = [f"{name} is {value.item()}" for name, value in terms.items() if not th.isfinite(value)]
        return (f"at update {self._n_updates} {', '.join(bad)}: the rewards and observations were finite, so the "
                "network or a task produced it (a task's loss, a learning rate that made the weights diverge). "
                "Training stopped before the update; the weights are left as after the last one.")

    def train(self) -> None:
        """One gradient step over the rollout (as sequences) and the aux tasks' batches; none
        before ``learning_starts`` frames."""
        if self.num_timesteps < self.learning_starts:
            return
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        self._gradient_step(self._update_data())

    def _update_loss(self, data: UpdateData) -> th.Tensor:
        """The update's loss on ``data``: ``A2C loss + sum_i weight_i * aux_loss_i``, every term logged
        (``train/*_loss``, ``aux/*``, and on every ``gradient_share_interval``-th update ``grad_norm/*``).

        :raises ValueError: a loss is not finite (it would turn every weight into NaN)
        """
        batch = self._trunk_pass(data.rollout)
        distribution, values = self.policy.action_dist_and_values(batch.features.lstm)
        policy_loss = -(data.advantages * distribution.log_prob(batch.actions)).mean()
        value_loss = ((data.returns - values.flatten()) ** 2).mean()
        entropy_loss = -distribution.entropy().mean()
        a2c_loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
        weighted = self.aux_weighting.combine(a2c_loss, self._aux_losses(data, batch), self._trunk_parameters(),
                                              self._n_updates)
        loss = weighted.total
        if not th.isfinite(loss):
            raise ValueError(self._non_finite_loss_message(policy_loss, value_loss, entropy_loss, weighted.terms))
        self.logger.record("aux/total", sum(term.item() for term in weighted.terms.values()))
        for name, weight in weighted.weights.items():
            self.logger.record(f"aux_weight/{name}", weight)
        if self.gradient_share_interval is not None and self._n_updates % self.gradient_share_interval == 0:
            self._record_gradient_shares(a2c_loss, weighted.terms)
        self.logger.record("train/entropy_loss", entropy_loss.item())
        self.logger.record("train/policy_loss", policy_loss.item())
        self.logger.record("train/value_loss", value_loss.item())
        return loss

    def _gradient_step(self, data: UpdateData) -> None:
        """Forward passes, losses, backward pass, clip and optimizer step on one update's data (the
        compute an update cannot avoid: ``benchmarks/train_throughput.py`` times it alone as the floor)."""
        loss = self._update_loss(data)
        self.policy.optimizer.zero_grad()
        loss.backward()
        grad_norm = th.nn.utils.clip_grad_norm_(self._trained_parameters(), self.max_grad_norm)
        if not th.isfinite(grad_norm):
            raise ValueError(f"the gradient norm is {grad_norm.item()} although every loss is finite ({loss.item():.4g}): "
                             "the update overflowed. Lower the learning rate or the aux task weights; the weights "
                             "are left as after the last update.")
        self.policy.optimizer.step()

        self._n_updates += 1
        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/grad_norm", grad_norm.item())  # before the clip to max_grad_norm

    def learn(
        self: SelfAuxA2C,
        total_timesteps: int | None = None,
        callback: MaybeCallback = None,
        log_interval: int = 100,
        tb_log_name: str = "AuxA2C",
        reset_num_timesteps: bool | None = None,
        progress_bar: bool = False,
    ) -> SelfAuxA2C:
        """Train ``total_timesteps`` frames (summed over environments); without it, the paper's
        budget for the environment (:data:`PAPER_TRAINING_FRAMES`), or right after
        :meth:`load_checkpoint` the frames the run had left.

        :param reset_num_timesteps: SB3's; None: False right after :meth:`load_checkpoint` (the run
            goes on: its frame count, schedules, episode statistics and TensorBoard steps), else True
        """
        if callable(callback) and not isinstance(callback, BaseCallback):  # SB3's wrapping of a bare function
            callback = ConvertCallback(callback)
        continues_run, self._continues_run = self._continues_run, False
        if reset_num_timesteps is None:
            reset_num_timesteps = not continues_run
        if total_timesteps is None and continues_run:
            total_timesteps = self._total_timesteps - self.num_timesteps
        elif total_timesteps is None:
            assert self.env is not None, "learn() needs an environment"
            total_timesteps = paper_training_frames(self.env)
        if isinstance(total_timesteps, float) and total_timesteps.is_integer():  # learn(1e6), as SB3 users write it
            total_timesteps = int(total_timesteps)
        check_count("total_timesteps", total_timesteps)  # SB3 trains nothing for 0 or -5 and stops at 2.5 after 20 frames
        if log_interval is not None:
            check_count("log_interval", log_interval)  # SB3 divides by it
        budget = total_timesteps + (0 if reset_num_timesteps else self.num_timesteps)
        schedules = self._schedule_callbacks(callback, budget, fresh=reset_num_timesteps)
        return super().learn(
            total_timesteps=total_timesteps,
            callback=[*schedules, callback] if isinstance(callback, BaseCallback) else [*schedules, *(callback or [])],
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _schedule_callbacks(self, callback: MaybeCallback, budget: int, fresh: bool) -> list[BaseCallback]:
        """The callbacks of ``curriculum`` and ``augmentation_start`` for a ``learn`` call that trains up
        to ``budget`` frames in all. The curriculum's gate is this run's: a call that goes on with the
        run (``fresh`` False) keeps its tau and its count of episodes.

        :raises ValueError: ``callback`` brings a curriculum or augmentation schedule of its own
        """
        given = _flattened(callback)
        for option, kinds in (("curriculum", (CurriculumCallback, SuccessGatedCurriculumCallback)),
                              ("augmentation_start", (AugmentationScheduleCallback,))):
            clashing = [type(c).__name__ for c in given if isinstance(c, kinds)]
            if clashing and getattr(self, option) is not None:
                raise ValueError(f"the callbacks {clashing} set what AuxA2C's {option}={getattr(self, option)!r} "
                                 f"already schedules; give {option}=None (YAML: {option}: null) to use your own")
        assert self.env is not None, "learn() needs an environment"
        schedules: list[BaseCallback] = []
        augments = self.augmentation_start is not None and self.env.has_attr("set_augment")
        gated = self.curriculum is not None and self.env.has_attr("set_complexity")
        if fresh and not self._schedules:  # environments as built, not as an earlier call's schedules left them
            self._refuse_settings_the_schedules_override(gated, augments)
        if gated:
            gate = next((c for c in self._schedules if isinstance(c, SuccessGatedCurriculumCallback)), None)
            schedules.append(self._curriculum_gate() if gate is None or fresh else gate)
        waits_for_the_gate, fraction = _augmentation_triggers(self.augmentation_start)
        if augments and not waits_for_the_gate:  # else the gate's last level, with the fraction as its deadline
            schedules.append(AugmentationScheduleCallback(round(fraction * budget)))
        self._schedules = schedules
        return schedules

    def _refuse_settings_the_schedules_override(self, gated: bool, augments: bool) -> None:
        """Environments built at a complexity below 1 or with the images as stored (``augment=False``)
        ask for what the schedules would change: the gate sets the complexity from its ``start``, and
        the augmentation schedule turns augmentation on.

        :raises ValueError: they were, and the schedule that would override it is on
        """
        assert self.env is not None
        for option, asked, attribute, kept in (
                ("curriculum", gated, "complexity", 1.0), ("augmentation_start", augments, "augment", True)):
            built = self.env.get_attr(attribute) if asked else []
            if any(value != kept for value in built):
                raise ValueError(
                    f"the environments were built with {attribute}={sorted(set(built))}, which AuxA2C's "
                    f"{option}={getattr(self, option)!r} would override; give {option}=None (YAML: {option}: null) "
                    f"to train with the environments' {attribute}, or build them with the default {attribute}={kept}")

    def _curriculum_gate(self) -> SuccessGatedCurriculumCallback:
        """A new gate of ``curriculum``, with augmentation as its last level where ``augmentation_start``
        asks for that and the environments augment."""
        assert self.curriculum is not None and self.env is not None
        waits_for_the_gate, fraction = _augmentation_triggers(self.augmentation_start)
        augment_last = waits_for_the_gate and self.env.has_attr("set_augment")
        return SuccessGatedCurriculumCallback(**self.curriculum, augment_last=augment_last,
                                              augment_by=fraction if augment_last else None, verbose=self.verbose)

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """SB3's ``save``, atomic for a path: the zip is written under a temporary name beside it and
        renamed into place, so an interrupted save (a second SIGTERM, a SIGKILL) leaves the previous
        file whole (:mod:`sb3_aux.common.files`). As in SB3, ``.zip`` is added to a path without a suffix."""
        if isinstance(path, io.BufferedIOBase):
            return super().save(path, exclude, include)
        with atomic_path(_with_default_suffix(path, ".zip")) as temporary:
            super().save(temporary, exclude, include)

    def save_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase) -> None:
        """Pickle the replay (rl-zoo3 calls this when asked to save it); atomic for a path, as :meth:`save`."""
        if self.replay_buffer is None:
            raise ValueError("this configuration has no replay tasks, hence no replay buffer to save")
        if isinstance(path, io.BufferedIOBase):
            return save_to_pkl(path, self.replay_buffer, self.verbose)
        with atomic_path(_with_default_suffix(path, ".pkl")) as temporary:
            save_to_pkl(temporary, self.replay_buffer, self.verbose)

    def load_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase, truncate_last_traj: bool = True) -> None:
        """Load a pickled replay.

        :param truncate_last_traj: True: the stored episodes are over, so the next rows start
            new episodes (a fresh or reset environment); False: the environments continue the
            stored episodes (same running environments)
        """
        if not isinstance(path, io.BufferedIOBase) and not _with_default_suffix(path, ".pkl").is_file():
            raise FileNotFoundError(f"no replay file {_with_default_suffix(path, '.pkl')}: give the .pkl that "
                                    "save_replay_buffer wrote (rl-zoo3's --save-replay-buffer: replay_buffer.pkl)")
        replay = load_from_pkl(path, self.verbose)
        if not isinstance(replay, SequenceReplayBuffer):
            raise TypeError(f"{path} holds a {type(replay).__name__}, not a SequenceReplayBuffer")
        if not hasattr(replay, "env_rewards"):  # pickled before the replay kept the environment's rewards
            warnings.warn(f"{path} holds no environment rewards (saved by an older sb3-aux); reward prediction "
                          "classifies its stored rewards, timeouts bootstrapped, until new rows replace them")
            replay.env_rewards = replay.rewards.copy()
        if truncate_last_traj:
            replay.truncate_last_trajectories()
        self.replay_buffer = replay

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfAuxA2C],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfAuxA2C:
        """SB3's ``load``; ``aux_tasks=``, ``aux_weights=`` and ``aux_options=`` arguments (rl-zoo3
        passes the method's, e.g. for ``-i``) must give the model's own tasks: its heads and optimizer
        state belong to those tasks and weights.

        :raises ValueError: they differ from the tasks the model was trained with
        """
        requested = kwargs.pop("aux_tasks", None)
        requested_weights = kwargs.pop("aux_weights", None)
        requested_options = kwargs.pop("aux_options", None)
        requested_weighting = kwargs.pop("aux_weighting", None)
        saved_names = _saved_attribute_names(path)
        try:
            model = super().load(path, env, device, custom_objects, print_system_info, force_reset, **kwargs)
        except ValueError as error:
            if "spaces do not match" not in str(error):  # SB3's check_for_correct_spaces, which names no fix
                raise
            raise ValueError(f"{path} was trained on other observations than env gives: build the environment at the "
                             f"model's resolution, the image side of the first space below. SB3: {error}") from error
        for option in SCHEDULE_OPTIONS:  # saved before the default recipe: it trained without its schedules
            if option not in saved_names and option not in kwargs:
                setattr(model, option, None)
        # load() puts its keyword arguments (rl-zoo3's hyperparameters, for -i) in place unchecked.
        model.learning_rate_drops = _checked_learning_rate_drops(model.learning_rate_drops)
        model.curriculum = _checked_curriculum(model.curriculum)
        model.augmentation_start = _checked_augmentation_start(model.augmentation_start, model.curriculum)
        if (requested_weights is not None or requested_options is not None) and requested is None:
            requested = model.aux_task_config
        if requested is not None and resolve_aux_tasks(requested, requested_weights, requested_options) != model.aux_task_config:
            raise ValueError(
                f"{path} was trained with the aux tasks {model.aux_task_config}, but loading asked for "
                f"aux_tasks={requested!r}, aux_weights={requested_weights!r}, aux_options={requested_options!r}. A "
                "loaded model keeps its tasks and their heads: continue it with the method it was trained with "
                "(sb3-aux train --method <that method> -i ...), or train the other method from scratch."
            )
        if requested_weighting is not None and resolve_aux_weighting(requested_weighting) != model.aux_weighting_config:
            raise ValueError(
                f"{path} was trained with aux_weighting {model.aux_weighting_config}, but loading asked for "
                f"aux_weighting={requested_weighting!r}. A loaded model keeps its weighting and its state: continue "
                "it with the weighting it was trained with, or train the other weighting from scratch."
            )
        return model

    def save_checkpoint(self, path: str | pathlib.Path, callbacks: Sequence[BaseCallback] = (),
                        metadata: dict[str, Any] | None = None) -> pathlib.Path:
        """Write a resume checkpoint into the folder ``path``: what :meth:`load_checkpoint` needs to go
        on exactly as an uninterrupted run would (the model with its optimizer, frame count and last
        observations; the replay; the LSTM states; the environments' episodes under way and monitor
        file lengths; the random generators; the TensorBoard folder; each callback's ``state_dict()``).
        Call it between an update and the next rollout (a callback's ``on_rollout_start``); every file
        is atomic and ``checkpoint.json``, written last, marks the folder complete (:mod:`sb3_aux.common.resume`).

        :param callbacks: the callbacks of the ``learn`` call; those with ``state_dict()`` are saved
        :param metadata: JSON-able values for ``checkpoint.json`` (e.g. the command that made the run)
        :raises ValueError: the environments' state cannot be carried (subprocess environments, a
            wrapper without ``get_state``)
        """
        folder = pathlib.Path(path)
        state = {
            "env": resume.env_states(self.env),
            "lstm_states": self._last_lstm_states,
            "rng": resume.rng_states(),
            "tensorboard_dir": self.logger.dir if any(isinstance(output, TensorBoardOutputFormat)
                                                      for output in self.logger.output_formats) else None,
            "callbacks": [callback.state_dict() if hasattr(callback, "state_dict") else None for callback in callbacks],
            "curriculum": next((c.state_dict() for c in self._schedules if isinstance(c, SuccessGatedCurriculumCallback)),
                               None),
        }
        folder.mkdir(parents=True, exist_ok=True)
        self.save(folder / "model.zip")
        if self.replay_buffer is not None:
            self.save_replay_buffer(folder / "replay.pkl")
        with atomic_path(folder / "state.pkl") as temporary:
            save_to_pkl(temporary, state)
        marker = {"num_timesteps": self.num_timesteps, "total_timesteps": self._total_timesteps, **(metadata or {})}
        atomic_write_text(folder / resume.MARKER, json.dumps(marker, indent=1))
        return folder

    @classmethod
    def load_checkpoint(
        cls: type[SelfAuxA2C],
        path: str | pathlib.Path,
        env: VecEnv,
        callbacks: Sequence[BaseCallback] = (),
        device: th.device | str = "auto",
        **kwargs: Any,
    ) -> SelfAuxA2C:
        """Continue a run from :meth:`save_checkpoint`'s folder: ``model.learn()`` (no budget) then trains
        the frames it had left, bit for bit as the uninterrupted run on CPU.

        :param env: environments built as the run's were (same id, kwargs, ``n_envs``, wrappers; a
            ``Monitor`` with ``override_existing=False``, so that it appends to its files); their
            episodes are put back where the checkpoint left them
        :param callbacks: the callbacks the next ``learn`` gets, the same kinds in the same order as
            saved: their ``state_dict`` is restored, and every callback's call count is set as if the
            run had not stopped (a ``CheckpointCallback`` saves at the same frames)
        :param kwargs: ``load``'s (they must not change the model)
        :raises FileNotFoundError: ``path`` is no complete checkpoint
        :raises ValueError: the environments or callbacks differ from the saved ones
        """
        folder = pathlib.Path(path)
        resume.read_marker(folder)
        state = load_from_pkl(folder / "state.pkl")
        saved_callbacks = state["callbacks"]
        if len(saved_callbacks) != len(callbacks) or any(
                (saved is None) != (not hasattr(callback, "state_dict")) for saved, callback in zip(saved_callbacks, callbacks)):
            raise ValueError(f"{folder} was saved with {len(saved_callbacks)} callbacks, of which those at "
                             f"{[i for i, saved in enumerate(saved_callbacks) if saved is not None]} have a state; give "
                             f"the same callbacks in the same order (got {[type(c).__name__ for c in callbacks]})")
        resume.check_env_layout(env, state["env"])
        model = cls.load(folder / "model.zip", env=env, device=device, force_reset=False, **kwargs)
        if (folder / "replay.pkl").is_file():
            model.load_replay_buffer(folder / "replay.pkl", truncate_last_traj=False)
        resume.truncate_monitor_files(state["env"])
        resume.restore_env_states(model.env, state["env"])
        model.env._reset_seeds()  # load seeded the next reset; none is due: the episodes go on
        model._last_lstm_states = RNNStates(*(tuple(tensor.to(model.device) for tensor in pair) for pair in state["lstm_states"]))
        for callback, saved in zip(callbacks, saved_callbacks):
            callback.n_calls = model.num_timesteps // model.n_envs
            if saved is not None:
                callback.load_state_dict(saved)
        if state.get("curriculum") is not None:  # the next learn() goes on with this gate
            gate = model._curriculum_gate()
            gate.load_state_dict(state["curriculum"])
            model._schedules = [gate]
        resume.restore_rng_states(state["rng"])
        if state["tensorboard_dir"] is not None:  # the run's own folder, not the newest of its name
            model.set_logger(configure(state["tensorboard_dir"], ["stdout", "tensorboard"] if model.verbose >= 1 else ["tensorboard"]))
        model._continues_run = True
        return model

    @classmethod
    def load_weights(
        cls: type[SelfAuxA2C],
        path: str | pathlib.Path,
        observation_space: spaces.Dict,
        action_space: spaces.Discrete,
        device: th.device | str = "auto",
    ) -> SelfAuxA2C:
        """A model for ``predict`` from a saved zip, without unpickling anything: SB3's ``load`` runs the
        pickles in the zip's ``data`` (any code a crafted file holds), this reads only its plain JSON
        values (the learner's options, the aux tasks and their weights, the policy's plain options) and
        its tensors (``torch.load(weights_only=True)``). Not restored: the optimizer state, the last
        observations, the learning-rate schedule; to continue training, ``load`` a file you trust.

        :param observation_space: the environments' (:func:`~sb3_aux.envs.nav_env.navigation_observation_space`
            of the model's resolution)
        :param action_space: the environments' (``Discrete(5)``)
        :raises ValueError: the policy's options need unpickling, or the tensors do not fit the spaces
        """
        with _model_archive(path) as archive:
            data = json.loads(archive.read("data"))
            tensors = {name: th.load(io.BytesIO(archive.read(f"{name}.pth")), map_location="cpu", weights_only=True)
                       for name in ("policy", "aux_tasks")}
        plain = {key: value for key, value in data.items() if not (isinstance(value, dict) and ":serialized:" in value)}
        built_here = {"self", "policy", "env", "n_envs", "env_kwargs", "vec_env_cls", "aux_tasks", "policy_kwargs",
                      "tensorboard_log", "device", "_init_setup_model", "verbose"}  # verbose: set after, as load does
        options = {name: plain[name] for name in inspect.signature(cls.__init__).parameters
                   if name in plain and name not in built_here}
        model = cls("NavPolicy", None, aux_tasks=plain["aux_task_config"], policy_kwargs=_plain_policy_kwargs(path, data),
                    device=device, _init_setup_model=False, **options)
        model.observation_space, model.action_space, model.n_envs = observation_space, action_space, 1
        model._setup_model()
        try:
            model.set_parameters(tensors, exact_match=False, device=device)
        except RuntimeError as error:  # load_state_dict's size mismatch
            raise ValueError(f"{path}'s weights do not fit observations {observation_space}: train and evaluate at the "
                             f"same resolution ({str(error).splitlines()[0]} ...)") from None
        model.num_timesteps, model._n_updates = plain.get("num_timesteps", 0), plain.get("_n_updates", 0)
        model.verbose = plain.get("verbose", 0)
        return model

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_last_lstm_states", "_continues_run", "_schedules"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        # A weighting without state (fixed) is left out: models saved before weightings existed load as they are.
        stateful = bool(self.aux_weighting.state_dict()) if hasattr(self, "aux_weighting") else False
        return ["policy", "policy.optimizer", "aux_tasks", *(["aux_weighting"] if stateful else [])], []
