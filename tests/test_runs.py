"""sb3_aux.runs: the run layout of sb3-aux train, curves from its monitor files, fine-tuning with -i, tables, checkpoints
(with reproduce_paper.py's checkpoint report), archived records."""

from __future__ import annotations

import dataclasses
import gzip
import hashlib
import importlib.util
import json
import math
import multiprocessing
import pathlib
import re
import shutil
import time
import zipfile
from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import torch as th
import yaml
from stable_baselines3.common.monitor import Monitor
from aux_helpers import room_dataset, room_env_kwargs  # noqa: F401

from sb3_aux import experiments, runs
from sb3_aux.aux_a2c import PAPER_TRAINING_FRAMES, AuxA2C
from sb3_aux.envs.lattice import FORWARD, TERMINATE
from sb3_aux.zoo import method_config_path

REAL, HOUSE = "VisNav-Real-v0", "VisNav-House-v0"
TINY = {"n_envs": 2, "n_steps": 5, "replay_buffer_size": 60, "replay_batch_size": 2, "replay_sequence_length": 4,
        "augmentation_start": None}  # the room shows its images as stored (augment=False)
FRAMES = 100
CHECKPOINT_FRAMES = 50


def write_monitor(folder: Path, env: int, episodes: list[tuple[float, int]]) -> None:
    """A monitor file as SB3's Monitor writes it: a JSON header line, then ``r,l,t`` rows."""
    rows = "".join(f"{reward},{length},{i + 1.0}\n" for i, (reward, length) in enumerate(episodes))
    (folder / f"{env}.monitor.csv").write_text(f'#{{"t_start": 0.0, "env_id": "{REAL}"}}\nr,l,t\n{rows}')


def test_episodes_count_frames_over_every_env_and_succeed_on_positive_reward(tmp_path):
    write_monitor(tmp_path, 0, [(1.0, 3), (-0.1, 5)])
    write_monitor(tmp_path, 1, [(0.0, 4), (1.0, 2)])
    write_monitor(tmp_path, 2, [])  # an env still in its first episode steps all the same
    episodes = runs.load_episodes(tmp_path)
    assert list(episodes.columns) == list(runs.EPISODE_COLUMNS)
    # Lockstep envs: env i ending an episode after k of its own steps means 3 * k frames.
    assert episodes["frames"].tolist() == [9, 12, 18, 24]
    assert episodes["env"].tolist() == [0, 1, 1, 0]
    assert episodes["success"].tolist() == [True, False, True, False]

    curve = runs.learning_curve(episodes, window=2)
    assert curve["length"].tolist() == [3.0, 3.5, 3.0, 3.5]
    assert curve["success"].tolist() == [1.0, 0.5, 0.5, 0.5]
    sampled = runs.on_grid(curve, np.array([0, 10, 18, 30]))
    assert np.isnan(sampled["success"].iloc[0])  # before the first episode ended
    assert sampled["success"].tolist()[1:] == [1.0, 0.5, 0.5]


def test_first_difference_finds_where_two_runs_part(tmp_path):
    same, other, wide = tmp_path / "same", tmp_path / "other", tmp_path / "wide"
    for folder in (same, other, wide):
        folder.mkdir()
    for folder in (same, other):
        write_monitor(folder, 0, [(1.0, 3), (0.0, 5), (1.0, 2)])
    write_monitor(same, 1, [(0.0, 4), (1.0, 2), (0.0, 6)])
    write_monitor(other, 1, [(0.0, 4), (0.0, 2), (0.0, 6)])  # its second episode, from frame 8, differs
    assert runs.first_difference(same, same) == runs.Retrace(identical_episodes=6, first_difference=None, compared_frames=20)
    # Episodes that ended by frame 8: env 0's first (6) and env 1's first (8).
    assert runs.first_difference(same, other) == runs.Retrace(identical_episodes=2, first_difference=8, compared_frames=20)
    for env in range(3):
        write_monitor(wide, env, [(1.0, 3)])
    with pytest.raises(ValueError, match="different environments"):
        runs.first_difference(same, wide)


def test_aggregate_curves_on_a_common_grid():
    a = pd.DataFrame({"success": [0.0, 1.0]}, index=pd.Index([10, 20], name="frames"))
    b = pd.DataFrame({"success": [0.5, 0.5]}, index=pd.Index([5, 30], name="frames"))
    aggregate = runs.aggregate_curves([a, b], n_points=3)["success"]  # grid 0, 10, 20: up to the shorter curve
    assert aggregate.index.tolist() == [0, 10, 20]
    assert aggregate["count"].tolist() == [0, 2, 2]
    assert aggregate["mean"].tolist()[1:] == [0.25, 0.75]
    assert aggregate["min"].tolist()[1:] == [0.0, 0.5] and aggregate["max"].tolist()[1:] == [0.5, 1.0]


def test_frames_to_threshold_needs_a_full_window():
    episodes = pd.DataFrame({"frames": [10, 20, 30, 40, 50, 60], "success": [True, False, True, True, False, True]})
    assert runs.frames_to_threshold(episodes, 1.0, window=2) == 40
    assert runs.frames_to_threshold(episodes, 1.0, window=1) == 10
    assert math.isnan(runs.frames_to_threshold(episodes, 1.0, window=3))


def test_late_training_scores_only_the_episodes_that_ended_near_the_end():
    episodes = pd.DataFrame({"frames": [10, 20, 30, 40, 50, 60], "length": [1, 2, 3, 4, 5, 9],
                             "success": [True, True, True, False, False, True]})
    late = runs.late_training(episodes, last_frames=30)  # frames 40, 50, 60: after 60 - 30
    assert late["success"] == pytest.approx(1 / 3) and late["length"] == 6 and late["episodes"] == 3
    assert runs.late_training(episodes, last_frames=100)["success"] == pytest.approx(4 / 6)
    with pytest.raises(ValueError, match="last_frames must be a positive"):
        runs.late_training(episodes, last_frames=0)


def test_training_outcomes_split_the_wrong_terminates_by_when_they_came(tmp_path):
    write_monitor(tmp_path, 0, [(1.0, 3), (0.0, 4), (0.0, 12), (0.0, 20), (1.0, 20), (1.0, 7)])
    outcomes = runs.training_outcomes(runs.load_episodes(tmp_path), step_limit=20, quick_steps=10)
    # A success on the last allowed step is a success, not the step limit.
    assert outcomes.tolist() == pytest.approx([3 / 6, 1 / 6, 1 / 6, 1 / 6, 7.0])
    assert outcomes.index[1:3].tolist() == ["wrong terminate < 10 steps", "wrong terminate >= 10 steps"]
    mixed = [runs.Run(tmp_path, {"env": REAL, "env_kwargs": {"max_episode_steps": limit}}, {}) for limit in (20, 30)]
    assert [run.max_episode_steps for run in mixed] == [20, 30]
    with pytest.raises(ValueError, match=r"different step limits \[20, 30\]"):
        runs.late_training_outcomes({"Ours": mixed}, last_frames=10)


def test_frame_window_scores_the_episodes_that_ended_in_it():
    episodes = pd.DataFrame({"frames": [10, 20, 30, 40, 50, 60], "length": [1, 2, 3, 4, 5, 9],
                             "success": [True, True, True, False, False, True]})
    window = runs.frame_window(episodes, end=40, frames=20)  # frames 30 and 40: after 40 - 20, up to 40
    assert window["success"] == pytest.approx(1 / 2) and window["length"] == 3.5 and window["episodes"] == 2
    empty = runs.frame_window(episodes, end=100, frames=30)
    assert empty["episodes"] == 0 and math.isnan(empty["success"])


def write_finished_run(path: Path, env_id: str, seed: int, n_timesteps: int, trained: int,
                       configuration: str = "recipe") -> None:
    """A run directory as rl-zoo3 leaves it after ``sb3-aux train --method ours`` without ``-n``
    (args.yml's ``n_timesteps`` is -1), with a model "trained" for ``trained`` frames, from the default
    recipe's file, the paper's (``--paper``), or (``"before the recipe"``) the file ours.yml was then."""
    (path / env_id).mkdir(parents=True)
    conf_file = method_config_path("ours", paper=configuration == "paper")
    args = {"algo": "aux_a2c", "env": env_id, "seed": seed, "n_timesteps": -1, "env_kwargs": None,
            "hyperparams": None, "trained_agent": "", "conf_file": str(conf_file)}
    (path / env_id / "args.yml").write_text(yaml.dump(args))
    config = {"aux_tasks": "ours", "n_timesteps": float(n_timesteps)}
    if configuration != "before the recipe":
        entry = yaml.safe_load(conf_file.read_text())[env_id]
        config.update({key: entry[key] for key in ("curriculum", "env_kwargs") if key in entry})
    (path / env_id / "config.yml").write_text(yaml.dump(config))
    with zipfile.ZipFile(path / f"{env_id}.zip", "w") as archive:  # SB3's save format: JSON under "data"
        archive.writestr("data", json.dumps({"num_timesteps": trained}))


def test_full_budget_runs_are_found_from_the_hyperparameter_file(tmp_path):
    budget = PAPER_TRAINING_FRAMES[REAL]
    write_finished_run(tmp_path / "ours" / "aux_a2c" / f"{REAL}_1", REAL, 1, budget, trained=budget - 1)
    write_finished_run(tmp_path / "ours" / "aux_a2c" / f"{REAL}_2", REAL, 1, budget, trained=budget + 80)
    interrupted, finished = runs.find_runs(tmp_path)
    assert (interrupted.frames, interrupted.finished, finished.finished) == (budget, False, True)
    # No -n: the budget is zoo_configs/ours.yml's, so the finished run is loaded, not retrained.
    # (Were it not matched, the extra -n, later hence winning, would train a few frames and fail
    # the assertion rather than train for hours.)
    loaded = runs.train_or_load(tmp_path, runs.RunSpec("ours", REAL, seed=1, extra_args=("-n", "1", "-params", "n_envs:1")))
    assert loaded.path == finished.path


@pytest.mark.parametrize("configuration, paper", [("recipe", False), ("paper", True), ("before the recipe", True)])
def test_runs_of_the_recipe_and_of_the_papers_configuration_are_told_apart(tmp_path, configuration, paper):
    budget = PAPER_TRAINING_FRAMES[REAL]
    write_finished_run(tmp_path / "ours" / "aux_a2c" / f"{REAL}_1", REAL, 1, budget, trained=budget, configuration=configuration)
    (run,) = runs.find_runs(tmp_path)
    assert run.paper is paper
    assert runs.RunSpec("ours", REAL, seed=1, paper=paper).matches(run)
    assert not runs.RunSpec("ours", REAL, seed=1, paper=not paper).matches(run)
    assert "--paper" in runs.RunSpec("ours", REAL, seed=1, paper=True).argv(tmp_path)


@pytest.fixture(scope="module")
def room_runs(room_dataset, tmp_path_factory):  # noqa: F811
    """Two seeds of "ours" on the tiny room, made by sb3-aux train; monitors also log is_success;
    checkpoints every CHECKPOINT_FRAMES."""
    root = tmp_path_factory.mktemp("logs")
    hyperparams = {**TINY, "monitor_kwargs": {"info_keywords": ("is_success",)}}
    made = [
        runs.train_or_load(root, runs.RunSpec("ours", REAL, seed, FRAMES, hyperparams=hyperparams,
                                              env_kwargs=room_env_kwargs(room_dataset),
                                              extra_args=("--save-freq", str(CHECKPOINT_FRAMES))))
        for seed in (1, 2)
    ]
    return root, hyperparams, made


def test_train_or_load_writes_rl_zoo3_layout_and_reuses_finished_runs(room_runs, room_dataset):  # noqa: F811
    root, hyperparams, (first, second) = room_runs
    assert first.path == root / "ours" / "aux_a2c" / f"{REAL}_1" and second.path.name == f"{REAL}_2"
    assert {"0.monitor.csv", "1.monitor.csv", f"{REAL}.zip", "train.log", REAL} <= {p.name for p in first.path.iterdir()}
    assert (root / "ours" / "tensorboard" / REAL / "AuxA2C_1").is_dir()
    assert (first.seed, second.seed, first.frames, first.method, first.trained_agent) == (1, 2, FRAMES, "ours", None)
    assert first.finished and first.trained_frames == FRAMES and first.hyperparams == hyperparams
    assert runs.find_runs(root, env_id=REAL) == [first, second]
    assert runs.find_runs(root, "ours", HOUSE) == []

    again = runs.train_or_load(root, runs.RunSpec("ours", REAL, 2, FRAMES, hyperparams=hyperparams, env_kwargs=room_env_kwargs(room_dataset)))
    assert again.path == second.path  # loaded, not retrained


def test_monitor_success_matches_the_env_is_success(room_runs):
    _, _, made = room_runs
    successes = 0
    for run in made:
        episodes = runs.load_episodes(run)
        assert set(episodes["env"]) == set(range(TINY["n_envs"])) and episodes["frames"].max() <= FRAMES
        for env in range(TINY["n_envs"]):
            logged = pd.read_csv(run.path / f"{env}.monitor.csv", skiprows=1)
            assert episodes.loc[episodes["env"] == env, "success"].tolist() == logged["is_success"].tolist()
            assert logged["is_success"].tolist() == (logged["r"] > 0).tolist()  # the rule of runs without the column
        successes += episodes["success"].sum()
    assert successes > 0  # the comparison saw both outcomes


def test_a_success_after_blocked_moves_counts_from_is_success_not_reward(room_dataset, tmp_path):  # noqa: F811
    env = Monitor(gym.make(REAL, **room_env_kwargs(room_dataset), collision_reward=-0.5), str(tmp_path / "0"),
                  info_keywords=("is_success",))
    goal = int(env.unwrapped.goal_candidates[0])  # a goal faces a wall or the edge: forward is blocked
    env.reset(seed=0, options={"goal_state": goal, "start_state": goal})
    rewards = [env.step(FORWARD)[1] for _ in range(3)] + [env.step(TERMINATE)[1]]
    env.close()
    assert rewards == [-0.5, -0.5, -0.5, 1.0]
    episodes = runs.load_episodes(tmp_path)
    assert episodes[["reward", "success"]].values.tolist() == [[-0.5, True]]


def test_curves_plot_and_threshold_table_of_real_runs(room_runs):
    _, _, made = room_runs
    aggregate = runs.aggregate_runs(made, window=5, n_points=10)
    assert aggregate["success"]["count"].iloc[-1] == 2
    assert aggregate.index[-1] == min(runs.load_episodes(run)["frames"].max() for run in made)
    figure = runs.plot_learning_curves({"Ours": aggregate, "Ours again": aggregate})
    assert [len(ax.lines) for ax in figure.axes] == [2, 2]
    plt.close(figure)
    table = runs.threshold_table({"Ours": made}, threshold=0.0, window=1)
    assert table.columns.tolist() == ["seed 1", "seed 2"] and (table.loc["Ours"] > 0).all()
    late = runs.late_training_table({"Ours": made, "Ours seed 2": made[1:]}, last_frames=FRAMES // 2)
    assert late.columns.tolist() == ["SR seed 1", "SR seed 2", "SR", "length", "episodes"]
    per_seed = [runs.late_training(runs.load_episodes(run), FRAMES // 2)["success"] for run in made]
    assert late.loc["Ours", "SR"] == pytest.approx(np.mean(per_seed))
    assert math.isnan(late.loc["Ours seed 2", "SR seed 1"]) and late.loc["Ours seed 2", "SR"] == pytest.approx(per_seed[1])
    outcomes = runs.late_training_outcomes({"Ours": made}, last_frames=FRAMES // 2)
    pooled = pd.concat([runs.late_episodes(runs.load_episodes(run), FRAMES // 2) for run in made])
    assert made[0].max_episode_steps == 300  # VisNav-Real-v0's registered limit
    assert outcomes.loc["Ours", "success"] == pytest.approx(pooled["success"].mean())
    assert outcomes.loc["Ours"].iloc[:4].sum() == pytest.approx(1.0)


def test_evaluate_runs_beside_the_references(room_runs, room_dataset):  # noqa: F811
    _, _, made = room_runs
    capped = {"max_episode_steps": 20}
    results = {"Ours": [runs.evaluate_run(run, 3, seed=5, env_kwargs=capped) for run in made]}
    results.update(runs.evaluate_references(REAL, 3, seed=5, env_kwargs={**room_env_kwargs(room_dataset), **capped}))
    table = runs.metrics_table(results)
    assert table.index.tolist() == ["Ours", "Shortest path", "Random"]
    assert table.loc["Ours", "seeds"] == 2 and table.loc["Ours", "episodes"] == 3
    assert table.loc["Shortest path", "SR"] == 1.0 and table.loc["Shortest path", "SPL"] == 1.0
    assert table.loc["Ours", "SR"] == pytest.approx(np.mean([m.SR for m in results["Ours"]]))
    by_length = runs.success_by_path_length(results, edges=(0, 2))
    near = sum(e.shortest_path_length <= 2 for e in results["Random"].episodes)
    assert by_length.columns.tolist() == [f"1-2 ({near})", f">2 ({3 - near})"]
    assert (by_length.loc["Shortest path"].dropna() == 1.0).all()
    far = [e.success for m in results["Ours"] for e in m.episodes if e.shortest_path_length > 2]
    assert far and by_length.loc["Ours", f">2 ({3 - near})"] == pytest.approx(np.mean(far))
    outcomes = runs.episode_outcomes(results, near=0.5)
    shares = ["success", "wrong terminate <= 0.5 m", "wrong terminate > 0.5 m", "step limit"]
    assert outcomes.columns.tolist() == [*shares, "success steps (median)"]
    assert outcomes[shares].sum(axis=1).to_numpy() == pytest.approx(1.0)
    shortest = results["Shortest path"].episodes
    assert outcomes.loc["Shortest path", "success"] == 1.0
    assert outcomes.loc["Shortest path", "success steps (median)"] == np.median([e.shortest_path_length for e in shortest])
    pooled_by_name = {"Ours": [e for m in results["Ours"] for e in m.episodes], "Random": results["Random"].episodes}
    for name, pooled in pooled_by_name.items():
        far_stops = [not e.success and not e.truncated and e.final_distance_to_goal > 0.5 for e in pooled]
        assert outcomes.loc[name, "wrong terminate > 0.5 m"] == pytest.approx(np.mean(far_stops))
        assert outcomes.loc[name, "step limit"] == pytest.approx(np.mean([e.truncated for e in pooled]))


def test_a_run_is_told_from_another_trainer_s_run_of_its_label(room_dataset, tmp_path):  # noqa: F811
    sibling = tmp_path / "ours" / "aux_a2c" / f"{REAL}_9"
    callback = {"aux_helpers.SiblingRunCallback": {"run_folder": str(sibling), "env_id": REAL, "seed": 2}}
    spec = runs.RunSpec("ours", REAL, 1, FRAMES, hyperparams={**TINY, "callback": [callback]},
                        env_kwargs=room_env_kwargs(room_dataset))
    made = runs.train_run(tmp_path, spec)
    assert made.path.name == f"{REAL}_1" and made.seed == 1 and (made.path / "train.log").is_file()
    assert [run.path for run in runs.find_runs(tmp_path)] == [made.path, sibling]


def test_a_run_stopped_before_its_budget_is_an_error_not_a_result(room_dataset, tmp_path):  # noqa: F811
    callback = {"aux_helpers.InterruptCallback": {"after_steps": 3}}
    spec = runs.RunSpec("ours", REAL, 1, FRAMES, hyperparams={**TINY, "callback": [callback]},
                        env_kwargs=room_env_kwargs(room_dataset))
    with pytest.raises(RuntimeError, match=f"was stopped after 6 of {FRAMES} frames"):  # 3 steps of 2 envs
        runs.train_run(tmp_path, spec)
    (stopped,) = runs.find_runs(tmp_path)
    assert stopped.trained_frames == 6 and not stopped.finished  # the model so far is kept


def test_train_or_load_resumes_a_stopped_run_where_it_stopped(room_dataset, tmp_path):  # noqa: F811
    interrupted = tmp_path / "interrupted"
    callback = {"aux_helpers.InterruptOnceCallback": {"after_steps": 40, "flag_file": str(interrupted)}}
    spec = runs.RunSpec("ours", REAL, 1, FRAMES, hyperparams={**TINY, "resume_checkpoint_frames": 30, "callback": [callback]},
                        env_kwargs=room_env_kwargs(room_dataset))
    with pytest.raises(RuntimeError, match=f"was stopped after 80 of {FRAMES} frames.*train_or_load"):
        runs.train_run(tmp_path / "stopped", spec)
    (stopped,) = runs.find_runs(tmp_path / "stopped")
    assert (stopped.path / "resume" / "60").is_dir()
    resumed = runs.train_or_load(tmp_path / "stopped", spec)
    assert resumed.path == stopped.path and resumed.finished
    assert "resumed from" in (resumed.path / "train.log").read_text()
    straight = runs.train_run(tmp_path / "straight", spec)  # the flag is there: not interrupted
    assert th.equal(flat_parameters(AuxA2C.load(straight.model_path)), flat_parameters(AuxA2C.load(resumed.model_path)))
    columns = ["env", "frames", "reward", "length", "success"]
    pd.testing.assert_frame_equal(runs.load_episodes(resumed)[columns], runs.load_episodes(straight)[columns])
    assert runs.train_or_load(tmp_path / "stopped", spec).path == resumed.path  # finished: loaded, not trained


def flat_parameters(model: AuxA2C) -> th.Tensor:
    return th.cat([p.detach().flatten() for p in model.policy.parameters()])


def test_checkpoints_leave_the_run_unchanged_and_are_evaluated(room_runs, room_dataset, tmp_path):  # noqa: F811
    _, hyperparams, (first, second) = room_runs
    assert list(first.checkpoints) == [CHECKPOINT_FRAMES, FRAMES]
    plain = runs.train_run(tmp_path, runs.RunSpec("ours", REAL, 1, FRAMES, hyperparams=hyperparams,
                                                  env_kwargs=room_env_kwargs(room_dataset)))
    assert plain.checkpoints == {}
    # Saving checkpoints draws no random numbers: the same episodes and weights as without them.
    pd.testing.assert_frame_equal(runs.load_episodes(plain), runs.load_episodes(first))
    final = flat_parameters(AuxA2C.load(first.model_path))
    assert th.equal(flat_parameters(AuxA2C.load(plain.model_path)), final)
    # A checkpoint is saved as its frame is collected, before the update on that rollout: even the last one is
    # not the final model.
    saved = [flat_parameters(AuxA2C.load(path)) for path in first.checkpoints.values()]
    assert not th.equal(saved[0], saved[1]) and not th.equal(saved[1], final)

    # Evaluating a checkpoint plays that model: here seed 2's final one, whose initial weights differ.
    swapped = runs.Run.load(shutil.copytree(first.path, tmp_path / "swapped" / first.path.name))
    shutil.copyfile(second.model_path, swapped.checkpoints[CHECKPOINT_FRAMES])

    def played(run: runs.Run, checkpoint: int | None = None) -> pd.DataFrame:
        metrics = runs.evaluate_run(run, 5, seed=5, env_kwargs={"max_episode_steps": 20}, checkpoint=checkpoint)
        return pd.DataFrame(metrics.episode_rows())

    at_checkpoint = played(swapped, CHECKPOINT_FRAMES)
    pd.testing.assert_frame_equal(at_checkpoint, played(second))
    assert not at_checkpoint.equals(played(swapped))
    with pytest.raises(ValueError, match="no checkpoint at 70 frames; it has 50, 100"):
        runs.evaluate_run(first, 1, checkpoint=70)
    with pytest.raises(ValueError, match="has none .*--save-freq"):
        runs.evaluate_run(plain, 1, checkpoint=CHECKPOINT_FRAMES)


def test_finetuning_with_i_continues_the_pretrained_model(room_runs, room_dataset, tmp_path):  # noqa: F811
    _, _, (scratch, _) = room_runs
    house = {"house_seed": 0, "resolution": 48}
    pretrained = runs.train_run(tmp_path, runs.RunSpec("ours", HOUSE, seed=3, frames=20, hyperparams=TINY, env_kwargs=house))
    spec = runs.RunSpec("ours-finetuned", REAL, 1, 20, "ours", TINY, room_env_kwargs(room_dataset),
                        trained_agent=pretrained.model_path)
    finetuned = runs.train_or_load(tmp_path, spec)
    assert finetuned.trained_agent == pretrained.model_path and "Loading pretrained agent" in (finetuned.path / "train.log").read_text()
    again = runs.train_or_load(tmp_path, spec)
    assert again.path == finetuned.path

    source, tuned, fresh = (AuxA2C.load(run.model_path, device="cpu") for run in (pretrained, finetuned, scratch))
    assert tuned.num_timesteps == 20  # the budget counts fine-tuning frames only
    assert tuned.aux_task_config == source.aux_task_config
    # A few updates move the weights a little; a fresh start is a different network altogether.
    moved = (flat_parameters(tuned) - flat_parameters(source)).norm()
    assert moved < (flat_parameters(fresh) - flat_parameters(source)).norm() / 10

    with pytest.raises(RuntimeError, match="Observation spaces do not match"):
        runs.train_run(tmp_path, runs.RunSpec("ours-84px", REAL, 1, 20, "ours", TINY,
                                              {**room_env_kwargs(room_dataset), "resolution": 84},
                                              trained_agent=pretrained.model_path))


def test_fine_tuning_finds_each_seed_s_finished_source_run_or_names_the_missing(room_runs, monkeypatch, capsys, tmp_path):
    root, _, (first, second) = room_runs
    reproduce_paper = benchmark_script()
    assert reproduce_paper.pretrained_runs(root, "ours", REAL, FRAMES, (2, 1)) == [second, first]
    with pytest.raises(ValueError, match=f"no finished {REAL} run of {FRAMES + 1:,} frames with seed 1, 2; train it first"):
        reproduce_paper.pretrained_runs(root, "ours", REAL, FRAMES + 1, (1, 2))
    with pytest.raises(ValueError, match="with seed 3;"):
        reproduce_paper.pretrained_runs(root, "ours", REAL, FRAMES, (1, 3))
    # Refused before Ours' run trains: A2C-VN has no source run (labelled "a2c_vn", an empty LABEL_SUFFIX).
    error = refused(monkeypatch, capsys, tmp_path, {"envs": [REAL], "methods": ["ours", "a2c_vn"], "seeds": [1],
                                                    "frames": 10, "fine_tune": ["", FRAMES]}, "--log-root", str(root))
    assert f"{root / 'a2c_vn'} holds no finished" in error
    assert not list(root.glob("ours-from_*"))


def test_a_fine_tune_label_is_kept_to_the_runs_of_one_source(room_runs, room_dataset):  # noqa: F811
    root, _, (first, second) = room_runs
    reproduce_paper = benchmark_script()
    tuned = runs.train_run(root, runs.RunSpec("ours-from_short", REAL, 1, 20, "ours", TINY, room_env_kwargs(room_dataset),
                                              trained_agent=first.model_path))
    for label, source in (("ours-from_short", first), ("ours-from_short", second), ("ours-from_unused", first)):
        reproduce_paper.refuse_other_sources(root, label, REAL, [source])  # its source, the source's other seed, a new label
    elsewhere = runs.Run(root / "other" / first.path.relative_to(root / "ours"), first.args, first.config)
    longer = dataclasses.replace(first, args={**first.args, "n_timesteps": FRAMES + 1})
    for other, where in ((elsewhere, f"{root / 'other'} with {FRAMES:,}"), (longer, f"{root / 'ours'} with {FRAMES + 1:,}")):
        with pytest.raises(ValueError, match=re.escape(f"{tuned.path} fine-tunes {first.model_path}, not a {REAL} run of "
                                                       f"{where} frames; give another fine_tune_label")):
            reproduce_paper.refuse_other_sources(root, "ours-from_short", REAL, [other])
    with pytest.raises(ValueError, match=re.escape(f"{first.path} fine-tunes no model, not a {REAL} run of {root / 'ours'}")):
        reproduce_paper.refuse_other_sources(root, "ours", REAL, [first])
    # The same label and budget on another environment (the room's ours-recipe, say) is another source.
    on_house = runs.Run(root / "ours" / "aux_a2c" / f"{HOUSE}_1", {**first.args, "env": HOUSE}, first.config)
    with pytest.raises(ValueError, match=re.escape(f"not a {HOUSE} run of {root / 'ours'} with {FRAMES:,} frames; give "
                                                   "the file of fine_tune_from another section")):
        reproduce_paper.refuse_other_sources(root, "ours-from_short", REAL, [on_house], key="fine_tune_from")


def pretraining_experiment(room_runs, tmp_path: Path, **keys) -> Path:
    """An experiment file whose finished runs are room_runs' (the default recipe's, sb3-aux train without
    --paper, so labelled ours-recipe under its log root), with ``keys`` over its own."""
    root = room_runs[0]
    pretrained = tmp_path / "pretrained"
    if not pretrained.exists():
        pretrained.mkdir()
        (pretrained / "ours-recipe").symlink_to(root / "ours")
    path = tmp_path / "pretraining.yml"
    path.write_text(yaml.safe_dump({"section": "pretraining", "log_root": str(pretrained), "recipe": True, "envs": [REAL],
                                    "methods": ["ours"], "seeds": [1, 2], "frames": FRAMES, **keys}))
    return path


def test_fine_tune_from_continues_the_runs_of_another_experiment_file(room_runs, tmp_path):
    _, _, (first, second) = room_runs
    source = pretraining_experiment(room_runs, tmp_path)
    tuning = tmp_path / "tuning.yml"
    tuning.write_text(yaml.safe_dump({"section": "tuned", "recipe": True, "envs": [REAL], "methods": ["ours"], "seeds": [2],
                                      "frames": 20, "fine_tune_from": str(source)}))

    def refuse(message):
        raise AssertionError(message)

    setup = experiments.setup(experiments.load_experiment(tuning), refuse)
    assert setup.labels == {"ours": "ours-recipe-from_pretraining"}
    assert setup.sources == {"ours": experiments.SourceRuns("pretraining", tmp_path / "pretrained", "ours-recipe", REAL,
                                                            FRAMES)}
    where = setup.sources["ours"]
    found = benchmark_script().pretrained_runs(where.log_root, where.label, where.env_id, where.frames, (2,),
                                               key="fine_tune_from")
    assert [run.model_path.resolve() for run in found] == [second.model_path.resolve()]


@pytest.mark.parametrize("source_keys, tuning_keys, message", [
    ({}, {"seeds": [3]}, "fine_tune_from SOURCE: it trains ours with seeds [1, 2], not [3]"),
    ({}, {"methods": ["ours", "a2c_vn"]}, "fine_tune_from SOURCE: it trains no ['a2c_vn'] (its methods: ['ours'])"),
    ({"envs": [REAL, HOUSE]}, {},
     f"fine_tune_from SOURCE: it trains on ['{REAL}', '{HOUSE}']; fine-tune from an experiment of one environment"),
    ({"fine_tune": ["tau0.1", 1000], "recipe": False}, {}, "fine_tune_from SOURCE: its runs fine-tune others' themselves"),
    ({}, {"fine_tune": ["tau0.1", 1000], "recipe": False},
     "fine_tune and fine_tune_from name two sources of the models to fine-tune: give one"),
    (None, {}, "fine_tune_from SOURCE: SOURCE is no experiment file that reproduce_paper.py reads"),
])
def test_fine_tune_from_refuses_a_source_that_cannot_give_every_run_its_model(room_runs, monkeypatch, capsys, tmp_path,
                                                                              source_keys, tuning_keys, message):
    source = pretraining_experiment(room_runs, tmp_path, **(source_keys or {}))
    if source_keys is None:
        source.unlink()
    error = refused(monkeypatch, capsys, tmp_path, {"recipe": True, "envs": [REAL], "methods": ["ours"], "seeds": [1],
                                                    "frames": 20, "fine_tune_from": str(source), **tuning_keys})
    assert message.replace("SOURCE", str(source)) in error, error


def test_fine_tune_from_refuses_before_training_when_a_source_run_is_unfinished(room_runs, monkeypatch, capsys, tmp_path):
    source = pretraining_experiment(room_runs, tmp_path, frames=FRAMES + 1)
    error = refused(monkeypatch, capsys, tmp_path, {"recipe": True, "envs": [REAL], "methods": ["ours"], "seeds": [1],
                                                    "frames": 20, "fine_tune_from": str(source)},
                    "--log-root", str(tmp_path / "tuned"))
    assert (f"fine_tune_from: {tmp_path / 'pretrained' / 'ours-recipe'} holds no finished {REAL} run of {FRAMES + 1:,} "
            "frames with seed 1; train it first (reproduce_paper.py --experiment on the file of fine_tune_from)") in error
    assert not (tmp_path / "tuned").exists()


def test_an_archived_run_reports_like_the_original_without_its_model(room_runs, room_dataset, tmp_path):  # noqa: F811
    _, hyperparams, (first, _) = room_runs
    archived = runs.archive_run(first, tmp_path / "archive")
    assert archived.path == tmp_path / "archive" / "ours" / "aux_a2c" / f"{REAL}_1"
    assert not archived.model_path.exists() and first.model_path.is_file()  # the original keeps its model
    assert archived.checkpoints == {} and list(first.checkpoints) == [CHECKPOINT_FRAMES, FRAMES]
    record = json.loads(archived.record_path.read_text())
    model = first.model_path.read_bytes()
    assert record["num_timesteps"] == FRAMES and record["bytes"] == len(model)
    assert record["sha256"] == hashlib.sha256(model).hexdigest()
    assert archived.finished and archived.trained_frames == FRAMES and archived.hyperparams == hyperparams
    pd.testing.assert_frame_equal(runs.load_episodes(archived), runs.load_episodes(first))
    assert runs.read_stored_text(archived.path / "train.log") == (first.path / "train.log").read_text()
    # The monitor files and train.log are kept gzip-compressed, the same bytes each time they are archived, the
    # monitors without their wall-clock column t.
    assert not list(archived.path.glob("*.monitor.csv")) and not (archived.path / "train.log").exists()
    compressed = sorted(archived.path.glob("*.monitor.csv.gz"))
    assert [path.name for path in compressed] == ["0.monitor.csv.gz", "1.monitor.csv.gz"]
    original = (first.path / "0.monitor.csv").read_text().splitlines()
    summary = gzip.decompress(compressed[0].read_bytes()).decode().splitlines()
    assert summary[0] == original[0] and original[1] == "r,l,t,is_success" and len(summary) > 2  # SB3's JSON line
    assert summary[1:] == [",".join(value for column, value in enumerate(row.split(",")) if column != 2)
                           for row in original[1:]]  # "r,l,is_success", and the same rows without t
    assert runs.monitor_summary('#{"t_start": 1.5}\nr,l,t\r\n0.0,3,2.558222\r\n') == '#{"t_start": 1.5}\nr,l\r\n0.0,3\r\n'
    again = runs.archive_run(first, tmp_path / "archive-2")
    assert (again.path / "0.monitor.csv.gz").read_bytes() == compressed[0].read_bytes()
    shutil.copyfile(first.path / "0.monitor.csv", archived.path / "0.monitor.csv")
    with pytest.raises(ValueError, match="environment 0's monitor file both plain and gzip-compressed"):
        runs.load_episodes(archived)
    (archived.path / "0.monitor.csv").unlink()

    # Reports load it as a finished run of the same settings rather than retraining it ...
    spec = runs.RunSpec("ours", REAL, 1, FRAMES, hyperparams=hyperparams, env_kwargs=room_env_kwargs(room_dataset))
    assert runs.train_or_load(tmp_path / "archive", spec) == archived
    # ... but new evaluations need the model.
    with pytest.raises(FileNotFoundError, match="archived run"):
        runs.evaluate_run(archived, 1)
    assert runs.archive_run(archived, tmp_path / "again").record_path.read_text() == archived.record_path.read_text()
    with pytest.raises(ValueError, match="already under"):
        runs.archive_run(archived, tmp_path / "archive")


def test_archiving_another_model_with_a_taken_id_keeps_both(room_runs, tmp_path):
    _, _, (first, second) = room_runs
    archived_first = runs.archive_run(first, tmp_path / "archive")
    # Seed 2 numbered 1 on another machine: the archive's <env>_1 is seed 1's, so it becomes <env>_2.
    elsewhere = tmp_path / "elsewhere" / "ours" / "aux_a2c" / f"{REAL}_1"
    shutil.copytree(second.path, elsewhere)
    archived_second = runs.archive_run(runs.Run.load(elsewhere), tmp_path / "archive")
    assert archived_second.path.name == f"{REAL}_2" and archived_second.seed == 2
    assert runs.find_runs(tmp_path / "archive") == [archived_first, archived_second]
    assert archived_first.seed == 1 and archived_first.record_path.read_text() != archived_second.record_path.read_text()
    # The same models again: their copies are overwritten, wherever they are.
    assert runs.archive_run(first, tmp_path / "archive").path == archived_first.path
    assert runs.archive_run(runs.Run.load(elsewhere), tmp_path / "archive").path == archived_second.path
    assert len(runs.find_runs(tmp_path / "archive")) == 2


def test_only_finished_runs_are_archived(tmp_path):
    write_finished_run(tmp_path / "logs" / "ours" / "aux_a2c" / f"{REAL}_1", REAL, 1, 1000, trained=999)
    (stopped,) = runs.find_runs(tmp_path / "logs")
    with pytest.raises(ValueError, match="not finished"):
        runs.archive_run(stopped, tmp_path / "archive")
    assert not (tmp_path / "archive").exists()


def test_an_archive_never_writes_outside_its_folder(tmp_path):
    """args.yml's algo names a folder of the archive: "../.." in a received run must not escape it."""
    path = tmp_path / "logs" / "ours" / "aux_a2c" / f"{REAL}_1"
    write_finished_run(path, REAL, 1, 1000, trained=1000)
    args = yaml.safe_load((path / REAL / "args.yml").read_text())
    (path / REAL / "args.yml").write_text(yaml.dump({**args, "algo": "../../.."}))
    with pytest.raises(ValueError, match="outside .*archive/deep; a run's label and algo are single folder names"):
        runs.archive_run(runs.Run.load(path), tmp_path / "archive" / "deep")
    assert sorted(entry.name for entry in tmp_path.iterdir()) == ["logs"]


def test_run_files_asking_for_python_objects_are_refused(tmp_path):
    """rl-zoo3's OrderedDict tag is read; any other Python tag (code to run) is refused by name."""
    path = tmp_path / "logs" / "ours" / "aux_a2c" / f"{REAL}_1"
    write_finished_run(path, REAL, 1, 1000, trained=1000)
    (path / REAL / "config.yml").write_text("!!python/object/apply:os.system ['touch pwned']\n")
    with pytest.raises(ValueError, match="config.yml, line 1: could not determine a constructor for the tag .*os.system.*safe loader"):
        runs.Run.load(path)
    assert not (tmp_path / "pwned").exists() and not pathlib.Path("pwned").exists()
    ordered = "!!python/object/apply:collections.OrderedDict\n- - - aux_tasks\n    - ours\n"
    (path / REAL / "config.yml").write_text(ordered)
    assert runs.Run.load(path).config == {"aux_tasks": "ours"}


def benchmark_script(name: str = "reproduce_paper"):
    """benchmarks/<name>.py as a module (benchmarks/ is a folder of scripts, not a package)."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def experiment_main(monkeypatch, tmp_path: Path, experiment: dict | str, *options: str):
    """reproduce_paper.py run on an experiment file of ``experiment`` (its keys, or the file's text)
    with the run ``options``; the script's module, to run it again."""
    path = tmp_path / "experiment.yml"
    path.write_text(experiment if isinstance(experiment, str) else yaml.safe_dump(experiment, sort_keys=False))
    monkeypatch.setattr("sys.argv", ["reproduce_paper.py", "--experiment", str(path), *options])
    reproduce_paper = benchmark_script()
    reproduce_paper.main()
    return reproduce_paper


def refused(monkeypatch, capsys, tmp_path: Path, experiment: dict | str, *options: str) -> str:
    """The error of :func:`experiment_main` refusing its experiment (argparse's exit code 2)."""
    with pytest.raises(SystemExit) as stopped:
        experiment_main(monkeypatch, tmp_path, experiment, *options)
    assert stopped.value.code == 2
    return capsys.readouterr().err


def test_goal_confusion_groups_every_evaluation_episode_under_its_goal(room_runs):
    _, _, (run, _) = room_runs
    lines = benchmark_script("goal_confusion").confusion_lines(run, 0.5, 8, checkpoint=CHECKPOINT_FRAMES, n_envs=2)
    overall = float(lines[0].rsplit("SR ", 1)[1])
    rows = [line.strip("| ").split(" | ") for line in lines if line.startswith("| 0.") or line.startswith("| 1.")]
    assert rows and sum(int(row[2]) for row in rows) == 8
    assert sum(int(row[2]) * float(row[3]) for row in rows) / 8 == pytest.approx(overall, abs=1e-3)
    assert lines[-1].startswith(f"Correlation over the {sum(int(row[1]) for row in rows)} goals")


def test_goal_confusion_refuses_a_house_run():
    house_run = runs.Run(Path("logs/ours/VisNav-House-v0_1"), {"env": "VisNav-House-v0", "algo": "aux_a2c"}, {})
    with pytest.raises(ValueError, match="trained on VisNav-House-v0; goal confusion is defined for dataset environments"):
        benchmark_script("goal_confusion").confusion_lines(house_run, 0.5, 8)


def test_the_checkpoint_report_is_cached_and_regenerates_from_an_archive(room_runs, tmp_path):
    root, _, made = room_runs
    reproduce_paper = benchmark_script()
    plan = runs.Plan(log_root=root, seeds=(1, 2), frames=FRAMES, hyperparams={}, env_kwargs={}, eval_episodes=3)
    lines = reproduce_paper.checkpoint_lines(REAL, {"ours": made}, plan, 3, 0.5, (0.0,))
    report = "\n".join(lines)
    assert "|  | 50 | 100 |\n|---|---|---|\n| Ours seed 1 | " in report and "\n| Ours seed 2 | " in report
    # SR 0: the first checkpoint, on both seeds and so in their mean
    assert "- where any seed's is -):\n\n|  | seed 1 | seed 2 | mean |\n|---|---|---|---|\n| Ours | 50 | 50 | 50 |" in report
    # The checkpoint at the last frame is left for the final model, which has learned from the last rollout too.
    name = "evaluation_n3_seed0_complexity=0.5.csv"
    assert sorted(path.name for path in made[0].path.glob(f"*{name}")) == [f"checkpoint50_{name}", name]

    archived = [runs.archive_run(run, tmp_path / "archive") for run in made]
    assert all(run.checkpoints == {} for run in archived)  # no checkpoint files, their evaluations only
    # ... kept gzip-compressed (a fifth of the size), which the report reads as it reads the plain files
    assert sorted(path.name for path in archived[0].path.glob(f"*{name}*")) == [f"checkpoint50_{name}.gz", f"{name}.gz"]
    assert gzip.decompress((archived[0].path / f"{name}.gz").read_bytes()) == (made[0].path / name).read_bytes()
    assert reproduce_paper.checkpoint_lines(REAL, {"ours": archived}, plan, 3, 0.5, (0.0,)) == lines


def test_the_late_mean_averages_each_runs_last_readings_and_needs_that_many(room_runs):
    root, _, made = room_runs
    reproduce_paper = benchmark_script()
    plan = runs.Plan(log_root=root, seeds=(1, 2), frames=FRAMES, hyperparams={}, env_kwargs={}, eval_episodes=3)
    env_kwargs = reproduce_paper.checkpoint_env_kwargs(REAL, 0.5)
    readings = {run.seed: [metrics.SR for _, metrics in sorted(reproduce_paper.checkpoint_evaluations(
        run, 3, plan.eval_seed, env_kwargs, plan.eval_envs).items())] for run in made}
    assert all(len(srs) == 2 for srs in readings.values())  # the checkpoint at 50 frames and the final model
    both = "\n".join(reproduce_paper.checkpoint_lines(REAL, {"ours": made}, plan, 3, 0.5, (0.8,), late_readings=2))
    means = [sum(readings[seed]) / 2 for seed in (1, 2)]
    row = f"| Ours | {means[0]:.3f} | {means[1]:.3f} | {sum(means) / 2:.3f} |"
    assert "last 2 readings above" in both and f"|  | seed 1 | seed 2 | mean |\n|---|---|---|---|\n{row}" in both
    last = "\n".join(reproduce_paper.checkpoint_lines(REAL, {"ours": made}, plan, 3, 0.5, (0.8,), late_readings=1))
    assert f"| Ours | {readings[1][-1]:.3f} | {readings[2][-1]:.3f} |" in last  # the final models alone
    too_many = "\n".join(reproduce_paper.checkpoint_lines(REAL, {"ours": made}, plan, 3, 0.5, (0.8,), late_readings=3))
    assert "|---|---|---|---|\n| Ours | - | - | - |" in too_many


def test_a_seed_mean_of_frames_to_a_threshold_is_missing_where_any_seed_missed():
    reproduce_paper = benchmark_script()
    reached = pd.DataFrame({"seed 1": [100.0, 300.0], "seed 2": [200.0, math.nan]}, index=["Ours", "PAAC"])
    meaned = reproduce_paper.with_seed_mean(reached)
    assert meaned.loc["Ours", "mean"] == 150 and math.isnan(meaned.loc["PAAC", "mean"])
    assert reproduce_paper.with_seed_mean(reached[["seed 1"]]).columns.tolist() == ["seed 1"]  # one seed: no mean


def test_a_checkpoints_only_block_holds_the_runs_and_their_checkpoint_tables_alone(room_runs, tmp_path, monkeypatch):
    root, _, made = room_runs
    results = tmp_path / "RESULTS.md"
    reproduce_paper = experiment_main(
        monkeypatch, tmp_path, {"section": "reread", "envs": [REAL], "methods": ["ours"], "seeds": [1, 2],
                                "frames": FRAMES, "checkpoint_eval": [3, 0.5]},
        "--log-root", str(root), "--report-only", "--checkpoints-only", "--results", str(results))
    plan = runs.Plan(log_root=root, seeds=(1, 2), frames=FRAMES, hyperparams={}, env_kwargs={}, eval_episodes=1000,
                     eval_envs=16)
    lines = [*reproduce_paper.runs_lines(REAL, {"ours": made}),
             *reproduce_paper.checkpoint_lines(REAL, {"ours": made}, plan, 3, 0.5, (0.8,))]
    begin, end = "<!-- reproduce_paper.py reread: begin -->", "<!-- reproduce_paper.py reread: end -->"
    assert results.read_text() == "\n".join([begin, *lines, end, ""])
    assert lines[2].startswith("Runs: Ours seeds [1, 2]")
    assert not list((tmp_path / "results").iterdir())  # no figures
    assert not list(made[0].path.glob("evaluation_n1000_*"))  # nor the main evaluation


def test_the_recipe_s_runs_are_reported_under_their_own_label(room_runs, tmp_path, monkeypatch):
    root, _, made = room_runs  # sb3-aux train without --paper: the default recipe
    assert not made[0].paper
    results, labelled = tmp_path / "RESULTS.md", tmp_path / "logs"
    labelled.mkdir()
    (labelled / "ours").symlink_to(root / "ours")
    reproduce_paper = experiment_main(
        monkeypatch, tmp_path, {"section": "recipe", "recipe": True, "envs": [REAL], "methods": ["ours"], "seeds": [1],
                                "frames": FRAMES, "checkpoint_eval": [3, 1]},
        "--log-root", str(labelled), "--report-only", "--checkpoints-only", "--results", str(results))
    assert "No finished runs yet." in results.read_text()  # the recipe's runs are labelled ours-recipe
    (labelled / "ours").rename(labelled / "ours-recipe")
    reproduce_paper.main()
    assert "Runs: Ours seeds [1]" in results.read_text()


@pytest.mark.parametrize("key, value", [("curriculum", [0.1, 1000]), ("gated_curriculum", [0.1, 0.1, 0.7]),
                                        ("fine_tune", ["tau0.1", 1000])])
def test_the_recipe_refuses_the_keys_of_the_chain_it_replaces(monkeypatch, capsys, tmp_path, key, value):
    error = refused(monkeypatch, capsys, tmp_path, {"recipe": True, key: value})
    assert f"recipe trains the default recipe as one run, whose curriculum is its own: drop {key}" in error


def test_a_checkpoints_only_block_needs_finished_runs_and_their_checkpoint_readings(monkeypatch, capsys, tmp_path):
    for experiment, options in (({"checkpoint_eval": [200, 1]}, []), ({}, ["--report-only"])):
        error = refused(monkeypatch, capsys, tmp_path, experiment, "--checkpoints-only", *options)
        assert "--checkpoints-only reports the checkpoint readings of finished runs: give it with --report-only, " \
               "for an experiment with checkpoint_eval" in error


def test_the_robustness_report_evaluates_the_final_models_with_its_keywords_over_their_runs(room_runs, tmp_path):
    root, _, made = room_runs
    reproduce_paper = benchmark_script()
    plan = runs.Plan(log_root=root, seeds=(1, 2), frames=FRAMES, hyperparams={}, env_kwargs={}, eval_episodes=3)
    lines = reproduce_paper.robustness_lines({"ours": made}, plan, REAL, {"augment": True})
    report = "\n".join(lines)
    assert report.startswith("Robustness: the final models on 3 episodes of the fixed task list (seed 0) with "
                             "augment=True over their runs' environment keywords")
    for run in made:  # trained on the images as stored (augment=False), played here on augmented ones
        assert run.env_kwargs["augment"] is False
        cached = experiments.read_episodes(run.path / "evaluation_n3_seed0_augment=True.csv")
        assert cached == runs.evaluate_run(run, 3, 0, {"augment": True})
    archived = [runs.archive_run(run, tmp_path / "archive") for run in made]
    assert reproduce_paper.robustness_lines({"ours": archived}, plan, REAL, {"augment": True}) == lines


def reading_jobs(root: Path, hyperparams: dict, room_dataset: Path, tau: float) -> list[tuple[runs.RunSpec, dict]]:  # noqa: F811
    """read_checkpoints' jobs for the room_runs under ``root``: both seeds, read at ``tau``."""
    plan = runs.Plan(log_root=root, seeds=(1, 2), frames=FRAMES, hyperparams=hyperparams,
                     env_kwargs=room_env_kwargs(room_dataset), eval_episodes=2)
    return [(spec, {"complexity": tau}) for spec in plan.specs("ours", REAL)]


def test_the_checkpoint_reader_reads_each_saved_checkpoint_below_the_budget_once(room_runs, room_dataset):  # noqa: F811
    root, hyperparams, made = room_runs
    reproduce_paper = benchmark_script()
    jobs = reading_jobs(root, hyperparams, room_dataset, 0.25)
    assert reproduce_paper.read_checkpoints(root, jobs, 2, 0, 1, poll_seconds=0.01) == [(made[0].path, 50), (made[1].path, 50)]
    name = "checkpoint50_evaluation_n2_seed0_complexity=0.25.csv"
    assert all((run.path / name).is_file() and not list(run.path.glob("checkpoint100_*.csv")) for run in made)
    assert reproduce_paper.read_checkpoints(root, jobs, 2, 0, 1, poll_seconds=0.01) == []  # cached


def test_a_checkpoint_reader_process_follows_a_run_until_it_is_finished(room_runs, room_dataset, tmp_path,  # noqa: F811
                                                                      monkeypatch):
    """A run being trained: a checkpoint half written, then whole, then the final model saved."""
    source_root, hyperparams, made = room_runs
    root = tmp_path / "logs"
    training = root / made[0].path.relative_to(source_root)
    shutil.copytree(made[0].path, training, ignore=shutil.ignore_patterns("*evaluation_*", f"{REAL}.zip"))
    checkpoint = training / "rl_model_50_steps.zip"
    whole = checkpoint.read_bytes()
    checkpoint.write_bytes(whole[: len(whole) // 2])
    # Imported by name, as the script's own process is, so that a spawned process finds its function.
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "benchmarks"))
    reproduce_paper = importlib.import_module("reproduce_paper")
    assert reproduce_paper.saved_checkpoints(runs.Run.load(training)) == []
    checkpoint.write_bytes(whole)
    assert reproduce_paper.saved_checkpoints(runs.Run.load(training)) == [50]  # not 100: the budget's

    jobs = reading_jobs(root, hyperparams, room_dataset, 0.25)[:1]
    reader = multiprocessing.get_context("spawn").Process(target=reproduce_paper.checkpoint_reader,
                                                          args=(1, root, jobs, 2, 0, 1, 0.05))
    reader.start()
    try:
        reading = training / "checkpoint50_evaluation_n2_seed0_complexity=0.25.csv"
        deadline = time.monotonic() + 120
        while not reading.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.5)
        assert reading.is_file() and reader.is_alive()  # read, and waiting for the run to finish
        shutil.copyfile(made[0].model_path, training / f"{REAL}.zip")
        reader.join(timeout=60)
        assert reader.exitcode == 0 and not list(training.glob("checkpoint100_*"))
    finally:
        reader.kill()


def test_reading_checkpoints_alongside_needs_checkpoints_to_read(monkeypatch, capsys, tmp_path):
    error = refused(monkeypatch, capsys, tmp_path, {"checkpoint_frames": 1000}, "--read-checkpoints-alongside")
    assert "--read-checkpoints-alongside reads the checkpoints of runs being trained" in error


def test_a_late_mean_of_no_readings_is_refused(monkeypatch, capsys, tmp_path):
    error = refused(monkeypatch, capsys, tmp_path, {"late_readings": 0})
    assert "experiment.yml: late_readings is a number of readings to average, at least 1; got 0" in error


@pytest.mark.parametrize("key", ["wrong_terminate_reward", "collision_reward"])
def test_a_reward_outside_minus_one_to_zero_is_refused(monkeypatch, capsys, tmp_path, key):
    assert f"{key} must be a number in [-1, 0]" in refused(monkeypatch, capsys, tmp_path, {key: 0.01})


def test_environment_flags_set_every_run_s_env_kwargs_and_label():
    assert experiments.env_settings(None, None) == ({}, "")
    assert experiments.env_settings(0.0, 128) == ({"wrong_terminate_reward": 0.0, "resolution": 128}, "-wrong0-res128")
    assert experiments.env_settings(-0.02, None) == ({"wrong_terminate_reward": -0.02}, "-wrong-0.02")
    assert experiments.env_settings(0.0, None, collision_reward=-0.01) == (
        {"wrong_terminate_reward": 0.0, "collision_reward": -0.01}, "-wrong0-collide-0.01")
    assert experiments.env_settings(0.0, None, distinct_goals=True) == (
        {"wrong_terminate_reward": 0.0, "distinct_goals": True}, "-wrong0-distinct")
    assert experiments.env_settings(0.0, None, distinct_goals=True, augment=False) == (
        {"wrong_terminate_reward": 0.0, "distinct_goals": True, "augment": False}, "-wrong0-distinct-noaug")
    assert experiments.env_settings(0.0, None, augmentation={"max_crop": 0.05, "contrast": (0.9, 1.1)}) == (
        {"wrong_terminate_reward": 0.0, "augmentation": {"max_crop": 0.05, "contrast": [0.9, 1.1]}},
        "-wrong0-aug_max_crop0.05_contrast0.9to1.1")
    assert experiments.evaluation_name(10, 0, {"augmentation": {"max_crop": 0.05, "contrast": [0.9, 1.1]},
                                                   "complexity": 0.1}, 1) == (
        "evaluation_n10_seed0_augmentation_max_crop0.05_contrast0.9to1.1-complexity=0.1.csv")
    # The reference rows play the runs' task list: distinct goals change it, a reward does not.
    plan = runs.Plan(log_root=Path("logs"), seeds=(1,), frames=FRAMES, hyperparams={}, eval_episodes=3,
                     env_kwargs={"wrong_terminate_reward": 0.0, "distinct_goals": True})
    assert experiments.reference_env_kwargs(REAL, plan) == {"distinct_goals": True}
    assert experiments.reference_env_kwargs(HOUSE, dataclasses.replace(plan, env_kwargs={"resolution": 48})) == {
        "house_split": "evaluation"}


def test_the_reference_rows_play_the_goals_the_runs_played_whichever_file_chose_them(tmp_path):
    """The zoo files choose the goals (the recipe's "auto", the paper's every goal, their env_kwargs),
    where the experiment names none: the references follow the runs' own settings, not the plan's."""
    budget = PAPER_TRAINING_FRAMES[REAL]
    for configuration in ("recipe", "paper"):
        write_finished_run(tmp_path / configuration / "ours" / "aux_a2c" / f"{REAL}_1", REAL, 1, budget, trained=budget,
                           configuration=configuration)
    (recipe,), (paper,) = runs.find_runs(tmp_path / "recipe"), runs.find_runs(tmp_path / "paper")
    plan = runs.Plan(log_root=tmp_path, seeds=(1,), frames=budget, hyperparams={}, eval_episodes=3, env_kwargs={})
    assert experiments.reference_env_kwargs(REAL, plan, [recipe]) == {"distinct_goals": "auto"}
    assert experiments.reference_env_kwargs(REAL, plan, [paper, paper]) == {"distinct_goals": False}
    assert experiments.reference_env_kwargs(REAL, plan) == {}  # no runs: the plan's, the environment's default
    with pytest.raises(ValueError, match="the runs played different task lists .*'auto'.*False.*report them apart"):
        experiments.reference_env_kwargs(REAL, plan, [recipe, paper])


@pytest.mark.parametrize("key, value, message", [
    ("distinct_goals", True, "distinct_goals is an option of VisNav-Real-v0's goals: give envs: [VisNav-Real-v0] alone"),
    ("no_augmentation", True, "no_augmentation is an option of VisNav-Real-v0's"),
    ("augmentation", {"max_crop": 0.05}, "augmentation is an option of VisNav-Real-v0's")])
def test_dataset_only_keys_are_refused_for_the_houses(monkeypatch, capsys, tmp_path, key, value, message):
    assert message in refused(monkeypatch, capsys, tmp_path, {key: value, "envs": [REAL, HOUSE]})


@pytest.mark.parametrize("keys, message", [
    ({"augmentation": {"max_crop": 0.05}, "no_augmentation": True},
     "augmentation sets the ranges of augmented images and no_augmentation shows none: give one"),
    ({"augmentation": {"crop": 0.05}}, "augmentation: Unknown augmentation field(s) ['crop']"),
    ({"augmentation": {"max_crop": 0.5}}, "augmentation: Bad augmentation ranges: max_crop must be a fraction"),
    ({"augmentation": {"max_crop": "five"}}, "augmentation: Bad augmentation ranges: max_crop must be a fraction in "
                                              "[0, 0.5) (two sides are cut), got 'five'"),
])
def test_bad_augmentation_keys_are_refused(monkeypatch, capsys, tmp_path, keys, message):
    assert message in refused(monkeypatch, capsys, tmp_path, {"envs": [REAL], **keys})


@pytest.mark.parametrize("resolution", [90, 32])
def test_a_resolution_the_policy_or_the_targets_cannot_take_is_refused(monkeypatch, capsys, tmp_path, resolution):
    assert f"resolution must be a multiple of 4 (the pooling of the regression targets) and at least 36 " \
           f"(the policy's convolutions); got {resolution}" in refused(monkeypatch, capsys, tmp_path,
                                                                       {"resolution": resolution})


def test_hyperparameter_overrides_label_their_runs():
    label = experiments.hyperparameter_label({"learning_rate_decay_frames": 1e6, "ent_coef": 0.01, "n_steps": 5})
    assert label == "-learning_rate_decay_frames1e6-ent_coef0.01-n_steps5"
    assert experiments.hyperparameter_label({}) == ""
    weights = {"aux_weights": {"depth_prediction": 0.2, "reconstruction": 1e-3}}
    assert experiments.hyperparameter_label(weights) == "-aux_weights_depth_prediction0.2_reconstruction0.001"


def test_a_method_s_own_overrides_follow_every_run_s_in_its_runs_and_label():
    own = {"ours": {"aux_weights": {"attention_reconstruction": 0.1}}, "a2c_vn": {"aux_weights": {"reconstruction": 1.0}}}
    overrides = experiments.method_overrides(("ours", "a2c_vn", "paac"), {"ent_coef": 0.01}, own)
    assert overrides == {"ours": {"ent_coef": 0.01, **own["ours"]}, "a2c_vn": {"ent_coef": 0.01, **own["a2c_vn"]},
                         "paac": {"ent_coef": 0.01}}
    assert list(overrides["ours"]) == ["ent_coef", "aux_weights"]  # the label's order
    assert experiments.hyperparameter_label(overrides["a2c_vn"]) == "-ent_coef0.01-aux_weights_reconstruction1"


def test_a_method_takes_its_legacy_preset_and_task_options_in_its_label():
    own = {"ours": {"aux_tasks": "legacy_ours"},
           "ours_no_att": {"aux_options": {"depth_prediction": {"hidden_channels": 8}}}}
    overrides = experiments.method_overrides(("ours", "ours_no_att"), {}, own)
    assert experiments.hyperparameter_label(overrides["ours"]) == "-aux_taskslegacy_ours"
    assert experiments.hyperparameter_label(overrides["ours_no_att"]) == "-aux_options_depth_prediction_hidden_channels8"
    with pytest.raises(ValueError, match="aux_tasks: legacy_ours_no_att gives what the log's sections 1-71 trained"):
        experiments.method_overrides(("ours_no_att",), {}, {"ours_no_att": {"aux_tasks": "legacy_ours"}})
    with pytest.raises(ValueError, match="aux_options names \\['attention_reconstruction'\\]"):
        experiments.method_overrides(("ours_no_att",), {"aux_options": {"attention_reconstruction": {"size": 21}}}, {})


@pytest.mark.parametrize(
    "experiment,messages",
    [
        ({"learning_starts": 100, "hyperparams": {"learning_starts": 5}},
         ["['learning_starts'] are set by", "not in hyperparams"]),
        ({"methods": ["ours"], "method_hyperparams": {"ours": {"learning_starts": 5}}, "learning_starts": 100},
         ["['learning_starts'] are set by"]),
        ({"methods": ["a2c_vn"], "hyperparams": {"aux_tasks": "ours"}}, ["aux_tasks would replace the tasks"]),
        # Checked for every method before the first run trains.
        ({"methods": ["ours", "paac"], "hyperparams": {"aux_weights": {"depth_prediction": 0.2}}},
         ["aux_weights or aux_options for paac: aux_weights names ['depth_prediction']"]),
        ({"methods": ["a2c_vn"], "method_hyperparams": {"a2c_vn": {"aux_weights": {"attention_reconstruction": 0.1}}}},
         ["aux_weights or aux_options for a2c_vn: aux_weights names ['attention_reconstruction']"]),
        ({"method_hyperparams": {"ourz": {"ent_coef": 0.01}}}, ["method_hyperparams takes a method", "ourz"]),
        ({"method_hyperparams": {"ours": {}}}, ["method_hyperparams takes a method", "then KEY:VALUE pairs"]),
        ("method_hyperparams:\n  ours: {ent_coef: 0.01}\n  ours: {n_steps: 5}\n", ["['ours'] given twice in one mapping"]),
        ({"method_seeds": {"ours": "one"}}, ["method_seeds takes a method, then whole-number seeds (ours 1)"]),
        ({"methods": ["paac"], "method_seeds": {"ours": [1]}},
         ["method_seeds for ['ours'], which are not among its methods ['paac']"]),
        ({"methods": ["ours"], "method_hyperparams": {"a2c_vn": {"ent_coef": 0.01}}},
         ["method_hyperparams for ['a2c_vn'], which are not among its methods ['ours']"]),
        ({"methods": ["ours"], "hyperparams": {"ent_coef": 0.01}, "method_hyperparams": {"ours": {"ent_coef": 0.02}}},
         ["['ent_coef'] are given both by hyperparams and by method_hyperparams' ours"]),
        ({"fine_tune": ["tau0.1-wrong0", "1e6"]}, ["fine_tune is the source runs' label", "1e6"]),
        ({"methods": ["ours"], "fine_tune": ["x" * 250, 1000]},
         ["the run label ours-from_xxx", "has 265 characters, over the 255 of a folder name; name the runs of "
                                         "fine_tune with fine_tune_label"]),
        ({"envs": [REAL], "robustness_eval": {"augmnet": True}},
         ["robustness_eval: VisNav-Real-v0 takes no ['augmnet']; its keywords are ['augment', 'augmentation', "]),
        ({"fine_tune_label": "section51"}, ["fine_tune_label names the runs of fine_tune", "without fine_tune"]),
        ({"collision_reward": -0.01, "hyperparams": {"monitor_kwargs": {}}},  # the key logs is_success
         ["['monitor_kwargs'] are set by curriculum, gated_curriculum, learning_starts or collision_reward"]),
        ({"fine_tune": ["", 1000], "fine_tune_label": "a/b"}, ["(e.g. section51); got 'a/b'"]),
    ],
)
def test_bad_hyperparameter_overrides_are_refused_with_one_error(monkeypatch, capsys, tmp_path, experiment, messages):
    error = refused(monkeypatch, capsys, tmp_path, experiment)
    assert all(message in error for message in messages), error
