"""The visual geometry of a URDF arm (its meshes), built when it is first used.

Only the 3D scene and the live viewer draw it; a simulation never does. Loading the meshes
is most of the time it takes to load a catalogue arm, so :func:`~impactpb.robot.urdf.
load_urdf` only checks that every mesh file can be found (a missing one is warned about at
once, naming the file and every package dir searched) and keeps a :class:`VisualGeometry`
that builds the ``pin.GeometryModel`` on request; ``Robot.visual_model`` asks for it on
first access.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pinocchio as pin

from impactpb.robot.locking import reduction

__all__ = ["VisualGeometry", "mesh_warning", "missing_meshes"]


@dataclass(frozen=True)
class VisualGeometry:
    """How to build the visual geometry of one loaded URDF.

    Attributes:
        xml: The converted URDF text the model was built from (absolute mesh paths).
        package_dirs: Folders searched for ``package://`` meshes.
        missing: Why the meshes cannot all be loaded (a file not found), or None.
        locked_joints: The joints the model was reduced by, ``{name: value}`` [rad]/[m].
    """

    xml: str
    package_dirs: tuple[str, ...]
    missing: str | None = None
    locked_joints: Mapping[str, float] = field(default_factory=dict)

    def build(self) -> tuple[pin.GeometryModel | None, str | None]:
        """The visual ``pin.GeometryModel`` (of the reduced model) and None, or None and why.

        The full model is rebuilt from :attr:`xml` (milliseconds), its visuals loaded, and
        reduced by the same locked joints as the model, so the geometry objects' parents are
        the model's own.
        """
        try:
            model = pin.buildModelFromXML(self.xml)
            visual = pin.buildGeomFromUrdfString(
                model, self.xml, pin.GeometryType.VISUAL, package_dirs=list(self.package_dirs)
            )
            if self.locked_joints:
                ids, q_ref = reduction(model, self.locked_joints)
                _, visual = pin.buildReducedModel(model, visual, ids, q_ref)
        except (ValueError, RuntimeError, OSError) as err:
            return None, self.missing or str(err)
        return visual, None


def visual_geometry(
    root: ET.Element, xml: str, package_dirs: Sequence[str], path: Path,
    locked_joints: Mapping[str, float],
) -> VisualGeometry:
    """The :class:`VisualGeometry` of a loaded URDF; warns now about a mesh not found.

    Args:
        root: The URDF's (converted, absolutised) XML tree.
        xml: Its text.
        package_dirs: Folders searched for ``package://`` meshes.
        path: The URDF file, for the warning.
        locked_joints: The joints the model was reduced by.
    """
    missing = missing_meshes(root, package_dirs)
    message = None
    if missing:
        message = mesh_warning(path, missing, package_dirs)
        warnings.warn(message, UserWarning, stacklevel=4)
    return VisualGeometry(xml, tuple(package_dirs), message, dict(locked_joints))


def _mesh_found(filename: str, dirs: Sequence[str]) -> bool:
    """Whether a (absolutised) mesh file name resolves to an existing file."""
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        return any((Path(d) / rest).is_file() for d in dirs)
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    return "://" in filename or Path(filename).is_file()  # other schemes: not checked


def missing_meshes(root: ET.Element, dirs: Sequence[str]) -> list[str]:
    """The mesh file names of the (absolutised) URDF that no package dir resolves, in order.

    ``package://<pkg>/<path>`` is looked up as ``<dir>/<pkg>/<path>`` in each package dir
    (as Pinocchio does); a plain path must exist.
    """
    out: list[str] = []
    for mesh in root.iter("mesh"):
        filename = str(mesh.get("filename") or "")
        if filename and filename not in out and not _mesh_found(filename, dirs):
            out.append(filename)
    return out


def mesh_warning(path: Path, missing: Sequence[str], dirs: Sequence[str]) -> str:
    """The warning for missing mesh files: the first files, the count and the dirs searched."""
    shown = ", ".join(missing[:3]) + (f" (and {len(missing) - 3} more)" if len(missing) > 3
                                      else "")
    searched = ", ".join(dirs) if dirs else "none"
    return (f"{path.name}: mesh file {shown} not found; package dirs searched: {searched} "
            "(robot.package_dirs); the arm has no visual geometry and the 3D scene draws "
            "it as a skeleton of spheres")
