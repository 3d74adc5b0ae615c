"""Row-wise vector algebra over the last axis of (..., 3) arrays, shared by the surfaces."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def rowwise_dot(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise dot product over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def normalize_rows(w: FloatArray, length: FloatArray, fallback: FloatArray) -> FloatArray:
    """``w / length`` where ``length > 0``, else ``fallback`` (broadcast)."""
    ok = length > 0.0
    safe = np.where(ok, length, 1.0)
    return np.where(ok[..., None], w / safe[..., None], fallback)


def tangential_rate(n: FloatArray, wdot: FloatArray, length: FloatArray) -> FloatArray:
    """d/dt (w/|w|) = (I − n nᵀ) ẇ / |w|, and 0 where |w| = 0.

    Args:
        n: The unit vector ``w/|w|`` (..., 3).
        wdot: The rate ẇ (..., 3).
        length: ``|w|`` (...).

    Returns:
        The rate of the unit vector (..., 3).
    """
    ok = length > 0.0
    safe = np.where(ok, length, 1.0)
    out = (wdot - n * rowwise_dot(n, wdot)[..., None]) / safe[..., None]
    return np.where(ok[..., None], out, 0.0)
