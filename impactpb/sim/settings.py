"""Run settings (:class:`SimSettings`) and the initial state (:class:`InitialState`).

Both are validated value objects: a bad value raises :class:`~impactpb.errors.ConfigError`
naming the config field (``sim.duration``, ``initial.q``, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.errors import ConfigError

__all__ = ["InitialState", "SimSettings"]

FloatArray = NDArray[np.float64]


def number(value: Any, field: str, *, positive: bool, unit: str) -> float:
    """A finite number, > 0 (``positive``) or >= 0, else a ConfigError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, f"expected a number{unit}, got {value!r}")
    x = float(value)
    if not math.isfinite(x) or (x <= 0.0 if positive else x < 0.0):
        want = "> 0" if positive else ">= 0"
        raise ConfigError(field, f"expected a finite number {want}{unit}, got {x!r}")
    return x


def _integer(value: Any, field: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ConfigError(field, f"expected an integer >= {minimum}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class SimSettings:
    """Settings of one simulation run (digital control with a zero-order hold).

    The controller runs at ``control_rate`` with a zero-order hold; the plant is
    integrated by RK4 (joint damping solved exactly, see :mod:`~.kernel`) with ``substeps``
    steps per control period, i.e. a step of
    ``h = 1 / (control_rate · substeps)``.

    Attributes:
        duration: Simulated time [s], > 0.
        control_rate: Controller sampling rate [Hz], > 0.
        substeps: RK4 steps per control period, >= 1.
        threads: Threads of the kernel's step over the robots of a batch; None uses
            :func:`impactpb.threads.default_threads` (1 below 256 robots, else
            ``OMP_NUM_THREADS`` or every usable core; 1 in a forked process). Results do
            not depend on it.
        contact_speed: Below this post-impact normal speed [m/s] the robot switches to
            sustained contact (e = 0, or the tail of a bouncing sequence), >= 0.
        max_speed: A joint speed above this [rad/s] (or a NaN/inf state) is a
            divergence, > 0.
        event_tol: Tolerance on the located event (impact, release) times [s],
            in (0, 1e-9].
        log_every: Log every ``log_every``-th control tick (events are always logged in
            a single run), >= 1. Use it to bound the memory of long batch runs.
        chatter_limit: Events (impacts, releases, landings) one robot may have within one
            RK4 step before it is forced into sustained contact for the rest of that
            step (guarantees termination), >= 1.
        dip_margin: A Hermite interpolant of f that comes within this of the surface
            [m] triggers the search for a dip inside the step, > 0.
        arm_height: Height [m] a robot that just left the surface must exceed before a
            return counts as an impact (below it the robot never really left: a landing),
            > 0 and < ``dip_margin``.
        progress_interval: Simulated time [s] between two calls of the progress callback,
            > 0.
        accuracy: ``"warn"`` or ``"strict"``: what an integration-error estimate above its
            tolerance does (:mod:`~.accuracy`): the trajectory's ``meta["accuracy"]["ok"]``
            is False either way; strict makes the run a
            :class:`~impactpb.errors.SimulationError` (with the trajectory).
        native_ticks: Let the compiled kernel run the event-free control ticks of an
            eligible run (:mod:`~.native_ticks` says which); False runs every tick in
            Python. The results agree to round-off (the same float operations), so it is
            not part of :meth:`as_dict`.
    """

    duration: float
    control_rate: float = 1000.0
    substeps: int = 1
    threads: int | None = None
    contact_speed: float = 1e-3
    max_speed: float = 1e3
    event_tol: float = 1e-12
    log_every: int = 1
    chatter_limit: int = 32
    dip_margin: float = 1e-10
    arm_height: float = 1e-12
    progress_interval: float = 0.1
    accuracy: str = "warn"
    native_ticks: bool = True

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        put("duration", number(self.duration, "sim.duration", positive=True, unit=" [s]"))
        put(
            "control_rate",
            number(self.control_rate, "sim.control_rate", positive=True, unit=" [Hz]"),
        )
        put("substeps", _integer(self.substeps, "sim.substeps", 1))
        if self.threads is not None:
            put("threads", _integer(self.threads, "sim.threads", 1))
        put(
            "contact_speed",
            number(self.contact_speed, "sim.contact_speed", positive=False, unit=" [m/s]"),
        )
        put("max_speed", number(self.max_speed, "sim.max_speed", positive=True, unit=" [rad/s]"))
        tol = number(self.event_tol, "sim.event_tol", positive=True, unit=" [s]")
        if tol > 1e-9:
            raise ConfigError("sim.event_tol", f"expected at most 1e-9 s, got {tol!r}")
        put("event_tol", tol)
        put("log_every", _integer(self.log_every, "sim.log_every", 1))
        put("chatter_limit", _integer(self.chatter_limit, "sim.chatter_limit", 1))
        put("dip_margin", number(self.dip_margin, "sim.dip_margin", positive=True, unit=" [m]"))
        arm = number(self.arm_height, "sim.arm_height", positive=True, unit=" [m]")
        if arm >= self.dip_margin:
            raise ConfigError(
                "sim.arm_height",
                f"expected less than sim.dip_margin = {self.dip_margin!r} m, got {arm!r}",
            )
        put("arm_height", arm)
        put(
            "progress_interval",
            number(self.progress_interval, "sim.progress_interval", positive=True, unit=" [s]"),
        )
        if self.accuracy not in ("warn", "strict"):
            raise ConfigError(
                "sim.accuracy", f"expected 'warn' or 'strict', got {self.accuracy!r}"
            )
        if not isinstance(self.native_ticks, (bool, np.bool_)):
            raise ConfigError(
                "sim.native_ticks", f"expected true or false, got {self.native_ticks!r}"
            )
        put("native_ticks", bool(self.native_ticks))
        if self.duration * self.control_rate > 1e9:
            raise ConfigError(
                "sim.duration",
                f"{self.duration!r} s at {self.control_rate!r} Hz is more than 1e9 control "
                "ticks",
            )

    @property
    def dt(self) -> float:
        """Control period 1 / control_rate [s]."""
        return 1.0 / self.control_rate

    @property
    def step(self) -> float:
        """RK4 step 1 / (control_rate · substeps) [s]."""
        return 1.0 / (self.control_rate * self.substeps)

    @property
    def n_ticks(self) -> int:
        """Number of control periods (the last one is shortened to end at ``duration``)."""
        return max(1, math.ceil(self.duration * self.control_rate - 1e-9))

    def as_dict(self) -> dict[str, Any]:
        """The settings as plain values (for ``meta`` and configs; not ``native_ticks``)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "native_ticks"}


def _state(value: ArrayLike, field: str, unit: str) -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"expected numbers{unit}, got {value!r}") from err
    if arr.ndim not in (1, 2) or arr.size == 0:
        raise ConfigError(field, f"expected shape (n,) or (B, n){unit}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, f"expected finite values{unit}, got {arr.tolist()}")
    return arr


class InitialState:
    """Initial joint state of one robot ``(n,)`` or of a batch ``(B, n)``.

    A 1-D state gives a single-run :class:`~impactpb.sim.trajectory.Trajectory`; a 2-D one
    (even with ``B = 1``) a batch trajectory.

    Attributes:
        q: Joint positions (B, n) [rad], read-only.
        v: Joint velocities (B, n) [rad/s], read-only.
        batched: Whether the state was given with a batch axis.
    """

    __slots__ = ("q", "v", "batched")
    q: FloatArray
    v: FloatArray
    batched: bool

    def __init__(self, q: ArrayLike, v: ArrayLike) -> None:
        """Validate and store the state.

        Args:
            q: Joint positions (n,) or (B, n) [rad].
            v: Joint velocities, same shape [rad/s].

        Raises:
            ConfigError: Wrong shape, mismatched shapes or non-finite values
                (fields ``initial.q``, ``initial.v``).
        """
        qa = _state(q, "initial.q", " [rad]")
        va = _state(v, "initial.v", " [rad/s]")
        if qa.shape != va.shape:
            raise ConfigError(
                "initial.v", f"expected the shape of initial.q {qa.shape}, got {va.shape}"
            )
        batched = qa.ndim == 2
        qa = np.ascontiguousarray(np.atleast_2d(qa))
        va = np.ascontiguousarray(np.atleast_2d(va))
        qa.setflags(write=False)
        va.setflags(write=False)
        object.__setattr__(self, "q", qa)
        object.__setattr__(self, "v", va)
        object.__setattr__(self, "batched", batched)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"InitialState is immutable (cannot set {name!r})")

    @classmethod
    def from_errors(cls, reference: Any, dq: ArrayLike, ddq: ArrayLike) -> InitialState:
        """State from tracking errors at phase 0: ``q = q_r(0) + Δq``, ``q̇ = q̇_r(0) + Δq̇``.

        Args:
            reference: A :class:`~impactpb.reference.Reference` (``evaluate(0.0)``).
            dq: Position error Δq(0) (n,) or (B, n) [rad].
            ddq: Velocity error Δq̇(0) (n,) or (B, n) [rad/s].

        Returns:
            The initial state; batched if ``dq`` or ``ddq`` is 2-D.

        Raises:
            ConfigError: Shapes do not match the reference (fields ``initial.dq``,
                ``initial.ddq``) or values are not finite.
        """
        q_r, v_r, _ = reference.evaluate(0.0)
        q_r = np.asarray(q_r, dtype=np.float64)
        v_r = np.asarray(v_r, dtype=np.float64)
        n = q_r.shape[-1]
        dqa = _state(dq, "initial.dq", " [rad]")
        dva = _state(ddq, "initial.ddq", " [rad/s]")
        for name, arr in (("initial.dq", dqa), ("initial.ddq", dva)):
            if arr.shape[-1] != n:
                raise ConfigError(
                    name, f"expected {n} values per robot for a {n}-joint reference, got "
                    f"shape {arr.shape}"
                )
        batched = dqa.ndim == 2 or dva.ndim == 2
        try:
            q, v = np.broadcast_arrays(q_r + dqa, v_r + dva)
        except ValueError as err:
            raise ConfigError(
                "initial.ddq", f"shape {dva.shape} does not match initial.dq {dqa.shape}"
            ) from err
        if batched:
            q, v = np.atleast_2d(q), np.atleast_2d(v)
        return cls(np.array(q), np.array(v))

    @property
    def n_robots(self) -> int:
        """Batch size B."""
        return int(self.q.shape[0])

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    def __repr__(self) -> str:
        shape = f"({self.n_robots}, {self.n})" if self.batched else f"({self.n},)"
        return f"InitialState(shape={shape})"
