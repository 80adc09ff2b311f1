"""Uncertainty weighting (Kendall et al. 2018, "Multi-task learning using uncertainty to weigh losses
for scene geometry and semantics"): each task's weight is learned with the network.

Task i has a learned log-variance ``s_i`` (from 0); its term of the loss is
``exp(-s_i) * weight_i * loss_i + s_i``, so its effective weight ``weight_i * exp(-s_i)`` falls
where its loss stays large (an uncertain task) and rises where it is small; at the optimum
``exp(-s_i) * weight_i * loss_i = 1``. The configured weights are the starting point, and ``s_i``
is clamped so that a weight moves at most ``max_factor`` times either way (a loss near 0 would
otherwise drive its weight without bound). The actor-critic loss keeps its weight of 1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch as th
from torch import nn

from sb3_aux.aux_weighting.base import AuxWeighting, WeightedLosses, register_aux_weighting
from sb3_aux.common.checks import check_number


@register_aux_weighting("uncertainty")
class UncertaintyWeighting(AuxWeighting):
    """:param max_factor: how far each weight may move from its configured value, as a factor (> 1)"""

    def __init__(self, weights: dict[str, float], max_factor: float = 10.0):
        super().__init__(weights)
        check_number("max_factor", max_factor, 1.0)
        if max_factor == 1.0:
            raise ValueError("max_factor must be > 1 (1 would hold every weight at its configured value: "
                             "use aux_weighting 'fixed')")
        self.max_factor = max_factor
        self.log_variances = nn.Parameter(th.zeros(len(weights)))
        """(n_tasks,) ``s_i`` in the order of ``weights``, trained by the learner's optimizer."""

    def combine(self, a2c_loss: th.Tensor, losses: dict[str, th.Tensor], trunk: Sequence[nn.Parameter],
                n_updates: int) -> WeightedLosses:
        bound = math.log(self.max_factor)
        log_variances = self.log_variances.clamp(-bound, bound)
        factors = th.exp(-log_variances.detach()).tolist()  # one device-to-host copy for the logged weights
        terms, weights = {}, {}
        for name, loss in losses.items():
            s = log_variances[self.task_index[name]]
            terms[name] = th.exp(-s) * (self.weights[name] * loss) + s
            weights[name] = self.weights[name] * factors[self.task_index[name]]
        return WeightedLosses(a2c_loss + sum(terms.values()), terms, weights)
