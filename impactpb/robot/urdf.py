"""Load a URDF into Pinocchio models, checking it is a physically valid fixed-base arm.

The file is parsed and validated first (:mod:`impactpb.robot.urdf_xml`,
:mod:`impactpb.robot.urdf_validation`, :mod:`impactpb.robot.urdf_inertia`), so every problem
surfaces as a :class:`~impactpb.errors.URDFError` naming the link or joint at fault, and
only then is the Pinocchio model built from the (possibly converted) XML. Rules applied:

- ``floating`` and ``planar`` joints are rejected: impactpb handles fixed-base arms whose
  configuration and velocity have the same size (``nq == nv``).
- ``continuous`` joints are converted to unlimited ``revolute`` joints. The dynamics are
  identical; only the configuration changes from Pinocchio's (cos θ, sin θ) pair to the
  angle θ itself, which is what a joint-space controller and reference need.
- A revolute/prismatic joint with ``lower == upper`` (the URDF default ``0 0`` that many
  exporters leave in place) is taken as *unlimited*: its limits become ±inf.
- Link inertias must be physically valid (see :mod:`impactpb.robot.urdf_inertia`).
- Mimic joints are refused unless locked (:mod:`impactpb.robot.locking`): Pinocchio would
  load them as independent joints, which is not the arm the URDF describes.
- ``<dynamics damping>`` is read into ``model.damping`` (the default of ``Robot.damping``);
  ``<dynamics friction>`` (Coulomb) is read into ``model.friction`` (``Robot.urdf_friction``)
  but not modelled. URDF has no armature: ``model.armature`` is zero.
- The meshes are loaded only when the visual geometry is first asked for
  (:mod:`impactpb.robot.visual_geometry`). A mesh file that cannot be found (``package://``
  resolved against the package dirs) is warned about at load, naming the file and every
  package dir searched, and leaves ``visual_model`` None (the scene would otherwise silently
  draw the arm as a skeleton of spheres).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from impactpb.errors import URDFError
from impactpb.robot.frames import ExtraFrames, add_frames
from impactpb.robot.locking import LockedJoints, lock_joints
from impactpb.robot.urdf_validation import validate
from impactpb.robot.urdf_xml import parse
from impactpb.robot.visual_geometry import VisualGeometry, visual_geometry


@dataclass(frozen=True)
class LoadedURDF:
    """The models built from one URDF file.

    Attributes:
        model: The (reduced) kinematic/dynamic model.
        visual: How to build the visual geometry (meshes are loaded on request), or None
            when it was not requested.
        robot_name: The ``<robot name=...>`` attribute.
        converted_joints: Names of ``continuous`` joints converted to unlimited revolute.
        unlimited_joints: Names of joints whose limits were set to ±inf (converted joints and
            ``lower == upper`` placeholders).
        locked_joints: The joints locked, with the value [rad] or [m] they are locked at.
        package_dirs: The folders searched for ``package://`` meshes.
    """

    model: pin.Model
    visual: VisualGeometry | None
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


def _package_dirs(urdf_path: Path, package_dirs: Sequence[str | Path] | None) -> tuple[str, ...]:
    """The folders searched for meshes: the given ones, else :func:`default_package_dirs`."""
    if package_dirs is None:
        return default_package_dirs(urdf_path)
    return tuple(str(Path(d)) for d in package_dirs)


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
        visual: Keep a :class:`~impactpb.robot.visual_geometry.VisualGeometry` that builds
            the visual GeometryModel on request (checking now that every mesh file exists);
            False: none.

    Returns:
        The models and what was converted.

    Raises:
        URDFError: The file is missing, is not XML, is not a valid URDF tree, describes
            something other than a fixed-base arm of revolute/prismatic joints, has a
            physically invalid link inertia, or a locked joint/extra frame is wrong.
    """
    urdf_path = Path(path).expanduser().resolve()
    root = parse(urdf_path)
    robot_name, placeholder_limits = validate(urdf_path, root)
    converted = _convert_continuous(root)
    _absolutise_mesh_paths(root, urdf_path.parent)
    xml = ET.tostring(root, encoding="unicode")

    model = _build_model(urdf_path, xml)
    unlimited = tuple(converted) + tuple(placeholder_limits)
    _make_unlimited(model, unlimited)
    dirs = _package_dirs(urdf_path, package_dirs)
    model, locked = lock_joints(urdf_path, model, locked_joints)
    _refuse_free_mimic_joints(urdf_path, root, model)
    if extra_frames:
        add_frames(urdf_path, model, extra_frames)

    return LoadedURDF(
        model=model,
        visual=visual_geometry(root, xml, dirs, urdf_path, locked) if visual else None,
        robot_name=robot_name,
        converted_joints=tuple(converted),
        unlimited_joints=unlimited,
        locked_joints=locked,
        package_dirs=dirs,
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


def _refuse_free_mimic_joints(path: Path, root: ET.Element, model: pin.Model) -> None:
    """Refuse a ``<mimic>`` joint left free: Pinocchio would move it independently.

    Raises:
        URDFError: Naming the joint, the joint it mimics and the fix (lock it).
    """
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        name = str(joint.get("name"))
        if mimic is None or not model.existJointName(name):
            continue
        raise URDFError(path, (
            f"joint {name} mimics joint {mimic.get('joint')} (<mimic>), which impactpb does "
            f"not model: it would move as an independent joint; lock it "
            f"(robot.locked_joints: [{name}])"))


def _absolutise_mesh_paths(root: ET.Element, folder: Path) -> None:
    """Make relative mesh file names absolute, since the model is built from a string."""
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename")
        if not filename or "://" in filename or Path(filename).is_absolute():
            continue
        mesh.set("filename", str((folder / filename).resolve()))


# --------------------------------------------------------------------------------------------
# Building the Pinocchio models
# --------------------------------------------------------------------------------------------


def _build_model(path: Path, xml: str) -> pin.Model:
    """The kinematic/dynamic model of the validated XML."""
    try:
        return pin.buildModelFromXML(xml)
    except (ValueError, RuntimeError) as err:  # urdfdom's own checks, as a last resort
        raise URDFError(path, f"Pinocchio cannot build the model: {err}") from err


def _make_unlimited(model: pin.Model, joint_names: Sequence[str]) -> None:
    """Set the position limits of these joints to ±inf (in place)."""
    for joint_name in joint_names:
        idx_q = model.joints[model.getJointId(joint_name)].idx_q
        model.lowerPositionLimit[idx_q] = -np.inf
        model.upperPositionLimit[idx_q] = np.inf
