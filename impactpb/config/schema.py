"""Pydantic schema of a whole impactpb experiment config (``docs/architecture.md``).

The schema is strict: unknown keys are errors, numbers must be numbers (``"5"`` is not
``5``; a YAML ``true`` is not ``1.0``), integers must be integers, NaN and infinity are
rejected. Checks that need the robot (the number of joints ``n``: gains, seeds, initial
state, ``phi_hat``) are made by :meth:`impactpb.config.Experiment.build`, not here, so
that the schema can be validated without loading Pinocchio.

A config is a mapping with the sections (each defined in its own ``schema_*`` module)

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
plant       optional ``{restitution, robot, torque_limit, delay, noise, friction, seed}``:
            the simulated plant's differences from the nominal model
========== ==========================================================================

Every field's description (``Field(description=...)``) states its unit; they are
visible with ``ExperimentConfig.model_json_schema()``.
"""

from __future__ import annotations

import re

from pydantic import BaseModel, Field, field_validator

from impactpb.config.schema_adaptive import PhiHatAdaptive
from impactpb.config.schema_base import StrictModel
from impactpb.config.schema_control import (
    CONTROLLER_TYPES,
    GAIN_TAGS,
    PHI_HAT_TAGS,
    ControllerConfig,
    CubicReferenceConfig,
    PhiHatRestitution,
)
from impactpb.config.schema_plant import PlantConfig
from impactpb.config.schema_robot import LOCKED_JOINTS_TAGS, RobotConfig
from impactpb.config.schema_run import BOUND_TAGS, BatchConfig, InitialConfig, SimConfig
from impactpb.config.schema_surface import SURFACE_TYPES, ImpactConfig, SurfaceConfig

__all__ = ["MODEL_TAGS", "SCHEMA_TAGS", "ExperimentConfig"]

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


class ExperimentConfig(StrictModel):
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
    plant: PlantConfig | None = Field(
        default=None, description="How the simulated plant differs from the nominal model "
        "(restitution, link masses, torque limit, delay, noise, friction); null: it is the "
        "nominal model."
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
    | set(CONTROLLER_TYPES)
    | PHI_HAT_TAGS
    | GAIN_TAGS
    | LOCKED_JOINTS_TAGS
    | BOUND_TAGS
)
"""Names pydantic inserts in error locations for union members (stripped from messages)."""

MODEL_TAGS: dict[str, type[BaseModel]] = {
    **SURFACE_TYPES,
    **CONTROLLER_TYPES,
    "phi_restitution": PhiHatRestitution,
    "phi_adaptive": PhiHatAdaptive,
}
"""Union tags that select a model, to find the allowed keys for an error location."""
