"""The solid circular cylinder, infinite or capped: exact signed distance, normal, normal rate."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.surfaces.base import FloatArray, SurfaceBase
from impactpb.surfaces.rowwise import normalize_rows, rowwise_dot, tangential_rate
from impactpb.surfaces.validation import (
    check_points,
    check_positive,
    check_unit3,
    check_vector3,
    frozen,
)

__all__ = ["Cylinder"]


class Cylinder(SurfaceBase):
    """Solid circular cylinder, infinite or capped: the cylinder is the obstacle.

    With ``z = aᵀ(x − c)`` and radial distance ``ρ = |(I − a aᵀ)(x − c)|``: infinite
    ``f = ρ − r``; capped (flat caps at ``z = ±half_length``) ``f`` is the exact 2-D box
    distance in ``(ρ, |z|)``, rounded at the rims outside. Exact SDF in both cases.

    Args:
        center: A point on the axis (the middle of a capped cylinder) (3,) [m].
        axis: Axis direction a (3,), normalised here.
        radius: Radius r > 0 [m].
        half_length: Half length > 0 [m] of a capped cylinder, or None for an infinite one.

    Raises:
        SurfaceError: Non-finite values, wrong shapes, a zero axis or non-positive lengths.
    """

    __slots__ = ("_center", "_axis", "_radius", "_half_length", "_perp")
    _center: FloatArray
    _axis: FloatArray
    _radius: float
    _half_length: float | None
    _perp: FloatArray
    type_name = "cylinder"

    def __init__(
        self,
        center: npt.ArrayLike,
        axis: npt.ArrayLike,
        radius: float,
        half_length: float | None = None,
    ) -> None:
        self._setup(center, axis, radius, half_length, where="Cylinder")

    def _setup(self, center: Any, axis: Any, radius: Any, half_length: Any, where: str) -> None:
        self._set("_center", frozen(check_vector3(center, f"{where}.center")))
        a = check_unit3(axis, f"{where}.axis")
        self._set("_axis", frozen(a))
        self._set("_radius", check_positive(radius, f"{where}.radius"))
        hl = None if half_length is None else check_positive(half_length, f"{where}.half_length")
        self._set("_half_length", hl)
        # a fixed unit vector orthogonal to the axis, the radial normal on the axis itself
        e = np.eye(3)[int(np.argmin(np.abs(a)))]
        perp = np.cross(a, e)
        self._set("_perp", frozen(perp / np.linalg.norm(perp)))

    @property
    def center(self) -> FloatArray:
        """A point on the axis (3,) [m] (read-only)."""
        return self._center

    @property
    def axis(self) -> FloatArray:
        """Unit axis direction (3,) (read-only)."""
        return self._axis

    @property
    def radius(self) -> float:
        """Radius [m]."""
        return self._radius

    @property
    def half_length(self) -> float | None:
        """Half length [m], None for an infinite cylinder."""
        return self._half_length

    def _radial(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        r = check_points(x) - self._center
        z = r @ self._axis
        rad = r - z[..., None] * self._axis
        rho = np.linalg.norm(rad, axis=-1)
        return z, rho, normalize_rows(rad, rho, self._perp)

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """Exact signed distance [m] of points ``x`` (..., 3) [m]."""
        return self.distance_and_normal(x)[0]

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (...) [m] and unit normal (..., 3) of points (..., 3) [m]."""
        z, rho, e_rho = self._radial(x)
        q1 = rho - self._radius
        if self._half_length is None:
            return q1, e_rho
        q2 = np.abs(z) - self._half_length
        cap = np.where(z >= 0.0, 1.0, -1.0)[..., None] * self._axis
        o1, o2 = np.maximum(q1, 0.0), np.maximum(q2, 0.0)
        w = o1[..., None] * e_rho + o2[..., None] * cap
        out = np.hypot(o1, o2)
        n_in = np.where((q1 >= q2)[..., None], e_rho, cap)
        f = out + np.minimum(np.maximum(q1, q2), 0.0)
        return f, normalize_rows(w, out, n_in)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s] along ``xdot`` (..., 3) [m/s] (analytic)."""
        z, rho, e_rho = self._radial(x)
        v = np.broadcast_to(check_points(xdot, "xdot"), e_rho.shape)
        v_perp = v - rowwise_dot(v, self._axis)[..., None] * self._axis  # (I − a aᵀ) ẋ
        e_rho_dot = tangential_rate(e_rho, v_perp, rho)  # d/dt of the radial unit vector
        q1 = rho - self._radius
        if self._half_length is None:
            return e_rho_dot
        q2 = np.abs(z) - self._half_length
        cap = np.where(z >= 0.0, 1.0, -1.0)[..., None] * self._axis
        o1, o2 = np.maximum(q1, 0.0), np.maximum(q2, 0.0)
        w = o1[..., None] * e_rho + o2[..., None] * cap
        out = np.hypot(o1, o2)
        # ẇ = ρ̇ e_ρ + o1 ė_ρ (radial part active) + ż a (cap part active)
        radial = rowwise_dot(v, e_rho)[..., None] * e_rho + o1[..., None] * e_rho_dot
        axial = rowwise_dot(v, self._axis)[..., None] * self._axis
        wdot = np.where((q1 > 0.0)[..., None], radial, 0.0) + np.where(
            (q2 > 0.0)[..., None], axial, 0.0
        )
        n = normalize_rows(w, out, np.zeros(3))
        rate_out = tangential_rate(n, wdot, out)
        rate_in = np.where((q1 >= q2)[..., None], e_rho_dot, 0.0)
        return np.where((out > 0.0)[..., None], rate_out, rate_in)

    def describe(self) -> dict[str, Any]:
        """``{"type": "cylinder", "center", "axis", "radius", "half_length" (None: infinite)}``."""
        return {
            "type": "cylinder",
            "center": self._center.tolist(),
            "axis": self._axis.tolist(),
            "radius": self._radius,
            "half_length": self._half_length,
        }

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._center, self._axis, self._radius, self._half_length)
