"""The files of a run directory, and the record metrics.json keeps of them.

Layout (also in ``docs/architecture.md``)::

    DIR/config.yaml       the resolved config (absolute paths, every default explicit);
                          ``impactpb run DIR/config.yaml`` reproduces the run bit for bit
    DIR/trajectory.npz    written by :meth:`impactpb.sim.Trajectory.save`
    DIR/metrics.json      :func:`~impactpb.outputs.compute_metrics`, plus wall time and
                          versions
    DIR/figures/*.png     :func:`impactpb.viz.write_figures` (optional)
    DIR/scene.html        self-contained meshcat animation (optional)

The ``files`` entry of metrics.json (:func:`file_record`) vouches for the other files:
the hash of config.yaml and the trajectory's row and impact counts.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.sim import Trajectory

__all__ = [
    "CONFIG_FILE",
    "FIGURES_DIR",
    "METRICS_FILE",
    "SCENE_FILE",
    "TRAJECTORY_FILE",
    "file_record",
]

CONFIG_FILE = "config.yaml"
TRAJECTORY_FILE = "trajectory.npz"
METRICS_FILE = "metrics.json"
FIGURES_DIR = "figures"
SCENE_FILE = "scene.html"


def file_record(out: Path, trajectory: Trajectory | None) -> dict[str, Any]:
    """What metrics.json vouches for: the config's hash and the trajectory's counts.

    Args:
        out: The run directory (its ``config.yaml`` is already written).
        trajectory: Its trajectory, or None when the run left none.

    Returns:
        ``config_sha256``, and with a trajectory its ``rows`` and ``impacts``.
    """
    record: dict[str, Any] = {
        "config_sha256": hashlib.sha256((out / CONFIG_FILE).read_bytes()).hexdigest(),
    }
    if trajectory is not None:
        record["rows"] = int(np.asarray(trajectory.t).size)
        record["impacts"] = int(np.sum(trajectory.impact_count))
    return record
