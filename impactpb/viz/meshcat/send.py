"""Sending a :class:`~impactpb.viz.scene.Scene` to a meshcat viewer: objects and animation.

The scene goes below the root node :data:`ROOT`; the viewer's background, camera, grid and
axes triad are set to fit it (the triad at the robot's base is the robot's world frame:
x red, y green, z blue). The motion is a looping :class:`meshcat.animation.Animation`
with one clip per moving node (play/pause/scrub and the playback speed ``timeScale`` are in
the "Animations" panel of the page's controls).
"""

from __future__ import annotations

import math
from typing import Any

from impactpb.viz.meshcat.server import import_meshcat
from impactpb.viz.scene.markers import floor_node
from impactpb.viz.scene.motion import poses_to_tracks
from impactpb.viz.scene.run_scene import Scene

__all__ = ["ROOT", "animation", "send_animation", "send_static"]

ROOT = "impactpb"
"""Name of the scene root node below meshcat's ``/meshcat``."""


def send_static(vis: Any, scene: Scene) -> None:
    """Send background, camera, grid, axes, root transform and every node of ``scene``."""
    _send_view(vis, scene)
    root = vis[ROOT]
    frame = scene.frame
    root.set_transform(frame.root)
    nodes = scene.nodes + ([floor_node(frame)] if frame.show_floor else [])
    for node in nodes:
        target = root[node.path]
        target.set_object(node.obj)
        target.set_transform(node.transform)


def _send_view(vis: Any, scene: Scene) -> None:
    """Background gradient, no 20 m grid, the axes triad to scale, the camera position."""
    frame = scene.frame
    vis["/Background"].set_property("top_color", [0.98, 0.98, 0.98])
    vis["/Background"].set_property("bottom_color", [0.78, 0.80, 0.84])
    vis["/Grid"].set_property("visible", False)  # 20 m wide: replaced by a floor to scale
    axes = frame.root.copy()
    axes[:3, :3] *= 0.25 * frame.radius / 0.5  # meshcat's triad is 0.5 m long
    vis["/Axes"].set_transform(axes)
    cam = frame.camera_position  # viewer (x, y, z) → the rotated camera frame (x, z, -y)
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(cam[0]), float(cam[2]), float(-cam[1])]
    )


def animation(vis: Any, scene: Scene) -> Any:
    """The meshcat Animation of the moving nodes (one clip per node)."""
    meshcat = import_meshcat()
    from meshcat.animation import AnimationClip, AnimationTrack

    anim = meshcat.animation.Animation(default_framerate=scene.fps)
    frames = list(range(scene.n_frames))
    for path, placements in scene.animated.items():
        positions, quats = poses_to_tracks(placements)
        clip = AnimationClip(fps=scene.fps)
        clip.tracks["position"] = AnimationTrack("position", "vector3", list(frames), positions)
        clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", list(frames),
                                                   quats)
        anim.clips[vis[ROOT][path].path] = clip
    return anim


def send_animation(vis: Any, scene: Scene, play: bool = True) -> None:
    """Load the looping animation of ``scene`` (if anything moves); start it if ``play``."""
    if scene.animated:
        vis.set_animation(animation(vis, scene), play=play, repetitions=math.inf)
