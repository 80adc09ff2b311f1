"""Experiments as files (experiments/*.yml): reproduce_paper.py --experiment reads the same options
as its flags, the command line picks runs of them, and a bad file is refused by name."""

from __future__ import annotations

import importlib.util
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def reproduce_paper():
    spec = importlib.util.spec_from_file_location("reproduce_paper", ROOT / "benchmarks" / "reproduce_paper.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def parsed(reproduce_paper, arguments: list[str]):
    return vars(reproduce_paper.parse_arguments(reproduce_paper.argument_parser(), arguments))


ABLATION_FLAGS = """--log-root runs/fidelity --envs VisNav-Real-v0 --methods ours ours_no_att ours_no_att_dyn
    --seeds 1 2 3 4 5 --frames 1000000 --curriculum 0.1 1000000 --wrong-terminate-reward 0 --distinct-goals
    --no-augmentation --late-frames 100000 --success-thresholds 0.8 0.5 0.3 --threshold-window 500
    --checkpoint-frames 100000 --checkpoint-eval 200 0.1 --method-hyperparams ours
    "aux_options:{'attention_reconstruction': {'reduction': 'mean'}}" gradient_share_interval:100
    --section fidelity-ablation --threads 1"""
"""What docs/LOG.md section 73's runs were trained with (runs/logs' lanes), as flags."""

RECIPE_FLAGS = """--recipe --log-root runs/recipe --envs VisNav-Real-v0 --methods paac unreal a2c_vn ours --seeds 1 2
    --method-seeds paac 1 --method-seeds unreal 1 --frames 5e6 --checkpoint-frames 250000
    --checkpoint-eval 200 1 --threads 1 --section recipe-5m"""


@pytest.mark.parametrize("name, flags", [("log/71-fidelity-ablation", ABLATION_FLAGS), ("table3-recipe", RECIPE_FLAGS)])
def test_an_experiment_file_reads_as_its_flags(reproduce_paper, name, flags):
    path = ROOT / "experiments" / f"{name}.yml"
    from_file = parsed(reproduce_paper, ["--experiment", str(path)])
    from_flags = parsed(reproduce_paper, shlex.split(flags))
    assert {key: value for key, value in from_file.items() if key != "experiment"} == \
        {key: value for key, value in from_flags.items() if key != "experiment"}


def test_the_command_line_picks_runs_of_the_file_and_keeps_their_own_settings(reproduce_paper, monkeypatch, capsys):
    path = str(ROOT / "experiments" / "log" / "71-fidelity-ablation.yml")
    ours = parsed(reproduce_paper, ["--experiment", path, "--methods", "ours", "--seeds", "4"])
    assert ours["methods"] == ["ours"] and ours["seeds"] == [4] and ours["frames"] == 1e6
    assert ours["method_hyperparams"]["ours"]["gradient_share_interval"] == 100
    ablation = parsed(reproduce_paper, ["--experiment", path, "--methods", "ours_no_att", "--seeds", "1"])
    assert ablation["method_hyperparams"] == {}  # Ours' settings are Ours' only
    # One given on the command line for a method it leaves out stays an error, as without a file.
    monkeypatch.setattr("sys.argv", ["reproduce_paper.py", "--experiment", path, "--methods", "ours_no_att",
                                     "--method-seeds", "paac", "1"])
    with pytest.raises(SystemExit):
        reproduce_paper.main()
    assert "--method-seeds for ['paac'], which are not among --methods ['ours_no_att']" in capsys.readouterr().err
    reported = parsed(reproduce_paper, ["--experiment", path, "--report-only", "--log-root", "docs/results/runs/fidelity"])
    assert reported["report_only"] and reported["log_root"] == Path("docs/results/runs/fidelity")


@pytest.mark.parametrize("text, message", [
    ("- 1\n- 2\n", "an experiment is a YAML mapping of options, got list"),
    ("frame: 1000\n", "'frame' is no option; the keys are ["),
    ("experiment: other.yml\n", "'experiment' is no option"),
    ("distinct_goals: 'yes'\n", "distinct_goals takes true or false, got 'yes'"),
    ("checkpoint_eval: [200]\n", "checkpoint_eval takes a list of 2 values (EPISODES, TAU), got [200]"),
    ("hyperparams: [ent_coef, 0.01]\n", "hyperparams takes a mapping of KEY: VALUE pairs"),
    ("method_hyperparams: {ours: [1]}\n", "method_hyperparams takes a mapping of KEY: VALUE pairs for ours"),
    ("frames: [1, 2]\n", "frames takes one value, got [1, 2]"),
    ("seeds: [one]\n", "argument --seeds: invalid int value: 'one'"),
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
    monkeypatch.setattr("sys.argv", ["reproduce_paper.py", "--experiment",
                                     str(ROOT / "experiments" / "log" / "71-fidelity-ablation.yml"),
                                     "--log-root", str(tmp_path / "empty"), "--report-only", "--results", str(log)])
    with pytest.raises(SystemExit):
        reproduce_paper.main()
    assert "--report-only found none of the runs of block 'fidelity-ablation'" in capsys.readouterr().err
    assert log.read_text() == block
    log.write_text("")  # a block not written yet: "No finished runs yet." is what there is to say
    reproduce_paper.main()
    assert "No finished runs yet." in log.read_text()
