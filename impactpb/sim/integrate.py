"""Fixed-step RK4 for ``q̈ = a(q, q̇, τ)`` with the torque held, and the free dynamics.

:class:`RK4` is the stepping core, written against an acceleration callback and
preallocated for one array shape (``(n,)`` for one robot, ``(B, n)`` for a batch). It only
uses elementwise numpy operations, so one robot stepped alone and the same robot stepped as a
row of a batch give bitwise identical results.

The free dynamics of eq. (3), ``q̈ = ABA(q, q̇, τ − D q̇)``:

* :class:`FreeDynamics` — one robot, ``pin.aba`` on a private ``pin.Data`` of the robot's
  model (the lean path: no validation, no copies);
* :class:`BatchFreeDynamics` — a batch through ``pin.abaInParallel`` on the robot's
  ``ModelPool``; the ``(B, n)`` row-major state is handed over as its ``(n, B)``
  column-major transpose without a copy.

Both use the WORLD convention of ABA (the variant ``abaInParallel`` runs), so they agree
bitwise.
"""

from __future__ import annotations

import math
from time import perf_counter
from typing import Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from impactpb.robot import Robot

__all__ = [
    "RK4",
    "Acceleration",
    "BatchFreeDynamics",
    "FreeDynamics",
    "SingleRK4",
    "StateBuffer",
    "ThreadTuner",
]

FloatArray = NDArray[np.float64]

_WORLD = pin.Convention.WORLD


class Acceleration(Protocol):
    """Acceleration callback of :class:`RK4`."""

    def __call__(self, q: FloatArray, v: FloatArray, tau: FloatArray, stage: int) -> FloatArray:
        """Joint acceleration q̈ [rad/s²] at ``(q [rad], q̇ [rad/s])`` under ``τ [N·m]``.

        ``stage`` (0..3) is the RK4 stage: arrays returned for different stages of one step
        must not alias each other, and must stay valid until the step ends.
        """
        ...


class RK4:
    """Classical 4th-order Runge-Kutta step for the second-order system ``q̈ = a(q, q̇, τ)``.

    Args:
        shape: Shape of ``q`` and ``q̇``: ``(n,)`` or ``(B, n)``.
        accel: The acceleration callback.
    """

    __slots__ = ("accel", "shape", "_q2", "_q3", "_q4", "_v2", "_v3", "_v4", "_w")

    def __init__(self, shape: tuple[int, ...], accel: Acceleration) -> None:
        self.accel = accel
        self.shape = tuple(shape)
        self._q2, self._q3, self._q4 = (np.empty(shape) for _ in range(3))
        self._v2, self._v3, self._v4 = (np.empty(shape) for _ in range(3))
        self._w = np.empty(shape)

    def step(
        self,
        q0: FloatArray,
        v0: FloatArray,
        tau: FloatArray,
        h: float,
        q1: FloatArray,
        v1: FloatArray,
    ) -> None:
        """One step of length ``h`` from ``(q0, v0)`` into ``(q1, v1)``.

        Args:
            q0: Start positions [rad] (not modified).
            v0: Start velocities [rad/s] (not modified).
            tau: Torque held over the step [N·m].
            h: Step length [s].
            q1: Output positions [rad]; must not alias ``q0`` or ``v0``.
            v1: Output velocities [rad/s]; must not alias ``q0`` or ``v0``.
        """
        acc = self.accel
        q2, q3, q4 = self._q2, self._q3, self._q4
        v2, v3, v4 = self._v2, self._v3, self._v4
        w = self._w
        half = 0.5 * h
        mul = np.multiply
        add = np.add
        a1 = acc(q0, v0, tau, 0)
        mul(v0, half, q2)
        add(q2, q0, q2)
        mul(a1, half, v2)
        add(v2, v0, v2)
        a2 = acc(q2, v2, tau, 1)
        mul(v2, half, q3)
        add(q3, q0, q3)
        mul(a2, half, v3)
        add(v3, v0, v3)
        a3 = acc(q3, v3, tau, 2)
        mul(v3, h, q4)
        add(q4, q0, q4)
        mul(a3, h, v4)
        add(v4, v0, v4)
        a4 = acc(q4, v4, tau, 3)
        sixth = h / 6.0
        # q1 = q0 + h/6 (v0 + 2 v2 + 2 v3 + v4), in the operation order of SingleRK4
        add(v2, v3, w)
        add(w, w, w)
        add(w, v0, w)
        add(w, v4, w)
        mul(w, sixth, w)
        add(q0, w, q1)
        # v1 = v0 + h/6 (a1 + 2 a2 + 2 a3 + a4)
        add(a2, a3, w)
        add(w, w, w)
        add(w, a1, w)
        add(w, a4, w)
        mul(w, sixth, w)
        add(v0, w, v1)


class StateBuffer:
    """A one-robot state buffer ``z = [q | q̇ | scratch]`` (3n,) with its slices.

    Attributes:
        z: The (3n,) buffer.
        q: Positions ``z[:n]`` [rad].
        v: Velocities ``z[n:2n]`` [rad/s].
        a: Scratch ``z[2n:]`` (receives a stage acceleration [rad/s²]).
        x: State ``z[:2n]``.
        k: Stage derivative ``z[n:] = [q̇ | q̈]``.
    """

    __slots__ = ("z", "q", "v", "a", "x", "k")

    def __init__(self, n: int) -> None:
        z = np.zeros(3 * n)
        self.z = z
        self.q = z[:n]
        self.v = z[n : 2 * n]
        self.a = z[2 * n :]
        self.x = z[: 2 * n]
        self.k = z[n:]


class SingleRK4:
    """The free RK4 step of one robot, fused for speed (the B = 1 hot path).

    The state lives in a :class:`StateBuffer` ``[q | q̇ | scratch]``; the scratch third
    receives the stage acceleration, so the stage derivative ``[q̇ | q̈]`` is the contiguous
    slice ``z[n:]`` and every RK4 combination is one numpy operation on ``2n`` numbers.
    The operation order per element is that of :class:`RK4`, so the two agree bitwise.
    Dynamics: ``q̈ = ABA(q, q̇, τ − D q̇)`` (eq. (3)) with ``pin.aba`` (WORLD convention) on a
    private ``pin.Data``.

    Args:
        robot: The robot.
    """

    __slots__ = ("n", "model", "data", "damping", "_damped", "_stages", "_w", "_tmp")

    def __init__(self, robot: Robot) -> None:
        n = int(robot.n)
        self.n = n
        self.model = robot.model
        self.data = robot.model.createData()
        self.damping = np.array(robot.damping, dtype=np.float64)
        self._damped = bool(np.any(self.damping != 0.0))
        self._stages = tuple(StateBuffer(n) for _ in range(3))
        self._w = np.empty(2 * n)
        self._tmp = np.empty(n)

    def step(self, b0: StateBuffer, tau: FloatArray, h: float, b1: StateBuffer) -> None:
        """One step of length ``h`` from the state of ``b0`` into the state of ``b1``.

        Args:
            b0: Start state ``q [rad], q̇ [rad/s]``; its scratch part is overwritten.
            tau: Torque held over the step (n,) [N·m].
            h: Step length [s].
            b1: Output buffer, must not be ``b0``.
        """
        model, data = self.model, self.data
        aba = pin.aba
        mul = np.multiply
        add = np.add
        half = 0.5 * h
        s2, s3, s4 = self._stages
        x0 = b0.x
        k1 = b0.k
        if self._damped:
            d = self.damping
            te = self._tmp
            sub = np.subtract
            mul(d, b0.v, te)
            sub(tau, te, te)
            b0.a[:] = aba(model, data, b0.q, b0.v, te, _WORLD)
            mul(k1, half, s2.x)
            add(s2.x, x0, s2.x)
            mul(d, s2.v, te)
            sub(tau, te, te)
            s2.a[:] = aba(model, data, s2.q, s2.v, te, _WORLD)
            mul(s2.k, half, s3.x)
            add(s3.x, x0, s3.x)
            mul(d, s3.v, te)
            sub(tau, te, te)
            s3.a[:] = aba(model, data, s3.q, s3.v, te, _WORLD)
            mul(s3.k, h, s4.x)
            add(s4.x, x0, s4.x)
            mul(d, s4.v, te)
            sub(tau, te, te)
            s4.a[:] = aba(model, data, s4.q, s4.v, te, _WORLD)
        else:
            b0.a[:] = aba(model, data, b0.q, b0.v, tau, _WORLD)
            mul(k1, half, s2.x)
            add(s2.x, x0, s2.x)
            s2.a[:] = aba(model, data, s2.q, s2.v, tau, _WORLD)
            mul(s2.k, half, s3.x)
            add(s3.x, x0, s3.x)
            s3.a[:] = aba(model, data, s3.q, s3.v, tau, _WORLD)
            mul(s3.k, h, s4.x)
            add(s4.x, x0, s4.x)
            s4.a[:] = aba(model, data, s4.q, s4.v, tau, _WORLD)
        w = self._w
        add(s2.k, s3.k, w)
        add(w, w, w)
        add(w, k1, w)
        add(w, s4.k, w)
        mul(w, h / 6.0, w)
        add(x0, w, b1.x)


class FreeDynamics:
    """Free dynamics of one robot, ``q̈ = ABA(q, q̇, τ − D q̇)`` (eq. (3)).

    Args:
        robot: The robot (its model is used, with a private ``pin.Data``).
    """

    __slots__ = ("model", "data", "damping", "_damped", "_tmp")

    def __init__(self, robot: Robot) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.damping = np.array(robot.damping, dtype=np.float64)
        self._damped = bool(np.any(self.damping != 0.0))
        self._tmp = np.empty(robot.n)

    def __call__(self, q: FloatArray, v: FloatArray, tau: FloatArray, stage: int) -> FloatArray:
        """Acceleration (n,) [rad/s²] at ``q`` (n,) [rad], ``v`` (n,) [rad/s], ``tau`` [N·m]."""
        if self._damped:
            tmp = self._tmp
            np.multiply(self.damping, v, out=tmp)
            np.subtract(tau, tmp, out=tmp)
            tau = tmp
        out: FloatArray = pin.aba(self.model, self.data, q, v, tau, _WORLD)
        return out


class ThreadTuner:
    """Chooses 1 thread or ``most`` threads for each ``pin.abaInParallel`` call, by timing.

    On a shared machine a multi-threaded call can be many times slower than one thread (it
    waits for its slowest thread; see :func:`impactpb.robot.default_threads`), and load
    changes during a run. The tuner times every call (``perf_counter``, ~0.1 µs against
    hundreds of µs), tries both options at the start, then every ``interval`` calls runs
    :attr:`PROBE` calls with the other option and switches when their mean time is below
    ``SWITCH`` times the mean of the latest :attr:`PROBE` calls of the current one. The
    interval doubles after each probe that does not switch (up to :attr:`MAX_INTERVAL`),
    so a persistently slower option costs at most ~PROBE / interval of the run.

    Args:
        most: The multi-threaded option (> 1).

    Attributes:
        current: Threads of the next call.
        calls: Calls made with each option.
        switches: How many times the choice changed.
    """

    PROBE = 4
    FIRST_INTERVAL = 64
    MAX_INTERVAL = 4096
    SWITCH = 0.9

    __slots__ = ("options", "choice", "current", "interval", "left", "probing", "cur", "alt",
                 "calls", "switches")

    def __init__(self, most: int) -> None:
        self.options = (int(most), 1)
        self.choice = 0
        self.current = self.options[0]
        self.interval = self.FIRST_INTERVAL
        self.left = self.PROBE + 1  # the first call (thread start-up) is not counted
        self.probing = 0
        self.cur: list[float] = []
        self.alt: list[float] = []
        self.calls = {self.options[0]: 0, 1: 0}
        self.switches = 0

    def record(self, seconds: float) -> None:
        """Account one call of :attr:`current` threads that took ``seconds``."""
        self.calls[self.current] += 1
        if self.probing:
            self.alt.append(seconds)
            self.probing -= 1
            if self.probing == 0:
                mean_alt = sum(self.alt) / len(self.alt)
                mean_cur = sum(self.cur) / len(self.cur) if self.cur else math.inf
                if mean_alt < self.SWITCH * mean_cur:
                    self.choice = 1 - self.choice
                    self.switches += 1
                    self.interval = self.FIRST_INTERVAL
                else:
                    self.interval = min(2 * self.interval, self.MAX_INTERVAL)
                self.current = self.options[self.choice]
                self.left = self.interval
                self.cur = []
            return
        self.left -= 1
        if self.left < self.PROBE:
            self.cur.append(seconds)
        if self.left <= 0:
            self.probing = self.PROBE
            self.alt = []
            self.current = self.options[1 - self.choice]


class BatchFreeDynamics:
    """Free dynamics of a batch through ``pin.abaInParallel`` (eq. (3)).

    Args:
        robot: The robot.
        batch_size: Number of robots B.
        threads: Threads (None: the robot's default for this batch size, adapted at run
            time between 1 and that count by a :class:`ThreadTuner` when it is > 1).
    """

    __slots__ = ("pool", "threads", "tuner", "damping", "_damped", "_acc", "_tmp")

    def __init__(self, robot: Robot, batch_size: int, threads: int | None) -> None:
        pool = robot.batch_pool(batch_size, threads)
        self.pool = pool.pool
        self.threads = int(pool.threads)
        self.tuner = ThreadTuner(self.threads) if threads is None and self.threads > 1 else None
        self.damping = np.array(robot.damping, dtype=np.float64)
        self._damped = bool(np.any(self.damping != 0.0))
        self._acc = np.empty((4, batch_size, robot.n))
        self._tmp = np.empty((batch_size, robot.n))

    def __call__(self, q: FloatArray, v: FloatArray, tau: FloatArray, stage: int) -> FloatArray:
        """Accelerations (B, n) [rad/s²] for ``q`` (B, n) [rad], ``v`` [rad/s], ``tau`` [N·m]."""
        if self._damped:
            tmp = self._tmp
            np.multiply(v, self.damping, out=tmp)
            np.subtract(tau, tmp, out=tmp)
            tau = tmp
        out = self._acc[stage]
        tuner = self.tuner
        if tuner is None:
            pin.abaInParallel(self.threads, self.pool, q.T, v.T, tau.T, out.T)
            return out
        start = perf_counter()
        pin.abaInParallel(tuner.current, self.pool, q.T, v.T, tau.T, out.T)
        tuner.record(perf_counter() - start)
        return out
