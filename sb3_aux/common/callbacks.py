"""Callbacks for training on the navigation environments."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback


class CurriculumCallback(BaseCallback):
    """Moves the environments' complexity tau linearly with the frames trained (paper: 0.3 -> 1.0).

    tau stays at ``start`` until ``ramp_start_frames``, rises linearly to ``end`` at
    ``ramp_end_frames`` and stays there. Before every rollout it calls the environments'
    ``set_complexity(tau)`` (see docs/ENVIRONMENTS.md) and logs ``curriculum/complexity``.

    :param start: complexity at the beginning
    :param end: complexity at the end of the ramp
    :param ramp_start_frames: frames (``model.num_timesteps``) at which the ramp begins
    :param ramp_end_frames: frames at which ``end`` is reached; None: the end of the
        ``learn`` call's budget
    """

    def __init__(
        self,
        start: float = 0.3,
        end: float = 1.0,
        ramp_start_frames: int = 0,
        ramp_end_frames: int | None = None,
        verbose: int = 0,
    ):
        super().__init__(verbose)
        self.start = start
        self.end = end
        self.ramp_start_frames = ramp_start_frames
        self.ramp_end_frames = ramp_end_frames

    def complexity(self, frames: int) -> float:
        """tau after ``frames`` frames."""
        ramp_end = self.model._total_timesteps if self.ramp_end_frames is None else self.ramp_end_frames
        span = max(ramp_end - self.ramp_start_frames, 1)
        progress = min(max((frames - self.ramp_start_frames) / span, 0.0), 1.0)
        return self.start + progress * (self.end - self.start)

    def _on_rollout_start(self) -> None:
        tau = self.complexity(self.num_timesteps)
        self.training_env.env_method("set_complexity", tau)
        self.logger.record("curriculum/complexity", tau)

    def _on_step(self) -> bool:
        return True
