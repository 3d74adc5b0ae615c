"""The engine: Dask distributed, an embedded ``LocalCluster`` or an existing scheduler.

By default the driver starts a ``LocalCluster`` of ``workers`` worker *processes*, one
thread each, with ``OMP_NUM_THREADS`` of the driver's environment (1 when unset) in the
workers' environment: the simulator of a worker uses that many threads
(:func:`~impactpb.sweep.worker.worker_threads`). With ``scheduler="tcp://HOST:PORT"`` the
tasks go to an existing cluster (``dask scheduler`` / ``dask worker ... --nthreads 1``),
whose workers must be able to import impactpb and write the sweep directory.

Each task is submitted once (``pure=False``, keyed by its points and the sweep digest);
Dask re-runs a task whose worker died, and gives up after its ``allowed-failures``
(``KilledWorker``): then the driver records the task's points as ``worker_lost``. Leaving
:func:`execute` (normally, by an error or by SIGINT / SIGTERM) cancels what is left and
closes the client and the embedded cluster, which stops its workers.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from impactpb.errors import SimulationInterrupted
from impactpb.sweep.grouping import Task
from impactpb.sweep.record import make_record, write_point
from impactpb.sweep.worker import run_task

__all__ = ["EngineOptions", "dask_client", "execute"]


@dataclass(frozen=True)
class EngineOptions:
    """How a sweep runs.

    Attributes:
        workers: Worker processes of the embedded cluster (ignored with ``scheduler``).
        scheduler: Address of an existing scheduler, or None for the embedded cluster.
        trajectories: Write each point's trajectory.npz.
        dashboard: Serve the Dask dashboard of the embedded cluster (on a free port; it
            needs bokeh).
    """

    workers: int = 2
    scheduler: str | None = None
    trajectories: bool = True
    dashboard: bool = True


@contextmanager
def dask_client(options: EngineOptions) -> Iterator[Any]:
    """A ``distributed.Client`` of the embedded cluster or of ``options.scheduler``.

    Raises:
        InputError: The scheduler cannot be reached.
    """
    from distributed import Client, LocalCluster

    from impactpb.errors import InputError

    cluster = None
    if options.scheduler is None:
        omp = os.environ.get("OMP_NUM_THREADS") or "1"
        cluster = LocalCluster(
            n_workers=options.workers, threads_per_worker=1, processes=True,
            dashboard_address=":0" if options.dashboard else None,
            silence_logs=logging.ERROR, env={"OMP_NUM_THREADS": omp},
        )
        client = Client(cluster)
    else:
        try:
            client = Client(options.scheduler, timeout=30)
        except (OSError, TimeoutError) as err:
            raise InputError(f"--scheduler {options.scheduler}: cannot connect: "
                             f"{err}") from err
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _lost(task: Task, err: BaseException, points_dir: str) -> list[dict[str, Any]]:
    """Record the points of a task that failed as a whole (its worker died repeatedly)."""
    from distributed import KilledWorker

    klass = "worker_lost" if isinstance(err, KilledWorker) else "internal"
    records = []
    for point in task.points:
        record = make_record(point, "error", err, klass=klass)
        write_point(points_dir, point, record)
        records.append(record)
    return records


def _running(client: Any, keys: dict[str, Task]) -> int:
    """Points of the tasks the workers are processing now."""
    try:
        processing = client.processing()
    except Exception:  # the scheduler is busy or going away: no count this time
        return 0
    return sum(len(keys[k].points) for ks in processing.values() for k in ks if k in keys)


def execute(client: Any, base: Any, tasks: Sequence[Task], points_dir: str, digest: str,
            options: EngineOptions,
            on_records: Callable[[list[dict[str, Any]]], None],
            on_tick: Callable[[int], None] | None = None) -> None:
    """Run the tasks on the cluster of ``client``; report each task's records as it ends.

    Args:
        client: A ``distributed.Client``.
        base: The base experiment (sent with every task).
        tasks: The tasks.
        points_dir: ``DIR/points``.
        digest: The sweep digest (part of the task keys).
        options: The engine options.
        on_records: Called with the records of each finished task.
        on_tick: Called about once a second with the number of running points.
    """
    from distributed import as_completed

    base_future = client.scatter(base, broadcast=True)
    futures = {}
    for task in tasks:
        fut = client.submit(run_task, base_future, task, points_dir, options.trajectories,
                            key=f"{task.key}-{digest[:12]}", pure=False)
        futures[fut.key] = (fut, task)
    keys = {k: t for k, (_, t) in futures.items()}
    pending = as_completed([f for f, _ in futures.values()], with_results=False)
    last = 0.0
    try:
        while not pending.is_empty():
            for fut in pending.next_batch(block=False) or []:
                task = futures[fut.key][1]
                try:
                    records = fut.result()
                except SimulationInterrupted:
                    continue  # a worker was interrupted: its points stay to be done
                except Exception as err:  # KilledWorker, a failed unpickle, ...
                    records = _lost(task, err, points_dir)
                on_records(records)
            now = time.monotonic()
            if on_tick is not None and now - last >= 1.0:
                last = now
                on_tick(_running(client, keys))
            time.sleep(0.05)
    finally:
        client.cancel([f for f, _ in futures.values()], force=True)
