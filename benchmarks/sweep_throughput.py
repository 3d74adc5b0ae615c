"""Throughput of `impactpb sweep` on this machine (issue 15's targets, a smaller version).

The issue's targets are for 256 points of 5 s paper runs. This benchmark runs N points
(default 64) of T s runs (default 5) of the paper arm, the points differing in the initial
error scale (a batchable axis), and measures, each as points per second of wall time:

* ``workers_1`` / ``workers_2``: the sweep, every point alone, on an embedded LocalCluster
  of 1 / 2 workers (cluster start and shutdown included, and also reported without them:
  ``*_net`` subtracts the measured cost of starting and closing an empty cluster);
* ``batched_2``: the sweep with the points grouped into batches (2 workers);
* ``in_process_batch``: the same points as one batch in this process, simulation only
  (no cluster, no files): the issue's "one in-process batch" reference;
* ``in_process_alone``: the same points one by one in this process, simulation only.

Usage: ``.venv/bin/python benchmarks/sweep_throughput.py [--points 64] [--duration 5]``;
writes ``benchmarks/sweep_results.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from impactpb.sweep import CliAxes, EngineOptions, expand, load_sweep, run_sweep
from impactpb.sweep.build_cache import built_for
from impactpb.sweep.engine import dask_client

HERE = Path(__file__).resolve().parent


def _spec(points: int, duration: float) -> Any:
    return load_sweep("paper_2link", CliAxes(
        scale=[f"initial.dq+initial.ddq=linspace(0.25,1,{points})"],
        overrides=[f"sim.duration={duration}"]))


def _cluster_cost(workers: int) -> float:
    start = time.perf_counter()
    with dask_client(EngineOptions(workers, dashboard=False)) as client:
        client.submit(sum, [1, 2]).result()  # a trivial task: the workers are up
    return time.perf_counter() - start


def _sweep(spec: Any, workers: int, batch: bool) -> tuple[float, float]:
    """(wall time of the whole sweep [s], steady rate [points/s]).

    The steady rate counts the points committed between the first and the last commit
    (point.json modification times), so it leaves out the cluster's start and shutdown.
    """
    out = Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    try:
        start = time.perf_counter()
        result = run_sweep(spec, out, EngineOptions(workers, None, False, dashboard=False),
                           batch=batch, min_batch=2, quiet=True)
        wall = time.perf_counter() - start
        assert result.failed == 0 and result.ran == result.total
        stamps = sorted(p.stat().st_mtime for p in out.glob("points/*/point.json"))
    finally:
        shutil.rmtree(out, ignore_errors=True)
    span = stamps[-1] - stamps[0]
    return wall, (len(stamps) - 1) / span if span > 0 else float("nan")


def _in_process(spec: Any) -> tuple[float, float]:
    """(one batch, one by one) simulation wall times [s] of the sweep's points."""
    from impactpb.sim import InitialState

    exps = [spec.base.with_overrides(p.overrides) for p in expand(spec)]
    builts = [built_for(e) for e in exps]
    first = dataclasses.replace(builts[0], settings=dataclasses.replace(
        builts[0].settings, threads=1))
    q = np.stack([np.atleast_2d(b.initial.q)[0] for b in builts])
    v = np.stack([np.atleast_2d(b.initial.v)[0] for b in builts])
    batch = dataclasses.replace(first, initial=InitialState(q, v),
                                initial_distance=np.zeros(len(builts)))
    start = time.perf_counter()
    batch.run()
    batched = time.perf_counter() - start
    start = time.perf_counter()
    for b in builts:
        b.run()
    return batched, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=64)
    parser.add_argument("--duration", type=float, default=5.0)
    args = parser.parse_args()
    spec = _spec(args.points, args.duration)
    n = args.points
    walls: dict[str, float] = {"cluster_1": _cluster_cost(1), "cluster_2": _cluster_cost(2)}
    rate: dict[str, float] = {}
    for name, workers, batch in (("workers_1", 1, False), ("workers_2", 2, False),
                                 ("batched_2", 2, True)):
        walls[name], rate[f"{name}_steady"] = _sweep(spec, workers, batch)
        rate[name] = n / walls[name]
    walls["in_process_batch"], walls["in_process_alone"] = _in_process(spec)
    rate["in_process_batch"] = n / walls["in_process_batch"]
    rate["in_process_alone"] = n / walls["in_process_alone"]
    figures = {
        "workers_2_over_1": rate["workers_2"] / rate["workers_1"],
        "workers_2_over_1_steady": rate["workers_2_steady"] / rate["workers_1_steady"],
        "batched_2_over_in_process_batch": rate["batched_2"] / rate["in_process_batch"],
        "batched_2_steady_over_in_process_batch": rate["batched_2_steady"]
        / rate["in_process_batch"],
        "workers_2_steady_over_in_process_batch": rate["workers_2_steady"]
        / rate["in_process_batch"],
    }
    report = {"points": n, "duration_s": args.duration, "cores": os.cpu_count(),
              "load_average": os.getloadavg(), "wall_s": walls, "points_per_s": rate,
              "figures": figures}
    (HERE / "sweep_results.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
