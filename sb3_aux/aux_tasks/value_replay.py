"""Value replay: an off-policy critic update on replayed sequences (UNREAL, A2C-VN)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from torch.nn import functional as F

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.checks import check_number
from sb3_aux.common.torch_layers import n_step_returns

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy


@register_aux_task("value_replay")
class ValueReplay(AuxTask):
    """The policy's own critic, re-run on a replay sequence of L+1 rows from a zero LSTM state,
    regressed on n-step returns of the stored rewards, bootstrapped by the (detached) value of
    row L unless the episode ended at row L-1. No parameters of its own.

    :param gamma: discount of the returns; the learner's gamma when None
    """

    data_source = DataSource.REPLAY

    def __init__(self, context: AuxTaskContext, gamma: float | None = None):
        super().__init__(context)
        if gamma is not None:
            check_number("gamma", gamma, 0, 1)
        self.gamma = context.gamma if gamma is None else gamma

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        _, values = policy.action_dist_and_values(batch.features.lstm)
        values = batch.sequences(values.squeeze(-1))  # (n_seq, L+1)
        rewards = batch.sequences(batch.rewards)[:, :-1]  # (n_seq, L)
        dones = batch.sequences(batch.episode_starts)[:, 1:]  # episode ended after row t
        returns = n_step_returns(rewards, dones, values[:, -1].detach(), self.gamma)
        return AuxLoss(F.mse_loss(values[:, :-1], returns))
