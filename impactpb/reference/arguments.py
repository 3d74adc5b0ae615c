"""Argument checks of the reference and its design: vectors, times, read-only copies.

Every check raises :class:`~impactpb.errors.ConfigError` naming the config field
(``reference.period``, ...) with the expected unit.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from impactpb.errors import ConfigError
from impactpb.reference.protocol import FloatArray

__all__ = ["frozen", "positive_time", "vector"]


def frozen(a: ArrayLike) -> FloatArray:
    """A read-only float64 copy of ``a``."""
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def vector(value: ArrayLike, field: str, n: int | None = None, unit: str = "") -> FloatArray:
    """Check a finite, non-empty 1-D vector of ``n`` values (any length when ``None``).

    Args:
        value: The vector.
        field: Config field named in errors (``reference.q_seed``).
        n: Required length, or ``None``.
        unit: Unit shown in errors, e.g. ``" [rad]"``.

    Returns:
        The vector as a new float64 array.

    Raises:
        ConfigError: If it is not numeric, has the wrong shape or is not finite.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"expected numbers, got {value!r}") from err
    if arr.ndim != 1 or arr.size == 0 or (n is not None and arr.shape[0] != n):
        want = f"{n} values" if n is not None else "a non-empty list of values"
        raise ConfigError(field, f"expected {want}{unit}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, f"expected finite values, got {arr.tolist()}")
    return arr


def positive_time(value: object, field: str) -> float:
    """Check a positive, finite time [s] (``Td``, ``Ts``).

    Args:
        value: The time [s].
        field: Config field named in errors.

    Returns:
        The time as a float [s].

    Raises:
        ConfigError: If it is not a real number, or not positive and finite.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, f"expected a number [s], got {value!r}")
    x = float(value)
    if not math.isfinite(x) or x <= 0.0:
        raise ConfigError(field, f"expected a positive finite time [s], got {x:g}")
    return x
