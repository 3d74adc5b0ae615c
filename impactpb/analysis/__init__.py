"""Diagnostics of a run: tracking errors, cycle statistics, the Lyapunov-like functions.

These functions may use the model (the mass matrix in V, inverse dynamics for u_d):
they are analysis, not control. They work on a single-robot
:class:`impactpb.sim.Trajectory` (slice a batch with ``trajectory.robot(i)``).

Quantities:

* tracking errors Δq = q − q_d [rad], Δq̇ = q̇ − q̇_d [rad/s] (Section III);
* cycle times T_i = t_si − t_s(i−1) [s] and the assumption (19)
  T_d − T_s < T_i < T_d + T_s;
* V(t) of eq. (21) and its values just after each impact V(t_si⁺), with the per-cycle
  ratios V(t_si⁺) / V(t_s(i−1)⁺) (c12 of eq. (31) only when c13 = 0; c12 is estimated
  where (31) applies, the PD, by :func:`contraction_estimate`);
* V2(t) of eq. (34) with both integrals for the repetitive controller
  (:func:`lyapunov_v2`, :func:`feedforward_terms`);
* the per-cycle table (:func:`cycle_table`): T_i, max |Δq|, max |Δq̇| (whole cycle and
  after a window past the impact), V(t_si⁺), V2(t_si⁺), the feedforward's peak, and how
  many cycle starts V and V2 rise at.

Every function that takes a trajectory refuses a batch log with a
:class:`BatchTrajectoryError` saying to pass ``traj.robot(i)``.

Modules (one concept each): :mod:`~.protocols` (the log and reference types read, the
batch guard), :mod:`~.tracking` (errors, cycle times and (19)), :mod:`~.lyapunov` (V of
(21), V(t_si⁺) and its ratios), :mod:`~.feedforward` (u of (32) from the log, u_d of
(34)), :mod:`~.lyapunov2` (V2 of (34), both integrals), :mod:`~.cycles` (the per-cycle
table, c12 of (31)).
"""

from impactpb.analysis.cycles import (
    DV_WINDOW,
    Contraction,
    CycleRow,
    CycleTable,
    contraction_estimate,
    cycle_table,
    rises,
)
from impactpb.analysis.feedforward import desired_torque, feedforward_from_log
from impactpb.analysis.lyapunov import (
    ImpactLyapunov,
    gain_matrix,
    lyapunov_at_impacts,
    lyapunov_v,
    lyapunov_v_trajectory,
)
from impactpb.analysis.lyapunov2 import FeedforwardTerms, feedforward_terms, lyapunov_v2
from impactpb.analysis.protocols import BatchTrajectoryError, FloatArray, require_single
from impactpb.analysis.tracking import (
    CycleStatistics,
    cycle_statistics,
    max_abs_error,
    max_error_per_second,
    tracking_errors,
)

__all__ = [
    "DV_WINDOW",
    "BatchTrajectoryError",
    "Contraction",
    "CycleRow",
    "CycleStatistics",
    "CycleTable",
    "FeedforwardTerms",
    "FloatArray",
    "ImpactLyapunov",
    "contraction_estimate",
    "cycle_statistics",
    "cycle_table",
    "desired_torque",
    "feedforward_from_log",
    "feedforward_terms",
    "gain_matrix",
    "lyapunov_at_impacts",
    "lyapunov_v",
    "lyapunov_v2",
    "lyapunov_v_trajectory",
    "max_abs_error",
    "max_error_per_second",
    "require_single",
    "rises",
    "tracking_errors",
]
