"""Execute the notebooks in report mode and store them with their outputs, the archived runs'
curves and tables (what GitHub shows); ``tests/test_notebooks.py`` checks that re-executing them
gives the same text.

    python benchmarks/execute_notebooks.py                      # every notebook that has records to report
    python benchmarks/execute_notebooks.py notebooks/ablations.ipynb

Report mode (``sb3_aux.experiments.notebook_plan``) reads ``docs/results/runs/`` without
training, in seconds. A notebook whose report has no records (``notebook_plan(None, None)``) is
left as it is, without outputs.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import ipykernel.kernelspec
import nbformat
from nbclient import NotebookClient

from sb3_aux.common.files import atomic_write_text
from sb3_aux.experiments import NOTEBOOK_MODE_VARIABLE

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
KERNEL_NAME = "sb3-aux-report"
CELL_TIMEOUT_S = 600
UNREPORTED = "notebook_plan(None, None)"
"""The first code cell of a notebook that has no archived runs to report yet."""


def reports(notebook: nbformat.NotebookNode) -> bool:
    """Whether ``notebook`` has archived runs to read in report mode."""
    return not any(UNREPORTED in cell.source for cell in notebook.cells if cell.cell_type == "code")


def execute_in_report_mode(path: Path, kernels: Path) -> nbformat.NotebookNode:
    """``path`` executed by this interpreter's kernel in report mode, in its own folder (its paths
    to the records are relative to it); its metadata kept as stored and no timings recorded, so
    an execution of the same records stores the same file. ``kernels``: a folder for the kernelspec.

    :raises nbclient.exceptions.CellExecutionError: with the cell and its traceback, when a cell fails
    """
    notebook = nbformat.read(path, as_version=4)
    metadata = notebook.metadata.copy()
    # The python3 kernelspec that ipykernel's wheel installs runs "python" from PATH, which need not be
    # this interpreter; this one runs sys.executable.
    ipykernel.kernelspec.install(kernel_name=KERNEL_NAME, prefix=str(kernels))
    environment = {"JUPYTER_PATH": str(kernels / "share" / "jupyter"), NOTEBOOK_MODE_VARIABLE: "report"}
    saved = {name: os.environ.get(name) for name in environment}
    os.environ.update(environment)  # the kernel inherits them
    try:
        NotebookClient(notebook, timeout=CELL_TIMEOUT_S, kernel_name=KERNEL_NAME, record_timing=False,
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    notebook.metadata = metadata
    for cell in notebook.cells:  # warnings of this machine's packages (its paths), not the notebook's report
        if cell.cell_type == "code":
            cell.outputs = [output for output in cell.outputs if output.get("name") != "stderr"]
    return notebook


def text_outputs(notebook: nbformat.NotebookNode) -> list[list[str]]:
    """Each code cell's outputs as text (streams, results' plain text): what a re-execution of the
    same records must give again (a figure's PNG bytes depend on the matplotlib build)."""
    return [[output.get("text") or output.get("data", {}).get("text/plain", "") for output in cell.outputs]
            for cell in notebook.cells if cell.cell_type == "code"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("notebooks", nargs="*", type=Path, default=sorted(NOTEBOOK_DIR.glob("*.ipynb")))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as kernels:
        for path in args.notebooks:
            if not reports(nbformat.read(path, as_version=4)):
                print(f"{path}: no archived runs to report; left without outputs")
                continue
            executed = execute_in_report_mode(path.resolve(), Path(kernels))
            atomic_write_text(path, nbformat.writes(executed) + "\n")
            print(f"{path}: executed in report mode", file=sys.stderr)


if __name__ == "__main__":
    main()
