"""Executes the notebooks in place, so that they are committed with their outputs.

Usage (from the repository root)::

    .venv/bin/python notebooks/execute.py                 # every notebook
    .venv/bin/python notebooks/execute.py notebooks/03_throw_design.ipynb

Each notebook runs top to bottom in a fresh kernel of this Python (the project's
virtual environment), in a temporary working directory (files a notebook writes
do not land in the repository), with ``MPLBACKEND=Agg``, and at its full budgets:
``FRISBEE_NOTEBOOK_QUICK``, which gives the small budgets the test suite runs them
with, is removed from the environment.  The executed notebook replaces the file
atomically, stamped with the SHA-256 of its code cells
(``metadata["frisbee_jax"]["code_sha256"]``): ``tests/test_notebooks.py`` checks
that every committed notebook is executed, error-free and stamped for the code it
holds, so a cell edited without re-running the notebook fails the suite.
"""

import argparse
import hashlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parent
CELL_TIMEOUT_S = 600
KERNEL_NAME = "python3"
QUICK_VARIABLE = "FRISBEE_NOTEBOOK_QUICK"  # "1": small budgets (tests/test_notebooks.py)


def code_sha256(nb) -> str:
    """The SHA-256 of a notebook's code cells (their sources, in order)."""
    sources = [cell.source for cell in nb.cells if cell.cell_type == "code"]
    return hashlib.sha256(json.dumps(sources).encode()).hexdigest()


def kernel_path(root: Path) -> Path:
    """A JUPYTER_PATH directory whose ``python3`` kernel runs this interpreter."""
    spec = root / "kernels" / KERNEL_NAME
    spec.mkdir(parents=True, exist_ok=True)
    kernel = {
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3",
        "language": "python",
    }
    (spec / "kernel.json").write_text(json.dumps(kernel))
    return root


def execute(path: Path, timeout: int = CELL_TIMEOUT_S) -> float:
    """Runs ``path`` and writes it back with its outputs; returns the seconds taken."""
    nb = nbformat.read(path, as_version=4)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["JUPYTER_PATH"] = str(kernel_path(Path(tmp) / "jupyter"))
        os.environ["MPLBACKEND"] = "Agg"
        os.environ.pop(QUICK_VARIABLE, None)  # the committed outputs are the full budgets'
        work = Path(tmp) / "work"
        work.mkdir()
        start = time.perf_counter()
        NotebookClient(
            nb, kernel_name=KERNEL_NAME, timeout=timeout,
            resources={"metadata": {"path": str(work)}},
        ).execute()  # fmt: skip
        seconds = time.perf_counter() - start
    nb.metadata.kernelspec = {"name": KERNEL_NAME, "display_name": "Python 3",
                              "language": "python"}  # fmt: skip
    nb.metadata["frisbee_jax"] = {"code_sha256": code_sha256(nb)}
    nbformat.validate(nb)
    mode = path.stat().st_mode & 0o777
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            nbformat.write(nb, f)
        os.chmod(tmp_name, mode)  # mkstemp makes it 0600: keep the notebook's own mode
        os.replace(tmp_name, path)
    except BaseException:
        os.unlink(tmp_name)
        raise
    return seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path, help="notebooks (default: all)")
    args = parser.parse_args()
    paths = args.paths or sorted(NOTEBOOKS.glob("*.ipynb"))
    for path in paths:
        print(f"{path.name}: running ...", end=" ", flush=True)
        print(f"{execute(path):.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
