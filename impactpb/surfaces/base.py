"""The Surface protocol and the shared base class of the built-in surfaces.

A surface is a signed-distance function f_wall(x) of the tip position (eq. (4)): ``f > 0`` in
free space, ``f = 0`` on the surface, ``f < 0`` inside the obstacle. :class:`SurfaceBase`
makes the built-in surfaces immutable value objects (equality and hash by their config form,
pickling by their constructor arguments).
"""

from __future__ import annotations

import json
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@runtime_checkable
class Surface(Protocol):
    """A signed-distance surface: ``f(x) > 0`` free space, ``f = 0`` contact, ``f < 0`` inside."""

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Signed distance f(x) [m] of points ``x`` (..., 3) [m]; shape ``(...)``."""
        ...

    def normal(self, x: npt.ArrayLike) -> FloatArray:
        """Unit normal ∇f/|∇f| at ``x`` (..., 3) [m], pointing into free space; (..., 3)."""
        ...

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Distance (...) [m] and unit normal (..., 3) in one pass."""
        ...

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """Time derivative ṅ (..., 3) [1/s] of the normal along a path with velocity ``xdot``."""
        ...

    def describe(self) -> dict[str, Any]:
        """Config form ``{"type": ..., ...}`` (plain lists and floats)."""
        ...


class SurfaceBase:
    """Shared machinery: immutability, value equality, pickling, default one-pass queries."""

    __slots__ = ()
    type_name: ClassVar[str] = ""
    #: True when |f| is the Euclidean distance to the surface everywhere (|∇f| = 1 a.e.).
    exact_sdf: ClassVar[bool] = True

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable (cannot set {name!r})")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable (cannot delete {name!r})")

    def _set(self, name: str, value: object) -> None:
        object.__setattr__(self, name, value)

    def describe(self) -> dict[str, Any]:  # pragma: no cover - every subclass overrides
        """Config form of the surface."""
        raise NotImplementedError

    def _ctor_args(self) -> tuple[Any, ...]:  # pragma: no cover - every subclass overrides
        raise NotImplementedError

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        return (type(self), self._ctor_args())

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, SurfaceBase)
        return self.describe() == other.describe()

    def __hash__(self) -> int:
        return hash(json.dumps(self.describe(), sort_keys=True))

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in self.describe().items() if k != "type")
        return f"{type(self).__name__}({fields})"

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance and unit normal in one pass (overridden by each surface)."""
        raise NotImplementedError  # pragma: no cover

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """Time derivative of the normal along ``xdot`` (overridden by each surface)."""
        raise NotImplementedError  # pragma: no cover

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Signed distance f(x) [m].

        Args:
            x: Points (..., 3) [m].

        Returns:
            Signed distance (...) [m], > 0 in free space.
        """
        return self.distance_and_normal(x)[0]

    def normal(self, x: npt.ArrayLike) -> FloatArray:
        """Unit normal ∇f/|∇f| pointing into free space.

        Args:
            x: Points (..., 3) [m].

        Returns:
            Unit normals (..., 3).
        """
        return self.distance_and_normal(x)[1]
