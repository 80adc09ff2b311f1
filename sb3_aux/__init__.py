"""sb3-aux: Stable-Baselines3 extension for target-driven visual navigation with auxiliary tasks."""

from sb3_aux.registration import register_environments

register_environments()

__all__ = ["register_environments"]
