"""The scene of a run: robots, surface, tip paths and impacts, with the robots' animation.

:func:`build_scene` assembles everything a meshcat view of a run consists of, without a
meshcat server (:mod:`impactpb.viz.meshcat` sends it to one): the robot(s) animated at the
frame times, the surface (semi-transparent) around the impacts, the desired tip path
(green) and the actual tip trace (red) as lines, the impact points as small violet spheres,
and the framing with gravity pointing down.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError
from impactpb.viz.scene.framing import SceneFrame, scene_frame
from impactpb.viz.scene.markers import decimate, impact_marker_nodes, line_node, sphere_object
from impactpb.viz.scene.motion import fill_gaps, sample_motion, stack_points, validate_motion
from impactpb.viz.scene.nodes import COLORS, SceneNode
from impactpb.viz.scene.robot_visuals import (
    geometry_placements,
    robot_extent_points,
    robot_geometry_nodes,
    skeleton_placements,
)
from impactpb.viz.scene.run_points import (
    configurations_at,
    impact_points,
    region_center,
    region_size,
    robot_gravity,
    tip_positions,
)
from impactpb.viz.scene.surface_geometry import surface_nodes

FloatArray = npt.NDArray[np.float64]
RobotParts = tuple[list[SceneNode], dict[str, FloatArray], FloatArray]
"""Nodes of one robot, placements of its moving nodes (F, 4, 4), its points to frame."""

__all__ = ["Scene", "build_pose_scene", "build_scene"]


@dataclass
class Scene:
    """Everything a meshcat view of a run consists of, before it is sent to a viewer.

    Attributes:
        nodes: Static objects with their placement in the robot's world frame.
        animated: Path of each moving node → its placements at the frames (F, 4, 4) [m].
        frame: Viewer placement of the robot's world and the camera.
        fps: Frames per second of simulated time [1/s].
        t_frames: Simulated time of each frame (F,) [s].
    """

    nodes: list[SceneNode]
    animated: dict[str, FloatArray]
    frame: SceneFrame
    fps: float
    t_frames: FloatArray = field(default_factory=lambda: np.zeros(1))

    @property
    def n_frames(self) -> int:
        """Number of animation frames."""
        return int(self.t_frames.size)

    @property
    def duration(self) -> float:
        """Length of the animation [s] (simulated time)."""
        return float(self.t_frames[-1] - self.t_frames[0]) if self.t_frames.size else 0.0

    def paths(self, prefix: str = "") -> list[str]:
        """Node paths (below the scene root) starting with ``prefix``."""
        return [n.path for n in self.nodes if n.path.startswith(prefix)]


@dataclass(frozen=True)
class _Motion:
    """The checked motion of a run.

    Attributes:
        t: Sample times (N,) [s].
        q: Joint positions (B, N, n) [rad], NaN rows after a robot's failure.
        q_d: Desired joint positions (B, N, n) [rad], or None (none given, or all NaN as
            in a passive run).
    """

    t: FloatArray
    q: FloatArray
    q_d: FloatArray | None


def build_scene(
    robot: Any,
    surface: Any,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impacts: npt.ArrayLike | None = None,
    fps: float = 30.0,
    impact_t: npt.ArrayLike | None = None,
) -> Scene:
    """Build the meshcat content of a run (no server involved).

    Args:
        robot: An :class:`impactpb.robot.Robot` (``model``, ``visual_model``,
            ``tip_position``, ``gravity``).
        surface: The surface (``describe()``), or None to draw none.
        t: Sample times (N,) [s].
        q: Joint positions (N, n) [rad], or a batch (B, N, n): every robot is drawn. NaN
            rows (a robot after its failure) hold the last finite configuration.
        q_d: Desired joint positions, same shape as ``q`` [rad]; their tip path is drawn
            (all-NaN, as in a passive run: no desired path).
        impacts: Joint positions at the impacts (K, n) or (B, K, n) [rad]
            (``Trajectory.impact_q``; NaN rows, the padding of a batch, are ignored).
        fps: Animation frames per second of simulated time [1/s], in [1, 240].
        impact_t: Impact times (K,) or (B, K) [s] (``Trajectory.impact_t``, NaN ignored),
            used when ``impacts`` is None: the impact configurations are interpolated in
            ``q``.

    Returns:
        The :class:`Scene`.

    Raises:
        InputError: On arrays of the wrong shape, non-finite values, or a bad ``fps``.
    """
    motion = _check_motion(robot, t, q, q_d, fps)
    batch, _, n = motion.q.shape
    if impacts is None and impact_t is not None:
        impacts = configurations_at(motion.t, motion.q, impact_t)
    impact_pts = impact_points(robot, impacts, n, batch)
    # rows of a robot after its failure are NaN: it stays where it failed
    shown_q = np.stack([fill_gaps(qb) for qb in motion.q])
    t_frames, q_frames = sample_motion(motion.t, shown_q, fps)
    q_frames = q_frames.reshape(batch, t_frames.size, n)
    nodes: list[SceneNode] = []
    animated: dict[str, FloatArray] = {}
    framing: list[FloatArray] = []
    for b in range(batch):
        robot_nodes, robot_animated, points = _robot_parts(robot, b, q_frames[b])
        nodes += robot_nodes
        animated.update(robot_animated)
        framing.append(points)
    tips = tip_positions(robot, motion.q)  # (B, N, 3)
    tips_d = None if motion.q_d is None else tip_positions(robot, motion.q_d)
    frame, parts = _frame_with_surface(robot, surface, framing, tips, tips_d, impact_pts)
    nodes += parts + _path_nodes(tips, tips_d, impact_pts, frame)
    return Scene(nodes=nodes, animated=animated, frame=frame, fps=float(fps), t_frames=t_frames)


def _check_motion(robot: Any, t: npt.ArrayLike, q: npt.ArrayLike, q_d: npt.ArrayLike | None,
                  fps: float) -> _Motion:
    """Check the motion arrays and the frame rate of :func:`build_scene`.

    Raises:
        InputError: On arrays of the wrong shape, non-finite values, or a bad ``fps``.
    """
    n = int(robot.model.nq)
    ts, qs = validate_motion(t, q, n, "q", allow_nan=True)
    if not (isinstance(fps, (int, float)) and 1.0 <= fps <= 240.0):
        raise InputError(f"fps: expected a frame rate in [1, 240] frames/s, got {fps!r}")
    qds = None if q_d is None else validate_motion(ts, q_d, n, "q_d", allow_nan=True)[1]
    if qds is not None and qds.shape != qs.shape:
        raise InputError(f"q_d: expected the shape of q {qs.shape}, got {qds.shape}")
    if qds is not None and not np.any(np.isfinite(qds)):
        qds = None  # a passive run has no desired motion
    batch_q = qs.reshape(-1, ts.size, n)
    return _Motion(t=ts, q=batch_q, q_d=None if qds is None else qds.reshape(batch_q.shape))


def _robot_parts(robot: Any, b: int, q_frames: FloatArray) -> RobotParts:
    """Nodes of robot ``b`` placed at the first frame, and its moving nodes' placements.

    The robot is drawn from its visual geometry; without any (meshes not found) its joints
    and tip are drawn as spheres. Nothing moves in a one-frame scene.

    Args:
        robot: The robot.
        b: Index of the robot in the batch (its nodes are ``robot/{b}/...``).
        q_frames: Its joint positions at the frames (F, n) [rad].
    """
    animate = q_frames.shape[0] > 1
    visual_model: Any = getattr(robot, "visual_model", None)
    nodes: list[SceneNode] = []
    animated: dict[str, FloatArray] = {}
    geo_nodes, geo_ids = robot_geometry_nodes(visual_model, f"robot/{b}")
    if geo_nodes:
        placements = geometry_placements(robot.model, visual_model, q_frames)
        for node, gid in zip(geo_nodes, geo_ids, strict=True):
            moving = visual_model.geometryObjects[gid].parentJoint != 0
            nodes.append(SceneNode(node.path, node.obj, placements[0, gid]))
            if moving and animate:
                animated[node.path] = placements[:, gid]
        return nodes, animated, placements[:, :, :3, 3].reshape(-1, 3)
    skeleton = skeleton_placements(robot, q_frames)
    for k in range(skeleton.shape[1]):
        path = f"robot/{b}/skeleton_{k}"
        nodes.append(SceneNode(path, sphere_object(0.02, 0x555A60), skeleton[0, k]))
        if animate:
            animated[path] = skeleton[:, k]
    return nodes, animated, skeleton[:, :, :3, 3].reshape(-1, 3)


def _frame_with_surface(robot: Any, surface: Any, framing: list[FloatArray], tips: FloatArray,
                        tips_d: FloatArray | None, impact_pts: list[FloatArray]
                        ) -> tuple[SceneFrame, list[SceneNode]]:
    """The framing of the robots, paths and impacts, and the surface drawn around them.

    The surface is drawn over the region of the impacts (of the tip trace without any),
    and the frame is widened to the surface as far as it lies near the motion (a wall,
    not a huge shell).

    Args:
        robot: The robot (gravity).
        surface: The surface, or None.
        framing: Points of the robots to frame (P_i, 3) [m].
        tips: Actual tip positions (B, N, 3) [m].
        tips_d: Desired tip positions (B, N, 3) [m], or None.
        impact_pts: Impact tip positions of each robot (K_b, 3) [m].
    """
    tip_pts = tips.reshape(-1, 3)
    all_impacts = stack_points(impact_pts)
    framing = [*framing, tip_pts, all_impacts]
    if tips_d is not None:
        framing.append(tips_d.reshape(-1, 3))
    gravity = robot_gravity(robot)
    motion = stack_points(framing)
    frame = scene_frame(gravity, motion, plane_points=tip_pts)
    if surface is None:
        return frame, []
    region = all_impacts if len(all_impacts) else tip_pts
    parts = surface_nodes(surface, region_center(region, frame.center),
                          region_size(tip_pts, frame.radius), up=-gravity, prefix="surface")
    near = stack_points([p.extent for p in parts])
    near = near[np.linalg.norm(near - frame.center, axis=1) <= 1.6 * frame.radius]
    return scene_frame(gravity, stack_points([motion, near]), plane_points=tip_pts), parts


def _path_nodes(tips: FloatArray, tips_d: FloatArray | None, impact_pts: list[FloatArray],
                frame: SceneFrame) -> list[SceneNode]:
    """Per robot: the desired tip path, the actual tip trace, and the impact markers."""
    nodes: list[SceneNode] = []
    for b in range(len(tips)):
        if tips_d is not None:
            nodes.append(line_node(f"paths/desired/{b}", decimate(tips_d[b]), COLORS["desired"]))
        nodes.append(line_node(f"paths/actual/{b}", decimate(tips[b]), COLORS["actual"]))
        nodes += impact_marker_nodes(f"impacts/{b}", impact_pts[b],
                                     radius=max(0.006, 0.012 * frame.radius))
    return nodes


def build_pose_scene(robot: Any, surface: Any, q: npt.ArrayLike) -> Scene:
    """The scene of robot(s) standing at ``q`` (n,) or (B, n) [rad], framed on their reach.

    Used by :class:`~impactpb.viz.meshcat.LiveViewer` before any run is known: the camera
    frames a sphere of the robot's reach around its base, and a plane is drawn over that
    sphere.
    """
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    scene = build_scene(robot, None, np.zeros(1), qs[:, None, :], fps=30.0)
    extent = stack_points(
        [robot_extent_points(robot), *(n.transform[None, :3, 3] for n in scene.nodes)]
    )
    g = robot_gravity(robot)
    scene.frame = scene_frame(g, extent)
    if surface is not None:
        scene.nodes += surface_nodes(surface, scene.frame.center, 2.0 * scene.frame.radius,
                                     up=-g, prefix="surface")
    return scene
