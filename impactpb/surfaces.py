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
- :class:`Union` (min) is exact outside the union but inside it only bounds the depth:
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
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from impactpb.errors import SurfaceError

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "Box",
    "Cylinder",
    "FromFunction",
    "Intersection",
    "Inverted",
    "Plane",
    "Sphere",
    "Surface",
    "Union",
    "make_surface",
]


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


# --------------------------------------------------------------------------------------------
# validation helpers


def _points(x: npt.ArrayLike, name: str = "x") -> FloatArray:
    """Return ``x`` as a float array of shape (..., 3) or raise SurfaceError."""
    p = np.asarray(x, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise SurfaceError(f"{name}: expected points of shape (..., 3), got shape {p.shape}")
    return p


def _frozen(a: npt.ArrayLike) -> FloatArray:
    out = np.array(a, dtype=np.float64)  # a private copy
    out.setflags(write=False)
    return out


def _vector3(value: Any, name: str) -> FloatArray:
    """Validate a finite 3-vector."""
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise SurfaceError(f"{name}: expected 3 numbers, got {value!r}") from err
    if v.shape != (3,):
        raise SurfaceError(f"{name}: expected 3 numbers, got shape {v.shape} ({value!r})")
    if not np.all(np.isfinite(v)):
        raise SurfaceError(f"{name}: expected finite values, got {v.tolist()}")
    return v


def _unit3(value: Any, name: str) -> FloatArray:
    """Validate a nonzero finite 3-vector and normalise it."""
    v = _vector3(value, name)
    norm = float(np.linalg.norm(v))
    if not norm > 1e-12:
        raise SurfaceError(f"{name}: expected a nonzero vector, got {v.tolist()}")
    # leave an already-unit vector bit-identical, so describe() → make_surface round-trips
    return v if abs(norm - 1.0) <= 1e-15 else v / norm


def _positive(value: Any, name: str) -> float:
    """Validate a positive finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SurfaceError(f"{name}: expected a positive number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise SurfaceError(f"{name}: expected a positive finite number, got {v}")
    return v


def _rotation(value: Any, name: str) -> FloatArray:
    """Validate a 3×3 rotation matrix (orthonormal to 1e-6, det +1); re-orthonormalise it."""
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


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise dot product over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def _normalize_rows(w: FloatArray, length: FloatArray, fallback: FloatArray) -> FloatArray:
    """``w / length`` where ``length > 0``, else ``fallback`` (broadcast)."""
    ok = length > 0.0
    safe = np.where(ok, length, 1.0)
    return np.where(ok[..., None], w / safe[..., None], fallback)


def _tangential_rate(n: FloatArray, wdot: FloatArray, length: FloatArray) -> FloatArray:
    """d/dt (w/|w|) = (I − n nᵀ) ẇ / |w|, and 0 where |w| = 0."""
    ok = length > 0.0
    safe = np.where(ok, length, 1.0)
    out = (wdot - n * _dot(n, wdot)[..., None]) / safe[..., None]
    return np.where(ok[..., None], out, 0.0)


def _format_vec(v: FloatArray) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in np.ravel(v)) + ")"


# --------------------------------------------------------------------------------------------
# base class


class _SurfaceBase:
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
        assert isinstance(other, _SurfaceBase)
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


# --------------------------------------------------------------------------------------------
# primitives


class Plane(_SurfaceBase):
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
        self._set("_point", _frozen(_vector3(point, f"{where}.point")))
        self._set("_normal", _frozen(_unit3(normal, f"{where}.normal")))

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
        p = _points(x)
        return (p - self._point) @ self._normal

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and unit normal (..., 3) of points ``x`` (..., 3) [m]."""
        p = _points(x)
        f = (p - self._point) @ self._normal
        normals = np.empty(p.shape)
        normals[...] = self._normal
        return f, normals

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """Zero: the normal of a plane is constant. Shape (..., 3) [1/s]."""
        p = _points(x)
        v = _points(xdot, "xdot")
        return np.zeros(np.broadcast_shapes(p.shape, v.shape))

    def describe(self) -> dict[str, Any]:
        """``{"type": "plane", "point": [..], "normal": [..]}``."""
        return {"type": "plane", "point": self._point.tolist(), "normal": self._normal.tolist()}

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._point, self._normal)


class Sphere(_SurfaceBase):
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
        self._set("_center", _frozen(_vector3(center, f"{where}.center")))
        self._set("_radius", _positive(radius, f"{where}.radius"))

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
        p = _points(x)
        return np.linalg.norm(p - self._center, axis=-1) - self._radius

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and radial unit normal (..., 3) of points (..., 3) [m]."""
        r = _points(x) - self._center
        d = np.linalg.norm(r, axis=-1)
        return d - self._radius, _normalize_rows(r, d, self._FALLBACK)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ = (I − n nᵀ) ẋ / |x − c| (..., 3) [1/s]; ``xdot`` (..., 3) [m/s]."""
        r = _points(x) - self._center
        v = _points(xdot, "xdot")
        d = np.linalg.norm(r, axis=-1)
        n = _normalize_rows(r, d, self._FALLBACK)
        return _tangential_rate(n, np.broadcast_to(v, n.shape), d)

    def describe(self) -> dict[str, Any]:
        """``{"type": "sphere", "center": [..], "radius": r}``."""
        return {"type": "sphere", "center": self._center.tolist(), "radius": self._radius}

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._center, self._radius)


class Box(_SurfaceBase):
    """Solid box (oriented): the box is the obstacle, outside is free.

    With local coordinates ``p = Rᵀ (x − c)`` and ``q = |p| − h`` (componentwise),
    ``f = |max(q, 0)| + min(max_k q_k, 0)``: exact SDF inside and outside (corners and edges
    outside are rounded, inside the closest face wins).

    Args:
        center: Centre c (3,) [m].
        half_extents: Half side lengths h > 0 along the box axes (3,) [m].
        rotation: 3×3 rotation matrix R whose columns are the box axes in the world frame
            (default identity). Must be orthonormal to 1e-6 with det +1; it is projected
            onto SO(3) exactly.

    Raises:
        SurfaceError: Non-finite values, wrong shapes, non-positive extents or a rotation
            that is not a proper rotation matrix.
    """

    __slots__ = ("_center", "_half", "_rot")
    _center: FloatArray
    _half: FloatArray
    _rot: FloatArray
    type_name = "box"

    def __init__(
        self,
        center: npt.ArrayLike,
        half_extents: npt.ArrayLike,
        rotation: npt.ArrayLike | None = None,
    ) -> None:
        self._setup(center, half_extents, rotation, where="Box")

    def _setup(self, center: Any, half_extents: Any, rotation: Any, where: str) -> None:
        self._set("_center", _frozen(_vector3(center, f"{where}.center")))
        h = _vector3(half_extents, f"{where}.half_extents")
        if not np.all(h > 0.0):
            raise SurfaceError(
                f"{where}.half_extents: expected 3 positive numbers, got {h.tolist()}"
            )
        self._set("_half", _frozen(h))
        rot = np.eye(3) if rotation is None else _rotation(rotation, f"{where}.rotation")
        self._set("_rot", _frozen(rot))

    @property
    def center(self) -> FloatArray:
        """Centre (3,) [m] (read-only)."""
        return self._center

    @property
    def half_extents(self) -> FloatArray:
        """Half side lengths (3,) [m] (read-only)."""
        return self._half

    @property
    def rotation(self) -> FloatArray:
        """Rotation matrix, columns = box axes in the world frame (3, 3) (read-only)."""
        return self._rot

    def _local(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        p = (_points(x) - self._center) @ self._rot  # Rᵀ (x − c), row convention
        q = np.abs(p) - self._half
        sign = np.where(p >= 0.0, 1.0, -1.0)
        return p, q, sign

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Exact signed distance [m] of points ``x`` (..., 3) [m]."""
        _, q, _ = self._local(x)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        return outside + np.minimum(np.max(q, axis=-1), 0.0)

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and unit normal (..., 3) of points (..., 3) [m]."""
        _, q, sign = self._local(x)
        w = sign * np.maximum(q, 0.0)
        out = np.linalg.norm(w, axis=-1)
        qmax = np.max(q, axis=-1)
        face = np.argmax(q, axis=-1)
        n_in = sign * (np.arange(3) == face[..., None])  # closest face inside (or on it)
        n_local = _normalize_rows(w, out, n_in)
        return out + np.minimum(qmax, 0.0), n_local @ self._rot.T

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s]: nonzero only near edges and corners outside; ``xdot`` [m/s]."""
        _, q, sign = self._local(x)
        pdot = _points(xdot, "xdot") @ self._rot
        w = sign * np.maximum(q, 0.0)
        out = np.linalg.norm(w, axis=-1)
        n_local = _normalize_rows(w, out, np.zeros(3))
        wdot = np.where(q > 0.0, np.broadcast_to(pdot, q.shape), 0.0)
        return _tangential_rate(n_local, wdot, out) @ self._rot.T

    def describe(self) -> dict[str, Any]:
        """``{"type": "box", "center": [..], "half_extents": [..], "rotation": [[..]x3]}``."""
        return {
            "type": "box",
            "center": self._center.tolist(),
            "half_extents": self._half.tolist(),
            "rotation": self._rot.tolist(),
        }

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._center, self._half, self._rot)


class Cylinder(_SurfaceBase):
    """Solid circular cylinder, infinite or capped: the cylinder is the obstacle.

    With ``z = aᵀ(x − c)`` and radial distance ``ρ = |(I − a aᵀ)(x − c)|``: infinite
    ``f = ρ − r``; capped (flat caps at ``z = ±half_length``) ``f`` is the exact 2-D box
    distance in ``(ρ, |z|)``, rounded at the rims outside. Exact SDF in both cases.

    Args:
        center: A point on the axis (the middle of a capped cylinder) (3,) [m].
        axis: Axis direction a (3,), normalised here.
        radius: Radius r > 0 [m].
        half_length: Half length > 0 [m] of a capped cylinder, or None for an infinite one.

    Raises:
        SurfaceError: Non-finite values, wrong shapes, a zero axis or non-positive lengths.
    """

    __slots__ = ("_center", "_axis", "_radius", "_half_length", "_perp")
    _center: FloatArray
    _axis: FloatArray
    _radius: float
    _half_length: float | None
    _perp: FloatArray
    type_name = "cylinder"

    def __init__(
        self,
        center: npt.ArrayLike,
        axis: npt.ArrayLike,
        radius: float,
        half_length: float | None = None,
    ) -> None:
        self._setup(center, axis, radius, half_length, where="Cylinder")

    def _setup(self, center: Any, axis: Any, radius: Any, half_length: Any, where: str) -> None:
        self._set("_center", _frozen(_vector3(center, f"{where}.center")))
        a = _unit3(axis, f"{where}.axis")
        self._set("_axis", _frozen(a))
        self._set("_radius", _positive(radius, f"{where}.radius"))
        hl = None if half_length is None else _positive(half_length, f"{where}.half_length")
        self._set("_half_length", hl)
        # a fixed unit vector orthogonal to the axis, the radial normal on the axis itself
        e = np.eye(3)[int(np.argmin(np.abs(a)))]
        perp = np.cross(a, e)
        self._set("_perp", _frozen(perp / np.linalg.norm(perp)))

    @property
    def center(self) -> FloatArray:
        """A point on the axis (3,) [m] (read-only)."""
        return self._center

    @property
    def axis(self) -> FloatArray:
        """Unit axis direction (3,) (read-only)."""
        return self._axis

    @property
    def radius(self) -> float:
        """Radius [m]."""
        return self._radius

    @property
    def half_length(self) -> float | None:
        """Half length [m], None for an infinite cylinder."""
        return self._half_length

    def _radial(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        r = _points(x) - self._center
        z = r @ self._axis
        rad = r - z[..., None] * self._axis
        rho = np.linalg.norm(rad, axis=-1)
        return z, rho, _normalize_rows(rad, rho, self._perp)

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Exact signed distance [m] of points ``x`` (..., 3) [m]."""
        return self.distance_and_normal(x)[0]

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and unit normal (..., 3) of points (..., 3) [m]."""
        z, rho, e_rho = self._radial(x)
        q1 = rho - self._radius
        if self._half_length is None:
            return q1, e_rho
        q2 = np.abs(z) - self._half_length
        cap = np.where(z >= 0.0, 1.0, -1.0)[..., None] * self._axis
        o1, o2 = np.maximum(q1, 0.0), np.maximum(q2, 0.0)
        w = o1[..., None] * e_rho + o2[..., None] * cap
        out = np.hypot(o1, o2)
        n_in = np.where((q1 >= q2)[..., None], e_rho, cap)
        f = out + np.minimum(np.maximum(q1, q2), 0.0)
        return f, _normalize_rows(w, out, n_in)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s] along ``xdot`` (..., 3) [m/s] (analytic)."""
        z, rho, e_rho = self._radial(x)
        v = np.broadcast_to(_points(xdot, "xdot"), e_rho.shape)
        v_perp = v - _dot(v, self._axis)[..., None] * self._axis  # (I − a aᵀ) ẋ
        e_rho_dot = _tangential_rate(e_rho, v_perp, rho)  # d/dt of the radial unit vector
        q1 = rho - self._radius
        if self._half_length is None:
            return e_rho_dot
        q2 = np.abs(z) - self._half_length
        cap = np.where(z >= 0.0, 1.0, -1.0)[..., None] * self._axis
        o1, o2 = np.maximum(q1, 0.0), np.maximum(q2, 0.0)
        w = o1[..., None] * e_rho + o2[..., None] * cap
        out = np.hypot(o1, o2)
        # ẇ = ρ̇ e_ρ + o1 ė_ρ (radial part active) + ż a (cap part active)
        radial = _dot(v, e_rho)[..., None] * e_rho + o1[..., None] * e_rho_dot
        axial = _dot(v, self._axis)[..., None] * self._axis
        wdot = np.where((q1 > 0.0)[..., None], radial, 0.0) + np.where(
            (q2 > 0.0)[..., None], axial, 0.0
        )
        n = _normalize_rows(w, out, np.zeros(3))
        rate_out = _tangential_rate(n, wdot, out)
        rate_in = np.where((q1 >= q2)[..., None], e_rho_dot, 0.0)
        return np.where((out > 0.0)[..., None], rate_out, rate_in)

    def describe(self) -> dict[str, Any]:
        """``{"type": "cylinder", "center", "axis", "radius", "half_length" (None: infinite)}``."""
        return {
            "type": "cylinder",
            "center": self._center.tolist(),
            "axis": self._axis.tolist(),
            "radius": self._radius,
            "half_length": self._half_length,
        }

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._center, self._axis, self._radius, self._half_length)


# --------------------------------------------------------------------------------------------
# combinations


def _check_parts(parts: Sequence[Any], where: str) -> tuple[Surface, ...]:
    if len(parts) == 0:
        raise SurfaceError(f"{where}.parts: expected at least one surface, got none")
    for i, part in enumerate(parts):
        if not isinstance(part, Surface):
            raise SurfaceError(f"{where}.parts[{i}]: expected a Surface, got {type(part).__name__}")
    return tuple(parts)


class _Combination(_SurfaceBase):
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
        p = _points(x)
        fs = np.stack([np.asarray(s.distance(p), dtype=np.float64) for s in self._parts])
        return np.take_along_axis(fs, self._active(fs)[None], axis=0)[0]

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Distance (...) [m] and normal (..., 3) of the active (closest/farthest) part."""
        p = _points(x)
        pairs = [s.distance_and_normal(p) for s in self._parts]
        fs = np.stack([np.asarray(f, dtype=np.float64) for f, _ in pairs])
        ns = np.stack([np.broadcast_to(n, p.shape) for _, n in pairs])
        k = self._active(fs)
        f = np.take_along_axis(fs, k[None], axis=0)[0]
        n = np.take_along_axis(ns, k[None, ..., None], axis=0)[0]
        return f, n

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s] of the active part along ``xdot`` (..., 3) [m/s]."""
        p = _points(x)
        v = _points(xdot, "xdot")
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


class Union(_Combination):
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


class Intersection(_Combination):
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


class Inverted(_SurfaceBase):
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


# --------------------------------------------------------------------------------------------
# user function


class FromFunction(_SurfaceBase):
    """Surface from a user function ``f(x)`` with an optional gradient.

    Args:
        f: Signed distance (or any function with the same sign convention) [m]. It must
            accept points of shape (..., 3) [m] and return shape (...) (NumPy broadcasting);
            set ``vectorized=False`` if it only takes one point (3,) and returns a float.
        grad: Gradient ∇f with the same calling convention returning (..., 3), or None for
            central differences with ``step``. It is normalised; it need not be unit.
        step: Central-difference step [m] of the gradient (used when ``grad`` is None).
        rate_step: Central-difference step [m] of ``normal_rate`` (directional derivative of
            the normal along ``ẋ``). The default 1e-4 balances truncation against the noise of
            a finite-difference gradient.
        vectorized: Whether ``f`` and ``grad`` accept arrays of points.

    Not an exact SDF in general: ``nᵀ ẋ`` equals ``ḟ`` only where ``|∇f| = 1``. The config
    form (``describe``) names the function but :func:`make_surface` cannot rebuild it.

    Raises:
        SurfaceError: Non-callable ``f``/``grad``, bad steps, a function returning the wrong
            shape, or a vanishing gradient where the normal is asked for.
    """

    __slots__ = ("_f", "_grad", "_step", "_rate_step", "_vectorized")
    _f: Callable[[FloatArray], Any]
    _grad: Callable[[FloatArray], Any] | None
    _step: float
    _rate_step: float
    _vectorized: bool
    type_name = "function"
    exact_sdf = False

    def __init__(
        self,
        f: Callable[[FloatArray], Any],
        grad: Callable[[FloatArray], Any] | None = None,
        step: float = 1e-6,
        rate_step: float = 1e-4,
        vectorized: bool = True,
    ) -> None:
        if not callable(f):
            raise SurfaceError(f"FromFunction.f: expected a callable, got {type(f).__name__}")
        if grad is not None and not callable(grad):
            raise SurfaceError(
                f"FromFunction.grad: expected a callable or None, got {type(grad).__name__}"
            )
        self._set("_f", f)
        self._set("_grad", grad)
        self._set("_step", _positive(step, "FromFunction.step"))
        self._set("_rate_step", _positive(rate_step, "FromFunction.rate_step"))
        self._set("_vectorized", bool(vectorized))

    def _call(self, fn: Callable[[FloatArray], Any], p: FloatArray, tail: tuple[int, ...]) -> Any:
        if self._vectorized:
            out = np.asarray(fn(p), dtype=np.float64)
        else:
            flat = p.reshape(-1, 3)
            out = np.array([np.asarray(fn(pt), dtype=np.float64) for pt in flat])
            out = out.reshape(p.shape[:-1] + tail)
        expected = p.shape[:-1] + tail
        if out.shape != expected:
            raise SurfaceError(
                f"FromFunction: {getattr(fn, '__name__', 'function')} returned shape "
                f"{out.shape} for points of shape {p.shape}, expected {expected}"
            )
        return out

    def _gradient(self, p: FloatArray) -> FloatArray:
        if self._grad is not None:
            return self._call(self._grad, p, (3,))
        h = self._step
        offsets = np.concatenate([np.eye(3), -np.eye(3)]) * h  # (6, 3)
        fs = self._call(self._f, p[..., None, :] + offsets, ())  # (..., 6)
        return (fs[..., :3] - fs[..., 3:]) / (2.0 * h)

    def _unit(self, g: FloatArray, p: FloatArray) -> FloatArray:
        norm = np.linalg.norm(g, axis=-1)
        if not np.all(norm > 0.0):
            bad = p[norm <= 0.0][0] if p.ndim > 1 else p
            raise SurfaceError(
                f"FromFunction: the gradient vanishes at x = {_format_vec(bad)} m; "
                "the normal is undefined there"
            )
        return g / norm[..., None]

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """f(x) [m] of points (..., 3) [m]."""
        p = _points(x)
        return self._call(self._f, p, ())

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """f(x) (...) [m] and ∇f/|∇f| (..., 3) of points (..., 3) [m]."""
        p = _points(x)
        return self._call(self._f, p, ()), self._unit(self._gradient(p), p)

    def normal(self, x: npt.ArrayLike) -> FloatArray:
        """∇f/|∇f| (..., 3) of points (..., 3) [m]."""
        p = _points(x)
        return self._unit(self._gradient(p), p)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s] by central differences of the normal along ``xdot`` [m/s]."""
        p = _points(x)
        v = _points(xdot, "xdot")
        p, v = np.broadcast_arrays(p, v)
        speed = np.linalg.norm(v, axis=-1)
        u = _normalize_rows(v, speed, np.zeros(3))
        eps = self._rate_step
        both = np.stack([p + eps * u, p - eps * u])  # (2, ..., 3)
        n = self._unit(self._gradient(both), both)
        return (n[0] - n[1]) * (speed / (2.0 * eps))[..., None]

    def describe(self) -> dict[str, Any]:
        """``{"type": "function", "function": name, "gradient": name | None, ...}``."""
        return {
            "type": "function",
            "function": getattr(self._f, "__qualname__", repr(self._f)),
            "gradient": None
            if self._grad is None
            else getattr(self._grad, "__qualname__", repr(self._grad)),
            "step": self._step,
            "rate_step": self._rate_step,
            "vectorized": self._vectorized,
        }

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._f, self._grad, self._step, self._rate_step, self._vectorized)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, FromFunction)
        return self._ctor_args() == other._ctor_args()

    def __hash__(self) -> int:
        return hash(self._ctor_args())


# --------------------------------------------------------------------------------------------
# config form


_SPEC_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # type: (required keys, optional keys)
    "plane": (("point", "normal"), ()),
    "sphere": (("center", "radius"), ()),
    "box": (("center", "half_extents"), ("rotation",)),
    "cylinder": (("center", "axis", "radius"), ("half_length",)),
    "union": (("parts",), ()),
    "intersection": (("parts",), ()),
    "inverted": (("surface",), ()),
}


def make_surface(spec: Mapping[str, Any], path: str = "surface") -> Surface:
    """Build a surface from its config form (the inverse of ``describe()``).

    Examples: ``{"type": "plane", "point": [-0.2, 0, 0], "normal": [1, 0, 0]}``,
    ``{"type": "union", "parts": [{...}, {...}]}``, ``{"type": "inverted", "surface": {...}}``.
    Keys: plane ``point, normal``; sphere ``center, radius``; box ``center, half_extents,
    rotation (optional)``; cylinder ``center, axis, radius, half_length (optional, null =
    infinite)``; union/intersection ``parts``; inverted ``surface``. Lengths in [m].

    Args:
        spec: The mapping (e.g. loaded from YAML); unknown keys are errors.
        path: Dotted location of ``spec`` used in error messages (e.g. ``surface``).

    Returns:
        The surface.

    Raises:
        SurfaceError: A missing, unknown or invalid key, named by its dotted path
            (e.g. ``surface.parts[1].radius: expected a positive finite number, got -1.0``).
    """
    if not isinstance(spec, Mapping):
        raise SurfaceError(f"{path}: expected a mapping with a 'type' key, got {spec!r}")
    if "type" not in spec:
        raise SurfaceError(f"{path}.type: missing (one of {', '.join(_SPEC_KEYS)})")
    kind = spec["type"]
    if kind == "function":
        raise SurfaceError(
            f"{path}.type: 'function' surfaces wrap Python callables and cannot be built from a "
            "config; construct impactpb.surfaces.FromFunction in code"
        )
    if not isinstance(kind, str) or kind not in _SPEC_KEYS:
        raise SurfaceError(f"{path}.type: expected one of {', '.join(_SPEC_KEYS)}, got {kind!r}")
    required, optional = _SPEC_KEYS[kind]
    for key in spec:
        if key != "type" and key not in required and key not in optional:
            allowed = ", ".join(("type",) + required + optional)
            raise SurfaceError(
                f"{path}.{key}: unknown key for a {kind} surface (allowed: {allowed})"
            )
    for key in required:
        if key not in spec:
            raise SurfaceError(f"{path}.{key}: missing (required for a {kind} surface)")

    if kind == "plane":
        plane = Plane.__new__(Plane)
        plane._setup(spec["point"], spec["normal"], where=path)
        return plane
    if kind == "sphere":
        sphere = Sphere.__new__(Sphere)
        sphere._setup(spec["center"], spec["radius"], where=path)
        return sphere
    if kind == "box":
        box = Box.__new__(Box)
        box._setup(spec["center"], spec["half_extents"], spec.get("rotation"), where=path)
        return box
    if kind == "cylinder":
        cyl = Cylinder.__new__(Cylinder)
        cyl._setup(
            spec["center"], spec["axis"], spec["radius"], spec.get("half_length"), where=path
        )
        return cyl
    if kind == "inverted":
        inv = Inverted.__new__(Inverted)
        inv._setup(make_surface(spec["surface"], f"{path}.surface"), where=path)
        return inv
    # union / intersection
    parts_spec = spec["parts"]
    if isinstance(parts_spec, (str, bytes, Mapping)) or not isinstance(parts_spec, Sequence):
        raise SurfaceError(f"{path}.parts: expected a list of surfaces, got {parts_spec!r}")
    parts = [make_surface(p, f"{path}.parts[{i}]") for i, p in enumerate(parts_spec)]
    cls: type[_Combination] = Union if kind == "union" else Intersection
    combo = cls.__new__(cls)
    combo._setup(parts, where=path)
    return combo
