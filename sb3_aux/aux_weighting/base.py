"""How the learner weights its auxiliary tasks' losses: the base class and the registry.

Every update the learner has the actor-critic loss and each task's unweighted loss; a weighting
turns them into the update's loss, ``a2c_loss + sum_i term_i``, and reports each task's effective
weight (logged as ``aux_weight/<task>``). ``fixed`` is the paper's ``term_i = weight_i * loss_i``;
adaptive methods change the weights as training goes (docs/AUX_A2C.md, "Weighting the tasks").
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, NamedTuple, TypeVar

import torch as th
from torch import nn

from sb3_aux.aux_tasks.base import AuxBatch
from sb3_aux.common.registry import register_in


class WeightedLosses(NamedTuple):
    """The update's loss and its parts."""

    total: th.Tensor
    """() ``a2c_loss + sum(terms.values())``."""
    terms: dict[str, th.Tensor]
    """() each task's term of the loss (its weighted loss, plus any term of the weighting's own)."""
    weights: dict[str, float]
    """Each task's effective weight: what multiplies its loss's gradient on the shared trunk."""


class AuxWeighting(nn.Module):
    """Base class of the weightings; subclasses implement :meth:`combine`.

    Constructor contract: ``__init__(self, weights: dict[str, float], *, <options>)``, ``weights`` the
    tasks' configured weights (the ``weight`` of each ``aux_tasks`` entry, in the learner's task
    order); the options are what an ``aux_weighting`` config may pass. State that changes in training
    (parameters, buffers) lives in the module, so a saved model and a resume checkpoint carry it.
    """

    name: ClassVar[str] = ""

    def __init__(self, weights: dict[str, float]):
        super().__init__()
        self.weights = dict(weights)
        self.task_index = {name: i for i, name in enumerate(weights)}
        """Each task's position in ``weights``: its entry in a weighting's per-task tensors."""

    def task_batch(self, task: str, batch: AuxBatch) -> AuxBatch:
        """The batch ``task``'s loss is computed on (as given; a weighting may route the trunk's
        gradient through a scale of its own)."""
        return batch

    def combine(self, a2c_loss: th.Tensor, losses: dict[str, th.Tensor], trunk: Sequence[nn.Parameter],
                n_updates: int) -> WeightedLosses:
        """The update's loss from the actor-critic loss and every task's unweighted loss (each a ()
        tensor in the graph); ``trunk`` are the parameters the tasks share with the actor-critic,
        ``n_updates`` the updates made so far."""
        raise NotImplementedError


AUX_WEIGHTING_REGISTRY: dict[str, type[AuxWeighting]] = {}
"""Registered weighting classes by name."""

WeightingT = TypeVar("WeightingT", bound=type[AuxWeighting])


def register_aux_weighting(name: str) -> Callable[[WeightingT], WeightingT]:
    """Class decorator: make an :class:`AuxWeighting` subclass available as ``name``."""
    return register_in(AUX_WEIGHTING_REGISTRY, AuxWeighting, "aux weighting", "register_aux_weighting", name)


AuxWeightingConfig = dict[str, Any]
"""``{"method": name, **options}``, plain data (YAML-expressible)."""


def resolve_aux_weighting(spec: str | dict[str, Any] | None) -> AuxWeightingConfig:
    """``aux_weighting`` as given (a registered name, ``{name: {options}}``, or None for ``fixed``) as
    ``{"method": name, **options}``.

    :raises ValueError: no such weighting, or options it does not take (both named)
    """
    if spec is None:
        spec = "fixed"
    if isinstance(spec, str):
        name, options = spec, {}
    elif isinstance(spec, dict) and len(spec) == 1 and isinstance(next(iter(spec)), str):
        ((name, options),) = spec.items()
        options = {} if options is None else options
    else:
        raise ValueError(f"aux_weighting must be a weighting's name or {{name: {{options}}}}, e.g. "
                         f"{{'gradient_cosine': {{'interval': 10}}}}; got {spec!r}")
    if name not in AUX_WEIGHTING_REGISTRY:
        raise ValueError(f"aux_weighting: unknown method {name!r}; registered: {', '.join(sorted(AUX_WEIGHTING_REGISTRY))}")
    if not isinstance(options, dict):
        raise ValueError(f"aux_weighting {name!r}: options must be a dict, got {options!r}")
    accepted = set(inspect.signature(AUX_WEIGHTING_REGISTRY[name].__init__).parameters) - {"self", "weights"}
    unknown = sorted(set(options) - accepted)
    if unknown:
        raise ValueError(f"aux_weighting {name!r} got unknown option(s) {unknown}; it accepts: "
                         f"{', '.join(sorted(accepted)) or '(none)'}")
    return {"method": name, **copy.deepcopy(options)}


def build_aux_weighting(config: AuxWeightingConfig, weights: dict[str, float]) -> AuxWeighting:
    """The weighting of a resolved config over tasks with these configured weights.

    :raises ValueError: it refuses its options (the message names the weighting)
    """
    options = {key: value for key, value in config.items() if key != "method"}
    try:
        return AUX_WEIGHTING_REGISTRY[config["method"]](weights, **options)
    except ValueError as error:
        raise ValueError(f"aux_weighting {config['method']!r}: {error}") from error
