"""Load a URDF into Pinocchio models, checking it is a physically valid fixed-base arm.

Neither Pinocchio nor yourdfpy rejects a negative mass or an impossible inertia, and
urdfdom reports structural mistakes as a bare ``ValueError`` (plus text on stderr). This
module parses the file with :mod:`xml.etree.ElementTree` first, so every problem surfaces
as a :class:`~impactpb.errors.URDFError` naming the link or joint at fault, and only then
builds the Pinocchio model from the (possibly converted) XML.

Rules applied (all documented in :func:`load_urdf`):

- ``floating`` and ``planar`` joints are rejected: impactpb handles fixed-base arms whose
  configuration and velocity have the same size (``nq == nv``).
- ``continuous`` joints are converted to unlimited ``revolute`` joints. The dynamics are
  identical; only the configuration changes from Pinocchio's (cos θ, sin θ) pair to the
  angle θ itself, which is what a joint-space controller and reference need.
- A revolute/prismatic joint with ``lower == upper`` (the URDF default ``0 0`` that many
  exporters leave in place) is taken as *unlimited*: its limits become ±inf.
- A link's ``<inertial>`` must have mass > 0, or mass = 0 together with a zero inertia
  tensor (a massless marker link such as UR's ``tool0``). The rotational inertia must be
  positive semi-definite and satisfy the triangle inequality of principal moments
  (I1 + I2 ≥ I3). Singular but valid inertias (point masses, thin rods) are accepted: some
  shipped arms use them, and a truly degenerate arm is caught later by the mass-matrix check
  of :class:`impactpb.robot.Robot`.
- Mimic joints are loaded as independent joints (Pinocchio's default); lock them if needed.
- ``<dynamics damping>`` is read into ``model.damping`` (the default of ``Robot.damping``);
  ``<dynamics friction>`` (Coulomb) is read into ``model.friction`` (``Robot.urdf_friction``)
  but not modelled. URDF has no armature: ``model.armature`` is zero.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from impactpb.errors import URDFError

MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")
"""URDF joint types impactpb can simulate (one degree of freedom, nq == nv after loading)."""

_KNOWN_JOINT_TYPES = (*MOVABLE_JOINT_TYPES, "fixed", "floating", "planar")
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_INERTIA_REL_TOL = 1e-6  # relative slack on PSD and triangle checks (rounded CAD exports)

LockedJoints = Sequence[str] | Mapping[str, float]
"""Joint names to lock at the neutral value, or a mapping name → value [rad] or [m]."""

ExtraFrames = Mapping[str, tuple[str, Sequence[float]]]
"""Operational frames to add: ``{name: (parent_frame, (x, y, z) in the parent frame [m])}``."""


@dataclass(frozen=True)
class LoadedURDF:
    """The models built from one URDF file.

    Attributes:
        model: The (reduced) kinematic/dynamic model.
        visual_model: Visual geometry, or None when it could not be built.
        visual_error: Why the visual geometry is None (e.g. a mesh not found), else None.
        robot_name: The ``<robot name=...>`` attribute.
        converted_joints: Names of ``continuous`` joints converted to unlimited revolute.
        unlimited_joints: Names of joints whose limits were set to ±inf (converted joints and
            ``lower == upper`` placeholders).
        locked_joints: The joints locked, with the value [rad] or [m] they are locked at.
        package_dirs: The folders searched for ``package://`` meshes.
    """

    model: pin.Model
    visual_model: pin.GeometryModel | None
    visual_error: str | None
    robot_name: str
    converted_joints: tuple[str, ...]
    unlimited_joints: tuple[str, ...]
    locked_joints: Mapping[str, float]
    package_dirs: tuple[str, ...]


def default_package_dirs(urdf_path: Path) -> tuple[str, ...]:
    """Folders searched for ``package://`` meshes when the caller gives none.

    The URDF's folder and its two parents, which covers the usual
    ``<pkg>/urdf/robot.urdf`` with ``package://<pkg>/meshes/...`` layout.

    Args:
        urdf_path: The URDF file.

    Returns:
        Existing folders, nearest first, without duplicates.
    """
    folder = urdf_path.resolve().parent
    dirs: list[str] = []
    for candidate in (folder, folder.parent, folder.parent.parent):
        text = str(candidate)
        if candidate.is_dir() and text not in dirs:
            dirs.append(text)
    return tuple(dirs)


def movable_frame_names(model: pin.Model) -> tuple[str, ...]:
    """Names of the frames that move with at least one joint (candidates for a tip frame).

    Args:
        model: A Pinocchio model.

    Returns:
        Frame names in model order, without duplicates.
    """
    names: list[str] = []
    for frame in model.frames:
        if frame.parentJoint > 0 and frame.name not in names:
            names.append(frame.name)
    return tuple(names)


_FRAME_TYPE_PREFERENCE = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.JOINT,
)


def find_frame(model: pin.Model, name: str) -> int | None:
    """Index of the frame called ``name``, or None.

    A URDF may give a joint and a link the same name (Pinocchio's ``getFrameId`` then raises);
    the link (BODY) frame is preferred, then OP_FRAME, FIXED_JOINT and JOINT frames.

    Args:
        model: A Pinocchio model.
        name: Frame name.

    Returns:
        The frame index, or None if no frame has this name.
    """
    matches = [i for i, frame in enumerate(model.frames) if frame.name == name]
    if not matches:
        return None

    def rank(index: int) -> int:
        ftype = model.frames[index].type
        return _FRAME_TYPE_PREFERENCE.index(ftype) if ftype in _FRAME_TYPE_PREFERENCE else 99

    return min(matches, key=rank)


def load_urdf(
    path: str | Path,
    package_dirs: Sequence[str | Path] | None = None,
    locked_joints: LockedJoints | None = None,
    extra_frames: ExtraFrames | None = None,
    visual: bool = True,
) -> LoadedURDF:
    """Parse, validate and build a URDF arm (see the module docstring for the rules).

    Args:
        path: The URDF file.
        package_dirs: Folders searched for ``package://`` meshes; default
            :func:`default_package_dirs`.
        locked_joints: Joints to remove with ``pin.buildReducedModel``: a list of names
            (locked at the neutral value 0) or a mapping name → value [rad] or [m].
        extra_frames: Operational frames to add after locking,
            ``{name: (parent_frame, (x, y, z) [m] in the parent frame)}``.
        visual: Build the visual GeometryModel (loads meshes). When False, or when the
            geometry cannot be built, ``visual_model`` is None.

    Returns:
        The models and what was converted.

    Raises:
        URDFError: The file is missing, is not XML, is not a valid URDF tree, describes
            something other than a fixed-base arm of revolute/prismatic joints, has a
            physically invalid link inertia, or a locked joint/extra frame is wrong.
    """
    urdf_path = Path(path).expanduser().resolve()
    root = _parse(urdf_path)
    robot_name, placeholder_limits = _validate(urdf_path, root)
    converted = _convert_continuous(root)
    _absolutise_mesh_paths(root, urdf_path.parent)
    xml = ET.tostring(root, encoding="unicode")

    try:
        model = pin.buildModelFromXML(xml)
    except (ValueError, RuntimeError) as err:  # urdfdom's own checks, as a last resort
        raise URDFError(urdf_path, f"Pinocchio cannot build the model: {err}") from err

    unlimited = tuple(converted) + tuple(placeholder_limits)
    for joint_name in unlimited:
        idx_q = model.joints[model.getJointId(joint_name)].idx_q
        model.lowerPositionLimit[idx_q] = -np.inf
        model.upperPositionLimit[idx_q] = np.inf

    dirs = (
        default_package_dirs(urdf_path)
        if package_dirs is None
        else tuple(str(Path(d)) for d in package_dirs)
    )
    visual_model: pin.GeometryModel | None = None
    visual_error: str | None = None
    if visual:
        try:
            visual_model = pin.buildGeomFromUrdfString(
                model, xml, pin.GeometryType.VISUAL, package_dirs=list(dirs)
            )
        except (ValueError, RuntimeError, OSError) as err:
            visual_error = str(err)
    else:
        visual_error = "visual geometry not requested"

    model, visual_model, locked = _lock(urdf_path, model, visual_model, locked_joints)
    if extra_frames:
        _add_frames(urdf_path, model, extra_frames)

    return LoadedURDF(
        model=model,
        visual_model=visual_model,
        visual_error=visual_error,
        robot_name=robot_name,
        converted_joints=tuple(converted),
        unlimited_joints=unlimited,
        locked_joints=locked,
        package_dirs=dirs,
    )


# --------------------------------------------------------------------------------------------
# Parsing and validation
# --------------------------------------------------------------------------------------------


def _parse(path: Path) -> ET.Element:
    """Read and parse the file, turning I/O and XML errors into URDFError."""
    if not path.exists():
        raise URDFError(path, "file not found")
    if not path.is_file():
        raise URDFError(path, "not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise URDFError(path, f"cannot read the file: {err}") from err
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        line, column = err.position
        reason = re.sub(r":\s*line \d+, column \d+$", "", str(err))
        where = f"line {line}, column {column + 1}"
        raise URDFError(path, f"malformed XML at {where}: {reason}") from err
    if root.tag != "robot":
        raise URDFError(path, f"root element is <{root.tag}>, expected <robot>")
    return root


def _floats(path: Path, where: str, text: str | None, count: int, default: str) -> list[float]:
    """Parse ``count`` whitespace-separated finite numbers (URDF ``xyz``/``rpy`` style)."""
    raw = default if text is None else text
    try:
        values = [float(token) for token in raw.split()]
    except ValueError as err:
        raise URDFError(path, f"{where}: expected {count} numbers, got {raw!r}") from err
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise URDFError(path, f"{where}: expected {count} finite numbers, got {raw!r}")
    return values


def _float_attr(path: Path, where: str, element: ET.Element, key: str) -> float:
    """A required finite float attribute."""
    raw = element.get(key)
    if raw is None:
        raise URDFError(path, f"{where}: missing attribute {key!r}")
    try:
        value = float(raw)
    except ValueError as err:
        raise URDFError(path, f"{where}: {key}={raw!r} is not a number") from err
    if not math.isfinite(value):
        raise URDFError(path, f"{where}: {key}={raw!r} is not finite")
    return value


def _validate(path: Path, root: ET.Element) -> tuple[str, list[str]]:
    """Check the URDF tree and the link inertias.

    Returns:
        The robot name and the names of movable joints whose limits are ``lower == upper``
        placeholders (to be made unlimited).
    """
    robot_name = root.get("name", "").strip()
    if not robot_name:
        raise URDFError(path, "<robot> has no name attribute (urdfdom requires one)")

    links: list[str] = []
    for link in root.findall("link"):
        name = link.get("name", "").strip()
        if not name:
            raise URDFError(path, "a <link> has no name")
        if name in links:
            raise URDFError(path, f"link {name!r} is defined twice")
        links.append(name)
        inertial = link.find("inertial")
        if inertial is not None:
            _check_inertial(path, name, inertial)
    if not links:
        raise URDFError(path, "no <link> elements")

    link_set = set(links)
    joint_names: set[str] = set()
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    placeholders: list[str] = []
    for joint in root.findall("joint"):
        name = joint.get("name", "").strip()
        if not name:
            raise URDFError(path, "a <joint> has no name")
        if name in joint_names:
            raise URDFError(path, f"joint {name!r} is defined twice")
        joint_names.add(name)
        jtype = joint.get("type", "")
        if jtype not in _KNOWN_JOINT_TYPES:
            raise URDFError(
                path,
                f"joint {name!r} has type {jtype!r}; expected one of "
                + ", ".join(_KNOWN_JOINT_TYPES),
            )
        if jtype in ("floating", "planar"):
            raise URDFError(
                path,
                f"joint {name!r} is {jtype}: impactpb simulates fixed-base arms whose joints are "
                "revolute, continuous or prismatic (nq == nv); a free-floating or planar base "
                "is not supported",
            )
        ends = {}
        for tag in ("parent", "child"):
            element = joint.find(tag)
            link_name = None if element is None else element.get("link")
            if not link_name:
                raise URDFError(path, f"joint {name!r} has no <{tag} link=...>")
            if link_name not in link_set:
                raise URDFError(path, f"joint {name!r}: {tag} link {link_name!r} is not defined")
            ends[tag] = link_name
        if ends["child"] in parent_of:
            raise URDFError(
                path,
                f"link {ends['child']!r} is the child of two joints "
                f"({parent_of[ends['child']]!r} and {name!r}); a URDF must be a tree",
            )
        parent_of[ends["child"]] = name
        children.setdefault(ends["parent"], []).append(ends["child"])

        origin = joint.find("origin")
        if origin is not None:
            _floats(path, f"joint {name!r} <origin xyz>", origin.get("xyz"), 3, "0 0 0")
            _floats(path, f"joint {name!r} <origin rpy>", origin.get("rpy"), 3, "0 0 0")
        if jtype in MOVABLE_JOINT_TYPES:
            axis_el = joint.find("axis")
            axis = _floats(
                path,
                f"joint {name!r} <axis xyz>",
                None if axis_el is None else axis_el.get("xyz"),
                3,
                "1 0 0",
            )
            if math.hypot(*axis) < 1e-12:
                raise URDFError(path, f"joint {name!r} has a zero axis")
        if jtype in ("revolute", "prismatic"):
            limit = joint.find("limit")
            if limit is None:
                raise URDFError(
                    path, f"joint {name!r} is {jtype} but has no <limit> (URDF requires one)"
                )
            where = f"joint {name!r} <limit>"
            lower = _float_attr(path, where, limit, "lower") if "lower" in limit.attrib else 0.0
            upper = _float_attr(path, where, limit, "upper") if "upper" in limit.attrib else 0.0
            for key in ("effort", "velocity"):
                if _float_attr(path, where, limit, key) < 0:
                    raise URDFError(path, f"{where}: {key} must be >= 0")
            if lower > upper:
                raise URDFError(path, f"{where}: lower = {lower} > upper = {upper}")
            if lower == upper:
                placeholders.append(name)

    roots = [link for link in links if link not in parent_of]
    if len(roots) != 1:
        what = "no root link (the joints form a loop)" if not roots else f"roots {roots}"
        raise URDFError(path, f"the links must form one tree with a single root; found {what}")
    reached = {roots[0]}
    stack = [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in reached:
                reached.add(child)
                stack.append(child)
    if len(reached) != len(links):
        loose = sorted(link_set - reached)
        raise URDFError(path, f"links {loose} are not connected to the root (a joint loop?)")
    return robot_name, placeholders


def _check_inertial(path: Path, link: str, inertial: ET.Element) -> None:
    """Mass > 0 (or a massless link), PSD rotational inertia obeying the triangle inequality."""
    where = f"link {link!r} <inertial>"
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise URDFError(path, f"{where} has no <mass value=...>")
    mass = _float_attr(path, f"{where} <mass>", mass_el, "value")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise URDFError(path, f"{where} has no <inertia>")
    ixx, ixy, ixz, iyy, iyz, izz = (
        _float_attr(path, f"{where} <inertia>", inertia_el, key) for key in _INERTIA_KEYS
    )
    origin = inertial.find("origin")
    if origin is not None:
        _floats(path, f"{where} <origin xyz>", origin.get("xyz"), 3, "0 0 0")
        _floats(path, f"{where} <origin rpy>", origin.get("rpy"), 3, "0 0 0")
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if mass < 0:
        raise URDFError(path, f"link {link!r} has a negative mass {mass} kg (expected > 0)")
    if mass == 0:
        if np.any(inertia != 0):
            raise URDFError(
                path,
                f"link {link!r} has zero mass but a non-zero inertia: a link with <inertial> "
                "needs mass > 0 (a massless marker link needs a zero inertia or no <inertial>)",
            )
        return
    moments = np.linalg.eigvalsh(inertia)
    tol = _INERTIA_REL_TOL * max(float(np.max(np.abs(moments))), 1e-300)
    principal = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        raise URDFError(
            path,
            f"link {link!r} has a rotational inertia that is not positive definite: "
            f"principal moments ({principal}) kg·m²",
        )
    if moments[0] + moments[1] < moments[2] - tol:
        raise URDFError(
            path,
            f"link {link!r} has a physically impossible inertia: principal moments "
            f"({principal}) kg·m² violate the triangle inequality I1 + I2 >= I3",
        )


# --------------------------------------------------------------------------------------------
# Conversions applied to the XML before Pinocchio sees it
# --------------------------------------------------------------------------------------------


def _convert_continuous(root: ET.Element) -> list[str]:
    """Turn every ``continuous`` joint into a revolute joint (limits set to ±inf later)."""
    converted: list[str] = []
    for joint in root.findall("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        limit.set("lower", "0")
        limit.set("upper", "0")
        limit.set("effort", limit.get("effort", "0"))
        limit.set("velocity", limit.get("velocity", "0"))
        converted.append(str(joint.get("name")))
    return converted


def _absolutise_mesh_paths(root: ET.Element, folder: Path) -> None:
    """Make relative mesh file names absolute, since the model is built from a string."""
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename")
        if not filename or "://" in filename or Path(filename).is_absolute():
            continue
        mesh.set("filename", str((folder / filename).resolve()))


# --------------------------------------------------------------------------------------------
# Model surgery: locking joints, adding frames
# --------------------------------------------------------------------------------------------


def _lock(
    path: Path,
    model: pin.Model,
    visual_model: pin.GeometryModel | None,
    locked_joints: LockedJoints | None,
) -> tuple[pin.Model, pin.GeometryModel | None, dict[str, float]]:
    """Lock joints with ``pin.buildReducedModel`` at a given or the neutral value."""
    if not locked_joints:
        return model, visual_model, {}
    if isinstance(locked_joints, str):
        raise URDFError(
            path, f"locked_joints: expected a list of joint names, got the string {locked_joints!r}"
        )
    movable = [model.names[i] for i in range(1, model.njoints)]
    neutral = pin.neutral(model)
    if isinstance(locked_joints, Mapping):
        requested: dict[str, Any] = dict(locked_joints)
    else:
        requested = dict.fromkeys(locked_joints)
    values: dict[str, float] = {}
    q_ref = neutral.copy()
    for name, raw in requested.items():
        if name not in movable:
            raise URDFError(
                path,
                f"locked_joints: unknown joint {name!r}; movable joints: {', '.join(movable)}",
            )
        joint = model.joints[model.getJointId(name)]
        if raw is None:
            value = float(neutral[joint.idx_q])
        else:
            try:
                value = float(raw)
            except (TypeError, ValueError) as err:
                raise URDFError(
                    path, f"locked_joints.{name}: expected a number, got {raw!r}"
                ) from err
        lower = float(model.lowerPositionLimit[joint.idx_q])
        upper = float(model.upperPositionLimit[joint.idx_q])
        if not math.isfinite(value) or not lower <= value <= upper:
            how = "its neutral value" if raw is None else "value"
            raise URDFError(
                path,
                f"locked_joints.{name}: {how} {value} is outside the joint limits "
                f"[{lower}, {upper}]; give a value inside them",
            )
        q_ref[joint.idx_q] = value
        values[name] = value
    if len(values) == len(movable):
        raise URDFError(path, "locked_joints: every joint is locked, nothing is left to move")
    ids = sorted(model.getJointId(name) for name in values)
    try:
        if visual_model is None:
            return pin.buildReducedModel(model, ids, q_ref), None, values
        reduced, reduced_visual = pin.buildReducedModel(model, visual_model, ids, q_ref)
    except (ValueError, RuntimeError) as err:
        # e.g. a joint and a link sharing one name make Pinocchio's frame lookup ambiguous
        raise URDFError(
            path, f"locked_joints: Pinocchio cannot lock {sorted(values)}: {err}"
        ) from err
    return reduced, reduced_visual, values


def _add_frames(path: Path, model: pin.Model, extra_frames: ExtraFrames) -> None:
    """Add operational frames given relative to existing frames."""
    for name, spec in extra_frames.items():
        try:
            parent, offset = spec
        except (TypeError, ValueError) as err:
            raise URDFError(
                path, f"extra_frames.{name}: expected (parent_frame, (x, y, z)), got {spec!r}"
            ) from err
        if find_frame(model, name) is not None:
            raise URDFError(path, f"extra_frames.{name}: a frame with this name already exists")
        parent_id = find_frame(model, parent)
        if parent_id is None:
            raise URDFError(path, f"extra_frames.{name}: unknown parent frame {parent!r}")
        try:
            xyz = np.asarray(offset, dtype=float)
        except (TypeError, ValueError):
            xyz = np.zeros(0)
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise URDFError(path, f"extra_frames.{name}: offset must be 3 finite numbers [m]")
        parent_frame = model.frames[parent_id]
        placement = parent_frame.placement * pin.SE3(np.eye(3), xyz)
        model.addFrame(
            pin.Frame(name, parent_frame.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        )
