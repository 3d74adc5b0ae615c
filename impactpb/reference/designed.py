"""The result of the reference design: the cubic and what the design found.

:class:`DesignedReference` holds the
:class:`~impactpb.reference.cubic.CubicImpactReference` of
:func:`~impactpb.reference.design.design_cubic_reference`, the impact data behind it
(posture, velocities, ``Φ̂``, ``Φ``) and the condition checks: the distance profile and
the constants ``c_v`` (14) and ``c_wmax`` (13), the latter computed on first use.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from impactpb.reference.cubic import CubicImpactReference
from impactpb.reference.protocol import FloatArray

__all__ = ["DesignedReference"]


@dataclass(frozen=True)
class DesignedReference:
    """A designed cubic reference and what the design found (all arrays read-only).

    Attributes:
        reference: The :class:`CubicImpactReference`.
        impact_point: Tip position at impact, world frame ``(3,)`` [m].
        impact_velocity: Tip velocity ``J(q_impact) v_pre`` reached at impact ``(3,)`` [m/s].
        q_impact: ``q_r(0) = q_r(Td)`` ``(n,)`` [rad].
        v_pre: ``q̇_r(Td) = J⁺ v_tip`` ``(n,)`` [rad/s].
        v_post: ``q̇_r(0) = Φ̂ v_pre`` ``(n,)`` [rad/s] (eq. (12)).
        phi_hat: ``Φ̂`` used in eq. (12) ``(n, n)``.
        phi: The model's ``Φ(q_r(Td))`` with the true restitution ``(n, n)`` (eq. (6)).
        restitution: The true restitution coefficient ``e``.
        min_singular_value: Smallest singular value of ``J(q_impact)`` [m/rad].
        normal_impact_speed: ``−nᵀ ẋ_r(Td)`` [m/s], > 0.
        normal_exit_speed: ``nᵀ ẋ_r(0)`` [m/s] (``e`` times the impact speed when Φ̂ = Φ).
        min_distance_free: Smallest ``f`` on the check grid of ``(0, Td)`` [m] (> 0; it
            tends to 0 towards both ends, so it is of the order of the grid spacing
            times the end speeds).
        max_distance_inside: Largest ``f`` on the check grid of ``(Td, Td + Ts]`` [m] (< 0).
        max_travel: Largest distance of the tip from the surface during ``(0, Td)`` [m].
        max_travel_phase: Phase of ``max_travel`` [s].
        c_v: ``c_v`` of eq. (14), Euclidean norm.
        c_v_phase: Phase where it is attained [s].
        c_wmax_estimate: Computes ``c_wmax`` of eq. (13) (see
            :func:`impactpb.reference.distance_condition.distance_condition_constant`);
            read it through :attr:`c_wmax` and :attr:`c_wmax_phase`, computed on first use.
    """

    reference: CubicImpactReference
    impact_point: FloatArray
    impact_velocity: FloatArray
    q_impact: FloatArray
    v_pre: FloatArray
    v_post: FloatArray
    phi_hat: FloatArray
    phi: FloatArray
    restitution: float
    min_singular_value: float
    normal_impact_speed: float
    normal_exit_speed: float
    min_distance_free: float
    max_distance_inside: float
    max_travel: float
    max_travel_phase: float
    c_v: float
    c_v_phase: float
    #: computes the (13) estimate on first use (a search over the reference: build stays
    #: cheap for runs that never ask for it)
    c_wmax_estimate: Callable[[], Any] = field(repr=False, compare=False)

    @functools.cached_property
    def _c_wmax(self) -> Any:
        return self.c_wmax_estimate()

    @property
    def c_wmax(self) -> float:
        """Estimate of ``c_wmax`` of eq. (13), Euclidean norm (computed on first use)."""
        return float(self._c_wmax.value)

    @property
    def c_wmax_phase(self) -> float:
        """Phase ``t`` where ``c_wmax`` is attained [s] (``Td`` for the limit t → Td)."""
        return float(self._c_wmax.phase)

    @property
    def c_wmax_squared(self) -> float:
        """``c_wmax`` for the paper's squared-Euclidean "norm" (the square of :attr:`c_wmax`)."""
        return self.c_wmax**2

    @property
    def c_v_squared(self) -> float:
        """``c_v`` for the paper's squared-Euclidean "norm" (the square of :attr:`c_v`)."""
        return self.c_v**2

    def summary(self) -> dict[str, Any]:
        """Plain-Python summary (floats and lists) for metrics files and reports."""
        return {
            "period": self.reference.period,
            "overrun": self.reference.overrun,
            "impact_point": self.impact_point.tolist(),
            "impact_velocity": self.impact_velocity.tolist(),
            "q_impact": self.q_impact.tolist(),
            "v_pre": self.v_pre.tolist(),
            "v_post": self.v_post.tolist(),
            "phi_hat": self.phi_hat.tolist(),
            "restitution": self.restitution,
            "min_singular_value": self.min_singular_value,
            "normal_impact_speed": self.normal_impact_speed,
            "normal_exit_speed": self.normal_exit_speed,
            "min_distance_free": self.min_distance_free,
            "max_distance_inside": self.max_distance_inside,
            "max_travel": self.max_travel,
            "max_travel_phase": self.max_travel_phase,
            "c_wmax": self.c_wmax,
            "c_wmax_phase": self.c_wmax_phase,
            "c_v": self.c_v,
            "c_v_phase": self.c_v_phase,
        }
