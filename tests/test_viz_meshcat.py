"""Tests of the meshcat scene (impactpb.viz.scene) and the HTML/live viewers (viz.meshcat).

Scene content is checked without a server (geometry counts, primitive orientation, the
surface slabs, the animation frames against Pinocchio's forward kinematics). The HTML is
decoded back: every command inlined by meshcat is a base64 msgpack ``data:`` URL, so the
test reads the baked animation and objects from the file itself. Server-backed tests check
that no meshcat process survives.
"""

from __future__ import annotations

import base64
import os
import re
import time
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from impactpb.errors import ImpactPBError, InputError
from impactpb.surfaces import (
    Box,
    Cylinder,
    FromFunction,
    Intersection,
    Inverted,
    Plane,
    Sphere,
    SurfaceUnion,
)
from impactpb.viz import meshcat as vm
from impactpb.viz import scene as sc
from impactpb.viz.meshcat import server as vm_server
from impactpb.viz.meshcat import static_html as vm_static_html
from impactpb.viz.scene import markers as sc_markers

WALL = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
PAPER_GEOMETRIES = ["base_0", "link1_0", "link1_1", "link2_0", "link2_1", "tip_0"]


def synthetic_run(robot: Any, duration: float = 2.0, rate: float = 200.0) -> SimpleNamespace:
    """Hammering-like motion of the paper arm: out from the wall point and back, period 1 s."""
    q_imp = robot.inverse_kinematics(np.array([-0.2, -0.3, 0.0]), np.array([-2.0, -1.0]))
    q_far = robot.inverse_kinematics(np.array([0.05, -0.32, 0.0]), np.array([-1.5, -1.0]))
    t = np.arange(0.0, duration + 1e-12, 1.0 / rate)
    q_d = q_imp + np.sin(np.pi * np.mod(t, 1.0))[:, None] * (q_far - q_imp)
    q = q_d + 0.2 * np.exp(-t)[:, None] * np.stack([np.sin(5 * t), np.cos(4 * t)], 1)
    impact_t = np.arange(1.0, duration + 1e-9)
    impact_q = np.array([[np.interp(ti, t, q[:, j]) for j in range(2)] for ti in impact_t])
    return SimpleNamespace(t=t, q=q, q_d=q_d, impact_t=impact_t, impact_q=impact_q)


@pytest.fixture(scope="module")
def run(paper_robot: Any) -> SimpleNamespace:
    return synthetic_run(paper_robot)


def _pid_alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.fixture
def server_pids(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Records the pid of every meshcat server the viz module starts."""
    pids: list[int] = []
    start = vm_server.start_visualizer

    def recording(timeout: float) -> Any:
        vis = start(timeout)
        pids.append(vis.window.server_proc.pid)
        return vis

    monkeypatch.setattr(vm_server, "start_visualizer", recording)
    return pids


def _decode_commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands inlined in a static page."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


class _LinkCollector(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.links += [v or "" for k, v in attrs if k in ("src", "href")]


# ----------------------------------------------------------------------------- scene content


def test_scene_nodes_for_the_paper_arm(paper_robot: Any, run: SimpleNamespace) -> None:
    scene = sc.build_scene(paper_robot, WALL, run.t, run.q, q_d=run.q_d, impacts=run.impact_q)
    assert scene.paths("robot/") == [f"robot/0/{g}" for g in PAPER_GEOMETRIES]
    # everything but the fixed base box moves
    assert sorted(scene.animated) == sorted(f"robot/0/{g}" for g in PAPER_GEOMETRIES[1:])
    assert scene.paths("surface/") == ["surface/0"]
    assert scene.paths("paths/") == ["paths/desired/0", "paths/actual/0"]
    assert scene.paths("impacts/") == [f"impacts/0/{k}" for k in range(len(run.impact_t))]
    kinds = {n.path: n.obj.lower()["geometries"][0]["type"] for n in scene.nodes
             if n.path.startswith("robot/")}
    assert kinds["robot/0/base_0"] == "BoxGeometry"
    assert kinds["robot/0/link1_0"] == "CylinderGeometry"
    assert kinds["robot/0/tip_0"] == "SphereGeometry"
    colors = {n.path: n.obj.lower()["materials"][0]["color"] for n in scene.nodes}
    assert colors["robot/0/link1_0"] == 0x3373CC  # URDF rgba (0.20, 0.45, 0.80)
    assert colors["robot/0/link2_0"] == 0xF28C26  # (0.95, 0.55, 0.15)
    assert colors["paths/desired/0"] != colors["paths/actual/0"]


def test_urdf_cylinder_rotated_onto_z(paper_robot: Any) -> None:
    nodes, _ = sc.robot_geometry_nodes(paper_robot.visual_model, "r")
    link1 = next(n for n in nodes if n.path == "r/link1_0")
    lowered = link1.obj.lower()
    # three.js reads the matrix column-major; its y axis (the cylinder's) must become z
    m = np.array(lowered["object"]["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(m[:3, :3] @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], atol=1e-12)
    geom = lowered["geometries"][0]
    assert geom["height"] == pytest.approx(0.3) and geom["radiusTop"] == pytest.approx(0.015)


def test_animation_frames_follow_forward_kinematics(paper_robot: Any,
                                                    run: SimpleNamespace) -> None:
    fps = 40.0
    scene = sc.build_scene(paper_robot, WALL, run.t, run.q, fps=fps)
    duration = run.t[-1] - run.t[0]
    assert scene.n_frames == int(np.floor(duration * fps + 1e-9)) + 1 == 81
    np.testing.assert_allclose(np.diff(scene.t_frames), 1.0 / fps)
    tip_track = scene.animated["robot/0/tip_0"]
    assert tip_track.shape == (scene.n_frames, 4, 4)
    for k in (0, 17, 80):
        qk = np.array([np.interp(scene.t_frames[k], run.t, run.q[:, j]) for j in range(2)])
        np.testing.assert_allclose(tip_track[k, :3, 3], paper_robot.tip_position(qk),
                                   atol=1e-12)
    positions, quats = sc.poses_to_tracks(scene.animated["robot/0/link1_0"])
    assert len(positions) == len(quats) == scene.n_frames
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-12)
    assert min(np.dot(a, b) for a, b in zip(quats[:-1], quats[1:], strict=True)) > 0


def test_scene_frame_puts_gravity_down(paper_robot: Any, run: SimpleNamespace) -> None:
    scene = sc.build_scene(paper_robot, WALL, run.t, run.q)
    r_vw = scene.frame.root[:3, :3]
    np.testing.assert_allclose(r_vw @ (paper_robot.gravity / 9.81), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(r_vw @ scene.frame.center + scene.frame.root[:3, 3], 0,
                               atol=1e-12)
    assert abs(scene.frame.plane_normal[2]) > 0.999  # the paper arm moves in the x-y plane
    assert not scene.frame.show_floor  # the arm hangs from its base
    cam = scene.frame.camera_position
    assert cam[2] > 0 and np.linalg.norm(cam) > 1.5 * scene.frame.radius


def test_plane_slab_lies_on_the_solid_side(paper_robot: Any, run: SimpleNamespace) -> None:
    scene = sc.build_scene(paper_robot, WALL, run.t, run.q, impacts=run.impact_q)
    (slab,) = [n for n in scene.nodes if n.path.startswith("surface/")]
    geom = slab.obj.lower()["geometries"][0]
    width, height, depth = geom["width"], geom["height"], geom["depth"]
    assert geom["type"] == "BoxGeometry" and depth < 0.05 * width and width == height
    tips = paper_robot.tip_position(run.q)
    assert width > np.ptp(tips[:, 1])  # covers the motion along the wall
    corners = slab.extent
    f = WALL.distance(corners)
    np.testing.assert_allclose(np.sort(f)[4:], 0.0, atol=1e-12)  # one face on the plane
    np.testing.assert_allclose(np.sort(f)[:4], -depth, atol=1e-12)  # the body inside
    center = slab.transform[:3, 3]
    assert abs(center[1] - paper_robot.tip_position(run.impact_q)[:, 1].mean()) < 1e-9
    mat = slab.obj.lower()["materials"][0]
    assert mat["transparent"] and 0 < mat["opacity"] < 1


@pytest.mark.parametrize(
    ("surface", "types"),
    [
        (Sphere(center=(-0.5, -0.3, 0.0), radius=0.3), ["SphereGeometry"]),
        (Box(center=(-0.4, -0.3, 0.0), half_extents=(0.2, 0.1, 0.3)), ["BoxGeometry"]),
        (Cylinder(center=(-0.4, 0.0, 0.0), axis=(0, 0, 1), radius=0.2, half_length=0.1),
         ["CylinderGeometry"]),
        (Cylinder(center=(-0.4, 0.0, 0.0), axis=(0, 1, 0), radius=0.2), ["CylinderGeometry"]),
        (SurfaceUnion(WALL, Sphere(center=(0.0, -0.6, 0.0), radius=0.1)),
         ["BoxGeometry", "SphereGeometry"]),
        (Intersection(Sphere(center=(0, 0, 0), radius=0.6), Inverted(Sphere(center=(0, 0, 0),
                                                                            radius=0.7))),
         ["SphereGeometry", "SphereGeometry"]),
    ],
    ids=["sphere", "box", "cylinder", "infinite-cylinder", "union", "intersection-inverted"],
)
def test_surface_types_are_drawn(surface: Any, types: list[str]) -> None:
    nodes = sc.surface_nodes(surface, center=(-0.2, -0.3, 0.0), size=0.5)
    assert [n.obj.lower()["geometries"][0]["type"] for n in nodes] == types
    assert [n.path for n in nodes] == [f"surface/{k}" for k in range(len(types))]


def test_box_and_cylinder_placement() -> None:
    rot = pin.utils.rotate("z", 0.3)
    (box,) = sc.surface_nodes(Box(center=(1, 2, 3), half_extents=(0.1, 0.2, 0.3), rotation=rot),
                              center=(0, 0, 0), size=1.0)
    np.testing.assert_allclose(box.transform[:3, :3], rot, atol=1e-12)
    np.testing.assert_allclose(box.transform[:3, 3], [1, 2, 3])
    axis = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    (cyl,) = sc.surface_nodes(Cylinder(center=(0, 0, 0), axis=axis, radius=0.1),
                              center=(2.0, 0.0, 0.5), size=0.8)
    np.testing.assert_allclose(cyl.transform[:3, 1], axis, atol=1e-12)  # three.js axis y
    np.testing.assert_allclose(cyl.transform[:3, 3], axis * np.sqrt(2), atol=1e-12)
    assert cyl.obj.lower()["geometries"][0]["height"] == pytest.approx(0.8)


def test_function_surface_is_skipped_with_a_warning() -> None:
    with pytest.warns(UserWarning, match="FromFunction"):
        nodes = sc.surface_nodes(FromFunction(lambda x: x[..., 0] + 0.2), (0, 0, 0), 1.0)
    assert nodes == []


def test_capsule_mesh_geometry() -> None:
    mesh = sc.capsule_mesh(radius=0.05, length=0.3)
    v = mesh.vertices.astype(float)
    closest = np.clip(v[:, 2], -0.15, 0.15)
    dist = np.linalg.norm(v - np.column_stack([0 * closest, 0 * closest, closest]), axis=1)
    np.testing.assert_allclose(dist, 0.05, atol=1e-6)  # every vertex on the capsule
    assert v[:, 2].max() == pytest.approx(0.2, abs=1e-6)
    assert v[:, 2].min() == pytest.approx(-0.2, abs=1e-6)
    assert mesh.faces.max() < len(v)


def test_ur5_meshes_keep_their_collada_materials(ur5: Any) -> None:
    nodes, ids = sc.robot_geometry_nodes(ur5.visual_model, "robot/0")
    assert len(nodes) == len(ur5.visual_model.geometryObjects) == 7
    for node in nodes:
        obj = node.obj.lower()["object"]
        assert obj["type"] == "_meshfile_object" and obj["format"] == "dae"
        assert "<COLLADA" in obj["data"] and len(obj["data"]) > 50_000


def test_batch_draws_every_robot(paper_robot: Any, run: SimpleNamespace) -> None:
    q = np.stack([run.q, run.q + 0.05])
    impacts = np.stack([run.impact_q, np.full_like(run.impact_q, np.nan)])
    scene = sc.build_scene(paper_robot, WALL, run.t, q, impacts=impacts)
    assert len(scene.paths("robot/0/")) == len(scene.paths("robot/1/")) == 6
    assert scene.paths("paths/actual/") == ["paths/actual/0", "paths/actual/1"]
    assert len(scene.paths("impacts/0/")) == len(run.impact_t)
    assert scene.paths("impacts/1/") == []  # NaN padding draws nothing


def test_impact_times_give_the_same_markers(paper_robot: Any, run: SimpleNamespace) -> None:
    a = sc.build_scene(paper_robot, WALL, run.t, run.q, impacts=run.impact_q)
    b = sc.build_scene(paper_robot, WALL, run.t, run.q, impact_t=run.impact_t)
    ta = [n.transform for n in a.nodes if n.path.startswith("impacts/")]
    tb = [n.transform for n in b.nodes if n.path.startswith("impacts/")]
    np.testing.assert_allclose(ta, tb, atol=1e-12)


def test_long_paths_are_decimated(paper_robot: Any) -> None:
    t = np.linspace(0.0, 30.0, 30001)
    q = np.column_stack([-1.5 + 0.2 * np.sin(t), -1.0 + 0.1 * np.cos(t)])
    scene = sc.build_scene(paper_robot, None, t, q, fps=10)
    line = next(n for n in scene.nodes if n.path == "paths/actual/0")
    count = line.obj.lower()["geometries"][0]["data"]["attributes"]["position"]["array"]
    assert len(count.data) // (3 * 4) <= sc_markers.MAX_LINE_POINTS


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"q": np.zeros((5, 2))}, "q: expected shape"),
        ({"q": np.zeros((401, 3))}, "2-joint"),
        ({"fps": 0.5}, "fps"),
        ({"q_d": np.zeros((10, 2))}, "q_d"),
        ({"impacts": np.zeros((2, 3))}, "impacts"),
        ({"t": np.linspace(1.0, 0.0, 401)}, "non-decreasing"),
    ],
)
def test_bad_input_raises(paper_robot: Any, run: SimpleNamespace, kwargs: dict[str, Any],
                          match: str) -> None:
    args: dict[str, Any] = {"t": run.t, "q": run.q}
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        sc.build_scene(paper_robot, WALL, **args)


# ----------------------------------------------------------------------------- HTML


def test_scene_html_is_self_contained_and_animated(paper_robot: Any, run: SimpleNamespace,
                                                  tmp_path: Path, server_pids: list[int]
                                                  ) -> None:
    fps = 30.0
    path = vm.write_scene_html(tmp_path / "out" / "scene.html", paper_robot, WALL, run.t,
                               run.q, q_d=run.q_d, impacts=run.impact_q, fps=fps)
    assert path == tmp_path / "out" / "scene.html"
    html = path.read_text(encoding="utf-8")
    assert 800_000 < len(html) < 3_000_000  # three.js (850 kB) inline + the run
    collector = _LinkCollector()
    collector.feed(html)
    assert all(not re.match(r"(?i)\s*(https?:)?//", link) for link in collector.links)
    assert not re.search(r"""(?i)(src|href)\s*=\s*["']?\s*(https?:)?//""", html)
    assert "<script>" in html and "MeshCat.Viewer" in html
    commands = _decode_commands(html)
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert anim["options"]["play"] is True and anim["options"]["repetitions"] == float("inf")
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert sorted(clips) == sorted(f"/meshcat/impactpb/robot/0/{g}"
                                   for g in PAPER_GEOMETRIES[1:])
    n_frames = int(np.floor((run.t[-1] - run.t[0]) * fps + 1e-9)) + 1
    for clip in clips.values():
        assert clip["fps"] == fps
        tracks = {tr["name"]: tr for tr in clip["tracks"]}
        assert set(tracks) == {".position", ".quaternion"}
        assert [k["time"] for k in tracks[".position"]["keys"]] == list(range(n_frames))
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert {f"/meshcat/impactpb/robot/0/{g}" for g in PAPER_GEOMETRIES} <= objects
    assert {"/meshcat/impactpb/surface/0", "/meshcat/impactpb/paths/actual/0",
            "/meshcat/impactpb/paths/desired/0"} <= objects
    assert len([p for p in objects if "/impacts/" in p]) == len(run.impact_t)
    assert server_pids and not any(_pid_alive(p) for p in server_pids)


def test_server_is_shut_down_on_error(paper_robot: Any, run: SimpleNamespace,
                                      monkeypatch: pytest.MonkeyPatch,
                                      server_pids: list[int]) -> None:
    def broken(vis: Any, scene: Any) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(vm_static_html, "send_static", broken)
    with pytest.raises(RuntimeError, match="boom"):
        vm.scene_html(paper_robot, WALL, run.t, run.q)
    assert len(server_pids) == 1 and not _pid_alive(server_pids[0])


# ----------------------------------------------------------------------------- live viewer


def test_live_viewer_display_replay_close(paper_robot: Any, run: SimpleNamespace) -> None:
    viewer = vm.LiveViewer(paper_robot, WALL)
    pid = viewer.server_pid
    try:
        assert pid is not None and _pid_alive(pid)
        assert re.match(r"http://127\.0\.0\.1:\d+/static/", viewer.url)
        viewer.display(run.q[10])
        with pytest.raises(InputError, match="joint positions"):
            viewer.display(np.zeros(3))
        start = time.perf_counter()
        frames = viewer.replay(run.t, run.q, speed=4.0, q_d=run.q_d, impacts=run.impact_q)
        elapsed = time.perf_counter() - start
        duration = (run.t[-1] - run.t[0]) / 4.0
        assert duration - 0.05 <= elapsed < duration + 2.0  # real time × speed
        assert 3 <= frames <= 30.0 * elapsed + 2
        viewer(0.5, q=run.q[20])  # the progress-callback form
        with pytest.raises(InputError, match="speed"):
            viewer.replay(run.t, run.q, speed=0.0)
    finally:
        viewer.close()
    assert viewer.closed and not _pid_alive(pid)
    with pytest.raises(ImpactPBError, match="closed"):
        viewer.display(run.q[0])
    viewer.close()  # idempotent


def test_no_meshcat_server_left_behind() -> None:
    """Every meshcat server started by this test module is gone (checks /proc)."""
    mine = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmd = f.read()
        except (FileNotFoundError, ProcessLookupError, IndexError):
            continue
        if ppid == os.getpid() and b"meshcat.servers.zmqserver" in cmd:
            mine.append(int(entry))
    assert mine == []


def test_robot_without_visuals_is_drawn_as_a_skeleton(paper_robot: Any,
                                                      run: SimpleNamespace) -> None:
    bare = SimpleNamespace(model=paper_robot.model, visual_model=None,
                           tip_position=paper_robot.tip_position, gravity=paper_robot.gravity,
                           tip_frame_id=paper_robot.tip_frame_id)
    scene = sc.build_scene(bare, WALL, run.t, run.q, fps=10)
    assert scene.paths("robot/") == [f"robot/0/skeleton_{k}" for k in range(3)]  # 2 joints, tip
    tip = scene.animated["robot/0/skeleton_2"]
    q_frames = np.array([[np.interp(tk, run.t, run.q[:, j]) for j in range(2)]
                         for tk in scene.t_frames])
    np.testing.assert_allclose(tip[:, :3, 3], paper_robot.tip_position(q_frames), atol=1e-12)


def test_nan_rows_hold_the_last_configuration(paper_robot: Any, run: SimpleNamespace) -> None:
    q = np.array(run.q)
    q[300:] = np.nan  # a batch robot that failed at t = 1.5 s
    passive_qd = np.full_like(q, np.nan)
    scene = sc.build_scene(paper_robot, WALL, run.t, q, q_d=passive_qd, fps=10)
    assert scene.paths("paths/") == ["paths/actual/0"]  # no desired path without a reference
    tip = scene.animated["robot/0/tip_0"]
    held = paper_robot.tip_position(run.q[299])
    late = scene.t_frames > run.t[299]
    assert late.sum() >= 4
    np.testing.assert_allclose(tip[late, :3, 3], np.tile(held, (late.sum(), 1)), atol=1e-12)
    q[5, 0] = np.inf
    with pytest.raises(InputError, match="infinite"):
        sc.build_scene(paper_robot, WALL, run.t, q)
