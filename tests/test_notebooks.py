"""Every notebook in notebooks/ runs end to end, and is committed executed, with its
outputs (``notebooks/execute.py`` runs them in place).

The kernel is the Python running the tests (the project's virtual environment):
a ``python3`` kernelspec pointing at ``sys.executable`` is written to a temporary
directory that is put first on ``JUPYTER_PATH``, so neither a user-level nor a
system kernelspec of another Python can be picked up.  Each notebook runs in a
temporary working directory with ``MPLBACKEND=Agg`` and ``FRISBEE_NOTEBOOK_QUICK=1``,
which gives the notebooks small budgets (the throws of a sweep, the starts and steps
of a design) and skips their checks of numbers that only the full budgets give
(cheaper checks stand in).  Most of a run is tracing and compiling the solves, which
no budget shortens.
"""

import importlib.util
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
_spec = importlib.util.spec_from_file_location(
    "notebooks_execute", Path(__file__).parent.parent / "notebooks" / "execute.py"
)
EXECUTE = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(EXECUTE)
CELL_TIMEOUT_S = 300  # one cell may compile and run a few simulations on a slow CI machine
KERNEL_NAME = "python3"


@pytest.fixture(scope="module")
def kernel_dir(tmp_path_factory):
    """A JUPYTER_PATH directory whose python3 kernel runs this interpreter."""
    return EXECUTE.kernel_path(tmp_path_factory.mktemp("jupyter"))


def test_notebooks_found():
    assert NOTEBOOKS, "no notebooks found in notebooks/"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_committed_executed(path):
    """Committed with its outputs, so a reader sees the figures without running it:
    every code cell executed in order, no error, the figures there, and the stamp of
    ``notebooks/execute.py`` made for the code the notebook now holds."""
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata.kernelspec.name == KERNEL_NAME
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    counts = [cell.execution_count for cell in code]
    assert counts == list(range(1, len(code) + 1)), (
        f"{path.name} is not executed top to bottom: run notebooks/execute.py {path.name}"
    )
    outputs = [out for cell in code for out in cell.outputs]
    assert not [out for out in outputs if out.output_type == "error"]
    shows = sum("show(" in cell.source for cell in code)
    images = sum("image/png" in out.get("data", {}) for out in outputs)
    assert images >= shows, f"{path.name}: {shows} cells show a figure, {images} images stored"
    stamp = nb.metadata.get("frisbee_jax", {}).get("code_sha256")
    assert stamp == EXECUTE.code_sha256(nb), (
        f"{path.name} was edited after it was executed: run notebooks/execute.py {path.name}"
    )


@pytest.mark.slow  # 25-110 s each from an empty compile cache, 15-60 s warm (-m "not slow" skips)
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path, kernel_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", str(kernel_dir))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv(EXECUTE.QUICK_VARIABLE, "1")  # small budgets (the kernel inherits it)
    monkeypatch.chdir(tmp_path)
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        kernel_name=KERNEL_NAME,
        timeout=CELL_TIMEOUT_S,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    executable = client.create_kernel_manager().kernel_spec.argv[0]  # execute() reuses it
    assert executable == sys.executable, f"the kernel would run {executable}"
    client.execute()  # raises CellExecutionError, with the traceback, if a cell fails
    errors = [
        out for cell in nb.cells for out in cell.get("outputs", []) if out.output_type == "error"
    ]
    assert not errors
