"""The weightings of the aux tasks' losses (issue 57): each one's weights on a constructed case, the
learner's option, its logs, and its state through save, load and an exact resume."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import torch as th
from aux_helpers import room_dataset, small_learner  # noqa: F401
from test_resume import StopAfter, assert_same_state, fresh_envs, learner_and_envs

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.aux_a2c.policies import ConvFeatures, NavFeatures
from sb3_aux.aux_tasks import AuxBatch
from sb3_aux.aux_weighting import (
    AUX_WEIGHTING_REGISTRY,
    build_aux_weighting,
    resolve_aux_weighting,
)
from sb3_aux.common import resume
from sb3_aux.common.callbacks import ResumeCheckpointCallback

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
import aux_weight_curves  # noqa: E402


def _batch_reading(trunk_output: th.Tensor) -> AuxBatch:
    """An AuxBatch whose LSTM features are ``trunk_output`` (1, D), the rest empty placeholders."""
    empty = th.zeros(1, 1)
    conv = ConvFeatures(empty, empty, empty, th.zeros(1, dtype=th.long), empty, empty)
    return AuxBatch({}, NavFeatures(conv, trunk_output, (empty, empty)), th.zeros(1, dtype=th.long), None, None,
                    th.zeros(1), 1, 1)


def test_fixed_weights_are_the_configured_ones() -> None:
    weighting = build_aux_weighting(resolve_aux_weighting("fixed"), {"a": 0.5, "b": 2.0})
    a2c, la, lb = th.tensor(1.0), th.tensor(3.0), th.tensor(5.0)
    weighted = weighting.combine(a2c, {"a": la, "b": lb}, [], n_updates=0)
    assert float(weighted.total) == 1.0 + 1.5 + 10.0 and weighted.weights == {"a": 0.5, "b": 2.0}
    assert not weighting.state_dict()  # nothing to save: models from before weightings load as they are


@pytest.mark.parametrize("binary", [False, True])
def test_gradient_cosine_gates_each_task_on_the_trunk_by_its_gradients_agreement(binary: bool) -> None:
    trunk = th.nn.Parameter(th.tensor([1.0, 2.0, 3.0]))
    heads = {name: th.nn.Parameter(th.tensor(1.0)) for name in ("opposite", "aligned", "orthogonal", "diagonal")}
    a, b = th.tensor([1.0, 0.0, 0.0]), th.tensor([0.0, 1.0, 0.0])
    directions = {"opposite": -a, "aligned": a, "orthogonal": b, "diagonal": a + b}
    weighting = build_aux_weighting(resolve_aux_weighting({"gradient_cosine": {"interval": 3, "binary": binary}}),
                                    {name: 1.0 for name in heads})
    batch = _batch_reading(trunk.unsqueeze(0))

    def losses() -> dict[str, th.Tensor]:
        return {name: heads[name] * (weighting.task_batch(name, batch).features.lstm[0] @ direction)
                for name, direction in directions.items()}

    main = trunk @ a
    weighted = weighting.combine(main, losses(), [trunk], n_updates=0)
    expected = {"opposite": 0.0, "aligned": 1.0, "orthogonal": float(binary), "diagonal": 1.0 if binary else 0.5 ** 0.5}
    assert weighted.weights == pytest.approx(expected)
    weighted.total.backward()
    # The trunk gets the main gradient and each task's gated one; every head its whole gradient.
    assert th.allclose(trunk.grad, a + sum(expected[name] * direction for name, direction in directions.items()))
    assert {name: float(head.grad) for name, head in heads.items()} == pytest.approx(
        {name: float(trunk.detach() @ direction) for name, direction in directions.items()})
    # Between measurements the gates hold, whatever the gradients do now.
    held = weighting.combine(trunk @ -a, losses(), [trunk], n_updates=1)
    assert held.weights == pytest.approx(expected)
    remeasured = weighting.combine(trunk @ -a, losses(), [trunk], n_updates=3)
    assert remeasured.weights["opposite"] == pytest.approx(1.0) and remeasured.weights["aligned"] == 0.0


def test_uncertainty_weights_settle_where_each_weighted_loss_is_one_within_their_bounds() -> None:
    weighting = build_aux_weighting(resolve_aux_weighting({"uncertainty": {"max_factor": 10.0}}),
                                    {"large": 1.0, "small": 1.0, "scaled": 0.5})
    constant = {"large": th.tensor(4.0), "small": th.tensor(0.01), "scaled": th.tensor(1.0)}
    assert weighting.combine(th.tensor(0.0), constant, [], 0).weights == {"large": 1.0, "small": 1.0, "scaled": 0.5}
    optimizer = th.optim.SGD(weighting.parameters(), lr=0.05)
    for _ in range(3000):
        optimizer.zero_grad()
        weighting.combine(th.tensor(0.0), constant, [], 0).total.backward()
        optimizer.step()
    weights = weighting.combine(th.tensor(0.0), constant, [], 0).weights
    # exp(-s) * weight * loss = 1: an effective weight of 1 / loss whatever the configured one (1/4 for the
    # large loss, 1 for the scaled one from 0.5), but the small loss's stops at 10x its configured weight.
    assert weights == pytest.approx({"large": 0.25, "small": 10.0, "scaled": 1.0}, rel=1e-3)


def test_the_learner_logs_the_effective_weights_and_saves_the_weightings_state(room_dataset, tmp_path) -> None:  # noqa: F811
    fixed = small_learner(room_dataset, "unreal")
    fixed.learn(40)
    assert {name: fixed.logger.name_to_value[f"aux_weight/{name}"] for name in fixed.aux_tasks} == {
        "pixel_control": 0.8, "reward_prediction": 1.0, "value_replay": 1.0}
    for spec in ("uncertainty", {"gradient_cosine": {"interval": 1}}):
        model = small_learner(room_dataset, "unreal", aux_weighting=spec)
        model.learn(40)
        logged = {name: model.logger.name_to_value[f"aux_weight/{name}"] for name in model.aux_tasks}
        assert logged != {"pixel_control": 0.8, "reward_prediction": 1.0, "value_replay": 1.0}, spec  # they moved
        state = {key: value.clone() for key, value in model.aux_weighting.state_dict().items()}
        model.save(tmp_path / "model.zip")
        loaded = AuxA2C.load(tmp_path / "model.zip", device="cpu")
        assert loaded.aux_weighting_config == model.aux_weighting_config
        assert all(th.equal(loaded.aux_weighting.state_dict()[key], value) for key, value in state.items())
        with pytest.raises(ValueError, match="was trained with aux_weighting .* but loading asked for aux_weighting='fixed'"):
            AuxA2C.load(tmp_path / "model.zip", device="cpu", aux_weighting="fixed")


def test_a_run_with_an_adaptive_weighting_resumes_bit_identical(room_dataset, tmp_path) -> None:  # noqa: F811
    options = {"aux_weighting": {"gradient_cosine": {"interval": 3}}}
    straight = learner_and_envs(room_dataset, tmp_path / "straight", learner_options=options)
    straight.learn(200)
    run = tmp_path / "run"
    stopped = learner_and_envs(room_dataset, run, learner_options=options)
    with pytest.raises(KeyboardInterrupt):
        stopped.learn(200, callback=[ResumeCheckpointCallback(run, 100), StopAfter(150)])
    resumed = AuxA2C.load_checkpoint(resume.latest_checkpoint(run), fresh_envs(room_dataset, run))
    resumed.learn(callback=[ResumeCheckpointCallback(run, 100)])
    assert_same_state(straight, resumed)
    assert th.equal(straight.aux_weighting.gates, resumed.aux_weighting.gates)
    assert not th.equal(straight.aux_weighting.gates, th.ones_like(straight.aux_weighting.gates))


def test_every_weighting_is_registered_and_bad_options_are_refused_by_name() -> None:
    assert set(AUX_WEIGHTING_REGISTRY) >= {"fixed", "gradient_cosine", "uncertainty"}
    for spec, message in [
        ("cosine", r"aux_weighting: unknown method 'cosine'; registered: fixed, gradient_cosine, uncertainty"),
        ({"uncertainty": {"factor": 2}}, r"aux_weighting 'uncertainty' got unknown option\(s\) \['factor'\]; it accepts: max_factor"),
        ({"fixed": {"x": 1}}, r"aux_weighting 'fixed' got unknown option\(s\) \['x'\]; it accepts: \(none\)"),
        (["fixed"], r"aux_weighting must be a weighting's name or \{name: \{options\}\}"),
    ]:
        with pytest.raises(ValueError, match=message):
            resolve_aux_weighting(spec)
    for spec, message in [
        ({"gradient_cosine": {"interval": 0}}, "aux_weighting 'gradient_cosine': interval must be a whole number >= 1, got 0"),
        ({"gradient_cosine": {"binary": "yes"}}, "binary must be True or False, got 'yes'"),
        ({"uncertainty": {"max_factor": 1}}, "max_factor must be > 1"),
    ]:
        with pytest.raises(ValueError, match=message):
            build_aux_weighting(resolve_aux_weighting(spec), {"a": 1.0})


def test_the_weights_figure_reads_a_runs_tensorboard_events(room_dataset, tmp_path) -> None:  # noqa: F811
    model = small_learner(room_dataset, "unreal", aux_weighting="uncertainty", tensorboard_log=str(tmp_path / "tb"))
    model.learn(40, log_interval=1)
    (run,) = (tmp_path / "tb").iterdir()
    curves = aux_weight_curves.weight_curves(run)
    assert set(curves) == {"pixel_control", "reward_prediction", "value_replay"}
    # Logged at every update once the replay holds a batch (from 30 frames here), starting at the configured weight.
    assert curves["value_replay"][0] == [30, 40] and curves["value_replay"][1][0] == pytest.approx(1.0, abs=0.01)
    figure = tmp_path / "weights.png"
    subprocess.run([sys.executable, str(BENCHMARKS / "aux_weight_curves.py"), str(run), "--out", str(figure)], check=True,
                   capture_output=True)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SystemExit, match="no aux_weight/<task> scalars"):
        aux_weight_curves.weight_curves(tmp_path)
