"""Auxiliary tasks: hand-computed targets and losses, gradients, registry and presets."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from aux_helpers import SMALL_RESOLUTION, room_dataset, room_env_kwargs, small_learner  # noqa: F401  (room_dataset is a fixture)

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.aux_tasks import AUX_TASK_PRESETS, AUX_TASK_REGISTRY, DataSource, resolve_aux_tasks
from sb3_aux.aux_tasks.attention_reconstruction import AttentionReconstruction, attention_loss_terms, combine_attended
from sb3_aux.aux_tasks.pixel_control import DuelingDeconvHead, pixel_change_rewards
from sb3_aux.aux_tasks.reward_prediction import NEGATIVE, POSITIVE, ZERO, reward_classes
from sb3_aux.aux_tasks.value_replay import ValueReplay
from sb3_aux.common.torch_layers import ConvDecoder, n_step_returns

BUILT_IN_TASKS = {
    "value_replay",
    "pixel_control",
    "reward_prediction",
    "depth_prediction",
    "reconstruction",
    "dynamics",
    "attention_reconstruction",
}


def test_n_step_returns_cut_at_episode_end() -> None:
    rewards = th.tensor([[0.0, 1.0, 0.5, 2.0]])
    dones = th.tensor([[0.0, 1.0, 0.0, 0.0]])  # the episode ends after step 1
    returns = n_step_returns(rewards, dones, bootstrap=th.tensor([10.0]), gamma=0.5)
    # step 3: 2 + 0.5 * 10 = 7; step 2: 0.5 + 0.5 * 7 = 4; step 1 (done): 1; step 0: 0 + 0.5 * 1
    assert th.allclose(returns, th.tensor([[0.5, 1.0, 4.0, 7.0]]))


def test_n_step_returns_broadcast_over_cells() -> None:
    rewards = th.tensor([[[1.0, 0.0]], [[0.0, 2.0]]]).reshape(1, 2, 1, 2)  # (B=1, T=2, 1x2 cells)
    returns = n_step_returns(rewards, th.zeros(1, 2), bootstrap=th.tensor([[[4.0, 8.0]]]), gamma=0.5)
    # cell 0: t1 = 0 + 0.5*4 = 2, t0 = 1 + 0.5*2 = 2; cell 1: t1 = 2 + 0.5*8 = 6, t0 = 0 + 3 = 3
    assert th.allclose(returns, th.tensor([[[[2.0, 3.0]], [[2.0, 6.0]]]]))


def test_pixel_change_rewards_hand_computed() -> None:
    frames = th.zeros(1, 2, 3, 6, 6, dtype=th.uint8)
    frames[0, 1, :, 1, 1] = 255  # one pixel of the top-left cell turns white in all channels
    frames[0, 1, 0, 4, 4] = 255  # one pixel of the bottom-right cell changes in the red channel only
    frames[0, 1, :, 0, 0] = 255  # inside the cropped border: ignored
    # A pixel that darkens (top-left cell) and one that brightens (bottom-left): the change is unsigned,
    # and uint8 differences must not wrap around.
    frames[0, 0, :, 2, 2] = frames[0, 1, :, 3, 2] = 200
    rewards = pixel_change_rewards(frames, cell_size=2, crop=1)
    # crop 1 -> 4x4 pixels, cells of 2x2: change 1 in 1 of 4 pixels -> 0.25; 1/3 channels -> 1/12
    dimmed = 200 / 255 / 4
    expected = th.tensor([[[[0.25 + dimmed, 0.0], [dimmed, 1.0 / 12.0]]]])
    assert rewards.shape == (1, 1, 2, 2)
    assert th.allclose(rewards, expected)


def test_dueling_head_is_value_plus_centred_advantage() -> None:
    th.manual_seed(0)
    head = DuelingDeconvHead(in_features=8, n_actions=5, out_size=20)
    features = th.randn(3, 8)
    q_values = head(features)
    value, advantage = head.value_and_advantage(features)
    assert q_values.shape == (3, 5, 20, 20)
    assert th.allclose(q_values.mean(dim=1, keepdim=True), value, atol=1e-6)
    assert th.allclose(q_values - value, advantage - advantage.mean(dim=1, keepdim=True), atol=1e-6)
    # A real dueling head: actions differ (A2C-VN's degenerate form gives identical values).
    assert (q_values.std(dim=1) > 0).any()


@pytest.mark.parametrize("in_size,out_size", [(9, 20), (9, 21), (9, 42), (20, 21), (3, 21)])
def test_conv_decoder_reaches_any_size(in_size: int, out_size: int) -> None:
    decoder = ConvDecoder(4, in_size, 2, out_size)
    assert decoder(th.zeros(1, 4, in_size, in_size)).shape == (1, 2, out_size, out_size)


def test_attention_combination_eq7_on_known_masks() -> None:
    phi_obs, phi_goal = th.full((1, 2, 1, 2), 3.0), th.full((1, 2, 1, 2), 5.0)
    psi_obs = th.tensor([[[[0.0, 0.5]]]])
    psi_goal = th.tensor([[[[1.0, 0.5]]]])
    combined = combine_attended(phi_obs, phi_goal, psi_obs, psi_goal)
    # location 0: psi_g = 1 -> Phi = phi_g = 5; location 1: 0.5 * 0.5 * 3 + 0.5 * 5 = 3.25
    assert th.allclose(combined, th.tensor([[[[5.0, 3.25]], [[5.0, 3.25]]]]))


@pytest.mark.parametrize(
    "reduction,reconstruction,autoencoder,mask_l1",
    [
        # sums over the 3 x 2 x 2 elements of a row: 12 x 0.25; 0 and 12 x 1; 1 and 4 mask locations
        ("sum", [3.0, 3.0], [0.0, 12.0], [1.0, 4.0]),
        ("mean", [0.25, 0.25], [0.0, 1.0], [0.25, 1.0]),
    ],
)
def test_attention_loss_terms_eq8(reduction: str, reconstruction, autoencoder, mask_l1) -> None:
    goal = th.zeros(2, 3, 2, 2)
    reconstructed = th.full((2, 3, 2, 2), 0.5)
    autoencoded = th.zeros(2, 3, 2, 2)
    autoencoded[1] = 1.0
    psi_goal = th.tensor([[[[1.0, 0.0], [0.0, 0.0]]], [[[1.0, 1.0], [1.0, 1.0]]]])
    terms = attention_loss_terms(reconstructed, autoencoded, goal, psi_goal, reduction)
    assert th.allclose(terms.reconstruction, th.tensor(reconstruction))
    assert th.allclose(terms.autoencoder, th.tensor(autoencoder))
    assert th.allclose(terms.mask_l1, th.tensor(mask_l1))


class _Constant(th.nn.Module):
    """A stand-in head that outputs ``value`` in the shape it would: (N, channels, side, side)."""

    def __init__(self, value: float, channels: int, side: int):
        super().__init__()
        self.value, self.channels, self.side = value, channels, side

    def forward(self, features: th.Tensor) -> th.Tensor:
        return th.full((len(features), self.channels, self.side, self.side), self.value)


@pytest.mark.parametrize("reduction", ["sum", "mean"])
def test_attention_task_loss_on_a_hand_computed_example(trained_learner, reduction: str) -> None:
    """Decoder outputs 0.5 everywhere, masks 0.25, goal a pixel checkerboard of black and white:
    against the goal itself (the paper's sums) each pixel is off by 0.5; pooled 4x4 it is grey,
    so the per-element means see no error at all."""
    context = trained_learner.aux_tasks["attention_reconstruction"].context
    task = AttentionReconstruction(context, lambda_m=0.5, reduction=reduction)
    side = SMALL_RESOLUTION
    assert task.size == side // 4  # decoded at the goal pooled 4x4 by default
    mask_side = context.feature_shapes.image_conv[1]
    task.decoder = _Constant(0.5, 3, task.size)
    task.mask_generator = _Constant(0.25, 1, mask_side)
    batch = trained_learner._rollout_batch()
    rows, columns = np.indices((side, side))
    batch.observations["goal"][:] = th.as_tensor(255 * ((rows + columns) % 2), dtype=th.uint8)
    loss = task.loss(batch, trained_learner.policy).loss
    if reduction == "sum":
        expected = 2 * 0.25 * (3 * side * side) + 0.5 * 0.25 * (mask_side * mask_side)
    else:
        expected = 2 * 0.0 + 0.5 * 0.25
    assert loss.item() == pytest.approx(expected, rel=1e-6)


def test_attention_reduction_is_checked(trained_learner) -> None:
    context = trained_learner.aux_tasks["attention_reconstruction"].context
    with pytest.raises(ValueError, match="reduction must be one of 'sum', 'mean'"):
        AttentionReconstruction(context, reduction="l2")


def test_reward_classes() -> None:
    classes = reward_classes(th.tensor([0.0, 1.0, -0.1, 0.0, 0.3]))
    assert classes.tolist() == [ZERO, POSITIVE, NEGATIVE, ZERO, POSITIVE]


@pytest.fixture(scope="module")
def trained_learner(room_dataset):  # noqa: F811
    """An "ours" learner with A2C-VN's reconstruction too, after a few updates: replay filled,
    every built-in head built. At Table 1's learning rate: at the default recipe's twice that, these
    20 updates of 10 samples teach the policy to terminate at every step, and the replay holds no
    window of one episode for the replay tasks' batches."""
    learner = small_learner(room_dataset, {**resolve_aux_tasks("ours"), "reconstruction": {"weight": 0.1}},
                            learning_rate=7e-4)
    learner.learn(200)
    return learner


def _batch_for(learner, task):
    """The batch the learner would give ``task`` now (rollout, shared replay or own sample)."""
    if task.data_source is DataSource.ROLLOUT:
        return learner._rollout_batch()
    if task.own_sampling:
        sequences = task.sample(learner.replay_buffer, learner.replay_batch_size)
    else:
        length = learner.replay_sequence_length
        sequences = learner.replay_buffer.sample(learner.replay_batch_size, length + 1, length)
    assert sequences is not None
    return learner._replay_batch(sequences)


def test_ours_builds_every_built_in_task(trained_learner) -> None:
    assert set(trained_learner.aux_tasks) == BUILT_IN_TASKS
    dynamics = trained_learner.aux_tasks["dynamics"]
    assert (dynamics.forward_weight, dynamics.inverse_weight) == (0.5, 0.5)


@pytest.mark.parametrize("name", sorted(BUILT_IN_TASKS))
def test_gradient_reaches_shared_first_conv(trained_learner, name: str) -> None:
    task = trained_learner.aux_tasks[name]
    first_conv = trained_learner.policy.features_extractor.shared_conv[0].weight
    first_conv.grad = None
    loss = task.loss(_batch_for(trained_learner, task), trained_learner.policy).loss
    assert loss.dim() == 0 and th.isfinite(loss)
    loss.backward()
    assert first_conv.grad is not None and first_conv.grad.abs().sum() > 0


@pytest.mark.parametrize("resolution", [SMALL_RESOLUTION, 128])
def test_reconstructed_images_scale_with_the_observation(room_dataset, resolution: int) -> None:  # noqa: F811
    """Pooled 4x4: 21x21 at 84 px, and scaled with any other image size (a fixed 21 fails from 128 px
    on, where the first conv's 31x31 map is larger than the target)."""
    aux_tasks = {**resolve_aux_tasks("ours"), "reconstruction": {"weight": 0.1}}
    learner = small_learner(room_dataset, aux_tasks, resolution=resolution)
    learner.learn(20)
    batch = learner._rollout_batch()
    conv = batch.features.conv
    for name, features in (("attention_reconstruction", conv.image_conv), ("reconstruction", conv.joint_conv)):
        task = learner.aux_tasks[name]
        assert task.decoder(features).shape[-2:] == (resolution // 4, resolution // 4)
        assert th.isfinite(task.loss(batch, learner.policy).loss)


@pytest.mark.parametrize(
    "aux_tasks,message",
    [
        ({"attention_reconstruction": {"size": 21}},
         "aux task 'attention_reconstruction': size=21 is below the 31x31 conv map the target is decoded from; "
         "give a size >= 31, or leave size out for the image pooled 4x4 (32x32)"),
        ({"reconstruction": {"size": 10}},
         "aux task 'reconstruction': size=10 is below the 14x14 conv map the target is decoded from; "
         "give a size >= 14, or leave size out for the image pooled 4x4 (32x32)"),
        ({"reward_prediction": {"rewarding_fraction": 1.5}},
         "aux task 'reward_prediction': rewarding_fraction must be a number in [0, 1], got 1.5"),
        ({"reward_prediction": {"n_frames": 0}}, "aux task 'reward_prediction': n_frames must be a whole number >= 1, got 0"),
        ({"reward_prediction": {"n_frames": 61}},
         "aux task 'reward_prediction': n_frames=61 needs windows of 61 rows, longer than the 60 rows each "
         "environment's replay holds; give a replay_buffer_size >= 61 or a smaller n_frames"),
        ({"pixel_control": {"cell_size": 14}},
         "aux task 'pixel_control': crop=2 and cell_size=14 give a 8x8 grid of cells on the 128x128 image, smaller "
         "than the 9x9 map its Q values are decoded from; give a cell_size <= 13 or a smaller crop"),
        ({"pixel_control": {"crop": -1}}, "aux task 'pixel_control': crop must be a whole number >= 0, got -1"),
        ({"pixel_control": {"gamma": 1.5}}, "aux task 'pixel_control': gamma must be a number in [0, 1], got 1.5"),
        ({"value_replay": {"gamma": float("nan")}}, "aux task 'value_replay': gamma must be a number in [0, 1], got nan"),
        ({"dynamics": {"hidden_dim": 2.5}}, "aux task 'dynamics': hidden_dim must be a whole number >= 1, got 2.5"),
        ({"dynamics": {"inverse_weight": -0.5}}, "aux task 'dynamics': inverse_weight must be a number >= 0, got -0.5"),
        ({"attention_reconstruction": {"lambda_m": -0.01}},
         "aux task 'attention_reconstruction': lambda_m must be a number >= 0, got -0.01"),
        ({"depth_prediction": {"hidden_channels": 0}},
         "aux task 'depth_prediction': hidden_channels must be a whole number >= 1, got 0"),
    ],
)
def test_options_a_task_cannot_take_fail_with_the_task_named(room_dataset, aux_tasks, message: str) -> None:  # noqa: F811
    """Checked when the task is built, against the policy's feature shapes (128 px: a 31x31 first conv map)."""
    with pytest.raises(ValueError) as error:
        small_learner(room_dataset, aux_tasks, resolution=128)
    assert message in str(error.value)


def test_value_replay_bootstrap_masked_after_episode_end(trained_learner) -> None:
    learner = trained_learner
    length = learner.replay_sequence_length
    sequences = learner.replay_buffer.sample(learner.replay_batch_size, length + 1, length)
    rewards = np.zeros_like(sequences.rewards)
    rewards[:, -2] = 1.0  # the episode's last step earns 1 ...
    starts = np.zeros_like(sequences.episode_starts)
    starts[:, -1] = 1.0  # ... and the bootstrap row begins the next episode
    batch = learner._replay_batch(sequences._replace(rewards=rewards, episode_starts=starts))
    task = ValueReplay(learner.aux_tasks["value_replay"].context, gamma=0.5)
    _, values = learner.policy.action_dist_and_values(batch.features.lstm)
    values = batch.sequences(values.squeeze(-1))[:, :-1]
    # returns: 1 at the last step, 0.5 ** k for k steps before; no bootstrap value at all
    expected_returns = th.tensor([0.5 ** (length - 1 - t) for t in range(length)])
    expected = ((values - expected_returns) ** 2).mean()
    assert th.allclose(task.loss(batch, learner.policy).loss, expected)


def test_reward_prediction_batch_is_balanced(trained_learner) -> None:
    task = trained_learner.aux_tasks["reward_prediction"]
    replay = trained_learner.replay_buffer
    saved_rewards = replay.env_rewards.copy()
    try:
        # One rewarding row in 50: uniform sampling would give ~2% rewarding windows.
        replay.env_rewards[:] = 0.0
        replay.env_rewards[::50] = 1.0
        labels = []
        for _ in range(20):
            sequences = task.sample(replay, 16)
            assert np.all(sequences.episode_starts[:, 1:] == 0)  # the frames lie in one episode
            labels.append(reward_classes(th.as_tensor(sequences.env_rewards[:, -1])))
        labels = th.cat(labels)
        assert (labels == POSITIVE).float().mean() == pytest.approx(0.5, abs=0.01)
        replay.env_rewards[:] = 0.0
        assert np.all(task.sample(replay, 16).env_rewards == 0)  # no rewarding window: all zero
    finally:
        replay.env_rewards[:] = saved_rewards


def _time_limited_learner(dataset, **kwargs) -> AuxA2C:
    """An "ours" learner whose episodes a 4-step time limit cuts, after a few rollouts; the
    environment pays 1 for a success, 0 for anything else."""
    env_kwargs = {**room_env_kwargs(dataset), "max_episode_steps": 4, "wrong_terminate_reward": 0.0}
    learner = AuxA2C("NavPolicy", "VisNav-Real-v0", n_envs=2, env_kwargs=env_kwargs,
                     seed=0, device="cpu", n_steps=8, replay_buffer_size=100, replay_batch_size=2,
                     replay_sequence_length=4, augmentation_start=None, **kwargs)
    return learner.learn(160)


def test_reward_prediction_classifies_what_the_environment_paid_not_the_timeout_bootstrap(room_dataset) -> None:  # noqa: F811
    """sb3-contrib credits a step cut by the time limit with gamma * V, which the environment (no
    terminate, no penalties) never paid: reward prediction must classify 0 there."""
    learner = _time_limited_learner(room_dataset)
    replay = learner.replay_buffer
    credited_only = (replay.rewards != 0) & (replay.env_rewards == 0)
    rows, envs = np.nonzero(credited_only)
    assert len(rows) > 0  # timeouts happened and were bootstrapped
    followed = rows != (replay.pos - 1) % replay.capacity  # the newest rows have no next row yet
    assert np.all(replay.episode_starts[(rows[followed] + 1) % replay.capacity, envs[followed]] == 1)  # episodes' last steps
    task = learner.aux_tasks["reward_prediction"]
    assert set(np.unique(task.sample(replay, 32).env_rewards[:, -1])) <= {0.0, 1.0}
    # A window ending on a cut step: its target is class 0 whatever the credited reward.
    timeout_row = (rows[0] - replay._physical(np.array([0]))[0]) % replay.capacity  # logical position
    sequences = replay.gather(envs[:1], np.array([timeout_row - 2]), 3)
    assert sequences.rewards[0, -1] != 0 and sequences.env_rewards[0, -1] == 0
    batch = learner._replay_batch(sequences)
    logits = task.classifier(batch.sequences(batch.features.conv.joint_conv).flatten(start_dim=1))
    expected = th.nn.functional.cross_entropy(logits, th.tensor([ZERO]))
    assert task.loss(batch, learner.policy).loss.item() == pytest.approx(expected.item())


def test_legacy_reward_prediction_classifies_the_stored_rewards(room_dataset) -> None:  # noqa: F811
    learner = _time_limited_learner(room_dataset, aux_tasks="legacy_ours")
    task = learner.aux_tasks["reward_prediction"]
    classified = task.sample(learner.replay_buffer, 32).rewards[:, -1]
    assert task.bootstrapped and not set(np.unique(classified)) <= {0.0, 1.0}  # bootstrapped timeouts among them


def test_presets_build_exactly_the_papers_tasks() -> None:
    unreal = {"pixel_control", "reward_prediction", "value_replay"}
    ours = unreal | {"depth_prediction", "dynamics", "attention_reconstruction"}  # the paper's section 4 list
    legacy_a2c_vn = unreal | {"depth_prediction", "reconstruction"}
    expected = {
        "paac": set(),
        "unreal": unreal,
        "a2c_vn": unreal | {"reconstruction"},  # its depth is predicted by the reconstruction head
        "ours": ours,
        "ours_no_att": ours - {"attention_reconstruction"},
        "ours_no_att_dyn": ours - {"attention_reconstruction", "dynamics"},
        "legacy_unreal": unreal,
        "legacy_a2c_vn": legacy_a2c_vn,
        "legacy_ours": legacy_a2c_vn | {"dynamics", "attention_reconstruction"},
        "legacy_ours_no_att": legacy_a2c_vn | {"dynamics"},
        "legacy_ours_no_att_dyn": legacy_a2c_vn,
    }
    assert {name: set(resolve_aux_tasks(name)) for name in AUX_TASK_PRESETS} == expected
    table1 = {
        "value_replay": 1.0,
        "pixel_control": 0.8,
        "reward_prediction": 1.0,
        "depth_prediction": 0.02,
        "attention_reconstruction": 0.01,  # Table 1's "image reconstruction"
        "dynamics": 1.0,  # its forward and inverse terms carry Table 1's 0.5 each
    }
    assert {name: options["weight"] for name, options in resolve_aux_tasks("ours").items()} == table1


def test_a2c_vn_preset_is_its_code(room_dataset) -> None:  # noqa: F811
    a2c_vn = resolve_aux_tasks("a2c_vn")
    assert a2c_vn["pixel_control"] == {"weight": 0.05, "cell_size": 2, "crop": 0}
    assert a2c_vn["reconstruction"] == {"weight": 0.1, "size": 42}
    assert a2c_vn["reward_prediction"] == {"weight": 1.0, "hidden_dim": None}  # Linear(3 x 2592 -> 3)
    assert a2c_vn["value_replay"] == {"weight": 1.0}
    learner = small_learner(room_dataset, "a2c_vn").learn(100)
    assert isinstance(learner.aux_tasks["reward_prediction"].classifier, th.nn.Linear)
    pixel_control = learner.aux_tasks["pixel_control"]
    assert pixel_control.head(th.zeros(1, 512)).shape == (1, 5, SMALL_RESOLUTION // 2, SMALL_RESOLUTION // 2)
    assert {"aux/pixel_control", "aux/reconstruction/depth"} <= set(learner.logger.name_to_value)


def test_legacy_presets_keep_what_results_sections_1_to_71_trained() -> None:
    assert resolve_aux_tasks("legacy_ours")["attention_reconstruction"] == {"weight": 0.01, "reduction": "mean"}
    for name in ("legacy_unreal", "legacy_a2c_vn", "legacy_ours", "legacy_ours_no_att", "legacy_ours_no_att_dyn"):
        assert resolve_aux_tasks(name)["reward_prediction"]["targets"] == "stored"
    assert resolve_aux_tasks("legacy_a2c_vn")["reconstruction"] == {"weight": 0.1}
    assert resolve_aux_tasks("legacy_ours")["reconstruction"] == {"weight": 0.01}


def test_aux_options_change_only_the_named_options() -> None:
    ours = resolve_aux_tasks("ours")
    changed = resolve_aux_tasks("ours", {"dynamics": 0.5},
                                {"attention_reconstruction": {"reduction": "mean", "size": 21}, "dynamics": {"hidden_dim": 64}})
    assert changed == {**ours, "attention_reconstruction": {"weight": 0.01, "reduction": "mean", "size": 21},
                       "dynamics": {"weight": 0.5, "hidden_dim": 64}}


@pytest.mark.parametrize(
    "aux_options,message",
    [
        ({"reconstruction": {"size": 42}}, "aux_options names ['reconstruction'], which aux_tasks='ours' lacks"),
        ({"dynamics": {"hiden_dim": 64}}, "aux task 'dynamics' got unknown option(s) ['hiden_dim']"),
        ({"dynamics": 64}, "aux_options must be a dict {task_name: {option: value}}"),
        ({"reward_prediction": {"targets": "bootstrapped"}}, "targets must be one of 'environment', 'stored'"),
    ],
)
def test_bad_aux_options_fail_naming_the_problem(room_dataset, aux_options, message: str) -> None:  # noqa: F811
    with pytest.raises(ValueError) as error:
        small_learner(room_dataset, "ours", aux_options=aux_options)
    assert message in str(error.value)


def test_aux_weights_change_only_the_named_weights() -> None:
    ours = resolve_aux_tasks("ours")
    changed = resolve_aux_tasks("ours", {"depth_prediction": 0.2, "dynamics": 0})
    assert changed == {**ours, "depth_prediction": {"weight": 0.2}, "dynamics": {"weight": 0.0}}
    options = {"pixel_control": {"weight": 1.0, "gamma": 0.9}}
    assert resolve_aux_tasks(options, {"pixel_control": 0.5}) == {"pixel_control": {"weight": 0.5, "gamma": 0.9}}
    assert options["pixel_control"]["weight"] == 1.0  # the caller's dict is not modified


@pytest.mark.parametrize(
    "aux_tasks,aux_weights,message",
    [
        ("paac", {"depth_prediction": 0.2}, "aux_weights names ['depth_prediction'], which aux_tasks='paac' lacks"),
        ("unreal", {"depth": 0.2}, "its tasks: pixel_control, reward_prediction, value_replay"),
        ("ours", {"depth_prediction": -0.2}, "aux task 'depth_prediction': weight must be a number >= 0"),
        ("ours", 0.2, "aux_weights must be a dict {task_name: weight}"),
    ],
)
def test_bad_aux_weights_fail_with_the_configured_tasks(aux_tasks, aux_weights, message: str) -> None:
    with pytest.raises(ValueError) as error:
        resolve_aux_tasks(aux_tasks, aux_weights)
    assert message in str(error.value)


def test_every_built_in_task_is_registered() -> None:
    assert BUILT_IN_TASKS <= set(AUX_TASK_REGISTRY)


@pytest.mark.parametrize(
    "config,message",
    [
        ("oursss", "unknown aux_tasks preset 'oursss'"),
        ({"pixel_controll": {"weight": 1.0}}, "registered aux tasks: attention_reconstruction"),
        ({"pixel_control": {"weight": 1.0, "gama": 0.9}}, "unknown option(s) ['gama']"),
        ({"pixel_control": {"weight": -1.0}}, "weight must be a number >= 0"),
        ({"pixel_control": {"weight": "high"}}, "weight must be a number >= 0"),
        ({"pixel_control": {"weight": float("nan")}}, "aux task 'pixel_control': weight must be a number >= 0, got nan"),
        ({"value_replay": {"weight": float("inf")}}, "aux task 'value_replay': weight must be a number >= 0, got inf"),
    ],
)
def test_bad_configs_fail_with_the_registered_names(config, message: str) -> None:
    with pytest.raises(ValueError) as error:
        resolve_aux_tasks(config)
    assert message in str(error.value)
