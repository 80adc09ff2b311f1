"""rl-zoo3 integration: the hyperparameter files, aux_a2c in rl-zoo3, ``sb3-aux train|enjoy|evaluate``."""

from __future__ import annotations

import argparse
import inspect
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import rl_zoo3
import rl_zoo3.enjoy
import rl_zoo3.exp_manager
import rl_zoo3.train
import sqlalchemy
import yaml
from aux_helpers import room_dataset, room_env_kwargs  # noqa: F401
from postgres_helpers import postgres_url  # noqa: F401
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState
from stable_baselines3.common.callbacks import EvalCallback
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from sb3_aux import runs
from sb3_aux.aux_a2c import DEFAULT_LEARNING_RATE, PAPER_TRAINING_FRAMES, AuxA2C
from sb3_aux.aux_tasks import AUX_TASK_PRESETS, resolve_aux_tasks
from sb3_aux.cli import main
from sb3_aux.common import resume
from sb3_aux.common.callbacks import CurriculumCallback
from sb3_aux.envs.dataset_env import DatasetNavEnv
from sb3_aux.zoo import (
    ALGO_NAME,
    METHODS,
    ZOO_CONFIG_DIR,
    NavExperimentManager,
    convert_aux_a2c_params,
    method_config_path,
)

ENV_IDS = ("VisNav-House-v0", "VisNav-Room-v0", "VisNav-Real-v0")
TABLE1 = {"n_envs": 16, "n_steps": 20, "gamma": 0.99, "learning_rate_decay_frames": 4e7,
          "ent_coef": 0.001, "vf_coef": 0.5, "max_grad_norm": 0.5, "replay_buffer_size": 2000}
TABLE1_LEARNING_RATE = 7e-4


def zoo_learning_rate(env_id: str, paper: bool) -> float:
    """The initial learning rate of a method's zoo entry: Table 1's in the paper's files and the
    houses' (whose gate was found under it), the default recipe's (AuxA2C's default) elsewhere."""
    return TABLE1_LEARNING_RATE if paper or env_id == "VisNav-House-v0" else DEFAULT_LEARNING_RATE
TINY_LEARNER = ["n_envs:2", "n_steps:5", "replay_buffer_size:60", "replay_batch_size:2", "replay_sequence_length:4",
                "augmentation_start:None"]  # the room's images as stored (augment=False), which AuxA2C would not override


def zoo_env_kwargs(dataset: Path) -> list[str]:
    """``--env-kwargs`` in rl-zoo3's ``key:python-expression`` form."""
    return [f"{key}:{value!r}" for key, value in room_env_kwargs(dataset).items()]


RECIPE_KEYS = ("curriculum", "augmentation_start", "learning_rate_drops", "env_kwargs", "callback", "learning_rate")
"""Where a method's default recipe and its paper configuration may differ."""


def test_one_file_per_method_and_configuration_with_table1_values():
    legacy = {name for name in AUX_TASK_PRESETS if name.startswith("legacy_")}  # presets, not methods
    for folder in (ZOO_CONFIG_DIR, ZOO_CONFIG_DIR / "paper"):
        assert sorted(path.stem for path in folder.glob("*.yml")) == sorted(METHODS) == sorted(set(AUX_TASK_PRESETS) - legacy)
    defaults = inspect.signature(AuxA2C.__init__).parameters
    for method in METHODS:
        recipe = yaml.safe_load(method_config_path(method).read_text())
        paper = yaml.safe_load(method_config_path(method, paper=True).read_text())
        assert set(recipe) == set(paper) == set(ENV_IDS)
        for env_id in ENV_IDS:
            for entry in (recipe[env_id], paper[env_id]):
                assert entry["aux_tasks"] == method and entry["policy"] == "NavPolicy"
                assert {key: entry[key] for key in TABLE1} == TABLE1
                assert entry["n_timesteps"] == PAPER_TRAINING_FRAMES[env_id]
            assert [recipe[env_id]["learning_rate"], paper[env_id]["learning_rate"]] == [
                zoo_learning_rate(env_id, paper=False), TABLE1_LEARNING_RATE]
            # The same learner; the paper's reward and no schedule of the recipe's.
            assert ({k: v for k, v in recipe[env_id].items() if k not in RECIPE_KEYS}
                    == {k: v for k, v in paper[env_id].items() if k not in RECIPE_KEYS})
            # The dataset's goals: the paper's every one, the recipe's distinct ones where there are any.
            dataset = env_id == "VisNav-Real-v0"
            assert paper[env_id]["env_kwargs"] == {"wrong_terminate_reward": -0.1, **({"distinct_goals": False} if dataset else {})}
            assert [paper[env_id][key] for key in RECIPE_KEYS[:3]] == [None, None, None]
            assert recipe[env_id].get("env_kwargs") == ({"distinct_goals": "auto"} if dataset else None)
            assert "callback" not in recipe[env_id]
        # The dataset's recipe is AuxA2C's and the environment's defaults, spelled out (the one-liner
        # trains what the command does).
        assert {key: recipe["VisNav-Real-v0"][key] for key in RECIPE_KEYS[:3]} == {
            "curriculum": defaults["curriculum"].default, "augmentation_start": list(defaults["augmentation_start"].default),
            "learning_rate_drops": [list(drop) for drop in defaults["learning_rate_drops"].default]}
        assert recipe["VisNav-Real-v0"]["env_kwargs"] == {
            "distinct_goals": inspect.signature(DatasetNavEnv).parameters["distinct_goals"].default}


@pytest.mark.parametrize("paper", [False, True])
@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("method", METHODS)
def test_every_entry_builds_its_model_through_rl_zoo3(method, env_id, paper, room_dataset, tmp_path):  # noqa: F811
    env_kwargs = room_env_kwargs(room_dataset) if env_id == "VisNav-Real-v0" else {"house_seed": 0, "resolution": 48}
    manager = NavExperimentManager(
        argparse.Namespace(), ALGO_NAME, env_id, str(tmp_path), hyperparams={"n_envs": 1}, env_kwargs=env_kwargs,
        eval_freq=-1, verbose=0, config=str(method_config_path(method, paper=paper)),
    )
    model, _ = manager.setup_experiment()
    assert isinstance(model, AuxA2C)
    assert model.aux_task_config == resolve_aux_tasks(method)
    assert (model.n_steps, model.gamma, model.ent_coef, model.vf_coef) == (20, 0.99, 0.001, 0.5)
    assert model.lr_schedule(1.0) == pytest.approx(zoo_learning_rate(env_id, paper))
    curricula = [callback for callback in manager.callbacks if isinstance(callback, CurriculumCallback)]
    ramps = [(c.start, c.end, c.ramp_start_frames, c.ramp_end_frames) for c in curricula]
    assert ramps == ([(0.3, 1.0, 500_000, 4_500_000)] if env_id == "VisNav-Real-v0" and paper else [])  # A2C-VN's timing
    # --env-kwargs add to the file's: the paper's reward stays beside the dataset path given.
    assert model.env.get_attr("wrong_terminate_reward") == [-0.1 if paper else 0.0]
    assert (model.curriculum is None) == paper and (model.augmentation_start is None) == paper
    model.env.close()


@pytest.mark.parametrize(("env_id", "greedy"), [("VisNav-Real-v0", False), ("CartPole-v1", True)])
def test_rl_zoo3_evaluates_navigation_with_sampled_actions(env_id, greedy, room_dataset, tmp_path):  # noqa: F811
    assert rl_zoo3.train.ExperimentManager is NavExperimentManager  # what sb3-aux train and -optimize use
    env_kwargs = room_env_kwargs(room_dataset) if env_id == "VisNav-Real-v0" else {}
    manager = NavExperimentManager(
        argparse.Namespace(), ALGO_NAME, env_id, str(tmp_path), hyperparams={"n_envs": 1},
        env_kwargs=env_kwargs, eval_env_kwargs=env_kwargs, eval_freq=10, verbose=0,
        config=str(method_config_path("paac")) if env_id == "VisNav-Real-v0" else None,
    )
    assert manager.deterministic_eval is greedy
    if env_id == "VisNav-Real-v0":
        model, _ = manager.setup_experiment()
        (evaluation,) = [callback for callback in manager.callbacks if isinstance(callback, EvalCallback)]
        assert evaluation.deterministic is False
        model.env.close()


def test_aux_a2c_is_in_every_rl_zoo3_lookup():
    # rl_zoo3.train / enjoy / exp_manager all read the one dict, so a user's script that imports
    # sb3_aux.zoo can call rl_zoo3.train.train() with --algo aux_a2c.
    for module in (rl_zoo3, rl_zoo3.train, rl_zoo3.enjoy, rl_zoo3.exp_manager):
        assert module.ALGOS[ALGO_NAME] is AuxA2C


def test_train_evaluate_enjoy_end_to_end(room_dataset, tmp_path, capsys):  # noqa: F811
    logs, tensorboard = tmp_path / "logs", tmp_path / "tb"
    assert main([
        "train", "--method", "ours", "--env", "VisNav-Real-v0", "-n", "40", "-f", str(logs), "--seed", "1",
        "--eval-freq", "-1", "--log-interval", "1", "-tb", str(tensorboard), "-params", *TINY_LEARNER,
        "aux_weights:{'depth_prediction': 0.2}", "augmentation_start:['curriculum', 0.5]",  # the default recipe,
        "--env-kwargs", *zoo_env_kwargs(room_dataset), "augment:True",           # on augmenting environments
    ]) == 0
    run = logs / "aux_a2c" / "VisNav-Real-v0_1"  # rl-zoo3's -f layout
    # The training lock stays behind, released (deleting it could race a second trainer); the finished run has
    # dropped its resume checkpoint.
    assert {p.name for p in run.iterdir()} == {"0.monitor.csv", "1.monitor.csv", "VisNav-Real-v0", "VisNav-Real-v0.zip",
                                               ".training.lock"}
    # rl-zoo3 dumps these as OrderedDicts; its own get_saved_hyperparams reads them with the unsafe loader.
    saved_args = yaml.unsafe_load((run / "VisNav-Real-v0" / "args.yml").read_text())
    assert saved_args["algo"] == ALGO_NAME and saved_args["conf_file"] == str(method_config_path("ours"))
    saved_config = yaml.unsafe_load((run / "VisNav-Real-v0" / "config.yml").read_text())
    assert saved_config["aux_tasks"] == "ours" and saved_config["n_envs"] == 2
    model = AuxA2C.load(run / "VisNav-Real-v0.zip", device="cpu")
    assert model.num_timesteps == 40 and model.n_envs == 2
    assert model.aux_task_config == resolve_aux_tasks("ours", {"depth_prediction": 0.2})
    # The default recipe's schedules ran: tau held at 0.1 for 8 frames, then on the deadline's ramp to 1 at 16 (no
    # window of 500 episodes yet), and the images as stored, augmented from 20 frames (the gate never opened at tau 1).
    (events,) = (tensorboard / "VisNav-Real-v0").glob("AuxA2C_1")
    accumulator = EventAccumulator(str(events))
    accumulator.Reload()
    complexities = [event.value for event in accumulator.Scalars("curriculum/complexity")]
    assert complexities == pytest.approx([0.1, 0.3, 1.0, 1.0])  # rollouts at 0, 10, 20 and 30 of 40 frames
    assert [event.value for event in accumulator.Scalars("augmentation/on")] == [0.0, 0.0, 1.0, 1.0]

    out = tmp_path / "eval" / "ours"
    capsys.readouterr()
    assert main([
        "evaluate", "--env", "VisNav-Real-v0", "--model", str(run / "VisNav-Real-v0.zip"), "-n", "3", "--references",
        "--n-envs", "2", "--env-kwargs", json.dumps({**room_env_kwargs(room_dataset), "max_episode_steps": 20}), "--out", str(out),
    ]) == 0
    table = capsys.readouterr().out
    assert "Shortest path" in table and "Random" in table and "VisNav-Real-v0" in table
    summary = json.loads(out.with_suffix(".json").read_text())
    assert set(summary["metrics"]) == {"VisNav-Real-v0", "Shortest path", "Random"}
    assert summary["metrics"]["Shortest path"]["SR"] == 1.0 and summary["metrics"]["Shortest path"]["SPL"] == 1.0
    assert summary["n_envs"] == 2
    assert len(out.with_suffix(".csv").read_text().splitlines()) == 1 + 3 * 3

    assert main(["enjoy", "--env", "VisNav-Real-v0", "-f", str(logs), "--exp-id", "1", "--no-render", "-n", "5"]) == 0
    assert f"Loading {run / 'VisNav-Real-v0.zip'}" in capsys.readouterr().out


def test_cli_errors_name_the_problem_and_the_fix(room_dataset, capsys, tmp_path):  # noqa: F811
    assert main(["train", "--method", "nope", "--env", "VisNav-Real-v0"]) == 2
    assert "methods: paac" in capsys.readouterr().err
    assert main(["train", "--env", "VisNav-Real-v0", "-n", "20", "-f", str(tmp_path), "-params", *TINY_LEARNER,
                 "replay_buffer_sise:60", "--env-kwargs", *zoo_env_kwargs(room_dataset)]) == 2
    assert ("unknown aux_a2c hyperparameter(s) ['replay_buffer_sise'] (replay_buffer_sise: did you mean "
            "replay_buffer_size?); it takes augmentation_start, aux_options, aux_tasks," in capsys.readouterr().err)
    assert main(["train", "--env", "VisNav-Real-v0", "-n", "-5"]) == 2
    assert "-n -5: the frames to train must be at least 1" in capsys.readouterr().err
    assert main(["train", "--env", "VisNav-Real-v0", "--env-kwargs", "augment:no"]) == 2
    assert ("--env-kwargs augment:no: rl-zoo3 reads KEY:VALUE with VALUE a Python value, and 'no' is not one"
            in capsys.readouterr().err)
    assert main(["train", "--env", "VisNav-Real-v0", "-params", "ent_coef=0.01"]) == 2
    assert "-params ent_coef=0.01: rl-zoo3 reads KEY:VALUE" in capsys.readouterr().err
    assert main(["train", "--method", "ours", "-conf", "mine.yml"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main(["evaluate", "--env", "VisNav-Real-v0", "--agent", "random", "--env-kwargs", "{bad"]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    assert main(["evaluate", "--env", "VisNav-Nope-v0", "--agent", "random"]) == 2
    assert "VisNav-Real-v0" in capsys.readouterr().err
    assert main(["evaluate", "--env", "VisNav-Real-v0", "--agent", "random", "--n-envs", "0"]) == 2
    assert "--n-envs must be at least 1" in capsys.readouterr().err
    assert main(["evaluate", "--env", "VisNav-Real-v0", "--agent", "random", "--seed", "-3"]) == 2
    assert "--seed must be at least 0 (episode k resets with seed + k), got -3" in capsys.readouterr().err
    assert main(["evaluate", "--env", "VisNav-Real-v0", "--model", "missing.zip", "--env-kwargs", json.dumps(room_env_kwargs(room_dataset))]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["evaluate", "--env", "VisNav-Real-v0", "--agent", "random", "--bogus"])
    assert "unrecognized arguments: --bogus" in capsys.readouterr().err


def test_optimize_with_two_workers_sharing_a_journal_storage(room_dataset, tmp_path):  # noqa: F811
    storage = tmp_path / "study.log"  # rl-zoo3: a .log path is an Optuna JournalStorage file
    argv = [
        sys.executable, "-m", "sb3_aux.cli", "train", "--method", "ours", "--env", "VisNav-Real-v0", "-n", "20",
        "-f", str(tmp_path / "logs"), "-optimize", "--storage", str(storage), "--study-name", "shared",
        "--n-trials", "1", "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots", "--sampler", "random",
        "-params", *TINY_LEARNER, "--env-kwargs", *zoo_env_kwargs(room_dataset), "max_episode_steps:10",
    ]
    workers = [subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for _ in range(2)]
    outputs = [worker.communicate(timeout=120)[0] for worker in workers]
    assert [worker.returncode for worker in workers] == [0, 0], outputs
    study = optuna.load_study(study_name="shared", storage=JournalStorage(JournalFileBackend(str(storage))))
    assert [trial.state for trial in study.trials] == [TrialState.COMPLETE] * 2  # one trial from each worker
    for trial in study.trials:
        hyperparams = convert_aux_a2c_params(trial.params)
        assert hyperparams["aux_tasks"] == "ours" and set(hyperparams["aux_weights"]) == set(AUX_TASK_PRESETS["ours"])
        tasks = resolve_aux_tasks(hyperparams["aux_tasks"], hyperparams["aux_weights"])  # a valid config
        for task, options in AUX_TASK_PRESETS["ours"].items():
            assert options["weight"] / 10 <= tasks[task]["weight"] <= options["weight"] * 10


def test_optimize_on_postgresql_marks_a_killed_worker_s_trial_failed(room_dataset, postgres_url, tmp_path):  # noqa: F811
    def worker(n_trials: int, frames: int) -> subprocess.Popen:
        argv = [
            sys.executable, "-m", "sb3_aux.cli", "train", "--method", "ours", "--env", "VisNav-Real-v0", "-n", str(frames),
            "-f", str(tmp_path / "logs"), "-optimize", "--storage", postgres_url, "--study-name", "killed",
            "--n-trials", str(n_trials), "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots",
            "--sampler", "random", "--optuna-heartbeat", "1", "-params", *TINY_LEARNER,
            "--env-kwargs", *zoo_env_kwargs(room_dataset), "max_episode_steps:10",
        ]
        return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def trials() -> list[optuna.trial.FrozenTrial]:
        try:
            return optuna.load_study(study_name="killed", storage=postgres_url).trials
        except KeyError:  # the study is not created yet
            return []

    def beating_trials() -> set[int]:
        """The trials whose heartbeat Optuna has recorded (a trial that has none is never marked stale)."""
        with optuna.storages.RDBStorage(postgres_url).engine.connect() as connection:
            return {row[0] for row in connection.execute(sqlalchemy.text("SELECT trial_id FROM trial_heartbeats"))}

    killed = worker(n_trials=5, frames=10_000_000)  # a trial far longer than the test: it cannot end before the kill
    deadline = time.monotonic() + 120
    # Optuna's heartbeat thread records a trial's first heartbeat just after the trial starts: a worker killed in
    # between would leave a RUNNING trial that no heartbeat check can find stale.
    while not any(trial.state == TrialState.RUNNING and trial._trial_id in beating_trials() for trial in trials()):
        assert killed.poll() is None and time.monotonic() < deadline, killed.communicate()[0]
        time.sleep(0.2)
    killed.kill()  # SIGKILL, mid-trial: no handler runs
    killed.wait()
    survivor = worker(n_trials=2, frames=200)
    output = survivor.communicate(timeout=300)[0]
    assert survivor.returncode == 0, output
    states = sorted(trial.state.name for trial in trials())
    # The killed worker's trial was marked failed once its heartbeat was 2 s stale, when the survivor began a trial.
    assert states == ["COMPLETE", "COMPLETE", "FAIL"], states


def test_the_weighting_is_a_zoo_key(room_dataset, tmp_path):  # noqa: F811
    logs = tmp_path / "logs"
    assert main(["train", "--method", "unreal", "--env", "VisNav-Real-v0", "-n", "20", "-f", str(logs), "--seed", "1",
                 "--eval-freq", "-1", "-params", *TINY_LEARNER, "aux_weighting:{'gradient_cosine': {'interval': 2}}",
                 "--env-kwargs", *zoo_env_kwargs(room_dataset)]) == 0
    model = AuxA2C.load(logs / "aux_a2c" / "VisNav-Real-v0_1" / "VisNav-Real-v0.zip", device="cpu")
    assert model.aux_weighting_config == {"method": "gradient_cosine", "interval": 2}


def test_sigterm_stops_training_and_saves_the_model(room_dataset, tmp_path):  # noqa: F811
    logs = tmp_path / "logs"
    argv = [
        sys.executable, "-m", "sb3_aux.cli", "train", "--method", "paac", "--env", "VisNav-Real-v0", "-n", "1000000",
        "-f", str(logs), "--seed", "1", "--eval-freq", "-1", "-params", *TINY_LEARNER,
        "--env-kwargs", *zoo_env_kwargs(room_dataset), "max_episode_steps:10",
    ]
    output = tmp_path / "train.log"  # a file, not a pipe: nobody reads the output while it trains
    with output.open("w") as sink:
        trainer = subprocess.Popen(argv, stdout=sink, stderr=subprocess.STDOUT)
    monitor = logs / "aux_a2c" / "VisNav-Real-v0_1" / "0.monitor.csv"
    deadline = time.monotonic() + 120
    # Two header lines, then one per finished episode: with episodes ending, learn() is under way.
    while not (monitor.is_file() and len(monitor.read_text().splitlines()) > 3):
        if trainer.poll() is not None or time.monotonic() > deadline:
            trainer.kill()  # a 1M-frame run: never wait for it to end by itself
            trainer.wait()
            pytest.fail(f"training never got under way:\n{output.read_text()}")
        time.sleep(0.2)
    trainer.send_signal(signal.SIGTERM)
    try:
        trainer.wait(timeout=60)
    except subprocess.TimeoutExpired:
        trainer.kill()  # SIGTERM did not stop it: do not leave a 1M-frame run behind the suite
        trainer.wait()
        pytest.fail(f"training went on after SIGTERM:\n{output.read_text()}")
    assert trainer.returncode == 0, output.read_text()
    (run,) = runs.find_runs(tmp_path, label="logs")  # LOG_ROOT/LABEL/aux_a2c/<run>
    assert 0 < run.trained_frames < 1000000 and not run.finished
    checkpoint = resume.latest_checkpoint(run.path)  # written at the stop: --resume loses none of its frames
    assert checkpoint is not None and 0 < resume.read_marker(checkpoint)["num_timesteps"] < 250_000


def test_train_defaults_to_the_full_method() -> None:
    from sb3_aux.zoo import method_config_path
    from sb3_aux.zoo_cli import train_argv

    assert train_argv(None, ["--env", "VisNav-Real-v0"]) == [
        "--algo", "aux_a2c", "--conf-file", str(method_config_path("ours")), "--env", "VisNav-Real-v0",
    ]
    assert train_argv("paac", ["--env", "VisNav-Real-v0"], paper=True)[3] == str(ZOO_CONFIG_DIR / "paper" / "paac.yml")
    with pytest.raises(ValueError, match="give either --paper or -conf FILE, not both"):
        train_argv(None, ["-conf", "mine.yml"], paper=True)
