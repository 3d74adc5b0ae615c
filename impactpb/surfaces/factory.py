"""The config form of a surface: :func:`make_surface`, the inverse of ``Surface.describe()``.

A spec is checked in order (a mapping, a known ``type``, no unknown key, every required key)
and then built by the builder of its type, each error naming its dotted config path.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from impactpb.errors import SurfaceError
from impactpb.surfaces.base import Surface
from impactpb.surfaces.box import Box
from impactpb.surfaces.combination import Combination, Intersection, SurfaceUnion
from impactpb.surfaces.cylinder import Cylinder
from impactpb.surfaces.inverted import Inverted
from impactpb.surfaces.plane import Plane
from impactpb.surfaces.sphere import Sphere

__all__ = ["make_surface"]

_SPEC_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # type: (required keys, optional keys)
    "plane": (("point", "normal"), ()),
    "sphere": (("center", "radius"), ()),
    "box": (("center", "half_extents"), ("rotation",)),
    "cylinder": (("center", "axis", "radius"), ("half_length",)),
    "union": (("parts",), ()),
    "intersection": (("parts",), ()),
    "inverted": (("surface",), ()),
}

_COMBINATIONS: dict[str, type[Combination]] = {
    "union": SurfaceUnion,
    "intersection": Intersection,
}


def make_surface(spec: Mapping[str, Any], path: str = "surface") -> Surface:
    """Build a surface from its config form (the inverse of ``describe()``).

    Examples: ``{"type": "plane", "point": [-0.2, 0, 0], "normal": [1, 0, 0]}``,
    ``{"type": "union", "parts": [{...}, {...}]}``, ``{"type": "inverted", "surface": {...}}``.
    Keys: plane ``point, normal``; sphere ``center, radius``; box ``center, half_extents,
    rotation (optional)``; cylinder ``center, axis, radius, half_length (optional, null =
    infinite)``; union/intersection ``parts``; inverted ``surface``. Lengths in [m].

    Args:
        spec: The mapping (e.g. loaded from YAML); unknown keys are errors.
        path: Dotted location of ``spec`` used in error messages (e.g. ``surface``).

    Returns:
        The surface.

    Raises:
        SurfaceError: A missing, unknown or invalid key, named by its dotted path
            (e.g. ``surface.parts[1].radius: expected a positive finite number, got -1.0``).
    """
    kind = _spec_type(spec, path)
    _check_keys(spec, kind, path)
    return _BUILDERS[kind](spec, path)


# --------------------------------------------------------------------------------------------
# checks


def _spec_type(spec: Any, path: str) -> str:
    """The ``type`` of a spec, checked to be one :func:`make_surface` can build.

    Raises:
        SurfaceError: ``spec`` is not a mapping, has no ``type``, or an unknown one (or
            ``function``, which wraps Python callables and has no config form).
    """
    if not isinstance(spec, Mapping):
        raise SurfaceError(f"{path}: expected a mapping with a 'type' key, got {spec!r}")
    if "type" not in spec:
        raise SurfaceError(f"{path}.type: missing (one of {', '.join(_SPEC_KEYS)})")
    kind = spec["type"]
    if kind == "function":
        raise SurfaceError(
            f"{path}.type: 'function' surfaces wrap Python callables and cannot be built from a "
            "config; construct impactpb.surfaces.FromFunction in code"
        )
    if not isinstance(kind, str) or kind not in _SPEC_KEYS:
        raise SurfaceError(f"{path}.type: expected one of {', '.join(_SPEC_KEYS)}, got {kind!r}")
    return kind


def _check_keys(spec: Mapping[str, Any], kind: str, path: str) -> None:
    """Reject unknown keys (in the spec's order), then missing required ones.

    Raises:
        SurfaceError: The first unknown or missing key, named by its dotted path.
    """
    required, optional = _SPEC_KEYS[kind]
    for key in spec:
        if key != "type" and key not in required and key not in optional:
            allowed = ", ".join(("type",) + required + optional)
            raise SurfaceError(
                f"{path}.{key}: unknown key for a {kind} surface (allowed: {allowed})"
            )
    for key in required:
        if key not in spec:
            raise SurfaceError(f"{path}.{key}: missing (required for a {kind} surface)")


# --------------------------------------------------------------------------------------------
# builders: each validates its values with the dotted path of the spec in the messages


def _build_plane(spec: Mapping[str, Any], path: str) -> Surface:
    """A :class:`Plane` from ``point, normal``."""
    plane = Plane.__new__(Plane)
    plane._setup(spec["point"], spec["normal"], where=path)
    return plane


def _build_sphere(spec: Mapping[str, Any], path: str) -> Surface:
    """A :class:`Sphere` from ``center, radius``."""
    sphere = Sphere.__new__(Sphere)
    sphere._setup(spec["center"], spec["radius"], where=path)
    return sphere


def _build_box(spec: Mapping[str, Any], path: str) -> Surface:
    """A :class:`Box` from ``center, half_extents`` and the optional ``rotation``."""
    box = Box.__new__(Box)
    box._setup(spec["center"], spec["half_extents"], spec.get("rotation"), where=path)
    return box


def _build_cylinder(spec: Mapping[str, Any], path: str) -> Surface:
    """A :class:`Cylinder` from ``center, axis, radius`` and the optional ``half_length``."""
    cyl = Cylinder.__new__(Cylinder)
    cyl._setup(spec["center"], spec["axis"], spec["radius"], spec.get("half_length"), where=path)
    return cyl


def _build_inverted(spec: Mapping[str, Any], path: str) -> Surface:
    """An :class:`Inverted` of the nested spec ``surface``."""
    inv = Inverted.__new__(Inverted)
    inv._setup(make_surface(spec["surface"], f"{path}.surface"), where=path)
    return inv


def _build_combination(spec: Mapping[str, Any], path: str) -> Surface:
    """A :class:`SurfaceUnion` or :class:`Intersection` of the nested specs ``parts``.

    Raises:
        SurfaceError: ``parts`` is not a list, or a part is invalid.
    """
    parts_spec = spec["parts"]
    if isinstance(parts_spec, (str, bytes, Mapping)) or not isinstance(parts_spec, Sequence):
        raise SurfaceError(f"{path}.parts: expected a list of surfaces, got {parts_spec!r}")
    parts = [make_surface(p, f"{path}.parts[{i}]") for i, p in enumerate(parts_spec)]
    cls = _COMBINATIONS[spec["type"]]
    combo = cls.__new__(cls)
    combo._setup(parts, where=path)
    return combo


_BUILDERS: dict[str, Callable[[Mapping[str, Any], str], Surface]] = {
    "plane": _build_plane,
    "sphere": _build_sphere,
    "box": _build_box,
    "cylinder": _build_cylinder,
    "union": _build_combination,
    "intersection": _build_combination,
    "inverted": _build_inverted,
}
