"""Meshcat objects of primitive shapes: materials, the cylinder axis fix, capsules.

URDF cylinders run along their local z axis, three.js cylinders along y: primitives get a
fixed intrinsic rotation (:class:`TransformedGeometry`). Capsules are built as triangle
meshes.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError

with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg

FloatArray = npt.NDArray[np.float64]

__all__ = ["TransformedGeometry", "capsule_mesh", "primitive_object", "rgba_to_material"]

# three.js cylinders are along y; URDF/coal cylinders along z. This rotation maps y to z.
Y_TO_Z = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


class TransformedGeometry(mg.Geometry):
    """Wraps a meshcat geometry with a fixed intrinsic transform (rotation, mesh scale)."""

    def __init__(self, inner: Any, matrix: FloatArray) -> None:
        super().__init__()
        self.inner = inner
        self.uuid = inner.uuid
        self.matrix = np.asarray(matrix, dtype=float)

    def intrinsic_transform(self) -> FloatArray:
        """The transform meshcat hands to three.js (the transpose of :attr:`matrix`)."""
        # meshcat's Object.lower flattens this row-major, three.js reads it column-major:
        # hand over the transpose so the viewer applies `matrix` itself.
        return np.asarray(self.matrix.T)

    def lower(self, object_data: Any) -> dict[str, Any]:
        """The wrapped geometry's meshcat message."""
        return dict(self.inner.lower(object_data))


def rgba_to_material(rgba: npt.ArrayLike, **extra: Any) -> Any:
    """A Phong material of an RGB(A) colour with components in [0, 1].

    Args:
        rgba: 3 or 4 components (clipped to [0, 1]); the 4th is the opacity.
        **extra: Further :class:`meshcat.geometry.MeshPhongMaterial` arguments.

    Raises:
        InputError: If the colour does not have 3 or 4 components.
    """
    c = np.clip(np.asarray(rgba, dtype=float).reshape(-1), 0.0, 1.0)
    if c.size not in (3, 4):
        raise InputError(f"a colour needs 3 or 4 components in [0, 1], got {c.size}")
    color = (int(round(c[0] * 255)) << 16) | (int(round(c[1] * 255)) << 8) | int(round(c[2] * 255))
    opacity = float(c[3]) if c.size == 4 else 1.0
    return mg.MeshPhongMaterial(color=color, opacity=opacity, **extra)


def capsule_mesh(radius: float, length: float, n_around: int = 24, n_cap: int = 8) -> Any:
    """Triangle mesh of a capsule along z (a cylinder with hemispherical caps).

    Args:
        radius: Radius of the cylinder and the caps [m].
        length: Length of the cylindrical part, between the caps' centres [m].
        n_around: Number of vertices around the axis.
        n_cap: Number of latitude steps per cap.

    Returns:
        A :class:`meshcat.geometry.TriangularMeshGeometry`.
    """
    if not (radius > 0 and length >= 0):
        raise InputError(f"capsule: need radius > 0 and length >= 0, got {radius}, {length}")
    lat_south = np.linspace(-np.pi / 2, 0.0, n_cap + 1)
    lat_north = np.linspace(0.0, np.pi / 2, n_cap + 1)
    rings = [(lat, -length / 2) for lat in lat_south] + [(lat, length / 2) for lat in lat_north]
    phi = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False)
    vertices = np.array(
        [
            [radius * math.cos(lat) * math.cos(p), radius * math.cos(lat) * math.sin(p),
             radius * math.sin(lat) + dz]
            for lat, dz in rings
            for p in phi
        ]
    )
    faces = []
    for r in range(len(rings) - 1):
        for j in range(n_around):
            a = r * n_around + j
            b = r * n_around + (j + 1) % n_around
            c = (r + 1) * n_around + j
            d = (r + 1) * n_around + (j + 1) % n_around
            faces.append((a, b, d))
            faces.append((a, d, c))
    return mg.TriangularMeshGeometry(vertices, np.array(faces))


def primitive_object(geom_obj: Any) -> Any | None:
    """The meshcat object of a primitive GeometryObject (coal shape), or None.

    Cylinders, boxes, spheres, capsules, ellipsoids and cones are drawn in the colour of
    the URDF material (``meshColor``); other shapes give None.
    """
    geom = geom_obj.geometry
    kind = type(geom).__name__
    material = rgba_to_material(geom_obj.meshColor)
    if kind == "Cylinder":
        inner = mg.Cylinder(2.0 * float(geom.halfLength), float(geom.radius))
        return mg.Mesh(TransformedGeometry(inner, Y_TO_Z), material)
    if kind == "Box":
        return mg.Mesh(mg.Box([float(x) for x in 2.0 * np.asarray(geom.halfSide)]), material)
    if kind == "Sphere":
        return mg.Mesh(mg.Sphere(float(geom.radius)), material)
    if kind == "Capsule":
        return mg.Mesh(capsule_mesh(float(geom.radius), 2.0 * float(geom.halfLength)), material)
    if kind == "Ellipsoid":
        return mg.Mesh(mg.Ellipsoid([float(x) for x in np.asarray(geom.radii)]), material)
    if kind == "Cone":
        inner = mg.Cylinder(2.0 * float(geom.halfLength), radiusTop=0.0,
                            radiusBottom=float(geom.radius))
        return mg.Mesh(TransformedGeometry(inner, Y_TO_Z), material)
    return None
