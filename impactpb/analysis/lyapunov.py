"""The Lyapunov-like function V of eq. (21), along a run and just after each impact.

The per-cycle ratios V(t_si⁺) / V(t_s(i−1)⁺) are reported as what they are: they equal
c12 of eq. (31) only when c13 = 0, which neither controller has in general (the PD keeps a
residual error, c3 of (22) ≠ 0). :func:`impactpb.analysis.cycles.contraction_estimate`
estimates c12 and c13 where (31) applies (the PD (20) of Section III). V uses the model
(the inertia matrix R(q)): it is analysis, not control.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from impactpb.analysis.protocols import (
    BatchTrajectoryError,
    FloatArray,
    ReferenceLike,
    TrajectoryLike,
    require_single,
)
from impactpb.analysis.tracking import tracking_errors

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

__all__ = [
    "ImpactLyapunov",
    "gain_matrix",
    "lyapunov_at_impacts",
    "lyapunov_v",
    "lyapunov_v_trajectory",
]


def gain_matrix(gain: ArrayLike, n: int) -> FloatArray:
    """Return a gain as an (n, n) matrix.

    Args:
        gain: A scalar, an (n,) diagonal or an (n, n) matrix.
        n: Number of joints.

    Returns:
        The (n, n) gain matrix.
    """
    g = np.asarray(gain, dtype=float)
    if g.ndim == 0:
        return float(g) * np.eye(n)
    if g.ndim == 1:
        return np.diag(g)
    return g


def lyapunov_v(
    robot: Robot,
    q: FloatArray,
    dq: FloatArray,
    ddq: FloatArray,
    kp: ArrayLike,
    kv: ArrayLike,
    alpha: float,
) -> FloatArray:
    """The Lyapunov-like function V of eq. (21).

    V = ½ Δq̇ᵀ R(q) Δq̇ + ½ Δqᵀ (Kp + α Kv) Δq + α Δq̇ᵀ R(q) Δq.

    Args:
        robot: The robot (for the inertia matrix R(q)).
        q: Joint positions [rad], (N, n).
        dq: Position errors Δq [rad], (N, n).
        ddq: Velocity errors Δq̇ [rad/s], (N, n).
        kp: Position gain Kp [N·m/rad].
        kv: Velocity gain Kv [N·m·s/rad].
        alpha: The positive constant α [1/s] of eq. (21).

    Returns:
        V [J] at each sample, (N,).

    Raises:
        BatchTrajectoryError: ``q`` is a batch's ``(B, N, n)`` (pass one robot's rows).
    """
    if np.ndim(q) == 3:
        raise BatchTrajectoryError("lyapunov_v", int(np.shape(q)[0]))
    q = np.atleast_2d(q)
    dq = np.atleast_2d(dq)
    ddq = np.atleast_2d(ddq)
    n = q.shape[1]
    m = robot.mass_matrix(q).reshape(len(q), n, n)
    k = gain_matrix(kp, n) + alpha * gain_matrix(kv, n)
    m_ddq = np.einsum("bij,bj->bi", m, ddq)
    return (
        0.5 * np.einsum("bi,bi->b", ddq, m_ddq)
        + 0.5 * np.einsum("bi,ij,bj->b", dq, k, dq)
        + alpha * np.einsum("bi,bi->b", dq, m_ddq)
    )


def lyapunov_v_trajectory(
    robot: Robot, traj: TrajectoryLike, kp: ArrayLike, kv: ArrayLike, alpha: float
) -> FloatArray:
    """V(t) of eq. (21) at every log row of a run.

    Args:
        robot: The robot.
        traj: A single-robot trajectory.
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].
        alpha: α of eq. (21) [1/s].

    Returns:
        V [J], (N,).

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "lyapunov_v_trajectory")
    dq, ddq = tracking_errors(traj)
    return lyapunov_v(robot, traj.q, dq, ddq, kp, kv, alpha)


@dataclass(frozen=True)
class ImpactLyapunov:
    """V just after each impact and its per-cycle contraction (eq. (31)).

    Attributes:
        t: Impact times t_si [s].
        v_post: V(t_si⁺) [J].
        contraction: V(t_si⁺) / V(t_s(i−1)⁺) for i ≥ 2 (the per-cycle ratios; c12 of
            eq. (31) only when c13 = 0).
    """

    t: FloatArray
    v_post: FloatArray
    contraction: FloatArray

    def geometric_mean_contraction(self, skip: int = 0) -> float:
        """Geometric mean of the ratios after the first ``skip`` cycles (not c12 of (31)).

        A mean hides the cycles in which V(t_si⁺) rises
        (:func:`impactpb.analysis.rises`, ``CycleTable.v_rises``).
        """
        c = self.contraction[skip:]
        c = c[np.isfinite(c) & (c > 0)]
        return float(np.exp(np.mean(np.log(c)))) if len(c) else float("nan")


def lyapunov_at_impacts(
    robot: Robot,
    traj: TrajectoryLike,
    reference: ReferenceLike,
    kp: ArrayLike,
    kv: ArrayLike,
    alpha: float,
) -> ImpactLyapunov:
    """V(t_si⁺) of eq. (21) after every impact, with the phase restarted (eq. (8)).

    Just after an impact the desired state is the start of the reference,
    q_d = q_r(0), q̇_d = q̇_r(0), so Δq(t_si⁺) = q(t_si) − q_r(0) and
    Δq̇(t_si⁺) = q̇(t_si⁺) − q̇_r(0).

    Args:
        robot: The robot.
        traj: A single-robot trajectory.
        reference: The reference motion q_r.
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].
        alpha: α of eq. (21) [1/s].

    Returns:
        The sequence and its contraction ratios.

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
    """
    require_single(traj, "lyapunov_at_impacts")
    t = np.asarray(traj.impact_t, dtype=float)
    ok = np.isfinite(t)
    t = t[ok]
    if len(t) == 0:
        empty = np.zeros(0)
        return ImpactLyapunov(empty, empty, empty)
    q = np.asarray(traj.impact_q)[ok]
    v = np.asarray(traj.impact_v_post)[ok]
    q_r0, v_r0, _ = reference.evaluate(0.0)
    values = lyapunov_v(robot, q, q - q_r0, v - v_r0, kp, kv, alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = values[1:] / values[:-1]
    return ImpactLyapunov(t, values, ratio)


