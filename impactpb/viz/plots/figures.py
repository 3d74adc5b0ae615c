"""The standard figures of a run, written as PNGs to ``DIR/figures/`` for ``impactpb run``.

=========================  ===========================================================
``joint_tracking.png``     Fig. 5 (a)/(b) style: each joint q_j(t) and q_d,j(t) [rad],
                           impacts as vertical lines
``tracking_errors.png``    Δq = q − q_d [rad] and Δq̇ = q̇ − q̇_d [rad/s] over time,
                           with each cycle's feedforward peak marked (given a cycle
                           table; beyond 50 cycles the largest only)
``tip_path.png``           Fig. 6 style: the tip path in the plane of motion, desired
                           x_d = f(q_d) and actual x = f(q), the surface's trace, impacts
                           (a long log through every k-th row, at most 50,000)
``cycles.png``             per cycle i: T_i against T_d with the T_d ± T_s band of
                           assumption (19), max |Δq| (log), and given a cycle table
                           max |Δq̇| (whole cycle, after the window) and V(t_si⁺),
                           V2(t_si⁺); V(t_si⁺) alone from an ImpactLyapunov
``batch_summary.png``      batches only: median and 10-90 % band over the robots of
                           max_j |Δq_j|(t), max_j |Δq̇_j|(t) and T_i
=========================  ===========================================================

For a batch the single-robot figures are those of robot 0.

``lyapunov`` may be V(t_si⁺) per impact, an :class:`impactpb.analysis.ImpactLyapunov`
(``v_post``), an :class:`impactpb.analysis.CycleTable` (``rows`` with ``v_post``,
``v2_post``, ``max_abs_dv``, ``max_abs_dv_late``, ``feedforward_peak`` and its time) or
the same rows as dicts (``cycles`` of ``metrics.json``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from impactpb.viz.plots.batch import plot_batch_summary
from impactpb.viz.plots.cycles import cycle_max_errors, plot_cycles
from impactpb.viz.plots.inputs import impact_times, lyapunov_values
from impactpb.viz.plots.style import save_png
from impactpb.viz.plots.time_series import plot_joint_tracking, plot_tracking_errors
from impactpb.viz.plots.tip_path import plot_tip_path

FloatArray = npt.NDArray[np.float64]

__all__ = ["TIP_PATH_POINTS", "write_figures"]

#: Most rows of a log the tip path figure draws (per path): its tip positions are
#: evaluated one state at a time, and a figure cannot show more.
TIP_PATH_POINTS = 50_000

_LOGGED = ("v", "q_d", "v_d", "impact_t", "impact_q", "cycle_times")
"""Trajectory arrays the figures use besides ``t`` and ``q``."""


@dataclass(frozen=True)
class _RunArrays:
    """The arrays of a trajectory, for all robots and for the robot of the single figures.

    Attributes:
        t: Sample times (N,) [s].
        q: Joint positions (N, n) or (B, N, n) [rad].
        batched: Whether the trajectory is a batch.
        arrays: The :data:`_LOGGED` arrays of all robots (None when missing, and for a
            desired motion that is all NaN, as in a passive run).
        first: The same arrays of robot 0.
        q0: Joint positions of robot 0 (N, n) [rad].
        who: Title suffix naming robot 0 of a batch ("" for a single run).
    """

    t: FloatArray
    q: FloatArray
    batched: bool
    arrays: dict[str, FloatArray | None]
    first: dict[str, FloatArray | None]
    q0: FloatArray
    who: str


def _time_series_figures(
    run: Any, robot: Any, columns: dict[str, Any] | None, fig_dir: Path
) -> list[Path]:
    """``joint_tracking.png`` and, with a desired motion, ``tracking_errors.png`` of robot 0.

    The joint names, kinds and units come from ``robot`` when it has them.
    """
    first, who = run.first, run.who
    names = getattr(robot, "joint_names", None)
    unit = getattr(robot, "joint_unit", lambda revolute, _: revolute)
    written = [save_png(plot_joint_tracking(run.t, run.q0, first["q_d"], first["impact_t"], names,
                                            title=f"Joint angles: actual and desired{who}",
                                            prismatic=getattr(robot, "prismatic", None)),
                        fig_dir / "joint_tracking.png")]
    if first["q_d"] is not None and first["v"] is not None and first["v_d"] is not None:
        peaks = None if columns is None else (columns["feedforward_peak_time"],
                                              columns["feedforward_peak"])
        written.append(save_png(plot_tracking_errors(run.t, run.q0, first["v"], first["q_d"],
                                                     first["v_d"], first["impact_t"], names,
                                                     title=f"Tracking errors{who}",
                                                     feedforward_peaks=peaks,
                                                     units=(unit("rad", "m"),
                                                            unit("rad/s", "m/s"))),
                                fig_dir / "tracking_errors.png"))
    return written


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
        lyapunov: V(t_si⁺) per impact (K,) [J], an object with ``v_post``, a cycle
            table (an object with ``rows``, or its rows as dicts; module docstring), or
            None.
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
    run = _run_arrays(trajectory)
    columns = _table_columns(lyapunov)
    written = _time_series_figures(run, robot, columns, fig_dir)
    written.append(save_png(_tip_path_figure(run, robot, surface), fig_dir / "tip_path.png"))
    cycles = _cycles_figure(run, td, ts, lyapunov if columns is None else columns)
    if cycles is not None:
        written.append(save_png(cycles, fig_dir / "cycles.png"))
    everyone = run.arrays
    if run.batched and everyone["q_d"] is not None:
        written.append(save_png(plot_batch_summary(run.t, run.q, everyone["q_d"], everyone["v"],
                                                   everyone["v_d"], everyone["cycle_times"],
                                                   td, ts),
                                fig_dir / "batch_summary.png"))
    return written


def _run_arrays(trajectory: Any) -> _RunArrays:
    """Read the arrays of ``trajectory``; drop a desired motion that is all NaN."""
    t = np.asarray(trajectory.t, dtype=float)
    q = np.asarray(trajectory.q, dtype=float)
    batched = q.ndim == 3
    arrays = {name: _attr(trajectory, name) for name in _LOGGED}
    for key in ("q_d", "v_d"):  # a passive run logs its (missing) desired motion as NaN
        value = arrays[key]
        if value is not None and not np.any(np.isfinite(value)):
            arrays[key] = None
    first = {k: _robot_slice(a, 0, batched) for k, a in arrays.items()}
    who = f" (robot 1 of {q.shape[0]})" if batched else ""
    return _RunArrays(t=t, q=q, batched=batched, arrays=arrays, first=first,
                      q0=q[0] if batched else q, who=who)


def _attr(obj: Any, name: str) -> FloatArray | None:
    """``obj.name`` as a float array, or None when missing."""
    value = getattr(obj, name, None)
    return None if value is None else np.asarray(value, dtype=float)


def _robot_slice(arr: FloatArray | None, b: int, batched: bool) -> FloatArray | None:
    """The part of robot ``b`` of a logged array (the array itself for a single run)."""
    if arr is None:
        return None
    return arr[b] if batched and arr.ndim >= 2 else arr


def _drawn_rows(count: int) -> npt.NDArray[np.intp]:
    """The rows of a logged path (of ``count`` rows) that the tip path figure draws.

    All up to :data:`TIP_PATH_POINTS`, else every k-th and the last (at least half as many).
    """
    step = max(1, -(-count // TIP_PATH_POINTS))
    return np.unique(np.append(np.arange(0, count, step), count - 1)) if count else np.arange(0)


def _tip_path_figure(run: _RunArrays, robot: Any, surface: Any) -> Figure:
    """The tip path figure of robot 0: actual and desired tip paths, impact tip positions.

    A long log is drawn through every k-th row (:func:`_drawn_rows`); the impact points are
    exact.
    """
    first = run.first
    rows = _drawn_rows(run.q0.shape[0])
    tip = np.asarray(robot.tip_position(run.q0[rows]), dtype=float)
    tip_d = None if first["q_d"] is None else np.asarray(robot.tip_position(first["q_d"][rows]),
                                                         dtype=float)
    impact_q = first["impact_q"]
    impact_pts = None
    if impact_q is not None and impact_q.size:
        impact_q = impact_q[np.all(np.isfinite(impact_q), axis=-1)]
        impact_pts = np.asarray(robot.tip_position(impact_q), dtype=float).reshape(-1, 3) \
            if len(impact_q) else None
    return plot_tip_path(tip, tip_d, surface, impact_pts, getattr(robot, "gravity", None),
                         title=f"Tip path in the plane of motion{run.who}")


_COLUMNS = ("v_post", "v2_post", "max_abs_dv", "max_abs_dv_late", "feedforward_peak",
            "feedforward_peak_time")


def _table_columns(lyapunov: Any) -> dict[str, FloatArray] | None:
    """The per-cycle columns of a cycle table, else None.

    A table is an object with ``rows`` (a :class:`~impactpb.analysis.CycleTable`) or the
    list of its rows as dicts (``cycles`` of ``metrics.json``).
    """
    if isinstance(lyapunov, list) and lyapunov and all(isinstance(r, dict) for r in lyapunov):
        values = [[r.get(name) for r in lyapunov] for name in _COLUMNS]
    else:
        rows = getattr(lyapunov, "rows", None)
        if rows is None:
            return None
        values = [[getattr(r, name) for r in rows] for name in _COLUMNS]
    return {name: np.array([np.nan if x is None else x for x in column], dtype=float)
            for name, column in zip(_COLUMNS, values, strict=True)}


def _cycles_figure(run: _RunArrays, td: float | None, ts: float | None,
                   lyapunov: Any) -> Figure | None:
    """The cycle figure of robot 0, or None without one cycle time per impact.

    ``lyapunov`` is V(t_si⁺) (or has ``v_post``), or the columns of a cycle table. A
    series that does not match robot 0's cycles of a batch is left out.
    """
    first = run.first
    cycle_times = first["cycle_times"]
    if cycle_times is None or first["impact_t"] is None:
        return None
    cycle_times = cycle_times[np.isfinite(cycle_times)]
    impacts = impact_times(first["impact_t"])
    if not (cycle_times.size and cycle_times.size == impacts.size):
        return None
    errors = None if first["q_d"] is None else cycle_max_errors(run.t, run.q0, first["q_d"],
                                                                 impacts)
    table = lyapunov if isinstance(lyapunov, dict) else {}
    v_post = table.get("v_post") if table else lyapunov_values(lyapunov)
    extra = {name: table.get(key) for name, key in
             (("v2", "v2_post"), ("max_dv", "max_abs_dv"), ("max_dv_late", "max_abs_dv_late"))}
    if run.batched:
        v_post = v_post if v_post is not None and v_post.size == cycle_times.size else None
        extra = {k: v for k, v in extra.items() if v is not None and v.size == cycle_times.size}
    return plot_cycles(cycle_times, errors, td, ts, v_post, title=f"Cycles{run.who}", **extra)
