"""Schema of the ``reference`` (Section V) and ``controller`` (eqs. (20), (32)-(33)) sections.

Gains are checked for sign and shape here, with the controllers' own messages; their size
against the robot (``n``) is checked at build time, when the robot is loaded.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, ValidationInfo, field_validator

from impactpb.config.schema_base import StrictModel, Vector3

__all__ = [
    "CONTROLLER_TYPES",
    "GAIN_TAGS",
    "PHI_HAT_TAGS",
    "ControllerConfig",
    "CubicReferenceConfig",
    "Gain",
    "NoControllerConfig",
    "PDControllerConfig",
    "PhiHat",
    "PhiHatRestitution",
    "RepetitiveControllerConfig",
]

PHI_HAT_TAGS = frozenset({"phi_exact", "phi_restitution", "phi_matrix"})
"""Union tags of :data:`PhiHat` (pydantic inserts them in error locations)."""

GAIN_TAGS = frozenset({"gain_vector", "gain_matrix"})
"""Union tags of :data:`Gain` (pydantic inserts them in error locations)."""


# ------------------------------------------------------------------------ reference


class PhiHatRestitution(StrictModel):
    """Φ̂ of eq. (12) computed from the model with an assumed restitution."""

    restitution: float = Field(
        ge=0.0, le=1.0, description="Assumed coefficient of restitution [-]."
    )


def _phi_hat_tag(v: Any) -> str | None:
    """Union tag of a ``phi_hat`` value: 'exact', {restitution: e} or a matrix."""
    if isinstance(v, str):
        return "phi_exact"
    if isinstance(v, (dict, PhiHatRestitution)):
        return "phi_restitution"
    if isinstance(v, list):
        return "phi_matrix"
    return None


PhiHat = Annotated[
    Annotated[Literal["exact"], Tag("phi_exact")]
    | Annotated[PhiHatRestitution, Tag("phi_restitution")]
    | Annotated[list[list[float]], Tag("phi_matrix")],
    Discriminator(
        _phi_hat_tag,
        custom_error_type="phi_hat",
        custom_error_message="expected 'exact', {restitution: e} or an n x n matrix",
    ),
]
"""The estimate Φ̂ of the impact map used in eq. (12)."""


class CubicReferenceConfig(StrictModel):
    """The cubic reference of Section V (eqs. (8)-(14)), designed from a tip impact."""

    type: Literal["cubic"] = Field(default="cubic", description="Reference type.")
    period: float = Field(gt=0, description="Desired cycle time Td [s].")
    overrun: float = Field(
        gt=0, description="Overrun Ts [s]: the reference continues past the surface "
        "on (Td, Td + Ts]."
    )
    impact_point: Vector3 = Field(
        description="Tip position at impact, on the surface, world frame [m]."
    )
    impact_velocity: Vector3 = Field(
        description="Desired tip velocity just before impact, world frame, pointing into "
        "the surface [m/s]."
    )
    q_seed: list[float] | None = Field(
        default=None,
        description="Joint-space seed of the IK onto impact_point (selects the posture) "
        "[rad]; null = the robot's neutral configuration.",
    )
    phi_hat: PhiHat = Field(
        default="exact",
        description="Estimate Φ̂ of the impact map used in eq. (12): 'exact' = Φ(q_r(Td)) "
        "from the model, {restitution: e} = Φ with an assumed restitution, or an n x n "
        "matrix [-].",
    )


# ----------------------------------------------------------------------- controller


def _gain_tag(v: Any) -> str | None:
    """Union tag of a gain: a list of n diagonal values or an n x n matrix."""
    if isinstance(v, list):
        return "gain_matrix" if v and isinstance(v[0], list) else "gain_vector"
    return None


Gain = Annotated[
    Annotated[list[float], Tag("gain_vector")]
    | Annotated[list[list[float]], Tag("gain_matrix")],
    Discriminator(
        _gain_tag,
        custom_error_type="gain",
        custom_error_message="expected a list of n gains or an n x n matrix",
    ),
]
"""A gain matrix: n diagonal values or an n x n matrix."""


def _check_gain(v: list[float] | list[list[float]], info: ValidationInfo) -> None:
    """Sign and shape checks of a gain, with the controller's own messages.

    The size against the robot is checked at build time, when ``n`` is known.
    """
    from impactpb.control.gains import validate_gain  # numpy only, model-free
    from impactpb.errors import ConfigError

    try:
        validate_gain(v, str(info.field_name), None, prefix="")
    except ConfigError as err:
        raise ValueError(err.message) from None


class PDControllerConfig(StrictModel):
    """The passivity-based PD feedback of eq. (20): τ = −Kv Δq̇ − Kp Δq."""

    type: Literal["pd"] = Field(description="Controller type.")
    kv: Gain = Field(description="Velocity gain Kv: n diagonal values or an n x n matrix "
                     "[N·m·s/rad].")
    kp: Gain = Field(description="Position gain Kp: n diagonal values or an n x n matrix "
                     "[N·m/rad].")

    @field_validator("kv", "kp")
    @classmethod
    def _gains(cls, v: Any, info: ValidationInfo) -> Any:
        _check_gain(v, info)
        return v


class RepetitiveControllerConfig(StrictModel):
    """The repetitive controller of eqs. (32)-(33): PD plus a learned feedforward u_i(s)."""

    type: Literal["repetitive"] = Field(description="Controller type.")
    kv: Gain = Field(description="Velocity gain Kv: n diagonal values or an n x n matrix "
                     "[N·m·s/rad].")
    kp: Gain = Field(description="Position gain Kp: n diagonal values or an n x n matrix "
                     "[N·m/rad].")
    alpha: float = Field(ge=0, description="Weight α of Δq in the learning update (33) [1/s].")
    beta: float = Field(ge=0, description="Learning gain β of eq. (33) [N·m·s/rad].")

    @field_validator("kv", "kp")
    @classmethod
    def _gains(cls, v: Any, info: ValidationInfo) -> Any:
        _check_gain(v, info)
        return v


class NoControllerConfig(StrictModel):
    """No control: τ = 0 (passive runs, physics checks)."""

    type: Literal["none"] = Field(description="Controller type.")


CONTROLLER_TYPES: dict[str, type[StrictModel]] = {
    "pd": PDControllerConfig,
    "repetitive": RepetitiveControllerConfig,
    "none": NoControllerConfig,
}
"""The schema model of each controller ``type``."""

ControllerConfig = Annotated[
    PDControllerConfig | RepetitiveControllerConfig | NoControllerConfig,
    Field(discriminator="type"),
]
"""Any controller, selected by its ``type`` key."""
