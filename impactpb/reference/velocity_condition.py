"""``c_v`` of eq. (14): the reference has no large velocity change around ``Td``.

``‖q̇_r(t) − q̇_r(Td)‖ ≤ c_v ‖q_r(t) − q_r(Td)‖`` on ``Td − Ts < t < Td + Ts``
(Section II-E). Needs the reference only, not the robot model.
"""

from __future__ import annotations

import math

import numpy as np

from impactpb.reference.condition_window import (
    ConditionConstant,
    condition_window,
    window_phases,
)
from impactpb.reference.golden_section import golden_max
from impactpb.reference.protocol import FloatArray, Reference

__all__ = ["velocity_condition_constant"]

#: Golden-section iterations of the refinement around the best window phase.
REFINE_ITERS = 60


def _velocity_ratios(
    reference: Reference, t: FloatArray, q_a: FloatArray, v_a: FloatArray
) -> FloatArray:
    """``‖q̇_r(t) − q̇_a‖ / ‖q_r(t) − q_a‖`` at the phases ``t`` (``inf`` for x/0, 0 for 0/0).

    ``q_a, q̇_a`` are ``q_r(Td), q̇_r(Td)`` ``(n,)``.
    """
    q, v, _ = reference.evaluate(t)
    num = np.linalg.norm(v - v_a, axis=-1)
    den = np.linalg.norm(q - q_a, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(den > 0.0, num / den, np.where(num > 0.0, np.inf, 0.0))
    return np.asarray(r, dtype=np.float64)


def _impact_limit(v_a: FloatArray, a_a: FloatArray) -> float:
    """The ratio's limit for ``t → Td``: ``‖q̈_r(Td)‖ / ‖q̇_r(Td)‖`` (``inf`` at rest)."""
    speed = float(np.linalg.norm(v_a))
    return float(np.linalg.norm(a_a)) / speed if speed > 0.0 else math.inf


def velocity_condition_constant(reference: Reference, samples: int = 4001) -> ConditionConstant:
    """``c_v`` of eq. (14): ``sup ‖q̇_r(t) − q̇_r(Td)‖ / ‖q_r(t) − q_r(Td)‖``.

    The supremum over ``t ∈ (Td − Ts, Td + Ts)`` (clipped to ``t > 0``) is the maximum
    of the continuous ratio over the closed window: it is evaluated on ``samples``
    equally spaced phases, at ``t → Td`` through its limit ``‖q̈_r(Td)‖ / ‖q̇_r(Td)‖``,
    and refined by golden-section search around the best sample. Works for any
    :class:`~impactpb.reference.Reference`. If ``q_r(t) = q_r(Td)`` for some ``t ≠ Td``
    in the window (e.g. ``Ts ≥ Td``, since ``q_r(0) = q_r(Td)``) the value is ``inf``.

    Args:
        reference: The reference.
        samples: Number of phases of the window grid.

    Returns:
        The :class:`ConditionConstant` (Euclidean norm; square it for the paper's
        squared norm).
    """
    td, _, _ = condition_window(reference)
    q_a, v_a, a_a = (np.asarray(x, dtype=np.float64) for x in reference.evaluate(td))
    t = window_phases(reference, samples)
    r = _velocity_ratios(reference, t, q_a, v_a)
    limit = _impact_limit(v_a, a_a)
    k = int(np.argmax(r))
    if r[k] <= limit:
        return ConditionConstant(limit, td, None, t.size + 1)
    if not math.isfinite(r[k]):
        return ConditionConstant(math.inf, float(t[k]), None, t.size + 1)
    a, b = float(t[max(k - 1, 0)]), float(t[min(k + 1, t.size - 1)])
    t_best, r_best = golden_max(
        lambda x: float(_velocity_ratios(reference, np.array([x]), q_a, v_a)[0]), a, b,
        REFINE_ITERS,
    )
    if r_best < r[k]:
        t_best, r_best = float(t[k]), float(r[k])
    return ConditionConstant(r_best, t_best, None, t.size + 1 + REFINE_ITERS + 2)
