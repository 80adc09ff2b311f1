"""Pixel control (UNREAL): learn to change the pixels, with a correct dueling deconv Q head."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_aux.aux_tasks.base import AuxBatch, AuxLoss, AuxTask, AuxTaskContext, DataSource, register_aux_task
from sb3_aux.common.checks import check_count, check_number
from sb3_aux.common.torch_layers import ConvDecoder, n_step_returns

if TYPE_CHECKING:
    from sb3_aux.aux_a2c.policies import NavPolicy


def pixel_change_rewards(frames: th.Tensor, cell_size: int, crop: int) -> th.Tensor:
    """Pseudo-rewards: mean absolute change of consecutive frames per cell, of pixels in [0, 1].

    The differences are taken in 16-bit integers and scaled once, after the pooling: converting
    the frames to floats first took three times as long, for the same values to float precision.

    :param frames: (B, T, C, H, W) uint8 images
    :param cell_size: side of a cell, in pixels
    :param crop: pixels removed on every border before pooling (UNREAL: 84 -> 80)
    :return: (B, T-1, (H - 2 crop) / cell_size, (W - 2 crop) / cell_size) in [0, 1]
    """
    cropped = frames[..., crop : frames.shape[-2] - crop, crop : frames.shape[-1] - crop].to(th.int16)
    change = (cropped[:, 1:] - cropped[:, :-1]).abs_().sum(dim=2, dtype=th.float32)  # summed over channels
    batch, steps, height, width = change.shape
    pooled = F.avg_pool2d(change.reshape(batch * steps, 1, height, width), cell_size).div_(255.0 * frames.shape[2])
    return pooled.reshape(batch, steps, *pooled.shape[-2:])


HEAD_MAP_SIDE = 9
"""Side of the map the pixel-control head decodes its Q values from (A2C-VN: 32 x 9 x 9)."""


class DuelingDeconvHead(nn.Module):
    """LSTM output -> per-cell, per-action Q values, ``Q = V + A - mean_a A``.

    One deconv stack outputs 1 value channel and n_actions advantage channels (A2C-VN
    averaged over a single channel, which made its "dueling" form an identity).

    :param in_features: LSTM output size
    :param n_actions: number of actions
    :param out_size: side of the cell grid
    :param hidden_channels: channels of the map the FC layer is reshaped into
    :param hidden_size: side of that map (A2C-VN: 32 x 9 x 9)
    """

    def __init__(self, in_features: int, n_actions: int, out_size: int, hidden_channels: int = 32,
                 hidden_size: int = HEAD_MAP_SIDE):
        super().__init__()
        self.hidden_shape = (hidden_channels, hidden_size, hidden_size)
        self.fc = nn.Sequential(nn.Linear(in_features, hidden_channels * hidden_size * hidden_size), nn.ReLU())
        self.decoder = ConvDecoder(hidden_channels, hidden_size, 1 + n_actions, out_size)

    def value_and_advantage(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """(N, in_features) -> values (N, 1, s, s) and advantages (N, n_actions, s, s)."""
        out = self.decoder(self.fc(features).reshape(-1, *self.hidden_shape))
        return out[:, :1], out[:, 1:]

    def forward(self, features: th.Tensor) -> th.Tensor:
        """(N, in_features) -> (N, n_actions, out_size, out_size) Q values."""
        value, advantage = self.value_and_advantage(features)
        return value + advantage - advantage.mean(dim=1, keepdim=True)


@register_aux_task("pixel_control")
class PixelControl(AuxTask):
    """On rows 0..L-1 of a replay sequence (one episode): Q(s_t, a_t) per cell regressed (MSE)
    on n-step targets of the pixel-change pseudo-rewards, bootstrapped by ``max_a Q`` at row L-1.

    :param gamma: pseudo-reward discount (UNREAL and A2C-VN: 0.9; Table 1's "4" is garbled)
    :param cell_size: downsize factor of the cells (Table 1: 4)
    :param crop: border pixels dropped before pooling
    """

    data_source = DataSource.REPLAY

    def __init__(self, context: AuxTaskContext, gamma: float = 0.9, cell_size: int = 4, crop: int = 2):
        super().__init__(context)
        check_number("gamma", gamma, 0, 1)
        check_count("cell_size", cell_size)
        check_count("crop", crop, minimum=0)
        self.gamma = gamma
        self.cell_size = cell_size
        self.crop = crop
        height = context.observation_shapes(self.data_source)["image"][1]
        cells = (height - 2 * crop) // cell_size
        if cells < HEAD_MAP_SIDE:
            largest_cell = (height - 2 * crop) // HEAD_MAP_SIDE
            fix = (f"give a cell_size <= {largest_cell} or a smaller crop" if largest_cell >= 1
                   else f"give images of at least {2 * crop + HEAD_MAP_SIDE}x{2 * crop + HEAD_MAP_SIDE} or a smaller crop")
            raise ValueError(
                f"crop={crop} and cell_size={cell_size} give a {cells}x{cells} grid of cells on the {height}x{height} "
                f"image, smaller than the {HEAD_MAP_SIDE}x{HEAD_MAP_SIDE} map its Q values are decoded from; {fix}"
            )
        self.head = DuelingDeconvHead(context.feature_shapes.lstm, context.n_actions, cells)

    def loss(self, batch: AuxBatch, policy: NavPolicy) -> AuxLoss:
        episode_rows = batch.seq_len - 1
        frames = batch.sequences(batch.observations["image"])[:, :episode_rows]
        pseudo_rewards = pixel_change_rewards(frames, self.cell_size, self.crop)  # (n_seq, L-1, h, w)
        q_values = batch.sequences(self.head(batch.features.lstm))[:, :episode_rows]  # (n_seq, L, A, h, w)
        bootstrap = q_values[:, -1].detach().max(dim=1).values
        no_dones = th.zeros(pseudo_rewards.shape[:2], device=pseudo_rewards.device)
        targets = n_step_returns(pseudo_rewards, no_dones, bootstrap, self.gamma)
        actions = batch.sequences(batch.actions)[:, : episode_rows - 1]
        index = actions[:, :, None, None, None].expand(-1, -1, 1, *q_values.shape[-2:])
        taken = q_values[:, :-1].gather(2, index).squeeze(2)
        return AuxLoss(F.mse_loss(taken, targets))
