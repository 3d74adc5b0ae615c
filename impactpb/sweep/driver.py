"""Running a sweep end to end: expand, resume, group, execute on Dask, write the summary.

:func:`run_sweep` is what ``impactpb sweep`` calls. It writes (or checks, when resuming) the
manifest, skips the points already complete in ``DIR/points``, groups the others into
tasks (:mod:`impactpb.sweep.grouping`), runs them (:mod:`impactpb.sweep.engine`) and
rewrites ``summary.parquet`` / ``summary.csv`` from every point record, also when it is
interrupted (the summary then lists the points complete so far).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from impactpb.errors import InputError
from impactpb.sweep.engine import EngineOptions, dask_client, execute
from impactpb.sweep.expansion import Point, expand
from impactpb.sweep.grouping import MIN_BATCH, make_tasks
from impactpb.sweep.manifest import prepare_manifest
from impactpb.sweep.progress import SweepProgress
from impactpb.sweep.resume import POINTS_DIR, completed_points
from impactpb.sweep.spec import SweepSpec
from impactpb.sweep.summary import summary_rows, write_summary

__all__ = ["SweepResult", "run_sweep"]


@dataclass
class SweepResult:
    """What a sweep run did.

    Attributes:
        out: The sweep directory.
        total: Points of the sweep.
        skipped: Points already complete before this run (resumed).
        ran: Points run now.
        failed: Points (of all) whose status is not ``ok``.
        tasks: Tasks submitted now.
        rows: The summary rows.
        dashboard: The Dask dashboard link, or None.
    """

    out: Path
    total: int
    skipped: int
    ran: int = 0
    failed: int = 0
    tasks: int = 0
    rows: list[dict[str, Any]] = field(default_factory=list)
    dashboard: str | None = None


def _finish(out: Path, spec: SweepSpec, points: list[Point],
            records: dict[int, dict[str, Any]], result: SweepResult) -> None:
    """Write the summary of every complete point and fill in the result.

    The point directories are the truth: a point a worker committed after the driver
    stopped listening (SIGINT / SIGTERM) is in the summary too.
    """
    records.update(completed_points(out, points))
    rows = summary_rows(list(records.values()), [a.name for a in spec.axes], spec.tolerance)
    write_summary(out, rows)
    result.rows = rows
    result.failed = sum(1 for r in rows if r["status"] != "ok")


def _check_some_point_valid(spec: SweepSpec, points: list[Point]) -> None:
    """Fail the sweep now when no point has a valid config (an unknown key, say).

    Points whose values alone are invalid are run, and recorded as ``bad_input``.

    Raises:
        InputError: The first point's error, when every point is invalid.
    """
    first: InputError | None = None
    for point in points:
        try:
            spec.base.with_overrides(point.overrides)
            return
        except InputError as err:
            first = first or err
    if first is not None:
        raise first


def run_sweep(spec: SweepSpec, out: str | Path, options: EngineOptions | None = None,
              batch: bool = True, max_batch: int = 256, min_batch: int = MIN_BATCH,
              quiet: bool = False,
              stream: TextIO | None = None) -> SweepResult:
    """Run (or resume) a sweep into ``out``.

    Args:
        spec: The sweep.
        out: The sweep directory (created; an existing one must hold the same sweep).
        options: Engine options (workers, scheduler, trajectories).
        batch: Group batchable points into batched runs.
        max_batch: Largest batch of one task [robots].
        min_batch: Smallest batch simulated together [robots].
        quiet: No progress line.
        stream: Where the progress goes (default stderr).

    Returns:
        The result (the summary rows included).

    Raises:
        InputError: DIR holds another sweep, or the first point's config is invalid.
    """
    options = options or EngineOptions()
    out = Path(out)
    points = expand(spec)
    _check_some_point_valid(spec, points)
    prepare_manifest(out, spec, len(points))
    (out / POINTS_DIR).mkdir(exist_ok=True)
    records = completed_points(out, points)
    todo: list[Point] = [p for p in points if p.index not in records]
    result = SweepResult(out, len(points), len(records))
    progress = SweepProgress(len(points), len(records), stream or sys.stderr, not quiet)
    try:
        if todo:
            _execute(spec, out, todo, options, (batch, max_batch, min_batch), records, result,
                     progress)
    finally:
        progress.close()
        _finish(out, spec, points, records, result)
    return result


def _execute(spec: SweepSpec, out: Path, todo: list[Point], options: EngineOptions,
             batching: tuple[bool, int, int], records: dict[int, dict[str, Any]],
             result: SweepResult, progress: SweepProgress) -> None:
    """Submit the missing points and collect their records as tasks finish."""
    batchable = any(a.batchable for a in spec.axes)
    with dask_client(options) as client:
        workers = max(1, len(client.scheduler_info().get("workers", {})) or options.workers)
        batch, max_batch, min_batch = batching
        tasks = make_tasks(todo, workers, batch, max_batch, batchable, min_batch)
        result.tasks = len(tasks)
        result.dashboard = getattr(client, "dashboard_link", None)
        if progress.enabled:
            where = options.scheduler or f"LocalCluster, {options.workers} workers"
            print(f"sweep: {len(todo)} points to run ({result.skipped} already done) in "
                  f"{len(tasks)} tasks on {where}; dashboard: {result.dashboard}",
                  file=progress.stream)

        def on_records(new: list[dict[str, Any]]) -> None:
            for record in new:
                records[int(record["index"])] = record
            result.ran += len(new)
            progress.add([str(r["status"]) for r in new])
            progress.show()

        def on_tick(running: int) -> None:
            progress.running = running
            progress.show()

        execute(client, spec.base, tasks, str(out / POINTS_DIR), spec.digest(), options,
                on_records, on_tick)
