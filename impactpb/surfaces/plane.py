"""The plane surface ``f(x) = nᵀ (x − p)`` (eq. (4)), the paper's wall."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.surfaces.base import FloatArray, SurfaceBase
from impactpb.surfaces.validation import check_points, check_unit3, check_vector3, frozen

__all__ = ["Plane"]


class Plane(SurfaceBase):
    """Half-space boundary ``f(x) = nᵀ (x − p)``: free space on the side the normal points to.

    Exact SDF. ``normal_rate`` is zero.

    Args:
        point: A point p on the plane (3,) [m].
        normal: Normal direction (3,), normalised here; it points into free space.

    Raises:
        SurfaceError: Non-finite values, wrong shapes or a zero normal.
    """

    __slots__ = ("_point", "_normal")
    _point: FloatArray
    _normal: FloatArray
    type_name = "plane"

    def __init__(self, point: npt.ArrayLike, normal: npt.ArrayLike) -> None:
        self._setup(point, normal, where="Plane")

    def _setup(self, point: Any, normal: Any, where: str) -> None:
        self._set("_point", frozen(check_vector3(point, f"{where}.point")))
        self._set("_normal", frozen(check_unit3(normal, f"{where}.normal")))

    @property
    def point(self) -> FloatArray:
        """A point on the plane (3,) [m] (read-only)."""
        return self._point

    @property
    def normal_vector(self) -> FloatArray:
        """Unit normal of the plane (3,), pointing into free space (read-only)."""
        return self._normal

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Signed distance nᵀ(x − p) [m] of points ``x`` (..., 3) [m]."""
        p = check_points(x)
        return (p - self._point) @ self._normal

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and unit normal (..., 3) of points ``x`` (..., 3) [m]."""
        p = check_points(x)
        f = (p - self._point) @ self._normal
        normals = np.empty(p.shape)
        normals[...] = self._normal
        return f, normals

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """Zero: the normal of a plane is constant. Shape (..., 3) [1/s]."""
        p = check_points(x)
        v = check_points(xdot, "xdot")
        return np.zeros(np.broadcast_shapes(p.shape, v.shape))

    def describe(self) -> dict[str, Any]:
        """``{"type": "plane", "point": [..], "normal": [..]}``."""
        return {"type": "plane", "point": self._point.tolist(), "normal": self._normal.tolist()}

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._point, self._normal)

