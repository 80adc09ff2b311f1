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
from torch.autograd.function import once_differentiable

from sb3_aux.common.checks import check_count
from sb3_aux.common.torch_layers import conv_output_shape

POLICY_INPUT_KEYS = ("image", "goal", "last_action", "last_reward")
"""Observation keys the network reads; every other key (``depth``) is an aux-task target only."""


def preferred_memory_format(device: th.device) -> th.memory_format:
    """The layout the trunk's image batches take on ``device``: channels-last on a CPU (oneDNN's
    convolutions run faster on it), PyTorch's default elsewhere."""
    return th.channels_last if device.type == "cpu" else th.contiguous_format


class ConvFeatures(NamedTuple):
    """Outputs of :class:`NavFeaturesExtractor` for a batch of N observations."""

    image_conv: th.Tensor
    """(N, C1, h1, w1) shared first conv on the observation image (C1=16, 20x20 at 84 px)."""
    goal_conv: th.Tensor
    """(N, C1, h1, w1) the same conv on the goal image: ``distinct_goal_conv[goal_of_row]``."""
    distinct_goal_conv: th.Tensor
    """(M, C1, h1, w1) the conv on each distinct goal of the batch (M <= N), once: a head on the
    goal alone may run on these and index its output with ``goal_of_row``."""
    goal_of_row: th.Tensor
    """(N,) int64, the index in ``distinct_goal_conv`` of each sample's goal."""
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
    fix = "use an sb3-aux environment (VisNav-Real-v0, VisNav-House-v0, VisNav-Room-v0) or one with the same observation space"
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
        return self.encode_stacked(th.cat([observations["image"], observations["goal"]]), observations["last_action"],
                                   observations["last_reward"])

    def encode_stacked(self, images: th.Tensor, last_action: th.Tensor, last_reward: th.Tensor,
                       goal_of_row: th.Tensor | None = None) -> ConvFeatures:
        """:meth:`encode` of N samples whose preprocessed ``images`` are the N observation images, then
        the goals: one call of the shared layer for both, which runs faster than two.

        :param images: (N + M, 3, H, W): the N observation images, then M goal images
        :param goal_of_row: (N,) index among the M goals of each sample's goal; None: M = N, in order
        """
        n_rows = last_action.shape[0]
        # On a CPU oneDNN ran these convolutions (and their backward) 1.5-3x faster on channels-last
        # maps than on NCHW ones, measured alone (a few % of a whole update); every later map keeps
        # the layout, and the values are the same. The 3-channel images are left as they are: their
        # layout change cost more than it saved.
        first_conv = self.shared_conv(images).contiguous(memory_format=preferred_memory_format(images.device))
        image_conv, distinct_goal_conv = first_conv[:n_rows], first_conv[n_rows:]
        if goal_of_row is None:
            goal_conv, goal_of_row = distinct_goal_conv, th.arange(n_rows, device=images.device)
        else:
            goal_conv = distinct_goal_conv[goal_of_row]
        joint_conv = self.joint_conv(th.cat([image_conv, goal_conv], dim=1))
        pre_lstm = th.cat([self.fc(joint_conv), last_action, last_reward], dim=1)
        return ConvFeatures(image_conv, goal_conv, distinct_goal_conv, goal_of_row, joint_conv, pre_lstm)

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        """(N, ...) preprocessed observations -> (N, features_dim) LSTM input."""
        return self.encode(observations).pre_lstm


def lstm_over_episodes(
    features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor, lstm: nn.LSTM
) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
    """sb3-contrib's ``_process_sequence`` (the same outputs and final states), faster.

    Where an episode starts inside a sequence, sb3-contrib calls ``nn.LSTM`` once per row; on a
    CPU each call re-lays the weights out for oneDNN, which costs more than the step itself. On a
    CPU the rows are stepped here with the LSTM's equations (:func:`_lstm_steps`: one matrix product
    for every row's input, one per row for the recurrence); elsewhere (CUDA: cuDNN takes packed
    sequences natively) every episode piece is its own sequence of one packed call
    (:func:`_lstm_over_pieces`). An LSTM these cannot run (projections, bidirectional, no biases,
    dropout) goes to sb3-contrib's.

    :param features: (n_seq * seq_len, input_size) LSTM inputs, sequence-major
    :param lstm_states: (n_layers, n_seq, hidden) hidden and cell states before each sequence
    :param episode_starts: (n_seq * seq_len,) 1 where the state is reset before the row
    :return: (n_seq * seq_len, hidden) outputs and the (n_layers, n_seq, hidden) final states
    """
    if lstm.proj_size or lstm.bidirectional or not lstm.bias or (lstm.dropout and lstm.training) or lstm.batch_first:
        return RecurrentActorCriticPolicy._process_sequence(features, lstm_states, episode_starts, lstm)
    if features.device.type == "cpu":
        return _lstm_steps(features, lstm_states, episode_starts, lstm)
    return _lstm_over_pieces(features, lstm_states, episode_starts, lstm)


def _lstm_steps(
    features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor, lstm: nn.LSTM
) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
    """:func:`lstm_over_episodes` row by row with PyTorch's LSTM equations (gates i, f, g, o), the
    state zeroed before each episode start; shapes as there. Each layer's input gates are one matrix
    product over every row; its recurrence is :class:`_Recurrence`."""
    n_seq = lstm_states[0].shape[1]
    seq_len = features.shape[0] // n_seq
    keep = (1.0 - episode_starts).view(n_seq, seq_len, 1).transpose(0, 1)
    layer_input = features
    final_hidden, final_cell = [], []
    for layer in range(lstm.num_layers):
        weight_ih, weight_hh, bias_ih, bias_hh = (getattr(lstm, f"{name}_l{layer}")
                                                  for name in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"))
        input_gates = th.addmm(bias_ih + bias_hh, layer_input, weight_ih.t()).view(n_seq, seq_len, -1).transpose(0, 1)
        arguments = (input_gates, weight_hh, lstm_states[0][layer], lstm_states[1][layer], keep)
        if th.is_grad_enabled() and any(argument.requires_grad for argument in arguments):
            outputs, hidden, cell = _Recurrence.apply(*arguments)
        else:  # acting: the same steps, nothing kept for a backward pass
            outputs, hidden, cell = _recurrence_steps(*arguments)
        layer_input = outputs.transpose(0, 1).flatten(end_dim=1)
        final_hidden.append(hidden)
        final_cell.append(cell)
    return layer_input, (th.stack(final_hidden), th.stack(final_cell))


class _StepRecord(NamedTuple):
    """What :class:`_Recurrence`'s backward reads of each step, time-major: the states after the
    reset (seq_len, n_seq, H) each, the tanh of the new cell states (seq_len, n_seq, H) and the gate
    activations sigmoid(i), sigmoid(f), tanh(g), sigmoid(o) (seq_len, n_seq, 4H)."""

    previous_hidden: th.Tensor
    previous_cell: th.Tensor
    tanh_cells: th.Tensor
    activations: th.Tensor


def _recurrence_steps(input_gates: th.Tensor, weight_hh: th.Tensor, hidden: th.Tensor, cell: th.Tensor, keep: th.Tensor,
                      record: _StepRecord | None = None) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """One LSTM layer's steps over time given every row's input gates (PyTorch's equations),
    written into ``record`` where one is given; shapes as in :class:`_Recurrence`."""
    size = hidden.shape[1]
    outputs = hidden.new_empty(len(input_gates), *hidden.shape)
    weight_t = weight_hh.t()
    for t in range(len(input_gates)):
        hidden = th.mul(keep[t], hidden, out=None if record is None else record.previous_hidden[t])
        cell = th.mul(keep[t], cell, out=None if record is None else record.previous_cell[t])
        gates = th.addmm(input_gates[t], hidden, weight_t)
        active = gates if record is None else record.activations[t]
        cell_gate = th.tanh(gates[:, 2 * size : 3 * size])
        th.sigmoid(gates, out=active)
        active[:, 2 * size : 3 * size] = cell_gate
        in_gate, forget_gate, _, out_gate = active.chunk(4, dim=1)
        cell = th.addcmul(in_gate * cell_gate, forget_gate, cell)
        hidden = th.mul(out_gate, th.tanh(cell, out=None if record is None else record.tanh_cells[t]), out=outputs[t])
    return outputs, hidden, cell


class _Recurrence(th.autograd.Function):
    """:func:`_recurrence_steps` with a hand-written backward.

    Autograd's own graph of the steps computes the recurrent weight's gradient as one small matrix
    product per step, each added into the gradient: on a CPU that was about a sixth of an update's
    time with the 512-unit LSTM. Here it is one matrix product over all steps' rows, and the
    steps' element-wise work runs without autograd's bookkeeping.

    Shapes (time-major; ``H`` the hidden size): ``input_gates`` (seq_len, n_seq, 4H) with both
    biases added, ``weight_hh`` (4H, H), ``hidden`` and ``cell`` (n_seq, H) the states before step 0,
    ``keep`` (seq_len, n_seq, 1) 0 where the state is reset before a step, else 1. Outputs: the hidden
    states (seq_len, n_seq, H) and the last step's hidden and cell states (n_seq, H).
    """

    @staticmethod
    def forward(ctx: Any, input_gates: th.Tensor, weight_hh: th.Tensor, hidden: th.Tensor, cell: th.Tensor,
                keep: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        states = hidden.new_empty(3, len(input_gates), *hidden.shape)
        record = _StepRecord(*states, activations=input_gates.new_empty(input_gates.shape))
        outputs, hidden, cell = _recurrence_steps(input_gates, weight_hh, hidden, cell, keep, record)
        ctx.save_for_backward(weight_hh, keep, *record)
        return outputs, hidden.clone(), cell

    @staticmethod
    @once_differentiable
    def backward(ctx: Any, grad_outputs: th.Tensor, grad_hidden: th.Tensor,
                 grad_cell: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor, None]:
        weight_hh, keep, *saved = ctx.saved_tensors
        record = _StepRecord(*saved)
        grad_gates = th.empty_like(record.activations)
        grad_hidden, grad_cell = grad_hidden.clone(), grad_cell.clone()
        for t in reversed(range(len(grad_gates))):
            grad_hidden += grad_outputs[t]
            in_gate, forget_gate, cell_gate, out_gate = record.activations[t].chunk(4, dim=1)
            tanh_cell = record.tanh_cells[t]
            grad_cell += grad_hidden * out_gate * (1.0 - tanh_cell * tanh_cell)
            grad_in, grad_forget, grad_cell_gate, grad_out = grad_gates[t].chunk(4, dim=1)
            th.mul(grad_cell * cell_gate, in_gate * (1.0 - in_gate), out=grad_in)
            th.mul(grad_cell * record.previous_cell[t], forget_gate * (1.0 - forget_gate), out=grad_forget)
            th.mul(grad_cell * in_gate, 1.0 - cell_gate * cell_gate, out=grad_cell_gate)
            th.mul(grad_hidden * tanh_cell, out_gate * (1.0 - out_gate), out=grad_out)
            grad_hidden = (grad_gates[t] @ weight_hh).mul_(keep[t])
            grad_cell = (grad_cell * forget_gate).mul_(keep[t])
        grad_weight_hh = grad_gates.flatten(end_dim=1).t() @ record.previous_hidden.flatten(end_dim=1)
        return grad_gates, grad_weight_hh, grad_hidden, grad_cell, None


def _lstm_over_pieces(
    features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor, lstm: nn.LSTM
) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
    """:func:`lstm_over_episodes` with every episode piece as its own sequence of one packed
    ``nn.LSTM`` call; shapes as there."""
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
        check_count("lstm_hidden_size", lstm_hidden_size)
        check_count("n_lstm_layers", n_lstm_layers)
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

    def obs_to_tensor(self, observation: Any) -> tuple[Any, bool]:
        """SB3's, after checking that ``observation`` is this policy's: a dict of its keys, each of its
        shape or of (N, *shape) for N environments (SB3's own check names neither a missing key nor a wrong one).

        :raises ValueError: naming what differs and what the policy takes
        """
        expected = {key: space.shape for key, space in self.observation_space.spaces.items()}
        if not isinstance(observation, dict) or set(observation) != set(expected):
            given = sorted(observation) if isinstance(observation, dict) else type(observation).__name__
            raise ValueError(f"the policy takes an environment's observation: a dict with the keys {sorted(expected)}, "
                             f"got {given}")
        for key, shape in expected.items():
            given_shape = np.shape(observation[key])
            if given_shape[len(given_shape) - len(shape):] != shape or len(given_shape) > len(shape) + 1:
                raise ValueError(f"observation[{key!r}] has shape {given_shape}; the policy takes {shape} or (N, *{shape}) "
                                 "for N environments (the environment's resolution must be the model's)")
        return super().obs_to_tensor(observation)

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

    @staticmethod
    def _process_sequence(
        features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor, lstm: nn.LSTM
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        """sb3-contrib's, by :func:`lstm_over_episodes` (acting's one-row steps too: on a CPU a call of
        ``nn.LSTM`` took about 3x the time of the step it computes)."""
        return lstm_over_episodes(features, lstm_states, episode_starts, lstm)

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
        # A goal stays the same for a whole episode: each run of equal goals in consecutive rows is
        # convolved once (the same features, about half the first layer's work in an update). The
        # images are stacked as stored (uint8) and converted once: converting each and stacking the
        # floats would move four times the bytes.
        goals = obs["goal"]
        new_goal = th.ones(len(goals), dtype=th.bool, device=goals.device)
        new_goal[1:] = (goals[1:] != goals[:-1]).flatten(start_dim=1).any(dim=1)
        goal_of_row = th.cumsum(new_goal, dim=0) - 1
        images = th.cat([obs["image"], goals[new_goal]]).float()
        if self.normalize_images:
            images.div_(255.0)  # in place: SB3's preprocess_obs values, without a second image-sized buffer
        vectors = preprocess_obs({key: obs[key] for key in ("last_action", "last_reward")}, self.observation_space,
                                 self.normalize_images)
        conv = self.features_extractor.encode_stacked(images, vectors["last_action"], vectors["last_reward"], goal_of_row)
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
