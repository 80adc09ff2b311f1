"""Experiments as files (experiments/*.yml): reproduce_paper.py --experiment reads its keys, the
command line picks runs of them and says how to run them, and a bad file or a key given as a flag
is refused by name."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from sb3_aux import experiments

ROOT = Path(__file__).resolve().parents[1]
ABLATION = ROOT / "experiments" / "log" / "71-fidelity-ablation.yml"


@pytest.fixture(scope="module")
def reproduce_paper():
    spec = importlib.util.spec_from_file_location("reproduce_paper", ROOT / "benchmarks" / "reproduce_paper.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def parsed(reproduce_paper, arguments: list[str]) -> dict:
    return vars(experiments.parse_arguments(reproduce_paper.argument_parser(), arguments))


def test_the_recipe_file_holds_what_its_runs_train(reproduce_paper):
    """Issue 53's 5M-frame runs train from this file: its keys are their settings (and run labels)."""
    recipe = parsed(reproduce_paper, ["--experiment", str(ROOT / "experiments" / "table3-recipe.yml")])
    assert {key: recipe[key] for key in ("section", "log_root", "recipe", "envs", "methods", "seeds", "method_seeds",
                                          "frames", "checkpoint_frames", "checkpoint_eval", "threads", "robustness_eval")} == {
        "section": "table3", "log_root": Path("runs/table3"), "recipe": True, "envs": ["VisNav-Real-v0"],
        "methods": ["paac", "unreal", "a2c_vn", "ours"], "seeds": [1, 2], "method_seeds": {"paac": (1,), "unreal": (1,)},
        "frames": 5e6, "checkpoint_frames": 250_000, "checkpoint_eval": [200.0, 1.0], "threads": 1,
        "robustness_eval": {"distinct_goals": False}}
    assert recipe["hyperparams"] == recipe["method_hyperparams"] == {} and recipe["curriculum"] is None


@pytest.mark.parametrize("path", sorted((ROOT / "experiments").glob("*.yml")), ids=lambda path: path.stem)
def test_every_experiment_file_of_a_table_reads_and_sets_up_its_runs(reproduce_paper, path):
    """experiments/*.yml (the log's blocks are tests/test_results.py's): a key that is no key, or a value
    no run can take, fails here, not when the run starts."""
    args = experiments.parse_arguments(reproduce_paper.argument_parser(), ["--experiment", str(path)])

    def refuse(message):
        raise AssertionError(message)

    setup = experiments.setup(args, refuse)
    assert set(setup.labels) == set(args.methods)
    if path.stem.startswith(("table", "pretrain")):  # the paper's tables: the default command's runs at its budgets
        source = (f"-from_{experiments.load_experiment(path.parent / args.fine_tune_from).section}"
                  if args.fine_tune_from else "")
        assert setup.labels == {method: f"{method}-recipe{source}" for method in args.methods}
        assert all(plan.frames >= 5_000_000 for plan in setup.plans.values())
    elif path.stem.startswith("weighting-"):  # issue 57's measurement: the weighting the only difference, in the label
        weighting = args.hyperparams["aux_weighting"]
        assert setup.labels == {"ours": f"ours-tau0.1-aux_weighting{weighting}-wrong0-distinct-noaug"}, setup.labels


def test_the_command_line_picks_runs_of_the_file_and_keeps_their_own_settings(reproduce_paper):
    ours = parsed(reproduce_paper, ["--experiment", str(ABLATION), "--methods", "ours", "--seeds", "4"])
    assert ours["methods"] == ["ours"] and ours["seeds"] == [4] and ours["frames"] == 1e6
    assert ours["method_hyperparams"]["ours"]["gradient_share_interval"] == 100
    ablation = parsed(reproduce_paper, ["--experiment", str(ABLATION), "--methods", "ours_no_att", "--seeds", "1"])
    assert ablation["method_hyperparams"] == {}  # Ours' settings are Ours' only
    reported = parsed(reproduce_paper, ["--experiment", str(ABLATION), "--report-only",
                                        "--log-root", "docs/results/runs/fidelity"])
    assert reported["report_only"] and reported["log_root"] == Path("docs/results/runs/fidelity")
    assert reported["methods"] == ["ours", "ours_no_att", "ours_no_att_dyn"] and reported["seeds"] == [1, 2, 3, 4, 5]
    recipe = parsed(reproduce_paper, ["--experiment", str(ROOT / "experiments" / "table3-recipe.yml"),
                                      "--methods", "paac", "--seeds", "1", "--threads", "2"])
    assert recipe["seeds"] == [1] and recipe["method_seeds"] == {} and recipe["threads"] == 2


@pytest.mark.parametrize("options, message", [
    (["--frames", "5e6"], "--frames describes the experiment: set its key frames in the --experiment file"),
    (["--checkpoint-eval=200", "1"], "--checkpoint-eval describes the experiment: set its key checkpoint_eval"),
    (["--methods", "paac"], "--methods paac: not among the methods of"),
    (["--methods", "ours", "--seeds", "6"], "--seeds 6: ours's seeds in"),
    ([], None),
])
def test_the_command_line_refuses_what_the_file_must_say(reproduce_paper, capsys, options, message):
    arguments = ["--experiment", str(ABLATION), *options]
    if message is None:
        assert parsed(reproduce_paper, arguments)["section"] == "fidelity-ablation"
        with pytest.raises(SystemExit):  # an experiment file is required
            parsed(reproduce_paper, options)
        assert "the following arguments are required: --experiment" in capsys.readouterr().err
        return
    with pytest.raises(SystemExit) as stopped:
        parsed(reproduce_paper, arguments)
    assert stopped.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize("text, message", [
    ("- 1\n- 2\n", "bad.yml: an experiment is a YAML mapping of its keys, got list"),
    ("frame: 1000\n", "bad.yml: 'frame' is no key of an experiment; the keys are ["),
    ("experiment: other.yml\n", "'experiment' is no key of an experiment"),
    ("distinct_goals: 'yes'\n", "distinct_goals takes true or false, got 'yes'"),
    ("checkpoint_eval: [200]\n", "checkpoint_eval takes a list of 2 values (EPISODES, TAU), got [200]"),
    ("hyperparams: [ent_coef, 0.01]\n", "hyperparams takes a mapping of KEY: VALUE pairs"),
    ("method_hyperparams: {ours: [1]}\n", "method_hyperparams takes a mapping of KEY: VALUE pairs for ours"),
    ("frames: [1, 2]\n", "frames takes one value, got [1, 2]"),
    ("seeds: [one]\n", "bad.yml: key seeds: invalid int value: 'one'"),
    ("envs: [VisNav-Reel-v0]\n", "key envs: invalid choice: 'VisNav-Reel-v0'"),
    ("frames: 1000\nframes: 2000\n", "['frames'] given twice in one mapping"),
    ("envs: [1\n", "cannot be read as YAML"),
])
def test_a_bad_experiment_file_is_refused_by_name(reproduce_paper, tmp_path, capsys, text, message):
    path = tmp_path / "bad.yml"
    path.write_text(text)
    with pytest.raises(SystemExit) as stopped:
        parsed(reproduce_paper, ["--experiment", str(path)])
    assert stopped.value.code == 2 and message in capsys.readouterr().err


def test_a_report_that_finds_none_of_a_blocks_runs_leaves_the_block_as_it_is(reproduce_paper, tmp_path, monkeypatch,
                                                                               capsys):
    """A mistyped --log-root would otherwise replace the block's tables by "No finished runs yet."."""
    log = tmp_path / "LOG.md"
    block = "<!-- reproduce_paper.py fidelity-ablation: begin -->\n### VisNav-Real-v0\n\nRuns: Ours seeds [1]\n" \
            "<!-- reproduce_paper.py fidelity-ablation: end -->\n"
    log.write_text(block)
    monkeypatch.setattr("sys.argv", ["reproduce_paper.py", "--experiment", str(ABLATION),
                                     "--log-root", str(tmp_path / "empty"), "--report-only", "--results", str(log)])
    with pytest.raises(SystemExit):
        reproduce_paper.main()
    assert "--report-only found none of the runs of block 'fidelity-ablation'" in capsys.readouterr().err
    assert log.read_text() == block
    log.write_text("")  # a block not written yet: "No finished runs yet." is what there is to say
    reproduce_paper.main()
    assert "No finished runs yet." in log.read_text()


def test_a_report_reads_the_experiments_archived_runs_and_their_cached_evaluations(tmp_path):
    """The notebooks' report mode: the runs an experiment's settings label, from its records, no training."""
    report = experiments.Report(ABLATION, ROOT / "docs" / "results" / "runs" / "fidelity")
    assert report.seeds == (1, 2, 3, 4, 5) and report.window == 500 and report.late_frames == 100_000
    ours = report.train_or_load("ours", "VisNav-Real-v0")
    assert [run.seed for run in ours] == [1, 2, 3, 4, 5] and all(run.finished and run.frames == 1e6 for run in ours)
    assert all("reductionmean" in run.label for run in ours)  # the means, not the sums' runs beside them
    evaluations = report.evaluate(ours)
    assert [len(metrics.episodes) for metrics in evaluations] == [1000] * 5
    assert sum(metrics.summary()["SR"] for metrics in evaluations) / 5 == pytest.approx(0.344, abs=5e-4)  # LOG 73
    references = report.references("VisNav-Real-v0")
    assert references["Shortest path"].summary()["SR"] == 1.0 and len(references["Random"].episodes) == 1000
    with pytest.raises(ValueError, match=r"trains \['ours', 'ours_no_att', 'ours_no_att_dyn'\] on "
                                         r"\['VisNav-Real-v0'\], each from scratch or as its fine_tune key says, not paac on VisNav-Real-v0"):
        report.train_or_load("paac", "VisNav-Real-v0")
    with pytest.raises(ValueError, match="not ours-finetuned on VisNav-Real-v0 as ours from the given pretrained runs"):
        report.train_or_load("ours-finetuned", "VisNav-Real-v0", method="ours", pretrained=ours)
    with pytest.raises(ValueError, match="holds no finished VisNav-Real-v0 run of 1,000,000 frames with seed 1, 2, 3"):
        experiments.Report(ABLATION, tmp_path).train_or_load("ours", "VisNav-Real-v0")
    (tmp_path / "bad.yml").write_text("frame: 1000\n")
    with pytest.raises(ValueError, match="bad.yml is no experiment file"):
        experiments.Report(tmp_path / "bad.yml", tmp_path)
