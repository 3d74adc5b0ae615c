"""The tasks of a sweep: points that differ only in batchable keys share one batched run.

Points with the same :attr:`~impactpb.sweep.expansion.Point.group` (equal values of every
non-batchable axis) differ only in the initial state, which a batch may vary: they are
simulated together as one batch of robots. A group is split so that every worker gets
work (into at least ``workers`` tasks in all when the groups are fewer than the workers)
and no task exceeds ``max_batch`` robots; a chunk below :data:`MIN_BATCH` runs point by
point. Without a batchable axis, or with ``batch=False``, every point is its own task.
A task holds its points in expansion order; the split is deterministic, and a batch gives
every robot bit for bit the run it has alone (on a plane; 1e-12 on curved surfaces), so
results do not depend on it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from impactpb.sweep.expansion import Point

__all__ = ["MIN_BATCH", "Task", "make_tasks"]

MIN_BATCH = 32
"""Smallest batch a task simulates together [robots]. Lone runs and batches of the shipped
controllers on a plane both take the compiled ticks (``RobotKernel.run_ticks``): on the
paper arm (repetitive, 5 s runs, simulation only, one process) a lone run costs
0.018-0.020 s, a batch of 16 or 32 0.014-0.015 s per robot and one of 64 0.017 s, and a
lone point also pays its build and its files, which a batched task shares; a chunk below
32 points would gain little over its points run alone."""


@dataclass(frozen=True)
class Task:
    """One unit of work for a worker.

    Attributes:
        points: The points, all with the same group.
        batched: True when they are simulated together as one batch.
    """

    points: tuple[Point, ...]
    batched: bool

    @property
    def key(self) -> str:
        """A name for the scheduler: the ids of its first and last points."""
        first, last = self.points[0].id, self.points[-1].id
        return f"sweep-{first}" if first == last else f"sweep-{first}-{last}"


def _chunks(points: Sequence[Point], count: int) -> list[tuple[Point, ...]]:
    """``points`` in ``count`` contiguous chunks of near-equal size."""
    count = max(1, min(count, len(points)))
    size = math.ceil(len(points) / count)
    return [tuple(points[i:i + size]) for i in range(0, len(points), size)]


def make_tasks(points: Sequence[Point], workers: int, batch: bool = True,
               max_batch: int = 256, batchable: bool = True,
               min_batch: int = MIN_BATCH) -> list[Task]:
    """The tasks that run ``points``.

    Args:
        points: The points to run (those not done yet), in expansion order.
        workers: Number of workers (>= 1), to split the groups among them.
        batch: Group batchable points (False: one task per point).
        max_batch: Largest batch of one task [robots].
        min_batch: Smallest batch worth simulating together [robots]; smaller chunks
            run point by point.
        batchable: Whether the sweep has a batchable axis at all.

    Returns:
        The tasks, in the order of their first points.
    """
    if not batch or not batchable:
        return [Task((p,), False) for p in points]
    groups: dict[tuple[str, ...], list[Point]] = {}
    for p in points:
        groups.setdefault(p.group, []).append(p)
    per_group = max(1, math.ceil(workers / max(1, len(groups))))
    tasks = []
    for members in groups.values():
        count = max(per_group, math.ceil(len(members) / max(1, max_batch)))
        for chunk in _chunks(members, count):
            if len(chunk) >= max(2, min_batch):
                tasks.append(Task(chunk, True))
            else:
                tasks.extend(Task((p,), False) for p in chunk)
    return sorted(tasks, key=lambda t: t.points[0].index)
