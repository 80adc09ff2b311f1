"""Bad input, as a careless user or an adversarial tester gives it: every case gets one clear error
of the right type, whose message names the problem (the option or file and its value) and the fix,
raised before anything heavy is built (issue 54). Each table row is one case.

The learner's options are given with ``env_kwargs`` naming a dataset that does not exist: a case
whose check came after building the environments would fail with that FileNotFoundError instead.
"""

from __future__ import annotations

import math
import re
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from aux_helpers import room_dataset, room_env_kwargs, small_learner  # noqa: F401
from sb3_aux import AuxA2C
from sb3_aux.cli import main

NAN, INF = math.nan, math.inf
LEARNER = dict(n_steps=5, replay_buffer_size=60, replay_batch_size=2, replay_sequence_length=4, augmentation_start=None,
               n_envs=2, device="cpu")


def never_built() -> dict[str, Any]:
    """env_kwargs of a dataset that does not exist: building the environments would fail on it."""
    return {"dataset_path": "/nonexistent/room.hdf5", "augment": False, "verbose": 0, "resolution": 48}


# --- AuxA2C's options, refused before any environment is built ---------------------------------
# (option, value, the message's words: the problem and the fix or the range)
LEARNER_OPTIONS = [
    ("learning_rate", NAN, "learning_rate must be a number >= 0, got nan"),
    ("learning_rate", -1, "learning_rate must be a number >= 0, got -1"),
    ("learning_rate", "fast", "learning_rate must be a number >= 0, got 'fast'"),
    ("learning_rate", INF, "learning_rate must be a number >= 0, got inf"),
    ("learning_rate", 0, "learning_rate must be > 0, got 0"),
    ("learning_rate_decay_frames", 0, "learning_rate_decay_frames must be > 0 frames, or None for no decay, got 0"),
    ("learning_rate_decay_frames", -5, "learning_rate_decay_frames must be > 0 frames, or None for no decay, got -5"),
    ("learning_rate_decay_frames", NAN, "or None for no decay, got nan"),
    ("learning_rate_decay_frames", "x", "or None for no decay, got 'x'"),
    ("learning_rate_decay_frames", INF, "or None for no decay, got inf"),
    ("learning_rate_drops", [[1.5, 0.5]], r"progress \(a fraction of the frames to train\) must be a number in \[0, 1\], got 1.5"),
    ("learning_rate_drops", [[0.5, 0]], r"a factor must be > 0, got 0 \(e.g. \[\[0.6, 0.5\]\]"),
    ("learning_rate_drops", [[0.5]], r"each entry is a \[progress, factor\] pair .*got \[0.5\]"),
    ("learning_rate_drops", "x", r"must be a list of \[progress, factor\] pairs .*got 'x'"),
    ("learning_rate_drops", [[0.5, -1]], "factor must be a number >= 0, got -1"),
    ("learning_rate_drops", [[NAN, 0.5]], r"progress .* must be a number in \[0, 1\], got nan"),
    ("learning_rate_drops", [0.5, 0.5], r"each entry is a \[progress, factor\] pair .*got 0.5"),
    ("learning_rate_drops", {"a": 1}, r"must be a list of \[progress, factor\] pairs"),
    ("curriculum", {"start": 2}, r"start must be a number in \[0, 1\], got 2"),
    ("curriculum", {"step": 0}, "step must be > 0, got 0"),
    ("curriculum", {"step": -0.1}, "step must be a number >= 0, got -0.1"),
    ("curriculum", {"threshold": 1.5}, r"threshold must be a number in \[0, 1\], got 1.5"),
    ("curriculum", {"window": 0}, "window must be a whole number >= 1, got 0"),
    ("curriculum", {"window": 2.5}, "window must be a whole number >= 1, got 2.5"),
    ("curriculum", {"unknown": 1}, r"curriculum: unknown option\(s\) \['unknown'\]; SuccessGatedCurriculumCallback takes"),
    ("curriculum", "yes", "curriculum must be a dict of SuccessGatedCurriculumCallback options .* or None for no curriculum"),
    ("curriculum", {"full_difficulty_by": 2}, r"full_difficulty_by must be a number in \[0, 1\], got 2"),
    ("curriculum", {"full_difficulty_by": 0}, r"full_difficulty_by is a fraction of the run's frames in \(hold_until, 1\] = \(0, 1\], or None"),
    ("curriculum", {"hold_until": 0.5, "full_difficulty_by": 0.4}, r"in \(hold_until, 1\] = \(0.5, 1\], or None for no deadline; got 0.4"),
    ("curriculum", {"start": NAN}, r"start must be a number in \[0, 1\], got nan"),
    ("curriculum", {"start": 0.5, "end": 0.2}, "needs 0 < start <= end <= 1, got start=0.5, end=0.2"),
    ("curriculum", {"hold_until": -1}, r"hold_until must be a number in \[0, 1\], got -1"),
    ("curriculum", {"hold_until": 1}, r"hold_until is a fraction of the run's frames in \[0, 1\) \(1 would hold tau at start"),
    ("augmentation_start", "later", r"augmentation_start \('curriculum', a fraction of the frames to train, or the two "
                                    r"in a list\) must be"),
    ("augmentation_start", ["curriculum", 2], r"augmentation_start .* must be a number in \[0, 1\], got 2"),
    ("augmentation_start", [0.5, 0.8], r"augmentation_start as a list is \['curriculum', fraction\] .*got \[0.5, 0.8\]"),
    ("augmentation_start", ["curriculum"], r"augmentation_start as a list is \['curriculum', fraction\]"),
    ("augmentation_start", 1.5, r"augmentation_start .* must be a number in \[0, 1\], got 1.5"),
    ("augmentation_start", -0.1, r"augmentation_start .* got -0.1"),
    ("augmentation_start", NAN, r"augmentation_start .* got nan"),
    ("augmentation_start", True, r"augmentation_start .* got True"),
    ("aux_weighting", "cosine", r"aux_weighting: unknown method 'cosine'; registered: fixed, gradient_cosine"),
    ("aux_weighting", {"gradient_cosine": {"interval": 0}}, r"aux_weighting 'gradient_cosine': interval must be a whole number >= 1"),
    ("n_steps", 0, "n_steps must be a whole number >= 1, got 0"),
    ("n_steps", -1, "n_steps must be a whole number >= 1, got -1"),
    ("n_steps", 2.5, "n_steps must be a whole number >= 1, got 2.5"),
    ("n_steps", "20", "n_steps must be a whole number >= 1, got '20'"),
    ("n_steps", True, "n_steps must be a whole number >= 1, got True"),
    ("gamma", NAN, r"gamma must be a number in \[0, 1\], got nan"),
    ("gamma", 5, r"gamma must be a number in \[0, 1\], got 5"),
    ("gamma", -0.1, r"gamma must be a number in \[0, 1\], got -0.1"),
    ("gamma", "0.9", r"gamma must be a number in \[0, 1\], got '0.9'"),
    ("ent_coef", NAN, "ent_coef must be a number >= 0, got nan"),
    ("ent_coef", -1, "ent_coef must be a number >= 0, got -1"),
    ("ent_coef", "x", "ent_coef must be a number >= 0, got 'x'"),
    ("vf_coef", -1, "vf_coef must be a number >= 0, got -1"),
    ("vf_coef", NAN, "vf_coef must be a number >= 0, got nan"),
    ("max_grad_norm", 0, "max_grad_norm must be > 0, got 0"),
    ("max_grad_norm", NAN, "max_grad_norm must be a number >= 0, got nan"),
    ("max_grad_norm", -1, "max_grad_norm must be a number >= 0, got -1"),
    ("rms_prop_eps", 0, "rms_prop_eps must be > 0, got 0"),
    ("rms_prop_eps", -1, "rms_prop_eps must be a number >= 0, got -1"),
    ("rms_prop_eps", NAN, "rms_prop_eps must be a number >= 0, got nan"),
    ("aux_tasks", "unknown", "unknown aux_tasks preset 'unknown'; presets: paac, unreal, a2c_vn, ours"),
    ("aux_tasks", "", "unknown aux_tasks preset ''"),
    ("aux_tasks", ["pixel_control"], r"aux_tasks must be a preset name .* got \['pixel_control'\]; e.g. \{'pixel_control'"),
    ("aux_tasks", 5, "aux_tasks must be a preset name .* got 5"),
    ("aux_tasks", {"pixel_control": 1}, r"aux task 'pixel_control': its entry must be a dict of options such as \{'weight': 1.0\}"),
    ("aux_tasks", {"nope": {}}, "unknown aux task 'nope'; registered aux tasks: attention_reconstruction, depth_prediction"),
    ("aux_tasks", {"pixel_control": {"weight": NAN}}, "aux task 'pixel_control': weight must be a number >= 0, got nan"),
    ("aux_weights", {"nope": 1}, r"aux_weights names \['nope'\], which aux_tasks='ours' lacks; its tasks: .* Add the task"),
    ("aux_weights", {"pixel_control": NAN}, "aux task 'pixel_control': weight must be a number >= 0, got nan"),
    ("aux_weights", {"pixel_control": -1}, "aux task 'pixel_control': weight must be a number >= 0, got -1"),
    ("aux_weights", {"pixel_control": "a"}, "aux task 'pixel_control': weight must be a number >= 0, got 'a'"),
    ("aux_weights", {"pixel_control": INF}, "aux task 'pixel_control': weight must be a number >= 0, got inf"),
    ("aux_weights", [1], r"aux_weights must be a dict \{task_name: weight\}, got \[1\]"),
    ("aux_options", {"pixel_control": {"bogus": 1}}, r"aux task 'pixel_control' got unknown option\(s\) \['bogus'\]; it accepts: weight, cell_size"),
    ("aux_options", {"nope": {}}, r"aux_options names \['nope'\], which aux_tasks='ours' lacks"),
    ("aux_options", {"pixel_control": 3}, r"aux_options must be a dict \{task_name: \{option: value\}\}"),
    ("aux_options", {"depth_prediction": {"pool": 0}}, r"aux task 'depth_prediction' got unknown option\(s\) \['pool'\]; it accepts: weight"),
    ("replay_buffer_size", 0, "replay_buffer_size must be a whole number >= 1, got 0"),
    ("replay_buffer_size", -1, "replay_buffer_size must be a whole number >= 1, got -1"),
    ("replay_buffer_size", 1.5, "replay_buffer_size must be a whole number >= 1, got 1.5"),
    ("replay_buffer_size", 2, "replay_sequence_length=4 needs 5 rows per replay sequence, .* give a replay_buffer_size > 4"),
    ("replay_batch_size", 0, "replay_batch_size must be a whole number >= 1, got 0"),
    ("replay_batch_size", -1, "replay_batch_size must be a whole number >= 1, got -1"),
    ("replay_batching", "x", "replay_batching must be one of 'shared', 'per_task' .* got 'x'"),
    ("replay_batching", 3, "replay_batching must be one of 'shared', 'per_task' .* got 3"),
    ("replay_sequence_length", 0, "replay_sequence_length must be a whole number >= 2, got 0"),
    ("replay_sequence_length", 1, "replay_sequence_length must be a whole number >= 2, got 1"),
    ("replay_sequence_length", 1000, "replay_sequence_length=1000 needs 1001 rows .* or a shorter replay_sequence_length"),
    ("replay_depth_pooling", 0, "replay_depth_pooling must be a whole number >= 1, got 0"),
    ("replay_depth_pooling", -1, "replay_depth_pooling must be a whole number >= 1, got -1"),
    ("learning_starts", -1, "learning_starts must be a number >= 0, got -1"),
    ("learning_starts", NAN, "learning_starts must be a number >= 0, got nan"),
    ("learning_starts", "x", "learning_starts must be a number >= 0, got 'x'"),
    ("gradient_share_interval", 0, "gradient_share_interval must be a whole number >= 1, got 0"),
    ("gradient_share_interval", -1, "gradient_share_interval must be a whole number >= 1, got -1"),
    ("gradient_share_interval", 2.5, "gradient_share_interval must be a whole number >= 1, got 2.5"),
    ("n_envs", 0, "n_envs must be a whole number >= 1, got 0"),
    ("n_envs", -1, "n_envs must be a whole number >= 1, got -1"),
    ("n_envs", 2.5, "n_envs must be a whole number >= 1, got 2.5"),
    ("n_envs", "2", "n_envs must be a whole number >= 1, got '2'"),
    ("stats_window_size", 0, "stats_window_size must be a whole number >= 1, got 0"),
    ("stats_window_size", -1, "stats_window_size must be a whole number >= 1, got -1"),
    ("verbose", "loud", r"verbose must be 0 \(silent\), 1 \(info\) or 2 \(debug\), got 'loud'"),
    ("verbose", 5, r"verbose must be 0 \(silent\), 1 \(info\) or 2 \(debug\), got 5"),
    ("verbose", -1, r"verbose must be 0 .* got -1"),
    ("seed", "a", "seed must be a whole number >= 0, got 'a'"),
    ("seed", -1, "seed must be a whole number >= 0, got -1"),
    ("seed", 2.5, "seed must be a whole number >= 0, got 2.5"),
    ("device", "tpu", "device='tpu' is no torch device: give 'auto', 'cpu' or 'cuda'"),
    ("policy_kwargs", "x", r"policy_kwargs must be a dict of NavPolicy options \(e.g. \{'lstm_hidden_size': 256\}\) or None"),
    ("env_kwargs", {**never_built(), "resolutoin": 48}, "VisNav-Real-v0 takes no keyword 'resolutoin' .*did you mean resolution"),
    ("env_kwargs", {"bogus": 1}, "VisNav-Real-v0 takes no keyword 'bogus'; it takes augment, augmentation"),
    ("env_kwargs", {**never_built(), "render_mode": 3}, r"render_mode must be None or 'rgb_array' \(gymnasium's 'human' needs pygame\), got 3"),
]


@pytest.mark.parametrize(("option", "value", "message"), LEARNER_OPTIONS,
                         ids=[f"{option}={value!r}" for option, value, _ in LEARNER_OPTIONS])
def test_a_learner_option_that_cannot_train_is_refused_before_the_environments(option: str, value: Any,
                                                                               message: str) -> None:
    with pytest.raises(ValueError, match=message):
        AuxA2C("NavPolicy", "VisNav-Real-v0", **{**LEARNER, "env_kwargs": never_built(), option: value})


@pytest.mark.skipif(th.cuda.is_available(), reason="CUDA is here: device='cuda' uses it")
def test_asking_for_cuda_without_it_warns_that_training_runs_on_the_cpu(room_dataset) -> None:  # noqa: F811
    with pytest.warns(UserWarning, match="device='cuda:1' asks for CUDA, which this machine lacks: training on the CPU"):
        model = AuxA2C("NavPolicy", "VisNav-Real-v0", **{**LEARNER, "device": "cuda:1"}, env_kwargs=room_env_kwargs(room_dataset))
    assert model.device.type == "cpu"


@pytest.mark.parametrize("policy", ["MlpPolicy", "CnnPolicy", "MultiInputPolicy", "NavPolicyX", "navpolicy"])
def test_a_policy_name_auxa2c_does_not_train_is_refused(policy: str) -> None:
    with pytest.raises(ValueError, match=rf"AuxA2C trains \['NavPolicy'\] .* got policy='{policy}'"):
        AuxA2C(policy, "VisNav-Real-v0", **LEARNER, env_kwargs=never_built())


def test_a_policy_class_that_is_no_navpolicy_is_refused() -> None:
    from stable_baselines3.common.policies import ActorCriticPolicy

    with pytest.raises(ValueError, match="policy=ActorCriticPolicy is no NavPolicy: .* trains 'NavPolicy' or a subclass"):
        AuxA2C(ActorCriticPolicy, "VisNav-Real-v0", **LEARNER, env_kwargs=never_built())


# --- options checked once the environments are built (the tasks' own, sized by the images) ------
BUILT_OPTIONS = [
    ("aux_options", {"pixel_control": {"cell_size": 0}}, "aux task 'pixel_control': cell_size must be a whole number >= 1, got 0"),
    ("aux_options", {"attention_reconstruction": {"reduction": "x"}}, "reduction must be one of 'sum', 'mean' .* got 'x'"),
    ("aux_options", {"dynamics": {"forward_weight": NAN}}, "aux task 'dynamics': forward_weight must be a number >= 0, got nan"),
    ("aux_options", {"pixel_control": {"cell_size": 5}}, "crop=2 and cell_size=5 give a 8x8 grid .* give a cell_size <= 4"),
    ("replay_depth_pooling", 5, "'depth' of size 48x48 is not divisible by its pooling 5: give a replay_depth_pooling that divides"),
    ("policy_kwargs", {"lstm_hidden_size": 0}, "lstm_hidden_size must be a whole number >= 1, got 0"),
    ("policy_kwargs", {"n_lstm_layers": 0}, "n_lstm_layers must be a whole number >= 1, got 0"),
    ("policy_kwargs", {"features_extractor_kwargs": {"fc_dim": 0}}, "fc_dim must be a whole number >= 1, got 0"),
    ("policy_kwargs", {"features_extractor_kwargs": {"conv_channels": 2.5}}, "conv_channels must be a whole number >= 1"),
]


@pytest.mark.parametrize(("option", "value", "message"), BUILT_OPTIONS,
                         ids=[f"{option}={value!r}" for option, value, _ in BUILT_OPTIONS])
def test_an_option_the_environments_rule_out_is_refused_before_training(room_dataset, option: str, value: Any,  # noqa: F811
                                                                         message: str) -> None:
    with pytest.raises(ValueError, match=message):
        AuxA2C("NavPolicy", "VisNav-Real-v0", **{**LEARNER, "env_kwargs": room_env_kwargs(room_dataset), option: value})


def test_an_unknown_policy_option_names_itself(room_dataset) -> None:  # noqa: F811
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        AuxA2C("NavPolicy", "VisNav-Real-v0", **LEARNER, env_kwargs=room_env_kwargs(room_dataset), policy_kwargs={"bogus": 1})


@pytest.mark.parametrize(("env", "error", "message"), [
    ("CartPole-v1", ValueError, r"NavPolicy needs a Dict observation space with \('image', 'goal'"),
    ("VisNav-Nope-v0", gym.error.NameNotFound, "VisNav-Nope` doesn't exist. Did you mean: `VisNav-"),
])
def test_an_environment_that_is_no_navigation_task_is_refused(env: str, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        AuxA2C("NavPolicy", env, **{**LEARNER, "n_envs": 1})


def test_an_env_given_with_the_options_that_build_one_is_refused(room_dataset) -> None:  # noqa: F811
    env = gym.make("VisNav-Real-v0", **room_env_kwargs(room_dataset))
    with pytest.raises(ValueError, match="n_envs only apply when env is an environment id .* build it with them"):
        AuxA2C("NavPolicy", env, n_envs=2)


# --- learn() -------------------------------------------------------------------------------------
LEARN_CALLS = [
    ({"total_timesteps": 0}, ValueError, "total_timesteps must be a whole number >= 1, got 0"),
    ({"total_timesteps": -5}, ValueError, "total_timesteps must be a whole number >= 1, got -5"),
    ({"total_timesteps": NAN}, ValueError, "total_timesteps must be a whole number >= 1, got nan"),
    ({"total_timesteps": INF}, ValueError, "total_timesteps must be a whole number >= 1, got inf"),
    ({"total_timesteps": 2.5}, ValueError, "total_timesteps must be a whole number >= 1, got 2.5"),
    ({"total_timesteps": "100"}, ValueError, "total_timesteps must be a whole number >= 1, got '100'"),
    ({"total_timesteps": 20, "log_interval": 0}, ValueError, "log_interval must be a whole number >= 1, got 0"),
    ({"total_timesteps": 20, "log_interval": -1}, ValueError, "log_interval must be a whole number >= 1, got -1"),
    ({"total_timesteps": 20, "callback": 5}, TypeError, "callback must be a BaseCallback, a list of them, a function"),
    ({"total_timesteps": 20, "callback": ["x"]}, TypeError, "callback must be a BaseCallback, .* got 'x'"),
]


@pytest.fixture(scope="module")
def learner(room_dataset) -> AuxA2C:  # noqa: F811
    return small_learner(room_dataset)


@pytest.mark.parametrize(("kwargs", "error", "message"), LEARN_CALLS, ids=[repr(kwargs) for kwargs, _, _ in LEARN_CALLS])
def test_a_learn_call_that_would_train_nothing_or_crash_is_refused_before_a_step(learner, kwargs: dict, error: type,
                                                                                  message: str) -> None:
    frames = learner.num_timesteps
    with pytest.raises(error, match=message):
        learner.learn(**kwargs)
    assert learner.num_timesteps == frames


def test_a_whole_budget_may_be_a_float_as_in_sb3(learner) -> None:
    learner.learn(2e1)
    assert learner.num_timesteps == 20


def test_a_callback_may_be_a_function_as_in_sb3(learner) -> None:
    calls = []
    learner.learn(20, callback=lambda local_vars, global_vars: calls.append(1) or True)
    assert len(calls) == 10  # one per step of the 2 environments


PREDICTIONS = [
    ({"observation": np.zeros(3)}, r"a dict with the keys \['depth', 'goal', 'image', 'last_action', 'last_reward'\], got \['observation'\]"),
    (np.zeros((3, 48, 48)), r"a dict with the keys .* got ndarray"),
]


@pytest.mark.parametrize(("observation", "message"), PREDICTIONS, ids=["wrong keys", "an array"])
def test_predict_names_what_an_observation_lacks(learner, observation: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        learner.predict(observation)


def test_predict_names_an_image_of_another_resolution(learner, room_dataset) -> None:  # noqa: F811
    observation, _ = gym.make("VisNav-Real-v0", **room_env_kwargs(room_dataset, resolution=40)).reset(seed=0)
    with pytest.raises(ValueError, match=r"observation\['depth'\] has shape \(1, 40, 40\); the policy takes \(1, 48, 48\)"):
        learner.predict(observation)


# --- the environments ----------------------------------------------------------------------------
DATASET_ENV_OPTIONS = [
    ("dataset_path", 5, TypeError, "dataset_path must be a path .* or None for the bundled dataset; got 5"),
    ("dataset_path", "/nonexistent/room.hdf5", FileNotFoundError, "does not exist; pass the path of a compiled .hdf5 file"),
    ("dataset_path", __file__, ValueError, "is not an HDF5 file; expected a compiled dataset"),
    ("resolution", 0, ValueError, "resolution=0 is too small: the policy needs images of at least 36x36 pixels"),
    ("resolution", -1, ValueError, "resolution=-1 is too small"),
    ("resolution", 13, ValueError, "resolution=13 is too small"),
    ("resolution", "84", TypeError, r"resolution must be an int \(image side in pixels\), got '84'"),
    ("resolution", 84.0, TypeError, "resolution must be an int .* got 84.0"),
    ("resolution", True, TypeError, "resolution must be an int .* got True"),
    ("resolution", 40_000, ValueError, "resolution=40000 is too large: give at most 512 pixels"),
    ("complexity", -0.1, ValueError, r"complexity must be a number in \[0, 1\] \(1 = no curriculum bound\), got -0.1"),
    ("complexity", 1.5, ValueError, r"complexity must be a number in \[0, 1\] .* got 1.5"),
    ("complexity", NAN, ValueError, r"complexity must be a number in \[0, 1\] .* got nan"),
    ("complexity", "1", ValueError, r"complexity must be a number in \[0, 1\] .* got '1'"),
    ("augment", "no", ValueError, "augment must be True or False, got 'no'"),
    ("augment", 2, ValueError, "augment must be True or False, got 2"),
    ("augment", None, ValueError, "augment must be True or False, got None"),
    ("distinct_goals", "yes", ValueError, "distinct_goals must be True, False or 'auto', got 'yes'"),
    ("wrong_terminate_reward", NAN, ValueError, r"wrong_terminate_reward must be a number in \[-1, 0\] \(the paper's -0.1; A2C-VN's 0\), got nan"),
    ("wrong_terminate_reward", "x", ValueError, r"wrong_terminate_reward must be a number in \[-1, 0\] .* got 'x'"),
    ("wrong_terminate_reward", INF, ValueError, "wrong_terminate_reward must be .* got inf"),
    ("wrong_terminate_reward", 1, ValueError, "wrong_terminate_reward must be .* got 1"),
    ("collision_reward", NAN, ValueError, r"collision_reward must be a number in \[-1, 0\] .* got nan"),
    ("collision_reward", "x", ValueError, "collision_reward must be .* got 'x'"),
    ("turn_reward", INF, ValueError, "turn_reward must be .* got inf"),
    ("turn_reward", 0.5, ValueError, "turn_reward must be .* got 0.5"),
    ("verbose", 2, ValueError, r"verbose must be 0 \(silent\) or 1 \(name the dataset used\), got 2"),
    ("verbose", "x", ValueError, "verbose must be 0 .* got 'x'"),
    ("render_mode", "rgb", ValueError, "render_mode must be None or 'rgb_array', got 'rgb'"),
    ("augmentation", {"brightness": 0.1}, ValueError, "augmentation sets the ranges .* give augment=True or leave augmentation out"),
]


@pytest.mark.parametrize(("option", "value", "error", "message"), DATASET_ENV_OPTIONS,
                         ids=[f"{option}={value!r}" for option, value, _, _ in DATASET_ENV_OPTIONS])
def test_a_dataset_environment_option_is_checked(room_dataset, option: str, value: Any, error: type,  # noqa: F811
                                                 message: str) -> None:
    with pytest.raises(error, match=message):
        gym.make("VisNav-Real-v0", **{**room_env_kwargs(room_dataset), option: value})


AUGMENTATIONS = [
    ("x", "augmentation must be an AugmentationConfig, a dict of its fields or None, got 'x'"),
    ({"bogus": 1}, "bogus"),
]


@pytest.mark.parametrize(("augmentation", "message"), AUGMENTATIONS, ids=["a string", "an unknown field"])
def test_augmentation_ranges_are_checked(room_dataset, augmentation: Any, message: str) -> None:  # noqa: F811
    with pytest.raises(ValueError, match=message):
        gym.make("VisNav-Real-v0", **{**room_env_kwargs(room_dataset), "augment": True, "augmentation": augmentation})


@pytest.fixture(scope="module")
def dataset_env(room_dataset) -> gym.Env:  # noqa: F811
    env = gym.make("VisNav-Real-v0", **room_env_kwargs(room_dataset))
    env.reset(seed=0)
    return env


@pytest.mark.parametrize("action", [5, -1, 2.5, "a", np.array([1, 2]), None, True, np.float32(1.0)],
                         ids=["5", "-1", "2.5", "'a'", "two actions", "None", "True", "float32 1.0"])
def test_an_action_that_is_no_move_is_refused(dataset_env, action: Any) -> None:
    with pytest.raises(ValueError, match=r"action must be an integer in \[0, 4\] \(forward, backward, turn left, turn right, terminate\)"):
        dataset_env.step(action)


@pytest.mark.parametrize("action", [1, np.int64(1), np.array(1), np.array([1])], ids=["int", "int64", "0-d", "1 element"])
def test_an_integer_action_in_any_numpy_form_is_a_move(dataset_env, action: Any) -> None:
    dataset_env.step(action)


RESETS = [
    ({"bogus": 1}, r"reset options \['bogus'\] are unknown: this environment takes \['goal_state', 'start_state'\]"),
    ({"goal_state": 2.5}, r"options\['goal_state'\]=2.5 is not a state of this world \(an integer in 0..\d+\)"),
    ({"goal_state": 10**6}, r"options\['goal_state'\]=1000000 is not a state of this world"),
    ({"start_state": -1}, r"options\['start_state'\]=-1 is not a state"),
]


@pytest.mark.parametrize(("options", "message"), RESETS, ids=[repr(options) for options, _ in RESETS])
def test_reset_options_are_checked(dataset_env, options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        dataset_env.reset(seed=0, options=options)


@pytest.mark.parametrize(("setter", "value", "message"), [
    ("set_complexity", 2, r"complexity must be a number in \[0, 1\]"),
    ("set_complexity", "0.5", r"complexity must be a number in \[0, 1\] .* got '0.5'"),
    ("set_augment", "no", "set_augment takes True or False, got 'no'"),
])
def test_a_schedule_setting_the_environment_is_checked(dataset_env, setter: str, value: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        getattr(dataset_env.unwrapped, setter)(value)


HOUSE_ENV_OPTIONS = [
    ("house_seed", -1, "house_seed must be None or a non-negative int, got -1"),
    ("house_seed", "a", "house_seed must be None or a non-negative int, got 'a'"),
    ("house_seed", 2.5, "house_seed must be None or a non-negative int, got 2.5"),
    ("house_split", "dev", r"house_split must be one of \['evaluation', 'train'\], got 'dev'"),
    ("episodes_per_house", 0, "episodes_per_house must be a positive int, got 0"),
    ("episodes_per_house", 2.5, "episodes_per_house must be a positive int, got 2.5"),
    ("renderer", "vulkan", r"renderer must be one of \('tiny', 'egl'\), got 'vulkan'"),
    ("render_cache_mb", -1, "render_cache_mb must be a number >= 0, got -1"),
    ("render_cache_mb", NAN, "render_cache_mb must be a number >= 0, got nan"),
    ("render_cache_mb", "x", "render_cache_mb must be a number >= 0, got 'x'"),
    ("resolution", 13, "resolution=13 is too small"),
    ("complexity", 2, r"complexity must be a number in \[0, 1\]"),
    ("wrong_terminate_reward", NAN, "wrong_terminate_reward must be .* got nan"),
    ("bogus", 1, "VisNav-House-v0 takes no keyword 'bogus'"),
]


@pytest.mark.parametrize(("option", "value", "message"), HOUSE_ENV_OPTIONS,
                         ids=[f"{option}={value!r}" for option, value, _ in HOUSE_ENV_OPTIONS])
def test_a_house_environment_option_is_checked(option: str, value: Any, message: str) -> None:
    from sb3_aux.registration import check_env_kwargs

    with pytest.raises(ValueError, match=message):
        kwargs = {"resolution": 48, option: value}
        check_env_kwargs("VisNav-House-v0", kwargs)
        gym.make("VisNav-House-v0", **kwargs)


# --- files given to load -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory, room_dataset) -> dict[str, Path]:  # noqa: F811
    folder = tmp_path_factory.mktemp("bad_files")
    (folder / "junk.zip").write_bytes(b"not a zip")
    (folder / "empty.zip").write_bytes(b"PK\x05\x06" + b"\0" * 18)  # a valid zip with no entries
    PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16).save(folder / "ppo.zip")
    (folder / "dict.pkl").write_bytes(pickle.dumps({"a": 1}))
    return {"junk": folder / "junk.zip", "empty": folder / "empty.zip", "ppo": folder / "ppo.zip",
            "dict": folder / "dict.pkl", "dataset": room_dataset, "folder": folder, "missing": folder / "none.zip"}


LOADS: list[tuple[str, Callable[[dict[str, Path]], Any], type, str]] = [
    ("load a missing file", lambda f: AuxA2C.load(f["missing"]), FileNotFoundError, "no model file .*none.zip: give the .zip that AuxA2C.save"),
    ("load a missing file without suffix", lambda f: AuxA2C.load(f["folder"] / "none"), FileNotFoundError, "no model file .*none.zip"),
    ("load junk", lambda f: AuxA2C.load(f["junk"]), ValueError, r"junk.zip is no model zip \(not a zip file\): give the .zip"),
    ("load a dataset", lambda f: AuxA2C.load(f["dataset"]), ValueError, r"room.hdf5 is no model zip \(not a zip file\)"),
    ("load an empty zip", lambda f: AuxA2C.load(f["empty"]), ValueError, "empty.zip is a zip but no saved SB3 model .*no 'data' entry"),
    ("load a folder", lambda f: AuxA2C.load(f["folder"]), FileNotFoundError, "no model file"),
    ("load a PPO model", lambda f: AuxA2C.load(f["ppo"]), ValueError, "policy=ActorCriticPolicy is no NavPolicy: .*loads with that algorithm's load"),
    ("load_weights of junk", lambda f: AuxA2C.load_weights(f["junk"], None, None), ValueError, "junk.zip is no model zip"),
    ("load_weights of a missing file", lambda f: AuxA2C.load_weights(f["missing"], None, None), FileNotFoundError, "no model file"),
    ("load_checkpoint of a plain folder", lambda f: AuxA2C.load_checkpoint(f["folder"], None), FileNotFoundError,
     "is no complete resume checkpoint .*it has no checkpoint.json"),
]


@pytest.mark.parametrize(("load", "error", "message"), [case[1:] for case in LOADS], ids=[case[0] for case in LOADS])
def test_a_file_that_is_no_model_gets_a_clear_error(files: dict[str, Path], load: Callable, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        load(files)


@pytest.mark.parametrize(("replay", "error", "message"), [
    ("missing", FileNotFoundError, r"no replay file .*none.pkl: give the .pkl that save_replay_buffer wrote"),
    ("dict", TypeError, "dict.pkl holds a dict, not a SequenceReplayBuffer"),
])
def test_a_file_that_is_no_replay_gets_a_clear_error(learner, files: dict[str, Path], replay: str, error: type,
                                                     message: str) -> None:
    path = files["folder"] / "none.pkl" if replay == "missing" else files[replay]
    with pytest.raises(error, match=message):
        learner.load_replay_buffer(path)


def test_a_model_loaded_for_other_observations_names_the_resolution(learner, room_dataset, tmp_path) -> None:  # noqa: F811
    learner.save(tmp_path / "model.zip")
    env = gym.make("VisNav-Real-v0", **room_env_kwargs(room_dataset, resolution=40))
    with pytest.raises(ValueError, match="trained on other observations than env gives: build the environment at the model's resolution"):
        AuxA2C.load(tmp_path / "model.zip", env=env)


# --- the command line: one "sb3-aux <command>: error: ..." line, exit status 2 ---------------------
def command_lines(dataset: Path, folder: Path) -> list[tuple[list[str], str]]:
    kwargs = f'{{"dataset_path": "{dataset}", "verbose": 0, "resolution": 48}}'
    evaluate = ["evaluate", "--env", "VisNav-Real-v0", "--agent", "shortest_path", "--env-kwargs", kwargs]
    train = ["train", "--env", "VisNav-Real-v0", "-n", "10", "-f", str(folder / "logs"), "--env-kwargs",
             f"dataset_path:'{dataset}'", "verbose:0", "resolution:48"]  # a case giving --env-kwargs replaces these
    return [
        (["train", "--env", "VisNav-Nope-v0", "-n", "10"], "VisNav-Nope-v0 not found in gym registry, you maybe meant"),
        (["train", "--method", "nope", "--env", "VisNav-Real-v0"], "unknown method 'nope'; methods: paac, unreal"),
        (["train", "--env", "VisNav-Real-v0", "-n", "-5"], "-n -5: the frames to train must be at least 1"),
        (["train", "--resume", str(folder / "nothing")], "holds no complete resume checkpoint .*give the folder of a run"),
        (["train", "--resume", str(folder), "-n", "5"], "--resume continues a run with the flags it was started with; give it alone"),
        ([*train, "-params", "learning_rate:"], "rl-zoo3 reads KEY:VALUE with VALUE a Python value, and '' is not one"),
        ([*train, "-params", "bogus_key:1"], r"unknown aux_a2c hyperparameter\(s\) \['bogus_key'\]; it takes"),
        ([*train, "-params", "lerning_rate:0.1"], "lerning_rate: did you mean learning_rate"),
        ([*train, "-params", "gamma:5"], r"gamma must be a number in \[0, 1\], got 5"),
        ([*train, "-params", "n_envs:0"], "n_envs must be a whole number >= 1, got 0"),
        ([*train, "-params", "n_envs:2.5"], "n_envs must be a whole number >= 1, got 2.5"),
        ([*train, "--env-kwargs", "bogus:1"], "VisNav-Real-v0 takes no keyword 'bogus'; it takes augment"),
        ([*train, "--env-kwargs", "render_mode:3"], "render_mode must be None or 'rgb_array'"),
        ([*train, "--env-kwargs", "resolution:'84'"], r"resolution must be an int \(image side in pixels\), got '84'"),
        ([*train, "--env-kwargs", f"dataset_path:'{folder / 'none.hdf5'}'"], "none.hdf5' does not exist; pass the path of a compiled"),
        ([*train, "--conf-file", str(folder / "none.yml")], "No such file or directory: .*none.yml"),
        (["evaluate", "--env", "VisNav-Real-v0", "--model", str(folder / "none.zip")], "--model .*none.zip: no such file"),
        (["evaluate", "--env", "VisNav-Real-v0", "--model", str(dataset)], r"room.hdf5 is no model zip \(not a zip file\)"),
        ([*evaluate, "-n", "0"], "-n must be at least 1, got 0"),
        ([*evaluate, "-n", "-3"], "-n must be at least 1, got -3"),
        ([*evaluate, "--n-envs", "0"], "--n-envs must be at least 1, got 0"),
        ([*evaluate, "--seed", "-1"], r"--seed must be at least 0 \(episode k resets with seed \+ k\), got -1"),
        ([*evaluate, "--device", "tpu"], "--device 'tpu' is no torch device: give cpu, cuda or auto"),
        (["evaluate", "--env", "VisNav-Real-v0", "--agent", "shortest_path", "--env-kwargs", "{bad json"],
         "--env-kwargs is not valid JSON .*e.g. '{\"dataset_path\": \"room.hdf5\"}'"),
        (["evaluate", "--env", "VisNav-Real-v0", "--agent", "shortest_path", "--env-kwargs", "[1, 2]"],
         r"--env-kwargs must be a JSON object, got '\[1, 2\]'"),
        (["evaluate", "--env", "VisNav-Real-v0", "--agent", "shortest_path", "--env-kwargs", '{"bogus": 1}'],
         "VisNav-Real-v0 takes no keyword 'bogus'"),
        (["evaluate", "--env", "CartPole-v1", "--agent", "shortest_path"],
         r"sb3-aux evaluate measures navigation in \['VisNav-House-v0', 'VisNav-Real-v0', 'VisNav-Room-v0'\], not 'CartPole-v1'"),
        (["dataset", "info", str(folder / "none.hdf5")], "none.hdf5' does not exist; pass the path of a compiled .hdf5 file"),
        (["dataset", "info", str(dataset), "--out-dir", str(dataset)], r"the pictures' folder .*room.hdf5 is a file: give a folder \(--out-dir\)"),
        (["dataset", "import", str(folder / "nofolder"), "--out", str(folder / "o.hdf5")], "has no info.txt .*one line per capture"),
        (["dataset", "capture", "--house-seed", "-1", "--out", str(folder / "c.hdf5")], "house_seed must be None or a non-negative int, got -1"),
        (["dataset", "capture", "--house-seed", "0", "--out", str(dataset)], r"already exists; choose another path or pass overwrite=True. \(on the command line: --overwrite\)"),
        (["dataset", "capture", "--house-seed", "0", "--resolution", "0", "--out", str(folder / "c.hdf5")], "resolution=0 is too small"),
        (["dataset", "capture", "--house-seed", "0", "--room", "99", "--out", str(folder / "c.hdf5")], r"house 0 has rooms 0..\d+, not 99"),
        (["dataset", "capture", "--house-seed", "0", "--images-per-pose", "0", "--out", str(folder / "c.hdf5")], "images_per_pose must be >= 1, got 0"),
        (["dataset", "capture", "--house-seed", "0", "--position-jitter", "nan", "--out", str(folder / "c.hdf5")], "position_jitter must be a number >= 0, got nan"),
        (["dataset", "capture", "--house-seed", "0", "--yaw-jitter", "-5", "--out", str(folder / "c.hdf5")], "yaw_jitter_deg must be a number >= 0, got -5"),
        (["house", "show", "--seed", "-1", "--out", str(folder / "h.png")], "house_seed must be None or a non-negative int, got -1"),
    ]


N_COMMAND_LINES = 38


@pytest.mark.parametrize("index", range(N_COMMAND_LINES))
def test_a_bad_command_line_gets_one_error_line_and_exit_status_2(room_dataset, tmp_path, capsys, index: int) -> None:  # noqa: F811
    lines = command_lines(room_dataset, tmp_path)
    assert len(lines) == N_COMMAND_LINES
    argv, message = lines[index]
    assert main(argv) == 2, argv
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith(f"sb3-aux {argv[0]}: error: "), error
    assert re.search(message, error[0]), (message, error[0])
    assert not (tmp_path / "c.hdf5").exists() and not (tmp_path / "o.hdf5").exists()
