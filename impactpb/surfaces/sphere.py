"""The sphere surface ``f(x) = |x − c| − r``: a solid ball (or, inverted, a spherical cavity)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from impactpb.surfaces.base import FloatArray, SurfaceBase
from impactpb.surfaces.rowwise import normalize_rows, tangential_rate
from impactpb.surfaces.validation import check_points, check_positive, check_vector3, frozen

__all__ = ["Sphere"]


class Sphere(SurfaceBase):
    """Sphere ``f(x) = |x − c| − r``: the ball is the obstacle, outside is free.

    Exact SDF. Use ``Inverted(Sphere(...))`` for a robot working inside a spherical shell.

    Args:
        center: Centre c (3,) [m].
        radius: Radius r > 0 [m].

    Raises:
        SurfaceError: Non-finite values, wrong shapes or a non-positive radius.
    """

    __slots__ = ("_center", "_radius")
    _center: FloatArray
    _radius: float
    type_name = "sphere"
    _FALLBACK: ClassVar[FloatArray] = np.array([0.0, 0.0, 1.0])

    def __init__(self, center: npt.ArrayLike, radius: float) -> None:
        self._setup(center, radius, where="Sphere")

    def _setup(self, center: Any, radius: Any, where: str) -> None:
        self._set("_center", frozen(check_vector3(center, f"{where}.center")))
        self._set("_radius", check_positive(radius, f"{where}.radius"))

    @property
    def center(self) -> FloatArray:
        """Centre (3,) [m] (read-only)."""
        return self._center

    @property
    def radius(self) -> float:
        """Radius [m]."""
        return self._radius

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Signed distance |x − c| − r [m] of points ``x`` (..., 3) [m]."""
        p = check_points(x)
        return np.linalg.norm(p - self._center, axis=-1) - self._radius

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and radial unit normal (..., 3) of points (..., 3) [m]."""
        r = check_points(x) - self._center
        d = np.linalg.norm(r, axis=-1)
        return d - self._radius, normalize_rows(r, d, self._FALLBACK)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ = (I − n nᵀ) ẋ / |x − c| (..., 3) [1/s]; ``xdot`` (..., 3) [m/s]."""
        r = check_points(x) - self._center
        v = check_points(xdot, "xdot")
        d = np.linalg.norm(r, axis=-1)
        n = normalize_rows(r, d, self._FALLBACK)
        return tangential_rate(n, np.broadcast_to(v, n.shape), d)

    def describe(self) -> dict[str, Any]:
        """``{"type": "sphere", "center": [..], "radius": r}``."""
        return {"type": "sphere", "center": self._center.tolist(), "radius": self._radius}

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._center, self._radius)
