"""Writing a run directory: ``config.yaml``, ``trajectory.npz`` and ``metrics.json``.

A failed or interrupted run (:class:`~impactpb.errors.SimulationError`) still writes its
partial trajectory and its metrics, with its ``status`` and the cause.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from impactpb.errors import InputError
from impactpb.outputs.layout import CONFIG_FILE, METRICS_FILE, file_record
from impactpb.outputs.metrics import compute_metrics, failure_metrics, json_ready

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment, Experiment
    from impactpb.errors import SimulationError
    from impactpb.robot import Robot
    from impactpb.sim import Trajectory

__all__ = ["write_config", "write_metrics", "write_run"]


def write_metrics(path: str | Path, metrics: Mapping[str, Any]) -> Path:
    """Write metrics as indented JSON (strict: no NaN)."""
    p = Path(path)
    text = json.dumps(json_ready(metrics), indent=2, allow_nan=False)
    p.write_text(text + "\n", encoding="utf-8")
    return p


def write_config(out_dir: str | Path, experiment: Experiment) -> Path:
    """Write ``DIR/config.yaml``, the resolved config of ``experiment``."""
    p = Path(out_dir) / CONFIG_FILE
    p.write_text(experiment.to_yaml(), encoding="utf-8")
    return p


def write_run(
    out_dir: str | Path,
    experiment: Experiment,
    trajectory: Trajectory | None,
    robot: Robot | None = None,
    wall_time: float | None = None,
    failure: SimulationError | None = None,
    design: Mapping[str, Any] | None = None,
    built: BuiltExperiment | None = None,
) -> dict[str, Any]:
    """Write ``config.yaml``, ``trajectory.npz`` and ``metrics.json`` into ``out_dir``.

    Args:
        out_dir: The run directory (created if needed).
        experiment: The experiment that was run.
        trajectory: Its trajectory (partial for a failed run), or None when a failure left
            none (then only config.yaml and metrics.json are written).
        robot: The robot, for the impact energies.
        wall_time: Wall-clock time of the simulation [s].
        failure: The simulation error of a failed run.
        design: The reference design summary (``DesignedReference.summary()``: c_wmax,
            c_v, impact speeds, ...), stored under ``reference_design``.
        built: The built experiment: adds the per-cycle table (``cycles``,
            ``cycle_summary``) and the ``conditions`` block (:func:`compute_metrics`).

    Returns:
        The metrics written.

    Raises:
        InputError: The directory cannot be created or written.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_config(out, experiment)
        ref = experiment.config.reference
        period = ref.period if ref is not None else None
        overrun = ref.overrun if ref is not None else None
        if trajectory is not None:
            trajectory.save(out)
            metrics = compute_metrics(trajectory, robot, period, overrun, wall_time, failure,
                                      built=built)
        else:
            metrics = failure_metrics(failure, wall_time)
        if design is not None:
            metrics["reference_design"] = json_ready(design)
        metrics["files"] = file_record(out, trajectory)
        write_metrics(out / METRICS_FILE, metrics)
    except OSError as err:
        raise InputError(f"{err.filename or out}: cannot write the run: "
                         f"{err.strerror or err}") from err
    return metrics
