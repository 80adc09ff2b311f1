"""A2C-VN's "deconv" reconstruction: observation RGB, goal RGB and depth from the conv features."""

from __future__ import annotations

from typing import TYPE_CHECKING

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.torch_layers import ConvDecoder, pooled_image, pooled_side

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy

RECONSTRUCTED_KEYS = ("image", "goal", "depth")


@register_aux_task("reconstruction")
class Reconstruction(AuxTask):
    """One decoder on the joint conv features of the rollout rows predicts the observation
    RGB, the goal RGB and the depth as stacked channels; the loss is the sum of the three
    MSEs against area-pooled targets (images in [0, 1], depth in metres).

    :param size: side of the reconstructed maps; by default the observation's side pooled 4x4
        (21 at 84 px; A2C-VN used 42, about 4x the decoder cost on CPU)
    :param hidden_channels: channels of the decoder's intermediate maps
    """

    data_source = DataSource.ROLLOUT

    def __init__(self, context: AuxTaskContext, size: int | None = None, hidden_channels: int = 16):
        super().__init__(context)
        shapes = context.observation_shapes(self.data_source)
        channels, side, _ = context.feature_shapes.joint_conv
        self.size = pooled_side(shapes["image"], size, side)
        self.target_channels = [shapes[key][0] for key in RECONSTRUCTED_KEYS]
        self.decoder = ConvDecoder(channels, side, sum(self.target_channels), self.size, hidden_channels)

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        predictions = self.decoder(batch.features.conv.joint_conv).split(self.target_channels, dim=1)
        errors = {}
        for key, predicted in zip(RECONSTRUCTED_KEYS, predictions):
            target = pooled_image(batch.observations[key], self.size)
            if key != "depth":
                target = target / 255.0
            errors[key] = ((predicted - target) ** 2).mean()
        loss = sum(errors.values())
        return AuxLoss(loss, {key: error.item() for key, error in errors.items()})
