"""NavPolicy: the paper's recurrent actor-critic network, on sb3-contrib's recurrent policy.

Observation image and goal image share the first conv layer; the two maps are concatenated,
pass two more conv layers and an FC layer; one-hot last action and last reward are appended;
one LSTM feeds both the actor and the critic. ``depth`` is in the observation as a training
target for auxiliary tasks and is never read here.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_aux.common.checks import check_count
from sb3_aux.common.torch_layers import conv_output_shape

POLICY_INPUT_KEYS = ("image", "goal", "last_action", "last_reward")
"""Observation keys the network reads; every other key (``depth``) is an aux-task target only."""


class ConvFeatures(NamedTuple):
    """Outputs of :class:`NavFeaturesExtractor` for a batch of N observations."""

    image_conv: th.Tensor
    """(N, C1, h1, w1) shared first conv on the observation image (C1=16, 20x20 at 84 px)."""
    goal_conv: th.Tensor
    """(N, C1, h1, w1) the same conv on the goal image."""
    joint_conv: th.Tensor
    """(N, C2, h2, w2) the two maps concatenated, then two convs (C2=32, 9x9 at 84 px)."""
    pre_lstm: th.Tensor
    """(N, fc_dim + n_actions + 1) FC output with one-hot last action and last reward appended."""


class NavFeatures(NamedTuple):
    """Every intermediate feature of one trunk pass, for the actor-critic and the aux heads."""

    conv: ConvFeatures
    lstm: th.Tensor
    """(N, lstm_hidden_size) LSTM output, read by the actor, the critic and some aux heads."""
    lstm_states: tuple[th.Tensor, th.Tensor]
    """(n_layers, n_seq, lstm_hidden_size) hidden and cell state after the last step."""


class NavFeatureShapes(NamedTuple):
    """Per-sample shapes of :class:`NavFeatures`, from which aux tasks size their heads."""

    image_conv: tuple[int, int, int]
    joint_conv: tuple[int, int, int]
    pre_lstm: int
    lstm: int


def check_navigation_space(observation_space: spaces.Space) -> None:
    """Fail clearly unless the space is a navigation Dict space (docs/ENVIRONMENTS.md)."""
    fix = "use an sb3-aux environment (VisNav-House-v0, VisNav-Real-v0) or one with the same observation space"
    if not isinstance(observation_space, spaces.Dict):
        raise ValueError(f"NavPolicy needs a Dict observation space with {POLICY_INPUT_KEYS}, got {observation_space}: {fix}.")
    missing = [key for key in POLICY_INPUT_KEYS if key not in observation_space.spaces]
    if missing:
        raise ValueError(f"NavPolicy's observation space lacks {missing} (it has {list(observation_space.spaces)}): {fix}.")
    image, goal = observation_space["image"], observation_space["goal"]
    if image.shape != goal.shape or len(image.shape) != 3 or image.dtype != np.uint8:
        raise ValueError(
            f"NavPolicy needs 'image' and 'goal' of one (3, H, W) uint8 shape, got {image.shape} {image.dtype} "
            f"and {goal.shape} {goal.dtype}: {fix}."
        )


class NavFeaturesExtractor(BaseFeaturesExtractor):
    """Conv trunk with the first layer shared by observation and goal (A2C-VN's sizes by default).

    :param observation_space: Dict space with ``image`` and ``goal`` (3, H, W) uint8,
        ``last_action`` (n_actions,) and ``last_reward`` (1,)
    :param first_conv_channels: channels of the shared first conv (8x8, stride 4)
    :param conv_channels: channels of the two joint convs (4x4 stride 2, then 1x1)
    :param fc_dim: size of the FC layer after the convs
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        first_conv_channels: int = 16,
        conv_channels: int = 32,
        fc_dim: int = 512,
    ):
        check_navigation_space(observation_space)
        for name, value in (("first_conv_channels", first_conv_channels), ("conv_channels", conv_channels), ("fc_dim", fc_dim)):
            check_count(name, value)
        image_shape = observation_space["image"].shape
        n_actions = observation_space["last_action"].shape[0]
        super().__init__(observation_space, features_dim=fc_dim + n_actions + 1)
        self.shared_conv = nn.Sequential(nn.Conv2d(image_shape[0], first_conv_channels, kernel_size=8, stride=4), nn.ReLU())
        self.image_conv_shape = conv_output_shape(self.shared_conv, image_shape)
        self.joint_conv = nn.Sequential(
            nn.Conv2d(2 * first_conv_channels, conv_channels, kernel_size=4, stride=2),
            nn.ReLU(),
            nn.Conv2d(conv_channels, conv_channels, kernel_size=1),
            nn.ReLU(),
        )
        joint_input_shape = (2 * first_conv_channels, *self.image_conv_shape[1:])
        self.joint_conv_shape = conv_output_shape(self.joint_conv, joint_input_shape)
        self.fc = nn.Sequential(nn.Flatten(), nn.Linear(math.prod(self.joint_conv_shape), fc_dim), nn.ReLU())

    def encode(self, observations: dict[str, th.Tensor]) -> ConvFeatures:
        """Preprocessed observations (images in [0, 1]) of N samples -> all conv-stage features."""
        # One call for both images: the layer is shared, and one larger batch runs faster.
        image_conv, goal_conv = self.shared_conv(th.cat([observations["image"], observations["goal"]])).chunk(2)
        joint_conv = self.joint_conv(th.cat([image_conv, goal_conv], dim=1))
        pre_lstm = th.cat([self.fc(joint_conv), observations["last_action"], observations["last_reward"]], dim=1)
        return ConvFeatures(image_conv, goal_conv, joint_conv, pre_lstm)

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        """(N, ...) preprocessed observations -> (N, features_dim) LSTM input."""
        return self.encode(observations).pre_lstm


def lstm_over_episodes(
    features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor, lstm: nn.LSTM
) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
    """sb3-contrib's ``_process_sequence`` for training batches, without its per-step loop.

    Where an episode starts inside a sequence, sb3-contrib steps the LSTM one row at a time
    (each step re-reading the weights, slow on a CPU). Here every episode piece becomes its own
    sequence of one packed LSTM call: the same outputs, one fused pass.

    :param features: (n_seq * seq_len, input_size) LSTM inputs, sequence-major
    :param lstm_states: (n_layers, n_seq, hidden) hidden and cell states before each sequence
    :param episode_starts: (n_seq * seq_len,) 1 where the state is reset before the row
    :return: (n_seq * seq_len, hidden) outputs and the (n_layers, n_seq, hidden) final states
    """
    n_seq = lstm_states[0].shape[1]
    starts = episode_starts.reshape(n_seq, -1) > 0.5
    if not starts.any():
        return RecurrentActorCriticPolicy._process_sequence(features, lstm_states, episode_starts, lstm)
    seq_len = starts.shape[1]
    piece_starts = starts.clone()
    piece_starts[:, 0] = True
    piece_of_row = th.cumsum(piece_starts.flatten(), 0) - 1  # pieces are contiguous rows
    first_row = th.nonzero(piece_starts.flatten()).flatten()
    n_pieces = len(first_row)
    lengths = th.bincount(piece_of_row, minlength=n_pieces)
    position = th.arange(len(piece_of_row), device=features.device) - first_row[piece_of_row]
    padded = features.new_zeros(n_pieces, int(lengths.max()), features.shape[1])
    padded[piece_of_row, position] = features
    # A piece that opens a sequence continues that sequence's state unless an episode starts there.
    keep = (~starts[:, 0]).to(features.dtype).view(1, n_seq, 1)
    opens_sequence = first_row % seq_len == 0
    sequence_of_piece = first_row // seq_len
    initial = []
    for state in lstm_states:
        piece_state = state.new_zeros(state.shape[0], n_pieces, state.shape[2])
        piece_state[:, opens_sequence] = (state * keep)[:, sequence_of_piece[opens_sequence]]
        initial.append(piece_state)
    packed = nn.utils.rnn.pack_padded_sequence(padded, lengths.cpu(), batch_first=True, enforce_sorted=False)
    output, (hidden, cell) = lstm(packed, tuple(initial))
    output, _ = nn.utils.rnn.pad_packed_sequence(output, batch_first=True)
    last_piece = piece_of_row.view(n_seq, seq_len)[:, -1]
    return output[piece_of_row, position], (hidden[:, last_piece], cell[:, last_piece])


class NavPolicy(RecurrentActorCriticPolicy):
    """Recurrent actor-critic with one LSTM shared by actor and critic (the paper's figure 3).

    sb3-contrib's ``shared_lstm`` option detaches the critic from the LSTM; here the value
    loss trains the whole trunk, as in PAAC/A2C-VN, so :meth:`evaluate_actions` is redefined
    on top of :meth:`extract_nav_features`. Everything else (LSTM state handling,
    ``_process_sequence``, ``predict(obs, state, episode_start, deterministic)``) is
    sb3-contrib's.

    :param observation_space: the navigation Dict observation space
    :param action_space: Discrete action space
    :param lr_schedule: learning-rate schedule (only ``lr_schedule(1)`` is used here)
    :param net_arch: MLP layers between the LSTM and the actor / critic heads; none by default
    :param lstm_hidden_size: LSTM size (512 as in A2C-VN)
    :param n_lstm_layers: number of LSTM layers
    :param use_sde: accepted because SB3 passes it; must be False (discrete actions)
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Discrete,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        ortho_init: bool = True,
        use_sde: bool = False,
        features_extractor_class: type[BaseFeaturesExtractor] = NavFeaturesExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        lstm_hidden_size: int = 512,
        n_lstm_layers: int = 1,
        lstm_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=[] if net_arch is None else net_arch,
            activation_fn=activation_fn,
            ortho_init=ortho_init,
            use_sde=use_sde,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            share_features_extractor=True,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            lstm_hidden_size=lstm_hidden_size,
            n_lstm_layers=n_lstm_layers,
            shared_lstm=True,
            enable_critic_lstm=False,
            lstm_kwargs=lstm_kwargs,
        )

    @property
    def feature_shapes(self) -> NavFeatureShapes:
        """Per-sample shapes of the features aux heads can attach to."""
        extractor = self.features_extractor
        return NavFeatureShapes(
            image_conv=extractor.image_conv_shape,
            joint_conv=extractor.joint_conv_shape,
            pre_lstm=self.features_dim,
            lstm=self.lstm_output_dim,
        )

    def zero_lstm_states(self, n_seq: int) -> tuple[th.Tensor, th.Tensor]:
        """Zero hidden and cell states, each (n_layers, n_seq, lstm_hidden_size)."""
        shape = (self.lstm_actor.num_layers, n_seq, self.lstm_actor.hidden_size)
        return th.zeros(shape, device=self.device), th.zeros(shape, device=self.device)

    def extract_nav_features(
        self,
        obs: dict[str, th.Tensor],
        lstm_states: tuple[th.Tensor, th.Tensor],
        episode_starts: th.Tensor,
    ) -> NavFeatures:
        """One trunk pass over n_seq sequences of equal length, flattened batch-first.

        :param obs: raw observations, each (n_seq * seq_len, ...); keys beyond
            :data:`POLICY_INPUT_KEYS` are ignored
        :param lstm_states: (n_layers, n_seq, hidden) state before each sequence's first step
        :param episode_starts: (n_seq * seq_len,) 1 where the LSTM state must be reset
        """
        inputs = preprocess_obs({key: obs[key] for key in POLICY_INPUT_KEYS}, self.observation_space, self.normalize_images)
        conv = self.features_extractor.encode(inputs)
        lstm_out, new_states = lstm_over_episodes(conv.pre_lstm, lstm_states, episode_starts, self.lstm_actor)
        return NavFeatures(conv, lstm_out, new_states)

    def action_dist_and_values(self, lstm_out: th.Tensor) -> tuple[Distribution, th.Tensor]:
        """(N, hidden) LSTM output -> action distribution over N samples and (N, 1) values."""
        latent_pi, latent_vf = self.mlp_extractor(lstm_out)
        return self._get_action_dist_from_latent(latent_pi), self.value_net(latent_vf)

    def evaluate_actions(
        self, obs: dict[str, th.Tensor], actions: th.Tensor, lstm_states: RNNStates, episode_starts: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Values (N, 1), log-probabilities (N,) and entropies (N,), with the critic's gradient
        flowing into the shared LSTM and convs (``lstm_states.pi`` is the shared LSTM's state)."""
        features = self.extract_nav_features(obs, lstm_states.pi, episode_starts)
        distribution, values = self.action_dist_and_values(features.lstm)
        return values, distribution.log_prob(actions), distribution.entropy()
