"""The paper's attention-based reconstruction of the goal image (section 4.3, Eq. 7-8)."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import torch as th
from torch import nn

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.checks import check_number
from sb3_aux.common.torch_layers import ConvDecoder, pooled_image, pooled_side

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy


def combine_attended(phi_obs: th.Tensor, phi_goal: th.Tensor, psi_obs: th.Tensor, psi_goal: th.Tensor) -> th.Tensor:
    """Eq. 7: ``Phi = (1 - psi_t) (1 - psi_g) phi_t + psi_g phi_g``, element-wise.

    :param phi_obs: (N, C, h, w) features of the observation
    :param phi_goal: (N, C, h, w) features of the goal
    :param psi_obs: (N, 1, h, w) observation mask in [0, 1] (broadcast over channels)
    :param psi_goal: (N, 1, h, w) goal mask in [0, 1]
    :return: (N, C, h, w)
    """
    return (1.0 - psi_obs) * (1.0 - psi_goal) * phi_obs + psi_goal * phi_goal


class AttentionLossTerms(NamedTuple):
    """The three per-row terms of Eq. 8, each (N,)."""

    reconstruction: th.Tensor
    """mean squared error of the goal reconstructed from Phi."""
    autoencoder: th.Tensor
    """mean squared error of the goal reconstructed from phi(s_g) alone."""
    mask_l1: th.Tensor
    """mean |psi(s_g)| over locations (lambda_m not applied)."""


def attention_loss_terms(
    reconstructed: th.Tensor, autoencoded: th.Tensor, goal: th.Tensor, psi_goal: th.Tensor
) -> AttentionLossTerms:
    """Eq. 8's terms for N rows; images (N, 3, s, s) in [0, 1], ``psi_goal`` (N, 1, h, w)."""
    return AttentionLossTerms(
        reconstruction=((reconstructed - goal) ** 2).flatten(start_dim=1).mean(dim=1),
        autoencoder=((autoencoded - goal) ** 2).flatten(start_dim=1).mean(dim=1),
        mask_l1=psi_goal.abs().flatten(start_dim=1).mean(dim=1),
    )


@register_aux_task("attention_reconstruction")
class AttentionReconstruction(AuxTask):
    """On the rollout rows: phi = the policy's shared first conv of the observation and of the
    goal; one mask generator (conv + sigmoid) gives psi for each; a decoder maps Eq. 7's Phi,
    and phi(s_g) alone, to the goal image. Loss = Eq. 8 averaged over rows:
    ``MSE(Phi -> goal) + MSE(phi_g -> goal) + lambda_m * mean|psi_g|``.

    :param lambda_m: weight of the mask's L1 penalty (the paper gives no value)
    :param size: side of the reconstructed goal (the target is the goal area-pooled to it); by
        default the goal's side pooled 4x4 (21 at 84 px)
    :param hidden_channels: channels of the decoder's intermediate maps
    """

    data_source = DataSource.ROLLOUT

    def __init__(self, context: AuxTaskContext, lambda_m: float = 0.01, size: int | None = None, hidden_channels: int = 8):
        super().__init__(context)
        check_number("lambda_m", lambda_m, 0)
        self.lambda_m = lambda_m
        goal_shape = context.observation_shapes(self.data_source)["goal"]
        channels, side, _ = context.feature_shapes.image_conv
        self.size = pooled_side(goal_shape, size, side)
        self.mask_generator = nn.Sequential(nn.Conv2d(channels, 1, kernel_size=3, padding=1), nn.Sigmoid())
        self.decoder = ConvDecoder(channels, side, goal_shape[0], self.size, hidden_channels)

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        phi_obs, phi_goal = batch.features.conv.image_conv, batch.features.conv.goal_conv
        psi_obs, psi_goal = self.mask_generator(phi_obs), self.mask_generator(phi_goal)
        combined = combine_attended(phi_obs, phi_goal, psi_obs, psi_goal)
        # One decoder pass over both inputs: half the kernel launches, same result.
        reconstructed, autoencoded = self.decoder(th.cat([combined, phi_goal])).chunk(2)
        goal = pooled_image(batch.observations["goal"], self.size) / 255.0
        terms = attention_loss_terms(reconstructed, autoencoded, goal, psi_goal)
        mean_terms = AttentionLossTerms(*(term.mean() for term in terms))
        loss = mean_terms.reconstruction + mean_terms.autoencoder + self.lambda_m * mean_terms.mask_l1
        return AuxLoss(loss, {name: value.item() for name, value in mean_terms._asdict().items()})
