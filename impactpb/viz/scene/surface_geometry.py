"""Semi-transparent geometry of a surface, from its ``describe()`` dict.

A plane is drawn as a finite thin slab on its solid side, sized and centred on the region
of the motion (it is infinite); sphere, box and cylinder as themselves (an infinite cylinder
is cut to the region); unions and intersections as their parts; an inverted surface as the
surface it negates. :class:`~impactpb.surfaces.FromFunction` has no geometry and is skipped
with a warning.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError
from impactpb.viz.scene.nodes import COLORS, SceneNode
from impactpb.viz.scene.transforms import frame_with_axis, homogeneous, unit

with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg

FloatArray = npt.NDArray[np.float64]
Part = tuple[Any, FloatArray, FloatArray]
"""One drawn part: (meshcat object, placement (4, 4) [m], half extents of a box around it
in the part's frame (3,) [m])."""

__all__ = ["SURFACE_OPACITY", "surface_nodes"]

SURFACE_OPACITY = 0.35
"""Opacity of the surface geometry (0 transparent, 1 opaque)."""


def surface_nodes(surface: Any, center: npt.ArrayLike, size: float, up: npt.ArrayLike | None = None,
                  prefix: str = "surface") -> list[SceneNode]:
    """Semi-transparent geometry of a surface.

    Args:
        surface: A surface of :mod:`impactpb.surfaces` (anything with ``describe()``), or
            its ``describe()`` dict.
        center: Centre of the region of interest (the impacts, the tip trace) (3,) [m];
            infinite surfaces (planes, infinite cylinders) are drawn around it.
        size: Size of the region of interest [m]; a plane is drawn as a square slab of side
            ``size`` and thickness ``size / 50``.
        up: Preferred in-plane "up" direction for a plane slab (3,), e.g. ``-gravity``.
        prefix: Path prefix of the nodes.

    Returns:
        One node per drawn part (``{prefix}/0``, ``{prefix}/1``, ...).
    """
    c = np.asarray(center, dtype=float).reshape(3)
    if not (size > 0 and math.isfinite(size)):
        raise InputError(f"surface region size must be positive, got {size}")
    objs: list[Part] = []
    _collect_surface(_spec(surface), c, float(size), up, objs, depth=0)
    return [
        SceneNode(f"{prefix}/{k}", obj, tf, _box_corners(tf, half))
        for k, (obj, tf, half) in enumerate(objs)
    ]


def _spec(surface: Any) -> Mapping[str, Any]:
    """The ``describe()`` dict of a surface (a dict is taken as it is)."""
    if isinstance(surface, Mapping):
        return surface
    describe = getattr(surface, "describe", None)
    if describe is None:
        raise InputError(f"surface {surface!r} has no describe(); cannot draw it")
    spec = describe()
    if not isinstance(spec, Mapping) or "type" not in spec:
        raise InputError(f"surface.describe() must return a dict with a 'type', got {spec!r}")
    return spec


def _box_corners(tf: FloatArray, half: FloatArray) -> FloatArray:
    """The 8 corners of a box of half extents ``half`` placed at ``tf`` (8, 3) [m]."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return np.asarray((signs * half) @ tf[:3, :3].T + tf[:3, 3])


def _collect_surface(spec: Mapping[str, Any], center: FloatArray, size: float,
                     up: npt.ArrayLike | None, out: list[Part], depth: int) -> None:
    """Append the parts of ``spec`` to ``out``: composites recursively, primitives drawn."""
    kind = str(spec.get("type", "")).lower()
    if depth > 32:
        raise InputError("surface description nested more than 32 levels deep")
    if kind in ("union", "intersection"):
        for part in spec.get("parts", []):
            _collect_surface(_spec(part), center, size, up, out, depth + 1)
        return
    if kind == "inverted":
        _collect_surface(_spec(spec["surface"]), center, size, up, out, depth + 1)
        return
    build = _PRIMITIVES.get(kind)
    if build is not None:
        out.append(build(spec, center, size, up))
    elif kind in ("function", "from_function"):
        warnings.warn("a FromFunction surface has no geometry to draw; skipped in the 3D scene",
                      UserWarning, stacklevel=4)
    else:
        warnings.warn(f"surface type {kind!r} cannot be drawn; skipped", UserWarning,
                      stacklevel=4)


def _surface_material() -> Any:
    """The semi-transparent material of every surface part."""
    return mg.MeshPhongMaterial(
        color=COLORS["surface"], opacity=SURFACE_OPACITY, transparent=True, depthWrite=False
    )


def _plane_part(spec: Mapping[str, Any], center: FloatArray, size: float,
                up: npt.ArrayLike | None) -> Part:
    """A square slab of side ``size`` under the foot of ``center`` on the plane.

    The slab's free-space face lies on the plane, its body on the solid side (f < 0); its
    in-plane axes follow ``up`` when given.
    """
    normal = unit(spec["normal"], "plane.normal")
    point = np.asarray(spec["point"], dtype=float).reshape(3)
    foot = center - normal * float(normal @ (center - point))
    thickness = size / 50.0
    hint = None if up is None else np.asarray(up, dtype=float)
    rot = frame_with_axis(normal, 2, hint=None if hint is None else np.cross(hint, normal))
    tf = homogeneous(rot, foot - normal * thickness / 2.0)
    return (mg.Mesh(mg.Box([size, size, thickness]), _surface_material()), tf,
            np.array([size, size, thickness]) / 2.0)


def _sphere_part(spec: Mapping[str, Any], center: FloatArray, size: float,
                 up: npt.ArrayLike | None) -> Part:
    """The sphere itself."""
    tf = homogeneous(None, spec["center"])
    radius = float(spec["radius"])
    return mg.Mesh(mg.Sphere(radius), _surface_material()), tf, np.full(3, radius)


def _box_part(spec: Mapping[str, Any], center: FloatArray, size: float,
              up: npt.ArrayLike | None) -> Part:
    """The (rotated) box itself."""
    half = np.asarray(spec["half_extents"], dtype=float).reshape(3)
    rot = np.asarray(spec.get("rotation") if spec.get("rotation") is not None else np.eye(3),
                     dtype=float)
    tf = homogeneous(rot, spec["center"])
    return mg.Mesh(mg.Box([float(x) for x in 2.0 * half]), _surface_material()), tf, half


def _cylinder_part(spec: Mapping[str, Any], center: FloatArray, size: float,
                   up: npt.ArrayLike | None) -> Part:
    """The cylinder; an infinite one cut to length ``size`` around the region of interest."""
    axis = unit(spec["axis"], "cylinder.axis")
    base = np.asarray(spec["center"], dtype=float).reshape(3)
    half_length = spec.get("half_length")
    if half_length is None:  # infinite: cut it around the region of interest
        mid = base + axis * float(axis @ (center - base))
        length = size
    else:
        mid, length = base, 2.0 * float(half_length)
    radius = float(spec["radius"])
    tf = homogeneous(frame_with_axis(axis, 1), mid)  # three.js cylinder axis is y
    return (mg.Mesh(mg.Cylinder(length, radius), _surface_material()), tf,
            np.array([radius, length / 2.0, radius]))


_PRIMITIVES: dict[str, Callable[[Mapping[str, Any], FloatArray, float, npt.ArrayLike | None],
                                Part]] = {
    "plane": _plane_part,
    "sphere": _sphere_part,
    "box": _box_part,
    "cylinder": _cylinder_part,
}
"""The drawable surface types and how each is drawn."""
