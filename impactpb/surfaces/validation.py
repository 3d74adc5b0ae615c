"""Validation of surface parameters and query points; read-only parameter arrays.

Every check raises :class:`~impactpb.errors.SurfaceError` naming the offending parameter
(``Sphere.radius``, or the dotted config path such as ``surface.parts[1].radius``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import SurfaceError

FloatArray = npt.NDArray[np.float64]


def check_points(x: npt.ArrayLike, name: str = "x") -> FloatArray:
    """Return query points as a float array of shape (..., 3).

    Args:
        x: Points (..., 3) [m] (or velocities [m/s]).
        name: Name of the argument used in the error message.

    Returns:
        The points as float64.

    Raises:
        SurfaceError: The last axis is not of length 3.
    """
    p = np.asarray(x, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise SurfaceError(f"{name}: expected points of shape (..., 3), got shape {p.shape}")
    return p


def frozen(a: npt.ArrayLike) -> FloatArray:
    """A private read-only float64 copy of ``a``."""
    out = np.array(a, dtype=np.float64)  # a private copy
    out.setflags(write=False)
    return out


def check_vector3(value: Any, name: str) -> FloatArray:
    """Validate a finite 3-vector.

    Raises:
        SurfaceError: Not 3 numbers, or a non-finite value.
    """
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise SurfaceError(f"{name}: expected 3 numbers, got {value!r}") from err
    if v.shape != (3,):
        raise SurfaceError(f"{name}: expected 3 numbers, got shape {v.shape} ({value!r})")
    if not np.all(np.isfinite(v)):
        raise SurfaceError(f"{name}: expected finite values, got {v.tolist()}")
    return v


def check_unit3(value: Any, name: str) -> FloatArray:
    """Validate a nonzero finite 3-vector and normalise it.

    Raises:
        SurfaceError: Not 3 finite numbers, or a zero vector.
    """
    v = check_vector3(value, name)
    norm = float(np.linalg.norm(v))
    if not norm > 1e-12:
        raise SurfaceError(f"{name}: expected a nonzero vector, got {v.tolist()}")
    # leave an already-unit vector bit-identical, so describe() → make_surface round-trips
    return v if abs(norm - 1.0) <= 1e-15 else v / norm


def check_positive(value: Any, name: str) -> float:
    """Validate a positive finite real number.

    Raises:
        SurfaceError: Not a real number, or not positive and finite.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SurfaceError(f"{name}: expected a positive number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise SurfaceError(f"{name}: expected a positive finite number, got {v}")
    return v


def check_rotation(value: Any, name: str) -> FloatArray:
    """Validate a 3×3 rotation matrix (orthonormal to 1e-6, det +1); re-orthonormalise it.

    Raises:
        SurfaceError: Not a finite 3×3 matrix, not orthonormal, or a reflection.
    """
    try:
        r = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise SurfaceError(f"{name}: expected a 3x3 rotation matrix, got {value!r}") from err
    if r.shape != (3, 3):
        raise SurfaceError(f"{name}: expected a 3x3 rotation matrix, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise SurfaceError(f"{name}: expected finite values, got {r.tolist()}")
    err_orth = float(np.max(np.abs(r.T @ r - np.eye(3))))
    if err_orth > 1e-6:
        raise SurfaceError(
            f"{name}: expected an orthonormal matrix (RᵀR = I), max |RᵀR − I| = {err_orth:.3g}"
        )
    if np.linalg.det(r) <= 0.0:
        raise SurfaceError(f"{name}: expected a proper rotation (det = +1), got a reflection")
    if err_orth > 1e-12:  # project onto SO(3) (polar factor) so the stored matrix is exact
        u, _, vt = np.linalg.svd(r)
        r = u @ vt
    return r
