"""What a run checks: the arguments, the log size and the initial tips, then its failures.

Each failure before the first step is a typed error naming the argument or the config
field: a :class:`~impactpb.errors.ConfigError` for inconsistent arguments or a log beyond
``MAX_LOG_BYTES``, a :class:`~impactpb.errors.PenetrationError` for a tip that starts inside
the surface (or on it, moving in). During the run, :func:`divergences` finds the robots
that diverged and :class:`Failures` records which robots failed, when and why.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.control import ZeroTorque
from impactpb.errors import ConfigError, PenetrationError, SimulationError
from impactpb.sim.plant import Plant
from impactpb.sim.settings import InitialState, SimSettings

__all__ = [
    "MAX_LOG_BYTES",
    "Failures",
    "PENETRATION_TOL",
    "check_arguments",
    "check_initial",
    "check_output_shapes",
    "divergences",
    "log_rows",
]

#: An initial tip this far inside the surface [m] is still accepted as on the surface.
PENETRATION_TOL = 1e-9
#: Largest trajectory log a run may allocate [bytes]; beyond it ``sim.log_every`` must grow.
MAX_LOG_BYTES = 4e9


def check_arguments(
    plant: object, controller: object, reference: object, initial: object, settings: object
) -> None:
    """The arguments of :func:`~impactpb.sim.simulate` fit together (types, joint counts).

    Raises:
        ConfigError: Naming the argument at fault.
    """
    if not isinstance(plant, Plant):
        raise ConfigError("plant", f"expected an impactpb.sim.Plant, got {type(plant).__name__}")
    if not isinstance(settings, SimSettings):
        raise ConfigError(
            "sim", f"expected an impactpb.sim.SimSettings, got {type(settings).__name__}"
        )
    if not isinstance(initial, InitialState):
        raise ConfigError(
            "initial", f"expected an impactpb.sim.InitialState, got {type(initial).__name__}"
        )
    n = plant.n
    if initial.n != n:
        raise ConfigError(
            "initial.q", f"expected {n} values per robot for the {n}-joint robot, got {initial.n}"
        )
    for name in ("n", "reset", "torque", "end_cycle"):
        if not hasattr(controller, name):
            raise ConfigError(
                "controller", f"{type(controller).__name__} lacks '{name}' of the Controller API"
            )
    if int(getattr(controller, "n")) != n:
        raise ConfigError(
            "controller",
            f"the controller is for {getattr(controller, 'n')} joints, the robot has {n}",
        )
    if reference is None:
        if not isinstance(controller, ZeroTorque):
            raise ConfigError(
                "reference",
                f"a reference is required with controller {type(controller).__name__} "
                "(only ZeroTorque runs without one)",
            )
        return
    if not hasattr(reference, "evaluate"):
        raise ConfigError("reference", f"{type(reference).__name__} has no evaluate(s)")
    ref_n = getattr(reference, "n", n)
    if int(ref_n) != n:
        raise ConfigError("reference", f"the reference is for {ref_n} joints, the robot has {n}")


def log_rows(initial: InitialState, settings: SimSettings) -> int:
    """Tick rows of the log (ticks 0, k, 2k, ... and the final row), within MAX_LOG_BYTES."""
    batch, n = initial.n_robots, initial.n
    rows = (settings.n_ticks - 1) // settings.log_every + 2
    log_bytes = batch * rows * (5 * n + 4) * 8
    if log_bytes > MAX_LOG_BYTES:
        every = math.ceil(settings.log_every * log_bytes / MAX_LOG_BYTES)
        raise ConfigError(
            "sim.log_every",
            f"logging {batch} robots every {settings.log_every} tick(s) for "
            f"{settings.duration:g} s would take {log_bytes / 1e9:.1f} GB (limit "
            f"{MAX_LOG_BYTES / 1e9:.0f} GB); use sim.log_every >= {every}",
        )
    return rows


def check_initial(
    f: NDArray[np.float64], fd: NDArray[np.float64], settings: SimSettings, batched: bool
) -> NDArray[np.bool_]:
    """Check the initial tips; returns which robots start armed (not on the surface).

    Args:
        f: Initial signed distances (B,) [m].
        fd: Their rates (B,) [m/s].
        settings: Run settings (``arm_height``).
        batched: Batch layout (the messages name the robot).

    Raises:
        PenetrationError: A tip inside the surface, or on it and moving into it.
    """
    armed = np.ones(f.shape[0], dtype=bool)
    for b in range(f.shape[0]):
        fb, fdb = float(f[b]), float(fd[b])
        who = f"robot {b}" if batched else "the robot"
        if not fb >= -PENETRATION_TOL:
            raise PenetrationError(
                f"initial state: {who} has its tip inside the surface, signed distance "
                f"f = {fb:.6g} m < 0 (tolerance {PENETRATION_TOL:g} m)"
            )
        if fb <= settings.arm_height:
            if fdb < 0.0:
                raise PenetrationError(
                    f"initial state: {who} starts on the surface (f = {fb:.3g} m) moving "
                    f"into it (ḟ = {fdb:.6g} m/s); start outside or with ḟ >= 0"
                )
            armed[b] = False
    return armed


def check_output_shapes(q_d: Any, v_d: Any, tau: Any, shape: tuple[int, int]) -> None:
    """The reference's ``q_d, q̇_d`` and the controller's torque of the first tick are (B, n).

    Raises:
        ConfigError: Naming ``reference`` or ``controller``.
    """
    if np.shape(q_d) != shape or np.shape(v_d) != shape:
        raise ConfigError(
            "reference",
            f"evaluate returned shapes {np.shape(q_d)}, {np.shape(v_d)} for {shape[0]} "
            f"phases, expected {shape}",
        )
    if np.shape(tau) != shape:
        raise ConfigError("controller", f"torque returned shape {np.shape(tau)}, "
                                        f"expected {shape}")


def divergences(
    q: NDArray[np.float64], v: NDArray[np.float64], candidates: NDArray[np.bool_],
    limit: float, joint_names: Sequence[str],
) -> list[tuple[int, str]]:
    """The robots among ``candidates`` (B,) whose state ``q``, ``v`` (B, n) diverged.

    Args:
        q: Positions [rad].
        v: Velocities [rad/s].
        candidates: The robots to test (alive ones).
        limit: ``sim.max_speed`` [rad/s].
        joint_names: Names of the joints, in ``q`` order (for the message).

    Returns:
        ``(robot, cause)`` for each robot with a NaN/inf state or a joint speed above
        ``limit``, the cause naming the joint.
    """
    ok = np.abs(v).max(axis=1) <= limit
    ok &= np.isfinite(q).all(axis=1)
    out = []
    for i in np.flatnonzero(~ok & candidates):
        if not np.all(np.isfinite(q[i])) or not np.all(np.isfinite(v[i])):
            cause = "the state became NaN/inf (divergence)"
        else:
            j = int(np.argmax(np.abs(v[i])))
            cause = (f"divergence: joint '{joint_names[j]}' speed |q̇| = "
                     f"{abs(float(v[i, j])):.6g} rad/s exceeds sim.max_speed = {limit:g} rad/s")
        out.append((int(i), cause))
    return out


class Failures:
    """Which robots of a run of ``batch_size`` failed, when and why.

    Attributes:
        alive: (B,) bool, False once a robot failed.
        count: Number of failed robots.
        time: (B,) failure times [s], NaN for robots that did not fail.
        cause: (B,) causes, "" for robots that did not fail.
        diverged: (B,) bool: the failure was a divergence.
    """

    def __init__(self, batch_size: int) -> None:
        self.alive = np.ones(batch_size, dtype=bool)
        self.count = 0
        self.time = np.full(batch_size, np.nan)
        self.cause = [""] * batch_size
        self.diverged = np.zeros(batch_size, dtype=bool)

    def mark(self, robot: int, t: float, cause: str, diverged: bool) -> None:
        """Record that ``robot`` failed at ``t`` [s]."""
        self.alive[robot] = False
        self.count += 1
        self.time[robot] = t
        self.cause[robot] = cause
        self.diverged[robot] = diverged

    def error(self, trajectory: Any) -> SimulationError | None:
        """The error a finished batch raises: its first failure (and how many failed)."""
        failed = np.flatnonzero(~self.alive)
        if not failed.size:
            return None
        i = int(failed[np.argmin(self.time[failed])])
        more = f" ({failed.size} of {len(self.alive)} robots failed)" if failed.size > 1 else ""
        return SimulationError(float(self.time[i]), self.cause[i] + more, i, trajectory,
                               diverged=bool(self.diverged[i]))
