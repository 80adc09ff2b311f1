"""The schedules over the environments: complexity tau (the paper's fixed ramp, the success gate) and augmentation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from aux_helpers import room_dataset, room_env_kwargs, small_learner  # noqa: F401
from stable_baselines3 import A2C
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.common import AugmentationScheduleCallback, CurriculumCallback, SuccessGatedCurriculumCallback
from sb3_aux.envs.agents import RandomAgent, ShortestPathAgent


def test_curriculum_moves_and_logs_complexity(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", curriculum=None, augmentation_start=None)
    curriculum = CurriculumCallback(start=0.3, end=1.0, ramp_start_frames=20, ramp_end_frames=80)
    model.learn(100, callback=curriculum)
    assert curriculum.complexity(0) == pytest.approx(0.3) and curriculum.complexity(20) == pytest.approx(0.3)
    assert curriculum.complexity(50) == pytest.approx(0.65) and curriculum.complexity(500) == pytest.approx(1.0)
    last_rollout_start = model.num_timesteps - model.n_envs * model.n_steps
    assert model.env.get_attr("complexity") == [pytest.approx(curriculum.complexity(last_rollout_start))] * 2
    assert model.logger.name_to_value["curriculum/complexity"] == pytest.approx(curriculum.complexity(last_rollout_start))



def _drive(model: AuxA2C, callback: SuccessGatedCurriculumCallback, agent, steps: int,
           total_timesteps: int | None = None) -> list[tuple[float, int]]:
    """Step ``model.env`` with ``agent`` through the callback's hooks as a rollout collection calls
    them, counting the frames on the model, in a run of ``total_timesteps`` frames (default: the
    steps taken); returns (tau, episodes finished so far) at every rollout start."""
    model.learn(model.n_steps * model.n_envs)  # sets up the model's logger and env
    callback.init_callback(model)
    callback.on_training_start({"total_timesteps": total_timesteps or steps * model.n_envs}, globals())
    observation, finished, rollout_starts = model.env.reset(), 0, []
    for step in range(steps):
        if step % model.n_steps == 0:
            callback.on_rollout_start()
            rollout_starts.append((callback.tau, finished))
        actions, _ = agent.predict(observation)
        observation, _, dones, infos = model.env.step(actions)
        model.num_timesteps += model.n_envs  # as a rollout counts them, before the step's callbacks
        finished += int(dones.sum())
        callback.update_locals({"dones": dones, "infos": infos})
        callback.on_step()
        if step % model.n_steps == model.n_steps - 1:
            callback.on_rollout_end()
    return rollout_starts


def test_success_gate_raises_tau_after_a_window_of_successes(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac")
    gate = SuccessGatedCurriculumCallback(start=0.1, end=1.0, step=0.4, threshold=0.9, window=4)
    rollout_starts = _drive(model, gate, ShortestPathAgent(model.env), steps=400)
    assert [tau for _, tau in gate.raised_at] == pytest.approx([0.5, 0.9, 1.0])
    assert model.env.get_attr("complexity") == [pytest.approx(1.0)] * model.n_envs
    assert model.logger.name_to_value["curriculum/success_rate"] == pytest.approx(1.0)
    # each env's episode under way at a rise began at the old tau and is not counted
    finished_at_rise = [next(f for t, f in rollout_starts if t == tau) for _, tau in gate.raised_at]
    starts = [0, *finished_at_rise]
    assert all(later - earlier >= 4 + model.n_envs for earlier, later in zip(starts, starts[1:]))


def test_success_gate_steps_land_on_the_decimal_grid(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac")
    gate = SuccessGatedCurriculumCallback(start=0.6, end=1.0, step=0.1, threshold=0.9, window=4)
    _drive(model, gate, ShortestPathAgent(model.env), steps=800)
    # exact: in plain float sums the fourth rise reads 0.9999999999999999 and a fifth one follows
    assert [tau for _, tau in gate.raised_at] == [0.7, 0.8, 0.9, 1.0]


def test_success_gate_holds_tau_while_the_learner_fails(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac")
    gate = SuccessGatedCurriculumCallback(start=0.2, threshold=0.9, window=4)
    _drive(model, gate, RandomAgent(seed=0), steps=200)
    assert gate.raised_at == [] and gate.tau == pytest.approx(0.2)
    assert model.env.get_attr("complexity") == [pytest.approx(0.2)] * model.n_envs
    assert model.logger.name_to_value["curriculum/success_rate"] < 0.9


def test_success_gate_in_training(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", curriculum=None, augmentation_start=None)  # a gate of its own instead of the learner's
    gate = SuccessGatedCurriculumCallback(start=0.3, threshold=1.0, window=1000)
    model.learn(100, callback=gate)
    assert model.logger.name_to_value["curriculum/complexity"] == pytest.approx(0.3)
    assert model.env.get_attr("complexity") == [pytest.approx(0.3)] * model.n_envs
    assert 0.0 <= model.logger.name_to_value["curriculum/success_rate"] <= 1.0


class _WithoutSuccessFlag(gym.Wrapper):
    """An environment that does not say whether an episode succeeded."""

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, {k: v for k, v in info.items() if k != "is_success"}


def test_success_gate_needs_the_success_flag(room_dataset) -> None:  # noqa: F811
    env = make_vec_env("VisNav-Real-v0", n_envs=2, seed=0, env_kwargs=room_env_kwargs(room_dataset),
                       wrapper_class=_WithoutSuccessFlag)
    model = AuxA2C("NavPolicy", env, aux_tasks="paac", n_steps=5, seed=0, device="cpu",
                   augmentation_start=None)  # the learner's own gate
    with pytest.raises(ValueError, match=r"needs info\['is_success'\].*or use CurriculumCallback"):
        model.learn(2000)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": 0.0}, "0 < start <= end <= 1"),
        ({"start": 0.5, "end": 0.4}, "0 < start <= end <= 1"),
        ({"step": 0.0}, "step must be > 0"),
        ({"step": float("nan")}, "step must be a number >= 0, got nan"),
        ({"threshold": 1.5}, r"threshold must be a number in \[0, 1\], got 1.5"),
        ({"threshold": 0.0}, r"threshold must lie in \(0, 1\]"),
        ({"window": 0}, "window must be a whole number >= 1, got 0"),
        ({"window": 2.5}, "window must be a whole number >= 1, got 2.5"),
        ({"start": "0.1"}, "start must be a number in"),
    ],
)
def test_success_gate_rejects_bad_settings(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        SuccessGatedCurriculumCallback(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": 1.5}, "CurriculumCallback: start must be a number in [0, 1], got 1.5"),
        ({"end": -0.1}, "CurriculumCallback: end must be a number in [0, 1], got -0.1"),
        ({"ramp_start_frames": -1}, "CurriculumCallback: ramp_start_frames must be a number >= 0, got -1"),
        ({"ramp_start_frames": 1e6, "ramp_end_frames": 5e5},
         "CurriculumCallback: ramp_end_frames must be a number >= 1000000.0, got 500000.0"),
    ],
)
def test_fixed_curriculum_rejects_bad_settings(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError) as error:
        CurriculumCallback(**kwargs)
    assert message in str(error.value)


def test_success_gate_waits_for_its_hold(room_dataset) -> None:  # noqa: F811
    """The same successes that raise tau three times (test above) raise it not at all during the
    hold: 800 frames of a run of 1,000 (2 envs x 400 steps, held for 0.9 of them)."""
    model = small_learner(room_dataset, "paac")
    gate = SuccessGatedCurriculumCallback(start=0.1, end=1.0, step=0.4, threshold=0.9, window=4, hold_until=0.9)
    _drive(model, gate, ShortestPathAgent(model.env), steps=400, total_timesteps=1000)
    assert gate.raised_at == [] and gate.tau == pytest.approx(0.1)
    with pytest.raises(ValueError, match="hold_until must be"):
        SuccessGatedCurriculumCallback(hold_until=-1)


@pytest.mark.parametrize("start_frames, augmented", [(20, True), (1000, False)])
def test_augmentation_schedule_switches_at_its_frame(room_dataset, start_frames: int, augmented: bool) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", augmentation_start=None)  # 2 envs x 5 steps: rollouts at 0, 10, 20, 30 frames
    schedule = AugmentationScheduleCallback(start_frames=start_frames)
    model.learn(40, callback=schedule)
    assert model.env.get_attr("augment") == [augmented] * 2
    assert model.logger.name_to_value["augmentation/on"] == float(augmented)
    env = model.env.envs[0].unwrapped
    stored = env._data.images[0]
    assert (not np.array_equal(env._view_of_image(0)[0], stored)) == augmented
    copy = gym.make("VisNav-Real-v0", **room_env_kwargs(room_dataset)).unwrapped
    copy.reset(seed=1)
    copy.set_state(env.get_state())  # a resumed run's environment: augmented as the saved one was
    assert copy.augment == augmented


def test_augmentation_schedule_needs_the_dataset_env() -> None:
    model = A2C("MlpPolicy", make_vec_env("CartPole-v1", n_envs=1), n_steps=5)
    with pytest.raises(ValueError, match="it is for VisNav-Real-v0"):
        model.learn(10, callback=AugmentationScheduleCallback(start_frames=0))
    with pytest.raises(ValueError, match="start_frames must be"):
        AugmentationScheduleCallback(start_frames=-5)


class _RolloutStarts(BaseCallback):
    """The environments' complexity and augmentation at every rollout start (after the schedules')."""

    def __init__(self):
        super().__init__()
        self.seen: list[tuple[float, bool]] = []

    def _on_rollout_start(self) -> None:
        self.seen.append((self.training_env.get_attr("complexity")[0], self.training_env.get_attr("augment")[0]))

    def _on_step(self) -> bool:
        return True


def test_the_learner_runs_the_default_recipes_schedules_itself(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", augment=True)  # the defaults: tau 0.1 held for a fifth of the
    # frames, then a success gate due at tau 1 by two fifths, and the images of augmenting environments as stored
    # until it opens at tau 1, or until half the frames. Rollouts start every 10 frames of 100: held to 20, then the
    # ramp is due at 0.1 + 9 x 10/20 -> 0.5 at 30 and 1 at 40; augmented from 50.
    starts = _RolloutStarts()
    model.learn(100, callback=starts)
    expected = [(0.1, False)] * 3 + [(0.5, False), (1.0, False)] + [(1.0, True)] * 5
    assert starts.seen == [(pytest.approx(tau), augmented)  # no 500 episodes yet: the ramp and the deadline alone
                           for tau, augmented in expected]
    assert model.logger.name_to_value["curriculum/complexity"] == pytest.approx(1.0)
    assert model.logger.name_to_value["augmentation/on"] == 1.0


def test_augmentation_from_a_share_of_the_frames(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", augment=True, augmentation_start=0.5)
    assert model.env.get_attr("augment") == [True, True]  # built augmenting, shown as stored at first...
    starts = _RolloutStarts()
    model.learn(40, callback=starts)
    assert [augmented for _, augmented in starts.seen] == [False, False, True, True]  # ...augmented from 20 on
    assert model.logger.name_to_value["augmentation/on"] == 1.0


def test_the_gates_last_level_augments_the_images(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", curriculum=None, augmentation_start=None)
    gate = SuccessGatedCurriculumCallback(start=0.6, end=1.0, step=0.4, threshold=0.9, window=4, augment_last=True)
    rollout_starts = _drive(model, gate, ShortestPathAgent(model.env), steps=400)
    assert [tau for _, tau in gate.raised_at] == pytest.approx([1.0])
    assert gate.augmenting and model.env.get_attr("augment") == [True, True]
    assert model.logger.name_to_value["augmentation/on"] == 1.0
    # clean images at tau 0.6 and at tau 1 until 4 more episodes there succeeded, augmented ones after
    assert rollout_starts[0][0] == pytest.approx(0.6)
    restored = SuccessGatedCurriculumCallback(start=0.6, end=1.0, step=0.4, threshold=0.9, window=4, augment_last=True)
    restored.load_state_dict(gate.state_dict())
    assert restored.augmenting and restored.tau == 1.0
    with pytest.raises(ValueError, match="augment_last=True.*it is for VisNav-Real-v0"):
        A2C("MlpPolicy", make_vec_env("CartPole-v1", n_envs=1), n_steps=5).learn(
            10, callback=SuccessGatedCurriculumCallback(augment_last=True))


def test_the_gates_last_level_comes_by_its_deadline_where_the_gate_stays_shut(room_dataset) -> None:  # noqa: F811
    # A gate that never opens (no window of 10^6 episodes) at tau 1 from the start, due to augment by half
    # the frames: rollouts at 0, 10, 20 and 30 of 40 frames show the images as stored, stored, augmented, augmented.
    model = small_learner(room_dataset, "paac", curriculum=None, augmentation_start=None)
    gate = SuccessGatedCurriculumCallback(start=1.0, threshold=0.9, window=10**6, augment_last=True, augment_by=0.5)
    starts = _RolloutStarts()
    model.learn(40, callback=[gate, starts])
    assert [augmented for _, augmented in starts.seen] == [False, False, True, True] and gate.augmenting
    # The learner's option: the first of the gate and a fraction (the default recipe's pair, at half the frames).
    model = small_learner(room_dataset, "paac", augment=True, curriculum={"start": 1.0, "window": 10**6},
                          augmentation_start=["curriculum", 0.5])
    starts = _RolloutStarts()
    model.learn(40, callback=starts)
    assert [augmented for _, augmented in starts.seen] == [False, False, True, True]
    with pytest.raises(ValueError, match="augment_by is the deadline of augment_last's level"):
        SuccessGatedCurriculumCallback(augment_by=0.5)
    with pytest.raises(ValueError, match=r"augment_by must be a number in \[0, 1\], got 2"):
        SuccessGatedCurriculumCallback(augment_last=True, augment_by=2)


def test_the_learner_refuses_a_second_curriculum_or_augmentation_schedule(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", augment=True)
    with pytest.raises(ValueError, match=r"\['CurriculumCallback'\] set what AuxA2C's curriculum=.* give curriculum=None"):
        model.learn(20, callback=CurriculumCallback())
    with pytest.raises(ValueError, match=r"give augmentation_start=None \(YAML: augmentation_start: null\)"):
        model.learn(20, callback=[AugmentationScheduleCallback(start_frames=0)])
    small_learner(room_dataset, "paac", curriculum=None, augmentation_start=None).learn(
        20, callback=[CurriculumCallback(), AugmentationScheduleCallback(start_frames=0)])  # their own, then


@pytest.mark.parametrize("built, message", [
    ({"complexity": 0.3}, r"built with complexity=\[0.3\], which AuxA2C's curriculum=.* give curriculum=None"),
    ({"augment": False}, r"built with augment=\[False\], which AuxA2C's augmentation_start=\['curriculum', 0.5\] would "
                         r"override; give augmentation_start=None \(YAML: augmentation_start: null\)")])
def test_the_learner_refuses_to_override_how_the_environments_were_built(room_dataset, built, message) -> None:  # noqa: F811
    model = AuxA2C("NavPolicy", "VisNav-Real-v0", aux_tasks="paac", n_envs=2, n_steps=5, device="cpu",
                   env_kwargs={**room_env_kwargs(room_dataset), "augment": True, **built})
    with pytest.raises(ValueError, match=message):
        model.learn(10)
    assert model.num_timesteps == 0
    option = "curriculum" if "complexity" in built else "augmentation_start"
    model = AuxA2C("NavPolicy", "VisNav-Real-v0", aux_tasks="paac", n_envs=2, n_steps=5, device="cpu",
                   env_kwargs={**room_env_kwargs(room_dataset), "augment": True, **built}, **{option: None},
                   **({"augmentation_start": None} if option == "curriculum" else {}))
    model.learn(10)  # the environments' own setting, held
    assert model.env.get_attr(*built) == [*built.values()] * 2


class _StopAt(BaseCallback):
    """Stops training (``_on_step`` False) once ``frames`` are trained."""

    def __init__(self, frames: int):
        super().__init__()
        self.frames = frames

    def _on_step(self) -> bool:
        return self.num_timesteps < self.frames


def test_the_gates_deadline_raises_tau_on_a_ramp_the_learner_cannot_hold_back(room_dataset) -> None:  # noqa: F811
    # A gate that never opens (no window of 10^6 episodes), due at full difficulty by half the frames:
    # rollouts start at 0, 10, 20 and 30 frames of 40, so the ramp is due at 0.1, 0.5, 1 and 1.
    gate = {"start": 0.1, "step": 0.1, "threshold": 0.7, "window": 10**6, "full_difficulty_by": 0.5}
    model = small_learner(room_dataset, "paac", curriculum=gate)
    starts = _RolloutStarts()
    model.learn(40, callback=starts)
    assert [tau for tau, _ in starts.seen] == pytest.approx([0.1, 0.5, 1.0, 1.0])
    (learners_gate,) = model._schedules
    assert learners_gate.raised_at == [(10, 0.5), (20, 1.0)]
    # A run of 40 frames due at full difficulty at its end, stopped at 20 and continued: the deadline is
    # the run's (20 and 30 of 40 frames: 0.5 and 0.7), not the second call's.
    model = small_learner(room_dataset, "paac", curriculum={**gate, "full_difficulty_by": 1.0})
    model.learn(40, callback=_StopAt(20))
    assert model.num_timesteps == 20
    starts = _RolloutStarts()
    model.learn(20, reset_num_timesteps=False, callback=starts)
    assert [tau for tau, _ in starts.seen] == pytest.approx([0.5, 0.7])
    # Steps that do not divide the range still end at end: 0.1 + 2 x 0.4 = 0.9, then 1.
    uneven = small_learner(room_dataset, "paac", curriculum={**gate, "step": 0.4})
    starts = _RolloutStarts()
    uneven.learn(40, callback=starts)
    assert [tau for tau, _ in starts.seen] == pytest.approx([0.1, 0.5, 1.0, 1.0])
    # Held for a quarter of the frames (to 10 of 40), then due at full difficulty by half of them (20):
    # 0.1 at 0 and 10, 1 from 20.
    held = small_learner(room_dataset, "paac", curriculum={**gate, "hold_until": 0.25})
    starts = _RolloutStarts()
    held.learn(40, callback=starts)
    assert [tau for tau, _ in starts.seen] == pytest.approx([0.1, 0.1, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"full_difficulty_by is a fraction of the run's frames in \(hold_until, 1\]"):
        SuccessGatedCurriculumCallback(full_difficulty_by=0)
