"""Surfaces as signed-distance functions f_wall(x) of the tip position (eq. (4)).

Convention (``docs/architecture.md``): ``f(x) > 0`` in free space, ``f(x) = 0`` on the surface,
``f(x) < 0`` inside the obstacle. ``normal(x)`` is the unit gradient ``∇f/|∇f|`` and points
into free space: moving along ``+normal`` increases ``f``.

Every query is vectorised over leading axes: ``x`` of shape ``(..., 3)`` [m] gives distances
of shape ``(...)`` [m] and normals of shape ``(..., 3)``. The hot path of the simulator uses
:meth:`Surface.distance_and_normal` (one pass) and, for sustained contact on a curved
surface, :meth:`Surface.normal_rate` ``ṅ = d/dt n(x(t)) = (I − n nᵀ) ∇²f ẋ / |∇f|`` (the
Hessian of ``f`` applied to ``ẋ``), which enters the constraint drift
``d/dt (nᵀ ẋ) = nᵀ ẍ + ṅᵀ ẋ``.

Which distances are exact (``|f(x)|`` is the Euclidean distance to the surface, ``|∇f| = 1``
almost everywhere, attribute ``exact_sdf``):

- :class:`Plane`, :class:`Sphere`, :class:`Box` (inside and outside, any rotation) and
  :class:`Cylinder` (infinite or capped, inside and outside) are exact.
- :class:`SurfaceUnion` (min) is exact outside the union but inside it only bounds the depth:
  ``f ≥`` the true signed distance (it under-estimates how deep a point is).
- :class:`Intersection` (max) is exact inside but outside it only bounds the distance:
  ``f ≤`` the true distance (it under-estimates how far a point is).
  Both still have a unit gradient almost everywhere (the active part's), so
  ``ḟ = nᵀ ẋ`` holds exactly for all built-in surfaces.
- :class:`Inverted` is exact iff the surface it negates is.
- :class:`FromFunction` is whatever the user's function is; its normal is normalised, but
  ``nᵀ ẋ`` equals ``ḟ`` only where ``|∇f| = 1``.

On the measure-zero sets where the gradient is undefined (the centre of a sphere, the axis
of a cylinder, the medial planes of a box, the ridge where two parts of a union are equally
close) a deterministic valid unit normal is returned, and ``normal_rate`` is 0 at the centre of
a sphere and on the axis of a cylinder.

Surfaces are immutable value objects: their parameters are read-only arrays, they compare by
value and hash, and :meth:`Surface.describe` gives the config form that :func:`make_surface`
turns back into the same surface (``make_surface(s.describe()) == s``).

``Union`` is a deprecated alias of :class:`SurfaceUnion` (the old name shadowed
``typing.Union``): accessing it warns (``DeprecationWarning``); it goes in the next release.
"""

from __future__ import annotations

import warnings
from typing import Any

from impactpb.surfaces.base import Surface
from impactpb.surfaces.box import Box
from impactpb.surfaces.combination import Intersection, SurfaceUnion
from impactpb.surfaces.cylinder import Cylinder
from impactpb.surfaces.factory import make_surface
from impactpb.surfaces.from_function import FromFunction
from impactpb.surfaces.inverted import Inverted
from impactpb.surfaces.plane import Plane
from impactpb.surfaces.sphere import Sphere

__all__ = [
    "Box",
    "Cylinder",
    "FromFunction",
    "Intersection",
    "Inverted",
    "Plane",
    "Sphere",
    "Surface",
    "SurfaceUnion",
    "make_surface",
]

#: Deprecated name -> its replacement (kept for one release).
_DEPRECATED: dict[str, str] = {"Union": "SurfaceUnion"}


def __getattr__(name: str) -> Any:
    """Resolve a deprecated alias (``Union`` → :class:`SurfaceUnion`) with a warning (PEP 562)."""
    new = _DEPRECATED.get(name)
    if new is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(
        f"impactpb.surfaces.{name} is deprecated; use impactpb.surfaces.{new} instead",
        DeprecationWarning,
        stacklevel=2,
    )
    return globals()[new]
