"""Matplotlib figures of a run, in the style of the paper's Figs. 5 and 6.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no global
state, no GUI backend: PNGs are rendered by Agg), so it is safe in scripts, tests and
threads. :func:`write_figures` writes the standard set for ``impactpb run``:

=========================  ===========================================================
``joint_tracking.png``     Fig. 5 (a)/(b) style: each joint q_j(t) and q_d,j(t) [rad],
                           impacts as vertical lines
``tracking_errors.png``    Δq = q − q_d [rad] and Δq̇ = q̇ − q̇_d [rad/s] over time
``tip_path.png``           Fig. 6 style: the tip path in the plane of motion, desired
                           x_d = f(q_d) and actual x = f(q), the surface's trace, impacts
``cycles.png``             per cycle i: max |Δq| (log), T_i against T_d with the
                           T_d ± T_s band of assumption (19), and V(t_si⁺) when given
``batch_summary.png``      batches only: median and 10-90 % band over the robots of
                           max_j |Δq_j|(t), max_j |Δq̇_j|(t) and T_i
=========================  ===========================================================

Arrays follow the trajectory layout (``t (N,)``, ``q (N, n)``, ``impact_t (K,)``; a batch
adds a leading robot axis and pads per-robot impact arrays with NaN).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from impactpb.errors import InputError

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "cycle_max_errors",
    "plot_batch_summary",
    "plot_cycles",
    "plot_joint_tracking",
    "plot_tip_path",
    "plot_tracking_errors",
    "plane_axes",
    "write_figures",
]

DPI = 120
"""Resolution of the written PNGs [dots per inch]."""

_ACTUAL = "#d62728"
_DESIRED = "#1f9e3a"
_IMPACT = "#7b2cbf"
_SURFACE = "#4a5a6a"
_JOINT_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                 "#bcbd22", "#7f7f7f"]


# ----------------------------------------------------------------------------- helpers


def _figure(n_rows: int, n_cols: int = 1, height: float = 2.2, width: float = 8.0,
            sharex: bool = True) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(width, max(2.8, height * n_rows)), dpi=DPI, layout="constrained")
    axes = fig.subplots(n_rows, n_cols, sharex=sharex, squeeze=False)
    return fig, [ax for row in axes for ax in row]


def _times(t: npt.ArrayLike) -> FloatArray:
    ts = np.asarray(t, dtype=float)
    if ts.ndim != 1 or ts.size < 2:
        raise InputError(f"t: expected a 1-D array of at least 2 sample times [s], got {ts.shape}")
    if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) < 0):
        raise InputError("t: sample times must be finite and non-decreasing")
    return ts


def _series(x: npt.ArrayLike | None, n_samples: int, name: str, n: int | None = None
            ) -> FloatArray:
    if x is None:
        raise InputError(f"{name}: required")
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n_samples or (n is not None and a.shape[1] != n):
        want = f"({n_samples}, {'n' if n is None else n})"
        raise InputError(f"{name}: expected shape {want}, got {np.asarray(x).shape}")
    return a


def _impact_times(impact_t: npt.ArrayLike | None) -> FloatArray:
    if impact_t is None:
        return np.zeros(0)
    a = np.asarray(impact_t, dtype=float).reshape(-1)
    return a[np.isfinite(a)]


def _mark_impacts(ax: Axes, impact_t: FloatArray, label: bool = False) -> None:
    """Thin vertical lines at the impact times (one collection, cheap for many impacts)."""
    if impact_t.size:
        ax.vlines(impact_t, 0, 1, transform=ax.get_xaxis_transform(), colors=_IMPACT,
                  linewidth=0.6, alpha=0.45, zorder=0, label="impact" if label else "_impact")


def _joint_labels(n: int, joint_names: Sequence[str] | None) -> list[str]:
    if joint_names is not None and len(joint_names) == n:
        return [f"joint {j + 1} ({joint_names[j]})" for j in range(n)]
    return [f"joint {j + 1}" for j in range(n)]


# ----------------------------------------------------------------------------- time series


def plot_joint_tracking(
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impact_t: npt.ArrayLike | None = None,
    joint_names: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Each joint's angle against the desired one (Fig. 5 style).

    Args:
        t: Sample times (N,) [s].
        q: Joint positions (N, n) [rad].
        q_d: Desired joint positions (N, n) [rad], or None.
        impact_t: Impact times (K,) [s] (NaN ignored), drawn as vertical lines.
        joint_names: Names of the n joints, shown in the axis labels.
        title: Figure title.

    Returns:
        One axis per joint, sharing the time axis.
    """
    ts = _times(t)
    qs = _series(q, ts.size, "q")
    n = qs.shape[1]
    qds = None if q_d is None else _series(q_d, ts.size, "q_d", n)
    impacts = _impact_times(impact_t)
    fig, axes = _figure(n)
    labels = _joint_labels(n, joint_names)
    for j, ax in enumerate(axes):
        _mark_impacts(ax, impacts, label=(j == 0))
        ax.plot(ts, qs[:, j], color=_ACTUAL, linewidth=1.1, label="actual $q$")
        if qds is not None:
            ax.plot(ts, qds[:, j], color=_DESIRED, linewidth=1.0, linestyle="--",
                    label="desired $q_d$")
        ax.set_ylabel(f"$q_{{{j + 1}}}$ [rad]")
        ax.set_title(labels[j], loc="left", fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small", ncol=3)
    axes[-1].set_xlabel("time $t$ [s]")
    axes[-1].set_xlim(ts[0], ts[-1])
    fig.suptitle(title or "Joint angles: actual and desired")
    return fig


def plot_tracking_errors(
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    q_d: npt.ArrayLike,
    v_d: npt.ArrayLike,
    impact_t: npt.ArrayLike | None = None,
    joint_names: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Tracking errors Δq = q − q_d and Δq̇ = q̇ − q̇_d of every joint over time.

    Args:
        t: Sample times (N,) [s].
        q: Joint positions (N, n) [rad].
        v: Joint velocities (N, n) [rad/s].
        q_d: Desired joint positions (N, n) [rad].
        v_d: Desired joint velocities (N, n) [rad/s].
        impact_t: Impact times (K,) [s], drawn as vertical lines.
        joint_names: Names of the joints (legend).
        title: Figure title.

    Returns:
        Two axes: Δq [rad] and Δq̇ [rad/s].
    """
    ts = _times(t)
    qs = _series(q, ts.size, "q")
    n = qs.shape[1]
    dq = qs - _series(q_d, ts.size, "q_d", n)
    ddq = _series(v, ts.size, "v", n) - _series(v_d, ts.size, "v_d", n)
    impacts = _impact_times(impact_t)
    fig, (ax_q, ax_v) = _figure(2, height=2.8)
    labels = _joint_labels(n, joint_names)
    for j in range(n):
        color = _JOINT_COLORS[j % len(_JOINT_COLORS)]
        ax_q.plot(ts, dq[:, j], color=color, linewidth=1.0, label=labels[j])
        ax_v.plot(ts, ddq[:, j], color=color, linewidth=1.0, label=labels[j])
    for ax in (ax_q, ax_v):
        _mark_impacts(ax, impacts)
        ax.axhline(0.0, color="black", linewidth=0.6)
        ax.grid(True, alpha=0.3)
    ax_q.set_ylabel(r"$\Delta q = q - q_d$ [rad]")
    ax_v.set_ylabel(r"$\Delta\dot q = \dot q - \dot q_d$ [rad/s]")
    ax_q.set_title("position error", loc="left", fontsize="small")
    ax_v.set_title("velocity error (jumps at the impacts)", loc="left", fontsize="small")
    ax_q.legend(loc="upper right", fontsize="small", ncol=min(n, 4))
    ax_v.set_xlabel("time $t$ [s]")
    ax_v.set_xlim(ts[0], ts[-1])
    fig.suptitle(title or "Tracking errors")
    return fig


# ----------------------------------------------------------------------------- tip path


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
    x = np.asarray(tip, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        raise InputError(f"tip: expected tip positions of shape (N, 3) [m], got {x.shape}")
    xd = None if tip_d is None else np.asarray(tip_d, dtype=float)
    if xd is not None and (xd.ndim != 2 or xd.shape[1] != 3):
        raise InputError(f"tip_d: expected shape (N, 3) [m], got {xd.shape}")
    imp = None if impact_points is None else np.asarray(impact_points, dtype=float).reshape(-1, 3)
    origin, e1, e2, (lab1, lab2) = plane_axes(x, gravity)

    def project(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = p - origin
        return d @ e1, d @ e2

    u, w = project(x)
    all_u, all_w = [u], [w]
    if xd is not None:
        ud, wd = project(xd)
        all_u.append(ud)
        all_w.append(wd)
    uu = np.concatenate(all_u)
    ww = np.concatenate(all_w)
    uu, ww = uu[np.isfinite(uu)], ww[np.isfinite(ww)]
    span = max(float(np.ptp(uu)), float(np.ptp(ww)), 0.02)
    # equal scales on limits that are not too elongated (the axes box takes their shape)
    half_u = max(float(np.ptp(uu)), 0.6 * span) / 2.0 + 0.12 * span
    half_w = max(float(np.ptp(ww)), 0.6 * span) / 2.0 + 0.12 * span
    mid_u = (float(uu.min()) + float(uu.max())) / 2.0
    mid_w = (float(ww.min()) + float(ww.max())) / 2.0
    lim_u = (mid_u - half_u, mid_u + half_u)
    lim_w = (mid_w - half_w, mid_w + half_w)
    height = min(max(5.6 * half_w / half_u + 1.2, 3.6), 7.5)
    fig = Figure(figsize=(6.8, height), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    handles: list[Any] = []
    if surface is not None:
        gu = np.linspace(*lim_u, grid_points)
        gw = np.linspace(*lim_w, grid_points)
        mu, mw = np.meshgrid(gu, gw)
        pts = origin + mu[..., None] * e1 + mw[..., None] * e2
        f = np.asarray(surface.distance(pts), dtype=float).reshape(mu.shape)
        if np.any(f < 0):
            ax.contourf(mu, mw, f, levels=[-np.inf, 0.0], colors=[_SURFACE], alpha=0.18)
        if np.nanmin(f) < 0 < np.nanmax(f):
            ax.contour(mu, mw, f, levels=[0.0], colors=[_SURFACE], linewidths=2.0)
        handles.append(Line2D([], [], color=_SURFACE, linewidth=2.0,
                              label="surface $f_{wall}(x) = 0$ (solid side shaded)"))
    if xd is not None:
        handles += ax.plot(ud, wd, color=_DESIRED, linewidth=1.6, linestyle="--",
                           label="desired $x_d = f(q_d)$", zorder=3)
    handles += ax.plot(u, w, color=_ACTUAL, linewidth=0.9, alpha=0.85, label="actual $x = f(q)$",
                       zorder=2)
    handles += ax.plot(u[0], w[0], marker="o", color=_ACTUAL, markersize=5, linestyle="none",
                       zorder=4, label="start")
    if imp is not None and len(imp):
        iu, iw = project(imp[np.all(np.isfinite(imp), axis=1)])
        handles.append(ax.scatter(iu, iw, s=16, color=_IMPACT, zorder=5, label="impacts"))
    ax.set_xlim(*lim_u)
    ax.set_ylim(*lim_w)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(lab1)
    ax.set_ylabel(lab2)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, loc="best", fontsize="small")
    ax.set_title(title or "Tip path in the plane of motion")
    return fig


# ----------------------------------------------------------------------------- cycles


def cycle_max_errors(t: npt.ArrayLike, q: npt.ArrayLike, q_d: npt.ArrayLike,
                     impact_t: npt.ArrayLike) -> FloatArray:
    """Largest |Δq_j| over the joints and the samples of each cycle.

    Cycle i runs from the impact t_s(i−1) to t_si (t_s0 = t[0]), so there is one value per
    impact.

    Args:
        t: Sample times (N,) [s].
        q: Joint positions (N, n) [rad].
        q_d: Desired joint positions (N, n) [rad].
        impact_t: Impact times (K,) [s] (NaN ignored).

    Returns:
        (K,) max |Δq| per cycle [rad] (NaN for a cycle without finite samples).
    """
    ts = _times(t)
    err = np.max(np.abs(_series(q, ts.size, "q") - _series(q_d, ts.size, "q_d")), axis=1)
    impacts = _impact_times(impact_t)
    bounds = np.concatenate([[ts[0]], impacts])
    out = np.full(impacts.size, np.nan)
    for i in range(impacts.size):
        lo, hi = np.searchsorted(ts, bounds[i], "left"), np.searchsorted(ts, bounds[i + 1], "right")
        window = err[lo:hi]
        window = window[np.isfinite(window)]
        if window.size:
            out[i] = float(np.max(window))
    return out


def _lyapunov_values(lyapunov: Any) -> FloatArray | None:
    if lyapunov is None:
        return None
    values = getattr(lyapunov, "v_post", lyapunov)
    return np.asarray(values, dtype=float).reshape(-1)


def plot_cycles(
    cycle_times: npt.ArrayLike,
    max_errors: npt.ArrayLike | None = None,
    td: float | None = None,
    ts: float | None = None,
    lyapunov: Any = None,
    title: str | None = None,
) -> Figure:
    """Per-cycle summary: max |Δq| (log), cycle time T_i vs T_d ± T_s, V(t_si⁺).

    Args:
        cycle_times: Cycle times T_i = t_si − t_s(i−1) (K,) [s].
        max_errors: max |Δq| of each cycle (K,) [rad] (:func:`cycle_max_errors`), or None.
        td: Desired period T_d [s], or None.
        ts: Overrun T_s [s]; with ``td`` the band T_d − T_s < T_i < T_d + T_s of assumption
            (19) is shaded.
        lyapunov: V(t_si⁺) (K,) [J], or an object with ``v_post`` (e.g.
            :class:`impactpb.analysis.ImpactLyapunov`), or None.
        title: Figure title.

    Returns:
        Two or three axes over the cycle index i = 1..K.
    """
    times = np.asarray(cycle_times, dtype=float).reshape(-1)
    errors = None if max_errors is None else np.asarray(max_errors, dtype=float).reshape(-1)
    v_post = _lyapunov_values(lyapunov)
    for name, arr in (("max_errors", errors), ("lyapunov", v_post)):
        if arr is not None and arr.size != times.size:
            raise InputError(f"{name}: expected one value per cycle ({times.size}), got {arr.size}")
    panels = ["time"] + (["error"] if errors is not None else []) + (
        ["lyapunov"] if v_post is not None else [])
    fig, axes = _figure(len(panels), height=2.4)
    idx = np.arange(1, times.size + 1)
    for name, ax in zip(panels, axes, strict=True):
        if name == "error":
            assert errors is not None
            ok = np.isfinite(errors) & (errors > 0)
            ax.semilogy(idx[ok], errors[ok], marker="o", markersize=3, color=_ACTUAL,
                        linewidth=1.0)
            ax.set_ylabel(r"max $|\Delta q|$ [rad]")
            ax.set_title("largest joint error in each cycle", loc="left", fontsize="small")
        elif name == "time":
            if td is not None:
                if ts is not None:
                    ax.axhspan(td - ts, td + ts, color=_DESIRED, alpha=0.12,
                               label=r"$T_d \pm T_s$ (assumption (19))")
                ax.axhline(td, color=_DESIRED, linestyle="--", linewidth=1.0, label="$T_d$")
            ax.plot(idx, times, marker="o", markersize=3, color=_IMPACT, linewidth=1.0,
                    label="$T_i$")
            ax.set_ylabel("cycle time $T_i$ [s]")
            ax.set_title("time between impacts", loc="left", fontsize="small")
            ax.legend(loc="best", fontsize="small")
        else:
            assert v_post is not None
            ok = np.isfinite(v_post) & (v_post > 0)
            ax.semilogy(idx[ok], v_post[ok], marker="o", markersize=3, color="#1f77b4",
                        linewidth=1.0)
            ax.set_ylabel(r"$V(t_{si}^+)$ [J]")
            ax.set_title("Lyapunov-like function (21) just after each impact", loc="left",
                         fontsize="small")
        ax.grid(True, alpha=0.3, which="both")
    axes[-1].set_xlabel("cycle $i$")
    axes[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    if times.size:
        axes[-1].set_xlim(0.5, times.size + 0.5)
    fig.suptitle(title or "Cycles")
    return fig


# ----------------------------------------------------------------------------- batches


def _band(values: FloatArray, lo: float = 10.0, hi: float = 90.0
          ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Median and percentile band over axis 0, ignoring NaN (columns of NaN stay NaN)."""
    out = np.full((3, values.shape[1]), np.nan)
    finite = np.isfinite(values)
    whole = np.all(finite, axis=0)  # the common case: np.percentile, vectorised (fast)
    if np.any(whole):
        out[:, whole] = np.percentile(values[:, whole], [50.0, lo, hi], axis=0)
    partial = np.any(finite, axis=0) & ~whole  # columns with failed robots: nanpercentile
    if np.any(partial):
        out[:, partial] = np.nanpercentile(values[:, partial], [50.0, lo, hi], axis=0)
    return out[0], out[1], out[2]


def plot_batch_summary(
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike,
    v: npt.ArrayLike | None = None,
    v_d: npt.ArrayLike | None = None,
    cycle_times: npt.ArrayLike | None = None,
    td: float | None = None,
    ts: float | None = None,
    title: str | None = None,
) -> Figure:
    """Spread of the tracking over the robots of a batch: median and 10-90 % band.

    Args:
        t: Sample times (N,) [s].
        q: Joint positions (B, N, n) [rad].
        q_d: Desired joint positions (B, N, n) [rad].
        v: Joint velocities (B, N, n) [rad/s], or None.
        v_d: Desired joint velocities (B, N, n) [rad/s], or None.
        cycle_times: Cycle times (B, K) [s], NaN-padded, or None.
        td: Desired period T_d [s] (cycle panel), or None.
        ts: Overrun T_s [s] (cycle panel band), or None.
        title: Figure title.

    Returns:
        Axes for max_j |Δq_j|(t), max_j |Δq̇_j|(t) (with velocities) and T_i (with cycle
        times).
    """
    tt = _times(t)
    qs = np.asarray(q, dtype=float)
    if qs.ndim != 3 or qs.shape[1] != tt.size:
        raise InputError(f"q: expected a batch (B, {tt.size}, n), got {qs.shape}")
    qds = np.asarray(q_d, dtype=float)
    if qds.shape != qs.shape:
        raise InputError(f"q_d: expected shape {qs.shape}, got {qds.shape}")
    batch = qs.shape[0]
    panels: list[tuple[str, FloatArray, str]] = [
        ("pos", np.max(np.abs(qs - qds), axis=2), r"max$_j |\Delta q_j|$ [rad]")]
    if v is not None and v_d is not None:
        vs, vds = np.asarray(v, dtype=float), np.asarray(v_d, dtype=float)
        if vs.shape != qs.shape or vds.shape != qs.shape:
            raise InputError(f"v, v_d: expected shape {qs.shape}, got {vs.shape}, {vds.shape}")
        panels.append(("vel", np.max(np.abs(vs - vds), axis=2),
                       r"max$_j |\Delta\dot q_j|$ [rad/s]"))
    cycles = None
    if cycle_times is not None:
        cycles = np.asarray(cycle_times, dtype=float)
        cycles = cycles.reshape(batch, -1) if cycles.size else np.zeros((batch, 0))
    fig = Figure(figsize=(8.0, 2.6 * (len(panels) + (cycles is not None)) + 0.4), dpi=DPI,
                 layout="constrained")
    axes = fig.subplots(len(panels) + (cycles is not None), 1, squeeze=False)[:, 0]
    for (_, values, label), ax in zip(panels, axes, strict=False):
        med, lo, hi = _band(np.maximum(values, 1e-16))
        ax.fill_between(tt, lo, hi, color=_ACTUAL, alpha=0.2, linewidth=0,
                        label="10-90 % of robots")
        ax.semilogy(tt, med, color=_ACTUAL, linewidth=1.0, label="median")
        ax.set_ylabel(label)
        ax.set_xlabel("time $t$ [s]")
        ax.set_xlim(tt[0], tt[-1])
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(loc="upper right", fontsize="small")
    if cycles is not None:
        ax = axes[-1]
        if cycles.shape[1]:
            med, lo, hi = _band(cycles)
            idx = np.arange(1, cycles.shape[1] + 1)
            ax.fill_between(idx, lo, hi, color=_IMPACT, alpha=0.2, linewidth=0,
                            label="10-90 % of robots")
            ax.plot(idx, med, marker="o", markersize=3, color=_IMPACT, linewidth=1.0,
                    label="median $T_i$")
        if td is not None:
            if ts is not None:
                ax.axhspan(td - ts, td + ts, color=_DESIRED, alpha=0.12, label=r"$T_d \pm T_s$")
            ax.axhline(td, color=_DESIRED, linestyle="--", linewidth=1.0, label="$T_d$")
        ax.set_xlabel("cycle $i$")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel("cycle time $T_i$ [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle(title or f"Batch of {batch} robots: spread of the tracking")
    return fig


# ----------------------------------------------------------------------------- writing


def _attr(obj: Any, name: str) -> FloatArray | None:
    value = getattr(obj, name, None)
    return None if value is None else np.asarray(value, dtype=float)


def _robot_slice(arr: FloatArray | None, b: int, batched: bool) -> FloatArray | None:
    if arr is None:
        return None
    return arr[b] if batched and arr.ndim >= 2 else arr


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, format="png", metadata={"Software": "impactpb"})
    return path


def write_figures(
    trajectory: Any,
    robot: Any,
    surface: Any,
    out_dir: str | Path,
    td: float | None = None,
    ts: float | None = None,
    lyapunov: Any = None,
    reference: Any = None,
) -> list[Path]:
    """Write the standard figures of a run as PNGs to ``out_dir/figures/``.

    Args:
        trajectory: A :class:`impactpb.sim.Trajectory` (``t``, ``q``, ``v``, ``q_d``,
            ``v_d``, ``impact_t``, ``impact_q``, ``cycle_times``), single or batch.
        robot: The robot (``tip_position`` batched; ``gravity``, ``joint_names`` if present).
        surface: The surface (``distance``), or None.
        out_dir: The run folder; figures go to its ``figures/`` subfolder (created).
        td: Desired period T_d [s]; default ``reference.period`` when a reference is given.
        ts: Overrun T_s [s]; default ``reference.overrun``.
        lyapunov: V(t_si⁺) per impact (K,) [J] or an object with ``v_post``, or None.
        reference: The reference (``period``, ``overrun``), or None.

    Returns:
        The PNG paths, in the order of the table in the module docstring (single-robot
        figures are those of robot 0 for a batch, followed by ``batch_summary.png``).
    """
    if reference is not None:
        td = float(reference.period) if td is None else td
        ts = float(reference.overrun) if ts is None else ts
    fig_dir = Path(out_dir) / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    t = np.asarray(trajectory.t, dtype=float)
    q = np.asarray(trajectory.q, dtype=float)
    batched = q.ndim == 3
    arrays = {name: _attr(trajectory, name) for name in
              ("v", "q_d", "v_d", "impact_t", "impact_q", "cycle_times")}
    names = getattr(robot, "joint_names", None)
    gravity = getattr(robot, "gravity", None)
    for key in ("q_d", "v_d"):  # a passive run logs its (missing) desired motion as NaN
        value = arrays[key]
        if value is not None and not np.any(np.isfinite(value)):
            arrays[key] = None
    b0 = {k: _robot_slice(a, 0, batched) for k, a in arrays.items()}
    q0 = q[0] if batched else q
    who = f" (robot 1 of {q.shape[0]})" if batched else ""
    written: list[Path] = []

    written.append(_save(plot_joint_tracking(t, q0, b0["q_d"], b0["impact_t"], names,
                                             title=f"Joint angles: actual and desired{who}"),
                         fig_dir / "joint_tracking.png"))
    if b0["q_d"] is not None and b0["v"] is not None and b0["v_d"] is not None:
        written.append(_save(plot_tracking_errors(t, q0, b0["v"], b0["q_d"], b0["v_d"],
                                                  b0["impact_t"], names,
                                                  title=f"Tracking errors{who}"),
                             fig_dir / "tracking_errors.png"))
    tip = np.asarray(robot.tip_position(q0), dtype=float)
    tip_d = None if b0["q_d"] is None else np.asarray(robot.tip_position(b0["q_d"]), dtype=float)
    impact_q = b0["impact_q"]
    impact_pts = None
    if impact_q is not None and impact_q.size:
        impact_q = impact_q[np.all(np.isfinite(impact_q), axis=-1)]
        impact_pts = np.asarray(robot.tip_position(impact_q), dtype=float).reshape(-1, 3) \
            if len(impact_q) else None
    written.append(_save(plot_tip_path(tip, tip_d, surface, impact_pts, gravity,
                                       title=f"Tip path in the plane of motion{who}"),
                         fig_dir / "tip_path.png"))
    cycle_times = b0["cycle_times"]
    if cycle_times is not None and b0["impact_t"] is not None:
        cycle_times = cycle_times[np.isfinite(cycle_times)]
        impacts = _impact_times(b0["impact_t"])
        if cycle_times.size and cycle_times.size == impacts.size:
            errors = None if b0["q_d"] is None else cycle_max_errors(t, q0, b0["q_d"], impacts)
            v_post = _lyapunov_values(lyapunov)
            if v_post is not None and batched and v_post.size != cycle_times.size:
                v_post = None
            written.append(_save(plot_cycles(cycle_times, errors, td, ts, v_post,
                                             title=f"Cycles{who}"),
                                 fig_dir / "cycles.png"))
    if batched and arrays["q_d"] is not None:
        written.append(_save(plot_batch_summary(t, q, arrays["q_d"], arrays["v"], arrays["v_d"],
                                                arrays["cycle_times"], td, ts),
                             fig_dir / "batch_summary.png"))
    return written
