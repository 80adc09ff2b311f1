"""AuxA2C: construction, defaults, training, logging, save/load, replay files."""

from __future__ import annotations

import base64
import copy
import importlib.util
import json
import pickle
import re
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from aux_helpers import SMALL_RESOLUTION, room_dataset, room_env_kwargs, small_learner  # noqa: F401
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv
from torch import nn
from torch.nn import functional as F

from sb3_aux.aux_a2c import PAPER_TRAINING_FRAMES, AuxA2C
from sb3_aux.aux_a2c.aux_a2c import paper_training_frames
from sb3_aux.aux_tasks import AuxLoss, AuxTask, DataSource, register_aux_task, resolve_aux_tasks
from sb3_aux.envs.dataset_env import DatasetNavEnv
from sb3_aux.envs.nav_env import navigation_observation_space


@register_aux_task("test_user_action_prior")
class UserActionPrior(AuxTask):
    """A task defined outside the package: predict the rollout's action from pre-LSTM features."""

    data_source = DataSource.ROLLOUT

    def __init__(self, context, hidden_dim: int = 8):
        super().__init__(context)
        self.head = nn.Sequential(
            nn.Linear(context.feature_shapes.pre_lstm, hidden_dim), nn.ReLU(), nn.Linear(hidden_dim, context.n_actions)
        )

    def loss(self, batch, policy):
        logits = self.head(batch.features.conv.pre_lstm)
        return AuxLoss(F.cross_entropy(logits, batch.actions))


def _parameters(model: AuxA2C) -> dict[str, th.Tensor]:
    named = {f"policy.{k}": v for k, v in model.policy.state_dict().items()}
    named.update({f"aux.{k}": v for k, v in model.aux_tasks.state_dict().items()})
    return named


def _assert_same_parameters(a: AuxA2C, b: AuxA2C) -> None:
    pa, pb = _parameters(a), _parameters(b)
    assert pa.keys() == pb.keys()
    for key in pa:
        assert th.equal(pa[key], pb[key]), key


def test_defaults_are_the_papers_learner_with_the_default_recipe(room_dataset) -> None:  # noqa: F811
    model = AuxA2C("NavPolicy", "VisNav-Real-v0", env_kwargs=room_env_kwargs(room_dataset), device="cpu")
    assert model.curriculum == {"start": 0.1, "step": 0.1, "threshold": 0.7, "window": 500, "hold_until": 0.2,
                                "full_difficulty_by": 0.4}
    assert model.augmentation_start == ["curriculum", 0.5] and model.learning_rate_drops == [[0.6, 0.5]]
    assert model.env.get_attr("wrong_terminate_reward") == [0.0] * 16  # A2C-VN's, the environments' default
    assert model.n_envs == 16 and model.n_steps == 20
    assert (model.gamma, model.ent_coef, model.vf_coef, model.max_grad_norm) == (0.99, 0.001, 0.5, 0.5)
    assert model.aux_task_config == resolve_aux_tasks("ours")
    assert model.replay_buffer.capacity == 2000 and model.learning_rate == 1.4e-3  # twice Table 1's
    assert model.learning_rate_decay_frames == 4e7
    optimizer = model.policy.optimizer
    assert isinstance(optimizer, th.optim.RMSprop)
    assert optimizer.defaults["alpha"] == 0.99 and optimizer.defaults["eps"] == 1e-5
    in_optimizer = {id(p) for group in optimizer.param_groups for p in group["params"]}
    assert {id(p) for p in model.aux_tasks.parameters()} <= in_optimizer
    assert {id(p) for p in model.policy.parameters()} <= in_optimizer
    assert model.observation_space["image"].shape == (3, SMALL_RESOLUTION, SMALL_RESOLUTION)  # env_kwargs reached it
    assert isinstance(model.env, DummyVecEnv)


def test_paper_budget_by_environment_id(room_dataset) -> None:  # noqa: F811
    assert PAPER_TRAINING_FRAMES == {"VisNav-Real-v0": 10_000_000, "VisNav-House-v0": 8_000_000, "VisNav-Room-v0": 8_000_000}
    model = small_learner(room_dataset, "paac")
    assert paper_training_frames(model.env) == 10_000_000
    bare = DummyVecEnv([lambda: DatasetNavEnv(**room_env_kwargs(room_dataset))])
    unnamed = AuxA2C("NavPolicy", bare, aux_tasks="paac", device="cpu")
    with pytest.raises(ValueError, match="pass total_timesteps"):
        unnamed.learn()


def test_learning_starts_fills_the_replay_before_the_first_update(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "unreal", learning_starts=30)  # 3 rollouts of 2 envs x 5 steps
    initial = copy.deepcopy(_parameters(model))
    model.learn(20)
    assert model._n_updates == 0 and model.replay_buffer.pos == 10
    assert all(th.equal(value, _parameters(model)[key]) for key, value in initial.items())
    model.learn(10, reset_num_timesteps=False)
    assert model._n_updates == 1
    assert not all(th.equal(value, _parameters(model)[key]) for key, value in initial.items())
    with pytest.raises(ValueError, match="learning_starts must be a number >= 0, got -1"):
        small_learner(room_dataset, "paac", learning_starts=-1)


class _LearningRates(BaseCallback):
    """The learning rate of every update: read at the start of the next rollout, and at the end."""

    def __init__(self):
        super().__init__()
        self.rates: list[float] = []

    def _on_rollout_start(self) -> None:
        if "train/learning_rate" in self.logger.name_to_value:
            self.rates.append(self.logger.name_to_value["train/learning_rate"])

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self.rates.append(self.logger.name_to_value["train/learning_rate"])


def test_learning_rate_drops_multiply_the_rate_once_their_share_of_the_frames_is_trained(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", learning_rate=7e-4, learning_rate_drops=[[0.5, 0.5], [0.75, 0.5]],
                          learning_rate_decay_frames=None)
    rates = _LearningRates()
    model.learn(40, callback=rates)  # updates after 10, 20, 30 and 40 frames: 25%, 50%, 75% and 100% of the budget
    assert rates.rates == pytest.approx([7e-4, 3.5e-4, 1.75e-4, 1.75e-4])
    model.save(tmp_path / "model.zip")
    assert AuxA2C.load(tmp_path / "model.zip", device="cpu").learning_rate_drops == [[0.5, 0.5], [0.75, 0.5]]


@pytest.mark.parametrize("options, message", [
    ({"replay_buffer_size": 0}, "replay_buffer_size must be a whole number >= 1, got 0"),
    ({"replay_batch_size": -1}, "replay_batch_size must be a whole number >= 1, got -1"),
    ({"replay_depth_pooling": 0}, "replay_depth_pooling must be a whole number >= 1, got 0"),
    ({"n_steps": 0}, "n_steps must be a whole number >= 1, got 0"),
    ({"replay_sequence_length": 1}, "replay_sequence_length must be a whole number >= 2, got 1"),
    ({"replay_buffer_size": 2e3}, "replay_buffer_size must be a whole number >= 1, got 2000.0"),
    ({"replay_sequence_length": 60}, "replay_sequence_length=60 needs 61 rows per replay sequence, more than the "
     "replay_buffer_size=60 rows kept per environment; give a replay_buffer_size > 60"),
    ({"learning_rate_decay_frames": 0}, "learning_rate_decay_frames must be > 0 frames, or None for no decay, got 0"),
    ({"replay_batching": "each"}, "replay_batching must be one of 'shared', 'per_task'"),
    ({"learning_rate_drops": {0.6: 0.5}}, "learning_rate_drops must be a list of [progress, factor] pairs"),
    ({"learning_rate_drops": [[0.6, 0]]}, "learning_rate_drops: a factor must be > 0, got 0"),
    ({"learning_rate_drops": [[3e6, 0.5]]},
     "learning_rate_drops progress (a fraction of the frames to train) must be a number in [0, 1], got 3000000.0"),
    ({"learning_rate_drops": [0.6]}, "learning_rate_drops: each entry is a [progress, factor] pair"),
    ({"curriculum": {"start": 0.1, "gate": 0.7}}, "curriculum: unknown option(s) ['gate']"),
    ({"curriculum": {"threshold": 2}}, "SuccessGatedCurriculumCallback: threshold must be a number in [0, 1], got 2"),
    ({"curriculum": 0.1}, "curriculum must be a dict of SuccessGatedCurriculumCallback options"),
    ({"augmentation_start": 1.5}, "augmentation_start ('curriculum', a fraction of the frames to train, or the two in a list) "
                                  "must be a number in [0, 1], got 1.5"),
    ({"curriculum": None, "augment": True}, "augmentation_start=['curriculum', 0.5] waits for the curriculum, and curriculum is None"),
    ({"curriculum": {"augment_by": 0.5}}, "curriculum: unknown option(s) ['augment_by']"),
    ({"curriculum": None, "augmentation_start": "curriculum"},
     "augmentation_start='curriculum' waits for the curriculum, and curriculum is None"),
    ({"curriculum": {"augment_last": True}}, "curriculum: unknown option(s) ['augment_last']"),
    ({"gradient_share_interval": 0}, "gradient_share_interval must be a whole number >= 1, got 0"),
    ({"gamma": float("nan")}, "gamma must be a number in [0, 1], got nan"),
    ({"gamma": 5}, "gamma must be a number in [0, 1], got 5"),
    ({"ent_coef": float("nan")}, "ent_coef must be a number >= 0, got nan"),
    ({"vf_coef": -1}, "vf_coef must be a number >= 0, got -1"),
    ({"max_grad_norm": float("nan")}, "max_grad_norm must be a number >= 0, got nan"),
    ({"max_grad_norm": 0}, "max_grad_norm must be > 0, got 0"),
    ({"rms_prop_eps": 0}, "rms_prop_eps must be > 0, got 0"),
    ({"learning_rate": float("inf")}, "learning_rate must be a number >= 0, got inf"),
    ({"aux_tasks": ["pixel_control"]}, "aux_tasks must be a preset name (paac, unreal, a2c_vn, ours, ours_no_att, "
     "ours_no_att_dyn) or a dict {task_name: {'weight': w, **options}}, got ['pixel_control']"),
    ({"aux_tasks": {"pixel_control": 0.8}}, "aux task 'pixel_control': its entry must be a dict of options such as {'weight': 1.0}, got 0.8"),
])
def test_option_values_that_cannot_train_are_refused_by_name(room_dataset, options, message) -> None:  # noqa: F811
    # Left through, these fail deep in the first update, or (the sequence longer than the replay,
    # the negative or zero decay) train without the replay tasks or at another learning rate.
    options = {"aux_tasks": "ours", **options}
    with pytest.raises(ValueError, match=re.escape(message)):
        small_learner(room_dataset, **options)


def test_the_policy_kwargs_given_are_left_as_given(room_dataset) -> None:  # noqa: F811
    # A2C writes its RMSprop settings into policy_kwargs; a dict reused for another model must not carry them.
    policy_kwargs = {"lstm_hidden_size": 64}
    model = small_learner(room_dataset, "paac", policy_kwargs=policy_kwargs)
    assert policy_kwargs == {"lstm_hidden_size": 64}
    assert isinstance(model.policy.optimizer, th.optim.RMSprop) and model.policy.lstm_actor.hidden_size == 64


def test_options_that_build_the_envs_are_refused_beside_built_envs(room_dataset) -> None:  # noqa: F811
    # Ignored, they would leave a user believing the run had 4 envs or the given resolution.
    env = DummyVecEnv([lambda: DatasetNavEnv(**room_env_kwargs(room_dataset))])
    with pytest.raises(ValueError, match=re.escape("n_envs, env_kwargs only apply when env is an environment id")):
        AuxA2C("NavPolicy", env, n_envs=4, env_kwargs={"resolution": 48}, aux_tasks="paac", device="cpu")


def test_paac_has_no_replay_and_trains(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac")
    assert model.replay_buffer is None and len(model.aux_tasks) == 0
    before = copy.deepcopy(model.policy.state_dict())
    model.learn(100)
    assert model.num_timesteps == 100  # 10 rollouts of 2 envs x 5 steps
    assert any(not th.equal(before[k], v) for k, v in model.policy.state_dict().items())
    with pytest.raises(ValueError, match="no replay"):
        model.save_replay_buffer("unused.pkl")


def test_learning_logs_every_aux_loss(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "ours")
    model.learn(200)
    logged = model.logger.name_to_value
    for name in resolve_aux_tasks("ours"):
        assert f"aux/{name}" in logged, name
    expected_total = sum(options["weight"] * logged[f"aux/{name}"] for name, options in resolve_aux_tasks("ours").items())
    assert logged["aux/total"] == pytest.approx(expected_total, rel=1e-4)


def test_same_seed_same_weights(room_dataset) -> None:  # noqa: F811
    # Built and trained one after the other: like SB3, seeding happens at construction.
    first = small_learner(room_dataset, "ours", seed=3)
    first.learn(150)
    second = small_learner(room_dataset, "ours", seed=3)
    second.learn(150)
    _assert_same_parameters(first, second)
    third = small_learner(room_dataset, "ours", seed=4)
    third.learn(150)
    assert not all(th.equal(a, b) for a, b in zip(_parameters(first).values(), _parameters(third).values()))


def test_user_task_trains_and_survives_save_load(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, {"test_user_action_prior": {"weight": 0.5, "hidden_dim": 4}, "value_replay": {}})
    head_before = copy.deepcopy(model.aux_tasks["test_user_action_prior"].state_dict())
    model.learn(100)
    assert "aux/test_user_action_prior" in model.logger.name_to_value
    head_after = model.aux_tasks["test_user_action_prior"].state_dict()
    assert any(not th.equal(head_before[k], v) for k, v in head_after.items())
    model.save(tmp_path / "user.zip")
    loaded = AuxA2C.load(tmp_path / "user.zip", device="cpu")
    assert loaded.aux_task_config["test_user_action_prior"] == {"weight": 0.5, "hidden_dim": 4}
    _assert_same_parameters(model, loaded)


def test_save_load_predict_identical_and_continue_identically(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "ours")
    model.learn(200)
    model.save(tmp_path / "model.zip")
    model.save_replay_buffer(tmp_path / "replay.pkl")
    loaded = AuxA2C.load(tmp_path / "model.zip", device="cpu")
    loaded.load_replay_buffer(tmp_path / "replay.pkl", truncate_last_traj=False)
    _assert_same_parameters(model, loaded)

    # predict: same actions and LSTM states over a few steps
    obs = model.env.reset()
    states = (None, None)
    starts = np.ones(model.n_envs, dtype=bool)
    for _ in range(4):
        action_a, state_a = model.predict(obs, state=states[0], episode_start=starts, deterministic=True)
        action_b, state_b = loaded.predict(obs, state=states[1], episode_start=starts, deterministic=True)
        assert np.array_equal(action_a, action_b)
        assert all(np.array_equal(x, y) for x, y in zip(state_a, state_b))
        states = (state_a, state_b)
        obs, _, starts, _ = model.env.step(action_a)

    # continuing: one more update on the same rollout gives the same weights (optimizer state restored)
    loaded.rollout_buffer = copy.deepcopy(model.rollout_buffer)
    loaded.set_logger(configure(None, []))
    for learner in (model, loaded):
        np.random.seed(0)
        learner.train()
    _assert_same_parameters(model, loaded)
    assert len(loaded.policy.optimizer.state) == len(model.policy.optimizer.state) > 0


def _with_pickled_payload(model_path: Path, crafted: Path, marker: Path) -> None:
    """A copy of a model zip whose pickled ``policy_class`` creates ``marker`` when unpickled."""
    with zipfile.ZipFile(model_path) as source, zipfile.ZipFile(crafted, "w") as target:
        for item in source.infolist():
            content = source.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                data["policy_class"][":serialized:"] = base64.b64encode(pickle.dumps(_Touch(marker))).decode()
                content = json.dumps(data).encode()
            target.writestr(item, content)


class _Touch:
    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (self.marker.touch, ())


def test_weights_load_without_unpickling_and_predict_as_the_model(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "ours")
    model.learn(100)
    model.save(tmp_path / "model.zip")
    space, actions = model.observation_space, model.action_space
    weights = AuxA2C.load_weights(tmp_path / "model.zip", space, actions, device="cpu")
    _assert_same_parameters(model, weights)
    assert weights.num_timesteps == 100 and weights.aux_task_config == model.aux_task_config
    obs = model.env.reset()
    starts = np.ones(model.n_envs, dtype=bool)
    assert np.array_equal(model.predict(obs, episode_start=starts, deterministic=True)[0],
                          weights.predict(obs, episode_start=starts, deterministic=True)[0])

    marker = tmp_path / "code-ran"
    _with_pickled_payload(tmp_path / "model.zip", tmp_path / "crafted.zip", marker)
    AuxA2C.load_weights(tmp_path / "crafted.zip", space, actions, device="cpu")
    assert not marker.exists()  # the pickle was never read
    with pytest.raises(Exception):
        AuxA2C.load(tmp_path / "crafted.zip", device="cpu")  # SB3's load runs it (then fails on what it returned)
    assert marker.exists()

    with pytest.raises(ValueError, match="train and evaluate at the same resolution"):
        AuxA2C.load_weights(tmp_path / "model.zip", navigation_observation_space(84), actions, device="cpu")


class _CountingTrunk:
    """Counts the trunk passes over replay sequences of one learner (its ``_trunk_pass`` calls on
    data with rewards: the rollout's has none)."""

    def __init__(self, learner: AuxA2C):
        self.calls = 0
        trunk_pass = learner._trunk_pass

        def counted(data):
            self.calls += data.rewards is not None
            return trunk_pass(data)

        learner._trunk_pass = counted


@pytest.mark.parametrize("batching, trunk_passes", [("shared", 2), ("per_task", 4)])
def test_replay_batching_draws_one_batch_or_one_per_task(room_dataset, batching: str, trunk_passes: int) -> None:  # noqa: F811
    """Value replay, pixel control and depth prediction read the shared batch (one trunk pass) or a
    batch each (three); reward prediction always samples its own (one more)."""
    model = small_learner(room_dataset, "ours_no_att_dyn", replay_batching=batching)
    model.learn(100)
    trunk = _CountingTrunk(model)
    model.train()
    assert trunk.calls == trunk_passes


def test_gradient_shares_are_logged_on_the_shared_first_conv(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, "ours", gradient_share_interval=1)
    model.learn(100)
    logged = model.logger.name_to_value
    batch = model._rollout_batch()
    first_conv = list(model.policy.features_extractor.shared_conv[0].parameters())
    task = model.aux_tasks["attention_reconstruction"]
    weighted = model.aux_task_config["attention_reconstruction"]["weight"] * task.loss(batch, model.policy).loss
    grads = th.autograd.grad(weighted, first_conv)
    assert all(f"grad_share/{name}" in logged for name in resolve_aux_tasks("ours"))
    assert logged["grad_norm/a2c"] > 0 and logged["train/grad_norm"] > 0
    # The logged norm is that of the weighted loss's gradient on the first conv, recomputed here.
    model.train()
    expected = float(th.sqrt(sum((grad ** 2).sum() for grad in grads)))
    assert model.logger.name_to_value["grad_norm/attention_reconstruction"] == pytest.approx(expected, rel=1e-4)
    shares = model.logger.name_to_value
    assert shares["grad_share/dynamics"] == pytest.approx(shares["grad_norm/dynamics"] / shares["grad_norm/a2c"])


def test_gradient_shares_read_back_from_the_printed_tables(room_dataset, tmp_path, capsys) -> None:  # noqa: F811
    """benchmarks/gradient_shares.py reads SB3's stdout tables (rl-zoo3's train.log) back."""
    spec = importlib.util.spec_from_file_location("gradient_shares", Path(__file__).parents[1] / "benchmarks" / "gradient_shares.py")
    gradient_shares = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gradient_shares)
    model = small_learner(room_dataset, "ours", gradient_share_interval=1)
    model.set_logger(configure(None, ["stdout"]))
    model.learn(100, log_interval=2)  # a table every 2 rollouts of 10 frames
    (tmp_path / "train.log").write_text(capsys.readouterr().out)
    tables = gradient_shares.logged_tables(tmp_path / "train.log")
    assert list(tables.index) == [20, 40, 60, 80, 100]
    shares = tables["grad_share/attention_reconstruction"]
    norms = tables["grad_norm/attention_reconstruction"] / tables["grad_norm/a2c"]
    assert (shares > 0).all() and np.allclose(shares, norms, rtol=1e-2)  # printed to 3 significant digits


def test_gradient_shares_leave_training_unchanged(room_dataset) -> None:  # noqa: F811
    # Each built and trained in turn: building seeds the global generators that acting draws from.
    measured, plain = (small_learner(room_dataset, "ours", **options).learn(100)
                       for options in ({"gradient_share_interval": 2}, {}))
    for (name, a), b in zip(measured.policy.state_dict().items(), plain.policy.state_dict().values()):
        assert th.equal(a, b), name


def test_load_refuses_other_aux_tasks(room_dataset, tmp_path) -> None:  # noqa: F811
    # rl-zoo3's -i passes the --method's aux_tasks to load: a mismatch must not pass silently.
    small_learner(room_dataset, "paac").save(tmp_path / "paac.zip")
    assert AuxA2C.load(tmp_path / "paac.zip", device="cpu", aux_tasks="paac").aux_task_config == {}
    with pytest.raises(ValueError, match="was trained with the aux tasks"):
        AuxA2C.load(tmp_path / "paac.zip", device="cpu", aux_tasks="ours")


def test_aux_weights_replace_preset_weights_and_are_checked_on_load(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "unreal", aux_weights={"pixel_control": 0.1})
    assert model.aux_task_config == {**resolve_aux_tasks("unreal"), "pixel_control": {"weight": 0.1}}
    model.save(tmp_path / "model.zip")
    # rl-zoo3's -i passes the run's aux_tasks and aux_weights to load: both are checked.
    loaded = AuxA2C.load(tmp_path / "model.zip", device="cpu", aux_tasks="unreal", aux_weights={"pixel_control": 0.1})
    assert loaded.aux_task_config == model.aux_task_config
    with pytest.raises(ValueError, match="was trained with the aux tasks"):
        AuxA2C.load(tmp_path / "model.zip", device="cpu", aux_tasks="unreal")
    with pytest.raises(ValueError, match="aux_weights=\\{'pixel_control': 0.8\\}"):
        AuxA2C.load(tmp_path / "model.zip", device="cpu", aux_weights={"pixel_control": 0.8})


def test_load_replay_truncates_last_trajectories(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "unreal")
    model.learn(100)
    model.save_replay_buffer(tmp_path / "replay.pkl")
    model.load_replay_buffer(tmp_path / "replay.pkl")  # default: truncate
    next_row = model.replay_buffer.pos
    model.learn(10, reset_num_timesteps=False)
    assert np.all(model.replay_buffer.episode_starts[next_row] == 1.0)


def test_unknown_task_fails_at_construction(room_dataset) -> None:  # noqa: F811
    with pytest.raises(ValueError, match="registered aux tasks: .*test_user_action_prior"):
        small_learner(room_dataset, {"no_such_task": {"weight": 1.0}})


def test_progress_bar_and_tensorboard_log(room_dataset, tmp_path) -> None:  # noqa: F811
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = small_learner(room_dataset, "unreal", tensorboard_log=str(tmp_path))
    model.learn(200, progress_bar=True, log_interval=1)
    runs = list(tmp_path.iterdir())
    assert [run.name for run in runs] == ["AuxA2C_1"]
    events = EventAccumulator(str(runs[0]))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"aux/pixel_control", "aux/reward_prediction", "aux/value_replay", "aux/total"} <= tags


class _Corrupting(gym.Wrapper):
    """Returns a NaN reward, or a NaN depth pixel, from its ``after``-th step on."""

    def __init__(self, env: gym.Env, what: str, after: int):
        super().__init__(env)
        self.what, self.after, self.steps = what, after, 0

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if self.steps >= self.after:
            if self.what == "reward":
                reward = float("nan")
            else:
                observation = {**observation, "depth": observation["depth"].copy()}
                observation["depth"][0, 3, 4] = np.inf
        return observation, reward, terminated, truncated, info


@register_aux_task("test_nan_after_two_updates")
class NanAfterTwoUpdates(AuxTask):
    """A faulty user task: finite for two updates, then NaN."""

    data_source = DataSource.ROLLOUT

    def __init__(self, context):
        super().__init__(context)
        self.calls = 0

    def loss(self, batch, policy):
        self.calls += 1
        value = batch.features.conv.pre_lstm.mean() * 0.0
        return AuxLoss(value if self.calls <= 2 else value + float("nan"))


@pytest.mark.parametrize("what, message", [
    ("reward", "environment 1 returned a non-finite reward (nan) at rollout step 2 (frame 24): rewards and observations "
     "must be finite"),
    ("depth", "environment 1 returned a non-finite observation 'depth' (inf) at rollout step 2"),
])
def test_a_non_finite_reward_or_observation_stops_training_by_name(room_dataset, what, message) -> None:  # noqa: F811
    """The third step of env 1 in the third rollout (frames 20-29 of 2 envs x 5 steps) is corrupted."""
    envs = [lambda: DatasetNavEnv(**room_env_kwargs(room_dataset)),
            lambda: _Corrupting(DatasetNavEnv(**room_env_kwargs(room_dataset)), what, after=13)]
    model = AuxA2C("NavPolicy", DummyVecEnv(envs), aux_tasks="unreal", n_steps=5, replay_buffer_size=60,
                   replay_batch_size=2, replay_sequence_length=4, seed=0, device="cpu", augmentation_start=None)
    with pytest.raises(ValueError, match=re.escape(message)):
        model.learn(100)
    assert model._n_updates == 2 and model.num_timesteps == 24  # stopped in the third rollout
    assert all(th.isfinite(value).all() for value in _parameters(model).values())
    assert np.isfinite(model.replay_buffer.rewards).all()  # the bad rollout never reached the replay


def test_a_non_finite_task_loss_stops_training_before_the_update_by_name(room_dataset) -> None:  # noqa: F811
    model = small_learner(room_dataset, {"test_nan_after_two_updates": {"weight": 1.0}, "value_replay": {"weight": 1.0}})
    with pytest.raises(ValueError, match=re.escape("at update 2 aux task 'test_nan_after_two_updates''s weighted loss is nan")):
        model.learn(100)
    assert model._n_updates == 2 and all(th.isfinite(value).all() for value in _parameters(model).values())


def test_a_model_saved_before_the_default_recipe_loads_without_its_schedules(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "paac", augment=True)
    model.save(tmp_path / "model.zip")
    loaded = AuxA2C.load(tmp_path / "model.zip", device="cpu")
    assert loaded.curriculum == {"start": 0.1, "step": 0.1, "threshold": 0.7, "window": 500, "hold_until": 0.2,
                                 "full_difficulty_by": 0.4}
    assert loaded.augmentation_start == ["curriculum", 0.5] and loaded.learning_rate_drops == [[0.6, 0.5]]
    # The same zip as an older sb3-aux wrote it: no schedule options among the saved attributes.
    with zipfile.ZipFile(tmp_path / "model.zip") as source, zipfile.ZipFile(tmp_path / "old.zip", "w") as target:
        for item in source.infolist():
            content = source.read(item)
            if item.filename == "data":
                data = json.loads(content)
                assert {"curriculum", "augmentation_start", "learning_rate_drops"} <= data.keys()
                content = json.dumps({k: v for k, v in data.items()
                                      if k not in ("curriculum", "augmentation_start", "learning_rate_drops")}).encode()
            target.writestr(item, content)
    old = AuxA2C.load(tmp_path / "old.zip", device="cpu")
    assert old.curriculum is None and old.augmentation_start is None and old.learning_rate_drops is None
    assert AuxA2C.load(tmp_path / "old.zip", device="cpu", curriculum={"start": 0.2}).curriculum == {"start": 0.2}
    with pytest.raises(ValueError, match="curriculum: unknown option"):
        AuxA2C.load(tmp_path / "model.zip", device="cpu", curriculum={"begin": 0.2})
