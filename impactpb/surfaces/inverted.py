"""The complement of a surface, ``f = −f_s``: a cavity the robot works inside."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import SurfaceError
from impactpb.surfaces.base import FloatArray, Surface, SurfaceBase

__all__ = ["Inverted"]


class Inverted(SurfaceBase):
    """Complement of a surface, ``f = −f_s``: what was inside becomes free space.

    ``Inverted(Sphere(c, r))`` is a spherical cavity (the robot works inside it). Exact iff
    the wrapped surface is.

    Args:
        surface: The surface to invert.

    Raises:
        SurfaceError: ``surface`` is not a Surface.
    """

    __slots__ = ("_surface",)
    _surface: Surface
    type_name = "inverted"

    def __init__(self, surface: Surface) -> None:
        self._setup(surface, where="Inverted")

    def _setup(self, surface: Any, where: str) -> None:
        if not isinstance(surface, Surface):
            raise SurfaceError(f"{where}.surface: expected a Surface, got {type(surface).__name__}")
        self._set("_surface", surface)

    @property
    def surface(self) -> Surface:
        """The inverted surface."""
        return self._surface

    @property
    def exact_sdf(self) -> bool:  # type: ignore[override]
        """True iff the wrapped surface is an exact SDF."""
        return bool(getattr(self._surface, "exact_sdf", False))

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Signed distance −f_s(x) [m] of points (..., 3) [m]."""
        return -np.asarray(self._surface.distance(x), dtype=np.float64)

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Distance −f_s (...) [m] and normal −n_s (..., 3)."""
        f, n = self._surface.distance_and_normal(x)
        return -np.asarray(f, dtype=np.float64), -np.asarray(n, dtype=np.float64)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """−ṅ_s (..., 3) [1/s] along ``xdot`` (..., 3) [m/s]."""
        return -np.asarray(self._surface.normal_rate(x, xdot), dtype=np.float64)

    def describe(self) -> dict[str, Any]:
        """``{"type": "inverted", "surface": spec}``."""
        return {"type": "inverted", "surface": self._surface.describe()}

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._surface,)
