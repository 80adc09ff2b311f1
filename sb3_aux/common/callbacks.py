"""Callbacks for training on the navigation environments."""

from __future__ import annotations

import math
import weakref
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_aux.common import resume
from sb3_aux.common.checks import check_count, check_number


def _apply_complexity(callback: BaseCallback, tau: float) -> None:
    """Set tau on every training environment (see docs/ENVIRONMENTS.md) and log it."""
    callback.training_env.env_method("set_complexity", tau)
    callback.logger.record("curriculum/complexity", tau)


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
        try:
            check_number("start", start, 0, 1)
            check_number("end", end, 0, 1)
            check_number("ramp_start_frames", ramp_start_frames, 0)
            if ramp_end_frames is not None:  # an end before the start would make tau jump to ``end`` there
                check_number("ramp_end_frames", ramp_end_frames, ramp_start_frames)
        except ValueError as error:
            raise ValueError(f"CurriculumCallback: {error}") from error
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
        _apply_complexity(self, self.complexity(self.num_timesteps))

    def _on_step(self) -> bool:
        return True


class SuccessGatedCurriculumCallback(BaseCallback):
    """Raises the complexity tau only once the learner succeeds at the current one.

    A fixed ramp outpaces a learner that is slower than expected; this curriculum waits for it.
    tau starts at ``start``. Once ``window`` training episodes that began at the current tau
    have finished, and at least ``threshold`` of them succeeded (``info["is_success"]``, which the
    environment must report at every episode end), tau rises by ``step`` (at most to ``end``) and
    the count starts again. An episode under way when tau changes began at the old tau, so it is
    not counted. tau is applied before each rollout and logged as ``curriculum/complexity``;
    ``curriculum/success_rate`` is the success rate of the episodes counted so far at the current
    tau.

    The callback is not saved with the model (a run continued with ``-i`` starts again at
    ``start``); a resume checkpoint carries its state (:meth:`state_dict`).

    :param start: complexity at the beginning, in (0, 1]
    :param end: the highest complexity, in [start, 1]
    :param step: how much tau rises each time the gate opens (> 0)
    :param threshold: training success rate that opens the gate, in (0, 1]
    :param window: episodes at the current tau that the success rate is taken over (>= 1)
    :param hold_until: a first phase held at ``start``, as a fraction of the run's frames
        (``total_timesteps`` of its ``learn`` call, counted from the run's start), in [0, 1): the gate
        stays shut and the deadline's ramp waits until then, so the learner masters the easiest
        tasks before any rise
    :param full_difficulty_by: a deadline, as a fraction of the run's frames (counted as for
        ``hold_until``), in (``hold_until``, 1]: tau rises at least as fast as a linear ramp from
        ``start`` at the end of the hold to ``end`` at that fraction (on the grid of ``step``),
        whatever the success rate, so that a learner the gate would hold trains on the full task for
        the rest of the run; None: tau rises only when the gate opens
    :param augment_last: one more level after ``end``: the environments show the images as stored
        (``set_augment(False)``, ``VisNav-Real-v0``) until the gate opens at ``end``, augmented ones
        after (logged as ``augmentation/on``); the learner masters each difficulty on clean images
        before it must see through A2C-VN's augmentation
    :param augment_by: with ``augment_last``, a deadline for that level, as a fraction of the run's
        frames (counted as for ``hold_until``): the images are augmented from then on even where the
        gate has not opened at ``end`` (a task whose training success stays below ``threshold``);
        None: only once it opens
    """

    def __init__(
        self,
        start: float = 0.1,
        end: float = 1.0,
        step: float = 0.1,
        threshold: float = 0.4,
        window: int = 500,
        hold_until: float = 0.0,
        full_difficulty_by: float | None = None,
        augment_last: bool = False,
        augment_by: float | None = None,
        verbose: int = 0,
    ):
        super().__init__(verbose)
        try:  # types, NaN and ranges first: a string or NaN would pass or break the comparisons below
            for name, value in (("start", start), ("end", end), ("step", step), ("threshold", threshold)):
                check_number(name, value, 0, 1 if name != "step" else None)
            check_count("window", window)
            check_number("hold_until", hold_until, 0, 1)
            if full_difficulty_by is not None:
                check_number("full_difficulty_by", full_difficulty_by, 0, 1)
            if augment_by is not None:
                check_number("augment_by", augment_by, 0, 1)
        except ValueError as error:
            raise ValueError(f"SuccessGatedCurriculumCallback: {error}") from None
        # Past the ranges checked above: what 0 (or start above end) cannot be.
        if not 0.0 < start <= end <= 1.0:
            raise ValueError(f"SuccessGatedCurriculumCallback needs 0 < start <= end <= 1, got start={start}, end={end}")
        if step == 0.0:
            raise ValueError(f"SuccessGatedCurriculumCallback: step must be > 0, got {step}")
        if threshold == 0.0:
            raise ValueError(f"SuccessGatedCurriculumCallback: threshold must lie in (0, 1], got {threshold}")
        if hold_until == 1.0:
            raise ValueError("SuccessGatedCurriculumCallback: hold_until is a fraction of the run's frames in [0, 1) "
                             "(1 would hold tau at start for the whole run); got 1")
        if full_difficulty_by is not None and full_difficulty_by <= hold_until:
            raise ValueError(f"SuccessGatedCurriculumCallback: full_difficulty_by is a fraction of the run's frames in "
                             f"(hold_until, 1] = ({hold_until:g}, 1], or None for no deadline; got {full_difficulty_by}")
        self.hold_until = hold_until
        self.full_difficulty_by = full_difficulty_by
        self._hold_frames = 0.0  # hold_until and full_difficulty_by of this learn call's total frames
        self._deadline_frames: float | None = None
        if augment_by is not None and not augment_last:
            raise ValueError("SuccessGatedCurriculumCallback: augment_by is the deadline of augment_last's level; "
                             "give augment_last=True or leave augment_by None")
        self.augment_last = augment_last
        self.augment_by = augment_by
        self._augment_frames: float | None = None
        self.augmenting = False
        """Whether the gate has opened at ``end`` or ``augment_by`` has come (with ``augment_last``: the images are
        augmented)."""
        self.start = self.tau = start
        self.end = end
        self.step = step
        self.threshold = threshold
        self.successes: deque[bool] = deque(maxlen=window)
        self.raised_at: list[tuple[int, float]] = []
        """(frames, new tau) of every rise, for reports."""
        self._counts: np.ndarray | None = None  # per env: does its current episode count?

    def _init_callback(self) -> None:
        if self.augment_last and not self.training_env.has_attr("set_augment"):
            raise ValueError("SuccessGatedCurriculumCallback(augment_last=True) switches the environments' set_augment(), "
                             "which these lack: it is for VisNav-Real-v0 (the dataset env); leave augment_last False")

    def _on_training_start(self) -> None:
        if self._counts is None or len(self._counts) != self.training_env.num_envs:  # else restored by load_state_dict
            self._counts = np.zeros(self.training_env.num_envs, dtype=bool)
        # SB3's total_timesteps counts from the run's start, also when resumed.
        self._hold_frames = self.hold_until * self.locals["total_timesteps"]
        if self.full_difficulty_by is not None:
            self._deadline_frames = self.full_difficulty_by * self.locals["total_timesteps"]
        if self.augment_by is not None:
            self._augment_frames = self.augment_by * self.locals["total_timesteps"]

    def state_dict(self) -> dict[str, Any]:
        """tau, the episodes counted at it, its rises, which environments' episodes count, and whether
        the images are augmented."""
        return {"tau": self.tau, "successes": list(self.successes), "raised_at": list(self.raised_at),
                "counts": None if self._counts is None else self._counts.copy(), "augmenting": self.augmenting}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.augmenting = state.get("augmenting", False)
        self.tau = state["tau"]
        self.successes.clear()
        self.successes.extend(state["successes"])
        self.raised_at = list(state["raised_at"])
        self._counts = None if state["counts"] is None else state["counts"].copy()

    def _on_rollout_start(self) -> None:
        gate_open = (self.num_timesteps >= self._hold_frames and len(self.successes) == self.successes.maxlen
                     and np.mean(self.successes) >= self.threshold)
        # Rounding keeps repeated float steps on the decimal grid: 0.6 + 4 x 0.1 would miss 1.0 by 1e-16.
        raised = min(round(self.tau + self.step, 10), self.end) if gate_open else self.tau
        if self._deadline_frames is not None:
            levels = math.ceil((self.end - self.start) / self.step - 1e-9)  # the rises from start to end
            ramp = (self.num_timesteps - self._hold_frames) / (self._deadline_frames - self._hold_frames)
            due = int(levels * min(1.0, max(0.0, ramp)) + 1e-9)
            raised = max(raised, min(round(self.start + due * self.step, 10), self.end))
        if raised > self.tau:
            self.tau = raised
            self.raised_at.append((self.num_timesteps, self.tau))
            self.successes.clear()
            self._counts[:] = False
            if self.verbose:
                print(f"curriculum: complexity {self.tau:g} at {self.num_timesteps} frames")
        elif gate_open and not self.augmenting:  # mastered at end: the last level
            self.augmenting = True
            if self.augment_last and self.verbose:
                print(f"curriculum: augmented images from {self.num_timesteps} frames")
        if not self.augmenting and self._augment_frames is not None and self.num_timesteps >= self._augment_frames:
            self.augmenting = True  # the last level's deadline, mastered or not
            if self.verbose:
                print(f"curriculum: augmented images from {self.num_timesteps} frames (augment_by)")
        _apply_complexity(self, self.tau)
        if self.augment_last:
            self.training_env.env_method("set_augment", self.augmenting)
            self.logger.record("augmentation/on", float(self.augmenting))

    def _on_step(self) -> bool:
        for env_index in np.flatnonzero(self.locals["dones"]):
            info = self.locals["infos"][env_index]
            if "is_success" not in info:
                # Counting a missing flag as failure would hold tau at start for the whole run, unnoticed.
                raise ValueError(
                    f"SuccessGatedCurriculumCallback needs info['is_success'] when an episode ends, but environment "
                    f"{env_index} gave {sorted(info)}: report success from the environment (the sb3-aux envs do) "
                    "or use CurriculumCallback, which does not need it"
                )
            if self._counts[env_index]:
                self.successes.append(bool(info["is_success"]))
            self._counts[env_index] = True  # its next episode begins at the current tau
        return True

    def _on_rollout_end(self) -> None:
        if self.successes:
            self.logger.record("curriculum/success_rate", float(np.mean(self.successes)))


class AugmentationScheduleCallback(BaseCallback):
    """Shows the environments the images as stored for a first phase, then augmented ones: before
    every rollout it calls their ``set_augment(num_timesteps >= start_frames)`` (``VisNav-Real-v0``,
    docs/ENVIRONMENTS.md) and logs ``augmentation/on``. The switch follows from the frame count
    alone, so a resumed run switches at the same frame.

    :param start_frames: frames (``model.num_timesteps``) from which images are augmented
    """

    def __init__(self, start_frames: int, verbose: int = 0):
        super().__init__(verbose)
        try:
            check_number("start_frames", start_frames, 0)
        except ValueError as error:
            raise ValueError(f"AugmentationScheduleCallback: {error}") from error
        self.start_frames = start_frames

    def _init_callback(self) -> None:
        if not self.training_env.has_attr("set_augment"):
            raise ValueError("AugmentationScheduleCallback switches the environments' set_augment(), which these "
                             "lack: it is for VisNav-Real-v0 (the dataset env); leave it out for other environments")

    def _on_rollout_start(self) -> None:
        augment = self.num_timesteps >= self.start_frames
        self.training_env.env_method("set_augment", augment)
        self.logger.record("augmentation/on", float(augment))

    def _on_step(self) -> bool:
        return True


DEFAULT_RESUME_CHECKPOINT_FRAMES = 250_000
"""How often ``sb3-aux train`` writes a resume checkpoint (the rl-zoo3 key ``resume_checkpoint_frames``)."""


class ResumeCheckpointCallback(BaseCallback):
    """Writes a resume checkpoint of an :class:`~sb3_aux.aux_a2c.AuxA2C` run every ``save_freq`` frames,
    into ``run_folder/resume/<frames>/``, and then deletes the older ones (one checkpoint, with the
    replay, is kept). It saves between an update and the next rollout, the first time the frame count
    has passed a multiple of ``save_freq``: the same frames in a run resumed from one of them.

    :meth:`request_stop` (``sb3-aux train`` calls it on SIGTERM, through :func:`stop_at_next_checkpoint`)
    makes it write one more checkpoint after the update under way and end the ``learn`` call there,
    so that a resumed run loses none of the frames since the last periodic one.

    :param run_folder: the run's folder (rl-zoo3's ``<log>/<algo>/<env>_<id>``)
    :param save_freq: frames between checkpoints (summed over environments)
    :param callbacks: the run's other callbacks, whose ``state_dict()`` each checkpoint carries
    :param metadata: JSON-able values written into each ``checkpoint.json``
    """

    def __init__(self, run_folder: str | Path, save_freq: int = DEFAULT_RESUME_CHECKPOINT_FRAMES,
                 callbacks: Sequence[BaseCallback] = (), metadata: dict[str, Any] | None = None, verbose: int = 0):
        super().__init__(verbose)
        check_count("resume checkpoint frames (save_freq)", save_freq)
        self.run_folder = Path(run_folder)
        self.save_freq = save_freq
        self.callbacks = list(callbacks)
        self.metadata = dict(metadata or {})
        self._saved_index = 0
        self._stop_requested = False
        self._stopping = False

    def _init_callback(self) -> None:
        if not hasattr(self.model, "save_checkpoint"):
            raise TypeError(f"ResumeCheckpointCallback needs an AuxA2C model, got {type(self.model).__name__}")
        self._saved_index = self.num_timesteps // self.save_freq
        resume.env_states(self.training_env)  # refuses, now rather than at the first checkpoint, what it cannot carry

    def request_stop(self) -> None:
        """Write a checkpoint after the update under way (at the next rollout's start), then end training."""
        self._stop_requested = True

    def _on_training_start(self) -> None:
        _TRAINING_CHECKPOINTERS.add(self)

    def _on_training_end(self) -> None:
        _TRAINING_CHECKPOINTERS.discard(self)

    def _on_rollout_start(self) -> None:
        index = self.num_timesteps // self.save_freq
        folder = resume.checkpoint_folder(self.run_folder, self.num_timesteps)
        # A stop asked for before the first rollout of a resumed run has its checkpoint already.
        if index > self._saved_index or (self._stop_requested and not (folder / resume.MARKER).is_file()):
            self._saved_index = index
            folder = self.model.save_checkpoint(folder, callbacks=self.callbacks, metadata=self.metadata)
            resume.remove_other_checkpoints(self.run_folder, folder)
            if self.verbose:
                print(f"resume checkpoint at {self.num_timesteps} frames: {folder}")
        self._stopping = self._stop_requested

    def _on_step(self) -> bool:
        # False ends learn() before this rollout trains: the run stops at the checkpoint just written.
        return not self._stopping


_TRAINING_CHECKPOINTERS: weakref.WeakSet[ResumeCheckpointCallback] = weakref.WeakSet()
"""The :class:`ResumeCheckpointCallback` objects of the ``learn`` calls under way in this process."""


def stop_at_next_checkpoint() -> bool:
    """Ask every ``learn`` call under way with a :class:`ResumeCheckpointCallback` to write a resume
    checkpoint after its current update and stop there; False when there is none (nothing will stop)."""
    checkpointers = list(_TRAINING_CHECKPOINTERS)
    for checkpointer in checkpointers:
        checkpointer.request_stop()
    return bool(checkpointers)
