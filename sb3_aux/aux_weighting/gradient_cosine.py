"""Gradient-cosine gating (Du et al. 2018, "Adapting auxiliary losses using gradient similarity"):
an auxiliary task's gradient reaches the shared trunk only as far as it points the way the main
task's does.

Every ``interval`` updates the gate of task i becomes ``max(0, cos(g_main, g_i))``, the cosine of the
actor-critic loss's and the task's unweighted loss's gradients over the trunk's parameters (the
weighted variant of the paper; ``binary=True`` gives its 0/1 variant, ``cos >= 0``). The trunk then
receives ``gate_i * weight_i * grad(loss_i)``; the task's own head is always trained at
``weight_i``, so that it keeps up while gated off and a gate can reopen.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch as th
from torch import nn

from sb3_aux.aux_tasks.base import AuxBatch
from sb3_aux.aux_weighting.base import AuxWeighting, WeightedLosses, register_aux_weighting
from sb3_aux.common.checks import check_count


class _ScaleGradient(th.autograd.Function):
    """Identity forward; backward multiplies the gradient by ``factor`` (a () tensor read at backward
    time, so it can be set after the graph is built)."""

    @staticmethod
    def forward(ctx: Any, tensor: th.Tensor, factor: th.Tensor) -> th.Tensor:
        ctx.factor = factor
        return tensor.view_as(tensor)

    @staticmethod
    def backward(ctx: Any, grad: th.Tensor) -> tuple[th.Tensor, None]:
        return grad * ctx.factor, None


def scale_gradient(tensor: th.Tensor, factor: th.Tensor) -> th.Tensor:
    """``tensor``, with the gradient that flows back through it multiplied by ``factor`` (a () tensor)."""
    return _ScaleGradient.apply(tensor, factor)


def _scaled(value: Any, factor: th.Tensor) -> Any:
    """``value`` (a tensor or nested tuples of them) with every float tensor that carries a gradient scaled."""
    if isinstance(value, th.Tensor):
        return scale_gradient(value, factor) if value.requires_grad else value
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return type(value)(*(_scaled(item, factor) for item in value))
    if isinstance(value, tuple):
        return tuple(_scaled(item, factor) for item in value)
    return value


def _flat_gradient(loss: th.Tensor, trunk: Sequence[nn.Parameter]) -> th.Tensor:
    grads = th.autograd.grad(loss, trunk, retain_graph=True, allow_unused=True)
    return th.cat([(th.zeros_like(p) if g is None else g).flatten() for g, p in zip(grads, trunk)])


@register_aux_weighting("gradient_cosine")
class GradientCosineWeighting(AuxWeighting):
    """:param interval: updates between two measurements of the cosines (each costs one backward pass
        through the trunk per task and one for the actor-critic loss); the gates hold in between
    :param binary: gates of 1 where the cosine is >= 0 and 0 elsewhere, instead of ``max(0, cos)``
    """

    def __init__(self, weights: dict[str, float], interval: int = 10, binary: bool = False):
        super().__init__(weights)
        check_count("interval", interval)
        if not isinstance(binary, bool):
            raise ValueError(f"binary must be True or False, got {binary!r}")
        self.interval = interval
        self.binary = binary
        self.register_buffer("gates", th.ones(len(weights)))
        """(n_tasks,) each task's gate on the trunk, in the order of ``weights``; a resume carries them."""

    def task_batch(self, task: str, batch: AuxBatch) -> AuxBatch:
        return batch._replace(features=_scaled(batch.features, self.gates[self.task_index[task]]))

    def combine(self, a2c_loss: th.Tensor, losses: dict[str, th.Tensor], trunk: Sequence[nn.Parameter],
                n_updates: int) -> WeightedLosses:
        if n_updates % self.interval == 0 and losses:
            self.gates.fill_(1.0)  # the tasks' own gradients, unscaled, for the cosines
            main = _flat_gradient(a2c_loss, trunk)
            for name, loss in losses.items():
                cosine = th.nn.functional.cosine_similarity(main, _flat_gradient(loss, trunk), dim=0, eps=1e-12)
                gate = (cosine >= 0).float() if self.binary else cosine.clamp(min=0.0)
                self.gates[self.task_index[name]] = gate.detach()
        terms = {name: self.weights[name] * loss for name, loss in losses.items()}
        gates = self.gates.tolist()  # one device-to-host copy for every task's logged weight
        weights = {name: self.weights[name] * gates[self.task_index[name]] for name in losses}
        return WeightedLosses(a2c_loss + sum(terms.values()), terms, weights)
