"""Meshcat 3D views of a run: a self-contained ``scene.html`` and a live viewer.

Two entry points:

- :func:`write_scene_html` bakes a whole run into one HTML file that opens offline in any
  browser: the robot (its Pinocchio visual geometry: the paper arm's cylinders, the UR5's
  Collada meshes), the surface (semi-transparent), the desired tip path (green) and the
  actual tip trace (red) as lines, the impact points as small violet spheres, and the motion
  as a looping :class:`meshcat.animation.Animation` with frames at ``fps`` frames per
  second of simulated time (play/pause/scrub and the playback speed ``timeScale`` are in
  the "Animations" panel of the page's controls).
- :class:`LiveViewer` opens a meshcat server the user visits at :attr:`LiveViewer.url`, and
  shows configurations (:meth:`LiveViewer.display`, e.g. while a simulation runs) or replays
  a run in real time (:meth:`LiveViewer.replay`).

Meshcat 0.3.2 builds static HTML only through its server: ``Visualizer.static_html()`` asks
the zmq server for the scene tree and inlines ``main.min.js`` (three.js) and every command
as a base64 ``data:`` URL, so the page makes no network request. A local server process is
therefore started for :func:`write_scene_html` too (``meshcat.Visualizer()``, ~0.3 s, bound to
127.0.0.1) and always shut down afterwards, also on errors; no process is left behind.
Pinocchio's ``MeshcatVisualizer`` has no animation of its own: the frames are written here
from ``pin.updateGeometryPlacements`` (``GeometryData.oMg``) at the frame times, with the
joint positions linearly interpolated between samples (``q`` is continuous across impacts;
only ``q̇`` jumps).

The robot is shown with gravity pointing down the screen (see :mod:`impactpb.viz.scene`);
the axes triad at the robot's base is the robot's world frame (x red, y green, z blue).
"""

from __future__ import annotations

import contextlib
import io
import math
import threading
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import ImpactPBError, InputError
from impactpb.viz import scene as sc

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "LiveViewer",
    "Scene",
    "build_pose_scene",
    "build_scene",
    "scene_html",
    "write_scene_html",
]

ROOT = "impactpb"
"""Name of the scene root node below meshcat's ``/meshcat``."""

MAX_LINE_POINTS = 6000
"""Largest number of vertices of one drawn path (longer paths are decimated)."""


def _import_meshcat() -> Any:
    try:
        with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.animation  # noqa: F401
            import meshcat.servers.zmqserver  # noqa: F401
    except ImportError as err:  # pragma: no cover - meshcat is a hard dependency
        raise ImportError(
            "impactpb.viz.meshcat needs meshcat: pip install 'meshcat==0.3.2'"
        ) from err
    return meshcat


# ----------------------------------------------------------------------------- scene content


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

    nodes: list[sc.SceneNode]
    animated: dict[str, FloatArray]
    frame: sc.SceneFrame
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


def _robot_gravity(robot: Any) -> FloatArray:
    g = getattr(robot, "gravity", None)
    if g is None:
        g = robot.model.gravity.linear
    return np.asarray(g, dtype=float).reshape(3)


def _tip_positions(robot: Any, q: FloatArray) -> FloatArray:
    """Tip positions of (..., n) joint positions, (..., 3) [m]."""
    flat = q.reshape(-1, q.shape[-1])
    x = np.asarray(robot.tip_position(flat), dtype=float).reshape(-1, 3)
    return x.reshape(q.shape[:-1] + (3,))


def _decimate(x: FloatArray) -> FloatArray:
    """At most ``MAX_LINE_POINTS`` evenly strided rows of ``x`` (N, 3), last row kept."""
    n = len(x)
    if n <= MAX_LINE_POINTS:
        return x
    stride = math.ceil(n / (MAX_LINE_POINTS - 1))
    return x[np.union1d(np.arange(0, n, stride), [n - 1])]


def _impact_points(robot: Any, impacts: npt.ArrayLike | None, n: int, batch: int
                   ) -> list[FloatArray]:
    """Tip positions of the impact configurations, one (K_b, 3) array per robot."""
    if impacts is None:
        return [np.zeros((0, 3)) for _ in range(batch)]
    imp = np.asarray(impacts, dtype=float)
    if imp.size == 0:
        return [np.zeros((0, 3)) for _ in range(batch)]
    if imp.shape[-1] != n or imp.ndim not in (2, 3) or (imp.ndim == 3 and imp.shape[0] != batch):
        raise InputError(
            f"impacts: expected impact configurations (K, {n}) or ({batch}, K, {n}) "
            f"(Trajectory.impact_q, NaN rows ignored), got {imp.shape}"
        )
    per_robot = [imp] if imp.ndim == 2 else list(imp)
    out = []
    for qi in per_robot:
        qi = sc.finite_rows(qi)
        out.append(_tip_positions(robot, qi) if len(qi) else np.zeros((0, 3)))
    return out


def _robot_extent_points(robot: Any) -> FloatArray:
    """Points around the robot's base within its reach (for framing without a motion)."""
    import pinocchio as pin

    model = robot.model
    reach = sum(float(np.linalg.norm(p.translation)) for p in list(model.jointPlacements)[1:])
    reach += max((float(np.linalg.norm(f.placement.translation)) for f in model.frames),
                 default=0.0)
    reach = max(reach, 0.1)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    base = np.asarray(data.oMi[1].translation if model.njoints > 1 else np.zeros(3))
    return np.asarray(base + reach * np.vstack([np.eye(3), -np.eye(3)]))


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
    model = robot.model
    n = int(model.nq)
    ts, qs = sc.validate_motion(t, q, n, "q", allow_nan=True)
    if not (isinstance(fps, (int, float)) and 1.0 <= fps <= 240.0):
        raise InputError(f"fps: expected a frame rate in [1, 240] frames/s, got {fps!r}")
    qds = None if q_d is None else sc.validate_motion(ts, q_d, n, "q_d", allow_nan=True)[1]
    if qds is not None and qds.shape != qs.shape:
        raise InputError(f"q_d: expected the shape of q {qs.shape}, got {qds.shape}")
    if qds is not None and not np.any(np.isfinite(qds)):
        qds = None  # a passive run has no desired motion
    batch_q = qs.reshape(-1, ts.size, n)
    batch = batch_q.shape[0]
    if impacts is None and impact_t is not None:
        impacts = _configurations_at(ts, batch_q, impact_t)
    impact_pts = _impact_points(robot, impacts, n, batch)
    # rows of a robot after its failure are NaN: it stays where it failed
    shown_q = np.stack([sc.fill_gaps(qb) for qb in batch_q])
    t_frames, q_frames = sc.sample_motion(ts, shown_q, fps)
    q_frames = q_frames.reshape(batch, t_frames.size, n)

    nodes: list[sc.SceneNode] = []
    animated: dict[str, FloatArray] = {}
    visual_model: Any = getattr(robot, "visual_model", None)
    framing: list[FloatArray] = []
    for b in range(batch):
        geo_nodes, geo_ids = sc.robot_geometry_nodes(visual_model, f"robot/{b}")
        if geo_nodes:
            placements = sc.geometry_placements(model, visual_model, q_frames[b])
            framing.append(placements[:, :, :3, 3].reshape(-1, 3))
            for node, gid in zip(geo_nodes, geo_ids, strict=True):
                moving = visual_model.geometryObjects[gid].parentJoint != 0
                nodes.append(sc.SceneNode(node.path, node.obj, placements[0, gid]))
                if moving and t_frames.size > 1:
                    animated[node.path] = placements[:, gid]

        else:  # no visual geometry (meshes not found): joints and tip as spheres
            skeleton = _skeleton_placements(robot, q_frames[b])
            framing.append(skeleton[:, :, :3, 3].reshape(-1, 3))
            for k in range(skeleton.shape[1]):
                path = f"robot/{b}/skeleton_{k}"
                nodes.append(sc.SceneNode(path, sc.sphere_object(0.02, 0x555A60), skeleton[0, k]))
                if t_frames.size > 1:
                    animated[path] = skeleton[:, k]

    tips = _tip_positions(robot, batch_q)  # (B, N, 3)
    tips_d = None if qds is None else _tip_positions(robot, qds.reshape(batch, ts.size, n))
    all_impacts = sc.stack_points(impact_pts)
    framing += [tips.reshape(-1, 3), all_impacts]
    if tips_d is not None:
        framing.append(tips_d.reshape(-1, 3))
    gravity = _robot_gravity(robot)
    motion = sc.stack_points(framing)
    frame = sc.scene_frame(gravity, motion, plane_points=tips.reshape(-1, 3))
    if surface is not None:
        region = all_impacts if len(all_impacts) else tips.reshape(-1, 3)
        parts = sc.surface_nodes(surface, _region_center(region, frame.center),
                                 _region_size(tips.reshape(-1, 3), frame.radius),
                                 up=-gravity, prefix="surface")
        nodes += parts
        # frame the surface too, as far as it lies near the motion (a wall, not a huge shell)
        near = sc.stack_points([p.extent for p in parts])
        near = near[np.linalg.norm(near - frame.center, axis=1) <= 1.6 * frame.radius]
        frame = sc.scene_frame(gravity, sc.stack_points([motion, near]),
                               plane_points=tips.reshape(-1, 3))
    for b in range(batch):
        if tips_d is not None:
            nodes.append(sc.line_node(f"paths/desired/{b}", _decimate(tips_d[b]),
                                      sc.COLORS["desired"]))
        nodes.append(sc.line_node(f"paths/actual/{b}", _decimate(tips[b]), sc.COLORS["actual"]))
        nodes += sc.impact_marker_nodes(f"impacts/{b}", impact_pts[b],
                                        radius=max(0.006, 0.012 * frame.radius))
    return Scene(nodes=nodes, animated=animated, frame=frame, fps=float(fps), t_frames=t_frames)


def _configurations_at(t: FloatArray, q: FloatArray, times: npt.ArrayLike) -> FloatArray:
    """Joint positions (B, N, n) interpolated at ``times`` (K,) or (B, K) [s], NaN kept."""
    batch, _, n = q.shape
    tk = np.asarray(times, dtype=float)
    if tk.ndim == 1:
        tk = np.broadcast_to(tk, (batch, tk.size))
    if tk.ndim != 2 or tk.shape[0] != batch:
        raise InputError(f"impact_t: expected (K,) or ({batch}, K) impact times [s], got "
                         f"{np.asarray(times).shape}")
    out = np.full(tk.shape + (n,), np.nan)
    for b in range(batch):
        ok = np.isfinite(tk[b])
        for j in range(n):
            out[b, ok, j] = np.interp(tk[b, ok], t, q[b, :, j])
    return out


def _skeleton_placements(robot: Any, q: FloatArray) -> FloatArray:
    """Placements of every joint and of the tip along a motion (F, n_joints, 4, 4)."""
    import pinocchio as pin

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


def _region_center(points: FloatArray, default: FloatArray) -> FloatArray:
    pts = sc.finite_rows(points)
    return np.asarray(pts.mean(axis=0)) if len(pts) else default


def _region_size(points: FloatArray, radius: float) -> float:
    pts = sc.finite_rows(points)
    if len(pts) < 2:
        return 2.0 * radius
    extent = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    return max(1.3 * extent, 0.5 * radius, 0.1)


# ----------------------------------------------------------------------------- sending


def _send_static(vis: Any, scene: Scene) -> None:
    """Send background, camera, grid, axes, root transform and every node of ``scene``."""
    root = vis[ROOT]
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
    root.set_transform(frame.root)
    nodes = scene.nodes + ([sc.floor_node(frame)] if frame.show_floor else [])
    for node in nodes:
        target = root[node.path]
        target.set_object(node.obj)
        target.set_transform(node.transform)


def _animation(vis: Any, scene: Scene) -> Any:
    """The meshcat Animation of the moving nodes (one clip per node)."""
    meshcat = _import_meshcat()
    from meshcat.animation import AnimationClip, AnimationTrack

    anim = meshcat.animation.Animation(default_framerate=scene.fps)
    frames = list(range(scene.n_frames))
    for path, placements in scene.animated.items():
        positions, quats = sc.poses_to_tracks(placements)
        clip = AnimationClip(fps=scene.fps)
        clip.tracks["position"] = AnimationTrack("position", "vector3", list(frames), positions)
        clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", list(frames),
                                                   quats)
        anim.clips[vis[ROOT][path].path] = clip
    return anim


def _send_animation(vis: Any, scene: Scene, play: bool = True) -> None:
    if scene.animated:
        vis.set_animation(_animation(vis, scene), play=play, repetitions=math.inf)


@contextlib.contextmanager
def _meshcat_server(timeout: float = 60.0) -> Iterator[Any]:
    """A ``meshcat.Visualizer`` on a fresh local server, shut down on exit."""
    vis = _start_visualizer(timeout)
    try:
        yield vis
    finally:
        _shutdown(vis)


def _start_visualizer(timeout: float) -> Any:
    meshcat = _import_meshcat()
    import zmq

    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
        try:
            vis = meshcat.Visualizer()
        except Exception as err:
            raise ImpactPBError(f"could not start the meshcat server: {err}") from err
    proc = getattr(vis.window, "server_proc", None)
    if proc is not None:  # nobody reads the server's pipes: drain them so it never blocks
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                threading.Thread(target=_drain, args=(stream,), daemon=True).start()
    vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    return vis


def _drain(stream: Any) -> None:
    with contextlib.suppress(Exception):
        for _ in iter(stream.readline, b""):
            pass


def _shutdown(vis: Any) -> None:
    """Close the zmq socket and stop the server process started for ``vis``."""
    import subprocess

    window = vis.window
    sock = getattr(window, "zmq_socket", None)
    if sock is not None:
        sock.close(linger=0)
    proc = getattr(window, "server_proc", None)
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5.0)


def _call(fn: Any, *args: Any, **kwargs: Any) -> Any:
    """Run a meshcat call, turning a server that stopped answering into an ImpactPBError."""
    import zmq

    try:
        return fn(*args, **kwargs)
    except zmq.Again as err:
        raise ImpactPBError("the meshcat server did not answer in time") from err


def scene_html(
    robot: Any,
    surface: Any,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impacts: npt.ArrayLike | None = None,
    fps: float = 30.0,
    impact_t: npt.ArrayLike | None = None,
) -> str:
    """The self-contained HTML page of a run (see :func:`write_scene_html`)."""
    scene = build_scene(robot, surface, t, q, q_d=q_d, impacts=impacts, fps=fps,
                        impact_t=impact_t)
    with _meshcat_server() as vis:
        _call(_send_static, vis, scene)
        _call(_send_animation, vis, scene)
        html: str = _call(vis.static_html)
    return html


def write_scene_html(
    path: str | Path,
    robot: Any,
    surface: Any,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impacts: npt.ArrayLike | None = None,
    fps: float = 30.0,
    impact_t: npt.ArrayLike | None = None,
) -> Path:
    """Write a self-contained, offline ``scene.html`` with the whole run animated.

    The page holds three.js and every object inline (no ``src``/``href`` to the network);
    the animation plays on load and loops. The page grows with the run length and the meshes
    (three.js alone is about 0.85 MB; mesh files are embedded in base64).

    Args:
        path: Output file (its folder is created).
        robot: The :class:`impactpb.robot.Robot`.
        surface: The surface, or None.
        t: Sample times (N,) [s].
        q: Joint positions (N, n) or (B, N, n) [rad].
        q_d: Desired joint positions, shape of ``q`` [rad], or None.
        impacts: Joint positions at the impacts (K, n) or (B, K, n) [rad], or None.
        fps: Frames per second of simulated time [1/s] (30-60 is smooth).
        impact_t: Impact times (K,) or (B, K) [s], used when ``impacts`` is None.

    Returns:
        The path written.

    Raises:
        InputError: On bad arrays or ``fps``.
        ImpactPBError: If the local meshcat server cannot be started or stops answering.
    """
    out = Path(path)
    html = scene_html(robot, surface, t, q, q_d=q_d, impacts=impacts, fps=fps, impact_t=impact_t)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    return out


# ----------------------------------------------------------------------------- live viewer


def build_pose_scene(robot: Any, surface: Any, q: npt.ArrayLike) -> Scene:
    """The scene of robot(s) standing at ``q`` (n,) or (B, n) [rad], framed on their reach.

    Used by :class:`LiveViewer` before any run is known: the camera frames a sphere of the
    robot's reach around its base, and a plane is drawn over that sphere.
    """
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    scene = build_scene(robot, None, np.zeros(1), qs[:, None, :], fps=30.0)
    extent = sc.stack_points(
        [_robot_extent_points(robot), *(n.transform[None, :3, 3] for n in scene.nodes)]
    )
    g = _robot_gravity(robot)
    scene.frame = sc.scene_frame(g, extent)
    if surface is not None:
        scene.nodes += sc.surface_nodes(surface, scene.frame.center, 2.0 * scene.frame.radius,
                                        up=-g, prefix="surface")
    return scene


class LiveViewer:
    """A meshcat server showing a robot and a surface, updated from Python.

    Example::

        viewer = LiveViewer(robot, surface)
        print(viewer.url)                          # open it in a browser
        viewer.replay(traj.t, traj.q, speed=0.5)   # half real time
        viewer.close()

    Args:
        robot: The :class:`impactpb.robot.Robot`.
        surface: The surface, or None.
        n_robots: Number of robots shown (a batch is drawn overlaid).
        open_browser: Open :attr:`url` in the default web browser.
        timeout: Longest wait for an answer of the server [s].

    Raises:
        InputError: If ``n_robots`` is not a positive integer.
        ImpactPBError: If the meshcat server cannot be started.
    """

    def __init__(self, robot: Any, surface: Any = None, *, n_robots: int = 1,
                 open_browser: bool = False, timeout: float = 30.0) -> None:
        if not (isinstance(n_robots, int) and n_robots >= 1):
            raise InputError(f"n_robots: expected a positive integer, got {n_robots!r}")
        import pinocchio as pin

        self._robot = robot
        self._surface = surface
        self._n_robots = n_robots
        self._n = int(robot.model.nq)
        self._closed = True
        self._vis: Any = _start_visualizer(timeout)
        self._closed = False
        try:
            visual_model = getattr(robot, "visual_model", None)
            nodes, ids = sc.robot_geometry_nodes(visual_model, "robot/0")
            self._geometry = [(n.path.split("/", 2)[2], gid) for n, gid in zip(nodes, ids,
                                                                                strict=True)]
            q0 = np.tile(pin.neutral(robot.model), (n_robots, 1))
            self._load(build_pose_scene(robot, surface, q0), play=False)
            if open_browser:
                self._vis.open()
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """Address of the viewer page, e.g. ``http://127.0.0.1:7000/static/``."""
        return str(self._vis.url())

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    @property
    def server_pid(self) -> int | None:
        """Process id of the meshcat server started for this viewer."""
        proc = getattr(self._vis.window, "server_proc", None)
        return None if proc is None else int(proc.pid)

    def _check_open(self) -> None:
        if self._closed:
            raise ImpactPBError("this LiveViewer is closed")

    def _load(self, scene: Scene, play: bool) -> None:
        _call(self._vis[ROOT].delete)
        _call(_send_static, self._vis, scene)
        _call(_send_animation, self._vis, scene, play=play)

    def display(self, q: npt.ArrayLike) -> None:
        """Show configuration(s) ``q``: (n,) or (n_robots, n) [rad].

        Raises:
            InputError: If ``q`` has the wrong shape or non-finite values.
        """
        self._check_open()
        import pinocchio as pin

        qs = np.asarray(q, dtype=float)
        qs = qs[None] if qs.ndim == 1 else qs
        if qs.shape != (self._n_robots, self._n) or not np.all(np.isfinite(qs)):
            raise InputError(
                f"q: expected {self._n} finite joint positions [rad] for each of "
                f"{self._n_robots} robot(s), got shape {np.asarray(q).shape}"
            )
        model = self._robot.model
        visual_model = getattr(self._robot, "visual_model", None)
        root = self._vis[ROOT]
        if not self._geometry:  # no visual geometry: the joint/tip spheres of build_scene
            for b, qb in enumerate(qs):
                for k, m in enumerate(_skeleton_placements(self._robot, qb[None])[0]):
                    _call(root[f"robot/{b}/skeleton_{k}"].set_transform, m)
            return
        data = model.createData()
        gdata = pin.GeometryData(visual_model)
        for b, qb in enumerate(qs):
            pin.forwardKinematics(model, data, qb)
            pin.updateGeometryPlacements(model, data, visual_model, gdata)
            for name, gid in self._geometry:
                _call(root[f"robot/{b}/{name}"].set_transform, gdata.oMg[gid].homogeneous)

    def show_run(self, t: npt.ArrayLike, q: npt.ArrayLike, q_d: npt.ArrayLike | None = None,
                 impacts: npt.ArrayLike | None = None, fps: float = 30.0,
                 play: bool = False) -> Scene:
        """Draw a run (tip paths, impacts, the surface around them) and load its animation.

        The animation is played and scrubbed from the "Animations" panel of the page.

        Args:
            t: Sample times (N,) [s].
            q: Joint positions (N, n), or (n_robots, N, n) [rad].
            q_d: Desired joint positions, shape of ``q`` [rad], or None.
            impacts: Joint positions at the impacts (K, n) or (n_robots, K, n) [rad].
            fps: Animation frames per second of simulated time [1/s].
            play: Start playing (looping) at once.

        Returns:
            The :class:`Scene` drawn.

        Raises:
            InputError: On arrays of the wrong shape.
        """
        self._check_open()
        ts, qs = sc.validate_motion(t, q, self._n, "q", allow_nan=True)
        if qs.reshape(-1, ts.size, self._n).shape[0] != self._n_robots:
            raise InputError(f"q: this viewer shows {self._n_robots} robot(s), got {qs.shape}")
        scene = build_scene(self._robot, self._surface, ts, qs, q_d=q_d, impacts=impacts,
                            fps=fps)
        self._load(scene, play=play)
        return scene

    def replay(self, t: npt.ArrayLike, q: npt.ArrayLike, speed: float = 1.0,
               q_d: npt.ArrayLike | None = None, impacts: npt.ArrayLike | None = None,
               fps: float = 30.0) -> int:
        """Replay a run, blocking, at ``speed`` × real time.

        The paths and impacts are drawn first (:meth:`show_run`); then a configuration is
        sent about ``fps`` times per second of wall time, each showing the simulated time
        ``t[0] + speed × elapsed wall time`` (so a slow viewer drops frames, it does not lag).

        Args:
            t: Sample times (N,) [s].
            q: Joint positions (N, n), or (n_robots, N, n) [rad].
            speed: Playback speed, > 0 (1 = real time, 0.5 = half speed).
            q_d: Desired joint positions, shape of ``q`` [rad], or None.
            impacts: Joint positions at the impacts [rad], or None.
            fps: Frames per second of wall time [1/s].

        Returns:
            The number of frames sent.

        Raises:
            InputError: On a bad ``speed`` or bad arrays.
        """
        if not (isinstance(speed, (int, float)) and speed > 0 and math.isfinite(speed)):
            raise InputError(f"speed: expected a positive playback speed, got {speed!r}")
        ts, qs = sc.validate_motion(t, q, self._n, "q", allow_nan=True)
        self.show_run(ts, qs, q_d=q_d, impacts=impacts, fps=fps, play=False)
        batch_q = np.stack([sc.fill_gaps(qb) for qb in qs.reshape(-1, ts.size, self._n)])
        period = 1.0 / fps
        start = time.perf_counter()
        frames = 0
        while True:
            sim_t = min(ts[0] + speed * (time.perf_counter() - start), ts[-1])
            qk = np.array([[np.interp(sim_t, ts, qb[:, j]) for j in range(self._n)]
                           for qb in batch_q])
            self.display(qk)
            frames += 1
            if sim_t >= ts[-1]:
                return frames
            time.sleep(period - (time.perf_counter() - start) % period)

    def __call__(self, t: float, *args: Any, q: npt.ArrayLike | None = None,
                 **kwargs: Any) -> None:
        """Progress-callback form: show ``q`` while a simulation runs.

        ``simulate(..., progress=viewer)`` may call this as often as it likes; the
        configuration (n,) or (n_robots, n) [rad], passed as the keyword ``q``, is sent at
        most :attr:`max_rate` times per second of wall time. Calls without ``q`` (or after
        :meth:`close`) do nothing.

        Args:
            t: Simulated time [s] (unused; for the callback signature).
            *args: Ignored (other progress fields, e.g. the impact counts).
            q: Current joint positions [rad], or None.
            **kwargs: Ignored.
        """
        if q is None or self._closed:
            return
        now = time.monotonic()
        if now - self._last_live < 1.0 / self.max_rate:
            return
        self._last_live = now
        self.display(q)

    max_rate: float = 30.0
    """Largest number of :meth:`__call__` updates sent per second of wall time [1/s]."""

    _last_live: float = -math.inf

    def close(self) -> None:
        """Stop the meshcat server (idempotent)."""
        if not self._closed:
            self._closed = True
            _shutdown(self._vis)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()
