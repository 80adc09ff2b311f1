"""Exact resume: a run stopped and continued from its resume checkpoint ends where the uninterrupted
run ends, bit for bit on CPU (weights, optimizer, replay, episodes, curriculum, checkpoints, logs)."""

from __future__ import annotations

import gc
import signal
import subprocess
import sys
import time
from pathlib import Path

import filelock
import numpy as np
import pytest
import torch as th
from aux_helpers import room_dataset, room_env_kwargs  # noqa: F401
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.cli import main
from sb3_aux.common import resume
from sb3_aux.common.callbacks import ResumeCheckpointCallback, SuccessGatedCurriculumCallback, stop_at_next_checkpoint
from sb3_aux.envs.house_env import HouseNavEnv
from sb3_aux.envs.dataset_env import DatasetNavEnv
from sb3_aux.zoo import TRAINING_LOCK, method_config_path

LEARNER = dict(n_steps=5, replay_buffer_size=60, replay_batch_size=2, replay_sequence_length=4, seed=3, device="cpu",
               curriculum={"window": 20, "threshold": 0.15}, augmentation_start=0.5)
"""A small learner with the default recipe's gate (opening within a few hundred frames) and images augmented
from half the frames on."""
TINY_LEARNER = ["n_envs:2", "n_steps:5", "replay_buffer_size:60", "replay_batch_size:2", "replay_sequence_length:4",
                "augmentation_start:None"]  # the room's images as stored (augment=False), which AuxA2C would not override


def learner_and_envs(dataset: Path, monitor_dir: Path, resumed: bool = False, learner_options: dict | None = None,
                     **env_kwargs) -> AuxA2C:
    """A small learner whose environments log to ``monitor_dir`` (appending to its files when ``resumed``)."""
    envs = make_vec_env("VisNav-Real-v0", n_envs=2, seed=3,
                        env_kwargs={**room_env_kwargs(dataset), "augment": True, **env_kwargs},  # LEARNER's schedule
                        monitor_dir=str(monitor_dir),
                        monitor_kwargs={"override_existing": not resumed, "info_keywords": ("is_success",)})
    return AuxA2C("NavPolicy", envs, **{**LEARNER, **(learner_options or {})})


def fresh_envs(dataset: Path, monitor_dir: Path, **env_kwargs):
    """Environments built as :func:`learner_and_envs` built a run's, to resume it."""
    return learner_and_envs(dataset, monitor_dir, resumed=True, **env_kwargs).env


def gate_of(model: AuxA2C) -> SuccessGatedCurriculumCallback:
    """The learner's own curriculum (its ``curriculum`` option)."""
    (gate,) = [c for c in model._schedules if isinstance(c, SuccessGatedCurriculumCallback)]
    return gate


class StopAfter(BaseCallback):
    """Raises KeyboardInterrupt (what SIGTERM becomes under sb3-aux train) mid-rollout past ``frames``."""

    def __init__(self, frames: int):
        super().__init__()
        self.frames = frames

    def _on_step(self) -> bool:
        if self.num_timesteps > self.frames:
            raise KeyboardInterrupt
        return True


class StopRequestAfter(BaseCallback):
    """Asks for a stop at the next checkpoint (what SIGTERM does under sb3-aux train) mid-rollout past ``frames``."""

    def __init__(self, frames: int):
        super().__init__()
        self.frames = frames
        self.asked: list[bool] = []

    def _on_step(self) -> bool:
        if self.num_timesteps > self.frames and not self.asked:
            self.asked.append(stop_at_next_checkpoint())
        return True


def monitor_rows(folder: Path) -> list[list[list[str]]]:
    """Each environment's episodes, every column but the wall-clock one."""
    rows = []
    for path in sorted(folder.glob("*.monitor.csv")):
        header, *lines = (line.split(",") for line in path.read_text().splitlines()[1:])
        rows.append([[value for name, value in zip(header, line) if name != "t"] for line in lines])
    return rows


def assert_same_state(a: AuxA2C, b: AuxA2C) -> None:
    for name in ("policy", "aux_tasks", "aux_weighting"):
        pa, pb = getattr(a, name).state_dict(), getattr(b, name).state_dict()
        assert pa.keys() == pb.keys()
        for key in pa:
            assert th.equal(pa[key], pb[key]), f"{name}.{key}"
    sa, sb = a.policy.optimizer.state_dict()["state"], b.policy.optimizer.state_dict()["state"]
    assert sa.keys() == sb.keys() and all(th.equal(sa[k][n], sb[k][n]) for k in sa for n in sa[k])
    assert a.num_timesteps == b.num_timesteps and a._n_updates == b._n_updates
    for key in a.replay_buffer.observations:
        assert np.array_equal(a.replay_buffer.observations[key], b.replay_buffer.observations[key])
    assert np.array_equal(a.replay_buffer.env_rewards, b.replay_buffer.env_rewards)


def test_a_run_resumed_from_its_checkpoint_ends_bit_identical(room_dataset, tmp_path):  # noqa: F811
    # Augmented on the fly from half the frames on (the default recipe's schedule, the switch after the
    # checkpoint): the environments' own generators must be carried too.
    frames, every = 400, 150
    straight = learner_and_envs(room_dataset, tmp_path / "straight")
    straight.learn(frames)
    assert straight.env.get_attr("augment") == [True, True]

    run = tmp_path / "run"
    stopped = learner_and_envs(room_dataset, run)
    with pytest.raises(KeyboardInterrupt):  # killed past its checkpoint: the episodes after it are logged twice for now
        stopped.learn(frames, callback=[ResumeCheckpointCallback(run, every), StopAfter(every + 100)])
    checkpoint = resume.latest_checkpoint(run)
    assert checkpoint == run / "resume" / "150"
    assert resume.read_marker(checkpoint)["num_timesteps"] == 150
    del stopped

    resumed = AuxA2C.load_checkpoint(checkpoint, fresh_envs(room_dataset, run))
    assert resumed.num_timesteps == 150 and resumed.env.get_attr("augment") == [False, False]
    resumed.learn(callback=[ResumeCheckpointCallback(run, every)])

    assert_same_state(straight, resumed)
    gate, resumed_gate = gate_of(straight), gate_of(resumed)
    assert resumed_gate.raised_at == gate.raised_at and any(frame > 150 for frame, _ in gate.raised_at)
    assert resumed_gate.tau == gate.tau
    assert resumed.env.get_attr("augment") == [True, True]
    assert monitor_rows(run) == monitor_rows(tmp_path / "straight") and len(monitor_rows(run)[0]) > 5
    lines = (run / "0.monitor.csv").read_text().splitlines()
    assert lines[0].startswith("#") and lines[1] == "r,l,t,is_success" and not any(
        line.startswith(("#", "r,")) for line in lines[2:])  # one header, then the episodes
    assert resume.latest_checkpoint(run) == run / "resume" / "300"  # the later one replaced the first
    assert sorted(child.name for child in (run / "resume").iterdir()) == ["300"]


def test_a_stop_request_checkpoints_after_the_update_under_way_and_the_resume_ends_bit_identical(
        room_dataset, tmp_path):  # noqa: F811
    frames, every = 400, 150
    straight = learner_and_envs(room_dataset, tmp_path / "straight")
    straight.learn(frames)

    run = tmp_path / "run"
    stopped = learner_and_envs(room_dataset, run)
    stop = StopRequestAfter(233)
    stopped.learn(frames, callback=[ResumeCheckpointCallback(run, every), stop])  # returns: no KeyboardInterrupt
    # Rollouts of 2 x 5 frames: asked at 234, it finished the rollout to 240 and its update, checkpointed
    # there (not at a multiple of 150) and stopped one step into the next rollout.
    assert stop.asked == [True] and stopped.num_timesteps == 242
    assert resume.latest_checkpoint(run) == run / "resume" / "240"
    assert sorted(child.name for child in (run / "resume").iterdir()) == ["240"]  # the one at 150 replaced
    gc.collect()  # a run an earlier test stopped with KeyboardInterrupt never ended its callbacks
    assert not stop_at_next_checkpoint()  # the stopped learn call is no longer under way
    del stopped

    resumed = AuxA2C.load_checkpoint(resume.latest_checkpoint(run), fresh_envs(room_dataset, run))
    assert resumed.num_timesteps == 240
    checkpoints = ResumeCheckpointCallback(run, every)
    resumed.learn(callback=[checkpoints])
    assert_same_state(straight, resumed)
    assert monitor_rows(run) == monitor_rows(tmp_path / "straight")
    assert resume.latest_checkpoint(run) == run / "resume" / "300"  # periodic again, on the straight run's frames


def test_sigterm_then_resume_trains_what_the_uninterrupted_command_trains(room_dataset, tmp_path):  # noqa: F811
    def argv(folder: Path) -> list[str]:
        return ["train", "--env", "VisNav-Real-v0", "-n", "400", "-f", str(folder), "--seed", "1",
                "--eval-freq", "-1", "--save-freq", "100", "-tb", str(folder / "tb"),
                "-params", *TINY_LEARNER, "resume_checkpoint_frames:200",
                "--env-kwargs", *[f"{key}:{value!r}" for key, value in room_env_kwargs(room_dataset).items()]]

    assert main(argv(tmp_path / "straight")) == 0
    run = tmp_path / "cut" / "aux_a2c" / "VisNav-Real-v0_1"
    output = tmp_path / "cut.log"
    with output.open("w") as sink:  # started in tmp_path with relative folders: the resume below is not
        trainer = subprocess.Popen([sys.executable, "-m", "sb3_aux.cli", *argv(Path("cut"))], cwd=tmp_path, stdout=sink,
                                   stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 300
    while not (run / "resume" / "200" / resume.MARKER).is_file():
        if trainer.poll() is not None or time.monotonic() > deadline:
            trainer.kill()
            trainer.wait()
            pytest.fail(f"no resume checkpoint was written:\n{output.read_text()}")
        time.sleep(0.05)
    trainer.send_signal(signal.SIGTERM)
    assert trainer.wait(timeout=120) == 0, output.read_text()
    assert "writing a resume checkpoint after the update under way" in output.read_text()
    (kept,) = (run / "resume").iterdir()  # a stopped run keeps its checkpoint: the one written at the stop
    stopped_at = resume.read_marker(kept)["num_timesteps"]
    assert kept.name == str(stopped_at) and 200 <= stopped_at < 400
    # It stopped one step (2 frames) after that checkpoint, where rl-zoo3 saved the model.
    assert AuxA2C.load(run / "VisNav-Real-v0.zip", device="cpu").num_timesteps == stopped_at + 2
    threads = resume.read_marker(kept)["torch_threads"]
    assert threads == th.get_num_threads()  # torch's default, as the straight run's

    th.set_num_threads(1 if threads > 1 else 2)  # CPU results depend on it: the resume trains on with the run's
    assert main(["train", "--resume", str(run)]) == 0
    assert th.get_num_threads() == threads
    straight_run = tmp_path / "straight" / "aux_a2c" / "VisNav-Real-v0_1"
    straight = AuxA2C.load(straight_run / "VisNav-Real-v0.zip", device="cpu")
    resumed = AuxA2C.load(run / "VisNav-Real-v0.zip", device="cpu")
    assert resumed.num_timesteps == straight.num_timesteps == 400
    for key, value in straight.policy.state_dict().items():
        assert th.equal(value, resumed.policy.state_dict()[key]), key
    assert monitor_rows(run) == monitor_rows(straight_run)
    # rl-zoo3's checkpoints fall on the same frames; TensorBoard goes on in the run's own folder.
    assert sorted(p.name for p in run.glob("rl_model_*")) == sorted(p.name for p in straight_run.glob("rl_model_*"))
    assert [p.name for p in (tmp_path / "cut" / "tb" / "VisNav-Real-v0").iterdir()] == ["AuxA2C_1"]
    assert not (run / "resume").exists()  # a finished run drops its checkpoint (a GB of replay at full size)
    lock = filelock.FileLock(run / TRAINING_LOCK)
    lock.acquire(timeout=0)  # released
    lock.release()


def test_resume_refuses_what_it_cannot_continue(room_dataset, tmp_path, capsys):  # noqa: F811
    assert main(["train", "--resume", str(tmp_path)]) == 2
    assert "no complete resume checkpoint" in capsys.readouterr().err
    (tmp_path / "resume" / "100").mkdir(parents=True)  # a writer killed before its checkpoint.json
    assert resume.latest_checkpoint(tmp_path) is None
    assert main(["train", "--resume", str(tmp_path), "-n", "5"]) == 2
    assert "give it alone" in capsys.readouterr().err
    assert main(["train", "--env", "VisNav-Real-v0", "-params", "resume_checkpoint_frames:-5"]) == 2
    assert "resume_checkpoint_frames must be a whole number >= 0" in capsys.readouterr().err

    run = tmp_path / "run"
    model = learner_and_envs(room_dataset, run, learner_options={"curriculum": None, "augmentation_start": None})
    gate = SuccessGatedCurriculumCallback(window=20, threshold=0.15)  # a callback of the user's, with a state
    model.learn(100, callback=[ResumeCheckpointCallback(run, 50, callbacks=[gate]), gate])
    checkpoint = resume.latest_checkpoint(run)
    with pytest.raises(ValueError, match="give the same callbacks in the same order"):
        AuxA2C.load_checkpoint(checkpoint, fresh_envs(room_dataset, run), callbacks=[])
    overwritten = make_vec_env("VisNav-Real-v0", n_envs=2, seed=3, env_kwargs=room_env_kwargs(room_dataset),
                               monitor_dir=str(run))  # override_existing=True: the files start over
    with pytest.raises(ValueError, match="override_existing=False"):
        AuxA2C.load_checkpoint(checkpoint, overwritten, callbacks=[gate])
    with pytest.raises(ValueError, match="the checkpoint holds 2 environments"):
        AuxA2C.load_checkpoint(checkpoint, make_vec_env("VisNav-Real-v0", n_envs=1, env_kwargs=room_env_kwargs(room_dataset)),
                               callbacks=[gate])

    # A checkpoint of a command's run, whose training lock another process holds: no second trainer.
    run = tmp_path / "cli"
    model = learner_and_envs(room_dataset, run)
    command = ["--algo", "aux_a2c", "--env", "VisNav-Real-v0", "--conf-file", str(method_config_path("ours"))]
    model.learn(100, callback=[ResumeCheckpointCallback(run, 50, metadata={"argv": command})])
    lock = filelock.FileLock(run / TRAINING_LOCK)
    lock.acquire(timeout=0)
    try:
        assert main(["train", "--resume", str(run)]) == 2
    finally:
        lock.release()
    assert "is being trained by another process" in capsys.readouterr().err


def test_subprocess_environments_are_refused_before_training(room_dataset, tmp_path):  # noqa: F811
    envs = make_vec_env("VisNav-Real-v0", n_envs=2, env_kwargs=room_env_kwargs(room_dataset), vec_env_cls=SubprocVecEnv,
                        vec_env_kwargs={"start_method": "fork"})  # the children have the ids registered
    model = AuxA2C("NavPolicy", envs, **{**LEARNER, "augmentation_start": None})
    try:
        with pytest.raises(ValueError, match="DummyVecEnv.*resume_checkpoint_frames: 0"):
            model.learn(100, callback=ResumeCheckpointCallback(tmp_path, 50))
        assert model.num_timesteps == 0
    finally:
        envs.close()


@pytest.mark.parametrize("make_env", [
    lambda dataset: DatasetNavEnv(dataset, augment=True, resolution=48, verbose=0),
    lambda dataset: HouseNavEnv(resolution=48, episodes_per_house=2),
], ids=["dataset-augmented", "house"])
def test_an_environment_set_to_anothers_state_steps_as_it_does(room_dataset, make_env):  # noqa: F811
    first, second = make_env(room_dataset), make_env(room_dataset)
    try:
        first.reset(seed=11)
        second.reset(seed=12)  # another episode, and for the houses another house
        actions = np.random.default_rng(0).integers(0, 5, size=40)
        for action in actions[:7]:
            first.step(int(action))
        second.set_state(first.get_state())
        for action in actions[7:]:
            results = [env.step(int(action)) for env in (first, second)]
            for key in results[0][0]:
                assert np.array_equal(results[0][0][key], results[1][0][key]), key
            assert results[0][1:4] == results[1][1:4]
            if results[0][2]:
                assert np.array_equal(first.reset()[0]["goal"], second.reset()[0]["goal"])
    finally:
        first.close()
        second.close()


def test_a_resumed_run_keeps_the_hyperparameters_it_started_with(room_dataset, tmp_path):  # noqa: F811
    """An edit of the hyperparameter file (or a new sb3-aux's defaults) between a stop and the resume
    does not reach the run: it goes on with its own config.yml, and ends as the uninterrupted run."""
    conf = tmp_path / "mine.yml"
    conf.write_text(method_config_path("paac").read_text())
    interrupted = tmp_path / "interrupted"
    stop = {"aux_helpers.InterruptOnceCallback": {"after_steps": 25, "flag_file": str(interrupted)}}

    def argv(folder: Path, *extra: str) -> list[str]:
        return ["train", "-conf", str(conf), "--env", "VisNav-Real-v0", "-n", "100", "-f", str(folder), "--seed", "1",
                "--eval-freq", "-1", "-params", *TINY_LEARNER, "resume_checkpoint_frames:20", *extra,
                "--env-kwargs", *[f"{key}:{value!r}" for key, value in room_env_kwargs(room_dataset).items()]]

    assert main(argv(tmp_path / "cut", f"callback:[{stop!r}]")) == 0  # stopped at 50 frames, checkpoint at 40
    run = tmp_path / "cut" / "aux_a2c" / "VisNav-Real-v0_1"
    assert resume.latest_checkpoint(run) == run / "resume" / "40"
    conf.write_text(conf.read_text().replace("ent_coef: 0.001", "ent_coef: 0.5"))  # edited meanwhile
    assert main(["train", "--resume", str(run)]) == 0

    conf.write_text(conf.read_text().replace("ent_coef: 0.5", "ent_coef: 0.001"))
    assert main(argv(tmp_path / "straight", f"callback:[{stop!r}]")) == 0  # the flag exists: not stopped
    straight = AuxA2C.load(tmp_path / "straight" / "aux_a2c" / "VisNav-Real-v0_1" / "VisNav-Real-v0.zip", device="cpu")
    resumed = AuxA2C.load(run / "VisNav-Real-v0.zip", device="cpu")
    assert resumed.ent_coef == 0.001 and resumed.num_timesteps == straight.num_timesteps == 100
    for key, value in straight.policy.state_dict().items():
        assert th.equal(value, resumed.policy.state_dict()[key]), key
