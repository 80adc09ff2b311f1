"""The auxiliary-task interface, its registry and the paper's presets.

The learner knows no task by name. A task class declares where its data comes from
(:class:`DataSource`), builds its heads in ``__init__`` from :class:`AuxTaskContext` (the
policy's feature shapes) plus its own keyword options, and turns an :class:`AuxBatch` (data
plus the policy's features for it) into an :class:`AuxLoss`. Registering it with
:func:`register_aux_task` makes it usable by name in ``AuxA2C(aux_tasks={...})``, from
package or user code alike; a saved model stores only names and options, so a user task
must be registered (its module imported) before ``AuxA2C.load``.
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable, Mapping
from enum import Enum
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple, TypeVar

import torch as th
from torch import nn

from sb3_aux.common.checks import check_number
from sb3_aux.common.registry import register_in

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavFeatures, NavFeatureShapes, NavPolicy
    from sb3_aux.common.replay import ReplaySequences, SequenceReplayBuffer


class DataSource(str, Enum):
    """Where a task's batch comes from."""

    ROLLOUT = "rollout"
    """The current on-policy rollout, through the same trunk pass as the actor-critic loss."""
    REPLAY = "replay"
    """Replay sequences: the learner's shared batch, or the task's own :meth:`AuxTask.sample`."""


class AuxTaskContext(NamedTuple):
    """What a task may size its heads from."""

    feature_shapes: NavFeatureShapes
    n_actions: int
    gamma: float
    """The learner's discount (value replay uses it)."""
    rollout_observation_shapes: dict[str, tuple[int, ...]]
    """Per-sample observation shapes in rollout batches (the environment's)."""
    replay_observation_shapes: dict[str, tuple[int, ...]]
    """Per-sample observation shapes in replay batches (depth is stored pooled)."""
    replay_buffer_size: int
    """Rows each environment's replay holds: the longest window a task's own sampling can draw."""

    def observation_shapes(self, source: DataSource) -> dict[str, tuple[int, ...]]:
        """The observation shapes of batches from ``source``."""
        return self.rollout_observation_shapes if source is DataSource.ROLLOUT else self.replay_observation_shapes


class AuxBatch(NamedTuple):
    """n_seq sequences of seq_len rows, flattened batch-first (row index = seq * seq_len + t).

    Rollout batches hold one sequence per environment (the LSTM state carried over from the
    previous rollout); replay sequences run from a zero LSTM state.
    """

    observations: dict[str, th.Tensor]
    """raw observations, each (n_seq * seq_len, ...); images in 0..255."""
    features: NavFeatures
    actions: th.Tensor
    """(n_seq * seq_len,) int64."""
    rewards: th.Tensor | None
    """(n_seq * seq_len,) reward credited to each row's action (at a time limit, with sb3-contrib's
    bootstrap ``gamma * V``); None for rollout batches."""
    env_rewards: th.Tensor | None
    """(n_seq * seq_len,) reward the environment paid for each row's action; None for rollout batches."""
    episode_starts: th.Tensor
    """(n_seq * seq_len,) float."""
    n_seq: int
    seq_len: int

    def sequences(self, rows: th.Tensor) -> th.Tensor:
        """(n_seq * seq_len, *rest) -> (n_seq, seq_len, *rest)."""
        return rows.reshape(self.n_seq, self.seq_len, *rows.shape[1:])


class AuxLoss(NamedTuple):
    """A task's unweighted loss and any extra scalars to log (as ``aux/<task name>/<key>``)."""

    loss: th.Tensor
    logs: dict[str, float] = {}


class AuxTask(nn.Module):
    """Base class of auxiliary tasks; subclasses set ``data_source`` and implement :meth:`loss`.

    Constructor contract: ``__init__(self, context: AuxTaskContext, *, <options>)``; the
    options are what a config may pass besides ``weight`` (checked before construction).

    Replay tasks normally share the learner's batch of ``replay_sequence_length + 1`` rows
    (rows 0..L-1 lie in one episode; row L is a bootstrap row that may start the next
    episode, then row L-1 is that episode's last step). A task that needs its own sampling
    overrides :meth:`sample`.
    """

    name: ClassVar[str] = ""
    data_source: ClassVar[DataSource]
    own_sampling: ClassVar[bool] = False
    """True for a replay task that draws its own batch with :meth:`sample`."""

    def __init__(self, context: AuxTaskContext):
        super().__init__()
        self.context = context

    def sample(self, replay: SequenceReplayBuffer, n_seq: int) -> ReplaySequences | None:
        """Own replay batch of ``n_seq`` sequences (``own_sampling`` tasks), or None while the
        replay holds too few."""
        raise NotImplementedError

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        """Unweighted loss on ``batch``; ``policy`` gives access to shared heads (the critic)."""
        raise NotImplementedError


AUX_TASK_REGISTRY: dict[str, type[AuxTask]] = {}
"""Registered task classes by name."""

TaskT = TypeVar("TaskT", bound=type[AuxTask])


def register_aux_task(name: str) -> Callable[[TaskT], TaskT]:
    """Class decorator: make an :class:`AuxTask` subclass available as ``name``."""
    return register_in(AUX_TASK_REGISTRY, AuxTask, "aux task", "register_aux_task", name)


AuxTaskConfig = dict[str, dict[str, Any]]
"""``{task_name: {"weight": w, **options}}``, plain data (YAML-expressible)."""

_UNREAL: AuxTaskConfig = {
    "pixel_control": {"weight": 0.8},
    "reward_prediction": {"weight": 1.0},
    "value_replay": {"weight": 1.0},
}
_OURS_NO_ATT_DYN: AuxTaskConfig = {**_UNREAL, "depth_prediction": {"weight": 0.02}}
_OURS_NO_ATT: AuxTaskConfig = {**_OURS_NO_ATT_DYN, "dynamics": {"weight": 1.0}}
_LEGACY_A2C_VN_TASKS: AuxTaskConfig = {
    **_OURS_NO_ATT_DYN,
    "reconstruction": {"weight": 0.01},
    "reward_prediction": {"weight": 1.0, "targets": "stored"},
}
_LEGACY_OURS_NO_ATT: AuxTaskConfig = {**_LEGACY_A2C_VN_TASKS, "dynamics": {"weight": 1.0}}

AUX_TASK_PRESETS: dict[str, AuxTaskConfig] = {
    "paac": {},
    "unreal": _UNREAL,
    # A2C-VN's code (its Trainer, turtlebot and dmhouse alike; docs/FIDELITY.md): pixel control at
    # weight 0.05 on 2-pixel cells of the uncropped frame, a linear reward classifier, and one
    # reconstruction head (weight 0.1) predicting RGB, goal RGB and depth at 42x42, its depth prediction.
    "a2c_vn": {
        "pixel_control": {"weight": 0.05, "cell_size": 2, "crop": 0},
        "reward_prediction": {"weight": 1.0, "hidden_dim": None},
        "value_replay": {"weight": 1.0},
        "reconstruction": {"weight": 0.1, "size": 42},
    },
    # The paper's task list (section 4): dynamics, attention reconstruction, pixel control, depth,
    # reward prediction, value replay; Table 1's weights ("image reconstruction" 0.01 is the attention's).
    "ours": {**_OURS_NO_ATT, "attention_reconstruction": {"weight": 0.01}},
    "ours_no_att": _OURS_NO_ATT,
    "ours_no_att_dyn": _OURS_NO_ATT_DYN,
    # Before docs/FIDELITY.md (LOG sections 1-71 trained these under the names without legacy_):
    # Table 1's tasks plus A2C-VN's plain reconstruction in every A2C-VN-derived method, reward
    # prediction on the stored (timeout-bootstrapped) rewards, the attention loss as per-element means.
    "legacy_unreal": {**_UNREAL, "reward_prediction": {"weight": 1.0, "targets": "stored"}},
    "legacy_a2c_vn": {**_LEGACY_A2C_VN_TASKS, "reconstruction": {"weight": 0.1}},
    "legacy_ours": {**_LEGACY_OURS_NO_ATT, "attention_reconstruction": {"weight": 0.01, "reduction": "mean"}},
    "legacy_ours_no_att": _LEGACY_OURS_NO_ATT,
    "legacy_ours_no_att_dyn": _LEGACY_A2C_VN_TASKS,
}
"""The paper's configurations (PAPER.md, "Baselines and ablations"; weights from Table 1), A2C-VN's
as its code has it, and the ``legacy_`` presets that the log's sections 1-71 trained (docs/FIDELITY.md)."""

LEGACY_PREFIX = "legacy_"
METHOD_PRESETS = tuple(name for name in AUX_TASK_PRESETS if not name.startswith(LEGACY_PREFIX))
"""The methods of the paper's comparison (each with a zoo_configs file); the legacy presets are not methods."""


def _registered_names() -> str:
    return ", ".join(sorted(AUX_TASK_REGISTRY)) or "(none)"


def _option_names(task_class: type[AuxTask]) -> set[str]:
    parameters = list(inspect.signature(task_class.__init__).parameters.values())[2:]  # skip self, context
    return {p.name for p in parameters if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


def resolve_aux_tasks(
    aux_tasks: str | Mapping[str, Mapping[str, Any]] | None,
    aux_weights: Mapping[str, float] | None = None,
    aux_options: Mapping[str, Mapping[str, Any]] | None = None,
) -> AuxTaskConfig:
    """A preset name or a ``{name: {"weight": w, **options}}`` mapping -> a checked config.

    :param aux_weights: ``{name: w}`` replacing the weights of some of ``aux_tasks``' tasks, so that a
        preset can be kept with one weight changed (``"ours"``, ``{"depth_prediction": 0.2}``)
    :param aux_options: ``{name: {option: value}}`` replacing options of some of ``aux_tasks``' tasks
        (``"ours"``, ``{"attention_reconstruction": {"reduction": "sum"}}``)
    :raises ValueError: for an unknown preset, task name or option, a bad weight, or a weight or
        options for a task ``aux_tasks`` lacks; the message lists what is registered or configured.
    """
    if aux_weights is not None and not isinstance(aux_weights, Mapping):
        raise ValueError(f"aux_weights must be a dict {{task_name: weight}}, got {aux_weights!r}")
    if aux_options is not None and not (isinstance(aux_options, Mapping)
                                        and all(isinstance(options, Mapping) for options in aux_options.values())):
        raise ValueError(f"aux_options must be a dict {{task_name: {{option: value}}}}, got {aux_options!r}")
    if aux_weights or aux_options:
        config = resolve_aux_tasks(aux_tasks)
        changes = {name: {"weight": weight} for name, weight in (aux_weights or {}).items()}
        for name, options in (aux_options or {}).items():
            changes[name] = {**options, **changes.get(name, {})}
        for argument, names in (("aux_weights", aux_weights or {}), ("aux_options", aux_options or {})):
            missing = sorted(set(names) - set(config))
            if missing:
                raise ValueError(
                    f"{argument} names {missing}, which aux_tasks={aux_tasks!r} lacks; its tasks: "
                    f"{', '.join(config) or '(none)'}. Add the task to aux_tasks or drop its {argument} entry."
                )
        return resolve_aux_tasks({name: {**options, **changes.get(name, {})} for name, options in config.items()})
    if aux_tasks is None:
        return {}
    if not isinstance(aux_tasks, (str, Mapping)):
        raise ValueError(f"aux_tasks must be a preset name ({', '.join(METHOD_PRESETS)}) or a dict {{task_name: "
                         f"{{'weight': w, **options}}}}, got {aux_tasks!r}; e.g. {{'pixel_control': {{'weight': 0.8}}}}")
    if isinstance(aux_tasks, str):
        if aux_tasks not in AUX_TASK_PRESETS:
            raise ValueError(
                f"unknown aux_tasks preset {aux_tasks!r}; presets: {', '.join(AUX_TASK_PRESETS)}; "
                f"or pass a dict of registered tasks: {_registered_names()}"
            )
        aux_tasks = AUX_TASK_PRESETS[aux_tasks]
    config: AuxTaskConfig = {}
    for name, options in aux_tasks.items():
        if name not in AUX_TASK_REGISTRY:
            raise ValueError(f"unknown aux task {name!r}; registered aux tasks: {_registered_names()}")
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"aux task {name!r}: its entry must be a dict of options such as {{'weight': 1.0}}, got {options!r}")
        options = dict(options or {})
        weight = options.get("weight", 1.0)
        try:
            check_number("weight", weight, 0)
        except ValueError as error:
            raise ValueError(f"aux task {name!r}: {error}") from error
        accepted = _option_names(AUX_TASK_REGISTRY[name])
        unknown = set(options) - accepted - {"weight"}
        if unknown:
            raise ValueError(
                f"aux task {name!r} got unknown option(s) {sorted(unknown)}; it accepts: weight, {', '.join(sorted(accepted))}"
            )
        config[name] = {**copy.deepcopy(options), "weight": float(weight)}
    return config


def build_aux_tasks(config: AuxTaskConfig, context: AuxTaskContext) -> nn.ModuleDict:
    """Instantiate every task of a resolved config (weights stay in the config).

    :raises ValueError: a task refuses its options for these observations; the message names the task.
    """
    tasks = nn.ModuleDict()
    for name, options in config.items():
        try:
            tasks[name] = AUX_TASK_REGISTRY[name](context, **{key: value for key, value in options.items() if key != "weight"})
        except ValueError as error:
            raise ValueError(f"aux task {name!r}: {error}") from error
    return tasks
