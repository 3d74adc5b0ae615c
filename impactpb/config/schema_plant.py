"""Schema of the ``plant`` section: how the simulated plant differs from the nominal model.

The ``robot`` and ``impact`` sections are what the reference design and the controller
assume; ``plant`` (optional; omitted or null: the plant is the nominal model) changes only
what the simulator integrates (:mod:`impactpb.sim.perturbations`):

============== ==========================================================================
restitution    the plant's e [-]: a number in [0, 1], or ``{uniform: [lo, hi]}`` drawn
               at every impact
robot          ``{urdf, mass_scale, inertia_scale}``: another URDF for the plant's arm,
               and factors on every link's mass and rotational inertia about its centre of
               mass (one number, or one per joint's child link)
torque_limit   saturation ``|τ_j| ≤ τ_max`` [N·m] (one number or one per joint)
delay          measurement delay in whole control ticks
noise          ``{q [rad], v [rad/s]}``: standard deviations of Gaussian measurement noise
friction       ``{viscous [N·m·s/rad], coulomb [N·m], coulomb_speed [rad/s]}``
seed           seed of the random draws (restitution, noise)
engine         ``impactpb`` (rigid impacts) or ``mujoco`` (soft contact,
               :mod:`impactpb.mujoco_engine`)
contact_time   duration of one MuJoCo contact [s]
============== ==========================================================================
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from impactpb.config.schema_base import StrictModel

__all__ = [
    "PlantConfig",
    "PlantFriction",
    "PlantNoise",
    "PlantRobotScale",
    "RestitutionUniform",
]

_PerJoint = float | list[float]


def _check_values(v: _PerJoint | None, positive: bool) -> _PerJoint | None:
    """Every value >= 0 (> 0 with ``positive``), a nonempty list."""
    if v is None:
        return v
    values = v if isinstance(v, list) else [v]
    if not values:
        raise ValueError("expected a number or a nonempty list")
    bad = [x for x in values if (x <= 0.0 if positive else x < 0.0)]
    if bad:
        raise ValueError(f"expected values {'> 0' if positive else '>= 0'}, got {bad[0]:g}")
    return v


class RestitutionUniform(StrictModel):
    """A restitution drawn from the uniform distribution U(lo, hi) at every impact."""

    uniform: list[float] = Field(description="[lo, hi] with 0 <= lo <= hi <= 1 [-].")

    @field_validator("uniform")
    @classmethod
    def _bounds(cls, v: list[float]) -> list[float]:
        if len(v) != 2 or not 0.0 <= v[0] <= v[1] <= 1.0:
            raise ValueError(f"expected [lo, hi] with 0 <= lo <= hi <= 1, got {v}")
        return v


class PlantRobotScale(StrictModel):
    """The plant's arm: another URDF and/or scale factors on its links.

    The design and the controller use the nominal arm.
    """

    urdf: str | None = Field(
        default=None, description="A different URDF for the plant's arm [path, relative to "
        "the config file]: loaded with the robot section's tip frame, gravity, locked joints, "
        "package dirs and damping; its joints must be the nominal arm's, by name and order; "
        "null: the nominal URDF."
    )
    mass_scale: _PerJoint = Field(
        default=1.0, description="Factor on each link's mass [-]: one value for all, or "
        "one per joint (the link that joint moves, with its fixed children)."
    )
    inertia_scale: _PerJoint = Field(
        default=1.0, description="Factor on each link's rotational inertia about its "
        "centre of mass [-], one value or one per joint."
    )

    @field_validator("mass_scale", "inertia_scale")
    @classmethod
    def _positive(cls, v: _PerJoint) -> _PerJoint:
        _check_values(v, positive=True)
        return v


class PlantNoise(StrictModel):
    """Gaussian noise on what the controller measures (independent per joint and tick)."""

    q: float = Field(default=0.0, ge=0.0, description="Position noise std [rad].")
    v: float = Field(default=0.0, ge=0.0, description="Velocity noise std [rad/s].")


class PlantFriction(StrictModel):
    """Joint friction ``τ_f = −d q̇ − F_c tanh(q̇ / v_s)`` of the plant."""

    viscous: _PerJoint = Field(
        default=0.0, description="Viscous coefficient d added to the plant's joint "
        "damping [N·m·s/rad], one value or one per joint."
    )
    coulomb: _PerJoint = Field(
        default=0.0, description="Coulomb torque F_c [N·m], one value or one per joint."
    )
    coulomb_speed: float = Field(
        default=0.01, gt=0.0, description="Smoothing speed v_s of tanh(q̇ / v_s) [rad/s]."
    )

    @field_validator("viscous", "coulomb")
    @classmethod
    def _nonnegative(cls, v: _PerJoint) -> _PerJoint:
        _check_values(v, positive=False)
        return v


class PlantConfig(StrictModel):
    """How the simulated plant differs from what the reference and the controller assume."""

    restitution: float | RestitutionUniform | None = Field(
        default=None, description="The plant's restitution e [-] (in [0, 1]), or "
        "{uniform: [lo, hi]} drawn per impact; null: impact.restitution."
    )
    robot: PlantRobotScale | None = Field(
        default=None, description="Scale factors on the plant arm's link masses and "
        "inertias; null: the nominal arm."
    )
    torque_limit: _PerJoint | None = Field(
        default=None, description="Actuator saturation |τ_j| <= τ_max [N·m], one value "
        "or one per joint; null: none."
    )
    delay: int = Field(default=0, ge=0, description="Measurement delay [control ticks].")
    noise: PlantNoise | None = Field(default=None, description="Measurement noise.")
    friction: PlantFriction | None = Field(default=None, description="Joint friction.")
    seed: int = Field(default=0, ge=0, description="Seed of the random draws.")
    engine: Literal["impactpb", "mujoco"] = Field(
        default="impactpb", description="What integrates the plant [-]: impactpb (rigid "
        "impacts with Newton restitution, the paper's model) or mujoco (MuJoCo's soft "
        "contact, the mujoco extra; one robot; of the perturbations only restitution, robot "
        "and viscous friction)."
    )
    contact_time: float | None = Field(
        default=None, gt=0, description="Duration of one MuJoCo contact [s] (engine: "
        "mujoco); null: 2 ms, or 4 MuJoCo steps if that is longer."
    )

    @field_validator("restitution")
    @classmethod
    def _restitution(cls, v: float | RestitutionUniform | None
                     ) -> float | RestitutionUniform | None:
        if isinstance(v, float) and not 0.0 <= v <= 1.0:
            raise ValueError(f"expected a value in [0, 1], got {v:g}")
        return v

    @field_validator("torque_limit")
    @classmethod
    def _limit(cls, v: _PerJoint | None) -> _PerJoint | None:
        return _check_values(v, positive=True)
