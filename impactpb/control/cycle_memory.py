"""The learning memory of the repetitive controller: eq. (33) on a phase grid.

The feedforward of the repetitive controller (:mod:`impactpb.control.repetitive`) is
learned across cycles of *different lengths* (eq. (33))::

    u_i(s) = u_m(s) − β (Δq̇ + α Δq)_m(s)

where ``m`` is the latest earlier cycle whose length ``T_m ≥ s``; when no earlier
cycle is that long, ``u_i(s) = 0``. This is the same as one memory array
per robot over a phase grid: during cycle ``i`` each call records
``w_i(s) = u_i(s) − β(Δq̇ + αΔq)(s)``, and when cycle ``j`` ends the memory is
overwritten on ``[0, T_j]`` with the recorded ``w_j``. The memory then holds, at each
phase, the ``w`` of the latest cycle that reached that phase, which is ``u_i`` of
eq. (33). Before any cycle ended the memory is zero (``u_1 = u_0 = 0``).

Phase grid and index rule
-------------------------
The grid has spacing ``dt`` [s] (the control period) and points ``k·dt`` for
``k = 0 … K−1`` with ``K = ⌈horizon/dt⌉ + 1``, so it covers ``[0, horizon]``. The
controller runs on a fixed clock, so after an impact at a time that is not a tick
the phases of a cycle fall at ``s = δ + j·dt`` (``0 < δ ≤ dt``) up to round-off. A
plain nearest-index rule ``round(s/dt)`` would be ambiguous when ``δ ≈ dt/2``: two
consecutive ticks could then round to the same index (or skip one) through
round-off alone. The rule used here is *cycle-anchored nearest index*: the first
call of a cycle (per robot) fixes the anchor ``a = s₀ − round(s₀/dt)·dt`` (so
``|a| ≤ dt/2``) and every phase of that cycle maps to ``k = round((s − a)/dt)``.
For ticks ``s_j = s₀ + j·dt + ε_j`` this gives ``k_j = k₀ + j + round(ε_j/dt) =
k₀ + j`` whenever the round-off ``|ε_j| < dt/2``: consecutive ticks never collide
and never skip (tested). A phase off the tick lattice maps to the nearest lattice
point of its cycle. Stored and read values therefore refer to phases within
``dt/2`` of the grid point.

Commit rule
-----------
When cycle ``j`` of length ``T_j`` ends, its record (only the samples at phases
``s ≤ T_j``: a call made after the impact instant, before ``end_cycle``, is dropped)
updates the memory by the :class:`~impactpb.control.learning_update.LearningRule`.
``update="literal"`` is the rule above on the grid: the grid points ``k·dt ≤ T_j`` are
overwritten, so grid point ``k`` holds the ``w`` of the latest cycle ``m`` with
``T_m ≥ k·dt`` (:func:`~impactpb.control.learning_update.commit_literal`). On long runs it
diverges; the default ``update="causal"`` pairs ``u(k)`` with the error of tick ``k + 1``
and keeps the memory on the phases the next cycle's ticks read (:attr:`phase_offset`), and
an optional zero-phase Q-filter and leakage act on the committed stretch: see
:mod:`impactpb.control.learning_update`. A cycle in which nothing was recorded leaves the
memory unchanged.

A phase beyond ``horizon`` (or whose index falls outside the grid, e.g. a phase
below ``−dt/2``) gets feedforward 0 and records nothing.

"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.control.arguments import (
    FloatArray,
    check_batch_size,
    check_cycle_end,
    check_joint_count,
    validate_scalar,
)
from impactpb.control.learning_update import (
    COMMIT_TOL,
    DEFAULT_FILTER,
    DEFAULT_FILTER_CUTOFF,
    DEFAULT_LEAKAGE,
    DEFAULT_UPDATE,
    LearningRule,
    commit_cycle,
    learning_rule,
)
from impactpb.errors import ConfigError

__all__ = ["COMMIT_TOL", "MAX_GRID_POINTS", "CycleMemory"]

#: Largest phase grid accepted (points per robot), to catch a dt/horizon mix-up early.
MAX_GRID_POINTS = 10_000_000


class CycleMemory:
    """Per-robot learning memory of eq. (33) on a phase grid of spacing ``dt``.

    See the module docstring for the grid, the index rule and the commit rule, and
    :mod:`impactpb.control.learning_update` for the update applied at each commit.

    Attributes:
        n: Number of joints.
        dt: Grid spacing [s] (the control period).
        horizon: Last phase that is stored [s] (typically ``Td + Ts``).
        size: Number of grid points ``K``.
        batch_size: Number of robots ``B``.
        rule: The :class:`~impactpb.control.learning_update.LearningRule` (update,
            Q-filter, leakage).
    """

    def __init__(
        self,
        n: int,
        dt: float,
        horizon: float,
        batch_size: int = 1,
        *,
        update: str = DEFAULT_UPDATE,
        filter: str = DEFAULT_FILTER,
        filter_cutoff: float = DEFAULT_FILTER_CUTOFF,
        leakage: float = DEFAULT_LEAKAGE,
        prefix: str = "controller.",
    ) -> None:
        """Create an empty (zero) memory.

        Args:
            n: Number of joints.
            dt: Grid spacing [s], > 0.
            horizon: Stored phase range ``[0, horizon]`` [s], >= ``dt``.
            batch_size: Number of robots ``B``.
            update: ``"causal"`` (default) or ``"literal"`` (eq. (33) sampled at the
                same tick), see :mod:`impactpb.control.learning_update`.
            filter: Q-filter of the committed stretch: ``"none"`` (default) or
                ``"gaussian"``.
            filter_cutoff: −3 dB frequency of the Gaussian Q-filter [Hz], > 0.
            leakage: ``γ`` in ``[0, 1)``: ``u ← (1 − γ)u + increment`` at each commit.
            prefix: Field prefix of error messages.

        Raises:
            ConfigError: If an argument is out of range.
        """
        self.n = check_joint_count(n, prefix)
        self.dt = validate_scalar(dt, "dt", prefix, positive=True)
        self.horizon = validate_scalar(horizon, "horizon", prefix, positive=True)
        if self.horizon < self.dt:
            raise ConfigError(
                f"{prefix}horizon",
                f"expected at least one control period dt = {self.dt:g} s, got "
                f"{self.horizon:g} s",
            )
        size = math.ceil(self.horizon / self.dt - 1e-9) + 1
        if size > MAX_GRID_POINTS:
            raise ConfigError(
                f"{prefix}dt",
                f"horizon / dt = {self.horizon:g} / {self.dt:g} gives {size} grid points, "
                f"more than {MAX_GRID_POINTS}",
            )
        self.size = int(size)
        self.rule: LearningRule = learning_rule(update, filter, filter_cutoff, leakage,
                                                self.dt, prefix)
        grid = np.arange(self.size, dtype=np.float64) * self.dt
        grid.setflags(write=False)
        self._grid = grid
        self.batch_size = 0
        self.reset(batch_size)

    # ------------------------------------------------------------------ state
    def reset(self, batch_size: int) -> None:
        """Zero the memory, drop the cycle history and size the memory for ``batch_size``."""
        b = check_batch_size(batch_size)
        self.batch_size = b
        self._memory = np.zeros((b, self.size, self.n))
        self._record = np.zeros((b, self.size, self.n))
        self._record_phase = np.full((b, self.size), np.inf)
        self._recorded = np.zeros((b, self.size), dtype=bool)
        self._anchor = np.full(b, np.nan)
        self._last = np.full(b, -1, dtype=np.intp)
        self._offset = np.zeros(b)  # phase of grid point 0 as the next cycle reads it [s]
        self._held = np.full(b, np.nan)  # fractional grid index of the tick held across
        self._rows = np.arange(b)
        self._history: list[list[float]] = [[] for _ in range(b)]
        # row views of a single robot's arrays (the lean path of RepetitiveController)
        self._one = (self._memory[0], self._record[0], self._record_phase[0], self._recorded[0])

    @property
    def phase_grid(self) -> FloatArray:
        """Phases of the grid points ``k·dt`` ``(K,)`` [s] (read-only)."""
        return self._grid

    @property
    def buffers(self) -> tuple[NDArray[Any], ...]:
        """The live (writable) buffers of all robots, for the simulator's native ticks.

        ``(memory (B, K, n), record (B, K, n), record_phase (B, K), recorded (B, K) bool,
        anchor (B,), last (B,) intp)``: what :meth:`locate`, :meth:`read` and :meth:`record`
        read and write. A caller writing them must follow those rules exactly (the
        simulator's compiled ticks do, see :mod:`impactpb.sim.kernel`); valid until the
        next :meth:`reset`.
        """
        return (self._memory, self._record, self._record_phase, self._recorded,
                self._anchor, self._last)

    @property
    def memory(self) -> FloatArray:
        """The feedforward memory ``(B, K, n)`` [N·m] (read-only view).

        Row ``b``, index ``k`` is the feedforward the next cycle of robot ``b`` uses at
        its tick of phase ``phase_offset[b] + k·dt`` (``phase_offset`` is 0 with
        ``update="literal"``, where it is the ``w`` of the latest finished cycle that
        reached phase ``k·dt``).
        """
        view = self._memory.view()
        view.setflags(write=False)
        return view

    @property
    def phase_offset(self) -> FloatArray:
        """Phase [s] at which the next cycle of each robot reads grid point 0, ``(B,)``.

        In ``[−dt/2, dt/2]``: the anchor its first tick will have (``update="causal"``);
        always 0 with ``update="literal"``. Read-only copy.
        """
        out = self._offset.copy()
        out.setflags(write=False)
        return out

    @property
    def cycle_history(self) -> tuple[FloatArray, ...]:
        """Lengths ``T_j`` [s] of the finished cycles, one read-only array per robot."""
        out = []
        for h in self._history:
            a = np.array(h, dtype=np.float64)
            a.setflags(write=False)
            out.append(a)
        return tuple(out)

    @property
    def last_indices(self) -> NDArray[np.intp]:
        """Grid index used by each robot's latest call, ``-1`` if none or beyond horizon."""
        view = self._last.copy()
        view.setflags(write=False)
        return view

    # ------------------------------------------------------------ index rules
    def phase_index(self, s: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
        """Plain nearest grid index of arbitrary phases (no cycle anchor).

        Args:
            s: Phases [s], any shape.

        Returns:
            ``(k, valid)``: indices (0 where invalid) and whether the phase is on the
            stored range ``[−dt/2, horizon]``.
        """
        s_a = np.asarray(s, dtype=np.float64)
        k = np.rint(s_a / self.dt)
        valid = (s_a <= self.horizon) & (k >= 0) & (k < self.size)
        return np.where(valid, k, 0).astype(np.intp), valid

    def locate(self, s: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
        """Cycle-anchored grid indices of the current phases of all robots.

        The first call of a cycle fixes each robot's anchor (module docstring).

        Args:
            s: Phases ``(B,)`` [s].

        Returns:
            ``(k, valid)`` of shape ``(B,)``; ``k`` is 0 where not valid.
        """
        anchor = self._anchor
        new = np.isnan(anchor)
        if new.any():
            s_new = s[new]
            anchor[new] = s_new - np.rint(s_new / self.dt) * self.dt
        k = np.rint((s - anchor) / self.dt)
        valid = (s <= self.horizon) & (k >= 0) & (k < self.size)
        if valid.all():
            k_int = k.astype(np.intp)
            self._last[:] = k_int
        else:
            k_int = np.where(valid, k, 0).astype(np.intp)
            self._last[:] = np.where(valid, k_int, -1)
        return k_int, valid

    def locate_one(self, s: float) -> int:
        """:meth:`locate` for a batch of one robot and a float phase (the lean path).

        Same rule and the same float operations (Python's ``round`` is numpy's ``rint``:
        round half to even), so the index equals that of :meth:`locate` bit for bit.

        Args:
            s: Phase [s].

        Returns:
            The grid index, or -1 when the phase is not on the stored range.
        """
        anchor = self._anchor
        dt = self.dt
        if not (math.isfinite(s) and s <= self.horizon):
            if math.isnan(float(anchor[0])) and math.isfinite(s):
                anchor[0] = s - round(s / dt) * dt
            self._last[0] = -1
            return -1
        a = float(anchor[0])
        if a != a:
            a = s - round(s / dt) * dt
            anchor[0] = a
        k = round((s - a) / dt)
        if not 0 <= k < self.size:
            k = -1
        self._last[0] = k
        return k

    # -------------------------------------------------------------- read/write
    def read(self, k: NDArray[np.intp], valid: NDArray[np.bool_]) -> FloatArray:
        """Feedforward ``u_i`` ``(B, n)`` [N·m] at indices ``k`` (0 where not valid)."""
        u = self._memory[self._rows, k]
        if not valid.all():
            u[~valid] = 0.0
        return u

    def record(
        self,
        s: FloatArray,
        k: NDArray[np.intp],
        valid: NDArray[np.bool_],
        increment: FloatArray,
    ) -> None:
        """Record the learning increment ``(B, n)`` [N·m] at indices ``k`` (valid rows).

        The increment is ``w_i(s) − u_i(s) = −β(Δq̇ + αΔq)(s)`` (eq. (33)); since the
        memory does not change during a cycle, ``memory[k] + increment`` is ``w_i`` at
        grid point ``k``.
        """
        if valid.all():
            rows, kk, inc, ss = self._rows, k, increment, s
        else:
            rows = np.flatnonzero(valid)
            if rows.size == 0:
                return
            kk, inc, ss = k[rows], increment[rows], s[rows]
        self._record[rows, kk] = inc
        self._record_phase[rows, kk] = ss
        self._recorded[rows, kk] = True

    def end_cycle(self, robots: ArrayLike, cycle_time: ArrayLike) -> None:
        """Commit the cycle that just ended for the given robots.

        Updates each robot's memory from the increments recorded during the cycle at
        phases ``s ≤ T_j`` by the :attr:`rule` (:mod:`impactpb.control.learning_update`;
        ``update="literal"``: eq. (33) on the grid points ``k·dt ≤ T_j``, see the module
        docstring), clears the recording and the anchor, and appends ``T_j`` to the
        history.

        Args:
            robots: Int indices of the robots whose cycle ended.
            cycle_time: Cycle lengths ``T_j`` ``(len(robots),)`` [s].

        Raises:
            ConfigError: If an index is out of range or repeated, or a time is not
                positive and finite.
        """
        r, t = check_cycle_end(robots, cycle_time, self.batch_size)
        for b, tb in zip(r.tolist(), t.tolist(), strict=True):
            self._commit(b, tb)
            self._history[b].append(float(tb))
        self._recorded[r] = False
        self._record_phase[r] = np.inf
        self._anchor[r] = np.nan
        self._last[r] = -1

    def _commit(self, b: int, length: float) -> None:
        """Update robot ``b``'s memory with the cycle of length ``length`` that just ended.

        Everything is written in place: the simulator's native ticks hold the buffers.
        """
        samples = np.flatnonzero(
            self._recorded[b] & (self._record_phase[b] <= length + COMMIT_TOL)
        )
        if samples.size:
            self._held[b], self._offset[b] = commit_cycle(
                self.rule, self._memory[b], self._record[b], samples, length, self.dt,
                float(self._held[b]), float(self._anchor[b]), float(self._offset[b]),
            )

    def feedforward(self, s: ArrayLike, robot: int | None = None) -> FloatArray:
        """Feedforward the next cycle would use at phases ``s`` (nearest grid point).

        The grid point of phase ``s`` is ``round((s − phase_offset)/dt)``.

        Args:
            s: Phases [s], any shape ``S``.
            robot: A batch row, or ``None`` for all robots.

        Returns:
            ``(B, *S, n)`` (``robot=None``) or ``(*S, n)`` [N·m]; 0 beyond the horizon.
        """
        if robot is not None and not 0 <= robot < self.batch_size:
            raise ConfigError("feedforward.robot", f"expected an index in [0, "
                                                   f"{self.batch_size}), got {robot}")
        s_a = np.asarray(s, dtype=np.float64)
        out = []
        for b in range(self.batch_size) if robot is None else [robot]:
            k, valid = self.phase_index(s_a - self._offset[b])
            valid &= s_a <= self.horizon
            u = self._memory[b, k]
            u[~valid] = 0.0
            out.append(u)
        return out[0] if robot is not None else np.stack(out)
