"""The per-cycle table of a run: errors, V (21) and V2 (34) at every cycle start, c12 (31).

One row per finished cycle ``i`` (from ``t_s(i−1)`` to the impact ``t_si``, t_s0 = 0):

=====================  ==========================================================
``index``              i (1-based)
``t_start``, ``t_end`` t_s(i−1), t_si [s]
``cycle_time``         T_i = t_si − t_s(i−1) [s]
``max_abs_dq``         max_j |Δq_j| over the cycle's rows [rad]
``max_abs_dv``         max_j |Δq̇_j| over the cycle's rows, the post-impact row
                       at its start included [rad/s]
``max_abs_dv_late``    the same on phases s ≥ ``window`` only (after the impact's
                       transient: the first :data:`DV_WINDOW` s of the cycle left
                       out) [rad/s]
``v_post``             V(t_si⁺) of (21), just after the cycle's impact [J]
``v2_post``            V2(t_si⁺) of (34), both integrals
                       (:mod:`~impactpb.analysis.lyapunov2`); needs cycle i+1
                       finished in the log, else None [J] (repetitive only)
``feedforward_peak``   max_j,s |u_j(s)| of the feedforward applied in the cycle,
                       recovered from the logged torque [N·m]; with its phase
                       ``feedforward_peak_phase`` [s] and time ``_time`` [s]
``desired_peak``       max_j |u_d,j(s)| over the cycle's phases, for comparison [N·m]
=====================  ==========================================================

:class:`CycleTable` also holds V(0), V2(0) (the start of cycle 1), the number of cycle
starts at which V and V2 rise, and :func:`contraction_estimate`'s c12. **c12 of (31) is
estimated only where (31) applies**, the PD (20) of Section III; the repetitive
controller's stability argument is V2's (35)-(38), not (31), and its V(t_si⁺) ratios are
reported as they are (:attr:`CycleTable.ratios`). Even for the PD, c13 of (31) is not 0
(the PD keeps a residual error), so a ratio of consecutive V(t_si⁺) is not c12.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from impactpb.analysis.lyapunov import lyapunov_at_impacts, lyapunov_v
from impactpb.analysis.lyapunov2 import cycle_of_rows, feedforward_terms
from impactpb.analysis.protocols import (
    FloatArray,
    ReferenceLike,
    TrajectoryLike,
    require_single,
)
from impactpb.analysis.tracking import tracking_errors

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot

__all__ = [
    "DV_WINDOW",
    "Contraction",
    "CycleRow",
    "CycleTable",
    "contraction_estimate",
    "cycle_table",
    "rises",
]

#: The window after each impact that ``max_abs_dv_late`` leaves out [s]: the transient of
#: the impact (Δq̇(t_si⁺) ≠ 0 whenever Δq(t_si⁻) ≠ 0, eq. (25)) and of the feedforward's
#: spike at s ≈ 0.
DV_WINDOW = 0.05


@dataclass(frozen=True)
class CycleRow:
    """One finished cycle (module docstring for the fields and units)."""

    index: int
    t_start: float
    t_end: float
    cycle_time: float
    max_abs_dq: float
    max_abs_dv: float
    max_abs_dv_late: float
    v_post: float
    v2_post: float | None
    feedforward_peak: float
    feedforward_peak_phase: float
    feedforward_peak_time: float
    desired_peak: float


@dataclass(frozen=True)
class Contraction:
    """c12, c13 of eq. (31), where it applies (:func:`contraction_estimate`).

    Attributes:
        c12: Least-squares slope of V(t_si⁺) against V(t_s(i−1)⁺) (< 1: stable by (31)).
        c13: Smallest c13 ≥ 0 for which (31) holds with that c12 at every cycle [J].
        cycles: Number of pairs (i−1, i) used.
    """

    c12: float
    c13: float
    cycles: int


@dataclass(frozen=True)
class CycleTable:
    """The per-cycle table of a run and its counts.

    Attributes:
        rows: One :class:`CycleRow` per finished cycle.
        v_initial: V(0) [J], the start of cycle 1.
        v2_initial: V2(0) [J] (None without V2).
        window: The window after each impact left out of ``max_abs_dv_late`` [s].
        v_rises: Cycles i ≥ 1 with V(t_si⁺) > V(t_s(i−1)⁺) (t_s0 = 0: V(0)).
        v_compared: Number of such comparisons.
        v2_rises: Cycles with V2(t_si⁺) > V2(t_s(i−1)⁺), where both are defined.
        v2_compared: Number of those comparisons.
        ratios: V(t_si⁺) / V(t_s(i−1)⁺) for i ≥ 2 (the per-cycle ratio list).
        contraction: c12, c13 of (31) where it applies (``pd``), else None.
    """

    rows: tuple[CycleRow, ...]
    v_initial: float
    v2_initial: float | None
    window: float
    v_rises: int
    v_compared: int
    v2_rises: int
    v2_compared: int
    ratios: FloatArray
    contraction: Contraction | None

    def as_dicts(self) -> list[dict[str, Any]]:
        """The rows as plain dicts (for metrics.json)."""
        return [asdict(r) for r in self.rows]


def rises(values: ArrayLike) -> tuple[int, int]:
    """``(k, N)``: in how many of the N consecutive pairs of finite values the later is larger."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    d = np.diff(v)
    return int(np.sum(d > 0.0)), int(d.size)


def contraction_estimate(v_post: ArrayLike, applies: bool) -> Contraction | None:
    """c12 and c13 of eq. (31) from V(t_si⁺), where (31) applies.

    (31), V(t_si⁺) ≤ c12 V(t_s(i−1)⁺) + c13, is derived for the PD (20) (Section III-B);
    pass ``applies=False`` for any other controller (then None: the ratios are what there
    is). The estimate: c12 is the least-squares slope of the pairs
    (V(t_s(i−1)⁺), V(t_si⁺)), i ≥ 1 (t_s0 = 0: V(0) of the initial state), and c13 the
    smallest non-negative offset for which (31) holds with that c12 in every cycle.

    Args:
        v_post: V(t_s0⁺) = V(0), then V(t_si⁺) [J] per impact.
        applies: Whether (31) applies (the PD controller).

    Returns:
        The estimate, or None (not applicable, or fewer than 3 impacts).
    """
    v = np.asarray(v_post, dtype=float)
    v = v[np.isfinite(v)]
    if not applies or v.size < 3:
        return None
    x, y = v[:-1], v[1:]
    design = np.stack([x, np.ones_like(x)], axis=1)
    c12 = float(np.linalg.lstsq(design, y, rcond=None)[0][0])
    c13 = max(float(np.max(y - c12 * x)), 0.0)
    return Contraction(c12, c13, int(x.size))


def _cycle_errors(traj: TrajectoryLike, dq: FloatArray, dv: FloatArray, starts: FloatArray,
                  ends: FloatArray, window: float) -> FloatArray:
    """The largest |Δq|, |Δq̇| and |Δq̇| at phases ≥ window, per cycle (K, 3).

    ``dq``, ``dv``: the run's tracking errors at every log row (:func:`tracking_errors`).
    """
    t = np.asarray(traj.t, dtype=float)
    # every impact starts a cycle; the rows after the last impact get index K (none)
    cycle = cycle_of_rows(traj, np.concatenate([starts, ends[-1:]]))
    edq, edv = np.max(np.abs(dq), axis=1), np.max(np.abs(dv), axis=1)
    out = np.full((len(starts), 3), np.nan)
    for i in range(len(starts)):
        rows = (cycle == i) & (t <= ends[i])
        if rows.any():
            late = rows & (t - starts[i] >= window)
            out[i] = (edq[rows].max(), edv[rows].max(),
                      edv[late].max() if late.any() else np.nan)
    return out


def _opt(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def cycle_table(
    robot: Robot,
    traj: TrajectoryLike,
    reference: ReferenceLike,
    kp: ArrayLike,
    kv: ArrayLike,
    alpha: float,
    beta: ArrayLike | None = None,
    controller: str = "repetitive",
    window: float = DV_WINDOW,
) -> CycleTable:
    """The per-cycle table (module docstring) of a run.

    Args:
        robot: The robot.
        traj: A single-robot trajectory.
        reference: The reference motion.
        kp: Position gain [N·m/rad].
        kv: Velocity gain [N·m·s/rad].
        alpha: α of eq. (21) [1/s].
        beta: Learning gain β [N·m·s/rad] (positive definite), or None: no V2 (a PD).
        controller: ``pd``, ``repetitive`` or other; c12 of (31) is estimated for ``pd``.
        window: Phases s < window are left out of ``max_abs_dv_late`` [s].

    Returns:
        The table.

    Raises:
        BatchTrajectoryError: ``traj`` is a batch (pass ``traj.robot(i)``).
        ConfigError: β is given but not positive definite.
    """
    require_single(traj, "cycle_table")
    lyap = lyapunov_at_impacts(robot, traj, reference, kp, kv, alpha)
    k = len(lyap.t)
    dq, dv = tracking_errors(traj)
    v0 = lyapunov_v(robot, np.asarray(traj.q)[:1], dq[:1], dv[:1], kp, kv, alpha)[0]  # V(0)
    v_start = np.concatenate([[v0], lyap.v_post])
    starts = np.concatenate([[0.0], lyap.t[:-1]]) if k else np.zeros(0)
    errors = _cycle_errors(traj, dq, dv, starts, lyap.t, window)
    v2 = np.full(k + 1, np.nan)
    peaks = np.full((k, 4), np.nan)
    if beta is not None and k:
        terms = feedforward_terms(robot, traj, reference, kp, kv, beta)
        done = np.flatnonzero(terms.complete)
        v2[done] = v_start[done] + terms.applied[done] + terms.stored[done]
        peaks = np.stack([terms.peak, terms.peak_phase, terms.peak_time,
                          terms.desired_peak], axis=1)[:k]
    rows = tuple(
        CycleRow(i + 1, float(starts[i]), float(lyap.t[i]), float(lyap.t[i] - starts[i]),
                 float(errors[i, 0]), float(errors[i, 1]), float(errors[i, 2]),
                 float(lyap.v_post[i]), _opt(v2[i + 1]), float(peaks[i, 0]),
                 float(peaks[i, 1]), float(peaks[i, 2]), float(peaks[i, 3]))
        for i in range(k))
    v_up, v_n = rises(v_start)
    v2_up, v2_n = rises(v2)
    return CycleTable(rows, float(v_start[0]), _opt(v2[0]), float(window), v_up, v_n,
                      v2_up, v2_n, lyap.contraction,
                      contraction_estimate(v_start, controller == "pd"))
