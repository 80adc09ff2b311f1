"""``sb3-aux train | enjoy``: rl-zoo3's own ``train`` / ``enjoy`` with ``aux_a2c`` and the sb3-aux env ids.

Every flag other than ``--method`` goes to rl-zoo3 unchanged (``-n``, ``-f``, ``--seed``,
``--vec-env subproc``, ``-tb``, ``-params``, ``--eval-freq``, ``-optimize``, ``--storage`` ...);
see ``python -m rl_zoo3.train -h`` and ``python -m rl_zoo3.enjoy -h``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

TRAIN_CONFIG_FLAGS = ("-conf", "--conf-file")
"""rl-zoo3's flag for a hyperparameter file (``--method`` picks one from ``zoo_configs/``)."""


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    train = subparsers.add_parser(
        "train",
        help="rl-zoo3 train with --algo aux_a2c and zoo_configs/<method>.yml; other flags go to rl-zoo3",
        description=__doc__,
        allow_abbrev=False,  # an abbreviation must never swallow an rl-zoo3 flag
    )
    # No choices here: listing them would import torch for every sb3-aux command;
    # method_config_path names the valid ones.
    train.add_argument("--method", help="paac, unreal, a2c_vn, ours (the default), ours_no_att or ours_no_att_dyn: "
                       "hyperparameters from zoo_configs/<method>.yml, the default recipe (or give rl-zoo3's -conf FILE)")
    train.add_argument("--paper", action="store_true",
                       help="the paper's literal configuration instead, zoo_configs/paper/<method>.yml (its reward and "
                            "curriculum collapse on the dataset: docs/LOG.md sections 1-3)")
    train.add_argument("--resume", metavar="RUN", help="continue the run in folder RUN (rl-zoo3's <log>/aux_a2c/<env>_<id>) "
                       "from its latest resume checkpoint, exactly as if it had not stopped: its own flags, frame count, "
                       "schedules, replay, episodes and logs (give no other flag)")
    train.add_argument("--optuna-heartbeat", type=int, default=60, metavar="SECONDS",
                       help="-optimize on an RDB --storage (postgresql://...): each worker marks its trial alive this "
                            "often, and a trial silent for twice as long (its worker killed) is marked failed (default 60)")
    train.set_defaults(handler=run_train, passes_extra_args=True)

    enjoy = subparsers.add_parser(
        "enjoy",
        help="rl-zoo3 enjoy with --algo aux_a2c and -f logs (train's default); other flags go to rl-zoo3",
        description=__doc__,
        allow_abbrev=False,
    )
    enjoy.set_defaults(handler=run_enjoy, passes_extra_args=True)


def _has_flag(argv: Sequence[str], flags: Sequence[str]) -> bool:
    return any(arg in flags or any(arg.startswith(f"{flag}=") for flag in flags) for arg in argv)


def call_rl_zoo(entry_point: Callable[[], None], program: str, argv: Sequence[str]) -> int:
    """Run an rl-zoo3 entry point that parses ``sys.argv`` (its ``train()`` / ``enjoy()`` take none)."""
    saved_argv = sys.argv
    sys.argv = [program, *argv]
    try:
        entry_point()
    finally:
        sys.argv = saved_argv
    return 0


DEFAULT_METHOD = "ours"
"""The paper's full method, trained when neither --method nor -conf is given."""


KEY_VALUE_FLAGS = ("-params", "--hyperparams", "--env-kwargs", "--eval-env-kwargs")
"""rl-zoo3's flags of ``KEY:VALUE`` pairs, whose VALUE it evaluates as Python."""
FRAMES_FLAGS = ("-n", "--n-timesteps")


def check_zoo_flags(extra_args: Sequence[str]) -> None:
    """Refuse the rl-zoo3 flag values that would end in a traceback inside rl-zoo3 or train
    something else without a word: a VALUE that is not a Python expression (``augment:no``) and a
    frame count below 1 (rl-zoo3 saves an untrained model).

    :raises ValueError: naming the flag, the pair and the fix
    """
    import rl_zoo3.utils

    flag = None
    for index, arg in enumerate(extra_args):
        if arg in FRAMES_FLAGS and index + 1 < len(extra_args):
            value = extra_args[index + 1]
            if value.lstrip("-").isdigit() and int(value) < 1 and int(value) != -1:  # -1: rl-zoo3's "from the file"
                raise ValueError(f"{arg} {value}: the frames to train must be at least 1 (or leave {arg} out for the file's n_timesteps)")
        if arg.startswith("-"):
            flag = arg if arg in KEY_VALUE_FLAGS else None
            continue
        if flag is None:
            continue
        key, separator, value = arg.partition(":")
        try:
            if not separator:
                raise SyntaxError("no ':'")
            eval(value, dict(vars(rl_zoo3.utils)))  # what rl-zoo3's StoreDict does with it, in its module's names
        except (SyntaxError, NameError) as error:
            raise ValueError(
                f"{flag} {arg}: rl-zoo3 reads KEY:VALUE with VALUE a Python value, and {value!r} is not one ({error}); "
                f"write e.g. {key or 'key'}:False, {key or 'key'}:0.5 or {key or 'key'}:'text' (quote text in the shell: "
                f"\"{key or 'key'}:'text'\")"
            ) from None


def train_argv(method: str | None, extra_args: Sequence[str], paper: bool = False) -> list[str]:
    """rl-zoo3 ``train`` arguments: ``--algo aux_a2c``, the method's file (the paper's with ``paper``),
    then the user's flags (later flags win in argparse, so a user's own ``--algo`` still applies)."""
    from sb3_aux.zoo import ALGO_NAME, method_config_path

    check_zoo_flags(extra_args)
    argv = ["--algo", ALGO_NAME]
    if _has_flag(extra_args, TRAIN_CONFIG_FLAGS):
        if method is not None or paper:
            raise ValueError(f"give either {'--paper' if paper else '--method'} or -conf FILE, not both")
    else:
        argv += ["--conf-file", str(method_config_path(method or DEFAULT_METHOD, paper=paper))]
    return [*argv, *extra_args]


@contextlib.contextmanager
def sigterm_stops_training() -> Iterator[None]:
    """Make SIGTERM (``kill PID``, a scheduler's time limit) stop training with nothing lost: the run
    writes a resume checkpoint after the update under way and stops there
    (:func:`~sb3_aux.common.callbacks.stop_at_next_checkpoint`), and rl-zoo3 saves the model trained so
    far. Without a resume checkpoint under way (``resume_checkpoint_frames: 0``, another algorithm,
    before ``learn`` starts), or at a second SIGTERM, it stops at once, the way Ctrl-C does. A job
    started in the background (``nohup ... &``) ignores SIGINT, so without this a long run could only
    be killed and would lose its model. Signal handlers can only be set from the main thread;
    elsewhere SIGTERM keeps its usual effect."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from sb3_aux.common.callbacks import stop_at_next_checkpoint

    stopping = False

    def interrupt(signum: int, frame: object) -> None:
        nonlocal stopping
        if not stopping and stop_at_next_checkpoint():
            stopping = True
            print("sb3-aux train: SIGTERM: writing a resume checkpoint after the update under way, then stopping "
                  "(a second SIGTERM stops at once)", file=sys.stderr, flush=True)
            return
        raise KeyboardInterrupt(f"stopped by signal {signum}")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def resume_argv(run: str, method: str | None, extra_args: Sequence[str], paper: bool = False) -> tuple[list[str], Path, Path]:
    """The rl-zoo3 arguments that made ``run``, its latest resume checkpoint (absolute) and the folder
    the run was started in (its arguments' relative paths are relative to it).

    :raises ValueError: other flags were given, or ``run`` has no complete checkpoint
    """
    from sb3_aux.common import resume

    if method is not None or paper or extra_args:
        given = [f"--method {method}"] * (method is not None) + ["--paper"] * paper + list(extra_args)
        raise ValueError(f"--resume continues a run with the flags it was started with; give it alone (got also "
                         f"{' '.join(given)})")
    checkpoint = resume.latest_checkpoint(run)
    if checkpoint is None:
        raise ValueError(f"{run} holds no complete resume checkpoint ({resume.RESUME_FOLDER}/<frames>/{resume.MARKER}): "
                         "give the folder of a run sb3-aux train made (logs/aux_a2c/<env>_<id>); runs write one every "
                         "resume_checkpoint_frames frames (250,000 by default)")
    marker = resume.read_marker(checkpoint)
    return list(marker["argv"]), Path(checkpoint).resolve(), Path(marker.get("cwd", os.getcwd()))


@contextlib.contextmanager
def working_directory(folder: Path) -> Iterator[None]:
    """Run the body in ``folder``, then return to where it was."""
    previous = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(previous)


def run_train(args: argparse.Namespace) -> int:
    import functools

    import rl_zoo3.train
    import torch as th

    from sb3_aux.common import resume
    from sb3_aux.zoo import NavExperimentManager

    if args.resume is None:
        argv, started_in = train_argv(args.method, args.extra_args, paper=args.paper), Path.cwd()
        manager = functools.partial(NavExperimentManager, optuna_heartbeat=args.optuna_heartbeat)
    else:
        argv, checkpoint, started_in = resume_argv(args.resume, args.method, args.extra_args, args.paper)
        manager = functools.partial(NavExperimentManager, resume_from=checkpoint)
        threads = resume.read_marker(checkpoint).get("torch_threads")
        if threads is not None:  # torch's results on CPU depend on its thread count (a flag in argv sets the same)
            th.set_num_threads(threads)
    rl_zoo3.train.ExperimentManager = manager  # train() offers no other way to pass it
    try:
        with sigterm_stops_training(), working_directory(started_in):
            return call_rl_zoo(rl_zoo3.train.train, "sb3-aux train", argv)
    finally:
        rl_zoo3.train.ExperimentManager = NavExperimentManager


def run_enjoy(args: argparse.Namespace) -> int:
    from rl_zoo3.enjoy import enjoy

    from sb3_aux.zoo import ALGO_NAME

    return call_rl_zoo(enjoy, "sb3-aux enjoy", ["--algo", ALGO_NAME, "-f", "logs", *args.extra_args])
