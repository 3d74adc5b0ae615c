"""Schema of the ``robot`` section: the arm, from a URDF file or example-robot-data."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Discriminator, Field, Tag, ValidationInfo, field_validator, model_validator

from impactpb.config.schema_base import StrictModel, Vector3

__all__ = ["LOCKED_JOINTS_TAGS", "LockedJoints", "RobotConfig"]

LOCKED_JOINTS_TAGS = frozenset({"locked_list", "locked_map"})
"""Union tags of :data:`LockedJoints` (pydantic inserts them in error locations)."""


def _locked_tag(v: Any) -> str | None:
    """Union tag of a ``locked_joints`` value: a list of names or a mapping."""
    if isinstance(v, list):
        return "locked_list"
    if isinstance(v, dict):
        return "locked_map"
    return None


LockedJoints = Annotated[
    Annotated[list[str], Tag("locked_list")] | Annotated[dict[str, float], Tag("locked_map")],
    Discriminator(
        _locked_tag,
        custom_error_type="locked_joints",
        custom_error_message="expected a list of joint names or a mapping name -> value",
    ),
]
"""Locked joints: a list of names (locked at 0) or a mapping name -> value."""


class RobotConfig(StrictModel):
    """The robot arm: a URDF file or an arm shipped by example-robot-data."""

    urdf: str | None = Field(
        default=None,
        description="Path of the URDF file, relative to the config file (absolute once "
        "resolved). Exactly one of urdf / example_robot_data.",
    )
    example_robot_data: str | None = Field(
        default=None,
        description="Name of an example-robot-data arm (e.g. ur5, panda, double_pendulum); "
        "`impactpb robots` lists them. Exactly one of urdf / example_robot_data.",
    )
    tip_frame: str | None = Field(
        default=None,
        description="Name of the frame that strikes the surface (a URDF link or frame). "
        "Required with urdf; with example_robot_data the arm's default tip frame is used "
        "when omitted.",
    )
    package_dirs: list[str] = Field(
        default_factory=list,
        description="Folders searched for package:// mesh URIs, relative to the config "
        "file (absolute once resolved).",
    )
    locked_joints: LockedJoints | None = Field(
        default=None,
        description="Joints removed from the model: a list of names (locked at 0) or a "
        "mapping name -> locked value [rad] (or [m] for prismatic joints); null = none for "
        "a URDF, the arm's default (e.g. the Panda's fingers) for example_robot_data; "
        "with example_robot_data they add to the arm's default.",
    )
    locked_joints_replace: bool = Field(
        default=False,
        description="example_robot_data: locked_joints replaces the arm's default locked "
        "joints instead of adding to them ([] then locks nothing).",
    )
    gravity: Vector3 = Field(
        default_factory=lambda: [0.0, 0.0, -9.81],
        description="Gravity vector in the world frame [m/s^2].",
    )
    damping: list[float] | None = Field(
        default=None,
        description="Viscous joint damping, the diagonal of D in eq. (3), one value per "
        "joint [N·m·s/rad]; null uses the URDF's <dynamics damping> values (zero for a "
        "joint without one); [0, ...] means no damping.",
    )
    armature: list[float] | None = Field(
        default=None,
        description="Joint armature (rotor inertia reflected through the gearbox, which "
        "URDFs omit), added to the diagonal of R(q) in eq. (3), one value per joint "
        "[kg·m^2]; null means none (zero).",
    )

    @field_validator("damping", "armature")
    @classmethod
    def _nonnegative(cls, v: list[float] | None, info: ValidationInfo) -> list[float] | None:
        if v is not None:
            for i, d in enumerate(v):
                if d < 0:
                    raise ValueError(f"{info.field_name} must be >= 0, got {d:g} at index {i}")
        return v

    @field_validator("urdf", "example_robot_data", "tip_frame")
    @classmethod
    def _nonempty(cls, v: str | None) -> str | None:
        if v is not None and not v.strip():
            raise ValueError("must not be empty")
        if v is not None and "\x00" in v:
            raise ValueError("must not contain a NUL character")
        return v

    @field_validator("package_dirs")
    @classmethod
    def _paths_ok(cls, v: list[str]) -> list[str]:
        for i, d in enumerate(v):
            if not d.strip() or "\x00" in d:
                raise ValueError(f"entry {i} is not a usable folder path: {d!r}")
        return v

    @model_validator(mode="after")
    def _one_source(self) -> RobotConfig:
        if (self.urdf is None) == (self.example_robot_data is None):
            raise ValueError("give exactly one of urdf or example_robot_data")
        if self.urdf is not None and self.tip_frame is None:
            raise ValueError("tip_frame is required with urdf")
        return self
