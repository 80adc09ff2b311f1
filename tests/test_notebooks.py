"""Every notebook in notebooks/ runs end to end in quick mode (nbclient) and prints its table; the
notebooks with archived runs are stored executed in report mode, their outputs current."""

from __future__ import annotations

import importlib.util
import re
from collections.abc import Iterator
from pathlib import Path

import ipykernel.kernelspec
import nbformat
import pytest
from nbclient import NotebookClient

from sb3_aux import experiments, runs

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL_NAME = "sb3-aux-test"
CELL_TIMEOUT_S = 300
"""Per cell; the slowest quick-mode cell (training every method) takes about a minute here."""

TABLE_ROWS = {
    "compare_methods": ["PAAC", "UNREAL", "A2C-VN", "Ours"],
    "ablations": ["Ours", "Ours w/o Att", "Ours w/o Att and Dyn"],
    "sim_to_real": ["Fine-tuned from houses", "From scratch"],
}
"""Rows each notebook's metrics table must have, beside the reference agents."""

RUNS = {
    "compare_methods": [(method, "VisNav-Real-v0") for method in ("paac", "unreal", "a2c_vn", "ours")],
    "ablations": [(method, "VisNav-Real-v0") for method in ("ours", "ours_no_att", "ours_no_att_dyn")],
    "sim_to_real": [("ours", "VisNav-House-v0"), ("ours-finetuned", "VisNav-Real-v0"), ("ours", "VisNav-Real-v0")],
}
"""(label, environment) of the runs each notebook trains or loads."""


LATE_TRAINING_NOTEBOOKS = ("compare_methods", "ablations")
"""Notebooks that also print :func:`sb3_aux.runs.late_training_table` and :func:`~sb3_aux.runs.late_training_outcomes`
(cells tagged ``late-training-table`` and ``late-training-outcomes``)."""


def printed_by(notebook: nbformat.NotebookNode, tag: str) -> str:
    """What the one code cell tagged ``tag`` printed."""
    (cell,) = [cell for cell in notebook.cells if tag in cell.metadata.get("tags", [])]
    return "".join(output.get("text", "") for output in cell.outputs)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """One working directory for all notebooks (so one reuses another's finished runs, as a
    user's logs/ would), quick mode on, and a kernel of this interpreter."""
    with pytest.MonkeyPatch.context() as patch:
        # The python3 kernelspec that ipykernel's wheel installs runs "python" from PATH, which
        # need not be this interpreter; this one runs sys.executable.
        kernels = tmp_path_factory.mktemp("jupyter")
        patch.setenv("JUPYTER_PATH", str(kernels / "share" / "jupyter"))
        ipykernel.kernelspec.install(kernel_name=KERNEL_NAME, prefix=str(kernels))
        patch.setenv(experiments.NOTEBOOK_MODE_VARIABLE, "quick")
        yield tmp_path_factory.mktemp("notebook_run")


@pytest.fixture(scope="module")
def execute_notebooks():
    """benchmarks/execute_notebooks.py as a module (benchmarks/ is a folder of scripts)."""
    spec = importlib.util.spec_from_file_location("execute_notebooks", NOTEBOOK_DIR.parent / "benchmarks" /
                                                  "execute_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


REPORTED = ("compare_methods", "ablations")
"""Notebooks whose report mode has archived runs to read (sim_to_real waits for Table 4's)."""


def test_notebooks_are_stored_valid_and_executed_where_they_have_runs_to_report(execute_notebooks):
    assert {path.stem for path in NOTEBOOKS} == set(TABLE_ROWS)
    for path in NOTEBOOKS:
        notebook = nbformat.read(path, as_version=4)
        nbformat.validate(notebook)
        assert notebook.nbformat == 4
        assert execute_notebooks.reports(notebook) == (path.stem in REPORTED), path.name
        code = [cell for cell in notebook.cells if cell.cell_type == "code"]
        if path.stem in REPORTED:  # every cell run once, in order, and each showed something
            assert [cell.execution_count for cell in code] == list(range(1, len(code) + 1)), path.name
            assert all(cell.outputs for cell in code), path.name
        else:
            assert all(not cell.outputs and cell.execution_count is None for cell in code), path.name


@pytest.mark.parametrize("name", REPORTED)
def test_a_reported_notebook_s_stored_outputs_are_what_its_records_give(name, execute_notebooks, tmp_path):
    """Re-executed in report mode (from the archived runs, no training), it prints what it stores:
    `python benchmarks/execute_notebooks.py` was run after the records or the notebook changed."""
    path = NOTEBOOK_DIR / f"{name}.ipynb"
    stored = nbformat.read(path, as_version=4)
    executed = execute_notebooks.execute_in_report_mode(path, tmp_path)
    assert execute_notebooks.text_outputs(executed) == execute_notebooks.text_outputs(stored)
    assert executed.metadata == stored.metadata
    printed = printed_by(executed, "metrics-table")
    names, rows = [*TABLE_ROWS[name], "Shortest path", "Random"], printed.splitlines()[1:]  # line 0: header
    assert len(rows) == len(names) and all(re.match(rf"{re.escape(n)} +\d", row) for n, row in zip(names, rows))
    assert rows[0].split()[-2:] == ["5", "1000"]  # the log's evaluations: five seeds of 1000 episodes
    images = [output for cell in executed.cells for output in cell.get("outputs", [])
              if "image/png" in output.get("data", {})]
    assert len(images) == 1  # the learning curves


def test_report_mode_refuses_a_notebook_without_records_and_an_unknown_mode(monkeypatch):
    monkeypatch.delenv(experiments.NOTEBOOK_MODE_VARIABLE, raising=False)  # report mode
    with pytest.raises(ValueError, match="this notebook has no archived runs to report yet: set SB3_AUX_NOTEBOOK=quick"):
        experiments.notebook_plan(None, None)
    monkeypatch.setenv(experiments.NOTEBOOK_MODE_VARIABLE, "quick")
    assert experiments.notebook_plan(None, None) is runs.QUICK_PLAN
    monkeypatch.setenv(experiments.NOTEBOOK_MODE_VARIABLE, "full")
    assert experiments.notebook_plan(None, None) is runs.FULL_PLAN
    assert runs.FULL_PLAN.frames is None and not runs.FULL_PLAN.hyperparams  # the paper's budgets and Table 1
    monkeypatch.setenv(experiments.NOTEBOOK_MODE_VARIABLE, "fast")
    with pytest.raises(ValueError, match="SB3_AUX_NOTEBOOK='fast': the notebooks' modes are report, quick and full"):
        experiments.notebook_plan(None, None)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.stem for path in NOTEBOOKS])
def test_notebook_runs_in_quick_mode(path: Path, workdir: Path):
    notebook = nbformat.read(path, as_version=4)
    # Raises CellExecutionError, with the cell and its traceback, when a cell fails.
    NotebookClient(
        notebook, timeout=CELL_TIMEOUT_S, kernel_name=KERNEL_NAME, resources={"metadata": {"path": str(workdir)}}
    ).execute()

    printed = printed_by(notebook, "metrics-table")
    names, rows = [*TABLE_ROWS[path.stem], "Shortest path", "Random"], printed.splitlines()[1:]  # line 0: header
    assert len(rows) == len(names), printed
    for name, row in zip(names, rows):
        assert re.match(rf"{re.escape(name)} +\d", row), printed  # the name, then its SR
    assert rows[-2].split()[2] == "1.000", printed  # the shortest-path agent always succeeds
    if path.stem in LATE_TRAINING_NOTEBOOKS:
        printed = printed_by(notebook, "late-training-table")
        rows = printed.splitlines()[2:]  # lines 0-1: title, header
        assert [row.split("  ")[0] for row in rows] == TABLE_ROWS[path.stem], printed
        printed = printed_by(notebook, "late-training-outcomes")
        rows = printed.splitlines()[2:]  # lines 0-1: title, header
        assert [row.split("  ")[0] for row in rows] == TABLE_ROWS[path.stem], printed
        for row in rows:  # success, two kinds of wrong terminate and the step limit: every episode once
            assert sum(map(float, row.split()[-5:-1])) == pytest.approx(1.0, abs=0.003), printed
    images = [output for cell in notebook.cells for output in cell.get("outputs", []) if "image/png" in output.get("data", {})]
    assert len(images) == 1  # the learning curves

    # What the notebook read is what sb3-aux train wrote, under the quick plan's log folder;
    # a run another notebook had finished was loaded, not trained again.
    made = runs.find_runs(workdir / runs.QUICK_PLAN.log_root)
    for label, env_id in RUNS[path.stem]:
        seeds = [run.seed for run in made if (run.label, run.env_id) == (label, env_id) and run.finished]
        assert seeds == list(runs.QUICK_PLAN.seeds), (label, env_id)
