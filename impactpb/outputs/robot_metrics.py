"""The metrics of one robot's trajectory, and the worst case over a batch of robots.

Per robot: impacts and cycle times against assumption (19), tracking errors Δq [rad]
(per second, final, over the last 5 s), the minimum signed distance [m] and the largest
kinetic energy gain at an impact [J] (≤ 0 by eq. (7)); with the robot, the peak |q̇| and
|τ| per joint as fractions of the URDF's velocity and effort limits (``limits``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

__all__ = ["LAST_WINDOW", "limit_fractions", "robot_metrics", "worst_case"]

LAST_WINDOW = 5.0
"""Length of the final window of ``max_abs_dq_last_5s`` [s]."""


def _finite(values: Any) -> np.ndarray[Any, Any]:
    """The finite entries of ``values`` as floats."""
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def _error_metrics(traj: Any) -> dict[str, Any]:
    """Tracking errors Δq = q − q_d [rad], Δq̇ [rad/s]; None without a reference."""
    from impactpb import analysis

    t = np.asarray(traj.t, dtype=float)
    q_d = np.asarray(traj.q_d, dtype=float)
    if not (t.size > 0 and bool(np.all(np.isfinite(q_d))) and q_d.size > 0):
        return {"max_abs_dq_per_second": None, "final_error": None, "max_abs_dq_last_5s": None}
    dq = np.asarray(traj.q, dtype=float) - q_d
    ddq = np.asarray(traj.v, dtype=float) - np.asarray(traj.v_d, dtype=float)
    return {
        "max_abs_dq_per_second": analysis.max_error_per_second(traj),
        "final_error": {
            "dq": dq[-1],
            "ddq": ddq[-1],
            "max_abs_dq": float(np.max(np.abs(dq[-1]))),
        },
        "max_abs_dq_last_5s": analysis.max_abs_error(traj, float(t[-1]) - LAST_WINDOW),
    }


def _energy_gain_at_impact(traj: Any, robot: Robot | None, impacts: int) -> float | None:
    """The largest KE⁺ − KE⁻ over the impacts [J] (≤ 0 by eq. (7)); None without impacts.

    From the logged impact energies when the trajectory has them, else from ``robot``
    (None when neither is available).
    """
    if not impacts:
        return None
    ke_pre_log = getattr(traj, "impact_ke_pre", None)
    ke_post_log = getattr(traj, "impact_ke_post", None)
    if ke_pre_log is not None and ke_post_log is not None:
        ke_pre = np.asarray(ke_pre_log, dtype=float)[:impacts]
        ke_post = np.asarray(ke_post_log, dtype=float)[:impacts]
        return float(np.max(ke_post - ke_pre))
    if robot is None:
        return None
    iq = np.asarray(traj.impact_q, dtype=float)[:impacts]
    pre = np.asarray(traj.impact_v_pre, dtype=float)[:impacts]
    post = np.asarray(traj.impact_v_post, dtype=float)[:impacts]
    ke_pre = np.atleast_1d(robot.kinetic_energy(iq, pre))
    ke_post = np.atleast_1d(robot.kinetic_energy(iq, post))
    return float(np.max(ke_post - ke_pre))


def robot_metrics(
    traj: Any, robot: Robot | None, period: float | None, overrun: float | None
) -> dict[str, Any]:
    """Metrics of one robot's trajectory (a single-robot Trajectory).

    Args:
        traj: The (possibly partial) single-robot trajectory.
        robot: The robot, for the impact energies when the log has none; None skips them.
        period: Reference period T_d [s], for the assumption (19) check; None skips it.
        overrun: Reference overrun T_s [s].

    Returns:
        The per-robot keys of metrics.json (numpy values, not yet JSON-ready), with the
        logged ``failure`` (time [s] and cause) or None.
    """
    from impactpb import analysis

    impact_t = _finite(traj.impact_t)
    cycle_times = _finite(traj.cycle_times)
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
    out.update(_error_metrics(traj))
    sdf = np.asarray(traj.sdf, dtype=float)
    out["min_signed_distance"] = float(np.nanmin(sdf)) if sdf.size else None
    out["max_energy_gain_at_impact"] = _energy_gain_at_impact(traj, robot, int(impact_t.size))
    if robot is not None and hasattr(robot, "velocity_limits"):
        out["limits"] = limit_fractions(traj, robot)
    return out


def limit_fractions(traj: Any, robot: Robot) -> dict[str, Any]:
    """Per joint, the peak |q̇| [rad/s] and |τ| [N·m] of a run and their fraction of the limits.

    ``{"velocity": {"limit", "peak", "fraction"}, "effort": {...}, "exceeded": [...]}``;
    a fraction is None where the URDF gives no limit; ``exceeded`` lists
    ``"<joint> velocity 9.3 rad/s > 3.2"`` lines (empty when every limit holds).
    """
    out: dict[str, Any] = {"exceeded": []}
    for kind, values, limits, unit in (
        ("velocity", traj.v, robot.velocity_limits, "rad/s"),
        ("effort", traj.tau, robot.effort_limits, "N·m"),
    ):
        a = np.abs(np.asarray(values, dtype=float))
        peak = np.nanmax(a, axis=0) if a.size and np.isfinite(a).any() else np.zeros(robot.n)
        lim = np.asarray(limits, dtype=float)
        frac = [float(p / m) if math.isfinite(m) else None for p, m in zip(peak, lim)]
        out[kind] = {"limit": [float(m) if math.isfinite(m) else None for m in lim],
                     "peak": peak, "fraction": frac}
        for name, p, m, f in zip(robot.joint_names, peak, lim, frac):
            if f is not None and f > 1.0:
                out["exceeded"].append(f"{name} {kind} {p:.3g} {unit} > {m:g}")
    return out


def worst_case(per_robot: list[dict[str, Any]]) -> dict[str, Any]:
    """Worst case over a batch of per-robot metrics (JSON-ready, undefined values None)."""

    def values(key: str, sub: str | None = None) -> list[float]:
        out = []
        for m in per_robot:
            x = m.get(key)
            if sub is not None and isinstance(x, Mapping):
                x = x.get(sub)
            if isinstance(x, (int, float)) and math.isfinite(float(x)):
                out.append(float(x))
        return out

    def agg(fn: Callable[[list[float]], float], xs: list[float]) -> float | None:
        return float(fn(xs)) if xs else None

    def count(fn: Callable[[list[float]], float], xs: list[float]) -> int | None:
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
