"""Reading a run directory back, refusing one whose files do not belong to one run."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from impactpb.errors import InputError, RunDirInconsistentError
from impactpb.outputs.layout import CONFIG_FILE, METRICS_FILE, TRAJECTORY_FILE, file_record

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import Experiment
    from impactpb.sim import Trajectory

__all__ = ["RunRecord", "load_run"]


@dataclass(frozen=True)
class RunRecord:
    """A run directory read back.

    Attributes:
        path: The run directory.
        experiment: The experiment of ``config.yaml``.
        trajectory: The trajectory of ``trajectory.npz``.
        metrics: The content of ``metrics.json`` (empty when absent).
    """

    path: Path
    experiment: Experiment
    trajectory: Trajectory
    metrics: dict[str, Any]


def _check_files(path: Path, metrics: Mapping[str, Any], trajectory: Trajectory) -> None:
    """Refuse a run directory whose files do not match the record of metrics.json."""
    record = metrics.get("files")
    if not isinstance(record, Mapping):
        return  # written before the record existed
    for key, value in file_record(path, trajectory).items():
        if key in record and record[key] != value:
            raise RunDirInconsistentError(
                f"{path}: its files do not belong to one run: {METRICS_FILE} records "
                f"{key} = {record[key]}, the directory has {value}"
            )


def _read_metrics(path: Path) -> dict[str, Any]:
    """The content of ``path/metrics.json``; empty when the file is absent."""
    if not (path / METRICS_FILE).is_file():
        return {}
    try:
        metrics: dict[str, Any] = json.loads((path / METRICS_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError(f"{path / METRICS_FILE}: cannot read the metrics: {err}") from err
    return metrics


def load_run(run_dir: str | Path) -> RunRecord:
    """Read a run directory written by ``impactpb run``.

    Args:
        run_dir: The directory.

    Returns:
        Its config, trajectory and metrics.

    Raises:
        InputError: The directory or one of its files is missing or unreadable.
        RunDirInconsistentError: Its files do not belong to one run (the config's hash or
            the trajectory's row and impact counts differ from what metrics.json records).
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise InputError(f"{path}: no such run directory")
    for name in (CONFIG_FILE, TRAJECTORY_FILE):
        if not (path / name).is_file():
            raise InputError(f"{path}: not a run directory ({name} is missing)")
    from impactpb.config import load_experiment
    from impactpb.sim import Trajectory

    experiment = load_experiment(path / CONFIG_FILE)
    try:
        trajectory = Trajectory.load(path)
    except (OSError, ValueError, KeyError) as err:
        raise InputError(f"{path / TRAJECTORY_FILE}: cannot read the trajectory: {err}") from err
    metrics = _read_metrics(path)
    _check_files(path, metrics, trajectory)
    return RunRecord(path=path, experiment=experiment, trajectory=trajectory, metrics=metrics)
