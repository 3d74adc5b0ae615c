"""Per-cycle figure: max |Δq| per cycle, cycle times T_i against T_d ± T_s, V(t_si⁺).

Cycle i runs from the impact t_s(i−1) to t_si (t_s0 = t[0]); its cycle time is
T_i = t_si − t_s(i−1), which assumption (19) keeps within T_d ± T_s.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from impactpb.errors import InputError
from impactpb.viz.plots.inputs import check_series, check_times, impact_times, lyapunov_values
from impactpb.viz.plots.style import ACTUAL, IMPACT, mark_period, new_figure

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int_]

__all__ = ["cycle_max_errors", "plot_cycles"]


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
    ts = check_times(t)
    err = np.max(np.abs(check_series(q, ts.size, "q") - check_series(q_d, ts.size, "q_d")),
                 axis=1)
    impacts = impact_times(impact_t)
    bounds = np.concatenate([[ts[0]], impacts])
    out = np.full(impacts.size, np.nan)
    for i in range(impacts.size):
        lo, hi = np.searchsorted(ts, bounds[i], "left"), np.searchsorted(ts, bounds[i + 1], "right")
        window = err[lo:hi]
        window = window[np.isfinite(window)]
        if window.size:
            out[i] = float(np.max(window))
    return out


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
    v_post = lyapunov_values(lyapunov)
    for name, arr in (("max_errors", errors), ("lyapunov", v_post)):
        if arr is not None and arr.size != times.size:
            raise InputError(f"{name}: expected one value per cycle ({times.size}), got {arr.size}")
    panels = ["time"] + (["error"] if errors is not None else []) + (
        ["lyapunov"] if v_post is not None else [])
    fig, axes = new_figure(len(panels), height=2.4)
    idx = np.arange(1, times.size + 1)
    for name, ax in zip(panels, axes, strict=True):
        if name == "error":
            assert errors is not None
            _draw_max_errors(ax, idx, errors)
        elif name == "time":
            _draw_cycle_times(ax, idx, times, td, ts)
        else:
            assert v_post is not None
            _draw_lyapunov(ax, idx, v_post)
        ax.grid(True, alpha=0.3, which="both")
    axes[-1].set_xlabel("cycle $i$")
    axes[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    if times.size:
        axes[-1].set_xlim(0.5, times.size + 0.5)
    fig.suptitle(title or "Cycles")
    return fig


def _draw_cycle_times(ax: Axes, idx: IntArray, times: FloatArray, td: float | None,
                      ts: float | None) -> None:
    """Cycle times T_i [s] over the cycle index, with T_d and the T_d ± T_s band of (19)."""
    mark_period(ax, td, ts, r"$T_d \pm T_s$ (assumption (19))")
    ax.plot(idx, times, marker="o", markersize=3, color=IMPACT, linewidth=1.0, label="$T_i$")
    ax.set_ylabel("cycle time $T_i$ [s]")
    ax.set_title("time between impacts", loc="left", fontsize="small")
    ax.legend(loc="best", fontsize="small")


def _draw_max_errors(ax: Axes, idx: IntArray, errors: FloatArray) -> None:
    """The largest |Δq| of each cycle [rad], log scale (non-positive and NaN left out)."""
    ok = np.isfinite(errors) & (errors > 0)
    ax.semilogy(idx[ok], errors[ok], marker="o", markersize=3, color=ACTUAL, linewidth=1.0)
    ax.set_ylabel(r"max $|\Delta q|$ [rad]")
    ax.set_title("largest joint error in each cycle", loc="left", fontsize="small")


def _draw_lyapunov(ax: Axes, idx: IntArray, v_post: FloatArray) -> None:
    """The Lyapunov-like function (21) just after each impact, V(t_si⁺) [J], log scale."""
    ok = np.isfinite(v_post) & (v_post > 0)
    ax.semilogy(idx[ok], v_post[ok], marker="o", markersize=3, color="#1f77b4", linewidth=1.0)
    ax.set_ylabel(r"$V(t_{si}^+)$ [J]")
    ax.set_title("Lyapunov-like function (21) just after each impact", loc="left",
                 fontsize="small")
