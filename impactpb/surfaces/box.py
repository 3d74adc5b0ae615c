"""The oriented solid box: its exact signed distance, normal and normal rate."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import SurfaceError
from impactpb.surfaces.base import FloatArray, SurfaceBase
from impactpb.surfaces.rowwise import normalize_rows, tangential_rate
from impactpb.surfaces.validation import check_points, check_rotation, check_vector3, frozen

__all__ = ["Box"]


class Box(SurfaceBase):
    """Solid box (oriented): the box is the obstacle, outside is free.

    With local coordinates ``p = Rᵀ (x − c)`` and ``q = |p| − h`` (componentwise),
    ``f = |max(q, 0)| + min(max_k q_k, 0)``: exact SDF inside and outside (corners and edges
    outside are rounded, inside the closest face wins).

    Args:
        center: Centre c (3,) [m].
        half_extents: Half side lengths h > 0 along the box axes (3,) [m].
        rotation: 3×3 rotation matrix R whose columns are the box axes in the world frame
            (default identity). Must be orthonormal to 1e-6 with det +1; it is projected
            onto SO(3) exactly.

    Raises:
        SurfaceError: Non-finite values, wrong shapes, non-positive extents or a rotation
            that is not a proper rotation matrix.
    """

    __slots__ = ("_center", "_half", "_rot")
    _center: FloatArray
    _half: FloatArray
    _rot: FloatArray
    type_name = "box"

    def __init__(
        self,
        center: npt.ArrayLike,
        half_extents: npt.ArrayLike,
        rotation: npt.ArrayLike | None = None,
    ) -> None:
        self._setup(center, half_extents, rotation, where="Box")

    def _setup(self, center: Any, half_extents: Any, rotation: Any, where: str) -> None:
        self._set("_center", frozen(check_vector3(center, f"{where}.center")))
        h = check_vector3(half_extents, f"{where}.half_extents")
        if not np.all(h > 0.0):
            raise SurfaceError(
                f"{where}.half_extents: expected 3 positive numbers, got {h.tolist()}"
            )
        self._set("_half", frozen(h))
        rot = np.eye(3) if rotation is None else check_rotation(rotation, f"{where}.rotation")
        self._set("_rot", frozen(rot))

    @property
    def center(self) -> FloatArray:
        """Centre (3,) [m] (read-only)."""
        return self._center

    @property
    def half_extents(self) -> FloatArray:
        """Half side lengths (3,) [m] (read-only)."""
        return self._half

    @property
    def rotation(self) -> FloatArray:
        """Rotation matrix, columns = box axes in the world frame (3, 3) (read-only)."""
        return self._rot

    def _local(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        p = (check_points(x) - self._center) @ self._rot  # Rᵀ (x − c), row convention
        q = np.abs(p) - self._half
        sign = np.where(p >= 0.0, 1.0, -1.0)
        return p, q, sign

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Exact signed distance [m] of points ``x`` (..., 3) [m]."""
        _, q, _ = self._local(x)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        return outside + np.minimum(np.max(q, axis=-1), 0.0)

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and unit normal (..., 3) of points (..., 3) [m]."""
        _, q, sign = self._local(x)
        w = sign * np.maximum(q, 0.0)
        out = np.linalg.norm(w, axis=-1)
        qmax = np.max(q, axis=-1)
        face = np.argmax(q, axis=-1)
        n_in = sign * (np.arange(3) == face[..., None])  # closest face inside (or on it)
        n_local = normalize_rows(w, out, n_in)
        return out + np.minimum(qmax, 0.0), n_local @ self._rot.T

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s]: nonzero only near edges and corners outside; ``xdot`` [m/s]."""
        _, q, sign = self._local(x)
        pdot = check_points(xdot, "xdot") @ self._rot
        w = sign * np.maximum(q, 0.0)
        out = np.linalg.norm(w, axis=-1)
        n_local = normalize_rows(w, out, np.zeros(3))
        wdot = np.where(q > 0.0, np.broadcast_to(pdot, q.shape), 0.0)
        return tangential_rate(n_local, wdot, out) @ self._rot.T

    def describe(self) -> dict[str, Any]:
        """``{"type": "box", "center": [..], "half_extents": [..], "rotation": [[..]x3]}``."""
        return {
            "type": "box",
            "center": self._center.tolist(),
            "half_extents": self._half.tolist(),
            "rotation": self._rot.tolist(),
        }

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._center, self._half, self._rot)
