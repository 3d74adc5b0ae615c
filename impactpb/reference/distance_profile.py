"""The free-flight and overrun checks of a reference (Section II-E, after eq. (11)).

Between the impacts the reference is not on the surface: the tip is in free space on
``(0, Td)`` and, so that a late robot is still pulled into the surface, inside it on
``(Td, Td + Ts]``. :func:`check_distance_profile` checks both, in the order

1. the tip leaves the surface right after the impact (:func:`check_leaves_surface`),
2. it hits the surface at ``Td`` (:func:`check_hits_surface`),
3. it is in free space on the grid of ``(0, Td)`` (:func:`check_free_flight`),
4. it is inside the surface on the grid of ``(Td, Td + Ts]`` (:func:`check_inside_overrun`),

and reports the distances (:class:`DistanceProfile`) with the stroke refined by
golden-section search (:func:`max_travel`). Uses the robot model: design time only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from impactpb.errors import ReferenceDesignError
from impactpb.reference.golden_section import golden_max
from impactpb.reference.protocol import FloatArray, Reference
from impactpb.reference.surface_kinematics import distance_and_gradient, tip_distance

__all__ = [
    "DEFAULT_CONDITION_SAMPLES",
    "DistanceProfile",
    "check_distance_profile",
    "check_free_flight",
    "check_hits_surface",
    "check_inside_overrun",
    "check_leaves_surface",
    "max_travel",
]

#: Phases per interval in :func:`check_distance_profile`.
DEFAULT_CONDITION_SAMPLES = 4000
#: |ḟ| below this counts as tangent to the surface [m/s].
RATE_TOL = 1e-9


@dataclass(frozen=True)
class DistanceProfile:
    """Signed distance of the reference tip ``f(x(q_r(s)))`` on the check grids.

    Attributes:
        min_free: Smallest ``f`` on the grid of ``(0, Td)`` [m].
        min_free_phase: Its phase [s].
        max_inside: Largest ``f`` on the grid of ``(Td, Td + Ts]`` [m].
        max_inside_phase: Its phase [s].
        max_travel: Largest ``f`` on ``(0, Td)`` (refined between grid points) [m].
        max_travel_phase: Its phase [s].
        rate_start: ``ḟ`` at ``s = 0⁺`` [m/s].
        rate_impact: ``ḟ`` at ``s = Td⁻`` [m/s].
    """

    min_free: float
    min_free_phase: float
    max_inside: float
    max_inside_phase: float
    max_travel: float
    max_travel_phase: float
    rate_start: float
    rate_impact: float


def distance_rate(robot: Any, surface: Any, reference: Reference, s: float) -> float:
    """``ḟ = ∇_q f · q̇_r`` [m/s] of the reference tip at the phase ``s`` [s]."""
    q, v, _ = reference.evaluate(np.array([s]))
    _, g = distance_and_gradient(robot, surface, q)
    return float(g[0] @ v[0])


def reference_distance(robot: Any, surface: Any, reference: Reference, s: FloatArray) -> FloatArray:
    """``f(x(q_r(s)))`` [m] of the reference tip at the phases ``s`` ``(M,)`` [s]."""
    return tip_distance(robot, surface, reference.evaluate(s)[0])


def check_leaves_surface(robot: Any, surface: Any, reference: Reference) -> float:
    """The tip leaves the surface after the impact: ``ḟ(0⁺) > 0``, or curves away.

    When ``|ḟ(0⁺)| ≤ 1e-9`` m/s (e.g. for ``ê = 0``) ``f̈(0⁺) > 0`` is required,
    estimated by a forward difference of ``ḟ`` over ``1e-6 Td``.

    Returns:
        ``ḟ(0⁺)`` [m/s].

    Raises:
        ReferenceDesignError: If the post-impact velocity points into the surface or
            the tip slides along it.
    """
    rate_start = distance_rate(robot, surface, reference, 0.0)
    if rate_start < -RATE_TOL:
        raise ReferenceDesignError(
            f"the reference enters the surface right after the impact: df/dt(0+) = "
            f"{rate_start:.6g} m/s < 0 (the post-impact velocity q̇_r(0) = Φ̂ q̇_r(Td) points "
            f"into the surface; check phi_hat)"
        )
    if rate_start <= RATE_TOL:
        h = 1e-6 * float(reference.period)
        curvature = (distance_rate(robot, surface, reference, h) - rate_start) / h
        if not curvature > 0.0:
            raise ReferenceDesignError(
                f"the reference does not leave the surface after the impact: df/dt(0+) = "
                f"{rate_start:.3g} m/s and d2f/dt2(0+) = {curvature:.3g} m/s^2 (the tip "
                f"slides along or into the surface)"
            )
    return rate_start


def check_hits_surface(robot: Any, surface: Any, reference: Reference) -> float:
    """The tip hits the surface at ``Td``: ``ḟ(Td⁻) < 0``.

    Returns:
        ``ḟ(Td⁻)`` [m/s].

    Raises:
        ReferenceDesignError: If the tip does not move into the surface at ``Td``.
    """
    td = float(reference.period)
    rate_impact = distance_rate(robot, surface, reference, td)
    if not rate_impact < 0.0:
        raise ReferenceDesignError(
            f"the reference does not hit the surface at Td = {td:g} s: df/dt(Td-) = "
            f"{rate_impact:.6g} m/s must be < 0"
        )
    return rate_impact


def check_free_flight(
    robot: Any, surface: Any, reference: Reference, samples: int
) -> tuple[FloatArray, FloatArray]:
    """The tip is in free space, ``f > 0``, at ``s_k = Td·k/(N+1)``, ``k = 1…N``.

    Returns:
        The phases ``s_k`` [s] and the distances ``f`` [m], ``(N,)`` each.

    Raises:
        ReferenceDesignError: At the deepest grid phase with ``f ≤ 0``.
    """
    td = float(reference.period)
    s_free = td * np.arange(1, samples + 1) / (samples + 1)
    f_free = reference_distance(robot, surface, reference, s_free)
    bad = np.flatnonzero(~(f_free > 0.0))
    if bad.size:
        k = int(bad[np.argmin(f_free[bad])])
        raise ReferenceDesignError(
            f"the reference tip reaches the surface during the free flight: f = "
            f"{f_free[k]:.6g} m at s = {s_free[k]:.6g} s (first at s = {s_free[bad[0]]:.6g} s); "
            f"f must be > 0 for 0 < s < Td = {td:g} s"
        )
    return s_free, f_free


def check_inside_overrun(
    robot: Any, surface: Any, reference: Reference, samples: int
) -> tuple[FloatArray, FloatArray]:
    """The tip is inside the surface, ``f < 0``, at ``s_k = Td + Ts·k/N``, ``k = 1…N``.

    Returns:
        The phases ``s_k`` [s] and the distances ``f`` [m], ``(N,)`` each.

    Raises:
        ReferenceDesignError: At the grid phase farthest outside with ``f ≥ 0``.
    """
    td, ts = float(reference.period), float(reference.overrun)
    s_in = td + ts * np.arange(1, samples + 1) / samples
    f_in = reference_distance(robot, surface, reference, s_in)
    bad = np.flatnonzero(~(f_in < 0.0))
    if bad.size:
        k = int(bad[np.argmax(f_in[bad])])
        raise ReferenceDesignError(
            f"the reference does not stay inside the surface after Td: f = {f_in[k]:+.6g} m "
            f"at s = {s_in[k]:.6g} s (first at s = {s_in[bad[0]]:.6g} s); f must be < 0 for "
            f"Td = {td:g} < s <= Td + Ts = {td + ts:g} s: shorten reference.overrun below "
            f"{s_in[bad[0]] - td:.3g} s or lengthen reference.period (the cubic continued "
            "past Td grows as (s - Td)^3 / Td^2)"
        )
    return s_in, f_in


def max_travel(
    robot: Any, surface: Any, reference: Reference, s_free: FloatArray, f_free: FloatArray
) -> tuple[float, float]:
    """Largest distance from the surface on ``(0, Td)``: the best grid phase, refined.

    Golden-section search between the grid neighbours of the best grid phase; the grid
    value is kept when the search does not improve on it.

    Returns:
        ``(phase [s], f [m])``.
    """
    k_max = int(np.argmax(f_free))
    lo = s_free[max(k_max - 1, 0)]
    hi = s_free[min(k_max + 1, s_free.size - 1)]
    s_best, f_best = golden_max(
        lambda s: float(reference_distance(robot, surface, reference, np.array([s]))[0]),
        float(lo), float(hi), iters=50,
    )
    if f_best < f_free[k_max]:
        s_best, f_best = float(s_free[k_max]), float(f_free[k_max])
    return float(s_best), float(f_best)


def check_distance_profile(
    robot: Any, surface: Any, reference: Reference, samples: int = DEFAULT_CONDITION_SAMPLES
) -> DistanceProfile:
    """Check that the tip is in free space on ``(0, Td)`` and inside on ``(Td, Td + Ts]``.

    The free flight is sampled at ``s_k = Td·k/(N+1)``, ``k = 1…N`` (``N = samples``),
    and ``f(x(q_r(s_k))) > 0`` is required; the ends, where ``f = 0``, are handled by
    the signs of ``ḟ = ∇_q f · q̇_r``: ``ḟ(0⁺) > 0`` (the tip leaves the surface; when
    ``|ḟ(0⁺)| ≤ 1e-9`` m/s, e.g. for ``ê = 0``, the tip must curve away: ``f̈(0⁺) > 0``)
    and ``ḟ(Td⁻) < 0``. The overrun is sampled at ``s_k = Td + Ts·k/N``, ``k = 1…N``,
    and ``f < 0`` is required.

    Args:
        robot: The robot.
        surface: The surface.
        reference: The reference.
        samples: ``N``, phases per interval.

    Returns:
        The :class:`DistanceProfile`.

    Raises:
        ReferenceDesignError: If a check fails; the message gives the phase and the distance.
    """
    n_s = int(samples)
    rate_start = check_leaves_surface(robot, surface, reference)
    rate_impact = check_hits_surface(robot, surface, reference)
    s_free, f_free = check_free_flight(robot, surface, reference, n_s)
    s_in, f_in = check_inside_overrun(robot, surface, reference, n_s)
    s_best, f_best = max_travel(robot, surface, reference, s_free, f_free)
    k_min, k_in = int(np.argmin(f_free)), int(np.argmax(f_in))
    return DistanceProfile(
        min_free=float(f_free[k_min]),
        min_free_phase=float(s_free[k_min]),
        max_inside=float(f_in[k_in]),
        max_inside_phase=float(s_in[k_in]),
        max_travel=f_best,
        max_travel_phase=s_best,
        rate_start=rate_start,
        rate_impact=rate_impact,
    )
