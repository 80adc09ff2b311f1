"""Pieces shared by the learner and the auxiliary tasks: layers, replay, callbacks."""

from sb3_aux.common.callbacks import AugmentationScheduleCallback, CurriculumCallback, SuccessGatedCurriculumCallback
from sb3_aux.common.replay import ReplaySequences, SequenceReplayBuffer

__all__ = ["AugmentationScheduleCallback", "CurriculumCallback", "SuccessGatedCurriculumCallback", "ReplaySequences", "SequenceReplayBuffer"]
