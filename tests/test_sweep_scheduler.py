"""A sweep through an external Dask scheduler (``dask scheduler`` and ``dask worker``
started here on 127.0.0.1) gives the summary of the embedded LocalCluster."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from impactpb.sweep import CliAxes, EngineOptions, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
DASK = str(Path(sys.executable).with_name("dask"))
AXES = CliAxes(grid=["controller.kp=[25, 4],[10, 2]"], scale=["initial.dq=0.5,1"],
               random=["impact.restitution=uniform(0.3, 0.7)"], samples=2, seed=3,
               overrides=["sim.duration=1.5"])


def comparable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k not in ("wall_time", "batch_size")} for r in rows]


def _spawn(args: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen(args, cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _address(scheduler_file: Path, limit: float = 60.0) -> str:
    end = time.monotonic() + limit
    while time.monotonic() < end:
        try:
            return str(json.loads(scheduler_file.read_text())["address"])
        except (OSError, ValueError, KeyError):
            time.sleep(0.1)
    raise AssertionError("the scheduler did not start")


def test_external_scheduler_gives_the_embedded_summary(tmp_path: Path) -> None:
    spec = load_sweep("paper_2link", AXES)
    embedded = run_sweep(spec, tmp_path / "embedded", EngineOptions(2, dashboard=False),
                         quiet=True)
    file = tmp_path / "scheduler.json"
    scheduler = _spawn([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                        "--no-dashboard", "--scheduler-file", str(file)])
    worker = None
    try:
        address = _address(file)
        assert address.startswith("tcp://127.0.0.1:")
        worker = _spawn([DASK, "worker", address, "--nworkers", "2", "--nthreads", "1",
                         "--no-dashboard"])
        from distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        external = run_sweep(spec, tmp_path / "external", EngineOptions(scheduler=address),
                             quiet=True)
    finally:
        if worker is not None:
            _stop(worker)
        _stop(scheduler)
    assert external.total == embedded.total == 8 and external.failed == 0
    assert comparable(external.rows) == comparable(embedded.rows)
