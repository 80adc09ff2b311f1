"""Fixed weights (the paper's and every navigation codebase's): ``a2c_loss + sum_i weight_i * loss_i``."""

from __future__ import annotations

from collections.abc import Sequence

import torch as th
from torch import nn

from sb3_aux.aux_weighting.base import AuxWeighting, WeightedLosses, register_aux_weighting


@register_aux_weighting("fixed")
class FixedWeighting(AuxWeighting):
    """Each task's loss times its configured weight, throughout."""

    def combine(self, a2c_loss: th.Tensor, losses: dict[str, th.Tensor], trunk: Sequence[nn.Parameter],
                n_updates: int) -> WeightedLosses:
        terms = {name: self.weights[name] * loss for name, loss in losses.items()}
        return WeightedLosses(a2c_loss + sum(terms.values()), terms, dict(self.weights))
