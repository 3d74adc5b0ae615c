"""Run directories appear whole and have one writer (impactpb.run_dir, ``impactpb run``).

Oracles: the files on disk after reruns, live and stale locks, and runs killed with SIGKILL
at random moments (the directory is always the complete earlier run or the complete new
one: it loads, and its metrics count what its trajectory holds).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from impactpb.cli import main
from impactpb.outputs import load_run
from impactpb.run_dir import RunDirBusyError, RunDirectory, remove_stale_lock

RUN = ["run", "passive_2link", "--quiet", "--no-figures"]


def test_a_rerun_replaces_the_directory_whole(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main([*RUN[:-1], "--out", str(out), "--set", "sim.duration=0.3"]) == 0
    assert (out / "figures").is_dir()
    (out / "notes.txt").write_text("mine")
    assert main([*RUN, "--out", str(out), "--set", "sim.duration=0.2"]) == 0
    assert not (out / "figures").exists() and not (out / "notes.txt").exists()  # no stale files
    assert load_run(out).trajectory.t[-1] == pytest.approx(0.2)
    leftovers = sorted(p.name for p in tmp_path.iterdir())
    assert leftovers == ["run"]  # no staging directory, no lock


def test_a_second_writer_is_refused_unless_it_overwrites(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    owner = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        out.with_name("run.lock").write_text(f"{owner.pid}\n")
        assert main([*RUN, "--out", str(out), "--set", "sim.duration=0.1"]) == 2
        err = capsys.readouterr().err.strip()
        assert f"another run (pid {owner.pid}) is writing this directory" in err
        assert "\n" not in err and not out.exists()
        with pytest.raises(RunDirBusyError):
            RunDirectory(out).__enter__()
        assert main([*RUN, "--out", str(out), "--set", "sim.duration=0.1", "--overwrite"]) == 0
        assert load_run(out).trajectory.t[-1] == pytest.approx(0.1)
        assert out.with_name("run.lock").read_text().strip() == str(owner.pid)  # not ours
    finally:
        owner.kill()
        owner.wait()


def test_a_stale_lock_is_taken_over(tmp_path: Path) -> None:
    out = tmp_path / "run"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    out.with_name("run.lock").write_text(f"{dead.pid}\n")
    assert main([*RUN, "--out", str(out), "--set", "sim.duration=0.1"]) == 0
    assert not out.with_name("run.lock").exists()
    assert load_run(out).trajectory.t[-1] == pytest.approx(0.1)


def test_a_stale_lock_beside_a_complete_directory_is_removed(tmp_path: Path) -> None:
    """A writer killed after its commit leaves DIR.lock: removed when its pid is gone, kept
    while it runs (and nothing to do without a lock)."""
    out = tmp_path / "point"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock = out.with_name("point.lock")
    lock.write_text(f"{os.getpid()}\n")
    assert not remove_stale_lock(out) and lock.exists()
    lock.write_text(f"{dead.pid}\n")
    assert remove_stale_lock(out) and not lock.exists()
    assert not remove_stale_lock(out)


def _consistent(out: Path) -> float:
    """The run in ``out`` loads and its metrics count what its trajectory holds; its t_end."""
    record = load_run(out)
    metrics = json.loads((out / "metrics.json").read_text())
    traj = record.trajectory
    assert metrics["simulated_time"] == pytest.approx(float(traj.t[-1]))
    assert metrics["steps"] == traj.meta["steps"]
    assert record.experiment.config.sim.duration == pytest.approx(float(traj.t[-1]))
    return float(traj.t[-1])


def test_a_killed_run_leaves_the_earlier_or_the_new_run_whole(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main([*RUN, "--out", str(out), "--set", "sim.duration=0.5"]) == 0
    rng = np.random.default_rng(7)
    env = dict(os.environ)
    seen: set[float] = set()
    killed: list[int] = []
    for trial in range(10):
        duration = 1.0 + trial
        proc = subprocess.Popen(
            [sys.executable, "-m", "impactpb", *RUN, "--out", str(out),
             "--set", f"sim.duration={duration}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
        )
        time.sleep(float(rng.uniform(0.5, 4.0)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        t_end = _consistent(out)  # the previous run or this one, never a mix
        seen.add(t_end)
        killed.append(proc.pid)
        stale = out.with_name("run.lock")
        if stale.exists():  # a killed writer's lock (this one's, or an earlier one's when
            # this one died before taking it over): stale, taken over by the next run
            assert int(stale.read_text()) in killed
    assert len(seen) >= 2  # some kills came after the swap, some before
    assert main([*RUN, "--out", str(out), "--set", "sim.duration=0.2"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # killed writers' leftovers


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_keeps_what_it_computed(tmp_path: Path, sig: int, code: int) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "impactpb", *RUN, "--out", str(out),
         "--set", "sim.duration=500"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    time.sleep(6.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "partial trajectory and metrics saved" in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted"
    traj = load_run(out).trajectory
    assert 0.0 < float(traj.t[-1]) < 500.0
    assert metrics["simulated_time"] == pytest.approx(float(traj.t[-1]))
    assert metrics["failure"]["time"] == pytest.approx(float(traj.t[-1]), abs=2e-3)


def test_load_run_refuses_files_of_different_runs(tmp_path: Path) -> None:
    from impactpb.errors import RunDirInconsistentError

    a, b = tmp_path / "a", tmp_path / "b"
    assert main([*RUN, "--out", str(a), "--set", "sim.duration=0.3"]) == 0
    assert main([*RUN, "--out", str(b), "--set", "sim.duration=0.4"]) == 0
    files = json.loads((a / "metrics.json").read_text())["files"]
    assert files["rows"] == load_run(a).trajectory.t.size and len(files["config_sha256"]) == 64
    (a / "trajectory.npz").write_bytes((b / "trajectory.npz").read_bytes())  # mixed by hand
    with pytest.raises(RunDirInconsistentError, match="rows = "):
        load_run(a)
    (b / "config.yaml").write_text((b / "config.yaml").read_text() + "# edited\n")
    with pytest.raises(RunDirInconsistentError, match="config_sha256"):
        load_run(b)
