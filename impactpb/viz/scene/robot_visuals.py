"""A robot in the scene: its visual geometries as nodes, and their placements along a motion.

A robot is drawn from its Pinocchio visual model (the paper arm's cylinders, the UR5's
Collada meshes); a robot without drawable visuals is drawn as a skeleton, a sphere at every
joint and at the tip.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from impactpb.viz.scene.mesh_files import mesh_object
from impactpb.viz.scene.nodes import SceneNode
from impactpb.viz.scene.shapes import primitive_object

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "geometry_placements",
    "robot_extent_points",
    "robot_geometry_nodes",
    "skeleton_placements",
]


def robot_geometry_nodes(visual_model: Any, prefix: str) -> tuple[list[SceneNode], list[int]]:
    """Meshcat objects for the visual geometries of a robot.

    Args:
        visual_model: The robot's :class:`pinocchio.GeometryModel` (visuals), or None.
        prefix: Path prefix of the nodes, e.g. ``"robot/0"``.

    Returns:
        ``(nodes, geometry_ids)``: one node per drawable geometry (identity transform; the
        placement ``oMg`` comes from :func:`geometry_placements`), and the index of each
        node's GeometryObject in ``visual_model``. Unsupported geometries are skipped with a
        warning.
    """
    nodes: list[SceneNode] = []
    ids: list[int] = []
    if visual_model is None:
        return nodes, ids
    seen: set[str] = set()
    for gid, geom_obj in enumerate(visual_model.geometryObjects):
        obj = mesh_object(geom_obj)
        if obj is None:
            obj = primitive_object(geom_obj)
        if obj is None:
            warnings.warn(
                f"visual geometry {geom_obj.name!r} ({type(geom_obj.geometry).__name__}) "
                "cannot be drawn in meshcat; skipped",
                UserWarning,
                stacklevel=2,
            )
            continue
        name = _node_name(geom_obj.name)
        while name in seen:
            name += "_"
        seen.add(name)
        nodes.append(SceneNode(f"{prefix}/{name}", obj, np.eye(4)))
        ids.append(gid)
    return nodes, ids


def _node_name(name: str) -> str:
    """A geometry name usable as one meshcat path element."""
    return name.replace("/", "_") or "geometry"


def geometry_placements(model: Any, visual_model: Any, q: npt.ArrayLike) -> FloatArray:
    """World placements ``oMg`` of every visual geometry along a motion.

    Args:
        model: The :class:`pinocchio.Model`.
        visual_model: The :class:`pinocchio.GeometryModel` of the visuals.
        q: Joint positions (F, nq) [rad] (or (nq,)).

    Returns:
        (F, G, 4, 4) homogeneous placements [m] from ``pin.updateGeometryPlacements``.
    """
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    data = model.createData()
    gdata = pin.GeometryData(visual_model)
    n_geom = len(visual_model.geometryObjects)
    out = np.empty((qs.shape[0], n_geom, 4, 4))
    for k, qk in enumerate(qs):
        pin.forwardKinematics(model, data, qk)
        pin.updateGeometryPlacements(model, data, visual_model, gdata)
        for g in range(n_geom):
            out[k, g] = gdata.oMg[g].homogeneous
    return out


def skeleton_placements(robot: Any, q: FloatArray) -> FloatArray:
    """Placements of every joint and of the tip along a motion (F, n_joints, 4, 4) [m].

    Args:
        robot: The robot (``model``; ``tip_frame_id`` when it has a tip frame).
        q: Joint positions (F, nq) [rad].
    """
    model = robot.model
    data = model.createData()
    tip_id = getattr(robot, "tip_frame_id", None)
    out = []
    for qk in q:
        pin.forwardKinematics(model, data, qk)
        frames = [data.oMi[j].homogeneous for j in range(1, model.njoints)]
        if tip_id is not None:
            frames.append(pin.updateFramePlacement(model, data, int(tip_id)).homogeneous)
        out.append(frames)
    return np.asarray(out, dtype=float)


def robot_extent_points(robot: Any) -> FloatArray:
    """Points around the robot's base within its reach (for framing without a motion) (6, 3).

    The reach is the sum of the joint offsets and the longest frame offset [m] (at least
    0.1 m), along ±x, ±y, ±z of the world from the first joint at the neutral configuration.
    """
    model = robot.model
    reach = sum(float(np.linalg.norm(p.translation)) for p in list(model.jointPlacements)[1:])
    reach += max((float(np.linalg.norm(f.placement.translation)) for f in model.frames),
                 default=0.0)
    reach = max(reach, 0.1)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    base = np.asarray(data.oMi[1].translation if model.njoints > 1 else np.zeros(3))
    return np.asarray(base + reach * np.vstack([np.eye(3), -np.eye(3)]))
