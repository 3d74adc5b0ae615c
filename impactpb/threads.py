"""Thread counts of batched computations (the simulator's kernel, Pinocchio's pools).

One fixed, documented policy, no run-time tuning:

* an explicit count (``SimSettings.threads``) is used as given, never more than the robots;
* otherwise 1 thread below :data:`PARALLEL_BATCH` robots (starting threads costs more than
  they save on small batches), else ``OMP_NUM_THREADS`` when it is set, else every core
  this process may run on;
* always 1 in a process forked from another (``multiprocessing`` "fork"): GNU OpenMP is not
  fork-safe, a forked child whose parent ran a parallel region hangs in its first own one.
  Workers that should run multi-threaded are started with "spawn" or "forkserver".

Results never depend on the thread count: every robot is computed alone.

:class:`ModelPools` holds the ``pin.ModelPool`` objects (one model/data per thread) that
``pin.abaInParallel`` / ``pin.rneaInParallel`` run a batch with, one pool per thread count.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from impactpb.errors import InputError

__all__ = [
    "PARALLEL_BATCH",
    "BatchPool",
    "ModelPools",
    "default_threads",
    "resolve_threads",
    "usable_cores",
]

#: Smallest batch that runs multi-threaded by default.
PARALLEL_BATCH = 256

_forked_child = False


def _after_fork_in_child() -> None:
    global _forked_child
    _forked_child = True


os.register_at_fork(after_in_child=_after_fork_in_child)


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _omp_num_threads() -> int | None:
    """``OMP_NUM_THREADS`` as a positive integer (its first entry), or None."""
    raw = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    try:
        value = int(raw)
    except ValueError:
        return None
    return value if value >= 1 else None


def default_threads(batch_size: int) -> int:
    """Default thread count for a batch of ``batch_size`` robots (see the module docstring)."""
    if _forked_child or batch_size < PARALLEL_BATCH:
        return 1
    return _omp_num_threads() or usable_cores()


def resolve_threads(batch_size: int, threads: int | None) -> int:
    """Threads a batch of ``batch_size`` robots runs with.

    Args:
        batch_size: Number of robots B, >= 1.
        threads: Requested count (``SimSettings.threads``), None for :func:`default_threads`.

    Returns:
        A count in ``[1, batch_size]``; 1 in a forked child.
    """
    count = default_threads(batch_size) if threads is None else int(threads)
    if _forked_child:
        return 1
    return max(1, min(count, int(batch_size)))


@dataclass(frozen=True)
class BatchPool:
    """The Pinocchio objects behind batched dynamics.

    Attributes:
        pool: A ``pin.ModelPool`` holding one model/data per thread.
        threads: Number of threads used by ``pin.abaInParallel`` / ``pin.rneaInParallel``.
    """

    pool: Any
    threads: int


class ModelPools:
    """The ``pin.ModelPool`` objects of one model, one per thread count, created on first use.

    A pool copies the model when it is created: later changes to the model do not reach it.
    """

    def __init__(self, model: pin.Model) -> None:
        """Remember the model the pools are made of.

        Args:
            model: The Pinocchio model (treat as read-only once a pool exists).
        """
        self._model = model
        self._pools: dict[int, BatchPool] = {}

    def get(self, batch_size: int, threads: int | None = None) -> BatchPool:
        """The cached pool used for a batch of ``batch_size`` robots.

        Args:
            batch_size: Number of robots B in the batch.
            threads: Threads; None picks :func:`default_threads`. Never more than
                ``batch_size``.

        Returns:
            The pool (cached per thread count, so per batch size with ``threads=None``).

        Raises:
            InputError: ``batch_size`` or ``threads`` is not a positive integer.
        """
        if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
            raise InputError(f"batch_size: expected a positive integer, got {batch_size!r}")
        if threads is not None and not (isinstance(threads, (int, np.integer)) and threads >= 1):
            raise InputError(f"threads: expected a positive integer or None, got {threads!r}")
        count = resolve_threads(int(batch_size), threads)
        pool = self._pools.get(count)
        if pool is None:
            pool = BatchPool(pool=pin.ModelPool(self._model, count), threads=count)
            self._pools[count] = pool
        return pool
