"""V2 of eq. (34) with both of its integrals: per cycle start, and along a run.

V2 of eq. (34) adds to V (21) two integrals of the feedforward error Δu = u − u_d,
weighed ``½ Δuᵀ β⁻¹ Δu`` (``1/(2β) ‖Δu‖²`` for the paper's scalar β)::

    V2(t) = V(t) + 1/(2β) ∫_t^{t+T_i} ‖Δu_p‖² + 1/(2β) ∫_{t_s(i−1)}^{t_s(i−1)+Td+Ts} ‖Δu_p‖²

where ``p(τ)`` is the *earliest* cycle (from the current one on) that reaches the phase
of ``τ``. At the start of cycle ``c`` (``t = t_s(c−1)⁺``) this module evaluates

* ``applied`` = ½ ∫₀^{T_c} Δu_cᵀ β⁻¹ Δu_c dσ, the feedforward cycle ``c`` applies (the
  first integral: the next T_c seconds of the run are cycle ``c``);
* ``stored`` = ½ ∫₀^{Td+Ts} Δuᵀ β⁻¹ Δu dσ over the *stored memory* at that instant (the
  second integral). The memory at a phase σ is not observable in a model-free log, but it
  does not change until a cycle reaches σ (the literal law (33), the causal update, the
  Q-filter and the leakage all touch only the stretch a cycle covers), and the first cycle
  ``p ≥ c`` that reaches σ applies it there: so the memory at σ is read off the log as the
  feedforward cycle ``p`` applied at σ, exactly the paper's ``p(t)``. Where no later
  cycle of the log reaches σ (the end of the log), the value last applied there by an
  earlier cycle stands in (it lacks that cycle's own increment, unknown to a model-free
  reading); where no cycle ever reached σ the memory is 0 (``u_0 = 0``).

The feedforward applied is recovered at the control ticks from the logged torque
(:func:`~impactpb.analysis.feedforward.feedforward_from_log`), so it is wrong where the
torque was saturated (``controller.torque_limit``). Phases are sampled on the grid
``k·dt`` of the control period ``dt`` over ``[0, Td + Ts]`` (as the memory stores them).

Quadrature (second order in ``dt``): a cycle's ticks are interpolated linearly onto the
grid, and *extrapolated* linearly from its first (last) two ticks onto the grid points
between the impact and its first tick (its last tick and its end); the integrals are
trapezoid sums over the grid points, plus the partial cell from the last grid point to
the end of the range (``T_c``, or ``Td + Ts``). Both choices matter at the ends of a
cycle, where the learned feedforward is steep just after the impact and the first tick
falls anywhere in ``(0, dt]`` after it: holding the first tick's value back to phase 0
and weighing grid point 0 by a whole ``dt`` would be a first-order error, of order
``dt · |u'| · |Δu|`` per cycle end, that changes from cycle to cycle with the tick's
offset from the impact; at 1 kHz on the paper run it is as large as V2's decrease per
cycle (README, "Stability quantities").

:func:`feedforward_terms` gives both integrals per cycle; :func:`lyapunov_v2` gives V2(t)
at every log row (the first integral over the logged feedforward of the next T_i seconds,
the second, constant within a cycle, from :func:`feedforward_terms`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from impactpb.analysis.feedforward import feedforward_from_log
from impactpb.analysis.lyapunov import gain_matrix, lyapunov_v_trajectory
from impactpb.analysis.protocols import (
    FloatArray,
    ReferenceLike,
    TrajectoryLike,
    require_single,
)
from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

__all__ = ["FeedforwardTerms", "feedforward_terms", "inverse_beta", "lyapunov_v2", "tick_mask"]

_TICK = 0  # impactpb.sim.trajectory.ROW_TICK


def tick_mask(traj: Any) -> np.ndarray[Any, np.dtype[np.bool_]]:
    """The control-tick rows of a log (every row when it has no ``kind``)."""
    kind = getattr(traj, "kind", None)
    if kind is None:
        return np.ones(len(traj.t), dtype=bool)
    return np.asarray(kind) == _TICK


def inverse_beta(beta: ArrayLike, n: int) -> FloatArray:
    """β⁻¹ as an (n, n) matrix, for the weight ``Δuᵀ β⁻¹ Δu`` of (34).

    Raises:
        ConfigError: β is not positive definite (field ``controller.beta``): V2 needs β > 0.
    """
    b = gain_matrix(beta, n)
    sym = 0.5 * (b + b.T)
    if not np.all(np.isfinite(sym)) or np.min(np.linalg.eigvalsh(sym)) <= 0.0:
        raise ConfigError("controller.beta", "V2 of eq. (34) needs a positive definite "
                          f"learning gain β, got {np.asarray(beta).tolist()}")
    return np.asarray(np.linalg.inv(b), dtype=np.float64)


@dataclass(frozen=True)
class FeedforwardTerms:
    """Per cycle ``c = 1 … C`` (the last one may be unfinished): the integrals of (34).

    Attributes:
        starts: Cycle start times t_s(c−1) [s] (C,), t_s0 = 0.
        reach: Phase each cycle reached [s] (C,): T_c, or what the log holds of the last.
        complete: Whether the cycle ended with an impact (C,).
        applied: ½ ∫₀^{T_c} Δuᵀ β⁻¹ Δu [J] of the feedforward cycle c applied (C,).
        stored: ½ ∫₀^{Td+Ts} Δuᵀ β⁻¹ Δu [J] of the stored memory at t_s(c−1)⁺ (C,).
        peak: max_j,s |u_j(s)| [N·m] of the feedforward applied in the cycle (C,).
        peak_phase: Phase of that peak [s] (C,).
        peak_time: Time of that peak [s] (C,).
        desired_peak: max_j |u_d,j(s)| [N·m] over the cycle's phases (C,).
        dt: Grid spacing (the control period) [s].
    """

    starts: FloatArray
    reach: FloatArray
    complete: np.ndarray[Any, np.dtype[np.bool_]]
    applied: FloatArray
    stored: FloatArray
    peak: FloatArray
    peak_phase: FloatArray
    peak_time: FloatArray
    desired_peak: FloatArray
    dt: float


def _cycles(traj: TrajectoryLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Cycle starts (C,), ends (C,) [s] and whether each ended with an impact (as 0/1)."""
    impacts = np.asarray(traj.impact_t, dtype=float)
    impacts = impacts[np.isfinite(impacts)]
    t_end = float(traj.t[-1])
    starts = np.concatenate([[0.0], impacts])
    ends = np.concatenate([impacts, [t_end]])
    complete = np.concatenate([np.ones(len(impacts)), [0.0]])
    if t_end <= starts[-1]:  # the log ends at the last impact: no unfinished cycle
        starts, ends, complete = starts[:-1], ends[:-1], complete[:-1]
    return starts, ends, complete


def _grid_values(phase: FloatArray, u: FloatArray, grid: FloatArray) -> FloatArray:
    """The ticks' feedforward ``u`` (J, n) at ``phase`` (J,) (increasing) on ``grid``.

    Linear interpolation between the ticks and linear extrapolation from the two end ticks
    beyond them (module docstring); one tick gives its value everywhere, none gives 0.
    """
    if len(phase) == 0:
        return np.zeros((len(grid), u.shape[1]))
    out = np.stack([np.interp(grid, phase, u[:, j]) for j in range(u.shape[1])], axis=1)
    if len(phase) >= 2:
        for end, inner, side in ((0, 1, grid < phase[0]), (-1, -2, grid > phase[-1])):
            slope = (u[end] - u[inner]) / (phase[end] - phase[inner])
            out[side] = u[end] + (grid[side] - phase[end])[:, None] * slope
    return out


def _trapezoid_weights(grid: FloatArray, end: float) -> FloatArray:
    """Weights [s] of ∫₀^end f on ``grid`` (``k·dt``, increasing).

    The trapezoid rule over the grid points ``≤ end``, plus the partial cell to ``end`` at
    the last one's value; 0 beyond ``end``. Exact for constants; second order for smooth f.
    """
    w = np.zeros(len(grid))
    last = int(np.searchsorted(grid, end + 1e-12, side="right")) - 1
    if last < 0:
        return w
    if last > 0:
        cells = np.diff(grid[: last + 1])
        w[:last] += 0.5 * cells
        w[1 : last + 1] += 0.5 * cells
    w[last] += max(end - float(grid[last]), 0.0)
    return w


def _weighted(du: FloatArray, w: FloatArray) -> FloatArray:
    """½ Δuᵀ W Δu at every row of ``du`` (G, n)."""
    return np.asarray(0.5 * np.einsum("gi,ij,gj->g", du, w, du), dtype=np.float64)


def _control_period(t: FloatArray) -> float:
    """The median spacing of the tick times [s] (the control period)."""
    d = np.diff(t)
    d = d[d > 0.0]
    return float(np.median(d)) if d.size else float("nan")


def _stored_sums(power: FloatArray, masks: np.ndarray[Any, Any], zero: FloatArray,
                 weights: FloatArray) -> FloatArray:
    """The second integral: the memory's weight at each cycle start (module docstring).

    ``power`` (C, G): each cycle's weight on the grid; ``masks`` (C, G): the phases it
    reached; ``zero`` (G,): the weight of an empty memory (``½ u_dᵀ β⁻¹ u_d``);
    ``weights`` (G,): the quadrature weights of ``[0, Td + Ts]`` [s].
    """
    count = len(power)
    past = np.empty_like(power)
    cur = zero.copy()
    for c in range(count):  # the value last applied before cycle c (or the empty memory)
        past[c] = cur
        cur = np.where(masks[c], power[c], cur)
    out = np.empty(count)
    future = np.full(power.shape[1], np.nan)
    for c in range(count - 1, -1, -1):  # the earliest cycle from c on that reaches σ
        future = np.where(masks[c], power[c], future)
        out[c] = float(np.sum(np.where(np.isnan(future), past[c], future) * weights))
    return out


def feedforward_terms(
    robot: Robot,
    traj: TrajectoryLike,
    reference: ReferenceLike,
    kp: ArrayLike,
    kv: ArrayLike,
    beta: ArrayLike,
) -> FeedforwardTerms:
    """The integrals of V2 (34) and the feedforward's peak, per cycle (module docstring).

    Args:
        robot: The robot (inverse dynamics for u_d).
        traj: A single-robot trajectory.
        reference: The reference motion (its period Td and overrun Ts set the memory).
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].
        beta: Learning gain β of eq. (33) [N·m·s/rad]: scalar, (n,) or (n, n), positive.

    Returns:
        The per-cycle terms.

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
        ConfigError: β is not positive definite.
    """
    require_single(traj, "feedforward_terms")
    n = traj.q.shape[1]
    w = inverse_beta(beta, n)
    ticks = tick_mask(traj)
    t = np.asarray(traj.t, dtype=float)[ticks]
    u = feedforward_from_log(traj, kp, kv)[ticks]
    dt = _control_period(t)
    horizon = float(reference.period) + float(reference.overrun)
    grid = np.arange(int(np.floor(horizon / dt + 1e-9)) + 1, dtype=np.float64) * dt
    u_d = np.asarray(robot.inverse_dynamics(*reference.evaluate(grid)), dtype=np.float64)
    starts, ends, complete = _cycles(traj)
    count = len(starts)
    power = np.zeros((count, len(grid)))
    masks = np.zeros((count, len(grid)), dtype=bool)
    weights = np.zeros((count, len(grid)))
    peak, peak_phase, peak_time, desired_peak = (np.full(count, np.nan) for _ in range(4))
    cycle = np.searchsorted(starts, t, side="left") - 1  # a tick at t_si is still cycle i
    for c in range(count):
        rows = np.flatnonzero(cycle == c)
        phase = t[rows] - starts[c]
        reach = min(ends[c] - starts[c], horizon)
        masks[c] = grid <= reach + 1e-12
        weights[c] = _trapezoid_weights(grid, reach)
        power[c] = _weighted(_grid_values(phase, u[rows], grid) - u_d, w)
        if rows.size:
            k = int(np.argmax(np.max(np.abs(u[rows]), axis=1)))
            peak[c] = float(np.max(np.abs(u[rows[k]])))
            peak_phase[c], peak_time[c] = float(phase[k]), float(t[rows[k]])
        desired_peak[c] = float(np.max(np.abs(u_d[masks[c]]))) if masks[c].any() else np.nan
    applied = np.sum(np.where(masks, power, 0.0) * weights, axis=1)
    stored = _stored_sums(power, masks, _weighted(-u_d, w), _trapezoid_weights(grid, horizon))
    return FeedforwardTerms(starts, ends - starts, complete.astype(bool), applied, stored,
                            peak, peak_phase, peak_time, desired_peak, dt)


def cycle_of_rows(traj: TrajectoryLike, starts: FloatArray) -> np.ndarray[Any, Any]:
    """The 0-based cycle of each log row, for cycles starting at ``starts`` [s] (sorted).

    A row at a start belongs to the cycle it starts, except an impact's pre row, which
    ends the earlier one; indices are clipped to ``[0, len(starts) − 1]``.
    """
    t = np.asarray(traj.t, dtype=float)
    idx = np.searchsorted(starts, t, side="right") - 1
    kind = getattr(traj, "kind", None)
    if kind is not None:
        pre = np.asarray(kind) == 1  # impactpb.sim.trajectory.ROW_IMPACT_PRE
        idx = np.where(pre, np.searchsorted(starts, t, side="left") - 1, idx)
    return np.clip(idx, 0, len(starts) - 1)


def _first_integral(traj: TrajectoryLike, power: FloatArray, period: float) -> FloatArray:
    """½ ∫_t^{t+T_i} Δuᵀ β⁻¹ Δu dτ over the logged rows (what remains near the end) [J]."""
    t = np.asarray(traj.t, dtype=float)
    # cumulative trapezoid (rows at one instant, pre/post event, add nothing)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    impacts = np.asarray(traj.impact_t, dtype=float)
    impacts = impacts[np.isfinite(impacts)]
    starts = np.concatenate([[0.0], impacts])
    idx = np.searchsorted(starts, t, side="right") - 1
    lengths = np.diff(np.concatenate([starts, [np.inf]]))
    window = np.where(np.isfinite(lengths[idx]), lengths[idx], period)
    end = np.interp(np.minimum(t + window, t[-1]), t, cum)
    return np.asarray(end - cum, dtype=np.float64)


def lyapunov_v2(
    robot: Robot,
    traj: TrajectoryLike,
    reference: ReferenceLike,
    kp: ArrayLike,
    kv: ArrayLike,
    alpha: float,
    beta: ArrayLike,
) -> FloatArray:
    """V2(t) of eq. (34), both integrals, at every log row of a repetitive-controller run.

    V2(t) = V(t) + ½ ∫_t^{t+T_i} Δuᵀ β⁻¹ Δu dτ + ½ ∫₀^{Td+Ts} Δuᵀ β⁻¹ Δu dσ. The first
    integral runs over the logged feedforward actually applied in the next T_i seconds (the
    cycle in force at each instant plays the paper's p(t); near the end of the run, over
    what remains; an event row applies the feedforward of the tick before it, whose torque
    it holds); the second over the stored memory at the start of the cycle in force
    (constant within the cycle; :func:`feedforward_terms`). ``½ Δuᵀ β⁻¹ Δu`` is
    ``1/(2β) ‖Δu‖²`` for the paper's scalar β.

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

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
        ConfigError: β is not positive definite.
    """
    require_single(traj, "lyapunov_v2")
    n = traj.q.shape[1]
    v = lyapunov_v_trajectory(robot, traj, kp, kv, alpha)
    phase = np.asarray(getattr(traj, "phase"), dtype=np.float64)
    u_d = np.asarray(robot.inverse_dynamics(*reference.evaluate(phase)), dtype=np.float64)
    # event rows hold the torque of the tick before, so they apply that tick's feedforward
    ticks = tick_mask(traj)
    held = np.maximum.accumulate(np.where(ticks, np.arange(len(ticks)), 0))
    du = feedforward_from_log(traj, kp, kv)[held] - u_d
    power = 2.0 * _weighted(du, inverse_beta(beta, n))  # Δuᵀ β⁻¹ Δu
    first = 0.5 * _first_integral(traj, power, float(reference.period))
    terms = feedforward_terms(robot, traj, reference, kp, kv, beta)
    if terms.starts.size == 0:  # a log of one instant
        return np.asarray(v + first, dtype=np.float64)
    second = terms.stored[cycle_of_rows(traj, terms.starts)]
    return np.asarray(v + first + second, dtype=np.float64)
