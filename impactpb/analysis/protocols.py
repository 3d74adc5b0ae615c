"""What the diagnostics read: a single-robot trajectory log and a reference motion.

Structural types, so that the diagnostics accept a :class:`impactpb.sim.Trajectory`
(sliced to one robot with ``trajectory.robot(i)``) or any log with the same arrays. A
batch log (``q`` of shape ``(B, N, n)``) is refused by :func:`require_single` with a
:class:`BatchTrajectoryError` that names the function and says to pass
``traj.robot(i)`` (issue 12): every public function of :mod:`impactpb.analysis` that
takes a trajectory calls it first.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from impactpb.errors import InputError

__all__ = [
    "BatchTrajectoryError",
    "FloatArray",
    "ReferenceLike",
    "TrajectoryLike",
    "require_single",
]

FloatArray = NDArray[np.float64]


class BatchTrajectoryError(InputError, ValueError):
    """A diagnostic that reads one robot's log was given a batch log.

    Attributes:
        function: The function that refused it.
        robots: Number of robots of the batch.
    """

    def __init__(self, function: str, robots: int) -> None:
        self.function = function
        self.robots = robots
        super().__init__(
            f"impactpb.analysis.{function}: expected a single-robot trajectory, got a batch "
            f"of {robots} robots (q of shape (B, N, n)); pass traj.robot(i) for robot i"
        )


def require_single(traj: Any, function: str) -> None:
    """Refuse a batch trajectory (``is_batch`` true, or ``q`` of shape ``(B, N, n)``).

    Args:
        traj: The log given to ``function``.
        function: Name of the calling function (for the message).

    Raises:
        BatchTrajectoryError: ``traj`` holds several robots.
    """
    shape = np.shape(getattr(traj, "q", 0.0))
    if bool(getattr(traj, "is_batch", False)) or len(shape) == 3:
        raise BatchTrajectoryError(function, int(shape[0]) if len(shape) == 3 else 0)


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
