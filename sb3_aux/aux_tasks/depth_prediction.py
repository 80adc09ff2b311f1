"""Depth prediction: a deconv head on the joint conv features regresses the pooled depth map."""

from __future__ import annotations

from typing import TYPE_CHECKING

from torch.nn import functional as F

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.torch_layers import ConvDecoder

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy


@register_aux_task("depth_prediction")
class DepthPrediction(AuxTask):
    """Per-pixel MSE (metres squared) between the predicted and the stored depth of every replay
    row, at the replay's pooled resolution (21x21 for 84 px and the default pooling 4).
    Depth is a target only: it never enters the policy.

    :param hidden_channels: channels of the decoder's intermediate maps
    """

    data_source = DataSource.REPLAY

    def __init__(self, context: AuxTaskContext, hidden_channels: int = 16):
        super().__init__(context)
        channels, size, _ = context.feature_shapes.joint_conv
        depth_size = context.observation_shapes(self.data_source)["depth"][-1]
        self.decoder = ConvDecoder(channels, size, 1, depth_size, hidden_channels)

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        predicted = self.decoder(batch.features.conv.joint_conv)
        return AuxLoss(F.mse_loss(predicted, batch.observations["depth"].float()))
