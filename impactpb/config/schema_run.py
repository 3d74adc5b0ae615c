"""Schema of the run: the ``initial`` state, the ``sim`` settings and the optional ``batch``."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from impactpb.config.schema_base import StrictModel

__all__ = [
    "BATCH_VARIABLE_KEYS",
    "BOUND_TAGS",
    "BatchConfig",
    "Bound",
    "DistributionConfig",
    "InitialConfig",
    "SimConfig",
]


# -------------------------------------------------------------------------- initial


class InitialConfig(StrictModel):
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


class SimConfig(StrictModel):
    """Simulation settings: digital control at control_rate, RK4 substeps, event location."""

    duration: float = Field(gt=0, description="Simulated time [s].")
    control_rate: float | Literal["auto"] = Field(
        default=1000.0,
        description="Controller rate, zero-order hold [Hz], > 0; or auto: the lowest rate "
        "from 1 to 10 kHz at which the gain rule gives its full bandwidth (docs/gains.md), "
        "picked when the experiment is built.",
    )
    substeps: int = Field(default=1, ge=1, description="RK4 steps per control tick [-].")
    threads: int | None = Field(
        default=None, ge=1,
        description="OpenMP threads of the simulator's compiled kernel, shared by the "
        "robots of a batch (at most one per robot) [-]; null = 1 below 256 robots, else "
        "OMP_NUM_THREADS when set, else every core.",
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
        description="Log every log_every-th control tick [-] (events are always logged); "
        "above 1, metrics.json leaves V2 (34) null, its integrals need every tick.",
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
    accuracy: Literal["warn", "strict"] = Field(
        default="warn",
        description="What an integration-error estimate above its tolerance does [-]: warn "
        "(metrics.json accuracy.ok = false and a warning line) or strict (the run fails). "
        "The estimate comes from step doubling on sampled steps and the energy balance.",
    )

    @field_validator("control_rate", mode="before")
    @classmethod
    def _rate_or_auto(cls, v: object) -> object:
        """A positive finite number or 'auto' (one message, not one per union member)."""
        if v == "auto":
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"expected a number [Hz] or 'auto', got {v!r}")
        if not math.isfinite(v):
            raise ValueError(f"expected a finite number, got {v!r}")
        if not v > 0:
            raise ValueError(f"expected a value > 0.0, got {v!r}")
        return float(v)

    @property
    def rate(self) -> float:
        """``control_rate`` [Hz] once resolved (the build replaces 'auto' by the rate)."""
        if self.control_rate == "auto":
            raise ValueError("sim.control_rate: 'auto' is resolved when the experiment is "
                             "built (Experiment.build)")
        return float(self.control_rate)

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

BOUND_TAGS = frozenset({"float", "list[float]"})
"""Names pydantic inserts in error locations for the members of :data:`Bound`."""


def _as_list(x: Bound) -> list[float]:
    """A bound as a list (a scalar becomes one value)."""
    return list(x) if isinstance(x, list) else [float(x)]


class DistributionConfig(StrictModel):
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


class BatchConfig(StrictModel):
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
