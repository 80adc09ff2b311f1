"""Weightings of the auxiliary tasks' losses: the base class, the registry and the built-in methods."""

from sb3_aux.aux_weighting.base import (
    AUX_WEIGHTING_REGISTRY,
    AuxWeighting,
    AuxWeightingConfig,
    WeightedLosses,
    build_aux_weighting,
    register_aux_weighting,
    resolve_aux_weighting,
)
from sb3_aux.aux_weighting.fixed import FixedWeighting
from sb3_aux.aux_weighting.gradient_cosine import GradientCosineWeighting, scale_gradient
from sb3_aux.aux_weighting.uncertainty import UncertaintyWeighting

__all__ = [
    "AUX_WEIGHTING_REGISTRY",
    "AuxWeighting",
    "AuxWeightingConfig",
    "FixedWeighting",
    "GradientCosineWeighting",
    "UncertaintyWeighting",
    "WeightedLosses",
    "build_aux_weighting",
    "register_aux_weighting",
    "resolve_aux_weighting",
    "scale_gradient",
]
