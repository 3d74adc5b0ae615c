"""The repetitive (iterative-learning) controller of eqs. (32)-(33).

The torque of cycle ``i`` is (eq. (32))::

    τ(t) = −K_v Δq̇ − K_p Δq + u_i(s),      s = t − t_s(i−1)

and the feedforward is learned across cycles of *different lengths* (eq. (33))::

    u_i(s) = u_m(s) − β (Δq̇ + α Δq)_m(s)

where ``m`` is the latest earlier cycle whose length ``T_m ≥ s``; when no earlier
cycle is that long, ``u_i(s) = 0``. The learning gain ``β`` is the paper's scalar, one
value per joint (a diagonal matrix: joints whose inertias differ by orders of magnitude
each get their own, see ``docs/gains.md``) or a symmetric positive-semidefinite matrix.
The PD part is
:class:`~impactpb.control.pd.PassivityPD`; the learning memory, its phase grid, index
rule and commit rule are :class:`~impactpb.control.cycle_memory.CycleMemory`.

Sampled on the control ticks with a zero-order hold, the literal law (33) diverges on long
runs; the default ``update="causal"`` learns ``u(k)`` from the error of tick ``k + 1``, and
an optional zero-phase Q-filter (``filter="gaussian"``, ``filter_cutoff`` [Hz]) and a
leakage ``γ`` act on each committed cycle: :mod:`impactpb.control.learning_update`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.control.arguments import (
    FloatArray,
    check_state_arrays,
    infer_joint_count,
    validate_scalar,
    validate_torque_limit,
)
from impactpb.control.base import BaseController, StateArrays
from impactpb.control.cycle_memory import CycleMemory
from impactpb.control.gains import Gain, validate_gain
from impactpb.control.learning_update import (
    DEFAULT_FILTER,
    DEFAULT_FILTER_CUTOFF,
    DEFAULT_LEAKAGE,
    DEFAULT_UPDATE,
)
from impactpb.control.pd import PassivityPD

__all__ = ["RepetitiveController"]


def _learning_gain(value: ArrayLike, n: int, prefix: str) -> tuple[float | FloatArray, Gain]:
    """``β`` of eq. (33) as given (float or read-only array) and as a :class:`Gain`.

    Raises:
        ConfigError: A scalar is negative or not finite, or a vector / matrix is not a
            valid PSD gain for ``n`` joints (field ``<prefix>beta``).
    """
    if np.ndim(value) == 0:
        if isinstance(value, np.ndarray):
            value = value.item()
        scalar = validate_scalar(value, "beta", prefix)
        return scalar, validate_gain(scalar, "beta", n, prefix)
    gain = validate_gain(value, "beta", n, prefix)
    given = gain.diagonal if np.ndim(value) == 1 else gain.matrix
    assert given is not None  # a 1-D gain is diagonal
    return given, gain


def _negated(beta: float | FloatArray, gain: Gain) -> float | FloatArray | None:
    """−β as applied to ``Δq̇ + αΔq`` (the learning increment of eq. (33)).

    A float (the paper's scalar), an ``(n,)`` row (diagonal β: elementwise) or None (a
    full matrix: a matrix product).
    """
    if isinstance(beta, float):
        return -beta
    return None if gain.diagonal is None else -gain.diagonal


class RepetitiveController(BaseController):
    """Repetitive controller of eqs. (32)-(33): PD feedback plus learned feedforward.

    :meth:`torque` applies eq. (32) and records ``w_i(s)`` for the learning law (33);
    :meth:`reset` zeros the memory and the history and sizes them for ``B`` robots.

    Attributes:
        n: Number of joints.
        kv: Velocity gain ``K_v`` [N·m·s/rad].
        kp: Position gain ``K_p`` [N·m/rad].
        alpha: ``α`` of eq. (33) [1/s].
        beta: Learning gain ``β`` of eq. (33) [N·m·s/rad] as given: a float (the paper's
            scalar) or a read-only ``(n,)`` / ``(n, n)`` array.
        learning_gain: ``β`` as a validated :class:`Gain` (the ``(n, n)`` matrix).
        dt: Phase-grid spacing [s] (the control period).
        horizon: Stored phase range [s] (typically ``Td + Ts``).
        update: Sampled form of the update (33), ``"causal"`` or ``"literal"``.
        filter: Robustness filter, ``"none"`` or ``"gaussian"``.
        filter_cutoff: −3 dB frequency of the Gaussian Q-filter [Hz].
        leakage: Leakage factor ``γ`` of each commit.
        cycle_memory: The :class:`CycleMemory`.
    """

    def __init__(
        self,
        kv: ArrayLike,
        kp: ArrayLike,
        alpha: float,
        beta: ArrayLike,
        dt: float,
        horizon: float,
        n: int | None = None,
        *,
        prefix: str = "controller.",
        torque_limit: ArrayLike | None = None,
        update: str = DEFAULT_UPDATE,
        filter: str = DEFAULT_FILTER,
        filter_cutoff: float = DEFAULT_FILTER_CUTOFF,
        leakage: float = DEFAULT_LEAKAGE,
    ) -> None:
        """Create the controller with an empty memory for one robot.

        Args:
            kv: ``K_v`` [N·m·s/rad]: scalar, ``(n,)`` diagonal or ``(n, n)`` matrix.
            kp: ``K_p`` [N·m/rad]: scalar, ``(n,)`` diagonal or ``(n, n)`` matrix.
            alpha: ``α`` [1/s] of eq. (33), >= 0.
            beta: Learning gain ``β`` [N·m·s/rad] of eq. (33): a scalar >= 0 (0 disables
                learning), ``(n,)`` values per joint or an ``(n, n)`` PSD matrix.
            dt: Phase-grid spacing [s]; use the control period.
            horizon: Phases ``[0, horizon]`` [s] are learned; use ``Td + Ts``.
            n: Number of joints; inferred from the gains when ``None``.
            prefix: Field prefix of error messages.
            torque_limit: Saturation ``τ_max`` [N·m] of the commanded torque, one value
                or ``n`` (None: none, the paper).
            update: ``"causal"`` (default: the feedforward of tick ``k`` learns from the
                error of tick ``k + 1``, the memory follows the tick lattice) or
                ``"literal"`` (eq. (33) sampled at the same tick; diverges on long runs).
            filter: ``"none"`` (default) or ``"gaussian"`` (zero-phase Q-filter of the
                committed cycle at ``filter_cutoff``).
            filter_cutoff: −3 dB frequency of the Q-filter [Hz], > 0.
            leakage: ``γ`` in ``[0, 1)`` of ``u ← (1 − γ)u + increment`` (default 0).

        Raises:
            ConfigError: If a gain or parameter is invalid.
        """
        self.n = infer_joint_count({"kv": kv, "kp": kp}, n, prefix)
        self._pd = PassivityPD(kv, kp, self.n, prefix=prefix)
        self.kv: Gain = self._pd.kv
        self.kp: Gain = self._pd.kp
        self.alpha = validate_scalar(alpha, "alpha", prefix)
        self.torque_limit = validate_torque_limit(torque_limit, self.n, prefix)
        self.beta, self.learning_gain = _learning_gain(beta, self.n, prefix)
        self._neg_beta = _negated(self.beta, self.learning_gain)
        self.cycle_memory = CycleMemory(
            self.n, dt, horizon, 1, update=update, filter=filter,
            filter_cutoff=filter_cutoff, leakage=leakage, prefix=prefix,
        )
        self.dt, self.horizon = self.cycle_memory.dt, self.cycle_memory.horizon

    def _reset(self, batch_size: int) -> None:
        """Zero the memory and the history; size them for ``batch_size`` robots."""
        self.cycle_memory.reset(batch_size)

    def _checked_state(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> StateArrays:
        """The state arrays, with ``B`` the batch size of the memory (``reset``)."""
        return check_state_arrays(self.n, s, q, v, q_d, v_d, self.cycle_memory.batch_size)

    def _torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """Eqs. (32)-(33) on checked float64 arrays (the body of :meth:`torque`).

        A batch of one takes a scalar path through the memory
        (:meth:`_torque_one`); the numbers are those of the batched path, bit for bit.
        """
        dq = np.subtract(q, q_d)
        dv = np.subtract(v, v_d)
        if self.cycle_memory.batch_size == 1:
            return self._torque_one(float(s[0]), dq, dv, out)
        mem = self.cycle_memory
        k, valid = mem.locate(s)
        u = mem.read(k, valid)  # u_i(s), eq. (33)
        tau = self._pd.feedback_into(dq, dv, out)
        tau += u  # eq. (32)
        # w_i(s) = u_i(s) − β(Δq̇ + αΔq)(s), eq. (33); the memory stores the increment
        mem.record(s, k, valid, self._increment(dv + self.alpha * dq))
        return tau

    def _increment(self, e: FloatArray) -> FloatArray:
        """The learning increment ``−β e`` of eq. (33) for ``e = Δq̇ + αΔq`` ``(..., n)``."""
        neg = self._neg_beta
        if neg is None:  # row by row, the same sums for any batch size
            return -np.sum(e[..., None, :] * self.learning_gain.matrix, axis=-1)
        return neg * e

    def _torque_one(
        self, s0: float, dq: FloatArray, dv: FloatArray, out: FloatArray | None
    ) -> FloatArray:
        """Eqs. (32)-(33) for one robot at the phase ``s0`` [s], errors ``(1, n)``.

        Reads and writes the memory's row views of robot 0 directly (the lean path
        the simulator's compiled ticks reproduce, see :attr:`CycleMemory.buffers`).
        """
        mem = self.cycle_memory
        k1 = mem.locate_one(s0)
        tau = self._pd.feedback_into(dq, dv, out)  # eq. (32)
        if k1 < 0:
            tau += 0.0  # u_i = 0 off the grid (the batched path adds a zero row)
            return tau
        memory, record, record_phase, recorded = mem._one
        row = tau[0]
        row += memory[k1]  # u_i(s), eq. (33)
        # w_i(s) = u_i(s) − β(Δq̇ + αΔq)(s), eq. (33); the memory stores the increment
        inc = np.multiply(dq[0], self.alpha, out=record[k1])
        inc += dv[0]
        neg = self._neg_beta
        if neg is None:
            inc[:] = self._increment(inc)
        else:
            inc *= neg
        record_phase[k1] = s0
        recorded[k1] = True
        return tau

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        """Commit the finished cycles to memory (see :meth:`CycleMemory.end_cycle`).

        Args:
            robots: Int indices of the batch rows whose cycle just ended.
            cycle_time: Lengths ``T_j`` of those cycles [s].

        Raises:
            ConfigError: If an index is out of range or repeated, or a time is not
                positive and finite.
        """
        self.cycle_memory.end_cycle(robots, cycle_time)

    @property
    def update(self) -> str:
        """Sampled form of the update (33): ``"causal"`` or ``"literal"``."""
        return self.cycle_memory.rule.update

    @property
    def filter(self) -> str:
        """Robustness filter: ``"none"`` or ``"gaussian"``."""
        return self.cycle_memory.rule.filter

    @property
    def filter_cutoff(self) -> float:
        """−3 dB frequency of the Gaussian Q-filter [Hz]."""
        return self.cycle_memory.rule.filter_cutoff

    @property
    def leakage(self) -> float:
        """Leakage factor ``γ`` of each commit."""
        return self.cycle_memory.rule.leakage

    @property
    def memory(self) -> FloatArray:
        """The feedforward memory ``(B, K, n)`` [N·m] (read-only view)."""
        return self.cycle_memory.memory

    @property
    def phase_grid(self) -> FloatArray:
        """Phases of the memory's grid points ``(K,)`` [s] (read-only)."""
        return self.cycle_memory.phase_grid

    @property
    def cycle_history(self) -> tuple[FloatArray, ...]:
        """Lengths ``T_j`` [s] of the finished cycles, one read-only array per robot."""
        return self.cycle_memory.cycle_history

    def feedforward(self, s: ArrayLike, robot: int | None = None) -> FloatArray:
        """Learned feedforward at phases ``s`` [s]: ``(B, *S, n)`` or ``(*S, n)`` [N·m]."""
        return self.cycle_memory.feedforward(s, robot)

    def __repr__(self) -> str:
        beta = self.beta if isinstance(self.beta, float) else self.beta.tolist()
        flt = "none" if self.filter == "none" else f"{self.filter} {self.filter_cutoff:g} Hz"
        return (
            f"RepetitiveController(n={self.n}, alpha={self.alpha:g}, beta={beta}, "
            f"dt={self.dt:g}, horizon={self.horizon:g}, update={self.update}, "
            f"filter={flt}, leakage={self.leakage:g})"
        )
