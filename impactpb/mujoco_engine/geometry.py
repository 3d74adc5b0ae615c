"""The surface as MuJoCo geometry, shrunk by the tip sphere's radius.

The tip is a sphere of radius ``TIP_RADIUS`` at the tip frame. So that its contact starts
when the tip *point* reaches ``f = 0``, every surface is offset inward by that radius: a plane
moves back along its normal, a sphere's and a cylinder's radius and a box's half extents
shrink by it (exact for the plane, the sphere and the faces of a box and a cylinder; at a
box's edges and corners the offset surface would be rounded, the shrunk box is sharp, an
error of at most ``TIP_RADIUS (√3 − 1)``). A union becomes one geom per part. Intersections,
inverted surfaces and implicit functions have no MuJoCo primitive: a :class:`ConfigError`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.surfaces import Surface

__all__ = ["TIP_RADIUS", "numbers", "quaternion", "surface_geoms"]

#: Radius of the tip's collision sphere [m].
TIP_RADIUS = 1e-3
_SURFACE = 'contype="0" conaffinity="1"'


def numbers(a: Any) -> str:
    """An MJCF list of numbers, each to full double precision."""
    return " ".join(f"{float(x):.17g}" for x in np.asarray(a, dtype=float).ravel())


def _mjcf_quat(q: Any) -> str:
    """A Pinocchio quaternion as MJCF's ``w x y z``."""
    return numbers([q.w, q.x, q.y, q.z])


def quaternion(rotation: Any) -> str:
    """The MJCF quaternion (w x y z) of a rotation matrix."""
    return _mjcf_quat(pin.Quaternion(np.asarray(rotation, dtype=float)))


def _z_onto(direction: Any) -> str:
    """The quaternion (w x y z) turning the local z axis onto ``direction``."""
    d = np.asarray(direction, dtype=float)
    return _mjcf_quat(pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]),
                                                    d / np.linalg.norm(d)))


def _shrunk(value: float, what: str) -> float:
    out = value - TIP_RADIUS
    if not out > 0.0:
        raise ConfigError("surface", f"{what} {value:g} m is not larger than the MuJoCo tip "
                          f"sphere's radius {TIP_RADIUS:g} m")
    return out


def _geom(spec: dict[str, Any], index: int) -> str:
    kind = spec["type"]
    name = f'name="surface{index}"'
    if kind == "plane":
        n = np.asarray(spec["normal"], dtype=float)
        pos = np.asarray(spec["point"], dtype=float) - TIP_RADIUS * n / np.linalg.norm(n)
        return (f'<geom {name} type="plane" size="0 0 1" pos="{numbers(pos)}" '
                f'quat="{_z_onto(n)}" {_SURFACE}/>')
    if kind == "sphere":
        radius = _shrunk(spec["radius"], "the sphere's radius")
        return (f'<geom {name} type="sphere" size="{radius:.17g}" pos="{numbers(spec["center"])}" '
                f'{_SURFACE}/>')
    if kind == "box":
        half = [_shrunk(h, "a box half extent") for h in spec["half_extents"]]
        return (f'<geom {name} type="box" size="{numbers(half)}" '
                f'pos="{numbers(spec["center"])}" quat="{quaternion(spec["rotation"])}" '
                f'{_SURFACE}/>')
    if kind == "cylinder":
        size = [_shrunk(spec["radius"], "the cylinder's radius"),
                _shrunk(spec["half_length"], "the cylinder's half length")]
        return (f'<geom {name} type="cylinder" size="{numbers(size)}" '
                f'pos="{numbers(spec["center"])}" quat="{_z_onto(spec["axis"])}" {_SURFACE}/>')
    raise ConfigError("surface", f"a '{kind}' surface has no MuJoCo geometry (plane, sphere, "
                      "box, cylinder and unions of them do)")


def surface_geoms(surface: Surface) -> list[str]:
    """The ``<geom>`` elements of ``surface`` (one per part of a union)."""
    spec = surface.describe()
    parts = spec["parts"] if spec["type"] == "union" else [spec]
    if any(p["type"] == "union" for p in parts):
        parts = [leaf for p in parts for leaf in (p["parts"] if p["type"] == "union" else [p])]
    return [_geom(p, i) for i, p in enumerate(parts)]
