"""Meshcat scene geometry: robot visuals, surfaces, paths, impact markers, camera.

This module only *builds* meshcat objects and placements; it never talks to a meshcat
server (:mod:`impactpb.viz.meshcat` does). Everything here is a pure function of the robot's
Pinocchio models, the surface description and the arrays of a run, so it is cheap to test.

Conventions:

- Every node lives under one scene root (``"impactpb"``). The root carries the transform
  ``viewer_T_world`` (:class:`SceneFrame`): a rotation that makes the robot's gravity point
  down the viewer's ``-z`` (the paper arm moves in a vertical x-y plane with gravity along
  ``-y``; without this it would lie flat on the meshcat grid) and a translation that puts the
  centre of the motion at the viewer origin, where meshcat's orbit camera looks. All
  placements below are therefore in the robot's world frame [m].
- URDF cylinders run along their local z axis, three.js cylinders along y: primitives get a
  fixed intrinsic rotation. Capsules are built as triangle meshes.
- Meshes: STL and OBJ files are embedded with the colour of the URDF material; Collada (DAE)
  files keep their own materials (the UR5's grey and blue) unless the URDF overrides them.
- Surfaces are drawn semi-transparent: a plane as a finite thin slab on its solid side, sized
  and centred on the region of the motion (it is infinite); sphere, box and cylinder as
  themselves (an infinite cylinder is cut to the region); unions and intersections as their
  parts; an inverted surface as the surface it negates. :class:`~impactpb.surfaces.FromFunction`
  has no geometry and is skipped with a warning.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import umsgpack

from impactpb.errors import InputError

with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "COLORS",
    "SceneFrame",
    "SceneNode",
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

#: Colours used by the scene (0xRRGGBB).
COLORS: dict[str, int] = {
    "surface": 0x8FA3B8,  # blue-grey wall
    "desired": 0x1F9E3A,  # green: desired tip path x_d = f(q_r)
    "actual": 0xD62728,  # red: actual tip trace
    "impact": 0x7B2CBF,  # violet: impact points
}

SURFACE_OPACITY = 0.35
"""Opacity of the surface geometry (0 transparent, 1 opaque)."""

# three.js cylinders are along y; URDF/coal cylinders along z. This rotation maps y to z.
_Y_TO_Z = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


@dataclass(frozen=True)
class SceneNode:
    """One meshcat object and its fixed placement.

    Attributes:
        path: Path below the scene root, e.g. ``"robot/0/link1_0"``.
        obj: The meshcat object (a :class:`meshcat.geometry.Object`) to ``set_object``.
        transform: Placement of the node in the robot's world frame, (4, 4) homogeneous [m].
        extent: Corners of a box around the object in the robot's world frame (P, 3) [m]
            (used to frame the camera; empty when not needed).
    """

    path: str
    obj: Any
    transform: FloatArray
    extent: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))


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


# ----------------------------------------------------------------------------- meshcat types


class _TransformedGeometry(mg.Geometry):
    """Wraps a meshcat geometry with a fixed intrinsic transform (rotation, mesh scale)."""

    def __init__(self, inner: Any, matrix: FloatArray) -> None:
        super().__init__()
        self.inner = inner
        self.uuid = inner.uuid
        self.matrix = np.asarray(matrix, dtype=float)

    def intrinsic_transform(self) -> FloatArray:
        # meshcat's Object.lower flattens this row-major, three.js reads it column-major:
        # hand over the transpose so the viewer applies `matrix` itself.
        return np.asarray(self.matrix.T)

    def lower(self, object_data: Any) -> dict[str, Any]:
        return dict(self.inner.lower(object_data))


class _MeshFileGeometry(mg.Geometry):
    """A mesh file embedded as ``_meshfile_geometry`` (STL, OBJ, or DAE without materials)."""

    def __init__(self, data: Any, mesh_format: str) -> None:
        super().__init__()
        self.data = data
        self.mesh_format = mesh_format

    def lower(self, object_data: Any) -> dict[str, Any]:
        return {
            "type": "_meshfile_geometry",
            "uuid": self.uuid,
            "format": self.mesh_format,
            "data": self.data,
        }


class _MeshFileObject(mg.Object):
    """A Collada file embedded as ``_meshfile_object``: the viewer keeps the file's materials."""

    def __init__(self, data: str, resources: dict[str, str], matrix: FloatArray) -> None:
        mg.SceneElement.__init__(self)
        self.data = data
        self.resources = resources
        self.matrix = np.asarray(matrix, dtype=float)

    def lower(self) -> dict[str, Any]:
        return {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [],
            "materials": [],
            "object": {
                "uuid": self.uuid,
                "type": "_meshfile_object",
                "format": "dae",
                "data": self.data,
                "resources": self.resources,
                "matrix": [float(x) for x in self.matrix.T.flatten()],  # column-major
            },
        }


# ----------------------------------------------------------------------------- helpers


def _homogeneous(
    rotation: npt.ArrayLike | None = None, translation: npt.ArrayLike | None = None
) -> FloatArray:
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = np.asarray(rotation, dtype=float)
    if translation is not None:
        out[:3, 3] = np.asarray(translation, dtype=float)
    return out


def _rgba_to_material(rgba: npt.ArrayLike, **extra: Any) -> Any:
    c = np.clip(np.asarray(rgba, dtype=float).reshape(-1), 0.0, 1.0)
    if c.size not in (3, 4):
        raise InputError(f"a colour needs 3 or 4 components in [0, 1], got {c.size}")
    color = (int(round(c[0] * 255)) << 16) | (int(round(c[1] * 255)) << 8) | int(round(c[2] * 255))
    opacity = float(c[3]) if c.size == 4 else 1.0
    return mg.MeshPhongMaterial(color=color, opacity=opacity, **extra)


def _surface_material() -> Any:
    return mg.MeshPhongMaterial(
        color=COLORS["surface"], opacity=SURFACE_OPACITY, transparent=True, depthWrite=False
    )


def _unit(v: npt.ArrayLike, what: str) -> FloatArray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{what}: expected 3 finite numbers, got {np.asarray(v).tolist()}")
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:
        raise InputError(f"{what}: zero vector")
    return np.asarray(a / norm)


def _frame_with_axis(axis: FloatArray, column: int, hint: FloatArray | None = None) -> FloatArray:
    """A rotation matrix whose column ``column`` is the unit vector ``axis``.

    The other columns are chosen so that, when ``hint`` is given and not parallel to
    ``axis``, the next column (cyclically) is the component of ``hint`` orthogonal to
    ``axis``.
    """
    a = _unit(axis, "axis")
    candidates = [] if hint is None else [np.asarray(hint, dtype=float)]
    candidates += [np.eye(3)[i] for i in np.argsort(np.abs(a))]
    for cand in candidates:
        b = cand - a * float(a @ cand)
        if np.linalg.norm(b) > 1e-6:
            b = b / np.linalg.norm(b)
            break
    c = np.cross(a, b)
    cols = np.empty((3, 3))
    cols[:, column] = a
    cols[:, (column + 1) % 3] = b
    cols[:, (column + 2) % 3] = c
    return cols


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


# ----------------------------------------------------------------------------- robot


def _mesh_object(geom_obj: Any) -> Any | None:
    """The meshcat object of a mesh-file GeometryObject, or None if not a supported file."""
    mesh_path = str(getattr(geom_obj, "meshPath", "") or "")
    suffix = Path(mesh_path).suffix.lower()
    if suffix not in (".stl", ".dae", ".obj"):
        return None
    path = Path(mesh_path)
    if not path.is_file():
        warnings.warn(f"mesh file {mesh_path} of {geom_obj.name} not found; skipped",
                      UserWarning, stacklevel=3)
        return None
    scale = _homogeneous(np.diag(np.asarray(geom_obj.meshScale, dtype=float)))
    material = _rgba_to_material(geom_obj.meshColor)
    if suffix == ".stl":
        ext = umsgpack.Ext(0x12, path.read_bytes())  # Uint8Array, as meshcat's StlMeshGeometry
        return mg.Mesh(_TransformedGeometry(_MeshFileGeometry(ext, "stl"), scale), material)
    text = path.read_text(encoding="utf-8", errors="replace")
    if suffix == ".obj":
        return mg.Mesh(_TransformedGeometry(_MeshFileGeometry(text, "obj"), scale), material)
    if bool(getattr(geom_obj, "overrideMaterial", False)):
        return mg.Mesh(_TransformedGeometry(_MeshFileGeometry(text, "dae"), scale), material)
    return _MeshFileObject(text, _dae_textures(path, text), scale)


def _dae_textures(path: Path, text: str) -> dict[str, str]:
    """Texture images referenced by a Collada file, as data URLs (the page stays offline)."""
    import base64
    import re

    out: dict[str, str] = {}
    lib = re.search(r"<library_images>(.*?)</library_images>", text, flags=re.S)
    if lib is None:
        return out
    for name in re.findall(r"<init_from>\s*([^<\s]+)\s*</init_from>", lib.group(1)):
        img = (path.parent / name).resolve()
        if img.is_file():
            mime = "image/jpeg" if img.suffix.lower() in (".jpg", ".jpeg") else "image/png"
            out[name] = f"data:{mime};base64,{base64.b64encode(img.read_bytes()).decode()}"
        else:
            warnings.warn(f"texture {name} of {path} not found", UserWarning, stacklevel=4)
    return out


def _primitive_object(geom_obj: Any) -> Any | None:
    """The meshcat object of a primitive GeometryObject (coal shape), or None."""
    geom = geom_obj.geometry
    kind = type(geom).__name__
    material = _rgba_to_material(geom_obj.meshColor)
    if kind == "Cylinder":
        inner = mg.Cylinder(2.0 * float(geom.halfLength), float(geom.radius))
        return mg.Mesh(_TransformedGeometry(inner, _Y_TO_Z), material)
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
        return mg.Mesh(_TransformedGeometry(inner, _Y_TO_Z), material)
    return None


def _node_name(name: str) -> str:
    return name.replace("/", "_") or "geometry"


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
        obj = _mesh_object(geom_obj)
        if obj is None:
            obj = _primitive_object(geom_obj)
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


# ----------------------------------------------------------------------------- paths, markers


def sphere_object(radius: float, color: int) -> Any:
    """An opaque sphere of ``radius`` [m] and colour 0xRRGGBB."""
    return mg.Mesh(mg.Sphere(float(radius)), mg.MeshPhongMaterial(color=color))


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
        SceneNode(f"{prefix}/{k}", mg.Mesh(mg.Sphere(radius), material), _homogeneous(None, p))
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


# ----------------------------------------------------------------------------- surfaces


def _spec(surface: Any) -> Mapping[str, Any]:
    if isinstance(surface, Mapping):
        return surface
    describe = getattr(surface, "describe", None)
    if describe is None:
        raise InputError(f"surface {surface!r} has no describe(); cannot draw it")
    spec = describe()
    if not isinstance(spec, Mapping) or "type" not in spec:
        raise InputError(f"surface.describe() must return a dict with a 'type', got {spec!r}")
    return spec


def surface_nodes(surface: Any, center: npt.ArrayLike, size: float, up: npt.ArrayLike | None = None,
                  prefix: str = "surface") -> list[SceneNode]:
    """Semi-transparent geometry of a surface.

    Args:
        surface: A surface of :mod:`impactpb.surfaces` (anything with ``describe()``), or
            its ``describe()`` dict.
        center: Centre of the region of interest (the impacts, the tip trace) (3,) [m];
            infinite surfaces (planes, infinite cylinders) are drawn around it.
        size: Size of the region of interest [m]; a plane is drawn as a square slab of side
            ``size`` and thickness ``size / 50``.
        up: Preferred in-plane "up" direction for a plane slab (3,), e.g. ``-gravity``.
        prefix: Path prefix of the nodes.

    Returns:
        One node per drawn part (``{prefix}/0``, ``{prefix}/1``, ...).
    """
    c = np.asarray(center, dtype=float).reshape(3)
    if not (size > 0 and math.isfinite(size)):
        raise InputError(f"surface region size must be positive, got {size}")
    objs: list[tuple[Any, FloatArray, FloatArray]] = []
    _collect_surface(_spec(surface), c, float(size), up, objs, depth=0)
    return [
        SceneNode(f"{prefix}/{k}", obj, tf, _box_corners(tf, half))
        for k, (obj, tf, half) in enumerate(objs)
    ]


def _box_corners(tf: FloatArray, half: FloatArray) -> FloatArray:
    """The 8 corners of a box of half extents ``half`` placed at ``tf`` (8, 3) [m]."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return np.asarray((signs * half) @ tf[:3, :3].T + tf[:3, 3])


def _collect_surface(spec: Mapping[str, Any], center: FloatArray, size: float,
                     up: npt.ArrayLike | None, out: list[tuple[Any, FloatArray, FloatArray]],
                     depth: int) -> None:
    kind = str(spec.get("type", "")).lower()
    if depth > 32:
        raise InputError("surface description nested more than 32 levels deep")
    if kind in ("union", "intersection"):
        for part in spec.get("parts", []):
            _collect_surface(_spec(part), center, size, up, out, depth + 1)
        return
    if kind == "inverted":
        _collect_surface(_spec(spec["surface"]), center, size, up, out, depth + 1)
        return
    material = _surface_material()
    if kind == "plane":
        normal = _unit(spec["normal"], "plane.normal")
        point = np.asarray(spec["point"], dtype=float).reshape(3)
        foot = center - normal * float(normal @ (center - point))
        thickness = size / 50.0
        hint = None if up is None else np.asarray(up, dtype=float)
        rot = _frame_with_axis(normal, 2, hint=None if hint is None else np.cross(hint, normal))
        # The slab's free-space face lies on the plane; its body on the solid side (f < 0).
        tf = _homogeneous(rot, foot - normal * thickness / 2.0)
        out.append((mg.Mesh(mg.Box([size, size, thickness]), material), tf,
                    np.array([size, size, thickness]) / 2.0))
    elif kind == "sphere":
        tf = _homogeneous(None, spec["center"])
        radius = float(spec["radius"])
        out.append((mg.Mesh(mg.Sphere(radius), material), tf, np.full(3, radius)))
    elif kind == "box":
        half = np.asarray(spec["half_extents"], dtype=float).reshape(3)
        rot = np.asarray(spec.get("rotation") if spec.get("rotation") is not None else np.eye(3),
                         dtype=float)
        tf = _homogeneous(rot, spec["center"])
        out.append((mg.Mesh(mg.Box([float(x) for x in 2.0 * half]), material), tf, half))
    elif kind == "cylinder":
        axis = _unit(spec["axis"], "cylinder.axis")
        base = np.asarray(spec["center"], dtype=float).reshape(3)
        half_length = spec.get("half_length")
        if half_length is None:  # infinite: cut it around the region of interest
            mid = base + axis * float(axis @ (center - base))
            length = size
        else:
            mid, length = base, 2.0 * float(half_length)
        radius = float(spec["radius"])
        tf = _homogeneous(_frame_with_axis(axis, 1), mid)  # three.js cylinder axis is y
        out.append((mg.Mesh(mg.Cylinder(length, radius), material), tf,
                    np.array([radius, length / 2.0, radius])))
    elif kind in ("function", "from_function"):
        warnings.warn("a FromFunction surface has no geometry to draw; skipped in the 3D scene",
                      UserWarning, stacklevel=4)
    else:
        warnings.warn(f"surface type {kind!r} cannot be drawn; skipped", UserWarning,
                      stacklevel=4)


# ----------------------------------------------------------------------------- framing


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
        return _unit(fallback, "fallback")
    _, s, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    if s[1] <= 1e-9 * max(s[0], 1e-300):
        return _unit(fallback, "fallback")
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
    g = np.asarray(gravity, dtype=float).reshape(3)
    if np.linalg.norm(g) > 1e-12:
        rot = pin.Quaternion.FromTwoVectors(-g / np.linalg.norm(g), np.array([0.0, 0.0, 1.0]))
        r_vw = rot.toRotationMatrix()
    else:
        r_vw = np.eye(3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = (lo + hi) / 2.0
    radius = max(float(np.max(np.linalg.norm(pts - center, axis=1))), 0.05)
    root = _homogeneous(r_vw, -r_vw @ center)
    normal = plane_of_motion(pts if plane_points is None else plane_points,
                             fallback=r_vw.T @ np.array([0.0, -1.0, 0.0]))
    n_v = r_vw @ normal
    horizontal = n_v - np.array([0.0, 0.0, n_v[2]])
    if np.linalg.norm(horizontal) < 0.3:  # motion in a horizontal plane: look from aside
        horizontal = np.array([0.0, -1.0, 0.0])
    horizontal /= np.linalg.norm(horizontal)
    if horizontal[1] > 0 or (abs(horizontal[1]) < 1e-9 and horizontal[0] < 0):
        horizontal = -horizontal  # look along +y (x to the right) when there is a choice
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    rz = np.array([[math.cos(az), -math.sin(az), 0.0], [math.sin(az), math.cos(az), 0.0],
                   [0.0, 0.0, 1.0]])
    direction = math.cos(el) * (rz @ horizontal) + math.sin(el) * np.array([0.0, 0.0, 1.0])
    distance = 1.3 * radius / math.tan(math.radians(fov_deg) / 2.0)
    heights = (pts - center) @ r_vw[2]
    base_height = float((np.zeros(3) - center) @ r_vw[2])
    return SceneFrame(
        root=root,
        center=center,
        radius=radius,
        camera_position=direction * distance,
        floor_height=float(heights.min() - 0.02 * radius),
        show_floor=bool(base_height <= heights.min() + 0.1 * radius),
        plane_normal=normal,
    )


def poses_to_tracks(placements: FloatArray) -> tuple[list[list[float]], list[list[float]]]:
    """Positions and three.js quaternions ``[x, y, z, w]`` of (F, 4, 4) placements.

    Consecutive quaternions are kept on the same hemisphere so interpolation is smooth.
    """
    positions: list[list[float]] = []
    quats: list[list[float]] = []
    prev: FloatArray | None = None
    for m in placements:
        qv = np.asarray(pin.Quaternion(np.ascontiguousarray(m[:3, :3])).coeffs(), dtype=float)
        if prev is not None and float(qv @ prev) < 0:
            qv = -qv
        prev = qv
        positions.append([float(x) for x in m[:3, 3]])
        quats.append([float(x) for x in qv])
    return positions, quats


def sample_motion(t: npt.ArrayLike, q: npt.ArrayLike, fps: float) -> tuple[FloatArray, FloatArray]:
    """Joint positions at frame times ``t0 + k / fps`` by linear interpolation.

    Args:
        t: Sample times (N,) [s], non-decreasing.
        q: Joint positions (N, n) [rad] or a batch (B, N, n).
        fps: Frames per second of simulated time [1/s].

    Returns:
        ``(t_frames (F,), q_frames (F, n) or (B, F, n))`` with ``F = floor(duration * fps) + 1``.
    """
    ts = np.asarray(t, dtype=float)
    qs = np.asarray(q, dtype=float)
    n_frames = int(math.floor((ts[-1] - ts[0]) * fps + 1e-9)) + 1
    t_frames = ts[0] + np.arange(n_frames) / fps
    flat = qs.reshape(-1, ts.size, qs.shape[-1])
    out = np.empty((flat.shape[0], n_frames, qs.shape[-1]))
    for b in range(flat.shape[0]):
        for j in range(qs.shape[-1]):
            out[b, :, j] = np.interp(t_frames, ts, flat[b, :, j])
    return t_frames, (out[0] if qs.ndim == 2 else out)


def validate_motion(t: npt.ArrayLike, q: npt.ArrayLike, nq: int, name: str = "q",
                    allow_nan: bool = False) -> tuple[FloatArray, FloatArray]:
    """Check ``t (N,)`` and ``q (N, nq)`` or ``(B, N, nq)``; raise InputError otherwise.

    Args:
        t: Sample times [s], finite and non-decreasing.
        q: Joint positions [rad].
        nq: Number of joints.
        name: Name of ``q`` in error messages.
        allow_nan: Accept NaN rows (a trajectory marks the rows of a robot after its failure,
            or the desired motion of a passive run, with NaN); infinities are never accepted.

    Returns:
        ``(t, q)`` as float arrays.
    """
    ts = np.asarray(t, dtype=float)
    qs = np.asarray(q, dtype=float)
    if ts.ndim != 1 or ts.size < 1:
        raise InputError(f"t: expected a 1-D array of sample times, got shape {ts.shape}")
    if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) < 0):
        raise InputError("t: sample times must be finite and non-decreasing")
    if qs.ndim not in (2, 3) or qs.shape[-2] != ts.size or qs.shape[-1] != nq:
        raise InputError(
            f"{name}: expected shape ({ts.size}, {nq}) or (B, {ts.size}, {nq}) for "
            f"{ts.size} samples of a {nq}-joint robot, got {qs.shape}"
        )
    bad = ~np.isfinite(qs)
    if np.any(bad) and not (allow_nan and not np.any(np.isinf(qs))):
        raise InputError(f"{name}: contains NaN or infinite values")
    return ts, qs


def fill_gaps(q: FloatArray) -> FloatArray:
    """Rows with NaN replaced by the previous finite row (the first finite one at the start).

    Args:
        q: (N, n) joint positions with NaN rows.

    Returns:
        (N, n) finite copy.

    Raises:
        InputError: If no row is finite.
    """
    ok = np.all(np.isfinite(q), axis=1)
    if np.all(ok):
        return q
    if not np.any(ok):
        raise InputError("q: no finite joint positions to show")
    idx = np.where(ok, np.arange(len(q)), 0)
    np.maximum.accumulate(idx, out=idx)
    idx[: int(np.argmax(ok))] = int(np.argmax(ok))
    return np.asarray(q[idx])


def finite_rows(x: FloatArray) -> FloatArray:
    """Rows of a 2-D array without NaN (the padding of per-robot impact arrays)."""
    return x[np.all(np.isfinite(x), axis=-1)] if x.size else x


def stack_points(parts: Sequence[FloatArray]) -> FloatArray:
    """Concatenate point arrays (P_i, 3)."""
    parts = [p for p in parts if p.size]
    return np.concatenate(parts, axis=0) if parts else np.zeros((0, 3))
