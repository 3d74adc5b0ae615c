"""Schema of the ``surface`` section (recursive, by ``type``) and the ``impact`` law (6)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from impactpb.config.schema_base import StrictModel, Vector3, nonzero_vector

__all__ = [
    "SURFACE_TYPES",
    "BoxSurfaceConfig",
    "CylinderSurfaceConfig",
    "ImpactConfig",
    "IntersectionSurfaceConfig",
    "InvertedSurfaceConfig",
    "PlaneSurfaceConfig",
    "SphereSurfaceConfig",
    "SurfaceConfig",
    "UnionSurfaceConfig",
]


class PlaneSurfaceConfig(StrictModel):
    """A plane through ``point``; free space on the side ``normal`` points to."""

    type: Literal["plane"] = Field(description="Surface type.")
    point: Vector3 = Field(description="A point of the plane [m].")
    normal: Vector3 = Field(
        description="Normal pointing into free space [-] (normalised on use)."
    )

    @field_validator("normal")
    @classmethod
    def _normal_nonzero(cls, v: list[float]) -> list[float]:
        return nonzero_vector("normal", v)


class SphereSurfaceConfig(StrictModel):
    """A solid ball; free space outside (wrap in ``inverted`` for inside)."""

    type: Literal["sphere"] = Field(description="Surface type.")
    center: Vector3 = Field(description="Centre [m].")
    radius: float = Field(gt=0, description="Radius [m].")


def _check_rotation(v: list[list[float]]) -> None:
    """Check that the 3x3 matrix ``v`` (rows) is a proper rotation: orthonormal, det +1."""
    for i in range(3):
        for j in range(3):
            dot = sum(v[k][i] * v[k][j] for k in range(3))
            if abs(dot - (1.0 if i == j else 0.0)) > 1e-6:
                raise ValueError("rotation must be an orthonormal 3x3 matrix")
    det = (
        v[0][0] * (v[1][1] * v[2][2] - v[1][2] * v[2][1])
        - v[0][1] * (v[1][0] * v[2][2] - v[1][2] * v[2][0])
        + v[0][2] * (v[1][0] * v[2][1] - v[1][1] * v[2][0])
    )
    if det < 0:
        raise ValueError("rotation must be a proper rotation (determinant +1)")


class BoxSurfaceConfig(StrictModel):
    """A solid box (exact SDF); free space outside."""

    type: Literal["box"] = Field(description="Surface type.")
    center: Vector3 = Field(description="Centre [m].")
    half_extents: Vector3 = Field(description="Half side lengths along the box axes [m].")
    rotation: list[Vector3] | None = Field(
        default=None,
        min_length=3,
        max_length=3,
        description="Rotation matrix (3x3, rows) from box axes to world [-]; null = identity.",
    )

    @field_validator("half_extents")
    @classmethod
    def _positive_extents(cls, v: list[float]) -> list[float]:
        if any(h <= 0 for h in v):
            raise ValueError(f"half_extents must be > 0, got {v}")
        return v

    @field_validator("rotation")
    @classmethod
    def _orthonormal(cls, v: list[list[float]] | None) -> list[list[float]] | None:
        if v is not None:
            _check_rotation(v)
        return v


class CylinderSurfaceConfig(StrictModel):
    """A solid cylinder around ``axis`` through ``center``; free space outside."""

    type: Literal["cylinder"] = Field(description="Surface type.")
    center: Vector3 = Field(description="A point of the axis (the centre if capped) [m].")
    axis: Vector3 = Field(description="Axis direction [-] (normalised on use).")
    radius: float = Field(gt=0, description="Radius [m].")
    half_length: float | None = Field(
        default=None,
        gt=0,
        description="Half length of a capped cylinder [m]; null = infinite cylinder.",
    )

    @field_validator("axis")
    @classmethod
    def _axis_nonzero(cls, v: list[float]) -> list[float]:
        return nonzero_vector("axis", v)


class UnionSurfaceConfig(StrictModel):
    """Union of solids (the free space is outside all parts): f = min f_i."""

    type: Literal["union"] = Field(description="Surface type.")
    parts: list[SurfaceConfig] = Field(min_length=1, description="The solids joined.")


class IntersectionSurfaceConfig(StrictModel):
    """Intersection of solids: f = max f_i."""

    type: Literal["intersection"] = Field(description="Surface type.")
    parts: list[SurfaceConfig] = Field(min_length=1, description="The solids intersected.")


class InvertedSurfaceConfig(StrictModel):
    """Swaps free space and solid: f = -f_surface (e.g. the inside of a sphere is free)."""

    type: Literal["inverted"] = Field(description="Surface type.")
    surface: SurfaceConfig = Field(description="The surface turned inside out.")


SURFACE_TYPES: dict[str, type[StrictModel]] = {
    "plane": PlaneSurfaceConfig,
    "sphere": SphereSurfaceConfig,
    "box": BoxSurfaceConfig,
    "cylinder": CylinderSurfaceConfig,
    "union": UnionSurfaceConfig,
    "intersection": IntersectionSurfaceConfig,
    "inverted": InvertedSurfaceConfig,
}
"""The schema model of each surface ``type``."""

SurfaceConfig = Annotated[
    PlaneSurfaceConfig
    | SphereSurfaceConfig
    | BoxSurfaceConfig
    | CylinderSurfaceConfig
    | UnionSurfaceConfig
    | IntersectionSurfaceConfig
    | InvertedSurfaceConfig,
    Field(discriminator="type"),
]
"""Any surface, selected by its ``type`` key."""

UnionSurfaceConfig.model_rebuild()
IntersectionSurfaceConfig.model_rebuild()
InvertedSurfaceConfig.model_rebuild()


class ImpactConfig(StrictModel):
    """The impact law (6): frictionless, Newton restitution on the normal tip velocity."""

    restitution: float = Field(
        ge=0.0, le=1.0, description="Coefficient of restitution e in [0, 1] [-]."
    )
