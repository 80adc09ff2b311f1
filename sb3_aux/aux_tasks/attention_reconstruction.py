"""The paper's attention-based reconstruction of the goal image (section 4.3, Eq. 7-8)."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import torch as th
from torch import nn
from torch.nn import functional as F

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


REDUCTIONS = ("sum", "mean")
"""How Eq. 8's norms are taken over a row: ``sum`` as written (squared L2 norms over the goal image at
its own resolution, and an L1 norm over the mask: sums over pixels, channels and locations),
``mean`` per element of the goal pooled to the decoded side (sb3-aux before docs/FIDELITY.md; at
84 px and a 21x21 reconstruction about 1/21,168 of the sum)."""


class AttentionLossTerms(NamedTuple):
    """The three per-row terms of Eq. 8, each (N,)."""

    reconstruction: th.Tensor
    """squared error of the goal reconstructed from Phi."""
    autoencoder: th.Tensor
    """squared error of the goal reconstructed from phi(s_g) alone."""
    mask_l1: th.Tensor
    """|psi(s_g)| over locations (lambda_m not applied)."""


def attention_loss_terms(
    reconstructed: th.Tensor, autoencoded: th.Tensor, goal: th.Tensor, psi_goal: th.Tensor, reduction: str
) -> AttentionLossTerms:
    """Eq. 8's terms for N rows; images (N, 3, s, s) in [0, 1], ``psi_goal`` (N, 1, h, w).

    :param reduction: ``"sum"`` (Eq. 8: ``||.||^2`` and ``||.||_1``) or ``"mean"`` over each row's elements
    """
    def reduce(values: th.Tensor) -> th.Tensor:
        per_row = values.flatten(start_dim=1)
        return per_row.sum(dim=1) if reduction == "sum" else per_row.mean(dim=1)

    return AttentionLossTerms(
        reconstruction=reduce((reconstructed - goal) ** 2),
        autoencoder=reduce((autoencoded - goal) ** 2),
        mask_l1=reduce(psi_goal.abs()),
    )


@register_aux_task("attention_reconstruction")
class AttentionReconstruction(AuxTask):
    """On the rollout rows: phi = the policy's shared first conv of the observation and of the
    goal; one mask generator (conv + sigmoid) gives psi for each; a decoder maps Eq. 7's Phi,
    and phi(s_g) alone, to the goal image. Loss = Eq. 8 averaged over rows:
    ``||Phi -> goal||^2 + ||phi_g -> goal||^2 + lambda_m * ||psi_g||_1``.

    With ``reduction="sum"`` (the paper's) the norms run over the goal image at its own resolution:
    a reconstruction decoded at a smaller ``size`` is scaled up to it (nearest neighbour), which
    costs a fraction of decoding at full size (2.4 s against 0.06 s per 640 images at 84 px on one
    CPU thread) and trains the decoder on the same sums. With ``"mean"`` each term is the
    per-element mean against the goal pooled to ``size``.

    :param lambda_m: weight of the mask's L1 penalty (the paper gives no value; ours, docs/FIDELITY.md)
    :param reduction: ``"mean"`` (the default) or ``"sum"`` (the paper's norms; :data:`REDUCTIONS`). The
        sums make this task's gradient on the shared first conv thousands of times the actor-critic
        loss's, so that the gradient clip shrinks every step 60-200 fold: on the dataset Ours then took
        twice the frames to a success rate of 0.5 and did not reach 0.8 in 1M (docs/FIDELITY.md)
    :param size: side of the decoded goal; by default the goal's side pooled 4x4 (21 at 84 px)
    :param hidden_channels: channels of the decoder's intermediate maps
    """

    data_source = DataSource.ROLLOUT

    def __init__(self, context: AuxTaskContext, lambda_m: float = 0.01, reduction: str = "mean", size: int | None = None,
                 hidden_channels: int = 8):
        super().__init__(context)
        check_number("lambda_m", lambda_m, 0)
        if reduction not in REDUCTIONS:
            raise ValueError(f"reduction must be one of {', '.join(map(repr, REDUCTIONS))} (the paper's sums, or "
                             f"per-element means), got {reduction!r}")
        self.lambda_m = lambda_m
        self.reduction = reduction
        goal_shape = context.observation_shapes(self.data_source)["goal"]
        channels, side, _ = context.feature_shapes.image_conv
        self.size = pooled_side(goal_shape, size, side)
        self.mask_generator = nn.Sequential(nn.Conv2d(channels, 1, kernel_size=3, padding=1), nn.Sigmoid())
        self.decoder = ConvDecoder(channels, side, goal_shape[0], self.size, hidden_channels)

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        conv = batch.features.conv
        phi_obs, phi_goal, n_rows = conv.image_conv, conv.goal_conv, len(conv.image_conv)
        # The goal's mask and its autoencoding depend on the goal alone: each distinct goal of the
        # batch (a goal lasts an episode) is masked and decoded once, and indexed for its rows.
        # One call per module over both inputs: fewer kernel launches, the same values.
        masks = self.mask_generator(th.cat([phi_obs, conv.distinct_goal_conv]))
        psi_obs, psi_goal = masks[:n_rows], masks[n_rows:][conv.goal_of_row]
        combined = combine_attended(phi_obs, phi_goal, psi_obs, psi_goal)
        decoded = self.decoder(th.cat([combined, conv.distinct_goal_conv]))
        # The target of each distinct goal, from its first row.
        n_goals = len(conv.distinct_goal_conv)
        rows = th.arange(n_rows, device=phi_obs.device)
        first_rows = rows.new_full((n_goals,), n_rows).scatter_reduce_(0, conv.goal_of_row, rows, reduce="amin")
        goal = batch.observations["goal"][first_rows]
        if self.reduction == "sum":
            decoded = F.interpolate(decoded, size=goal.shape[-2:], mode="nearest")
            goal = goal.float() / 255.0
        else:
            goal = pooled_image(goal, self.size) / 255.0
        goal = goal[conv.goal_of_row]
        reconstructed, autoencoded = decoded[:n_rows], decoded[n_rows:][conv.goal_of_row]
        terms = attention_loss_terms(reconstructed, autoencoded, goal, psi_goal, self.reduction)
        mean_terms = AttentionLossTerms(*(term.mean() for term in terms))
        loss = mean_terms.reconstruction + mean_terms.autoencoder + self.lambda_m * mean_terms.mask_l1
        return AuxLoss(loss, {name: value.item() for name, value in mean_terms._asdict().items()})
