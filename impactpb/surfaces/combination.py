"""Constructive solid geometry: the union (min) and intersection (max) of surfaces."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from impactpb.errors import SurfaceError
from impactpb.surfaces.base import FloatArray, Surface, SurfaceBase
from impactpb.surfaces.validation import check_points

__all__ = ["Combination", "Intersection", "SurfaceUnion"]


def _check_parts(parts: Sequence[Any], where: str) -> tuple[Surface, ...]:
    if len(parts) == 0:
        raise SurfaceError(f"{where}.parts: expected at least one surface, got none")
    for i, part in enumerate(parts):
        if not isinstance(part, Surface):
            raise SurfaceError(f"{where}.parts[{i}]: expected a Surface, got {type(part).__name__}")
    return tuple(parts)


class Combination(SurfaceBase):
    """min (union) or max (intersection) of several surfaces."""

    __slots__ = ("_parts",)
    _parts: tuple[Surface, ...]
    exact_sdf = False
    _pick: ClassVar[Callable[..., Any]]

    def __init__(self, *parts: Surface) -> None:
        self._setup(parts, where=type(self).__name__)

    def _setup(self, parts: Sequence[Any], where: str) -> None:
        self._set("_parts", _check_parts(parts, where))

    @property
    def parts(self) -> tuple[Surface, ...]:
        """The combined surfaces."""
        return self._parts

    def _active(self, fs: FloatArray) -> npt.NDArray[np.intp]:
        return np.asarray(type(self)._pick(fs, axis=0), dtype=np.intp)

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Signed distance (...) [m] of points (..., 3) [m]."""
        p = check_points(x)
        fs = np.stack([np.asarray(s.distance(p), dtype=np.float64) for s in self._parts])
        return np.take_along_axis(fs, self._active(fs)[None], axis=0)[0]

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Distance (...) [m] and normal (..., 3) of the active (closest/farthest) part."""
        p = check_points(x)
        pairs = [s.distance_and_normal(p) for s in self._parts]
        fs = np.stack([np.asarray(f, dtype=np.float64) for f, _ in pairs])
        ns = np.stack([np.broadcast_to(n, p.shape) for _, n in pairs])
        k = self._active(fs)
        f = np.take_along_axis(fs, k[None], axis=0)[0]
        n = np.take_along_axis(ns, k[None, ..., None], axis=0)[0]
        return f, n

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s] of the active part along ``xdot`` (..., 3) [m/s]."""
        p = check_points(x)
        v = check_points(xdot, "xdot")
        shape = np.broadcast_shapes(p.shape, v.shape)
        fs = np.stack(
            [np.broadcast_to(s.distance(p), shape[:-1]).astype(np.float64) for s in self._parts]
        )
        rates = np.stack([np.broadcast_to(s.normal_rate(p, v), shape) for s in self._parts])
        k = self._active(fs)
        return np.take_along_axis(rates, k[None, ..., None], axis=0)[0]

    def describe(self) -> dict[str, Any]:
        """``{"type": "union" | "intersection", "parts": [spec, ...]}``."""
        return {"type": self.type_name, "parts": [s.describe() for s in self._parts]}

    def _ctor_args(self) -> tuple[Any, ...]:
        return self._parts


class SurfaceUnion(Combination):
    """Union of obstacles, ``f = min_i f_i`` (free space is outside every part).

    Exact outside the union; inside it the depth is under-estimated (``f ≥`` the true
    signed distance). The normal (and its rate) is the closest part's.

    Args:
        *parts: The surfaces to unite (at least one).

    Raises:
        SurfaceError: No parts, or a part that is not a Surface.
    """

    __slots__ = ()
    type_name = "union"
    _pick = staticmethod(np.argmin)


class Intersection(Combination):
    """Intersection of obstacles, ``f = max_i f_i`` (inside only where inside every part).

    Exact inside; outside the distance is under-estimated (``f ≤`` the true distance). The
    normal (and its rate) is the part with the largest ``f``.

    Args:
        *parts: The surfaces to intersect (at least one).

    Raises:
        SurfaceError: No parts, or a part that is not a Surface.
    """

    __slots__ = ()
    type_name = "intersection"
    _pick = staticmethod(np.argmax)
