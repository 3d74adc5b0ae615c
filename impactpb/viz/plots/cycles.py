"""Per-cycle figure: T_i against T_d ± T_s, max |Δq|, max |Δq̇|, V(t_si⁺) and V2(t_si⁺).

Cycle i runs from the impact t_s(i−1) to t_si (t_s0 = t[0]); its cycle time is
T_i = t_si − t_s(i−1), which assumption (19) keeps within T_d ± T_s. The velocity panel
shows max |Δq̇| over the whole cycle and after the window past the impact
(:func:`impactpb.analysis.cycle_table`); the Lyapunov panel V (21) and V2 (34), both
integrals, at every cycle start.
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
    v2: npt.ArrayLike | None = None,
    max_dv: npt.ArrayLike | None = None,
    max_dv_late: npt.ArrayLike | None = None,
) -> Figure:
    """Per-cycle summary: T_i vs T_d ± T_s, max |Δq|, max |Δq̇|, V and V2 (log scales).

    Args:
        cycle_times: Cycle times T_i = t_si − t_s(i−1) (K,) [s].
        max_errors: max |Δq| of each cycle (K,) [rad] (:func:`cycle_max_errors`), or None.
        td: Desired period T_d [s], or None.
        ts: Overrun T_s [s]; with ``td`` the band T_d − T_s < T_i < T_d + T_s of assumption
            (19) is shaded.
        lyapunov: V(t_si⁺) (K,) [J], or an object with ``v_post`` (e.g.
            :class:`impactpb.analysis.ImpactLyapunov`), or None.
        title: Figure title.
        v2: V2(t_si⁺) of (34) (K,) [J] (NaN where undefined), or None.
        max_dv: max |Δq̇| of each cycle (K,) [rad/s], or None.
        max_dv_late: max |Δq̇| of each cycle after the window past the impact (K,), or None.

    Returns:
        One axis per panel given (T_i always) over the cycle index i = 1..K.

    Raises:
        InputError: A series has not one value per cycle.
    """
    times = np.asarray(cycle_times, dtype=float).reshape(-1)
    series = {name: None if arr is None else np.asarray(arr, dtype=float).reshape(-1)
              for name, arr in (("max_errors", max_errors), ("lyapunov", lyapunov_values(lyapunov)),
                                ("v2", v2), ("max_dv", max_dv), ("max_dv_late", max_dv_late))}
    for name, arr in series.items():
        if arr is not None and arr.size != times.size:
            raise InputError(f"{name}: expected one value per cycle ({times.size}), got {arr.size}")
    panels = ["time"] + (["error"] if series["max_errors"] is not None else []) + (
        ["velocity"] if series["max_dv"] is not None else []) + (
        ["lyapunov"] if series["lyapunov"] is not None or series["v2"] is not None else [])
    fig, axes = new_figure(len(panels), height=2.4)
    idx = np.arange(1, times.size + 1)
    for name, ax in zip(panels, axes, strict=True):
        _draw_panel(name, ax, idx, times, td, ts, series)
        ax.grid(True, alpha=0.3, which="both")
    axes[-1].set_xlabel("cycle $i$")
    axes[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    if times.size:
        axes[-1].set_xlim(0.5, times.size + 0.5)
    fig.suptitle(title or "Cycles")
    return fig


def _draw_panel(name: str, ax: Axes, idx: IntArray, times: FloatArray, td: float | None,
                ts: float | None, series: dict[str, FloatArray | None]) -> None:
    """Draw one panel of :func:`plot_cycles` (``time``, ``error``, ``velocity``, ``lyapunov``)."""
    if name == "time":
        _draw_cycle_times(ax, idx, times, td, ts)
    elif name == "error":
        errors = series["max_errors"]
        assert errors is not None
        _draw_max_errors(ax, idx, errors)
    elif name == "velocity":
        dv = series["max_dv"]
        assert dv is not None
        _draw_velocity_errors(ax, idx, dv, series["max_dv_late"])
    else:
        _draw_lyapunov(ax, idx, series["lyapunov"], series["v2"])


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


def _draw_velocity_errors(ax: Axes, idx: IntArray, dv: FloatArray,
                          late: FloatArray | None) -> None:
    """The largest |Δq̇| of each cycle [rad/s] (whole cycle, and after the window), log."""
    ok = np.isfinite(dv) & (dv > 0)
    ax.semilogy(idx[ok], dv[ok], marker="o", markersize=3, color=ACTUAL, linewidth=1.0,
                label="whole cycle")
    if late is not None:
        ok = np.isfinite(late) & (late > 0)
        ax.semilogy(idx[ok], late[ok], marker="s", markersize=3, color="#2ca02c",
                    linewidth=1.0, label="after the window past the impact")
        ax.legend(loc="best", fontsize="small")
    ax.set_ylabel(r"max $|\Delta\dot q|$ [rad/s]")
    ax.set_title("largest joint velocity error in each cycle", loc="left", fontsize="small")


def _draw_lyapunov(ax: Axes, idx: IntArray, v_post: FloatArray | None,
                   v2: FloatArray | None) -> None:
    """V (21) and V2 (34) just after each impact, V(t_si⁺), V2(t_si⁺) [J], log scale."""
    for values, color, marker, label in ((v_post, "#1f77b4", "o", r"$V(t_{si}^+)$ (21)"),
                                         (v2, "#d62728", "s", r"$V_2(t_{si}^+)$ (34)")):
        if values is None:
            continue
        ok = np.isfinite(values) & (values > 0)
        ax.semilogy(idx[ok], values[ok], marker=marker, markersize=3, color=color,
                    linewidth=1.0, label=label)
    ax.set_ylabel("[J]")
    ax.legend(loc="best", fontsize="small")
    ax.set_title("Lyapunov-like functions just after each impact", loc="left",
                 fontsize="small")
