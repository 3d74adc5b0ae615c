"""Checks of the controllers' arguments: parameters, joint counts and the Controller API.

Every check raises :class:`~impactpb.errors.ConfigError` naming the field
(``controller.alpha``, ``torque.q``, ``end_cycle.robots``, ...). Model-free: numpy only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.errors import ConfigError

FloatArray = NDArray[np.float64]

__all__ = [
    "FloatArray",
    "check_batch_size",
    "check_cycle_end",
    "check_joint_count",
    "check_state_arrays",
    "infer_joint_count",
    "validate_scalar",
    "validate_torque_limit",
]


def validate_scalar(
    value: object,
    name: str,
    prefix: str = "controller.",
    *,
    positive: bool = False,
) -> float:
    """Validate a finite, non-negative (or strictly positive) scalar parameter.

    Args:
        value: The value to check.
        name: Parameter name used in error messages.
        prefix: Field prefix of error messages.
        positive: Require ``value > 0`` instead of ``value >= 0``.

    Returns:
        The value as a float.

    Raises:
        ConfigError: If the value is not a finite real number of the required sign.
    """
    field = f"{prefix}{name}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, f"expected a number, got {value!r}")
    x = float(value)
    if not np.isfinite(x):
        raise ConfigError(field, f"expected a finite number, got {x}")
    if positive and x <= 0.0:
        raise ConfigError(field, f"expected a positive number, got {x:g}")
    if not positive and x < 0.0:
        raise ConfigError(field, f"expected a non-negative number, got {x:g}")
    return x


def check_joint_count(n: object, prefix: str = "controller.") -> int:
    """Validate a number of joints: an integer >= 1 (not a bool).

    Args:
        n: The number of joints.
        prefix: Field prefix of error messages (the field is ``<prefix>n``).

    Returns:
        ``n`` as an int.

    Raises:
        ConfigError: If it is not a positive integer.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError(f"{prefix}n", f"expected a positive number of joints, got {n!r}")
    return int(n)


def infer_joint_count(gains: dict[str, ArrayLike], n: int | None, prefix: str) -> int:
    """Number of joints implied by gains and an optional explicit ``n``.

    Args:
        gains: Gains by name (scalars carry no size).
        n: Explicit number of joints, or ``None``.
        prefix: Field prefix of error messages.

    Returns:
        The number of joints.

    Raises:
        ConfigError: If no gain has a size and ``n`` is not given.
    """
    if n is not None:
        return int(n)
    for value in gains.values():
        shape = np.shape(value)
        if len(shape) >= 1:
            return int(shape[0])
    names = ", ".join(f"{prefix}{k}" for k in gains)
    raise ConfigError(f"{prefix}n", f"all of {names} are scalars: give the number of joints n")


def check_batch_size(batch_size: object) -> int:
    """Validate the argument of :meth:`Controller.reset`.

    Args:
        batch_size: Number of robots ``B``.

    Returns:
        ``batch_size`` as an int.

    Raises:
        ConfigError: If it is not an integer >= 1.
    """
    if (
        isinstance(batch_size, bool)
        or not isinstance(batch_size, (int, np.integer))
        or batch_size < 1
    ):
        raise ConfigError("reset.batch_size", f"expected an integer >= 1, got {batch_size!r}")
    return int(batch_size)


def check_state_arrays(
    n: int,
    s: ArrayLike,
    q: ArrayLike,
    v: ArrayLike,
    q_d: ArrayLike,
    v_d: ArrayLike,
    batch_size: int | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Convert the arguments of :meth:`Controller.torque` to arrays and check shapes.

    Args:
        n: Number of joints of the controller.
        s: Phases ``(B,)`` [s].
        q: Joint positions ``(B, n)`` [rad].
        v: Joint velocities ``(B, n)`` [rad/s].
        q_d: Desired positions ``(B, n)`` [rad].
        v_d: Desired velocities ``(B, n)`` [rad/s].
        batch_size: Required ``B`` (a stateful controller's ``reset`` size) or ``None``.

    Returns:
        ``(s, q, v, q_d, v_d)`` as float arrays.

    Raises:
        ConfigError: If a shape does not match (field ``torque.<argument>``).
    """
    q_a = np.asarray(q, dtype=np.float64)
    if q_a.ndim != 2 or q_a.shape[1] != n:
        raise ConfigError("torque.q", f"expected shape (B, {n}), got {q_a.shape}")
    b = q_a.shape[0]
    if batch_size is not None and b != batch_size:
        raise ConfigError(
            "torque.q",
            f"expected {batch_size} rows (the batch size given to reset), got {b}",
        )
    out = [q_a]
    for label, arr in (("v", v), ("q_d", q_d), ("v_d", v_d)):
        a = np.asarray(arr, dtype=np.float64)
        if a.shape != (b, n):
            raise ConfigError(f"torque.{label}", f"expected shape ({b}, {n}), got {a.shape}")
        out.append(a)
    s_a = np.asarray(s, dtype=np.float64)
    if s_a.shape != (b,):
        raise ConfigError("torque.s", f"expected shape ({b},), got {s_a.shape}")
    return s_a, out[0], out[1], out[2], out[3]


def check_cycle_end(
    robots: ArrayLike, cycle_time: ArrayLike, batch_size: int
) -> tuple[NDArray[np.intp], FloatArray]:
    """Validate the arguments of :meth:`Controller.end_cycle`.

    Args:
        robots: Integer indices of the batch rows whose cycle ended.
        cycle_time: Length of each ended cycle ``(len(robots),)`` [s].
        batch_size: Number of robots in the batch.

    Returns:
        ``(robots, cycle_time)`` as an index array and a float array.

    Raises:
        ConfigError: If an index is out of range or repeated, or a cycle time is not
            a positive finite number, or the lengths differ.
    """
    r = np.asarray(robots)
    if r.ndim == 0:
        r = r.reshape(1)
    if r.ndim != 1 or (r.size and not np.issubdtype(r.dtype, np.integer)):
        raise ConfigError("end_cycle.robots", f"expected a 1-D array of int indices, got {r!r}")
    r = r.astype(np.intp)
    t = np.asarray(cycle_time, dtype=np.float64)
    if t.ndim == 0:
        t = t.reshape(1)
    if t.shape != r.shape:
        raise ConfigError(
            "end_cycle.cycle_time", f"expected shape {r.shape} (one per robot), got {t.shape}"
        )
    if r.size:
        if r.min() < 0 or r.max() >= batch_size:
            raise ConfigError(
                "end_cycle.robots",
                f"expected indices in [0, {batch_size}), got {r.tolist()}",
            )
        if np.unique(r).size != r.size:
            raise ConfigError("end_cycle.robots", f"repeated robot index in {r.tolist()}")
        if not np.all(np.isfinite(t) & (t > 0)):
            raise ConfigError(
                "end_cycle.cycle_time", f"expected positive finite times [s], got {t.tolist()}"
            )
    return r, t


def validate_torque_limit(value: ArrayLike | None, n: int,
                          prefix: str = "controller.") -> FloatArray | None:
    """A torque saturation ``τ_max``: None, one positive value or ``n`` of them [N·m].

    Args:
        value: The limit (``inf`` entries: that joint is not saturated), or None.
        n: Number of joints.
        prefix: Field prefix of error messages (field ``<prefix>torque_limit``).

    Returns:
        ``τ_max`` ``(n,)`` (read-only), or None.

    Raises:
        ConfigError: A value is not positive, or there are not ``n`` of them.
    """
    if value is None:
        return None
    field = f"{prefix}torque_limit"
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"expected a number or {n} numbers, got {value!r}") from err
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ConfigError(field, f"expected a number or {n} values for a {n}-joint robot, "
                                 f"got shape {a.shape}")
    if not np.all(a > 0.0):  # NaN fails too
        raise ConfigError(field, f"expected positive limits [N·m], got {a.tolist()}")
    a.setflags(write=False)
    return a
