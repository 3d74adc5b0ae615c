"""Run directories: what ``impactpb run CONFIG --out DIR`` writes, and reading it back.

Layout (also in ``docs/architecture.md``)::

    DIR/config.yaml       the resolved config (absolute paths, every default explicit);
                          ``impactpb run DIR/config.yaml`` reproduces the run bit for bit
    DIR/trajectory.npz    written by :meth:`impactpb.sim.Trajectory.save`
    DIR/metrics.json      :func:`compute_metrics` (below), plus wall time and versions
    DIR/figures/*.png     :func:`impactpb.viz.write_figures` (optional)
    DIR/scene.html        self-contained meshcat animation (optional)

A failed or interrupted run (:class:`~impactpb.errors.SimulationError`) still writes its
partial trajectory and its metrics, with its ``status`` and the cause.

metrics.json keys (single robot; a batch has the per-robot values under ``robots`` and the
worst case over the batch under ``worst``):

=============================== ====================================================
``status``                      ``ok``, ``failed``, ``interrupted`` or ``diverged``
                                (:func:`run_status`); ``failure``: time [s], cause,
                                robot index (null when ok)
``simulated_time``              last logged time [s]
``wall_time``                   wall-clock time of the simulation [s]
``steps``                       integration steps (RK4) taken, when the trajectory
                                reports them; else control ticks logged
``impacts``                     number of impacts
``impact_times``                t_si [s]
``cycle_times``                 T_i = t_si − t_s(i−1) [s]
``cycles_outside_19``           cycles violating T_d − T_s < T_i < T_d + T_s (eq. (19))
``max_abs_dq_per_second``       max_j |Δq_j| over each second [k, k+1) [rad]
``final_error``                 Δq(t_end) [rad], Δq̇(t_end) [rad/s], and max |Δq_j|
``max_abs_dq_last_5s``          max_j |Δq_j| over [t_end − 5 s, t_end] [rad]
``min_signed_distance``         min f(x(q(t))) over the log [m] (≥ 0 without tunnelling)
``max_energy_gain_at_impact``   max over impacts of KE⁺ − KE⁻ [J] (≤ 0 by eq. (7)), from
                                the logged energies (else from ``robot``)
``reference_design``            the reference's design summary: c_wmax (13), c_v (14),
                                normal impact/exit speeds [m/s], stroke [m], ...
``versions``                    impactpb, pinocchio, numpy, python
``files``                       what the other files hold: ``config_sha256`` of
                                config.yaml, the trajectory's ``rows`` and ``impacts``;
                                :func:`load_run` refuses a directory that disagrees
=============================== ====================================================

Errors (Δq) are null when the run has no reference (``controller: none`` with an absolute
initial state). JSON has no NaN: undefined values are written as null.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.errors import (
    InputError,
    RunDirInconsistentError,
    SimulationInterrupted,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import Experiment
    from impactpb.errors import SimulationError
    from impactpb.robot import Robot
    from impactpb.sim import Trajectory

__all__ = [
    "CONFIG_FILE",
    "METRICS_FILE",
    "TRAJECTORY_FILE",
    "RunRecord",
    "compute_metrics",
    "load_run",
    "versions",
    "write_config",
    "write_metrics",
    "write_run",
]

CONFIG_FILE = "config.yaml"
TRAJECTORY_FILE = "trajectory.npz"
METRICS_FILE = "metrics.json"
FIGURES_DIR = "figures"
SCENE_FILE = "scene.html"

LAST_WINDOW = 5.0
"""Length of the final window of ``max_abs_dq_last_5s`` [s]."""


def versions() -> dict[str, str]:
    """Versions of impactpb, Pinocchio, numpy and Python."""
    from impactpb import __version__

    try:
        import pinocchio as pin

        pin_version = str(pin.__version__)
    except ImportError:  # pragma: no cover - pinocchio is a dependency
        pin_version = "not installed"
    return {
        "impactpb": __version__,
        "pinocchio": pin_version,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def _clean(x: Any) -> Any:
    """Plain JSON data: arrays to lists, NaN/inf to None, numpy scalars to Python."""
    if isinstance(x, Mapping):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        f = float(x)
        return f if math.isfinite(f) else None
    return x


def _robot_metrics(
    traj: Any, robot: Robot | None, period: float | None, overrun: float | None
) -> dict[str, Any]:
    """Metrics of one robot's trajectory (a single-robot Trajectory)."""
    from impactpb import analysis

    t = np.asarray(traj.t, dtype=float)
    q = np.asarray(traj.q, dtype=float)
    q_d = np.asarray(traj.q_d, dtype=float)
    v = np.asarray(traj.v, dtype=float)
    v_d = np.asarray(traj.v_d, dtype=float)
    impact_t = np.asarray(traj.impact_t, dtype=float)
    impact_t = impact_t[np.isfinite(impact_t)]
    cycle_times = np.asarray(traj.cycle_times, dtype=float)
    cycle_times = cycle_times[np.isfinite(cycle_times)]
    cause = str(np.asarray(getattr(traj, "fail_cause", "")))
    out: dict[str, Any] = {
        "failure": {"time": float(np.asarray(traj.fail_time)), "cause": cause} if cause
        else None,
        "impacts": int(impact_t.size),
        "impact_times": impact_t,
        "cycle_times": cycle_times,
    }
    if period is not None and overrun is not None:
        stats = analysis.cycle_statistics(cycle_times, period, overrun)
        out["cycles_outside_19"] = stats.outside_assumption_19
        out["last_cycles_relative_deviation"] = stats.last_relative_deviation
    has_errors = t.size > 0 and bool(np.all(np.isfinite(q_d))) and q_d.size > 0
    if has_errors:
        dq = q - q_d
        ddq = v - v_d
        out["max_abs_dq_per_second"] = analysis.max_error_per_second(traj)
        out["final_error"] = {
            "dq": dq[-1],
            "ddq": ddq[-1],
            "max_abs_dq": float(np.max(np.abs(dq[-1]))),
        }
        out["max_abs_dq_last_5s"] = analysis.max_abs_error(traj, float(t[-1]) - LAST_WINDOW)
    else:
        out["max_abs_dq_per_second"] = None
        out["final_error"] = None
        out["max_abs_dq_last_5s"] = None
    sdf = np.asarray(traj.sdf, dtype=float)
    out["min_signed_distance"] = float(np.nanmin(sdf)) if sdf.size else None
    gain: float | None = None
    ke_pre_log = getattr(traj, "impact_ke_pre", None)
    ke_post_log = getattr(traj, "impact_ke_post", None)
    if ke_pre_log is not None and ke_post_log is not None and impact_t.size:
        ke_pre = np.asarray(ke_pre_log, dtype=float)[: impact_t.size]
        ke_post = np.asarray(ke_post_log, dtype=float)[: impact_t.size]
        gain = float(np.max(ke_post - ke_pre))
    elif robot is not None and impact_t.size:
        iq = np.asarray(traj.impact_q, dtype=float)[: impact_t.size]
        pre = np.asarray(traj.impact_v_pre, dtype=float)[: impact_t.size]
        post = np.asarray(traj.impact_v_post, dtype=float)[: impact_t.size]
        ke_pre = np.atleast_1d(robot.kinetic_energy(iq, pre))
        ke_post = np.atleast_1d(robot.kinetic_energy(iq, post))
        gain = float(np.max(ke_post - ke_pre))
    out["max_energy_gain_at_impact"] = gain
    return out


def _worst(per_robot: list[dict[str, Any]]) -> dict[str, Any]:
    """Worst case over a batch of per-robot metrics."""

    def values(key: str, sub: str | None = None) -> list[float]:
        out = []
        for m in per_robot:
            x = m.get(key)
            if sub is not None and isinstance(x, Mapping):
                x = x.get(sub)
            if isinstance(x, (int, float)) and math.isfinite(float(x)):
                out.append(float(x))
        return out

    def agg(fn: Any, xs: list[float]) -> float | None:
        return float(fn(xs)) if xs else None

    def count(fn: Any, xs: list[float]) -> int | None:
        return int(fn(xs)) if xs else None

    return {
        "impacts_min": count(min, values("impacts")),
        "impacts_max": count(max, values("impacts")),
        "impacts_total": int(sum(values("impacts"))),
        "failed_robots": [i for i, m in enumerate(per_robot) if m.get("failure")],
        "max_abs_dq_last_5s": agg(max, values("max_abs_dq_last_5s")),
        "final_max_abs_dq": agg(max, values("final_error", "max_abs_dq")),
        "min_signed_distance": agg(min, values("min_signed_distance")),
        "max_energy_gain_at_impact": agg(max, values("max_energy_gain_at_impact")),
        "cycles_outside_19": count(max, values("cycles_outside_19")),
    }


def compute_metrics(
    trajectory: Trajectory,
    robot: Robot | None = None,
    period: float | None = None,
    overrun: float | None = None,
    wall_time: float | None = None,
    failure: SimulationError | None = None,
) -> dict[str, Any]:
    """The metrics of a run (see the module docstring for the keys).

    Args:
        trajectory: The (possibly partial) trajectory, single or batch.
        robot: The robot, for the impact energies; None skips them.
        period: Reference period T_d [s], for the assumption (19) check.
        overrun: Reference overrun T_s [s].
        wall_time: Wall-clock time of the simulation [s].
        failure: The simulation error of a failed run.

    Returns:
        Plain JSON-ready data (NaN/inf replaced by None).
    """
    t = np.asarray(trajectory.t, dtype=float)
    q = np.asarray(trajectory.q)
    batched = q.ndim == 3
    size = int(q.shape[0]) if batched else 1
    meta = getattr(trajectory, "meta", None) or {}
    steps = getattr(trajectory, "steps", None)
    for key in ("steps", "n_steps", "rk4_steps"):
        if steps is None and isinstance(meta, Mapping):
            steps = meta.get(key)
    if steps is None:
        steps = max(int(t.size) - 1, 0)
    status = run_status(failure)
    if failure is None and getattr(trajectory, "failure", None):
        status = "failed"  # a robot of a batch failed without stopping the others
    out: dict[str, Any] = {
        "status": status,
        "failure": None
        if failure is None
        else {"time": failure.time, "cause": failure.cause, "robot": failure.robot},
        "simulated_time": float(t[-1]) if t.size else 0.0,
        "wall_time": wall_time,
        "steps": steps,
        "batch_size": size,
    }
    if batched:
        per_robot = [
            _robot_metrics(trajectory.robot(i), robot, period, overrun) for i in range(size)
        ]
        out["worst"] = _worst([_clean(m) for m in per_robot])
        out["robots"] = per_robot
    else:
        single = _robot_metrics(trajectory, robot, period, overrun)
        logged = single.pop("failure")
        if out["failure"] is None and logged is not None:
            out["failure"] = {**logged, "robot": None}
        out.update(single)
    out["versions"] = versions()
    cleaned: dict[str, Any] = _clean(out)
    return cleaned


def run_status(failure: SimulationError | None) -> str:
    """The ``status`` of a run in metrics.json.

    Returns:
        ``ok``; ``interrupted`` (SIGINT / SIGTERM); ``diverged`` (NaN, or a speed beyond
        ``sim.max_speed``); ``failed`` (any other simulation error).
    """
    if failure is None:
        return "ok"
    if isinstance(failure, SimulationInterrupted):
        return "interrupted"
    if failure.diverged:
        return "diverged"
    return "failed"


def write_metrics(path: str | Path, metrics: Mapping[str, Any]) -> Path:
    """Write metrics as indented JSON (strict: no NaN)."""
    p = Path(path)
    p.write_text(json.dumps(_clean(metrics), indent=2, allow_nan=False) + "\n", encoding="utf-8")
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
            metrics = compute_metrics(trajectory, robot, period, overrun, wall_time, failure)
        else:
            metrics = _clean({
                "status": run_status(failure),
                "failure": None if failure is None else {
                    "time": failure.time, "cause": failure.cause, "robot": failure.robot
                },
                "wall_time": wall_time,
                "versions": versions(),
            })
        if design is not None:
            metrics["reference_design"] = _clean(design)
        metrics["files"] = _file_record(out, trajectory)
        write_metrics(out / METRICS_FILE, metrics)
    except OSError as err:
        raise InputError(f"{err.filename or out}: cannot write the run: "
                         f"{err.strerror or err}") from err
    return metrics


def _file_record(out: Path, trajectory: Trajectory | None) -> dict[str, Any]:
    """What metrics.json vouches for: the config's hash and the trajectory's counts."""
    record: dict[str, Any] = {
        "config_sha256": hashlib.sha256((out / CONFIG_FILE).read_bytes()).hexdigest(),
    }
    if trajectory is not None:
        record["rows"] = int(np.asarray(trajectory.t).size)
        record["impacts"] = int(np.sum(trajectory.impact_count))
    return record


def _check_files(path: Path, metrics: Mapping[str, Any], trajectory: Trajectory) -> None:
    """Refuse a run directory whose files do not belong together."""
    record = metrics.get("files")
    if not isinstance(record, Mapping):
        return  # written before the record existed
    digest = hashlib.sha256((path / CONFIG_FILE).read_bytes()).hexdigest()
    found = {"config_sha256": digest, "rows": int(np.asarray(trajectory.t).size),
             "impacts": int(np.sum(trajectory.impact_count))}
    for key, value in found.items():
        if key in record and record[key] != value:
            raise RunDirInconsistentError(
                f"{path}: its files do not belong to one run: {METRICS_FILE} records "
                f"{key} = {record[key]}, the directory has {value}"
            )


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
    metrics: dict[str, Any] = {}
    if (path / METRICS_FILE).is_file():
        try:
            metrics = json.loads((path / METRICS_FILE).read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise InputError(f"{path / METRICS_FILE}: cannot read the metrics: {err}") from err
    _check_files(path, metrics, trajectory)
    return RunRecord(path=path, experiment=experiment, trajectory=trajectory, metrics=metrics)
