"""The update's fast paths against a plain reference implementation: same losses and gradients.

The learner's trunk pass stacks the observation and goal images before converting them, convolves
each distinct goal once (and the attention task masks and decodes each once), lays the maps out
channels-last on a CPU and steps its LSTM with the LSTM's equations. The reference here converts and
convolves each image key on its own, every row's goal included, and steps the LSTM with
sb3-contrib's ``_process_sequence`` (one ``nn.LSTM`` call per row where an episode starts inside a
sequence); the loss (every aux task of "ours" plus A2C-VN's reconstruction) and its gradient on every
trained parameter must agree to float tolerance.
"""

from __future__ import annotations

import types

import pytest
import torch as th
from aux_helpers import room_dataset, small_learner  # noqa: F401  (room_dataset is a fixture)
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from stable_baselines3.common.preprocessing import preprocess_obs

from sb3_aux.aux_a2c.aux_a2c import AuxA2C, SequenceData
from sb3_aux.aux_a2c.policies import POLICY_INPUT_KEYS, ConvFeatures, NavFeatures
from sb3_aux.aux_tasks import resolve_aux_tasks
from sb3_aux.aux_tasks.base import AuxBatch


def reference_trunk_pass(learner: AuxA2C, data: SequenceData) -> AuxBatch:
    """The trunk pass written plainly: each image key preprocessed and convolved alone, then
    sb3-contrib's LSTM loop (one row at a time where an episode starts inside a sequence)."""
    policy = learner.policy
    extractor = policy.features_extractor
    inputs = preprocess_obs({key: data.observations[key] for key in POLICY_INPUT_KEYS}, policy.observation_space,
                            policy.normalize_images)
    image_conv, goal_conv = extractor.shared_conv(inputs["image"]), extractor.shared_conv(inputs["goal"])
    joint_conv = extractor.joint_conv(th.cat([image_conv, goal_conv], dim=1))
    pre_lstm = th.cat([extractor.fc(joint_conv), inputs["last_action"], inputs["last_reward"]], dim=1)
    lstm, states = RecurrentActorCriticPolicy._process_sequence(pre_lstm, data.initial_states, data.trunk_starts,
                                                                policy.lstm_actor)
    every_row = th.arange(len(goal_conv))
    features = NavFeatures(ConvFeatures(image_conv, goal_conv, goal_conv, every_row, joint_conv, pre_lstm), lstm, states)
    return AuxBatch(data.observations, features, data.actions, data.rewards, data.env_rewards, data.episode_starts,
                    data.n_seq, data.seq_len)


def loss_and_gradients(learner: AuxA2C, data) -> tuple[float, list[th.Tensor]]:
    parameters = learner._trained_parameters()
    loss = learner._update_loss(data)
    gradients = th.autograd.grad(loss, parameters, allow_unused=True)
    return loss.item(), [th.zeros_like(p) if g is None else g for p, g in zip(parameters, gradients)]


CUDA = pytest.param("cuda", marks=pytest.mark.skipif(not th.cuda.is_available(), reason="no CUDA device here"))


@pytest.mark.parametrize("device", ["cpu", CUDA])
@pytest.mark.parametrize("batching", ["shared", "per_task"])
def test_update_matches_the_reference_implementation(room_dataset, batching: str, device: str) -> None:  # noqa: F811
    """On a CPU the fast paths are the equations' LSTM and channels-last maps; on CUDA the packed
    episode pieces (cuDNN) and NCHW maps."""
    learner = small_learner(room_dataset, {**resolve_aux_tasks("ours"), "reconstruction": {"weight": 0.1}},
                            n_envs=4, n_steps=10, replay_batch_size=6, replay_sequence_length=8, replay_batching=batching,
                            device=device)
    learner.learn(400)
    learner.policy.set_training_mode(True)
    data = learner._update_data()
    assert set(data.task_data) == set(learner.aux_tasks)  # every task has its batch
    interior_starts = [d.trunk_starts.reshape(d.n_seq, d.seq_len)[:, 1:].sum().item() for d in data.task_data.values()]
    assert data.rollout.trunk_starts.reshape(4, 10)[:, 1:].sum() > 0 and max(interior_starts) > 0  # resets inside
    conv = learner._trunk_pass(data.rollout).features.conv
    assert len(conv.distinct_goal_conv) < len(conv.goal_conv)  # goals convolved once for several rows

    with th.backends.cudnn.flags(enabled=True, allow_tf32=False):  # CUDA: full float32 on both sides
        loss, gradients = loss_and_gradients(learner, data)
        learner._trunk_pass = types.MethodType(reference_trunk_pass, learner)
        expected_loss, expected_gradients = loss_and_gradients(learner, data)

    assert loss == pytest.approx(expected_loss, rel=1e-5)
    for parameter, gradient, expected in zip(learner._trained_parameters(), gradients, expected_gradients):
        scale = expected.abs().max().item()
        assert th.allclose(gradient, expected, rtol=1e-4, atol=1e-5 * max(scale, 1e-8)), parameter.shape
    assert any(gradient.abs().sum() > 0 for gradient in gradients)


@pytest.mark.skipif(not th.cuda.is_available(), reason="no CUDA device here")
def test_training_on_cuda_and_loading_on_a_cpu(room_dataset, tmp_path) -> None:  # noqa: F811
    """``device="cuda"`` trains (every weight finite, and changed), and its model loads onto a CPU."""
    learner = small_learner(room_dataset, "ours", n_envs=2, n_steps=5, device="cuda")
    initial = th.nn.utils.parameters_to_vector(learner.policy.parameters()).detach().cpu()
    learner.learn(100)
    trained = th.nn.utils.parameters_to_vector(learner.policy.parameters()).detach().cpu()
    assert th.isfinite(trained).all() and not th.equal(trained, initial)
    learner.save(tmp_path / "model.zip")
    loaded = AuxA2C.load(tmp_path / "model.zip", device="cpu")
    assert th.equal(th.nn.utils.parameters_to_vector(loaded.policy.parameters()).detach(), trained)
