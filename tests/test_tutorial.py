"""docs/tutorial.ipynb: executed from its first cell to its last, its cells' assertions holding, its saved
outputs those of a fresh run.

After changing the notebook, save it with fresh outputs: ``.venv/bin/python tests/test_tutorial.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"
CELL_TIMEOUT = 300  # [s]
NOTEBOOK_BUDGET = 240  # [s]: it runs in 30-60 s on two busy cores, more beside the rest of the suite


def execute(notebook: nbformat.NotebookNode) -> float:
    """Run every cell of ``notebook`` in a fresh kernel, outputs in place; the wall-clock time [s]."""
    start = time.perf_counter()
    NotebookClient(notebook, timeout=CELL_TIMEOUT, kernel_name="python3", record_timing=False,
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    return time.perf_counter() - start


def texts(notebook: nbformat.NotebookNode) -> list[str]:
    """The printed text of each code cell."""
    return ["".join(o.text for o in cell.outputs if o.output_type == "stream" and o.name == "stdout")
            for cell in notebook.cells if cell.cell_type == "code"]


def test_the_saved_notebook_has_every_output_and_stays_small():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert [cell.execution_count for cell in code] == list(range(1, len(code) + 1))
    assert all(cell.outputs for cell in code)
    assert not [o for cell in code for o in cell.outputs if o.output_type == "error"]
    images = [kind for cell in code for o in cell.outputs for kind in o.get("data", {}) if kind.startswith("image/")]
    assert images.count("image/png") == 3 and images.count("image/gif") == 1
    assert NOTEBOOK.stat().st_size < 1_000_000


def test_the_tutorial_runs_and_its_assertions_hold(tmp_path, monkeypatch, record_property):
    from fmus import DEFAULT_OUT, is_stale

    assert not is_stale(DEFAULT_OUT), f"the tutorial runs the FMUs in {DEFAULT_OUT}: make fmus"
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the notebook's files
    saved = nbformat.read(NOTEBOOK, as_version=4)
    fresh = nbformat.read(NOTEBOOK, as_version=4)
    seconds = execute(fresh)  # a failing assertion in a cell raises CellExecutionError here
    record_property("seconds", round(seconds, 1))
    assert texts(fresh) == texts(saved), "docs/tutorial.ipynb's saved outputs are stale: python tests/test_tutorial.py"
    assert list(tmp_path.glob("acrobike-tutorial-*/swingup.gif"))
    assert seconds < NOTEBOOK_BUDGET


if __name__ == "__main__":
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    seconds = execute(notebook)
    nbformat.write(notebook, NOTEBOOK)
    print(f"{NOTEBOOK}: executed in {seconds:.1f} s, saved with its outputs")
