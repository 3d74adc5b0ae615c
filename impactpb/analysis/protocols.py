"""What the diagnostics read: a single-robot trajectory log and a reference motion.

Structural types, so that the diagnostics accept a :class:`impactpb.sim.Trajectory`
(sliced to one robot with ``trajectory.robot(i)``) or any log with the same arrays.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray", "ReferenceLike", "TrajectoryLike"]

FloatArray = NDArray[np.float64]


class ReferenceLike(Protocol):
    """A reference motion q_r(s): its period T_d [s], overrun T_s [s] and evaluation."""

    period: float
    overrun: float

    def evaluate(self, s: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q_r, q̇_r, q̈_r)`` at phase ``s`` [s]."""
        ...


class TrajectoryLike(Protocol):
    """A single-robot log: rows (N, n) at times ``t`` (N,) [s], and one entry per impact."""

    @property
    def t(self) -> FloatArray:
        """Log times (N,) [s]."""
        ...

    @property
    def q(self) -> FloatArray:
        """Joint positions (N, n) [rad]."""
        ...

    @property
    def v(self) -> FloatArray:
        """Joint velocities (N, n) [rad/s]."""
        ...

    @property
    def tau(self) -> FloatArray:
        """Applied torques (N, n) [N·m]."""
        ...

    @property
    def q_d(self) -> FloatArray:
        """Desired positions (N, n) [rad] (NaN without a reference)."""
        ...

    @property
    def v_d(self) -> FloatArray:
        """Desired velocities (N, n) [rad/s]."""
        ...

    @property
    def impact_t(self) -> FloatArray:
        """Impact times t_si [s] (non-finite entries are ignored)."""
        ...

    @property
    def impact_q(self) -> FloatArray:
        """Positions at the impacts [rad]."""
        ...

    @property
    def impact_v_pre(self) -> FloatArray:
        """Velocities just before the impacts [rad/s]."""
        ...

    @property
    def impact_v_post(self) -> FloatArray:
        """Velocities just after the impacts [rad/s]."""
        ...

    @property
    def cycle_times(self) -> FloatArray:
        """Cycle times T_i = t_si − t_s(i−1) [s]."""
        ...
