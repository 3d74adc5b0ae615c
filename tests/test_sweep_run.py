"""Sweeps run on an embedded Dask LocalCluster: point directories, batched = alone,
resume, failures recorded with their exit class, the summary files and the CLI."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from impactpb.cli import main
from impactpb.errors import InputError
from impactpb.outputs import load_run
from impactpb.sweep import CliAxes, EngineOptions, load_sweep, read_summary, run_sweep

AXES = CliAxes(grid=["controller.beta=0.5,2"], scale=["initial.dq+initial.ddq=0.25,0.5,0.75,1"],
               overrides=["sim.duration=2"])
OPTIONS = EngineOptions(workers=2, dashboard=False)


def comparable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows without what depends on timing and grouping."""
    return [{k: v for k, v in r.items() if k not in ("wall_time", "batch_size")} for r in rows]


@pytest.fixture(scope="module")
def batched(tmp_path_factory: pytest.TempPathFactory) -> Any:
    out = tmp_path_factory.mktemp("sweep") / "batched"
    result = run_sweep(load_sweep("paper_2link", AXES), out, OPTIONS, min_batch=2, quiet=True)
    return out, result


def test_every_point_writes_a_whole_run_directory(batched: Any) -> None:
    out, result = batched
    assert (result.total, result.ran, result.skipped, result.failed) == (8, 8, 0, 0)
    assert all(r["impacts"] >= 1 for r in result.rows)
    assert result.tasks == 2  # one batch of 4 initial states per beta
    assert {r["batch_size"] for r in result.rows} == {4}
    for row in result.rows:
        point = out / "points" / row["id"]
        assert {p.name for p in point.iterdir()} == {"config.yaml", "metrics.json",
                                                     "trajectory.npz", "point.json"}
        record = load_run(point)  # consistent: the metrics vouch for the files
        assert record.experiment.config.controller.beta == row["controller.beta"]
        assert record.metrics["impacts"] == row["impacts"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["points"] == 8 and manifest["versions"]["dask"]
    assert [a["name"] for a in manifest["axes"]] == ["controller.beta",
                                                     "scale:initial.dq+initial.ddq"]


def test_batched_points_equal_points_run_alone(batched: Any, tmp_path: Path) -> None:
    out, result = batched
    alone = run_sweep(load_sweep("paper_2link", AXES), tmp_path / "alone", OPTIONS,
                      batch=False, quiet=True)
    assert alone.tasks == 8 and {r["batch_size"] for r in alone.rows} == {1}
    assert comparable(alone.rows) == comparable(result.rows)
    # the larger the initial error, the larger the error after one second (beta = 0.5)
    errors = [r["max_abs_dq_per_second"][0] for r in result.rows[:4]]
    assert errors == sorted(errors) and errors[0] < errors[-1]


def test_rerun_resumes_and_refuses_another_sweep(batched: Any) -> None:
    out, result = batched
    # a worker SIGKILLed between its commit and its release leaves the point's lock
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = out / "points" / "p00001.lock"
    stale.write_text(f"{dead.pid}\n")
    again = run_sweep(load_sweep("paper_2link", AXES), out, OPTIONS, quiet=True)
    assert (again.skipped, again.ran, again.tasks) == (8, 0, 0)
    assert not stale.exists()
    assert again.rows == result.rows
    other = CliAxes(grid=["controller.beta=0.5,3"], overrides=["sim.duration=2"])
    with pytest.raises(InputError, match="another sweep"):
        run_sweep(load_sweep("paper_2link", other), out, OPTIONS, quiet=True)


def test_summary_files(batched: Any) -> None:
    out, result = batched
    rows = read_summary(out)
    assert comparable(rows) == comparable(result.rows)
    with open(out / "summary.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [r["id"] for r in table] == [r["id"] for r in rows]
    assert json.loads(table[0]["max_abs_dq_per_second"]) == rows[0]["max_abs_dq_per_second"]
    for r in rows:
        assert r["status"] == "ok" and r["exit_class"] == "ok" and r["v2_ratio"] > 0
        assert r["converged"] == (r["max_abs_dq_last_second"] <= 0.05
                                  and r["cycles_outside_19"] == 0)


def test_an_arm_with_derived_gains_sweeps(tmp_path: Path) -> None:
    """``gains: auto`` leaves the config's gains empty: V2 takes the built controller's."""
    axes = CliAxes(scale=["initial.dq=0.5,1"], overrides=["sim.duration=1.5"])
    zoo_ur5 = Path(__file__).resolve().parents[1] / "configs" / "zoo" / "ur5.yaml"
    result = run_sweep(load_sweep(zoo_ur5, axes), tmp_path / "s", OPTIONS, quiet=True)
    assert (result.total, result.failed) == (2, 0)
    for row in result.rows:
        assert row["status"] == "ok" and row["impacts"] >= 1
        assert 0.0 < row["v2_ratio"] < 1.0


def test_failing_points_are_recorded_not_dropped(tmp_path: Path) -> None:
    axes = CliAxes(grid=["impact.restitution=0.5,1.5", "sim.max_speed=1000,0.5"],
                   overrides=["sim.duration=0.5"])
    result = run_sweep(load_sweep("paper_2link", axes), tmp_path / "s", OPTIONS, quiet=True)
    by = {(r["impact.restitution"], r["sim.max_speed"]): r for r in result.rows}
    assert len(by) == 4 and result.failed == 3
    assert by[0.5, 1000]["status"] == "ok"
    bad = by[1.5, 1000]
    assert (bad["status"], bad["exit_class"]) == ("error", "bad_input")
    assert "impact.restitution" in bad["cause"]
    diverged = by[0.5, 0.5]
    assert (diverged["status"], diverged["exit_class"]) == ("diverged", "simulation")
    assert (tmp_path / "s" / "points" / diverged["id"] / "trajectory.npz").is_file()


def test_cli_sweep_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    code = main(["sweep", "paper_2link", "--out", str(out), "--set", "sim.duration=1",
                 "--grid", "controller.beta=0.5,2", "--scale", "initial.dq=0.5,1",
                 "--workers", "1", "--no-trajectories", "--quiet", "--report"])
    assert code == 0
    assert not list((out / "points").glob("*/trajectory.npz"))
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert figures == ["curves_controller.beta.png",
                       "map_controller.beta__scale_initial.dq.png"]
    assert main(["sweep-report", str(out), "--x", "nope"]) == 2
    assert "not a numeric axis" in capsys.readouterr().err
    assert main(["sweep", "paper_2link", "--out", str(tmp_path / "x"),
                 "--grid", "controller.gamma=1,2"]) == 2
    assert "controller.gamma" in capsys.readouterr().err
