"""Points of a run in the robot's world frame: tips, impact points, the surface's region."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError
from impactpb.viz.scene.motion import finite_rows

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "configurations_at",
    "impact_points",
    "region_center",
    "region_size",
    "robot_gravity",
    "tip_positions",
]


def robot_gravity(robot: Any) -> FloatArray:
    """The robot's gravity (3,) [m/s²] (``robot.gravity``, else the Pinocchio model's)."""
    g = getattr(robot, "gravity", None)
    if g is None:
        g = robot.model.gravity.linear
    return np.asarray(g, dtype=float).reshape(3)


def tip_positions(robot: Any, q: FloatArray) -> FloatArray:
    """Tip positions of (..., n) joint positions, (..., 3) [m]."""
    flat = q.reshape(-1, q.shape[-1])
    x = np.asarray(robot.tip_position(flat), dtype=float).reshape(-1, 3)
    return x.reshape(q.shape[:-1] + (3,))


def configurations_at(t: FloatArray, q: FloatArray, times: npt.ArrayLike) -> FloatArray:
    """Joint positions (B, K, n) interpolated at ``times`` (K,) or (B, K) [s], NaN kept.

    Args:
        t: Sample times (N,) [s].
        q: Joint positions (B, N, n) [rad].
        times: Times to interpolate at [s]; NaN entries (padding) give NaN rows.

    Raises:
        InputError: If ``times`` has neither shape.
    """
    batch, _, n = q.shape
    tk = np.asarray(times, dtype=float)
    if tk.ndim == 1:
        tk = np.broadcast_to(tk, (batch, tk.size))
    if tk.ndim != 2 or tk.shape[0] != batch:
        raise InputError(f"impact_t: expected (K,) or ({batch}, K) impact times [s], got "
                         f"{np.asarray(times).shape}")
    out = np.full(tk.shape + (n,), np.nan)
    for b in range(batch):
        ok = np.isfinite(tk[b])
        for j in range(n):
            out[b, ok, j] = np.interp(tk[b, ok], t, q[b, :, j])
    return out


def impact_points(robot: Any, impacts: npt.ArrayLike | None, n: int, batch: int
                  ) -> list[FloatArray]:
    """Tip positions of the impact configurations, one (K_b, 3) array per robot [m].

    Args:
        robot: The robot (``tip_position``).
        impacts: Joint positions at the impacts (K, n) or (B, K, n) [rad] (NaN rows
            ignored), or None.
        n: Number of joints.
        batch: Number of robots B.

    Raises:
        InputError: If ``impacts`` has neither shape.
    """
    if impacts is None:
        return [np.zeros((0, 3)) for _ in range(batch)]
    imp = np.asarray(impacts, dtype=float)
    if imp.size == 0:
        return [np.zeros((0, 3)) for _ in range(batch)]
    if imp.shape[-1] != n or imp.ndim not in (2, 3) or (imp.ndim == 3 and imp.shape[0] != batch):
        raise InputError(
            f"impacts: expected impact configurations (K, {n}) or ({batch}, K, {n}) "
            f"(Trajectory.impact_q, NaN rows ignored), got {imp.shape}"
        )
    per_robot = [imp] if imp.ndim == 2 else list(imp)
    out = []
    for qi in per_robot:
        qi = finite_rows(qi)
        out.append(tip_positions(robot, qi) if len(qi) else np.zeros((0, 3)))
    return out


def region_center(points: FloatArray, default: FloatArray) -> FloatArray:
    """Mean of the finite points (P, 3) [m], or ``default`` without any."""
    pts = finite_rows(points)
    return np.asarray(pts.mean(axis=0)) if len(pts) else default


def region_size(points: FloatArray, radius: float) -> float:
    """Size of the region a surface is drawn over [m]: 1.3 × the points' largest extent.

    At least half the scene ``radius`` and 0.1 m; ``2 × radius`` for fewer than 2 points.
    """
    pts = finite_rows(points)
    if len(pts) < 2:
        return 2.0 * radius
    extent = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    return max(1.3 * extent, 0.5 * radius, 0.1)
