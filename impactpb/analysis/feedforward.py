"""The feedforward of the repetitive controller and V2 of eq. (34).

The applied feedforward u of eq. (32) is recovered from the logged torque (the controller
is model-free, so the log and the gains determine it); u_d, the torque that generates the
desired motion exactly, comes from inverse dynamics; V2 adds the integral of the
feedforward error Δu = u − u_d to V of eq. (21).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from impactpb.analysis.lyapunov import gain_matrix, lyapunov_v_trajectory
from impactpb.analysis.protocols import FloatArray, ReferenceLike, TrajectoryLike
from impactpb.analysis.tracking import tracking_errors

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

__all__ = ["desired_torque", "feedforward_from_log", "lyapunov_v2"]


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
    """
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
    """
    phase = np.asarray(getattr(traj, "phase"), dtype=np.float64)
    q_r, v_r, a_r = reference.evaluate(phase)
    return np.asarray(robot.inverse_dynamics(q_r, v_r, a_r))


def lyapunov_v2(
    robot: Robot,
    traj: TrajectoryLike,
    reference: ReferenceLike,
    kp: ArrayLike,
    kv: ArrayLike,
    alpha: float,
    beta: ArrayLike,
) -> FloatArray:
    """V2(t) of eq. (34) along a run of the repetitive controller.

    V2(t) = V(t) + 1/(2β) ∫_t^{t+T_i} ‖Δu_p‖² dτ, with Δu = u − u_d the error of the
    applied feedforward (recovered from the log by :func:`feedforward_from_log`) and
    ``‖·‖`` the paper's squared norm. Interpretation (documented deviation): the
    integral runs over the logged feedforward actually applied in the next T_i
    seconds of the run — the cycle in force at each instant plays the role of the
    paper's p(t) — and near the end of the run, where fewer than T_i seconds remain,
    over what remains. A per-joint or matrix β (positive definite) weighs the integrand as
    ½ Δuᵀ β⁻¹ Δu, which is 1/(2β) ‖Δu‖² for the paper's scalar β; the integral is taken
    over what remains. The paper's second integral term, constant within a cycle,
    is omitted: it does not change the per-cycle decrease that V2 is used to show.

    Args:
        robot: The robot.
        traj: A single-robot trajectory.
        reference: The reference motion.
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].
        alpha: α [1/s].
        beta: Learning gain β of eq. (33) [N·m·s/rad]: a scalar, (n,) per joint or an
            (n, n) positive definite matrix.

    Returns:
        V2 [J], (N,).
    """
    v = lyapunov_v_trajectory(robot, traj, kp, kv, alpha)
    du = feedforward_from_log(traj, kp, kv) - desired_torque(robot, traj, reference)
    t = traj.t
    scalar = np.ndim(beta) == 0
    if scalar:
        power = np.sum(du * du, axis=1)
    else:  # Δuᵀ β⁻¹ Δu
        inv = np.linalg.inv(gain_matrix(beta, du.shape[1]))
        power = np.einsum("ti,ij,tj->t", du, inv, du)
    # cumulative trapezoid of ‖Δu‖² (rows at one instant, pre/post event, add nothing)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    period = float(reference.period)
    # cycle length in force at each row: the next impact time minus the previous one
    impacts = np.asarray(traj.impact_t, dtype=float)
    impacts = impacts[np.isfinite(impacts)]
    starts = np.concatenate([[0.0], impacts])
    idx = np.searchsorted(starts, t, side="right") - 1
    lengths = np.diff(np.concatenate([starts, [np.inf]]))
    window = np.where(np.isfinite(lengths[idx]), lengths[idx], period)
    end = np.interp(np.minimum(t + window, t[-1]), t, cum)
    if scalar:
        return v + (end - cum) / (2.0 * float(np.asarray(beta)))
    return v + 0.5 * (end - cum)
