"""Mesh files of a robot's visuals embedded in the meshcat scene (the page stays offline).

STL and OBJ files are embedded with the colour of the URDF material; Collada (DAE) files
keep their own materials (the UR5's grey and blue) unless the URDF overrides them, and
their texture images are inlined as data URLs.
"""

from __future__ import annotations

import base64
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import umsgpack

from impactpb.viz.scene.shapes import TransformedGeometry, rgba_to_material
from impactpb.viz.scene.transforms import homogeneous

with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg

FloatArray = npt.NDArray[np.float64]

__all__ = ["mesh_object"]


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


def mesh_object(geom_obj: Any) -> Any | None:
    """The meshcat object of a mesh-file GeometryObject, or None if not a supported file.

    A missing file is skipped with a warning (None).
    """
    mesh_path = str(getattr(geom_obj, "meshPath", "") or "")
    suffix = Path(mesh_path).suffix.lower()
    if suffix not in (".stl", ".dae", ".obj"):
        return None
    path = Path(mesh_path)
    if not path.is_file():
        warnings.warn(f"mesh file {mesh_path} of {geom_obj.name} not found; skipped",
                      UserWarning, stacklevel=3)
        return None
    scale = homogeneous(np.diag(np.asarray(geom_obj.meshScale, dtype=float)))
    material = rgba_to_material(geom_obj.meshColor)
    if suffix == ".stl":
        ext = umsgpack.Ext(0x12, path.read_bytes())  # Uint8Array, as meshcat's StlMeshGeometry
        return mg.Mesh(TransformedGeometry(_MeshFileGeometry(ext, "stl"), scale), material)
    text = path.read_text(encoding="utf-8", errors="replace")
    if suffix == ".obj":
        return mg.Mesh(TransformedGeometry(_MeshFileGeometry(text, "obj"), scale), material)
    if bool(getattr(geom_obj, "overrideMaterial", False)):
        return mg.Mesh(TransformedGeometry(_MeshFileGeometry(text, "dae"), scale), material)
    return _MeshFileObject(text, _dae_textures(path, text), scale)


def _dae_textures(path: Path, text: str) -> dict[str, str]:
    """Texture images referenced by a Collada file, as data URLs (the page stays offline)."""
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
