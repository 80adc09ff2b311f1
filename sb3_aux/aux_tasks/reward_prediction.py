"""Reward prediction (UNREAL): classify the next reward from three frames, on skewed samples."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.checks import check_count, check_number

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy
    from sb3_aux.common.replay import ReplaySequences, SequenceReplayBuffer

ZERO, POSITIVE, NEGATIVE = 0, 1, 2
"""Reward classes."""

TARGETS = ("environment", "stored")
"""Which rewards are classified: those the environment paid, or the stored ones, whose time-limit
steps carry sb3-contrib's bootstrap ``gamma * V`` (sb3-aux before docs/FIDELITY.md: a timeout then
looked like a reward the environment never paid)."""


def reward_classes(rewards: th.Tensor) -> th.Tensor:
    """Rewards (any shape) -> class indices: 0 zero, 1 positive, 2 negative."""
    classes = th.full_like(rewards, ZERO, dtype=th.long)
    classes[rewards > 0] = POSITIVE
    classes[rewards < 0] = NEGATIVE
    return classes


@register_aux_task("reward_prediction")
class RewardPrediction(AuxTask):
    """From the joint conv features of rows 0..n_frames-1 (one episode), predict the class of
    the reward earned by the last row's action. Its own replay sampling draws about
    ``rewarding_fraction`` of the windows among those with a non-zero reward (UNREAL: half),
    since rewards are rare.

    :param n_frames: frames per sample (UNREAL: 3)
    :param rewarding_fraction: share of the batch drawn from rewarding windows, when any exist
    :param hidden_dim: hidden layer of the classifier (UNREAL: 128); None: one linear layer (A2C-VN)
    :param targets: ``"environment"`` (the rewards the environment paid) or ``"stored"`` (:data:`TARGETS`)
    """

    data_source = DataSource.REPLAY
    own_sampling = True

    def __init__(self, context: AuxTaskContext, n_frames: int = 3, rewarding_fraction: float = 0.5, hidden_dim: int | None = 128,
                 targets: str = "environment"):
        super().__init__(context)
        if targets not in TARGETS:
            raise ValueError(f"targets must be one of {', '.join(map(repr, TARGETS))} (the rewards the environment "
                             f"paid, or the stored ones with timeouts bootstrapped), got {targets!r}")
        self.bootstrapped = targets == "stored"
        check_count("n_frames", n_frames)
        check_number("rewarding_fraction", rewarding_fraction, 0, 1)
        if hidden_dim is not None:
            check_count("hidden_dim", hidden_dim)
        if n_frames > context.replay_buffer_size:  # no window would ever be sampled: the task would never train
            raise ValueError(
                f"n_frames={n_frames} needs windows of {n_frames} rows, longer than the {context.replay_buffer_size} "
                f"rows each environment's replay holds; give a replay_buffer_size >= {n_frames} or a smaller n_frames"
            )
        self.n_frames = n_frames
        self.rewarding_fraction = rewarding_fraction
        in_features = n_frames * math.prod(context.feature_shapes.joint_conv)
        self.classifier = nn.Linear(in_features, 3) if hidden_dim is None else nn.Sequential(
            nn.Linear(in_features, hidden_dim), nn.ReLU(), nn.Linear(hidden_dim, 3))

    def sample(self, replay: SequenceReplayBuffer, n_seq: int) -> ReplaySequences | None:
        """``n_seq`` windows of ``n_frames`` rows, about ``rewarding_fraction`` of them rewarding;
        None while fewer than ``n_seq`` windows exist."""
        envs, starts = replay.window_starts(self.n_frames, self.n_frames)
        if len(envs) < n_seq:
            return None
        last_rewards = replay.rewards_at(envs, starts + self.n_frames - 1, self.bootstrapped)
        rewarding = np.flatnonzero(last_rewards != 0)
        neutral = np.flatnonzero(last_rewards == 0)
        if len(rewarding) == 0:
            n_rewarding = 0
        elif len(neutral) == 0:
            n_rewarding = n_seq
        else:
            n_rewarding = round(n_seq * self.rewarding_fraction)
        # With replacement: there may be fewer rewarding windows than the batch asks for.
        pools = [(rewarding, n_rewarding), (neutral, n_seq - n_rewarding)]
        chosen = np.concatenate([replay.rng.choice(pool, size=count) for pool, count in pools if count])
        return replay.gather(envs[chosen], starts[chosen], self.n_frames)

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        frames = batch.sequences(batch.features.conv.joint_conv)  # (n_seq, n_frames, C, h, w)
        logits = self.classifier(frames.flatten(start_dim=1))
        rewards = batch.rewards if self.bootstrapped else batch.env_rewards
        targets = reward_classes(batch.sequences(rewards)[:, -1])
        loss = F.cross_entropy(logits, targets)
        accuracy = (logits.argmax(dim=1) == targets).float().mean().item()
        return AuxLoss(loss, {"accuracy": accuracy})
