"""Atomic writes: a file is absent, its old version or complete, whenever the writer dies."""

from __future__ import annotations

import json
import os
import random
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from stable_baselines3.common.env_util import make_vec_env
from aux_helpers import room_dataset, room_env_kwargs  # noqa: F401  (room_dataset is a fixture)

from sb3_aux.aux_a2c import AuxA2C
from sb3_aux.common.files import atomic_copy, atomic_path, atomic_write_text, remove_stale_temporaries


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "results.md"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="disk full"):
        with atomic_path(target) as temporary:
            temporary.write_text("half of the ne")
            raise RuntimeError("disk full")
    assert target.read_text() == "old"
    assert sorted(path.name for path in tmp_path.iterdir()) == ["results.md"]


def test_a_write_replaces_the_file_with_a_new_file_s_permissions(tmp_path: Path) -> None:
    target = atomic_write_text(tmp_path / "sub" / "notes.txt", "new")
    assert target.read_text() == "new"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask  # not mkstemp's 0600


def test_a_copy_keeps_content_and_mode(tmp_path: Path) -> None:
    source = tmp_path / "run.sh"
    source.write_text("#!/bin/sh\n")
    source.chmod(0o750)
    copy = atomic_copy(source, tmp_path / "archive" / "run.sh")
    assert copy.read_text() == "#!/bin/sh\n" and stat.S_IMODE(copy.stat().st_mode) == 0o750


def test_temporaries_of_dead_writers_are_removed_and_live_ones_kept(tmp_path: Path) -> None:
    target = tmp_path / "model.zip"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".model.zip.{int(dead.stdout)}.abc123.zip"
    alive = tmp_path / f".model.zip.{os.getppid()}.def456.zip"  # the pytest runner's parent: running
    other = tmp_path / ".model.zip.notes"
    for path in (stale, alive, other):
        path.write_text("partial")
    assert remove_stale_temporaries(target) == [stale]
    assert not stale.exists() and alive.exists() and other.exists()


CHILD = textwrap.dedent("""
    import json, sys
    from stable_baselines3.common.callbacks import CheckpointCallback
    from sb3_aux.aux_a2c import AuxA2C
    folder, env_kwargs = sys.argv[1], json.loads(sys.argv[2])
    model = AuxA2C("NavPolicy", "VisNav-Real-v0", aux_tasks="unreal", n_envs=2, env_kwargs=env_kwargs, seed=0,
                   device="cpu", n_steps=5, replay_buffer_size=1500, replay_batch_size=2, replay_sequence_length=4,
                   augmentation_start=None)
    # A checkpoint of model and replay (1500 rows of 2 envs: about 40 MB) at every rollout: the
    # process spends most of its time saving.
    checkpoints = CheckpointCallback(save_freq=5, save_path=folder, save_replay_buffer=True)
    print("training", flush=True)
    model.learn(10_000_000, callback=checkpoints)
""")


def test_sigkill_during_checkpoint_saves_never_leaves_a_broken_model_or_replay(room_dataset, tmp_path: Path) -> None:  # noqa: F811
    """Kill a training process at random moments while it saves checkpoints (model zip and replay
    pickle every rollout), many times; every model and replay file under its real name loads, and
    the newest pair resumes training."""
    rng = random.Random(0)
    env_kwargs = json.dumps(room_env_kwargs(room_dataset))
    for kill in range(12):  # non-atomic saves left a broken file after about 1 kill in 4
        folder = tmp_path / f"kill{kill}"
        child = subprocess.Popen([sys.executable, "-c", CHILD, str(folder), env_kwargs], stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "training"
        deadline = time.monotonic() + 30
        while len(list(folder.glob("rl_model_replay_buffer_*_steps.pkl"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 4.0))  # a few save cycles of about 1 s
        child.send_signal(signal.SIGKILL)
        child.wait()
        models = sorted(folder.glob("rl_model_*_steps.zip"), key=lambda path: int(path.stem.split("_")[-2]))
        replays = {int(path.stem.split("_")[-2]): path for path in folder.glob("rl_model_replay_buffer_*_steps.pkl")}
        assert len(models) >= 2 and len(replays) >= 2
        for path in models:  # no half-written model under a real name
            AuxA2C.load(path, device="cpu")
        newest = max(steps for steps in replays if folder / f"rl_model_{steps}_steps.zip" in models)
        env = make_vec_env("VisNav-Real-v0", n_envs=2, env_kwargs=json.loads(env_kwargs))
        model = AuxA2C.load(folder / f"rl_model_{newest}_steps.zip", env=env, device="cpu")
        for steps, path in replays.items():
            model.load_replay_buffer(path)  # every replay under a real name unpickles
        model.load_replay_buffer(replays[newest])
        assert model.num_timesteps == newest
        model.learn(20, reset_num_timesteps=False)
        assert model.num_timesteps == newest + 20


RESUMING_CHILD = textwrap.dedent("""
    import json, sys
    from stable_baselines3.common.env_util import make_vec_env
    from sb3_aux.aux_a2c import AuxA2C
    from sb3_aux.common.callbacks import ResumeCheckpointCallback
    folder, env_kwargs = sys.argv[1], json.loads(sys.argv[2])
    env = make_vec_env("VisNav-Real-v0", n_envs=2, env_kwargs=env_kwargs, seed=0, monitor_dir=folder)
    model = AuxA2C("NavPolicy", env, aux_tasks="unreal", seed=0, device="cpu", n_steps=5, replay_buffer_size=1500,
                   replay_batch_size=2, replay_sequence_length=4, augmentation_start=None)
    print("training", flush=True)
    model.learn(10_000_000, callback=ResumeCheckpointCallback(folder, save_freq=10))  # one at every rollout
""")


def test_sigkill_during_resume_checkpoints_leaves_the_last_complete_one_to_resume(room_dataset, tmp_path: Path) -> None:  # noqa: F811
    """Kill a run at random moments while it writes a resume checkpoint (model, 40 MB of replay, state,
    marker) at every rollout; the newest complete checkpoint always resumes, and its frames go on."""
    from sb3_aux.common import resume

    rng = random.Random(1)
    env_kwargs = room_env_kwargs(room_dataset)
    for kill in range(4):
        folder = tmp_path / f"kill{kill}"
        child = subprocess.Popen([sys.executable, "-c", RESUMING_CHILD, str(folder), json.dumps(env_kwargs)],
                                 stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "training"
        deadline = time.monotonic() + 30
        while resume.latest_checkpoint(folder) is None and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 3.0))
        child.send_signal(signal.SIGKILL)
        child.wait()
        checkpoint = resume.latest_checkpoint(folder)
        assert checkpoint is not None
        frames = resume.read_marker(checkpoint)["num_timesteps"]
        env = make_vec_env("VisNav-Real-v0", n_envs=2, env_kwargs=env_kwargs, seed=0, monitor_dir=str(folder),
                           monitor_kwargs={"override_existing": False})
        model = AuxA2C.load_checkpoint(checkpoint, env, device="cpu")
        assert model.num_timesteps == frames and model.replay_buffer.size == min(frames // 2, 1500)
        model.learn(20)
        assert model.num_timesteps == frames + 20
