"""The paper's LSTM-based dynamics model (section 4.4, figure 4): inverse and forward models."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.checks import check_count, check_number
from sb3_aux.common.torch_layers import conv_output_shape

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy


@register_aux_task("dynamics")
class Dynamics(AuxTask):
    """phi(s_t): the policy's shared first conv on the observation, then this task's own conv,
    FC and LSTM, run over rows 0..L-1 of a replay sequence (one episode) from a zero state.

    - inverse model: ``g(phi_t, phi_{t+1})`` -> logits of a_t, cross-entropy;
    - forward model: ``phi_t + F(phi_t, one_hot(a_t))`` (residual) regressed (MSE) on
      ``phi_{t+1}``, detached so that the forward loss cannot be lowered by shrinking the
      features (the inverse model is what shapes them).

    The unweighted loss is ``forward_weight * forward + inverse_weight * inverse``.

    :param forward_weight: weight of the forward model's loss (Table 1: 0.5)
    :param inverse_weight: weight of the inverse model's loss (Table 1: 0.5)
    :param conv_channels: channels of the task's conv layer (4x4, stride 2)
    :param hidden_dim: size of the FC layer, the LSTM and the models' hidden layers
    """

    data_source = DataSource.REPLAY

    def __init__(
        self,
        context: AuxTaskContext,
        forward_weight: float = 0.5,
        inverse_weight: float = 0.5,
        conv_channels: int = 32,
        hidden_dim: int = 256,
    ):
        super().__init__(context)
        check_number("forward_weight", forward_weight, 0)
        check_number("inverse_weight", inverse_weight, 0)
        check_count("conv_channels", conv_channels)
        check_count("hidden_dim", hidden_dim)
        self.forward_weight = forward_weight
        self.inverse_weight = inverse_weight
        first_conv_shape = context.feature_shapes.image_conv
        conv = nn.Sequential(nn.Conv2d(first_conv_shape[0], conv_channels, kernel_size=4, stride=2), nn.ReLU())
        flat = math.prod(conv_output_shape(conv, first_conv_shape))
        self.encoder = nn.Sequential(conv, nn.Flatten(), nn.Linear(flat, hidden_dim), nn.ReLU())
        self.lstm = nn.LSTM(hidden_dim, hidden_dim, batch_first=True)
        n_actions = context.n_actions
        self.inverse_model = nn.Sequential(nn.Linear(2 * hidden_dim, hidden_dim), nn.ReLU(), nn.Linear(hidden_dim, n_actions))
        self.forward_model = nn.Sequential(
            nn.Linear(hidden_dim + n_actions, hidden_dim), nn.ReLU(), nn.Linear(hidden_dim, hidden_dim)
        )

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        episode_rows = batch.seq_len - 1
        first_conv = batch.sequences(batch.features.conv.image_conv)[:, :episode_rows]
        encoded = self.encoder(first_conv.flatten(end_dim=1)).reshape(batch.n_seq, episode_rows, -1)
        phi, _ = self.lstm(encoded)  # (n_seq, L, hidden)
        actions = batch.sequences(batch.actions)[:, : episode_rows - 1]
        inverse_logits = self.inverse_model(th.cat([phi[:, :-1], phi[:, 1:]], dim=-1))
        inverse_loss = F.cross_entropy(inverse_logits.flatten(end_dim=1), actions.flatten())
        one_hot = F.one_hot(actions, self.context.n_actions).float()
        predicted_next = phi[:, :-1] + self.forward_model(th.cat([phi[:, :-1], one_hot], dim=-1))
        forward_loss = F.mse_loss(predicted_next, phi[:, 1:].detach())
        loss = self.forward_weight * forward_loss + self.inverse_weight * inverse_loss
        return AuxLoss(loss, {"forward": forward_loss.item(), "inverse": inverse_loss.item()})
