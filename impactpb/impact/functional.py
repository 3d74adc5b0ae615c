"""The paper's functional form of the impact: Φ(q) of eq. (6) and q̇⁺ for a robot and surface.

Each call builds an :class:`~impactpb.impact.law.ImpactLaw`; hold a law instead to apply the
same impact many times.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from impactpb.impact.arguments import DEFAULT_CONTACT_TOL
from impactpb.impact.law import ImpactLaw
from impactpb.surfaces import Surface

if TYPE_CHECKING:  # typing only: any object with the Robot API works at run time
    from impactpb.robot import Robot

FloatArray = npt.NDArray[np.float64]

__all__ = ["impact_map", "post_impact_velocity"]


def impact_map(
    robot: Robot,
    q: npt.ArrayLike,
    surface: Surface,
    restitution: float,
    contact_tol: float = DEFAULT_CONTACT_TOL,
    check_contact: bool = True,
) -> FloatArray:
    """The impact map Φ(q) = I − (1+e) M⁻¹Jnᵀ(Jn M⁻¹Jnᵀ)⁻¹Jn of eq. (6), ``Jn = n(x(q))ᵀ J(q)``.

    ``q̇⁺ = Φ q̇⁻`` gives ``Jn q̇⁺ = −e Jn q̇⁻`` and keeps the M-orthogonal complement of
    ``M⁻¹Jnᵀ``; ``Φ`` is a projector for e = 0 and an M-isometry (reflection) for e = 1.

    Args:
        robot: The robot (:class:`impactpb.robot.Robot`).
        q: Configuration (n,) or (B, n) [rad] with the tip on the surface.
        surface: The surface (:class:`impactpb.surfaces.Surface`).
        restitution: Newton restitution coefficient e in [0, 1].
        contact_tol: Distance [m] within which the tip counts as on the surface.
        check_contact: Require ``|f(x(q))| ≤ contact_tol``; False evaluates the map with the
            normal of the level set through x(q) (design time, e.g. Φ̂ of eq. (12)).

    Returns:
        Φ (n, n) or (B, n, n) [-].

    Raises:
        ConfigError: ``restitution`` outside [0, 1] or NaN.
        ImpactError: Tip farther than ``contact_tol`` from the surface (the message gives
            the distance), singular contact (``Jn ≈ 0``), or M not positive definite.
        InputError: Shapes do not match the robot.
    """
    law = ImpactLaw(robot, surface, restitution, contact_tol)
    return law.impact_map(q, check_contact=check_contact)


def post_impact_velocity(
    robot: Robot,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    surface: Surface,
    restitution: float,
    contact_tol: float = DEFAULT_CONTACT_TOL,
    check_contact: bool = True,
) -> FloatArray:
    """Joint velocity after an impact, ``q̇⁺`` (unilateral: see :meth:`ImpactLaw.apply`).

    Args:
        robot: The robot (:class:`impactpb.robot.Robot`).
        q: Configuration at the impact (n,) or (B, n) [rad].
        v: Joint velocity before the impact, same shape [rad/s].
        surface: The surface.
        restitution: Newton restitution coefficient e in [0, 1].
        contact_tol: Distance [m] within which the tip counts as on the surface.
        check_contact: Require the tip on the surface.

    Returns:
        q̇⁺, same shape as ``v`` [rad/s] (read-only).

    Raises:
        ConfigError: ``restitution`` outside [0, 1] or NaN.
        ImpactError: Tip off the surface, singular contact, or M not positive definite.
        InputError: Shapes do not match the robot.
    """
    law = ImpactLaw(robot, surface, restitution, contact_tol)
    return law.apply(q, v, check_contact=check_contact).v_post
