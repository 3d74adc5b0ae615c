"""How the robot's world is shown in the viewer: gravity down, motion centred, a camera.

The scene root carries the transform ``viewer_T_world`` (:class:`SceneFrame`): a rotation
that makes the robot's gravity point down the viewer's ``-z`` (the paper arm moves in a
vertical x-y plane with gravity along ``-y``; without this it would lie flat on the meshcat
grid) and a translation that puts the centre of the motion at the viewer origin, where
meshcat's orbit camera looks. All node placements are therefore in the robot's world frame
[m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from impactpb.viz.scene.transforms import homogeneous, unit

FloatArray = npt.NDArray[np.float64]

__all__ = ["SceneFrame", "plane_of_motion", "scene_frame"]

_UP = np.array([0.0, 0.0, 1.0])
"""The viewer's vertical (gravity points along its negative)."""


@dataclass(frozen=True)
class SceneFrame:
    """How the robot's world frame is shown in the viewer.

    Attributes:
        root: ``viewer_T_world`` (4, 4): gravity to ``-z``, motion centre to the origin.
        center: Centre of the motion in the robot's world frame (3,) [m].
        radius: Radius of a sphere around the motion (robot and paths) [m].
        camera_position: Camera position in viewer coordinates (3,) [m]; it looks at the origin.
        floor_height: Height of the floor grid in viewer coordinates [m].
        show_floor: Whether a floor grid makes sense: the robot stands on it (its base is
            the lowest part of the scene), it does not hang above it.
        plane_normal: Normal of the plane of motion in the robot's world frame (3,).
    """

    root: FloatArray
    center: FloatArray
    radius: float
    camera_position: FloatArray
    floor_height: float
    show_floor: bool
    plane_normal: FloatArray


def plane_of_motion(points: npt.ArrayLike, fallback: npt.ArrayLike = (0.0, 0.0, 1.0)) -> FloatArray:
    """Unit normal of the best-fit plane of a point cloud (smallest principal axis).

    Args:
        points: (P, 3) [m]; non-finite rows are ignored.
        fallback: Normal returned when the points do not span a plane (fewer than 3, or
            collinear).

    Returns:
        (3,) unit normal.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < 3:
        return unit(fallback, "fallback")
    _, s, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    if s[1] <= 1e-9 * max(s[0], 1e-300):
        return unit(fallback, "fallback")
    return np.asarray(vt[2] / np.linalg.norm(vt[2]))


def scene_frame(gravity: npt.ArrayLike, points: npt.ArrayLike,
                plane_points: npt.ArrayLike | None = None, fov_deg: float = 75.0,
                azimuth_deg: float = 25.0, elevation_deg: float = 20.0) -> SceneFrame:
    """Viewer placement of the robot's world and a camera that frames the motion.

    Args:
        gravity: Gravity of the robot (3,) [m/s²]; shown pointing down (``-z``). Zero
            gravity keeps the robot's frame.
        points: Points that must be visible (robot geometry origins, tip trace) (P, 3) [m].
        plane_points: Points whose best-fit plane is the plane of motion (the tip trace);
            the camera looks along its normal, turned by ``azimuth_deg`` and raised by
            ``elevation_deg``. Defaults to ``points``.
        fov_deg: Vertical field of view of meshcat's camera [deg].
        azimuth_deg: Turn of the camera about the vertical from the plane normal [deg].
        elevation_deg: Elevation of the camera above the horizontal [deg].

    Returns:
        The :class:`SceneFrame`.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        pts = np.zeros((1, 3))
    r_vw = _gravity_down(gravity)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = (lo + hi) / 2.0
    radius = max(float(np.max(np.linalg.norm(pts - center, axis=1))), 0.05)
    normal = plane_of_motion(pts if plane_points is None else plane_points,
                             fallback=r_vw.T @ np.array([0.0, -1.0, 0.0]))
    direction = _camera_direction(r_vw @ normal, azimuth_deg, elevation_deg)
    distance = 1.3 * radius / math.tan(math.radians(fov_deg) / 2.0)
    heights = (pts - center) @ r_vw[2]
    base_height = float((np.zeros(3) - center) @ r_vw[2])
    return SceneFrame(
        root=homogeneous(r_vw, -r_vw @ center),
        center=center,
        radius=radius,
        camera_position=direction * distance,
        floor_height=float(heights.min() - 0.02 * radius),
        show_floor=bool(base_height <= heights.min() + 0.1 * radius),
        plane_normal=normal,
    )


def _gravity_down(gravity: npt.ArrayLike) -> FloatArray:
    """The rotation ``viewer_R_world`` (3, 3) taking ``-gravity`` to the viewer's +z.

    Zero gravity gives the identity.
    """
    g = np.asarray(gravity, dtype=float).reshape(3)
    if np.linalg.norm(g) > 1e-12:
        rot = pin.Quaternion.FromTwoVectors(-g / np.linalg.norm(g), _UP)
        return np.asarray(rot.toRotationMatrix())
    return np.eye(3)


def _camera_direction(normal_v: FloatArray, azimuth_deg: float, elevation_deg: float
                      ) -> FloatArray:
    """Unit direction from the origin to the camera, in viewer coordinates (3,).

    The camera looks along the horizontal part of the plane normal ``normal_v`` (viewer
    coordinates; from aside when the motion is in a horizontal plane), from the side where
    the viewer's x axis points to the right when there is a choice, turned by
    ``azimuth_deg`` about the vertical and raised by ``elevation_deg`` [deg].
    """
    horizontal = normal_v - np.array([0.0, 0.0, normal_v[2]])
    if np.linalg.norm(horizontal) < 0.3:  # motion in a horizontal plane: look from aside
        horizontal = np.array([0.0, -1.0, 0.0])
    horizontal /= np.linalg.norm(horizontal)
    if horizontal[1] > 0 or (abs(horizontal[1]) < 1e-9 and horizontal[0] < 0):
        horizontal = -horizontal  # look along +y (x to the right) when there is a choice
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    rz = np.array([[math.cos(az), -math.sin(az), 0.0], [math.sin(az), math.cos(az), 0.0],
                   [0.0, 0.0, 1.0]])
    return np.asarray(math.cos(el) * (rz @ horizontal) + math.sin(el) * _UP)
