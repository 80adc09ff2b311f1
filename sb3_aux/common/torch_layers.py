"""Torch helpers shared by the policy and the auxiliary heads."""

from __future__ import annotations

import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_aux.common.checks import check_count


TARGET_POOLING = 4
"""Area pooling of the image-sized regression targets (84 px -> 21x21): cheap heads, same detail as the convs'."""


def conv_output_shape(module: nn.Module, input_shape: tuple[int, ...]) -> tuple[int, ...]:
    """Shape (without batch) of ``module``'s output for one input of ``input_shape``.

    Found by running a zero tensor through it, so it stays right whatever the layers are.
    """
    with th.no_grad():
        return tuple(module(th.zeros(1, *input_shape)).shape[1:])


class ConvDecoder(nn.Module):
    """Decoder from a square feature map to a square output map.

    Each stride-2 transposed conv (kernel 4, padding 1) exactly doubles the side while
    doubling stays within ``out_size``; a last stride-1 transposed conv with kernel
    ``out_size - side + 1`` lands on ``out_size`` exactly, so any target size (20, 21, 42,
    84, ...) is reached without cropping or interpolation. When no doubling fits, a 3x3 conv
    comes first, so that the decoder is never a single linear layer. Several targets share one decoder by stacking their channels, which costs
    little more than one.

    :param in_channels: channels of the input map (B, in_channels, in_size, in_size)
    :param in_size: side of the input map
    :param out_channels: channels of the output map (B, out_channels, out_size, out_size)
    :param out_size: side of the output map, at least ``in_size``
    :param hidden_channels: channels of the intermediate maps
    """

    def __init__(self, in_channels: int, in_size: int, out_channels: int, out_size: int, hidden_channels: int = 16):
        super().__init__()
        check_count("hidden_channels", hidden_channels)
        if out_size < in_size:
            raise ValueError(f"ConvDecoder cannot shrink a {in_size}x{in_size} map to {out_size}x{out_size}")
        layers: list[nn.Module] = []
        side, channels = in_size, in_channels
        if 2 * side > out_size:
            layers += [nn.Conv2d(channels, hidden_channels, kernel_size=3, padding=1), nn.ReLU()]
            channels = hidden_channels
        while 2 * side <= out_size:
            layers += [nn.ConvTranspose2d(channels, hidden_channels, kernel_size=4, stride=2, padding=1), nn.ReLU()]
            side, channels = 2 * side, hidden_channels
        layers.append(nn.ConvTranspose2d(channels, out_channels, kernel_size=out_size - side + 1))
        self.net = nn.Sequential(*layers)

    def forward(self, features: th.Tensor) -> th.Tensor:
        """(B, in_channels, in_size, in_size) -> (B, out_channels, out_size, out_size)."""
        return self.net(features)


def n_step_returns(rewards: th.Tensor, dones: th.Tensor, bootstrap: th.Tensor, gamma: float) -> th.Tensor:
    """Discounted n-step returns along the time axis of batch-first sequences.

    ``R_t = r_t + gamma * (1 - done_t) * R_{t+1}``, with ``R_T = bootstrap``: a done step keeps
    its own reward and cuts everything after it off.

    :param rewards: (B, T, *extra) reward of each step (extra dims, e.g. pixel-control cells,
        broadcast through)
    :param dones: (B, T) 1 where the episode ended after step t
    :param bootstrap: (B, *extra) value of the state after the last step
    :param gamma: discount
    :return: (B, T, *extra) returns
    """
    continues = (1.0 - dones.float()).reshape(*dones.shape, *([1] * (rewards.dim() - 2)))
    running = bootstrap
    returns = []
    for t in reversed(range(rewards.shape[1])):
        running = rewards[:, t] + gamma * continues[:, t] * running
        returns.append(running)
    return th.stack(returns[::-1], dim=1)


def pooled_side(image_shape: tuple[int, ...], size: int | None, map_side: int) -> int:
    """``size``, or by default the side of a (C, H, W) image pooled by :data:`TARGET_POOLING`: the
    side of a target that a :class:`ConvDecoder` reaches from a ``map_side`` x ``map_side`` conv map.

    :raises ValueError: ``size`` is below ``map_side`` (the decoder only grows a map). The default
        never is with NavPolicy's convs: the first (stride 4, no padding) already maps a side S
        to S // 4 - 1.
    """
    default = image_shape[-1] // TARGET_POOLING
    if size is not None and size < map_side:
        raise ValueError(
            f"size={size} is below the {map_side}x{map_side} conv map the target is decoded from; "
            f"give a size >= {map_side}, or leave size out for the image pooled "
            f"{TARGET_POOLING}x{TARGET_POOLING} ({default}x{default})"
        )
    return default if size is None else size


def pooled_image(image: th.Tensor, size: int) -> th.Tensor:
    """(N, C, H, W) image or depth -> (N, C, size, size) by area averaging; a regression target."""
    return F.adaptive_avg_pool2d(image.float(), size)
