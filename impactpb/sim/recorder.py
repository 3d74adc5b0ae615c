"""Log buffers filled during a run and turned into a :class:`~.trajectory.Trajectory`.

A run logs its control ticks (a single run, ``batched == False``, also its event rows) into
``(N, B, ...)`` row arrays; see the layout in :mod:`impactpb.sim.trajectory`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.sim.hybrid_outcomes import Impact
from impactpb.sim.trajectory import IMPACT_SCALARS, IMPACT_VECTORS, ROW_TICK, Trajectory

__all__ = ["Recorder"]

FloatArray = NDArray[np.float64]


class Recorder:
    """Collects rows, impacts and contact intervals of a run.

    Rows are kept as ``(N, B, ...)`` arrays (one contiguous write per row), grown by
    doubling; the trajectory gets their ``(B, N, ...)`` transposes, or row 0 of the robot
    axis for a single run.

    Args:
        n: Number of joints.
        batch_size: Number of robots B.
        batched: Batch layout (leading robot axis) or single layout (B = 1, with event rows).
        n_rows: Number of tick rows the run will log (the initial capacity).
    """

    _VECTORS = ("q", "v", "tau", "q_d", "v_d")
    _SCALARS = ("sdf", "phase", "force")

    def __init__(self, n: int, batch_size: int, batched: bool, n_rows: int) -> None:
        self.n = n
        self.batch_size = batch_size
        self.batched = batched
        self.rows = 0
        self._impacts: list[list[dict[str, Any]]] = [[] for _ in range(batch_size)]
        self._intervals: list[list[Any]] = []  # [robot, start, end, released, max_drift]
        self._open: dict[int, int] = {}
        cap = n_rows + (0 if batched else 16)
        self._vec = {name: np.empty((cap, batch_size, n)) for name in self._VECTORS}
        self._sca = {name: np.empty((cap, batch_size)) for name in self._SCALARS}
        self._contact = np.empty((cap, batch_size), dtype=bool)
        self._t = np.empty(cap)
        self._kind = np.empty(cap, dtype=np.int8)

    def row(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        tau: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        sdf: Any,
        phase: Any,
        in_contact: Any,
        force: Any,
        kind: int = ROW_TICK,
    ) -> None:
        """Append one row: (B, n) vectors and (B,) scalars (or (n,) and floats for B = 1).

        At time ``t`` [s]: the state ``q`` [rad], ``v`` [rad/s], the held torque ``tau``
        [N·m], the desired ``q_d``, ``v_d``; the signed distance ``sdf`` [m], ``phase`` s
        [s], the sustained-contact flag, the contact ``force`` [N]; ``kind`` a ``ROW_*`` of
        :mod:`~.trajectory`.
        """
        k = self.rows
        if k >= self._t.shape[0]:
            self._grow()
        for name, x in zip(self._VECTORS, (q, v, tau, q_d, v_d), strict=True):
            self._vec[name][k] = x
        for name, x in zip(self._SCALARS, (sdf, phase, force), strict=True):
            self._sca[name][k] = x
        self._contact[k] = in_contact
        self._t[k] = t
        self._kind[k] = kind
        self.rows = k + 1

    def reserve(self, count: int) -> None:
        """Make room for ``count`` more rows (the buffers of :meth:`tick_buffers` may move)."""
        while self.rows + count > self._t.shape[0]:
            self._grow()

    def tick_buffers(self) -> tuple[NDArray[Any], ...]:
        """Live row buffers, for rows written in place (the native ticks).

        Returns:
            ``(t, q, v, tau, q_d, v_d, sdf, phase, force, in_contact, kind)``: the row
            arrays, ``(N,)``, ``(N, B, n)`` or ``(N, B)``; valid until the next
            :meth:`reserve` or :meth:`row` grows them.
            Rows written there count once :meth:`advance` is called.
        """
        vec, sca = self._vec, self._sca
        return (
            self._t,
            *(vec[name] for name in self._VECTORS),
            *(sca[name] for name in self._SCALARS),
            self._contact,
            self._kind,
        )

    def advance(self, count: int) -> None:
        """Count ``count`` rows written through :meth:`tick_buffers` after the last row."""
        self.rows += count

    @property
    def last_time(self) -> float:
        """Time [s] of the latest row (0 before the first)."""
        return float(self._t[self.rows - 1]) if self.rows else 0.0

    def _grow(self) -> None:
        """Double the row capacity (amortised O(1) appends)."""

        def grown(a: NDArray[Any]) -> NDArray[Any]:
            out = np.empty((2 * a.shape[0], *a.shape[1:]), dtype=a.dtype)
            out[: a.shape[0]] = a
            return out

        self._vec = {name: grown(a) for name, a in self._vec.items()}
        self._sca = {name: grown(a) for name, a in self._sca.items()}
        self._contact = grown(self._contact)
        self._t = grown(self._t)
        self._kind = grown(self._kind)

    # ------------------------------------------------------------------------------ events

    def impact(self, robot: int, event: Impact, cycle_time: float) -> None:
        """Record an impact of ``robot`` that ended a cycle of ``cycle_time`` [s]."""
        r = event.result
        self._impacts[robot].append({
            "impact_t": event.t,
            "impact_q": event.q,
            "impact_v_pre": event.v_pre,
            "impact_v_post": np.asarray(r.v_post),
            "impact_ke_pre": float(r.ke_pre),
            "impact_ke_post": float(r.ke_post),
            "impact_impulse": float(r.impulse),
            "impact_speed_pre": -float(r.normal_speed_pre),
            "impact_speed_post": float(r.normal_speed_post),
            "cycle_times": cycle_time,
        })

    def impact_count(self, robot: int) -> int:
        """Number of impacts recorded for ``robot``."""
        return len(self._impacts[robot])

    @property
    def total_impacts(self) -> int:
        """Number of impacts recorded over all robots."""
        return sum(len(x) for x in self._impacts)

    def contact_start(self, robot: int, t: float) -> None:
        """Open a contact interval at ``t`` [s]."""
        self._open[robot] = len(self._intervals)
        self._intervals.append([robot, t, math.nan, False, 0.0])

    def contact_end(self, robot: int, t: float) -> None:
        """Close the open contact interval of ``robot`` at ``t`` [s] (a release)."""
        idx = self._open.pop(robot, None)
        if idx is not None:
            self._intervals[idx][2] = t
            self._intervals[idx][3] = True

    def contact_drift(self, robot: int, drift: float) -> None:
        """Track the largest |f| [m] seen before projection in the open interval."""
        idx = self._open.get(robot)
        if idx is not None and drift > self._intervals[idx][4]:
            self._intervals[idx][4] = drift

    # ------------------------------------------------------------------------------ build

    def build(
        self,
        meta: dict[str, Any],
        t_final: float,
        fail_time: FloatArray,
        fail_cause: list[str],
    ) -> Trajectory:
        """The trajectory of everything recorded so far.

        Args:
            meta: Metadata stored with the trajectory.
            t_final: End time of the log [s] (closes open contact intervals).
            fail_time: (B,) failure times [s], NaN for robots that finished.
            fail_cause: (B,) failure causes, "" for robots that finished.

        Returns:
            The trajectory.
        """
        k = self.rows
        n = self.n
        out: dict[str, Any] = {"t": self._t[:k].copy(), "kind": self._kind[:k].copy()}
        rows = {**self._vec, **self._sca, "in_contact": self._contact}
        for name, arr in rows.items():
            if self.batched:
                out[name] = arr[:k].swapaxes(0, 1)  # views: no copy of a large log
            else:
                out[name] = arr[:k, 0].copy()

        counts = [len(x) for x in self._impacts]
        kmax = max(counts) if self.batched else counts[0]
        lead = (self.batch_size,) if self.batched else ()
        for name in IMPACT_SCALARS:
            out[name] = np.full((*lead, kmax), np.nan)
        for name in IMPACT_VECTORS:
            out[name] = np.full((*lead, kmax, n), np.nan)
        for b, impacts in enumerate(self._impacts):
            for j, record in enumerate(impacts):
                idx = (b, j) if self.batched else (j,)
                for name, value in record.items():
                    out[name][idx] = value
        out["impact_count"] = (
            np.array(counts, dtype=np.int64) if self.batched else np.array(counts[0], np.int64)
        )
        iv = self._intervals
        out["contact_robot"] = np.array([r[0] for r in iv], dtype=np.int64)
        out["contact_start"] = np.array([r[1] for r in iv], dtype=np.float64)
        out["contact_end"] = np.array(
            [r[2] if r[3] else t_final for r in iv], dtype=np.float64
        )
        out["contact_released"] = np.array([r[3] for r in iv], dtype=bool)
        out["contact_max_gap"] = np.array([r[4] for r in iv], dtype=np.float64)
        if self.batched:
            out["fail_time"] = np.array(fail_time, dtype=np.float64)
            out["fail_cause"] = np.array(list(fail_cause), dtype=np.str_)
        else:
            out["fail_time"] = np.array(float(fail_time[0]))
            out["fail_cause"] = np.array(str(fail_cause[0]))
        return Trajectory(**out, meta=meta)
