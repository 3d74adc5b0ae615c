"""The tip path in its plane of motion with the surface's trace (Fig. 6 style)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from impactpb.errors import InputError
from impactpb.viz.plots.style import ACTUAL, DESIRED, DPI, IMPACT, SURFACE

FloatArray = npt.NDArray[np.float64]
Plane = tuple[FloatArray, FloatArray, FloatArray]
"""``(origin, e1, e2)`` of a plot plane (see :func:`plane_axes`)."""
Limits = tuple[float, float]

__all__ = ["plane_axes", "plot_tip_path"]


def plane_axes(points: npt.ArrayLike, gravity: npt.ArrayLike | None = None
               ) -> tuple[FloatArray, FloatArray, FloatArray, tuple[str, str]]:
    """The plane of motion of a tip trace and two in-plane axes to plot it on.

    The plane's normal is the smallest principal axis of the points. When it is (within
    ~11°) a world axis, the plot uses the other two world axes (x-y for a normal along z, as
    in the paper's Fig. 6). Otherwise the vertical plot axis is the in-plane component of
    ``-gravity`` (or the second principal axis) and the horizontal one completes the frame.

    Args:
        points: Tip positions (P, 3) [m].
        gravity: Gravity (3,) [m/s²], to orient a tilted plane.

    Returns:
        ``(origin (3,), e1 (3,), e2 (3,), (label1, label2))``: a point on the plane and the
        unit plot axes; a point x is drawn at ``((x − origin)·e1, (x − origin)·e2)``. For
        world-axis planes the origin's in-plane coordinates are zero, so the plot shows
        world coordinates.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        raise InputError("tip path: no finite tip positions")
    mean = pts.mean(axis=0)
    if len(pts) >= 3:
        _, s, vt = np.linalg.svd(pts - mean, full_matrices=False)
        normal = vt[2] if s[1] > 1e-12 else np.array([0.0, 0.0, 1.0])
        second = vt[1]
    else:
        normal, second = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    k = int(np.argmax(np.abs(normal)))
    if abs(normal[k]) > 0.98:
        i, j = [(1, 2), (0, 2), (0, 1)][k]
        names = "xyz"
        origin = np.zeros(3)
        origin[k] = mean[k]
        return origin, np.eye(3)[i], np.eye(3)[j], (f"${names[i]}$ [m]", f"${names[j]}$ [m]")
    up = None
    if gravity is not None and np.linalg.norm(gravity) > 0:
        g = -np.asarray(gravity, dtype=float) / np.linalg.norm(gravity)
        up = g - normal * float(normal @ g)
    if up is None or np.linalg.norm(up) < 0.2:
        up = second - normal * float(normal @ second)
    e2 = up / np.linalg.norm(up)
    e1 = np.cross(e2, normal)
    return mean, e1, e2, ("in-plane horizontal [m]", "in-plane vertical [m]")


def plot_tip_path(
    tip: npt.ArrayLike,
    tip_d: npt.ArrayLike | None = None,
    surface: Any = None,
    impact_points: npt.ArrayLike | None = None,
    gravity: npt.ArrayLike | None = None,
    title: str | None = None,
    grid_points: int = 300,
) -> Figure:
    """The tip path in its plane of motion with the surface's trace (Fig. 6 style).

    The surface is drawn as its cross-section with the plane of motion: the zero level of
    ``surface.distance`` on a grid (a line for a plane), with the solid side (f < 0) shaded,
    so every surface type (and :class:`~impactpb.surfaces.FromFunction`) is drawn.

    Args:
        tip: Actual tip positions x = f(q) (N, 3) [m].
        tip_d: Desired tip positions x_d = f(q_d) (N, 3) [m], or None.
        surface: Anything with ``distance(x)`` on (..., 3) points, or None.
        impact_points: Tip positions at the impacts (K, 3) [m] (NaN rows ignored).
        gravity: Gravity (3,) [m/s²], to orient a tilted plane of motion.
        title: Figure title.
        grid_points: Resolution of the surface's cross-section (per axis).

    Returns:
        One axis with equal scales.
    """
    x, xd, imp = _check_tip_arrays(tip, tip_d, impact_points)
    origin, e1, e2, labels = plane_axes(x, gravity)
    plane = (origin, e1, e2)
    actual = _project(x, plane)
    desired = None if xd is None else _project(xd, plane)
    lim_u, lim_w, height = _equal_scale_limits(actual, desired)
    fig = Figure(figsize=(6.8, height), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    handles: list[Any] = []
    if surface is not None:
        handles.append(_draw_surface_trace(ax, surface, plane, lim_u, lim_w, grid_points))
    handles += _draw_paths(ax, actual, desired)
    if imp is not None and len(imp):
        iu, iw = _project(imp[np.all(np.isfinite(imp), axis=1)], plane)
        handles.append(ax.scatter(iu, iw, s=16, color=IMPACT, zorder=5, label="impacts"))
    ax.set_xlim(*lim_u)
    ax.set_ylim(*lim_w)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, loc="best", fontsize="small")
    ax.set_title(title or "Tip path in the plane of motion")
    return fig


def _check_tip_arrays(tip: npt.ArrayLike, tip_d: npt.ArrayLike | None,
                      impact_points: npt.ArrayLike | None
                      ) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
    """The actual (N, 3), desired (N, 3) and impact (K, 3) tip positions [m] as arrays."""
    x = np.asarray(tip, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        raise InputError(f"tip: expected tip positions of shape (N, 3) [m], got {x.shape}")
    xd = None if tip_d is None else np.asarray(tip_d, dtype=float)
    if xd is not None and (xd.ndim != 2 or xd.shape[1] != 3):
        raise InputError(f"tip_d: expected shape (N, 3) [m], got {xd.shape}")
    imp = None if impact_points is None else np.asarray(impact_points, dtype=float).reshape(-1, 3)
    return x, xd, imp


def _project(p: FloatArray, plane: Plane) -> tuple[FloatArray, FloatArray]:
    """Plot coordinates ``((p − origin)·e1, (p − origin)·e2)`` of points (P, 3) [m]."""
    origin, e1, e2 = plane
    d = p - origin
    return d @ e1, d @ e2


def _equal_scale_limits(actual: tuple[FloatArray, FloatArray],
                        desired: tuple[FloatArray, FloatArray] | None
                        ) -> tuple[Limits, Limits, float]:
    """Axis limits with equal scales around the paths, and the figure height [in].

    The limits are padded and kept from being too elongated (the axes box takes their
    shape); the height follows their aspect ratio within [3.6, 7.5] in.
    """
    paths = [actual] if desired is None else [actual, desired]
    uu = np.concatenate([u for u, _ in paths])
    ww = np.concatenate([w for _, w in paths])
    uu, ww = uu[np.isfinite(uu)], ww[np.isfinite(ww)]
    span = max(float(np.ptp(uu)), float(np.ptp(ww)), 0.02)
    half_u = max(float(np.ptp(uu)), 0.6 * span) / 2.0 + 0.12 * span
    half_w = max(float(np.ptp(ww)), 0.6 * span) / 2.0 + 0.12 * span
    mid_u = (float(uu.min()) + float(uu.max())) / 2.0
    mid_w = (float(ww.min()) + float(ww.max())) / 2.0
    lim_u = (mid_u - half_u, mid_u + half_u)
    lim_w = (mid_w - half_w, mid_w + half_w)
    height = min(max(5.6 * half_w / half_u + 1.2, 3.6), 7.5)
    return lim_u, lim_w, height


def _draw_surface_trace(ax: Axes, surface: Any, plane: Plane, lim_u: Limits, lim_w: Limits,
                        grid_points: int) -> Line2D:
    """The zero level of ``surface.distance`` on the plot plane, solid side (f < 0) shaded.

    Returns:
        The legend handle of the surface.
    """
    origin, e1, e2 = plane
    gu = np.linspace(*lim_u, grid_points)
    gw = np.linspace(*lim_w, grid_points)
    mu, mw = np.meshgrid(gu, gw)
    pts = origin + mu[..., None] * e1 + mw[..., None] * e2
    f = np.asarray(surface.distance(pts), dtype=float).reshape(mu.shape)
    if np.any(f < 0):
        ax.contourf(mu, mw, f, levels=[-np.inf, 0.0], colors=[SURFACE], alpha=0.18)
    if np.nanmin(f) < 0 < np.nanmax(f):
        ax.contour(mu, mw, f, levels=[0.0], colors=[SURFACE], linewidths=2.0)
    return Line2D([], [], color=SURFACE, linewidth=2.0,
                  label="surface $f_{wall}(x) = 0$ (solid side shaded)")


def _draw_paths(ax: Axes, actual: tuple[FloatArray, FloatArray],
                desired: tuple[FloatArray, FloatArray] | None) -> list[Any]:
    """The desired path (dashed), the actual path and its start; their legend handles."""
    handles: list[Any] = []
    if desired is not None:
        handles += ax.plot(*desired, color=DESIRED, linewidth=1.6, linestyle="--",
                           label="desired $x_d = f(q_d)$", zorder=3)
    u, w = actual
    handles += ax.plot(u, w, color=ACTUAL, linewidth=0.9, alpha=0.85, label="actual $x = f(q)$",
                       zorder=2)
    handles += ax.plot(u[0], w[0], marker="o", color=ACTUAL, markersize=5, linestyle="none",
                       zorder=4, label="start")
    return handles
