"""sb3-aux: Stable-Baselines3 extension for target-driven visual navigation with auxiliary tasks."""

from sb3_aux.registration import register_environments

register_environments()

__all__ = ["AuxA2C", "NavPolicy", "register_environments"]

_LAZY_EXPORTS = {"AuxA2C": "sb3_aux.aux_a2c", "NavPolicy": "sb3_aux.aux_a2c"}
"""Imported on first access, so that ``import sb3_aux`` (env registration, subprocess env
workers) does not load torch."""


def __getattr__(name: str):
    if name in _LAZY_EXPORTS:
        import importlib

        return getattr(importlib.import_module(_LAZY_EXPORTS[name]), name)
    raise AttributeError(f"module 'sb3_aux' has no attribute {name!r}")
