"""Log buffers filled during a run and turned into a :class:`~.trajectory.Trajectory`.

A single run (``batched == False``) logs control ticks and event rows into growable row
buffers; a batch logs ticks only, into ``(B, N, ...)`` arrays sized up front (see the
layout in :mod:`impactpb.sim.trajectory`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.sim.log_memory import Layout, carve, carve_size, log_arenas
from impactpb.sim.trajectory import ROW_TICK, Trajectory

__all__ = ["Recorder"]

FloatArray = NDArray[np.float64]


class Recorder:
    """Collects rows, impacts and contact intervals of a run.

    Args:
        n: Number of joints.
        batch_size: Number of robots B.
        batched: Batch layout (leading robot axis, tick rows only) or single layout.
        n_rows: Number of tick rows the run will log (exact for a batch, a hint otherwise).
    """

    #: bytes of log rows whose pages are faulted in per :meth:`_prefault` call (batch)
    PREFAULT_BYTES = 8 << 20

    def __init__(
        self, n: int, batch_size: int, batched: bool, n_rows: int, threads: int = 1
    ) -> None:
        self.n = n
        self.batch_size = batch_size
        self.batched = batched
        self.rows = 0
        self._n2, self._n3 = 2 * n, 3 * n  # column bounds of a single run's row
        self._impacts: list[list[tuple[Any, ...]]] = [[] for _ in range(batch_size)]
        self._intervals: list[list[Any]] = []  # [robot, start, end, released, max_drift]
        self._open: dict[int, int] = {}
        self._t: list[float] = []
        self._kind: list[int] = []
        if batched:
            # row-major (N, B, ...) so that a row is one contiguous write; the trajectory gets
            # the (B, N, ...) transposed views (no copy). Every row writes every field, so
            # the buffers need no initialisation.
            # The arrays are carved from an arena of the process-wide log cache
            # (:mod:`~.log_memory`): a sweep's next run reuses the memory of a finished
            # one, already mapped.
            shape = (n_rows, batch_size)
            vec_names = ("q", "v", "tau", "q_d", "v_d")
            sca_names = ("sdf", "phase", "force")
            layout: Layout = [
                *(((*shape, n), np.float64) for _ in vec_names),
                *((shape, np.float64) for _ in sca_names),
                (shape, np.bool_),
            ]
            arena = log_arenas().take(carve_size(layout))
            arrays = carve(arena, layout)
            self._vec = dict(zip(vec_names, arrays[:5], strict=True))
            self._sca = dict(zip(sca_names, arrays[5:8], strict=True))
            self._contact = arrays[8]
            del arena, arrays
            # The first write to a fresh page costs a page fault (on a VM that hands freed
            # memory back to its host, ~10 µs a page: a fifth of a 1024-robot step). With
            # the native extension the pages of the next rows are faulted in ahead, blocks
            # of PREFAULT_BYTES, by ``threads`` threads at once (free when the arena was
            # reused: its pages are mapped).
            from impactpb.sim import native

            module = native.load()
            self._touch = None if module is None else module.touch
            self._touch_threads = max(1, int(threads))
            arrays = [*self._vec.values(), *self._sca.values(), self._contact]
            self._row_spans = [(int(a.ctypes.data), int(a.strides[0])) for a in arrays]
            row_bytes = sum(stride for _, stride in self._row_spans)
            self._prefault_rows = max(1, self.PREFAULT_BYTES // max(1, row_bytes))
            self._prefaulted = 0
            self._n_rows = n_rows
        else:
            # one (cap, 5n) matrix [q | v | tau | q_d | v_d] and Python lists of scalars
            self._mat = np.full((n_rows + 16, 5 * n), np.nan)
            self._sdf: list[float] = []
            self._phase: list[float] = []
            self._force: list[float] = []
            self._in_contact: list[bool] = []

    # ------------------------------------------------------------------------------ rows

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
        """Append one row: (n,) vectors and scalars (single), or (B, n) and (B,) (batch).

        Args:
            t: Time [s].
            q: Joint positions [rad].
            v: Joint velocities [rad/s].
            tau: Held torque [N·m].
            q_d: Desired positions [rad].
            v_d: Desired velocities [rad/s].
            sdf: Signed distance [m].
            phase: Phase s [s].
            in_contact: Sustained-contact flag.
            force: Normal contact force [N].
            kind: Row kind (``ROW_*`` of :mod:`~.trajectory`).
        """
        k = self.rows
        if self.batched:
            if k >= self._prefaulted and self._touch is not None:
                self._prefault(k)
            vec = self._vec
            vec["q"][k] = q
            vec["v"][k] = v
            vec["tau"][k] = tau
            vec["q_d"][k] = q_d
            vec["v_d"][k] = v_d
            sca = self._sca
            sca["sdf"][k] = sdf
            sca["phase"][k] = phase
            sca["force"][k] = force
            self._contact[k] = in_contact
        else:
            mat = self._mat if k < self._mat.shape[0] else self._grow()
            np.concatenate((q, v, tau, q_d, v_d), out=mat[k])
            self._sdf.append(sdf)
            self._phase.append(phase)
            self._force.append(force)
            self._in_contact.append(in_contact)
        self._t.append(t)
        self._kind.append(kind)
        self.rows = k + 1

    def _prefault(self, k: int) -> None:
        """Fault in the pages of batch rows ``k`` .. ``k + _prefault_rows`` (not yet written)."""
        end = min(k + self._prefault_rows, self._n_rows)
        touch, threads = self._touch, self._touch_threads
        assert touch is not None
        for address, stride in self._row_spans:
            touch(address + k * stride, (end - k) * stride, threads)
        self._prefaulted = end

    def _grow(self) -> FloatArray:
        """Double the single-run row matrix (amortised O(1) appends); returns the new one."""
        mat = self._mat
        grown = np.full((2 * mat.shape[0], mat.shape[1]), np.nan)
        grown[: mat.shape[0]] = mat
        self._mat = grown
        return grown

    def row_single(
        self,
        t: float,
        x: FloatArray,
        tau: FloatArray,
        desired: FloatArray,
        sdf: float,
        phase: float,
        in_contact: bool,
        force: float,
    ) -> None:
        """Append a tick row of a single run from ``x = [q | q̇]`` (2n,) and ``desired``.

        The simulator's per-tick path: ``desired`` starts with ``[q_d | q̇_d]`` (2n,) (the
        stacked reference, possibly followed by ``q̈_d``), so a row is three copies.
        Same units as :meth:`row`.
        """
        k = self.rows
        mat = self._mat if k < self._mat.shape[0] else self._grow()
        n2, n3 = self._n2, self._n3
        r = mat[k]
        r[:n2] = x
        r[n2:n3] = tau
        r[n3:] = desired[:n2]
        self._sdf.append(sdf)
        self._phase.append(phase)
        self._force.append(force)
        self._in_contact.append(in_contact)
        self._t.append(t)
        self._kind.append(ROW_TICK)
        self.rows = k + 1

    # ------------------------------------------------------------------------------ events

    def impact(
        self,
        robot: int,
        t: float,
        q: FloatArray,
        v_pre: FloatArray,
        v_post: FloatArray,
        ke_pre: float,
        ke_post: float,
        impulse: float,
        speed_pre: float,
        speed_post: float,
        cycle_time: float,
    ) -> None:
        """Record an impact (units as in :mod:`~.trajectory`)."""
        self._impacts[robot].append(
            (t, np.array(q), np.array(v_pre), np.array(v_post), ke_pre, ke_post, impulse,
             speed_pre, speed_post, cycle_time)
        )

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
        out: dict[str, Any] = {
            "t": np.array(self._t, dtype=np.float64),
            "kind": np.array(self._kind, dtype=np.int8),
        }
        if self.batched:
            # views of the recorder's buffers (of its log arena: the trajectory keeps it busy)
            for name, arr in self._vec.items():
                out[name] = arr[:k].transpose(1, 0, 2)
            for name, sarr in self._sca.items():
                out[name] = sarr[:k].T
            out["in_contact"] = self._contact[:k].T
            # hand the arena over: from now on only the trajectory's views keep it busy
            # (a run object caught in a reference cycle must not hold it until the GC runs)
            self._vec, self._sca = {}, {}
            self._contact = np.empty((0, 0), dtype=bool)
            self._touch = None
        else:
            for j, name in enumerate(("q", "v", "tau", "q_d", "v_d")):
                out[name] = np.ascontiguousarray(self._mat[:k, j * n : (j + 1) * n])
            out["sdf"] = np.array(self._sdf, dtype=np.float64)
            out["phase"] = np.array(self._phase, dtype=np.float64)
            out["force"] = np.array(self._force, dtype=np.float64)
            out["in_contact"] = np.array(self._in_contact, dtype=bool)

        counts = [len(x) for x in self._impacts]
        kmax = max(counts) if self.batched else counts[0]
        lead = (self.batch_size,) if self.batched else ()
        scalars = {
            name: np.full((*lead, kmax), np.nan)
            for name in (
                "impact_t", "impact_ke_pre", "impact_ke_post", "impact_impulse",
                "impact_speed_pre", "impact_speed_post", "cycle_times",
            )
        }
        vectors = {
            name: np.full((*lead, kmax, n), np.nan)
            for name in ("impact_q", "impact_v_pre", "impact_v_post")
        }
        robots = range(self.batch_size) if self.batched else range(1)
        for b in robots:
            for j, rec in enumerate(self._impacts[b]):
                idx = (b, j) if self.batched else (j,)
                t, q, v_pre, v_post, ke_pre, ke_post, impulse, sp_pre, sp_post, cyc = rec
                scalars["impact_t"][idx] = t
                vectors["impact_q"][idx] = q
                vectors["impact_v_pre"][idx] = v_pre
                vectors["impact_v_post"][idx] = v_post
                scalars["impact_ke_pre"][idx] = ke_pre
                scalars["impact_ke_post"][idx] = ke_post
                scalars["impact_impulse"][idx] = impulse
                scalars["impact_speed_pre"][idx] = sp_pre
                scalars["impact_speed_post"][idx] = sp_post
                scalars["cycle_times"][idx] = cyc
        out.update(scalars)
        out.update(vectors)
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
