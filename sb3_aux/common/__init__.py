"""Pieces shared by the learner and the auxiliary tasks: layers, replay, callbacks."""

from sb3_aux.common.callbacks import CurriculumCallback
from sb3_aux.common.replay import ReplaySequences, SequenceReplayBuffer

__all__ = ["CurriculumCallback", "ReplaySequences", "SequenceReplayBuffer"]
