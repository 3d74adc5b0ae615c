"""Marks drawn over the robot: tip paths as lines, impact points as spheres, a floor grid."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError
from impactpb.viz.scene.framing import SceneFrame
from impactpb.viz.scene.nodes import COLORS, SceneNode
from impactpb.viz.scene.transforms import homogeneous

with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "MAX_LINE_POINTS",
    "decimate",
    "floor_node",
    "impact_marker_nodes",
    "line_node",
    "sphere_object",
]

MAX_LINE_POINTS = 6000
"""Largest number of vertices of one drawn path (longer paths are decimated)."""


def sphere_object(radius: float, color: int) -> Any:
    """An opaque sphere of ``radius`` [m] and colour 0xRRGGBB."""
    return mg.Mesh(mg.Sphere(float(radius)), mg.MeshPhongMaterial(color=color))


def decimate(x: FloatArray) -> FloatArray:
    """At most :data:`MAX_LINE_POINTS` evenly strided rows of ``x`` (N, 3), last row kept."""
    n = len(x)
    if n <= MAX_LINE_POINTS:
        return x
    stride = math.ceil(n / (MAX_LINE_POINTS - 1))
    return x[np.union1d(np.arange(0, n, stride), [n - 1])]


def line_node(path: str, points: npt.ArrayLike, color: int) -> SceneNode:
    """A polyline through ``points`` (P, 3) [m] in the robot's world frame."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError(f"line {path}: expected points of shape (P, 3), got {pts.shape}")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    geometry = mg.PointsGeometry(np.ascontiguousarray(pts.T, dtype=np.float32))
    return SceneNode(path, mg.Line(geometry, mg.LineBasicMaterial(color=color, linewidth=2.0)),
                     np.eye(4))


def impact_marker_nodes(prefix: str, points: npt.ArrayLike, radius: float,
                        color: int = COLORS["impact"], max_markers: int = 400) -> list[SceneNode]:
    """Small spheres at the impact points.

    Args:
        prefix: Path prefix; markers are ``{prefix}/{k}``.
        points: Impact tip positions (K, 3) [m]; rows with NaN are ignored.
        radius: Sphere radius [m].
        color: 0xRRGGBB.
        max_markers: At most this many markers (evenly subsampled, first and last kept).

    Returns:
        One node per marker.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) > max_markers:
        pts = pts[np.unique(np.linspace(0, len(pts) - 1, max_markers).round().astype(int))]
    material = mg.MeshPhongMaterial(color=color)
    return [
        SceneNode(f"{prefix}/{k}", mg.Mesh(mg.Sphere(radius), material), homogeneous(None, p))
        for k, p in enumerate(pts)
    ]


def floor_node(frame: SceneFrame, path: str = "floor") -> SceneNode:
    """A square floor grid under a standing robot, scaled to the scene.

    The grid is perpendicular to gravity at :attr:`SceneFrame.floor_height`, about
    2.5 × the scene radius wide, with a round spacing (5, 10, 20, 50 cm, ...).

    Args:
        frame: The scene framing.
        path: Node path.

    Returns:
        A line-segments node in the robot's world frame.
    """
    size = 2.5 * frame.radius
    raw = size / 10.0
    spacing = min((m * 10.0**e for e in range(-3, 3) for m in (1.0, 2.0, 5.0)
                   if m * 10.0**e >= raw), default=raw)
    half = math.ceil(size / 2.0 / spacing) * spacing
    ticks = np.arange(-half, half + spacing / 2.0, spacing)
    segments = []
    for a in ticks:
        segments += [(a, -half), (a, half), (-half, a), (half, a)]
    uv = np.array(segments)
    r_wv = frame.root[:3, :3].T  # viewer axes in the robot's world frame
    origin = frame.center + r_wv[:, 2] * frame.floor_height
    pts = origin + uv[:, :1] * r_wv[:, 0] + uv[:, 1:] * r_wv[:, 1]
    geometry = mg.PointsGeometry(np.ascontiguousarray(pts.T, dtype=np.float32))
    material = mg.LineBasicMaterial(color=0x9AA0A6, opacity=0.8, transparent=True)
    return SceneNode(path, mg.LineSegments(geometry, material), np.eye(4))
