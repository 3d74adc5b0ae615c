"""Diagnostics of a run: tracking errors, cycle statistics, the Lyapunov-like functions.

These functions may use the model (the mass matrix in V, inverse dynamics for u_d):
they are analysis, not control. They work on a single-robot
:class:`impactpb.sim.Trajectory` (slice a batch with ``trajectory.robot(i)``).

Quantities:

* tracking errors Δq = q − q_d [rad], Δq̇ = q̇ − q̇_d [rad/s] (Section III);
* cycle times T_i = t_si − t_s(i−1) [s] and the assumption (19)
  T_d − T_s < T_i < T_d + T_s;
* V(t) of eq. (21) and its values just after each impact V(t_si⁺), whose ratio
  V(t_si⁺) / V(t_s(i−1)⁺) is the per-cycle contraction c12 of eq. (31);
* V2(t) of eq. (34) for the repetitive controller (see :func:`lyapunov_v2`).

Modules (one concept each): :mod:`~.protocols` (the log and reference types read),
:mod:`~.tracking` (errors, cycle times and (19)), :mod:`~.lyapunov` (V of (21), V(t_si⁺)
and its contraction (31)), :mod:`~.feedforward` (u of (32) from the log, u_d and V2 of
(34)).
"""

from impactpb.analysis.feedforward import desired_torque, feedforward_from_log, lyapunov_v2
from impactpb.analysis.lyapunov import (
    ImpactLyapunov,
    gain_matrix,
    lyapunov_at_impacts,
    lyapunov_v,
    lyapunov_v_trajectory,
)
from impactpb.analysis.protocols import FloatArray
from impactpb.analysis.tracking import (
    CycleStatistics,
    cycle_statistics,
    max_abs_error,
    max_error_per_second,
    tracking_errors,
)

__all__ = [
    "CycleStatistics",
    "FloatArray",
    "ImpactLyapunov",
    "cycle_statistics",
    "desired_torque",
    "feedforward_from_log",
    "gain_matrix",
    "lyapunov_at_impacts",
    "lyapunov_v",
    "lyapunov_v2",
    "lyapunov_v_trajectory",
    "max_abs_error",
    "max_error_per_second",
    "tracking_errors",
]
