"""Tracking errors and cycle times of a run, against the reference and assumption (19).

* tracking errors Δq = q − q_d [rad], Δq̇ = q̇ − q̇_d [rad/s] (Section III);
* cycle times T_i = t_si − t_s(i−1) [s] and the assumption (19)
  T_d − T_s < T_i < T_d + T_s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from impactpb.analysis.protocols import (
    BatchTrajectoryError,
    FloatArray,
    TrajectoryLike,
    require_single,
)

__all__ = [
    "CycleStatistics",
    "cycle_statistics",
    "max_abs_error",
    "max_error_per_second",
    "tracking_errors",
]


def tracking_errors(traj: TrajectoryLike) -> tuple[FloatArray, FloatArray]:
    """Tracking errors of a run.

    Args:
        traj: A single-robot trajectory.

    Returns:
        ``(dq, ddq)``: Δq = q − q_d [rad] and Δq̇ = q̇ − q̇_d [rad/s], each (N, n).

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "tracking_errors")
    return traj.q - traj.q_d, traj.v - traj.v_d


def max_abs_error(traj: TrajectoryLike, t_start: float, t_end: float | None = None) -> float:
    """Largest |Δq_j| over all joints j and log rows with t_start ≤ t ≤ t_end.

    Args:
        traj: A single-robot trajectory.
        t_start: Window start [s].
        t_end: Window end [s]; the end of the run when None.

    Returns:
        max |Δq| [rad] in the window, NaN when the window holds no sample.

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "max_abs_error")
    t_end = float(traj.t[-1]) if t_end is None else t_end
    mask = (traj.t >= t_start) & (traj.t <= t_end)
    if not np.any(mask):
        return float("nan")
    return float(np.max(np.abs(traj.q[mask] - traj.q_d[mask])))


def max_error_per_second(traj: TrajectoryLike) -> FloatArray:
    """Largest |Δq| [rad] in each whole second [k, k+1) of simulated time.

    Args:
        traj: A single-robot trajectory.

    Returns:
        Array of length ceil(duration).

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "max_error_per_second")
    err = np.max(np.abs(traj.q - traj.q_d), axis=1)
    seconds = int(np.ceil(traj.t[-1] - 1e-12))
    out = np.full(max(seconds, 1), np.nan)
    idx = np.minimum(np.floor(traj.t).astype(int), len(out) - 1)
    np.fmax.at(out, idx, err)
    return out


@dataclass(frozen=True)
class CycleStatistics:
    """Cycle times of a run against the reference period.

    Attributes:
        times: Cycle times T_i [s], one per impact.
        period: Desired cycle time T_d [s].
        overrun: Overrun T_s [s] of the reference.
        outside_assumption_19: Number of cycles violating T_d − T_s < T_i < T_d + T_s.
        last_relative_deviation: max |T_i − T_d| / T_d over the last ``last`` cycles.
        last: How many final cycles ``last_relative_deviation`` covers.
    """

    times: FloatArray
    period: float
    overrun: float
    outside_assumption_19: int
    last_relative_deviation: float
    last: int


def cycle_statistics(
    cycle_times: ArrayLike, period: float, overrun: float, last: int = 5
) -> CycleStatistics:
    """Check the cycle times against assumption (19).

    Args:
        cycle_times: Cycle times T_i [s].
        period: Desired cycle time T_d [s].
        overrun: Overrun T_s [s].
        last: Number of final cycles for the relative-deviation figure.

    Returns:
        The statistics.

    Raises:
        BatchTrajectoryError: ``cycle_times`` is a batch's ``(B, K)`` array (pass
            ``traj.robot(i).cycle_times``).
    """
    times = np.asarray(cycle_times, dtype=float)
    if times.ndim > 1:
        raise BatchTrajectoryError("cycle_statistics", int(times.shape[0]))
    times = times[np.isfinite(times)]
    outside = int(np.sum((times <= period - overrun) | (times >= period + overrun)))  # eq. (19)
    tail = times[-last:]
    dev = float(np.max(np.abs(tail - period)) / period) if len(tail) else float("nan")
    return CycleStatistics(times, period, overrun, outside, dev, min(last, len(times)))


