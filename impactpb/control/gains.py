"""Feedback gains ``K_v``, ``K_p`` of eqs. (20) and (32): validation and application.

Gains are given in the paper's units and may be a scalar (the same gain on every joint),
``n`` values (a diagonal matrix) or an ``n x n`` matrix. Diagonal gains are applied as
elementwise products, full matrices by a matrix product; both are vectorised over the
batch. A gain must be positive semidefinite: negative diagonal entries, non-symmetric
matrices and matrices with a negative eigenvalue are rejected (a zero gain is accepted:
it switches that term off, e.g. ``K_p = 0`` gives pure damping). The paper's stability
argument needs "enough large" positive gains; that is a tuning matter, not a validity
one. Model-free: numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from impactpb.control.arguments import FloatArray
from impactpb.errors import ConfigError

__all__ = ["GAIN_MATRIX_RTOL", "Gain", "validate_gain"]

#: Relative tolerance of the symmetry and positive-semidefiniteness checks of a gain matrix.
GAIN_MATRIX_RTOL = 1e-10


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


def _as_array(value: ArrayLike, field: str) -> FloatArray:
    """The gain as a float array (any shape), or a :class:`ConfigError`."""
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"expected a number, a list of numbers or a matrix, got "
                                 f"{value!r}") from err


def _diagonal_gain(arr: FloatArray, field: str, n: int | None) -> Gain:
    """A gain of ``n`` non-negative finite values: the diagonal of ``K``."""
    if n is not None and arr.shape[0] != n:
        raise ConfigError(field, f"expected {n} values for a {n}-joint robot, got {arr.shape[0]}")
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
    return Gain(matrix=_frozen(np.diag(arr)), diagonal=_frozen(arr.copy()))


def _symmetric_psd(arr: FloatArray, field: str) -> FloatArray:
    """The symmetric part of a finite square ``K``, checked symmetric and PSD.

    Both checks are relative to ``max |K_ij|`` (:data:`GAIN_MATRIX_RTOL`).
    """
    scale = max(float(np.max(np.abs(arr))), np.finfo(float).tiny)
    asym = float(np.max(np.abs(arr - arr.T)))
    if asym > GAIN_MATRIX_RTOL * scale:
        raise ConfigError(field, f"expected a symmetric matrix, got max |K - K^T| = {asym:.3g}")
    sym: FloatArray = 0.5 * (arr + arr.T)
    lam_min = float(np.linalg.eigvalsh(sym)[0])
    if lam_min < -GAIN_MATRIX_RTOL * scale:
        raise ConfigError(
            field,
            f"expected a positive (semi)definite matrix, got smallest eigenvalue "
            f"{lam_min:.6g}",
        )
    return sym


def _matrix_gain(arr: FloatArray, field: str, n: int | None) -> Gain:
    """A gain given as an ``n x n`` matrix; diagonal if it has no off-diagonal entry."""
    m = arr.shape[0] if n is None else n
    if arr.shape != (m, m):
        raise ConfigError(
            field,
            f"expected a scalar, {m} values or a {m}x{m} matrix for a {m}-joint robot, "
            f"got shape {arr.shape}",
        )
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, "expected finite values, got NaN or infinity")
    sym = _symmetric_psd(arr, field)
    if np.count_nonzero(sym - np.diag(np.diag(sym))) == 0:
        return Gain(matrix=_frozen(sym), diagonal=_frozen(np.diag(sym).copy()))
    return Gain(matrix=_frozen(sym), diagonal=None)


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
    arr = _as_array(value, field)
    if n is not None and (not isinstance(n, (int, np.integer)) or n < 1):
        raise ConfigError(f"{prefix}n", f"expected a positive number of joints, got {n!r}")
    if arr.ndim == 0:  # a scalar: the same gain on every joint
        if n is None:
            raise ConfigError(field, "a scalar gain needs the number of joints n")
        arr = np.full(int(n), float(arr))
    if arr.ndim == 1:
        return _diagonal_gain(arr, field, n)
    if arr.ndim == 2:
        return _matrix_gain(arr, field, n)
    raise ConfigError(
        field, f"expected a scalar, a vector or a matrix, got an array of shape {arr.shape}"
    )
