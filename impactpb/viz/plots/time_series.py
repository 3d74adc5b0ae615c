"""Time-series figures of one robot: joint tracking (Fig. 5 style) and tracking errors.

The tracking-error figure can mark, in each cycle, the time at which the learned
feedforward peaks (:func:`impactpb.analysis.cycle_table`'s ``feedforward_peak_time``):
the spike of the feedforward just after each impact is where Δq̇ stays large.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from impactpb.viz.plots.inputs import check_series, check_times, impact_times, joint_kinds
from impactpb.viz.plots.style import (
    ACTUAL,
    DESIRED,
    JOINT_COLORS,
    joint_labels,
    mark_impacts,
    new_figure,
)

__all__ = ["MAX_PEAK_MARKS", "plot_joint_tracking", "plot_tracking_errors"]

#: Most cycles whose feedforward peaks the tracking-error figure marks; beyond, only the
#: largest peak is marked (thousands of lines would hide the errors).
MAX_PEAK_MARKS = 50


def plot_joint_tracking(
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impact_t: npt.ArrayLike | None = None,
    joint_names: Sequence[str] | None = None,
    title: str | None = None,
    prismatic: Sequence[bool] | None = None,
) -> Figure:
    """Each joint's angle against the desired one (Fig. 5 style).

    Args:
        t: Sample times (N,) [s].
        q: Joint positions (N, n) [rad].
        q_d: Desired joint positions (N, n) [rad], or None.
        impact_t: Impact times (K,) [s] (NaN ignored), drawn as vertical lines.
        joint_names: Names of the n joints, shown in the axis labels.
        title: Figure title.
        prismatic: Per joint, whether it is prismatic (its axis in [m]); None: all revolute.

    Returns:
        One axis per joint, sharing the time axis.
    """
    ts = check_times(t)
    qs = check_series(q, ts.size, "q")
    n = qs.shape[1]
    qds = None if q_d is None else check_series(q_d, ts.size, "q_d", n)
    impacts = impact_times(impact_t)
    fig, axes = new_figure(n)
    labels = joint_labels(n, joint_names)
    kinds = joint_kinds(prismatic, n)
    for j, ax in enumerate(axes):
        mark_impacts(ax, impacts, label=(j == 0))
        ax.plot(ts, qs[:, j], color=ACTUAL, linewidth=1.1, label="actual $q$")
        if qds is not None:
            ax.plot(ts, qds[:, j], color=DESIRED, linewidth=1.0, linestyle="--",
                    label="desired $q_d$")
        ax.set_ylabel(f"$q_{{{j + 1}}}$ [{'m' if kinds[j] else 'rad'}]")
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
    feedforward_peaks: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    units: tuple[str, str] = ("rad", "rad/s"),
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
        feedforward_peaks: ``(times [s], values [N·m])`` of the feedforward's peak in each
            cycle, marked on both axes (the largest named in the legend; only the largest
            beyond :data:`MAX_PEAK_MARKS` cycles), or None.
        units: The units of Δq and Δq̇ (an arm with prismatic joints: its
            :meth:`~impactpb.robot.Robot.joint_unit`, e.g. ``("rad (lift: m)", ...)``).

    Returns:
        Two axes: Δq and Δq̇, labelled in ``units``.
    """
    ts = check_times(t)
    qs = check_series(q, ts.size, "q")
    n = qs.shape[1]
    dq = qs - check_series(q_d, ts.size, "q_d", n)
    ddq = check_series(v, ts.size, "v", n) - check_series(v_d, ts.size, "v_d", n)
    impacts = impact_times(impact_t)
    fig, (ax_q, ax_v) = new_figure(2, height=2.8)
    labels = joint_labels(n, joint_names)
    for j in range(n):
        color = JOINT_COLORS[j % len(JOINT_COLORS)]
        ax_q.plot(ts, dq[:, j], color=color, linewidth=1.0, label=labels[j])
        ax_v.plot(ts, ddq[:, j], color=color, linewidth=1.0, label=labels[j])
    for ax in (ax_q, ax_v):
        mark_impacts(ax, impacts)
        ax.axhline(0.0, color="black", linewidth=0.6)
        ax.grid(True, alpha=0.3)
    ax_q.set_ylabel(r"$\Delta q = q - q_d$" + f" [{units[0]}]")
    ax_v.set_ylabel(r"$\Delta\dot q = \dot q - \dot q_d$" + f" [{units[1]}]")
    ax_q.set_title("position error", loc="left", fontsize="small")
    ax_v.set_title("velocity error (jumps at the impacts)", loc="left", fontsize="small")
    if feedforward_peaks is not None:
        _mark_feedforward_peaks(ax_q, ax_v, feedforward_peaks)
    ax_q.legend(loc="upper right", fontsize="small", ncol=min(n, 4))
    ax_v.set_xlabel("time $t$ [s]")
    ax_v.set_xlim(ts[0], ts[-1])
    fig.suptitle(title or "Tracking errors")
    return fig


def _mark_feedforward_peaks(ax_q: Axes, ax_v: Axes,
                            peaks: tuple[npt.ArrayLike, npt.ArrayLike]) -> None:
    """Dotted lines at each cycle's feedforward peak; the largest value in the legend.

    Beyond :data:`MAX_PEAK_MARKS` cycles, the line of the largest peak only.
    """
    times = np.asarray(peaks[0], dtype=float).reshape(-1)
    values = np.asarray(peaks[1], dtype=float).reshape(-1)
    ok = np.isfinite(times) & np.isfinite(values)
    if not ok.any():
        return
    times, values = times[ok], values[ok]
    k = int(np.argmax(values))
    where = f"{values[k]:.3g} N·m at t = {times[k]:.3f} s"
    label = f"feedforward peak per cycle (max {where})"
    if times.size > MAX_PEAK_MARKS:  # more lines than the axis can tell apart: the largest
        times, label = times[k:k + 1], f"largest feedforward peak ({where})"
    for ax in (ax_q, ax_v):  # one collection per axis
        ax.vlines(times, 0, 1, transform=ax.get_xaxis_transform(), colors="#9467bd",
                  linewidth=0.8, linestyles=":", label=label if ax is ax_q else "_peaks")
