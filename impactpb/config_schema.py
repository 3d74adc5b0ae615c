"""Pydantic schema of an impactpb experiment config (``docs/architecture.md``).

The schema is strict: unknown keys are errors, numbers must be numbers (``"5"`` is not
``5``; a YAML ``true`` is not ``1.0``), integers must be integers, NaN and infinity are
rejected. Checks that need the robot (the number of joints ``n``: gains, seeds, initial
state, ``phi_hat``) are made by :meth:`impactpb.config.Experiment.build`, not here, so
that the schema can be validated without loading Pinocchio.

A config is a mapping with the sections

========== ==========================================================================
name        run name (default: the config file's stem); used for ``runs/<name>``
robot       ``{urdf | example_robot_data, tip_frame, package_dirs, locked_joints,
            gravity, damping, armature}``
surface     ``{type: plane | sphere | box | cylinder | union | intersection |
            inverted, ...}`` (recursive)
impact      ``{restitution}`` in [0, 1]
reference   ``{type: cubic, period, overrun, impact_point, impact_velocity, q_seed,
            phi_hat}``; may be omitted with ``controller: {type: none}`` and an
            absolute initial state
controller  ``{type: pd | repetitive | none, kv, kp, alpha, beta}``
initial     ``{dq, ddq}`` (errors from the reference) or ``{q, v}`` (absolute)
sim         ``{duration, control_rate, substeps, threads, contact_speed, max_speed,
            event_tol}``
batch       optional ``{size, seed, vary: {initial.dq: {uniform: [lo, hi]}, ...}}``
========== ==========================================================================

Every field's description (``Field(description=...)``) states its unit; they are
visible with ``ExperimentConfig.model_json_schema()``.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationInfo,
    field_validator,
    model_validator,
)

__all__ = [
    "BATCH_VARIABLE_KEYS",
    "SCHEMA_TAGS",
    "BatchConfig",
    "BoxSurfaceConfig",
    "ControllerConfig",
    "CubicReferenceConfig",
    "CylinderSurfaceConfig",
    "DistributionConfig",
    "ExperimentConfig",
    "ImpactConfig",
    "InitialConfig",
    "IntersectionSurfaceConfig",
    "InvertedSurfaceConfig",
    "NoControllerConfig",
    "PDControllerConfig",
    "PhiHatRestitution",
    "PlaneSurfaceConfig",
    "RepetitiveControllerConfig",
    "RobotConfig",
    "SimConfig",
    "SphereSurfaceConfig",
    "SurfaceConfig",
    "UnionSurfaceConfig",
]


class _Strict(BaseModel):
    """Base of every config section: strict types, unknown keys forbidden, no NaN/inf."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        allow_inf_nan=False,
        frozen=True,
        validate_default=True,
    )


def _three(v: list[float]) -> list[float]:
    if len(v) != 3:
        raise ValueError(f"expected 3 values (x, y, z), got {len(v)}")
    return v


Vector3 = Annotated[list[float], AfterValidator(_three)]
"""A 3-vector given as a YAML list of three numbers."""


def _nonzero(name: str, v: list[float]) -> list[float]:
    if math.sqrt(sum(c * c for c in v)) < 1e-12:
        raise ValueError(f"{name} must be a nonzero vector, got {v}")
    return v


# --------------------------------------------------------------------------- robot


def _locked_tag(v: Any) -> str | None:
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


class RobotConfig(_Strict):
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
        "a URDF, the arm's default (e.g. the Panda's fingers) for example_robot_data.",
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


# ------------------------------------------------------------------------- surfaces


class PlaneSurfaceConfig(_Strict):
    """A plane through ``point``; free space on the side ``normal`` points to."""

    type: Literal["plane"] = Field(description="Surface type.")
    point: Vector3 = Field(description="A point of the plane [m].")
    normal: Vector3 = Field(
        description="Normal pointing into free space [-] (normalised on use)."
    )

    @field_validator("normal")
    @classmethod
    def _normal_nonzero(cls, v: list[float]) -> list[float]:
        return _nonzero("normal", v)


class SphereSurfaceConfig(_Strict):
    """A solid ball; free space outside (wrap in ``inverted`` for inside)."""

    type: Literal["sphere"] = Field(description="Surface type.")
    center: Vector3 = Field(description="Centre [m].")
    radius: float = Field(gt=0, description="Radius [m].")


class BoxSurfaceConfig(_Strict):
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
        if v is None:
            return v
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
        return v


class CylinderSurfaceConfig(_Strict):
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
        return _nonzero("axis", v)


class UnionSurfaceConfig(_Strict):
    """Union of solids (the free space is outside all parts): f = min f_i."""

    type: Literal["union"] = Field(description="Surface type.")
    parts: list[SurfaceConfig] = Field(min_length=1, description="The solids joined.")


class IntersectionSurfaceConfig(_Strict):
    """Intersection of solids: f = max f_i."""

    type: Literal["intersection"] = Field(description="Surface type.")
    parts: list[SurfaceConfig] = Field(min_length=1, description="The solids intersected.")


class InvertedSurfaceConfig(_Strict):
    """Swaps free space and solid: f = -f_surface (e.g. the inside of a sphere is free)."""

    type: Literal["inverted"] = Field(description="Surface type.")
    surface: SurfaceConfig = Field(description="The surface turned inside out.")


SURFACE_TYPES: dict[str, type[_Strict]] = {
    "plane": PlaneSurfaceConfig,
    "sphere": SphereSurfaceConfig,
    "box": BoxSurfaceConfig,
    "cylinder": CylinderSurfaceConfig,
    "union": UnionSurfaceConfig,
    "intersection": IntersectionSurfaceConfig,
    "inverted": InvertedSurfaceConfig,
}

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


# --------------------------------------------------------------------------- impact


class ImpactConfig(_Strict):
    """The impact law (6): frictionless, Newton restitution on the normal tip velocity."""

    restitution: float = Field(
        ge=0.0, le=1.0, description="Coefficient of restitution e in [0, 1] [-]."
    )


# ------------------------------------------------------------------------ reference


class PhiHatRestitution(_Strict):
    """Φ̂ of eq. (12) computed from the model with an assumed restitution."""

    restitution: float = Field(
        ge=0.0, le=1.0, description="Assumed coefficient of restitution [-]."
    )


def _phi_hat_tag(v: Any) -> str | None:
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


class CubicReferenceConfig(_Strict):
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


def _check_gain(v: list[float] | list[list[float]], info: ValidationInfo) -> None:
    """Sign and shape checks of a gain, with the controller's own messages.

    The size against the robot is checked at build time, when ``n`` is known.
    """
    from impactpb.control.base import validate_gain  # numpy only, model-free
    from impactpb.errors import ConfigError

    try:
        validate_gain(v, str(info.field_name), None, prefix="")
    except ConfigError as err:
        raise ValueError(err.message) from None


class PDControllerConfig(_Strict):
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


class RepetitiveControllerConfig(_Strict):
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


class NoControllerConfig(_Strict):
    """No control: τ = 0 (passive runs, physics checks)."""

    type: Literal["none"] = Field(description="Controller type.")


ControllerConfig = Annotated[
    PDControllerConfig | RepetitiveControllerConfig | NoControllerConfig,
    Field(discriminator="type"),
]
"""Any controller, selected by its ``type`` key."""


# -------------------------------------------------------------------------- initial


class InitialConfig(_Strict):
    """Initial state: errors from the reference (Δq(0), Δq̇(0)) or an absolute state.

    Give ``{dq, ddq}`` (q(0) = q_r(0) + dq, q̇(0) = q̇_r(0) + ddq) or ``{q, v}``. A missing
    partner (ddq, v) means zero.
    """

    dq: list[float] | None = Field(
        default=None, description="Initial position error Δq(0) = q(0) − q_d(0) [rad]."
    )
    ddq: list[float] | None = Field(
        default=None, description="Initial velocity error Δq̇(0) = q̇(0) − q̇_d(0) [rad/s]."
    )
    q: list[float] | None = Field(default=None, description="Absolute joint positions [rad].")
    v: list[float] | None = Field(
        default=None, description="Absolute joint velocities [rad/s]."
    )

    @model_validator(mode="after")
    def _one_form(self) -> InitialConfig:
        relative = self.dq is not None or self.ddq is not None
        absolute = self.q is not None or self.v is not None
        if relative and absolute:
            raise ValueError("give either {dq, ddq} (errors from the reference) or "
                             "{q, v} (absolute state), not both")
        if not relative and not absolute:
            raise ValueError("give {dq, ddq} (errors from the reference) or {q, v} "
                             "(absolute state)")
        pair = ("dq", "ddq") if relative else ("q", "v")
        a, b = getattr(self, pair[0]), getattr(self, pair[1])
        if a is not None and b is not None and len(a) != len(b):
            raise ValueError(f"{pair[0]} and {pair[1]} must have the same length, got "
                             f"{len(a)} and {len(b)}")
        return self

    @property
    def is_absolute(self) -> bool:
        """True for the ``{q, v}`` form."""
        return self.q is not None or self.v is not None

    def resolved(self) -> InitialConfig:
        """The same state with the missing partner filled with zeros."""
        if self.is_absolute:
            q = self.q if self.q is not None else [0.0] * len(self.v or [])
            v = self.v if self.v is not None else [0.0] * len(q)
            return InitialConfig(q=list(q), v=list(v))
        dq = self.dq if self.dq is not None else [0.0] * len(self.ddq or [])
        ddq = self.ddq if self.ddq is not None else [0.0] * len(dq)
        return InitialConfig(dq=list(dq), ddq=list(ddq))


# ------------------------------------------------------------------------------ sim


class SimConfig(_Strict):
    """Simulation settings: digital control at control_rate, RK4 substeps, event location."""

    duration: float = Field(gt=0, description="Simulated time [s].")
    control_rate: float = Field(
        default=1000.0, gt=0, description="Controller rate, zero-order hold [Hz]."
    )
    substeps: int = Field(default=1, ge=1, description="RK4 steps per control tick [-].")
    threads: int | None = Field(
        default=None, ge=1,
        description="Threads of the batched dynamics (abaInParallel) [-]; null = all cores.",
    )
    contact_speed: float = Field(
        default=1e-3, ge=0,
        description="Post-impact normal speed below which the tip stays in sustained "
        "contact [m/s].",
    )
    max_speed: float = Field(
        default=1e3, gt=0,
        description="Joint speed beyond which the run is declared divergent [rad/s].",
    )
    event_tol: float = Field(
        default=1e-12, gt=0, le=1e-9,
        description="Time tolerance of the impact-event location [s], at most 1e-9.",
    )
    log_every: int = Field(
        default=1, ge=1,
        description="Log every log_every-th control tick [-] (events are always logged).",
    )
    chatter_limit: int = Field(
        default=32, ge=1,
        description="Events one robot may have within one RK4 step before it is held in "
        "sustained contact for the rest of the step [-].",
    )
    dip_margin: float = Field(
        default=1e-10, gt=0,
        description="A step whose Hermite interpolant of f comes this close to the surface "
        "is searched for a dip inside the step [m].",
    )
    arm_height: float = Field(
        default=1e-12, gt=0,
        description="Height a tip that left the surface must exceed before a return counts "
        "as an impact [m]; must be < dip_margin.",
    )

    @model_validator(mode="after")
    def _arm_below_dip(self) -> SimConfig:
        if self.arm_height >= self.dip_margin:
            raise ValueError(f"arm_height ({self.arm_height:g} m) must be < dip_margin "
                             f"({self.dip_margin:g} m)")
        return self


# ---------------------------------------------------------------------------- batch

BATCH_VARIABLE_KEYS = ("initial.dq", "initial.ddq", "initial.q", "initial.v")
"""Config keys a batch may vary (one sample per robot of the batch)."""

Bound = float | list[float]
"""A scalar (same for every joint) or one value per joint."""


class DistributionConfig(_Strict):
    """How a varied key is sampled: ``{uniform: [lo, hi]}`` or ``{normal: [mean, std]}``."""

    uniform: list[Bound] | None = Field(
        default=None, min_length=2, max_length=2,
        description="[lo, hi], each a scalar or one value per joint, in the unit of the "
        "varied key ([rad] or [rad/s]).",
    )
    normal: list[Bound] | None = Field(
        default=None, min_length=2, max_length=2,
        description="[mean, std], each a scalar or one value per joint, in the unit of the "
        "varied key ([rad] or [rad/s]).",
    )

    @model_validator(mode="after")
    def _one_law(self) -> DistributionConfig:
        if (self.uniform is None) == (self.normal is None):
            raise ValueError("give exactly one of uniform: [lo, hi] or normal: [mean, std]")
        if self.uniform is not None:
            lo, hi = (_as_list(x) for x in self.uniform)
            if len(lo) == len(hi) and any(a > b for a, b in zip(lo, hi)):
                raise ValueError("uniform: lo must be <= hi")
        if self.normal is not None:
            if any(s < 0 for s in _as_list(self.normal[1])):
                raise ValueError("normal: std must be >= 0")
        return self


def _as_list(x: Bound) -> list[float]:
    return list(x) if isinstance(x, list) else [float(x)]


class BatchConfig(_Strict):
    """A batch of robots simulated together, each with its own sampled values."""

    size: int = Field(ge=1, description="Number of robots B in the batch [-].")
    seed: int = Field(default=0, ge=0, description="Seed of numpy's default_rng [-].")
    vary: dict[str, DistributionConfig] = Field(
        default_factory=dict,
        description="Sampled keys (initial.dq, initial.ddq, initial.q, initial.v) and "
        "their distribution; robot 0 ... B-1 get independent samples.",
    )

    @field_validator("vary")
    @classmethod
    def _known_keys(cls, v: dict[str, DistributionConfig]) -> dict[str, DistributionConfig]:
        for key in v:
            if key not in BATCH_VARIABLE_KEYS:
                raise ValueError(f"cannot vary {key!r} (allowed: "
                                 f"{', '.join(BATCH_VARIABLE_KEYS)})")
        return v


# ----------------------------------------------------------------------- experiment

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


class ExperimentConfig(_Strict):
    """A whole experiment: robot, surface, impact law, reference, controller, run."""

    name: str | None = Field(
        default=None,
        description="Run name (letters, digits, _ . + -); default: the config file's stem.",
    )
    robot: RobotConfig = Field(description="The arm.")
    surface: SurfaceConfig = Field(description="The surface struck by the tip.")
    impact: ImpactConfig = Field(description="The impact law.")
    reference: CubicReferenceConfig | None = Field(
        default=None,
        description="The periodic reference q_r(s); may be omitted only with controller "
        "type none and an absolute initial state.",
    )
    controller: ControllerConfig = Field(description="The model-free controller.")
    initial: InitialConfig = Field(description="The initial state.")
    sim: SimConfig = Field(description="Simulation settings.")
    batch: BatchConfig | None = Field(
        default=None, description="Optional batch of robots with sampled initial states."
    )

    @field_validator("name")
    @classmethod
    def _name_ok(cls, v: str | None) -> str | None:
        if v is not None and not _NAME_RE.match(v):
            raise ValueError(f"expected letters, digits and _ . + - (no spaces or "
                             f"slashes), got {v!r}")
        return v


SCHEMA_TAGS: frozenset[str] = frozenset(
    set(SURFACE_TYPES)
    | {"pd", "repetitive", "none"}
    | {"phi_exact", "phi_restitution", "phi_matrix", "gain_vector", "gain_matrix"}
    | {"locked_list", "locked_map"}
    | {"float", "list[float]"}
)
"""Names pydantic inserts in error locations for union members (stripped from messages)."""

MODEL_TAGS: dict[str, type[BaseModel]] = {
    **SURFACE_TYPES,
    "pd": PDControllerConfig,
    "repetitive": RepetitiveControllerConfig,
    "none": NoControllerConfig,
    "phi_restitution": PhiHatRestitution,
}
"""Union tags that select a model, to find the allowed keys for an error location."""
