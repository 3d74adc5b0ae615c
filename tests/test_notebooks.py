"""Execute the tutorial notebooks from a clean kernel (nbclient).

Each notebook runs in a fresh kernel of *this* interpreter (a kernelspec written to a temporary
folder with ``ipykernel``, so a ``python3`` kernel installed elsewhere cannot be picked up), with
``cwd = notebooks/``, a 120 s timeout per cell, a throw-away ``IPYTHONDIR`` (no user startup
files) and ``TMPDIR`` pointed at pytest's temporary folder (the notebooks write there). Every cell
must run without error; the notebooks ``assert`` their own key results in their last cell, and
the checks below read a few printed outputs back.

The notebooks are stored without outputs (small diffs); ``test_notebooks_are_stored_clean``
enforces it. To clear them after running one in Jupyter::

    .venv/bin/jupyter nbconvert --clear-output --inplace notebooks/*.ipynb
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path
from typing import Any

import nbformat
import pytest
from ipykernel.kernelspec import write_kernel_spec
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient

NOTEBOOKS_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = ["01_paper_reproduction.ipynb", "02_your_own_arm.ipynb"]
CELL_TIMEOUT = 120  # [s] per cell
NOTEBOOK_BUDGET = 120.0  # [s] per notebook; both take ~15 s, the target is < 1 min


def _execute(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Any, float]:
    """Run a notebook in a fresh kernel of sys.executable; return it executed and the time."""
    kernels = tmp_path / "kernels"
    write_kernel_spec(path=str(kernels / "python3"))  # argv[0] = sys.executable
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    manager = KernelManager(
        kernel_name="python3", kernel_spec_manager=KernelSpecManager(kernel_dirs=[str(kernels)])
    )
    nb = nbformat.read(NOTEBOOKS_DIR / name, as_version=4)
    client = NotebookClient(
        nb,
        km=manager,
        kernel_name="python3",
        timeout=CELL_TIMEOUT,
        resources={"metadata": {"path": str(NOTEBOOKS_DIR)}},  # the kernel's cwd
    )
    start = time.perf_counter()
    try:
        client.execute()  # raises CellExecutionError (with the cell and traceback) on an error
    finally:  # nbclient leaves a kernel it did not create running: stop it here
        if client.kc is not None:
            client.kc.stop_channels()
        if manager.has_kernel:
            manager.shutdown_kernel(now=True)
    return nb, time.perf_counter() - start


def _text(cell: Any) -> str:
    """All stdout of a code cell."""
    return "".join(
        o.get("text", "") for o in cell.get("outputs", []) if o.get("output_type") == "stream"
    )


def _images(nb: Any) -> int:
    return sum(
        1
        for cell in nb.cells
        for o in cell.get("outputs", [])
        if "image/png" in o.get("data", {})
    )


def _check_common(nb: Any, elapsed: float) -> list[Any]:
    code = [c for c in nb.cells if c.cell_type == "code"]
    for i, cell in enumerate(code):
        errors = [o for o in cell.outputs if o.output_type == "error"]
        assert not errors, f"code cell {i} raised {errors[0].ename}: {errors[0].evalue}"
        assert cell.execution_count is not None, f"code cell {i} did not run"
    # the kernel is this interpreter (the venv's), not whatever "python3" resolves to elsewhere
    first = _text(code[0])
    assert f"python: {sys.executable}\n" in first, first
    assert "all checks passed" in _text(code[-1])
    assert elapsed < NOTEBOOK_BUDGET, f"took {elapsed:.1f} s (budget {NOTEBOOK_BUDGET} s)"
    return code


def test_paper_reproduction_notebook(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    nb, elapsed = _execute("01_paper_reproduction.ipynb", tmp_path, monkeypatch)
    code = _check_common(nb, elapsed)
    print(f"01_paper_reproduction.ipynb: {elapsed:.1f} s")
    text = "".join(_text(c) for c in code)
    assert "max |difference|:" in text  # R(q) against the closed form
    assert re.search(r"eigenvalues of Phi: \[-0\.5\s+1\.\s*\]", text)  # -e and 1
    match = re.search(r"repetitive: max \|dq\| after 15 s = ([0-9.]+) rad; PD: ([0-9.]+) rad", text)
    assert match, "final comparison line missing"
    assert float(match.group(1)) < 0.01 < float(match.group(2))
    assert "cycles outside (19): 0" in text
    assert _images(nb) >= 6  # reference, Fig. 5, errors, Fig. 6, cycles, PD comparison


def test_your_own_arm_notebook(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    nb, elapsed = _execute("02_your_own_arm.ipynb", tmp_path, monkeypatch)
    code = _check_common(nb, elapsed)
    print(f"02_your_own_arm.ipynb: {elapsed:.1f} s")
    text = "".join(_text(c) for c in code)
    assert "ReferenceDesignError: impact point [0.45, 0.0, 0.2] m is not on the surface" in text
    assert "SimulationError: simulation failed at t =" in text
    match = re.search(r"scene\.html: ([0-9.]+) MB, external links: 0", text)
    assert match, "scene.html line missing"
    assert float(match.group(1)) > 0.1
    assert str(tmp_path) in text  # it wrote to the temporary folder, not into the tree
    assert _images(nb) >= 4  # the surface, joints, tip path, per-cycle comparison


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebooks_are_stored_clean(name: str) -> None:
    nb = nbformat.read(NOTEBOOKS_DIR / name, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert not cell.outputs, f"{name}: cell {i} has stored outputs (clear them)"
            assert cell.execution_count is None, f"{name}: cell {i} has an execution count"
