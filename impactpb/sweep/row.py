"""The results of one point, as the summary stores them (computed where the point ran).

Impacts and cycle times come from the point's ``metrics.json`` (the exact event data).
The values read from the log are taken on its *control-tick rows* only: a lone run also
logs a row at every event, a batch does not (robots hit at different times), so on tick
rows a point has the same results whether it ran alone or in any batch.

========================== =================================================================
``impacts``                 number of impacts
``cycles_outside_19``       cycles violating Td − Ts < T_i < Td + Ts, eq. (19)
``final_max_abs_dq``        max_j |Δq_j(t_end)| [rad]
``max_abs_dq_last_second``  max_j |Δq_j| over the last window [⌈t_end⌉ − 1 s, t_end] [rad]
``max_abs_dq_last_5s``      max_j |Δq_j| over [t_end − 5 s, t_end] [rad]
``max_abs_dq_per_second``   max_j |Δq_j| over each second [k, k+1) [rad] (a list)
``min_signed_distance``     min f over the tick rows [m]
``v2_ratio``                V2(t_sK⁺) / V2(0) of eq. (34) with both integrals, K the last
                            impact (< 1: V2 fell); repetitive controller and every tick
                            logged only, else null
``simulated_time``          [s]
========================== =================================================================

The summary adds ``converged`` (:func:`converged`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import SimpleNamespace
from typing import Any

import numpy as np

__all__ = ["ROW_KEYS", "converged", "results_row", "tick_rows"]

ROW_KEYS = (
    "impacts", "cycles_outside_19", "final_max_abs_dq", "max_abs_dq_last_second",
    "max_abs_dq_last_5s", "max_abs_dq_per_second", "min_signed_distance", "v2_ratio",
    "simulated_time",
)
"""The result columns of a point, in the summary's order."""

_TICK = 0  # impactpb.sim.trajectory.ROW_TICK


def tick_rows(traj: Any) -> Any:
    """A view of a single-robot trajectory with its control-tick rows only."""
    keep = np.asarray(traj.kind) == _TICK
    rows = {name: np.asarray(getattr(traj, name))[keep]
            for name in ("t", "q", "v", "tau", "q_d", "v_d", "sdf", "phase")}
    return SimpleNamespace(**rows, impact_t=np.asarray(traj.impact_t))


def _v2_ratio(built: Any, view: Any) -> float | None:
    """V2(t_sK⁺)/V2(0) of eq. (34), both integrals, on the tick rows; None without learning.

    The gains are the built controller's: the config's, or those derived from the arm
    (``gains: auto``, whose config fields are empty).
    """
    from impactpb.analysis import lyapunov_v2
    from impactpb.outputs.stability import v2_unresolved

    if getattr(built.experiment.config.controller, "type", None) != "repetitive" \
            or built.reference is None or v2_unresolved(built) is not None:
        return None
    ctl = built.controller  # a RepetitiveController: Gain kp, kv, learning_gain; alpha
    impacts = view.impact_t[np.isfinite(view.impact_t)]
    if impacts.size == 0 or view.t.size < 2:
        return None
    v2 = lyapunov_v2(built.robot, view, built.reference, ctl.kp.matrix, ctl.kv.matrix,
                     ctl.alpha, ctl.learning_gain.matrix)
    row = min(int(np.searchsorted(view.t, impacts[-1], side="right")), view.t.size - 1)
    ratio = float(v2[row] / v2[0]) if v2[0] > 0 else math.nan
    return ratio if math.isfinite(ratio) else None


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def results_row(metrics: Mapping[str, Any], built: Any, traj: Any) -> dict[str, Any]:
    """The result columns (:data:`ROW_KEYS`) of one point.

    Args:
        metrics: Its metrics.json content.
        built: Its built experiment (robot, reference, gains), for V2.
        traj: Its single-robot trajectory, or None (a failure that left none).
    """
    from impactpb import analysis

    row: dict[str, Any] = dict.fromkeys(ROW_KEYS)
    row["impacts"] = metrics.get("impacts")
    row["cycles_outside_19"] = metrics.get("cycles_outside_19")
    row["simulated_time"] = metrics.get("simulated_time")
    if traj is None:
        return row
    view = tick_rows(traj)
    if view.t.size == 0:
        return row
    row["min_signed_distance"] = _finite(float(np.nanmin(view.sdf)))
    if not np.all(np.isfinite(view.q_d)):
        return row  # no reference: no errors
    per_second = [_finite(float(x)) for x in analysis.max_error_per_second(view)]
    t_end = float(view.t[-1])
    row["final_max_abs_dq"] = _finite(float(np.max(np.abs(view.q[-1] - view.q_d[-1]))))
    row["max_abs_dq_last_second"] = per_second[-1]
    row["max_abs_dq_last_5s"] = _finite(analysis.max_abs_error(view, t_end - 5.0))
    row["max_abs_dq_per_second"] = per_second
    if metrics.get("status") == "ok":
        row["v2_ratio"] = _v2_ratio(built, view)
    return row


def converged(row: Mapping[str, Any], tolerance: float) -> bool:
    """The convergence criterion of a point.

    A point converged when its run is ``ok``, no cycle violates (19), and
    max_j |Δq_j| over the last second of the run is at most ``tolerance`` [rad].
    """
    last = row.get("max_abs_dq_last_second")
    return bool(
        row.get("status") == "ok"
        and (row.get("cycles_outside_19") or 0) == 0
        and last is not None
        and float(last) <= tolerance
    )
