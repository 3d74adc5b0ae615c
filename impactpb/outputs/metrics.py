"""metrics.json: the status and the metrics of a run, as plain JSON data.

Keys (single robot; a batch has the per-robot values under ``robots`` and the worst case
over the batch under ``worst``):

=============================== ====================================================
``status``                      ``ok``, ``failed``, ``interrupted`` or ``diverged``
                                (:func:`run_status`); ``failure``: time [s], cause,
                                robot index (null when ok)
``simulated_time``              last logged time [s]
``wall_time``                   wall-clock time of the simulation [s]
``steps``                       integration steps (RK4) taken, when the trajectory
                                reports them; else control ticks logged
``accuracy``                    the integration-error estimate of the run
                                (:mod:`impactpb.sim.accuracy`): ``error_q`` [rad],
                                ``energy_error`` [-], their tolerances and ``ok``
``tick_loop``                   ``compiled`` when the kernel may run the control ticks,
                                else why they all run in Python
                                (:func:`impactpb.sim.native_ticks.native_refusal`)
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
``cycles``, ``cycle_summary``   the per-cycle table: T_i, max |Δq|, max |Δq̇| (whole cycle
                                and after a window), V(t_si⁺), V2(t_si⁺), the
                                feedforward's peak; rises of V and V2, c12 of (31)
                                where it applies (:mod:`~impactpb.outputs.stability`;
                                with the built experiment only)
``conditions``                  (13), (14), (19), (21) positive definiteness, (35) per
                                joint with margins (likewise)
``files``                       what the other files hold: ``config_sha256`` of
                                config.yaml, the trajectory's ``rows`` and ``impacts``;
                                :func:`~impactpb.outputs.load_run` refuses a directory
                                that disagrees
=============================== ====================================================

Errors (Δq) are null when the run has no reference (``controller: none`` with an absolute
initial state). JSON has no NaN: undefined values are written as null.
"""

from __future__ import annotations

import math
import platform
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.errors import SimulationInterrupted
from impactpb.outputs.robot_metrics import robot_metrics, worst_case
from impactpb.outputs.stability import conditions_entry, cycles_entry, stability_gains

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment
    from impactpb.errors import SimulationError
    from impactpb.robot import Robot
    from impactpb.sim import Trajectory

__all__ = [
    "compute_metrics",
    "failure_metrics",
    "json_ready",
    "run_status",
    "versions",
]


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


def json_ready(x: Any) -> Any:
    """Plain JSON data: arrays to lists, NaN/inf to None, numpy scalars to Python."""
    if isinstance(x, Mapping):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_ready(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        f = float(x)
        return f if math.isfinite(f) else None
    return x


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


def _failure_entry(failure: SimulationError | None) -> dict[str, Any] | None:
    """The ``failure`` key: time [s], cause and robot index of the error; None when ok."""
    if failure is None:
        return None
    return {"time": failure.time, "cause": failure.cause, "robot": failure.robot}


def failure_metrics(failure: SimulationError | None, wall_time: float | None) -> dict[str, Any]:
    """The metrics of a run whose failure left no trajectory: status, failure, versions."""
    cleaned: dict[str, Any] = json_ready({
        "status": run_status(failure),
        "failure": _failure_entry(failure),
        "wall_time": wall_time,
        "versions": versions(),
    })
    return cleaned


def _meta(trajectory: Trajectory) -> Mapping[str, Any]:
    """The trajectory's ``meta`` mapping (empty when it has none)."""
    meta = getattr(trajectory, "meta", None)
    return meta if isinstance(meta, Mapping) else {}


def _steps(trajectory: Trajectory, rows: int) -> Any:
    """RK4 steps the trajectory reports (attribute or meta), else the control ticks logged."""
    meta = _meta(trajectory)
    steps = getattr(trajectory, "steps", None)
    for key in ("steps", "n_steps", "rk4_steps"):
        if steps is None and isinstance(meta, Mapping):
            steps = meta.get(key)
    return max(rows - 1, 0) if steps is None else steps


def _add_robot_metrics(
    out: dict[str, Any], trajectory: Trajectory, robot: Robot | None,
    period: float | None, overrun: float | None, built: BuiltExperiment | None = None,
) -> None:
    """Add the per-robot metrics: inline for one robot, ``robots`` and ``worst`` for a batch.

    With ``built``, each robot's ``cycles`` and ``cycle_summary`` and the run's
    ``conditions`` (:mod:`~impactpb.outputs.stability`).
    """
    size = out["batch_size"]
    gains = None if built is None else stability_gains(built, strict=False)

    def one(traj: Any) -> dict[str, Any]:
        m = robot_metrics(traj, robot, period, overrun)
        if built is not None:
            m.update(cycles_entry(built, traj, gains))
        return m

    if np.asarray(trajectory.q).ndim == 3:
        per_robot = [one(trajectory.robot(i)) for i in range(size)]
        out["worst"] = worst_case([json_ready(m) for m in per_robot])
        out["robots"] = per_robot
        outside = out["worst"].get("cycles_outside_19")
    else:
        single = one(trajectory)
        logged = single.pop("failure")
        if out["failure"] is None and logged is not None:
            out["failure"] = {**logged, "robot": None}
        out.update(single)
        outside = single.get("cycles_outside_19")
    if built is not None:  # (19): the worst robot of a batch
        out["conditions"] = conditions_entry(built, gains, outside)


def compute_metrics(
    trajectory: Trajectory,
    robot: Robot | None = None,
    period: float | None = None,
    overrun: float | None = None,
    wall_time: float | None = None,
    failure: SimulationError | None = None,
    built: BuiltExperiment | None = None,
) -> dict[str, Any]:
    """The metrics of a run (see the module docstring for the keys).

    Args:
        trajectory: The (possibly partial) trajectory, single or batch.
        robot: The robot, for the impact energies; None skips them.
        period: Reference period T_d [s], for the assumption (19) check.
        overrun: Reference overrun T_s [s].
        wall_time: Wall-clock time of the simulation [s].
        failure: The simulation error of a failed run.
        built: The built experiment (gains, reference, design): adds ``cycles``,
            ``cycle_summary`` and ``conditions``; None leaves them out.

    Returns:
        Plain JSON-ready data (NaN/inf replaced by None).
    """
    t = np.asarray(trajectory.t, dtype=float)
    q = np.asarray(trajectory.q)
    status = run_status(failure)
    if failure is None and getattr(trajectory, "failure", None):
        status = "failed"  # a robot of a batch failed without stopping the others
    out: dict[str, Any] = {
        "status": status,
        "failure": _failure_entry(failure),
        "simulated_time": float(t[-1]) if t.size else 0.0,
        "wall_time": wall_time,
        "steps": _steps(trajectory, int(t.size)),
        "batch_size": int(q.shape[0]) if q.ndim == 3 else 1,
        "accuracy": _meta(trajectory).get("accuracy"),
        "tick_loop": _meta(trajectory).get("tick_loop"),
    }
    _add_robot_metrics(out, trajectory, robot, period, overrun, built)
    out["versions"] = versions()
    cleaned: dict[str, Any] = json_ready(out)
    return cleaned
