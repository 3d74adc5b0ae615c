"""Design of the cubic reference of Section V from a tip impact point and velocity.

:func:`design_cubic_reference` follows Section II-E of the paper in the steps

1. the impact posture ``q_r(0) = q_r(Td)`` (eq. (10)): IK from ``q_seed`` onto the impact
   point, which must be on the surface (``|f| ≤ 1e-5 × the arm's reach``, at least 1e-6 m,
   eq. (11); :func:`contact_tolerance`) and is then projected onto it, away from
   singularities (:func:`impact_posture`);
2. the pre-impact velocity ``q̇_r(Td) = J⁺ v_tip``, the least-norm joint velocity, which
   must reproduce the requested tip velocity (to 1e-6 m/s) and enter the surface
   (``nᵀ v_tip < 0``) (:func:`pre_impact_velocity`);
3. the restart velocity ``q̇_r(0) = Φ̂ q̇_r(Td)`` (eq. (12)), ``Φ̂`` the model's impact map
   at the posture (``"exact"``, with the true restitution), the impact map with an assumed
   restitution (``{"restitution": ê}``) or a given matrix (:mod:`impactpb.reference.phi_hat`);
4. the cubic coefficients from these end conditions
   (:class:`~impactpb.reference.cubic.CubicImpactReference`);
5. the checks: the tip in free space on ``(0, Td)`` and inside the surface on
   ``(Td, Td + Ts]`` (``samples`` phases per interval plus the signs of ``ḟ`` at the
   ends, :func:`~impactpb.reference.distance_profile.check_distance_profile`), then the
   constants ``c_v`` (14) and, on first use, ``c_wmax`` (13).

The robot model is used here *once*, at design time (IK, the Jacobian, Φ̂ from the impact
map); the controllers never see it.

Example:
    The Section V design of ``configs/paper_2link.yaml`` (tip at the wall ``x = −0.2`` m
    below the base, elbow on the free side, a 0.7 m/s normal blow, 0.13 m stroke,
    ``c_wmax ≈ 1.97``, ``c_v ≈ 5.09``)::

        wall = Plane(point=(-0.2, 0, 0), normal=(1, 0, 0))
        design = design_cubic_reference(
            robot, wall, impact_point=(-0.2, -0.3, 0), impact_velocity=(-0.7, 0, 0),
            period=1.0, overrun=0.3, q_seed=(-1.4, -1.9), restitution=0.5)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from impactpb.errors import ConfigError, ImpactPBError, ReferenceDesignError
from impactpb.impact import validate_restitution
from impactpb.reference.arguments import frozen, positive_time, vector
from impactpb.reference.condition_window import ConditionConstant
from impactpb.reference.cubic import CubicImpactReference
from impactpb.reference.designed import DesignedReference
from impactpb.reference.distance_condition import (
    DEFAULT_CWMAX_SAMPLES,
    DEFAULT_CWMAX_TIMES,
    distance_condition_constant,
)
from impactpb.reference.distance_profile import (
    DEFAULT_CONDITION_SAMPLES,
    DistanceProfile,
    check_distance_profile,
)
from impactpb.reference.phi_hat import PhiHatSpec, impact_map_at, phi_hat_estimate
from impactpb.reference.protocol import FloatArray
from impactpb.reference.velocity_condition import velocity_condition_constant

__all__ = [
    "ImpactVelocity",
    "contact_tolerance",
    "design_cubic_reference",
    "impact_posture",
    "pre_impact_velocity",
]

#: Smallest tolerance on |f| of an impact point accepted as "on the surface" [m].
CONTACT_TOL = 1e-6
#: The tolerance per metre of the arm's reach (``Robot.reach``): 10 µm on a 1 m arm [-].
CONTACT_TOL_REL = 1e-5
#: An impact point farther than this from the surface is projected onto it [m] (nearer:
#: used as given, so that a design on the surface is reproduced bit for bit).
PROJECT_TOL = 1e-12

#: Largest tip-velocity error accepted for the least-norm joint velocity J⁺ v [m/s].
VELOCITY_TOL = 1e-6


@dataclass(frozen=True)
class ImpactVelocity:
    """The pre-impact velocity of step 2 and the tip kinematics at the impact posture.

    Attributes:
        v_pre: ``q̇_r(Td) = J⁺ v_tip`` ``(n,)`` [rad/s].
        tip_velocity: ``J v_pre``, the tip velocity reached ``(3,)`` [m/s].
        tip_position: ``x(q_impact)`` ``(3,)`` [m].
        normal: Surface normal at the tip ``(3,)`` (into free space).
        jacobian: Tip Jacobian ``J(q_impact)`` ``(3, n)`` [m/rad].
        normal_speed: ``nᵀ J v_pre`` [m/s], < 0.
    """

    v_pre: FloatArray
    tip_velocity: FloatArray
    tip_position: FloatArray
    normal: FloatArray
    jacobian: FloatArray
    normal_speed: float


def contact_tolerance(robot: Any) -> float:
    """Largest ``|f|`` [m] of an impact point accepted as on the surface, scaled with the arm.

    ``max(CONTACT_TOL, CONTACT_TOL_REL · reach)``: a point typed to six decimals, or copied
    from a printout of the tip position, is a few µm off a curved surface; what counts as
    "on it" is relative to the arm's size (the paper arm, 0.55 m: 5.5 µm; the UR10, 1.75 m:
    17.5 µm).
    """
    reach = float(getattr(robot, "reach", 0.0))
    return max(CONTACT_TOL, CONTACT_TOL_REL * reach)


def impact_posture(
    robot: Any, surface: Any, point: FloatArray, q_seed: FloatArray, min_singular_value: float
) -> tuple[FloatArray, float]:
    """Step 1: ``q_r(0) = q_r(Td)`` by IK onto the impact point (eqs. (10)-(11)).

    Args:
        robot: The robot.
        surface: The surface.
        point: Tip position at impact ``(3,)`` [m], on the surface.
        q_seed: IK seed ``(n,)`` [rad]; selects the posture (elbow up / down).
        min_singular_value: Smallest accepted singular value of ``J`` [m/rad].

    Returns:
        The posture ``(n,)`` [rad] and the smallest singular value of ``J`` there [m/rad].

    Raises:
        ReferenceDesignError: If the point is off the surface or out of reach, or the
            posture is near a singularity.
    """
    f_point = float(surface.distance(point))
    tol = contact_tolerance(robot)
    if abs(f_point) > tol:
        raise ReferenceDesignError(
            f"impact point {point.tolist()} m is not on the surface: signed distance "
            f"f = {f_point:.6g} m (|f| must be <= {tol:.3g} m, {CONTACT_TOL_REL:g} × the "
            f"arm's reach {float(getattr(robot, 'reach', 0.0)):.3g} m, at least "
            f"{CONTACT_TOL:g} m)"
        )
    if abs(f_point) > PROJECT_TOL:  # onto the surface: the impact map and simulator agree
        point = point - f_point * np.asarray(surface.normal(point), dtype=np.float64)
    try:
        q_impact = np.asarray(robot.inverse_kinematics(point, q_seed), dtype=np.float64)
    except ImpactPBError as err:
        raise ReferenceDesignError(
            f"impact point {point.tolist()} m cannot be reached from q_seed "
            f"{q_seed.tolist()}: {err}"
        ) from err
    sigma = float(robot.min_singular_value(q_impact))
    if sigma < min_singular_value:
        raise ReferenceDesignError(
            f"impact posture q = {q_impact.tolist()} rad is near a singularity: smallest "
            f"singular value of J is {sigma:.3e} m/rad < {min_singular_value:g} m/rad"
        )
    return q_impact, sigma


def pre_impact_velocity(
    robot: Any, surface: Any, q_impact: FloatArray, v_tip: FloatArray
) -> ImpactVelocity:
    """Step 2: ``q̇_r(Td) = J⁺ v_tip``, reaching ``v_tip`` and entering the surface.

    Args:
        robot: The robot.
        surface: The surface.
        q_impact: The impact posture ``(n,)`` [rad].
        v_tip: Desired tip velocity just before impact ``(3,)`` [m/s].

    Returns:
        The :class:`ImpactVelocity`.

    Raises:
        ReferenceDesignError: If the arm cannot produce ``v_tip`` there or it does not
            enter the surface.
    """
    jac = np.asarray(robot.tip_jacobian(q_impact), dtype=np.float64)
    v_pre, *_ = np.linalg.lstsq(jac, v_tip, rcond=None)  # least-norm J⁺ v_tip
    achieved = jac @ v_pre
    miss = float(np.linalg.norm(achieved - v_tip))
    if miss > VELOCITY_TOL:
        raise ReferenceDesignError(
            f"impact velocity {v_tip.tolist()} m/s is not achievable at the impact posture: "
            f"the closest tip velocity J q̇ is {np.round(achieved, 9).tolist()} m/s (error "
            f"{miss:.3e} m/s); give a velocity the arm can produce there (e.g. in the plane "
            f"of a planar arm)"
        )
    x_impact = np.asarray(robot.tip_position(q_impact), dtype=np.float64)
    normal = np.asarray(surface.normal(x_impact), dtype=np.float64)
    vn = float(normal @ achieved)
    if not vn < -VELOCITY_TOL:
        raise ReferenceDesignError(
            f"impact velocity {v_tip.tolist()} m/s does not enter the surface: its normal "
            f"component n·v = {vn:+.6g} m/s must be < 0 (below -{VELOCITY_TOL:g} m/s; "
            f"n = {normal.tolist()} points into free space)"
        )
    return ImpactVelocity(np.asarray(v_pre, dtype=np.float64), achieved, x_impact, normal, jac, vn)


def _check_samples(samples: object) -> int:
    """The number of phases per interval of step 5, an integer >= 2000."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2000:
        raise ConfigError("samples", f"expected an integer >= 2000, got {samples!r}")
    return samples


def _designed(
    reference: CubicImpactReference, pre: ImpactVelocity, phi: tuple[FloatArray, FloatArray],
    restitution: float, sigma: float, profile: DistanceProfile, c_v: ConditionConstant,
    c_wmax: functools.partial[ConditionConstant],
) -> DesignedReference:
    """The :class:`DesignedReference` of the steps' results (``phi = (Φ̂, Φ)``)."""
    exit_speed = float(pre.normal @ (pre.jacobian @ reference.v_post))
    return DesignedReference(
        reference=reference, impact_point=frozen(pre.tip_position),
        impact_velocity=frozen(pre.tip_velocity), q_impact=reference.q_impact,
        v_pre=reference.v_pre, v_post=reference.v_post, phi_hat=frozen(phi[0]),
        phi=frozen(phi[1]), restitution=restitution, min_singular_value=sigma,
        normal_impact_speed=-pre.normal_speed, normal_exit_speed=exit_speed,
        min_distance_free=profile.min_free, max_distance_inside=profile.max_inside,
        max_travel=profile.max_travel, max_travel_phase=profile.max_travel_phase,
        c_v=c_v.value, c_v_phase=c_v.phase, c_wmax_estimate=c_wmax,
    )


def design_cubic_reference(
    robot: Any, surface: Any, impact_point: ArrayLike, impact_velocity: ArrayLike,
    period: float, overrun: float, q_seed: ArrayLike, restitution: float,
    phi_hat: PhiHatSpec = "exact", *, min_singular_value: float = 1e-3,
    samples: int = DEFAULT_CONDITION_SAMPLES, cwmax_times: int = DEFAULT_CWMAX_TIMES,
    cwmax_samples: int = DEFAULT_CWMAX_SAMPLES, seed: int = 0,
) -> DesignedReference:
    """Design the cubic reference of Section V (the steps of the module docstring).

    Args:
        robot: The :class:`impactpb.robot.Robot` (used here only, never by controllers).
        surface: The surface (:class:`impactpb.surfaces.Surface`).
        impact_point: Tip position at impact, world frame ``(3,)`` [m].
        impact_velocity: Desired tip velocity just before impact ``(3,)`` [m/s].
        period: Desired cycle time ``Td`` [s].
        overrun: ``Ts`` [s].
        q_seed: IK seed ``(n,)`` [rad]; selects the posture (elbow up / down).
        restitution: True restitution coefficient ``e`` of the plant, in ``[0, 1]``.
        phi_hat: ``"exact"``, ``{"restitution": ê}`` or an ``(n, n)`` matrix.
        min_singular_value: Smallest accepted singular value of ``J(q_impact)`` [m/rad].
        samples: Phases per interval of the free-space / inside checks (>= 2000).
        cwmax_times: Phases of the ``c_wmax`` estimator.
        cwmax_samples: Random surface configurations per phase of that estimator.
        seed: Seed of the estimator's random samples (the design is deterministic).

    Returns:
        The :class:`DesignedReference`.

    Raises:
        ConfigError: If an argument has the wrong shape or range.
        ReferenceDesignError: If the design violates a condition (the message says which,
            where, and by how much).
    """
    point = vector(impact_point, "reference.impact_point", 3, " [m]")
    v_tip = vector(impact_velocity, "reference.impact_velocity", 3, " [m/s]")
    td = positive_time(period, "reference.period")
    ts = positive_time(overrun, "reference.overrun")
    seed_q = vector(q_seed, "reference.q_seed", int(robot.n), " [rad]")
    e = validate_restitution(restitution, "impact.restitution")
    _check_samples(samples)
    q_impact, sigma = impact_posture(robot, surface, point, seed_q, min_singular_value)
    pre = pre_impact_velocity(robot, surface, q_impact, v_tip)
    phi_true = impact_map_at(robot, surface, q_impact, e)  # Φ(q_r(Td)), eq. (6)
    phi_h = phi_hat_estimate(robot, surface, q_impact, phi_hat, phi_true)
    v_post = phi_h @ pre.v_pre  # eq. (12)
    reference = CubicImpactReference(q_impact, v_post, pre.v_pre, td, ts)
    profile = check_distance_profile(robot, surface, reference, samples)
    c_v = velocity_condition_constant(reference)  # eq. (14)
    c_w = functools.partial(  # eq. (13), computed on first use
        distance_condition_constant, robot, surface, reference, times=cwmax_times,
        samples=cwmax_samples, seed=seed,
    )
    return _designed(reference, pre, (phi_h, phi_true), e, sigma, profile, c_v, c_w)
