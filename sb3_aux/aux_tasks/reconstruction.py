"""A2C-VN's "deconv" reconstruction: observation RGB, goal RGB and depth from the conv features."""

from __future__ import annotations

from typing import TYPE_CHECKING

from torch import nn

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.torch_layers import ConvDecoder, masked_mean, pooled_image

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy

RECONSTRUCTED_KEYS = ("image", "goal", "depth")


@register_aux_task("reconstruction")
class Reconstruction(AuxTask):
    """Three decoders on the joint conv features of the rollout rows; the loss is the sum of
    the three MSEs against area-pooled targets (images in [0, 1], depth in metres).

    :param size: side of the reconstructed maps (A2C-VN: 42, a 2x2 pooling of 84 px)
    :param hidden_channels: channels of the decoders' intermediate maps
    """

    data_source = DataSource.ROLLOUT

    def __init__(self, context: AuxTaskContext, size: int = 42, hidden_channels: int = 32):
        super().__init__(context)
        self.size = size
        channels, side, _ = context.feature_shapes.joint_conv
        shapes = context.observation_shapes(self.data_source)
        self.decoders = nn.ModuleDict(
            {key: ConvDecoder(channels, side, shapes[key][0], size, hidden_channels) for key in RECONSTRUCTED_KEYS}
        )

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        features = batch.features.conv.joint_conv
        errors = {}
        for key, decoder in self.decoders.items():
            target = pooled_image(batch.observations[key], self.size)
            if key != "depth":
                target = target / 255.0
            errors[key] = masked_mean((decoder(features) - target) ** 2, batch.mask)
        loss = sum(errors.values())
        return AuxLoss(loss, {f"reconstruction_{key}": error.item() for key, error in errors.items()})
