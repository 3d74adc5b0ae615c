"""Resuming a sweep: which points of ``DIR/points`` are complete.

A point is complete when its directory holds ``point.json`` (written last, and the whole
directory renamed into place at once) recording the same overrides as the point: a
directory that a killed worker or driver left half-written is only a hidden staging
sibling, never a point directory, so it is not counted (the next writer removes it). A
complete point's lock whose writer was killed after the commit is removed here, since no
later writer opens that point again.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from impactpb.run_dir import remove_stale_lock
from impactpb.sweep.expansion import Point
from impactpb.sweep.record import read_point

__all__ = ["POINTS_DIR", "completed_points"]

POINTS_DIR = "points"
"""The folder of the point directories inside the sweep directory."""


def completed_points(out: str | Path, points: Sequence[Point]) -> dict[int, dict[str, Any]]:
    """The records of the points already complete in the sweep directory ``out``.

    Args:
        out: The sweep directory.
        points: Every point of the sweep.

    Returns:
        Point index -> its record, for the complete points.
    """
    root = Path(out) / POINTS_DIR
    done = {}
    for point in points:
        record = read_point(root / point.id)
        if record is not None and record.get("overrides") == list(point.overrides):
            done[point.index] = record
            remove_stale_lock(root / point.id)
    return done
