"""Auxiliary tasks: the base class, the registry, the paper's presets and the built-in tasks."""

from sb3_aux.aux_tasks.attention_reconstruction import AttentionReconstruction
from sb3_aux.aux_tasks.base import (
    AUX_TASK_PRESETS,
    AUX_TASK_REGISTRY,
    AuxBatch,
    AuxLoss,
    AuxTask,
    AuxTaskContext,
    LEGACY_PREFIX,
    METHOD_PRESETS,
    DataSource,
    build_aux_tasks,
    register_aux_task,
    resolve_aux_tasks,
)
from sb3_aux.aux_tasks.depth_prediction import DepthPrediction
from sb3_aux.aux_tasks.dynamics import Dynamics
from sb3_aux.aux_tasks.pixel_control import PixelControl
from sb3_aux.aux_tasks.reconstruction import Reconstruction
from sb3_aux.aux_tasks.reward_prediction import RewardPrediction
from sb3_aux.aux_tasks.value_replay import ValueReplay

__all__ = [
    "AUX_TASK_PRESETS",
    "AUX_TASK_REGISTRY",
    "AttentionReconstruction",
    "AuxBatch",
    "AuxLoss",
    "AuxTask",
    "AuxTaskContext",
    "DataSource",
    "DepthPrediction",
    "LEGACY_PREFIX",
    "METHOD_PRESETS",
    "Dynamics",
    "PixelControl",
    "Reconstruction",
    "RewardPrediction",
    "ValueReplay",
    "build_aux_tasks",
    "register_aux_task",
    "resolve_aux_tasks",
]
