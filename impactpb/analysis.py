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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

FloatArray = NDArray[np.float64]


class _Reference(Protocol):
    period: float
    overrun: float

    def evaluate(self, s: Any) -> tuple[FloatArray, FloatArray, FloatArray]: ...


class _Trajectory(Protocol):
    @property
    def t(self) -> FloatArray: ...
    @property
    def q(self) -> FloatArray: ...
    @property
    def v(self) -> FloatArray: ...
    @property
    def tau(self) -> FloatArray: ...
    @property
    def q_d(self) -> FloatArray: ...
    @property
    def v_d(self) -> FloatArray: ...
    @property
    def impact_t(self) -> FloatArray: ...
    @property
    def impact_q(self) -> FloatArray: ...
    @property
    def impact_v_pre(self) -> FloatArray: ...
    @property
    def impact_v_post(self) -> FloatArray: ...
    @property
    def cycle_times(self) -> FloatArray: ...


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


def tracking_errors(traj: _Trajectory) -> tuple[FloatArray, FloatArray]:
    """Tracking errors of a run.

    Args:
        traj: A single-robot trajectory.

    Returns:
        ``(dq, ddq)``: Δq = q − q_d [rad] and Δq̇ = q̇ − q̇_d [rad/s], each (N, n).
    """
    return traj.q - traj.q_d, traj.v - traj.v_d


def max_abs_error(traj: _Trajectory, t_start: float, t_end: float | None = None) -> float:
    """Largest |Δq_j| over all joints j and log rows with t_start ≤ t ≤ t_end.

    Args:
        traj: A single-robot trajectory.
        t_start: Window start [s].
        t_end: Window end [s]; the end of the run when None.

    Returns:
        max |Δq| [rad] in the window, NaN when the window holds no sample.
    """
    t_end = float(traj.t[-1]) if t_end is None else t_end
    mask = (traj.t >= t_start) & (traj.t <= t_end)
    if not np.any(mask):
        return float("nan")
    return float(np.max(np.abs(traj.q[mask] - traj.q_d[mask])))


def max_error_per_second(traj: _Trajectory) -> FloatArray:
    """Largest |Δq| [rad] in each whole second [k, k+1) of simulated time.

    Args:
        traj: A single-robot trajectory.

    Returns:
        Array of length ceil(duration).
    """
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
    """
    times = np.asarray(cycle_times, dtype=float)
    times = times[np.isfinite(times)]
    outside = int(np.sum((times <= period - overrun) | (times >= period + overrun)))  # eq. (19)
    tail = times[-last:]
    dev = float(np.max(np.abs(tail - period)) / period) if len(tail) else float("nan")
    return CycleStatistics(times, period, overrun, outside, dev, min(last, len(times)))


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
    """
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
    robot: Robot, traj: _Trajectory, kp: ArrayLike, kv: ArrayLike, alpha: float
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
    """
    dq, ddq = tracking_errors(traj)
    return lyapunov_v(robot, traj.q, dq, ddq, kp, kv, alpha)


@dataclass(frozen=True)
class ImpactLyapunov:
    """V just after each impact and its per-cycle contraction (eq. (31)).

    Attributes:
        t: Impact times t_si [s].
        v_post: V(t_si⁺) [J].
        contraction: V(t_si⁺) / V(t_s(i−1)⁺) for i ≥ 2 (the c12 of eq. (31) when c13 = 0).
    """

    t: FloatArray
    v_post: FloatArray
    contraction: FloatArray

    def geometric_mean_contraction(self, skip: int = 0) -> float:
        """Geometric mean of the contraction ratios after the first ``skip`` cycles."""
        c = self.contraction[skip:]
        c = c[np.isfinite(c) & (c > 0)]
        return float(np.exp(np.mean(np.log(c)))) if len(c) else float("nan")


def lyapunov_at_impacts(
    robot: Robot,
    traj: _Trajectory,
    reference: _Reference,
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
    """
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


def feedforward_from_log(traj: _Trajectory, kp: ArrayLike, kv: ArrayLike) -> FloatArray:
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


def desired_torque(robot: Robot, traj: _Trajectory, reference: _Reference) -> FloatArray:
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
    traj: _Trajectory,
    reference: _Reference,
    kp: ArrayLike,
    kv: ArrayLike,
    alpha: float,
    beta: float,
) -> FloatArray:
    """V2(t) of eq. (34) along a run of the repetitive controller.

    V2(t) = V(t) + 1/(2β) ∫_t^{t+T_i} ‖Δu_p‖² dτ, with Δu = u − u_d the error of the
    applied feedforward (recovered from the log by :func:`feedforward_from_log`) and
    ``‖·‖`` the paper's squared norm. Interpretation (documented deviation): the
    integral runs over the logged feedforward actually applied in the next T_i
    seconds of the run — the cycle in force at each instant plays the role of the
    paper's p(t) — and near the end of the run, where fewer than T_i seconds remain,
    over what remains. The paper's second integral term, constant within a cycle,
    is omitted: it does not change the per-cycle decrease that V2 is used to show.

    Args:
        robot: The robot.
        traj: A single-robot trajectory.
        reference: The reference motion.
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].
        alpha: α [1/s].
        beta: Learning gain β of eq. (33) [N·m·s/rad].

    Returns:
        V2 [J], (N,).
    """
    v = lyapunov_v_trajectory(robot, traj, kp, kv, alpha)
    du = feedforward_from_log(traj, kp, kv) - desired_torque(robot, traj, reference)
    t = traj.t
    power = np.sum(du * du, axis=1)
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
    return v + (end - cum) / (2.0 * beta)
