"""NavPolicy: the paper's network on sb3-contrib's recurrent policy."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch as th
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.utils import obs_as_tensor

from sb3_aux.aux_a2c import NavPolicy
from sb3_aux.envs.nav_env import navigation_observation_space
from gymnasium import spaces


def _policy(resolution: int = 84) -> NavPolicy:
    th.manual_seed(0)
    return NavPolicy(navigation_observation_space(resolution), spaces.Discrete(5), lambda _: 7e-4)


def _observations(policy: NavPolicy, n: int, seed: int = 0) -> dict[str, th.Tensor]:
    policy.observation_space.seed(seed)
    samples = [policy.observation_space.sample() for _ in range(n)]
    return obs_as_tensor({key: np.stack([s[key] for s in samples]) for key in samples[0]}, policy.device)


def test_a2c_vn_sizes_at_84_pixels() -> None:
    policy = _policy()
    shapes = policy.feature_shapes
    assert shapes.image_conv == (16, 20, 20) and shapes.joint_conv == (32, 9, 9)
    assert policy.features_extractor.fc[1].in_features == 2592 and policy.features_extractor.fc[1].out_features == 512
    assert shapes.pre_lstm == 518 and policy.lstm_actor.input_size == 518 and shapes.lstm == 512
    assert policy.lstm_critic is None  # one LSTM for actor and critic
    assert policy.action_net.in_features == 512 and policy.value_net.in_features == 512


def test_image_and_goal_share_the_first_conv() -> None:
    policy = _policy()
    obs = _observations(policy, 2)
    obs["goal"] = obs["image"].clone()
    conv = policy.features_extractor.encode({key: value.float() / 255.0 for key, value in obs.items()})
    assert th.equal(conv.image_conv, conv.goal_conv)


def test_depth_is_never_a_policy_input() -> None:
    policy = _policy()
    obs = _observations(policy, 3)
    states = policy.zero_lstm_states(3)
    starts = th.ones(3)
    before = policy.extract_nav_features(obs, states, starts).lstm
    obs["depth"] = obs["depth"] * 0.0 + 7.0
    assert th.equal(before, policy.extract_nav_features(obs, states, starts).lstm)
    actions, _ = policy.predict({key: value.numpy() for key, value in obs.items()}, deterministic=True)
    obs["depth"] = obs["depth"] * 0.0
    again, _ = policy.predict({key: value.numpy() for key, value in obs.items()}, deterministic=True)
    assert np.array_equal(actions, again)


def test_critic_gradient_trains_the_shared_trunk() -> None:
    # sb3-contrib's shared_lstm detaches the critic; NavPolicy must not.
    policy = _policy(48)
    obs = _observations(policy, 4)
    states = policy.zero_lstm_states(2)
    values, _, _ = policy.evaluate_actions(obs, th.zeros(4), RNNStates(states, states), th.zeros(4))
    values.sum().backward()
    assert policy.lstm_actor.weight_hh_l0.grad.abs().sum() > 0
    assert policy.features_extractor.shared_conv[0].weight.grad.abs().sum() > 0
    assert policy.action_net.weight.grad is None or policy.action_net.weight.grad.abs().sum() == 0


def test_sequences_match_step_by_step_recurrence() -> None:
    policy = _policy(48)
    obs = _observations(policy, 6)  # 2 sequences of 3 steps, batch-first
    starts = th.tensor([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # a reset at step 2 of sequence 0
    whole = policy.extract_nav_features(obs, policy.zero_lstm_states(2), starts).lstm.reshape(2, 3, -1)
    for seq in range(2):
        state = policy.zero_lstm_states(1)
        for t in range(3):
            row = seq * 3 + t
            step = policy.extract_nav_features({k: v[row : row + 1] for k, v in obs.items()}, state, starts[row : row + 1])
            state = step.lstm_states
            assert th.allclose(step.lstm[0], whole[seq, t], atol=1e-5)


@pytest.mark.parametrize("resolution", [36, 48, 84])
def test_network_sizes_itself_from_the_resolution(resolution: int) -> None:
    policy = _policy(resolution)
    obs = _observations(policy, 2)
    features = policy.extract_nav_features(obs, policy.zero_lstm_states(2), th.ones(2))
    assert features.conv.image_conv.shape[1:] == policy.feature_shapes.image_conv
    assert features.conv.joint_conv.shape[1:] == policy.feature_shapes.joint_conv


@pytest.mark.parametrize("implementation", ["_lstm_steps", "_lstm_over_pieces"])
@pytest.mark.parametrize("n_layers", [1, 2])
def test_lstm_over_episodes_matches_sb3_contrib_step_by_step(implementation: str, n_layers: int) -> None:
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

    from sb3_aux.aux_a2c import policies

    th.manual_seed(0)
    lstm = th.nn.LSTM(6, 5, num_layers=n_layers)
    n_seq, seq_len = 4, 7
    features = th.randn(n_seq * seq_len, 6, requires_grad=True)
    states = (th.randn(n_layers, n_seq, 5), th.randn(n_layers, n_seq, 5))
    starts = th.zeros(n_seq, seq_len)
    starts[0, 3] = starts[1, 0] = starts[2, 1] = starts[2, 6] = 1.0  # sequence 3 has none
    expected, expected_states = RecurrentActorCriticPolicy._process_sequence(features, states, starts.flatten(), lstm)
    output, final_states = getattr(policies, implementation)(features, states, starts.flatten(), lstm)
    assert th.allclose(output, expected, atol=1e-6)
    assert all(th.allclose(a, b, atol=1e-6) for a, b in zip(final_states, expected_states))
    weights = list(lstm.parameters())
    gradients = th.autograd.grad(output.square().sum(), [features, *weights])
    expected_gradients = th.autograd.grad(expected.square().sum(), [features, *weights])
    assert all(th.allclose(a, b, atol=1e-5) for a, b in zip(gradients, expected_gradients))


@pytest.mark.parametrize(
    "space, message",
    [
        (spaces.Box(0, 1, (4,)), "needs a Dict observation space"),
        (spaces.Dict({"image": spaces.Box(0, 255, (3, 84, 84), np.uint8)}), "lacks \\['goal', 'last_action', 'last_reward'\\]"),
    ],
)
def test_wrong_observation_space_fails_clearly(space, message) -> None:
    with pytest.raises(ValueError, match=message):
        NavPolicy(space, spaces.Discrete(5), lambda _progress: 1e-3)


@pytest.mark.parametrize("option, value", [("fc_dim", 0), ("first_conv_channels", -16), ("conv_channels", 32.0)])
def test_trunk_sizes_that_cannot_train_fail_clearly(option: str, value) -> None:
    # fc_dim=0 would build and train on the last action and reward alone, without a word.
    with pytest.raises(ValueError, match=f"{option} must be a whole number >= 1, got {value!r}"):
        NavPolicy(navigation_observation_space(48), spaces.Discrete(5), lambda _progress: 1e-3,
                  features_extractor_kwargs={option: value})


def test_acting_step_matches_sb3_contrib() -> None:
    """NavPolicy's one-row LSTM step (acting, where no gradient is taken, and training) equals
    sb3-contrib's nn.LSTM call, resets included."""
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

    from sb3_aux.aux_a2c.policies import NavPolicy

    th.manual_seed(0)
    lstm = th.nn.LSTM(6, 5)
    features, states = th.randn(4, 6), (th.randn(1, 4, 5), th.randn(1, 4, 5))
    for episode_starts, grad in itertools.product((th.tensor([0.0, 1.0, 0.0, 1.0]), th.zeros(4)), (False, True)):
        expected, expected_states = RecurrentActorCriticPolicy._process_sequence(features, states, episode_starts, lstm)
        with th.set_grad_enabled(grad):
            output, new_states = NavPolicy._process_sequence(features, states, episode_starts, lstm)
        assert output.requires_grad == grad
        assert output.shape == expected.shape and th.allclose(output, expected, atol=1e-6)
        assert all(a.shape == b.shape and th.allclose(a, b, atol=1e-6) for a, b in zip(new_states, expected_states))


def test_lstm_recurrence_backward_is_the_gradient_of_its_forward() -> None:
    """The hand-written backward of the CPU LSTM steps, by finite differences in float64: inputs,
    recurrent weight, both initial states and both final states, resets at two steps."""
    from sb3_aux.aux_a2c.policies import _Recurrence

    th.manual_seed(0)
    seq_len, n_seq, size = 5, 3, 4
    keep = th.ones(seq_len, n_seq, 1, dtype=th.float64)
    keep[2, 0] = keep[0, 1] = 0.0
    inputs = (th.randn(seq_len, n_seq, 4 * size, dtype=th.float64, requires_grad=True),
              th.randn(4 * size, size, dtype=th.float64, requires_grad=True),
              th.randn(n_seq, size, dtype=th.float64, requires_grad=True),
              th.randn(n_seq, size, dtype=th.float64, requires_grad=True),
              keep)
    assert th.autograd.gradcheck(_Recurrence.apply, inputs)
