"""The record of one point: ``DIR/points/<id>/point.json``, written with the run, atomically.

Every point's directory is written through :class:`impactpb.run_dir.RunDirectory` (staged,
then renamed into place), so ``point.json`` exists exactly when the point is complete:
that is what a resumed sweep checks. A point that raised is recorded too, with its cause
and its *exit class* (the exit code ``impactpb run`` would give it):

=============== ==== ==========================================================
``ok``           0   the run finished
``simulation``   1   a :class:`~impactpb.errors.SimulationError` (failed, diverged)
``bad_input``    2   an :class:`~impactpb.errors.InputError` (the point's config)
``internal``     1   any other exception (a bug)
``worker_lost``  1   the worker running it died repeatedly (recorded by the driver)
=============== ==== ==========================================================
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from impactpb.errors import InputError, SimulationError
from impactpb.outputs.metrics import json_ready
from impactpb.run_dir import RunDirectory
from impactpb.sweep.expansion import Point

__all__ = ["EXIT_CODES", "POINT_FILE", "exit_class", "make_record", "read_point",
           "write_point"]

POINT_FILE = "point.json"
"""The record of a point inside its directory."""

EXIT_CODES = {"ok": 0, "simulation": 1, "bad_input": 2, "internal": 1, "worker_lost": 1}
"""Exit class -> the exit code it stands for."""


def exit_class(err: BaseException | None) -> str:
    """The exit class of a point's error (None: ``ok``)."""
    if err is None:
        return "ok"
    if isinstance(err, SimulationError):
        return "simulation"
    if isinstance(err, InputError):
        return "bad_input"
    return "internal"


def make_record(point: Point, status: str, err: BaseException | None,
                row: Mapping[str, Any] | None = None, wall_time: float | None = None,
                batch_size: int = 1, klass: str | None = None) -> dict[str, Any]:
    """The content of ``point.json``.

    Args:
        point: The point.
        status: ``ok``, ``failed``, ``diverged`` (metrics.json's status) or ``error``.
        err: The error the point raised, or None.
        row: Its result columns (:mod:`impactpb.sweep.row`), or None.
        wall_time: Its share of the simulation's wall time [s].
        batch_size: Robots of the batch it ran in (1: alone).
        klass: The exit class (default: from ``err``).
    """
    klass = klass or exit_class(err)
    cause = None if err is None else (str(err) if isinstance(err, InputError | SimulationError)
                                      else f"{type(err).__name__}: {err}")
    return {
        "index": point.index, "id": point.id, "values": point.values,
        "overrides": list(point.overrides), "status": status, "exit_class": klass,
        "exit_code": EXIT_CODES[klass], "cause": cause, "wall_time": wall_time,
        "batch_size": batch_size, "results": dict(row or {}),
    }


def write_point(points_dir: str | Path, point: Point, record: Mapping[str, Any],
                writer: Callable[[Path], None] | None = None) -> Path:
    """Write a point's directory whole: ``writer(staging)`` (the run files), then point.json.

    A second writer of the same point (a worker orphaned by a killed driver) may run at the
    same time: the last commit wins, and both wrote the same point.
    """
    with RunDirectory(Path(points_dir) / point.id, overwrite=True) as run_dir:
        if writer is not None:
            writer(run_dir.staging)
        text = json.dumps(json_ready(record), indent=2, allow_nan=False)
        (run_dir.staging / POINT_FILE).write_text(text + "\n", encoding="utf-8")
        return run_dir.commit()


def read_point(directory: str | Path) -> dict[str, Any] | None:
    """The record of a point directory, or None when it is not complete."""
    path = Path(directory) / POINT_FILE
    try:
        record: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record
