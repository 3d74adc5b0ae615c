"""The Trajectory container (impactpb.sim.trajectory): layout, freezing, slicing, files."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

import impactpb.sim.trajectory as trajectory_module
from impactpb.control import ZeroTorque
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.sim.trajectory import (
    FILE_NAME,
    ROW_IMPACT_POST,
    ROW_IMPACT_PRE,
    ROW_TICK,
)
from impactpb.surfaces import Plane

WALL = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def arm(robots_dir: Path) -> Robot:
    return Robot.from_urdf(
        robots_dir / "uemura_2link.urdf", tip_frame="tip", gravity=(0, 0, 0), damping=(0, 0)
    )


@pytest.fixture(scope="module")
def single(arm: Robot) -> Trajectory:
    return simulate(
        Plant(arm, WALL, 0.5), ZeroTorque(2), None,
        InitialState([0.0, 0.5], [8.0, -6.0]), SimSettings(duration=1.2),
    )


@pytest.fixture(scope="module")
def batch(arm: Robot) -> Trajectory:
    q = np.array([[0.0, 0.5], [0.3, 0.2], [1.5, 0.1]])
    v = np.array([[8.0, -6.0], [0.1, 0.0], [3.0, 2.0]])
    return simulate(
        Plant(arm, WALL, 0.5), ZeroTorque(2), None, InitialState(q, v),
        SimSettings(duration=1.2, log_every=2),
    )


def _assert_same(a: Trajectory, b: Trajectory) -> None:
    for name, value in a.arrays().items():
        other = getattr(b, name)
        assert value.dtype == other.dtype, name
        assert value.shape == other.shape, name
        np.testing.assert_array_equal(value, other, err_msg=name)
    assert dict(a.meta) == dict(b.meta)


def test_single_layout(single: Trajectory) -> None:
    n_rows, n = single.q.shape
    assert (single.n, single.n_robots, single.is_batch) == (2, 1, False)
    assert single.t.shape == (n_rows,) and np.all(np.diff(single.t) >= 0.0)
    for name in ("v", "tau", "q_d", "v_d"):
        assert getattr(single, name).shape == (n_rows, n)
    for name in ("sdf", "phase", "in_contact", "force", "kind"):
        assert getattr(single, name).shape == (n_rows,)
    k = single.n_impacts
    assert k >= 2 and int(single.impact_count) == k
    assert single.impact_q.shape == (k, 2) and single.cycle_times.shape == (k,)
    # ticks every 1 ms plus a pre and a post row per impact
    ticks = single.kind == ROW_TICK
    np.testing.assert_allclose(single.t[ticks], np.arange(1201) * 1e-3, atol=1e-12)
    pre = np.flatnonzero(single.kind == ROW_IMPACT_PRE)
    post = np.flatnonzero(single.kind == ROW_IMPACT_POST)
    np.testing.assert_array_equal(single.t[pre], single.impact_t)
    np.testing.assert_array_equal(post, pre + 1)
    np.testing.assert_array_equal(single.v[pre], single.impact_v_pre)
    np.testing.assert_array_equal(single.v[post], single.impact_v_post)
    np.testing.assert_array_equal(single.q[pre], single.q[post])
    np.testing.assert_allclose(single.phase[post], 0.0)
    np.testing.assert_allclose(single.phase[pre], single.cycle_times)
    np.testing.assert_allclose(
        single.cycle_times, np.diff(np.concatenate([[0.0], single.impact_t])), atol=1e-15
    )
    assert np.isnan(single.q_d).all()  # passive run without reference
    assert single.failure is None and np.isnan(single.fail_time)


def test_batch_layout_and_slices(batch: Trajectory) -> None:
    assert batch.is_batch and batch.n_robots == 3
    n_rows = batch.t.size
    assert n_rows == 601  # log_every = 2: ticks 0, 2, ..., 1198 ms, and the final row
    np.testing.assert_allclose(batch.t, np.arange(601) * 2e-3, atol=1e-12)
    assert np.all(batch.kind == ROW_TICK)
    assert batch.q.shape == (3, n_rows, 2) and batch.sdf.shape == (3, n_rows)
    counts = batch.impact_count
    assert counts.shape == (3,) and counts[1] == 0 and counts[0] >= 2
    k = int(counts.max())
    assert batch.impact_t.shape == (3, k) and batch.impact_q.shape == (3, k, 2)
    for i in range(3):
        assert np.isfinite(batch.impact_t[i, : counts[i]]).all()
        assert np.isnan(batch.impact_t[i, counts[i]:]).all()
    r0 = batch.robot(0)
    assert not r0.is_batch and r0.n_impacts == counts[0]
    np.testing.assert_array_equal(r0.q, batch.q[0])
    np.testing.assert_array_equal(r0.impact_t, batch.impact_t[0, : counts[0]])
    assert batch.robot(-1).meta["robot_index"] == 2
    with pytest.raises(IndexError):
        batch.robot(3)


def test_arrays_are_read_only(single: Trajectory, batch: Trajectory) -> None:
    for traj in (single, batch, batch.robot(0)):
        for name, value in traj.arrays().items():
            assert not value.flags.writeable, name
    with pytest.raises(ValueError):
        single.q[0, 0] = 1.0


@pytest.mark.parametrize("which", ["single", "batch"])
def test_save_load_round_trip(
    which: str, single: Trajectory, batch: Trajectory, tmp_path: Path
) -> None:
    traj = single if which == "single" else batch
    path = traj.save(tmp_path / "run")
    assert path == tmp_path / "run" / FILE_NAME and path.is_file()
    back = Trajectory.load(tmp_path / "run")
    _assert_same(traj, back)
    _assert_same(traj, Trajectory.load(path))  # the file itself also works
    if traj.is_batch:
        _assert_same(traj.robot(2), back.robot(2))


def test_save_compresses_small_payloads_and_stores_large_ones(
    batch: Trajectory, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    payload = sum(a.nbytes for a in batch.arrays().values())
    sizes = {}
    for name, compress in (("auto", None), ("stored", False), ("zipped", True)):
        path = batch.save(tmp_path / name, compress=compress)
        sizes[name] = path.stat().st_size
        _assert_same(batch, Trajectory.load(path))
    assert sizes["stored"] > payload > sizes["zipped"]
    assert sizes["auto"] == sizes["zipped"]  # this payload is below COMPRESS_MAX_BYTES
    with zipfile.ZipFile(tmp_path / "stored" / FILE_NAME) as z:
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_STORED}
    monkeypatch.setattr(trajectory_module, "COMPRESS_MAX_BYTES", payload / 2)
    large = batch.save(tmp_path / "large")  # above the limit: stored, fast
    assert large.stat().st_size == sizes["stored"]
    _assert_same(batch, Trajectory.load(large))


def test_load_rejects_foreign_files(tmp_path: Path) -> None:
    np.savez(tmp_path / FILE_NAME, t=np.zeros(3))
    with pytest.raises(ValueError, match="not an impactpb trajectory"):
        Trajectory.load(tmp_path)
    with pytest.raises(FileNotFoundError):
        Trajectory.load(tmp_path / "missing")


def test_constructor_checks_shapes(single: Trajectory) -> None:
    arrays = {name: np.array(value) for name, value in single.arrays().items()}
    arrays["v"] = arrays["v"][:-1]
    with pytest.raises(ValueError, match=r"Trajectory\.v"):
        Trajectory(**arrays, meta={})
