"""The region-of-convergence maps: heat map (log colour, boundary, failed cells) and
1-D curves, from summary rows; `impactpb sweep-report` on a sweep directory."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import LogNorm

from impactpb.cli import main
from impactpb.errors import InputError
from impactpb.sweep.report import write_report
from impactpb.sweep.summary import write_summary
from impactpb.viz.plots.sweep_maps import convergence_map, error_curves


def _grid() -> tuple[list[float], list[float], list[float | None], list[bool]]:
    """A 4 x 3 grid whose error grows with x*y; the cell (x=4, y=3) failed."""
    x, y, err, ok = [], [], [], []
    for xi in (1.0, 2.0, 3.0, 4.0):
        for yi in (1.0, 2.0, 3.0):
            e = None if (xi, yi) == (4.0, 3.0) else 1e-4 * 10 ** (xi * yi / 3)
            x.append(xi), y.append(yi), err.append(e), ok.append(e is not None and e < 1e-2)
    return x, y, err, ok


def test_convergence_map_log_colour_boundary_and_failures() -> None:
    x, y, err, ok = _grid()
    fig = convergence_map(x, y, err, ok, "beta", "scale")
    ax = fig.axes[0]
    mesh = ax.collections[0]
    assert isinstance(mesh.norm, LogNorm)
    values = np.asarray(mesh.get_array()).reshape(3, 4)
    assert values[0, 0] == pytest.approx(1e-4 * 10 ** (1 / 3))
    assert values[2, 3] == pytest.approx(max(e for e in err if e is not None))  # failed: top
    assert any(t.get_text() == "×" for t in ax.texts)
    assert len(ax.collections) >= 3  # mesh, boundary contour, converged markers
    converged_markers = ax.collections[-1].get_offsets()
    assert len(converged_markers) == sum(ok)


def test_convergence_map_takes_the_worst_case_over_other_axes() -> None:
    fig = convergence_map([1, 1, 2, 2], [1, 1, 1, 1], [1e-3, 1e-1, 1e-3, 1e-3],
                          [True, False, True, True], "a", "b")
    values = np.asarray(fig.axes[0].collections[0].get_array()).ravel()
    assert list(values) == pytest.approx([1e-1, 1e-3])
    with pytest.raises(InputError):
        convergence_map([], [], [], [], "a", "b")


def test_error_curves_one_line_per_series() -> None:
    x, y, err, _ = _grid()
    fig = error_curves(x, err, "beta", y, "scale", tolerance=1e-2)
    lines = fig.axes[0].get_lines()
    assert len(lines) == 4  # three series and the tolerance
    assert list(lines[0].get_xdata()) == [1.0, 2.0, 3.0, 4.0]
    assert list(lines[2].get_xdata()) == [1.0, 2.0, 3.0]  # the failed point is not drawn


def _sweep_dir(tmp_path: Path) -> Path:
    x, y, err, ok = _grid()
    rows = [{"index": i, "id": f"p{i:05d}", "beta": a, "scale": b, "tag": "t",
             "status": "ok" if e is not None else "error", "converged": c,
             "max_abs_dq_last_second": e} for i, (a, b, e, c) in enumerate(zip(x, y, err, ok))]
    write_summary(tmp_path, rows)
    axes = [{"name": n} for n in ("beta", "scale", "tag")]
    (tmp_path / "manifest.json").write_text(json.dumps({"axes": axes, "tolerance": 1e-2}))
    return tmp_path


def test_report_writes_the_maps(tmp_path: Path) -> None:
    out = _sweep_dir(tmp_path)
    written = write_report(out)
    assert [p.name for p in written] == ["map_beta__scale.png", "curves_beta.png"]
    assert all(p.stat().st_size > 10_000 for p in written)
    assert [p.name for p in write_report(out, "scale", "beta")][0] == "map_scale__beta.png"
    with pytest.raises(InputError, match="not a numeric axis"):
        write_report(out, "tag")
    assert main(["sweep-report", str(out), "--x", "scale"]) == 0
    assert main(["sweep-report", str(tmp_path / "nothing")]) == 2
