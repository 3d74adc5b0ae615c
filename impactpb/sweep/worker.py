"""What a worker does with a task: run its points, write each point's directory, report.

A task of one point builds and runs the point's experiment (the base with the point's
overrides; :mod:`~impactpb.sweep.build_cache` reuses the build of an earlier point that
differs only in the initial state). A batched task builds the group's experiment once and
simulates all its initial states as one batch; each robot's trajectory
(``Trajectory.robot(i)``) is written as that point's run. A point whose config or initial
state is refused, or whose robot fails in the batch, is run alone, so that its record is
exactly the one of a lone run.

Every point writes ``config.yaml``, ``metrics.json``, ``trajectory.npz`` (unless
``trajectories`` is False) and ``point.json`` through :mod:`impactpb.sweep.record`.
The simulator runs with ``OMP_NUM_THREADS`` threads of the worker's environment (1 when
unset, as :class:`~distributed.Nanny` sets it): a worker is one core.
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from impactpb.errors import InputError, SimulationError, SimulationInterrupted
from impactpb.sweep.build_cache import built_for
from impactpb.sweep.expansion import Point
from impactpb.sweep.grouping import Task
from impactpb.sweep.record import make_record, write_point
from impactpb.sweep.row import results_row

__all__ = ["run_task", "worker_threads"]


def worker_threads() -> int:
    """The simulator's threads on this worker: ``OMP_NUM_THREADS``, else 1."""
    raw = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    return int(raw) if raw.isdigit() and int(raw) >= 1 else 1


def _single_threaded(built: Any) -> Any:
    """The built experiment with the worker's thread count."""
    settings = dataclasses.replace(built.settings, threads=worker_threads())
    return dataclasses.replace(built, settings=settings)


def _write_result(out: Path, point: Point, built: Any, traj: Any, wall: float,
                  failure: SimulationError | None, trajectories: bool,
                  batch_size: int) -> dict[str, Any]:
    """Write a simulated point (ok or failed) and return its record."""
    from impactpb import outputs
    from impactpb.outputs.layout import file_record

    exp = built.experiment
    design = None if built.design is None else built.design.summary()
    record: dict[str, Any] = {}

    def writer(staging: Path) -> None:
        if trajectories or traj is None:
            metrics = outputs.write_run(staging, exp, traj, built.robot, wall, failure, design)
        else:
            outputs.write_config(staging, exp)
            ref = exp.config.reference
            metrics = outputs.compute_metrics(traj, built.robot, ref.period, ref.overrun,
                                              wall, failure)
            metrics["reference_design"] = design
            metrics["files"] = file_record(staging, None)
            outputs.write_metrics(staging / outputs.METRICS_FILE, metrics)
        row = results_row(metrics, built, traj)
        record.update(make_record(point, metrics["status"], failure, row, wall, batch_size))

    write_point(out, point, record, writer)
    return record


def _error(out: Path, point: Point, err: Exception, exp: Any = None) -> dict[str, Any]:
    """Record a point that raised before or outside its simulation."""
    from impactpb import outputs

    record = make_record(point, "error", err)

    def writer(staging: Path) -> None:
        if exp is not None:
            outputs.write_config(staging, exp)

    write_point(out, point, record, writer)
    return record


def _run_one(base: Any, point: Point, out: Path, trajectories: bool) -> dict[str, Any]:
    """Build, run and write one point alone."""
    exp = None
    try:
        exp = base.with_overrides(point.overrides)
        built = _single_threaded(built_for(exp))
    except InputError as err:
        return _error(out, point, err, exp)
    start = time.perf_counter()
    failure: SimulationError | None = None
    try:
        traj = built.run()
    except SimulationInterrupted:
        raise
    except SimulationError as err:
        failure, traj = err, err.trajectory
    except Exception as err:  # a bug: recorded, never dropped
        return _error(out, point, err, exp)
    return _write_result(out, point, built, traj, time.perf_counter() - start, failure,
                         trajectories, 1)


def _batch_members(base: Any, task: Task) -> tuple[Any, list[tuple[Point, Any, Any]]]:
    """The group's built experiment and the points it can batch: ``(point, exp, state)``."""
    from impactpb.config.build_initial import build_initial_state, initial_tip_distance

    members, first = [], None
    for point in task.points:
        try:
            exp = base.with_overrides(point.overrides)
            if first is None:
                first = _single_threaded(built_for(exp))
            state = build_initial_state(exp.config, first.reference, first.n)
            initial_tip_distance(first.plant, state, exp.config.initial, {})
        except InputError:
            continue  # run alone: the lone run records the error
        members.append((point, exp, state))
    return first, members


def _run_batch(base: Any, task: Task, out: Path, trajectories: bool) -> list[dict[str, Any]]:
    """Run a group's points as one batch; points that cannot be batched run alone."""
    from impactpb.sim import InitialState

    first, members = _batch_members(base, task)
    batched = {p.index for p, _, _ in members}
    records = [_run_one(base, p, out, trajectories) for p in task.points
               if p.index not in batched]
    if not members:
        return records
    q = np.stack([np.atleast_2d(s.q)[0] for _, _, s in members])
    v = np.stack([np.atleast_2d(s.v)[0] for _, _, s in members])
    built = dataclasses.replace(first, initial=InitialState(q, v),
                                initial_distance=np.zeros(len(members)))
    start = time.perf_counter()
    try:
        traj = built.run()
    except SimulationInterrupted:
        raise
    except SimulationError as err:  # robot err.robot failed; None: the batch as a whole
        traj = err.trajectory if err.robot is not None else None
    wall = (time.perf_counter() - start) / len(members)
    for i, (point, exp, _) in enumerate(members):
        robot = None if traj is None else traj.robot(i)
        if robot is None or str(np.asarray(robot.fail_cause)):
            records.append(_run_one(base, point, out, trajectories))  # alone: its own failure
            continue
        one = dataclasses.replace(first, experiment=exp)
        records.append(_write_result(out, point, one, robot, wall, None, trajectories,
                                     len(members)))
    return sorted(records, key=lambda r: int(r["index"]))


def run_task(base: Any, task: Task, points_dir: str, trajectories: bool = True
             ) -> list[dict[str, Any]]:
    """Run one task on a worker (the function the driver submits).

    Args:
        base: The base :class:`~impactpb.config.Experiment`.
        task: The points to run.
        points_dir: ``DIR/points``, where each point's directory is written.
        trajectories: Also write each point's ``trajectory.npz``.

    Returns:
        The records (point.json contents) of the task's points, in expansion order.
    """
    out = Path(points_dir)
    if task.batched:
        return _run_batch(base, task, out, trajectories)
    return [_run_one(base, p, out, trajectories) for p in task.points]
