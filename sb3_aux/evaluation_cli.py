"""``sb3-aux evaluate``: the paper's metrics of a saved model or a reference agent, as a table, CSV and JSON."""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym

from sb3_aux.common.files import atomic_path, atomic_write_text
from sb3_aux.envs.agents import RandomAgent, ShortestPathAgent
from sb3_aux.evaluation import NavigationMetrics, Predictor, evaluate_navigation, format_metrics_table

REFERENCE_AGENTS = {"shortest_path": "Shortest path", "random": "Random"}
"""``--agent`` choices -> their row names in the table (paper Table 3)."""


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    evaluate = subparsers.add_parser(
        "evaluate", help="SR, MT, MS, GD and SPL of a saved model or a reference agent on a fixed task list"
    )
    evaluate.add_argument("--env", required=True, help="environment id, e.g. VisNav-Real-v0")
    source = evaluate.add_mutually_exclusive_group(required=True)
    source.add_argument("--model", help="saved model (.zip), e.g. logs/aux_a2c/VisNav-Real-v0_1/VisNav-Real-v0.zip")
    source.add_argument("--agent", choices=sorted(REFERENCE_AGENTS), help="a reference agent instead of a model")
    evaluate.add_argument("--algo", default="aux_a2c", help="algorithm of --model: aux_a2c (default) or an rl-zoo3 --algo name")
    evaluate.add_argument("--references", action="store_true", help="add the shortest-path and random rows to the table")
    evaluate.add_argument("-n", "--n-episodes", type=int, default=1000, help="episodes (default 1000, as the paper)")
    evaluate.add_argument("--seed", type=int, default=0, help="episode k resets with seed + k (default 0)")
    evaluate.add_argument("--deterministic", action="store_true", help="greedy actions (default: sample, as A2C-VN)")
    evaluate.add_argument("--n-envs", type=int, default=1,
                          help="environments playing the task list at once, with batched predictions (much faster "
                               "for a model; a stochastic model's episodes depend on it; default 1)")
    evaluate.add_argument("--env-kwargs", default="{}", help='environment keywords as JSON, e.g. \'{"dataset_path": "room.hdf5"}\'')
    evaluate.add_argument("--device", default="cpu", help="torch device of the model (default cpu)")
    evaluate.add_argument("--out", help="write PREFIX.csv (one row per episode) and PREFIX.json (the metrics)")
    evaluate.set_defaults(handler=run_evaluate)


def parse_env_kwargs(text: str) -> dict[str, Any]:
    """``--env-kwargs`` JSON -> a dict, or a ValueError that shows the expected form."""
    try:
        env_kwargs = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"--env-kwargs is not valid JSON ({error}); e.g. '{{\"dataset_path\": \"room.hdf5\"}}'") from None
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {text!r}; e.g. '{{\"resolution\": 48}}'")
    return env_kwargs


def load_model(path: str, algo: str, device: str, env_id: str, env_kwargs: dict[str, Any]) -> Predictor:
    """A saved model of ``algo`` (``aux_a2c`` or any algorithm in rl-zoo3's ``ALGOS``) to evaluate on
    ``env_id`` built with ``env_kwargs``. An aux_a2c model is read without unpickling
    (:meth:`~sb3_aux.aux_a2c.AuxA2C.load_weights`): evaluating a file runs no code it holds."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"--model {path}: no such file (rl-zoo3 saves logs/<algo>/<env>_<id>/<env>.zip)")
    if algo == "aux_a2c":
        from gymnasium import spaces

        from sb3_aux.aux_a2c import AuxA2C
        from sb3_aux.envs.lattice import N_ACTIONS
        from sb3_aux.envs.nav_env import check_resolution, navigation_observation_space

        # The spaces every sb3-aux environment has, at the resolution it will be built with (no slow env build).
        resolution = check_resolution({**gym.spec(env_id).kwargs, **env_kwargs}.get("resolution", 84))
        return AuxA2C.load_weights(path, navigation_observation_space(resolution), spaces.Discrete(N_ACTIONS), device)
    from rl_zoo3 import ALGOS

    import sb3_aux.zoo  # noqa: F401  (aux_a2c joins ALGOS)

    if algo not in ALGOS:
        raise ValueError(f"--algo {algo!r} is not an rl-zoo3 algorithm; choose one of: {', '.join(sorted(ALGOS))}")
    return ALGOS[algo].load(path, device=device)


def reference_agent(name: str, env: gym.Env | list[gym.Env], seed: int) -> Predictor:
    """The reference agent ``name`` (a key of :data:`REFERENCE_AGENTS`) acting in ``env`` (or these envs)."""
    return ShortestPathAgent(env) if name == "shortest_path" else RandomAgent(seed)


def _json_number(value: float) -> float | None:
    return None if isinstance(value, float) and math.isnan(value) else value  # JSON has no NaN


def write_results(prefix: str, rows: dict[str, NavigationMetrics], settings: dict[str, Any]) -> list[Path]:
    """``PREFIX.csv``: one line per episode and row; ``PREFIX.json``: the settings and every row's metrics."""
    csv_path, json_path = Path(f"{prefix}.csv"), Path(f"{prefix}.json")
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    episode_rows = [{"name": name, **row} for name, metrics in rows.items() for row in metrics.episode_rows()]
    with atomic_path(csv_path) as temporary, temporary.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(episode_rows[0]))
        writer.writeheader()
        writer.writerows(episode_rows)
    summaries = {name: {k: _json_number(v) for k, v in m.summary().items()} for name, m in rows.items()}
    atomic_write_text(json_path, json.dumps({**settings, "metrics": summaries}, indent=2) + "\n")
    return [csv_path, json_path]


def run_evaluate(args: argparse.Namespace) -> int:
    import torch as th

    from sb3_aux.registration import ENVIRONMENTS, check_env_kwargs

    if args.n_episodes < 1:
        raise ValueError(f"-n must be at least 1, got {args.n_episodes}")
    if args.n_envs < 1:
        raise ValueError(f"--n-envs must be at least 1, got {args.n_envs}")
    if args.seed < 0:  # numpy's seeding would refuse it only after the environments are built
        raise ValueError(f"--seed must be at least 0 (episode k resets with seed + k), got {args.seed}")
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    if args.env not in ENVIRONMENTS:  # the metrics read what only these report (info["shortest_path_length"], ...)
        raise ValueError(f"sb3-aux evaluate measures navigation in {sorted(ENVIRONMENTS)}, not {args.env!r}; for "
                         "another environment use rl-zoo3's evaluation (sb3-aux enjoy)")
    if args.device != "auto":
        try:
            th.device(args.device)
        except RuntimeError:
            raise ValueError(f"--device {args.device!r} is no torch device: give cpu, cuda or auto") from None
    check_env_kwargs(args.env, env_kwargs)
    model = load_model(args.model, args.algo, args.device, args.env, env_kwargs) if args.model else None  # before a slow env build
    envs = [gym.make(args.env, **env_kwargs) for _ in range(args.n_envs)]
    if model is not None:
        sources = {Path(args.model).stem: model}
    else:
        sources = {REFERENCE_AGENTS[args.agent]: reference_agent(args.agent, envs, args.seed)}
    if args.references:
        for name, title in REFERENCE_AGENTS.items():
            sources.setdefault(title, reference_agent(name, envs, args.seed))
    rows = {
        name: evaluate_navigation(source, envs, n_episodes=args.n_episodes, seed=args.seed, deterministic=args.deterministic)
        for name, source in sources.items()
    }
    for env in envs:
        env.close()
    print(format_metrics_table(rows))
    if args.out:
        settings = {"env": args.env, "env_kwargs": env_kwargs, "model": args.model, "agent": args.agent,
                    "n_episodes": args.n_episodes, "seed": args.seed, "deterministic": args.deterministic,
                    "n_envs": args.n_envs}
        for path in write_results(args.out, rows, settings):
            print(f"wrote {path}")
    return 0
