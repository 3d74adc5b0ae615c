"""Meshcat scene content: robot visuals, surfaces, paths, impact markers, framing, motion.

This package only *builds* meshcat objects and placements; it never talks to a meshcat
server (:mod:`impactpb.viz.meshcat` does). Everything here is a pure function of the robot's
Pinocchio models, the surface description and the arrays of a run, so it is cheap to test.

Every node (:class:`SceneNode`) lives under one scene root (``"impactpb"``) whose transform
makes gravity point down the viewer (:class:`SceneFrame`); placements are in the robot's
world frame [m].

Modules (one concept each): :mod:`~.nodes` (the scene node, colours), :mod:`~.transforms`
(homogeneous matrices, frames), :mod:`~.shapes` (materials, primitive shapes),
:mod:`~.mesh_files` (embedded STL/OBJ/DAE meshes), :mod:`~.robot_visuals` (a robot's nodes
and placements), :mod:`~.surface_geometry` (surfaces), :mod:`~.markers` (paths, impact
markers, floor), :mod:`~.framing` (viewer placement and camera), :mod:`~.motion` (motion
arrays, animation frames and tracks), :mod:`~.run_points` (tips and impact points of a run)
and :mod:`~.run_scene` (:func:`build_scene`, the whole scene of a run).
"""

from impactpb.viz.scene.framing import SceneFrame, plane_of_motion, scene_frame
from impactpb.viz.scene.markers import floor_node, impact_marker_nodes, line_node, sphere_object
from impactpb.viz.scene.motion import (
    fill_gaps,
    finite_rows,
    poses_to_tracks,
    sample_motion,
    stack_points,
    validate_motion,
)
from impactpb.viz.scene.nodes import COLORS, SceneNode
from impactpb.viz.scene.robot_visuals import geometry_placements, robot_geometry_nodes
from impactpb.viz.scene.run_scene import Scene, build_pose_scene, build_scene
from impactpb.viz.scene.shapes import capsule_mesh
from impactpb.viz.scene.surface_geometry import surface_nodes

__all__ = [
    "COLORS",
    "Scene",
    "SceneFrame",
    "SceneNode",
    "build_pose_scene",
    "build_scene",
    "capsule_mesh",
    "fill_gaps",
    "finite_rows",
    "floor_node",
    "geometry_placements",
    "impact_marker_nodes",
    "line_node",
    "plane_of_motion",
    "poses_to_tracks",
    "robot_geometry_nodes",
    "sample_motion",
    "scene_frame",
    "sphere_object",
    "stack_points",
    "surface_nodes",
    "validate_motion",
]
