"""AuxA2C and its NavPolicy."""

from sb3_aux.aux_a2c.aux_a2c import DEFAULT_LEARNING_RATE, PAPER_TRAINING_FRAMES, AuxA2C
from sb3_aux.aux_a2c.policies import NavFeatures, NavFeatureShapes, NavFeaturesExtractor, NavPolicy

__all__ = ["DEFAULT_LEARNING_RATE", "PAPER_TRAINING_FRAMES", "AuxA2C", "NavFeatureShapes", "NavFeatures",
           "NavFeaturesExtractor", "NavPolicy"]
