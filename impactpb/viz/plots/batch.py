"""Batch figure: spread over the robots of max_j |Δq_j|(t), max_j |Δq̇_j|(t) and T_i.

Each panel shows the median over the robots and the 10-90 % band; robots that failed
(NaN rows after their failure) are left out of the statistics from then on.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from impactpb.errors import InputError
from impactpb.viz.plots.inputs import check_times
from impactpb.viz.plots.style import ACTUAL, DPI, IMPACT, mark_period

FloatArray = npt.NDArray[np.float64]

__all__ = ["plot_batch_summary"]


def _percentile_band(values: FloatArray, lo: float = 10.0, hi: float = 90.0
                    ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Median and percentile band over axis 0, ignoring NaN (columns of NaN stay NaN).

    Args:
        values: (B, M) values of B robots.
        lo: Lower percentile [%].
        hi: Upper percentile [%].

    Returns:
        ``(median, lower, upper)``, each (M,).
    """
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
    tt = check_times(t)
    panels = _error_panels(tt, q, q_d, v, v_d)
    batch = np.asarray(q).shape[0]
    cycles = None
    if cycle_times is not None:
        cycles = np.asarray(cycle_times, dtype=float)
        cycles = cycles.reshape(batch, -1) if cycles.size else np.zeros((batch, 0))
    n_axes = len(panels) + (cycles is not None)
    fig = Figure(figsize=(8.0, 2.6 * n_axes + 0.4), dpi=DPI, layout="constrained")
    axes = fig.subplots(n_axes, 1, squeeze=False)[:, 0]
    for (values, label), ax in zip(panels, axes, strict=False):
        _draw_error_band(ax, tt, values, label)
    if cycles is not None:
        _draw_cycle_band(axes[-1], cycles, td, ts)
    fig.suptitle(title or f"Batch of {batch} robots: spread of the tracking")
    return fig


def _error_panels(tt: FloatArray, q: npt.ArrayLike, q_d: npt.ArrayLike,
                  v: npt.ArrayLike | None, v_d: npt.ArrayLike | None
                  ) -> list[tuple[FloatArray, str]]:
    """The largest joint errors of each robot and sample, (B, N), with their axis labels.

    The position errors max_j |Δq_j| [rad] always; the velocity errors max_j |Δq̇_j|
    [rad/s] when both ``v`` and ``v_d`` are given.

    Raises:
        InputError: If the arrays are not batches (B, N, n) of one shape.
    """
    qs = np.asarray(q, dtype=float)
    if qs.ndim != 3 or qs.shape[1] != tt.size:
        raise InputError(f"q: expected a batch (B, {tt.size}, n), got {qs.shape}")
    qds = np.asarray(q_d, dtype=float)
    if qds.shape != qs.shape:
        raise InputError(f"q_d: expected shape {qs.shape}, got {qds.shape}")
    panels = [(np.max(np.abs(qs - qds), axis=2), r"max$_j |\Delta q_j|$ [rad]")]
    if v is not None and v_d is not None:
        vs, vds = np.asarray(v, dtype=float), np.asarray(v_d, dtype=float)
        if vs.shape != qs.shape or vds.shape != qs.shape:
            raise InputError(f"v, v_d: expected shape {qs.shape}, got {vs.shape}, {vds.shape}")
        panels.append((np.max(np.abs(vs - vds), axis=2), r"max$_j |\Delta\dot q_j|$ [rad/s]"))
    return panels


def _draw_error_band(ax: Axes, tt: FloatArray, values: FloatArray, label: str) -> None:
    """Median and 10-90 % band over the robots of errors (B, N) over time, log scale."""
    med, lo, hi = _percentile_band(np.maximum(values, 1e-16))
    ax.fill_between(tt, lo, hi, color=ACTUAL, alpha=0.2, linewidth=0, label="10-90 % of robots")
    ax.semilogy(tt, med, color=ACTUAL, linewidth=1.0, label="median")
    ax.set_ylabel(label)
    ax.set_xlabel("time $t$ [s]")
    ax.set_xlim(tt[0], tt[-1])
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="upper right", fontsize="small")


def _draw_cycle_band(ax: Axes, cycles: FloatArray, td: float | None, ts: float | None) -> None:
    """Median and 10-90 % band of the cycle times (B, K) [s], with T_d ± T_s."""
    if cycles.shape[1]:
        med, lo, hi = _percentile_band(cycles)
        idx = np.arange(1, cycles.shape[1] + 1)
        ax.fill_between(idx, lo, hi, color=IMPACT, alpha=0.2, linewidth=0,
                        label="10-90 % of robots")
        ax.plot(idx, med, marker="o", markersize=3, color=IMPACT, linewidth=1.0,
                label="median $T_i$")
    mark_period(ax, td, ts, r"$T_d \pm T_s$")
    ax.set_xlabel("cycle $i$")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("cycle time $T_i$ [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
