"""Sweeps: many runs of one experiment over axes of config keys, on Dask, resumable.

``impactpb sweep CONFIG --out DIR`` (:func:`run_sweep`) runs every point of a sweep
(:func:`load_sweep`: a base experiment, axes over any config key) on a Dask cluster, each
point into its own run directory ``DIR/points/<id>/``, and writes ``DIR/summary.parquet``
and ``DIR/summary.csv``; ``impactpb sweep-report DIR`` draws the region-of-convergence maps
(:mod:`~impactpb.sweep.report`).

Modules (one concept each): :mod:`~.values` (grid and law specs), :mod:`~.axes`,
:mod:`~.spec` (the sweep file and the command line), :mod:`~.expansion` (the points),
:mod:`~.grouping` (batched tasks), :mod:`~.row` (a point's results, the convergence
criterion), :mod:`~.record` (point.json, exit classes), :mod:`~.worker` (what a worker
runs), :mod:`~.build_cache`, :mod:`~.engine` (Dask), :mod:`~.progress`, :mod:`~.manifest`,
:mod:`~.resume`, :mod:`~.summary`, :mod:`~.driver` (:func:`run_sweep`), :mod:`~.report`.

Dask and pyarrow are imported only when a sweep runs or a summary is read.
"""

from impactpb.sweep.driver import SweepResult, run_sweep
from impactpb.sweep.engine import EngineOptions
from impactpb.sweep.expansion import Point, expand
from impactpb.sweep.spec import CliAxes, SweepSpec, load_sweep
from impactpb.sweep.summary import read_summary

__all__ = [
    "CliAxes",
    "EngineOptions",
    "Point",
    "SweepResult",
    "SweepSpec",
    "expand",
    "load_sweep",
    "read_summary",
    "run_sweep",
]
