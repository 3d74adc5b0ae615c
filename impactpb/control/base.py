"""The controller protocol, feedback-gain validation and the passive controller.

Every controller of :mod:`impactpb.control` is *model-free*: it sees only the
measured joint state ``(q, q̇)``, the desired state ``(q_d, q̇_d)`` of eq. (8) and the
phase ``s`` of the current cycle. This module (and the whole package) therefore
imports nothing that knows the robot model; a test parses the imports to enforce it.

Array convention (``docs/architecture.md``): the simulator works on batches, so
:meth:`Controller.torque` takes ``s`` of shape ``(B,)`` and ``q, v, q_d, v_d`` of
shape ``(B, n)`` and returns ``tau`` of shape ``(B, n)``.

Gains (``K_v``, ``K_p`` of eqs. (20) and (32)) are given in the paper's units and may
be a scalar (the same gain on every joint), ``n`` values (a diagonal matrix) or an
``n x n`` matrix. Diagonal gains are applied as elementwise products, full matrices by
a matrix product; both are vectorised over the batch. A gain must be positive
semidefinite: negative diagonal entries, non-symmetric matrices and matrices with a
negative eigenvalue are rejected (a zero gain is accepted: it switches that term
off, e.g. ``K_p = 0`` gives pure damping). The paper's stability argument needs
"enough large" positive gains; that is a tuning matter, not a validity one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.errors import ConfigError

FloatArray = NDArray[np.float64]

#: Relative tolerance of the symmetry and positive-semidefiniteness checks of a gain matrix.
GAIN_MATRIX_RTOL = 1e-10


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


@dataclass(frozen=True)
class Gain:
    """A validated, positive-semidefinite feedback gain for ``n`` joints.

    Build it with :func:`validate_gain`. ``matrix`` is always the full ``(n, n)``
    matrix; ``diagonal`` holds the ``(n,)`` diagonal when the gain is diagonal (then
    :meth:`apply` uses elementwise products) and is ``None`` for a full matrix. Both
    arrays are read-only.

    Attributes:
        matrix: The ``(n, n)`` gain matrix.
        diagonal: The ``(n,)`` diagonal, or ``None`` for a non-diagonal matrix.
    """

    matrix: FloatArray
    diagonal: FloatArray | None

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.matrix.shape[0])

    @property
    def is_diagonal(self) -> bool:
        """Whether the gain is a diagonal matrix."""
        return self.diagonal is not None

    def apply(self, x: FloatArray) -> FloatArray:
        """Return ``K x`` for every row of ``x``.

        Args:
            x: Array of shape ``(..., n)`` (e.g. ``(B, n)`` joint errors).

        Returns:
            ``K x`` with the shape of ``x`` (a new array).
        """
        if self.diagonal is not None:
            return x * self.diagonal
        return x @ self.matrix.T


def _frozen(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


def validate_gain(
    value: ArrayLike,
    name: str,
    n: int | None = None,
    prefix: str = "controller.",
) -> Gain:
    """Validate a feedback gain given as a scalar, ``n`` values or an ``n x n`` matrix.

    Args:
        value: The gain, in the paper's units (``K_v`` [N·m·s/rad], ``K_p`` [N·m/rad]).
        name: Name of the gain, used in error messages (``"kv"``).
        n: Number of joints; ``None`` infers it from a vector or matrix gain.
        prefix: Field prefix of error messages (``"controller."`` gives
            ``controller.kv: ...``).

    Returns:
        The validated :class:`Gain`.

    Raises:
        ConfigError: If the gain is not numeric, has the wrong size for ``n`` joints,
            holds NaN or infinite values, has a negative diagonal entry, or is a
            non-symmetric or non-positive-semidefinite matrix.
    """
    field = f"{prefix}{name}"
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"expected a number, a list of numbers or a matrix, got "
                                 f"{value!r}") from err
    if n is not None and (not isinstance(n, (int, np.integer)) or n < 1):
        raise ConfigError(f"{prefix}n", f"expected a positive number of joints, got {n!r}")
    if arr.ndim == 0:
        if n is None:
            raise ConfigError(field, "a scalar gain needs the number of joints n")
        arr = np.full(int(n), float(arr))
    if arr.ndim == 1:
        if n is not None and arr.shape[0] != n:
            raise ConfigError(
                field, f"expected {n} values for a {n}-joint robot, got {arr.shape[0]}"
            )
        if arr.shape[0] == 0:
            raise ConfigError(field, "expected at least one value, got an empty list")
        if not np.all(np.isfinite(arr)):
            raise ConfigError(field, f"expected finite values, got {arr.tolist()}")
        negative = np.flatnonzero(arr < 0)
        if negative.size:
            raise ConfigError(
                field,
                f"expected non-negative gains, got {arr[negative[0]]:g} for joint "
                f"{int(negative[0])}",
            )
        diagonal = _frozen(arr.copy())
        return Gain(matrix=_frozen(np.diag(arr)), diagonal=diagonal)
    if arr.ndim == 2:
        m = arr.shape[0] if n is None else n
        if arr.shape != (m, m):
            raise ConfigError(
                field,
                f"expected a scalar, {m} values or a {m}x{m} matrix for a {m}-joint robot, "
                f"got shape {arr.shape}",
            )
        if not np.all(np.isfinite(arr)):
            raise ConfigError(field, "expected finite values, got NaN or infinity")
        scale = max(float(np.max(np.abs(arr))), np.finfo(float).tiny)
        asym = float(np.max(np.abs(arr - arr.T)))
        if asym > GAIN_MATRIX_RTOL * scale:
            raise ConfigError(
                field, f"expected a symmetric matrix, got max |K - K^T| = {asym:.3g}"
            )
        sym = 0.5 * (arr + arr.T)
        lam_min = float(np.linalg.eigvalsh(sym)[0])
        if lam_min < -GAIN_MATRIX_RTOL * scale:
            raise ConfigError(
                field,
                f"expected a positive (semi)definite matrix, got smallest eigenvalue "
                f"{lam_min:.6g}",
            )
        if np.count_nonzero(sym - np.diag(np.diag(sym))) == 0:
            return Gain(matrix=_frozen(sym), diagonal=_frozen(np.diag(sym).copy()))
        return Gain(matrix=_frozen(sym), diagonal=None)
    raise ConfigError(
        field, f"expected a scalar, a vector or a matrix, got an array of shape {arr.shape}"
    )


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


class ZeroTorque:
    """The passive controller ``τ = 0`` (config ``controller: {type: none}``).

    Attributes:
        n: Number of joints.
    """

    def __init__(self, n: int) -> None:
        """Create the controller.

        Args:
            n: Number of joints.

        Raises:
            ConfigError: If ``n`` is not a positive integer.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ConfigError("controller.n", f"expected a positive number of joints, got {n!r}")
        self.n = int(n)

    def reset(self, batch_size: int) -> None:
        """Nothing to forget (stateless); checks ``batch_size`` >= 1."""
        check_batch_size(batch_size)

    def torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
    ) -> FloatArray:
        """Return zero torques.

        Args:
            s: Phases ``(B,)`` [s] (unused).
            q: Joint positions ``(B, n)`` [rad].
            v: Joint velocities ``(B, n)`` [rad/s] (unused).
            q_d: Desired positions ``(B, n)`` [rad] (unused).
            v_d: Desired velocities ``(B, n)`` [rad/s] (unused).

        Returns:
            Zeros of shape ``(B, n)`` [N·m].
        """
        q_a = np.asarray(q)
        if q_a.ndim != 2 or q_a.shape[1] != self.n:
            raise ConfigError("torque.q", f"expected shape (B, {self.n}), got {q_a.shape}")
        return np.zeros(q_a.shape, dtype=np.float64)

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        """Nothing to record (stateless)."""

    def __repr__(self) -> str:
        return f"ZeroTorque(n={self.n})"
