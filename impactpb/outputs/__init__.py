"""Run directories: what ``impactpb run CONFIG --out DIR`` writes, and reading it back.

``DIR`` holds ``config.yaml`` (the resolved config), ``trajectory.npz``, ``metrics.json``
and optionally ``figures/*.png`` and ``scene.html`` (:mod:`~.layout`). A failed or
interrupted run still writes its partial trajectory and its metrics, with its ``status``
and the cause.

Modules (one concept each): :mod:`~.layout` (the file names, and the record metrics.json
keeps of the other files), :mod:`~.robot_metrics` (one robot's metrics, the worst case of
a batch), :mod:`~.metrics` (the status and metrics of a run; its docstring lists the keys
of metrics.json), :mod:`~.writer` (``write_run``), :mod:`~.reader` (``load_run`` and its
consistency check).
"""

from impactpb.outputs.layout import (
    CONFIG_FILE,
    FIGURES_DIR,
    METRICS_FILE,
    SCENE_FILE,
    TRAJECTORY_FILE,
)
from impactpb.outputs.metrics import compute_metrics, run_status, versions
from impactpb.outputs.reader import RunRecord, load_run
from impactpb.outputs.writer import write_config, write_metrics, write_run

__all__ = [
    "CONFIG_FILE",
    "FIGURES_DIR",
    "METRICS_FILE",
    "SCENE_FILE",
    "TRAJECTORY_FILE",
    "RunRecord",
    "compute_metrics",
    "load_run",
    "run_status",
    "versions",
    "write_config",
    "write_metrics",
    "write_run",
]
