"""The feedforward of the repetitive controller, and the torque u_d of eq. (34).

The applied feedforward u of eq. (32) is recovered from the logged torque (the controller
is model-free, so the log and the gains determine it); u_d, the torque that generates the
desired motion exactly, comes from inverse dynamics. V2 of eq. (34), which integrates the
feedforward error Δu = u − u_d, is :mod:`~impactpb.analysis.lyapunov2`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from impactpb.analysis.lyapunov import gain_matrix
from impactpb.analysis.protocols import (
    FloatArray,
    ReferenceLike,
    TrajectoryLike,
    require_single,
)
from impactpb.analysis.tracking import tracking_errors

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

__all__ = ["desired_torque", "feedforward_from_log"]


def feedforward_from_log(traj: TrajectoryLike, kp: ArrayLike, kv: ArrayLike) -> FloatArray:
    """Recover the applied feedforward u(t) of eq. (32) from the logged torque.

    u = τ + Kv Δq̇ + Kp Δq, since τ = −Kv Δq̇ − Kp Δq + u_i(s). The controller is
    model-free, so the log alone (with the gains) determines u.

    Args:
        traj: A single-robot trajectory.
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].

    Returns:
        u [N·m], (N, n).

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "feedforward_from_log")
    n = traj.q.shape[1]
    dq, ddq = tracking_errors(traj)
    return traj.tau + ddq @ gain_matrix(kv, n).T + dq @ gain_matrix(kp, n).T


def desired_torque(robot: Robot, traj: TrajectoryLike, reference: ReferenceLike) -> FloatArray:
    """u_d of eq. (34): the torque that generates the desired motion exactly.

    u_d = R(q_d) q̈_d + {½ Ṙ(q_d) + S(q_d, q̇_d) + D} q̇_d + g(q_d), by inverse
    dynamics of q_d along the logged phase.

    Args:
        robot: The robot (inverse dynamics).
        traj: A single-robot trajectory with a ``phase`` array [s].
        reference: The reference motion.

    Returns:
        u_d [N·m], (N, n).

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "desired_torque")
    phase = np.asarray(getattr(traj, "phase"), dtype=np.float64)
    q_r, v_r, a_r = reference.evaluate(phase)
    return np.asarray(robot.inverse_dynamics(q_r, v_r, a_r))
