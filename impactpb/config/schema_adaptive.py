"""Schema of the adaptive Φ̂ of eq. (12): ``reference.phi_hat: {type: adaptive, ...}``.

``phi_hat: adaptive`` is the same with the defaults below. The reference starts from the
design's Φ̂₀ (the impact map with the assumed ``impact.restitution``) and re-estimates Φ̂
from the measured pre/post-impact velocities at every impact
(:mod:`impactpb.reference.adaptive_phi`).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from impactpb.config.schema_base import StrictModel

__all__ = ["PhiHatAdaptive"]


class PhiHatAdaptive(StrictModel):
    """Φ̂ estimated online by recursive least squares with forgetting."""

    type: Literal["adaptive"] = Field(default="adaptive", description="Adaptive Φ̂.")
    forgetting: float = Field(
        default=0.5, gt=0.0, le=1.0,
        description="Forgetting factor λ in (0, 1] of the least squares [-]: the weight of "
        "an impact k cycles old is λ^k.",
    )
    prior_weight: float = Field(
        default=1e-3, gt=0.0,
        description="Weight of the initial Φ̂₀ as a squared normal joint speed [(rad/s)²] "
        "(small: the first impact replaces the guess).",
    )
    posture_scale: float | None = Field(
        default=0.05, gt=0.0,
        description="Distance |q − q_r(Td)| of an impact posture [rad] at which its pair's "
        "weight has fallen to 1/e (impacts far from the designed posture have another "
        "constraint normal); null: every pair inside (19) weighs 1.",
    )
