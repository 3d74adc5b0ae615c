"""Design the cubic reference of Section V (eqs. (8)-(14)) from the ``reference`` section.

A design error is prefixed with the reference field at fault (``reference.impact_point:
...``), or with ``reference`` when no single field is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.config.schema_control import CubicReferenceConfig, PhiHatRestitution
from impactpb.errors import ReferenceDesignError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.reference import DesignedReference
    from impactpb.robot import Robot
    from impactpb.surfaces import Surface

__all__ = ["design_reference", "neutral_configuration"]

FloatArray = np.ndarray[Any, np.dtype[np.float64]]


def neutral_configuration(robot: Robot) -> FloatArray:
    """The robot's neutral configuration (zeros for revolute/prismatic joints), clipped.

    Args:
        robot: The arm.

    Returns:
        ``(n,)`` joint positions within the joint limits [rad] (or [m]).
    """
    q = np.zeros(int(robot.n))
    lo = np.asarray(robot.lower_limits, dtype=float)
    hi = np.asarray(robot.upper_limits, dtype=float)
    return np.clip(q, lo, hi)


def _phi_hat_argument(ref: CubicReferenceConfig) -> Any:
    """``phi_hat`` as the design takes it: ``"exact"``, ``{"restitution": e}`` or an array."""
    if isinstance(ref.phi_hat, PhiHatRestitution):
        return {"restitution": ref.phi_hat.restitution}
    if isinstance(ref.phi_hat, list):
        return np.asarray(ref.phi_hat, dtype=float)
    if not isinstance(ref.phi_hat, str) or ref.phi_hat == "adaptive":
        return "exact"  # adaptive: starts from Φ(q_r(Td)) (config.build_perturbed)
    return ref.phi_hat


def _field_error(err: ReferenceDesignError) -> ReferenceDesignError | None:
    """``err`` prefixed with the reference field at fault, or None if already prefixed."""
    text = str(err)
    if text.startswith("reference"):
        return None
    where = "reference"
    for key in ("impact_point", "impact_velocity"):
        if text.startswith(key.replace("_", " ")):
            where = f"reference.{key}"
    return ReferenceDesignError(f"{where}: {text}")


def design_reference(
    robot: Robot, surface: Surface, ref: CubicReferenceConfig, restitution: float
) -> DesignedReference:
    """Design the reference of the config.

    Args:
        robot: The arm.
        surface: The struck surface.
        ref: The ``reference`` section.
        restitution: The impact law's coefficient of restitution e [-].

    Returns:
        The design (the reference and its conditions).

    Raises:
        ReferenceDesignError: The design fails (IK onto the impact point, the impact point is
            not on the surface, the reference leaves the free side, ...); the message
            starts with the field at fault.
    """
    from impactpb.reference import design_cubic_reference

    q_seed = (
        np.asarray(ref.q_seed, dtype=float)
        if ref.q_seed is not None
        else neutral_configuration(robot)
    )
    try:
        return design_cubic_reference(
            robot,
            surface,
            impact_point=np.asarray(ref.impact_point, dtype=float),
            impact_velocity=np.asarray(ref.impact_velocity, dtype=float),
            period=ref.period,
            overrun=ref.overrun,
            q_seed=q_seed,
            restitution=restitution,
            phi_hat=_phi_hat_argument(ref),
        )
    except ReferenceDesignError as err:
        prefixed = _field_error(err)
        if prefixed is None:
            raise
        raise prefixed from err
