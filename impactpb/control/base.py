"""The controller API: the :class:`Controller` protocol and its abstract base class.

Every controller of :mod:`impactpb.control` is *model-free*: it sees only the
measured joint state ``(q, q̇)``, the desired state ``(q_d, q̇_d)`` of eq. (8) and the
phase ``s`` of the current cycle. This module (and the whole package) therefore
imports nothing that knows the robot model; a test parses the imports to enforce it.

Array convention (``docs/architecture.md``): the simulator works on batches, so
:meth:`Controller.torque` takes ``s`` of shape ``(B,)`` and ``q, v, q_d, v_d`` of
shape ``(B, n)`` and returns ``tau`` of shape ``(B, n)``.

:class:`Controller` is the structural protocol the simulator accepts (any object with
``n``, ``reset``, ``torque`` and ``end_cycle``). :class:`BaseController` implements it
for the shipped controllers: the public methods, their argument checks and their
docstrings are written once there; a subclass implements only the control law
(:meth:`BaseController._torque`) and, when it keeps state, what differs.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from impactpb.control.arguments import FloatArray, check_batch_size, check_state_arrays

__all__ = ["BaseController", "Controller", "FloatArray"]

#: ``(s, q, v, q_d, v_d)`` as float arrays of checked shapes.
StateArrays = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


@runtime_checkable
class Controller(Protocol):
    """A batched, model-free joint-torque controller (``docs/architecture.md``).

    Attributes:
        n: Number of joints.
    """

    n: int

    def reset(self, batch_size: int) -> None:
        """Forget all state and prepare for ``batch_size`` robots."""
        ...

    def torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
    ) -> FloatArray:
        """Joint torques ``(B, n)`` [N·m] for phases ``s`` ``(B,)`` [s] and states ``(B, n)``."""
        ...

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        """Close the cycle of the batch rows ``robots`` whose lengths were ``cycle_time`` [s]."""
        ...


class BaseController(ABC):
    """Abstract base of the shipped controllers: one :class:`Controller`, checked.

    Subclasses implement :meth:`_torque`, the control law on checked float64 arrays.
    A stateful one overrides :meth:`_reset` (size its state) and :meth:`end_cycle`
    (record the finished cycles), and :meth:`_checked_state` when it needs other
    checks (e.g. the batch size of its state).

    Attributes:
        n: Number of joints.
        torque_limit: ``τ_max`` ``(n,)`` [N·m] at which :meth:`torque` saturates the
            commanded torque (``|τ_j| ≤ τ_max,j``), or None (no saturation, the paper).
    """

    n: int
    torque_limit: FloatArray | None = None

    def reset(self, batch_size: int) -> None:
        """Forget all state and prepare for ``batch_size`` robots.

        Args:
            batch_size: Number of robots ``B``.

        Raises:
            ConfigError: If ``batch_size`` is not an integer >= 1.
        """
        self._reset(check_batch_size(batch_size))

    def _reset(self, batch_size: int) -> None:
        """Size the state for ``batch_size`` (checked) robots; stateless: nothing to do."""

    def torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
    ) -> FloatArray:
        """Joint torques of the control law (see the class) for the current states.

        Args:
            s: Phases ``(B,)`` [s] since each robot's latest impact (eq. (8)).
            q: Joint positions ``(B, n)`` [rad].
            v: Joint velocities ``(B, n)`` [rad/s].
            q_d: Desired positions ``(B, n)`` [rad].
            v_d: Desired velocities ``(B, n)`` [rad/s].

        Returns:
            ``τ`` of shape ``(B, n)`` [N·m].

        Raises:
            ConfigError: If a shape does not match (or, for a stateful controller, ``B``
                differs from the size given to :meth:`reset`).
        """
        s_a, q_a, v_a, qd_a, vd_a = self._checked_state(s, q, v, q_d, v_d)
        tau = self._torque(s_a, q_a, v_a, qd_a, vd_a)
        limit = self.torque_limit
        if limit is not None:  # the commanded torque saturates at |τ_j| ≤ τ_max,j
            np.clip(tau, -limit, limit, out=tau)
        return tau

    def _checked_state(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> StateArrays:
        """The arguments of :meth:`torque` as float arrays of checked shapes."""
        return check_state_arrays(self.n, s, q, v, q_d, v_d)

    @abstractmethod
    def _torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """The control law on checked float64 arrays (the body of :meth:`torque`).

        Args:
            s: Phases ``(B,)`` [s].
            q: Joint positions ``(B, n)`` [rad].
            v: Joint velocities ``(B, n)`` [rad/s].
            q_d: Desired positions ``(B, n)`` [rad].
            v_d: Desired velocities ``(B, n)`` [rad/s].
            out: Optional ``(B, n)`` array that receives ``τ`` (not aliasing the inputs).

        Returns:
            ``τ`` ``(B, n)`` [N·m] (``out`` when given).
        """

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        """Close the cycle of the batch rows ``robots`` whose lengths were ``cycle_time`` [s].

        Stateless controllers record nothing.

        Args:
            robots: Int indices of the batch rows whose cycle just ended.
            cycle_time: Lengths ``T_j`` of those cycles [s].
        """
