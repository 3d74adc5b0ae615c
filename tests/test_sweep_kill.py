"""Kill a 64-point sweep at a random moment, re-run it: every point exactly once, the
results of an uninterrupted sweep. SIGKILL of the driver, and separately of one worker."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from impactpb.sweep import CliAxes, expand, load_sweep, read_summary
from impactpb.sweep.grouping import Task
from impactpb.sweep.summary import summary_rows
from impactpb.sweep.worker import run_task

ROOT = Path(__file__).resolve().parents[1]
GRID = ["controller.beta=0.5,2"]
SCALE = ["initial.dq+initial.ddq=linspace(0.2,1,32)"]
SET = ["sim.duration=1"]
ARGS = ["paper_2link", "--set", SET[0], "--grid", GRID[0], "--scale", SCALE[0],
        "--workers", "2", "--quiet", "--no-trajectories"]


def comparable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k not in ("wall_time", "batch_size")} for r in rows]


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """The uninterrupted sweep: every point alone, run by the worker function in this
    process (the Dask path equals it: tests/test_sweep_run.py)."""
    spec = load_sweep("paper_2link", CliAxes(grid=GRID, scale=SCALE, overrides=SET))
    out = tmp_path_factory.mktemp("reference")
    records = [r for p in expand(spec)
               for r in run_task(spec.base, Task((p,), False), str(out), False)]
    rows = summary_rows(records, [a.name for a in spec.axes], spec.tolerance)
    assert len(rows) == 64 and all(r["status"] == "ok" for r in rows)
    return rows


def _start(out: Path, extra: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "impactpb", "sweep", *ARGS, "--out",
                             str(out), *extra], cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _done(out: Path) -> int:
    points = out / "points"
    return len([p for p in points.iterdir() if not p.name.startswith(".")]) \
        if points.is_dir() else 0


def _wait_for(out: Path, count: int, proc: subprocess.Popen[bytes], limit: float) -> None:
    end = time.monotonic() + limit
    while _done(out) < count:
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        assert time.monotonic() < end, f"{_done(out)} points after {limit} s"
        time.sleep(0.01)


def _cleanup(proc: subprocess.Popen[bytes]) -> None:
    """Kill what is left of the driver's own process group (its workers)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def _check_complete(out: Path, reference: list[dict[str, Any]]) -> None:
    names = sorted(p.name for p in (out / "points").iterdir() if not p.name.startswith("."))
    assert names == [f"p{i:05d}" for i in range(64)]  # every point, exactly once
    rows = read_summary(out)
    assert [r["index"] for r in rows] == list(range(64))
    assert comparable(rows) == comparable(reference)


def test_sigkill_of_the_driver_then_resume(tmp_path: Path, reference: Any) -> None:
    out = tmp_path / "s"
    moment = random.Random().randint(1, 48)
    proc = _start(out, ["--no-batch"])
    try:
        _wait_for(out, moment, proc, 60)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        _cleanup(proc)
    killed_at = _done(out)
    assert 0 < killed_at < 64 and not (out / "summary.parquet").exists(), killed_at
    again = subprocess.run([sys.executable, "-m", "impactpb", "sweep", *ARGS, "--out",
                            str(out), "--no-batch"], cwd=ROOT, capture_output=True, timeout=120)
    assert again.returncode == 0, again.stderr.decode()
    _check_complete(out, reference)
    for row in read_summary(out):
        assert row["status"] == "ok"


def test_sigkill_of_one_worker_is_survived(tmp_path: Path, reference: Any) -> None:
    import psutil

    out = tmp_path / "w"
    proc = _start(out, ["--min-batch", "8", "--max-batch", "8"])  # batched tasks
    try:
        _wait_for(out, 8 * random.Random().randint(1, 5), proc, 60)
        workers = [c for c in psutil.Process(proc.pid).children()
                   if "spawn_main" in " ".join(c.cmdline())]
        assert len(workers) == 2
        workers[0].send_signal(signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        _cleanup(proc)
    assert proc.returncode == 0, err.decode()
    _check_complete(out, reference)
    assert {r["batch_size"] for r in read_summary(out)} == {8}


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_sigterm_stops_cleanly_then_resume(tmp_path: Path, reference: Any) -> None:
    out = tmp_path / "t"
    proc = _start(out, ["--no-batch"])
    try:
        _wait_for(out, random.Random().randint(1, 40), proc, 60)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 143
        end = time.monotonic() + 20
        while _group_alive(proc.pid) and time.monotonic() < end:  # the workers shut down
            time.sleep(0.1)
        assert not _group_alive(proc.pid)
    finally:
        _cleanup(proc)
    done = _done(out)
    rows = read_summary(out)  # the summary of the points done so far
    assert len(rows) == done and 0 < done < 64
    assert comparable(rows) == [r for r in comparable(reference) if r["index"] in
                                {x["index"] for x in rows}]
    again = subprocess.run([sys.executable, "-m", "impactpb", "sweep", *ARGS, "--out",
                            str(out), "--no-batch"], cwd=ROOT, capture_output=True, timeout=120)
    assert again.returncode == 0, again.stderr.decode()
    _check_complete(out, reference)
