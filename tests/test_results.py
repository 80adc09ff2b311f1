"""benchmarks/regenerate_results.py: every generated block of docs/LOG.md has its commands, and
the archived ones regenerate from their records as committed."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "docs" / "LOG.md"
"""The lab log: every section in the order its runs were made, with their generated blocks."""
SCRIPT = ROOT / "benchmarks" / "regenerate_results.py"


@pytest.fixture(scope="module")
def regenerate_results():
    spec = importlib.util.spec_from_file_location("regenerate_results", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def blocks(text: str) -> dict[str, str]:
    """The generated blocks of a results file, by section, in the file's order."""
    return dict(re.findall(r"<!-- reproduce_paper\.py (\S+): begin -->\n(.*?)<!-- reproduce_paper\.py \1: end -->",
                           text, flags=re.DOTALL))


def test_every_generated_block_has_its_commands(regenerate_results):
    names = [section.name for section in regenerate_results.SECTIONS]  # in training order, not the file's
    assert len(set(names)) == len(names) and set(names) == set(blocks(LOG.read_text()))


def test_from_scratch_a_section_trains_its_groups_then_reports_them_all(regenerate_results):
    fix2 = next(section for section in regenerate_results.SECTIONS if section.name == "housegate1m-fix2")
    *trainings, report = fix2.commands(from_records=False)
    trained = [(command[command.index("--methods") + 1:command.index("--seeds")],
                command[command.index("--seeds") + 1:command.index("--seeds") + 2]) for command in trainings]
    assert trained == [(["ours", "paac"], ["2"]), (["paac"], ["1"]), (["ours_no_att"], ["2"])]
    assert all("--report-only" not in command for command in trainings) and report[-1] == "--report-only"
    assert report == ["--experiment", "experiments/log/13-housegate1m-fix2.yml", "--report-only"]  # its log root
    whole = next(section for section in regenerate_results.SECTIONS if section.name == "housegate1m")
    assert whole.commands(from_records=False) == [["--experiment", "experiments/log/11-housegate1m.yml"]]  # trains all
    reread = next(section for section in regenerate_results.SECTIONS if section.rereads)  # another section's runs
    (command,) = reread.commands(from_records=False)
    assert command[2:] == ["--log-root", "runs/real-tau01", "--report-only"]


def test_every_blocks_experiment_file_reads_as_the_runners_options(regenerate_results, monkeypatch):
    """A key that is no option, or a value of the wrong shape, fails here in a second, not after hours
    of training (a from-scratch regeneration runs the files in order)."""
    monkeypatch.chdir(ROOT)  # the sections name their files relative to the repository, as their commands run
    spec = importlib.util.spec_from_file_location("reproduce_paper", ROOT / "benchmarks" / "reproduce_paper.py")
    reproduce_paper = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reproduce_paper)
    parser = reproduce_paper.argument_parser()
    for section in regenerate_results.SECTIONS:
        for command in section.commands(from_records=False) + (section.commands(True) if section.records else []):
            args = reproduce_paper.parse_arguments(parser, command)
            assert args.section == section.name and set(args.methods) >= set(args.method_hyperparams), section.name


def test_the_archived_sections_regenerate_from_their_records_as_committed(regenerate_results, tmp_path):
    results = tmp_path / "LOG.md"
    shutil.copyfile(LOG, results)
    done = subprocess.run([sys.executable, str(SCRIPT), "--from-records", "--results", str(results)],
                          capture_output=True, text=True, check=True)
    assert "no records of paper, curriculum, wrong0, gate, house, house05 (their runs are gone)" in done.stdout
    assert results.read_text() == LOG.read_text()
    archived = [section.name for section in regenerate_results.SECTIONS if section.records]
    linked = {name for section, block in blocks(LOG.read_text()).items() if section in archived
              for name in re.findall(r"\]\(results/(\S+\.png)\)", block)}
    assert linked and {figure.name for figure in (tmp_path / "results").iterdir()} == linked
    for name in linked:
        assert (tmp_path / "results" / name).read_bytes() == (LOG.parent / "results" / name).read_bytes(), name


def test_an_archived_block_draws_an_ablations_figure_only_beside_an_ablation(regenerate_results):
    """Ours is in both figures' groups; alone (or with main methods only) it would make an
    "ablations" figure that repeats the main one."""
    archived = {section.name for section in regenerate_results.SECTIONS if section.records}
    checked = 0
    for section, block in blocks(LOG.read_text()).items():
        if section in archived:
            runs_line = next(line for line in block.splitlines() if line.startswith("Runs: "))
            assert ("ablations](" in block) == ("w/o" in runs_line), section
            checked += 1
    assert checked == len(archived)


def test_records_that_do_not_exist_are_named(tmp_path):
    done = subprocess.run([sys.executable, str(SCRIPT), "--from-records", "--sections", "house", "housegate",
                           "--results", str(tmp_path / "LOG.md")], capture_output=True, text=True)
    assert done.returncode == 2 and "no records of house: their runs are gone" in done.stderr


def test_the_archived_records_keep_their_tables_compressed():
    """Monitor files and cached evaluations are archived gzip-compressed (a fifth of their size): a
    plain CSV under docs/results/runs is a copy made by hand, or by a report that evaluated anew."""
    plain = sorted(str(path.relative_to(ROOT)) for path in (ROOT / "docs" / "results" / "runs").rglob("*.csv"))
    assert plain == []


RESULTS = ROOT / "docs" / "RESULTS.md"
"""The results by the paper's tables, written by hand from the log's sections."""


def test_the_results_page_stays_short_and_links_what_exists():
    text = RESULTS.read_text()
    assert len(text.splitlines()) <= 400
    assert "<!-- reproduce_paper.py" not in text  # generated blocks belong to the log
    figures = re.findall(r"!\[[^\]]*\]\((results/[^)\s]+\.png)\)", text)
    assert figures and all((RESULTS.parent / figure).is_file() for figure in figures)
    assert "](LOG.md)" in text
    last_section = max(int(number) for number in re.findall(r"^## (\d+)\. ", LOG.read_text(), flags=re.MULTILINE))
    cited = [int(number) for number in re.findall(r"\b(?:LOG )?sections? (\d+)", text)]
    assert cited and max(cited) <= last_section
