"""Schema of the ``reference`` (Section V) and ``controller`` (eqs. (20), (32)-(33)) sections.

Gains are checked for sign and shape here, with the controllers' own messages; their size
against the robot (``n``) is checked at build time, when the robot is loaded.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal, Self

from pydantic import Discriminator, Field, Tag, ValidationInfo, field_validator, model_validator

from impactpb.config.schema_adaptive import PhiHatAdaptive
from impactpb.config.schema_base import StrictModel, Vector3

__all__ = [
    "CONTROLLER_TYPES",
    "GAIN_TAGS",
    "PHI_HAT_TAGS",
    "ControllerConfig",
    "CubicReferenceConfig",
    "Gain",
    "LearningGain",
    "NoControllerConfig",
    "PDControllerConfig",
    "PhiHat",
    "PhiHatRestitution",
    "RepetitiveControllerConfig",
]

PHI_HAT_TAGS = frozenset({"phi_exact", "phi_restitution", "phi_matrix", "phi_adaptive"})
"""Union tags of :data:`PhiHat` (pydantic inserts them in error locations)."""

GAIN_TAGS = frozenset({"gain_scalar", "gain_vector", "gain_matrix"})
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
    if isinstance(v, PhiHatAdaptive) or (isinstance(v, dict) and "type" in v):
        return "phi_adaptive"
    if isinstance(v, (dict, PhiHatRestitution)):
        return "phi_restitution"
    if isinstance(v, list):
        return "phi_matrix"
    return None


PhiHat = Annotated[
    Annotated[Literal["exact", "adaptive"], Tag("phi_exact")]
    | Annotated[PhiHatAdaptive, Tag("phi_adaptive")]
    | Annotated[PhiHatRestitution, Tag("phi_restitution")]
    | Annotated[list[list[float]], Tag("phi_matrix")],
    Discriminator(
        _phi_hat_tag,
        custom_error_type="phi_hat",
        custom_error_message="expected 'exact', {restitution: e} or an n x n matrix (or "
        "'adaptive', {type: adaptive, ...})",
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
        "from the model, {restitution: e} = Φ with an assumed restitution, an n x n "
        "matrix [-], or 'adaptive' / {type: adaptive, forgetting, prior_weight} = estimated "
        "online from the measured impacts, starting from Φ(q_r(Td)).",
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


def _learning_gain_tag(v: Any) -> str | None:
    """Union tag of β: a number, a list of n values or an n x n matrix."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "gain_scalar"
    return _gain_tag(v)


LearningGain = Annotated[
    Annotated[float, Tag("gain_scalar")]
    | Annotated[list[float], Tag("gain_vector")]
    | Annotated[list[list[float]], Tag("gain_matrix")],
    Discriminator(
        _learning_gain_tag,
        custom_error_type="gain",
        custom_error_message="expected a number, a list of n gains or an n x n matrix",
    ),
]
"""The learning gain β of eq. (33): the paper's scalar, n per-joint values or a PSD matrix."""

GAINS_AUTO_DOC = (
    "'auto' (or every gain omitted): the gains are derived from the arm's inertia along "
    "the reference, the control period and the restitution (docs/gains.md)."
)


def _check_gain(v: float | list[float] | list[list[float]], info: ValidationInfo) -> None:
    """Sign and shape checks of a gain, with the controller's own messages.

    The size against the robot is checked at build time, when ``n`` is known.
    """
    from impactpb.control.gains import validate_gain  # numpy only, model-free
    from impactpb.errors import ConfigError

    if not isinstance(v, list):
        if v < 0:
            raise ValueError(f"expected a non-negative number, got {v:g}")
        return
    try:
        validate_gain(v, str(info.field_name), None, prefix="")
    except ConfigError as err:
        raise ValueError(err.message) from None


def _check_all_or_auto(model: Any, names: tuple[str, ...]) -> None:
    """Either every gain of ``names`` is given (and ``gains`` is not 'auto') or none is.

    Raises:
        ValueError: Some gains are given and others not, or gains are given with
            ``gains: auto``.
    """
    given = [k for k in names if getattr(model, k) is not None]
    if model.gains == "auto" and given:
        raise ValueError(f"gains: auto derives {', '.join(names)}; remove {', '.join(given)} "
                         "or the 'gains: auto' line")
    if given and len(given) < len(names):
        missing = [k for k in names if k not in given]
        raise ValueError(f"give all of {', '.join(names)} or none (gains derived from the "
                         f"arm, docs/gains.md); missing: {', '.join(missing)}")


class _FeedbackConfig(StrictModel):
    """What the PD (20) and the repetitive controller (32) share: Kv, Kp, the torque limit.

    Each subclass declares its own ``type`` (the union's discriminator; declared here too,
    so that it stays the first key of a resolved config) and the gains that must be given
    together or not at all (:attr:`GAIN_NAMES`).
    """

    GAIN_NAMES: ClassVar[tuple[str, ...]] = ("kv", "kp")

    type: str = Field(description="Controller type.")
    gains: Literal["auto"] | None = Field(default=None, exclude=True, description=GAINS_AUTO_DOC)
    kv: Gain | None = Field(default=None, description="Velocity gain Kv: n diagonal values "
                            "or an n x n matrix [N·m·s/rad]; null: derived (gains: auto).")
    kp: Gain | None = Field(default=None, description="Position gain Kp: n diagonal values "
                            "or an n x n matrix [N·m/rad]; null: derived (gains: auto).")
    torque_limit: Literal["urdf", "none"] | float | list[float] = Field(
        default="none",
        description="Saturation of the commanded torque |τ_j| ≤ τ_max,j inside the "
        "controller: 'none' (the paper), 'urdf' (the URDF's effort limits) or one value / "
        "n values [N·m].",
    )

    @field_validator("kv", "kp")
    @classmethod
    def _gains(cls, v: Any, info: ValidationInfo) -> Any:
        if v is not None:
            _check_gain(v, info)
        return v

    @model_validator(mode="after")
    def _all_or_auto(self) -> Self:
        _check_all_or_auto(self, self.GAIN_NAMES)
        return self

    @property
    def auto(self) -> bool:
        """Whether the gains are derived from the arm (docs/gains.md)."""
        return self.kv is None


class PDControllerConfig(_FeedbackConfig):
    """The passivity-based PD feedback of eq. (20): τ = −Kv Δq̇ − Kp Δq."""

    type: Literal["pd"] = Field(description="Controller type.")


class RepetitiveControllerConfig(_FeedbackConfig):
    """The repetitive controller of eqs. (32)-(33): PD plus a learned feedforward u_i(s)."""

    GAIN_NAMES: ClassVar[tuple[str, ...]] = ("kv", "kp", "alpha", "beta")

    type: Literal["repetitive"] = Field(description="Controller type.")
    alpha: float | None = Field(default=None, ge=0, description="Weight α of Δq in the "
                                "learning update (33) [1/s]; null: derived (gains: auto).")
    beta: LearningGain | None = Field(
        default=None,
        description="Learning gain β of eq. (33): a number (the paper), n per-joint values "
        "or an n x n PSD matrix [N·m·s/rad]; null: derived (gains: auto).",
    )
    update: Literal["causal", "literal"] = Field(
        default="causal",
        description="Sampled form of the learning update (33): 'causal' (the feedforward "
        "of tick k learns from the error of tick k+1, the first one it acts on, and the "
        "memory follows the tick lattice across impacts; stable on long runs) or "
        "'literal' (the error of the same tick: diverges after a few hundred cycles).",
    )
    filter: Literal["none", "gaussian"] = Field(
        default="none",
        description="Robustness (Q-) filter of the learned feedforward, applied over the "
        "phase grid at each cycle commit: 'none' or 'gaussian' (zero-phase Gaussian "
        "low-pass, -3 dB at filter_cutoff; stops the learning, and any mode, above it). "
        "The literal law (33) is update: literal, filter: none.",
    )
    filter_cutoff: float = Field(
        default=20.0, gt=0,
        description="-3 dB frequency of the Gaussian Q-filter [Hz] (gain 1/4 at twice "
        "it); ignored with filter: none.",
    )
    leakage: float = Field(
        default=0.0, ge=0, lt=1,
        description="Leakage γ of the update u <- (1 - γ) u + increment at each commit [-] "
        "(0: none; bounds every mode but leaves a steady error).",
    )

    @field_validator("beta")
    @classmethod
    def _beta(cls, v: Any, info: ValidationInfo) -> Any:
        if v is not None:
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
